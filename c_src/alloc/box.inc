/*
 * msvctl allocator -- the box, entry and exit of every call (included by c_src/alloc.c):
 * the pseudo-inverse thrust, the box of limits and rate window, the clipped start, the
 * tolerances of a solve, the exit guard and B T of the result, the checks of the entry
 * points and the public entry points.
 */

/* T = pinv tau (tau held in registers: the fast path's product, each T_i summed over the
 * axes in order) */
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
    if (a->use_limits != 0u) {
        l = a->t_min[i];
        h = a->t_max[i];
        b = 1;
    }
    if (t_prev != NULL && a->rate_limit[i] > MSV_R(0)) {
        const msv_real r = a->rate_limit[i] * dt;
        msv_real rl = t_prev[i] - r, rh = t_prev[i] + r;
        if (b != 0) {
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

/* the tolerances of one solve (c = W^-1/2 is a->weight_c, formed at init; a->tol_x,
 * a->tol_cmax and a->tol_sqw are the fault set's) */
static void solve_tolerances(const msv_alloc *a, const msv_real tau[6], msv_real scale,
                             solve_tols *t)
{
    const msv_real cmax = a->tol_cmax, sqwmax = a->tol_sqw;
    msv_real smax = MSV_R(0);
    unsigned j;
    for (j = 0; j < 6u; ++j) {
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

/* the start of every solve, formed again where a guard needs it (not kept over the solve):
 * the pseudo-inverse thrust clipped to the box, failed thrusters at 0, and its working set
 * (*lo0, *hi0: the bounds the pseudo-inverse thrust is beyond, as alloc_start finds them) */
static MSV_NOINLINE void clipped_start(const msv_alloc *a, const msv_real tau[6],
                                       const alloc_box *box, msv_real *T, unsigned *lo0,
                                       unsigned *hi0)
{
    const unsigned healthy = all_mask(a->n) & ~a->fault_mask;
    unsigned i, l0 = 0u, h0 = 0u;
    apply_pinv(&a->pinv[0][0], a->n, tau, T);
    for (i = 0; i < a->n; ++i) {
        const unsigned bit = 1u << i;
        const msv_real t = T[i], l = box->lo[i], h = box->hi[i];
        if (!(healthy & bit)) {
            T[i] = MSV_R(0);
        } else if (t > h) {
            T[i] = h;
            h0 |= bit;
        } else if (t < l) {
            T[i] = l;
            l0 |= bit;
        } else {
            /* nothing: inside its box, T_i stays */
        }
    }
    *lo0 = l0;
    *hi0 = h0;
}

/*
 * The start of every call, in a frame of its own (gone while the solve runs): the
 * pseudo-inverse thrust T, the box (box->lo, box->hi) and the bounds T violates
 * (box->lo_set, box->hi_set); when there are any, T clipped to them (the first working set,
 * and the answer of MSV_ALLOC_CLIP) and the thrust scale of the tolerances (box->scale).
 * Returns the thrusters with a finite box.
 */
static MSV_NOINLINE unsigned alloc_start(const msv_alloc *a, const msv_real tau[6],
                                         const msv_real *t_prev, msv_real dt, alloc_box *box,
                                         msv_real *T)
{
    msv_real *const lo = &box->lo[0], *const hi = &box->hi[0];
    msv_real scale = MSV_R(0);
    const unsigned healthy = all_mask(a->n) & ~a->fault_mask;
    unsigned i, lo_set = 0u, hi_set = 0u, bounded = 0u;
    apply_pinv(&a->pinv[0][0], a->n, tau, T);
    if (t_prev == NULL && a->use_limits) {
        /* the common case: the thrust limits are the box */
        for (i = 0; i < a->n; ++i) {
            const unsigned bit = 1u << i;
            if ((healthy & bit) != 0u) {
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
        if ((healthy & (1u << i)) != 0u) {
            thruster_box(a, i, t_prev, dt, &b, &lo[i], &hi[i]);
            if (b != 0) {
                bounded |= 1u << i;
                if (T[i] > hi[i]) {
                    hi_set |= 1u << i;
                } else if (T[i] < lo[i]) {
                    lo_set |= 1u << i;
                } else {
                    /* nothing: inside its box */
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
                if ((bounded & bit) != 0u) {
                    scale = (MSV_FABS(lo[i]) > scale) ? MSV_FABS(lo[i]) : scale;
                    scale = (MSV_FABS(hi[i]) > scale) ? MSV_FABS(hi[i]) : scale;
                } else if ((healthy & bit) != 0u) {
                    scale = (MSV_FABS(T[i]) > scale) ? MSV_FABS(T[i]) : scale;
                } else {
                    /* nothing: a failed thruster does not enter the scale */
                }
            }
        }
    }
    box->scale = scale;
    box->lo_set = lo_set;
    box->hi_set = hi_set;
    box->sat = 0u;
    return bounded;
}

/* the rounding of the wrench of T, per axis (as lean_lost's: 256 EPS max_j sum_i
 * |S_j B_ji T_i|), for the exit guard; its terms formed only when the guard has a case */
static MSV_NOINLINE msv_real wrench_rounding(const msv_alloc *a, const msv_real *T)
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

/* the axes that fell short (alloc.h, MSV_ALLOC_SHORT_ULPS): |ach_j - tau_j| beyond the
 * rounding of that axis, MSV_ALLOC_SHORT_ULPS EPS (|tau_j| + max_i |T_i| short_scale_j).
 * With an axis short and *sat empty (a solve whose fixed bounds' multipliers all ended inside
 * its tolerance tol_g, or that its budget stopped before they were known), *sat becomes the
 * healthy thrusters on a thrust limit: sat_mask is not 0 while the wrench falls short
 * within limits (without limits an axis falls short only in a lost direction, no bound) */
static unsigned limited_axes(const msv_alloc *a, const msv_real tau[6], const msv_real ach[6],
                             const msv_real *T, unsigned *sat)
{
    msv_real tmax = MSV_R(0);
    unsigned i, j, lim = 0u;
    for (i = 0; i < a->n; ++i) {
        tmax = (MSV_FABS(T[i]) > tmax) ? MSV_FABS(T[i]) : tmax;
    }
    for (j = 0; j < 6u; ++j) {
        if (MSV_FABS(ach[j] - tau[j]) > MSV_R(MSV_ALLOC_SHORT_ULPS) * MSV_EPS *
                                            (MSV_FABS(tau[j]) + tmax * a->short_scale[j])) {
            lim |= 1u << j;
        }
    }
    for (i = 0; i < a->n && lim != 0u && *sat == 0u && a->use_limits != 0u; ++i) {
        j = ((a->fault_mask & (1u << i)) == 0u &&
             (T[i] <= a->t_min[i] || T[i] >= a->t_max[i])) ? (1u << i) : 0u;
        *sat |= j;
    }
    return lim;
}

/*
 * The end of every call, in a frame of its own: B T with the finiteness of T, the exit
 * guard of a lean solve (e_start >= 0: its first level's objective against its
 * limit; above it, the clipped start is the answer) and the limited axes.
 */
static MSV_NOINLINE msv_status alloc_finish(const msv_alloc *a, const msv_real tau[6],
                                            const alloc_box *box, lean_start *start,
                                            msv_alloc_res *out)
{
    msv_real *const T = out->thrust;
    const msv_real e0 = box->e_start;
    msv_real fin = MSV_R(0), y[6]; /* B T, stored last: with a full S, tau is the
                                    * caller's tau_achieved (msv_alloc_call) */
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
            MSV_BT_ADD(B, i, t);
        }
        if (!(fin == MSV_R(0))) {
            msv_zero(out->thrust, MSV_MAX_THRUSTERS);
            msv_zero(out->tau_achieved, 6);
            out->sat_mask = 0u;
            return MSV_E_NONFINITE;
        }
        y[0] = s0;
        y[1] = s1;
        y[2] = s2;
        y[3] = s3;
        y[4] = s4;
        y[5] = s5;
        fin = (s0 - s0) + (s1 - s1) + (s2 - s2) + (s3 - s3) + (s4 - s4) + (s5 - s5);
        if (e0 >= MSV_R(0) && fin == MSV_R(0)) {
            /* a lean solve: its first level's objective against its limit */
            const msv_real *S = a->wrench_weight;
            msv_real e = MSV_R(0);
            for (j = 0; j < 6u; ++j) {
                const msv_real d = S[j] * y[j] - S[j] * tau[j];
                e += d * d;
            }
            /* above the start beyond its relative rounding, then beyond the rounding of the
             * end's wrench (wrench_rounding: the wrench's own terms, not a bound of the box,
             * which may be far beyond them and would pass a worse end) */
            if (e > e0 + MSV_R(1e3) * MSV_EPS * e0 &&
                e > rounding_limit(e0, wrench_rounding(a, T))) {
                clipped_start(a, tau, box, T, &lo_set, &hi_set);
                out->sat_mask = lo_set | hi_set;
                start->lo_set = lo_set;
                start->hi_set = hi_set;
                msv_matB_vec(B, a->n, T, y);
                fin = MSV_R(0);
                for (j = 0; j < 6u; ++j) {
                    fin += y[j] - y[j];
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
    for (j = 0; j < 6u; ++j) {
        out->tau_achieved[j] = y[j];
    }
    /* the axes that fell short (with a full S, tau is U tau: wrench_unweigh judges the axes
     * in the vehicle's units) */
    if (!a->wrench_full) {
        out->axis_limited = (unsigned char)limited_axes(a, tau, y, T, &out->sat_mask);
    }
    return MSV_OK;
}

/*
 * MSV_ALLOC_SCALE (direction-preserving, as ArduSub's and PX4's desaturation): the
 * pseudo-inverse thrust P of tau scaled by the largest s in [0, 1] with s P in the box of
 * every bounded thruster (each thruster's feasible s is an interval: [lo / P_i, hi / P_i]
 * for P_i > 0, [hi / P_i, lo / P_i] for P_i < 0, everything or nothing for P_i = 0). The
 * thrusters whose bound sets s are put on it (sat_mask); when no s fits (a rate window
 * that excludes 0), T stays the clipped pseudo-inverse of alloc_start.
 */
static MSV_NOINLINE void scale_solve(const msv_alloc *a, const msv_real tau[6],
                                     const alloc_box *box, unsigned bounded, msv_alloc_res *out)
{
    msv_real *const T = out->thrust;
    msv_real P[NM], s_lo = MSV_R(0), s_hi = MSV_R(1);
    unsigned i, sat = 0u;
    apply_pinv(&a->pinv[0][0], a->n, tau, P);
    for (i = 0; i < a->n; ++i) {
        const msv_real t = P[i], l = box->lo[i], h = box->hi[i];
        if (!(bounded & (1u << i))) {
            continue;
        }
        if (t > MSV_R(0)) {
            s_lo = (l / t > s_lo) ? l / t : s_lo;
            s_hi = (h / t < s_hi) ? h / t : s_hi;
        } else if (t < MSV_R(0)) {
            s_lo = (h / t > s_lo) ? h / t : s_lo;
            s_hi = (l / t < s_hi) ? l / t : s_hi;
        } else if (l > MSV_R(0) || h < MSV_R(0)) {
            s_hi = -MSV_R(1);
        } else {
            /* nothing: P_i = 0 inside the box limits no s */
        }
    }
    if (!(s_lo <= s_hi)) {
        return; /* no scale fits: the clipped start stays, with its sat_mask */
    }
    for (i = 0; i < a->n; ++i) {
        const unsigned bit = 1u << i;
        msv_real t = s_hi * P[i];
        if ((bounded & bit) != 0u) {
            const msv_real l = box->lo[i], h = box->hi[i], p = P[i];
            /* the bound that sets s (its own ratio) */
            if ((p > MSV_R(0) && !(h / p > s_hi)) || (p < MSV_R(0) && !(l / p > s_hi))) {
                t = (p > MSV_R(0)) ? h : l;
                sat |= bit;
            }
            /* the box against the rounding of s p */
            t = (t > h) ? h : t;
            t = (t < l) ? l : t;
        }
        T[i] = (a->fault_mask & bit) ? MSV_R(0) : t;
    }
    out->sat_mask = sat;
}

static MSV_INLINE msv_status alloc_core(const msv_alloc *a, const msv_real tau[6],
                                        const msv_real *t_prev, msv_real dt, lean_start *start,
                                        msv_alloc_res *out)
{
    msv_real *T = out->thrust; /* worked on in place (zero on error) */
    alloc_box box;
    const unsigned healthy = all_mask(a->n) & ~a->fault_mask;
    unsigned i, lo_set, hi_set;
    unsigned bounded;
    box.e_start = MSV_R(-1); /* (set by a lean solve) */
    bounded = alloc_start(a, tau, t_prev, dt, &box, T);
    lo_set = box.lo_set;
    hi_set = box.hi_set;
    if ((lo_set | hi_set) != 0u) {
        out->sat_mask = lo_set | hi_set;
        if (a->method == (unsigned)MSV_ALLOC_SCALE) {
            scale_solve(a, tau, &box, bounded, out);
        } else if (a->method != (unsigned)MSV_ALLOC_CLIP) {
            start->bounded = bounded;
            if (a->n_levels <= 1u) {
                lean_solve(a, tau, &box, start, out);
                start->level = (unsigned char)0;
            } else {
                general_solve(a, tau, &box, start, out);
            }
            lo_set = box.lo_set;
            hi_set = box.hi_set;
            out->sat_mask = box.sat & healthy;
            start->lo_set = lo_set & healthy; /* the working set this solve ends with */
            start->hi_set = hi_set & healthy;
            for (i = 0; i < a->n && a->fault_mask != 0u; ++i) {
                if (!(healthy & (1u << i))) {
                    T[i] = MSV_R(0);
                }
            }
        } else {
            /* nothing: MSV_ALLOC_CLIP, the clipped start is the answer */
        }
    }
    return alloc_finish(a, tau, &box, start, out);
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
    out->axis_limited = (unsigned char)0;
    out->iterations = 0u;
    out->capped = (unsigned char)0;
    return st;
}

/* the checks of every entry point (inlined into each: no extra call on the fast path) */
static MSV_INLINE_ENTRY msv_status alloc_entry(const msv_alloc *a, const msv_real tau[6],
                                               const msv_real *t_prev, msv_real dt,
                                               lean_start *start, msv_alloc_res *out)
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
        if (start->t_start != NULL && t_prev != NULL && t_prev != start->t_start) {
            const msv_real *p = start->t_start;
            for (i = 0; i < a->n; ++i) {
                z += (t_prev[i] - t_prev[i]) + (p[i] - p[i]);
            }
        } else if (start->t_start != NULL) {
            /* (the controller passes its last thrust as both) */
            const msv_real *p = start->t_start;
            for (i = 0; i < a->n; ++i) {
                z += p[i] - p[i];
            }
        } else if (t_prev != NULL) {
            for (i = 0; i < a->n; ++i) {
                z += t_prev[i] - t_prev[i];
            }
        } else {
            /* nothing: neither a warm start nor a previous thrust to check */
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
    out->axis_limited = (unsigned char)0;
    out->iterations = 0u;
    out->capped = (unsigned char)0;
    return alloc_core(a, tau, t_prev, dt, start, out);
}

/* a full S: the wrench U tau the solve runs on (U packed row by row, geometry.inc's
 * WF_ROW; written out, each row summed in column order) */
static void wrench_weigh(const msv_real *U, const msv_real tau[6], msv_real tw[6])
{
    const msv_real t0 = tau[0], t1 = tau[1], t2 = tau[2], t3 = tau[3], t4 = tau[4],
                   t5 = tau[5];
    tw[0] = U[0] * t0 + U[1] * t1 + U[2] * t2 + U[3] * t3 + U[4] * t4 + U[5] * t5;
    tw[1] = U[6] * t1 + U[7] * t2 + U[8] * t3 + U[9] * t4 + U[10] * t5;
    tw[2] = U[11] * t2 + U[12] * t3 + U[13] * t4 + U[14] * t5;
    tw[3] = U[15] * t3 + U[16] * t4 + U[17] * t5;
    tw[4] = U[18] * t4 + U[19] * t5;
    tw[5] = U[20] * t5;
}

/* and back: B T = U^-1 (U B T) by back substitution, and the limited axes of the wrench in
 * its own units (msv_alloc.short_scale bounds the rounding U^-1 carries) */
static MSV_NOINLINE msv_status wrench_unweigh(const msv_alloc *a, const msv_real tau[6],
                                              msv_alloc_res *out)
{
    msv_real *const y = out->tau_achieved;
    msv_real fin = MSV_R(0);
    unsigned j;
    wrench_back(a->wrench_factor, y);
    for (j = 0; j < 6u; ++j) {
        fin += y[j] - y[j];
    }
    if (!(fin == MSV_R(0))) {
        (void)entry_fail(out, MSV_E_NONFINITE);
        return MSV_E_NONFINITE;
    }
    out->axis_limited = (unsigned char)limited_axes(a, tau, y, out->thrust, &out->sat_mask);
    return MSV_OK;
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
    lean_start start;
    msv_status st;
    const msv_real *tu = tau; /* the wrench the solve runs on */
    start.bounded = 0u;
    start.t_start = t_start;
    start.lo_set = out->warm.lo_set;
    start.hi_set = out->warm.hi_set;
    start.level = (out->warm.level <= 255u) ? (unsigned char)out->warm.level : (unsigned char)0;
    start.budget = (max_iter <= 0xFFFFu) ? (unsigned short)max_iter : (unsigned short)0xFFFFu;
    if (a->wrench_full != 0u) {
        /* U tau, held in out->tau_achieved (written only at the end, by alloc_finish, after
         * its last read of the wrench): no buffer on the step's deepest path */
        wrench_weigh(a->wrench_factor, tau, out->tau_achieved);
        tu = out->tau_achieved;
    }
    st = alloc_entry(a, tu, t_prev, dt, &start, out);
    if (st == MSV_OK && a->wrench_full) {
        st = wrench_unweigh(a, tau, out);
    }
    if (st == MSV_OK) {
        /* the set this call ends with (none: the pseudo-inverse fitted, or a method that
         * does not solve) */
        out->warm.lo_set = (start.bounded != 0u) ? start.lo_set : 0u;
        out->warm.hi_set = (start.bounded != 0u) ? start.hi_set : 0u;
        out->warm.level = (start.bounded != 0u) ? start.level : 0u;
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
    r.warm.level = (warm != NULL) ? warm->level : 0u;
    r.sat_mask = 0u; /* (msv_alloc_call sets these four; r is passed whole) */
    r.axis_limited = (unsigned char)0;
    r.iterations = 0u;
    r.capped = (unsigned char)0;
    if (a->n != 0u && a->fault_mask == all_mask(a->n)) {
        /* no healthy thruster (msv_alloc_set_faults): refused, every result zero (the
         * controller's step refuses it in step_law: msv_alloc_call's frame, on the step's
         * deepest path, stays as it is) */
        st = entry_fail(&r, MSV_E_NO_THRUST);
    } else {
        st = msv_alloc_call(a, tau, t_prev, dt, t_start, max_iter, &r);
    }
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
            (void)memset(out, 0, sizeof *out);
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
    warm->level = 0u;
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
    if (a->wrench_full != 0u) {
        wrench_back(a->wrench_factor, tau); /* U B T back to B T (a full S) */
    }
    return msv_all_finite(tau, 6) ? MSV_OK : MSV_E_NONFINITE;
}
