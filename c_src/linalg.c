/* msvctl -- fixed-size linear algebra (private). */
#include "msv_internal.h"

int msv_all_finite(const msv_real *x, unsigned n)
{
    /* A finite sum has finite terms: NaN or Inf in a term makes the sum NaN or +-Inf (IEEE
     * arithmetic; -ffast-math, which would break this, is refused in msv_internal.h). Only
     * when the sum is not finite - a term is not, or finite terms overflow - is every term
     * looked at. Five or six additions per six values instead of six tests. */
    msv_real s = MSV_R(0);
    unsigned i = 0;
    for (; i + 6u <= n; i += 6u) {
        s += ((x[i] + x[i + 1u]) + (x[i + 2u] + x[i + 3u])) + (x[i + 4u] + x[i + 5u]);
    }
    for (; i < n; ++i) {
        s += x[i];
    }
    if (MSV_ISFINITE(s) != 0) {
        return 1;
    }
    for (i = 0; i < n; ++i) {
        if (!MSV_ISFINITE(x[i])) {
            return 0;
        }
    }
    return 1; /* finite terms whose sum overflowed */
}

void msv_zero(msv_real *x, unsigned n)
{
    unsigned i;
    for (i = 0; i < n; ++i) {
        x[i] = MSV_R(0);
    }
}

void msv_copy(msv_real *dst, const msv_real *src, unsigned n)
{
    unsigned i;
    for (i = 0; i < n; ++i) {
        dst[i] = src[i];
    }
}

void msv_mat6_vec(const msv_real *A, const msv_real x[6], msv_real y[6])
{
    /* x in locals (y may alias neither, but the compiler cannot know), each row summed
     * left to right as the loop sum_j A_ij x_j would */
    const msv_real x0 = x[0], x1 = x[1], x2 = x[2], x3 = x[3], x4 = x[4], x5 = x[5];
    unsigned i;
    for (i = 0; i < 6u; ++i) {
        const msv_real *a = &A[6u * i];
        y[i] = a[0] * x0 + a[1] * x1 + a[2] * x2 + a[3] * x3 + a[4] * x4 + a[5] * x5;
    }
}

void msv_matB_vec(const msv_real *B, unsigned n, const msv_real *T, msv_real y[6])
{
    /* column by column, six running sums: each row still summed in thruster order */
    msv_real s0 = MSV_R(0), s1 = MSV_R(0), s2 = MSV_R(0), s3 = MSV_R(0), s4 = MSV_R(0),
             s5 = MSV_R(0);
    unsigned j;
    for (j = 0; j < n; ++j) {
        const msv_real t = T[j];
        MSV_BT_ADD(B, j, t);
    }
    y[0] = s0;
    y[1] = s1;
    y[2] = s2;
    y[3] = s3;
    y[4] = s4;
    y[5] = s5;
}

int msv_chol6(const msv_real *A, msv_real L[6][6])
{
    unsigned i, j, k;
    msv_real dmax = MSV_R(0);
    for (i = 0; i < 6u; ++i) {
        if (A[7u * i] > dmax) {
            dmax = A[7u * i];
        }
    }
    if (!(dmax > MSV_R(0))) {
        return -1;
    }
    for (i = 0; i < 6u; ++i) {
        for (j = 0; j < 6u; ++j) {
            L[i][j] = MSV_R(0);
        }
    }
    for (j = 0; j < 6u; ++j) {
        msv_real d = A[7u * j];
        for (k = 0; k < j; ++k) {
            d -= L[j][k] * L[j][k];
        }
        /* a pivot at rounding level of the largest diagonal means "not definite" */
        if (!(d > MSV_R(64) * MSV_EPS * dmax)) {
            return -1;
        }
        L[j][j] = MSV_SQRT(d);
        for (i = j + 1u; i < 6u; ++i) {
            msv_real s = A[6u * i + j];
            for (k = 0; k < j; ++k) {
                s -= L[i][k] * L[j][k];
            }
            L[i][j] = s / L[j][j];
        }
    }
    return 0;
}

void msv_chol6_solve(const msv_real *L, const msv_real b[6], msv_real x[6])
{
    msv_real y[6];
    int i, k;
    for (i = 0; i < 6; ++i) {
        msv_real s = b[i];
        for (k = 0; k < i; ++k) {
            s -= L[6 * i + k] * y[k];
        }
        y[i] = s / L[7 * i];
    }
    for (i = 5; i >= 0; --i) {
        msv_real s = y[i];
        for (k = i + 1; k < 6; ++k) {
            s -= L[6 * k + i] * x[k];
        }
        x[i] = s / L[7 * i];
    }
}

void msv_sym6_eig(msv_real A[6][6], msv_real w[6], msv_real V[6][6])
{
    /* in place: A is symmetrised, then rotated to (nearly) diagonal */
    msv_real (*a)[6] = A;
    unsigned i, j, p, q, sweep;
    msv_real norm = MSV_R(0);
    for (i = 0; i < 6u; ++i) {
        for (j = i; j < 6u; ++j) {
            const msv_real s = MSV_R(0.5) * (a[i][j] + a[j][i]);
            a[i][j] = s;
            a[j][i] = s;
        }
    }
    for (i = 0; i < 6u; ++i) {
        for (j = 0; j < 6u; ++j) {
            V[i][j] = (i == j) ? MSV_R(1) : MSV_R(0);
            norm += a[i][j] * a[i][j];
        }
    }
    /* cyclic Jacobi: converges quadratically; 30 sweeps bound the run time */
    for (sweep = 0; sweep < 30u; ++sweep) {
        msv_real off = MSV_R(0);
        for (p = 0; p < 6u; ++p) {
            for (q = p + 1u; q < 6u; ++q) {
                off += a[p][q] * a[p][q];
            }
        }
        if (!(off > MSV_EPS * MSV_EPS * norm)) {
            break;
        }
        for (p = 0; p < 5u; ++p) {
            for (q = p + 1u; q < 6u; ++q) {
                msv_real apq = a[p][q];
                msv_real theta, t, c, s;
                unsigned k;
                if (apq == MSV_R(0)) {
                    continue;
                }
                theta = (a[q][q] - a[p][p]) / (MSV_R(2) * apq);
                t = MSV_R(1) / (MSV_FABS(theta) + MSV_SQRT(theta * theta + MSV_R(1)));
                if (theta < MSV_R(0)) {
                    t = -t;
                }
                c = MSV_R(1) / MSV_SQRT(t * t + MSV_R(1));
                s = t * c;
                for (k = 0; k < 6u; ++k) {
                    msv_real akp = a[k][p], akq = a[k][q];
                    a[k][p] = c * akp - s * akq;
                    a[k][q] = s * akp + c * akq;
                }
                for (k = 0; k < 6u; ++k) {
                    msv_real apk = a[p][k], aqk = a[q][k];
                    a[p][k] = c * apk - s * aqk;
                    a[q][k] = s * apk + c * aqk;
                }
                for (k = 0; k < 6u; ++k) {
                    msv_real vkp = V[k][p], vkq = V[k][q];
                    V[k][p] = c * vkp - s * vkq;
                    V[k][q] = s * vkp + c * vkq;
                }
            }
        }
    }
    for (i = 0; i < 6u; ++i) {
        w[i] = a[i][i];
    }
}

void msv_cross(const msv_real a[3], const msv_real b[3], msv_real c[3])
{
    c[0] = a[1] * b[2] - a[2] * b[1];
    c[1] = a[2] * b[0] - a[0] * b[2];
    c[2] = a[0] * b[1] - a[1] * b[0];
}

msv_real msv_wrap_turns(msv_real a)
{
    /* several turns (or NaN, which stays NaN): libm's exact argument reduction */
    return MSV_ATAN2(MSV_SIN(a), MSV_COS(a));
}

void msv_sincos(msv_real x, msv_real *s, msv_real *c)
{
#ifdef MSV_USE_FLOAT
    /* x = k pi/2 + r, |r| <= pi/4 (a little more: q's rounding): pi/2 in four parts of
     * 8, 11, 11 and 24 bits (Cody and Waite), so that k P1, k P2 and k P3 are exact for
     * |k| < 2^13 and the first three subtractions nearly so; then sin r and cos r by
     * polynomials in r^2 fitted to the relative error on |r| <= 1.0003 pi/4 (sin 0.7,
     * cos 1.2 ulp) and the quadrant k mod 4; within pi/4, r = x (k = 0, the same result
     * as reducing). Float libm's sinf and cosf each reduce the argument again (three
     * angles beyond pi/4: about 400 M4F instructions, these about 210). */
    const float ax = MSV_FABS(x);
    if (ax <= MSV_R(1024)) {
        int k = 0;
        float r = x, z;
        if (ax > 0x1.921fb4p-1f) { /* beyond pi/4 (rounded down): reduce */
            const float q = x * 0.636619772f; /* 2 / pi */
            float kf;
            k = (int)(q + ((q >= 0.0f) ? 0.5f : -0.5f));
            kf = (float)k;
            r = (((x - kf * 0x1.92p0f) - kf * 0x1.fb4p-12f) - kf * 0x1.444p-24f) -
                kf * 0x1.68c234p-39f;
        }
        z = r * r;
        const float sr =
            r + r * z * (-0x1.555546p-3f + z * (0x1.110738p-7f + z * -0x1.9942d2p-13f));
        const float cr = (1.0f - 0.5f * z) +
                         z * z * (0x1.55554ap-5f + z * (-0x1.6c0c30p-10f + z * 0x1.99eaa4p-16f));
        switch ((unsigned)k & 3u) {
        case 0u:
            *s = sr;
            *c = cr;
            break;
        case 1u:
            *s = cr;
            *c = -sr;
            break;
        case 2u:
            *s = -sr;
            *c = -cr;
            break;
        default:
            *s = -cr;
            *c = sr;
            break;
        }
        return;
    }
#endif
    *s = MSV_SIN(x);
    *c = MSV_COS(x);
}

void msv_sym6_pack(const msv_real *A, msv_real P[MSV_SYM6])
{
    unsigned i, j, k = 0;
    for (i = 0; i < 6u; ++i) {
        for (j = i; j < 6u; ++j) {
            P[k++] = A[6u * i + j];
        }
    }
}

