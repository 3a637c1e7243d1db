"""The one-level allocator's warm start and step budget (msv_alloc_run_warm, alloc.h; the
controller's ``alloc_step_iterations``), against what alloc.h promises:

- a budget of k iterations is never exceeded, and a call that is not capped has the
  optimal wrench (``scipy.optimize.lsq_linear`` as the independent optimum);
- whatever the budget, the answer is feasible and never worse than the better of its two
  starts: the clipped pseudo-inverse, and the warm start (t_start clipped into the box with
  the sanitised warm set's thrusters on their bounds), which the solve starts from when it
  is not worse;
- without a budget a warm start changes nothing but the work: the optimal wrench.

Tolerances. Wrench errors as in test_prop_alloc_optimal: 1e-9 of |S tau| + 1 N. "Never
worse" compares objectives e = ||S (B T - tau)||^2 formed in numpy: the C's exit guard
holds its end to rounding_limit(e0, del) = e0 + 2 sqrt(e0) del + del^2 + 1e3 EPS e0 with
del = 256 EPS max_j sum_i |S_j B_ji T_i| (c_src/alloc/box.inc, wrench_rounding), and
numpy's e differs from the C's by the wrench's rounding, below that del again: allowed
e0 + 2 (2 sqrt(e0) D + D^2) + 2e3 EPS e0, D the larger del of the end and the start.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from prop_harness import VEHICLE, n_examples
from scipy.optimize import lsq_linear

import msvctl
from msvctl._core import check, get, put

EPS = float(np.finfo(float).eps)
N = VEHICLE.n_thrusters
B = msvctl.Allocator(VEHICLE).B
REL = 1e-9
masks = st.integers(0, (1 << N) - 1)


@st.composite
def problems(draw):  # type: ignore[no-untyped-def]
    """Saturating wrenches, limits (some one-way), weights and up to two failed thrusters."""
    scale = draw(st.sampled_from([1500.0, 5000.0, 20000.0]))
    tau = np.array(draw(st.lists(st.floats(-1.0, 1.0), min_size=6, max_size=6))) * scale
    hi = np.array(draw(st.lists(st.floats(100.0, 1000.0), min_size=N, max_size=N)))
    lo = -np.array(draw(st.lists(st.floats(100.0, 1000.0), min_size=N, max_size=N)))
    one_way = np.array(draw(st.lists(st.integers(0, 3), min_size=N, max_size=N))) == 0
    lo[one_way] = 0.0
    w = np.array(draw(st.lists(st.floats(0.2, 5.0), min_size=N, max_size=N)))
    s = np.array(draw(st.lists(st.floats(0.1, 10.0), min_size=6, max_size=6)))
    failed = sorted(draw(st.lists(st.integers(0, N - 1), max_size=2, unique=True)))
    return tau, lo, hi, w, s, failed


class Lean:
    """An allocator and its unlimited twin (the pseudo-inverse), msv_alloc_run_warm direct."""

    def __init__(self, lo, hi, w, s, failed) -> None:  # type: ignore[no-untyped-def]
        veh = dataclasses.replace(VEHICLE, thrust_min=lo, thrust_max=hi)
        self.a = msvctl.Allocator(veh, thrust_weights=w, wrench_weights=s)
        self.free = msvctl.Allocator(VEHICLE, thrust_limits=False, thrust_weights=w,
                                     wrench_weights=s)
        if failed:
            self.a.set_faults(failed)
            self.free.set_faults(failed)
        self.lo, self.hi = lo.copy(), hi.copy()
        self.lo[failed] = 0.0
        self.hi[failed] = 0.0
        self.healthy = sum(1 << i for i in range(N) if i not in failed)
        self.s = s
        be = self.be = self.a._be
        self._tau = be.ffi.new("msv_real[6]")
        self._ts = be.ffi.new(f"msv_real[{N}]")
        self._warm = be.ffi.new("msv_alloc_warm *")
        self._out = be.ffi.new("msv_alloc_out *")

    def run(self, tau, t_start, lo_set: int, hi_set: int, budget: int):  # type: ignore[no-untyped-def]
        """(thrust, iterations, capped, warm lo_set, warm hi_set) of one warm call."""
        be = self.be
        put(be, self._tau, tau)
        put(be, self._ts, t_start)
        self._warm.lo_set, self._warm.hi_set = lo_set, hi_set
        check(be, be.lib.msv_alloc_run_warm(self.a._a, self._tau, be.ffi.NULL, 0.0, self._ts,
                                             budget, self._warm, self._out), "run_warm")
        o = self._out
        return (get(be, o.thrust, (N,)), int(o.iterations), bool(o.capped),
                int(self._warm.lo_set), int(self._warm.hi_set))

    def e(self, T, tau) -> float:  # type: ignore[no-untyped-def]
        r = self.s * (B @ T - tau)
        return float(r @ r)

    def clipped(self, tau):  # type: ignore[no-untyped-def]
        return np.clip(self.free.run(tau).thrust, self.lo, self.hi)

    def warm_point(self, t_start, lo_set: int, hi_set: int):  # type: ignore[no-untyped-def]
        """The warm start as alloc.h defines it, or None when its set is empty."""
        both = lo_set & hi_set
        wl, wh = lo_set & self.healthy & ~both, hi_set & self.healthy & ~both
        if (wl | wh) == 0:
            return None
        x = np.clip(np.asarray(t_start, float), self.lo, self.hi)
        for i in range(N):
            if wl >> i & 1:
                x[i] = self.lo[i]
            elif wh >> i & 1:
                x[i] = self.hi[i]
        return x

    def allowed(self, e0: float, *Ts) -> float:  # type: ignore[no-untyped-def]
        D = max(256 * EPS * float(np.max(np.abs(self.s[:, None] * B * T).sum(axis=1)))
                for T in Ts)
        return e0 + 2 * (2 * np.sqrt(e0) * D + D * D) + 2e3 * EPS * e0

    def optimum_error(self, tau) -> float:  # type: ignore[no-untyped-def]
        A, b = self.s[:, None] * B, self.s * tau
        free = self.lo < self.hi
        x = np.zeros(N)
        r = lsq_linear(A[:, free], b, bounds=(self.lo[free], self.hi[free]), method="bvls",
                       tol=1e-14)
        x[free] = r.x
        return float(np.linalg.norm(A @ x - b))


def _check(p: Lean, tau, T, its: int, capped: bool, budget: int, starts) -> None:  # type: ignore[no-untyped-def]
    assert np.all(T >= p.lo) and np.all(T <= p.hi)
    if budget:
        assert its <= budget, f"{its} iterations against a budget of {budget}"
    scale = float(np.linalg.norm(p.s * tau)) + 1.0
    if not capped:
        assert np.sqrt(p.e(T, tau)) <= p.optimum_error(tau) + REL * scale
    e = p.e(T, tau)
    for name, x in starts:
        e0 = p.e(x, tau)
        assert e <= p.allowed(e0, T, x), (
            f"end {e:.6g} above the {name} start {e0:.6g} (budget {budget}, {its} its)")


@settings(max_examples=n_examples(40))
@given(p=problems(), budget=st.integers(0, 6), lo_set=masks, hi_set=masks,
       ts=st.lists(st.floats(-1.2, 1.2), min_size=N, max_size=N))
def test_any_warm_start_any_budget(p, budget, lo_set, hi_set, ts) -> None:  # type: ignore[no-untyped-def]
    """An arbitrary warm start (any thrust, any set): within the budget, feasible, optimal
    when not capped, never worse than the clipped pseudo-inverse nor the warm start."""
    tau, lo, hi, w, s, failed = p
    lean = Lean(lo, hi, w, s, failed)
    t_start = np.array(ts) * np.maximum(hi, -lo)
    T, its, capped, _, _ = lean.run(tau, t_start, lo_set, hi_set, budget)
    starts = [("clipped", lean.clipped(tau))]
    x = lean.warm_point(t_start, lo_set, hi_set)
    if x is not None and not np.all(lean.clipped(tau) == lean.free.run(tau).thrust):
        starts.append(("warm", x))  # (a pseudo-inverse inside the box needs no start)
    _check(lean, tau, T, its, capped, budget, starts)
    if budget == 0:
        assert not capped


@settings(max_examples=n_examples(40))
@given(p=problems(), budget=st.integers(1, 4), drift=st.floats(0.0, 0.2),
       d=st.lists(st.floats(-1.0, 1.0), min_size=6, max_size=6))
def test_sample_to_sample_warm_start(p, budget, drift, d) -> None:  # type: ignore[no-untyped-def]
    """The controller's use: the last sample's optimum and set warm-start the next wrench
    (up to 20 % away). A budgeted call ends no worse than that warm start, within budget."""
    tau, lo, hi, w, s, failed = p
    lean = Lean(lo, hi, w, s, failed)
    T0, _, capped0, wl, wh = lean.run(tau, np.zeros(N), 0, 0, 0)
    assert not capped0
    tau1 = tau + drift * np.abs(tau).max() * np.array(d)
    T, its, capped, _, _ = lean.run(tau1, T0, wl, wh, budget)
    starts = [("clipped", lean.clipped(tau1))]
    x = lean.warm_point(T0, wl, wh)
    if x is not None and not np.all(lean.clipped(tau1) == lean.free.run(tau1).thrust):
        starts.append(("warm", x))
    _check(lean, tau1, T, its, capped, budget, starts)
