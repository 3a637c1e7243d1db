#!/usr/bin/env python3
"""The allocation's wrench weighting and method in closed loop (docs/allocation.md, "The
wrench weighting" and "The direction-preserving method").

DOB-MPC with the scenario's settings, one run each, on ``current_step`` and on the saturated
cut of ``msvctl bench`` (:func:`msvctl.studies.bench.saturation_scenario`, 30 s, the current
against), with ``[allocation] wrench_weights`` = "identity" (the letter's S = I), the
per-axis M_11 / diag(M) (issue 20's measurement), "acceleration" (the default with thrust
limits) and with ``method = "scale"`` (direction-preserving) on the default weighting.
Prints position RMS and max per row and, with ``--json``, writes them.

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
from msvctl.scenario.scenario import Scenario, load_scenario
from msvctl.sim.loop import simulate
from msvctl.studies.bench import saturation_scenario


def variants(sc: Scenario) -> dict[str, dict[str, Any]]:
    """The rows: label -> [allocation] keys to set."""
    d = np.diag(mass_matrix(sc.nominal_vehicle()))
    return {
        "identity": {"wrench_weights": "identity"},
        # issue 20's per-axis weights M_11 / diag(M) (24,200 kg / diag(M) for jiaolong)
        "per-axis M_11 / diag(M)": {"wrench_weights": tuple(float(x) for x in d[0] / d)},
        "acceleration (default)": {"wrench_weights": "acceleration"},
        "scale (direction-preserving)": {"wrench_weights": "acceleration", "method": "scale"},
    }


def measure(sc: Scenario, keys: dict[str, Any]) -> dict[str, float]:
    """Position RMS and max (m) and the saturated share of one DOB-MPC run."""
    s2 = dataclasses.replace(sc, allocation=dataclasses.replace(sc.allocation, **keys))
    r = simulate(s2, "dob-mpc")
    m = r.metrics()
    return {"position_rms_m": float(m["position_error_rms"]),
            "position_max_m": float(m["position_error_max"]),
            "saturation_fraction": float(m["saturation_fraction"])}


def main(argv: list[str] | None = None) -> int:
    """Run every row on both scenarios; print, and write ``--json``."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", default=None)
    args = ap.parse_args(argv)
    scenarios = {"current_step": load_scenario("current_step"),
                 "saturated cut": saturation_scenario(30.0)}
    out: dict[str, Any] = {"controller": "dob-mpc", "rows": []}
    for label, keys in variants(scenarios["current_step"]).items():
        row: dict[str, Any] = {"allocation": label, "keys": {k: (list(v) if isinstance(v, tuple)
                                                               else v) for k, v in keys.items()}}
        for name, sc in scenarios.items():
            row[name] = measure(sc, keys)
            print(f"{label:30s} {name:14s} RMS {1e3 * row[name]['position_rms_m']:7.2f} mm  "
                  f"max {1e3 * row[name]['position_max_m']:7.1f} mm", flush=True)
        out["rows"].append(row)
    if args.json:
        with open(args.json, "w", encoding="utf-8") as f:
            json.dump(out, f, indent=1)
            f.write("\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
