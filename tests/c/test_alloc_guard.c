/*
 * The allocator's exit guard with axis priorities: whatever happens inside the active-set
 * method, the first priority level never ends worse than the clipped pseudo-inverse it
 * starts from (alloc.h). The case is the one the long fuzz run found (fuzz/fuzz_ctrl.c,
 * msv_alloc_run_warm called directly): one thruster whose upper limit is astronomically
 * large (1e157 N) made the thrust scale of the solver's rounding tests that large, so its
 * steps on the first level (heave, roll) looked like rounding and the levels after it
 * undid that level's wrench (fixing ties within the thrust scale's tolerance, and in float
 * squaring residuals beyond float's range); the guard returned the clipped start. Those
 * causes are fixed (c_src/alloc/general.inc) and the case stays a check of the promise; in
 * float the bound and the wrench are scaled into float's range. The guard itself is
 * reached by lateral_case, in float.
 *
 * The lean path's guard of a capped solve (capped_case): a later fuzz run found a budget
 * stopping the one-level solve after a step that raised its objective (thruster 3's
 * direction 1e262 long before normalisation, thruster 2's upper limit 2^-943: a free set at
 * the edge of double precision), so that the capped answer was worse than clipping (and
 * without a budget the level cycled into its own iteration bound); the allocator returns
 * the clipped pseudo-inverse then (alloc_core, clipped_start). With the pivot's rounding in
 * the rank test the level no longer cycles there and every budget ends below clipping.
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

/* the test vehicle with the eight thrusters at pos along dir, limits +-872.8 N */
static void layout(msv_vehicle *v, const double pos[8][3], const double dir[8][3])
{
    unsigned i, j;
    test_vehicle(v);
    v->use_limits = 1;
    for (i = 0; i < 8u; ++i) {
        for (j = 0; j < 3u; ++j) {
            v->thruster_pos[i][j] = R(pos[i][j]);
            v->thruster_dir[i][j] = R(dir[i][j]);
        }
        v->thrust_min[i] = R(-872.8);
        v->thrust_max[i] = R(872.8);
    }
}

/* the allocator of v with the axis priorities prio and the clipping one, on tau: the thrust
 * in the box and the first level (its axes mask0) never worse than clipping */
static void guard_run(const msv_vehicle *v, const unsigned prio[6], const msv_real tau[6],
                      unsigned mask0)
{
    msv_alloc a, c;
    msv_alloc_config cfg;
    msv_alloc_out out, clip;
    unsigned i, j;
    double e_out, e_clip, w = 0.0;
    (void)msv_alloc_config_default(&cfg);
    for (j = 0; j < 6u; ++j) {
        cfg.priority[j] = prio[j];
    }
    CHECK_STATUS(msv_alloc_init(&a, v, &cfg), MSV_OK);
    CHECK(a.n_levels == 3u && a.level_mask[0] == mask0);
    cfg.method = MSV_ALLOC_CLIP;
    CHECK_STATUS(msv_alloc_init(&c, v, &cfg), MSV_OK);
    CHECK_STATUS(msv_alloc_run(&a, tau, &out), MSV_OK);
    CHECK_STATUS(msv_alloc_run(&c, tau, &clip), MSV_OK);
    for (i = 0; i < 8u; ++i) {
        CHECK(out.thrust[i] >= v->thrust_min[i] && out.thrust[i] <= v->thrust_max[i]);
    }
    e_out = level_err2(&a, out.thrust, tau, mask0);
    e_clip = level_err2(&a, clip.thrust, tau, mask0);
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
    printf("e_out %.6g e_clip %.6g its %u\n", e_out, e_clip, out.iterations);
#endif
}

static void guard_case(double big, double heave)
{
    msv_vehicle v;
    const unsigned prio[6] = {1u, 1u, 0u, 0u, 2u, 1u};
    msv_real tau[6];
    layout(&v, POS, DIR);
    v.thrust_max[1] = R(big);
    tau[0] = R(0);
    tau[1] = R(0);
    tau[2] = R(heave);
    tau[3] = R(-9.7657740138857107e-05);
    tau[4] = R(4000);
    tau[5] = R(2749.9809262226295);
    guard_run(&v, prio, tau, 0x0Cu);
}

/*
 * The lateral pair T7, T8 with limits of 1.37e25 N (up for T7, down for T8): their roll
 * arms differ by 8e-4 of themselves, so in float, with T6 free beside them, the roll row is
 * a combination of the heave and sway rows to the rank test (a squared sine of about 1e-8,
 * under RANK_OWN = 1e-5). The second level moves the pair 4.9e6 N apart and the third
 * brings it back along that dropped direction, losing 1,203 N m of the first level's roll
 * within that step's rounding allowance (256 EPS of sums of 2.75e7: 840 N m); the exit
 * guard, whose allowance is the end's and the start's sums (6,561), returns the clipped
 * start. In double the rows are independent and the solve ends below clipping. Found by a
 * random search of guard_case's layout.
 */
static void lateral_case(void)
{
    msv_vehicle v;
    const unsigned prio[6] = {1u, 1u, 0u, 0u, 0u, 2u};
    msv_real tau[6] = {0};
    layout(&v, POS, DIR);
    v.thrust_max[6] = R(1.3698446083550433e+25);
    v.thrust_min[7] = R(-1.3698446083550433e+25);
    tau[2] = R(1777.1129150390625);
    tau[3] = R(3350.45947265625);
    tau[4] = R(2056.430908203125);
    guard_run(&v, prio, tau, 0x1Cu);
}

/* the fuzz case, in double (its direction does not fit in float) */
static void capped_case(void)
{
    static const double pos[8][3] = {
        {-0x1.f32323838303p+1, 0x1.ccccccccccccdp-1, -0x1.3333333333333p-1},
        {-0x1.f333333333333p+1, -0x1.ccccccccccccdp-1, -0x1.3333333333333p-1},
        {-0x1.f333333333333p+1, 0x1.ccccccccccccdp-1, 0x1.3333333333333p-1},
        {-0x1.f333333333333p+1, -0x1.ccccccccccccdp-1, 0x1.3333333333333p-1},
        {0x1.999999999999ap-1, 0x1.6666666666666p+0, 0.0},
        {0x1.999999999999ap-1, -0x1.6666666666666p+0, 0.0},
        {0x1.800001p+1, 0.0, 0x1.3333333333333p-2},
        {-0x1.4cccccccccccdp+1, 0.0, 0x1.3333333333333p-2}};
    static const double dir[8][3] = {
        {0x1.e11f642522d1cp-1, -0x1.ef4c4e924167ap-3, 0x1.ef4c4e924167ap-3},
        {0x1.e11f642522d1cp-1, 0x1.ef4c4e924167ap-3, 0x1.ef4c4e924167ap-3},
        {0x1.e11f642522d1cp-1, -0x1.ef4c4e924167ap-3, -0x1.ef4c4e924167ap-3},
        {-0x1.2112d3f42ee1cp+870, 0x1.ef4c4e924167ap-3, -0x1.ef4c4e924167ap-3},
        {0, 0, 1}, {0, 0, 1}, {0, 1, 0}, {0, 1, 0}};
    static const double tau_d[6] = {-0x1.0624dd2f1a9fcp-10, -0x1.0624dd2f1a9fcp-10,
                                    -0x1.0624dd2f1a9fcp-10, -0x1.205b3d0745387p-12,
                                    -0x1.d4c1d4c1d4c1dp+4, 0x1.f4p+11};
    static const double t0_d[8] = {0x1.77fb77fb77fb7p+12, -0x1.eb851eb851eb8p-5,
                                   -0x1.75c30f5ca8f64p-4, -0x1.8e718e718e719p+8,
                                   0x1.f4p+11, 0x1.2cc8afc8afc8bp+13, 0.0, 0.0};
    msv_vehicle v;
    msv_alloc a, c;
    msv_alloc_config cfg;
    msv_alloc_out out, clip, full;
    msv_alloc_warm warm;
    msv_real tau[6], t0[8];
    unsigned i, j;
    double e_out, e_clip, e_full;
    layout(&v, pos, dir); /* its limits: +-0x1.b466666666666p+9 = 872.8 */
    for (i = 0; i < 8u; ++i) {
        t0[i] = R(t0_d[i]);
    }
    v.thrust_max[1] = R(0x1.b126666666666p+9);
    v.thrust_max[2] = R(0x1p-943);
    for (j = 0; j < 6u; ++j) {
        tau[j] = R(tau_d[j]);
    }
    (void)msv_alloc_config_default(&cfg);
    CHECK_STATUS(msv_alloc_init(&a, &v, &cfg), MSV_OK);
    cfg.method = MSV_ALLOC_CLIP;
    CHECK_STATUS(msv_alloc_init(&c, &v, &cfg), MSV_OK);
    CHECK_STATUS(msv_alloc_run(&c, tau, &clip), MSV_OK);
    e_clip = level_err2(&a, clip.thrust, tau, 0x3Fu);
    /* every budget, from one iteration to an uncapped solve: the warm set names every
     * thruster in both masks (dropped: the start is cold), and no capped end is worse than
     * clipping (the guard), to the rounding of the objective (1e3 EPS, as alloc_finish) */
    for (j = 1u; j <= 8u; ++j) {
        warm.lo_set = 0x66u;
        warm.hi_set = 0x66u;
        CHECK_STATUS(msv_alloc_run_warm(&a, tau, NULL, R(0), t0, j, &warm, &out), MSV_OK);
        e_out = level_err2(&a, out.thrust, tau, 0x3Fu);
        CHECK(e_out <= e_clip * (1.0 + 1e3 * TEST_EPS));
        CHECK(out.iterations <= j && (!out.capped || out.iterations == j));
    }
    /* without a budget the level used to cycle at the edge of precision into its own bound
     * of MSV_ALLOC_LEVEL_ITER iterations (the free set's dependent column kept: its pivot
     * was rounding, above RANK_OWN); with the pivot's rounding in the rank test it ends,
     * at an objective well below clipping's 757.5 (423.8: thruster 2's bound is 2^-943, and
     * the clipped start holds five bounds that the solve releases) */
    CHECK_STATUS(msv_alloc_run(&a, tau, &full), MSV_OK);
    e_full = level_err2(&a, full.thrust, tau, 0x3Fu);
    CHECK(full.capped == 0 && full.iterations <= (unsigned)MSV_ALLOC_LEVEL_ITER);
    CHECK(e_full <= 0.6 * e_clip);
    CHECK(e_full <= e_out * (1.0 + 1e3 * TEST_EPS));
}

int main(void)
{
    if (sizeof(msv_real) == sizeof(double)) {
        capped_case();
    }
    if (sizeof(msv_real) == sizeof(double)) {
        guard_case(1.1702334761253898e+157, 1.4197686712037329e+31);
    }
    guard_case(1e30, 1.4197686712037329e+20);
    guard_case(1e20, 1.4e12);
    lateral_case();
    return check_report("test_alloc_guard");
}
