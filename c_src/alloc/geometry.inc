/*
 * msvctl allocator -- geometry, init and faults (included by c_src/alloc.c): the
 * effectiveness matrix B from the vehicle, the (lexicographic) weighted pseudo-inverse of
 * the healthy thrusters, the rank and lost wrench directions of a fault set, the
 * configuration checks of init, and the tolerances that depend on the fault set only.
 */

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
    for (j = 0; j < 3u; ++j) {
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
    for (j = 0; j < 6u; ++j) {
        for (i = 0; i < (unsigned)MSV_MAX_THRUSTERS; ++i) {
            B[j][i] = MSV_R(0);
        }
    }
    for (i = 0; i < veh->n_thrusters; ++i) {
        msv_real col[6];
        const msv_status st = thruster_column(veh, i, col);
        if (st != MSV_OK) {
            return st;
        }
        for (j = 0; j < 6u; ++j) {
            B[j][i] = col[j];
        }
    }
    return MSV_OK;
}

/*
 * Weighted minimum-norm pseudo-inverse of S B over the thrusters in `use`, times S:
 * pinv = W^-1 B' S A^+ S, A = S B W^-1 B' S (B_W^+ itself for S = I). Returns the rank.
 *
 * The rank is decided on the equilibrated Gram E = D A D (D = diag(A)^-1/2: a unit
 * diagonal, the same for every S, since the S_j cancel), not on A: a spread of the wrench
 * weights is not a loss of rank (S from 0.125 to 9 spreads A's eigenvalues by 1e5, beyond
 * float's MSV_RANK_RTOL, and the pitch column was dropped: a pseudo-inverse that met 2 of
 * 300 N m, tests/test_allocation.py). E's directions u_k below MSV_RANK_RTOL of its largest
 * eigenvalue are dropped (E_r^+ without them). At full rank A^-1 = D E^-1 D. With lost
 * directions G = D E_r^+ D is a generalised inverse of A (A G A = A) whose least squares
 * are weighted by D; A's null space is spanned by the D u_k, Q orthonormal over it, and
 * with the wrench first projected onto A's range, A^+ is replaced by G (I - Q Q'): for
 * M = S B W^-1/2, M' G (I - Q Q') y is the least-norm solution of M x = (I - Q Q') y, that
 * is M^+ y, the S-weighted least squares (the D weighting acts on a consistent system only).
 */
static unsigned pinv_subset(const msv_real *B, const msv_real *sc, const msv_real *weight,
                            unsigned n, unsigned use, msv_real pinv[MSV_MAX_THRUSTERS][6])
{
    msv_real A[6][6], V[6][6], w[6], d[6];
    msv_real wmax = MSV_R(0);
    unsigned i, j, k, m, rank = 0, drop = 0u;
    for (i = 0; i < 6u; ++i) {
        for (j = 0; j < 6u; ++j) {
            msv_real s = MSV_R(0);
            for (k = 0; k < n; ++k) {
                if ((use & (1u << k)) != 0u) {
                    s += (sc[i] * B[NM * i + k]) *
                         (sc[j] * B[NM * j + k]) / weight[k];
                }
            }
            A[i][j] = s;
        }
    }
    for (i = 0; i < 6u; ++i) { /* (an axis no thruster in use reaches keeps D_ii = 1) */
        d[i] = (A[i][i] > MSV_R(0)) ? MSV_R(1) / MSV_SQRT(A[i][i]) : MSV_R(1);
    }
    for (i = 0; i < 6u; ++i) {
        for (j = 0; j < 6u; ++j) {
            A[i][j] *= d[i] * d[j];
        }
    }
    msv_sym6_eig(A, w, V);
    for (k = 0; k < 6u; ++k) {
        wmax = (w[k] > wmax) ? w[k] : wmax;
    }
    /* a dropped u_k's column of V becomes Q's q_k: D u_k orthonormalised against the earlier
     * dropped ones (its w_k is 0, so G does not read it) */
    for (k = 0; k < 6u; ++k) {
        msv_real nrm = MSV_R(0);
        if (wmax > MSV_R(0) && w[k] > MSV_RANK_RTOL * wmax) {
            ++rank;
            w[k] = MSV_R(1) / w[k];
            continue;
        }
        w[k] = MSV_R(0);
        for (i = 0; i < 6u; ++i) {
            V[i][k] *= d[i];
        }
        for (m = drop; m != 0u; m &= m - 1u) {
            const unsigned q = LOW_BIT(m);
            msv_real p = MSV_R(0);
            for (i = 0; i < 6u; ++i) {
                p += V[i][q] * V[i][k];
            }
            for (i = 0; i < 6u; ++i) {
                V[i][k] -= p * V[i][q];
            }
        }
        for (i = 0; i < 6u; ++i) {
            nrm += V[i][k] * V[i][k];
        }
        nrm = (nrm > MSV_R(0)) ? MSV_R(1) / MSV_SQRT(nrm) : MSV_R(0); /* (> 0: the D u_k are
                                                                         * independent) */
        for (i = 0; i < 6u; ++i) {
            V[i][k] *= nrm;
        }
        drop |= 1u << k;
    }
    /* A = D V w V' D (G), then G (I - Q Q') */
    for (i = 0; i < 6u; ++i) {
        for (j = 0; j < 6u; ++j) {
            msv_real s = MSV_R(0);
            for (k = 0; k < 6u; ++k) {
                s += V[i][k] * w[k] * V[j][k];
            }
            A[i][j] = s * d[i] * d[j];
        }
    }
    for (m = drop; m != 0u; m &= m - 1u) {
        const unsigned q = LOW_BIT(m);
        for (i = 0; i < 6u; ++i) {
            msv_real g = MSV_R(0);
            for (j = 0; j < 6u; ++j) {
                g += A[i][j] * V[j][q];
            }
            for (j = 0; j < 6u; ++j) {
                A[i][j] -= g * V[j][q];
            }
        }
    }
    for (k = 0; k < NM; ++k) {
        for (j = 0; j < 6u; ++j) {
            msv_real s = MSV_R(0);
            if (k < n && (use & (1u << k))) {
                for (i = 0; i < 6u; ++i) {
                    s += (sc[i] * B[NM * i + k]) * A[i][j];
                }
                s /= weight[k];
            }
            pinv[k][j] = s * sc[j];
        }
    }
    return rank;
}

/*
 * The unconstrained lexicographic least-norm allocation H (T = H tau) over the healthy
 * thrusters: level by level, d += M^+ (S_l tau - Sb_l d), M = Sb_l N, N the projector onto
 * the freedom the earlier levels leave (level_step, one column of H per axis of tau).
 * With one level this is pinv_subset (B_W^+ itself for S = I).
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
    msv_real scratch[12], res[6], c[NM];
    unsigned i, j, k, l;
    (void)memset(&p, 0, sizeof p);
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
                if ((lm & (1u << j)) != 0u) {
                    for (i = 0; i < p.n; ++i) {
                        s += sb_at(&p, j, i) * H[i][k];
                    }
                    s -= (j == k) ? a->wrench_weight[j] : MSV_R(0);
                }
                res[j] = s;
            }
            level_step(&p, healthy, rmask, lm, res, scratch, &H[0][k], 6u, 1);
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
    for (j = 0; j < 6u; ++j) {
        wmax = (w[j] > wmax) ? w[j] : wmax;
    }
    if (dirs != NULL) {
        msv_zero(&dirs[0][0], 36);
    }
    for (j = 0; j < 6u; ++j) {
        if (wmax > MSV_R(0) && w[j] > MSV_RANK_RTOL * wmax) {
            ++rank;
            continue;
        }
        for (i = 0; i < 6u; ++i) {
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
    for (j = 0; j < 6u; ++j) {
        for (k = j; k < 6u; ++k) {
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
        if ((healthy & (1u << i)) != 0u) {
            msv_real b[6];
            for (j = 0; j < 6u; ++j) {
                b[j] = B[NM * j + i];
            }
            gram_add(A, b, weight[i]);
        }
    }
    return gram_rank(A, dirs, axes);
}

/* the offset of row j of a packed upper triangle (U00 .. U05 U11 .. U55) */
#define WF_ROW(j) ((j) * (13u - (j)) / 2u)

/* y = U^-1 y in place (back substitution, U packed, written out: each row's terms in
 * column order): a full S's wrench U B T back to B T */
static void wrench_back(const msv_real *U, msv_real y[6])
{
    const msv_real y5 = y[5] / U[20];
    const msv_real y4 = (y[4] - U[19] * y5) / U[18];
    const msv_real y3 = (y[3] - U[16] * y4 - U[17] * y5) / U[15];
    const msv_real y2 = (y[2] - U[12] * y3 - U[13] * y4 - U[14] * y5) / U[11];
    const msv_real y1 = (y[1] - U[7] * y2 - U[8] * y3 - U[9] * y4 - U[10] * y5) / U[6];
    const msv_real y0 = (y[0] - U[1] * y1 - U[2] * y2 - U[3] * y3 - U[4] * y4 - U[5] * y5) /
                        U[0];
    y[0] = y0;
    y[1] = y1;
    y[2] = y2;
    y[3] = y3;
    y[4] = y4;
    y[5] = y5;
}

/* the rank and lost directions of a fault set in wrench units (lost_directions' outputs):
 * with a full S, B holds U B, whose left null vectors v are B's after U' v, orthonormalised
 * again (Gram-Schmidt; U is regular, so the span is kept) */
static unsigned lost_real(const msv_alloc *a, unsigned healthy, msv_real dirs[6][6],
                          unsigned *axes)
{
    msv_real V[6][6];
    const msv_real *U = a->wrench_factor;
    unsigned c, i, j, k, mask = 0u, rank;
    if (!a->wrench_full) {
        return lost_directions(&a->B[0][0], a->weight, a->n, healthy, dirs, axes);
    }
    rank = lost_directions(&a->B[0][0], a->weight, a->n, healthy, V, NULL);
    for (c = 0; c < 6u - rank; ++c) {
        msv_real u[6], nrm = MSV_R(0);
        for (k = 0; k < 6u; ++k) {
            msv_real t = MSV_R(0);
            for (j = 0; j <= k; ++j) {
                t += U[WF_ROW(j) + (k - j)] * V[c][j];
            }
            u[k] = t;
        }
        for (i = 0; i < c; ++i) {
            msv_real d = MSV_R(0);
            for (k = 0; k < 6u; ++k) {
                d += V[i][k] * u[k];
            }
            for (k = 0; k < 6u; ++k) {
                u[k] -= d * V[i][k];
            }
        }
        for (k = 0; k < 6u; ++k) {
            nrm += u[k] * u[k];
        }
        nrm = MSV_SQRT(nrm);
        for (k = 0; k < 6u; ++k) {
            V[c][k] = u[k] / nrm;
            /* as gram_rank: an axis whose share is above rounding enters the direction */
            mask |= (MSV_FABS(V[c][k]) > MSV_R(1e3) * MSV_EPS) ? (1u << k) : 0u;
        }
    }
    if (dirs != NULL) {
        msv_zero(&dirs[0][0], 36);
        for (c = 0; c < 6u - rank; ++c) {
            for (k = 0; k < 6u; ++k) {
                dirs[c][k] = V[c][k];
            }
        }
    }
    if (axes != NULL) {
        *axes = mask;
    }
    return rank;
}

msv_status msv_alloc_config_default(msv_alloc_config *cfg)
{
    unsigned i;
    if (cfg == NULL) {
        return MSV_E_NULL;
    }
    (void)memset(cfg, 0, sizeof *cfg);
    for (i = 0; i < NM; ++i) {
        cfg->weight[i] = MSV_R(1);
        cfg->rate_limit[i] = MSV_R(0);
    }
    for (i = 0; i < 6u; ++i) {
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

/*
 * A full wrench weighting (cfg->wrench_matrix set, not all zero): its checks in *st
 * (finite, symmetric, positive definite, wrench_weight all 1, no priorities). Returns 1
 * for a full S, 0 for none. In its own frame (init's deepest path is the pseudo-inverse's).
 */
static MSV_NOINLINE int wrench_full_check(const msv_alloc_config *cfg, msv_status *st)
{
    const msv_real *S = cfg->wrench_matrix;
    msv_real L[6][6];
    unsigned i, j;
    int any = 0;
    *st = MSV_OK;
    for (i = 0; i < 36u && S != NULL; ++i) {
        any |= (S[i] == MSV_R(0)) ? 0 : 1;
    }
    if (!any) {
        return 0;
    }
    if (!msv_all_finite(S, 36)) {
        *st = MSV_E_NONFINITE;
        return 1;
    }
    for (i = 0; i < 6u; ++i) {
        if (!(cfg->wrench_weight[i] == MSV_R(1)) || cfg->priority[i] != cfg->priority[0]) {
            *st = MSV_E_PARAM; /* priorities are per axis; a full S mixes the axes */
            return 1;
        }
        for (j = i + 1u; j < 6u; ++j) {
            if (!(S[6u * i + j] == S[6u * j + i])) {
                *st = MSV_E_PARAM;
                return 1;
            }
        }
    }
    /* positive definite: a pivot above the rounding of the largest diagonal */
    if (msv_chol6(S, L) != 0) {
        *st = MSV_E_PARAM;
    }
    return 1;
}

/*
 * U (packed upper triangle, positive diagonal) with U' U = S' S = S S: the R of S = Q R,
 * by modified Gram-Schmidt on the columns of S (regular: wrench_full_check), so that
 * ||U r|| = ||S r|| for every wrench r. S S is never formed (its condition is S's squared).
 */
static MSV_NOINLINE void wrench_factor(const msv_real *S, msv_real *U)
{
    msv_real V[6][6]; /* V[k]: column k of S, made orthogonal to the earlier q_j */
    unsigned i, j, k;
    for (k = 0; k < 6u; ++k) {
        for (i = 0; i < 6u; ++i) {
            V[k][i] = S[6u * i + k];
        }
    }
    for (j = 0; j < 6u; ++j) {
        msv_real nrm = MSV_R(0);
        for (i = 0; i < 6u; ++i) {
            nrm += V[j][i] * V[j][i];
        }
        nrm = MSV_SQRT(nrm);
        U[WF_ROW(j)] = nrm;
        for (i = 0; i < 6u; ++i) {
            V[j][i] /= nrm;
        }
        for (k = j + 1u; k < 6u; ++k) {
            msv_real r = MSV_R(0);
            for (i = 0; i < 6u; ++i) {
                r += V[j][i] * V[k][i];
            }
            U[WF_ROW(j) + (k - j)] = r;
            for (i = 0; i < 6u; ++i) {
                V[k][i] -= r * V[j][i];
            }
        }
    }
}


/* msv_alloc.short_scale: per axis the bound of the sums (B T)_j is formed from, per unit of
 * the largest thrust, r_j = sum_i |B_ji|; with a full S (B holding U B) the wrench is
 * U^-1 (U B T), whose rounding |U^-1| r bounds, and z = <U>^-1 r (<U> U's comparison
 * matrix, |U_jj| on the diagonal and -|U_jk| above it: a triangular M-matrix, whose inverse
 * dominates |U^-1| entry by entry) bounds that at the cost of one back substitution */
static void short_scales(msv_alloc *a)
{
    const msv_real *const U = a->wrench_factor;
    unsigned i, j = 6u, k;
    while (j-- > 0u) {
        msv_real t = MSV_R(0);
        for (i = 0; i < a->n; ++i) {
            t += MSV_FABS(a->B[j][i]);
        }
        if (a->wrench_full != 0u) {
            for (k = j + 1u; k < 6u; ++k) {
                t += MSV_FABS(U[WF_ROW(j) + (k - j)]) * a->short_scale[k];
            }
            t /= MSV_FABS(U[WF_ROW(j)]);
        }
        a->short_scale[j] = t;
    }
}

static msv_status alloc_init_cfg(msv_alloc *a, const msv_vehicle *veh,
                                 const msv_alloc_config *cfg)
{
    const unsigned method = (cfg != NULL) ? cfg->method : (unsigned)MSV_ALLOC_OPTIMAL;
    const unsigned max_iter = (cfg != NULL) ? cfg->max_iter : 0u;
    msv_real weight[NM];
    unsigned char masks[6];
    msv_status st;
    unsigned i, l, n, n_levels = 0u;
    int use_rate = 0, full;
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
    for (i = 0; i < 6u; ++i) {
        if (!(cfg_wrench(cfg, i) > MSV_R(0)) || cfg_priority(cfg, i) > 5u ||
            method > (unsigned)MSV_ALLOC_SCALE || max_iter > (unsigned)MSV_ALLOC_LEVEL_ITER) {
            return MSV_E_PARAM;
        }
    }
    for (i = 0; i < NM; ++i) {
        weight[i] = (i < n) ? cfg_weight(cfg, i) : MSV_R(1);
        if (i < n) {
            if (!(weight[i] >= MSV_R(MSV_ALLOC_WEIGHT_MIN)) ||
                !(weight[i] <= MSV_R(MSV_ALLOC_WEIGHT_MAX)) || cfg_rate(cfg, i) < MSV_R(0) ||
                cfg_rate(cfg, i) > MSV_R(MSV_ALLOC_RATE_MAX)) {
                return MSV_E_PARAM;
            }
            use_rate |= (cfg_rate(cfg, i) > MSV_R(0)) ? 1 : 0;
            if (veh->use_limits != 0) {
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
    full = (cfg != NULL) ? wrench_full_check(cfg, &st) : 0;
    if (st != MSV_OK) {
        return st;
    }
    /* the distinct priorities in ascending order, each with its axes */
    for (l = 0; l < 6u; ++l) {
        unsigned m = 0u;
        for (i = 0; i < 6u; ++i) {
            if (cfg_priority(cfg, i) == l) {
                m |= 1u << i;
            }
        }
        if (m != 0u) {
            masks[n_levels++] = (unsigned char)m;
        }
    }
    /* valid: written in place */
    (void)memset(a, 0, sizeof *a); /* padding too: copies of the object compare bytewise */
    (void)msv_thruster_matrix(veh, a->B);
    a->n = (unsigned char)n;
    a->use_limits = veh->use_limits ? 1u : 0u;
    a->use_rate = use_rate ? 1u : 0u;
    a->method = (unsigned char)method;
    a->max_iter = (unsigned char)((max_iter == 0u) ? (unsigned)MSV_ALLOC_LEVEL_ITER : max_iter);
    for (i = 0; i < 6u; ++i) {
        a->wrench_weight[i] = cfg_wrench(cfg, i);
        a->priority[i] = (unsigned char)cfg_priority(cfg, i);
        a->level_mask[i] = (i < n_levels) ? masks[i] : 0u;
    }
    a->n_levels = (unsigned char)n_levels;
    for (i = 0; i < NM; ++i) {
        a->weight[i] = weight[i];
        a->weight_c[i] = MSV_R(1) / MSV_SQRT(weight[i]); /* (solve_tolerances' c, once) */
        a->rate_limit[i] = (i < n) ? cfg_rate(cfg, i) : MSV_R(0);
        a->t_min[i] = (i < n) ? veh->thrust_min[i] : MSV_R(0);
        a->t_max[i] = (i < n) ? veh->thrust_max[i] : MSV_R(0);
    }
    if (full != 0) {
        /* B holds U B (column by column), the solves run on U tau with S = 1 */
        const msv_real *U = a->wrench_factor;
        wrench_factor(cfg->wrench_matrix, a->wrench_factor);
        for (i = 0; i < n; ++i) {
            unsigned j, k;
            for (j = 0; j < 6u; ++j) {
                msv_real t = MSV_R(0);
                for (k = j; k < 6u; ++k) {
                    t += U[WF_ROW(j) + (k - j)] * a->B[k][i];
                }
                a->B[j][i] = t;
            }
        }
        a->wrench_full = 1u;
    }
    short_scales(a);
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
    a->rank = (unsigned char)lost_real(a, healthy, NULL, &axes);
    a->lost_axis_mask = (unsigned char)axes;
    fault_tols(a, healthy);
    lex_pinv(a, healthy, a->pinv);
    if (lost_dof != NULL) {
        *lost_dof = 6u - a->rank;
    }
    /* every thruster failed: the mask is applied (those thrusters are gone; rank 0, all 6
     * DOF lost) and the call says no wrench can be commanded (alloc.h) */
    return healthy == 0u ? MSV_E_NO_THRUST : MSV_OK;
}

msv_status msv_alloc_lost_dirs(const msv_alloc *a, msv_real dirs[6][6], unsigned *count)
{
    if (a == NULL || dirs == NULL || count == NULL) {
        return MSV_E_NULL;
    }
    if (a->n == 0u) { /* not initialised */
        return MSV_E_NOT_INIT;
    }
    *count = 6u - lost_real(a, all_mask(a->n) & ~a->fault_mask, dirs, NULL);
    return MSV_OK;
}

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
        if ((healthy & (1u << i)) != 0u) {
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
    a->tol_sqw = sqwmax;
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
