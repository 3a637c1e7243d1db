"""Running simulations for reports and the command line (report.py only renders them).

- :func:`run_controllers`: one :func:`msvctl.simulate` per controller kind;
- :func:`run_paper`: the three controllers on the letter's scenario, rendered by
  :func:`msvctl.studies.report.write_paper`;
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from msvctl.control.controller import KINDS
from msvctl.scenario.scenario import Scenario, load_scenario
from msvctl.sim.loop import SimResult, simulate

__all__ = ["ProgressFn", "run_controllers", "run_paper"]

#: Progress callback: ``(controller kind, fraction done 0..1)``.
ProgressFn = Callable[[str, float], None]


def _as_scenario(scenario: Scenario | str | os.PathLike[str]) -> Scenario:
    return scenario if isinstance(scenario, Scenario) else load_scenario(scenario)


def run_controllers(
    scenario: Scenario | str | os.PathLike[str],
    controllers: Sequence[str] = tuple(KINDS),
    progress: ProgressFn | None = None,
    seed: int | None = None,
) -> dict[str, SimResult]:
    """Simulate ``scenario`` once per controller kind; ``progress(kind, fraction)``."""
    sc = _as_scenario(scenario)
    results: dict[str, SimResult] = {}
    for kind in controllers:
        cb = None if progress is None else _bind(progress, kind)
        results[kind] = simulate(sc, kind, seed=seed, progress=cb)
    return results


def _bind(progress: ProgressFn, kind: str) -> Callable[[float], None]:
    def cb(fraction: float) -> None:
        progress(kind, fraction)

    return cb


def run_paper(
    outdir: str | Path,
    scenario: Scenario | str | os.PathLike[str] = "paper",
    progress: ProgressFn | None = None,
) -> dict[str, Any]:
    """Run DOB-MPC, I-MPC and DOB-SMC on ``scenario`` and write the letter's reproduction.

    Returns a dict with ``scenario`` (the :class:`Scenario`), ``results`` (kind ->
    :class:`SimResult`), ``files`` (from :func:`msvctl.studies.report.write_paper`) and
    ``table_md`` (the Markdown of Table 1).
    """
    from msvctl.studies.report import write_paper

    sc = _as_scenario(scenario)
    results = run_controllers(sc, tuple(KINDS), progress)
    files = write_paper(outdir, results, sc)
    return {
        "scenario": sc,
        "results": results,
        "files": files,
        "table_md": files["table1_md"].read_text(encoding="utf-8"),
    }
