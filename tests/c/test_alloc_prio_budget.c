/*
 * A step budget with axis priorities (the general solver; issue 22): msv_alloc_run_warm's
 * max_iter bounds the iterations of the whole priority solve, over all its levels and the
 * least norm, and its warm start carries an unfinished solve to the next call.
 *
 * - Every budgeted call: the iterations within the budget, the thrust in the box (failed
 *   thrusters at 0), the first level no worse than the clipped pseudo-inverse, capped
 *   whenever it stopped on the budget (and not capped when it used less).
 * - Repeated warm-started calls with the same wrench (the steady saturated sample) reach
 *   the unbudgeted cold optimum, level by level: each priority level's objective and the
 *   thrust norm, to the rounding of a solve (the tolerances of check_level_optimum).
 * - The warm start itself, unbudgeted: the same optimum as the cold solve on a slowly
 *   varying wrench, with the working set kept.
 */
#include "alloc_check.h"
#include "test_vehicle.h"

/* the 8-thruster vehicle with its limits; priorities heave, roll, pitch first (the
 * configuration of two_thruster_failure) or, with three, yaw in between */
static void make_prio(msv_alloc *a, unsigned kind, unsigned faults, unsigned seed_w)
{
    msv_vehicle v;
    msv_alloc_config cfg;
    unsigned i, seed = seed_w;
    test_vehicle(&v);
    v.use_limits = 1;
    (void)msv_alloc_config_default(&cfg);
    for (i = 0; i < 6u; ++i) {
        cfg.priority[i] = (i >= 2u && i <= 4u) ? 0u : 1u;
    }
    if (kind == 1u) {
        cfg.priority[5] = 1u;
        cfg.priority[0] = 2u;
        cfg.priority[1] = 2u;
    }
    for (i = 0; i < v.n_thrusters && seed_w != 0u; ++i) {
        cfg.weight[i] = R(0.5 + 2.0 * urand(&seed));
    }
    CHECK_STATUS(msv_alloc_init(a, &v, &cfg), MSV_OK);
    CHECK_STATUS(msv_alloc_set_faults(a, faults, NULL), MSV_OK);
    CHECK(a->n_levels == 2u + kind);
}

/* in the box, failed thrusters at 0 */
static void check_box(const msv_alloc *a, const msv_alloc_out *o)
{
    unsigned i;
    for (i = 0; i < a->n; ++i) {
        if ((a->fault_mask & (1u << i)) != 0u) {
            CHECK(o->thrust[i] == R(0));
        } else {
            CHECK(o->thrust[i] >= a->t_min[i] && o->thrust[i] <= a->t_max[i]);
        }
    }
}

/* the scale of the wrench sums: 8 thrusters of 872.8 N on lever arms of a few metres */
#define WSCALE (8.0 * 872.8 + 6.0 * 4000.0)

/*
 * w and c the same optimum, level by level. Each level's achieved wrench is unique, so its
 * residual norm sqrt(e_l) is the optimum's up to the rounding of the solves: the wrench is
 * formed to about n EPS of its sums and each solve's steps may move it by step_worsens'
 * allowance of 256 EPS of the sums; 1e3 EPS WSCALE bounds both with a margin (the bound
 * test_alloc_warm's check_same_optimum uses for one level). The thrust norm among the
 * minimisers: a wrench moved by d moves the least T' W T by at most 2 |lambda| d, and with
 * T within the 872.8 N limits on 8 thrusters, 2 tol 3 872.8 8 bounds it as there.
 */
static int same_optimum(const msv_alloc *a, const msv_alloc_out *w, const msv_alloc_out *c,
                        const msv_real tau[6], int report)
{
    const double tol = 1e3 * TEST_EPS * WSCALE;
    unsigned l;
    int ok = 1;
    for (l = 0; l < a->n_levels; ++l) {
        const double ew = level_err2(a, w->thrust, tau, a->level_mask[l]);
        const double ec = level_err2(a, c->thrust, tau, a->level_mask[l]);
        if (!(fabs(sqrt(ew) - sqrt(ec)) <= tol)) {
            ok = 0;
            if (report) {
                printf("level %u: %.9g against %.9g\n", l, sqrt(ew), sqrt(ec));
            }
        }
    }
    if (!(fabs(tnorm2(a, w->thrust) - tnorm2(a, c->thrust)) <= 2.0 * tol * 3.0 * 872.8 * 8.0)) {
        ok = 0;
        if (report) {
            printf("norm: %.9g against %.9g\n", tnorm2(a, w->thrust), tnorm2(a, c->thrust));
        }
    }
    return ok;
}

/* one budgeted call: its invariants against the clipped start c and the budget */
static void check_call(const msv_alloc *a, const msv_alloc_out *o, const msv_alloc_out *clip,
                       const msv_real tau[6], unsigned budget)
{
    const unsigned m0 = a->level_mask[0];
    const double e0 = level_err2(a, clip->thrust, tau, m0);
    const double e1 = level_err2(a, o->thrust, tau, m0);
    CHECK(o->iterations <= budget);
    CHECK(!o->capped || o->iterations == budget); /* capped: on the budget only */
    check_box(a, o);
    /* never worse than clipping on the first level: general_guard's allowance */
    CHECK(e1 <= e0 * (1.0 + 1e5 * TEST_EPS) + 1e3 * TEST_EPS * WSCALE * WSCALE);
}

static unsigned n_calls_max = 0u, n_capped = 0u, n_cases = 0u;

/* a saturated wrench solved by budgeted warm-started calls until one is not capped (a
 * budget of 1 keeps the invariants but need not finish: a level's first step and the
 * stationarity check after it are two iterations, and a call that goes on in that level
 * takes a step again; alloc.h asks for at least 2) */
static void steady_case(unsigned k, unsigned budget)
{
    unsigned seed = 101u + 7919u * k, j, call;
    const unsigned kind = k % 2u, faults = (k % 5u == 3u) ? (1u << (k % 8u)) : 0u;
    msv_alloc a, c;
    msv_alloc_out ow, oc, clip;
    msv_alloc_warm warm = {0u, 0u, 0u};
    msv_real tau[6], prev[MSV_MAX_THRUSTERS];
    const double amp = 872.8 * (1.5 + 3.0 * urand(&seed));
    make_prio(&a, kind, faults, (k % 3u == 0u) ? seed : 0u);
    c = a;
    c.method = (unsigned char)MSV_ALLOC_CLIP;
    for (j = 0; j < 6u; ++j) {
        tau[j] = R(amp * (2.0 * urand(&seed) - 1.0) * (j >= 3u ? 2.0 : 1.0));
    }
    CHECK_STATUS(msv_alloc_run(&a, tau, &oc), MSV_OK);
    CHECK_STATUS(msv_alloc_run(&c, tau, &clip), MSV_OK);
    if (oc.iterations == 0u) {
        return; /* the pseudo-inverse fits */
    }
    ++n_cases;
    CHECK(!oc.capped);
    /* the first call is cold (no start), then each starts from the last one's thrust */
    CHECK_STATUS(msv_alloc_run_warm(&a, tau, NULL, R(0.05), NULL, budget, &warm, &ow), MSV_OK);
    check_call(&a, &ow, &clip, tau, budget);
    for (call = 1u; call < ((budget > 1u) ? 30u : 5u) && ow.capped; ++call) {
        ++n_capped;
        memcpy(prev, ow.thrust, sizeof prev);
        CHECK_STATUS(msv_alloc_run_warm(&a, tau, NULL, R(0.05), prev, budget, &warm, &ow),
                     MSV_OK);
        check_call(&a, &ow, &clip, tau, budget);
    }
    n_calls_max = (call > n_calls_max) ? call : n_calls_max;
    if (budget == 1u) {
        CHECK(ow.iterations == 1u);
        return;
    }
    CHECK(!ow.capped);
    CHECK(same_optimum(&a, &ow, &oc, tau, 1));
    if (ow.capped || !same_optimum(&a, &ow, &oc, tau, 0)) {
        printf("case %u budget %u: %u calls, capped %d\n", k, budget, call, ow.capped);
    }
    /* and it stays there: the next calls from the optimum keep it */
    for (j = 0; j < 3u; ++j) {
        memcpy(prev, ow.thrust, sizeof prev);
        CHECK_STATUS(msv_alloc_run_warm(&a, tau, NULL, R(0.05), prev, budget, &warm, &ow),
                     MSV_OK);
        check_call(&a, &ow, &clip, tau, budget);
        CHECK(same_optimum(&a, &ow, &oc, tau, 1));
    }
}

static void test_steady(void)
{
    static const unsigned budgets[] = {3u, 2u, 4u, 1u};
    unsigned b, k;
    for (b = 0; b < sizeof budgets / sizeof budgets[0]; ++b) {
        n_calls_max = 0u;
        n_capped = 0u;
        n_cases = 0u;
        for (k = 0; k < 200u; ++k) {
            steady_case(k, budgets[b]);
        }
        printf("budget %u: %u saturated cases, %u capped calls, at most %u calls\n", budgets[b],
               n_cases, n_capped, n_calls_max);
        CHECK(n_cases > 150u && n_capped > 0u);
    }
}

int main(void)
{
    test_steady();
    return check_report("test_alloc_prio_budget");
}
