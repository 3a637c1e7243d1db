/* msvctl -- explicit nonlinear MPC gains and law (letter eqs. 13-19). */
#include "msvctl/mpc.h"
#include "msv_internal.h"

msv_status msv_mpc_gains(msv_real Tp, unsigned rc, msv_real *k0, msv_real *k1)
{
    if (k0 == NULL || k1 == NULL) {
        return MSV_E_NULL;
    }
    if (!MSV_ISFINITE(Tp)) {
        return MSV_E_NONFINITE;
    }
    if (!(Tp >= MSV_R(MSV_MPC_TP_MIN)) || !(Tp <= MSV_R(MSV_MPC_TP_MAX))) {
        return MSV_E_HORIZON;
    }
    if (rc != 0u) {
        return MSV_E_PARAM;
    }
    /* Gamma2 = [Tp^3/6, Tp^4/8] Q, Gamma3 = Tp^5/20 Q; K = Gamma3^-1 Gamma2' (finite: at
     * MSV_MPC_TP_MIN, k0 = 2.1e8, far inside float's range) */
    *k0 = MSV_R(10) / (MSV_R(3) * Tp * Tp);
    *k1 = MSV_R(5) / (MSV_R(2) * Tp);
    return MSV_OK;
}

msv_status msv_mpc_wrench(msv_real M[6][6], const msv_real eta[6], const msv_real nu[6],
                          const msv_real a_cmd[6], const msv_real n_k[6],
                          const msv_real w_hat[6], msv_real tau[6])
{
    msv_att att;
    msv_real eta_dot[6], jdn[6], nud[6], Mnud[6];
    unsigned j;
    if (M == NULL || eta == NULL || nu == NULL || a_cmd == NULL || n_k == NULL ||
        w_hat == NULL || tau == NULL) {
        return MSV_E_NULL;
    }
    if (!msv_all_finite(a_cmd, 6) || !msv_all_finite(n_k, 6) || !msv_all_finite(w_hat, 6) ||
        !msv_all_finite(eta, 6) || !msv_all_finite(nu, 6)) {
        return MSV_E_NONFINITE;
    }
    msv_att_eval(eta, &att);
    if (att.gimbal != 0) {
        return MSV_E_GIMBAL;
    }
    msv_att_rates(&att, nu, eta_dot, jdn);
    for (j = 0; j < 6u; ++j) {
        jdn[j] = a_cmd[j] - jdn[j]; /* v = a_cmd - J_dot nu */
    }
    msv_att_Jinv_mul(&att, jdn, nud);
    msv_mat6_vec(&M[0][0], nud, Mnud);
    msv_mpc_tau(Mnud, n_k, w_hat, tau);
    return MSV_OK;
}
