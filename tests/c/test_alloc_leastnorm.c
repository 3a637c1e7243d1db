/*
 * The least-norm level of the one-level allocator against the exact least norm among the
 * wrench minimisers (alloc_exact.h: enumeration of every active set, n = 8), issue 18.
 *
 * The defect: lean_vertex_ok took a multiplier slope of rounding (|h| about 1e-13, just
 * above its cut of 64 EPS hmax) for a real one, bounded t by about 1e17 against sentinels
 * of 1e30 and "proved" a degenerate vertex optimal at once: T' W T 2.3 % to 38 % above
 * the least norm, the wrench optimal (the nightly property run, seed 3; a sweep of 24,000
 * problems). The regression: that input (the generator below, run on the double build of
 * the earlier alloc.c, found no other: 0 of 30,000 continuous cases and of 3,000 with half
 * of them round; the defect needs a degenerate vertex whose slope is rounding).
 *
 * Set MSVCTL_LEASTNORM_SWEEP=N to run N cases of the generator and print those that fail
 * (a search, not part of the default run); MSVCTL_LEASTNORM_CASE=K runs case K alone.
 */
#include <stdlib.h>

#include "alloc_check.h"
#include "alloc_exact.h"
#include "test_vehicle.h"

typedef struct ln_case {
    double tau[6], lo[8], hi[8], w[8], s[6];
    unsigned faults;
} ln_case;

/* the allocator of a case (limits, weights, faults) */
static void ln_alloc(const ln_case *c, msv_alloc *a)
{
    msv_vehicle v;
    msv_alloc_config cfg;
    unsigned i;
    test_vehicle(&v);
    v.use_limits = 1;
    (void)msv_alloc_config_default(&cfg);
    for (i = 0; i < v.n_thrusters; ++i) {
        v.thrust_min[i] = R(c->lo[i]);
        v.thrust_max[i] = R(c->hi[i]);
        cfg.weight[i] = R(c->w[i]);
    }
    for (i = 0; i < 6u; ++i) {
        cfg.wrench_weight[i] = R(c->s[i]);
    }
    CHECK_STATUS(msv_alloc_init(a, &v, &cfg), MSV_OK);
    CHECK_STATUS(msv_alloc_set_faults(a, c->faults, NULL), MSV_OK);
}

/* solve and certify one case; 1 when it passes (*rel: T' W T's relative excess) */
static int ln_check(const ln_case *c, double *rel, int quiet)
{
    msv_alloc a;
    msv_alloc_out out;
    exact_ln x;
    msv_real tau[6];
    double lo[MSV_MAX_THRUSTERS], hi[MSV_MAX_THRUSTERS];
    unsigned i;
    int ok;
    ln_alloc(c, &a);
    for (i = 0; i < 6u; ++i) {
        tau[i] = R(c->tau[i]);
    }
    for (i = 0; i < a.n; ++i) {
        /* the box as the allocator sees it (msv_real limits; failed thrusters at 0) */
        lo[i] = (c->faults & (1u << i)) ? 0.0 : (double)R(c->lo[i]);
        hi[i] = (c->faults & (1u << i)) ? 0.0 : (double)R(c->hi[i]);
    }
    CHECK_STATUS(msv_alloc_run(&a, tau, &out), MSV_OK);
    if (!quiet) {
        CHECK(!out.capped && out.iterations > 0u);
    }
    for (i = 0; i < a.n; ++i) {
        CHECK((double)out.thrust[i] >= lo[i] && (double)out.thrust[i] <= hi[i]);
    }
    exact_least_norm(&a, lo, hi, tau, &x);
    ok = exact_certify(&a, out.thrust, tau, out.iterations, &x, rel);
    if (!ok && quiet) {
        /* what failed: the wrench error against e* (and its band), the norm's tolerance */
        const double d = exact_band(&x);
        printf("  e %.9g e* %.9g (band %.3g), tol %.3g, iterations %u\n",
               werr2(&a, out.thrust, tau), x.e, 2.0 * sqrt(x.e) * d + d * d,
               exact_norm_tol(&x, out.iterations), out.iterations);
    }
    return ok;
}

/* x rounded to a multiple of q when round is set (the round values hypothesis draws, which
 * make degenerate vertices common: equal limits, wrench components in simple ratios) */
static double ln_round(double x, double q, int round)
{
    return round ? q * floor(x / q + 0.5) : x;
}

/* the distribution of the property tests and bench/least_norm_sweep.py: a wrench of
 * +-300 .. +-20,000, limits 100 .. 1000 N (one in eight one-way), thrust weights
 * 0.2 .. 5 and wrench weights 0.1 .. 10 (or all 1, half of the time each), 0 to 3 failed;
 * odd k with round values (limits in steps of 100 N, the wrench in sixteenths of its
 * scale, weights in quarters) */
static void ln_generate(unsigned k, ln_case *c)
{
    static const double scales[4] = {300.0, 1500.0, 5000.0, 20000.0};
    unsigned seed = 90001u + 7919u * k, i, nf;
    const double sc = scales[(unsigned)(urand(&seed) * 4.0)];
    const int wdef = urand(&seed) < 0.5, sdef = urand(&seed) < 0.5, rd = (int)(k & 1u);
    for (i = 0; i < 6u; ++i) {
        c->tau[i] = sc * ln_round(2.0 * urand(&seed) - 1.0, 0.0625, rd);
        c->s[i] = sdef ? 1.0 : fmax(ln_round(0.1 + 9.9 * urand(&seed), 0.25, rd), 0.25);
    }
    for (i = 0; i < 8u; ++i) {
        c->hi[i] = ln_round(100.0 + 900.0 * urand(&seed), 100.0, rd);
        c->lo[i] = -ln_round(100.0 + 900.0 * urand(&seed), 100.0, rd);
        c->lo[i] = (urand(&seed) < 0.125) ? 0.0 : c->lo[i];
        c->w[i] = wdef ? 1.0 : fmax(ln_round(0.2 + 4.8 * urand(&seed), 0.25, rd), 0.25);
    }
    c->faults = 0u;
    nf = (unsigned)(urand(&seed) * 4.0);
    for (i = 0; i < nf; ++i) {
        c->faults |= 1u << (unsigned)(urand(&seed) * 8.0);
    }
}

/* the nightly property run's case (seed 3, shrunk): 4.2 % above the least norm before */
static void test_nightly_case(void)
{
    static const ln_case c = {
        {-281.25, 187.5, -281.25, -187.5, -750.0, 0.0},
        {-100.0, 0.0, -100.0, -373.0, -134.0, -100.0, -100.0, -100.0},
        {100.0, 100.0, 212.0, 189.0, 100.0, 100.0, 133.0, 172.0},
        {1.0, 1.0, 1.0, 3.0, 0.5, 1.0, 1.0, 1.0},
        {2.0, 1.0, 1.75, 1.0, 0.5, 1.0},
        0u};
    double rel = 0.0;
    if (!ln_check(&c, &rel, 0)) {
        fprintf(stderr, "nightly case: T'WT %.3g above the least norm\n", rel);
        CHECK(0);
    }
}

/* a seeded sweep of the generator: every case certified (in float, but the known failures
 * of alloc_exact.h) */
static void test_sweep(unsigned n, int report)
{
    unsigned k, bad = 0u;
    double worst = 0.0;
    for (k = 0; k < n; ++k) {
        ln_case c;
        double rel = 0.0;
        ln_generate(k, &c);
        if (!report && k % EXACT_STRIDE != 0u) {
            continue;
        }
        if (!ln_check(&c, &rel, 1)) {
            ++bad;
            if (report) {
                printf("case %u fails: relative excess %.3g\n", k, rel);
            }
        }
        worst = (rel > worst) ? rel : worst;
    }
    if (report) {
        printf("%u cases, %u fail, worst relative excess %.3g\n", n, bad, worst);
    } else {
        CHECK(bad == 0u);
    }
}

int main(void)
{
    const char *sweep = getenv("MSVCTL_LEASTNORM_SWEEP"), *one = getenv("MSVCTL_LEASTNORM_CASE");
    if (one != NULL) {
        ln_case c;
        double rel = 0.0;
        ln_generate((unsigned)strtoul(one, NULL, 10), &c);
        printf("case %s: %s, relative excess %.3g\n", one, ln_check(&c, &rel, 1) ? "passes" : "fails",
               rel);
        return 0;
    }
    if (sweep != NULL) {
        test_sweep((unsigned)strtoul(sweep, NULL, 10), 1);
        return 0;
    }
    test_nightly_case();
    test_sweep(200u, 0);
    return check_report("test_alloc_leastnorm");
}
