"""Running simulations for reports and the command line (report.py only renders them).

- :func:`run_controllers`: one :func:`msvctl.simulate` per controller kind;
- :func:`run_paper`: the three controllers on the letter's scenario, rendered by
  :func:`msvctl.report.write_paper`;
- :func:`lost_vehicle`: whether a run lost the vehicle, by the scenario's ``[checks]``.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from msvctl.controller import KINDS
from msvctl.scenario import Checks, Scenario, load_scenario
from msvctl.sim import SimResult, simulate

__all__ = ["ProgressFn", "lost_vehicle", "run_controllers", "run_paper"]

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
    :class:`SimResult`), ``files`` (from :func:`msvctl.report.write_paper`) and
    ``table_md`` (the Markdown of Table 1).
    """
    from msvctl.report import write_paper

    sc = _as_scenario(scenario)
    results = run_controllers(sc, tuple(KINDS), progress)
    files = write_paper(outdir, results, sc)
    return {
        "scenario": sc,
        "results": results,
        "files": files,
        "table_md": files["table1_md"].read_text(encoding="utf-8"),
    }


def lost_vehicle(res: SimResult, checks: Checks) -> str | None:
    """Why ``res`` lost the vehicle by ``checks`` (``[checks]`` of its scenario), else None.

    Over the samples after ``res.settle_time``: the position error RMS (norm of x y z)
    above ``checks.position_rms``, or a thruster at its limit in more than
    ``checks.saturation_fraction`` of the samples (the commanded wrench mostly not
    delivered). The text names both figures and the keys that set the thresholds.
    """
    m = res.metrics()
    why = []
    pos = float(m["position_error_rms"])
    if pos > checks.position_rms:
        why.append(
            f"position error RMS {pos:.3g} m > {checks.position_rms:g} m (checks.position_rms)"
        )
    sat = float(m.get("saturation_fraction", 0.0))
    if sat > checks.saturation_fraction:
        why.append(
            f"a thruster at its limit in {100.0 * sat:.0f} % of the samples > "
            f"{100.0 * checks.saturation_fraction:g} % (checks.saturation_fraction)"
        )
    if not why:
        return None
    return f"{res.controller} lost the vehicle on {res.scenario}: " + "; ".join(why)
