"""Painted stack of init, set_faults, steps and msv_alloc_run with axis priorities on the PIL
firmware (QEMU mps2-an386, float): two_thruster_failure (priorities heave/roll/pitch first),
DOB-MPC, states far from the reference (saturated), healthy then T7+T8 failed; then 200
random wrenches through msv_alloc_run. Prints the figures (docs/allocation.md quotes them).

Usage: python bench/pil_priorities_stack.py [--json bench/results/pil_priorities_stack.json]
(needs qemu-system-arm and arm-none-eabi-gcc; MSVCTL_SOURCE_DIR selects the source tree the
firmware is built from). docs/allocation.md's figures are generated from the JSON.
"""

import argparse
import json
from pathlib import Path

import numpy as np

import msvctl
from msvctl.control.factory import controller_for
from msvctl.target import pil

ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
ap.add_argument("--json", type=Path, help="also write the figures to this file")
args = ap.parse_args()
tools = pil.find_tools()
elf = pil.build_firmware(8, "float", tools=tools)
sc = msvctl.load_scenario("two_thruster_failure")
res = {}
with pil.PilTarget(elf, 8, qemu=tools.qemu) as target:
    c = pil.PilController(controller_for(sc, "dob-mpc", precision="float"), target)
    res["init"] = (c.init.stack, c.init.instructions)
    rng = np.random.default_rng(1)
    st = pil.drive_far_from_reference(c, sc, 300, rng, faults=(150, [6, 7]))
    res["steps"] = len(st)
    res["saturated"] = int((st[:, 6] != 0).sum())
    res["step_stack_max"] = int(st[:, 2].max())
    res["step_instr_p50"] = int(np.median(st[:, 1]))
    res["step_instr_max"] = int(st[:, 1].max())
    res["alloc_instr_p50"] = int(np.median(st[:, 3]))
    res["alloc_iter_p50_max"] = (int(np.median(st[:, 5])), int(st[:, 5].max()))
    res["alloc_stack_max"] = int(st[:, 4].max())
    amax = 0
    for _ in range(200):
        tau = rng.uniform(-4, 4, 6) * 872.8 * np.array([1, 1, 1, 2, 2, 2])
        m, _, _ = c.alloc(tau)
        amax = max(amax, m.stack)
    res["alloc_run_stack_max_200_wrenches"] = amax
print(res)
if args.json:
    args.json.parent.mkdir(parents=True, exist_ok=True)
    args.json.write_text(json.dumps(res, indent=1) + "\n")
