/* SIL plant (plant.h): exact solutions the RK4 integrator must reproduce and the
 * definition of the true lumped disturbance W. */
#include "test_vehicle.h"

#define N_SUB 10u

static void test_rest_and_pure_disturbance(void)
{
    msv_vehicle v;
    msv_plant p;
    msv_real eta[6] = {R(1), R(2), R(3), 0, 0, R(0.4)};
    msv_real nu[6] = {0, 0, 0, 0, 0, 0};
    msv_real T[8] = {0, 0, 0, 0, 0, 0, 0, 0};
    msv_real d[6] = {0, 0, 0, 0, 0, 0};
    msv_real nu_dot[6], w[6], M[6][6];
    unsigned i, j;
    test_vehicle(&v);
    CHECK_STATUS(msv_plant_init(&p, &v, &v), MSV_OK);
    /* neutral and level at rest with no input: no acceleration, no disturbance */
    CHECK_STATUS(msv_plant_accel(&p, eta, nu, T, d, NULL, nu_dot, w), MSV_OK);
    for (i = 0; i < 6; ++i) {
        CHECK(nu_dot[i] == R(0));
        CHECK(w[i] == R(0));
    }
    /* truth == nominal: W is the external disturbance itself and M nu_dot = d */
    d[0] = R(400);
    d[4] = R(-250);
    CHECK_STATUS(msv_plant_accel(&p, eta, nu, T, d, NULL, nu_dot, w), MSV_OK);
    CHECK_STATUS(msv_model_mass_matrix(&v, M), MSV_OK);
    for (i = 0; i < 6; ++i) {
        double Ma = 0.0;
        for (j = 0; j < 6; ++j) {
            Ma += (double)M[i][j] * (double)nu_dot[j];
        }
        CHECK_NEAR(Ma, d[i], 64.0 * TEST_EPS * 400.0);
        CHECK_NEAR(w[i], d[i], 64.0 * TEST_EPS * 400.0);
    }
}

/* Heavy by dW, no damping, level: heave accelerates uniformly, a = dW / (m + Z_wdot)
 * (heave is decoupled in M, C nu = 0 for pure heave). RK4 is exact on this
 * polynomial motion: w = a t, z = z0 + a t^2 / 2. */
static void test_free_sinking(void)
{
    msv_vehicle v;
    msv_plant p;
    const double dW = 1000.0, h = 0.01, t = h * N_SUB;
    const double a = dW / (TV_MASS + tv_added[2]);
    msv_real eta[6] = {0, 0, R(50), 0, 0, 0};
    msv_real nu[6] = {0, 0, 0, 0, 0, 0};
    msv_real T[8] = {0, 0, 0, 0, 0, 0, 0, 0};
    msv_real d[6 * (2 * N_SUB + 1)];
    msv_real w[6], nu_dot[6];
    unsigned i;
    test_vehicle(&v);
    v.weight = R((double)v.buoyancy + dW);
    for (i = 0; i < 6; ++i) {
        v.d_lin[i] = R(0);
        v.d_quad[i] = R(0);
    }
    memset(d, 0, sizeof d);
    CHECK_STATUS(msv_plant_init(&p, &v, &v), MSV_OK);
    CHECK_STATUS(msv_plant_step(&p, eta, nu, T, d, N_SUB, R(h), w, nu_dot), MSV_OK);
    CHECK_NEAR(nu[2], a * t, 64.0 * TEST_EPS * a * t);
    CHECK_NEAR(eta[2], 50.0 + 0.5 * a * t * t, 16.0 * TEST_EPS * 50.0);
    CHECK_NEAR(nu_dot[2], a, 64.0 * TEST_EPS * a);
    for (i = 0; i < 6; ++i) {
        if (i != 2) {
            CHECK_NEAR(nu[i], 0.0, 64.0 * TEST_EPS * a * t);
            CHECK_NEAR(w[i], 0.0, 64.0 * TEST_EPS * dW);
        }
    }
    CHECK_NEAR(eta[0], 0.0, 64.0 * TEST_EPS);
    CHECK_NEAR(eta[1], 0.0, 64.0 * TEST_EPS);
}

/* Perturbed truth (10 % heavier, more damping, thrusters moved): the reported W makes
 * the nominal model exact, M_n nu_dot = -n_n + B_n T + W (letter eq. 2). */
static void test_true_disturbance_identity(void)
{
    msv_vehicle nom, tru;
    msv_plant p;
    msv_real eta[6] = {R(3), R(-2), R(100), R(0.05), R(-0.08), R(1.2)};
    msv_real nu[6] = {R(0.8), R(-0.3), R(0.2), R(0.02), R(-0.03), R(0.05)};
    msv_real T[8] = {R(300), R(-200), R(150), R(100), R(-400), R(250), R(80), R(-60)};
    msv_real d[6] = {R(200), R(-100), R(50), R(30), R(-20), R(10)};
    msv_real nu_dot[6], w[6], Mn[6][6], n_n[6], Bn[6][MSV_MAX_THRUSTERS];
    unsigned i, j;
    test_vehicle(&nom);
    tru = nom;
    tru.mass = R(1.1 * TV_MASS);
    tru.weight = R(1.1 * TV_MASS * TV_G);
    tru.buoyancy = R(1.1 * TV_MASS * TV_G);
    for (i = 0; i < 6; ++i) {
        tru.added_mass[i][i] = R(1.1 * tv_added[i]);
        tru.d_lin[i] = R(1.1 * tv_dlin[i]);
        tru.d_quad[i] = R(1.1 * tv_dquad[i]);
    }
    tru.thruster_pos[0][0] = R(-4.0);
    CHECK_STATUS(msv_plant_init(&p, &tru, &nom), MSV_OK);
    CHECK_STATUS(msv_plant_accel(&p, eta, nu, T, d, NULL, nu_dot, w), MSV_OK);
    CHECK_STATUS(msv_model_mass_matrix(&nom, Mn), MSV_OK);
    CHECK_STATUS(msv_model_residual(&nom, Mn, eta, nu, n_n), MSV_OK);
    CHECK_STATUS(msv_thruster_matrix(&nom, Bn), MSV_OK);
    for (i = 0; i < 6; ++i) {
        double lhs = 0.0, rhs = -(double)n_n[i] + (double)w[i], scale = fabs((double)n_n[i]);
        for (j = 0; j < 6; ++j) {
            lhs += (double)Mn[i][j] * (double)nu_dot[j];
            scale += fabs((double)Mn[i][j] * (double)nu_dot[j]);
        }
        for (j = 0; j < 8; ++j) {
            rhs += (double)Bn[i][j] * (double)T[j];
            scale += fabs((double)Bn[i][j] * (double)T[j]);
        }
        CHECK_NEAR(lhs, rhs, 256.0 * TEST_EPS * (scale + 1000.0));
    }
}

static void test_errors_leave_state(void)
{
    msv_vehicle v;
    msv_plant p;
    msv_real eta[6] = {R(1), R(2), R(3), R(0.1), R(0.2), R(0.3)};
    msv_real nu[6] = {R(0.1), R(0.2), R(0.3), R(0.01), R(0.02), R(0.03)};
    msv_real eta0[6], nu0[6];
    msv_real T[8] = {0, 0, 0, 0, 0, 0, 0, 0};
    msv_real d[6 * (2 * N_SUB + 1)];
    test_vehicle(&v);
    memset(d, 0, sizeof d);
    memcpy(eta0, eta, sizeof eta);
    memcpy(nu0, nu, sizeof nu);
    CHECK_STATUS(msv_plant_init(NULL, &v, &v), MSV_E_NULL);
    CHECK_STATUS(msv_plant_init(&p, &v, &v), MSV_OK);
    d[6 * 7 + 3] = R(NAN);
    CHECK_STATUS(msv_plant_step(&p, eta, nu, T, d, N_SUB, R(0.01), NULL, NULL),
                 MSV_E_NONFINITE);
    CHECK(memcmp(eta, eta0, sizeof eta) == 0 && memcmp(nu, nu0, sizeof nu) == 0);
    d[6 * 7 + 3] = R(0);
    T[5] = R(INFINITY);
    CHECK_STATUS(msv_plant_step(&p, eta, nu, T, d, N_SUB, R(0.01), NULL, NULL),
                 MSV_E_NONFINITE);
    CHECK(memcmp(eta, eta0, sizeof eta) == 0 && memcmp(nu, nu0, sizeof nu) == 0);
    T[5] = R(0);
    CHECK(msv_plant_step(&p, eta, nu, T, d, 0u, R(0.01), NULL, NULL) != MSV_OK);
    CHECK(msv_plant_step(&p, eta, nu, T, d, MSV_PLANT_MAX_SUBSTEPS + 1u, R(0.01), NULL,
                         NULL) != MSV_OK);
    CHECK(msv_plant_step(&p, eta, nu, T, d, N_SUB, R(0), NULL, NULL) != MSV_OK);
    CHECK(memcmp(eta, eta0, sizeof eta) == 0 && memcmp(nu, nu0, sizeof nu) == 0);
    CHECK_STATUS(msv_plant_step(&p, eta, nu, NULL, d, N_SUB, R(0.01), NULL, NULL), MSV_E_NULL);
    /* a valid step moves the state */
    CHECK_STATUS(msv_plant_step(&p, eta, nu, T, d, N_SUB, R(0.01), NULL, NULL), MSV_OK);
    CHECK(memcmp(eta, eta0, sizeof eta) != 0);
}

/* Without a current (NULL) msv_plant_accel is the model msv_plant_step integrates: at the
 * end of a step, the nu_dot and W the step returns (its own right-hand side there) are
 * msv_plant_accel's at that state, thrust and disturbance, bit for bit; a current row of
 * zeros is the current model, the same to rounding only (its Coriolis terms are formed per
 * mass matrix, not from their sum: 256 EPS of the terms' scale) */
static void test_accel_is_the_step_model(void)
{
    msv_vehicle v, tru;
    msv_plant p;
    msv_real eta[6] = {R(1), R(-2), R(30), R(0.1), R(-0.05), R(0.7)};
    msv_real nu[6] = {R(0.4), R(-0.1), R(0.05), R(0.01), R(-0.02), R(0.03)};
    msv_real T[8] = {R(300), R(-200), R(150), R(100), R(-400), R(250), R(80), R(-60)};
    msv_real d[6 * (2u * 3u + 1u)], zero[6] = {0, 0, 0, 0, 0, 0};
    msv_real w_end[6], a_end[6], a[6], w[6], a0[6], w0[6];
    unsigned i;
    test_vehicle(&v);
    tru = v;
    tru.d_quad[0] = R(1.3 * tv_dquad[0]);
    CHECK_STATUS(msv_plant_init(&p, &tru, &v), MSV_OK);
    for (i = 0; i < 6u * (2u * 3u + 1u); ++i) {
        d[i] = R(40.0 * sin(0.7 * (double)i));
    }
    CHECK_STATUS(msv_plant_step(&p, eta, nu, T, d, 3u, R(0.02), w_end, a_end), MSV_OK);
    CHECK_STATUS(msv_plant_accel(&p, eta, nu, T, &d[6u * 6u], NULL, a, w), MSV_OK);
    CHECK(memcmp(a, a_end, sizeof a) == 0 && memcmp(w, w_end, sizeof w) == 0);
    CHECK_STATUS(msv_plant_accel(&p, eta, nu, T, &d[6u * 6u], zero, a0, w0), MSV_OK);
    for (i = 0; i < 6u; ++i) {
        CHECK_NEAR(a0[i], a[i], 256.0 * TEST_EPS * (fabs((double)a[i]) + 1.0));
    }
}

int main(void)
{
    test_rest_and_pure_disturbance();
    test_free_sinking();
    test_true_disturbance_identity();
    test_errors_leave_state();
    test_accel_is_the_step_model();
    return check_report("test_plant");
}
