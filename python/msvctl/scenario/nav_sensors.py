"""Navigation sensors for software-in-the-loop runs: what the onboard navigator is fed.

Four sensor kinds, each sampling the truth on its own clock and delivering its
measurements late, event by event, in the record of the C struct ``msv_nav_meas`` (the
navigator's C header ``msvctl/nav.h``; issue 21's NAV_SPEC.md, "SIL sensors"): ``usbl``
(acoustic position fixes, NED m), ``dvl`` (body velocity u v w, m/s), ``depth`` (pressure
depth, m, down +) and ``ahrs`` (attitude phi theta psi, rad, and body rates p q r, rad/s).
The ``accel`` input of the record is not a sensor: always zeros with ``accel_valid = 0``.
Reference: docs/nav_sensors.md.

Scenario table (optional), or a named suite file ``msvctl/sensor_suites/<name>.toml``
holding the same keys (without ``suite``)::

    [nav_sensors]
    suite = "usbl_dvl_ahrs"   # optional: start from a bundled suite (or a .toml path);
                              #   every key below then overrides the suite's, key by key
    seed = 21                 # default: the run's seed (stream below)

    [nav_sensors.usbl]        # each sensor sub-table optional; absent: never valid
    enabled = true            # false: the sensor is off (to drop one of a suite's)
    rate = 1.0                # Hz (> 0): sample instants t_i = phase + i / rate
    phase = 0.0               # s, in [0, 1 / rate)
    latency = 1.0             # s (>= 0): taken at t_i, arrives at the first control
                              #   sample at or after t_i + latency
    hold = false              # sample-and-hold driver: the last delivery repeats at every
                              #   control sample, valid, with the age it was delivered with
    frozen = [[200.0, 205.0]] # frozen-driver windows [t0, t1) of control time, s: a
                              #   delivery in a window repeats the last one before it
    std = 0.3                 # m, fix std at zero range: one number or [x, y, z] (>= 0)
    range_std = 0.002         # extra std per metre of slant range (fraction, >= 0)
    transducer = [0, 0, 0]    # NED m, the surface transducer; default: straight above the
                              #   start, [x_0, y_0, 0] of the truth at k = 0
    components = ["x", "y", "z"]    # the fix components given (fix_valid bits 0 1 2)
    outlier_probability = 0.0 # probability per fix of a multipath jump, in [0, 1]
    outlier_magnitude = 0.0   # m, the jump's length (>= 0), in a random direction
    outlier_axes = ["x", "y", "z"]  # the axes the jump's direction spans

    [nav_sensors.dvl]         # rate latency phase hold frozen enabled as above, and
    std = 0.003               # m/s (>= 0), isotropic (u v w)
    speed_std = 0.003         # extra std per m/s of speed (fraction, >= 0)
    lock_loss = [[100.0, 110.0]]   # bottom-lock loss windows [t0, t1) of sample time, s
    lock_loss_rate = 0.0      # random losses: per second of locked time (>= 0), with
    lock_loss_mean = 5.0      #   the mean loss duration, s (> 0)
    seabed_depth = 300.0      # m (optional): with max_altitude, no lock where
    max_altitude = 200.0      #   seabed_depth - z > max_altitude (m, > 0)

    [nav_sensors.depth]       # rate latency phase hold frozen enabled as above, and
    std = 0.01                # m (>= 0)
    bias = 0.0                # m, a fixed bias
    bias_std = 0.0            # m (>= 0): std of a bias drawn once per run (added to bias)

    [nav_sensors.ahrs]        # rate latency phase hold frozen enabled as above, and
    att_std = 0.001           # rad (>= 0): one number or [phi, theta, psi]
    rate_std = 0.0005         # rad/s (>= 0): one number or [p, q, r]

Defaults of the timing keys per kind (rate Hz, latency s): usbl 1.0 and 1.0, dvl 5.0 and
0.0, depth 10.0 and 0.0, ahrs 20.0 and 0.0; ``phase`` 0, ``hold`` false, no ``frozen``
windows. Noise defaults are 0 (a sensor is exact unless told), except where a suite gives
them.

The measurement model, at a sample instant ``t`` of a sensor (the truth at ``t`` is the
linear interpolation between the control samples ``floor(t / dt)`` and the next; instants
within 1e-9 dt of a control sample take that sample's truth exactly):

- usbl: ``fix = p(t) + s * n + o``, per axis ``s = sqrt(std^2 + (range_std * rho)^2)``
  (independent errors: a fixed floor, and the bearing error growing with range), ``rho``
  the slant range from the transducer to the true ``p(t)``, reported as ``fix_range``;
  ``o`` the multipath jump: with probability ``outlier_probability``, ``outlier_magnitude``
  times a unit vector uniform on the sphere (circle, line) of ``outlier_axes``;
- dvl: ``dvl = v(t) + s * n``, ``s = sqrt(std^2 + (speed_std * |v(t)|)^2)``; no sample where
  bottom lock is lost (an explicit or random loss window holds ``t``, or the altitude
  limit);
- depth: ``depth = z(t) + b + std * n``, ``b = bias + bias_std * n_b``;
- ahrs: ``att = Theta(t) + att_std * n``, ``rates = omega(t) + rate_std * n`` (the
  attitude is not wrapped: the truth's own angles plus noise).

Delivery: sample ``t_i`` arrives at control sample ``k_i = ceil((t_i + latency) / dt)``
(with a 1e-9 tolerance for round-off, and never before the control sample its truth
needs), with ``*_age = k_i dt - t_i`` (>= 0). When several samples of a sensor arrive at
the same control sample only the newest is delivered (the record holds one). Then the
driver: inside a frozen window a delivery repeats the last delivered record bit for bit
(values and age; nothing delivered yet: nothing); with ``hold`` every control sample
without a delivery repeats the last one. ``*_valid`` is set where the record carries a
delivery (for usbl the bit mask of ``components``), clear otherwise; the values of a
record without a delivery are zeros.

Everything random is drawn at :meth:`NavSensors.start` (and so at
:meth:`NavSensors.realise`), as whole arrays over the ``M`` sample instants of a sensor
in ``[0, (n - 1) dt]`` (drawn whether or not they arrive within the run), from one
``numpy.random.default_rng([seed, 21, 1, j])`` per sensor (``j`` = 0 usbl, 1 dvl, 2 depth,
3 ahrs; a change to one sensor leaves the others' draws alone), in this order:

- usbl: the white noise ``standard_normal((M, 3))``; the outlier draws ``random(M)``
  (a jump where ``< outlier_probability``); their directions ``standard_normal((M, 3))``
  (restricted to ``outlier_axes`` and normalised);
- dvl: the white noise ``standard_normal((M, 3))``; then, with ``lock_loss_rate > 0``, the
  random loss windows, an alternating renewal process in continuous time from t = 0
  (locked first): chunks of ``K`` locked durations ``exponential(1 / rate, K)`` then ``K``
  loss durations ``exponential(lock_loss_mean, K)``, chunk after chunk until the end of
  the run (``K = ceil(1.5 T / (1 / rate + mean)) + 16``, ``T = (n - 1) dt``);
- depth: the bias draw ``standard_normal()``; the white noise ``standard_normal(M)``;
- ahrs: the attitude noise ``standard_normal((M, 3))``; the rate noise
  ``standard_normal((M, 3))``.

:meth:`NavSensors.realise` measures a whole known truth (arrays on the control grid) at
once; :meth:`NavSensors.start` returns a :class:`NavSensorStream` for a closed loop, which
knows the truth only up to the current sample (``measure(k, eta_k, nu_k)``, k = 0, 1, ...)
and holds the measurements in flight: on the same truth both give the same numbers, bit
for bit (every value is computed with the same elementwise operations).
"""

from __future__ import annotations

import dataclasses
import math
import os
from collections.abc import Mapping
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from msvctl._config import ConfigTable, bundled_names, is_path, read_toml
from msvctl.errors import ConfigError

__all__ = [
    "KINDS",
    "MEAS_FIELDS",
    "AhrsSpec",
    "DepthSpec",
    "DvlSpec",
    "NavMeasRun",
    "NavSensorStream",
    "NavSensors",
    "UsblSpec",
    "list_suites",
    "load_suite",
    "parse_nav_sensors",
]

Array = NDArray[np.float64]

#: Sensor kinds, in the order of their seed streams.
KINDS = ("usbl", "dvl", "depth", "ahrs")
#: Seed-stream tag of the navigation sensors (see the module docstring).
SEED_STREAM_NAV = (21, 1)
#: The fields of ``msv_nav_meas``, in the C struct's order (vectors have 3 entries).
MEAS_FIELDS = (
    "fix_valid", "dvl_valid", "depth_valid", "ahrs_valid", "accel_valid",
    "fix", "fix_age", "fix_range",
    "dvl", "dvl_age",
    "depth", "depth_age",
    "att", "rates", "ahrs_age",
    "accel",
)  # fmt: skip
_VALID = ("fix_valid", "dvl_valid", "depth_valid", "ahrs_valid", "accel_valid")
_VECTORS = ("fix", "dvl", "att", "rates", "accel")
_AXES = ("x", "y", "z")
#: Relative tolerance (of dt) of the sample-instant arithmetic (module docstring).
_TOL = 1e-9

Window = tuple[float, float]


# ---------------------------------------------------------------------------------------
# Specifications
# ---------------------------------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class UsblSpec:
    """The ``usbl`` sensor: acoustic position fixes (see the module docstring)."""

    rate: float = 1.0  #: Hz
    phase: float = 0.0  #: s
    latency: float = 1.0  #: s
    hold: bool = False
    frozen: tuple[Window, ...] = ()
    std: tuple[float, float, float] = (0.0, 0.0, 0.0)  #: m, at zero range
    range_std: float = 0.0  #: extra std per metre of slant range
    transducer: tuple[float, float, float] | None = None  #: NED m; None: above the start
    components: tuple[int, ...] = (0, 1, 2)  #: axes given (fix_valid bits)
    outlier_probability: float = 0.0
    outlier_magnitude: float = 0.0  #: m
    outlier_axes: tuple[int, ...] = (0, 1, 2)


@dataclasses.dataclass(frozen=True)
class DvlSpec:
    """The ``dvl`` sensor: body velocity over the seabed (see the module docstring)."""

    rate: float = 5.0
    phase: float = 0.0
    latency: float = 0.0
    hold: bool = False
    frozen: tuple[Window, ...] = ()
    std: float = 0.0  #: m/s
    speed_std: float = 0.0  #: extra std per m/s of speed
    lock_loss: tuple[Window, ...] = ()  #: explicit loss windows [t0, t1), s
    lock_loss_rate: float = 0.0  #: random losses per second of locked time
    lock_loss_mean: float = 5.0  #: s, mean random loss duration
    seabed_depth: float | None = None  #: m
    max_altitude: float | None = None  #: m


@dataclasses.dataclass(frozen=True)
class DepthSpec:
    """The ``depth`` sensor: pressure depth with a bias (see the module docstring)."""

    rate: float = 10.0
    phase: float = 0.0
    latency: float = 0.0
    hold: bool = False
    frozen: tuple[Window, ...] = ()
    std: float = 0.0  #: m
    bias: float = 0.0  #: m
    bias_std: float = 0.0  #: m


@dataclasses.dataclass(frozen=True)
class AhrsSpec:
    """The ``ahrs`` sensor: attitude and body rates (see the module docstring)."""

    rate: float = 20.0
    phase: float = 0.0
    latency: float = 0.0
    hold: bool = False
    frozen: tuple[Window, ...] = ()
    att_std: tuple[float, float, float] = (0.0, 0.0, 0.0)  #: rad
    rate_std: tuple[float, float, float] = (0.0, 0.0, 0.0)  #: rad/s


Spec = UsblSpec | DvlSpec | DepthSpec | AhrsSpec


# ---------------------------------------------------------------------------------------
# The record
# ---------------------------------------------------------------------------------------


@dataclasses.dataclass
class NavMeasRun:
    """One run's navigation measurements: per control sample k, the ``msv_nav_meas``
    fields (valid flags uint8 (N,), vectors float (N, 3), scalars float (N,))."""

    fix_valid: NDArray[np.uint8]
    dvl_valid: NDArray[np.uint8]
    depth_valid: NDArray[np.uint8]
    ahrs_valid: NDArray[np.uint8]
    accel_valid: NDArray[np.uint8]
    fix: Array
    fix_age: Array
    fix_range: Array
    dvl: Array
    dvl_age: Array
    depth: Array
    depth_age: Array
    att: Array
    rates: Array
    ahrs_age: Array
    accel: Array
    depth_bias: float = 0.0  #: the depth sensor's bias in this run, m (not a record field)

    @classmethod
    def zeros(cls, n: int) -> NavMeasRun:
        """A run of ``n`` samples with nothing valid."""
        kw: dict[str, Any] = {}
        for f in MEAS_FIELDS:
            if f in _VALID:
                kw[f] = np.zeros(n, dtype=np.uint8)
            elif f in _VECTORS:
                kw[f] = np.zeros((n, 3))
            else:
                kw[f] = np.zeros(n)
        return cls(**kw)

    @property
    def n(self) -> int:
        """Number of control samples."""
        return int(self.fix_valid.shape[0])

    def record(self, k: int) -> dict[str, Any]:
        """The record of sample ``k`` as :meth:`NavSensorStream.measure` returns it."""
        out: dict[str, Any] = {}
        for f in MEAS_FIELDS:
            v = getattr(self, f)[k]
            out[f] = v.copy() if f in _VECTORS else (int(v) if f in _VALID else float(v))
        return out


# ---------------------------------------------------------------------------------------
# Realisation: the truth-independent schedule and draws of one sensor
# ---------------------------------------------------------------------------------------


@dataclasses.dataclass
class _Plan:
    """Sample instants, their arrival samples, interpolation weights and random draws."""

    kind: str
    spec: Any
    t: Array  # (M,) sample instants, s
    arrive: NDArray[np.int64]  # (M,) control sample of arrival (> n - 1: never)
    age: Array  # (M,) s
    lo: NDArray[np.int64]  # (M,) truth rows and weight of the interpolation
    hi: NDArray[np.int64]
    w: Array
    draws: dict[str, Any]
    frozen: NDArray[np.bool_]  # (N,) control samples inside a frozen window


def _plan(kind: str, spec: Any, n: int, dt: float, rng: np.random.Generator) -> _Plan:
    t_end = (n - 1) * dt
    period = 1.0 / spec.rate
    m = math.floor((t_end - spec.phase) / period + _TOL) + 1 if spec.phase <= t_end else 0
    i = np.arange(max(m, 0), dtype=np.float64)
    t = spec.phase + i * period
    x = t / dt
    lo = np.floor(x + _TOL).astype(np.int64)
    frac = x - lo
    w = np.where(frac < _TOL, 0.0, frac)
    lo = np.minimum(lo, n - 1)
    hi = np.where(w > 0.0, np.minimum(lo + 1, n - 1), lo)
    w = np.where(hi == lo, 0.0, w)
    arrive = np.ceil((t + spec.latency) / dt - _TOL).astype(np.int64)
    arrive = np.maximum(arrive, hi)
    age = np.maximum(arrive * dt - t, 0.0)
    draws: dict[str, Any] = {}
    if kind == "usbl":
        draws["white"] = rng.standard_normal((m, 3))
        u = rng.random(m)
        g = rng.standard_normal((m, 3))
        mask = np.zeros(3)
        mask[list(spec.outlier_axes)] = 1.0
        g = g * mask
        norm = np.sqrt(g[:, 0] * g[:, 0] + g[:, 1] * g[:, 1] + g[:, 2] * g[:, 2])
        jump = u < spec.outlier_probability
        safe = np.where(norm > 0.0, norm, 1.0)
        draws["outlier"] = jump
        draws["jump"] = np.where(jump[:, None], spec.outlier_magnitude * g / safe[:, None], 0.0)
    elif kind == "dvl":
        draws["white"] = rng.standard_normal((m, 3))
        lost = np.zeros(m, dtype=bool)
        for t0, t1 in spec.lock_loss:
            lost |= (t >= t0) & (t < t1)
        windows: list[Window] = []
        if spec.lock_loss_rate > 0.0:
            windows = _renewal_windows(t_end, spec.lock_loss_rate, spec.lock_loss_mean, rng)
            for t0, t1 in windows:
                lost |= (t >= t0) & (t < t1)
        draws["lost"] = lost
        draws["random_windows"] = tuple(windows)
    elif kind == "depth":
        draws["bias"] = spec.bias + spec.bias_std * float(rng.standard_normal())
        draws["white"] = rng.standard_normal(m)
    else:
        draws["att"] = rng.standard_normal((m, 3))
        draws["rates"] = rng.standard_normal((m, 3))
    tk = np.arange(n) * dt
    frozen = np.zeros(n, dtype=bool)
    for t0, t1 in spec.frozen:
        frozen |= (tk >= t0) & (tk < t1)
    return _Plan(kind, spec, t, arrive, age, lo, hi, w, draws, frozen)


def _renewal_windows(
    t_end: float, rate: float, mean: float, rng: np.random.Generator
) -> list[Window]:
    """Loss windows [t0, t1) of an alternating renewal process on [0, t_end] (locked first)."""
    k = math.ceil(1.5 * t_end / (1.0 / rate + mean)) + 16
    out: list[Window] = []
    pos = 0.0
    while pos <= t_end:
        up = rng.exponential(1.0 / rate, k)
        down = rng.exponential(mean, k)
        for a, b in zip(up, down, strict=True):
            t0 = pos + float(a)
            t1 = t0 + float(b)
            pos = t1
            if t0 <= t_end:
                out.append((t0, t1))
    return out


def _lerp(truth: Array, p: _Plan, sel: Any) -> Array:
    """The truth (rows of the control grid) at the sample instants ``sel`` of ``p``."""
    a = truth[p.lo[sel]]
    b = truth[p.hi[sel]]
    w = p.w[sel]
    return a + w[:, None] * (b - a)


def _values(p: _Plan, sel: Any, eta: Array, nu: Array, transducer: Array) -> dict[str, Array]:
    """The measured values at the sample instants ``sel`` (an index array), and their
    validity (``ok``), from truth arrays that hold at least the rows they need."""
    d = p.draws
    s = p.spec
    if p.kind == "usbl":
        pos = _lerp(eta[:, :3], p, sel)
        r = pos - transducer
        rho = np.sqrt(r[:, 0] * r[:, 0] + r[:, 1] * r[:, 1] + r[:, 2] * r[:, 2])
        base = np.asarray(s.std, dtype=float)
        sr = s.range_std * rho
        sig = np.sqrt(base * base + (sr * sr)[:, None])
        fix = pos + sig * d["white"][sel] + d["jump"][sel]
        keep = np.zeros(3)
        keep[list(s.components)] = 1.0
        return {"fix": fix * keep, "fix_range": rho, "ok": np.ones(len(rho), dtype=bool)}
    if p.kind == "dvl":
        v = _lerp(nu[:, :3], p, sel)
        speed = np.sqrt(v[:, 0] * v[:, 0] + v[:, 1] * v[:, 1] + v[:, 2] * v[:, 2])
        ss = s.speed_std * speed
        sig = np.sqrt(s.std * s.std + ss * ss)
        ok = ~d["lost"][sel]
        if s.seabed_depth is not None and s.max_altitude is not None:
            z = _lerp(eta[:, 2:3], p, sel)[:, 0]
            ok &= (s.seabed_depth - z) <= s.max_altitude
        return {"dvl": v + sig[:, None] * d["white"][sel], "ok": ok}
    if p.kind == "depth":
        z = _lerp(eta[:, 2:3], p, sel)[:, 0]
        out = z + d["bias"] + s.std * d["white"][sel]
        return {"depth": out, "ok": np.ones(len(out), dtype=bool)}
    att = _lerp(eta[:, 3:6], p, sel) + np.asarray(s.att_std) * d["att"][sel]
    rates = _lerp(nu[:, 3:6], p, sel) + np.asarray(s.rate_std) * d["rates"][sel]
    return {"att": att, "rates": rates, "ok": np.ones(len(att), dtype=bool)}


_FIELDS_OF = {
    "usbl": ("fix_valid", ("fix", "fix_range"), "fix_age"),
    "dvl": ("dvl_valid", ("dvl",), "dvl_age"),
    "depth": ("depth_valid", ("depth",), "depth_age"),
    "ahrs": ("ahrs_valid", ("att", "rates"), "ahrs_age"),
}


def _valid_code(p: _Plan) -> int:
    if p.kind == "usbl":
        return sum(1 << j for j in p.spec.components)
    return 1


class _Driver:
    """The driver of one sensor: newest delivery, frozen windows, sample-and-hold."""

    def __init__(self, p: _Plan) -> None:
        self.frozen = p.frozen
        self.hold = bool(p.spec.hold)
        self.last = -1  # sample index of the last delivered record

    def step(self, k: int, new: int) -> int:
        """The sample index the record of control sample ``k`` carries (-1: none), given
        the newest valid sample arriving at ``k`` (-1: none)."""
        if new >= 0:
            out = self.last if self.frozen[k] else new
        else:
            out = self.last if self.hold else -1
        if out >= 0:
            self.last = out
        return out


def _transducer(spec: Any, eta0: Array) -> Array:
    """The USBL's transducer position (zeros for the other kinds: not used)."""
    if not isinstance(spec, UsblSpec):
        return np.zeros(3)
    if spec.transducer is not None:
        return np.asarray(spec.transducer, dtype=float)
    return np.array([float(eta0[0]), float(eta0[1]), 0.0])


# ---------------------------------------------------------------------------------------
# The suite
# ---------------------------------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class NavSensors:
    """A navigation sensor suite (``[nav_sensors]``); a sensor that is None is absent."""

    usbl: UsblSpec | None = None
    dvl: DvlSpec | None = None
    depth: DepthSpec | None = None
    ahrs: AhrsSpec | None = None
    seed: int | None = None
    suite: str | None = None  #: the suite it started from, for the record

    def _seed(self, seed: int | None) -> int:
        s = self.seed if self.seed is not None else seed
        if s is None:
            raise ValueError("nav_sensors: no seed (give [nav_sensors].seed or a run seed)")
        return int(s)

    def _plans(self, n: int, dt: float, seed: int | None) -> list[_Plan]:
        if n < 1 or not (math.isfinite(dt) and dt > 0.0):
            raise ValueError(f"need n >= 1 and dt > 0, got n = {n}, dt = {dt}")
        s = self._seed(seed)
        plans = []
        for j, kind in enumerate(KINDS):
            spec = getattr(self, kind)
            if spec is None:
                continue
            rng = np.random.default_rng([s, *SEED_STREAM_NAV, j])
            plans.append(_plan(kind, spec, n, dt, rng))
        return plans

    def shifted(self, offset: float) -> NavSensors:
        """The suite with every explicit window (``frozen``, ``lock_loss``) ``offset`` s
        later: the suite of a stream that starts ``offset`` s before the run (the
        navigator's pre-roll, :mod:`msvctl.scenario.navigation`), whose windows stay at
        their times of the run."""
        def move(ws: tuple[Window, ...]) -> tuple[Window, ...]:
            return tuple((a + offset, b + offset) for a, b in ws)

        out: dict[str, Any] = {}
        for kind in KINDS:
            spec = getattr(self, kind)
            if spec is None:
                continue
            extra = {"lock_loss": move(spec.lock_loss)} if kind == "dvl" else {}
            out[kind] = dataclasses.replace(spec, frozen=move(spec.frozen), **extra)
        return dataclasses.replace(self, **out)

    def start(self, dt: float, n_steps: int, seed: int | None = None) -> NavSensorStream:
        """Draw everything random for ``n_steps`` control samples at ``dt`` and return the
        per-sample stream of a closed loop (``seed``: used when the table has none)."""
        return NavSensorStream(self._plans(n_steps, dt, seed), n_steps, dt)

    def realise(
        self, truth_eta: ArrayLike, truth_nu: ArrayLike, dt: float, seed: int | None = None
    ) -> NavMeasRun:
        """The measurements of a whole known truth: ``truth_eta``, ``truth_nu`` (N, 6) on
        the control grid ``t_k = k dt`` (see the module docstring)."""
        eta = np.asarray(truth_eta, dtype=float)
        nu = np.asarray(truth_nu, dtype=float)
        if eta.ndim != 2 or eta.shape[1] != 6 or nu.shape != eta.shape:
            raise ValueError(
                f"truth_eta, truth_nu: need two (N, 6) arrays, got {eta.shape}, {nu.shape}"
            )
        n = eta.shape[0]
        run = NavMeasRun.zeros(n)
        for p in self._plans(n, dt, seed):
            vfield, fields, afield = _FIELDS_OF[p.kind]
            idx = np.flatnonzero(p.arrive <= n - 1)
            vals = _values(p, idx, eta, nu, _transducer(p.spec, eta[0]))
            ok = idx[vals["ok"]]
            newest = np.full(n, -1, dtype=np.int64)
            newest[p.arrive[ok]] = ok  # increasing sample index: the newest wins
            drv = _Driver(p)
            src = np.array([drv.step(k, int(newest[k])) for k in range(n)], dtype=np.int64)
            have = src >= 0
            # values per sample index (rows of idx) -> per control sample
            row = np.full(len(p.t), -1, dtype=np.int64)
            row[idx] = np.arange(len(idx))
            r = row[src[have]]
            getattr(run, vfield)[have] = _valid_code(p)
            getattr(run, afield)[have] = p.age[src[have]]
            for f in fields:
                getattr(run, f)[have] = vals[f][r]
            if p.kind == "depth":
                run.depth_bias = float(p.draws["bias"])
        return run


class NavSensorStream:
    """The sensors of one closed-loop run, sample by sample (:meth:`NavSensors.start`).

    Holds the truth seen so far and the measurements in flight; :meth:`measure` must be
    called for k = 0, 1, ..., n_steps - 1 in order.
    """

    def __init__(self, plans: list[_Plan], n: int, dt: float) -> None:
        self._plans = plans
        self._drivers = [_Driver(p) for p in plans]
        self._next = [0 for _ in plans]  # first sample index not yet arrived
        self._vals: list[dict[str, Array]] = [
            {f: np.zeros((len(p.t), 3)) if f in _VECTORS else np.zeros(len(p.t))
             for f in _FIELDS_OF[p.kind][1]}
            for p in plans
        ]  # fmt: skip
        self._eta = np.zeros((n, 6))
        self._nu = np.zeros((n, 6))
        self._k = 0
        self._transducer: list[Array] = []
        self.n = n
        self.dt = dt
        self.depth_bias = next(
            (float(p.draws["bias"]) for p in plans if p.kind == "depth"), 0.0
        )

    def measure(self, k: int, eta_true_k: ArrayLike, nu_true_k: ArrayLike) -> dict[str, Any]:
        """The ``msv_nav_meas`` record of control sample ``k`` from the truth at ``k``:
        valid flags int, vectors float (3,) arrays, the rest float."""
        if k != self._k:
            raise ValueError(f"measure: samples must come in order, expected k = {self._k}")
        if k >= self.n:
            raise ValueError(f"measure: k = {k} is past the run's {self.n} samples")
        eta = np.asarray(eta_true_k, dtype=float)
        nu = np.asarray(nu_true_k, dtype=float)
        if eta.shape != (6,) or nu.shape != (6,):
            raise ValueError(f"measure: need eta, nu of shape (6,), got {eta.shape}, {nu.shape}")
        self._eta[k] = eta
        self._nu[k] = nu
        self._k += 1
        if k == 0:
            self._transducer = [_transducer(p.spec, self._eta[0]) for p in self._plans]
        rec: dict[str, Any] = {
            f: np.zeros(3) if f in _VECTORS else (0 if f in _VALID else 0.0) for f in MEAS_FIELDS
        }
        for j, p in enumerate(self._plans):
            vfield, fields, afield = _FIELDS_OF[p.kind]
            i0 = self._next[j]
            i1 = i0
            while i1 < len(p.t) and p.arrive[i1] <= k:
                i1 += 1
            self._next[j] = i1
            new = -1
            if i1 > i0:
                sel = np.arange(i0, i1)
                vals = _values(p, sel, self._eta, self._nu, self._transducer[j])
                for f in fields:
                    self._vals[j][f][i0:i1] = vals[f]
                ok = sel[vals["ok"]]
                if len(ok):
                    new = int(ok[-1])
            src = self._drivers[j].step(k, new)
            if src >= 0:
                rec[vfield] = _valid_code(p)
                rec[afield] = float(p.age[src])
                for f in fields:
                    v = self._vals[j][f][src]
                    rec[f] = v.copy() if f in _VECTORS else float(v)
        return rec


# ---------------------------------------------------------------------------------------
# Parsing
# ---------------------------------------------------------------------------------------

SUITE_FOLDER = "sensor_suites"
_SPECS: dict[str, type] = {"usbl": UsblSpec, "dvl": DvlSpec, "depth": DepthSpec, "ahrs": AhrsSpec}


def list_suites() -> list[str]:
    """Names of the bundled sensor suites (``msvctl/sensor_suites/*.toml``)."""
    return bundled_names(SUITE_FOLDER)


def _windows(c: ConfigTable, key: str) -> tuple[Window, ...]:
    if not c.has(key):
        c.raw(key, None)
        return ()
    raw = c.raw(key)
    if isinstance(raw, list) and not raw:
        return ()
    w = c.array(key, (-1, 2), nonnegative=True)
    out = []
    for j, (t0, t1) in enumerate(w):
        if not t1 > t0:
            raise ConfigError(c.field(key), f"entry {j}: need t0 < t1, got {[t0, t1]}")
        out.append((float(t0), float(t1)))
    return tuple(out)


def _axes(c: ConfigTable, key: str, default: tuple[int, ...]) -> tuple[int, ...]:
    if not c.has(key):
        c.raw(key, None)
        return default
    raw = c.raw(key)
    name = c.field(key)
    if not isinstance(raw, list) or not raw or not all(isinstance(a, str) for a in raw):
        raise ConfigError(name, f"must be a non-empty list of axis names (x, y, z), got {raw!r}")
    for a in raw:
        if a not in _AXES:
            raise ConfigError(name, f"unknown axis {a!r}; known: x, y, z")
    if len(set(raw)) != len(raw):
        raise ConfigError(name, f"repeats an axis: {raw!r}")
    return tuple(sorted(_AXES.index(a) for a in raw))


def _vec3(
    c: ConfigTable, key: str, default: tuple[float, float, float], *, nonnegative: bool = True
) -> tuple[float, float, float]:
    a = c.array(key, (3,), list(default), nonnegative=nonnegative, scalar_ok=True)
    return (float(a[0]), float(a[1]), float(a[2]))


def _parse_sensor(kind: str, table: Any, prefix: str) -> Spec | None:
    c = ConfigTable(table, prefix)
    d = _SPECS[kind]()
    enabled = c.boolean("enabled", True)
    rate = c.number("rate", d.rate, positive=True)
    phase = c.number("phase", d.phase, nonnegative=True)
    if phase >= 1.0 / rate:
        raise ConfigError(c.field("phase"), f"must be < 1 / rate = {1.0 / rate} s, got {phase}")
    common: dict[str, Any] = {
        "rate": rate,
        "phase": phase,
        "latency": c.number("latency", d.latency, nonnegative=True),
        "hold": c.boolean("hold", d.hold),
        "frozen": _windows(c, "frozen"),
    }
    if kind == "usbl":
        trans = None
        if c.has("transducer"):
            trans = _vec3(c, "transducer", (0.0, 0.0, 0.0), nonnegative=False)
        prob = c.number("outlier_probability", 0.0, nonnegative=True)
        if prob > 1.0:
            raise ConfigError(c.field("outlier_probability"), f"must be <= 1, got {prob}")
        spec: Spec = UsblSpec(
            **common,
            std=_vec3(c, "std", d.std),
            range_std=c.number("range_std", 0.0, nonnegative=True),
            transducer=trans,
            components=_axes(c, "components", d.components),
            outlier_probability=prob,
            outlier_magnitude=c.number("outlier_magnitude", 0.0, nonnegative=True),
            outlier_axes=_axes(c, "outlier_axes", d.outlier_axes),
        )
    elif kind == "dvl":
        seabed = c.number("seabed_depth") if c.has("seabed_depth") else None
        max_alt = c.number("max_altitude", positive=True) if c.has("max_altitude") else None
        if (seabed is None) != (max_alt is None):
            missing = "max_altitude" if max_alt is None else "seabed_depth"
            raise ConfigError(c.field(missing), "give seabed_depth and max_altitude together")
        spec = DvlSpec(
            **common,
            std=c.number("std", 0.0, nonnegative=True),
            speed_std=c.number("speed_std", 0.0, nonnegative=True),
            lock_loss=_windows(c, "lock_loss"),
            lock_loss_rate=c.number("lock_loss_rate", 0.0, nonnegative=True),
            lock_loss_mean=c.number("lock_loss_mean", d.lock_loss_mean, positive=True),
            seabed_depth=seabed,
            max_altitude=max_alt,
        )
    elif kind == "depth":
        spec = DepthSpec(
            **common,
            std=c.number("std", 0.0, nonnegative=True),
            bias=c.number("bias", 0.0),
            bias_std=c.number("bias_std", 0.0, nonnegative=True),
        )
    else:
        spec = AhrsSpec(
            **common,
            att_std=_vec3(c, "att_std", d.att_std),
            rate_std=_vec3(c, "rate_std", d.rate_std),
        )
    c.finish()
    return spec if enabled else None


def load_suite(name_or_path: str | os.PathLike[str]) -> dict[str, Any]:
    """The raw table of a bundled suite (``msvctl/sensor_suites/<name>.toml``) or a suite
    file path (ConfigError for an unknown name, bad TOML or a ``suite`` key inside)."""
    data, source, _ = read_toml(name_or_path, SUITE_FOLDER, "sensor suite")
    if "suite" in data:
        raise ConfigError("suite", "a suite file cannot name another suite", source)
    return data


def _merge(base: Mapping[str, Any], over: Mapping[str, Any]) -> dict[str, Any]:
    out = dict(base)
    for key, v in over.items():
        if key in KINDS and isinstance(v, Mapping) and isinstance(out.get(key), Mapping):
            out[key] = {**out[key], **v}
        else:
            out[key] = v
    return out


def parse_nav_sensors(table: Any, prefix: str = "nav_sensors") -> NavSensors:
    """Validate a ``[nav_sensors]`` table (or a suite file's table): ``suite = "name"``
    starts from a bundled suite (or a suite file path), the table's keys override its,
    key by key inside each sensor's sub-table. Errors name the field (``prefix.dvl.std``);
    an error in the suite's own values carries the suite file as its source."""
    c0 = ConfigTable(table, prefix)
    suite = None
    source = None
    merged: dict[str, Any] = dict(table)
    if c0.has("suite"):
        suite = c0.string("suite", nonempty=True)
        merged.pop("suite")
        try:
            base = load_suite(suite)
        except ConfigError as exc:
            if exc.field:
                raise
            raise ConfigError(c0.field("suite"), exc.message, exc.source) from None
        source = suite if is_path(suite) else f"sensor_suites/{suite}.toml"
        try:
            _parse_body(base, prefix)
        except ConfigError as exc:
            raise ConfigError(exc.field, exc.message, exc.source or source) from None
        merged = _merge(base, merged)
    out = _parse_body(merged, prefix)
    return dataclasses.replace(out, suite=suite)


def _parse_body(table: Mapping[str, Any], prefix: str) -> NavSensors:
    c = ConfigTable(table, prefix)
    seed = c.integer("seed", minimum=0) if c.has("seed") else None
    specs: dict[str, Any] = {}
    for kind in KINDS:
        if c.has(kind):
            specs[kind] = _parse_sensor(kind, c.raw(kind), c.field(kind))
    c.finish()
    return NavSensors(**specs, seed=seed)
