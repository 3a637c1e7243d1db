/*
 * msvctl -- thruster effectiveness and allocation.
 *
 * The effectiveness matrix B (6 x n) comes from geometry alone (column i =
 * [u_i; r_i x u_i]); allocation is kept apart from it (as PX4 does). The
 * weighted minimum-norm pseudo-inverse B_W^+ = W^-1 B' (B W^-1 B')^+ is
 * computed at init and again only when the fault mask changes.
 * With limits active, saturated thrusters are fixed at their limit and the
 * remaining wrench is redistributed over the free ones (at most n passes).
 */
#ifndef MSVCTL_ALLOC_H
#define MSVCTL_ALLOC_H

#include "msvctl/model.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Effectiveness matrix B (6 x n, columns beyond n are zeroed). */
msv_status msv_thruster_matrix(const msv_vehicle *veh, msv_real B[6][MSV_MAX_THRUSTERS]);

/** Allocator state (caller-owned; fill with msv_alloc_init). */
typedef struct msv_alloc {
    unsigned n;                                  /* thruster count */
    msv_real B[6][MSV_MAX_THRUSTERS];            /* effectiveness */
    msv_real weight[MSV_MAX_THRUSTERS];          /* allocation weights (> 0) */
    msv_real pinv[MSV_MAX_THRUSTERS][6];         /* weighted pseudo-inverse over healthy thrusters */
    int use_limits;
    msv_real t_min[MSV_MAX_THRUSTERS];
    msv_real t_max[MSV_MAX_THRUSTERS];
    unsigned fault_mask;                         /* bit i set: thruster i failed (held at 0) */
    unsigned rank;                               /* rank of B over healthy thrusters */
    int initialised;
} msv_alloc;

/** Allocation result of one call. */
typedef struct msv_alloc_out {
    msv_real thrust[MSV_MAX_THRUSTERS];          /* T, within limits, 0 for failed thrusters */
    msv_real tau_achieved[6];                    /* B T */
    unsigned sat_mask;                           /* bit i: thruster i at a limit */
    unsigned axis_limited;                       /* bit j: achieved wrench differs from command on axis j */
} msv_alloc_out;

/**
 * Builds B, checks full row rank (MSV_E_RANK otherwise) and precomputes the
 * pseudo-inverse. weights may be NULL (all ones).
 */
msv_status msv_alloc_init(msv_alloc *a, const msv_vehicle *veh, const msv_real *weights);

/**
 * Sets the failed-thruster mask and recomputes the pseudo-inverse over the
 * healthy ones. A set that loses rank is accepted (minimum-norm least
 * squares); a->rank and *lost_dof (may be NULL) say how many DOF are lost.
 */
msv_status msv_alloc_set_faults(msv_alloc *a, unsigned fault_mask, unsigned *lost_dof);

/** Allocates a wrench: T = B_W^+ tau, then limits with redistribution. */
msv_status msv_alloc_run(const msv_alloc *a, const msv_real tau[6], msv_alloc_out *out);

/** Achieved wrench B T of a given thrust vector (length a->n). */
msv_status msv_alloc_wrench(const msv_alloc *a, const msv_real *thrust, msv_real tau[6]);

#ifdef __cplusplus
}
#endif

#endif /* MSVCTL_ALLOC_H */
