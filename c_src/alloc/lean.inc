/*
 * msvctl allocator -- the one-level (lean) solver (included by c_src/alloc.c): without
 * priorities, the box-constrained least squares ||S (B T - tau)||^2 and then the least norm
 * T' W T among its minimisers, in thrust units, from the clipped start or a warm start.
 */

#define LEAN_DONE 0
#define LEAN_CAPPED 1
#define LEAN_UNIQUE 2 /* lean_level: the minimiser proved unique */
#define LEAN_END_ERR 4 /* lean_level: lean_err of its end in the hand-over */

static msv_real lean_resid(const lean_prob *prob, const msv_real *T, msv_real r[6]);

/* y = S B_U T_U (the wrench of the thrusters in U): msv_matB_vec's sums (MSV_BT_ADD) over
 * the thrusters of U in order, in registers, then scaled by S */
static void lean_wrench(const lean_prob *prob, const msv_real *T, unsigned U, msv_real y[6])
{
    const msv_real *B = &prob->r.a->B[0][0], *S = prob->r.a->wrench_weight;
    msv_real s0 = MSV_R(0), s1 = MSV_R(0), s2 = MSV_R(0), s3 = MSV_R(0), s4 = MSV_R(0),
             s5 = MSV_R(0);
    unsigned m;
    for (m = U; m != 0u; m &= m - 1u) {
        const unsigned i = LOW_BIT(m);
        const msv_real t = T[i];
        MSV_BT_ADD(B, i, t);
    }
    y[0] = S[0] * s0;
    y[1] = S[1] * s1;
    y[2] = S[2] * s2;
    y[3] = S[3] * s3;
    y[4] = S[4] * s4;
    y[5] = S[5] * s5;
}

/*
 * The step's size (largest thrust change over U), 0 when it is rounding: below the
 * rounding of T itself, or of the thrust scale (tol_x); *xs receives the scale used.
 */
static msv_real step_size(const lean_prob *prob, const msv_real *T, const msv_real *dlt,
                          unsigned U, msv_real *xs)
{
    msv_real step = MSV_R(0), x = prob->t.scale;
    unsigned i;
    int moves = 0;
    for (i = 0; i < prob->r.n; ++i) {
        x = (MSV_FABS(T[i]) > x) ? MSV_FABS(T[i]) : x;
        if ((U & (1u << i)) != 0u) {
            step = (MSV_FABS(dlt[i]) > step) ? MSV_FABS(dlt[i]) : step;
            moves |= (T[i] + dlt[i] != T[i]) ? 1 : 0;
        }
    }
    *xs = x;
    return (moves && step > prob->t.tol_x * x) ? step : MSV_R(0);
}

/*
 * lean_back over V followed, in the same pass, by the step's sign (norm 0: dlt = -dlt, the
 * first level's step; norm 1: dlt -= T, the least-norm level's) and step_size over U: the
 * same operations in the same order as those three, one loop over the thrusters.
 */
static MSV_INLINE msv_real back_step(const lean_prob *prob, const msv_real z[6], unsigned V,
                                     const msv_real *T, unsigned U, int norm, msv_real *dlt,
                                     msv_real *xs)
{
    const msv_real *B = &prob->r.a->B[0][0], *S = prob->r.a->wrench_weight;
    const msv_real z0 = S[0] * z[0], z1 = S[1] * z[1], z2 = S[2] * z[2], z3 = S[3] * z[3],
                   z4 = S[4] * z[4], z5 = S[5] * z[5];
    msv_real step = MSV_R(0), x = prob->t.scale;
    unsigned i;
    int moves = 0;
    for (i = 0; i < prob->r.n; ++i) {
        const msv_real t = T[i];
        msv_real s = MSV_R(0);
        if ((V & (1u << i)) != 0u) {
            s += B[i] * z0;
            s += B[(unsigned)NM + i] * z1;
            s += B[2u * (unsigned)NM + i] * z2;
            s += B[3u * (unsigned)NM + i] * z3;
            s += B[4u * (unsigned)NM + i] * z4;
            s += B[5u * (unsigned)NM + i] * z5;
            s *= prob->c[i] * prob->c[i];
        }
        s = norm ? s - t : -s;
        dlt[i] = s;
        x = (MSV_FABS(t) > x) ? MSV_FABS(t) : x;
        if ((U & (1u << i)) != 0u) {
            step = (MSV_FABS(s) > step) ? MSV_FABS(s) : step;
            moves |= (t + s != t) ? 1 : 0;
        }
    }
    *xs = x;
    return (moves && step > prob->t.tol_x * x) ? step : MSV_R(0);
}

/* back_step of the first level (V = U) and of the least-norm level (V = the healthy) */
static MSV_NOINLINE msv_real lean_back_level(const lean_prob *prob, const msv_real z[6],
                                              const msv_real *T, unsigned U, msv_real *dlt,
                                              msv_real *xs)
{
    return back_step(prob, z, U, T, U, 0, dlt, xs);
}

static MSV_NOINLINE msv_real lean_back_norm(const lean_prob *prob, const msv_real z[6],
                                             const msv_real *T, unsigned U, msv_real *dlt,
                                             msv_real *xs)
{
    return back_step(prob, z, prob->r.healthy, T, U, 1, dlt, xs);
}

/*
 * Ratio test and move T += alpha dlt (alpha <= tmax) over U; the blocking thruster, and
 * those that reach a bound in the same step (ties), join the working set. Returns the
 * blocking thruster (NM: none) and *alpha.
 */
static unsigned lean_move(const lean_prob *prob, msv_real *T, const msv_real *dlt, unsigned U,
                          msv_real tmax, msv_real xs, unsigned *lo_set, unsigned *hi_set,
                          msv_real *alpha)
{
    /* (not reloaded after stores to T) */
    const msv_real *const lo = prob->lo, *const hi = prob->hi;
    const msv_real tol = prob->t.tol_x * xs;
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
    if (block != (unsigned)NM) {
        for (m = U; m != 0u; m &= m - 1u) {
            i = LOW_BIT(m);
            if (i == block ? dlt[i] > MSV_R(0)
                           : (T[i] >= hi[i] - tol && dlt[i] > MSV_R(0))) {
                T[i] = hi[i];
                *hi_set |= 1u << i;
            } else if (i == block || (T[i] <= lo[i] + tol && dlt[i] < MSV_R(0))) {
                T[i] = lo[i];
                *lo_set |= 1u << i;
            } else {
                /* nothing: not at a bound it moves towards, it stays free */
            }
        }
    }
    *alpha = al;
    return block;
}

/* the bookkeeping of a move: a bound released and blocked again without progress (a
 * degenerate vertex) stays fixed until a real step is taken */
static void lean_after_move(const lean_prob *prob, unsigned block, msv_real alpha, msv_real step,
                            msv_real xs, unsigned *released, unsigned *no_release)
{
    if (block != (unsigned)NM && (*released & (1u << block)) != 0u && alpha == MSV_R(0)) {
        *no_release |= 1u << block;
    }
    if (alpha * step > MSV_R(64) * prob->t.tol_x * xs) {
        *no_release = 0u;
        *released = 0u;
    }
}

/* the column Gram's buffer: 6 m columns and the packed m x m Gram (m <= NM free thrusters)
 * at offset o = COLW - TRI(NM) = 15 (room for TRI(NM), and for lean_col_solve's 6 x 6
 * padding when NM >= 6). Row u of the Gram, formed after rows above it, starts at
 * o + TRI(u) >= 6 u (6 u - TRI(u) = 15 - (u - 5)(u - 6) / 2 <= 15): above the columns
 * 0 .. u - 1 it still reads; and 6 m <= COLW ((m - 5)(m - 6) >= 0) */
#define COLW (TRI((unsigned)NM) + 15u)
/* the level's share of lean_work before its r: the column Gram, and at least the row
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
#define LEAN_R0 1u     /* lean_work.mode: the hand-over holds lean_level's first residual */
#define LEAN_BUDGET 2u /* a step budget: no non-negative least squares (lean_norm) */

typedef struct lean_work {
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
} lean_work;

/* l's r, dlt and hand lie beyond n's v and the row factor (G's first 21 values), and T_old
 * follows z (kkt_residual's V) (C99: a negative array size otherwise) */
typedef char lean_work_layout[(offsetof(lean_work, u.l.r) >= offsetof(lean_work, u.n.G) +
                                                               21u * sizeof(msv_real) &&
                               offsetof(lean_work, u.n.T_old) == offsetof(lean_work, u.n.z) +
                                                                 NM * sizeof(msv_real))
                                 ? 1
                                 : -1];

/* the row Gram's null vector (one dependent row), formed once per factor */
static const msv_real *row_null_vector(lean_work *work)
{
    if (!work->have_v) {
        gram_null(work->u.n.G, work->dropped, work->u.n.v);
        work->have_v = 1;
    }
    return work->u.n.v;
}

/* whether the first level's step takes the row Gram over U: at least six free and at most
 * one dependent row (its factor is formed, or kept from an earlier iteration) */
static int lean_rows(const lean_prob *prob, unsigned U, unsigned nU, lean_work *work)
{
    if (nU < 6u) {
        return 0;
    }
    if (!work->have || work->U != U) {
        work->dropped = (unsigned char)row_factor(prob, U, work->u.n.G);
        work->U = U;
        work->have = 1;
        work->have_v = 0;
    }
    return (work->dropped & (work->dropped - 1u)) == 0u;
}

/* lean_level's column Gram of the free set (idx[0 .. nU - 1]: fewer than six free
 * thrusters, or dependent rows), in a frame of its own: the packed Gram (returned, in work's
 * W) and the right-hand side z_u = (c S b)_u' r in work's dlt, from the residual r (in work) */
static MSV_NOINLINE msv_real *lean_colgram(const lean_prob *prob, lean_work *work,
                                           const unsigned char *idx, unsigned nU)
{
    const msv_alloc *a = prob->r.a;
    const msv_real *const r = work->u.l.r;
    msv_real *const z = work->u.l.dlt;
    unsigned j;
    /* the column Gram of the scaled columns c_i S b_i, dependent ones dropped,
     * in one buffer (COLW): the columns at its start, the packed Gram at offset 15,
     * its rows formed last to first; row u overwrites only columns above u (dead
     * by then), each entry the six products in order, column u in registers */
    msv_real *const W = work->u.l.W, *const Pc = W + (COLW - TRI((unsigned)NM));
    unsigned u, v;
    work->have = 0; /* W is over the row factor and its null vector */
    work->have_v = 0;
    for (u = 0; u < nU; ++u) {
        const unsigned iu = idx[u];
        msv_real *cu = W + 6u * u, t = MSV_R(0);
        for (j = 0; j < 6u; ++j) {
            cu[j] = prob->c[iu] * (a->wrench_weight[j] * a->B[j][iu]);
            t += cu[j] * r[j];
        }
        z[u] = t;
    }
    u = nU;
    while (u-- > 0u) {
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

/*
 * The step that step_size took for rounding (at most tol_x of the thrust scale), taken
 * once when the level ends there: T_U += dlt_U, within the box. Not taking it leaves T up
 * to tol_x x from the face's minimiser (1024 EPS times the weights' spread, 0.2 N on a
 * 700 N scale in float), which moves the wrench by second order only but the thrust norm
 * by first order: when the minimiser is unique the least-norm level does not run, and
 * T' W T was 4e-4 above the least norm (bench/least_norm_sweep.py, float). Taken once,
 * the step cannot repeat (the loop that the rounding test guards against).
 */
static void lean_polish(const lean_prob *prob, msv_real *T, const msv_real *dlt, unsigned U)
{
    unsigned m;
    for (m = U; m != 0u; m &= m - 1u) {
        const unsigned i = LOW_BIT(m);
        msv_real t = T[i] + dlt[i];
        t = (t > prob->hi[i]) ? prob->hi[i] : t;
        T[i] = (t < prob->lo[i]) ? prob->lo[i] : t;
    }
}

/*
 * The first level's multipliers when the coarse test leaves a doubt (lean_level: no bound
 * released beyond tol_g, and some multiplier of a releasable bound negative within it).
 * tol_g is an a priori bound of the rounding of any multiplier (its worst sums: every
 * thruster at the thrust scale, the largest S_j B_ji); the rounding of the actual sums is
 * often a hundred times smaller, and a real multiplier inside tol_g left the level at a
 * wrong vertex. Here each multiplier m_i = c_i sum_j B_ji r_j (r_j = S_j^2 (s_j - tau_j),
 * s_j = sum_k B_jk T_k, as lean_level formed them) gets its own bound, from the sums it
 * was formed from: |d s_j| <= gamma_n a_j (a_j = sum_k |B_jk T_k|), then two products, a
 * difference and a product by S_j, and six products summed: with gamma_k <= k EPS / 2,
 * |d m_i| <= (n + 8) EPS / 2 c_i sum_j |B_ji| (S_j^2 (a_j + |tau_j|) + |r_j|), and
 * e_i = (NM + 8) EPS c_i sum_j |B_ji| q_j is twice that. The bound whose multiplier
 * is most negative beyond its e_i is returned (NM: none; the level is then stationary).
 * r: lean_level's residual, already multiplied by S. A call with a step budget does not
 * take this test (lean_level): its cost would raise the budget's worst step on
 * noisy_sensors above firmware/budgets.toml's bound, and a budgeted solve is the best
 * point its iterations reach, not the optimum.
 */
static MSV_NOINLINE unsigned lean_doubt(const lean_prob *prob, const msv_real *T,
                                        const msv_real r[6], unsigned cand, unsigned lo_set)
{
    const msv_alloc *a = prob->r.a;
    const msv_real *B = &a->B[0][0], *S = a->wrench_weight, *tau = prob->tau;
    msv_real s0 = MSV_R(0), s1 = MSV_R(0), s2 = MSV_R(0), s3 = MSV_R(0), s4 = MSV_R(0),
             s5 = MSV_R(0), q0, q1, q2, q3, q4, q5;
    msv_real best = MSV_R(0);
    unsigned m, pick = NM;
    /* a_j = sum_k |B_jk| |T_k| (|B_jk T_k| exactly), one pass over the thrusters */
    for (m = prob->r.healthy; m != 0u; m &= m - 1u) {
        const unsigned i = LOW_BIT(m);
        const msv_real t = MSV_FABS(T[i]);
        s0 += MSV_FABS(B[i]) * t;
        s1 += MSV_FABS(B[(unsigned)NM + i]) * t;
        s2 += MSV_FABS(B[2u * (unsigned)NM + i]) * t;
        s3 += MSV_FABS(B[3u * (unsigned)NM + i]) * t;
        s4 += MSV_FABS(B[4u * (unsigned)NM + i]) * t;
        s5 += MSV_FABS(B[5u * (unsigned)NM + i]) * t;
    }
    q0 = S[0] * S[0] * (s0 + MSV_FABS(tau[0])) + MSV_FABS(r[0]);
    q1 = S[1] * S[1] * (s1 + MSV_FABS(tau[1])) + MSV_FABS(r[1]);
    q2 = S[2] * S[2] * (s2 + MSV_FABS(tau[2])) + MSV_FABS(r[2]);
    q3 = S[3] * S[3] * (s3 + MSV_FABS(tau[3])) + MSV_FABS(r[3]);
    q4 = S[4] * S[4] * (s4 + MSV_FABS(tau[4])) + MSV_FABS(r[4]);
    q5 = S[5] * S[5] * (s5 + MSV_FABS(tau[5])) + MSV_FABS(r[5]);
    for (m = cand; m != 0u; m &= m - 1u) {
        const unsigned i = LOW_BIT(m);
        const msv_real b0 = B[i], b1 = B[(unsigned)NM + i], b2 = B[2u * (unsigned)NM + i],
                       b3 = B[3u * (unsigned)NM + i], b4 = B[4u * (unsigned)NM + i],
                       b5 = B[5u * (unsigned)NM + i];
        msv_real v = b0 * r[0] + b1 * r[1] + b2 * r[2] + b3 * r[3] + b4 * r[4] + b5 * r[5];
        msv_real e = MSV_FABS(b0) * q0 + MSV_FABS(b1) * q1 + MSV_FABS(b2) * q2 +
                     MSV_FABS(b3) * q3 + MSV_FABS(b4) * q4 + MSV_FABS(b5) * q5;
        v *= prob->c[i];
        v = (lo_set & (1u << i)) ? v : -v;
        e *= (MSV_R(NM) + MSV_R(8)) * MSV_EPS * prob->c[i];
        if (v < -e && v < best) {
            best = v;
            pick = i;
        }
    }
    return pick;
}

/*
 * The one level: minimise ||S (B T - tau)||^2 over the box from the feasible T with the
 * working set lo_set / hi_set. The step is the least-norm minimiser on the free set (row
 * Gram, at least six free thrusters of full rank), else a minimiser over its independent
 * columns (column Gram with rank detection). *its receives the iterations, *sat the bounds
 * whose multiplier is positive at the end. Returns LEAN_DONE or LEAN_CAPPED, plus
 * LEAN_UNIQUE when the minimiser is proved unique (the free columns independent and every
 * fixed bound's multiplier positive: it is then also the least-norm one) and LEAN_END_ERR when
 * work->u.l.hand holds lean_err of the end (e, wabs). The hand-over work->u.l.hand holds the
 * first residual on entry when work->mode has LEAN_R0.
 */
static MSV_NOINLINE int lean_level(const lean_prob *prob, msv_real *T, unsigned *lo_set,
                                   unsigned *hi_set, unsigned *its, unsigned *sat,
                                   lean_work *work)
{
    const msv_alloc *a = prob->r.a;
    msv_real *const r = work->u.l.r, *const dlt = work->u.l.dlt, *const hand = work->u.l.hand;
    unsigned it, i, j, m, no_release = 0u, released = 0u;
    int free_step = 0, colrank = 0, first = 1, has_ew = 0;
    for (it = 0; it < prob->lim; ++it) {
        const unsigned F = *lo_set | *hi_set;
        const unsigned U = prob->r.healthy & ~F;
        unsigned nU = 0u, block;
        unsigned char idx[NM];
        msv_real step = MSV_R(0), xs = prob->t.scale, alpha;
        has_ew = 0;
        if (it == 0u && (work->mode & LEAN_R0)) {
            msv_copy6(r, hand); /* the residual of the warm start's choice (the same sums) */
        } else if (free_step != 0) {
            /* a stationarity test after a full step, often the last iteration: the residual
             * with its rounding scale, lean_norm's start (lean_err) when the level ends here */
            hand[1] = lean_resid(prob, T, r); /* (hand, read at iteration 0 only, is free) */
            has_ew = 1;
        } else {
            lean_wrench(prob, T, prob->r.healthy, r);
            for (j = 0; j < 6u; ++j) {
                r[j] -= a->wrench_weight[j] * prob->tau[j];
            }
        }
        if (it == 0u || has_ew) {
            /* the start's objective (lean_solve's exit guard), or lean_err's e */
            msv_real e = MSV_R(0);
            for (j = 0; j < 6u; ++j) {
                e += r[j] * r[j];
            }
            hand[0] = has_ew ? e : hand[0];
            work->e0 = (it == 0u) ? e : work->e0;
        }
        for (m = U; m != 0u && !free_step; m &= m - 1u) {
            idx[nU++] = (unsigned char)LOW_BIT(m);
        }
        if (!free_step && nU > 0u) {
            /* the solves' right-hand side and solution, in dlt (written from it last) */
            msv_real *const z = dlt;
            if (lean_rows(prob, U, nU, work) != 0) {
                const unsigned rd = work->dropped;
                /* the least-norm minimiser of ||r + S B_U dlt||: -W^-1 B_U' S G^+ r; with one
                 * dependent row, r is first projected onto the range of G (orthogonal to its
                 * null vector v), where the factor of the other rows solves G y = r. The
                 * factor serves lean_norm as well (six free columns of rank 5: the usual
                 * saturated case) */
                msv_copy6(z, r);
                if (rd != 0u) {
                    const msv_real *v = row_null_vector(work);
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
                pchol_solve6(work->u.n.G, rd, z);
                step = lean_back_level(prob, z, T, U, dlt, &xs); /* (z is read before dlt) */
                colrank = (nU == 6u && rd == 0u) ? (int)1 : (int)0; /* six independent columns */
            } else {
                /* the column Gram (lean_colgram), dependent columns dropped */
                msv_real *const Pc = lean_colgram(prob, work, idx, nU);
                unsigned u;
                /* (six free columns come here only with two dependent rows or more) */
                const unsigned dropped = lean_col_solve(Pc, nU, z);
                /* dlt_(idx u) = -c z_u in place, last to first (idx[u] >= u: z_u is read
                 * before its place is written), then 0 outside U */
                u = nU;
                while (u-- > 0u) {
                    dlt[idx[u]] = -prob->c[idx[u]] * z[u];
                }
                for (i = 0; i < prob->r.n; ++i) {
                    if (!(U & (1u << i))) {
                        dlt[i] = MSV_R(0);
                    }
                }
                colrank = (nU <= 6u && dropped == 0u) ? (int)1 : (int)0;
                step = step_size(prob, T, dlt, U, &xs);
            }
        } else if (U == 0u) {
            colrank = 1; /* (nU is counted only for a step) */
        } else {
            /* nothing: after a full step, colrank stays that step's */
        }
        /* dlt holds this iteration's step */
        const int tiny = (free_step == 0 && nU > 0u) ? (int)1 : (int)0;
        free_step = 0;
        if (!(step > MSV_R(0))) {
            /* stationary on the working set: the multipliers of the fixed bounds are the
             * gradient c_i (B' S r)_i itself; release the most negative (signed) */
            msv_real best = MSV_R(0);
            unsigned pick = NM, strict = 1u, wrong = 0u, doubt = 0u;
            *sat = 0u;
            for (j = 0; j < 6u; ++j) {
                r[j] *= a->wrench_weight[j];
            }
            for (m = F & prob->r.healthy; m != 0u; m &= m - 1u) {
                msv_real v = MSV_R(0);
                i = LOW_BIT(m);
                v += a->B[0][i] * r[0];
                v += a->B[1][i] * r[1];
                v += a->B[2][i] * r[2];
                v += a->B[3][i] * r[3];
                v += a->B[4][i] * r[4];
                v += a->B[5][i] * r[5];
                v *= prob->c[i];
                v = (*lo_set & (1u << i)) ? v : -v;
                if (v > prob->t.tol_g) {
                    *sat |= 1u << i;
                } else {
                    strict = 0u;
                }
                if (!(no_release & (1u << i)) && v < -prob->t.tol_g) {
                    wrong |= 1u << i;
                    if (v < best) {
                        best = v;
                        pick = i;
                    }
                } else if (!(no_release & (1u << i)) && v < MSV_R(0)) {
                    doubt |= 1u << i;
                } else {
                    /* nothing: of the right sign, or kept fixed (no_release) */
                }
            }
            if (pick == (unsigned)NM && doubt != 0u && !(work->mode & LEAN_BUDGET)) {
                pick = lean_doubt(prob, T, r, doubt, *lo_set);
                wrong = (pick == (unsigned)NM) ? 0u : (1u << pick);
            }
            if (pick == (unsigned)NM) {
                if (tiny != 0) {
                    lean_polish(prob, T, dlt, U);
                }
                *its = it + 1u;
                return LEAN_DONE | ((colrank && strict) ? LEAN_UNIQUE : 0) |
                       (has_ew ? LEAN_END_ERR : 0);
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
        block = lean_move(prob, T, dlt, U, MSV_R(1), xs, lo_set, hi_set, &alpha);
        lean_after_move(prob, block, alpha, step, xs, &released, &no_release);
        free_step = (block == (unsigned)NM) ? (int)1 : (int)0;
    }
    *its = prob->lim;
    *sat = *lo_set | *hi_set;
    return LEAN_CAPPED | (has_ew ? LEAN_END_ERR : 0);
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
 * The test is a proof only where its slopes are not rounding (a slope of 1e-13 taken for a
 * real one gives a bound on t of about 1e17 and can "prove" a vertex that is not the least
 * norm). So:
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
    h += b[2u * (unsigned)NM] * v[2];
    s += MSV_FABS(b[2u * (unsigned)NM] * v[2]);
    h += b[3u * (unsigned)NM] * v[3];
    s += MSV_FABS(b[3u * (unsigned)NM] * v[3]);
    h += b[4u * (unsigned)NM] * v[4];
    s += MSV_FABS(b[4u * (unsigned)NM] * v[4]);
    h += b[5u * (unsigned)NM] * v[5];
    s += MSV_FABS(b[5u * (unsigned)NM] * v[5]);
    *habs = s;
    return h;
}

static MSV_NOINLINE int lean_vertex_ok(const lean_prob *prob, lean_work *work, const msv_real *dlt,
                                       unsigned F, unsigned lo_set)
{
    msv_real v[6], tlo, thi, hfree = MSV_R(0);
    unsigned k, m;
    if ((work->dropped & (work->dropped - 1u)) != 0u) {
        return 0; /* more than one null direction: the non-negative least squares */
    }
    msv_copy6(v, row_null_vector(work));
    for (k = 0; k < 6u; ++k) {
        v[k] *= prob->r.a->wrench_weight[k];
    }
    /* the bound on t: the free thrusters' |h_i| + e_i */
    for (m = prob->r.healthy & ~F; m != 0u; m &= m - 1u) {
        msv_real habs, h;
        const unsigned i = LOW_BIT(m);
        h = MSV_FABS(vertex_h(&prob->r.a->B[0][i], v, &habs) * prob->c[i]);
        h += MSV_R(8) * MSV_EPS * prob->c[i] * habs;
        hfree = (h > hfree) ? h : hfree;
    }
    /* |t| <= tol_n / hfree (no free thruster, or all exactly 0: t is not bounded by them) */
    thi = (hfree > MSV_R(0)) ? prob->t.tol_n / hfree : MSV_R(1e30);
    tlo = -thi;
    for (m = F; m != 0u; m &= m - 1u) {
        msv_real h, e, a, b, habs;
        const unsigned i = LOW_BIT(m);
        h = vertex_h(&prob->r.a->B[0][i], v, &habs) * prob->c[i];
        e = MSV_R(8) * MSV_EPS * prob->c[i] * habs;
        /* signed multiplier b - t a >= 0 (its bound's side), for every slope within e of a */
        a = (lo_set & (1u << i)) ? h : -h;
        b = ((lo_set & (1u << i)) ? -dlt[i] : dlt[i]) / prob->c[i] + prob->t.tol_n;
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
static msv_real lean_resid(const lean_prob *prob, const msv_real *T, msv_real r[6])
{
    const msv_real *B = &prob->r.a->B[0][0], *S = prob->r.a->wrench_weight, *tau = prob->tau;
    msv_real w = MSV_R(0);
    msv_real s0 = MSV_R(0), s1 = MSV_R(0), s2 = MSV_R(0), s3 = MSV_R(0), s4 = MSV_R(0),
             s5 = MSV_R(0);
    msv_real a0 = MSV_R(0), a1 = MSV_R(0), a2 = MSV_R(0), a3 = MSV_R(0), a4 = MSV_R(0),
             a5 = MSV_R(0);
    unsigned i;
    for (i = 0; i < prob->r.n; ++i) {
        const msv_real t = T[i];
        const msv_real v0 = B[i] * t, v1 = B[(unsigned)NM + i] * t,
                       v2 = B[2u * (unsigned)NM + i] * t, v3 = B[3u * (unsigned)NM + i] * t,
                       v4 = B[4u * (unsigned)NM + i] * t, v5 = B[5u * (unsigned)NM + i] * t;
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
static msv_real lean_err(const lean_prob *prob, const msv_real *T, msv_real *wabs)
{
    msv_real r[6], e = MSV_R(0);
    unsigned j;
    *wabs = lean_resid(prob, T, r);
    for (j = 0; j < 6u; ++j) {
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

static int lean_lost(const lean_prob *prob, msv_real *T, const msv_real *T_old, msv_real *e,
                     msv_real *w)
{
    msv_real w1, e1 = lean_err(prob, T, &w1), del;
    const msv_real e0 = *e, w0 = *w;
    /* the wrench's rounding in a step along an exact null direction is about
     * del = 256 EPS max_j sum_i |S_j B_ji T_i|, which moves |r|^2 by 2 |r| del + del^2 */
    del = MSV_R(256) * MSV_EPS * (w0 + w1);
    if (e1 > rounding_limit(e0, del)) {
        msv_copy(T, T_old, prob->r.n);
        return 1;
    }
    *e = e1;
    *w = w1;
    return 0;
}

/*
 * One refinement of the least-norm step's wrench (lean_norm, after a step that lost it):
 * z -= G^+ q with q = S B_U dlt_U (in the range of G) on the row factor of the step (in
 * work->u.n.G; z = G^+ S B_U T_U, still in work->u.n.z), and the step formed again from z:
 * dlt_U -= W^-1 B_U' S G^+ q, the multipliers over F refined with it. The step keeps
 * the wrench only as well as the row Gram's solve: its residual q is up to about
 * kappa(G) EPS |S B_U T_U|, which in float under spread wrench weights (kappa 1e3 to 1e4)
 * exceeds lean_lost's rounding allowance (bench/least_norm_sweep.py's case 43346: the level
 * ended 21 % above the least norm). The refined residual is about kappa EPS of q, plus
 * q's own rounding. Only on that rare path: the common step's cost is unchanged. T: the
 * last good point (T_old's copy, which serves as scratch and is written back).
 */
static MSV_NOINLINE void lean_step_refine(const lean_prob *prob, const msv_real *T,
                                          msv_real *dlt, unsigned U, lean_work *work)
{
    msv_real *const z = work->u.n.z, *const q = work->u.n.T_old;
    msv_real xs;
    unsigned j;
    /* q = G^+ S B_U dlt_U (T_old as scratch: lean_lost left T there), z -= q, the step formed
     * again from z (its multipliers over F with it), then T_old again */
    lean_wrench(prob, dlt, U, q);
    pchol_solve6(work->u.n.G, work->dropped, q);
    for (j = 0; j < 6u; ++j) {
        z[j] -= q[j];
    }
    (void)lean_back_norm(prob, z, T, U, dlt, &xs);
    msv_copy(q, T, prob->r.n);
}

/* lean_norm's loop state between its calls: lean_solve runs it, and kkt_residual at a
 * degenerate vertex from its own frame (lean_norm returns LEAN_KKT; lean_norm_descent goes on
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
 * returns LEAN_KKT with the gradient g = W^1/2 T in work->u.n.z, lean_solve runs
 * kkt_residual and lean_norm_descent the step along the direction (LEAN_MORE: lean_norm goes
 * on). Iterations from ns->it on; ns->it is their count when the level ends (LEAN_DONE)
 * and prob->lim when the budget ends it (LEAN_CAPPED).
 */
#define LEAN_KKT 8
#define LEAN_MORE 16

static MSV_NOINLINE int lean_norm(const lean_prob *prob, msv_real *T, unsigned *lo_set,
                                  unsigned *hi_set, lean_nstate *ns, lean_work *work)
{
    msv_real *const P = work->u.n.G;
    msv_real *const T_old = work->u.n.T_old, *const dlt = work->u.n.dlt, *const z = work->u.n.z;
    unsigned it, i, m;
    int free_step = 0; /* (the iteration after a KKT step takes its step in full) */
    for (it = ns->it; it < prob->lim; ++it) {
        const unsigned F = *lo_set | *hi_set;
        const unsigned U = prob->r.healthy & ~F;
        unsigned block, lo0, hi0;
        msv_real step = MSV_R(0), xs = prob->t.scale, alpha;
        if (!free_step) {
            if (!work->have || U != work->U) {
                /* the factor of the last iteration (or of lean_level) serves while the free
                 * set is the same */
                work->dropped = (unsigned char)row_factor(prob, U, P);
                work->U = U;
                work->have = 1;
                work->have_v = 0;
            }
            lean_wrench(prob, T, U, z);
            pchol_solve6(P, work->dropped, z);
            /* dlt = W^-1 B' S z - T; over F: -c_i times the bound's multiplier */
            step = lean_back_norm(prob, z, T, U, dlt, &xs);
        }
        /* after a full step (no bound reached) the multipliers of the fixed bounds are those
         * of the step: it lands in the range of W^-1 B_U' S and keeps the wrench, so its
         * G^+ S B_U T_U is the same z; dlt over F is still theirs */
        free_step = 0;
        if (!(step > MSV_R(0))) {
            msv_real best = MSV_R(0);
            unsigned pick = NM;
            for (m = F & prob->r.healthy; m != 0u; m &= m - 1u) {
                msv_real v;
                i = LOW_BIT(m);
                v = -dlt[i] / prob->c[i];
                v = (*lo_set & (1u << i)) ? v : -v;
                if (!(ns->no_release & (1u << i)) && v < -prob->t.tol_n && v < best) {
                    best = v;
                    pick = i;
                }
            }
            if (pick == (unsigned)NM) {
                ns->it = it + 1u;
                return LEAN_DONE;
            }
            if (work->dropped != 0u &&
                lean_vertex_ok(prob, work, dlt, F & prob->r.healthy, *lo_set)) {
                ns->it = it + 1u;
                return LEAN_DONE;
            }
            if (work->dropped == 0u || (work->mode & LEAN_BUDGET)) {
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
            for (i = 0; i < prob->r.n; ++i) {
                z[i] = T[i] / prob->c[i];
            }
            ns->it = it;
            return LEAN_KKT;
        }
        msv_copy(T_old, T, prob->r.n);
        lo0 = *lo_set;
        hi0 = *hi_set;
        /* a step that loses the wrench is taken back with its working set (the thruster it
         * fixed at a bound is back inside its box), its wrench refined once and taken again
         * (lean_step_refine, unbudgeted solves); lost again, the level ends at the last good
         * point */
        m = 0u;
        for (;;) {
            block = lean_move(prob, T, dlt, U, MSV_R(1), xs, lo_set, hi_set, &alpha);
            if (!lean_lost(prob, T, T_old, &ns->e0, &ns->w0)) {
                break;
            }
            *lo_set = lo0;
            *hi_set = hi0;
            if (m != 0u || (work->mode & LEAN_BUDGET)) {
                /* (a budgeted solve ends there, as it does not refine its end either: its
                 * worst step stays the bound of docs/firmware.md) */
                ns->it = it + 1u;
                return LEAN_DONE;
            }
            lean_step_refine(prob, T, dlt, U, work);
            ++m;
        }
        lean_after_move(prob, block, alpha, step, xs, &ns->released, &ns->no_release);
        free_step = (block == (unsigned)NM) ? (int)1 : (int)0;
    }
    ns->it = prob->lim;
    return LEAN_CAPPED;
}

/* the step of lean_norm's iteration ns->it along kkt_residual's residual r (in
 * work->u.n.dlt; g in work->u.n.z): LEAN_DONE when it proves the vertex optimal (or its
 * direction is blocked at once, or loses the wrench), else LEAN_MORE */
static MSV_NOINLINE int lean_norm_descent(const lean_prob *prob, msv_real *T,
                                          unsigned *lo_set, unsigned *hi_set, lean_nstate *ns,
                                          lean_work *work)
{
    msv_real *const T_old = work->u.n.T_old, *const dlt = work->u.n.dlt;
    const msv_real *const g = work->u.n.z, *const r = dlt;
    const unsigned F = *lo_set | *hi_set, lo0 = *lo_set, hi0 = *hi_set;
    unsigned U = prob->r.healthy & ~F, block, i, released = 0u;
    int lost;
    msv_real rmax = MSV_R(0), gmax = MSV_R(0), gd = MSV_R(0), curv = MSV_R(0), gabs = MSV_R(0);
    msv_real step = MSV_R(0), xs = prob->t.scale, alpha, tmax;
    ns->it += 1u; /* this iteration counts, whatever its end */
    for (i = 0; i < prob->r.n; ++i) {
        rmax = (MSV_FABS(r[i]) > rmax) ? MSV_FABS(r[i]) : rmax;
        gmax = (MSV_FABS(g[i]) > gmax) ? MSV_FABS(g[i]) : gmax;
    }
    /* a residual at the rounding level of the projected gradient proves nothing */
    if (!(rmax > MSV_R(64) * MSV_EPS * (MSV_R(1) + (msv_real)prob->r.n) * gmax)) {
        return LEAN_DONE;
    }
    for (i = 0; i < prob->r.n; ++i) {
        /* a fixed thruster moves with the direction when it points inwards by more than
         * sqrt(EPS) of the direction */
        const msv_real inward = (*lo_set & (1u << i)) ? -r[i] : r[i];
        msv_real d = -r[i];
        if ((F & prob->r.healthy & (1u << i)) != 0u) {
            if (inward > MSV_SQRT(MSV_EPS) * rmax) {
                released |= 1u << i;
            } else {
                d = MSV_R(0);
            }
        }
        gd += g[i] * d;
        gabs += MSV_FABS(g[i] * d);
        curv += d * d;
        dlt[i] = prob->c[i] * d; /* thrust units */
    }
    /* a descent only when g'd is negative beyond its rounding (n products summed: at most
     * n EPS / 2 of sum |g_i d_i|; 2 NM EPS with a margin) */
    if (!(gd < MSV_R(0)) || !(curv > MSV_R(0)) ||
        !(-gd > MSV_R(2) * MSV_R(NM) * MSV_EPS * gabs)) {
        return LEAN_DONE;
    }
    *lo_set &= ~released;
    *hi_set &= ~released;
    U |= released;
    tmax = -gd / curv; /* the exact minimiser along the direction */
    for (i = 0; i < prob->r.n; ++i) {
        xs = (MSV_FABS(T[i]) > xs) ? MSV_FABS(T[i]) : xs;
        step = (MSV_FABS(dlt[i]) > step) ? MSV_FABS(dlt[i]) : step;
    }
    msv_copy(T_old, T, prob->r.n);
    block = lean_move(prob, T, dlt, U, tmax, xs, lo_set, hi_set, &alpha);
    /* a step that loses the wrench ends the level at the last good point, with the working
     * set it had there (the released bounds fixed again, the step's blocking one free); a
     * descent direction blocked at once is optimal to precision */
    lost = lean_lost(prob, T, T_old, &ns->e0, &ns->w0);
    *lo_set = lost ? lo0 : *lo_set;
    *hi_set = lost ? hi0 : *hi_set;
    if (lost || !(alpha * step > MSV_R(64) * prob->t.tol_x * xs)) {
        return LEAN_DONE;
    }
    ns->released = released;
    lean_after_move(prob, block, alpha, step, xs, &ns->released, &ns->no_release);
    return LEAN_MORE;
}

/* ||S (B T - tau)||^2 (the wrench over the healthy thrusters, failed ones are at 0) and the
 * residual y = S B T - S tau */
static msv_real lean_obj(const lean_prob *prob, const msv_real *T, msv_real y[6])
{
    msv_real e = MSV_R(0);
    unsigned j;
    lean_wrench(prob, T, prob->r.healthy, y);
    for (j = 0; j < 6u; ++j) {
        y[j] -= prob->r.a->wrench_weight[j] * prob->tau[j];
        e += y[j] * y[j];
    }
    return e;
}

/* the warm start (in its own frame, gone before the solve): the warm set made safe
 * (healthy thrusters with a bound, on one side only), its thrusters on their bounds and
 * the others at t_start clipped; it replaces the clipped pseudo-inverse T when its
 * objective is not larger */
static MSV_NOINLINE int lean_warm_pick(const lean_prob *prob, const lean_start *start, msv_real *T,
                                       unsigned *lo_set, unsigned *hi_set, msv_real r0[6])
{
    const unsigned both = start->lo_set & start->hi_set;
    const unsigned wl = start->lo_set & start->bounded & prob->r.healthy & ~both;
    const unsigned wh = start->hi_set & start->bounded & prob->r.healthy & ~both;
    const msv_real *B = &prob->r.a->B[0][0], *S = prob->r.a->wrench_weight, *ts = start->t_start;
    const msv_real *const lo = prob->lo, *const hi = prob->hi;
    msv_real Tw[NM], rw[6], s0 = MSV_R(0), s1 = MSV_R(0), s2 = MSV_R(0), s3 = MSV_R(0),
             s4 = MSV_R(0), s5 = MSV_R(0), e = MSV_R(0);
    unsigned i;
    if ((wl | wh) == 0u) {
        return 0;
    }
    for (i = 0; i < prob->r.n; ++i) {
        const msv_real l = lo[i], h = hi[i];
        msv_real x = ts[i];
        x = (x > h) ? h : ((x < l) ? l : x);
        x = ((wl & (1u << i)) != 0u) ? l : (((wh & (1u << i)) != 0u) ? h : x);
        if ((prob->r.healthy & (1u << i)) != 0u) {
            /* its wrench in the same pass (lean_obj's sums) */
            Tw[i] = x;
            MSV_BT_ADD(B, i, x);
        } else {
            Tw[i] = MSV_R(0);
        }
    }
    rw[0] = S[0] * s0;
    rw[1] = S[1] * s1;
    rw[2] = S[2] * s2;
    rw[3] = S[3] * s3;
    rw[4] = S[4] * s4;
    rw[5] = S[5] * s5;
    for (i = 0; i < 6u; ++i) {
        rw[i] -= S[i] * prob->tau[i];
        e += rw[i] * rw[i];
    }
    /* the residual of the one chosen is the first of lean_level (r0) */
    if (e <= lean_obj(prob, T, r0)) {
        msv_copy(T, Tw, prob->r.n);
        msv_copy6(r0, rw);
        *lo_set = wl;
        *hi_set = wh;
    }
    return 1;
}


/* ---- the final refinement of an unbudgeted solve ---------------------------------------
 * The stationarity of a saturated face, S B_U' S (B T - tau) = 0, cancels terms of size
 * |S B| |r|, and the level's last steps are formed from that residual in working precision:
 * their rounding reaches T through the free columns' conditioning (in float T' W T ended
 * 1e-6 above the least norm in about one saturated problem in a hundred, and the wrench a few
 * EPS of its sums off the face's). lean_refine takes the solve's end (its working set) and
 * refines its free thrusters to the face's exact answer, the least W-norm least-squares point
 * x_U = W_U^-1 B_U' S G^+ S (tau - B_F T_F): a residual formed with error-free
 * transformations (TwoProduct by a fused multiply-add, TwoSum: Ogita, Rump and Oishi's
 * Dot2, about EPS^2 of the sums' terms before its one rounding), then the existing factors
 * solve the correction. Iterative refinement with an accurate residual converges while
 * kappa EPS < 1 (the factors' own rounding only slows it), to about EPS of T per iteration. */
#ifdef MSV_USE_FLOAT
#define MSV_FMA fmaf
#else
#define MSV_FMA fma
#endif

/* the compensated sum of x_k y_k (k < 6, stride sx, sy) plus c: Dot2 (TwoProduct, TwoSum);
 * lo (when not NULL): the rounding of the result (TwoSum), the sum being the double word
 * result + *lo to about EPS^2 of its terms. Not inlined: the library's explicit fused
 * multiply-adds stay in the functions tools/footprint.py (EXPLICIT_FMA) names */
static MSV_NOINLINE msv_real dot2(const msv_real *x, unsigned sx, const msv_real *y,
                                  unsigned sy, unsigned n, msv_real c, msv_real *lo)
{
    msv_real p = c, e = MSV_R(0), t, bb;
    unsigned k;
    for (k = 0; k < n; ++k) {
        const msv_real a = x[k * sx], b = y[k * sy];
        const msv_real h = a * b, q = MSV_FMA(a, b, -h);
        t = p + h;
        bb = t - p;
        e += ((p - (t - bb)) + (h - bb)) + q;
        p = t;
    }
    t = p + e;
    if (lo != NULL) {
        bb = t - p;
        *lo = (p - (t - bb)) + (e - bb);
    }
    return t;
}

/* r_j = S_j (sum_k B_jk T_k - tau_j), the sum compensated (dot2, over every thruster: a failed
 * one is at 0); one rounding of the sum, one of the product by S_j */
static void lean_resid2(const lean_prob *prob, const msv_real *T, msv_real r[6])
{
    const msv_alloc *a = prob->r.a;
    unsigned j;
    for (j = 0; j < 6u; ++j) {
        r[j] = a->wrench_weight[j] * dot2(a->B[j], 1u, T, 1u, prob->r.n, -prob->tau[j], NULL);
    }
}

/* S_j^2 (sum_k B_jk T_k - tau_j) as the double word r_j + rl_j: the compensated sum's
 * rounding kept, and each product by S_j a TwoProduct (its rounding in rl_j). At a saturated
 * optimum the residual is the wrench the box cannot give, up to 100 times the free columns'
 * share |S B_U T_U| on these problems, and the stationarity B_U' S^2 rho = 0 cancels it:
 * a residual rounded once to working precision (EPS |S^2 rho|) moves the face's answer by
 * EPS |rho| / |S B_U|, 14 units of T in float (sweep case 112363), which no refinement
 * removes. Not inlined: its TwoProducts' fma() stay here (tools/footprint.py, EXPLICIT_FMA) */
static MSV_NOINLINE void lean_resid_w(const lean_prob *prob, const msv_real *T,
                                      msv_real r[6], msv_real rl[6])
{
    const msv_alloc *a = prob->r.a;
    unsigned j;
    for (j = 0; j < 6u; ++j) {
        const msv_real s = a->wrench_weight[j];
        msv_real l, h = dot2(a->B[j], 1u, T, 1u, prob->r.n, -prob->tau[j], &l), p;
        p = s * h;
        l = MSV_FMA(s, h, -p) + s * l;
        h = s * p;
        rl[j] = MSV_FMA(s, p, -h) + s * l;
        r[j] = h;
    }
}

/* one refinement on the column Gram of the free set U: the gradient
 * g_u = c_u sum_j B_ju S_j^2 rho_j of the compensated residual rho kept as a double word
 * through its weighting (lean_resid_w, its low words in work's hand: lean_solve has read
 * the hand-over by then), compensated itself (the cancellation of the stationarity is in
 * this sum), and T_U -= c H^-1 g over the independent columns (H's rank decisions: a
 * dependent column keeps its value), taken only when every one stays in its box. Returns
 * the dependent columns (bits of u), or REFINE_OUT with the bits of the thrusters the step
 * would take out of their box (T unchanged; the step's ends T_U - c H^-1 g in work's dlt,
 * for refine_block) */
#define REFINE_OUT 0x80000000u
static MSV_NOINLINE unsigned refine_cols(const lean_prob *prob, msv_real *T, unsigned U, lean_work *work)
{
    const msv_alloc *a = prob->r.a;
    msv_real *const r = work->u.l.r, *const z = work->u.l.dlt, *const rl = work->u.l.hand;
    msv_real *Pc;
    unsigned char idx[NM] = {0}; /* (the first nU are read; zeroed for -O3's
                                  * maybe-uninitialized, which cannot see it) */
    unsigned u, j, dropped, nU = 0u;
    for (u = U; u != 0u; u &= u - 1u) {
        idx[nU++] = (unsigned char)LOW_BIT(u);
    }
    lean_resid_w(prob, T, r, rl);
    Pc = lean_colgram(prob, work, idx, nU); /* (its z, from r, is not used) */
    for (u = 0; u < nU; ++u) {
        const msv_real *bu = &a->B[0][idx[u]];
        msv_real t = MSV_R(0);
        for (j = 0; j < 6u; ++j) {
            t += bu[j * (unsigned)NM] * rl[j];
        }
        z[u] = prob->c[idx[u]] * dot2(bu, NM, r, 1u, 6u, t, NULL);
    }
    dropped = lean_col_solve(Pc, nU, z);
    for (u = 0, j = 0u; u < nU; ++u) {
        const unsigned i = idx[u];
        z[u] = T[i] - prob->c[i] * z[u];
        j |= (z[u] >= prob->lo[i] && z[u] <= prob->hi[i]) ? 0u : 1u << i;
    }
    for (u = 0; u < nU && j == 0u; ++u) {
        T[idx[u]] = z[u];
    }
    return (j == 0u) ? dropped : (REFINE_OUT | j);
}

/* the active-set step of a refinement that leaves the box (out: refine_cols' bits, its ends
 * in work's dlt, in U's order): T_U moved along it to the first bound it crosses (the
 * face's wrench error does not rise along it: the face's answer is its end), that thruster
 * exactly at that bound; returns its bit */
static MSV_NOINLINE unsigned refine_block(const lean_prob *prob, msv_real *T, unsigned U,
                                          unsigned out, const lean_work *work)
{
    const msv_real *const z = work->u.l.dlt;
    msv_real al = MSV_R(1);
    unsigned m, u, b = LOW_BIT(out & ~REFINE_OUT);
    for (m = U, u = 0u; m != 0u; m &= m - 1u, ++u) {
        const unsigned i = LOW_BIT(m);
        const msv_real lim = (z[u] > prob->hi[i]) ? prob->hi[i] : prob->lo[i];
        const msv_real t = (out & (1u << i)) ? (lim - T[i]) / (z[u] - T[i]) : MSV_R(1);
        b = (t < al) ? i : b;
        al = (t < al) ? t : al;
    }
    al = (al > MSV_R(0)) ? al : MSV_R(0);
    for (m = U, u = 0u; m != 0u; m &= m - 1u, ++u) {
        const unsigned i = LOW_BIT(m);
        const msv_real t = (i == b) ? ((z[u] > prob->hi[i]) ? prob->hi[i] : prob->lo[i])
                                    : T[i] + al * (z[u] - T[i]);
        T[i] = (t < prob->lo[i]) ? prob->lo[i] : ((t > prob->hi[i]) ? prob->hi[i] : t);
    }
    return 1u << b;
}

/* the refinement of the least norm on a free set U with dependent columns: T_U is the
 * least W-norm point of its wrench S B_U T_U when it is W^-1 B_U' S z for some z. From
 * z = 0, each iteration forms s = T_U - W^-1 B_U' S z (the stationarity), solves
 * G mu = S B_U s (G the row Gram; the right-hand side is in G's range, so the factor of its
 * independent rows solves it) and takes T_U += W^-1 B_U' S mu - s, z += mu, when every one
 * stays in its box (else it stops): the wrench is kept (to the rounding of the right-hand
 * side's consistency, which refine_cols then takes back) and s goes to its rounding, which
 * moves T' W T by second order only */
static MSV_NOINLINE void refine_norm(const lean_prob *prob, msv_real *T, unsigned U, lean_work *work)
{
    msv_real *const G = work->u.n.G, *const z = work->u.n.z, *const s = work->u.n.T_old,
                    *const d = work->u.n.dlt;
    msv_real q[6], xs;
    unsigned j, m, k, ok = 1u, dropped = row_factor(prob, U, G);
    for (j = 0; j < 6u; ++j) {
        z[j] = MSV_R(0);
    }
    for (k = 0; k < 2u && ok; ++k) {
        (void)lean_back_level(prob, z, T, U, d, &xs); /* d = -W^-1 B' S z over U */
        for (m = U; m != 0u; m &= m - 1u) {
            const unsigned i = LOW_BIT(m);
            s[i] = T[i] + d[i];
        }
        lean_wrench(prob, s, U, q);
        pchol_solve6(G, dropped, q);
        (void)lean_back_level(prob, q, T, U, d, &xs); /* d = -W^-1 B' S mu */
        for (m = U; m != 0u; m &= m - 1u) {
            const unsigned i = LOW_BIT(m);
            d[i] = T[i] - s[i] - d[i];
            ok &= (d[i] >= prob->lo[i] && d[i] <= prob->hi[i]) ? 1u : 0u;
        }
        for (m = U; m != 0u && ok; m &= m - 1u) {
            const unsigned i = LOW_BIT(m);
            T[i] = d[i];
        }
        for (j = 0; j < 6u; ++j) {
            z[j] += q[j];
        }
    }
}

/* the least-norm multipliers of the fixed bounds in tie (those whose first-level multiplier
 * lean_recheck found zero within its rounding: their thrust can move at no cost in the
 * wrench when the free columns U make up for it). At the least norm of the face,
 * T_U = -W_U^-1 B_U' S z with S B_U T_U = -G z (G the row Gram over U): z = -G^+ S B_U T_U
 * (the factor's solve on its independent rows: for a column in G's range its product
 * b_i' S z does not depend on the choice). The bound's multiplier W_i T_i + b_i' S z, scaled
 * by c_i^2, is -dlt_i of the least-norm level's step (lean_back_norm from G^+ S B_U T_U):
 * at a lower bound dlt_i > 0, at an upper one dlt_i < 0, is a norm the release lowers. Its
 * rounding is taken as 64 EPS of the terms |T_i| + c_i^2 sum_j |B_ji S_j z_j| (T refined to
 * a few units, z from a solve of the refined wrench); a release inside it would only move
 * T_i by that rounding (refine_cols then keeps the face's wrench). Returns the bound with
 * the largest scaled step (dlt_i / c_i; 0: none); lean_recheck_all marks it RECHECK_NORM: the
 * face's wrench is kept, so lean_refine takes refine_norm over U and it at once (the wrench's
 * refinement over those columns, dependent, could take any of them out of the box). Case
 * 7633 of bench/least_norm_sweep.py: a one-way thruster kept at 0 with dlt_i / T's scale of
 * 3e-3 ended 6.6e-6 above the least norm in float */
#define RECHECK_NORM 0x40000000u
#define RECHECK_TIE 0x20000000u /* lean_recheck: no release, these bits' multipliers are 0 */
static MSV_NOINLINE unsigned lean_recheck_norm(const lean_prob *prob, const msv_real *T,
                                               unsigned U, unsigned lo_set, unsigned tie,
                                               lean_work *work)
{
    const msv_alloc *a = prob->r.a;
    const msv_real *S = a->wrench_weight;
    msv_real *const G = work->u.n.G, *const d = work->u.n.dlt;
    msv_real z[6], xs, best = MSV_R(0);
    unsigned j, m, pick = 0u;
    const unsigned dropped = row_factor(prob, U, G);
    work->have = 0; /* (G is this factor now, not the first level's) */
    work->have_v = 0;
    lean_wrench(prob, T, U, z);
    pchol_solve6(G, dropped, z);
    (void)lean_back_norm(prob, z, T, U, d, &xs);
    for (m = tie; m != 0u; m &= m - 1u) {
        const unsigned i = LOW_BIT(m);
        const msv_real c2 = prob->c[i] * prob->c[i];
        msv_real e = MSV_FABS(T[i]), v = (lo_set & (1u << i)) ? d[i] : -d[i];
        for (j = 0; j < 6u; ++j) {
            e += c2 * MSV_FABS(a->B[j][i] * S[j] * z[j]);
        }
        if (v > MSV_R(64) * MSV_EPS * e && v / prob->c[i] > best) {
            best = v / prob->c[i];
            pick = 1u << i;
        }
    }
    return pick;
}

/* the first level's multipliers of the fixed bounds at the refined end, from its
 * compensated residual: m_i = c_i sum_j B_ji S_j r_j (lo_set's sign). Each is known to
 * within its own rounding: the residual's two roundings and the sum's six products,
 * (NM + 8) EPS c_i sum_j |B_ji S_j r_j| (lean_doubt's factor), and T's own, a half unit
 * of each T_k, which moves r_j by EPS / 2 S_j a_j (a_j = sum_k |B_jk T_k|) and m_i by
 * EPS / 2 c_i sum_j |B_ji S_j| S_j a_j, taken four times (T is refined to a few units).
 * lean_level's test took a multiplier inside tol_g (a bound of the working precision
 * residual's rounding, every thruster at the thrust scale) for zero; beyond this bound it is
 * real: the bound with the most negative one is returned (a bit); with none, the bounds
 * whose multiplier is zero within it (RECHECK_TIE and their bits; 0: none of either) */
static MSV_NOINLINE unsigned lean_recheck(const lean_prob *prob, const msv_real *T,
                                          unsigned lo_set, unsigned hi_set)
{
    const msv_alloc *a = prob->r.a;
    const msv_real *S = a->wrench_weight;
    msv_real r[6], q[6], best = MSV_R(0);
    unsigned j, m, pick = 0u, tie = 0u;
    lean_resid2(prob, T, r);
    for (j = 0; j < 6u; ++j) {
        msv_real aj = MSV_R(0);
        for (m = prob->r.healthy; m != 0u; m &= m - 1u) {
            const unsigned k = LOW_BIT(m);
            aj += MSV_FABS(a->B[j][k] * T[k]);
        }
        r[j] *= S[j];
        q[j] = MSV_R(2) * S[j] * S[j] * aj + (MSV_R(NM) + MSV_R(8)) * MSV_FABS(r[j]);
    }
    for (m = prob->r.healthy & (lo_set | hi_set); m != 0u; m &= m - 1u) {
        const unsigned i = LOW_BIT(m);
        msv_real v = dot2(&a->B[0][i], NM, r, 1u, 6u, MSV_R(0), NULL), e = MSV_R(0);
        for (j = 0; j < 6u; ++j) {
            e += MSV_FABS(a->B[j][i]) * q[j];
        }
        v = (lo_set & (1u << i)) ? v : -v;
        if (v < -MSV_EPS * e && v * prob->c[i] < best) {
            best = v * prob->c[i];
            pick = 1u << i;
        }
        tie |= (MSV_FABS(v) <= MSV_EPS * e) ? 1u << i : 0u;
    }
    /* (no first-level release: the bounds of a zero multiplier, for lean_recheck_norm,
     * which lean_refine calls itself so that the two frames are not nested) */
    return (pick != 0u) ? pick : ((tie != 0u) ? (RECHECK_TIE | tie) : 0u);
}

/* the bound lean_refine releases (0: none): lean_recheck's first-level one, or else
 * lean_recheck_norm's among the bounds of a zero first-level multiplier (marked
 * RECHECK_NORM); the two called one after the other, not nested, and this one inlined
 * into lean_refine (the static stack of msv_ctrl_step, firmware/budgets.toml) */
static MSV_INLINE unsigned lean_recheck_all(const lean_prob *prob, const msv_real *T,
                                            unsigned U, unsigned lo_set, unsigned hi_set,
                                            lean_work *work)
{
    unsigned pick = lean_recheck(prob, T, lo_set, hi_set);
    if ((pick & RECHECK_TIE) != 0u) {
        pick = lean_recheck_norm(prob, T, U, lo_set, pick & ~RECHECK_TIE, work);
        pick |= (pick != 0u) ? RECHECK_NORM : 0u;
    }
    return pick;
}

/* the refinement of the solve's end on its working set (lean_solve, unbudgeted): the free
 * thrusters strictly inside their box (one the level left on a bound, by lean_move's clip or
 * lean_polish's, is fixed there) refined to the face's answer: once on the column Gram (the
 * wrench); with dependent columns, the least norm (refine_norm) and once more the wrench. A
 * first step that would leave the box (the working set is then not the optimum's: the
 * level's last, rounding-sized move ended a thruster just inside a bound its answer is on)
 * is the active-set step instead: to the first bound crossed, that thruster fixed there,
 * and the smaller face refined. Then lean_recheck: a bound kept with a real multiplier of
 * the wrong sign is released and the face with it free refined the same way (the active-set
 * step the level's tol_g had not taken). At most four faces */
static MSV_NOINLINE void lean_refine(const lean_prob *prob, msv_real *T, unsigned *lo_set,
                                     unsigned *hi_set, lean_work *work)
{
    unsigned U = 0u, m, k, j, rel = 0u, next = 1u, dropped;
    for (m = prob->r.healthy & ~(*lo_set | *hi_set); m != 0u; m &= m - 1u) {
        const unsigned i = LOW_BIT(m);
        if (T[i] > prob->lo[i] && T[i] < prob->hi[i]) {
            U |= 1u << i;
        }
    }
    /* (a face whose answer leaves the box takes the active-set step: T to the first bound
     * the step crosses, that thruster fixed there, and the smaller face refined; a release
     * whose step that thruster blocks at once ends it) */
    for (k = 0; k < 4u && next != 0u; ++k) {
        const unsigned nrm = rel & RECHECK_NORM;
        rel &= ~RECHECK_NORM;
        U |= rel;
        *lo_set &= ~rel;
        *hi_set &= ~rel;
        if (nrm != 0u) {
            /* the release of a least-norm multiplier: the wrench kept, the norm refined (a
             * wrench refinement that would leave the box is not taken) */
            refine_norm(prob, T, U, work);
            (void)refine_cols(prob, T, U, work);
            rel = (k < 3u) ? lean_recheck_all(prob, T, U, *lo_set, *hi_set, work) : 0u;
            next = rel;
            continue;
        }
        dropped = (U != 0u) ? refine_cols(prob, T, U, work) : 0u;
        if ((dropped & REFINE_OUT) != 0u) {
            m = refine_block(prob, T, U, dropped, work);
            j = (T[LOW_BIT(m)] == prob->hi[LOW_BIT(m)]) ? (unsigned)1 : (unsigned)0;
            *hi_set |= j ? m : 0u;
            *lo_set |= j ? 0u : m;
            U &= ~m;
            next = (m != rel) ? (unsigned)1 : (unsigned)0;
            rel = 0u;
            continue;
        }
        /* further refinements of the face: each one's error is about kappa EPS of the last
         * one's (kappa the Gram's condition number, up to 1e6 on these faces in float) */
        j = 0u;
        while (j < 2u && U != 0u) {
            m = refine_cols(prob, T, U, work);
            dropped = ((m & REFINE_OUT) != 0u) ? dropped : m;
            j = ((m & REFINE_OUT) != 0u) ? 2u : (j + 1u); /* (a step out of the box ends them) */
        }
        if (dropped != 0u) {
            refine_norm(prob, T, U, work);
            (void)refine_cols(prob, T, U, work);
        }
        rel = (k < 3u) ? lean_recheck_all(prob, T, U, *lo_set, *hi_set, work) : 0u;
        next = rel;
    }
    work->have = 0;
    work->have_v = 0;
}

/*
 * The one-level solve (no priorities), from the clipped pseudo-inverse T with its working
 * set, or from the warm start when that is not worse.
 *
 * Its guarantee: the first level never ends above its start. The level's steps lower the
 * objective, but one at the edge of working precision (an ill-conditioned free set, a
 * vehicle of extreme scales) may raise it and leave a later step to make up for it, which
 * a budget may stop first or which may not come at all. So alloc_finish checks the end
 * against the start's objective, which lean_solve leaves in box->e_start, plus the rounding
 * of the end's wrench, and replaces an end above it by the clipped start (clipped_start).
 */
static MSV_NOINLINE void lean_solve(const msv_alloc *a, const msv_real tau[6], alloc_box *box,
                                    const lean_start *start, msv_alloc_res *out)
{
    const msv_real *const lo = box->lo, *const hi = box->hi;
    msv_real *const T = out->thrust;
    unsigned *const lo_set = &box->lo_set, *const hi_set = &box->hi_set, *const sat = &box->sat;
    const msv_real scale = box->scale;
    lean_prob prob;
    lean_work work; /* the work buffer of both levels and the KKT test (lean_work) */
    /* the hand-over: in, lean_level's first residual, from the warm start's choice; out,
     * lean_err of its end (e, wabs), when its last iteration had them */
    msv_real *const hand = work.u.l.hand;
    unsigned its = 0u, budget = (start->budget != 0u) ? start->budget : 0xFFFFu;
    int lv;
    work.have = 0;
    work.e0 = MSV_R(0); /* (lean_level sets it at its first iteration: lim >= 1) */
    work.mode = (start->budget != 0u) ? LEAN_BUDGET : 0u;
    prob.r.a = a;
    prob.c = a->weight_c;
    prob.r.c = prob.c;
    prob.r.n = a->n;
    prob.r.healthy = all_mask(a->n) & ~a->fault_mask;
    prob.lo = lo;
    prob.hi = hi;
    prob.tau = tau;
    solve_tolerances(a, tau, scale, &prob.t);
    prob.lim = (a->max_iter < budget) ? a->max_iter : budget;
    if (start->t_start != NULL) {
        work.mode |= lean_warm_pick(&prob, start, T, lo_set, hi_set, hand) ? LEAN_R0 : 0u;
    }
    lv = lean_level(&prob, T, lo_set, hi_set, &its, sat, &work);
    if ((lv & LEAN_CAPPED) != 0) {
        out->capped = (unsigned char)1;
    }
    out->iterations += its;
    budget -= its;
    if ((lv & LEAN_UNIQUE) != 0) {
        /* the least-norm level: optimal at once, one iteration when the budget has one */
        out->iterations += (budget != 0u) ? 1u : 0u;
    } else if (budget == 0u) {
        out->capped = (unsigned char)1; /* the least-norm level is left to the next sample */
    } else {
        lean_nstate ns;
        int k;
        prob.lim = (a->max_iter < budget) ? a->max_iter : budget;
        ns.it = 0u;
        ns.no_release = 0u;
        ns.released = 0u;
        if ((lv & LEAN_END_ERR) != 0) {
            ns.e0 = hand[0]; /* lean_err of this T, from lean_level's last iteration */
            ns.w0 = hand[1];
        } else {
            ns.e0 = lean_err(&prob, T, &ns.w0);
        }
        do {
            k = lean_norm(&prob, T, lo_set, hi_set, &ns, &work);
            if (k == LEAN_KKT) {
                /* work.u.n.G: kkt_residual's scratch (the factor is formed again) */
                (void)kkt_residual(&prob.r, ALL_AXES, *lo_set, *hi_set, prob.t.tol_n,
                                   work.u.n.z, work.u.n.dlt, work.u.n.G);
                work.have = 0;
                work.have_v = 0;
                k = lean_norm_descent(&prob, T, lo_set, hi_set, &ns, &work);
            }
        } while (k == LEAN_MORE);
        if (k == LEAN_CAPPED) {
            out->capped = (unsigned char)1;
        }
        out->iterations += ns.it;
    }
    if (out->capped == 0u && !(work.mode & LEAN_BUDGET)) {
        lean_refine(&prob, T, lo_set, hi_set, &work);
    }
    box->e_start = work.e0; /* (alloc_finish's exit guard) */
}
