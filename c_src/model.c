/* msvctl -- kinematics and kinetics of the 6-DOF model (letter eq. 1, Fossen 2011). */
#include "msvctl/model.h"
#include "msv_internal.h"

static void zero66(msv_real A[6][6])
{
    unsigned i, j;
    for (i = 0; i < 6u; ++i) {
        for (j = 0; j < 6u; ++j) {
            A[i][j] = MSV_R(0);
        }
    }
}

/* S(a) placed into A at (r, c): S(a) b = a x b */
static void put_skew(msv_real A[6][6], unsigned r, unsigned c, const msv_real a[3], msv_real sign)
{
    A[r][c] = MSV_R(0);
    A[r][c + 1u] = -sign * a[2];
    A[r][c + 2u] = sign * a[1];
    A[r + 1u][c] = sign * a[2];
    A[r + 1u][c + 1u] = MSV_R(0);
    A[r + 1u][c + 2u] = -sign * a[0];
    A[r + 2u][c] = -sign * a[1];
    A[r + 2u][c + 1u] = sign * a[0];
    A[r + 2u][c + 2u] = MSV_R(0);
}

void msv_att_eval_ext(const msv_real eta[6], msv_att *a)
{
    msv_att_eval(eta, a);
}

/* the non-zero entries of J_dot: rows 0..2 R S(omega) (3 x 3), rows 3..5 columns 4, 5 of
 * T_dot (column 3 of T is constant) */
static void jdot_entries(const msv_att *a, const msv_real nu[6], msv_real Rd[3][3],
                         msv_real Td[3][2])
{
    const msv_real *w = &nu[3];
    const msv_real cph = a->cph, sph = a->sph, cth = a->cth, sth = a->sth;
    const msv_real c2 = cth * cth;
    msv_real phid, thd;
    unsigned i;
    /* R_dot = R S(omega) */
    for (i = 0; i < 3u; ++i) {
        const msv_real r0 = a->R[i][0], r1 = a->R[i][1], r2 = a->R[i][2];
        Rd[i][0] = r1 * w[2] - r2 * w[1];
        Rd[i][1] = -r0 * w[2] + r2 * w[0];
        Rd[i][2] = r0 * w[1] - r1 * w[0];
    }
    /* Euler-angle rates [phi_dot, theta_dot] = first two rows of T omega */
    phid = w[0] + a->t34 * w[1] + a->t35 * w[2];
    thd = cph * w[1] - sph * w[2];
    /* T_dot = dT/dphi phi_dot + dT/dtheta theta_dot */
    Td[0][0] = a->t35 * phid + sph / c2 * thd;
    Td[0][1] = -a->t34 * phid + cph / c2 * thd;
    Td[1][0] = -sph * phid;
    Td[1][1] = -cph * phid;
    Td[2][0] = a->t55 * phid + sph * sth / c2 * thd;
    Td[2][1] = -a->t54 * phid + cph * sth / c2 * thd;
}

msv_status msv_model_J(const msv_real eta[6], msv_real J[6][6])
{
    msv_att a;
    unsigned i, j;
    if (eta == NULL || J == NULL) {
        return MSV_E_NULL;
    }
    if (!msv_all_finite(eta, 6)) {
        return MSV_E_NONFINITE;
    }
    msv_att_eval(eta, &a);
    if (a.gimbal != 0) {
        return MSV_E_GIMBAL;
    }
    zero66(J);
    for (i = 0; i < 3u; ++i) {
        for (j = 0; j < 3u; ++j) {
            J[i][j] = a.R[i][j];
        }
    }
    J[3][3] = MSV_R(1);
    J[3][4] = a.t34;
    J[3][5] = a.t35;
    J[4][4] = a.cph;
    J[4][5] = -a.sph;
    J[5][4] = a.t54;
    J[5][5] = a.t55;
    return MSV_OK;
}

msv_status msv_model_J_inv(const msv_real eta[6], msv_real Jinv[6][6])
{
    msv_att a;
    unsigned i, j;
    if (eta == NULL || Jinv == NULL) {
        return MSV_E_NULL;
    }
    if (!msv_all_finite(eta, 6)) {
        return MSV_E_NONFINITE;
    }
    msv_att_eval(eta, &a);
    zero66(Jinv);
    for (i = 0; i < 3u; ++i) {
        for (j = 0; j < 3u; ++j) {
            Jinv[i][j] = a.R[j][i];
        }
    }
    /* T^-1 = [[1,0,-s_th],[0,c_ph,c_th s_ph],[0,-s_ph,c_th c_ph]]: regular everywhere */
    Jinv[3][3] = MSV_R(1);
    Jinv[3][5] = -a.sth;
    Jinv[4][4] = a.cph;
    Jinv[4][5] = a.cth * a.sph;
    Jinv[5][4] = -a.sph;
    Jinv[5][5] = a.cth * a.cph;
    return MSV_OK;
}

msv_status msv_model_J_dot(const msv_real eta[6], const msv_real nu[6], msv_real Jdot[6][6])
{
    msv_att a;
    msv_real Rd[3][3], Td[3][2];
    unsigned i, j;
    if (eta == NULL || nu == NULL || Jdot == NULL) {
        return MSV_E_NULL;
    }
    if (!msv_all_finite(eta, 6) || !msv_all_finite(nu, 6)) {
        return MSV_E_NONFINITE;
    }
    msv_att_eval(eta, &a);
    if (a.gimbal != 0) {
        return MSV_E_GIMBAL;
    }
    jdot_entries(&a, nu, Rd, Td);
    zero66(Jdot);
    for (i = 0; i < 3u; ++i) {
        for (j = 0; j < 3u; ++j) {
            Jdot[i][j] = Rd[i][j];
        }
        Jdot[3u + i][4] = Td[i][0];
        Jdot[3u + i][5] = Td[i][1];
    }
    return MSV_OK;
}

static int vehicle_finite(const msv_vehicle *v)
{
    unsigned i;
    if (!MSV_ISFINITE(v->mass) || !MSV_ISFINITE(v->weight) || !MSV_ISFINITE(v->buoyancy)) {
        return 0;
    }
    if (!msv_all_finite(&v->inertia_cg[0][0], 9) || !msv_all_finite(v->r_g, 3) ||
        !msv_all_finite(v->r_b, 3) || !msv_all_finite(&v->added_mass[0][0], 36) ||
        !msv_all_finite(v->d_lin, 6) || !msv_all_finite(v->d_quad, 6)) {
        return 0;
    }
    for (i = 0; i < v->n_thrusters && i < (unsigned)MSV_MAX_THRUSTERS; ++i) {
        if (!msv_all_finite(v->thruster_pos[i], 3) || !msv_all_finite(v->thruster_dir[i], 3)) {
            return 0;
        }
        if (v->use_limits &&
            (!MSV_ISFINITE(v->thrust_min[i]) || !MSV_ISFINITE(v->thrust_max[i]))) {
            return 0;
        }
    }
    return 1;
}

msv_status msv_model_mass_matrix(const msv_vehicle *veh, msv_real M[6][6])
{
    msv_real mS[6][6];
    const msv_real m = veh != NULL ? veh->mass : MSV_R(0);
    unsigned i, j, k;
    if (veh == NULL || M == NULL) {
        return MSV_E_NULL;
    }
    zero66(M);
    zero66(mS);
    put_skew(mS, 0, 0, veh->r_g, m); /* m S(r_g) in the top-left block */
    for (i = 0; i < 3u; ++i) {
        M[i][i] = m;
        for (j = 0; j < 3u; ++j) {
            msv_real s2 = MSV_R(0);
            M[i][3u + j] = -mS[i][j];
            M[3u + i][j] = mS[i][j];
            /* I_o = I_g - m S(r_g)^2 (parallel axes) */
            for (k = 0; k < 3u; ++k) {
                s2 += mS[i][k] * mS[k][j];
            }
            M[3u + i][3u + j] = veh->inertia_cg[i][j] - s2 / m;
        }
    }
    for (i = 0; i < 6u; ++i) {
        for (j = 0; j < 6u; ++j) {
            M[i][j] += veh->added_mass[i][j];
        }
    }
    return MSV_OK;
}

void msv_mass_packed(const msv_vehicle *veh, msv_real P[MSV_SYM6])
{
    msv_real M[6][6];
    (void)msv_model_mass_matrix(veh, M); /* cannot fail: veh is not NULL */
    msv_sym6_pack(&M[0][0], P);
}

/* every x[i] within [lo, hi] (one copy of the range test for every field; the values are
 * finite: vehicle_finite) */
#if defined(__GNUC__)
__attribute__((noinline))
#endif
static int all_in(const msv_real *x, unsigned n, msv_real lo, msv_real hi)
{
    unsigned i;
    for (i = 0; i < n; ++i) {
        if (!(x[i] >= lo && x[i] <= hi)) {
            return 0;
        }
    }
    return 1;
}

msv_status msv_vehicle_check(const msv_vehicle *veh)
{
    const msv_real lmax = MSV_R(MSV_VEHICLE_LENGTH_MAX), imax = MSV_R(MSV_VEHICLE_INERTIA_MAX);
    msv_real M[6][6], L[6][6];
    msv_real scale = MSV_R(0), fmax;
    unsigned i, j;
    if (veh == NULL) {
        return MSV_E_NULL;
    }
    if (veh->n_thrusters < 1u || veh->n_thrusters > (unsigned)MSV_MAX_THRUSTERS) {
        return MSV_E_DIM;
    }
    if (!vehicle_finite(veh)) {
        return MSV_E_NONFINITE;
    }
    fmax = MSV_R(MSV_VEHICLE_FORCE_PER_MASS_MAX) * veh->mass;
    /* the ranges of model.h (and the signs of weight and buoyancy) */
    if (!all_in(&veh->mass, 1u, MSV_R(MSV_VEHICLE_MASS_MIN), MSV_R(MSV_VEHICLE_MASS_MAX)) ||
        !all_in(&veh->weight, 1u, MSV_R(0), fmax) || !all_in(&veh->buoyancy, 1u, MSV_R(0), fmax) ||
        !all_in(veh->r_g, 3u, -lmax, lmax) || !all_in(veh->r_b, 3u, -lmax, lmax) ||
        !all_in(&veh->added_mass[0][0], 36u, -imax, imax)) {
        return MSV_E_PARAM;
    }
    for (i = 0; i < 6u; ++i) {
        if (veh->d_lin[i] < MSV_R(0) || veh->d_quad[i] < MSV_R(0)) {
            return MSV_E_PARAM;
        }
    }
    for (i = 0; i < 3u; ++i) {
        if (!all_in(&veh->inertia_cg[i][i], 1u, MSV_R(MSV_VEHICLE_INERTIA_MIN), imax)) {
            return MSV_E_PARAM;
        }
    }
    for (i = 0; i < veh->n_thrusters; ++i) {
        const msv_real *u = veh->thruster_dir[i];
        if (!all_in(veh->thruster_pos[i], 3u, -lmax, lmax)) {
            return MSV_E_PARAM;
        }
        if (!(MSV_SQRT(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]) > MSV_R(1e-6))) {
            return MSV_E_DIRECTION;
        }
        if (veh->use_limits && (veh->thrust_min[i] > MSV_R(0) || veh->thrust_max[i] < MSV_R(0) ||
                                !(veh->thrust_min[i] < veh->thrust_max[i]))) {
            return MSV_E_LIMITS;
        }
    }
    (void)msv_model_mass_matrix(veh, M);
    for (i = 0; i < 6u; ++i) {
        for (j = 0; j < 6u; ++j) {
            if (MSV_FABS(M[i][j]) > scale) {
                scale = MSV_FABS(M[i][j]);
            }
        }
    }
    for (i = 0; i < 6u; ++i) {
        for (j = i + 1u; j < 6u; ++j) {
            if (MSV_FABS(M[i][j] - M[j][i]) > MSV_R(16) * MSV_EPS * scale) {
                return MSV_E_NOT_SPD;
            }
        }
    }
    if (msv_chol6(&M[0][0], L) != 0) {
        return MSV_E_NOT_SPD;
    }
    return MSV_OK;
}


msv_status msv_model_coriolis(msv_real M[6][6], const msv_real nu[6], msv_real C[6][6])
{
    msv_real ab[6];
    if (M == NULL || nu == NULL || C == NULL) {
        return MSV_E_NULL;
    }
    if (!msv_all_finite(nu, 6) || !msv_all_finite(&M[0][0], 36)) {
        return MSV_E_NONFINITE;
    }
    /* [a; b] = M nu (a = M11 nu1 + M12 nu2, b = M21 nu1 + M22 nu2):
     * C(nu) = [[0, -S(a)], [-S(a), -S(b)]] */
    msv_mat6_vec(&M[0][0], nu, ab);
    zero66(C);
    put_skew(C, 0, 3, &ab[0], MSV_R(-1));
    put_skew(C, 3, 0, &ab[0], MSV_R(-1));
    put_skew(C, 3, 3, &ab[3], MSV_R(-1));
    return MSV_OK;
}

msv_status msv_model_damping(const msv_vehicle *veh, const msv_real nu[6], msv_real D[6][6])
{
    unsigned i;
    if (veh == NULL || nu == NULL || D == NULL) {
        return MSV_E_NULL;
    }
    if (!msv_all_finite(nu, 6)) {
        return MSV_E_NONFINITE;
    }
    zero66(D);
    for (i = 0; i < 6u; ++i) {
        D[i][i] = veh->d_lin[i] + veh->d_quad[i] * MSV_FABS(nu[i]);
    }
    return MSV_OK;
}

void msv_hydro_of(const msv_vehicle *veh, msv_hydro *h)
{
    const msv_real W = veh->weight, B = veh->buoyancy;
    unsigned i;
    for (i = 0; i < 6u; ++i) {
        h->d_lin[i] = veh->d_lin[i];
        h->d_quad[i] = veh->d_quad[i];
    }
    h->w_minus_b = W - B;
    for (i = 0; i < 3u; ++i) {
        h->moment[i] = veh->r_g[i] * W - veh->r_b[i] * B;
    }
}

msv_status msv_model_restoring(const msv_vehicle *veh, const msv_real eta[6], msv_real g[6])
{
    msv_hydro h;
    if (veh == NULL || eta == NULL || g == NULL) {
        return MSV_E_NULL;
    }
    if (!msv_all_finite(eta, 6)) {
        return MSV_E_NONFINITE;
    }
    msv_hydro_of(veh, &h);
    msv_restoring_terms(h.w_minus_b, h.moment, MSV_SIN(eta[3]), MSV_COS(eta[3]), MSV_SIN(eta[4]),
                        MSV_COS(eta[4]), g);
    return MSV_OK;
}

msv_status msv_model_residual(const msv_vehicle *veh, msv_real M[6][6],
                              const msv_real eta[6], const msv_real nu[6], msv_real n[6])
{
    msv_hydro h;
    msv_real res[6], ab[6];
    if (veh == NULL || M == NULL || eta == NULL || nu == NULL || n == NULL) {
        return MSV_E_NULL;
    }
    if (!msv_all_finite(nu, 6) || !msv_all_finite(&M[0][0], 36) || !msv_all_finite(eta, 6)) {
        return MSV_E_NONFINITE;
    }
    msv_hydro_of(veh, &h);
    msv_restoring_terms(h.w_minus_b, h.moment, MSV_SIN(eta[3]), MSV_COS(eta[3]), MSV_SIN(eta[4]),
                        MSV_COS(eta[4]), res);
    msv_mat6_vec(&M[0][0], nu, ab);
    msv_residual_terms(&h, ab, nu, res); /* res: g in, n out (n may be one of the inputs) */
    msv_copy6(n, res);
    return MSV_OK;
}
