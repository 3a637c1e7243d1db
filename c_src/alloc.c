/*
 * msvctl -- thruster effectiveness matrix and allocation: weighted pseudo-inverse,
 * and under limits the box-constrained (lexicographic) least-squares optimum by a
 * primal active-set method. Derivation and costs: docs/allocation.md.
 *
 * One translation unit of six parts (c_src/alloc/, one responsibility each), so that the
 * compiler sees every static function at once: which are inlined and which keep a frame
 * of their own decides the step's instruction count and its stack.
 *   kernels.inc   the Cholesky and Gram kernels
 *   kkt.inc       the KKT test of a degenerate vertex (both solvers)
 *   general.inc   the priority (general) solver
 *   geometry.inc  geometry, init and faults
 *   lean.inc      the one-level (lean) solver
 *   box.inc       the box, entry and exit of every call, and the public entry points
 * alloc/alloc_shared.h holds what they share.
 */
#include <string.h>

#include "alloc/alloc_shared.h"

static unsigned all_mask(unsigned n)
{
    return (n >= 32u) ? 0xFFFFFFFFu : ((1u << n) - 1u);
}

/* defined in box.inc, used by the solvers before it */
static void solve_tolerances(const msv_alloc *a, const msv_real tau[6], msv_real scale,
                             solve_tols *t);
static MSV_NOINLINE void clipped_start(const msv_alloc *a, const msv_real tau[6],
                                       const alloc_box *box, msv_real *T, unsigned *lo0,
                                       unsigned *hi0);

#include "alloc/kernels.inc"
#include "alloc/kkt.inc"
#include "alloc/general.inc"
#include "alloc/geometry.inc"
#include "alloc/lean.inc"
#include "alloc/box.inc"
