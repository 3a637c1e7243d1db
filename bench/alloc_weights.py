#!/usr/bin/env python3
"""The allocation's wrench weighting and method in closed loop (docs/allocation.md, "The
wrench weighting" and "The direction-preserving method").

DOB-MPC with the scenario's settings, one run each, on ``current_step``, on the saturated
cut of ``msvctl bench`` (:func:`msvctl.studies.bench.saturation_scenario`, 30 s, the current
against) and on that cut with the current across (:func:`cross_current_cut`), with
``[allocation] wrench_weights`` = "identity" (the letter's S = I), the
per-axis M_11 / diag(M) (issue 20's measurement), "acceleration" (the default with thrust
limits) at attitude lengths l (roll / pitch / yaw) of 1 m (S = M^-1 alone) and below
(``[allocation] attitude_length``; the row without it is the vehicle file's value, the
default), and with ``method = "scale"`` (direction-preserving) on the default weighting.
Prints position RMS and max and the attitude RMS per row, and the row of the choice rule
(:func:`minimax`, which picked the vehicle file's attitude lengths), and with ``--json``
writes them.

Usage: python bench/alloc_weights.py [--json bench/results/alloc_weights.json]
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from typing import Any

import numpy as np

from msvctl.model.dynamics import mass_matrix
from msvctl.scenario.scenario import Scenario, load_scenario, scenario_replace
from msvctl.sim.loop import simulate
from msvctl.studies.bench import saturation_scenario

#: The attitude lengths of the study (m per rad, roll, pitch, yaw): ones are S = M^-1 alone
ATTITUDE_LENGTHS: tuple[tuple[float, float, float], ...] = (
    (1.0, 1.0, 1.0), (0.7, 0.7, 0.7), (0.5, 0.5, 0.5), (0.35, 0.35, 0.35), (0.25, 0.25, 0.25),
    (1.0, 1.0, 2.0), (0.7, 0.7, 2.0), (0.7, 0.7, 3.0), (0.5, 0.5, 1.0), (0.5, 0.5, 2.0),
    (0.5, 0.5, 3.0), (0.35, 0.35, 2.0),
)


def cross_current_cut(duration: float = 30.0) -> Scenario:
    """The saturated cut with its 0.3 m/s current across the first leg (from the west,
    ``step_velocity = [0, 0.3, 0]``) instead of against it: beyond the thrust the hull's
    side needs, so the test of what a weighting gives up first."""
    return scenario_replace(saturation_scenario(duration),
                            **{"current.step_velocity": [0.0, 0.3, 0.0]})


def variants(sc: Scenario) -> dict[str, dict[str, Any]]:
    """The rows: label -> [allocation] keys to set."""
    veh = sc.nominal_vehicle()
    d = np.diag(mass_matrix(veh))
    rows: dict[str, dict[str, Any]] = {
        "identity": {"wrench_weights": "identity"},
        # issue 20's per-axis weights M_11 / diag(M) (24,200 kg / diag(M) for jiaolong)
        "per-axis M_11 / diag(M)": {"wrench_weights": tuple(float(x) for x in d[0] / d)},
    }
    for ell in ATTITUDE_LENGTHS:
        label = "acceleration, l = " + " / ".join(f"{x:g}" for x in ell) + " m"
        if ell == veh.attitude_length:
            rows[label + " (default)"] = {"wrench_weights": "acceleration"}
        else:
            rows[label] = {"wrench_weights": "acceleration", "attitude_length": ell}
    rows["scale (direction-preserving)"] = {"wrench_weights": "acceleration", "method": "scale"}
    return rows


def measure(sc: Scenario, keys: dict[str, Any]) -> dict[str, float]:
    """Position RMS and max (m), attitude RMS (rad, the norm of roll, pitch and yaw's
    errors) and the saturated share of one DOB-MPC run."""
    s2 = dataclasses.replace(sc, allocation=dataclasses.replace(sc.allocation, **keys))
    r = simulate(s2, "dob-mpc")
    m = r.metrics()
    att = np.linalg.norm(r.error()[:, 3:6], axis=1)
    return {"position_rms_m": float(m["position_error_rms"]),
            "position_max_m": float(m["position_error_max"]),
            "attitude_rms_rad": float(np.sqrt(np.mean(att**2))),
            "saturation_fraction": float(m["saturation_fraction"])}


def minimax(rows: list[dict[str, Any]], runs: list[str]) -> dict[str, Any]:
    """The choice rule of the vehicle's attitude lengths: among the "acceleration" rows
    without another method, the one whose largest ratio of position RMS to the best row's
    (over all rows, per run) is least, ties (to 1e-6) broken by the least departure from
    S = M^-1 (sum |ln l|): the weighting that is never far from the best on any of the runs,
    and no further from the law's own than that needs. Returns its label,
    attitude lengths and that ratio (and each row's)."""
    best = {r: min(row[r]["position_rms_m"] for row in rows) for r in runs}
    ratios, means = {}, {}
    for row in rows:
        if row["keys"].get("wrench_weights") == "acceleration" and "method" not in row["keys"]:
            q = [row[r]["position_rms_m"] / best[r] for r in runs]
            ratios[row["allocation"]] = max(q)
            means[row["allocation"]] = sum(q) / len(q)
    # ties of the worst ratio (rows that differ only on an axis the worst run does not use,
    # equal to rounding) are broken by the least departure from the law's own weighting
    # (l = 1, S = M^-1): sum |ln l|
    dep = {row["allocation"]: float(np.sum(np.abs(np.log(row["attitude_length"]))))
           for row in rows if row["allocation"] in ratios}
    pick = min(ratios, key=lambda k: (round(ratios[k], 6), dep[k]))
    row = next(r for r in rows if r["allocation"] == pick)
    return {"allocation": pick, "attitude_length": row.get("attitude_length"),
            "worst_ratio": ratios[pick], "ratios": ratios, "means": means}


def main(argv: list[str] | None = None) -> int:
    """Run every row on the three runs; print, and write ``--json`` (with the minimax row)."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", default=None)
    args = ap.parse_args(argv)
    scenarios = {"current_step": load_scenario("current_step"),
                 "saturated cut": saturation_scenario(30.0),
                 "cross-current cut": cross_current_cut(30.0)}
    out: dict[str, Any] = {"controller": "dob-mpc", "rows": []}
    default_lengths = scenarios["current_step"].nominal_vehicle().attitude_length
    out["vehicle_attitude_length"] = list(default_lengths)
    for label, keys in variants(scenarios["current_step"]).items():
        row: dict[str, Any] = {"allocation": label, "keys": {k: (list(v) if isinstance(v, tuple)
                                                               else v) for k, v in keys.items()}}
        if keys.get("wrench_weights") == "acceleration":
            row["attitude_length"] = list(keys.get("attitude_length", default_lengths))
        for name, sc in scenarios.items():
            row[name] = measure(sc, keys)
            print(f"{label:44s} {name:17s} RMS {1e3 * row[name]['position_rms_m']:7.2f} mm  "
                  f"max {1e3 * row[name]['position_max_m']:7.1f} mm  attitude RMS "
                  f"{1e3 * row[name]['attitude_rms_rad']:6.2f} mrad", flush=True)
        out["rows"].append(row)
    out["minimax"] = minimax(out["rows"], list(scenarios))
    mm = out["minimax"]
    print(f"minimax attitude lengths: {mm['allocation']} (its position RMS at most "
          f"{mm['worst_ratio']:.2f} x the best row's on every run)")
    if args.json:
        with open(args.json, "w", encoding="utf-8") as f:
            json.dump(out, f, indent=1)
            f.write("\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
