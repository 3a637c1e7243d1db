/* The thrusters known to the controller (issue 20, ctrl.h, docs/thrusters.md): the lag model
 * against the plant's lag (msv_plant_step_sea) from the same thrust and command, the
 * command c = T_hat + G (T_w - T_hat), report_applied feeding the model, the re-prime after a
 * skipped sample, and tc = 0 leaving the step bit for bit as it was. */
#include "test_vehicle.h"

#define NT 8u
#define NSUB 10u
#define NROW (2u * NSUB + 1u)

static void lag_config(msv_ctrl_config *cfg, msv_real tc, int limits)
{
    unsigned i;
    CHECK_STATUS(msv_ctrl_config_default(cfg), MSV_OK);
    test_vehicle(&cfg->vehicle);
    cfg->vehicle.use_limits = limits;
    for (i = 0; i < NT; ++i) {
        cfg->thrust_time_constant[i] = tc;
    }
}

/* a pose 2 m, 1 m, 0.5 m and 0.3 rad off its reference, moving: every thruster works */
static void off_input(msv_ctrl_input *in, unsigned k)
{
    memset(in, 0, sizeof *in);
    in->eta[0] = R(2.0 - 0.01 * (double)k);
    in->eta[1] = R(1.0);
    in->eta[2] = R(10.5);
    in->eta[5] = R(0.3);
    in->eta_r[2] = R(10);
    in->nu[0] = R(0.2);
    in->nu[5] = R(0.01 * (double)(k % 5u));
}

static double lag_b_ref(double x)
{
    return 1.0 - (-expm1(-x)) / x;
}

static void test_config_checks(void)
{
    msv_ctrl_config cfg;
    msv_ctrl c;
    unsigned i;
    CHECK_STATUS(msv_ctrl_config_default(&cfg), MSV_OK);
    CHECK(cfg.thrust_lag_gain == R(MSV_CTRL_LAG_GAIN_DEFAULT));
    for (i = 0; i < NT; ++i) {
        CHECK(cfg.thrust_time_constant[i] == R(0));
    }
#define CFG_CASE(stmt, want)                          \
    do {                                              \
        lag_config(&cfg, R(0), 0);                    \
        stmt;                                         \
        CHECK_STATUS(msv_ctrl_init(&c, &cfg), want);  \
    } while (0)
    CFG_CASE(cfg.thrust_time_constant[2] = R(-0.1), MSV_E_PARAM);
    CFG_CASE(cfg.thrust_time_constant[7] = R(NAN), MSV_E_NONFINITE);
    CFG_CASE(cfg.thrust_lag_gain = R(0.99), MSV_E_PARAM);
    CFG_CASE(cfg.thrust_lag_gain = R(NAN), MSV_E_NONFINITE);
    CFG_CASE(cfg.thrust_lag_gain = R(1), MSV_OK);
    CHECK(c.lag_on == 0u);
    CFG_CASE((cfg.thrust_time_constant[1] = R(0.3), cfg.thrust_time_constant[6] = R(1)), MSV_OK);
    CHECK(c.lag_on == ((1u << 1) | (1u << 6)));
    /* a = 1 - exp(-dt / tc) as the plant computes it; b = 1 - (1 - exp(-x)) / x, x = dt / tc:
     * below x = 0.2 its alternating series to x^5, whose error is below the first term left
     * out, x^6 / 5040 (x^5 / 2520 of b ~ x / 2), above it the closed form, rounded to ~10 eps
     * of b; the reference from expm1 (exact to an eps of a, 1 / b eps after the division) */
    CHECK_NEAR(c.lag_a[6], 1.0 - exp(-0.05), 2.0 * TEST_EPS);
    CHECK(c.lag_a[0] == R(1) && c.lag_b[0] == R(1));
    CHECK_NEAR(c.lag_b[6], lag_b_ref(0.05), pow(0.05, 6) / 5040.0 + 16.0 * TEST_EPS * 0.025);
    CHECK_NEAR(c.lag_b[1], lag_b_ref(0.05 / 0.3),
               pow(0.05 / 0.3, 6) / 5040.0 + 16.0 * TEST_EPS * 0.08);
    CFG_CASE(cfg.thrust_time_constant[3] = R(0.01), MSV_OK);
    CHECK_NEAR(c.lag_b[3], lag_b_ref(5.0), 16.0 * TEST_EPS);
#undef CFG_CASE
}

/* tc = 0 (every thruster) is the step of a controller without the lag fields, bit for bit:
 * the same outputs and the same state over steps that saturate, report_applied and a skip,
 * whatever thrust_lag_gain says (it is read only with a lag) */
static void test_no_lag_is_bit_for_bit(void)
{
    msv_ctrl_config ca, cb;
    msv_ctrl a, b;
    msv_ctrl_input in;
    msv_ctrl_output oa, ob;
    unsigned k;
    CHECK_STATUS(msv_ctrl_config_default(&ca), MSV_OK);
    test_vehicle(&ca.vehicle);
    ca.vehicle.use_limits = 1;
    ca.thrust_rate_limit[0] = R(2000);
    cb = ca;
    cb.thrust_lag_gain = R(7);
    CHECK_STATUS(msv_ctrl_init(&a, &ca), MSV_OK);
    CHECK_STATUS(msv_ctrl_init(&b, &cb), MSV_OK);
    CHECK(a.lag_on == 0u && b.lag_on == 0u);
    for (k = 0; k < 40u; ++k) {
        off_input(&in, k);
        CHECK_STATUS(msv_ctrl_step(&a, &in, &oa), MSV_OK);
        CHECK_STATUS(msv_ctrl_step(&b, &in, &ob), MSV_OK);
        CHECK(memcmp(&oa, &ob, sizeof oa) == 0);
        if (k == 10u) {
            oa.thrust[2] *= R(0.5);
            CHECK_STATUS(msv_ctrl_report_applied(&a, oa.thrust), MSV_OK);
            CHECK_STATUS(msv_ctrl_report_applied(&b, oa.thrust), MSV_OK);
        }
        if (k == 20u) {
            CHECK_STATUS(msv_ctrl_skip(&a), MSV_OK);
            CHECK_STATUS(msv_ctrl_skip(&b), MSV_OK);
        }
    }
    CHECK(oa.sat_mask != 0u); /* the steps did reach the limits */
    /* the two differ in the configuration's gain only */
    b.lag_gain = a.lag_gain;
    CHECK(memcmp(&a, &b, sizeof a) == 0);
}

/* The lag model's prediction is the plant's lag response to the same command from the same
 * thrust. With one sub-step of dt both compute T0 + (c - T0) (1 - exp(-dt / tc)) in the same
 * operations: equal bit for bit. With NSUB sub-steps of h the plant compounds NSUB factors
 * exp(-h / tc), equal to exp(-dt / tc) in exact arithmetic: each sub-step rounds the product
 * and the sum (|c - T_j| <= 2 s, s = max(|c|, |T0|)) and its factor by an eps each, about
 * 3 eps s a sub-step, and the prediction 3 eps s once: 4 (NSUB + 1) eps s bounds it. Its mean
 * is the exact mean of the exponential, the plant's the mean of NSUB trapezoids, which
 * differ by at most (h / tc)^2 / 12 of |c - T0| (the trapezoid's error on exp(-t / tc)), plus
 * the same rounding. Checked at every step of a saturating closed loop, the plant's thrust
 * state set to the controller's prediction before each. */
static void test_prediction_is_the_plants_lag(void)
{
    const msv_real tc = R(1);
    msv_ctrl_config cfg;
    msv_ctrl c;
    msv_plant p;
    msv_ctrl_input in;
    msv_ctrl_output out;
    msv_real tcs[NT], eta[6], nu[6], th[NT], tm[NT], d[6 * NROW];
    unsigned k, i, clipped = 0u;
    lag_config(&cfg, tc, 1);
    CHECK_STATUS(msv_ctrl_init(&c, &cfg), MSV_OK);
    CHECK_STATUS(msv_plant_init(&p, &cfg.vehicle, &cfg.vehicle), MSV_OK);
    for (i = 0; i < NT; ++i) {
        tcs[i] = tc;
    }
    CHECK_STATUS(msv_plant_set_thrusters(&p, tcs, NULL, NULL), MSV_OK);
    memset(d, 0, sizeof d);
    for (k = 0; k < 60u; ++k) {
        msv_real t0[NT];
        off_input(&in, k);
        /* the thrust now: the prediction of the last step (zero at the first) */
        memcpy(t0, c.thrust_prev, sizeof t0);
        CHECK_STATUS(msv_ctrl_step(&c, &in, &out), MSV_OK);
        clipped |= out.sat_mask;
        /* one sub-step of dt: bit for bit */
        memcpy(eta, in.eta, sizeof eta);
        memcpy(nu, in.nu, sizeof nu);
        memcpy(th, t0, sizeof th);
        CHECK_STATUS(msv_plant_step_sea(&p, eta, nu, th, out.thrust, 0u, d, NULL, 1u, cfg.dt, tm,
                                        NULL, NULL),
                     MSV_OK);
        for (i = 0; i < NT; ++i) {
            CHECK(th[i] == c.thrust_prev[i]);
        }
        /* NSUB sub-steps */
        memcpy(eta, in.eta, sizeof eta);
        memcpy(nu, in.nu, sizeof nu);
        memcpy(th, t0, sizeof th);
        CHECK_STATUS(msv_plant_step_sea(&p, eta, nu, th, out.thrust, 0u, d, NULL, NSUB,
                                        cfg.dt / R(NSUB), tm, NULL, NULL),
                     MSV_OK);
        for (i = 0; i < NT; ++i) {
            const double s = fmax(fabs((double)out.thrust[i]), fabs((double)t0[i]));
            const double step = fabs((double)out.thrust[i] - (double)t0[i]);
            const double hx = 0.05 / (double)NSUB / (double)tc;
            const double e = fabs((double)th[i] - (double)c.thrust_prev[i]);
            const double em = fabs((double)tm[i] - (double)c.lag_mean[i]);
            CHECK(e <= 4.0 * (NSUB + 1.0) * TEST_EPS * s);
            CHECK(em <= hx * hx / 12.0 * step + 4.0 * (NSUB + 1.0) * TEST_EPS * s);
        }
    }
    CHECK(clipped != 0u); /* commands were clipped to the limits: the clipped ones match too */
}

/* The command: G (T_w - T_hat) added to T_hat, with G the configured gain while a G < 1 and
 * 1 / a (the lag inverted over one sample) beyond. At the first step both controllers below
 * have W_hat = 0, T_hat = 0 and the same law: the same wanted thrust T_w, which the lag-free
 * one returns. */
static void test_command_gain(void)
{
    msv_ctrl_config c0, cl;
    msv_ctrl a, b;
    msv_ctrl_input in;
    msv_ctrl_output oa, ob;
    unsigned i;
    lag_config(&c0, R(0), 0);
    off_input(&in, 0u);
    CHECK_STATUS(msv_ctrl_init(&a, &c0), MSV_OK);
    CHECK_STATUS(msv_ctrl_step(&a, &in, &oa), MSV_OK);
    /* tc = 1 s: a = 0.0488, a G = 0.073 < 1: c = G T_w */
    lag_config(&cl, R(1), 0);
    CHECK_STATUS(msv_ctrl_init(&b, &cl), MSV_OK);
    CHECK_STATUS(msv_ctrl_step(&b, &in, &ob), MSV_OK);
    for (i = 0; i < NT; ++i) {
        CHECK(ob.thrust[i] == R(MSV_CTRL_LAG_GAIN_DEFAULT) * oa.thrust[i]);
        CHECK(b.thrust_prev[i] == ob.thrust[i] * b.lag_a[i]);
    }
    CHECK(memcmp(oa.tau_achieved, ob.tau_achieved, sizeof oa.tau_achieved) == 0); /* B T_w */
    /* tc = 0.01 s: a = 0.993, a G > 1: c = T_w / a, whose predicted end thrust is T_w */
    lag_config(&cl, R(0.01), 0);
    CHECK_STATUS(msv_ctrl_init(&b, &cl), MSV_OK);
    CHECK_STATUS(msv_ctrl_step(&b, &in, &ob), MSV_OK);
    for (i = 0; i < NT; ++i) {
        CHECK(ob.thrust[i] == oa.thrust[i] / b.lag_a[i]);
        CHECK_NEAR(b.thrust_prev[i], oa.thrust[i], 4.0 * TEST_EPS * fabs((double)oa.thrust[i]));
    }
}

/* report_applied with a lag: the measured mean equal to the predicted one changes nothing;
 * another moves the model's state by the error (to one rounding of the sum) and becomes the
 * mean the next report counts from; a thruster without a lag takes the thrust itself. The
 * next step starts from the moved state. A skipped sample: the next step starts from
 * (1 - a) T_hat. */
static void test_report_applied_and_reprime(void)
{
    msv_ctrl_config cfg;
    msv_ctrl c, before;
    msv_ctrl_input in;
    msv_ctrl_output out;
    msv_real rep[NT], t1[NT];
    unsigned i, k;
    lag_config(&cfg, R(0.3), 1);
    cfg.thrust_time_constant[7] = R(0); /* T8 without a lag */
    CHECK_STATUS(msv_ctrl_init(&c, &cfg), MSV_OK);
    for (k = 0; k < 5u; ++k) {
        off_input(&in, k);
        CHECK_STATUS(msv_ctrl_step(&c, &in, &out), MSV_OK);
    }
    before = c;
    CHECK_STATUS(msv_ctrl_report_applied(&c, c.lag_mean), MSV_OK);
    CHECK(memcmp(&c, &before, sizeof c) == 0);
    for (i = 0; i < NT; ++i) {
        rep[i] = c.lag_mean[i] + R(10.0 * (double)i - 30.0);
    }
    memcpy(t1, c.thrust_prev, sizeof t1);
    CHECK_STATUS(msv_ctrl_report_applied(&c, rep), MSV_OK);
    for (i = 0; i < NT; ++i) {
        const double moved = (double)t1[i] + ((double)rep[i] - (double)before.lag_mean[i]);
        CHECK(c.lag_mean[i] == rep[i]);
        if (i < 7u) {
            CHECK_NEAR(c.thrust_prev[i], moved, 2.0 * TEST_EPS * (fabs(moved) + 100.0));
        } else {
            CHECK(c.thrust_prev[i] == rep[i]);
        }
    }
    /* the next step counts from the moved state: T1 = T0 + (c - T0) a, Tm = T0 + (c - T0) b */
    memcpy(t1, c.thrust_prev, sizeof t1);
    off_input(&in, 5u);
    CHECK_STATUS(msv_ctrl_step(&c, &in, &out), MSV_OK);
    for (i = 0; i < 7u; ++i) {
        CHECK(c.thrust_prev[i] == t1[i] + (out.thrust[i] - t1[i]) * c.lag_a[i]);
        CHECK(c.lag_mean[i] == t1[i] + (out.thrust[i] - t1[i]) * c.lag_b[i]);
    }
    CHECK(c.thrust_prev[7] == out.thrust[7] && c.lag_mean[7] == out.thrust[7]);
    /* a non-finite report writes nothing */
    before = c;
    rep[3] = R(NAN);
    CHECK_STATUS(msv_ctrl_report_applied(&c, rep), MSV_E_NONFINITE);
    CHECK(memcmp(&c, &before, sizeof c) == 0);
    /* a skipped sample: one sample of zero thrust on the model */
    memcpy(t1, c.thrust_prev, sizeof t1);
    CHECK_STATUS(msv_ctrl_skip(&c), MSV_OK);
    off_input(&in, 6u);
    CHECK_STATUS(msv_ctrl_step(&c, &in, &out), MSV_OK);
    for (i = 0; i < 7u; ++i) {
        const msv_real t0 = (R(1) - c.lag_a[i]) * t1[i];
        CHECK(c.thrust_prev[i] == t0 + (out.thrust[i] - t0) * c.lag_a[i]);
    }
    /* reset clears the model */
    CHECK_STATUS(msv_ctrl_reset(&c), MSV_OK);
    CHECK(test_maxabs(c.thrust_prev, NT) == 0.0 && test_maxabs(c.lag_mean, NT) == 0.0);
}

/* A failed thruster gets no command and no thrust in the model (the plant's is zero at once);
 * I-MPC (no observer) runs the same model */
static void test_faults_and_impc(void)
{
    msv_ctrl_config cfg;
    msv_ctrl c;
    msv_ctrl_input in;
    msv_ctrl_output out;
    unsigned k, kind;
    for (kind = 0; kind < 2u; ++kind) {
        lag_config(&cfg, R(0.5), 1);
        cfg.kind = kind ? MSV_CTRL_I_MPC : MSV_CTRL_DOB_MPC;
        CHECK_STATUS(msv_ctrl_init(&c, &cfg), MSV_OK);
        for (k = 0; k < 10u; ++k) {
            off_input(&in, k);
            if (k == 4u) {
                CHECK_STATUS(msv_ctrl_set_faults(&c, 1u << 2, NULL), MSV_OK);
            }
            CHECK_STATUS(msv_ctrl_step(&c, &in, &out), MSV_OK);
            if (k >= 4u) {
                CHECK(out.thrust[2] == R(0) && c.thrust_prev[2] == R(0) && c.lag_mean[2] == R(0));
            }
        }
        CHECK(test_maxabs(out.thrust, NT) > 0.0);
    }
}

/* The guards of the lag's arithmetic, on states at the edge of the range (set by hand: no
 * finite input reaches them from a clean state within the limits): a command that overflows
 * (no thrust limits), a mean thrust whose wrench overflows in the observer's term, and a
 * report that moves the model's state beyond the largest value. Each is refused with
 * MSV_E_NONFINITE and changes nothing but the re-prime flag (step) or nothing (report). */
static void test_overflow_guards(void)
{
    msv_ctrl_config cfg;
    msv_ctrl c, before;
    msv_ctrl_input in;
    msv_ctrl_output out;
    msv_real rep[NT];
    const double big = (sizeof(msv_real) == sizeof(float)) ? (double)FLT_MAX : DBL_MAX;
    unsigned i;
    lag_config(&cfg, R(1), 0);
    CHECK_STATUS(msv_ctrl_init(&c, &cfg), MSV_OK);
    off_input(&in, 0u);
    CHECK_STATUS(msv_ctrl_step(&c, &in, &out), MSV_OK);
    /* T_hat near the largest value: G (T_w - T_hat) overflows */
    c.thrust_prev[0] = R(0.95 * big);
    before = c;
    CHECK_STATUS(msv_ctrl_step(&c, &in, &out), MSV_E_NONFINITE);
    c.reprime = before.reprime;
    CHECK(memcmp(&c, &before, sizeof c) == 0);
    /* every T_hat at half the largest value: the command (-T_hat / 4) and both predictions are
     * finite, B T_mean (four stern thrusters in surge) is not */
    for (i = 0; i < NT; ++i) {
        c.thrust_prev[i] = R(0.5 * big);
    }
    before = c;
    CHECK_STATUS(msv_ctrl_step(&c, &in, &out), MSV_E_NONFINITE);
    c.reprime = before.reprime;
    CHECK(memcmp(&c, &before, sizeof c) == 0);
    /* a report whose error (big / 64 on one thruster: its wrench is finite) moves a state at
     * -0.99 big beyond the largest value */
    CHECK_STATUS(msv_ctrl_init(&c, &cfg), MSV_OK);
    CHECK_STATUS(msv_ctrl_step(&c, &in, &out), MSV_OK);
    c.thrust_prev[0] = R(-0.99 * big);
    memcpy(rep, c.lag_mean, sizeof rep);
    rep[0] = c.lag_mean[0] + R(-big / 64.0);
    before = c;
    CHECK_STATUS(msv_ctrl_report_applied(&c, rep), MSV_E_NONFINITE);
    CHECK(memcmp(&c, &before, sizeof c) == 0);
}

int main(void)
{
    test_config_checks();
    test_no_lag_is_bit_for_bit();
    test_prediction_is_the_plants_lag();
    test_command_gain();
    test_report_applied_and_reprime();
    test_faults_and_impc();
    test_overflow_guards();
    return check_report("test_ctrl_lag");
}
