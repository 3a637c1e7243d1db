/* Coverage of the controller object: each configuration check, the DOB-SMC switching
 * function (sign and boundary layer) and the I-MPC integral (clamp, anti-windup) by hand,
 * every error path of a step (each leaves the controller untouched and the thrust zero),
 * and the fault / applied-thrust / reset calls; I-MPC's per-axis conditional integration
 * and the limited axes it reads (axis_limited) against their definitions (ctrl.h,
 * alloc.h). */
#include "test_vehicle.h"

/* Largest finite msv_real. */
#define MAX_REAL (sizeof(msv_real) == sizeof(float) ? (double)FLT_MAX : DBL_MAX)

static void base_config(msv_ctrl_config *cfg, msv_ctrl_kind kind)
{
    CHECK_STATUS(msv_ctrl_config_default(cfg), MSV_OK);
    test_vehicle(&cfg->vehicle);
    cfg->kind = kind;
}

/* Test vehicle with the six-thruster cross layout at arm a (see test_cov_alloc.c):
 * columns [1 0 0 0 0 -a], [1 0 0 0 0 a], [0 1 0 -a 0 0], [0 1 0 a 0 0],
 * [0 0 1 0 -a 0], [0 0 1 0 a 0]. */
static void cross_config(msv_ctrl_config *cfg, msv_ctrl_kind kind, double a, double limit)
{
    static const double pos[6][3] = {{0, 1, 0}, {0, -1, 0}, {0, 0, 1},
                                     {0, 0, -1}, {1, 0, 0}, {-1, 0, 0}};
    unsigned i, j;
    base_config(cfg, kind);
    cfg->vehicle.n_thrusters = 6u;
    for (i = 0; i < (unsigned)MSV_MAX_THRUSTERS; ++i) {
        for (j = 0; j < 3; ++j) {
            cfg->vehicle.thruster_pos[i][j] = R(i < 6u ? a * pos[i][j] : 0.0);
            cfg->vehicle.thruster_dir[i][j] = R(i < 6u && j == i / 2u ? 1.0 : 0.0);
        }
        cfg->vehicle.thrust_min[i] = R(-limit);
        cfg->vehicle.thrust_max[i] = R(limit);
    }
}

/* A failing step: the status, zero thrust, status in out, controller byte-identical
 * except the re-prime flag, which an initialised controller sets (line: the caller's,
 * printed on failure). */
static void check_step_fails(msv_ctrl *c, const msv_ctrl_input *in, msv_status want, int line)
{
    msv_ctrl before = *c;
    msv_ctrl_output out;
    unsigned k;
    const int failures = check_failures;
    if (before.initialised) {
        before.reprime = 1;
    }
    memset(&out, 0x55, sizeof out);
    CHECK_STATUS(msv_ctrl_step(c, in, &out), want);
    CHECK(out.status == want);
    for (k = 0; k < (unsigned)MSV_MAX_THRUSTERS; ++k) {
        CHECK(out.thrust[k] == R(0));
    }
    CHECK(memcmp(&before, c, sizeof before) == 0);
    if (check_failures != failures) {
        fprintf(stderr, "  (from line %d)\n", line);
    }
}

static void test_config_checks(void)
{
    msv_ctrl_config cfg;
    msv_ctrl c, pristine;
    memset(&c, 0x6B, sizeof c);
    pristine = c;
#define CFG_CASE(stmt, want)                               \
    do {                                                   \
        base_config(&cfg, MSV_CTRL_DOB_MPC);               \
        stmt;                                              \
        CHECK_STATUS(msv_ctrl_init(&c, &cfg), want);       \
    } while (0)
    CFG_CASE(cfg.kind = (msv_ctrl_kind)3, MSV_E_KIND);
    CFG_CASE(cfg.vehicle.n_thrusters = 0u, MSV_E_DIM);
    CFG_CASE(cfg.alloc_weight[7] = R(NAN), MSV_E_NONFINITE);
    CFG_CASE(cfg.k_i = R(INFINITY), MSV_E_NONFINITE);
    CFG_CASE(cfg.integral_limit = R(NAN), MSV_E_NONFINITE);
    CFG_CASE(cfg.c_s = R(NAN), MSV_E_NONFINITE);
    CFG_CASE(cfg.k_s = R(-INFINITY), MSV_E_NONFINITE);
    CFG_CASE(cfg.boundary_layer = R(NAN), MSV_E_NONFINITE);
    CFG_CASE(cfg.rc = 1u, MSV_E_PARAM);
    CFG_CASE(cfg.k_i = R(-1), MSV_E_PARAM);
    CFG_CASE(cfg.integral_limit = R(0), MSV_E_PARAM);
    CFG_CASE(cfg.c_s = R(0), MSV_E_PARAM);
    CFG_CASE(cfg.k_s = R(-0.5), MSV_E_PARAM);
    CFG_CASE(cfg.boundary_layer = R(-0.1), MSV_E_PARAM);
    /* checked by the allocator: a weight <= 0, too few thrusters for six DOF */
    CFG_CASE(cfg.alloc_weight[1] = R(0), MSV_E_PARAM);
    CFG_CASE(cfg.vehicle.n_thrusters = 5u, MSV_E_RANK);
    /* nothing was written by a failed init */
    CHECK(memcmp(&c, &pristine, sizeof c) == 0);
    /* K_I = 0, K_s = 0 and a boundary layer are valid; weights beyond n are not read */
    CFG_CASE((cfg.k_i = R(0), cfg.k_s = R(0), cfg.boundary_layer = R(0.2)), MSV_OK);
    cross_config(&cfg, MSV_CTRL_DOB_SMC, 0.5, 100.0);
    cfg.alloc_weight[7] = R(NAN);
    CHECK_STATUS(msv_ctrl_init(&c, &cfg), MSV_OK);
#undef CFG_CASE
}

static void test_calls_before_init(void)
{
    msv_ctrl z;
    msv_real t[MSV_MAX_THRUSTERS] = {0};
    unsigned lost = 99u;
    memset(&z, 0, sizeof z);
    CHECK_STATUS(msv_ctrl_reset(&z), MSV_E_NOT_INIT);
    CHECK_STATUS(msv_ctrl_set_faults(&z, 0u, &lost), MSV_E_NOT_INIT);
    CHECK_STATUS(msv_ctrl_report_applied(&z, t), MSV_E_NOT_INIT);
    CHECK_STATUS(msv_ctrl_report_applied(NULL, t), MSV_E_NULL);
    CHECK(lost == 99u);
}

static void test_faults_applied_values(void)
{
    msv_ctrl_config cfg;
    msv_ctrl c, before;
    msv_real t[MSV_MAX_THRUSTERS] = {0};
    unsigned lost = 99u, i;
    cross_config(&cfg, MSV_CTRL_DOB_MPC, 0.5, 100.0);
    CHECK_STATUS(msv_ctrl_init(&c, &cfg), MSV_OK);
    /* bit 6 is beyond the six thrusters */
    before = c;
    CHECK_STATUS(msv_ctrl_set_faults(&c, 1u << 6, &lost), MSV_E_DIM);
    CHECK(memcmp(&before, &c, sizeof c) == 0);
    CHECK_STATUS(msv_ctrl_set_faults(&c, 0x3u, &lost), MSV_OK); /* the surge pair */
    CHECK(lost == 2u); /* surge and yaw */
    /* report_applied stores n - B T for the observer (n = 0 before a step): X = T0 + T1,
     * N = a (T1 - T0) */
    for (i = 0; i < 6u; ++i) {
        t[i] = R(i + 1);
    }
    CHECK_STATUS(msv_ctrl_report_applied(&c, t), MSV_OK);
    CHECK_NEAR(c.ndob.n_tau_prev[0], -3.0, 4.0 * TEST_EPS * 3.0);
    CHECK_NEAR(c.ndob.n_tau_prev[5], -0.5, 4.0 * TEST_EPS * 2.0);
    CHECK_NEAR(c.ndob.n_tau_prev[2], -11.0, 4.0 * TEST_EPS * 11.0);
    t[4] = R(NAN);
    before = c;
    CHECK_STATUS(msv_ctrl_report_applied(&c, t), MSV_E_NONFINITE);
    CHECK(memcmp(&before, &c, sizeof c) == 0);
}

/* The first DOB-SMC step from rest at the level pose, reference 0: J = I, J_dot = 0,
 * n = 0 (neutral, r_b = 0, CG on the z axis), W_hat = 0, e_dot = 0, so
 * tau = M a with a_j = -K_s sw(c_s e_j). */
static void smc_expect(const msv_ctrl_config *cfg, const double e[6], double layer,
                       double tau[6])
{
    double M[6][6], a[6];
    unsigned i, j;
    tv_mass_matrix(M);
    for (j = 0; j < 6; ++j) {
        const double eps = (double)cfg->c_s * e[j];
        double sw;
        if (layer > 0.0) {
            sw = eps / layer > 1.0 ? 1.0 : (eps / layer < -1.0 ? -1.0 : eps / layer);
        } else {
            sw = eps > 0.0 ? 1.0 : (eps < 0.0 ? -1.0 : 0.0);
        }
        a[j] = -(double)cfg->k_s * sw;
    }
    for (i = 0; i < 6; ++i) {
        tau[i] = 0.0;
        for (j = 0; j < 6; ++j) {
            tau[i] += M[i][j] * a[j];
        }
    }
}

static void test_smc_switching(void)
{
    msv_ctrl_config cfg;
    msv_ctrl c;
    msv_ctrl_input in;
    msv_ctrl_output out;
    double want[6];
    unsigned j, pass;
    for (pass = 0; pass < 2; ++pass) {
        /* sign(): positive, negative and zero surface; layer: beyond +1, beyond -1, inside */
        const double e_sign[6] = {0.1, -0.1, 0.0, 0.0, 0.0, 0.0};
        double e_layer[6] = {1.0, -1.0, 0.0, 0.0, 0.0, 0.0};
        const double *e = pass == 0 ? e_sign : e_layer;
        double layer = 0.0;
        base_config(&cfg, MSV_CTRL_DOB_SMC);
        if (pass == 1) {
            /* a layer 4 x the surge surface value: 5 x beyond, 5 x beyond, 1/4 inside */
            layer = 4.0 * (double)cfg.c_s * 0.05;
            e_layer[2] = 0.05;
            cfg.boundary_layer = R(layer);
        }
        CHECK_STATUS(msv_ctrl_init(&c, &cfg), MSV_OK);
        memset(&in, 0, sizeof in);
        for (j = 0; j < 3; ++j) {
            in.eta[j] = R(e[j]);
        }
        CHECK_STATUS(msv_ctrl_step(&c, &in, &out), MSV_OK);
        smc_expect(&cfg, e, layer, want);
        for (j = 0; j < 6; ++j) {
            CHECK_NEAR(out.tau_cmd[j], want[j], 64.0 * TEST_EPS * 1e5);
        }
        if (pass == 1) {
            /* inside the layer the command is proportional: a_z = -K_s c_s e_z / layer */
            CHECK(fabs((double)out.tau_cmd[2]) > 0.0 &&
                  fabs((double)out.tau_cmd[2]) < fabs((double)out.tau_cmd[0]));
        } else {
            CHECK(out.tau_cmd[2] == R(0)); /* sign(0) = 0 */
        }
    }
}

static void test_impc_integral(void)
{
    msv_ctrl_config cfg;
    msv_ctrl c;
    msv_ctrl_input in;
    msv_ctrl_output out;
    double M[6][6], dt, lim;
    const double e[6] = {2.0, -2.0, 1e-3, 0.0, 0.0, 0.0};
    msv_real integ1[6];
    unsigned i, j;
    base_config(&cfg, MSV_CTRL_I_MPC);
    dt = (double)cfg.dt;
    lim = 0.5 * 2.0 * dt; /* half of |e_0| dt: the first step clamps surge and sway */
    cfg.integral_limit = R(lim);
    CHECK_STATUS(msv_ctrl_init(&c, &cfg), MSV_OK);
    memset(&in, 0, sizeof in);
    for (j = 0; j < 6; ++j) {
        in.eta[j] = R(e[j]);
    }
    CHECK_STATUS(msv_ctrl_step(&c, &in, &out), MSV_OK);
    CHECK_NEAR(c.integral[0], lim, 4.0 * TEST_EPS * lim);
    CHECK_NEAR(c.integral[1], -lim, 4.0 * TEST_EPS * lim);
    CHECK_NEAR(c.integral[2], 1e-3 * dt, 4.0 * TEST_EPS * 1e-3 * dt);
    /* tau = M (-k0 e) - K_I integral (n = 0 at rest and level, e_dot = 0) */
    tv_mass_matrix(M);
    for (i = 0; i < 6; ++i) {
        double want = -(double)cfg.k_i * (double)c.integral[i], mag = fabs(want);
        for (j = 0; j < 6; ++j) {
            want -= M[i][j] * (double)c.k0 * e[j];
            mag += fabs(M[i][j] * (double)c.k0 * e[j]);
        }
        CHECK_NEAR(out.tau_cmd[i], want, 64.0 * TEST_EPS * (mag + 1.0));
    }
    CHECK(test_maxabs(out.w_hat, 6) == 0.0); /* no observer in I-MPC */

    /* anti-windup: with thrust limits of 1 N every step saturates surge and sway, which
     * the integral's only non-zero axes (x, y at zero attitude: J = I) drive, so it is
     * frozen from the second step on (the first integrates: nothing limited before) */
    cross_config(&cfg, MSV_CTRL_I_MPC, 0.5, 1.0);
    cfg.vehicle.use_limits = 1;
    CHECK_STATUS(msv_ctrl_init(&c, &cfg), MSV_OK);
    CHECK_STATUS(msv_ctrl_step(&c, &in, &out), MSV_OK);
    CHECK(out.sat_mask != 0u && out.axis_limited != 0u &&
          c.last_axis_limited == out.axis_limited);
    memcpy(integ1, c.integral, sizeof integ1);
    CHECK_NEAR(integ1[0], 2.0 * dt, 4.0 * TEST_EPS * dt);
    CHECK_STATUS(msv_ctrl_step(&c, &in, &out), MSV_OK);
    CHECK(memcmp(integ1, c.integral, sizeof integ1) == 0);
    for (i = 0; i < 6u; ++i) {
        CHECK(fabs((double)out.thrust[i]) <= 1.0);
    }
}

/* y = J(eta)' x in double, from the definitions: J = blockdiag(R, T), R = Rz Ry Rx,
 * T = [[1, s_ph t_th, c_ph t_th], [0, c_ph, -s_ph], [0, s_ph / c_th, c_ph / c_th]] */
static void jt_ref(const double eta[6], const double x[6], double y[6], double yabs[6])
{
    const double sp = sin(eta[3]), cp = cos(eta[3]), st = sin(eta[4]), ct = cos(eta[4]);
    const double ss = sin(eta[5]), cs = cos(eta[5]);
    const double Rm[3][3] = {{cs * ct, -ss * cp + cs * st * sp, ss * sp + cs * cp * st},
                             {ss * ct, cs * cp + sp * st * ss, -cs * sp + st * ss * cp},
                             {-st, ct * sp, ct * cp}};
    const double Tm[3][3] = {{1.0, sp * st / ct, cp * st / ct}, {0.0, cp, -sp},
                             {0.0, sp / ct, cp / ct}};
    unsigned i, k;
    for (i = 0; i < 3; ++i) {
        y[i] = y[i + 3] = yabs[i] = yabs[i + 3] = 0.0;
        for (k = 0; k < 3; ++k) {
            y[i] += Rm[k][i] * x[k];
            yabs[i] += fabs(Rm[k][i] * x[k]);
            y[i + 3] += Tm[k][i] * x[k + 3];
            yabs[i + 3] += fabs(Tm[k][i] * x[k + 3]);
        }
    }
}

/* the limited axes of a step, from alloc.h's definition: |(B T)_j - tau_j| beyond
 * MSV_ALLOC_SHORT_ULPS EPS (|tau_j| + max_i |T_i| sum_i |B_ji|) (a diagonal S here), B T
 * formed here in double */
static unsigned limited_ref(const msv_ctrl *c, const msv_ctrl_output *out)
{
    unsigned i, j, mask = 0u;
    double tmax = 0.0;
    for (i = 0; i < c->alloc.n; ++i) {
        tmax = (fabs((double)out->thrust[i]) > tmax) ? fabs((double)out->thrust[i]) : tmax;
    }
    for (j = 0; j < 6; ++j) {
        double bt = 0.0, m = 0.0;
        for (i = 0; i < c->alloc.n; ++i) {
            bt += (double)c->alloc.B[j][i] * (double)out->thrust[i];
            m += fabs((double)c->alloc.B[j][i]);
        }
        m = fabs((double)out->tau_cmd[j]) + tmax * m;
        /* the C's B T is within n EPS m of this one: a miss that close to the bound would
         * make the two disagree; the cases below stay far from it (checked) */
        CHECK(fabs(fabs(bt - (double)out->tau_cmd[j]) - MSV_ALLOC_SHORT_ULPS * TEST_EPS * m) >
              16.0 * TEST_EPS * m);
        if (fabs(bt - (double)out->tau_cmd[j]) > MSV_ALLOC_SHORT_ULPS * TEST_EPS * m) {
            mask |= 1u << j;
        }
    }
    return mask;
}

/* Per-axis conditional integration (ctrl.h): at a tilted, turned attitude a surge error
 * beyond the surge pair's 1 kN limits surge and yaw (the pair serves both), the other
 * axes are met. The next step's increment dI
 * of the integral then has a body-frame wrench J' dI of zero on the limited axes and
 * J' e h on the others; the integral of a step after an unlimited one is e h exactly. */
static void test_impc_per_axis(void)
{
    msv_ctrl_config cfg;
    msv_ctrl c;
    msv_ctrl_input in;
    msv_ctrl_output out;
    const double eta[6] = {1.0, -2.0, 3.0, 0.2, -0.3, 1.1};
    const double e[6] = {0.5, 0.01, -0.004, 0.002, 0.001, -0.003};
    double dt, d[6], y[6], yabs[6], ye[6], yeabs[6], eh[6];
    msv_real integ1[6];
    unsigned j, lim1, lim2;
    cross_config(&cfg, MSV_CTRL_I_MPC, 0.5, 1e5);
    cfg.vehicle.use_limits = 1;
    for (j = 0; j < 2u; ++j) {
        /* the surge pair (surge and yaw) at 1 kN, less than the 4.5 kN of surge asked;
         * the other pairs free (their wrenches, up to 15 kN, need 12 kN at most) */
        cfg.vehicle.thrust_min[j] = R(-1000);
        cfg.vehicle.thrust_max[j] = R(1000);
    }
    cfg.k_i = R(0); /* the integral does not feed back into this step's wrench */
    dt = (double)cfg.dt;
    CHECK_STATUS(msv_ctrl_init(&c, &cfg), MSV_OK);
    memset(&in, 0, sizeof in);
    for (j = 0; j < 6; ++j) {
        in.eta[j] = R(eta[j]);
        in.eta_r[j] = R(eta[j] - e[j]);
    }
    CHECK_STATUS(msv_ctrl_step(&c, &in, &out), MSV_OK);
    lim1 = out.axis_limited;
    CHECK(lim1 == limited_ref(&c, &out));
    CHECK(lim1 == ((1u << 0) | (1u << 5))); /* surge and yaw: the pair at its limits */
    for (j = 0; j < 6; ++j) {
        /* nothing was limited before the first step: I = fl(e) h, in the build's rounding */
        eh[j] = (double)(in.eta[j] - in.eta_r[j]) * dt;
        CHECK_NEAR(c.integral[j], eh[j], 4.0 * TEST_EPS * fabs(eh[j]));
    }
    memcpy(integ1, c.integral, sizeof integ1);
    CHECK_STATUS(msv_ctrl_step(&c, &in, &out), MSV_OK);
    lim2 = out.axis_limited;
    CHECK(lim2 == limited_ref(&c, &out));
    for (j = 0; j < 6; ++j) {
        d[j] = (double)c.integral[j] - (double)integ1[j];
    }
    jt_ref(eta, d, y, yabs);
    jt_ref(eta, eh, ye, yeabs);
    for (j = 0; j < 6; ++j) {
        /* rounding: the C's J' and J'^-1 products (3-term sums of products of up to three
         * rounded trigonometric factors) and the sum I + dI, each a few EPS of |J'| |e h|;
         * 64 EPS is a margin of more than 4 over their sum */
        const double tol = 64.0 * TEST_EPS * (yeabs[j] + fabs(ye[j]) + yabs[j]);
        if ((lim1 >> j) & 1u) {
            CHECK_NEAR(y[j], 0.0, tol);
        } else {
            CHECK_NEAR(y[j], ye[j], tol);
        }
    }
    /* the limited axis really loses its increment, and an unlimited one keeps it */
    CHECK(fabs(ye[0]) > 1e3 * 64.0 * TEST_EPS * yeabs[0]);
}

static void test_step_error_paths(void)
{
    msv_ctrl_config cfg;
    msv_ctrl c;
    msv_ctrl_input in;
    unsigned kind;
    for (kind = 0; kind < 3u; ++kind) {
        base_config(&cfg, (msv_ctrl_kind)kind);
        CHECK_STATUS(msv_ctrl_init(&c, &cfg), MSV_OK);
        /* a finite pose beyond the plausible range (ctrl.h): its own status */
        memset(&in, 0, sizeof in);
        in.eta[0] = R(0.75 * MAX_REAL);
        in.eta_r[0] = R(-0.75 * MAX_REAL);
        check_step_fails(&c, &in, MSV_E_POSITION, __LINE__);
        /* finite inputs whose error overflows: eta_dot - eta_dot_r = 0.75 MAX, times k1 = 1.25
         * (c_s = 5 for DOB-SMC) -> a_cmd = -inf, rejected by msv_mpc_wrench */
        memset(&in, 0, sizeof in);
        in.eta_dot_r[0] = R(-0.75 * MAX_REAL);
        check_step_fails(&c, &in, MSV_E_NONFINITE, __LINE__);
        /* a finite a_cmd whose wrench overflows: M eta_ddot_r with eta_ddot_r = MAX / 2 */
        memset(&in, 0, sizeof in);
        in.eta_ddot_r[0] = R(0.5 * MAX_REAL);
        check_step_fails(&c, &in, MSV_E_NONFINITE, __LINE__);
        /* a corrupted nominal model (e.g. a bit flip in RAM): NaN in M is refused */
        memset(&in, 0, sizeof in);
        c.M[11] = R(NAN); /* M_22 in the packed upper triangle */
        check_step_fails(&c, &in, MSV_E_NONFINITE, __LINE__);
    }
    /* a corrupted observer (initialised flag cleared) is refused by the DOB kinds */
    base_config(&cfg, MSV_CTRL_DOB_MPC);
    CHECK_STATUS(msv_ctrl_init(&c, &cfg), MSV_OK);
    c.ndob.initialised = 0;
    memset(&in, 0, sizeof in);
    check_step_fails(&c, &in, MSV_E_NOT_INIT, __LINE__);

    /* the allocation overflows: yaw N = 0.75 MAX on the cross layout with a = 0.25 needs
     * |T0| = |T1| = N / (2 a) = 1.5 MAX (the yaw row of M is diagonal: N = M_55 a_5) */
    {
        double M[6][6];
        tv_mass_matrix(M);
        cross_config(&cfg, MSV_CTRL_DOB_MPC, 0.25, 1.0);
        CHECK_STATUS(msv_ctrl_init(&c, &cfg), MSV_OK);
        memset(&in, 0, sizeof in);
        in.eta_ddot_r[5] = R(0.75 * MAX_REAL / M[5][5]);
        check_step_fails(&c, &in, MSV_E_NONFINITE, __LINE__);
    }
    /* the achieved wrench overflows while the thrust is finite: arm 100 m, surge
     * X = MAX / 2 -> T0 = T1 = MAX / 4, and the yaw row -a T0 + a T1 forms
     * -inf + inf; the observer refuses to store it (DOB kinds) */
    {
        double M[6][6];
        tv_mass_matrix(M);
        for (kind = 0; kind < 3u; kind += 2u) {
            cross_config(&cfg, (msv_ctrl_kind)kind, 100.0, 1.0);
            CHECK_STATUS(msv_ctrl_init(&c, &cfg), MSV_OK);
            memset(&in, 0, sizeof in);
            in.eta_ddot_r[0] = R(0.5 * MAX_REAL / M[0][0]); /* SMC: eps = 0, same wrench */
            check_step_fails(&c, &in, MSV_E_NONFINITE, __LINE__);
        }
    }
}

int main(void)
{
    test_config_checks();
    test_calls_before_init();
    test_faults_applied_values();
    test_smc_switching();
    test_impc_integral();
    test_impc_per_axis();
    test_step_error_paths();
    return check_report("test_cov_ctrl");
}
