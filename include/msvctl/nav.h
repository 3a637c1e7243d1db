/*
 * msvctl -- onboard navigator (issue 21): attitude pass-through and a per-axis linear
 * Kalman filter on NED position and velocity with delayed-measurement replay.
 *
 * Usage: msv_nav_config_default(&cfg); override fields; msv_nav_init(&nav, &cfg); then
 * msv_nav_step(&nav, &meas, &out) at every control sample (cfg.dt apart). The object is
 * caller-owned, fixed-size and holds no pointers (copying it copies the navigator).
 *
 * The filter (docs/navigation.md gives every equation):
 *   - attitude and body rates from the AHRS pass through (last valid sample held, its
 *     age counted, stale beyond ahrs_timeout);
 *   - x and y: state (position, NED velocity); z: (position, velocity, depth-sensor bias),
 *     the bias held at 0 with zero variance when depth_bias_std = 0. Process model: white
 *     acceleration of PSD accel_psd, exactly discretised over dt, plus the optional known
 *     NED acceleration input (m->accel, the mean acceleration over the interval that ends
 *     at this sample);
 *   - measurements: acoustic fix (per given component, std fix_std[i] + fix_range_std
 *     range), DVL body velocity rotated to NED by the attitude held at its sample
 *     (isotropic std dvl_std + dvl_speed_std |v|), depth = z + bias (std depth_std);
 *   - each measurement of age a is fused at history sample n = floor(a / dt + 1/2) samples
 *     back and the filter is replayed from there (n <= MSV_NAV_HISTORY - 1, else too old);
 *   - fixes and DVL samples are gated per axis (nu^2 / S <= gate^2, all components must
 *     pass); after gate_reset consecutive rejections the next sample is accepted with the
 *     position (fix) or velocity (DVL) covariance reset to the measurement's;
 *   - bit-for-bit repeats of a sensor's last received sample are stale (not fused, counted).
 *
 * Errors: msv_nav_step returns an error only for NULL pointers (MSV_E_NULL), an object not
 * initialised (MSV_E_NOT_INIT) or a corrupted state (MSV_E_NONFINITE: a non-finite value in
 * the state; MSV_E_NOT_SPD: a variance <= 0; MSV_E_PARAM: an axis mask beyond 7); then
 * the object is unchanged and out (when not NULL) holds zeros with mode
 * MSV_NAV_MODE_INVALID and health MSV_NAV_H_NO_INIT. A bad measurement (non-finite or
 * out of range value, negative or non-finite age) is that sensor's rejection only:
 * counted, never fused, the step returns MSV_OK.
 */
#ifndef MSVCTL_NAV_H
#define MSVCTL_NAV_H

#include "msvctl/types.h"

#ifdef __cplusplus
extern "C" {
#endif

/* dt, s: MSV_E_DT outside [MSV_NAV_DT_MIN, MSV_NAV_DT_MAX], the controller's range
 * (ctrl.h, MSV_CTRL_DT_MIN and _MAX: the navigator runs at the control sample; beyond it its
 * 1 / dt and the process noise's dt^3 lose float's digits, or dt is ms given for s) */
#define MSV_NAV_DT_MIN 1e-4
#define MSV_NAV_DT_MAX 1.0

/* samples of history: fixes up to 31 dt old (1.55 s at 20 Hz) */
#define MSV_NAV_HISTORY 32u

/* health word bits (msv_nav_out.health) */
#define MSV_NAV_H_FIX_STALE 0x01u    /* no fix fused for longer than fix_timeout */
#define MSV_NAV_H_DVL_STALE 0x02u    /* no DVL sample fused for longer than dvl_timeout */
#define MSV_NAV_H_DEPTH_STALE 0x04u  /* no depth fused for longer than depth_timeout */
#define MSV_NAV_H_AHRS_STALE 0x08u   /* no fresh AHRS sample for longer than ahrs_timeout */
#define MSV_NAV_H_FIX_REJECTED 0x10u /* this sample's fix failed the gate */
#define MSV_NAV_H_FIX_FROZEN 0x20u   /* this sample's fix repeated the last one bit for bit */
#define MSV_NAV_H_DVL_FROZEN 0x40u   /* this sample's DVL repeated the last one bit for bit */
#define MSV_NAV_H_TOO_OLD 0x80u      /* a measurement older than the history, dropped */
#define MSV_NAV_H_NO_INIT 0x100u     /* no position yet (x, y and z not all initialised) */
/* added (docs/navigation.md) */
#define MSV_NAV_H_FIX_RESET 0x200u     /* this sample's fix was a forced accept (reset) */
#define MSV_NAV_H_DVL_REJECTED 0x400u  /* this sample's DVL failed the gate or had no attitude */
#define MSV_NAV_H_DVL_RESET 0x800u     /* this sample's DVL was a forced accept (reset) */
#define MSV_NAV_H_INPUT 0x1000u        /* a measurement input error this sample (non-finite,
                                        * out of range, bad age): not fused, counted */
#define MSV_NAV_H_DEPTH_FROZEN 0x2000u /* this sample's depth repeated the last bit for bit */
#define MSV_NAV_H_AHRS_FROZEN 0x4000u  /* this sample's AHRS repeated the last bit for bit */

/* The std reported (pos_std, vel_std) for an axis not initialised yet, m or m/s. */
#define MSV_NAV_STD_NONE 1.0e6

/* Input ranges: a value beyond them is an input error of its sensor (keeps every product
 * of the filter finite in float): |fix|, fix_range <= MSV_NAV_MAX_POS (m); |dvl| <=
 * MSV_NAV_MAX_VEL (m/s); |depth| <= MSV_NAV_MAX_POS; |accel| <= MSV_NAV_MAX_ACC (m/s^2);
 * |att| <= MSV_NAV_MAX_ANGLE (rad), |rates| <= MSV_NAV_MAX_RATE (rad/s); ages <=
 * MSV_NAV_MAX_AGE (s; older than the history is too old anyway). */
#define MSV_NAV_MAX_POS 1.0e7
#define MSV_NAV_MAX_VEL 100.0
#define MSV_NAV_MAX_ACC 100.0
#define MSV_NAV_MAX_ANGLE 1000.0
#define MSV_NAV_MAX_RATE 100.0
#define MSV_NAV_MAX_AGE 1.0e6

typedef enum msv_nav_mode {
    MSV_NAV_MODE_OK = 0,
    MSV_NAV_MODE_DEGRADED = 1,
    MSV_NAV_MODE_INVALID = 2
} msv_nav_mode;

typedef struct msv_nav_config {
    msv_real dt;              /* control sample, s (MSV_NAV_DT_MIN .. MSV_NAV_DT_MAX) */
    msv_real accel_psd;       /* white acceleration noise PSD, m^2/s^3 (> 0) */
    msv_real bias_walk_psd;   /* depth bias random walk PSD, m^2/s (>= 0) */
    msv_real fix_std[3];      /* acoustic fix std x y z at zero range, m (> 0) */
    msv_real fix_range_std;   /* extra std per metre of slant range (>= 0; 0.002 = 0.2 %) */
    msv_real dvl_std;         /* DVL velocity std, m/s (> 0), isotropic */
    msv_real dvl_speed_std;   /* extra std per m/s of speed (>= 0) */
    msv_real depth_std;       /* depth sensor std, m (> 0) */
    msv_real depth_bias_std;  /* prior std of the depth bias, m (>= 0; 0: no bias state) */
    msv_real init_pos_std;    /* position std taken at the first fix (>= 0; 0, the
                               * default: the fix's) */
    msv_real init_vel_std;    /* m/s (> 0) */
    msv_real gate;            /* innovation gate, sigmas (> 0) */
    unsigned gate_reset;      /* consecutive rejected fixes before a forced accept (>= 1);
                               * the same count applies to DVL samples */
    msv_real fix_timeout, dvl_timeout, depth_timeout, ahrs_timeout;  /* s (> 0) */
    msv_real degraded_std;    /* m (> 0): horizontal std above it: DEGRADED */
    msv_real invalid_std;     /* m (> degraded_std): INVALID */
    msv_real degraded_vel_std; /* m/s (> 0): horizontal velocity std above it: DEGRADED
                               * (the DVL lost: a velocity known from the fixes alone is
                               * not one to track on) */
} msv_nav_config;

typedef struct msv_nav_meas {  /* one control sample's measurements; age = now - validity */
    unsigned char fix_valid;   /* bit 0 x, bit 1 y, bit 2 z: which fix components are given */
    unsigned char dvl_valid, depth_valid, ahrs_valid, accel_valid;  /* nonzero: given */
    msv_real fix[3], fix_age, fix_range;   /* NED m; s; slant range m (noise model; 0 ok) */
    msv_real dvl[3], dvl_age;              /* body u v w, m/s; s */
    msv_real depth, depth_age;             /* m (down +); s */
    msv_real att[3], rates[3], ahrs_age;   /* phi theta psi rad; p q r rad/s; s */
    msv_real accel[3];                     /* NED acceleration input, m/s^2 (aiding): the
                                            * mean over the interval ending at this sample */
} msv_nav_meas;

typedef struct msv_nav_out {
    msv_real eta[6], nu[6];   /* the estimate at this sample: NED pose, body velocity */
    msv_real pos_std[3];      /* 1 sigma, m (MSV_NAV_STD_NONE: axis not initialised) */
    msv_real vel_std[3];      /* 1 sigma, NED, m/s */
    msv_real depth_bias;      /* estimated bias, m (depth = z + bias) */
    unsigned health;          /* MSV_NAV_H_* bits */
    unsigned mode;            /* msv_nav_mode */
} msv_nav_out;

/* One history sample (internal; docs/navigation.md, "History and replay"). The prior
 * (predicted) state and covariance at the sample, and what was fused there. State order
 * x = [px vx py vy pz vz bz]; covariance P = [x: pp pv vv, y: pp pv vv,
 * z: pp pv vv pb vb bb]. */
typedef struct msv_nav_slot {
    msv_real x[7];            /* prior state */
    msv_real P[12];           /* prior covariance, packed per axis */
    msv_real acc[3];          /* acceleration input of the interval ending here */
    msv_real sc[6];           /* sin, cos of phi, theta, psi held at this sample (delayed
                               * DVL samples are rotated with them) */
    msv_real fix[3], fix_var[3];  /* fix record: position (or reset value) and variance */
    msv_real dvl[3], dvl_var;     /* DVL record: NED velocity and its variance */
    msv_real depth, depth_var;    /* depth record */
    unsigned flags;           /* which records the sample holds (nav.c, SL_*) */
} msv_nav_slot;

typedef struct msv_nav {
    msv_nav_config cfg;
    /* constants of the discretisation (init) */
    msv_real q_pp, q_pv, q_vv, q_bb; /* Q: accel_psd dt^3/3, dt^2/2, dt; bias_walk_psd dt */
    msv_real dt2h;                   /* dt^2 / 2 */
    msv_real inv_dt;                 /* 1 / dt */
    msv_real gate2;                  /* gate^2 */
    msv_real bias_var;               /* depth_bias_std^2 */
    /* posterior at the current sample */
    msv_real x[7], P[12];
    unsigned long k;                 /* index of the next sample (steps since init/reset) */
    unsigned long init_k[3];         /* sample at which axis x, y, z was initialised */
    unsigned init_mask;              /* bit a: axis a initialised */
    msv_nav_slot hist[MSV_NAV_HISTORY];
    /* AHRS held */
    msv_real att[3], rates[3];
    msv_real ahrs_age;               /* age of the held sample, s */
    msv_real sc[6];                  /* sin, cos of the held phi, theta, psi */
    msv_real Rb[9];                  /* R(att) row-major, of the held attitude */
    /* time since the newest fused sample's validity, s */
    msv_real fix_since, dvl_since, depth_since;
    unsigned have;                   /* bits: fix, dvl, depth fused ever; ahrs held */
    /* last received sample per sensor (frozen-driver detection) */
    msv_real last_fix[3], last_dvl[3], last_depth, last_ahrs[6];
    unsigned last_fix_mask;
    unsigned seen;                   /* bits: fix, dvl, depth, ahrs received ever */
    unsigned fix_run, dvl_run;       /* consecutive gate rejections */
    /* counters */
    unsigned long fix_fused, fix_rejected, fix_stale, fix_too_old, dvl_fused, dvl_rejected,
                  dvl_stale, depth_fused;
    /* added counters (docs/navigation.md) */
    unsigned long fix_forced, dvl_forced, dvl_too_old, depth_rejected, depth_stale,
                  depth_too_old, ahrs_rejected, ahrs_stale, accel_rejected, replays,
                  replay_samples;
    unsigned magic;                  /* set by a successful init */
} msv_nav;

/** dt 0.05 and sensible defaults (docs/navigation.md, "Defaults"). */
msv_status msv_nav_config_default(msv_nav_config *cfg);

/** Validates every field (MSV_E_NONFINITE, MSV_E_DT, MSV_E_PARAM; nothing written on
 *  error), then starts with no position, counters 0. */
msv_status msv_nav_init(msv_nav *nav, const msv_nav_config *cfg);

/** Back to no position, history cleared, AHRS forgotten, counters 0 (config kept). */
msv_status msv_nav_reset(msv_nav *nav);

/** One control sample: predicts to it, fuses m (replaying when delayed), writes out. */
msv_status msv_nav_step(msv_nav *nav, const msv_nav_meas *m, msv_nav_out *out);

#ifdef __cplusplus
}
#endif

#endif /* MSVCTL_NAV_H */
