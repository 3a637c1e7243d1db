/*
 * The allocator's exit guard with axis priorities: whatever happens inside the active-set
 * method, the first priority level never ends worse than the clipped pseudo-inverse it
 * starts from (alloc.h). The case is the one the long fuzz run found (fuzz/fuzz_ctrl.c,
 * msv_alloc_run_warm called directly): one thruster whose upper limit is astronomically
 * large makes the thrust scale of the solver's rounding tests that large, so its steps on
 * the first level (heave, roll) look like rounding and the levels after it undo that
 * level's wrench; the guard returns the clipped start instead. In float the bound and the
 * wrench are scaled into float's range.
 */
#include "alloc_check.h"
#include "test_vehicle.h"

static const double POS[8][3] = {
    {-3.9019588694852918, 0.9, -0.6}, {-3.9014705882352918, -0.9, -0.6},
    {-3.9, 0.9, 0.6},                 {-3.8995117187499999, -0.9, 0.6},
    {0.8, 1.4, 0.0},                  {0.8, -1.4, 0.0},
    {3.0, 0.0, 0.29993896484374999},  {-2.6, 0.0, 0.30018382352941175}};
static const double DIR[8][3] = {
    {0.93969262078590843, -0.24184476264797522, 0.24184476264797522},
    {0.93969262078590843, 0.24184476264797522, 0.24184476264797522},
    {0.93969262078590843, -0.24184476264797522, -0.24184476264797522},
    {0.93969262078590843, 0.24184476264797522, -0.24184476264797522},
    {0, 0, 1}, {0, 0, 1}, {0, 1, 0}, {0, 1, 0}};

static void guard_case(double big, double heave)
{
    msv_vehicle v;
    msv_alloc a, c;
    msv_alloc_config cfg;
    msv_alloc_out out, clip;
    const unsigned prio[6] = {1u, 1u, 0u, 0u, 2u, 1u};
    msv_real tau[6];
    unsigned i, j;
    double e_out, e_clip, w = 0.0;
    test_vehicle(&v);
    v.use_limits = 1;
    for (i = 0; i < 8u; ++i) {
        for (j = 0; j < 3u; ++j) {
            v.thruster_pos[i][j] = R(POS[i][j]);
            v.thruster_dir[i][j] = R(DIR[i][j]);
        }
        v.thrust_min[i] = R(-872.8);
        v.thrust_max[i] = R(872.8);
    }
    v.thrust_max[1] = R(big);
    (void)msv_alloc_config_default(&cfg);
    for (j = 0; j < 6u; ++j) {
        cfg.priority[j] = prio[j];
    }
    tau[0] = R(0);
    tau[1] = R(0);
    tau[2] = R(heave);
    tau[3] = R(-9.7657740138857107e-05);
    tau[4] = R(4000);
    tau[5] = R(2749.9809262226295);
    CHECK_STATUS(msv_alloc_init(&a, &v, &cfg), MSV_OK);
    CHECK(a.n_levels == 3u && a.level_mask[0] == 0x0Cu);
    cfg.method = MSV_ALLOC_CLIP;
    CHECK_STATUS(msv_alloc_init(&c, &v, &cfg), MSV_OK);
    CHECK_STATUS(msv_alloc_run(&a, tau, &out), MSV_OK);
    CHECK_STATUS(msv_alloc_run(&c, tau, &clip), MSV_OK);
    for (i = 0; i < 8u; ++i) {
        CHECK(out.thrust[i] >= v.thrust_min[i] && out.thrust[i] <= v.thrust_max[i]);
    }
    e_out = level_err2(&a, out.thrust, tau, a.level_mask[0]);
    e_clip = level_err2(&a, clip.thrust, tau, a.level_mask[0]);
    for (j = 0; j < 6u; ++j) {
        double m = fabs((double)tau[j]);
        for (i = 0; i < 8u; ++i) {
            m += fabs((double)a.B[j][i] * (double)clip.thrust[i]);
        }
        w = (m > w) ? m : w;
    }
    /* never worse than clipping on the first level, to the rounding of the wrench */
    CHECK(e_out <= e_clip + 1e3 * TEST_EPS * w * (sqrt(e_clip) + w));
#ifdef GUARD_DEBUG
    printf("big %g heave %g: e_out %.6g e_clip %.6g its %u\n", big, heave, e_out, e_clip,
           out.iterations);
#endif
}

int main(void)
{
    if (sizeof(msv_real) == sizeof(double)) {
        guard_case(1.1702334761253898e+157, 1.4197686712037329e+31);
    }
    guard_case(1e30, 1.4197686712037329e+20);
    guard_case(1e20, 1.4e12);
    return check_report("test_alloc_guard");
}
