/*
 * The exact least norm of a one-level allocation, by enumeration of every active set: the
 * oracle of the allocator's least-norm certificates (test_alloc_leastnorm.c and the sweeps
 * of test_alloc_opt.c, test_alloc_lean.c, test_alloc_warm.c). Double precision whatever
 * msv_real is, and independent of alloc.c (no Cholesky with rank detection, no active-set
 * logic: a Jacobi eigen-decomposition and a loop over the 3^n sets).
 *
 * The problem: minimise ||S (B T - tau)||^2 over the box, and among its minimisers
 * T' W T. On the face of an active set (each healthy thruster at its lower bound, at its
 * upper bound, or free; failed ones at 0) the lexicographic problem has the closed form
 * x_F = W_F^-1 A_F' G^+ r, G = A_F W_F^-1 A_F' (6 x 6), A = S B, r = S tau - A_fix x_fix
 * (the least W-norm least-squares point of the face). The optimum is the candidate of its
 * own active set (its free thrusters are inside the box, so it is that face's answer: a
 * local, hence global, minimiser of the convex face problem), and every candidate inside
 * the box is a feasible thrust. So e* = the least error of the feasible candidates, y* the
 * wrench of that candidate (the optimal wrench is unique: the error is strictly convex in
 * y = S B T), and the least norm N* = the least T' W T of the feasible candidates whose
 * wrench is within d of y* on every axis, d the wrench rounding of the solver judged (a
 * wrench that close to the optimum's cannot be told from it; a band on the error instead,
 * e <= e* + 2 sqrt(e*) d + d^2, would admit wrenches sqrt(2 |r*| d) away). lambda* = G^+ r of that
 * candidate is its wrench multiplier (W_F x_F = A_F' lambda*): T' W T moves with the wrench
 * held by 2 lambda*' dy, which gives the certificates their tolerance.
 *
 * G^+: the Gram's eigenvalues below EXACT_RANK_CUT of the largest are zero. Subsets of the
 * jiaolong geometry are exactly dependent (symmetric thrusters): their zero eigenvalues are
 * 1e-32 of the largest in double and about 4e-17 with B rounded to float, the nonzero ones
 * at least (3 % / 450)^2 = 4e-9 (smallest singular value 3 % of the largest, weights
 * scaling them by at most 450 in these tests).
 */
#ifndef MSVCTL_TEST_ALLOC_EXACT_H
#define MSVCTL_TEST_ALLOC_EXACT_H

#include <math.h>
#include <string.h>

#include "alloc_check.h"
#include "check.h"

#define EXACT_RANK_CUT 1e-12
/* the sweeps certify every case in optimised builds, one in EXACT_STRIDE in unoptimised
 * (sanitizer, coverage) builds, where the enumeration runs about 30 times slower and a
 * sweep would pass ctest's 60 s */
#ifdef NDEBUG
#define EXACT_STRIDE 1u
#else
#define EXACT_STRIDE 8u
#endif
#define EXACT_MAX_SETS 6561u /* 3^8 */

typedef struct exact_ln {
    double e;       /* the least error ||S (B T - tau)||^2 */
    double y[6];    /* the optimal wrench S B T* */
    double N;       /* the least T' W T among the minimisers (the band) */
    double lam[6];  /* the optimum's wrench multiplier */
    double T[MSV_MAX_THRUSTERS];
    double wsum;    /* max_j sum_i |S_j B_ji| max(|lo_i|, |hi_i|): the wrench's scale */
} exact_ln;

/* G^+ of a symmetric 6 x 6 G by cyclic Jacobi rotations (on a copy: G is not changed) */
static inline void exact_pinv6(double G[6][6], double P[6][6])
{
    double A[6][6], V[6][6], dmax = 0.0;
    unsigned i, j, k, sweep;
    for (i = 0; i < 6u; ++i) {
        for (j = 0; j < 6u; ++j) {
            A[i][j] = G[i][j];
            V[i][j] = (i == j) ? 1.0 : 0.0;
        }
    }
    for (sweep = 0; sweep < 30u; ++sweep) {
        double off = 0.0, tot = 0.0;
        for (i = 0; i < 6u; ++i) {
            for (j = 0; j < 6u; ++j) {
                tot += A[i][j] * A[i][j];
                off += (i != j) ? A[i][j] * A[i][j] : 0.0;
            }
        }
        if (!(off > 1e-34 * tot)) {
            break;
        }
        for (i = 0; i < 5u; ++i) {
            for (j = i + 1u; j < 6u; ++j) {
                double th, t, c, s;
                if (A[i][j] == 0.0) {
                    continue;
                }
                th = (A[j][j] - A[i][i]) / (2.0 * A[i][j]);
                t = ((th >= 0.0) ? 1.0 : -1.0) / (fabs(th) + sqrt(th * th + 1.0));
                c = 1.0 / sqrt(t * t + 1.0);
                s = t * c;
                for (k = 0; k < 6u; ++k) {
                    const double aki = A[k][i], akj = A[k][j];
                    A[k][i] = c * aki - s * akj;
                    A[k][j] = s * aki + c * akj;
                }
                for (k = 0; k < 6u; ++k) {
                    const double aik = A[i][k], ajk = A[j][k];
                    A[i][k] = c * aik - s * ajk;
                    A[j][k] = s * aik + c * ajk;
                }
                for (k = 0; k < 6u; ++k) {
                    const double vki = V[k][i], vkj = V[k][j];
                    V[k][i] = c * vki - s * vkj;
                    V[k][j] = s * vki + c * vkj;
                }
            }
        }
    }
    for (i = 0; i < 6u; ++i) {
        dmax = (fabs(A[i][i]) > dmax) ? fabs(A[i][i]) : dmax;
    }
    for (i = 0; i < 6u; ++i) {
        for (j = 0; j < 6u; ++j) {
            double s = 0.0;
            for (k = 0; k < 6u; ++k) {
                if (A[k][k] > EXACT_RANK_CUT * dmax) {
                    s += V[i][k] * V[j][k] / A[k][k];
                }
            }
            P[i][j] = s;
        }
    }
}

/* max_j sum_i |S_j B_ji| max(|lo_i|, |hi_i|): the scale of the wrench's sums over the box */
static inline double exact_wsum(const msv_alloc *a, const double *lo, const double *hi)
{
    double w = 0.0;
    unsigned i, j;
    for (j = 0; j < 6u; ++j) {
        double s = 0.0;
        for (i = 0; i < a->n; ++i) {
            s += fabs((double)a->wrench_weight[j] * (double)a->B[j][i]) *
                 fmax(fabs(lo[i]), fabs(hi[i]));
        }
        w = fmax(w, s);
    }
    return w;
}

/*
 * The exact optimum of the allocator a's one-level problem (its B, S, W and fault set)
 * for the box lo, hi (per thruster; failed ones 0) and the wrench tau. The band: the
 * wrench rounding per axis of the solver judged, d = EXACT_BAND_EPS EPS wsum (EPS of
 * msv_real: the solver's allowance, 256 EPS of the wrench's sums in alloc.c's lean_lost
 * and exit guard; wsum bounds those sums over the box). n <= 8.
 */
#define EXACT_BAND_EPS 256.0
static inline void exact_least_norm(const msv_alloc *a, const double *lo, const double *hi,
                                    const msv_real tau[6], exact_ln *out)
{
    /* per free set (bit mask): G^+ (6 x 6), computed once; the candidates' e and N */
    static double Pinv[1u << MSV_MAX_THRUSTERS][6][6];
    static double es[EXACT_MAX_SETS], ns[EXACT_MAX_SETS];
    const unsigned n = a->n;
    double A[6][MSV_MAX_THRUSTERS], c2[MSV_MAX_THRUSTERS], b[6], scale = 1.0, e_min = HUGE_VAL, d;
    unsigned i, j, k, m, nsets = 1u, pass, kbest = 0u;
    for (i = 0; i < n; ++i) {
        nsets *= 3u;
        c2[i] = 1.0 / (double)a->weight[i];
        scale = fmax(scale, fmax(fabs(lo[i]), fabs(hi[i])));
        for (j = 0; j < 6u; ++j) {
            A[j][i] = (double)a->wrench_weight[j] * (double)a->B[j][i];
        }
    }
    memset(out, 0, sizeof *out);
    for (j = 0; j < 6u; ++j) {
        b[j] = (double)a->wrench_weight[j] * (double)tau[j];
    }
    out->wsum = exact_wsum(a, lo, hi);
    d = EXACT_BAND_EPS * TEST_EPS * out->wsum;
    for (m = 0; m < (1u << n); ++m) {
        double G[6][6];
        for (j = 0; j < 6u; ++j) {
            for (k = 0; k < 6u; ++k) {
                double s = 0.0;
                for (i = 0; i < n; ++i) {
                    s += (m & (1u << i)) ? c2[i] * A[j][i] * A[k][i] : 0.0;
                }
                G[j][k] = s;
            }
        }
        exact_pinv6(G, Pinv[m]);
    }
    out->N = HUGE_VAL;
    for (pass = 0; pass < 2u; ++pass) {
        /* pass 0: every candidate's e and N, and e*; pass 1: the least N of the band (the
         * candidates within d of y* on every axis are within 6 (2 sqrt(e*) d + d^2)) */
        const double band = 6.0 * (2.0 * sqrt(e_min) * d + d * d);
        for (k = 0; k < nsets; ++k) {
            double x[MSV_MAX_THRUSTERS], r[6], lam[6], e = 0.0, N = 0.0;
            unsigned q = k, free = 0u, ok = 1u;
            if (pass == 1u) {
                if (!(es[k] <= e_min + band) || !(ns[k] < out->N)) {
                    continue;
                }
            }
            for (i = 0; i < n; ++i) {
                const unsigned st = q % 3u;
                q /= 3u;
                if (st == 2u && (a->fault_mask & (1u << i))) {
                    ok = 0u; /* a failed thruster is never free */
                }
                free |= (st == 2u) ? (1u << i) : 0u;
                x[i] = (st == 0u) ? lo[i] : ((st == 1u) ? hi[i] : 0.0);
            }
            if (!ok) {
                es[k] = HUGE_VAL;
                ns[k] = HUGE_VAL;
                continue;
            }
            for (j = 0; j < 6u; ++j) {
                double s = b[j];
                for (i = 0; i < n; ++i) {
                    s -= A[j][i] * x[i];
                }
                r[j] = s;
            }
            for (j = 0; j < 6u; ++j) {
                double s = 0.0;
                for (i = 0; i < 6u; ++i) {
                    s += Pinv[free][j][i] * r[i];
                }
                lam[j] = s;
            }
            for (i = 0; i < n; ++i) {
                if (free & (1u << i)) {
                    double s = 0.0;
                    for (j = 0; j < 6u; ++j) {
                        s += A[j][i] * lam[j];
                    }
                    x[i] = c2[i] * s;
                    if (x[i] < lo[i] - 1e-9 * scale || x[i] > hi[i] + 1e-9 * scale) {
                        ok = 0u;
                    }
                    x[i] = fmin(fmax(x[i], lo[i]), hi[i]);
                }
            }
            for (j = 0; j < 6u; ++j) {
                double s = 0.0;
                for (i = 0; i < n; ++i) {
                    s += A[j][i] * x[i];
                }
                if (pass == 0u) {
                    e += (s - b[j]) * (s - b[j]);
                } else if (!(fabs(s - out->y[j]) <= d)) {
                    ok = 0u; /* not within d of the optimal wrench */
                }
                r[j] = s;
            }
            for (i = 0; i < n; ++i) {
                N += (double)a->weight[i] * x[i] * x[i];
            }
            if (pass == 0u) {
                es[k] = ok ? e : HUGE_VAL;
                ns[k] = N;
                kbest = (ok && e < e_min) ? k : kbest;
                if (ok && e < e_min) {
                    e_min = e;
                    for (j = 0; j < 6u; ++j) {
                        out->y[j] = r[j];
                    }
                }
            } else if (ok || k == kbest) {
                out->N = N;
                for (j = 0; j < 6u; ++j) {
                    out->lam[j] = lam[j];
                }
                for (i = 0; i < n; ++i) {
                    out->T[i] = x[i];
                }
            }
        }
    }
    out->e = e_min;
}

/* the band d of exact_least_norm */
static inline double exact_band(const exact_ln *x)
{
    return EXACT_BAND_EPS * TEST_EPS * x->wsum;
}

/*
 * The least-norm certificate's relative tolerance on T' W T after `steps` iterations of the
 * solver: the least norm with the wrench y held moves by d(T' W T) = 2 lambda' dy, and
 * each step of the solver may move y by its band d per axis (lean_lost accepts a step
 * whose error stays within the rounding of d), so |dy_j| <= steps d and the tolerance is
 * 2 steps d sum_j |lambda_j| / N*; plus the oracle's own rounding, 1e-7 (its Gram's
 * condition, at most 1 / 4e-9 = 2.5e8, times DBL_EPS = 2.2e-16: 5.5e-8).
 */
static inline double exact_norm_tol(const exact_ln *x, unsigned steps)
{
    double s = 0.0;
    unsigned j;
    for (j = 0; j < 6u; ++j) {
        s += fabs(x->lam[j]);
    }
    return 2.0 * (double)(steps > 0u ? steps : 1u) * s * exact_band(x) / fmax(x->N, DBL_MIN) +
           1e-7;
}

/* 1 when T, the solver's result after `steps` iterations, has its wrench within steps d
 * of the optimal wrench y* on every axis and its T' W T is the least norm within
 * exact_norm_tol; *rel: its relative excess over N* */
static inline int exact_certify(const msv_alloc *a, const msv_real *T, const msv_real tau[6],
                                unsigned steps, const exact_ln *x, double *rel)
{
    double N = 0.0, d = (double)(steps > 0u ? steps : 1u) * exact_band(x);
    unsigned i, j;
    int near = 1;
    (void)tau;
    for (j = 0; j < 6u; ++j) {
        double s = 0.0;
        for (i = 0; i < a->n; ++i) {
            s += (double)a->wrench_weight[j] * (double)a->B[j][i] * (double)T[i];
        }
        near &= fabs(s - x->y[j]) <= d;
    }
    for (i = 0; i < a->n; ++i) {
        N += (double)a->weight[i] * (double)T[i] * (double)T[i];
    }
    *rel = (N - x->N) / fmax(x->N, DBL_MIN);
    return near && *rel <= exact_norm_tol(x, steps);
}

/* the certificate of a sweep's one-level result o for the box lo, hi (msv_real, failed
 * thrusters 0): 1 when it passes; a failure is printed with its case (what, k) */
static inline int exact_sweep_ok(const msv_alloc *a, const msv_alloc_out *o,
                                 const msv_real tau[6], const msv_real *lo, const msv_real *hi,
                                 const char *what, unsigned k)
{
    double l[MSV_MAX_THRUSTERS], h[MSV_MAX_THRUSTERS], rel = 0.0;
    exact_ln x;
    unsigned i;
    for (i = 0; i < a->n; ++i) {
        l[i] = (double)lo[i];
        h[i] = (double)hi[i];
    }
    exact_least_norm(a, l, h, tau, &x);
    if (exact_certify(a, o->thrust, tau, o->iterations, &x, &rel)) {
        return 1;
    }
    fprintf(stderr, "%s case %u: not the exact least norm (T'WT %.3g above N* = %.9g, "
            "tolerance %.3g; wrench error %.9g, e* %.9g)\n", what, k, rel, x.N,
            exact_norm_tol(&x, o->iterations), werr2(a, o->thrust, tau), x.e);
    return 0;
}

#endif /* MSVCTL_TEST_ALLOC_EXACT_H */
