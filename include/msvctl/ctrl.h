/*
 * msvctl -- the controller object: DOB-MPC (the letter), I-MPC and DOB-SMC.
 *
 * Usage: msv_ctrl_config_default(&cfg); fill cfg.vehicle and overrides;
 * msv_ctrl_init(&c, &cfg); then msv_ctrl_step(&c, &in, &out) every dt.
 * The object is caller-owned, fixed-size, and holds no pointers: two
 * controllers never share state. On any error step() writes zero thrust and
 * leaves the controller's state untouched.
 */
#ifndef MSVCTL_CTRL_H
#define MSVCTL_CTRL_H

#include "msvctl/alloc.h"
#include "msvctl/ndob.h"
#include "msvctl/mpc.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum msv_ctrl_kind {
    MSV_CTRL_DOB_MPC = 0,  /* NDOB + explicit MPC (letter eq. 13) */
    MSV_CTRL_I_MPC = 1,    /* explicit MPC + integral of the error, with anti-windup */
    MSV_CTRL_DOB_SMC = 2   /* NDOB + sliding mode, sign() or boundary layer */
} msv_ctrl_kind;

typedef struct msv_ctrl_config {
    msv_ctrl_kind kind;
    msv_vehicle vehicle;              /* nominal model used by the controller */
    msv_real dt;                      /* sample time, s (> 0) */
    msv_real Tp;                      /* prediction horizon, s (> 0) */
    unsigned rc;                      /* control order (only 0) */
    msv_real observer_bandwidth[6];   /* Lambda, 1/s (> 0) */
    msv_real alloc_weight[MSV_MAX_THRUSTERS];      /* allocation weights (> 0), per thruster */
    msv_real k_i;                     /* I-MPC integral gain K_I (>= 0), N/(m s) */
    msv_real integral_limit;          /* I-MPC |integral| clamp per axis (> 0) */
    msv_real c_s;                     /* SMC surface slope (> 0), 1/s */
    msv_real k_s;                     /* SMC switching gain (>= 0), m/s^2 */
    msv_real boundary_layer;          /* SMC: 0 = sign(), > 0 = sat(eps / boundary_layer) */
    /* allocation (alloc.h): wrench weighting S, axis priorities, thrust rate limits */
    msv_real wrench_weight[6];        /* S per axis (> 0), default 1 (SI units) */
    unsigned axis_priority[6];        /* level per axis, 0 served first (0..5); all 0 = none */
    msv_real thrust_rate_limit[MSV_MAX_THRUSTERS]; /* N/s (>= 0), 0 = no rate limit */
} msv_ctrl_config;

typedef struct msv_ctrl {
    msv_ctrl_kind kind;
    msv_vehicle vehicle;
    msv_real M[6][6];
    msv_real dt, k0, k1, k_i, integral_limit, c_s, k_s, boundary_layer;
    msv_alloc alloc;
    msv_ndob ndob;
    msv_real integral[6];            /* I-MPC: integral of eta - eta_r */
    unsigned last_sat_mask;          /* saturation of the previous step (anti-windup) */
    msv_real thrust_prev[MSV_MAX_THRUSTERS]; /* thrust of the last sample (rate limits) */
    unsigned long steps;
    int initialised;
} msv_ctrl;

typedef struct msv_ctrl_input {
    msv_real eta[6];        /* measured pose */
    msv_real nu[6];         /* measured body velocity */
    msv_real eta_r[6];      /* reference pose */
    msv_real eta_dot_r[6];  /* its first derivative */
    msv_real eta_ddot_r[6]; /* its second derivative */
} msv_ctrl_input;

typedef struct msv_ctrl_output {
    msv_real thrust[MSV_MAX_THRUSTERS]; /* N, zero on error */
    msv_real tau_cmd[6];                /* commanded wrench */
    msv_real tau_achieved[6];           /* B T */
    msv_real w_hat[6];                  /* observer estimate used in this step (0 for I-MPC) */
    unsigned sat_mask;                  /* bit i: thruster i at a limit */
    unsigned axis_limited;              /* bit j: achieved != commanded on axis j */
    unsigned alloc_iterations;          /* active-set iterations of the allocation (0: none) */
    msv_status status;                  /* same as the return value */
} msv_ctrl_output;

/** Fills cfg with the letter's settings (DOB-MPC, dt 0.05, Tp 2, Lambda 70,
 *  K_I 50, c_s 5, K_s 0.5, sign()), thrust and wrench weights 1, no axis priorities,
 *  no rate limits; the vehicle is zeroed and must be set. */
msv_status msv_ctrl_config_default(msv_ctrl_config *cfg);

/** Validates everything in cfg and precomputes gains, M, B and B^+. */
msv_status msv_ctrl_init(msv_ctrl *c, const msv_ctrl_config *cfg);

/** Clears observer, integral and counters; keeps the configuration. */
msv_status msv_ctrl_reset(msv_ctrl *c);

/** One control step. On error: zero thrust, status set, state untouched. */
msv_status msv_ctrl_step(msv_ctrl *c, const msv_ctrl_input *in, msv_ctrl_output *out);

/**
 * Marks failed thrusters (bit i). lost_dof may be NULL. The wrench directions
 * lost are then in c->alloc.lost_dirs (rows 0 .. 5 - c->alloc.rank) and the axes
 * they involve in c->alloc.lost_axis_mask. Rewrites the allocator's
 * pseudo-inverse: never call it concurrently with msv_ctrl_step.
 */
msv_status msv_ctrl_set_faults(msv_ctrl *c, unsigned fault_mask, unsigned *lost_dof);

/**
 * Tells the observer the thrust really applied during the last step, when it
 * differs from what step() returned (e.g. an actuator driver clipped it).
 */
msv_status msv_ctrl_report_applied(msv_ctrl *c, const msv_real *thrust);

#ifdef __cplusplus
}
#endif

#endif /* MSVCTL_CTRL_H */
