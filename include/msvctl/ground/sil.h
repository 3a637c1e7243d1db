/*
 * msvctl -- the whole software-in-the-loop run in C (ground only: never linked by firmware).
 *
 * One call runs the closed loop of msvctl.sim.loop.simulate (Python engine "python") over
 * controller steps k = s->k .. k_end - 1, on caller-owned arrays only:
 *
 *   log eta_k, nu_k and W_true (the plant's W at t_k);
 *   measure: y = the truth, or the sensor model of msvctl.sensors (latency, additive
 *     error, quantisation, NaN / freeze drop-outs; every random number drawn beforehand);
 *   faults: when f_ctrl[k] changes, msv_ctrl_set_faults; log the DOF and axes lost;
 *   release (guidance "release"): the reference of the released NED axes is the measured
 *     pose, its rate J(eta_m) nu_m (NaN when eta_m or nu_m is not finite or at the gimbal
 *     pose), its acceleration 0;
 *   msv_ctrl_step; on an error status the step logs zero thrust, wrench and estimate;
 *   the plant: msv_plant_step (sea = 0) or msv_plant_step_sea with the current, the
 *     thruster state and the plant's fault mask f_plant[k] (sea = 1);
 *   feedback = 1: msv_ctrl_report_applied with the mean applied thrust.
 *
 * The state between calls lives in msv_sil_state (caller-owned), so a run may be split
 * into pieces (for a progress bar) with the same result as one call. No heap, no
 * globals; the controller and the plant are initialised by the caller.
 *
 * Layouts, all row-major msv_real unless said otherwise (N = n_steps, n = thrusters):
 *   eta_r, eta_dot_r, eta_ddot_r: N rows of 6 (more rows are ignored);
 *   d: 2 n_sub N + 1 rows of 6, the disturbance at t = j h / 2 (the RK4 stage times);
 *   current: NULL or the same rows [v_c, v_c_dot] (NED), read only when sea = 1;
 *   f_plant, f_ctrl: NULL (no faults) or N int64 bit masks;
 *   sensors: see msv_sil_sensors; NULL = the controller measures the truth.
 */
#ifndef MSVCTL_GROUND_SIL_H
#define MSVCTL_GROUND_SIL_H

#include <stdint.h>

#include "msvctl/ctrl.h"
#include "msvctl/plant.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Sensor drop-out codes (msvctl.sensors OK / NAN / FREEZE). */
#define MSV_SIL_OK 0
#define MSV_SIL_NAN 1
#define MSV_SIL_FREEZE 2

/** Where a run stopped with an error (msv_sil_state.fail_stage). */
#define MSV_SIL_STAGE_NONE 0     /* no error */
#define MSV_SIL_STAGE_ARGS 1     /* an argument of msv_sil_start / msv_sil_run */
#define MSV_SIL_STAGE_START 2    /* msv_plant_accel(_sea) at the initial state */
#define MSV_SIL_STAGE_FAULTS 3   /* msv_ctrl_set_faults */
#define MSV_SIL_STAGE_PLANT 4    /* msv_plant_step(_sea): the plant diverged */
#define MSV_SIL_STAGE_FEEDBACK 5 /* msv_ctrl_report_applied */

/** The realised sensor errors of a run (msvctl.sensors.SensorRun). Channel j of 12:
 *  x y z phi theta psi u v w p q r. At step k, y_j = Q_j(x_j(k - L_j) + additive[k][j])
 *  with the truth x at max(k - L_j, 0) and Q_j rounding to a multiple of quantisation[j]
 *  (half to even; 0 = none); then dropout[k][j] = NAN gives NaN, FREEZE (k > 0) repeats
 *  the output of step k - 1. */
typedef struct msv_sil_sensors {
    const msv_real *additive;        /* N rows of 12: bias + random walk + white noise */
    const unsigned char *dropout;    /* N rows of 12: MSV_SIL_OK, _NAN or _FREEZE */
    unsigned latency[12];            /* samples (< N) */
    msv_real quantisation[12];       /* output step (finite, >= 0; 0 = none) */
} msv_sil_sensors;

/** The inputs of a run (see the top of this file for the layouts). */
typedef struct msv_sil_setup {
    unsigned long n_steps;           /* N >= 1 */
    unsigned n_sub;                  /* RK4 sub-steps per controller step (1 ..
                                      * MSV_PLANT_MAX_SUBSTEPS) */
    msv_real h;                      /* RK4 sub-step, s (> 0): dt / n_sub */
    const msv_real *eta_r, *eta_dot_r, *eta_ddot_r;
    const msv_real *d;
    const msv_real *current;
    const int64_t *f_plant, *f_ctrl;
    const msv_sil_sensors *sensors;
    int sea;                         /* 1: msv_plant_step_sea (current, dynamics, faults) */
    int feedback;                    /* 1: msv_ctrl_report_applied each step */
    int release;                     /* 1: guidance lost_dof = "release" */
} msv_sil_setup;

/** Caller-owned outputs, every one required (the rows of msvctl.sim.loop.SimResult). */
typedef struct msv_sil_log {
    msv_real *eta, *nu;              /* N + 1 rows of 6: the truth at t_k (row N: the end) */
    msv_real *eta_meas, *nu_meas;    /* N rows of 6: what the controller was given */
    msv_real *thrust;                /* N rows of n: the command (0 on an error step) */
    msv_real *thrust_applied;        /* N rows of n: mean thrust applied over the step */
    msv_real *tau, *tau_achieved, *w_hat; /* N rows of 6 (0 on an error step) */
    msv_real *w_true;                /* N rows of 6: the plant's W at t_k */
    int64_t *sat_mask;               /* N: thrusters at a limit (0 on an error step) */
    int64_t *status;                 /* N: msv_ctrl_step's status */
    int64_t *lost_dof;               /* N: DOF lost to the controller's fault set */
    int64_t *lost_axes;              /* N: bit j, axis j enters a lost direction */
} msv_sil_log;

/** The loop's state between calls (fill with msv_sil_start). */
typedef struct msv_sil_state {
    msv_real eta[6], nu[6];          /* the plant's state at t_k */
    msv_real applied[MSV_MAX_THRUSTERS]; /* the plant's thruster state (sea) */
    msv_real w_now[6];               /* W at t_k */
    unsigned long k;                 /* next step */
    unsigned known;                  /* the controller's fault mask */
    unsigned lost_dof, lost_axes;    /* what it loses (msv_ctrl_set_faults, alloc) */
    unsigned release_mask;           /* bit j: NED axis j released (release = 1) */
    int fail_stage;                  /* MSV_SIL_STAGE_*: what failed, NONE if nothing */
    unsigned long fail_step;         /* the step it failed at */
    int started;
} msv_sil_state;

/** The NED pose axes released when the body axes in lost_axes (bit j = surge sway heave
 *  roll pitch yaw) enter a lost direction: surge or sway -> x and y, heave -> z, roll ->
 *  phi, pitch -> theta, yaw -> psi. */
unsigned msv_sil_release_mask(unsigned lost_axes);

/**
 * Starts a run at (eta0, nu0): W at t_0 with zero thrust (msv_plant_accel, or
 * msv_plant_accel with the current row 0 when sea = 1), no faults known. On error
 * the state says where (fail_stage START for the plant's status, ARGS for a bad setup).
 */
msv_status msv_sil_start(msv_sil_state *s, const msv_plant *p, const msv_sil_setup *su,
                         const msv_real eta0[6], const msv_real nu0[6]);

/**
 * Runs steps s->k .. k_end - 1 (k_end <= n_steps) and, when k_end = n_steps, writes the
 * final state to row N of log->eta and log->nu. Returns MSV_OK, or the status of what
 * failed (s->fail_stage, s->fail_step; the logs hold every step before it, and the
 * run cannot continue). The controller c must have as many thrusters as the plant.
 */
msv_status msv_sil_run(msv_sil_state *s, msv_ctrl *c, const msv_plant *p,
                       const msv_sil_setup *su, const msv_sil_log *log, unsigned long k_end);

#ifdef __cplusplus
}
#endif

#endif /* MSVCTL_GROUND_SIL_H */
