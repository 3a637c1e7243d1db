/* The controller's smaller state (issue 9, RAM): the observer keeps nu_{k-1} and the one
 * difference n_{k-1} - B T_{k-1} (ndob.h). report_applied turns the stored difference into
 * n_{k-1} - B T for the thrust really applied (unchanged, bit for bit, when it is the thrust
 * the step returned); the differences that overflow are refused with nothing written. */
#include "test_vehicle.h"

#define MAX_REAL (sizeof(msv_real) == sizeof(float) ? (double)FLT_MAX : DBL_MAX)

/* unit mass and inertia, six thrusters in axis pairs: 0 and 1 surge at y = +-1, 2 and 3
 * sway at z = +-1, 4 and 5 heave at x = +-1 (rank 6, no limits, no restoring) */
static void cross_config(msv_ctrl_config *x, msv_ctrl_kind kind)
{
    static const double pos[6][3] = {{0, 1, 0}, {0, -1, 0}, {0, 0, 1},
                                     {0, 0, -1}, {1, 0, 0}, {-1, 0, 0}};
    unsigned i;
    CHECK_STATUS(msv_ctrl_config_default(x), MSV_OK);
    x->kind = kind;
    memset(&x->vehicle, 0, sizeof x->vehicle);
    x->vehicle.mass = R(1);
    for (i = 0; i < 3; ++i) {
        x->vehicle.inertia_cg[i][i] = R(1);
    }
    x->vehicle.n_thrusters = 6u;
    for (i = 0; i < 6u; ++i) {
        x->vehicle.thruster_pos[i][0] = R(pos[i][0]);
        x->vehicle.thruster_pos[i][1] = R(pos[i][1]);
        x->vehicle.thruster_pos[i][2] = R(pos[i][2]);
        x->vehicle.thruster_dir[i][i / 2u] = R(1);
    }
}

/* n_k - tau_achieved of finite terms beyond the largest value: the step fails (only the
 * re-prime flag changes). Surge: n = d_lin u = 0.5 MAX, the held estimate 0.6 MAX and
 * M nu_dot = -0.6 MAX give tau = -0.7 MAX (finite), achieved exactly; n - tau = 1.2 MAX. */
static void test_step_refuses_an_overflowing_drive_term(void)
{
    msv_ctrl_config cfg;
    msv_ctrl c, before;
    msv_ctrl_input in;
    msv_ctrl_output out;
    cross_config(&cfg, MSV_CTRL_DOB_MPC);
    cfg.vehicle.d_lin[0] = R(0.5 * MAX_REAL);
    CHECK_STATUS(msv_ctrl_init(&c, &cfg), MSV_OK);
    c.ndob.w_hat[0] = R(0.6 * MAX_REAL); /* held: the first sample re-primes */
    memset(&in, 0, sizeof in);
    in.nu[0] = R(1);
    in.eta_dot_r[0] = R(1);
    in.eta_ddot_r[0] = R(-0.6 * MAX_REAL);
    before = c;
    before.reprime = 1u;
    CHECK_STATUS(msv_ctrl_step(&c, &in, &out), MSV_E_NONFINITE);
    CHECK(memcmp(&before, &c, sizeof c) == 0);
    CHECK(test_maxabs(out.thrust, MSV_MAX_THRUSTERS) == 0.0);
    /* the same with an estimate of 0.1 MAX: n - tau = 0.5 + 0.2 = 0.7 MAX, accepted */
    c.ndob.w_hat[0] = R(0.1 * MAX_REAL);
    in.eta_ddot_r[0] = R(-0.6 * MAX_REAL);
    CHECK_STATUS(msv_ctrl_step(&c, &in, &out), MSV_OK);
    CHECK_NEAR(c.ndob.n_tau_prev[0], 0.7 * MAX_REAL,
               16.0 * TEST_EPS * MAX_REAL);
}

/* report_applied: the thrust the step returned leaves the stored difference as it is; another
 * thrust T' gives n - B T' (to the roundings of the two sums); an overflowing one is refused */
static void test_report_applied_moves_the_drive_term(void)
{
    msv_ctrl_config cfg;
    msv_ctrl c, before;
    msv_ctrl_input in;
    msv_ctrl_output out;
    msv_real keep[6], t[MSV_MAX_THRUSTERS], n[6], M[6][6], B[6][MSV_MAX_THRUSTERS];
    unsigned i, j;
    CHECK_STATUS(msv_ctrl_config_default(&cfg), MSV_OK);
    test_vehicle(&cfg.vehicle);
    CHECK_STATUS(msv_ctrl_init(&c, &cfg), MSV_OK);
    memset(&in, 0, sizeof in);
    in.eta[2] = R(10);
    in.eta[5] = R(0.4);
    in.eta_r[0] = R(2);
    in.nu[0] = R(0.3);
    in.nu[5] = R(0.02);
    CHECK_STATUS(msv_ctrl_step(&c, &in, &out), MSV_OK);
    memcpy(keep, c.ndob.n_tau_prev, sizeof keep);
    before = c;
    CHECK_STATUS(msv_ctrl_report_applied(&c, out.thrust), MSV_OK);
    CHECK(memcmp(&before, &c, sizeof c) == 0);
    /* the driver clipped two thrusters */
    memcpy(t, out.thrust, sizeof t);
    t[0] = R(0.5) * t[0];
    t[3] = R(0);
    CHECK_STATUS(msv_ctrl_report_applied(&c, t), MSV_OK);
    CHECK(memcmp(c.thrust_prev, t, sizeof t) == 0);
    CHECK_STATUS(msv_model_mass_matrix(&cfg.vehicle, M), MSV_OK);
    CHECK_STATUS(msv_model_residual(&cfg.vehicle, M, in.eta, in.nu, n), MSV_OK);
    CHECK_STATUS(msv_thruster_matrix(&cfg.vehicle, B), MSV_OK);
    for (j = 0; j < 6; ++j) {
        double want = (double)n[j], mag = fabs((double)n[j]);
        for (i = 0; i < cfg.vehicle.n_thrusters; ++i) {
            want -= (double)B[j][i] * (double)t[i];
            mag += fabs((double)B[j][i] * (double)out.thrust[i]);
        }
        CHECK_NEAR(c.ndob.n_tau_prev[j], want, 32.0 * TEST_EPS * (mag + 1.0));
    }
    CHECK(memcmp(keep, c.ndob.n_tau_prev, sizeof keep) != 0);
    /* overflow: on the unit cross, surge -0.6 MAX applied (n_tau = +0.6 MAX), then -1.2 MAX
     * in two finite thrusts: B (T_prev - T) = +0.6 MAX is finite, the sum is not */
    cross_config(&cfg, MSV_CTRL_DOB_MPC);
    CHECK_STATUS(msv_ctrl_init(&c, &cfg), MSV_OK);
    memset(t, 0, sizeof t);
    t[0] = t[1] = R(-0.3 * MAX_REAL);
    CHECK_STATUS(msv_ctrl_report_applied(&c, t), MSV_OK);
    CHECK_NEAR(c.ndob.n_tau_prev[0], 0.6 * MAX_REAL, 4.0 * TEST_EPS * MAX_REAL);
    t[0] = t[1] = R(-0.6 * MAX_REAL);
    before = c;
    CHECK_STATUS(msv_ctrl_report_applied(&c, t), MSV_E_NONFINITE);
    CHECK(memcmp(&before, &c, sizeof c) == 0);
    /* a non-finite thrust, through the difference */
    t[2] = R(INFINITY);
    CHECK_STATUS(msv_ctrl_report_applied(&c, t), MSV_E_NONFINITE);
    CHECK(memcmp(&before, &c, sizeof c) == 0);
}

/* the public observer: nu_k and n_k - tau_k are stored; a difference beyond the largest
 * value is refused with the observer unchanged; the next estimate differences M nu */
static void test_ndob_commit_stores_the_difference(void)
{
    msv_ndob o, before;
    msv_real bw[6], M[6][6], nu[6], n[6], tau[6], w[6];
    unsigned j;
    memset(M, 0, sizeof M);
    for (j = 0; j < 6; ++j) {
        bw[j] = R(2);
        M[j][j] = R(j + 1);
        nu[j] = R(0.1) * R(j);
        n[j] = R(0.6 * MAX_REAL);
        tau[j] = R(-0.6 * MAX_REAL);
    }
    CHECK_STATUS(msv_ndob_init(&o, bw, R(0.05)), MSV_OK);
    before = o;
    CHECK_STATUS(msv_ndob_commit(&o, M, nu, n, tau), MSV_E_NONFINITE);
    CHECK(memcmp(&before, &o, sizeof o) == 0);
    for (j = 0; j < 6; ++j) {
        n[j] = R(3) * R(j);
        tau[j] = R(1);
    }
    CHECK_STATUS(msv_ndob_commit(&o, M, nu, n, tau), MSV_OK);
    CHECK(memcmp(o.nu_prev, nu, sizeof nu) == 0 && o.primed == 1u);
    for (j = 0; j < 6; ++j) {
        CHECK(o.n_tau_prev[j] == n[j] - tau[j]);
    }
    /* the same nu again: M dnu = 0 exactly, r = n - tau */
    CHECK_STATUS(msv_ndob_estimate(&o, M, nu, w), MSV_OK);
    for (j = 0; j < 6; ++j) {
        const double phi = exp(-2.0 * 0.05);
        CHECK_NEAR(w[j], (1.0 - phi) * (double)(n[j] - tau[j]),
                   8.0 * TEST_EPS * fabs((double)(n[j] - tau[j])) + 1e-300);
    }
}

int main(void)
{
    test_step_refuses_an_overflowing_drive_term();
    test_report_applied_moves_the_drive_term();
    test_ndob_commit_stores_the_difference();
    return check_report("test_ctrl_ram");
}
