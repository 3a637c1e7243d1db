/*
 * msvctl allocator -- the KKT test of a level that holds earlier wrench rows (included by
 * c_src/alloc.c): the non-negative least squares of the fixed bounds' multipliers at a
 * degenerate vertex, shared by the priority solver (later levels) and the one-level solver
 * (its least-norm level).
 */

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
 * Grams in lean_work, dead while this runs). V: the caller's g, then nu (NM values each);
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
        unsigned jb = NM, inner = 0u;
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
        while (inner < NM) {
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
                continue;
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
            if (all_pos != 0) {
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
                if ((passive & (1u << i)) != 0u) {
                    nu[i] += alpha * (z[i] - nu[i]);
                    if (!(nu[i] > MSV_R(0))) {
                        nu[i] = MSV_R(0);
                        passive &= ~(1u << i);
                    }
                }
            }
            ++inner;
        }
        if (inner == NM) {
            kkt_project(p, ax, nr, g, lo_set, F, nu, Gh, hdrop, y, r);
        }
    }
    excluded = 0u; /* from here on: the bounds of positive multiplier */
    for (i = 0; i < p->n; ++i) {
        if ((F & (1u << i)) && nu[i] > tol) {
            excluded |= 1u << i;
        }
    }
    return excluded;
}
