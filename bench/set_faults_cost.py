#!/usr/bin/env python3
"""Cost of msv_ctrl_set_faults and msv_ctrl_init on the emulated Cortex-M4F (float, -O2).

``set_faults``: the DOB-MPC controller of a scenario (default realistic_dive: no axis
priorities) on the PIL firmware, every set of 0, 1 and 2 failed thrusters in turn
(``PilTarget.request(SET_FAULTS, mask)``): instructions (exact to one SysTick tick of 40)
and the painted stack of each call. ``init``: ``msv_ctrl_init`` of that controller and of
``two_thruster_failure``'s (axis priorities). docs/firmware.md's figures are generated from
``--json bench/results/set_faults_cost.json``.

Usage: python bench/set_faults_cost.py [--scenario NAME] [--json OUT.json]
"""

from __future__ import annotations

import argparse
import itertools
import json
import struct
import sys
from pathlib import Path
from typing import Any

import numpy as np

import msvctl
from msvctl.control.factory import controller_for
from msvctl.target import pil


def measure(scenario: str) -> dict[str, Any]:
    """Instructions and painted stack of set_faults per fault set; init with and without
    axis priorities."""
    sc = msvctl.load_scenario(scenario)
    tools = pil.find_tools()
    n = sc.nominal_vehicle().n_thrusters
    elf = pil.build_firmware(n, "float", tools=tools)
    calls = []
    with pil.PilTarget(elf, n, qemu=tools.qemu) as target:
        c = pil.PilController(controller_for(sc, "dob-mpc", precision="float"), target)
        init = {"scenario": scenario, "instructions": c.init.instructions,
                "stack": c.init.stack}  # fmt: skip
        sets = [()] + [s for k in (1, 2) for s in itertools.combinations(range(n), k)]
        for failed in sets:
            mask = sum(1 << i for i in failed)
            m = target.measure(target.request(pil.SET_FAULTS, struct.pack("<I", mask)))
            if m.status != 0:
                raise SystemExit(f"set_faults {failed}: status {m.status}")
            calls.append({"failed": list(failed), "instructions": m.instructions,
                          "stack": m.stack})  # fmt: skip
    pri = msvctl.load_scenario("two_thruster_failure")
    n2 = pri.nominal_vehicle().n_thrusters
    elf2 = pil.build_firmware(n2, "float", tools=tools)
    with pil.PilTarget(elf2, n2, qemu=tools.qemu) as target:
        c2 = pil.PilController(controller_for(pri, "dob-mpc", precision="float"), target)
        init_pri = {"scenario": "two_thruster_failure", "instructions": c2.init.instructions,
                    "stack": c2.init.stack}  # fmt: skip
    ins = np.array([c["instructions"] for c in calls], dtype=float)
    return {
        "scenario": scenario, "thrusters": n, "sets": len(calls),
        "set_faults": {"min": float(ins.min()), "median": float(np.median(ins)),
                       "max": float(ins.max()),
                       "stack_max": max(c["stack"] for c in calls)},
        "calls": calls, "init": init, "init_priorities": init_pri,
    }  # fmt: skip


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="realistic_dive")
    ap.add_argument("--json", type=Path)
    args = ap.parse_args(argv)
    res = measure(args.scenario)
    sf = res["set_faults"]
    print(f"set_faults over {res['sets']} fault sets (0, 1, 2 of {res['thrusters']} failed): "
          f"instructions {sf['min']:.0f} to {sf['max']:.0f} (median {sf['median']:.0f}), "
          f"stack {sf['stack_max']} B painted")
    for k in ("init", "init_priorities"):
        print(f"msv_ctrl_init, {res[k]['scenario']}: {res[k]['instructions']} instructions, "
              f"stack {res[k]['stack']} B")
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(res, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
