/*
 * The bounded least-squares allocator: against an enumeration oracle on the decoupled
 * cross layout, invariants over a seeded sweep of the 8-thruster vehicle (limits, faults,
 * weights, priorities, rate limits), the iteration budget, the clip method, rate-window
 * edge cases and every argument error. The exhaustive comparison with scipy's
 * lsq_linear is in tests/properties/test_prop_alloc_optimal.py.
 */
#include "alloc_check.h"
#include "alloc_exact.h"
#include "test_vehicle.h"

/*
 * Oracle for one pair: minimise (T0 + T1 - F)^2 + (c (T1 - T0) - G)^2 over the box
 * [lo, hi]^2 by enumerating the faces (each variable at lo, at hi or free): the optimum
 * of a convex quadratic lies inside one face, where it is that face's unconstrained
 * minimiser (unique here: the 2 x 2 matrix is regular for c != 0).
 */
static double pair_oracle(double F, double G, double c, double lo, double hi, double T[2])
{
    double best = HUGE_VAL;
    int s0, s1;
    for (s0 = 0; s0 < 3; ++s0) {
        for (s1 = 0; s1 < 3; ++s1) {
            double x0 = 0.0, x1 = 0.0, f;
            if (s0 == 0 && s1 == 0) {
                /* both free: solve exactly */
                x0 = 0.5 * (F - G / c);
                x1 = 0.5 * (F + G / c);
            } else if (s0 == 0) {
                x1 = s1 == 1 ? lo : hi;
                /* d/dx0 of (x0 + x1 - F)^2 + (c (x1 - x0) - G)^2 = 0 */
                x0 = ((F - x1) + c * (c * x1 - G)) / (1.0 + c * c);
            } else if (s1 == 0) {
                x0 = s0 == 1 ? lo : hi;
                x1 = ((F - x0) + c * (G + c * x0)) / (1.0 + c * c);
            } else {
                x0 = s0 == 1 ? lo : hi;
                x1 = s1 == 1 ? lo : hi;
            }
            if (x0 < lo - 1e-12 || x0 > hi + 1e-12 || x1 < lo - 1e-12 || x1 > hi + 1e-12) {
                continue;
            }
            f = (x0 + x1 - F) * (x0 + x1 - F) + (c * (x1 - x0) - G) * (c * (x1 - x0) - G);
            if (f < best) {
                best = f;
                T[0] = x0;
                T[1] = x1;
            }
        }
    }
    return best;
}

static void test_cross_against_oracle(void)
{
    const double a = 0.5, L = 10.0;
    msv_vehicle v;
    msv_alloc al;
    msv_alloc_out out;
    unsigned seed = 7u, k, p;
    cross_vehicle(&v, a, L); /* test_vehicle.h: X = T0 + T1, N = a (T1 - T0), ... */
    v.use_limits = 1;
    CHECK_STATUS(msv_alloc_init(&al, &v, NULL), MSV_OK);
    for (k = 0; k < 400u; ++k) {
        msv_real tau[6];
        unsigned j;
        for (j = 0; j < 6; ++j) {
            seed = seed * 1103515245u + 12345u;
            tau[j] = R(40.0 * ((double)(seed >> 8) / 8388608.0 - 1.0));
        }
        CHECK_STATUS(msv_alloc_run(&al, tau, &out), MSV_OK);
        CHECK(!out.capped);
        /* pairs: (X, N) -> T0, T1 (N = a (T1 - T0)); (Y, K) -> T2, T3 (K = a (T3 - T2));
         * (Z, M) -> T4, T5 (M = a (T5 - T4)) */
        for (p = 0; p < 3u; ++p) {
            static const unsigned force[3] = {0u, 1u, 2u}, moment[3] = {5u, 3u, 4u};
            double T[2] = {0.0, 0.0};
            (void)pair_oracle((double)tau[force[p]], (double)tau[moment[p]], a, -L, L, T);
            CHECK_NEAR(out.thrust[2u * p], T[0], 1e3 * TEST_EPS * L);
            CHECK_NEAR(out.thrust[2u * p + 1u], T[1], 1e3 * TEST_EPS * L);
        }
    }
}

/* One seeded case of the sweep: feasibility, failed at zero, no worse than clipping,
 * budget kept. Returns the iterations used. */
static unsigned sweep_case(unsigned k)
{
    unsigned seed = 2024u + 7919u * k, i, j;
    {
        msv_vehicle v;
        msv_alloc a, free_a;
        msv_alloc_config cfg;
        msv_alloc_out out, fo;
        msv_real tau[6], prev[MSV_MAX_THRUSTERS], lo[MSV_MAX_THRUSTERS], hi[MSV_MAX_THRUSTERS];
        msv_real clipped[MSV_MAX_THRUSTERS];
        unsigned faults = 0u, n_fail = (unsigned)(urand(&seed) * 4.0);
        const int use_rate = urand(&seed) < 0.3;
        const msv_real dt = R(0.05);
        double scale;
        test_vehicle(&v);
        v.use_limits = urand(&seed) < 0.9 ? 1 : 0;
        (void)msv_alloc_config_default(&cfg);
        for (i = 0; i < v.n_thrusters; ++i) {
            v.thrust_max[i] = R(100.0 + 900.0 * urand(&seed));
            v.thrust_min[i] = urand(&seed) < 0.15 ? R(0) : R(-100.0 - 900.0 * urand(&seed));
            if (urand(&seed) < 0.5) {
                cfg.weight[i] = R(0.2 + 5.0 * urand(&seed));
            }
            cfg.rate_limit[i] = use_rate && urand(&seed) < 0.8 ? R(500.0 + 2e4 * urand(&seed))
                                                                : R(0);
            prev[i] = R((2.0 * urand(&seed) - 1.0) * 900.0);
        }
        for (j = 0; j < 6; ++j) {
            if (urand(&seed) < 0.3) {
                cfg.wrench_weight[j] = R(0.1 + 10.0 * urand(&seed));
            }
            cfg.priority[j] = urand(&seed) < 0.4 ? (unsigned)(urand(&seed) * 3.0) : 0u;
        }
        for (j = 0; j < n_fail; ++j) {
            faults |= 1u << (unsigned)(urand(&seed) * 8.0);
        }
        scale = 300.0 * (1.0 + 60.0 * urand(&seed));
        for (j = 0; j < 6; ++j) {
            tau[j] = R(scale * (2.0 * urand(&seed) - 1.0));
        }
        if (msv_alloc_init(&a, &v, &cfg) != MSV_OK) {
            CHECK(0);
            return 0u;
        }
        CHECK_STATUS(msv_alloc_set_faults(&a, faults, NULL), MSV_OK);
        for (i = 0; i < v.n_thrusters; ++i) {
            if (faults & (1u << i)) {
                prev[i] = R(0);
            }
        }
        CHECK_STATUS(use_rate ? msv_alloc_run_rate(&a, tau, prev, dt, &out)
                              : msv_alloc_run(&a, tau, &out),
                     MSV_OK);
        CHECK(!out.capped);
        CHECK(out.iterations <= a.max_iter * (a.n_levels + 1u));
        /* the box, and the same allocation without it, clipped to it */
        {
            msv_vehicle vf = v;
            msv_alloc_config cf = cfg;
            vf.use_limits = 0;
            for (i = 0; i < 6; ++i) {
                cf.priority[i] = 0u; /* clipping is compared on the total wrench */
            }
            CHECK_STATUS(msv_alloc_init(&free_a, &vf, &cf), MSV_OK);
            CHECK_STATUS(msv_alloc_set_faults(&free_a, faults, NULL), MSV_OK);
            CHECK_STATUS(msv_alloc_run(&free_a, tau, &fo), MSV_OK);
        }
        for (i = 0; i < v.n_thrusters; ++i) {
            double l = v.use_limits ? (double)v.thrust_min[i] : -1e300;
            double h = v.use_limits ? (double)v.thrust_max[i] : 1e300;
            if (use_rate && cfg.rate_limit[i] > R(0)) {
                const double r = (double)cfg.rate_limit[i] * (double)dt;
                l = (double)prev[i] - r > l ? (double)prev[i] - r : l;
                h = (double)prev[i] + r < h ? (double)prev[i] + r : h;
                if (l > h) {
                    l = h = (double)prev[i] > h ? h : l; /* the limit nearest the window */
                }
            }
            if (faults & (1u << i)) {
                l = h = 0.0;
            }
            lo[i] = R(l > -1e299 ? l : -1e30);
            hi[i] = R(h < 1e299 ? h : 1e30);
            {
                /* the bounds are formed in msv_real: rounding of prev +- rate dt */
                const double tol = 8.0 * TEST_EPS *
                                   (fabs((double)prev[i]) + (double)cfg.rate_limit[i] * 0.05 +
                                    fabs((double)v.thrust_min[i]) + (double)v.thrust_max[i]);
                CHECK((double)out.thrust[i] >= l - tol && (double)out.thrust[i] <= h + tol);
            }
            clipped[i] = fo.thrust[i] > hi[i] ? hi[i] : (fo.thrust[i] < lo[i] ? lo[i] : fo.thrust[i]);
            if (faults & (1u << i)) {
                CHECK(out.thrust[i] == R(0));
            }
        }
        {
            int any_priority = 0;
            for (j = 0; j < 6; ++j) {
                any_priority |= cfg.priority[j] != 0u;
            }
            if (!any_priority) {
                /* each least-norm step may move the level's error by the rounding guard's
                 * 1e3 EPS (relative), over about ten steps at most */
                CHECK(werr2(&a, out.thrust, tau) <=
                      werr2(&a, clipped, tau) * (1.0 + 1e4 * TEST_EPS) + 1e-6);
                /* the wrench optimal and T' W T the least norm among its minimisers
                 * (alloc_exact.h: the box is finite with the limits on) */
                if (v.use_limits && k % EXACT_STRIDE == 0u) {
                    CHECK(exact_sweep_ok(&a, &out, tau, lo, hi, "test_alloc_opt", k));
                }
            }
        }
        return out.iterations;
    }
}

static void test_sweep_invariants(void)
{
    /* 600 cases, and extra ones that take the rarer paths of the later levels (thrusters
     * reaching a bound in the same step, a degenerate-vertex descent blocked at once; 6234
     * and 7425: two thrusters reaching their lower bounds in the same step) */
    static const unsigned extra[] = {1114u, 1149u, 1162u, 1195u, 1742u, 2927u, 2929u,
                                     6234u, 7425u};
    unsigned k, n_iter_max = 0u, it;
    for (k = 0; k < 600u; ++k) {
        it = sweep_case(k);
        n_iter_max = it > n_iter_max ? it : n_iter_max;
    }
    for (k = 0; k < sizeof extra / sizeof extra[0]; ++k) {
        (void)sweep_case(extra[k]);
    }
    CHECK(n_iter_max > 0u);
}

static void test_budget_clip_and_rate_edges(void)
{
    msv_vehicle v;
    msv_alloc a, c1;
    msv_alloc_config cfg;
    msv_alloc_out out, full, clip;
    msv_real tau[6] = {R(3000), R(-2500), R(1800), R(-900), R(700), R(1200)};
    msv_real prev[MSV_MAX_THRUSTERS];
    unsigned i;
    test_vehicle(&v);
    v.use_limits = 1;
    for (i = 0; i < v.n_thrusters; ++i) {
        v.thrust_min[i] = R(-300);
        v.thrust_max[i] = R(300);
        prev[i] = R(0);
    }
    /* a budget of one iteration runs out: capped, feasible, no worse than clipping */
    (void)msv_alloc_config_default(&cfg);
    cfg.max_iter = 1u;
    CHECK_STATUS(msv_alloc_init(&c1, &v, &cfg), MSV_OK);
    CHECK_STATUS(msv_alloc_run(&c1, tau, &out), MSV_OK);
    cfg.max_iter = 0u;
    cfg.method = MSV_ALLOC_CLIP;
    CHECK_STATUS(msv_alloc_init(&a, &v, &cfg), MSV_OK);
    CHECK_STATUS(msv_alloc_run(&a, tau, &clip), MSV_OK);
    CHECK(clip.iterations == 0u && !clip.capped && clip.sat_mask != 0u);
    CHECK(out.capped == 1 && out.iterations == 2u);
    CHECK(werr2(&a, out.thrust, tau) <= werr2(&a, clip.thrust, tau) * (1.0 + 1e3 * TEST_EPS));
    cfg.method = MSV_ALLOC_OPTIMAL;
    CHECK_STATUS(msv_alloc_init(&a, &v, &cfg), MSV_OK);
    CHECK_STATUS(msv_alloc_run(&a, tau, &full), MSV_OK);
    CHECK(!full.capped && full.iterations > 2u);
    CHECK(werr2(&a, full.thrust, tau) <= werr2(&a, out.thrust, tau) * (1.0 + 1e3 * TEST_EPS));
    for (i = 0; i < v.n_thrusters; ++i) {
        CHECK(out.thrust[i] >= R(-300) && out.thrust[i] <= R(300));
        /* clipping: the pseudo-inverse clipped, thruster by thruster */
        CHECK(clip.thrust[i] == R(300) || clip.thrust[i] == R(-300) ||
              (clip.thrust[i] > R(-300) && clip.thrust[i] < R(300)));
    }

    /* rate limit without thrust limits: the window alone is the box, and a thruster
     * without a rate limit is unbounded */
    v.use_limits = 0;
    cfg.rate_limit[0] = R(1000);
    cfg.rate_limit[3] = R(1000);
    CHECK_STATUS(msv_alloc_init(&a, &v, &cfg), MSV_OK);
    CHECK(a.use_rate == 1);
    CHECK_STATUS(msv_alloc_run_rate(&a, tau, prev, R(0.05), &out), MSV_OK);
    CHECK(fabs((double)out.thrust[0]) <= 50.0 + 1e-9 && fabs((double)out.thrust[3]) <= 50.0 + 1e-9);
    CHECK(!out.capped);
    /* a previous thrust outside the limits: the window is clamped to the nearest limit */
    v.use_limits = 1;
    CHECK_STATUS(msv_alloc_init(&a, &v, &cfg), MSV_OK);
    prev[0] = R(900);   /* above +300 by more than the 50 N window */
    prev[3] = R(-900);  /* below -300 */
    CHECK_STATUS(msv_alloc_run_rate(&a, tau, prev, R(0.05), &out), MSV_OK);
    CHECK(out.thrust[0] == R(300) && out.thrust[3] == R(-300));
    /* t_prev given to an allocator without rate limits: ignored */
    (void)msv_alloc_config_default(&cfg);
    CHECK_STATUS(msv_alloc_init(&c1, &v, &cfg), MSV_OK);
    CHECK_STATUS(msv_alloc_run_rate(&c1, tau, prev, R(0.05), &out), MSV_OK);
    CHECK_STATUS(msv_alloc_run(&c1, tau, &full), MSV_OK);
    for (i = 0; i < v.n_thrusters; ++i) {
        CHECK(out.thrust[i] == full.thrust[i]);
    }
}

static void test_priorities_and_faults(void)
{
    msv_vehicle v;
    msv_alloc a;
    msv_alloc_config cfg;
    msv_alloc_out out;
    msv_real tau[6] = {R(0), R(0), R(0), R(0), R(0), R(800)};
    unsigned lost = 0u, j;
    /* the 8-thruster vehicle without its two lateral thrusters (T7, T8) loses a sway-yaw
     * direction; with sway before yaw, a yaw command leaves sway at exactly zero */
    test_vehicle(&v);
    (void)msv_alloc_config_default(&cfg);
    for (j = 0; j < 6; ++j) {
        cfg.priority[j] = (j == 5u) ? 1u : 0u;
    }
    CHECK_STATUS(msv_alloc_init(&a, &v, &cfg), MSV_OK);
    CHECK(a.n_levels == 2u && a.level_mask[0] == 0x1Fu && a.level_mask[1] == 0x20u);
    CHECK_STATUS(msv_alloc_set_faults(&a, (1u << 6) | (1u << 7), &lost), MSV_OK);
    CHECK(lost == 1u && a.rank == 5u);
    CHECK((a.lost_axis_mask & ((1u << 1) | (1u << 5))) == ((1u << 1) | (1u << 5)));
    CHECK_STATUS(msv_alloc_run(&a, tau, &out), MSV_OK);
    CHECK_NEAR(out.tau_achieved[1], 0.0, 1e4 * TEST_EPS * 800.0);
    for (j = 0; j < 5u; ++j) {
        CHECK_NEAR(out.tau_achieved[j], 0.0, 1e4 * TEST_EPS * 800.0);
    }
    /* with the same limits on, a large yaw still keeps the first level */
    v.use_limits = 1;
    CHECK_STATUS(msv_alloc_init(&a, &v, &cfg), MSV_OK);
    CHECK_STATUS(msv_alloc_set_faults(&a, (1u << 6) | (1u << 7), &lost), MSV_OK);
    tau[5] = R(5000);
    tau[2] = R(1000);
    CHECK_STATUS(msv_alloc_run(&a, tau, &out), MSV_OK);
    CHECK(!out.capped);
    {
        /* the first level (surge .. pitch: 0, 0, 1000, 0, 0) is attainable, so it is held to
         * its rounding: each step of the solver may move a held wrench by its allowance,
         * 256 EPS sum_i |B_ji T_i| per axis (c_src/alloc/general.inc's step_worsens), over its iterations, and
         * the start (the priority pseudo-inverse, its rounding cond(B) EPS, about 10 EPS
         * relative) by no more than one such allowance */
        for (j = 0; j < 5u; ++j) {
            double wsum = 0.0;
            unsigned i;
            for (i = 0; i < a.n; ++i) {
                wsum += fabs((double)a.B[j][i] * (double)out.thrust[i]);
            }
            CHECK_NEAR(out.tau_achieved[j], j == 2u ? 1000.0 : 0.0,
                       (double)(out.iterations + 1u) * 256.0 * TEST_EPS * wsum);
        }
    }
}

static void test_argument_errors(void)
{
    msv_vehicle v;
    msv_alloc a;
    msv_alloc_config cfg;
    msv_alloc_out out;
    msv_real tau[6] = {R(1), R(0), R(0), R(0), R(0), R(0)}, prev[MSV_MAX_THRUSTERS] = {0};
    test_vehicle(&v);
    CHECK_STATUS(msv_alloc_config_default(NULL), MSV_E_NULL);
    (void)msv_alloc_config_default(&cfg);
    cfg.wrench_weight[2] = R(0);
    CHECK_STATUS(msv_alloc_init(&a, &v, &cfg), MSV_E_PARAM);
    (void)msv_alloc_config_default(&cfg);
    cfg.wrench_weight[2] = R(NAN);
    CHECK_STATUS(msv_alloc_init(&a, &v, &cfg), MSV_E_NONFINITE);
    (void)msv_alloc_config_default(&cfg);
    cfg.priority[4] = 6u;
    CHECK_STATUS(msv_alloc_init(&a, &v, &cfg), MSV_E_PARAM);
    (void)msv_alloc_config_default(&cfg);
    cfg.method = (unsigned)MSV_ALLOC_SCALE + 1u;
    CHECK_STATUS(msv_alloc_init(&a, &v, &cfg), MSV_E_PARAM);
    (void)msv_alloc_config_default(&cfg);
    cfg.max_iter = (unsigned)MSV_ALLOC_LEVEL_ITER + 1u;
    CHECK_STATUS(msv_alloc_init(&a, &v, &cfg), MSV_E_PARAM);
    (void)msv_alloc_config_default(&cfg);
    cfg.rate_limit[1] = R(-1);
    CHECK_STATUS(msv_alloc_init(&a, &v, &cfg), MSV_E_PARAM);
    (void)msv_alloc_config_default(&cfg);
    cfg.rate_limit[1] = R(INFINITY);
    CHECK_STATUS(msv_alloc_init(&a, &v, &cfg), MSV_E_NONFINITE);
    (void)msv_alloc_config_default(&cfg);
    cfg.rate_limit[1] = R(100);
    CHECK_STATUS(msv_alloc_init(&a, &v, &cfg), MSV_OK);
    CHECK_STATUS(msv_alloc_run_rate(&a, tau, prev, R(0), &out), MSV_E_DT);
    CHECK_STATUS(msv_alloc_run_rate(&a, tau, prev, R(NAN), &out), MSV_E_NONFINITE);
    prev[2] = R(NAN);
    CHECK_STATUS(msv_alloc_run_rate(&a, tau, prev, R(0.05), &out), MSV_E_NONFINITE);
    CHECK_STATUS(msv_alloc_run_rate(&a, tau, NULL, R(0.05), &out), MSV_OK);
    CHECK_STATUS(msv_alloc_run_rate(NULL, tau, NULL, R(0.05), &out), MSV_E_NULL);
}

int main(void)
{
    test_cross_against_oracle();
    test_sweep_invariants();
    test_budget_clip_and_rate_edges();
    test_priorities_and_faults();
    test_argument_errors();
    return check_report("test_alloc_opt");
}
