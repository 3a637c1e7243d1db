"""The controller's measurement pre-filters (ctrl.h) against their one-step maps in numpy.

After the first sample (re-prime: the measurement itself), with h the sample time and the
values the step used at the last sample (eta_f, nu_f: the controller's own output):

- velocity, per axis with a bandwidth w > 0: nu_used = nu + phi_v (nu_f - nu),
  phi_v = exp(-w h);
- pose, per axis with a crossover K_c > 0: d = eta_f + h (J(eta_f) nu)_j - eta (wrapped to
  (-pi, pi] for the angles), eta_used = eta + (1 - alpha) d, alpha = 1 - exp(-K_c h)
  (the complementary filter predicts with the measured velocity nu).

Each step is checked against the map applied to the controller's previous output, so
nothing accumulates. Tolerance: one map is a handful of roundings of numbers at most
X = max(|eta|, |eta_f|) + h max|J nu| (pose) or max|nu|, |nu_f| (velocity), and the
exponentials may differ by an ulp between libm and numpy: 16 EPS X, plus 16 EPS pi for the
angle wrap's 2 pi.
"""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from prop_harness import VEHICLE, batch_J_nu, n_examples

import msvctl

EPS = float(np.finfo(float).eps)
DT = 0.05
kinds = st.sampled_from(sorted(msvctl.KINDS))
gains = st.lists(st.sampled_from([0.0, 0.3, 2.0, 10.0, 60.0]), min_size=6, max_size=6)


def _wrap(a: np.ndarray) -> np.ndarray:
    return np.where((a > -math.pi) & (a <= math.pi), a, (a + math.pi) % (2 * math.pi) - math.pi)


@settings(max_examples=n_examples(20))
@given(kind=kinds, kc=gains, bw=gains, steps=st.integers(2, 30), seed=st.integers(0, 2**32 - 1),
       limits=st.booleans())
def test_prefilters_follow_their_maps(kind, kc, bw, steps, seed, limits) -> None:  # type: ignore[no-untyped-def]
    rng = np.random.default_rng(seed)
    ctrl = msvctl.Controller(VEHICLE, kind, dt=DT, pose_filter_gain=kc,
                             velocity_filter_bandwidth=bw, thrust_limits=limits)
    kc, bw = np.array(kc), np.array(bw)
    phi_v = np.exp(-bw * DT)
    keep = 1.0 - (1.0 - np.exp(-kc * DT))  # 1 - alpha, formed as the C forms it
    # a measured trajectory: a random walk in position, roll, pitch (inside the 80 deg
    # limit) and yaw; yaw and roll wrapped to (-pi, pi], so that they cross +-pi
    eta = np.zeros(6)
    eta[:3] = rng.uniform(-50.0, 50.0, 3)
    eta[3:] = rng.uniform([-math.pi, -1.0, -math.pi], [math.pi, 1.0, math.pi])
    z = np.zeros(6)
    prev_eta = prev_nu = None
    for _ in range(steps):
        nu = rng.uniform(-1.5, 1.5, 6) * np.array([1, 1, 1, 0.5, 0.5, 0.5])
        out = ctrl.step(eta, nu, eta, z, z)
        if prev_eta is None:
            assert np.array_equal(out.eta_used, eta) and np.array_equal(out.nu_used, nu)
        else:
            want_nu = np.where(bw > 0, nu + phi_v * (prev_nu - nu), nu)
            tol_nu = 16 * EPS * max(np.abs(nu).max(), np.abs(prev_nu).max())
            np.testing.assert_allclose(out.nu_used, want_nu, rtol=0, atol=tol_nu)
            rate = batch_J_nu(prev_eta[None, :], nu[None, :])[0]
            d = prev_eta + DT * rate - eta
            d[3:] = _wrap(d[3:])
            want_eta = np.where(kc > 0, eta + keep * d, eta)
            x = max(np.abs(eta).max(), np.abs(prev_eta).max()) + DT * np.abs(rate).max()
            np.testing.assert_allclose(out.eta_used, want_eta, rtol=0,
                                       atol=16 * EPS * (x + math.pi))
        prev_eta, prev_nu = out.eta_used.copy(), out.nu_used.copy()
        step = rng.uniform(-0.3, 0.3, 6) * np.array([1, 1, 1, 1, 0.1, 1])
        eta = eta + step
        eta[4] = float(np.clip(eta[4], -1.2, 1.2))
        eta[[3, 5]] = _wrap(eta[[3, 5]])
