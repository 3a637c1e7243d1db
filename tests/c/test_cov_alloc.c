/* Coverage of thruster allocation: argument and state checks, weights, limit validation,
 * the redistribution passes (by hand on a six-thruster "cross" layout), fault masks with
 * rank loss, overflow to a non-finite thrust, and the final clip. */
#include "test_vehicle.h"

/* Largest finite msv_real. */
#define MAX_REAL (sizeof(msv_real) == sizeof(float) ? (double)FLT_MAX : DBL_MAX)

static void test_thruster_matrix_errors(void)
{
    msv_vehicle v;
    msv_real B[6][MSV_MAX_THRUSTERS];
    test_vehicle(&v);
    CHECK_STATUS(msv_thruster_matrix(NULL, B), MSV_E_NULL);
    CHECK_STATUS(msv_thruster_matrix(&v, NULL), MSV_E_NULL);
    v.n_thrusters = 0u;
    CHECK_STATUS(msv_thruster_matrix(&v, B), MSV_E_DIM);
    v.n_thrusters = (unsigned)MSV_MAX_THRUSTERS + 1u;
    CHECK_STATUS(msv_thruster_matrix(&v, B), MSV_E_DIM);
    test_vehicle(&v);
    v.thruster_dir[2][1] = R(NAN);
    CHECK_STATUS(msv_thruster_matrix(&v, B), MSV_E_NONFINITE);
    test_vehicle(&v);
    v.thruster_pos[5][0] = R(INFINITY);
    CHECK_STATUS(msv_thruster_matrix(&v, B), MSV_E_NONFINITE);
    test_vehicle(&v);
    v.thruster_dir[6][0] = v.thruster_dir[6][1] = v.thruster_dir[6][2] = R(0);
    CHECK_STATUS(msv_thruster_matrix(&v, B), MSV_E_DIRECTION);
    /* the cross layout, by hand (directions are not normalised by the caller: scale 3) */
    cross_vehicle(&v, 0.5, 100.0);
    v.thruster_dir[0][0] = R(3);
    CHECK_STATUS(msv_thruster_matrix(&v, B), MSV_OK);
    CHECK_NEAR(B[0][0], 1.0, 4.0 * TEST_EPS);
    CHECK_NEAR(B[5][0], -0.5, 4.0 * TEST_EPS);
    CHECK_NEAR(B[5][1], 0.5, 4.0 * TEST_EPS);
    CHECK_NEAR(B[3][2], -0.5, 4.0 * TEST_EPS);
    CHECK_NEAR(B[4][4], -0.5, 4.0 * TEST_EPS);
    CHECK(B[0][6] == R(0) && B[5][7] == R(0));
}

static void test_init_errors_and_weights(void)
{
    msv_vehicle v;
    msv_alloc a, b, pristine;
    msv_real w[MSV_MAX_THRUSTERS];
    unsigned i, j;
    test_vehicle(&v);
    for (i = 0; i < (unsigned)MSV_MAX_THRUSTERS; ++i) {
        w[i] = R(1);
    }
    memset(&a, 0x3C, sizeof a);
    pristine = a;
    CHECK_STATUS(alloc_init_w(NULL, &v, w), MSV_E_NULL);
    CHECK_STATUS(alloc_init_w(&a, NULL, w), MSV_E_NULL);
    w[3] = R(NAN);
    CHECK_STATUS(alloc_init_w(&a, &v, w), MSV_E_NONFINITE);
    w[3] = R(0);
    CHECK_STATUS(alloc_init_w(&a, &v, w), MSV_E_PARAM);
    w[3] = R(-1);
    CHECK_STATUS(alloc_init_w(&a, &v, w), MSV_E_PARAM);
    w[3] = R(1);
    v.thruster_dir[1][0] = v.thruster_dir[1][1] = v.thruster_dir[1][2] = R(0);
    CHECK_STATUS(alloc_init_w(&a, &v, w), MSV_E_DIRECTION);
    /* limits are validated by the allocator itself (it does not call msv_vehicle_check) */
    test_vehicle(&v);
    v.use_limits = 1;
    v.thrust_min[4] = R(NAN);
    CHECK_STATUS(alloc_init_w(&a, &v, w), MSV_E_NONFINITE);
    test_vehicle(&v);
    v.use_limits = 1;
    v.thrust_max[4] = R(INFINITY);
    CHECK_STATUS(alloc_init_w(&a, &v, w), MSV_E_NONFINITE);
    test_vehicle(&v);
    v.use_limits = 1;
    v.thrust_min[0] = R(1);
    CHECK_STATUS(alloc_init_w(&a, &v, w), MSV_E_LIMITS);
    test_vehicle(&v);
    v.use_limits = 1;
    v.thrust_max[0] = R(-1);
    CHECK_STATUS(alloc_init_w(&a, &v, w), MSV_E_LIMITS);
    test_vehicle(&v);
    v.use_limits = 1;
    v.thrust_min[7] = v.thrust_max[7] = R(0);
    CHECK_STATUS(alloc_init_w(&a, &v, w), MSV_E_LIMITS);
    /* five thrusters cannot span six DOF */
    test_vehicle(&v);
    v.n_thrusters = 5u;
    CHECK_STATUS(alloc_init_w(&a, &v, w), MSV_E_RANK);
    /* nothing was written by any failed init */
    CHECK(memcmp(&a, &pristine, sizeof a) == 0);

    /* weights = NULL is the same as all ones */
    test_vehicle(&v);
    CHECK_STATUS(msv_alloc_init(&a, &v, NULL), MSV_OK);
    CHECK_STATUS(alloc_init_w(&b, &v, w), MSV_OK);
    for (i = 0; i < (unsigned)MSV_MAX_THRUSTERS; ++i) {
        CHECK(a.weight[i] == R(1));
        for (j = 0; j < 6; ++j) {
            CHECK(a.pinv[i][j] == b.pinv[i][j]);
        }
    }
    /* six thrusters of rank 6: B is square and B_W^+ = B^-1 whatever the weights */
    cross_vehicle(&v, 0.5, 100.0);
    v.n_thrusters = 6u;
    w[0] = R(4);
    CHECK_STATUS(alloc_init_w(&a, &v, w), MSV_OK);
    {
        msv_real tau[6] = {0};
        msv_alloc_out out;
        tau[0] = R(10);
        CHECK_STATUS(msv_alloc_run(&a, tau, &out), MSV_OK);
        /* rows x and N: T0 + T1 = X, a (T1 - T0) = 0 -> X/2 each */
        CHECK_NEAR(out.thrust[0], 5.0, 64.0 * TEST_EPS * 10.0);
        CHECK_NEAR(out.thrust[1], 5.0, 64.0 * TEST_EPS * 10.0);
        /* roll only: T2 + T3 = 0, a (T3 - T2) = K -> T2,3 = -+K/(2a) */
        tau[0] = R(0);
        tau[3] = R(2);
        CHECK_STATUS(msv_alloc_run(&a, tau, &out), MSV_OK);
        CHECK_NEAR(out.thrust[2], -2.0, 64.0 * TEST_EPS * 10.0);
        CHECK_NEAR(out.thrust[3], 2.0, 64.0 * TEST_EPS * 10.0);
        CHECK(out.axis_limited == 0u && out.sat_mask == 0u);
    }
    /* weights do change a redundant allocation: the 8-thruster vehicle, surge only */
    test_vehicle(&v);
    for (i = 0; i < (unsigned)MSV_MAX_THRUSTERS; ++i) {
        w[i] = R(1);
    }
    CHECK_STATUS(alloc_init_w(&b, &v, w), MSV_OK);
    w[0] = R(100);
    CHECK_STATUS(alloc_init_w(&a, &v, w), MSV_OK);
    {
        msv_real tau[6] = {0};
        msv_alloc_out oa, ob;
        tau[0] = R(1000);
        CHECK_STATUS(msv_alloc_run(&a, tau, &oa), MSV_OK);
        CHECK_STATUS(msv_alloc_run(&b, tau, &ob), MSV_OK);
        /* the heavily weighted thruster works less; both meet the command */
        CHECK(fabs((double)oa.thrust[0]) < fabs((double)ob.thrust[0]));
        for (j = 0; j < 6; ++j) {
            CHECK_NEAR(oa.tau_achieved[j], tau[j], 1e3 * TEST_EPS * 1000.0);
        }
    }
}

static void test_faults_and_errors(void)
{
    msv_vehicle v;
    msv_alloc a, z, before;
    msv_alloc_out out;
    msv_real tau[6] = {0}, T[MSV_MAX_THRUSTERS] = {0}, y[6];
    unsigned lost = 99u, i;
    memset(&z, 0, sizeof z); /* never initialised */
    cross_vehicle(&v, 0.5, 100.0);
    CHECK_STATUS(msv_alloc_init(&a, &v, NULL), MSV_OK);
    CHECK(a.rank == 6u);

    CHECK_STATUS(msv_alloc_set_faults(NULL, 0u, &lost), MSV_E_NULL);
    CHECK_STATUS(msv_alloc_set_faults(&z, 0u, &lost), MSV_E_NOT_INIT);
    before = a;
    CHECK_STATUS(msv_alloc_set_faults(&a, 1u << 6, &lost), MSV_E_DIM); /* only 6 thrusters */
    CHECK(memcmp(&before, &a, sizeof a) == 0 && lost == 99u);
    /* one failed thruster of a square layout loses one DOF; lost_dof may be NULL */
    CHECK_STATUS(msv_alloc_set_faults(&a, 1u << 5, NULL), MSV_OK);
    CHECK(a.rank == 5u && a.fault_mask == (1u << 5));
    CHECK_STATUS(msv_alloc_set_faults(&a, 1u << 5, &lost), MSV_OK);
    CHECK(lost == 1u);
    /* least squares: heave Z and pitch M now come from thruster 4 alone (column
     * [0 0 1 0 -a 0]): T4 = (Z - a M) / (1 + a^2) */
    tau[2] = R(10);
    tau[4] = R(2);
    CHECK_STATUS(msv_alloc_run(&a, tau, &out), MSV_OK);
    CHECK_NEAR(out.thrust[4], (10.0 - 0.5 * 2.0) / 1.25, 64.0 * TEST_EPS * 10.0);
    CHECK(out.thrust[5] == R(0));
    CHECK(out.axis_limited == ((1u << 2) | (1u << 4)));
    /* every thruster failed: an error, the mask applied all the same (rank 0, all DOF
     * lost), and every allocation refused with every result zero (alloc.h) */
    CHECK_STATUS(msv_alloc_set_faults(&a, 0x3Fu, &lost), MSV_E_NO_THRUST);
    CHECK(lost == 6u && a.rank == 0u && a.fault_mask == 0x3Fu && a.lost_axis_mask == 0x3Fu);
    memset(&out, 0x55, sizeof out);
    CHECK_STATUS(msv_alloc_run(&a, tau, &out), MSV_E_NO_THRUST);
    CHECK(test_maxabs(out.thrust, MSV_MAX_THRUSTERS) == 0.0);
    CHECK(test_maxabs(out.tau_achieved, 6) == 0.0);
    CHECK(out.sat_mask == 0u && out.axis_limited == 0u && out.iterations == 0u &&
          out.capped == 0);
    /* clearing the mask restores rank 6 */
    CHECK_STATUS(msv_alloc_set_faults(&a, 0u, &lost), MSV_OK);
    CHECK(lost == 0u && a.rank == 6u);

    /* alloc_run argument and state checks: out is cleared before anything else */
    CHECK_STATUS(msv_alloc_run(NULL, tau, &out), MSV_E_NULL);
    CHECK_STATUS(msv_alloc_run(&a, NULL, &out), MSV_E_NULL);
    CHECK_STATUS(msv_alloc_run(&a, tau, NULL), MSV_E_NULL);
    memset(&out, 0x7F, sizeof out);
    CHECK_STATUS(msv_alloc_run(&z, tau, &out), MSV_E_NOT_INIT);
    CHECK(test_maxabs(out.thrust, MSV_MAX_THRUSTERS) == 0.0 && out.sat_mask == 0u);
    tau[1] = R(NAN);
    CHECK_STATUS(msv_alloc_run(&a, tau, &out), MSV_E_NONFINITE);
    tau[1] = R(0);

    /* alloc_wrench */
    CHECK_STATUS(msv_alloc_wrench(NULL, T, y), MSV_E_NULL);
    CHECK_STATUS(msv_alloc_wrench(&a, NULL, y), MSV_E_NULL);
    CHECK_STATUS(msv_alloc_wrench(&a, T, NULL), MSV_E_NULL);
    CHECK_STATUS(msv_alloc_wrench(&z, T, y), MSV_E_NOT_INIT);
    T[3] = R(INFINITY);
    CHECK_STATUS(msv_alloc_wrench(&a, T, y), MSV_E_NONFINITE);
    for (i = 0; i < 6u; ++i) {
        T[i] = R(i + 1);
    }
    CHECK_STATUS(msv_alloc_wrench(&a, T, y), MSV_OK);
    /* B T of the cross layout: X = T0 + T1, Y = T2 + T3, Z = T4 + T5, K = a (T3 - T2),
     * M = a (T5 - T4), N = a (T1 - T0) */
    CHECK_NEAR(y[0], 3.0, 4.0 * TEST_EPS * 3.0);
    CHECK_NEAR(y[1], 7.0, 4.0 * TEST_EPS * 7.0);
    CHECK_NEAR(y[2], 11.0, 4.0 * TEST_EPS * 11.0);
    CHECK_NEAR(y[3], 0.5, 4.0 * TEST_EPS * 2.0);
    CHECK_NEAR(y[4], 0.5, 4.0 * TEST_EPS * 2.0);
    CHECK_NEAR(y[5], 0.5, 4.0 * TEST_EPS * 2.0);
}

static void test_redistribution(void)
{
    const double a = 0.5, L = 10.0;
    msv_vehicle v;
    msv_alloc al;
    msv_alloc_out out;
    msv_real tau[6] = {0};
    double t0;
    cross_vehicle(&v, a, L);
    v.use_limits = 1;
    CHECK_STATUS(msv_alloc_init(&al, &v, NULL), MSV_OK);

    /* X = 12, N = 2: unconstrained T0 = 4, T1 = 8 are within +-10: no saturation */
    tau[0] = R(12);
    tau[5] = R(2);
    CHECK_STATUS(msv_alloc_run(&al, tau, &out), MSV_OK);
    CHECK_NEAR(out.thrust[0], 4.0, 64.0 * TEST_EPS * L);
    CHECK_NEAR(out.thrust[1], 8.0, 64.0 * TEST_EPS * L);
    CHECK(out.sat_mask == 0u && out.axis_limited == 0u);

    /* X = 12, N = 5: T1 = 11 > 10 is fixed at 10 and the rest (X - 10, 0, 0, 0, 0,
     * N - a 10) goes to the free thrusters: only T0 (column [1 0 0 0 0 -a]) acts on those
     * rows, least squares T0 = ((X - 10) - a (N - 10 a)) / (1 + a^2) = 2 / 1.25 = 1.6 */
    tau[5] = R(5);
    CHECK_STATUS(msv_alloc_run(&al, tau, &out), MSV_OK);
    t0 = ((12.0 - L) - a * (5.0 - a * L)) / (1.0 + a * a);
    CHECK_NEAR(out.thrust[1], L, 0.0);
    CHECK_NEAR(out.thrust[0], t0, 64.0 * TEST_EPS * L);
    CHECK(out.sat_mask == (1u << 1));
    CHECK(out.axis_limited == ((1u << 0) | (1u << 5)));
    CHECK_NEAR(out.tau_achieved[0], t0 + L, 64.0 * TEST_EPS * L);
    CHECK_NEAR(out.tau_achieved[5], a * (L - t0), 64.0 * TEST_EPS * L);

    /* the same on the lower limit: X = -12, N = -5 -> T1 = -10, T0 = -1.6 */
    tau[0] = R(-12);
    tau[5] = R(-5);
    CHECK_STATUS(msv_alloc_run(&al, tau, &out), MSV_OK);
    CHECK_NEAR(out.thrust[1], -L, 0.0);
    CHECK_NEAR(out.thrust[0], -t0, 64.0 * TEST_EPS * L);
    CHECK(out.sat_mask == (1u << 1));

    /* only thrusters 0 and 1 healthy, both beyond opposite limits (N = 20: T0 = -20,
     * T1 = 20): both fixed in the first pass, nothing left to redistribute */
    CHECK_STATUS(msv_alloc_set_faults(&al, 0x3Cu, NULL), MSV_OK);
    tau[0] = R(0);
    tau[5] = R(20);
    CHECK_STATUS(msv_alloc_run(&al, tau, &out), MSV_OK);
    CHECK_NEAR(out.thrust[0], -L, 0.0);
    CHECK_NEAR(out.thrust[1], L, 0.0);
    CHECK(test_maxabs(&out.thrust[2], 6) == 0.0);
    CHECK(out.sat_mask == 0x3u);
    CHECK_NEAR(out.tau_achieved[5], 2.0 * a * L, 64.0 * TEST_EPS * L);
}

static void test_nonfinite_and_stale_state(void)
{
    msv_vehicle v;
    msv_alloc al;
    msv_alloc_out out;
    msv_real tau[6] = {0};
    unsigned i;
    /* a finite command whose allocation overflows: N = 0.75 MAX with a = 0.25 gives
     * |T0| = |T1| = N / (2 a) = 1.5 MAX: MSV_E_NONFINITE and zero thrust */
    cross_vehicle(&v, 0.25, 1.0);
    CHECK_STATUS(msv_alloc_init(&al, &v, NULL), MSV_OK);
    tau[5] = R(0.75 * MAX_REAL);
    CHECK_STATUS(msv_alloc_run(&al, tau, &out), MSV_E_NONFINITE);
    CHECK(test_maxabs(out.thrust, MSV_MAX_THRUSTERS) == 0.0);
    CHECK(out.sat_mask == 0u);

    /* The final clip. msv_alloc is caller-owned: a fault mask written directly (without
     * msv_alloc_set_faults) leaves the pseudo-inverse stale, so the failed thrusters 0
     * and 1 get T0 = X/2 - N/(2a) = -3, T1 = X/2 + N/(2a) = 5 from it (X = 2, N = 4)
     * while the healthy ones are within their limits (no redistribution pass). The clip
     * still bounds them and the fault mask still forces them to 0. */
    cross_vehicle(&v, 0.5, 100.0);
    v.use_limits = 1;
    v.thrust_min[0] = v.thrust_min[1] = R(-1);
    v.thrust_max[0] = v.thrust_max[1] = R(1);
    CHECK_STATUS(msv_alloc_init(&al, &v, NULL), MSV_OK);
    al.fault_mask = 0x3u;
    tau[0] = R(2);
    tau[1] = R(6);
    tau[5] = R(4);
    CHECK_STATUS(msv_alloc_run(&al, tau, &out), MSV_OK);
    CHECK(out.thrust[0] == R(0) && out.thrust[1] == R(0));
    CHECK_NEAR(out.thrust[2], 3.0, 64.0 * TEST_EPS * 10.0);
    CHECK_NEAR(out.thrust[3], 3.0, 64.0 * TEST_EPS * 10.0);
    for (i = 0; i < 6u; ++i) {
        CHECK(out.thrust[i] >= v.thrust_min[i] && out.thrust[i] <= v.thrust_max[i]);
    }
    CHECK(out.axis_limited == ((1u << 0) | (1u << 5)));
}

int main(void)
{
    test_thruster_matrix_errors();
    test_init_errors_and_weights();
    test_faults_and_errors();
    test_redistribution();
    test_nonfinite_and_stale_state();
    return check_report("test_cov_alloc");
}
