/* msvctl -- onboard navigator: per-axis linear Kalman filter with replay (see nav.h and
 * docs/navigation.md, which gives every equation this file implements). */
#include <string.h>

#include "msvctl/nav.h"
#include "msv_internal.h"

#define NAV_MAGIC 0x4e415631u /* "NAV1" */
#define NAV_H MSV_NAV_HISTORY

/* slot record flags (msv_nav_slot.flags) */
#define SL_FIX(a) (1u << (a))         /* fix record on axis a (0 x, 1 y, 2 z) */
#define SL_FRST(a) (1u << (3u + (a))) /* ... and it is a forced accept (position reset) */
#define SL_DEPTH 0x40u                /* depth record */
#define SL_DVL 0x80u                  /* DVL record (three NED components) */
#define SL_DRST 0x100u                /* ... and it is a forced accept (velocity reset) */
#define SL_AHRS 0x200u                /* the AHRS was not stale at this sample */
#define SL_ACC 0x400u                 /* a nonzero acceleration input (else acc is 0) */
#define SL_INIT(a) (0x800u << (a))    /* axis a was initialised here: its prior is set */
#define SL_REC (SL_FIX(0u) | SL_FIX(1u) | SL_FIX(2u) | SL_DEPTH | SL_DVL)

/* msv_nav.have / msv_nav.seen bits */
#define HV_FIX 1u
#define HV_DVL 2u
#define HV_DEPTH 4u
#define HV_AHRS 8u

/* packed covariance offsets: x and y: pp pv vv at 3a; z: pp pv vv pb vb bb at 6 */
#define ZPP 6
#define ZPV 7
#define ZVV 8
#define ZPB 9
#define ZVB 10
#define ZBB 11

/* the replay keeps the filter's 19 numbers in registers: its helpers are inlined into it,
 * and it is a function of its own (GCC and clang; elsewhere plain functions, same results) */
#if defined(__GNUC__)
#define NAV_INLINE __inline__ __attribute__((always_inline))
#define NAV_NOINLINE __attribute__((noinline))
#else
#define NAV_INLINE
#define NAV_NOINLINE
#endif

static msv_real sq(msv_real a)
{
    return a * a;
}

/* |x| <= bound, false for NaN and infinities */
static int in_range(const msv_real *x, unsigned n, msv_real bound)
{
    unsigned i;
    for (i = 0; i < n; ++i) {
        if (!(MSV_FABS(x[i]) <= bound)) {
            return 0;
        }
    }
    return 1;
}

/* a[0..n) and b[0..n) bit for bit; the float compare first (almost always unequal) */
static int same_bits(const msv_real *a, const msv_real *b, unsigned n)
{
    unsigned i;
    for (i = 0; i < n; ++i) {
        if (a[i] != b[i]) {
            return 0;
        }
    }
    {
        /* equal as numbers: compare the bytes (+0 and -0, the one pair of finite values
         * equal as numbers but not bit for bit; no memcmp, the library's outside symbols
         * are libm, memcpy and memset) */
        const unsigned char *x = (const unsigned char *)a, *y = (const unsigned char *)b;
        const size_t nb = (size_t)n * sizeof(msv_real);
        size_t i2;
        for (i2 = 0; i2 < nb; ++i2) {
            if (x[i2] != y[i2]) {
                return 0;
            }
        }
    }
    return 1;
}

static int age_ok(msv_real age)
{
    return age >= MSV_R(0) && age <= MSV_R(MSV_NAV_MAX_AGE);
}

msv_status msv_nav_config_default(msv_nav_config *cfg)
{
    unsigned i;
    if (cfg == NULL) {
        return MSV_E_NULL;
    }
    (void)memset(cfg, 0, sizeof(*cfg));
    cfg->dt = MSV_R(0.05);
    cfg->accel_psd = MSV_R(1e-3);      /* velocity walk 0.03 m/s per sqrt(s) */
    cfg->bias_walk_psd = MSV_R(1e-6);  /* 1 mm/sqrt(s): 6 cm over an hour */
    for (i = 0; i < 3u; ++i) {
        cfg->fix_std[i] = MSV_R(0.5);
    }
    cfg->fix_range_std = MSV_R(0.003); /* 0.3 % of slant range */
    cfg->dvl_std = MSV_R(0.01);
    cfg->dvl_speed_std = MSV_R(0.005);
    cfg->depth_std = MSV_R(0.1);
    cfg->depth_bias_std = MSV_R(1);
    cfg->init_pos_std = MSV_R(0);      /* the first fix's own std */
    cfg->init_vel_std = MSV_R(0.5);
    cfg->gate = MSV_R(3.5);
    cfg->gate_reset = 5u;
    cfg->fix_timeout = MSV_R(5);
    cfg->dvl_timeout = MSV_R(2);
    cfg->depth_timeout = MSV_R(1);
    cfg->ahrs_timeout = MSV_R(0.5);
    cfg->degraded_std = MSV_R(5);
    cfg->invalid_std = MSV_R(25);
    cfg->degraded_vel_std = MSV_R(0.05);
    return MSV_OK;
}

static msv_status check_config(const msv_nav_config *c)
{
    const msv_real all[] = {c->dt, c->accel_psd, c->bias_walk_psd, c->fix_std[0],
                            c->fix_std[1], c->fix_std[2], c->fix_range_std, c->dvl_std,
                            c->dvl_speed_std, c->depth_std, c->depth_bias_std,
                            c->init_pos_std, c->init_vel_std, c->gate, c->fix_timeout,
                            c->dvl_timeout, c->depth_timeout, c->ahrs_timeout,
                            c->degraded_std, c->invalid_std, c->degraded_vel_std};
    unsigned i;
    if (!msv_all_finite(all, (unsigned)(sizeof(all) / sizeof(all[0])))) {
        return MSV_E_NONFINITE;
    }
    if (!(c->dt >= MSV_R(MSV_NAV_DT_MIN)) || !(c->dt <= MSV_R(MSV_NAV_DT_MAX))) {
        return MSV_E_DT;
    }
    for (i = 0; i < 3u; ++i) {
        if (!(c->fix_std[i] > MSV_R(0))) {
            return MSV_E_PARAM;
        }
    }
    if (!(c->accel_psd > MSV_R(0)) || c->bias_walk_psd < MSV_R(0) ||
        c->fix_range_std < MSV_R(0) || !(c->dvl_std > MSV_R(0)) ||
        c->dvl_speed_std < MSV_R(0) || !(c->depth_std > MSV_R(0)) ||
        c->depth_bias_std < MSV_R(0) || c->init_pos_std < MSV_R(0) ||
        !(c->init_vel_std > MSV_R(0)) || !(c->gate > MSV_R(0)) || c->gate_reset < 1u ||
        !(c->fix_timeout > MSV_R(0)) || !(c->dvl_timeout > MSV_R(0)) ||
        !(c->depth_timeout > MSV_R(0)) || !(c->ahrs_timeout > MSV_R(0)) ||
        !(c->degraded_std > MSV_R(0)) || !(c->invalid_std > c->degraded_std) ||
        !(c->degraded_vel_std > MSV_R(0))) {
        return MSV_E_PARAM;
    }
    /* the squares and the discretisation must stay finite (float: stds below ~1e19) */
    {
        const msv_real dt = c->dt;
        const msv_real der[] = {c->accel_psd * dt * dt * dt, sq(c->gate),
                                sq(c->depth_bias_std), sq(c->init_vel_std),
                                sq(c->init_pos_std), sq(c->depth_std),
                                sq(c->fix_std[0] + c->fix_range_std * MSV_R(MSV_NAV_MAX_POS)),
                                sq(c->fix_std[1] + c->fix_range_std * MSV_R(MSV_NAV_MAX_POS)),
                                sq(c->fix_std[2] + c->fix_range_std * MSV_R(MSV_NAV_MAX_POS)),
                                sq(c->dvl_std + c->dvl_speed_std * MSV_R(2.0 * MSV_NAV_MAX_VEL)),
                                c->bias_walk_psd * dt, MSV_R(1) / dt};
        if (!msv_all_finite(der, (unsigned)(sizeof(der) / sizeof(der[0])))) {
            return MSV_E_PARAM;
        }
    }
    return MSV_OK;
}

msv_status msv_nav_init(msv_nav *nav, const msv_nav_config *cfg)
{
    msv_status st;
    msv_real dt;
    if (nav == NULL || cfg == NULL) {
        return MSV_E_NULL;
    }
    st = check_config(cfg);
    if (st != MSV_OK) {
        return st;
    }
    (void)memset(nav, 0, sizeof(*nav));
    nav->cfg = *cfg;
    dt = cfg->dt;
    nav->q_pp = cfg->accel_psd * dt * dt * dt / MSV_R(3);
    nav->q_pv = cfg->accel_psd * dt * dt / MSV_R(2);
    nav->q_vv = cfg->accel_psd * dt;
    /* no bias state (depth_bias_std = 0): the bias stays 0 with zero variance */
    nav->q_bb = cfg->depth_bias_std > MSV_R(0) ? cfg->bias_walk_psd * dt : MSV_R(0);
    nav->dt2h = dt * dt / MSV_R(2);
    nav->inv_dt = MSV_R(1) / dt;
    nav->gate2 = cfg->gate * cfg->gate;
    nav->bias_var = cfg->depth_bias_std * cfg->depth_bias_std;
    nav->magic = NAV_MAGIC;
    return msv_nav_reset(nav);
}

msv_status msv_nav_reset(msv_nav *nav)
{
    msv_nav_config cfg;
    msv_real c[8];
    unsigned magic;
    if (nav == NULL) {
        return MSV_E_NULL;
    }
    if (nav->magic != NAV_MAGIC) {
        return MSV_E_NOT_INIT;
    }
    cfg = nav->cfg;
    c[0] = nav->q_pp;
    c[1] = nav->q_pv;
    c[2] = nav->q_vv;
    c[3] = nav->q_bb;
    c[4] = nav->dt2h;
    c[5] = nav->inv_dt;
    c[6] = nav->gate2;
    c[7] = nav->bias_var;
    magic = nav->magic;
    (void)memset(nav, 0, sizeof(*nav));
    nav->cfg = cfg;
    nav->q_pp = c[0];
    nav->q_pv = c[1];
    nav->q_vv = c[2];
    nav->q_bb = c[3];
    nav->dt2h = c[4];
    nav->inv_dt = c[5];
    nav->gate2 = c[6];
    nav->bias_var = c[7];
    nav->Rb[0] = nav->Rb[4] = nav->Rb[8] = MSV_R(1);
    nav->sc[1] = nav->sc[3] = nav->sc[5] = MSV_R(1);
    nav->magic = magic;
    return MSV_OK;
}

/* ---- the per-axis filters ------------------------------------------------------------
 * x/y axis: s = [p v], P = [pp pv vv]; z axis: s = [p v b], P = [pp pv vv pb vb bb].
 * The whole filter state is s[7] = [px vx py vy pz vz bz] and P[12] (nav.h); the functions
 * are static inline on local arrays so that the replay keeps the state in registers. */

/* x' = F x + G a, P' = F P F' + Q on the three axes at once (an axis not running yet is
 * predicted too: its values are finite and replaced when it starts) */
static NAV_INLINE void predict_axis(msv_real *sa, msv_real *Pa, msv_real dt, msv_real qpp,
                                    msv_real qpv, msv_real qvv)
{
    const msv_real pv = Pa[1], vv = Pa[2];
    sa[0] = sa[0] + dt * sa[1];
    Pa[0] = Pa[0] + dt * (pv + pv + dt * vv) + qpp;
    Pa[1] = pv + dt * vv + qpv;
    Pa[2] = vv + qvv;
}

/* the constants of the prediction, copied out of the object: the replay's stores into the
 * history could alias the object's own numbers, so the compiler would reload them */
typedef struct nav_q {
    msv_real dt, qpp, qpv, qvv, qbb, dt2h;
} nav_q;

static NAV_INLINE nav_q nav_consts(const msv_nav *nav)
{
    nav_q c;
    c.dt = nav->cfg.dt;
    c.qpp = nav->q_pp;
    c.qpv = nav->q_pv;
    c.qvv = nav->q_vv;
    c.qbb = nav->q_bb;
    c.dt2h = nav->dt2h;
    return c;
}

static NAV_INLINE void predict_all(const nav_q *c, msv_real *s, msv_real *P,
                                   const msv_nav_slot *sl)
{
    const msv_real dt = c->dt, qpp = c->qpp, qpv = c->qpv, qvv = c->qvv;
    predict_axis(s, P, dt, qpp, qpv, qvv);
    predict_axis(s + 2, P + 3, dt, qpp, qpv, qvv);
    predict_axis(s + 4, P + 6, dt, qpp, qpv, qvv);
    P[ZPB] = P[ZPB] + dt * P[ZVB];
    P[ZBB] = P[ZBB] + c->qbb;
    if ((sl->flags & SL_ACC) != 0u) {
        const msv_real h = c->dt2h;
        s[0] = s[0] + h * sl->acc[0];
        s[1] = s[1] + dt * sl->acc[0];
        s[2] = s[2] + h * sl->acc[1];
        s[3] = s[3] + dt * sl->acc[1];
        s[4] = s[4] + h * sl->acc[2];
        s[5] = s[5] + dt * sl->acc[2];
    }
}

/* measurement of state m (0 position, 1 velocity) with variance r: the measured row and
 * column are scaled by r / S (exact, and positive for any S > r > 0), the other entries
 * lose Ph_i Ph_j / S */
static NAV_INLINE void update_xy(msv_real *s, msv_real *P, unsigned m, msv_real z, msv_real r)
{
    if (m == 0u) {
        const msv_real pp = P[0], pv = P[1];
        const msv_real w = MSV_R(1) / (pp + r);
        const msv_real nu = (z - s[0]) * w;
        const msv_real f = r * w;
        s[0] = s[0] + pp * nu;
        s[1] = s[1] + pv * nu;
        P[2] = P[2] - pv * pv * w;
        P[1] = pv * f;
        P[0] = pp * f;
    } else {
        const msv_real pv = P[1], vv = P[2];
        const msv_real w = MSV_R(1) / (vv + r);
        const msv_real nu = (z - s[1]) * w;
        const msv_real f = r * w;
        s[0] = s[0] + pv * nu;
        s[1] = s[1] + vv * nu;
        P[0] = P[0] - pv * pv * w;
        P[1] = pv * f;
        P[2] = vv * f;
    }
}

/* z axis: m = 0 position, 1 velocity, 2 depth sensor (position + bias) */
static NAV_INLINE void update_z(msv_real *s, msv_real *P, unsigned m, msv_real z, msv_real r)
{
    const msv_real pp = P[0], pv = P[1], vv = P[2], pb = P[3], vb = P[4], bb = P[5];
    msv_real w, nu, h0, h1, h2;
    if (m == 0u) {
        w = MSV_R(1) / (pp + r);
        {
            const msv_real f = r * w;
            nu = (z - s[0]) * w;
            s[0] = s[0] + pp * nu;
            s[1] = s[1] + pv * nu;
            s[2] = s[2] + pb * nu;
            P[2] = vv - pv * pv * w;
            P[4] = vb - pv * pb * w;
            P[5] = bb - pb * pb * w;
            P[0] = pp * f;
            P[1] = pv * f;
            P[3] = pb * f;
        }
        return;
    }
    if (m == 1u) {
        w = MSV_R(1) / (vv + r);
        {
            const msv_real f = r * w;
            nu = (z - s[1]) * w;
            s[0] = s[0] + pv * nu;
            s[1] = s[1] + vv * nu;
            s[2] = s[2] + vb * nu;
            P[0] = pp - pv * pv * w;
            P[3] = pb - pv * vb * w;
            P[5] = bb - vb * vb * w;
            P[1] = pv * f;
            P[2] = vv * f;
            P[4] = vb * f;
        }
        return;
    }
    h0 = pp + pb;
    h1 = pv + vb;
    h2 = pb + bb;
    w = MSV_R(1) / (h0 + h2 + r);
    nu = (z - (s[0] + s[2])) * w;
    s[0] = s[0] + h0 * nu;
    s[1] = s[1] + h1 * nu;
    s[2] = s[2] + h2 * nu;
    P[0] = pp - h0 * h0 * w;
    P[1] = pv - h0 * h1 * w;
    P[2] = vv - h1 * h1 * w;
    P[3] = pb - h0 * h2 * w;
    P[4] = vb - h1 * h2 * w;
    P[5] = bb - h2 * h2 * w;
}

/* the records of one slot, in the fixed order per axis: position reset or fix, depth,
 * velocity reset or DVL. Axes not running at this sample take them too (harmless: they
 * are replaced when they start, and nothing reads them before). */
static NAV_INLINE void apply_fix_xy(const msv_nav_slot *sl, unsigned a, msv_real *s,
                                    msv_real *P)
{
    if ((sl->flags & SL_FRST(a)) != 0u) {
        s[0] = sl->fix[a];
        P[0] = sl->fix_var[a];
        P[1] = MSV_R(0);
    } else {
        update_xy(s, P, 0u, sl->fix[a], sl->fix_var[a]);
    }
}

static NAV_INLINE void apply_slot(const msv_nav_slot *sl, msv_real *s, msv_real *P)
{
    const unsigned f = sl->flags;
    if ((f & SL_FIX(0u)) != 0u) {
        apply_fix_xy(sl, 0u, s, P);
    }
    if ((f & SL_FIX(1u)) != 0u) {
        apply_fix_xy(sl, 1u, s + 2, P + 3);
    }
    if ((f & SL_FIX(2u)) != 0u) {
        if ((f & SL_FRST(2u)) != 0u) {
            s[4] = sl->fix[2];
            P[ZPP] = sl->fix_var[2];
            P[ZPV] = P[ZPB] = MSV_R(0);
        } else {
            update_z(s + 4, P + 6, 0u, sl->fix[2], sl->fix_var[2]);
        }
    }
    if ((f & SL_DEPTH) != 0u) {
        update_z(s + 4, P + 6, 2u, sl->depth, sl->depth_var);
    }
    if ((f & SL_DVL) != 0u) {
        if ((f & SL_DRST) != 0u) {
            const msv_real r = sl->dvl_var;
            s[1] = sl->dvl[0];
            s[3] = sl->dvl[1];
            s[5] = sl->dvl[2];
            P[2] = P[5] = P[ZVV] = r;
            P[1] = P[4] = P[ZPV] = P[ZVB] = MSV_R(0);
        } else {
            update_xy(s, P, 1u, sl->dvl[0], sl->dvl_var);
            update_xy(s + 2, P + 3, 1u, sl->dvl[1], sl->dvl_var);
            update_z(s + 4, P + 6, 1u, sl->dvl[2], sl->dvl_var);
        }
    }
}

/* state / covariance offsets of axis a in x[7] and P[12] */
static const unsigned xoff[3] = {0u, 2u, 4u};
static const unsigned poff[3] = {0u, 3u, 6u};

static NAV_INLINE void load7_12(msv_real *s, msv_real *P, const msv_real *xs,
                                const msv_real *Ps)
{
    s[0] = xs[0], s[1] = xs[1], s[2] = xs[2], s[3] = xs[3], s[4] = xs[4], s[5] = xs[5];
    s[6] = xs[6];
    P[0] = Ps[0], P[1] = Ps[1], P[2] = Ps[2], P[3] = Ps[3], P[4] = Ps[4], P[5] = Ps[5];
    P[6] = Ps[6], P[7] = Ps[7], P[8] = Ps[8], P[9] = Ps[9], P[10] = Ps[10], P[11] = Ps[11];
}

/* The filter from sample j0 (its stored prior) to the current sample k: at each sample the
 * stored records are applied; between samples the prediction with the stored input, whose
 * result replaces the stored prior (at an axis's initialisation sample the stored prior of
 * that axis is taken instead). The posterior at k becomes the estimate. */
static NAV_NOINLINE void replay(msv_nav *nav, unsigned long j0)
{
    const unsigned long k = nav->k;
    const nav_q cq = nav_consts(nav);
    msv_real s[7], P[12];
    unsigned long i = j0;
    const msv_nav_slot *sl = &nav->hist[j0 % NAV_H];
    load7_12(s, P, sl->x, sl->P);
    for (;;) {
        msv_nav_slot *si;
        unsigned f;
        if ((sl->flags & SL_REC) != 0u) {
            apply_slot(sl, s, P);
        }
        if (i == k) {
            break;
        }
        ++i;
        si = &nav->hist[i % NAV_H];
        predict_all(&cq, s, P, si);
        f = si->flags;
        if ((f & (SL_INIT(0u) | SL_INIT(1u) | SL_INIT(2u))) != 0u) {
            if ((f & SL_INIT(0u)) != 0u) {
                s[0] = si->x[0], s[1] = si->x[1];
                P[0] = si->P[0], P[1] = si->P[1], P[2] = si->P[2];
            }
            if ((f & SL_INIT(1u)) != 0u) {
                s[2] = si->x[2], s[3] = si->x[3];
                P[3] = si->P[3], P[4] = si->P[4], P[5] = si->P[5];
            }
            if ((f & SL_INIT(2u)) != 0u) {
                s[4] = si->x[4], s[5] = si->x[5], s[6] = si->x[6];
                P[6] = si->P[6], P[7] = si->P[7], P[8] = si->P[8];
                P[9] = si->P[9], P[10] = si->P[10], P[11] = si->P[11];
            }
        }
        load7_12(si->x, si->P, s, P);
        sl = si;
    }
    load7_12(nav->x, nav->P, s, P);
    if (j0 < k) {
        ++nav->replays;
        nav->replay_samples += k - j0;
    }
}

/* R = Rz(psi) Ry(theta) Rx(phi), row-major (body to NED) */
static void rot(const msv_real sc[6], msv_real R[9])
{
    const msv_real sph = sc[0], cph = sc[1], sth = sc[2], cth = sc[3], sps = sc[4], cps = sc[5];
    R[0] = cps * cth;
    R[1] = -sps * cph + cps * sth * sph;
    R[2] = sps * sph + cps * cph * sth;
    R[3] = sps * cth;
    R[4] = cps * cph + sph * sth * sps;
    R[5] = -cps * sph + sth * sps * cph;
    R[6] = -sth;
    R[7] = cth * sph;
    R[8] = cth * cph;
}

/* sample offset n = floor(age / dt + 1/2) of a measurement, or -1 when it falls outside
 * the history (n > MSV_NAV_HISTORY - 1, or before the first sample) */
static long sample_back(const msv_nav *nav, msv_real age)
{
    const msv_real x = age * nav->inv_dt + MSV_R(0.5);
    unsigned long n;
    if (!(x < MSV_R(NAV_H))) {
        return -1;
    }
    n = (unsigned long)x;
    if (n > nav->k) {
        return -1;
    }
    return (long)n;
}

/* combines a record (z1, r1) with a new measurement (z2, r2) of the same quantity: the one
 * measurement equivalent to the two in sequence (information form) */
static void combine(msv_real *z1, msv_real *r1, msv_real z2, msv_real r2)
{
    const msv_real w = MSV_R(1) / (*r1 + r2);
    *z1 = (*z1 * r2 + z2 * *r1) * w;
    *r1 = *r1 * r2 * w;
}

/* the prior of axis a at slot sl, its initialisation at sample j */
static void init_axis(msv_nav *nav, unsigned a, unsigned long j, msv_real p, msv_real ppp,
                      msv_real ppb, msv_real pbb)
{
    msv_nav_slot *sl = &nav->hist[j % NAV_H];
    msv_real v = MSV_R(0);
    unsigned long i;
    /* velocity prior: the newest DVL record at or before j within dvl_timeout */
    for (i = j + 1u; i-- > 0u && nav->k - i < NAV_H;) {
        const msv_nav_slot *si = &nav->hist[i % NAV_H];
        const unsigned long age = j - i; /* samples before j */
        if ((msv_real)age * nav->cfg.dt > nav->cfg.dvl_timeout) {
            break;
        }
        if ((si->flags & SL_DVL) != 0u) {
            v = si->dvl[a];
            break;
        }
    }
    if (a < 2u) {
        sl->x[2u * a] = p;
        sl->x[2u * a + 1u] = v;
        sl->P[3u * a] = ppp;
        sl->P[3u * a + 1u] = MSV_R(0);
        sl->P[3u * a + 2u] = nav->cfg.init_vel_std * nav->cfg.init_vel_std;
    } else {
        sl->x[4] = p;
        sl->x[5] = v;
        sl->x[6] = MSV_R(0);
        sl->P[ZPP] = ppp;
        sl->P[ZPV] = MSV_R(0);
        sl->P[ZVV] = nav->cfg.init_vel_std * nav->cfg.init_vel_std;
        sl->P[ZPB] = ppb;
        sl->P[ZVB] = MSV_R(0);
        sl->P[ZBB] = pbb;
    }
    sl->flags |= SL_INIT(a);
    nav->init_k[a] = j;
    nav->init_mask |= 1u << a;
}

/* work of one step shared by the sensor functions */
typedef struct step_ctx {
    unsigned long jmin;   /* earliest sample with a new record (or initialisation) */
    unsigned fresh;       /* axes initialised in this step (not gated this step) */
    unsigned health;
} step_ctx;

static void touch(step_ctx *c, unsigned long j)
{
    if (j < c->jmin) {
        c->jmin = j;
    }
}

static void fused_since(msv_real *since, unsigned *have, unsigned bit, msv_real age)
{
    if (!(*have & bit) || age < *since) {
        *since = age;
    }
    *have |= bit;
}

/* axis a can take a record at sample j: initialised at or before j */
static int axis_at(const msv_nav *nav, unsigned a, unsigned long j)
{
    return (nav->init_mask & (1u << a)) && nav->init_k[a] <= j;
}

static void do_dvl(msv_nav *nav, const msv_nav_meas *m, step_ctx *c)
{
    const msv_nav_config *cfg = &nav->cfg;
    msv_real R[9], v[3], var, spd;
    msv_nav_slot *sl;
    unsigned long j;
    unsigned a, gated = 0u, pass = 1u, forced;
    long n;
    if (!m->dvl_valid) {
        return;
    }
    if (!in_range(m->dvl, 3u, MSV_R(MSV_NAV_MAX_VEL)) || !age_ok(m->dvl_age)) {
        ++nav->dvl_rejected;
        c->health |= MSV_NAV_H_INPUT | MSV_NAV_H_DVL_REJECTED;
        return;
    }
    if ((nav->seen & HV_DVL) && same_bits(m->dvl, nav->last_dvl, 3u)) {
        ++nav->dvl_stale;
        c->health |= MSV_NAV_H_DVL_FROZEN;
        return;
    }
    (void)memcpy(nav->last_dvl, m->dvl, sizeof(nav->last_dvl));
    nav->seen |= HV_DVL;
    n = sample_back(nav, m->dvl_age);
    if (n < 0) {
        ++nav->dvl_too_old;
        c->health |= MSV_NAV_H_TOO_OLD;
        return;
    }
    j = nav->k - (unsigned long)n;
    sl = &nav->hist[j % NAV_H];
    if (!(sl->flags & SL_AHRS)) {
        ++nav->dvl_rejected; /* no attitude to rotate it with */
        c->health |= MSV_NAV_H_DVL_REJECTED;
        return;
    }
    if (n == 0) {
        (void)memcpy(R, nav->Rb, sizeof(R));
    } else {
        rot(sl->sc, R);
    }
    for (a = 0; a < 3u; ++a) {
        v[a] = R[3u * a] * m->dvl[0] + R[3u * a + 1u] * m->dvl[1] + R[3u * a + 2u] * m->dvl[2];
    }
    spd = MSV_SQRT(m->dvl[0] * m->dvl[0] + m->dvl[1] * m->dvl[1] + m->dvl[2] * m->dvl[2]);
    var = sq(cfg->dvl_std + cfg->dvl_speed_std * spd);
    /* gate against the stored prior at j, on the axes running there (not fresh ones) */
    for (a = 0; a < 3u; ++a) {
        if (axis_at(nav, a, j) && !(c->fresh & (1u << a))) {
            const msv_real nu = v[a] - sl->x[xoff[a] + 1u];
            const msv_real S = sl->P[poff[a] + 2u] + var;
            gated = 1u;
            if (!(nu * nu <= nav->gate2 * S)) {
                pass = 0u;
            }
        }
    }
    forced = (unsigned)(gated != 0u && nav->dvl_run >= cfg->gate_reset);
    if (gated && !pass && !forced) {
        ++nav->dvl_rejected;
        ++nav->dvl_run;
        c->health |= MSV_NAV_H_DVL_REJECTED;
        return;
    }
    if (gated != 0u) {
        nav->dvl_run = 0u;
    }
    if (forced != 0u) {
        ++nav->dvl_forced;
        c->health |= MSV_NAV_H_DVL_RESET;
        sl->flags |= SL_DVL | SL_DRST;
        msv_copy(sl->dvl, v, 3u);
        sl->dvl_var = var;
    } else if ((sl->flags & SL_DVL) != 0u) {
        /* a second DVL sample at the same history sample: one equivalent record (the
         * three components share the variance, so the combined ones do too) */
        const msv_real w = MSV_R(1) / (sl->dvl_var + var);
        for (a = 0; a < 3u; ++a) {
            sl->dvl[a] = (sl->dvl[a] * var + v[a] * sl->dvl_var) * w;
        }
        sl->dvl_var = sl->dvl_var * var * w;
    } else {
        sl->flags |= SL_DVL;
        msv_copy(sl->dvl, v, 3u);
        sl->dvl_var = var;
    }
    ++nav->dvl_fused;
    fused_since(&nav->dvl_since, &nav->have, HV_DVL, m->dvl_age);
    touch(c, j);
}

static void do_depth(msv_nav *nav, const msv_nav_meas *m, step_ctx *c)
{
    const msv_real var = nav->cfg.depth_std * nav->cfg.depth_std;
    msv_nav_slot *sl;
    unsigned long j;
    long n;
    if (!m->depth_valid) {
        return;
    }
    if (!(MSV_FABS(m->depth) <= MSV_R(MSV_NAV_MAX_POS)) || !age_ok(m->depth_age)) {
        ++nav->depth_rejected;
        c->health |= MSV_NAV_H_INPUT;
        return;
    }
    if ((nav->seen & HV_DEPTH) && same_bits(&m->depth, &nav->last_depth, 1u)) {
        ++nav->depth_stale;
        c->health |= MSV_NAV_H_DEPTH_FROZEN;
        return;
    }
    nav->last_depth = m->depth;
    nav->seen |= HV_DEPTH;
    n = sample_back(nav, m->depth_age);
    if (n < 0) {
        ++nav->depth_too_old;
        c->health |= MSV_NAV_H_TOO_OLD;
        return;
    }
    j = nav->k - (unsigned long)n;
    sl = &nav->hist[j % NAV_H];
    if (!(nav->init_mask & 4u)) {
        /* z from the first depth: z = d - b with b ~ N(0, bias_var) */
        init_axis(nav, 2u, j, m->depth, var + nav->bias_var, -nav->bias_var, nav->bias_var);
        c->fresh |= 4u;
    } else if (nav->init_k[2] > j) {
        ++nav->depth_too_old; /* before the z axis started */
        c->health |= MSV_NAV_H_TOO_OLD;
        return;
    } else if ((sl->flags & SL_DEPTH) != 0u) {
        combine(&sl->depth, &sl->depth_var, m->depth, var);
    } else {
        sl->flags |= SL_DEPTH;
        sl->depth = m->depth;
        sl->depth_var = var;
    }
    ++nav->depth_fused;
    fused_since(&nav->depth_since, &nav->have, HV_DEPTH, m->depth_age);
    touch(c, j);
}

static void do_fix(msv_nav *nav, const msv_nav_meas *m, step_ctx *c)
{
    const msv_nav_config *cfg = &nav->cfg;
    const unsigned given = (unsigned)m->fix_valid & 7u;
    msv_real var[3];
    msv_nav_slot *sl;
    unsigned long j;
    unsigned a, use = 0u, gate_mask = 0u, pass = 1u, forced;
    long n;
    if (given == 0u) {
        return;
    }
    for (a = 0; a < 3u; ++a) {
        if ((given & (1u << a)) && !(MSV_FABS(m->fix[a]) <= MSV_R(MSV_NAV_MAX_POS))) {
            pass = 0u;
        }
    }
    if (!pass || !(m->fix_range >= MSV_R(0) && m->fix_range <= MSV_R(MSV_NAV_MAX_POS)) ||
        !age_ok(m->fix_age)) {
        ++nav->fix_rejected;
        c->health |= MSV_NAV_H_INPUT;
        return;
    }
    {
        unsigned same = (unsigned)((nav->seen & HV_FIX) != 0u && given == nav->last_fix_mask);
        for (a = 0; a < 3u && same; ++a) {
            if ((given & (1u << a)) && !same_bits(&m->fix[a], &nav->last_fix[a], 1u)) {
                same = 0u;
            }
        }
        if (same != 0u) {
            ++nav->fix_stale;
            c->health |= MSV_NAV_H_FIX_FROZEN;
            return;
        }
    }
    (void)memcpy(nav->last_fix, m->fix, sizeof(nav->last_fix));
    nav->last_fix_mask = given;
    nav->seen |= HV_FIX;
    n = sample_back(nav, m->fix_age);
    if (n < 0) {
        ++nav->fix_too_old;
        c->health |= MSV_NAV_H_TOO_OLD;
        return;
    }
    j = nav->k - (unsigned long)n;
    sl = &nav->hist[j % NAV_H];
    for (a = 0; a < 3u; ++a) {
        var[a] = sq(cfg->fix_std[a] + cfg->fix_range_std * m->fix_range);
    }
    /* initialisation: x and y together from a fix giving both, z from its z */
    if (!(nav->init_mask & 3u) && (given & 3u) == 3u) {
        for (a = 0; a < 2u; ++a) {
            const msv_real p0 = cfg->init_pos_std > MSV_R(0) ? sq(cfg->init_pos_std) : var[a];
            init_axis(nav, a, j, m->fix[a], p0, MSV_R(0), MSV_R(0));
        }
        c->fresh |= 3u;
        use |= 3u;
    }
    if (!(nav->init_mask & 4u) && (given & 4u)) {
        const msv_real p0 = cfg->init_pos_std > MSV_R(0) ? sq(cfg->init_pos_std) : var[2];
        init_axis(nav, 2u, j, m->fix[2], p0, MSV_R(0), nav->bias_var);
        c->fresh |= 4u;
        use |= 4u;
    }
    /* the components left: records on the axes running at j */
    for (a = 0; a < 3u; ++a) {
        const unsigned b = 1u << a;
        if ((given & b) && !(use & b) && axis_at(nav, a, j)) {
            gate_mask |= b;
        }
    }
    pass = 1u;
    for (a = 0; a < 3u; ++a) {
        if ((gate_mask & (1u << a)) && !(c->fresh & (1u << a))) {
            const msv_real nu = m->fix[a] - sl->x[xoff[a]];
            const msv_real S = sl->P[poff[a]] + var[a];
            if (!(nu * nu <= nav->gate2 * S)) {
                pass = 0u;
            }
        }
    }
    forced = (unsigned)((gate_mask & ~c->fresh) != 0u && nav->fix_run >= cfg->gate_reset);
    if (!pass && !forced) {
        ++nav->fix_rejected;
        ++nav->fix_run;
        c->health |= MSV_NAV_H_FIX_REJECTED;
        if (use != 0u) {
            /* the initialising components were used */
            ++nav->fix_fused;
            fused_since(&nav->fix_since, &nav->have, HV_FIX, m->fix_age);
            touch(c, j);
        }
        return;
    }
    if ((gate_mask & ~c->fresh) != 0u) {
        nav->fix_run = 0u;
    }
    if (forced != 0u) {
        ++nav->fix_forced;
        c->health |= MSV_NAV_H_FIX_RESET;
    }
    for (a = 0; a < 3u; ++a) {
        const unsigned b = 1u << a;
        if (!(gate_mask & b)) {
            continue;
        }
        if (forced != 0u) {
            sl->flags |= SL_FIX(a) | SL_FRST(a); /* supersedes a record already there */
            sl->fix[a] = m->fix[a];
            sl->fix_var[a] = var[a];
        } else if ((sl->flags & SL_FIX(a)) != 0u) {
            combine(&sl->fix[a], &sl->fix_var[a], m->fix[a], var[a]);
        } else {
            sl->flags |= SL_FIX(a);
            sl->fix[a] = m->fix[a];
            sl->fix_var[a] = var[a];
        }
    }
    if ((gate_mask | use) == 0u) {
        ++nav->fix_too_old; /* every component before its axis started (or x alone) */
        c->health |= MSV_NAV_H_TOO_OLD;
        return;
    }
    ++nav->fix_fused;
    fused_since(&nav->fix_since, &nav->have, HV_FIX, m->fix_age);
    touch(c, j);
}

static void do_ahrs(msv_nav *nav, const msv_nav_meas *m, step_ctx *c)
{
    msv_real v[6];
    if (!m->ahrs_valid) {
        return;
    }
    if (!in_range(m->att, 3u, MSV_R(MSV_NAV_MAX_ANGLE)) ||
        !in_range(m->rates, 3u, MSV_R(MSV_NAV_MAX_RATE)) || !age_ok(m->ahrs_age)) {
        ++nav->ahrs_rejected;
        c->health |= MSV_NAV_H_INPUT;
        return;
    }
    v[0] = m->att[0], v[1] = m->att[1], v[2] = m->att[2];
    v[3] = m->rates[0], v[4] = m->rates[1], v[5] = m->rates[2];
    if ((nav->seen & HV_AHRS) && same_bits(v, nav->last_ahrs, 6u)) {
        ++nav->ahrs_stale;
        c->health |= MSV_NAV_H_AHRS_FROZEN;
        return;
    }
    msv_copy6(nav->last_ahrs, v);
    nav->seen |= HV_AHRS;
    msv_copy(nav->att, m->att, 3u);
    msv_copy(nav->rates, m->rates, 3u);
    nav->ahrs_age = m->ahrs_age;
    nav->have |= HV_AHRS;
    msv_sincos(nav->att[0], &nav->sc[0], &nav->sc[1]);
    msv_sincos(nav->att[1], &nav->sc[2], &nav->sc[3]);
    msv_sincos(nav->att[2], &nav->sc[4], &nav->sc[5]);
    rot(nav->sc, nav->Rb);
}

/* a corrupted object: non-finite state or a variance <= 0 on a running axis. x * 0 is 0
 * for every finite x and NaN for NaN and the infinities: one sum tells them all apart
 * without an overflow (a sum of the values themselves could overflow) */
static msv_status check_state(const msv_nav *nav)
{
    const msv_real *x = nav->x, *P = nav->P;
    const unsigned im = nav->init_mask;
    msv_real z = MSV_R(0);
    unsigned i;
    if (im > 7u) {
        return MSV_E_PARAM;
    }
    for (i = 0; i < 7u; ++i) {
        z += x[i] * MSV_R(0);
    }
    for (i = 0; i < 12u; ++i) {
        z += P[i] * MSV_R(0);
    }
    z += (nav->fix_since + nav->dvl_since + nav->depth_since + nav->ahrs_age) * MSV_R(0);
    if (z != MSV_R(0)) {
        return MSV_E_NONFINITE;
    }
    if (((im & 1u) && !(P[0] > MSV_R(0) && P[2] > MSV_R(0))) ||
        ((im & 2u) && !(P[3] > MSV_R(0) && P[5] > MSV_R(0))) ||
        ((im & 4u) && !(P[ZPP] > MSV_R(0) && P[ZVV] > MSV_R(0) && P[ZBB] >= MSV_R(0)))) {
        return MSV_E_NOT_SPD;
    }
    return MSV_OK;
}

static void safe_out(msv_nav_out *out)
{
    if (out != NULL) {
        (void)memset(out, 0, sizeof(*out));
        out->health = MSV_NAV_H_NO_INIT;
        out->mode = (unsigned)MSV_NAV_MODE_INVALID;
    }
}

msv_status msv_nav_step(msv_nav *nav, const msv_nav_meas *m, msv_nav_out *out)
{
    const msv_real dt = nav != NULL ? nav->cfg.dt : MSV_R(0);
    const msv_real none = MSV_R(MSV_NAV_STD_NONE);
    msv_nav_slot *sl;
    step_ctx c;
    unsigned long k;
    unsigned a, health, ahrs_stale;
    msv_status st;
    if (nav == NULL || m == NULL || out == NULL) {
        safe_out(out);
        return MSV_E_NULL;
    }
    if (nav->magic != NAV_MAGIC) {
        safe_out(out);
        return MSV_E_NOT_INIT;
    }
    st = check_state(nav);
    if (st != MSV_OK) {
        safe_out(out);
        return st;
    }
    k = nav->k;
    sl = &nav->hist[k % NAV_H];
    sl->flags = 0u;
    c.jmin = k;
    c.fresh = 0u;
    c.health = 0u;
    nav->fix_since += dt;
    nav->dvl_since += dt;
    nav->depth_since += dt;
    nav->ahrs_age += dt;

    /* attitude held at this sample (the step's own AHRS sample included) */
    do_ahrs(nav, m, &c);
    ahrs_stale = 0u;
    if ((nav->have & HV_AHRS) == 0u || nav->ahrs_age > nav->cfg.ahrs_timeout) {
        ahrs_stale = 1u;
    }
    msv_copy6(sl->sc, nav->sc);
    if (!ahrs_stale) {
        sl->flags |= SL_AHRS;
    }
    /* the input of the interval ending here */
    if (m->accel_valid != 0u) {
        if (in_range(m->accel, 3u, MSV_R(MSV_NAV_MAX_ACC)) != 0) {
            msv_copy(sl->acc, m->accel, 3u);
            sl->flags |= SL_ACC;
        } else {
            ++nav->accel_rejected;
            c.health |= MSV_NAV_H_INPUT;
        }
    }
    if (!(sl->flags & SL_ACC)) {
        sl->acc[0] = sl->acc[1] = sl->acc[2] = MSV_R(0);
    }
    /* the prior at k (all three axes; one not running is replaced when it starts) */
    {
        msv_real s[7], P[12];
        const nav_q cq = nav_consts(nav);
        load7_12(s, P, nav->x, nav->P);
        predict_all(&cq, s, P, sl);
        load7_12(sl->x, sl->P, s, P);
    }
    do_dvl(nav, m, &c);
    do_depth(nav, m, &c);
    do_fix(nav, m, &c);
    replay(nav, c.jmin);
    nav->k = k + 1u;

    /* the output */
    health = c.health;
    if (!(nav->have & HV_FIX) || nav->fix_since > nav->cfg.fix_timeout) {
        health |= MSV_NAV_H_FIX_STALE;
    }
    if (!(nav->have & HV_DVL) || nav->dvl_since > nav->cfg.dvl_timeout) {
        health |= MSV_NAV_H_DVL_STALE;
    }
    if (!(nav->have & HV_DEPTH) || nav->depth_since > nav->cfg.depth_timeout) {
        health |= MSV_NAV_H_DEPTH_STALE;
    }
    if (ahrs_stale != 0u) {
        health |= MSV_NAV_H_AHRS_STALE;
    }
    if (nav->init_mask != 7u) {
        health |= MSV_NAV_H_NO_INIT;
    }
    {
        msv_real vn[3];
        for (a = 0; a < 3u; ++a) {
            const unsigned run = (nav->init_mask >> a) & 1u;
            out->eta[a] = (run != 0u) ? nav->x[xoff[a]] : MSV_R(0);
            vn[a] = (run != 0u) ? nav->x[xoff[a] + 1u] : MSV_R(0);
            out->pos_std[a] = (run != 0u) ? MSV_SQRT(nav->P[poff[a]]) : none;
            out->vel_std[a] = (run != 0u) ? MSV_SQRT(nav->P[poff[a] + 2u]) : none;
            out->eta[3u + a] = nav->att[a];
            out->nu[3u + a] = nav->rates[a];
        }
        /* body velocity: R' v_NED */
        for (a = 0; a < 3u; ++a) {
            out->nu[a] = nav->Rb[a] * vn[0] + nav->Rb[3u + a] * vn[1] + nav->Rb[6u + a] * vn[2];
        }
    }
    out->depth_bias = (nav->init_mask & 4u) ? nav->x[6] : MSV_R(0);
    out->health = health;
    if ((health & (MSV_NAV_H_NO_INIT | MSV_NAV_H_AHRS_STALE)) != 0u) {
        out->mode = (unsigned)MSV_NAV_MODE_INVALID;
    } else {
        const msv_real sh = MSV_SQRT(nav->P[0] + nav->P[3]);
        const msv_real svh = MSV_SQRT(nav->P[2] + nav->P[5]);
        out->mode = sh > nav->cfg.invalid_std ? (unsigned)MSV_NAV_MODE_INVALID
                    : (sh > nav->cfg.degraded_std || svh > nav->cfg.degraded_vel_std)
                        ? (unsigned)MSV_NAV_MODE_DEGRADED
                        : (unsigned)MSV_NAV_MODE_OK;
    }
    return MSV_OK;
}
