/*
 * The flight checks of the controller (ctrl.h, docs/c_api.md; issue 22): the safe output
 * (zero, hold, ramp within the rate limits), the health flags, the inputs a step refuses
 * with their own statuses, the ABI stamp and the object's invariants.
 */
#include "test_vehicle.h"

/* 200 N/s on every thruster at dt = 0.05 s: 10 N per sample */
#define RATE 200.0
#define PER_SAMPLE (RATE * 0.05)

static void base(msv_ctrl_config *cfg, unsigned safe_mode)
{
    unsigned i;
    CHECK_STATUS(msv_ctrl_config_default(cfg), MSV_OK);
    test_vehicle(&cfg->vehicle);
    cfg->vehicle.use_limits = 1;
    for (i = 0; i < cfg->vehicle.n_thrusters; ++i) {
        cfg->thrust_rate_limit[i] = R(RATE);
    }
    cfg->safe_mode = safe_mode;
}

/* 20 m off in surge and 3 m in heave, at rest: the thrusters climb at their rate limit */
static void far_input(msv_ctrl_input *in)
{
    memset(in, 0, sizeof *in);
    in->eta_r[0] = R(20);
    in->eta_r[2] = R(3);
}

/* the largest |a_i - b_i| over n thrusters */
static double max_change(const msv_real *a, const msv_real *b, unsigned n)
{
    double m = 0.0;
    unsigned i;
    for (i = 0; i < n; ++i) {
        const double d = fabs((double)a[i] - (double)b[i]);
        m = d > m ? d : m;
    }
    return m;
}

/* a controller stepped 120 times towards the far reference: thrust of several hundred N */
static void climbed(msv_ctrl *c, unsigned safe_mode, msv_ctrl_output *out)
{
    msv_ctrl_config cfg;
    msv_ctrl_input in;
    unsigned k;
    base(&cfg, safe_mode);
    CHECK_STATUS(msv_ctrl_init(c, &cfg), MSV_OK);
    far_input(&in);
    for (k = 0; k < 120u; ++k) {
        CHECK_STATUS(msv_ctrl_step(c, &in, out), MSV_OK);
        CHECK(out->safe == MSV_SAFE_OUT_NONE);
    }
    CHECK(test_maxabs(out->thrust, c->alloc.n) > 300.0);
}

/* one bad sample in each mode: ramp moves no thruster by more than rate dt, and the next
 * good step's rate limits count from the ramped thrust; zero drops to 0 and climbs back at
 * rate dt; hold keeps the thrust exactly for safe_hold_time, then ramps */
static void test_safe_modes(void)
{
    static msv_ctrl c;
    msv_ctrl_output out, bad;
    msv_ctrl_input in;
    msv_real last[MSV_MAX_THRUSTERS];
    const double tol = PER_SAMPLE * (1.0 + 64.0 * TEST_EPS);
    unsigned k, i, n;

    /* ramp */
    climbed(&c, MSV_SAFE_RAMP, &out);
    n = c.alloc.n;
    memcpy(last, out.thrust, sizeof last);
    far_input(&in);
    in.nu[2] = R(NAN);
    CHECK_STATUS(msv_ctrl_step(&c, &in, &bad), MSV_E_NONFINITE);
    CHECK(bad.safe == MSV_SAFE_OUT_RAMP);
    CHECK(max_change(bad.thrust, last, n) <= tol);
    for (i = 0; i < n; ++i) {
        /* towards 0 by exactly 10 N (every thruster is above 10 N here or goes to 0) */
        const double want = fabs((double)last[i]) <= PER_SAMPLE
                                ? 0.0
                                : (double)last[i] - (last[i] > R(0) ? PER_SAMPLE : -PER_SAMPLE);
        CHECK(fabs((double)bad.thrust[i] - want) <= 64.0 * TEST_EPS * (fabs(want) + 1.0));
    }
    far_input(&in);
    CHECK_STATUS(msv_ctrl_step(&c, &in, &out), MSV_OK);
    CHECK(max_change(out.thrust, bad.thrust, n) <= tol);

    /* a skipped sample in ramp mode: msv_ctrl_safe_output gives the ramp, and repeated it
     * reaches 0 in at most max |T| / 10 N samples */
    {
        msv_real t[MSV_MAX_THRUSTERS], t0[MSV_MAX_THRUSTERS];
        unsigned safe = 99u, m;
        memcpy(t0, out.thrust, sizeof t0);
        CHECK_STATUS(msv_ctrl_safe_output(&c, t, &safe), MSV_OK);
        CHECK(safe == MSV_SAFE_OUT_RAMP && c.reprime == 1u);
        CHECK(max_change(t, t0, n) <= tol);
        m = (unsigned)(test_maxabs(t0, n) / PER_SAMPLE) + 1u;
        for (k = 0; k < m; ++k) {
            CHECK_STATUS(msv_ctrl_safe_output(&c, t, NULL), MSV_OK);
        }
        CHECK(test_maxabs(t, n) == 0.0);
        CHECK_STATUS(msv_ctrl_skip(&c), MSV_OK); /* the same, without the thrust */
        CHECK_STATUS(msv_ctrl_step(&c, &in, &out), MSV_OK);
        CHECK(test_maxabs(out.thrust, n) <= tol); /* climbs again from 0 */
    }

    /* zero: the letter's, the object unchanged but re-prime; back from 0 at 10 N a sample */
    climbed(&c, MSV_SAFE_ZERO, &out);
    {
        static msv_ctrl before;
        before = c;
        before.reprime = 1u;
        far_input(&in);
        in.eta[5] = R(1e7); /* psi 1e7 rad: its own status */
        CHECK_STATUS(msv_ctrl_step(&c, &in, &bad), MSV_E_ANGLE);
        CHECK(bad.safe == MSV_SAFE_OUT_ZERO && test_maxabs(bad.thrust, n) == 0.0);
        CHECK(memcmp(&before, &c, sizeof c) == 0);
        far_input(&in);
        CHECK_STATUS(msv_ctrl_step(&c, &in, &out), MSV_OK);
        CHECK(test_maxabs(out.thrust, n) <= tol);
    }

    /* hold for safe_hold_time = 0.2 s (4 samples), then ramp; a failed thruster at 0 */
    {
        msv_ctrl_config cfg;
        base(&cfg, MSV_SAFE_HOLD);
        cfg.safe_hold_time = R(0.2);
        CHECK_STATUS(msv_ctrl_init(&c, &cfg), MSV_OK);
        far_input(&in);
        for (k = 0; k < 120u; ++k) {
            CHECK_STATUS(msv_ctrl_step(&c, &in, &out), MSV_OK);
        }
        CHECK(c.safe_hold_steps == 4u);
        memcpy(last, out.thrust, sizeof last);
        in.eta[0] = R(-2e5); /* 200 km: beyond MSV_CTRL_POSITION_MAX */
        for (k = 0; k < 4u; ++k) {
            CHECK_STATUS(msv_ctrl_step(&c, &in, &bad), MSV_E_POSITION);
            CHECK(bad.safe == MSV_SAFE_OUT_HOLD && memcmp(bad.thrust, last, sizeof last) == 0);
        }
        CHECK_STATUS(msv_ctrl_step(&c, &in, &bad), MSV_E_POSITION);
        CHECK(bad.safe == MSV_SAFE_OUT_RAMP && max_change(bad.thrust, last, n) <= tol);
        CHECK(max_change(bad.thrust, last, n) >= PER_SAMPLE * (1.0 - 64.0 * TEST_EPS));
        memcpy(last, bad.thrust, sizeof last);
        CHECK_STATUS(msv_ctrl_set_faults(&c, 1u << 2, NULL), MSV_OK);
        in.nu[0] = R(INFINITY);
        CHECK_STATUS(msv_ctrl_step(&c, &in, &bad), MSV_E_NONFINITE);
        CHECK(bad.thrust[2] == R(0));
        for (i = 0; i < n; ++i) {
            CHECK(i == 2u || fabs((double)bad.thrust[i]) < fabs((double)last[i]) ||
                  bad.thrust[i] == R(0));
        }
        /* a good step ends the safe output: the next failure holds again */
        far_input(&in);
        CHECK_STATUS(msv_ctrl_step(&c, &in, &out), MSV_OK);
        CHECK(c.safe_count == 0u);
        in.nu[1] = R(NAN);
        CHECK_STATUS(msv_ctrl_step(&c, &in, &bad), MSV_E_NONFINITE);
        CHECK(bad.safe == MSV_SAFE_OUT_HOLD &&
              memcmp(bad.thrust, out.thrust, sizeof out.thrust) == 0);
    }
    /* the settings' ranges */
    {
        msv_ctrl_config cfg;
        base(&cfg, 3u);
        CHECK_STATUS(msv_ctrl_init(&c, &cfg), MSV_E_PARAM);
        base(&cfg, MSV_SAFE_HOLD);
        cfg.safe_hold_time = R(0);
        CHECK_STATUS(msv_ctrl_init(&c, &cfg), MSV_E_PARAM);
        cfg.safe_hold_time = R(MSV_CTRL_SAFE_HOLD_MAX * 1.001);
        CHECK_STATUS(msv_ctrl_init(&c, &cfg), MSV_E_PARAM);
        cfg.safe_hold_time = R(MSV_CTRL_SAFE_HOLD_MAX);
        CHECK_STATUS(msv_ctrl_init(&c, &cfg), MSV_OK);
        cfg.safe_hold_time = R(NAN);
        CHECK_STATUS(msv_ctrl_init(&c, &cfg), MSV_E_NONFINITE);
        base(&cfg, MSV_SAFE_RAMP);
        cfg.safe_hold_time = R(0); /* read with HOLD only */
        CHECK_STATUS(msv_ctrl_init(&c, &cfg), MSV_OK);
    }
}

/* the health flags: tracking beyond the thresholds, saturation beyond its time */
static void test_health(void)
{
    static msv_ctrl c;
    msv_ctrl_config cfg;
    msv_ctrl_input in;
    msv_ctrl_output out;
    unsigned k;
    base(&cfg, MSV_SAFE_ZERO);
    cfg.health_position_error = R(0.5);
    cfg.health_attitude_error = R(0.1);
    cfg.health_saturation_time = R(0.5); /* 10 samples */
    CHECK_STATUS(msv_ctrl_init(&c, &cfg), MSV_OK);
    CHECK(c.health_sat_steps == 10u);
    memset(&in, 0, sizeof in);
    in.eta[0] = R(0.3);
    in.eta[1] = R(0.3); /* 0.42 m: inside */
    CHECK_STATUS(msv_ctrl_step(&c, &in, &out), MSV_OK);
    CHECK((out.health & MSV_HEALTH_TRACKING) == 0u);
    in.eta[2] = R(0.3); /* 0.52 m: beyond */
    CHECK_STATUS(msv_ctrl_step(&c, &in, &out), MSV_OK);
    CHECK((out.health & MSV_HEALTH_TRACKING) != 0u);
    memset(&in, 0, sizeof in);
    in.eta[5] = R(2.0 * TEST_PI + 0.05); /* 0.05 rad once wrapped: inside */
    CHECK_STATUS(msv_ctrl_step(&c, &in, &out), MSV_OK);
    CHECK((out.health & MSV_HEALTH_TRACKING) == 0u);
    in.eta_r[3] = R(-0.15);
    CHECK_STATUS(msv_ctrl_step(&c, &in, &out), MSV_OK);
    CHECK((out.health & MSV_HEALTH_TRACKING) != 0u);
    /* from rest the far reference saturates (rate limits) from the first step: flagged after
     * more than 10 saturated steps, not before; a free step resets the count */
    CHECK_STATUS(msv_ctrl_reset(&c), MSV_OK);
    far_input(&in);
    for (k = 1; k <= 12u; ++k) {
        CHECK_STATUS(msv_ctrl_step(&c, &in, &out), MSV_OK);
        CHECK(out.sat_mask != 0u);
        CHECK(((out.health & MSV_HEALTH_SATURATED) != 0u) == (k > 10u));
        CHECK((out.health & MSV_HEALTH_TRACKING) != 0u);
    }
    memset(&in, 0, sizeof in);
    CHECK_STATUS(msv_ctrl_reset(&c), MSV_OK);
    CHECK_STATUS(msv_ctrl_step(&c, &in, &out), MSV_OK);
    CHECK(out.health == 0u && c.sat_count == 0u);
    /* off by default */
    base(&cfg, MSV_SAFE_ZERO);
    CHECK_STATUS(msv_ctrl_init(&c, &cfg), MSV_OK);
    far_input(&in);
    for (k = 0; k < 30u; ++k) {
        CHECK_STATUS(msv_ctrl_step(&c, &in, &out), MSV_OK);
        CHECK(out.health == 0u);
    }
    /* ranges */
    cfg.health_position_error = R(-1);
    CHECK_STATUS(msv_ctrl_init(&c, &cfg), MSV_E_PARAM);
    cfg.health_position_error = R(MSV_CTRL_HEALTH_POSITION_MAX * 1.001);
    CHECK_STATUS(msv_ctrl_init(&c, &cfg), MSV_E_PARAM);
    cfg.health_position_error = R(0);
    cfg.health_attitude_error = R(4);
    CHECK_STATUS(msv_ctrl_init(&c, &cfg), MSV_E_PARAM);
    cfg.health_attitude_error = R(0);
    cfg.health_saturation_time = R(MSV_CTRL_HEALTH_TIME_MAX * 1.001);
    CHECK_STATUS(msv_ctrl_init(&c, &cfg), MSV_E_PARAM);
    cfg.health_saturation_time = R(INFINITY);
    CHECK_STATUS(msv_ctrl_init(&c, &cfg), MSV_E_NONFINITE);
}

/* the inputs a step refuses, each limit just in and just out, eta and eta_r */
static void test_inputs(void)
{
    static msv_ctrl c, before;
    msv_ctrl_config cfg;
    msv_ctrl_input in;
    msv_ctrl_output out;
    msv_real t[MSV_MAX_THRUSTERS];
    unsigned j, i;
    base(&cfg, MSV_SAFE_ZERO);
    CHECK_STATUS(msv_ctrl_init(&c, &cfg), MSV_OK);
    for (j = 0; j < 6u; ++j) {
        const double lim = j < 3u ? MSV_CTRL_POSITION_MAX : MSV_CTRL_ANGLE_MAX;
        const msv_status want = j < 3u ? MSV_E_POSITION : MSV_E_ANGLE;
        memset(&in, 0, sizeof in);
        in.eta[j] = R(lim);
        in.eta_r[j] = R(-lim);
        CHECK_STATUS(msv_ctrl_step(&c, &in, &out), j < 3u ? MSV_OK : MSV_OK);
        in.eta[j] = R(lim * 1.0001);
        CHECK_STATUS(msv_ctrl_step(&c, &in, &out), want);
        in.eta[j] = R(0);
        in.eta_r[j] = R(-lim * 1.0001);
        CHECK_STATUS(msv_ctrl_step(&c, &in, &out), want);
    }
    memset(&in, 0, sizeof in);
    in.eta[0] = R(1e6);
    CHECK_STATUS(msv_ctrl_step(&c, &in, &out), MSV_E_POSITION);
    in.eta[5] = R(NAN); /* not finite comes first */
    CHECK_STATUS(msv_ctrl_step(&c, &in, &out), MSV_E_NONFINITE);
    /* a reported thrust beyond a limit by more than 10 % of the range: MSV_E_THRUST, nothing
     * written; within the margin it is taken */
    memset(&in, 0, sizeof in);
    CHECK_STATUS(msv_ctrl_step(&c, &in, &out), MSV_OK);
    for (i = 0; i < c.alloc.n; ++i) {
        const double lo = (double)c.alloc.t_min[i], hi = (double)c.alloc.t_max[i];
        const double m = MSV_CTRL_REPORT_MARGIN * (-lo > hi ? -lo : hi);
        memcpy(t, out.thrust, sizeof t);
        before = c;
        t[i] = R(hi + 1.01 * m);
        CHECK_STATUS(msv_ctrl_report_applied(&c, t), MSV_E_THRUST);
        t[i] = R(lo - 1.01 * m);
        CHECK_STATUS(msv_ctrl_report_applied(&c, t), MSV_E_THRUST);
        t[i] = R(1e6);
        CHECK_STATUS(msv_ctrl_report_applied(&c, t), MSV_E_THRUST);
        CHECK(memcmp(&before, &c, sizeof c) == 0);
        t[i] = R(hi + 0.99 * m);
        CHECK_STATUS(msv_ctrl_report_applied(&c, t), MSV_OK);
        c = before;
    }
    /* without thrust limits only finiteness */
    base(&cfg, MSV_SAFE_ZERO);
    cfg.vehicle.use_limits = 0;
    CHECK_STATUS(msv_ctrl_init(&c, &cfg), MSV_OK);
    CHECK_STATUS(msv_ctrl_step(&c, &in, &out), MSV_OK);
    memcpy(t, out.thrust, sizeof t);
    t[0] = R(1e6);
    CHECK_STATUS(msv_ctrl_report_applied(&c, t), MSV_OK);
    t[0] = R(INFINITY);
    CHECK_STATUS(msv_ctrl_report_applied(&c, t), MSV_E_NONFINITE);
}

/* the ABI stamp: another layout gets MSV_E_ABI with nothing written; an object without
 * init's stamp, or with a thruster count out of range, is refused by the step */
static void test_abi(void)
{
    static msv_ctrl c, before;
    msv_ctrl_config cfg, pattern;
    msv_ctrl_input in;
    msv_ctrl_output out;
    memset(&cfg, 0xA5, sizeof cfg);
    pattern = cfg;
    /* a caller built with 6 thrusters sees smaller structs: 2 thrusters' arrays fewer */
    CHECK_STATUS(msv_ctrl_config_default_abi(&cfg, MSV_CTRL_ABI - 64u, MSV_CTRL_ABI_VERSION),
                 MSV_E_ABI);
    CHECK_STATUS(msv_ctrl_config_default_abi(&cfg, MSV_CTRL_ABI, MSV_CTRL_ABI_VERSION + 1u),
                 MSV_E_ABI);
    CHECK(memcmp(&cfg, &pattern, sizeof cfg) == 0);
    CHECK_STATUS(msv_ctrl_config_default_abi(NULL, MSV_CTRL_ABI, MSV_CTRL_ABI_VERSION),
                 MSV_E_NULL);
    base(&cfg, MSV_SAFE_ZERO);
    CHECK(cfg.abi == MSV_CTRL_ABI && cfg.abi_version == MSV_CTRL_ABI_VERSION);
    cfg.abi = 0u; /* a configuration not from msv_ctrl_config_default */
    CHECK_STATUS(msv_ctrl_init(&c, &cfg), MSV_E_ABI);
    cfg.abi = MSV_CTRL_ABI;
    cfg.abi_version = 0u;
    CHECK_STATUS(msv_ctrl_init(&c, &cfg), MSV_E_ABI);
    cfg.abi_version = MSV_CTRL_ABI_VERSION;
    CHECK_STATUS(msv_ctrl_init(&c, &cfg), MSV_OK);
    memset(&in, 0, sizeof in);
    c.abi ^= 1u;
    before = c;
    memset(&out, 0x55, sizeof out);
    CHECK_STATUS(msv_ctrl_step(&c, &in, &out), MSV_E_CORRUPT);
    CHECK(test_maxabs(out.thrust, MSV_MAX_THRUSTERS) == 0.0 && out.safe == MSV_SAFE_OUT_ZERO);
    CHECK(memcmp(&before, &c, sizeof c) == 0);
    CHECK_STATUS(msv_ctrl_skip(&c), MSV_E_CORRUPT);
    CHECK_STATUS(msv_ctrl_set_faults(&c, 1u, NULL), MSV_E_CORRUPT);
    CHECK_STATUS(msv_ctrl_report_applied(&c, out.thrust), MSV_E_CORRUPT);
    c.abi ^= 1u;
    CHECK_STATUS(msv_ctrl_step(&c, &in, &out), MSV_OK);
    c.alloc.n = 200u;
    CHECK_STATUS(msv_ctrl_step(&c, &in, &out), MSV_E_CORRUPT);
    c.alloc.n = (unsigned char)MSV_MAX_THRUSTERS;
    c.alloc_warm.lo_set = 1u << 20;
    CHECK_STATUS(msv_ctrl_step(&c, &in, &out), MSV_E_CORRUPT);
}

/* the allocator's weight and rate ranges and the navigator's dt (alloc.h, nav.h), each
 * limit just in and just out, through msv_ctrl_init and msv_nav_init */
static void test_more_ranges(void)
{
    static msv_ctrl c;
    static msv_nav nav;
    msv_ctrl_config cfg;
    msv_nav_config ncfg;
    const double in_out[3][2][2] = {
        {{MSV_ALLOC_WEIGHT_MIN, MSV_ALLOC_WEIGHT_MIN * 0.999},
         {MSV_ALLOC_WEIGHT_MAX, MSV_ALLOC_WEIGHT_MAX * 1.001}},
        {{0.0, -1.0}, {MSV_ALLOC_RATE_MAX, MSV_ALLOC_RATE_MAX * 1.001}},
        {{MSV_NAV_DT_MIN, MSV_NAV_DT_MIN * 0.999}, {MSV_NAV_DT_MAX, MSV_NAV_DT_MAX * 1.001}},
    };
    unsigned k, side;
    for (k = 0; k < 2u; ++k) {
        for (side = 0; side < 2u; ++side) {
            unsigned j;
            for (j = 0; j < 2u; ++j) {
                base(&cfg, MSV_SAFE_ZERO);
                if (k == 0u) {
                    cfg.alloc_weight[3] = R(in_out[k][side][j]);
                } else {
                    cfg.thrust_rate_limit[5] = R(in_out[k][side][j]);
                }
                CHECK_STATUS(msv_ctrl_init(&c, &cfg), j == 0u ? MSV_OK : MSV_E_PARAM);
            }
        }
    }
    for (side = 0; side < 2u; ++side) {
        CHECK_STATUS(msv_nav_config_default(&ncfg), MSV_OK);
        ncfg.dt = R(in_out[2][side][0]);
        CHECK_STATUS(msv_nav_init(&nav, &ncfg), MSV_OK);
        ncfg.dt = R(in_out[2][side][1]);
        CHECK_STATUS(msv_nav_init(&nav, &ncfg), MSV_E_DT);
    }
}

int main(void)
{
    test_more_ranges();
    test_safe_modes();
    test_health();
    test_inputs();
    test_abi();
    return check_report("test_flight");
}
