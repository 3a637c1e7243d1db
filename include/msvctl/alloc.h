/*
 * msvctl -- thruster effectiveness and allocation.
 *
 * The effectiveness matrix B (6 x n) comes from geometry alone (column i =
 * [u_i; r_i x u_i]); allocation is kept apart from it (as PX4 does).
 *
 * Allocation solves, over the healthy thrusters,
 *
 *   minimise ||S (B T - tau)||^2   subject to  lo <= T <= hi,  T_failed = 0,
 *
 * and among its minimisers takes the one of least thrust norm T' W T. S is the
 * wrench weighting: diagonal (wrench_weight, identity by default: SI units) or a full
 * symmetric positive-definite 6 x 6 (wrench_matrix; then no axis priorities), W the
 * thrust weights. The box is the thrust limits (when the vehicle's use_limits is set)
 * intersected, when a rate limit is set, with |T - T_prev| <= rate dt.
 * Optional axis priorities make it lexicographic: the axes of priority 0 are
 * served first (as if the others did not exist), then those of priority 1
 * among the minimisers of level 0, and so on; the least-norm thrust last.
 *
 * Without priorities, when B_W^+ tau (B_W^+ = W^-1 B' (B W^-1 B')^+, computed at
 * init and again only when the fault mask changes) lies inside the box, it is
 * the answer, bit for bit. Otherwise a primal active-set method (bounded-variable
 * least squares over at most MSV_MAX_THRUSTERS variables) starts from the clipped
 * pseudo-inverse, with the clipped thrusters as its first working set, and solves
 * each priority level and then the least-norm level in turn. Every step keeps the
 * thrust feasible and never increases the level's objective, so the result is
 * never worse than clipping, even when the iteration budget runs out.
 *
 * Iteration bound: at most max_iter (default MSV_ALLOC_LEVEL_ITER) iterations per
 * level (levels = distinct priorities + 1, so at most 7 x MSV_ALLOC_LEVEL_ITER in
 * all). Without priorities an iteration costs one packed Cholesky (with rank detection)
 * of a 6 x 6 or |free| x |free| Gram and O(21 n) multiply-adds, and nothing n x n is
 * formed; with priorities one packed Cholesky (with rank detection) of at most 6 x 6,
 * the row Gram of the earlier levels' and the level's rows over the free thrusters, one
 * more per dependent row of the level, and O(21 n) multiply-adds, nothing n x n either.
 * At a degenerate vertex both take one non-negative least squares over the fixed bounds
 * (at most 3 x MSV_MAX_THRUSTERS passes of a 6 x 6 packed Cholesky). docs/allocation.md
 * gives the method and the measured counts. A
 * solve that reaches the budget returns its last (feasible, no worse than clipped)
 * iterate and sets out->capped.
 *
 * Warm start (msv_alloc_run_warm): a caller that allocates once per sample keeps the
 * working set of the last solve (msv_alloc_warm, two masks) and starts from its last
 * thrust instead of the clipped pseudo-inverse when that is not worse; the same optimum in
 * fewer iterations (the controller does this at every step).
 */
#ifndef MSVCTL_ALLOC_H
#define MSVCTL_ALLOC_H

#include "msvctl/model.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Active-set iterations allowed per level (adds and releases together): four times the
 *  default MSV_MAX_THRUSTERS; it must be at least twice MSV_MAX_THRUSTERS. */
#ifndef MSV_ALLOC_LEVEL_ITER
#define MSV_ALLOC_LEVEL_ITER 32
#endif

/** The ranges msv_alloc_init accepts beyond the signs (MSV_E_PARAM; docs/c_api.md, "Ranges
 *  checked at init"). Thrust weights W within [MSV_ALLOC_WEIGHT_MIN, MSV_ALLOC_WEIGHT_MAX]:
 *  only their ratios matter (a common factor cancels), and a spread of 1e6 (W^1/2 of 1e3)
 *  already makes one thruster a thousand times dearer per newton; beyond it a weight is a
 *  units mistake or a thruster that should be marked failed. A rate limit of at most
 *  MSV_ALLOC_RATE_MAX N/s (0 = none): a thruster from zero to 1 kN in 0.1 ms; a larger one
 *  limits nothing at any sample time init accepts (1e-4 s and up), and is a units mistake. */
#define MSV_ALLOC_WEIGHT_MIN 1e-3
#define MSV_ALLOC_WEIGHT_MAX 1e3
#define MSV_ALLOC_RATE_MAX 1e7

/** The limited axes (msv_alloc_out.axis_limited, msv_ctrl_output.axis_limited): axis j
 *  fell short when the achieved wrench misses the command by more than the rounding of
 *  the allocation on that axis,
 *
 *    |(B T)_j - tau_j| > MSV_ALLOC_SHORT_ULPS EPS (|tau_j| + max_i |T_i| sum_i |B_ji|)
 *
 *  (max_i |T_i| sum_i |B_ji| bounds sum_i |B_ji T_i|, the sums (B T)_j is formed from, and
 *  costs one pass over T instead of 6 n products: msv_alloc.short_scale; with a full S the
 *  back substitution B T = U^-1 (U B T) carries the rounding of U B T through U^-1, and
 *  short_scale bounds that too)
 *  (EPS of msv_real). Why this bound: (B T)_j is a sum of n <= MSV_MAX_THRUSTERS
 *  products, rounded within n EPS sum_i |B_ji T_i|; the thrust of a solve that meets the
 *  command carries the relative error of a backward-stable solve, about kappa EPS
 *  (kappa: the condition of B W^-1/2 over the healthy thrusters, 4.5 for JIAOLONG, 30 with
 *  a thruster failed), which B maps into the same terms; and tau_j itself is rounded.
 *  256 covers n + kappa with a margin of 4 or more: a wrench met up to rounding is never
 *  reported short (measured on the sea scenarios, float and double: such axes stay below
 *  3 EPS of that scale, real shortfalls start above 1,000 EPS), and a shortfall below
 *  it is below what the float build can tell from rounding. The same 256 EPS is the
 *  wrench rounding of the solver's exit guard (box.inc, wrench_rounding). */
#define MSV_ALLOC_SHORT_ULPS 256

/** Allocation methods (msv_alloc_config.method). */
#define MSV_ALLOC_OPTIMAL 0
#define MSV_ALLOC_CLIP 1
#define MSV_ALLOC_SCALE 2 /* direction-preserving: the pseudo-inverse of s tau, s the largest
                           * in [0, 1] whose thrust fits the box (clipped when none does) */

/** Effectiveness matrix B (6 x n, columns beyond n are zeroed). */
msv_status msv_thruster_matrix(const msv_vehicle *veh, msv_real B[6][MSV_MAX_THRUSTERS]);

/** Allocation settings (user-filled; msv_alloc_config_default gives the defaults). */
typedef struct msv_alloc_config {
    msv_real weight[MSV_MAX_THRUSTERS];      /* thrust weights W (MSV_ALLOC_WEIGHT_MIN ..
                                              * MSV_ALLOC_WEIGHT_MAX); default 1 */
    msv_real wrench_weight[6];               /* S, per axis (> 0); default 1 (SI units) */
    const msv_real *wrench_matrix;           /* a full S: 36 values, row by row, symmetric
                                              * (exactly) and positive definite, the
                                              * objective ||S (B T - tau)||^2; NULL (default)
                                              * or all zero: S = diag(wrench_weight). When
                                              * set, wrench_weight must stay all 1 and there
                                              * must be no priorities (MSV_E_PARAM). Read by
                                              * init only (a pointer: msv_ctrl_init's frame
                                              * holds no copy) */
    unsigned priority[6];                    /* level per axis, 0 served first (0..5);
                                              * default all 0: one level, no priorities */
    msv_real rate_limit[MSV_MAX_THRUSTERS];  /* N/s (0 .. MSV_ALLOC_RATE_MAX); 0 = no rate
                                              * limit */
    unsigned max_iter;                       /* iteration budget per level (1 ..
                                              * MSV_ALLOC_LEVEL_ITER; 0 = MSV_ALLOC_LEVEL_ITER):
                                              * a tighter bound on the run time */
    unsigned method;                         /* MSV_ALLOC_OPTIMAL (default), MSV_ALLOC_CLIP:
                                              * the pseudo-inverse clipped to the box (a
                                              * baseline, and the cheapest bounded output),
                                              * or MSV_ALLOC_SCALE: the whole wrench scaled
                                              * down until its pseudo-inverse fits */
} msv_alloc_config;

/** Allocator state (caller-owned; fill with msv_alloc_init). Only what the run needs is
 *  kept: the lost wrench directions are computed on demand (msv_alloc_lost_dirs). */
typedef struct msv_alloc {
    msv_real B[6][MSV_MAX_THRUSTERS];            /* effectiveness */
    msv_real pinv[MSV_MAX_THRUSTERS][6];         /* unconstrained (lexicographic) least-norm
                                                  * allocation over the healthy thrusters */
    msv_real weight[MSV_MAX_THRUSTERS];          /* thrust weights W (> 0) */
    msv_real weight_c[MSV_MAX_THRUSTERS];        /* W_i^-1/2 (init): the solves' scaling c */
    msv_real wrench_weight[6];                   /* S (all 1 with a full S) */
    msv_real rate_limit[MSV_MAX_THRUSTERS];      /* N/s, 0 = none */
    msv_real t_min[MSV_MAX_THRUSTERS];
    msv_real t_max[MSV_MAX_THRUSTERS];
    msv_real tol_cmax;                           /* of the fault set (set_faults): the largest
                                                  * W_i^-1/2 max_j |S_j B_ji| over the healthy
                                                  * thrusters, and the step tolerance 1024 EPS
                                                  * max / min W_i^1/2 (the solve's tolerances) */
    msv_real tol_x;
    msv_real tol_sqw;                            /* of the fault set: the largest W_i^1/2
                                                  * over the healthy thrusters */
    msv_real lim_scale;                          /* of the fault set: the largest |t_min_i|,
                                                  * |t_max_i| over the healthy thrusters (the
                                                  * thrust scale of a solve within the limits) */
    unsigned fault_mask;                         /* bit i set: thruster i failed (held at 0) */
    unsigned char n;                             /* thruster count */
    unsigned char priority[6];                   /* level per axis */
    unsigned char n_levels;                      /* distinct priority levels (1..6) */
    unsigned char level_mask[6];                 /* axes of each level, in order */
    unsigned char rank;                          /* rank of B over healthy thrusters */
    unsigned char lost_axis_mask;                /* bit j: axis j enters a lost direction */
    unsigned char max_iter;                      /* iteration budget per level */
    unsigned char method;                        /* MSV_ALLOC_OPTIMAL or MSV_ALLOC_CLIP */
    unsigned char use_limits;
    unsigned char use_rate;                      /* some rate_limit > 0 */
    unsigned char wrench_full;                   /* 1: a full S (wrench_matrix); B above
                                                  * holds U B and every solve runs on U tau */
    msv_real wrench_factor[21];                  /* full S: U upper triangular, row by row
                                                  * (U00 U01 .. U05 U11 .. U55), U' U = S S */
    msv_real short_scale[6];                     /* per axis, sum_i |B_ji| (with a full S the
                                                  * bound <U>^-1 r of |U^-1| r, r_k = sum_i
                                                  * |(U B)_ki|): max_i |T_i| short_scale_j
                                                  * bounds the sums (B T)_j is formed from
                                                  * (axis_limited, MSV_ALLOC_SHORT_ULPS) */
} msv_alloc;                                     /* (initialised: n > 0; a zeroed one is not) */

/** Allocation result of one call. */
typedef struct msv_alloc_out {
    msv_real thrust[MSV_MAX_THRUSTERS];          /* T, within the box, 0 for failed thrusters */
    msv_real tau_achieved[6];                    /* B T (with a full S too: U^-1 (U B) T) */
    unsigned sat_mask;                           /* bit i: a bound of thruster i limits the wrench */
    unsigned axis_limited;                       /* bit j: axis j fell short of the command
                                                  * beyond rounding (MSV_ALLOC_SHORT_ULPS) */
    unsigned iterations;                         /* active-set iterations (0: the pseudo-inverse fitted) */
    int capped;                                  /* 1 when the iteration budget ran out */
} msv_alloc_out;

/** Fills cfg with the defaults: W = 1, S = 1, no priorities, no rate limit. */
msv_status msv_alloc_config_default(msv_alloc_config *cfg);

/**
 * Builds B, checks full row rank (MSV_E_RANK otherwise), validates cfg (NULL =
 * defaults; MSV_E_PARAM for a weight <= 0, a priority > 5, a rate < 0, or a wrench_matrix
 * that is not symmetric, not positive definite, or set beside priorities or wrench weights
 * other than 1; MSV_E_NONFINITE for a value that is not finite) and precomputes the
 * pseudo-inverse. With a full S it factors S S = U' U (Cholesky) and keeps U B in place of
 * B: the solver's kernels stay diagonal-weighted (by 1), on the wrench U tau. Everything is validated before *a is written: on
 * error nothing is written.
 */
msv_status msv_alloc_init(msv_alloc *a, const msv_vehicle *veh, const msv_alloc_config *cfg);

/**
 * Sets the failed-thruster mask and recomputes the pseudo-inverse over the
 * healthy ones. A set that loses rank is accepted (least squares); a->rank,
 * a->lost_axis_mask and *lost_dof (may be NULL) say what is lost, and
 * msv_alloc_lost_dirs which wrench directions. MSV_E_DIM (nothing written) for a bit
 * beyond the thruster count. Every thruster failed: the mask is applied all the same
 * (those thrusters are gone: rank 0, *lost_dof 6) and MSV_E_NO_THRUST is returned; every
 * allocation then returns MSV_E_NO_THRUST with zero thrust and zero wrench, until a mask
 * with a healthy thruster is set.
 */
msv_status msv_alloc_set_faults(msv_alloc *a, unsigned fault_mask, unsigned *lost_dof);

/**
 * The lost wrench directions of the current fault set (computed on demand, not stored):
 * rows 0 .. *count - 1 of dirs (count = 6 - a->rank) are an orthonormal basis of unit
 * wrench directions v with v' B T = 0 for every healthy T; the other rows are zero.
 */
msv_status msv_alloc_lost_dirs(const msv_alloc *a, msv_real dirs[6][6], unsigned *count);

/**
 * Warm start of msv_alloc_run_warm (caller-owned, a few bytes): the working set that the
 * last solve ended with, bit i of lo_set (hi_set) set when thruster i was held at its lower
 * (upper) bound, and with axis priorities the level a budget stopped the solve in. Zero it to start cold (msv_alloc_warm_clear); msv_alloc_run_warm writes
 * the set it ends with (zero when the pseudo-inverse fitted the box), and leaves it
 * unchanged when it fails.
 */
typedef struct msv_alloc_warm {
    unsigned lo_set, hi_set;
    unsigned level;           /* with axis priorities: the level a capped solve stopped in,
                               * where the next warm-started call goes on (0: from the first
                               * level; always 0 without priorities) */
} msv_alloc_warm;

/** Allocates a wrench within the thrust limits (no rate limit). */
msv_status msv_alloc_run(const msv_alloc *a, const msv_real tau[6], msv_alloc_out *out);

/**
 * Allocates a wrench within the thrust limits and, for thrusters with a rate
 * limit, within rate * dt of t_prev (the thrust of the last sample, a->n
 * values, finite). dt > 0. With t_prev NULL it is msv_alloc_run.
 */
msv_status msv_alloc_run_rate(const msv_alloc *a, const msv_real tau[6], const msv_real *t_prev,
                              msv_real dt, msv_alloc_out *out);

/**
 * msv_alloc_run_rate with a warm start across samples (the real-time practice for active-set
 * allocation): when the pseudo-inverse does not fit the box, the solve starts from t_start
 * (a->n finite values, typically the thrust of the last sample) clipped into this sample's
 * box, with warm's working set (its thrusters moved onto their bounds), instead of the
 * clipped pseudo-inverse, when that point's objective ||S (B T - tau)||^2 (with axis
 * priorities: the first level's, on its axes) is not larger (so the result is never worse
 * than clipping). The answer is the same optimum as msv_alloc_run_rate's (to the solver's
 * tolerances); it is usually found in one or two iterations instead of five or more.
 *
 * The warm set is only a hint and is made safe here: bits of failed thrusters, of
 * thrusters without a bound in this sample and of thrusters in both sets are dropped. With
 * t_start NULL (or an empty warm set) the start is cold. *warm (not NULL) is read and, when
 * the call succeeds, overwritten with the working set at the end. max_iter (0: none) bounds
 * the iterations of this call, over all its levels (with priorities too), below the
 * allocator's own budget (out->capped when it is reached): the last feasible iterate, no
 * worse than clipping, is returned, and the warm set carries the unfinished solve to the
 * next sample. Without priorities, with max_iter > 0 the least-norm level runs no
 * non-negative least squares at a degenerate vertex (work the iteration count does not
 * bound): it releases the most negative multiplier as at an ordinary vertex, so the thrust
 * norm may stay above the least there (the wrench is the optimum's). With priorities the
 * later levels' and the least norm's KKT test is that non-negative least squares (their
 * only multiplier test; at most 3 n passes), and each test is one of the max_iter.
 */
msv_status msv_alloc_run_warm(const msv_alloc *a, const msv_real tau[6], const msv_real *t_prev,
                              msv_real dt, const msv_real *t_start, unsigned max_iter,
                              msv_alloc_warm *warm, msv_alloc_out *out);

/** Empties a warm start (the next msv_alloc_run_warm starts cold). */
msv_status msv_alloc_warm_clear(msv_alloc_warm *warm);

/** Achieved wrench B T of a given thrust vector (length a->n). */
msv_status msv_alloc_wrench(const msv_alloc *a, const msv_real *thrust, msv_real tau[6]);

#ifdef __cplusplus
}
#endif

#endif /* MSVCTL_ALLOC_H */
