/* msvctl -- private helpers shared by the c_src modules (not installed). */
#ifndef MSVCTL_INTERNAL_H
#define MSVCTL_INTERNAL_H

#include <float.h>
#include <limits.h>
#include <math.h>

#include "msvctl/types.h"

/* -ffast-math (and -ffinite-math-only, -Ofast) let the compiler assume that no value is
 * NaN or Inf: every isfinite() check of the library would be deleted and a NaN input would
 * reach the thrusters. Build the library without them (README, "Same numbers on host and
 * target"); the CMake target adds -ffp-contract=off for the same reason of exactness. */
#if (defined(__FINITE_MATH_ONLY__) && __FINITE_MATH_ONLY__) || defined(__FAST_MATH__)
#error "msvctl must not be compiled with -ffast-math / -ffinite-math-only / -Ofast: its NaN and Inf checks would be removed"
#endif

/* thruster sets are bit masks in an unsigned int */
#if MSV_MAX_THRUSTERS < 1 || MSV_MAX_THRUSTERS > 32 || \
    (MSV_MAX_THRUSTERS > 16 && UINT_MAX <= 0xFFFFu)
#error "MSV_MAX_THRUSTERS must be 1..32 (1..16 where unsigned int has 16 bits)"
#endif

#define MSV_R(x) ((msv_real)(x))

#ifdef MSV_USE_FLOAT
#define MSV_SQRT sqrtf
#define MSV_SIN sinf
#define MSV_COS cosf
#define MSV_EXP expf
#define MSV_FABS fabsf
#define MSV_ATAN2 atan2f
#define MSV_EPS FLT_EPSILON
/* eigenvalue ratio of B W^-1 B' below which a direction counts as lost (sigma ratio ~3e-3) */
#define MSV_RANK_RTOL 1e-5f
#else
#define MSV_SQRT sqrt
#define MSV_SIN sin
#define MSV_COS cos
#define MSV_EXP exp
#define MSV_FABS fabs
#define MSV_ATAN2 atan2
#define MSV_EPS DBL_EPSILON
/* sigma ratio 1e-5 */
#define MSV_RANK_RTOL 1e-10
#endif

#define MSV_ISFINITE(x) (isfinite(x))

/* A matrix held in a const object, passed to a function that only reads it (the public API
 * takes msv_real A[6][6] without const, see types.h). */
#define MSV_UNCONST66(A) ((msv_real(*)[6])(A))

/* ---- linalg.c: fixed-size helpers, row-major, no allocation ----
 * Matrix inputs are flat pointers (&A[0][0]) so const data can be passed in C99.
 * B matrices have a row stride of MSV_MAX_THRUSTERS. */

int msv_all_finite(const msv_real *x, unsigned n);
void msv_zero(msv_real *x, unsigned n);
void msv_copy(msv_real *dst, const msv_real *src, unsigned n);
/* y = A x for a 6x6 matrix */
void msv_mat6_vec(const msv_real *A, const msv_real x[6], msv_real y[6]);
/* y = B T for a 6 x n effectiveness matrix */
void msv_matB_vec(const msv_real *B, unsigned n, const msv_real *T, msv_real y[6]);
/* Cholesky A = L L' of a symmetric 6x6; 0 on success, -1 when not positive definite */
int msv_chol6(const msv_real *A, msv_real L[6][6]);
/* solves L L' x = b */
void msv_chol6_solve(const msv_real *L, const msv_real b[6], msv_real x[6]);
/* eigen-decomposition A = V diag(w) V' of a symmetric 6x6 (cyclic Jacobi, bounded sweeps) */
void msv_sym6_eig(const msv_real *A, msv_real w[6], msv_real V[6][6]);
/* cross product c = a x b */
void msv_cross(const msv_real a[3], const msv_real b[3], msv_real c[3]);
/* wraps an angle to (-pi, pi] */
msv_real msv_wrap_pi(msv_real a);

#endif /* MSVCTL_INTERNAL_H */
