/* msvctl -- discrete nonlinear disturbance observer (letter eq. 3, see ndob.h). */
#include "msvctl/ndob.h"
#include "msv_internal.h"

msv_status msv_ndob_init_order(msv_ndob *o, const msv_real bandwidth[6], msv_real h,
                               unsigned order)
{
    unsigned j;
    if (o == NULL || bandwidth == NULL) {
        return MSV_E_NULL;
    }
    if (!MSV_ISFINITE(h) || !msv_all_finite(bandwidth, 6)) {
        return MSV_E_NONFINITE;
    }
    if (!(h > MSV_R(0))) {
        return MSV_E_DT;
    }
    for (j = 0; j < 6; ++j) {
        if (!(bandwidth[j] > MSV_R(0))) {
            return MSV_E_BANDWIDTH;
        }
    }
    if (order != 1u && order != 2u) {
        return MSV_E_PARAM;
    }
    for (j = 0; j < 6; ++j) {
        /* exact decay of e_dot = -lambda e over one sample: 0 < phi < 1 for lambda h > 0 */
        o->phi[j] = MSV_EXP(-bandwidth[j] * h);
    }
    o->h = h;
    o->order = order;
    o->initialised = 1;
    return msv_ndob_reset(o);
}

msv_status msv_ndob_init(msv_ndob *o, const msv_real bandwidth[6], msv_real h)
{
    return msv_ndob_init_order(o, bandwidth, h, 1u);
}

msv_status msv_ndob_reset(msv_ndob *o)
{
    if (o == NULL) {
        return MSV_E_NULL;
    }
    if (!o->initialised) {
        return MSV_E_NOT_INIT;
    }
    msv_zero(o->w_hat, 6);
    msv_zero(o->stage, 6);
    msv_zero(o->nu_prev, 6);
    msv_zero(o->n_prev, 6);
    msv_zero(o->tau_prev, 6);
    o->primed = 0;
    return MSV_OK;
}

void msv_ndob_dnu(const msv_ndob *o, const msv_real nu[6], msv_real dnu[6])
{
    unsigned j;
    for (j = 0; j < 6; ++j) {
        dnu[j] = (nu[j] - o->nu_prev[j]) / o->h;
    }
}

void msv_ndob_filter(const msv_ndob *o, int primed, const msv_real Mdnu[6], msv_real stage[6],
                     msv_real w_hat[6])
{
    unsigned j;
    if (!primed) {
        /* held: nothing to difference against (init, reset or re-prime) */
        msv_copy6(stage, o->stage);
        msv_copy6(w_hat, o->w_hat);
        return;
    }
    /* one-step model residual r_k = M dnu/h + n_{k-1} - B T_{k-1}, filtered */
    if (o->order == 2u) {
        for (j = 0; j < 6; ++j) {
            const msv_real r = Mdnu[j] + o->n_prev[j] - o->tau_prev[j];
            stage[j] = o->phi[j] * o->stage[j] + (MSV_R(1) - o->phi[j]) * r;
            w_hat[j] = o->phi[j] * o->w_hat[j] + (MSV_R(1) - o->phi[j]) * stage[j];
        }
    } else {
        for (j = 0; j < 6; ++j) {
            const msv_real r = Mdnu[j] + o->n_prev[j] - o->tau_prev[j];
            stage[j] = MSV_R(0);
            w_hat[j] = o->phi[j] * o->w_hat[j] + (MSV_R(1) - o->phi[j]) * r;
        }
    }
}

/* the update of both sections from the new nu (public estimate and commit) */
static void update(const msv_ndob *o, msv_real M[6][6], const msv_real nu[6], msv_real stage[6],
                   msv_real w_hat[6])
{
    msv_real dnu[6], Mdnu[6];
    msv_ndob_dnu(o, nu, dnu);
    msv_mat6_vec(&M[0][0], dnu, Mdnu);
    msv_ndob_filter(o, o->primed, Mdnu, stage, w_hat);
}

void msv_ndob_store(msv_ndob *o, const msv_real stage[6], const msv_real w_hat[6],
                    const msv_real nu[6], const msv_real n_k[6], const msv_real tau_applied[6])
{
    msv_copy6(o->w_hat, w_hat);
    msv_copy6(o->stage, stage);
    msv_copy6(o->nu_prev, nu);
    msv_copy6(o->n_prev, n_k);
    msv_copy6(o->tau_prev, tau_applied);
    o->primed = 1;
}

msv_status msv_ndob_estimate(const msv_ndob *o, msv_real M[6][6], const msv_real nu[6],
                             msv_real w_hat[6])
{
    msv_real stage[6];
    if (o == NULL || M == NULL || nu == NULL || w_hat == NULL) {
        return MSV_E_NULL;
    }
    if (!o->initialised) {
        return MSV_E_NOT_INIT;
    }
    if (!msv_all_finite(nu, 6)) {
        return MSV_E_NONFINITE;
    }
    update(o, M, nu, stage, w_hat);
    return MSV_OK;
}

msv_status msv_ndob_commit(msv_ndob *o, msv_real M[6][6], const msv_real nu[6],
                           const msv_real n_k[6], const msv_real tau_applied[6])
{
    msv_real stage[6], w_hat[6];
    if (o == NULL || M == NULL || nu == NULL || n_k == NULL || tau_applied == NULL) {
        return MSV_E_NULL;
    }
    if (!o->initialised) {
        return MSV_E_NOT_INIT;
    }
    if (!msv_all_finite(nu, 6) || !msv_all_finite(n_k, 6) || !msv_all_finite(tau_applied, 6)) {
        return MSV_E_NONFINITE;
    }
    update(o, M, nu, stage, w_hat);
    /* overflow of M dnu / h; a finite W_hat implies a finite stage (1 - phi > 0 multiplies it,
     * and 0 * inf would be NaN) */
    if (!msv_all_finite(w_hat, 6)) {
        return MSV_E_NONFINITE;
    }
    msv_ndob_store(o, stage, w_hat, nu, n_k, tau_applied);
    return MSV_OK;
}
