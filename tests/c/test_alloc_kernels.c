/*
 * The allocator's written-out kernels (c_src/alloc/kernels.inc) against their generic forms,
 * bit for bit, on random inputs: each written-out kernel claims the same operations in the
 * same order as the generic one, so no tolerance applies: the results must be the same
 * values (memcmp), in the double and in the float build.
 *
 *   pchol6 / pchol (m = 6)           rows_gram6 / rows_gram (the six rows in axis order)
 *   pchol_solve6 / pchol_solve (6)   rows_mul6 / rows_mul_any, rows_back6 / rows_back_any
 *   lean_col_solve (3 .. 6 columns, padded to 6 x 6) / pchol and pchol_solve (m columns)
 *   row_gram / the loop over the packed entries of sum_i (c_i^2 b_ri) b_si, b_i = S B_i
 *   gram_null / the back substitution v_k = (-l_jk - sum_(k < m < j) L_mk v_m) / L_kk
 *
 * The kernels are static: this file includes them (test only; nothing is exported).
 * The inputs are Grams of random columns, some with dependent rows (exact multiples of
 * earlier ones, so that the rank decisions drop them), random weights and random sets of
 * thrusters, so that every branch of the written-out kernels (a dropped column in every
 * position) is compared too.
 */
#include "check.h"

#include "../../c_src/alloc/alloc_shared.h"
#include "../../c_src/alloc/kernels.inc"

#define CASES 3000u

/* xorshift32: uniform in [lo, hi) */
static double uni(unsigned *s, double lo, double hi)
{
    unsigned x = *s;
    x ^= x << 13;
    x ^= x >> 17;
    x ^= x << 5;
    *s = x;
    return lo + (hi - lo) * ((double)x / 4294967296.0);
}

static unsigned all_bits(unsigned n)
{
    return (n >= 32u) ? 0xFFFFFFFFu : ((1u << n) - 1u);
}

static unsigned bits(unsigned *s, unsigned n)
{
    return (unsigned)uni(s, 0.0, 4294967296.0) & all_bits(n);
}

static int same(const msv_real *a, const msv_real *b, unsigned n)
{
    return memcmp(a, b, n * sizeof(msv_real)) == 0;
}

/* a random allocator's rows: B (6 x NM; an exact zero now and then, as a thruster without
 * a moment arm has), S and c = W^-1/2 */
static void random_rows(unsigned *s, msv_alloc *a, msv_real c[NM], lsq_rows *p)
{
    unsigned i, j;
    memset(a, 0, sizeof *a);
    a->n = (unsigned char)NM;
    for (j = 0; j < 6u; ++j) {
        a->wrench_weight[j] = (msv_real)uni(s, 0.25, 4.0);
        for (i = 0; i < NM; ++i) {
            a->B[j][i] = (uni(s, 0.0, 1.0) < 0.1) ? R(0) : (msv_real)uni(s, -2.0, 2.0);
        }
    }
    for (i = 0; i < NM; ++i) {
        c[i] = (msv_real)uni(s, 0.2, 5.0);
    }
    p->a = a;
    p->n = NM;
    p->healthy = bits(s, NM);
    p->c = c;
}

/* the packed Gram of k random columns of 6 rows; row `dep` (6: none) twice row 0 */
static void random_gram(unsigned *s, unsigned k, unsigned dep, msv_real G[21])
{
    msv_real X[6][NM];
    unsigned r, q, i;
    for (r = 0; r < 6u; ++r) {
        for (i = 0; i < k; ++i) {
            X[r][i] = (dep < 6u && r == dep) ? R(2) * X[0][i] : (msv_real)uni(s, -1.0, 1.0);
        }
    }
    for (r = 0; r < 6u; ++r) {
        for (q = 0; q <= r; ++q) {
            msv_real g = R(0);
            for (i = 0; i < k; ++i) {
                g += X[r][i] * X[q][i];
            }
            G[TRI(r) + q] = g;
        }
    }
}

static void check_cholesky(unsigned *s, unsigned *dropped_seen)
{
    msv_real G[21], L6[21], L[21], z6[6], z[6];
    const unsigned k = 3u + (unsigned)uni(s, 0.0, (double)(NM - 2u)); /* 3 .. NM columns */
    const unsigned dep = (unsigned)uni(s, 1.0, 8.0);                  /* 1 .. 5, or none */
    const int exact = uni(s, 0.0, 1.0) < 0.2; /* level_dep's factor: nothing dropped */
    const msv_real own = exact ? R(0) : RANK_OWN, mx = exact ? R(0) : RANK_MAX;
    unsigned d6, d, j;
    random_gram(s, k, dep, G);
    memcpy(L6, G, sizeof G);
    memcpy(L, G, sizeof G);
    d6 = pchol6(L6, own, mx);
    d = pchol(L, 6u, own, mx);
    CHECK(d6 == d);
    CHECK(same(L6, L, 21u));
    *dropped_seen |= d;
    for (j = 0; j < 6u; ++j) {
        z6[j] = z[j] = (msv_real)uni(s, -10.0, 10.0);
    }
    pchol_solve6(L6, d6, z6);
    pchol_solve(L, 6u, d, z);
    CHECK(same(z6, z, 6u));
}

static void check_col_solve(unsigned *s)
{
    /* a packed m x m column Gram of 1 .. 6 columns (3 .. 6: the padded kernels; the
     * generic path otherwise), the last one now and then a multiple of the first */
    msv_real P[21], Q[21], z[6], zq[6], X[6][6];
    const unsigned m = 1u + (unsigned)uni(s, 0.0, 6.0);
    unsigned u, v, i, d, dq;
    for (u = 0; u < m; ++u) {
        for (i = 0; i < 6u; ++i) {
            X[u][i] = (u == m - 1u && m > 1u && uni(s, 0.0, 1.0) < 0.3)
                          ? R(-3) * X[0][i]
                          : (msv_real)uni(s, -1.0, 1.0);
        }
    }
    for (u = 0; u < m; ++u) {
        for (v = 0; v <= u; ++v) {
            msv_real g = R(0);
            for (i = 0; i < 6u; ++i) {
                g += X[u][i] * X[v][i];
            }
            P[TRI(u) + v] = Q[TRI(u) + v] = g;
        }
    }
    for (u = 0; u < m; ++u) {
        z[u] = zq[u] = (msv_real)uni(s, -5.0, 5.0);
    }
    d = lean_col_solve(P, m, z);
    dq = pchol(Q, m, RANK_OWN, RANK_MAX);
    pchol_solve(Q, m, dq, zq);
    CHECK(d == dq);
    CHECK(same(P, Q, TRI(m)));
    CHECK(same(z, zq, m));
}

static void check_rows(unsigned *s)
{
    msv_alloc a;
    msv_real c[NM], G6[21], G[21], scratch[6], v[NM], z[6], y6[6], y[6], o6[NM], o[NM];
    lsq_rows p;
    unsigned char ax[6];
    unsigned U, i, m;
    random_rows(s, &a, c, &p);
    memset(o6, 0, sizeof o6);
    memset(o, 0, sizeof o);
    m = level_rows(ALL_AXES, 0u, ax, NULL); /* 0 .. 5: the six rows in axis order */
    CHECK(m == 6u && rows_all(ax, m));
    /* the Gram: any set of columns (a failed thruster's is 0 in rows_gram's sums) */
    U = bits(s, NM);
    rows_gram6(&p, U, G6);
    rows_gram(&p, ax, m, U, G, scratch);
    CHECK(same(G6, G, 21u));
    /* the products: U within the healthy, as at every call */
    U &= p.healthy;
    for (i = 0; i < NM; ++i) {
        v[i] = (msv_real)uni(s, -100.0, 100.0);
    }
    for (i = 0; i < 6u; ++i) {
        z[i] = (msv_real)uni(s, -3.0, 3.0);
    }
    rows_mul6(&p, U, v, y6);
    rows_mul_any(&p, ax, m, U, v, y);
    CHECK(same(y6, y, 6u));
    rows_mul(&p, ax, m, U, v, y); /* (the dispatch: the written-out kernel) */
    CHECK(same(y6, y, 6u));
    rows_back6(&p, U, v, z, o6);
    rows_back_any(&p, ax, m, U, v, z, o);
    CHECK(same(o6, o, NM));
    rows_back6(&p, U, NULL, z, o6);
    rows_back_any(&p, ax, m, U, NULL, z, o);
    CHECK(same(o6, o, NM));
    rows_back(&p, ax, m, U, NULL, z, o);
    CHECK(same(o6, o, NM));
}

static void check_row_gram(unsigned *s)
{
    msv_alloc a;
    lean_prob q;
    msv_real G[21], want[21], c[NM];
    lsq_rows p;
    unsigned U, r, k, i;
    random_rows(s, &a, c, &p);
    memset(&q, 0, sizeof q);
    q.r = p;
    q.c = c;
    q.r.c = q.c;
    U = bits(s, NM);
    row_gram(&q, U, G);
    for (r = 0; r < 6u; ++r) {
        for (k = 0; k <= r; ++k) {
            msv_real g = R(0);
            for (i = 0; i < NM; ++i) {
                if (U & (1u << i)) {
                    const msv_real br = a.wrench_weight[r] * a.B[r][i];
                    const msv_real bk = a.wrench_weight[k] * a.B[k][i];
                    g += ((q.c[i] * q.c[i]) * br) * bk;
                }
            }
            want[TRI(r) + k] = g;
        }
    }
    CHECK(same(G, want, 21u));
}

static void check_gram_null(unsigned *s, unsigned *null_seen)
{
    msv_real L[21], v[6], want[6];
    const unsigned dep = (unsigned)uni(s, 1.0, 6.0); /* 1 .. 5 */
    unsigned d, j, k, m;
    random_gram(s, NM, dep, L);
    d = pchol6(L, RANK_OWN, RANK_MAX);
    if (d == 0u || (d & (d - 1u)) != 0u) {
        return; /* not exactly one dependent row (gram_null's case) */
    }
    for (j = 0; !(d & (1u << j)); ++j) {
    }
    *null_seen |= d;
    gram_null(L, d, v);
    for (k = 0; k < 6u; ++k) {
        want[k] = (k == j) ? R(1) : R(0);
    }
    for (k = j; k-- > 0u;) {
        msv_real t = -L[TRI(j) + k];
        for (m = k + 1u; m < j; ++m) {
            t -= L[TRI(m) + k] * want[m];
        }
        want[k] = t / L[TRI(k) + k];
    }
    CHECK(same(v, want, 6u));
}

int main(void)
{
    unsigned s = 20240611u, n, dropped_seen = 0u, null_seen = 0u;
    for (n = 0; n < CASES; ++n) {
        check_cholesky(&s, &dropped_seen);
        check_col_solve(&s);
        check_rows(&s);
        check_row_gram(&s);
        check_gram_null(&s, &null_seen);
    }
    /* the comparisons covered a dropped column at each of the dependent rows' positions,
     * and gram_null each of its cases */
    CHECK((dropped_seen & 0x3Eu) == 0x3Eu);
    CHECK(null_seen == 0x3Eu);
    return check_report("test_alloc_kernels");
}
