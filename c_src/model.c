/* msvctl -- kinematics and kinetics of the 6-DOF model (letter eq. 1, Fossen 2011). */
#include "msvctl/model.h"
#include "msv_internal.h"

static void zero66(msv_real A[6][6])
{
    unsigned i, j;
    for (i = 0; i < 6; ++i) {
        for (j = 0; j < 6; ++j) {
            A[i][j] = MSV_R(0);
        }
    }
}

/* S(a) placed into A at (r, c): S(a) b = a x b */
static void put_skew(msv_real A[6][6], unsigned r, unsigned c, const msv_real a[3], msv_real sign)
{
    A[r + 0][c + 0] = MSV_R(0);
    A[r + 0][c + 1] = -sign * a[2];
    A[r + 0][c + 2] = sign * a[1];
    A[r + 1][c + 0] = sign * a[2];
    A[r + 1][c + 1] = MSV_R(0);
    A[r + 1][c + 2] = -sign * a[0];
    A[r + 2][c + 0] = -sign * a[1];
    A[r + 2][c + 1] = sign * a[0];
    A[r + 2][c + 2] = MSV_R(0);
}

static void rotation_zyx(const msv_real eta[6], msv_real R[3][3])
{
    const msv_real cph = MSV_COS(eta[3]), sph = MSV_SIN(eta[3]);
    const msv_real cth = MSV_COS(eta[4]), sth = MSV_SIN(eta[4]);
    const msv_real cps = MSV_COS(eta[5]), sps = MSV_SIN(eta[5]);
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

static int gimbal(const msv_real eta[6])
{
    return MSV_FABS(MSV_COS(eta[4])) < MSV_R(MSV_GIMBAL_COS_MIN);
}

msv_status msv_model_J(const msv_real eta[6], msv_real J[6][6])
{
    msv_real R[3][3];
    msv_real cph, sph, cth, tth;
    unsigned i, j;
    if (eta == NULL || J == NULL) {
        return MSV_E_NULL;
    }
    if (!msv_all_finite(eta, 6)) {
        return MSV_E_NONFINITE;
    }
    if (gimbal(eta)) {
        return MSV_E_GIMBAL;
    }
    rotation_zyx(eta, R);
    zero66(J);
    for (i = 0; i < 3; ++i) {
        for (j = 0; j < 3; ++j) {
            J[i][j] = R[i][j];
        }
    }
    cph = MSV_COS(eta[3]);
    sph = MSV_SIN(eta[3]);
    cth = MSV_COS(eta[4]);
    tth = MSV_SIN(eta[4]) / cth;
    J[3][3] = MSV_R(1);
    J[3][4] = sph * tth;
    J[3][5] = cph * tth;
    J[4][4] = cph;
    J[4][5] = -sph;
    J[5][4] = sph / cth;
    J[5][5] = cph / cth;
    return MSV_OK;
}

msv_status msv_model_J_inv(const msv_real eta[6], msv_real Jinv[6][6])
{
    msv_real R[3][3];
    msv_real cph, sph, cth, sth;
    unsigned i, j;
    if (eta == NULL || Jinv == NULL) {
        return MSV_E_NULL;
    }
    if (!msv_all_finite(eta, 6)) {
        return MSV_E_NONFINITE;
    }
    rotation_zyx(eta, R);
    zero66(Jinv);
    for (i = 0; i < 3; ++i) {
        for (j = 0; j < 3; ++j) {
            Jinv[i][j] = R[j][i];
        }
    }
    cph = MSV_COS(eta[3]);
    sph = MSV_SIN(eta[3]);
    cth = MSV_COS(eta[4]);
    sth = MSV_SIN(eta[4]);
    /* T^-1 = [[1,0,-s_th],[0,c_ph,c_th s_ph],[0,-s_ph,c_th c_ph]]: regular everywhere */
    Jinv[3][3] = MSV_R(1);
    Jinv[3][5] = -sth;
    Jinv[4][4] = cph;
    Jinv[4][5] = cth * sph;
    Jinv[5][4] = -sph;
    Jinv[5][5] = cth * cph;
    return MSV_OK;
}

msv_status msv_model_J_dot(const msv_real eta[6], const msv_real nu[6], msv_real Jdot[6][6])
{
    msv_real R[3][3];
    const msv_real *w;
    msv_real cph, sph, cth, sth, tth, c2, phid, thd;
    unsigned i;
    if (eta == NULL || nu == NULL || Jdot == NULL) {
        return MSV_E_NULL;
    }
    if (!msv_all_finite(eta, 6) || !msv_all_finite(nu, 6)) {
        return MSV_E_NONFINITE;
    }
    if (gimbal(eta)) {
        return MSV_E_GIMBAL;
    }
    rotation_zyx(eta, R);
    zero66(Jdot);
    w = &nu[3];
    /* R_dot = R S(omega) */
    for (i = 0; i < 3; ++i) {
        msv_real r0 = R[i][0], r1 = R[i][1], r2 = R[i][2];
        Jdot[i][0] = r1 * w[2] - r2 * w[1];
        Jdot[i][1] = -r0 * w[2] + r2 * w[0];
        Jdot[i][2] = r0 * w[1] - r1 * w[0];
    }
    cph = MSV_COS(eta[3]);
    sph = MSV_SIN(eta[3]);
    cth = MSV_COS(eta[4]);
    sth = MSV_SIN(eta[4]);
    tth = sth / cth;
    c2 = cth * cth;
    /* Euler-angle rates [phi_dot, theta_dot] = first two rows of T omega */
    phid = w[0] + sph * tth * w[1] + cph * tth * w[2];
    thd = cph * w[1] - sph * w[2];
    /* T_dot = dT/dphi phi_dot + dT/dtheta theta_dot */
    Jdot[3][4] = cph * tth * phid + sph / c2 * thd;
    Jdot[3][5] = -sph * tth * phid + cph / c2 * thd;
    Jdot[4][4] = -sph * phid;
    Jdot[4][5] = -cph * phid;
    Jdot[5][4] = cph / cth * phid + sph * sth / c2 * thd;
    Jdot[5][5] = -sph / cth * phid + cph * sth / c2 * thd;
    /* column 3 of T does not depend on the angles: its derivative stays 0 */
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
    for (i = 0; i < v->n_thrusters && i < MSV_MAX_THRUSTERS; ++i) {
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
    for (i = 0; i < 3; ++i) {
        M[i][i] = m;
        for (j = 0; j < 3; ++j) {
            msv_real s2 = MSV_R(0);
            M[i][3 + j] = -mS[i][j];
            M[3 + i][j] = mS[i][j];
            /* I_o = I_g - m S(r_g)^2 (parallel axes) */
            for (k = 0; k < 3; ++k) {
                s2 += mS[i][k] * mS[k][j];
            }
            M[3 + i][3 + j] = veh->inertia_cg[i][j] - s2 / m;
        }
    }
    for (i = 0; i < 6; ++i) {
        for (j = 0; j < 6; ++j) {
            M[i][j] += veh->added_mass[i][j];
        }
    }
    return MSV_OK;
}

msv_status msv_vehicle_check(const msv_vehicle *veh)
{
    msv_real M[6][6], L[6][6];
    msv_real scale = MSV_R(0);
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
    if (!(veh->mass > MSV_R(0)) || veh->weight < MSV_R(0) || veh->buoyancy < MSV_R(0)) {
        return MSV_E_PARAM;
    }
    for (i = 0; i < 6; ++i) {
        if (veh->d_lin[i] < MSV_R(0) || veh->d_quad[i] < MSV_R(0)) {
            return MSV_E_PARAM;
        }
    }
    for (i = 0; i < veh->n_thrusters; ++i) {
        const msv_real *u = veh->thruster_dir[i];
        if (!(MSV_SQRT(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]) > MSV_R(1e-6))) {
            return MSV_E_DIRECTION;
        }
        if (veh->use_limits && (veh->thrust_min[i] > MSV_R(0) || veh->thrust_max[i] < MSV_R(0) ||
                                !(veh->thrust_min[i] < veh->thrust_max[i]))) {
            return MSV_E_LIMITS;
        }
    }
    (void)msv_model_mass_matrix(veh, M);
    for (i = 0; i < 6; ++i) {
        for (j = 0; j < 6; ++j) {
            if (MSV_FABS(M[i][j]) > scale) {
                scale = MSV_FABS(M[i][j]);
            }
        }
    }
    for (i = 0; i < 6; ++i) {
        for (j = i + 1; j < 6; ++j) {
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
    msv_real a[3], b[3];
    unsigned i, k;
    if (M == NULL || nu == NULL || C == NULL) {
        return MSV_E_NULL;
    }
    if (!msv_all_finite(nu, 6) || !msv_all_finite(&M[0][0], 36)) {
        return MSV_E_NONFINITE;
    }
    /* a = M11 nu1 + M12 nu2, b = M21 nu1 + M22 nu2; C = [[0, -S(a)], [-S(a), -S(b)]] */
    for (i = 0; i < 3; ++i) {
        a[i] = MSV_R(0);
        b[i] = MSV_R(0);
        for (k = 0; k < 6; ++k) {
            a[i] += M[i][k] * nu[k];
            b[i] += M[3 + i][k] * nu[k];
        }
    }
    zero66(C);
    put_skew(C, 0, 3, a, MSV_R(-1));
    put_skew(C, 3, 0, a, MSV_R(-1));
    put_skew(C, 3, 3, b, MSV_R(-1));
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
    for (i = 0; i < 6; ++i) {
        D[i][i] = veh->d_lin[i] + veh->d_quad[i] * MSV_FABS(nu[i]);
    }
    return MSV_OK;
}

msv_status msv_model_restoring(const msv_vehicle *veh, const msv_real eta[6], msv_real g[6])
{
    msv_real cph, sph, cth, sth, W, B, dx, dy, dz;
    if (veh == NULL || eta == NULL || g == NULL) {
        return MSV_E_NULL;
    }
    if (!msv_all_finite(eta, 6)) {
        return MSV_E_NONFINITE;
    }
    cph = MSV_COS(eta[3]);
    sph = MSV_SIN(eta[3]);
    cth = MSV_COS(eta[4]);
    sth = MSV_SIN(eta[4]);
    W = veh->weight;
    B = veh->buoyancy;
    dx = veh->r_g[0] * W - veh->r_b[0] * B;
    dy = veh->r_g[1] * W - veh->r_b[1] * B;
    dz = veh->r_g[2] * W - veh->r_b[2] * B;
    g[0] = (W - B) * sth;
    g[1] = -(W - B) * cth * sph;
    g[2] = -(W - B) * cth * cph;
    g[3] = -dy * cth * cph + dz * cth * sph;
    g[4] = dz * sth + dx * cth * cph;
    g[5] = -dx * cth * sph - dy * sth;
    return MSV_OK;
}

msv_status msv_model_residual(const msv_vehicle *veh, msv_real M[6][6],
                              const msv_real eta[6], const msv_real nu[6], msv_real n[6])
{
    msv_real C[6][6], Cn[6], g[6];
    msv_status st;
    unsigned i;
    if (veh == NULL || M == NULL || eta == NULL || nu == NULL || n == NULL) {
        return MSV_E_NULL;
    }
    st = msv_model_coriolis(M, nu, C);
    if (st != MSV_OK) {
        return st;
    }
    st = msv_model_restoring(veh, eta, g);
    if (st != MSV_OK) {
        return st;
    }
    msv_mat6_vec(&C[0][0], nu, Cn);
    for (i = 0; i < 6; ++i) {
        n[i] = Cn[i] + (veh->d_lin[i] + veh->d_quad[i] * MSV_FABS(nu[i])) * nu[i] + g[i];
    }
    return MSV_OK;
}
