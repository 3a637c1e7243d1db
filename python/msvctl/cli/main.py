"""Command-line interface (also ``python -m msvctl``). Subcommands:

- ``paper``: the letter's scenario with the three controllers: Table 1, Figs. 1-3, report;
- ``run SCENARIO``: one scenario with one controller or all, report and saved runs;
- ``sea``: the sea scenarios (current, noise, faults, drop-outs), the sea table;
- ``campaign SCENARIO --runs N``: a Monte-Carlo campaign on local processes or Dask
  (:mod:`msvctl.studies.campaign`, docs/campaign.md); ``--replay INDEX`` reruns one of its runs;
- ``plot RUN.npz ...``: the figures of runs saved by ``run`` or ``paper``;
- ``list``: the bundled vehicles and scenarios and the controller kinds.

Exit codes: 0 success, 2 bad usage or a configuration/file/simulation error (reported on
one line as ``msvctl: error: ...``, no traceback), 130 interrupted (Ctrl-C: one line
``msvctl: interrupted``), 143 terminated (SIGTERM: the same clean-up, one line
``msvctl: terminated``). Output folders (``--out``) are checked before anything is
simulated and written through :class:`msvctl.cli.output.OutputDir`: a run that did not finish
leaves no folder that looks finished (a finished one holds ``msvctl-run.json``); an earlier
run's folder is replaced, a folder with other files refused without ``--force``.
"""

from __future__ import annotations

import argparse
import signal
import sys
import threading
from collections.abc import Callable, Iterable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, NoReturn, TextIO

from msvctl._progress import Progress
from msvctl._version import __version__
from msvctl.cli.output import OutputDir, add_to_run
from msvctl.control.controller import KINDS
from msvctl.errors import MsvError

if TYPE_CHECKING:
    from msvctl.scenario.scenario import Checks
    from msvctl.sim.loop import SimResult

__all__ = ["Progress", "build_parser", "main"]

_PROG = "msvctl"
# the nmpc kinds: msvctl.control.factory.PYTHON_KINDS
_CONTROLLER_CHOICES = (*KINDS, "nmpc", "dob-nmpc", "all")
_LIST_CHOICES = ("vehicles", "scenarios", "controllers")
#: Exit status of an interrupted command (128 + SIGINT, as a shell reports it).
EXIT_INTERRUPTED = 130
#: Exit status of a terminated command (128 + SIGTERM).
EXIT_TERMINATED = 143


class _Terminated(KeyboardInterrupt):
    """SIGTERM, raised where Ctrl-C's KeyboardInterrupt is: the same clean-up on the way out
    (no partial output folder left), then its own exit status."""


def _on_sigterm(signum: int, frame: Any) -> None:
    raise _Terminated()
_FORCE_HELP = (
    "write into an --out folder that holds other files (they are kept; an earlier run's "
    "files are replaced); without it such a folder is refused. The folder of an earlier "
    "msvctl run is always replaced"
)


class _UsageError(MsvError):
    """A command-line value that argparse cannot check (reported as msvctl: error)."""


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors: ``msvctl run: error: ... (see 'msvctl run --help')``."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message} (see '{self.prog} --help')\n")


def _int_at_least(minimum: int) -> Callable[[str], int]:
    """An argparse ``type``: an integer >= ``minimum``, with a one-line error otherwise."""

    def parse(text: str) -> int:
        error = argparse.ArgumentTypeError(f"must be an integer >= {minimum}, got {text!r}")
        try:
            value = int(text)
        except ValueError:
            raise error from None
        if value < minimum:
            raise error
        return value

    return parse


_seed = _int_at_least(0)  # --seed: numpy's seeds
_positive_int = _int_at_least(1)
_nonnegative_int = _int_at_least(0)


def build_parser() -> argparse.ArgumentParser:
    """The ``msvctl`` argument parser (subcommands ``paper``, ``run``, ``sea``, ``list``,
    ``plot``)."""
    p = _Parser(
        prog=_PROG,
        description=(
            "Robust trajectory tracking of the JIAOLONG manned submersible: NDOB + explicit "
            "nonlinear MPC, simulated in the loop against I-MPC and DOB-SMC."
        ),
    )
    p.add_argument("--version", action="version", version=f"%(prog)s {__version__}",
                   help="print the version and exit")
    sub = p.add_subparsers(dest="command", metavar="COMMAND", required=True)

    paper = sub.add_parser(
        "paper",
        help="reproduce the letter's Table 1 and Figs. 1-3",
        description=(
            "Run DOB-MPC, I-MPC and DOB-SMC on the letter's scenario and write table1.csv, "
            "table1.md, summary.csv, the figures, one .npz per run and report.md."
        ),
    )
    paper.add_argument("--scenario", default="paper", metavar="NAME|PATH",
                       help="bundled scenario name (see 'msvctl list scenarios') or TOML file "
                            "(default: %(default)s)")
    paper.add_argument("--out", default="results/paper", type=Path, metavar="DIR",
                       help="output directory, created if needed (default: %(default)s)")
    paper.add_argument("--force", action="store_true", help=_FORCE_HELP)
    paper.add_argument("--quiet", action="store_true",
                       help="no progress line on stderr")

    run = sub.add_parser(
        "run",
        help="simulate one scenario with one or all controllers",
        description=(
            "Simulate SCENARIO and write the run(s) (.npz), summary.csv, figures and "
            "report.md into the output directory. With --controller all, the three "
            "controllers are compared (rms.csv, rms.md)."
        ),
    )
    run.add_argument("scenario", metavar="SCENARIO",
                     help="bundled scenario name (see 'msvctl list scenarios') or TOML file")
    run.add_argument("--controller", default="dob-mpc", choices=_CONTROLLER_CHOICES,
                     help="controller to simulate, or all three (default: %(default)s)")
    run.add_argument("--out", default=None, type=Path, metavar="DIR",
                     help="output directory (default: results/<scenario name>)")
    run.add_argument("--force", action="store_true", help=_FORCE_HELP)
    run.add_argument("--seed", default=None, type=_seed, metavar="N",
                     help="seed for the disturbance and random parameter uncertainty "
                          "(default: the scenario's own seeds)")
    run.add_argument("--quiet", action="store_true", help="no progress line on stderr")
    run.add_argument("--pil", action="store_true",
                     help="processor-in-the-loop: run the controller (float) on an emulated "
                          "Cortex-M4F (QEMU mps2-an386), the plant here; reports the "
                          "target's instructions and stack per step (docs/firmware.md)")

    _add_campaign_parser(sub)  # msvctl campaign (msvctl.studies.campaign)

    from msvctl.studies.seatable import SEA_SCENARIOS

    sea = sub.add_parser(
        "sea",
        help="the sea scenarios (current, noise, faults, drop-outs) for every controller",
        description=(
            "Simulate the sea scenarios with the controllers and write sea.md and sea.csv: "
            "RMS and max position error, attitude RMS, saturation time, thrust rate, "
            "whether the vehicle stayed within 1 m, controller error steps and the DOF and "
            "axes lost to thruster faults. Every value is SimResult.metrics() of the run."
        ),
    )
    sea.add_argument("--out", default="results/sea", type=Path, metavar="DIR",
                     help="output directory, created if needed (default: %(default)s)")
    sea.add_argument("--force", action="store_true", help=_FORCE_HELP)
    sea.add_argument("--scenarios", nargs="+", default=list(SEA_SCENARIOS),
                     metavar="NAME|PATH",
                     help="bundled scenario names or TOML files (default: "
                          + " ".join(SEA_SCENARIOS) + ")")
    sea.add_argument("--controller", default="all", choices=_CONTROLLER_CHOICES,
                     help="controller to simulate, or all three (default: %(default)s)")
    sea.add_argument("--duration", default=None, type=float, metavar="S",
                     help="cut every scenario to S seconds, its mid-run events (current "
                          "step, failures, drop-out windows) moved to the same fraction of "
                          "the run (default: the full scenarios)")
    sea.add_argument("--quiet", action="store_true", help="no progress line on stderr")

    _add_bench_parser(sub)

    tune = sub.add_parser(
        "tune",
        help="navigator and controller settings for a navigation sensor suite",
        description=(
            "From a sensor suite (python/msvctl/sensor_suites/<SUITE>.toml or a suite file): "
            "the navigator's settings, the estimate's noise, every candidate controller "
            "setting through the linear noise model (predicted position RMS, thrust rate "
            "and thrust noise), and closed-loop checks of the best predicted on SCENARIO "
            "until one saturates under 5 %% of the time (docs/navigation.md, 'Tuning from a "
            "sensor suite')."
        ),
    )
    tune.add_argument("suite", metavar="SUITE", help="bundled suite name or suite TOML file")
    tune.add_argument("--scenario", default="real_sensors", metavar="SCENARIO",
                      help="scenario of the checks (default: %(default)s)")
    tune.add_argument("--no-check", action="store_true",
                      help="the prediction only, no closed-loop run")
    tune.add_argument("--json", default=None, type=Path, metavar="FILE",
                      help="also write the result as JSON to FILE")

    lst = sub.add_parser(
        "list",
        help="list bundled vehicles, scenarios and controllers",
        description="List the bundled vehicles, scenarios and the controller kinds, each "
                    "with its description.",
    )
    lst.add_argument("what", nargs="?", choices=_LIST_CHOICES, default=None,
                     help="what to list: %(choices)s (default: all three)")

    plot = sub.add_parser(
        "plot",
        help="draw the figures of a saved run (.npz)",
        description="Load a run saved by 'msvctl run' or 'msvctl paper' (<controller>.npz; "
                    "msvctl.load_run in Python) and draw its figures: the 3-D path, the "
                    "thrust, the tracking error and, for a controller with an observer, "
                    "the disturbance estimate.",
    )
    plot.add_argument("runs", nargs="+", metavar="RUN.npz",
                      help="saved run(s); several runs share the figures")
    plot.add_argument("--out", default=None, type=Path, metavar="DIR",
                      help="output directory (default: <first run's name>_plots beside it)")
    plot.add_argument("--force", action="store_true", help=_FORCE_HELP)
    return p


def _add_bench_parser(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """``msvctl bench``: explicit against online MPC (msvctl.studies.bench)."""
    bench = sub.add_parser(
        "bench",
        help="explicit DOB-MPC and MPC against online NMPC: step time, RMS, ratio",
        description=(
            "Run explicit DOB-MPC (C step), explicit MPC without the observer, the online "
            "NMPC and DOB-NMPC (CasADi + IPOPT, extra [nmpc]) on SCENARIO and on a "
            "saturating cut of current_step; print step time (median, p99, max), RMS per "
            "axis and the online/explicit time ratio as markdown (docs/nmpc.md)."
        ),
    )
    bench.add_argument("scenario", nargs="?", default="paper", metavar="SCENARIO",
                       help="bundled scenario name or TOML file (default: %(default)s)")
    bench.add_argument("--duration", default=None, type=float, metavar="S",
                       help="cut the scenario to S seconds (default: the whole scenario)")
    bench.add_argument("--sat-duration", default=30.0, type=float, metavar="S",
                       help="length of the saturated-step run, s; 0 = none (default: "
                            "%(default)s)")
    bench.add_argument("--controllers", nargs="+", default=None, metavar="KIND",
                       help="subset of: dob-mpc mpc nmpc dob-nmpc (default: all four)")
    bench.add_argument("--no-codegen", action="store_true",
                       help="NMPC in CasADi's virtual machine instead of generated C")
    bench.add_argument("--json", default=None, type=Path, metavar="FILE",
                       help="also write the figures as JSON to FILE and the markdown beside "
                            "it (FILE with .md; '-': JSON on stdout only)")
    bench.add_argument("--quiet", action="store_true", help="no progress line on stderr")


def _cmd_tune(args: argparse.Namespace, out: TextIO) -> int:
    import json

    from msvctl.studies.tuning import tune

    res = tune(args.suite, args.scenario, check=not args.no_check)
    out.write(res.markdown())
    if args.json is not None:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(res.as_dict(), indent=1, default=float) + "\n",
                             encoding="utf-8")  # fmt: skip
        out.write(f"\nJSON: {args.json}\n")
    return 0


def _cmd_bench(args: argparse.Namespace, out: TextIO, err: TextIO) -> int:
    from msvctl.scenario.scenario import load_scenario
    from msvctl.studies.bench import BENCH_KINDS, bench_json, bench_markdown, run_bench

    sc = load_scenario(args.scenario)  # first, so that a bad file fails fast
    kinds = tuple(args.controllers) if args.controllers else BENCH_KINDS
    bad = [k for k in kinds if k not in BENCH_KINDS]
    if bad:
        raise _UsageError(f"--controllers: {', '.join(bad)} not in {' '.join(BENCH_KINDS)}")
    if args.duration is not None and not 0.0 < args.duration <= sc.duration:
        raise _UsageError(f"--duration: must be in (0, {sc.duration:g}] s, got {args.duration}")
    if args.sat_duration < 0.0:
        raise _UsageError(f"--sat-duration: must be >= 0, got {args.sat_duration}")
    progress = Progress(err, enabled=not args.quiet)
    try:
        res = run_bench(
            sc, duration=args.duration, sat_duration=args.sat_duration or None, kinds=kinds,
            nmpc={"codegen": False} if args.no_codegen else None,
            progress=progress,
        )
    finally:
        progress.close()
    if args.json is not None and str(args.json) == "-":
        out.write(bench_json(res) + "\n")
        return 0
    out.write(bench_markdown(res))
    if args.json is not None:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(bench_json(res) + "\n", encoding="utf-8")
        # the markdown beside it: what docs/nmpc.md and README show (tools/docs_tables.py)
        md = args.json.with_suffix(".md")
        md.write_text(bench_markdown(res), encoding="utf-8")
        out.write(f"\nJSON: {args.json}; markdown: {md}\n")
    return 0


#: One line per controller kind for ``msvctl list``.
_CONTROLLER_TEXT = {
    "dob-mpc": "NDOB + explicit nonlinear MPC (the letter's controller)",
    "i-mpc": "explicit nonlinear MPC with integral action (the letter's first baseline)",
    "dob-smc": "NDOB + sliding mode (the letter's second baseline)",
    "nmpc": "online NMPC, CasADi + IPOPT (extra [nmpc]; the peer the letter claims to beat)",
    "dob-nmpc": "online NMPC given the NDOB's W_hat over the horizon (extra [nmpc])",
}


def _descriptions(what: str) -> list[tuple[str, str]]:
    """(name, description) of every bundled item of a ``msvctl list`` group."""
    from msvctl._config import read_toml
    from msvctl.model.vehicle import list_vehicles
    from msvctl.scenario.scenario import list_scenarios

    if what == "controllers":
        return [(k, _CONTROLLER_TEXT.get(k, "")) for k in _CONTROLLER_CHOICES if k != "all"]
    names = list_vehicles() if what == "vehicles" else list_scenarios()
    folder = "vehicles" if what == "vehicles" else "scenarios"
    out = []
    for name in names:
        data, _, _ = read_toml(name, folder, what[:-1])  # the text only, not validated
        text = data.get("description", "")
        out.append((name, text if isinstance(text, str) else ""))
    return out


def _cmd_list(what: str | None, out: TextIO) -> int:
    selected = _LIST_CHOICES if what is None else (what,)
    for group in selected:
        items = _descriptions(group)
        width = max(len(n) for n, _ in items)
        indent = "  " if what is None else ""
        if what is None:
            out.write(f"{group}:\n")
        for name, text in items:
            out.write(f"{indent}{name:<{width}}  {text}".rstrip() + "\n")
    return 0


def _warn_lost(results: Iterable[SimResult], checks_of: Callable[[SimResult], Checks],
               err: TextIO) -> None:
    """``msvctl: warning: ...`` for every run that lost the vehicle (scenario [checks])."""
    from msvctl.sim.checks import lost_vehicle

    for r in results:
        why = lost_vehicle(r, checks_of(r))
        if why:
            err.write(f"{_PROG}: warning: {why}\n")


def _manifest(command: str, sc_names: Sequence[str]) -> dict[str, object]:
    return {"msvctl": __version__, "command": command, "scenarios": list(sc_names)}


def _cmd_paper(args: argparse.Namespace, out: TextIO, err: TextIO) -> int:
    from msvctl.scenario.scenario import load_scenario

    sc = load_scenario(args.scenario)  # first, so that a bad file fails fast
    from msvctl.studies.paper import run_paper

    with OutputDir(args.out, force=args.force) as folder:  # checked before simulating
        progress = Progress(err, enabled=not args.quiet)
        try:
            res = run_paper(folder.path, sc, progress=progress)
        finally:
            progress.close()
        files = {k: folder.final(p) for k, p in res["files"].items()}
        folder.commit(_manifest("paper", [sc.name]))
    _warn_lost(res["results"].values(), lambda _: sc.checks, err)
    out.write(res["table_md"])
    out.write(f"\nReport: {files['report_md']}\n")
    out.write(f"Files in {Path(args.out)}: "
              + ", ".join(sorted(p.name for p in files.values())) + "\n")
    return 0


def _cmd_run(args: argparse.Namespace, out: TextIO, err: TextIO) -> int:
    from msvctl.scenario.scenario import load_scenario

    sc = load_scenario(args.scenario)  # first, so that a bad file fails fast
    from msvctl.studies import paper as harness
    from msvctl.studies import report

    outdir = args.out if args.out is not None else Path("results") / sc.name
    kinds = tuple(KINDS) if args.controller == "all" else (args.controller,)
    with OutputDir(outdir, force=args.force) as folder:  # checked before simulating
        progress = Progress(err, enabled=not args.quiet)
        try:
            if args.pil:
                from msvctl.target import pil
                results = pil.run_controllers_pil(sc, kinds, progress, seed=args.seed)
            else:
                results = harness.run_controllers(sc, kinds, progress, seed=args.seed)
        finally:
            progress.close()
        if len(results) == 1:
            files = report.write_run(folder.path, next(iter(results.values())), sc)
        else:
            files = report.write_comparison(folder.path, results, sc)
        targets = [pil.report_target(r, folder.path) for r in results.values()] if args.pil \
            else []
        folder.commit(_manifest("run", [sc.name]))
    _warn_lost(results.values(), lambda _: sc.checks, err)
    for i, (kind, r) in enumerate(results.items()):
        rms = ", ".join(f"{x:.4g}" for x in r.rms())
        out.write(f"{kind}: RMS error [x y z (m), phi theta psi (rad)] = [{rms}]\n")
        out.write(f"{kind}: {_metrics_line(r)}\n")
        if targets:
            out.write(folder.final_text(targets[i]) + "\n")
    out.write(f"Report: {folder.final(files['report_md'])}\n")
    return 0


def _cmd_plot(args: argparse.Namespace, out: TextIO) -> int:
    from msvctl.sim.loop import load_run
    from msvctl.studies import plots

    runs = [load_run(p) for p in args.runs]  # first: a bad file fails before any output
    results = {}
    for path, r in zip(args.runs, runs, strict=True):
        key = r.controller if r.controller not in results else f"{r.controller} ({path})"
        results[key] = r
    first = Path(args.runs[0])
    outdir = args.out if args.out is not None else first.with_name(f"{first.stem}_plots")
    with OutputDir(outdir, force=args.force) as folder:
        files = [
            plots.fig_trajectory_3d(results, folder.path / "fig2_trajectory3d.png"),
            plots.fig_thrust(results, folder.path / "fig3_thrust.png"),
            plots.fig_errors(results, folder.path / "fig_errors.png"),
        ]
        observer = next((r for r in runs if r.controller != "i-mpc"), None)
        if observer is not None:
            files.insert(0, plots.fig_disturbance(observer, folder.path / "fig1_disturbance.png"))
        folder.commit(_manifest("plot", sorted({r.scenario for r in runs})))
    out.writelines(f"{folder.final(p)}\n" for p in files)
    return 0


def _metrics_line(res: SimResult) -> str:
    """The sea metrics of one run on one line (the columns of ``msvctl sea``)."""
    from msvctl.studies.seatable import sea_row

    r = sea_row(res)
    lost = "none" if r["lost_dof"] == 0 else f"{r['lost_dof']} ({r['lost_axes']})"
    errors = str(r["error_steps"]) + (f" ({r['error_kinds']})" if r["error_kinds"] else "")
    return (
        f"position RMS {r['position_rms_m']:.4g} m, max {r['position_max_m']:.4g} m, "
        f"within 1 m: {'yes' if r['within_1m'] else 'no'}; attitude RMS "
        f"{r['attitude_rms_deg']:.4g} deg; saturated {r['saturation_percent']:.1f} % of the "
        f"time; thrust rate {r['thrust_rate_N_per_s']:.4g} N/s; error steps {errors}; "
        f"lost DOF {lost}"
    )


def _cmd_sea(args: argparse.Namespace, out: TextIO, err: TextIO) -> int:
    from msvctl.scenario.scenario import load_scenario
    from msvctl.studies.seatable import run_sea, sea_markdown, shorten, write_sea

    scenarios = [load_scenario(s) for s in args.scenarios]  # first: a bad file fails fast
    if args.duration is not None:
        try:
            scenarios = [shorten(s, args.duration) for s in scenarios]
        except ValueError as exc:
            if isinstance(exc, MsvError):
                raise
            raise _UsageError(f"--duration: {str(exc).removeprefix('duration: ')}") from None
    kinds = tuple(KINDS) if args.controller == "all" else (args.controller,)
    with OutputDir(args.out, force=args.force) as folder:  # checked before simulating
        progress = Progress(err, enabled=not args.quiet)
        try:
            results = run_sea(scenarios, kinds, progress=progress)
        finally:
            progress.close()
        files = {k: folder.final(p) for k, p in write_sea(folder.path, results).items()}
        folder.commit(_manifest("sea", [s.name for s in scenarios]))
    checks = {s.name: s.checks for s in scenarios}
    _warn_lost(results.values(), lambda r: checks[r.scenario], err)
    out.write(sea_markdown(results))
    out.write(f"\nFiles: {files['sea_md']}, {files['sea_csv']}\n")
    return 0


def _add_campaign_parser(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    camp = sub.add_parser(
        "campaign",
        help="Monte-Carlo campaign: many runs over drawn uncertainty, on all cores or Dask",
        description=(
            "Run SCENARIO N times, each run with its own seed drawn from the campaign seed "
            "(parameter uncertainty, disturbance, initial offset, sensor noise and fault "
            "times, per the scenario's [campaign] table), and write runs.csv (one row per "
            "run, byte-identical for any --workers or Dask), summary.md (percentiles), "
            "hist.png, box.png, the worst run of each controller (worst_<kind>.npz) and "
            "replay.json. docs/campaign.md explains every column."
        ),
    )
    camp.add_argument("scenario", metavar="SCENARIO",
                      help="bundled scenario name (see 'msvctl list scenarios') or TOML file")
    camp.add_argument("--runs", type=_positive_int, default=None, metavar="N",
                      help="number of runs (required unless --replay)")
    camp.add_argument("--workers", type=_positive_int, default=None, metavar="K",
                      help="local worker processes (default: the number of CPUs; 1 = in "
                           "this process)")
    where = camp.add_mutually_exclusive_group()
    where.add_argument("--dask-local", type=_positive_int, default=None, metavar="K",
                       help="run on a Dask LocalCluster with K worker processes (needs "
                            "the extra msvctl[dask])")
    where.add_argument("--scheduler", default=None, metavar="ADDRESS",
                       help="run on the Dask cluster of this scheduler, e.g. "
                            "tcp://host:8786 (needs msvctl[dask])")
    camp.add_argument("--seed", type=_nonnegative_int, default=0, metavar="S",
                      help="campaign seed: it and --runs fix the whole table (default: "
                           "%(default)s)")
    camp.add_argument("--controllers", nargs="+", default=["dob-mpc"],
                      choices=_CONTROLLER_CHOICES, metavar="KIND",
                      help="controllers simulated in every run, on the same draws: "
                           + ", ".join(_CONTROLLER_CHOICES) + " (default: dob-mpc)")
    camp.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                      dest="overrides",
                      help="override a key of the scenario's [campaign] table, VALUE in "
                           "TOML (e.g. --set percent=5, --set uncertainty=coefficients, "
                           "--set trim=true, --set position_offset=0); repeatable")
    camp.add_argument("--out", default=None, type=Path, metavar="DIR",
                      help="output directory (default: results/campaign-<scenario name>)")
    camp.add_argument("--replay", type=_nonnegative_int, default=None, metavar="INDEX",
                      help="simulate run INDEX of the campaign with --seed alone, save it "
                           "as DIR/replay_<INDEX>_<kind>.npz and print its row")
    camp.add_argument("--force", action="store_true", help=_FORCE_HELP)
    camp.add_argument("--quiet", action="store_true", help="no progress line on stderr")


def _campaign_overrides(items: Sequence[str]) -> dict[str, object]:
    import tomllib

    out: dict[str, object] = {}
    for item in items:
        key, sep, value = item.partition("=")
        key = key.strip()
        if not sep or not key:
            raise _UsageError(f"--set: expected KEY=VALUE, got {item!r}")
        try:
            out[key] = tomllib.loads(f"v = {value}")["v"]
        except tomllib.TOMLDecodeError:
            out[key] = value.strip()  # a bare word: a string (uncertainty=scenario)
    return out


def _cmd_campaign(args: argparse.Namespace, out: TextIO, err: TextIO) -> int:
    import numpy as np

    from msvctl.errors import ConfigError
    from msvctl.scenario.scenario import load_scenario, parse_campaign
    from msvctl.studies import campaign as cmp

    sc = load_scenario(args.scenario)  # first, so that a bad file fails fast
    overrides = _campaign_overrides(args.overrides)
    try:
        settings = parse_campaign(overrides, base=sc.campaign)
    except ConfigError as exc:
        key = exc.field.removeprefix("campaign.")
        raise _UsageError(f"--set {key}: {exc.message}") from None
    cmp.check_settings(sc, settings)  # a refused draw fails before anything is written
    kinds = list(KINDS) if "all" in args.controllers else list(dict.fromkeys(args.controllers))
    outdir = args.out if args.out is not None else Path("results") / f"campaign-{sc.name}"
    if args.replay is not None:  # files added beside the campaign's, each atomically
        if outdir.exists() and not outdir.is_dir():
            raise _UsageError(f"--out {outdir}: is a file, not a folder")
        for kind in kinds:
            row = cmp.run_row(sc, args.replay, seed=args.seed, controllers=[kind],
                              settings=settings)  # fmt: skip
            if row["status"] == "ok":
                res = cmp.replay(sc, args.replay, seed=args.seed, controller=kind,
                                 settings=settings)  # fmt: skip
                path = add_to_run(outdir, f"replay_{args.replay}_{kind}.npz", res.save)
                out.write(f"{kind}: saved {path}\n")
            out.write(f"{kind}: status {row[f'{kind}_status']}"
                      + (f" ({row[f'{kind}_message']})" if row[f"{kind}_message"] else "")
                      + f"; run seed {row['seed']}; " + ", ".join(
                          f"{m} {cmp.format_value(row[f'{kind}_{m}'])}" for m in cmp.METRICS
                          if row[f"{kind}_{m}"] is not None) + "\n")  # fmt: skip
        return 0
    if args.runs is None:
        raise _UsageError("--runs: required (or --replay INDEX)")
    if args.scheduler is not None and not args.scheduler.strip():
        raise _UsageError("--scheduler: empty address")
    with OutputDir(outdir, force=args.force) as folder:  # checked before simulating
        progress = cmp.EtaProgress(f"campaign {sc.name}", err, enabled=not args.quiet)
        try:
            res = cmp.campaign(
                sc, args.runs, seed=args.seed, controllers=kinds, workers=args.workers,
                dask_local=args.dask_local, scheduler=args.scheduler, settings=settings,
                progress=progress.update,
            )  # fmt: skip
        except ValueError as exc:  # an argument the API refuses (its message names it)
            if isinstance(exc, MsvError):
                raise
            raise _UsageError(f"--{str(exc).replace('_', '-')}") from None
        finally:
            progress.close()
        cmp.write_campaign(res, folder.path)  # runs.csv ... appear in DIR at the commit
        folder.commit({**_manifest("campaign", [sc.name]), "runs": args.runs,
                       "seed": args.seed, "controllers": kinds})  # fmt: skip
    for kind in kinds:  # the lost runs first
        n_lost = res.status_counts(kind)["lost"]
        if n_lost:
            out.write(f"LOST: {kind} lost the vehicle in {n_lost} of {args.runs} runs "
                      f"(scenario [checks]; summary.md lists them)\n")  # fmt: skip
    for kind in kinds:
        counts = res.status_counts(kind)
        v = res.values(kind, "position_rms")
        line = ", ".join(f"{n} {s}" for s, n in counts.items() if n)
        if v.size:
            p50, p95 = (float(x) for x in np.percentile(v, (50.0, 95.0)))
            line += (f"; position RMS of the ok runs p50 {p50:.4g} m, p95 {p95:.4g} m, "
                     f"max {v.max():.4g} m")  # fmt: skip
        out.write(f"{kind}: {line}\n")
    stats = res.ordering()
    if stats["ordering"]:
        order = " < ".join(stats["ordering"]["all"]["order"])
        level = f"{100.0 * stats['confidence']:g} % Wilson"
        out.write(f"letter's ordering ({order}) holds in: " + ", ".join(
            f"{a} {100.0 * h['share']:.0f} % [{100.0 * h['low']:.0f}, {100.0 * h['high']:.0f}]"
            for a, h in stats["ordering"].items()) + f" of the draws ({level})\n")  # fmt: skip
    out.write(f"{args.runs} runs in {res.wall_time:.1f} s on {res.backend}\n")
    out.write(f"Files in {outdir}: " + ", ".join(sorted(p.name for p in res.files.values()))
              + "\n")  # fmt: skip
    return 0


def _error_text(exc: BaseException) -> str:
    if isinstance(exc, OSError) and exc.strerror:
        name = exc.filename if exc.filename is not None else ""
        return f"{exc.strerror}: {name}" if name else exc.strerror
    return str(exc)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``msvctl`` command line; returns the exit code (0 ok, 2 error, 130
    interrupted, 143 terminated: SIGTERM, cleaned up as for Ctrl-C).

    Args:
        argv: arguments without the program name (default: ``sys.argv[1:]``).
    """
    parser = build_parser()
    try:
        args = parser.parse_args(None if argv is None else list(argv))
    except SystemExit as exc:  # --help, --version (0) or a usage error (2)
        return int(exc.code) if isinstance(exc.code, int) else 2
    out, err = sys.stdout, sys.stderr
    previous = None
    if threading.current_thread() is threading.main_thread():
        previous = signal.signal(signal.SIGTERM, _on_sigterm)
    try:
        if args.command == "list":
            return _cmd_list(args.what, out)
        if args.command == "paper":
            return _cmd_paper(args, out, err)
        if args.command == "sea":
            return _cmd_sea(args, out, err)
        if args.command == "campaign":
            return _cmd_campaign(args, out, err)
        if args.command == "plot":
            return _cmd_plot(args, out)
        if args.command == "bench":
            return _cmd_bench(args, out, err)
        if args.command == "tune":
            return _cmd_tune(args, out)
        return _cmd_run(args, out, err)
    except (MsvError, OSError) as exc:
        err.write(f"{_PROG}: error: {_error_text(exc)}\n")
        return 2
    except MemoryError:
        err.write(f"{_PROG}: error: out of memory (a shorter run, or [log] every = k)\n")
        return 2
    except _Terminated:  # SIGTERM: cleaned up as for Ctrl-C
        err.write(f"{_PROG}: terminated\n")
        return EXIT_TERMINATED
    except KeyboardInterrupt:  # Ctrl-C: the output folders were removed on the way out
        err.write(f"{_PROG}: interrupted\n")
        return EXIT_INTERRUPTED
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
