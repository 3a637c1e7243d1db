/*
 * msvctl -- the controller on the navigator's estimate (issue 21; docs/navigation.md,
 * "The controller on the estimate").
 *
 * Per control sample: msv_nav_step (nav.h) gives the estimate and its mode; then
 *   MSV_NAV_MODE_OK:       the controller steps on the estimate (eta, nu);
 *   MSV_NAV_MODE_DEGRADED: the horizontal position is too uncertain to track: depth and
 *                          attitude are held and the horizontal reference is released
 *                          (x and y follow the estimate, their rate the estimated NED
 *                          velocity, their acceleration 0: the law commands nothing
 *                          horizontally beyond what the observer compensates), status MSV_OK;
 *   MSV_NAV_MODE_INVALID:  the safe output (zero thrust), status MSV_E_NAV, the controller
 *                          marked for re-prime as after a failed step.
 * The letter's direct mode (msv_ctrl_step on the measured pose) stays available.
 *
 * Stack: msv_navctl_step calls msv_nav_step and then msv_ctrl_step in sequence, so its
 * stack is its own small frame plus the larger of the two. A firmware that must hold the
 * pair to the controller's own bound calls msv_nav_step, msv_nav_ctrl_input and
 * msv_ctrl_step (or msv_ctrl_safe_output on MSV_E_NAV) itself, from its loop: that is all
 * msv_navctl_step does.
 */
#ifndef MSVCTL_NAVCTL_H
#define MSVCTL_NAVCTL_H

#include "msvctl/ctrl.h"
#include "msvctl/nav.h"

#ifdef __cplusplus
extern "C" {
#endif

/** The controller's input from the navigator's output: in->eta and in->nu become the
 *  estimate; in DEGRADED mode the horizontal reference is released (in->eta_r[0..1] =
 *  the estimate, in->eta_dot_r[0..1] = the estimated NED velocity; in->eta_ddot_r, the
 *  plan's acceleration, stays: a feedforward without feedback of the horizontal estimate);
 *  otherwise, with rejoin_limit > 0, the horizontal reference is moved to at most
 *  rejoin_limit (m) from the estimate, towards the plan (a bounded pull back after a
 *  degraded spell or any large error; no change within it; 0 = off). MSV_E_NAV in
 *  INVALID mode (in untouched), MSV_E_PARAM for an unknown mode or a rejoin_limit < 0 or
 *  not finite, MSV_E_NULL for NULL pointers. */
msv_status msv_nav_ctrl_input(const msv_nav_out *nav_out, msv_real rejoin_limit,
                              msv_ctrl_input *in);

/** One sample: msv_nav_step(nav, meas, nav_out), msv_nav_ctrl_input(nav_out, rejoin_limit,
 *  in) and then
 *  msv_ctrl_step(c, in, out); on MSV_E_NAV the safe output (out zeroed, then
 *  msv_ctrl_safe_output(c, out->thrust, &out->safe): zero thrust by default, the
 *  controller's safe_mode; out->status = MSV_E_NAV). in holds the reference on entry (eta,
 *  nu are overwritten; in DEGRADED mode its horizontal reference too). An error of
 *  msv_nav_step itself (NULL, not initialised, a corrupted state) is returned with the
 *  safe output as well. */
msv_status msv_navctl_step(msv_ctrl *c, msv_nav *nav, const msv_nav_meas *meas,
                           msv_real rejoin_limit, msv_ctrl_input *in, msv_ctrl_output *out,
                           msv_nav_out *nav_out);

#ifdef __cplusplus
}
#endif

#endif /* MSVCTL_NAVCTL_H */
