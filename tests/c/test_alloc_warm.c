/*
 * The warm start of the allocation across samples (msv_alloc_run_warm) and its use by the
 * controller (msv_ctrl.alloc_warm).
 *
 * - A slowly varying saturated wrench (a random walk beyond the box, the situation of a
 *   controller that saturates for many samples): warm-started from the last result and
 *   its working set, every allocation reaches the cold solve's optimum (the same wrench
 *   error, the same least thrust norm, to the rounding of this precision) in fewer
 *   iterations; with rate limits as well (the box moves with T_prev every sample).
 * - A wrong hint (any thrust, any masks: both sides, failed thrusters, bits beyond n) is
 *   made safe: the result is feasible, never worse than clipping, and the cold optimum.
 * - A per-call iteration budget: capped, feasible, never worse than clipping, and the warm
 *   set carries the unfinished solve, so repeated calls reach the cold optimum.
 * - Bad input, the fast path, priorities (the warm set kept), and the controller's
 *   bookkeeping.
 */
#include "alloc_check.h"
#include "alloc_exact.h"
#include "test_vehicle.h"

/* the allocator of the test vehicle with its thrust limits (and rate limits when rate > 0) */
static void make_alloc(msv_alloc *a, double rate, unsigned seed_w)
{
    msv_vehicle v;
    msv_alloc_config cfg;
    unsigned i, seed = seed_w;
    test_vehicle(&v);
    v.use_limits = 1;
    (void)msv_alloc_config_default(&cfg);
    for (i = 0; i < v.n_thrusters; ++i) {
        cfg.rate_limit[i] = R(rate);
        if (seed_w != 0u) {
            cfg.weight[i] = R(0.5 + 2.0 * urand(&seed));
        }
    }
    CHECK_STATUS(msv_alloc_init(a, &v, &cfg), MSV_OK);
}

/* out within the box of a (limits, failed thrusters at 0; rate window around prev) */
static void check_feasible(const msv_alloc *a, const msv_alloc_out *o, const msv_real *prev,
                           double rate_dt)
{
    unsigned i;
    for (i = 0; i < a->n; ++i) {
        double lo = (double)a->t_min[i], hi = (double)a->t_max[i];
        const double t = (double)o->thrust[i];
        if (prev != NULL && rate_dt > 0.0) {
            const double p = (double)prev[i];
            lo = (p - rate_dt > lo) ? p - rate_dt : lo;
            hi = (p + rate_dt < hi) ? p + rate_dt : hi;
        }
        if (a->fault_mask & (1u << i)) {
            CHECK(t == 0.0);
        } else {
            CHECK(t >= lo && t <= hi);
        }
    }
}

/* the cold and the warm result are the same optimum: the wrench error (unique) to the
 * rounding of a solve, and the thrust norm among its minimisers */
static void check_same_optimum(const msv_alloc *a, const msv_alloc_out *w, const msv_alloc_out *c,
                               const msv_real tau[6])
{
    const double scale = 8.0 * 872.8 + 6.0 * 4000.0, tol = 1e3 * TEST_EPS * scale;
    const double ew = werr2(a, w->thrust, tau), ec = werr2(a, c->thrust, tau);
    const double nw = tnorm2(a, w->thrust), nc = tnorm2(a, c->thrust);
    CHECK(fabs(sqrt(ew) - sqrt(ec)) <= tol);
    CHECK(fabs(nw - nc) <= 2.0 * tol * 3.0 * 872.8 * 8.0);
}

static void walk(msv_real tau[6], unsigned *seed, double amp)
{
    unsigned j;
    for (j = 0; j < 6; ++j) {
        tau[j] = R((double)tau[j] + 0.02 * amp * (2.0 * urand(seed) - 1.0));
        if (fabs((double)tau[j]) > amp) {
            tau[j] = R(0.9 * (double)tau[j]);
        }
    }
}

static void test_warm_sequence(double rate, unsigned seed_w)
{
    msv_alloc a;
    msv_alloc_warm warm = {0u, 0u, 0u};
    msv_alloc_out ow, oc;
    msv_real tau[6] = {R(4000), R(-300), R(-1800), R(0), R(-4000), R(-200)};
    msv_real prev[MSV_MAX_THRUSTERS] = {0};
    const double dt = 0.05, rdt = rate * dt;
    unsigned k, seed = 17u + seed_w, its_w = 0u, its_c = 0u, sat = 0u, warm_sets = 0u;
    make_alloc(&a, rate, seed_w);
    for (k = 0; k < 300u; ++k) {
        walk(tau, &seed, 4000.0);
        if (rate > 0.0) {
            CHECK_STATUS(msv_alloc_run_rate(&a, tau, prev, R(dt), &oc), MSV_OK);
        } else {
            CHECK_STATUS(msv_alloc_run(&a, tau, &oc), MSV_OK);
        }
        CHECK_STATUS(msv_alloc_run_warm(&a, tau, rate > 0.0 ? prev : NULL, R(dt), prev, 0u, &warm,
                                        &ow),
                     MSV_OK);
        CHECK(!ow.capped && !oc.capped);
        check_feasible(&a, &ow, rate > 0.0 ? prev : NULL, rdt);
        check_same_optimum(&a, &ow, &oc, tau);
        if (k % (10u * EXACT_STRIDE) == 0u) {
            /* every tenth sample: the warm result is the exact least norm among the wrench
             * minimisers (alloc_exact.h), for the box of the sample */
            msv_real lo[MSV_MAX_THRUSTERS], hi[MSV_MAX_THRUSTERS];
            unsigned i;
            for (i = 0; i < a.n; ++i) {
                lo[i] = a.t_min[i];
                hi[i] = a.t_max[i];
                if (rate > 0.0) {
                    lo[i] = (prev[i] - R(rdt) > lo[i]) ? prev[i] - R(rdt) : lo[i];
                    hi[i] = (prev[i] + R(rdt) < hi[i]) ? prev[i] + R(rdt) : hi[i];
                }
            }
            CHECK(exact_sweep_ok(&a, &ow, tau, lo, hi, "test_alloc_warm", k));
        }
        /* the working set it reports: thrusters on their bounds, one side each */
        CHECK((warm.lo_set & warm.hi_set) == 0u);
        warm_sets += (warm.lo_set | warm.hi_set) != 0u;
        its_w += ow.iterations;
        its_c += oc.iterations;
        sat += oc.iterations > 0u;
        memcpy(prev, ow.thrust, sizeof prev);
    }
    /* the walk saturates nearly always, and the warm start saves iterations */
    CHECK(sat > 250u && warm_sets > 250u);
    printf("sequence rate %g: iterations warm %u cold %u (saturated %u)\n", rate, its_w, its_c, sat);
    CHECK(10u * its_w < 9u * its_c);
}

/* any hint: never worse than clipping, and the cold optimum */
static void test_warm_bad_hints(void)
{
    msv_alloc a, fr;
    msv_vehicle v;
    msv_alloc_out ow, oc, of;
    unsigned seed = 5u, k, i, j;
    make_alloc(&a, 0.0, 0u);
    test_vehicle(&v);
    CHECK_STATUS(msv_alloc_init(&fr, &v, NULL), MSV_OK); /* no limits: the pseudo-inverse */
    for (k = 0; k < 200u; ++k) {
        msv_real tau[6], start[MSV_MAX_THRUSTERS];
        msv_alloc_warm warm;
        const unsigned faults = (k % 3u == 0u) ? (1u << (k % 8u)) : 0u;
        CHECK_STATUS(msv_alloc_set_faults(&a, faults, NULL), MSV_OK);
        CHECK_STATUS(msv_alloc_set_faults(&fr, faults, NULL), MSV_OK);
        for (j = 0; j < 6; ++j) {
            tau[j] = R(4.0 * 872.8 * (2.0 * urand(&seed) - 1.0));
        }
        for (i = 0; i < MSV_MAX_THRUSTERS; ++i) {
            start[i] = R(3000.0 * (2.0 * urand(&seed) - 1.0));
        }
        warm.lo_set = (unsigned)(urand(&seed) * 65536.0) | ((k % 5u == 0u) ? 0xFF00u : 0u);
        warm.hi_set = (unsigned)(urand(&seed) * 65536.0);
        CHECK_STATUS(msv_alloc_run(&a, tau, &oc), MSV_OK);
        CHECK_STATUS(msv_alloc_run_warm(&a, tau, NULL, R(0.05), start, 0u, &warm, &ow), MSV_OK);
        check_feasible(&a, &ow, NULL, 0.0);
        check_same_optimum(&a, &ow, &oc, tau);
        CHECK((warm.lo_set | warm.hi_set) == 0u || (oc.iterations > 0u));
        CHECK(((warm.lo_set | warm.hi_set) & (faults | ~0xFFu)) == 0u);
        /* no worse than the pseudo-inverse clipped to the box */
        CHECK_STATUS(msv_alloc_run(&fr, tau, &of), MSV_OK);
        for (i = 0; i < a.n; ++i) {
            const double lo = (double)a.t_min[i], hi = (double)a.t_max[i];
            const double t = (double)of.thrust[i];
            of.thrust[i] = (faults & (1u << i)) ? R(0) : R(t > hi ? hi : (t < lo ? lo : t));
        }
        CHECK(werr2(&a, ow.thrust, tau) <= werr2(&a, of.thrust, tau) * (1.0 + 1e3 * TEST_EPS));
    }
}

/* a budget of two or three iterations per call (one would leave no iteration to the
 * least-norm level once the first level needs its check): capped, feasible, no worse than
 * its start;
 * the warm set carries the work to the next call on the same wrench, to the cold optimum;
 * or, where the least-norm level stays at a degenerate vertex (a budgeted call leaves its
 * non-negative least squares out), to the cold optimum's wrench with a thrust norm no less
 * than the least */
static void test_warm_budget(void)
{
    msv_alloc a;
    msv_alloc_out ow, oc;
    unsigned seed = 77u, k, j, capped = 0u, finished = 0u, vertex = 0u;
    make_alloc(&a, 0.0, 0u);
    for (k = 0; k < 40u; ++k) {
        msv_real tau[6], prev[MSV_MAX_THRUSTERS];
        msv_alloc_warm warm = {0u, 0u, 0u};
        const unsigned budget = 2u + (k % 2u);
        unsigned call;
        double e_last = 1e300;
        for (j = 0; j < 6; ++j) {
            tau[j] = R(4.0 * 872.8 * (2.0 * urand(&seed) - 1.0));
        }
        CHECK_STATUS(msv_alloc_run(&a, tau, &oc), MSV_OK);
        CHECK_STATUS(msv_alloc_run_warm(&a, tau, NULL, R(0.05), NULL, budget, &warm, &ow),
                     MSV_OK);
        for (call = 0; call < 40u && ow.capped; ++call) {
            const double e = werr2(&a, ow.thrust, tau);
            capped += 1u;
            CHECK(ow.iterations <= budget + 1u);
            check_feasible(&a, &ow, NULL, 0.0);
            /* each call starts from the last one's result: the objective never grows */
            CHECK(e <= e_last * (1.0 + 1e3 * TEST_EPS) + 1e-6);
            e_last = e;
            memcpy(prev, ow.thrust, sizeof prev);
            CHECK_STATUS(msv_alloc_run_warm(&a, tau, NULL, R(0.05), prev, budget, &warm, &ow),
                         MSV_OK);
        }
        if (!ow.capped) {
            ++finished;
            check_same_optimum(&a, &ow, &oc, tau);
        } else {
            /* still capped after 40 calls (3 of the 40): the wrench is the optimum's (the
             * first level ended), the thrust norm not below the least (the same rounding
             * as check_same_optimum's) */
            const double scale = 8.0 * 872.8 + 6.0 * 4000.0, tol = 1e3 * TEST_EPS * scale;
            ++vertex;
            CHECK(fabs(sqrt(werr2(&a, ow.thrust, tau)) - sqrt(werr2(&a, oc.thrust, tau))) <=
                  tol);
            CHECK(tnorm2(&a, ow.thrust) >= tnorm2(&a, oc.thrust) - 2.0 * tol * 3.0 * 872.8 * 8.0);
            check_feasible(&a, &ow, NULL, 0.0);
        }
    }
    printf("budget: capped calls %u, finished %u, at a degenerate vertex %u\n", capped,
           finished, vertex);
    CHECK(capped > 20u && finished + vertex == 40u && finished >= 30u && vertex > 0u);
}

static void test_warm_api(void)
{
    msv_alloc a, p;
    msv_alloc_config cfg;
    msv_vehicle v;
    msv_alloc_out o1, o2;
    msv_alloc_warm warm = {3u, 12u, 0u};
    msv_real tau[6] = {R(4000), R(0), R(-2000), R(0), R(-4000), R(0)};
    msv_real small[6] = {R(10), R(0), R(0), R(0), R(0), R(0)};
    msv_real start[MSV_MAX_THRUSTERS] = {0};
    unsigned i, k;
    make_alloc(&a, 0.0, 0u);
    CHECK_STATUS(msv_alloc_warm_clear(NULL), MSV_E_NULL);
    CHECK_STATUS(msv_alloc_warm_clear(&warm), MSV_OK);
    CHECK(warm.lo_set == 0u && warm.hi_set == 0u);
    CHECK_STATUS(msv_alloc_run_warm(&a, tau, NULL, R(0.05), start, 0u, NULL, &o1), MSV_E_NULL);
    CHECK(o1.iterations == 0u && o1.thrust[0] == R(0));
    CHECK_STATUS(msv_alloc_run_warm(&a, tau, NULL, R(0.05), start, 0u, NULL, NULL), MSV_E_NULL);
    CHECK_STATUS(msv_alloc_run_warm(NULL, tau, NULL, R(0.05), start, 0u, &warm, &o1), MSV_E_NULL);
    /* a non-finite start is refused, and the warm set is left as it was */
    warm.lo_set = 0u;
    warm.hi_set = 12u;
    start[2] = (msv_real)NAN;
    CHECK_STATUS(msv_alloc_run_warm(&a, tau, NULL, R(0.05), start, 0u, &warm, &o1),
                 MSV_E_NONFINITE);
    CHECK(warm.lo_set == 0u && warm.hi_set == 12u && o1.thrust[0] == R(0));
    start[2] = R(0);
    /* no start: the cold solve, bit for bit */
    warm.hi_set = 12u;
    CHECK_STATUS(msv_alloc_run_warm(&a, tau, NULL, R(0.05), NULL, 0u, &warm, &o1), MSV_OK);
    CHECK_STATUS(msv_alloc_run(&a, tau, &o2), MSV_OK);
    CHECK(memcmp(o1.thrust, o2.thrust, sizeof o1.thrust) == 0 && o1.iterations == o2.iterations);
    CHECK((warm.lo_set | warm.hi_set) != 0u);
    /* the pseudo-inverse fits: no working set */
    CHECK_STATUS(msv_alloc_run_warm(&a, small, NULL, R(0.05), start, 0u, &warm, &o1), MSV_OK);
    CHECK(o1.iterations == 0u && warm.lo_set == 0u && warm.hi_set == 0u);
    /* with priorities (the general solver) the warm start is taken too (here: 800 N on
     * every thruster, the warm set {2, 3} at their upper bounds) and the set is kept; the
     * same optimum as the cold solve on each level, to the rounding of a solve (1e3 EPS of
     * the wrench's sums, as check_same_optimum) */
    test_vehicle(&v);
    v.use_limits = 1;
    (void)msv_alloc_config_default(&cfg);
    cfg.priority[5] = 1u;
    CHECK_STATUS(msv_alloc_init(&p, &v, &cfg), MSV_OK);
    warm.lo_set = 0u;
    warm.hi_set = 12u;
    for (i = 0; i < MSV_MAX_THRUSTERS; ++i) {
        start[i] = R(800);
    }
    CHECK_STATUS(msv_alloc_run(&p, tau, &o2), MSV_OK);
    for (k = 0; k < 2u; ++k) {
        unsigned l;
        CHECK_STATUS(msv_alloc_run_warm(&p, tau, NULL, R(0.05), start, 0u, &warm, &o1), MSV_OK);
        CHECK(!o1.capped && o1.iterations > 0u && warm.level == 0u);
        CHECK((warm.lo_set | warm.hi_set) != 0u);
        for (l = 0; l < p.n_levels; ++l) {
            CHECK(fabs(sqrt(level_err2(&p, o1.thrust, tau, p.level_mask[l])) -
                       sqrt(level_err2(&p, o2.thrust, tau, p.level_mask[l]))) <=
                  1e3 * TEST_EPS * (8.0 * 872.8 + 6.0 * 4000.0));
        }
        memcpy(start, o1.thrust, sizeof start); /* then from its own end */
    }
}

/* t_prev and t_start apart (the controller passes one array as both): each is checked, a
 * non-finite value in either is refused with the output zeroed and the warm set kept, and
 * finite copies give the result of the shared array bit for bit; an accepted call leaves
 * nothing of a garbage-filled output but what it wrote */
static void test_warm_two_arrays(void)
{
    msv_alloc a;
    msv_alloc_out o1, o2, zero;
    msv_alloc_warm w1 = {0u, 0u, 0u}, w2 = {0u, 0u, 0u};
    msv_real tau[6] = {R(4000), R(-300), R(-1800), R(0), R(-4000), R(-200)};
    msv_real small[6] = {R(10), R(0), R(0), R(0), R(0), R(0)};
    msv_real prev[MSV_MAX_THRUSTERS] = {0}, start[MSV_MAX_THRUSTERS] = {0};
    unsigned k, i, seed = 5u;
    make_alloc(&a, 4000.0, 0u);
    memset(&zero, 0, sizeof zero);
    for (k = 0; k < 40u; ++k) {
        walk(tau, &seed, 4000.0);
        memcpy(start, prev, sizeof start);
        memset(&o1, 0xA5, sizeof o1);
        memset(&o2, 0xA5, sizeof o2);
        CHECK_STATUS(msv_alloc_run_warm(&a, tau, prev, R(0.05), prev, 0u, &w1, &o1), MSV_OK);
        CHECK_STATUS(msv_alloc_run_warm(&a, tau, prev, R(0.05), start, 0u, &w2, &o2), MSV_OK);
        CHECK(memcmp(&o1, &o2, sizeof o1) == 0);
        CHECK(w1.lo_set == w2.lo_set && w1.hi_set == w2.hi_set);
        CHECK(o1.capped == 0 && o1.capped == o2.capped);
        memcpy(prev, o1.thrust, sizeof prev);
    }
    CHECK((w1.lo_set | w1.hi_set) != 0u);
    for (i = 0; i < 2u; ++i) {
        const msv_alloc_warm keep = w1;
        memcpy(start, prev, sizeof start);
        (i == 0u ? prev : start)[3] = (msv_real)NAN;
        memset(&o1, 0xA5, sizeof o1);
        CHECK_STATUS(msv_alloc_run_warm(&a, tau, prev, R(0.05), start, 0u, &w1, &o1),
                     MSV_E_NONFINITE);
        CHECK(memcmp(&o1, &zero, sizeof o1) == 0);
        CHECK(w1.lo_set == keep.lo_set && w1.hi_set == keep.hi_set);
        prev[3] = start[3] = R(0);
    }
    /* the fast path writes thrust and wrench; the masks and counts come back zero */
    memset(&o1, 0xA5, sizeof o1);
    CHECK_STATUS(msv_alloc_run(&a, small, &o1), MSV_OK);
    CHECK(o1.sat_mask == 0u && o1.axis_limited == 0u && o1.iterations == 0u && o1.capped == 0);
    for (i = a.n; i < MSV_MAX_THRUSTERS; ++i) {
        CHECK(o1.thrust[i] == R(0));
    }
    CHECK(fabs((double)o1.tau_achieved[0] - 10.0) < 1e-3);
    /* a refused call: all of it zero */
    memset(&o1, 0xA5, sizeof o1);
    CHECK_STATUS(msv_alloc_run_rate(&a, small, prev, R(0), &o1), MSV_E_DT);
    CHECK(memcmp(&o1, &zero, sizeof o1) == 0);
}

/* the controller keeps its working set, and drops it where it no longer applies */
static void test_ctrl_warm(void)
{
    msv_ctrl_config cfg;
    msv_ctrl c;
    msv_ctrl_input in;
    msv_ctrl_output out;
    unsigned k;
    CHECK_STATUS(msv_ctrl_config_default(&cfg), MSV_OK);
    test_vehicle(&cfg.vehicle);
    cfg.vehicle.use_limits = 1;
    CHECK_STATUS(msv_ctrl_init(&c, &cfg), MSV_OK);
    memset(&in, 0, sizeof in);
    /* far from the reference: every allocation saturates */
    in.eta_r[0] = R(50);
    in.eta_r[2] = R(-20);
    in.eta_r[4] = R(0.3);
    for (k = 0; k < 5u; ++k) {
        CHECK_STATUS(msv_ctrl_step(&c, &in, &out), MSV_OK);
        CHECK(out.sat_mask != 0u);
        CHECK((c.alloc_warm.lo_set | c.alloc_warm.hi_set) != 0u);
    }
    {
        /* a refused fault mask (a thruster beyond n) changes nothing, the set included */
        const msv_alloc_warm kept = c.alloc_warm;
        CHECK(msv_ctrl_set_faults(&c, 1u << TV_N_THRUSTERS, NULL) != MSV_OK);
        CHECK(c.alloc_warm.lo_set == kept.lo_set && c.alloc_warm.hi_set == kept.hi_set);
    }
    CHECK_STATUS(msv_ctrl_set_faults(&c, 1u, NULL), MSV_OK);
    CHECK(c.alloc_warm.lo_set == 0u && c.alloc_warm.hi_set == 0u);
    CHECK_STATUS(msv_ctrl_step(&c, &in, &out), MSV_OK);
    CHECK((c.alloc_warm.lo_set | c.alloc_warm.hi_set) != 0u);
    CHECK(((c.alloc_warm.lo_set | c.alloc_warm.hi_set) & 1u) == 0u);
    CHECK_STATUS(msv_ctrl_reset(&c), MSV_OK);
    CHECK(c.alloc_warm.lo_set == 0u && c.alloc_warm.hi_set == 0u);
}

int main(void)
{
    test_warm_sequence(0.0, 0u);
    test_warm_sequence(0.0, 3u);
    test_warm_sequence(4000.0, 0u);
    test_warm_bad_hints();
    test_warm_budget();
    test_warm_api();
    test_warm_two_arrays();
    test_ctrl_warm();
    return check_report("test_alloc_warm");
}
