/* msvctl -- the controller on the navigator's estimate (navctl.h). */
#include "msvctl/navctl.h"
#include "msv_internal.h"

#include <string.h>

msv_status msv_nav_ctrl_input(const msv_nav_out *nav_out, msv_real rejoin_limit,
                              msv_ctrl_input *in)
{
    unsigned j;
    if (nav_out == NULL || in == NULL) {
        return MSV_E_NULL;
    }
    if (!MSV_ISFINITE(rejoin_limit) || rejoin_limit < (msv_real)0) {
        return MSV_E_PARAM;
    }
    if (nav_out->mode == (unsigned)MSV_NAV_MODE_INVALID) {
        return MSV_E_NAV;
    }
    if (nav_out->mode != (unsigned)MSV_NAV_MODE_OK &&
        nav_out->mode != (unsigned)MSV_NAV_MODE_DEGRADED) {
        return MSV_E_PARAM;
    }
    for (j = 0; j < 6u; ++j) {
        in->eta[j] = nav_out->eta[j];
        in->nu[j] = nav_out->nu[j];
    }
    if (nav_out->mode == (unsigned)MSV_NAV_MODE_DEGRADED) {
        /* the estimated NED velocity R(Theta) v of the horizontal axes, from the
         * estimate's attitude (rows 0 and 1 of J) */
        msv_att a;
        const msv_real *const v = nav_out->nu;
        msv_att_eval(nav_out->eta, &a);
        const msv_real xd = a.R[0][0] * v[0] + a.R[0][1] * v[1] + a.R[0][2] * v[2];
        const msv_real yd = a.R[1][0] * v[0] + a.R[1][1] * v[1] + a.R[1][2] * v[2];
        in->eta_r[0] = nav_out->eta[0];
        in->eta_r[1] = nav_out->eta[1];
        in->eta_dot_r[0] = xd;
        in->eta_dot_r[1] = yd;
        /* the plan's acceleration stays: a feedforward the vehicle follows without any
         * feedback of the uncertain horizontal estimate (its turns are flown open loop) */
    } else if (rejoin_limit > (msv_real)0) {
        /* the horizontal reference at most rejoin_limit from the estimate (towards the
         * plan): after a degraded spell, or any large error, the law is pulled back with a
         * bounded error instead of a step that saturates every thruster */
        const msv_real ex = in->eta_r[0] - in->eta[0], ey = in->eta_r[1] - in->eta[1];
        const msv_real d = MSV_SQRT(ex * ex + ey * ey);
        if (d > rejoin_limit) {
            const msv_real f = rejoin_limit / d;
            in->eta_r[0] = in->eta[0] + f * ex;
            in->eta_r[1] = in->eta[1] + f * ey;
        }
    } else {
        /* MSV_NAV_MODE_OK without a rejoin limit (0): the reference stays as given */
    }
    return MSV_OK;
}

msv_status msv_navctl_step(msv_ctrl *c, msv_nav *nav, const msv_nav_meas *meas,
                           msv_real rejoin_limit, msv_ctrl_input *in, msv_ctrl_output *out,
                           msv_nav_out *nav_out)
{
    msv_status st;
    if (c == NULL || out == NULL) {
        return MSV_E_NULL;
    }
    st = msv_nav_step(nav, meas, nav_out);
    if (st == MSV_OK) {
        st = msv_nav_ctrl_input(nav_out, rejoin_limit, in);
    }
    if (st == MSV_OK) {
        return msv_ctrl_step(c, in, out);
    }
    /* the safe output (safe_mode) over this sample, counted as applied: re-prime */
    (void)memset(out, 0, sizeof(*out));
    (void)msv_ctrl_safe_output(c, out->thrust, &out->safe);
    out->status = st;
    return st;
}
