"""The published worst case per optimisation level (issue 22; docs/firmware.md, "The worst
case per optimisation level"): bench/results/pil_adversarial_{O2,Os,O3}.json, each a PIL
run of at least 100,000 adversarial steps of the default configuration, within the
instruction and stack bounds of firmware/budgets.toml, the static stack of each level
(bench/results/footprint.json, libm's frames counted) at least the stack painted in its run,
and the page's table the files' figures; with axis priorities the same (their own ceiling).
The runs themselves are benches (about a minute each): tests/test_pil.py replays the -O2
run's worst inputs on every CI run."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from msvctl.target import pil

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "bench" / "results"
LEVELS = {"O2": "", "Os": "_Os", "O3": "_O3"}


def _run(level: str) -> dict:  # type: ignore[type-arg]
    data = json.loads((RESULTS / f"pil_adversarial_{level}.json").read_text())
    assert data["meta"]["opt"] == f"-{level}", data["meta"]
    (run,) = [r for r in data["runs"] if r["kind"] == "dob-mpc"]
    return run  # type: ignore[no-any-return]


@pytest.mark.parametrize("level", list(LEVELS))
def test_each_level_within_its_published_bound(level: str) -> None:
    budgets = pil.load_budgets()
    run = _run(level)
    assert run["calls"] >= 100_000
    assert run["alloc_step_iter"] == 3 and run["budget_arg"] == "default"
    assert "angles" in run["generators"] and "search" in run["generators"]
    sat = sum(g["saturated_steps"] for g in run["generators"].values())
    assert sat >= 0.99 * sum(g["steps"] for g in run["generators"].values())
    suffix = LEVELS[level]
    what = f"DOB-MPC, default configuration, {level}, adversarial run"
    pil.check_budget(f"instructions.step_saturated_default{suffix}", run["worst"], what, budgets)
    pil.check_budget(f"stack.step_static{suffix}", run["stack_max"], what, budgets)
    pil.check_budget("stack.step_painted", run["stack_max"], what, budgets)
    footprint = json.loads((RESULTS / "footprint.json").read_text())
    static = footprint["builds"][f"m4f_float_{level}"]["stack_static"]
    assert static["msv_ctrl_step_one_level"]["bytes"] >= run["stack_max"], level


def test_the_table_is_the_runs() -> None:
    doc = (ROOT / "docs" / "firmware.md").read_text(encoding="utf-8")
    section = doc.split("### The worst case per optimisation level", 1)[1].split("\n### ", 1)[0]
    budgets = pil.load_budgets()
    footprint = json.loads((RESULTS / "footprint.json").read_text())
    for level, suffix in LEVELS.items():
        run = _run(level)
        row = re.search(rf"^\| -{level} \| ([\d,]+) \| ([\d,]+) \| ([\d,]+) \| ([\d,]+) \| "
                        rf"([\d,]+) \|$", section, re.M)  # fmt: skip
        assert row, level
        got = [int(x.replace(",", "")) for x in row.groups()]
        static = footprint["builds"][f"m4f_float_{level}"]["stack_static"]
        want = [run["calls"], run["worst"],
                budgets[f"instructions.step_saturated_default{suffix}"].limit,
                run["stack_max"], static["msv_ctrl_step_one_level"]["bytes"]]  # fmt: skip
        assert got == want, (level, got, want)


def test_priorities_within_their_published_bound() -> None:
    """With axis priorities (heave, roll, pitch first) and the default step budget:
    bench/results/pil_adversarial_priorities.json is a run of at least 100,000 adversarial
    steps within firmware/budgets.toml's instruction ceiling for the priority solver and
    its static stack (which bounds the stack painted in the run)."""
    budgets = pil.load_budgets()
    data = json.loads((RESULTS / "pil_adversarial_priorities.json").read_text())
    (run,) = [r for r in data["runs"] if r["kind"] == "dob-mpc" and r["budget_arg"] == "default"]
    assert run["calls"] >= 100_000 and run["alloc_step_iter"] == 3
    assert run["priorities"] and "angles" in run["generators"]
    what = "DOB-MPC, default configuration with priorities, adversarial run"
    pil.check_budget("instructions.step_saturated_priorities", run["worst"], what, budgets)
    pil.check_budget("stack.step_static_priorities", run["stack_max"], what, budgets)
    footprint = json.loads((RESULTS / "footprint.json").read_text())
    static = footprint["builds"]["m4f_float_O2"]["stack_static"]["msv_ctrl_step"]["bytes"]
    assert static >= run["stack_max"]
