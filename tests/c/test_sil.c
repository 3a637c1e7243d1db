/* The SIL loop in C (msvctl/ground/sil.h): a run equals the same loop written out by hand
 * with msv_ctrl_step and msv_plant_step (bit for bit), a run in pieces equals one call,
 * the sensor model (latency, additive error, quantisation, NaN and freeze drop-outs), the
 * fault schedule with the DOF and axes lost (every thruster failed: error steps, the run
 * goes on), released-reference guidance (and its NaN rate
 * at a drop-out or at the gimbal pose), and every error with the stage and step it names. */
#include <limits.h>

#include "msvctl/ground/sil.h"
#include "test_vehicle.h"

#define N 24u
#define NSUB 2u
#define NROW (2u * NSUB * N + 1u)
#define NT 8u
#define DT 0.05
#define LATERALS ((1 << 6) | (1 << 7)) /* the two lateral thrusters: sway-yaw is lost */

typedef struct run_bufs {
    msv_real eta_r[6 * N], eta_dot_r[6 * N], eta_ddot_r[6 * N];
    msv_real d[6 * NROW], cur[6 * NROW];
    int64_t f_plant[N], f_ctrl[N];
    msv_real additive[12 * N];
    unsigned char dropout[12 * N];
    msv_sil_sensors sens;
    msv_sil_setup su;
    /* logs */
    msv_real eta[6 * (N + 1)], nu[6 * (N + 1)], eta_meas[6 * N], nu_meas[6 * N];
    msv_real thrust[NT * N], thrust_applied[NT * N], tau[6 * N], tau_ach[6 * N];
    msv_real w_hat[6 * N], w_true[6 * N];
    int64_t sat[N], status[N], lost[N], axes[N];
    msv_sil_log log;
    msv_ctrl ctrl;
    msv_plant plant;
    msv_real eta0[6], nu0[6];
} run_bufs;

static void vehicles(msv_vehicle *nominal, msv_vehicle *truth)
{
    unsigned j;
    test_vehicle(nominal);
    *truth = *nominal;
    truth->mass = R(1.1 * TV_MASS);
    for (j = 0; j < 6; ++j) {
        truth->d_lin[j] = R(1.1) * nominal->d_lin[j];
    }
}

/* a run with nothing switched on: a straight dive at 0.2 m/s, a varying disturbance */
static void setup(run_bufs *b)
{
    msv_vehicle nominal, truth;
    msv_ctrl_config cfg;
    unsigned k, j;
    memset(b, 0, sizeof *b);
    vehicles(&nominal, &truth);
    CHECK_STATUS(msv_ctrl_config_default(&cfg), MSV_OK);
    cfg.vehicle = nominal;
    cfg.dt = R(DT);
    CHECK_STATUS(msv_ctrl_init(&b->ctrl, &cfg), MSV_OK);
    CHECK_STATUS(msv_plant_init(&b->plant, &truth, &nominal), MSV_OK);
    for (k = 0; k < N; ++k) {
        b->eta_r[6 * k + 0] = R(0.2 * DT * k);
        b->eta_r[6 * k + 2] = R(0.1 * DT * k);
        b->eta_dot_r[6 * k + 0] = R(0.2);
        b->eta_dot_r[6 * k + 2] = R(0.1);
    }
    for (k = 0; k < NROW; ++k) {
        for (j = 0; j < 6; ++j) {
            b->d[6 * k + j] = R(200.0 * sin(0.01 * (double)(k + 7 * j)));
        }
        b->cur[6 * k + 0] = R(0.1); /* 0.1 m/s north, constant */
    }
    b->eta0[0] = R(0.01);
    b->nu0[0] = R(0.2);
    b->nu0[2] = R(0.1);
    b->su.n_steps = N;
    b->su.n_sub = NSUB;
    b->su.h = R(DT / NSUB);
    b->su.eta_r = b->eta_r;
    b->su.eta_dot_r = b->eta_dot_r;
    b->su.eta_ddot_r = b->eta_ddot_r;
    b->su.d = b->d;
    b->sens.additive = b->additive;
    b->sens.dropout = b->dropout;
    b->log.eta = b->eta;
    b->log.nu = b->nu;
    b->log.eta_meas = b->eta_meas;
    b->log.nu_meas = b->nu_meas;
    b->log.thrust = b->thrust;
    b->log.thrust_applied = b->thrust_applied;
    b->log.tau = b->tau;
    b->log.tau_achieved = b->tau_ach;
    b->log.w_hat = b->w_hat;
    b->log.w_true = b->w_true;
    b->log.sat_mask = b->sat;
    b->log.status = b->status;
    b->log.lost_dof = b->lost;
    b->log.lost_axes = b->axes;
}

/* everything on: sensors, current, thruster dynamics, faults, feedback, release */
static void setup_sea(run_bufs *b)
{
    msv_real tc[NT], rate[NT];
    unsigned k, j;
    setup(b);
    for (j = 0; j < NT; ++j) {
        tc[j] = R(0.3);
        rate[j] = R(2000.0);
    }
    CHECK_STATUS(msv_plant_set_thrusters(&b->plant, tc, rate, NULL), MSV_OK);
    for (k = 0; k < N; ++k) {
        b->f_plant[k] = (k >= 6u) ? LATERALS : 0;
        b->f_ctrl[k] = (k >= 8u) ? LATERALS : 0;
        for (j = 0; j < 12; ++j) {
            b->additive[12 * k + j] = R(1e-3 * sin((double)(3 * k + j)));
        }
    }
    b->sens.latency[0] = 2u;
    b->sens.quantisation[1] = R(0.05);
    b->dropout[12 * 3 + 6] = MSV_SIL_NAN;
    b->dropout[12 * 5 + 2] = MSV_SIL_FREEZE;
    b->dropout[12 * 6 + 2] = MSV_SIL_FREEZE;
    b->dropout[12 * 0 + 3] = MSV_SIL_FREEZE; /* at k = 0: nothing to repeat, kept */
    b->dropout[12 * 9 + 10] = MSV_SIL_FREEZE; /* q */
    b->su.sensors = &b->sens;
    b->su.current = b->cur;
    b->su.f_plant = b->f_plant;
    b->su.f_ctrl = b->f_ctrl;
    b->su.sea = 1;
    b->su.feedback = 1;
    b->su.release = 1;
}

static msv_status run_all(run_bufs *b, msv_sil_state *s)
{
    msv_status st = msv_sil_start(s, &b->plant, &b->su, b->eta0, b->nu0);
    if (st != MSV_OK) {
        return st;
    }
    return msv_sil_run(s, &b->ctrl, &b->plant, &b->su, &b->log, N);
}

static int same_logs(const run_bufs *a, const run_bufs *b)
{
    return memcmp(a->eta, b->eta, sizeof a->eta) == 0 && memcmp(a->nu, b->nu, sizeof a->nu) == 0 &&
           memcmp(a->eta_meas, b->eta_meas, sizeof a->eta_meas) == 0 &&
           memcmp(a->nu_meas, b->nu_meas, sizeof a->nu_meas) == 0 &&
           memcmp(a->thrust, b->thrust, sizeof a->thrust) == 0 &&
           memcmp(a->thrust_applied, b->thrust_applied, sizeof a->thrust_applied) == 0 &&
           memcmp(a->tau, b->tau, sizeof a->tau) == 0 &&
           memcmp(a->tau_ach, b->tau_ach, sizeof a->tau_ach) == 0 &&
           memcmp(a->w_hat, b->w_hat, sizeof a->w_hat) == 0 &&
           memcmp(a->w_true, b->w_true, sizeof a->w_true) == 0 &&
           memcmp(a->sat, b->sat, sizeof a->sat) == 0 &&
           memcmp(a->status, b->status, sizeof a->status) == 0 &&
           memcmp(a->lost, b->lost, sizeof a->lost) == 0 &&
           memcmp(a->axes, b->axes, sizeof a->axes) == 0;
}

static run_bufs A, B; /* test data, not library state */

static void test_plain_run_is_the_loop_by_hand(void)
{
    msv_sil_state s;
    msv_real eta[6], nu[6], w[6], acc[6], zero[NT];
    msv_ctrl_input in;
    msv_ctrl_output out;
    unsigned k, j;
    setup(&A);
    setup(&B); /* a second, fresh controller and plant for the loop by hand */
    CHECK_STATUS(run_all(&A, &s), MSV_OK);
    CHECK(s.k == N && s.fail_stage == MSV_SIL_STAGE_NONE);
    memset(zero, 0, sizeof zero);
    memcpy(eta, B.eta0, sizeof eta);
    memcpy(nu, B.nu0, sizeof nu);
    CHECK_STATUS(msv_plant_accel(&B.plant, eta, nu, zero, B.d, NULL, acc, w), MSV_OK);
    for (k = 0; k < N; ++k) {
        for (j = 0; j < 6; ++j) {
            CHECK(A.eta[6 * k + j] == eta[j] && A.nu[6 * k + j] == nu[j]);
            CHECK(A.eta_meas[6 * k + j] == eta[j] && A.nu_meas[6 * k + j] == nu[j]);
            CHECK(A.w_true[6 * k + j] == w[j]);
            in.eta[j] = eta[j];
            in.nu[j] = nu[j];
            in.eta_r[j] = B.eta_r[6 * k + j];
            in.eta_dot_r[j] = B.eta_dot_r[6 * k + j];
            in.eta_ddot_r[j] = B.eta_ddot_r[6 * k + j];
        }
        CHECK_STATUS(msv_ctrl_step(&B.ctrl, &in, &out), MSV_OK);
        CHECK(A.status[k] == 0 && A.sat[k] == (int64_t)out.sat_mask);
        CHECK(A.lost[k] == 0 && A.axes[k] == 0);
        for (j = 0; j < 6; ++j) {
            CHECK(A.tau[6 * k + j] == out.tau_cmd[j] && A.w_hat[6 * k + j] == out.w_hat[j]);
            CHECK(A.tau_ach[6 * k + j] == out.tau_achieved[j]);
        }
        for (j = 0; j < NT; ++j) {
            CHECK(A.thrust[NT * k + j] == out.thrust[j]);
            CHECK(A.thrust_applied[NT * k + j] == out.thrust[j]);
        }
        CHECK_STATUS(msv_plant_step(&B.plant, eta, nu, out.thrust, &B.d[6 * 2 * NSUB * k], NSUB,
                                    R(DT / NSUB), w, NULL),
                     MSV_OK);
    }
    for (j = 0; j < 6; ++j) {
        CHECK(A.eta[6 * N + j] == eta[j] && A.nu[6 * N + j] == nu[j]);
    }
    CHECK(fabs((double)A.eta[6 * N + 2] - 0.1 * DT * N) < 0.01); /* it dives as asked */
}

static void test_pieces_equal_one_call(void)
{
    const unsigned long ends[] = {1u, 5u, 5u, 13u, N, N};
    msv_sil_state s;
    unsigned i;
    setup_sea(&A);
    setup_sea(&B);
    CHECK_STATUS(run_all(&A, &s), MSV_OK);
    CHECK_STATUS(msv_sil_start(&s, &B.plant, &B.su, B.eta0, B.nu0), MSV_OK);
    for (i = 0; i < sizeof ends / sizeof ends[0]; ++i) {
        CHECK_STATUS(msv_sil_run(&s, &B.ctrl, &B.plant, &B.su, &B.log, ends[i]), MSV_OK);
        CHECK(s.k == ends[i]);
    }
    CHECK(same_logs(&A, &B));
    CHECK(memcmp(&A.ctrl, &B.ctrl, sizeof A.ctrl) == 0);
}

static void test_sensors(void)
{
    msv_sil_state s;
    unsigned k, j;
    setup_sea(&A);
    A.su.f_ctrl = NULL; /* no faults, no release: only the sensors matter here */
    A.su.release = 0;
    CHECK_STATUS(run_all(&A, &s), MSV_OK);
    for (k = 0; k < N; ++k) {
        const unsigned lag = (k >= 2u) ? k - 2u : 0u;
        const msv_real q = R(0.05);
        msv_real y = A.eta[6 * k + 1] + A.additive[12 * k + 1];
        /* x: the truth two samples ago plus the additive error */
        CHECK(A.eta_meas[6 * k] == A.eta[6 * lag] + A.additive[12 * k]);
        /* y: rounded to the quantisation step */
        y = q * (msv_real)rint((double)(y / q));
        CHECK(A.eta_meas[6 * k + 1] == y);
        CHECK(A.lost[k] == 0 && A.axes[k] == 0);
        for (j = 3; j < 6; ++j) {
            CHECK(A.eta_meas[6 * k + j] == A.eta[6 * k + j] + A.additive[12 * k + j]);
        }
        if (k != 3u) {
            CHECK(A.status[k] == MSV_OK);
        }
    }
    /* NaN drop-out of u at k = 3: the controller refuses, the safe output is logged */
    CHECK(isnan((double)A.nu_meas[6 * 3]));
    CHECK(A.status[3] == MSV_E_NONFINITE && A.sat[3] == 0);
    for (j = 0; j < 6; ++j) {
        CHECK(A.tau[6 * 3 + j] == R(0) && A.tau_ach[6 * 3 + j] == R(0) && A.w_hat[6 * 3 + j] == R(0));
    }
    for (j = 0; j < NT; ++j) {
        CHECK(A.thrust[NT * 3 + j] == R(0));
    }
    /* freeze of z at k = 5, 6 repeats the output of k = 4 */
    CHECK(A.eta_meas[6 * 5 + 2] == A.eta_meas[6 * 4 + 2]);
    CHECK(A.eta_meas[6 * 6 + 2] == A.eta_meas[6 * 4 + 2]);
    CHECK(A.eta_meas[6 * 7 + 2] != A.eta_meas[6 * 4 + 2]);
    CHECK(A.nu_meas[6 * 9 + 4] == A.nu_meas[6 * 8 + 4]);
    CHECK(A.eta_meas[6 * 0 + 3] == A.eta[3] + A.additive[3]);
    /* the plant's faults from k = 6 (thrusters with dynamics, failed ones at zero) */
    for (k = 6; k < N; ++k) {
        CHECK(A.thrust_applied[NT * k + 6] == R(0) && A.thrust_applied[NT * k + 7] == R(0));
    }
    CHECK(A.thrust_applied[NT * 1 + 0] != A.thrust[NT * 1 + 0]); /* the lag */
    /* the sea without a current and without plant faults */
    setup_sea(&B);
    B.su.current = NULL;
    B.su.f_plant = NULL;
    B.su.f_ctrl = NULL;
    CHECK_STATUS(run_all(&B, &s), MSV_OK);
    CHECK(B.thrust_applied[NT * 7 + 6] != R(0) && B.eta[6 * N] != A.eta[6 * N]);
}

static void test_faults_and_release(void)
{
    msv_sil_state s;
    unsigned k;
    int differs = 0;
    setup_sea(&A);
    setup_sea(&B);
    B.su.release = 0;
    CHECK_STATUS(run_all(&A, &s), MSV_OK);
    CHECK(s.known == (unsigned)LATERALS && s.lost_dof >= 1u);
    CHECK(s.release_mask == msv_sil_release_mask(s.lost_axes) && s.release_mask != 0u);
    CHECK_STATUS(run_all(&B, &s), MSV_OK);
    CHECK(s.release_mask == 0u && s.lost_axes != 0u);
    for (k = 0; k < N; ++k) {
        if (k < 8u) {
            CHECK(A.lost[k] == 0 && A.axes[k] == 0);
            CHECK(memcmp(&A.thrust[NT * k], &B.thrust[NT * k], NT * sizeof(msv_real)) == 0);
        } else {
            CHECK(A.lost[k] == (int64_t)(6u - A.ctrl.alloc.rank));
            CHECK(A.axes[k] == (int64_t)A.ctrl.alloc.lost_axis_mask && A.axes[k] != 0);
            CHECK((A.axes[k] & 0x22) == 0x22); /* sway and yaw */
            CHECK(A.thrust[NT * k + 6] == R(0) && A.thrust[NT * k + 7] == R(0));
            differs |= memcmp(&A.thrust[NT * k], &B.thrust[NT * k], NT * sizeof(msv_real)) != 0;
        }
    }
    CHECK(differs); /* the released reference changed the demand */
    CHECK(msv_sil_release_mask(0u) == 0u);
    CHECK(msv_sil_release_mask(1u << 1) == 0x3u);           /* sway -> x, y */
    CHECK(msv_sil_release_mask(1u << 0 | 1u << 2) == 0x7u); /* surge, heave -> x, y, z */
    CHECK(msv_sil_release_mask(0x38u) == 0x38u);            /* roll pitch yaw -> the angles */
}

/* every thruster failed (k = 10 .. 15): the run goes on with the safe output, each step's
 * status MSV_E_NO_THRUST and all 6 DOF lost; the laterals back at k = 16: steps again */
static void test_all_thrusters_failed(void)
{
    msv_sil_state s;
    unsigned k, i;
    setup_sea(&A);
    for (k = 10u; k < N; ++k) {
        A.f_ctrl[k] = (k < 16u) ? 0xFF : LATERALS;
    }
    CHECK_STATUS(run_all(&A, &s), MSV_OK);
    CHECK(s.known == (unsigned)LATERALS);
    for (k = 10u; k < N; ++k) { /* (the NaN drop-out of setup_sea is at k = 3) */
        const int none = k < 16u;
        CHECK(A.status[k] == (none ? MSV_E_NO_THRUST : MSV_OK));
        CHECK(!none || A.lost[k] == 6);
        for (i = 0; i < NT && none; ++i) {
            CHECK(A.thrust[NT * k + i] == R(0));
        }
    }
    CHECK(A.lost[N - 1] == (int64_t)(6u - A.ctrl.alloc.rank) && A.lost[N - 1] < 6);
}

/* released axes whose rate cannot be formed: a drop-out, or the gimbal pose */
static void test_release_nan_rate(void)
{
    msv_sil_state s;
    unsigned k;
    setup_sea(&A);
    for (k = 0; k < N; ++k) {
        A.f_ctrl[k] = LATERALS; /* known from the start: x, y and psi released */
    }
    /* measured pitch 90 deg at k = 2: quantised to pi / 2 (0 elsewhere), inside the gimbal
     * threshold of msv_model_J */
    A.additive[12 * 2 + 4] = R(TEST_PI / 2.0);
    A.sens.quantisation[4] = R(TEST_PI / 2.0);
    CHECK_STATUS(run_all(&A, &s), MSV_OK);
    CHECK(A.status[2] == MSV_E_NONFINITE); /* the rate is NaN: refused before the pitch */
    CHECK(A.status[3] == MSV_E_NONFINITE); /* the u drop-out */
    CHECK(A.status[4] == MSV_OK);
    A.dropout[12 * 5 + 0] = MSV_SIL_NAN; /* x lost: the released x rate is NaN */
    CHECK_STATUS(run_all(&A, &s), MSV_OK);
    CHECK(A.status[5] == MSV_E_NONFINITE && A.status[6] == MSV_OK);
    setup_sea(&B);
    memcpy(B.f_ctrl, A.f_ctrl, sizeof B.f_ctrl);
    B.additive[12 * 2 + 4] = R(TEST_PI / 2.0);
    B.sens.quantisation[4] = R(TEST_PI / 2.0);
    B.su.release = 0;
    CHECK_STATUS(run_all(&B, &s), MSV_OK);
    CHECK(B.status[2] == MSV_E_PITCH); /* without release: the pitch limit */
}

static void test_errors(void)
{
    msv_sil_state s, z;
    msv_sil_setup su;
    msv_plant p0;
    run_bufs *b = &A;
    setup(b);
    memset(&z, 0, sizeof z);
    memset(&p0, 0, sizeof p0);
    CHECK_STATUS(msv_sil_start(NULL, &b->plant, &b->su, b->eta0, b->nu0), MSV_E_NULL);
    CHECK_STATUS(msv_sil_start(&s, NULL, &b->su, b->eta0, b->nu0), MSV_E_NULL);
    CHECK(s.fail_stage == MSV_SIL_STAGE_ARGS && s.started == 0);
    CHECK_STATUS(msv_sil_start(&s, &b->plant, NULL, b->eta0, b->nu0), MSV_E_NULL);
    CHECK_STATUS(msv_sil_start(&s, &b->plant, &b->su, NULL, b->nu0), MSV_E_NULL);
    CHECK_STATUS(msv_sil_start(&s, &b->plant, &b->su, b->eta0, NULL), MSV_E_NULL);
    CHECK_STATUS(msv_sil_start(&s, &p0, &b->su, b->eta0, b->nu0), MSV_E_PARAM);
#define SETUP_CASE(stmt)                                                              \
    do {                                                                              \
        su = b->su;                                                                   \
        stmt;                                                                         \
        CHECK_STATUS(msv_sil_start(&s, &b->plant, &su, b->eta0, b->nu0), MSV_E_PARAM); \
        CHECK(s.fail_stage == MSV_SIL_STAGE_ARGS);                                    \
    } while (0)
    SETUP_CASE(su.n_steps = 0u);
    SETUP_CASE(su.n_sub = 0u);
    SETUP_CASE(su.n_sub = MSV_PLANT_MAX_SUBSTEPS + 1u);
    SETUP_CASE(su.h = R(0));
    SETUP_CASE(su.h = R(INFINITY));
    SETUP_CASE(su.h = R(NAN));
    SETUP_CASE(su.eta_r = NULL);
    SETUP_CASE(su.eta_dot_r = NULL);
    SETUP_CASE(su.eta_ddot_r = NULL);
    SETUP_CASE(su.d = NULL);
    b->su.sensors = &b->sens;
    SETUP_CASE(b->sens.latency[5] = N);
    b->sens.latency[5] = 0u;
    SETUP_CASE(b->sens.quantisation[11] = R(-1));
    SETUP_CASE(b->sens.quantisation[11] = R(NAN));
    SETUP_CASE(b->sens.quantisation[11] = R(INFINITY));
    b->sens.quantisation[11] = R(0);
    SETUP_CASE(b->sens.additive = NULL);
    b->sens.additive = b->additive;
    SETUP_CASE(b->sens.dropout = NULL);
    b->sens.dropout = b->dropout;
#undef SETUP_CASE
    /* the plant refuses the initial state */
    b->eta0[4] = R(NAN);
    CHECK_STATUS(msv_sil_start(&s, &b->plant, &b->su, b->eta0, b->nu0), MSV_E_NONFINITE);
    CHECK(s.fail_stage == MSV_SIL_STAGE_START && s.started == 0);
    b->eta0[4] = R(0);

    /* msv_sil_run's arguments */
    CHECK_STATUS(msv_sil_run(NULL, &b->ctrl, &b->plant, &b->su, &b->log, N), MSV_E_NULL);
    CHECK_STATUS(msv_sil_run(&z, &b->ctrl, &b->plant, &b->su, &b->log, N), MSV_E_NOT_INIT);
    CHECK(z.fail_stage == MSV_SIL_STAGE_NONE); /* a state never started is left alone */
#define RUN_CASE(stmt, call, want)                                                    \
    do {                                                                              \
        CHECK_STATUS(msv_sil_start(&s, &b->plant, &b->su, b->eta0, b->nu0), MSV_OK);  \
        stmt;                                                                         \
        CHECK_STATUS(call, want);                                                     \
        CHECK(s.fail_stage == MSV_SIL_STAGE_ARGS && s.fail_step == 0u);               \
        /* a failed run cannot go on */                                               \
        CHECK_STATUS(msv_sil_run(&s, &b->ctrl, &b->plant, &b->su, &b->log, N),        \
                     MSV_E_NOT_INIT);                                                 \
    } while (0)
    RUN_CASE((void)0, msv_sil_run(&s, NULL, &b->plant, &b->su, &b->log, N), MSV_E_NULL);
    RUN_CASE((void)0, msv_sil_run(&s, &b->ctrl, NULL, &b->su, &b->log, N), MSV_E_NULL);
    RUN_CASE((void)0, msv_sil_run(&s, &b->ctrl, &b->plant, NULL, &b->log, N), MSV_E_NULL);
    RUN_CASE((void)0, msv_sil_run(&s, &b->ctrl, &b->plant, &b->su, NULL, N), MSV_E_NULL);
    {
        msv_real **fields[] = {&b->log.eta, &b->log.nu, &b->log.eta_meas, &b->log.nu_meas,
                               &b->log.thrust, &b->log.thrust_applied, &b->log.tau,
                               &b->log.tau_achieved, &b->log.w_hat, &b->log.w_true};
        int64_t **ints[] = {&b->log.sat_mask, &b->log.status, &b->log.lost_dof,
                            &b->log.lost_axes};
        unsigned i;
        for (i = 0; i < sizeof fields / sizeof fields[0]; ++i) {
            msv_real *keep = *fields[i];
            RUN_CASE(*fields[i] = NULL,
                     msv_sil_run(&s, &b->ctrl, &b->plant, &b->su, &b->log, N), MSV_E_NULL);
            *fields[i] = keep;
        }
        for (i = 0; i < sizeof ints / sizeof ints[0]; ++i) {
            int64_t *keep = *ints[i];
            RUN_CASE(*ints[i] = NULL,
                     msv_sil_run(&s, &b->ctrl, &b->plant, &b->su, &b->log, N), MSV_E_NULL);
            *ints[i] = keep;
        }
    }
    RUN_CASE((void)0, msv_sil_run(&s, &b->ctrl, &b->plant, &b->su, &b->log, N + 1u),
             MSV_E_PARAM);
    RUN_CASE(b->su.n_sub = 0u, msv_sil_run(&s, &b->ctrl, &b->plant, &b->su, &b->log, N),
             MSV_E_PARAM);
    b->su.n_sub = NSUB;
    {
        msv_ctrl c0 = b->ctrl;
        c0.initialised = 0;
        RUN_CASE((void)0, msv_sil_run(&s, &c0, &b->plant, &b->su, &b->log, N), MSV_E_PARAM);
        c0 = b->ctrl;
        c0.alloc.n = NT - 1u; /* a controller of another vehicle */
        RUN_CASE((void)0, msv_sil_run(&s, &c0, &b->plant, &b->su, &b->log, N), MSV_E_PARAM);
    }
    CHECK_STATUS(msv_sil_start(&s, &b->plant, &b->su, b->eta0, b->nu0), MSV_OK);
    CHECK_STATUS(msv_sil_run(&s, &b->ctrl, &b->plant, &b->su, &b->log, 5u), MSV_OK);
    CHECK_STATUS(msv_sil_run(&s, &b->ctrl, &b->plant, &b->su, &b->log, 3u), MSV_E_PARAM);
    CHECK(s.fail_stage == MSV_SIL_STAGE_ARGS && s.fail_step == 5u);
#undef RUN_CASE
}

/* failures inside the loop: what failed, at which step, the logs before it kept */
static void test_failures_in_the_loop(void)
{
    const int64_t bad_masks[] = {1 << 9, -1, (int64_t)UINT_MAX + 1};
    msv_sil_state s;
    unsigned i, j;
    for (i = 0; i < sizeof bad_masks / sizeof bad_masks[0]; ++i) {
        msv_status want = MSV_E_PARAM; /* not a mask at all */
        setup_sea(&A);
        if (i == 0u) { /* a thruster the vehicle does not have: what set_faults says */
            msv_ctrl c = A.ctrl;
            want = msv_ctrl_set_faults(&c, 1u << 9, NULL);
            CHECK(want != MSV_OK);
        }
        A.f_ctrl[10] = bad_masks[i];
        CHECK_STATUS(run_all(&A, &s), want);
        CHECK(s.fail_stage == MSV_SIL_STAGE_FAULTS && s.fail_step == 10u);
        CHECK(A.status[9] == MSV_OK && A.eta[6 * 10 + 2] != R(0)); /* logged up to there */
    }
    setup_sea(&A);
    A.f_plant[7] = -1;
    CHECK_STATUS(run_all(&A, &s), MSV_E_PARAM);
    CHECK(s.fail_stage == MSV_SIL_STAGE_PLANT && s.fail_step == 7u);
    /* the plant diverges: an absurd disturbance in step 12 */
    setup(&A);
    for (j = 0; j < 6; ++j) {
        A.d[6 * (2 * NSUB * 12 + 1) + j] = R(sizeof(msv_real) == 4 ? 1e38 : 1e300);
    }
    CHECK_STATUS(run_all(&A, &s), MSV_E_NONFINITE);
    CHECK(s.fail_stage == MSV_SIL_STAGE_PLANT && s.fail_step == 12u);
}

int main(void)
{
    test_plain_run_is_the_loop_by_hand();
    test_pieces_equal_one_call();
    test_sensors();
    test_faults_and_release();
    test_release_nan_rate();
    test_errors();
    test_failures_in_the_loop();
    test_all_thrusters_failed();
    return check_report("test_sil");
}
