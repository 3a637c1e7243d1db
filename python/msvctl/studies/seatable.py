"""The sea table: the shipped sea scenarios for every controller, one row each.

:func:`run_sea` simulates each scenario of :data:`SEA_SCENARIOS` (or those given) with each
controller and :func:`write_sea` writes ``sea.md`` and ``sea.csv``; ``msvctl sea`` is the
command line. Every figure is a value of :meth:`msvctl.sim.loop.SimResult.metrics` (over the
samples with ``t >= settle_time``), so a row can be checked against the run it came from.

``sea.csv`` columns (:data:`SEA_COLUMNS`, units in the names): ``scenario``,
``controller``, ``position_rms_m``, ``position_max_m`` (of the norm of the x y z error
against the true position), ``attitude_rms_deg`` (of the norm of the phi theta psi error),
``saturation_percent`` (samples with a thruster at a limit), ``thrust_rate_N_per_s`` (mean
``|T_k - T_(k-1)| / dt``), ``within_1m`` (``true``/``false``: the position error stayed
under 1 m), ``error_steps`` (steps at which the controller returned an error status, e.g.
a NaN sample of a drop-out, and gave the safe output), ``error_kinds`` (those statuses by
name and count), ``lost_dof`` (largest number of wrench DOF lost to thruster faults),
``lost_axes`` (the axes in a lost direction, space separated), then the RMS error per
axis ``rms_e_x_m`` .. ``rms_e_psi_rad`` (as in ``summary.csv``).

:func:`shorten` cuts a scenario to a shorter duration with its mid-run events (current
step, thruster failures, drop-out windows) at the same fraction of the run, for quick
looks and tests; the shipped tables are for the full scenarios.
"""

from __future__ import annotations

import copy
import csv
import math
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from msvctl._core import backend
from msvctl.control.controller import KINDS
from msvctl.scenario.scenario import Scenario, load_scenario, scenario_replace
from msvctl.sim.loop import SimResult, simulate
from msvctl.studies import letter

__all__ = [
    "SEA_COLUMNS",
    "SEA_SCENARIOS",
    "run_sea",
    "sea_markdown",
    "sea_row",
    "shorten",
    "write_sea",
]

#: The shipped sea scenarios, in table order.
SEA_SCENARIOS: tuple[str, ...] = (
    "realistic_dive",
    "current_step",
    "noisy_sensors",
    "real_sensors",
    "thruster_failure",
    "two_thruster_failure",
    "dropouts",
)

_AXIS_COLUMNS = tuple(
    f"rms_{a}_{u}" for a, u in zip(letter.AXES, letter.UNITS, strict=True)
)

#: Columns of ``sea.csv`` (see the module docstring).
SEA_COLUMNS: tuple[str, ...] = (
    "scenario",
    "controller",
    "position_rms_m",
    "position_max_m",
    "attitude_rms_deg",
    "saturation_percent",
    "thrust_rate_N_per_s",
    "within_1m",
    "error_steps",
    "error_kinds",
    "lost_dof",
    "lost_axes",
    *_AXIS_COLUMNS,
)

#: Progress callback: ``(label, fraction done 0..1)``.
ProgressFn = Callable[[str, float], None]


def shorten(sc: Scenario, duration: float) -> Scenario:
    """``sc`` cut to ``duration`` s (a whole number of dt, <= the scenario's).

    Mid-run times move to the same fraction of the run: ``[current].step_time``, every
    ``[[events]].time`` and the start of every ``[[sensors.dropouts]]`` window and of every
    ``frozen`` and ``lock_loss`` window of ``[nav_sensors]`` (each window keeps its length,
    clipped to the run). Raises :class:`msvctl.ConfigError` naming the
    field for a duration the scenario cannot take.
    """
    if not (math.isfinite(duration) and 0.0 < duration <= sc.duration):
        raise ValueError(f"duration: must be in (0, {sc.duration}] s, got {duration}")
    f = duration / sc.duration
    raw = copy.deepcopy(dict(sc.raw))
    changes: dict[str, Any] = {"duration": duration}
    cur = raw.get("current")
    if isinstance(cur, dict) and "step_time" in cur:
        cur["step_time"] = cur["step_time"] * f
        cur["step_ramp"] = min(cur["step_ramp"], 0.5 * (duration - cur["step_time"]))
        changes["current"] = cur
    events = raw.get("events")
    if isinstance(events, list):
        for e in events:
            if isinstance(e, dict) and "time" in e:
                e["time"] = e["time"] * f
        changes["events"] = events
    sens = raw.get("sensors")
    if isinstance(sens, dict) and isinstance(sens.get("dropouts"), list):
        for d in sens["dropouts"]:
            if isinstance(d, dict) and isinstance(d.get("windows"), list):
                d["windows"] = [
                    [a * f, min(a * f + (b - a), duration)] for a, b in d["windows"]
                ]
        changes["sensors"] = sens
    nav = raw.get("nav_sensors")
    if isinstance(nav, dict):
        # the navigator's sensors: their frozen and lock-loss windows likewise
        for spec in nav.values():
            for key in ("frozen", "lock_loss"):
                if isinstance(spec, dict) and isinstance(spec.get(key), list):
                    spec[key] = [[a * f, min(a * f + (b - a), duration)] for a, b in spec[key]]
        changes["nav_sensors"] = nav
    return scenario_replace(sc, **changes)


def _kinds_text(res: SimResult) -> str:
    names = backend("double").status_names
    codes, counts = np.unique(res.status[res.status != 0], return_counts=True)
    return " ".join(
        f"{names.get(int(c), str(int(c)))} x {int(n)}" for c, n in zip(codes, counts, strict=True)
    )


def sea_row(res: SimResult) -> dict[str, Any]:
    """The ``sea.csv`` row of one run: every figure from ``res.metrics()``."""
    m = res.metrics()
    row: dict[str, Any] = {
        "scenario": res.scenario,
        "controller": res.controller,
        "position_rms_m": float(m["position_error_rms"]),
        "position_max_m": float(m["position_error_max"]),
        "attitude_rms_deg": math.degrees(float(m["attitude_error_rms"])),
        "saturation_percent": 100.0 * float(m["saturation_fraction"]),
        "thrust_rate_N_per_s": float(m["thrust_rate"]),
        "within_1m": bool(m["within_1m"]),
        "error_steps": int(m["error_steps"]),
        "error_kinds": _kinds_text(res),
        "lost_dof": int(m["lost_dof"]),
        "lost_axes": " ".join(m["lost_axes"]),
    }
    for name, v in zip(_AXIS_COLUMNS, np.asarray(m["rms_error"]), strict=True):
        row[name] = float(v)
    return row


def run_sea(
    scenarios: Sequence[str | Scenario] = SEA_SCENARIOS,
    controllers: Sequence[str] = tuple(KINDS),
    *,
    duration: float | None = None,
    progress: ProgressFn | None = None,
) -> dict[tuple[str, str], SimResult]:
    """Simulate every scenario with every controller; keys ``(scenario name, kind)``.

    ``duration`` shortens each scenario (:func:`shorten`); ``progress(label, fraction)``
    with the label ``"<scenario> <kind>"``.
    """
    out: dict[tuple[str, str], SimResult] = {}
    loaded = [s if isinstance(s, Scenario) else load_scenario(s) for s in scenarios]
    if duration is not None:
        loaded = [shorten(s, duration) for s in loaded]
    for sc in loaded:
        for kind in controllers:
            if kind not in KINDS:
                raise ValueError(f"controller must be one of {sorted(KINDS)}, not {kind!r}")
            label = f"{sc.name} {kind}"
            cb = None if progress is None else _bind(progress, label)
            out[(sc.name, kind)] = simulate(sc, kind, progress=cb)
    return out


def _bind(progress: ProgressFn, label: str) -> Callable[[float], None]:
    def cb(fraction: float) -> None:
        progress(label, fraction)

    return cb


def _md(x: float) -> str:
    return f"{x:.3g}" if abs(x) < 1e4 else f"{x:.3e}"


def sea_markdown(results: Mapping[tuple[str, str], SimResult]) -> str:
    """The Markdown of ``sea.md``: the main table, the RMS error per axis and, for runs
    with thruster faults, the RMS and max error per axis after the first fault report."""
    rows = [sea_row(r) for r in results.values()]
    head = (
        "| scenario | controller | pos RMS (m) | pos max (m) | att RMS (deg) | sat (%) "
        "| thrust rate (N/s) | within 1 m | error steps | lost DOF (axes) |"
    )
    lines = [
        "# The sea as it is: sea scenarios x controllers",
        "",
        "Position error: norm of the x y z error against the true position; attitude: norm",
        "of the phi theta psi error; sat: samples with a thruster at a limit; thrust rate:",
        "mean |T_k - T_(k-1)| / dt; error steps: steps the controller refused (safe output,",
        "zero thrust); lost DOF: wrench directions lost to thruster faults and the axes in",
        "them. Every value is `SimResult.metrics()` of the run (t >= the scenario's",
        "settle_time).",
        "",
        head,
        "|" + "---|" * 10,
    ]
    for r in rows:
        lost = "0" if r["lost_dof"] == 0 else f"{r['lost_dof']} ({r['lost_axes']})"
        err = str(r["error_steps"]) + (f" ({r['error_kinds']})" if r["error_kinds"] else "")
        lines.append(
            f"| {r['scenario']} | {r['controller']} | {_md(r['position_rms_m'])} | "
            f"{_md(r['position_max_m'])} | {_md(r['attitude_rms_deg'])} | "
            f"{r['saturation_percent']:.1f} | {_md(r['thrust_rate_N_per_s'])} | "
            f"{'yes' if r['within_1m'] else 'no'} | {err} | {lost} |"
        )
    axes = " | ".join(f"{a} ({u})" for a, u in zip(letter.AXES, letter.UNITS, strict=True))
    lines += [
        "",
        "## RMS error per axis",
        "",
        f"| scenario | controller | {axes} |",
        "|" + "---|" * 8,
    ]
    for r in rows:
        vals = " | ".join(_md(r[c]) for c in _AXIS_COLUMNS)
        lines.append(f"| {r['scenario']} | {r['controller']} | {vals} |")
    faulted = [res for res in results.values() if res.meta.get("faults")]
    if faulted:
        lines += [
            "",
            "## After the controller knows of the faults",
            "",
            "RMS / max error per axis over t >= the first fault report (`metrics(settle_time=t)`);",
            "released: the axes whose reference then follows the measurement (`[guidance]`).",
            "",
            f"| scenario | controller | from (s) | lost (axes) | released | {axes} |",
            "|" + "---|" * 11,
        ]
        for res in faulted:
            f0 = res.meta["faults"][0]
            m = res.metrics(settle_time=f0["t"])
            vals = " | ".join(
                f"{_md(a)} / {_md(b)}"
                for a, b in zip(np.asarray(m["rms_error"]), np.asarray(m["max_error"]),
                                strict=True)
            )
            lost = f"{m['lost_dof']} ({' '.join(m['lost_axes'])})" if m["lost_dof"] else "0"
            rel = " ".join(f0.get("released", [])) or "-"
            lines.append(f"| {res.scenario} | {res.controller} | {f0['t']:g} | {lost} | "
                         f"{rel} | {vals} |")
    return "\n".join(lines) + "\n"


def write_sea(outdir: str | Path, results: Mapping[tuple[str, str], SimResult]
              ) -> dict[str, Path]:
    """Write ``sea.md`` and ``sea.csv`` into ``outdir`` (created); returns their paths."""
    out = Path(outdir)
    out.mkdir(parents=True, exist_ok=True)
    md = out / "sea.md"
    md.write_text(sea_markdown(results), encoding="utf-8")
    path = out / "sea.csv"
    with path.open("w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow(SEA_COLUMNS)
        for r in results.values():
            row = sea_row(r)
            w.writerow(
                [
                    f"{v:.10g}" if isinstance(v, float)
                    else ("true" if v else "false") if isinstance(v, bool)
                    else v
                    for v in (row[c] for c in SEA_COLUMNS)
                ]
            )
    return {"sea_md": md, "sea_csv": path}
