/*
 * The general (priority) solver of the allocator: a seeded sweep of the 8-thruster vehicle
 * with axis priorities, faults, weights and rate limits. Invariants: the thrust in the box,
 * failed thrusters at zero, the budget kept, and every level no worse than the clipped
 * lexicographic pseudo-inverse it starts from on the first level (the active set never
 * increases a level's objective and later levels hold the earlier ones' wrench). The extra
 * seeds take the rarer paths of the later levels (a thruster reaching its bound in the
 * same step as the blocking one; a degenerate-vertex descent that ends at once). The lean
 * path is cross-checked against this solver in test_alloc_lean.c; the oracle comparison
 * (scipy) is in tests/properties/test_prop_alloc_optimal.py.
 */
#include "alloc_check.h"
#include "test_vehicle.h"

/* one seeded case; returns the iterations used */
static unsigned general_case(unsigned k)
{
    unsigned seed = 4099u + 7907u * k, i, j, faults = 0u;
    const unsigned n_fail = (unsigned)(urand(&seed) * 4.0);
    const int use_rate = urand(&seed) < 0.3;
    const msv_real dt = R(0.05);
    msv_vehicle v;
    msv_alloc a, c;
    msv_alloc_config cfg;
    msv_alloc_out out, clip;
    msv_real tau[6], prev[MSV_MAX_THRUSTERS];
    double scale, tol;
    unsigned any = 0u;
    test_vehicle(&v);
    v.use_limits = 1;
    (void)msv_alloc_config_default(&cfg);
    for (i = 0; i < v.n_thrusters; ++i) {
        v.thrust_max[i] = R(100.0 + 900.0 * urand(&seed));
        v.thrust_min[i] = urand(&seed) < 0.15 ? R(0) : R(-100.0 - 900.0 * urand(&seed));
        if (urand(&seed) < 0.5) {
            cfg.weight[i] = R(0.2 + 5.0 * urand(&seed));
        }
        cfg.rate_limit[i] = use_rate && urand(&seed) < 0.8 ? R(500.0 + 2e4 * urand(&seed)) : R(0);
        prev[i] = R((2.0 * urand(&seed) - 1.0) * 900.0);
    }
    for (j = 0; j < 6; ++j) {
        if (urand(&seed) < 0.3) {
            cfg.wrench_weight[j] = R(0.1 + 10.0 * urand(&seed));
        }
        cfg.priority[j] = (unsigned)(urand(&seed) * 3.0);
        any |= cfg.priority[j] != cfg.priority[0];
    }
    if (!any) {
        /* at least two levels: the general solver */
        cfg.priority[k % 6u] = (cfg.priority[k % 6u] + 1u) % 3u;
    }
    for (j = 0; j < n_fail; ++j) {
        faults |= 1u << (unsigned)(urand(&seed) * 8.0);
    }
    scale = 300.0 * (1.0 + 60.0 * urand(&seed));
    for (j = 0; j < 6; ++j) {
        tau[j] = R(scale * (2.0 * urand(&seed) - 1.0));
    }
    for (i = 0; i < v.n_thrusters; ++i) {
        if (faults & (1u << i)) {
            prev[i] = R(0);
        }
    }
    CHECK_STATUS(msv_alloc_init(&a, &v, &cfg), MSV_OK);
    CHECK(a.n_levels >= 2u);
    CHECK_STATUS(msv_alloc_set_faults(&a, faults, NULL), MSV_OK);
    cfg.method = MSV_ALLOC_CLIP;
    CHECK_STATUS(msv_alloc_init(&c, &v, &cfg), MSV_OK);
    CHECK_STATUS(msv_alloc_set_faults(&c, faults, NULL), MSV_OK);
    if (use_rate) {
        CHECK_STATUS(msv_alloc_run_rate(&a, tau, prev, dt, &out), MSV_OK);
        CHECK_STATUS(msv_alloc_run_rate(&c, tau, prev, dt, &clip), MSV_OK);
    } else {
        CHECK_STATUS(msv_alloc_run(&a, tau, &out), MSV_OK);
        CHECK_STATUS(msv_alloc_run(&c, tau, &clip), MSV_OK);
    }
    CHECK(!out.capped);
    CHECK(out.iterations <= a.max_iter * (a.n_levels + 1u));
    for (i = 0; i < v.n_thrusters; ++i) {
        double l = (double)v.thrust_min[i], h = (double)v.thrust_max[i];
        if (use_rate && cfg.rate_limit[i] > R(0)) {
            const double r = (double)cfg.rate_limit[i] * (double)dt;
            l = (double)prev[i] - r > l ? (double)prev[i] - r : l;
            h = (double)prev[i] + r < h ? (double)prev[i] + r : h;
            if (l > h) {
                l = h = (double)prev[i] > h ? h : l; /* the limit nearest the window */
            }
        }
        /* the bounds are formed in msv_real: rounding of prev +- rate dt */
        tol = 8.0 * TEST_EPS *
              (fabs((double)prev[i]) + (double)cfg.rate_limit[i] * 0.05 +
               fabs((double)v.thrust_min[i]) + (double)v.thrust_max[i]);
        CHECK((double)out.thrust[i] >= l - tol && (double)out.thrust[i] <= h + tol);
        if (faults & (1u << i)) {
            CHECK(out.thrust[i] == R(0));
        }
    }
    /* the first level never gets worse than where it started (the clipped pseudo-inverse):
     * each step may move it by the rounding guard's 1e3 EPS (relative), a few tens of
     * steps at most, plus the rounding of the wrench itself */
    {
        const unsigned m0 = a.level_mask[0];
        const double e0 = level_err2(&a, clip.thrust, tau, m0);
        const double w = scale * scale * 36.0;
        const double e1 = level_err2(&a, out.thrust, tau, m0);
        CHECK(e1 <= e0 * (1.0 + 1e5 * TEST_EPS) + 1e3 * TEST_EPS * w);
#ifdef GENERAL_DEBUG
        if (!(e1 <= e0 * (1.0 + 1e5 * TEST_EPS) + 1e3 * TEST_EPS * w)) {
            printf("k=%u e0=%g e1=%g w=%g levels=%u\n", k, e0, e1, w, a.n_levels);
        }
#endif
    }
    return out.iterations;
}

static void test_general_sweep(void)
{
    /* 400 cases, and the seeds that take the rarer paths of the later levels: 980 (a
     * thruster reaching its upper bound in the same step as the blocking one, both
     * builds) and 28584 (double: a degenerate-vertex descent whose line minimum is a
     * rounding away) */
    static const unsigned extra[] = {980u, 28584u};
    unsigned k, it, n_iter_max = 0u;
    for (k = 0; k < 400u; ++k) {
        it = general_case(k);
        n_iter_max = it > n_iter_max ? it : n_iter_max;
    }
    for (k = 0; k < sizeof extra / sizeof extra[0]; ++k) {
        (void)general_case(extra[k]);
    }
    CHECK(n_iter_max > 2u);
}

int main(void)
{
    test_general_sweep();
    return check_report("test_alloc_general");
}
