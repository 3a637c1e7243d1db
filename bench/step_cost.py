#!/usr/bin/env python3
"""The controller's own share of a step on the emulated Cortex-M4F (float, -O2), PIL.

For each controller kind, runs a scenario processor-in-the-loop (msvctl.target.pil.simulate_pil,
the allocator timed alone on each step's wrench) and prints, over the steps with every
thruster free: the median and max instructions of msv_ctrl_step, of msv_alloc_run_rate
alone, and of their difference per step (law, observer, kinematics, pre-filters, checks
and copies: everything of the step but the allocator; its mean too, which the 40-instruction
SysTick tick blurs less than the median); the worst stack of step and init,
and sizeof(msv_ctrl). bench/pil_cost.py gives the whole table; this is the quick view of
the non-allocator part.

Usage: python bench/step_cost.py [--scenario paper] [--kinds dob-mpc i-mpc dob-smc]
       [--json OUT.json]
Set MSVCTL_SOURCE_DIR to a source tree to measure it (default: the installed package's).
Instruction counts are exact to one SysTick tick (40 instructions); runs are deterministic.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from msvctl.target import pil


def measure(scenario: str, kind: str) -> dict[str, float]:
    """Step, allocator alone and their difference on the free steps of one PIL run."""
    res = pil.simulate_pil(scenario, kind)
    m = res.meta
    ins = np.asarray(m["target_instructions"], dtype=np.int64)
    alloc = np.asarray(m["target_alloc_instructions"], dtype=np.int64)
    free = (np.asarray(res.sat_mask) == 0) & (np.asarray(m["target_status"]) == 0)
    own = ins[free] - alloc[free]
    return {
        "free_steps": float(free.sum()),
        "step_median": float(np.median(ins[free])),
        "step_max": float(ins[free].max()),
        "alloc_median": float(np.median(alloc[free])),
        "alloc_max": float(alloc[free].max()),
        "own_median": float(np.median(own)),
        "own_mean": float(np.mean(own)),
        "own_max": float(own.max()),
        "stack_step": float(np.max(np.asarray(m["target_stack"])[free])),
        "stack_init": float(m["target_init_stack"]),
        "init_instructions": float(m["target_init_instructions"]),
        "sizeof_ctrl": float(m["target_sizeof_ctrl"]),
    }


def main() -> None:
    """Command line: print one line per controller kind (and write JSON on request)."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="paper")
    ap.add_argument("--kinds", nargs="+", default=["dob-mpc", "i-mpc", "dob-smc"])
    ap.add_argument("--json", type=Path, default=None)
    args = ap.parse_args()
    rows = {}
    for kind in args.kinds:
        s = measure(args.scenario, kind)
        rows[kind] = s
        print(f"{args.scenario} {kind:8s} free steps {s['free_steps']:.0f}: step median "
              f"{s['step_median']:.0f} max {s['step_max']:.0f}; allocator alone "
              f"{s['alloc_median']:.0f}/{s['alloc_max']:.0f}; the rest (step - allocator) "
              f"median {s['own_median']:.0f} mean {s['own_mean']:.0f} max {s['own_max']:.0f}; "
              f"stack step "
              f"{s['stack_step']:.0f} B, init {s['stack_init']:.0f} B "
              f"({s['init_instructions']:.0f} instructions); sizeof(msv_ctrl) "
              f"{s['sizeof_ctrl']:.0f} B", flush=True)  # fmt: skip
    if args.json is not None:
        args.json.write_text(json.dumps({"scenario": args.scenario, "kinds": rows}, indent=1))


if __name__ == "__main__":
    main()
