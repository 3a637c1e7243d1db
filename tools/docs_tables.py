#!/usr/bin/env python3
"""The tables of README.md and docs/ that a command measures, generated from its results file.

A generated block in a Markdown file sits between two HTML comments (invisible when the
page is rendered)::

    <!-- generated: NAME (python tools/docs_tables.py) -->
    ...
    <!-- end generated: NAME -->

and NAME is one of the renderers below; each reads the results file that its command wrote
under ``bench/results/`` (the command is named in the block's first line) and returns the
block's Markdown. ``python tools/docs_tables.py`` rewrites every block of README.md and
docs/*.md from the results files; ``--check`` changes nothing and exits 1 listing the blocks
that differ from what their results file gives (``tests/test_docs_tables.py`` runs it), so a
figure typed by hand, or a results file measured again without regenerating the docs, fails
CI. A renderer whose results file is missing is an error, not a skip.

Usage::

    python tools/docs_tables.py [--check] [--root .]
"""

from __future__ import annotations

import argparse
import json
import re
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
RESULTS = Path("bench") / "results"

_BLOCK = re.compile(
    r"(<!-- generated: (?P<name>[\w-]+)[^\n]*-->\n)(?P<body>.*?)"
    r"(<!-- end generated: (?P=name) -->)",
    re.S,
)


def _load_json(root: Path, name: str) -> Any:
    path = root / RESULTS / name
    if not path.is_file():
        raise FileNotFoundError(f"{path}: results file missing (run the command it names)")
    return json.loads(path.read_text(encoding="utf-8"))


def _num(x: float, digits: int = 3) -> str:
    """A figure to ``digits`` significant digits, thousands separated when >= 1000."""
    if x == 0:
        return "0"
    if abs(x) >= 1000:
        return f"{round(x):,}"
    return f"{x:.{digits}g}"


def nmpc_bench(root: Path) -> str:
    """``msvctl bench --json bench/results/nmpc_bench.json`` writes nmpc_bench.md beside it."""
    path = root / RESULTS / "nmpc_bench.md"
    if not path.is_file():
        raise FileNotFoundError(f"{path}: results file missing (msvctl bench --json ...)")
    return path.read_text(encoding="utf-8").strip() + "\n"


def sil_speed(root: Path) -> str:
    """``python bench/sil_speed.py --json bench/results/sil_speed.json``."""
    d = _load_json(root, "sil_speed.json")
    lines = [
        f"Scenario `{d['scenario']}`, {d['duration_s']:g} s simulated, median of "
        f"{d['repeats']} runs; load average {d['load']:.1f} on {d['cpu_count']} CPUs.",
        "",
        "| controller | Python loop: wall (ms), x real time | C loop: wall (ms), x real time |",
        "|---|---|---|",
    ]
    for kind, row in d["controllers"].items():
        py, c = row["python"], row["c"]
        lines.append(
            f"| {kind} | {py['wall_ms']:.1f}, {_num(d['duration_s'] * 1e3 / py['wall_ms'])}x "
            f"| {c['wall_ms']:.1f}, {_num(d['duration_s'] * 1e3 / c['wall_ms'])}x |"
        )
    lines += ["", "Where the C engine's time goes (DOB-MPC, CPU, median ms):", "",
              "| part | ms |", "|---|---|"]  # fmt: skip
    lines += [f"| {k} | {v:.2f} |" for k, v in d["c_engine_dob_mpc_cpu_ms"].items()]
    return "\n".join(lines) + "\n"


def campaign_speed(root: Path) -> str:
    """``python bench/campaign_speed.py --json bench/results/campaign_speed.json``."""
    d = _load_json(root, "campaign_speed.json")
    lines = [
        f"Scenario `{d['scenario']}`, {d['runs']} runs of {' '.join(d['controllers'])}; load "
        f"average {d['load']:.1f} on {d['cpu_count']} CPUs; `runs.csv` byte-identical across "
        f"the backends: {'yes' if d['identical'] else 'NO'}.",
        "",
        f"| backend | wall time, {d['runs']} runs (s) | runs/s |",
        "|---|---|---|",
    ]
    for b in d["backends"]:
        lines.append(f"| {b['backend']} | {b['wall_s']:.1f} | {d['runs'] / b['wall_s']:.0f} |")
    return "\n".join(lines) + "\n"


def _tool(name: str) -> Any:
    """A module of tools/ by file name (the tools are scripts, not a package)."""
    import importlib.util

    path = Path(__file__).resolve().parent / f"{name}.py"
    spec = importlib.util.spec_from_file_location(f"_docs_tables_{name}", path)
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod
    spec.loader.exec_module(mod)
    return mod


def budgets(root: Path) -> str:
    """``firmware/budgets.toml`` against the figures measured: ``python tools/footprint.py
    --json bench/results/footprint.json`` (flash, stack, sizeof), ``python bench/pil_cost.py
    --json bench/results/pil_cost_after.json`` (the free step on the paper scenario) and
    ``python bench/pil_adversarial.py --json bench/results/pil_adversarial.json`` (the
    worst saturated step on adversarial inputs, per step budget)."""
    import tomllib

    limits = tomllib.loads((root / "firmware" / "budgets.toml").read_text(encoding="utf-8"))
    figures: dict[str, tuple[float, str]] = dict(
        _tool("footprint").budget_figures(_load_json(root, "footprint.json"))
    )
    paper = next(r for r in _load_json(root, "pil_cost_after.json")["steps"]
                 if r["scenario"] == "paper" and r["controller"] == "dob-mpc")  # fmt: skip
    figures["instructions.step_free"] = (paper["free_max"], "paper, DOB-MPC, every step (PIL)")
    runs = _load_json(root, "pil_adversarial.json")["runs"]
    for name, arg in (("instructions.step_saturated_default", "default"),
                      ("instructions.step_saturated_budget3", 3)):  # fmt: skip
        run = next(r for r in runs if r["kind"] == "dob-mpc" and (
            r["budget_arg"] == arg if arg == "default" else r["alloc_step_iter"] == arg))
        figures[name] = (max(g["sat_max"] for g in run["generators"].values()),
                         f"adversarial inputs, alloc_step_iter {run['alloc_step_iter']} (PIL)")
    painted, where = figures["stack.step_painted"]
    adversarial = max(r["stack_max"] for r in runs)
    if adversarial > painted:
        figures["stack.step_painted"] = (adversarial, "painted, adversarial inputs (PIL)")
    unit = {"instructions": "", "stack": " B", "ram": " B", "flash": " B"}
    lines = ["| budget | limit | measured | where measured |", "|---|---|---|---|"]
    for table, entries in limits.items():
        for key, limit in entries.items():
            name = f"{table}.{key}"
            if name not in figures:
                raise KeyError(f"budgets.toml: {name} has no measured figure in bench/results")
            value, where = figures[name]
            mark = "" if value <= limit else " **(exceeded)**"
            lines.append(f"| `{name}` | {limit:,}{unit[table]} | {value:,.0f}{unit[table]}{mark} "
                         f"| {where} |")  # fmt: skip
    return "\n".join(lines) + "\n"


def _mn(row: dict[str, Any], a: str, b: str) -> str:
    """``median / max`` of a row, '-' where the row has none."""
    if a not in row or row.get(a) is None:
        return "-"
    return f"{row[a]:,.0f} / {row[b]:,.0f}"


def _pil_cost_table(now: dict[str, Any], before: dict[tuple[str, str], Any] | None) -> list[str]:
    """The rows of a ``bench/pil_cost.py`` run: one per scenario and controller; the 0.1
    column when ``before`` (the same command's run at msvctl 0.1) is given."""
    old = "| 0.1: median / max " if before is not None else ""
    lines = [
        f"| scenario, controller {old}| median / max | free: median / max "
        "| saturated: median / max (steps) | allocator alone, saturated: median / max "
        "| max share of 50 ms |",
        "|---|" + ("---|" if before is not None else "") + "---|---|---|---|---|",
    ]
    for r in now["steps"]:
        sat = (f"{_mn(r, 'sat_median', 'sat_max')} ({r['saturated_steps']:,.0f})"
               if r.get("saturated_steps") else "- (0)")  # fmt: skip
        alloc = _mn(r, "alloc_sat_median", "alloc_sat_max") if r.get("saturated_steps") else "-"
        share = 100.0 * r["max"] / (0.05 * 168e6)
        b = "" if before is None else (
            _mn(before.get((r["scenario"], r["controller"]), {}), "median", "max") + " | ")
        lines.append(
            f"| {r['scenario']}, {r['controller']} | {b}{_mn(r, 'median', 'max')} | "
            f"{_mn(r, 'free_median', 'free_max')} | {sat} | {alloc} | {share:.2f} % |"
        )
    return lines


def pil_cost(root: Path) -> str:
    """``python bench/pil_cost.py --json bench/results/pil_cost_after.json`` against the
    same command's run at msvctl 0.1 (``bench/results/pil_cost_before.json``)."""
    now = _load_json(root, "pil_cost_after.json")
    before = {(r["scenario"], r["controller"]): r
              for r in _load_json(root, "pil_cost_before.json")["steps"]}  # fmt: skip
    lines = _pil_cost_table(now, before)
    lines += ["", "`msv_alloc_run` alone, cold, on saturated wrenches (+-4 x 872.8 N per axis):",
              "", "| failed thrusters | wrenches | median | p90 | max | iterations: median / max |",
              "|---|---|---|---|---|---|"]  # fmt: skip
    for k, a in now["alloc_saturated"].items():
        lines.append(f"| {k} | {a['count']} | {a['median']:,.0f} | {a['p90']:,.0f} | "
                     f"{a['max']:,.0f} | {a['iterations_median']:g} / {a['iterations_max']} |")
    return "\n".join(lines) + "\n"


def pil_cost_sea(root: Path) -> str:
    """``python bench/pil_cost.py --scenarios noisy_sensors station_keeping dropouts
    thruster_failure two_thruster_failure --kinds dob-mpc --wrenches 0 --json
    bench/results/pil_cost_sea.json``: DOB-MPC on the other sea scenarios."""
    return "\n".join(_pil_cost_table(_load_json(root, "pil_cost_sea.json"), None)) + "\n"


def pil_adversarial(root: Path) -> str:
    """``python bench/pil_adversarial.py --json bench/results/pil_adversarial.json``: the
    worst saturated DOB-MPC step per input generator and step budget."""
    runs = _load_json(root, "pil_adversarial.json")["runs"]
    gens = list(runs[0]["generators"])
    lines = ["| `alloc_step_iter` | " + " | ".join(gens) + " | worst | stack (B) |",
             "|---|" + "---|" * (len(gens) + 2)]  # fmt: skip
    for r in runs:
        label = {"default": f"{r['alloc_step_iter']} (the default)", 0: "0 (none)"}.get(
            r["budget_arg"], f"{r['alloc_step_iter']} (set)")
        worst = max(g["sat_max"] for g in r["generators"].values())
        cells = " | ".join(f"{r['generators'][g]['sat_max']:,}" for g in gens)
        lines.append(f"| {label} | {cells} | **{worst:,}** | {r['stack_max']:,} |")
    return "\n".join(lines) + "\n"


def property_ratios(root: Path) -> str:
    """``MSVCTL_RATIOS_FILE=bench/results/property_ratios.json python -m pytest
    tests/properties/test_prop_observer.py tests/properties/test_prop_closed_loop.py``: the
    worst and median observed error / bound of each property (profile ci)."""
    rows = _load_json(root, "property_ratios.json")
    lines = ["| bound | examples | worst | median |", "|---|---|---|---|"]
    lines += [f"| {r['bound'].replace('|', chr(92) + '|')} | {r['examples']} | "
              f"{r['worst']:.3g} | {r['median']:.3g} |" for r in rows]  # fmt: skip
    return "\n".join(lines) + "\n"


def _campaign(name: str) -> Callable[[Path], str]:
    """``python bench/campaign_ordering.py`` (campaign ``name`` of its ``CAMPAIGNS``): the
    status table and the ordering tables of ``bench/results/campaign_<name>/summary.json``."""

    def render(root: Path) -> str:
        from msvctl.studies import campaign as cmp

        summary = _load_json(root, f"campaign_{name}/summary.json")
        return (
            "\n".join(cmp.status_markdown(summary["statuses"]))
            + "\n\n"
            + cmp.ordering_markdown(summary["statistics"])
        )

    return render


#: block name -> renderer (root -> Markdown)
RENDERERS: dict[str, Callable[[Path], str]] = {
    "budgets": budgets,
    "pil-cost": pil_cost,
    "pil-cost-sea": pil_cost_sea,
    "pil-adversarial": pil_adversarial,
    "property-ratios": property_ratios,
    "nmpc-bench": nmpc_bench,
    "sil-speed": sil_speed,
    "campaign-speed": campaign_speed,
    "campaign-example_trim": _campaign("example_trim"),
    "campaign-coefficients": _campaign("coefficients"),
}


def markdown_files(root: Path) -> list[Path]:
    """README.md and every docs/*.md."""
    return [root / "README.md", *sorted((root / "docs").glob("*.md"))]


def render_file(root: Path, text: str, where: str) -> str:
    """``text`` with every generated block rendered again from its results file."""

    def sub(m: re.Match[str]) -> str:
        name = m.group("name")
        if name not in RENDERERS:
            raise KeyError(f"{where}: unknown generated block {name!r} (known: "
                           f"{', '.join(sorted(RENDERERS))})")  # fmt: skip
        return m.group(1) + RENDERERS[name](root) + m.group(4)

    return _BLOCK.sub(sub, text)


def blocks_in(text: str) -> list[str]:
    """The names of the generated blocks of a Markdown text, in order."""
    return [m.group("name") for m in _BLOCK.finditer(text)]


def main(argv: list[str] | None = None) -> int:
    """Rewrite (or ``--check``) every generated block; exit 1 when a check finds a stale one."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true", help="change nothing; exit 1 if stale")
    ap.add_argument("--root", type=Path, default=ROOT, help="repository root")
    args = ap.parse_args(argv)
    stale = []
    for path in markdown_files(args.root):
        text = path.read_text(encoding="utf-8")
        new = render_file(args.root, text, str(path))
        if new != text:
            stale.append(path)
            if not args.check:
                path.write_text(new, encoding="utf-8")
    rel = [str(p.relative_to(args.root)) for p in stale]
    if args.check:
        if rel:
            print("generated blocks differ from their results files: " + ", ".join(rel)
                  + " (python tools/docs_tables.py rewrites them)", file=sys.stderr)  # fmt: skip
            return 1
        return 0
    print("rewritten: " + (", ".join(rel) if rel else "nothing (all up to date)"))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
