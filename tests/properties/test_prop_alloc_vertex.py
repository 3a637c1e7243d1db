"""The least-norm level at a degenerate vertex that is not optimal (alloc.c, lean_vertex_ok).

At a degenerate vertex (the free thrusters' rows of rank 5) the wrench multiplier is z + t v
for any t, and the vertex test asks whether one t gives every fixed bound's multiplier the
right sign. Random saturated problems reach such a vertex in about 3 % of solves, and
almost always one that is optimal; one the test must refuse (no such t: a bound has to be
released) came up once in 3,000 random problems and not at all in 14,000 more. Around that
one (JIAOLONG geometry, thruster 5 failed, thruster 0 one-way at its zero bound, weights
0.4 to 4.5, a 200 N wrench) about one draw in twelve is such a vertex when the wrench,
limits and weights are perturbed by up to 5 %. The problem itself is checked on its own,
then its neighbourhood, which also reaches the rounding defect of issue 18's least-norm
part (a vertex the test wrongly proves optimal; the second explicit example).

The answer must be the least W-norm thrust among the wrench minimisers: a convex problem,
so its KKT conditions are sufficient: W T + B' mu - lambda = 0 with lambda_i >= 0 at a lower
bound, <= 0 at an upper one, 0 inside; lsq_linear solves for (mu, lambda) with those signs.
The allocator stops on multipliers at its rounding level tol_n = 256 EPS sqrt(w_max) x
(thrust scale) per thruster (alloc.c, solve_tolerances), in thrust units; in gradient
units (times sqrt(w)) over N thrusters the certificate's residual is at most
N 256 EPS w_max x (largest bound), and lsq_linear's own (tol 1e-15) at most 1e-12 |W T|:
that sum, times 4, is the tolerance. A first check that T minimises the wrench error
(test_prop_alloc_optimal's 1e-9 |S tau| + 1 N) makes the certificate the right one.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from hypothesis import example, given, settings
from hypothesis import strategies as st
from prop_harness import VEHICLE, n_examples
from scipy.optimize import lsq_linear

import msvctl

EPS = float(np.finfo(float).eps)
N = VEHICLE.n_thrusters
B = msvctl.Allocator(VEHICLE).B
FAILED = [5]
TAU = np.array([44.37396281788055, 69.95403335092487, 27.604231865297415, -200.63400303877887,
                -203.773096457696, -74.01780751195733])
LO = np.array([0.0, -415.86377833315925, -428.19322179433595, -330.1912863641935,
               -965.1452747843663, -144.13368584737125, -437.7546126586159, -907.594897689986])
HI = np.array([277.9120242930956, 680.871879040865, 443.9877980639736, 198.94664003613693,
               888.2770878643792, 345.96313715494745, 181.44561063379, 310.98554104636])
W = np.array([1.9291756444664054, 3.5831698110818304, 4.476036630356129, 1.3101009012757887,
              0.626688507094492, 0.4302763403074696, 2.004136112314659, 4.125615375213135])


def _kkt_residual(T: np.ndarray, lo: np.ndarray, hi: np.ndarray, grad: np.ndarray) -> float:
    """min ||grad + B' mu - lambda|| over the multipliers with their signs (module doc)."""
    tol = 1e-9 * (np.abs(hi).max() + 1.0)  # "at a bound": far below any step, far above rounding
    at_lo, at_hi = T <= lo + tol, T >= hi - tol
    M = np.hstack([B.T, -np.eye(N)])
    lb = np.concatenate([np.full(6, -np.inf), np.where(at_lo, 0.0, np.where(at_hi, -np.inf, 0.0))])
    ub = np.concatenate([np.full(6, np.inf), np.where(at_hi, 0.0, np.where(at_lo, np.inf, 0.0))])
    both = at_lo & at_hi  # a failed thruster: any sign
    lb[6:][both], ub[6:][both] = -np.inf, np.inf
    keep = np.concatenate([np.ones(6, bool), lb[6:] < ub[6:]])  # lambda = 0 inside: dropped
    r = lsq_linear(M[:, keep], -grad, bounds=(lb[keep], ub[keep]), method="bvls", tol=1e-15)
    return float(np.linalg.norm(M[:, keep] @ r.x + grad))


def _least_norm_checked(tau: np.ndarray, lo: np.ndarray, hi: np.ndarray, w: np.ndarray) -> None:
    a = msvctl.Allocator(dataclasses.replace(VEHICLE, thrust_min=lo, thrust_max=hi),
                         thrust_weights=w)
    a.set_faults(FAILED)
    r = a.run(tau)
    lo, hi = lo.copy(), hi.copy()
    lo[FAILED] = hi[FAILED] = 0.0
    assert np.all(r.thrust >= lo) and np.all(r.thrust <= hi) and not r.capped
    free = lo < hi
    opt = lsq_linear(B[:, free], tau, bounds=(lo[free], hi[free]), method="bvls", tol=1e-14)
    best = np.linalg.norm(B[:, free] @ opt.x - tau)
    assert np.linalg.norm(B @ r.thrust - tau) <= best + 1e-9 * np.linalg.norm(tau) + 1.0
    grad = w * r.thrust
    tol = 4 * (N * 256 * EPS * w.max() * np.abs(np.concatenate([lo, hi])).max()
               + 1e-12 * np.linalg.norm(grad))
    res = _kkt_residual(r.thrust, lo, hi, grad)
    assert res <= tol, f"not the least norm: KKT residual {res:.3g} > {tol:.3g}"


def test_least_norm_at_a_vertex_the_test_must_refuse() -> None:
    """The problem itself: the clipped start's path reaches the degenerate vertex with
    thruster 0 at its upper limit, which no t proves optimal; the least norm has it at 0."""
    _least_norm_checked(TAU, LO, HI, W)


perturb = st.lists(st.floats(-0.05, 0.05), min_size=6 + 3 * N, max_size=6 + 3 * N)


@settings(max_examples=n_examples(40))
@given(p=perturb)
@example(p=[0.0] * (6 + 3 * N))
@example(p=[0.0] * (6 + 2 * N + 3) + [0.03125] + [0.0] * (N - 4))
def test_least_norm_around_that_vertex(p) -> None:  # type: ignore[no-untyped-def]
    """Wrench, limits and weights within 5 % of that problem (one draw in twelve reaches a
    vertex the test must refuse). The second example (thruster 3's weight 3.125 % up) is
    the rounding defect of issue 18: the vertex test took a rounding-level slope for a real
    one and proved the vertex optimal, T'WT 72 % above the least (2.10e6 against 1.22e6)."""
    f = np.array(p)
    _least_norm_checked(TAU * (1 + f[:6]), LO * (1 + f[6:6 + N]), HI * (1 + f[6 + N:6 + 2 * N]),
                        W * (1 + f[6 + 2 * N:]))
