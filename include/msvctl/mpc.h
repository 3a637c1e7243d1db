/*
 * msvctl -- explicit nonlinear MPC (letter eqs. 9-19, Theorem 1).
 *
 * With control order r_c = 0 and relative degree 2 the optimal law of the
 * letter reduces to eta_ddot = -k0 (eta - eta_r) - k1 (eta_dot - eta_dot_r) +
 * eta_ddot_r with K = Gamma3^-1 Gamma2' = [10/(3 Tp^2), 5/(2 Tp)] (Q = q I cancels).
 */
#ifndef MSVCTL_MPC_H
#define MSVCTL_MPC_H

#include "msvctl/model.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Tp, s: MSV_E_HORIZON outside [MSV_MPC_TP_MIN, MSV_MPC_TP_MAX]. The largest is the
 * controller's (ctrl.h: MSV_CTRL_TP_MAX is this, its reason there). The smallest is the
 * shortest horizon any controller sample can use stably: Tp > 1.25 dt (ctrl.h,
 * MSV_CTRL_GAIN_DT_MAX) with dt >= MSV_CTRL_DT_MIN = 1e-4 s (msv_ctrl_init checks the
 * dt-relative bound itself) */
#define MSV_MPC_TP_MIN 1.25e-4
#define MSV_MPC_TP_MAX 1000.0

/** k0 = 10/(3 Tp^2), k1 = 5/(2 Tp). Only r_c = 0 is supported (MSV_E_PARAM otherwise).
 * MSV_E_HORIZON for Tp outside [MSV_MPC_TP_MIN, MSV_MPC_TP_MAX] (the gains are finite
 * inside it); nothing is written then. */
msv_status msv_mpc_gains(msv_real Tp, unsigned rc, msv_real *k0, msv_real *k1);

/**
 * Wrench form of law (13):
 *   tau = M J^-1 (a_cmd - J_dot nu) + n(eta, nu) - w_hat,
 * with a_cmd given (see msv_ctrl for how each controller kind forms it).
 * n_k = C nu + D nu + g (nominal).
 */
msv_status msv_mpc_wrench(msv_real M[6][6], const msv_real eta[6], const msv_real nu[6],
                          const msv_real a_cmd[6], const msv_real n_k[6],
                          const msv_real w_hat[6], msv_real tau[6]);

#ifdef __cplusplus
}
#endif

#endif /* MSVCTL_MPC_H */
