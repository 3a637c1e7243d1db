/*
 * msvctl -- the controller object: DOB-MPC (the letter), I-MPC and DOB-SMC.
 *
 * Usage: msv_ctrl_config_default(&cfg); fill cfg.vehicle and overrides;
 * msv_ctrl_init(&c, &cfg); then msv_ctrl_step(&c, &in, &out) every dt.
 * The object is caller-owned, fixed-size, and holds no pointers: two
 * controllers never share state.
 *
 * Errors and missing samples: on any error of an initialised controller, step()
 * writes the safe output (safe_mode: zero thrust by default; out.safe says which),
 * sets the status, and leaves the state untouched except the re-prime flag
 * (msv_ctrl.reprime = 1) and, for MSV_SAFE_HOLD and MSV_SAFE_RAMP, the thrust the
 * safe output applied (the next sample's rate limits, and a lag model's state, count
 * from it; with MSV_SAFE_ZERO they count from 0). A sample that is not delivered at
 * all is reported with msv_ctrl_skip(), which sets the same flag and counts as a
 * sample of the safe output (msv_ctrl_safe_output gives its thrust). Other errors
 * (NULL arguments, an object not initialised, MSV_E_CORRUPT) write zero thrust. The
 * next good sample then only re-primes: the observer stores nu and n less
 * the applied wrench and holds W_hat (the difference M (nu_k - nu_{k-1}) / h
 * starts again from that sample; the wrench applied over the failed or skipped
 * interval - zero, or whatever the driver did - never enters a residual), and
 * the measurement pre-filters restart from that sample's measurement. The
 * integral of I-MPC is held over the gap.
 *
 * Pitch margin: step() refuses with MSV_E_PITCH (zero thrust) when the
 * measured pitch, or the pitch of the pose the law uses (the pre-filtered one
 * if that filter is on), is beyond pitch_limit: |cos(theta)| < cos(pitch_limit).
 * The law uses J^-1, J_dot and T(theta), whose norms grow like 1/cos(theta)
 * (at 89.9 deg the wrench is ~1e5 N m); MSV_E_GIMBAL stays as the last guard
 * of the kinematics functions.
 */
#ifndef MSVCTL_CTRL_H
#define MSVCTL_CTRL_H

#include "msvctl/alloc.h"
#include "msvctl/ndob.h"
#include "msvctl/mpc.h"

#ifdef __cplusplus
extern "C" {
#endif

/* The default step budget (msv_ctrl_config_default's alloc_step_iter): 3 active-set
 * iterations of the allocation per step, what a steady saturated sample needs from its warm
 * start. It bounds the worst DOB-MPC step of the default configuration on the Cortex-M4F
 * (float, -O2) to 10,000 instructions on adversarial saturated wrenches (the worst found,
 * and the far higher steps without it: docs/firmware.md, "A bounded worst-case step"), and
 * firmware/budgets.toml. With axis priorities it bounds the priority solve too, over all its
 * levels (its worst step: docs/firmware.md, "A bounded worst-case step"). */
#define MSV_CTRL_STEP_ITER_DEFAULT 3u

/* The default largest gain of the thruster lag compensation (msv_ctrl_config_default's
 * thrust_lag_gain): the command is c = T_hat + G (T_w - T_hat), the wanted thrust T_w less the
 * predicted one T_hat amplified by G, with G = min(thrust_lag_gain, 1 / (1 - exp(-dt / tc))):
 * the predicted thrust then follows the wanted one with the lag tc / G instead of tc (a
 * first-order lead-lag, (tc s + 1) / (tc / G s + 1)). G is also the gain of the command at the
 * sample rate, and so about the factor on the thrust rate of a disturbance that changes
 * from sample to sample: 1.5 keeps it within 2x (docs/thrusters.md). */
#define MSV_CTRL_LAG_GAIN_DEFAULT 1.5

/* ---- the ranges msv_ctrl_init accepts (docs/c_api.md, "Ranges checked at init") ----
 * Every setting and every gain derived from it is checked before anything is written, so
 * that no configuration init accepts fails a zero-input step (eta = eta_r, nu = 0, the
 * reference still) in double or float. A limit relative to dt bounds a setting where the
 * controller discretises it. The status is the setting's: MSV_E_DT, MSV_E_HORIZON,
 * MSV_E_BANDWIDTH (the observer), MSV_E_PARAM (the rest). */

/* dt, s: MSV_E_DT outside [MSV_CTRL_DT_MIN, MSV_CTRL_DT_MAX]. 0.1 ms (10 kHz) is beyond any
 * sensor or thruster rate of an underwater vehicle, and there the observer's
 * (M nu_k - M nu_k-1) / dt turns float's rounding of M nu into 10 N of force noise (ndob.h:
 * 0.02 N at 50 ms). 1 s keeps 6 samples in a period of JIAOLONG's roll pendulum (5.8 s, the
 * fastest of its passive motions); a slower loop cannot shape it, and a larger dt is
 * likely ms given for s. */
#define MSV_CTRL_DT_MIN MSV_NDOB_H_MIN /* 1e-4 (ndob.h) */
#define MSV_CTRL_DT_MAX MSV_NDOB_H_MAX /* 1.0 */

/* The largest velocity-error gain times dt (k1 dt of the MPC kinds, c_s dt and, with a
 * boundary layer, (c_s + k_s / boundary_layer) dt of DOB-SMC), exclusive. The law's
 * velocity error, held over a sample, decays by 1 - g dt per sample on the nominal model:
 * beyond g dt = 2 it grows (the double integrator under e_ddot = -k0 e - k1 e_dot with a
 * zero-order hold is stable iff k1 dt < 2 and k0 dt^2 < 2 k1 dt). For the MPC gains
 * k1 = 5 / (2 Tp), k0 = 10 / (3 Tp^2) it is Tp > 1.25 dt (MSV_E_HORIZON): a horizon of about
 * a sample, or less, cannot be sampled stably. */
#define MSV_CTRL_GAIN_DT_MAX 2.0

/* Tp, s: MSV_E_HORIZON beyond it (and below 1.25 dt, above). The nominal loop's natural
 * frequency is sqrt(k0) = 1.83 / Tp: at 1000 s it settles in a quarter of an hour, slower
 * than any manoeuvre a dive asks for; a larger Tp is a units mistake (ms for s). */
#define MSV_CTRL_TP_MAX MSV_MPC_TP_MAX /* 1000 (mpc.h) */

/* The discrete poles exp(-x) of the observer (x = observer_bandwidth dt, MSV_E_BANDWIDTH), of
 * the pre-filters (x = pose_filter_gain dt and velocity_filter_bandwidth dt where on) and of
 * the thrusters' lag model (x = dt / thrust_time_constant where on; lower bound only),
 * MSV_E_PARAM for the last two: x within [MSV_CTRL_POLE_DT_MIN, MSV_CTRL_POLE_DT_MAX].
 * Below 1e-5 the pole is within 1e-5 of 1: float's spacing there (6e-8) is 0.6 % of 1 - exp(-x),
 * the rate the filter moves at (1e-30 does not move it at all). Above 20 the pole is 2e-9,
 * below float's rounding of 1: the filter is its input of this sample, whatever the rate, and
 * a larger rate is a units mistake (the letter's Lambda dt is 3.5). The poles computed are
 * checked too: 0 <= exp(-x) < 1. */
#define MSV_CTRL_POLE_DT_MIN MSV_NDOB_POLE_MIN /* 1e-5 (ndob.h) */
#define MSV_CTRL_POLE_DT_MAX MSV_NDOB_POLE_MAX /* 20 */

/* thrust_time_constant, s (where > 0): MSV_E_PARAM beyond it. A thruster's lag is its
 * propeller's spin-up, 0.05 to 2 s; 100 s is no thruster (or ms given for s). */
#define MSV_CTRL_LAG_TC_MAX 100.0

/* k_s, m/s^2 (rad/s^2): MSV_E_PARAM beyond it. The switching term asks +-k_s of acceleration
 * on every axis; JIAOLONG's thrusters give 0.3 m/s^2 in surge, and 10 m/s^2 (1 g) is beyond
 * any underwater vehicle (with sign() the chattering it drives is k_s dt per sample). */
#define MSV_CTRL_K_S_MAX 10.0

/* integral_limit, m s (rad s): MSV_E_PARAM beyond it. A 1 km error held for 1000 s; a clamp
 * beyond it clamps nothing a mission meets. k_i itself (I-MPC) is bounded by the nominal
 * loop's stability: per axis s^3 + k1 s^2 + k0 s + k_i / m_j is Hurwitz only for
 * k_i < k0 k1 m_j (Routh), m_j the axis's mass or inertia; init refuses
 * k_i >= k0 k1 min_j M_jj (M = M_RB + M_A; M_jj bounds M's smallest eigenvalue from above, so
 * every loop refused is unstable at a level attitude). */
#define MSV_CTRL_INTEGRAL_LIMIT_MAX 1e6

/* ---- the inputs msv_ctrl_step accepts (docs/c_api.md, "Inputs refused by a step") ---- */

/* |x|, |y|, |z| of eta and eta_r, m: MSV_E_POSITION beyond it (the safe output). The NED
 * origin is the dive site; a 7000 m dive's excursion is a few km, and 100 km is beyond any
 * (a position of 1e6 m is a units or origin mistake). Float resolves 7.8 mm at 100 km. */
#define MSV_CTRL_POSITION_MAX 1e5

/* |phi|, |theta|, |psi| of eta and eta_r, rad: MSV_E_ANGLE beyond it (the safe output). An
 * unwrapped heading may count turns: 1,024 rad is 163 of them. The law wraps every angle
 * error to (-pi, pi] and evaluates its trigonometry on the angles as given, which float's
 * msv_sincos keeps within 1.7 ulp up to 1,024 rad (float's spacing there is 6e-5 rad); at
 * 1e7 rad the spacing is 1 rad. */
#define MSV_CTRL_ANGLE_MAX 1024.0

/* msv_ctrl_report_applied with thrust limits on: MSV_E_THRUST for a thrust beyond
 * [t_min - m, t_max + m], m = MSV_CTRL_REPORT_MARGIN max(|t_min|, |t_max|) of that thruster:
 * a driver's measurement may pass a limit by its own error (a few %), not by 10 % of the
 * thruster's range (1e6 N reported for an 873 N thruster is a units or wiring error, and it
 * would enter the observer as a 1e6 N wrench). Without thrust limits only finite values are
 * checked. */
#define MSV_CTRL_REPORT_MARGIN 0.1

/* ---- the safe output and the health flags (docs/c_api.md, "Safe output and health") ---- */

/* The safe output: the thrust of every sample the controller does not compute (a step that
 * fails, a skipped sample). Failed thrusters are always 0. */
typedef enum msv_safe_mode {
    MSV_SAFE_ZERO = 0, /* zero thrust at once (the default: the letter's behaviour) */
    MSV_SAFE_HOLD = 1, /* the last thrust held for safe_hold_time, then ramped down */
    MSV_SAFE_RAMP = 2  /* ramped down towards 0 by at most thrust_rate_limit dt per sample (a
                        * thruster without a rate limit goes to 0 at once) */
} msv_safe_mode;

/* msv_ctrl_output.safe: the output is the step's own (0) or a safe output, and which */
#define MSV_SAFE_OUT_NONE 0u
#define MSV_SAFE_OUT_ZERO 1u /* zero thrust */
#define MSV_SAFE_OUT_HOLD 2u /* the last thrust, held */
#define MSV_SAFE_OUT_RAMP 3u /* the last thrust moved towards 0 within the rate limits */

/* safe_hold_time, s (MSV_SAFE_HOLD): MSV_E_PARAM outside (0, MSV_CTRL_SAFE_HOLD_MAX]. Holding
 * the last thrust bridges a short gap of the sensors (a few samples); for longer the thrust
 * no longer fits the vehicle's state, and after a minute it is a drift, not a hold. */
#define MSV_CTRL_SAFE_HOLD_MAX 60.0

/* msv_ctrl_output.health: flags of a computed step (MSV_OK); 0 when the thresholds are 0 */
#define MSV_HEALTH_TRACKING 1u  /* the position error (2-norm of x y z) beyond
                                 * health_position_error, or an angle error (wrapped) beyond
                                 * health_attitude_error */
#define MSV_HEALTH_SATURATED 2u /* a thruster at a limit for longer than
                                 * health_saturation_time without a sample free of saturation */

/* health_position_error (m), health_attitude_error (rad) and health_saturation_time (s):
 * MSV_E_PARAM below 0 or beyond these (0 = the flag is off). A tracking error of 1 km, an
 * angle error of pi, or a saturation of an hour flag nothing a controller needs flagged. */
#define MSV_CTRL_HEALTH_POSITION_MAX 1000.0
#define MSV_CTRL_HEALTH_ATTITUDE_MAX 3.14159265358979323846
#define MSV_CTRL_HEALTH_TIME_MAX 3600.0

typedef enum msv_ctrl_kind {
    MSV_CTRL_DOB_MPC = 0,  /* NDOB + explicit MPC (letter eq. 13) */
    MSV_CTRL_I_MPC = 1,    /* explicit MPC + integral of the error, with anti-windup */
    MSV_CTRL_DOB_SMC = 2   /* NDOB + sliding mode, sign() or boundary layer */
} msv_ctrl_kind;

typedef struct msv_ctrl_config {
    msv_ctrl_kind kind;
    msv_vehicle vehicle;              /* nominal model used by the controller */
    msv_real dt;                      /* sample time, s (MSV_CTRL_DT_MIN .. MSV_CTRL_DT_MAX) */
    msv_real Tp;                      /* prediction horizon, s (1.25 dt < Tp <= MSV_CTRL_TP_MAX:
                                       * k1 dt < MSV_CTRL_GAIN_DT_MAX) */
    unsigned rc;                      /* control order (only 0) */
    msv_real observer_bandwidth[6];   /* Lambda, 1/s (Lambda dt within MSV_CTRL_POLE_DT_MIN ..
                                       * MSV_CTRL_POLE_DT_MAX) */
    msv_real alloc_weight[MSV_MAX_THRUSTERS];      /* allocation weights (> 0), per thruster */
    msv_real k_i;                     /* I-MPC integral gain K_I (>= 0), N/(m s); for I-MPC
                                       * < k0 k1 min_j M_jj (MSV_CTRL_INTEGRAL_LIMIT_MAX's note) */
    msv_real integral_limit;          /* I-MPC |integral| clamp per axis (> 0,
                                       * <= MSV_CTRL_INTEGRAL_LIMIT_MAX), m s */
    msv_real c_s;                     /* SMC surface slope (> 0, c_s dt < MSV_CTRL_GAIN_DT_MAX),
                                       * 1/s */
    msv_real k_s;                     /* SMC switching gain (0 .. MSV_CTRL_K_S_MAX), m/s^2 */
    msv_real boundary_layer;          /* SMC: 0 = sign(), > 0 = sat(eps / boundary_layer) with
                                       * (c_s + k_s / boundary_layer) dt < MSV_CTRL_GAIN_DT_MAX
                                       * (the layer's linear gain), m/s */
    /* allocation (alloc.h): wrench weighting S, axis priorities, thrust rate limits */
    msv_real wrench_weight[6];        /* S per axis (> 0), default 1 (SI units) */
    msv_real wrench_matrix[6][6];     /* a full S (alloc.h: symmetric positive definite,
                                       * no priorities, wrench_weight all 1); all zero
                                       * (default): diag(wrench_weight) */
    unsigned axis_priority[6];        /* level per axis, 0 served first (0..5); all 0 = none */
    msv_real thrust_rate_limit[MSV_MAX_THRUSTERS]; /* N/s (>= 0), 0 = no rate limit */
    unsigned alloc_method;            /* MSV_ALLOC_OPTIMAL (default), MSV_ALLOC_CLIP or
                                       * MSV_ALLOC_SCALE (alloc.h) */
    unsigned alloc_max_iter;          /* allocation iterations per level, 0 = MSV_ALLOC_LEVEL_ITER */
    unsigned alloc_step_iter;         /* allocation iterations per step, over all its levels
                                       * (default MSV_CTRL_STEP_ITER_DEFAULT; 0: no bound
                                       * but alloc_max_iter per level; at most 255; with
                                       * axis priorities too): a capped allocation
                                       * (feasible, never worse than clipping) goes on from
                                       * its warm start at the next sample; without
                                       * priorities a budgeted step runs no non-negative
                                       * least squares at a degenerate vertex, with them
                                       * each such test is one of its iterations
                                       * (docs/allocation.md, "A step budget") */

    /* ---- real sensors; the defaults keep the letter's behaviour ---- */
    msv_real pitch_limit;             /* rad, 0 < . <= pi/2: MSV_E_PITCH beyond it (default 80 deg) */
    unsigned observer_order;          /* residual filter: 1 (the letter's, default) or 2 (ndob.h) */
    msv_real pose_filter_gain[6];     /* complementary filter crossover K_c per axis, 1/s
                                       * (>= 0; 0 = off: the measured pose is used, default;
                                       * on, K_c dt within the MSV_CTRL_POLE_DT_* range) */
    msv_real velocity_filter_bandwidth[6]; /* first-order low-pass of nu per axis, 1/s
                                            * (>= 0; 0 = off, default; on, as K_c) */

    /* ---- the thrusters as the controller knows them (docs/thrusters.md) ---- */
    msv_real thrust_time_constant[MSV_MAX_THRUSTERS]; /* first-order lag per thruster, s
                                            * (>= 0; 0 = none, the default: the step is
                                            * bit for bit the lag-free one; > 0: at most
                                            * MSV_CTRL_LAG_TC_MAX and dt / tc >=
                                            * MSV_CTRL_POLE_DT_MIN) */
    msv_real thrust_lag_gain;         /* the largest gain G of the lag compensation (>= 1;
                                       * default MSV_CTRL_LAG_GAIN_DEFAULT; 1 = the lag is
                                       * only predicted, not compensated) */

    /* ---- flight: the safe output and the health flags (above) ---- */
    unsigned safe_mode;               /* msv_safe_mode (default MSV_SAFE_ZERO) */
    msv_real safe_hold_time;          /* s, MSV_SAFE_HOLD: how long the last thrust is held
                                       * (0 < . <= MSV_CTRL_SAFE_HOLD_MAX; default 1 s) */
    msv_real health_position_error;   /* m, MSV_HEALTH_TRACKING beyond it (0 = off, default) */
    msv_real health_attitude_error;   /* rad, MSV_HEALTH_TRACKING beyond it (0 = off, default) */
    msv_real health_saturation_time;  /* s, MSV_HEALTH_SATURATED beyond it (0 = off, default) */

    unsigned abi;                     /* MSV_CTRL_ABI and MSV_CTRL_ABI_VERSION (below) of the */
    unsigned abi_version;             /* caller's build, written by msv_ctrl_config_default:
                                       * init refuses others (MSV_E_ABI) */
} msv_ctrl_config;

/* the gains of the law that only one kind reads */
typedef union msv_ctrl_law {
    struct {
        msv_real k_i, integral_limit;       /* I-MPC: K_I, |integral| clamp per axis */
    } impc;
    struct {
        msv_real c_s, k_s, boundary_layer;  /* DOB-SMC: slope, switching gain, layer */
    } smc;
} msv_ctrl_law;

typedef struct msv_ctrl {
    /* (the fields a step reads first, the allocator last: the step reaches them with
     * immediate offsets) */
    unsigned char kind;              /* msv_ctrl_kind */
    unsigned char initialised;
    unsigned char reprime;           /* 1: the next good sample re-primes observer and filters
                                      * (after init, reset, a failed or a skipped sample) */
    unsigned char pose_on, vel_on;   /* bit j: that pre-filter is on for axis j */
    unsigned char alloc_step_iter;   /* msv_ctrl_config.alloc_step_iter */
    unsigned char lag_on;            /* bit i: thruster i has a lag (thrust_time_constant > 0);
                                      * 0: none, the lag-free step (in the padding: no bytes) */
    unsigned char safe_mode;         /* msv_ctrl_config.safe_mode (in the padding) */
    unsigned last_axis_limited;      /* axis_limited of the previous step (I-MPC's
                                      * conditional integration) */
    msv_alloc_warm alloc_warm;       /* the allocator's working set at the previous step
                                      * (its warm start, msv_alloc_run_warm) */
    unsigned long steps;
    msv_real cos_pitch_limit;        /* cos(pitch_limit) */
    msv_real k0, k1;                 /* MPC gains (DOB-MPC, I-MPC); the sample time dt is
                                      * ndob.h */
    msv_ctrl_law law;                /* .impc (I-MPC) or .smc (DOB-SMC): by kind */
    msv_ndob ndob;                   /* the observer (DOB kinds); for every kind its h is dt and
                                      * its nu_prev the velocity the law used at the last
                                      * accepted sample (the velocity pre-filter's state) */
    msv_real M[21];                  /* nominal M = M_RB + M_A, symmetric: its upper triangle
                                      * row by row (M00 M01 .. M05 M11 .. M15 .. M55) */
    msv_hydro hydro;                 /* damping and restoring of the nominal vehicle */
    msv_real thrust_prev[MSV_MAX_THRUSTERS]; /* thrust of the last sample (rate limits, the
                                      * warm start); with a lag (lag_on) the lag model's
                                      * state: the thrust it predicts at this sample */
    msv_real integral[6];            /* I-MPC: integral of eta - eta_r */

    /* ---- real sensors ---- */
    msv_real pose_alpha[6];          /* 1 - exp(-K_c h): weight of the measured pose */
    msv_real vel_phi[6];             /* exp(-bandwidth h) of the velocity low-pass */
    msv_real pose_off[6];            /* the pose filter's state relative to the measurement:
                                      * eta_f - eta at the last accepted sample (kept while
                                      * the pose filter is on; small wherever the vehicle is,
                                      * so float keeps its digits 10 km from the origin) */
    msv_real eta_prev[6];            /* the measured pose of that sample */

    /* ---- the thrusters' lag (lag_on; docs/thrusters.md): 25 reals, 100 B in float ---- */
    msv_real lag_mean[MSV_MAX_THRUSTERS]; /* the mean thrust over the last sample the lag model
                                      * predicts (the observer's B T; report_applied) */
    msv_real lag_a[MSV_MAX_THRUSTERS];    /* 1 - exp(-dt / tc): the end thrust's share of the
                                      * step c - T_hat over one sample (1 without a lag) */
    msv_real lag_b[MSV_MAX_THRUSTERS];    /* 1 - (tc / dt) (1 - exp(-dt / tc)): the mean's share */
    msv_real lag_gain;               /* thrust_lag_gain */

    /* ---- the safe output and the health flags ---- */
    unsigned safe_hold_steps;        /* safe_hold_time / dt, rounded (MSV_SAFE_HOLD) */
    unsigned safe_count;             /* consecutive samples of the safe output */
    unsigned health_sat_steps;       /* health_saturation_time / dt, rounded (0: off) */
    unsigned sat_count;              /* consecutive steps with a thruster at a limit */
    msv_real health_pos2;            /* health_position_error squared (0: off) */
    msv_real health_att;             /* health_attitude_error (0: off) */

    unsigned abi;                    /* MSV_CTRL_ABI of the library, written by init: a step
                                      * refuses an object without it (MSV_E_CORRUPT) */
    msv_alloc alloc;                 /* B, B^+, limits, faults (alloc.h) */
} msv_ctrl;

/* The layout a translation unit sees, compared by msv_ctrl_config_default and init with the
 * library's own: the sizes of msv_ctrl_config (low 16 bits) and msv_ctrl (high 16 bits),
 * which carry MSV_MAX_THRUSTERS and the precision (an unsigned of 32 bits: both sizes are
 * below 64 KiB), and the version (major, minor). A caller
 * built with another MSV_MAX_THRUSTERS, msv_real or version gets MSV_E_ABI, nothing
 * written. */
#define MSV_CTRL_ABI ((unsigned)sizeof(msv_ctrl_config) | ((unsigned)sizeof(msv_ctrl) << 16))
#define MSV_CTRL_ABI_VERSION ((unsigned)MSV_VERSION_MAJOR * 256u + (unsigned)MSV_VERSION_MINOR)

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
    unsigned axis_limited;              /* bit j: the allocation fell short on axis j
                                         * (body frame): |tau_achieved_j - tau_cmd_j|
                                         * beyond the rounding of that axis, the bound
                                         * MSV_ALLOC_SHORT_ULPS of alloc.h */
    unsigned alloc_iterations;          /* active-set iterations of the allocation (0: none) */
    unsigned alloc_capped;              /* 1: an iteration budget ended the allocation early
                                         * (alloc_step_iter or alloc_max_iter; the thrust is
                                         * feasible and no worse than clipping) */
    msv_status status;                  /* same as the return value */

    /* ---- real sensors ---- */
    msv_real eta_used[6];               /* pose the law used: measured or pre-filtered */
    msv_real nu_used[6];                /* velocity the law used: measured or pre-filtered */
    msv_real pose_offset[6];            /* the pose pre-filter's correction eta_f - eta, before
                                         * eta_used = eta + it is rounded (its state; 0 where
                                         * the filter is off or re-primes) */

    /* ---- flight ---- */
    unsigned health;                    /* MSV_HEALTH_* flags of this step (MSV_OK only) */
    unsigned safe;                      /* MSV_SAFE_OUT_NONE: the step's own thrust; else the
                                         * safe output in thrust (MSV_SAFE_OUT_ZERO, _HOLD,
                                         * _RAMP) */
} msv_ctrl_output;

/** Fills cfg with the letter's settings (DOB-MPC, dt 0.05, Tp 2, Lambda 70,
 *  K_I 50, c_s 5, K_s 0.5, sign()), thrust and wrench weights 1, no axis priorities,
 *  no rate limits, the step budget MSV_CTRL_STEP_ITER_DEFAULT (with or without axis
 *  priorities); pitch_limit 80 deg, observer order 1, pre-filters off; no
 *  thruster lag, thrust_lag_gain MSV_CTRL_LAG_GAIN_DEFAULT; the safe output MSV_SAFE_ZERO
 *  (safe_hold_time 1 s for MSV_SAFE_HOLD), the health flags off; abi and abi_version the
 *  caller's (MSV_CTRL_ABI, MSV_CTRL_ABI_VERSION); the vehicle is zeroed and must be set.
 *
 *  msv_ctrl_config_default(cfg) is a macro: it passes the caller's MSV_CTRL_ABI and
 *  MSV_CTRL_ABI_VERSION to msv_ctrl_config_default_abi, which returns MSV_E_ABI and writes
 *  nothing when they are not the library's (a caller built with another MSV_MAX_THRUSTERS
 *  would otherwise be written past its struct). Bindings call msv_ctrl_config_default_abi
 *  with their own view of the sizes.
 *
 *  Pre-filters (opt-in, per axis, h = dt):
 *   pose (complementary): eta_p = eta_f_{k-1} + h J(eta_f_{k-1}) nu_k (the
 *     measured nu), eta_f_k = eta_k + (1 - alpha) (eta_p - eta_k), alpha =
 *     1 - exp(-K_c h), angle differences wrapped to (-pi, pi] (eta_f stays
 *     within pi of the measurement). Position noise passes the first-order
 *     section with pole 1 - alpha; consistent eta and nu pass without lag. The
 *     state is o = eta_f - eta: eta_p - eta_k = o_{k-1} + (eta_{k-1} - eta_k) +
 *     h J nu_k, all small (the measurements' difference is exact in floating point
 *     while they are within a factor 2), so the recursion does not round at the
 *     scale of the position: the same in float 10 km from the origin as at it.
 *   velocity (low-pass): nu_f_k = nu_k + phi (nu_f_{k-1} - nu_k), phi =
 *     exp(-bandwidth h). Observer, law and integral all use eta_f and nu_f. */
msv_status msv_ctrl_config_default_abi(msv_ctrl_config *cfg, unsigned abi,
                                       unsigned abi_version);
#define msv_ctrl_config_default(cfg)                                                           \
    msv_ctrl_config_default_abi((cfg), MSV_CTRL_ABI, MSV_CTRL_ABI_VERSION)

/* I-MPC's conditional integration (anti-windup), per axis: the integral I (NED position
 * and Euler angles) enters the wrench as -K_I J(eta)' I. With L the axes the previous
 * accepted step's allocation fell short on (its axis_limited) and P the 6 x 6 diagonal
 * with P_jj = 0 on L and 1 elsewhere, a step adds
 *
 *   dI = J(eta)'^-1 P J(eta)' e h    (e = eta - eta_r, wrapped; h = dt)
 *
 * before the clamp to +-integral_limit: the integral's wrench gains nothing on the body
 * axes that were not delivered and integrates in full on the others. With L empty dI is
 * e h exactly (no product is formed); with L every axis the integral is held. The letter's
 * whole-vector rule (hold while any thruster saturates) is the case L = all axes. */

/** Validates everything in cfg (the ranges above, the vehicle's of model.h, the
 *  allocator's of alloc.h) and precomputes gains, M, B and B^+; the derived gains (k0, k1,
 *  the observer's, pre-filters' and lag model's poles) are checked finite and in range
 *  before anything is written. On any error nothing is written to *c. The vehicle is not kept: B, M (its upper triangle: M is symmetric,
 *  msv_vehicle_check) and the damping and restoring data are (msv_ctrl.alloc, .M,
 *  .hydro). */
msv_status msv_ctrl_init(msv_ctrl *c, const msv_ctrl_config *cfg);

/** Clears observer, integral and counters; keeps the configuration. */
msv_status msv_ctrl_reset(msv_ctrl *c);

/** One control step. On error: the safe output, status set, state untouched except
 *  the re-prime flag and the safe output's thrust (see the top of this file).
 *  MSV_E_PITCH beyond pitch_limit; MSV_E_POSITION and MSV_E_ANGLE for an input beyond
 *  MSV_CTRL_POSITION_MAX or MSV_CTRL_ANGLE_MAX (after the finiteness check); MSV_E_CORRUPT,
 *  zero thrust and nothing else read or written, when the object's invariants do not hold
 *  (its MSV_CTRL_ABI stamp, kind, thruster count, masks and counts in range: a corrupted
 *  object is refused before an index from it is used).
 *
 *  Health (MSV_OK steps): MSV_HEALTH_TRACKING when the error of the pose the law used is
 *  beyond health_position_error (2-norm of x y z) or health_attitude_error (the largest
 *  wrapped angle error); MSV_HEALTH_SATURATED when the last steps, for longer than
 *  health_saturation_time, all had a thruster at a limit (sat_mask != 0). A failed step
 *  leaves the saturation count as it was.
 *
 *  Thruster lag (thrust_time_constant tc_i > 0; docs/thrusters.md): the allocation runs on
 *  the commanded wrench as without a lag and gives the wanted thrust T_w (its rate limits
 *  count from T_hat, the thrust the lag model predicts at this sample); the thrust returned
 *  is the command c = T_hat + G (T_w - T_hat), G = min(thrust_lag_gain, 1 / a), a = 1 -
 *  exp(-dt / tc), clipped to the thrust limits (a clipped command sets its sat_mask bit).
 *  The model then predicts, as msv_plant_set_thrusters' lag does over dt, the thrust at the
 *  next sample, T_hat + a (c - T_hat), and the mean over the sample, T_hat + b (c - T_hat),
 *  b = 1 - (tc / dt) a, which enters the observer's n - B T. tau_achieved is B T_w. After a
 *  failed or skipped sample T_hat starts from (1 - a) T_hat (MSV_SAFE_ZERO: one sample of
 *  zero thrust), or from the lag model's answer to the safe output's command (HOLD, RAMP). */
msv_status msv_ctrl_step(msv_ctrl *c, const msv_ctrl_input *in, msv_ctrl_output *out);

/** A sample was not delivered (no step this period): marks the observer and the
 *  pre-filters for re-prime, as a failed step does. Apply the safe output (zero
 *  thrust) or whatever the actuators do; it is never used by the observer. */
msv_status msv_ctrl_skip(msv_ctrl *c);

/** The safe output of a sample the controller does not compute (safe_mode), in thrust
 *  (n_thrusters values; *safe, when not NULL, MSV_SAFE_OUT_*), counted as applied: the same
 *  as msv_ctrl_skip plus the thrust. A firmware that misses a sample calls this instead of
 *  msv_ctrl_skip to get what to apply. */
msv_status msv_ctrl_safe_output(msv_ctrl *c, msv_real *thrust, unsigned *safe);

/**
 * Marks failed thrusters (bit i). lost_dof may be NULL. The wrench directions
 * lost are then msv_alloc_lost_dirs(&c->alloc, ...) (6 - c->alloc.rank of them) and
 * the axes they involve c->alloc.lost_axis_mask. Rewrites the allocator's
 * pseudo-inverse: never call it concurrently with msv_ctrl_step. MSV_E_DIM (nothing
 * written) for a bit beyond the thruster count.
 *
 * Every thruster failed is an error, MSV_E_NO_THRUST, and the mask is applied all the same
 * (msv_alloc_set_faults: those thrusters are gone, *lost_dof = 6): every msv_ctrl_step from
 * then on returns MSV_E_NO_THRUST with the safe output (zero thrust; the re-prime flag set,
 * as for any failed step; an input the step refuses first, non-finite or beyond the pitch
 * limit, reports its own status) until a mask with a healthy thruster is set, which returns
 * MSV_OK; the next step then re-primes. It is the one error of this file that changes the
 * object.
 */
msv_status msv_ctrl_set_faults(msv_ctrl *c, unsigned fault_mask, unsigned *lost_dof);

/**
 * Tells the observer the thrust really applied during the last step, when it
 * differs from what step() returned (e.g. an actuator driver clipped it): the
 * observer's n - B T becomes n - B thrust (by adding B (T - thrust), exactly nothing
 * for the thrust step() returned), and the rate limits count from thrust.
 * With a thruster lag (thrust_time_constant > 0) T is the mean thrust over the step that
 * the lag model predicted, and thrust the measured mean: the observer's term becomes
 * n - B thrust in the same way, and the lag model's state (the thrust it predicts at the
 * next sample) moves by the measured error, thrust - T (exact for an error that is steady
 * over the step; nothing for thrust = T). Thrusters without a lag as above.
 * MSV_E_NONFINITE (nothing written) for a non-finite thrust or a result beyond the
 * largest value; MSV_E_THRUST (nothing written) with thrust limits on for a thrust beyond a
 * thruster's limits by more than MSV_CTRL_REPORT_MARGIN.
 */
msv_status msv_ctrl_report_applied(msv_ctrl *c, const msv_real *thrust);

#ifdef __cplusplus
}
#endif

#endif /* MSVCTL_CTRL_H */
