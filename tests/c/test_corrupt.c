/*
 * Single-byte corruption of an initialised controller (ctrl.h, "MSV_E_CORRUPT"; issue 22):
 * every byte of the object XORed with each of 16 masks (its 8 single-bit flips and 8 more
 * that vary with the byte), then a step, a skip's safe output, a report of the thrust and a
 * fault mask. Nothing may read or write out of bounds
 * (ctest runs this under ASan and UBSan in tests/test_build.py's sanitizer build), every
 * call returns a status of the table, and a failed step returns zero or finite thrust.
 * Two objects: DOB-MPC with thrust and rate limits, a thruster lag, both pre-filters and a
 * warm working set (the one-level solver's paths); I-MPC with axis priorities and a failed
 * thruster (the priority solver's).
 *
 * MSVCTL_CORRUPT_ALL=1 runs all 255 corrupting values of every byte for both objects (the
 * exhaustive run: about 90 s under ASan for the first object, too long for ctest's default).
 */
#include <stdlib.h>

#include "test_vehicle.h"

static void config(msv_ctrl_config *cfg, int priorities)
{
    unsigned i;
    CHECK_STATUS(msv_ctrl_config_default(cfg), MSV_OK);
    test_vehicle(&cfg->vehicle);
    cfg->vehicle.use_limits = 1;
    for (i = 0; i < cfg->vehicle.n_thrusters; ++i) {
        cfg->thrust_rate_limit[i] = R(400);
        cfg->thrust_time_constant[i] = priorities ? R(0) : R(0.3);
    }
    for (i = 0; i < 6u; ++i) {
        cfg->pose_filter_gain[i] = R(0.5);
        cfg->velocity_filter_bandwidth[i] = R(5);
    }
    cfg->safe_mode = MSV_SAFE_RAMP;
    cfg->health_position_error = R(1);
    cfg->health_saturation_time = R(1);
    if (priorities) {
        cfg->kind = MSV_CTRL_I_MPC;
        cfg->axis_priority[3] = 1u;
        cfg->axis_priority[4] = 1u;
        cfg->axis_priority[5] = 2u;
        cfg->alloc_step_iter = 0u;
    }
}

/* a saturating input: 15 m off, turning */
static void input(msv_ctrl_input *in, unsigned k)
{
    memset(in, 0, sizeof *in);
    in->eta_r[0] = R(15);
    in->eta_r[2] = R(2);
    in->eta_r[5] = R(0.5);
    in->eta[0] = R(0.01 * (double)k);
    in->nu[0] = R(0.2);
}

/* the k-th corrupting XOR mask of byte b (k < 16: bits, then varied; all: k + 1) */
static unsigned char mask_of(size_t b, unsigned k, int all)
{
    if (all) {
        return (unsigned char)(k + 1u);
    }
    if (k < 8u) {
        return (unsigned char)(1u << k);
    }
    return (unsigned char)(((unsigned)b * 37u + k * 101u) % 255u + 1u);
}

static unsigned corrupt_all(const msv_ctrl *good, int all)
{
    static msv_ctrl c;
    msv_ctrl_input in;
    msv_ctrl_output out;
    msv_real t[MSV_MAX_THRUSTERS];
    unsigned refused = 0u;
    size_t b;
    input(&in, 100u);
    for (b = 0; b < sizeof c; ++b) {
        unsigned k;
        for (k = 0; k < (all ? 255u : 16u); ++k) {
            msv_status st;
            unsigned i;
            c = *good;
            ((unsigned char *)&c)[b] =
                (unsigned char)(((const unsigned char *)good)[b] ^ mask_of(b, k, all));
            st = msv_ctrl_step(&c, &in, &out);
            CHECK((unsigned)st < (unsigned)MSV_STATUS_COUNT && out.status == st);
            for (i = 0; i < (unsigned)MSV_MAX_THRUSTERS; ++i) {
                /* a computed or safe thrust is finite (a corrupted limit or gain may make it
                 * large: the object is not trusted, only its bounds) */
                CHECK(out.thrust[i] - out.thrust[i] == R(0));
            }
            if (st == MSV_E_CORRUPT) {
                ++refused;
                CHECK(test_maxabs(out.thrust, MSV_MAX_THRUSTERS) == 0.0);
            }
            (void)msv_ctrl_safe_output(&c, t, NULL);
            (void)msv_ctrl_report_applied(&c, out.thrust);
            (void)msv_ctrl_set_faults(&c, 1u, NULL);
        }
    }
    return refused;
}

static void run(int priorities, int all)
{
    static msv_ctrl good;
    msv_ctrl_config cfg;
    msv_ctrl_input in;
    msv_ctrl_output out;
    unsigned k, refused;
    config(&cfg, priorities);
    CHECK_STATUS(msv_ctrl_init(&good, &cfg), MSV_OK);
    if (priorities) {
        CHECK_STATUS(msv_ctrl_set_faults(&good, 1u << 6, NULL), MSV_OK);
    }
    for (k = 0; k < 100u; ++k) {
        input(&in, k);
        CHECK_STATUS(msv_ctrl_step(&good, &in, &out), MSV_OK);
    }
    CHECK(out.sat_mask != 0u); /* the saturated paths */
    refused = corrupt_all(&good, all);
    /* the stamp (every corruption of each of its bytes) at least */
    CHECK(refused >= (all ? 255u : 16u) * (unsigned)sizeof good.abi);
    printf("%s: %u bytes x %u values, %u corruptions refused (MSV_E_CORRUPT)\n",
           priorities ? "I-MPC, priorities" : "DOB-MPC, lag and filters", (unsigned)sizeof good,
           all ? 255u : 16u, refused);
}

int main(void)
{
    const int all = getenv("MSVCTL_CORRUPT_ALL") != NULL;
    run(0, all);
    run(1, all);
    return check_report("test_corrupt");
}
