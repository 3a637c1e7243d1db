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
    if (!(h >= MSV_R(MSV_NDOB_H_MIN)) || !(h <= MSV_R(MSV_NDOB_H_MAX))) {
        return MSV_E_DT;
    }
    for (j = 0; j < 6u; ++j) {
        const msv_real x = bandwidth[j] * h;
        const msv_real p = MSV_EXP(-x);
        if (!(x >= MSV_R(MSV_NDOB_POLE_MIN)) || !(x <= MSV_R(MSV_NDOB_POLE_MAX)) ||
            !(p >= MSV_R(0)) || !(p < MSV_R(1))) {
            return MSV_E_BANDWIDTH;
        }
    }
    if (order != 1u && order != 2u) {
        return MSV_E_PARAM;
    }
    for (j = 0; j < 6u; ++j) {
        /* exact decay of e_dot = -lambda e over one sample: 0 < phi < 1 for lambda h > 0 */
        o->phi[j] = MSV_EXP(-bandwidth[j] * h);
    }
    o->h = h;
    o->order = (unsigned char)order;
    o->initialised = 1u;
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
    msv_zero(o->n_tau_prev, 6);
    o->primed = 0u;
    return MSV_OK;
}

/* the update of both sections from the new nu (public estimate and commit); M nu_{k-1} is
 * recomputed from the stored nu_{k-1} by the same product as M nu_k */
static void update(const msv_ndob *o, msv_real M[6][6], const msv_real nu[6], msv_real Mnu[6],
                   msv_real stage[6], msv_real w_hat[6])
{
    msv_real Mnu_prev[6];
    msv_mat6_vec(&M[0][0], nu, Mnu);
    msv_mat6_vec(&M[0][0], o->nu_prev, Mnu_prev);
    msv_ndob_filter(o, o->primed, Mnu, Mnu_prev, stage, w_hat);
}

msv_status msv_ndob_estimate(const msv_ndob *o, msv_real M[6][6], const msv_real nu[6],
                             msv_real w_hat[6])
{
    msv_real Mnu[6], stage[6];
    if (o == NULL || M == NULL || nu == NULL || w_hat == NULL) {
        return MSV_E_NULL;
    }
    if (!o->initialised) {
        return MSV_E_NOT_INIT;
    }
    if (!msv_all_finite(nu, 6)) {
        return MSV_E_NONFINITE;
    }
    update(o, M, nu, Mnu, stage, w_hat);
    return MSV_OK;
}

msv_status msv_ndob_commit(msv_ndob *o, msv_real M[6][6], const msv_real nu[6],
                           const msv_real n_k[6], const msv_real tau_applied[6])
{
    msv_real Mnu[6], stage[6], w_hat[6], n_tau[6];
    unsigned j;
    if (o == NULL || M == NULL || nu == NULL || n_k == NULL || tau_applied == NULL) {
        return MSV_E_NULL;
    }
    if (!o->initialised) {
        return MSV_E_NOT_INIT;
    }
    if (!msv_all_finite(nu, 6) || !msv_all_finite(n_k, 6) || !msv_all_finite(tau_applied, 6)) {
        return MSV_E_NONFINITE;
    }
    update(o, M, nu, Mnu, stage, w_hat);
    /* overflow of M nu (the next sample differences against it), of the difference / h, or
     * of n_k - tau_applied; a finite W_hat implies a finite stage (1 - phi > 0 multiplies
     * it, and 0 * inf would be NaN) but not a finite M nu when the observer was not primed
     * (W_hat held) */
    for (j = 0; j < 6u; ++j) {
        n_tau[j] = n_k[j] - tau_applied[j];
    }
    if (!msv_all_finite(w_hat, 6) || !msv_all_finite(Mnu, 6) || !msv_all_finite(n_tau, 6)) {
        return MSV_E_NONFINITE;
    }
    msv_ndob_store(o, stage, w_hat, nu, n_tau);
    return MSV_OK;
}
