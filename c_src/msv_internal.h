/* msvctl -- private helpers shared by the c_src modules (not installed). */
#ifndef MSVCTL_INTERNAL_H
#define MSVCTL_INTERNAL_H

#include <float.h>
#include <limits.h>
#include <math.h>

#include "msvctl/alloc.h"
#include "msvctl/model.h"
#include "msvctl/ndob.h"

/* -ffast-math (and -ffinite-math-only, -Ofast) let the compiler assume that no value is
 * NaN or Inf: every isfinite() check of the library would be deleted and a NaN input would
 * reach the thrusters. Build the library without them (docs/firmware.md, "Same numbers on
 * host and target"); the CMake target adds -ffp-contract=off for the same reason. */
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
/* adds column i of B (row stride MSV_MAX_THRUSTERS) times t to the six running sums
 * s0 .. s5 of B T: the one definition of msv_matB_vec's sums, which the allocator's
 * written-out products over a set of thrusters (alloc.c) share, each row in thruster order */
#define MSV_BT_ADD(B, i, t)                                                                \
    do {                                                                                   \
        s0 += (B)[(i)] * (t);                                                              \
        s1 += (B)[(unsigned)MSV_MAX_THRUSTERS + (i)] * (t);                                \
        s2 += (B)[2u * (unsigned)MSV_MAX_THRUSTERS + (i)] * (t);                           \
        s3 += (B)[3u * (unsigned)MSV_MAX_THRUSTERS + (i)] * (t);                           \
        s4 += (B)[4u * (unsigned)MSV_MAX_THRUSTERS + (i)] * (t);                           \
        s5 += (B)[5u * (unsigned)MSV_MAX_THRUSTERS + (i)] * (t);                           \
    } while (0)
/* Cholesky A = L L' of a symmetric 6x6; 0 on success, -1 when not positive definite */
int msv_chol6(const msv_real *A, msv_real L[6][6]);
/* solves L L' x = b */
void msv_chol6_solve(const msv_real *L, const msv_real b[6], msv_real x[6]);
/* eigen-decomposition A = V diag(w) V' of a symmetric 6x6 (cyclic Jacobi, bounded sweeps),
 * in place: A is overwritten */
void msv_sym6_eig(msv_real A[6][6], msv_real w[6], msv_real V[6][6]);
/* cross product c = a x b */
void msv_cross(const msv_real a[3], const msv_real b[3], msv_real c[3]);
/* a symmetric 6x6 held as its upper triangle, row by row (21 values: M00 M01 .. M05 M11 ..
 * M15 .. M55), packed from a full matrix; and P x, P y, P z in one pass (msv_sym6_vec3), each
 * row summed left to right as msv_mat6_vec sums the full matrix (the same results for a
 * symmetric matrix) */
#define MSV_SYM6 21
void msv_sym6_pack(const msv_real *A, msv_real P[MSV_SYM6]);
/* an angle outside (-pi, pi] wrapped into it (libm's exact argument reduction) */
msv_real msv_wrap_turns(msv_real a);
/* *s = sin(x), *c = cos(x): libm's in double builds; in float builds one argument reduction
 * and two polynomials for |x| <= 1024 (within 1.7 ulp of the exact values; libm beyond,
 * and for NaN and infinities) */
void msv_sincos(msv_real x, msv_real *s, msv_real *c);

/* ---- inner layers of a step, on checked data -------------------------------------------
 * The public functions (msv_model_*, msv_mpc_wrench, msv_ndob_*) check their arguments and
 * call these; msv_ctrl_step checks its input once and calls these directly. Arguments are
 * never NULL and finite (what they compute from finite data may still overflow: the step
 * checks its wrench and estimate before it commits). The short ones are static inline, so
 * that the step is one function for the compiler (no calls, vectors kept in registers)
 * while each formula keeps one definition. */

/* 6 zeros (straight stores: a loop becomes a call of memset) */
static inline void msv_zero6(msv_real x[6])
{
    x[0] = x[1] = x[2] = x[3] = x[4] = x[5] = MSV_R(0);
}

/* msv_copy of 6 values, unrolled (src and dst may overlap) */
static inline void msv_copy6(msv_real dst[6], const msv_real src[6])
{
    const msv_real a = src[0], b = src[1], c = src[2], d = src[3], e = src[4], f = src[5];
    dst[0] = a;
    dst[1] = b;
    dst[2] = c;
    dst[3] = d;
    dst[4] = e;
    dst[5] = f;
}

/* wraps an angle to (-pi, pi]: returns a itself when it is already there (no libm call) */
static inline msv_real msv_wrap_pi(msv_real a)
{
    const msv_real pi = MSV_R(3.14159265358979323846);
    if (a > -pi && a <= pi) {
        return a; /* the usual case, exact */
    }
    return msv_wrap_turns(a); /* several turns, or NaN (stays NaN) */
}

/* the trigonometry of one attitude: sin and cos of phi, theta, psi computed once, R_zyx,
 * and the entries of T(theta) that divide by cos(theta) (0 when gimbal is set) */
typedef struct msv_att {
    msv_real sph, cph, sth, cth;
    msv_real R[3][3];
    msv_real tth;                /* tan(theta) */
    msv_real t34, t35, t54, t55; /* s_ph t_th, c_ph t_th, s_ph / c_th, c_ph / c_th */
    int gimbal;                  /* |cos(theta)| < MSV_GIMBAL_COS_MIN: T, J_dot undefined */
} msv_att;

static inline void msv_att_eval(const msv_real eta[6], msv_att *a)
{
    msv_real cph, sph, cth, sth, cps, sps;
    msv_sincos(eta[3], &sph, &cph);
    msv_sincos(eta[4], &sth, &cth);
    msv_sincos(eta[5], &sps, &cps);
    a->cph = cph;
    a->sph = sph;
    a->cth = cth;
    a->sth = sth;
    a->R[0][0] = cps * cth;
    a->R[0][1] = -sps * cph + cps * sth * sph;
    a->R[0][2] = sps * sph + cps * cph * sth;
    a->R[1][0] = sps * cth;
    a->R[1][1] = cps * cph + sph * sth * sps;
    a->R[1][2] = -cps * sph + sth * sps * cph;
    a->R[2][0] = -sth;
    a->R[2][1] = cth * sph;
    a->R[2][2] = cth * cph;
    a->gimbal = MSV_FABS(cth) < MSV_R(MSV_GIMBAL_COS_MIN);
    if (a->gimbal != 0) {
        /* T(theta) undefined: the entries that divide by cos(theta) are not used */
        a->tth = a->t34 = a->t35 = a->t54 = a->t55 = MSV_R(0);
    } else {
        const msv_real tth = sth / cth;
        a->tth = tth;
        a->t34 = sph * tth;
        a->t35 = cph * tth;
        a->t54 = sph / cth;
        a->t55 = cph / cth;
    }
}

/* The products below skip the structural zeros of J = blockdiag(R, T), J^-1 =
 * blockdiag(R', T^-1) and J_dot and keep the order of the remaining terms of the full
 * row-by-column sums: the results are those of the 6 x 6 products, bit for bit. */

/* msv_att_eval as a function of its own (model.c): for the calls off the step's main path,
 * which need not carry another inlined copy of it */
void msv_att_eval_ext(const msv_real eta[6], msv_att *a);

/* y = J x, y = J' x (not at the gimbal pose) */
static inline void msv_att_J_mul(const msv_att *a, const msv_real x[6], msv_real y[6])
{
    unsigned i;
    for (i = 0; i < 3u; ++i) {
        y[i] = a->R[i][0] * x[0] + a->R[i][1] * x[1] + a->R[i][2] * x[2];
    }
    /* T = [[1, s_ph t_th, c_ph t_th], [0, c_ph, -s_ph], [0, s_ph / c_th, c_ph / c_th]] */
    y[3] = x[3] + a->t34 * x[4] + a->t35 * x[5];
    y[4] = a->cph * x[4] + -a->sph * x[5];
    y[5] = a->t54 * x[4] + a->t55 * x[5];
}

static inline void msv_att_Jt_mul(const msv_att *a, const msv_real x[6], msv_real y[6])
{
    unsigned i;
    for (i = 0; i < 3u; ++i) {
        y[i] = a->R[0][i] * x[0] + a->R[1][i] * x[1] + a->R[2][i] * x[2];
    }
    y[3] = x[3];
    y[4] = a->t34 * x[3] + a->cph * x[4] + a->t54 * x[5];
    y[5] = a->t35 * x[3] + -a->sph * x[4] + a->t55 * x[5];
}

/*
 * eta_dot = J nu and jdn = J_dot(eta, nu) nu together (not at the gimbal pose), without the
 * matrices: R_dot v = R S(omega) v = R (omega x v), and with p = phi_dot, q = theta_dot
 * (rows 3 and 4 of eta_dot) and u = s_ph q_w + c_ph r_w (omega = [p_w q_w r_w]) the entries
 * of J_dot collapse to T_dot omega = [q (t_th p + u / c_th^2), -p u, q (p + t_th u) / c_th].
 */
static inline void msv_att_rates(const msv_att *a, const msv_real nu[6], msv_real eta_dot[6],
                                 msv_real jdn[6])
{
    const msv_real v0 = nu[0], v1 = nu[1], v2 = nu[2], w0 = nu[3], w1 = nu[4], w2 = nu[5];
    const msv_real c0 = w1 * v2 - w2 * v1;
    const msv_real c1 = w2 * v0 - w0 * v2;
    const msv_real c2 = w0 * v1 - w1 * v0;
    const msv_real tth = a->tth, cth = a->cth;
    /* rows 3 and 4 of T omega, as msv_att_J_mul forms them */
    const msv_real p = w0 + a->t34 * w1 + a->t35 * w2;
    const msv_real q = a->cph * w1 + -a->sph * w2;
    const msv_real u = a->sph * w1 + a->cph * w2;
    unsigned i;
    for (i = 0; i < 3u; ++i) {
        const msv_real *r = a->R[i];
        eta_dot[i] = r[0] * v0 + r[1] * v1 + r[2] * v2;
        jdn[i] = r[0] * c0 + r[1] * c1 + r[2] * c2;
    }
    eta_dot[3] = p;
    eta_dot[4] = q;
    eta_dot[5] = a->t54 * w1 + a->t55 * w2;
    jdn[3] = q * (tth * p + u / (cth * cth));
    jdn[4] = -p * u;
    jdn[5] = q * (p + tth * u) / cth;
}

/* P x, P y and P z in one pass: row i of the symmetric matrix is P[k(i, 0)] .. P[k(i, 5)]
 * with k(i, j) = i 6 - i (i - 1) / 2 + j - i for i <= j and k(j, i) below the diagonal; each
 * entry of a row loaded once for the three products, each row summed left to right (so
 * that P z is bit for bit the P x of the same vector) */
static inline void msv_sym6_vec3(const msv_real P[MSV_SYM6], const msv_real x[6],
                                 const msv_real y[6], const msv_real z[6], msv_real ax[6],
                                 msv_real ay[6], msv_real az[6])
{
    const msv_real x0 = x[0], x1 = x[1], x2 = x[2], x3 = x[3], x4 = x[4], x5 = x[5];
    const msv_real y0 = y[0], y1 = y[1], y2 = y[2], y3 = y[3], y4 = y[4], y5 = y[5];
    const msv_real z0 = z[0], z1 = z[1], z2 = z[2], z3 = z[3], z4 = z[4], z5 = z[5];
    msv_real a0, a1, a2, a3, a4, a5;
    a0 = P[0], a1 = P[1], a2 = P[2], a3 = P[3], a4 = P[4], a5 = P[5];
    ax[0] = a0 * x0 + a1 * x1 + a2 * x2 + a3 * x3 + a4 * x4 + a5 * x5;
    ay[0] = a0 * y0 + a1 * y1 + a2 * y2 + a3 * y3 + a4 * y4 + a5 * y5;
    az[0] = a0 * z0 + a1 * z1 + a2 * z2 + a3 * z3 + a4 * z4 + a5 * z5;
    a0 = P[1], a1 = P[6], a2 = P[7], a3 = P[8], a4 = P[9], a5 = P[10];
    ax[1] = a0 * x0 + a1 * x1 + a2 * x2 + a3 * x3 + a4 * x4 + a5 * x5;
    ay[1] = a0 * y0 + a1 * y1 + a2 * y2 + a3 * y3 + a4 * y4 + a5 * y5;
    az[1] = a0 * z0 + a1 * z1 + a2 * z2 + a3 * z3 + a4 * z4 + a5 * z5;
    a0 = P[2], a1 = P[7], a2 = P[11], a3 = P[12], a4 = P[13], a5 = P[14];
    ax[2] = a0 * x0 + a1 * x1 + a2 * x2 + a3 * x3 + a4 * x4 + a5 * x5;
    ay[2] = a0 * y0 + a1 * y1 + a2 * y2 + a3 * y3 + a4 * y4 + a5 * y5;
    az[2] = a0 * z0 + a1 * z1 + a2 * z2 + a3 * z3 + a4 * z4 + a5 * z5;
    a0 = P[3], a1 = P[8], a2 = P[12], a3 = P[15], a4 = P[16], a5 = P[17];
    ax[3] = a0 * x0 + a1 * x1 + a2 * x2 + a3 * x3 + a4 * x4 + a5 * x5;
    ay[3] = a0 * y0 + a1 * y1 + a2 * y2 + a3 * y3 + a4 * y4 + a5 * y5;
    az[3] = a0 * z0 + a1 * z1 + a2 * z2 + a3 * z3 + a4 * z4 + a5 * z5;
    a0 = P[4], a1 = P[9], a2 = P[13], a3 = P[16], a4 = P[18], a5 = P[19];
    ax[4] = a0 * x0 + a1 * x1 + a2 * x2 + a3 * x3 + a4 * x4 + a5 * x5;
    ay[4] = a0 * y0 + a1 * y1 + a2 * y2 + a3 * y3 + a4 * y4 + a5 * y5;
    az[4] = a0 * z0 + a1 * z1 + a2 * z2 + a3 * z3 + a4 * z4 + a5 * z5;
    a0 = P[5], a1 = P[10], a2 = P[14], a3 = P[17], a4 = P[19], a5 = P[20];
    ax[5] = a0 * x0 + a1 * x1 + a2 * x2 + a3 * x3 + a4 * x4 + a5 * x5;
    ay[5] = a0 * y0 + a1 * y1 + a2 * y2 + a3 * y3 + a4 * y4 + a5 * y5;
    az[5] = a0 * z0 + a1 * z1 + a2 * z2 + a3 * z3 + a4 * z4 + a5 * z5;
}

/* the damping and restoring data of a vehicle as the controller keeps them */
void msv_hydro_of(const msv_vehicle *veh, msv_hydro *h);
/* the controller's M: the upper triangle of M_RB + M_A (in model.c, so that its 6 x 6
 * temporary is a frame of its own, after the allocator's init, not part of init's frame) */
void msv_mass_packed(const msv_vehicle *veh, msv_real P[MSV_SYM6]);

/* g(eta) (Fossen eq. 4.6) from W - B, r_g W - r_b B and the roll and pitch trigonometry */
static inline void msv_restoring_terms(msv_real wmb, const msv_real m[3], msv_real sph,
                                       msv_real cph, msv_real sth, msv_real cth, msv_real g[6])
{
    const msv_real dx = m[0], dy = m[1], dz = m[2];
    g[0] = wmb * sth;
    g[1] = -wmb * cth * sph;
    g[2] = -wmb * cth * cph;
    g[3] = -dy * cth * cph + dz * cth * sph;
    g[4] = dz * sth + dx * cth * cph;
    g[5] = -dx * cth * sph - dy * sth;
}

/* n = C(nu) nu + D(nu) nu + g: C nu from [a; b] = M nu (msv_model_coriolis) by cross
 * products, in the order of the terms of the full product C nu; n holds g on entry
 * (n and the other arguments do not overlap) */
static inline void msv_residual_terms(const msv_hydro *h, const msv_real ab[6],
                                      const msv_real nu[6], msv_real n[6])
{
    const msv_real v0 = nu[0], v1 = nu[1], v2 = nu[2], w0 = nu[3], w1 = nu[4], w2 = nu[5];
    const msv_real a0 = ab[0], a1 = ab[1], a2 = ab[2], b0 = ab[3], b1 = ab[4], b2 = ab[5];
    msv_real cn[6];
    unsigned i;
    /* C nu = [-S(a) w; -S(a) v - S(b) w] */
    cn[0] = a2 * w1 + -a1 * w2;
    cn[1] = -a2 * w0 + a0 * w2;
    cn[2] = a1 * w0 + -a0 * w1;
    cn[3] = a2 * v1 + -a1 * v2 + b2 * w1 + -b1 * w2;
    cn[4] = -a2 * v0 + a0 * v2 + -b2 * w0 + b0 * w2;
    cn[5] = a1 * v0 + -a0 * v1 + b1 * w0 + -b0 * w1;
    for (i = 0; i < 6u; ++i) {
        n[i] = cn[i] + (h->d_lin[i] + h->d_quad[i] * MSV_FABS(nu[i])) * nu[i] + n[i];
    }
}

/* g(eta) from the attitude's trigonometry (as msv_model_restoring) */
static inline void msv_restoring_att(const msv_hydro *h, const msv_att *att, msv_real g[6])
{
    msv_restoring_terms(h->w_minus_b, h->moment, att->sph, att->cph, att->sth, att->cth, g);
}

/* n = C(nu) nu + D(nu) nu + g(eta), given Mnu = M nu */
static inline void msv_residual_ab(const msv_hydro *h, const msv_att *att, const msv_real nu[6],
                                   const msv_real Mnu[6], msv_real n[6])
{
    msv_restoring_terms(h->w_minus_b, h->moment, att->sph, att->cph, att->sth, att->cth, n);
    msv_residual_terms(h, Mnu, nu, n);
}

/* law (13), tau = M J^-1 (a_cmd - J_dot nu) + n - w_hat, in two parts around the product
 * with M: nud = J^-1 v (v = a_cmd - J_dot nu), then tau = M nud + n_k - w_hat */
static inline void msv_att_Jinv_mul(const msv_att *att, const msv_real v[6], msv_real nud[6])
{
    /* J^-1 = blockdiag(R', T^-1) with T^-1 = [[1, 0, -s_th], [0, c_ph, c_th s_ph],
     * [0, -s_ph, c_th c_ph]] */
    const msv_real v0 = v[0], v1 = v[1], v2 = v[2], v3 = v[3], v4 = v[4], v5 = v[5];
    unsigned i;
    for (i = 0; i < 3u; ++i) {
        nud[i] = att->R[0][i] * v0 + att->R[1][i] * v1 + att->R[2][i] * v2;
    }
    nud[3] = v3 + -att->sth * v5;
    nud[4] = att->cph * v4 + att->cth * att->sph * v5;
    nud[5] = -att->sph * v4 + att->cth * att->cph * v5;
}

static inline void msv_mpc_tau(const msv_real v[6], const msv_real n_k[6],
                               const msv_real w_hat[6], msv_real tau[6])
{
    unsigned j;
    /* tau = M nu_dot + n - W_hat, v = M nu_dot */
    for (j = 0; j < 6u; ++j) {
        tau[j] = v[j] + n_k[j] - w_hat[j];
    }
}

/* the observer's update (ndob.h) from Mnu = M nu_k and Mnu_prev = M nu_{k-1} (computed from
 * o->nu_prev in the same way as Mnu, so that it is bit for bit the M nu of the sample before;
 * not read when primed is 0): the new first section and estimate, with `primed` in place of
 * o->primed (held when 0); msv_ndob_store then accepts the sample (primed = 1). The residual
 * is (M nu_k - M nu_{k-1}) / h + (n_{k-1} - B T_{k-1}), the last difference stored. */
static inline void msv_ndob_filter(const msv_ndob *o, int primed, const msv_real Mnu[6],
                                   const msv_real Mnu_prev[6], msv_real stage[6],
                                   msv_real w_hat[6])
{
    const msv_real h = o->h;
    unsigned j;
    if (!primed) {
        /* held: nothing to difference against (init, reset or re-prime) */
        msv_copy6(stage, o->stage);
        msv_copy6(w_hat, o->w_hat);
        return;
    }
    /* one-step model residual r_k = M dnu/h + n_{k-1} - B T_{k-1}, filtered */
    if (o->order == 2u) {
        for (j = 0; j < 6u; ++j) {
            const msv_real r = (Mnu[j] - Mnu_prev[j]) / h + o->n_tau_prev[j];
            const msv_real phi = o->phi[j];
            stage[j] = phi * o->stage[j] + (MSV_R(1) - phi) * r;
            w_hat[j] = phi * o->w_hat[j] + (MSV_R(1) - phi) * stage[j];
        }
    } else {
        for (j = 0; j < 6u; ++j) {
            const msv_real r = (Mnu[j] - Mnu_prev[j]) / h + o->n_tau_prev[j];
            const msv_real phi = o->phi[j];
            stage[j] = MSV_R(0);
            w_hat[j] = phi * o->w_hat[j] + (MSV_R(1) - phi) * r;
        }
    }
}

/* accepts the sample: n_tau = n_k - tau_applied (formed by the caller, who checks it
 * finite), nu = nu_k */
static inline void msv_ndob_store(msv_ndob *o, const msv_real stage[6], const msv_real w_hat[6],
                                  const msv_real nu[6], const msv_real n_tau[6])
{
    msv_copy6(o->w_hat, w_hat);
    if (o->order == 2u) {
        msv_copy6(o->stage, stage); /* always 0 for order 1 */
    }
    msv_copy6(o->nu_prev, nu);
    msv_copy6(o->n_tau_prev, n_tau);
    o->primed = 1u;
}

/* ---- alloc.c: the controller's allocation call ----
 * msv_alloc_run_warm with the thrust (NM values, zero beyond n) and the achieved wrench
 * written where the caller keeps them, the warm start's working set in and out of *out
 * (out->warm: updated on success only) and the other results in *out: the step's output
 * takes them directly (no msv_alloc_out in its frame, and no entry frame between). thrust
 * may not be t_prev or t_start; a, tau and out are not NULL. On error thrust, tau_achieved
 * and the results are zero. */
typedef struct msv_alloc_res {
    msv_real *thrust;       /* out: NM values */
    msv_real *tau_achieved; /* out: B T */
    msv_alloc_warm warm;    /* in and out: the working set of the warm start */
    unsigned sat_mask, iterations;
    unsigned char axis_limited; /* (6 bits; narrow with capped: the struct is in
                                 * msv_ctrl_step's frame, on its deepest stack path) */
    unsigned char capped;
} msv_alloc_res;

msv_status msv_alloc_call(const msv_alloc *a, const msv_real tau[6], const msv_real *t_prev,
                          msv_real dt, const msv_real *t_start, unsigned max_iter,
                          msv_alloc_res *out);

#endif /* MSVCTL_INTERNAL_H */
