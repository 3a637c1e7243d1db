/* Coverage of the SIL plant: argument checks, and a failure in each RK4 stage, in the
 * combined update and at the end point, each leaving (eta, nu) unchanged. The stage
 * failures use a unit-mass vehicle (M = I, no restoring, no damping except in pitch) on
 * which the RK4 stages can be written down by hand. */
#include "test_vehicle.h"

/* Largest finite msv_real. */
#define MAX_REAL (sizeof(msv_real) == sizeof(float) ? (double)FLT_MAX : DBL_MAX)
#define NSUB_MAX 2u
#define ND (6u * (2u * NSUB_MAX + 1u))

/* M = I, W = B = 0, CG = CB = CO, only pitch damping d_q (the test vehicle's thrusters). */
static void unit_vehicle(msv_vehicle *v, double d_q)
{
    unsigned i;
    test_vehicle(v);
    v->mass = R(1);
    memset(v->inertia_cg, 0, sizeof v->inertia_cg);
    memset(v->added_mass, 0, sizeof v->added_mass);
    for (i = 0; i < 3; ++i) {
        v->inertia_cg[i][i] = R(1);
        v->r_g[i] = R(0);
        v->r_b[i] = R(0);
    }
    v->weight = R(0);
    v->buoyancy = R(0);
    for (i = 0; i < 6; ++i) {
        v->d_lin[i] = R(0);
        v->d_quad[i] = R(0);
    }
    v->d_lin[4] = R(d_q);
}

/* A failing step leaves eta and nu exactly as they were. */
static void check_plant_fails(const msv_plant *p, const msv_real eta0[6], const msv_real nu0[6],
                              const msv_real *thrust, const msv_real *d, unsigned n_sub,
                              msv_real h, msv_status want, int line)
{
    msv_real eta[6], nu[6], w[6], nd[6];
    const int failures = check_failures;
    memcpy(eta, eta0, sizeof eta);
    memcpy(nu, nu0, sizeof nu);
    CHECK_STATUS(msv_plant_step(p, eta, nu, thrust, d, n_sub, h, w, nd), want);
    CHECK(memcmp(eta, eta0, sizeof eta) == 0 && memcmp(nu, nu0, sizeof nu) == 0);
    {   /* the same failure through msv_plant_step_sea (no current, no dynamics) */
        msv_real th[MSV_MAX_THRUSTERS] = {0}, th0[MSV_MAX_THRUSTERS] = {0};
        CHECK_STATUS(msv_plant_step_sea(p, eta, nu, th, thrust, 0u, d, NULL, n_sub, h, NULL, w,
                                        nd),
                     want);
        CHECK(memcmp(eta, eta0, sizeof eta) == 0 && memcmp(nu, nu0, sizeof nu) == 0);
        CHECK(memcmp(th, th0, sizeof th) == 0);
    }
    if (check_failures != failures) {
        fprintf(stderr, "  (from line %d)\n", line);
    }
}

static void test_init_and_argument_checks(void)
{
    msv_vehicle t, n;
    msv_plant p, z, pristine;
    msv_real eta[6] = {0}, nu[6] = {0}, T[MSV_MAX_THRUSTERS] = {0}, d[ND] = {0}, nd[6], w[6];
    test_vehicle(&t);
    test_vehicle(&n);
    memset(&p, 0x2D, sizeof p);
    pristine = p;
    memset(&z, 0, sizeof z);
    CHECK_STATUS(msv_plant_init(NULL, &t, &n), MSV_E_NULL);
    CHECK_STATUS(msv_plant_init(&p, NULL, &n), MSV_E_NULL);
    CHECK_STATUS(msv_plant_init(&p, &t, NULL), MSV_E_NULL);
    t.mass = R(-1);
    CHECK_STATUS(msv_plant_init(&p, &t, &n), MSV_E_PARAM);
    test_vehicle(&t);
    n.d_lin[0] = R(NAN);
    CHECK_STATUS(msv_plant_init(&p, &t, &n), MSV_E_NONFINITE);
    test_vehicle(&n);
    n.n_thrusters = 7u;
    CHECK_STATUS(msv_plant_init(&p, &t, &n), MSV_E_DIM);
    CHECK(memcmp(&p, &pristine, sizeof p) == 0);
    test_vehicle(&n);
    CHECK_STATUS(msv_plant_init(&p, &t, &n), MSV_OK);

    /* msv_plant_accel */
    CHECK_STATUS(msv_plant_accel(NULL, eta, nu, T, d, NULL, nd, w), MSV_E_NULL);
    CHECK_STATUS(msv_plant_accel(&p, NULL, nu, T, d, NULL, nd, w), MSV_E_NULL);
    CHECK_STATUS(msv_plant_accel(&p, eta, NULL, T, d, NULL, nd, w), MSV_E_NULL);
    CHECK_STATUS(msv_plant_accel(&p, eta, nu, NULL, d, NULL, nd, w), MSV_E_NULL);
    CHECK_STATUS(msv_plant_accel(&p, eta, nu, T, NULL, NULL, nd, w), MSV_E_NULL);
    CHECK_STATUS(msv_plant_accel(&p, eta, nu, T, d, NULL, NULL, w), MSV_E_NULL);
    CHECK_STATUS(msv_plant_accel(&z, eta, nu, T, d, NULL, nd, w), MSV_E_NOT_INIT);
    eta[1] = R(NAN);
    CHECK_STATUS(msv_plant_accel(&p, eta, nu, T, d, NULL, nd, w), MSV_E_NONFINITE);
    eta[1] = R(0);
    nu[1] = R(INFINITY);
    CHECK_STATUS(msv_plant_accel(&p, eta, nu, T, d, NULL, nd, w), MSV_E_NONFINITE);
    nu[1] = R(0);
    T[7] = R(NAN);
    CHECK_STATUS(msv_plant_accel(&p, eta, nu, T, d, NULL, nd, w), MSV_E_NONFINITE);
    T[7] = R(0);
    d[5] = R(NAN);
    CHECK_STATUS(msv_plant_accel(&p, eta, nu, T, d, NULL, nd, w), MSV_E_NONFINITE);
    d[5] = R(0);
    /* at rest, level, neutral, no thrust: no acceleration; w_true may be NULL */
    CHECK_STATUS(msv_plant_accel(&p, eta, nu, T, d, NULL, nd, NULL), MSV_OK);
    CHECK(test_maxabs(nd, 6) == 0.0);
    /* a corrupted nominal model inside the (caller-owned) plant is refused */
    {
        msv_plant bad = p;
        bad.M_n[1][1] = R(NAN);
        CHECK_STATUS(msv_plant_accel(&bad, eta, nu, T, d, NULL, nd, w), MSV_E_NONFINITE);
    }

    /* msv_plant_step */
    CHECK_STATUS(msv_plant_step(NULL, eta, nu, T, d, 0u, R(0.1), w, nd), MSV_E_NULL);
    CHECK_STATUS(msv_plant_step(&p, eta, nu, T, d, 0u, R(0.1), w, nd), MSV_E_PARAM);
    CHECK_STATUS(msv_plant_step(&p, eta, nu, T, d, MSV_PLANT_MAX_SUBSTEPS + 1u, R(0.1), w, nd),
                 MSV_E_PARAM);
    CHECK_STATUS(msv_plant_step(NULL, eta, nu, T, d, 1u, R(0.1), w, nd), MSV_E_NULL);
    CHECK_STATUS(msv_plant_step(&p, NULL, nu, T, d, 1u, R(0.1), w, nd), MSV_E_NULL);
    CHECK_STATUS(msv_plant_step(&p, eta, NULL, T, d, 1u, R(0.1), w, nd), MSV_E_NULL);
    CHECK_STATUS(msv_plant_step(&p, eta, nu, NULL, d, 1u, R(0.1), w, nd), MSV_E_NULL);
    CHECK_STATUS(msv_plant_step(&p, eta, nu, T, NULL, 1u, R(0.1), w, nd), MSV_E_NULL);
    CHECK_STATUS(msv_plant_step(&z, eta, nu, T, d, 1u, R(0.1), w, nd), MSV_E_NOT_INIT);
    CHECK_STATUS(msv_plant_step(&p, eta, nu, T, d, 1u, R(NAN), w, nd), MSV_E_NONFINITE);
    CHECK_STATUS(msv_plant_step(&p, eta, nu, T, d, 1u, R(0), w, nd), MSV_E_DT);
    CHECK_STATUS(msv_plant_step(&p, eta, nu, T, d, 1u, R(-0.1), w, nd), MSV_E_DT);
    /* all 2 n_sub + 1 disturbance samples are read: the last one of two sub-steps */
    d[ND - 1u] = R(NAN);
    CHECK_STATUS(msv_plant_step(&p, eta, nu, T, d, NSUB_MAX, R(0.1), w, nd), MSV_E_NONFINITE);
    d[ND - 1u] = R(0);
    /* outputs may be NULL */
    CHECK_STATUS(msv_plant_step(&p, eta, nu, T, d, NSUB_MAX, R(0.1), NULL, NULL), MSV_OK);
    CHECK(test_maxabs(eta, 6) == 0.0 && test_maxabs(nu, 6) == 0.0);
}

static void test_stage_failures(void)
{
    msv_vehicle v;
    msv_plant p;
    msv_real eta[6] = {0}, nu[6] = {0}, T[MSV_MAX_THRUSTERS] = {0}, d[ND];
    unsigned i;
    unit_vehicle(&v, 0.0);
    CHECK_STATUS(msv_plant_init(&p, &v, &v), MSV_OK);

    /* stage 1: J is undefined at the start pose */
    eta[4] = R(TEST_PI / 2.0);
    memset(d, 0, sizeof d);
    check_plant_fails(&p, eta, nu, T, d, 1u, R(0.1), MSV_E_GIMBAL, __LINE__);
    eta[4] = R(0);

    /* M = I and surge only (the Coriolis term of a pure surge is 0): nu_dot = d_x.
     * Stage 2: d(t0) = MAX/2, h = 8 -> nu + h/2 k1 = 2 MAX = inf */
    d[0] = R(0.5 * MAX_REAL);
    check_plant_fails(&p, eta, nu, T, d, 1u, R(8), MSV_E_NONFINITE, __LINE__);
    /* stage 3: d(t0) = 0, d(t0 + h/2) = MAX/2, h = 8 -> nu + h/2 k2 = inf */
    memset(d, 0, sizeof d);
    d[6] = R(0.5 * MAX_REAL);
    check_plant_fails(&p, eta, nu, T, d, 1u, R(8), MSV_E_NONFINITE, __LINE__);
    /* stage 4: d(t0 + h/2) = MAX/3, h = 4 -> nu + h/2 k2 = 2 MAX/3 is finite,
     * nu + h k3 = 4 MAX/3 is not */
    d[6] = R(MAX_REAL / 3.0);
    check_plant_fails(&p, eta, nu, T, d, 1u, R(4), MSV_E_NONFINITE, __LINE__);
    /* the update: d = MAX/4 throughout, h = 2: every stage is at most MAX/2, but
     * k1 + 2 k2 + 2 k3 + k4 = 6 MAX/4 (velocity) overflows */
    for (i = 0; i < 3u; ++i) {
        d[6u * i] = R(0.25 * MAX_REAL);
    }
    check_plant_fails(&p, eta, nu, T, d, 1u, R(2), MSV_E_NONFINITE, __LINE__);
}

static void test_end_point_gimbal(void)
{
    /* Pitch only with damping (q' = -q, theta' = q at phi = 0): theta advances by a step
     * S that does not depend on theta. From theta0 = pi/2 - S every RK4 stage is away from
     * the singularity (h = 1, q0 = 1: stage offsets 0, 1/2, 1/4, 3/4 against S = 5/8),
     * but the end point is on it: the step fails there (J(eta_end) for W) and leaves the
     * state alone. */
    msv_vehicle v;
    msv_plant p;
    msv_real eta[6] = {0}, nu[6] = {0}, T[MSV_MAX_THRUSTERS] = {0}, d[ND] = {0};
    msv_real eta0[6] = {0}, nu0[6] = {0}, s;
    unit_vehicle(&v, 1.0);
    CHECK_STATUS(msv_plant_init(&p, &v, &v), MSV_OK);
    nu[4] = R(1);
    CHECK_STATUS(msv_plant_step(&p, eta, nu, T, d, 1u, R(1), NULL, NULL), MSV_OK);
    s = eta[4];
    /* RK4 of q' = -q over h = 1: S = (1 + 2 (1/2) + 2 (3/4) + 1/4) / 6 = 5/8 exactly */
    CHECK_NEAR(s, 0.625, 4.0 * TEST_EPS);
    CHECK_NEAR(nu[4], 0.375, 4.0 * TEST_EPS); /* 1 - 1 + 1/2 - 1/6 + 1/24 */
    eta0[4] = R(TEST_PI / 2.0) - s;
    nu0[4] = R(1);
    check_plant_fails(&p, eta0, nu0, T, d, 1u, R(1), MSV_E_GIMBAL, __LINE__);
}

/* Finite inputs whose W overflows while nu_dot does not: the nominal model's damping is
 * far larger than the plant's, so n_n = d_quad_n u^2 is Inf where n_t is finite. */
static void test_accel_w_overflow(void)
{
    msv_vehicle truth, nominal;
    msv_plant p;
    msv_real eta[6] = {0}, nu[6] = {0}, T[MSV_MAX_THRUSTERS] = {0}, d[6] = {0}, nd[6], w[6];
    const double u = sqrt(MAX_REAL) / 10.0; /* u^2 = MAX / 100 */
    unit_vehicle(&truth, 0.0);
    unit_vehicle(&nominal, 0.0);
    truth.d_quad[0] = R(1e-6);  /* n_t = 1e-8 MAX: finite */
    nominal.d_quad[0] = R(1e4); /* n_n = 100 MAX: overflows */
    CHECK_STATUS(msv_plant_init(&p, &truth, &nominal), MSV_OK);
    nu[0] = R(u);
    CHECK_STATUS(msv_plant_accel(&p, eta, nu, T, d, NULL, nd, NULL), MSV_OK); /* nu_dot alone is fine */
    CHECK(isfinite(nd[0]) && nd[0] < 0.0);
    CHECK_STATUS(msv_plant_accel(&p, eta, nu, T, d, NULL, nd, w), MSV_E_NONFINITE);
}

int main(void)
{
    test_init_and_argument_checks();
    test_accel_w_overflow();
    test_stage_failures();
    test_end_point_gimbal();
    return check_report("test_cov_plant");
}
