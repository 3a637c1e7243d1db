/*
 * msvctl allocator -- the priority (general) solver (included by c_src/alloc.c): the
 * lexicographic box-constrained least squares, one primal active-set level per priority and
 * then the least norm, in the scaled coordinates d = W^1/2 T; its exit guard.
 */

typedef struct lsq_prob {
    lsq_rows r;
    const msv_real *c;            /* r.c: a->weight_c */
    const msv_real *lo, *hi;      /* the box (a->n values) */
    msv_real st[6];               /* S tau */
    msv_real tol_x, tol_g;        /* step (relative to the thrust scale) and multiplier
                                   * tolerances */
    msv_real tol_n;               /* the least-norm level's tol_g */
    msv_real scale;               /* thrust scale: the largest finite bound */
    msv_real wscale;              /* wrench per unit thrust: 6 max|S B W^-1/2| max(W^1/2) */
    unsigned max_iter;            /* iteration budget per level */
} lsq_prob;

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
 * squares min |res_I + w|^2 + sum_j (res_j + beta_j' w)^2. res is indexed by axis. scratch: 12
 * values of the caller's scratch. delta goes to dlt[stride i] (added to it when add).
 */
static MSV_NOINLINE void level_dep(const lsq_rows *p, const unsigned char *ax, unsigned m,
                                   unsigned nh, unsigned U, const msv_real G[21],
                                   unsigned dropped, const msv_real res[6], msv_real z[6],
                                   msv_real col[6]);

static MSV_NOINLINE void level_step(const lsq_rows *p, unsigned U, unsigned rmask,
                                    unsigned lmask, const msv_real res[6], msv_real *scratch,
                                    msv_real *dlt, unsigned stride, int add)
{
    msv_real G[21];
    msv_real *const z = scratch;
    unsigned char ax[6];
    unsigned nh, r, i;
    const unsigned m = level_rows(rmask, lmask, ax, &nh);
    const unsigned dropped = rows_factor(p, ax, m, U, G, z); /* (z: its scratch first) */
    for (r = 0; r < m; ++r) {
        z[r] = (r < nh || (dropped & (1u << r))) ? MSV_R(0) : -res[ax[r]];
    }
    if ((dropped & ~((1u << nh) - 1u)) != 0u) {
        level_dep(p, ax, m, nh, U, G, dropped, res, z, scratch + 6);
    }
    pchol_solve(G, m, dropped, z);
    for (i = 0; i < p->n; ++i) {
        msv_real t = MSV_R(0);
        for (r = 0; r < m; ++r) {
            t += sb_at(p, ax[r], i) * z[r];
        }
        t = ((U & (1u << i)) != 0u) ? t : MSV_R(0);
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
            Q[TRI(r) + s] = (r == s) ? MSV_R(1) : MSV_R(0);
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
                if ((U & (1u << i)) != 0u) {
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
                Q[TRI(r) + s] += col[r] * col[s];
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
    for (j = 0; j < 6u; ++j) {
        msv_real s = MSV_R(0);
        if ((lmask & (1u << j)) != 0u) {
            for (i = 0; i < p->r.n; ++i) {
                s += sb_at(&p->r, j, i) * (x[i] / p->r.c[i]);
            }
            s -= p->st[j];
        }
        res[j] = s;
    }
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
 * 2 |r| del + del^2. steps: the steps from x_old to x (1 for one step; the exit guard
 * judges a whole solve, whose steps may each move the wrench by their del: its allowance
 * is steps del, where one del returned the clipped start for a yaw level 7.9e-10 N m
 * off after twelve steps, each within its own).
 */
static MSV_NOINLINE int step_worsens(const lsq_prob *p, unsigned lmask, unsigned rmask,
                                     const msv_real *x_old, const msv_real *x,
                                     unsigned steps)
{
    msv_real r0[6], r1[6], wabs = MSV_R(0), del;
    unsigned i, j, lev;
    for (j = 0; j < 6u; ++j) {
        msv_real t = MSV_R(0);
        for (i = 0; i < p->r.n; ++i) {
            const msv_real sji = sb_at(&p->r, j, i);
            t += MSV_FABS(sji * x_old[i] / p->r.c[i]) + MSV_FABS(sji * x[i] / p->r.c[i]);
        }
        wabs = (t > wabs) ? t : wabs;
    }
    del = MSV_R(256) * MSV_EPS * wabs * (msv_real)steps;
    level_residual(p, x_old, ALL_AXES, r0);
    level_residual(p, x, ALL_AXES, r1);
    for (lev = 0; lev < p->r.a->n_levels; ++lev) {
        const unsigned lev_mask = p->r.a->level_mask[lev];
        msv_real e0 = MSV_R(0), e1 = MSV_R(0), sc = MSV_R(0), dl;
        if ((lev_mask & rmask) != lev_mask && lev_mask != lmask) {
            continue; /* neither an earlier level nor this one */
        }
        /* in units of the level's largest residual (a level of 1e20 N squares beyond
         * float's range: inf > inf + sc would pass any step) */
        for (j = 0; j < 6u; ++j) {
            const msv_real a = MSV_FABS(r0[j]), b = MSV_FABS(r1[j]);
            const msv_real t = (a > b) ? a : b;
            sc = ((lev_mask & (1u << j)) && t > sc) ? t : sc;
        }
        if (!(sc > MSV_R(0))) {
            continue; /* the level exact at both points */
        }
        for (j = 0; j < 6u; ++j) {
            if ((lev_mask & (1u << j)) != 0u) {
                const msv_real a = r0[j] / sc, b = r1[j] / sc;
                e0 += a * a;
                e1 += b * b;
            }
        }
        dl = del / sc;
        sc = MSV_R(2) * MSV_SQRT(e0) * dl + dl * dl + MSV_R(1e3) * MSV_EPS * e0;
        if (e1 > e0 + sc) {
            return 1;
        }
    }
    return 0;
}

/*
 * The rounding bound e_i of a wrench level's multiplier g_i = sum_j Sb_ji res_j (the
 * level's axes lmask, res_j = sum_k Sb_jk d_k - (S tau)_j, d_k = x_k / c_k the scaled
 * coordinates, as level_residual and solve_level form them; Sb_jk d_k = S_j B_jk x_k):
 * res_j is a sum of n products and a difference, |d res_j| <= gamma_(n+1) (a_j +
 * |(S tau)_j|), a_j = |S_j| sum_k |B_jk x_k|; then six products summed, so with
 * gamma_k <= k EPS / 2, |d g_i| <= (n + 8) EPS / 2 sum_j |Sb_ji| q_j,
 * q_j = a_j + |(S tau)_j| + |res_j|, and e_i = 2 (NM + 8) EPS c_i sum_j |S_j B_ji| q_j is
 * twice that (failed thrusters are at 0). The sums are formed again for each i (6 n^2
 * terms, for the doubted multipliers and a later level's descent test only: flash, not
 * time, is short on the M4F).
 */
static MSV_NOINLINE msv_real grad_err(const lsq_prob *p, unsigned lmask, const msv_real *x,
                                      const msv_real res[6], unsigned i)
{
    const msv_real *const S = p->r.a->wrench_weight;
    msv_real e = MSV_R(0);
    unsigned j, k;
    for (j = 0; j < 6u; ++j) {
        msv_real q = MSV_R(0);
        if (!(lmask & (1u << j))) {
            continue;
        }
        for (k = 0; k < p->r.n; ++k) {
            q += MSV_FABS(p->r.a->B[j][k] * x[k]);
        }
        q = MSV_FABS(S[j]) * q + MSV_FABS(p->st[j]) + MSV_FABS(res[j]);
        e += MSV_FABS(S[j] * p->r.a->B[j][i]) * q;
    }
    return e * p->r.c[i] * (MSV_R(2) * (MSV_R(NM) + MSV_R(8)) * MSV_EPS);
}

/*
 * The first level's multipliers when the coarse test leaves a doubt (as lean_doubt for
 * the one-level solver): no bound released beyond tol_g, and some releasable bound's
 * multiplier negative within it. Each multiplier gets its own rounding bound e_i
 * (grad_err). Returns the bound whose multiplier is most negative beyond its e_i (NM:
 * none).
 */
static MSV_NOINLINE unsigned level_doubt(const lsq_prob *p, unsigned lmask, const msv_real *x,
                                         const msv_real res[6], const msv_real *g,
                                         unsigned cand, unsigned lo_set)
{
    msv_real best = MSV_R(0);
    unsigned i, pick = NM;
    for (i = 0; i < p->r.n; ++i) {
        msv_real v;
        if (!(cand & (1u << i))) {
            continue;
        }
        v = (lo_set & (1u << i)) ? g[i] : -g[i];
        if (v < -grad_err(p, lmask, x, res, i) && v < best) {
            best = v;
            pick = i;
        }
    }
    return pick;
}

/*
 * 1 when the direction d (scaled coordinates) descends a wrench level beyond rounding:
 * the computed g'd = gd is within gamma_n sum_i |g_i d_i| (n products summed; gabs that
 * sum) of the product of the computed g with d, and the computed g within e_i of the
 * true one (grad_err), so g'd < 0 is proved when
 * -gd > 2 NM EPS gabs + sum_i e_i |d_i| (a 2x margin on gamma_n). This replaces a floor on
 * cos^2(g, d) of 2e3 EPS against the wrench's whole scale (2.4e-4 in float), which ended a
 * later level off its optimum (a descent of g'd = -375 with every product of one sign,
 * against a floor of 1,760 in gd's units; test_alloc_lean case 24 ended with T' W T 5.6 %
 * below the least norm and its wrench off).
 */
static MSV_NOINLINE int level_descends(const lsq_prob *p, unsigned lmask, const msv_real *x,
                                       const msv_real res[6], const msv_real *d, msv_real gd,
                                       msv_real gabs)
{
    msv_real err = MSV_R(2) * MSV_R(NM) * MSV_EPS * gabs;
    unsigned i;
    for (i = 0; i < p->r.n; ++i) {
        err += grad_err(p, lmask, x, res, i) * MSV_FABS(d[i]);
    }
    return -gd > err;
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
                for (j = 0; j < 6u; ++j) {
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
        /* Only those two (no move, or the step after a full one) make a step nothing.
         * The first step on a new working set is a solve of its own, however short: it is
         * not rounding of the last one, and the multipliers are the gradient at the
         * face's minimiser only once it is taken (a floor of tol_x of the thrust scale,
         * 0.12 N in float, left x 0.085 N from it, and the level released the wrong bound
         * and ended with |res| 45 for 21.5). A short full step that is rounding after all
         * is taken once: the next is stalled */
        if (stalled != 0) {
            step = MSV_R(0);
        }
        /* the thrust scale of the tests below grows with the thrusts themselves */
        xs = p->scale;
        for (i = 0; i < p->r.n; ++i) {
            xs = (MSV_FABS(x[i]) > xs) ? MSV_FABS(x[i]) : xs;
        }
        if (!(step > MSV_R(0)) && rmask != 0u) {
            /* stationary, with the earlier levels' wrench held: the multipliers may be
             * degenerate, so the KKT test is the non-negative least squares of
             * kkt_residual; its residual, if any, is a feasible descent direction */
            msv_real *r = dlt; /* the residual r, replaced by the direction -r below */
            msv_real rmax = MSV_R(0), gmax = MSV_R(0), gd = MSV_R(0);
            msv_real curv = MSV_R(0), gabs = MSV_R(0), noise;
            unsigned pos;
            int descent;
            for (i = 0; i < p->r.n; ++i) {
                gmax = (MSV_FABS(g[i]) > gmax) ? MSV_FABS(g[i]) : gmax;
            }
            /* the rounding level of the projected gradient: a direction below it proves
             * nothing (tested with the descent below). It is also the NNLS's tolerance
             * when below tol_g (the a priori bound of a multiplier's rounding over the
             * whole box): a bound whose w is positive beyond it must join the passive
             * set, or r keeps an outward part there that the direction below drops, and
             * -r with it dropped need not descend (float: w = 0.44 under tol_g = 0.9 left a
             * direction with g'd = +127, and the level ended with a KKT residual of 4.6
             * against the property's 4.0). A smaller tolerance only brings the NNLS nearer
             * its exact minimum, which proves optimality only when it is zero */
            noise = MSV_R(64) * MSV_EPS * (MSV_R(1) + (msv_real)p->r.n) * gmax;
            pos = kkt_general(&p->r, rmask, *lo_set, *hi_set,
                              (noise < p->tol_g) ? noise : p->tol_g, buf, r);
            /* r is 0 where nu > 0 (matched) and formed from g elsewhere: its rounding
             * level is that of those entries of g only (a fixed thruster's multiplier of
             * 5e5 against 3e4 elsewhere made the level 35 in float, above an inward 31.6
             * that had to move) */
            gmax = MSV_R(0);
            for (i = 0; i < p->r.n; ++i) {
                if ((p->r.healthy & (1u << i)) && !(x_old[i] > MSV_R(0))) {
                    gmax = (MSV_FABS(g[i]) > gmax) ? MSV_FABS(g[i]) : gmax;
                }
            }
            noise = MSV_R(64) * MSV_EPS * (MSV_R(1) + (msv_real)p->r.n) * gmax;
            released = 0u;
            for (i = 0; i < p->r.n; ++i) {
                /* a fixed thruster moves with the direction when it points inwards beyond
                 * r's rounding level (exactly it never points out; no_release: one that
                 * blocked such a direction at once). A larger cut breaks the direction: r
                 * keeps the earlier levels' wrench only with all its entries, and one
                 * dropped moves that wrench by its share at first order (float: a cut of
                 * sqrt(EPS) rmax = 14.78 dropped an inward 14.77 that balanced a free
                 * thruster's surge; the step lost the first level and the second ended
                 * there, its |res| 2.4 % above its optimum) */
                const msv_real ri = r[i];
                const msv_real inward = (*lo_set & (1u << i)) ? -ri : ri;
                dlt[i] = -ri;
                if ((F & p->r.healthy & (1u << i)) != 0u) {
                    if (inward > noise && !(no_release & (1u << i))) {
                        released |= 1u << i;
                    } else {
                        dlt[i] = MSV_R(0);
                    }
                }
            }
            /* r = g - E nu - K' y is a small difference of large terms: its component
             * along the earlier levels' rows K is rounding of |g| (EPS gmax |K|, 800 times
             * |r| EPS |K| in a double case), and a long step along it moved their wrench
             * by 1.03 times step_worsens' allowance (256 EPS of the point's sums), which
             * ended the level off its optimum. Projected once more onto the directions
             * that keep that wrench and move only the free and released thrusters, that
             * component is rounding of |d| instead (and the entries dropped above are
             * accounted for). A released thruster the projection turns outwards blocks
             * the step at once and is kept fixed (no_release); a direction it leaves at
             * the rounding level was rounding along K, and proves nothing (r 3.3e-11
             * against a level of 3.26e-11, projected to 3e-14: steps of 1e-8 N then went
             * on to the iteration bound) */
            null_apply(&p->r, U | released, rmask, dlt, dlt);
            for (i = 0; i < p->r.n; ++i) {
                rmax = (MSV_FABS(dlt[i]) > rmax) ? MSV_FABS(dlt[i]) : rmax;
                gd += g[i] * dlt[i];
                gabs += MSV_FABS(g[i] * dlt[i]);
            }
            if (lmask != 0u) {
                for (j = 0; j < 6u; ++j) {
                    msv_real t = MSV_R(0);
                    if ((lmask & (1u << j)) != 0u) {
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
            /* a descent only beyond rounding: g'd negative beyond its own rounding (n
             * products summed: at most n EPS / 2 of sum |g_i d_i|, 2 NM EPS with a margin)
             * and, on a wrench level, beyond that of the multipliers g (level_descends);
             * on the least norm g = W^1/2 T is exact to one rounding of each entry. A
             * floor on cos^2(g, d) of 2e3 EPS (2.4e-4 in float) instead left T' W T that
             * much above the least norm, and a wrench level off its optimum */
            descent = (lmask != 0u) ? level_descends(p, lmask, x, res, dlt, gd, gabs)
                                    : (-gd > MSV_R(2) * MSV_R(NM) * MSV_EPS * gabs);
            if (!(rmax > noise) || !(gd < MSV_R(0)) || !(curv > MSV_R(0)) || !descent) {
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
            unsigned pick = NM, doubt = 0u;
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
                } else if (!(no_release & (1u << i)) && v < MSV_R(0)) {
                    doubt |= 1u << i;
                } else {
                    /* nothing: held (no_release), or its multiplier keeps the bound */
                }
            }
            if (pick == NM && doubt != 0u) {
                pick = level_doubt(p, lmask, x, res, g, doubt, *lo_set);
            }
            if (pick == NM) {
                return it + 1u;
            }
            released = 1u << pick;
            *lo_set &= ~released;
            *hi_set &= ~released;
            *sat = 0u;
            continue;
        } else {
            /* nothing: a step to take (the ratio test below) */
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
            if ((U & (1u << i)) != 0u) {
                x[i] += alpha * p->r.c[i] * dlt[i];
                if (x[i] > p->hi[i]) {
                    x[i] = p->hi[i];
                } else if (x[i] < p->lo[i]) {
                    x[i] = p->lo[i];
                } else {
                    /* nothing: inside its bounds */
                }
            }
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
             * that no free thruster sits on a bound. A tie is a ratio equal to the block's
             * to rounding: a_i = (b_i - x_i) / m_i (m_i the move per unit alpha) within
             * EPS |a_i| of alpha leaves x_i + alpha m_i, itself formed to
             * EPS / 2 (|x_i| + |alpha m_i|), within 2 EPS (|x_i| + |b_i|) of b_i; 8 EPS is a
             * 4x margin. (The thrust scale's tol_x xs instead fixed a thruster 0.0375 N
             * from its bound in float, which moved an earlier level's wrench by first
             * order, and one at 5e19 N at -873 N under a 1e30 N limit) */
            for (i = 0; i < p->r.n; ++i) {
                const msv_real m = p->r.c[i] * dlt[i];
                const msv_real b = (m > MSV_R(0)) ? p->hi[i] : p->lo[i];
                if (!(U & (1u << i)) || i == block || m == MSV_R(0) ||
                    !(MSV_FABS(x[i] - b) <=
                      MSV_R(8) * MSV_EPS * (MSV_FABS(x_old[i]) + MSV_FABS(b)))) {
                    continue;
                }
                x[i] = b;
                if (m > MSV_R(0)) {
                    *hi_set |= 1u << i;
                } else {
                    *lo_set |= 1u << i;
                }
            }
        }
        /* the point as it now stands, the ties just fixed included (fixing one moves x:
         * with the thrust scale's tie tolerance a thruster at 5e19 N under a 1e30 N limit
         * was fixed at its other bound of -873 N after the step had been judged, and the
         * first level's wrench was lost) */
        if (step_worsens(p, lmask, rmask, x_old, x, 1u) != 0) {
            /* the earlier levels' wrench must hold and this level's objective may not
             * grow: a step that fails came from a rank decision at the edge of working
             * precision (near-singular free columns), and is undone with the bounds it
             * fixed (all in U); the level ends at the last good point */
            msv_copy(x, x_old, p->r.n);
            *lo_set &= ~U;
            *hi_set &= ~U;
            return it + 1u;
        }
        /* a descent whose line minimum is a rounding away: optimal to precision. One
         * blocked at once goes on: the bound that blocked it is fixed now and the next KKT
         * test holds it (a free thruster at its bound, such as a one-way thruster at 0,
         * blocks a direction whose entry there is rounding that points out; ending there
         * left a level's objective 2 % above its optimum in float) */
        if (kkt_step && block == NM && !(alpha * step > p->tol_x * xs)) {
            return it + 1u;
        }
        if (alpha * step > MSV_R(64) * p->tol_x * xs) {
            /* a real move (not the rounding drift of a degenerate vertex): released
             * bounds may be tried again */
            no_release = 0u;
            released = 0u;
        }
        if ((block == NM) && (kkt_step == 0)) {
            free_step = 1;
        } else {
            free_step = 0;
        }
    }
    *capped = 1;
    *sat = *lo_set | *hi_set;
    return p->max_iter;
}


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
    p->c = a->weight_c;
    p->r.c = p->c;
    for (j = 0; j < 6u; ++j) {
        p->st[j] = a->wrench_weight[j] * tau[j];
    }
    solve_tolerances(a, tau, scale, &t);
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
 * objective, each within the rounding of its own points, and steps through huge thrusts
 * (limits of 1.37e25 N and a rank drop in float: test_alloc_guard's lateral_case) can
 * still let the first level end worse than it started within allowances far above the
 * end's; then the clipped start is the answer. That start (the T this solve began from) is formed
 * again here. steps: the solve's iterations and one, a bound of its steps.
 */
static MSV_NOINLINE int general_guard(const msv_alloc *a, const msv_real tau[6],
                                      const lsq_prob *p, alloc_box *box, msv_real *T,
                                      unsigned steps)
{
    msv_real T0[NM];
    unsigned lo0, hi0;
    int back = 0;
    clipped_start(a, tau, box, T0, &lo0, &hi0);
    if (step_worsens(p, a->level_mask[0], 0u, T0, T, steps) != 0) {
        msv_copy(T, T0, a->n);
        box->lo_set = lo0;
        box->hi_set = hi0;
        box->sat = lo0 | hi0;
        back = 1;
    }
    return back; /* 1: the clipped start is the answer */
}

/*
 * The warm start of a priority solve (in its own frame, gone before the solve), as
 * lean_warm_pick's: the warm set made safe (healthy thrusters with a bound in this sample,
 * on one side only), its thrusters on their bounds and the others at t_start clipped into
 * this sample's box; that point replaces the clipped pseudo-inverse T (and its working
 * set) when the first level's objective there is not larger, so the solve still starts no
 * worse than clipping (general_guard judges its end against the clipped start). An empty
 * set starts cold.
 */
static MSV_NOINLINE int general_warm_pick(const lsq_prob *p, const lean_start *start,
                                          msv_real *T, unsigned *lo_set, unsigned *hi_set)
{
    const unsigned ok = start->bounded & p->r.healthy & ~(start->lo_set & start->hi_set);
    const unsigned wl = start->lo_set & ok, wh = start->hi_set & ok;
    const unsigned l0 = p->r.a->level_mask[0];
    const msv_real *const ts = start->t_start;
    msv_real Tw[NM], r[6], ew = MSV_R(0), ec = MSV_R(0);
    unsigned i;
    int take = 0;
    if ((wl | wh) == 0u) {
        return 0;
    }
    for (i = 0; i < p->r.n; ++i) {
        const unsigned bit = 1u << i;
        const msv_real l = p->lo[i], h = p->hi[i];
        msv_real x = ts[i];
        x = (x > h) ? h : ((x < l) ? l : x);
        x = ((wl & bit) != 0u) ? l : (((wh & bit) != 0u) ? h : x);
        Tw[i] = ((p->r.healthy & bit) != 0u) ? x : MSV_R(0);
    }
    level_residual(p, Tw, l0, r);
    for (i = 0; i < 6u; ++i) {
        ew += r[i] * r[i];
    }
    level_residual(p, T, l0, r);
    for (i = 0; i < 6u; ++i) {
        ec += r[i] * r[i];
    }
    if (ew <= ec) {
        msv_copy(T, Tw, p->r.n);
        *lo_set = wl;
        *hi_set = wh;
        take = 1;
    }
    return take; /* 1: the solve starts from the warm point */
}

/*
 * The general solve (priorities): the scaled problem, the warm start when start has one
 * (general_warm_pick), and solve_level for each priority level and then the least norm.
 * The step budget start->budget (0: none) bounds the iterations of the whole call, over
 * every level: each level may take what the earlier ones left (and at most a->max_iter).
 * When it runs out, the iterate is returned as it stands (feasible, each step checked by
 * step_worsens, the first level no worse than the clipped start: general_guard),
 * out->capped is set, and start->level says where the solve stopped: the level the budget
 * ended, or the next one when it ended with a level. A warm-started call goes on from
 * there (the earlier levels' wrench held as the warm point has it), so that a steady
 * sample finishes over a few calls even when one pass over all the levels needs more than
 * the budget (each level's stationarity check is an iteration); a finished solve, a cold
 * start or the exit guard's clipped start begin again at the first level. The KKT test of
 * the later levels and of the least norm (kkt_general's non-negative least squares) runs
 * in a budgeted call too: it is the only multiplier test these levels have (their
 * multipliers are not the gradient), it ends the iteration it belongs to, and its own work
 * is bounded (kkt_residual: at most 3 n outer passes). Adds to out->iterations and
 * out->capped; box->sat receives the bounds that limit the priority levels (a call that
 * goes on from a later level: every bound of the warm set).
 */
static MSV_NOINLINE void general_solve(const msv_alloc *a, const msv_real tau[6],
                                       alloc_box *box, lean_start *start, msv_alloc_res *out)
{
    const msv_real *const lo = box->lo, *const hi = box->hi;
    msv_real *const T = out->thrust;
    unsigned *const lo_set = &box->lo_set, *const hi_set = &box->hi_set, *const sat = &box->sat;
    const msv_real scale = box->scale;
    lsq_prob p;
    unsigned l = 0u, r = 0u, its = 0u, resume;
    unsigned budget = (start->budget != 0u) ? start->budget : 0xFFFFu;
    int capped = 0;
    general_prob(a, tau, lo, hi, scale, &p);
    if (start->t_start != NULL && general_warm_pick(&p, start, T, lo_set, hi_set) != 0 &&
        start->level <= (unsigned)a->n_levels) {
        /* go on where the last call stopped: the levels before it held */
        for (; l < start->level; ++l) {
            r |= a->level_mask[l];
        }
        *sat = *lo_set | *hi_set;
    }
    resume = (unsigned)a->n_levels + 1u;
    /* the priority levels, then the least norm (one call: solve_level is inlined here) */
    for (; l <= a->n_levels && budget != 0u; ++l) {
        const int norm = (l == a->n_levels) ? (int)1 : (int)0; /* 1: the least norm */
        const unsigned lm = norm ? 0u : a->level_mask[l];
        unsigned s = 0u, k;
        int lc = 0;
        if (norm != 0) {
            p.tol_g = p.tol_n;
        }
        p.max_iter = (a->max_iter < budget) ? a->max_iter : budget;
        k = solve_level(&p, lm, norm ? ALL_AXES : r, T, lo_set, hi_set, &s, &lc);
        its += k;
        budget -= k;
        capped |= lc;
        if (budget == 0u) {
            resume = (lc != 0) ? l : l + 1u; /* where the next call goes on */
        }
        *sat |= norm ? 0u : s;
        r |= lm;
    }
    capped |= (resume <= a->n_levels) ? (int)1 : (int)0;
    out->iterations += its;
    out->capped = (capped != 0) ? (unsigned char)1 : out->capped;
    resume = (resume <= a->n_levels) ? resume : 0u;
    start->level = (general_guard(a, tau, &p, box, T, its + 1u) != 0) ? (unsigned char)0
                                                                       : (unsigned char)resume;
}
