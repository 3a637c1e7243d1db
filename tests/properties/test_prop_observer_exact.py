"""The C observer's recurrence, order 1 and 2 (ndob.h), against an exact numpy oracle.

msv_ndob driven directly with drawn velocities nu_k and drive terms n_k - tau_k: after the
first sample (held at 0, nothing to difference against) the residual is
r_k = (M nu_k - M nu_{k-1}) / h + (n_{k-1} - tau_{k-1}) and, with phi = exp(-Lambda h),
order 1 is W_k = phi W_{k-1} + (1 - phi) r_k, order 2 the cascade of two such sections,
S_k = phi S_{k-1} + (1 - phi) r_k, W_k = phi W_{k-1} + (1 - phi) S_k (letter eq. 3; the
order-2 section of docs/theory.md). The oracle forms the same recurrence in numpy.

Tolerance (both sides double). R bounds |r_k|: 2 |M|_inf max|nu| / h + max|n - tau|. One
sample's rounding of r is at most 16 EPS R (the two six-term products, their difference,
the division and the sum), so a section, a contraction by phi with gain 1 - phi, carries at
most 16 EPS R / (1 - phi) of it and the cascade twice that. phi itself (libm exp against
numpy's) may differ by an ulp: dW/dphi is at most R / (1 - phi)^2 per section, so 2 EPS R /
(1 - phi)^2 more. tol = EPS R (64 / (1 - phi) + 4 / (1 - phi)^2), at least 4x the sum.
"""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from prop_harness import VEHICLE, n_examples

import msvctl
from msvctl._core import backend, check, get, put

EPS = float(np.finfo(float).eps)
M_NOM = msvctl.model.mass_matrix(VEHICLE)


def _run_c(order: int, lam: np.ndarray, h: float, nu: np.ndarray, n: np.ndarray,
           tau: np.ndarray) -> np.ndarray:
    """W_hat of msv_ndob_estimate at each sample, committing (nu_k, n_k, tau_k) after it."""
    be = backend("double")
    o = be.ffi.new("msv_ndob *")
    bw, M = be.ffi.new("msv_real[6]"), be.ffi.new("msv_real[6][6]")
    v, w, nc, tc = (be.ffi.new("msv_real[6]") for _ in range(4))
    put(be, bw, lam)
    put(be, M, M_NOM)
    check(be, be.lib.msv_ndob_init_order(o, bw, h, order), "ndob init")
    out = np.empty_like(nu)
    for k in range(len(nu)):
        put(be, v, nu[k])
        check(be, be.lib.msv_ndob_estimate(o, M, v, w), "estimate")
        out[k] = get(be, w, (6,))
        put(be, nc, n[k])
        put(be, tc, tau[k])
        check(be, be.lib.msv_ndob_commit(o, M, v, nc, tc), "commit")
    return out


def _oracle(order: int, phi: np.ndarray, h: float, nu: np.ndarray, n: np.ndarray,
            tau: np.ndarray) -> np.ndarray:
    w, s = np.zeros(6), np.zeros(6)
    out = np.empty_like(nu)
    for k in range(len(nu)):
        if k > 0:
            r = (M_NOM @ nu[k] - M_NOM @ nu[k - 1]) / h + (n[k - 1] - tau[k - 1])
            if order == 2:
                s = phi * s + (1.0 - phi) * r
                w = phi * w + (1.0 - phi) * s
            else:
                w = phi * w + (1.0 - phi) * r
        out[k] = w
    return out


@settings(max_examples=n_examples(15))
@given(order=st.sampled_from([1, 2]), lam=st.lists(st.floats(0.5, 80.0), min_size=6, max_size=6),
       h=st.sampled_from([0.02, 0.05, 0.1]), steps=st.integers(2, 60),
       seed=st.integers(0, 2**32 - 1))
def test_observer_recurrence_matches_oracle(order, lam, h, steps, seed) -> None:  # type: ignore[no-untyped-def]
    rng = np.random.default_rng(seed)
    nu = rng.uniform(-2.0, 2.0, (steps, 6)) * np.array([1, 1, 1, 0.2, 0.2, 0.2])
    n = rng.uniform(-3000.0, 3000.0, (steps, 6))
    tau = rng.uniform(-3000.0, 3000.0, (steps, 6))
    lam = np.array(lam)
    got = _run_c(order, lam, h, nu, n, tau)
    phi = np.exp(-lam * h)
    want = _oracle(order, phi, h, nu, n, tau)
    R = 2.0 * np.abs(M_NOM).sum(axis=1).max() * np.abs(nu).max() / h + np.abs(n - tau).max()
    tol = EPS * R * (64.0 / (1.0 - phi) + 4.0 / (1.0 - phi) ** 2)
    assert np.all(got[0] == 0.0)  # held: nothing to difference against
    err = np.abs(got - want)
    assert np.all(err <= tol), f"worst |W_C - W_oracle| / tol = {np.max(err / tol):.3g}"


@settings(max_examples=n_examples(10))
@given(lam=st.floats(0.5, 80.0), h=st.sampled_from([0.05, 0.1]),
       r=st.lists(st.floats(-5000.0, 5000.0), min_size=6, max_size=6))
def test_order2_step_response_closed_form(lam, h, r) -> None:  # type: ignore[no-untyped-def]
    """A constant drive term r (nu = 0): order 2 answers W_k = r (1 - phi^k - k (1 - phi)
    phi^k) after k differenced samples (two identical poles: the response of (1 - phi)^2 /
    (1 - phi z^-1)^2 to a step), order 1 r (1 - phi^k); both to the rounding bound above."""
    steps = 40
    r = np.array(r)
    nu = np.zeros((steps, 6))
    n = np.broadcast_to(r, (steps, 6)).copy()
    tau = np.zeros((steps, 6))
    lam6 = np.full(6, lam)
    phi = float(np.exp(-lam * h))
    k = np.arange(steps)[:, None].astype(float)
    R = np.abs(r).max()
    for order, want in (
        (1, r * (1.0 - phi**k)),
        (2, r * (1.0 - phi**k - k * (1.0 - phi) * phi**k)),
    ):
        got = _run_c(order, lam6, h, nu, n, tau)
        # the closed form's own rounding: phi^k to k ulps, times k (1 - phi) <= 1 / e
        tol = EPS * R * (64.0 / (1.0 - phi) + 4.0 / (1.0 - phi) ** 2 + 4.0 * steps)
        assert np.all(np.abs(got - want) <= tol), (order, np.max(np.abs(got - want)) / tol)
