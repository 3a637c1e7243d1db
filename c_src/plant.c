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
    memset(&tmp, 0, sizeof tmp); /* padding too: deterministic bytes */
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
    (void)msv_thruster_matrix(truth, tmp.B_t);
    (void)msv_thruster_matrix(nominal, tmp.B_n);
    tmp.initialised = 1;
    *p = tmp;
    return MSV_OK;
}

/* nu_dot of the true plant, and optionally W (see plant.h) */
static msv_status accel(const msv_plant *p, const msv_real eta[6], const msv_real nu[6],
                        const msv_real *T, const msv_real d[6], msv_real nu_dot[6],
                        msv_real *w_true)
{
    msv_real n_t[6], rhs[6], bt[6];
    msv_status st;
    unsigned j;
    st = msv_model_residual(&p->truth, MSV_UNCONST66(p->M_t), eta, nu, n_t);
    if (st != MSV_OK) {
        return st;
    }
    msv_matB_vec(&p->B_t[0][0], p->truth.n_thrusters, T, bt);
    for (j = 0; j < 6; ++j) {
        rhs[j] = bt[j] + d[j] - n_t[j];
    }
    msv_chol6_solve(&p->M_t_chol[0][0], rhs, nu_dot);
    if (w_true != NULL) {
        msv_real n_n[6], bn[6], dM[6][6], dMa[6];
        unsigned i;
        st = msv_model_residual(&p->nominal, MSV_UNCONST66(p->M_n), eta, nu, n_n);
        if (st != MSV_OK) {
            return st;
        }
        msv_matB_vec(&p->B_n[0][0], p->truth.n_thrusters, T, bn);
        for (i = 0; i < 6; ++i) {
            for (j = 0; j < 6; ++j) {
                dM[i][j] = p->M_t[i][j] - p->M_n[i][j];
            }
        }
        msv_mat6_vec(&dM[0][0], nu_dot, dMa);
        for (j = 0; j < 6; ++j) {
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
                           const msv_real *thrust, const msv_real d[6], msv_real nu_dot[6],
                           msv_real w_true[6])
{
    msv_status st = check_call(p, eta, nu, thrust, d, 6u);
    if (st != MSV_OK) {
        return st;
    }
    if (nu_dot == NULL) {
        return MSV_E_NULL;
    }
    return accel(p, eta, nu, thrust, d, nu_dot, w_true);
}

/* x_dot = [J(eta) nu ; nu_dot] */
static msv_status deriv(const msv_plant *p, const msv_real x[12], const msv_real *T, const msv_real *d,
                        msv_real dx[12], msv_real *w_true)
{
    msv_real J[6][6];
    msv_status st = msv_model_J(x, J);
    if (st != MSV_OK) {
        return st;
    }
    msv_mat6_vec(&J[0][0], &x[6], dx);
    return accel(p, x, &x[6], T, d, &dx[6], w_true);
}

msv_status msv_plant_step(const msv_plant *p, msv_real eta[6], msv_real nu[6],
                          const msv_real *thrust, const msv_real *d, unsigned n_sub,
                          msv_real h, msv_real w_true[6], msv_real nu_dot[6])
{
    msv_real x[12], k1[12], k2[12], k3[12], k4[12], xt[12], w[6];
    msv_status st;
    unsigned s, j;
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
        st = deriv(p, x, thrust, d0, k1, NULL);
        if (st != MSV_OK) {
            return st;
        }
        for (j = 0; j < 12; ++j) {
            xt[j] = x[j] + MSV_R(0.5) * h * k1[j];
        }
        st = deriv(p, xt, thrust, dm, k2, NULL);
        if (st != MSV_OK) {
            return st;
        }
        for (j = 0; j < 12; ++j) {
            xt[j] = x[j] + MSV_R(0.5) * h * k2[j];
        }
        st = deriv(p, xt, thrust, dm, k3, NULL);
        if (st != MSV_OK) {
            return st;
        }
        for (j = 0; j < 12; ++j) {
            xt[j] = x[j] + h * k3[j];
        }
        st = deriv(p, xt, thrust, d1, k4, NULL);
        if (st != MSV_OK) {
            return st;
        }
        for (j = 0; j < 12; ++j) {
            x[j] += h / MSV_R(6) * (k1[j] + MSV_R(2) * k2[j] + MSV_R(2) * k3[j] + k4[j]);
        }
    }
    if (!msv_all_finite(x, 12)) {
        return MSV_E_NONFINITE;
    }
    /* W and the acceleration at the end state */
    st = deriv(p, x, thrust, &d[6u * (2u * n_sub)], k1, w);
    if (st != MSV_OK) {
        return st;
    }
    msv_copy(eta, x, 6);
    msv_copy(nu, &x[6], 6);
    if (w_true != NULL) {
        msv_copy(w_true, w, 6);
    }
    if (nu_dot != NULL) {
        msv_copy(nu_dot, &k1[6], 6);
    }
    return MSV_OK;
}
