"""Figures of simulated runs (the letter's Figs. 1-3 and a tracking-error plot).

Every figure has a builder that returns a :class:`matplotlib.figure.Figure` (rendered by the
Agg backend: no pyplot, no global state, works without a display) and a ``fig_*`` function
that builds it, writes a PNG and returns its path. ``results`` arguments map controller
kinds ("dob-mpc", ...) to :class:`~msvctl.sim.loop.SimResult`; controllers are drawn in that
order with fixed colours.

What the figures show beyond the letter's:

- Fig. 1 (:func:`disturbance_figure`): under each W / W_hat panel the estimation error
  W - W_hat. The observer starts at W_hat = 0, so the first sample is a jump of the size
  of W itself (about 24 kN in heave on the paper scenario); the W panels are scaled to the
  samples after it and the error panels to t >= ``settle_time`` (the Table 1 window,
  shaded), each with a note when something is off scale.
- Fig. 2 (:func:`trajectory_figure`): beside the 3-D path, the position and attitude error
  norms along the reference path (log scale), where controllers that all lie on the
  reference in 3-D can be told apart.
- Fig. 3 (:func:`thrust_figure`): the thrust limits of the vehicle drawn in every panel,
  and a note saying whether the run had them on (``thrust_limits``): the paper scenario
  runs without limits and peaks far beyond the thrusters' rating.
- Tracking errors (:func:`errors_figure`): one legend outside the axes; the samples before
  ``settle_time`` (not in Table 1) shaded.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np
from matplotlib.artist import Artist
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch
from matplotlib.ticker import NullLocator
from numpy.typing import ArrayLike, NDArray

from msvctl.model.vehicle import list_vehicles, load_vehicle
from msvctl.sim.loop import SimResult
from msvctl.studies.letter import AXIS_LABELS, CONTROLLER_LABELS, UNITS

__all__ = [
    "DPI",
    "SETTLE_GID",
    "disturbance_figure",
    "errors_figure",
    "fig_disturbance",
    "fig_errors",
    "fig_thrust",
    "fig_trajectory_3d",
    "thrust_figure",
    "trajectory_figure",
]

#: Resolution of the written PNGs, dots per inch.
DPI = 120

#: ``gid`` of the shaded span t < settle_time (samples outside the Table 1 window).
SETTLE_GID = "settle_window"

Array = NDArray[np.float64]

_COLORS = {"dob-mpc": "tab:blue", "i-mpc": "tab:red", "dob-smc": "tab:green"}
_FALLBACK = ("tab:purple", "tab:orange", "tab:brown", "tab:pink", "tab:olive", "tab:cyan")
_WRENCH = ("X (surge force)", "Y (sway force)", "Z (heave force)",
           "K (roll moment)", "M (pitch moment)", "N (yaw moment)")
_WRENCH_UNITS = ("N", "N", "N", "N m", "N m", "N m")
_LIMIT_COLOR = "black"
_SPAN_COLOR = "0.85"
_NOTE_BOX = {"boxstyle": "round", "facecolor": "white", "alpha": 0.85, "edgecolor": "0.6"}
# Margin added to a data range when the axis limits are set from it (fraction of the range).
_MARGIN = 0.06


def _label(kind: str) -> str:
    return CONTROLLER_LABELS.get(kind, kind)


def _color(kind: str, index: int) -> str:
    return _COLORS.get(kind, _FALLBACK[index % len(_FALLBACK)])


def _check_results(results: Mapping[str, SimResult]) -> None:
    if not results:
        raise ValueError("results: need at least one run")


def _save(fig: Figure, path: str | Path) -> Path:
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    FigureCanvasAgg(fig)
    fig.savefig(p, dpi=DPI, format="png")
    return p


def _padded(lo: float, hi: float) -> tuple[float, float]:
    span = hi - lo
    pad = _MARGIN * span if span > 0.0 else max(abs(hi), 1.0) * _MARGIN
    return lo - pad, hi + pad


def _shade_settle(ax: Axes, t0: float, settle_time: float) -> Artist | None:
    """Shade [t0, settle_time): the samples outside the Table 1 window."""
    if settle_time <= t0:
        return None
    span = ax.axvspan(t0, settle_time, color=_SPAN_COLOR, alpha=0.6, lw=0, zorder=0)
    span.set_gid(SETTLE_GID)
    return span


def _log_scale(ax: Axes, data: list[Array]) -> None:
    """Log y axis, decades only; linear with a note when no value is > 0 (a log axis
    needs one: a run that never leaves its reference has exact zeros only)."""
    if any(np.any(np.isfinite(d) & (d > 0.0)) for d in data):
        ax.set_yscale("log")
        ax.yaxis.set_minor_locator(NullLocator())  # decades only: readable, fast to lay out
    else:
        ax.text(0.5, 0.5, "exactly zero", transform=ax.transAxes, ha="center", va="center",
                bbox=_NOTE_BOX)  # fmt: skip


def _settle_patch(settle_time: float) -> Patch:
    return Patch(color=_SPAN_COLOR, alpha=0.6,
                 label=f"t < settle_time = {settle_time:g} s (not in Table 1)")


def _si(x: float, unit: str) -> str:
    """``12300 N`` -> ``12.3 kN`` (three significant digits)."""
    return f"{x / 1e3:.3g} k{unit}" if abs(x) >= 1e4 else f"{x:.4g} {unit}"


# ------------------------------------------------------------------------------ Fig. 1


def disturbance_figure(res: SimResult) -> Figure:
    """Letter Fig. 1: the NDOB estimate W_hat, the true lumped disturbance W and W - W_hat.

    Six components (forces X, Y, Z in N on the left, moments K, M, N in N m on the right),
    each a W / W_hat panel over a W - W_hat panel, over the controller instants of ``res``.
    W panels are scaled to the samples from k = 1 on (W_hat(0) = 0: the observer has no
    residual yet), error panels to t >= ``settle_time`` (to k >= 1 when it is 0); the
    interval before ``settle_time`` is shaded, and a note names what is off scale. Each
    error panel gives its RMS over t >= ``settle_time``.
    """
    t = res.t_steps
    if t.size < 2:
        raise ValueError("res: need at least 2 controller steps")
    err = res.w_true - res.w_hat
    after = np.arange(t.size) >= 1
    window = (t >= res.settle_time) & after
    edge = float(t[window][0]) if np.any(window) else float(t[-1])  # first sample shown
    fig = Figure(figsize=(12, 11), layout="constrained")
    grid = fig.add_gridspec(6, 2, height_ratios=[2.2, 1.0] * 3)
    first: Axes | None = None
    for j in range(6):
        row, col = 2 * (j % 3), j // 3
        ax = fig.add_subplot(grid[row, col], sharex=first)
        first = first or ax
        ax_e = fig.add_subplot(grid[row + 1, col], sharex=first)
        ax.plot(t, res.w_true[:, j], color="black", lw=1.6, label="true W")
        ax.plot(t, res.w_hat[:, j], color="tab:orange", lw=1.0, ls="--", label="estimate W_hat")
        both = np.concatenate([res.w_true[after, j], res.w_hat[after, j]])
        lo, hi = _padded(float(both.min()), float(both.max()))
        ax.set_ylim(lo, hi)
        title = _WRENCH[j]
        w0 = float(res.w_hat[0, j])
        if not lo <= w0 <= hi:
            title += f"; W_hat(0) = {w0:.4g} {_WRENCH_UNITS[j]} (observer start) off scale"
        ax.set_title(title, fontsize=10)
        ax.set_ylabel(f"{_WRENCH[j][0]} [{_WRENCH_UNITS[j]}]")
        ax.tick_params(labelbottom=False)
        ax_e.plot(t, err[:, j], color="tab:purple", lw=0.9, label="W - W_hat")
        ax_e.axhline(0.0, color="0.5", lw=0.6)
        _shade_settle(ax, float(t[0]), res.settle_time)
        _shade_settle(ax_e, float(t[0]), res.settle_time)
        e_win = err[window, j]
        if e_win.size:
            elo, ehi = _padded(float(e_win.min()), float(e_win.max()))
            ax_e.set_ylim(elo, ehi)
            rms = float(np.sqrt(np.mean(e_win**2)))
            unit = _WRENCH_UNITS[j]
            note = f"W - W_hat: RMS {rms:.3g} {unit} over t >= {edge:g} s"
            outside = (err[:, j] < elo) | (err[:, j] > ehi)
            if np.any(outside):
                peak = float(np.max(np.abs(err[outside, j])))
                note += f"; off scale: up to {peak:.3g} {unit} at t < {edge:g} s"
            ax_e.set_title(note, fontsize=8, loc="left", pad=2)
        ax_e.set_ylabel(f"W - W_hat [{_WRENCH_UNITS[j]}]", fontsize=8)
        for a in (ax, ax_e):
            a.grid(True, alpha=0.3)
        if j % 3 == 2:
            ax_e.set_xlabel("time t [s]")
        else:
            ax_e.tick_params(labelbottom=False)
    handles: list[Artist] = [
        Line2D([], [], color="black", lw=1.6, label="true W"),
        Line2D([], [], color="tab:orange", lw=1.0, ls="--", label="estimate W_hat"),
        Line2D([], [], color="tab:purple", lw=0.9, label="estimation error W - W_hat"),
    ]
    if res.settle_time > t[0]:
        handles.append(_settle_patch(res.settle_time))
    fig.legend(handles=handles, loc="outside lower center", ncols=len(handles), fontsize=9)
    fig.suptitle(
        f"Fig. 1  Lumped disturbance: true vs NDOB estimate ({_label(res.controller)}, "
        f"scenario {res.scenario})"
    )
    return fig


def fig_disturbance(res: SimResult, path: str | Path) -> Path:
    """Write :func:`disturbance_figure` of ``res`` to the PNG ``path``; returns the path."""
    return _save(disturbance_figure(res), path)


# ------------------------------------------------------------------------------ Fig. 2


def _path_length(eta_r: Array) -> Array:
    """Distance travelled along the reference path at each sample, m."""
    steps = np.linalg.norm(np.diff(eta_r[:, :3], axis=0), axis=1)
    return np.concatenate([[0.0], np.cumsum(steps)])


def trajectory_figure(results: Mapping[str, SimResult]) -> Figure:
    """Letter Fig. 2: 3-D path of the reference and of each run, and the errors along it.

    Left: NED axes in m, the depth axis inverted so that down is down on the page. Right:
    position error norm ``|p - p_r|`` (m) and attitude error norm (deg) against the
    distance along the reference path (m; against time when the reference stands still at
    some sample), log scale (exact zeros left out), the part before ``settle_time`` shaded:
    where runs that lie on the reference at the 3-D scale differ.
    """
    _check_results(results)
    fig = Figure(figsize=(15, 7.5), layout="constrained")
    grid = fig.add_gridspec(2, 2, width_ratios=[1.25, 1.0])
    ax = fig.add_subplot(grid[:, 0], projection="3d")
    first = next(iter(results.values()))
    r = first.eta_r
    ax.plot(r[:, 0], r[:, 1], r[:, 2], color="black", lw=1.6, ls="--", label="reference")
    for i, (kind, res) in enumerate(results.items()):
        e = res.eta
        ax.plot(e[:, 0], e[:, 1], e[:, 2], color=_color(kind, i), lw=1.2, label=_label(kind))
    ax.scatter([r[0, 0]], [r[0, 1]], [r[0, 2]], color="black", marker="o", s=25, label="start")
    ax.set_xlabel("x (north) [m]")
    ax.set_ylabel("y (east) [m]")
    ax.set_zlabel("z (depth, down) [m]")
    ax.invert_zaxis()
    ax.set_title("3-D path")
    ax_p = fig.add_subplot(grid[0, 1])
    ax_a = fig.add_subplot(grid[1, 1], sharex=ax_p)
    drawn: dict[Axes, list[Array]] = {ax_p: [], ax_a: []}
    s_first = _path_length(first.eta_r)
    # distance along the path where the reference always moves; else (a station, a hold
    # before or after a move) time, where a hold would collapse to one point
    along = bool(np.all(np.diff(s_first) > 0.0))
    for i, (kind, res) in enumerate(results.items()):
        s = _path_length(res.eta_r) if along else res.t
        e = res.error()
        pos = np.linalg.norm(e[:, :3], axis=1)
        att = np.degrees(np.linalg.norm(e[:, 3:], axis=1))
        for a, y in ((ax_p, pos), (ax_a, att)):
            a.plot(s, np.ma.masked_less_equal(y, 0.0), color=_color(kind, i), lw=1.0,
                   label=_label(kind))  # fmt: skip
            drawn[a].append(y)
    s_settle = float(np.interp(first.settle_time, first.t, s_first)) if along else (
        first.settle_time
    )
    for a in (ax_p, ax_a):
        _log_scale(a, drawn[a])
        a.grid(True, which="major", alpha=0.3)
        _shade_settle(a, 0.0, s_settle)
    ax_p.set_ylabel("|p - p_r| [m]")
    ax_p.set_title("Errors along the path" if along else "Errors")
    ax_p.tick_params(labelbottom=False)
    ax_a.set_ylabel("attitude error norm [deg]")
    ax_a.set_xlabel("distance along the reference path [m]" if along else "time t [s]")
    handles, _ = ax.get_legend_handles_labels()
    if s_settle > 0.0:
        handles.append(_settle_patch(first.settle_time))
    fig.legend(handles=handles, loc="outside lower center", ncols=len(handles), fontsize=9)
    fig.suptitle(f"Fig. 2  3-D trajectory tracking (scenario {first.scenario})")
    return fig


def fig_trajectory_3d(results: Mapping[str, SimResult], path: str | Path) -> Path:
    """Write :func:`trajectory_figure` of ``results`` to the PNG ``path``; returns the path."""
    return _save(trajectory_figure(results), path)


# ------------------------------------------------------------------------------ Fig. 3


def _limits_of(
    res: SimResult, thrust_min: ArrayLike | None, thrust_max: ArrayLike | None
) -> tuple[Array, Array] | None:
    """Per-thruster limits (n,) x 2: the arguments, else ``res.meta``, else the bundled
    vehicle named in ``res.meta["vehicle"]``; ``None`` when none of these is known."""
    n = res.thrust.shape[1]
    lo: ArrayLike | None = thrust_min if thrust_min is not None else res.meta.get("thrust_min")
    hi: ArrayLike | None = thrust_max if thrust_max is not None else res.meta.get("thrust_max")
    if lo is None or hi is None:
        name = res.meta.get("vehicle")
        if not isinstance(name, str) or name not in list_vehicles():
            return None
        veh = load_vehicle(name)
        lo = veh.thrust_min if lo is None else lo
        hi = veh.thrust_max if hi is None else hi
    lo_a = np.broadcast_to(np.asarray(lo, dtype=np.float64), (n,))
    hi_a = np.broadcast_to(np.asarray(hi, dtype=np.float64), (n,))
    return lo_a, hi_a


def _limit_text(lo: Array, hi: Array) -> str:
    if np.all(lo == lo[0]) and np.all(hi == hi[0]) and lo[0] == -hi[0]:
        return f"+-{hi[0]:.4g} N"
    return f"{lo.min():.4g} .. {hi.max():.4g} N"


def thrust_figure(
    results: Mapping[str, SimResult],
    *,
    thrust_limits: bool | None = None,
    thrust_min: ArrayLike | None = None,
    thrust_max: ArrayLike | None = None,
) -> Figure:
    """Letter Fig. 3: thrust of every thruster (T1..Tn, N), one panel per controller.

    Every panel draws the thrust limits (dashed lines) and says whether the run had them on.
    The limits are ``thrust_min``/``thrust_max`` (N, one number or one per thruster), else
    ``res.meta["thrust_min"/"thrust_max"]``, else those of the bundled vehicle named in
    ``res.meta["vehicle"]``. On/off is ``thrust_limits`` (the scenario's key), else
    ``res.meta["thrust_limits"]``, else read from the run: a command beyond a limit means
    off (the allocator never exceeds them when on), a saturated sample means on; when
    neither shows, the note gives the peak against the limits only.
    """
    _check_results(results)
    n_rows = len(results)
    fig = Figure(figsize=(11, 2.9 * n_rows + 0.9), layout="constrained")
    axes = np.atleast_1d(fig.subplots(n_rows, 1, sharex=True, squeeze=False)[:, 0])
    first = next(iter(results.values()))
    notes: list[str] = []
    for ax, (kind, res) in zip(axes, results.items(), strict=True):
        t = res.t_steps
        for i in range(res.thrust.shape[1]):
            ax.plot(t, res.thrust[:, i], lw=0.8, label=f"T{i + 1}")
        peak = float(np.max(np.abs(res.thrust))) if res.thrust.size else 0.0
        limits = _limits_of(res, thrust_min, thrust_max)
        on = thrust_limits if thrust_limits is not None else res.meta.get("thrust_limits")
        if limits is None:
            note = f"peak {_si(peak, 'N')}; thrust limits unknown (not drawn)"
        else:
            lo, hi = limits
            for y in sorted({*lo.tolist(), *hi.tolist()}):
                ax.axhline(y, color=_LIMIT_COLOR, ls=(0, (5, 3)), lw=1.1, zorder=3,
                           gid="thrust_limit")  # fmt: skip
            beyond = bool(np.any(res.thrust > hi * (1 + 1e-9)) or
                          np.any(res.thrust < lo * (1 + 1e-9)))  # fmt: skip
            if on is None and beyond:
                on = False
            elif on is None and np.any(res.sat_mask):
                on = True
            rating = _limit_text(lo, hi)
            ratio = peak / float(np.max(np.maximum(-lo, hi)))
            if on is False:
                note = (f"thrust limits OFF (thrust_limits = false): peak {_si(peak, 'N')}"
                        f" = {ratio:.3g} x the {rating} limits (dashed)")  # fmt: skip
            elif on is True:
                sat = 100.0 * float(np.mean(res.sat_mask != 0)) if res.sat_mask.size else 0.0
                note = (f"thrust limits on: {rating} (dashed); a thruster at a limit in "
                        f"{sat:.3g} % of the samples")  # fmt: skip
            else:
                note = f"peak {_si(peak, 'N')}, within the {rating} limits (dashed)"
        notes.append(note)
        ax.text(0.005, 0.97, note, transform=ax.transAxes, fontsize=8, va="top",
                bbox=_NOTE_BOX, zorder=5)  # fmt: skip
        ax.set_title(_label(kind), fontsize=10)
        ax.set_ylabel("thrust [N]")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="center left", bbox_to_anchor=(1.0, 0.5), fontsize=8)
    axes[-1].set_xlabel("time t [s]")
    title = f"Fig. 3  Thruster commands (scenario {first.scenario})"
    if any("OFF" in n for n in notes):
        title += "; thrust limits off, as in the letter"
    fig.suptitle(title)
    return fig


def fig_thrust(
    results: Mapping[str, SimResult],
    path: str | Path,
    *,
    thrust_limits: bool | None = None,
    thrust_min: ArrayLike | None = None,
    thrust_max: ArrayLike | None = None,
) -> Path:
    """Write :func:`thrust_figure` of ``results`` to the PNG ``path``; returns the path."""
    fig = thrust_figure(
        results, thrust_limits=thrust_limits, thrust_min=thrust_min, thrust_max=thrust_max
    )
    return _save(fig, path)


# ----------------------------------------------------------------------- tracking errors


def errors_figure(results: Mapping[str, SimResult]) -> Figure:
    """Tracking error |eta - eta_r| per axis (m, rad) against time, all controllers.

    Log scale, because the controllers differ by orders of magnitude; exact zeros (a run
    starting on the reference) are left out of the log plot rather than clipped. The
    samples before ``settle_time`` (outside the Table 1 window) are shaded; one legend,
    below the axes.
    """
    _check_results(results)
    fig = Figure(figsize=(11, 8.5), layout="constrained")
    axes = fig.subplots(3, 2, sharex=True)
    first = next(iter(results.values()))
    for j in range(6):
        ax = axes[j % 3, j // 3]
        errs = []
        for i, (kind, res) in enumerate(results.items()):
            err = np.abs(res.error()[:, j])
            ax.plot(res.t, np.ma.masked_less_equal(err, 0.0), color=_color(kind, i), lw=1.0,
                    label=_label(kind))
            errs.append(err)
        _shade_settle(ax, float(first.t[0]), first.settle_time)
        _log_scale(ax, errs)
        ax.set_title(f"e_{AXIS_LABELS[j]}", fontsize=10)
        ax.set_ylabel(f"|e_{AXIS_LABELS[j]}| [{UNITS[j]}]")
        ax.grid(True, which="major", alpha=0.3)
        if j % 3 == 2:
            ax.set_xlabel("time t [s]")
    handles: list[Artist] = [Line2D([], [], color=_color(k, i), lw=1.0, label=_label(k))
                             for i, k in enumerate(results)]  # fmt: skip
    if first.settle_time > first.t[0]:
        handles.append(_settle_patch(first.settle_time))
    fig.legend(handles=handles, loc="outside lower center", ncols=len(handles), fontsize=9)
    window = (f"; Table 1 window t >= {first.settle_time:g} s"
              if first.settle_time > first.t[0] else "")  # fmt: skip
    fig.suptitle(f"Tracking error per axis (scenario {first.scenario}{window})")
    return fig


def fig_errors(results: Mapping[str, SimResult], path: str | Path) -> Path:
    """Write :func:`errors_figure` of ``results`` to the PNG ``path``; returns the path."""
    return _save(errors_figure(results), path)
