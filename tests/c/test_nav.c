/* Onboard navigator (nav.h, docs/navigation.md): configuration, exactness on noise-free
 * data, delayed fixes, covariance health, gating, staleness, bad inputs, modes. */
#include "check.h"

#define DT 0.05

static void rot_d(const double att[3], double R[3][3])
{
    const double sph = sin(att[0]), cph = cos(att[0]), sth = sin(att[1]), cth = cos(att[1]);
    const double sps = sin(att[2]), cps = cos(att[2]);
    R[0][0] = cps * cth;
    R[0][1] = -sps * cph + cps * sth * sph;
    R[0][2] = sps * sph + cps * cph * sth;
    R[1][0] = sps * cth;
    R[1][1] = cps * cph + sph * sth * sps;
    R[1][2] = -cps * sph + sth * sps * cph;
    R[2][0] = -sth;
    R[2][1] = cth * sph;
    R[2][2] = cth * cph;
}

/* the truth: constant NED velocity, a turning attitude */
typedef struct truth {
    double p0[3], v[3], att0[3], rate[3];
} truth;

static void truth_at(const truth *t, double time, double p[3], double att[3])
{
    unsigned i;
    for (i = 0; i < 3; ++i) {
        p[i] = t->p0[i] + t->v[i] * time;
        att[i] = t->att0[i] + t->rate[i] * time;
    }
}

/* noise-free measurements of sample k: AHRS and DVL every sample, depth every sample,
 * fixes every fix_every samples (age 0) */
static void truth_meas(const truth *t, unsigned long k, unsigned fix_every, msv_nav_meas *m)
{
    double p[3], att[3], R[3][3];
    unsigned i;
    memset(m, 0, sizeof(*m));
    truth_at(t, (double)k * DT, p, att);
    rot_d(att, R);
    m->ahrs_valid = 1;
    m->dvl_valid = 1;
    m->depth_valid = 1;
    for (i = 0; i < 3; ++i) {
        m->att[i] = R(att[i]);
        m->rates[i] = R(t->rate[i]); /* Euler rates (test only) */
        m->dvl[i] = R(R[0][i] * t->v[0] + R[1][i] * t->v[1] + R[2][i] * t->v[2]);
    }
    m->depth = R(p[2]);
    if (fix_every != 0u && k % fix_every == 0u) {
        m->fix_valid = 7;
        for (i = 0; i < 3; ++i) {
            m->fix[i] = R(p[i]);
        }
        m->fix_range = R(100);
    }
}

static void nav_cfg(msv_nav_config *c);

/* as truth_meas, with the DVL dvl_lag samples late and the fixes fix_lag samples late (each
 * with its age), the AHRS and the depth on time */
static void truth_meas_late(const truth *t, unsigned long k, unsigned fix_every,
                            unsigned dvl_lag, unsigned fix_lag, msv_nav_meas *m)
{
    msv_nav_meas d, f;
    truth_meas(t, k, 0u, m);
    m->dvl_valid = 0;
    if (k >= dvl_lag) {
        truth_meas(t, k - dvl_lag, 0u, &d);
        m->dvl_valid = 1;
        memcpy(m->dvl, d.dvl, sizeof m->dvl);
        m->dvl_age = R((double)dvl_lag * DT);
    }
    if (k >= fix_lag && (k - fix_lag) % fix_every == 0u) {
        truth_meas(t, k - fix_lag, 1u, &f);
        m->fix_valid = f.fix_valid;
        memcpy(m->fix, f.fix, sizeof m->fix);
        m->fix_range = f.fix_range;
        m->fix_age = R((double)fix_lag * DT);
    }
}

/* Noise-free data with the DVL 2 samples late (rotated with the attitude of its own sample,
 * while the vehicle turns) and the fixes 20 samples late: the truth to rounding, the same
 * bound as on time (test_noise_free). */
static void test_noise_free_late(void)
{
    truth t = {{12.0, -7.0, 30.0}, {0.6, -0.35, 0.12}, {0.05, -0.08, 0.3}, {0.01, -0.004, 0.05}};
    msv_nav_config c;
    msv_nav nav;
    msv_nav_meas m;
    msv_nav_out o;
    unsigned long k;
    unsigned i;
    double worst_p = 0.0, worst_v = 0.0;
    const double vmax = 0.7;
    nav_cfg(&c);
    CHECK_STATUS(msv_nav_init(&nav, &c), MSV_OK);
    for (k = 0; k < 2000u; ++k) {
        double p[3], att[3];
        truth_meas_late(&t, k, 20u, 2u, 20u, &m);
        /* z starts with the first depth: not before the first DVL sample has arrived, so
         * that its velocity starts at the truth too */
        m.depth_valid = (unsigned char)(k >= 2u);
        CHECK_STATUS(msv_nav_step(&nav, &m, &o), MSV_OK);
        if (k < 40u) {
            continue; /* x and y start with the first fix, at sample 0, known at 20 */
        }
        truth_at(&t, (double)k * DT, p, att);
        for (i = 0; i < 3; ++i) {
            const double ep = fabs((double)o.eta[i] - p[i]) / (fabs(p[i]) + vmax);
            const double ev = fabs((double)nav.x[2u * i + 1u] - t.v[i]) / vmax;
            worst_p = ep > worst_p ? ep : worst_p;
            worst_v = ev > worst_v ? ev : worst_v;
        }
        CHECK(o.mode == MSV_NAV_MODE_OK);
    }
    CHECK(worst_p <= (64.0 + 8.0 * 2000.0 * DT) * TEST_EPS);
    CHECK(worst_v <= 64.0 * TEST_EPS);
    printf("noise-free, DVL 2 and fixes 20 samples late: worst position error %.2f eps "
           "(|p| + |v|), velocity %.2f eps |v|\n", worst_p / TEST_EPS, worst_v / TEST_EPS);
    CHECK(nav.fix_fused == 99u && nav.fix_rejected == 0u && nav.dvl_rejected == 0u);
    CHECK(nav.fix_too_old == 0u && nav.replays >= 1998u);
}

static void test_config(void)
{
    msv_nav_config c, d;
    msv_nav nav, before;
    msv_real *fields[] = {&d.dt, &d.accel_psd, &d.bias_walk_psd, &d.fix_std[0], &d.fix_std[1],
                          &d.fix_std[2], &d.fix_range_std, &d.dvl_std, &d.dvl_speed_std,
                          &d.depth_std, &d.depth_bias_std, &d.init_pos_std, &d.init_vel_std,
                          &d.gate, &d.fix_timeout, &d.dvl_timeout, &d.depth_timeout,
                          &d.ahrs_timeout, &d.degraded_std, &d.invalid_std,
                          &d.degraded_vel_std};
    /* 1: must be > 0; 0: must be >= 0 */
    const int positive[] = {1, 1, 0, 1, 1, 1, 0, 1, 0, 1, 0, 0, 1, 1, 1, 1, 1, 1, 1, 1, 1};
    const unsigned nf = (unsigned)(sizeof(fields) / sizeof(fields[0]));
    unsigned i;
    CHECK_STATUS(msv_nav_config_default(NULL), MSV_E_NULL);
    CHECK_STATUS(msv_nav_config_default(&c), MSV_OK);
    CHECK(c.dt == R(0.05));
    CHECK_STATUS(msv_nav_init(NULL, &c), MSV_E_NULL);
    CHECK_STATUS(msv_nav_init(&nav, NULL), MSV_E_NULL);
    memset(&nav, 0xA5, sizeof nav);
    before = nav;
    for (i = 0; i < nf; ++i) {
        const msv_status neg = i == 0 ? MSV_E_DT : MSV_E_PARAM;
        d = c;
        *fields[i] = R(NAN);
        CHECK_STATUS(msv_nav_init(&nav, &d), MSV_E_NONFINITE);
        d = c;
        *fields[i] = R(INFINITY);
        CHECK_STATUS(msv_nav_init(&nav, &d), MSV_E_NONFINITE);
        d = c;
        *fields[i] = R(-1);
        CHECK_STATUS(msv_nav_init(&nav, &d), neg);
        d = c;
        *fields[i] = R(0);
        if (positive[i]) {
            CHECK_STATUS(msv_nav_init(&nav, &d), neg);
        } else {
            CHECK_STATUS(msv_nav_init(&nav, &d), MSV_OK);
            nav = before;
        }
        CHECK(memcmp(&nav, &before, sizeof nav) == 0); /* nothing written on error */
    }
    d = c;
    d.gate_reset = 0u;
    CHECK_STATUS(msv_nav_init(&nav, &d), MSV_E_PARAM);
    d = c;
    d.invalid_std = d.degraded_std;
    CHECK_STATUS(msv_nav_init(&nav, &d), MSV_E_PARAM);
    d = c;
    d.fix_std[1] = R(1e30); /* its square overflows in float; fine in double */
    CHECK_STATUS(msv_nav_init(&nav, &d), sizeof(msv_real) == sizeof(float) ? MSV_E_PARAM : MSV_OK);
    nav = before;
    CHECK(memcmp(&nav, &before, sizeof nav) == 0);
    /* not initialised */
    {
        msv_nav z;
        msv_nav_meas m;
        msv_nav_out o;
        memset(&z, 0, sizeof z);
        memset(&m, 0, sizeof m);
        CHECK_STATUS(msv_nav_step(&z, &m, &o), MSV_E_NOT_INIT);
        CHECK(o.mode == MSV_NAV_MODE_INVALID);
        CHECK_STATUS(msv_nav_reset(&z), MSV_E_NOT_INIT);
        CHECK_STATUS(msv_nav_reset(NULL), MSV_E_NULL);
        CHECK_STATUS(msv_nav_init(&z, &c), MSV_OK);
        CHECK_STATUS(msv_nav_step(&z, NULL, &o), MSV_E_NULL);
        CHECK_STATUS(msv_nav_step(&z, &m, NULL), MSV_E_NULL);
        CHECK_STATUS(msv_nav_step(NULL, &m, &o), MSV_E_NULL);
        CHECK_STATUS(msv_nav_step(&z, &m, &o), MSV_OK);
        CHECK(o.mode == MSV_NAV_MODE_INVALID);
        CHECK((o.health & MSV_NAV_H_NO_INIT) != 0u);
        CHECK((o.health & MSV_NAV_H_AHRS_STALE) != 0u);
        CHECK(o.pos_std[0] == R(MSV_NAV_STD_NONE));
    }
}

/* a navigator tuned for the noise-free tests */
static void nav_cfg(msv_nav_config *c)
{
    msv_nav_config_default(c);
    c->dt = R(DT);
    c->depth_bias_std = R(0.5);
}

/* Noise-free data, constant NED velocity and a turning, rolling, pitching vehicle: the
 * estimate is the truth to rounding. The rounding: the DVL body velocity is the truth
 * rounded (eps |v|), rotated back with the filter's R (a few eps |v|): a velocity error
 * of about 8 eps |v|, which changes slowly with the attitude (it does not average out).
 * The position integrates it: the fixes (std 0.8 m against a position std of a few cm)
 * pull it back only slowly, so the bound takes no credit for them: 8 eps |v| over the run's
 * N dt seconds, plus 64 eps |p| for the position's own rounding; 64 eps |v| m/s for the
 * velocity. (Measured: 171 eps in double, in units of |p| + |v|; velocity 2.5 eps.) */
static void test_noise_free(void)
{
    truth t = {{12.0, -7.0, 30.0}, {0.6, -0.35, 0.12}, {0.05, -0.08, 0.3}, {0.01, -0.004, 0.05}};
    msv_nav_config c;
    msv_nav nav;
    msv_nav_meas m;
    msv_nav_out o;
    unsigned long k;
    unsigned i;
    double worst_p = 0.0, worst_v = 0.0;
    const double vmax = 0.7;
    nav_cfg(&c);
    CHECK_STATUS(msv_nav_init(&nav, &c), MSV_OK);
    for (k = 0; k < 2000u; ++k) {
        double p[3], att[3], R[3][3];
        truth_meas(&t, k, 20u, &m);
        CHECK_STATUS(msv_nav_step(&nav, &m, &o), MSV_OK);
        truth_at(&t, (double)k * DT, p, att);
        rot_d(att, R);
        for (i = 0; i < 3; ++i) {
            const double vb = R[0][i] * t.v[0] + R[1][i] * t.v[1] + R[2][i] * t.v[2];
            const double ep = fabs((double)o.eta[i] - p[i]) / (fabs(p[i]) + vmax);
            const double ev = fabs((double)o.nu[i] - vb) / vmax;
            worst_p = ep > worst_p ? ep : worst_p;
            worst_v = ev > worst_v ? ev : worst_v;
            CHECK(o.eta[3 + i] == m.att[i]);
            CHECK(o.nu[3 + i] == m.rates[i]);
        }
        CHECK(o.mode == MSV_NAV_MODE_OK);
        CHECK((o.health & ~(unsigned)MSV_NAV_H_FIX_STALE) == 0u || k == 0u);
        CHECK_NEAR(o.depth_bias, 0.0, 64.0 * TEST_EPS * (fabs(p[2]) + vmax));
    }
    CHECK(worst_p <= (64.0 + 8.0 * 2000.0 * DT) * TEST_EPS);
    CHECK(worst_v <= 64.0 * TEST_EPS);
    printf("noise-free: worst position error %.2f eps (|p| + |v|), velocity %.2f eps |v|\n",
           worst_p / TEST_EPS, worst_v / TEST_EPS);
    CHECK(nav.fix_fused == 100u && nav.fix_rejected == 0u && nav.dvl_rejected == 0u);
    CHECK(nav.dvl_fused == 2000u && nav.depth_fused == 2000u);
}

/* A fix delivered n samples late (age n dt, or (n + 0.3) dt: the nearest sample) gives the
 * same estimate as the same fix delivered on time, from the sample it arrives at on. The
 * replay applies the same operations in the same order to the same numbers, so the
 * estimates agree bit for bit; the check allows 4 eps of the value's scale. The DVL is
 * noisy here (a fixed pseudo-random sequence, the same for both) so that each fix moves
 * the estimate. */
static void test_delayed_fix(void)
{
    truth t = {{5.0, 3.0, 20.0}, {0.4, 0.25, -0.05}, {0.02, 0.03, 1.0}, {0.0, 0.0, 0.03}};
    const unsigned lags[] = {1u, 7u, 20u, 31u};
    unsigned li;
    for (li = 0; li < 4u; ++li) {
        const unsigned n = lags[li];
        msv_nav_config c;
        msv_nav a, b;
        msv_nav_meas m, mb, pending[64];
        msv_nav_out oa, ob;
        test_rng g = {12345u};
        unsigned long k;
        unsigned i, diff = 0u;
        double worst = 0.0;
        nav_cfg(&c);
        c.gate = R(100); /* noisy DVL: keep every decision the same in both */
        CHECK_STATUS(msv_nav_init(&a, &c), MSV_OK);
        CHECK_STATUS(msv_nav_init(&b, &c), MSV_OK);
        for (k = 0; k < 400u; ++k) {
            truth_meas(&t, k, 0u, &m);
            for (i = 0; i < 3; ++i) {
                m.dvl[i] = R((double)m.dvl[i] + test_uniform(&g, -0.03, 0.03));
            }
            m.depth = R((double)m.depth + test_uniform(&g, -0.1, 0.1));
            if (k == 0u || k % 40u == 3u) {
                double p[3], att[3];
                truth_at(&t, (double)k * DT, p, att);
                m.fix_valid = 7;
                m.fix_range = R(300);
                for (i = 0; i < 3; ++i) {
                    m.fix[i] = R(p[i] + (k == 0u ? 2.0 : 0.0)); /* a first fix 2 m off */
                }
            }
            mb = m;
            /* b: the fixes n samples late (the first one on time: both start there) */
            if (k != 0u) {
                mb.fix_valid = 0;
                if (m.fix_valid) {
                    pending[(k + n) % 64u] = m;
                    pending[(k + n) % 64u].fix_age = R(0);
                }
                if (k >= 3u + n && (k - n) % 40u == 3u) {
                    const msv_nav_meas *q = &pending[k % 64u];
                    mb.fix_valid = q->fix_valid;
                    memcpy(mb.fix, q->fix, sizeof(mb.fix));
                    mb.fix_range = q->fix_range;
                    mb.fix_age = R(((double)n + (li & 1u ? 0.3 : 0.0)) * DT);
                }
            }
            CHECK_STATUS(msv_nav_step(&a, &m, &oa), MSV_OK);
            CHECK_STATUS(msv_nav_step(&b, &mb, &ob), MSV_OK);
            /* compare once b has every fix a has */
            if (k >= 3u + n && ((k - 3u) % 40u) >= n) {
                for (i = 0; i < 3; ++i) {
                    const double e1 = fabs((double)oa.eta[i] - (double)ob.eta[i]) /
                                      (fabs((double)oa.eta[i]) + 1.0);
                    const double e2 = fabs((double)oa.pos_std[i] - (double)ob.pos_std[i]) /
                                      (double)oa.pos_std[i];
                    const double e3 = fabs((double)oa.nu[i] - (double)ob.nu[i]);
                    worst = e1 > worst ? e1 : worst;
                    worst = e2 > worst ? e2 : worst;
                    worst = e3 > worst ? e3 : worst;
                    if (oa.eta[i] != ob.eta[i]) {
                        ++diff;
                    }
                }
            }
        }
        CHECK(worst <= 4.0 * TEST_EPS);
        CHECK(a.fix_fused == b.fix_fused && b.fix_too_old == 0u && b.replays > 0u);
        printf("delayed fix, %u samples late: worst difference %.2f eps, %u values not bit "
               "for bit\n", n, worst / TEST_EPS, diff);
    }
}

/* the sample's prior covariance: positive definite (Sylvester) */
static int spd_ok(const msv_real *P)
{
    const double xpp = P[0], xpv = P[1], xvv = P[2], ypp = P[3], ypv = P[4], yvv = P[5];
    const double a = P[6], b = P[7], cc = P[8], d = P[9], e = P[10], f = P[11];
    /* z: [[a b d], [b cc e], [d e f]] */
    const double m2 = a * cc - b * b;
    const double m3 = a * (cc * f - e * e) - b * (b * f - e * d) + d * (b * e - cc * d);
    return xpp > 0 && xvv > 0 && xpp * xvv - xpv * xpv > 0 && ypp > 0 && yvv > 0 &&
           ypp * yvv - ypv * ypv > 0 && a > 0 && m2 > 0 && m3 >= 0 && f >= 0;
}

/* Long runs with random valid/invalid/NaN/frozen/delayed patterns: state finite, covariance
 * positive definite at every step. */
static void test_random_runs(void)
{
    const double junk[] = {NAN, INFINITY, -INFINITY, 1e300, -1.0};
    unsigned run;
    for (run = 0; run < 4u; ++run) {
        truth t = {{0.0, 0.0, 50.0}, {0.3, -0.2, 0.05}, {0.0, 0.0, 0.0}, {0.0, 0.0, 0.02}};
        msv_nav_config c;
        msv_nav nav;
        msv_nav_meas m, last;
        msv_nav_out o;
        test_rng g = {777u + run};
        unsigned long k, bad = 0u;
        unsigned i;
        nav_cfg(&c);
        if (run & 1u) {
            c.depth_bias_std = R(0);
        }
        if (run >= 2u) {
            c.accel_psd = R(1e-6); /* a stiff filter: the hardest case for the rounding */
            c.dvl_std = R(0.002);
        }
        CHECK_STATUS(msv_nav_init(&nav, &c), MSV_OK);
        memset(&last, 0, sizeof last);
        for (k = 0; k < 30000u; ++k) {
            const double u = test_uniform(&g, 0.0, 1.0);
            truth_meas(&t, k, 0u, &m);
            for (i = 0; i < 3; ++i) {
                m.dvl[i] = R((double)m.dvl[i] + test_uniform(&g, -0.01, 0.01));
            }
            m.dvl_valid = (unsigned char)(test_uniform(&g, 0, 1) < 0.3);
            m.depth_valid = (unsigned char)(test_uniform(&g, 0, 1) < 0.5);
            m.ahrs_valid = (unsigned char)(test_uniform(&g, 0, 1) < 0.95);
            m.dvl_age = R(test_uniform(&g, 0.0, 0.3));
            m.depth_age = R(test_uniform(&g, 0.0, 0.1));
            if (test_uniform(&g, 0, 1) < 0.05) {
                double p[3], att[3];
                truth_at(&t, (double)k * DT, p, att);
                m.fix_valid = (unsigned char)(1u + (unsigned)test_uniform(&g, 0, 7));
                for (i = 0; i < 3; ++i) {
                    m.fix[i] = R(p[i] + test_uniform(&g, -1.0, 1.0) +
                                 (test_uniform(&g, 0, 1) < 0.1 ? 20.0 : 0.0));
                }
                m.fix_range = R(test_uniform(&g, 0.0, 2000.0));
                m.fix_age = R(test_uniform(&g, 0.0, 2.0));
            }
            m.accel_valid = (unsigned char)(test_uniform(&g, 0, 1) < 0.5);
            m.accel[0] = R(test_uniform(&g, -0.01, 0.01));
            if (u < 0.02) {
                m = last; /* a frozen driver: everything repeated */
            } else if (u < 0.04) {
                /* a bad value somewhere */
                const double j = junk[(unsigned)test_uniform(&g, 0, 5)];
                switch ((unsigned)test_uniform(&g, 0, 8)) {
                case 0: m.fix[1] = R(j); m.fix_valid = 3; break;
                case 1: m.dvl[2] = R(j); m.dvl_valid = 1; break;
                case 2: m.depth = R(j); m.depth_valid = 1; break;
                case 3: m.att[0] = R(j); m.ahrs_valid = 1; break;
                case 4: m.fix_age = R(j); m.fix_valid = 7; break;
                case 5: m.dvl_age = R(j); m.dvl_valid = 1; break;
                case 6: m.accel[1] = R(j); m.accel_valid = 1; break;
                default: m.fix_range = R(j); m.fix_valid = 4; break;
                }
                ++bad;
            }
            last = m;
            CHECK_STATUS(msv_nav_step(&nav, &m, &o), MSV_OK);
            if (nav.init_mask == 7u) {
                unsigned s;
                int okk = spd_ok(nav.P);
                for (s = 0; s < MSV_NAV_HISTORY && okk; ++s) {
                    if (nav.k > 1000u) {
                        okk = spd_ok(nav.hist[s].P);
                    }
                }
                if (!okk) {
                    CHECK(okk);
                    break;
                }
            }
            {
                double sum = 0.0;
                for (i = 0; i < 6; ++i) {
                    sum += (double)o.eta[i] + (double)o.nu[i];
                }
                for (i = 0; i < 7; ++i) {
                    sum += (double)nav.x[i];
                }
                for (i = 0; i < 12; ++i) {
                    sum += (double)nav.P[i];
                }
                if (!isfinite(sum)) {
                    CHECK(isfinite(sum));
                    break;
                }
            }
        }
        CHECK(nav.init_mask == 7u);
        CHECK(nav.fix_rejected > 0u && nav.fix_stale > 0u && nav.fix_too_old > 0u);
        CHECK(nav.dvl_stale > 0u && nav.replays > 0u && bad > 0u);
        printf("random run %u: %lu fixes fused, %lu rejected (%lu forced accepts), %lu too "
               "old, %lu frozen; %lu replays of %.1f samples on average\n", run,
               nav.fix_fused, nav.fix_rejected, nav.fix_forced, nav.fix_too_old,
               nav.fix_stale, nav.replays, (double)nav.replay_samples / (double)nav.replays);
    }
}

/* steady state with fixes at 1 Hz (noise-free): a 10 m outlier is rejected, counted, and
 * changes nothing; a true 10 m jump is rejected gate_reset times, then forced in */
static void test_gating(void)
{
    truth t = {{0.0, 0.0, 10.0}, {0.2, 0.1, 0.02}, {0.01, 0.02, 0.5}, {0.001, -0.002, 0.01}};
    msv_nav_config c;
    msv_nav nav, twin;
    msv_nav_meas m;
    msv_nav_out o, ot;
    unsigned long k;
    unsigned rejected_bits = 0u, forced_at = 0u;
    nav_cfg(&c);
    c.fix_range_std = R(0);
    CHECK_STATUS(msv_nav_init(&nav, &c), MSV_OK);
    for (k = 0; k < 400u; ++k) {
        truth_meas(&t, k, 20u, &m);
        CHECK_STATUS(msv_nav_step(&nav, &m, &o), MSV_OK);
    }
    twin = nav;
    truth_meas(&t, k, 0u, &m);
    CHECK_STATUS(msv_nav_step(&twin, &m, &ot), MSV_OK);
    truth_meas(&t, k, 1u, &m);
    m.fix[0] = R((double)m.fix[0] + 10.0);
    CHECK_STATUS(msv_nav_step(&nav, &m, &o), MSV_OK);
    CHECK((o.health & MSV_NAV_H_FIX_REJECTED) != 0u);
    CHECK(nav.fix_rejected == 1u && nav.fix_run == 1u);
    CHECK(memcmp(nav.x, twin.x, sizeof nav.x) == 0 && memcmp(nav.P, twin.P, sizeof nav.P) == 0);
    /* the vehicle really jumps 10 m east (e.g. a wrong start): gate_reset rejections, then a
     * forced accept with the position covariance reset to the fix's */
    t.p0[1] += 10.0;
    for (++k; k < 1000u; ++k) {
        truth_meas(&t, k, 20u, &m);
        m.dvl_valid = 0; /* nothing but the fixes informs the position */
        CHECK_STATUS(msv_nav_step(&nav, &m, &o), MSV_OK);
        if (o.health & MSV_NAV_H_FIX_REJECTED) {
            ++rejected_bits;
        }
        if ((o.health & MSV_NAV_H_FIX_RESET) && forced_at == 0u) {
            double p[3], att[3];
            truth_at(&t, (double)k * DT, p, att);
            forced_at = (unsigned)k;
            CHECK_NEAR(o.eta[1], p[1], 1e-3);
            CHECK_NEAR(o.pos_std[1], 0.5, 1e-6); /* the fix's std, fix_range_std = 0 */
            CHECK_NEAR(o.pos_std[0], 0.5, 1e-6);
        }
    }
    CHECK(forced_at != 0u);
    CHECK(nav.fix_forced == 1u);
    CHECK(rejected_bits == c.gate_reset - 1u); /* the outlier above was the first */
    CHECK(nav.fix_rejected == c.gate_reset);
    CHECK_NEAR(o.eta[1], (double)t.p0[1] + t.v[1] * (double)(k - 1u) * DT, 1e-3);
    /* the DVL: a velocity 0.5 m/s off in surge is rejected gate_reset times, then forced in
     * with the velocity covariance reset to the DVL's */
    {
        unsigned n, dvl_rej = 0u, reset_at = 0u;
        const unsigned long rej0 = nav.dvl_rejected;
        for (n = 0; n < 20u; ++n, ++k) {
            truth_meas(&t, k, 0u, &m);
            m.dvl[0] = R((double)m.dvl[0] + 0.5);
            CHECK_STATUS(msv_nav_step(&nav, &m, &o), MSV_OK);
            if (o.health & MSV_NAV_H_DVL_REJECTED) {
                ++dvl_rej;
            }
            if ((o.health & MSV_NAV_H_DVL_RESET) && reset_at == 0u) {
                const double s = 0.01 + 0.005 * sqrt((double)m.dvl[0] * (double)m.dvl[0] +
                                                     (double)m.dvl[1] * (double)m.dvl[1] +
                                                     (double)m.dvl[2] * (double)m.dvl[2]);
                reset_at = n + 1u;
                CHECK_NEAR(o.vel_std[1], s, 1e-5 * s + 4.0 * TEST_EPS);
            }
        }
        CHECK(dvl_rej == c.gate_reset && reset_at == c.gate_reset + 1u);
        CHECK(nav.dvl_forced == 1u && nav.dvl_rejected == rej0 + c.gate_reset);
    }
}

/* a sample-and-hold driver: the repeats are stale, counted, not fused */
static void test_frozen(void)
{
    truth t = {{0.0, 0.0, 10.0}, {0.2, 0.1, 0.02}, {0.01, 0.02, 0.5}, {0.001, -0.002, 0.01}};
    msv_nav_config c;
    msv_nav nav;
    msv_nav_meas m, held;
    msv_nav_out o;
    unsigned long k, fused;
    nav_cfg(&c);
    CHECK_STATUS(msv_nav_init(&nav, &c), MSV_OK);
    for (k = 0; k < 100u; ++k) {
        truth_meas(&t, k, 20u, &m);
        CHECK_STATUS(msv_nav_step(&nav, &m, &o), MSV_OK);
    }
    truth_meas(&t, k, 1u, &held);
    CHECK_STATUS(msv_nav_step(&nav, &held, &o), MSV_OK);
    fused = nav.fix_fused;
    CHECK(!(o.health & (MSV_NAV_H_FIX_FROZEN | MSV_NAV_H_DVL_FROZEN)));
    for (++k; k < 300u; ++k) {
        truth_meas(&t, k, 0u, &m);
        m.fix_valid = held.fix_valid;
        memcpy(m.fix, held.fix, sizeof m.fix);
        m.fix_range = held.fix_range;
        memcpy(m.dvl, held.dvl, sizeof m.dvl); /* the DVL frozen too */
        CHECK_STATUS(msv_nav_step(&nav, &m, &o), MSV_OK);
        CHECK((o.health & MSV_NAV_H_FIX_FROZEN) && (o.health & MSV_NAV_H_DVL_FROZEN));
    }
    CHECK(nav.fix_fused == fused && nav.fix_stale == 199u && nav.dvl_stale == 199u);
    CHECK((o.health & MSV_NAV_H_FIX_STALE) && (o.health & MSV_NAV_H_DVL_STALE));
    /* a frozen AHRS goes stale after ahrs_timeout: INVALID */
    for (; k < 320u; ++k) {
        truth_meas(&t, 300u, 0u, &m);
        CHECK_STATUS(msv_nav_step(&nav, &m, &o), MSV_OK);
    }
    CHECK((o.health & MSV_NAV_H_AHRS_STALE) && (o.health & MSV_NAV_H_AHRS_FROZEN));
    CHECK(o.mode == MSV_NAV_MODE_INVALID);
}

/* ages: n = floor(age / dt + 1/2) <= MSV_NAV_HISTORY - 1, else too old, dropped, counted */
static void test_too_old(void)
{
    truth t = {{0.0, 0.0, 10.0}, {0.2, 0.1, 0.02}, {0.01, 0.02, 0.5}, {0.001, -0.002, 0.01}};
    msv_nav_config c;
    msv_nav nav;
    msv_nav_meas m;
    msv_nav_out o;
    unsigned long k;
    nav_cfg(&c);
    CHECK_STATUS(msv_nav_init(&nav, &c), MSV_OK);
    /* before the history holds the sample: too old */
    truth_meas(&t, 0u, 0u, &m);
    m.fix_valid = 7;
    m.fix_age = R(DT);
    CHECK_STATUS(msv_nav_step(&nav, &m, &o), MSV_OK);
    CHECK(nav.fix_too_old == 1u && (o.health & MSV_NAV_H_TOO_OLD));
    for (k = 1; k < 100u; ++k) {
        truth_meas(&t, k, 20u, &m);
        CHECK_STATUS(msv_nav_step(&nav, &m, &o), MSV_OK);
    }
    truth_meas(&t, k - 31u, 1u, &m);
    {
        msv_nav_meas now;
        truth_meas(&t, k, 0u, &now);
        now.fix_valid = 7;
        memcpy(now.fix, m.fix, sizeof m.fix);
        now.fix_range = m.fix_range;
        now.fix_age = R(31.49 * DT); /* sample 31 back: fused */
        CHECK_STATUS(msv_nav_step(&nav, &now, &o), MSV_OK);
        CHECK(nav.fix_too_old == 1u && !(o.health & MSV_NAV_H_TOO_OLD));
        CHECK(nav.replay_samples >= 31u);
        ++k;
        truth_meas(&t, k, 0u, &now);
        now.fix_valid = 7;
        now.fix[0] = R(1);
        now.fix_age = R(31.51 * DT); /* 32 back: too old */
        CHECK_STATUS(msv_nav_step(&nav, &now, &o), MSV_OK);
        CHECK(nav.fix_too_old == 2u && (o.health & MSV_NAV_H_TOO_OLD));
        ++k;
        truth_meas(&t, k, 0u, &now);
        now.dvl_age = R(2.0);
        now.depth_age = R(5.0);
        CHECK_STATUS(msv_nav_step(&nav, &now, &o), MSV_OK);
        CHECK(nav.dvl_too_old == 1u && nav.depth_too_old == 1u);
    }
}

/* non-finite, out-of-range values and bad ages: counted, never in the state; the state is
 * bit for bit that of a twin that got no such measurement */
static void test_bad_inputs(void)
{
    truth t = {{1.0, 2.0, 10.0}, {0.2, 0.1, 0.02}, {0.01, 0.02, 0.5}, {0.001, -0.002, 0.01}};
    const double junk[] = {NAN, INFINITY, -INFINITY, 1e30, -1e-3};
    msv_nav_config c;
    msv_nav nav, twin;
    msv_nav_meas m, mt;
    msv_nav_out o, ot;
    unsigned long k;
    unsigned i, f;
    nav_cfg(&c);
    CHECK_STATUS(msv_nav_init(&nav, &c), MSV_OK);
    for (k = 0; k < 60u; ++k) {
        truth_meas(&t, k, 20u, &m);
        CHECK_STATUS(msv_nav_step(&nav, &m, &o), MSV_OK);
    }
    for (i = 0; i < 5u; ++i) {
        for (f = 0; f < 10u; ++f) {
            twin = nav;
            truth_meas(&t, k, 1u, &m);
            mt = m;
            switch (f) {
            case 0: m.fix[0] = R(junk[i]); mt.fix_valid = 0; break;
            case 1: m.fix_age = R(junk[i]); mt.fix_valid = 0; break;
            case 2: m.fix_range = R(junk[i]); mt.fix_valid = 0; break;
            case 3: m.dvl[1] = R(junk[i] * 1e4); mt.dvl_valid = 0; break;
            case 4: m.dvl_age = R(junk[i]); mt.dvl_valid = 0; break;
            case 5: m.depth = R(junk[i] * 1e8); mt.depth_valid = 0; break;
            case 6: m.depth_age = R(junk[i]); mt.depth_valid = 0; break;
            case 7: m.rates[2] = R(junk[i] * 1e4); mt.ahrs_valid = 0; break;
            case 8: m.ahrs_age = R(junk[i]); mt.ahrs_valid = 0; break;
            default: m.accel[2] = R(junk[i] * 1e4); m.accel_valid = 1; mt.accel_valid = 0; break;
            }
            if (i == 4u && (f == 0u || f == 3u || f == 5u || f == 7u || f == 9u)) {
                continue; /* -1e-3 (scaled) is a fine value, not a bad one */
            }
            CHECK_STATUS(msv_nav_step(&nav, &m, &o), MSV_OK);
            CHECK_STATUS(msv_nav_step(&twin, &mt, &ot), MSV_OK);
            CHECK(o.health & MSV_NAV_H_INPUT);
            CHECK(memcmp(nav.x, twin.x, sizeof nav.x) == 0);
            CHECK(memcmp(nav.P, twin.P, sizeof nav.P) == 0);
            CHECK(memcmp(o.eta, ot.eta, sizeof o.eta) == 0);
            CHECK(msv_nav_reset(&twin) == MSV_OK);
            ++k;
        }
    }
    CHECK(nav.fix_rejected == 14u && nav.dvl_rejected == 9u && nav.depth_rejected == 9u);
    CHECK(nav.ahrs_rejected == 9u && nav.accel_rejected == 4u);
    /* reset: no position, counters 0 */
    CHECK_STATUS(msv_nav_reset(&nav), MSV_OK);
    CHECK(nav.fix_rejected == 0u && nav.init_mask == 0u && nav.k == 0u);
    truth_meas(&t, 0u, 0u, &m);
    CHECK_STATUS(msv_nav_step(&nav, &m, &o), MSV_OK);
    CHECK((o.health & MSV_NAV_H_NO_INIT) && o.mode == MSV_NAV_MODE_INVALID);
    /* a corrupted object is refused, unchanged */
    truth_meas(&t, 1u, 1u, &m);
    CHECK_STATUS(msv_nav_step(&nav, &m, &o), MSV_OK);
    twin = nav;
    nav.P[0] = R(NAN);
    CHECK_STATUS(msv_nav_step(&nav, &m, &o), MSV_E_NONFINITE);
    CHECK(o.mode == MSV_NAV_MODE_INVALID);
    nav.P[0] = R(-1);
    CHECK_STATUS(msv_nav_step(&nav, &m, &o), MSV_E_NOT_SPD);
    nav.P[0] = twin.P[0];
    CHECK(memcmp(&nav, &twin, sizeof nav) == 0);
}

/* Dead reckoning: no DVL, no fix, no depth: the covariance grows as the continuous model's,
 * P(t) = F(t) P0 F(t)' + Q(t), Q(t) = q [t^3/3 t^2/2; t^2/2 t] (the discretisation is exact,
 * so n steps compose to one of n dt); the mean moves at the estimated velocity plus the
 * acceleration input. Tolerance: 16 n eps of the value (n additions). */
static void test_dead_reckoning(void)
{
    truth t = {{1.0, 2.0, 10.0}, {0.2, 0.1, 0.02}, {0.01, 0.02, 0.5}, {0.001, -0.002, 0.01}};
    msv_nav_config c;
    msv_nav nav;
    msv_nav_meas m;
    msv_nav_out o;
    double P0[3], x0[2];
    const double q = 2e-3, acc = 0.01;
    unsigned long k, n;
    nav_cfg(&c);
    c.accel_psd = R(q);
    CHECK_STATUS(msv_nav_init(&nav, &c), MSV_OK);
    for (k = 0; k < 100u; ++k) {
        truth_meas(&t, k, 20u, &m);
        CHECK_STATUS(msv_nav_step(&nav, &m, &o), MSV_OK);
    }
    P0[0] = nav.P[0];
    P0[1] = nav.P[1];
    P0[2] = nav.P[2];
    x0[0] = nav.x[0];
    x0[1] = nav.x[1];
    for (n = 1; n <= 4000u; ++n, ++k) {
        const double tt = (double)n * DT;
        const double pp = P0[0] + 2.0 * tt * P0[1] + tt * tt * P0[2] + q * tt * tt * tt / 3.0;
        const double pv = P0[1] + tt * P0[2] + q * tt * tt / 2.0;
        const double vv = P0[2] + q * tt;
        const double prev = (double)nav.P[0];
        memset(&m, 0, sizeof m);
        m.ahrs_valid = 1;
        m.att[2] = R(0.5 + 1e-3 * (double)n); /* a fresh AHRS sample */
        m.accel_valid = 1;
        m.accel[0] = R(acc);
        CHECK_STATUS(msv_nav_step(&nav, &m, &o), MSV_OK);
        CHECK(nav.P[0] > prev);
        if (n % 500u == 0u) {
            const double tol = 16.0 * (double)n * TEST_EPS;
            CHECK_NEAR(nav.P[0], pp, tol * pp);
            CHECK_NEAR(nav.P[1], pv, tol * pv);
            CHECK_NEAR(nav.P[2], vv, tol * vv);
            CHECK_NEAR(nav.x[0], x0[0] + tt * x0[1] + acc * tt * tt / 2.0,
                       tol * (fabs(x0[0]) + tt * fabs(x0[1]) + acc * tt * tt));
            CHECK_NEAR(nav.x[1], x0[1] + acc * tt, tol * (fabs(x0[1]) + acc * tt));
        }
    }
}

/* OK -> DEGRADED -> INVALID as the DVL and the fixes are lost, back to OK with them; each
 * transition exactly where sigma_h = sqrt(P_xx + P_yy) crosses the thresholds */
static void test_modes(void)
{
    truth t = {{1.0, 2.0, 10.0}, {0.2, 0.1, 0.02}, {0.01, 0.02, 0.5}, {0.001, -0.002, 0.01}};
    msv_nav_config c;
    msv_nav nav;
    msv_nav_meas m;
    msv_nav_out o;
    unsigned long k;
    unsigned seen = 0u, prev = 0u, order_ok = 1u, back_ok = 0u;
    nav_cfg(&c);
    c.accel_psd = R(1e-2);
    CHECK_STATUS(msv_nav_init(&nav, &c), MSV_OK);
    for (k = 0; k < 6000u; ++k) {
        const int lost = k >= 200u && k < 4000u;
        double sh, svh;
        truth_meas(&t, k, 20u, &m);
        if (lost) {
            m.dvl_valid = 0;
            m.fix_valid = 0;
        }
        CHECK_STATUS(msv_nav_step(&nav, &m, &o), MSV_OK);
        sh = sqrt((double)nav.P[0] + (double)nav.P[3]);
        svh = sqrt((double)nav.P[2] + (double)nav.P[5]);
        if (k > 0u) {
            const unsigned want = sh > (double)c.invalid_std ? 2u
                                  : (sh > (double)c.degraded_std ||
                                     svh > (double)c.degraded_vel_std)
                                      ? 1u
                                      : 0u;
            /* sqrt of the sum in double vs msv_real: the same side unless within rounding */
            if (fabs(sh - (double)c.degraded_std) > 1e-5 && fabs(sh - (double)c.invalid_std) > 1e-5 &&
                fabs(svh - (double)c.degraded_vel_std) > 1e-7) {
                CHECK(o.mode == want);
            }
        }
        seen |= 1u << o.mode;
        if (lost && o.mode < prev) {
            order_ok = 0u;
        }
        if (lost) {
            CHECK((o.health & MSV_NAV_H_DVL_STALE) || k < 200u + 41u);
            CHECK((o.health & MSV_NAV_H_FIX_STALE) || k < 200u + 101u);
        }
        if (k == 5999u) {
            back_ok = o.mode == MSV_NAV_MODE_OK && !(o.health & (MSV_NAV_H_DVL_STALE |
                                                                 MSV_NAV_H_FIX_STALE));
        }
        prev = o.mode;
    }
    CHECK(seen == 7u && order_ok && back_ok);
}

/* the depth sensor's bias, from the fixes' z: depth = z + b */
static void test_depth_bias(void)
{
    truth t = {{1.0, 2.0, 100.0}, {0.2, 0.1, 0.05}, {0.01, 0.02, 0.5}, {0.001, -0.002, 0.01}};
    msv_nav_config c;
    msv_nav nav;
    msv_nav_meas m;
    msv_nav_out o;
    unsigned long k;
    nav_cfg(&c);
    c.depth_bias_std = R(2);
    CHECK_STATUS(msv_nav_init(&nav, &c), MSV_OK);
    for (k = 0; k < 4000u; ++k) {
        truth_meas(&t, k, 20u, &m);
        m.depth = R((double)m.depth + 0.7);
        CHECK_STATUS(msv_nav_step(&nav, &m, &o), MSV_OK);
    }
    CHECK_NEAR(o.depth_bias, 0.7, 0.05);
    CHECK_NEAR(o.eta[2], 100.0 + 0.05 * (double)(k - 1u) * DT, 0.05);
}

/* the less common paths: a velocity prior older than dvl_timeout, z started by a fix, a
 * depth before z started, a rejected fix that started an axis, an initialisation passed
 * by a later replay, +0 / -0, a corrupted axis mask, a config whose squares overflow */
static void test_rare_paths(void)
{
    truth t = {{1.0, 2.0, 10.0}, {0.2, 0.1, 0.02}, {0.01, 0.02, 0.5}, {0.001, -0.002, 0.01}};
    msv_nav_config c;
    msv_nav nav;
    msv_nav_meas m;
    msv_nav_out o;
    unsigned long k;
    nav_cfg(&c);
    c.dvl_timeout = R(0.5);
    c.init_pos_std = R(3);
    CHECK_STATUS(msv_nav_init(&nav, &c), MSV_OK);
    /* a DVL at sample 0 only; the first fix (x, y only) at sample 20: its DVL is 1 s old,
     * beyond dvl_timeout, so the velocity starts at 0 */
    for (k = 0; k < 21u; ++k) {
        truth_meas(&t, k, 0u, &m);
        m.depth_valid = 0;
        m.dvl_valid = (unsigned char)(k == 0u);
        if (k == 20u) {
            truth_meas(&t, k, 1u, &m);
            m.depth_valid = 0;
            m.dvl_valid = 0;
            m.fix_valid = 3;
        }
        CHECK_STATUS(msv_nav_step(&nav, &m, &o), MSV_OK);
    }
    CHECK(nav.init_mask == 3u && nav.x[1] == R(0) && nav.x[3] == R(0));
    CHECK_NEAR(o.pos_std[0], 3.0, 1e-5); /* init_pos_std */
    /* a fix giving z starts z (no depth yet); a depth from before that is too old for z;
     * the fix's x is a 20 m outlier: the fix is rejected, yet z started */
    truth_meas(&t, k, 1u, &m);
    m.depth_valid = 0;
    m.fix[0] = R((double)m.fix[0] + 20.0);
    CHECK_STATUS(msv_nav_step(&nav, &m, &o), MSV_OK);
    ++k;
    CHECK(nav.init_mask == 7u && nav.init_k[2] == k - 1u);
    CHECK(nav.fix_rejected == 1u && nav.fix_fused == 2u && (o.health & MSV_NAV_H_FIX_REJECTED));
    CHECK_NEAR(o.pos_std[2], 3.0, 1e-5);
    truth_meas(&t, k, 0u, &m);
    m.depth_age = R(6.0 * DT);
    CHECK_STATUS(msv_nav_step(&nav, &m, &o), MSV_OK);
    ++k;
    CHECK(nav.depth_too_old == 1u && (o.health & MSV_NAV_H_TOO_OLD));
    /* +0 and -0: equal numbers, not the same bits: not a repeat */
    truth_meas(&t, k, 0u, &m);
    m.dvl[0] = R(0.0);
    CHECK_STATUS(msv_nav_step(&nav, &m, &o), MSV_OK);
    ++k;
    m.dvl[0] = R(-0.0);
    m.att[2] = R((double)m.att[2] + 1e-3);
    CHECK_STATUS(msv_nav_step(&nav, &m, &o), MSV_OK);
    ++k;
    CHECK(!(o.health & MSV_NAV_H_DVL_FROZEN));
    /* a replay that passes an initialisation: x and y start 5 samples late at sample j,
     * then a depth from before j arrives; the result is the one with that depth on time */
    {
        msv_nav a, b;
        msv_nav_meas ma, mb;
        unsigned long i;
        unsigned pass = 1u;
        nav_cfg(&c);
        CHECK_STATUS(msv_nav_init(&a, &c), MSV_OK);
        b = a;
        for (i = 0; i < 40u; ++i) {
            truth_meas(&t, i, 0u, &ma);
            mb = ma;
            ma.depth_valid = mb.depth_valid = (unsigned char)(i < 2u || i > 12u);
            if (i == 8u) { /* the depth of sample 4: late for a (on time for b, below) */
                msv_nav_meas d4;
                truth_meas(&t, 4u, 0u, &d4);
                ma.depth = d4.depth;
                ma.depth_valid = 1;
                ma.depth_age = R(4.0 * DT);
            }
            if (i == 4u) {
                mb.depth_valid = 1;
            }
            if (i == 6u) { /* the fix of sample 5, one sample late, to both */
                msv_nav_meas f;
                truth_meas(&t, 5u, 1u, &f);
                ma.fix_valid = mb.fix_valid = 3;
                memcpy(ma.fix, f.fix, sizeof f.fix);
                memcpy(mb.fix, f.fix, sizeof f.fix);
                ma.fix_range = mb.fix_range = f.fix_range;
                ma.fix_age = mb.fix_age = R(DT);
            }
            CHECK_STATUS(msv_nav_step(&a, &ma, &o), MSV_OK);
            CHECK_STATUS(msv_nav_step(&b, &mb, &o), MSV_OK);
            if (i >= 8u &&
                (memcmp(a.x, b.x, sizeof a.x) != 0 || memcmp(a.P, b.P, sizeof a.P) != 0)) {
                pass = 0u;
            }
        }
        CHECK(pass && a.replays > 0u && a.init_k[0] == 5u);
    }
    /* a corrupted axis mask; a configuration whose squares overflow msv_real */
    nav.init_mask = 9u;
    CHECK_STATUS(msv_nav_step(&nav, &m, &o), MSV_E_PARAM);
    nav_cfg(&c);
    c.fix_std[2] = R(sizeof(msv_real) == sizeof(float) ? 1e30 : 1e200);
    CHECK_STATUS(msv_nav_init(&nav, &c), MSV_E_PARAM);
}

int main(void)
{
    printf("sizeof(msv_nav) = %u bytes, msv_nav_slot %u\n", (unsigned)sizeof(msv_nav),
           (unsigned)sizeof(msv_nav_slot));
    test_config();
    test_noise_free();
    test_noise_free_late();
    test_delayed_fix();
    test_random_runs();
    test_gating();
    test_frozen();
    test_too_old();
    test_bad_inputs();
    test_dead_reckoning();
    test_modes();
    test_depth_bias();
    test_rare_paths();
    return check_report("test_nav");
}
