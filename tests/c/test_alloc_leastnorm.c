/*
 * The least-norm level of the one-level allocator against the exact least norm among the
 * wrench minimisers (alloc_exact.h: enumeration of every active set, n = 8), issue 18.
 *
 * The defect: lean_vertex_ok took a multiplier slope of rounding (|h| about 1e-13, just
 * above its cut of 64 EPS hmax) for a real one, bounded t by about 1e17 against sentinels
 * of 1e30 and "proved" a degenerate vertex optimal at once: T' W T 2.3 % to 38 % above
 * the least norm, the wrench optimal (the nightly property run, seed 3; a sweep of 24,000
 * problems). The regression: that input (the generator below, run on the double build of
 * the earlier alloc.c, found no other: 0 of 30,000 continuous cases and of 3,000 with half
 * of them round; the defect needs a degenerate vertex whose slope is rounding).
 *
 * Set MSVCTL_LEASTNORM_SWEEP=N to run N cases of the generator and print those that fail
 * (a search, not part of the default run); MSVCTL_LEASTNORM_CASE=K runs case K alone.
 */
#include <stdlib.h>

#include "alloc_check.h"
#include "alloc_exact.h"
#include "test_vehicle.h"

typedef struct ln_case {
    double tau[6], lo[8], hi[8], w[8], s[6];
    unsigned faults;
} ln_case;

/* the allocator of a case (limits, weights, faults) */
static void ln_alloc(const ln_case *c, msv_alloc *a)
{
    msv_vehicle v;
    msv_alloc_config cfg;
    unsigned i;
    test_vehicle(&v);
    v.use_limits = 1;
    (void)msv_alloc_config_default(&cfg);
    for (i = 0; i < v.n_thrusters; ++i) {
        v.thrust_min[i] = R(c->lo[i]);
        v.thrust_max[i] = R(c->hi[i]);
        cfg.weight[i] = R(c->w[i]);
    }
    for (i = 0; i < 6u; ++i) {
        cfg.wrench_weight[i] = R(c->s[i]);
    }
    CHECK_STATUS(msv_alloc_init(a, &v, &cfg), MSV_OK);
    CHECK_STATUS(msv_alloc_set_faults(a, c->faults, NULL), MSV_OK);
}

/* solve and certify one case; 1 when it passes (*rel: T' W T's relative excess) */
static int ln_check(const ln_case *c, double *rel, int quiet)
{
    msv_alloc a;
    msv_alloc_out out;
    exact_ln x;
    msv_real tau[6];
    double lo[MSV_MAX_THRUSTERS], hi[MSV_MAX_THRUSTERS];
    unsigned i;
    int ok;
    ln_alloc(c, &a);
    for (i = 0; i < 6u; ++i) {
        tau[i] = R(c->tau[i]);
    }
    for (i = 0; i < a.n; ++i) {
        /* the box as the allocator sees it (msv_real limits; failed thrusters at 0) */
        lo[i] = (c->faults & (1u << i)) ? 0.0 : (double)R(c->lo[i]);
        hi[i] = (c->faults & (1u << i)) ? 0.0 : (double)R(c->hi[i]);
    }
    CHECK_STATUS(msv_alloc_run(&a, tau, &out), MSV_OK);
    if (!quiet) {
        CHECK(!out.capped && out.iterations > 0u);
    }
    for (i = 0; i < a.n; ++i) {
        CHECK((double)out.thrust[i] >= lo[i] && (double)out.thrust[i] <= hi[i]);
    }
    exact_least_norm(&a, lo, hi, tau, &x);
    ok = exact_certify(&a, out.thrust, tau, out.iterations, &x, rel);
    if (!ok && quiet) {
        /* what failed: the wrench error against e* (and its band), the norm's tolerance */
        const double d = exact_band(&x);
        printf("  e %.9g e* %.9g (band %.3g), tol %.3g, iterations %u\n",
               werr2(&a, out.thrust, tau), x.e, 2.0 * sqrt(x.e) * d + d * d,
               exact_norm_tol(&x, out.iterations), out.iterations);
    }
    return ok;
}

/* x rounded to a multiple of q when round is set (the round values hypothesis draws, which
 * make degenerate vertices common: equal limits, wrench components in simple ratios) */
static double ln_round(double x, double q, int round)
{
    return round ? q * floor(x / q + 0.5) : x;
}

/* the distribution of the property tests and bench/least_norm_sweep.py: a wrench of
 * +-300 .. +-20,000, limits 100 .. 1000 N (one in eight one-way), thrust weights
 * 0.2 .. 5 and wrench weights 0.1 .. 10 (or all 1, half of the time each), 0 to 3 failed;
 * odd k with round values (limits in steps of 100 N, the wrench in sixteenths of its
 * scale, weights in quarters) */
static void ln_generate(unsigned k, ln_case *c)
{
    static const double scales[4] = {300.0, 1500.0, 5000.0, 20000.0};
    unsigned seed = 90001u + 7919u * k, i, nf;
    const double sc = scales[(unsigned)(urand(&seed) * 4.0)];
    const int wdef = urand(&seed) < 0.5, sdef = urand(&seed) < 0.5, rd = (int)(k & 1u);
    for (i = 0; i < 6u; ++i) {
        c->tau[i] = sc * ln_round(2.0 * urand(&seed) - 1.0, 0.0625, rd);
        c->s[i] = sdef ? 1.0 : fmax(ln_round(0.1 + 9.9 * urand(&seed), 0.25, rd), 0.25);
    }
    for (i = 0; i < 8u; ++i) {
        c->hi[i] = ln_round(100.0 + 900.0 * urand(&seed), 100.0, rd);
        c->lo[i] = -ln_round(100.0 + 900.0 * urand(&seed), 100.0, rd);
        c->lo[i] = (urand(&seed) < 0.125) ? 0.0 : c->lo[i];
        c->w[i] = wdef ? 1.0 : fmax(ln_round(0.2 + 4.8 * urand(&seed), 0.25, rd), 0.25);
    }
    c->faults = 0u;
    nf = (unsigned)(urand(&seed) * 4.0);
    for (i = 0; i < nf; ++i) {
        c->faults |= 1u << (unsigned)(urand(&seed) * 8.0);
    }
}

/* the nightly property run's case (seed 3, shrunk): 4.2 % above the least norm before */
static void test_nightly_case(void)
{
    static const ln_case c = {
        {-281.25, 187.5, -281.25, -187.5, -750.0, 0.0},
        {-100.0, 0.0, -100.0, -373.0, -134.0, -100.0, -100.0, -100.0},
        {100.0, 100.0, 212.0, 189.0, 100.0, 100.0, 133.0, 172.0},
        {1.0, 1.0, 1.0, 3.0, 0.5, 1.0, 1.0, 1.0},
        {2.0, 1.0, 1.75, 1.0, 0.5, 1.0},
        0u};
    double rel = 0.0;
    if (!ln_check(&c, &rel, 0)) {
        fprintf(stderr, "nightly case: T'WT %.3g above the least norm\n", rel);
        CHECK(0);
    }
}

/* the float build's failing inputs of bench/least_norm_sweep.py (seed 0, its first batch),
 * one per cause found (c_src/alloc/lean.inc, kernels.inc). Each passes the certificate in
 * both builds; before the fixes cases 201 and 9026 failed it in float (T'WT 2.1e-4 and
 * 0.35 above the least norm), the other three only the sweep's tighter per-problem
 * tolerance, so here they guard the paths (a release by lean_doubt, a descent, a polish) */
static void test_float_sweep_cases(void)
{
    static const ln_case cases[] = {
        /* sweep case 201: a first-level multiplier of -16.2 inside tol_g = 29.4 (lean_doubt) */
        {{171.69791209293683, 1085.3893890319134, -980.5023468628293, 484.31384172801637,
          -784.9325848674414, -226.8699757531013},
         {-737.2453858617396, 0.0, -754.1831423995944, -483.5965866997594, -829.4145746093643,
          -403.87732424721554, -889.2401791458309, -868.9534553216291},
         {742.0993475051507, 178.5494019721978, 854.8521293728417, 541.4796998994213,
          343.0129193801708, 504.68257491548957, 167.5997680511481, 654.1248158948581},
         {0.42710619454636695, 2.284615735724971, 3.517404229225209, 2.366350889282477,
          4.325799824298663, 0.8932457455722933, 3.8169374357606873, 3.1141225881247334},
         {6.355470003327635, 3.769410095277682, 1.3382751456386996, 2.834641690560693,
          1.122158166079272, 0.13113007688705802},
         138u},
        /* sweep case 289: a first-level multiplier of -0.65 inside tol_g = 0.93 (lean_doubt) */
        {{190.49719680613762, 1191.4545987058762, -375.07799747615445, -434.6203382759445,
          -616.2304998004054, -1381.6499544099004},
         {-243.63442515507867, -168.69240117895373, -229.14281461050487, -844.3600175282426,
          -215.4392237082561, -413.90858425056865, -609.55086411002, -705.3589083224482},
         {795.0837815641439, 558.9385214007684, 828.6904815929099, 982.3303976344113,
          395.34568210771505, 937.616274946037, 376.7137051127973, 241.286042246024},
         {3.739317645731157, 1.2304839663818539, 0.7449640226679484, 3.730674660158153,
          4.566761611876375, 3.7472781535024215, 3.992967475886035, 3.7927959500161186},
         {1.0, 1.0, 1.0, 1.0, 1.0, 1.0},
         0u},
        /* sweep case 9026: thrusters 0, 1, 6, 7 exactly dependent, a rounding pivot (RANK_GROW) */
        {{-142.95397937977995, -830.2662368697999, -864.5612585009885, -364.1909163039105,
          -677.5570074522028, -1150.034089025904},
         {-583.3199188101655, -345.90000416034, -881.20581903261, -355.56737177739194,
          -100.49841958839869, -346.97486122703987, -576.9849409002411, -497.6266270745146},
         {634.5597477674266, 267.97459542487263, 474.6978786013618, 241.11721820245404,
          955.1315052376697, 811.2231933912266, 253.55533511538133, 724.5476518034907},
         {1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0},
         {7.374199663631869, 1.379556505445805, 6.783668755373975, 1.594086031482303,
          2.8854334771385877, 0.4085228297577733},
         20u},
        /* sweep case 4116: a descent with cos^2 below 2e3 EPS (the rounding test of g'd) */
        {{788.8663116999492, 512.7453776372932, 980.0650617933948, 120.73363145614368,
          534.0544360529011, -324.20684495801135},
         {-248.77887780338864, -777.5676453594225, -782.4059502234886, -268.3670305861219,
          -664.6685295645822, -271.1211248821114, -120.37759441356047, -802.2222671360719},
         {949.8154141929284, 510.2004504405582, 612.8666058182907, 907.6649122019282,
          794.476895551682, 284.0999738748563, 737.5009118425804, 422.12477117725473},
         {1.8628319116991943, 1.4460558243713044, 1.4532850533619772, 0.42589971098834595,
          3.3188081181976545, 3.970648102314993, 4.935582849570455, 2.0937094335000586},
         {1.0, 1.0, 1.0, 1.0, 1.0, 1.0},
         2u},
        /* sweep case 2438: a unique minimiser 0.04 to 0.2 N off its face's (lean_polish) */
        {{-748.9007337291958, -1299.0405171511293, -22.81229886593883, -160.4099352654217,
          1438.8576848364276, 68.51694826902698},
         {-851.3885728346974, 0.0, -213.52958402069945, 0.0, -892.1114219472391,
          -265.9847279325967, -934.1449155539764, -795.0098007866159},
         {371.58302407091946, 367.3510644917785, 916.2024081336874, 745.4932771677405,
          629.0700089078837, 113.41897984040799, 942.5537970315947, 836.0475451663598},
         {2.8877707438942366, 2.6528426232926368, 2.7058557928837144, 3.998792208044851,
          0.6276252708773958, 3.4245198966001227, 3.770095985836832, 3.256490976825387},
         {1.0, 1.0, 1.0, 1.0, 1.0, 1.0},
         1u},
    };
    unsigned k;
    for (k = 0; k < sizeof cases / sizeof cases[0]; ++k) {
        double rel = 0.0;
        if (!ln_check(&cases[k], &rel, 0)) {
            fprintf(stderr, "float sweep case %u: T'WT %.3g above the least norm\n", k, rel);
            CHECK(0);
        }
    }
}

/* the float build's four failures of bench/least_norm_sweep.py at 113,000 problems (seed 0;
 * its results file's `failing` list, case indices of the sweep) */
static void test_float_sweep_failing(void)
{
    static const ln_case cases[] = {
        /* sweep case 43346 (100,661 problems, batch 4): a least-norm step whose wrench the
         * float row Gram's solve kept to 0.86 (S-weighted) against a rounding allowance
         * of 0.42: taken back, the level ended 21 % above the least norm (lean_step_refine) */
        {{207.553574760248, -289.7191231232378, -239.5078005537738, -8.558975575846016, -176.7243244649512, -164.3471645720493},
         {-897.6801544746127, -341.3316721925024, -502.971171134677, -599.083710114269, -133.58315205604174, 0.0, -148.48991643857394, -933.2762098031443},
         {789.2838750566489, 427.1324620939209, 325.6677763998192, 293.3061849388786, 264.0965530483671, 111.59921536840146, 142.66480329676273, 235.98487446387549},
         {3.0872779188193635, 2.6725787015203575, 1.6881491549449434, 4.895192434555868, 0.841927845654119, 0.5396409049975043, 0.4882308712382324, 4.740806135771759},
         {6.7595203308407985, 0.12105776620011062, 2.6377169855748646, 3.2582852051736206, 7.158130137039194, 9.30008612865686},
         0u},
        /* sweep case 55749 */
        {{73.78466032982118, 19.822784957381323, 284.3595639378607, 142.21844522986441,
          224.29816089679036, -72.97691407434309},
         {-320.5983396846668, -625.0190194456762, -650.839799262119, -409.11681249019693,
          -663.5862979391545, -223.01495245259113, 0.0, -227.32086477066665},
         {814.7606797444781, 476.73431900422486, 750.3823925013266, 704.603345354193,
          123.55134927423894, 428.9106434969364, 811.0952272762919, 320.1512509073422},
         {3.3449463064242653, 1.849823017310532, 2.575497420947387, 4.820945310465332,
          0.48835627500591394, 4.384623213802243, 3.9262343814904432, 2.77529765114037},
         {6.5223290018301405, 1.4981627576218466, 2.7378864189215, 7.5298013756001385,
          2.3028900297595705, 0.5887576351527941},
         1u},
        /* sweep case 84363 */
        {{283.414844422011, 577.9931185992627, -383.9046311945655, 735.8982252968468,
          -562.8089347899339, -781.0614157700105},
         {-520.6129725503108, -427.8916451654071, -171.56286628691498, -869.8139602811308,
          -732.1230127542666, -257.7979692426777, 0.0, -880.7628507446666},
         {136.00542967770866, 108.68069926578849, 182.6100412713285, 830.5431305072918,
          995.4957545485884, 209.10264735147595, 293.3720158861819, 772.5523017628211},
         {4.691737626371678, 1.551764711308529, 0.5752428534957804, 3.7609683497395543,
          3.216872945016015, 3.159042660574556, 4.975902848112773, 0.5842390350571296},
         {8.533929883258034, 9.117122916042952, 0.10043228323802098, 0.1288119546741908,
          5.120352806084867, 6.032348013920297},
         2u},
        /* sweep case 97091 */
        {{16.487952135859253, 159.92985870628019, 189.29395582886121, -33.88073695341309,
          -202.12100952419044, 158.00238209359364},
         {-487.7063355070668, -829.6356437173458, 0.0, 0.0, -663.7128266243152,
          -577.039873130074, -138.85545838173343, -273.57061576173453},
         {644.7581214795898, 234.96003504165674, 150.3001657587535, 288.41066013465854,
          687.7606914168188, 103.16849562007205, 934.8095768633762, 334.84734639574344},
         {1.4575153826262495, 3.0285616431700224, 4.873678438253296, 0.47753989634068417,
          1.7736933862709539, 2.9134498401951743, 2.146295405802751, 0.6513088138497913},
         {1.1705595017704544, 4.310518439338513, 6.351348839259849, 0.11289019453877501,
          0.2552827009704321, 7.2476430241368615},
         0u},
    };
    unsigned k;
    for (k = 0; k < sizeof cases / sizeof cases[0]; ++k) {
        double rel = 0.0;
        if (!ln_check(&cases[k], &rel, 0)) {
            fprintf(stderr, "float sweep failing case %u: T'WT %.3g above the least norm\n", k,
                    rel);
            CHECK(0);
        }
    }
}

/* the float sweep's cases the single-rounded weighted residual (and case 7633: the
 * least-norm multipliers' test) had left above relative 1e-6 of the least norm (the
 * issue's criterion, not the derived tolerance): at a saturated optimum |S^2 rho| is many
 * times the free columns' share, and its rounding had moved the face's answer (case
 * 112363: 14 units of T in float, 1.5e-6 above); lean_resid_w keeps it as a double word */
static void test_float_sweep_literal(void)
{
    static const ln_case cases[] = {
        /* sweep case 112363 */
        {{-7177.965070961867, -8682.031322335959, -10701.596564160276, -13126.388999105397,
          -10863.072080861832, -19460.364663875374},
         {-444.3981499177022, -370.0210755506658, -986.5025051897774, -658.0447464410247, 0.0,
          0.0, -403.63608643347743, -457.4382925933974},
         {426.35222932184814, 327.18123515664115, 668.7518187829912, 805.5218557536434,
          116.43966075529346, 494.4314987075777, 728.4863610037007, 658.884293060504},
         {4.855656675725703, 2.1818178368717565, 4.165270861729258, 3.287438997793458,
          2.3998452658096685, 1.984558688710028, 3.34117378051753, 4.857085918934324},
         {4.786067368132365, 3.6991221784461805, 6.141927158674423, 6.127106397659048,
          0.9642183541417292, 1.622751425860387},
         137u},
        /* sweep case 7633: a one-way thruster kept at 0 whose first-level multiplier is 0
         * (its column in the free columns' span) and whose least-norm multiplier has the
         * wrong sign (the free columns make up for it): 6.6e-6 above until lean_recheck
         * tested the least-norm multipliers too (lean_recheck_norm) */
        {{-192.2179678459391, 198.1190876207331, -137.58180300481834, -110.01188899646905,
          33.343215965214654, 83.49313690387352},
         {-587.6734082771986, 0.0, -554.4393116459584, -727.7557174023193, 0.0,
          -655.6735920901447, -884.6120437862808, -592.0170796695711},
         {609.2958279722543, 468.2998042420785, 372.4601633442129, 507.3504862728258,
          508.0064373375739, 686.2067973632471, 986.7699243567497, 775.678111876908},
         {0.6413523180439883, 4.566949342045171, 1.4043819654441556, 4.105009630911731,
          2.7824831699272687, 2.221079981235184, 0.8136987384356731, 1.4640500431348726},
         {1.0, 1.0, 1.0, 1.0, 1.0, 1.0},
         0u},
        /* sweep case 9010 */
        {{-16192.455561673378, -14744.901379750952, -15241.602473089824, -5207.055121220785,
          3175.377464705309, 9628.149129734935},
         {-200.81252992424027, -499.5688676880993, 0.0, -548.3091508535235, -504.75177424018636,
          -108.26654985633826, -157.5398948954603, -683.3886224746478},
         {744.9001780272941, 582.690884441844, 934.1307148268216, 827.5281275623138,
          694.596831197772, 600.7855987140206, 513.9836723503345, 180.8952226242633},
         {1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0},
         {5.2723944957252415, 6.125095532366949, 8.53708511044257, 3.391976005615148,
          3.498439986604477, 7.410039721355226},
         16u},
    };
    unsigned k;
    for (k = 0; k < sizeof cases / sizeof cases[0]; ++k) {
        double rel = 0.0;
        CHECK(ln_check(&cases[k], &rel, 0));
        if (!(rel <= 1e-6)) {
            fprintf(stderr, "float sweep literal case %u: T'WT %.3g above the least norm\n", k,
                    rel);
            CHECK(0);
        }
    }
}

/*
 * lean_refine's active-set step (refine_block, c_src/alloc/lean.inc): a refinement whose
 * answer leaves the box moves to the first bound it crosses and fixes that thruster there.
 * Double problems that take it are rare: searches of 17 to 18 million problems of
 * ln_generate's distribution (its seeds offset by 1000003 per million, the offset noted with
 * each case), on private builds of the library that counted refine_block's calls, found
 * about 20 each (none in ln_generate's own first million), of two kinds. Which problems
 * reach it depends on the rounding of the whole solve (the pseudo-inverse's start
 * included): of the first kind, each of the three below reaches it with some of the
 * versions of geometry.inc tried and not with others, at least one with each; the second
 * kind reached it with every version. All are round values (exact in float too).
 *   - The first face (cases 0 to 2): a one-way thruster whose answer is exactly its lower
 *     bound 0 ends the level a few units of the thrust scale inside it (about 1e-14 to
 *     1e-13), and the refinement's answer is a rounding outside it (about -1e-29): the step
 *     to it is blocked a few EPS short of its length and that thruster fixed at 0, the
 *     smaller face refined. Case 1 is saturated (its wrench error is 1.2e7), 0 and 2 give
 *     their wrench to rounding.
 *   - A release blocked at once (cases 3, 4): a one-way thruster at its upper bound ended
 *     the least-norm level held at its lower bound by the working set (a step of
 *     lean_norm_descent that lost the wrench was taken back in T, not in the working set);
 *     lean_recheck released it, the face with it free had its answer far outside the box,
 *     and the active-set step was blocked by that thruster itself at length 0. That gap is
 *     closed (a step taken back restores its working set too): these two no longer reach
 *     refine_block and stay as regressions of it, with case 5, which it left 1.9 % above
 *     the least norm (T' W T 481,716 against 472,567) with one build of geometry.inc.
 * Each result: the limits, the certificate of ln_check against the exact enumeration
 * (alloc_exact.h), and, both ways, the wrench error and T' W T against the exact optimum's.
 * The wrench S B T is within steps d of y* on every axis (d = exact_band, 256 EPS of the
 * wrench's sums over the box), plus one d for the two evaluations in double (werr2 and the
 * oracle's, each within 8 DBL_EPSILON of the sums): with D = (steps + 1) d,
 * |e - e*| = |dy' (y + y* - 2 S tau)| <= sqrt(6) D (2 sqrt(e*) + sqrt(6) D). T' W T with the
 * wrench held moves by 2 lambda' dy either way: |N - N*| <= exact_norm_tol N*.
 */
static void test_refine_block_cases(void)
{
    static const ln_case cases[] = {
        /* sweep case 364759 (seed offset 3): thruster 5 failed; thruster 4 blocks */
        {{-131.25, -131.25, 0.0, 0.0, 0.0, 18.75},
         {-400.0, -1000.0, -300.0, -500.0, 0.0, -200.0, 0.0, -700.0},
         {300.0, 600.0, 900.0, 300.0, 500.0, 900.0, 100.0, 400.0},
         {1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0},
         {1.0, 1.0, 1.0, 1.0, 1.0, 1.0},
         32u},
        /* sweep case 482577 (seed offset 15): thrusters 1 and 7 failed; thruster 6 blocks */
        {{1875.0, 0.0, 625.0, 937.5, 3437.5, 0.0},
         {-1000.0, -400.0, -300.0, -500.0, -600.0, -1000.0, 0.0, -700.0},
         {100.0, 200.0, 200.0, 200.0, 200.0, 900.0, 900.0, 800.0},
         {3.25, 0.25, 0.5, 0.75, 3.25, 4.25, 2.75, 2.25},
         {1.0, 1.0, 1.0, 1.0, 1.0, 1.0},
         130u},
        /* sweep case 983753 (seed offset 4): thruster 1 failed; thruster 3 blocks */
        {{0.0, 281.25, 0.0, 206.25, 0.0, 243.75},
         {-500.0, -100.0, 0.0, 0.0, -600.0, -800.0, -700.0, 0.0},
         {900.0, 800.0, 900.0, 300.0, 700.0, 300.0, 800.0, 200.0},
         {1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0},
         {1.0, 1.0, 1.0, 1.0, 1.0, 1.0},
         2u},
        /* sweep case 91539 (seed offset 1): thruster 5 failed; thruster 2 (0 .. 500) released
         * at 500, blocks */
        {{-168.75, 206.25, 187.5, -300.0, -225.0, 281.25},
         {-300.0, -800.0, 0.0, -800.0, -600.0, -600.0, -600.0, -700.0},
         {900.0, 900.0, 500.0, 800.0, 600.0, 1000.0, 800.0, 900.0},
         {4.5, 2.5, 4.25, 1.75, 0.25, 2.25, 3.25, 2.75},
         {3.0, 4.25, 9.0, 0.5, 3.75, 3.0},
         32u},
        /* sweep case 374643 (seed offset 1): thruster 3 (0 .. 400) released at 400, blocks */
        {{562.5, -93.75, -1031.25, 1406.25, 1312.5, 1406.25},
         {-100.0, 0.0, -800.0, 0.0, -900.0, -700.0, -900.0, -600.0},
         {700.0, 700.0, 800.0, 400.0, 300.0, 100.0, 300.0, 200.0},
         {4.75, 4.0, 1.0, 3.25, 0.25, 1.25, 3.0, 0.75},
         {1.0, 1.0, 1.0, 1.0, 1.0, 1.0},
         0u},
        /* the working-set gap's least-norm failure (case 5) */
        {{-262.5, -168.75, -225.0, -206.25, 206.25, 56.25},
         {-800.0, -800.0, 0.0, -500.0, 0.0, -600.0, 0.0, -500.0},
         {600.0, 700.0, 100.0, 500.0, 900.0, 400.0, 100.0, 300.0},
         {5.0, 3.0, 2.5, 3.75, 1.75, 1.25, 4.25, 3.25},
         {1.0, 1.0, 1.0, 1.0, 1.0, 1.0},
         0u},
    };
    unsigned k;
    for (k = 0; k < sizeof cases / sizeof cases[0]; ++k) {
        const ln_case *c = &cases[k];
        msv_alloc a;
        msv_alloc_out out;
        exact_ln x;
        msv_real tau[6];
        double lo[MSV_MAX_THRUSTERS], hi[MSV_MAX_THRUSTERS], rel = 0.0, D, e, N;
        unsigned i;
        if (!ln_check(c, &rel, 0)) {
            fprintf(stderr, "refine_block case %u: T'WT %.3g above the least norm\n", k, rel);
            CHECK(0);
        }
        /* the same solve (ln_check's), against the exact optimum both ways */
        ln_alloc(c, &a);
        for (i = 0; i < 6u; ++i) {
            tau[i] = R(c->tau[i]);
        }
        for (i = 0; i < a.n; ++i) {
            lo[i] = (c->faults & (1u << i)) ? 0.0 : (double)R(c->lo[i]);
            hi[i] = (c->faults & (1u << i)) ? 0.0 : (double)R(c->hi[i]);
        }
        CHECK_STATUS(msv_alloc_run(&a, tau, &out), MSV_OK);
        exact_least_norm(&a, lo, hi, tau, &x);
        D = (double)(out.iterations + 1u) * exact_band(&x);
        e = werr2(&a, out.thrust, tau);
        N = tnorm2(&a, out.thrust);
        CHECK_NEAR(e, x.e, sqrt(6.0) * D * (2.0 * sqrt(x.e) + sqrt(6.0) * D));
        CHECK_NEAR(N, x.N, exact_norm_tol(&x, out.iterations) * x.N);
    }
}

/* a seeded sweep of the generator: every case certified (in float, but the known failures
 * of alloc_exact.h) */
static void test_sweep(unsigned n, int report)
{
    unsigned k, bad = 0u;
    double worst = 0.0;
    for (k = 0; k < n; ++k) {
        ln_case c;
        double rel = 0.0;
        ln_generate(k, &c);
        if (!report && k % EXACT_STRIDE != 0u) {
            continue;
        }
        if (!ln_check(&c, &rel, 1)) {
            ++bad;
            if (report) {
                printf("case %u fails: relative excess %.3g\n", k, rel);
            }
        }
        worst = (rel > worst) ? rel : worst;
    }
    if (report) {
        printf("%u cases, %u fail, worst relative excess %.3g\n", n, bad, worst);
    } else {
        CHECK(bad == 0u);
    }
}

int main(void)
{
    const char *sweep = getenv("MSVCTL_LEASTNORM_SWEEP"), *one = getenv("MSVCTL_LEASTNORM_CASE");
    if (one != NULL) {
        ln_case c;
        double rel = 0.0;
        ln_generate((unsigned)strtoul(one, NULL, 10), &c);
        printf("case %s: %s, relative excess %.3g\n", one, ln_check(&c, &rel, 1) ? "passes" : "fails",
               rel);
        return 0;
    }
    if (sweep != NULL) {
        test_sweep((unsigned)strtoul(sweep, NULL, 10), 1);
        return 0;
    }
    test_nightly_case();
    test_float_sweep_cases();
    test_float_sweep_failing();
    test_float_sweep_literal();
    test_refine_block_cases();
    test_sweep(200u, 0);
    return check_report("test_alloc_leastnorm");
}
