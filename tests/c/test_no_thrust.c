/* Every thruster failed is an error (ctrl.h, alloc.h; issue 22): msv_ctrl_set_faults and
 * msv_alloc_set_faults return MSV_E_NO_THRUST and apply the mask (rank 0, all 6 DOF lost);
 * every step, and every allocation, then returns MSV_E_NO_THRUST with the safe output (zero
 * thrust, nothing else changed but the re-prime flag) until a thruster is back; a bit beyond
 * the thruster count is still refused with nothing written. */
#include "test_vehicle.h"

static void base(msv_ctrl_config *cfg, msv_ctrl_kind kind)
{
    CHECK_STATUS(msv_ctrl_config_default(cfg), MSV_OK);
    test_vehicle(&cfg->vehicle);
    cfg->kind = kind;
}

/* a sample 1 m off in surge, 0.1 rad in yaw, moving */
static void input(msv_ctrl_input *in)
{
    memset(in, 0, sizeof *in);
    in->eta[0] = R(1);
    in->eta[5] = R(0.1);
    in->nu[0] = R(0.2);
}

static void test_ctrl(msv_ctrl_kind kind, int limits)
{
    static msv_ctrl c, twin, before;
    msv_ctrl_config cfg;
    msv_ctrl_input in;
    msv_ctrl_output out, out2;
    unsigned lost = 99u, k, i;
    base(&cfg, kind);
    cfg.vehicle.use_limits = limits;
    CHECK_STATUS(msv_ctrl_init(&c, &cfg), MSV_OK);
    input(&in);
    CHECK_STATUS(msv_ctrl_step(&c, &in, &out), MSV_OK);
    twin = c;

    /* all 8 failed: the error, and the mask applied */
    CHECK_STATUS(msv_ctrl_set_faults(&c, 0xFFu, &lost), MSV_E_NO_THRUST);
    CHECK(lost == 6u && c.alloc.rank == 0u && c.alloc.fault_mask == 0xFFu);
    CHECK(c.alloc.lost_axis_mask == 0x3Fu);
    CHECK(c.alloc_warm.lo_set == 0u && c.alloc_warm.hi_set == 0u); /* the old set dropped */
    CHECK_STATUS(msv_ctrl_set_faults(&c, 0xFFu, NULL), MSV_E_NO_THRUST); /* again: the same */
    /* every step: the error with the safe output, the state untouched but re-prime */
    for (k = 0; k < 3u; ++k) {
        before = c;
        before.reprime = 1u;
        memset(&out, 0x55, sizeof out);
        CHECK_STATUS(msv_ctrl_step(&c, &in, &out), MSV_E_NO_THRUST);
        CHECK(out.status == MSV_E_NO_THRUST);
        for (i = 0; i < (unsigned)MSV_MAX_THRUSTERS; ++i) {
            CHECK(out.thrust[i] == R(0));
        }
        CHECK(test_maxabs(out.tau_cmd, 6) == 0.0 && test_maxabs(out.tau_achieved, 6) == 0.0);
        CHECK(memcmp(&before, &c, sizeof c) == 0);
    }
    /* an input the step refuses first keeps its own status */
    in.nu[3] = R(NAN);
    CHECK_STATUS(msv_ctrl_step(&c, &in, &out), MSV_E_NONFINITE);
    input(&in);
    /* a bit beyond the thruster count: refused, nothing written (still all failed) */
    before = c;
    CHECK_STATUS(msv_ctrl_set_faults(&c, 0x1FFu, &lost), MSV_E_DIM);
    CHECK(memcmp(&before, &c, sizeof c) == 0);

    /* the laterals back: MSV_OK, and the next step is the one of a controller that saw the
     * same fault set and a skipped sample instead (re-prime, cold start) */
    CHECK_STATUS(msv_ctrl_set_faults(&c, 0x3Fu, &lost), MSV_OK);
    CHECK(lost >= 1u && c.alloc.rank == 6u - lost);
    CHECK_STATUS(msv_ctrl_set_faults(&twin, 0x3Fu, NULL), MSV_OK);
    CHECK_STATUS(msv_ctrl_skip(&twin), MSV_OK);
    CHECK(memcmp(&twin, &c, sizeof c) == 0);
    CHECK_STATUS(msv_ctrl_step(&c, &in, &out), MSV_OK);
    CHECK_STATUS(msv_ctrl_step(&twin, &in, &out2), MSV_OK);
    CHECK(memcmp(out.thrust, out2.thrust, sizeof out.thrust) == 0);
    CHECK(test_maxabs(&out.thrust[6], 2) > 0.0 && out.thrust[0] == R(0));
}

/* a vehicle of 6 thrusters: 0x3F is all of them, 0xFF has bits it does not have */
static void test_six_thrusters(void)
{
    static msv_ctrl c, before;
    msv_ctrl_config cfg;
    unsigned lost = 99u;
    base(&cfg, MSV_CTRL_DOB_MPC);
    cross_vehicle(&cfg.vehicle, 0.5, 100.0);
    CHECK_STATUS(msv_ctrl_init(&c, &cfg), MSV_OK);
    before = c;
    CHECK_STATUS(msv_ctrl_set_faults(&c, 0xFFu, &lost), MSV_E_DIM);
    CHECK(lost == 99u && memcmp(&before, &c, sizeof c) == 0);
    CHECK_STATUS(msv_ctrl_set_faults(&c, 0x3Fu, &lost), MSV_E_NO_THRUST);
    CHECK(lost == 6u && c.alloc.fault_mask == 0x3Fu);
    CHECK_STATUS(msv_ctrl_set_faults(&c, 0x1Fu, &lost), MSV_OK); /* thruster 5 alone */
    CHECK(lost == 5u && c.alloc.rank == 1u);
}

/* the allocator's own entry points */
static void test_alloc(void)
{
    static msv_alloc a, before;
    msv_vehicle v;
    msv_alloc_out out;
    msv_alloc_warm warm;
    msv_real tau[6] = {R(100), R(0), R(50), R(0), R(0), R(10)};
    msv_real prev[MSV_MAX_THRUSTERS];
    unsigned lost = 99u, i;
    test_vehicle(&v);
    v.use_limits = 1;
    CHECK_STATUS(msv_alloc_init(&a, &v, NULL), MSV_OK);
    CHECK_STATUS(msv_alloc_set_faults(&a, 0xFFu, &lost), MSV_E_NO_THRUST);
    CHECK(lost == 6u && a.rank == 0u && a.fault_mask == 0xFFu);
    for (i = 0; i < (unsigned)MSV_MAX_THRUSTERS; ++i) {
        prev[i] = R(10);
    }
    before = a;
    memset(&out, 0x55, sizeof out);
    CHECK_STATUS(msv_alloc_run(&a, tau, &out), MSV_E_NO_THRUST);
    CHECK(test_maxabs(out.thrust, MSV_MAX_THRUSTERS) == 0.0);
    CHECK(test_maxabs(out.tau_achieved, 6) == 0.0 && out.sat_mask == 0u);
    CHECK_STATUS(msv_alloc_run_rate(&a, tau, prev, R(0.05), &out), MSV_E_NO_THRUST);
    warm.lo_set = 0x3u;
    warm.hi_set = 0x30u;
    CHECK_STATUS(msv_alloc_run_warm(&a, tau, prev, R(0.05), prev, 3u, &warm, &out),
                 MSV_E_NO_THRUST);
    CHECK(warm.lo_set == 0x3u && warm.hi_set == 0x30u); /* a failing call keeps the set */
    CHECK(test_maxabs(out.thrust, MSV_MAX_THRUSTERS) == 0.0);
    CHECK(memcmp(&before, &a, sizeof a) == 0);
    CHECK_STATUS(msv_alloc_set_faults(&a, 0x7Fu, &lost), MSV_OK);
    CHECK_STATUS(msv_alloc_run(&a, tau, &out), MSV_OK);
    CHECK(test_maxabs(out.thrust, MSV_MAX_THRUSTERS) > 0.0);
}

int main(void)
{
    unsigned kind;
    for (kind = 0; kind < 3u; ++kind) {
        test_ctrl((msv_ctrl_kind)kind, 0);
        test_ctrl((msv_ctrl_kind)kind, 1);
    }
    test_six_thrusters();
    test_alloc();
    CHECK(MSV_E_NO_THRUST == 17);
    CHECK(strstr(msv_status_str(MSV_E_NO_THRUST), "no healthy thruster") != NULL);
    return check_report("test_no_thrust");
}
