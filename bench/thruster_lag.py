#!/usr/bin/env python3
"""The thrusters known to the controller (issue 20, docs/thrusters.md): DOB-MPC on
``realistic_dive`` with a first-order thruster lag in the plant, told and not told.

Runs (one each, the scenario's settings, the C SIL engine):

- ``realistic_dive`` without a lag (the reference);
- the plant's lag tc = 0.3 s and 1 s (``[thruster_dynamics] time_constant``), the controller
  not told (``[allocation] time_constant = 0``), told with the default gain
  (``thruster_lag.toml`` is the 1 s one), and told with the gains of ``GAINS``
  (``[allocation] lag_gain``; 1 = the lag predicted, not compensated; 1,000 = the lag
  inverted over one sample);
- 1 s told with ``[thruster_dynamics] feedback = true`` (the measured mean thrust to
  ``Controller.report_applied``, the lag model fed from it).

Prints position RMS / max (m), the fraction of samples with a thruster at a limit and the
thrust rate (mean |T_k - T_(k-1)| / dt of the commanded thrust, N/s), and the must-show
figures of issue 20; ``--json`` writes them (bench/results/thruster_lag.json, which
tools/docs_tables.py renders into docs/thrusters.md). About 10 s.

Usage: python bench/thruster_lag.py [--json OUT.json]
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

import msvctl
from msvctl.scenario.defaults import controller_defaults
from msvctl.scenario.scenario import load_scenario, scenario_replace

LAGS = (0.3, 1.0)  # s, the plant's time constant
GAINS = (1.0, 2.0, 3.0, 1000.0)  # lag_gain besides the default
KEYS = ("position_error_rms", "position_error_max", "saturation_fraction", "thrust_rate")


def run(tc: float, told: bool, gain: float | None = None, feedback: bool = False) -> dict[str, Any]:
    """One DOB-MPC run of realistic_dive with the plant's lag ``tc`` (0: none)."""
    base = load_scenario("realistic_dive")
    changes: dict[str, Any] = {}
    if tc > 0.0:
        changes["thruster_dynamics"] = {"time_constant": tc, "feedback": feedback}
        alloc = dict(base.raw.get("allocation", {}), time_constant=tc if told else 0.0)
        if gain is not None:
            alloc["lag_gain"] = gain
        changes["allocation"] = alloc
    sc = scenario_replace(base, **changes) if changes else base
    m = msvctl.simulate(sc, "dob-mpc").metrics()
    return {"tc": tc, "told": told, "gain": gain, "feedback": feedback,
            **{k: float(m[k]) for k in KEYS}}  # fmt: skip


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", type=Path, help="write the results here")
    args = ap.parse_args(argv)
    # the shipped scenario is realistic_dive with the 1 s lag, told, the default gain
    shipped = msvctl.simulate("thruster_lag", "dob-mpc").metrics()
    rows = [run(0.0, False)]
    for tc in LAGS:
        rows.append(run(tc, False))
        rows.append(run(tc, True))
        rows.extend(run(tc, True, g) for g in GAINS)
    rows.append(run(1.0, True, None, feedback=True))
    print(f"{'lag (s)':>7} {'told':>5} {'gain':>6} {'fb':>3} {'pos RMS (mm)':>12} "
          f"{'pos max (mm)':>12} {'sat (%)':>8} {'rate (N/s)':>10}")  # fmt: skip
    for r in rows:
        g = "-" if r["gain"] is None else f"{r['gain']:g}"
        print(f"{r['tc']:>7g} {r['told']!s:>5} {g:>6} {'y' if r['feedback'] else 'n':>3} "
              f"{1e3 * r['position_error_rms']:>12.3f} {1e3 * r['position_error_max']:>12.3f} "
              f"{100 * r['saturation_fraction']:>8.2f} {r['thrust_rate']:>10.1f}")  # fmt: skip
    free = rows[0]
    told03 = next(r for r in rows if r["tc"] == 0.3 and r["told"] and r["gain"] is None)
    must = {
        "thruster_lag_saturation_fraction": float(shipped["saturation_fraction"]),
        "thruster_lag_position_rms": float(shipped["position_error_rms"]),
        "lag03_thrust_rate_ratio": told03["thrust_rate"] / free["thrust_rate"],
    }
    sat, rms = must["thruster_lag_saturation_fraction"], must["thruster_lag_position_rms"]
    print(f"thruster_lag (1 s, told): saturated {100 * sat:.2f}"
          f" % of the time (aim < 5 %), position RMS {1e3 * rms:.3f}"
          f" mm (aim <= 5 mm); 0.3 s told: thrust rate {must['lag03_thrust_rate_ratio']:.2f} x "
          "the lag-free run (aim <= 2)")  # fmt: skip
    if args.json is not None:
        out = {"command": "python bench/thruster_lag.py --json bench/results/thruster_lag.json",
               "default_gain": float(controller_defaults()["thrust_lag_gain"]),
               "rows": rows, "must_show": must}  # fmt: skip
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(out, indent=1) + "\n", encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main())
