/* The controller on real sensors (issue 8): re-prime after a failed or skipped sample,
 * the pitch limit (MSV_E_PITCH), the I-MPC integral through J(eta)', the order-2
 * observer, and the pose / velocity pre-filters. Values by hand where possible. */
#include "test_vehicle.h"

#define MAX_REAL (sizeof(msv_real) == sizeof(float) ? (double)FLT_MAX : DBL_MAX)
#define DEG (TEST_PI / 180.0)

static void base_config(msv_ctrl_config *cfg, msv_ctrl_kind kind)
{
    CHECK_STATUS(msv_ctrl_config_default(cfg), MSV_OK);
    test_vehicle(&cfg->vehicle);
    cfg->kind = kind;
}

static void level_input(msv_ctrl_input *in)
{
    memset(in, 0, sizeof *in);
}

static void test_defaults_and_checks(void)
{
    msv_ctrl_config cfg;
    msv_ctrl c;
    unsigned j;
    CHECK_STATUS(msv_ctrl_config_default(&cfg), MSV_OK);
    CHECK_NEAR(cfg.pitch_limit, 80.0 * DEG, 4.0 * TEST_EPS);
    CHECK(cfg.observer_order == 1u);
    for (j = 0; j < 6; ++j) {
        CHECK(cfg.pose_filter_gain[j] == R(0) && cfg.velocity_filter_bandwidth[j] == R(0));
    }
#define CFG_CASE(stmt, want)                               \
    do {                                                   \
        base_config(&cfg, MSV_CTRL_DOB_MPC);               \
        stmt;                                              \
        CHECK_STATUS(msv_ctrl_init(&c, &cfg), want);       \
    } while (0)
    CFG_CASE(cfg.pitch_limit = R(NAN), MSV_E_NONFINITE);
    CFG_CASE(cfg.pose_filter_gain[3] = R(INFINITY), MSV_E_NONFINITE);
    CFG_CASE(cfg.velocity_filter_bandwidth[5] = R(NAN), MSV_E_NONFINITE);
    CFG_CASE(cfg.pitch_limit = R(0), MSV_E_PARAM);
    CFG_CASE(cfg.pitch_limit = R(-0.1), MSV_E_PARAM);
    CFG_CASE(cfg.pitch_limit = R(1.6), MSV_E_PARAM);
    CFG_CASE(cfg.pose_filter_gain[0] = R(-1), MSV_E_PARAM);
    CFG_CASE(cfg.velocity_filter_bandwidth[2] = R(-1), MSV_E_PARAM);
    CFG_CASE(cfg.observer_order = 0u, MSV_E_PARAM);
    CFG_CASE(cfg.observer_order = 3u, MSV_E_PARAM);
    CFG_CASE(cfg.pitch_limit = R(TEST_PI / 2.0), MSV_OK);
    CFG_CASE(cfg.observer_order = 2u, MSV_OK);
    CHECK(c.ndob.order == 2u);
    /* the step budget: at most 255, with axis priorities too (over all their levels) */
    CFG_CASE(cfg.alloc_step_iter = 256u, MSV_E_PARAM);
    CFG_CASE((cfg.alloc_step_iter = 256u, cfg.axis_priority[4] = 1u), MSV_E_PARAM);
    CFG_CASE((cfg.alloc_step_iter = 3u, cfg.axis_priority[4] = 1u), MSV_OK);
    CHECK(c.alloc_step_iter == 3u && c.alloc.n_levels == 2u);
    CFG_CASE((cfg.alloc_step_iter = 0u, cfg.axis_priority[4] = 1u), MSV_OK);
    CFG_CASE(cfg.axis_priority[4] = 1u, MSV_OK); /* the default budget applies with them */
    CHECK(c.alloc_step_iter == MSV_CTRL_STEP_ITER_DEFAULT);
    CFG_CASE((cfg.alloc_step_iter = 3u, memset(cfg.axis_priority, 0, sizeof cfg.axis_priority),
              cfg.axis_priority[0] = 2u, cfg.axis_priority[1] = 2u, cfg.axis_priority[2] = 2u,
              cfg.axis_priority[3] = 2u, cfg.axis_priority[4] = 2u, cfg.axis_priority[5] = 2u),
             MSV_OK); /* all axes on one level: no priorities */
    CFG_CASE(cfg.alloc_step_iter = 255u, MSV_OK);
    CHECK(c.alloc_step_iter == 255u);
#undef CFG_CASE
    /* a new controller is waiting for its first sample */
    CHECK(c.reprime == 1);
    CHECK_STATUS(msv_ctrl_skip(NULL), MSV_E_NULL);
    {
        msv_ctrl z;
        memset(&z, 0, sizeof z);
        CHECK_STATUS(msv_ctrl_skip(&z), MSV_E_NOT_INIT);
        CHECK(z.reprime == 0);
    }
}

/* Pitch: refused beyond the limit with zero thrust, accepted just inside it. */
static void test_pitch_limit(void)
{
    msv_ctrl_config cfg;
    msv_ctrl c;
    msv_ctrl_input in;
    msv_ctrl_output out;
    base_config(&cfg, MSV_CTRL_DOB_MPC);
    CHECK_STATUS(msv_ctrl_init(&c, &cfg), MSV_OK);
    level_input(&in);
    in.eta[4] = R(89.9 * DEG);
    in.eta_r[4] = R(89.9 * DEG);
    CHECK_STATUS(msv_ctrl_step(&c, &in, &out), MSV_E_PITCH);
    CHECK(out.status == MSV_E_PITCH);
    CHECK(test_maxabs(out.thrust, MSV_MAX_THRUSTERS) == 0.0);
    in.eta[4] = R(-89.9 * DEG);
    CHECK_STATUS(msv_ctrl_step(&c, &in, &out), MSV_E_PITCH);
    /* just inside the default 80 deg */
    in.eta[4] = R(79.99 * DEG);
    in.eta_r[4] = R(79.99 * DEG);
    CHECK_STATUS(msv_ctrl_step(&c, &in, &out), MSV_OK);
    /* a tighter limit refuses that too */
    cfg.pitch_limit = R(60.0 * DEG);
    CHECK_STATUS(msv_ctrl_init(&c, &cfg), MSV_OK);
    CHECK_STATUS(msv_ctrl_step(&c, &in, &out), MSV_E_PITCH);
    in.eta[4] = R(59.9 * DEG);
    CHECK_STATUS(msv_ctrl_step(&c, &in, &out), MSV_OK);
    /* with the limit at 90 deg, 89.9 deg is accepted: the 1e5 N m wrench the margin exists
     * for (|tau| grows like 1/cos(theta) and faster): 2e5 N m with p = r = 0.05 rad/s */
    cfg.pitch_limit = R(TEST_PI / 2.0);
    CHECK_STATUS(msv_ctrl_init(&c, &cfg), MSV_OK);
    in.eta[4] = R(89.9 * DEG);
    in.nu[3] = R(0.05);
    in.nu[5] = R(0.05);
    CHECK_STATUS(msv_ctrl_step(&c, &in, &out), MSV_OK);
    CHECK(test_maxabs(out.tau_cmd, 6) > 1e5);
    /* with the pose pre-filter on (primed), the measured pitch is checked as well as the
     * filtered one: a measured 60 deg against a 50 deg limit is refused even though the
     * filtered pitch (from the level pose of the last sample) is inside */
    cfg.pitch_limit = R(50.0 * DEG);
    cfg.pose_filter_gain[4] = R(0.2);
    CHECK_STATUS(msv_ctrl_init(&c, &cfg), MSV_OK);
    level_input(&in);
    CHECK_STATUS(msv_ctrl_step(&c, &in, &out), MSV_OK);
    CHECK(c.reprime == 0);
    in.eta[4] = R(60.0 * DEG);
    CHECK_STATUS(msv_ctrl_step(&c, &in, &out), MSV_E_PITCH);
    CHECK(test_maxabs(out.thrust, MSV_MAX_THRUSTERS) == 0.0);
    in.eta[4] = R(49.0 * DEG); /* inside: the filter's pitch, nearer the last one, too */
    CHECK_STATUS(msv_ctrl_step(&c, &in, &out), MSV_OK);
}

/* Re-prime: after a failed step the next good sample holds W_hat and stores the sample;
 * the one after differences from it. Checked against a twin that never saw the gap but
 * was told to skip. */
static void test_reprime(void)
{
    msv_ctrl_config cfg;
    msv_ctrl a, b, before;
    msv_ctrl_input in;
    msv_ctrl_output oa, ob;
    msv_real w_held[6];
    unsigned k;
    base_config(&cfg, MSV_CTRL_DOB_MPC);
    cfg.observer_bandwidth[0] = R(2);
    CHECK_STATUS(msv_ctrl_init(&a, &cfg), MSV_OK);
    level_input(&in);
    for (k = 0; k < 5; ++k) {
        in.nu[0] = R(0.01 * (double)k);
        CHECK_STATUS(msv_ctrl_step(&a, &in, &oa), MSV_OK);
        CHECK(a.reprime == 0);
    }
    memcpy(w_held, a.ndob.w_hat, sizeof w_held);
    CHECK(test_maxabs(w_held, 6) > 0.0);
    b = a;
    /* a NaN sample: zero thrust, only the flag changes */
    before = a;
    in.nu[2] = R(NAN);
    CHECK_STATUS(msv_ctrl_step(&a, &in, &oa), MSV_E_NONFINITE);
    CHECK(a.reprime == 1);
    before.reprime = 1;
    CHECK(memcmp(&before, &a, sizeof a) == 0);
    /* a NULL input and a NULL output of an initialised controller are failed steps too */
    a.reprime = 0;
    CHECK_STATUS(msv_ctrl_step(&a, NULL, &oa), MSV_E_NULL);
    CHECK(a.reprime == 1);
    a.reprime = 0;
    CHECK_STATUS(msv_ctrl_step(&a, &in, NULL), MSV_E_NULL);
    CHECK(a.reprime == 1);
    CHECK_STATUS(msv_ctrl_skip(&b), MSV_OK);
    CHECK(memcmp(&a, &b, sizeof a) == 0);
    /* first good sample: W_hat held exactly, whatever the velocity jump */
    in.nu[2] = R(0);
    in.nu[0] = R(0.3);
    CHECK_STATUS(msv_ctrl_step(&a, &in, &oa), MSV_OK);
    CHECK(memcmp(oa.w_hat, w_held, sizeof w_held) == 0);
    CHECK(a.reprime == 0 && a.ndob.primed == 1);
    /* the observer keeps nu of the stored sample (its M nu is recomputed, ndob.h) and
     * n_k - B T_k; the next sample differences from the re-primed one: same input,
     * dnu = 0, so r = n_prev - tau_prev and W_hat = phi w_held + (1 - phi) r */
    CHECK(memcmp(a.ndob.nu_prev, in.nu, sizeof in.nu) == 0);
    {
        msv_real M[6][6], n[6];
        unsigned i;
        CHECK_STATUS(msv_model_mass_matrix(&cfg.vehicle, M), MSV_OK);
        CHECK_STATUS(msv_model_residual(&cfg.vehicle, M, in.eta, in.nu, n), MSV_OK);
        for (i = 0; i < 6; ++i) {
            const double want = (double)n[i] - (double)oa.tau_achieved[i];
            CHECK_NEAR(a.ndob.n_tau_prev[i], want,
                       16.0 * TEST_EPS * (fabs((double)n[i]) + fabs((double)oa.tau_achieved[i])));
        }
    }
    {
        const double phi = exp(-2.0 * 0.05);
        const double r = (double)a.ndob.n_tau_prev[0];
        CHECK_STATUS(msv_ctrl_step(&a, &in, &ob), MSV_OK);
        CHECK_NEAR(ob.w_hat[0], phi * (double)w_held[0] + (1.0 - phi) * r,
                   64.0 * TEST_EPS * (fabs(r) + fabs((double)w_held[0]) + 1.0));
    }
    /* skip + good sample is the same as fail + good sample */
    CHECK_STATUS(msv_ctrl_skip(&b), MSV_OK);
    CHECK_STATUS(msv_ctrl_step(&b, &in, &ob), MSV_OK);
    CHECK(memcmp(ob.thrust, oa.thrust, sizeof ob.thrust) == 0);
    /* reset re-primes too (and clears W_hat) */
    CHECK_STATUS(msv_ctrl_reset(&a), MSV_OK);
    CHECK(a.reprime == 1 && test_maxabs(a.ndob.w_hat, 6) == 0.0);
}

/* I-MPC at heading 90 deg, level, at rest on the reference apart from x: the integral of
 * the x error enters the body frame through R(psi)': a sway wrench -K_I R' e_x = +K_I y. */
static void test_impc_body_frame(void)
{
    msv_ctrl_config cfg;
    msv_ctrl c;
    msv_ctrl_input in;
    msv_ctrl_output out0, out1;
    double tau_x[6];
    unsigned j;
    base_config(&cfg, MSV_CTRL_I_MPC);
    cfg.k_i = R(50);
    CHECK_STATUS(msv_ctrl_init(&c, &cfg), MSV_OK);
    level_input(&in);
    in.eta[5] = R(TEST_PI / 2.0);
    in.eta_r[5] = R(TEST_PI / 2.0);
    in.eta[0] = R(0.2);
    CHECK_STATUS(msv_ctrl_step(&c, &in, &out0), MSV_OK);
    /* second step, integral = 2 * 0.2 * dt; the MPC part is the same as in the first step
     * (same input), so the difference is -K_I J' (0.2 dt e_x) */
    CHECK_STATUS(msv_ctrl_step(&c, &in, &out1), MSV_OK);
    CHECK_NEAR(c.integral[0], 2.0 * 0.2 * 0.05, 16.0 * TEST_EPS);
    for (j = 0; j < 6; ++j) {
        tau_x[j] = (double)out1.tau_cmd[j] - (double)out0.tau_cmd[j];
    }
    CHECK_NEAR(tau_x[1], 50.0 * 0.2 * 0.05, 1e-3);
    CHECK_NEAR(tau_x[0], 0.0, 1e-3);
    for (j = 2; j < 6; ++j) {
        CHECK_NEAR(tau_x[j], 0.0, 1e-3);
    }
}

/* Order 2 at the observer level: constant residual r (nu = 0, n = 0, tau = -r) from the
 * second sample on; both sections start at 0, so S_k = (1 - phi^k) r and
 * W_k = (1 - phi^k - k (1 - phi) phi^k) r, k = number of updates: no bias as k grows. */
static void test_order2_exact(void)
{
    msv_vehicle v;
    msv_real M[6][6], bw[6], tau[6], z[6] = {0, 0, 0, 0, 0, 0}, w[6];
    msv_ndob o;
    const double h = 0.05;
    const double r[6] = {500.0, -250.0, 1000.0, 40.0, -80.0, 120.0};
    unsigned i, k;
    test_vehicle(&v);
    CHECK_STATUS(msv_model_mass_matrix(&v, M), MSV_OK);
    for (i = 0; i < 6; ++i) {
        bw[i] = R(1.0 + 3.0 * (double)i);
        tau[i] = R(-r[i]);
    }
    CHECK_STATUS(msv_ndob_init_order(&o, bw, R(h), 2u), MSV_OK);
    CHECK_STATUS(msv_ndob_commit(&o, M, z, z, tau), MSV_OK); /* first sample: stored only */
    for (k = 1; k <= 400; ++k) {
        CHECK_STATUS(msv_ndob_estimate(&o, M, z, w), MSV_OK);
        for (i = 0; i < 6; ++i) {
            const double phi = exp(-(double)bw[i] * h);
            const double pk = pow(phi, (double)k);
            CHECK_NEAR(w[i], (1.0 - pk - (double)k * (1.0 - phi) * pk) * r[i],
                       256.0 * TEST_EPS * fabs(r[i]));
        }
        CHECK_STATUS(msv_ndob_commit(&o, M, z, z, tau), MSV_OK);
        CHECK(memcmp(o.w_hat, w, sizeof w) == 0); /* commit stores what estimate gave */
    }
    for (i = 0; i < 6; ++i) {
        /* the slowest axis (1/s over 20 s) is within 4.2e-8 r of r by the formula above */
        CHECK_NEAR(o.w_hat[i], r[i], (1e-7 + 256.0 * TEST_EPS) * fabs(r[i]));
        CHECK_NEAR(o.stage[i], r[i], (1e-7 + 256.0 * TEST_EPS) * fabs(r[i]));
    }
    /* a residual that overflows: commit refuses and keeps the observer */
    {
        msv_ndob before = o;
        msv_real big[6];
        for (i = 0; i < 6; ++i) {
            big[i] = R(0.9 * MAX_REAL);
        }
        CHECK_STATUS(msv_ndob_commit(&o, M, big, z, tau), MSV_E_NONFINITE);
        CHECK(memcmp(&before, &o, sizeof o) == 0);
    }
}

/* Pre-filters: constant input passes exactly; a pose step is followed at the first-order
 * rate 1 - alpha; consistent motion passes; the velocity low-pass by hand; a filtered pitch
 * beyond the limit is refused; an overflowing prediction is refused. */
static void test_prefilters(void)
{
    msv_ctrl_config cfg;
    msv_ctrl c;
    msv_ctrl_input in;
    msv_ctrl_output out;
    unsigned j, k;
    const double h = 0.05, kc = 2.0, bwv = 5.0;
    const double p = exp(-kc * h), phv = exp(-bwv * h);
    base_config(&cfg, MSV_CTRL_DOB_MPC);
    for (j = 0; j < 6; ++j) {
        cfg.pose_filter_gain[j] = R(kc);
        cfg.velocity_filter_bandwidth[j] = R(bwv);
    }
    CHECK_STATUS(msv_ctrl_init(&c, &cfg), MSV_OK);
    CHECK(c.pose_on == 0x3Fu && c.vel_on == 0x3Fu);
    level_input(&in);
    for (j = 0; j < 6; ++j) {
        in.eta[j] = R(0.1 * (double)(j + 1));
    }
    in.eta[5] = R(3.1); /* near the wrap */
    for (k = 0; k < 5; ++k) {
        CHECK_STATUS(msv_ctrl_step(&c, &in, &out), MSV_OK);
        CHECK(memcmp(out.eta_used, in.eta, sizeof in.eta) == 0);
        CHECK(memcmp(out.nu_used, in.nu, sizeof in.nu) == 0);
    }
    /* a step of the measured pose by d (psi across the wrap): the error decays by p */
    {
        const double d = 0.1;
        double want;
        in.eta[0] = R(0.1 + d);
        in.eta[5] = R(3.1 + d - 2.0 * TEST_PI);
        for (k = 1; k <= 3; ++k) {
            CHECK_STATUS(msv_ctrl_step(&c, &in, &out), MSV_OK);
            want = -d * pow(p, (double)k); /* eta_f - eta */
            CHECK_NEAR((double)out.eta_used[0] - (double)in.eta[0], want, 64.0 * TEST_EPS);
            CHECK_NEAR((double)out.eta_used[5] - (double)in.eta[5], want, 64.0 * TEST_EPS * 4.0);
        }
    }
    /* velocity step by dv: nu_f - nu = -dv phv^k */
    {
        const double dv = 0.2;
        CHECK_STATUS(msv_ctrl_reset(&c), MSV_OK);
        level_input(&in);
        CHECK_STATUS(msv_ctrl_step(&c, &in, &out), MSV_OK);
        in.nu[1] = R(dv);
        CHECK_STATUS(msv_ctrl_step(&c, &in, &out), MSV_OK);
        CHECK_NEAR((double)out.nu_used[1] - dv, -dv * phv, 16.0 * TEST_EPS);
        /* the pose prediction uses the measured nu: y_f = 0 + h nu_y, pulled back by alpha */
        CHECK_NEAR((double)out.eta_used[1], p * h * dv, 16.0 * TEST_EPS);
        /* a failed sample re-primes the filters: the next sample is passed as measured */
        in.eta[2] = R(NAN);
        CHECK_STATUS(msv_ctrl_step(&c, &in, &out), MSV_E_NONFINITE);
        in.eta[2] = R(0.5);
        CHECK_STATUS(msv_ctrl_step(&c, &in, &out), MSV_OK);
        CHECK(memcmp(out.eta_used, in.eta, sizeof in.eta) == 0);
        CHECK(memcmp(out.nu_used, in.nu, sizeof in.nu) == 0);
    }
    /* consistent motion (surge 1 m/s, level, heading 0) passes the pose filter without lag */
    {
        CHECK_STATUS(msv_ctrl_reset(&c), MSV_OK);
        level_input(&in);
        in.nu[0] = R(1);
        for (k = 0; k < 20; ++k) {
            in.eta[0] = R(h * (double)k);
            CHECK_STATUS(msv_ctrl_step(&c, &in, &out), MSV_OK);
            CHECK_NEAR(out.eta_used[0], in.eta[0], 64.0 * TEST_EPS);
        }
    }
    /* the filtered pitch beyond the limit while the measured one is inside it: the
     * prediction runs ahead with a large pitch rate q */
    {
        msv_ctrl before;
        CHECK_STATUS(msv_ctrl_reset(&c), MSV_OK);
        level_input(&in);
        in.eta[4] = R(79.0 * DEG);
        CHECK_STATUS(msv_ctrl_step(&c, &in, &out), MSV_OK);
        in.nu[4] = R(2.0); /* h q = 0.1 rad = 5.7 deg ahead */
        before = c;
        CHECK_STATUS(msv_ctrl_step(&c, &in, &out), MSV_E_PITCH);
        before.reprime = 1;
        CHECK(memcmp(&before, &c, sizeof c) == 0);
    }
    /* a prediction that overflows: J nu with nu = 0.9 MAX on both horizontal axes at 45 deg
     * heading (sum of two 0.64 MAX terms) */
    {
        CHECK_STATUS(msv_ctrl_reset(&c), MSV_OK);
        level_input(&in);
        in.eta[5] = R(TEST_PI / 4.0);
        CHECK_STATUS(msv_ctrl_step(&c, &in, &out), MSV_OK);
        in.nu[0] = R(0.9 * MAX_REAL);
        in.nu[1] = R(-0.9 * MAX_REAL);
        CHECK_STATUS(msv_ctrl_step(&c, &in, &out), MSV_E_NONFINITE);
        CHECK(test_maxabs(out.thrust, MSV_MAX_THRUSTERS) == 0.0);
    }
    /* one axis on, the others pass the measurement */
    {
        base_config(&cfg, MSV_CTRL_DOB_SMC);
        cfg.pose_filter_gain[2] = R(kc);
        CHECK_STATUS(msv_ctrl_init(&c, &cfg), MSV_OK);
        CHECK(c.pose_on == 0x4u && c.vel_on == 0u);
        level_input(&in);
        CHECK_STATUS(msv_ctrl_step(&c, &in, &out), MSV_OK);
        in.eta[0] = R(0.3);
        in.eta[2] = R(0.3);
        CHECK_STATUS(msv_ctrl_step(&c, &in, &out), MSV_OK);
        CHECK(out.eta_used[0] == in.eta[0]);
        CHECK_NEAR(out.eta_used[2], 0.3 * (1.0 - p), 16.0 * TEST_EPS);
    }
}

/* A step budget (alloc_step_iter) caps the allocation of a saturated step; the capped
 * thrust is in the box and its wrench no further from the command than clipping's, and the
 * same samples without the budget need more iterations. */
static void test_step_budget(void)
{
    msv_ctrl_config cfg;
    msv_ctrl a, b;
    msv_ctrl_input in;
    msv_ctrl_output oa, ob;
    msv_alloc_out clip;
    unsigned k, i, capped = 0u, more = 0u;
    base_config(&cfg, MSV_CTRL_DOB_MPC);
    cfg.vehicle.use_limits = 1;
    CHECK(cfg.alloc_step_iter == MSV_CTRL_STEP_ITER_DEFAULT); /* a budget by default */
    cfg.alloc_step_iter = 0u;                                 /* none, asked for */
    CHECK_STATUS(msv_ctrl_init(&b, &cfg), MSV_OK);
    cfg.alloc_step_iter = 1u;
    CHECK_STATUS(msv_ctrl_init(&a, &cfg), MSV_OK);
    level_input(&in);
    for (k = 0; k < 20u; ++k) {
        double ea = 0.0, ec = 0.0;
        unsigned j;
        /* a pose error that grows past what the thrusters can give, on every axis */
        for (j = 0; j < 6u; ++j) {
            in.eta_r[j] = R((j < 3u ? 20.0 : 0.5) * (double)(k + 1u) * (j % 2u ? -1.0 : 1.0));
        }
        CHECK_STATUS(msv_ctrl_step(&a, &in, &oa), MSV_OK);
        CHECK_STATUS(msv_ctrl_step(&b, &in, &ob), MSV_OK);
        CHECK(oa.alloc_iterations <= 1u);
        more += (ob.alloc_iterations > 1u);
        if (!oa.alloc_capped) {
            continue;
        }
        ++capped;
        for (i = 0; i < (unsigned)TV_N_THRUSTERS; ++i) {
            CHECK(oa.thrust[i] >= a.alloc.t_min[i] && oa.thrust[i] <= a.alloc.t_max[i]);
        }
        /* clipping of the same command (the allocator's clip method) */
        {
            msv_alloc ac = a.alloc;
            ac.method = (unsigned char)MSV_ALLOC_CLIP;
            CHECK_STATUS(msv_alloc_run(&ac, oa.tau_cmd, &clip), MSV_OK);
        }
        for (j = 0; j < 6u; ++j) {
            ea += ((double)oa.tau_achieved[j] - (double)oa.tau_cmd[j]) *
                  ((double)oa.tau_achieved[j] - (double)oa.tau_cmd[j]);
            ec += ((double)clip.tau_achieved[j] - (double)oa.tau_cmd[j]) *
                  ((double)clip.tau_achieved[j] - (double)oa.tau_cmd[j]);
        }
        CHECK(ea <= ec * (1.0 + 64.0 * TEST_EPS));
    }
    CHECK(capped > 0u && more > 0u);
    CHECK(b.alloc_step_iter == 0u);
}

/* The default step budget with axis priorities (heave, roll and pitch first, as
 * two_thruster_failure; the general solver): every saturated step within the budget, its
 * thrust in the box and its first level no further from the command than clipping's; a
 * capped step goes on from the level it stopped in (msv_ctrl.alloc_warm.level); and a
 * held command's finished allocation is the unbudgeted one's (test_alloc_prio_budget.c
 * holds the convergence of a steady sample on random wrenches). */
static void test_step_budget_priorities(void)
{
    msv_ctrl_config cfg;
    msv_ctrl a, b;
    msv_ctrl_input in;
    msv_ctrl_output oa, ob;
    msv_alloc_out clip, full;
    unsigned k, i, j, capped = 0u, resumed = 0u, done = 0u;
    base_config(&cfg, MSV_CTRL_DOB_MPC);
    cfg.vehicle.use_limits = 1;
    cfg.axis_priority[0] = 1u;
    cfg.axis_priority[1] = 1u;
    cfg.axis_priority[5] = 1u;
    CHECK_STATUS(msv_ctrl_init(&a, &cfg), MSV_OK); /* the default budget */
    CHECK(a.alloc_step_iter == MSV_CTRL_STEP_ITER_DEFAULT && a.alloc.n_levels == 2u);
    cfg.alloc_step_iter = 0u;
    CHECK_STATUS(msv_ctrl_init(&b, &cfg), MSV_OK);
    level_input(&in);
    for (k = 0; k < 40u; ++k) {
        double ea = 0.0, ec = 0.0;
        const unsigned m0 = a.alloc.level_mask[0];
        /* a pose error past what the thrusters can give, growing for 8 steps, then held */
        const double s = (double)((k < 8u ? k : 7u) + 1u);
        for (j = 0; j < 6u; ++j) {
            in.eta_r[j] = R((j < 3u ? 0.004 : 0.0002) * s * (j % 2u ? -1.0 : 1.0));
        }
        resumed += (a.alloc_warm.level != 0u);
        CHECK_STATUS(msv_ctrl_step(&a, &in, &oa), MSV_OK);
        CHECK_STATUS(msv_ctrl_step(&b, &in, &ob), MSV_OK);
        CHECK(oa.alloc_iterations <= MSV_CTRL_STEP_ITER_DEFAULT);
        CHECK(a.alloc_warm.level <= a.alloc.n_levels);
        CHECK(oa.alloc_capped || a.alloc_warm.level == 0u);
        capped += (oa.alloc_capped != 0u);
        for (i = 0; i < (unsigned)TV_N_THRUSTERS; ++i) {
            CHECK(oa.thrust[i] >= a.alloc.t_min[i] && oa.thrust[i] <= a.alloc.t_max[i]);
        }
        {
            msv_alloc ac = a.alloc;
            ac.method = (unsigned char)MSV_ALLOC_CLIP;
            CHECK_STATUS(msv_alloc_run(&ac, oa.tau_cmd, &clip), MSV_OK);
            CHECK_STATUS(msv_alloc_run(&a.alloc, oa.tau_cmd, &full), MSV_OK);
        }
        for (j = 0; j < 6u; ++j) {
            if ((m0 & (1u << j)) != 0u) {
                ea += ((double)oa.tau_achieved[j] - (double)oa.tau_cmd[j]) *
                      ((double)oa.tau_achieved[j] - (double)oa.tau_cmd[j]);
                ec += ((double)clip.tau_achieved[j] - (double)oa.tau_cmd[j]) *
                      ((double)clip.tau_achieved[j] - (double)oa.tau_cmd[j]);
            }
        }
        /* no worse than clipping on the first level (general_guard's rounding allowance) */
        CHECK(ea <= ec * (1.0 + 1e5 * TEST_EPS) + 1e3 * TEST_EPS * 1e9);
        if (k >= 20u && !oa.alloc_capped) {
            /* the held command (the observer has wound up to the box's vertex by step 17),
             * finished: the unbudgeted solve's wrench on each level (the achieved wrench of
             * a level is unique; 1e3 EPS of the wrench's sums, about 3e4 N and N m here).
             * While the command moves (steps 3 to 16) a call that goes on from a later
             * level holds the earlier levels at the wrench of the last sample's point, so
             * it need not be this sample's optimum: docs/allocation.md, "A step budget" */
            const double tol = 1e3 * TEST_EPS * 3e4;
            ++done;
            for (j = 0; j < 6u; ++j) {
                CHECK_NEAR(oa.tau_achieved[j], full.tau_achieved[j], tol);
            }
        }
    }
    printf("priorities: %u capped steps of 40, %u went on from a later level, %u held and "
           "finished\n",
           capped, resumed, done);
    CHECK(capped > 0u && resumed > 0u && done > 0u);
}

int main(void)
{
    test_defaults_and_checks();
    test_pitch_limit();
    test_reprime();
    test_impc_body_frame();
    test_order2_exact();
    test_prefilters();
    test_step_budget();
    test_step_budget_priorities();
    return check_report("test_ctrl_sea");
}
