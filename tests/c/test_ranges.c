/* The ranges msv_ctrl_init and msv_vehicle_check accept (ctrl.h, model.h): the settings
 * issue 22 found accepted (Tp = 1e-20, Tp < dt, dt of 1e-30 and 1e30, observer bandwidths of
 * 1e-30 and 1e30, a vehicle mass of 1e-30) refused with their statuses, and every limit
 * refused just beyond it and accepted just inside it. A refused init writes nothing; after
 * an accepted one, zero-input steps (eta = eta_r, nu = 0, the reference still) return
 * MSV_OK with finite thrust. */
#include "test_vehicle.h"

#define MSV_PI_2 (TEST_PI / 2.0)
#define IS_FLOAT (sizeof(msv_real) == sizeof(float))

static void test_set6(msv_real x[6], double v)
{
    unsigned j;
    for (j = 0; j < 6u; ++j) {
        x[j] = R(v);
    }
}

/* a vehicle of the largest inertia on every axis: M's diagonal all about
 * MSV_VEHICLE_INERTIA_MAX (float's SPD test takes a pivot below 64 eps of the largest
 * diagonal for "not definite": M's diagonal may spread over about 1e5 there) */
static void big(msv_vehicle *v)
{
    unsigned j;
    v->mass = R(MSV_VEHICLE_MASS_MAX);
    for (j = 0; j < 3u; ++j) {
        v->inertia_cg[j][j] = R(MSV_VEHICLE_INERTIA_MAX);
        v->added_mass[j][j] = R(MSV_VEHICLE_INERTIA_MAX);
    }
}

static void base(msv_ctrl_config *cfg, msv_ctrl_kind kind)
{
    CHECK_STATUS(msv_ctrl_config_default(cfg), MSV_OK);
    test_vehicle(&cfg->vehicle);
    cfg->kind = kind;
}

/* the smallest diagonal entry of M of cfg's vehicle, from the library's M */
static double m_diag_min(const msv_ctrl_config *cfg)
{
    msv_real M[6][6];
    double lo;
    unsigned j;
    CHECK_STATUS(msv_model_mass_matrix(&cfg->vehicle, M), MSV_OK);
    lo = (double)M[0][0];
    for (j = 1; j < 6; ++j) {
        lo = (double)M[j][j] < lo ? (double)M[j][j] : lo;
    }
    return lo;
}

/* init's status is want. Refused: the object byte for byte as it was. Accepted: three
 * zero-input steps (the first primes the observer, the others run it) return MSV_OK with
 * finite thrust and wrench. */
static void expect(const msv_ctrl_config *cfg, msv_status want, int line)
{
    static msv_ctrl c, before;
    msv_ctrl_input in;
    msv_ctrl_output out;
    const int failures = check_failures;
    unsigned k, i;
    msv_status st;
    memset(&c, 0xA5, sizeof c);
    memcpy(&before, &c, sizeof c);
    st = msv_ctrl_init(&c, cfg);
    CHECK_STATUS(st, want);
    if (st != MSV_OK) {
        CHECK(memcmp(&c, &before, sizeof c) == 0);
    } else {
        memset(&in, 0, sizeof in);
        for (k = 0; k < 3u; ++k) {
            CHECK_STATUS(msv_ctrl_step(&c, &in, &out), MSV_OK);
            for (i = 0; i < (unsigned)MSV_MAX_THRUSTERS; ++i) {
                CHECK(isfinite(out.thrust[i]));
            }
            for (i = 0; i < 6u; ++i) {
                CHECK(isfinite(out.tau_cmd[i]) && isfinite(out.w_hat[i]));
            }
        }
    }
    if (check_failures != failures) {
        fprintf(stderr, "  (from line %d)\n", line);
    }
}

/* one case: the default configuration of kind with stmt applied */
#define CASE(kind, stmt, want)             \
    do {                                   \
        msv_ctrl_config cfg;               \
        base(&cfg, (kind));                \
        stmt;                              \
        expect(&cfg, (want), __LINE__);    \
    } while (0)
#define MPC MSV_CTRL_DOB_MPC

/* the settings of the issue, each accepted before this limit existed */
static void test_issue_settings_are_refused(void)
{
    CASE(MPC, cfg.Tp = R(1e-20), MSV_E_HORIZON); /* k0 = 3e39: inf in float */
    CASE(MPC, cfg.Tp = R(0.5 * 0.05), MSV_E_HORIZON); /* Tp < dt */
    CASE(MPC, cfg.dt = R(1e-30), MSV_E_DT);
    CASE(MPC, cfg.dt = R(1e30), MSV_E_DT);
    CASE(MPC, cfg.observer_bandwidth[3] = R(1e-30), MSV_E_BANDWIDTH);
    CASE(MPC, cfg.observer_bandwidth[3] = R(1e30), MSV_E_BANDWIDTH);
    CASE(MPC, cfg.vehicle.mass = R(1e-30), MSV_E_PARAM);
    {
        msv_vehicle v;
        test_vehicle(&v);
        v.mass = R(1e-30);
        CHECK_STATUS(msv_vehicle_check(&v), MSV_E_PARAM);
    }
    /* the same for every kind */
    CASE(MSV_CTRL_I_MPC, cfg.Tp = R(1e-20), MSV_E_HORIZON);
    CASE(MSV_CTRL_DOB_SMC, cfg.dt = R(1e30), MSV_E_DT);
    CASE(MSV_CTRL_I_MPC, cfg.observer_bandwidth[0] = R(1e30), MSV_E_BANDWIDTH);
}

static void test_timing_limits(void)
{
    const double dt = 0.05;
    CASE(MPC, (void)0, MSV_OK); /* the letter's settings */
    /* dt */
    CASE(MPC, cfg.dt = R(MSV_CTRL_DT_MIN), MSV_OK);
    CASE(MPC, cfg.dt = R(0.99 * MSV_CTRL_DT_MIN), MSV_E_DT);
    CASE(MPC, (cfg.dt = R(MSV_CTRL_DT_MAX), test_set6(cfg.observer_bandwidth, 10.0)), MSV_OK);
    CASE(MPC, cfg.dt = R(MSV_CTRL_DT_MAX), MSV_E_BANDWIDTH); /* Lambda dt = 70 */
    CASE(MPC, cfg.dt = R(1.01 * MSV_CTRL_DT_MAX), MSV_E_DT);
    /* Tp: k1 dt = 2.5 dt / Tp < 2, Tp <= MSV_CTRL_TP_MAX */
    CASE(MPC, cfg.Tp = R(1.01 * 1.25 * dt), MSV_OK);
    CASE(MPC, cfg.Tp = R(0.99 * 1.25 * dt), MSV_E_HORIZON);
    CASE(MPC, cfg.Tp = R(MSV_CTRL_TP_MAX), MSV_OK);
    CASE(MPC, cfg.Tp = R(1.01 * MSV_CTRL_TP_MAX), MSV_E_HORIZON);
    CASE(MPC, (cfg.dt = R(MSV_CTRL_DT_MIN), cfg.Tp = R(1.01 * 1.25 * MSV_CTRL_DT_MIN)), MSV_OK);
    /* the observer's pole: Lambda dt within MSV_CTRL_POLE_DT_MIN .. MSV_CTRL_POLE_DT_MAX */
    CASE(MPC, cfg.observer_bandwidth[5] = R(1.01 * MSV_CTRL_POLE_DT_MIN / dt), MSV_OK);
    CASE(MPC, cfg.observer_bandwidth[5] = R(0.99 * MSV_CTRL_POLE_DT_MIN / dt), MSV_E_BANDWIDTH);
    CASE(MPC, cfg.observer_bandwidth[1] = R(0.99 * MSV_CTRL_POLE_DT_MAX / dt), MSV_OK);
    CASE(MPC, cfg.observer_bandwidth[1] = R(1.01 * MSV_CTRL_POLE_DT_MAX / dt), MSV_E_BANDWIDTH);
    CASE(MPC, (cfg.observer_bandwidth[1] = R(0.99 * MSV_CTRL_POLE_DT_MAX / dt),
               cfg.observer_order = 2u), MSV_OK);
}

static void test_filter_and_lag_limits(void)
{
    const double dt = 0.05;
    /* pre-filters: 0 is off; on, their poles as the observer's (MSV_E_PARAM) */
    CASE(MPC, cfg.pose_filter_gain[2] = R(0.99 * MSV_CTRL_POLE_DT_MAX / dt), MSV_OK);
    CASE(MPC, cfg.pose_filter_gain[2] = R(1.01 * MSV_CTRL_POLE_DT_MAX / dt), MSV_E_PARAM);
    CASE(MPC, cfg.pose_filter_gain[4] = R(1.01 * MSV_CTRL_POLE_DT_MIN / dt), MSV_OK);
    CASE(MPC, cfg.pose_filter_gain[4] = R(0.99 * MSV_CTRL_POLE_DT_MIN / dt), MSV_E_PARAM);
    CASE(MPC, cfg.velocity_filter_bandwidth[0] = R(0.99 * MSV_CTRL_POLE_DT_MAX / dt), MSV_OK);
    CASE(MPC, cfg.velocity_filter_bandwidth[0] = R(1.01 * MSV_CTRL_POLE_DT_MAX / dt),
         MSV_E_PARAM);
    CASE(MPC, cfg.velocity_filter_bandwidth[5] = R(1.01 * MSV_CTRL_POLE_DT_MIN / dt), MSV_OK);
    CASE(MPC, cfg.velocity_filter_bandwidth[5] = R(1e-30), MSV_E_PARAM);
    /* the thrusters' lag: tc <= MSV_CTRL_LAG_TC_MAX and dt / tc >= MSV_CTRL_POLE_DT_MIN; a
     * lag far shorter than the sample is the lag-free step */
    CASE(MPC, cfg.thrust_time_constant[0] = R(MSV_CTRL_LAG_TC_MAX), MSV_OK);
    CASE(MPC, cfg.thrust_time_constant[0] = R(1.01 * MSV_CTRL_LAG_TC_MAX), MSV_E_PARAM);
    CASE(MPC, cfg.thrust_time_constant[6] = R(1e-30), MSV_OK);
    CASE(MPC, (cfg.dt = R(MSV_CTRL_DT_MIN),
               cfg.thrust_time_constant[3] = R(1.01 * MSV_CTRL_DT_MIN / MSV_CTRL_POLE_DT_MIN)),
         MSV_E_PARAM);
    CASE(MPC, (cfg.dt = R(MSV_CTRL_DT_MIN),
               cfg.thrust_time_constant[3] = R(0.99 * MSV_CTRL_DT_MIN / MSV_CTRL_POLE_DT_MIN)),
         MSV_OK);
}

static void test_law_limits(void)
{
    const double dt = 0.05, k0k1 = (10.0 / 12.0) * (5.0 / 4.0); /* Tp = 2 s */
    /* DOB-SMC: c_s dt < 2, (c_s + k_s / layer) dt < 2, k_s <= MSV_CTRL_K_S_MAX */
    CASE(MSV_CTRL_DOB_SMC, cfg.c_s = R(0.99 * MSV_CTRL_GAIN_DT_MAX / dt), MSV_OK);
    CASE(MSV_CTRL_DOB_SMC, cfg.c_s = R(1.01 * MSV_CTRL_GAIN_DT_MAX / dt), MSV_E_PARAM);
    CASE(MSV_CTRL_DOB_SMC, cfg.boundary_layer = R(0.25), MSV_OK); /* (5 + 2) dt = 0.35 */
    /* (5 + 0.5 / layer) dt = 2 at layer = 0.5 / 35 */
    CASE(MSV_CTRL_DOB_SMC, cfg.boundary_layer = R(1.01 * 0.5 / 35.0), MSV_OK);
    CASE(MSV_CTRL_DOB_SMC, cfg.boundary_layer = R(0.99 * 0.5 / 35.0), MSV_E_PARAM);
    CASE(MSV_CTRL_DOB_SMC, cfg.boundary_layer = R(1e-30), MSV_E_PARAM); /* k_s / layer = inf */
    CASE(MSV_CTRL_DOB_SMC, (cfg.boundary_layer = R(1e-30), cfg.k_s = R(0)), MSV_OK);
    CASE(MSV_CTRL_DOB_SMC, cfg.k_s = R(MSV_CTRL_K_S_MAX), MSV_OK);
    CASE(MSV_CTRL_DOB_SMC, cfg.k_s = R(1.01 * MSV_CTRL_K_S_MAX), MSV_E_PARAM);
    /* the other kinds do not keep them */
    CASE(MPC, (cfg.c_s = R(1e6), cfg.k_s = R(1e6), cfg.boundary_layer = R(1e-6)), MSV_OK);
    CASE(MSV_CTRL_I_MPC, cfg.c_s = R(1e6), MSV_OK);

    /* I-MPC: k_i < k0 k1 min_j M_jj (the nominal loop's Routh bound), the clamp */
    {
        double bound;
        {
            msv_ctrl_config x;
            base(&x, MSV_CTRL_I_MPC);
            bound = k0k1 * m_diag_min(&x);
        }
        CASE(MSV_CTRL_I_MPC, cfg.k_i = R(0.99 * bound), MSV_OK);
        CASE(MSV_CTRL_I_MPC, cfg.k_i = R(1.01 * bound), MSV_E_PARAM);
        CASE(MPC, cfg.k_i = R(1.01 * bound), MSV_OK);
    }
    {
        /* a vehicle whose smallest M_jj is roll's, with every r_g term:
         * I_xx + m (y_g^2 + z_g^2) + K_pdot */
        msv_ctrl_config cfg;
        double bound;
        base(&cfg, MSV_CTRL_I_MPC);
        cfg.vehicle.inertia_cg[0][0] = R(100);
        cfg.vehicle.added_mass[3][3] = R(0);
        cfg.vehicle.r_g[0] = R(0.3);
        cfg.vehicle.r_g[1] = R(-0.2);
        bound = k0k1 * m_diag_min(&cfg);
        CHECK_NEAR(bound / k0k1, 100.0 + TV_MASS * (0.04 + TV_ZG * TV_ZG), 1e-9 * bound / k0k1 +
                   16.0 * TEST_EPS * TV_MASS);
        cfg.k_i = R(0.99 * bound);
        expect(&cfg, MSV_OK, __LINE__);
        cfg.k_i = R(1.01 * bound);
        expect(&cfg, MSV_E_PARAM, __LINE__);
    }
    CASE(MSV_CTRL_I_MPC, cfg.integral_limit = R(MSV_CTRL_INTEGRAL_LIMIT_MAX), MSV_OK);
    CASE(MSV_CTRL_I_MPC, cfg.integral_limit = R(1.01 * MSV_CTRL_INTEGRAL_LIMIT_MAX), MSV_E_PARAM);
    CASE(MPC, cfg.integral_limit = R(1e30), MSV_OK);
    CASE(MSV_CTRL_I_MPC, cfg.k_i = R(0), MSV_OK);
    CASE(MSV_CTRL_DOB_SMC, cfg.pitch_limit = R(MSV_PI_2), MSV_OK);
}

/* the vehicle's ranges (model.h), through msv_vehicle_check and msv_ctrl_init */
#define VCASE(stmt, want)                                           \
    do {                                                            \
        msv_ctrl_config cfg;                                        \
        base(&cfg, MPC);                                            \
        stmt;                                                       \
        CHECK_STATUS(msv_vehicle_check(&cfg.vehicle), (want));      \
        expect(&cfg, (want), __LINE__);                             \
    } while (0)
#define V cfg.vehicle

static void test_vehicle_limits(void)
{
    const double fmax = MSV_VEHICLE_FORCE_PER_MASS_MAX;
    /* mass (weight and buoyancy scale with it) */
    VCASE((V.mass = R(MSV_VEHICLE_MASS_MIN), V.weight = V.buoyancy = R(0)), MSV_OK);
    VCASE((V.mass = R(0.99 * MSV_VEHICLE_MASS_MIN), V.weight = V.buoyancy = R(0)), MSV_E_PARAM);
    VCASE(V.mass = R(MSV_VEHICLE_MASS_MAX), MSV_OK);
    VCASE(V.mass = R(1.01 * MSV_VEHICLE_MASS_MAX), MSV_E_PARAM);
    /* weight and buoyancy per kg */
    VCASE(V.weight = R(fmax * TV_MASS), MSV_OK);
    VCASE(V.weight = R(1.01 * fmax * TV_MASS), MSV_E_PARAM);
    VCASE(V.buoyancy = R(fmax * TV_MASS), MSV_OK);
    VCASE(V.buoyancy = R(1.01 * fmax * TV_MASS), MSV_E_PARAM);
    VCASE(V.buoyancy = R(-1), MSV_E_PARAM);
    VCASE((V.weight = R(1000.0 * TV_G * TV_MASS), V.buoyancy = V.weight), MSV_E_PARAM); /* t */
    /* inertia's diagonal, added mass */
    VCASE(V.inertia_cg[1][1] = R(MSV_VEHICLE_INERTIA_MIN), MSV_OK);
    VCASE(V.inertia_cg[1][1] = R(0.99 * MSV_VEHICLE_INERTIA_MIN), MSV_E_PARAM);
    VCASE(big(&V), MSV_OK);
    VCASE((big(&V), V.inertia_cg[2][2] = R(1.01 * MSV_VEHICLE_INERTIA_MAX)), MSV_E_PARAM);
    VCASE(V.inertia_cg[0][0] = R(-1), MSV_E_PARAM);
    VCASE((big(&V), V.added_mass[4][4] = R(MSV_VEHICLE_INERTIA_MAX)), MSV_OK);
    VCASE((big(&V), V.added_mass[4][4] = R(1.01 * MSV_VEHICLE_INERTIA_MAX)), MSV_E_PARAM);
    VCASE((V.added_mass[0][4] = V.added_mass[4][0] = R(-1.01 * MSV_VEHICLE_INERTIA_MAX)),
          MSV_E_PARAM);
    /* the spread of M's diagonal (a yaw inertia of 1e10 kg m^2 against 4.4e4 kg in heave) is
     * float's SPD test's to refuse, not a range's */
    VCASE(V.inertia_cg[2][2] = R(1e10), IS_FLOAT ? MSV_E_NOT_SPD : MSV_OK);
    /* lengths: CG, CB, thrusters; a CG 1 km off spreads M's diagonal by m r_g^2 / m = 1e6 */
    VCASE(V.r_g[2] = R(MSV_VEHICLE_LENGTH_MAX), IS_FLOAT ? MSV_E_NOT_SPD : MSV_OK);
    VCASE(V.r_g[2] = R(1.01 * MSV_VEHICLE_LENGTH_MAX), MSV_E_PARAM);
    VCASE(V.r_g[0] = R(-1.01 * MSV_VEHICLE_LENGTH_MAX), MSV_E_PARAM);
    VCASE(V.r_g[1] = R(1.01 * MSV_VEHICLE_LENGTH_MAX), MSV_E_PARAM);
    VCASE(V.r_b[0] = R(-MSV_VEHICLE_LENGTH_MAX), MSV_OK);
    VCASE(V.r_b[1] = R(-1.01 * MSV_VEHICLE_LENGTH_MAX), MSV_E_PARAM);
    VCASE(V.thruster_pos[7][1] = R(1.01 * MSV_VEHICLE_LENGTH_MAX), MSV_E_PARAM);
    VCASE(V.thruster_pos[7][1] = R(MSV_VEHICLE_LENGTH_MAX), MSV_OK);
}

/* the standalone observer and MPC gains (ndob.h, mpc.h): the controller's ranges, each
 * limit just inside and just beyond (1 % either way, far above float's rounding of the
 * products), nothing written on refusal, and the gains finite when accepted */
static void test_standalone_limits(void)
{
    static const struct {
        double h, bw, other; /* bandwidth: axis 3's; other: the other axes' */
        msv_status want;
    } nd[] = {
        {MSV_NDOB_H_MIN, 1.0, 1.0, MSV_OK},
        {0.99 * MSV_NDOB_H_MIN, 1.0, 1.0, MSV_E_DT},
        {MSV_NDOB_H_MAX, 1.0, 1.0, MSV_OK},
        {1.01 * MSV_NDOB_H_MAX, 1.0, 1.0, MSV_E_DT},
        {1e-30, 70.0, 70.0, MSV_E_DT},
        {1e30, 70.0, 70.0, MSV_E_DT},
        {0.05, 1.01 * MSV_NDOB_POLE_MIN / 0.05, 70.0, MSV_OK},
        {0.05, 0.99 * MSV_NDOB_POLE_MIN / 0.05, 70.0, MSV_E_BANDWIDTH},
        {0.05, 0.99 * MSV_NDOB_POLE_MAX / 0.05, 70.0, MSV_OK},
        {0.05, 1.01 * MSV_NDOB_POLE_MAX / 0.05, 70.0, MSV_E_BANDWIDTH},
        {0.05, 1e-30, 70.0, MSV_E_BANDWIDTH},
        {0.05, 1e30, 70.0, MSV_E_BANDWIDTH},
        {0.05, 70.0, 70.0, MSV_OK}, /* the letter's Lambda dt = 3.5 */
    };
    static const struct {
        double Tp;
        msv_status want;
    } tp[] = {
        {2.0, MSV_OK}, {MSV_MPC_TP_MAX, MSV_OK}, {1.01 * MSV_MPC_TP_MAX, MSV_E_HORIZON},
        {MSV_MPC_TP_MIN, MSV_OK}, {0.99 * MSV_MPC_TP_MIN, MSV_E_HORIZON},
        {0.0, MSV_E_HORIZON}, {-1.0, MSV_E_HORIZON}, {1e-20, MSV_E_HORIZON},
        {1e-30, MSV_E_HORIZON}, /* the issue's Tp = 1e-20 (k0 = inf in float) */
    };
    unsigned k, j;
    for (k = 0; k < sizeof nd / sizeof nd[0]; ++k) {
        msv_ndob o;
        msv_real bw[6];
        msv_status st;
        memset(&o, 0xA5, sizeof o);
        for (j = 0; j < 6u; ++j) {
            bw[j] = R(j == 3u ? nd[k].bw : nd[k].other);
        }
        st = msv_ndob_init(&o, bw, R(nd[k].h));
        if (st != nd[k].want) {
            fprintf(stderr, "ndob case %u: h %g, bandwidth %g: status %d, want %d\n", k, nd[k].h,
                    nd[k].bw, (int)st, (int)nd[k].want);
        }
        CHECK(st == nd[k].want);
        if (st == MSV_OK) {
            for (j = 0; j < 6u; ++j) {
                CHECK(o.phi[j] >= R(0) && o.phi[j] < R(1));
            }
        } else {
            CHECK(o.initialised == 0xA5u); /* nothing written */
        }
    }
    for (k = 0; k < sizeof tp / sizeof tp[0]; ++k) {
        msv_real k0 = R(-7), k1 = R(-7);
        const msv_status st = msv_mpc_gains(R(tp[k].Tp), 0u, &k0, &k1);
        CHECK(st == tp[k].want);
        if (st == MSV_OK) {
            CHECK(isfinite((double)k0) && isfinite((double)k1) && k0 > R(0) && k1 > R(0));
        } else {
            CHECK(k0 == R(-7) && k1 == R(-7));
        }
    }
    /* the controller's limits are these (one home: ndob.h, mpc.h) */
    CHECK(MSV_CTRL_DT_MIN == MSV_NDOB_H_MIN && MSV_CTRL_DT_MAX == MSV_NDOB_H_MAX);
    CHECK(MSV_CTRL_POLE_DT_MIN == MSV_NDOB_POLE_MIN && MSV_CTRL_POLE_DT_MAX == MSV_NDOB_POLE_MAX);
    CHECK(MSV_CTRL_TP_MAX == MSV_MPC_TP_MAX);
    CHECK(MSV_MPC_TP_MIN == 1.25 * MSV_CTRL_DT_MIN);
}

int main(void)
{
    test_standalone_limits();
    test_issue_settings_are_refused();
    test_timing_limits();
    test_filter_and_lag_limits();
    test_law_limits();
    test_vehicle_limits();
    return check_report("test_ranges");
}
