"""Vehicle parameters: the :class:`Vehicle` dataclass, TOML loading and validation.

A :class:`Vehicle` maps field by field onto the C struct ``msv_vehicle``
(``include/msvctl/model.h``), except ``use_limits``, which belongs to the scenario. This module
is pure Python + numpy: it does not import the C extension, so vehicles can be loaded and
checked without a build.

Vehicle files (``python/msvctl/vehicles/<name>.toml``) have this schema; every key is required
unless marked optional, and unknown keys are errors::

    name = "..."                 # str
    description = "..."          # str, optional
    [environment]
    gravity = 9.81               # m/s^2 (> 0)
    [rigid_body]
    mass = ...                   # kg (> 0)
    inertia_cg = [[3 x 3]]       # kg m^2 about the CG, symmetric positive definite
    r_g = [3]                    # CG from the body origin CO, m
    r_b = [3]                    # CB from CO, m
    buoyancy_ratio = 1.0         # B / W (>= 0); W = mass * gravity
    [hydrodynamics]
    added_mass = [[6 x 6]]       # M_A, symmetric; M_RB + M_A positive definite
    d_lin = [6]                  # >= 0
    d_quad = [6]                 # >= 0; D(nu) = diag(d_lin + d_quad |nu|)
    [[thrusters]]                # 1 .. MAX_THRUSTERS tables; B (6 x n) of rank 6
    name = "..."                 # unique
    position = [3]               # m
    direction = [3]              # thrust axis, nonzero (normalised by the model)
    thrust_min = ...             # N (<= 0)
    thrust_max = ...             # N (>= 0)
    [allocation]                 # optional
    attitude_length = [3]        # m per rad, roll, pitch, yaw (or one number for all
                                 # three; each > 0, <= 100; default 1): the "acceleration"
                                 # wrench weighting counts an angular acceleration error
                                 # as a linear one at this lever arm (docs/allocation.md)

Errors are :class:`~msvctl.errors.ConfigError` with ``field`` set to the dotted path of the
entry at fault, e.g. ``"thrusters[3].direction"`` (thruster indices 0-based, in file order).

The C library adds ranges (``include/msvctl/model.h``, ``MSV_VEHICLE_*``: mass, inertias,
lengths, weight and buoyancy per kg) when a controller or plant is initialised; a vehicle
beyond them raises :class:`~msvctl.errors.ControllerError` there, whose ``field`` names it
(:func:`vehicle_range_field`).
"""

from __future__ import annotations

import dataclasses
import math
import os
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np
import numpy.typing as npt

from msvctl._config import ConfigTable, bundled_names, read_toml
from msvctl._core import Backend, put
from msvctl.errors import ConfigError

__all__ = [
    "ATTITUDE_LENGTH_MAX",
    "MAX_THRUSTERS",
    "PERTURBATION_GROUPS",
    "Vehicle",
    "attitude_lengths",
    "list_vehicles",
    "load_vehicle",
    "vehicle_range_field",
    "vehicle_struct",
]

FloatArray = npt.NDArray[np.float64]

#: Largest thruster count; mirrors MSV_MAX_THRUSTERS in include/msvctl/types.h (a build test
#: compares the two).
MAX_THRUSTERS = 8

#: Largest ``attitude_length`` (m per rad): 100 m, above any vehicle's lever arms.
ATTITUDE_LENGTH_MAX = 100.0


def attitude_lengths(value: Any, field: str) -> tuple[float, float, float]:
    """``attitude_length`` as three floats (roll, pitch, yaw), validated: one number or
    three, each finite in (0, :data:`ATTITUDE_LENGTH_MAX`] m per rad; ConfigError naming
    ``field`` otherwise."""
    vals = list(value) if isinstance(value, (list, tuple, np.ndarray)) else [value]
    if len(vals) == 1:
        vals = vals * 3
    ok = len(vals) == 3 and all(
        not isinstance(v, bool) and isinstance(v, (int, float, np.integer, np.floating))
        and math.isfinite(float(v)) and 0.0 < float(v) <= ATTITUDE_LENGTH_MAX
        for v in vals
    )  # fmt: skip
    if not ok:
        raise ConfigError(field, f"must be one number or 3 (roll, pitch, yaw), each in "
                                 f"(0, {ATTITUDE_LENGTH_MAX:g}] m per rad, got {value!r}")
    return (float(vals[0]), float(vals[1]), float(vals[2]))


#: Parameter groups that :meth:`Vehicle.perturbed` scales.
PERTURBATION_GROUPS = ("mass", "added_mass", "damping", "restoring")

# A thrust axis shorter than this (in the file's units, any scale) is treated as zero: it
# cannot be normalised to a meaningful direction. Same threshold as MSV_E_DIRECTION in C.
_DIRECTION_MIN_NORM = 1e-6

# Relative asymmetry tolerated in inertia_cg and added_mass: a few ulps of the largest entry,
# enough for values that went through one multiplication, far below any physical asymmetry.
_SYMMETRY_RTOL = 8.0 * np.finfo(np.float64).eps

_ARRAY_SHAPES: dict[str, tuple[int, ...]] = {
    "inertia_cg": (3, 3),
    "r_g": (3,),
    "r_b": (3,),
    "added_mass": (6, 6),
    "d_lin": (6,),
    "d_quad": (6,),
}
_THRUSTER_ARRAYS = ("thruster_pos", "thruster_dir", "thrust_min", "thrust_max")


def _skew(a: FloatArray) -> FloatArray:
    """S(a) with S(a) b = a x b."""
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])


# --------------------------------------------------------------------------------------------
# Field naming: the same physical checks run on a Vehicle built in code (fields named by
# attribute) and on a file being loaded (fields named by their TOML path).

_Where = Callable[[str, "int | None"], str]


def _attr_where(attr: str, index: int | None = None) -> str:
    return attr if index is None else f"{attr}[{index}]"


_TOML_PATHS = {
    "name": "name",
    "mass": "rigid_body.mass",
    "inertia_cg": "rigid_body.inertia_cg",
    "r_g": "rigid_body.r_g",
    "r_b": "rigid_body.r_b",
    "weight": "rigid_body.mass",
    "buoyancy": "rigid_body.buoyancy_ratio",
    "added_mass": "hydrodynamics.added_mass",
    "d_lin": "hydrodynamics.d_lin",
    "d_quad": "hydrodynamics.d_quad",
    "thrusters": "thrusters",
    "attitude_length": "allocation.attitude_length",
}
_TOML_THRUSTER_KEYS = {
    "thruster_names": "name",
    "thruster_pos": "position",
    "thruster_dir": "direction",
    "thrust_min": "thrust_min",
    "thrust_max": "thrust_max",
}


def _toml_where(attr: str, index: int | None = None) -> str:
    if attr in _TOML_THRUSTER_KEYS:
        if index is None:
            return "thrusters"
        return f"thrusters[{index}].{_TOML_THRUSTER_KEYS[attr]}"
    path = _TOML_PATHS[attr]
    return path if index is None else f"{path}[{index}]"


# --------------------------------------------------------------------------------------------


@dataclasses.dataclass(frozen=True, eq=False)
class Vehicle:
    """Nominal 6-DOF vehicle model (the Python side of ``msv_vehicle``).

    Arrays are float64 copies, read-only. Construction validates everything and raises
    :class:`~msvctl.errors.ConfigError` naming the field at fault.

    Attributes:
        name: vehicle name.
        mass: m, kg.
        inertia_cg: I_g (3, 3) about the CG in body axes, kg m^2.
        r_g: CG relative to the body origin CO (3,), m.
        r_b: CB relative to CO (3,), m.
        weight: W = m g, N.
        buoyancy: B = rho g V, N.
        added_mass: M_A (6, 6).
        d_lin: linear damping diagonal (6,).
        d_quad: quadratic damping diagonal (6,): D(nu) = diag(d_lin + d_quad |nu|).
        thruster_names: one name per thruster.
        thruster_pos: thruster positions r_i (n, 3), m, body axes.
        thruster_dir: thrust axes u_i (n, 3) as given (the model normalises them).
        thrust_min: lower thrust limits (n,), N (<= 0).
        thrust_max: upper thrust limits (n,), N (>= 0).
        source: where the parameters came from (file path, or a note).
        attitude_length: the lever arms (m per rad, > 0; roll, pitch, yaw) at which the
            "acceleration" wrench weighting
            (:func:`msvctl.control.allocation.wrench_weight_matrix`) counts an angular
            acceleration error as a linear one: S = L M^-1 L with
            L = diag(1, 1, 1, l_roll, l_pitch, l_yaw). Ones (the default; one number is
            taken for all three) are S = M^-1 itself.
        thruster_gain: delivered / commanded thrust per thruster (n,), > 0, of a *plant*
            (:class:`msvctl.plant.Plant` scales column i of the true B by it; campaigns
            draw it). ``None`` = ones. The controller's model (``msv_vehicle``) has no
            gain: a Vehicle given to a controller is used with its nominal B.
    """

    name: str
    mass: float
    inertia_cg: FloatArray
    r_g: FloatArray
    r_b: FloatArray
    weight: float
    buoyancy: float
    added_mass: FloatArray
    d_lin: FloatArray
    d_quad: FloatArray
    thruster_names: tuple[str, ...]
    thruster_pos: FloatArray
    thruster_dir: FloatArray
    thrust_min: FloatArray
    thrust_max: FloatArray
    source: str = "<code>"
    thruster_gain: FloatArray | None = None
    attitude_length: float | tuple[float, float, float] = (1.0, 1.0, 1.0)

    def __post_init__(self) -> None:
        _coerce_and_check(self, _attr_where)

    @property
    def n_thrusters(self) -> int:
        """Number of thrusters n."""
        return len(self.thruster_names)

    def __repr__(self) -> str:
        return (
            f"Vehicle(name={self.name!r}, mass={self.mass!r}, "
            f"n_thrusters={self.n_thrusters}, source={self.source!r})"
        )

    def perturbed(self, scale: Mapping[str, float]) -> Vehicle:
        """A copy with parameter groups scaled multiplicatively (robustness campaigns).

        Groups (see :data:`PERTURBATION_GROUPS`):

        - ``"mass"``: mass, inertia_cg and weight together (W = m g stays consistent);
          buoyancy stays nominal, so a scale s != 1 leaves a net weight (s - 1) W: the
          displaced volume is a property of the hull, and mass uncertainty is what makes a
          real vehicle heavy or light.
        - ``"added_mass"``: the whole M_A.
        - ``"damping"``: d_lin and d_quad.
        - ``"restoring"``: weight and buoyancy together, so g(eta) scales exactly by s and
          the trim (W - B sign) is kept. r_g and r_b are deliberately left alone: r_g also
          enters M_RB, and scaling it would mix the restoring and mass groups.

        Groups combine: with both ``"mass"`` and ``"restoring"`` the weight is scaled by the
        product. Scales must be finite and > 0; a missing group keeps its nominal value.

        Raises:
            ConfigError: unknown group (``field`` = ``"scale.<group>"``), a bad scale, or a
                perturbed vehicle that fails validation.
        """
        s = {group: 1.0 for group in PERTURBATION_GROUPS}
        for group, value in scale.items():
            if group not in s:
                raise ConfigError(
                    f"scale.{group}",
                    f"unknown parameter group {group!r}; known: {', '.join(PERTURBATION_GROUPS)}",
                )
            if isinstance(value, bool) or not isinstance(value, (int, float, np.floating)):
                raise ConfigError(f"scale.{group}", f"must be a number, got {value!r}")
            if not (math.isfinite(value) and value > 0.0):
                raise ConfigError(f"scale.{group}", f"must be finite and > 0, got {value!r}")
            s[group] = float(value)
        return dataclasses.replace(
            self,
            mass=self.mass * s["mass"],
            inertia_cg=self.inertia_cg * s["mass"],
            weight=self.weight * s["mass"] * s["restoring"],
            buoyancy=self.buoyancy * s["restoring"],
            added_mass=self.added_mass * s["added_mass"],
            d_lin=self.d_lin * s["damping"],
            d_quad=self.d_quad * s["damping"],
        )


def _set(veh: Vehicle, attr: str, value: object) -> None:
    object.__setattr__(veh, attr, value)


def _readonly(value: Any, attr: str, shape: tuple[int, ...], where: _Where) -> FloatArray:
    try:
        arr = np.array(value, dtype=np.float64, copy=True)
    except (TypeError, ValueError) as exc:
        raise ConfigError(where(attr, None), f"must be an array of numbers ({exc})") from None
    if arr.shape != shape:
        raise ConfigError(where(attr, None), f"must have shape {shape}, got {arr.shape}")
    arr.setflags(write=False)
    return arr


def _coerce_and_check(veh: Vehicle, where: _Where) -> None:
    """Converts the fields of veh in place (frozen: via object.__setattr__) and validates."""
    if not isinstance(veh.name, str) or not veh.name:
        raise ConfigError(where("name", None), "must be a non-empty string")
    if not isinstance(veh.source, str):
        raise ConfigError("source", "must be a string")
    for attr in ("mass", "weight", "buoyancy"):
        value = getattr(veh, attr)
        if isinstance(value, bool) or not isinstance(value, (int, float, np.floating)):
            raise ConfigError(where(attr, None), f"must be a number, got {value!r}")
        _set(veh, attr, float(value))
    for attr, shape in _ARRAY_SHAPES.items():
        _set(veh, attr, _readonly(getattr(veh, attr), attr, shape, where))

    names = veh.thruster_names
    if isinstance(names, str) or not isinstance(names, (tuple, list)):
        raise ConfigError(where("thrusters", None), "thruster_names must be a sequence of str")
    n = len(names)
    if not 1 <= n <= MAX_THRUSTERS:
        raise ConfigError(
            where("thrusters", None),
            f"thruster count must be 1..{MAX_THRUSTERS} (MSV_MAX_THRUSTERS), got {n}",
        )
    _set(veh, "thruster_names", tuple(names))
    for i, tname in enumerate(names):
        if not isinstance(tname, str) or not tname:
            raise ConfigError(where("thruster_names", i), "must be a non-empty string")
        if tname in names[:i]:
            raise ConfigError(where("thruster_names", i), f"duplicate thruster name {tname!r}")
    for attr in _THRUSTER_ARRAYS:
        shape = (n, 3) if attr in ("thruster_pos", "thruster_dir") else (n,)
        _set(veh, attr, _readonly(getattr(veh, attr), attr, shape, where))
    gain = np.ones(n) if veh.thruster_gain is None else veh.thruster_gain
    _set(veh, "thruster_gain", _readonly(gain, "thruster_gain", (n,), _attr_where))

    _check_physics(veh, where)


def _check_physics(veh: Vehicle, where: _Where) -> None:
    """Checks values that have the right types and shapes (see the module docstring)."""
    for attr in ("mass", "weight", "buoyancy", *_ARRAY_SHAPES, *_THRUSTER_ARRAYS):
        value = np.asarray(getattr(veh, attr))
        if not np.all(np.isfinite(value)):
            bad = np.argwhere(~np.isfinite(value))[0]
            index = int(bad[0]) if attr in _THRUSTER_ARRAYS else None
            raise ConfigError(where(attr, index), f"must be finite, got {value[tuple(bad)]}")

    if veh.mass <= 0.0:
        raise ConfigError(where("mass", None), f"must be > 0, got {veh.mass}")
    for attr in ("weight", "buoyancy"):
        if getattr(veh, attr) < 0.0:
            raise ConfigError(where(attr, None), f"{attr} must be >= 0, got {getattr(veh, attr)}")

    for attr in ("inertia_cg", "added_mass"):
        mat = getattr(veh, attr)
        tol = _SYMMETRY_RTOL * max(float(np.max(np.abs(mat))), np.finfo(np.float64).tiny)
        if np.max(np.abs(mat - mat.T)) > tol:
            raise ConfigError(where(attr, None), "must be symmetric")
    if not _is_spd(veh.inertia_cg):
        raise ConfigError(where("inertia_cg", None), "must be positive definite")
    if not _is_spd(_mass_matrix(veh)):
        # M_RB alone is SPD once m > 0 and I_g is SPD (its Schur complement is I_g), so an
        # indefinite M = M_RB + M_A is the added mass's fault.
        raise ConfigError(
            where("added_mass", None), "M = M_RB + M_A must be symmetric positive definite"
        )

    for attr in ("d_lin", "d_quad"):
        neg = np.flatnonzero(getattr(veh, attr) < 0.0)
        if neg.size:
            raise ConfigError(
                f"{where(attr, None)}[{int(neg[0])}]",
                f"damping must be >= 0, got {getattr(veh, attr)[neg[0]]}",
            )

    for i in range(veh.n_thrusters):
        if float(np.linalg.norm(veh.thruster_dir[i])) < _DIRECTION_MIN_NORM:
            raise ConfigError(where("thruster_dir", i), "direction must have nonzero length")
        if veh.thrust_min[i] > 0.0:
            raise ConfigError(where("thrust_min", i), f"must be <= 0, got {veh.thrust_min[i]}")
        if veh.thrust_max[i] < 0.0:
            raise ConfigError(where("thrust_max", i), f"must be >= 0, got {veh.thrust_max[i]}")
        if not (np.isfinite(veh.thruster_gain[i]) and veh.thruster_gain[i] > 0.0):
            raise ConfigError(
                f"thruster_gain[{i}]", f"must be finite and > 0, got {veh.thruster_gain[i]}"
            )

    _set(veh, "attitude_length", attitude_lengths(veh.attitude_length,
                                                  where("attitude_length", None)))

    rank = int(np.linalg.matrix_rank(_thruster_matrix(veh)))
    if rank < 6:
        raise ConfigError(
            where("thrusters", None),
            f"thruster matrix B must have rank 6 (full row rank), got rank {rank}",
        )


def _is_spd(mat: FloatArray) -> bool:
    try:
        np.linalg.cholesky(0.5 * (mat + mat.T))
    except np.linalg.LinAlgError:
        return False
    return True


def _mass_matrix(veh: Vehicle) -> FloatArray:
    """M = M_RB + M_A (for validation; the model module computes it in C)."""
    s = _skew(veh.r_g)
    m_rb = np.block(
        [
            [veh.mass * np.eye(3), -veh.mass * s],
            [veh.mass * s, veh.inertia_cg - veh.mass * s @ s],
        ]
    )
    return m_rb + veh.added_mass


def _thruster_matrix(veh: Vehicle) -> FloatArray:
    """B (6, n) with column i = [u_i; r_i x u_i], u_i normalised (for the rank check)."""
    u = veh.thruster_dir / np.linalg.norm(veh.thruster_dir, axis=1, keepdims=True)
    return np.vstack([u.T, np.cross(veh.thruster_pos, u).T])


# --------------------------------------------------------------------------------------------
# TOML parsing


def _vehicle_from_toml(data: Mapping[str, Any], source: str) -> Vehicle:
    try:
        fields = _read_fields(ConfigTable(data, ""), source)
        # Physical checks first with the file's field names, then construct (which
        # re-checks).
        draft = object.__new__(Vehicle)
        for key, value in fields.items():
            object.__setattr__(draft, key, value)
        _coerce_and_check(draft, _toml_where)
    except ConfigError as exc:
        raise ConfigError(exc.field, exc.message, source) from None
    return Vehicle(**fields)


def _read_fields(top: ConfigTable, source: str) -> dict[str, Any]:
    """Types, shapes and keys of a vehicle file (msvctl._config.ConfigTable, the one reader
    of the package's TOML files), as the Vehicle's fields."""
    name = top.string("name", nonempty=True)
    top.string("description", "")

    env = top.table("environment")
    gravity = env.number("gravity", positive=True)
    env.finish()

    rb = top.table("rigid_body")
    mass = rb.number("mass")
    ratio = rb.number("buoyancy_ratio", nonnegative=True)
    inertia = rb.array("inertia_cg", (3, 3), per_element=True)
    r_g = rb.array("r_g", (3,), per_element=True)
    r_b = rb.array("r_b", (3,), per_element=True)
    rb.finish()

    hd = top.table("hydrodynamics")
    added = hd.array("added_mass", (6, 6), per_element=True)
    d_lin = hd.array("d_lin", (6,), per_element=True)
    d_quad = hd.array("d_quad", (6,), per_element=True)
    hd.finish()

    thrusters = top.tables("thrusters")
    if not 1 <= len(thrusters) <= MAX_THRUSTERS:
        raise ConfigError(
            "thrusters",
            f"thruster count must be 1..{MAX_THRUSTERS} (MSV_MAX_THRUSTERS), "
            f"got {len(thrusters)}",
        )
    names, pos, direction, t_min, t_max = [], [], [], [], []
    for t in thrusters:
        names.append(t.string("name", nonempty=True))
        pos.append(t.array("position", (3,), per_element=True))
        direction.append(t.array("direction", (3,), per_element=True))
        t_min.append(t.number("thrust_min"))
        t_max.append(t.number("thrust_max"))
        t.finish()
    attitude_length: Any = 1.0
    if top.has("allocation"):
        al = top.table("allocation")
        attitude_length = attitude_lengths(al.raw("attitude_length", 1.0),
                                           al.field("attitude_length"))
        al.finish()
    top.finish()

    weight = mass * gravity
    return {
        "name": name,
        "mass": mass,
        "inertia_cg": inertia,
        "r_g": r_g,
        "r_b": r_b,
        "weight": weight,
        "buoyancy": ratio * weight,
        "added_mass": added,
        "d_lin": d_lin,
        "d_quad": d_quad,
        "thruster_names": tuple(names),
        "thruster_pos": np.array(pos),
        "thruster_dir": np.array(direction),
        "thrust_min": np.array(t_min),
        "thrust_max": np.array(t_max),
        "source": source,
        "attitude_length": attitude_length,
    }


def list_vehicles() -> list[str]:
    """Names of the vehicle files bundled with the package (for :func:`load_vehicle`)."""
    return bundled_names("vehicles")


def load_vehicle(name_or_path: str | os.PathLike[str]) -> Vehicle:
    """Loads and validates a vehicle.

    Args:
        name_or_path: a bundled vehicle name such as ``"jiaolong"`` (see
            :func:`list_vehicles`), or a path to a TOML file. Anything with a suffix or a
            path separator (or a :class:`os.PathLike`) is a path.

    Raises:
        ConfigError: unknown bundled name, TOML syntax error, or an invalid entry (its
            ``field`` names the entry).
        FileNotFoundError: a path that does not exist.
    """
    data, source, _ = read_toml(name_or_path, "vehicles", "vehicle")
    return _vehicle_from_toml(data, source)


def vehicle_struct(be: Backend, veh: Vehicle, use_limits: bool = False) -> Any:
    """A new ``msv_vehicle *`` filled from ``veh``."""
    v = be.ffi.new("msv_vehicle *")
    v.mass = veh.mass
    put(be, v.inertia_cg, veh.inertia_cg)
    put(be, v.r_g, veh.r_g)
    put(be, v.r_b, veh.r_b)
    v.weight = veh.weight
    v.buoyancy = veh.buoyancy
    put(be, v.added_mass, veh.added_mass)
    put(be, v.d_lin, veh.d_lin)
    put(be, v.d_quad, veh.d_quad)
    n = veh.n_thrusters
    max_thr = int(be.lib.MSV_MAX_THRUSTERS)
    if not 1 <= n <= max_thr:
        raise ValueError(f"vehicle {veh.name!r} has {n} thrusters; the library holds 1..{max_thr}")
    v.n_thrusters = n
    for i in range(n):
        put(be, v.thruster_pos[i], veh.thruster_pos[i])
        put(be, v.thruster_dir[i], veh.thruster_dir[i])
    v.use_limits = 1 if use_limits else 0
    put(be, v.thrust_min, veh.thrust_min)
    put(be, v.thrust_max, veh.thrust_max)
    return v


def vehicle_range_field(be: Backend, v: Any) -> str:
    """The field of the C vehicle ``v`` (an ``msv_vehicle`` cdata) outside a range of
    ``include/msvctl/model.h`` (``MSV_VEHICLE_*``, read from the build), as
    ``"vehicle.<field>"``, in the order ``msv_vehicle_check`` tests them; ``""`` if none
    (the C check then refused something this module's own checks name)."""
    lib = be.lib
    n = int(v.n_thrusters)
    force = float(lib.MSV_VEHICLE_FORCE_PER_MASS_MAX) * float(v.mass)
    length, inertia_max = float(lib.MSV_VEHICLE_LENGTH_MAX), float(lib.MSV_VEHICLE_INERTIA_MAX)

    def biggest(values: Any) -> float:
        return float(np.max(np.abs(np.array(values, dtype=np.float64))))

    diag = [float(v.inertia_cg[i][i]) for i in range(3)]
    checks = (
        ("mass", lib.MSV_VEHICLE_MASS_MIN <= v.mass <= lib.MSV_VEHICLE_MASS_MAX),
        ("weight", 0.0 <= v.weight <= force),
        ("buoyancy", 0.0 <= v.buoyancy <= force),
        ("r_g", biggest(list(v.r_g)) <= length),
        ("r_b", biggest(list(v.r_b)) <= length),
        ("added_mass", biggest([list(row) for row in v.added_mass]) <= inertia_max),
        ("inertia_cg", all(lib.MSV_VEHICLE_INERTIA_MIN <= d <= inertia_max for d in diag)),
        ("thruster_pos", biggest([list(v.thruster_pos[i]) for i in range(n)]) <= length),
    )
    return next((f"vehicle.{name}" for name, ok in checks if not ok), "")
