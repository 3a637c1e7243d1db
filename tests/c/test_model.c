/* Kinematics and kinetics (model.h) against hand-computed values. */
#include "test_vehicle.h"

/* |A B - I|_max for 6x6 products, in double */
static double prod_minus_identity(msv_real A[6][6], msv_real B[6][6])
{
    double worst = 0.0;
    unsigned i, j, k;
    for (i = 0; i < 6; ++i) {
        for (j = 0; j < 6; ++j) {
            double s = 0.0;
            for (k = 0; k < 6; ++k) {
                s += (double)A[i][k] * (double)B[k][j];
            }
            s -= (i == j) ? 1.0 : 0.0;
            if (fabs(s) > worst) {
                worst = fabs(s);
            }
        }
    }
    return worst;
}

static void test_J_identity_at_zero(void)
{
    msv_real eta[6] = {0, 0, 0, 0, 0, 0};
    msv_real J[6][6];
    unsigned i, j;
    CHECK_STATUS(msv_model_J(eta, J), MSV_OK);
    for (i = 0; i < 6; ++i) {
        for (j = 0; j < 6; ++j) {
            CHECK(J[i][j] == R(i == j ? 1 : 0));
        }
    }
    /* position does not enter J */
    eta[0] = R(12.5);
    eta[1] = R(-3);
    eta[2] = R(700);
    CHECK_STATUS(msv_model_J(eta, J), MSV_OK);
    for (i = 0; i < 6; ++i) {
        for (j = 0; j < 6; ++j) {
            CHECK(J[i][j] == R(i == j ? 1 : 0));
        }
    }
}

static void test_J_yaw_only(void)
{
    /* psi = pi/6 only: R = Rz(psi), T = I */
    const double psi = TEST_PI / 6.0;
    msv_real eta[6] = {0, 0, 0, 0, 0, 0};
    msv_real J[6][6];
    const double tol = 4.0 * TEST_EPS;
    eta[5] = R(psi);
    CHECK_STATUS(msv_model_J(eta, J), MSV_OK);
    CHECK_NEAR(J[0][0], cos(psi), tol);
    CHECK_NEAR(J[0][1], -sin(psi), tol);
    CHECK_NEAR(J[1][0], sin(psi), tol);
    CHECK_NEAR(J[1][1], cos(psi), tol);
    CHECK_NEAR(J[2][2], 1.0, tol);
    CHECK_NEAR(J[3][3], 1.0, tol);
    CHECK_NEAR(J[4][4], 1.0, tol);
    CHECK_NEAR(J[5][5], 1.0, tol);
    CHECK_NEAR(J[0][3], 0.0, tol);
    CHECK_NEAR(J[3][0], 0.0, tol);
}

static void test_J_orthogonal_and_inverse(void)
{
    test_rng g = {12345u};
    int trial;
    for (trial = 0; trial < 200; ++trial) {
        msv_real eta[6], J[6][6], Jinv[6][6], Rm[6][6];
        double det;
        unsigned i, j, k;
        test_fill(&g, eta, 3, -100.0, 100.0);
        eta[3] = R(test_uniform(&g, -TEST_PI, TEST_PI));
        eta[4] = R(test_uniform(&g, -1.4, 1.4)); /* |theta| < 80 deg */
        eta[5] = R(test_uniform(&g, -TEST_PI, TEST_PI));
        CHECK_STATUS(msv_model_J(eta, J), MSV_OK);
        CHECK_STATUS(msv_model_J_inv(eta, Jinv), MSV_OK);
        /* R' R = I: put R' in a 6x6 with identity below so the product helper applies */
        for (i = 0; i < 6; ++i) {
            for (j = 0; j < 6; ++j) {
                Rm[i][j] = R(i == j ? 1 : 0);
            }
        }
        for (i = 0; i < 3; ++i) {
            for (j = 0; j < 3; ++j) {
                Rm[i][j] = J[j][i];
            }
        }
        {
            msv_real Jr[6][6];
            for (i = 0; i < 6; ++i) {
                for (j = 0; j < 6; ++j) {
                    Jr[i][j] = (i < 3 && j < 3) ? J[i][j] : R(i == j ? 1 : 0);
                }
            }
            CHECK(prod_minus_identity(Rm, Jr) <= 16.0 * TEST_EPS);
        }
        det = (double)J[0][0] * ((double)J[1][1] * J[2][2] - (double)J[1][2] * J[2][1]) -
              (double)J[0][1] * ((double)J[1][0] * J[2][2] - (double)J[1][2] * J[2][0]) +
              (double)J[0][2] * ((double)J[1][0] * J[2][1] - (double)J[1][1] * J[2][0]);
        CHECK_NEAR(det, 1.0, 16.0 * TEST_EPS);
        /* J^-1 J = I; T has entries up to 1/cos(80 deg) ~ 5.8 */
        CHECK(prod_minus_identity(Jinv, J) <= 64.0 * TEST_EPS);
        CHECK(prod_minus_identity(J, Jinv) <= 64.0 * TEST_EPS);
        /* off-diagonal blocks are zero */
        for (i = 0; i < 3; ++i) {
            for (k = 3; k < 6; ++k) {
                CHECK(J[i][k] == R(0) && J[k][i] == R(0));
            }
        }
    }
}

static void test_gimbal(void)
{
    msv_real eta[6] = {0, 0, 0, R(0.2), R(TEST_PI / 2.0), R(0.3)};
    msv_real nu[6] = {R(1), 0, 0, R(0.1), R(0.1), 0};
    msv_real J[6][6], Jd[6][6], Ji[6][6];
    CHECK_STATUS(msv_model_J(eta, J), MSV_E_GIMBAL);
    CHECK_STATUS(msv_model_J_dot(eta, nu, Jd), MSV_E_GIMBAL);
    /* the inverse is regular at theta = pi/2 */
    CHECK_STATUS(msv_model_J_inv(eta, Ji), MSV_OK);
    CHECK_NEAR(Ji[3][5], -1.0, 4.0 * TEST_EPS); /* -sin(theta) */
    eta[4] = R(-TEST_PI / 2.0);
    CHECK_STATUS(msv_model_J(eta, J), MSV_E_GIMBAL);
    /* 1 degree away is fine */
    eta[4] = R(TEST_PI / 2.0 - TEST_PI / 180.0);
    CHECK_STATUS(msv_model_J(eta, J), MSV_OK);
}

static void test_J_dot_finite_difference(void)
{
    /* J_dot = dJ/dt along eta_dot = J nu: central difference in double-step of eta */
    test_rng g = {777u};
    int trial;
    const double h = sizeof(msv_real) == sizeof(float) ? 1e-2 : 1e-5;
    for (trial = 0; trial < 20; ++trial) {
        msv_real eta[6], nu[6], J[6][6], Jd[6][6], Jp[6][6], Jm[6][6], ep[6], em[6];
        double eta_dot[6], worst = 0.0;
        unsigned i, j;
        test_fill(&g, eta, 6, -1.0, 1.0);
        test_fill(&g, nu, 6, -1.0, 1.0);
        CHECK_STATUS(msv_model_J(eta, J), MSV_OK);
        CHECK_STATUS(msv_model_J_dot(eta, nu, Jd), MSV_OK);
        for (i = 0; i < 6; ++i) {
            eta_dot[i] = 0.0;
            for (j = 0; j < 6; ++j) {
                eta_dot[i] += (double)J[i][j] * (double)nu[j];
            }
        }
        for (i = 0; i < 6; ++i) {
            ep[i] = R((double)eta[i] + h * eta_dot[i]);
            em[i] = R((double)eta[i] - h * eta_dot[i]);
        }
        CHECK_STATUS(msv_model_J(ep, Jp), MSV_OK);
        CHECK_STATUS(msv_model_J(em, Jm), MSV_OK);
        for (i = 0; i < 6; ++i) {
            for (j = 0; j < 6; ++j) {
                double fd = ((double)Jp[i][j] - (double)Jm[i][j]) / (2.0 * h);
                if (fabs(fd - (double)Jd[i][j]) > worst) {
                    worst = fabs(fd - (double)Jd[i][j]);
                }
            }
        }
        /* central difference error O(h^2 |J'''|) + rounding O(eps / h); |eta| <= 1 rad */
        CHECK(worst <= 50.0 * h * h + 50.0 * TEST_EPS / h);
    }
}

static void test_mass_matrix(void)
{
    msv_vehicle v;
    msv_real M[6][6];
    double Mh[6][6];
    unsigned i, j;
    test_vehicle(&v);
    tv_mass_matrix(Mh);
    CHECK_STATUS(msv_model_mass_matrix(&v, M), MSV_OK);
    for (i = 0; i < 6; ++i) {
        for (j = 0; j < 6; ++j) {
            CHECK_NEAR(M[i][j], Mh[i][j], 4.0 * TEST_EPS * fabs(Mh[i][j]));
            CHECK(M[i][j] == M[j][i]);
        }
    }
    CHECK_STATUS(msv_vehicle_check(&v), MSV_OK);
    CHECK_STATUS(msv_model_mass_matrix(NULL, M), MSV_E_NULL);
    CHECK_STATUS(msv_model_mass_matrix(&v, NULL), MSV_E_NULL);
}

static void test_vehicle_check(void)
{
    msv_vehicle v;
    test_vehicle(&v);
    CHECK_STATUS(msv_vehicle_check(NULL), MSV_E_NULL);
    v.n_thrusters = 0;
    CHECK_STATUS(msv_vehicle_check(&v), MSV_E_DIM);
    v.n_thrusters = MSV_MAX_THRUSTERS + 1;
    CHECK_STATUS(msv_vehicle_check(&v), MSV_E_DIM);
    test_vehicle(&v);
    v.d_quad[3] = R(NAN);
    CHECK_STATUS(msv_vehicle_check(&v), MSV_E_NONFINITE);
    test_vehicle(&v);
    v.added_mass[2][2] = R(-2.0 * TV_MASS); /* M33 < 0 */
    CHECK_STATUS(msv_vehicle_check(&v), MSV_E_NOT_SPD);
    test_vehicle(&v);
    v.added_mass[0][1] = R(1000); /* M not symmetric */
    CHECK_STATUS(msv_vehicle_check(&v), MSV_E_NOT_SPD);
    test_vehicle(&v);
    v.thruster_dir[6][0] = v.thruster_dir[6][1] = v.thruster_dir[6][2] = R(0);
    CHECK_STATUS(msv_vehicle_check(&v), MSV_E_DIRECTION);
    test_vehicle(&v);
    v.use_limits = 1;
    CHECK_STATUS(msv_vehicle_check(&v), MSV_OK);
    v.thrust_min[2] = R(10); /* min > 0 */
    CHECK_STATUS(msv_vehicle_check(&v), MSV_E_LIMITS);
}

static void test_coriolis_skew(void)
{
    msv_vehicle v;
    msv_real M[6][6];
    test_rng g = {4242u};
    int trial;
    test_vehicle(&v);
    CHECK_STATUS(msv_model_mass_matrix(&v, M), MSV_OK);
    for (trial = 0; trial < 100; ++trial) {
        msv_real nu[6], C[6][6];
        double q = 0.0, scale;
        unsigned i, j;
        test_fill(&g, nu, 6, -2.0, 2.0);
        CHECK_STATUS(msv_model_coriolis(M, nu, C), MSV_OK);
        scale = test_maxabs(&C[0][0], 36) * 36.0 * test_maxabs(nu, 6) * test_maxabs(nu, 6);
        for (i = 0; i < 6; ++i) {
            for (j = 0; j < 6; ++j) {
                q += (double)nu[i] * (double)C[i][j] * (double)nu[j];
                /* the parametrisation is skew-symmetric as a matrix */
                CHECK(C[i][j] == -C[j][i]);
            }
        }
        CHECK(fabs(q) <= 4.0 * TEST_EPS * scale);
    }
    {
        /* a = M11 nu1 for a pure surge: C nu = [0; -a x nu1 - b x nu2] = [0, 0, 0, 0, ...] */
        msv_real nu[6] = {R(1.5), 0, 0, 0, 0, 0};
        msv_real C[6][6];
        double Mh[6][6], a0, b1;
        tv_mass_matrix(Mh);
        a0 = Mh[0][0] * 1.5; /* a = (a0, 0, 0) */
        b1 = Mh[4][0] * 1.5; /* b = (0, m zg u, 0) */
        CHECK_STATUS(msv_model_coriolis(M, nu, C), MSV_OK);
        /* C[0:3][3:6] = -S(a): entry (1, 5) = a0, (2, 4) = -a0 */
        CHECK_NEAR(C[1][5], a0, 4.0 * TEST_EPS * a0);
        CHECK_NEAR(C[2][4], -a0, 4.0 * TEST_EPS * a0);
        /* C[3:6][3:6] = -S(b): entry (3, 5) = -b1, (5, 3) = b1 */
        CHECK_NEAR(C[3][5], -b1, 4.0 * TEST_EPS * fabs(b1));
        CHECK_NEAR(C[5][3], b1, 4.0 * TEST_EPS * fabs(b1));
    }
    {
        msv_real nu[6] = {0, 0, 0, 0, 0, 0}, C[6][6];
        CHECK_STATUS(msv_model_coriolis(NULL, nu, C), MSV_E_NULL);
        nu[2] = R(INFINITY);
        CHECK_STATUS(msv_model_coriolis(M, nu, C), MSV_E_NONFINITE);
    }
}

static void test_damping_restoring_residual(void)
{
    msv_vehicle v;
    msv_real M[6][6], D[6][6], gvec[6], n[6];
    msv_real nu[6] = {R(0.5), R(-1), R(0.25), R(-0.1), R(0.2), R(-0.3)};
    msv_real eta0[6] = {R(1), R(2), R(3), 0, 0, R(1)};
    msv_real eta[6] = {0, 0, 0, R(0.1), R(-0.2), R(0.3)};
    const double W = TV_MASS * TV_G;
    unsigned i, j;
    test_vehicle(&v);
    CHECK_STATUS(msv_model_mass_matrix(&v, M), MSV_OK);
    CHECK_STATUS(msv_model_damping(&v, nu, D), MSV_OK);
    for (i = 0; i < 6; ++i) {
        for (j = 0; j < 6; ++j) {
            double want = (i == j) ? tv_dlin[i] + tv_dquad[i] * fabs((double)nu[i]) : 0.0;
            CHECK_NEAR(D[i][j], want, 4.0 * TEST_EPS * fabs(want));
        }
    }
    /* neutral, level: no restoring force whatever the position and heading */
    CHECK_STATUS(msv_model_restoring(&v, eta0, gvec), MSV_OK);
    for (i = 0; i < 6; ++i) {
        CHECK(gvec[i] == R(0));
    }
    /* heeled and trimmed: only the righting moments (zg W) remain (Fossen 4.6, W = B) */
    CHECK_STATUS(msv_model_restoring(&v, eta, gvec), MSV_OK);
    {
        const double ph = (double)eta[3], th = (double)eta[4], zgW = TV_ZG * W;
        const double tol = 16.0 * TEST_EPS * zgW;
        CHECK_NEAR(gvec[0], 0.0, tol);
        CHECK_NEAR(gvec[1], 0.0, tol);
        CHECK_NEAR(gvec[2], 0.0, tol);
        CHECK_NEAR(gvec[3], zgW * cos(th) * sin(ph), tol);
        CHECK_NEAR(gvec[4], zgW * sin(th), tol);
        CHECK_NEAR(gvec[5], 0.0, tol);
    }
    /* heavy by dW: heave force -(W - B) cos(th) cos(ph) */
    v.weight = R(W + 1000.0);
    CHECK_STATUS(msv_model_restoring(&v, eta, gvec), MSV_OK);
    {
        const double ph = (double)eta[3], th = (double)eta[4];
        const double tol = 16.0 * TEST_EPS * W;
        CHECK_NEAR(gvec[0], 1000.0 * sin(th), tol);
        CHECK_NEAR(gvec[1], -1000.0 * cos(th) * sin(ph), tol);
        CHECK_NEAR(gvec[2], -1000.0 * cos(th) * cos(ph), tol);
    }
    v.weight = R(W);
    /* residual at rest = g; with nu: C nu + D nu + g, and nu' (C nu) = 0 so
       nu' n = nu' D nu + nu' g */
    {
        msv_real zero[6] = {0, 0, 0, 0, 0, 0};
        CHECK_STATUS(msv_model_restoring(&v, eta, gvec), MSV_OK);
        CHECK_STATUS(msv_model_residual(&v, M, eta, zero, n), MSV_OK);
        for (i = 0; i < 6; ++i) {
            CHECK_NEAR(n[i], gvec[i], 4.0 * TEST_EPS * TV_ZG * W);
        }
        CHECK_STATUS(msv_model_residual(&v, M, eta, nu, n), MSV_OK);
        {
            double pn = 0.0, pd = 0.0, scale = 0.0;
            for (i = 0; i < 6; ++i) {
                pn += (double)nu[i] * (double)n[i];
                pd += (double)nu[i] * (double)D[i][i] * (double)nu[i] +
                      (double)nu[i] * (double)gvec[i];
                scale += fabs((double)nu[i] * (double)n[i]);
            }
            CHECK_NEAR(pn, pd, 64.0 * TEST_EPS * (scale + 1e5));
        }
        CHECK_STATUS(msv_model_residual(NULL, M, eta, nu, n), MSV_E_NULL);
        nu[0] = R(NAN);
        CHECK_STATUS(msv_model_residual(&v, M, eta, nu, n), MSV_E_NONFINITE);
    }
}

/* the unit in the last place of msv_real at |v| (the spacing above it) */
static double ulp_at(double v)
{
    if (sizeof(msv_real) == sizeof(float)) {
        const float f = (float)fabs(v);
        return (double)(nextafterf(f, INFINITY) - f);
    }
    return nextafter(fabs(v), (double)INFINITY) - fabs(v);
}

/* The attitude's sines and cosines (msv_att_eval, msv_sincos: the library's own reduction
 * and polynomials in float, |x| <= 1024 rad; libm beyond) against double-precision libm,
 * through J(eta) at pitch 0 (J[2][1] = cos(theta) sin(phi) = sin(phi), J[2][2] = cos(phi)
 * exactly): within 2 units in the last place of msv_real, on angles near every multiple of
 * pi/2 up to 1024 rad (where the reduction cancels most), at random, and beyond 1024 rad. */
static void test_attitude_sines_within_two_ulp(void)
{
    test_rng g = {99u};
    double worst = 0.0;
    unsigned n = 0u;
    int k;
    for (k = -660; k <= 660; ++k) {
        int j;
        for (j = 0; j < 24; ++j) {
            const double off = (j < 8) ? (double)(j - 4) * 1e-7 : test_uniform(&g, -0.8, 0.8);
            msv_real eta[6] = {0, 0, 0, 0, 0, 0};
            msv_real J[6][6];
            double x, es, ec;
            eta[3] = (msv_real)((double)k * (TEST_PI / 2.0) + off);
            if (k == 660 && j == 23) {
                eta[3] = R(5000.25); /* beyond the polynomials' range: libm */
            }
            x = (double)eta[3];
            CHECK_STATUS(msv_model_J(eta, J), MSV_OK);
            es = fabs((double)J[2][1] - sin(x)) / ulp_at(sin(x));
            ec = fabs((double)J[2][2] - cos(x)) / ulp_at(cos(x));
            worst = (es > worst) ? es : worst;
            worst = (ec > worst) ? ec : worst;
            ++n;
        }
    }
    printf("attitude sines: %u angles, worst %.2f ulp\n", n, worst);
    CHECK(worst <= 2.0);
}

int main(void)
{
    test_J_identity_at_zero();
    test_J_yaw_only();
    test_J_orthogonal_and_inverse();
    test_gimbal();
    test_J_dot_finite_difference();
    test_mass_matrix();
    test_vehicle_check();
    test_coriolis_skew();
    test_damping_restoring_residual();
    test_attitude_sines_within_two_ulp();
    return check_report("test_model");
}
