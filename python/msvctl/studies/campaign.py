"""Monte-Carlo campaigns: many runs of one scenario over drawn uncertainty, on all cores or Dask.

Run ``i`` of a campaign with seed ``S`` gets its own seed, ``seed_i``: the first 64-bit word
of ``numpy.random.SeedSequence(S).spawn(N)[i]`` (that child is
``SeedSequence(S, spawn_key=(i,))``, so it does not depend on ``N``). From ``seed_i`` alone,
and the scenario's ``[campaign]`` table (:class:`msvctl.scenario.scenario.CampaignSettings`), the
run's scenario is drawn (:func:`run_scenario`):

- **parameter uncertainty** (``uncertainty = "random"``, the default): every group of
  ``groups`` of the plant scaled by ``1 + percent/100 * U(-1, 1)``, i.e. ``[uncertainty]``
  mode "random" with seed ``seed_i``; ``uncertainty = "coefficients"``: each coefficient
  on its own (:class:`CoefficientDraw`: every diagonal added-mass and every damping
  coefficient, the mass, a gain and a tilt per thruster, a CG offset), the controller
  keeping the nominal model; ``uncertainty = "scenario"`` keeps the scenario's own
  ``[uncertainty]`` (its seed replaced by ``seed_i`` in mode "random"). With ``trim =
  true`` the buoyancy is drawn with the mass (B / W stays nominal); a campaign that draws
  the mass with ``thrust_limits = true`` and no trim is refused (:func:`check_settings`);
- **the disturbance** (``disturbance = "redraw"``): explicit harmonics keep their
  frequencies and amplitudes and get new phases, uniform in [0, 2 pi); harmonics drawn from
  ranges and Gauss-Markov entries get a new seed; constants stay; ``"fixed"`` keeps every
  entry as written;
- **an initial offset**: ``x y z`` of the scenario's initial pose moved by
  ``position_offset * U(-1, 1)`` each, ``phi theta psi`` by ``attitude_offset * U(-1, 1)``
  (velocities as the scenario's ``[initial]``);
- with ``[sensors]``: the **sensor noise** with a new seed; with ``[[events]]``: each
  **fault time** moved by ``fault_time_jitter * U(-1, 1)`` (kept in [0, duration - dt]).

The offsets, phases and fault times come from ``default_rng(SeedSequence(seed_i,
spawn_key=(1,)))``, the parameter scales from ``default_rng(seed_i)`` (as
:meth:`msvctl.scenario.scenario.Uncertainty.scales`), the seeds of disturbance entry ``j``
and of the sensors from ``SeedSequence(seed_i, spawn_key=(2, j))`` and ``(3,)``. Each run then goes
through :func:`msvctl.simulate` once per controller. A run whose plant diverges
(:class:`~msvctl.sim.loop.SimulationError`), whose controller cannot be built
(:class:`~msvctl.errors.ControllerError`) or whose metrics are not finite is a row with
that status and the message; it never ends the campaign. A run that finished but lost the
vehicle by the scenario's ``[checks]`` (:func:`msvctl.sim.checks.lost_vehicle`) has the status
``lost``: counted apart, kept out of the percentiles of the ``ok`` runs, listed first in
``summary.md``. ``summary.md`` and ``summary.json`` give, per axis, the share of draws in
which each controller is best and in which the letter's ordering (Table 1) holds, with
Wilson score intervals (:func:`ordering_stats`).

Runs execute in local worker processes (:class:`concurrent.futures.ProcessPoolExecutor`,
in chunks; the scenario is sent once per worker and only the metrics row comes back) or on
a Dask ``distributed`` cluster (the optional extra ``msvctl[dask]``). The table,
``runs.csv``, is sorted by run index with fixed number formats, so it is byte-identical for
any number of workers and on Dask. See ``docs/campaign.md``.
"""

from __future__ import annotations

import concurrent.futures as cf
import csv
import dataclasses
import functools
import hashlib
import io
import itertools
import json
import math
import os
import pickle
import statistics
import sys
import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any, TextIO

import numpy as np

from msvctl._progress import Progress
from msvctl.control.controller import KINDS
from msvctl.control.factory import PYTHON_KINDS
from msvctl.errors import ConfigError, ControllerError
from msvctl.model.vehicle import Vehicle
from msvctl.scenario.scenario import (
    CampaignSettings,
    InitialCondition,
    Scenario,
    Uncertainty,
    load_scenario,
    parse_campaign,
)
from msvctl.sim.checks import lost_vehicle
from msvctl.sim.loop import SimResult, SimulationError, simulate

__all__ = [
    "METRICS",
    "PERCENTILES",
    "STATUSES",
    "CampaignResult",
    "CoefficientDraw",
    "EtaProgress",
    "campaign",
    "check_settings",
    "format_value",
    "letter_order",
    "ordering_markdown",
    "ordering_stats",
    "replay",
    "run_row",
    "run_scenario",
    "run_seed",
    "status_markdown",
    "summary_json",
    "summary_markdown",
    "wilson_interval",
    "write_campaign",
]

_AXES = ("x", "y", "z", "phi", "theta", "psi")

#: Metric columns per controller (``<controller>_<metric>`` in ``runs.csv``), with units:
#: RMS error per axis and the overall RMS / max of the position and attitude error norms
#: (as in :meth:`msvctl.sim.loop.SimResult.metrics`), thrust rate, saturated fraction and the
#: steps the controller refused.
METRICS: dict[str, str] = {
    **{f"rms_{a}": ("m" if j < 3 else "rad") for j, a in enumerate(_AXES)},
    "position_rms": "m",
    "position_max": "m",
    "attitude_rms": "rad",
    "attitude_max": "rad",
    "thrust_rate": "N/s",
    "saturation": "fraction",
    "error_steps": "steps",
}

#: Percentiles in ``summary.md`` (and the maximum).
PERCENTILES = (5.0, 50.0, 95.0)

#: Statuses of a run of one controller, the lost runs first (as summary.md shows them).
STATUSES = ("lost", "ok", "diverged", "nonfinite", "error")

#: Statuses of a run that finished (its metrics are finite; worst runs are chosen there).
_RAN = ("ok", "lost")

# Sub-streams of a run's seed (see the module docstring).
_STREAM_DRAWS = 1
_STREAM_DISTURBANCE = 2
_STREAM_SENSORS = 3
_STREAM_COEFFICIENTS = 4

_CONNECT_TIMEOUT = "10s"  # --scheduler: give up on an address that does not answer
_FLOAT_FMT = ".12g"  # every float in runs.csv: deterministic, round-trips the value to 1e-12


def run_seed(campaign_seed: int, index: int) -> int:
    """Seed of run ``index`` of a campaign with ``campaign_seed`` (module docstring)."""
    _check_seed(campaign_seed, "seed")
    if isinstance(index, bool) or not isinstance(index, int) or index < 0:
        raise ValueError(f"index: must be an integer >= 0, got {index!r}")
    child = np.random.SeedSequence(campaign_seed, spawn_key=(index,))
    return int(child.generate_state(1, np.uint64)[0])


def _sub_seed(seed: int, *key: int) -> int:
    return int(np.random.SeedSequence(seed, spawn_key=key).generate_state(1, np.uint64)[0])


def _check_seed(seed: Any, name: str) -> None:
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ValueError(f"{name}: must be an integer >= 0, got {seed!r}")


def _settings(
    sc: Scenario, overrides: CampaignSettings | Mapping[str, Any] | None
) -> CampaignSettings:
    if overrides is None:
        return sc.campaign
    if isinstance(overrides, CampaignSettings):
        return overrides
    return parse_campaign(dict(overrides), base=sc.campaign)


@functools.lru_cache(maxsize=1)
def _statistics_defaults() -> dict[str, Any]:
    """The ``[statistics]`` table of ``msvctl/campaign_defaults.toml``."""
    import tomllib
    from importlib import resources

    text = resources.files("msvctl").joinpath("campaign_defaults.toml").read_text("utf-8")
    return dict(tomllib.loads(text)["statistics"])


# ---------------------------------------------------------------------------------------
# The plant of a run: per-coefficient draws, trim, and the refusal of a net weight
# ---------------------------------------------------------------------------------------


def _tilted(u: np.ndarray, angle: float, azimuth: float) -> np.ndarray:
    """``u`` rotated by ``angle`` (rad) about the axis ``cos(az) e1 + sin(az) e2``,
    perpendicular to ``u`` (:meth:`CoefficientDraw.apply` defines e1, e2)."""
    n = u / np.linalg.norm(u)
    k = int(np.argmin(np.abs(n)))  # the body axis least aligned with u
    e1 = np.cross(n, np.eye(3)[k])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(n, e1)
    a = math.cos(azimuth) * e1 + math.sin(azimuth) * e2
    # Rodrigues with a perpendicular to u: u cos + (a x u) sin (the a (a.u) term is 0)
    return np.asarray(u * math.cos(angle) + np.cross(a, u) * math.sin(angle), dtype=float)


@dataclasses.dataclass(frozen=True)
class CoefficientDraw:
    """One run's plant in ``uncertainty = "coefficients"``: each factor drawn on its own.

    Attributes (factors multiply the nominal value; thrusters in vehicle order):
        mass: m and I_g (the inertia of the same mass distribution).
        added_mass: (6,) factor s_j of each diagonal coefficient of M_A; the whole matrix
            becomes S M_A S with S = diag(sqrt(s)), so M_A[j, j] times s_j exactly and
            symmetry and definiteness kept.
        d_lin, d_quad: (6,) factors of each linear and quadratic damping coefficient.
        thruster_gain: (n,) delivered / commanded thrust (:attr:`Vehicle.thruster_gain`).
        tilt: (n,) deg, the angle between thruster i's nominal and true thrust axis.
        tilt_azimuth: (n,) rad, the direction of the tilt: the axis is rotated about
            ``cos(az) e1 + sin(az) e2``, with ``e1 = u x e_k / |u x e_k|`` (``e_k`` the
            body axis least aligned with the unit axis u) and ``e2 = u x e1``.
        cg_offset: (3,) m, added to r_g (body axes).
    """

    mass: float
    added_mass: tuple[float, ...]
    d_lin: tuple[float, ...]
    d_quad: tuple[float, ...]
    thruster_gain: tuple[float, ...]
    tilt: tuple[float, ...]
    tilt_azimuth: tuple[float, ...]
    cg_offset: tuple[float, float, float]

    def apply(self, veh: Vehicle) -> Vehicle:
        """``veh`` with this draw (the buoyancy is the caller's: see ``trim``)."""
        root = np.sqrt(np.asarray(self.added_mass))
        dirs = np.array(
            [
                _tilted(u, math.radians(a), az)
                for u, a, az in zip(veh.thruster_dir, self.tilt, self.tilt_azimuth, strict=True)
            ]
        )
        return dataclasses.replace(
            veh,
            mass=veh.mass * self.mass,
            inertia_cg=veh.inertia_cg * self.mass,
            weight=veh.weight * self.mass,
            added_mass=veh.added_mass * np.outer(root, root),
            d_lin=veh.d_lin * np.asarray(self.d_lin),
            d_quad=veh.d_quad * np.asarray(self.d_quad),
            thruster_dir=dirs,
            thruster_gain=veh.thruster_gain * np.asarray(self.thruster_gain),
            r_g=veh.r_g + np.asarray(self.cg_offset),
        )

    def columns(self, names: Sequence[str]) -> dict[str, float]:
        """The draw as ``runs.csv`` columns (``names``: the thrusters')."""
        out = {"scale_mass": self.mass}
        for key in ("added_mass", "d_lin", "d_quad"):
            for a, x in zip(_AXES, getattr(self, key), strict=True):
                out[f"scale_{key}_{a}"] = x
        for key, col in (("thruster_gain", "gain"), ("tilt", "tilt"),
                         ("tilt_azimuth", "tilt_azimuth")):  # fmt: skip
            for name, x in zip(names, getattr(self, key), strict=True):
                out[f"{col}_{name}"] = x
        for a, x in zip("xyz", self.cg_offset, strict=True):
            out[f"cg_offset_{a}"] = x
        return out


def _coefficient_columns(names: Sequence[str]) -> list[str]:
    n = len(names)
    zero = CoefficientDraw(1.0, (1.0,) * 6, (1.0,) * 6, (1.0,) * 6, (1.0,) * n, (0.0,) * n,
                           (0.0,) * n, (0.0, 0.0, 0.0))  # fmt: skip
    return list(zero.columns(names))


def _draw_coefficients(seed: int, st: CampaignSettings, n: int) -> CoefficientDraw:
    """The per-coefficient draw of the run with ``seed``: every factor is drawn whatever
    its spread (a spread of 0 gives 1), so the streams do not shift with the settings."""
    rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(_STREAM_COEFFICIENTS,)))
    u = rng.uniform(-1.0, 1.0, 1 + 18 + n + 3)
    tilt = rng.uniform(0.0, 1.0, n)
    az = rng.uniform(0.0, 2.0 * math.pi, n)

    def factors(x: np.ndarray, percent: float) -> tuple[float, ...]:
        return tuple(float(1.0 + percent / 100.0 * v) for v in x)

    return CoefficientDraw(
        mass=factors(u[:1], st.mass_percent)[0],
        added_mass=factors(u[1:7], st.added_mass_percent),
        d_lin=factors(u[7:13], st.damping_percent),
        d_quad=factors(u[13:19], st.damping_percent),
        thruster_gain=factors(u[19 : 19 + n], st.thruster_gain_percent),
        tilt=tuple(float(st.misalignment * t) for t in tilt),
        tilt_azimuth=tuple(float(a) for a in az),
        cg_offset=tuple(float(c * v) for c, v in zip(st.cg_offset, u[19 + n :], strict=True)),  # type: ignore[arg-type]
    )


@dataclasses.dataclass(frozen=True)
class _RunUncertainty(Uncertainty):
    """A run's ``[uncertainty]`` with what the campaign adds: the trim and the
    per-coefficient draw. It is the plant's cache key in :mod:`msvctl.sim` (hashable,
    equal only to itself), so a run's plant is never another run's."""

    trim: bool = False
    draw: CoefficientDraw | None = None

    def apply(self, nominal: Vehicle, veh: Vehicle) -> Vehicle:
        """The plant ``veh`` (groups applied) with the draw and the trim."""
        if self.draw is not None:
            veh = self.draw.apply(veh)
        if self.trim:  # the ballast set for the vehicle as it is: B / W as nominal
            veh = dataclasses.replace(veh, buoyancy=veh.weight * nominal.buoyancy / nominal.weight)
        return veh


def _vertical_capacity(veh: Vehicle) -> float:
    """N: the largest upward force (-z) the thrusters can give within their limits."""
    u = veh.thruster_dir / np.linalg.norm(veh.thruster_dir, axis=1, keepdims=True)
    bz = u[:, 2]
    return float(np.sum(np.maximum(-bz * veh.thrust_max, -bz * veh.thrust_min)))


def check_settings(sc: Scenario, settings: CampaignSettings) -> None:
    """Refuse a campaign that draws the mass with thrust limits on and no trim.

    A mass drawn with the buoyancy left nominal is a net weight of up to
    ``percent/100 x W``; against thrust limits that can be more than every thruster
    together lifts, and the vehicle is lost whatever the controller does (the campaign
    would measure the ballast, not the controller). ``trim = true`` draws the buoyancy
    with the mass (the vehicle trimmed neutral, B / W as nominal).

    Raises:
        ConfigError: naming the field that draws the mass (``campaign.groups``,
            ``campaign.mass_percent`` or ``uncertainty.groups``) and the reason.
    """
    if not sc.thrust_limits or settings.trim:
        return
    if settings.uncertainty == "random" and "mass" in settings.groups:
        field, percent = "campaign.groups", settings.percent
    elif settings.uncertainty == "coefficients":
        field, percent = "campaign.mass_percent", settings.mass_percent
    elif (
        settings.uncertainty == "scenario"
        and sc.uncertainty.mode == "random"
        and "mass" in sc.uncertainty.groups
    ):
        field, percent = "uncertainty.groups", float(sc.uncertainty.percent or 0.0)
    else:
        return
    if percent <= 0.0:
        return
    veh = sc.nominal_vehicle()
    raise ConfigError(
        field,
        f"draws the mass (+-{percent:g} %) while thrust_limits = true and trim = false: "
        f"with the buoyancy nominal that is a net weight of up to "
        f"{percent / 100.0 * veh.weight / 1e3:.1f} kN against {_vertical_capacity(veh) / 1e3:.1f}"
        " kN of vertical thrust, and the vehicle is lost whatever the controller does. "
        "Set trim = true (the buoyancy drawn with the mass: the vehicle trimmed neutral, "
        "as before a dive), or do not draw the mass"
        + (' (groups without "mass")' if field == "campaign.groups" else " (0 %)"),
    )


# ---------------------------------------------------------------------------------------
# Statistics: best controller, the letter's ordering, Wilson intervals
# ---------------------------------------------------------------------------------------


def wilson_interval(k: int, n: int, confidence: float | None = None) -> tuple[float, float]:
    """Wilson score interval of a share ``k / n`` at two-sided ``confidence``.

    With z the normal quantile of ``1 - (1 - confidence) / 2`` and p = k / n:
    ``(p + z^2 / 2n  -+  z sqrt(p (1 - p) / n + z^2 / 4n^2)) / (1 + z^2 / n)``
    (Wilson 1927). ``confidence`` defaults to ``[statistics] confidence`` of
    ``msvctl/campaign_defaults.toml``. ``n = 0`` gives (0, 1): nothing is known.
    """
    if confidence is None:
        confidence = float(_statistics_defaults()["confidence"])
    if not 0.0 < confidence < 1.0:
        raise ValueError(f"confidence: must be in (0, 1), got {confidence!r}")
    if isinstance(n, bool) or not isinstance(n, int) or n < 0:
        raise ValueError(f"n: must be an integer >= 0, got {n!r}")
    if isinstance(k, bool) or not isinstance(k, int) or not 0 <= k <= n:
        raise ValueError(f"k: must be an integer in [0, n = {n}], got {k!r}")
    if n == 0:
        return 0.0, 1.0
    z = statistics.NormalDist().inv_cdf(1.0 - (1.0 - confidence) / 2.0)
    p = k / n
    den = 1.0 + z * z / n
    mid = (p + z * z / (2.0 * n)) / den
    half = z * math.sqrt(p * (1.0 - p) / n + z * z / (4.0 * n * n)) / den
    # the ends at k = 0 and k = n are exactly 0 and 1 (mid = half there); no rounding
    return (0.0 if k == 0 else mid - half), (1.0 if k == n else mid + half)


def letter_order(controllers: Sequence[str]) -> dict[str, tuple[str, ...]]:
    """Per axis (x ... psi), the letter's Table 1 order of ``controllers`` (best first),
    read from :data:`msvctl.studies.letter.TABLE1`; only the kinds the letter has."""
    from msvctl.studies.letter import TABLE1

    kinds = [k for k in controllers if k in TABLE1]
    return {a: tuple(sorted(kinds, key=lambda k: TABLE1[k][j])) for j, a in enumerate(_AXES)}


def _rank_key(row: Mapping[str, Any], kind: str, axis: str) -> tuple[int, float]:
    """Sort key of ``kind`` on ``axis`` in ``row``: a run that kept the vehicle before one
    that lost it, both before one that did not finish; then the RMS error."""
    status = row[f"{kind}_status"]
    if status not in _RAN:
        return 2, math.inf
    return (0 if status == "ok" else 1), float(row[f"{kind}_rms_{axis}"])


def _share(k: int, n: int, confidence: float) -> dict[str, Any]:
    lo, hi = wilson_interval(k, n, confidence)
    return {"count": k, "runs": n, "share": k / n if n else 0.0, "low": lo, "high": hi}


def ordering_stats(
    rows: Sequence[Mapping[str, Any]],
    controllers: Sequence[str],
    confidence: float | None = None,
) -> dict[str, Any]:
    """Per axis: the share of draws in which each controller is best, and in which the
    letter's order of the controllers holds, each with its Wilson interval.

    In each draw the controllers are ranked by :func:`_rank_key` (a run that kept the
    vehicle ranks before a lost one, a lost one before one that did not finish; then the
    RMS error of the axis). "Best" is a strict first (a tie: no one); the order "holds"
    when the ranks follow the letter's Table 1 strictly. ``"all"``: on every axis at once.
    """
    stats = _statistics_defaults()
    conf = float(stats["confidence"]) if confidence is None else confidence
    n = len(rows)
    order = letter_order(controllers)
    best: dict[str, dict[str, Any]] = {}
    holds: dict[str, dict[str, Any]] = {}
    every = [True] * n
    for a in _AXES:
        wins = dict.fromkeys(controllers, 0)
        ok = 0
        for i, r in enumerate(rows):
            keys = {k: _rank_key(r, k, a) for k in controllers}
            low = min(keys.values())
            first = [k for k, v in keys.items() if v == low]
            if len(first) == 1:
                wins[first[0]] += 1
            seq = [keys[k] for k in order[a]]
            good = all(x < y for x, y in itertools.pairwise(seq))
            ok += good
            every[i] = every[i] and good
        best[a] = {k: _share(c, n, conf) for k, c in wins.items()}
        holds[a] = {**_share(ok, n, conf), "order": list(order[a])}
    holds["all"] = {**_share(sum(every), n, conf), "order": list(order[_AXES[0]])}
    majority = float(stats["majority"])
    for h in holds.values():
        h["verdict"] = (
            "holds" if h["low"] > majority else "fails" if h["high"] < majority else "undecided"
        )
    return {
        "confidence": conf,
        "majority": majority,
        "runs": n,
        "best": best,
        "ordering": holds if len(order[_AXES[0]]) >= 2 else {},
    }


def _pct(x: float) -> str:
    return f"{100.0 * x:.1f}"


def ordering_markdown(stats: Mapping[str, Any]) -> str:
    """The two tables of :func:`ordering_stats` in Markdown (summary.md, docs/campaign.md)."""
    from msvctl.studies.letter import CONTROLLER_LABELS

    conf = f"{100.0 * stats['confidence']:g} %"
    kinds = list(next(iter(stats["best"].values())))
    label = [CONTROLLER_LABELS.get(k, k) for k in kinds]
    lines = [
        f"Best controller per axis: share of the {stats['runs']} draws, % [{conf} Wilson interval]",
        "",
        "| axis | " + " | ".join(label) + " |",
        "|---|" + "---|" * len(kinds),
    ]
    for a, per in stats["best"].items():
        cells = [f"{_pct(v['share'])} [{_pct(v['low'])}, {_pct(v['high'])}]" for v in per.values()]
        lines.append(f"| {a} | " + " | ".join(cells) + " |")
    if stats["ordering"]:
        order = " < ".join(CONTROLLER_LABELS.get(k, k) for k in stats["ordering"]["all"]["order"])
        lines += [
            "",
            f"The letter's ordering (Table 1: {order}, RMS error): share of the draws in which "
            f"it holds, % [{conf} Wilson interval]; it holds on an axis when the interval is "
            f"above {_pct(stats['majority'])} %, fails when below",
            "",
            "| axis | holds in | verdict |",
            "|---|---|---|",
        ]
        for a, h in stats["ordering"].items():
            name = "all six at once" if a == "all" else a
            lines.append(
                f"| {name} | {h['count']} of {h['runs']}: {_pct(h['share'])} "
                f"[{_pct(h['low'])}, {_pct(h['high'])}] | {h['verdict']} |"
            )
    return "\n".join(lines) + "\n"


# ---------------------------------------------------------------------------------------
# One run: its scenario, its row
# ---------------------------------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class _RunScenario(Scenario):
    """A run's scenario: the same as a :class:`Scenario`, with the nominal vehicle loaded
    once per worker instead of once per simulation."""

    nominal: Vehicle | None = dataclasses.field(default=None, repr=False, compare=False)

    def nominal_vehicle(self) -> Vehicle:
        """The nominal vehicle (what the controller knows), loaded once."""
        return self.nominal if self.nominal is not None else super().nominal_vehicle()

    def plant_vehicle(self, nominal: Vehicle, seed: int | None = None) -> Vehicle:
        """The run's plant: the groups of ``[uncertainty]``, then the campaign's
        per-coefficient draw and trim (:class:`_RunUncertainty`)."""
        veh = super().plant_vehicle(nominal, seed)
        if isinstance(self.uncertainty, _RunUncertainty):
            veh = self.uncertainty.apply(nominal, veh)
        return veh


class _Plan:
    """What every run of a campaign shares: built once per worker."""

    def __init__(
        self,
        sc: Scenario,
        settings: CampaignSettings,
        controllers: tuple[str, ...],
        campaign_seed: int,
    ) -> None:
        check_settings(sc, settings)
        fields = {f.name: getattr(sc, f.name) for f in dataclasses.fields(Scenario)}
        self.scenario = _RunScenario(**fields, nominal=sc.nominal_vehicle())
        self.settings = settings
        self.thrusters = self.scenario.nominal_vehicle().thruster_names
        self.controllers = controllers
        self.campaign_seed = campaign_seed
        eta0, nu0 = sc.initial_state()
        self.eta0, self.nu0 = np.array(eta0, dtype=float), np.array(nu0, dtype=float)
        self.coefficients = settings.uncertainty == "coefficients"
        if settings.uncertainty == "random":
            self.uncertainty: Uncertainty | None = Uncertainty(
                mode="random", percent=settings.percent, seed=0, groups=settings.groups
            )
        elif self.coefficients:
            self.uncertainty = None  # no groups: the coefficients are drawn (draw())
        elif sc.uncertainty.mode == "random":
            self.uncertainty = sc.uncertainty
        else:
            self.uncertainty = None  # the scenario's fixed uncertainty, the same in every run
        self.scale_groups = self.uncertainty.groups if self.uncertainty is not None else ()
        # explicit harmonic entries: (entry index, number of harmonics)
        self.phased: list[tuple[int, int]] = []
        self.reseeded: list[int] = []
        if settings.disturbance == "redraw":
            for j, d in enumerate(sc.disturbance_config):
                kind = d.get("type")
                if kind == "harmonic" and "omegas" in d:
                    self.phased.append((j, len(d["omegas"])))
                elif kind in ("harmonic", "gauss_markov"):
                    self.reseeded.append(j)
        self.columns = self._columns()

    def _columns(self) -> list[str]:
        cols = ["index", "seed", "status"]
        cols += [f"scale_{g}" for g in self.scale_groups]
        if self.coefficients:
            cols += _coefficient_columns(self.thrusters)
        cols += [f"offset_{a}" for a in _AXES]
        cols += [f"phase_d{j}_{i}" for j, n in self.phased for i in range(n)]
        cols += [f"fault_time_{e}" for e in range(len(self.scenario.events))]
        for kind in self.controllers:
            cols.append(f"{kind}_status")
            cols += [f"{kind}_{m}" for m in METRICS]
            cols.append(f"{kind}_message")
        return cols

    def draw(self, seed: int) -> tuple[Scenario, dict[str, Any]]:
        """The scenario of the run with ``seed`` and its draws (the table's columns)."""
        sc, st = self.scenario, self.settings
        draws: dict[str, Any] = {}
        changes: dict[str, Any] = {}
        if self.uncertainty is not None:
            unc = dataclasses.replace(self.uncertainty, seed=seed)
            changes["uncertainty"] = unc
            for g, s in unc.scales().items():
                draws[f"scale_{g}"] = s
        coef = None
        if self.coefficients:
            coef = _draw_coefficients(seed, st, len(self.thrusters))
            draws.update(coef.columns(self.thrusters))
            changes["uncertainty"] = Uncertainty(mode="none")
        if coef is not None or st.trim:
            base = changes.get("uncertainty", sc.uncertainty)
            fields = {f.name: getattr(base, f.name) for f in dataclasses.fields(Uncertainty)}
            changes["uncertainty"] = _RunUncertainty(**fields, trim=st.trim, draw=coef)
        rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(_STREAM_DRAWS,)))
        u = rng.uniform(-1.0, 1.0, 6)
        offset = np.concatenate([st.position_offset * u[:3], st.attitude_offset * u[3:]])
        for a, x in zip(_AXES, offset, strict=True):
            draws[f"offset_{a}"] = float(x)
        changes["initial"] = InitialCondition(
            mode="given",
            eta=tuple(float(x) for x in self.eta0 + offset),
            nu=tuple(float(x) for x in self.nu0),
        )
        if self.phased or self.reseeded:
            cfgs = [dict(d) for d in sc.disturbance_config]
            for j, n in self.phased:
                phases = rng.uniform(0.0, 2.0 * math.pi, n)
                cfgs[j]["phases"] = [float(p) for p in phases]
                for i, p in enumerate(phases):
                    draws[f"phase_d{j}_{i}"] = float(p)
            for j in self.reseeded:
                cfgs[j]["seed"] = _sub_seed(seed, _STREAM_DISTURBANCE, j)
            changes["disturbance_config"] = tuple(cfgs)
        if sc.events:
            last = sc.duration - sc.dt
            events = []
            for e, ev in enumerate(sc.events):
                t = ev.time + st.fault_time_jitter * float(rng.uniform(-1.0, 1.0))
                t = min(max(t, 0.0), last)
                draws[f"fault_time_{e}"] = t
                events.append(dataclasses.replace(ev, time=t))
            changes["events"] = tuple(events)
        if sc.sensors is not None:
            changes["sensors"] = dataclasses.replace(
                sc.sensors, seed=_sub_seed(seed, _STREAM_SENSORS)
            )
        return dataclasses.replace(sc, **changes), draws

    def row(self, index: int) -> dict[str, Any]:
        """Run ``index`` with every controller: its row of the table."""
        seed = run_seed(self.campaign_seed, index)
        sc, draws = self.draw(seed)
        row: dict[str, Any] = {"index": index, "seed": seed, **draws}
        worst = "ok"
        for kind in self.controllers:
            status, message, values = _run_metrics(sc, kind)
            row[f"{kind}_status"], row[f"{kind}_message"] = status, message
            for m in METRICS:
                row[f"{kind}_{m}"] = values.get(m)
            if worst == "ok" and status != "ok":
                worst = status
        row["status"] = worst
        return row


def _run_metrics(sc: Scenario, kind: str) -> tuple[str, str, dict[str, float]]:
    """(status, message, metric values) of one simulation; never raises for a bad run."""
    try:
        res = simulate(sc, kind)
    except SimulationError as exc:
        return "diverged", str(exc), {}
    except (ControllerError, ConfigError) as exc:  # e.g. a drawn plant the C code refuses
        return "error", str(exc), {}
    try:
        m = res.metrics()
        values = _metric_values(m)
    except (ValueError, FloatingPointError) as exc:
        return "nonfinite", str(exc), {}
    bad = [m for m, v in values.items() if not math.isfinite(v)]
    if bad:
        return "nonfinite", "non-finite " + ", ".join(bad), values
    why = lost_vehicle(res, sc.checks, m)  # [checks] of the scenario
    if why is not None:
        return "lost", why, values
    return "ok", "", values


def _metric_values(m: Mapping[str, Any]) -> dict[str, float]:
    out = {f"rms_{a}": float(x) for a, x in zip(_AXES, m["rms_error"], strict=True)}
    out["position_rms"] = float(m["position_error_rms"])
    out["position_max"] = float(m["position_error_max"])
    out["attitude_rms"] = float(m["attitude_error_rms"])
    out["attitude_max"] = float(m["attitude_error_max"])
    out["thrust_rate"] = float(m["thrust_rate"])
    out["saturation"] = float(m.get("saturation_fraction", 0.0))
    out["error_steps"] = float(m["error_steps"])
    return out


def run_scenario(
    scenario: Scenario | str | os.PathLike[str],
    seed: int,
    settings: CampaignSettings | Mapping[str, Any] | None = None,
) -> tuple[Scenario, dict[str, float]]:
    """The scenario that a campaign run with run seed ``seed`` simulates, and its draws.

    ``seed`` is the ``seed`` column of ``runs.csv`` (:func:`run_seed`); ``settings``
    overrides the scenario's ``[campaign]`` table (a mapping of its keys, validated, or a
    :class:`~msvctl.scenario.scenario.CampaignSettings`). ``msvctl.simulate(run_scenario(...)[0],
    kind)`` replays the run.
    """
    sc = scenario if isinstance(scenario, Scenario) else load_scenario(scenario)
    _check_seed(seed, "seed")
    return _Plan(sc, _settings(sc, settings), (), 0).draw(seed)


def run_row(
    scenario: Scenario | str | os.PathLike[str],
    index: int,
    *,
    seed: int = 0,
    controllers: Sequence[str] = ("dob-mpc",),
    settings: CampaignSettings | Mapping[str, Any] | None = None,
) -> dict[str, Any]:
    """Row ``index`` of the campaign with ``seed``, computed alone (values, not text)."""
    sc = scenario if isinstance(scenario, Scenario) else load_scenario(scenario)
    _check_seed(seed, "seed")
    plan = _Plan(sc, _settings(sc, settings), _check_controllers(controllers), seed)
    return plan.row(index)


def replay(
    scenario: Scenario | str | os.PathLike[str],
    index: int,
    *,
    seed: int = 0,
    controller: str = "dob-mpc",
    settings: CampaignSettings | Mapping[str, Any] | None = None,
) -> SimResult:
    """Simulate run ``index`` of the campaign with ``seed`` again, with every log.

    Raises :class:`~msvctl.sim.loop.SimulationError` if that run diverges.
    """
    sc = scenario if isinstance(scenario, Scenario) else load_scenario(scenario)
    (kind,) = _check_controllers([controller])
    sc_i, _ = run_scenario(sc, run_seed(seed, index), settings)
    return simulate(sc_i, kind)


def _check_controllers(controllers: Sequence[str]) -> tuple[str, ...]:
    if isinstance(controllers, str):
        controllers = [controllers]
    out = tuple(controllers)
    if not out:
        raise ValueError("controllers: need at least one")
    known = (*KINDS, *PYTHON_KINDS)  # whatever simulate() runs
    for k in out:
        if k not in known:
            raise ValueError(f"controllers: unknown kind {k!r}; known: {', '.join(known)}")
    if len(set(out)) != len(out):
        raise ValueError("controllers: repeated kind")
    return out


# ---------------------------------------------------------------------------------------
# Workers
# ---------------------------------------------------------------------------------------

# One plan per worker process: the payload arrives once (initializer, or a Dask scatter)
# and is kept here, keyed by its digest, so that each chunk sends only run indices.
_WORKER_PLANS: dict[str, _Plan] = {}


def _plan_from(payload: bytes, token: str) -> _Plan:
    plan = _WORKER_PLANS.get(token)
    if plan is None:
        sc, settings, controllers, seed = pickle.loads(payload)
        plan = _Plan(sc, settings, controllers, seed)
        _WORKER_PLANS.clear()
        _WORKER_PLANS[token] = plan
    return plan


def _init_worker(payload: bytes, token: str) -> None:
    _plan_from(payload, token)


def _run_chunk(token: str, indices: Sequence[int]) -> list[dict[str, Any]]:
    plan = _WORKER_PLANS[token]
    return [plan.row(i) for i in indices]


def _run_chunk_dask(payload: bytes, token: str, indices: Sequence[int]) -> list[dict[str, Any]]:
    return [_plan_from(payload, token).row(i) for i in indices]


def _chunks(n: int, workers: int, chunk_size: int | None) -> list[list[int]]:
    if chunk_size is None:
        # about 16 chunks per worker (load balance, progress), at most 50 runs each
        chunk_size = max(1, min(50, math.ceil(n / (16 * workers))))
    return [list(range(i, min(n, i + chunk_size))) for i in range(0, n, chunk_size)]


def _dask_client(dask_local: int | None, scheduler: str | None) -> tuple[Any, Any]:
    try:
        import logging

        from distributed import Client, LocalCluster
    except ImportError:  # pragma: no cover - depends on the environment
        raise ConfigError(
            "--dask-local" if dask_local is not None else "--scheduler",
            "needs Dask distributed: pip install 'msvctl[dask]'",
        ) from None
    if scheduler is not None:
        return Client(scheduler, timeout=_CONNECT_TIMEOUT), None
    cluster = LocalCluster(
        n_workers=dask_local,
        threads_per_worker=1,
        processes=True,
        dashboard_address=None,
        silence_logs=logging.ERROR,
    )
    return Client(cluster), cluster


# ---------------------------------------------------------------------------------------
# The campaign
# ---------------------------------------------------------------------------------------


@dataclasses.dataclass
class CampaignResult:
    """A finished campaign: ``rows`` (sorted by index) with ``columns``, and its settings."""

    scenario: Scenario
    settings: CampaignSettings
    controllers: tuple[str, ...]
    seed: int
    runs: int
    columns: list[str]
    rows: list[dict[str, Any]]
    backend: str
    wall_time: float
    files: dict[str, Path] = dataclasses.field(default_factory=dict)

    def csv_text(self) -> str:
        """``runs.csv``: header and one line per run, fixed formats (byte-identical)."""
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(self.columns)
        for r in self.rows:
            w.writerow([format_value(r.get(c)) for c in self.columns])
        return buf.getvalue()

    def values(self, controller: str, metric: str) -> np.ndarray:
        """``metric`` of ``controller`` over the runs with status "ok"."""
        return np.array(
            [r[f"{controller}_{metric}"] for r in self.rows if r[f"{controller}_status"] == "ok"],
            dtype=float,
        )

    def status_counts(self, controller: str) -> dict[str, int]:
        """Runs per status of ``controller``."""
        out = dict.fromkeys(STATUSES, 0)
        for r in self.rows:
            out[r[f"{controller}_status"]] += 1
        return out

    def worst(self, controller: str, metric: str = "position_rms") -> dict[str, Any] | None:
        """The row with the largest ``metric`` among the runs of ``controller`` that ran
        (status ``ok`` or ``lost``: a lost run is the one to replay)."""
        ran = [r for r in self.rows if r[f"{controller}_status"] in _RAN]
        return max(ran, key=lambda r: (r[f"{controller}_{metric}"], -r["index"])) if ran else None

    def lost(self) -> list[dict[str, Any]]:
        """The rows in which some controller lost the vehicle, by index."""
        return [r for r in self.rows if any(r[f"{k}_status"] == "lost" for k in self.controllers)]

    def ordering(self) -> dict[str, Any]:
        """:func:`ordering_stats` of this campaign's rows and controllers."""
        return ordering_stats(self.rows, self.controllers)


def format_value(v: Any) -> str:
    """A value as ``runs.csv`` writes it: floats with 12 significant digits, integers
    exactly, ``None`` as an empty field."""
    if v is None:
        return ""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    if isinstance(v, (float, np.floating)):
        x = float(v)
        if x.is_integer() and abs(x) < 1e15:
            return str(int(x))
        return format(x, _FLOAT_FMT)
    return str(v)


def campaign(
    scenario: Scenario | str | os.PathLike[str],
    runs: int,
    *,
    seed: int = 0,
    controllers: Sequence[str] = ("dob-mpc",),
    workers: int | None = None,
    dask_local: int | None = None,
    scheduler: str | None = None,
    settings: CampaignSettings | Mapping[str, Any] | None = None,
    out: str | os.PathLike[str] | None = None,
    progress: Callable[[int, int], None] | None = None,
    chunk_size: int | None = None,
) -> CampaignResult:
    """Run a Monte-Carlo campaign of ``runs`` runs of ``scenario`` (module docstring).

    Args:
        scenario: a :class:`~msvctl.scenario.scenario.Scenario` or a name / path for
            :func:`~msvctl.scenario.scenario.load_scenario`.
        runs: number of runs N (>= 1).
        seed: the campaign seed (>= 0); it and N fix the whole table.
        controllers: the kinds simulated in every run (same draws for each).
        workers: local worker processes (default ``os.cpu_count()``; 1 = in this process).
        dask_local: start a Dask ``LocalCluster`` with this many workers instead.
        scheduler: connect to the Dask scheduler at this address instead.
        settings: overrides of the scenario's ``[campaign]`` table (its keys, validated).
        out: if given, write ``runs.csv``, ``summary.md``, plots and the worst runs there
            (:func:`write_campaign`).
        progress: called with (runs done, runs) as chunks finish.
        chunk_size: runs per task (default: about 16 tasks per worker, at most 50 runs).

    Raises:
        ValueError, ConfigError: bad arguments (the message names the argument).
    """
    sc = scenario if isinstance(scenario, Scenario) else load_scenario(scenario)
    if isinstance(runs, bool) or not isinstance(runs, int) or runs < 1:
        raise ValueError(f"runs: must be an integer >= 1, got {runs!r}")
    _check_seed(seed, "seed")
    kinds = _check_controllers(controllers)
    cfg = _settings(sc, settings)
    if dask_local is not None and scheduler is not None:
        raise ValueError("dask_local, scheduler: give one or neither")
    if dask_local is not None and (
        isinstance(dask_local, bool) or not isinstance(dask_local, int) or dask_local < 1
    ):
        raise ValueError(f"dask_local: must be an integer >= 1, got {dask_local!r}")
    if workers is None:
        workers = os.cpu_count() or 1
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ValueError(f"workers: must be an integer >= 1, got {workers!r}")
    if chunk_size is not None and (not isinstance(chunk_size, int) or chunk_size < 1):
        raise ValueError(f"chunk_size: must be an integer >= 1, got {chunk_size!r}")
    payload = pickle.dumps((sc, cfg, kinds, seed))
    token = hashlib.sha256(payload).hexdigest()
    t0 = time.perf_counter()
    rows: list[dict[str, Any]] = []
    done = 0

    def collect(chunk: list[dict[str, Any]]) -> None:
        nonlocal done
        rows.extend(chunk)
        done += len(chunk)
        if progress is not None:
            progress(done, runs)

    if progress is not None:
        progress(0, runs)
    if dask_local is not None or scheduler is not None:
        n_workers = dask_local if dask_local is not None else 1
        client, cluster = _dask_client(dask_local, scheduler)
        try:
            if scheduler is not None:
                n_workers = max(1, len(client.scheduler_info().get("workers", {})))
            from distributed import as_completed

            data = client.scatter(payload, broadcast=True)
            futures = [
                client.submit(_run_chunk_dask, data, token, c, pure=False)
                for c in _chunks(runs, n_workers, chunk_size)
            ]
            for fut in as_completed(futures):
                collect(fut.result())
        finally:
            client.close()
            if cluster is not None:
                cluster.close()
        backend = (
            f"Dask LocalCluster, {dask_local} workers"
            if dask_local is not None
            else f"Dask scheduler {scheduler}"
        )
    elif workers == 1:
        plan = _Plan(sc, cfg, kinds, seed)
        for c in _chunks(runs, 1, chunk_size):
            collect([plan.row(i) for i in c])
        backend = "1 process (in the caller)"
    else:
        pool = cf.ProcessPoolExecutor(
            max_workers=workers, initializer=_init_worker, initargs=(payload, token)
        )
        try:
            futs = [pool.submit(_run_chunk, token, c) for c in _chunks(runs, workers, chunk_size)]
            for fut in cf.as_completed(futs):
                collect(fut.result())
        except BaseException:
            pool.shutdown(wait=False, cancel_futures=True)  # Ctrl-C or a bug: stop at once
            raise
        pool.shutdown()
        backend = f"{workers} local worker processes"
    rows.sort(key=lambda r: r["index"])
    columns = _Plan(sc, cfg, kinds, seed).columns
    result = CampaignResult(
        scenario=sc,
        settings=cfg,
        controllers=kinds,
        seed=seed,
        runs=runs,
        columns=columns,
        rows=rows,
        backend=backend,
        wall_time=time.perf_counter() - t0,
    )
    if out is not None:
        write_campaign(result, out)
    return result


# ---------------------------------------------------------------------------------------
# Output
# ---------------------------------------------------------------------------------------


def write_campaign(result: CampaignResult, out: str | os.PathLike[str]) -> dict[str, Path]:
    """Write ``runs.csv``, ``summary.md``, ``summary.json``, the plots and the worst runs.

    The worst run of each controller (largest position RMS among the runs that ran) is
    simulated again here and saved as ``worst_<controller>.npz``
    (:meth:`~msvctl.sim.loop.SimResult.save`); ``replay.json`` lists, per controller, its
    index, run seed, campaign seed, scenario and the command that replays it.
    """
    d = Path(out)
    d.mkdir(parents=True, exist_ok=True)
    files: dict[str, Path] = {}
    p = d / "runs.csv"
    p.write_text(result.csv_text(), encoding="utf-8")
    files["runs_csv"] = p
    replays: dict[str, Any] = {}
    for kind in result.controllers:
        w = result.worst(kind)
        if w is None:
            continue
        res = replay(
            result.scenario, w["index"], seed=result.seed, controller=kind,
            settings=result.settings,
        )  # fmt: skip
        files[f"worst_{kind}"] = res.save(d / f"worst_{kind}.npz")
        replays[kind] = {
            "index": w["index"],
            "run_seed": w["seed"],
            "campaign_seed": result.seed,
            "status": w[f"{kind}_status"],
            "position_rms": w[f"{kind}_position_rms"],
            "replayed_position_rms": float(res.metrics()["position_error_rms"]),
            "scenario": result.scenario.source or result.scenario.name,
            "controller": kind,
            "settings": dataclasses.asdict(result.settings),
            "file": files[f"worst_{kind}"].name,
            "command": _replay_command(result, kind, w["index"]),
        }
    p = d / "replay.json"
    p.write_text(json.dumps(replays, indent=2, sort_keys=True) + "\n", encoding="utf-8")
    files["replay_json"] = p
    files.update(_plots(result, d))
    p = d / "summary.json"
    p.write_text(json.dumps(summary_json(result), indent=2) + "\n", encoding="utf-8")
    files["summary_json"] = p
    p = d / "summary.md"
    p.write_text(summary_markdown(result, replays), encoding="utf-8")
    files["summary_md"] = p
    result.files = files
    return files


def _scenario_arg(sc: Scenario) -> str:
    if sc.source is not None and sc.base_dir is not None and Path(sc.source).is_file():
        return str(Path(sc.source))
    return sc.name


def _replay_command(result: CampaignResult, kind: str, index: int) -> str:
    return (
        f"msvctl campaign {_scenario_arg(result.scenario)} --seed {result.seed} "
        f"--replay {index} --controllers {kind} --out <DIR>"
        + "".join(f" --set {k}={_toml_value(v)}" for k, v in _changed(result))
    )


def _changed(result: CampaignResult) -> list[tuple[str, Any]]:
    """The settings that differ from the scenario's own [campaign] table."""
    base = dataclasses.asdict(result.scenario.campaign)
    return [(k, v) for k, v in dataclasses.asdict(result.settings).items() if base[k] != v]


def _toml_value(v: Any) -> str:
    return json.dumps(list(v) if isinstance(v, tuple) else v)


def _checks_text(sc: Scenario) -> str:
    c = sc.checks
    return (
        f"position error RMS > {c.position_rms:g} m, or a thruster at its limit in more than "
        f"{100.0 * c.saturation_fraction:g} % of the samples, after t = {sc.settle_time:g} s"
    )


def _uncertainty_text(result: CampaignResult) -> str:
    sc, cfg = result.scenario, result.settings
    if cfg.uncertainty == "random":
        text = f"random, each of {', '.join(cfg.groups)} times 1 + U(-1, 1) x {cfg.percent:g} %"
    elif cfg.uncertainty == "coefficients":
        cg = ", ".join(f"{x:g}" for x in cfg.cg_offset)
        text = (
            "coefficients, each factor 1 + U(-1, 1) x spread: mass "
            f"{cfg.mass_percent:g} %, each added mass {cfg.added_mass_percent:g} %, each "
            f"linear and quadratic damping {cfg.damping_percent:g} %, each thruster's gain "
            f"{cfg.thruster_gain_percent:g} %; each thrust axis tilted U(0, 1) x "
            f"{cfg.misalignment:g} deg; CG moved U(-1, 1) x ({cg}) m; the controller keeps "
            "the nominal model"
        )
    else:
        text = f"scenario ([uncertainty] mode {sc.uncertainty.mode})"
    return text + ("; trimmed (buoyancy drawn with the mass)" if cfg.trim else "")


def status_markdown(statuses: Mapping[str, Mapping[str, int]]) -> list[str]:
    """The status table (runs per status and controller, :data:`STATUSES` order, lost
    first) as Markdown lines; ``statuses`` as ``summary.json`` has it."""
    lines = ["| controller | " + " | ".join(STATUSES) + " |", "|---|" + "---|" * len(STATUSES)]
    for kind, c in statuses.items():
        lines.append(f"| {kind} | " + " | ".join(str(c[s]) for s in STATUSES) + " |")
    return lines


def summary_json(result: CampaignResult) -> dict[str, Any]:
    """``summary.json``: the lost runs first, the statuses, the ordering statistics
    (:func:`ordering_stats`); no timings, so the same campaign gives the same file."""
    return {
        "lost": [
            {
                "index": r["index"],
                "seed": r["seed"],
                "controller": k,
                "message": r[f"{k}_message"],
            }
            for r in result.lost()
            for k in result.controllers
            if r[f"{k}_status"] == "lost"
        ],
        "scenario": result.scenario.name,
        "seed": result.seed,
        "runs": result.runs,
        "controllers": list(result.controllers),
        "settings": dataclasses.asdict(result.settings),
        "statuses": {k: result.status_counts(k) for k in result.controllers},
        "statistics": result.ordering(),
    }


def summary_markdown(result: CampaignResult, replays: Mapping[str, Any] | None = None) -> str:
    """``summary.md``: the lost runs first, then settings, statuses, the best controller
    and the letter's ordering per axis, percentiles of the ``ok`` runs, worst runs."""
    from msvctl._version import __version__

    sc, cfg = result.scenario, result.settings
    lost = result.lost()
    lines = [f"# Campaign: {sc.name}, {result.runs} runs", "", "## Lost runs", ""]
    lines.append(f"A run is lost by the scenario's `[checks]`: {_checks_text(sc)}.")
    lines.append("")
    for kind in result.controllers:
        n = result.status_counts(kind)["lost"]
        lines.append(f"- {kind}: {n} of {result.runs} runs lost the vehicle")
    for r in lost[:50]:
        msgs = "; ".join(
            f"{k}: {r[f'{k}_message']}" for k in result.controllers if r[f"{k}_status"] == "lost"
        )
        lines.append(f"- run {r['index']} (run seed {r['seed']}): {msgs}")
    if len(lost) > 50:
        lines.append(f"- ... and {len(lost) - 50} more (runs.csv, summary.json)")
    lines += [
        "",
        "## Settings",
        "",
        f"- msvctl {__version__}, Python {sys.version.split()[0]}",
        f"- scenario: `{sc.source or sc.name}`",
        f"- campaign seed {result.seed}, runs {result.runs}, controllers "
        + ", ".join(result.controllers),
        f"- executed on {result.backend} in {result.wall_time:.1f} s "
        f"({result.wall_time / result.runs * 1e3:.1f} ms per run)",
        f"- uncertainty: {_uncertainty_text(result)}",
        f"- disturbance: {cfg.disturbance}; initial offset: +-{cfg.position_offset:g} m per "
        f"position axis, +-{cfg.attitude_offset:g} rad per angle"
        + (f"; fault times +-{cfg.fault_time_jitter:g} s" if sc.events else "")
        + ("; sensor noise redrawn" if sc.sensors is not None else ""),
        f"- metrics over t >= {sc.settle_time:g} s (settle_time); percentiles over the runs "
        "with status ok (lost runs apart)",
        "",
        "## Status",
        "",
    ]
    lines += status_markdown({k: result.status_counts(k) for k in result.controllers})
    if len(result.controllers) >= 2:
        lines += ["", "## Best controller and the letter's ordering", ""]
        lines.append(ordering_markdown(result.ordering()).rstrip("\n"))
        lines += [
            "",
            "In each draw the controllers are ranked per axis by RMS error, a run that kept "
            "the vehicle before a lost one, a lost one before one that did not finish.",
        ]
    head = " | ".join(f"p{p:g}" for p in PERCENTILES) + " | max"
    lines += [
        "",
        "## Percentiles (runs with status ok)",
        "",
        f"| controller | metric | unit | {head} |",
        "|---|---|---|" + "---|" * (len(PERCENTILES) + 1),
    ]
    for kind in result.controllers:
        for m, unit in METRICS.items():
            v = result.values(kind, m)
            if v.size == 0:
                cells = ["-"] * (len(PERCENTILES) + 1)
            else:
                q = np.percentile(v, PERCENTILES)
                cells = [f"{x:.4g}" for x in (*q, v.max())]
            lines.append(f"| {kind} | {m} | {unit} | " + " | ".join(cells) + " |")
    lines += ["", "## Worst runs (largest position RMS, lost runs included)", ""]
    if not replays:
        lines.append("- none: no run finished")
    for kind, r in (replays or {}).items():
        lines.append(
            f"- {kind}: run {r['index']} (run seed {r['run_seed']}), status {r['status']}, "
            f"position RMS {r['position_rms']:.4g} m, saved as `{r['file']}`; replay: "
            f"`{r['command']}`"
        )
    bad = [
        r for r in result.rows
        if any(r[f"{k}_status"] not in _RAN for k in result.controllers)
    ]  # fmt: skip
    if bad:
        lines += ["", "## Runs that did not finish", ""]
        for r in bad[:50]:
            msgs = "; ".join(
                f"{k}: {r[f'{k}_status']} ({r[f'{k}_message']})"
                for k in result.controllers
                if r[f"{k}_status"] not in _RAN
            )
            lines.append(f"- run {r['index']} (run seed {r['seed']}): {msgs}")
        if len(bad) > 50:
            lines.append(f"- ... and {len(bad) - 50} more (runs.csv)")
    lines += [
        "",
        "Files: `runs.csv` (one row per run), `summary.json` (lost runs, statuses, the "
        "ordering statistics), `hist.png`, `box.png`, `replay.json`, "
        "`worst_<controller>.npz`.",
        "",
    ]
    return "\n".join(lines)


def _plots(result: CampaignResult, d: Path) -> dict[str, Path]:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from msvctl.studies.letter import CONTROLLER_LABELS
    from msvctl.studies.plots import DPI

    files: dict[str, Path] = {}
    hist_metrics = ("position_rms", "attitude_rms", "position_max")
    fig = Figure(figsize=(4.0 * len(hist_metrics), 3.2), layout="constrained")
    for j, m in enumerate(hist_metrics):
        ax = fig.add_subplot(1, len(hist_metrics), j + 1)
        data = {k: result.values(k, m) for k in result.controllers}
        pos = np.concatenate([v[v > 0.0] for v in data.values()])
        if pos.size:
            # log-spaced bins shared by the controllers: their errors differ by decades
            lo, hi = float(pos.min()), float(pos.max())
            n_bins = min(40, max(5, pos.size // (10 * len(data))))
            bins = np.geomspace(lo, hi * (1.0 + 1e-9) if hi > lo else lo * 2.0, n_bins + 1)
            for kind, v in data.items():
                ax.hist(v[v > 0.0], bins=bins, alpha=0.6, label=CONTROLLER_LABELS.get(kind, kind))
            ax.set_xscale("log")
            ax.legend(fontsize="small")
        ax.set_xlabel(f"{m} ({METRICS[m]})")
        ax.set_ylabel("runs")
    fig.suptitle(f"{result.scenario.name}: {result.runs} runs")
    FigureCanvasAgg(fig)
    files["hist_png"] = d / "hist.png"
    fig.savefig(files["hist_png"], dpi=DPI, format="png")

    fig = Figure(figsize=(10.0, 3.4 * len(result.controllers)), layout="constrained")
    for j, kind in enumerate(result.controllers):
        for half, names in enumerate((_AXES[:3], _AXES[3:])):
            ax = fig.add_subplot(len(result.controllers), 2, 2 * j + half + 1)
            data = [result.values(kind, f"rms_{a}") for a in names]
            if all(x.size for x in data):
                ax.boxplot(data, whis=(5.0, 95.0))
                ax.set_xticks(range(1, 4), [f"e_{a}" for a in names])
            ax.set_yscale("log")
            ax.set_ylabel("RMS error (m)" if half == 0 else "RMS error (rad)")
            ax.set_title(CONTROLLER_LABELS.get(kind, kind), fontsize="medium")
    fig.suptitle(f"{result.scenario.name}: RMS error per axis (whiskers p5-p95)")
    FigureCanvasAgg(fig)
    files["box_png"] = d / "box.png"
    fig.savefig(files["box_png"], dpi=DPI, format="png")
    return files


# ---------------------------------------------------------------------------------------
# Progress with an ETA
# ---------------------------------------------------------------------------------------


class EtaProgress(Progress):
    """:class:`msvctl._progress.Progress` for counted work: ``[label]  45% 450/1000, ETA 12 s``.

    The ETA is the time so far times (runs left / runs done). Redraws at most every
    ``min_interval`` seconds of ``clock`` (and always at 0 and at the end); a stream that
    is not a terminal gets one line per 10 %.
    """

    def __init__(
        self,
        label: str,
        stream: TextIO | None = None,
        enabled: bool = True,
        *,
        min_interval: float = 0.25,
        clock: Callable[[], float] = time.perf_counter,
    ) -> None:
        super().__init__(stream, enabled)
        self.label = label
        self._clock = clock
        self._min_interval = min_interval
        self._t0 = clock()
        self._shown = -math.inf
        self._decile = -1

    def update(self, done: int, total: int) -> None:
        """Show ``done`` of ``total``, with the time left estimated from the rate so far."""
        if not self.enabled:
            return
        now = self._clock()
        if done == 0:
            self._t0 = now
        if done not in (0, total) and now - self._shown < self._min_interval:
            return
        self._shown = now
        pct = round(100.0 * done / total)
        elapsed = now - self._t0
        eta = f"ETA {elapsed * (total - done) / done:.0f} s" if done else "ETA -"
        if done == total:
            eta = f"done in {elapsed:.1f} s"
        text = f"[{self.label}] {pct:3d}% {done}/{total}, {eta}"
        if not self._interactive():
            if done not in (0, total) and 100 * done // total // 10 == self._decile:
                return  # a log file gets a line per 10 %
            self._decile = 100 * done // total // 10
            self.stream.write(text + "\n")
        else:
            self.stream.write("\r" + text + "\x1b[K")
            self._open = True
        self.stream.flush()
