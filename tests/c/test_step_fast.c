/* The single-validation step (issue 9): the law from the block-structured kinematics
 * equals the law from the full J^-1 and J_dot matrices; each input array is still checked;
 * finite inputs whose sum overflows are not refused; the pre-filters on some axes only;
 * init fills the object in place, the same bytes from any prior contents. */
#include "test_vehicle.h"

#define MAX_REAL (sizeof(msv_real) == sizeof(float) ? (double)FLT_MAX : DBL_MAX)

static void base_config(msv_ctrl_config *cfg, msv_ctrl_kind kind)
{
    CHECK_STATUS(msv_ctrl_config_default(cfg), MSV_OK);
    test_vehicle(&cfg->vehicle);
    cfg->kind = kind;
}

/* msv_mpc_wrench (J_dot nu and J^-1 without the matrices) against the same law formed in
 * double from the public matrices msv_model_J_dot and msv_model_J_inv */
static void test_law_matches_the_matrices(void)
{
    msv_vehicle v;
    msv_real M[6][6], Jd[6][6], Ji[6][6], tau[6];
    test_rng g = {12345u};
    unsigned k, i, j;
    test_vehicle(&v);
    CHECK_STATUS(msv_model_mass_matrix(&v, M), MSV_OK);
    for (k = 0; k < 200u; ++k) {
        msv_real eta[6], nu[6], a[6], n[6], w[6];
        double rhs[6], nud[6], scale = 0.0;
        test_fill(&g, eta, 3, -100.0, 100.0);
        test_fill(&g, &eta[3], 3, -1.4, 1.4);
        test_fill(&g, nu, 3, -3.0, 3.0);
        test_fill(&g, &nu[3], 3, -0.8, 0.8);
        test_fill(&g, a, 6, -0.5, 0.5);
        test_fill(&g, n, 6, -1e3, 1e3);
        test_fill(&g, w, 6, -1e3, 1e3);
        CHECK_STATUS(msv_mpc_wrench(M, eta, nu, a, n, w, tau), MSV_OK);
        CHECK_STATUS(msv_model_J_dot(eta, nu, Jd), MSV_OK);
        CHECK_STATUS(msv_model_J_inv(eta, Ji), MSV_OK);
        for (i = 0; i < 6; ++i) {
            double s = (double)a[i];
            for (j = 0; j < 6; ++j) {
                s -= (double)Jd[i][j] * (double)nu[j];
            }
            rhs[i] = s;
        }
        for (i = 0; i < 6; ++i) {
            nud[i] = 0.0;
            for (j = 0; j < 6; ++j) {
                nud[i] += (double)Ji[i][j] * rhs[j];
            }
        }
        for (i = 0; i < 6; ++i) {
            double want = (double)n[i] - (double)w[i];
            for (j = 0; j < 6; ++j) {
                want += (double)M[i][j] * nud[j];
                scale += fabs((double)M[i][j] * nud[j]);
            }
            scale += fabs((double)n[i]) + fabs((double)w[i]);
            /* a few roundings of the kinematics (|T|, 1/cos(theta)^2 <= 35 at 1.4 rad) and
             * of the 6-term products */
            CHECK_NEAR(tau[i], want, 512.0 * TEST_EPS * scale);
        }
    }
}

/* each array of the input is checked on its own, and nothing else refuses finite data */
static void test_each_input_checked_once(void)
{
    msv_ctrl_config cfg;
    msv_ctrl c, before;
    msv_ctrl_input in;
    msv_ctrl_output out;
    unsigned arr, k;
    base_config(&cfg, MSV_CTRL_DOB_MPC);
    CHECK_STATUS(msv_ctrl_init(&c, &cfg), MSV_OK);
    for (arr = 0; arr < 5u; ++arr) {
        msv_real *x[5];
        memset(&in, 0, sizeof in);
        x[0] = in.eta;
        x[1] = in.nu;
        x[2] = in.eta_r;
        x[3] = in.eta_dot_r;
        x[4] = in.eta_ddot_r;
        x[arr][arr] = R(arr % 2u ? NAN : INFINITY);
        before = c;
        before.reprime = 1;
        memset(&out, 0x55, sizeof out);
        CHECK_STATUS(msv_ctrl_step(&c, &in, &out), MSV_E_NONFINITE);
        CHECK(memcmp(&before, &c, sizeof c) == 0);
        for (k = 0; k < (unsigned)MSV_MAX_THRUSTERS; ++k) {
            CHECK(out.thrust[k] == R(0));
        }
        CHECK(test_maxabs(out.tau_cmd, 6) == 0.0 && out.status == MSV_E_NONFINITE);
    }
    /* finite values whose sum overflows are finite: the reference's rate and acceleration at
     * 0.6 MAX (not range-checked, unlike the poses) are accepted by the input check (the law
     * then overflows: NONFINITE later) */
    memset(&in, 0, sizeof in);
    in.eta_ddot_r[0] = R(0.6 * MAX_REAL);
    in.eta_dot_r[0] = R(0.6 * MAX_REAL);
    in.eta[1] = R(1);
    CHECK_STATUS(msv_ctrl_step(&c, &in, &out), MSV_E_NONFINITE);
    /* ... and a wrench of finite components whose sum overflows is allocated: surge and
     * sway at 0.6 MAX each on a unit-mass cross of six thrusters */
    {
        msv_ctrl_config x;
        msv_ctrl d;
        unsigned i;
        static const double pos[6][3] = {{0, 1, 0}, {0, -1, 0}, {0, 0, 1},
                                         {0, 0, -1}, {1, 0, 0}, {-1, 0, 0}};
        base_config(&x, MSV_CTRL_DOB_MPC);
        memset(&x.vehicle, 0, sizeof x.vehicle);
        x.vehicle.mass = R(1);
        for (i = 0; i < 3; ++i) {
            x.vehicle.inertia_cg[i][i] = R(1);
        }
        x.vehicle.n_thrusters = 6u;
        for (i = 0; i < 6u; ++i) {
            x.vehicle.thruster_pos[i][0] = R(pos[i][0]);
            x.vehicle.thruster_pos[i][1] = R(pos[i][1]);
            x.vehicle.thruster_pos[i][2] = R(pos[i][2]);
            x.vehicle.thruster_dir[i][i / 2u] = R(1);
        }
        CHECK_STATUS(msv_ctrl_init(&d, &x), MSV_OK);
        memset(&in, 0, sizeof in);
        in.eta_ddot_r[0] = R(0.6 * MAX_REAL);
        in.eta_ddot_r[1] = R(0.6 * MAX_REAL);
        CHECK_STATUS(msv_ctrl_step(&d, &in, &out), MSV_OK);
        CHECK_NEAR(out.tau_cmd[0], 0.6 * MAX_REAL, 8.0 * TEST_EPS * MAX_REAL);
        CHECK_NEAR(out.tau_achieved[1], 0.6 * MAX_REAL, 8.0 * TEST_EPS * MAX_REAL);
    }
    /* step(c, in, NULL): uninitialised and NULL controllers are left alone */
    memset(&before, 0, sizeof before);
    CHECK_STATUS(msv_ctrl_step(&before, &in, NULL), MSV_E_NULL);
    CHECK(before.reprime == 0);
    CHECK_STATUS(msv_ctrl_step(NULL, &in, NULL), MSV_E_NULL);
}

/* the velocity pre-filter on two axes only: those follow nu_f + phi (nu_f - nu), the
 * others are the measurement; the pose is the measurement (no pose filter) */
static void test_velocity_filter_on_some_axes(void)
{
    msv_ctrl_config cfg;
    msv_ctrl c;
    msv_ctrl_input in;
    msv_ctrl_output out;
    double phi;
    unsigned j;
    base_config(&cfg, MSV_CTRL_DOB_MPC);
    cfg.velocity_filter_bandwidth[1] = R(4);
    cfg.velocity_filter_bandwidth[5] = R(4);
    CHECK_STATUS(msv_ctrl_init(&c, &cfg), MSV_OK);
    phi = exp(-4.0 * (double)cfg.dt);
    memset(&in, 0, sizeof in);
    for (j = 0; j < 6; ++j) {
        in.nu[j] = R(0.1);
    }
    CHECK_STATUS(msv_ctrl_step(&c, &in, &out), MSV_OK); /* re-prime: the measurement */
    for (j = 0; j < 6; ++j) {
        in.nu[j] = R(0.3);
        in.eta[j] = R(0.01 * (double)j);
    }
    CHECK_STATUS(msv_ctrl_step(&c, &in, &out), MSV_OK);
    for (j = 0; j < 6; ++j) {
        const double want = (j == 1u || j == 5u) ? 0.3 + phi * (0.1 - 0.3) : 0.3;
        CHECK_NEAR(out.nu_used[j], want, 8.0 * TEST_EPS);
        CHECK(out.eta_used[j] == in.eta[j]);
    }
}

/* init writes every byte of the object (padding too) on success, whatever was there, and
 * nothing on failure */
static void test_init_in_place(void)
{
    msv_ctrl_config cfg;
    msv_ctrl a, b, keep;
    base_config(&cfg, MSV_CTRL_DOB_SMC);
    cfg.pose_filter_gain[3] = R(2);
    memset(&a, 0x11, sizeof a);
    memset(&b, 0xEE, sizeof b);
    CHECK_STATUS(msv_ctrl_init(&a, &cfg), MSV_OK);
    CHECK_STATUS(msv_ctrl_init(&b, &cfg), MSV_OK);
    CHECK(memcmp(&a, &b, sizeof a) == 0);
    keep = a;
    cfg.observer_bandwidth[2] = R(0);
    CHECK_STATUS(msv_ctrl_init(&a, &cfg), MSV_E_BANDWIDTH);
    cfg.observer_bandwidth[2] = R(70);
    cfg.observer_order = 3u;
    CHECK_STATUS(msv_ctrl_init(&a, &cfg), MSV_E_PARAM);
    CHECK(memcmp(&a, &keep, sizeof a) == 0);
}

int main(void)
{
    test_law_matches_the_matrices();
    test_each_input_checked_once();
    test_velocity_filter_on_some_axes();
    test_init_in_place();
    return check_report("test_step_fast");
}
