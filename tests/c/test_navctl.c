/* The controller on the navigator's estimate (navctl.h, docs/navigation.md, "The controller
 * on the estimate"): msv_nav_ctrl_input's statuses and its input by mode (OK, DEGRADED,
 * rejoin_limit), and msv_navctl_step against the sequence it stands for, msv_nav_step,
 * msv_nav_ctrl_input and msv_ctrl_step (msv_ctrl_skip and the safe output when there is no
 * valid estimate). */
#include "test_vehicle.h"

#define DT 0.05

/* R(Theta) in double, the body-to-NED rotation of model.h (the same as test_nav.c's) */
static void rot_d(const double att[3], double Rm[3][3])
{
    const double sph = sin(att[0]), cph = cos(att[0]), sth = sin(att[1]), cth = cos(att[1]);
    const double sps = sin(att[2]), cps = cos(att[2]);
    Rm[0][0] = cps * cth;
    Rm[0][1] = -sps * cph + cps * sth * sph;
    Rm[0][2] = sps * sph + cps * cph * sth;
    Rm[1][0] = sps * cth;
    Rm[1][1] = cps * cph + sph * sth * sps;
    Rm[1][2] = -cps * sph + sth * sps * cph;
    Rm[2][0] = -sth;
    Rm[2][1] = cth * sph;
    Rm[2][2] = cth * cph;
}

/* a navigator output in the given mode: every field set (health 0), finite, nonzero */
static void nav_out_fill(msv_nav_out *o, unsigned mode)
{
    static const double eta[6] = {12.5, -7.25, 31.0, 0.12, -0.21, 2.4};
    static const double nu[6] = {0.8, -0.35, 0.15, 0.02, -0.03, 0.05};
    unsigned i;
    memset(o, 0, sizeof *o);
    for (i = 0; i < 6u; ++i) {
        o->eta[i] = R(eta[i]);
        o->nu[i] = R(nu[i]);
    }
    for (i = 0; i < 3u; ++i) {
        o->pos_std[i] = R(0.4);
        o->vel_std[i] = R(0.01);
    }
    o->mode = mode;
}

/* a controller input with a plan of its own (pose, rate, acceleration) and a measured pose
 * that is not the estimate's */
static void input_fill(msv_ctrl_input *in)
{
    unsigned i;
    for (i = 0; i < 6u; ++i) {
        in->eta[i] = R(-100.0 - (double)i);
        in->nu[i] = R(-10.0 - (double)i);
        in->eta_r[i] = R(0.5 * (double)i - 1.0);
        in->eta_dot_r[i] = R(0.125 * (double)i + 0.25);
        in->eta_ddot_r[i] = R(0.01 * (double)i - 0.02);
    }
    in->eta_r[0] = R(20.0);
    in->eta_r[1] = R(-3.0);
}

static int same(const msv_real *a, const msv_real *b, unsigned n)
{
    return memcmp(a, b, n * sizeof *a) == 0;
}

/* eta and nu are the estimate's, bit for bit */
static void check_estimate_copied(const msv_ctrl_input *in, const msv_nav_out *o)
{
    CHECK(same(in->eta, o->eta, 6u));
    CHECK(same(in->nu, o->nu, 6u));
}

static void test_input_status(void)
{
    msv_nav_out o;
    msv_ctrl_input in, before;
    nav_out_fill(&o, MSV_NAV_MODE_OK);
    input_fill(&in);
    before = in;
    CHECK_STATUS(msv_nav_ctrl_input(NULL, R(0), &in), MSV_E_NULL);
    CHECK_STATUS(msv_nav_ctrl_input(&o, R(0), NULL), MSV_E_NULL);
    CHECK_STATUS(msv_nav_ctrl_input(&o, R(NAN), &in), MSV_E_PARAM);
    CHECK_STATUS(msv_nav_ctrl_input(&o, R(INFINITY), &in), MSV_E_PARAM);
    CHECK_STATUS(msv_nav_ctrl_input(&o, R(-INFINITY), &in), MSV_E_PARAM);
    CHECK_STATUS(msv_nav_ctrl_input(&o, R(-1), &in), MSV_E_PARAM);
    CHECK_STATUS(msv_nav_ctrl_input(&o, R(-1e-30), &in), MSV_E_PARAM);
    /* INVALID: MSV_E_NAV and the input untouched, whatever rejoin_limit (if valid) */
    nav_out_fill(&o, MSV_NAV_MODE_INVALID);
    CHECK_STATUS(msv_nav_ctrl_input(&o, R(0), &in), MSV_E_NAV);
    CHECK(memcmp(&in, &before, sizeof in) == 0);
    CHECK_STATUS(msv_nav_ctrl_input(&o, R(1), &in), MSV_E_NAV);
    CHECK(memcmp(&in, &before, sizeof in) == 0);
    /* a rejoin_limit out of range is refused before the mode is looked at */
    CHECK_STATUS(msv_nav_ctrl_input(&o, R(-1), &in), MSV_E_PARAM);
    /* a mode that is none of the three */
    nav_out_fill(&o, 3u);
    CHECK_STATUS(msv_nav_ctrl_input(&o, R(0), &in), MSV_E_PARAM);
    nav_out_fill(&o, 0xFFFFFFFFu);
    CHECK_STATUS(msv_nav_ctrl_input(&o, R(1), &in), MSV_E_PARAM);
}

/* OK mode: eta and nu become the estimate; the plan is kept bit for bit without a limit
 * (rejoin_limit 0) and within it */
static void test_input_ok(void)
{
    static const double limits[3] = {0.0, 1e30, 8.0};
    msv_nav_out o;
    msv_ctrl_input in, before;
    unsigned k;
    nav_out_fill(&o, MSV_NAV_MODE_OK);
    for (k = 0; k < 3u; ++k) {
        input_fill(&in);
        /* limit 8: the plan (20, -3) is 8.19 m from the estimate (12.5, -7.25); within it
         * for the first two (off, and 1e30) */
        if (k == 2u) {
            in.eta_r[0] = R(16.5); /* (16.5, -4.25): (4, 3) from the estimate, 5 m */
            in.eta_r[1] = R(-4.25);
        }
        before = in;
        CHECK_STATUS(msv_nav_ctrl_input(&o, R(limits[k]), &in), MSV_OK);
        check_estimate_copied(&in, &o);
        CHECK(same(in.eta_r, before.eta_r, 6u));
        CHECK(same(in.eta_dot_r, before.eta_dot_r, 6u));
        CHECK(same(in.eta_ddot_r, before.eta_ddot_r, 6u));
    }
    /* exactly at the limit: (4, 3) from the estimate is 5 m to the last bit (all exact):
     * "no change within it" */
    input_fill(&in);
    in.eta_r[0] = R(16.5);
    in.eta_r[1] = R(-4.25);
    before = in;
    CHECK_STATUS(msv_nav_ctrl_input(&o, R(5), &in), MSV_OK);
    CHECK(same(in.eta_r, before.eta_r, 6u));
}

/* OK mode beyond rejoin_limit L: the horizontal reference moves to L from the estimate on the
 * segment towards the plan, e_new = est + (L / d) (plan - est), d = |plan - est|; nothing else
 * of the plan changes. The rounding: plan - est (half a unit of |plan - est|), d (the sum of
 * squares and its root: about 2 EPS relative), f = L / d (3 EPS), f (plan - est) (4.5 EPS of
 * L) and the sum (half a unit of |e_new|): within EPS (5 L + |e_new|); the reference below is
 * in double from the same msv_real numbers. */
static void test_input_rejoin(void)
{
    static const double cases[][3] = {
        /* plan x, plan y, limit; the estimate is (12.5, -7.25) */
        {15.5, -3.25, 2.0},      /* (3, 4): 5 m, to 2 m: (13.7, -5.65) */
        {-40.0, 60.0, 1.0},      /* 85.4 m, to 1 m */
        {12.5, -1000.0, 0.25},   /* straight along -y */
        {12.5000001, -7.2, 1e-3}, /* 5 cm, to 1 mm */
    };
    msv_nav_out o;
    unsigned k;
    nav_out_fill(&o, MSV_NAV_MODE_OK);
    for (k = 0; k < sizeof cases / sizeof cases[0]; ++k) {
        msv_ctrl_input in, before;
        const double L = (double)R(cases[k][2]);
        double ex, ey, d, want[2];
        unsigned j;
        input_fill(&in);
        in.eta_r[0] = R(cases[k][0]);
        in.eta_r[1] = R(cases[k][1]);
        before = in;
        ex = (double)in.eta_r[0] - (double)o.eta[0];
        ey = (double)in.eta_r[1] - (double)o.eta[1];
        d = sqrt(ex * ex + ey * ey);
        CHECK(d > L);
        want[0] = (double)o.eta[0] + L / d * ex;
        want[1] = (double)o.eta[1] + L / d * ey;
        CHECK_STATUS(msv_nav_ctrl_input(&o, R(L), &in), MSV_OK);
        check_estimate_copied(&in, &o);
        for (j = 0; j < 2u; ++j) {
            CHECK_NEAR(in.eta_r[j], want[j], TEST_EPS * (5.0 * L + fabs(want[j])));
        }
        /* at L from the estimate (the same rounding, relative to L) */
        {
            const double nx = (double)in.eta_r[0] - (double)o.eta[0];
            const double ny = (double)in.eta_r[1] - (double)o.eta[1];
            CHECK_NEAR(sqrt(nx * nx + ny * ny), L,
                       TEST_EPS * (5.0 * L + fabs(want[0]) + fabs(want[1])));
        }
        CHECK(same(in.eta_r + 2, before.eta_r + 2, 4u));
        CHECK(same(in.eta_dot_r, before.eta_dot_r, 6u));
        CHECK(same(in.eta_ddot_r, before.eta_ddot_r, 6u));
    }
}

/* DEGRADED mode: eta, nu the estimate; eta_r[0..1] the estimate's x, y (bit for bit);
 * eta_dot_r[0..1] its NED horizontal velocity, rows 0 and 1 of R(Theta) nu; the rest of the
 * plan (depth, attitude, their rates, every acceleration) kept bit for bit, whatever
 * rejoin_limit. The rounding of R v: each entry of R is a sum of products of two or three
 * sines and cosines (msv_sincos: within 2 EPS relative each), within 8 EPS (its terms' sum of
 * magnitudes is at most 1); the row times v adds 1.5 EPS |v|_1: 10 EPS |v|_1, and as much for
 * the reference in double (DBL_EPSILON): 20 EPS |v|_1. */
static void test_input_degraded(void)
{
    static const double atts[][3] = {
        {0.0, 0.0, 0.0},
        {0.0, 0.0, 1.5707963267948966}, /* psi = 90 deg: (x_dot, y_dot) = (-v, u) */
        {0.12, -0.21, 2.4},
        {-0.6, 0.9, -2.9},
    };
    static const double limits[2] = {0.0, 0.5};
    msv_nav_out o;
    unsigned k, l;
    for (k = 0; k < sizeof atts / sizeof atts[0]; ++k) {
        for (l = 0; l < 2u; ++l) {
            msv_ctrl_input in, before;
            double att[3], Rm[3][3], v[3], v1 = 0.0;
            unsigned i, j;
            nav_out_fill(&o, MSV_NAV_MODE_DEGRADED);
            for (i = 0; i < 3u; ++i) {
                o.eta[3 + i] = R(atts[k][i]);
                att[i] = (double)o.eta[3 + i];
                v[i] = (double)o.nu[i];
                v1 += fabs(v[i]);
            }
            rot_d(att, Rm);
            input_fill(&in);
            before = in;
            CHECK_STATUS(msv_nav_ctrl_input(&o, R(limits[l]), &in), MSV_OK);
            check_estimate_copied(&in, &o);
            CHECK(in.eta_r[0] == o.eta[0] && in.eta_r[1] == o.eta[1]);
            for (j = 0; j < 2u; ++j) {
                const double want = Rm[j][0] * v[0] + Rm[j][1] * v[1] + Rm[j][2] * v[2];
                CHECK_NEAR(in.eta_dot_r[j], want, 20.0 * TEST_EPS * v1);
            }
            if (k == 1u) {
                /* the closed form at psi = 90 deg: -v and u (psi's cosine is 6e-17 in
                 * double, 4e-8 in float: within the bound) */
                CHECK_NEAR(in.eta_dot_r[0], -v[1], 20.0 * TEST_EPS * v1);
                CHECK_NEAR(in.eta_dot_r[1], v[0], 20.0 * TEST_EPS * v1);
            }
            CHECK(same(in.eta_r + 2, before.eta_r + 2, 4u));
            CHECK(same(in.eta_dot_r + 2, before.eta_dot_r + 2, 4u));
            CHECK(same(in.eta_ddot_r, before.eta_ddot_r, 6u));
        }
    }
}

/* ---- msv_navctl_step ------------------------------------------------------------------- */

static void ctrl_config(msv_ctrl_config *cfg)
{
    CHECK_STATUS(msv_ctrl_config_default(cfg), MSV_OK);
    test_vehicle(&cfg->vehicle);
}

/* the safe output: every field zero but the status */
static int is_safe_output(const msv_ctrl_output *o, msv_status st)
{
    static const msv_real zero[MSV_MAX_THRUSTERS] = {0};
    return same(o->thrust, zero, MSV_MAX_THRUSTERS) && same(o->tau_cmd, zero, 6u) &&
           same(o->tau_achieved, zero, 6u) && same(o->w_hat, zero, 6u) &&
           same(o->eta_used, zero, 6u) && same(o->nu_used, zero, 6u) && o->sat_mask == 0u &&
           o->axis_limited == 0u && o->alloc_iterations == 0u && o->alloc_capped == 0u &&
           o->status == st;
}

/* two controller outputs equal, field by field, bit for bit */
static int same_output(const msv_ctrl_output *a, const msv_ctrl_output *b)
{
    return same(a->thrust, b->thrust, MSV_MAX_THRUSTERS) && same(a->tau_cmd, b->tau_cmd, 6u) &&
           same(a->tau_achieved, b->tau_achieved, 6u) && same(a->w_hat, b->w_hat, 6u) &&
           same(a->eta_used, b->eta_used, 6u) && same(a->nu_used, b->nu_used, 6u) &&
           a->sat_mask == b->sat_mask && a->axis_limited == b->axis_limited &&
           a->alloc_iterations == b->alloc_iterations && a->alloc_capped == b->alloc_capped &&
           a->status == b->status;
}

static int same_nav_out(const msv_nav_out *a, const msv_nav_out *b)
{
    return same(a->eta, b->eta, 6u) && same(a->nu, b->nu, 6u) &&
           same(a->pos_std, b->pos_std, 3u) && same(a->vel_std, b->vel_std, 3u) &&
           a->depth_bias == b->depth_bias && a->health == b->health && a->mode == b->mode;
}

static int same_input(const msv_ctrl_input *a, const msv_ctrl_input *b)
{
    return memcmp(a, b, sizeof *a) == 0; /* (msv_real arrays only: no padding) */
}

/* noise-free measurements of sample k of a vehicle moving at a constant NED velocity with a
 * slowly turning attitude: AHRS, DVL and depth every sample, a fix every 20 */
static void meas_at(unsigned long k, msv_nav_meas *m)
{
    static const double p0[3] = {10.0, -5.0, 20.0}, v[3] = {0.3, 0.1, 0.02};
    static const double att0[3] = {0.02, -0.03, 0.4}, rate[3] = {0.001, -0.002, 0.01};
    const double t = (double)k * DT;
    double att[3], Rm[3][3];
    unsigned i;
    memset(m, 0, sizeof *m);
    for (i = 0; i < 3u; ++i) {
        att[i] = att0[i] + rate[i] * t;
    }
    rot_d(att, Rm);
    m->ahrs_valid = 1;
    m->dvl_valid = 1;
    m->depth_valid = 1;
    for (i = 0; i < 3u; ++i) {
        m->att[i] = R(att[i]);
        m->rates[i] = R(rate[i]);
        m->dvl[i] = R(Rm[0][i] * v[0] + Rm[1][i] * v[1] + Rm[2][i] * v[2]);
    }
    m->depth = R(p0[2] + v[2] * t);
    if (k % 20u == 0u) {
        m->fix_valid = 7;
        for (i = 0; i < 3u; ++i) {
            m->fix[i] = R(p0[i] + v[i] * t);
        }
        m->fix_range = R(100);
    }
}

/* the plan at sample k: 3 m ahead and 2 m to the left of the vehicle's track (beyond a
 * rejoin_limit of 1 m), at its depth, a constant heading, with a rate and an acceleration */
static void plan_at(unsigned long k, msv_ctrl_input *in)
{
    const double t = (double)k * DT;
    memset(in, 0, sizeof *in);
    in->eta_r[0] = R(13.0 + 0.3 * t);
    in->eta_r[1] = R(-7.0 + 0.1 * t);
    in->eta_r[2] = R(20.0 + 0.02 * t);
    in->eta_r[5] = R(0.4);
    in->eta_dot_r[0] = R(0.3);
    in->eta_dot_r[1] = R(0.1);
    in->eta_dot_r[2] = R(0.02);
    in->eta_ddot_r[0] = R(0.001);
    in->eta_ddot_r[5] = R(-0.002);
}

/* NULL pointers, an uninitialised navigator, a NULL input: the error, and the safe output
 * with the controller marked for re-prime whenever c and out are given */
static void test_step_errors(void)
{
    msv_ctrl_config cfg;
    msv_ctrl c;
    msv_nav_config nc;
    msv_nav nav, z;
    msv_nav_meas m;
    msv_nav_out o;
    msv_ctrl_input in;
    msv_ctrl_output out;
    ctrl_config(&cfg);
    CHECK_STATUS(msv_ctrl_init(&c, &cfg), MSV_OK);
    CHECK_STATUS(msv_nav_config_default(&nc), MSV_OK);
    CHECK_STATUS(msv_nav_init(&nav, &nc), MSV_OK);
    meas_at(0u, &m);
    plan_at(0u, &in);
    CHECK_STATUS(msv_navctl_step(NULL, &nav, &m, R(1), &in, &out, &o), MSV_E_NULL);
    CHECK_STATUS(msv_navctl_step(&c, &nav, &m, R(1), &in, NULL, &o), MSV_E_NULL);
    /* msv_nav_step's own errors */
    c.reprime = 0u;
    memset(&out, 0x5A, sizeof out);
    CHECK_STATUS(msv_navctl_step(&c, NULL, &m, R(1), &in, &out, &o), MSV_E_NULL);
    CHECK(is_safe_output(&out, MSV_E_NULL) && c.reprime == 1u);
    c.reprime = 0u;
    memset(&out, 0x5A, sizeof out);
    CHECK_STATUS(msv_navctl_step(&c, &nav, NULL, R(1), &in, &out, &o), MSV_E_NULL);
    CHECK(is_safe_output(&out, MSV_E_NULL) && c.reprime == 1u);
    c.reprime = 0u;
    memset(&out, 0x5A, sizeof out);
    CHECK_STATUS(msv_navctl_step(&c, &nav, &m, R(1), &in, &out, NULL), MSV_E_NULL);
    CHECK(is_safe_output(&out, MSV_E_NULL) && c.reprime == 1u);
    memset(&z, 0, sizeof z);
    c.reprime = 0u;
    memset(&out, 0x5A, sizeof out);
    CHECK_STATUS(msv_navctl_step(&c, &z, &m, R(1), &in, &out, &o), MSV_E_NOT_INIT);
    CHECK(is_safe_output(&out, MSV_E_NOT_INIT) && c.reprime == 1u);
    /* msv_nav_ctrl_input's: a NULL input, a bad rejoin_limit (the navigator has stepped) */
    c.reprime = 0u;
    memset(&out, 0x5A, sizeof out);
    CHECK_STATUS(msv_navctl_step(&c, &nav, &m, R(1), NULL, &out, &o), MSV_E_NULL);
    CHECK(is_safe_output(&out, MSV_E_NULL) && c.reprime == 1u);
    c.reprime = 0u;
    memset(&out, 0x5A, sizeof out);
    meas_at(1u, &m);
    CHECK_STATUS(msv_navctl_step(&c, &nav, &m, R(-1), &in, &out, &o), MSV_E_PARAM);
    CHECK(is_safe_output(&out, MSV_E_PARAM) && c.reprime == 1u);
}

/*
 * 600 samples of msv_navctl_step (twin A) against the sequence it stands for (twin B, the
 * firmware's loop of navctl.h: msv_nav_step, msv_nav_ctrl_input, msv_ctrl_step, or
 * msv_ctrl_skip on MSV_E_NAV), from the same measurements and plan: the statuses, the
 * controller's outputs, the navigator's outputs and the inputs the law got are equal bit for
 * bit at every sample (so are the objects' later states, which the later outputs depend
 * on). The run passes through every mode: the DVL lost for samples 200 to 349 (the
 * velocity std beyond degraded_vel_std: DEGRADED), the AHRS lost for 420 to 439 (stale after
 * ahrs_timeout: INVALID, MSV_E_NAV with the safe output and the input untouched, the
 * controller re-primed after it), and OK between them with the plan beyond rejoin_limit.
 */
static void test_step_twins(void)
{
    const msv_real lim = R(1);
    msv_ctrl_config cfg;
    msv_ctrl ca, cb;
    msv_nav_config nc;
    msv_nav na, nb;
    unsigned long k;
    unsigned seen = 0u, clipped = 0u, invalid = 0u, equal = 1u, safe = 1u;
    ctrl_config(&cfg);
    CHECK_STATUS(msv_ctrl_init(&ca, &cfg), MSV_OK);
    CHECK_STATUS(msv_ctrl_init(&cb, &cfg), MSV_OK);
    CHECK_STATUS(msv_nav_config_default(&nc), MSV_OK);
    CHECK_STATUS(msv_nav_init(&na, &nc), MSV_OK);
    CHECK_STATUS(msv_nav_init(&nb, &nc), MSV_OK);
    for (k = 0; k < 600u; ++k) {
        msv_nav_meas m;
        msv_nav_out oa, ob;
        msv_ctrl_input ia, ib, plan;
        msv_ctrl_output outa, outb;
        msv_status sa, sb;
        meas_at(k, &m);
        m.dvl_valid = (unsigned char)(k < 200u || k >= 350u);
        m.ahrs_valid = (unsigned char)(k < 420u || k >= 440u);
        plan_at(k, &plan);
        ia = plan;
        ib = plan;
        memset(&outa, 0x5A, sizeof outa);
        memset(&outb, 0, sizeof outb);
        sa = msv_navctl_step(&ca, &na, &m, lim, &ia, &outa, &oa);
        sb = msv_nav_step(&nb, &m, &ob);
        CHECK(sb == MSV_OK);
        sb = msv_nav_ctrl_input(&ob, lim, &ib);
        if (sb == MSV_OK) {
            const double dx = (double)ib.eta_r[0] - (double)plan.eta_r[0];
            const double dy = (double)ib.eta_r[1] - (double)plan.eta_r[1];
            clipped += (ob.mode == MSV_NAV_MODE_OK && (dx != 0.0 || dy != 0.0)) ? 1u : 0u;
            sb = msv_ctrl_step(&cb, &ib, &outb);
            CHECK(sb == MSV_OK);
        } else {
            CHECK(sb == MSV_E_NAV && ob.mode == MSV_NAV_MODE_INVALID);
            CHECK_STATUS(msv_ctrl_skip(&cb), MSV_OK);
            outb.status = sb; /* the safe output */
            ++invalid;
            CHECK(k >= 420u && k < 440u); /* only while the AHRS is lost */
            /* the safe output, the input untouched, the controller marked for re-prime */
            safe &= (is_safe_output(&outa, MSV_E_NAV) && same_input(&ia, &plan) &&
                     ca.reprime == 1u) ? 1u : 0u;
        }
        seen |= 1u << ob.mode;
        equal &= (sa == sb && same_output(&outa, &outb) && same_nav_out(&oa, &ob) &&
                  same_input(&ia, &ib)) ? 1u : 0u;
        if (!equal) {
            fprintf(stderr, "navctl twins differ at sample %lu (status %d, %d; mode %u)\n", k,
                    (int)sa, (int)sb, ob.mode);
            CHECK(0);
            return;
        }
    }
    CHECK(equal && safe);
    CHECK(seen == 7u);     /* OK, DEGRADED and INVALID all met */
    CHECK(clipped > 0u);   /* the rejoin limit moved the plan in OK mode */
    /* stale once the AHRS is ahrs_timeout = 0.5 s = 10 samples old: samples 430 to 439 (one
     * either way for the rounding of the age's sum in float) */
    CHECK(invalid >= 9u && invalid <= 11u);
    printf("navctl twins: 600 samples equal bit for bit (%u clipped by rejoin_limit, %u INVALID)\n",
           clipped, invalid);
}

int main(void)
{
    test_input_status();
    test_input_ok();
    test_input_rejoin();
    test_input_degraded();
    test_step_errors();
    test_step_twins();
    return check_report("test_navctl");
}
