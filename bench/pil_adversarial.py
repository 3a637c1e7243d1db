#!/usr/bin/env python3
"""Worst-case step of the controller on the emulated Cortex-M4F: adversarial saturated wrenches.

The shipped scenarios show what their own trajectories cost; a firmware engineer needs a
bound that holds for any input. This bench drives ``msv_ctrl_step`` on the PIL firmware
(QEMU mps2-an386, float, -O2, ``msvctl.target.pil``) with inputs chosen to make the allocation
work hard, and prints the instructions per step (exact to one SysTick tick, 40
instructions):

- ``random``: every step an unrelated state far from the reference (position errors up to
  30 m, attitude up to the pitch limit's neighbourhood, velocities up to 2 m/s, reference
  rates and accelerations), each component's size log-uniform over three decades, so
  that the wrench runs from just beyond the thrusters to far beyond them and every warm
  start is a stranger's;
- ``cold``: a reset before every step (re-prime: the allocation starts from nothing);
- ``reversal``: the same large error with its sign flipped every step (the warm start is
  the worst one there is: the other side of the box);
- ``sweep``: a large error whose direction turns a little every step (the saturation set
  changes every few samples);
- ``faults``: ``random`` with 1 or 2 failed thrusters (every set of them, in turn);
- ``angles``: ``random`` over the whole angle range a step accepts: roll and heading of the
  pose and of the reference anywhere within +-``MSV_CTRL_ANGLE_MAX`` (1,024 rad: an
  unwrapped heading of 163 turns; the law wraps the errors, the trigonometry runs on the
  angles as given), pitch within the draw's +-1.35 rad;
- ``search``: a worst case searched for: a (1+1) evolution strategy over two consecutive
  inputs from a reset (the first one gives the second its warm start and its observer
  difference) and a fault set, maximising the second step's instructions, restarted
  from the worst draws of the streams above.

Every configuration is the library's defaults but for the thrust limits (on), the kind
(DOB-MPC unless ``--kinds``), the step budget ``alloc_step_iter`` (``--budgets``;
``default`` is the C default, ``MSV_CTRL_STEP_ITER_DEFAULT``) and, with ``--priorities``,
axis priorities (the general solver; e.g. ``--priorities heave,roll,pitch``, the setting of
``two_thruster_failure``; its runs go to files of their own,
``bench/results/pil_adversarial_priorities*.json``). The worst inputs found are
written with the figures (``--json``) so that ``tests/test_pil.py`` replays them on every
CI run against ``firmware/budgets.toml``.

``--opt`` builds the firmware and the library with other optimisation flags (-Os, -O3;
default -O2, the level of firmware/budgets.toml's aims; give it as ``--opt=-Os``). The
published bound per level (docs/firmware.md, "The worst case per optimisation level") is the
run of ``--steps 14000 --search 20000`` at each (about 124,000 steps: 6 x 14,000 drawn,
2 x 20,000 searched), ``bench/results/pil_adversarial_<level>.json``.

Usage: python bench/pil_adversarial.py [--json bench/results/pil_adversarial.json]
       [--steps N] [--search N] [--budgets default 0 1 2 3 4 5 6] [--kinds dob-mpc ...]
       [--seed S] [--keep K] [--opt=-O2] [--priorities heave,roll,pitch]
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from itertools import combinations
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

import msvctl
from msvctl.errors import ControllerError
from msvctl.target import pil

VEHICLE = "jiaolong"
N_THRUSTERS = 8
#: the largest state error of a draw per axis, position m / angle rad / velocity m/s,
#: rad/s / reference rate / reference acceleration; pitch stays below the 80 deg limit
POSE_SPAN = np.array([30.0, 30.0, 30.0, np.pi, 1.2, np.pi])
VEL_SPAN = np.array([2.0, 2.0, 2.0, 1.0, 1.0, 1.0])
RATE_SPAN = np.array([2.0, 2.0, 2.0, 0.5, 0.5, 0.5])
ACC_SPAN = np.array([1.0, 1.0, 1.0, 0.5, 0.5, 0.5])
#: one input is eta (6), nu (6), eta_r (6), eta_dot_r (6), eta_ddot_r (6)
INPUT_LEN = 30
PITCH = 4  # index of theta in eta


def controller(kind: str, budget: int | None,
               priorities: list[list[str]] | None = None) -> msvctl.Controller:
    """The library's default configuration with thrust limits on, for the PIL twin (with
    axis priorities when given: the general solver)."""
    return msvctl.Controller(VEHICLE, kind, thrust_limits=True, precision="float",
                             alloc_step_iterations=budget, priorities=priorities)  # fmt: skip


def _signed_log(rng: np.random.Generator, span: npt.NDArray[np.float64]) -> Any:
    """Random signs times span x 10^U(-3, 0): sizes over three decades up to span."""
    return rng.choice([-1.0, 1.0], span.size) * span * 10.0 ** rng.uniform(-3.0, 0.0, span.size)


def draw(rng: np.random.Generator) -> npt.NDArray[np.float64]:
    """One input far from the reference (the module docstring's ``random``)."""
    eta_r = np.concatenate([rng.uniform(-100, 100, 3), rng.uniform(-0.3, 0.3, 2),
                            rng.uniform(-np.pi, np.pi, 1)])  # fmt: skip
    eta = eta_r + _signed_log(rng, POSE_SPAN)
    eta[PITCH] = np.clip(eta[PITCH], -1.35, 1.35)  # below the pitch limit (1.396 rad)
    return np.concatenate([eta, _signed_log(rng, VEL_SPAN), eta_r, _signed_log(rng, RATE_SPAN),
                           _signed_log(rng, ACC_SPAN)])  # fmt: skip


def clamp(x: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
    """An input moved inside the draw's box (searched inputs stay comparable with draws)."""
    y = x.copy()
    y[0:6] = y[12:18] + np.clip(y[0:6] - y[12:18], -POSE_SPAN, POSE_SPAN)
    y[PITCH] = np.clip(y[PITCH], -1.35, 1.35)
    y[6:12] = np.clip(y[6:12], -VEL_SPAN, VEL_SPAN)
    y[18:24] = np.clip(y[18:24], -RATE_SPAN, RATE_SPAN)
    y[24:30] = np.clip(y[24:30], -ACC_SPAN, ACC_SPAN)
    return y


@dataclass
class Step:
    """One measured step."""

    instructions: int
    stack: int
    iterations: int
    sat_mask: int
    capped: bool
    status: int


class Rig:
    """A PIL controller with the calls the generators need; counts every step it makes."""

    def __init__(self, elf: Path, qemu: str, kind: str, budget: int | None,
                 priorities: list[list[str]] | None = None) -> None:
        self.target = pil.PilTarget(elf, N_THRUSTERS, qemu=qemu)
        self.ctrl = pil.PilController(controller(kind, budget, priorities), self.target,
                                      time_alloc=False)  # fmt: skip
        self.step_iter = int(self.ctrl._host.cdata.alloc_step_iter)
        self.faults = 0
        self.calls = 0

    def close(self) -> None:
        self.target.close()

    def set_faults(self, mask: int) -> None:
        if mask != self.faults:
            self.ctrl.set_faults([i for i in range(N_THRUSTERS) if mask >> i & 1])
            self.faults = mask

    def reset(self) -> None:
        self.ctrl.reset()

    def step(self, x: npt.NDArray[np.float64]) -> Step:
        self.calls += 1
        args = (x[0:6], x[6:12], x[12:18], x[18:24], x[24:30])
        try:
            out = self.ctrl.step(*args)
            iters, sat, capped = out.alloc_iterations, out.sat_mask, out.alloc_capped
        except ControllerError:
            iters, sat, capped = 0, 0, False
        s = self.ctrl.steps[-1]
        return Step(instructions=s[1], stack=s[2], iterations=iters, sat_mask=sat,
                    capped=capped, status=s[0])  # fmt: skip

    def case(self, faults: int, inputs: Sequence[npt.NDArray[np.float64]]) -> Step:
        """Reset, the fault set, then the inputs in turn: the last step's measurement."""
        self.set_faults(faults)
        self.reset()
        last = None
        for x in inputs:
            last = self.step(x)
        assert last is not None
        return last


# ---- the generators: each yields (fault mask, inputs from a reset or None, measured step) --


Found = tuple[int, list[npt.NDArray[np.float64]] | None, Step]


def gen_random(rig: Rig, rng: np.random.Generator, n: int, faults: int = 0) -> Iterator[Found]:
    rig.set_faults(faults)
    rig.reset()
    prev = draw(rng)
    rig.step(prev)
    for _ in range(n):
        x = draw(rng)
        yield faults, [prev, x], rig.step(x)
        prev = x


def gen_cold(rig: Rig, rng: np.random.Generator, n: int) -> Iterator[Found]:
    rig.set_faults(0)
    for _ in range(n):
        x = draw(rng)
        rig.reset()
        yield 0, [x], rig.step(x)


def gen_reversal(rig: Rig, rng: np.random.Generator, n: int) -> Iterator[Found]:
    rig.set_faults(0)
    per = 10
    for _ in range(max(1, n // per)):
        x = draw(rng)
        rig.reset()
        prev = x
        for k in range(per):
            y = x.copy()
            sign = 1.0 if k % 2 == 0 else -1.0
            y[0:6] = y[12:18] + sign * (x[0:6] - x[12:18])
            y[PITCH] = np.clip(y[PITCH], -1.35, 1.35)
            y[6:12] = sign * x[6:12]
            yield 0, [prev, y], rig.step(y)
            prev = y


def gen_sweep(rig: Rig, rng: np.random.Generator, n: int) -> Iterator[Found]:
    rig.set_faults(0)
    per = 100
    for _ in range(max(1, n // per)):
        a, b = draw(rng), draw(rng)
        rig.reset()
        prev = a
        for k in range(per):
            phi = 2.0 * np.pi * k / per
            y = clamp(np.cos(phi) * a + np.sin(phi) * b)
            yield 0, [prev, y], rig.step(y)
            prev = y


#: MSV_CTRL_ANGLE_MAX (ctrl.h): the largest angle a step accepts, rad
ANGLE_MAX = 1024.0


def gen_angles(rig: Rig, rng: np.random.Generator, n: int) -> Iterator[Found]:
    rig.set_faults(0)
    rig.reset()
    prev = None
    for _ in range(n):
        x = draw(rng)
        for j in (3, 5):  # roll and heading, pose and reference, anywhere in the range
            x[12 + j] = rng.uniform(-ANGLE_MAX, ANGLE_MAX)
            x[j] = float(np.clip(x[12 + j] + rng.uniform(-np.pi, np.pi), -ANGLE_MAX, ANGLE_MAX))
        got = rig.step(x)
        yield 0, [x] if prev is None else [prev, x], got
        prev = x


def gen_faults(rig: Rig, rng: np.random.Generator, n: int) -> Iterator[Found]:
    sets = [1 << i for i in range(N_THRUSTERS)]
    sets += [(1 << i) | (1 << j) for i, j in combinations(range(N_THRUSTERS), 2)]
    per = max(1, n // len(sets))
    for mask in sets:
        yield from gen_random(rig, rng, per, faults=mask)


GENERATORS = {"random": gen_random, "cold": gen_cold, "reversal": gen_reversal,
              "sweep": gen_sweep, "faults": gen_faults, "angles": gen_angles}  # fmt: skip


def search(rig: Rig, rng: np.random.Generator, starts: list[Found], evals: int,
           history: int = 1) -> list[Found]:  # fmt: skip
    """(1+1) evolution strategy from each start: mutate the inputs (``history`` steps before
    the measured one; relative Gaussian steps of the draw's spans, the step size adapted by
    the 1/5 rule) and, now and then, the fault set; keep a mutant that costs at least as
    much. About ``evals`` cases in all."""
    scale = np.concatenate([POSE_SPAN, VEL_SPAN, POSE_SPAN, RATE_SPAN, ACC_SPAN])
    out: list[Found] = []
    per = max(1, evals // max(1, len(starts)))
    for faults, inputs, _ in starts:
        assert inputs is not None
        xs = [clamp(x) for x in inputs]
        while len(xs) < history + 1:
            xs.insert(0, draw(rng))
        best = rig.case(faults, xs)
        sigma = 0.05
        won = 0
        for k in range(1, per + 1):
            f = faults
            if rng.random() < 0.1:
                f = faults ^ (1 << int(rng.integers(N_THRUSTERS)))
                if bin(f).count("1") > 2:
                    f = faults
            ys = [clamp(x + sigma * scale * rng.standard_normal(INPUT_LEN)) for x in xs]
            got = rig.case(f, ys)
            if got.status == 0 and got.instructions >= best.instructions:
                won += got.instructions > best.instructions
                xs, best, faults = ys, got, f
            if k % 20 == 0:  # the 1/5 rule
                sigma = float(np.clip(sigma * (1.5 if won > 4 else 0.7), 1e-4, 0.5))
                won = 0
        out.append((faults, xs, best))
    return out


def summary(found: list[Found]) -> dict[str, Any]:
    ins = np.array([s.instructions for _, _, s in found])
    sat = np.array([s.sat_mask != 0 and s.status == 0 for _, _, s in found])
    stack = np.array([s.stack for _, _, s in found])
    capped = np.array([s.capped for _, _, s in found])
    it = np.array([s.iterations for _, _, s in found])
    d: dict[str, Any] = {"steps": int(ins.size), "saturated_steps": int(sat.sum()),
                         "capped_steps": int(capped.sum()), "stack_max": int(stack.max())}
    if sat.any():
        d.update(sat_median=float(np.median(ins[sat])), sat_p99=float(np.percentile(ins[sat], 99)),
                 sat_max=int(ins[sat].max()), iterations_max=int(it[sat].max()))  # fmt: skip
    free = ~sat
    if free.any():
        d.update(free_max=int(ins[free].max()))
    return d


def run(elf: Path, qemu: str, kind: str, budget: int | None, steps: int, evals: int,
        seed: int, keep: int, restarts: int = 10, history: int = 1,
        priorities: list[list[str]] | None = None) -> dict[str, Any]:  # fmt: skip
    rng = np.random.default_rng(seed)
    rig = Rig(elf, qemu, kind, budget, priorities)
    t0 = time.perf_counter()
    res: dict[str, Any] = {"kind": kind, "alloc_step_iter": rig.step_iter,
                           "budget_arg": "default" if budget is None else budget,
                           "generators": {}}  # fmt: skip
    if priorities:
        res["priorities"] = priorities
    pool: list[Found] = []
    try:
        for name, gen in GENERATORS.items():
            found = list(gen(rig, rng, steps))
            res["generators"][name] = summary(found)
            pool += [f for f in found if f[2].sat_mask and f[2].status == 0]
        pool.sort(key=lambda f: -f[2].instructions)
        starts = pool[: max(1, min(restarts, len(pool)))]
        searched = search(rig, rng, starts, evals, history) if evals > 0 else []
        if searched:
            res["generators"]["search"] = summary(searched)
        every = pool + searched
        every.sort(key=lambda f: -f[2].instructions)
        res["worst"] = max(int(v.get("sat_max", 0)) for v in res["generators"].values())
        res["worst_free"] = max(int(v.get("free_max", 0)) for v in res["generators"].values())
        res["stack_max"] = max(int(v["stack_max"]) for v in res["generators"].values())
        res["worst_cases"] = [
            {"faults": f, "inputs": [[float(v) for v in x] for x in xs or []],
             "instructions": s.instructions, "iterations": s.iterations, "capped": s.capped}
            for f, xs, s in every[:keep]
        ]  # fmt: skip
        res["calls"] = rig.calls
        res["wall_s"] = time.perf_counter() - t0
    finally:
        rig.close()
    return res


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", type=Path, help="write the figures and the worst inputs")
    ap.add_argument("--steps", type=int, default=3000, help="steps per generator")
    ap.add_argument("--search", type=int, default=20000, help="cases of the worst-case search")
    ap.add_argument("--budgets", nargs="+", default=["default"],
                    help="alloc_step_iter values ('default': the C default)")
    ap.add_argument("--kinds", nargs="+", default=["dob-mpc"])
    ap.add_argument("--seed", type=int, default=18)
    ap.add_argument("--restarts", type=int, default=10,
                    help="searches, each from one of the worst draws")
    ap.add_argument("--history", type=int, default=1,
                    help="searched inputs before the measured step (from a reset)")
    ap.add_argument("--keep", type=int, default=12, help="worst inputs kept in the JSON")
    ap.add_argument("--opt", default="-O2", help="optimisation flags of firmware and library")
    ap.add_argument("--priorities", nargs="+", metavar="GROUP",
                    help="axis priorities, one comma-separated group of axes per level, "
                         "served first (e.g. heave,roll,pitch: two_thruster_failure's; the "
                         "other axes last); default none (the one-level allocation)")
    args = ap.parse_args(argv)
    prio = [g.split(",") for g in args.priorities] if args.priorities else None
    tools = pil.find_tools()
    elf = pil.build_firmware(N_THRUSTERS, "float", tools=tools, opt=args.opt)
    runs = []
    for kind in args.kinds:
        for b in args.budgets:
            budget = None if b == "default" else int(b)
            r = run(elf, tools.qemu, kind, budget, args.steps, args.search, args.seed, args.keep,
                    args.restarts, args.history, prio)
            runs.append(r)
            print(f"{kind} alloc_step_iter {r['alloc_step_iter']} ({r['budget_arg']}): worst "
                  f"saturated step {r['worst']}, worst free {r['worst_free']}, stack "
                  f"{r['stack_max']} B  [{r['calls']} steps, {r['wall_s']:.0f} s]", flush=True)
            for name, d in r["generators"].items():
                print(f"    {name:9s} {d['saturated_steps']:6d} saturated of {d['steps']:6d}: "
                      f"median {d.get('sat_median', float('nan')):7.0f} p99 "
                      f"{d.get('sat_p99', float('nan')):7.0f} max {d.get('sat_max', 0):6d} "
                      f"(iterations {d.get('iterations_max', 0)}, capped {d['capped_steps']})",
                      flush=True)  # fmt: skip
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        meta = {"command": "python bench/pil_adversarial.py " + " ".join(argv or sys.argv[1:]),
                "steps": args.steps, "search": args.search, "seed": args.seed,
                "opt": args.opt, "priorities": prio,
                "target": f"{pil.CPU}, QEMU {pil.MACHINE}, -icount shift=0, {args.opt}",
                }  # fmt: skip
        args.json.write_text(json.dumps({"meta": meta, "runs": runs}, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
