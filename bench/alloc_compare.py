"""Allocation under limits: wrench error against the bounded least-squares optimum, and
DOB-MPC on a saturating scenario with the optimal allocator against plain clipping.

    python bench/alloc_compare.py [--samples 2000] [--seed 0] [--scenario realistic_dive]

Three allocators on the bundled vehicle with its thrust limits, over random wrenches that
saturate (uniform in +-4 x the largest limit per axis), with 0, 1 or 2 failed thrusters:

- ``new``: msvctl's allocator (C, box-constrained least squares, least-norm tie-break);
- ``old``: the redistribution heuristic of msvctl 0.1 before this allocator (fix every
  violator at its limit, never release; re-implemented here in numpy, see ``old_alloc``;
  it agreed with the 0.1 C allocator, built from commit 1e166ea, to 1e-11 N over 500
  random cases);
- ``clip``: the pseudo-inverse clipped to the limits.

The error is (||B T - tau|| - ||B T* - tau||) / ||tau|| with T* from scipy's lsq_linear.
"""

from __future__ import annotations

import argparse

import numpy as np
from scipy.optimize import lsq_linear

import msvctl
from msvctl.scenario.scenario import scenario_replace


def _pinv(B: np.ndarray, use: np.ndarray) -> np.ndarray:
    P = np.zeros((B.shape[1], 6))
    if use.any():
        P[use] = np.linalg.pinv(B[:, use])
    return P


def old_alloc(B: np.ndarray, tau: np.ndarray, lo: np.ndarray, hi: np.ndarray,
              healthy: np.ndarray) -> np.ndarray:
    """The pre-0.2 heuristic: fix violators at their limit, redistribute, never release."""
    n = B.shape[1]
    T = _pinv(B, healthy) @ tau
    fixed = np.zeros(n, bool)
    for _ in range(n):
        viol = healthy & ~fixed & ((T > hi) | (T < lo))
        if not viol.any():
            break
        T[viol] = np.where(T[viol] > hi[viol], hi[viol], lo[viol])
        fixed |= viol
        free = healthy & ~fixed
        if not free.any():
            break
        T[free] = 0.0
        T[free] = (_pinv(B, free) @ (tau - B @ np.where(fixed, T, 0.0)))[free]
    T = np.clip(T, lo, hi)
    T[~healthy] = 0.0
    return T


def wrench_errors(samples: int, seed: int) -> dict[str, np.ndarray]:
    """Excess wrench error of each allocator over random saturated cases."""
    veh = msvctl.load_vehicle("jiaolong")
    rng = np.random.default_rng(seed)
    n = veh.n_thrusters
    out: dict[str, list[float]] = {"new": [], "old": [], "clip": []}
    iters: list[int] = []
    tmax = float(np.max(veh.thrust_max))
    for _ in range(samples):
        failed = rng.choice(n, size=int(rng.integers(0, 3)), replace=False)
        a = msvctl.Allocator(veh)
        if len(failed):
            a.set_faults(failed)
        B = a.B
        healthy = np.ones(n, bool)
        healthy[failed] = False
        lo, hi = veh.thrust_min.copy(), veh.thrust_max.copy()
        lo[~healthy] = hi[~healthy] = 0.0
        tau = rng.uniform(-4.0, 4.0, 6) * tmax
        T_pinv = _pinv(B, healthy) @ tau
        if np.all((T_pinv >= lo) & (T_pinv <= hi)):
            continue  # not saturated
        r = a.run(tau)
        iters.append(r.iterations)
        free = lo < hi
        opt = np.zeros(n)
        opt[free] = lsq_linear(B[:, free], tau, bounds=(lo[free], hi[free]), method="bvls",
                               tol=1e-14).x
        best = np.linalg.norm(B @ opt - tau)
        norm = np.linalg.norm(tau)
        for name, T in (("new", r.thrust), ("old", old_alloc(B, tau, lo, hi, healthy)),
                        ("clip", np.clip(T_pinv, lo, hi))):
            out[name].append((np.linalg.norm(B @ T - tau) - best) / norm)
    res = {k: np.array(v) for k, v in out.items()}
    res["iterations"] = np.array(iters, dtype=float)
    return res


def closed_loop(scenario: str, method: str, controller: str = "dob-mpc",
                plain: bool = False) -> dict[str, float]:
    """``controller`` on ``scenario`` (the full SIL: currents, sensors, events as the file
    says) with ``[allocation] method`` = "optimal" or "clip"; ``plain``: without the file's
    priorities and with ``[guidance] lost_dof = "track"``, so that only the allocation
    method differs from a plain one-level allocator."""
    sc = msvctl.load_scenario(scenario)
    table = {} if plain else dict(sc.raw.get("allocation", {}))
    table["method"] = method
    changes: dict[str, object] = {"allocation": table}
    if plain and "guidance" in sc.raw:
        changes["guidance"] = {"lost_dof": "track"}
    res = msvctl.simulate(scenario_replace(sc, **changes), controller=controller)
    m = res.metrics()
    B = msvctl.model.thruster_matrix(sc.nominal_vehicle())
    werr = np.linalg.norm(res.thrust @ B.T - res.tau, axis=1)
    return {"rms": float(m["position_error_rms"]), "max": float(m["position_error_max"]),
            "sat": float(m["saturation_fraction"]),
            "wrench_err_rms": float(np.sqrt(np.mean(werr**2)))}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=2000)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--scenario", action="append",
                    help="closed-loop scenario (repeatable; default current_step, "
                         "thruster_failure, two_thruster_failure)")
    args = ap.parse_args()
    res = wrench_errors(args.samples, args.seed)
    m = len(res["new"])
    print(f"{m} saturated wrenches (of {args.samples}), 0-2 failed thrusters")
    print("excess wrench error / |tau|   p50        p90        p99        max")
    for name in ("new", "old", "clip"):
        q = np.percentile(res[name], [50, 90, 99, 100])
        print(f"  {name:5s}                    " + "  ".join(f"{x:9.2e}" for x in q))
    print(f"  old worse than clip in {np.mean(res['old'] > res['clip'] + 1e-9) * 100:.1f} % of "
          f"cases; new worse than clip in {np.mean(res['new'] > res['clip'] + 1e-9) * 100:.1f} %")
    it = res["iterations"]
    print(f"  active-set iterations: median {np.median(it):.0f}, p99 {np.percentile(it, 99):.0f},"
          f" max {it.max():.0f}")
    for name in args.scenario or ["current_step", "thruster_failure", "two_thruster_failure"]:
        for plain in (False, True):
            if plain and name != "two_thruster_failure":
                continue
            print(f"DOB-MPC on {name}" + (" (one level, lost_dof track):" if plain else ":"))
            for method in ("optimal", "clip"):
                r = closed_loop(name, method, plain=plain)
                print(f"  {method:8s} position RMS {r['rms']:.3e} m, max {r['max']:.3e} m, "
                      f"saturated {r['sat'] * 100:.1f} % of samples, RMS |B T - tau| "
                      f"{r['wrench_err_rms']:.1f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
