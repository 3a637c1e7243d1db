#!/usr/bin/env python3
"""Instruction-level profile of msv_ctrl_step on the emulated Cortex-M4F (float, -O2).

Runs the first steps of a scenario processor-in-the-loop with QEMU logging every
translated block and every block it executes (``-d in_asm,exec,nochain``, through a
wrapper named by ``$MSVCTL_QEMU``), then counts the instructions executed inside each
msv_ctrl_step call, per function of the firmware (``arm-none-eabi-nm``): exact counts,
not SysTick ticks of 40 instructions. The allocator's functions are summed apart, so the
rest is the controller's own share (law, observer, kinematics, checks, copies).

Usage: python bench/step_profile.py [--scenario paper|FILE.toml] [--kind dob-mpc]
       [--steps 100] [--from-step 0] [--top 25] [--saturated] [--json OUT.json]
--from-step K counts only the steps from K on (0-based; the earlier ones still run, and are
traced). A saturated profile: a copy of current_step with the first leg due south (heading
= pi, stemming the current) and the current at t = 1 s saturates T3 and T4 from step 265 on
(``--saturated`` builds that copy and sets ``--steps 400 --from-step 300``).
``--json`` writes the profile (steps, per-step instructions, the allocator's share, every
function's count per step): bench/results/step_profile_free.json (the defaults) and
bench/results/step_profile_saturated.json (``--saturated``) feed docs/firmware.md.
Set MSVCTL_SOURCE_DIR to profile a source tree. The trace of 100 steps is about 90 MB
(in a temporary directory, removed afterwards).
"""

from __future__ import annotations

import argparse
import bisect
import collections
import dataclasses
import json
import math
import os
import re
import shutil
import subprocess
import tempfile
from pathlib import Path

import msvctl
from msvctl.scenario.scenario import scenario_replace
from msvctl.target import pil

# functions of c_src/alloc.c and its parts c_src/alloc/*.inc (by prefix) and the helpers it
# calls on the allocation path: its own share. memset, msv_all_finite and msv_copy are the
# allocator's on a step's good path (the step calls them only with a pre-filter on, or on an
# error)
ALLOC_PREFIXES = ("alloc_", "msv_alloc", "lsq_", "solve_level", "free_projector", "gram_pinv",
                  "lex_pinv", "msv_sym6_eig", "msv_chol6", "lean_", "pchol", "row_gram",
                  "step_size", "solve_tolerances", "general_", "kkt_", "level_", "rows_",
                  "null_apply", "step_worsens", "thruster_box", "apply_pinv", "gram_")  # fmt: skip
ALLOC_HELPERS = frozenset(("msv_matB_vec", "msv_all_finite", "msv_copy", "memset"))


def is_alloc(fn: str) -> bool:
    """Whether a function's instructions count as the allocator's."""
    return fn.startswith(ALLOC_PREFIXES) or fn in ALLOC_HELPERS


RE_PC = re.compile(r"^0x([0-9a-f]+):")
RE_TRACE = re.compile(r"^Trace \d+: (0x[0-9a-f]+) \[")


def symbols(elf: Path) -> list[tuple[int, int, str]]:
    """(address, size, name) of the code symbols of ``elf``, by address."""
    nm = shutil.which("arm-none-eabi-nm") or "arm-none-eabi-nm"
    out = subprocess.run([nm, "-n", "-S", str(elf)], capture_output=True, text=True,
                         check=True).stdout  # fmt: skip
    syms = []
    for line in out.splitlines():
        p = line.split()
        if len(p) >= 4 and p[2].lower() in ("t", "w"):
            syms.append((int(p[0], 16), int(p[1], 16), p[3]))
    return sorted(syms)


def profile(trace: Path, elf: Path, first: int = 0) -> tuple[collections.Counter[str], int]:
    """Instructions per function inside msv_ctrl_step from step ``first`` (0-based) on, and
    the number of steps counted."""
    syms = symbols(elf)
    starts = [s[0] for s in syms]

    def name(pc: int) -> str:
        i = bisect.bisect_right(starts, pc) - 1
        return syms[i][2] if i >= 0 and pc < syms[i][0] + syms[i][1] else "?"

    entry = next(a for a, _, n in syms if n == "msv_ctrl_step")
    callers = {"serve", "main"}
    blocks: dict[str, list[int]] = {}
    pending: list[int] | None = None
    cur: list[int] = []
    counts: collections.Counter[str] = collections.Counter()
    inside, steps = False, 0
    with open(trace, errors="replace") as f:
        for line in f:
            if line.startswith("IN:"):
                cur = []
                pending = cur
                continue
            m = RE_PC.match(line)
            if m:
                cur.append(int(m.group(1), 16))
                continue
            m = RE_TRACE.match(line)
            if not m:
                continue
            if pending is not None:
                blocks[m.group(1)] = pending
                pending = None
            pcs = blocks.get(m.group(1))
            if not pcs:
                continue
            fn = name(pcs[0])
            if pcs[0] == entry:
                inside = True
                steps += 1
            elif inside and fn in callers:
                inside = False
            if inside and steps > first:
                counts[fn] += len(pcs)
    return counts, max(steps - first, 0)


def main() -> None:
    """Command line: print the profile."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="paper")
    ap.add_argument("--kind", default="dob-mpc")
    ap.add_argument("--steps", type=int, default=100)
    ap.add_argument("--from-step", type=int, default=0)
    ap.add_argument("--top", type=int, default=25)
    ap.add_argument("--saturated", action="store_true",
                    help="current_step with its first leg stemming the current (heading pi) and "
                    "the current from t = 1 s; --steps 400 --from-step 300")
    ap.add_argument("--json", type=Path, help="also write the profile to this file")
    args = ap.parse_args()
    if args.saturated:
        args.scenario, args.steps, args.from_step = "current_step", 400, 300
        sc = scenario_replace(msvctl.load_scenario("current_step"),
                              reference__heading=math.pi, current__step_time=1.0)
    else:
        sc = msvctl.load_scenario(args.scenario)
    sc = dataclasses.replace(sc, duration=args.steps * sc.dt, settle_time=0.0)
    qemu = pil.find_tools().qemu
    elf = pil.build_firmware(sc.nominal_vehicle().n_thrusters, "float")
    with tempfile.TemporaryDirectory(prefix="msvctl-prof-") as tmp:
        trace, wrapper = Path(tmp) / "trace.log", Path(tmp) / "qemu.sh"
        wrapper.write_text(f'#!/bin/sh\nexec "{qemu}" -d in_asm,exec,nochain -D "{trace}" "$@"\n')
        wrapper.chmod(0o755)
        old = os.environ.get("MSVCTL_QEMU")
        os.environ["MSVCTL_QEMU"] = str(wrapper)
        try:
            pil.simulate_pil(sc, args.kind, time_alloc=False)
        finally:
            if old is None:
                os.environ.pop("MSVCTL_QEMU", None)
            else:
                os.environ["MSVCTL_QEMU"] = old
        counts, steps = profile(trace, elf, args.from_step)
    if steps == 0:
        raise SystemExit("no step counted (--from-step beyond --steps)")
    total = sum(counts.values()) / steps
    alloc = sum(v for k, v in counts.items() if is_alloc(k)) / steps
    print(f"{args.scenario} {args.kind}: {steps} steps, instructions per msv_ctrl_step "
          f"{total:.0f}: allocator {alloc:.0f}, the rest {total - alloc:.0f}")  # fmt: skip
    for fn, v in counts.most_common(args.top):
        tag = "  (allocator)" if is_alloc(fn) else ""
        print(f"{v / steps:9.1f}  {fn}{tag}")
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps({
            "scenario": args.scenario, "saturated_preset": args.saturated, "kind": args.kind,
            "steps": steps, "from_step": args.from_step, "per_step": total,
            "allocator": alloc, "rest": total - alloc,
            "functions": [{"name": fn, "per_step": v / steps, "allocator": is_alloc(fn)}
                          for fn, v in counts.most_common()],
        }, indent=1) + "\n")  # fmt: skip


if __name__ == "__main__":
    main()
