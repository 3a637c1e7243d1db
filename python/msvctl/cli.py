"""Command-line interface: ``msvctl paper | run | sea | list`` (also ``python -m msvctl``).

Exit codes: 0 success, 2 bad usage or a configuration/file/simulation error (reported on
one line as ``msvctl: error: ...``, no traceback).
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, TextIO

from msvctl import __version__
from msvctl.controller import KINDS
from msvctl.errors import MsvError

if TYPE_CHECKING:
    from msvctl.sim import SimResult

__all__ = ["Progress", "build_parser", "main"]

_PROG = "msvctl"
_CONTROLLER_CHOICES = (*KINDS, "nmpc", "dob-nmpc", "all")  # nmpc kinds: msvctl.sim.PYTHON_KINDS
_LIST_CHOICES = ("vehicles", "scenarios", "controllers")


class _UsageError(MsvError):
    """A command-line value that argparse cannot check (reported as msvctl: error)."""


class Progress:
    """One-line progress on a text stream: ``\\r[dob-mpc]  45%``, redrawn in place.

    Redraws only when the whole percentage changes; :meth:`close` ends the line. A
    disabled instance does nothing.
    """

    def __init__(self, stream: TextIO | None = None, enabled: bool = True) -> None:
        self.stream = sys.stderr if stream is None else stream
        self.enabled = enabled
        self._last: tuple[str, int] | None = None
        self._open = False

    def __call__(self, label: str, fraction: float) -> None:
        """Show ``fraction`` (0..1) done for ``label``."""
        if not self.enabled:
            return
        pct = round(100.0 * min(max(fraction, 0.0), 1.0))
        if self._last == (label, pct):
            return
        if not self._interactive():
            # a log file gets one line per task (start and end), not hundreds of redraws
            if pct not in (0, 100) and self._last is not None and self._last[0] == label:
                return
            self.stream.write(f"[{label}] {pct:3d}%\n")
            self.stream.flush()
            self._last = (label, pct)
            return
        self._last = (label, pct)
        self.stream.write(f"\r[{label}] {pct:3d}%")
        self.stream.flush()
        self._open = True

    def _interactive(self) -> bool:
        isatty = getattr(self.stream, "isatty", None)
        return bool(isatty and isatty())

    def close(self) -> None:
        """Finish the progress line (newline) if one was drawn."""
        if self.enabled and self._open:
            self.stream.write("\n")
            self.stream.flush()
        self._open = False
        self._last = None


def build_parser() -> argparse.ArgumentParser:
    """The ``msvctl`` argument parser (subcommands ``paper``, ``run``, ``sea``, ``list``)."""
    p = argparse.ArgumentParser(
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
    run.add_argument("--seed", default=None, type=int, metavar="N",
                     help="seed for the disturbance and random parameter uncertainty "
                          "(default: the scenario's own seeds)")
    run.add_argument("--quiet", action="store_true", help="no progress line on stderr")
    run.add_argument("--pil", action="store_true",
                     help="processor-in-the-loop: run the controller (float) on an emulated "
                          "Cortex-M4F (QEMU mps2-an386), the plant here; reports the "
                          "target's instructions and stack per step (docs/firmware.md)")

    from msvctl.seatable import SEA_SCENARIOS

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

    lst = sub.add_parser(
        "list",
        help="list bundled vehicles, scenarios and controllers",
        description="List the bundled vehicles, scenarios and the controller kinds.",
    )
    lst.add_argument("what", nargs="?", choices=_LIST_CHOICES, default=None,
                     help="what to list: %(choices)s (default: all three)")
    return p


def _add_bench_parser(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """``msvctl bench``: explicit against online MPC (msvctl.bench)."""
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
                       help="also write the figures as JSON to FILE ('-': stdout only)")
    bench.add_argument("--quiet", action="store_true", help="no progress line on stderr")


def _cmd_bench(args: argparse.Namespace, out: TextIO, err: TextIO) -> int:
    from msvctl.bench import BENCH_KINDS, bench_json, bench_markdown, run_bench
    from msvctl.scenario import load_scenario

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
        out.write(f"\nJSON: {args.json}\n")
    return 0


def _cmd_list(what: str | None, out: TextIO) -> int:
    from msvctl.scenario import list_scenarios
    from msvctl.vehicle import list_vehicles

    groups = {
        "vehicles": list_vehicles(),
        "scenarios": list_scenarios(),
        "controllers": list(KINDS),
    }
    selected = _LIST_CHOICES if what is None else (what,)
    for name in selected:
        if what is None:
            out.write(f"{name}:\n")
            out.writelines(f"  {item}\n" for item in groups[name])
        else:
            out.writelines(f"{item}\n" for item in groups[name])
    return 0


def _cmd_paper(args: argparse.Namespace, out: TextIO, err: TextIO) -> int:
    from msvctl.scenario import load_scenario

    sc = load_scenario(args.scenario)  # first, so that a bad file fails fast
    from msvctl.report import run_paper
    progress = Progress(err, enabled=not args.quiet)
    try:
        res = run_paper(args.out, sc, progress=progress)
    finally:
        progress.close()
    out.write(res["table_md"])
    files = res["files"]
    out.write(f"\nReport: {files['report_md']}\n")
    out.write(f"Files in {Path(args.out)}: "
              + ", ".join(sorted(p.name for p in files.values())) + "\n")
    return 0


def _cmd_run(args: argparse.Namespace, out: TextIO, err: TextIO) -> int:
    from msvctl.scenario import load_scenario

    sc = load_scenario(args.scenario)  # first, so that a bad file fails fast
    from msvctl import report
    outdir = args.out if args.out is not None else Path("results") / sc.name
    kinds = tuple(KINDS) if args.controller == "all" else (args.controller,)
    progress = Progress(err, enabled=not args.quiet)
    try:
        if args.pil:
            from msvctl import pil
            results = pil.run_controllers_pil(sc, kinds, progress, seed=args.seed)
        else:
            results = report.run_controllers(sc, kinds, progress, seed=args.seed)
    finally:
        progress.close()
    if len(results) == 1:
        files = report.write_run(outdir, next(iter(results.values())), sc)
    else:
        files = report.write_comparison(outdir, results, sc)
    for kind, r in results.items():
        rms = ", ".join(f"{x:.4g}" for x in r.rms())
        out.write(f"{kind}: RMS error [x y z (m), phi theta psi (rad)] = [{rms}]\n")
        out.write(f"{kind}: {_metrics_line(r)}\n")
        if args.pil:
            out.write(pil.report_target(r, outdir) + "\n")
    out.write(f"Report: {files['report_md']}\n")
    return 0


def _metrics_line(res: SimResult) -> str:
    """The sea metrics of one run on one line (the columns of ``msvctl sea``)."""
    from msvctl.seatable import sea_row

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
    from msvctl.scenario import load_scenario
    from msvctl.seatable import run_sea, sea_markdown, shorten, write_sea

    scenarios = [load_scenario(s) for s in args.scenarios]  # first: a bad file fails fast
    if args.duration is not None:
        try:
            scenarios = [shorten(s, args.duration) for s in scenarios]
        except ValueError as exc:
            if isinstance(exc, MsvError):
                raise
            raise _UsageError(f"--duration: {str(exc).removeprefix('duration: ')}") from None
    kinds = tuple(KINDS) if args.controller == "all" else (args.controller,)
    progress = Progress(err, enabled=not args.quiet)
    try:
        results = run_sea(scenarios, kinds, progress=progress)
    finally:
        progress.close()
    files = write_sea(args.out, results)
    out.write(sea_markdown(results))
    out.write(f"\nFiles: {files['sea_md']}, {files['sea_csv']}\n")
    return 0


def _error_text(exc: BaseException) -> str:
    if isinstance(exc, OSError) and exc.strerror:
        name = exc.filename if exc.filename is not None else ""
        return f"{exc.strerror}: {name}" if name else exc.strerror
    return str(exc)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``msvctl`` command line; returns the exit code (0 ok, 2 error).

    Args:
        argv: arguments without the program name (default: ``sys.argv[1:]``).
    """
    parser = build_parser()
    try:
        args = parser.parse_args(None if argv is None else list(argv))
    except SystemExit as exc:  # --help, --version (0) or a usage error (2)
        return int(exc.code) if isinstance(exc.code, int) else 2
    out, err = sys.stdout, sys.stderr
    try:
        if args.command == "list":
            return _cmd_list(args.what, out)
        if args.command == "paper":
            return _cmd_paper(args, out, err)
        if args.command == "sea":
            return _cmd_sea(args, out, err)
        if args.command == "bench":
            return _cmd_bench(args, out, err)
        return _cmd_run(args, out, err)
    except (MsvError, OSError) as exc:
        err.write(f"{_PROG}: error: {_error_text(exc)}\n")
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
