"""Reports of simulated runs: the letter's Table 1 and Figs. 1-3, summaries, Markdown.

This module only renders runs; :mod:`msvctl.studies.paper` runs them (``run_paper`` there runs
the three controllers and calls :func:`write_paper`). Entry points:

- :func:`write_paper` writes ``table1.csv``, ``table1.md``, ``summary.csv``, the figures,
  one ``<controller>.npz`` per run and ``report.md``;
- :func:`write_run` writes one run (``.npz``, ``summary.csv``, its figures, ``report.md``);
  :func:`write_comparison` writes several runs of any scenario without the letter's
  columns.

File formats (plain CSV, no comment lines, so ``csv`` and ``numpy.genfromtxt(...,
delimiter=",", names=True, dtype=None, encoding="utf-8")`` read them):

``table1.csv``: one row per error ``e_x .. e_psi``; columns ``axis``, ``unit`` (m or rad),
then per controller ``<c>`` (our RMS over t >= the scenario's ``settle_time``),
``letter_<c>`` (the letter's Table 1) and ``whole_<c>`` (our RMS over the whole run),
where ``<c>`` is ``dob_mpc``, ``i_mpc`` or ``dob_smc``. ``rms.csv`` (comparison) is the
same without the ``letter_`` columns.

``summary.csv``: one row per controller; the column names carry the units (see
:data:`SUMMARY_COLUMNS`). Observer columns are empty when the run has no disturbance
(RMS |W| = 0 leaves the ratio undefined).
"""

from __future__ import annotations

import csv
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from msvctl._version import __version__
from msvctl.control.controller import mpc_gains
from msvctl.model.dynamics import mass_matrix
from msvctl.scenario.scenario import Scenario, load_scenario
from msvctl.sim import metrics
from msvctl.sim.checks import lost_vehicle
from msvctl.sim.loop import SimResult
from msvctl.studies import letter, plots

__all__ = [
    "SUMMARY_COLUMNS",
    "column_name",
    "ordering",
    "source_text",
    "summary_row",
    "table1_markdown",
    "write_comparison",
    "write_paper",
    "write_run",
]

Array = NDArray[np.float64]

#: Columns of ``summary.csv`` (after ``controller``), units in the names.
SUMMARY_COLUMNS: tuple[str, ...] = (
    *(f"rms_{a}_{u}" for a, u in zip(letter.AXES, letter.UNITS, strict=True)),
    "thrust_rms_N",  # RMS over all thrusters and samples
    "thrust_rms_max_N",  # largest per-thruster RMS
    "thrust_peak_N",  # largest |T_i| of any thruster
    "control_effort_N2s",  # integral of sum_i T_i^2 dt
    "chattering_index_N",  # mean |T_{k,i} - T_{k-1,i}|
    "saturation_time_s",
    "observer_rms_error_force_N",  # sqrt(mean ||W_hat_F - W_F||^2), forces X Y Z
    "observer_rms_error_moment_Nm",  # same for the moments K M N
    "w_rms_force_N",  # sqrt(mean ||W_F||^2)
    "w_rms_moment_Nm",
    "observer_error_ratio_force",  # observer RMS error / RMS |W|, forces
    "observer_error_ratio_moment",
    "controller_errors",  # steps at which the controller returned an error status
    "wall_time_s",
)

_FIG_FILES = {
    "fig_disturbance": "fig1_disturbance.png",
    "fig_trajectory": "fig2_trajectory3d.png",
    "fig_thrust": "fig3_thrust.png",
    "fig_errors": "fig_errors.png",
}


def column_name(kind: str) -> str:
    """CSV column name of a controller kind: "dob-mpc" -> "dob_mpc"."""
    return kind.replace("-", "_")


def _label(kind: str) -> str:
    return letter.CONTROLLER_LABELS.get(kind, kind)


def _as_scenario(scenario: Scenario | str | os.PathLike[str]) -> Scenario:
    return scenario if isinstance(scenario, Scenario) else load_scenario(scenario)


def _fmt(x: float) -> str:
    """Full-precision CSV number."""
    return f"{x:.10g}"


def _fmt_md(x: float) -> str:
    """Readable number for Markdown tables."""
    return f"{x:.4g}"


def _whole_rms(res: SimResult) -> Array:
    return np.asarray(metrics.rms(res.error()), dtype=np.float64)


def summary_row(res: SimResult) -> dict[str, float | int | str]:
    """The ``summary.csv`` row of one run (keys: ``controller`` + :data:`SUMMARY_COLUMNS`).

    Metrics use the samples with t >= ``res.settle_time``. Observer entries are ``""``
    when RMS |W| is zero (force or moment part), where the ratio is undefined.
    """
    m = res.metrics()
    t = res.t_steps
    keep = t >= res.settle_time
    thrust = res.thrust[keep]
    row: dict[str, float | int | str] = {"controller": res.controller}
    for name, value in zip(SUMMARY_COLUMNS[:6], res.rms(), strict=True):
        row[name] = float(value)
    row["thrust_rms_N"] = float(np.sqrt(np.mean(thrust**2)))
    row["thrust_rms_max_N"] = float(np.max(m["thrust_rms"]))
    row["thrust_peak_N"] = float(np.max(m["thrust_peak"]))
    row["control_effort_N2s"] = float(m["control_effort"])
    row["chattering_index_N"] = float(m["chattering_index"])
    row["saturation_time_s"] = float(m["saturation_time"])
    obs = np.asarray(m["observer_rms_error"], dtype=np.float64)
    w_rms = np.asarray(metrics.rms(res.w_true, t, res.settle_time), dtype=np.float64)
    for part, sl, unit in (("force", slice(0, 3), "N"), ("moment", slice(3, 6), "Nm")):
        err = float(np.linalg.norm(obs[sl]))
        w = float(np.linalg.norm(w_rms[sl]))
        row[f"observer_rms_error_{part}_{unit}"] = err
        row[f"w_rms_{part}_{unit}"] = w
        row[f"observer_error_ratio_{part}"] = err / w if w > 0.0 else ""
    row["controller_errors"] = int(np.count_nonzero(res.status))
    row["wall_time_s"] = float(res.wall_time)
    return row


def _write_csv(path: Path, header: Sequence[str], rows: Sequence[Sequence[Any]]) -> Path:
    with path.open("w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow(header)
        for r in rows:
            w.writerow([_fmt(x) if isinstance(x, float) else x for x in r])
    return path


def _write_summary(path: Path, results: Mapping[str, SimResult]) -> Path:
    header = ("controller", *SUMMARY_COLUMNS)
    rows = []
    for res in results.values():
        r = summary_row(res)
        rows.append([r[h] for h in header])
    return _write_csv(path, header, rows)


def ordering(values: Mapping[str, Sequence[float]]) -> list[tuple[str, str]]:
    """Per row of Table 1, the (best, worst) controller: smallest and largest RMS.

    ``values`` maps controller kinds to six RMS values.
    """
    kinds = list(values)
    out = []
    for j in range(len(letter.AXES)):
        col = [float(values[k][j]) for k in kinds]
        out.append((kinds[int(np.argmin(col))], kinds[int(np.argmax(col))]))
    return out


def _rms_tables(results: Mapping[str, SimResult]) -> tuple[dict[str, Array], dict[str, Array]]:
    window = {k: r.rms() for k, r in results.items()}
    whole = {k: _whole_rms(r) for k, r in results.items()}
    return window, whole


def _write_table_csv(path: Path, results: Mapping[str, SimResult], with_letter: bool) -> Path:
    window, whole = _rms_tables(results)
    kinds = list(results)
    header = ["axis", "unit", *(column_name(k) for k in kinds)]
    if with_letter:
        header += [f"letter_{column_name(k)}" for k in kinds]
    header += [f"whole_{column_name(k)}" for k in kinds]
    rows = []
    for j, (axis, unit) in enumerate(zip(letter.AXES, letter.UNITS, strict=True)):
        row: list[Any] = [axis, unit, *(float(window[k][j]) for k in kinds)]
        if with_letter:
            row += [float(letter.TABLE1[k][j]) for k in kinds]
        row += [float(whole[k][j]) for k in kinds]
        rows.append(row)
    return _write_csv(path, header, rows)


def _md_table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines)


def _ordering_lines(values: Mapping[str, Sequence[float]], ref: str) -> list[str]:
    """Sentences on how often the first and the letter's worst controller are best/worst."""
    order = ordering(values)
    out = []
    for kind in values:
        best = sum(1 for b, _ in order if b == kind)
        worst = sum(1 for _, w in order if w == kind)
        out.append(f"- {_label(kind)} ({ref}): best in {best}/6 rows, worst in {worst}/6 rows.")
    return out


def table1_markdown(results: Mapping[str, SimResult], scenario: Scenario, with_letter: bool) -> str:
    """Table 1 as Markdown: our RMS (and the letter's), best/worst per row, ordering check."""
    window, whole = _rms_tables(results)
    kinds = list(results)
    letter_kinds = [k for k in kinds if k in letter.TABLE1] if with_letter else []
    header = ["error", "unit"]
    for k in kinds:
        header.append(f"{_label(k)} (ours)")
        if k in letter_kinds:
            header.append(f"{_label(k)} (letter)")
    header += ["best / worst (ours)"]
    if letter_kinds:
        header += ["best / worst (letter)", "same order"]
    ours = ordering(window)
    theirs = ordering({k: letter.TABLE1[k] for k in letter_kinds}) if letter_kinds else []
    rows = []
    for j, (axis, unit) in enumerate(zip(letter.AXES, letter.UNITS, strict=True)):
        r = [axis, unit]
        for k in kinds:
            r.append(_fmt_md(float(window[k][j])))
            if k in letter_kinds:
                r.append(_fmt_md(letter.TABLE1[k][j]))
        b, w = ours[j]
        r.append(f"{_label(b)} / {_label(w)}")
        if letter_kinds:
            lb, lw = theirs[j]
            r.append(f"{_label(lb)} / {_label(lw)}")
            r.append("yes" if (b, w) == (lb, lw) else "**no**")
        rows.append(r)
    st = scenario.settle_time
    window_text = (
        f"t >= {st:g} s (the scenario's settle_time)" if st > 0.0
        else "the whole run (the scenario's settle_time is 0)"
    )
    title = "Table 1: RMS of tracking error" if with_letter else "RMS of tracking error"
    parts = [
        f"# {title}, scenario `{scenario.name}`",
        "",
        (
            f"RMS of eta - eta_r (angles wrapped) over {window_text}, {scenario.duration:g} s "
            f"run, sampled every {scenario.dt:g} s. Positions in m, angles in rad."
        ),
    ]
    if letter_kinds:
        parts += ["", f"Letter values: {letter.CITATION}."]
    parts += ["", _md_table(header, rows), "", "Ordering check:", ""]
    parts += _ordering_lines(window, "ours")
    if letter_kinds:
        parts += _ordering_lines({k: letter.TABLE1[k] for k in letter_kinds}, "letter")
        diff = [letter.AXES[j] for j in range(6) if ours[j] != theirs[j]]
        parts.append(
            "- Rows whose best/worst differ from the letter's: "
            + (", ".join(diff) if diff else "none")
            + "."
        )
    if st <= 0.0:
        parts += ["", "The window is the whole run, so the whole-run RMS is the table above."]
        return "\n".join(parts) + "\n"
    whole_header = ["error", "unit", *(f"{_label(k)} (whole run)" for k in kinds)]
    whole_rows = [
        [axis, unit, *(_fmt_md(float(whole[k][j])) for k in kinds)]
        for j, (axis, unit) in enumerate(zip(letter.AXES, letter.UNITS, strict=True))
    ]
    parts += ["", "Whole-run RMS (t >= 0):", "", _md_table(whole_header, whole_rows), ""]
    parts += _ordering_lines(whole, "ours, whole run")
    return "\n".join(parts) + "\n"


def source_text(path: str | os.PathLike[str] | None) -> str:
    """A file as a report names it: a bundled file relative to the package
    (``msvctl/scenarios/paper.toml``), another file relative to the working directory
    when inside it, else as given; never an install path such as site-packages."""
    if path is None:
        return ""
    text, sep, note = os.fspath(path).partition(", ")  # "<file>, modified by ..."
    tail = sep + note
    p = Path(text)
    package = Path(__file__).resolve().parents[1]  # the package folder (this is msvctl/studies)
    try:
        return (Path("msvctl") / p.resolve().relative_to(package)).as_posix() + tail
    except (ValueError, OSError):
        pass
    try:
        return p.resolve().relative_to(Path.cwd().resolve()).as_posix() + tail
    except (ValueError, OSError):
        return text + tail


def _precision_text(results: Mapping[str, SimResult]) -> str:
    found = sorted({str(r.meta.get("precision", "double")) for r in results.values()})
    return ", ".join(found)


def _build_markdown(results: Mapping[str, SimResult]) -> str:
    every = sorted({int(r.meta.get("log_every", 1)) for r in results.values()})
    log = "" if every == [1] else (
        f"; logged every {', '.join(str(k) for k in every)} controller samples ([log] every)"
    )
    return (
        f"- msvctl {__version__}, controller in {_precision_text(results)} precision "
        f"(the plant in double){log}\n"
    )


def _warnings_markdown(results: Mapping[str, SimResult], scenario: Scenario) -> list[str]:
    """Section "Warnings" as report lines (none when every run kept the vehicle)."""
    lost = [w for r in results.values() if (w := lost_vehicle(r, scenario.checks))]
    if not lost:
        return []
    lines = ["## Warnings", ""]
    lines += [f"- **{w}**." for w in lost]
    lines += [
        "",
        "A run counts as lost past the scenario's `[checks]` thresholds; its figures show a "
        "controller that is no longer in control, not its tracking.",
    ]
    return lines


def _scenario_markdown(scenario: Scenario) -> str:
    """The scenario section of a report: vehicle, timing, gains, uncertainty, disturbance."""
    sc = scenario
    veh = sc.nominal_vehicle()
    plant = sc.plant_vehicle(veh)
    cs = sc.controller
    k0, k1 = mpc_gains(cs.Tp, cs.rc)
    bw = sorted(set(cs.observer_bandwidth))
    bw_text = f"{bw[0]:g}" if len(bw) == 1 else ", ".join(f"{x:g}" for x in cs.observer_bandwidth)
    u = sc.uncertainty
    if u.mode == "scale":
        unc = f"scale: plant = nominal x {u.factor:g} for groups {', '.join(u.groups)}"
    elif u.mode == "random":
        unc = (f"random: each group x (1 + U(-1, 1) x {u.percent:g} %), seed {u.seed}, "
               f"groups {', '.join(u.groups)}")
    else:
        unc = "none (plant = nominal model)"
    lim = (
        f"on: thrust clipped to [{np.min(veh.thrust_min):g}, {np.max(veh.thrust_max):g}] N"
        if sc.thrust_limits
        else f"off (the vehicle file's limits, [{np.min(veh.thrust_min):g}, "
        f"{np.max(veh.thrust_max):g}] N, are not applied)"
    )
    lines = [
        f"- Scenario: `{sc.name}`: {sc.description}"
        + (f" (file `{source_text(sc.source)}`)" if sc.source else ""),
        (
            f"- Vehicle: `{veh.name}`, m = {veh.mass:g} kg, {veh.n_thrusters} thrusters "
            f"(parameters from `{source_text(veh.source)}`)"
        ),
        (
            f"- Controller sample time dt = {sc.dt:g} s, duration {sc.duration:g} s "
            f"({sc.n_steps} steps), plant RK4 at dt / {sc.plant_substeps}"
        ),
        (
            f"- MPC: Tp = {cs.Tp:g} s, r_c = {cs.rc}, Q = {cs.Q:g} I -> k0 = {k0:.4g} 1/s^2, "
            f"k1 = {k1:.4g} 1/s"
        ),
        f"- NDOB bandwidth Lambda = {bw_text} 1/s (L = Lambda M)",
        f"- I-MPC: K_I = {cs.k_i:g}, integral clamp {cs.integral_limit:g} per axis; "
        f"DOB-SMC: c_s = {cs.c_s:g} 1/s, K_s = {cs.k_s:g} m/s^2, boundary layer "
        + (f"{cs.boundary_layer:g}" if cs.boundary_layer > 0.0 else "0 (sign())"),
        (
            f"- Model uncertainty: {unc}; the plant's net weight W - B = "
            f"{plant.weight - plant.buoyancy:.4g} N (nominal {veh.weight - veh.buoyancy:.4g} N)"
        ),
        f"- Thrust limits: {lim}",
        f"- Initial state: {sc.initial.mode}",
        f"- Metrics window: t >= {sc.settle_time:g} s",
        "- Reference: "
        + ", ".join(f"{k} = {_value_text(v)}" for k, v in sc.reference_config.items()),
    ]
    if not sc.disturbance_config:
        lines.append("- External disturbance: none")
    for i, d in enumerate(sc.disturbance_config):
        lines.append(f"- External disturbance [{i}]: type {d.get('type')}")
        for k, v in d.items():
            if k == "type":
                continue
            if isinstance(v, list) and v and isinstance(v[0], list):
                lines.append(f"  - {k} (one row per harmonic; X Y Z in N, K M N in N m):")
                lines.append("")
                hdr = ["i", "X", "Y", "Z", "K", "M", "N"] if len(v[0]) == 6 else [
                    "i", *(str(c) for c in range(len(v[0])))
                ]
                body = [[str(r), *(f"{x:g}" for x in row)] for r, row in enumerate(v)]
                lines.append(_indent(_md_table(hdr, body), "    "))
                lines.append("")
            else:
                lines.append(f"  - {k} = {_value_text(v)}")
    return "\n".join(lines) + "\n"


def _indent(text: str, prefix: str) -> str:
    return "\n".join(prefix + line for line in text.splitlines())


def _value_text(v: Any) -> str:
    if isinstance(v, float):
        return f"{v:g}"
    if isinstance(v, list):
        return "[" + ", ".join(_value_text(x) for x in v) + "]"
    return str(v)


def _differences_markdown(scenario: Scenario) -> str:
    """Section "Differences from the letter and why", with numbers from the scenario."""
    sc = scenario
    veh = sc.nominal_vehicle()
    M = mass_matrix(veh)
    bw = np.asarray(sc.controller.observer_bandwidth, dtype=np.float64)
    # The letter's L = 70 I taken literally: error dynamics e_dot = -L M^-1 e.
    rates = np.linalg.eigvals(np.diag(bw) @ np.linalg.inv(M)).real
    slowest = 1.0 / float(np.min(rates))
    lam_h = float(np.max(bw)) * sc.dt
    return f"""## Differences from the letter and why

1. **Observer gain parametrised by bandwidth.** The letter's NDOB (eq. 3) has error dynamics
   e_dot = -L G2 e with G2 = M^-1. Taken literally, L = {bw.max():g} I with this vehicle's
   M gives error rates {rates.min():.3g} .. {rates.max():.3g} 1/s, a time constant of up to
   {slowest:.0f} s ({slowest / 60.0:.1f} min): no disturbance rejection at all within a
   {sc.duration:g} s run. What Lemma 1 designs is the rate L G2, so msvctl sets L = Lambda M
   and reads the letter's "L = 70 I" as Lambda = 70 I (1/s), i.e. L G2 = Lambda.
2. **Exact discretisation of the observer.** At dt = {sc.dt:g} s, lambda h = {lam_h:g};
   forward Euler of eq. 3 is unstable for lambda h > 2. msvctl uses the exact discrete
   first-order filter W_hat_k = phi W_hat_(k-1) + (1 - phi) r_k with phi = exp(-lambda h)
   and r_k the one-step model residual (no differentiation of nu), stable for every
   lambda h > 0, fed with the thrust actually applied.
3. **I-MPC integral sign.** The letter prints T = T_mpc + B^+ K_I integral(eta - eta_r) dt;
   with "+" the integral action is positive feedback (it pushes the error away). msvctl uses
   "-", freezes the integral while a thruster saturates and clamps it per axis.
4. **DOB-SMC feed-forward.** The printed DOB-SMC law lacks the eta_ddot_d + c_s eta_dot_d
   feed-forward and then cannot track the spiral (errors of metres). msvctl implements
   tau = M J^-1 (eta_ddot_d - c_s (eta_dot - eta_dot_d) - J_dot nu - K_s sign(eps))
   + C nu + D nu + g - W_hat, keeping sign() (the letter's chattering) by default.
5. **Vehicle parameters.** The letter takes JIAOLONG's parameters from Sun, Zhu & Yang
   (IEEE TIE 61(7), 2014), which are not public here. msvctl's `{veh.name}` parameters are
   estimated from public data (see the vehicle file). Absolute RMS values therefore differ
   from the letter's; what should reproduce is the ordering (DOB-MPC best, I-MPC worst) and
   smooth DOB-MPC thrust against chattering DOB-SMC thrust.
6. **Disturbance.** The letter gives the form of its harmonic disturbance but no numbers;
   the harmonics used here are written out in the scenario file (listed above).
7. **RMS window.** The letter does not say over which interval its RMS is taken. Table 1
   here uses t >= settle_time = {sc.settle_time:g} s from the scenario, and the whole-run
   RMS is given beside it.
"""


def _write_figures(
    outdir: Path, results: Mapping[str, SimResult], observer_run: SimResult | None
) -> dict[str, Path]:
    files: dict[str, Path] = {}
    if observer_run is not None:
        files["fig_disturbance"] = plots.fig_disturbance(
            observer_run, outdir / _FIG_FILES["fig_disturbance"]
        )
    files["fig_trajectory"] = plots.fig_trajectory_3d(
        results, outdir / _FIG_FILES["fig_trajectory"]
    )
    files["fig_thrust"] = plots.fig_thrust(results, outdir / _FIG_FILES["fig_thrust"])
    files["fig_errors"] = plots.fig_errors(results, outdir / _FIG_FILES["fig_errors"])
    return files


def _observer_run(results: Mapping[str, SimResult]) -> SimResult | None:
    """The run whose observer Fig. 1 shows: DOB-MPC if present, else another DOB run."""
    for kind in ("dob-mpc", "dob-smc"):
        if kind in results:
            return results[kind]
    return None


def _figures_markdown(files: Mapping[str, Path], outdir: Path, observer: SimResult | None) -> str:
    captions = {
        "fig_disturbance": "Fig. 1: true lumped disturbance W, the NDOB estimate W_hat and "
        "the estimation error W - W_hat"
        + (f" ({_label(observer.controller)} run)" if observer is not None else ""),
        "fig_trajectory": "Fig. 2: 3-D path of the reference and of each controller, and the "
        "position and attitude errors along the path (log scale)",
        "fig_thrust": "Fig. 3: thrust of each thruster, per controller, with the vehicle's "
        "thrust limits dashed (the panel notes say whether the run applied them)",
        "fig_errors": "Tracking error per axis (log scale; shaded: before settle_time, outside "
        "the Table 1 window)",
    }
    out = []
    for key, caption in captions.items():
        if key in files:
            rel = Path(os.path.relpath(files[key], outdir)).as_posix()
            out += [f"### {caption}", "", f"![{caption}]({rel})", ""]
    return "\n".join(out)


def _summary_markdown(results: Mapping[str, SimResult]) -> str:
    cols = [
        ("thrust RMS [N]", "thrust_rms_N"),
        ("thrust peak [N]", "thrust_peak_N"),
        ("effort [N^2 s]", "control_effort_N2s"),
        ("chattering [N]", "chattering_index_N"),
        ("saturated [s]", "saturation_time_s"),
        ("observer err / RMS W (F)", "observer_error_ratio_force"),
        ("observer err / RMS W (M)", "observer_error_ratio_moment"),
        ("controller errors", "controller_errors"),
        ("wall time [s]", "wall_time_s"),
    ]
    rows = []
    for res in results.values():
        r = summary_row(res)
        cells = [_label(res.controller)]
        for _, key in cols:
            v = r[key]
            if v == "":
                cells.append("n/a")
            else:
                cells.append(str(v) if isinstance(v, int) else _fmt_md(float(v)))
        rows.append(cells)
    text = _md_table(["controller", *(c for c, _ in cols)], rows)
    if "i-mpc" in results:
        text += "\n\nI-MPC has no observer (W_hat = 0), so its observer ratio is 1 by construction."
    return text + "\n"


def _save_runs(outdir: Path, results: Mapping[str, SimResult]) -> dict[str, Path]:
    return {f"npz_{k}": r.save(outdir / f"{k}.npz") for k, r in results.items()}


def _links_markdown(files: Mapping[str, Path], outdir: Path) -> str:
    out = []
    for p in files.values():
        if p.suffix in (".csv", ".npz") or p.name == "table1.md":
            rel = Path(os.path.relpath(p, outdir)).as_posix()
            out.append(f"- [{rel}]({rel})")
    return "\n".join(out) + "\n"


def _write_set(
    outdir: str | Path, results: Mapping[str, SimResult], scenario: Scenario, with_letter: bool
) -> dict[str, Path]:
    if not results:
        raise ValueError("results: need at least one run")
    out = Path(outdir)
    out.mkdir(parents=True, exist_ok=True)
    stem = "table1" if with_letter else "rms"
    files: dict[str, Path] = {}
    files[f"{stem}_csv"] = _write_table_csv(out / f"{stem}.csv", results, with_letter)
    table_md = table1_markdown(results, scenario, with_letter)
    files[f"{stem}_md"] = out / f"{stem}.md"
    files[f"{stem}_md"].write_text(table_md, encoding="utf-8")
    files["summary_csv"] = _write_summary(out / "summary.csv", results)
    observer = _observer_run(results)
    files.update(_write_figures(out, results, observer))
    files.update(_save_runs(out, results))
    title = (
        "# Reproduction of the letter's simulation (Table 1, Figs. 1-3)"
        if with_letter
        else f"# Controller comparison, scenario `{scenario.name}`"
    )
    body = [
        title,
        "",
        *_warnings_markdown(results, scenario),
        "## Scenario",
        "",
        _build_markdown(results) + _scenario_markdown(scenario),
        "## Tracking error",
        "",
        # the table file without its own title line
        table_md.split("\n", 2)[2],
        "## Thrust and observer",
        "",
        f"Over t >= {scenario.settle_time:g} s; full columns in [summary.csv](summary.csv).",
        "",
        _summary_markdown(results),
        "## Figures",
        "",
        _figures_markdown(files, out, observer),
    ]
    if with_letter:
        body.append(_differences_markdown(scenario))
    body += ["## Files", "", _links_markdown(files, out)]
    files["report_md"] = out / "report.md"
    files["report_md"].write_text("\n".join(body), encoding="utf-8")
    return files


def write_paper(
    outdir: str | Path, results: Mapping[str, SimResult], scenario: Scenario | str
) -> dict[str, Path]:
    """Write the letter's reproduction into ``outdir`` (created if needed).

    Files: ``table1.csv``, ``table1.md`` (ours beside the letter's Table 1, with the
    ordering check), ``summary.csv``, ``fig1_disturbance.png`` (observer of the DOB-MPC run),
    ``fig2_trajectory3d.png``, ``fig3_thrust.png``, ``fig_errors.png``, one
    ``<controller>.npz`` per run, and ``report.md`` linking them.

    Args:
        outdir: output directory.
        results: controller kind -> run, normally all three kinds of :data:`KINDS`.
        scenario: the scenario the runs used (object, name or path).

    Returns:
        Paths by key: ``table1_csv``, ``table1_md``, ``summary_csv``, ``report_md``,
        ``fig_disturbance``, ``fig_trajectory``, ``fig_thrust``, ``fig_errors``,
        ``npz_<kind>``.
    """
    return _write_set(outdir, results, _as_scenario(scenario), with_letter=True)


def write_comparison(
    outdir: str | Path, results: Mapping[str, SimResult], scenario: Scenario | str
) -> dict[str, Path]:
    """Like :func:`write_paper` for any scenario, without the letter's columns.

    Writes ``rms.csv``/``rms.md`` instead of ``table1.*``; returns keys ``rms_csv``,
    ``rms_md``, ``summary_csv``, ``report_md``, the figure keys and ``npz_<kind>``.
    """
    return _write_set(outdir, results, _as_scenario(scenario), with_letter=False)


def write_run(outdir: str | Path, res: SimResult, scenario: Scenario | str) -> dict[str, Path]:
    """Write one run into ``outdir``: ``<controller>.npz``, ``summary.csv``, figures, report.

    Figures: the disturbance estimate (only for controllers with an observer), the 3-D
    path, the thrust and the tracking error. Returns paths by key (``npz``, ``summary_csv``,
    ``report_md``, ``fig_*``).
    """
    sc = _as_scenario(scenario)
    out = Path(outdir)
    out.mkdir(parents=True, exist_ok=True)
    results = {res.controller: res}
    files: dict[str, Path] = {"npz": res.save(out / f"{res.controller}.npz")}
    files["summary_csv"] = _write_summary(out / "summary.csv", results)
    observer = res if res.controller != "i-mpc" else None
    files.update(_write_figures(out, results, observer))
    rms = res.rms()
    whole = _whole_rms(res)
    rms_rows = [
        [axis, unit, _fmt_md(float(rms[j])), _fmt_md(float(whole[j]))]
        for j, (axis, unit) in enumerate(zip(letter.AXES, letter.UNITS, strict=True))
    ]
    body = [
        f"# Run: {_label(res.controller)} on scenario `{sc.name}`",
        "",
        *_warnings_markdown(results, sc),
        "## Scenario",
        "",
        _build_markdown(results) + _scenario_markdown(sc),
        "## RMS tracking error",
        "",
        _md_table(
            ["error", "unit", f"t >= {sc.settle_time:g} s", "whole run"], rms_rows
        ),
        "",
        "## Thrust and observer",
        "",
        _summary_markdown(results),
        "## Figures",
        "",
        _figures_markdown(files, out, observer),
        "## Files",
        "",
        _links_markdown(files, out),
    ]
    files["report_md"] = out / "report.md"
    files["report_md"].write_text("\n".join(body), encoding="utf-8")
    return files
