/* msvctl -- the software-in-the-loop run in C (ground only, see msvctl/ground/sil.h).
 *
 * Every step does what msvctl.sim.loop.simulate's Python loop does, in the same order and with
 * the same floating-point operations (the same library calls, the reference rate of a
 * released axis summed left to right), so that both engines give the same numbers. */
#include <string.h>

#include "msvctl/ground/sil.h"
#include "../msv_internal.h" /* the library's private helpers (c_src/) */

#ifdef MSV_USE_FLOAT
#define MSV_RINT rintf
#else
#define MSV_RINT rint
#endif

unsigned msv_sil_release_mask(unsigned lost_axes)
{
    /* surge (bit 0) or sway (bit 1) release x and y; the other body axes their own angle */
    unsigned m = lost_axes & 0x3Cu;
    if ((lost_axes & 0x3u) != 0u) {
        m |= 0x3u;
    }
    return m;
}

static int setup_ok(const msv_plant *p, const msv_sil_setup *su)
{
    unsigned j;
    if (su->n_steps < 1u || su->n_sub < 1u || su->n_sub > (unsigned)MSV_PLANT_MAX_SUBSTEPS ||
        !(su->h > MSV_R(0)) || !MSV_ISFINITE(su->h) || su->eta_r == NULL ||
        su->eta_dot_r == NULL || su->eta_ddot_r == NULL || su->d == NULL || !p->initialised) {
        return 0;
    }
    if (su->sensors != NULL) {
        const msv_sil_sensors *sn = su->sensors;
        if (sn->additive == NULL || sn->dropout == NULL) {
            return 0;
        }
        for (j = 0; j < 12u; ++j) {
            if ((unsigned long)sn->latency[j] >= su->n_steps || !(sn->quantisation[j] >= MSV_R(0)) ||
                !MSV_ISFINITE(sn->quantisation[j])) {
                return 0;
            }
        }
    }
    return 1;
}

msv_status msv_sil_start(msv_sil_state *s, const msv_plant *p, const msv_sil_setup *su,
                         const msv_real eta0[6], const msv_real nu0[6])
{
    msv_real zero[MSV_MAX_THRUSTERS], acc[6];
    msv_status st;
    if (s == NULL) {
        return MSV_E_NULL;
    }
    memset(s, 0, sizeof *s);
    s->fail_stage = MSV_SIL_STAGE_ARGS;
    if (p == NULL || su == NULL || eta0 == NULL || nu0 == NULL) {
        return MSV_E_NULL;
    }
    if (!setup_ok(p, su)) {
        return MSV_E_PARAM;
    }
    msv_zero(zero, MSV_MAX_THRUSTERS);
    msv_copy6(s->eta, eta0);
    msv_copy6(s->nu, nu0);
    st = msv_plant_accel(p, s->eta, s->nu, zero, su->d, su->sea ? su->current : NULL, acc,
                         s->w_now);
    if (st != MSV_OK) {
        s->fail_stage = MSV_SIL_STAGE_START;
        return st;
    }
    s->fail_stage = MSV_SIL_STAGE_NONE;
    s->started = 1;
    return MSV_OK;
}

/* The measured (eta, nu) at step k into y (12 values), see msv_sil_sensors. */
static void measure(const msv_sil_sensors *sn, const msv_sil_log *log, unsigned long k,
                    msv_real y[12])
{
    const msv_real *add = &sn->additive[12u * k];
    const unsigned char *code = &sn->dropout[12u * k];
    unsigned j;
    for (j = 0; j < 12u; ++j) {
        const unsigned long lat = sn->latency[j];
        const unsigned long row = (k > lat) ? k - lat : 0u;
        const msv_real q = sn->quantisation[j];
        msv_real x = (j < 6u) ? log->eta[6u * row + j] : log->nu[6u * row + (j - 6u)];
        x += add[j];
        if (q > MSV_R(0)) {
            x = MSV_RINT(x / q) * q;
        }
        if (code[j] == MSV_SIL_NAN) {
            x = (msv_real)NAN;
        } else if (code[j] == MSV_SIL_FREEZE && k > 0u) {
            x = (j < 6u) ? log->eta_meas[6u * (k - 1u) + j] : log->nu_meas[6u * (k - 1u) + (j - 6u)];
        }
        y[j] = x;
    }
}

/* guidance "release": the reference of the axes in mask follows the measurement */
static void release_reference(unsigned mask, const msv_real eta_m[6], const msv_real nu_m[6],
                              msv_ctrl_input *in)
{
    msv_real J[6][6];
    int rate_ok = msv_all_finite(eta_m, 6) && msv_all_finite(nu_m, 6) &&
                  msv_model_J(eta_m, J) == MSV_OK; /* MSV_E_GIMBAL: the step refuses anyway */
    unsigned j, i;
    for (j = 0; j < 6u; ++j) {
        if (((mask >> j) & 1u) == 0u) {
            continue;
        }
        in->eta_r[j] = eta_m[j];
        if (rate_ok) {
            msv_real acc = MSV_R(0);
            for (i = 0; i < 6u; ++i) {
                acc += J[j][i] * nu_m[i];
            }
            in->eta_dot_r[j] = acc;
        } else {
            in->eta_dot_r[j] = (msv_real)NAN; /* a drop-out: MSV_E_NONFINITE, as anyway */
        }
        in->eta_ddot_r[j] = MSV_R(0);
    }
}

static msv_status fail(msv_sil_state *s, int stage, unsigned long k, msv_status st)
{
    s->fail_stage = stage;
    s->fail_step = k;
    s->started = 0; /* a failed run cannot continue */
    return st;
}

static int log_ok(const msv_sil_log *g)
{
    return g->eta != NULL && g->nu != NULL && g->eta_meas != NULL && g->nu_meas != NULL &&
           g->thrust != NULL && g->thrust_applied != NULL && g->tau != NULL &&
           g->tau_achieved != NULL && g->w_hat != NULL && g->w_true != NULL &&
           g->sat_mask != NULL && g->status != NULL && g->lost_dof != NULL &&
           g->lost_axes != NULL;
}

/* a fault schedule entry as a thruster mask; 0 when it cannot be one (out of range) */
static int mask_of(int64_t v, unsigned *mask)
{
    if (v < 0 || v > (int64_t)UINT_MAX) {
        return 0;
    }
    *mask = (unsigned)v;
    return 1;
}

/* the controller's output of step k into the logs (on an error status its safe output) */
static void log_output(const msv_sil_log *log, unsigned long k, unsigned n, msv_status st,
                       const msv_ctrl_output *out)
{
    msv_real *thr = &log->thrust[(unsigned long)n * k];
    log->status[k] = (int64_t)st;
    if (st == MSV_OK) {
        msv_copy(thr, out->thrust, n);
        msv_copy6(&log->tau[6u * k], out->tau_cmd);
        msv_copy6(&log->tau_achieved[6u * k], out->tau_achieved);
        msv_copy6(&log->w_hat[6u * k], out->w_hat);
        log->sat_mask[k] = (int64_t)out->sat_mask;
    } else { /* the safe output (zero thrust unless safe_mode), nothing else logged */
        msv_copy(thr, out->thrust, n);
        msv_zero(&log->tau[6u * k], 6u);
        msv_zero(&log->tau_achieved[6u * k], 6u);
        msv_zero(&log->w_hat[6u * k], 6u);
        log->sat_mask[k] = 0;
    }
}

msv_status msv_sil_run(msv_sil_state *s, msv_ctrl *c, const msv_plant *p,
                       const msv_sil_setup *su, const msv_sil_log *log, unsigned long k_end)
{
    msv_ctrl_input in;
    msv_ctrl_output out;
    msv_real y[12];
    unsigned long k, rows;
    unsigned n;
    int stage;
    msv_status st;
    if (s == NULL) {
        return MSV_E_NULL;
    }
    if (!s->started) {
        return MSV_E_NOT_INIT; /* never started, or failed: the state is kept as it is */
    }
    if (c == NULL || p == NULL || su == NULL || log == NULL || !log_ok(log)) {
        return fail(s, MSV_SIL_STAGE_ARGS, s->k, MSV_E_NULL);
    }
    if (!c->initialised || !setup_ok(p, su) || k_end > su->n_steps || k_end < s->k ||
        c->alloc.n != p->truth.n_thrusters) {
        return fail(s, MSV_SIL_STAGE_ARGS, s->k, MSV_E_PARAM);
    }
    n = p->truth.n_thrusters;
    rows = 2u * (unsigned long)su->n_sub; /* disturbance rows per step (plus the shared end) */
    for (k = s->k; k < k_end; ++k) {
        msv_real *thr = &log->thrust[(unsigned long)n * k];
        msv_real *thr_app = &log->thrust_applied[(unsigned long)n * k];
        const msv_real *dk = &su->d[6u * rows * k];
        msv_copy6(&log->eta[6u * k], s->eta);
        msv_copy6(&log->nu[6u * k], s->nu);
        msv_copy6(&log->w_true[6u * k], s->w_now);
        if (su->sensors != NULL) {
            measure(su->sensors, log, k, y);
        } else {
            msv_copy6(y, s->eta);
            msv_copy6(&y[6], s->nu);
        }
        msv_copy6(&log->eta_meas[6u * k], y);
        msv_copy6(&log->nu_meas[6u * k], &y[6]);
        if (su->f_ctrl != NULL && su->f_ctrl[k] != (int64_t)s->known) {
            unsigned mask = 0u, lost = 0u;
            if (!mask_of(su->f_ctrl[k], &mask)) {
                return fail(s, MSV_SIL_STAGE_FAULTS, k, MSV_E_PARAM);
            }
            st = msv_ctrl_set_faults(c, mask, &lost);
            /* every thruster failed: applied, and the steps give the safe output with
             * MSV_E_NO_THRUST (error steps, as in the Python loop) */
            if (st != MSV_OK && st != MSV_E_NO_THRUST) {
                return fail(s, MSV_SIL_STAGE_FAULTS, k, st);
            }
            s->known = mask;
            s->lost_dof = lost;
            s->lost_axes = c->alloc.lost_axis_mask;
            s->release_mask = su->release ? msv_sil_release_mask(s->lost_axes) : 0u;
        }
        log->lost_dof[k] = (int64_t)s->lost_dof;
        log->lost_axes[k] = (int64_t)s->lost_axes;
        msv_copy6(in.eta, y);
        msv_copy6(in.nu, &y[6]);
        msv_copy6(in.eta_r, &su->eta_r[6u * k]);
        msv_copy6(in.eta_dot_r, &su->eta_dot_r[6u * k]);
        msv_copy6(in.eta_ddot_r, &su->eta_ddot_r[6u * k]);
        if (s->release_mask != 0u) {
            release_reference(s->release_mask, y, &y[6], &in);
        }
        st = msv_ctrl_step(c, &in, &out);
        log_output(log, k, n, st, &out);
        if (su->sea) {
            unsigned failed = 0u;
            if (su->f_plant != NULL && !mask_of(su->f_plant[k], &failed)) {
                return fail(s, MSV_SIL_STAGE_PLANT, k, MSV_E_PARAM);
            }
            st = msv_plant_step_sea(p, s->eta, s->nu, s->applied, thr, failed, dk,
                                    (su->current != NULL) ? &su->current[6u * rows * k] : NULL,
                                    su->n_sub, su->h, thr_app, s->w_now, NULL);
        } else {
            st = msv_plant_step(p, s->eta, s->nu, thr, dk, su->n_sub, su->h, s->w_now, NULL);
            msv_copy(thr_app, thr, n);
        }
        stage = MSV_SIL_STAGE_PLANT;
        if (st == MSV_OK && su->feedback) {
            /* finite thrust after a successful plant step: it only fails on an overflow */
            st = msv_ctrl_report_applied(c, thr_app);
            stage = MSV_SIL_STAGE_FEEDBACK;
        }
        if (st != MSV_OK) {
            return fail(s, stage, k, st);
        }
        s->k = k + 1u;
    }
    if (s->k == su->n_steps) {
        msv_copy6(&log->eta[6u * su->n_steps], s->eta);
        msv_copy6(&log->nu[6u * su->n_steps], s->nu);
    }
    return MSV_OK;
}
