"""Unit tests of msvctl.sim.theory against hand-computed cases."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg

from msvctl.sim import theory


def test_lyapunov_2x2_by_hand() -> None:
    """A = [[0, 1], [-k0, -k1]], Q = I: P solved by hand from the three scalar equations.

    A'P + PA = -I with P = [[p1, p2], [p2, p3]] gives -2 k0 p2 = -1,
    p1 - k1 p2 - k0 p3 = 0, 2 p2 - 2 k1 p3 = -1, so p2 = 1/(2 k0), p3 = (1 + 2 p2)/(2 k1),
    p1 = k1 p2 + k0 p3.
    """
    k0, k1 = 10.0 / 12.0, 5.0 / 4.0  # Tp = 2 s
    p2 = 1.0 / (2.0 * k0)
    p3 = (1.0 + 2.0 * p2) / (2.0 * k1)
    p1 = k1 * p2 + k0 * p3
    P2 = np.array([[p1, p2], [p2, p3]])
    b = theory.theorem1_bound(k0, k1)
    # sigma = [e (6), e_dot (6)], so P = P2 kron I6 in that ordering
    np.testing.assert_allclose(b.P, np.kron(P2, np.eye(6)), rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(b.A.T @ b.P + b.P @ b.A, -np.eye(12), atol=1e-12)
    lam = np.linalg.eigvalsh(P2)
    assert b.lam_max_P == pytest.approx(lam[1], rel=1e-12)
    assert b.lam_min_P == pytest.approx(lam[0], rel=1e-12)
    # eq. (25) with alpha = 1, lmin(Q) = 1: sqrt(lmax / lmin) 2 lmax
    assert b.sigma_bar(1.0) == pytest.approx(math.sqrt(lam[1] / lam[0]) * 2 * lam[1], rel=1e-12)
    assert b.sigma_bar(3.0) == pytest.approx(3.0 * b.sigma_bar(1.0), rel=1e-14)
    half = theory.theorem1_bound(k0, k1, alpha=0.5)
    assert half.sigma_bar(1.0) == pytest.approx(2.0 * b.sigma_bar(1.0), rel=1e-12)


def test_A_sigma_is_the_closed_loop() -> None:
    """The corrected A_sigma has the characteristic polynomial s^2 + k1 s + k0 per axis;
    the letter's printed one has s^2 + k0 s + k1."""
    k0, k1 = 0.3, 2.0
    ev = np.sort_complex(np.linalg.eigvals(theory.error_dynamics_matrix(k0, k1, n=1)))
    np.testing.assert_allclose(ev, np.sort_complex(np.roots([1.0, k1, k0])), rtol=1e-12)
    ev_p = np.sort_complex(np.linalg.eigvals(theory.letter_printed_A_sigma(k0, k1, n=1)))
    np.testing.assert_allclose(ev_p, np.sort_complex(np.roots([1.0, k0, k1])), rtol=1e-12)


def test_envelope_level_set() -> None:
    """envelope = sqrt(max(V(sigma0), lmax mu^2) / lmin)."""
    b = theory.theorem1_bound(0.8, 1.2)
    s0 = np.zeros(12)
    assert b.envelope(s0, 2.0) == pytest.approx(b.sigma_bar(2.0), rel=1e-12)
    s0[0] = 10.0
    v0 = float(s0 @ b.P @ s0)
    assert b.envelope(s0, 1e-6) == pytest.approx(math.sqrt(v0 / b.lam_min_P), rel=1e-12)
    assert b.envelope(s0, 1e-6) <= math.sqrt(b.lam_max_P / b.lam_min_P) * 10.0 * (1 + 1e-12)


def test_linear_iss_gain_overdamped_by_hand() -> None:
    """k0 = 2, k1 = 3: poles -1, -2; e^{A s} b = [e^-s - e^-2s, -e^-s + 2 e^-2s]."""
    iss = theory.linear_iss(2.0, 3.0)
    s = np.linspace(0.0, 60.0, 600001)
    x = np.exp(-s) - np.exp(-2 * s)
    v = -np.exp(-s) + 2 * np.exp(-2 * s)
    ref = np.trapezoid(np.hypot(x, v), s)
    assert iss.gain == pytest.approx(ref, rel=1e-8)
    # free response
    s0 = np.zeros(12)
    s0[0], s0[6] = 1.0, 0.0
    got = iss.free_response_norm(s0, [0.0, 1.0])
    A2 = np.array([[0.0, 1.0], [-2.0, -3.0]])
    np.testing.assert_allclose(got[1], np.linalg.norm(scipy.linalg.expm(A2) @ [1.0, 0.0]),
                               rtol=1e-12)
    assert got[0] == pytest.approx(1.0)


def test_harmonic_bounds_single_harmonic() -> None:
    """One harmonic of amplitude 5 (3 cos + 4 sin) at w = 2 rad/s, h = 0.1 s."""
    A1 = np.zeros((1, 6))
    A2 = np.zeros((1, 6))
    A1[0, 2], A2[0, 2] = 3.0, 4.0
    w, h = 2.0, 0.1
    b = theory.harmonic_bounds(A1, A2, [w], h)
    assert b.w_max[2] == pytest.approx(5.0)
    assert b.rate_max[2] == pytest.approx(10.0)
    assert b.step_max[2] == pytest.approx(5.0 * 2 * math.sin(w * h / 2))
    assert np.all(b.w_max[[0, 1, 3, 4, 5]] == 0.0)
    # brute force: sup over t of |W(t) - mean of W over [t - h, t]|
    t = np.linspace(0.0, 2 * math.pi / w, 20001)
    W = lambda s: 3 * np.cos(w * s) + 4 * np.sin(w * s)  # noqa: E731
    mean = (3 * (np.sin(w * t) - np.sin(w * (t - h))) - 4 * (np.cos(w * t) - np.cos(w * (t - h))))
    mean /= w * h
    assert b.mean_dev_max[2] == pytest.approx(np.max(np.abs(W(t) - mean)), rel=1e-6)
    # the mean deviation is about h/2 |W_dot|
    assert b.mean_dev_max[2] == pytest.approx(h / 2 * 10.0, rel=0.01)


def test_observer_bound_constant_and_limits() -> None:
    """Constant W: no drive, bound = dn; small lambda h: the letter's W_dot / lambda."""
    zero = theory.DisturbanceBounds(np.full(6, 7.0), np.zeros(6), np.zeros(6), np.zeros(6), 0.05)
    ob = theory.observer_error_bound(70.0, 0.05, zero)
    np.testing.assert_array_equal(ob.ultimate, np.zeros(6))
    np.testing.assert_allclose(ob.phi, math.exp(-3.5))
    # transient of a constant disturbance: e_k = phi^k e_0 exactly
    np.testing.assert_allclose(ob.transient(3, np.full(6, 7.0)), 7.0 * math.exp(-10.5))
    # lambda h -> 0: phi Dw / (1 - phi) -> W_dot / lambda with Dw = h W_dot
    h, lam, wdot = 1e-4, 2.0, 3.0
    slow = theory.DisturbanceBounds(np.ones(6), np.full(6, h * wdot), np.full(6, h / 2 * wdot),
                                    np.full(6, wdot), h)
    ob = theory.observer_error_bound(lam, h, slow)
    assert ob.ultimate[0] == pytest.approx(wdot / lam, rel=1e-3)
    assert ob.continuous is not None and ob.continuous[0] == pytest.approx(wdot / lam)
    # hand computation at lambda h = 3.5: e_bar = phi Dw / (1 - phi) + rho + dn
    b = theory.DisturbanceBounds(np.ones(6), np.full(6, 2.0), np.full(6, 1.0), None, 0.05)
    ob = theory.observer_error_bound(70.0, 0.05, b, n_variation=0.5)
    phi = math.exp(-3.5)
    assert ob.ultimate[0] == pytest.approx(phi * 2.0 / (1 - phi) + 1.0 + 0.5, rel=1e-14)
    assert ob.drive[0] == pytest.approx(phi * 2.0 + (1 - phi) * 1.5, rel=1e-14)
    assert ob.settle_samples(np.full(6, 100.0), 0.01) == math.ceil(
        math.log(0.01 * ob.ultimate[0] / 100.0) / math.log(phi))


def test_harmonic_observer_amplitude_matches_recursion() -> None:
    """Steady-state amplitude of the filter of the sample mean, by simulating the recursion."""
    lam, h, w = 5.0, 0.05, 3.0
    A1 = np.zeros((1, 6))
    A2 = np.zeros((1, 6))
    A1[0, :] = 1.0
    amp = theory.harmonic_observer_amplitude(lam, h, A1, A2, [w])
    phi = math.exp(-lam * h)
    k = np.arange(4000)
    tk = k * h
    W = np.cos(w * tk)
    mean = (np.sin(w * tk) - np.sin(w * (tk - h))) / (w * h)
    wh = 0.0
    err = []
    for i in range(1, k.size):
        wh = phi * wh + (1 - phi) * mean[i]
        err.append(W[i] - wh)
    tail = np.abs(np.array(err[-2000:]))
    assert tail.max() == pytest.approx(amp[0], rel=1e-3)
    general = theory.observer_error_bound(lam, h, theory.harmonic_bounds(A1, A2, [w], h))
    assert amp[0] <= general.ultimate[0]


def test_kinematic_gain_bound() -> None:
    """||T(phi, theta)||^2 = 1 / (1 - |sin theta|) for every phi."""
    for th in (0.0, 0.3, -0.7, 1.2):
        for ph in (0.0, 0.4, -2.0):
            c, s, t = math.cos(th), math.sin(th), math.tan(th)
            cf, sf = math.cos(ph), math.sin(ph)
            T = np.array([[1, sf * t, cf * t], [0, cf, -sf], [0, sf / c, cf / c]])
            assert np.linalg.norm(T, 2) == pytest.approx(1 / math.sqrt(1 - abs(s)), rel=1e-12)
    assert theory.kinematic_gain_bound(0.0) == 1.0
    with pytest.raises(ValueError, match="theta_max"):
        theory.kinematic_gain_bound(math.pi / 2)


def test_omega_bound_diagonal() -> None:
    """Diagonal M: ||M^-1 e|| = ||e / m||."""
    M = np.diag([1.0, 2.0, 4.0, 1.0, 1.0, 1.0])
    e = np.array([1.0, 2.0, 4.0, 0.0, 0.0, 0.0])
    assert theory.omega_bound(M, e, 0.0) == pytest.approx(math.sqrt(3.0))
    assert theory.sampled_loop_omega_bound(M, e / 2, e / 4, e / 4, 0.0) == pytest.approx(
        math.sqrt(3.0))


def test_bad_inputs() -> None:
    with pytest.raises(ValueError, match="alpha"):
        theory.theorem1_bound(1.0, 1.0, alpha=1.5)
    with pytest.raises(ValueError, match="k0"):
        theory.theorem1_bound(-1.0, 1.0)
    with pytest.raises(ValueError, match="bandwidth"):
        theory.observer_error_bound(0.0, 0.05, theory.harmonic_bounds(np.zeros((1, 6)),
                                                                      np.zeros((1, 6)), [1], 0.05))
    with pytest.raises(ValueError, match="Q_sigma"):
        theory.theorem1_bound(1.0, 1.0, Q_sigma=-np.eye(12))
