/* msvctl -- RK4 plant of the perturbed vehicle for software-in-the-loop runs. */
#include <string.h>

#include "msvctl/plant.h"
#include "msv_internal.h"

msv_status msv_plant_init(msv_plant *p, const msv_vehicle *truth, const msv_vehicle *nominal)
{
    msv_plant tmp;
    msv_status st;
    if (p == NULL || truth == NULL || nominal == NULL) {
        return MSV_E_NULL;
    }
    (void)memset(&tmp, 0, sizeof tmp); /* padding too: deterministic bytes */
    st = msv_vehicle_check(truth);
    if (st != MSV_OK) {
        return st;
    }
    st = msv_vehicle_check(nominal);
    if (st != MSV_OK) {
        return st;
    }
    if (truth->n_thrusters != nominal->n_thrusters) {
        return MSV_E_DIM;
    }
    tmp.truth = *truth;
    tmp.nominal = *nominal;
    (void)msv_model_mass_matrix(truth, tmp.M_t);
    (void)msv_model_mass_matrix(nominal, tmp.M_n);
    /* none of these can fail once msv_vehicle_check accepted both vehicles (the same
     * Cholesky test, thruster count, finite values and directions) */
    (void)msv_chol6(&tmp.M_t[0][0], tmp.M_t_chol);
    {   /* M_t^-1, column by column: the RK4 stages multiply by it (a product of 36
         * independent terms instead of the 12 chained divisions of a Cholesky solve) */
        msv_real e[6], col[6];
        unsigned i, j;
        for (j = 0; j < 6u; ++j) {
            msv_zero(e, 6);
            e[j] = MSV_R(1);
            msv_chol6_solve(&tmp.M_t_chol[0][0], e, col);
            for (i = 0; i < 6u; ++i) {
                tmp.M_t_inv[i][j] = col[i];
            }
        }
    }
    (void)msv_thruster_matrix(truth, tmp.B_t);
    (void)msv_thruster_matrix(nominal, tmp.B_n);
    {   /* M_RB of the truth: its mass matrix without added mass (M_RB + M_A = M_t) */
        msv_vehicle rb = *truth;
        (void)memset(rb.added_mass, 0, sizeof rb.added_mass);
        (void)msv_model_mass_matrix(&rb, tmp.M_RB_t);
        (void)memcpy(tmp.M_A_t, truth->added_mass, sizeof tmp.M_A_t);
    }
    msv_hydro_of(truth, &tmp.hydro_t);
    msv_hydro_of(nominal, &tmp.hydro_n);
    tmp.initialised = 1;
    *p = tmp;
    return MSV_OK;
}

/* The true plant's effective residual with a current row cur = [v_c, v_c_dot] (NED), see
 * plant.h: n_t = C_RB(nu) nu + C_A(nu_r) nu_r + D(nu_r) nu_r + g(eta) - M_A nu_c_dot, with
 * nu_c = [R' v_c; 0] and nu_c_dot = [-omega x (R' v_c) + R' v_c_dot; 0]
 * (Fossen 2011, Sec. 10.3). att: the trigonometry of a finite eta. */
static msv_status sea_residual(const msv_plant *p, const msv_att *att, const msv_real nu[6],
                               const msv_real cur[6], msv_real n_t[6])
{
    msv_real C[6][6], vcb[3], rvd[3], wxv[3], ncd[6], nu_r[6], a[6], b[6], g[6], m[6];
    unsigned i, j;
    for (i = 0; i < 3u; ++i) { /* R' v_c and R' v_c_dot, summed as J^-1 x would be */
        vcb[i] = MSV_R(0);
        rvd[i] = MSV_R(0);
        for (j = 0; j < 3u; ++j) {
            vcb[i] += att->R[j][i] * cur[j];
            rvd[i] += att->R[j][i] * cur[3u + j];
        }
    }
    msv_cross(&nu[3], vcb, wxv);
    for (i = 0; i < 3u; ++i) {
        ncd[i] = rvd[i] - wxv[i];
        ncd[3u + i] = MSV_R(0);
        nu_r[i] = nu[i] - vcb[i];
        nu_r[3u + i] = nu[3u + i];
    }
    /* a non-finite nu makes nu_r non-finite too */
    if (!msv_all_finite(nu_r, 6)) {
        return MSV_E_NONFINITE;
    }
    (void)msv_model_coriolis(MSV_UNCONST66(p->M_RB_t), nu, C); /* finite M and nu */
    msv_mat6_vec(&C[0][0], nu, a);
    (void)msv_model_coriolis(MSV_UNCONST66(p->M_A_t), nu_r, C);
    msv_mat6_vec(&C[0][0], nu_r, b);
    msv_restoring_att(&p->hydro_t, att, g);
    msv_mat6_vec(&p->M_A_t[0][0], ncd, m);
    for (i = 0; i < 6u; ++i) {
        const msv_real dr = p->truth.d_lin[i] + p->truth.d_quad[i] * MSV_FABS(nu_r[i]);
        n_t[i] = a[i] + b[i] + dr * nu_r[i] + g[i] - m[i];
    }
    return MSV_OK;
}

/* n = C(nu) nu + D(nu) nu + g(eta) of a vehicle (M, hydro) at the attitude att, as
 * msv_model_residual computes it; MSV_E_NONFINITE for a non-finite nu */
static msv_status residual(const msv_real *M, const msv_hydro *h, const msv_att *att,
                           const msv_real nu[6], msv_real n[6])
{
    msv_real ab[6];
    if (!msv_all_finite(nu, 6)) {
        return MSV_E_NONFINITE;
    }
    msv_mat6_vec(M, nu, ab);
    msv_residual_ab(h, att, nu, ab, n);
    return MSV_OK;
}

/* nu_dot of the true plant, and optionally W (see plant.h); cur: NULL or [v_c, v_c_dot];
 * att: the trigonometry of eta (finite) */
static msv_status accel(const msv_plant *p, const msv_att *att, const msv_real nu[6],
                        const msv_real *T, const msv_real d[6], const msv_real *cur,
                        msv_real nu_dot[6], msv_real *w_true)
{
    msv_real n_t[6], rhs[6], bt[6];
    msv_status st;
    unsigned j;
    st = (cur == NULL) ? residual(&p->M_t[0][0], &p->hydro_t, att, nu, n_t)
                       : sea_residual(p, att, nu, cur, n_t);
    if (st != MSV_OK) {
        return st;
    }
    msv_matB_vec(&p->B_t[0][0], p->truth.n_thrusters, T, bt);
    for (j = 0; j < 6u; ++j) {
        rhs[j] = bt[j] + d[j] - n_t[j];
    }
    msv_mat6_vec(&p->M_t_inv[0][0], rhs, nu_dot); /* M_t nu_dot = rhs */
    if (w_true != NULL) {
        msv_real n_n[6], bn[6], dM[6][6], dMa[6];
        unsigned i;
        (void)residual(&p->M_n[0][0], &p->hydro_n, att, nu, n_n); /* nu finite here */
        msv_matB_vec(&p->B_n[0][0], p->truth.n_thrusters, T, bn);
        for (i = 0; i < 6u; ++i) {
            for (j = 0; j < 6u; ++j) {
                dM[i][j] = p->M_t[i][j] - p->M_n[i][j];
            }
        }
        msv_mat6_vec(&dM[0][0], nu_dot, dMa);
        for (j = 0; j < 6u; ++j) {
            w_true[j] = d[j] + (bt[j] - bn[j]) - dMa[j] - (n_t[j] - n_n[j]);
        }
        if (!msv_all_finite(w_true, 6)) {
            return MSV_E_NONFINITE;
        }
    }
    /* finite inputs can still overflow (e.g. quadratic damping at absurd speed) */
    return msv_all_finite(nu_dot, 6) ? MSV_OK : MSV_E_NONFINITE;
}

static msv_status check_call(const msv_plant *p, const msv_real *eta, const msv_real *nu,
                             const msv_real *thrust, const msv_real *d, unsigned nd)
{
    if (p == NULL || eta == NULL || nu == NULL || thrust == NULL || d == NULL) {
        return MSV_E_NULL;
    }
    if (!p->initialised) {
        return MSV_E_NOT_INIT;
    }
    if (!msv_all_finite(eta, 6) || !msv_all_finite(nu, 6) ||
        !msv_all_finite(thrust, p->truth.n_thrusters) || !msv_all_finite(d, nd)) {
        return MSV_E_NONFINITE;
    }
    return MSV_OK;
}

msv_status msv_plant_accel(const msv_plant *p, const msv_real eta[6], const msv_real nu[6],
                           const msv_real *thrust, const msv_real d[6],
                           const msv_real current[6], msv_real nu_dot[6], msv_real w_true[6])
{
    msv_att att;
    msv_status st = check_call(p, eta, nu, thrust, d, 6u);
    if (st != MSV_OK) {
        return st;
    }
    if (nu_dot == NULL) {
        return MSV_E_NULL;
    }
    if (current != NULL && !msv_all_finite(current, 6)) {
        return MSV_E_NONFINITE;
    }
    msv_att_eval(eta, &att);
    return accel(p, &att, nu, thrust, d, current, nu_dot, w_true);
}

/* x_dot = [J(eta) nu ; nu_dot]: the attitude's trigonometry once for J and g */
static msv_status deriv(const msv_plant *p, const msv_real x[12], const msv_real *T, const msv_real *d,
                        const msv_real *cur, msv_real dx[12], msv_real *w_true)
{
    msv_att att;
    if (!msv_all_finite(x, 6)) {
        return MSV_E_NONFINITE;
    }
    msv_att_eval(x, &att);
    if (att.gimbal != 0) {
        return MSV_E_GIMBAL;
    }
    msv_att_J_mul(&att, &x[6], dx);
    return accel(p, &att, &x[6], T, d, cur, &dx[6], w_true);
}

/* One RK4 sub-step of x in place: thrust T0 / Tm / T1 and current c0 / cm / c1 (may be
 * NULL) at the start, middle and end, disturbance d0 / dm / d1 likewise. */
static msv_status rk4_substep(const msv_plant *p, msv_real x[12], const msv_real *T0,
                              const msv_real *Tm, const msv_real *T1, const msv_real *d0,
                              const msv_real *dm, const msv_real *d1, const msv_real *c0,
                              const msv_real *cm, const msv_real *c1, msv_real h)
{
    msv_real k1[12], k2[12], k3[12], k4[12], xt[12];
    msv_status st;
    unsigned j;
    st = deriv(p, x, T0, d0, c0, k1, NULL);
    if (st != MSV_OK) {
        return st;
    }
    for (j = 0; j < 12u; ++j) {
        xt[j] = x[j] + MSV_R(0.5) * h * k1[j];
    }
    st = deriv(p, xt, Tm, dm, cm, k2, NULL);
    if (st != MSV_OK) {
        return st;
    }
    for (j = 0; j < 12u; ++j) {
        xt[j] = x[j] + MSV_R(0.5) * h * k2[j];
    }
    st = deriv(p, xt, Tm, dm, cm, k3, NULL);
    if (st != MSV_OK) {
        return st;
    }
    for (j = 0; j < 12u; ++j) {
        xt[j] = x[j] + h * k3[j];
    }
    st = deriv(p, xt, T1, d1, c1, k4, NULL);
    if (st != MSV_OK) {
        return st;
    }
    for (j = 0; j < 12u; ++j) {
        x[j] += h / MSV_R(6) * (k1[j] + MSV_R(2) * k2[j] + MSV_R(2) * k3[j] + k4[j]);
    }
    return MSV_OK;
}

/* End of an interval: checks x, evaluates W and nu_dot there (thrust T, disturbance d,
 * current c), and writes eta, nu, w_true and nu_dot (the last two may be NULL). */
static msv_status finish_interval(const msv_plant *p, const msv_real x[12], const msv_real *T,
                                  const msv_real *d, const msv_real *c, msv_real eta[6],
                                  msv_real nu[6], msv_real w_true[6], msv_real nu_dot[6])
{
    msv_real dx[12], w[6];
    msv_status st;
    if (!msv_all_finite(x, 12)) {
        return MSV_E_NONFINITE;
    }
    st = deriv(p, x, T, d, c, dx, w);
    if (st != MSV_OK) {
        return st;
    }
    msv_copy(eta, x, 6);
    msv_copy(nu, &x[6], 6);
    if (w_true != NULL) {
        msv_copy(w_true, w, 6);
    }
    if (nu_dot != NULL) {
        msv_copy(nu_dot, &dx[6], 6);
    }
    return MSV_OK;
}

msv_status msv_plant_step(const msv_plant *p, msv_real eta[6], msv_real nu[6],
                          const msv_real *thrust, const msv_real *d, unsigned n_sub,
                          msv_real h, msv_real w_true[6], msv_real nu_dot[6])
{
    msv_real x[12];
    msv_status st;
    unsigned s;
    if (n_sub < 1u || n_sub > (unsigned)MSV_PLANT_MAX_SUBSTEPS) {
        return (p == NULL) ? MSV_E_NULL : MSV_E_PARAM;
    }
    st = check_call(p, eta, nu, thrust, d, 6u * (2u * n_sub + 1u));
    if (st != MSV_OK) {
        return st;
    }
    if (!MSV_ISFINITE(h)) {
        return MSV_E_NONFINITE;
    }
    if (!(h > MSV_R(0))) {
        return MSV_E_DT;
    }
    msv_copy(x, eta, 6);
    msv_copy(&x[6], nu, 6);
    for (s = 0; s < n_sub; ++s) {
        const msv_real *d0 = &d[6u * (2u * s)];
        const msv_real *dm = &d[6u * (2u * s + 1u)];
        const msv_real *d1 = &d[6u * (2u * s + 2u)];
        st = rk4_substep(p, x, thrust, thrust, thrust, d0, dm, d1, NULL, NULL, NULL, h);
        if (st != MSV_OK) {
            return st;
        }
    }
    /* W and the acceleration at the end state */
    return finish_interval(p, x, thrust, &d[6u * (2u * n_sub)], NULL, eta, nu, w_true, nu_dot);
}

/* ---- the sea: thruster dynamics and the current (plant.h) ---- */

msv_status msv_plant_set_thrusters(msv_plant *p, const msv_real *time_constant,
                                   const msv_real *rate_limit, const msv_real *dead_band)
{
    const msv_real *src[3];
    msv_real *dst[3];
    unsigned k, i, n;
    if (p == NULL) {
        return MSV_E_NULL;
    }
    if (!p->initialised) {
        return MSV_E_NOT_INIT;
    }
    n = p->truth.n_thrusters;
    src[0] = time_constant;
    src[1] = rate_limit;
    src[2] = dead_band;
    dst[0] = p->thr_time_constant;
    dst[1] = p->thr_rate_limit;
    dst[2] = p->thr_dead_band;
    for (k = 0; k < 3u; ++k) {
        if (src[k] != NULL) {
            if (!msv_all_finite(src[k], n)) {
                return MSV_E_NONFINITE;
            }
            for (i = 0; i < n; ++i) {
                if (src[k][i] < MSV_R(0)) {
                    return MSV_E_PARAM;
                }
            }
        }
    }
    for (k = 0; k < 3u; ++k) {
        for (i = 0; i < n; ++i) {
            dst[k][i] = (src[k] != NULL) ? src[k][i] : MSV_R(0);
        }
    }
    return MSV_OK;
}

/* The thrust at the end of one sub-step of h: exact first-order lag towards the held
 * command c, its change limited to rate_limit h (plant.h). */
static msv_real thruster_next(const msv_plant *p, unsigned i, msv_real T0, msv_real c, msv_real h)
{
    const msv_real tc = p->thr_time_constant[i];
    const msv_real lim = p->thr_rate_limit[i] * h;
    msv_real step = c - T0;
    if (tc > MSV_R(0)) {
        step *= MSV_R(1) - MSV_EXP(-h / tc);
    }
    if (lim > MSV_R(0)) {
        step = (step > lim) ? lim : ((step < -lim) ? -lim : step);
    }
    return T0 + step;
}

msv_status msv_plant_step_sea(const msv_plant *p, msv_real eta[6], msv_real nu[6],
                              msv_real *thrust, const msv_real *cmd, unsigned failed_in,
                              const msv_real *d, const msv_real *current, unsigned n_sub,
                              msv_real h, msv_real *thrust_mean, msv_real w_true[6],
                              msv_real nu_dot[6])
{
    unsigned failed = failed_in;
    msv_real x[12];
    msv_real c[MSV_MAX_THRUSTERS], T0[MSV_MAX_THRUSTERS], T1[MSV_MAX_THRUSTERS];
    msv_real Tm[MSV_MAX_THRUSTERS], sum[MSV_MAX_THRUSTERS];
    const unsigned nrow = 2u * n_sub + 1u;
    msv_status st;
    unsigned s, i, n;
    if (n_sub < 1u || n_sub > (unsigned)MSV_PLANT_MAX_SUBSTEPS) {
        return (p == NULL) ? MSV_E_NULL : MSV_E_PARAM;
    }
    st = check_call(p, eta, nu, cmd, d, 6u * nrow);
    if (st != MSV_OK) {
        return st;
    }
    n = p->truth.n_thrusters;
    if (thrust == NULL) {
        return MSV_E_NULL;
    }
    if (!msv_all_finite(thrust, n) || (current != NULL && !msv_all_finite(current, 6u * nrow)) ||
        !MSV_ISFINITE(h)) {
        return MSV_E_NONFINITE;
    }
    if (!(h > MSV_R(0))) {
        return MSV_E_DT;
    }
    for (i = 0; i < n; ++i) {
        failed &= ~(1u << i); /* what is left names no thruster */
    }
    if (failed != 0u) {
        return MSV_E_PARAM;
    }
    failed = failed_in;
    for (i = 0; i < n; ++i) {
        const unsigned off = (failed >> i) & 1u;
        const msv_real db = p->thr_dead_band[i];
        c[i] = ((off != 0u) || (db > MSV_R(0) && MSV_FABS(cmd[i]) <= db)) ? MSV_R(0) : cmd[i];
        /* no dynamics (or failed): the thrust jumps to its command at t0 */
        T0[i] = ((off != 0u) ||
                 (p->thr_time_constant[i] <= MSV_R(0) && p->thr_rate_limit[i] <= MSV_R(0)))
                    ? c[i]
                    : thrust[i];
        sum[i] = MSV_R(0);
    }
    msv_copy(x, eta, 6);
    msv_copy(&x[6], nu, 6);
    for (s = 0; s < n_sub; ++s) {
        const msv_real *d0 = &d[6u * (2u * s)];
        const msv_real *dm = &d[6u * (2u * s + 1u)];
        const msv_real *d1 = &d[6u * (2u * s + 2u)];
        const msv_real *c0 = (current != NULL) ? &current[6u * (2u * s)] : NULL;
        const msv_real *cm = (current != NULL) ? &current[6u * (2u * s + 1u)] : NULL;
        const msv_real *c1 = (current != NULL) ? &current[6u * (2u * s + 2u)] : NULL;
        for (i = 0; i < n; ++i) {
            T1[i] = thruster_next(p, i, T0[i], c[i], h);
            Tm[i] = MSV_R(0.5) * (T0[i] + T1[i]);
            sum[i] += Tm[i];
        }
        st = rk4_substep(p, x, T0, Tm, T1, d0, dm, d1, c0, cm, c1, h);
        if (st != MSV_OK) {
            return st;
        }
        msv_copy(T0, T1, n);
    }
    st = finish_interval(p, x, T0, &d[6u * (2u * n_sub)],
                         (current != NULL) ? &current[6u * (2u * n_sub)] : NULL, eta, nu,
                         w_true, nu_dot);
    if (st != MSV_OK) {
        return st;
    }
    msv_copy(thrust, T0, n);
    if (thrust_mean != NULL) {
        for (i = 0; i < n; ++i) {
            thrust_mean[i] = sum[i] / (msv_real)n_sub;
        }
    }
    return MSV_OK;
}
