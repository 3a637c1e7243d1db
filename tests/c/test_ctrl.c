/* The controller object (ctrl.h): validation, the first DOB-MPC step by hand, error
 * behaviour (zero thrust, state untouched) and independence of two controllers. */
#include "test_vehicle.h"

static void base_config(msv_ctrl_config *cfg)
{
    CHECK_STATUS(msv_ctrl_config_default(cfg), MSV_OK);
    test_vehicle(&cfg->vehicle);
}

static void test_defaults(void)
{
    msv_ctrl_config cfg;
    unsigned i;
    CHECK_STATUS(msv_ctrl_config_default(NULL), MSV_E_NULL);
    CHECK_STATUS(msv_ctrl_config_default(&cfg), MSV_OK);
    /* the letter's settings */
    CHECK(cfg.kind == MSV_CTRL_DOB_MPC);
    CHECK_NEAR(cfg.dt, 0.05, 4.0 * TEST_EPS);
    CHECK_NEAR(cfg.Tp, 2.0, 4.0 * TEST_EPS);
    CHECK(cfg.rc == 0u);
    for (i = 0; i < 6; ++i) {
        CHECK_NEAR(cfg.observer_bandwidth[i], 70.0, 4.0 * TEST_EPS * 70.0);
    }
    for (i = 0; i < MSV_MAX_THRUSTERS; ++i) {
        CHECK(cfg.alloc_weight[i] == R(1));
    }
    CHECK_NEAR(cfg.k_i, 50.0, 4.0 * TEST_EPS * 50.0);
    CHECK_NEAR(cfg.c_s, 5.0, 4.0 * TEST_EPS * 5.0);
    CHECK_NEAR(cfg.k_s, 0.5, 4.0 * TEST_EPS);
    CHECK(cfg.boundary_layer == R(0));
    /* the vehicle is zeroed: init must refuse it */
    CHECK(cfg.vehicle.mass == R(0) && cfg.vehicle.n_thrusters == 0u);
}

static void test_init_validation(void)
{
    msv_ctrl_config cfg;
    msv_ctrl c;
    msv_ctrl_config_default(&cfg);
    CHECK(msv_ctrl_init(&c, &cfg) != MSV_OK); /* default vehicle is empty */
    base_config(&cfg);
    CHECK_STATUS(msv_ctrl_init(&c, &cfg), MSV_OK);
    CHECK_STATUS(msv_ctrl_init(NULL, &cfg), MSV_E_NULL);
    CHECK_STATUS(msv_ctrl_init(&c, NULL), MSV_E_NULL);

    base_config(&cfg);
    cfg.dt = R(0);
    CHECK_STATUS(msv_ctrl_init(&c, &cfg), MSV_E_DT);
    cfg.dt = R(-0.05);
    CHECK_STATUS(msv_ctrl_init(&c, &cfg), MSV_E_DT);

    base_config(&cfg);
    cfg.Tp = R(0);
    CHECK_STATUS(msv_ctrl_init(&c, &cfg), MSV_E_HORIZON);
    cfg.Tp = R(-2);
    CHECK_STATUS(msv_ctrl_init(&c, &cfg), MSV_E_HORIZON);

    base_config(&cfg);
    cfg.observer_bandwidth[5] = R(0);
    CHECK_STATUS(msv_ctrl_init(&c, &cfg), MSV_E_BANDWIDTH);
    cfg.observer_bandwidth[5] = R(-70);
    CHECK_STATUS(msv_ctrl_init(&c, &cfg), MSV_E_BANDWIDTH);

    /* NaN anywhere in the configuration */
    base_config(&cfg);
    cfg.dt = R(NAN);
    CHECK_STATUS(msv_ctrl_init(&c, &cfg), MSV_E_NONFINITE);
    base_config(&cfg);
    cfg.Tp = R(NAN);
    CHECK_STATUS(msv_ctrl_init(&c, &cfg), MSV_E_NONFINITE);
    base_config(&cfg);
    cfg.observer_bandwidth[2] = R(NAN);
    CHECK_STATUS(msv_ctrl_init(&c, &cfg), MSV_E_NONFINITE);
    base_config(&cfg);
    cfg.vehicle.d_lin[1] = R(NAN);
    CHECK_STATUS(msv_ctrl_init(&c, &cfg), MSV_E_NONFINITE);
    base_config(&cfg);
    cfg.vehicle.mass = R(INFINITY);
    CHECK_STATUS(msv_ctrl_init(&c, &cfg), MSV_E_NONFINITE);

    base_config(&cfg);
    cfg.vehicle.added_mass[1][1] = R(-3.0 * TV_MASS); /* M22 < 0 */
    CHECK_STATUS(msv_ctrl_init(&c, &cfg), MSV_E_NOT_SPD);

    base_config(&cfg);
    cfg.vehicle.n_thrusters = 0;
    CHECK_STATUS(msv_ctrl_init(&c, &cfg), MSV_E_DIM);
    cfg.vehicle.n_thrusters = MSV_MAX_THRUSTERS + 1;
    CHECK_STATUS(msv_ctrl_init(&c, &cfg), MSV_E_DIM);

    base_config(&cfg);
    cfg.kind = (msv_ctrl_kind)7;
    CHECK_STATUS(msv_ctrl_init(&c, &cfg), MSV_E_KIND);

    base_config(&cfg);
    cfg.rc = 1;
    CHECK_STATUS(msv_ctrl_init(&c, &cfg), MSV_E_PARAM);

    /* rank-deficient thruster layout */
    base_config(&cfg);
    {
        unsigned i;
        for (i = 0; i < 8; ++i) {
            cfg.vehicle.thruster_dir[i][0] = R(0);
            cfg.vehicle.thruster_dir[i][1] = R(0);
            cfg.vehicle.thruster_dir[i][2] = R(1);
        }
    }
    CHECK_STATUS(msv_ctrl_init(&c, &cfg), MSV_E_RANK);
}

/* At rest on the reference: zero command. One step with a position error e:
 * W_hat = 0 on the first step, J = I, nu = 0, g = 0, so tau = -k0 M e. */
static void test_first_step_by_hand(void)
{
    msv_ctrl_config cfg;
    msv_ctrl c;
    msv_ctrl_input in;
    msv_ctrl_output out;
    double Mh[6][6];
    const double k0 = 10.0 / (3.0 * 2.0 * 2.0);
    const double e[6] = {0.5, -0.3, 0.2, 0.02, -0.01, 0.05};
    double scale = 0.0, y[6];
    unsigned i, j;
    base_config(&cfg);
    tv_mass_matrix(Mh);
    CHECK_STATUS(msv_ctrl_init(&c, &cfg), MSV_OK);
    memset(&in, 0, sizeof in);
    CHECK_STATUS(msv_ctrl_step(&c, &in, &out), MSV_OK);
    CHECK(out.status == MSV_OK);
    for (i = 0; i < 8; ++i) {
        CHECK_NEAR(out.thrust[i], 0.0, 1e-9);
    }
    CHECK_STATUS(msv_ctrl_reset(&c), MSV_OK);
    /* the error is eta - eta_r; eta = 0 keeps J = I and g = 0 */
    for (i = 0; i < 6; ++i) {
        in.eta_r[i] = R(-e[i]);
    }
    CHECK_STATUS(msv_ctrl_step(&c, &in, &out), MSV_OK);
    for (i = 0; i < 6; ++i) {
        double want = 0.0;
        for (j = 0; j < 6; ++j) {
            want -= k0 * Mh[i][j] * e[j];
            scale += fabs(k0 * Mh[i][j] * e[j]);
        }
        CHECK_NEAR(out.tau_cmd[i], want, 64.0 * TEST_EPS * scale);
        CHECK_NEAR(out.w_hat[i], 0.0, 0.0);
        /* limits off and B of full rank: the wrench is achieved */
        CHECK_NEAR(out.tau_achieved[i], out.tau_cmd[i], 1024.0 * TEST_EPS * scale);
    }
    CHECK(out.sat_mask == 0u);
    for (i = 0; i < 6; ++i) {
        y[i] = 0.0;
        for (j = 0; j < 8; ++j) {
            y[i] += (double)c.alloc.B[i][j] * (double)out.thrust[j];
        }
        CHECK_NEAR(y[i], out.tau_achieved[i], 64.0 * TEST_EPS * scale);
    }
}

static void sample_input(msv_ctrl_input *in, unsigned k)
{
    unsigned i;
    const double t = 0.05 * (double)k;
    for (i = 0; i < 6; ++i) {
        const double s = sin(0.3 * t + (double)i);
        in->eta[i] = R(0.1 * s);
        in->nu[i] = R(0.05 * cos(0.2 * t + (double)i));
        in->eta_r[i] = R(0.08 * s + 0.01);
        in->eta_dot_r[i] = R(0.01 * cos(0.3 * t));
        in->eta_ddot_r[i] = R(-0.003 * sin(0.3 * t));
    }
}

static void test_step_errors_leave_state(void)
{
    msv_ctrl_config cfg;
    msv_ctrl c, before;
    msv_ctrl_input in;
    msv_ctrl_output out;
    unsigned k, i, field;
    base_config(&cfg);
    cfg.kind = MSV_CTRL_I_MPC; /* integral state too */
    for (field = 0; field < 2; ++field) {
        if (field == 1) {
            cfg.kind = MSV_CTRL_DOB_MPC;
        }
        memset(&c, 0, sizeof c);
        CHECK_STATUS(msv_ctrl_init(&c, &cfg), MSV_OK);
        for (k = 0; k < 5; ++k) {
            sample_input(&in, k);
            CHECK_STATUS(msv_ctrl_step(&c, &in, &out), MSV_OK);
        }
        /* every input vector, NaN and Inf */
        for (i = 0; i < 10; ++i) {
            msv_real *vecs[5];
            vecs[0] = in.eta;
            vecs[1] = in.nu;
            vecs[2] = in.eta_r;
            vecs[3] = in.eta_dot_r;
            vecs[4] = in.eta_ddot_r;
            sample_input(&in, 5);
            vecs[i % 5][i % 6] = (i < 5) ? R(NAN) : R(-INFINITY);
            memcpy(&before, &c, sizeof c);
            for (k = 0; k < MSV_MAX_THRUSTERS; ++k) {
                out.thrust[k] = R(123);
            }
            CHECK_STATUS(msv_ctrl_step(&c, &in, &out), MSV_E_NONFINITE);
            CHECK(out.status == MSV_E_NONFINITE);
            for (k = 0; k < MSV_MAX_THRUSTERS; ++k) {
                CHECK(out.thrust[k] == R(0));
            }
            before.reprime = 1; /* the only change: re-prime at the next good sample */
            CHECK(memcmp(&before, &c, sizeof c) == 0);
        }
        /* pitch at 90 deg: beyond the pitch limit, zero thrust, state untouched but re-prime */
        sample_input(&in, 5);
        in.eta[4] = R(TEST_PI / 2.0);
        memcpy(&before, &c, sizeof c);
        CHECK_STATUS(msv_ctrl_step(&c, &in, &out), MSV_E_PITCH);
        for (k = 0; k < MSV_MAX_THRUSTERS; ++k) {
            CHECK(out.thrust[k] == R(0));
        }
        before.reprime = 1;
        CHECK(memcmp(&before, &c, sizeof c) == 0);
        /* with the limit at 90 deg the kinematics' own guard still refuses (MSV_E_GIMBAL) */
        {
            msv_ctrl_config c90 = cfg;
            msv_ctrl g;
            c90.pitch_limit = R(TEST_PI / 2.0);
            CHECK_STATUS(msv_ctrl_init(&g, &c90), MSV_OK);
            memcpy(&before, &g, sizeof g);
            CHECK_STATUS(msv_ctrl_step(&g, &in, &out), MSV_E_GIMBAL);
            CHECK(test_maxabs(out.thrust, MSV_MAX_THRUSTERS) == 0.0);
            CHECK(memcmp(&before, &g, sizeof g) == 0); /* a new controller is already re-priming */
        }
    }
    CHECK_STATUS(msv_ctrl_step(NULL, &in, &out), MSV_E_NULL);
    CHECK_STATUS(msv_ctrl_step(&c, NULL, &out), MSV_E_NULL);
    CHECK_STATUS(msv_ctrl_step(&c, &in, NULL), MSV_E_NULL);
    {
        msv_ctrl z;
        memset(&z, 0, sizeof z);
        sample_input(&in, 0);
        CHECK_STATUS(msv_ctrl_step(&z, &in, &out), MSV_E_NOT_INIT);
        for (k = 0; k < MSV_MAX_THRUSTERS; ++k) {
            CHECK(out.thrust[k] == R(0));
        }
    }
}

/* Two controllers are independent and deterministic; reset == fresh init. */
static void test_independence_and_reset(void)
{
    msv_ctrl_config cfg;
    msv_ctrl a, b;
    msv_ctrl_input in;
    msv_ctrl_output oa, ob;
    unsigned k;
    base_config(&cfg);
    CHECK_STATUS(msv_ctrl_init(&a, &cfg), MSV_OK);
    CHECK_STATUS(msv_ctrl_init(&b, &cfg), MSV_OK);
    for (k = 0; k < 20; ++k) {
        sample_input(&in, k);
        CHECK_STATUS(msv_ctrl_step(&a, &in, &oa), MSV_OK);
    }
    /* b has not moved: its first step equals a fresh controller's first step */
    sample_input(&in, 0);
    CHECK_STATUS(msv_ctrl_step(&b, &in, &ob), MSV_OK);
    CHECK_STATUS(msv_ctrl_reset(&a), MSV_OK);
    CHECK_STATUS(msv_ctrl_step(&a, &in, &oa), MSV_OK);
    CHECK(memcmp(oa.thrust, ob.thrust, sizeof oa.thrust) == 0);
    CHECK(memcmp(oa.tau_cmd, ob.tau_cmd, sizeof oa.tau_cmd) == 0);
    /* and then they stay in lock-step, bit for bit */
    for (k = 1; k < 20; ++k) {
        sample_input(&in, k);
        CHECK_STATUS(msv_ctrl_step(&a, &in, &oa), MSV_OK);
        CHECK_STATUS(msv_ctrl_step(&b, &in, &ob), MSV_OK);
        CHECK(memcmp(oa.thrust, ob.thrust, sizeof oa.thrust) == 0);
        CHECK(memcmp(oa.w_hat, ob.w_hat, sizeof oa.w_hat) == 0);
    }
    /* the observer has picked something up after 20 steps of a non-model motion */
    CHECK(test_maxabs(oa.w_hat, 6) > 0.0);
    CHECK_STATUS(msv_ctrl_reset(NULL), MSV_E_NULL);
}

static void test_faults_and_applied(void)
{
    msv_ctrl_config cfg;
    msv_ctrl c;
    msv_ctrl_input in;
    msv_ctrl_output out;
    msv_real applied[8] = {0, 0, 0, 0, 0, 0, 0, 0};
    unsigned lost = 99u;
    base_config(&cfg);
    CHECK_STATUS(msv_ctrl_init(&c, &cfg), MSV_OK);
    CHECK_STATUS(msv_ctrl_set_faults(&c, 1u << 6, &lost), MSV_OK);
    CHECK(lost == 0u);
    sample_input(&in, 3);
    CHECK_STATUS(msv_ctrl_step(&c, &in, &out), MSV_OK);
    CHECK(out.thrust[6] == R(0));
    CHECK_STATUS(msv_ctrl_report_applied(&c, applied), MSV_OK);
    CHECK_STATUS(msv_ctrl_report_applied(&c, NULL), MSV_E_NULL);
    applied[2] = R(NAN);
    CHECK_STATUS(msv_ctrl_report_applied(&c, applied), MSV_E_NONFINITE);
    CHECK_STATUS(msv_ctrl_set_faults(NULL, 0u, NULL), MSV_E_NULL);
}

int main(void)
{
    test_defaults();
    test_init_validation();
    test_first_step_by_hand();
    test_step_errors_leave_state();
    test_independence_and_reset();
    test_faults_and_applied();
    return check_report("test_ctrl");
}
