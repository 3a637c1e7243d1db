"""Simulation scenarios: vehicle, timing, controller settings, reference, disturbance, ...

A scenario is a TOML file (bundled ones live in ``msvctl/scenarios/``; see
:func:`list_scenarios`). Layout (``*`` = required; every other key has the default shown;
any key not listed here is an error; errors name the field, e.g. ``controller.Tp``,
``disturbance[0].omegas`` with 0-based indices in file order)::

    name = "paper"              # default: the file name without .toml
    description = "..."         # free text, default ""
    vehicle = "jiaolong"        # * bundled vehicle name, or a TOML path relative to this file
    seed = 0                    # integer seed for disturbance entries without their own seed
    dt = 0.05                   # * controller sample time h, s (> 0, <= duration)
    duration = 100.0            # * simulated time, s (a whole number of dt)
    plant_substeps = 10         # RK4 sub-steps of the plant per controller step (>= 1)
    thrust_limits = false       # * true: clip thrust to the vehicle's thrust_min/thrust_max
    settle_time = 0.0           # metrics use samples with t >= settle_time (0 <= . < duration)

    [controller]                # *
    Tp = 2.0                    # * prediction horizon, s (> 0)
    rc = 0                      # control order (only 0 is implemented)
    Q = 2.0                     # * MPC weight q in Q = q I (> 0); it cancels in the gains:
                                #   k0 = 10 / (3 Tp^2), k1 = 5 / (2 Tp) for any q
    observer_bandwidth = 70.0   # * NDOB Lambda, 1/s (> 0): one number or 6, one per axis
    k_i = 50.0                  # * I-MPC integral gain K_I (>= 0)
    integral_limit = 1.0e3      # * I-MPC clamp on |integral(eta - eta_r) dt| per axis (> 0)
    c_s = 5.0                   # * DOB-SMC surface slope, 1/s (> 0)
    k_s = 0.5                   # * DOB-SMC switching gain, m/s^2 (>= 0)
    boundary_layer = 0.0        # DOB-SMC: 0 = sign(eps), > 0 = sat(eps / boundary_layer)
    # real sensors (issue 8); each default is the C library's (msv_ctrl_config_default)
    pitch_limit = 1.3962634     # rad (0 < . <= pi/2; C default 80 deg): beyond it a step
                                #   refuses with MSV_E_PITCH and zero thrust
    observer_order = 1          # NDOB residual filter order: 1 (the letter's) or 2
    pose_filter_gain = 0.0      # complementary pose filter K_c, 1/s (>= 0; 0 = off), 1 or 6
    velocity_filter_bandwidth = 0.0  # low-pass of nu, 1/s (>= 0; 0 = off), 1 or 6 values

    [reference]                 # * see msvctl.references (type = spiral | station | line |
    type = "spiral"             #   lawnmower | waypoints | table)

    [[disturbance]]             # zero or more, summed; see msvctl.disturbances
    type = "harmonic"           #   (harmonic | constant | gauss_markov)

    [uncertainty]               # plant parameters versus the controller's nominal model
    mode = "scale"              # "none" (default) | "scale" | "random"
    factor = 1.1                # mode "scale": every listed group times factor (> 0)
    percent = 10.0              # mode "random": each group times 1 + U(-1, 1) percent / 100
    seed = 1                    # mode "random": integer seed (campaigns pass their own)
    groups = ["mass", "added_mass", "damping", "restoring"]   # default: all four

    [initial]
    mode = "reference"          # "reference" (default): eta = eta_r(0), nu = J^-1 eta_dot_r(0)
                                # "rest": eta = eta_r(0), nu = 0
                                # "given": eta = [...], nu = [...] (6 values each)

    [allocation]                # thrust allocation (msvctl.allocation); every key optional
    wrench_weights = [1.0, 1.0, 1.0, 1.0, 1.0, 1.0]   # S per axis (> 0), default 1 (SI)
    thrust_weights = [1.0, ...] # W per thruster (> 0), default 1
    priorities = [["heave", "roll", "pitch"]]   # groups of axes, highest first; axes left
                                #   out form a last group; default none (one level)
    rate_limit = 0.0            # N/s (>= 0; one number or one per thruster; 0 = none):
                                #   |T_k - T_(k-1)| <= rate_limit dt
    method = "optimal"          # "optimal" (bounded least squares) | "clip" (clipped B_W^+)

    [current]                   # ocean current (NED), see msvctl.sea: velocity, step_time,
    velocity = [0.2, 0.0, 0.0]  #   step_velocity, step_ramp, seed, [current.gauss_markov]
                                #   (std, time_constant, step), [current.harmonic]
                                #   (amplitude, period, phase)
    [thruster_dynamics]         # plant thrusters, see msvctl.sea: time_constant, rate_limit,
    time_constant = 0.3         #   dead_band (scalar or one per thruster, 0 = off), feedback
    [[events]]                  # thruster failures, see msvctl.sea: time, thrusters (names
    time = 280.0                #   or 0-based indices), detection_delay
    thrusters = ["T1"]
    [guidance]                  # see msvctl.sea: lost_dof = "track" (default) | "release"
    lost_dof = "release"        #   (the reference of axes lost to faults follows the
                                #   measurement)
    [nmpc]                      # online NMPC kinds "nmpc", "dob-nmpc" (msvctl.nmpc): q,
                                #   thrust_weight, thrust_scale, rk4_substeps, max_iter,
                                #   tol, hessian, codegen, warm_start_duals, mu_strategy;
                                #   defaults in msvctl/nmpc_defaults.toml
    [sensors]                   # what the controller measures, see msvctl.sensors: seed,
    [sensors.velocity]          #   [sensors.position|attitude|velocity|angular_rate]
    noise_std = 0.01            #   (noise_std, bias, bias_std, random_walk, quantisation,
                                #   latency), [[sensors.dropouts]] (channels, kind, windows,
                                #   rate, mean_duration)

Scenarios are frozen; :func:`scenario_replace` changes fields and validates again.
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

from ._config import ConfigTable, bundled_names, is_path, read_toml
from ._core import backend
from .allocation import priority_levels
from .controller import controller_defaults
from .disturbances import Disturbance, make_disturbance
from .errors import ConfigError
from .model import J_inv
from .nmpc import NmpcSettings, parse_nmpc
from .references import Reference, make_reference
from .sea import (
    Current,
    FaultEvent,
    ThrusterDynamics,
    parse_current,
    parse_events,
    parse_guidance,
    parse_thruster_dynamics,
)
from .sensors import SensorConfig, parse_sensors
from .vehicle import PERTURBATION_GROUPS, Vehicle, list_vehicles, load_vehicle

__all__ = [
    "AllocationSettings",
    "ControllerSettings",
    "InitialCondition",
    "Scenario",
    "Uncertainty",
    "list_scenarios",
    "load_scenario",
    "parse_scenario",
    "scenario_replace",
]

Array = NDArray[np.float64]

UNCERTAINTY_MODES = ("none", "scale", "random")
INITIAL_MODES = ("reference", "rest", "given")

# Relative tolerance for "duration is a whole number of dt" (round-off of decimal inputs).
_STEP_RTOL = 1e-9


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


@dataclasses.dataclass(frozen=True)
class AllocationSettings:
    """The ``[allocation]`` table (``None``: the C library's default)."""

    wrench_weights: tuple[float, ...] | None = None
    thrust_weights: tuple[float, ...] | None = None
    priorities: tuple[int, ...] | None = None  #: level per axis (0 served first)
    rate_limit: tuple[float, ...] | None = None  #: N/s per thruster
    method: str | None = None  #: "optimal" or "clip"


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
        :data:`~msvctl.vehicle.PERTURBATION_GROUPS`, from ``default_rng(seed)`` (``seed``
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


@dataclasses.dataclass(frozen=True)
class InitialCondition:
    """The ``[initial]`` table; ``eta``/``nu`` are set only in mode "given"."""

    mode: str = "reference"
    eta: tuple[float, ...] | None = None
    nu: tuple[float, ...] | None = None


@dataclasses.dataclass(frozen=True)
class Scenario:
    """A validated scenario (see the module docstring for the file layout).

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
    # the sea (issue 8, msvctl.sea and msvctl.sensors): None / () = absent
    current: Current | None = None
    allocation: AllocationSettings = dataclasses.field(default_factory=AllocationSettings)
    thruster_dynamics: ThrusterDynamics | None = None
    events: tuple[FaultEvent, ...] = ()
    sensors: SensorConfig | None = None
    guidance: str = "track"  #: [guidance] lost_dof: "track" or "release" (msvctl.sea)
    #: [nmpc]: settings of the online NMPC kinds (msvctl.nmpc), defaults merged in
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
        nmpc=nmpc,
        **sea,
    )


def _parse_allocation(table: Any, vehicle: str) -> AllocationSettings:
    c = ConfigTable(table, "allocation")
    # the thruster count only for the per-thruster keys (most files have no such table)
    n = load_vehicle(vehicle).n_thrusters if c.has("thrust_weights") or c.has("rate_limit") else 0
    out = AllocationSettings()
    if c.has("wrench_weights"):
        ww = c.array("wrench_weights", (6,), positive=True, scalar_ok=True)
        out = dataclasses.replace(out, wrench_weights=tuple(float(x) for x in ww))
    if c.has("thrust_weights"):
        tw = c.array("thrust_weights", (n,), positive=True, scalar_ok=True)
        out = dataclasses.replace(out, thrust_weights=tuple(float(x) for x in tw))
    if c.has("rate_limit"):
        rl = c.array("rate_limit", (n,), nonnegative=True, scalar_ok=True)
        out = dataclasses.replace(out, rate_limit=tuple(float(x) for x in rl))
    if c.has("method"):
        out = dataclasses.replace(out, method=c.string("method", choices=("optimal", "clip")))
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
    c.finish()
    return out


def _parse_sea(top: ConfigTable, vehicle: str, duration: float, dt: float, seed: int) -> Any:
    """The optional tables of msvctl.sea and msvctl.sensors (absent: not in the result)."""
    out: dict[str, Any] = {}
    if top.has("current"):
        out["current"] = parse_current(top.raw("current"), duration, seed)
    if top.has("sensors"):
        out["sensors"] = parse_sensors(top.raw("sensors"), dt)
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
    source = None if sc.source is None else f"{sc.source}, modified by scenario_replace"
    return parse_scenario(data, name=sc.name, base_dir=sc.base_dir, source=source)
