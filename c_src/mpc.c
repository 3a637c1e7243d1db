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
    if (!(Tp > MSV_R(0))) {
        return MSV_E_HORIZON;
    }
    if (rc != 0u) {
        return MSV_E_PARAM;
    }
    /* Gamma2 = [Tp^3/6, Tp^4/8] Q, Gamma3 = Tp^5/20 Q; K = Gamma3^-1 Gamma2' */
    *k0 = MSV_R(10) / (MSV_R(3) * Tp * Tp);
    *k1 = MSV_R(5) / (MSV_R(2) * Tp);
    return MSV_OK;
}

msv_status msv_mpc_wrench(msv_real M[6][6], const msv_real eta[6], const msv_real nu[6],
                          const msv_real a_cmd[6], const msv_real n_k[6],
                          const msv_real w_hat[6], msv_real tau[6])
{
    msv_real Jdot[6][6], Jinv[6][6], jdn[6], rhs[6], nud[6], Mnud[6];
    msv_status st;
    unsigned j;
    if (M == NULL || eta == NULL || nu == NULL || a_cmd == NULL || n_k == NULL ||
        w_hat == NULL || tau == NULL) {
        return MSV_E_NULL;
    }
    if (!msv_all_finite(a_cmd, 6) || !msv_all_finite(n_k, 6) || !msv_all_finite(w_hat, 6)) {
        return MSV_E_NONFINITE;
    }
    st = msv_model_J_dot(eta, nu, Jdot);
    if (st != MSV_OK) {
        return st;
    }
    (void)msv_model_J_inv(eta, Jinv); /* cannot fail once J_dot accepted eta */
    msv_mat6_vec(&Jdot[0][0], nu, jdn);
    for (j = 0; j < 6; ++j) {
        rhs[j] = a_cmd[j] - jdn[j];
    }
    /* nu_dot wanted = J^-1 (eta_ddot_cmd - J_dot nu); tau = M nu_dot + n - W_hat */
    msv_mat6_vec(&Jinv[0][0], rhs, nud);
    msv_mat6_vec(&M[0][0], nud, Mnud);
    for (j = 0; j < 6; ++j) {
        tau[j] = Mnud[j] + n_k[j] - w_hat[j];
    }
    return MSV_OK;
}
