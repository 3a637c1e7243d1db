/*
 * msvctl allocator -- the Cholesky and Gram kernels (included by c_src/alloc.c, and by
 * tests/c/test_alloc_kernels.c, which checks every written-out 6 x 6 kernel against its
 * generic form bit for bit): the packed Cholesky with rank detection and its solve, the
 * null vector of a factor with one dropped row, and the products of the scaled rows
 * Sb = S B W^-1/2 (Gram, Sb v, Sb' z) over a set of thrusters.
 */

/* packed lower triangle: row i starts at TRI(i) */
#define TRI(i) ((i) * ((i) + 1u) / 2u)

/* the rank decisions of every Gram (pchol's rel_own and rel_max): a row (column) is
 * independent of the earlier ones when the squared sine of its angle to them is above
 * MSV_RANK_RTOL and above its own rounding, and it is not rounding noise (a norm below EPS
 * of the largest) */
#define RANK_OWN MSV_RANK_RTOL
#define RANK_MAX (MSV_EPS * MSV_EPS)
/* The rounding of a pivot: the computed pivot of column j is the Schur complement of the
 * Gram perturbed by its rounding (about m EPS of the entries' scale, sqrt(own_j own_k)),
 * and that perturbation reaches the pivot through the inverse of the earlier columns' Gram:
 * |d d_j| <~ m EPS own_j kappa, with kappa the condition of the earlier columns' Gram
 * scaled to a unit diagonal, at most about sum_k own_k / d_k over the columns kept (the
 * inverse's trace in that scaling, d_k their pivots). So the squared sine is taken for a
 * real one only above RANK_GROW sum_k own_k / d_k, RANK_GROW = 2 NM EPS (m <= NM, a 2x
 * margin). An exact dependence in float meets this: four columns of the bundled geometry
 * that are exactly dependent, after two nearly parallel ones (own / d = 103 under wrench
 * weights of 0.4 to 7.4), left a pivot of 3.7e-5 own, above RANK_OWN (1e-5) and below
 * RANK_GROW (1 + 103 + 1.9) = 2.0e-4 (tests/c/test_alloc_leastnorm.c). In double the
 * growth term is below RANK_OWN unless the earlier columns are within 1e-5 of dependent. */
#define RANK_GROW (MSV_R(2) * MSV_R(NM) * MSV_EPS)

/*
 * In-place Cholesky of the packed symmetric m x m P (m <= NM) with rank detection: a
 * column whose pivot is not above `rel_own` of its own diagonal entry (the squared sine of
 * its angle to the earlier columns: a test independent of the columns' scaling) and above
 * `rel_max` of the largest diagonal entry depends on the earlier ones; it is dropped (its
 * row and column of L set to 0) and the factor is that of the other columns. Returns the
 * dropped columns (bits).
 */
static MSV_NOINLINE unsigned pchol(msv_real *P, unsigned m, msv_real rel_own, msv_real rel_max)
{
    /* (rel_own = 0: no rank decision, as for a matrix known to be positive definite) */
    const msv_real kg = (rel_own > MSV_R(0)) ? RANK_GROW : MSV_R(0);
    msv_real dmax = MSV_R(0), grow = MSV_R(0);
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
        if (!(d > (rel_own + grow) * own) || !(d > rel_max * dmax)) {
            dropped |= 1u << j;
            for (i = j; i < m; ++i) {
                P[TRI(i) + j] = MSV_R(0);
            }
            continue;
        }
        grow += kg * (own / d);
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
static MSV_NOINLINE unsigned pchol6(msv_real *P, msv_real rel_own, msv_real rel_max)
{
    const msv_real kg = (rel_own > MSV_R(0)) ? RANK_GROW : MSV_R(0);
    msv_real dmax = MSV_R(0), grow = MSV_R(0), d, own, s;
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
    if (!(d > (rel_own + grow) * own) || !(d > rel_max * dmax)) {
        dropped |= 1u;
        P[0] = MSV_R(0);
        P[1] = MSV_R(0);
        P[3] = MSV_R(0);
        P[6] = MSV_R(0);
        P[10] = MSV_R(0);
        P[15] = MSV_R(0);
    } else {
        grow += kg * (own / d);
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
    if (!(d > (rel_own + grow) * own) || !(d > rel_max * dmax)) {
        dropped |= 2u;
        P[2] = MSV_R(0);
        P[4] = MSV_R(0);
        P[7] = MSV_R(0);
        P[11] = MSV_R(0);
        P[16] = MSV_R(0);
    } else {
        grow += kg * (own / d);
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
    if (!(d > (rel_own + grow) * own) || !(d > rel_max * dmax)) {
        dropped |= 4u;
        P[5] = MSV_R(0);
        P[8] = MSV_R(0);
        P[12] = MSV_R(0);
        P[17] = MSV_R(0);
    } else {
        grow += kg * (own / d);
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
    if (!(d > (rel_own + grow) * own) || !(d > rel_max * dmax)) {
        dropped |= 8u;
        P[9] = MSV_R(0);
        P[13] = MSV_R(0);
        P[18] = MSV_R(0);
    } else {
        grow += kg * (own / d);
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
    if (!(d > (rel_own + grow) * own) || !(d > rel_max * dmax)) {
        dropped |= 16u;
        P[14] = MSV_R(0);
        P[19] = MSV_R(0);
    } else {
        grow += kg * (own / d);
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
    if (!(d > (rel_own + grow) * own) || !(d > rel_max * dmax)) {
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
    for (i = 0; i < m; ++i, Li = &Li[i]) {
        msv_real s = z[i];
        for (k = 0; k < i; ++k) {
            s -= Li[k] * z[k];
        }
        z[i] = (dropped & (1u << i)) ? MSV_R(0) : s / Li[i];
    }
    i = m;
    while (i-- > 0u) {
        /* column i of L below the diagonal: L[TRI(k) + i], TRI(k + 1) = TRI(k) + k + 1 */
        const msv_real *Lk = L + TRI(i + 1u);
        msv_real s = z[i];
        for (k = i + 1u; k < m; ++k) {
            s -= Lk[i] * z[k];
            Lk = &Lk[k + 1u];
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

/* Sb_ji = (S B W^-1/2)_ji, 0 for a failed thruster: the product (S_j B_ji) c_i, in the
 * order every kernel of the scaled rows forms it */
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
        if ((rmask & (1u << j)) != 0u) {
            ax[m++] = (unsigned char)j;
        }
    }
    if (nh != NULL) {
        *nh = m;
    }
    for (j = 0; j < 6u; ++j) {
        if (((lmask & ~rmask) & (1u << j)) != 0u) {
            ax[m++] = (unsigned char)j;
        }
    }
    return m;
}

/* the 21 running sums of a packed 6 x 6 Gram, written out once for its two kernels
 * (rows_gram6, row_gram): GRAM6_SUMS adds GRAM6_X(r) GRAM6_Y(s) to g_rs (s <= r) row by row,
 * the order of the generic rows_gram's sums over six rows (each kernel defines GRAM6_X and
 * GRAM6_Y, its columns, before it and #undef's them after it); GRAM6_STORE writes them packed */
#define GRAM6_DECL                                                                         \
    msv_real g00 = MSV_R(0), g10 = MSV_R(0), g11 = MSV_R(0), g20 = MSV_R(0),               \
             g21 = MSV_R(0), g22 = MSV_R(0), g30 = MSV_R(0), g31 = MSV_R(0),               \
             g32 = MSV_R(0), g33 = MSV_R(0), g40 = MSV_R(0), g41 = MSV_R(0),               \
             g42 = MSV_R(0), g43 = MSV_R(0), g44 = MSV_R(0), g50 = MSV_R(0),               \
             g51 = MSV_R(0), g52 = MSV_R(0), g53 = MSV_R(0), g54 = MSV_R(0),               \
             g55 = MSV_R(0)
#define GRAM6_SUMS                                                                         \
    do {                                                                                   \
        g00 += GRAM6_X(0) * GRAM6_Y(0);                                                    \
        g10 += GRAM6_X(1) * GRAM6_Y(0);                                                    \
        g11 += GRAM6_X(1) * GRAM6_Y(1);                                                    \
        g20 += GRAM6_X(2) * GRAM6_Y(0);                                                    \
        g21 += GRAM6_X(2) * GRAM6_Y(1);                                                    \
        g22 += GRAM6_X(2) * GRAM6_Y(2);                                                    \
        g30 += GRAM6_X(3) * GRAM6_Y(0);                                                    \
        g31 += GRAM6_X(3) * GRAM6_Y(1);                                                    \
        g32 += GRAM6_X(3) * GRAM6_Y(2);                                                    \
        g33 += GRAM6_X(3) * GRAM6_Y(3);                                                    \
        g40 += GRAM6_X(4) * GRAM6_Y(0);                                                    \
        g41 += GRAM6_X(4) * GRAM6_Y(1);                                                    \
        g42 += GRAM6_X(4) * GRAM6_Y(2);                                                    \
        g43 += GRAM6_X(4) * GRAM6_Y(3);                                                    \
        g44 += GRAM6_X(4) * GRAM6_Y(4);                                                    \
        g50 += GRAM6_X(5) * GRAM6_Y(0);                                                    \
        g51 += GRAM6_X(5) * GRAM6_Y(1);                                                    \
        g52 += GRAM6_X(5) * GRAM6_Y(2);                                                    \
        g53 += GRAM6_X(5) * GRAM6_Y(3);                                                    \
        g54 += GRAM6_X(5) * GRAM6_Y(4);                                                    \
        g55 += GRAM6_X(5) * GRAM6_Y(5);                                                    \
    } while (0)
#define GRAM6_STORE(G)                                                                     \
    do {                                                                                   \
        (G)[0] = g00;                                                                      \
        (G)[1] = g10;                                                                      \
        (G)[2] = g11;                                                                      \
        (G)[3] = g20;                                                                      \
        (G)[4] = g21;                                                                      \
        (G)[5] = g22;                                                                      \
        (G)[6] = g30;                                                                      \
        (G)[7] = g31;                                                                      \
        (G)[8] = g32;                                                                      \
        (G)[9] = g33;                                                                      \
        (G)[10] = g40;                                                                     \
        (G)[11] = g41;                                                                     \
        (G)[12] = g42;                                                                     \
        (G)[13] = g43;                                                                     \
        (G)[14] = g44;                                                                     \
        (G)[15] = g50;                                                                     \
        (G)[16] = g51;                                                                     \
        (G)[17] = g52;                                                                     \
        (G)[18] = g53;                                                                     \
        (G)[19] = g54;                                                                     \
        (G)[20] = g55;                                                                     \
    } while (0)

/* rows_gram for all six rows in axis order, the sums in registers (rows_factor6 factors it
 * by the written-out pchol6): the same operations in the same order (a failed thruster's
 * column, 0, only adds zeros there), for the rows of the least-norm levels and of the
 * lean path's KKT test */
#define GRAM6_X(r) v##r
#define GRAM6_Y(r) v##r
static MSV_NOINLINE void rows_gram6(const lsq_rows *p, unsigned U, msv_real G[21])
{
    const msv_real *B = &p->a->B[0][0], *S = p->a->wrench_weight;
    GRAM6_DECL;
    unsigned i;
    for (i = 0; i < p->n; ++i) {
        if ((U & p->healthy & (1u << i)) != 0u) {
            const msv_real c = p->c[i];
            const msv_real v0 = S[0] * B[i] * c, v1 = S[1] * B[NM + i] * c,
                           v2 = S[2] * B[2u * NM + i] * c, v3 = S[3] * B[3u * NM + i] * c,
                           v4 = S[4] * B[4u * NM + i] * c, v5 = S[5] * B[5u * NM + i] * c;
            GRAM6_SUMS;
        }
    }
    GRAM6_STORE(G);
}
#undef GRAM6_X
#undef GRAM6_Y

/* the Gram and its factor in two calls from the caller's frame: the stack holds one of the
 * two frames at a time, not both */
static MSV_INLINE unsigned rows_factor6(const lsq_rows *p, unsigned U, msv_real G[21])
{
    rows_gram6(p, U, G);
    return pchol6(G, RANK_OWN, RANK_MAX);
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
                G[TRI(r) + s] += v[r] * v[s];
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
    return pchol(G, m, RANK_OWN, RANK_MAX);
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
    msv_real y0 = MSV_R(0), y1 = MSV_R(0), y2 = MSV_R(0), y3 = MSV_R(0), y4 = MSV_R(0),
             y5 = MSV_R(0);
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

/* y_r = sum over U of Sb_(ax r) i v_i, the generic form (any rows ax[0 .. m-1]) */
static MSV_INLINE void rows_mul_any(const lsq_rows *p, const unsigned char *ax, unsigned m,
                                    unsigned U, const msv_real *v, msv_real y[6])
{
    unsigned r, i;
    for (r = 0; r < m; ++r) {
        y[r] = MSV_R(0);
    }
    /* column by column (each y_r still sums over i in ascending order) */
    for (i = 0; i < p->n; ++i) {
        if ((U & (1u << i)) != 0u) {
            const msv_real vi = v[i];
            for (r = 0; r < m; ++r) {
                y[r] += sb_at(p, ax[r], i) * vi;
            }
        }
    }
}

/* y_r = sum over U of Sb_(ax r) i v_i (all six rows: rows_mul6) */
static void rows_mul(const lsq_rows *p, const unsigned char *ax, unsigned m, unsigned U,
                     const msv_real *v, msv_real y[6])
{
    if (rows_all(ax, m) != 0) {
        rows_mul6(p, U, v, y);
        return;
    }
    rows_mul_any(p, ax, m, U, v, y);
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
 * outside U; out may be v. The generic form (any rows ax[0 .. m-1]) */
static MSV_INLINE void rows_back_any(const lsq_rows *p, const unsigned char *ax, unsigned m,
                                     unsigned U, const msv_real *v, const msv_real z[6],
                                     msv_real *out)
{
    unsigned r, i;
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

/* rows_back_any (all six rows: rows_back6) */
static void rows_back(const lsq_rows *p, const unsigned char *ax, unsigned m, unsigned U,
                      const msv_real *v, const msv_real z[6], msv_real *out)
{
    if (rows_all(ax, m) != 0) {
        rows_back6(p, U, v, z, out);
        return;
    }
    rows_back_any(p, ax, m, U, v, z, out);
}

/* G = S B_U W_U^-1 B_U' S (packed; row_factor factors it): G_rs = sum_i (w_i b_ri) b_si,
 * b_i = S B_i and w_i = c_i^2, the sums in registers over the columns (each in the order of
 * the columns, as a loop over the packed entries would add them) */
#define GRAM6_X(r) (w * c##r)
#define GRAM6_Y(r) c##r
static MSV_NOINLINE void row_gram(const lean_prob *prob, unsigned U, msv_real G[21])
{
    const msv_real *B = &prob->r.a->B[0][0], *S = prob->r.a->wrench_weight;
    const msv_real s0 = S[0], s1 = S[1], s2 = S[2], s3 = S[3], s4 = S[4], s5 = S[5];
    GRAM6_DECL;
    unsigned m;
    for (m = U; m != 0u; m &= m - 1u) {
        const unsigned i = LOW_BIT(m);
        const msv_real c0 = s0 * B[i], c1 = s1 * B[NM + i], c2 = s2 * B[2u * NM + i],
                       c3 = s3 * B[3u * NM + i], c4 = s4 * B[4u * NM + i],
                       c5 = s5 * B[5u * NM + i], w = prob->c[i] * prob->c[i];
        GRAM6_SUMS;
    }
    GRAM6_STORE(G);
}
#undef GRAM6_X
#undef GRAM6_Y

/* row_gram and its factor (two calls from the caller's frame) */
static MSV_INLINE unsigned row_factor(const lean_prob *prob, unsigned U, msv_real G[21])
{
    row_gram(prob, U, G);
    return pchol6(G, RANK_OWN, RANK_MAX);
}

/* whether m free columns take the padded 6 x 6 kernels in lean_col_solve (the buffer holds 21
 * values from the Gram's offset when NM >= 6) */
#define COL_PAD(m) (NM >= 6u && (m) >= 3u && (m) <= 6u)

/* the column Gram's factor (in place, RANK_OWN / RANK_MAX) and the solve of z (m values);
 * returns the dropped columns. Three to six columns: the Gram is the leading block of a
 * 6 x 6 packed one padded with zeros (P holds 21 values), factored and solved by the
 * written-out kernels, the same operations in the same order on the leading block (the
 * padding's columns are dropped, its values 0; z then holds 6 values) */
static MSV_NOINLINE unsigned lean_col_solve(msv_real *P, unsigned m, msv_real *z)
{
    unsigned u, dropped;
    if (!COL_PAD(m)) {
        dropped = pchol(P, m, RANK_OWN, RANK_MAX);
        pchol_solve(P, m, dropped, z);
        return dropped;
    }
    for (u = TRI(m); u < TRI(6u); ++u) {
        P[u] = MSV_R(0);
    }
    for (u = m; u < 6u; ++u) {
        z[u] = MSV_R(0);
    }
    dropped = pchol6(P, RANK_OWN, RANK_MAX);
    pchol_solve6(P, dropped, z);
    return dropped & ((1u << m) - 1u);
}
