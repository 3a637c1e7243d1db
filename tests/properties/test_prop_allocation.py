"""Thruster allocation through the Controller: exact, minimum (weighted) norm, limits, faults.

Every property runs in both builds (``precision``: the double and the float cffi module,
the float one the build that flies). Tolerances are the double ones or, when larger, their
rounding model in the precision's EPS (``_rel``): the fast path T = H tau carries H's rounding
(cond(B) EPS of H, from init) and its own six-term sums, and B T eight more, so
|B T - tau| <= (cond(B) + 14) EPS |B| |H| |tau|, at most 1e3 cond(B) EPS |tau| here
(|B| |H| <= cond(B) <= 64 with the weights of these strategies); float's EPS is 5e8 times
double's, so its allowance is that bound, not the double tolerance scaled.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from prop_harness import PAPER, VEHICLE, n_examples, vectors6

import msvctl
from msvctl import model
from msvctl.errors import ControllerError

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


PRECISIONS = ("double", "float")
EPS = {"double": float(np.finfo(np.float64).eps), "float": float(np.finfo(np.float32).eps)}


def _scale(tau: np.ndarray) -> float:
    return float(np.abs(tau).max()) + 1.0


def _rel(precision: str, double_rel: float) -> float:
    """The relative tolerance of a precision: the double one, or the rounding model of the
    module docstring (1e3 EPS, times cond(B) where the caller applies it) when larger."""
    return max(double_rel, 1e3 * EPS[precision])


@pytest.mark.parametrize("precision", PRECISIONS)
@settings(max_examples=n_examples(100))
@given(err=errors, w=weights)
def test_exact_weighted_minimum_norm(err, w, precision) -> None:  # type: ignore[no-untyped-def]
    """No limits: B T = tau exactly, and T has the least weighted norm T' W T among all exact
    solutions (T + z, z in null(B)): W T is orthogonal to null(B)."""
    ctrl = msvctl.Controller(VEHICLE, alloc_weights=w, precision=precision)
    out = _step(ctrl, err)
    tol = _rel(precision, 1e-10) * _scale(out.tau) * np.linalg.cond(B)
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


@pytest.mark.parametrize("precision", PRECISIONS)
@settings(max_examples=n_examples(100))
@given(err=errors, w=weights)
def test_limits_never_exceeded(err, w, precision) -> None:  # type: ignore[no-untyped-def]
    """With limits: T within [thrust_min, thrust_max]; tau_achieved = B T; below the limits
    the allocation is the unconstrained one (exact)."""
    ctrl = msvctl.Controller(VEHICLE, thrust_limits=True, alloc_weights=w, precision=precision)
    free = msvctl.Controller(VEHICLE, alloc_weights=w, precision=precision)
    out = _step(ctrl, err)
    ref = _step(free, err)
    # the limits as the build holds them (float: rounded to float32)
    t_min = T_MIN.astype(np.float32) if precision == "float" else T_MIN
    t_max = T_MAX.astype(np.float32) if precision == "float" else T_MAX
    assert np.all(out.thrust <= t_max) and np.all(out.thrust >= t_min)
    tol = _rel(precision, 1e-10) * _scale(out.tau) * np.linalg.cond(B)
    np.testing.assert_allclose(out.tau_achieved, B @ out.thrust, rtol=0, atol=tol)
    at_limit = (out.thrust >= t_max) | (out.thrust <= t_min)
    # saturated = at a limit that costs wrench: a subset of the thrusters at a limit
    assert out.sat_mask & ~sum(1 << i for i in np.flatnonzero(at_limit)) == 0
    if np.all((ref.thrust < t_max) & (ref.thrust > t_min)):
        np.testing.assert_allclose(out.thrust, ref.thrust, rtol=0, atol=tol)
        np.testing.assert_allclose(B @ out.thrust, out.tau, rtol=0, atol=tol)
    elif out.sat_mask == 0:
        # the pseudo-inverse left the box, yet the wrench is reachable inside it
        np.testing.assert_allclose(B @ out.thrust, out.tau, rtol=0,
                                   atol=_rel(precision, 1e-9) * _scale(out.tau) * np.linalg.cond(B))


@pytest.mark.parametrize("precision", PRECISIONS)
@settings(max_examples=n_examples(100))
@given(err=errors, failed=fault_masks, limits=st.booleans())
def test_failed_thrusters_exactly_zero(err, failed, limits: bool, precision) -> None:  # type: ignore[no-untyped-def]
    """Failed thrusters output exactly 0.0; if the healthy ones keep rank 6 (and no limit is
    hit), B T = tau with the minimum norm over the healthy thrusters. Every thruster failed
    is MSV_E_NO_THRUST, at set_faults and at every step (ctrl.h)."""
    assume(failed.any())
    ctrl = msvctl.Controller(VEHICLE, thrust_limits=limits, precision=precision)
    healthy = ~failed
    if not healthy.any():
        with pytest.raises(ControllerError, match="MSV_E_NO_THRUST"):
            ctrl.set_faults(failed)
        with pytest.raises(ControllerError, match="MSV_E_NO_THRUST"):
            _step(ctrl, err)
        return
    lost = ctrl.set_faults(failed)
    assert lost == 6 - (np.linalg.matrix_rank(B[:, healthy]) if healthy.any() else 0)
    out = _step(ctrl, err)
    assert np.all(out.thrust[failed] == 0.0)
    tol = _rel(precision, 1e-9) * _scale(out.tau) * 1e3
    np.testing.assert_allclose(out.tau_achieved, B @ out.thrust, rtol=0, atol=tol)
    if lost == 0 and out.sat_mask == 0:
        Bh = B[:, healthy]
        rel = _rel(precision, 1e-10) * _scale(out.tau) * np.linalg.cond(Bh)
        np.testing.assert_allclose(Bh @ out.thrust[healthy], out.tau, rtol=0, atol=rel)
        np.testing.assert_allclose(out.thrust[healthy], np.linalg.pinv(Bh) @ out.tau, rtol=0,
                                   atol=rel)
    if limits:
        t_min = T_MIN.astype(np.float32) if precision == "float" else T_MIN
        t_max = T_MAX.astype(np.float32) if precision == "float" else T_MAX
        assert np.all(out.thrust <= t_max) and np.all(out.thrust >= t_min)
