/* MPC gains and the wrench form of law (13) (mpc.h). */
#include "test_vehicle.h"

static void test_gains(void)
{
    msv_real k0 = R(-1), k1 = R(-1);
    CHECK_STATUS(msv_mpc_gains(R(2), 0, &k0, &k1), MSV_OK);
    /* k0 = 10 / (3 Tp^2), k1 = 5 / (2 Tp): Tp = 2 -> 0.8333..., 1.25 */
    CHECK_NEAR(k0, 10.0 / 12.0, 4.0 * TEST_EPS);
    CHECK_NEAR(k1, 1.25, 4.0 * TEST_EPS);
    CHECK_STATUS(msv_mpc_gains(R(0.5), 0, &k0, &k1), MSV_OK);
    CHECK_NEAR(k0, 40.0 / 3.0, 16.0 * TEST_EPS * 40.0 / 3.0);
    CHECK_NEAR(k1, 5.0, 16.0 * TEST_EPS * 5.0);
    /* s^2 + k1 s + k0 is Hurwitz and its damping ratio k1 / (2 sqrt(k0)) is the same for
       every Tp: (5/2) / (2 sqrt(10/3)) */
    CHECK_STATUS(msv_mpc_gains(R(7.5), 0, &k0, &k1), MSV_OK);
    CHECK(k0 > R(0) && k1 > R(0));
    CHECK_NEAR((double)k1 / (2.0 * sqrt((double)k0)), 1.25 / sqrt(10.0 / 3.0),
               16.0 * TEST_EPS);

    CHECK_STATUS(msv_mpc_gains(R(0), 0, &k0, &k1), MSV_E_HORIZON);
    CHECK_STATUS(msv_mpc_gains(R(-2), 0, &k0, &k1), MSV_E_HORIZON);
    CHECK_STATUS(msv_mpc_gains(R(NAN), 0, &k0, &k1), MSV_E_NONFINITE);
    CHECK_STATUS(msv_mpc_gains(R(INFINITY), 0, &k0, &k1), MSV_E_NONFINITE);
    CHECK_STATUS(msv_mpc_gains(R(2), 1, &k0, &k1), MSV_E_PARAM);
    CHECK_STATUS(msv_mpc_gains(R(2), 0, NULL, &k1), MSV_E_NULL);
    CHECK_STATUS(msv_mpc_gains(R(2), 0, &k0, NULL), MSV_E_NULL);
}

static void test_wrench(void)
{
    msv_vehicle v;
    msv_real M[6][6];
    double Mh[6][6];
    msv_real a[6] = {R(0.1), R(-0.2), R(0.05), R(0.01), R(-0.02), R(0.03)};
    msv_real n[6] = {R(100), R(-50), R(25), R(10), R(-5), R(2)};
    msv_real w[6] = {R(-30), R(60), R(-90), R(4), R(8), R(-12)};
    msv_real zero[6] = {0, 0, 0, 0, 0, 0};
    msv_real eta[6] = {R(5), R(-3), R(40), 0, 0, 0};
    msv_real tau[6];
    unsigned i, j;
    test_vehicle(&v);
    tv_mass_matrix(Mh);
    CHECK_STATUS(msv_model_mass_matrix(&v, M), MSV_OK);

    /* level attitude, at rest: J = I, J_dot = 0, so tau = M a + n - w */
    CHECK_STATUS(msv_mpc_wrench(M, eta, zero, a, n, w, tau), MSV_OK);
    for (i = 0; i < 6; ++i) {
        double want = (double)n[i] - (double)w[i], scale = fabs(want);
        for (j = 0; j < 6; ++j) {
            want += Mh[i][j] * (double)a[j];
            scale += fabs(Mh[i][j] * (double)a[j]);
        }
        CHECK_NEAR(tau[i], want, 16.0 * TEST_EPS * scale);
    }

    /* heading psi only, at rest: J^-1 = blockdiag(Rz(psi)', I);
       a = e_x in NED -> body acceleration (cos psi, -sin psi, 0) */
    {
        const double psi = 0.7;
        msv_real ax[6] = {R(1), 0, 0, 0, 0, 0};
        double ab[6] = {0, 0, 0, 0, 0, 0};
        ab[0] = cos(psi);
        ab[1] = -sin(psi);
        eta[5] = R(psi);
        CHECK_STATUS(msv_mpc_wrench(M, eta, zero, ax, zero, zero, tau), MSV_OK);
        for (i = 0; i < 6; ++i) {
            double want = 0.0, scale = 0.0;
            for (j = 0; j < 6; ++j) {
                want += Mh[i][j] * ab[j];
                scale += fabs(Mh[i][j]);
            }
            CHECK_NEAR(tau[i], want, 16.0 * TEST_EPS * scale);
        }
    }

    CHECK_STATUS(msv_mpc_wrench(NULL, eta, zero, a, n, w, tau), MSV_E_NULL);
    CHECK_STATUS(msv_mpc_wrench(M, eta, zero, a, n, w, NULL), MSV_E_NULL);
    a[3] = R(NAN);
    CHECK_STATUS(msv_mpc_wrench(M, eta, zero, a, n, w, tau), MSV_E_NONFINITE);
    a[3] = R(0);
    eta[4] = R(TEST_PI / 2.0);
    CHECK_STATUS(msv_mpc_wrench(M, eta, zero, a, n, w, tau), MSV_E_GIMBAL);
}

int main(void)
{
    test_gains();
    test_wrench();
    return check_report("test_mpc");
}
