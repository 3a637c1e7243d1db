/* Coverage of the model, MPC, observer and status functions: every NULL argument, the
 * NaN/Inf checks, each vehicle validation rule, and the values returned on success. */
#include "test_vehicle.h"

static void test_kinematics_errors(void)
{
    msv_real eta[6] = {0}, nu[6] = {0}, J[6][6], Jd[6][6];
    msv_real nan_eta[6] = {0}, nan_nu[6] = {0}, gim[6] = {0};
    unsigned i;
    nan_eta[3] = R(NAN);
    nan_nu[5] = R(INFINITY);
    gim[4] = R(TEST_PI / 2.0);

    CHECK_STATUS(msv_model_J(NULL, J), MSV_E_NULL);
    CHECK_STATUS(msv_model_J(eta, NULL), MSV_E_NULL);
    CHECK_STATUS(msv_model_J(nan_eta, J), MSV_E_NONFINITE);
    CHECK_STATUS(msv_model_J_inv(NULL, J), MSV_E_NULL);
    CHECK_STATUS(msv_model_J_inv(eta, NULL), MSV_E_NULL);
    CHECK_STATUS(msv_model_J_inv(nan_eta, J), MSV_E_NONFINITE);
    /* J^-1 is regular at the gimbal pose: T^-1 = [[1,0,-1],[0,1,0],[0,0,0]] there */
    CHECK_STATUS(msv_model_J_inv(gim, J), MSV_OK);
    CHECK_NEAR(J[3][5], -1.0, 4.0 * TEST_EPS);
    CHECK_NEAR(J[5][5], 0.0, 4.0 * TEST_EPS);

    CHECK_STATUS(msv_model_J_dot(NULL, nu, Jd), MSV_E_NULL);
    CHECK_STATUS(msv_model_J_dot(eta, NULL, Jd), MSV_E_NULL);
    CHECK_STATUS(msv_model_J_dot(eta, nu, NULL), MSV_E_NULL);
    CHECK_STATUS(msv_model_J_dot(nan_eta, nu, Jd), MSV_E_NONFINITE);
    CHECK_STATUS(msv_model_J_dot(eta, nan_nu, Jd), MSV_E_NONFINITE);
    CHECK_STATUS(msv_model_J_dot(gim, nu, Jd), MSV_E_GIMBAL);
    /* at rest J_dot = 0 */
    CHECK_STATUS(msv_model_J_dot(eta, nu, Jd), MSV_OK);
    for (i = 0; i < 36u; ++i) {
        CHECK((&Jd[0][0])[i] == R(0));
    }
}

static void test_vehicle_nonfinite_each_field(void)
{
    msv_vehicle v;
    /* each field in turn (NaN or Inf): every one is checked */
#define NF_CASE(stmt)                                              \
    do {                                                           \
        test_vehicle(&v);                                          \
        stmt;                                                      \
        CHECK_STATUS(msv_vehicle_check(&v), MSV_E_NONFINITE);      \
    } while (0)
    NF_CASE(v.mass = R(NAN));
    NF_CASE(v.weight = R(INFINITY));
    NF_CASE(v.buoyancy = R(-INFINITY));
    NF_CASE(v.inertia_cg[2][1] = R(NAN));
    NF_CASE(v.r_g[1] = R(NAN));
    NF_CASE(v.r_b[2] = R(INFINITY));
    NF_CASE(v.added_mass[5][0] = R(NAN));
    NF_CASE(v.d_lin[4] = R(NAN));
    NF_CASE(v.d_quad[5] = R(INFINITY));
    NF_CASE(v.thruster_pos[7][2] = R(NAN));
    NF_CASE(v.thruster_dir[3][0] = R(NAN));
    NF_CASE((v.use_limits = 1, v.thrust_min[6] = R(-INFINITY)));
    NF_CASE((v.use_limits = 1, v.thrust_max[2] = R(NAN)));
#undef NF_CASE
    /* limits are not read while off */
    test_vehicle(&v);
    v.thrust_min[0] = R(NAN);
    v.thrust_max[1] = R(NAN);
    CHECK_STATUS(msv_vehicle_check(&v), MSV_OK);
    /* entries beyond n_thrusters are not read */
    test_vehicle(&v);
    v.n_thrusters = 7u;
    v.thruster_pos[7][0] = R(NAN);
    v.thruster_dir[7][0] = R(0);
    CHECK_STATUS(msv_vehicle_check(&v), MSV_OK);
}

static void test_vehicle_rules(void)
{
    msv_vehicle v;
    unsigned i;
    CHECK_STATUS(msv_vehicle_check(NULL), MSV_E_NULL);
    test_vehicle(&v);
    CHECK_STATUS(msv_vehicle_check(&v), MSV_OK);
    v.n_thrusters = 0u;
    CHECK_STATUS(msv_vehicle_check(&v), MSV_E_DIM);
    v.n_thrusters = (unsigned)MSV_MAX_THRUSTERS + 1u;
    CHECK_STATUS(msv_vehicle_check(&v), MSV_E_DIM);

#define P_CASE(stmt, want)                              \
    do {                                                \
        test_vehicle(&v);                               \
        stmt;                                           \
        CHECK_STATUS(msv_vehicle_check(&v), want);      \
    } while (0)
    P_CASE(v.mass = R(0), MSV_E_PARAM);
    P_CASE(v.mass = R(-1), MSV_E_PARAM);
    P_CASE(v.weight = R(-1), MSV_E_PARAM);
    P_CASE(v.buoyancy = R(-1), MSV_E_PARAM);
    P_CASE(v.d_lin[3] = R(-1), MSV_E_PARAM);
    P_CASE(v.d_quad[2] = R(-1), MSV_E_PARAM);
    /* zero weight and buoyancy, zero damping are allowed */
    P_CASE((v.weight = R(0), v.buoyancy = R(0), v.d_lin[0] = R(0), v.d_quad[0] = R(0)), MSV_OK);
    /* directions: zero length and just below the 1e-6 threshold */
    P_CASE((v.thruster_dir[4][0] = R(0), v.thruster_dir[4][1] = R(0), v.thruster_dir[4][2] = R(0)),
           MSV_E_DIRECTION);
    P_CASE((v.thruster_dir[5][0] = R(0), v.thruster_dir[5][1] = R(0),
            v.thruster_dir[5][2] = R(5e-7)),
           MSV_E_DIRECTION);
    /* limits: min > 0, max < 0, min == max (both 0) */
    P_CASE((v.use_limits = 1, v.thrust_min[1] = R(1)), MSV_E_LIMITS);
    P_CASE((v.use_limits = 1, v.thrust_max[2] = R(-1)), MSV_E_LIMITS);
    P_CASE((v.use_limits = 1, v.thrust_min[3] = R(0), v.thrust_max[3] = R(0)), MSV_E_LIMITS);
    /* one-sided limits are valid */
    P_CASE((v.use_limits = 1, v.thrust_min[3] = R(0)), MSV_OK);
    /* the same invalid limits are ignored while limits are off */
    P_CASE((v.thrust_min[1] = R(1), v.thrust_max[2] = R(-1)), MSV_OK);
    /* asymmetric M (added mass not symmetric) */
    P_CASE(v.added_mass[0][5] = R(100), MSV_E_NOT_SPD);
    /* symmetric but indefinite: a large off-diagonal coupling of surge and sway */
    P_CASE((v.added_mass[0][1] = R(1e6), v.added_mass[1][0] = R(1e6)), MSV_E_NOT_SPD);
    /* every diagonal entry of M <= 0 (negative added mass): the Cholesky's first test */
    test_vehicle(&v);
    {
        double M[6][6];
        tv_mass_matrix(M);
        for (i = 0; i < 6; ++i) {
            v.added_mass[i][i] = R(-2.0 * M[i][i]);
        }
    }
    CHECK_STATUS(msv_vehicle_check(&v), MSV_E_NOT_SPD);
#undef P_CASE
}

static void test_dynamics_errors_and_values(void)
{
    msv_vehicle v;
    msv_real M[6][6], C[6][6], D[6][6], g[6], n[6];
    msv_real eta[6] = {0}, nu[6] = {R(0.5), R(-0.2), R(0.1), R(0.01), R(-0.02), R(0.03)};
    msv_real bad[6] = {0};
    unsigned i, j;
    bad[2] = R(NAN);
    test_vehicle(&v);
    CHECK_STATUS(msv_model_mass_matrix(NULL, M), MSV_E_NULL);
    CHECK_STATUS(msv_model_mass_matrix(&v, NULL), MSV_E_NULL);
    CHECK_STATUS(msv_model_mass_matrix(&v, M), MSV_OK);

    CHECK_STATUS(msv_model_coriolis(NULL, nu, C), MSV_E_NULL);
    CHECK_STATUS(msv_model_coriolis(M, NULL, C), MSV_E_NULL);
    CHECK_STATUS(msv_model_coriolis(M, nu, NULL), MSV_E_NULL);
    CHECK_STATUS(msv_model_coriolis(M, bad, C), MSV_E_NONFINITE);
    {
        msv_real Mbad[6][6];
        memcpy(Mbad, M, sizeof Mbad);
        Mbad[4][4] = R(INFINITY);
        CHECK_STATUS(msv_model_coriolis(Mbad, nu, C), MSV_E_NONFINITE);
        CHECK_STATUS(msv_model_residual(&v, Mbad, eta, nu, n), MSV_E_NONFINITE);
    }

    CHECK_STATUS(msv_model_damping(NULL, nu, D), MSV_E_NULL);
    CHECK_STATUS(msv_model_damping(&v, NULL, D), MSV_E_NULL);
    CHECK_STATUS(msv_model_damping(&v, nu, NULL), MSV_E_NULL);
    CHECK_STATUS(msv_model_damping(&v, bad, D), MSV_E_NONFINITE);
    CHECK_STATUS(msv_model_damping(&v, nu, D), MSV_OK);
    for (i = 0; i < 6; ++i) {
        for (j = 0; j < 6; ++j) {
            const double want = (i == j) ? tv_dlin[i] + tv_dquad[i] * fabs((double)nu[i]) : 0.0;
            CHECK_NEAR(D[i][j], want, 4.0 * TEST_EPS * (fabs(want) + 1.0));
        }
    }

    CHECK_STATUS(msv_model_restoring(NULL, eta, g), MSV_E_NULL);
    CHECK_STATUS(msv_model_restoring(&v, NULL, g), MSV_E_NULL);
    CHECK_STATUS(msv_model_restoring(&v, eta, NULL), MSV_E_NULL);
    CHECK_STATUS(msv_model_restoring(&v, bad, g), MSV_E_NONFINITE);

    CHECK_STATUS(msv_model_residual(NULL, M, eta, nu, n), MSV_E_NULL);
    CHECK_STATUS(msv_model_residual(&v, NULL, eta, nu, n), MSV_E_NULL);
    CHECK_STATUS(msv_model_residual(&v, M, NULL, nu, n), MSV_E_NULL);
    CHECK_STATUS(msv_model_residual(&v, M, eta, NULL, n), MSV_E_NULL);
    CHECK_STATUS(msv_model_residual(&v, M, eta, nu, NULL), MSV_E_NULL);
    /* NaN in nu is caught by the Coriolis term, NaN in eta by the restoring term */
    CHECK_STATUS(msv_model_residual(&v, M, eta, bad, n), MSV_E_NONFINITE);
    CHECK_STATUS(msv_model_residual(&v, M, bad, nu, n), MSV_E_NONFINITE);
    /* at rest and level, neutrally buoyant: n = 0 */
    {
        msv_real z[6] = {0};
        CHECK_STATUS(msv_model_residual(&v, M, eta, z, n), MSV_OK);
        CHECK(test_maxabs(n, 6) == 0.0);
    }
}

static void test_mpc_errors(void)
{
    msv_real k0 = R(-1), k1 = R(-1), M[6][6], tau[6];
    msv_real eta[6] = {0}, nu[6] = {0}, a[6] = {0}, nk[6] = {0}, w[6] = {0}, bad[6] = {0};
    msv_real gim[6] = {0};
    msv_vehicle v;
    unsigned j;
    bad[1] = R(NAN);
    gim[4] = R(TEST_PI / 2.0);
    CHECK_STATUS(msv_mpc_gains(R(2), 0u, NULL, &k1), MSV_E_NULL);
    CHECK_STATUS(msv_mpc_gains(R(2), 0u, &k0, NULL), MSV_E_NULL);
    CHECK_STATUS(msv_mpc_gains(R(NAN), 0u, &k0, &k1), MSV_E_NONFINITE);
    CHECK_STATUS(msv_mpc_gains(R(INFINITY), 0u, &k0, &k1), MSV_E_NONFINITE);
    CHECK_STATUS(msv_mpc_gains(R(0), 0u, &k0, &k1), MSV_E_HORIZON);
    CHECK_STATUS(msv_mpc_gains(R(2), 1u, &k0, &k1), MSV_E_PARAM);
    CHECK(k0 == R(-1) && k1 == R(-1)); /* untouched on error */
    CHECK_STATUS(msv_mpc_gains(R(4), 0u, &k0, &k1), MSV_OK);
    CHECK_NEAR(k0, 10.0 / 48.0, 4.0 * TEST_EPS);
    CHECK_NEAR(k1, 5.0 / 8.0, 4.0 * TEST_EPS);

    test_vehicle(&v);
    CHECK_STATUS(msv_model_mass_matrix(&v, M), MSV_OK);
    CHECK_STATUS(msv_mpc_wrench(NULL, eta, nu, a, nk, w, tau), MSV_E_NULL);
    CHECK_STATUS(msv_mpc_wrench(M, NULL, nu, a, nk, w, tau), MSV_E_NULL);
    CHECK_STATUS(msv_mpc_wrench(M, eta, NULL, a, nk, w, tau), MSV_E_NULL);
    CHECK_STATUS(msv_mpc_wrench(M, eta, nu, NULL, nk, w, tau), MSV_E_NULL);
    CHECK_STATUS(msv_mpc_wrench(M, eta, nu, a, NULL, w, tau), MSV_E_NULL);
    CHECK_STATUS(msv_mpc_wrench(M, eta, nu, a, nk, NULL, tau), MSV_E_NULL);
    CHECK_STATUS(msv_mpc_wrench(M, eta, nu, a, nk, w, NULL), MSV_E_NULL);
    CHECK_STATUS(msv_mpc_wrench(M, eta, nu, bad, nk, w, tau), MSV_E_NONFINITE);
    CHECK_STATUS(msv_mpc_wrench(M, eta, nu, a, bad, w, tau), MSV_E_NONFINITE);
    CHECK_STATUS(msv_mpc_wrench(M, eta, nu, a, nk, bad, tau), MSV_E_NONFINITE);
    CHECK_STATUS(msv_mpc_wrench(M, bad, nu, a, nk, w, tau), MSV_E_NONFINITE);
    CHECK_STATUS(msv_mpc_wrench(M, eta, bad, a, nk, w, tau), MSV_E_NONFINITE);
    CHECK_STATUS(msv_mpc_wrench(M, gim, nu, a, nk, w, tau), MSV_E_GIMBAL);
    /* at rest, level: tau = n - w_hat exactly */
    for (j = 0; j < 6; ++j) {
        nk[j] = R(10 * (j + 1));
        w[j] = R(j);
    }
    CHECK_STATUS(msv_mpc_wrench(M, eta, nu, a, nk, w, tau), MSV_OK);
    for (j = 0; j < 6; ++j) {
        CHECK_NEAR(tau[j], 9.0 * (double)j + 10.0, 4.0 * TEST_EPS * 60.0);
    }
}

static void test_ndob_errors(void)
{
    msv_ndob o, z;
    msv_real bw[6], M[6][6], nu[6] = {0}, w[6], nk[6] = {0}, tp[6] = {0}, bad[6] = {0};
    msv_vehicle v;
    unsigned j;
    for (j = 0; j < 6; ++j) {
        bw[j] = R(2);
    }
    bad[0] = R(NAN);
    memset(&z, 0, sizeof z); /* never initialised */
    test_vehicle(&v);
    CHECK_STATUS(msv_model_mass_matrix(&v, M), MSV_OK);

    CHECK_STATUS(msv_ndob_init(NULL, bw, R(0.1)), MSV_E_NULL);
    CHECK_STATUS(msv_ndob_init(&o, NULL, R(0.1)), MSV_E_NULL);
    CHECK_STATUS(msv_ndob_init(&o, bw, R(NAN)), MSV_E_NONFINITE);
    CHECK_STATUS(msv_ndob_init(&o, bad, R(0.1)), MSV_E_NONFINITE);
    CHECK_STATUS(msv_ndob_init(&o, bw, R(0)), MSV_E_DT);
    bw[3] = R(0);
    CHECK_STATUS(msv_ndob_init(&o, bw, R(0.1)), MSV_E_BANDWIDTH);
    bw[3] = R(2);

    CHECK_STATUS(msv_ndob_reset(NULL), MSV_E_NULL);
    CHECK_STATUS(msv_ndob_reset(&z), MSV_E_NOT_INIT);
    CHECK_STATUS(msv_ndob_estimate(NULL, M, nu, w), MSV_E_NULL);
    CHECK_STATUS(msv_ndob_estimate(&z, NULL, nu, w), MSV_E_NULL);
    CHECK_STATUS(msv_ndob_estimate(&z, M, NULL, w), MSV_E_NULL);
    CHECK_STATUS(msv_ndob_estimate(&z, M, nu, NULL), MSV_E_NULL);
    CHECK_STATUS(msv_ndob_estimate(&z, M, nu, w), MSV_E_NOT_INIT);
    CHECK_STATUS(msv_ndob_commit(NULL, M, nu, nk, tp), MSV_E_NULL);
    CHECK_STATUS(msv_ndob_commit(&z, NULL, nu, nk, tp), MSV_E_NULL);
    CHECK_STATUS(msv_ndob_commit(&z, M, NULL, nk, tp), MSV_E_NULL);
    CHECK_STATUS(msv_ndob_commit(&z, M, nu, NULL, tp), MSV_E_NULL);
    CHECK_STATUS(msv_ndob_commit(&z, M, nu, nk, NULL), MSV_E_NULL);
    CHECK_STATUS(msv_ndob_commit(&z, M, nu, nk, tp), MSV_E_NOT_INIT);
    CHECK_STATUS(msv_ndob_init_order(&o, bw, R(0.1), 0u), MSV_E_PARAM);
    CHECK_STATUS(msv_ndob_init_order(&o, bw, R(0.1), 3u), MSV_E_PARAM);

    CHECK_STATUS(msv_ndob_init(&o, bw, R(0.1)), MSV_OK);
    CHECK_STATUS(msv_ndob_estimate(&o, M, bad, w), MSV_E_NONFINITE);
    /* before the first commit the estimate is the stored one (0) */
    CHECK_STATUS(msv_ndob_estimate(&o, M, nu, w), MSV_OK);
    CHECK(test_maxabs(w, 6) == 0.0);
    {
        msv_ndob before = o;
        CHECK_STATUS(msv_ndob_commit(&o, M, bad, nk, tp), MSV_E_NONFINITE);
        CHECK_STATUS(msv_ndob_commit(&o, M, nu, bad, tp), MSV_E_NONFINITE);
        CHECK_STATUS(msv_ndob_commit(&o, M, nu, nk, bad), MSV_E_NONFINITE);
        CHECK(memcmp(&before, &o, sizeof o) == 0);
    }
    /* one sample by hand: w = phi w0 + (1 - phi) (M (nu1 - nu0) / h + n0 - tau0) */
    {
        msv_real w0[6], n0[6], t0[6], nu1[6];
        double Md[6][6], phi = exp(-2.0 * 0.1);
        unsigned i;
        tv_mass_matrix(Md);
        for (j = 0; j < 6; ++j) {
            w0[j] = R(3.0 * (double)j - 7.0);
            n0[j] = R(100.0 + (double)j);
            t0[j] = R(50.0 - 2.0 * (double)j);
            nu1[j] = R(0.01 * (double)(j + 1));
        }
        /* a stored estimate w0: the unprimed commit holds it and stores the sample */
        memcpy(o.w_hat, w0, sizeof w0);
        CHECK_STATUS(msv_ndob_commit(&o, M, nu, n0, t0), MSV_OK);
        CHECK(memcmp(o.w_hat, w0, sizeof w0) == 0);
        CHECK_STATUS(msv_ndob_estimate(&o, M, nu1, w), MSV_OK);
        for (j = 0; j < 6; ++j) {
            double r = (double)n0[j] - (double)t0[j], mag = fabs(r);
            for (i = 0; i < 6; ++i) {
                r += Md[j][i] * (double)nu1[i] / 0.1;
                mag += fabs(Md[j][i] * (double)nu1[i] / 0.1);
            }
            CHECK_NEAR(w[j], phi * (double)w0[j] + (1.0 - phi) * r, 64.0 * TEST_EPS * (mag + 10.0));
        }
        /* reset clears the estimate and the stored sample */
        CHECK_STATUS(msv_ndob_reset(&o), MSV_OK);
        CHECK_STATUS(msv_ndob_estimate(&o, M, nu1, w), MSV_OK);
        CHECK(test_maxabs(w, 6) == 0.0);
    }
}

int main(void)
{
    test_kinematics_errors();
    test_vehicle_nonfinite_each_field();
    test_vehicle_rules();
    test_dynamics_errors_and_values();
    test_mpc_errors();
    test_ndob_errors();
    return check_report("test_cov_model");
}
