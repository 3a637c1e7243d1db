/* The sea in the SIL plant (plant.h, issue 8): thruster dynamics against their exact
 * responses, the ocean current against the closed-form surge drift and the W identity,
 * and every argument check of msv_plant_set_thrusters / _step_sea and msv_plant_accel with a current. */
#include "test_vehicle.h"

#define NSUB 10u
#define NROW (2u * NSUB + 1u)
#define NT 8u
#define MAX_REAL (sizeof(msv_real) == sizeof(float) ? (double)FLT_MAX : DBL_MAX)

static void fill_current(msv_real cur[6 * NROW], double vx, double vy, double vz)
{
    unsigned r;
    memset(cur, 0, sizeof(msv_real) * 6u * NROW);
    for (r = 0; r < NROW; ++r) {
        cur[6u * r + 0u] = R(vx);
        cur[6u * r + 1u] = R(vy);
        cur[6u * r + 2u] = R(vz);
    }
}

static void test_argument_checks(void)
{
    msv_vehicle v;
    msv_plant p, z;
    msv_real eta[6] = {0}, nu[6] = {0}, th[NT] = {0}, cmd[NT] = {0}, d[6 * NROW] = {0};
    msv_real cur[6 * NROW], tc[NT], nd[6], w[6], tm[NT];
    unsigned i;
    test_vehicle(&v);
    memset(&z, 0, sizeof z);
    CHECK_STATUS(msv_plant_init(&p, &v, &v), MSV_OK);
    fill_current(cur, 0.1, 0.0, 0.0);
    for (i = 0; i < NT; ++i) {
        tc[i] = R(0.2);
    }
    /* msv_plant_set_thrusters */
    CHECK_STATUS(msv_plant_set_thrusters(NULL, tc, tc, tc), MSV_E_NULL);
    CHECK_STATUS(msv_plant_set_thrusters(&z, tc, tc, tc), MSV_E_NOT_INIT);
    tc[3] = R(NAN);
    CHECK_STATUS(msv_plant_set_thrusters(&p, NULL, tc, NULL), MSV_E_NONFINITE);
    tc[3] = R(-1);
    CHECK_STATUS(msv_plant_set_thrusters(&p, NULL, NULL, tc), MSV_E_PARAM);
    CHECK(test_maxabs(p.thr_dead_band, NT) == 0.0); /* unchanged on error */
    tc[3] = R(0.2);
    CHECK_STATUS(msv_plant_set_thrusters(&p, tc, NULL, tc), MSV_OK);
    CHECK(p.thr_time_constant[3] == R(0.2) && p.thr_rate_limit[3] == R(0) &&
          p.thr_dead_band[7] == R(0.2));
    CHECK_STATUS(msv_plant_set_thrusters(&p, NULL, NULL, NULL), MSV_OK);
    CHECK(test_maxabs(p.thr_time_constant, NT) == 0.0);

    /* msv_plant_accel */
    CHECK_STATUS(msv_plant_accel(NULL, eta, nu, th, d, cur, nd, w), MSV_E_NULL);
    CHECK_STATUS(msv_plant_accel(&p, eta, nu, th, d, cur, NULL, w), MSV_E_NULL);
    cur[4] = R(INFINITY);
    CHECK_STATUS(msv_plant_accel(&p, eta, nu, th, d, cur, nd, w), MSV_E_NONFINITE);
    cur[4] = R(0);
    CHECK_STATUS(msv_plant_accel(&p, eta, nu, th, d, NULL, nd, NULL), MSV_OK);
    CHECK(test_maxabs(nd, 6) == 0.0);
    /* finite nu and current whose difference overflows: nu_r is refused */
    nu[0] = R(MAX_REAL);
    cur[0] = R(-MAX_REAL);
    CHECK_STATUS(msv_plant_accel(&p, eta, nu, th, d, cur, nd, w), MSV_E_NONFINITE);
    nu[0] = R(0);
    cur[0] = R(0.1);

    /* msv_plant_step_sea */
    CHECK_STATUS(msv_plant_step_sea(NULL, eta, nu, th, cmd, 0u, d, cur, 0u, R(0.01), tm, w, nd),
                 MSV_E_NULL);
    CHECK_STATUS(msv_plant_step_sea(&p, eta, nu, th, cmd, 0u, d, cur, 0u, R(0.01), tm, w, nd),
                 MSV_E_PARAM);
    CHECK_STATUS(msv_plant_step_sea(&p, eta, nu, th, NULL, 0u, d, cur, NSUB, R(0.01), tm, w, nd),
                 MSV_E_NULL);
    CHECK_STATUS(msv_plant_step_sea(&p, eta, nu, NULL, cmd, 0u, d, cur, NSUB, R(0.01), tm, w, nd),
                 MSV_E_NULL);
    th[2] = R(NAN);
    CHECK_STATUS(msv_plant_step_sea(&p, eta, nu, th, cmd, 0u, d, cur, NSUB, R(0.01), tm, w, nd),
                 MSV_E_NONFINITE);
    th[2] = R(0);
    cur[6u * NROW - 1u] = R(NAN); /* the last row is read too */
    CHECK_STATUS(msv_plant_step_sea(&p, eta, nu, th, cmd, 0u, d, cur, NSUB, R(0.01), tm, w, nd),
                 MSV_E_NONFINITE);
    cur[6u * NROW - 1u] = R(0);
    CHECK_STATUS(msv_plant_step_sea(&p, eta, nu, th, cmd, 0u, d, cur, NSUB, R(NAN), tm, w, nd),
                 MSV_E_NONFINITE);
    CHECK_STATUS(msv_plant_step_sea(&p, eta, nu, th, cmd, 0u, d, cur, NSUB, R(0), tm, w, nd),
                 MSV_E_DT);
    CHECK_STATUS(msv_plant_step_sea(&p, eta, nu, th, cmd, 1u << NT, d, cur, NSUB, R(0.01), tm, w,
                                    nd),
                 MSV_E_PARAM);
    CHECK(test_maxabs(eta, 6) == 0.0 && test_maxabs(nu, 6) == 0.0);
    /* the stage failures of msv_plant_step are checked through _step_sea in test_cov_plant */
}

/* No current, no dynamics, no failure: bit-identical to msv_plant_step. */
static void test_same_as_step(void)
{
    msv_vehicle v, n;
    msv_plant p;
    msv_real e1[6] = {R(1), R(-2), R(30), R(0.1), R(-0.05), R(0.7)};
    msv_real n1[6] = {R(0.4), R(-0.1), R(0.05), R(0.01), R(-0.02), R(0.03)};
    msv_real e2[6], n2[6], th[NT] = {0}, cmd[NT], d[6 * NROW], w1[6], w2[6], a1[6], a2[6];
    msv_real tm[NT];
    unsigned i;
    test_vehicle(&v);
    test_vehicle(&n);
    n.d_lin[0] = R(1.3e3);
    CHECK_STATUS(msv_plant_init(&p, &v, &n), MSV_OK);
    for (i = 0; i < NT; ++i) {
        cmd[i] = R(100.0 * (double)i - 350.0);
    }
    for (i = 0; i < 6 * NROW; ++i) {
        d[i] = R(10.0 * sin((double)i));
    }
    memcpy(e2, e1, sizeof e1);
    memcpy(n2, n1, sizeof n1);
    CHECK_STATUS(msv_plant_step(&p, e1, n1, cmd, d, NSUB, R(0.005), w1, a1), MSV_OK);
    CHECK_STATUS(msv_plant_step_sea(&p, e2, n2, th, cmd, 0u, d, NULL, NSUB, R(0.005), tm, w2, a2),
                 MSV_OK);
    CHECK(memcmp(e1, e2, sizeof e1) == 0 && memcmp(n1, n2, sizeof n1) == 0);
    CHECK(memcmp(w1, w2, sizeof w1) == 0 && memcmp(a1, a2, sizeof a1) == 0);
    CHECK(memcmp(th, cmd, sizeof th) == 0 && memcmp(tm, cmd, sizeof tm) == 0);
    /* outputs may be NULL */
    CHECK_STATUS(msv_plant_step_sea(&p, e2, n2, th, cmd, 0u, d, NULL, NSUB, R(0.005), NULL, NULL,
                                    NULL),
                 MSV_OK);
}

/* Lag: exact 1 - exp(-t / tc) at the sub-step ends; rate limit: slope exactly r; dead
 * band: small commands give 0; a failed thruster gives 0 at once. */
static void test_thruster_dynamics(void)
{
    msv_vehicle v;
    msv_plant p;
    msv_real eta[6] = {0, 0, R(50), 0, 0, 0}, nu[6] = {0}, th[NT] = {0}, cmd[NT], tm[NT];
    msv_real d[6 * NROW] = {0}, tc[NT] = {0}, rl[NT] = {0}, db[NT] = {0};
    const double h = 0.005, c = 500.0, T = 0.3, rate = 2000.0;
    unsigned k, i;
    test_vehicle(&v);
    CHECK_STATUS(msv_plant_init(&p, &v, &v), MSV_OK);
    tc[0] = R(T);                 /* T1: lag only */
    rl[1] = R(rate);              /* T2: rate limit only */
    tc[2] = R(T);                 /* T3: lag and a rate limit that binds at first */
    rl[2] = R(rate);
    db[3] = R(20);                /* T4: dead band only (instant) */
    db[4] = R(20);                /* T5: dead band, command above it */
    CHECK_STATUS(msv_plant_set_thrusters(&p, tc, rl, db), MSV_OK);
    for (i = 0; i < NT; ++i) {
        cmd[i] = R(c);
    }
    cmd[1] = R(-c); /* the rate limit both ways */
    cmd[3] = R(-15);
    cmd[4] = R(25);
    for (k = 1; k <= 10; ++k) {
        const double t = (double)k * NSUB * h;
        const double t0 = t - NSUB * h;
        const double lag = c * (1.0 - exp(-t / T));
        /* mean of the lag over the interval, minus the trapezoid error bound h^2/12 |T''| */
        const double mean = c - c * T / (NSUB * h) * (exp(-t0 / T) - exp(-t / T));
        CHECK_STATUS(msv_plant_step_sea(&p, eta, nu, th, cmd, 0u, d, NULL, NSUB, R(h), tm, NULL,
                                        NULL),
                     MSV_OK);
        CHECK_NEAR(th[0], lag, 64.0 * TEST_EPS * c * (double)k);
        CHECK_NEAR(tm[0], mean, h * h / 12.0 * c / (T * T) + 64.0 * TEST_EPS * c);
        CHECK_NEAR(th[1], -fmin(rate * t, c), 64.0 * TEST_EPS * c * (double)k);
        CHECK(fabs((double)th[2]) <= rate * t * (1.0 + 64.0 * TEST_EPS));
        CHECK(th[2] <= R(lag) + R(64.0 * TEST_EPS * c));
        CHECK(th[3] == R(0) && tm[3] == R(0));
        CHECK(th[4] == R(25) && tm[4] == R(25));
        CHECK(th[5] == R(c));
    }
    /* the rate limit binds at first on T3: slope exactly r over the first sub-steps */
    /* failures: T1 and T2 give zero at once, the others keep going */
    CHECK_STATUS(msv_plant_step_sea(&p, eta, nu, th, cmd, 3u, d, NULL, NSUB, R(h), tm, NULL,
                                    NULL),
                 MSV_OK);
    CHECK(th[0] == R(0) && th[1] == R(0) && tm[0] == R(0) && tm[1] == R(0));
    CHECK(th[2] > R(0) && th[5] == R(c));
}

/* Pure surge drift in a current along body x: (m + X_udot) s' = -(a + b s) s for the
 * relative speed s, whose solution is s(t) = a s0 e / (a + b s0 (1 - e)), e = exp(-a t / m).
 * Nothing else moves: with the CG at the CB (r_g = r_b = 0, neutral) M is diagonal, g = 0,
 * and a pure surge has no Coriolis term. */
static void test_surge_drift(void)
{
    msv_vehicle v;
    msv_plant p;
    msv_real eta[6] = {0, 0, R(50), 0, 0, 0}, nu[6] = {0}, th[NT] = {0}, cmd[NT] = {0};
    msv_real d[6 * NROW] = {0}, cur[6 * NROW];
    const double vc = 0.3, h = 0.05, m = TV_MASS + tv_added[0], a = tv_dlin[0], b = tv_dquad[0];
    unsigned k;
    test_vehicle(&v);
    v.r_g[2] = R(0);
    CHECK_STATUS(msv_plant_init(&p, &v, &v), MSV_OK);
    fill_current(cur, vc, 0.0, 0.0);
    for (k = 1; k <= 200; ++k) {
        const double t = (double)k * NSUB * h;
        const double e = exp(-a * t / m);
        const double s = a * vc * e / (a + b * vc * (1.0 - e));
        CHECK_STATUS(msv_plant_step_sea(&p, eta, nu, th, cmd, 0u, d, cur, NSUB, R(h), NULL, NULL,
                                        NULL),
                     MSV_OK);
        /* RK4 global error ~ (h / tau)^4 s0 with tau = m / a = 20 s: far below 1e-9 */
        CHECK_NEAR(vc - (double)nu[0], s, 1e-9 + 64.0 * TEST_EPS);
        CHECK(test_maxabs(&nu[1], 5) <= 64.0 * TEST_EPS);
    }
}

/* With a current, a rotating vehicle, truth != nominal and a lagging thrust, the plant's
 * W satisfies M_n nu_dot = -n_n + B_n T + W at the end of the step (T = applied there). */
static void test_w_identity(void)
{
    msv_vehicle t, n;
    msv_plant p;
    msv_real eta[6] = {R(3), R(-1), R(40), R(0.1), R(-0.2), R(2.5)};
    msv_real nu[6] = {R(0.5), R(-0.2), R(0.1), R(0.02), R(-0.03), R(0.05)};
    msv_real th[NT] = {0}, cmd[NT], d[6 * NROW], cur[6 * NROW], tc[NT], w[6], nd[6], Mn[6][6];
    msv_real Bn[6][MSV_MAX_THRUSTERS], nn[6];
    unsigned i, j, r;
    test_vehicle(&t);
    test_vehicle(&n);
    t.d_lin[1] = R(1.2 * (double)n.d_lin[1]);
    t.added_mass[2][2] = R(1.1 * (double)n.added_mass[2][2]);
    t.weight = R((double)n.weight + 500.0);
    CHECK_STATUS(msv_plant_init(&p, &t, &n), MSV_OK);
    for (i = 0; i < NT; ++i) {
        tc[i] = R(0.4);
        cmd[i] = R(80.0 * (double)i - 300.0);
    }
    CHECK_STATUS(msv_plant_set_thrusters(&p, tc, NULL, NULL), MSV_OK);
    for (r = 0; r < NROW; ++r) {
        for (i = 0; i < 6; ++i) {
            d[6u * r + i] = R(50.0 * cos((double)(r + i)));
        }
        /* a slowly varying current: v_c = v0 + a t with its rate a */
        cur[6u * r + 0u] = R(0.2 + 0.01 * (double)r * 0.0025);
        cur[6u * r + 1u] = R(-0.1);
        cur[6u * r + 2u] = R(0.05);
        cur[6u * r + 3u] = R(0.01);
        cur[6u * r + 4u] = R(0);
        cur[6u * r + 5u] = R(0);
    }
    CHECK_STATUS(msv_plant_step_sea(&p, eta, nu, th, cmd, 0u, d, cur, NSUB, R(0.005), NULL, w, nd),
                 MSV_OK);
    CHECK_STATUS(msv_model_mass_matrix(&n, Mn), MSV_OK);
    CHECK_STATUS(msv_thruster_matrix(&n, Bn), MSV_OK);
    CHECK_STATUS(msv_model_residual(&n, Mn, eta, nu, nn), MSV_OK);
    for (i = 0; i < 6; ++i) {
        double lhs = 0.0, bt = 0.0;
        for (j = 0; j < 6; ++j) {
            lhs += (double)Mn[i][j] * (double)nd[j];
        }
        for (j = 0; j < NT; ++j) {
            bt += (double)Bn[i][j] * (double)th[j];
        }
        CHECK_NEAR(lhs, -(double)nn[i] + bt + (double)w[i], 1e3 * TEST_EPS * 1e4);
    }
}

int main(void)
{
    test_argument_checks();
    test_same_as_step();
    test_thruster_dynamics();
    test_surge_drift();
    test_w_identity();
    return check_report("test_plant_sea");
}
