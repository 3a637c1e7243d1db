/*
 * The lean path's least-norm level at degenerate vertices, where its KKT test is the
 * non-negative least squares the general solver uses too (kkt_residual in alloc.c): the
 * one-level allocator against the two-level one, as in test_alloc_lean.c (the same case
 * generator), on the cases where a step along the NNLS residual's descent direction loses
 * the wrench beyond its rounding and is undone (the level ends at the last good point).
 * Found with a marker harness over 4 x 20,000 cases of the generator (amplitudes 1, 1.5,
 * 2.5, 5; double build) after the lean path moved to kkt_residual: 4 cases take that path,
 * none a descent direction blocked at once. The sweep of test_alloc_lean.c takes the NNLS
 * itself (about one case in ten).
 */
#include "check.h"
#include "test_vehicle.h"

static double urand(unsigned *seed)
{
    *seed = *seed * 1103515245u + 12345u;
    return (double)(*seed >> 8) / 16777216.0;
}

/* ||S (B T - tau)||^2 in double */
static double werr2(const msv_alloc *a, const msv_real *T, const msv_real tau[6])
{
    double s = 0.0;
    unsigned i, j;
    for (j = 0; j < 6; ++j) {
        double y = 0.0;
        for (i = 0; i < a->n; ++i) {
            y += (double)a->B[j][i] * (double)T[i];
        }
        y = (double)a->wrench_weight[j] * (y - (double)tau[j]);
        s += y * y;
    }
    return s;
}

/* sum W T^2 */
static double tnorm2(const msv_alloc *a, const msv_real *T)
{
    double s = 0.0;
    unsigned i;
    for (i = 0; i < a->n; ++i) {
        s += (double)a->weight[i] * (double)T[i] * (double)T[i];
    }
    return s;
}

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
    msv_real tau[6];
    double lim = 300.0 + 700.0 * urand(&seed), tmax = 0.0, wmax = 0.0;
    test_vehicle(&v);
    v.use_limits = 1;
    (void)msv_alloc_config_default(&cfg);
    for (i = 0; i < v.n_thrusters; ++i) {
        v.thrust_max[i] = R(lim * (0.8 + 0.4 * urand(&seed)));
        v.thrust_min[i] = urand(&seed) < 0.1 ? R(0) : R(-lim * (0.8 + 0.4 * urand(&seed)));
        if (urand(&seed) < 0.3) {
            cfg.weight[i] = R(0.3 + 3.0 * urand(&seed));
        }
        tmax = (double)v.thrust_max[i] > tmax ? (double)v.thrust_max[i] : tmax;
    }
    for (j = 0; j < 6; ++j) {
        if (urand(&seed) < 0.3) {
            cfg.wrench_weight[j] = R(0.2 + 5.0 * urand(&seed));
        }
        tau[j] = R(amp * lim * (2.0 * urand(&seed) - 1.0));
        wmax = fabs((double)tau[j]) > wmax ? fabs((double)tau[j]) : wmax;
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
    for (i = 0; i < v.n_thrusters; ++i) {
        const double lo = (faults & (1u << i)) ? 0.0 : (double)v.thrust_min[i];
        const double hi = (faults & (1u << i)) ? 0.0 : (double)v.thrust_max[i];
        CHECK((double)o1.thrust[i] >= lo && (double)o1.thrust[i] <= hi);
    }
    {
        /* the wrench scale and the rounding of a solve in this precision (the Grams'
         * condition: weights and wrench weights spread the columns and rows) */
        const double e1 = werr2(&one, o1.thrust, tau), e2 = werr2(&one, o2.thrust, tau);
        const double scale = wmax + tmax, tol = 1e4 * TEST_EPS * scale;
        if (e2 <= tol * tol) {
            /* attainable: both reach it, and the least-norm thrusts agree */
            ++st->attained;
            CHECK(e1 <= 4.0 * tol * tol);
            CHECK(tnorm2(&one, o1.thrust) <= tnorm2(&one, o2.thrust) + 2.0 * tol * tmax * 8.0);
            for (i = 0; i < v.n_thrusters; ++i) {
                CHECK_NEAR(o1.thrust[i], o2.thrust[i], 1e2 * tol);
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
                const double lo = (faults & (1u << i)) ? 0.0 : (double)v.thrust_min[i];
                const double hi = (faults & (1u << i)) ? 0.0 : (double)v.thrust_max[i];
                const double t = (double)of.thrust[i];
                of.thrust[i] = R(t > hi ? hi : (t < lo ? lo : t));
            }
            CHECK(e1 <= werr2(&one, of.thrust, tau) * (1.0 + 1e4 * TEST_EPS) + tol * tol);
        }
    }
}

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

int main(void)
{
    test_kkt_step_undone();
    return check_report("test_alloc_kkt");
}
