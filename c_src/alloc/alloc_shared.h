/*
 * msvctl -- what the units of the allocator (c_src/alloc.c and the .inc files it
 * includes) share: sizes, inlining attributes, and the types that cross the units.
 */
#ifndef MSVCTL_ALLOC_SHARED_H
#define MSVCTL_ALLOC_SHARED_H

#include <stddef.h>

#include "msvctl/alloc.h"
#include "../msv_internal.h"

#define NM ((unsigned)MSV_MAX_THRUSTERS)

#if MSV_ALLOC_LEVEL_ITER < 2 * MSV_MAX_THRUSTERS
#error "MSV_ALLOC_LEVEL_ITER must be at least 2 x MSV_MAX_THRUSTERS"
#endif
#define ALL_AXES 0x3Fu
#if MSV_ALLOC_LEVEL_ITER > 255
#error "MSV_ALLOC_LEVEL_ITER must fit msv_alloc.max_iter (unsigned char)"
#endif

/* the solves under the box run in their own frames, never in the fast path's */
#if defined(__GNUC__)
#define MSV_NOINLINE __attribute__((noinline))
#define MSV_INLINE __inline__ __attribute__((always_inline))
#else
#define MSV_NOINLINE
#define MSV_INLINE
#endif

/* the index of the lowest set bit of m != 0 (loops over the thrusters of a set visit them in
 * ascending order, as a loop over all with a bit test would) */
#if defined(__GNUC__)
#define LOW_BIT(m) ((unsigned)__builtin_ctz(m))
#else
static unsigned low_bit(unsigned m)
{
    unsigned i = 0u;
    while (!(m & 1u)) {
        m >>= 1;
        ++i;
    }
    return i;
}
#define LOW_BIT(m) low_bit(m)
#endif

/* ---- the scaled problem (priorities) -------------------------------------------------
 * In the coordinates d_i = sqrt(w_i) T_i the thrust norm is Euclidean and the rows are
 * Sb = S B W^-1/2; every pseudo-inverse below is then the plain Moore-Penrose one. Nothing
 * n x n and no projector is formed: a level's rows over the free thrusters are handled
 * through the packed Cholesky (pchol, with rank detection) of their 6 x 6 Gram, rows of
 * the earlier levels first; Sb is read from the allocator, not copied. */
typedef struct lsq_rows {
    const msv_alloc *a;
    unsigned n, healthy;
    const msv_real *c;            /* W^-1/2 (NM values, the caller's) */
} lsq_rows;                       /* what the rows Sb need (init's pseudo-inverse: only this) */

/* ---- the solve under the box ------------------------------------------------------------
 * Tolerances shared by the lean path and the general one (rounding levels): tol_x of a step
 * relative to the thrust scale, tol_g of a level's multipliers (gradient units, scaled
 * coordinates), tol_n of the least-norm level's multipliers. */
typedef struct solve_tols {
    msv_real tol_x, tol_g, tol_n, scale, wscale;
} solve_tols;

/* the box of a call and its working set (alloc_core's frame; the solvers take it whole):
 * lo, hi over the thrusters (0 for failed ones), scale the thrust scale of the
 * tolerances, lo_set / hi_set the bounds held (in: the clipped start's, out: the solve's
 * end), sat (out) the bounds that limit the wrench; e_start for the exit guard of
 * alloc_finish */
typedef struct alloc_box {
    msv_real lo[NM], hi[NM];
    msv_real scale;
    msv_real e_start;          /* a lean solve's first-level objective at its start, else -1 */
    unsigned lo_set, hi_set, sat;
} alloc_box;

/* ---- the one-level (lean) problem ----------------------------------------------------------
 * Thrust units throughout (T, steps, the box); the rows are S B over the free thrusters and
 * the thrust norm is T' W T. A step needs one packed Cholesky (in place, with rank
 * detection) of the row Gram S B_U W_U^-1 B_U' S (6 x 6) or of the column Gram of the scaled
 * free columns (at most n x n, when fewer than six are free or the rows are dependent).
 * Nothing n x n is formed otherwise, and no projector: the least-norm step projects T_U
 * through the row Gram; the KKT test of a degenerate vertex (kkt_residual) uses the Gram of
 * every healthy thruster. */
typedef struct lean_prob {
    lsq_rows r;             /* a, n, healthy and c (this c): the rows of kkt_residual */
    const msv_real *lo, *hi;
    const msv_real *c;      /* W^-1/2 (W^-1 is c^2): a->weight_c */
    const msv_real *tau;    /* the wrench (S tau is formed where it is needed) */
    solve_tols t;
    unsigned lim;           /* iterations allowed to the level being solved */
} lean_prob;


/* the warm start and its guarantee: what the solve starts from, and with which working set
 * (both solvers: lean_warm_pick, general_warm_pick) */
typedef struct lean_start {
    const msv_real *t_start;  /* NULL: cold */
    unsigned lo_set, hi_set;  /* the warm working set (sanitised by the pick) */
    unsigned bounded;         /* thrusters with a finite box in this sample */
    unsigned short budget;    /* iterations of this call over all its levels (0: the
                               * allocator's own bound per level; a larger max_iter is
                               * 0xFFFF, beyond any level count's need) */
    unsigned char level;      /* priorities: in, the level a capped solve stopped in (a
                               * hint: out of range is 0); out, the level to go on from
                               * (narrow with budget: the struct is in msv_alloc_call's
                               * frame, on the step's deepest stack path) */
} lean_start;

#endif /* MSVCTL_ALLOC_SHARED_H */
