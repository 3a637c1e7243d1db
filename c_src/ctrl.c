/* msvctl -- controller object: DOB-MPC, I-MPC, DOB-SMC behind one interface. */
#include <string.h>

#include "msvctl/ctrl.h"
#include "msv_internal.h"

#define MSV_CTRL_PI 3.14159265358979323846

msv_status msv_ctrl_config_default(msv_ctrl_config *cfg)
{
    unsigned i;
    if (cfg == NULL) {
        return MSV_E_NULL;
    }
    memset(cfg, 0, sizeof(*cfg));
    /* the letter's settings ("Simulation tests"); Lambda = 70/s is the letter's L = 70 read as a
     * bandwidth (DESIGN.md 1) */
    cfg->kind = MSV_CTRL_DOB_MPC;
    cfg->dt = MSV_R(0.05);
    cfg->Tp = MSV_R(2);
    cfg->rc = 0u;
    for (i = 0; i < 6; ++i) {
        cfg->observer_bandwidth[i] = MSV_R(70);
    }
    for (i = 0; i < MSV_MAX_THRUSTERS; ++i) {
        cfg->alloc_weight[i] = MSV_R(1);
        cfg->thrust_rate_limit[i] = MSV_R(0);
    }
    for (i = 0; i < 6; ++i) {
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
    /* pose_filter_gain and velocity_filter_bandwidth stay 0 (off) from the memset */
    return MSV_OK;
}

static msv_status check_config(const msv_ctrl_config *cfg)
{
    msv_status st;
    unsigned i;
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
        !msv_all_finite(cfg->velocity_filter_bandwidth, 6)) {
        return MSV_E_NONFINITE;
    }
    if (!(cfg->dt > MSV_R(0))) {
        return MSV_E_DT;
    }
    if (!(cfg->Tp > MSV_R(0))) {
        return MSV_E_HORIZON;
    }
    if (cfg->rc != 0u || cfg->k_i < MSV_R(0) || !(cfg->integral_limit > MSV_R(0)) ||
        !(cfg->c_s > MSV_R(0)) || cfg->k_s < MSV_R(0) || cfg->boundary_layer < MSV_R(0)) {
        return MSV_E_PARAM;
    }
    if (!(cfg->pitch_limit > MSV_R(0)) || cfg->pitch_limit > MSV_R(MSV_CTRL_PI / 2.0)) {
        return MSV_E_PARAM;
    }
    for (i = 0; i < 6; ++i) {
        if (cfg->pose_filter_gain[i] < MSV_R(0) || cfg->velocity_filter_bandwidth[i] < MSV_R(0)) {
            return MSV_E_PARAM;
        }
    }
    return MSV_OK;
}

msv_status msv_ctrl_init(msv_ctrl *c, const msv_ctrl_config *cfg)
{
    msv_ctrl tmp;
    msv_status st;
    unsigned j;
    if (c == NULL || cfg == NULL) {
        return MSV_E_NULL;
    }
    memset(&tmp, 0, sizeof(tmp));
    st = check_config(cfg);
    if (st != MSV_OK) {
        return st;
    }
    st = msv_ndob_init_order(&tmp.ndob, cfg->observer_bandwidth, cfg->dt, cfg->observer_order);
    if (st != MSV_OK) {
        return st;
    }
    {
        msv_alloc_config ac;
        unsigned i;
        (void)msv_alloc_config_default(&ac);
        for (i = 0; i < MSV_MAX_THRUSTERS; ++i) {
            ac.weight[i] = cfg->alloc_weight[i];
            ac.rate_limit[i] = cfg->thrust_rate_limit[i];
        }
        for (i = 0; i < 6; ++i) {
            ac.wrench_weight[i] = cfg->wrench_weight[i];
            ac.priority[i] = cfg->axis_priority[i];
        }
        ac.method = cfg->alloc_method;
        ac.max_iter = cfg->alloc_max_iter;
        st = msv_alloc_init(&tmp.alloc, &cfg->vehicle, &ac);
        if (st != MSV_OK) {
            return st;
        }
    }
    /* cannot fail: Tp and rc were validated by check_config */
    (void)msv_mpc_gains(cfg->Tp, cfg->rc, &tmp.k0, &tmp.k1);
    tmp.kind = cfg->kind;
    tmp.vehicle = cfg->vehicle;
    (void)msv_model_mass_matrix(&cfg->vehicle, tmp.M);
    tmp.dt = cfg->dt;
    tmp.k_i = cfg->k_i;
    tmp.integral_limit = cfg->integral_limit;
    tmp.c_s = cfg->c_s;
    tmp.k_s = cfg->k_s;
    tmp.boundary_layer = cfg->boundary_layer;
    tmp.cos_pitch_limit = MSV_COS(cfg->pitch_limit);
    for (j = 0; j < 6; ++j) {
        if (cfg->pose_filter_gain[j] > MSV_R(0)) {
            tmp.pose_on |= 1u << j;
            tmp.pose_alpha[j] = MSV_R(1) - MSV_EXP(-cfg->pose_filter_gain[j] * cfg->dt);
        }
        if (cfg->velocity_filter_bandwidth[j] > MSV_R(0)) {
            tmp.vel_on |= 1u << j;
            tmp.vel_phi[j] = MSV_EXP(-cfg->velocity_filter_bandwidth[j] * cfg->dt);
        }
    }
    tmp.reprime = 1;
    tmp.initialised = 1;
    *c = tmp;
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
    msv_zero(c->eta_f, 6);
    msv_zero(c->nu_f, 6);
    c->last_sat_mask = 0u;
    c->steps = 0ul;
    c->reprime = 1;
    return msv_ndob_reset(&c->ndob);
}

static int input_finite(const msv_ctrl_input *in)
{
    return msv_all_finite(in->eta, 6) && msv_all_finite(in->nu, 6) &&
           msv_all_finite(in->eta_r, 6) && msv_all_finite(in->eta_dot_r, 6) &&
           msv_all_finite(in->eta_ddot_r, 6);
}

static msv_real switching(msv_real eps, msv_real layer)
{
    if (layer > MSV_R(0)) {
        msv_real s = eps / layer;
        return s > MSV_R(1) ? MSV_R(1) : (s < MSV_R(-1) ? MSV_R(-1) : s);
    }
    return eps > MSV_R(0) ? MSV_R(1) : (eps < MSV_R(0) ? MSV_R(-1) : MSV_R(0));
}

/* the pose and velocity the law uses: the measurement, or its pre-filtered value (ctrl.h) */
static void prefilter(const msv_ctrl *c, const msv_ctrl_input *in, msv_real eta_m[6],
                      msv_real nu_m[6])
{
    msv_real J[6][6], rate[6];
    unsigned j;
    msv_copy(eta_m, in->eta, 6);
    msv_copy(nu_m, in->nu, 6);
    if (c->reprime) {
        return; /* restart from this measurement */
    }
    if (c->pose_on != 0u) {
        /* cannot fail: eta_f was accepted by a step that evaluated J(eta_f) successfully */
        (void)msv_model_J(c->eta_f, J);
        msv_mat6_vec(&J[0][0], in->nu, rate);
        for (j = 0; j < 6; ++j) {
            if ((c->pose_on >> j) & 1u) {
                msv_real d = c->eta_f[j] + c->dt * rate[j] - in->eta[j];
                if (j >= 3u) {
                    d = msv_wrap_pi(d);
                }
                eta_m[j] = in->eta[j] + (MSV_R(1) - c->pose_alpha[j]) * d;
            }
        }
    }
    for (j = 0; j < 6; ++j) {
        if ((c->vel_on >> j) & 1u) {
            nu_m[j] = in->nu[j] + c->vel_phi[j] * (c->nu_f[j] - in->nu[j]);
        }
    }
}

static int pitch_ok(const msv_ctrl *c, const msv_real eta[6])
{
    return !(MSV_FABS(MSV_COS(eta[4])) < c->cos_pitch_limit);
}

/* everything of a step; on error returns the status and has not changed *c or *out */
static msv_status step_body(msv_ctrl *c, const msv_ctrl_input *in, msv_ctrl_output *out)
{
    msv_real J[6][6], eta_dot[6], e[6], edot[6], n_k[6], a[6], w_hat[6], tau[6], integ[6];
    msv_real eta_m[6], nu_m[6];
    msv_ndob ob;
    msv_alloc_out ao;
    msv_status st;
    unsigned i, j;
    if (in == NULL) {
        return MSV_E_NULL;
    }
    if (!input_finite(in)) {
        return MSV_E_NONFINITE;
    }
    if (!pitch_ok(c, in->eta)) {
        return MSV_E_PITCH;
    }
    prefilter(c, in, eta_m, nu_m);
    if (!msv_all_finite(eta_m, 6) || !msv_all_finite(nu_m, 6)) {
        return MSV_E_NONFINITE; /* overflow of the prediction */
    }
    if (!pitch_ok(c, eta_m)) {
        return MSV_E_PITCH;
    }
    st = msv_model_J(eta_m, J);
    if (st != MSV_OK) {
        return st;
    }
    msv_mat6_vec(&J[0][0], nu_m, eta_dot);
    for (j = 0; j < 6; ++j) {
        e[j] = eta_m[j] - in->eta_r[j];
        if (j >= 3u) {
            e[j] = msv_wrap_pi(e[j]); /* shortest way round for the angles */
        }
        edot[j] = eta_dot[j] - in->eta_dot_r[j];
    }
    st = msv_model_residual(&c->vehicle, c->M, eta_m, nu_m, n_k);
    if (st != MSV_OK) {
        return st;
    }
    msv_zero(w_hat, 6);
    msv_copy(integ, c->integral, 6);
    ob = c->ndob;
    if (c->reprime) {
        ob.primed = 0; /* hold W_hat, difference again from this sample */
    }
    if (c->kind != MSV_CTRL_I_MPC) {
        st = msv_ndob_estimate(&ob, c->M, nu_m, w_hat);
        if (st != MSV_OK) {
            return st;
        }
    }
    for (j = 0; j < 6; ++j) {
        if (c->kind == MSV_CTRL_DOB_SMC) {
            /* eps = e_dot + c_s e driven by eps_dot = -K_s sign(eps) */
            const msv_real eps = edot[j] + c->c_s * e[j];
            a[j] = in->eta_ddot_r[j] - c->c_s * edot[j] - c->k_s * switching(eps, c->boundary_layer);
        } else {
            /* law (13) with r_c = 0: e_ddot = -k0 e - k1 e_dot */
            a[j] = in->eta_ddot_r[j] - c->k0 * e[j] - c->k1 * edot[j];
        }
    }
    st = msv_mpc_wrench(c->M, eta_m, nu_m, a, n_k, w_hat, tau);
    if (st != MSV_OK) {
        return st;
    }
    if (c->kind == MSV_CTRL_I_MPC) {
        for (j = 0; j < 6; ++j) {
            /* conditional integration: no wind-up while a thruster is at its limit */
            if (c->last_sat_mask == 0u) {
                integ[j] += e[j] * c->dt;
            }
            if (integ[j] > c->integral_limit) {
                integ[j] = c->integral_limit;
            } else if (integ[j] < -c->integral_limit) {
                integ[j] = -c->integral_limit;
            }
        }
        for (i = 0; i < 6; ++i) {
            /* Fossen's nonlinear PID: the NED / Euler-angle integral enters the body-frame
             * wrench through J(eta)'; the letter prints "+", positive feedback, "-" is the
             * stabilising sign */
            msv_real s = MSV_R(0);
            for (j = 0; j < 6; ++j) {
                s += J[j][i] * integ[j];
            }
            tau[i] -= c->k_i * s;
        }
    }
    if (!msv_all_finite(tau, 6) || !msv_all_finite(w_hat, 6)) {
        return MSV_E_NONFINITE;
    }
    {
        /* rate limits count from the thrust of the last sample; after a failed or skipped
         * step (re-prime) that was the safe output, zero thrust */
        msv_real zero[MSV_MAX_THRUSTERS];
        msv_zero(zero, MSV_MAX_THRUSTERS);
        st = msv_alloc_run_rate(&c->alloc, tau, c->reprime ? zero : c->thrust_prev, c->dt, &ao);
    }
    if (st != MSV_OK) {
        return st;
    }
    /* commit: nothing above changed *c */
    if (c->kind != MSV_CTRL_I_MPC) {
        /* cannot fail: the observer is initialised, nu_m and n_k (inside tau) and the achieved
         * wrench were checked finite above, and the update computes the w_hat checked above */
        c->ndob = ob;
        (void)msv_ndob_commit(&c->ndob, c->M, nu_m, n_k, ao.tau_achieved);
    }
    msv_copy(c->integral, integ, 6);
    msv_copy(c->eta_f, eta_m, 6);
    msv_copy(c->nu_f, nu_m, 6);
    c->reprime = 0;
    c->last_sat_mask = ao.sat_mask;
    msv_copy(c->thrust_prev, ao.thrust, MSV_MAX_THRUSTERS);
    c->steps += 1ul;
    msv_copy(out->thrust, ao.thrust, MSV_MAX_THRUSTERS);
    msv_copy(out->tau_cmd, tau, 6);
    msv_copy(out->tau_achieved, ao.tau_achieved, 6);
    msv_copy(out->w_hat, w_hat, 6);
    msv_copy(out->eta_used, eta_m, 6);
    msv_copy(out->nu_used, nu_m, 6);
    out->sat_mask = ao.sat_mask;
    out->axis_limited = ao.axis_limited;
    out->alloc_iterations = ao.iterations;
    out->status = MSV_OK;
    return MSV_OK;
}

msv_status msv_ctrl_step(msv_ctrl *c, const msv_ctrl_input *in, msv_ctrl_output *out)
{
    msv_status st;
    if (out == NULL) {
        if (c != NULL && c->initialised) {
            c->reprime = 1; /* no output reached the actuators: a failed step */
        }
        return MSV_E_NULL;
    }
    memset(out, 0, sizeof(*out));
    if (c == NULL) {
        st = MSV_E_NULL;
    } else if (!c->initialised) {
        st = MSV_E_NOT_INIT;
    } else {
        st = step_body(c, in, out);
        if (st != MSV_OK) {
            /* the safe output (zero thrust) was applied over this sample: difference again
             * from the next good one */
            c->reprime = 1;
        }
    }
    out->status = st;
    return st;
}

msv_status msv_ctrl_skip(msv_ctrl *c)
{
    if (c == NULL) {
        return MSV_E_NULL;
    }
    if (!c->initialised) {
        return MSV_E_NOT_INIT;
    }
    c->reprime = 1;
    return MSV_OK;
}

msv_status msv_ctrl_set_faults(msv_ctrl *c, unsigned fault_mask, unsigned *lost_dof)
{
    if (c == NULL) {
        return MSV_E_NULL;
    }
    if (!c->initialised) {
        return MSV_E_NOT_INIT;
    }
    return msv_alloc_set_faults(&c->alloc, fault_mask, lost_dof);
}

msv_status msv_ctrl_report_applied(msv_ctrl *c, const msv_real *thrust)
{
    msv_real tau[6];
    msv_status st;
    if (c == NULL || thrust == NULL) {
        return MSV_E_NULL;
    }
    if (!c->initialised) {
        return MSV_E_NOT_INIT;
    }
    st = msv_alloc_wrench(&c->alloc, thrust, tau);
    if (st != MSV_OK) {
        return st;
    }
    /* the observer's drive term over the last sample is the wrench really applied, and
     * the rate limits count from the thrust really applied */
    msv_copy(c->ndob.tau_prev, tau, 6);
    msv_copy(c->thrust_prev, thrust, c->alloc.n);
    return MSV_OK;
}
