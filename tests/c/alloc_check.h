/*
 * What the allocator's C tests share (test_alloc_*.c): the seeded generator of their
 * sweeps and the objectives they check, in double whatever msv_real is.
 */
#ifndef MSVCTL_TEST_ALLOC_CHECK_H
#define MSVCTL_TEST_ALLOC_CHECK_H

#include "check.h"

/* uniform in [0, 1): a linear congruential generator, the same sequence on every host */
static inline double urand(unsigned *seed)
{
    *seed = *seed * 1103515245u + 12345u;
    return (double)(*seed >> 8) / 16777216.0;
}

/* ||S (B T - tau)||^2 over the axes in mask */
static inline double level_err2(const msv_alloc *a, const msv_real *T, const msv_real tau[6],
                                unsigned mask)
{
    double s = 0.0;
    unsigned i, j;
    for (j = 0; j < 6; ++j) {
        double y = 0.0;
        if (!(mask & (1u << j))) {
            continue;
        }
        for (i = 0; i < a->n; ++i) {
            y += (double)a->B[j][i] * (double)T[i];
        }
        y = (double)a->wrench_weight[j] * (y - (double)tau[j]);
        s += y * y;
    }
    return s;
}

/* ||S (B T - tau)||^2 over all six axes */
static inline double werr2(const msv_alloc *a, const msv_real *T, const msv_real tau[6])
{
    return level_err2(a, T, tau, 0x3Fu);
}

/* sum W T^2 */
static inline double tnorm2(const msv_alloc *a, const msv_real *T)
{
    double s = 0.0;
    unsigned i;
    for (i = 0; i < a->n; ++i) {
        s += (double)a->weight[i] * (double)T[i] * (double)T[i];
    }
    return s;
}

#endif /* MSVCTL_TEST_ALLOC_CHECK_H */
