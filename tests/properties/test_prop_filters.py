"""Measurement pre-filters and the order-2 observer of the C controller (ctrl.h, ndob.h):
a constant input passes unchanged, consistent motion passes without lag, a failed sample
never poisons the filters."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from prop_harness import VEHICLE, n_examples, state_except_reprime

import msvctl

kinds = st.sampled_from(sorted(msvctl.KINDS))
gains = st.lists(st.sampled_from([0.0, 0.1, 1.0, 5.0, 50.0]), min_size=6, max_size=6)
poses = st.tuples(
    *[st.floats(-100.0, 100.0)] * 3,
    st.floats(-3.0, 3.0),
    st.floats(-1.3, 1.3),  # inside the 80 deg pitch limit (1.396 rad)
    st.floats(-math.pi, math.pi),
)


def _ctrl(kind: str, kc: list[float], bw: list[float], order: int) -> msvctl.Controller:
    return msvctl.Controller(
        VEHICLE, kind, pose_filter_gain=kc, velocity_filter_bandwidth=bw, observer_order=order,
        thrust_limits=True,
    )


@settings(max_examples=n_examples(60))
@given(kind=kinds, kc=gains, bw=gains, order=st.sampled_from([1, 2]), eta=poses,
       steps=st.integers(1, 20))
def test_constant_input_passes_unchanged(kind, kc, bw, order, eta, steps) -> None:  # type: ignore[no-untyped-def]
    """At rest (nu = 0) at a constant pose, the pose and velocity the law uses are the
    measurement exactly, whatever the filter gains (the filters are written
    x_k = u_k + p (x_{k-1} - u_k), exact for a constant u). Exactly as values: a measured
    -0.0 comes back as +0.0 (-0.0 + p * 0.0 rounds to +0.0), the same number."""
    ctrl = _ctrl(kind, kc, bw, order)
    e, z = np.array(eta), np.zeros(6)
    for _ in range(steps):
        out = ctrl.step(e, z, e, z, z)
        assert np.array_equal(out.eta_used, e), (out.eta_used, e)
        assert np.array_equal(out.nu_used, z), (out.nu_used, z)


@settings(max_examples=n_examples(40))
@given(kc=gains, u=st.floats(-2.0, 2.0), v=st.floats(-2.0, 2.0), w=st.floats(-1.0, 1.0),
       psi=st.floats(-math.pi, math.pi))
def test_consistent_motion_passes_without_lag(kc, u, v, w, psi) -> None:  # type: ignore[no-untyped-def]
    """Constant body velocity at a constant heading (level): eta_k = eta_0 + k h R(psi) nu
    is predicted exactly by the complementary filter, so it passes within rounding of the
    positions (|x| <= 40 x 0.05 x 3 m)."""
    ctrl = _ctrl("dob-mpc", kc, [0.0] * 6, 1)
    nu = np.array([u, v, w, 0.0, 0.0, 0.0])
    c, s = math.cos(psi), math.sin(psi)
    rate = np.array([c * u - s * v, s * u + c * v, w, 0.0, 0.0, 0.0])
    z = np.zeros(6)
    for k in range(40):
        eta = np.array([0.0, 0.0, 0.0, 0.0, 0.0, psi]) + k * 0.05 * rate
        out = ctrl.step(eta, nu, eta, z, z)
        np.testing.assert_allclose(out.eta_used, eta, rtol=0, atol=1e-12)


@settings(max_examples=n_examples(40))
@given(kind=kinds, kc=gains, bw=gains, order=st.sampled_from([1, 2]), eta=poses,
       field=st.integers(0, 1), idx=st.integers(0, 5),
       bad=st.sampled_from([np.nan, np.inf, -np.inf]))
def test_bad_sample_does_not_poison_filters(kind, kc, bw, order, eta, field, idx, bad) -> None:  # type: ignore[no-untyped-def]
    """A NaN/Inf measurement fails the step, changes nothing but the re-prime flag, and the
    next good sample restarts the filters from that sample: finite, equal to it."""
    ctrl = _ctrl(kind, kc, bw, order)
    e, z = np.array(eta), np.zeros(6)
    nu = np.full(6, 0.05)
    for _ in range(3):
        ctrl.step(e, nu, e, z, z)
    before = state_except_reprime(ctrl)
    args = [e.copy(), nu.copy()]
    args[field][idx] = bad
    try:
        ctrl.step(args[0], args[1], e, z, z)
    except msvctl.ControllerError as err:
        assert err.status_name == "MSV_E_NONFINITE"
    else:
        raise AssertionError("non-finite sample accepted")
    assert state_except_reprime(ctrl) == before and ctrl.cdata.reprime == 1
    e2 = e + 0.01
    out = ctrl.step(e2, nu, e, z, z)
    assert out.eta_used.tobytes() == e2.tobytes() and out.nu_used.tobytes() == nu.tobytes()
    assert np.all(np.isfinite(out.w_hat)) and np.all(np.isfinite(out.thrust))
