"""The implemented discrete NDOB stays inside the bound of msvctl.sim.theory.

W is drawn as a bounded harmonic sum; the bounds are computed from the drawn amplitudes and
frequencies (no model uncertainty: W = d exactly) or measured on the RK4 sub-step grid
(with model uncertainty, where W contains -dM nu_dot and jumps when the thrust does). The
variation of the nominal residual n inside a sample (the term dn) is measured on the sub-step
grid with the harness's numpy model.
"""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from prop_harness import (
    PAPER,
    VEHICLE,
    Run,
    batch_residual,
    harmonic_disturbances,
    n_examples,
    record,
    run_loop,
    uncertainty_scales,
    vectors6,
)

import msvctl
from msvctl.scenario.disturbances import Constant, Harmonic
from msvctl.scenario.references import StationKeeping
from msvctl.sim import theory

DT = PAPER.dt
N_SUB = PAPER.plant_substeps
M_NOM = msvctl.model.mass_matrix(VEHICLE)
B_NOM = msvctl.model.thruster_matrix(VEHICLE)
RTOL = 1e-9  # round-off allowance on a bound (the recursion is a few flops per sample)

bandwidths = st.floats(0.5, 80.0)  # lambda h from 0.025 to 4 (the letter: 3.5)


def _dn(run: Run) -> np.ndarray:
    n_f = batch_residual(VEHICLE, M_NOM, run.eta_f, run.nu_f)
    return run.in_sample_variation(n_f)


def _check_transient(run: Run, ob: theory.ObserverBound, scale: float) -> float:
    e = run.observer_error()
    k = np.arange(e.shape[0])
    bound = ob.transient(k, e[0])
    assert np.all(np.abs(e) <= bound * (1 + RTOL) + RTOL * scale), (
        f"observer error outside the bound: worst |e|/bound = "
        f"{np.max(np.abs(e) / np.maximum(bound, 1e-300)):.3g}"
    )
    # worst ratio after the initial transient (5 time constants of the slowest axis)
    k0 = min(e.shape[0] - 1, int(np.ceil(5.0 / (-np.log(ob.phi.max())))))
    live = bound[k0:] > 1e3 * RTOL * scale
    return float(np.max(np.abs(e[k0:])[live] / bound[k0:][live])) if np.any(live) else 0.0


@settings(max_examples=n_examples(25))
@given(d=harmonic_disturbances(), lam=bandwidths, thrust=vectors6(-300.0, 300.0))
def test_open_loop_observer_harmonic(d: Harmonic, lam: float, thrust: np.ndarray) -> None:
    """Standalone C NDOB, plant under constant thrust: |e_k| <= phi^k |e_0| + (1 - phi^k) e_bar.

    Also the sharper harmonic form: |e_k| <= A + dn + phi^k (|e_0| + A), A the exact
    steady-state amplitude of theory.harmonic_observer_amplitude.
    """
    T = np.concatenate([thrust, thrust[:2]])
    ref = StationKeeping(np.zeros(6))
    run = run_loop(VEHICLE, VEHICLE, d, ref, 200, dt=DT, n_sub=N_SUB, eta0=np.zeros(6),
                   nu0=np.zeros(6), open_loop_thrust=T, bandwidth=np.full(6, lam))
    dist = theory.harmonic_bounds(d.cos_amplitudes, d.sin_amplitudes, d.omegas, DT)
    dn = _dn(run)
    ob = theory.observer_error_bound(lam, DT, dist, dn)
    scale = float(dist.w_max.max()) + 1.0
    record("observer, open loop: |e| / e_bar (general)", _check_transient(run, ob, scale))
    # the letter's continuous bound (8) is not a bound of the sampled observer: report only
    assert ob.continuous is not None
    e_late = np.abs(run.observer_error()[100:])
    live = ob.continuous > 1e-6 * scale
    if np.any(live):
        record("observer, open loop: |e| / letter eq. 8 (not asserted)",
               float(np.max(e_late[:, live] / ob.continuous[live])))
    A = theory.harmonic_observer_amplitude(lam, DT, d.cos_amplitudes, d.sin_amplitudes, d.omegas)
    e = run.observer_error()
    pk = ob.phi[None, :] ** np.arange(e.shape[0])[:, None]
    sharp = A + dn + pk * (np.abs(e[0]) + A)
    assert np.all(np.abs(e) <= sharp * (1 + RTOL) + RTOL * scale)
    k0 = min(e.shape[0] - 1, int(np.ceil(5.0 / lam / DT)))
    live = sharp[k0:] > 1e3 * RTOL * scale
    if np.any(live):
        record("observer, open loop: |e| / (A + dn) (harmonic)",
               float(np.max(np.abs(e[k0:])[live] / sharp[k0:][live])))


def _closed_loop(d: Harmonic, lam: float, truth: msvctl.Vehicle, n_steps: int) -> Run:
    ref = PAPER.reference()
    eta0, nu0 = PAPER.initial_state(ref)
    ctrl = msvctl.Controller(VEHICLE, "dob-mpc", dt=DT, Tp=PAPER.controller.Tp,
                             observer_bandwidth=lam)
    return run_loop(truth, VEHICLE, d, ref, n_steps, dt=DT, n_sub=N_SUB, eta0=eta0, nu0=nu0,
                    controller=ctrl)


@settings(max_examples=n_examples(20))
@given(d=harmonic_disturbances(), lam=bandwidths)
def test_closed_loop_observer_harmonic(d: Harmonic, lam: float) -> None:
    """DOB-MPC tracking the letter's spiral, no model uncertainty (W = d): e inside the bound."""
    run = _closed_loop(d, lam, VEHICLE, 240)
    dist = theory.harmonic_bounds(d.cos_amplitudes, d.sin_amplitudes, d.omegas, DT)
    ob = theory.observer_error_bound(lam, DT, dist, _dn(run))
    ratio = _check_transient(run, ob, float(dist.w_max.max()) + 1.0)
    record("observer, closed loop, W = d: |e| / e_bar", ratio)


@settings(max_examples=n_examples(20))
@given(d=harmonic_disturbances(), lam=bandwidths, scales=uncertainty_scales(10.0))
def test_closed_loop_observer_uncertain(d: Harmonic, lam: float, scales: dict[str, float]) -> None:
    """DOB-MPC on a plant perturbed up to 10 %: e inside the bound built from the W it sees."""
    truth = VEHICLE.perturbed(scales)
    run = _closed_loop(d, lam, truth, 240)
    w_max, step, mean_dev = run.measured_w_bounds()
    dist = theory.DisturbanceBounds(w_max, step, mean_dev, None, DT)
    ob = theory.observer_error_bound(lam, DT, dist, _dn(run))
    ratio = _check_transient(run, ob, float(w_max.max()) + 1.0)
    record("observer, closed loop, 10 % uncertainty: |e| / e_bar", ratio)


@settings(max_examples=n_examples(25))
@given(d=vectors6(-800.0, 800.0), lam=bandwidths)
def test_constant_disturbance_exact_decay(d: np.ndarray, lam: float) -> None:
    """Vehicle held at rest by B T = -d: r_k = d exactly, so e_k = phi^k d (to round-off).

    The forward-Euler observer would give (1 - lambda h)^k d instead.
    """
    T = np.linalg.pinv(B_NOM) @ (-d)
    ref = StationKeeping(np.zeros(6))
    run = run_loop(VEHICLE, VEHICLE, Constant(d), ref, 40, dt=DT, n_sub=N_SUB,
                   eta0=np.zeros(6), nu0=np.zeros(6), open_loop_thrust=T,
                   bandwidth=np.full(6, lam))
    e = run.observer_error()
    phi = np.exp(-lam * DT)
    k = np.arange(e.shape[0])[:, None]
    expected = phi**k * d[None, :]
    # round-off: r_k = M dnu/h + n - B T with |dnu| ~ eps |d| h / m per sample
    tol = 1e-9 * (np.abs(d).max() + np.abs(B_NOM @ T).max() + 1.0)
    np.testing.assert_allclose(e, expected, rtol=0, atol=tol)


@settings(max_examples=n_examples(10))
@given(d=vectors6(-800.0, 800.0), lam=st.floats(5.0, 80.0))
def test_constant_disturbance_closed_loop_converges(d: np.ndarray, lam: float) -> None:
    """Station keeping under a constant d: e_k <= b_k with b_k = phi b_{k-1} + (1 - phi) dn_k
    (b_0 = |d|), and b_k -> 0 as the vehicle settles, so e_k -> 0."""
    ref = StationKeeping(np.zeros(6))
    ctrl = msvctl.Controller(VEHICLE, "dob-mpc", dt=DT, Tp=PAPER.controller.Tp,
                             observer_bandwidth=lam)
    run = run_loop(VEHICLE, VEHICLE, Constant(d), ref, 800, dt=DT, n_sub=N_SUB,
                   eta0=np.zeros(6), nu0=np.zeros(6), controller=ctrl)
    e = run.observer_error()
    n_f = batch_residual(VEHICLE, M_NOM, run.eta_f, run.nu_f)
    g = run.per_interval(n_f)
    dn_k = np.max(np.abs(g - g[:, :1]), axis=1)  # (N, 6), sample k-1 -> k drives e_k
    phi = np.exp(-lam * DT)
    b = np.empty_like(e)
    b[0] = np.abs(d)
    for k in range(1, e.shape[0]):
        b[k] = phi * b[k - 1] + (1 - phi) * dn_k[k - 1]
    scale = np.abs(d).max() + 1.0
    assert np.all(np.abs(e) <= b * (1 + RTOL) + RTOL * scale)
    assert np.all(b[-1] <= 1e-6 * scale), f"observer error not converging: bound {b[-1]}"
    live = b > 1e3 * RTOL * scale  # where the bound is above round-off
    live[:5] = False
    if np.any(live):
        record("observer, constant d, closed loop: |e| / b_k (k >= 5)",
               float(np.max(np.abs(e)[live] / b[live])))
