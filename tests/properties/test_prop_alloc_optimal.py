"""The allocator under limits, faults, weights, priorities and rate limits, against
``scipy.optimize.lsq_linear`` (bounded-variable least squares) as the independent optimum.

Tolerances: the achieved wrench error may exceed scipy's optimum by 1e-9 of |S tau| + 1 N
(both solvers stop at rounding level: about 1e-13 of the wrench, or of the thrust scale
when the wrench is tiny); "reachable" means scipy's residual is below that. The least-norm
choice among the minimisers (and each priority level) is certified by its KKT conditions
(a convex problem: KKT is sufficient), solved for the multipliers with sign bounds by
lsq_linear; the certificate's residual must be at rounding level of the gradient. Every
reference solve's status is checked (``_lsq``): a failed or unconverged one fails the test,
it never passes silently.

Every property runs in both builds (``precision``: the double and the float cffi module).
The float allocator sees the problem rounded to float32 (B, limits, weights, wrench), and
the references are solved on that rounded problem, so only the solver's arithmetic is
judged. Its tolerances are those of double or, when larger, the solver's own allowance in
the precision's EPS (``_rel``): a step may move the wrench by 256 EPS of its sums
(c_src/alloc.c, lean_lost and the exit guard), over at most ``iterations + 1`` steps; with
the sums at most 64 |S tau| + the box's wrench here, 256 (iterations + 1) EPS relative. The
KKT certificate of the least norm takes the same allowance relative to the gradient.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from prop_harness import VEHICLE, n_examples
from scipy.optimize import lsq_linear

import msvctl
from msvctl.control.allocation import AXES

N_THR = VEHICLE.n_thrusters
B = msvctl.Allocator(VEHICLE).B
REL = 1e-9
PRECISIONS = ("double", "float")
EPS = {"double": float(np.finfo(np.float64).eps), "float": float(np.finfo(np.float32).eps)}
B_OF = {p: msvctl.Allocator(VEHICLE, precision=p).B for p in PRECISIONS}


def _rel(precision: str, iterations: int, double_rel: float = REL) -> float:
    """The relative tolerance of a precision (module docstring)."""
    return max(double_rel, 256.0 * (iterations + 1) * EPS[precision])


def _scale(precision: str, A, b, lo, hi) -> float:  # type: ignore[no-untyped-def]
    """The wrench scale of the tolerances: |S tau| + 1 in double (the tolerance 1e-9 of it
    is far above rounding), and in float also the box's wrench sums, the scale of the
    solver's rounding (max_j sum_i |A_ji| max|T_i|)."""
    extra = np.abs(A).sum(axis=1).max() * max(np.abs(lo).max(), np.abs(hi).max())
    return float(np.linalg.norm(b) + (extra if precision == "float" else 0.0) + 1.0)


def _as(precision: str, x):  # type: ignore[no-untyped-def]
    """x as the build holds it (float: rounded to float32), in float64; None stays None."""
    if x is None or precision == "double":
        return x
    return np.asarray(x, dtype=np.float32).astype(np.float64)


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


def _allocator(lo, hi, w, s, failed, precision="double", **kw):  # type: ignore[no-untyped-def]
    veh = dataclasses.replace(VEHICLE, thrust_min=lo, thrust_max=hi)
    a = msvctl.Allocator(veh, thrust_weights=w, wrench_weights=s, precision=precision, **kw)
    if failed:
        a.set_faults(failed)
    return a


def _box(lo, hi, failed):  # type: ignore[no-untyped-def]
    lo2, hi2 = lo.copy(), hi.copy()
    lo2[failed] = 0.0
    hi2[failed] = 0.0
    return lo2, hi2


def _lsq(A, b, bounds, tol):  # type: ignore[no-untyped-def]
    """lsq_linear (bvls) with its status checked: a reference that did not converge
    (status 0: the iteration limit; negative: failure) fails the test. The limit is 100
    times scipy's default (the variable count), which a degenerate problem of 8 variables
    reached: an active-set method ends in finitely many steps, so only a cycling reference
    stops there."""
    r = lsq_linear(A, b, bounds=bounds, method="bvls", tol=tol, max_iter=100 * A.shape[1])
    assert r.success and r.status > 0, f"reference lsq_linear failed: {r.status} {r.message}"
    return r


def _optimum(A, b, lo, hi):  # type: ignore[no-untyped-def]
    """scipy's bounded least squares (fixed variables removed: lsq_linear needs lo < hi)."""
    free = lo < hi
    x = np.zeros(len(lo))
    if free.any():
        x[free] = _lsq(A[:, free], b, (lo[free], hi[free]), 1e-14).x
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
    r = _lsq(M[:, keep], -grad, (lb[keep], ub[keep]), 1e-15)
    return float(np.linalg.norm(M[:, keep] @ r.x + grad))


@pytest.mark.parametrize("precision", PRECISIONS)
@settings(max_examples=n_examples(60))
@given(p=problems())
def test_wrench_error_is_the_bounded_least_squares_optimum(p, precision) -> None:  # type: ignore[no-untyped-def]
    """||S (B T - tau)|| within 1e-9 |S tau| of scipy's optimum (float: the solver's
    allowance), exact when reachable, never worse than clipping the pseudo-inverse; limits
    never exceeded; failed thrusters 0; the iteration budget respected and never exhausted."""
    tau, lo, hi, w, s, failed = p
    a = _allocator(lo, hi, w, s, failed, precision)
    r = a.run(tau)
    tau, lo, hi, w, s = (_as(precision, x) for x in (tau, lo, hi, w, s))
    Bp = B_OF[precision]
    rel = _rel(precision, r.iterations)
    sv = np.ones(6) if s is None else s
    lo2, hi2 = _box(lo, hi, failed)
    assert np.all(r.thrust >= lo2) and np.all(r.thrust <= hi2)
    assert np.all(r.thrust[failed] == 0.0)
    A, b = sv[:, None] * Bp, sv * tau
    ours = np.linalg.norm(A @ r.thrust - b)
    best = np.linalg.norm(A @ _optimum(A, b, lo2, hi2) - b)
    scale = _scale(precision, A, b, lo2, hi2)
    assert ours <= best + rel * scale
    if best <= rel * scale:
        assert ours <= 2 * rel * scale
    # plain clipping of the same (unconstrained least-norm) allocation
    free = msvctl.Allocator(VEHICLE, thrust_limits=False, thrust_weights=w, wrench_weights=s,
                            precision=precision)
    if failed:
        free.set_faults(failed)
    clipped = np.clip(free.run(tau).thrust, lo2, hi2)
    assert ours <= np.linalg.norm(A @ clipped - b) + rel * scale
    assert not r.capped and r.iterations <= a.iteration_limit
    np.testing.assert_allclose(r.tau_achieved, Bp @ r.thrust, rtol=0,
                               atol=max(1e-12, 64 * EPS[precision]) * scale + 1e-9)


@pytest.mark.parametrize("precision", PRECISIONS)
@settings(max_examples=n_examples(40))
@given(p=problems())
def test_least_norm_among_the_minimisers(p, precision) -> None:  # type: ignore[no-untyped-def]
    """Among the thrusts that reach the optimal wrench, T has the least W-norm (KKT)."""
    tau, lo, hi, w, s, failed = p
    a = _allocator(lo, hi, w, s, failed, precision)
    r = a.run(tau)
    tau, lo, hi, w, s = (_as(precision, x) for x in (tau, lo, hi, w, s))
    lo2, hi2 = _box(lo, hi, failed)
    wv = np.ones(N_THR) if w is None else w
    grad = wv * r.thrust
    tol = _rel(precision, r.iterations, 1e-7)
    assert _kkt_residual(r.thrust, lo2, hi2, B_OF[precision], grad) <= tol * (
        np.linalg.norm(grad) + 1.0)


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


@pytest.mark.parametrize("precision", PRECISIONS)
@settings(max_examples=n_examples(40))
@given(p=problems(), first=st.sets(st.integers(0, 5), min_size=1, max_size=4))
def test_priority_axes_served_first(p, first, precision) -> None:  # type: ignore[no-untyped-def]
    """The axes of the first group get the bounded least-squares optimum of their own rows
    (exactly, when they are reachable alone); the rest is the optimum among those."""
    tau, lo, hi, w, s, failed = p
    first = sorted(first)
    rest = [j for j in range(6) if j not in first]
    a = _allocator(lo, hi, w, s, failed, precision, priorities=[[AXES[j] for j in first]])
    r = a.run(tau)
    tau, lo, hi, w, s = (_as(precision, x) for x in (tau, lo, hi, w, s))
    Bp = B_OF[precision]
    rel = _rel(precision, r.iterations)
    lo2, hi2 = _box(lo, hi, failed)
    sv = np.ones(6) if s is None else s
    A1, b1 = (sv[:, None] * Bp)[first], (sv * tau)[first]
    ours1 = np.linalg.norm(A1 @ r.thrust - b1)
    x1 = _optimum(A1, b1, lo2, hi2)
    best1 = np.linalg.norm(A1 @ x1 - b1)
    scale = _scale(precision, sv[:, None] * Bp, sv * tau, lo2, hi2)
    assert ours1 <= best1 + rel * scale
    assert not r.capped and r.iterations <= a.iteration_limit
    if rest:
        # second level: optimal among the thrusts that keep the first group's wrench (KKT)
        A2, b2 = (sv[:, None] * Bp)[rest], (sv * tau)[rest]
        grad = A2.T @ (A2 @ r.thrust - b2)
        res = _kkt_residual(r.thrust, lo2, hi2, A1, grad)
        assert res <= _rel(precision, r.iterations, 1e-7) * (np.linalg.norm(A2, 2) * scale + 1.0)


@pytest.mark.parametrize("precision", PRECISIONS)
@settings(max_examples=n_examples(30))
@given(p=problems(), rate=st.floats(500.0, 20000.0), dt=st.sampled_from([0.05, 0.1]),
       prev=st.lists(st.floats(-1.0, 1.0), min_size=N_THR, max_size=N_THR))
def test_rate_limit_tightens_the_box(p, rate, dt, prev, precision) -> None:  # type: ignore[no-untyped-def]
    """|T - T_prev| <= rate dt, within the limits, and optimal for the tightened box."""
    tau, lo, hi, w, s, failed = p
    t_prev = np.clip(np.array(prev) * 900.0, lo, hi)
    t_prev[failed] = 0.0
    a = _allocator(lo, hi, w, s, failed, precision, rate_limits=np.full(N_THR, rate))
    r = a.run(tau, t_prev=t_prev, dt=dt)
    tau, lo, hi, w, s, t_prev = (_as(precision, x) for x in (tau, lo, hi, w, s, t_prev))
    lo2, hi2 = _box(lo, hi, failed)
    # the window as the build forms it (rate dt and t_prev +- it in its precision)
    rdt = float(_as(precision, np.array(_as(precision, np.array(rate))[()] *
                                        _as(precision, np.array(dt))[()])))
    lo3 = np.maximum(lo2, _as(precision, t_prev - rdt))
    hi3 = np.minimum(hi2, _as(precision, t_prev + rdt))
    assert np.all(r.thrust >= lo3) and np.all(r.thrust <= hi3)
    sv = np.ones(6) if s is None else s
    A, b = sv[:, None] * B_OF[precision], sv * tau
    best = np.linalg.norm(A @ _optimum(A, b, lo3, hi3) - b)
    assert np.linalg.norm(A @ r.thrust - b) <= best + _rel(precision, r.iterations) * _scale(
        precision, A, b, lo3, hi3)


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
