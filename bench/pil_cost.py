#!/usr/bin/env python3
"""Cost of the controller on the emulated Cortex-M4F (float, -O2), processor in the loop.

For each controller kind and scenario, runs the whole scenario PIL (msvctl.target.pil.simulate_pil)
and prints the target's instructions per step: median and max over all steps, over the
steps with every thruster free and over the steps with a thruster at a limit (sat_mask),
the allocator's share (msv_alloc_run_warm timed alone on each step's wrench and warm
start), the worst stack of step and init, and the share of a 50 ms period on a 168 MHz
part (an STM32F4: about one instruction per cycle for this code). Then times msv_alloc_run alone on
saturated wrenches (uniform in +-4 x 872.8 per axis, 0-2 failed thrusters; the wrench set
of bench/alloc_compare.py).

Usage: python bench/pil_cost.py [--json OUT.json] [--scenarios paper realistic_dive ...]
       [--kinds dob-mpc ...] [--wrenches N]
Instruction counts are exact to one SysTick tick (40 instructions); runs are deterministic.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

import msvctl
from msvctl.control.factory import controller_for
from msvctl.target import pil

PERIOD_S = 0.05
CLOCK_HZ = 168e6
SCENARIOS = ("paper", "realistic_dive", "current_step")
WRENCH_SCALE = 872.8  # N: about one thruster's limit (jiaolong.toml), as bench/alloc_compare.py


def run_scenarios(scenarios: list[str], kinds: list[str]) -> list[dict[str, Any]]:
    rows = []
    for name in scenarios:
        for kind in kinds:
            t0 = time.perf_counter()
            res = pil.simulate_pil(name, kind)
            s = pil.target_summary(res)
            s.update(scenario=name, controller=kind, wall_s=time.perf_counter() - t0,
                     errors=int(np.count_nonzero(res.status)))  # fmt: skip
            rows.append(s)
            nan = float("nan")
            print(f"{name:16s} {kind:8s} median {s['median']:7.0f} max {s['max']:7.0f}  "
                  f"free {s.get('free_median', nan):7.0f}/{s.get('free_max', nan):7.0f}  "
                  f"sat {s.get('sat_median', nan):7.0f}/{s.get('sat_max', nan):7.0f} "
                  f"({s['saturated_steps']:.0f} steps)  "
                  f"alloc {s.get('alloc_median', nan):6.0f}/{s.get('alloc_max', nan):6.0f}  "
                  f"stack {s['stack_step']:.0f}/{s['stack_init']:.0f} B  [{s['wall_s']:.0f} s]",
                  flush=True)  # fmt: skip
    return rows


def saturated_allocations(n: int, seed: int = 0) -> dict[str, Any]:
    """msv_alloc_run on the target for n saturated wrenches, by failed-thruster count."""
    sc = msvctl.load_scenario("realistic_dive")
    rng = np.random.default_rng(seed)
    out: dict[str, Any] = {}
    tools = pil.find_tools()
    n_thr = sc.nominal_vehicle().n_thrusters
    elf = pil.build_firmware(n_thr, "float", tools=tools)
    for n_failed in (0, 1, 2):
        ins, its = [], []
        with pil.PilTarget(elf, n_thr, qemu=tools.qemu) as target:
            c = pil.PilController(controller_for(sc, "dob-mpc", precision="float"), target)
            failed: tuple[int, ...] = ()
            for k in range(n):
                if n_failed and k % 50 == 0:
                    failed = tuple(rng.choice(n_thr, n_failed, replace=False))
                    c.set_faults(list(failed))
                tau = rng.uniform(-4.0, 4.0, 6) * WRENCH_SCALE
                m, _, it = c.alloc(tau)
                if m.status == 0 and it > 0:
                    ins.append(m.instructions)
                    its.append(it)
        a = np.asarray(ins)
        out[str(n_failed)] = {
            "count": int(a.size), "median": float(np.median(a)),
            "p90": float(np.percentile(a, 90)), "max": float(a.max()),
            "iterations_median": float(np.median(its)), "iterations_max": int(np.max(its)),
        }  # fmt: skip
        d = out[str(n_failed)]
        print(f"msv_alloc_run, saturated, {n_failed} failed: {d['count']} wrenches, instructions "
              f"median {d['median']:.0f} p90 {d['p90']:.0f} max {d['max']:.0f}; iterations "
              f"median {d['iterations_median']:.0f} max {d['iterations_max']}",
              flush=True)  # fmt: skip
    return out


def markdown(rows: list[dict[str, Any]]) -> str:
    lines = ["| scenario | controller | median | max | free: median / max | saturated: median / "
             "max (steps) | allocator alone: median / max | stack step / init (B) | max share of "
             "50 ms at 168 MHz |", "|---|---|---|---|---|---|---|---|---|"]  # fmt: skip

    def mm(r: dict[str, Any], a: str, b: str) -> str:
        return f"{r[a]:.0f} / {r[b]:.0f}" if a in r else "-"

    for r in rows:
        share = 100.0 * r["max"] / (PERIOD_S * CLOCK_HZ)
        lines.append(
            f"| {r['scenario']} | {r['controller']} | {r['median']:.0f} | {r['max']:.0f} | "
            f"{mm(r, 'free_median', 'free_max')} | {mm(r, 'sat_median', 'sat_max')} "
            f"({r['saturated_steps']:.0f}) | {mm(r, 'alloc_median', 'alloc_max')} | "
            f"{r['stack_step']:.0f} / {r['stack_init']:.0f} | {share:.3f} % |"
        )
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", type=Path)
    ap.add_argument("--scenarios", nargs="+", default=list(SCENARIOS))
    ap.add_argument("--kinds", nargs="+", default=list(msvctl.KINDS))
    ap.add_argument("--wrenches", type=int, default=500,
                    help="saturated wrenches per failed-thruster count (0: skip)")
    args = ap.parse_args(argv)
    rows = run_scenarios(args.scenarios, args.kinds)
    alloc = saturated_allocations(args.wrenches) if args.wrenches > 0 else None
    print()
    print(markdown(rows))
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps({"steps": rows, "alloc_saturated": alloc}, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
