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
 *
 * The sea (msv_plant_step_sea): an ocean current v_c (NED, m/s) and
 * thruster dynamics. With the current, the hydrodynamic terms act on the
 * relative velocity nu_r = nu - nu_c, nu_c = [R(eta)' v_c; 0 0 0] (irrotational
 * current), and the rigid-body terms on nu (Fossen 2011, Sec. 10.3, ocean
 * currents; the same split in Sec. 8.3 for the relative-velocity model):
 *   M_RB nu_dot + C_RB(nu) nu + M_A nu_r_dot + C_A(nu_r) nu_r + D(nu_r) nu_r
 *     + g(eta) = B_t T + d.
 * The body-frame current rate follows from R_dot = R S(omega):
 *   d/dt (R' v_c) = R_dot' v_c + R' v_c_dot = -S(omega) R' v_c + R' v_c_dot,
 * so nu_c_dot = [-omega x (R' v_c) + R' v_c_dot; 0]; for a current constant in
 * NED (v_c_dot = 0) only the first term remains. C_RB and C_A are the
 * skew-symmetric forms of msv_model_coriolis built from M_RB and M_A of the
 * true vehicle (M_RB + M_A = M_t). W keeps its definition with the effective
 * n_t = C_RB(nu) nu + C_A(nu_r) nu_r + D(nu_r) nu_r + g - M_A nu_c_dot, so the
 * identity M_n nu_dot = -n_n + B_n T + W still holds exactly, T being the
 * thrust applied at that instant.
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
    msv_real M_t_inv[6][6];              /* M_t^-1 (from the factor, at init) */
    msv_real B_t[6][MSV_MAX_THRUSTERS];
    msv_real M_n[6][6];                  /* nominal M */
    msv_real B_n[6][MSV_MAX_THRUSTERS];
    msv_vehicle nominal;
    int initialised;
    /* the sea (msv_plant_step_sea): M_RB and M_A of the true vehicle, and the thruster
     * dynamics set by msv_plant_set_thrusters (all 0 after init = instant thrusters) */
    msv_real M_RB_t[6][6], M_A_t[6][6];
    msv_real thr_time_constant[MSV_MAX_THRUSTERS]; /* s, first-order lag; 0 = none */
    msv_real thr_rate_limit[MSV_MAX_THRUSTERS];    /* N/s, |dT/dt| bound; 0 = none */
    msv_real thr_dead_band[MSV_MAX_THRUSTERS];     /* N, |command| <= this gives 0; 0 = none */
    msv_hydro hydro_t, hydro_n;          /* damping and restoring data of truth and nominal */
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

/**
 * Right-hand side: true acceleration nu_dot and W (may be NULL) at one instant (for checks
 * and solvers), with the current row [v_c, v_c_dot] (NED; NULL = no current: the model
 * without a current, as msv_plant_step integrates it; a row of zeros is the current model
 * of msv_plant_step_sea, the same to rounding).
 */
msv_status msv_plant_accel(const msv_plant *p, const msv_real eta[6], const msv_real nu[6],
                           const msv_real *thrust, const msv_real d[6],
                           const msv_real current[6], msv_real nu_dot[6], msv_real w_true[6]);

/**
 * Sets the thruster dynamics of msv_plant_step_sea: per thruster (truth.n_thrusters
 * values each) a first-order lag time constant (s), a rate limit (N/s) and a dead
 * band (N), each >= 0 with 0 = off. NULL leaves that parameter off for every
 * thruster. MSV_E_PARAM for a negative value (the plant is then unchanged).
 */
msv_status msv_plant_set_thrusters(msv_plant *p, const msv_real *time_constant,
                                   const msv_real *rate_limit, const msv_real *dead_band);

/**
 * msv_plant_step with an ocean current, thruster dynamics and failed thrusters.
 *
 * thrust: the applied thrust (truth.n_thrusters values), a plant state: in at t0,
 *   out at t0 + n_sub h. cmd: the commanded thrust, held over the interval.
 *   failed: bit i set = thruster i gives zero thrust (bits >= n_thrusters: MSV_E_PARAM).
 * Per thruster and sub-step of h: the command goes through the dead band
 *   (|cmd| <= dead_band gives 0; a failed thruster commands 0), then the end value
 *   is the exact first-order lag response to that held command,
 *   c + (T0 - c) exp(-h / time_constant), its change limited to rate_limit h.
 *   Inside the sub-step the thrust is linear between the two end values: the RK4
 *   stages see T0, (T0 + T1) / 2, (T0 + T1) / 2, T1. A thruster with neither lag
 *   nor rate limit (and a failed one) jumps to its command at t0, as in
 *   msv_plant_step.
 * d: as msv_plant_step. current: NULL (no current) or 2 n_sub + 1 rows of 6 at
 *   the RK4 stage times: [v_c (NED, m/s), v_c_dot (NED, m/s^2)].
 * thrust_mean (may be NULL): the mean applied thrust over the interval (the exact
 *   integral of the piecewise-linear thrust, divided by n_sub h). w_true and
 *   nu_dot (may be NULL): at the end time, with the applied thrust there.
 * With current = NULL, no dynamics and failed = 0 the result is bit-identical to
 * msv_plant_step. On error eta, nu and thrust are left unchanged.
 */
msv_status msv_plant_step_sea(const msv_plant *p, msv_real eta[6], msv_real nu[6],
                              msv_real *thrust, const msv_real *cmd, unsigned failed,
                              const msv_real *d, const msv_real *current, unsigned n_sub,
                              msv_real h, msv_real *thrust_mean, msv_real w_true[6],
                              msv_real nu_dot[6]);

#ifdef __cplusplus
}
#endif

#endif /* MSVCTL_PLANT_H */
