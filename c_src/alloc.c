/*
 * msvctl -- thruster effectiveness matrix and allocation: weighted pseudo-inverse,
 * and under limits the box-constrained (lexicographic) least-squares optimum by a
 * primal active-set method. Derivation and costs: docs/allocation.md.
 */
#include <stddef.h>
#include <string.h>

#include "msvctl/alloc.h"
#include "msv_internal.h"

#define NM MSV_MAX_THRUSTERS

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

/* column i of B: the unit direction u and the moment r x u */
static msv_status thruster_column(const msv_vehicle *veh, unsigned i, msv_real col[6])
{
    const msv_real *d = veh->thruster_dir[i];
    msv_real len;
    unsigned j;
    if (!msv_all_finite(d, 3) || !msv_all_finite(veh->thruster_pos[i], 3)) {
        return MSV_E_NONFINITE;
    }
    len = MSV_SQRT(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    if (!(len > MSV_R(1e-6))) {
        return MSV_E_DIRECTION;
    }
    for (j = 0; j < 3; ++j) {
        col[j] = d[j] / len;
    }
    msv_cross(veh->thruster_pos[i], col, &col[3]);
    return MSV_OK;
}

msv_status msv_thruster_matrix(const msv_vehicle *veh, msv_real B[6][MSV_MAX_THRUSTERS])
{
    unsigned i, j;
    if (veh == NULL || B == NULL) {
        return MSV_E_NULL;
    }
    if (veh->n_thrusters < 1u || veh->n_thrusters > (unsigned)MSV_MAX_THRUSTERS) {
        return MSV_E_DIM;
    }
    for (j = 0; j < 6; ++j) {
        for (i = 0; i < MSV_MAX_THRUSTERS; ++i) {
            B[j][i] = MSV_R(0);
        }
    }
    for (i = 0; i < veh->n_thrusters; ++i) {
        msv_real col[6];
        const msv_status st = thruster_column(veh, i, col);
        if (st != MSV_OK) {
            return st;
        }
        for (j = 0; j < 6; ++j) {
            B[j][i] = col[j];
        }
    }
    return MSV_OK;
}

static unsigned all_mask(unsigned n)
{
    return (n >= 32u) ? 0xFFFFFFFFu : ((1u << n) - 1u);
}

/*
 * Weighted minimum-norm pseudo-inverse of S B over the thrusters in `use`, times S:
 * pinv = W^-1 B' S (S B W^-1 B' S)^+ S (B_W^+ itself for S = I). Returns the rank.
 */
static unsigned pinv_subset(const msv_real *B, const msv_real *sc, const msv_real *weight,
                            unsigned n, unsigned use, msv_real pinv[MSV_MAX_THRUSTERS][6])
{
    msv_real A[6][6], V[6][6], w[6];
    msv_real wmax = MSV_R(0);
    unsigned i, j, k, rank = 0;
    for (i = 0; i < 6; ++i) {
        for (j = 0; j < 6; ++j) {
            msv_real s = MSV_R(0);
            for (k = 0; k < n; ++k) {
                if (use & (1u << k)) {
                    s += (sc[i] * B[MSV_MAX_THRUSTERS * i + k]) *
                         (sc[j] * B[MSV_MAX_THRUSTERS * j + k]) / weight[k];
                }
            }
            A[i][j] = s;
        }
    }
    msv_sym6_eig(A, w, V);
    for (i = 0; i < 6; ++i) {
        if (w[i] > wmax) {
            wmax = w[i];
        }
    }
    for (k = 0; k < 6; ++k) {
        if (wmax > MSV_R(0) && w[k] > MSV_RANK_RTOL * wmax) {
            ++rank;
            w[k] = MSV_R(1) / w[k];
        } else {
            w[k] = MSV_R(0);
        }
    }
    /* A = V w V' (the Gram's pseudo-inverse), in place */
    for (i = 0; i < 6; ++i) {
        for (j = 0; j < 6; ++j) {
            msv_real s = MSV_R(0);
            for (k = 0; k < 6; ++k) {
                s += V[i][k] * w[k] * V[j][k];
            }
            A[i][j] = s;
        }
    }
    for (k = 0; k < MSV_MAX_THRUSTERS; ++k) {
        for (j = 0; j < 6; ++j) {
            msv_real s = MSV_R(0);
            if (k < n && (use & (1u << k))) {
                for (i = 0; i < 6; ++i) {
                    s += (sc[i] * B[MSV_MAX_THRUSTERS * i + k]) * A[i][j];
                }
                s /= weight[k];
            }
            pinv[k][j] = s * sc[j];
        }
    }
    return rank;
}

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

typedef struct lsq_prob {
    lsq_rows r;
    msv_real c[NM];               /* r.c */
    const msv_real *lo, *hi;      /* the box (a->n values) */
    msv_real st[6];               /* S tau */
    msv_real tol_x, tol_g;        /* step (relative to the thrust scale) and multiplier
                                   * tolerances */
    msv_real tol_n;               /* the least-norm level's tol_g */
    msv_real scale;               /* thrust scale: the largest finite bound */
    msv_real wscale;              /* wrench per unit thrust: 6 max|S B W^-1/2| max(W^1/2) */
    unsigned max_iter;            /* iteration budget per level */
} lsq_prob;

/* the lean path's packed Cholesky (defined with it, below) */
static MSV_NOINLINE unsigned pchol(msv_real *P, unsigned m, msv_real rel_own, msv_real rel_max);
static MSV_NOINLINE unsigned pchol6(msv_real *P, msv_real rel_own, msv_real rel_max);
static void pchol_solve(const msv_real *L, unsigned m, unsigned dropped, msv_real *z);
static void pchol_solve6(const msv_real *L, unsigned dropped, msv_real *z);

/* packed lower triangle of the level solves: row i starts at PK(i) */
#define PK(i) ((i) * ((i) + 1u) / 2u)
/* rank decisions of a level's row Gram: a row depends on the earlier ones when the squared
 * sine of its angle to them is below MSV_RANK_RTOL, or its norm is below EPS of the
 * largest (as the lean path decides) */
#define LVL_OWN MSV_RANK_RTOL
#define LVL_MAX (MSV_EPS * MSV_EPS)

/* Sb_ji = (S B W^-1/2)_ji, 0 for a failed thruster (the product in the order it was
 * always formed) */
static msv_real sb_at(const lsq_rows *p, unsigned j, unsigned i)
{
    return (p->healthy & (1u << i)) ? p->a->wrench_weight[j] * p->a->B[j][i] * p->c[i]
                                    : MSV_R(0);
}

/* the axes of rmask then those of lmask, in ascending order: positions -> axes; returns
 * the count, *nh (may be NULL) that of rmask */
static unsigned level_rows(unsigned rmask, unsigned lmask, unsigned char ax[6], unsigned *nh)
{
    unsigned j, m = 0u;
    for (j = 0; j < 6u; ++j) {
        if (rmask & (1u << j)) {
            ax[m++] = (unsigned char)j;
        }
    }
    if (nh != NULL) {
        *nh = m;
    }
    for (j = 0; j < 6u; ++j) {
        if ((lmask & ~rmask) & (1u << j)) {
            ax[m++] = (unsigned char)j;
        }
    }
    return m;
}

/* rows_gram for all six rows in axis order, the 21 sums in registers (rows_factor6 factors
 * it by the written-out pchol6): the same operations in the same order (a failed
 * thruster's column, 0, only adds zeros there), for the rows of the least-norm levels and
 * of the lean path's KKT test */
static MSV_NOINLINE void rows_gram6(const lsq_rows *p, unsigned U, msv_real G[21])
{
    const msv_real *B = &p->a->B[0][0], *S = p->a->wrench_weight;
    msv_real g00 = 0, g10 = 0, g11 = 0, g20 = 0, g21 = 0, g22 = 0, g30 = 0, g31 = 0, g32 = 0,
             g33 = 0, g40 = 0, g41 = 0, g42 = 0, g43 = 0, g44 = 0, g50 = 0, g51 = 0, g52 = 0,
             g53 = 0, g54 = 0, g55 = 0;
    unsigned i;
    for (i = 0; i < p->n; ++i) {
        if (U & p->healthy & (1u << i)) {
            const msv_real c = p->c[i];
            const msv_real v0 = S[0] * B[i] * c, v1 = S[1] * B[NM + i] * c,
                           v2 = S[2] * B[2u * NM + i] * c, v3 = S[3] * B[3u * NM + i] * c,
                           v4 = S[4] * B[4u * NM + i] * c, v5 = S[5] * B[5u * NM + i] * c;
            g00 += v0 * v0;
            g10 += v1 * v0;
            g11 += v1 * v1;
            g20 += v2 * v0;
            g21 += v2 * v1;
            g22 += v2 * v2;
            g30 += v3 * v0;
            g31 += v3 * v1;
            g32 += v3 * v2;
            g33 += v3 * v3;
            g40 += v4 * v0;
            g41 += v4 * v1;
            g42 += v4 * v2;
            g43 += v4 * v3;
            g44 += v4 * v4;
            g50 += v5 * v0;
            g51 += v5 * v1;
            g52 += v5 * v2;
            g53 += v5 * v3;
            g54 += v5 * v4;
            g55 += v5 * v5;
        }
    }
    G[0] = g00;
    G[1] = g10;
    G[2] = g11;
    G[3] = g20;
    G[4] = g21;
    G[5] = g22;
    G[6] = g30;
    G[7] = g31;
    G[8] = g32;
    G[9] = g33;
    G[10] = g40;
    G[11] = g41;
    G[12] = g42;
    G[13] = g43;
    G[14] = g44;
    G[15] = g50;
    G[16] = g51;
    G[17] = g52;
    G[18] = g53;
    G[19] = g54;
    G[20] = g55;
}

/* the Gram and its factor in two calls from the caller's frame: the stack holds one of the
 * two frames at a time, not both */
static MSV_INLINE unsigned rows_factor6(const lsq_rows *p, unsigned U, msv_real G[21])
{
    rows_gram6(p, U, G);
    return pchol6(G, LVL_OWN, LVL_MAX);
}

/* the packed Gram of the rows ax[0 .. m-1] of Sb over the columns U (v: 6 values of the
 * caller's scratch, for a column; rows_factor factors it in place by pchol) */
static MSV_NOINLINE void rows_gram(const lsq_rows *p, const unsigned char *ax, unsigned m,
                                   unsigned U, msv_real G[21], msv_real v[6])
{
    unsigned r, s, i;
    for (r = 0; r < 21u; ++r) {
        G[r] = MSV_R(0);
    }
    /* column by column (each entry still sums over i in ascending order) */
    for (i = 0; i < p->n; ++i) {
        if (!(U & (1u << i))) {
            continue;
        }
        for (r = 0; r < m; ++r) {
            v[r] = sb_at(p, ax[r], i);
        }
        for (r = 0; r < m; ++r) {
            for (s = 0; s <= r; ++s) {
                G[PK(r) + s] += v[r] * v[s];
            }
        }
    }
}

/* rows_gram and its factor (two calls from the caller's frame, as rows_factor6); v: 6 values
 * of scratch; returns the dependent rows (positions) */
static MSV_INLINE unsigned rows_factor(const lsq_rows *p, const unsigned char *ax, unsigned m,
                                       unsigned U, msv_real G[21], msv_real v[6])
{
    rows_gram(p, ax, m, U, G, v);
    return pchol(G, m, LVL_OWN, LVL_MAX);
}

/* whether ax[0 .. m-1] is all six axes in order (the rows of the KKT tests) */
static int rows_all(const unsigned char *ax, unsigned m)
{
    unsigned r;
    for (r = 0; r < m; ++r) {
        if (ax[r] != r) {
            return 0;
        }
    }
    return m == 6u;
}

/* rows_mul over all six rows: the same products (sb_at's, ((S_j B_ji) c_i) v_i: U is
 * within the healthy thrusters at every call) summed in the same order, the six sums in
 * registers */
static MSV_NOINLINE void rows_mul6(const lsq_rows *p, unsigned U, const msv_real *v,
                                   msv_real y[6])
{
    const msv_real *B = &p->a->B[0][0], *S = p->a->wrench_weight;
    msv_real y0 = 0, y1 = 0, y2 = 0, y3 = 0, y4 = 0, y5 = 0;
    unsigned i;
    for (i = 0; i < p->n; ++i) {
        msv_real vi, c;
        if (!(U & (1u << i))) {
            continue;
        }
        vi = v[i];
        c = p->c[i];
        y0 += S[0] * B[i] * c * vi;
        y1 += S[1] * B[NM + i] * c * vi;
        y2 += S[2] * B[2u * NM + i] * c * vi;
        y3 += S[3] * B[3u * NM + i] * c * vi;
        y4 += S[4] * B[4u * NM + i] * c * vi;
        y5 += S[5] * B[5u * NM + i] * c * vi;
    }
    y[0] = y0;
    y[1] = y1;
    y[2] = y2;
    y[3] = y3;
    y[4] = y4;
    y[5] = y5;
}

/* y_r = sum over U of Sb_(ax r) i v_i */
static void rows_mul(const lsq_rows *p, const unsigned char *ax, unsigned m, unsigned U,
                     const msv_real *v, msv_real y[6])
{
    unsigned r, i;
    if (rows_all(ax, m)) {
        rows_mul6(p, U, v, y);
        return;
    }
    for (r = 0; r < m; ++r) {
        y[r] = MSV_R(0);
    }
    /* column by column (each y_r still sums over i in ascending order) */
    for (i = 0; i < p->n; ++i) {
        if (U & (1u << i)) {
            const msv_real vi = v[i];
            for (r = 0; r < m; ++r) {
                y[r] += sb_at(p, ax[r], i) * vi;
            }
        }
    }
}

/* rows_back over all six rows: the same products (sb_at's; U within the healthy) summed in
 * the same order */
static MSV_NOINLINE void rows_back6(const lsq_rows *p, unsigned U, const msv_real *v,
                                    const msv_real z[6], msv_real *out)
{
    const msv_real *B = &p->a->B[0][0], *S = p->a->wrench_weight;
    const msv_real z0 = z[0], z1 = z[1], z2 = z[2], z3 = z[3], z4 = z[4], z5 = z[5];
    unsigned i;
    for (i = 0; i < p->n; ++i) {
        msv_real t = MSV_R(0), c;
        if (!(U & (1u << i))) {
            out[i] = MSV_R(0);
            continue;
        }
        c = p->c[i];
        t += S[0] * B[i] * c * z0;
        t += S[1] * B[NM + i] * c * z1;
        t += S[2] * B[2u * NM + i] * c * z2;
        t += S[3] * B[3u * NM + i] * c * z3;
        t += S[4] * B[4u * NM + i] * c * z4;
        t += S[5] * B[5u * NM + i] * c * z5;
        out[i] = (v != NULL) ? v[i] - t : t;
    }
}

/* out_i = v_i - sum_r Sb_(ax r) i z_r on U (sum_r Sb_(ax r) i z_r when v is NULL), 0
 * outside U; out may be v */
static void rows_back(const lsq_rows *p, const unsigned char *ax, unsigned m, unsigned U,
                      const msv_real *v, const msv_real z[6], msv_real *out)
{
    unsigned r, i;
    if (rows_all(ax, m)) {
        rows_back6(p, U, v, z, out);
        return;
    }
    for (i = 0; i < p->n; ++i) {
        msv_real t = MSV_R(0);
        if (!(U & (1u << i))) {
            out[i] = MSV_R(0);
            continue;
        }
        for (r = 0; r < m; ++r) {
            t += sb_at(p, ax[r], i) * z[r];
        }
        out[i] = (v != NULL) ? v[i] - t : t;
    }
}

/*
 * out = N v, N = D_U - K' (K K')^+ K with K the rows rmask of Sb over the columns U: the
 * projection onto the directions that move only thrusters in U and keep the wrench on the
 * axes of earlier levels (dependent rows of K dropped). out may be v.
 */
static MSV_NOINLINE void null_apply(const lsq_rows *p, unsigned U, unsigned rmask,
                                    const msv_real *v, msv_real *out)
{
    msv_real G[21], z[6];
    unsigned char ax[6];
    const unsigned m = level_rows(rmask, 0u, ax, NULL);
    const unsigned dropped = rows_factor(p, ax, m, U, G, z); /* (z: its scratch first) */
    rows_mul(p, ax, m, U, v, z);
    pchol_solve(G, m, dropped, z);
    rows_back(p, ax, m, U, v, z, out);
}

/*
 * The least-norm step of a level on the free set U: delta = -(Sb_l N)^+ res, N as in
 * null_apply (the least-norm delta that moves only U, keeps the earlier levels' wrench and
 * minimises |res + Sb_l delta|). With the rows A (earlier levels first, then the level) of
 * Sb over U and the independent ones I (pchol), delta = A_I' (A_I A_I')^-1 [0; w], w the
 * change of the level's independent rows: -res_I, or, when some of the level's rows depend
 * on the others (beta_j: their coefficients on the level's independent rows), the least
 * squares min |res_I + w|^2 + sum_j (res_j + beta_j' w)^2. res is indexed by axis. ws: 12
 * values of the caller's scratch. delta goes to dlt[stride i] (added to it when add).
 */
static MSV_NOINLINE void level_dep(const lsq_rows *p, const unsigned char *ax, unsigned m,
                                   unsigned nh, unsigned U, const msv_real G[21],
                                   unsigned dropped, const msv_real res[6], msv_real z[6],
                                   msv_real col[6]);

static MSV_NOINLINE void level_step(const lsq_rows *p, unsigned U, unsigned rmask,
                                    unsigned lmask, const msv_real res[6], msv_real *ws,
                                    msv_real *dlt, unsigned stride, int add)
{
    msv_real G[21];
    msv_real *const z = ws;
    unsigned char ax[6];
    unsigned nh, r, i;
    const unsigned m = level_rows(rmask, lmask, ax, &nh);
    const unsigned dropped = rows_factor(p, ax, m, U, G, z); /* (z: its scratch first) */
    for (r = 0; r < m; ++r) {
        z[r] = (r < nh || (dropped & (1u << r))) ? MSV_R(0) : -res[ax[r]];
    }
    if ((dropped & ~((1u << nh) - 1u)) != 0u) {
        level_dep(p, ax, m, nh, U, G, dropped, res, z, ws + 6);
    }
    pchol_solve(G, m, dropped, z);
    for (i = 0; i < p->n; ++i) {
        msv_real t = MSV_R(0);
        for (r = 0; r < m; ++r) {
            t += sb_at(p, ax[r], i) * z[r];
        }
        t = (U & (1u << i)) ? t : MSV_R(0);
        dlt[stride * i] = add ? dlt[stride * i] + t : t;
    }
}

/* level_step when some of the level's rows (positions above nh in dropped) depend on the
 * others: w (in z, on the level's independent rows) from the normal equations
 * (I + sum_j beta_j beta_j') w = -(res_I + sum_j beta_j res_j) */
static MSV_NOINLINE void level_dep(const lsq_rows *p, const unsigned char *ax, unsigned m,
                                   unsigned nh, unsigned U, const msv_real G[21],
                                   unsigned dropped, const msv_real res[6], msv_real z[6],
                                   msv_real col[6])
{
    msv_real Q[21];
    unsigned r, s, j, i;
    for (r = 0; r < m; ++r) {
        for (s = 0; s <= r; ++s) {
            Q[PK(r) + s] = (r == s) ? MSV_R(1) : MSV_R(0);
        }
    }
    for (j = nh; j < m; ++j) {
        if (!(dropped & (1u << j))) {
            continue;
        }
        /* the coefficients of row j on the independent rows: (A_I A_I')^-1 A_I a_j */
        for (r = 0; r < m; ++r) {
            msv_real t = MSV_R(0);
            for (i = 0; i < p->n; ++i) {
                if (U & (1u << i)) {
                    t += sb_at(p, ax[r], i) * sb_at(p, ax[j], i);
                }
            }
            col[r] = t;
        }
        pchol_solve(G, m, dropped, col);
        for (r = 0; r < nh; ++r) {
            col[r] = MSV_R(0); /* the earlier levels' rows do not move */
        }
        for (r = nh; r < m; ++r) {
            for (s = nh; s <= r; ++s) {
                Q[PK(r) + s] += col[r] * col[s];
            }
            z[r] -= col[r] * res[ax[j]];
        }
    }
    (void)pchol(Q, m, MSV_R(0), MSV_R(0)); /* Q >= I: nothing is dropped */
    pchol_solve(Q, m, 0u, z);
    for (r = 0; r < m; ++r) {
        z[r] = (r < nh || (dropped & (1u << r))) ? MSV_R(0) : z[r];
    }
}

/* res_j = (S (B T - tau))_j on the axes in lmask, 0 elsewhere */
static void level_residual(const lsq_prob *p, const msv_real *x, unsigned lmask, msv_real res[6])
{
    unsigned i, j;
    for (j = 0; j < 6; ++j) {
        msv_real s = MSV_R(0);
        if (lmask & (1u << j)) {
            for (i = 0; i < p->r.n; ++i) {
                s += sb_at(&p->r, j, i) * (x[i] / p->r.c[i]);
            }
            s -= p->st[j];
        }
        res[j] = s;
    }
}

/* the number of set bits */
static unsigned bit_count(unsigned m)
{
    unsigned c = 0u;
    for (; m != 0u; m &= m - 1u) {
        ++c;
    }
    return c;
}

/* rows_factor for kkt_residual: with all six rows (ax is then 0 .. 5) the written-out
 * kernel, the same result */
static MSV_INLINE unsigned kkt_factor(const lsq_rows *p, const unsigned char *ax, unsigned nr,
                                      unsigned U, msv_real G[21], msv_real y[6])
{
    return (nr == 6u) ? rows_factor6(p, U, G) : rows_factor(p, ax, nr, U, G, y);
}

/* pchol_solve for kkt_residual (six rows: the written-out solve, the same result) */
static MSV_INLINE void kkt_solve(const msv_real G[21], unsigned nr, unsigned dropped,
                                 msv_real y[6])
{
    if (nr == 6u) {
        pchol_solve6(G, dropped, y);
    } else {
        pchol_solve(G, nr, dropped, y);
    }
}

/* r = Nh (g - E nu) (kkt_residual's E, F the fixed bounds; G, dropped: the factor of the
 * healthy rows' Gram; y scratch) */
static MSV_INLINE void kkt_project(const lsq_rows *p, const unsigned char *ax, unsigned nr,
                        const msv_real *g, unsigned lo_set, unsigned F, const msv_real *nu,
                        const msv_real G[21], unsigned dropped, msv_real y[6], msv_real *r)
{
    unsigned i;
    for (i = 0; i < p->n; ++i) {
        const msv_real e = (F & (1u << i)) ? ((lo_set & (1u << i)) ? nu[i] : -nu[i])
                                           : MSV_R(0);
        r[i] = g[i] - e;
    }
    rows_mul(p, ax, nr, p->healthy, r, y);
    kkt_solve(G, nr, dropped, y);
    rows_back(p, ax, nr, p->healthy, r, y, r);
}

/*
 * KKT of a level that holds the earlier levels' wrench (rows rmask), where the multipliers
 * of the fixed bounds need not be unique (degenerate vertices: more active constraints
 * than freedom). With Nh the projector onto the directions that keep that wrench (over all
 * healthy thrusters) and E the fixed bounds' inward unit vectors, it solves the
 * non-negative least squares min |Nh (g - E nu)|, nu >= 0 (Lawson-Hanson), and returns
 * r = Nh (g - E nu). r = 0 proves optimality; otherwise -r keeps the wrench, moves every
 * fixed thruster inwards or not at all, and descends: g' (-r) = -|r|^2. nu (n values) is
 * the caller's scratch; returns the fixed bounds whose multiplier is above tol. G: scratch
 * for the packed 6 x 6 Gram factors.
 *
 * Nothing |F| x |F| is formed: Nh v = v - K' (K K')^+ K v through the Cholesky of the 6 x 6
 * row Gram of K (the rows rmask over the healthy thrusters), and the passive set's least
 * squares min |Nh (g - E_P z)| is min over z, y of |g - E_P z - K' y| (|Nh v| = min_y
 * |v - K' y|): the coordinates of P are matched by z, so y is the least squares of the
 * other healthy coordinates C, y = (K_C K_C')^+ K_C g_C (again a 6 x 6 Gram), and
 * z_i = sg_i (g - K' y)_i. It is unique unless K_C has lower rank than K (a combination of
 * the passive bounds lies in the earlier levels' rows): then the new bound depends on the
 * passive ones and is excluded. Both solvers call it: the general one on its later levels
 * (through kkt_general), the lean one at a degenerate vertex of its least-norm level
 * (rmask all six axes, g and r in the scaled coordinates d = W^1/2 T; its vectors and
 * Grams in lean_fac, dead while this runs). V: the caller's g, then nu (NM values each);
 * GG: the caller's scratch for the two Grams G (the passive sets' factors) and Gh (the
 * healthy rows' factor), 21 values each. Few arguments: three on the caller's stack.
 */
static MSV_NOINLINE unsigned kkt_residual(const lsq_rows *p, unsigned rmask, unsigned lo_set,
                                          unsigned hi_set, msv_real tol, msv_real *V,
                                          msv_real *r, msv_real *GG)
{
    const msv_real *const g = V;
    msv_real *const nu = V + NM, *const G = GG, *const Gh = GG + 21;
    msv_real y[6];
    msv_real *const z = r; /* the passive values: r is not needed in the inner loop */
    unsigned char ax[6];
    unsigned i, it, passive = 0u, excluded = 0u; /* thrusters (bits) */
    const unsigned F = (lo_set | hi_set) & p->healthy;
    const unsigned nr = level_rows(rmask, 0u, ax, NULL);
    const unsigned hdrop = kkt_factor(p, ax, nr, p->healthy, Gh, y); /* (y: scratch) */
    const unsigned rank_drop = bit_count(hdrop);
    for (i = 0; i < p->n; ++i) {
        nu[i] = MSV_R(0);
    }
    /* r = Nh (g - E nu), kept for the current nu through the passes */
    kkt_project(p, ax, nr, g, lo_set, F, nu, Gh, hdrop, y, r);
    for (it = 0; it < 3u * NM; ++it) {
        msv_real wbest = tol;
        unsigned jb = NM, inner;
        /* w = E' Nh (g - E nu) */
        for (i = 0; i < p->n; ++i) {
            const msv_real w = (lo_set & (1u << i)) ? r[i] : -r[i];
            if ((F & ~(passive | excluded) & (1u << i)) && w > wbest) {
                wbest = w;
                jb = i;
            }
        }
        if (jb == NM) {
            break;
        }
        passive |= 1u << jb;
        for (inner = 0; inner < NM; ++inner) {
            msv_real alpha = MSV_R(1);
            const unsigned C = p->healthy & ~passive;
            unsigned dropped, k;
            int all_pos = 1;
            dropped = kkt_factor(p, ax, nr, C, G, y); /* (y: scratch) */
            if (bit_count(dropped) > rank_drop) {
                /* the new bound depends on the passive ones: it cannot lower the residual */
                passive &= ~(1u << jb);
                excluded |= 1u << jb;
                inner = NM; /* r again below (nu may have moved) */
                break;
            }
            rows_mul(p, ax, nr, C, g, y);
            kkt_solve(G, nr, dropped, y);
            for (i = 0; i < p->n; ++i) {
                msv_real t = g[i];
                if (!(passive & (1u << i))) {
                    continue;
                }
                for (k = 0; k < nr; ++k) {
                    t -= sb_at(p, ax[k], i) * y[k];
                }
                z[i] = (lo_set & (1u << i)) ? t : -t;
                if (!(z[i] > MSV_R(0))) {
                    const msv_real den = nu[i] - z[i];
                    all_pos = 0;
                    if (den > MSV_R(0) && nu[i] / den < alpha) {
                        alpha = nu[i] / den;
                    }
                }
            }
            if (all_pos) {
                for (i = 0; i < p->n; ++i) {
                    nu[i] = (passive & (1u << i)) ? z[i] : nu[i];
                }
                /* the residual of this least squares is Nh (g - E nu): g_C - K_C' y on C
                 * (K_C (g_C - K_C' y) = 0, and K_C has the rank of K), 0 on the passive
                 * coordinates (matched by nu); no projection through Gh */
                rows_back(p, ax, nr, C, g, y, r);
                break;
            }
            for (i = 0; i < p->n; ++i) {
                if (passive & (1u << i)) {
                    nu[i] += alpha * (z[i] - nu[i]);
                    if (!(nu[i] > MSV_R(0))) {
                        nu[i] = MSV_R(0);
                        passive &= ~(1u << i);
                    }
                }
            }
        }
        if (inner == NM) {
            kkt_project(p, ax, nr, g, lo_set, F, nu, Gh, hdrop, y, r);
        }
    }
    excluded = 0u; /* now: the bounds of positive multiplier */
    for (i = 0; i < p->n; ++i) {
        if ((F & (1u << i)) && nu[i] > tol) {
            excluded |= 1u << i;
        }
    }
    return excluded;
}

/* kkt_residual with its Gram scratch in its own frame (the general solver has none free);
 * V as kkt_residual's */
static MSV_NOINLINE unsigned kkt_general(const lsq_rows *p, unsigned rmask, unsigned lo_set,
                                         unsigned hi_set, msv_real tol, msv_real *V,
                                         msv_real *r)
{
    msv_real GG[42];
    return kkt_residual(p, rmask, lo_set, hi_set, tol, V, r, GG);
}

/*
 * 1 when the step from x_old to x loses the wrench of an earlier level (one of the levels
 * whose axes are in rmask) beyond its rounding, or increases the objective of the level
 * being solved (lmask; a rank decision at the edge of working precision can make a step
 * that does not descend). Each level is tested on its own (a level may not pay for a
 * later one). The wrench's rounding in a step along an exact null
 * direction is about del = 256 EPS max_j sum_i |Sb_ji d_i|, which moves |r|^2 by
 * 2 |r| del + del^2.
 */
static MSV_NOINLINE int held_lost(const lsq_prob *p, unsigned lmask, unsigned rmask,
                                  const msv_real *x_old, const msv_real *x)
{
    msv_real r0[6], r1[6], wabs = MSV_R(0), del;
    unsigned i, j, q;
    for (j = 0; j < 6; ++j) {
        msv_real t = MSV_R(0);
        for (i = 0; i < p->r.n; ++i) {
            const msv_real sji = sb_at(&p->r, j, i);
            t += MSV_FABS(sji * x_old[i] / p->r.c[i]) + MSV_FABS(sji * x[i] / p->r.c[i]);
        }
        wabs = (t > wabs) ? t : wabs;
    }
    del = MSV_R(256) * MSV_EPS * wabs;
    level_residual(p, x_old, ALL_AXES, r0);
    level_residual(p, x, ALL_AXES, r1);
    for (q = 0; q < p->r.a->n_levels; ++q) {
        const unsigned qm = p->r.a->level_mask[q];
        msv_real e0 = MSV_R(0), e1 = MSV_R(0), sc;
        if ((qm & rmask) != qm && qm != lmask) {
            continue; /* neither an earlier level nor this one */
        }
        for (j = 0; j < 6; ++j) {
            if (qm & (1u << j)) {
                e0 += r0[j] * r0[j];
                e1 += r1[j] * r1[j];
            }
        }
        sc = MSV_R(2) * MSV_SQRT(e0) * del + del * del + MSV_R(1e3) * MSV_EPS * e0;
        if (e1 > e0 + sc) {
            return 1;
        }
    }
    return 0;
}

/*
 * One level of the primal active-set method. lmask != 0: minimise ||res_lmask||^2;
 * lmask == 0: minimise the thrust norm. Both keep the wrench on the axes in rmask (the
 * earlier levels) and stay in the box. x must be feasible with the thrusters in *lo_set
 * / *hi_set at their bounds. Returns the iterations used; *sat receives the bounds whose
 * multiplier is positive at the end (they limit this level).
 */
static MSV_INLINE unsigned solve_level(const lsq_prob *p, unsigned lmask, unsigned rmask,
                                       msv_real *x, unsigned *lo_set, unsigned *hi_set,
                                       unsigned *sat, int *capped)
{
    msv_real res[6], dlt[NM], buf[2u * NM];
    /* g and x_old, free while a step is computed: level_step's scratch; g and x_old are the
     * KKT test's g and nu (kkt_residual's V), dlt its r */
    msv_real *const g = buf, *const x_old = buf + NM;
    unsigned it, i, j, no_release = 0u, released = 0u;
    int free_step = 0; /* the last iteration took a full, unblocked step */
    *sat = 0u;
    for (it = 0; it < p->max_iter; ++it) {
        const unsigned F = *lo_set | *hi_set;
        unsigned U = p->r.healthy & ~F;
        msv_real step = MSV_R(0), alpha = MSV_R(1), tmax = MSV_R(1), xs;
        unsigned block = NM;
        int stalled, kkt_step = 0;
        if (lmask != 0u) {
            /* delta = -(Sb_l N)^+ res (least-norm step of the level's LS) */
            level_residual(p, x, lmask, res);
            level_step(&p->r, U, rmask, lmask, res, buf, dlt, 1u, 0);
            for (i = 0; i < p->r.n; ++i) {
                g[i] = MSV_R(0);
                for (j = 0; j < 6; ++j) {
                    g[i] += sb_at(&p->r, j, i) * res[j];
                }
            }
        } else {
            /* least norm: delta = -N d, d = W^1/2 T */
            for (i = 0; i < p->r.n; ++i) {
                g[i] = x[i] / p->r.c[i];
            }
            null_apply(&p->r, U, rmask, g, dlt);
            for (i = 0; i < p->r.n; ++i) {
                dlt[i] = -dlt[i];
            }
        }
        /* after a full step (not blocked) x is the minimiser on this working set: any
         * further step is the rounding of a projector known to working precision */
        stalled = free_step;
        free_step = 0;
        {
            int moves = 0;
            for (i = 0; i < p->r.n; ++i) {
                const msv_real d = p->r.c[i] * dlt[i];
                if ((U & (1u << i)) && MSV_FABS(d) > step) {
                    step = MSV_FABS(d);
                }
                /* a step below the rounding of x itself changes nothing */
                if ((U & (1u << i)) && x[i] + d != x[i]) {
                    moves = 1;
                }
            }
            if (!moves) {
                step = MSV_R(0);
            }
        }
        if (stalled) {
            step = MSV_R(0);
        }
        /* the step's rounding level grows with the thrusts themselves */
        xs = p->scale;
        for (i = 0; i < p->r.n; ++i) {
            xs = (MSV_FABS(x[i]) > xs) ? MSV_FABS(x[i]) : xs;
        }
        if (!(step > p->tol_x * xs)) {
            step = MSV_R(0);
        }
        if (!(step > MSV_R(0)) && rmask != 0u) {
            /* stationary, with the earlier levels' wrench held: the multipliers may be
             * degenerate, so the KKT test is the non-negative least squares of
             * kkt_residual; its residual, if any, is a feasible descent direction */
            msv_real *r = dlt; /* the residual r, replaced by the direction -r below */
            msv_real rmax = MSV_R(0), gmax = MSV_R(0), gd = MSV_R(0);
            msv_real curv = MSV_R(0), f = MSV_R(0);
            const unsigned pos =
                kkt_general(&p->r, rmask, *lo_set, *hi_set, p->tol_g, buf, r);
            for (i = 0; i < p->r.n; ++i) {
                rmax = (MSV_FABS(r[i]) > rmax) ? MSV_FABS(r[i]) : rmax;
                gmax = (MSV_FABS(g[i]) > gmax) ? MSV_FABS(g[i]) : gmax;
            }
            /* a residual at the rounding level of the projected gradient proves nothing */
            if (!(rmax > MSV_R(64) * MSV_EPS * (MSV_R(1) + (msv_real)p->r.n) * gmax)) {
                *sat |= pos;
                return it + 1u;
            }
            released = 0u;
            for (i = 0; i < p->r.n; ++i) {
                /* a fixed thruster moves with the direction when it points inwards by more
                 * than sqrt(EPS) of the direction (exactly it never points out; below that
                 * its share of the descent is nothing, and its rounding would only move the
                 * earlier levels' wrench) */
                const msv_real ri = r[i];
                const msv_real inward = (*lo_set & (1u << i)) ? -ri : ri;
                dlt[i] = -ri;
                if (F & p->r.healthy & (1u << i)) {
                    if (inward > MSV_SQRT(MSV_EPS) * rmax) {
                        released |= 1u << i;
                    } else {
                        dlt[i] = MSV_R(0);
                    }
                }
                gd += g[i] * dlt[i];
            }
            if (lmask != 0u) {
                for (j = 0; j < 6; ++j) {
                    msv_real t = MSV_R(0);
                    if (lmask & (1u << j)) {
                        for (i = 0; i < p->r.n; ++i) {
                            t += sb_at(&p->r, j, i) * dlt[i];
                        }
                    }
                    curv += t * t;
                }
            } else {
                for (i = 0; i < p->r.n; ++i) {
                    curv += dlt[i] * dlt[i];
                }
            }
            /* the level's objective, and the decrease the direction promises: below the
             * objective's rounding it is noise, not a descent */
            if (lmask != 0u) {
                f = (p->wscale * xs) * (p->wscale * xs); /* the wrench's own scale */
                for (j = 0; j < 6; ++j) {
                    f += res[j] * res[j] + ((lmask & (1u << j)) ? p->st[j] * p->st[j] : MSV_R(0));
                }
            } else {
                for (i = 0; i < p->r.n; ++i) {
                    f += g[i] * g[i];
                }
            }
            if (!(gd < MSV_R(0)) || !(curv > MSV_R(0)) ||
                !(gd * gd > MSV_R(2e3) * MSV_EPS * f * curv)) {
                *sat |= pos;
                return it + 1u;
            }
            *lo_set &= ~released;
            *hi_set &= ~released;
            U |= released;
            tmax = -gd / curv; /* the exact minimiser along the direction */
            kkt_step = 1;
            step = rmax;
        } else if (!(step > MSV_R(0))) {
            /* stationary on the working set of the first level: the multipliers of the
             * fixed bounds are the gradient itself; release the most negative (signed) */
            msv_real best = MSV_R(0);
            unsigned pick = NM;
            for (i = 0; i < p->r.n; ++i) {
                msv_real v;
                if (!(F & p->r.healthy & (1u << i))) {
                    continue;
                }
                v = (*lo_set & (1u << i)) ? g[i] : -g[i];
                if (v > p->tol_g) {
                    *sat |= 1u << i;
                }
                if (!(no_release & (1u << i)) && v < -p->tol_g && v < best) {
                    best = v;
                    pick = i;
                }
            }
            if (pick == NM) {
                return it + 1u;
            }
            released = 1u << pick;
            *lo_set &= ~released;
            *hi_set &= ~released;
            *sat = 0u;
            continue;
        }
        /* ratio test: the longest feasible fraction of the step */
        alpha = tmax;
        for (i = 0; i < p->r.n; ++i) {
            msv_real d, a;
            if (!(U & (1u << i))) {
                continue;
            }
            d = p->r.c[i] * dlt[i];
            if (d > MSV_R(0)) {
                a = (p->hi[i] - x[i]) / d;
            } else if (d < MSV_R(0)) {
                a = (p->lo[i] - x[i]) / d;
            } else {
                continue;
            }
            a = (a > MSV_R(0)) ? a : MSV_R(0); /* x a rounding outside its bound: no move */
            if (a < alpha) {
                alpha = a;
                block = i;
            }
        }
        for (i = 0; i < p->r.n; ++i) {
            x_old[i] = x[i];
            if (U & (1u << i)) {
                x[i] += alpha * p->r.c[i] * dlt[i];
                if (x[i] > p->hi[i]) {
                    x[i] = p->hi[i];
                } else if (x[i] < p->lo[i]) {
                    x[i] = p->lo[i];
                }
            }
        }
        if (held_lost(p, lmask, rmask, x_old, x)) {
            /* the earlier levels' wrench must hold and this level's objective may not
             * grow: a step that fails came from a rank decision at the edge of working
             * precision (near-singular free columns), and is undone; the level ends at
             * the last good point */
            msv_copy(x, x_old, p->r.n);
            return it + 1u;
        }
        if (block != NM) {
            if (p->r.c[block] * dlt[block] > MSV_R(0)) {
                x[block] = p->hi[block];
                *hi_set |= 1u << block;
            } else {
                x[block] = p->lo[block];
                *lo_set |= 1u << block;
            }
            /* a bound released and blocked again without progress (a degenerate vertex):
             * keep it fixed until a real step is taken */
            if ((released & (1u << block)) && alpha == MSV_R(0)) {
                no_release |= 1u << block;
            }
            /* thrusters that reached a bound in the same step (ties) are fixed with it, so
             * that no free thruster sits on a bound */
            for (i = 0; i < p->r.n; ++i) {
                if ((U & (1u << i)) && i != block) {
                    if (x[i] >= p->hi[i] - p->tol_x * xs && p->r.c[i] * dlt[i] > MSV_R(0)) {
                        x[i] = p->hi[i];
                        *hi_set |= 1u << i;
                    } else if (x[i] <= p->lo[i] + p->tol_x * xs && p->r.c[i] * dlt[i] < MSV_R(0)) {
                        x[i] = p->lo[i];
                        *lo_set |= 1u << i;
                    }
                }
            }
        }
        if (kkt_step && !(alpha * step > MSV_R(64) * p->tol_x * xs)) {
            return it + 1u; /* the descent direction is blocked at once: optimal to precision */
        }
        if (alpha * step > MSV_R(64) * p->tol_x * xs) {
            /* a real move (not the rounding drift of a degenerate vertex): released
             * bounds may be tried again */
            no_release = 0u;
            released = 0u;
        }
        free_step = (block == NM) && !kkt_step;
    }
    *capped = 1;
    *sat = *lo_set | *hi_set;
    return p->max_iter;
}


/*
 * The unconstrained lexicographic least-norm allocation H (T = H tau) over the healthy
 * thrusters: level by level, d += M^+ (S_l tau - Sb_l d), M = Sb_l N, N the projector onto
 * the freedom the earlier levels leave (level_step, one column of H per axis of tau).
 * With one level this is pinv_subset (bit for bit today's B_W^+ for S = I).
 */
static MSV_NOINLINE void lex_pinv_levels(const msv_alloc *a, unsigned healthy,
                                         msv_real H[NM][6]);

static void lex_pinv(const msv_alloc *a, unsigned healthy, msv_real H[NM][6])
{
    if (a->n_levels <= 1u) {
        (void)pinv_subset(&a->B[0][0], a->wrench_weight, a->weight, a->n, healthy, H);
    } else {
        lex_pinv_levels(a, healthy, H);
    }
}

/* lex_pinv with priorities (in its own frame: the one level never pays for it) */
static MSV_NOINLINE void lex_pinv_levels(const msv_alloc *a, unsigned healthy,
                                         msv_real H[NM][6])
{
    lsq_rows p;
    msv_real ws[12], res[6], c[NM];
    unsigned i, j, k, l;
    memset(&p, 0, sizeof p);
    p.a = a;
    p.n = a->n;
    p.healthy = healthy;
    for (i = 0; i < NM; ++i) {
        c[i] = (i < a->n) ? MSV_R(1) / MSV_SQRT(a->weight[i]) : MSV_R(0);
    }
    p.c = c;
    for (k = 0; k < 6u; ++k) {
        /* column k: tau = e_k */
        unsigned rmask = 0u; /* d (scaled thrust) is built in column k of H */
        for (i = 0; i < NM; ++i) {
            H[i][k] = MSV_R(0);
        }
        for (l = 0; l < a->n_levels; ++l) {
            const unsigned lm = a->level_mask[l];
            for (j = 0; j < 6u; ++j) {
                msv_real s = MSV_R(0);
                if (lm & (1u << j)) {
                    for (i = 0; i < p.n; ++i) {
                        s += sb_at(&p, j, i) * H[i][k];
                    }
                    s -= (j == k) ? a->wrench_weight[j] : MSV_R(0);
                }
                res[j] = s;
            }
            level_step(&p, healthy, rmask, lm, res, ws, &H[0][k], 6u, 1);
            rmask |= lm;
        }
        for (i = 0; i < NM; ++i) {
            H[i][k] = (i < a->n) ? p.c[i] * H[i][k] : MSV_R(0);
        }
    }
}

/*
 * Rank of B (6 x NM, columns beyond n zero) over `healthy` with weights W, and the lost
 * wrench directions (left null space of B_h W^-1/2): rows 0 .. 5 - rank of dirs (may be
 * NULL), the axes that enter them in *axes (may be NULL).
 */
/* the rank of the Gram A (6 x 6) of B_h W^-1/2 and its null space: rows 0 .. 5 - rank of
 * dirs (may be NULL), the axes that enter them in *axes (may be NULL) */
static unsigned gram_rank(msv_real A[6][6], msv_real dirs[6][6], unsigned *axes)
{
    msv_real V[6][6], w[6], wmax = MSV_R(0);
    unsigned i, j, rank = 0u, count = 0u, mask = 0u;
    msv_sym6_eig(A, w, V);
    for (j = 0; j < 6; ++j) {
        wmax = (w[j] > wmax) ? w[j] : wmax;
    }
    if (dirs != NULL) {
        msv_zero(&dirs[0][0], 36);
    }
    for (j = 0; j < 6; ++j) {
        if (wmax > MSV_R(0) && w[j] > MSV_RANK_RTOL * wmax) {
            ++rank;
            continue;
        }
        for (i = 0; i < 6; ++i) {
            if (dirs != NULL) {
                dirs[count][i] = V[i][j];
            }
            /* an axis whose share of a lost direction is above rounding enters it */
            if (MSV_FABS(V[i][j]) > MSV_R(1e3) * MSV_EPS) {
                mask |= 1u << i;
            }
        }
        ++count;
    }
    if (axes != NULL) {
        *axes = mask;
    }
    return rank;
}

/* A += x x' for the column x = b / sqrt(w) (the Gram of B_h W^-1/2, as gram_pinv forms it) */
static void gram_add(msv_real A[6][6], const msv_real b[6], msv_real weight)
{
    const msv_real r = MSV_SQRT(weight);
    unsigned j, k;
    for (j = 0; j < 6; ++j) {
        for (k = j; k < 6; ++k) {
            A[j][k] += (b[j] / r) * (b[k] / r);
            A[k][j] = A[j][k];
        }
    }
}

/* rank of B (row stride NM) over `healthy` with weights W, and the lost directions */
static unsigned lost_directions(const msv_real *B, const msv_real *weight, unsigned n,
                                unsigned healthy, msv_real dirs[6][6], unsigned *axes)
{
    msv_real A[6][6];
    unsigned i, j;
    msv_zero(&A[0][0], 36);
    for (i = 0; i < n; ++i) {
        if (healthy & (1u << i)) {
            msv_real b[6];
            for (j = 0; j < 6; ++j) {
                b[j] = B[NM * j + i];
            }
            gram_add(A, b, weight[i]);
        }
    }
    return gram_rank(A, dirs, axes);
}

msv_status msv_alloc_config_default(msv_alloc_config *cfg)
{
    unsigned i;
    if (cfg == NULL) {
        return MSV_E_NULL;
    }
    memset(cfg, 0, sizeof *cfg);
    for (i = 0; i < NM; ++i) {
        cfg->weight[i] = MSV_R(1);
        cfg->rate_limit[i] = MSV_R(0);
    }
    for (i = 0; i < 6; ++i) {
        cfg->wrench_weight[i] = MSV_R(1);
        cfg->priority[i] = 0u;
    }
    return MSV_OK;
}

/* init's geometry check (in its own frame, nothing written): B from the vehicle, and with
 * weights (may be NULL: not yet) MSV_E_RANK unless B W^-1/2 has full row rank */
static MSV_NOINLINE msv_status init_geometry(const msv_vehicle *veh, const msv_real *weight)
{
    msv_real A[6][6];
    unsigned i;
    if (veh->n_thrusters < 1u || veh->n_thrusters > (unsigned)MSV_MAX_THRUSTERS) {
        return MSV_E_DIM;
    }
    msv_zero(&A[0][0], 36);
    for (i = 0; i < veh->n_thrusters; ++i) {
        msv_real col[6];
        const msv_status st = thruster_column(veh, i, col);
        if (st != MSV_OK) {
            return st;
        }
        if (weight != NULL) {
            gram_add(A, col, weight[i]);
        }
    }
    if (weight == NULL) {
        return MSV_OK;
    }
    return (gram_rank(A, NULL, NULL) < 6u) ? MSV_E_RANK : MSV_OK;
}

/* the settings of cfg, or with cfg NULL those of msv_alloc_config_default (read in place:
 * init never copies a whole config onto the stack) */
static msv_real cfg_weight(const msv_alloc_config *cfg, unsigned i)
{
    return (cfg != NULL) ? cfg->weight[i] : MSV_R(1);
}

static msv_real cfg_wrench(const msv_alloc_config *cfg, unsigned j)
{
    return (cfg != NULL) ? cfg->wrench_weight[j] : MSV_R(1);
}

static msv_real cfg_rate(const msv_alloc_config *cfg, unsigned i)
{
    return (cfg != NULL) ? cfg->rate_limit[i] : MSV_R(0);
}

static unsigned cfg_priority(const msv_alloc_config *cfg, unsigned j)
{
    return (cfg != NULL) ? cfg->priority[j] : 0u;
}

static void fault_tols(msv_alloc *a, unsigned healthy);

static msv_status alloc_init_cfg(msv_alloc *a, const msv_vehicle *veh,
                                 const msv_alloc_config *cfg)
{
    const unsigned method = (cfg != NULL) ? cfg->method : (unsigned)MSV_ALLOC_OPTIMAL;
    const unsigned max_iter = (cfg != NULL) ? cfg->max_iter : 0u;
    msv_real weight[NM];
    unsigned char masks[6];
    msv_status st;
    unsigned i, l, n, n_levels = 0u;
    int use_rate = 0;
    /* everything is validated before *a is written */
    st = init_geometry(veh, NULL);
    if (st != MSV_OK) {
        return st;
    }
    n = veh->n_thrusters;
    if (cfg != NULL && (!msv_all_finite(cfg->weight, n) ||
                        !msv_all_finite(cfg->wrench_weight, 6) ||
                        !msv_all_finite(cfg->rate_limit, n))) {
        return MSV_E_NONFINITE;
    }
    for (i = 0; i < 6; ++i) {
        if (!(cfg_wrench(cfg, i) > MSV_R(0)) || cfg_priority(cfg, i) > 5u ||
            method > (unsigned)MSV_ALLOC_CLIP || max_iter > (unsigned)MSV_ALLOC_LEVEL_ITER) {
            return MSV_E_PARAM;
        }
    }
    for (i = 0; i < NM; ++i) {
        weight[i] = (i < n) ? cfg_weight(cfg, i) : MSV_R(1);
        if (i < n) {
            if (!(weight[i] > MSV_R(0)) || cfg_rate(cfg, i) < MSV_R(0)) {
                return MSV_E_PARAM;
            }
            use_rate |= cfg_rate(cfg, i) > MSV_R(0);
            if (veh->use_limits) {
                if (!MSV_ISFINITE(veh->thrust_min[i]) || !MSV_ISFINITE(veh->thrust_max[i])) {
                    return MSV_E_NONFINITE;
                }
                if (veh->thrust_min[i] > MSV_R(0) || veh->thrust_max[i] < MSV_R(0) ||
                    !(veh->thrust_min[i] < veh->thrust_max[i])) {
                    return MSV_E_LIMITS;
                }
            }
        }
    }
    st = init_geometry(veh, weight);
    if (st != MSV_OK) {
        return st;
    }
    /* the distinct priorities in ascending order, each with its axes */
    for (l = 0; l < 6u; ++l) {
        unsigned m = 0u;
        for (i = 0; i < 6; ++i) {
            if (cfg_priority(cfg, i) == l) {
                m |= 1u << i;
            }
        }
        if (m != 0u) {
            masks[n_levels++] = (unsigned char)m;
        }
    }
    /* valid: written in place */
    memset(a, 0, sizeof *a); /* padding too: copies of the object compare bytewise */
    (void)msv_thruster_matrix(veh, a->B);
    a->n = (unsigned char)n;
    a->use_limits = veh->use_limits ? 1u : 0u;
    a->use_rate = use_rate ? 1u : 0u;
    a->method = (unsigned char)method;
    a->max_iter = (unsigned char)((max_iter == 0u) ? (unsigned)MSV_ALLOC_LEVEL_ITER : max_iter);
    for (i = 0; i < 6; ++i) {
        a->wrench_weight[i] = cfg_wrench(cfg, i);
        a->priority[i] = (unsigned char)cfg_priority(cfg, i);
        a->level_mask[i] = (i < n_levels) ? masks[i] : 0u;
    }
    a->n_levels = (unsigned char)n_levels;
    for (i = 0; i < NM; ++i) {
        a->weight[i] = weight[i];
        a->rate_limit[i] = (i < n) ? cfg_rate(cfg, i) : MSV_R(0);
        a->t_min[i] = (i < n) ? veh->thrust_min[i] : MSV_R(0);
        a->t_max[i] = (i < n) ? veh->thrust_max[i] : MSV_R(0);
    }
    a->rank = 6u;
    fault_tols(a, all_mask(n));
    lex_pinv(a, all_mask(n), a->pinv);
    return MSV_OK;
}

msv_status msv_alloc_init(msv_alloc *a, const msv_vehicle *veh, const msv_alloc_config *cfg)
{
    if (a == NULL || veh == NULL) {
        return MSV_E_NULL;
    }
    return alloc_init_cfg(a, veh, cfg); /* cfg NULL: the defaults */
}

msv_status msv_alloc_set_faults(msv_alloc *a, unsigned fault_mask, unsigned *lost_dof)
{
    unsigned healthy, axes = 0u;
    if (a == NULL) {
        return MSV_E_NULL;
    }
    if (a->n == 0u) { /* not initialised */
        return MSV_E_NOT_INIT;
    }
    if ((fault_mask & ~all_mask(a->n)) != 0u) {
        return MSV_E_DIM;
    }
    healthy = all_mask(a->n) & ~fault_mask;
    a->fault_mask = fault_mask;
    a->rank = (unsigned char)lost_directions(&a->B[0][0], a->weight, a->n, healthy, NULL, &axes);
    a->lost_axis_mask = (unsigned char)axes;
    fault_tols(a, healthy);
    lex_pinv(a, healthy, a->pinv);
    if (lost_dof != NULL) {
        *lost_dof = 6u - a->rank;
    }
    return MSV_OK;
}

msv_status msv_alloc_lost_dirs(const msv_alloc *a, msv_real dirs[6][6], unsigned *count)
{
    if (a == NULL || dirs == NULL || count == NULL) {
        return MSV_E_NULL;
    }
    if (a->n == 0u) { /* not initialised */
        return MSV_E_NOT_INIT;
    }
    *count = 6u - lost_directions(&a->B[0][0], a->weight, a->n,
                                  all_mask(a->n) & ~a->fault_mask, dirs, NULL);
    return MSV_OK;
}

/* T = pinv tau (tau held in registers: the fast path's product, in the order of the
 * summation of every earlier version) */
static void apply_pinv(const msv_real *pinv, unsigned n, const msv_real tau[6],
                       msv_real *T)
{
    const msv_real t0 = tau[0], t1 = tau[1], t2 = tau[2], t3 = tau[3], t4 = tau[4],
                   t5 = tau[5];
    unsigned i;
    for (i = 0; i < n; ++i) {
        const msv_real *p = pinv + 6u * i;
        msv_real s = MSV_R(0);
        s += p[0] * t0;
        s += p[1] * t1;
        s += p[2] * t2;
        s += p[3] * t3;
        s += p[4] * t4;
        s += p[5] * t5;
        T[i] = s;
    }
}

/* the box of thruster i: limits, intersected with the rate window around t_prev */
static void thruster_box(const msv_alloc *a, unsigned i, const msv_real *t_prev, msv_real dt,
                         int *bounded, msv_real *lo, msv_real *hi)
{
    msv_real l = -MSV_R(1), h = MSV_R(1);
    int b = 0;
    if (a->use_limits) {
        l = a->t_min[i];
        h = a->t_max[i];
        b = 1;
    }
    if (t_prev != NULL && a->rate_limit[i] > MSV_R(0)) {
        const msv_real r = a->rate_limit[i] * dt;
        msv_real rl = t_prev[i] - r, rh = t_prev[i] + r;
        if (b) {
            /* an empty intersection (t_prev outside the limits) keeps the limit nearest
             * to the rate window: the thruster moves back as fast as it may */
            if (rl > h) {
                rl = h;
            }
            if (rh < l) {
                rh = l;
            }
            /* now rl <= h and rh >= l, so the intersection is not empty */
            l = (rl > l) ? rl : l;
            h = (rh < h) ? rh : h;
        } else {
            l = rl;
            h = rh;
            b = 1;
        }
    }
    *bounded = b;
    *lo = l;
    *hi = h;
}

/* ---- the solve under the box ------------------------------------------------------------
 * Tolerances shared by the lean path and the general one (rounding levels): tol_x of a step
 * relative to the thrust scale, tol_g of a level's multipliers (gradient units, scaled
 * coordinates), tol_n of the least-norm level's multipliers. */
typedef struct solve_tols {
    msv_real tol_x, tol_g, tol_n, scale, wscale;
} solve_tols;

/* the part of the tolerances that depends on the fault set and the weights only (init and
 * set_faults; the same operations a solve did): a->tol_cmax = max over the healthy thrusters
 * of c_i max_j |S_j B_ji| (c = W^-1/2) and a->tol_x = 1024 EPS (max / min of 1 / c_i) */
static void fault_tols(msv_alloc *a, unsigned healthy)
{
    const msv_real *B = &a->B[0][0], *S = a->wrench_weight;
    const msv_real w0 = MSV_FABS(S[0]), w1 = MSV_FABS(S[1]), w2 = MSV_FABS(S[2]),
                   w3 = MSV_FABS(S[3]), w4 = MSV_FABS(S[4]), w5 = MSV_FABS(S[5]);
    msv_real cmax = MSV_R(0), sqwmax = MSV_R(0), sqwmin = MSV_R(1e30);
    unsigned i;
    for (i = 0; i < a->n; ++i) {
        if (healthy & (1u << i)) {
            /* max_j |S_j B_ji| (|S_j B_ji| = |S_j| |B_ji| exactly) */
            const msv_real c = MSV_R(1) / MSV_SQRT(a->weight[i]);
            const msv_real sw = MSV_R(1) / c;
            const msv_real v0 = w0 * MSV_FABS(B[i]), v1 = w1 * MSV_FABS(B[NM + i]),
                           v2 = w2 * MSV_FABS(B[2u * NM + i]), v3 = w3 * MSV_FABS(B[3u * NM + i]),
                           v4 = w4 * MSV_FABS(B[4u * NM + i]), v5 = w5 * MSV_FABS(B[5u * NM + i]);
            const msv_real m01 = (v1 > v0) ? v1 : v0, m23 = (v3 > v2) ? v3 : v2,
                           m45 = (v5 > v4) ? v5 : v4, m03 = (m23 > m01) ? m23 : m01;
            msv_real m = (m45 > m03) ? m45 : m03;
            m *= c;
            cmax = (m > cmax) ? m : cmax;
            sqwmax = (sw > sqwmax) ? sw : sqwmax;
            sqwmin = (sw < sqwmin) ? sw : sqwmin;
        }
    }
    a->tol_cmax = cmax;
    /* the thrust scale of a solve whose box is the limits (alloc_start) */
    a->lim_scale = MSV_R(0);
    for (i = 0; i < a->n; ++i) {
        if ((healthy & (1u << i)) && a->use_limits) {
            const msv_real l = MSV_FABS(a->t_min[i]), h = MSV_FABS(a->t_max[i]);
            a->lim_scale = (l > a->lim_scale) ? l : a->lim_scale;
            a->lim_scale = (h > a->lim_scale) ? h : a->lim_scale;
        }
    }
    /* rounding level of a step (thrust units: a projector's rounding times gradients
     * scaled by the weights' spread) */
    a->tol_x = MSV_R(1024) * MSV_EPS * (sqwmax / sqwmin);
}

/* the tolerances of one solve, and c = W^-1/2 (NM values: 1 beyond n) in the same pass;
 * a->tol_x and a->tol_cmax are the fault set's */
static void solve_tolerances(const msv_alloc *a, unsigned healthy, const msv_real tau[6],
                             msv_real scale, msv_real *c, solve_tols *t)
{
    const msv_real cmax = a->tol_cmax;
    msv_real smax = MSV_R(0), sqwmax = MSV_R(0);
    unsigned i, j;
    for (i = 0; i < NM; ++i) {
        c[i] = (i < a->n) ? MSV_R(1) / MSV_SQRT(a->weight[i]) : MSV_R(1);
        if (healthy & (1u << i)) {
            const msv_real sw = MSV_R(1) / c[i];
            sqwmax = (sw > sqwmax) ? sw : sqwmax;
        }
    }
    for (j = 0; j < 6; ++j) {
        const msv_real st = MSV_FABS(a->wrench_weight[j] * tau[j]);
        smax = (st > smax) ? st : smax;
    }
    /* the rounding level of a multiplier (gradient units) */
    t->tol_x = a->tol_x;
    t->scale = scale + MSV_R(1e-30);
    t->wscale = MSV_R(6) * cmax * sqwmax;
    t->tol_g = MSV_R(256) * MSV_EPS * cmax *
               (smax + MSV_R(6) * cmax * sqwmax * scale + MSV_R(1e-30));
    /* the least-norm level: multipliers in thrust units */
    t->tol_n = MSV_R(256) * MSV_EPS * (sqwmax * scale + MSV_R(1e-30));
}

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

/* the start of every solve, formed again where a guard needs it (not kept over the solve):
 * the pseudo-inverse thrust clipped to the box, failed thrusters at 0, and its working set
 * (*lo0, *hi0: the bounds the pseudo-inverse thrust is beyond, as alloc_start finds them) */
static MSV_NOINLINE void clipped_start(const msv_alloc *a, const msv_real tau[6],
                                       const alloc_box *bx, msv_real *T, unsigned *lo0,
                                       unsigned *hi0)
{
    const unsigned healthy = all_mask(a->n) & ~a->fault_mask;
    unsigned i, l0 = 0u, h0 = 0u;
    apply_pinv(&a->pinv[0][0], a->n, tau, T);
    for (i = 0; i < a->n; ++i) {
        const unsigned bit = 1u << i;
        const msv_real t = T[i], l = bx->lo[i], h = bx->hi[i];
        if (!(healthy & bit)) {
            T[i] = MSV_R(0);
        } else if (t > h) {
            T[i] = h;
            h0 |= bit;
        } else if (t < l) {
            T[i] = l;
            l0 |= bit;
        }
    }
    *lo0 = l0;
    *hi0 = h0;
}

/*
 * The general solve (priorities): the scaled problem and solve_level for each level, then
 * the least norm. Adds to out->iterations and out->capped; *sat receives the bounds that
 * limit the priority levels.
 */
/* the scaled problem of the general solve (its tolerances in this frame only) */
static MSV_NOINLINE void general_prob(const msv_alloc *a, const msv_real tau[6],
                                      const msv_real *lo, const msv_real *hi, msv_real scale,
                                      lsq_prob *p)
{
    solve_tols t;
    const unsigned healthy = all_mask(a->n) & ~a->fault_mask;
    unsigned j;
    p->r.a = a;
    p->lo = lo;
    p->hi = hi;
    p->r.n = a->n;
    p->r.healthy = healthy;
    p->r.c = p->c;
    for (j = 0; j < 6; ++j) {
        p->st[j] = a->wrench_weight[j] * tau[j];
    }
    solve_tolerances(a, healthy, tau, scale, p->c, &t);
    p->tol_x = t.tol_x;
    p->scale = t.scale;
    p->wscale = t.wscale;
    p->tol_g = t.tol_g;
    p->tol_n = t.tol_n;
    p->max_iter = a->max_iter;
}

/*
 * The exit guard of "never worse than clipping" (general_solve's end, in a frame of its
 * own): every step is checked against the earlier levels' wrench and its own level's
 * objective, but rounding tests scaled by an absurd bound (a thrust limit of 1e157 N: its
 * steps look like rounding) can still let the first level end worse than it started; then
 * the clipped start is the answer. That start (the T this solve began from) is formed
 * again here.
 */
static MSV_NOINLINE void general_guard(const msv_alloc *a, const msv_real tau[6],
                                       const lsq_prob *p, alloc_box *bx, msv_real *T)
{
    msv_real T0[NM];
    unsigned lo0, hi0;
    clipped_start(a, tau, bx, T0, &lo0, &hi0);
    if (held_lost(p, a->level_mask[0], 0u, T0, T)) {
        msv_copy(T, T0, a->n);
        bx->lo_set = lo0;
        bx->hi_set = hi0;
        bx->sat = lo0 | hi0;
    }
}

static MSV_NOINLINE void general_solve(const msv_alloc *a, const msv_real tau[6],
                                       alloc_box *bx, msv_alloc_res *out)
{
    const msv_real *const lo = bx->lo, *const hi = bx->hi;
    msv_real *const T = out->thrust;
    unsigned *const lo_set = &bx->lo_set, *const hi_set = &bx->hi_set, *const sat = &bx->sat;
    const msv_real scale = bx->scale;
    lsq_prob p;
    unsigned l, r = 0u;
    int capped = 0;
    general_prob(a, tau, lo, hi, scale, &p);
    /* the priority levels, then the least norm (one call: solve_level is inlined here) */
    for (l = 0; l <= a->n_levels; ++l) {
        const int norm = l == a->n_levels;
        const unsigned lm = norm ? 0u : a->level_mask[l];
        unsigned s = 0u;
        if (norm) {
            p.tol_g = p.tol_n;
        }
        out->iterations += solve_level(&p, lm, norm ? ALL_AXES : r, T, lo_set, hi_set, &s,
                                       &capped);
        *sat |= norm ? 0u : s;
        r |= lm;
    }
    out->capped |= capped;
    general_guard(a, tau, &p, bx, T);
}

/* ---- the lean path: one level (no priorities) ---------------------------------------------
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
    msv_real c[NM];         /* W^-1/2 (W^-1 is c^2) */
    const msv_real *tau;    /* the wrench (S tau is formed where it is needed) */
    solve_tols t;
    unsigned lim;           /* iterations allowed to the level being solved */
} lean_prob;

#define LEAN_DONE 0
#define LEAN_CAPPED 1
#define LEAN_UNIQUE 2 /* lean_level: the minimiser proved unique */
#define LEAN_EW 4     /* lean_level: lean_err of its end in the hand-over */

static msv_real lean_resid(const lean_prob *q, const msv_real *T, msv_real r[6]);

/* the rank decisions of the Gram matrices: a row (column) is independent of the earlier
 * ones when the squared sine of its angle to them is above MSV_RANK_RTOL, and it is not
 * rounding noise (a norm below EPS of the largest) */
#define GRAM_OWN MSV_RANK_RTOL
#define GRAM_MAX (MSV_EPS * MSV_EPS)

/* packed lower triangle: row i starts at TRI(i) */
#define TRI(i) ((i) * ((i) + 1u) / 2u)

/*
 * In-place Cholesky of the packed symmetric m x m P (m <= NM) with rank detection: a
 * column whose pivot is not above `rel_own` of its own diagonal entry (the squared sine of
 * its angle to the earlier columns: a test independent of the columns' scaling) and above
 * `rel_max` of the largest diagonal entry depends on the earlier ones; it is dropped (its
 * row and column of L set to 0) and the factor is that of the other columns. Returns the
 * dropped columns (bits).
 */
static unsigned pchol(msv_real *P, unsigned m, msv_real rel_own, msv_real rel_max)
{
    msv_real dmax = MSV_R(0);
    unsigned i, j, k, dropped = 0u;
    for (i = 0; i < m; ++i) {
        dmax = (P[TRI(i) + i] > dmax) ? P[TRI(i) + i] : dmax;
    }
    for (j = 0; j < m; ++j) {
        msv_real *Lj = P + TRI(j);
        msv_real d = Lj[j];
        const msv_real own = Lj[j];
        for (k = 0; k < j; ++k) {
            d -= Lj[k] * Lj[k];
        }
        if (!(d > rel_own * own) || !(d > rel_max * dmax)) {
            dropped |= 1u << j;
            for (i = j; i < m; ++i) {
                P[TRI(i) + j] = MSV_R(0);
            }
            continue;
        }
        d = MSV_SQRT(d);
        Lj[j] = d;
        for (i = j + 1u; i < m; ++i) {
            msv_real *Li = P + TRI(i);
            msv_real s = Li[j];
            for (k = 0; k < j; ++k) {
                s -= Li[k] * Lj[k];
            }
            Li[j] = s / d;
        }
    }
    return dropped;
}

/* pchol for m = 6 with the loops written out (the same operations in the same order) */
static unsigned pchol6(msv_real *P, msv_real rel_own, msv_real rel_max)
{
    msv_real dmax = MSV_R(0), d, own, s;
    unsigned dropped = 0u;
    dmax = (P[0] > dmax) ? P[0] : dmax;
    dmax = (P[2] > dmax) ? P[2] : dmax;
    dmax = (P[5] > dmax) ? P[5] : dmax;
    dmax = (P[9] > dmax) ? P[9] : dmax;
    dmax = (P[14] > dmax) ? P[14] : dmax;
    dmax = (P[20] > dmax) ? P[20] : dmax;
    /* column 0 */
    own = P[0];
    d = own;
    if (!(d > rel_own * own) || !(d > rel_max * dmax)) {
        dropped |= 1u;
        P[0] = MSV_R(0);
        P[1] = MSV_R(0);
        P[3] = MSV_R(0);
        P[6] = MSV_R(0);
        P[10] = MSV_R(0);
        P[15] = MSV_R(0);
    } else {
        d = MSV_SQRT(d);
        P[0] = d;
        s = P[1];
        P[1] = s / d;
        s = P[3];
        P[3] = s / d;
        s = P[6];
        P[6] = s / d;
        s = P[10];
        P[10] = s / d;
        s = P[15];
        P[15] = s / d;
    }
    /* column 1 */
    own = P[2];
    d = own;
    d -= P[1] * P[1];
    if (!(d > rel_own * own) || !(d > rel_max * dmax)) {
        dropped |= 2u;
        P[2] = MSV_R(0);
        P[4] = MSV_R(0);
        P[7] = MSV_R(0);
        P[11] = MSV_R(0);
        P[16] = MSV_R(0);
    } else {
        d = MSV_SQRT(d);
        P[2] = d;
        s = P[4];
        s -= P[3] * P[1];
        P[4] = s / d;
        s = P[7];
        s -= P[6] * P[1];
        P[7] = s / d;
        s = P[11];
        s -= P[10] * P[1];
        P[11] = s / d;
        s = P[16];
        s -= P[15] * P[1];
        P[16] = s / d;
    }
    /* column 2 */
    own = P[5];
    d = own;
    d -= P[3] * P[3];
    d -= P[4] * P[4];
    if (!(d > rel_own * own) || !(d > rel_max * dmax)) {
        dropped |= 4u;
        P[5] = MSV_R(0);
        P[8] = MSV_R(0);
        P[12] = MSV_R(0);
        P[17] = MSV_R(0);
    } else {
        d = MSV_SQRT(d);
        P[5] = d;
        s = P[8];
        s -= P[6] * P[3];
        s -= P[7] * P[4];
        P[8] = s / d;
        s = P[12];
        s -= P[10] * P[3];
        s -= P[11] * P[4];
        P[12] = s / d;
        s = P[17];
        s -= P[15] * P[3];
        s -= P[16] * P[4];
        P[17] = s / d;
    }
    /* column 3 */
    own = P[9];
    d = own;
    d -= P[6] * P[6];
    d -= P[7] * P[7];
    d -= P[8] * P[8];
    if (!(d > rel_own * own) || !(d > rel_max * dmax)) {
        dropped |= 8u;
        P[9] = MSV_R(0);
        P[13] = MSV_R(0);
        P[18] = MSV_R(0);
    } else {
        d = MSV_SQRT(d);
        P[9] = d;
        s = P[13];
        s -= P[10] * P[6];
        s -= P[11] * P[7];
        s -= P[12] * P[8];
        P[13] = s / d;
        s = P[18];
        s -= P[15] * P[6];
        s -= P[16] * P[7];
        s -= P[17] * P[8];
        P[18] = s / d;
    }
    /* column 4 */
    own = P[14];
    d = own;
    d -= P[10] * P[10];
    d -= P[11] * P[11];
    d -= P[12] * P[12];
    d -= P[13] * P[13];
    if (!(d > rel_own * own) || !(d > rel_max * dmax)) {
        dropped |= 16u;
        P[14] = MSV_R(0);
        P[19] = MSV_R(0);
    } else {
        d = MSV_SQRT(d);
        P[14] = d;
        s = P[19];
        s -= P[15] * P[10];
        s -= P[16] * P[11];
        s -= P[17] * P[12];
        s -= P[18] * P[13];
        P[19] = s / d;
    }
    /* column 5 */
    own = P[20];
    d = own;
    d -= P[15] * P[15];
    d -= P[16] * P[16];
    d -= P[17] * P[17];
    d -= P[18] * P[18];
    d -= P[19] * P[19];
    if (!(d > rel_own * own) || !(d > rel_max * dmax)) {
        dropped |= 32u;
        P[20] = MSV_R(0);
    } else {
        d = MSV_SQRT(d);
        P[20] = d;
    }
    return dropped;
}

/* z = (L L')^-1 z for the packed factor of pchol, 0 on the dropped columns */
static void pchol_solve(const msv_real *L, unsigned m, unsigned dropped, msv_real *z)
{
    unsigned i, k;
    const msv_real *Li = L;
    for (i = 0; i < m; ++i, Li += i) {
        msv_real s = z[i];
        for (k = 0; k < i; ++k) {
            s -= Li[k] * z[k];
        }
        z[i] = (dropped & (1u << i)) ? MSV_R(0) : s / Li[i];
    }
    for (i = m; i-- > 0u;) {
        /* column i of L below the diagonal: L[TRI(k) + i], TRI(k + 1) = TRI(k) + k + 1 */
        const msv_real *Lk = L + TRI(i + 1u);
        msv_real s = z[i];
        for (k = i + 1u; k < m; ++k) {
            s -= Lk[i] * z[k];
            Lk += k + 1u;
        }
        z[i] = (dropped & (1u << i)) ? MSV_R(0) : s / L[TRI(i) + i];
    }
}

/* pchol_solve for m = 6 with the loops written out (the same operations in the same
 * order): the solve of every row Gram and of six free columns */
static void pchol_solve6(const msv_real *L, unsigned dropped, msv_real *z)
{
#define PCS_PIV(i, s) ((dropped & (1u << (i))) ? MSV_R(0) : (s) / L[TRI(i) + (i)])
    msv_real z0 = z[0], z1 = z[1], z2 = z[2], z3 = z[3], z4 = z[4], z5 = z[5];
    z0 = PCS_PIV(0u, z0);
    z1 -= L[1] * z0;
    z1 = PCS_PIV(1u, z1);
    z2 -= L[3] * z0;
    z2 -= L[4] * z1;
    z2 = PCS_PIV(2u, z2);
    z3 -= L[6] * z0;
    z3 -= L[7] * z1;
    z3 -= L[8] * z2;
    z3 = PCS_PIV(3u, z3);
    z4 -= L[10] * z0;
    z4 -= L[11] * z1;
    z4 -= L[12] * z2;
    z4 -= L[13] * z3;
    z4 = PCS_PIV(4u, z4);
    z5 -= L[15] * z0;
    z5 -= L[16] * z1;
    z5 -= L[17] * z2;
    z5 -= L[18] * z3;
    z5 -= L[19] * z4;
    z5 = PCS_PIV(5u, z5);
    /* back: column i of L below the diagonal */
    z5 = PCS_PIV(5u, z5);
    z4 -= L[19] * z5;
    z4 = PCS_PIV(4u, z4);
    z3 -= L[13] * z4;
    z3 -= L[18] * z5;
    z3 = PCS_PIV(3u, z3);
    z2 -= L[8] * z3;
    z2 -= L[12] * z4;
    z2 -= L[17] * z5;
    z2 = PCS_PIV(2u, z2);
    z1 -= L[4] * z2;
    z1 -= L[7] * z3;
    z1 -= L[11] * z4;
    z1 -= L[16] * z5;
    z1 = PCS_PIV(1u, z1);
    z0 -= L[1] * z1;
    z0 -= L[3] * z2;
    z0 -= L[6] * z3;
    z0 -= L[10] * z4;
    z0 -= L[15] * z5;
    z0 = PCS_PIV(0u, z0);
#undef PCS_PIV
    z[0] = z0;
    z[1] = z1;
    z[2] = z2;
    z[3] = z3;
    z[4] = z4;
    z[5] = z5;
}

/* G = S B_U W_U^-1 B_U' S (packed; row_factor factors it). The 21 sums are kept in
 * registers over the columns (each in the order of the columns, as a loop over the packed
 * entries would add them) */
static MSV_NOINLINE void row_gram(const lean_prob *q, unsigned U, msv_real G[21])
{
    const msv_real *B = &q->r.a->B[0][0], *S = q->r.a->wrench_weight;
    const msv_real s0 = S[0], s1 = S[1], s2 = S[2], s3 = S[3], s4 = S[4], s5 = S[5];
    msv_real g00 = 0, g10 = 0, g11 = 0, g20 = 0, g21 = 0, g22 = 0, g30 = 0, g31 = 0, g32 = 0,
             g33 = 0, g40 = 0, g41 = 0, g42 = 0, g43 = 0, g44 = 0, g50 = 0, g51 = 0, g52 = 0,
             g53 = 0, g54 = 0, g55 = 0;
    unsigned m;
    for (m = U; m != 0u; m &= m - 1u) {
        const unsigned i = LOW_BIT(m);
        const msv_real c0 = s0 * B[i], c1 = s1 * B[NM + i], c2 = s2 * B[2u * NM + i],
                       c3 = s3 * B[3u * NM + i], c4 = s4 * B[4u * NM + i],
                       c5 = s5 * B[5u * NM + i], w = q->c[i] * q->c[i];
        msv_real t = w * c0;
        g00 += t * c0;
        t = w * c1;
        g10 += t * c0;
        g11 += t * c1;
        t = w * c2;
        g20 += t * c0;
        g21 += t * c1;
        g22 += t * c2;
        t = w * c3;
        g30 += t * c0;
        g31 += t * c1;
        g32 += t * c2;
        g33 += t * c3;
        t = w * c4;
        g40 += t * c0;
        g41 += t * c1;
        g42 += t * c2;
        g43 += t * c3;
        g44 += t * c4;
        t = w * c5;
        g50 += t * c0;
        g51 += t * c1;
        g52 += t * c2;
        g53 += t * c3;
        g54 += t * c4;
        g55 += t * c5;
    }
    G[0] = g00;
    G[1] = g10;
    G[2] = g11;
    G[3] = g20;
    G[4] = g21;
    G[5] = g22;
    G[6] = g30;
    G[7] = g31;
    G[8] = g32;
    G[9] = g33;
    G[10] = g40;
    G[11] = g41;
    G[12] = g42;
    G[13] = g43;
    G[14] = g44;
    G[15] = g50;
    G[16] = g51;
    G[17] = g52;
    G[18] = g53;
    G[19] = g54;
    G[20] = g55;
}

/* row_gram and its factor (two calls from the caller's frame) */
static MSV_INLINE unsigned row_factor(const lean_prob *q, unsigned U, msv_real G[21])
{
    row_gram(q, U, G);
    return pchol6(G, GRAM_OWN, GRAM_MAX);
}

/* y = S B_U T_U (the wrench of the thrusters in U); the six sums in registers, over the
 * thrusters in order */
static void lean_wrench(const lean_prob *q, const msv_real *T, unsigned U, msv_real y[6])
{
    const msv_real *B = &q->r.a->B[0][0], *S = q->r.a->wrench_weight;
    msv_real y0 = 0, y1 = 0, y2 = 0, y3 = 0, y4 = 0, y5 = 0;
    unsigned m;
    for (m = U; m != 0u; m &= m - 1u) {
        const unsigned i = LOW_BIT(m);
        const msv_real t = T[i];
        y0 += B[i] * t;
        y1 += B[NM + i] * t;
        y2 += B[2u * NM + i] * t;
        y3 += B[3u * NM + i] * t;
        y4 += B[4u * NM + i] * t;
        y5 += B[5u * NM + i] * t;
    }
    y[0] = S[0] * y0;
    y[1] = S[1] * y1;
    y[2] = S[2] * y2;
    y[3] = S[3] * y3;
    y[4] = S[4] * y4;
    y[5] = S[5] * y5;
}

/*
 * The step's size (largest thrust change over U), 0 when it is rounding: below the
 * rounding of T itself, or of the thrust scale (tol_x); *xs receives the scale used.
 */
static msv_real step_size(const lean_prob *q, const msv_real *T, const msv_real *dlt,
                          unsigned U, msv_real *xs)
{
    msv_real step = MSV_R(0), x = q->t.scale;
    unsigned i;
    int moves = 0;
    for (i = 0; i < q->r.n; ++i) {
        x = (MSV_FABS(T[i]) > x) ? MSV_FABS(T[i]) : x;
        if (U & (1u << i)) {
            step = (MSV_FABS(dlt[i]) > step) ? MSV_FABS(dlt[i]) : step;
            moves |= (T[i] + dlt[i] != T[i]);
        }
    }
    *xs = x;
    return (moves && step > q->t.tol_x * x) ? step : MSV_R(0);
}

/*
 * lean_back over V followed, in the same pass, by the step's sign (norm 0: dlt = -dlt, the
 * first level's step; norm 1: dlt -= T, the least-norm level's) and step_size over U: the
 * same operations in the same order as those three, one loop over the thrusters.
 */
static MSV_INLINE msv_real back_step(const lean_prob *q, const msv_real z[6], unsigned V,
                                     const msv_real *T, unsigned U, int norm, msv_real *dlt,
                                     msv_real *xs)
{
    const msv_real *B = &q->r.a->B[0][0], *S = q->r.a->wrench_weight;
    const msv_real z0 = S[0] * z[0], z1 = S[1] * z[1], z2 = S[2] * z[2], z3 = S[3] * z[3],
                   z4 = S[4] * z[4], z5 = S[5] * z[5];
    msv_real step = MSV_R(0), x = q->t.scale;
    unsigned i;
    int moves = 0;
    for (i = 0; i < q->r.n; ++i) {
        const msv_real t = T[i];
        msv_real s = MSV_R(0);
        if (V & (1u << i)) {
            s += B[i] * z0;
            s += B[NM + i] * z1;
            s += B[2u * NM + i] * z2;
            s += B[3u * NM + i] * z3;
            s += B[4u * NM + i] * z4;
            s += B[5u * NM + i] * z5;
            s *= q->c[i] * q->c[i];
        }
        s = norm ? s - t : -s;
        dlt[i] = s;
        x = (MSV_FABS(t) > x) ? MSV_FABS(t) : x;
        if (U & (1u << i)) {
            step = (MSV_FABS(s) > step) ? MSV_FABS(s) : step;
            moves |= (t + s != t);
        }
    }
    *xs = x;
    return (moves && step > q->t.tol_x * x) ? step : MSV_R(0);
}

/* back_step of the first level (V = U) and of the least-norm level (V = the healthy) */
static MSV_NOINLINE msv_real lean_back_level(const lean_prob *q, const msv_real z[6], const msv_real *T,
                                unsigned U, msv_real *dlt, msv_real *xs)
{
    return back_step(q, z, U, T, U, 0, dlt, xs);
}

static MSV_NOINLINE msv_real lean_back_norm(const lean_prob *q, const msv_real z[6], const msv_real *T,
                               unsigned U, msv_real *dlt, msv_real *xs)
{
    return back_step(q, z, q->r.healthy, T, U, 1, dlt, xs);
}

/*
 * Ratio test and move T += alpha dlt (alpha <= tmax) over U; the blocking thruster, and
 * those that reach a bound in the same step (ties), join the working set. Returns the
 * blocking thruster (NM: none) and *alpha.
 */
static unsigned lean_move(const lean_prob *q, msv_real *T, const msv_real *dlt, unsigned U,
                          msv_real tmax, msv_real xs, unsigned *lo_set, unsigned *hi_set,
                          msv_real *alpha)
{
    const msv_real *const lo = q->lo, *const hi = q->hi; /* (not reloaded after stores to T) */
    const msv_real tol = q->t.tol_x * xs;
    msv_real al = tmax;
    unsigned i, m, block = NM;
    for (m = U; m != 0u; m &= m - 1u) {
        msv_real r;
        i = LOW_BIT(m);
        if (dlt[i] == MSV_R(0)) {
            continue;
        }
        r = ((dlt[i] > MSV_R(0)) ? hi[i] - T[i] : lo[i] - T[i]) / dlt[i];
        r = (r > MSV_R(0)) ? r : MSV_R(0); /* T a rounding outside its bound: no move */
        if (r < al) {
            al = r;
            block = i;
        }
    }
    for (m = U; m != 0u; m &= m - 1u) {
        msv_real x;
        i = LOW_BIT(m);
        x = T[i] + al * dlt[i];
        x = (x > hi[i]) ? hi[i] : ((x < lo[i]) ? lo[i] : x);
        T[i] = x;
    }
    if (block != NM) {
        for (m = U; m != 0u; m &= m - 1u) {
            i = LOW_BIT(m);
            if (i == block ? dlt[i] > MSV_R(0)
                           : (T[i] >= hi[i] - tol && dlt[i] > MSV_R(0))) {
                T[i] = hi[i];
                *hi_set |= 1u << i;
            } else if (i == block || (T[i] <= lo[i] + tol && dlt[i] < MSV_R(0))) {
                T[i] = lo[i];
                *lo_set |= 1u << i;
            }
        }
    }
    *alpha = al;
    return block;
}

/* the bookkeeping of a move: a bound released and blocked again without progress (a
 * degenerate vertex) stays fixed until a real step is taken */
static void lean_after_move(const lean_prob *q, unsigned block, msv_real alpha, msv_real step,
                            msv_real xs, unsigned *released, unsigned *no_release)
{
    if (block != NM && (*released & (1u << block)) && alpha == MSV_R(0)) {
        *no_release |= 1u << block;
    }
    if (alpha * step > MSV_R(64) * q->t.tol_x * xs) {
        *no_release = 0u;
        *released = 0u;
    }
}

/* the null vector of a 6 x 6 Gram from its packed factor when exactly one row (j, the one
 * dropped) depends on the ones before it: v = [-L11'^-1 l_j; 1; 0] (G v = 0) */
static void gram_null(const msv_real *L, unsigned dropped, msv_real v[6])
{
    /* written out: the same operations in the same order as the substitution
     * v_k = (-l_jk - sum_(k < m < j) L_mk v_m) / L_kk, k = j - 1 .. 0 (a term of m >= j
     * subtracts +0: no change) */
    const msv_real *Lj;
    msv_real s, v0, v1, v2, v3, v4;
    unsigned j = 0u;
    while (!(dropped & (1u << j))) {
        ++j;
    }
    Lj = L + TRI(j);
    v4 = (j > 4u) ? -Lj[4] / L[14] : ((j == 4u) ? MSV_R(1) : MSV_R(0));
    s = -Lj[3];
    s -= (j > 4u) ? L[13] * v4 : MSV_R(0);
    v3 = (j > 3u) ? s / L[9] : ((j == 3u) ? MSV_R(1) : MSV_R(0));
    s = -Lj[2];
    s -= (j > 3u) ? L[8] * v3 : MSV_R(0);
    s -= (j > 4u) ? L[12] * v4 : MSV_R(0);
    v2 = (j > 2u) ? s / L[5] : ((j == 2u) ? MSV_R(1) : MSV_R(0));
    s = -Lj[1];
    s -= (j > 2u) ? L[4] * v2 : MSV_R(0);
    s -= (j > 3u) ? L[7] * v3 : MSV_R(0);
    s -= (j > 4u) ? L[11] * v4 : MSV_R(0);
    v1 = (j > 1u) ? s / L[2] : ((j == 1u) ? MSV_R(1) : MSV_R(0));
    s = -Lj[0];
    s -= (j > 1u) ? L[1] * v1 : MSV_R(0);
    s -= (j > 2u) ? L[3] * v2 : MSV_R(0);
    s -= (j > 3u) ? L[6] * v3 : MSV_R(0);
    s -= (j > 4u) ? L[10] * v4 : MSV_R(0);
    v0 = (j > 0u) ? s / L[0] : MSV_R(1);
    v[0] = v0;
    v[1] = v1;
    v[2] = v2;
    v[3] = v3;
    v[4] = v4;
    v[5] = (j == 5u) ? MSV_R(1) : MSV_R(0);
}

/* the column Gram's buffer: 6 m columns and the packed m x m Gram (m <= NM free thrusters)
 * at offset o = COLW - TRI(NM) = 15 (room for TRI(NM), and for lean_col_solve's 6 x 6
 * padding when NM >= 6). Row u of the Gram, formed after rows above it, starts at
 * o + TRI(u) >= 6 u (6 u - TRI(u) = 15 - (u - 5)(u - 6) / 2 <= 15): above the columns
 * 0 .. u - 1 it still reads; and 6 m <= COLW ((m - 5)(m - 6) >= 0) */
#define COLW (TRI(NM) + 15u)
/* the level's share of lean_fac before its r: the column Gram, and at least the row
 * factor and its null vector (which it must not overwrite while they are kept) */
#define LEAN_LW ((COLW > 27u) ? COLW : 27u)

/*
 * lean_solve's work storage (in its frame), for its two levels and the KKT test of a
 * degenerate vertex, which run one after the other:
 *  - n: the row Gram's factor over a free set (it depends on the set only: G's first 21
 *    values) and its null vector v, shared by the two levels while the free set is the
 *    same; for the least-norm level (lean_norm) its z, T_old and dlt, which are
 *    kkt_residual's g and nu (V) and r, and G whole is kkt_residual's two Grams (GG: the
 *    factor is dropped then);
 *  - l: the first level's (lean_level) r and dlt, the six values of the hand-over between
 *    the levels, and the column Gram's buffer W over v and G (the factor is dropped when
 *    the column Gram is used).
 * lean_solve reads the hand-over (under n's dlt) before lean_norm runs. One buffer instead of
 * the levels' own: the stack holds the larger of the two, not both.
 */
#define LEAN_R0 1u     /* lean_fac.mode: the hand-over holds lean_level's first residual */
#define LEAN_BUDGET 2u /* a step budget: no non-negative least squares (lean_norm) */

typedef struct lean_fac {
    union {
        struct {
            msv_real v[6];
            msv_real G[42]; /* the row factor (21 values); with kkt_residual's second Gram
                             * after it, kkt_residual's GG */
            msv_real z[NM], T_old[NM], dlt[NM]; /* kkt_residual's V: g, nu, r */
        } n;
        struct {
            msv_real W[LEAN_LW];
            msv_real r[6], dlt[NM], hand[6];
        } l;
    } u;
    msv_real e0; /* lean_level: the objective at its start */
    unsigned U;
    unsigned char dropped, have, have_v;
    unsigned char mode;   /* LEAN_R0, LEAN_BUDGET */
} lean_fac;

/* l's r, dlt and hand lie beyond n's v and the row factor (G's first 21 values), and T_old
 * follows z (kkt_residual's V) (C99: a negative array size otherwise) */
typedef char lean_fac_layout[(offsetof(lean_fac, u.l.r) >= offsetof(lean_fac, u.n.G) +
                                                             21u * sizeof(msv_real) &&
                              offsetof(lean_fac, u.n.T_old) == offsetof(lean_fac, u.n.z) +
                                                                NM * sizeof(msv_real))
                                 ? 1
                                 : -1];

/* the row Gram's null vector (one dependent row), formed once per factor */
static const msv_real *fac_null(lean_fac *fac)
{
    if (!fac->have_v) {
        gram_null(fac->u.n.G, fac->dropped, fac->u.n.v);
        fac->have_v = 1;
    }
    return fac->u.n.v;
}

/* whether the first level's step takes the row Gram over U: at least six free and at most
 * one dependent row (its factor is formed, or kept from an earlier iteration) */
static int lean_rows(const lean_prob *q, unsigned U, unsigned nU, lean_fac *fac)
{
    if (nU < 6u) {
        return 0;
    }
    if (!fac->have || fac->U != U) {
        fac->dropped = (unsigned char)row_factor(q, U, fac->u.n.G);
        fac->U = U;
        fac->have = 1;
        fac->have_v = 0;
    }
    return (fac->dropped & (fac->dropped - 1u)) == 0u;
}

/* lean_level's column Gram of the free set (idx[0 .. nU - 1]: fewer than six free
 * thrusters, or dependent rows), in a frame of its own: the packed Gram (returned, in fac's
 * W) and the right-hand side z_u = (c S b)_u' r in fac's dlt, from the residual r (in fac) */
static MSV_NOINLINE msv_real *lean_colgram(const lean_prob *q, lean_fac *fac,
                                           const unsigned char *idx, unsigned nU)
{
    const msv_alloc *a = q->r.a;
    const msv_real *const r = fac->u.l.r;
    msv_real *const z = fac->u.l.dlt;
    unsigned j;
    /* the column Gram of the scaled columns c_i S b_i, dependent ones dropped,
     * in one buffer (COLW): the columns at its start, the packed Gram at offset 15,
     * its rows formed last to first; row u overwrites only columns above u (dead
     * by then), each entry the six products in order, column u in registers */
    msv_real *const W = fac->u.l.W, *const Pc = W + (COLW - TRI(NM));
    unsigned u, v;
    fac->have = 0; /* W is over the row factor and its null vector */
    fac->have_v = 0;
    for (u = 0; u < nU; ++u) {
        const unsigned iu = idx[u];
        msv_real *cu = W + 6u * u, t = MSV_R(0);
        for (j = 0; j < 6; ++j) {
            cu[j] = q->c[iu] * (a->wrench_weight[j] * a->B[j][iu]);
            t += cu[j] * r[j];
        }
        z[u] = t;
    }
    for (u = nU; u-- > 0u;) {
        const msv_real *cu = W + 6u * u;
        const msv_real u0 = cu[0], u1 = cu[1], u2 = cu[2], u3 = cu[3], u4 = cu[4],
                       u5 = cu[5];
        msv_real *const p = Pc + TRI(u), g;
        for (v = 0; v < u; ++v) {
            const msv_real *cv = W + 6u * v;
            g = MSV_R(0);
            g += u0 * cv[0];
            g += u1 * cv[1];
            g += u2 * cv[2];
            g += u3 * cv[3];
            g += u4 * cv[4];
            g += u5 * cv[5];
            p[v] = g;
        }
        /* the diagonal from the registers (p may cover column u's own place) */
        g = MSV_R(0);
        g += u0 * u0;
        g += u1 * u1;
        g += u2 * u2;
        g += u3 * u3;
        g += u4 * u4;
        g += u5 * u5;
        p[u] = g;
    }
    return Pc;
}

/* whether m free columns take the padded 6 x 6 kernels in lean_col_solve (the buffer holds 21
 * values from the Gram's offset when NM >= 6) */
#define COL_PAD(m) (NM >= 6u && (m) >= 3u && (m) <= 6u)

/* the column Gram's factor (in place, GRAM_OWN / GRAM_MAX) and the solve of z (m values);
 * returns the dropped columns. Three to six columns: the Gram is the leading block of a
 * 6 x 6 packed one padded with zeros (P holds 21 values), factored and solved by the
 * written-out kernels, the same operations in the same order on the leading block (the
 * padding's columns are dropped, its values 0; z then holds 6 values) */
static MSV_NOINLINE unsigned lean_col_solve(msv_real *P, unsigned m, msv_real *z)
{
    unsigned u, dropped;
    if (!COL_PAD(m)) {
        dropped = pchol(P, m, GRAM_OWN, GRAM_MAX);
        pchol_solve(P, m, dropped, z);
        return dropped;
    }
    for (u = TRI(m); u < TRI(6u); ++u) {
        P[u] = MSV_R(0);
    }
    for (u = m; u < 6u; ++u) {
        z[u] = MSV_R(0);
    }
    dropped = pchol6(P, GRAM_OWN, GRAM_MAX);
    pchol_solve6(P, dropped, z);
    return dropped & ((1u << m) - 1u);
}

/*
 * The one level: minimise ||S (B T - tau)||^2 over the box from the feasible T with the
 * working set lo_set / hi_set. The step is the least-norm minimiser on the free set (row
 * Gram, at least six free thrusters of full rank), else a minimiser over its independent
 * columns (column Gram with rank detection). *its receives the iterations, *sat the bounds
 * whose multiplier is positive at the end. Returns LEAN_DONE or LEAN_CAPPED, plus
 * LEAN_UNIQUE when the minimiser is proved unique (the free columns independent and every
 * fixed bound's multiplier positive: it is then also the least-norm one) and LEAN_EW when
 * fac->u.l.hand holds lean_err of the end (e, wabs). The hand-over fac->u.l.hand holds the
 * first residual on entry when fac->mode has LEAN_R0.
 */
static MSV_NOINLINE int lean_level(const lean_prob *q, msv_real *T, unsigned *lo_set,
                                   unsigned *hi_set, unsigned *its, unsigned *sat,
                                   lean_fac *fac)
{
    const msv_alloc *a = q->r.a;
    msv_real *const r = fac->u.l.r, *const dlt = fac->u.l.dlt, *const hand = fac->u.l.hand;
    unsigned it, i, j, m, no_release = 0u, released = 0u;
    int free_step = 0, colrank = 0, first = 1, has_ew = 0;
    for (it = 0; it < q->lim; ++it) {
        const unsigned F = *lo_set | *hi_set;
        const unsigned U = q->r.healthy & ~F;
        unsigned nU = 0u, block;
        unsigned char idx[NM];
        msv_real step = MSV_R(0), xs = q->t.scale, alpha;
        has_ew = 0;
        if (it == 0u && (fac->mode & LEAN_R0)) {
            msv_copy6(r, hand); /* the residual of the warm start's choice (the same sums) */
        } else if (free_step) {
            /* a stationarity test after a full step, often the last iteration: the residual
             * with its rounding scale, lean_norm's start (lean_err) when the level ends here */
            hand[1] = lean_resid(q, T, r); /* (hand, read at iteration 0 only, is free) */
            has_ew = 1;
        } else {
            lean_wrench(q, T, q->r.healthy, r);
            for (j = 0; j < 6; ++j) {
                r[j] -= a->wrench_weight[j] * q->tau[j];
            }
        }
        if (it == 0u || has_ew) {
            /* the start's objective (lean_solve's exit guard), or lean_err's e */
            msv_real e = MSV_R(0);
            for (j = 0; j < 6; ++j) {
                e += r[j] * r[j];
            }
            hand[0] = has_ew ? e : hand[0];
            fac->e0 = (it == 0u) ? e : fac->e0;
        }
        for (m = U; m != 0u && !free_step; m &= m - 1u) {
            idx[nU++] = (unsigned char)LOW_BIT(m);
        }
        if (!free_step && nU > 0u) {
            /* the solves' right-hand side and solution, in dlt (written from it last) */
            msv_real *const z = dlt;
            if (lean_rows(q, U, nU, fac)) {
                const unsigned rd = fac->dropped;
                /* the least-norm minimiser of ||r + S B_U dlt||: -W^-1 B_U' S G^+ r; with one
                 * dependent row, r is first projected onto the range of G (orthogonal to its
                 * null vector v), where the factor of the other rows solves G y = r. The
                 * factor serves lean_norm as well (six free columns of rank 5: the usual
                 * saturated case) */
                msv_copy6(z, r);
                if (rd != 0u) {
                    const msv_real *v = fac_null(fac);
                    msv_real vr = MSV_R(0), vv = MSV_R(0);
                    for (j = 0; j < 6u; ++j) {
                        vr += v[j] * z[j];
                        vv += v[j] * v[j];
                    }
                    vr /= vv;
                    for (j = 0; j < 6u; ++j) {
                        z[j] -= vr * v[j];
                    }
                }
                pchol_solve6(fac->u.n.G, rd, z);
                step = lean_back_level(q, z, T, U, dlt, &xs); /* (z is read before dlt) */
                colrank = (nU == 6u && rd == 0u); /* six independent columns */
            } else {
                /* the column Gram (lean_colgram), dependent columns dropped */
                msv_real *const Pc = lean_colgram(q, fac, idx, nU);
                unsigned u;
                /* (six free columns come here only with two dependent rows or more) */
                const unsigned dropped = lean_col_solve(Pc, nU, z);
                /* dlt_(idx u) = -c z_u in place, last to first (idx[u] >= u: z_u is read
                 * before its place is written), then 0 outside U */
                for (u = nU; u-- > 0u;) {
                    dlt[idx[u]] = -q->c[idx[u]] * z[u];
                }
                for (i = 0; i < q->r.n; ++i) {
                    if (!(U & (1u << i))) {
                        dlt[i] = MSV_R(0);
                    }
                }
                colrank = (nU <= 6u && dropped == 0u);
                step = step_size(q, T, dlt, U, &xs);
            }
        } else if (U == 0u) {
            colrank = 1; /* (nU is counted only for a step) */
        }
        free_step = 0;
        if (!(step > MSV_R(0))) {
            /* stationary on the working set: the multipliers of the fixed bounds are the
             * gradient c_i (B' S r)_i itself; release the most negative (signed) */
            msv_real best = MSV_R(0);
            unsigned pick = NM, strict = 1u, wrong = 0u;
            *sat = 0u;
            for (j = 0; j < 6; ++j) {
                r[j] *= a->wrench_weight[j];
            }
            for (m = F & q->r.healthy; m != 0u; m &= m - 1u) {
                msv_real v = MSV_R(0);
                i = LOW_BIT(m);
                v += a->B[0][i] * r[0];
                v += a->B[1][i] * r[1];
                v += a->B[2][i] * r[2];
                v += a->B[3][i] * r[3];
                v += a->B[4][i] * r[4];
                v += a->B[5][i] * r[5];
                v *= q->c[i];
                v = (*lo_set & (1u << i)) ? v : -v;
                if (v > q->t.tol_g) {
                    *sat |= 1u << i;
                } else {
                    strict = 0u;
                }
                if (!(no_release & (1u << i)) && v < -q->t.tol_g) {
                    wrong |= 1u << i;
                    if (v < best) {
                        best = v;
                        pick = i;
                    }
                }
            }
            if (pick == NM) {
                *its = it + 1u;
                return LEAN_DONE | ((colrank && strict) ? LEAN_UNIQUE : 0) |
                       (has_ew ? LEAN_EW : 0);
            }
            /* the first time, every bound of the clipped start whose multiplier has the wrong
             * sign is released at once (the clipped pseudo-inverse fixes too many); then
             * the most negative only */
            released = first ? wrong : (1u << pick);
            first = 0;
            *lo_set &= ~released;
            *hi_set &= ~released;
            continue;
        }
        block = lean_move(q, T, dlt, U, MSV_R(1), xs, lo_set, hi_set, &alpha);
        lean_after_move(q, block, alpha, step, xs, &released, &no_release);
        free_step = (block == NM);
    }
    *its = q->lim;
    *sat = *lo_set | *hi_set;
    return LEAN_CAPPED | (has_ew ? LEAN_EW : 0);
}

/*
 * The least-norm level's KKT test at a degenerate vertex with one dependent row (the usual
 * case), before the non-negative least squares of kkt_residual. The wrench multiplier is then
 * z + t v for any t, v the null vector of the free rows' Gram (from its factor: the dropped
 * row j depends on the rows before it, v = [-L11'^-1 l_j; 1; 0]), and the fixed bounds'
 * multipliers m_i - t h_i, h_i = c_i (B' S v)_i, are affine in t (the free thrusters'
 * stationarity does not depend on t: S B_U' v = 0). Optimal when one t gives every one the
 * right sign (to tol_n): an interval test. Returns 1 when proved optimal, 0 otherwise
 * (then kkt_residual decides, and finds the descent direction).
 *
 * The test is a proof only where its slopes are not rounding (issue 18: a slope of 1e-13,
 * rounding, taken for a real one gave t = 1e17 and "proved" a vertex 4 % above the least
 * norm, found by the nightly property run). So:
 *  - each h_i is known to within e_i = 8 EPS c_i sum_j |B_ji S_j v_j| (vertex_h: S_j v_j
 *    rounded, six products summed, times c_i: 8 roundings of at most EPS / 2 each, 2x
 *    margin; the certificate is for the computed v, so v's own error is no rounding of
 *    h_i), and a multiplier must keep its sign for every slope in [h_i - e_i, h_i + e_i]:
 *    b_i - t a_i - |t| e_i >= 0 (a concave function of t: an interval, the half lines of
 *    t >= 0 and t <= 0 taking the slopes a_i + e_i and a_i - e_i). A slope within e_i of 0
 *    then needs b_i >= 0, as a zero slope;
 *  - t is bounded by the free thrusters: S B_U' v = 0 holds for the computed v only to its
 *    rounding, and the certificate's stationarity residual of free thruster i is t h_i,
 *    at most |t| (|h_i| + e_i); it must be within the multipliers' tolerance tol_n:
 *    |t| <= tol_n / max_U (|h_i| + e_i). No sentinel bound on t is left.
 * When the interval is empty, or a doubt remains, 0: the exact test (kkt_residual) decides.
 */
/* (B' v)_i from column i of B (row stride NM), summed over the rows in order; *habs the sum
 * of the terms' magnitudes (the rounding scale of the sum) */
static MSV_INLINE msv_real vertex_h(const msv_real *b, const msv_real v[6], msv_real *habs)
{
    msv_real h = MSV_R(0), s = MSV_R(0);
    h += b[0] * v[0];
    s += MSV_FABS(b[0] * v[0]);
    h += b[NM] * v[1];
    s += MSV_FABS(b[NM] * v[1]);
    h += b[2u * NM] * v[2];
    s += MSV_FABS(b[2u * NM] * v[2]);
    h += b[3u * NM] * v[3];
    s += MSV_FABS(b[3u * NM] * v[3]);
    h += b[4u * NM] * v[4];
    s += MSV_FABS(b[4u * NM] * v[4]);
    h += b[5u * NM] * v[5];
    s += MSV_FABS(b[5u * NM] * v[5]);
    *habs = s;
    return h;
}

static MSV_NOINLINE int lean_vertex_ok(const lean_prob *q, lean_fac *fac, const msv_real *dlt,
                                       unsigned F, unsigned lo_set)
{
    msv_real v[6], tlo, thi, hfree = MSV_R(0);
    unsigned k, m;
    if ((fac->dropped & (fac->dropped - 1u)) != 0u) {
        return 0; /* more than one null direction: the non-negative least squares */
    }
    msv_copy6(v, fac_null(fac));
    for (k = 0; k < 6u; ++k) {
        v[k] *= q->r.a->wrench_weight[k];
    }
    /* the bound on t: the free thrusters' |h_i| + e_i */
    for (m = q->r.healthy & ~F; m != 0u; m &= m - 1u) {
        msv_real habs, h;
        const unsigned i = LOW_BIT(m);
        h = MSV_FABS(vertex_h(&q->r.a->B[0][i], v, &habs) * q->c[i]);
        h += MSV_R(8) * MSV_EPS * q->c[i] * habs;
        hfree = (h > hfree) ? h : hfree;
    }
    /* |t| <= tol_n / hfree (no free thruster, or all exactly 0: t is not bounded by them) */
    thi = (hfree > MSV_R(0)) ? q->t.tol_n / hfree : MSV_R(1e30);
    tlo = -thi;
    for (m = F; m != 0u; m &= m - 1u) {
        msv_real h, e, a, b, habs;
        const unsigned i = LOW_BIT(m);
        h = vertex_h(&q->r.a->B[0][i], v, &habs) * q->c[i];
        e = MSV_R(8) * MSV_EPS * q->c[i] * habs;
        /* signed multiplier b - t a >= 0 (its bound's side), for every slope within e of a */
        a = (lo_set & (1u << i)) ? h : -h;
        b = ((lo_set & (1u << i)) ? -dlt[i] : dlt[i]) / q->c[i] + q->t.tol_n;
        if (b >= MSV_R(0)) {
            /* 0 is in the interval: t <= b / (a + e) and t >= b / (a - e) */
            if (a + e > MSV_R(0)) {
                thi = (b / (a + e) < thi) ? b / (a + e) : thi;
            }
            if (a - e < MSV_R(0)) {
                tlo = (b / (a - e) > tlo) ? b / (a - e) : tlo;
            }
        } else if (a + e < MSV_R(0)) {
            tlo = (b / (a + e) > tlo) ? b / (a + e) : tlo; /* t >= b / (a + e) > 0 */
        } else if (a - e > MSV_R(0)) {
            thi = (b / (a - e) < thi) ? b / (a - e) : thi; /* t <= b / (a - e) < 0 */
        } else {
            return 0; /* a wrong sign that no slope of its rounding interval can fix */
        }
    }
    return tlo <= thi;
}

/* r = S (B T - tau); returns max_j sum_i |S_j B_ji T_i| (the wrench's rounding scale); the
 * twelve sums in registers, over the thrusters in order */
static msv_real lean_resid(const lean_prob *q, const msv_real *T, msv_real r[6])
{
    const msv_real *B = &q->r.a->B[0][0], *S = q->r.a->wrench_weight, *tau = q->tau;
    msv_real w = MSV_R(0);
    msv_real s0 = 0, s1 = 0, s2 = 0, s3 = 0, s4 = 0, s5 = 0;
    msv_real a0 = 0, a1 = 0, a2 = 0, a3 = 0, a4 = 0, a5 = 0;
    unsigned i;
    for (i = 0; i < q->r.n; ++i) {
        const msv_real t = T[i];
        const msv_real v0 = B[i] * t, v1 = B[NM + i] * t, v2 = B[2u * NM + i] * t,
                       v3 = B[3u * NM + i] * t, v4 = B[4u * NM + i] * t,
                       v5 = B[5u * NM + i] * t;
        s0 += v0;
        a0 += MSV_FABS(v0);
        s1 += v1;
        a1 += MSV_FABS(v1);
        s2 += v2;
        a2 += MSV_FABS(v2);
        s3 += v3;
        a3 += MSV_FABS(v3);
        s4 += v4;
        a4 += MSV_FABS(v4);
        s5 += v5;
        a5 += MSV_FABS(v5);
    }
    /* r_j = S_j s_j - S_j tau_j and w = max_j S_j a_j, written out (no arrays: a leaf of
     * the deepest calls) */
    r[0] = S[0] * s0 - S[0] * tau[0];
    r[1] = S[1] * s1 - S[1] * tau[1];
    r[2] = S[2] * s2 - S[2] * tau[2];
    r[3] = S[3] * s3 - S[3] * tau[3];
    r[4] = S[4] * s4 - S[4] * tau[4];
    r[5] = S[5] * s5 - S[5] * tau[5];
    a0 *= S[0];
    a1 *= S[1];
    a2 *= S[2];
    a3 *= S[3];
    a4 *= S[4];
    a5 *= S[5];
    w = (a0 > w) ? a0 : w;
    w = (a1 > w) ? a1 : w;
    w = (a2 > w) ? a2 : w;
    w = (a3 > w) ? a3 : w;
    w = (a4 > w) ? a4 : w;
    w = (a5 > w) ? a5 : w;
    return w;
}

/* ||S (B T - tau)||^2 and *wabs (lean_resid) */
static msv_real lean_err(const lean_prob *q, const msv_real *T, msv_real *wabs)
{
    msv_real r[6], e = MSV_R(0);
    unsigned j;
    *wabs = lean_resid(q, T, r);
    for (j = 0; j < 6; ++j) {
        e += r[j] * r[j];
    }
    return e;
}

/*
 * A least-norm step must keep the wrench: one that loses it beyond its rounding came from
 * a rank decision at the edge of working precision, and is undone (1: the level ends at
 * the last good point). *e, *w: lean_err before the step, and after it on return.
 */
/* the most an objective e0 = ||r||^2 may become by the wrench's rounding alone, del per
 * axis: it moves |r|^2 by 2 |r| del + del^2, and 1e3 EPS e0 of its own */
static msv_real rounding_limit(msv_real e0, msv_real del)
{
    return e0 + MSV_R(2) * MSV_SQRT(e0) * del + del * del + MSV_R(1e3) * MSV_EPS * e0;
}

static int lean_lost(const lean_prob *q, msv_real *T, const msv_real *T_old, msv_real *e,
                     msv_real *w)
{
    msv_real w1, e1 = lean_err(q, T, &w1), del;
    const msv_real e0 = *e, w0 = *w;
    /* the wrench's rounding in a step along an exact null direction is about
     * del = 256 EPS max_j sum_i |S_j B_ji T_i|, which moves |r|^2 by 2 |r| del + del^2 */
    del = MSV_R(256) * MSV_EPS * (w0 + w1);
    if (e1 > rounding_limit(e0, del)) {
        msv_copy(T, T_old, q->r.n);
        return 1;
    }
    *e = e1;
    *w = w1;
    return 0;
}

/* lean_norm's loop state between its calls: lean_solve runs it, and kkt_residual at a
 * degenerate vertex from its own frame (lean_norm returns LEAN_KKT; lean_norm_kkt goes on
 * with the residual): the deepest call is then not below lean_norm's frame */
typedef struct lean_nstate {
    msv_real e0, w0;                    /* lean_err of T */
    unsigned it;                        /* the iteration (the count when the level ends) */
    unsigned no_release, released;      /* lean_after_move's */
} lean_nstate;

/*
 * The least-norm level: minimise T' W T keeping S B T and the box, from the feasible T.
 * The step is dlt = -(T_U - W^-1 B_U' S G^+ S B_U T_U) (G the row Gram over U, dependent
 * rows dropped): the projection onto the directions that keep the wrench; the multipliers
 * of the fixed bounds for that G^+ are (T_i - W_i^-1 (B' S G^+ S B_U T_U)_i) / c_i. When they
 * are not all of the right sign and G is singular (not unique: a degenerate vertex), the
 * KKT test is kkt_residual's, whose residual gives the descent direction: lean_norm
 * returns LEAN_KKT with the gradient g = W^1/2 T in fac->u.n.z, lean_solve runs
 * kkt_residual and lean_norm_kkt the step along the direction (LEAN_MORE: lean_norm goes
 * on). Iterations from ns->it on; ns->it is their count when the level ends (LEAN_DONE)
 * and q->lim when the budget ends it (LEAN_CAPPED).
 */
#define LEAN_KKT 8
#define LEAN_MORE 16

static MSV_NOINLINE int lean_norm(const lean_prob *q, msv_real *T, unsigned *lo_set,
                                  unsigned *hi_set, lean_nstate *ns, lean_fac *fac)
{
    msv_real *const P = fac->u.n.G;
    msv_real *const T_old = fac->u.n.T_old, *const dlt = fac->u.n.dlt, *const z = fac->u.n.z;
    unsigned it, i, m;
    int free_step = 0; /* (the iteration after a KKT step takes its step in full) */
    for (it = ns->it; it < q->lim; ++it) {
        const unsigned F = *lo_set | *hi_set;
        const unsigned U = q->r.healthy & ~F;
        unsigned block;
        msv_real step = MSV_R(0), xs = q->t.scale, alpha;
        if (!free_step) {
            if (!fac->have || U != fac->U) {
                /* the factor of the last iteration (or of lean_level) serves while the free
                 * set is the same */
                fac->dropped = (unsigned char)row_factor(q, U, P);
                fac->U = U;
                fac->have = 1;
                fac->have_v = 0;
            }
            lean_wrench(q, T, U, z);
            pchol_solve6(P, fac->dropped, z);
            /* dlt = W^-1 B' S z - T; over F: -c_i times the bound's multiplier */
            step = lean_back_norm(q, z, T, U, dlt, &xs);
        }
        /* after a full step (no bound reached) the multipliers of the fixed bounds are those
         * of the step: it lands in the range of W^-1 B_U' S and keeps the wrench, so its
         * G^+ S B_U T_U is the same z; dlt over F is still theirs */
        free_step = 0;
        if (!(step > MSV_R(0))) {
            msv_real best = MSV_R(0);
            unsigned pick = NM;
            for (m = F & q->r.healthy; m != 0u; m &= m - 1u) {
                msv_real v;
                i = LOW_BIT(m);
                v = -dlt[i] / q->c[i];
                v = (*lo_set & (1u << i)) ? v : -v;
                if (!(ns->no_release & (1u << i)) && v < -q->t.tol_n && v < best) {
                    best = v;
                    pick = i;
                }
            }
            if (pick == NM) {
                ns->it = it + 1u;
                return LEAN_DONE;
            }
            if (fac->dropped != 0u && lean_vertex_ok(q, fac, dlt, F & q->r.healthy, *lo_set)) {
                ns->it = it + 1u;
                return LEAN_DONE;
            }
            if (fac->dropped == 0u || (fac->mode & LEAN_BUDGET)) {
                /* release the most negative multiplier; at a degenerate vertex (the
                 * multipliers not unique) only in a budgeted call, whose work the
                 * non-negative least squares below would not bound (docs/allocation.md,
                 * "A step budget") */
                ns->released = 1u << pick;
                *lo_set &= ~ns->released;
                *hi_set &= ~ns->released;
                continue;
            }
            /* a degenerate vertex: the non-negative least squares of kkt_residual, on the
             * gradient g = W^1/2 T (in z) */
            for (i = 0; i < q->r.n; ++i) {
                z[i] = T[i] / q->c[i];
            }
            ns->it = it;
            return LEAN_KKT;
        }
        msv_copy(T_old, T, q->r.n);
        block = lean_move(q, T, dlt, U, MSV_R(1), xs, lo_set, hi_set, &alpha);
        /* a step that loses the wrench ends the level at the last good point */
        if (lean_lost(q, T, T_old, &ns->e0, &ns->w0)) {
            ns->it = it + 1u;
            return LEAN_DONE;
        }
        lean_after_move(q, block, alpha, step, xs, &ns->released, &ns->no_release);
        free_step = (block == NM);
    }
    ns->it = q->lim;
    return LEAN_CAPPED;
}

/* the step of lean_norm's iteration ns->it along kkt_residual's residual r (in
 * fac->u.n.dlt; g in fac->u.n.z): LEAN_DONE when it proves the vertex optimal (or its
 * direction is blocked at once, or loses the wrench), else LEAN_MORE */
static MSV_NOINLINE int lean_norm_kkt(const lean_prob *q, msv_real *T, unsigned *lo_set,
                                      unsigned *hi_set, lean_nstate *ns, lean_fac *fac)
{
    msv_real *const T_old = fac->u.n.T_old, *const dlt = fac->u.n.dlt;
    const msv_real *const g = fac->u.n.z, *const r = dlt;
    const unsigned F = *lo_set | *hi_set;
    unsigned U = q->r.healthy & ~F, block, i, released = 0u;
    msv_real rmax = MSV_R(0), gmax = MSV_R(0), gd = MSV_R(0), curv = MSV_R(0), f = MSV_R(0);
    msv_real step = MSV_R(0), xs = q->t.scale, alpha, tmax;
    ns->it += 1u; /* this iteration counts, whatever its end */
    for (i = 0; i < q->r.n; ++i) {
        rmax = (MSV_FABS(r[i]) > rmax) ? MSV_FABS(r[i]) : rmax;
        gmax = (MSV_FABS(g[i]) > gmax) ? MSV_FABS(g[i]) : gmax;
    }
    /* a residual at the rounding level of the projected gradient proves nothing */
    if (!(rmax > MSV_R(64) * MSV_EPS * (MSV_R(1) + (msv_real)q->r.n) * gmax)) {
        return LEAN_DONE;
    }
    for (i = 0; i < q->r.n; ++i) {
        /* a fixed thruster moves with the direction when it points inwards by more than
         * sqrt(EPS) of the direction */
        const msv_real inward = (*lo_set & (1u << i)) ? -r[i] : r[i];
        msv_real d = -r[i];
        if (F & q->r.healthy & (1u << i)) {
            if (inward > MSV_SQRT(MSV_EPS) * rmax) {
                released |= 1u << i;
            } else {
                d = MSV_R(0);
            }
        }
        gd += g[i] * d;
        curv += d * d;
        f += g[i] * g[i];
        dlt[i] = q->c[i] * d; /* thrust units */
    }
    if (!(gd < MSV_R(0)) || !(curv > MSV_R(0)) ||
        !(gd * gd > MSV_R(2e3) * MSV_EPS * f * curv)) {
        return LEAN_DONE;
    }
    *lo_set &= ~released;
    *hi_set &= ~released;
    U |= released;
    tmax = -gd / curv; /* the exact minimiser along the direction */
    for (i = 0; i < q->r.n; ++i) {
        xs = (MSV_FABS(T[i]) > xs) ? MSV_FABS(T[i]) : xs;
        step = (MSV_FABS(dlt[i]) > step) ? MSV_FABS(dlt[i]) : step;
    }
    msv_copy(T_old, T, q->r.n);
    block = lean_move(q, T, dlt, U, tmax, xs, lo_set, hi_set, &alpha);
    /* a step that loses the wrench ends the level at the last good point; a descent
     * direction blocked at once is optimal to precision */
    if (lean_lost(q, T, T_old, &ns->e0, &ns->w0) ||
        !(alpha * step > MSV_R(64) * q->t.tol_x * xs)) {
        return LEAN_DONE;
    }
    ns->released = released;
    lean_after_move(q, block, alpha, step, xs, &ns->released, &ns->no_release);
    return LEAN_MORE;
}
/* the warm start and its guarantee: what the solve starts from, and with which working set */
typedef struct lean_start {
    const msv_real *t_start;  /* NULL: cold */
    unsigned lo_set, hi_set;  /* the warm working set (sanitised by lean_solve) */
    unsigned bounded;         /* thrusters with a finite box in this sample */
    unsigned budget;          /* iterations of this call (0: the allocator's own bound) */
} lean_start;

/* ||S (B T - tau)||^2 (the wrench over the healthy thrusters, failed ones are at 0) and the
 * residual y = S B T - S tau */
static msv_real lean_obj(const lean_prob *q, const msv_real *T, msv_real y[6])
{
    msv_real e = MSV_R(0);
    unsigned j;
    lean_wrench(q, T, q->r.healthy, y);
    for (j = 0; j < 6u; ++j) {
        y[j] -= q->r.a->wrench_weight[j] * q->tau[j];
        e += y[j] * y[j];
    }
    return e;
}

/* the warm start (in its own frame, gone before the solve): the warm set made safe
 * (healthy thrusters with a bound, on one side only), its thrusters on their bounds and
 * the others at t_start clipped; it replaces the clipped pseudo-inverse T when its
 * objective is not larger */
static MSV_NOINLINE int lean_warm_pick(const lean_prob *q, const lean_start *ws, msv_real *T,
                                       unsigned *lo_set, unsigned *hi_set, msv_real r0[6])
{
    const unsigned both = ws->lo_set & ws->hi_set;
    const unsigned wl = ws->lo_set & ws->bounded & q->r.healthy & ~both;
    const unsigned wh = ws->hi_set & ws->bounded & q->r.healthy & ~both;
    const msv_real *B = &q->r.a->B[0][0], *S = q->r.a->wrench_weight, *ts = ws->t_start;
    const msv_real *const lo = q->lo, *const hi = q->hi;
    msv_real Tw[NM], rw[6], y0 = 0, y1 = 0, y2 = 0, y3 = 0, y4 = 0, y5 = 0, e = MSV_R(0);
    unsigned i;
    if ((wl | wh) == 0u) {
        return 0;
    }
    for (i = 0; i < q->r.n; ++i) {
        const msv_real l = lo[i], h = hi[i];
        msv_real x = ts[i];
        x = (x > h) ? h : ((x < l) ? l : x);
        x = (wl & (1u << i)) ? l : ((wh & (1u << i)) ? h : x);
        if (q->r.healthy & (1u << i)) {
            /* its wrench in the same pass (lean_obj's sums) */
            Tw[i] = x;
            y0 += B[i] * x;
            y1 += B[NM + i] * x;
            y2 += B[2u * NM + i] * x;
            y3 += B[3u * NM + i] * x;
            y4 += B[4u * NM + i] * x;
            y5 += B[5u * NM + i] * x;
        } else {
            Tw[i] = MSV_R(0);
        }
    }
    rw[0] = S[0] * y0;
    rw[1] = S[1] * y1;
    rw[2] = S[2] * y2;
    rw[3] = S[3] * y3;
    rw[4] = S[4] * y4;
    rw[5] = S[5] * y5;
    for (i = 0; i < 6u; ++i) {
        rw[i] -= S[i] * q->tau[i];
        e += rw[i] * rw[i];
    }
    /* the residual of the one chosen is the first of lean_level (r0) */
    if (e <= lean_obj(q, T, r0)) {
        msv_copy(T, Tw, q->r.n);
        msv_copy6(r0, rw);
        *lo_set = wl;
        *hi_set = wh;
    }
    return 1;
}

/*
 * The guarantee of every solve: its first level never ends above its start (the clipped
 * pseudo-inverse, or the warm start when that was not worse). The level's steps lower the
 * objective, but one at the edge of working precision (an ill-conditioned free set: found
 * by the fuzzer) may raise it, and leave a later one to make up for it, which a budget may
 * stop first (fuzz/README.md, defect 5), or which may not come at all (defect 6: a vehicle
 * of extreme scales, the end 9 times the start). alloc_finish checks the end against the
 * start's objective lean_solve leaves in bx->e_start plus the rounding of the end's
 * wrench, and replaces one above it by the clipped start
 * (clipped_start).
 */
/* the one-level solve (no priorities), from the clipped pseudo-inverse T with its working
 * set, or from the warm start when that is not worse */
static MSV_NOINLINE void lean_solve(const msv_alloc *a, const msv_real tau[6], alloc_box *bx,
                                    const lean_start *ws, msv_alloc_res *out)
{
    const msv_real *const lo = bx->lo, *const hi = bx->hi;
    msv_real *const T = out->thrust;
    unsigned *const lo_set = &bx->lo_set, *const hi_set = &bx->hi_set, *const sat = &bx->sat;
    const msv_real scale = bx->scale;
    lean_prob q;
    lean_fac fac; /* the work buffer of both levels and the KKT test (lean_fac) */
    /* the hand-over: in, lean_level's first residual, from the warm start's choice; out,
     * lean_err of its end (e, wabs), when its last iteration had them */
    msv_real *const hand = fac.u.l.hand;
    unsigned its = 0u, budget = (ws->budget != 0u) ? ws->budget : 0xFFFFu;
    int lv;
    fac.have = 0;
    fac.e0 = MSV_R(0); /* (lean_level sets it at its first iteration: lim >= 1) */
    fac.mode = (ws->budget != 0u) ? LEAN_BUDGET : 0u;
    q.r.a = a;
    q.r.c = q.c;
    q.r.n = a->n;
    q.r.healthy = all_mask(a->n) & ~a->fault_mask;
    q.lo = lo;
    q.hi = hi;
    q.tau = tau;
    solve_tolerances(a, q.r.healthy, tau, scale, q.c, &q.t);
    q.lim = (a->max_iter < budget) ? a->max_iter : budget;
    if (ws->t_start != NULL) {
        fac.mode |= lean_warm_pick(&q, ws, T, lo_set, hi_set, hand) ? LEAN_R0 : 0u;
    }
    lv = lean_level(&q, T, lo_set, hi_set, &its, sat, &fac);
    if (lv & LEAN_CAPPED) {
        out->capped = 1;
    }
    out->iterations += its;
    budget -= its;
    if (lv & LEAN_UNIQUE) {
        /* the least-norm level: optimal at once, one iteration when the budget has one */
        out->iterations += (budget != 0u) ? 1u : 0u;
    } else if (budget == 0u) {
        out->capped = 1; /* the least-norm level is left to the next sample */
    } else {
        lean_nstate ns;
        int k;
        q.lim = (a->max_iter < budget) ? a->max_iter : budget;
        ns.it = 0u;
        ns.no_release = 0u;
        ns.released = 0u;
        if (lv & LEAN_EW) {
            ns.e0 = hand[0]; /* lean_err of this T, from lean_level's last iteration */
            ns.w0 = hand[1];
        } else {
            ns.e0 = lean_err(&q, T, &ns.w0);
        }
        do {
            k = lean_norm(&q, T, lo_set, hi_set, &ns, &fac);
            if (k == LEAN_KKT) {
                /* fac.u.n.G: kkt_residual's scratch (the factor is formed again) */
                (void)kkt_residual(&q.r, ALL_AXES, *lo_set, *hi_set, q.t.tol_n, fac.u.n.z,
                                   fac.u.n.dlt, fac.u.n.G);
                fac.have = 0;
                fac.have_v = 0;
                k = lean_norm_kkt(&q, T, lo_set, hi_set, &ns, &fac);
            }
        } while (k == LEAN_MORE);
        if (k == LEAN_CAPPED) {
            out->capped = 1;
        }
        out->iterations += ns.it;
    }
    bx->e_start = fac.e0; /* (alloc_finish's exit guard) */
}

/*
 * The start of every call, in a frame of its own (gone while the solve runs): the
 * pseudo-inverse thrust T, the box (bx->lo, bx->hi) and the bounds T violates
 * (bx->lo_set, bx->hi_set); when there are any, T clipped to them (the first working set,
 * and the answer of MSV_ALLOC_CLIP) and the thrust scale of the tolerances (bx->scale).
 * Returns the thrusters with a finite box.
 */
static MSV_NOINLINE unsigned alloc_start(const msv_alloc *a, const msv_real tau[6],
                                         const msv_real *t_prev, msv_real dt, alloc_box *bx,
                                         msv_real *T)
{
    msv_real *const lo = &bx->lo[0], *const hi = &bx->hi[0];
    msv_real scale = MSV_R(0);
    const unsigned healthy = all_mask(a->n) & ~a->fault_mask;
    unsigned i, lo_set = 0u, hi_set = 0u, bounded = 0u;
    apply_pinv(&a->pinv[0][0], a->n, tau, T);
    if (t_prev == NULL && a->use_limits) {
        /* the common case: the thrust limits are the box */
        for (i = 0; i < a->n; ++i) {
            const unsigned bit = 1u << i;
            if (healthy & bit) {
                const msv_real t = T[i], l = a->t_min[i], h = a->t_max[i];
                lo[i] = l;
                hi[i] = h;
                hi_set |= (t > h) ? bit : 0u;
                lo_set |= (t < l) ? bit : 0u;
            } else {
                T[i] = MSV_R(0);
                lo[i] = MSV_R(0);
                hi[i] = MSV_R(0);
            }
        }
        bounded = healthy;
    }
    for (i = 0; i < a->n && !(t_prev == NULL && a->use_limits); ++i) {
        int b = 0;
        if (healthy & (1u << i)) {
            thruster_box(a, i, t_prev, dt, &b, &lo[i], &hi[i]);
            if (b) {
                bounded |= 1u << i;
                if (T[i] > hi[i]) {
                    hi_set |= 1u << i;
                } else if (T[i] < lo[i]) {
                    lo_set |= 1u << i;
                }
            } else {
                /* unbounded (a rate limit on others only): a box far beyond the thrust
                 * the pseudo-inverse asks of it */
                lo[i] = -MSV_R(1e6) * (MSV_FABS(T[i]) + MSV_R(1));
                hi[i] = MSV_R(1e6) * (MSV_FABS(T[i]) + MSV_R(1));
            }
        } else {
            T[i] = MSV_R(0);
            lo[i] = MSV_R(0);
            hi[i] = MSV_R(0);
        }
    }
    if ((lo_set | hi_set) != 0u) {
        /* clip: the first working set (and the answer of MSV_ALLOC_CLIP), and the thrust
         * scale of the tolerances: the largest finite bound (or, for an unbounded thruster,
         * its pseudo-inverse thrust); the fault set's when the limits are the box (bounded =
         * healthy), else formed in the same pass */
        if (t_prev == NULL && a->use_limits) {
            unsigned m;
            scale = a->lim_scale;
            for (m = lo_set | hi_set; m != 0u; m &= m - 1u) {
                i = LOW_BIT(m);
                T[i] = (hi_set & (1u << i)) ? hi[i] : lo[i];
            }
        } else {
            for (i = 0; i < a->n; ++i) {
                const unsigned bit = 1u << i;
                T[i] = (hi_set & bit) ? hi[i] : ((lo_set & bit) ? lo[i] : T[i]);
                if (bounded & bit) {
                    scale = (MSV_FABS(lo[i]) > scale) ? MSV_FABS(lo[i]) : scale;
                    scale = (MSV_FABS(hi[i]) > scale) ? MSV_FABS(hi[i]) : scale;
                } else if (healthy & bit) {
                    scale = (MSV_FABS(T[i]) > scale) ? MSV_FABS(T[i]) : scale;
                }
            }
        }
    }
    bx->scale = scale;
    bx->lo_set = lo_set;
    bx->hi_set = hi_set;
    bx->sat = 0u;
    return bounded;
}

/* the rounding of the wrench of T, per axis (as lean_lost's: 256 EPS max_j sum_i
 * |S_j B_ji T_i|), for the exit guard; its terms formed only when the guard has a case */
static MSV_NOINLINE msv_real guard_del(const msv_alloc *a, const msv_real *T)
{
    msv_real m = MSV_R(0);
    unsigned i, j;
    for (j = 0; j < 6u; ++j) {
        msv_real t = MSV_R(0);
        for (i = 0; i < a->n; ++i) {
            t += MSV_FABS(a->B[j][i] * T[i]);
        }
        t *= MSV_FABS(a->wrench_weight[j]);
        m = (t > m) ? t : m;
    }
    return MSV_R(256) * MSV_EPS * m;
}

/*
 * The end of every call, in a frame of its own: B T with the finiteness of T, the exit
 * guard of a lean solve (e_start >= 0: its first level's objective against its
 * limit; above it, the clipped start is the answer) and the limited axes.
 */
static MSV_NOINLINE msv_status alloc_finish(const msv_alloc *a, const msv_real tau[6],
                                            const alloc_box *bx, lean_start *ws,
                                            msv_alloc_res *out)
{
    msv_real *const T = out->thrust;
    const msv_real e0 = bx->e_start;
    msv_real tnorm = MSV_R(0), fin = MSV_R(0);
    unsigned i, j, lo_set, hi_set;
    {
        /* B T (msv_matB_vec's sums: each row in thruster order) with the finiteness of T in
         * the same pass: T - T is 0 for every finite T and NaN otherwise */
        const msv_real *B = &a->B[0][0];
        msv_real s0 = MSV_R(0), s1 = MSV_R(0), s2 = MSV_R(0), s3 = MSV_R(0), s4 = MSV_R(0),
                 s5 = MSV_R(0);
        for (i = 0; i < a->n; ++i) {
            const msv_real t = T[i];
            fin += t - t;
            s0 += B[i] * t;
            s1 += B[NM + i] * t;
            s2 += B[2u * NM + i] * t;
            s3 += B[3u * NM + i] * t;
            s4 += B[4u * NM + i] * t;
            s5 += B[5u * NM + i] * t;
        }
        if (!(fin == MSV_R(0))) {
            msv_zero(out->thrust, MSV_MAX_THRUSTERS);
            msv_zero(out->tau_achieved, 6);
            out->sat_mask = 0u;
            return MSV_E_NONFINITE;
        }
        out->tau_achieved[0] = s0;
        out->tau_achieved[1] = s1;
        out->tau_achieved[2] = s2;
        out->tau_achieved[3] = s3;
        out->tau_achieved[4] = s4;
        out->tau_achieved[5] = s5;
        fin = (s0 - s0) + (s1 - s1) + (s2 - s2) + (s3 - s3) + (s4 - s4) + (s5 - s5);
        if (e0 >= MSV_R(0) && fin == MSV_R(0)) {
            /* a lean solve: its first level's objective against its limit */
            const msv_real *S = a->wrench_weight;
            msv_real e = MSV_R(0);
            for (j = 0; j < 6; ++j) {
                const msv_real d = S[j] * out->tau_achieved[j] - S[j] * tau[j];
                e += d * d;
            }
            /* above the start beyond its relative rounding, then beyond the rounding of the
             * end's wrench (guard_del: the wrench's own terms, not a bound of the box,
             * which may be far beyond them: fuzz/README.md, defect 7) */
            if (e > e0 + MSV_R(1e3) * MSV_EPS * e0 &&
                e > rounding_limit(e0, guard_del(a, T))) {
                clipped_start(a, tau, bx, T, &lo_set, &hi_set);
                out->sat_mask = lo_set | hi_set;
                ws->lo_set = lo_set;
                ws->hi_set = hi_set;
                msv_matB_vec(B, a->n, T, out->tau_achieved);
                fin = MSV_R(0);
                for (j = 0; j < 6; ++j) {
                    fin += out->tau_achieved[j] - out->tau_achieved[j];
                }
            }
        }
    }
    if (!(fin == MSV_R(0))) {
        /* finite thrusts whose wrench overflows (huge lever arms): no usable output */
        msv_zero(out->thrust, MSV_MAX_THRUSTERS);
        msv_zero(out->tau_achieved, 6);
        out->sat_mask = 0u;
        return MSV_E_NONFINITE;
    }
    for (j = 0; j < 6; ++j) {
        if (MSV_FABS(tau[j]) > tnorm) {
            tnorm = MSV_FABS(tau[j]);
        }
    }
    tnorm = MSV_SQRT(MSV_EPS) * (tnorm + MSV_R(1));
    for (j = 0; j < 6; ++j) {
        if (MSV_FABS(out->tau_achieved[j] - tau[j]) > tnorm) {
            out->axis_limited |= 1u << j;
        }
    }
    return MSV_OK;
}

static MSV_INLINE msv_status alloc_core(const msv_alloc *a, const msv_real tau[6],
                                        const msv_real *t_prev, msv_real dt, lean_start *ws,
                                        msv_alloc_res *out)
{
    msv_real *T = out->thrust; /* worked on in place (zero on error) */
    alloc_box bx;
    const unsigned healthy = all_mask(a->n) & ~a->fault_mask;
    unsigned i, lo_set, hi_set;
    unsigned bounded;
    bx.e_start = MSV_R(-1); /* (set by a lean solve) */
    bounded = alloc_start(a, tau, t_prev, dt, &bx, T);
    lo_set = bx.lo_set;
    hi_set = bx.hi_set;
    if ((lo_set | hi_set) != 0u) {
        out->sat_mask = lo_set | hi_set;
        if (a->method != (unsigned)MSV_ALLOC_CLIP) {
            if (a->n_levels <= 1u) {
                ws->bounded = bounded;
                lean_solve(a, tau, &bx, ws, out);
            } else {
                general_solve(a, tau, &bx, out);
            }
            lo_set = bx.lo_set;
            hi_set = bx.hi_set;
            out->sat_mask = bx.sat & healthy;
            ws->lo_set = lo_set & healthy; /* the working set this solve ends with */
            ws->hi_set = hi_set & healthy;
            for (i = 0; i < a->n && a->fault_mask != 0u; ++i) {
                if (!(healthy & (1u << i))) {
                    T[i] = MSV_R(0);
                }
            }
        }
    }
    return alloc_finish(a, tau, &bx, ws, out);
}

#if defined(__GNUC__)
#define MSV_INLINE_ENTRY __attribute__((always_inline)) inline
#else
#define MSV_INLINE_ENTRY inline
#endif

/* a refused call: every result zero */
static msv_status entry_fail(msv_alloc_res *out, msv_status st)
{
    msv_zero(out->thrust, MSV_MAX_THRUSTERS);
    msv_zero(out->tau_achieved, 6);
    out->sat_mask = 0u;
    out->axis_limited = 0u;
    out->iterations = 0u;
    out->capped = 0;
    return st;
}

/* the checks of every entry point (inlined into each: no extra call on the fast path) */
static MSV_INLINE_ENTRY msv_status alloc_entry(const msv_alloc *a, const msv_real tau[6],
                                               const msv_real *t_prev, msv_real dt,
                                               lean_start *ws, msv_alloc_res *out)
{
    if (a->n == 0u) { /* not initialised */
        return entry_fail(out, MSV_E_NOT_INIT);
    }
    {
        /* x - x is 0 for every finite x and NaN otherwise */
        msv_real z = MSV_R(0);
        unsigned i;
        for (i = 0; i < 6u; ++i) {
            z += tau[i] - tau[i];
        }
        if (ws->t_start != NULL && t_prev != NULL && t_prev != ws->t_start) {
            const msv_real *p = ws->t_start;
            for (i = 0; i < a->n; ++i) {
                z += (t_prev[i] - t_prev[i]) + (p[i] - p[i]);
            }
        } else if (ws->t_start != NULL) {
            /* (the controller passes its last thrust as both) */
            const msv_real *p = ws->t_start;
            for (i = 0; i < a->n; ++i) {
                z += p[i] - p[i];
            }
        } else if (t_prev != NULL) {
            for (i = 0; i < a->n; ++i) {
                z += t_prev[i] - t_prev[i];
            }
        }
        if (t_prev != NULL) {
            z += dt - dt;
        }
        if (!(z == MSV_R(0))) {
            return entry_fail(out, MSV_E_NONFINITE);
        }
    }
    if (t_prev != NULL) {
        if (!(dt > MSV_R(0))) {
            return entry_fail(out, MSV_E_DT);
        }
        if (!a->use_rate) {
            t_prev = NULL;
        }
    }
    /* what alloc_core does not always write (it writes thrust[0 .. n-1], and tau_achieved
     * or zeroes it): out as if zeroed whole, without a memset on every call */
    {
        unsigned i;
        for (i = a->n; i < (unsigned)NM; ++i) {
            out->thrust[i] = MSV_R(0);
        }
    }
    out->sat_mask = 0u;
    out->axis_limited = 0u;
    out->iterations = 0u;
    out->capped = 0;
    return alloc_core(a, tau, t_prev, dt, ws, out);
}

/*
 * Every entry point's call: the checks, the fast path and the solve's set-up in one frame
 * (alloc_entry and alloc_core inlined here only: one copy of their code), with the warm
 * start of out->warm and t_start (cold when t_start is NULL; max_iter 0: no budget). The
 * controller's step calls it directly (msv_internal.h); the public entry points through
 * alloc_public.
 */
msv_status msv_alloc_call(const msv_alloc *a, const msv_real tau[6], const msv_real *t_prev,
                          msv_real dt, const msv_real *t_start, unsigned max_iter,
                          msv_alloc_res *out)
{
    lean_start ws;
    msv_status st;
    ws.bounded = 0u;
    ws.t_start = t_start;
    ws.lo_set = out->warm.lo_set;
    ws.hi_set = out->warm.hi_set;
    ws.budget = max_iter;
    st = alloc_entry(a, tau, t_prev, dt, &ws, out);
    if (st == MSV_OK) {
        /* the set this call ends with (none: the pseudo-inverse fitted, or priorities) */
        out->warm.lo_set = (ws.bounded != 0u) ? ws.lo_set : 0u;
        out->warm.hi_set = (ws.bounded != 0u) ? ws.hi_set : 0u;
    }
    return st;
}

/* the public entry points: msv_alloc_call with its results copied into *out (a NULL a,
 * tau or out: nothing written) */
static MSV_NOINLINE msv_status alloc_public(const msv_alloc *a, const msv_real tau[6],
                                            const msv_real *t_prev, msv_real dt,
                                            const msv_real *t_start, unsigned max_iter,
                                            msv_alloc_warm *warm, msv_alloc_out *out)
{
    msv_alloc_res r;
    msv_status st;
    if (a == NULL || tau == NULL || out == NULL) {
        return MSV_E_NULL;
    }
    r.thrust = out->thrust;
    r.tau_achieved = out->tau_achieved;
    /* without a warm start (warm NULL): a cold start with no budget, its set not kept */
    r.warm.lo_set = (warm != NULL) ? warm->lo_set : 0u;
    r.warm.hi_set = (warm != NULL) ? warm->hi_set : 0u;
    r.sat_mask = 0u; /* (msv_alloc_call sets them: cppcheck wants r whole) */
    r.axis_limited = 0u;
    r.iterations = 0u;
    r.capped = 0;
    st = msv_alloc_call(a, tau, t_prev, dt, t_start, max_iter, &r);
    if (st == MSV_OK && warm != NULL) {
        *warm = r.warm;
    }
    out->sat_mask = r.sat_mask;
    out->axis_limited = r.axis_limited;
    out->iterations = r.iterations;
    out->capped = r.capped;
    return st;
}

msv_status msv_alloc_run(const msv_alloc *a, const msv_real tau[6], msv_alloc_out *out)
{
    return alloc_public(a, tau, NULL, MSV_R(0), NULL, 0u, NULL, out);
}

msv_status msv_alloc_run_rate(const msv_alloc *a, const msv_real tau[6], const msv_real *t_prev,
                              msv_real dt, msv_alloc_out *out)
{
    return alloc_public(a, tau, t_prev, dt, NULL, 0u, NULL, out);
}

msv_status msv_alloc_run_warm(const msv_alloc *a, const msv_real tau[6], const msv_real *t_prev,
                              msv_real dt, const msv_real *t_start, unsigned max_iter,
                              msv_alloc_warm *warm, msv_alloc_out *out)
{
    if (warm == NULL) {
        if (out != NULL) {
            memset(out, 0, sizeof *out);
        }
        return MSV_E_NULL;
    }
    return alloc_public(a, tau, t_prev, dt, t_start, max_iter, warm, out);
}

msv_status msv_alloc_warm_clear(msv_alloc_warm *warm)
{
    if (warm == NULL) {
        return MSV_E_NULL;
    }
    warm->lo_set = 0u;
    warm->hi_set = 0u;
    return MSV_OK;
}

msv_status msv_alloc_wrench(const msv_alloc *a, const msv_real *thrust, msv_real tau[6])
{
    if (a == NULL || thrust == NULL || tau == NULL) {
        return MSV_E_NULL;
    }
    if (a->n == 0u) { /* not initialised */
        return MSV_E_NOT_INIT;
    }
    if (!msv_all_finite(thrust, a->n)) {
        return MSV_E_NONFINITE;
    }
    msv_matB_vec(&a->B[0][0], a->n, thrust, tau);
    return msv_all_finite(tau, 6) ? MSV_OK : MSV_E_NONFINITE;
}
