"""Thruster allocation through the Controller: exact, minimum (weighted) norm, limits, faults."""

from __future__ import annotations

import numpy as np
import scipy.linalg
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from prop_harness import PAPER, VEHICLE, n_examples, vectors6

import msvctl
from msvctl import model

B = model.thruster_matrix(VEHICLE)
N_THR = VEHICLE.n_thrusters
NULL = scipy.linalg.null_space(B)  # (8, 2)
T_MIN, T_MAX = VEHICLE.thrust_min, VEHICLE.thrust_max

weights = st.one_of(
    st.none(), st.lists(st.floats(0.1, 10.0), min_size=N_THR, max_size=N_THR).map(np.array)
)
# states and references far enough apart to ask for anything from a few N to tens of kN
errors = st.tuples(vectors6(-5.0, 5.0), vectors6(-0.3, 0.3), vectors6(-2.0, 2.0),
                   st.floats(0.0, 100.0))
fault_masks = st.lists(st.booleans(), min_size=N_THR, max_size=N_THR).map(np.array)


def _step(ctrl: msvctl.Controller, err: tuple[np.ndarray, np.ndarray, np.ndarray, float]):  # type: ignore[no-untyped-def]
    pos, ang, nu, t = err
    eta_r, v_r, a_r = PAPER.reference().evaluate(t)
    eta = eta_r + np.concatenate([pos[:3], ang[3:]])
    return ctrl.step(eta, nu, eta_r, v_r, a_r)


def _scale(tau: np.ndarray) -> float:
    return float(np.abs(tau).max()) + 1.0


@settings(max_examples=n_examples(100))
@given(err=errors, w=weights)
def test_exact_weighted_minimum_norm(err, w) -> None:  # type: ignore[no-untyped-def]
    """No limits: B T = tau exactly, and T has the least weighted norm T' W T among all exact
    solutions (T + z, z in null(B)): W T is orthogonal to null(B)."""
    ctrl = msvctl.Controller(VEHICLE, alloc_weights=w)
    out = _step(ctrl, err)
    tol = 1e-10 * _scale(out.tau) * np.linalg.cond(B)
    np.testing.assert_allclose(B @ out.thrust, out.tau, rtol=0, atol=tol)
    np.testing.assert_allclose(out.tau_achieved, B @ out.thrust, rtol=0, atol=tol)
    wv = np.ones(N_THR) if w is None else w
    assert np.all(np.abs(NULL.T @ (wv * out.thrust)) <= tol * wv.max())
    # any other exact solution costs more
    cost = out.thrust @ (wv * out.thrust)
    for z in (NULL[:, 0], NULL[:, 1], NULL.sum(axis=1)):
        zz = z * (1.0 + np.abs(out.thrust).max()) * 1e-3
        other = out.thrust + zz
        assert other @ (wv * other) > cost
    assert out.sat_mask == 0 and out.axis_limited == 0


@settings(max_examples=n_examples(100))
@given(err=errors, w=weights)
def test_limits_never_exceeded(err, w) -> None:  # type: ignore[no-untyped-def]
    """With limits: T within [thrust_min, thrust_max]; tau_achieved = B T; below the limits
    the allocation is the unconstrained one (exact)."""
    ctrl = msvctl.Controller(VEHICLE, thrust_limits=True, alloc_weights=w)
    free = msvctl.Controller(VEHICLE, alloc_weights=w)
    out = _step(ctrl, err)
    ref = _step(free, err)
    assert np.all(out.thrust <= T_MAX) and np.all(out.thrust >= T_MIN)
    tol = 1e-10 * _scale(out.tau) * np.linalg.cond(B)
    np.testing.assert_allclose(out.tau_achieved, B @ out.thrust, rtol=0, atol=tol)
    at_limit = (out.thrust >= T_MAX) | (out.thrust <= T_MIN)
    # saturated = at a limit that costs wrench: a subset of the thrusters at a limit
    assert out.sat_mask & ~sum(1 << i for i in np.flatnonzero(at_limit)) == 0
    if np.all((ref.thrust < T_MAX) & (ref.thrust > T_MIN)):
        np.testing.assert_allclose(out.thrust, ref.thrust, rtol=0, atol=tol)
        np.testing.assert_allclose(B @ out.thrust, out.tau, rtol=0, atol=tol)
    elif out.sat_mask == 0:
        # the pseudo-inverse left the box, yet the wrench is reachable inside it
        np.testing.assert_allclose(B @ out.thrust, out.tau, rtol=0, atol=1e-9 * _scale(out.tau))


@settings(max_examples=n_examples(100))
@given(err=errors, failed=fault_masks, limits=st.booleans())
def test_failed_thrusters_exactly_zero(err, failed, limits: bool) -> None:  # type: ignore[no-untyped-def]
    """Failed thrusters output exactly 0.0; if the healthy ones keep rank 6 (and no limit is
    hit), B T = tau with the minimum norm over the healthy thrusters."""
    assume(failed.any())
    ctrl = msvctl.Controller(VEHICLE, thrust_limits=limits)
    lost = ctrl.set_faults(failed)
    healthy = ~failed
    assert lost == 6 - (np.linalg.matrix_rank(B[:, healthy]) if healthy.any() else 0)
    out = _step(ctrl, err)
    assert np.all(out.thrust[failed] == 0.0)
    tol = 1e-9 * _scale(out.tau) * 1e3
    np.testing.assert_allclose(out.tau_achieved, B @ out.thrust, rtol=0, atol=tol)
    if lost == 0 and out.sat_mask == 0:
        Bh = B[:, healthy]
        np.testing.assert_allclose(Bh @ out.thrust[healthy], out.tau, rtol=0,
                                   atol=1e-10 * _scale(out.tau) * np.linalg.cond(Bh))
        np.testing.assert_allclose(out.thrust[healthy], np.linalg.pinv(Bh) @ out.tau, rtol=0,
                                   atol=1e-10 * _scale(out.tau) * np.linalg.cond(Bh))
    if limits:
        assert np.all(out.thrust <= T_MAX) and np.all(out.thrust >= T_MIN)
