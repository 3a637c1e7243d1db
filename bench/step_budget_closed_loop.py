#!/usr/bin/env python3
"""What a step budget costs in closed loop: the sea scenarios with alloc_step_iter = 1, 2, 3
against no budget (0), DOB-MPC, host double build.

For each scenario and budget: the samples whose thrust differs from the unbudgeted run's
(by more than 1e-6 N), the largest difference, and the mean and max of the wrench error
|tau - B T| against the unbudgeted run's. docs/firmware.md ("A bounded worst-case step")
quotes it for the choice of the default budget (MSV_CTRL_STEP_ITER_DEFAULT).

Usage: python bench/step_budget_closed_loop.py [--json OUT.json] [--scenarios ...]
       [--budgets 1 2 3]
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

import numpy as np

import msvctl
from msvctl.scenario.scenario import scenario_replace

SCENARIOS = ("current_step", "dropouts", "noisy_sensors", "station_keeping", "realistic_dive")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", type=Path)
    ap.add_argument("--scenarios", nargs="+", default=list(SCENARIOS))
    ap.add_argument("--budgets", nargs="+", type=int, default=[1, 2, 3])
    args = ap.parse_args(argv)
    rows: list[dict[str, Any]] = []
    for name in args.scenarios:
        sc = msvctl.load_scenario(name)
        runs = {b: msvctl.simulate(scenario_replace(sc, **{"allocation.step_iterations": b}),
                                   "dob-mpc") for b in [0, *args.budgets]}  # fmt: skip
        base = runs[0]
        e0 = np.linalg.norm(base.tau - base.tau_achieved, axis=1)
        for b in args.budgets:
            r = runs[b]
            d = np.abs(r.thrust - base.thrust).max(axis=1)
            e = np.linalg.norm(r.tau - r.tau_achieved, axis=1)
            row = {
                "scenario": name, "alloc_step_iter": b, "steps": int(d.size),
                "saturated_steps_unbudgeted": int((base.sat_mask != 0).sum()),
                "samples_differ": int((d > 1e-6).sum()), "thrust_diff_max": float(d.max()),
                "wrench_error_mean": float(e.mean()),
                "wrench_error_mean_unbudgeted": float(e0.mean()),
                "wrench_error_max": float(e.max()), "wrench_error_max_unbudgeted": float(e0.max()),
                "position_rms": [float(x) for x in r.rms()[:3]],
                "position_rms_unbudgeted": [float(x) for x in base.rms()[:3]],
            }  # fmt: skip
            rows.append(row)
            rel = row["wrench_error_mean"] / max(row["wrench_error_mean_unbudgeted"], 1e-300) - 1
            print(f"{name:16s} alloc_step_iter {b}: {row['samples_differ']:5d} of {d.size} samples "
                  f"differ (saturated unbudgeted: {row['saturated_steps_unbudgeted']}; max "
                  f"{row['thrust_diff_max']:.1f} N); wrench error mean "
                  f"{row['wrench_error_mean']:.2f} N vs "
                  f"{row['wrench_error_mean_unbudgeted']:.2f} ({100 * rel:+.2f} %)",
                  flush=True)  # fmt: skip
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps({"rows": rows}, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
