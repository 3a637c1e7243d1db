/* Discrete NDOB (ndob.h): W_hat_k = phi W_hat_{k-1} + (1 - phi) r_k. */
#include "test_vehicle.h"

static void test_init_errors(void)
{
    msv_ndob o;
    msv_real bw[6] = {R(70), R(70), R(70), R(70), R(70), R(70)};
    CHECK_STATUS(msv_ndob_init(NULL, bw, R(0.05)), MSV_E_NULL);
    CHECK_STATUS(msv_ndob_init(&o, NULL, R(0.05)), MSV_E_NULL);
    CHECK_STATUS(msv_ndob_init(&o, bw, R(0)), MSV_E_DT);
    CHECK_STATUS(msv_ndob_init(&o, bw, R(-0.05)), MSV_E_DT);
    bw[3] = R(0);
    CHECK_STATUS(msv_ndob_init(&o, bw, R(0.05)), MSV_E_BANDWIDTH);
    bw[3] = R(-1);
    CHECK_STATUS(msv_ndob_init(&o, bw, R(0.05)), MSV_E_BANDWIDTH);
    bw[3] = R(NAN);
    CHECK_STATUS(msv_ndob_init(&o, bw, R(0.05)), MSV_E_NONFINITE);
    bw[3] = R(70);
    CHECK_STATUS(msv_ndob_init(&o, bw, R(NAN)), MSV_E_NONFINITE);
    CHECK_STATUS(msv_ndob_init(&o, bw, R(0.05)), MSV_OK);
    {
        unsigned i;
        for (i = 0; i < 6; ++i) {
            CHECK_NEAR(o.phi[i], exp(-70.0 * 0.05), 4.0 * TEST_EPS);
        }
    }
}

/* Constant disturbance W, vehicle held at rest (nu = 0, n = 0) by the applied wrench
 * tau = -W: each residual is r = -tau = W, so W_hat_k = (1 - phi^(k-1)) W exactly. */
static void test_step_response(void)
{
    msv_vehicle v;
    msv_real M[6][6];
    msv_ndob o;
    const double h = 0.05;
    msv_real bw[6] = {R(1), R(2), R(5), R(10), R(20), R(70)};
    msv_real W[6] = {R(500), R(-250), R(1000), R(40), R(-80), R(120)};
    msv_real tau[6], zero[6] = {0, 0, 0, 0, 0, 0}, w_hat[6];
    unsigned i, k;
    test_vehicle(&v);
    CHECK_STATUS(msv_model_mass_matrix(&v, M), MSV_OK);
    for (i = 0; i < 6; ++i) {
        tau[i] = R(-(double)W[i]);
    }
    CHECK_STATUS(msv_ndob_init(&o, bw, R(h)), MSV_OK);
    for (k = 1; k <= 40; ++k) {
        msv_ndob before = o;
        CHECK_STATUS(msv_ndob_estimate(&o, M, zero, w_hat), MSV_OK);
        /* estimate() does not change the observer */
        CHECK(memcmp(&before, &o, sizeof o) == 0);
        for (i = 0; i < 6; ++i) {
            const double phi = exp(-(double)bw[i] * h);
            const double want = (1.0 - pow(phi, (double)(k - 1))) * (double)W[i];
            CHECK_NEAR(w_hat[i], want, 64.0 * TEST_EPS * fabs((double)W[i]));
        }
        CHECK_STATUS(msv_ndob_commit(&o, M, zero, zero, tau), MSV_OK);
    }
    /* reset clears the estimate: the next estimate is 0 again */
    CHECK_STATUS(msv_ndob_reset(&o), MSV_OK);
    CHECK_STATUS(msv_ndob_estimate(&o, M, zero, w_hat), MSV_OK);
    for (i = 0; i < 6; ++i) {
        CHECK(w_hat[i] == R(0));
    }
}

/* One step with a velocity change: r = M (nu_1 - nu_0) / h + n_0 - tau_0. */
static void test_residual_terms(void)
{
    msv_vehicle v;
    msv_real M[6][6];
    double Mh[6][6];
    msv_ndob o;
    const double h = 0.1, lam = 3.0, phi = exp(-lam * h);
    msv_real bw[6];
    msv_real nu0[6] = {R(0.5), R(-0.2), R(0.1), R(0.01), R(-0.02), R(0.03)};
    msv_real nu1[6] = {R(0.52), R(-0.19), R(0.08), R(0.012), R(-0.018), R(0.025)};
    msv_real n0[6] = {R(300), R(-120), R(80), R(15), R(-9), R(4)};
    msv_real tau0[6] = {R(250), R(-100), R(60), R(12), R(-7), R(5)};
    msv_real w_hat[6];
    unsigned i, j;
    for (i = 0; i < 6; ++i) {
        bw[i] = R(lam);
    }
    test_vehicle(&v);
    tv_mass_matrix(Mh);
    CHECK_STATUS(msv_model_mass_matrix(&v, M), MSV_OK);
    CHECK_STATUS(msv_ndob_init(&o, bw, R(h)), MSV_OK);
    CHECK_STATUS(msv_ndob_estimate(&o, M, nu0, w_hat), MSV_OK);
    CHECK_STATUS(msv_ndob_commit(&o, M, nu0, n0, tau0), MSV_OK);
    CHECK_STATUS(msv_ndob_estimate(&o, M, nu1, w_hat), MSV_OK);
    for (i = 0; i < 6; ++i) {
        double r = (double)n0[i] - (double)tau0[i], scale = fabs(r);
        for (j = 0; j < 6; ++j) {
            const double dv = ((double)nu1[j] - (double)nu0[j]) / h;
            r += Mh[i][j] * dv;
            scale += fabs(Mh[i][j] * (double)nu1[j] / h);
        }
        /* nu1 - nu0 loses digits in float: the tolerance follows |M nu / h| */
        CHECK_NEAR(w_hat[i], (1.0 - phi) * r, 64.0 * TEST_EPS * scale);
    }
    CHECK_STATUS(msv_ndob_estimate(&o, M, NULL, w_hat), MSV_E_NULL);
    nu1[1] = R(INFINITY);
    CHECK_STATUS(msv_ndob_estimate(&o, M, nu1, w_hat), MSV_E_NONFINITE);
    {
        msv_ndob z;
        memset(&z, 0, sizeof z);
        CHECK_STATUS(msv_ndob_estimate(&z, M, nu0, w_hat), MSV_E_NOT_INIT);
    }
}

/* commit of a sample whose M nu overflows: refused even when the estimate is held (the
 * observer not primed: W_hat stays 0 and finite), because M nu is what the next
 * difference starts from; the observer is unchanged */
static void test_commit_overflow(void)
{
    const double big = sizeof(msv_real) == sizeof(float) ? (double)FLT_MAX : DBL_MAX;
    msv_real M[6][6], bw[6], nu[6], z[6], w_hat[6];
    msv_ndob o, before;
    unsigned i, j;
    for (i = 0; i < 6; ++i) {
        bw[i] = R(2);
        z[i] = R(0);
        nu[i] = R(0.75 * big);
        for (j = 0; j < 6; ++j) {
            M[i][j] = (i == j) ? R(4) : R(0);
        }
    }
    CHECK_STATUS(msv_ndob_init(&o, bw, R(0.05)), MSV_OK);
    before = o;
    CHECK_STATUS(msv_ndob_commit(&o, M, nu, z, z), MSV_E_NONFINITE); /* 4 * 0.75 MAX */
    CHECK(memcmp(&before, &o, sizeof o) == 0);
    CHECK_STATUS(msv_ndob_estimate(&o, M, nu, w_hat), MSV_OK);
    CHECK(test_maxabs(w_hat, 6) == 0.0); /* held (not primed): finite */
    /* a primed observer: the difference overflows as well */
    CHECK_STATUS(msv_ndob_commit(&o, M, z, z, z), MSV_OK);
    CHECK(o.primed == 1);
    before = o;
    CHECK_STATUS(msv_ndob_commit(&o, M, nu, z, z), MSV_E_NONFINITE);
    CHECK(memcmp(&before, &o, sizeof o) == 0);
}

int main(void)
{
    test_init_errors();
    test_commit_overflow();
    test_step_response();
    test_residual_terms();
    return check_report("test_ndob");
}
