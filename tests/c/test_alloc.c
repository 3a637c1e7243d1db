/* Thruster effectiveness matrix and pseudo-inverse allocation (alloc.h). */
#include "test_vehicle.h"

/* B T in double */
static void apply_B(msv_real B[6][MSV_MAX_THRUSTERS], const msv_real *T, unsigned n, double y[6])
{
    unsigned i, j;
    for (i = 0; i < 6; ++i) {
        y[i] = 0.0;
        for (j = 0; j < n; ++j) {
            y[i] += (double)B[i][j] * (double)T[j];
        }
    }
}

static void test_thruster_matrix(void)
{
    msv_vehicle v;
    msv_real B[6][MSV_MAX_THRUSTERS];
    const double tol = 16.0 * TEST_EPS * 4.0;
    unsigned i, j;
    test_vehicle(&v);
    CHECK_STATUS(msv_thruster_matrix(&v, B), MSV_OK);
    /* vertical T5 at (0.8, 1.4, 0) along +z: [0 0 1 | r x u] = [0 0 1 1.4 -0.8 0] */
    CHECK_NEAR(B[0][4], 0.0, tol);
    CHECK_NEAR(B[1][4], 0.0, tol);
    CHECK_NEAR(B[2][4], 1.0, tol);
    CHECK_NEAR(B[3][4], 1.4, tol);
    CHECK_NEAR(B[4][4], -0.8, tol);
    CHECK_NEAR(B[5][4], 0.0, tol);
    /* lateral T7 at (3, 0, 0.3) along +y: [0 1 0 -0.3 0 3] */
    CHECK_NEAR(B[1][6], 1.0, tol);
    CHECK_NEAR(B[3][6], -0.3, tol);
    CHECK_NEAR(B[4][6], 0.0, tol);
    CHECK_NEAR(B[5][6], 3.0, tol);
    /* stern T1 at (-3.9, 0.9, -0.6) (starboard, upper), u = (c, -s, s), c = cos 20deg,
       s = sin 20deg / sqrt 2: r x u = (0.9 s - (-0.6)(-s), (-0.6) c - (-3.9) s,
       (-3.9)(-s) - 0.9 c) */
    {
        const double t = 20.0 * TEST_PI / 180.0, c = cos(t), s = sin(t) / sqrt(2.0);
        const double want[6] = {c, -s, s, 0.3 * s, 3.9 * s - 0.6 * c, 3.9 * s - 0.9 * c};
        for (i = 0; i < 6; ++i) {
            CHECK_NEAR(B[i][0], want[i], tol);
        }
    }
    /* directions are normalised by the library: scaling u changes nothing */
    {
        msv_real B2[6][MSV_MAX_THRUSTERS];
        for (j = 0; j < 3; ++j) {
            v.thruster_dir[4][j] = R(2.5 * (double)v.thruster_dir[4][j]);
            v.thruster_dir[0][j] = R(0.1 * (double)v.thruster_dir[0][j]);
        }
        CHECK_STATUS(msv_thruster_matrix(&v, B2), MSV_OK);
        for (i = 0; i < 6; ++i) {
            CHECK_NEAR(B2[i][4], B[i][4], tol);
            CHECK_NEAR(B2[i][0], B[i][0], tol);
        }
    }
    /* columns beyond n are zero */
    test_vehicle(&v);
    v.n_thrusters = 6;
    for (i = 0; i < 6; ++i) {
        for (j = 0; j < MSV_MAX_THRUSTERS; ++j) {
            B[i][j] = R(7);
        }
    }
    CHECK_STATUS(msv_thruster_matrix(&v, B), MSV_OK);
    for (i = 0; i < 6; ++i) {
        for (j = 6; j < MSV_MAX_THRUSTERS; ++j) {
            CHECK(B[i][j] == R(0));
        }
    }
    CHECK_STATUS(msv_thruster_matrix(NULL, B), MSV_E_NULL);
    CHECK_STATUS(msv_thruster_matrix(&v, NULL), MSV_E_NULL);
}

static void test_feasible_min_norm(void)
{
    msv_vehicle v;
    msv_alloc a;
    msv_alloc_out out;
    const msv_real tau[6] = {R(1000), R(-500), R(2000), R(300), R(-800), R(400)};
    double y[6], BBt[36], rhs[6], lam[6], T_ref[8];
    const double tscale = 2000.0;
    unsigned i, j, k;
    test_vehicle(&v);
    CHECK_STATUS(msv_alloc_init(&a, &v, NULL), MSV_OK);
    CHECK(a.n == 8);
    CHECK(a.rank == 6);
    CHECK_STATUS(msv_alloc_run(&a, tau, &out), MSV_OK);
    /* B T = tau (limits off) */
    apply_B(a.B, out.thrust, 8, y);
    for (i = 0; i < 6; ++i) {
        CHECK_NEAR(y[i], tau[i], 256.0 * TEST_EPS * tscale);
        CHECK_NEAR(out.tau_achieved[i], tau[i], 256.0 * TEST_EPS * tscale);
    }
    CHECK(out.sat_mask == 0u);
    CHECK(out.axis_limited == 0u);
    /* minimum norm: T = B' (B B')^-1 tau, solved here independently in double */
    for (i = 0; i < 6; ++i) {
        rhs[i] = (double)tau[i];
        for (j = 0; j < 6; ++j) {
            double s = 0.0;
            for (k = 0; k < 8; ++k) {
                s += (double)a.B[i][k] * (double)a.B[j][k];
            }
            BBt[i * 6 + j] = s;
        }
    }
    CHECK(test_solve(BBt, rhs, lam, 6) == 0);
    for (k = 0; k < 8; ++k) {
        T_ref[k] = 0.0;
        for (i = 0; i < 6; ++i) {
            T_ref[k] += (double)a.B[i][k] * lam[i];
        }
        CHECK_NEAR(out.thrust[k], T_ref[k], 256.0 * TEST_EPS * tscale);
    }
    /* weights: a heavier weight on T7 moves thrust away from it, B T = tau still */
    {
        msv_real wts[8] = {R(1), R(1), R(1), R(1), R(1), R(1), R(10), R(1)};
        msv_alloc aw;
        msv_alloc_out ow;
        CHECK_STATUS(alloc_init_w(&aw, &v, wts), MSV_OK);
        CHECK_STATUS(msv_alloc_run(&aw, tau, &ow), MSV_OK);
        apply_B(aw.B, ow.thrust, 8, y);
        for (i = 0; i < 6; ++i) {
            CHECK_NEAR(y[i], tau[i], 256.0 * TEST_EPS * tscale);
        }
        CHECK(fabs((double)ow.thrust[6]) < fabs((double)out.thrust[6]));
    }
    /* msv_alloc_wrench agrees with B T */
    {
        msv_real w6[6];
        CHECK_STATUS(msv_alloc_wrench(&a, out.thrust, w6), MSV_OK);
        apply_B(a.B, out.thrust, 8, y);
        for (i = 0; i < 6; ++i) {
            CHECK_NEAR(w6[i], y[i], 16.0 * TEST_EPS * tscale);
        }
    }
}

static void test_rank_and_errors(void)
{
    msv_vehicle v;
    msv_alloc a;
    msv_alloc_out out;
    msv_real tau[6] = {0, 0, 0, 0, 0, 0};
    unsigned i;
    /* all thrusters along +x through the origin: rank 1 */
    test_vehicle(&v);
    for (i = 0; i < 8; ++i) {
        v.thruster_pos[i][0] = v.thruster_pos[i][1] = v.thruster_pos[i][2] = R(0);
        v.thruster_dir[i][0] = R(1);
        v.thruster_dir[i][1] = v.thruster_dir[i][2] = R(0);
    }
    CHECK_STATUS(msv_alloc_init(&a, &v, NULL), MSV_E_RANK);
    /* fewer than 6 thrusters can never have rank 6 */
    test_vehicle(&v);
    v.n_thrusters = 5;
    CHECK_STATUS(msv_alloc_init(&a, &v, NULL), MSV_E_RANK);

    test_vehicle(&v);
    CHECK_STATUS(msv_alloc_init(NULL, &v, NULL), MSV_E_NULL);
    CHECK_STATUS(msv_alloc_init(&a, NULL, NULL), MSV_E_NULL);
    {
        msv_real wts[8] = {R(1), R(1), R(1), R(0), R(1), R(1), R(1), R(1)};
        CHECK(alloc_init_w(&a, &v, wts) != MSV_OK); /* weight 0 is invalid */
    }
    v.n_thrusters = 0;
    CHECK_STATUS(msv_alloc_init(&a, &v, NULL), MSV_E_DIM);
    test_vehicle(&v);
    CHECK_STATUS(msv_alloc_init(&a, &v, NULL), MSV_OK);
    CHECK_STATUS(msv_alloc_run(NULL, tau, &out), MSV_E_NULL);
    CHECK_STATUS(msv_alloc_run(&a, NULL, &out), MSV_E_NULL);
    CHECK_STATUS(msv_alloc_run(&a, tau, NULL), MSV_E_NULL);
    tau[2] = R(NAN);
    CHECK_STATUS(msv_alloc_run(&a, tau, &out), MSV_E_NONFINITE);
    {
        msv_alloc z;
        memset(&z, 0, sizeof z);
        tau[2] = R(0);
        CHECK_STATUS(msv_alloc_run(&z, tau, &out), MSV_E_NOT_INIT);
    }
}

static void test_limits(void)
{
    msv_vehicle v;
    msv_alloc a;
    msv_alloc_out out;
    const msv_real tau[6] = {R(20000), 0, 0, 0, 0, 0};
    unsigned i;
    test_vehicle(&v);
    v.use_limits = 1;
    CHECK_STATUS(msv_alloc_init(&a, &v, NULL), MSV_OK);
    CHECK_STATUS(msv_alloc_run(&a, tau, &out), MSV_OK);
    for (i = 0; i < 8; ++i) {
        CHECK(out.thrust[i] <= v.thrust_max[i] && out.thrust[i] >= v.thrust_min[i]);
    }
    /* 20 kN of surge is more than 4 x 872.8 N cos 20deg (the file's limit): the stern
       thrusters saturate */
    CHECK((out.sat_mask & 0x0Fu) == 0x0Fu);
    CHECK((out.axis_limited & 1u) != 0u);
    CHECK((double)out.tau_achieved[0] < 20000.0);
    /* the stern thrusters at their upper limits exactly (the working set's bounds), the
     * others without surge: tau_x = 4 B_0i T_max, exact but for B's rounding (cos 20 deg
     * and the direction's normalisation, a few EPS) and the four-term sum's (3 EPS): 16 EPS
     * relative, with a margin of two */
    for (i = 0; i < 4; ++i) {
        CHECK(out.thrust[i] == v.thrust_max[i]);
    }
    CHECK_NEAR(out.tau_achieved[0], 4.0 * tv_thrust_max[0] * cos(20.0 * TEST_PI / 180.0),
               16.0 * TEST_EPS * 4.0 * tv_thrust_max[0]);
    /* and astern: the four stern thrusters at their lower limits, exactly */
    {
        const msv_real astern[6] = {R(-20000), 0, 0, 0, 0, 0};
        CHECK_STATUS(msv_alloc_run(&a, astern, &out), MSV_OK);
        CHECK((out.sat_mask & 0x0Fu) == 0x0Fu);
        for (i = 0; i < 4; ++i) {
            CHECK(out.thrust[i] == v.thrust_min[i]);
        }
        CHECK_NEAR(out.tau_achieved[0], 4.0 * tv_thrust_min[0] * cos(20.0 * TEST_PI / 180.0),
                   16.0 * TEST_EPS * 4.0 * tv_thrust_max[0]);
    }
}

static void test_faults(void)
{
    msv_vehicle v;
    msv_alloc a;
    msv_alloc_out out;
    const msv_real tau[6] = {R(500), R(300), R(-400), R(100), R(-200), R(150)};
    unsigned lost = 99u, i;
    double y[6];
    test_vehicle(&v);
    CHECK_STATUS(msv_alloc_init(&a, &v, NULL), MSV_OK);
    /* one vertical thruster lost: 7 thrusters still span all 6 DOF */
    CHECK_STATUS(msv_alloc_set_faults(&a, 1u << 4, &lost), MSV_OK);
    CHECK(lost == 0u);
    CHECK(a.rank == 6u);
    CHECK_STATUS(msv_alloc_run(&a, tau, &out), MSV_OK);
    CHECK(out.thrust[4] == R(0));
    apply_B(a.B, out.thrust, 8, y);
    for (i = 0; i < 6; ++i) {
        CHECK_NEAR(y[i], tau[i], 256.0 * TEST_EPS * 500.0);
    }
    /* only T5 left: rank 1, 5 DOF lost, accepted (least squares) */
    CHECK_STATUS(msv_alloc_set_faults(&a, 0xFFu & ~(1u << 4), &lost), MSV_OK);
    CHECK(lost == 5u);
    CHECK(a.rank == 1u);
    CHECK_STATUS(msv_alloc_run(&a, tau, &out), MSV_OK);
    for (i = 0; i < 8; ++i) {
        if (i != 4) {
            CHECK(out.thrust[i] == R(0));
        }
    }
    /* least squares on one column b: T5 = b' tau / b' b, b = (0 0 1 1.4 -0.8 0) */
    CHECK_NEAR(out.thrust[4], (-400.0 + 1.4 * 100.0 + 0.8 * 200.0) / (1.0 + 1.96 + 0.64),
               256.0 * TEST_EPS * 500.0);
    /* clearing the faults restores the full allocator */
    CHECK_STATUS(msv_alloc_set_faults(&a, 0u, NULL), MSV_OK);
    CHECK(a.rank == 6u);
    CHECK_STATUS(msv_alloc_set_faults(NULL, 0u, NULL), MSV_E_NULL);
}

int main(void)
{
    test_thruster_matrix();
    test_feasible_min_norm();
    test_rank_and_errors();
    test_limits();
    test_faults();
    return check_report("test_alloc");
}
