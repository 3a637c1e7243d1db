/* msv_nav_step's instructions per sample on the M4F (see CMakeLists.txt): a 20 Hz loop with
 * the AHRS and the depth at every sample, the DVL at 5 Hz (0.1 s late), a USBL fix at 1 Hz
 * arriving 1.0 s late (replay of 20 samples) and, in a second run, 1.55 s late (31). */
#include <math.h>
#include <stdint.h>
#include <string.h>

#include "msvctl/msvctl.h"
#include "semihost.h"

#define SYST_CSR (*(volatile uint32_t *)0xE000E010u)
#define SYST_RVR (*(volatile uint32_t *)0xE000E014u)
#define SYST_CVR (*(volatile uint32_t *)0xE000E018u)
#define SYST_MASK 0x00FFFFFFu
#define N 2000u

static msv_nav nav;
static uint32_t ticks[N];
static unsigned char had_fix[N];

/* the truth: NED velocity (0.47 + 0.009 cos 3t, 0.15 + 0.01 cos 5t, 0.05), a slowly turning
 * and rocking attitude; measurements of it with a few centimetres to decimetres of
 * deterministic "noise" */
static void pos_at(double t, double p[3])
{
    p[0] = 0.47 * t + 0.003 * sin(3.0 * t);
    p[1] = 0.15 * t + 0.002 * sin(5.0 * t);
    p[2] = 100.0 + 0.05 * t;
}

static void meas_at(unsigned k, unsigned lag, msv_nav_meas *m)
{
    const double t = 0.05 * k, tv = 0.05 * (double)(k - lag);
    const double phi = 0.01 * sin(t), th = 0.02 * cos(t), psi = 0.3 + 0.02 * t;
    const double vn[3] = {0.47 + 0.009 * cos(3.0 * t), 0.15 + 0.01 * cos(5.0 * t), 0.05};
    const double sph = sin(phi), cph = cos(phi), sth = sin(th), cth = cos(th);
    const double sps = sin(psi), cps = cos(psi);
    const double R[3][3] = {{cps * cth, -sps * cph + cps * sth * sph, sps * sph + cps * cph * sth},
                            {sps * cth, cps * cph + sph * sth * sps, -cps * sph + sth * sps * cph},
                            {-sth, cth * sph, cth * cph}};
    double p[3];
    unsigned i;
    memset(m, 0, sizeof(*m));
    m->ahrs_valid = 1;
    m->att[0] = (float)phi;
    m->att[1] = (float)th;
    m->att[2] = (float)psi;
    m->rates[2] = 0.02f;
    m->depth_valid = 1;
    pos_at(t, p);
    m->depth = (float)(p[2] + 0.01 * sin(7.0 * t));
    if (k % 4u == 0u) {
        m->dvl_valid = 1;
        for (i = 0; i < 3; ++i) {
            m->dvl[i] = (float)(R[0][i] * vn[0] + R[1][i] * vn[1] + R[2][i] * vn[2] +
                                0.003 * sin(11.0 * t + i));
        }
        m->dvl_age = 0.1f;
    }
    if (k >= lag && (k - lag) % 20u == 0u) {
        pos_at(tv, p);
        m->fix_valid = 7;
        for (i = 0; i < 3; ++i) {
            m->fix[i] = (float)(p[i] + 0.3 * sin(17.0 * tv + 2.0 * i));
        }
        m->fix_range = 200.0f;
        m->fix_age = (float)(0.05 * lag);
    }
}

/* appends the decimal digits of v */
static char *put_u(char *p, unsigned long v)
{
    char d[24];
    unsigned n = 0;
    do {
        d[n++] = (char)('0' + (int)(v % 10ul));
        v /= 10ul;
    } while (v != 0ul);
    while (n > 0) {
        *p++ = d[--n];
    }
    return p;
}

static char *put_s(char *p, const char *s)
{
    while (*s) {
        *p++ = *s++;
    }
    return p;
}

static void run(unsigned lag)
{
    msv_nav_config c;
    msv_nav_meas m;
    msv_nav_out o;
    uint32_t sorted[N], worst = 0u, worst_fix = 0u;
    unsigned k, i, j;
    char line[160];
    msv_nav_config_default(&c);
    msv_nav_init(&nav, &c);
    for (k = 0; k < N; ++k) {
        uint32_t t0, t1;
        meas_at(k, lag, &m);
        t0 = SYST_CVR;
        (void)msv_nav_step(&nav, &m, &o);
        t1 = SYST_CVR;
        ticks[k] = (t0 - t1) & SYST_MASK;
        had_fix[k] = m.fix_valid != 0;
    }
    {
        uint32_t fx[N], dv[N];
        unsigned nf = 0, nd = 0;
        char line2[200], *p = line2;
        for (k = 100u; k < N; ++k) {
            if (had_fix[k]) fx[nf++] = ticks[k];
            else if (k % 4u == 0u) dv[nd++] = ticks[k];
        }
        for (i = 1; i < nf; ++i) { uint32_t v = fx[i]; for (j = i; j > 0 && fx[j-1] > v; --j) fx[j] = fx[j-1]; fx[j] = v; }
        for (i = 1; i < nd; ++i) { uint32_t v = dv[i]; for (j = i; j > 0 && dv[j-1] > v; --j) dv[j] = dv[j-1]; dv[j] = v; }
        p = put_s(p, "  fix steps: min ");
        p = put_u(p, (unsigned long)fx[0] * 40ul);
        p = put_s(p, " median ");
        p = put_u(p, (unsigned long)fx[nf / 2u] * 40ul);
        p = put_s(p, "; DVL steps (no fix): median ");
        p = put_u(p, (unsigned long)dv[nd / 2u] * 40ul);
        p = put_s(p, "\n");
        *p = 0;
        sh_write0(line2);
    }
    for (k = 100u; k < N; ++k) {
        sorted[k - 100u] = ticks[k];
        if (ticks[k] > worst) worst = ticks[k];
        if (had_fix[k] && ticks[k] > worst_fix) worst_fix = ticks[k];
    }
    for (i = 1; i < N - 100u; ++i) { /* insertion sort */
        uint32_t v = sorted[i];
        for (j = i; j > 0 && sorted[j - 1] > v; --j) sorted[j] = sorted[j - 1];
        sorted[j] = v;
    }
    {
        char *p = line;
        p = put_s(p, "lag ");
        p = put_u(p, lag);
        p = put_s(p, ": median ");
        p = put_u(p, (unsigned long)sorted[(N - 100u) / 2u] * 40ul);
        p = put_s(p, ", worst ");
        p = put_u(p, (unsigned long)worst * 40ul);
        p = put_s(p, ", worst with a fix ");
        p = put_u(p, (unsigned long)worst_fix * 40ul);
        p = put_s(p, " instructions; mode ");
        p = put_u(p, o.mode);
        p = put_s(p, " fused ");
        p = put_u(p, nav.fix_fused);
        p = put_s(p, " rejected ");
        p = put_u(p, nav.fix_rejected);
        p = put_s(p, " replays ");
        p = put_u(p, nav.replays);
        p = put_s(p, " sizeof ");
        p = put_u(p, (unsigned long)sizeof(msv_nav));
        p = put_s(p, "\n");
        *p = 0;
    }
    sh_write0(line);
}

int main(void)
{
    SYST_CSR = 0u;
    SYST_RVR = SYST_MASK;
    SYST_CVR = 0u;
    SYST_CSR = 5u;
    run(0u);
    run(1u);
    run(10u);
    run(20u);
    run(31u);
    sh_exit(0u);
}
