/* msvctl -- controller object: DOB-MPC, I-MPC, DOB-SMC behind one interface. */
#include <string.h>

#include "msvctl/ctrl.h"
#include "msv_internal.h"

#define MSV_CTRL_PI 3.14159265358979323846

/* (a function of the step kept out of its callers' frames: the deepest stack path of a step
 * is its caller's frame plus the allocator's, docs/firmware.md) */
#if defined(__GNUC__)
#define MSV_STEP_NOINLINE __attribute__((noinline))
#else
#define MSV_STEP_NOINLINE
#endif

msv_status msv_ctrl_config_default_abi(msv_ctrl_config *cfg, unsigned abi,
                                       unsigned abi_version)
{
    unsigned i;
    if (cfg == NULL) {
        return MSV_E_NULL;
    }
    if (abi != MSV_CTRL_ABI || abi_version != MSV_CTRL_ABI_VERSION) {
        return MSV_E_ABI; /* the caller's struct is not this one: nothing is written */
    }
    (void)memset(cfg, 0, sizeof(*cfg));
    cfg->abi = abi;
    cfg->abi_version = abi_version;
    /* the letter's settings ("Simulation tests"); Lambda = 70/s is the letter's L = 70 read as a
     * bandwidth (docs/design.md section 1) */
    cfg->kind = MSV_CTRL_DOB_MPC;
    cfg->dt = MSV_R(0.05);
    cfg->Tp = MSV_R(2);
    cfg->rc = 0u;
    for (i = 0; i < 6u; ++i) {
        cfg->observer_bandwidth[i] = MSV_R(70);
    }
    for (i = 0; i < (unsigned)MSV_MAX_THRUSTERS; ++i) {
        cfg->alloc_weight[i] = MSV_R(1);
        cfg->thrust_rate_limit[i] = MSV_R(0);
    }
    for (i = 0; i < 6u; ++i) {
        cfg->wrench_weight[i] = MSV_R(1);
        cfg->axis_priority[i] = 0u;
    }
    cfg->k_i = MSV_R(50);
    cfg->integral_limit = MSV_R(1000);
    cfg->c_s = MSV_R(5);
    cfg->k_s = MSV_R(0.5);
    cfg->boundary_layer = MSV_R(0);
    /* 80 deg: ||T(theta)|| and the J_dot terms of the law grow like 1/cos(theta), 5.8 here
     * (57 at 89 deg, 573 at 89.9 deg); a manned submersible never dives this steep */
    cfg->pitch_limit = MSV_R(80.0 * MSV_CTRL_PI / 180.0);
    cfg->observer_order = 1u;
    /* the bounded worst-case step (ctrl.h, docs/firmware.md) */
    cfg->alloc_step_iter = MSV_CTRL_STEP_ITER_DEFAULT;
    /* the lag compensation's largest gain (ctrl.h); thrust_time_constant stays 0 (no lag) */
    cfg->thrust_lag_gain = MSV_R(MSV_CTRL_LAG_GAIN_DEFAULT);
    /* pose_filter_gain and velocity_filter_bandwidth stay 0 (off) from the memset, and so do
     * safe_mode (MSV_SAFE_ZERO) and the health thresholds (off) */
    cfg->safe_hold_time = MSV_R(1);
    return MSV_OK;
}

/* round(x / dt) of a time already checked in (0, its maximum]: at least 1 */
static unsigned samples_of(msv_real t, msv_real dt)
{
    const msv_real k = t / dt + MSV_R(0.5);
    return (k >= MSV_R(1)) ? (unsigned)k : 1u;
}

/* the mean's share b = 1 - (1 - exp(-x)) / x of a first-order lag's step over one sample,
 * x = dt / tc, given a = 1 - exp(-x): below x = 0.2 its series x/2 - x^2/6 + x^3/24 - x^4/120
 * + x^5/720 (truncation below x^5 / 2520 relative, 1.3e-7 at 0.2; the difference 1 - a / x
 * would lose up to all the digits of b ~ x/2 to the rounding of a), above it 1 - a / x (its
 * rounding about 10 eps relative at 0.2, less beyond) */
static msv_real lag_mean_share(msv_real x, msv_real a)
{
    if (x < MSV_R(0.2)) {
        return x * (MSV_R(0.5) -
                    x * (MSV_R(1.0 / 6.0) -
                         x * (MSV_R(1.0 / 24.0) - x * (MSV_R(1.0 / 120.0) - x * MSV_R(1.0 / 720.0)))));
    }
    return MSV_R(1) - a / x;
}

/* a discrete pole exp(-x) in ctrl.h's range: MSV_CTRL_POLE_DT_MIN <= x <= x_max, and the pole
 * as init computes it 0 <= exp(-x) < 1 (checked before anything is written) */
static int pole_ok(msv_real x, msv_real x_max)
{
    const msv_real p = MSV_EXP(-x);
    return x >= MSV_R(MSV_CTRL_POLE_DT_MIN) && x <= x_max && p >= MSV_R(0) && p < MSV_R(1);
}

/* the smallest diagonal entry of M = M_RB + M_A (msv_model_mass_matrix): m + M_A,jj in
 * translation, I_g,jj + m (|r_g|^2 - r_g,j^2) + M_A,jj in rotation */
static msv_real mass_diag_min(const msv_vehicle *v)
{
    const msv_real r2 = v->r_g[0] * v->r_g[0] + v->r_g[1] * v->r_g[1] + v->r_g[2] * v->r_g[2];
    msv_real lo = v->mass + v->added_mass[0][0];
    unsigned j;
    for (j = 0; j < 6u; ++j) {
        const msv_real d = j < 3u ? v->mass + v->added_mass[j][j]
                                  : v->inertia_cg[j - 3u][j - 3u] +
                                        v->mass * (r2 - v->r_g[j - 3u] * v->r_g[j - 3u]) +
                                        v->added_mass[j][j];
        lo = d < lo ? d : lo;
    }
    return lo;
}

/* the gains of the law of cfg's kind (ctrl.h): DOB-SMC's relative to dt, I-MPC's integral
 * gain by the nominal loop's stability and its clamp; the other kinds' gains are not kept
 * (their signs are checked by the caller) */
static msv_status check_law(const msv_ctrl_config *cfg, msv_real k0, msv_real k1)
{
    const msv_real g_max = MSV_R(MSV_CTRL_GAIN_DT_MAX);
    if (cfg->kind == MSV_CTRL_DOB_SMC) {
        msv_real g = cfg->c_s;
        if (cfg->boundary_layer > MSV_R(0)) {
            g += cfg->k_s / cfg->boundary_layer; /* the layer's linear gain on eps */
        }
        if (!(cfg->c_s * cfg->dt < g_max) || !(g * cfg->dt < g_max) ||
            cfg->k_s > MSV_R(MSV_CTRL_K_S_MAX)) {
            return MSV_E_PARAM;
        }
    } else if (cfg->kind == MSV_CTRL_I_MPC) {
        if (!(cfg->k_i < k0 * k1 * mass_diag_min(&cfg->vehicle)) ||
            cfg->integral_limit > MSV_R(MSV_CTRL_INTEGRAL_LIMIT_MAX)) {
            return MSV_E_PARAM;
        }
    } else {
        /* DOB-MPC: no gains of its own beyond the poles (checked by the caller) */
    }
    return MSV_OK;
}

static msv_status check_config(const msv_ctrl_config *cfg)
{
    const msv_real dt = cfg->dt, x_max = MSV_R(MSV_CTRL_POLE_DT_MAX);
    msv_real k0, k1;
    msv_status st;
    unsigned i;
    if (cfg->abi != MSV_CTRL_ABI || cfg->abi_version != MSV_CTRL_ABI_VERSION) {
        return MSV_E_ABI; /* not from this build's msv_ctrl_config_default */
    }
    if (cfg->kind != MSV_CTRL_DOB_MPC && cfg->kind != MSV_CTRL_I_MPC &&
        cfg->kind != MSV_CTRL_DOB_SMC) {
        return MSV_E_KIND;
    }
    st = msv_vehicle_check(&cfg->vehicle);
    if (st != MSV_OK) {
        return st;
    }
    if (!MSV_ISFINITE(cfg->dt) || !MSV_ISFINITE(cfg->Tp) ||
        !msv_all_finite(cfg->observer_bandwidth, 6) ||
        !msv_all_finite(cfg->alloc_weight, cfg->vehicle.n_thrusters) ||
        !MSV_ISFINITE(cfg->k_i) || !MSV_ISFINITE(cfg->integral_limit) ||
        !MSV_ISFINITE(cfg->c_s) || !MSV_ISFINITE(cfg->k_s) ||
        !MSV_ISFINITE(cfg->boundary_layer) || !MSV_ISFINITE(cfg->pitch_limit) ||
        !msv_all_finite(cfg->pose_filter_gain, 6) ||
        !msv_all_finite(cfg->velocity_filter_bandwidth, 6) ||
        !msv_all_finite(cfg->thrust_time_constant, cfg->vehicle.n_thrusters) ||
        !MSV_ISFINITE(cfg->thrust_lag_gain) || !MSV_ISFINITE(cfg->safe_hold_time) ||
        !MSV_ISFINITE(cfg->health_position_error) ||
        !MSV_ISFINITE(cfg->health_attitude_error) ||
        !MSV_ISFINITE(cfg->health_saturation_time)) {
        return MSV_E_NONFINITE;
    }
    if (!(dt >= MSV_R(MSV_CTRL_DT_MIN)) || !(dt <= MSV_R(MSV_CTRL_DT_MAX))) {
        return MSV_E_DT;
    }
    /* the horizon by its gains as init computes them: finite, and k1 dt below the sampled
     * loop's limit (Tp > 1.25 dt) */
    if (!(cfg->Tp <= MSV_R(MSV_CTRL_TP_MAX)) || msv_mpc_gains(cfg->Tp, 0u, &k0, &k1) != MSV_OK ||
        !MSV_ISFINITE(k0) || !(k1 * dt < MSV_R(MSV_CTRL_GAIN_DT_MAX))) {
        return MSV_E_HORIZON;
    }
    if (cfg->rc != 0u || cfg->k_i < MSV_R(0) || !(cfg->integral_limit > MSV_R(0)) ||
        !(cfg->c_s > MSV_R(0)) || cfg->k_s < MSV_R(0) || cfg->boundary_layer < MSV_R(0)) {
        return MSV_E_PARAM;
    }
    st = check_law(cfg, k0, k1);
    if (st != MSV_OK) {
        return st;
    }
    if (!(cfg->pitch_limit > MSV_R(0)) || cfg->pitch_limit > MSV_R(MSV_CTRL_PI / 2.0)) {
        return MSV_E_PARAM;
    }
    for (i = 0; i < 6u; ++i) {
        const msv_real kc = cfg->pose_filter_gain[i], bv = cfg->velocity_filter_bandwidth[i];
        if (kc < MSV_R(0) || bv < MSV_R(0) || (kc > MSV_R(0) && !pole_ok(kc * dt, x_max)) ||
            (bv > MSV_R(0) && !pole_ok(bv * dt, x_max))) {
            return MSV_E_PARAM;
        }
    }
    for (i = 0; i < cfg->vehicle.n_thrusters; ++i) {
        /* a lag's pole exp(-dt / tc) has no upper bound on dt / tc: a lag far shorter than
         * the sample is the lag-free step (a = 1) */
        const msv_real tc = cfg->thrust_time_constant[i];
        if (tc < MSV_R(0) || (tc > MSV_R(0) && (!(tc <= MSV_R(MSV_CTRL_LAG_TC_MAX)) ||
                                                  !pole_ok(dt / tc, dt / tc)))) {
            return MSV_E_PARAM;
        }
    }
    if (!(cfg->thrust_lag_gain >= MSV_R(1))) {
        return MSV_E_PARAM;
    }
    /* the safe output and the health thresholds (ctrl.h) */
    if (cfg->safe_mode > (unsigned)MSV_SAFE_RAMP ||
        (cfg->safe_mode == (unsigned)MSV_SAFE_HOLD &&
         (!(cfg->safe_hold_time > MSV_R(0)) ||
          cfg->safe_hold_time > MSV_R(MSV_CTRL_SAFE_HOLD_MAX))) ||
        cfg->health_position_error < MSV_R(0) ||
        cfg->health_position_error > MSV_R(MSV_CTRL_HEALTH_POSITION_MAX) ||
        cfg->health_attitude_error < MSV_R(0) ||
        cfg->health_attitude_error > MSV_R(MSV_CTRL_HEALTH_ATTITUDE_MAX) ||
        cfg->health_saturation_time < MSV_R(0) ||
        cfg->health_saturation_time > MSV_R(MSV_CTRL_HEALTH_TIME_MAX)) {
        return MSV_E_PARAM;
    }
    /* the observer's own rules (msv_ndob_init_order) and ctrl.h's range of its poles, checked
     * here so that init can fill the object in place once the allocator has accepted its
     * part */
    for (i = 0; i < 6u; ++i) {
        if (!pole_ok(cfg->observer_bandwidth[i] * dt, x_max)) {
            return MSV_E_BANDWIDTH;
        }
    }
    if (cfg->observer_order != 1u && cfg->observer_order != 2u) {
        return MSV_E_PARAM;
    }
    /* a step budget (over every level of the allocation, with axis priorities too) fits
     * msv_ctrl.alloc_step_iter */
    if (cfg->alloc_step_iter > 255u) {
        return MSV_E_PARAM;
    }
    return MSV_OK;
}

msv_status msv_ctrl_init(msv_ctrl *c, const msv_ctrl_config *cfg)
{
    msv_alloc_config ac;
    msv_status st;
    unsigned i, j;
    size_t a_begin, a_end;
    if (c == NULL || cfg == NULL) {
        return MSV_E_NULL;
    }
    st = check_config(cfg);
    if (st != MSV_OK) {
        return st;
    }
    (void)msv_alloc_config_default(&ac);
    for (i = 0; i < (unsigned)MSV_MAX_THRUSTERS; ++i) {
        ac.weight[i] = cfg->alloc_weight[i];
        ac.rate_limit[i] = cfg->thrust_rate_limit[i];
    }
    for (i = 0; i < 6u; ++i) {
        ac.wrench_weight[i] = cfg->wrench_weight[i];
        ac.priority[i] = cfg->axis_priority[i];
    }
    ac.wrench_matrix = &cfg->wrench_matrix[0][0];
    ac.method = cfg->alloc_method;
    ac.max_iter = cfg->alloc_max_iter;
    /* the allocator checks its part and writes c->alloc only when it succeeds */
    st = msv_alloc_init(&c->alloc, &cfg->vehicle, &ac);
    if (st != MSV_OK) {
        return st;
    }
    /* nothing below can fail: the rest of the object is filled in place (no temporary
     * copy of the whole controller on the stack), padding included */
    a_begin = offsetof(msv_ctrl, alloc);
    a_end = a_begin + sizeof(c->alloc);
    (void)memset(c, 0, a_begin);
    (void)memset((char *)c + a_end, 0, sizeof(*c) - a_end);
    /* cannot fail: bandwidth, dt and order were validated by check_config */
    (void)msv_ndob_init_order(&c->ndob, cfg->observer_bandwidth, cfg->dt, cfg->observer_order);
    /* cannot fail: Tp and rc were validated by check_config (and these gains with it) */
    (void)msv_mpc_gains(cfg->Tp, cfg->rc, &c->k0, &c->k1);
    c->kind = (unsigned char)cfg->kind;
    c->alloc_step_iter = (unsigned char)cfg->alloc_step_iter;
    msv_hydro_of(&cfg->vehicle, &c->hydro);
    msv_mass_packed(&cfg->vehicle, c->M);
    if (cfg->kind == MSV_CTRL_I_MPC) {
        c->law.impc.k_i = cfg->k_i;
        c->law.impc.integral_limit = cfg->integral_limit;
    } else if (cfg->kind == MSV_CTRL_DOB_SMC) {
        c->law.smc.c_s = cfg->c_s;
        c->law.smc.k_s = cfg->k_s;
        c->law.smc.boundary_layer = cfg->boundary_layer;
    } else {
        /* DOB-MPC: the law has no gains of its own (c->law is not read) */
    }
    c->cos_pitch_limit = MSV_COS(cfg->pitch_limit);
    /* the lag model (ctrl.h): the end thrust's share a as msv_plant_set_thrusters' lag
     * computes it over a sub-step of dt, the mean's b */
    c->lag_gain = cfg->thrust_lag_gain;
    for (i = 0; i < (unsigned)MSV_MAX_THRUSTERS; ++i) {
        c->lag_a[i] = MSV_R(1);
        c->lag_b[i] = MSV_R(1);
        if (i < cfg->vehicle.n_thrusters && cfg->thrust_time_constant[i] > MSV_R(0)) {
            const msv_real tc = cfg->thrust_time_constant[i];
            c->lag_on = (unsigned char)(c->lag_on | 1u << i);
            c->lag_a[i] = MSV_R(1) - MSV_EXP(-cfg->dt / tc);
            c->lag_b[i] = lag_mean_share(cfg->dt / tc, c->lag_a[i]);
        }
    }
    for (j = 0; j < 6u; ++j) {
        if (cfg->pose_filter_gain[j] > MSV_R(0)) {
            c->pose_on = (unsigned char)(c->pose_on | 1u << j);
            c->pose_alpha[j] = MSV_R(1) - MSV_EXP(-cfg->pose_filter_gain[j] * cfg->dt);
        }
        if (cfg->velocity_filter_bandwidth[j] > MSV_R(0)) {
            c->vel_on = (unsigned char)(c->vel_on | 1u << j);
            c->vel_phi[j] = MSV_EXP(-cfg->velocity_filter_bandwidth[j] * cfg->dt);
        }
    }
    c->safe_mode = (unsigned char)cfg->safe_mode;
    c->safe_hold_steps =
        (cfg->safe_mode == (unsigned)MSV_SAFE_HOLD) ? samples_of(cfg->safe_hold_time, cfg->dt) : 0u;
    c->health_pos2 = cfg->health_position_error * cfg->health_position_error;
    c->health_att = cfg->health_attitude_error;
    c->health_sat_steps = (cfg->health_saturation_time > MSV_R(0))
                              ? samples_of(cfg->health_saturation_time, cfg->dt)
                              : 0u;
    c->abi = MSV_CTRL_ABI;
    c->reprime = 1u;
    c->initialised = 1u;
    return MSV_OK;
}

msv_status msv_ctrl_reset(msv_ctrl *c)
{
    if (c == NULL) {
        return MSV_E_NULL;
    }
    if (!c->initialised) {
        return MSV_E_NOT_INIT;
    }
    msv_zero(c->integral, 6);
    msv_zero(c->thrust_prev, MSV_MAX_THRUSTERS);
    msv_zero(c->lag_mean, MSV_MAX_THRUSTERS);
    msv_zero(c->pose_off, 6);
    msv_zero(c->eta_prev, 6);
    c->last_axis_limited = 0u;
    c->safe_count = 0u;
    c->sat_count = 0u;
    (void)msv_alloc_warm_clear(&c->alloc_warm);
    c->steps = 0UL;
    c->reprime = 1u;
    return msv_ndob_reset(&c->ndob); /* and the velocity pre-filter's state, ndob.nu_prev */
}

static msv_real sum6(const msv_real x[6])
{
    return ((x[0] + x[1]) + (x[2] + x[3])) + (x[4] + x[5]);
}

/* the sums of |x| over the positions and over the angles of eta and eta_r (input_range) */
static void pose_sums(const msv_ctrl_input *in, msv_real *sp, msv_real *sa)
{
    const msv_real *const e = in->eta, *const r = in->eta_r;
    *sp = ((MSV_FABS(e[0]) + MSV_FABS(e[1])) + MSV_FABS(e[2])) +
          ((MSV_FABS(r[0]) + MSV_FABS(r[1])) + MSV_FABS(r[2]));
    *sa = ((MSV_FABS(e[3]) + MSV_FABS(e[4])) + MSV_FABS(e[5])) +
          ((MSV_FABS(r[3]) + MSV_FABS(r[4])) + MSV_FABS(r[5]));
}

/* every input finite: a finite sum of all 30 (the poses' as magnitudes, which input_range
 * reuses) has only finite terms (msv_all_finite); the arrays one by one only when the sum
 * is not finite */
static int input_finite(const msv_ctrl_input *in, msv_real sp, msv_real sa)
{
    const msv_real s = (sp + sa) + (sum6(in->nu) + sum6(in->eta_dot_r)) + sum6(in->eta_ddot_r);
    if (MSV_ISFINITE(s) != 0) {
        return 1;
    }
    return msv_all_finite(in->eta, 6) && msv_all_finite(in->nu, 6) &&
           msv_all_finite(in->eta_r, 6) && msv_all_finite(in->eta_dot_r, 6) &&
           msv_all_finite(in->eta_ddot_r, 6);
}

/* the input's poses within ctrl.h's plausible range (after input_finite) */
static msv_status input_range(const msv_ctrl_input *in, msv_real sp, msv_real sa)
{
    const msv_real p = MSV_R(MSV_CTRL_POSITION_MAX), a = MSV_R(MSV_CTRL_ANGLE_MAX);
    const msv_real *const e = in->eta, *const r = in->eta_r;
    unsigned j;
    /* one comparison per kind when the sum of the magnitudes (pose_sums) is within the
     * limit (each term is then too), the terms one by one only when it is not */
    if (sp <= p && sa <= a) {
        return MSV_OK;
    }
    for (j = 0; j < 3u; ++j) {
        if (!(MSV_FABS(e[j]) <= p) || !(MSV_FABS(r[j]) <= p)) {
            return MSV_E_POSITION;
        }
    }
    for (j = 3; j < 6u; ++j) {
        if (!(MSV_FABS(e[j]) <= a) || !(MSV_FABS(r[j]) <= a)) {
            return MSV_E_ANGLE;
        }
    }
    return MSV_OK;
}

static msv_real switching(msv_real eps, msv_real layer)
{
    if (layer > MSV_R(0)) {
        msv_real s = eps / layer;
        return s > MSV_R(1) ? MSV_R(1) : (s < MSV_R(-1) ? MSV_R(-1) : s);
    }
    return eps > MSV_R(0) ? MSV_R(1) : (eps < MSV_R(0) ? MSV_R(-1) : MSV_R(0));
}

/* the pose and velocity the law uses: the measurement, or its pre-filtered value (ctrl.h);
 * only called while a filter is on and the controller is not re-priming. af and rate are
 * scratch space of the caller's (its attitude, recomputed from eta_m when the pose filter
 * is on, and a vector not yet in use): the step's frame stays small */
static void prefilter(const msv_ctrl *c, const msv_ctrl_input *in, msv_real eta_m[6],
                      msv_real nu_m[6], msv_real off[6], msv_att *af, msv_real rate[6])
{
    const msv_real h = c->ndob.h;
    unsigned j;
    if (c->pose_on != 0u) {
        /* the attitude of eta_f = eta_prev + o, which a step accepted (it refused the gimbal
         * pose): J(eta_f) exists (rate is scratch until J nu is written into it) */
        for (j = 0; j < 6u; ++j) {
            rate[j] = c->eta_prev[j] + c->pose_off[j];
        }
        msv_att_eval_ext(rate, af);
        msv_att_J_mul(af, in->nu, rate);
        for (j = 0; j < 6u; ++j) {
            if (((c->pose_on >> j) & 1u) != 0u) {
                /* eta_p - eta_k = o + (eta_prev - eta_k) + h J nu: small terms only */
                msv_real d = (c->pose_off[j] + (c->eta_prev[j] - in->eta[j])) + h * rate[j];
                if (j >= 3u) {
                    d = msv_wrap_pi(d);
                }
                off[j] = (MSV_R(1) - c->pose_alpha[j]) * d;
                eta_m[j] = in->eta[j] + off[j];
            }
        }
    }
    for (j = 0; j < 6u; ++j) {
        if (((c->vel_on >> j) & 1u) != 0u) {
            nu_m[j] = in->nu[j] + c->vel_phi[j] * (c->ndob.nu_prev[j] - in->nu[j]);
        }
    }
}

static int pitch_ok(const msv_ctrl *c, msv_real cth)
{
    return !(MSV_FABS(cth) < c->cos_pitch_limit);
}

/* the commanded acceleration of the law (ctrl.h), less J_dot nu: v = a_cmd - jdn, in place */
static void law(const msv_ctrl *c, const msv_ctrl_input *in, const msv_real eta_m[6],
                const msv_real eta_dot[6], msv_real e[6], msv_real v[6])
{
    unsigned j;
    for (j = 0; j < 6u; ++j) {
        e[j] = eta_m[j] - in->eta_r[j];
    }
    for (j = 3; j < 6u; ++j) {
        e[j] = msv_wrap_pi(e[j]); /* shortest way round for the angles */
    }
    if (c->kind == (unsigned char)MSV_CTRL_DOB_SMC) {
        const msv_real c_s = c->law.smc.c_s, k_s = c->law.smc.k_s;
        const msv_real layer = c->law.smc.boundary_layer;
        for (j = 0; j < 6u; ++j) {
            /* eps = e_dot + c_s e driven by eps_dot = -K_s sign(eps) */
            const msv_real edot = eta_dot[j] - in->eta_dot_r[j];
            const msv_real eps = edot + c_s * e[j];
            v[j] = in->eta_ddot_r[j] - c_s * edot - k_s * switching(eps, layer) - v[j];
        }
    } else {
        const msv_real k0 = c->k0, k1 = c->k1;
        for (j = 0; j < 6u; ++j) {
            /* law (13) with r_c = 0: e_ddot = -k0 e - k1 e_dot */
            const msv_real edot = eta_dot[j] - in->eta_dot_r[j];
            v[j] = in->eta_ddot_r[j] - k0 * e[j] - k1 * edot - v[j];
        }
    }
}

/* y = J' x: one copy of the product for both of I-MPC's uses */
static MSV_STEP_NOINLINE void impc_jt(const msv_att *a, const msv_real x[6], msv_real y[6])
{
    msv_att_Jt_mul(a, x, y);
}

/* y = J'^-1 x = blockdiag(R, T'^-1) x, T'^-1 = (T^-1)' = [[1, 0, 0], [0, c_ph, -s_ph],
 * [-s_th, c_th s_ph, c_th c_ph]] (the transpose of msv_att_Jinv_mul's T^-1) */
static void jt_inv_mul(const msv_att *a, const msv_real x[6], msv_real y[6])
{
    unsigned i;
    for (i = 0; i < 3u; ++i) {
        y[i] = a->R[i][0] * x[0] + a->R[i][1] * x[1] + a->R[i][2] * x[2];
    }
    y[3] = x[3];
    y[4] = a->cph * x[4] + -a->sph * x[5];
    y[5] = -a->sth * x[3] + a->cth * a->sph * x[4] + a->cth * a->cph * x[5];
}

/* I-MPC: tau = M nu_dot + n - K_I J(eta)' integral (W_hat = 0), with the clamped integral.
 * Conditional integration per axis (ctrl.h): the increment e h, less its part that would
 * drive the body axes the last step's allocation fell short on; without such axes exactly
 * e h */
static void impc_tau(const msv_ctrl *c, const msv_att *att, const msv_real e[6],
                     const msv_real Mnud[6], const msv_real n_k[6], msv_real integ[6],
                     msv_real tau[6])
{
    msv_real jt[6];
    const msv_real h = c->ndob.h, lim = c->law.impc.integral_limit, k_i = c->law.impc.k_i;
    const unsigned held = c->last_axis_limited;
    unsigned j;
    for (j = 0; j < 6u; ++j) {
        integ[j] = e[j] * h;
    }
    if (held != 0u) {
        /* the increment's body-frame wrench direction J' (e h), its limited axes zeroed,
         * back to the integral's frame: the wrench -K_I J' integral gains nothing on them */
        impc_jt(att, integ, jt);
        for (j = 0; j < 6u; ++j) {
            if (((held >> j) & 1u) != 0u) {
                jt[j] = MSV_R(0);
            }
        }
        jt_inv_mul(att, jt, integ);
    }
    for (j = 0; j < 6u; ++j) {
        msv_real s = c->integral[j] + integ[j];
        s = s > lim ? lim : s;
        integ[j] = s < -lim ? -lim : s;
    }
    /* Fossen's nonlinear PID: the NED / Euler-angle integral enters the body-frame wrench
     * through J(eta)'; the letter prints "+", positive feedback, "-" is the stabilising sign */
    impc_jt(att, integ, jt);
    for (j = 0; j < 6u; ++j) {
        tau[j] = Mnud[j] + n_k[j] - k_i * jt[j];
    }
}

/* what the law leaves to the allocation and the commit, in step_body's frame (the
 * allocation writes its thrust and wrench straight into the step's output) */
typedef struct step_keep {
    msv_real n_k[6]; /* DOB kinds: n(eta_k, nu_k); less the achieved wrench, the observer's
                      * n_tau_prev */
    msv_real s[6];   /* DOB kinds: the observer's first section; I-MPC: the new integral */
} step_keep;

/*
 * The law of a step: everything up to the commanded wrench. The input is checked once here;
 * the inner layers (msv_internal.h) run on checked data, with the attitude's trigonometry
 * computed once (att). Its results go into *out (pose and velocity used, W_hat, tau_cmd)
 * and *k; *c is not changed. A function of its own (not inlined), so that its frame (the
 * attitude and the 6-vectors of the law) is popped before the allocation runs.
 */
static MSV_STEP_NOINLINE msv_status step_law(const msv_ctrl *c, const msv_ctrl_input *in,
                                             msv_ctrl_output *out, step_keep *k)
{
    msv_att att;
    msv_real eta_dot[6], v[6], e[6], nud[6], Mnu[6];
    /* buffers reused once their first contents are dead (a smaller frame): the law's
     * v = a_cmd - J_dot nu holds M nu_dot after the product, eta_dot M nu_{k-1} after the
     * law */
    msv_real *const Mnud = v, *const Mnu_prev = eta_dot;
    msv_real *const eta_m = out->eta_used, *const nu_m = out->nu_used;
    msv_real *const w_hat = out->w_hat, *const tau = out->tau_cmd;
    msv_real *const s = &k->s[0];
    msv_status st;
    msv_real sp, sa;
    pose_sums(in, &sp, &sa);
    if (!input_finite(in, sp, sa)) {
        return MSV_E_NONFINITE;
    }
    st = input_range(in, sp, sa);
    if (st != MSV_OK) {
        return st;
    }
    if (c->pose_on != 0u && !c->reprime) {
        /* the law runs on the filtered pose's attitude (below): of the measured one only
         * the pitch is checked, and only its cosine is needed */
        if (!pitch_ok(c, MSV_COS(in->eta[4]))) {
            return MSV_E_PITCH;
        }
    } else {
        msv_att_eval(in->eta, &att);
        if (!pitch_ok(c, att.cth)) {
            return MSV_E_PITCH;
        }
    }
    msv_copy6(eta_m, in->eta);
    msv_copy6(nu_m, in->nu);
    msv_zero6(out->pose_offset);
    if (!c->reprime && (c->pose_on | c->vel_on) != 0u) {
        prefilter(c, in, eta_m, nu_m, out->pose_offset, &att, eta_dot);
        if (!msv_all_finite(eta_m, 6) || !msv_all_finite(nu_m, 6)) {
            return MSV_E_NONFINITE; /* overflow of the prediction */
        }
        if (c->pose_on != 0u) {
            msv_att_eval_ext(eta_m, &att);
            if (!pitch_ok(c, att.cth)) {
                return MSV_E_PITCH;
            }
        }
    }
    if (att.gimbal != 0) {
        return MSV_E_GIMBAL; /* only with pitch_limit = 90 deg */
    }
    msv_att_rates(&att, nu_m, eta_dot, v);
    law(c, in, eta_m, eta_dot, e, v);
    msv_att_Jinv_mul(&att, v, nud);
    if (c->kind != (unsigned char)MSV_CTRL_I_MPC && !c->ndob.initialised) {
        return MSV_E_NOT_INIT; /* a corrupted observer */
    }
    /* the products with M of a step in one pass: C(nu) and the observer from M nu, the
     * law's M nu_dot, and the observer's M nu of the last sample (not read when the
     * observer is not primed, nor by I-MPC: one copy of the code for every kind) */
    msv_sym6_vec3(c->M, nu_m, nud, c->ndob.nu_prev, Mnu, Mnud, Mnu_prev);
    msv_residual_ab(&c->hydro, &att, nu_m, Mnu, k->n_k);
    if (c->kind != (unsigned char)MSV_CTRL_I_MPC) {
        /* after a failed or skipped sample: hold W_hat, difference again from this one */
        msv_ndob_filter(&c->ndob, c->reprime ? 0 : (int)c->ndob.primed, Mnu, Mnu_prev, s, w_hat);
        msv_mpc_tau(Mnud, k->n_k, w_hat, tau);
        if (!MSV_ISFINITE(sum6(tau) + sum6(w_hat)) &&
            (!msv_all_finite(tau, 6) || !msv_all_finite(w_hat, 6))) {
            return MSV_E_NONFINITE;
        }
    } else {
        msv_zero6(w_hat);
        impc_tau(c, &att, e, Mnud, k->n_k, s, tau);
        if (!MSV_ISFINITE(sum6(tau)) && !msv_all_finite(tau, 6)) {
            return MSV_E_NONFINITE;
        }
    }
    /* every thruster failed (set_faults): no wrench can be commanded, after the input's own
     * refusals (ctrl.h) */
    if (c->alloc.fault_mask == (1u << c->alloc.n) - 1u) {
        return MSV_E_NO_THRUST;
    }
    return MSV_OK;
}

/* the observer's drive term n_k - tau_achieved, in place of n_k (unrolled); 0 when it is not
 * finite (finite n_k and achieved wrench may differ by more than the largest value) */
static int drive_term(msv_real n[6], const msv_real ta[6])
{
    const msv_real d0 = n[0] - ta[0], d1 = n[1] - ta[1], d2 = n[2] - ta[2];
    const msv_real d3 = n[3] - ta[3], d4 = n[4] - ta[4], d5 = n[5] - ta[5];
    n[0] = d0;
    n[1] = d1;
    n[2] = d2;
    n[3] = d3;
    n[4] = d4;
    n[5] = d5;
    return MSV_ISFINITE(((d0 + d1) + (d2 + d3)) + (d4 + d5)) || msv_all_finite(n, 6);
}

/* whether this step starts from zero thrust: the first after a failed or skipped sample
 * with MSV_SAFE_ZERO (safe_output wrote zero; HOLD and RAMP leave their thrust, which
 * thrust_prev holds) -- the rate limits' reference and the lag model's start */
static int restarts_from_zero(const msv_ctrl *c)
{
    return (c->reprime != 0u && c->safe_mode == (unsigned char)MSV_SAFE_ZERO) ? (int)1 : (int)0;
}

/*
 * The thrusters' lag (lag_on != 0; ctrl.h, docs/thrusters.md), after the allocation: the
 * wanted thrust in out->thrust becomes the command, the observer's drive term n_k - B T_mean
 * (DOB kinds) is formed in place of n_k, and a command clipped to the limits adds its bit
 * to *sat. All is checked before the lag model's state is written: on error nothing is
 * (the caller then fails the step); on success nothing after it can fail.
 */
static MSV_STEP_NOINLINE msv_status lag_step(msv_ctrl *c, msv_ctrl_output *out, msv_real n_k[6],
                                             unsigned *sat)
{
    const msv_alloc *const al = &c->alloc;
    msv_real cmd[MSV_MAX_THRUSTERS], t1[MSV_MAX_THRUSTERS], tm[MSV_MAX_THRUSTERS], tau[6];
    msv_real z = MSV_R(0);
    const msv_real g = c->lag_gain;
    unsigned i;
    const unsigned n = al->n;
    for (i = 0; i < n; ++i) {
        const msv_real tw = out->thrust[i];
        if ((((unsigned)c->lag_on >> i) & 1u) && !((al->fault_mask >> i) & 1u)) {
            const msv_real a = c->lag_a[i];
            /* the thrust now: after a failed or skipped sample with MSV_SAFE_ZERO, one sample
             * of zero thrust on (HOLD, RAMP: safe_output left the lag's answer in it) */
            const msv_real t0 = restarts_from_zero(c) ? (MSV_R(1) - a) * c->thrust_prev[i]
                                                      : c->thrust_prev[i];
            /* the command whose predicted end thrust is T_w (a G >= 1: the lag inverted over
             * one sample), or G times the step to it */
            msv_real u = (a * g >= MSV_R(1)) ? (tw - t0) / a : g * (tw - t0);
            msv_real ci = t0 + u;
            if (al->use_limits != 0u) {
                if (ci > al->t_max[i]) {
                    ci = al->t_max[i];
                    *sat |= 1u << i;
                } else if (ci < al->t_min[i]) {
                    ci = al->t_min[i];
                    *sat |= 1u << i;
                } else {
                    /* within the limits: the command stands */
                }
            }
            /* the plant's exact lag over dt (msv_plant_set_thrusters): its end and its mean */
            u = ci - t0;
            cmd[i] = ci;
            t1[i] = t0 + u * a;
            tm[i] = t0 + u * c->lag_b[i];
        } else {
            /* no lag (or failed, zero): the thrust jumps to its command */
            cmd[i] = tw;
            t1[i] = tw;
            tm[i] = tw;
        }
        z += (cmd[i] - cmd[i]) + (t1[i] - t1[i]);
    }
    if (!(z == MSV_R(0))) {
        return MSV_E_NONFINITE; /* an overflowing command (no thrust limits) */
    }
    if (c->kind != (unsigned char)MSV_CTRL_I_MPC) {
        /* B T_mean in the vehicle's units (with a full S the allocator holds U B) */
        if (msv_alloc_wrench(al, tm, tau) != MSV_OK || !drive_term(n_k, tau)) {
            return MSV_E_NONFINITE;
        }
    }
    msv_copy(out->thrust, cmd, n);
    msv_copy(c->thrust_prev, t1, n);
    msv_copy(c->lag_mean, tm, n);
    return MSV_OK;
}

/* the health flags of a computed step (ctrl.h), and the saturation count (the commit's) */
static MSV_STEP_NOINLINE unsigned health(msv_ctrl *c, const msv_ctrl_input *in,
                                         const msv_ctrl_output *out, unsigned sat_mask)
{
    unsigned f = 0u, j;
    if (sat_mask == 0u) {
        c->sat_count = 0u;
    } else if (c->sat_count < 0xFFFFFFFFu) {
        c->sat_count += 1u;
    } else {
        /* the count stays at its maximum */
    }
    if (c->health_sat_steps != 0u && c->sat_count > c->health_sat_steps) {
        f |= MSV_HEALTH_SATURATED;
    }
    if (c->health_pos2 > MSV_R(0)) {
        msv_real e2 = MSV_R(0);
        for (j = 0; j < 3u; ++j) {
            const msv_real e = out->eta_used[j] - in->eta_r[j];
            e2 += e * e;
        }
        f |= (e2 > c->health_pos2) ? MSV_HEALTH_TRACKING : 0u;
    }
    if (c->health_att > MSV_R(0)) {
        for (j = 3; j < 6u; ++j) {
            const msv_real e = msv_wrap_pi(out->eta_used[j] - in->eta_r[j]);
            f |= (MSV_FABS(e) > c->health_att) ? MSV_HEALTH_TRACKING : 0u;
        }
    }
    return f;
}

/*
 * The safe output of a sample the controller does not compute (ctrl.h), in thrust (zero on
 * entry), counted as applied: with MSV_SAFE_HOLD and MSV_SAFE_RAMP the thrust it gives
 * becomes the last sample's (thrust_prev: the rate limits of the next step count from it;
 * with a lag, the lag model's answer to it as command). Returns MSV_SAFE_OUT_*.
 */
static MSV_STEP_NOINLINE unsigned safe_output(msv_ctrl *c, msv_real *thrust)
{
    const msv_alloc *const al = &c->alloc;
    const unsigned n = al->n;
    unsigned mode = c->safe_mode, i;
    if (mode == (unsigned)MSV_SAFE_HOLD && c->safe_count >= c->safe_hold_steps) {
        mode = (unsigned)MSV_SAFE_RAMP; /* held long enough: down within the rate limits */
    }
    if (mode == (unsigned)MSV_SAFE_ZERO) {
        return MSV_SAFE_OUT_ZERO; /* (the object as it was: the state counts from zero) */
    }
    if (c->safe_count < 0xFFFFFFFFu) {
        c->safe_count += 1u;
    }
    for (i = 0; i < n; ++i) {
        /* the thrust now (with a lag: predicted); one that is not finite (a state the failed
         * step could not use) is taken as 0 */
        const msv_real r = (c->thrust_prev[i] - c->thrust_prev[i] == MSV_R(0)) ? c->thrust_prev[i]
                                                                                : MSV_R(0);
        msv_real t = r;
        if (((al->fault_mask >> i) & 1u) != 0u) {
            t = MSV_R(0);
        } else if (mode == (unsigned)MSV_SAFE_RAMP) {
            const msv_real step = al->rate_limit[i] * c->ndob.h;
            t = (!(step > MSV_R(0)) || MSV_FABS(r) <= step) ? MSV_R(0)
                                                             : (r > MSV_R(0) ? r - step : r + step);
        } else {
            /* MSV_SAFE_HOLD: the thrust now is held */
        }
        thrust[i] = t;
        if ((((unsigned)c->lag_on >> i) & 1u) != 0u) {
            /* the lag model's answer to the command t over the sample (lag_step's) */
            c->thrust_prev[i] = r + (t - r) * c->lag_a[i];
            c->lag_mean[i] = r + (t - r) * c->lag_b[i];
        } else {
            c->thrust_prev[i] = t;
        }
    }
    return (mode == (unsigned)MSV_SAFE_HOLD) ? MSV_SAFE_OUT_HOLD : MSV_SAFE_OUT_RAMP;
}

/* the object's invariants (ctrl.h, MSV_E_CORRUPT): init's stamp, and every field a call
 * uses as a count or as a mask whose bits index an array: the thruster count, the warm
 * start's working set, the priority levels' count and axis masks, the rank and the lost
 * axes. (The other small fields - kind, modes, filter and lag bits, the fault mask - are
 * read by comparisons and by bit tests within loops of 6 or n: a corrupted one changes
 * what a step computes, not where it reads; tests/c/test_corrupt.c.) */
static int ctrl_intact(const msv_ctrl *c)
{
    const msv_alloc *const al = &c->alloc;
    const unsigned n = al->n;
    const unsigned lv = (unsigned)al->level_mask[0] | al->level_mask[1] | al->level_mask[2] |
                        al->level_mask[3] | al->level_mask[4] | al->level_mask[5];
    return c->abi == MSV_CTRL_ABI && n >= 1u && n <= (unsigned)MSV_MAX_THRUSTERS &&
           ((c->alloc_warm.lo_set | c->alloc_warm.hi_set) >> n) == 0u && al->n_levels <= 6u &&
           c->alloc_warm.level <= (unsigned)al->n_levels &&
           (lv | al->lost_axis_mask) <= 63u && al->rank <= 6u;
}

/*
 * Everything of a step: the law, the allocation, the commit. The results go straight into
 * *out; on error the caller clears *out, and *c has not been changed.
 */
static msv_status step_body(msv_ctrl *c, const msv_ctrl_input *in, msv_ctrl_output *out)
{
    /* rate limits count from the thrust of the last sample; after a failed or skipped step
     * (re-prime) that was the safe output: zero thrust, or (HOLD, RAMP) thrust_prev */
    static const msv_real zero_thrust[MSV_MAX_THRUSTERS] = {0};
    step_keep k;
    msv_alloc_res ar;
    msv_status st;
    if (in == NULL) {
        return MSV_E_NULL;
    }
    st = step_law(c, in, out, &k);
    if (st != MSV_OK) {
        return st;
    }
    /* warm start from the last sample's thrust and working set; cold after a failed or
     * skipped step (the working set belongs to a thrust that was not applied). The new set
     * is committed with the rest: a step that fails after the allocation (an overflowing
     * drive term) changes nothing */
    ar.warm = c->alloc_warm;
    ar.thrust = out->thrust;
    ar.tau_achieved = out->tau_achieved;
    st = msv_alloc_call(&c->alloc, out->tau_cmd,
                        restarts_from_zero(c) ? zero_thrust : c->thrust_prev,
                        c->ndob.h, c->reprime ? NULL : c->thrust_prev, c->alloc_step_iter,
                        &ar);
    if (st == MSV_OK && c->lag_on != 0u) {
        st = lag_step(c, out, k.n_k, &ar.sat_mask); /* and the lag model's state */
    } else if (st == MSV_OK && c->kind != (unsigned char)MSV_CTRL_I_MPC &&
               !drive_term(k.n_k, out->tau_achieved)) {
        st = MSV_E_NONFINITE;
    } else {
        /* st stands: an error of the allocation, or a good step */
    }
    if (st != MSV_OK) {
        return st;
    }
    /* commit: nothing above changed *c */
    if (c->kind != (unsigned char)MSV_CTRL_I_MPC) {
        /* W_hat and n_k - tau_achieved were checked finite, nu_k and (inside tau) n_k too */
        msv_ndob_store(&c->ndob, k.s, out->w_hat, out->nu_used, k.n_k);
    } else {
        msv_copy6(c->integral, k.s);
        msv_copy6(c->ndob.nu_prev, out->nu_used); /* the velocity pre-filter's state */
    }
    if (c->pose_on != 0u) {
        /* what the pose pre-filter starts from: its correction unrounded, the measurement */
        msv_copy6(c->pose_off, out->pose_offset);
        msv_copy6(c->eta_prev, in->eta);
    }
    /* (no threshold set, the default: no flag, no count) */
    out->health = (c->health_pos2 > MSV_R(0) || c->health_att > MSV_R(0) ||
                   c->health_sat_steps != 0u)
                      ? health(c, in, out, ar.sat_mask)
                      : 0u;
    out->safe = MSV_SAFE_OUT_NONE;
    c->safe_count = 0u;
    c->reprime = 0u;
    c->alloc_warm = ar.warm;
    c->last_axis_limited = ar.axis_limited;
    if (c->lag_on == 0u) {
        (void)memcpy(c->thrust_prev, out->thrust, sizeof c->thrust_prev);
    }
    c->steps += 1UL;
    out->sat_mask = ar.sat_mask;
    out->axis_limited = ar.axis_limited;
    out->alloc_iterations = ar.iterations;
    out->alloc_capped = (unsigned)(ar.capped != 0u);
    out->status = MSV_OK;
    return MSV_OK;
}

msv_status msv_ctrl_step(msv_ctrl *c, const msv_ctrl_input *in, msv_ctrl_output *out)
{
    msv_status st;
    if (out == NULL) {
        if (c != NULL && c->initialised) {
            c->reprime = 1u; /* no output reached the actuators: a failed step */
        }
        return MSV_E_NULL;
    }
    if (c == NULL) {
        st = MSV_E_NULL;
    } else if (!c->initialised) {
        st = MSV_E_NOT_INIT;
    } else if (!ctrl_intact(c)) {
        st = MSV_E_CORRUPT; /* nothing of it is read further, nor written */
    } else {
        st = step_body(c, in, out);
        if (st == MSV_OK) {
            return MSV_OK;
        }
        /* the safe output was applied over this sample: difference again from the next
         * good one */
        c->reprime = 1u;
        (void)memset(out, 0, sizeof(*out)); /* nothing half-computed */
        out->safe = safe_output(c, out->thrust);
        out->status = st;
        return st;
    }
    (void)memset(out, 0, sizeof(*out)); /* zero thrust, and nothing half-computed */
    out->safe = MSV_SAFE_OUT_ZERO;
    out->status = st;
    return st;
}

msv_status msv_ctrl_skip(msv_ctrl *c)
{
    return msv_ctrl_safe_output(c, NULL, NULL);
}

msv_status msv_ctrl_safe_output(msv_ctrl *c, msv_real *thrust, unsigned *safe)
{
    msv_real t[MSV_MAX_THRUSTERS] = {0};
    unsigned which;
    if (c == NULL) {
        return MSV_E_NULL;
    }
    if (!c->initialised) {
        return MSV_E_NOT_INIT;
    }
    if (!ctrl_intact(c)) {
        return MSV_E_CORRUPT;
    }
    c->reprime = 1u;
    which = safe_output(c, t);
    if (thrust != NULL) {
        msv_copy(thrust, t, c->alloc.n);
    }
    if (safe != NULL) {
        *safe = which;
    }
    return MSV_OK;
}

msv_status msv_ctrl_set_faults(msv_ctrl *c, unsigned fault_mask, unsigned *lost_dof)
{
    msv_status st;
    if (c == NULL) {
        return MSV_E_NULL;
    }
    if (!c->initialised) {
        return MSV_E_NOT_INIT;
    }
    if (!ctrl_intact(c)) {
        return MSV_E_CORRUPT;
    }
    st = msv_alloc_set_faults(&c->alloc, fault_mask, lost_dof);
    if (st == MSV_OK || st == MSV_E_NO_THRUST) {
        /* the working set of the old fault set is dropped (the next step starts cold); a
         * mask with no healthy thruster is applied too (ctrl.h), a refused mask changes
         * nothing */
        (void)msv_alloc_warm_clear(&c->alloc_warm);
    }
    return st;
}

msv_status msv_ctrl_report_applied(msv_ctrl *c, const msv_real *thrust)
{
    msv_real d[MSV_MAX_THRUSTERS], tau[6];
    msv_status st;
    unsigned i, n;
    if (c == NULL || thrust == NULL) {
        return MSV_E_NULL;
    }
    if (!c->initialised) {
        return MSV_E_NOT_INIT;
    }
    if (!ctrl_intact(c)) {
        return MSV_E_CORRUPT;
    }
    n = c->alloc.n;
    if (!msv_all_finite(thrust, n)) {
        return MSV_E_NONFINITE;
    }
    for (i = 0; i < n && c->alloc.use_limits; ++i) {
        /* a measured thrust may pass its limit by the driver's error, not by 10 % of the
         * range (ctrl.h) */
        const msv_real lo = c->alloc.t_min[i], hi = c->alloc.t_max[i];
        const msv_real m = MSV_R(MSV_CTRL_REPORT_MARGIN) * (-lo > hi ? -lo : hi);
        if (!(thrust[i] >= lo - m) || !(thrust[i] <= hi + m)) {
            return MSV_E_THRUST;
        }
    }
    /* the observer keeps n_{k-1} - B T_{k-1} (ndob.h) with T_{k-1} = thrust_prev (with a lag:
     * lag_mean, the mean the lag model predicted): it becomes n_{k-1} - B T by adding
     * B (T_{k-1} - T), which is 0 exactly where T is that thrust (T is finite, refused
     * above otherwise; a wrench of the difference that overflows is not: checked below) */
    for (i = 0; i < n; ++i) {
        d[i] = ((c->lag_on != 0u) ? c->lag_mean[i] : c->thrust_prev[i]) - thrust[i];
    }
    st = msv_alloc_wrench(&c->alloc, d, tau);
    if (st != MSV_OK) {
        return st;
    }
    for (i = 0; i < 6u; ++i) {
        tau[i] += c->ndob.n_tau_prev[i];
    }
    if (!msv_all_finite(tau, 6)) {
        return MSV_E_NONFINITE;
    }
    if (c->lag_on != 0u) {
        /* the lag model's state moves by the measured error (ctrl.h): d becomes the new
         * state, checked before anything is written */
        for (i = 0; i < n; ++i) {
            d[i] = (((unsigned)c->lag_on >> i) & 1u) ? c->thrust_prev[i] - d[i] : thrust[i];
        }
        if (!msv_all_finite(d, n)) {
            return MSV_E_NONFINITE;
        }
        msv_copy(c->thrust_prev, d, n);
        msv_copy(c->lag_mean, thrust, n);
    } else {
        msv_copy(c->thrust_prev, thrust, n); /* the rate limits count from it */
    }
    /* the observer's drive term over the last sample is the wrench really applied */
    msv_copy(c->ndob.n_tau_prev, tau, 6);
    return MSV_OK;
}
