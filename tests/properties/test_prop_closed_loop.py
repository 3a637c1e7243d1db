"""Theorem 1 on the implemented (sampled) loop: the tracking error stays inside sigma_bar.

Setup: DOB-MPC tracking the letter's spiral, no thrust limits (no saturation), drawn harmonic
disturbance, drawn model uncertainty up to 10 % (Vehicle.perturbed) and a drawn initial
offset. From a sample k0 where the observer transient has decayed, the observer error is
inside its bound (checked here as a precondition) and

    e_ddot + k1 e_dot + k0 e = omega,  omega = J M^-1 [(W(t) - W_hat_k) + (tau_0(t_k) - tau_0(t))]

(msvctl.sim.theory.sampled_loop_omega_bound), so with omega_bar from the observer bound, the W
step bound and the measured hold variation of the law, ||sigma(t)|| stays below the level-set
envelope max(sqrt(V(sigma(t_k0)) / lmin(P)), sigma_bar) of Theorem 1 (eq. 25), and below the
exact linear ISS estimate |e^{A t} sigma(t_k0)| + gamma omega_bar.
"""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from prop_harness import (
    PAPER,
    VEHICLE,
    batch_law0,
    batch_residual,
    harmonic_disturbances,
    n_examples,
    record,
    run_loop,
    uncertainty_scales,
    vectors6,
)

import msvctl
import oracle
from msvctl.scenario.disturbances import Harmonic
from msvctl.sim import theory

DT = PAPER.dt
N_SUB = PAPER.plant_substeps
M_NOM = msvctl.model.mass_matrix(VEHICLE)
RTOL = 1e-9

offsets = st.tuples(vectors6(-0.5, 0.5), vectors6(-0.05, 0.05), vectors6(-0.05, 0.05)).map(
    lambda a: (np.concatenate([a[0][:3], a[1][3:]]), a[2])
)


@settings(max_examples=n_examples(25))
@given(
    d=harmonic_disturbances(),
    scales=st.one_of(st.just({}), uncertainty_scales(10.0)),
    offset=offsets,
    lam=st.floats(10.0, 80.0),
)
def test_tracking_error_inside_theorem1_bound(
    d: Harmonic, scales: dict[str, float], offset: tuple[np.ndarray, np.ndarray], lam: float
) -> None:
    truth = VEHICLE.perturbed(scales) if scales else VEHICLE
    ref = PAPER.reference()
    eta0, nu0 = PAPER.initial_state(ref)
    eta0 = eta0 + offset[0]
    nu0 = nu0 + offset[1]
    ctrl = msvctl.Controller(VEHICLE, "dob-mpc", dt=DT, Tp=PAPER.controller.Tp,
                             observer_bandwidth=lam)
    k0, k1 = ctrl.gains
    run = run_loop(truth, VEHICLE, d, ref, 300, dt=DT, n_sub=N_SUB, eta0=eta0, nu0=nu0,
                   controller=ctrl)
    assert np.all(np.isfinite(run.eta_f)), "closed loop diverged"

    # observer bound (precondition of Theorem 1), from the drawn W or the W measured
    if run.exact_w:
        dist = theory.harmonic_bounds(d.cos_amplitudes, d.sin_amplitudes, d.omegas, DT)
    else:
        w_max, step, mean_dev = run.measured_w_bounds()
        dist = theory.DisturbanceBounds(w_max, step, mean_dev, None, DT)
    n_f = batch_residual(VEHICLE, M_NOM, run.eta_f, run.nu_f)
    ob = theory.observer_error_bound(lam, DT, dist, run.in_sample_variation(n_f))
    e = run.observer_error()
    scale = float(dist.w_max.max()) + 1.0
    kk = np.arange(e.shape[0])
    assert np.all(np.abs(e) <= ob.transient(kk, e[0]) * (1 + RTOL) + RTOL * scale)
    k_start = max(1, ob.settle_samples(e[0], 0.01))
    assert k_start < run.n_steps // 3
    e_bar = ob.transient(k_start, e[0])  # bound of |e_k| for every k >= k_start

    # omega bound of the sampled loop
    tau0 = batch_law0(VEHICLE, M_NOM, k0, k1, run.eta_f, run.nu_f, run.eta_r_f,
                      run.eta_dot_r_f, run.eta_ddot_r_f)
    i0 = k_start * N_SUB
    hold = run.in_sample_variation(tau0)
    theta_max = float(np.max(np.abs(run.eta_f[:, 4])))
    omega_bar = theory.sampled_loop_omega_bound(M_NOM, e_bar, dist.step_max, hold, theta_max)

    sigma = run.sigma_f()[i0:]
    norm = np.linalg.norm(sigma, axis=1)
    t1 = theory.theorem1_bound(k0, k1)
    env = t1.envelope(sigma[0], omega_bar)
    assert np.all(norm <= env * (1 + RTOL)), (
        f"||sigma|| = {norm.max():.4g} above the Theorem 1 envelope {env:.4g} "
        f"(sigma_bar = {t1.sigma_bar(omega_bar):.4g})"
    )
    iss = theory.linear_iss(k0, k1)
    t_rel = run.t_f[i0:] - run.t_f[i0]
    stride = 5  # the free response is smooth; every 5th sub-step keeps the check cheap
    lin = iss.envelope(sigma[0], t_rel[::stride], omega_bar)
    assert np.all(norm[::stride] <= lin * (1 + RTOL) + 1e-12)
    record("closed loop: max ||sigma|| / Theorem 1 envelope", float(norm.max() / env))
    record("closed loop: max ||sigma|| / linear ISS envelope",
           float(np.max(norm[::stride] / lin)))
    # ultimate ratio once the offset has died out (last third of the run)
    late = norm[2 * norm.size // 3:]
    record("closed loop: late ||sigma|| / sigma_bar (eq. 25)",
           float(late.max() / t1.sigma_bar(omega_bar)))
    record("closed loop: late ||sigma|| / (gamma omega_bar) (linear ISS)",
           float(late.max() / (iss.gain * omega_bar)))


@settings(max_examples=n_examples(25))
@given(
    eta_off=vectors6(-1.0, 1.0),
    nu=vectors6(-0.5, 0.5),
    t=st.floats(0.0, 100.0),
    w_hat_seed=harmonic_disturbances(),
    lam=st.floats(5.0, 80.0),
)
def test_law_is_letter_eq13(eta_off, nu, t, w_hat_seed, lam) -> None:  # type: ignore[no-untyped-def]
    """The commanded wrench is the oracle's DOB-MPC law with the step's own W_hat, and the
    thrust allocates it exactly (no limits): B T = tau."""
    ref = PAPER.reference()
    eta_r, v_r, a_r = ref.evaluate(t)
    eta = eta_r + eta_off * np.array([1, 1, 1, 0.1, 0.1, 0.1])
    ctrl = msvctl.Controller(VEHICLE, "dob-mpc", dt=DT, Tp=PAPER.controller.Tp,
                             observer_bandwidth=lam)
    k0, k1 = oracle.mpc_gains(PAPER.controller.Tp)  # independent of the C gains
    M = oracle.mass_matrix(VEHICLE)
    B = oracle.thruster_matrix(VEHICLE)
    # a few steps so that W_hat is nonzero
    d_prev = w_hat_seed.evaluate(np.arange(4) * DT)
    for k in range(4):
        out = ctrl.step(eta, nu + 1e-3 * k, eta_r, v_r, a_r)
        if k < 3:
            ctrl.report_applied(np.linalg.pinv(B) @ (B @ out.thrust + d_prev[k]))
    expected = oracle.dob_mpc_tau(VEHICLE, M, eta, nu + 3e-3, eta_r, v_r, a_r, k0, k1, out.w_hat)
    scale = np.abs(expected).max() + np.abs(out.w_hat).max() + 1.0
    np.testing.assert_allclose(out.tau, expected, rtol=0, atol=1e-9 * scale)
    np.testing.assert_allclose(B @ out.thrust, out.tau, rtol=0, atol=1e-9 * scale)
