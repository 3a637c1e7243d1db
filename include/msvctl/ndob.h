/*
 * msvctl -- discrete nonlinear disturbance observer (letter eq. 3, Lemma 1).
 *
 * The letter's gain L is parametrised by bandwidth, L = Lambda M, so that the
 * error rate L G2 = Lambda (1/s, per axis). The exact discretisation over the
 * sample h with phi_j = exp(-lambda_j h) is
 *
 *   W_hat_k = phi W_hat_{k-1} + (1 - phi) r_k,
 *   r_k     = M (nu_k - nu_{k-1}) / h + n(eta_{k-1}, nu_{k-1}) - B T_{k-1},
 *
 * a first-order filter of the one-step model residual (n = C nu + D nu + g),
 * stable for every lambda h > 0, with no differentiation of nu. T_{k-1} must be
 * the thrust actually applied (after limits and faults). n is taken at the start
 * of the sample on purpose: its h/2 n_dot lag predicts n over the coming held
 * sample (docs/theory.md: the trapezoid estimates W better but tracks worse).
 *
 * Order 2 (opt-in, msv_ndob_init_order): the residual passes two identical exact
 * first-order sections in cascade (a critically damped pair, both poles at phi),
 *
 *   S_k     = phi S_{k-1}     + (1 - phi) r_k,
 *   W_hat_k = phi W_hat_{k-1} + (1 - phi) S_k,
 *
 * so white residual noise (e.g. velocity noise differenced by M/h) is attenuated
 * by a second-order roll-off instead of the first-order one; the lag doubles
 * (mean delay 2/Lambda instead of 1/Lambda). With a constant residual r the
 * fixed point is S = W_hat = r for both orders: a constant disturbance is
 * estimated without bias (the discrete Lemma 1).
 *
 * Rounding: M (nu_k - nu_{k-1}) is formed as M nu_k - M nu_{k-1}, which differ by the rounding
 * of the two products, about eps |M| |nu| (eps |M| |nu| / h in the residual): the size of the
 * quantisation of nu itself in that precision times M / h (float: 0.02 N for |M| = 3e4 kg,
 * |nu| = 0.5 m/s, h = 0.05 s), filtered by the observer. Both products are computed at sample
 * k in the same way, so M nu_{k-1} is bit for bit the M nu_k of the sample before; the same M
 * must be passed to every call (the controller always passes its own). The residual is
 * (M nu_k - M nu_{k-1}) / h + (n_{k-1} - B T_{k-1}), the last difference formed when the
 * sample is stored (one stored vector instead of two).
 *
 * Re-prime: while `primed` is 0 the estimate is held (the stored W_hat and S)
 * and commit only stores the new sample, so the difference starts again from
 * the next sample. init/reset clear everything (W_hat = 0); a controller marks
 * its observer unprimed after a failed or skipped sample (ctrl.h).
 */
#ifndef MSVCTL_NDOB_H
#define MSVCTL_NDOB_H

#include "msvctl/model.h"

#ifdef __cplusplus
extern "C" {
#endif

/* The ranges msv_ndob_init accepts, the controller's (ctrl.h: MSV_CTRL_DT_MIN / _MAX and
 * MSV_CTRL_POLE_DT_MIN / _MAX are these, with their reasons there): the sample time h within
 * [MSV_NDOB_H_MIN, MSV_NDOB_H_MAX] s (else MSV_E_DT) and every lambda_j h within
 * [MSV_NDOB_POLE_MIN, MSV_NDOB_POLE_MAX], its pole 0 <= exp(-lambda_j h) < 1 (else
 * MSV_E_BANDWIDTH) */
#define MSV_NDOB_H_MIN 1e-4
#define MSV_NDOB_H_MAX 1.0
#define MSV_NDOB_POLE_MIN 1e-5
#define MSV_NDOB_POLE_MAX 20.0

typedef struct msv_ndob {
    msv_real phi[6];          /* exp(-lambda h) per axis */
    msv_real h;               /* sample time, s */
    msv_real w_hat[6];        /* current estimate */
    msv_real nu_prev[6];      /* nu_{k-1}: the difference M (nu_k - nu_{k-1}) / h is formed as
                               * (M nu_k - M nu_{k-1}) / h, both products computed in the
                               * same way at sample k (M nu_k is needed for the Coriolis term
                               * anyway; see below) */
    msv_real n_tau_prev[6];   /* n(eta_{k-1}, nu_{k-1}) - B T_{k-1}: the model's forces at the
                               * last sample less the wrench applied over it (the two enter
                               * the residual only as this difference) */
    msv_real stage[6];        /* order 2: the first section's output S_k (0 for order 1) */
    unsigned char primed;     /* 0 until the first sample has been stored */
    unsigned char initialised;
    unsigned char order;      /* 1 (the letter's) or 2 (two cascaded sections) */
} msv_ndob;

/** bandwidth: 6 values (1/s, > 0); h > 0; both within the ranges above. Order 1. Starts
 * with W_hat = 0. */
msv_status msv_ndob_init(msv_ndob *o, const msv_real bandwidth[6], msv_real h);

/** As msv_ndob_init with the residual filter order, 1 or 2 (else MSV_E_PARAM). */
msv_status msv_ndob_init_order(msv_ndob *o, const msv_real bandwidth[6], msv_real h,
                               unsigned order);

/** Clears the estimate and the stored sample. */
msv_status msv_ndob_reset(msv_ndob *o);

/**
 * Estimate at sample k from the stored sample k-1 and the new nu_k (M is the
 * nominal mass matrix). Does not change the observer; the first call after
 * init/reset gives the current estimate (0).
 */
msv_status msv_ndob_estimate(const msv_ndob *o, msv_real M[6][6], const msv_real nu[6],
                             msv_real w_hat[6]);

/**
 * Accepts sample k: updates the estimate exactly as msv_ndob_estimate(o, M, nu)
 * computes it (held if the observer is not primed), then stores nu_k and
 * n_k - tau_applied_k, with n_k = n(eta_k, nu_k) (nominal) and tau_applied_k = B T_k
 * for the thrust applied from now until the next sample, and marks the observer
 * primed.
 * On error the observer is unchanged.
 */
msv_status msv_ndob_commit(msv_ndob *o, msv_real M[6][6], const msv_real nu[6],
                           const msv_real n_k[6], const msv_real tau_applied[6]);

#ifdef __cplusplus
}
#endif

#endif /* MSVCTL_NDOB_H */
