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


# the longer worst-case searches of bench/pil_adversarial.py (docs/firmware.md)
ADVERSARIAL_SEARCHES = ("pil_adversarial_seed5.json", "pil_adversarial_history3.json")


def budgets(root: Path) -> str:
    """``firmware/budgets.toml`` against the figures measured: ``python tools/footprint.py
    --json bench/results/footprint.json`` (flash, stack, sizeof), ``python bench/pil_cost.py
    --json bench/results/pil_cost_after.json`` (the free step on the paper scenario) and
    ``python bench/pil_adversarial.py --json bench/results/pil_adversarial.json`` and its
    two longer searches (the worst saturated step on adversarial inputs, per step budget),
    and its runs per optimisation level (``--opt=-Os``, ``--opt=-O3``:
    ``bench/results/pil_adversarial_<level>.json``)."""
    import tomllib

    limits = tomllib.loads((root / "firmware" / "budgets.toml").read_text(encoding="utf-8"))
    figures: dict[str, tuple[float, str]] = dict(
        _tool("footprint").budget_figures(_load_json(root, "footprint.json"))
    )
    paper = next(r for r in _load_json(root, "pil_cost_after.json")["steps"]
                 if r["scenario"] == "paper" and r["controller"] == "dob-mpc")  # fmt: skip
    figures["instructions.step_free"] = (paper["free_max"], "paper, DOB-MPC, every step (PIL)")
    runs = _load_json(root, "pil_adversarial.json")["runs"]
    # the longer searches (seed 5, three inputs of history) hold the default's budget of 3
    searches = [r for f in ADVERSARIAL_SEARCHES for r in _load_json(root, f)["runs"]]
    for name, arg in (("instructions.step_saturated_default", "default"),
                      ("instructions.step_saturated_budget3", 3)):  # fmt: skip
        run = next(r for r in runs if r["kind"] == "dob-mpc" and (
            r["budget_arg"] == arg if arg == "default" else r["alloc_step_iter"] == arg))
        worst = max([max(g["sat_max"] for g in run["generators"].values())]
                    + [r["worst"] for r in searches if r["kind"] == "dob-mpc"
                       and r["alloc_step_iter"] == run["alloc_step_iter"]])  # fmt: skip
        figures[name] = (worst, f"adversarial inputs, alloc_step_iter {run['alloc_step_iter']}, "
                         "worst of three searches (PIL)")  # fmt: skip
    # the worst case per optimisation level (bench/pil_adversarial.py --opt=<level>)
    for level in ("Os", "O3"):
        run = next(r for r in _load_json(root, f"pil_adversarial_{level}.json")["runs"]
                   if r["kind"] == "dob-mpc")  # fmt: skip
        figures[f"instructions.step_saturated_default_{level}"] = (
            run["worst"], f"adversarial inputs, default configuration, -{level} ({run['calls']:,} "
            "steps, PIL)")
    # with axis priorities (bench/pil_adversarial.py --priorities heave,roll,pitch)
    prio = next(r for r in _load_json(root, "pil_adversarial_priorities.json")["runs"]
                if r["kind"] == "dob-mpc" and r["budget_arg"] == "default")  # fmt: skip
    figures["instructions.step_saturated_priorities"] = (
        prio["worst"], f"adversarial inputs, priorities heave/roll/pitch, default budget "
        f"({prio['calls']:,} steps, PIL)")
    painted, where = figures["stack.step_painted"]
    adversarial = max(r["stack_max"] for r in runs)
    if adversarial > painted:
        figures["stack.step_painted"] = (adversarial, "painted, adversarial inputs (PIL)")
    # the navigator and the controller per sample (bench/pil_nav_cost.py)
    nav = _load_json(root, "pil_nav_cost.json")["runs"]
    for name, key in (("instructions.navstep_median", "median"),
                      ("instructions.navstep_worst", "worst"), ("stack.navstep_painted", "stack"),
                      ("ram.sizeof_nav_float", "sizeof_nav")):  # fmt: skip
        r = max(nav, key=lambda r, k=key: r[k])  # type: ignore[misc]
        what = {"median": "median over the samples", "worst": "worst sample",
                "stack": "painted, the larger of the two calls",
                "sizeof_nav": "NAV_INIT reply, M4F float"}[key]  # fmt: skip
        figures[name] = (r[key], f"navigator and controller, {r['scenario']}, {what} (PIL)")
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


def pil_adversarial_priorities(root: Path) -> str:
    """``python bench/pil_adversarial.py --steps 14000 --search 20000 --json
    bench/results/pil_adversarial_priorities.json --budgets default --priorities
    heave,roll,pitch``: the worst saturated DOB-MPC step per generator with axis
    priorities, its steps, the random generator's median and the painted stack."""
    runs = _load_json(root, "pil_adversarial_priorities.json")["runs"]
    gens = list(runs[0]["generators"])
    lines = ["| `alloc_step_iter`, priorities heave/roll/pitch | steps | " + " | ".join(gens)
             + " | worst | median (random) | stack (B) |",
             "|---|---|" + "---|" * (len(gens) + 3)]  # fmt: skip
    for r in runs:
        label = {"default": f"{r['alloc_step_iter']} (the default)", 0: "0 (none)"}.get(
            r["budget_arg"], f"{r['alloc_step_iter']} (set)")
        worst = max(g["sat_max"] for g in r["generators"].values())
        steps = r["calls"]
        cells = " | ".join(f"{r['generators'][g]['sat_max']:,}" for g in gens)
        med = r["generators"].get("random", {}).get("sat_median")
        lines.append(f"| {label} | {steps:,} | {cells} | **{worst:,}** | "
                     f"{'-' if med is None else f'{med:,.0f}'} | {r['stack_max']:,} |")
    return "\n".join(lines) + "\n"


def pil_nav_cost(root: Path) -> str:
    """``python bench/pil_nav_cost.py --json bench/results/pil_nav_cost.json``: the onboard
    navigator and the controller on its estimate per sample (NAVSTEP), DOB-MPC."""
    runs = _load_json(root, "pil_nav_cost.json")["runs"]
    lines = ["| scenario | samples | median | p99 | worst = navigator + controller (replayed "
             "samples) | navigator alone: "
             "median / worst | controller alone: median / worst | samples replaying a fix: "
             "count, median / worst | stack: pair (navigator / controller) |",
             "|---|---|---|---|---|---|---|---|---|"]  # fmt: skip

    def n(x: float | None) -> str:
        return "-" if x is None else f"{x:,.0f}"

    for r in runs:
        lines.append(
            f"| {r['scenario']} | {r['samples']:,} | {n(r['median'])} | {n(r['p99'])} | "
            f"{n(r['worst'])} = {n(r['worst_nav'])} + {n(r['worst_ctrl'])} "
            f"({r['worst_replay_depth']}) | {n(r['nav_median'])} / "
            f"{n(r['nav_worst'])} | {n(r['ctrl_median'])} / {n(r['ctrl_worst'])} | "
            f"{r['fix_replays']:,}, {n(r['fix_replay_median'])} / {n(r['fix_replay_worst'])} | "
            f"{r['stack']:,} B ({r['nav_stack']:,} / {r['ctrl_stack']:,}) |"
        )
    sizes = sorted({r["sizeof_nav"] for r in runs})
    lines.append("")
    lines.append(f"sizeof(msv_nav) {' / '.join(f'{x:,}' for x in sizes)} B in float (the RAM "
                 f"of one navigator, beside sizeof(msv_ctrl) {runs[0]['sizeof_ctrl']:,} B); "
                 f"msv_nav_init {runs[0]['nav_init_instructions']:,} instructions, "
                 f"{runs[0]['nav_init_stack']:,} B of stack. The thrust differs from the host "
                 "float build's run by at most "
                 + ", ".join(f"{r['thrust_max_diff_vs_host_float']:.3g} N ({r['scenario']})"
                             for r in runs) + ".")  # fmt: skip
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


def alloc_cost(root: Path) -> str:
    """``python bench/alloc_cost.py --wrenches 300 --json bench/results/alloc_cost.json``:
    ``msv_alloc_run`` alone, cold, on the target, per wrench set and fault count."""
    d = _load_json(root, "alloc_cost.json")
    lines = ["| wrenches | failed thrusters | calls | p50 | p90 | p99 | max "
             "| iterations: median / max | stack (B) |", "|---|---|---|---|---|---|---|---|---|"]
    for key, r in d.items():
        name, failed = key.split("/")
        lines.append(f"| {name} | {failed} | {r['count']} | {r['p50']:,.0f} | {r['p90']:,.0f} | "
                     f"{r['p99']:,.0f} | {r['max']:,.0f} | {r['iterations_median']:g} / "
                     f"{r['iterations_max']} | {r['stack_max']:,} |")  # fmt: skip
    return "\n".join(lines) + "\n"


#: footprint.json's static stack entries, in the order of the table, with what each is
_STACK_ENTRIES = {
    "msv_ctrl_step_one_level": "`msv_ctrl_step` without axis priorities",
    "msv_ctrl_step": "`msv_ctrl_step` with axis priorities",
    "msv_alloc_run": "`msv_alloc_run`",
    "msv_ctrl_init": "`msv_ctrl_init`",
    "msv_ctrl_set_faults": "`msv_ctrl_set_faults`",
}


def stack_static(root: Path) -> str:
    """``python tools/footprint.py --json bench/results/footprint.json``: the deepest static
    path of each entry point (``-fstack-usage`` along ``-fcallgraph-info``, M4F float -O2)
    and the stack painted on the target."""
    d = _load_json(root, "footprint.json")
    st = d["builds"]["m4f_float_O2"]["stack_static"]
    lines = ["| entry point | static (B) | deepest path (frames) |", "|---|---|---|"]
    for key, what in _STACK_ENTRIES.items():
        e = st[key]
        lines.append(f"| {what} | {e['bytes']:,} | {' + '.join(e['path'])} |")
    m = d["measured"]
    sat = max(v["step_stack_max"] for k, v in m.items() if k in ("dob-mpc", "i-mpc", "dob-smc"))
    n = m["dob-mpc"]["steps"]
    lines += ["", f"Painted on the target: a saturated step {sat:,.0f} B (the three kinds, "
              f"{n} saturated steps each), a free step {m['paper_dob_mpc']['step_stack_max']:,.0f}"
              f" B (paper, DOB-MPC), `msv_ctrl_init` {m['dob-mpc']['init_stack']:,.0f} B."]
    return "\n".join(lines) + "\n"


# ------------------------------------------------------------------ docs/noise.md


def _skey(s: dict[str, Any]) -> str:
    return json.dumps(s, sort_keys=True)


class _Noise:
    """``bench/results/noise_tradeoff.json`` indexed: runs by (scenario, setting, seed)."""

    def __init__(self, root: Path) -> None:
        self.d = _load_json(root, "noise_tradeoff.json")
        if self.d.get("selected") is None:
            raise ValueError("noise_tradeoff.json: no selected setting (a run with --no-checks?)")
        self.runs = {(r["scenario"], _skey(r["setting"]), r["sensor_seed"]): r
                     for r in self.d["runs"]}  # fmt: skip
        self.models = {_skey(m["setting"]): m for m in self.d["models"]}
        self.replay = {_skey(r["setting"]): r for r in self.d["replay"]}
        self.letter, self.centre, self.best = (self.d[k] for k in ("letter", "centre", "selected"))

    def run(self, scenario: str, s: dict[str, Any], seed: int | None = None) -> dict[str, Any]:
        return self.runs[(scenario, _skey(s), seed)]

    def model(self, s: dict[str, Any]) -> dict[str, Any]:
        return self.models[_skey(s)]


def _pose(p: list[float]) -> str:
    return "off" if p == [0.0, 0.0] else f"{p[0]:g}/{p[1]:g}"


def _change(s: dict[str, Any], base: dict[str, Any]) -> str:
    """A setting named by what it changes from ``base`` ("Lambda 10", "pose off", ...)."""
    names = {"lam": ("Lambda", "{:g}"), "Tp": ("Tp", "{:g}"), "order": ("order", "{}"),
             "vel": ("velocity", "{:g}")}  # fmt: skip
    out = []
    for k, (label, fmt) in names.items():
        if s[k] != base[k]:
            v = "off" if k == "vel" and s[k] == 0 else fmt.format(s[k])
            out.append(f"{label} {v}")
    if s["pose"] != base["pose"]:
        out.append(f"pose {_pose(s['pose'])}")
    return ", ".join(out)


def _cm(x: float) -> str:
    return f"{100 * x:#.3g} cm"


def _nodot(text: str) -> str:
    """``format(x, "#.3g")`` keeps trailing zeros (4.40) but leaves "100." for 100: drop
    that point."""
    return re.sub(r"(?<=\d)\.(?![\d])(?=[ |/;,)%^-]|$)", "", text, flags=re.M)


def _span(xs: list[float], fmt: str) -> str:
    lo, hi = fmt.format(min(xs)), fmt.format(max(xs))
    return lo if lo == hi else f"{lo}-{hi}"


def noise_summary(root: Path) -> str:
    """``python bench/noise_tradeoff.py --json bench/results/noise_tradeoff.json``: the
    letter's and the recommended setting on the full scenarios, and on the other seeds."""
    n = _Noise(root)
    L, R = n.letter, n.best
    lines = ["| DOB-MPC, full scenarios | pos RMS | pos max | att RMS | saturated | thrust rate |",
             "|---|---|---|---|---|---|"]  # fmt: skip

    def row(label: str, r: dict[str, Any]) -> str:
        return (f"| {label} | {_cm(r['pos_rms'])} | {_cm(r['pos_max'])} | {r['att_deg']:#.2g} deg"
                f" | {r['sat']:.1f} % | {r['rate']:.0f} N/s |")

    lines.append(row("`noisy_sensors`, letter's setting", n.run("noisy_sensors", L)))
    lines.append(row("`noisy_sensors`, recommended", n.run("noisy_sensors", R)))
    other = [n.run("noisy_sensors", R, s) for s in n.d["seeds"][1:]]
    lines.append(
        f"| same, {len(other)} other noise seeds | "
        f"{_span([r['pos_rms'] * 100 for r in other], '{:#.3g}')} cm | "
        f"{_span([r['pos_max'] * 100 for r in other], '{:#.2g}')} cm | "
        f"{_span([r['att_deg'] for r in other], '{:#.2g}')} deg | "
        f"{_span([r['sat'] for r in other], '{:.1f}')} % | "
        f"{_span([r['rate'] for r in other], '{:.0f}')} N/s |")
    lines.append(row("`realistic_dive` (no noise), letter's", n.run("realistic_dive", L)))
    lines.append(row("`realistic_dive` (no noise), recommended", n.run("realistic_dive", R)))
    a, b = n.run("current_step", L), n.run("current_step", R)
    lines.append(f"| `current_step`, letter's / recommended | {100 * a['pos_rms']:#.3g} / "
                 f"{_cm(b['pos_rms'])} | {100 * a['pos_max']:#.3g} / {_cm(b['pos_max'])} | "
                 f"{a['att_deg']:#.2g} / {b['att_deg']:#.2g} deg | {a['sat']:.1f} / "
                 f"{b['sat']:.1f} % | {a['rate']:.0f} / {b['rate']:.0f} N/s |")  # fmt: skip
    return _nodot("\n".join(lines) + "\n")


def noise_observer(root: Path) -> str:
    """Surge: the observer's noise by the white-input estimate, exactly, and in the replay
    (``bench/results/noise_tradeoff.json``)."""
    n = _Noise(root)
    obs = {o["lam"]: o for o in n.d["derived"]["observer_surge"]}
    L = n.letter
    l1 = dict(L, lam=1.0)
    l1o2 = dict(L, lam=1.0, order=2)
    lines = ["| Lambda (1/s) | white-input estimate | exact | replay, measured |",
             "|---|---|---|---|"]  # fmt: skip
    for label, s, white, exact in (
        (f"{L['lam']:g}", L, obs[L["lam"]]["white"], obs[L["lam"]]["exact"]),
        ("1", l1, obs[1.0]["white"], obs[1.0]["exact"]),
        ("1, order 2", l1o2, None, obs[1.0]["exact_order2"]),
    ):
        w = "-" if white is None else f"{white:.0f} N"
        lines.append(f"| {label} | {w} | {exact:.0f} N | "
                     f"{n.replay[_skey(s)]['w_measured'][0]:.0f} N |")  # fmt: skip
    return _nodot("\n".join(lines) + "\n")


def noise_law(root: Path) -> str:
    """The law's feedback of the measured noise, k0 M sigma_p and k1 M sigma_v per axis at
    Tp = 2 s (closed form; ``bench/results/noise_tradeoff.json``, "derived")."""
    t = _Noise(root).d["derived"]["Tp2"]
    unit = ["N"] * 3 + ["N m"] * 3
    lines = ["| Tp = 2 s | surge | sway | heave | roll | pitch | yaw |",
             "|---|---|---|---|---|---|---|"]  # fmt: skip
    for key, label in (("k0_M_sigma_p", "k0 M sigma_p"), ("k1_M_sigma_v", "k1 M sigma_v")):
        lines.append(f"| {label} | " + " | ".join(f"{v:.0f} {u}" for v, u in zip(t[key], unit,
                                                                                   strict=True))
                     + " |")  # fmt: skip
    return _nodot("\n".join(lines) + "\n")


def noise_model(root: Path) -> str:
    """The linear model against the measurements (``bench/results/noise_tradeoff.json``)."""
    n = _Noise(root)
    L, C, R = n.letter, n.centre, n.best
    lim = n.d["derived"]["thrust_max"]

    def three(v: list[float]) -> str:
        return " / ".join(f"{x:.0f}" for x in v[:3])

    rl, r1, rr = (n.replay[_skey(s)] for s in (L, dict(L, lam=1.0), R))
    lines = ["| | model | measured |", "|---|---|---|",
             f"| W_hat noise, letter's setting, surge / sway / heave (N) | {three(rl['w_model'])} "
             f"| {three(rl['w_measured'])} (replay) |",
             f"| tau noise, Lambda = 1, surge / sway / heave (N) | {three(r1['tau_model'])} | "
             f"{three(r1['tau_measured'])} (replay) |",
             f"| tau noise, recommended, surge / sway / heave (N) | {three(rr['tau_model'])} | "
             f"{three(rr['tau_measured'])} (replay) |"]  # fmt: skip
    for label, s in (("letter's setting", L), ("Lambda = 1", dict(L, lam=1.0)),
                     ("recommended", R)):  # fmt: skip
        t = n.model(s)["T_std"]
        lines.append(f"| thrust noise std, {label} | {t:.0f} N, {t / lim:#.2g} x the limit | "
                     f"saturated {n.run('noisy_sensors', s)['sat']:.1f} % |")
    pairs = ((R, C), (dict(C, vel=5.0), dict(C, vel=10.0)))
    for label, (a, b) in zip((f"recommended / centre (w_v = {C['vel']:g})",
                              "Lambda = 1, order 2, w_v = 5 / 10"), pairs, strict=True):
        lines.append(f"| thrust rate, {label} | {n.model(a)['rate']:.0f} / "
                     f"{n.model(b)['rate']:.0f} N/s | {n.run('noisy_sensors', a)['rate']:.0f} / "
                     f"{n.run('noisy_sensors', b)['rate']:.0f} N/s |")  # fmt: skip
    noisy, clean = n.run("noisy_sensors", R)["pos_rms"], n.run("realistic_dive", R)["pos_rms"]
    lines.append(f"| position RMS due to noise, recommended | {100 * n.model(R)['pos']:#.2g} cm | "
                 f"sqrt({100 * noisy:#.3g}^2 - {100 * clean:#.2g}^2) = "
                 f"{100 * (noisy**2 - clean**2) ** 0.5:#.2g} cm |")  # fmt: skip
    return _nodot("\n".join(lines) + "\n")


def _noise_sweep(root: Path, step: str, base_key: str, base_label: str) -> str:
    n = _Noise(root)
    base = n.d[base_key]
    lines = ["| setting | pos RMS (m) | pos max (m) | att RMS (deg) | sat % | rate (N/s) "
             "| model: pos | rate | T std (N) |", "|---|---|---|---|---|---|---|---|---|"]
    for s in n.d[step]:
        r, m = n.run("noisy_sensors", s), n.model(s)
        label = _change(s, base) or base_label
        model = ("unstable | - | -" if not m["stable"] else
                 f"{m['pos']:.4f} | {m['rate']:.0f} | {m['T_std']:.0f}")  # fmt: skip
        lines.append(f"| {label} | {r['pos_rms']:.4f} | {r['pos_max']:.3f} | {r['att_deg']:.3f} | "
                     f"{r['sat']:.1f} | {r['rate']:.0f} | {model} |")  # fmt: skip
    return _nodot("\n".join(lines) + "\n")


def noise_step1(root: Path) -> str:
    """Step 1 of ``bench/noise_tradeoff.py``: one knob at a time from the letter's setting."""
    return _noise_sweep(root, "step1", "letter", "letter's")


def noise_step2(root: Path) -> str:
    """Step 2 of ``bench/noise_tradeoff.py``: one-factor sweeps around the centre."""
    return _noise_sweep(root, "step2", "centre", "(centre)")


def noise_grid(root: Path) -> str:
    """Step 3 of ``bench/noise_tradeoff.py``: the grid near the best, one table per Tp."""
    n = _Noise(root)
    grid = n.d["step3"]
    vels = sorted({s["vel"] for s in grid})
    out: list[str] = []
    for tp in sorted({s["Tp"] for s in grid}):
        out += [f"Tp = {tp:g} s:", "", "| Lambda, order | " + " | ".join(
            f"velocity {v:g}" for v in vels) + " |", "|---|" + "---|" * len(vels)]
        rows = sorted({(s["lam"], s["order"]) for s in grid if s["Tp"] == tp})
        for lam, order in rows:
            cells = []
            for v in vels:
                s = next(g for g in grid if (g["Tp"], g["lam"], g["order"], g["vel"])
                         == (tp, lam, order, v))  # fmt: skip
                a, b = n.run("noisy_sensors", s), n.run("realistic_dive", s)
                c = (f"{100 * a['pos_rms']:#.3g} / {a['sat']:.1f} / {a['rate']:.0f}; "
                     f"{100 * b['pos_rms']:#.2g} / {100 * b['pos_max']:#.2g}")
                cells.append(f"**{c}**" if s == n.best else c)
            label = f"{lam:g}, {order}"
            if (n.best["Tp"], n.best["lam"], n.best["order"]) == (tp, lam, order):
                label = f"**{label}**"
            out.append(f"| {label} | " + " | ".join(cells) + " |")
        out.append("")
    return _nodot("\n".join(out).rstrip("\n") + "\n")


def noise_seeds(root: Path) -> str:
    """The recommended setting on the other sensor-noise seeds (one sentence)."""
    n = _Noise(root)
    other = [n.run("noisy_sensors", n.best, s) for s in n.d["seeds"][1:]]
    seeds = ", ".join(str(s) for s in n.d["seeds"][1:])
    return _nodot(
            f"On {len(other)} other sensor-noise seeds (`[sensors] seed` {seeds}): position RMS "
            f"{_span([r['pos_rms'] * 100 for r in other], '{:#.3g}')} cm, max "
            f"{_span([r['pos_max'] * 100 for r in other], '{:#.2g}')} cm, attitude "
            f"{_span([r['att_deg'] for r in other], '{:#.2g}')} deg, saturated "
            f"{_span([r['sat'] for r in other], '{:.1f}')} %, "
            f"{_span([r['rate'] for r in other], '{:.0f}')} N/s.\n")


def noise_current(root: Path) -> str:
    """``current_step`` over the settings of the sweeps and the grid (one sentence)."""
    n = _Noise(root)
    settings = [s for s in n.d["step2"] + n.d["step3"]]
    longest = max(s["Tp"] for s in settings)
    rest = [n.run("current_step", s) for s in settings if s["Tp"] != longest]
    far = [n.run("current_step", s)["pos_rms"] for s in settings if s["Tp"] == longest]
    return _nodot(
            f"On `current_step` every setting of the sweeps and the grid gives "
            f"{_span([100 * r['pos_rms'] for r in rest], '{:#.3g}')} cm RMS (the letter's setting "
            f"{100 * n.run('current_step', n.letter)['pos_rms']:#.3g} cm) and "
            f"{_span([r['sat'] for r in rest], '{:.1f}')} % saturation, except Tp = {longest:g} "
            f"({_span([100 * x for x in far], '{:#.3g}')} cm).\n")


def fuzz_long(root: Path) -> str:
    """``python fuzz/run_long.py --runs N --workers W --work DIR --json
    bench/results/fuzz_long.json``: the last opt-in long run (one sentence)."""
    d = _load_json(root, "fuzz_long.json")
    verdict = "**zero findings**" if d["findings"] == 0 else f"**{d['findings']} findings**"
    return (f"{d['executions']:,} executions in {d['wall_s']:,.0f} s ({d['rate_per_s']:,.0f}/s, "
            f"{d['workers']} worker{'s' if d['workers'] != 1 else ''}) from the "
            f"{d['seeds']} seeds of fuzz/corpus, corpus grown to {d['corpus']:,} inputs, ASan + "
            f"UBSan, {verdict} (commit {d['commit']}).\n")


def set_faults_cost(root: Path) -> str:
    """``python bench/set_faults_cost.py --json bench/results/set_faults_cost.json``: the
    cost of ``msv_ctrl_set_faults`` and ``msv_ctrl_init`` on the target (one sentence)."""
    d = _load_json(root, "set_faults_cost.json")
    sf = d["set_faults"]
    static = _load_json(root, "footprint.json")["builds"]["m4f_float_O2"]["stack_static"]
    return (f"{sf['min']:,.0f} to {sf['max']:,.0f} instructions (median {sf['median']:,.0f}) "
            f"and {sf['stack_max']:,} B of stack painted "
            f"({static['msv_ctrl_set_faults']['bytes']:,} B static by `-fstack-usage`), over "
            f"every set of 0, 1 or 2 failed thrusters of the {d['thrusters']} ({d['sets']} sets; "
            f"DOB-MPC of `{d['scenario']}`, no priorities); `msv_ctrl_init` "
            f"{d['init']['instructions']:,} instructions without priorities "
            f"({d['init_priorities']['instructions']:,} with the priorities of "
            f"`{d['init_priorities']['scenario']}`).\n")


def step_budget(root: Path) -> str:
    """``python bench/step_budget_closed_loop.py --json
    bench/results/step_budget_closed_loop.json``: each sea scenario with a step budget
    against none (host, DOB-MPC)."""
    rows = _load_json(root, "step_budget_closed_loop.json")["rows"]
    lines = ["| scenario | `alloc_step_iter` | samples whose thrust differs | largest difference "
             "(N) | mean wrench error against none |", "|---|---|---|---|---|"]
    for r in rows:
        rel = 100.0 * (r["wrench_error_mean"] / r["wrench_error_mean_unbudgeted"] - 1.0)
        lines.append(f"| {r['scenario']} | {r['alloc_step_iter']} | {r['samples_differ']:,} of "
                     f"{r['steps']:,} | {_num(r['thrust_diff_max'])} | {rel:+.2f} % |")
    return "\n".join(lines) + "\n"


def _profile(root: Path, name: str, top: int) -> str:
    d = _load_json(root, name)
    fns = d["functions"]
    alloc = [f for f in fns if f["allocator"]][:top]
    rest = [f for f in fns if not f["allocator"]][:top]

    def items(fs: list[dict[str, Any]]) -> str:
        return ", ".join(f"`{f['name'].split('.')[0]}` {f['per_step']:,.0f}" for f in fs)

    return (f"{d['per_step']:,.0f} instructions per step on average over {d['steps']} steps, "
            f"of which the allocator {d['allocator']:,.0f} ({items(alloc)}, ...) and the rest "
            f"{d['rest']:,.0f} ({items(rest)}, ...).\n")


def step_profile_free(root: Path) -> str:
    """``python bench/step_profile.py --json bench/results/step_profile_free.json``: the
    first 100 steps of the paper scenario, DOB-MPC (one sentence)."""
    return _profile(root, "step_profile_free.json", 4)


def step_profile_saturated(root: Path) -> str:
    """``python bench/step_profile.py --saturated --json
    bench/results/step_profile_saturated.json``: saturated steps of current_step (one
    sentence)."""
    return _profile(root, "step_profile_saturated.json", 8)


def pil_priorities_stack(root: Path) -> str:
    """``python bench/pil_priorities_stack.py --json bench/results/pil_priorities_stack.json``:
    painted stack and instructions with axis priorities on the target (one sentence)."""
    d = _load_json(root, "pil_priorities_stack.json")
    return (f"step {d['step_stack_max']:,} B, its allocation {d['alloc_stack_max']:,} B, "
            f"`msv_alloc_run` {d['alloc_run_stack_max_200_wrenches']:,} B, "
            f"init {d['init'][0]:,} B; "
            f"instructions of the allocation in those {d['steps']} steps ({d['saturated']} "
            f"saturated), median {d['alloc_instr_p50']:,}, the most of a step "
            f"{d['step_instr_max']:,}, init {d['init'][1]:,}.\n")


#: the rows of docs/peers.md's table, by their name in matched_peers.json
_PEER_LABELS = {
    "dob-mpc-letter": "DOB-MPC, Tp = 2 s (letter)",
    "dob-mpc-matched": "DOB-MPC, Tp = {Tp:g} s (NMPC's bandwidth)",
    "dob-nmpc": "DOB-NMPC (docs/nmpc.md defaults)",
    "i-mpc-letter": "I-MPC, K_I = 50 (letter)",
    "i-mpc-scaled": "I-MPC, K_I = {k_i:,.0f} (k_a M_11)",
    "dob-smc-letter": "DOB-SMC, sign() (letter)",
    "dob-smc-layer": "DOB-SMC, boundary layer {boundary_layer:g}",
}


def matched_peers(root: Path) -> str:
    """``python bench/matched_peers.py --json bench/results/matched_peers.json``: the
    letter's controllers and their matched settings on the paper scenario, RMS per axis
    after the settle time, each row with its own command."""
    d = _load_json(root, "matched_peers.json")
    bw = d["bandwidth"]["rows"]
    nmpc = next(r for r in d["rows"] if r["row"] == "dob-nmpc")["rms"]
    lines = [
        f"Scenario `{d['scenario']}` (no thrust limits), RMS after {d['settle_time_s']:g} s; "
        "e_x .. e_z in mm, e_phi .. e_psi in mrad; \"vs NMPC\": axes on which the row's RMS "
        "is at most DOB-NMPC's; T: the closed-loop time constant of the bandwidth probe "
        "(geometric mean of the six IAE times, s).",
        "",
        "| setting | e_x | e_y | e_z | e_phi | e_theta | e_psi | vs NMPC | T (s) "
        "| thrust rate (N/s) | chattering | command |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in d["rows"]:
        label = _PEER_LABELS[r["row"]].format(**r["changes"])
        wins = sum(a <= b for a, b in zip(r["rms"], nmpc, strict=True))
        vs = "-" if r["row"] == "dob-nmpc" else f"{wins} of 6"
        t = f"{bw[r['row']]['geo_mean']:.3f}" if r["row"] in bw else "-"
        lines.append(
            f"| {label} | " + " | ".join(_num(1e3 * v) for v in r["rms"])
            + f" | {vs} | {t} | {_num(r['thrust_rate'], 4)} | {_num(r['chattering_index'])} "
            f"| `{r['command']}` |"
        )
    g = d["impc_gain"]
    tp = next(r for r in d["rows"] if r["row"] == "dob-mpc-matched")["changes"]["Tp"]
    lines += [
        "",
        f"Matched: T(DOB-MPC at Tp = {tp:g} s) / T(DOB-NMPC) = "
        f"{d['bandwidth']['ratio']:.3f} (within 1 +- {d['bandwidth']['tolerance']:g}). "
        f"I-MPC: k0 k1 = {g['routh_limit']:.3f} 1/s^3 (the Routh limit of k_a), k_a = "
        f"{g['k_a']:.3f} 1/s^3, M_11 = {g['m11']:,.0f} kg, K_I = {g['k_i']:,.0f} N/(m s); "
        f"the letter's 50 is k_a = {g['letter_k_a']:.5f} 1/s^3.",
    ]
    return "\n".join(lines)


def alloc_weights(root: Path) -> str:
    """``python bench/alloc_weights.py --json bench/results/alloc_weights.json``: DOB-MPC's
    position RMS and max and attitude RMS on current_step, the saturated cut and the
    cross-current cut per wrench weighting, attitude lengths and method; the minimax rule's
    ratio (largest position RMS over the best row's) of each "acceleration" row."""
    d = _load_json(root, "alloc_weights.json")
    runs = ("current_step", "saturated cut", "cross-current cut")
    ratios = d["minimax"]["ratios"]
    lines = ["| allocation | " + " | ".join(f"{r} RMS / max / attitude RMS" for r in runs)
             + " | worst ratio |", "|---|" + "---|" * (len(runs) + 1)]
    for r in d["rows"]:
        cells = [f"{1e3 * r[k]['position_rms_m']:.2f} / {1e3 * r[k]['position_max_m']:.1f} mm / "
                 f"{1e3 * r[k]['attitude_rms_rad']:.1f} mrad" for k in runs]
        ratio = ratios.get(r["allocation"])
        name = f"**{r['allocation']}**" if r["allocation"] == d["minimax"]["allocation"] \
            else r["allocation"]
        lines.append(f"| {name} | " + " | ".join(cells) + " | "
                     + ("-" if ratio is None else f"{ratio:.2f}") + " |")
    return "\n".join(lines) + "\n"


#: block name -> renderer (root -> Markdown)
def navigation(root: Path) -> str:
    """``python bench/navigation.py --json bench/results/navigation.json``: DOB-MPC on the
    real-sensor runs through the onboard navigator (docs/navigation.md)."""
    d = _load_json(root, "navigation.json")["runs"]
    names = {
        "real_sensors": "`real_sensors`",
        "dropouts": "`dropouts`",
        "outliers": "`real_sensors`, jumps of 10 m in 1 % of the fixes",
        "no_outliers": "`real_sensors`, no jumps",
        "dvl_loss": "`real_sensors`, DVL lost 200-260 s",
        "dvl_fix_loss": "`real_sensors`, DVL and fixes lost 200-260 s",
    }
    lines = ["| run | position RMS (cm) | max (cm) | saturated | refused steps | degraded "
             "samples (in the loss) | estimate within 2-sigma in the loss (x y z) |",
             "|---|---|---|---|---|---|---|"]  # fmt: skip
    for key, label in names.items():
        f = d[key]
        loss = "-" if key not in ("dvl_loss", "dvl_fix_loss") else (
            " ".join(f"{100 * v:.1f}" for v in f["inside_2sigma_loss"]) + " %")
        deg = f"{f['degraded']:,}" + (f" ({f['degraded_in_loss']:,} of {f['loss_samples']:,})"
                                     if key in ("dvl_loss", "dvl_fix_loss") else "")
        lines.append(f"| {label} | {100 * f['pos_rms']:.2f} | {100 * f['pos_max']:.1f} | "
                     f"{100 * f['saturation']:.1f} % | {f['refused']} | {deg} | "
                     f"{loss} |")  # fmt: skip
    ol = d["outliers"]["open_loop"]
    ratio = d["outliers"]["pos_rms"] / d["no_outliers"]["pos_rms"]
    lines += ["", f"The navigator alone on {ol['draws']} draws of the sensors with the jumps, "
              f"over `real_sensors`' truth: {ol['rejected']} of {ol['jumps']} jumps rejected "
              f"by the gate; the closed loop's RMS with them is {ratio:.3f} times the run's "
              "without."]  # fmt: skip
    return "\n".join(lines) + "\n"


def tuning(root: Path) -> str:
    """``msvctl tune SUITE --json FILE`` for the two shipped suites (tune_usbl_dvl_ahrs.json,
    tune_inertial_grade.json):
    the checked candidates against their predictions (docs/navigation.md)."""
    lines = ["| suite | candidate (in the order checked) | predicted position RMS (cm) | "
             "measured (cm) | predicted thrust rate (N/s) | measured (N/s) | saturated |",
             "|---|---|---|---|---|---|---|"]  # fmt: skip
    for suite in ("usbl_dvl_ahrs", "inertial_grade"):
        d = _load_json(root, f"tune_{suite}.json")
        pred = {c["label"]: c for c in d["candidates"]}
        for ch in d["checks"]:
            p = pred[ch["label"]]
            mark = " **(chosen)**" if ch["label"] == d["choice"]["label"] else ""
            lines.append(f"| `{suite}` | {ch['label']}{mark} | {100 * p['pos']:.2f} | "
                         f"{100 * ch['pos_rms']:.2f} | {p['rate']:.0f} | "
                         f"{ch['thrust_rate']:.0f} | {100 * ch['saturation']:.1f} % |")  # fmt: skip
    return "\n".join(lines) + "\n"


def thruster_lag(root: Path) -> str:
    """``python bench/thruster_lag.py --json bench/results/thruster_lag.json``: DOB-MPC on
    realistic_dive with the plant's thruster lag, the controller told or not, by gain."""
    d = _load_json(root, "thruster_lag.json")
    g0 = d["default_gain"]
    lines = ["| plant lag (s) | controller told | gain G | pos RMS (mm) | pos max (mm) | "
             "sat (%) | thrust rate (N/s) |", "|---|---|---|---|---|---|---|"]  # fmt: skip
    for r in d["rows"]:
        told = ("yes, feedback on" if r["feedback"] else "yes") if r["told"] else "no"
        if not r["told"]:
            gain = "-"
        elif r["gain"] is None:
            gain = f"{g0:g} (default)"
        else:
            gain = f"{r['gain']:g}" + (" (one-sample inverse)" if r["gain"] >= 100 else "")
        tc = "none" if r["tc"] == 0 else f"{r['tc']:g}"
        rms, mx = 1e3 * r["position_error_rms"], 1e3 * r["position_error_max"]
        lines.append(f"| {tc} | {told} | {gain} | {rms:.3g} | {mx:.3g} | "
                     f"{100 * r['saturation_fraction']:.2f} | "
                     f"{r['thrust_rate']:.1f} |")  # fmt: skip
    m = d["must_show"]
    lines.append("")
    sat, rms = m["thruster_lag_saturation_fraction"], m["thruster_lag_position_rms"]
    lines.append(f"`thruster_lag` (1 s, told): saturated {100 * sat:.2f}"
                 f" % of the time (aim under 5 %), position RMS "
                 f"{1e3 * rms:.3g} mm (aim 5 mm); with 0.3 s, told, "
                 f"the thrust rate is {m['lag03_thrust_rate_ratio']:.2f} times the lag-free "
                 "run's (aim 2).")  # fmt: skip
    return "\n".join(lines) + "\n"


RENDERERS: dict[str, Callable[[Path], str]] = {
    "budgets": budgets,
    "pil-cost": pil_cost,
    "pil-cost-sea": pil_cost_sea,
    "pil-adversarial": pil_adversarial,
    "pil-nav-cost": pil_nav_cost,
    "property-ratios": property_ratios,
    "nmpc-bench": nmpc_bench,
    "sil-speed": sil_speed,
    "campaign-speed": campaign_speed,
    "campaign-example_trim": _campaign("example_trim"),
    "campaign-coefficients": _campaign("coefficients"),
    "alloc-cost": alloc_cost,
    "stack-static": stack_static,
    "noise-summary": noise_summary,
    "noise-observer": noise_observer,
    "noise-law": noise_law,
    "noise-model": noise_model,
    "noise-step1": noise_step1,
    "noise-step2": noise_step2,
    "noise-grid": noise_grid,
    "noise-seeds": noise_seeds,
    "noise-current": noise_current,
    "fuzz-long": fuzz_long,
    "set-faults-cost": set_faults_cost,
    "step-budget": step_budget,
    "step-profile-free": step_profile_free,
    "step-profile-saturated": step_profile_saturated,
    "pil-priorities-stack": pil_priorities_stack,
    "matched-peers": matched_peers,
    "thruster-lag": thruster_lag,
    "navigation": navigation,
    "tuning": tuning,
    "alloc-weights": alloc_weights,
    "pil-adversarial-priorities": pil_adversarial_priorities,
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
