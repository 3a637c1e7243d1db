/*
 * Tiny test harness for the msvctl C tests (no framework): CHECK macros count
 * failures and print file:line with the values; main() returns check_report().
 * Tolerances are written in units of the build's machine epsilon (TEST_EPS), so
 * the same test is meaningful in the double and the float build.
 */
#ifndef MSVCTL_TEST_CHECK_H
#define MSVCTL_TEST_CHECK_H

#include <float.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "msvctl/msvctl.h"

/* Machine epsilon of msv_real. */
#define TEST_EPS ((double)(sizeof(msv_real) == sizeof(float) ? FLT_EPSILON : DBL_EPSILON))
#define TEST_PI 3.14159265358979323846
#define R(x) ((msv_real)(x))

static int check_failures = 0;
static int check_count = 0;

#define CHECK(cond)                                                                   \
    do {                                                                              \
        ++check_count;                                                                \
        if (!(cond)) {                                                                \
            ++check_failures;                                                         \
            fprintf(stderr, "%s:%d: CHECK(%s) failed\n", __FILE__, __LINE__, #cond);  \
        }                                                                             \
    } while (0)

/* |got - want| <= tol, with both values printed on failure (NaN fails). */
#define CHECK_NEAR(got, want, tol)                                                    \
    do {                                                                              \
        double got_ = (double)(got), want_ = (double)(want), tol_ = (double)(tol);    \
        ++check_count;                                                                \
        if (!(fabs(got_ - want_) <= tol_)) {                                          \
            ++check_failures;                                                         \
            fprintf(stderr, "%s:%d: %s = %.17g, expected %s = %.17g (tol %.3g)\n",    \
                    __FILE__, __LINE__, #got, got_, #want, want_, tol_);              \
        }                                                                             \
    } while (0)

#define CHECK_STATUS(expr, want)                                                      \
    do {                                                                              \
        msv_status got_st_ = (expr);                                                  \
        ++check_count;                                                                \
        if (got_st_ != (want)) {                                                      \
            ++check_failures;                                                         \
            fprintf(stderr, "%s:%d: %s returned %d (%s), expected %s\n", __FILE__,    \
                    __LINE__, #expr, (int)got_st_, msv_status_str(got_st_), #want);   \
        }                                                                             \
    } while (0)

/* Prints the summary; returns the process exit code. */
static inline int check_report(const char *name)
{
    printf("%s: %d checks, %d failed (msv_real = %s)\n", name, check_count, check_failures,
           sizeof(msv_real) == sizeof(float) ? "float" : "double");
    return check_failures == 0 ? 0 : 1;
}

/* Deterministic pseudo-random numbers in [lo, hi) (64-bit LCG, Knuth's MMIX constants). */
typedef struct test_rng {
    unsigned long long s;
} test_rng;

static inline double test_uniform(test_rng *g, double lo, double hi)
{
    g->s = g->s * 6364136223846793005ULL + 1442695040888963407ULL;
    return lo + (hi - lo) * (double)(g->s >> 11) / 9007199254740992.0; /* 2^53 */
}

static inline void test_fill(test_rng *g, msv_real *x, unsigned n, double lo, double hi)
{
    unsigned i;
    for (i = 0; i < n; ++i) {
        x[i] = R(test_uniform(g, lo, hi));
    }
}

/* Largest |a_i| (for relative tolerances). */
static inline double test_maxabs(const msv_real *a, unsigned n)
{
    double m = 0.0;
    unsigned i;
    for (i = 0; i < n; ++i) {
        if (fabs((double)a[i]) > m) {
            m = fabs((double)a[i]);
        }
    }
    return m;
}

/* Solves the dense n x n system A x = b in double (Gaussian elimination with partial
 * pivoting; A and b are overwritten). Independent of the library's own solvers. */
static inline int test_solve(double *A, double *b, double *x, unsigned n)
{
    unsigned i, j, k;
    for (k = 0; k < n; ++k) {
        unsigned p = k;
        for (i = k + 1; i < n; ++i) {
            if (fabs(A[i * n + k]) > fabs(A[p * n + k])) {
                p = i;
            }
        }
        if (A[p * n + k] == 0.0) {
            return -1;
        }
        if (p != k) {
            for (j = 0; j < n; ++j) {
                double t = A[k * n + j];
                A[k * n + j] = A[p * n + j];
                A[p * n + j] = t;
            }
            {
                double t = b[k];
                b[k] = b[p];
                b[p] = t;
            }
        }
        for (i = k + 1; i < n; ++i) {
            double f = A[i * n + k] / A[k * n + k];
            for (j = k; j < n; ++j) {
                A[i * n + j] -= f * A[k * n + j];
            }
            b[i] -= f * b[k];
        }
    }
    for (i = n; i-- > 0;) {
        double s = b[i];
        for (j = i + 1; j < n; ++j) {
            s -= A[i * n + j] * x[j];
        }
        x[i] = s / A[i * n + i];
    }
    return 0;
}

#endif /* MSVCTL_TEST_CHECK_H */
