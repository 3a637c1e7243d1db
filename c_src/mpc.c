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

void msv_mpc_nud(const msv_att *att, const msv_real jdn[6], const msv_real a_cmd[6],
                 msv_real nud[6])
{
    msv_real v[6];
    unsigned i;
    /* nu_dot wanted = J^-1 (eta_ddot_cmd - J_dot nu), J^-1 = blockdiag(R', T^-1) with
     * T^-1 = [[1, 0, -s_th], [0, c_ph, c_th s_ph], [0, -s_ph, c_th c_ph]] */
    for (i = 0; i < 6; ++i) {
        v[i] = a_cmd[i] - jdn[i];
    }
    for (i = 0; i < 3; ++i) {
        nud[i] = att->R[0][i] * v[0] + att->R[1][i] * v[1] + att->R[2][i] * v[2];
    }
    nud[3] = v[3] + -att->sth * v[5];
    nud[4] = att->cph * v[4] + att->cth * att->sph * v[5];
    nud[5] = -att->sph * v[4] + att->cth * att->cph * v[5];
}

void msv_mpc_tau(const msv_real v[6], const msv_real n_k[6], const msv_real w_hat[6],
                 msv_real tau[6])
{
    unsigned j;
    /* tau = M nu_dot + n - W_hat, v = M nu_dot */
    for (j = 0; j < 6; ++j) {
        tau[j] = v[j] + n_k[j] - w_hat[j];
    }
}

msv_status msv_mpc_wrench(msv_real M[6][6], const msv_real eta[6], const msv_real nu[6],
                          const msv_real a_cmd[6], const msv_real n_k[6],
                          const msv_real w_hat[6], msv_real tau[6])
{
    msv_att att;
    msv_real eta_dot[6], jdn[6], nud[6], Mnud[6];
    if (M == NULL || eta == NULL || nu == NULL || a_cmd == NULL || n_k == NULL ||
        w_hat == NULL || tau == NULL) {
        return MSV_E_NULL;
    }
    if (!msv_all_finite(a_cmd, 6) || !msv_all_finite(n_k, 6) || !msv_all_finite(w_hat, 6) ||
        !msv_all_finite(eta, 6) || !msv_all_finite(nu, 6)) {
        return MSV_E_NONFINITE;
    }
    msv_att_eval(eta, &att);
    if (att.gimbal) {
        return MSV_E_GIMBAL;
    }
    msv_att_rates(&att, nu, eta_dot, jdn);
    msv_mpc_nud(&att, jdn, a_cmd, nud);
    msv_mat6_vec(&M[0][0], nud, Mnud);
    msv_mpc_tau(Mnud, n_k, w_hat, tau);
    return MSV_OK;
}
