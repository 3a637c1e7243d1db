/*
 * The one-level allocator (the lean path, c_src/alloc/lean.inc) against the priority-level one (the
 * general path, an independent implementation), and msv_alloc_lost_dirs.
 *
 * Cross-check: when the box can give the whole wrench, every priority split has the same
 * minimisers {T in box : B T = tau}, so the lexicographic least-norm thrust of a two-level
 * allocator is the least-norm thrust of the one-level one: the two paths must agree. The
 * cases (the 8-thruster vehicle, limits of about one thruster's thrust, weights, wrench
 * weights, 0-2 failed thrusters) take the lean path's least-norm steps, its column Gram with
 * dependent columns and its degenerate-vertex KKT test (the vertical and the horizontal
 * thrusters span three axes each). Unattainable cases check feasibility and that the
 * result is no worse than clipping.
 */
#include "alloc_check.h"
#include "alloc_exact.h"
#include "test_vehicle.h"

typedef struct sweep_stats {
    unsigned attained, unattained, saturated, max_iter_seen;
} sweep_stats;

static void lean_case(unsigned k, double amp, sweep_stats *st)
{
    unsigned seed = 4711u + 104729u * k, i, j, faults = 0u, n_fail;
    msv_vehicle v;
    msv_alloc one, two, fr;
    msv_alloc_config cfg;
    msv_alloc_out o1, o2, of;
    exact_ln x;
    msv_real tau[6];
    double lim = 300.0 + 700.0 * urand(&seed);
    test_vehicle(&v);
    v.use_limits = 1;
    (void)msv_alloc_config_default(&cfg);
    for (i = 0; i < v.n_thrusters; ++i) {
        v.thrust_max[i] = R(lim * (0.8 + 0.4 * urand(&seed)));
        v.thrust_min[i] = urand(&seed) < 0.1 ? R(0) : R(-lim * (0.8 + 0.4 * urand(&seed)));
        if (urand(&seed) < 0.3) {
            cfg.weight[i] = R(0.3 + 3.0 * urand(&seed));
        }
    }
    for (j = 0; j < 6; ++j) {
        if (urand(&seed) < 0.3) {
            cfg.wrench_weight[j] = R(0.2 + 5.0 * urand(&seed));
        }
        tau[j] = R(amp * lim * (2.0 * urand(&seed) - 1.0));
    }
    n_fail = (unsigned)(urand(&seed) * 3.0);
    for (j = 0; j < n_fail; ++j) {
        faults |= 1u << (unsigned)(urand(&seed) * 8.0);
    }
    CHECK_STATUS(msv_alloc_init(&one, &v, &cfg), MSV_OK);
    for (j = 0; j < 6; ++j) {
        cfg.priority[j] = (urand(&seed) < 0.5) ? 1u : 0u;
    }
    cfg.priority[(unsigned)(urand(&seed) * 6.0)] = 0u; /* level 0 is never empty */
    CHECK_STATUS(msv_alloc_init(&two, &v, &cfg), MSV_OK);
    CHECK_STATUS(msv_alloc_set_faults(&one, faults, NULL), MSV_OK);
    CHECK_STATUS(msv_alloc_set_faults(&two, faults, NULL), MSV_OK);
    CHECK_STATUS(msv_alloc_run(&one, tau, &o1), MSV_OK);
    CHECK_STATUS(msv_alloc_run(&two, tau, &o2), MSV_OK);
    CHECK(!o1.capped && !o2.capped);
    st->max_iter_seen = o1.iterations > st->max_iter_seen ? o1.iterations : st->max_iter_seen;
    if (o1.iterations > 0u) {
        ++st->saturated;
    }
    {
        /* the exact optimum (alloc_exact.h): the wrench y* and the least norm N*, T* */
        double lo[MSV_MAX_THRUSTERS], hi[MSV_MAX_THRUSTERS], rel1 = 0.0, rel2 = 0.0;
        for (i = 0; i < v.n_thrusters; ++i) {
            lo[i] = (faults & (1u << i)) ? 0.0 : (double)v.thrust_min[i];
            hi[i] = (faults & (1u << i)) ? 0.0 : (double)v.thrust_max[i];
            CHECK((double)o1.thrust[i] >= lo[i] && (double)o1.thrust[i] <= hi[i]);
        }
        /* (every case in optimised builds, one in EXACT_STRIDE in unoptimised ones) */
        const int cert = k % EXACT_STRIDE == 0u;
        const double d = 256.0 * TEST_EPS * exact_wsum(&one, lo, hi); /* exact_band */
        if (cert) {
            exact_least_norm(&one, lo, hi, tau, &x);
        }
        /* the wrench optimal and T' W T the least norm among its minimisers */
        if (cert && !exact_certify(&one, o1.thrust, tau, o1.iterations, &x, &rel1)) {
            fprintf(stderr, "test_alloc_lean case %u: not the exact least norm (%.3g above)\n",
                    k, rel1);
            CHECK(0);
        }
        if (cert ? x.e <= 6.0 * d * d
                 : werr2(&two, o2.thrust, tau) <= 6.0 * (o2.iterations + 1.0) *
                                                      (o2.iterations + 1.0) * d * d) {
            /* attainable: the two-level split has the same minimisers, so the general path's
             * result is certified too, and both are T*: for any feasible T with its wrench
             * within s d of y* (s steps), T' W T - N* >= |T - T*|_W^2 - 2 s d |lambda*|_1
             * (KKT at T*: W T* = A' lambda* + mu, mu'(T - T*) >= 0), so
             * |T - T*|_W^2 <= (rel + tol) N*, tol = exact_norm_tol (its wrench term is
             * 2 s d |lambda*|_1 / N*, plus the oracle's rounding), and thruster i is within
             * that over sqrt(w_i) */
            ++st->attained;
            if (cert) {
                const double t1 = exact_norm_tol(&x, o1.iterations);
                const double t2 = exact_norm_tol(&x, o2.iterations);
                if (!exact_certify(&two, o2.thrust, tau, o2.iterations, &x, &rel2)) {
                    fprintf(stderr, "test_alloc_lean case %u: the general path not the exact "
                            "least norm (%.3g above)\n", k, rel2);
                    CHECK(0);
                }
                for (i = 0; i < v.n_thrusters; ++i) {
                    const double sw = sqrt((double)one.weight[i]);
                    CHECK_NEAR(o1.thrust[i], x.T[i], sqrt(fmax(rel1 + t1, 0.0) * x.N) / sw);
                    CHECK_NEAR(o2.thrust[i], x.T[i], sqrt(fmax(rel2 + t2, 0.0) * x.N) / sw);
                }
            }
        } else {
            /* not attainable: no worse than the pseudo-inverse clipped to the box */
            msv_vehicle vf = v;
            msv_alloc_config cf;
            ++st->unattained;
            (void)msv_alloc_config_default(&cf);
            for (i = 0; i < 6; ++i) {
                cf.wrench_weight[i] = one.wrench_weight[i];
            }
            for (i = 0; i < v.n_thrusters; ++i) {
                cf.weight[i] = one.weight[i];
            }
            vf.use_limits = 0;
            CHECK_STATUS(msv_alloc_init(&fr, &vf, &cf), MSV_OK);
            CHECK_STATUS(msv_alloc_set_faults(&fr, faults, NULL), MSV_OK);
            CHECK_STATUS(msv_alloc_run(&fr, tau, &of), MSV_OK);
            for (i = 0; i < v.n_thrusters; ++i) {
                const double t = (double)of.thrust[i];
                of.thrust[i] = R(t > hi[i] ? hi[i] : (t < lo[i] ? lo[i] : t));
            }
            {
                /* alloc.c's exit guard: the end is never above the clipped start's objective
                 * ec beyond rounding_limit(ec, del), del = 256 EPS max_j sum_i |S_j B_ji T_i|
                 * (at most exact_band, its bound over the box) */
                const double ec = werr2(&one, of.thrust, tau);
                CHECK(werr2(&one, o1.thrust, tau) <=
                      ec + 2.0 * sqrt(ec) * d + d * d + 1e3 * TEST_EPS * ec);
            }
        }
    }
}

static void test_lean_against_levels(void)
{
    /* cases of this sweep (seed, amplitude) that take the rarer paths: a fixed bound that
     * depends on the passive ones in the KKT test, a step of its non-negative least
     * squares, a release of the least-norm level with the free rows of full rank, a
     * degenerate-vertex direction that does not descend, and one blocked at once; a
     * least-norm step that loses the wrench and is undone (2922 at 2.5), and a descent
     * direction blocked at once (3548 at 1.0, in the float build) */
    static const unsigned extra[] = {196u,  3876u, 2332u, 890u,  486u,  554u,  274u, 214u,
                                     1013u, 447u,  1399u, 3055u, 1416u, 867u,  8946u, 2922u,
                                     3548u};
    static const double extra_amp[] = {1.0, 1.0, 1.0, 2.5, 2.5, 2.5, 2.5, 2.5, 1.0,
                                       1.5, 1.5, 1.0, 1.5, 2.5, 2.5, 2.5, 1.0};
    sweep_stats st = {0u, 0u, 0u, 0u};
    unsigned k;
    for (k = 0; k < 400u; ++k) {
        lean_case(k, 1.5, &st);
    }
    for (k = 400u; k < 600u; ++k) {
        lean_case(k, 5.0, &st);
    }
    for (k = 0; k < sizeof extra / sizeof extra[0]; ++k) {
        lean_case(extra[k], extra_amp[k], &st);
    }
    /* the sweep took both kinds of case */
    CHECK(st.attained > 50u && st.unattained > 50u && st.saturated > 300u);
    CHECK(st.max_iter_seen > 3u);
}

/*
 * The least-norm level at degenerate vertices, where its KKT test is the non-negative
 * least squares the general solver uses too (kkt_residual, c_src/alloc/kkt.inc): cases of this sweep
 * where a step along the NNLS residual's descent direction loses the wrench beyond its
 * rounding and is undone (the level ends at the last good point): these 4 cases of the
 * generator take that path in the double build. The sweep above takes the NNLS itself
 * (about one case in ten).
 */
static void test_kkt_step_undone(void)
{
    static const unsigned ks[] = {993u, 2922u, 13278u, 16259u};
    static const double amps[] = {1.0, 2.5, 2.5, 2.5};
    sweep_stats st = {0u, 0u, 0u, 0u};
    unsigned k;
    for (k = 0; k < sizeof ks / sizeof ks[0]; ++k) {
        lean_case(ks[k], amps[k], &st);
    }
    /* the cases are saturated and take more than the first level's iterations */
    CHECK(st.saturated == 4u && st.max_iter_seen > 2u);
}

/* a budget of one or two iterations per level on saturated, attainable wrenches: capped,
 * feasible, and the least-norm level's budget counted */
static void test_lean_budget(void)
{
    msv_vehicle v;
    msv_alloc a;
    msv_alloc_config cfg;
    msv_alloc_out out;
    unsigned seed = 99u, k, i, j, capped = 0u;
    test_vehicle(&v);
    v.use_limits = 1;
    for (i = 0; i < v.n_thrusters; ++i) {
        v.thrust_min[i] = R(-800);
        v.thrust_max[i] = R(800);
    }
    for (k = 0; k < 60u; ++k) {
        msv_real tau[6];
        (void)msv_alloc_config_default(&cfg);
        cfg.max_iter = 1u + (k % 2u);
        if (k >= 40u) {
            cfg.priority[5] = 1u; /* the general path's budget */
        }
        CHECK_STATUS(msv_alloc_init(&a, &v, &cfg), MSV_OK);
        for (j = 0; j < 6; ++j) {
            tau[j] = R(1400.0 * (2.0 * urand(&seed) - 1.0));
        }
        CHECK_STATUS(msv_alloc_run(&a, tau, &out), MSV_OK);
        CHECK(out.iterations <= cfg.max_iter * (a.n_levels + 1u));
        for (i = 0; i < v.n_thrusters; ++i) {
            CHECK(out.thrust[i] >= R(-800) && out.thrust[i] <= R(800));
        }
        capped += out.capped ? 1u : 0u;
    }
    CHECK(capped > 10u);
}

static void test_lost_dirs(void)
{
    msv_vehicle v;
    msv_alloc a;
    msv_real dirs[6][6];
    unsigned count = 99u, i, j, lost = 0u;
    test_vehicle(&v);
    memset(&a, 0, sizeof a);
    CHECK_STATUS(msv_alloc_lost_dirs(NULL, dirs, &count), MSV_E_NULL);
    CHECK_STATUS(msv_alloc_lost_dirs(&a, NULL, &count), MSV_E_NULL);
    CHECK_STATUS(msv_alloc_lost_dirs(&a, dirs, NULL), MSV_E_NULL);
    CHECK_STATUS(msv_alloc_lost_dirs(&a, dirs, &count), MSV_E_NOT_INIT);
    CHECK_STATUS(msv_alloc_init(&a, &v, NULL), MSV_OK);
    CHECK_STATUS(msv_alloc_lost_dirs(&a, dirs, &count), MSV_OK);
    CHECK(count == 0u && test_maxabs(&dirs[0][0], 36) == 0.0);
    /* without the two lateral thrusters (T7, T8) one sway-yaw direction is lost: a unit
     * wrench v with v' B_i = 0 for every healthy column */
    CHECK_STATUS(msv_alloc_set_faults(&a, (1u << 6) | (1u << 7), &lost), MSV_OK);
    CHECK_STATUS(msv_alloc_lost_dirs(&a, dirs, &count), MSV_OK);
    CHECK(count == 1u && lost == 1u && count == 6u - a.rank);
    {
        double nrm = 0.0;
        for (j = 0; j < 6; ++j) {
            nrm += (double)dirs[0][j] * (double)dirs[0][j];
        }
        CHECK_NEAR(nrm, 1.0, 1e3 * TEST_EPS);
        for (i = 0; i < 6u; ++i) {
            double s = 0.0;
            for (j = 0; j < 6; ++j) {
                s += (double)dirs[0][j] * (double)a.B[j][i];
            }
            CHECK_NEAR(s, 0.0, 1e4 * TEST_EPS);
        }
        CHECK(test_maxabs(&dirs[1][0], 30) == 0.0);
        CHECK(fabs((double)dirs[0][1]) > 1e-3 && fabs((double)dirs[0][5]) > 1e-3);
    }
}

int main(void)
{
    test_lean_against_levels();
    test_kkt_step_undone();
    test_lean_budget();
    test_lost_dirs();
    return check_report("test_alloc_lean");
}
