/*
 * The lean path's shortcuts of the steady saturated sample (docs/allocation.md, "Iteration
 * bound and cost"): lean_level's first residual is the one the warm start's choice computed,
 * and lean_norm starts from the residual and rounding scale of lean_level's last iteration
 * when that was a stationarity test after a full step. Neither may change the optimum:
 *
 * - A fixed point: the cold optimum and its working set given back as the warm start, for
 *   the same wrench: the same optimum, in at most one iteration per level plus the
 *   degenerate vertex's test (the start is optimal).
 * - A saturated wrench held with a small random walk (the current step of the scenario,
 *   stern thrusters at their limit): every warm solve is the cold optimum, and most end
 *   the first level with a stationarity test after a full step (the shortcut's case).
 */
#include "alloc_check.h"
#include "test_vehicle.h"

/* the cold and the warm result are the same optimum: the wrench error (unique) to the
 * rounding of a solve (1e3 EPS of the largest wrench the box gives), and the thrust norm
 * among its minimisers (its rounding times the thrust scale) */
static void check_same_optimum(const msv_alloc *a, const msv_alloc_out *w, const msv_alloc_out *c,
                               const msv_real tau[6])
{
    const double scale = 8.0 * 872.8 + 6.0 * 4000.0, tol = 1e3 * TEST_EPS * scale;
    const double ew = werr2(a, w->thrust, tau), ec = werr2(a, c->thrust, tau);
    const double nw = tnorm2(a, w->thrust), nc = tnorm2(a, c->thrust);
    unsigned i;
    CHECK(fabs(sqrt(ew) - sqrt(ec)) <= tol);
    CHECK(fabs(nw - nc) <= 2.0 * tol * 3.0 * 872.8 * 8.0);
    for (i = 0; i < a->n; ++i) {
        CHECK(w->thrust[i] >= a->t_min[i] && w->thrust[i] <= a->t_max[i]);
    }
}

static void make_alloc(msv_alloc *a)
{
    msv_vehicle v;
    test_vehicle(&v);
    v.use_limits = 1;
    CHECK_STATUS(msv_alloc_init(a, &v, NULL), MSV_OK);
}

/* the cold optimum given back as the warm start: the same optimum at once */
static void test_fixed_point(void)
{
    msv_alloc a;
    unsigned seed = 3u, k, j, saturated = 0u;
    make_alloc(&a);
    for (k = 0; k < 300u; ++k) {
        msv_alloc_out oc, ow;
        msv_alloc_warm warm = {0u, 0u, 0u};
        msv_real tau[6];
        for (j = 0; j < 6; ++j) {
            tau[j] = R(4.0 * 872.8 * (2.0 * urand(&seed) - 1.0));
        }
        /* the cold solve through the warm entry: its working set */
        CHECK_STATUS(msv_alloc_run_warm(&a, tau, NULL, R(0.05), NULL, 0u, &warm, &oc), MSV_OK);
        if (oc.iterations == 0u) {
            continue;
        }
        ++saturated;
        CHECK_STATUS(msv_alloc_run_warm(&a, tau, NULL, R(0.05), oc.thrust, 0u, &warm, &ow),
                     MSV_OK);
        CHECK(!ow.capped);
        check_same_optimum(&a, &ow, &oc, tau);
        /* one iteration per level (the start is stationary), one more when the least-norm
         * level's degenerate vertex takes the non-negative least squares */
        CHECK(ow.iterations <= 3u);
    }
    CHECK(saturated > 250u);
}

/* a saturated wrench (surge beyond what the box gives, the rest small) held with a small
 * random walk, warm-started from the last result */
static void test_steady_saturated(void)
{
    msv_alloc a;
    msv_alloc_warm warm = {0u, 0u, 0u};
    msv_real tau[6] = {R(4000), R(100), R(-300), R(0), R(-200), R(50)};
    msv_real prev[MSV_MAX_THRUSTERS] = {0};
    unsigned seed = 11u, k, j, its_w = 0u, its_c = 0u;
    make_alloc(&a);
    for (k = 0; k < 300u; ++k) {
        msv_alloc_out oc, ow;
        for (j = 0; j < 6; ++j) {
            tau[j] = R((double)tau[j] + 5.0 * (2.0 * urand(&seed) - 1.0));
        }
        CHECK_STATUS(msv_alloc_run(&a, tau, &oc), MSV_OK);
        CHECK_STATUS(msv_alloc_run_warm(&a, tau, NULL, R(0.05), prev, 0u, &warm, &ow), MSV_OK);
        CHECK(!ow.capped && !oc.capped && oc.iterations > 0u);
        check_same_optimum(&a, &ow, &oc, tau);
        its_w += ow.iterations;
        its_c += oc.iterations;
        memcpy(prev, ow.thrust, sizeof prev);
    }
    printf("steady saturated: iterations warm %u cold %u\n", its_w, its_c);
    CHECK(its_w < its_c);
}

int main(void)
{
    test_fixed_point();
    test_steady_saturated();
    return check_report("test_alloc_cost");
}
