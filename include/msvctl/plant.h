/*
 * msvctl -- plant for software-in-the-loop simulation (not needed onboard).
 *
 * Integrates the perturbed model (letter eq. 1) with fixed-step RK4:
 *   eta_dot = J(eta) nu,
 *   M_t nu_dot = B_t T + d(t) - C_t(nu) nu - D_t(nu) nu - g_t(eta),
 * thrust held constant over the interval (zero-order hold), and reports the
 * true lumped disturbance seen by a controller holding the nominal model
 * (letter eq. 2):
 *   W = d + (B_t - B_n) T - (M_t - M_n) nu_dot - (n_t - n_n),
 * so that M_n nu_dot = -n_n + B_n T + W holds exactly.
 */
#ifndef MSVCTL_PLANT_H
#define MSVCTL_PLANT_H

#include "msvctl/alloc.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Largest RK4 sub-step count per plant call. */
#define MSV_PLANT_MAX_SUBSTEPS 1000

typedef struct msv_plant {
    msv_vehicle truth;                   /* perturbed ("true") parameters */
    msv_real M_t[6][6], M_t_chol[6][6];  /* true M and its Cholesky factor */
    msv_real B_t[6][MSV_MAX_THRUSTERS];
    msv_real M_n[6][6];                  /* nominal M */
    msv_real B_n[6][MSV_MAX_THRUSTERS];
    msv_vehicle nominal;
    int initialised;
} msv_plant;

msv_status msv_plant_init(msv_plant *p, const msv_vehicle *truth, const msv_vehicle *nominal);

/**
 * Advances (eta, nu) by n_sub RK4 steps of h each, in place. thrust has
 * truth.n_thrusters values. d holds 2*n_sub + 1 disturbance wrenches
 * (row-major, 6 each) at t0, t0 + h/2, t0 + h, ..., t0 + n_sub h, as the RK4
 * stages need them. On return w_true (may be NULL) is W at the end time and
 * nu_dot (may be NULL) the true acceleration there.
 * On error the state is left unchanged.
 */
msv_status msv_plant_step(const msv_plant *p, msv_real eta[6], msv_real nu[6],
                          const msv_real *thrust, const msv_real *d, unsigned n_sub,
                          msv_real h, msv_real w_true[6], msv_real nu_dot[6]);

/** Right-hand side: true acceleration and W at one instant (for checks and solvers). */
msv_status msv_plant_accel(const msv_plant *p, const msv_real eta[6], const msv_real nu[6],
                           const msv_real *thrust, const msv_real d[6], msv_real nu_dot[6],
                           msv_real w_true[6]);

#ifdef __cplusplus
}
#endif

#endif /* MSVCTL_PLANT_H */
