/* msvctl -- private helpers shared by the c_src modules (not installed). */
#ifndef MSVCTL_INTERNAL_H
#define MSVCTL_INTERNAL_H

#include <float.h>
#include <limits.h>
#include <math.h>

#include "msvctl/model.h"
#include "msvctl/ndob.h"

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
/* msv_copy of 6 values, unrolled (src and dst may overlap) */
void msv_copy6(msv_real dst[6], const msv_real src[6]);
/* y = A x for a 6x6 matrix */
void msv_mat6_vec(const msv_real *A, const msv_real x[6], msv_real y[6]);
/* A x, A y (and A z) in one pass (the outputs alias no input) */
void msv_mat6_vec2(const msv_real *A, const msv_real x[6], const msv_real y[6],
                   msv_real ax[6], msv_real ay[6]);
void msv_mat6_vec3(const msv_real *A, const msv_real x[6], const msv_real y[6],
                   const msv_real z[6], msv_real ax[6], msv_real ay[6], msv_real az[6]);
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
/* wraps an angle to (-pi, pi]: returns a itself when it is already there (no libm call) */
msv_real msv_wrap_pi(msv_real a);

/* ---- inner layers of a step, on checked data -------------------------------------------
 * The public functions (msv_model_*, msv_mpc_wrench, msv_ndob_*) check their arguments and
 * call these; msv_ctrl_step checks its input once and calls these directly. Arguments are
 * never NULL and finite (what they compute from finite data may still overflow: the step
 * checks its wrench and estimate before it commits). */

/* the trigonometry of one attitude: sin and cos of phi, theta, psi computed once, R_zyx,
 * and the entries of T(theta) that divide by cos(theta) (0 when gimbal is set) */
typedef struct msv_att {
    msv_real sph, cph, sth, cth;
    msv_real R[3][3];
    msv_real tth;                /* tan(theta) */
    msv_real t34, t35, t54, t55; /* s_ph t_th, c_ph t_th, s_ph / c_th, c_ph / c_th */
    int gimbal;                  /* |cos(theta)| < MSV_GIMBAL_COS_MIN: T, J_dot undefined */
} msv_att;

void msv_att_eval(const msv_real eta[6], msv_att *a);
/* y = J x, y = J' x (not at the gimbal pose) */
void msv_att_J_mul(const msv_att *a, const msv_real x[6], msv_real y[6]);
void msv_att_Jt_mul(const msv_att *a, const msv_real x[6], msv_real y[6]);
/* eta_dot = J nu and jdn = J_dot(eta, nu) nu (not at the gimbal pose) */
void msv_att_rates(const msv_att *a, const msv_real nu[6], msv_real eta_dot[6],
                   msv_real jdn[6]);
/* the damping and restoring data of a vehicle as the controller keeps them */
void msv_hydro_of(const msv_vehicle *veh, msv_hydro *h);
/* g(eta) from the attitude's trigonometry (as msv_model_restoring) */
void msv_restoring_att(const msv_hydro *h, const msv_att *att, msv_real g[6]);
/* n = C(nu) nu + D(nu) nu + g(eta), given Mnu = M nu */
void msv_residual_ab(const msv_hydro *h, const msv_att *att, const msv_real nu[6],
                     const msv_real Mnu[6], msv_real n[6]);
/* law (13), tau = M J^-1 (a_cmd - J_dot nu) + n - w_hat, in two parts around the product
 * with M: nud = J^-1 (a_cmd - jdn) (jdn = J_dot nu), then tau = v + n_k - w_hat (v = M nud) */
void msv_mpc_nud(const msv_att *att, const msv_real jdn[6], const msv_real a_cmd[6],
                 msv_real nud[6]);
void msv_mpc_tau(const msv_real v[6], const msv_real n_k[6], const msv_real w_hat[6],
                 msv_real tau[6]);
/* the observer's update (ndob.h) in two parts around the product with M: dnu =
 * (nu - nu_{k-1}) / h, then, from Mdnu = M dnu, the new first section and estimate with
 * `primed` in place of o->primed; msv_ndob_store then accepts the sample (primed = 1) */
void msv_ndob_dnu(const msv_ndob *o, const msv_real nu[6], msv_real dnu[6]);
void msv_ndob_filter(const msv_ndob *o, int primed, const msv_real Mdnu[6], msv_real stage[6],
                     msv_real w_hat[6]);
void msv_ndob_store(msv_ndob *o, const msv_real stage[6], const msv_real w_hat[6],
                    const msv_real nu[6], const msv_real n_k[6], const msv_real tau_applied[6]);

#endif /* MSVCTL_INTERNAL_H */
