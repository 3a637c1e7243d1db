"""Figures of simulated runs (the letter's Figs. 1-3 and a tracking-error plot).

Every function draws on its own :class:`matplotlib.figure.Figure` rendered by the Agg
backend (no pyplot, no global state, works without a display), writes a PNG and returns
its path. ``results`` arguments map controller kinds ("dob-mpc", ...) to
:class:`~msvctl.sim.SimResult`; controllers are drawn in that order with fixed colours.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.ticker import NullLocator

from msvctl.letter import AXIS_LABELS, CONTROLLER_LABELS, UNITS
from msvctl.sim import SimResult

__all__ = ["DPI", "fig_disturbance", "fig_errors", "fig_thrust", "fig_trajectory_3d"]

#: Resolution of the written PNGs, dots per inch.
DPI = 120

_COLORS = {"dob-mpc": "tab:blue", "i-mpc": "tab:red", "dob-smc": "tab:green"}
_FALLBACK = ("tab:purple", "tab:orange", "tab:brown", "tab:pink", "tab:olive", "tab:cyan")
_WRENCH = ("X (surge force)", "Y (sway force)", "Z (heave force)",
           "K (roll moment)", "M (pitch moment)", "N (yaw moment)")
_WRENCH_UNITS = ("N", "N", "N", "N m", "N m", "N m")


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


def fig_disturbance(res: SimResult, path: str | Path) -> Path:
    """Letter Fig. 1: NDOB estimate W_hat against the plant's true lumped disturbance W.

    Six panels (forces X, Y, Z in N on the left, moments K, M, N in N m on the right)
    over the controller instants of ``res``.
    """
    t = res.t_steps
    fig = Figure(figsize=(11, 8), layout="constrained")
    axes = fig.subplots(3, 2, sharex=True)
    for j in range(6):
        ax = axes[j % 3, j // 3]
        ax.plot(t, res.w_true[:, j], color="black", lw=1.6, label="true W")
        ax.plot(t, res.w_hat[:, j], color="tab:orange", lw=1.0, ls="--", label="estimate W_hat")
        ax.set_title(_WRENCH[j], fontsize=10)
        ax.set_ylabel(f"{_WRENCH[j][0]} [{_WRENCH_UNITS[j]}]")
        ax.grid(True, alpha=0.3)
        if j % 3 == 2:
            ax.set_xlabel("time t [s]")
    axes[0, 0].legend(loc="best", fontsize=9)
    fig.suptitle(
        f"Fig. 1  Lumped disturbance: true vs NDOB estimate ({_label(res.controller)}, "
        f"scenario {res.scenario})"
    )
    return _save(fig, path)


def fig_trajectory_3d(results: Mapping[str, SimResult], path: str | Path) -> Path:
    """Letter Fig. 2: 3-D path of the reference and of each controller's run.

    NED axes in m; the depth axis is inverted so that down is down on the page.
    """
    _check_results(results)
    fig = Figure(figsize=(9, 7.5), layout="constrained")
    ax = fig.add_subplot(projection="3d")
    first = next(iter(results.values()))
    r = first.eta_r
    ax.plot(r[:, 0], r[:, 1], r[:, 2], color="black", lw=2.4, ls="--", label="reference")
    for i, (kind, res) in enumerate(results.items()):
        e = res.eta
        ax.plot(e[:, 0], e[:, 1], e[:, 2], color=_color(kind, i), lw=1.2, label=_label(kind))
    ax.scatter([r[0, 0]], [r[0, 1]], [r[0, 2]], color="black", marker="o", s=25, label="start")
    ax.set_xlabel("x (north) [m]")
    ax.set_ylabel("y (east) [m]")
    ax.set_zlabel("z (depth, down) [m]")
    ax.invert_zaxis()
    ax.legend(loc="upper left", fontsize=9)
    ax.set_title(f"Fig. 2  3-D trajectory tracking (scenario {first.scenario})")
    return _save(fig, path)


def fig_thrust(results: Mapping[str, SimResult], path: str | Path) -> Path:
    """Letter Fig. 3: thrust of every thruster (T1..Tn, N), one panel per controller."""
    _check_results(results)
    n_rows = len(results)
    fig = Figure(figsize=(11, 2.9 * n_rows + 0.6), layout="constrained")
    axes = np.atleast_1d(fig.subplots(n_rows, 1, sharex=True, squeeze=False)[:, 0])
    for ax, (kind, res) in zip(axes, results.items(), strict=True):
        t = res.t_steps
        for i in range(res.thrust.shape[1]):
            ax.plot(t, res.thrust[:, i], lw=0.8, label=f"T{i + 1}")
        ax.set_title(_label(kind), fontsize=10)
        ax.set_ylabel("thrust [N]")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="center left", bbox_to_anchor=(1.0, 0.5), fontsize=8)
    axes[-1].set_xlabel("time t [s]")
    first = next(iter(results.values()))
    fig.suptitle(f"Fig. 3  Thruster commands (scenario {first.scenario})")
    return _save(fig, path)


def fig_errors(results: Mapping[str, SimResult], path: str | Path) -> Path:
    """Tracking error |eta - eta_r| per axis (m, rad) against time, all controllers.

    Log scale, because the controllers differ by orders of magnitude; exact zeros (a run
    starting on the reference) are left out of the log plot rather than clipped.
    """
    _check_results(results)
    fig = Figure(figsize=(11, 8), layout="constrained")
    axes = fig.subplots(3, 2, sharex=True)
    for j in range(6):
        ax = axes[j % 3, j // 3]
        for i, (kind, res) in enumerate(results.items()):
            err = np.abs(res.error()[:, j])
            ax.plot(res.t, np.ma.masked_less_equal(err, 0.0), color=_color(kind, i), lw=1.0,
                    label=_label(kind))
        ax.set_yscale("log")
        ax.yaxis.set_minor_locator(NullLocator())  # decades only: readable, and fast to lay out
        ax.set_title(f"e_{AXIS_LABELS[j]}", fontsize=10)
        ax.set_ylabel(f"|e_{AXIS_LABELS[j]}| [{UNITS[j]}]")
        ax.grid(True, which="major", alpha=0.3)
        if j % 3 == 2:
            ax.set_xlabel("time t [s]")
    axes[0, 0].legend(loc="best", fontsize=9)
    first = next(iter(results.values()))
    fig.suptitle(f"Tracking error per axis (scenario {first.scenario})")
    return _save(fig, path)
