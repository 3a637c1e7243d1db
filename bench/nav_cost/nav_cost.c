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

static void meas_at(unsigned k, unsigned lag, msv_nav_meas *m)
{
    const double t = 0.05 * k, tv = 0.05 * (double)(k - lag);
    const double psi = 0.3 + 0.02 * t, u = 0.5;
    memset(m, 0, sizeof(*m));
    m->ahrs_valid = 1;
    m->att[0] = (float)(0.01 * sin(t));
    m->att[1] = (float)(0.02 * cos(t));
    m->att[2] = (float)psi;
    m->rates[2] = 0.02f;
    m->depth_valid = 1;
    m->depth = (float)(100.0 + 0.05 * t + 0.01 * sin(7.0 * t));
    if (k % 4u == 0u) {
        m->dvl_valid = 1;
        m->dvl[0] = (float)(u + 0.003 * sin(3.0 * t));
        m->dvl[1] = (float)(0.002 * cos(5.0 * t));
        m->dvl[2] = 0.05f;
        m->dvl_age = 0.1f;
    }
    if (k >= lag && (k - lag) % 20u == 0u) {
        m->fix_valid = 7;
        m->fix[0] = (float)(u * 0.05 * (double)(k - lag) * cos(0.3) + 0.3 * sin(tv));
        m->fix[1] = (float)(u * 0.05 * (double)(k - lag) * sin(0.3) + 0.3 * cos(tv));
        m->fix[2] = (float)(100.0 + 0.05 * tv);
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
    run(20u);
    run(31u);
    sh_exit(0u);
}
