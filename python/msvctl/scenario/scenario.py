"""Simulation scenarios: vehicle, timing, controller settings, reference, disturbance, ...

A scenario is a TOML file (bundled ones live in ``msvctl/scenarios/``; see
:func:`list_scenarios`); **docs/scenarios.md is its reference**: every key with its type,
unit and default, and examples (``tests/test_docs_scenarios.py`` holds the page to this
parser). The top level (``name``, ``vehicle``, ``dt``, ``duration``, ``thrust_limits``, ...)
and the tables ``[controller]``, ``[reference]``, ``[[disturbance]]``, ``[uncertainty]``,
``[initial]``, ``[allocation]``, ``[current]``, ``[thruster_dynamics]``, ``[[events]]``,
``[guidance]``, ``[sensors]``, ``[campaign]``, ``[log]``, ``[checks]`` and ``[nmpc]``. Any
other key is an error naming the field (``controller.Tp``, ``disturbance[0].omegas``,
0-based indices in file order). Scenarios are frozen; :func:`scenario_replace` changes fields and
validates again.
"""

from __future__ import annotations

import copy
import dataclasses
import math
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from msvctl._config import ConfigTable, bundled_names, is_path, read_toml
from msvctl._core import backend
from msvctl.errors import ConfigError
from msvctl.model.dynamics import J_inv
from msvctl.model.vehicle import (
    MAX_THRUSTERS,
    PERTURBATION_GROUPS,
    Vehicle,
    attitude_lengths,
    list_vehicles,
    load_vehicle,
)
from msvctl.scenario.axes import WRENCH_WEIGHT_NAMES, priority_levels, wrench_weight_matrix
from msvctl.scenario.defaults import controller_defaults
from msvctl.scenario.disturbances import Disturbance, make_disturbance
from msvctl.scenario.nav_sensors import NavSensors, parse_nav_sensors
from msvctl.scenario.navigation import NavigatorSettings, parse_navigator
from msvctl.scenario.nmpc_settings import NmpcSettings, parse_nmpc
from msvctl.scenario.references import Reference, make_reference
from msvctl.scenario.sea import (
    Current,
    FaultEvent,
    ThrusterDynamics,
    parse_current,
    parse_events,
    parse_guidance,
    parse_thruster_dynamics,
)
from msvctl.scenario.sensors import SensorConfig, parse_sensors

__all__ = [
    "AllocationSettings",
    "CampaignSettings",
    "Checks",
    "ControllerSettings",
    "InitialCondition",
    "LogSettings",
    "Scenario",
    "Uncertainty",
    "list_scenarios",
    "load_scenario",
    "parse_scenario",
    "run_memory",
    "scenario_replace",
]

Array = NDArray[np.float64]

UNCERTAINTY_MODES = ("none", "scale", "random")
CAMPAIGN_UNCERTAINTY = ("random", "coefficients", "scenario")
CAMPAIGN_DISTURBANCE = ("redraw", "fixed")
INITIAL_MODES = ("reference", "rest", "given")

# Relative tolerance for "duration is a whole number of dt" (round-off of decimal inputs).
_STEP_RTOL = 1e-9


#: Default ``[checks] saturation_fraction``: a thruster at its limit in more than half of
#: the samples means the commanded wrench is mostly not delivered, so the law's error
#: dynamics (which assume B T = tau) no longer describe the loop: the controller is not in
#: control any more, whatever the error is at that moment.
SATURATION_LOST = 0.5

#: Radius of the "stayed within" test of :func:`msvctl.sim.metrics.summarize` ("within
#: 1 m"), m; also the default of ``[checks] position_rms``.
STAY_RADIUS = 1.0


@dataclasses.dataclass(frozen=True)
class LogSettings:
    """The ``[log]`` table: which samples a run keeps and how much memory it may take."""

    every: int = 1  #: keep every k-th controller sample
    memory_limit: float | None = None  #: bytes; None: half the physical memory (if known)


@dataclasses.dataclass(frozen=True)
class Checks:
    """The ``[checks]`` table: when a run counts as having lost the vehicle."""

    position_rms: float = STAY_RADIUS  #: m, position error RMS after settle_time
    saturation_fraction: float = SATURATION_LOST  #: of the samples after settle_time


@dataclasses.dataclass(frozen=True)
class ControllerSettings:
    """The ``[controller]`` table (names as in ``msv_ctrl_config``)."""

    Tp: float
    rc: int
    Q: float
    observer_bandwidth: tuple[float, float, float, float, float, float]
    k_i: float
    integral_limit: float
    c_s: float
    k_s: float
    boundary_layer: float
    pitch_limit: float
    observer_order: int
    pose_filter_gain: tuple[float, float, float, float, float, float]
    velocity_filter_bandwidth: tuple[float, float, float, float, float, float]
    safe_mode: str = "zero"  #: "zero", "hold" or "ramp" (ctrl.h: the safe output)
    safe_hold_time: float = 1.0  #: s, "hold" only
    health_position_error: float = 0.0  #: m, the tracking flag (0 = off)
    health_attitude_error: float = 0.0  #: rad, the tracking flag (0 = off)
    health_saturation_time: float = 0.0  #: s, the saturation flag (0 = off)


@dataclasses.dataclass(frozen=True)
class AllocationSettings:
    """The ``[allocation]`` table (``None``: the C library's default)."""

    #: S: a name ("identity", "acceleration"), 6 per-axis values or a 6 x 6 matrix (rows);
    #: None: "acceleration" with thrust limits, S = I without (Controller's default)
    wrench_weights: str | tuple[float, ...] | tuple[tuple[float, ...], ...] | None = None
    #: m per rad (roll, pitch, yaw): the "acceleration" weighting's lever arms for this
    #: scenario (None: the vehicle file's ``[allocation] attitude_length``)
    attitude_length: tuple[float, float, float] | None = None
    thrust_weights: tuple[float, ...] | None = None
    priorities: tuple[int, ...] | None = None  #: level per axis (0 served first)
    rate_limit: tuple[float, ...] | None = None  #: N/s per thruster
    #: the thrusters' first-order lag the controller knows, s per thruster (0 = none)
    time_constant: tuple[float, ...] | None = None
    lag_gain: float | None = None  #: the largest gain of the lag compensation (>= 1)
    method: str | None = None  #: "optimal", "clip" or "scale"
    #: active-set iterations per step over all allocation levels (0: unbounded); a scenario
    #: file without it gets the C default (MSV_CTRL_STEP_ITER_DEFAULT), priorities or not
    step_iterations: int | None = None


@dataclasses.dataclass(frozen=True)
class Uncertainty:
    """The ``[uncertainty]`` table: how the plant differs from the nominal model."""

    mode: str = "none"
    factor: float | None = None
    percent: float | None = None
    seed: int | None = None
    groups: tuple[str, ...] = PERTURBATION_GROUPS

    def scales(self, seed: int | None = None) -> dict[str, float]:
        """Scale factor per group for :meth:`Vehicle.perturbed`.

        Mode "random" draws ``1 + percent/100 * U(-1, 1)`` per group, in the fixed order of
        :data:`~msvctl.model.vehicle.PERTURBATION_GROUPS`, from ``default_rng(seed)`` (``seed``
        argument, else the table's ``seed``).
        """
        if self.mode == "none":
            return {}
        if self.mode == "scale":
            assert self.factor is not None
            return {g: self.factor for g in self.groups}
        assert self.percent is not None
        s = self.seed if seed is None else seed
        rng = np.random.default_rng(s)
        u = rng.uniform(-1.0, 1.0, len(self.groups))
        return {
            g: 1.0 + self.percent / 100.0 * float(x) for g, x in zip(self.groups, u, strict=True)
        }


def _campaign_defaults() -> dict[str, Any]:
    """The ``[campaign]`` table of the bundled ``campaign_defaults.toml`` (the defaults'
    home, with their sources in docs/campaign.md)."""
    import tomllib
    from importlib import resources

    text = resources.files("msvctl").joinpath("campaign_defaults.toml").read_text("utf-8")
    return dict(tomllib.loads(text)["campaign"])


_CAMPAIGN = _campaign_defaults()


@dataclasses.dataclass(frozen=True)
class CampaignSettings:
    """The ``[campaign]`` table: what each Monte-Carlo run draws (see
    :mod:`msvctl.studies.campaign`).

    The defaults below are the schema's, read from ``msvctl/campaign_defaults.toml``
    (docs/scenarios.md lists them, docs/campaign.md gives their sources); a scenario file
    sets its own in ``[campaign]``, and :func:`msvctl.studies.campaign.campaign` takes
    overrides.
    """

    uncertainty: str = _CAMPAIGN["uncertainty"]
    percent: float = float(_CAMPAIGN["percent"])
    groups: tuple[str, ...] = tuple(_CAMPAIGN["groups"])
    disturbance: str = _CAMPAIGN["disturbance"]
    position_offset: float = float(_CAMPAIGN["position_offset"])
    attitude_offset: float = float(_CAMPAIGN["attitude_offset"])
    fault_time_jitter: float = float(_CAMPAIGN["fault_time_jitter"])
    #: draw the buoyancy with the mass (B / W stays nominal): the vehicle trimmed neutral
    trim: bool = bool(_CAMPAIGN["trim"])
    #: uncertainty = "coefficients": the spread of each factor, %, and the tilt (deg) and
    #: CG offset (m, per body axis) of the plant
    mass_percent: float = float(_CAMPAIGN["mass_percent"])
    added_mass_percent: float = float(_CAMPAIGN["added_mass_percent"])
    damping_percent: float = float(_CAMPAIGN["damping_percent"])
    thruster_gain_percent: float = float(_CAMPAIGN["thruster_gain_percent"])
    misalignment: float = float(_CAMPAIGN["misalignment"])
    cg_offset: tuple[float, float, float] = tuple(float(x) for x in _CAMPAIGN["cg_offset"])  # type: ignore[assignment]


@dataclasses.dataclass(frozen=True)
class InitialCondition:
    """The ``[initial]`` table; ``eta``/``nu`` are set only in mode "given"."""

    mode: str = "reference"
    eta: tuple[float, ...] | None = None
    nu: tuple[float, ...] | None = None


@dataclasses.dataclass(frozen=True)
class Scenario:
    """A validated scenario (docs/scenarios.md describes the file layout).

    ``vehicle`` is a bundled name or an absolute path. ``reference_config`` and
    ``disturbance_config`` are the validated TOML tables (treat as read-only);
    :meth:`reference` and :meth:`disturbance` build the objects.
    """

    name: str
    description: str
    vehicle: str
    dt: float
    duration: float
    plant_substeps: int
    seed: int
    thrust_limits: bool
    settle_time: float
    controller: ControllerSettings
    reference_config: Mapping[str, Any]
    disturbance_config: tuple[Mapping[str, Any], ...]
    uncertainty: Uncertainty
    initial: InitialCondition
    source: str | None = None
    base_dir: Path | None = None
    raw: Mapping[str, Any] = dataclasses.field(default_factory=dict, repr=False, compare=False)
    # the sea (msvctl.scenario.sea and msvctl.scenario.sensors): None / () = absent
    current: Current | None = None
    allocation: AllocationSettings = dataclasses.field(default_factory=AllocationSettings)
    thruster_dynamics: ThrusterDynamics | None = None
    events: tuple[FaultEvent, ...] = ()
    sensors: SensorConfig | None = None
    #: [nav_sensors] and [navigator] (msvctl.scenario.nav_sensors, .navigation): the
    #: onboard navigator's sensors and settings; the controller steps on its estimate
    nav_sensors: NavSensors | None = None
    navigator: NavigatorSettings | None = None
    guidance: str = "track"  #: [guidance] lost_dof: "track" or "release" (msvctl.scenario.sea)
    campaign: CampaignSettings = dataclasses.field(default_factory=CampaignSettings)
    log: LogSettings = dataclasses.field(default_factory=LogSettings)
    checks: Checks = dataclasses.field(default_factory=Checks)
    #: [nmpc]: settings of the online NMPC kinds (msvctl.control.nmpc), defaults merged in
    nmpc: NmpcSettings = dataclasses.field(default_factory=parse_nmpc)

    @property
    def n_steps(self) -> int:
        """Number of controller steps, duration / dt."""
        return round(self.duration / self.dt)

    def reference(self) -> Reference:
        """Build the reference trajectory."""
        return make_reference(self.reference_config, self.base_dir)

    def disturbance(self, seed: int | None = None) -> Disturbance:
        """Build the external disturbance (``seed`` overrides the scenario seed)."""
        return make_disturbance(
            list(self.disturbance_config), self.duration, self.seed if seed is None else seed
        )

    def nominal_vehicle(self) -> Vehicle:
        """Load the nominal vehicle (what the controller knows)."""
        return load_vehicle(self.vehicle)

    def plant_vehicle(self, nominal: Vehicle, seed: int | None = None) -> Vehicle:
        """The plant: ``nominal.perturbed(...)`` per ``[uncertainty]`` (``seed`` for "random")."""
        scales = self.uncertainty.scales(seed)
        return nominal.perturbed(scales) if scales else nominal

    def initial_state(self, reference: Reference | None = None) -> tuple[Array, Array]:
        """Initial ``(eta, nu)`` at t = 0 per ``[initial]`` (builds the reference if not given).

        Mode "reference" uses ``nu = J(eta)^-1 eta_dot_r(0)`` (:func:`msvctl.model.J_inv`,
        regular for every attitude).
        """
        if self.initial.mode == "given":
            assert self.initial.eta is not None and self.initial.nu is not None
            return np.array(self.initial.eta), np.array(self.initial.nu)
        ref = self.reference() if reference is None else reference
        eta, eta_dot, _ = ref.evaluate(0.0)
        if self.initial.mode == "rest":
            return eta, np.zeros(6)
        return eta, J_inv(eta) @ eta_dot


def parse_scenario(
    data: Mapping[str, Any],
    *,
    name: str = "scenario",
    base_dir: Path | None = None,
    source: str | None = None,
) -> Scenario:
    """Validate a parsed TOML document and build the :class:`Scenario`.

    ``name`` is used when the document has no ``name``; ``base_dir`` resolves relative
    paths (vehicle, reference table). Raises :class:`ConfigError` naming the field.
    """
    try:
        return _parse(data, name, base_dir, source)
    except ConfigError as exc:
        if exc.source is None and source is not None:
            raise ConfigError(exc.field, exc.message, source) from None
        raise


def _parse(
    data: Mapping[str, Any], default_name: str, base_dir: Path | None, source: str | None
) -> Scenario:
    raw = copy.deepcopy(dict(data))
    top = ConfigTable(raw, "")
    name = top.string("name", default_name)
    description = top.string("description", "")
    vehicle = top.string("vehicle")
    if is_path(vehicle):
        vpath = Path(vehicle)
        if not vpath.is_absolute() and base_dir is not None:
            vpath = base_dir / vpath
        if not vpath.is_file():
            raise ConfigError("vehicle", f"no such file: {vpath}")
        vehicle = str(vpath.resolve())
    elif vehicle not in list_vehicles():
        raise ConfigError(
            "vehicle", f"unknown vehicle {vehicle!r}; bundled: {', '.join(list_vehicles())}"
        )
    seed = top.integer("seed", 0, minimum=0)
    dt = top.number("dt", positive=True)
    duration = top.number("duration", positive=True)
    if dt > duration:
        raise ConfigError("dt", f"must be <= duration ({duration} s), got {dt}")
    n = duration / dt
    if abs(n - round(n)) > _STEP_RTOL * n:
        raise ConfigError("duration", f"must be a whole number of dt = {dt} s, got {duration}")
    plant_substeps = top.integer("plant_substeps", 10, minimum=1)
    # before anything is built over the run (a Gauss-Markov disturbance is sampled at parse)
    log = _parse_log(top.raw("log", {}), duration, dt, plant_substeps)
    thrust_limits = top.boolean("thrust_limits")
    settle_time = top.number("settle_time", 0.0, nonnegative=True)
    if settle_time >= duration:
        raise ConfigError("settle_time", f"must be < duration ({duration} s), got {settle_time}")

    controller = _parse_controller(top.raw("controller"))

    ref_cfg = top.raw("reference")
    ref = make_reference(ref_cfg, base_dir)
    if ref.time_span is not None:
        lo, hi = ref.time_span
        if lo > 0.0 or hi < duration:
            raise ConfigError(
                "reference.file",
                f"the table covers [{lo}, {hi}] s, the scenario needs [0, {duration}] s",
            )

    dist_cfg = top.raw("disturbance", [])
    make_disturbance(dist_cfg, duration, seed)  # validates every entry

    uncertainty = _parse_uncertainty(top.raw("uncertainty", {}))
    initial = _parse_initial(top.raw("initial", {}))
    sea = _parse_sea(top, vehicle, duration, dt, seed)
    allocation = _parse_allocation(top.raw("allocation", {}), vehicle)
    campaign = parse_campaign(top.raw("campaign", {}))
    checks = _parse_checks(top.raw("checks", {}))
    nmpc = parse_nmpc(top.raw("nmpc", None))
    top.finish()
    return Scenario(
        name=name,
        description=description,
        vehicle=vehicle,
        dt=dt,
        duration=duration,
        plant_substeps=plant_substeps,
        seed=seed,
        thrust_limits=thrust_limits,
        settle_time=settle_time,
        controller=controller,
        reference_config=copy.deepcopy(ref_cfg),
        disturbance_config=tuple(copy.deepcopy(d) for d in dist_cfg),
        uncertainty=uncertainty,
        initial=initial,
        source=source,
        base_dir=base_dir,
        raw=raw,
        allocation=allocation,
        campaign=campaign,
        log=log,
        checks=checks,
        nmpc=nmpc,
        **sea,
    )


# Memory of a run, per controller step, in 8-byte numbers (what msvctl.sim.loop allocates): the
# logs (eta, nu + the reference and its two derivatives, tau, tau_achieved, w_hat, w_true,
# the measurements, the disturbance, the current, two thrust logs and six integer logs) and,
# per plant half-step, the time, the disturbance and the current (6 each) at the RK4 stage
# times, counted twice for the temporaries of their evaluation.
_LOG_NUMBERS = 5 * 6 + 4 * 6 + 12 + 6 + 3 + 6
_FINE_NUMBERS = 2 * (1 + 6 + 6)


def run_memory(n_steps: int, plant_substeps: int, n_thrusters: int = MAX_THRUSTERS) -> int:
    """Bytes a simulation of ``n_steps`` allocates (an upper estimate; see msvctl.sim.loop)."""
    per_step = _LOG_NUMBERS + 2 * n_thrusters + 2 * plant_substeps * _FINE_NUMBERS
    return 8 * per_step * n_steps


def _physical_memory() -> int | None:
    try:
        return int(os.sysconf("SC_PHYS_PAGES")) * int(os.sysconf("SC_PAGE_SIZE"))
    except (AttributeError, ValueError, OSError):  # not POSIX
        return None


def _size_text(n: float) -> str:
    for unit in ("B", "kB", "MB", "GB", "TB"):
        if n < 1000.0 or unit == "TB":
            return f"{n:.3g} {unit}"
        n /= 1000.0
    raise AssertionError  # pragma: no cover


def _parse_log(table: Any, duration: float, dt: float, plant_substeps: int) -> LogSettings:
    n_steps = round(duration / dt)
    c = ConfigTable(table, "log")
    every = c.integer("every", 1, minimum=1)
    if n_steps % every:
        raise ConfigError(
            "log.every", f"must divide the number of steps duration / dt = {n_steps}, got {every}"
        )
    limit: float | None = None
    if c.has("memory_limit"):
        limit = c.number("memory_limit", positive=True)
    c.finish()
    physical = _physical_memory()
    cap = limit if limit is not None else None if physical is None else 0.5 * physical
    need = run_memory(n_steps, plant_substeps)
    if cap is not None and need > cap:
        where = "log.memory_limit" if limit is not None else "half the physical memory"
        raise ConfigError(
            "duration",
            f"{duration:g} s at dt = {dt:g} s is {n_steps} steps, whose arrays need about "
            f"{_size_text(need)}, more than the limit of {_size_text(cap)} ({where}): "
            "shorten the run or raise dt",
        )
    return LogSettings(every=every, memory_limit=limit)


def _parse_checks(table: Any) -> Checks:
    c = ConfigTable(table, "checks")
    out = Checks(
        position_rms=c.number("position_rms", STAY_RADIUS, positive=True),
        saturation_fraction=c.number("saturation_fraction", SATURATION_LOST, positive=True),
    )
    if out.saturation_fraction > 1.0:
        raise ConfigError(
            "checks.saturation_fraction", f"must be <= 1, got {out.saturation_fraction}"
        )
    c.finish()
    return out


def _wrench_weights(v: Any) -> str | tuple[float, ...] | tuple[tuple[float, ...], ...]:
    """``[allocation] wrench_weights``: a name, one number or 6 (per axis, > 0), or a 6 x 6
    symmetric positive-definite matrix (a list of 6 rows), validated as the C library
    does (ConfigError naming the key)."""
    field = "allocation.wrench_weights"
    if isinstance(v, str):
        if v not in WRENCH_WEIGHT_NAMES:
            raise ConfigError(field, f"must be one of {list(WRENCH_WEIGHT_NAMES)}, 6 numbers "
                              f"or a 6 x 6 matrix, got {v!r}")
        return v
    if isinstance(v, bool) or (isinstance(v, list) and any(isinstance(x, bool) for x in v)):
        raise ConfigError(field, f"must be numbers, got {v!r}")
    try:
        S = wrench_weight_matrix(v, field=field)
    except ValueError as exc:
        raise ConfigError(field, str(exc).removeprefix(field).lstrip(": ")) from None
    if isinstance(v, list) and v and isinstance(v[0], list):
        return tuple(tuple(float(x) for x in row) for row in S)
    return tuple(float(x) for x in np.diag(S))


def _parse_allocation(table: Any, vehicle: str) -> AllocationSettings:
    c = ConfigTable(table, "allocation")
    # the thruster count only for the per-thruster keys (most files have no such table)
    per_thruster = any(c.has(k) for k in ("thrust_weights", "rate_limit", "time_constant"))
    n = load_vehicle(vehicle).n_thrusters if per_thruster else 0
    out = AllocationSettings()
    if c.has("wrench_weights"):
        out = dataclasses.replace(out, wrench_weights=_wrench_weights(c.raw("wrench_weights")))
    if c.has("attitude_length"):
        ell = attitude_lengths(c.raw("attitude_length"), "allocation.attitude_length")
        out = dataclasses.replace(out, attitude_length=ell)
    if c.has("thrust_weights"):
        tw = c.array("thrust_weights", (n,), positive=True, scalar_ok=True)
        out = dataclasses.replace(out, thrust_weights=tuple(float(x) for x in tw))
    if c.has("rate_limit"):
        rl = c.array("rate_limit", (n,), nonnegative=True, scalar_ok=True)
        out = dataclasses.replace(out, rate_limit=tuple(float(x) for x in rl))
    if c.has("time_constant"):
        tc = c.array("time_constant", (n,), nonnegative=True, scalar_ok=True)
        out = dataclasses.replace(out, time_constant=tuple(float(x) for x in tc))
    if c.has("lag_gain"):
        g = c.number("lag_gain")
        if not g >= 1.0:
            raise ConfigError("allocation.lag_gain", f"must be >= 1, got {g}")
        out = dataclasses.replace(out, lag_gain=g)
    if c.has("method"):
        out = dataclasses.replace(
            out, method=c.string("method", choices=("optimal", "clip", "scale"))
        )
    if c.has("step_iterations"):
        si = c.integer("step_iterations", minimum=0, maximum=255)
        out = dataclasses.replace(out, step_iterations=si)
    if c.has("priorities"):
        spec = c.raw("priorities")
        if not isinstance(spec, list):
            raise ConfigError("allocation.priorities", f"must be a list of groups, got {spec!r}")
        try:
            levels = priority_levels(spec, "allocation.priorities")
        except ValueError as exc:
            msg = str(exc).removeprefix("allocation.priorities").lstrip(": ")
            raise ConfigError("allocation.priorities", msg) from None
        out = dataclasses.replace(out, priorities=levels)
    levels = out.priorities is not None and len(set(out.priorities)) > 1
    full = isinstance(out.wrench_weights, tuple) and isinstance(out.wrench_weights[0], tuple)
    if levels and (out.wrench_weights == "acceleration" or full):
        raise ConfigError(
            "allocation.wrench_weights",
            "a full (non-diagonal) S mixes the axes and cannot be combined with priorities "
            "(they are per axis): give 6 per-axis weights",
        )
    if out.step_iterations is None:
        # the C library's default step budget (MSV_CTRL_STEP_ITER_DEFAULT, the bounded
        # worst-case step of docs/firmware.md), with or without priorities
        si = int(controller_defaults()["step_iterations"])
        out = dataclasses.replace(out, step_iterations=si)
    c.finish()
    return out


def _parse_sea(top: ConfigTable, vehicle: str, duration: float, dt: float, seed: int) -> Any:
    """The optional tables of msvctl.scenario.sea and msvctl.scenario.sensors (absent: not
    in the result)."""
    out: dict[str, Any] = {}
    if top.has("current"):
        out["current"] = parse_current(top.raw("current"), duration, seed)
    if top.has("sensors"):
        out["sensors"] = parse_sensors(top.raw("sensors"), dt)
    if top.has("nav_sensors") or top.has("navigator"):
        if top.has("sensors"):
            raise ConfigError(
                "sensors", "[sensors] feeds the controller directly; with the onboard "
                "navigator ([navigator]) the sensors are [nav_sensors]")  # fmt: skip
        if not top.has("navigator"):
            raise ConfigError(
                "nav_sensors", "needs a [navigator] table (the onboard navigator they feed; "
                "[navigator] with no keys takes the defaults)")  # fmt: skip
        ns = parse_nav_sensors(top.raw("nav_sensors")) if top.has("nav_sensors") else None
        out["nav_sensors"] = ns
        out["navigator"] = parse_navigator(top.raw("navigator"), ns, dt)
    if top.has("thruster_dynamics") or top.has("events"):
        veh = load_vehicle(vehicle)
        if top.has("thruster_dynamics"):
            out["thruster_dynamics"] = parse_thruster_dynamics(
                top.raw("thruster_dynamics"), veh.n_thrusters
            )
        if top.has("events"):
            out["events"] = parse_events(top.raw("events"), veh.thruster_names, duration)
    if top.has("guidance"):
        out["guidance"] = parse_guidance(top.raw("guidance"))
    return out


def _parse_controller(table: Any) -> ControllerSettings:
    c = ConfigTable(table, "controller")
    rc = c.integer("rc", 0, minimum=0)
    if rc != 0:
        raise ConfigError("controller.rc", f"only r_c = 0 is implemented, got {rc}")
    bw = c.array("observer_bandwidth", (6,), positive=True, scalar_ok=True)
    dflt = controller_defaults()  # the C library's defaults: one home for the numbers
    pitch_limit = c.number("pitch_limit", dflt["pitch_limit"], positive=True)
    if pitch_limit > math.pi / 2.0:
        raise ConfigError("controller.pitch_limit", f"must be <= pi/2 rad, got {pitch_limit}")
    order = c.integer("observer_order", dflt["observer_order"], minimum=1)
    if order not in (1, 2):
        raise ConfigError("controller.observer_order", f"must be 1 or 2, got {order}")
    pose_gain = c.array(
        "pose_filter_gain", (6,), list(dflt["pose_filter_gain"]), nonnegative=True, scalar_ok=True
    )
    vel_bw = c.array(
        "velocity_filter_bandwidth",
        (6,),
        list(dflt["velocity_filter_bandwidth"]),
        nonnegative=True,
        scalar_ok=True,
    )
    out = ControllerSettings(
        Tp=c.number("Tp", positive=True),
        rc=rc,
        Q=c.number("Q", positive=True),
        observer_bandwidth=tuple(float(x) for x in bw),  # type: ignore[arg-type]
        k_i=c.number("k_i", nonnegative=True),
        integral_limit=c.number("integral_limit", positive=True),
        c_s=c.number("c_s", positive=True),
        k_s=c.number("k_s", nonnegative=True),
        boundary_layer=c.number("boundary_layer", dflt["boundary_layer"], nonnegative=True),
        pitch_limit=pitch_limit,
        observer_order=order,
        pose_filter_gain=tuple(float(x) for x in pose_gain),  # type: ignore[arg-type]
        velocity_filter_bandwidth=tuple(float(x) for x in vel_bw),  # type: ignore[arg-type]
        safe_mode=c.string("safe_mode", dflt["safe_mode"], choices=("zero", "hold", "ramp")),
        safe_hold_time=c.number("safe_hold_time", dflt["safe_hold_time"], positive=True),
        health_position_error=c.number(
            "health_position_error", dflt["health_position_error"], nonnegative=True),
        health_attitude_error=c.number(
            "health_attitude_error", dflt["health_attitude_error"], nonnegative=True),
        health_saturation_time=c.number(
            "health_saturation_time", dflt["health_saturation_time"], nonnegative=True),
    )
    c.finish()
    return out


def _parse_uncertainty(table: Any) -> Uncertainty:
    c = ConfigTable(table, "uncertainty")
    mode = c.string("mode", "none", choices=UNCERTAINTY_MODES)
    groups_raw = c.raw("groups", list(PERTURBATION_GROUPS))
    if not isinstance(groups_raw, list) or not all(isinstance(g, str) for g in groups_raw):
        raise ConfigError("uncertainty.groups", f"must be a list of strings, got {groups_raw!r}")
    for g in groups_raw:
        if g not in PERTURBATION_GROUPS:
            raise ConfigError(
                "uncertainty.groups",
                f"unknown group {g!r}; known: {', '.join(PERTURBATION_GROUPS)}",
            )
    if len(set(groups_raw)) != len(groups_raw):
        raise ConfigError("uncertainty.groups", "repeated group")
    groups = tuple(g for g in PERTURBATION_GROUPS if g in groups_raw)  # canonical order
    factor = percent = None
    seed = None
    for key, allowed in (("factor", "scale"), ("percent", "random"), ("seed", "random")):
        if c.has(key) and mode != allowed:
            raise ConfigError(f"uncertainty.{key}", f'only allowed with mode = "{allowed}"')
    if mode == "scale":
        factor = c.number("factor", positive=True)
    elif mode == "random":
        percent = c.number("percent", nonnegative=True)
        if percent >= 100.0:
            raise ConfigError("uncertainty.percent", f"must be < 100, got {percent}")
        seed = c.integer("seed", minimum=0)
    c.finish()
    return Uncertainty(mode=mode, factor=factor, percent=percent, seed=seed, groups=groups)


def parse_campaign(table: Any, base: CampaignSettings | None = None) -> CampaignSettings:
    """Validate a ``[campaign]`` table; keys it lacks come from ``base`` (default: schema).

    Raises :class:`ConfigError` naming the field (``campaign.percent``, ...).
    """
    b = CampaignSettings() if base is None else base
    c = ConfigTable(table, "campaign")
    unc = c.string("uncertainty", b.uncertainty, choices=CAMPAIGN_UNCERTAINTY)
    percent = c.number("percent", b.percent, nonnegative=True)
    if percent >= 100.0:
        raise ConfigError("campaign.percent", f"must be < 100, got {percent}")
    groups_raw = c.raw("groups", list(b.groups))
    if not isinstance(groups_raw, list) or not all(isinstance(g, str) for g in groups_raw):
        raise ConfigError("campaign.groups", f"must be a list of strings, got {groups_raw!r}")
    for g in groups_raw:
        if g not in PERTURBATION_GROUPS:
            raise ConfigError(
                "campaign.groups", f"unknown group {g!r}; known: {', '.join(PERTURBATION_GROUPS)}"
            )
    if len(set(groups_raw)) != len(groups_raw):
        raise ConfigError("campaign.groups", "repeated group")
    dist = c.string("disturbance", b.disturbance, choices=CAMPAIGN_DISTURBANCE)
    pos = c.number("position_offset", b.position_offset, nonnegative=True)
    att = c.number("attitude_offset", b.attitude_offset, nonnegative=True)
    if att >= 0.5:  # keeps the start far from the Euler singularity whatever the reference
        raise ConfigError("campaign.attitude_offset", f"must be < 0.5 rad, got {att}")
    jitter = c.number("fault_time_jitter", b.fault_time_jitter, nonnegative=True)
    trim = c.boolean("trim", b.trim)
    spreads = {}
    for key in ("mass_percent", "added_mass_percent", "damping_percent", "thruster_gain_percent"):
        spreads[key] = c.number(key, getattr(b, key), nonnegative=True)
        if spreads[key] >= 100.0:  # a factor 1 + p/100 U(-1, 1) must stay > 0
            raise ConfigError(f"campaign.{key}", f"must be < 100, got {spreads[key]}")
    tilt = c.number("misalignment", b.misalignment, nonnegative=True)
    if tilt >= 90.0:
        raise ConfigError("campaign.misalignment", f"must be < 90 deg, got {tilt}")
    cg = c.array("cg_offset", (3,), list(b.cg_offset), nonnegative=True)
    c.finish()
    return CampaignSettings(
        uncertainty=unc,
        percent=percent,
        groups=tuple(g for g in PERTURBATION_GROUPS if g in groups_raw),
        disturbance=dist,
        position_offset=pos,
        attitude_offset=att,
        fault_time_jitter=jitter,
        trim=trim,
        misalignment=tilt,
        cg_offset=(float(cg[0]), float(cg[1]), float(cg[2])),
        **spreads,
    )


def _parse_initial(table: Any) -> InitialCondition:
    c = ConfigTable(table, "initial")
    mode = c.string("mode", "reference", choices=INITIAL_MODES)
    if mode != "given":
        for key in ("eta", "nu"):
            if c.has(key):
                raise ConfigError(f"initial.{key}", 'only allowed with mode = "given"')
        c.finish()
        return InitialCondition(mode=mode)
    eta = c.array("eta", (6,))
    nu = c.array("nu", (6,))
    if abs(math.cos(eta[4])) < backend().lib.MSV_GIMBAL_COS_MIN:  # the C library's threshold
        raise ConfigError("initial.eta", "theta = +-pi/2 is the Euler-angle singularity")
    c.finish()
    return InitialCondition(
        mode=mode, eta=tuple(float(x) for x in eta), nu=tuple(float(x) for x in nu)
    )


def list_scenarios() -> list[str]:
    """Names of the scenario files bundled with the package (for :func:`load_scenario`)."""
    return bundled_names("scenarios")


def load_scenario(name_or_path: str | os.PathLike[str]) -> Scenario:
    """Load and validate a scenario.

    Args:
        name_or_path: a bundled name such as ``"paper"`` (see :func:`list_scenarios`), or a
            path to a TOML file (anything with a suffix or a path separator, or a PathLike).

    Raises:
        ConfigError: unknown bundled name, TOML syntax error, or an invalid entry (its
            ``field`` names the entry, its ``source`` the file).
        FileNotFoundError: a path that does not exist.
    """
    data, source, path = read_toml(name_or_path, "scenarios", "scenario")
    stem, base_dir = path.stem, path.resolve().parent
    return parse_scenario(data, name=stem, base_dir=base_dir, source=source)


def scenario_replace(sc: Scenario, **changes: Any) -> Scenario:
    """A copy of ``sc`` with TOML-level changes applied, validated again.

    Keys are top-level names (``dt=0.1``) or dotted table paths, written with ``__`` as
    keyword arguments (``controller__Tp=3.0``) or with dots via a dict
    (``**{"reference.radius": 5.0}``). A value of a table key replaces the whole table
    (``reference={...}``, ``disturbance=[...]``).
    """
    data = copy.deepcopy(dict(sc.raw))
    for key, value in changes.items():
        parts = key.replace("__", ".").split(".")
        node: Any = data
        for p in parts[:-1]:
            if not isinstance(node.get(p), dict):
                node[p] = {}
            node = node[p]
        node[parts[-1]] = copy.deepcopy(value)
    data.setdefault("name", sc.name)
    # (the user's words: the file and that settings were given beside it, e.g. on the
    # command line; not the name of this function)
    changed = ", ".join(k.replace("__", ".") for k in changes)
    source = None if sc.source is None else f"{sc.source}, with {changed} set"
    return parse_scenario(data, name=sc.name, base_dir=sc.base_dir, source=source)
