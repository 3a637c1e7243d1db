#!/usr/bin/env python3
"""Cost of the onboard navigator and the controller on its estimate on the emulated
Cortex-M4F (float, -O2), processor in the loop (issue 21).

For each scenario with a [navigator] table, runs the whole scenario PIL
(msvctl.target.pil.simulate_pil: the firmware's NAVSTEP per sample, msv_nav_step then
msv_nav_ctrl_input and msv_ctrl_step called in sequence from its loop) and prints the
instructions per sample of the pair (median, p99, worst) and of each call alone, the worst
sample's replay depth (history samples the navigator re-ran for a delayed measurement), the
samples that replayed a delayed acoustic fix (depth >= FIX_DEPTH), the painted stack of the
pair (the larger of the two calls) and of each call, sizeof(msv_nav) (the RAM of one
navigator), and the thrust's largest difference from the host float build's run of the
same scenario. Budgets: firmware/budgets.toml (instructions.navstep_median, navstep_worst,
stack.navstep_painted, ram.sizeof_nav_float).

Usage: python bench/pil_nav_cost.py [--json bench/results/pil_nav_cost.json]
       [--scenarios real_sensors dropouts] [--kind dob-mpc] [--duration S]
Instruction counts are exact to one SysTick tick (40 instructions); runs are deterministic.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

import msvctl
from msvctl.target import pil

SCENARIOS = ("real_sensors", "dropouts")
#: a replay at least this deep is a delayed acoustic fix's (the DVL's latency is a sample or two)
FIX_DEPTH = 10


def _f(x: float | None) -> str:
    return "-" if x is None else f"{x:.0f}"


def run(name: str, kind: str, duration: float | None) -> dict[str, Any]:
    sc = msvctl.load_scenario(name)
    if duration is not None:
        sc = dataclasses.replace(sc, duration=duration)
    t0 = time.perf_counter()
    res = pil.simulate_pil(sc, kind)
    wall = time.perf_counter() - t0
    host = msvctl.simulate(sc, kind, precision="float")
    m = res.meta
    ins = np.asarray(m["target_instructions"])
    nav, ctrl = np.asarray(m["target_nav_instructions"]), np.asarray(m["target_ctrl_instructions"])
    depth = np.asarray(m["target_nav_replayed"])
    fix = depth >= FIX_DEPTH
    sat = np.asarray(res.sat_mask) != 0
    worst = int(ins.argmax())
    scale = float(np.abs(host.thrust).max())
    modes = zip(*np.unique(res.nav_mode, return_counts=True), strict=True)
    row: dict[str, Any] = {
        "scenario": name, "controller": kind, "samples": int(ins.size),
        "duration_s": float(sc.duration),
        "median": float(np.median(ins)), "p99": float(np.percentile(ins, 99)),
        "worst": int(ins.max()), "worst_t_s": float(res.t_steps[worst]),
        "worst_replay_depth": int(depth[worst]), "worst_saturated": bool(sat[worst]),
        "worst_nav": int(nav[worst]), "worst_ctrl": int(ctrl[worst]),
        "nav_median": float(np.median(nav)), "nav_worst": int(nav.max()),
        "ctrl_median": float(np.median(ctrl)), "ctrl_worst": int(ctrl.max()),
        "fix_replays": int(fix.sum()),
        "fix_replay_median": float(np.median(ins[fix])) if fix.any() else None,
        "fix_replay_worst": int(ins[fix].max()) if fix.any() else None,
        "replay_depth_max": int(depth.max()),
        "saturated_samples": int(sat.sum()),
        "stack": int(np.max(m["target_stack"])),
        "nav_stack": int(np.max(m["target_nav_stack"])),
        "ctrl_stack": int(np.max(m["target_ctrl_stack"])),
        "nav_init_instructions": int(m["target_nav_init_instructions"]),
        "nav_init_stack": int(m["target_nav_init_stack"]),
        "sizeof_nav": int(m["target_sizeof_nav"]),
        "sizeof_ctrl": int(m["target_sizeof_ctrl"]),
        "errors": int(np.count_nonzero(res.status)),
        "modes": {str(k): int(v) for k, v in modes},
        "thrust_max_diff_vs_host_float": float(np.abs(res.thrust - host.thrust).max()),
        "thrust_scale": scale,
        "wall_s": wall,
    }
    budgets = pil.load_budgets()
    row["budgets"] = {
        b: {"limit": budgets[b].limit, "figure": f, "met": f <= budgets[b].limit}
        for b, f in (("instructions.navstep_median", row["median"]),
                     ("instructions.navstep_worst", row["worst"]),
                     ("stack.navstep_painted", row["stack"]),
                     ("ram.sizeof_nav_float", row["sizeof_nav"]))
    }  # fmt: skip
    print(f"{name:13s} {kind:8s} {row['samples']} samples: navigator+controller median "
          f"{row['median']:.0f} p99 {row['p99']:.0f} worst {row['worst']} (t = "
          f"{row['worst_t_s']:.2f} s, replay of {row['worst_replay_depth']} samples, "
          f"{'saturated' if row['worst_saturated'] else 'free'}: navigator "
          f"{row['worst_nav']} + controller {row['worst_ctrl']}); navigator alone "
          f"{row['nav_median']:.0f}/{row['nav_worst']}, controller {row['ctrl_median']:.0f}/"
          f"{row['ctrl_worst']}; fix replays {row['fix_replays']} (median "
          f"{_f(row['fix_replay_median'])}, worst {_f(row['fix_replay_worst'])}); stack "
          f"{row['stack']} B (navigator {row['nav_stack']}, controller {row['ctrl_stack']}); "
          f"sizeof(msv_nav) {row['sizeof_nav']} B; max |dT| vs host float "
          f"{row['thrust_max_diff_vs_host_float']:.3g} N of {scale:.4g}; errors "
          f"{row['errors']} [{wall:.0f} s]", flush=True)  # fmt: skip
    return row


def markdown(rows: list[dict[str, Any]]) -> str:
    lines = ["| scenario | samples | median | p99 | worst (replay depth) | navigator alone: "
             "median / worst | controller alone: median / worst | fix replays: median / worst "
             "| stack: pair (navigator / controller), B |",
             "|---|---|---|---|---|---|---|---|---|"]  # fmt: skip
    for r in rows:
        lines.append(
            f"| {r['scenario']} | {r['samples']} | {r['median']:.0f} | {r['p99']:.0f} | "
            f"{r['worst']} ({r['worst_replay_depth']}) | {r['nav_median']:.0f} / "
            f"{r['nav_worst']} | {r['ctrl_median']:.0f} / {r['ctrl_worst']} | "
            f"{_f(r['fix_replay_median'])} / {_f(r['fix_replay_worst'])} | {r['stack']} "
            f"({r['nav_stack']} / {r['ctrl_stack']}) |"
        )
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", type=Path)
    ap.add_argument("--scenarios", nargs="+", default=list(SCENARIOS))
    ap.add_argument("--kind", default="dob-mpc")
    ap.add_argument("--duration", type=float, help="cut the scenarios to this many seconds")
    args = ap.parse_args(argv)
    rows = [run(name, args.kind, args.duration) for name in args.scenarios]
    print()
    print(markdown(rows))
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps({"runs": rows}, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
