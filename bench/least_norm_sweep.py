#!/usr/bin/env python3
"""The allocator's least norm on random saturated problems, judged by exact enumeration.

Each problem is the allocation of the bundled vehicle (JIAOLONG geometry, jiaolong.toml):
random thrust limits (100 .. 1000 N each way, about one thruster in eight one-way), random
thrust weights W (0.2 .. 5, or all 1) and wrench weights S (0.1 .. 10, or all 1), 0 to 3
failed thrusters, and a wrench of +-300 .. +-20,000 N (N m) per axis; only saturated
problems (the pseudo-inverse leaves the box) count. The allocator (`msvctl.Allocator`,
cold `msv_alloc_run`) solves each in double and in float.

The judge is independent of the C code: with n = 8 thrusters every active set (each
healthy thruster at its lower bound, at its upper bound, or free: 3^n sets) is solved
exactly (numpy, float64). On the face of an active set, the lexicographic problem (wrench
error first, thrust norm among its minimisers) has the closed-form answer
x_F = c_F (A_F c_F)^+ (b - A_fix x_fix), c = W^-1/2 (the least scaled-norm least-squares
solution); the optimum is the candidate of its own active set (its free thrusters are
inside the box, so it is the face's answer), and every feasible candidate is a feasible
thrust. So the optimum wrench error e* is the least error of the feasible candidates and the
least norm N* = min T' W T among the feasible candidates whose error is e* (to the rounding
of the float64 judge). The pseudo-inverses depend on the free set only (2^n of them);
the 3^n right-hand sides are one batched product.

A problem counts as "above" when the allocator's T' W T > N* (1 + tol); its wrench error is
checked as well (not above e* beyond the judge's rounding and the precision's). In float
the problem the judge solves is the float one (B, limits, weights and wrench rounded to
float32, as the float allocator sees them), so only the solver's arithmetic is judged.

Tolerances. The issue asks relative 1e-6. In double the solver's rounding is about
1e-13 of T' W T, so 1e-6 is far above it. In float (unit roundoff u = 2^-24 = 6.0e-8) the
least norm is stationary along the wrench-keeping directions, so T' W T moves only by the
wrench's own rounding: the optimum's wrench multiplier lambda (scaled) times the wrench's
rounding, relative 2 |lambda| |d y| / T' W T. |d y| is the rounding of S B T, about
n u max_j sum_i |S_j B_ji T_i| (n = 8 terms), and |lambda| |A T| is about T' W T, so the
relative change is about 2 n u k with k = sum |A| |T| / |A T| the sums' cancellation;
with k up to 100 on these problems that is 2 * 8 * 6.0e-8 * 100 = 9.5e-5. The float
tolerance is therefore taken per problem from that bound,
tol_f = 2 (n + 2) u max_j(sum_i |S_j B_ji T_i|) |lambda|_1-ish / N*, computed from the
judge's own optimum (see `float_tolerance`), and the counts above both 1e-6 and that
tolerance are printed and written.

Beside the literal count (never instead of it), each problem above 1e-6 is judged again at
the wrench it delivered: the least norm among the box's thrusts whose wrench is exactly the
allocator's A T (the same enumeration with tau = B T; the judge's own rounding band), in
`above_rel_cases` (its excess both ways) and `above_rel_1e-6_at_delivered_wrench`. A
problem above 1e-6 only there is the least norm of its own wrench, and above N* through the
wrench: a move the band cannot tell from rounding (on a face whose rank the exact geometry
lowers, the float B's rounding-level singular value may keep the face's candidate out of
that band, so this judge can miss a lower norm there; it is a diagnosis, not a certificate).

Usage: nice python bench/least_norm_sweep.py [--problems N] [--seed S] [--json OUT]
       [--precision double|float|both]
Writes bench/results/least_norm.json (default); docs/allocation.md quotes its figures
(tests/test_least_norm_doc.py checks the paragraph against it).
"""

from __future__ import annotations

import argparse
import dataclasses
import functools
import json
import sys
import time
from itertools import product
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

import msvctl

Array = npt.NDArray[np.float64]

ROOT = Path(__file__).resolve().parent.parent
RESULTS = ROOT / "bench" / "results" / "least_norm.json"
REL = 1e-6  # the issue's criterion on T' W T
EPS = {"double": float(np.finfo(np.float64).eps), "float": float(np.finfo(np.float32).eps)}
# the solver's allowance for the rounding of a wrench, in EPS of max_j sum_i |A_ji T_i|
# (c_src/alloc/lean.inc: lean_lost's del, and the exit guard's wrench_rounding in box.inc)
WRENCH_ROUNDING = 256.0


# --------------------------------------------------------------------------------------------
# the exact judge


def exact_optimum(B: Array, S: Array, W: Array, lo: Array, hi: Array, tau: Array,
                  chunk: int = 400, B_exact: Array | None = None,
                  band: Array | None = None) -> tuple[Array, Array, Array, Array]:
    """The optimum of P problems by enumeration of every active set (float64).

    B (6, n); S (P, 6) wrench weights; W (P, n) thrust weights; lo, hi (P, n) the box
    (lo = hi = 0 for a failed thruster); tau (P, 6). Returns (e*, N*, T*, y*): the least
    wrench error ||S (B T - tau)||^2 over the box, the least T' W T among its minimisers,
    that thrust (P, n) and the optimal wrench S B T* (P, 6; unique: the error is strictly
    convex in it). B_exact: the geometry whose exact dependences give each free set's rank
    (default B itself; the float problem's B is the exact one rounded). band (P,): the
    wrench rounding d per axis of the solver judged (None: the float64 judge's own, 1e-11
    of the wrench's sums): the least norm is taken over the candidates whose wrench is
    within d of y* on every axis (a wrench that close cannot be told from the optimum's)."""
    P, n = lo.shape
    ranks = _ranks(np.ascontiguousarray(B if B_exact is None else B_exact,
                                        dtype=np.float64).tobytes(), n)
    e_out, n_out, t_out, y_out = np.empty(P), np.empty(P), np.empty((P, n)), np.empty((P, 6))
    for s0 in range(0, P, chunk):
        sl = slice(s0, min(P, s0 + chunk))
        e_out[sl], n_out[sl], t_out[sl], y_out[sl] = _judge_chunk(
            B, S[sl], W[sl], lo[sl], hi[sl], tau[sl], ranks,
            None if band is None else band[sl])
    return e_out, n_out, t_out, y_out


@functools.cache
def _faces(n: int) -> list[tuple[npt.NDArray[np.bool_], Array]]:
    """Per free set: its free thrusters and every side assignment of the others (s x (n - f)
    of 0 at the lower bound, 1 at the upper): the 3^n active sets grouped by free set."""
    out = []
    for m in range(1 << n):
        free = ((m >> np.arange(n)) & 1).astype(bool)
        k = int((~free).sum())
        sides = np.array(list(product((0.0, 1.0), repeat=k))).reshape(1 << k, k)
        out.append((free, sides))
    return out


@functools.lru_cache(maxsize=8)
def _ranks(B_key: bytes, n: int) -> tuple[int, ...]:
    """The rank of every free set's columns of the exact geometry's B (positive scalings of
    rows and columns by S and W^-1/2 do not change it). Its dependences are exact: the
    smallest nonzero singular value of a subset is 3 % of its largest, the zeros 3e-17 (in
    B rounded to float32 they become 6e-9, and weights can raise that to 3e-6 of the
    weighted matrix while lowering the real ones to 6e-5: no cut separates them safely
    there, so the rank is taken from the exact geometry, and the float problem's
    rounding-level singular values are dropped by it)."""
    B = np.frombuffer(B_key).reshape(6, n)
    return tuple(int(np.linalg.matrix_rank(B[:, free], tol=1e-9 * np.linalg.norm(B[:, free], 2)))
                 if free.any() else 0 for free, _ in _faces(n))


def _face_pinv(M: Array, rank: int) -> Array:
    """The pseudo-inverse of P matrices 6 x f of the given rank: through the Gram (the
    smaller side, inverted by LU: 2 us a matrix instead of 20 for the SVD) when the rank is
    full, else by SVD truncated to the rank (13 of the 255 free sets of this geometry:
    exact dependences of symmetric thrusters)."""
    f = M.shape[-1]
    Mt = np.swapaxes(M, -1, -2)
    if rank == min(6, f):
        if f >= 6:
            return Mt @ np.linalg.inv(M @ Mt)
        return np.linalg.inv(Mt @ M) @ Mt
    U, sv, Vt = np.linalg.svd(M, full_matrices=False)
    Ur, Vr = U[..., :rank], np.swapaxes(Vt, -1, -2)[..., :rank]
    return (Vr / sv[..., None, :rank]) @ np.swapaxes(Ur, -1, -2)


def _judge_chunk(B: Array, S: Array, W: Array, lo: Array, hi: Array, tau: Array,
                 ranks: tuple[int, ...], band: Array | None
                 ) -> tuple[Array, Array, Array, Array]:
    P, n = lo.shape
    A = S[:, :, None] * B[None, :, :]  # (P, 6, n)
    b = S * tau
    c = 1.0 / np.sqrt(W)
    scale = np.maximum(np.abs(lo), np.abs(hi)).max(axis=1) + 1.0
    tb = (1e-9 * scale)[:, None, None]
    healthy = hi > lo  # failed thrusters: lo = hi = 0
    es, ns, sets = [], [], []
    for (free, sides), rank in zip(_faces(n), ranks, strict=True):
        fix = ~free
        f = int(free.sum())
        # the fixed thrusters' wrench and norm: at the lower bounds plus the sides' steps
        A_fix = A[:, :, fix]
        lo_f, hi_f, W_f = lo[:, fix], hi[:, fix], W[:, fix]
        r = (b - np.einsum("pjk,pk->pj", A_fix, lo_f))[:, None, :] - np.matmul(
            sides[None], (A_fix * (hi_f - lo_f)[:, None, :]).transpose(0, 2, 1))  # (P, s, 6)
        nrm = (W_f * lo_f * lo_f).sum(axis=1)[:, None] + np.matmul(
            sides[None], (W_f * (hi_f * hi_f - lo_f * lo_f))[:, :, None])[:, :, 0]
        if f:
            # x_F = c_F (A_F c_F)^+ r, the face's least scaled-norm least-squares answer
            Mp = _face_pinv(A[:, :, free] * c[:, None, free], rank) * c[:, free, None]
            xF = np.matmul(r, Mp.transpose(0, 2, 1))  # (P, s, f)
            ok = np.all((xF >= lo[:, None, free] - tb) & (xF <= hi[:, None, free] + tb), axis=2)
            ok &= ~np.any(free[None, :] & ~healthy, axis=1)[:, None]  # a failed one is fixed
            res = np.matmul(r, np.matmul(A[:, :, free], Mp).transpose(0, 2, 1)) - r
            nrm = nrm + np.einsum("pf,psf->ps", W[:, free], xF * xF)
        else:
            ok = np.ones(r.shape[:2], bool)
            res = -r
        es.append(np.where(ok, (res * res).sum(axis=2), np.inf))
        ns.append(nrm)
        sets.extend((free, row) for row in sides)
    e = np.concatenate(es, axis=1)
    norm = np.concatenate(ns, axis=1)
    e_min = e.min(axis=1)
    # the band: the wrench rounding d per axis of the solver judged (None: the float64
    # judge's own, 1e-11 of the wrench's sums, with cancellation)
    wsum = (np.abs(A) * scale[:, None, None]).sum(axis=2).max(axis=1) + np.abs(b).max(axis=1)
    d = 1e-11 * wsum if band is None else np.maximum(band, 1e-11 * wsum)
    # the candidates whose wrench may be within d of y* on every axis have an error within
    # 6 (2 |r*| d + d^2) of e*; their wrench is formed again and compared with y* (a band on
    # the error alone would admit wrenches sqrt(2 |r*| d) away)
    pre = e <= (e_min + 6.0 * (2.0 * np.sqrt(e_min) * d + d * d))[:, None]
    best = e.argmin(axis=1)
    face_of = np.repeat(np.arange(1 << n), [len(sd) for _, sd in _faces(n)])
    n_opt, x_opt, y_opt = np.empty(P), np.empty((P, n)), np.empty((P, 6))

    def thrust(p: int, k: int) -> Array:
        # candidate k's thrust, formed again (storing every candidate's would take P 3^n n
        # values)
        free, row = sets[k]
        x = np.zeros(n)
        x[~free] = np.where(row == 0.0, lo[p, ~free], hi[p, ~free])
        if free.any():
            Mp = _face_pinv(A[p][:, free] * c[p, free], ranks[face_of[k]]) * c[p, free, None]
            x[free] = Mp @ (b[p] - A[p] @ x)
        return np.clip(x, lo[p], hi[p])

    for p in range(P):
        xb = thrust(p, int(best[p]))
        y_opt[p] = A[p] @ xb
        n_opt[p], x_opt[p] = norm[p, best[p]], xb
        ks = np.flatnonzero(pre[p])
        for k in ks[np.argsort(norm[p, ks])]:
            if norm[p, k] >= n_opt[p]:
                break
            x = thrust(p, int(k))
            if np.all(np.abs(A[p] @ x - y_opt[p]) <= d[p]):
                n_opt[p], x_opt[p] = norm[p, k], x
                break
    return e_min, n_opt, x_opt, y_opt


def multipliers(A: Array, W: Array, lo: Array, hi: Array, T: Array) -> Array:
    """The wrench multipliers of the optimum T (P, 6): A_F' lambda = W_F T_F on its free
    thrusters (strictly inside the box), least squares with the least norm (lambda is not
    unique when fewer than six are free or they are dependent; any valid one gives the
    sensitivity below)."""
    P = T.shape[0]
    out = np.zeros((P, 6))
    tb = 1e-9 * (np.maximum(np.abs(lo), np.abs(hi)).max(axis=1) + 1.0)
    inside = (T > lo + tb[:, None]) & (T < hi - tb[:, None])
    for p in range(P):
        f = inside[p]
        if f.any():
            out[p] = np.linalg.lstsq(A[p][:, f].T, W[p, f] * T[p, f], rcond=1e-9)[0]
    return out


def norm_tolerance(A: Array, lam: Array, T: Array, N: Array, eps: float) -> Array:
    """The relative allowance of T' W T per step of the solver from the wrench's rounding:
    for any feasible T, T' W T - N* >= |T - T*|_W^2 + 2 lambda*' (y - y*) (KKT at the
    optimum: W T* = A' lambda* + mu, mu' (T - T*) >= 0), so a result whose wrench is within
    d_j of y* on axis j can be below N* by 2 sum_j |lambda_j| d_j and is judged against that;
    a step of the solver keeps y to its allowance d_j = 256 EPS sum_i |A_ji T_i|
    (lean_lost, the exit guard). Returns 2 sum_j |lambda_j| d_j / N* (the caller multiplies
    by the steps)."""
    d = WRENCH_ROUNDING * eps * np.abs(A * T[:, None, :]).sum(axis=2)
    return 2.0 * (np.abs(lam) * d).sum(axis=1) / N


# --------------------------------------------------------------------------------------------
# the problems


@dataclasses.dataclass
class Problems:
    """P random saturated-candidate problems (float64 arrays)."""

    tau: Array  # (P, 6)
    lo: Array  # (P, n) before faults
    hi: Array
    W: Array  # (P, n)
    S: Array  # (P, 6)
    failed: list[list[int]]
    w_default: npt.NDArray[np.bool_]
    s_default: npt.NDArray[np.bool_]


def draw(rng: np.random.Generator, P: int, n: int) -> Problems:
    """P problems of the module docstring's distribution."""
    scale = rng.choice([300.0, 1500.0, 5000.0, 20000.0], size=P)
    tau = rng.uniform(-1.0, 1.0, (P, 6)) * scale[:, None]
    hi = rng.uniform(100.0, 1000.0, (P, n))
    lo = -rng.uniform(100.0, 1000.0, (P, n))
    one_way = rng.random((P, n)) < 0.125
    lo[one_way] = 0.0
    w_default = rng.random(P) < 0.5
    W = np.where(w_default[:, None], 1.0, rng.uniform(0.2, 5.0, (P, n)))
    s_default = rng.random(P) < 0.5
    S = np.where(s_default[:, None], 1.0, rng.uniform(0.1, 10.0, (P, 6)))
    nf = rng.integers(0, 4, P)
    failed = [sorted(rng.choice(n, int(k), replace=False).tolist()) for k in nf]
    return Problems(tau, lo, hi, W, S, failed, w_default, s_default)


def _rounded(x: Array, precision: str) -> Array:
    return x.astype(np.float32).astype(np.float64) if precision == "float" else x.copy()


def solve_all(pr: Problems, precision: str, vehicle: msvctl.Vehicle
              ) -> tuple[Array, npt.NDArray[np.bool_], npt.NDArray[np.int64], Array,
                         dict[str, Array]]:
    """The allocator's thrust for every problem; (T, saturated, iterations, B of this
    precision, data as the allocator sees it)."""
    P, n = pr.lo.shape
    T = np.zeros((P, n))
    sat = np.zeros(P, bool)
    iters = np.zeros(P, np.int64)
    Bp = msvctl.Allocator(vehicle, precision=precision).B
    for k in range(P):
        veh = dataclasses.replace(vehicle, thrust_min=pr.lo[k], thrust_max=pr.hi[k])
        a = msvctl.Allocator(veh, thrust_weights=None if pr.w_default[k] else pr.W[k],
                             wrench_weights=None if pr.s_default[k] else pr.S[k],
                             precision=precision)
        if pr.failed[k]:
            a.set_faults(pr.failed[k])
        r = a.run(pr.tau[k])
        T[k] = r.thrust
        sat[k] = r.iterations > 0
        iters[k] = r.iterations
    data = {key: _rounded(getattr(pr, key), precision) for key in ("tau", "lo", "hi", "W", "S")}
    for k, f in enumerate(pr.failed):
        data["lo"][k, f] = 0.0
        data["hi"][k, f] = 0.0
    return T, sat, iters, Bp, data


def judge(pr: Problems, precision: str, vehicle: msvctl.Vehicle,
          B_exact: Array) -> dict[str, Any]:
    """Solve every problem in one precision and judge it; the figures of that precision."""
    t0 = time.perf_counter()
    T, sat, iters, Bp, data = solve_all(pr, precision, vehicle)
    t1 = time.perf_counter()
    eps = EPS[precision]
    A = data["S"][:, :, None] * Bp[None, :, :]
    b = data["S"] * data["tau"]
    # the wrench rounding of the allocator's answer (its own allowance): the band of errors
    # that cannot be told from the optimum's
    d = WRENCH_ROUNDING * eps * (np.abs(A * T[:, None, :]).sum(axis=2) + np.abs(b)).max(axis=1)
    its = iters.astype(float)
    _e_opt, n_opt, t_opt, y_opt = exact_optimum(
        Bp, data["S"], data["W"], data["lo"], data["hi"], data["tau"], B_exact=B_exact, band=d)
    t2 = time.perf_counter()
    y_al = np.einsum("pjn,pn->pj", A, T)
    n_al = (data["W"] * T * T).sum(axis=1)
    rel = (n_al - n_opt) / n_opt
    # the wrench: within the solver's band of y* on every axis, for each of its steps, or
    # within the judge's own rounding of y* (float64 Gram inverses: 1e-11 of the box's
    # wrench sums, as in _judge_chunk), when that is larger (double)
    box = np.maximum(np.abs(data["lo"]), np.abs(data["hi"])).max(axis=1) + 1.0
    floor = 1e-11 * ((np.abs(A) * box[:, None, None]).sum(axis=2).max(axis=1)
                     + np.abs(b).max(axis=1))
    dw = np.maximum((its + 1) * d, floor)
    wrench_bad = np.any(np.abs(y_al - y_opt) > dw[:, None], axis=1)
    lam = multipliers(A, data["W"], data["lo"], data["hi"], t_opt)
    tol = np.maximum(REL, (its + 1) * norm_tolerance(A, lam, t_opt, n_opt, eps))
    s = sat
    # the wrench's error in EPS of its sums (the arithmetic's reach), and the excess of the
    # optimum itself rounded to this precision (the representation's): float's limit is the
    # first, not the second
    sums = np.abs(A * T[:, None, :]).sum(axis=2).max(axis=1)
    werr = np.abs(y_al - y_opt).max(axis=1) / (eps * np.maximum(sums, 1e-300))
    t_round = np.clip(_rounded(t_opt, precision), data["lo"], data["hi"])
    rel_round = ((data["W"] * t_round * t_round).sum(axis=1) - n_opt) / n_opt
    above = s & (rel > REL)
    above_tol = s & (rel > tol)
    worst = int(np.argmax(np.where(s, rel, -np.inf)))
    # the problems above 1e-6 judged again at the wrench they delivered: the least norm among
    # the box's thrusts with exactly the allocator's wrench A T (the same enumeration, its
    # wrench error 0), so what remains is not the wrench's rounding but the norm's own excess
    ab = np.flatnonzero(above)
    rel_at = np.empty(0)
    if ab.size:
        tau_at = np.einsum("jn,pn->pj", Bp, T[ab])
        _e, n_at, _t, _y = exact_optimum(Bp, data["S"][ab], data["W"][ab], data["lo"][ab],
                                         data["hi"][ab], tau_at, B_exact=B_exact)
        rel_at = (n_al[ab] - n_at) / n_at
    out = {
        "problems_drawn": len(sat), "saturated": int(s.sum()),
        "above_rel_1e-6": int(above.sum()), "above_derived_tolerance": int(above_tol.sum()),
        "wrench_not_optimal": int((s & wrench_bad).sum()),
        "above_rel_1e-6_at_delivered_wrench": int((rel_at > REL).sum()),
        "worst_relative_excess": float(rel[worst]), "worst_case": worst,
        "above_rel_cases": [{"index": int(k), "relative_excess": float(rel[k]),
                             "at_delivered_wrench": float(v), "iterations": int(iters[k])}
                            for k, v in zip(ab, rel_at, strict=True)][:50],
        "median_derived_tolerance": float(np.median(tol[s])),
        "max_derived_tolerance": float(tol[s].max()),
        "wrench_error_eps_sums": [float(v) for v in np.percentile(werr[s], [50, 99, 100])],
        "rounded_optimum_worst_excess": float(rel_round[s].max()),
        "solve_s": round(t1 - t0, 1), "judge_s": round(t2 - t1, 1),
        "failing": [_case(pr, k, float(rel[k]), bool(wrench_bad[k]))
                    for k in np.flatnonzero(above_tol | (s & wrench_bad))[:50]],
    }  # fmt: skip
    return out


def _case(pr: Problems, k: int, rel: float, wrench_bad: bool) -> dict[str, Any]:
    return {"index": int(k), "tau": pr.tau[k].tolist(), "thrust_min": pr.lo[k].tolist(),
            "thrust_max": pr.hi[k].tolist(),
            "thrust_weights": None if pr.w_default[k] else pr.W[k].tolist(),
            "wrench_weights": None if pr.s_default[k] else pr.S[k].tolist(),
            "failed": pr.failed[k], "relative_excess": rel, "wrench_not_optimal": wrench_bad}


def main(argv: list[str] | None = None) -> int:
    """Run the sweep; print and write the figures."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--problems", type=int, default=113_000,
                    help="problems drawn (only the saturated ones count)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--precision", choices=("double", "float", "both"), default="both")
    ap.add_argument("--json", type=Path, default=RESULTS)
    ap.add_argument("--batch", type=int, default=10_000)
    args = ap.parse_args(argv)
    vehicle = msvctl.load_vehicle("jiaolong")
    B_exact = msvctl.Allocator(vehicle).B
    precs = ("double", "float") if args.precision == "both" else (args.precision,)
    res: dict[str, Any] = {"problems": args.problems, "seed": args.seed, "rel": REL,
                           "wrench_rounding_eps": WRENCH_ROUNDING}
    rng = np.random.default_rng(args.seed)
    batches = [draw(rng, min(args.batch, args.problems - s0), vehicle.n_thrusters)
               for s0 in range(0, args.problems, args.batch)]
    for prec in precs:
        parts = [judge(pr, prec, vehicle, B_exact) for pr in batches]
        tot: dict[str, Any] = {k: sum(p[k] for p in parts) for k in (
            "problems_drawn", "saturated", "above_rel_1e-6", "above_derived_tolerance",
            "wrench_not_optimal", "above_rel_1e-6_at_delivered_wrench", "solve_s", "judge_s")}
        tot["worst_relative_excess"] = max(p["worst_relative_excess"] for p in parts)
        w = int(np.argmax([p["worst_relative_excess"] for p in parts]))
        tot["worst_case"] = parts[w]["worst_case"] + sum(len(pr.tau) for pr in batches[:w])
        tot["rounded_optimum_worst_excess"] = max(p["rounded_optimum_worst_excess"]
                                                  for p in parts)
        # (percentiles of the batches: the median of their medians and 99th percentiles,
        # the largest maximum)
        we = np.array([p["wrench_error_eps_sums"] for p in parts])
        tot["wrench_error_eps_sums"] = {"p50": float(np.median(we[:, 0])),
                                        "p99": float(np.median(we[:, 1])),
                                        "max": float(we[:, 2].max())}
        tot["max_derived_tolerance"] = max(p["max_derived_tolerance"] for p in parts)
        tot["median_derived_tolerance"] = float(np.median([p["median_derived_tolerance"]
                                                           for p in parts]))
        off = 0
        tot["failing"] = []
        for pr, p in zip(batches, parts, strict=True):
            for c in p["failing"] + p["above_rel_cases"]:
                c["index"] += off
            tot["failing"] += p["failing"]
            tot.setdefault("above_rel_cases", []).extend(p["above_rel_cases"])
            off += len(pr.tau)
        tot["failing"] = tot["failing"][:50]
        tot["above_rel_cases"] = tot["above_rel_cases"][:50]
        res[prec] = tot
        print(f"{prec}: {tot['saturated']} saturated of {tot['problems_drawn']}: "
              f"{tot['above_rel_1e-6']} above the least norm by relative 1e-6, "
              f"{tot['above_derived_tolerance']} above the derived tolerance (median "
              f"{tot['median_derived_tolerance']:.1e}, max {tot['max_derived_tolerance']:.1e}), "
              f"{tot['wrench_not_optimal']} with a wrench beyond the band of y*; "
              f"{tot['above_rel_1e-6_at_delivered_wrench']} above 1e-6 at the wrench "
              f"delivered; worst relative excess {tot['worst_relative_excess']:.2e} (case "
              f"{tot['worst_case']}); "
              f"solve {tot['solve_s']:.0f} s, judge {tot['judge_s']:.0f} s", flush=True)
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        old = json.loads(args.json.read_text()) if args.json.is_file() else {}
        if old.get("problems") == args.problems and old.get("seed") == args.seed:
            old.update(res)
            res = old
        args.json.write_text(json.dumps(res, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
