"""The allocator under limits, faults, weights, priorities and rate limits, against
``scipy.optimize.lsq_linear`` (bounded-variable least squares) as the independent optimum.

Tolerances: the achieved wrench error may exceed scipy's optimum by 1e-9 of |S tau| + 1 N
(both solvers stop at rounding level: about 1e-13 of the wrench, or of the thrust scale
when the wrench is tiny); "reachable" means scipy's residual is below that. The least-norm
choice among the minimisers (and each priority level) is certified by its KKT conditions
(a convex problem: KKT is sufficient), solved for the multipliers with sign bounds by
lsq_linear; the certificate's residual must be at rounding level of the gradient.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from prop_harness import VEHICLE, n_examples
from scipy.optimize import lsq_linear

import msvctl
from msvctl.control.allocation import AXES

N_THR = VEHICLE.n_thrusters
B = msvctl.Allocator(VEHICLE).B
REL = 1e-9


@st.composite
def problems(draw, max_failed: int = 3):  # type: ignore[no-untyped-def]
    """A wrench (a few N to tens of kN), limits (some one-directional), weights, faults."""
    scale = draw(st.sampled_from([300.0, 1500.0, 5000.0, 20000.0]))
    tau = np.array(draw(st.lists(st.floats(-1.0, 1.0), min_size=6, max_size=6))) * scale
    hi = np.array(draw(st.lists(st.floats(100.0, 1000.0), min_size=N_THR, max_size=N_THR)))
    lo = -np.array(draw(st.lists(st.floats(100.0, 1000.0), min_size=N_THR, max_size=N_THR)))
    one_way = np.array(draw(st.lists(st.booleans(), min_size=N_THR, max_size=N_THR)))
    one_way &= np.array(draw(st.lists(st.integers(0, 3), min_size=N_THR, max_size=N_THR))) == 0
    lo[one_way] = 0.0
    w = draw(st.one_of(st.none(), st.lists(st.floats(0.2, 5.0), min_size=N_THR,
                                            max_size=N_THR).map(np.array)))
    s = draw(st.one_of(st.none(), st.lists(st.floats(0.1, 10.0), min_size=6,
                                            max_size=6).map(np.array)))
    failed = draw(st.lists(st.integers(0, N_THR - 1), max_size=max_failed, unique=True))
    return tau, lo, hi, w, s, sorted(failed)


def _allocator(lo, hi, w, s, failed, **kw):  # type: ignore[no-untyped-def]
    veh = dataclasses.replace(VEHICLE, thrust_min=lo, thrust_max=hi)
    a = msvctl.Allocator(veh, thrust_weights=w, wrench_weights=s, **kw)
    if failed:
        a.set_faults(failed)
    return a


def _box(lo, hi, failed):  # type: ignore[no-untyped-def]
    lo2, hi2 = lo.copy(), hi.copy()
    lo2[failed] = 0.0
    hi2[failed] = 0.0
    return lo2, hi2


def _optimum(A, b, lo, hi):  # type: ignore[no-untyped-def]
    """scipy's bounded least squares (fixed variables removed: lsq_linear needs lo < hi)."""
    free = lo < hi
    x = np.zeros(len(lo))
    if free.any():
        r = lsq_linear(A[:, free], b, bounds=(lo[free], hi[free]), method="bvls", tol=1e-14)
        x[free] = r.x
    return x


def _kkt_residual(T, lo, hi, A, grad):  # type: ignore[no-untyped-def]
    """KKT certificate of a convex level: min ||grad + A' mu - lam|| over mu free, lam >= 0
    at a lower bound, <= 0 at an upper bound, 0 inside (A: the rows the earlier levels fix;
    grad: the level's gradient at T). A zero residual proves T optimal for the level."""
    n = len(T)
    tol = 1e-9 * (np.abs(hi).max() + 1.0)
    at_lo = T <= lo + tol
    at_hi = T >= hi - tol
    k = A.shape[0]
    M = np.hstack([A.T, -np.eye(n)])
    lb = np.concatenate([np.full(k, -np.inf), np.where(at_lo, 0.0, np.where(at_hi, -np.inf, 0.0))])
    ub = np.concatenate([np.full(k, np.inf), np.where(at_hi, 0.0, np.where(at_lo, np.inf, 0.0))])
    both = at_lo & at_hi  # a failed or fixed thruster: any sign
    lb[k:][both], ub[k:][both] = -np.inf, np.inf
    # lsq_linear needs lb < ub: pin "inside" multipliers by dropping their columns
    keep = np.concatenate([np.ones(k, bool), lb[k:] < ub[k:]])
    r = lsq_linear(M[:, keep], -grad, bounds=(lb[keep], ub[keep]), method="bvls", tol=1e-15)
    return float(np.linalg.norm(M[:, keep] @ r.x + grad))


@settings(max_examples=n_examples(60))
@given(p=problems())
def test_wrench_error_is_the_bounded_least_squares_optimum(p) -> None:  # type: ignore[no-untyped-def]
    """||S (B T - tau)|| within 1e-9 |S tau| of scipy's optimum, exact when reachable, never
    worse than clipping the pseudo-inverse; limits never exceeded; failed thrusters 0;
    the iteration budget respected and never exhausted."""
    tau, lo, hi, w, s, failed = p
    a = _allocator(lo, hi, w, s, failed)
    r = a.run(tau)
    sv = np.ones(6) if s is None else s
    lo2, hi2 = _box(lo, hi, failed)
    assert np.all(r.thrust >= lo2) and np.all(r.thrust <= hi2)
    assert np.all(r.thrust[failed] == 0.0)
    A, b = sv[:, None] * B, sv * tau
    ours = np.linalg.norm(A @ r.thrust - b)
    best = np.linalg.norm(A @ _optimum(A, b, lo2, hi2) - b)
    scale = np.linalg.norm(b) + 1.0
    assert ours <= best + REL * scale
    if best <= REL * scale:
        assert ours <= 2 * REL * scale
    # plain clipping of the same (unconstrained least-norm) allocation
    free = msvctl.Allocator(VEHICLE, thrust_limits=False, thrust_weights=w, wrench_weights=s)
    if failed:
        free.set_faults(failed)
    clipped = np.clip(free.run(tau).thrust, lo2, hi2)
    assert ours <= np.linalg.norm(A @ clipped - b) + REL * scale
    assert not r.capped and r.iterations <= a.iteration_limit
    np.testing.assert_allclose(r.tau_achieved, B @ r.thrust, rtol=0, atol=1e-12 * scale + 1e-9)


@settings(max_examples=n_examples(40))
@given(p=problems())
def test_least_norm_among_the_minimisers(p) -> None:  # type: ignore[no-untyped-def]
    """Among the thrusts that reach the optimal wrench, T has the least W-norm (KKT)."""
    tau, lo, hi, w, s, failed = p
    a = _allocator(lo, hi, w, s, failed)
    r = a.run(tau)
    lo2, hi2 = _box(lo, hi, failed)
    wv = np.ones(N_THR) if w is None else w
    grad = wv * r.thrust
    assert _kkt_residual(r.thrust, lo2, hi2, B, grad) <= 1e-7 * (np.linalg.norm(grad) + 1.0)


@settings(max_examples=n_examples(25))
@given(p=problems(max_failed=0))
def test_unsaturated_is_the_pseudo_inverse_bit_for_bit(p) -> None:  # type: ignore[no-untyped-def]
    """Inside the box the answer is B_W^+ tau itself (no iteration), the same bits as the
    allocator without limits."""
    tau, lo, hi, w, _s, _ = p
    tau = tau / (np.abs(tau).max() + 1.0) * 200.0  # mostly inside the +-100..1000 N box
    a = _allocator(lo, hi, w, None, [])
    free = msvctl.Allocator(VEHICLE, thrust_limits=False, thrust_weights=w)
    r, f = a.run(tau), free.run(tau)
    assume(np.all(f.thrust < hi) and np.all(f.thrust > lo))
    assert r.iterations == 0 and r.sat_mask == 0
    assert np.array_equal(r.thrust, f.thrust)


@settings(max_examples=n_examples(40))
@given(p=problems(), first=st.sets(st.integers(0, 5), min_size=1, max_size=4))
def test_priority_axes_served_first(p, first) -> None:  # type: ignore[no-untyped-def]
    """The axes of the first group get the bounded least-squares optimum of their own rows
    (exactly, when they are reachable alone); the rest is the optimum among those."""
    tau, lo, hi, w, s, failed = p
    first = sorted(first)
    rest = [j for j in range(6) if j not in first]
    a = _allocator(lo, hi, w, s, failed, priorities=[[AXES[j] for j in first]])
    r = a.run(tau)
    lo2, hi2 = _box(lo, hi, failed)
    sv = np.ones(6) if s is None else s
    A1, b1 = (sv[:, None] * B)[first], (sv * tau)[first]
    ours1 = np.linalg.norm(A1 @ r.thrust - b1)
    x1 = _optimum(A1, b1, lo2, hi2)
    best1 = np.linalg.norm(A1 @ x1 - b1)
    scale = np.linalg.norm(sv * tau) + 1.0
    assert ours1 <= best1 + REL * scale
    assert not r.capped and r.iterations <= a.iteration_limit
    if rest:
        # second level: optimal among the thrusts that keep the first group's wrench (KKT)
        A2, b2 = (sv[:, None] * B)[rest], (sv * tau)[rest]
        grad = A2.T @ (A2 @ r.thrust - b2)
        res = _kkt_residual(r.thrust, lo2, hi2, A1, grad)
        assert res <= 1e-7 * (np.linalg.norm(A2, 2) * scale + 1.0)


@settings(max_examples=n_examples(30))
@given(p=problems(), rate=st.floats(500.0, 20000.0), dt=st.sampled_from([0.05, 0.1]),
       prev=st.lists(st.floats(-1.0, 1.0), min_size=N_THR, max_size=N_THR))
def test_rate_limit_tightens_the_box(p, rate, dt, prev) -> None:  # type: ignore[no-untyped-def]
    """|T - T_prev| <= rate dt, within the limits, and optimal for the tightened box."""
    tau, lo, hi, w, s, failed = p
    t_prev = np.clip(np.array(prev) * 900.0, lo, hi)
    t_prev[failed] = 0.0
    a = _allocator(lo, hi, w, s, failed, rate_limits=np.full(N_THR, rate))
    r = a.run(tau, t_prev=t_prev, dt=dt)
    lo2, hi2 = _box(lo, hi, failed)
    lo3 = np.maximum(lo2, t_prev - rate * dt)
    hi3 = np.minimum(hi2, t_prev + rate * dt)
    assert np.all(r.thrust >= lo3) and np.all(r.thrust <= hi3)
    sv = np.ones(6) if s is None else s
    A, b = sv[:, None] * B, sv * tau
    best = np.linalg.norm(A @ _optimum(A, b, lo3, hi3) - b)
    assert np.linalg.norm(A @ r.thrust - b) <= best + REL * (np.linalg.norm(b) + 1.0)


@settings(max_examples=n_examples(25))
@given(failed=st.lists(st.integers(0, N_THR - 1), min_size=1, max_size=3, unique=True),
       tau=st.lists(st.floats(-300.0, 300.0), min_size=6, max_size=6).map(np.array))
def test_lost_directions_and_no_leakage(failed, tau) -> None:  # type: ignore[no-untyped-def]
    """The lost directions are exactly the left null space of the healthy B; without limits
    the achieved wrench is tau minus its lost part, so an axis outside every lost direction
    is served exactly (no leakage)."""
    a = msvctl.Allocator(VEHICLE, thrust_limits=False)
    lost = a.set_faults(failed)
    h = np.ones(N_THR, bool)
    h[failed] = False
    Bh = B[:, h]
    assert lost.rank == np.linalg.matrix_rank(Bh)
    V = lost.directions
    assert V.shape == (6 - lost.rank, 6)
    np.testing.assert_allclose(V @ Bh, 0.0, atol=1e-9)
    np.testing.assert_allclose(V @ V.T, np.eye(len(V)), atol=1e-9)
    r = a.run(tau)
    expect = tau - V.T @ (V @ tau)
    np.testing.assert_allclose(r.tau_achieved, expect, atol=1e-8 * (np.abs(tau).max() + 1))
    for j, axis in enumerate(AXES):
        if axis not in lost.axes:
            assert abs(r.tau_achieved[j] - tau[j]) <= 1e-8 * (np.abs(tau).max() + 1)
