/*
 * The full wrench weighting (msv_alloc_config.wrench_matrix: a symmetric positive-definite
 * 6 x 6 S, the objective ||S (B T - tau)||^2) and the direction-preserving method
 * (MSV_ALLOC_SCALE): their checks, their optimum judged by exact enumeration, the wrench
 * and lost directions in the vehicle's own units, and the scaled pseudo-inverse.
 */
#include <math.h>
#include <string.h>

#include "alloc_check.h"
#include "alloc_exact.h"
#include "check.h"
#include "test_vehicle.h"

/* S = M^-1 of the test vehicle, divided by its largest diagonal entry (what the Python
 * layer's wrench_weights = "acceleration" passes), symmetric to the bit */
static void accel_weight(msv_real S[6][6])
{
    double M[6][6], A[6][12], dmax = 0.0;
    unsigned i, j, k;
    tv_mass_matrix(M);
    for (i = 0; i < 6u; ++i) {
        for (j = 0; j < 12u; ++j) {
            A[i][j] = (j < 6u) ? M[i][j] : (j - 6u == i ? 1.0 : 0.0);
        }
    }
    /* Gauss-Jordan (M is symmetric positive definite: no pivoting needed) */
    for (k = 0; k < 6u; ++k) {
        const double p = A[k][k];
        for (j = 0; j < 12u; ++j) {
            A[k][j] /= p;
        }
        for (i = 0; i < 6u; ++i) {
            if (i != k) {
                const double f = A[i][k];
                for (j = 0; j < 12u; ++j) {
                    A[i][j] -= f * A[k][j];
                }
            }
        }
    }
    for (i = 0; i < 6u; ++i) {
        dmax = fmax(dmax, A[i][6u + i]);
    }
    for (i = 0; i < 6u; ++i) {
        for (j = 0; j < 6u; ++j) {
            S[i][j] = R(0.5 * (A[i][6u + j] + A[j][6u + i]) / dmax);
        }
    }
}

/* a random symmetric positive-definite S = Q diag(d) Q' (Q from Gram-Schmidt), condition
 * number at most 30 */
static void random_spd(test_rng *g, msv_real S[6][6])
{
    double Q[6][6], d[6];
    unsigned i, j, k;
    for (i = 0; i < 6u; ++i) {
        for (k = 0; k < 6u; ++k) {
            Q[i][k] = test_uniform(g, -1.0, 1.0);
        }
        for (j = 0; j < i; ++j) {
            double p = 0.0;
            for (k = 0; k < 6u; ++k) {
                p += Q[i][k] * Q[j][k];
            }
            for (k = 0; k < 6u; ++k) {
                Q[i][k] -= p * Q[j][k];
            }
        }
        {
            double nrm = 0.0;
            for (k = 0; k < 6u; ++k) {
                nrm += Q[i][k] * Q[i][k];
            }
            for (k = 0; k < 6u; ++k) {
                Q[i][k] /= sqrt(nrm);
            }
        }
        d[i] = test_uniform(g, 1.0 / 30.0, 1.0);
    }
    for (i = 0; i < 6u; ++i) {
        for (j = i; j < 6u; ++j) {
            double s = 0.0;
            for (k = 0; k < 6u; ++k) {
                s += Q[k][i] * d[k] * Q[k][j];
            }
            S[i][j] = R(s);
            S[j][i] = R(s);
        }
    }
}

/* cfg's full S: a copy of S kept here (the config holds a pointer, read by init only) */
static msv_real cfg_S[36];
static void set_matrix(msv_alloc_config *cfg, msv_real S[6][6])
{
    memcpy(cfg_S, S, sizeof cfg_S);
    cfg->wrench_matrix = cfg_S;
}

/* y = U x, U the allocator's packed factor (the wrench the solve runs on) */
static void weigh(const msv_alloc *a, const msv_real x[6], msv_real y[6])
{
    static const unsigned row[6] = {0u, 6u, 11u, 15u, 18u, 20u};
    unsigned j, k;
    for (j = 0; j < 6u; ++j) {
        msv_real s = R(0);
        for (k = j; k < 6u; ++k) {
            s += a->wrench_factor[row[j] + (k - j)] * x[k];
        }
        y[j] = s;
    }
}

/* the checks of init: every refusal leaves *a as it was */
static void test_checks(void)
{
    msv_vehicle v;
    msv_alloc a, a0;
    msv_alloc_config cfg;
    msv_ctrl_config cc;
    msv_ctrl c;
    msv_real S[6][6];
    test_vehicle(&v);
    v.use_limits = 1;
    accel_weight(S);
    memset(&a, 0x5A, sizeof a);
    memcpy(&a0, &a, sizeof a);
    (void)msv_alloc_config_default(&cfg);
    set_matrix(&cfg, S);
    cfg_S[6 * 1 + 4] = S[1][4] + R(1e-3); /* not symmetric */
    CHECK_STATUS(msv_alloc_init(&a, &v, &cfg), MSV_E_PARAM);
    set_matrix(&cfg, S);
    cfg_S[6 * 2 + 2] = R(NAN);
    CHECK_STATUS(msv_alloc_init(&a, &v, &cfg), MSV_E_NONFINITE);
    set_matrix(&cfg, S);
    cfg_S[5] = R(INFINITY);
    cfg_S[30] = R(INFINITY);
    CHECK_STATUS(msv_alloc_init(&a, &v, &cfg), MSV_E_NONFINITE);
    set_matrix(&cfg, S);
    cfg_S[6 * 3 + 3] = -S[3][3]; /* symmetric, regular, not definite */
    CHECK_STATUS(msv_alloc_init(&a, &v, &cfg), MSV_E_PARAM);
    set_matrix(&cfg, S);
    cfg_S[4] = S[0][0]; /* |S04| = sqrt(S00 S44) or more: singular or worse */
    cfg_S[24] = S[0][0];
    CHECK_STATUS(msv_alloc_init(&a, &v, &cfg), MSV_E_PARAM);
    set_matrix(&cfg, S);
    cfg.wrench_weight[2] = R(2); /* a diagonal S beside the full one */
    CHECK_STATUS(msv_alloc_init(&a, &v, &cfg), MSV_E_PARAM);
    (void)msv_alloc_config_default(&cfg);
    set_matrix(&cfg, S);
    cfg.priority[2] = 1u; /* priorities are per axis; a full S mixes them */
    CHECK_STATUS(msv_alloc_init(&a, &v, &cfg), MSV_E_PARAM);
    CHECK(memcmp(&a, &a0, sizeof a) == 0);
    (void)msv_alloc_config_default(&cfg);
    set_matrix(&cfg, S);
    CHECK_STATUS(msv_alloc_init(&a, &v, &cfg), MSV_OK);
    CHECK(a.wrench_full == 1u);
    (void)msv_alloc_config_default(&cfg);
    CHECK_STATUS(msv_alloc_init(&a, &v, &cfg), MSV_OK);
    CHECK(a.wrench_full == 0u); /* all zero: the diagonal S */

    /* the controller passes its wrench_matrix on, with the allocator's checks */
    (void)msv_ctrl_config_default(&cc);
    cc.vehicle = v;
    memcpy(cc.wrench_matrix, S, sizeof cc.wrench_matrix);
    cc.wrench_matrix[1][0] = -S[1][0] + R(1);
    CHECK_STATUS(msv_ctrl_init(&c, &cc), MSV_E_PARAM);
    memcpy(cc.wrench_matrix, S, sizeof cc.wrench_matrix);
    CHECK_STATUS(msv_ctrl_init(&c, &cc), MSV_OK);
    CHECK(c.alloc.wrench_full == 1u);
}

/*
 * The optimum with a full S, judged by exact enumeration on the problem the solver runs
 * (U B, U tau: ||U r|| = ||S r||), for S = M^-1 and random S, random saturated wrenches,
 * 0 to 2 failed thrusters; the achieved wrench is B T in the vehicle's units (the
 * back-substitution's rounding: EPS times the sums' scale times the condition of U, at
 * most sqrt(30) here, and 64 for the products' and the solve's sums); the objective never
 * above the diagonal S = I solution's, measured with S.
 */
static void test_full_optimum(void)
{
    msv_vehicle v;
    msv_alloc a, ai;
    msv_alloc_config cfg;
    msv_alloc_out o, oi;
    msv_real S[6][6], B[6][MSV_MAX_THRUSTERS];
    test_rng g = {20u};
    unsigned k, i, j, certified = 0u, cases = 0u;
    test_vehicle(&v);
    v.use_limits = 1;
    (void)msv_thruster_matrix(&v, B);
    for (k = 0; k < 240u; ++k) {
        msv_real tau[6], tw[6], lo[MSV_MAX_THRUSTERS], hi[MSV_MAX_THRUSTERS];
        unsigned faults = 0u;
        double scale = 0.0, e_full = 0.0, e_id = 0.0;
        if (k % 40u == 0u) {
            if (k == 0u) {
                accel_weight(S);
            } else {
                random_spd(&g, S);
            }
        }
        (void)msv_alloc_config_default(&cfg);
        set_matrix(&cfg, S);
        CHECK_STATUS(msv_alloc_init(&a, &v, &cfg), MSV_OK);
        CHECK_STATUS(msv_alloc_init(&ai, &v, NULL), MSV_OK);
        if (k % 3u == 1u) {
            faults = 1u << (k % 8u);
        } else if (k % 3u == 2u) {
            faults = (1u << 6) | (1u << 7); /* the lateral pair: rank 5 */
        }
        CHECK_STATUS(msv_alloc_set_faults(&a, faults, NULL), MSV_OK);
        CHECK_STATUS(msv_alloc_set_faults(&ai, faults, NULL), MSV_OK);
        test_fill(&g, tau, 6u, -3000.0, 3000.0);
        CHECK_STATUS(msv_alloc_run(&a, tau, &o), MSV_OK);
        CHECK_STATUS(msv_alloc_run(&ai, tau, &oi), MSV_OK);
        for (i = 0; i < a.n; ++i) {
            const int failed = (faults >> i) & 1u;
            lo[i] = failed ? R(0) : v.thrust_min[i];
            hi[i] = failed ? R(0) : v.thrust_max[i];
            CHECK(o.thrust[i] >= lo[i] && o.thrust[i] <= hi[i]);
        }
        weigh(&a, tau, tw);
        if (k % EXACT_STRIDE == 0u) {
            ++cases;
            certified += (unsigned)exact_sweep_ok(&a, &o, tw, lo, hi, "full S", k);
        }
        for (j = 0; j < 6u; ++j) {
            double s = 0.0, sa = 0.0, ra = 0.0, ri = 0.0;
            for (i = 0; i < a.n; ++i) {
                s += (double)B[j][i] * (double)o.thrust[i];
                sa += fabs((double)B[j][i] * (double)o.thrust[i]);
            }
            scale = fmax(scale, sa);
            CHECK_NEAR(o.tau_achieved[j], s, 64.0 * sqrt(30.0) * TEST_EPS * (sa + 1.0) * 6.0);
            for (i = 0; i < 6u; ++i) {
                double bi = 0.0;
                unsigned t;
                for (t = 0; t < a.n; ++t) {
                    bi += (double)B[i][t] * (double)oi.thrust[t];
                }
                ra += (double)S[j][i] * ((double)o.tau_achieved[i] - (double)tau[i]);
                ri += (double)S[j][i] * (bi - (double)tau[i]);
            }
            e_full += ra * ra;
            e_id += ri * ri;
        }
        /* the full-S optimum is the least of its own objective: never above S = I's answer
         * beyond the solver's rounding (relative 1e3 EPS of the objective) */
        CHECK(e_full <= e_id * (1.0 + 1e3 * TEST_EPS) + 1e3 * TEST_EPS * scale * scale);
        {
            msv_real w[6];
            CHECK_STATUS(msv_alloc_wrench(&a, o.thrust, w), MSV_OK);
            for (j = 0; j < 6u; ++j) {
                CHECK_NEAR(w[j], o.tau_achieved[j], 64.0 * TEST_EPS * (scale + 1.0));
            }
        }
    }
    CHECK(certified == cases);
}

/*
 * What does not depend on S: the unconstrained answer with all thrusters (B_W^+ tau, for
 * any regular S: (S B)^+ S = B^+ when B has full row rank), and the lost directions of a
 * fault set (the left null space of B_h). The directions are compared as projectors.
 */
static void test_what_s_does_not_change(void)
{
    msv_vehicle v;
    msv_alloc a, ai;
    msv_alloc_config cfg;
    msv_alloc_out o, oi;
    msv_real S[6][6], d[6][6], di[6][6];
    msv_real tau[6] = {R(300), R(-200), R(150), R(80), R(-120), R(60)};
    unsigned count, counti, i, j, c;
    test_vehicle(&v);
    v.use_limits = 1;
    accel_weight(S);
    (void)msv_alloc_config_default(&cfg);
    set_matrix(&cfg, S);
    CHECK_STATUS(msv_alloc_init(&a, &v, &cfg), MSV_OK);
    CHECK_STATUS(msv_alloc_init(&ai, &v, NULL), MSV_OK);
    CHECK_STATUS(msv_alloc_run(&a, tau, &o), MSV_OK);
    CHECK_STATUS(msv_alloc_run(&ai, tau, &oi), MSV_OK);
    CHECK(o.iterations == 0u && o.sat_mask == 0u && o.axis_limited == 0u);
    for (i = 0; i < a.n; ++i) {
        /* the pseudo-inverses of U B and B agree to the Gram's condition times EPS: 1e4 */
        CHECK_NEAR(o.thrust[i], oi.thrust[i], 1e4 * TEST_EPS * 400.0);
    }
    for (j = 0; j < 6u; ++j) {
        CHECK_NEAR(o.tau_achieved[j], tau[j], 1e4 * TEST_EPS * 400.0);
    }
    CHECK_STATUS(msv_alloc_set_faults(&a, (1u << 6) | (1u << 7), NULL), MSV_OK);
    CHECK_STATUS(msv_alloc_set_faults(&ai, (1u << 6) | (1u << 7), NULL), MSV_OK);
    CHECK(a.rank == ai.rank && a.rank == 5u);
    CHECK(a.lost_axis_mask == ai.lost_axis_mask);
    CHECK_STATUS(msv_alloc_lost_dirs(&a, d, &count), MSV_OK);
    CHECK_STATUS(msv_alloc_lost_dirs(&ai, di, &counti), MSV_OK);
    CHECK(count == counti && count == 1u);
    for (i = 0; i < 6u; ++i) {
        for (j = 0; j < 6u; ++j) {
            double p = 0.0, pi = 0.0;
            for (c = 0; c < count; ++c) {
                p += (double)d[c][i] * (double)d[c][j];
                pi += (double)di[c][i] * (double)di[c][j];
            }
            CHECK_NEAR(p, pi, 1e4 * TEST_EPS);
        }
    }
    for (c = count; c < 6u; ++c) {
        for (j = 0; j < 6u; ++j) {
            CHECK(d[c][j] == R(0));
        }
    }
}

/*
 * MSV_ALLOC_SCALE: inside the box the pseudo-inverse (the optimal method's fast path, bit
 * for bit); beyond it s P with s in [0, 1], feasible, the achieved wrench s tau (the
 * direction kept: B P = tau with all thrusters), at least one thruster on the bound that
 * sets s, and s the largest: (1 + 1e3 EPS) s P leaves the box. With faults (rank kept) the
 * same; with rate windows that exclude 0 and no fitting s, the clipped pseudo-inverse.
 */
static void test_scale(void)
{
    msv_vehicle v;
    msv_alloc a, ao, ac;
    msv_alloc_config cfg;
    msv_alloc_out o, oo;
    test_rng g = {7u};
    unsigned k, i, j;
    test_vehicle(&v);
    v.use_limits = 1;
    (void)msv_alloc_config_default(&cfg);
    cfg.method = MSV_ALLOC_SCALE;
    CHECK_STATUS(msv_alloc_init(&a, &v, &cfg), MSV_OK);
    CHECK_STATUS(msv_alloc_init(&ao, &v, NULL), MSV_OK);
    for (k = 0; k < 400u; ++k) {
        msv_real tau[6], P[MSV_MAX_THRUSTERS];
        const unsigned faults = (k % 4u == 3u) ? (1u << (k % 6u)) : 0u;
        double s, tt = 0.0, st = 0.0;
        int beyond = 0, on_bound = 0;
        CHECK_STATUS(msv_alloc_set_faults(&a, faults, NULL), MSV_OK);
        CHECK_STATUS(msv_alloc_set_faults(&ao, faults, NULL), MSV_OK);
        test_fill(&g, tau, 6u, k < 40u ? -200.0 : -4000.0, k < 40u ? 200.0 : 4000.0);
        CHECK_STATUS(msv_alloc_run(&a, tau, &o), MSV_OK);
        CHECK_STATUS(msv_alloc_run(&ao, tau, &oo), MSV_OK);
        CHECK(o.iterations == 0u && o.capped == 0);
        if (oo.iterations == 0u) {
            CHECK(memcmp(o.thrust, oo.thrust, sizeof o.thrust) == 0);
            continue;
        }
        for (i = 0; i < a.n; ++i) {
            double p = 0.0;
            for (j = 0; j < 6u; ++j) {
                p += (double)a.pinv[i][j] * (double)tau[j];
            }
            P[i] = R(p);
        }
        for (j = 0; j < 6u; ++j) {
            tt += (double)tau[j] * (double)tau[j];
            st += (double)o.tau_achieved[j] * (double)tau[j];
        }
        s = st / tt;
        CHECK(s > 0.0 && s < 1.0);
        for (j = 0; j < 6u; ++j) {
            CHECK_NEAR(o.tau_achieved[j], s * (double)tau[j], 1e3 * TEST_EPS * sqrt(tt));
        }
        for (i = 0; i < a.n; ++i) {
            const double t = (double)o.thrust[i], l = (double)v.thrust_min[i],
                         h = (double)v.thrust_max[i], bt = (1.0 + 1e3 * TEST_EPS) * s * P[i];
            if (faults & (1u << i)) {
                CHECK(o.thrust[i] == R(0));
                continue;
            }
            CHECK(t >= l && t <= h);
            CHECK_NEAR(t, s * (double)P[i], 1e3 * TEST_EPS * 1e3);
            beyond |= bt > h || bt < l;
            if ((o.sat_mask >> i) & 1u) {
                on_bound |= t == l || t == h;
            }
        }
        CHECK(beyond && on_bound);
    }
    /* no s fits: every rate window around t_prev = hi excludes 0 and the wrench asks for
     * the opposite direction; the answer is the clipped pseudo-inverse */
    {
        msv_real tau[6] = {R(-2000), R(0), R(0), R(0), R(0), R(0)}, prev[MSV_MAX_THRUSTERS];
        msv_alloc_out oc;
        for (i = 0; i < MSV_MAX_THRUSTERS; ++i) {
            prev[i] = (i < v.n_thrusters) ? R(0.5) * v.thrust_max[i] : R(0);
            cfg.rate_limit[i] = (i < v.n_thrusters) ? R(100) : R(0);
        }
        cfg.method = MSV_ALLOC_SCALE;
        CHECK_STATUS(msv_alloc_init(&a, &v, &cfg), MSV_OK);
        cfg.method = MSV_ALLOC_CLIP;
        CHECK_STATUS(msv_alloc_init(&ac, &v, &cfg), MSV_OK);
        CHECK_STATUS(msv_alloc_run_rate(&a, tau, prev, R(0.05), &o), MSV_OK);
        CHECK_STATUS(msv_alloc_run_rate(&ac, tau, prev, R(0.05), &oc), MSV_OK);
        CHECK(memcmp(o.thrust, oc.thrust, sizeof o.thrust) == 0);
        CHECK(o.sat_mask == oc.sat_mask && o.sat_mask != 0u);
    }
}

/* every fault set of two or three thrusters: the same rank, lost axes and lost directions
 * (as projectors) with a full S as with S = I (two lost directions take the
 * re-orthonormalisation of lost_real) */
static void test_lost_directions_every_fault_set(void)
{
    msv_vehicle v;
    msv_alloc a, ai;
    msv_alloc_config cfg;
    msv_real S[6][6], d[6][6], di[6][6];
    unsigned m, i, j, c, count, counti, two = 0u;
    test_vehicle(&v);
    accel_weight(S);
    (void)msv_alloc_config_default(&cfg);
    set_matrix(&cfg, S);
    CHECK_STATUS(msv_alloc_init(&a, &v, &cfg), MSV_OK);
    CHECK_STATUS(msv_alloc_init(&ai, &v, NULL), MSV_OK);
    for (m = 0; m < (1u << v.n_thrusters); ++m) {
        unsigned bits = 0u, t;
        for (t = m; t != 0u; t &= t - 1u) {
            ++bits;
        }
        if (bits < 2u || bits > 3u) {
            continue;
        }
        CHECK_STATUS(msv_alloc_set_faults(&a, m, NULL), MSV_OK);
        CHECK_STATUS(msv_alloc_set_faults(&ai, m, NULL), MSV_OK);
        CHECK(a.rank == ai.rank && a.lost_axis_mask == ai.lost_axis_mask);
        CHECK_STATUS(msv_alloc_lost_dirs(&a, d, &count), MSV_OK);
        CHECK_STATUS(msv_alloc_lost_dirs(&ai, di, &counti), MSV_OK);
        CHECK(count == counti);
        two += count >= 2u;
        for (i = 0; i < 6u; ++i) {
            for (j = 0; j < 6u; ++j) {
                double p = 0.0, pi = 0.0;
                for (c = 0; c < count && c < counti; ++c) {
                    p += (double)d[c][i] * (double)d[c][j];
                    pi += (double)di[c][i] * (double)di[c][j];
                }
                /* the null space of a rank-deficient Gram: its eigenvectors' rounding, the
                 * eigen-gap (at least 3 % squared of the largest) times EPS: 1e4 EPS */
                CHECK_NEAR(p, pi, 1e4 * TEST_EPS);
            }
        }
    }
    CHECK(two > 0u);
}

int main(void)
{
    test_lost_directions_every_fault_set();
    test_checks();
    test_full_optimum();
    test_what_s_does_not_change();
    test_scale();
    return check_report("test_alloc_wrench");
}
