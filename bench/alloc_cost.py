#!/usr/bin/env python3
"""Cost of msv_alloc_run alone on the emulated Cortex-M4F (float, -O2), processor in the loop.

The allocator of the DOB-MPC controller of a scenario (default realistic_dive: the bundled
vehicle with its thrust limits, default allocation settings) runs on the target for random
wrenches, with 0, 1 and 2 failed thrusters (a new random fault set every 50 wrenches):

- ``free``: wrenches inside the box (uniform in +-0.3 x 872.8 N per axis, kept only when
  the pseudo-inverse fits): the fast path;
- ``attainable``: uniform in +-1.2 x 872.8 per axis and saturated (some thruster beyond a
  limit): mostly wrenches the box can still give, so the least-norm level works;
- ``saturated``: uniform in +-4 x 872.8 per axis (the wrench set of bench/alloc_compare.py
  and bench/pil_cost.py): mostly unattainable.

For each set it prints the instructions per call (p50 / p90 / p99 / max), the active-set
iterations (median / max) and the worst stack of the call (painting).

Usage: python bench/alloc_cost.py [--wrenches N] [--seed S] [--scenario NAME] [--json OUT]
Instruction counts are exact to one SysTick tick (40 instructions); runs are deterministic.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

import numpy as np

import msvctl
from msvctl.control.factory import controller_for
from msvctl.target import pil

WRENCH_SCALE = 872.8  # N: about one thruster's limit (jiaolong.toml)
SETS = {"free": 0.3, "attainable": 1.2, "saturated": 4.0}


def measure(scenario: str, n: int, seed: int) -> dict[str, Any]:
    """Instructions, iterations and stack of msv_alloc_run per wrench set and fault count."""
    sc = msvctl.load_scenario(scenario)
    tools = pil.find_tools()
    n_thr = sc.nominal_vehicle().n_thrusters
    elf = pil.build_firmware(n_thr, "float", tools=tools)
    out: dict[str, Any] = {}
    for name, amp in SETS.items():
        for n_failed in (0, 1, 2):
            rng = np.random.default_rng(seed + 1000 * n_failed)
            ins, its, stack = [], [], []
            with pil.PilTarget(elf, n_thr, qemu=tools.qemu) as target:
                c = pil.PilController(controller_for(sc, "dob-mpc", precision="float"), target)
                k = 0
                while len(ins) < n and k < 50 * n:
                    if n_failed and k % 50 == 0:
                        c.set_faults(list(rng.choice(n_thr, n_failed, replace=False)))
                    k += 1
                    tau = rng.uniform(-amp, amp, 6) * WRENCH_SCALE
                    m, _, it = c.alloc(tau)
                    if m.status != 0 or (name == "free") != (it == 0):
                        continue
                    ins.append(m.instructions)
                    its.append(it)
                    stack.append(m.stack)
            a = np.asarray(ins, dtype=float)
            d = {
                "count": int(a.size),
                "p50": float(np.percentile(a, 50)), "p90": float(np.percentile(a, 90)),
                "p99": float(np.percentile(a, 99)), "max": float(a.max()),
                "iterations_median": float(np.median(its)), "iterations_max": int(max(its)),
                "stack_max": int(max(stack)),
            }  # fmt: skip
            out[f"{name}/{n_failed}"] = d
            print(f"{name:10s} {n_failed} failed: {d['count']:4d} wrenches, instructions p50 "
                  f"{d['p50']:7.0f} p90 {d['p90']:7.0f} p99 {d['p99']:7.0f} max {d['max']:7.0f};"
                  f" iterations {d['iterations_median']:.0f}/{d['iterations_max']}; stack "
                  f"{d['stack_max']} B", flush=True)  # fmt: skip
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--wrenches", type=int, default=300, help="wrenches per set and fault count")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--scenario", default="realistic_dive")
    ap.add_argument("--json", type=Path)
    args = ap.parse_args(argv)
    res = measure(args.scenario, args.wrenches, args.seed)
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(res, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
