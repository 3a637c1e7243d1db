"""Metrics on hand-computed cases."""

from __future__ import annotations

import math

import numpy as np
import pytest

from msvctl.sim.metrics import (
    chattering_index,
    control_effort,
    max_abs,
    observer_rms_error,
    rms,
    saturation_time,
    summarize,
    thrust_peak,
    thrust_rms,
    tracking_error,
    wrap_angle,
)


def test_wrap_angle_range() -> None:
    a = np.array([0.0, math.pi, -math.pi, 3 * math.pi, 2 * math.pi + 0.1, -0.1, 7.0])
    w = wrap_angle(a)
    np.testing.assert_allclose(
        w, [0.0, math.pi, math.pi, math.pi, 0.1, -0.1, 7.0 - 2 * math.pi], atol=1e-15
    )
    assert np.all((w > -math.pi) & (w <= math.pi))


def test_tracking_error_wraps_angles_only() -> None:
    eta = np.array([[10.0, 0.0, 0.0, 0.0, 0.0, math.pi - 0.1]])
    eta_r = np.array([[2.0, 0.0, 0.0, 0.0, 0.0, -math.pi + 0.1]])
    e = tracking_error(eta, eta_r)
    # psi error: (pi - 0.1) - (-pi + 0.1) = 2 pi - 0.2 -> -0.2; positions are not wrapped.
    np.testing.assert_allclose(e, [[8.0, 0, 0, 0, 0, -0.2]], atol=1e-14)
    with pytest.raises(ValueError, match="eta"):
        tracking_error(np.zeros((2, 6)), np.zeros((3, 6)))


def test_rms_of_a_sine_and_settle_time() -> None:
    # A sin over whole periods sampled uniformly (end point excluded): RMS = A / sqrt 2 exactly
    # (sum of sin^2 over N equidistant phases of whole periods is N/2 for N > 2).
    n, A = 1000, 3.0
    t = np.arange(n) * 0.01  # 10 s, period 2 s: 5 whole periods
    x = np.stack([A * np.sin(math.pi * t), np.full(n, 2.0)], axis=1)
    np.testing.assert_allclose(rms(x, t), [A / math.sqrt(2), 2.0], rtol=1e-12)
    # Settle: a ramp y = t that is held at 5 from t = 5 s; after the settle time only 5 is left.
    y = np.where(t >= 5.0, 5.0, t)
    assert rms(y, t, settle_time=5.0) == pytest.approx(5.0, rel=1e-15)
    assert max_abs(-y, t, settle_time=5.0) == 5.0
    assert max_abs(np.array([[1.0, -4.0], [-2.0, 3.0]])).tolist() == [2.0, 4.0]
    with pytest.raises(ValueError, match="settle_time"):
        rms(y, t, settle_time=20.0)
    with pytest.raises(ValueError, match="x"):
        rms(np.array([1.0, np.nan]))


def test_thrust_rms_peak_and_effort() -> None:
    t = np.linspace(0.0, 4.0, 401)
    T = np.stack([np.full_like(t, 100.0), -200.0 * np.ones_like(t)], axis=1)
    np.testing.assert_allclose(thrust_rms(T, t), [100.0, 200.0])
    np.testing.assert_array_equal(thrust_peak(T, t), [100.0, 200.0])
    # Constant thrusts: integral of (100^2 + 200^2) over 4 s = 2.0e5 N^2 s.
    assert control_effort(T, t) == pytest.approx(2.0e5, rel=1e-12)
    # A linear ramp T = 10 t on [0, 1]: exact integral 100/3; trapezoid on 2 samples gives 50,
    # on n samples 100/3 + 100 / (6 (n-1)^2).
    for n in (2, 11):
        tt = np.linspace(0.0, 1.0, n)
        assert control_effort(10 * tt, tt) == pytest.approx(100 / 3 + 100 / (6 * (n - 1) ** 2))


def test_chattering_index_of_a_square_wave() -> None:
    # Flipping between -a and +a every sample: every |dT| = 2a.
    a = 300.0
    T = a * (-1.0) ** np.arange(101)
    assert chattering_index(T) == pytest.approx(2 * a)
    # Period of 10 samples (5 high, 5 low), two thrusters, one of them constant:
    # 100 differences, 20 switches of 2a on thruster 0, none on thruster 1.
    sq = np.where((np.arange(101) // 5) % 2 == 0, a, -a)
    T2 = np.stack([sq, np.full(101, 50.0)], axis=1)
    assert chattering_index(T2) == pytest.approx((20 * 2 * a) / (100 * 2))
    # A smooth signal scores dt * mean|dT/dt|: sine of amplitude A, w over whole periods.
    dt, A, w = 0.01, 100.0, 2 * math.pi
    t = np.arange(0, 1000) * dt
    s = A * np.sin(w * t)
    # mean|cos| = 2/pi, so the index is about dt A w 2/pi.
    assert chattering_index(s) == pytest.approx(dt * A * w * 2 / math.pi, rel=1e-3)
    with pytest.raises(ValueError, match="2 samples"):
        chattering_index(np.array([[1.0, 2.0]]))


def test_saturation_time_masks_and_booleans() -> None:
    masks = np.array([0, 1, 0, 0b100, 0b11, 0], dtype=np.uint32)
    assert saturation_time(masks, 0.05) == pytest.approx(3 * 0.05)
    flags = np.zeros((6, 8), dtype=bool)
    flags[1, 0] = flags[4, 3] = flags[4, 7] = True
    assert saturation_time(flags, 0.1) == pytest.approx(0.2)
    with pytest.raises(ValueError, match="sat_flags"):
        saturation_time(np.array([0.5, 1.0]), 0.1)
    with pytest.raises(ValueError, match="dt"):
        saturation_time(masks, 0.0)


def test_observer_rms_error() -> None:
    t = np.arange(200) * 0.1
    w_true = np.zeros((200, 6))
    w_hat = np.zeros((200, 6))
    w_hat[:, 2] = 4.0
    w_hat[:100, 0] = 1000.0  # transient before settle
    np.testing.assert_allclose(observer_rms_error(w_hat, w_true, t, 10.0), [0, 0, 4, 0, 0, 0])
    with pytest.raises(ValueError, match="w_hat"):
        observer_rms_error(w_hat, w_true[:, :5])


def test_summarize_keys_and_values() -> None:
    n = 401
    t = np.arange(n) * 0.05
    eta_r = np.zeros((n, 6))
    eta = np.zeros((n, 6))
    eta[:, 0] = 0.1
    eta[:, 5] = 2 * math.pi + 0.02  # wrapped to 0.02
    eta[:20, 1] = 5.0  # transient, removed by the settle time
    thrust = np.tile([100.0, -100.0], (n, 1))
    sat = np.zeros(n, dtype=np.uint32)
    sat[-4:] = 1
    out = summarize(t, eta, eta_r, thrust, np.ones((n, 6)), np.zeros((n, 6)), sat, settle_time=1.0)
    np.testing.assert_allclose(out["rms_error"], [0.1, 0, 0, 0, 0, 0.02], atol=1e-12)
    np.testing.assert_allclose(out["max_error"], [0.1, 0, 0, 0, 0, 0.02], atol=1e-12)
    np.testing.assert_allclose(out["thrust_rms"], [100.0, 100.0])
    assert out["control_effort"] == pytest.approx(2 * 100.0**2 * (t[-1] - 1.0))
    assert out["chattering_index"] == 0.0
    np.testing.assert_allclose(out["observer_rms_error"], np.ones(6))
    assert out["saturation_time"] == pytest.approx(4 * 0.05)
    minimal = summarize(t, eta, eta_r, thrust)
    assert "observer_rms_error" not in minimal and "saturation_time" not in minimal
    assert minimal["rms_error"][1] == pytest.approx(5.0 * math.sqrt(20 / n))  # type: ignore[index]
    with pytest.raises(ValueError, match="w_hat"):
        summarize(t, eta, eta_r, thrust, w_hat=np.zeros((n, 6)))
