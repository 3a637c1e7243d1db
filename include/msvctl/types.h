/*
 * msvctl -- basic types, sizes and status codes.
 *
 * Precision is chosen at compile time: define MSV_USE_FLOAT for single
 * precision (firmware on an FPU-only-float Cortex-M), otherwise double.
 * The CMake package exports the definition with the target, so consumers of
 * find_package(msvctl) get the same msv_real as the library.
 */
#ifndef MSVCTL_TYPES_H
#define MSVCTL_TYPES_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

#ifdef MSV_USE_FLOAT
typedef float msv_real;
#else
typedef double msv_real;
#endif

/*
 * Matrix arguments are fixed-size arrays (row-major, msv_real A[6][6]). They
 * are never written unless documented as outputs; they carry no const only
 * because C99 does not convert msv_real (*)[6] to const msv_real (*)[6]
 * implicitly (callers would need casts).
 */

/** Degrees of freedom: eta = [x y z phi theta psi], nu = [u v w p q r]. */
#define MSV_NDOF 6

/** Largest thruster count a controller can hold (static arrays). */
#ifndef MSV_MAX_THRUSTERS
#define MSV_MAX_THRUSTERS 8
#endif

#define MSV_VERSION_MAJOR 0
#define MSV_VERSION_MINOR 1
#define MSV_VERSION_PATCH 0

/** Status of every call. 0 is success; every error has its own code. */
typedef enum msv_status {
    MSV_OK = 0,
    MSV_E_NULL = 1,        /* a required pointer argument is NULL */
    MSV_E_NONFINITE = 2,   /* NaN or Inf in an input or parameter */
    MSV_E_DIM = 3,         /* thruster count out of range (0 or > MSV_MAX_THRUSTERS) */
    MSV_E_NOT_SPD = 4,     /* mass matrix not symmetric positive definite */
    MSV_E_RANK = 5,        /* thruster matrix not of full row rank */
    MSV_E_DT = 6,          /* sample time <= 0; a controller's outside MSV_CTRL_DT_MIN ..
                            * MSV_CTRL_DT_MAX (ctrl.h) */
    MSV_E_HORIZON = 7,     /* prediction horizon Tp <= 0; a controller's beyond MSV_CTRL_TP_MAX
                            * or its gains out of range (Tp <= 1.25 dt, ctrl.h) */
    MSV_E_BANDWIDTH = 8,   /* observer bandwidth <= 0; a controller's with bandwidth dt outside
                            * MSV_CTRL_POLE_DT_MIN .. MSV_CTRL_POLE_DT_MAX (ctrl.h) */
    MSV_E_PARAM = 9,       /* another parameter out of range (see docs of the field; the
                            * ranges of ctrl.h and model.h) */
    MSV_E_KIND = 10,       /* unknown controller kind */
    MSV_E_GIMBAL = 11,     /* |cos(theta)| below the gimbal threshold: J undefined */
    MSV_E_NOT_INIT = 12,   /* object used before a successful init */
    MSV_E_LIMITS = 13,     /* thrust limits invalid (min > max, or min > 0 or max < 0) */
    MSV_E_DIRECTION = 14,  /* thruster direction of (near) zero length */
    MSV_E_PITCH = 15,      /* |pitch| beyond the controller's pitch_limit (msv_ctrl_config) */
    MSV_E_NAV = 16,        /* the navigator's estimate is not valid (nav.h: no position yet,
                            * the AHRS stale, or the position std beyond invalid_std) */
    MSV_E_NO_THRUST = 17,  /* no healthy thruster: every one is marked failed (set_faults
                            * applied the mask; each step until a thruster is back gives the
                            * safe output, zero thrust, with this status) */
    MSV_E_POSITION = 18,   /* a position of the input (eta or eta_r, x y z) beyond
                            * MSV_CTRL_POSITION_MAX (ctrl.h): the safe output */
    MSV_E_ANGLE = 19,      /* an angle of the input (eta or eta_r, phi theta psi) beyond
                            * MSV_CTRL_ANGLE_MAX (ctrl.h): the safe output */
    MSV_E_THRUST = 20,     /* a reported applied thrust beyond the thruster's limits by more
                            * than MSV_CTRL_REPORT_MARGIN (ctrl.h: msv_ctrl_report_applied) */
    MSV_E_ABI = 21,        /* the caller was compiled against another layout of the object
                            * or configuration (thruster count, precision, version:
                            * MSV_CTRL_ABI, ctrl.h) */
    MSV_E_CORRUPT = 22,    /* the object's invariants do not hold (a corrupted object): the
                            * step refuses it before reading it (ctrl.h) */
    MSV_STATUS_COUNT = 23
} msv_status;

/** Human-readable text of a status; never NULL (unknown codes give a fixed text). */
const char *msv_status_str(msv_status status);

/** Library version as "MAJOR.MINOR.PATCH"; never NULL. */
const char *msv_version(void);

/** 1 when the library was compiled with msv_real = float, else 0. */
int msv_real_is_float(void);

#ifdef __cplusplus
}
#endif

#endif /* MSVCTL_TYPES_H */
