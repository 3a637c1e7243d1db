#!/usr/bin/env python3
"""The letter's controllers against their peers at matched operating points (docs/peers.md).

Every row runs the letter's scenario (``paper``) with the letter's settings except one
setting of one controller, read from bench/peers/matched_peers.toml (one home for every
number of this comparison; the letter's settings stay the defaults of ``msvctl paper``):

- ``dob-mpc-letter``, ``dob-nmpc``: the letter's DOB-MPC (Tp = 2 s) and the NMPC peer with
  its defaults (docs/nmpc.md);
- ``dob-mpc-matched``: DOB-MPC at the Tp whose closed-loop bandwidth matches the NMPC's
  (``[dob_mpc] matched_Tp``), measured on the probe scenario ``[bandwidth] probe``: per
  axis the IAE time T_j = integral |e_j| dt / |e_j(0)| of the response to a start off a
  station, their geometric mean over the six axes per controller, and the ratio
  T(DOB-MPC at matched_Tp) / T(DOB-NMPC), which must lie within 1 +- ``tolerance``;
- ``i-mpc-letter``, ``i-mpc-scaled``: K_I = 50 (the letter's) and K_I = k_a M_11 with
  k_a = k0 k1 / ``[i_mpc] accel_gain_margin`` (k0, k1 the MPC gains at the letter's Tp,
  M_11 the nominal surge mass with added mass: the smallest diagonal entry of M);
- ``dob-smc-letter``, ``dob-smc-layer``: sign() and ``[dob_smc] boundary_layer``.

Per row: the RMS of the six errors after the scenario's settle time, the position error's
maximum, the thrust rate and the chattering index (msvctl.sim.metrics), and the command that
reproduces the row alone. The NMPC rows (CasADi/IPOPT, about a minute each, and minutes
once to compile) are why this is a bench script, not a test.

Usage: nice python bench/matched_peers.py [--json bench/results/matched_peers.json]
       [--settings FILE] [--row NAME]
``--row NAME`` runs that row only (and the bandwidth probe for ``dob-mpc-matched`` and
``dob-nmpc``) and prints it; without it every row is run and, with ``--json``, written.
tools/docs_tables.py renders docs/peers.md's table from the results file.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import tomllib
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from msvctl.control.controller import mpc_gains
from msvctl.model.dynamics import mass_matrix
from msvctl.scenario.scenario import Scenario, load_scenario, scenario_replace
from msvctl.sim.loop import simulate

HERE = Path(__file__).resolve().parent
SETTINGS = HERE / "peers" / "matched_peers.toml"
ROWS = ("dob-mpc-letter", "dob-mpc-matched", "dob-nmpc", "i-mpc-letter", "i-mpc-scaled",
        "dob-smc-letter", "dob-smc-layer")  # fmt: skip
#: the rows whose bandwidth the probe measures, and the controller and Tp of each
PROBED = {"dob-mpc-letter": "dob-mpc", "dob-mpc-matched": "dob-mpc", "dob-nmpc": "dob-nmpc"}


def load_settings(path: Path = SETTINGS) -> dict[str, Any]:
    """The comparison's settings (bench/peers/matched_peers.toml); ``_dir`` is its folder."""
    out = tomllib.loads(path.read_text(encoding="utf-8"))
    out["_dir"] = path.resolve().parent
    return out


def impc_scaled_gain(sc: Scenario, settings: dict[str, Any]) -> dict[str, float]:
    """K_I = k_a M_11 with k_a = k0 k1 / margin at the scenario's Tp; what the letter's
    K_I then means as k_a."""
    k0, k1 = mpc_gains(sc.controller.Tp)
    m11 = float(mass_matrix(sc.nominal_vehicle())[0, 0])
    k_a = k0 * k1 / float(settings["i_mpc"]["accel_gain_margin"])
    return {"k0": k0, "k1": k1, "m11": m11, "k_a": k_a, "k_i": k_a * m11,
            "routh_limit": k0 * k1, "letter_k_a": sc.controller.k_i / m11}  # fmt: skip


def row_changes(name: str, sc: Scenario, settings: dict[str, Any]) -> tuple[str, dict[str, Any]]:
    """The controller kind of a row and its changes to the scenario's [controller] table."""
    changes: dict[str, dict[str, Any]] = {
        "dob-mpc-letter": {}, "dob-nmpc": {}, "i-mpc-letter": {}, "dob-smc-letter": {},
        "dob-mpc-matched": {"Tp": float(settings["dob_mpc"]["matched_Tp"])},
        "i-mpc-scaled": {"k_i": impc_scaled_gain(sc, settings)["k_i"]},
        "dob-smc-layer": {"boundary_layer": float(settings["dob_smc"]["boundary_layer"])},
    }  # fmt: skip
    kind = name.rsplit("-", 1)[0] if name != "dob-nmpc" else "dob-nmpc"
    return kind, changes[name]


def _with(sc: Scenario, changes: dict[str, Any]) -> Scenario:
    return scenario_replace(sc, **{f"controller.{k}": v for k, v in changes.items()})


def iae_times(sc: Scenario, kind: str) -> list[float]:
    """Per axis integral |e_j| dt / |e_j(0)| of the probe's response (docs/peers.md)."""
    r = simulate(sc, kind)
    e = np.abs(r.eta - r.eta_r)
    return [float(x) for x in e[:-1].sum(axis=0) * sc.dt / e[0]]


def geo_mean(x: list[float]) -> float:
    """exp(mean(log x))."""
    return math.exp(sum(math.log(v) for v in x) / len(x))


def run_row(name: str, settings: dict[str, Any], sc: Scenario) -> dict[str, Any]:
    """One row: its kind, its changes, the paper metrics and the command of the row."""
    kind, changes = row_changes(name, sc, settings)
    res = simulate(_with(sc, changes), kind)
    m = res.metrics()
    return {
        "row": name, "controller": kind, "changes": changes,
        "rms": [float(v) for v in m["rms_error"]],
        "position_max": float(m["position_error_max"]),
        "thrust_rate": float(m["thrust_rate"]),
        "chattering_index": float(m["chattering_index"]),
        "command": f"python bench/matched_peers.py --row {name}",
    }  # fmt: skip


def bandwidth(
    settings: dict[str, Any], rows: list[str], log: Callable[[str], None]
) -> dict[str, Any]:
    """The probe's IAE times of the probed rows among ``rows``, and the matched ratio."""
    probe = load_scenario(settings["_dir"] / settings["bandwidth"]["probe"])
    out: dict[str, Any] = {"probe": probe.name, "tolerance": settings["bandwidth"]["tolerance"],
                           "rows": {}}  # fmt: skip
    for name in rows:
        if name not in PROBED:
            continue
        _, changes = row_changes(name, probe, settings)
        t = iae_times(_with(probe, changes), PROBED[name])
        out["rows"][name] = {"iae_time": t, "geo_mean": geo_mean(t)}
        log(f"bandwidth probe {name}: T = {geo_mean(t):.3f} s ({', '.join(f'{v:.3f}' for v in t)})")
    got = out["rows"]
    if "dob-mpc-matched" in got and "dob-nmpc" in got:
        out["ratio"] = got["dob-mpc-matched"]["geo_mean"] / got["dob-nmpc"]["geo_mean"]
    return out


def main(argv: list[str] | None = None) -> int:
    """Run the rows (all, or ``--row``), print them, write ``--json``."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    ap.add_argument("--json", type=Path, default=None, help="write the results here")
    ap.add_argument("--settings", type=Path, default=SETTINGS)
    ap.add_argument("--row", choices=ROWS, default=None, help="run this row only")
    args = ap.parse_args(argv)
    settings = load_settings(args.settings)
    sc = load_scenario(settings["scenario"])
    rows = [args.row] if args.row else list(ROWS)

    def log(s: str) -> None:
        print(s, file=sys.stderr, flush=True)

    out: dict[str, Any] = {"scenario": sc.name, "settle_time_s": sc.settle_time,
                           "impc_gain": impc_scaled_gain(sc, settings), "rows": []}  # fmt: skip
    if any(r in PROBED for r in rows):
        out["bandwidth"] = bandwidth(settings, rows, log)
    for name in rows:
        row = run_row(name, settings, sc)
        out["rows"].append(row)
        print(f"{name:16s} RMS (mm, mrad) " + " ".join(f"{1e3 * v:9.4f}" for v in row["rms"])
              + f"  thrust rate {row['thrust_rate']:.1f} N/s  chattering "
              f"{row['chattering_index']:.3g}   [{row['command']}]", flush=True)  # fmt: skip
    if "ratio" in out.get("bandwidth", {}):
        log(f"matched: T(dob-mpc at Tp = {settings['dob_mpc']['matched_Tp']}) / T(dob-nmpc) = "
            f"{out['bandwidth']['ratio']:.3f}")
    if args.json is not None and args.row is None:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(out, indent=1) + "\n", encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main())
