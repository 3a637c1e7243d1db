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

/* the update of both sections; checks done by the callers */
static void update(const msv_ndob *o, msv_real M[6][6], const msv_real nu[6],
                   msv_real stage[6], msv_real w_hat[6])
{
    msv_real dnu[6], Mdnu[6];
    unsigned j;
    if (!o->primed) {
        /* held: nothing to difference against (init, reset or re-prime) */
        msv_copy(stage, o->stage, 6);
        msv_copy(w_hat, o->w_hat, 6);
        return;
    }
    for (j = 0; j < 6; ++j) {
        dnu[j] = (nu[j] - o->nu_prev[j]) / o->h;
    }
    msv_mat6_vec(&M[0][0], dnu, Mdnu);
    for (j = 0; j < 6; ++j) {
        /* one-step model residual r_k = M dnu/h + n_{k-1} - B T_{k-1}, filtered */
        const msv_real r = Mdnu[j] + o->n_prev[j] - o->tau_prev[j];
        if (o->order == 2u) {
            stage[j] = o->phi[j] * o->stage[j] + (MSV_R(1) - o->phi[j]) * r;
            w_hat[j] = o->phi[j] * o->w_hat[j] + (MSV_R(1) - o->phi[j]) * stage[j];
        } else {
            stage[j] = MSV_R(0);
            w_hat[j] = o->phi[j] * o->w_hat[j] + (MSV_R(1) - o->phi[j]) * r;
        }
    }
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
    msv_copy(o->w_hat, w_hat, 6);
    msv_copy(o->stage, stage, 6);
    msv_copy(o->nu_prev, nu, 6);
    msv_copy(o->n_prev, n_k, 6);
    msv_copy(o->tau_prev, tau_applied, 6);
    o->primed = 1;
    return MSV_OK;
}
