/*
 * libFuzzer harness for msvctl: controller init + a sequence of steps, fault masks,
 * report_applied calls, resets, plant steps and the model functions, all decoded from
 * the fuzzer's bytes (format: fuzz/README.md). Every property below is checked with
 * abort() so that libFuzzer records the input as a crash:
 *
 *   - a step that returns MSV_OK has finite outputs, zero thrust beyond n, thrust within
 *     [thrust_min, thrust_max] when limits are on, zero thrust on failed thrusters, and
 *     tau_achieved = B T (B recomputed with msv_thruster_matrix, relative tolerance);
 *   - a step that fails returns zero thrust and leaves the controller byte-identical;
 *   - any failing call (init, step, set_faults, report_applied, reset, plant step)
 *     leaves its object (and the plant state) unchanged, but set_faults with every
 *     thruster failed (MSV_E_NO_THRUST), which applies the mask (ctrl.h);
 *   - msv_status_str never returns NULL; every status is a known code;
 *   - calls that return MSV_OK leave no non-finite value behind (report_applied's stored
 *     wrench, plant_accel's outputs, the controller state after a step);
 *   - msv_alloc_run_warm called directly (any start, warm set and budget) returns thrust
 *     in the box, zero on failed thrusters, never worse than the clipped pseudo-inverse on
 *     the first priority level;
 *     a failing call writes zero thrust and leaves the warm set unchanged.
 *
 * Build (clang), from the repository root:
 *   clang -std=c99 -g -O1 -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all
 *     -Iinclude fuzz/fuzz_ctrl.c c_src/[a-z]*.c -lm -o fuzz_ctrl
 */
#include <float.h>
#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "msvctl/msvctl.h"

/* Largest number of operations decoded from one input, and of controller steps they may
 * ask for (bound the run time per input: a saturated allocation is the costly call). */
#define FZ_MAX_OPS 256u
#define FZ_MAX_STEPS 96u
/* Largest RK4 sub-step count the harness asks the plant for (keeps inputs fast). */
#define FZ_MAX_SUB 4u
/* Tolerance of tau_achieved = B T, in units of eps times sum_i |B_ji T_i| (n <= 8 terms,
 * each product and partial sum rounded once: 2 n eps is the bound, 4x margin). */
#define FZ_WRENCH_TOL (8.0 * (double)MSV_MAX_THRUSTERS * DBL_EPSILON)
/* machine epsilon of msv_real */
#define FZ_EPS (sizeof(msv_real) == sizeof(float) ? (double)FLT_EPSILON : DBL_EPSILON)

typedef struct fz_reader {
    const uint8_t *p;
    size_t n, pos;
} fz_reader;

/* Sign policy of a decoded value (see fuzz/README.md). */
typedef enum fz_sign { FZ_POS, FZ_NONNEG, FZ_SIGNED, FZ_NONPOS } fz_sign;

static unsigned fz_u8(fz_reader *r)
{
    return (r->pos < r->n) ? (unsigned)r->p[r->pos++] : 0u;
}

static int fz_more(const fz_reader *r)
{
    return r->pos < r->n;
}

/*
 * One real: tag byte, then either 8 raw bytes (tag < 0x20: an IEEE-754 double, little
 * endian, used as is -- NaN, Inf, huge and subnormal values come from here), or a u16
 * mantissa m giving (m / 65535) * 10^e with e = (tag >> 2) % 9 - 3, signed by policy.
 */
static double fz_real(fz_reader *r, fz_sign sign)
{
    unsigned tag = fz_u8(r);
    if (tag < 0x20u) {
        uint8_t b[8];
        uint64_t bits = 0u;
        double v;
        unsigned i;
        for (i = 0; i < 8u; ++i) {
            b[i] = (uint8_t)fz_u8(r);
        }
        for (i = 8u; i-- > 0u;) {
            bits = (bits << 8) | (uint64_t)b[i];
        }
        memcpy(&v, &bits, sizeof v);
        return v;
    } else {
        unsigned m = fz_u8(r);
        int e = (int)((tag >> 2) % 9u) - 3;
        double v;
        int flip;
        m |= fz_u8(r) << 8;
        v = (double)m / 65535.0 * pow(10.0, (double)e);
        flip = (tag & 3u) == 3u; /* a rare sign violation for signed-constrained fields */
        switch (sign) {
        case FZ_SIGNED: return (tag & 1u) ? -v : v;
        case FZ_NONPOS: return flip ? v : -v;
        case FZ_POS:
        case FZ_NONNEG:
        default: return flip ? -v : v;
        }
    }
}

static void fz_reals(fz_reader *r, msv_real *x, unsigned n, fz_sign sign)
{
    unsigned i;
    for (i = 0; i < n; ++i) {
        x[i] = (msv_real)fz_real(r, sign);
    }
}

static void fz_fail(const char *what, int line)
{
    fprintf(stderr, "fuzz_ctrl: property violated at line %d: %s\n", line, what);
    abort();
}

#define FZ_ASSERT(cond)                 \
    do {                                \
        if (!(cond)) {                  \
            fz_fail(#cond, __LINE__);   \
        }                               \
    } while (0)

static int all_finite(const msv_real *x, unsigned n)
{
    unsigned i;
    for (i = 0; i < n; ++i) {
        if (!isfinite((double)x[i])) {
            return 0;
        }
    }
    return 1;
}

/* -DFZ_VERBOSE prints every call's status (to check what a seed or a crash input does). */
#ifdef FZ_VERBOSE
#define FZ_LOG(what, st) fprintf(stderr, "%s: %s\n", (what), msv_status_str(st))
#else
#define FZ_LOG(what, st) ((void)0)
#endif

static void check_status(msv_status st)
{
    FZ_ASSERT((int)st >= 0 && (int)st < (int)MSV_STATUS_COUNT);
    FZ_ASSERT(msv_status_str(st) != NULL);
}

static void decode_vehicle(fz_reader *r, msv_vehicle *v, int use_limits)
{
    unsigned i, k, cnt, nb;
    memset(v, 0, sizeof *v);
    v->mass = (msv_real)fz_real(r, FZ_POS);
    for (i = 0; i < 3u; ++i) {
        v->inertia_cg[i][i] = (msv_real)fz_real(r, FZ_POS);
    }
    /* products of inertia (symmetric) */
    v->inertia_cg[0][1] = v->inertia_cg[1][0] = (msv_real)fz_real(r, FZ_SIGNED);
    v->inertia_cg[0][2] = v->inertia_cg[2][0] = (msv_real)fz_real(r, FZ_SIGNED);
    v->inertia_cg[1][2] = v->inertia_cg[2][1] = (msv_real)fz_real(r, FZ_SIGNED);
    fz_reals(r, v->r_g, 3u, FZ_SIGNED);
    fz_reals(r, v->r_b, 3u, FZ_SIGNED);
    v->weight = (msv_real)fz_real(r, FZ_NONNEG);
    v->buoyancy = (msv_real)fz_real(r, FZ_NONNEG);
    for (i = 0; i < 6u; ++i) {
        v->added_mass[i][i] = (msv_real)fz_real(r, FZ_NONNEG);
    }
    /* a few off-diagonal added-mass entries: count, then (index of the pair, value);
     * the high bit of the index byte makes the entry asymmetric (M not symmetric) */
    cnt = fz_u8(r) % 16u;
    for (k = 0; k < cnt; ++k) {
        unsigned idx = fz_u8(r);
        unsigned p = (idx & 0x7Fu) % 15u, row = 0u, col;
        double val = fz_real(r, FZ_SIGNED);
        while (p >= 5u - row) { /* pair number -> (row, col) above the diagonal */
            p -= 5u - row;
            ++row;
        }
        col = row + 1u + p;
        v->added_mass[row][col] = (msv_real)val;
        v->added_mass[col][row] = (msv_real)((idx & 0x80u) ? 2.0 * val : val);
    }
    fz_reals(r, v->d_lin, 6u, FZ_NONNEG);
    fz_reals(r, v->d_quad, 6u, FZ_NONNEG);
    nb = fz_u8(r);
    v->n_thrusters = (nb >= 0xF0u) ? (nb & 0x0Fu) : 1u + nb % (unsigned)MSV_MAX_THRUSTERS;
    v->use_limits = use_limits;
    for (i = 0; i < v->n_thrusters && i < (unsigned)MSV_MAX_THRUSTERS; ++i) {
        fz_reals(r, v->thruster_pos[i], 3u, FZ_SIGNED);
        fz_reals(r, v->thruster_dir[i], 3u, FZ_SIGNED);
        v->thrust_min[i] = (msv_real)fz_real(r, FZ_NONPOS);
        v->thrust_max[i] = (msv_real)fz_real(r, FZ_NONNEG);
    }
}

/* The settings of the allocator and of the real-sensor layer (fuzz/README.md): a flags
 * byte (0 past the end: the defaults), then the fields its bits select. Priorities, the
 * method, the budget and the observer order sometimes decode out of range (MSV_E_PARAM). */
static void decode_extension(fz_reader *r, msv_ctrl_config *cfg, unsigned nw)
{
    const unsigned ext = fz_u8(r);
    unsigned j;
    if (ext & 1u) {
        fz_reals(r, cfg->wrench_weight, 6u, FZ_POS);
    }
    if (ext & 2u) {
        for (j = 0; j < 6u; ++j) {
            cfg->axis_priority[j] = fz_u8(r) % 7u; /* 6: out of range */
        }
    }
    if (ext & 4u) {
        fz_reals(r, cfg->thrust_rate_limit, nw, FZ_NONNEG);
    }
    if (ext & 8u) {
        const unsigned m = fz_u8(r), it = fz_u8(r);
        /* 0 optimal, 1 clip, 2 scale (MSV_ALLOC_SCALE, once the unknown value); 255: an
         * unknown method (refused) */
        cfg->alloc_method = (m == 255u) ? 3u : m % 3u;
        /* one in four: a step budget of 1..4 iterations (refused with priorities) */
        cfg->alloc_step_iter = ((m / 3u) % 4u == 1u) ? 1u + (m / 12u) % 4u : 0u;
        cfg->alloc_max_iter = it % (unsigned)(MSV_ALLOC_LEVEL_ITER + 4); /* beyond: refused */
    }
    if (ext & 16u) {
        cfg->pitch_limit = (msv_real)fz_real(r, FZ_POS);
    }
    if (ext & 32u) {
        cfg->observer_order = fz_u8(r) % 4u; /* 0 and 3: refused */
    }
    if (ext & 64u) {
        fz_reals(r, cfg->pose_filter_gain, 6u, FZ_NONNEG);
    }
    if (ext & 128u) {
        fz_reals(r, cfg->velocity_filter_bandwidth, 6u, FZ_NONNEG);
    }
}

static void decode_config(fz_reader *r, msv_ctrl_config *cfg)
{
    unsigned kb = fz_u8(r), flags = fz_u8(r), nw;
    (void)msv_ctrl_config_default(cfg);
    cfg->kind = (msv_ctrl_kind)((kb >= 0xF0u) ? kb : kb % 3u);
    decode_vehicle(r, &cfg->vehicle, (int)(flags & 1u));
    cfg->dt = (msv_real)fz_real(r, FZ_POS);
    cfg->Tp = (msv_real)fz_real(r, FZ_POS);
    cfg->rc = (fz_u8(r) == 0xFFu) ? 1u : 0u;
    fz_reals(r, cfg->observer_bandwidth, 6u, FZ_POS);
    nw = cfg->vehicle.n_thrusters < (unsigned)MSV_MAX_THRUSTERS ? cfg->vehicle.n_thrusters
                                                                 : (unsigned)MSV_MAX_THRUSTERS;
    fz_reals(r, cfg->alloc_weight, nw, FZ_POS);
    cfg->k_i = (msv_real)fz_real(r, FZ_NONNEG);
    cfg->integral_limit = (msv_real)fz_real(r, FZ_POS);
    cfg->c_s = (msv_real)fz_real(r, FZ_POS);
    cfg->k_s = (msv_real)fz_real(r, FZ_NONNEG);
    cfg->boundary_layer = (msv_real)fz_real(r, FZ_NONNEG);
    decode_extension(r, cfg, nw);
}

/* Output properties of a step that returned MSV_OK. */
static void check_ok_output(const msv_ctrl *c, const msv_ctrl_config *cfg,
                            const msv_ctrl_output *out)
{
    msv_real B[6][MSV_MAX_THRUSTERS];
    const msv_vehicle *v = &cfg->vehicle;
    unsigned i, j, n = v->n_thrusters;
    FZ_ASSERT(all_finite(out->thrust, MSV_MAX_THRUSTERS));
    FZ_ASSERT(all_finite(out->tau_cmd, 6u));
    FZ_ASSERT(all_finite(out->tau_achieved, 6u));
    FZ_ASSERT(all_finite(out->w_hat, 6u));
    FZ_ASSERT((out->sat_mask >> n) == 0u);
    FZ_ASSERT((out->axis_limited >> 6) == 0u);
    for (i = n; i < (unsigned)MSV_MAX_THRUSTERS; ++i) {
        FZ_ASSERT(out->thrust[i] == (msv_real)0);
    }
    for (i = 0; i < n; ++i) {
        if (v->use_limits) {
            FZ_ASSERT(out->thrust[i] >= v->thrust_min[i] && out->thrust[i] <= v->thrust_max[i]);
        }
        if (c->alloc.fault_mask & (1u << i)) {
            FZ_ASSERT(out->thrust[i] == (msv_real)0);
        }
    }
    if (cfg->kind == MSV_CTRL_I_MPC) {
        for (j = 0; j < 6u; ++j) {
            FZ_ASSERT(out->w_hat[j] == (msv_real)0);
        }
    }
    FZ_ASSERT(msv_thruster_matrix(v, B) == MSV_OK);
    for (j = 0; j < 6u; ++j) {
        double s = 0.0, mag = 0.0;
        for (i = 0; i < n; ++i) {
            s += (double)B[j][i] * (double)out->thrust[i];
            mag += fabs((double)B[j][i] * (double)out->thrust[i]);
        }
        FZ_ASSERT(fabs((double)out->tau_achieved[j] - s) <= FZ_WRENCH_TOL * mag);
    }
    /* the state carried to the next step is finite */
    FZ_ASSERT(all_finite(c->integral, 6u));
    FZ_ASSERT(all_finite(c->ndob.w_hat, 6u) && all_finite(c->ndob.n_tau_prev, 6u) &&
              all_finite(c->ndob.nu_prev, 6u));
}

static void do_step(msv_ctrl *c, const msv_ctrl_config *cfg, const msv_ctrl_input *in,
                    msv_ctrl_output *out, int inited)
{
    msv_ctrl before = *c;
    msv_status st;
    unsigned i;
    memset(out, 0x5A, sizeof *out); /* step must overwrite everything */
    st = msv_ctrl_step(c, in, out);
    FZ_LOG("step", st);
    check_status(st);
    FZ_ASSERT(out->status == st);
    if (!inited) {
        FZ_ASSERT(st == MSV_E_NOT_INIT);
    }
    if (st != MSV_OK) {
        for (i = 0; i < (unsigned)MSV_MAX_THRUSTERS; ++i) {
            FZ_ASSERT(out->thrust[i] == (msv_real)0);
        }
        /* the state is untouched except the re-prime flag, which a failed step of an
         * initialised controller sets */
        if (inited) {
            FZ_ASSERT(c->reprime == 1);
            before.reprime = 1;
        }
        FZ_ASSERT(memcmp(&before, c, sizeof before) == 0);
        return;
    }
    FZ_ASSERT(c->reprime == 0);
    FZ_ASSERT(c->steps == before.steps + 1ul);
    check_ok_output(c, cfg, out);
    /* rate limits: within rate dt of the last thrust (0 after a re-prime) for a healthy
     * thruster whose last thrust lies within its limits (else the two boxes may not meet) */
    for (i = 0; i < cfg->vehicle.n_thrusters; ++i) {
        const double rate = (double)cfg->thrust_rate_limit[i];
        const double prev = before.reprime ? 0.0 : (double)before.thrust_prev[i];
        const double lo = (double)cfg->vehicle.thrust_min[i], hi = (double)cfg->vehicle.thrust_max[i];
        if (rate > 0.0 && !(c->alloc.fault_mask & (1u << i)) &&
            (!cfg->vehicle.use_limits || (prev >= lo && prev <= hi))) {
            const double step = rate * (double)cfg->dt;
            FZ_ASSERT(fabs((double)out->thrust[i] - prev) <=
                      step + 8.0 * (double)FZ_EPS * (fabs(prev) + step));
        }
    }
}

static void do_model(const msv_vehicle *v, const msv_ctrl_input *in)
{
    msv_real J[6][6], Ji[6][6], Jd[6][6], M[6][6], C[6][6], D[6][6], g[6], nres[6];
    msv_status st;
    const int eta_ok = all_finite(in->eta, 6u), nu_ok = all_finite(in->nu, 6u);
    unsigned i, j, k;
    check_status(msv_vehicle_check(v));
    st = msv_model_J(in->eta, J);
    check_status(st);
    FZ_ASSERT(eta_ok || st == MSV_E_NONFINITE);
    st = msv_model_J_inv(in->eta, Ji);
    check_status(st);
    FZ_ASSERT(eta_ok ? st == MSV_OK : st == MSV_E_NONFINITE);
    if (st == MSV_OK) {
        FZ_ASSERT(all_finite(&Ji[0][0], 36u));
        if (msv_model_J(in->eta, J) == MSV_OK) {
            /* J J^-1 = I to rounding: entries of J are bounded by 1/MSV_GIMBAL_COS_MIN */
            double jmax = 0.0;
            FZ_ASSERT(all_finite(&J[0][0], 36u));
            for (i = 0; i < 6u; ++i) {
                for (j = 0; j < 6u; ++j) {
                    jmax = fabs((double)J[i][j]) > jmax ? fabs((double)J[i][j]) : jmax;
                }
            }
            for (i = 0; i < 6u; ++i) {
                for (j = 0; j < 6u; ++j) {
                    double s = 0.0;
                    for (k = 0; k < 6u; ++k) {
                        s += (double)J[i][k] * (double)Ji[k][j];
                    }
                    FZ_ASSERT(fabs(s - (i == j ? 1.0 : 0.0)) <= 64.0 * DBL_EPSILON * (1.0 + jmax));
                }
            }
        }
    }
    st = msv_model_J_dot(in->eta, in->nu, Jd);
    check_status(st);
    FZ_ASSERT((eta_ok && nu_ok) || st == MSV_E_NONFINITE);
    check_status(msv_model_mass_matrix(v, M));
    st = msv_model_coriolis(M, in->nu, C);
    check_status(st);
    if (st == MSV_OK && all_finite(&C[0][0], 36u)) {
        /* C is skew-symmetric */
        for (i = 0; i < 6u; ++i) {
            for (j = 0; j < 6u; ++j) {
                FZ_ASSERT(C[i][j] == -C[j][i]);
            }
        }
    }
    st = msv_model_damping(v, in->nu, D);
    check_status(st);
    FZ_ASSERT(nu_ok ? st == MSV_OK : st == MSV_E_NONFINITE);
    st = msv_model_restoring(v, in->eta, g);
    check_status(st);
    FZ_ASSERT(eta_ok ? st == MSV_OK : st == MSV_E_NONFINITE);
    check_status(msv_model_residual(v, M, in->eta, in->nu, nres));
}

static void do_plant(fz_reader *r, const msv_vehicle *v, const msv_ctrl_input *in,
                     const msv_ctrl_output *last)
{
    msv_plant p;
    msv_vehicle truth = *v;
    msv_real eta[6], nu[6], eta0[6], nu0[6], w[6], nud[6], dd[6];
    msv_real d[6u * (2u * FZ_MAX_SUB + 1u)];
    msv_real scale = (msv_real)fz_real(r, FZ_POS);
    unsigned n_sub = 1u + fz_u8(r) % FZ_MAX_SUB, i;
    msv_real h = (msv_real)fz_real(r, FZ_POS);
    msv_status st;
    fz_reals(r, dd, 6u, FZ_SIGNED);
    for (i = 0; i < 6u * (2u * n_sub + 1u); ++i) {
        d[i] = dd[i % 6u];
    }
    /* a perturbed truth: mass, inertia and added mass scaled together */
    truth.mass *= scale;
    for (i = 0; i < 9u; ++i) {
        (&truth.inertia_cg[0][0])[i] *= scale;
    }
    for (i = 0; i < 36u; ++i) {
        (&truth.added_mass[0][0])[i] *= scale;
    }
    memset(&p, 0, sizeof p);
    st = msv_plant_init(&p, &truth, v);
    FZ_LOG("plant_init", st);
    check_status(st);
    if (st != MSV_OK) {
        msv_plant z;
        memset(&z, 0, sizeof z);
        FZ_ASSERT(memcmp(&z, &p, sizeof p) == 0);
        return;
    }
    memcpy(eta, in->eta, sizeof eta);
    memcpy(nu, in->nu, sizeof nu);
    memcpy(eta0, eta, sizeof eta);
    memcpy(nu0, nu, sizeof nu);
    st = msv_plant_step(&p, eta, nu, last->thrust, d, n_sub, h, w, nud);
    FZ_LOG("plant_step", st);
    check_status(st);
    if (st != MSV_OK) {
        FZ_ASSERT(memcmp(eta, eta0, sizeof eta) == 0 && memcmp(nu, nu0, sizeof nu) == 0);
    } else {
        FZ_ASSERT(all_finite(eta, 6u) && all_finite(nu, 6u));
    }
    st = msv_plant_accel(&p, in->eta, in->nu, last->thrust, dd, NULL, nud, w);
    FZ_LOG("plant_accel", st);
    check_status(st);
    if (st == MSV_OK) {
        FZ_ASSERT(all_finite(nud, 6u) && all_finite(w, 6u)); /* never a silent NaN */
    }
}

/* ||S (B T - tau)||^2 over the axes of the first priority level, in double (the first
 * level's objective; all six axes without priorities) */
static double level_err(const msv_alloc *a, const msv_real *T, const msv_real tau[6])
{
    double e = 0.0;
    unsigned i, j;
    for (j = 0; j < 6u; ++j) {
        double s = 0.0;
        if (!(a->level_mask[0] & (1u << j))) {
            continue;
        }
        for (i = 0; i < a->n; ++i) {
            s += (double)a->B[j][i] * (double)T[i];
        }
        s = (double)a->wrench_weight[j] * (s - (double)tau[j]);
        e += s * s;
    }
    return e;
}

/*
 * msv_alloc_run_warm called directly with a decoded wrench, start thrust (or NULL), warm
 * set (any bits, both sides, failed thrusters) and per-call budget, on the controller's own
 * allocator (without rate limits: the box is the thrust limits): an OK result lies in the
 * box, is zero on failed thrusters and is never worse than the clipped pseudo-inverse (the
 * first priority level's objective, to rounding); a failure writes zero thrust and leaves the warm
 * set as it was.
 */
static void do_warm(fz_reader *r, const msv_ctrl *c, const msv_ctrl_config *cfg, int inited)
{
    const msv_alloc *a = &c->alloc;
    msv_real tau[6], t0[MSV_MAX_THRUSTERS], clip[MSV_MAX_THRUSTERS];
    msv_alloc_warm w, w_before;
    msv_alloc_out ao;
    msv_status st;
    unsigned i, j, max_iter;
    int use_start;
    double e_warm, e_clip, scale = 0.0;
    memset(t0, 0, sizeof t0);
    fz_reals(r, tau, 6u, FZ_SIGNED);
    w.lo_set = fz_u8(r);
    w.hi_set = fz_u8(r);
    max_iter = fz_u8(r) % 8u;
    use_start = (int)(fz_u8(r) & 1u);
    if (use_start && inited) {
        fz_reals(r, t0, a->n, FZ_SIGNED);
    }
    w_before = w;
    st = msv_alloc_run_warm(a, tau, NULL, (msv_real)0, use_start ? t0 : NULL, max_iter, &w, &ao);
    FZ_LOG("alloc_run_warm", st);
    check_status(st);
    if (!inited) {
        FZ_ASSERT(st == MSV_E_NOT_INIT);
    }
    if (st != MSV_OK) {
        FZ_ASSERT(w.lo_set == w_before.lo_set && w.hi_set == w_before.hi_set);
        FZ_ASSERT(all_finite(ao.thrust, MSV_MAX_THRUSTERS));
        for (i = 0; i < (unsigned)MSV_MAX_THRUSTERS; ++i) {
            FZ_ASSERT(ao.thrust[i] == (msv_real)0);
        }
        return;
    }
    FZ_ASSERT(all_finite(ao.thrust, MSV_MAX_THRUSTERS) && all_finite(ao.tau_achieved, 6u));
    FZ_ASSERT((w.lo_set & w.hi_set) == 0u && ((w.lo_set | w.hi_set) >> a->n) == 0u);
    for (i = 0; i < a->n; ++i) {
        msv_real t = (msv_real)0;
        if (!(a->fault_mask & (1u << i))) {
            for (j = 0; j < 6u; ++j) {
                t += a->pinv[i][j] * tau[j];
            }
            if (cfg->vehicle.use_limits) {
                t = (t > a->t_max[i]) ? a->t_max[i] : ((t < a->t_min[i]) ? a->t_min[i] : t);
            }
        } else {
            FZ_ASSERT(ao.thrust[i] == (msv_real)0);
        }
        clip[i] = t;
        if (cfg->vehicle.use_limits) {
            FZ_ASSERT(ao.thrust[i] >= a->t_min[i] && ao.thrust[i] <= a->t_max[i]);
        }
    }
    /* never worse than clipping: to the rounding of the wrench, n products per axis */
    e_warm = level_err(a, ao.thrust, tau);
    e_clip = level_err(a, clip, tau);
    for (j = 0; j < 6u; ++j) {
        double m = fabs((double)tau[j]);
        for (i = 0; i < a->n; ++i) {
            m += fabs((double)a->B[j][i] * (double)clip[i]) +
                 fabs((double)a->B[j][i] * (double)ao.thrust[i]);
        }
        m *= (double)a->wrench_weight[j];
        scale = (m > scale) ? m : scale;
    }
#ifdef FZ_VERBOSE
    fprintf(stderr, "warm: e %.9g clip %.9g scale %.3g max_iter %u start %d set %x/%x -> %x/%x capped %d its %u faults %x levels %u\n", e_warm, e_clip, scale, max_iter, use_start, w_before.lo_set, w_before.hi_set, w.lo_set, w.hi_set, ao.capped, ao.iterations, a->fault_mask, (unsigned)a->n_levels);
#endif
    /* (the direction-preserving method gives up every axis in proportion: it may be worse
     * than clipping by design, docs/allocation.md) */
    if (a->method != (unsigned char)MSV_ALLOC_SCALE) {
        FZ_ASSERT(e_warm <= e_clip + 1e3 * FZ_EPS * scale * (sqrt(e_clip) + scale));
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    fz_reader r;
    msv_ctrl_config cfg;
    msv_ctrl c, before;
    msv_ctrl_input in;
    msv_ctrl_output out;
    msv_status st, vst;
    unsigned ops, i, n_steps = 0u;
    int inited;

    r.p = data;
    r.n = size;
    r.pos = 0u;
    decode_config(&r, &cfg);

    /* init: on failure the object is untouched; the status is the vehicle's when the kind
     * is valid and the vehicle is not */
    memset(&c, 0xA5, sizeof c);
    before = c;
    st = msv_ctrl_init(&c, &cfg);
    FZ_LOG("init", st);
#ifdef FZ_VERBOSE
    fprintf(stderr, "kind %d, %u thrusters, limits %d\n", (int)cfg.kind, cfg.vehicle.n_thrusters,
            cfg.vehicle.use_limits);
#endif
    check_status(st);
    vst = msv_vehicle_check(&cfg.vehicle);
    check_status(vst);
    if (cfg.kind == MSV_CTRL_DOB_MPC || cfg.kind == MSV_CTRL_I_MPC ||
        cfg.kind == MSV_CTRL_DOB_SMC) {
        if (vst != MSV_OK) {
            FZ_ASSERT(st == vst);
        }
    } else {
        FZ_ASSERT(st == MSV_E_KIND);
    }
    inited = (st == MSV_OK);
    if (!inited) {
        FZ_ASSERT(memcmp(&before, &c, sizeof c) == 0);
        memset(&c, 0, sizeof c); /* a zeroed object is "not initialised" */
    } else {
        FZ_ASSERT(c.alloc.rank == 6u);
    }

    memset(&in, 0, sizeof in);
    memset(&out, 0, sizeof out);
    for (ops = 0; ops < FZ_MAX_OPS && n_steps < FZ_MAX_STEPS && fz_more(&r); ++ops) {
        unsigned op = fz_u8(&r) % 8u;
        n_steps += (op <= 1u) ? 1u : 0u;
        switch (op) {
        case 0: /* a new input */
            fz_reals(&r, in.eta, 6u, FZ_SIGNED);
            fz_reals(&r, in.nu, 6u, FZ_SIGNED);
            fz_reals(&r, in.eta_r, 6u, FZ_SIGNED);
            fz_reals(&r, in.eta_dot_r, 6u, FZ_SIGNED);
            fz_reals(&r, in.eta_ddot_r, 6u, FZ_SIGNED);
            do_step(&c, &cfg, &in, &out, inited);
            break;
        case 1: { /* change one entry of the input */
            msv_real *const rows[5] = {in.eta, in.nu, in.eta_r, in.eta_dot_r, in.eta_ddot_r};
            unsigned idx = fz_u8(&r) % 30u;
            rows[idx / 6u][idx % 6u] = (msv_real)fz_real(&r, FZ_SIGNED);
            do_step(&c, &cfg, &in, &out, inited);
            break;
        }
        case 2: { /* repeat the input a few times (observer and integrator dynamics) */
            unsigned k, rep = 1u + fz_u8(&r) % 8u;
            n_steps += rep;
            for (k = 0; k < rep; ++k) {
                do_step(&c, &cfg, &in, &out, inited);
            }
            break;
        }
        case 3: { /* fault mask */
            unsigned mask = fz_u8(&r), lost = 99u;
            mask |= (fz_u8(&r) & 1u) << 8; /* sometimes a bit beyond MSV_MAX_THRUSTERS */
            before = c;
            st = msv_ctrl_set_faults(&c, mask, &lost);
            FZ_LOG("set_faults", st);
            check_status(st);
            if (!inited) {
                FZ_ASSERT(st == MSV_E_NOT_INIT);
            }
            if (st == MSV_E_NO_THRUST) {
                /* every thruster failed: an error, and the mask applied all the same */
                FZ_ASSERT(inited && c.alloc.fault_mask == mask && mask != 0u);
                FZ_ASSERT(lost == 6u && c.alloc.rank == 0u);
            } else if (st != MSV_OK) {
                FZ_ASSERT(memcmp(&before, &c, sizeof c) == 0);
            } else {
                FZ_ASSERT(c.alloc.fault_mask == mask);
                FZ_ASSERT(lost <= 6u && lost == 6u - c.alloc.rank);
            }
            break;
        }
        case 4: { /* the thrust really applied */
            msv_real t[MSV_MAX_THRUSTERS];
            unsigned nt = cfg.vehicle.n_thrusters < (unsigned)MSV_MAX_THRUSTERS
                              ? cfg.vehicle.n_thrusters
                              : (unsigned)MSV_MAX_THRUSTERS;
            memset(t, 0, sizeof t);
            if (fz_u8(&r) & 1u) {
                fz_reals(&r, t, nt, FZ_SIGNED);
            } else {
                memcpy(t, out.thrust, sizeof t); /* last output, as a driver would apply it */
            }
            before = c;
            st = msv_ctrl_report_applied(&c, t);
            FZ_LOG("report_applied", st);
            check_status(st);
            if (!inited) {
                FZ_ASSERT(st == MSV_E_NOT_INIT);
            }
            if (st != MSV_OK) {
                FZ_ASSERT(memcmp(&before, &c, sizeof c) == 0);
            } else {
                /* the wrench stored for the observer is finite (never a silent NaN) */
                FZ_ASSERT(all_finite(c.ndob.n_tau_prev, 6u));
            }
            break;
        }
        case 5:
            if (ops & 1u) { /* a sample that never came: only the re-prime flag changes */
                before = c;
                st = msv_ctrl_skip(&c);
                FZ_LOG("skip", st);
                check_status(st);
                FZ_ASSERT(inited ? st == MSV_OK : st == MSV_E_NOT_INIT);
                if (inited) {
                    FZ_ASSERT(c.reprime == 1);
                    before.reprime = 1;
                }
                FZ_ASSERT(memcmp(&before, &c, sizeof c) == 0);
                break;
            }
            st = msv_ctrl_reset(&c);
            check_status(st);
            FZ_ASSERT(inited ? st == MSV_OK : st == MSV_E_NOT_INIT);
            if (inited) {
                for (i = 0; i < 6u; ++i) {
                    FZ_ASSERT(c.integral[i] == (msv_real)0 && c.ndob.w_hat[i] == (msv_real)0);
                }
                FZ_ASSERT(c.steps == 0ul && c.ndob.primed == 0 && c.reprime == 1);
            }
            break;
        case 6:
            do_plant(&r, &cfg.vehicle, &in, &out);
            break;
        default:
            if (ops & 1u) { /* the warm-started allocation, called directly */
                do_warm(&r, &c, &cfg, inited);
                break;
            }
            do_model(&cfg.vehicle, &in);
            break;
        }
    }
    /* unknown status codes still have a text */
    FZ_ASSERT(msv_status_str((msv_status)(size & 0xFFu)) != NULL);
    return 0;
}
