"""Sensor models for software-in-the-loop runs: what the controller measures of (eta, nu).

Twelve channels, in the order of ``[eta, nu]``: x y z phi theta psi u v w p q r, in four
groups of three: ``position`` (x y z, NED, m), ``attitude`` (phi theta psi, rad),
``velocity`` (u v w, body, m/s) and ``angular_rate`` (p q r, body, rad/s).

Scenario table (optional; without it the controller sees the true state)::

    [sensors]
    seed = 11                    # default: the scenario seed (stream below)
    [sensors.position]           # one sub-table per group, each optional; every key takes
    noise_std = [0.05, 0.05, 0.01]   # one number or 3 (one per channel), defaults 0:
    bias = 0.0                   #   white noise std; constant bias;
    bias_std = 0.0               #   std of a bias drawn once per run (added to bias);
    random_walk = 0.0            #   random-walk rate std, unit / sqrt(s);
    quantisation = 0.0           #   output step (0 = none);
    latency = 0                  #   delay in samples (integer >= 0, one per group)
    [sensors.attitude]           # same keys, rad
    [sensors.velocity]           # same keys, m/s
    [sensors.angular_rate]       # same keys, rad/s

    [[sensors.dropouts]]         # drop-out bursts, any number
    channels = ["velocity"]      # group names and/or channel names (e.g. "u", "psi"), or
                                 #   ["all"]
    kind = "nan"                 # "nan": the sample is NaN; "freeze": the last output repeats
    windows = [[100.0, 102.0]]   # explicit bursts [t0, t1) in s, and/or random ones:
    rate = 0.01                  #   bursts per second of working time (> 0), with
    mean_duration = 0.5          #   the mean burst length, s (>= dt)

The measurement at controller instant k (``t_k = k dt``) of channel j is
``y_k = Q(x_{k - L} + b + r_k + n_k)``: ``x`` the truth, delayed by the latency ``L``
samples (``x_0`` before the start), ``b`` the bias, ``r_k`` the random walk
(``r_0 = 0``, increments ``N(0, sigma_rw^2 dt)``), ``n_k`` white ``N(0, sigma^2)``, ``Q``
rounding to a multiple of the quantisation step. Then drop-outs: a NaN burst replaces
``y_k`` by NaN; a freeze burst repeats the last output before the burst (NaN included; a
burst at k = 0 repeats the k = 0 value). NaN wins where both kinds overlap.

Random bursts are an alternating renewal process on the sample grid: working runs of
geometric length with mean ``1 / p`` samples, ``p = 1 - exp(-rate dt)``, and bursts of
geometric length with mean ``mean_duration / dt`` samples; the run starts working. The long-
run dropped fraction is then ``mean_duration / (mean_duration + dt / p)``.

Everything random is drawn when a run is realised (:meth:`SensorConfig.realise`), as whole
arrays, from ``numpy.random.default_rng`` seeded with ``[seed, 8, 2]``, in this order: the
drawn biases (12), the white noise (N, 12), the random-walk increments (N - 1, 12), then the
random bursts entry by entry. A :class:`SensorRun` holds the arrays (the additive error, the
drop-out codes, latency and quantisation per channel): the SIL loop consumes them one sample
at a time (:meth:`SensorRun.measure`), :meth:`SensorRun.apply` does a whole known truth at
once, with the same result.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from msvctl._config import ConfigTable
from msvctl.errors import ConfigError

__all__ = [
    "CHANNELS",
    "GROUPS",
    "DropoutSpec",
    "SensorConfig",
    "SensorRun",
    "parse_sensors",
]

Array = NDArray[np.float64]

#: Channel names in the order of [eta, nu].
CHANNELS = ("x", "y", "z", "phi", "theta", "psi", "u", "v", "w", "p", "q", "r")
#: Groups of three channels (first channel index).
GROUPS = {"position": 0, "attitude": 3, "velocity": 6, "angular_rate": 9}
#: Seed-stream tag of the sensors (see the module docstring).
SEED_STREAM_SENSORS = (8, 2)
DROPOUT_KINDS = ("nan", "freeze")

#: Drop-out codes in :attr:`SensorRun.dropout`.
OK, NAN, FREEZE = 0, 1, 2

_KEYS = ("noise_std", "bias", "bias_std", "random_walk", "quantisation")


@dataclasses.dataclass(frozen=True)
class DropoutSpec:
    """One ``[[sensors.dropouts]]`` entry."""

    channels: tuple[int, ...]
    kind: str
    windows: tuple[tuple[float, float], ...] = ()
    rate: float | None = None
    mean_duration: float | None = None


@dataclasses.dataclass(frozen=True)
class SensorConfig:
    """The ``[sensors]`` table, per channel (12 values each, see the module docstring)."""

    noise_std: tuple[float, ...] = (0.0,) * 12
    bias: tuple[float, ...] = (0.0,) * 12
    bias_std: tuple[float, ...] = (0.0,) * 12
    random_walk: tuple[float, ...] = (0.0,) * 12
    quantisation: tuple[float, ...] = (0.0,) * 12
    latency: tuple[int, ...] = (0,) * 12
    dropouts: tuple[DropoutSpec, ...] = ()
    seed: int | None = None

    def realise(self, n: int, dt: float, seed: int | None = None) -> SensorRun:
        """Draw every random array for ``n`` samples at ``dt`` (see the module docstring).

        ``seed`` (the scenario's, or a campaign's) is used when the table has none.
        """
        if n < 1 or not (math.isfinite(dt) and dt > 0.0):
            raise ValueError(f"need n >= 1 and dt > 0, got n = {n}, dt = {dt}")
        s = self.seed if self.seed is not None else seed
        if s is None:
            raise ValueError("sensors: no seed (give [sensors].seed or a scenario seed)")
        rng = np.random.default_rng([int(s), *SEED_STREAM_SENSORS])
        bias = np.asarray(self.bias) + np.asarray(self.bias_std) * rng.standard_normal(12)
        white = rng.standard_normal((n, 12)) * np.asarray(self.noise_std)
        steps = rng.standard_normal((n - 1, 12)) * (np.asarray(self.random_walk) * math.sqrt(dt))
        walk = np.zeros((n, 12))
        np.cumsum(steps, axis=0, out=walk[1:])
        additive = bias + walk + white
        code = np.zeros((n, 12), dtype=np.int8)
        t = np.arange(n) * dt
        nan = np.zeros((n, 12), dtype=bool)
        frz = np.zeros((n, 12), dtype=bool)
        for spec in self.dropouts:
            burst = np.zeros(n, dtype=bool)
            for t0, t1 in spec.windows:
                burst |= (t >= t0) & (t < t1)
            if spec.rate is not None:
                assert spec.mean_duration is not None
                burst |= _renewal_bursts(n, dt, spec.rate, spec.mean_duration, rng)
            target = nan if spec.kind == "nan" else frz
            target[np.ix_(burst, list(spec.channels))] = True
        code[frz] = FREEZE
        code[nan] = NAN
        return SensorRun(
            additive=additive,
            dropout=code,
            latency=np.asarray(self.latency, dtype=np.int64),
            quantisation=np.asarray(self.quantisation, dtype=float),
            bias=bias,
        )


def _renewal_bursts(
    n: int, dt: float, rate: float, mean_duration: float, rng: np.random.Generator
) -> NDArray[np.bool_]:
    """Alternating working/burst runs of geometric lengths over n samples (burst = True)."""
    p = -math.expm1(-rate * dt)
    q = min(1.0, dt / mean_duration)
    cycle = 1.0 / p + 1.0 / q
    edges = np.zeros(n + 1, dtype=np.int64)
    pos = 0
    while pos < n:
        k = int(1.5 * (n - pos) / cycle) + 16
        good = rng.geometric(p, k)
        bad = rng.geometric(q, k)
        lengths = np.empty(2 * k, dtype=np.int64)
        lengths[0::2], lengths[1::2] = good, bad
        ends = pos + np.cumsum(lengths)
        starts = ends - lengths
        b_start = np.minimum(starts[1::2], n)
        b_end = np.minimum(ends[1::2], n)
        np.add.at(edges, b_start, 1)
        np.add.at(edges, b_end, -1)
        pos = int(ends[-1])
    return np.cumsum(edges[:n]) > 0


@dataclasses.dataclass
class SensorRun:
    """The realised errors of one run (see the module docstring); arrays (N, 12)."""

    additive: Array  #: b + r_k + n_k
    dropout: NDArray[np.int8]  #: OK / NAN / FREEZE per sample and channel
    latency: NDArray[np.int64]  #: (12,) samples
    quantisation: Array  #: (12,) step, 0 = none
    bias: Array  #: (12,) the bias of this run (constant + drawn)

    def __post_init__(self) -> None:
        self._hist = np.zeros_like(self.additive)
        self._last = np.zeros(12)
        self._cols = np.arange(12)

    @property
    def n(self) -> int:
        """Number of samples."""
        return int(self.additive.shape[0])

    def _quantise(self, x: Array) -> Array:
        q = self.quantisation
        return np.where(q > 0.0, np.round(x / np.where(q > 0.0, q, 1.0)) * q, x)

    def measure(self, k: int, eta: ArrayLike, nu: ArrayLike) -> tuple[Array, Array]:
        """The measured (eta, nu) at sample ``k`` from the truth at k (call k = 0, 1, ...)."""
        self._hist[k, :6] = eta
        self._hist[k, 6:] = nu
        x = self._hist[np.maximum(k - self.latency, 0), self._cols]
        y = self._quantise(x + self.additive[k])
        code = self.dropout[k]
        y = np.where(code == NAN, np.nan, y)
        if k > 0:
            y = np.where(code == FREEZE, self._last, y)
        self._last = y
        return y[:6].copy(), y[6:].copy()

    def apply(self, truth: ArrayLike) -> Array:
        """Measurements ``(N, 12)`` of a whole known truth ``(N, 12)`` (as :meth:`measure`)."""
        x = np.asarray(truth, dtype=float)
        if x.shape != self.additive.shape:
            raise ValueError(f"truth: must have shape {self.additive.shape}, got {x.shape}")
        rows = np.maximum(np.arange(self.n)[:, None] - self.latency[None, :], 0)
        y = self._quantise(x[rows, self._cols[None, :]] + self.additive)
        y[self.dropout == NAN] = np.nan
        frozen = self.dropout == FREEZE
        frozen[0] = False
        idx = np.where(frozen, 0, np.arange(self.n)[:, None])
        np.maximum.accumulate(idx, axis=0, out=idx)
        return y[idx, self._cols[None, :]]


def _channel_list(raw: Any, field: str) -> tuple[int, ...]:
    if not isinstance(raw, list) or not raw or not all(isinstance(x, str) for x in raw):
        raise ConfigError(field, f"must be a non-empty list of group or channel names, got {raw!r}")
    out: set[int] = set()
    for name in raw:
        if name == "all":
            out.update(range(12))
        elif name in GROUPS:
            out.update(range(GROUPS[name], GROUPS[name] + 3))
        elif name in CHANNELS:
            out.add(CHANNELS.index(name))
        else:
            known = ", ".join(["all", *GROUPS, *CHANNELS])
            raise ConfigError(field, f"unknown channel {name!r}; known: {known}")
    return tuple(sorted(out))


def _parse_dropout(raw: Any, i: int, dt: float) -> DropoutSpec:
    c = ConfigTable(raw, f"sensors.dropouts[{i}]")
    channels = _channel_list(c.raw("channels"), c.field("channels"))
    kind = c.string("kind", choices=DROPOUT_KINDS)
    windows: list[tuple[float, float]] = []
    if c.has("windows"):
        w = c.array("windows", (-1, 2), nonnegative=True)
        for j, (t0, t1) in enumerate(w):
            if not t1 > t0:
                raise ConfigError(c.field("windows"), f"entry {j}: need t0 < t1, got {[t0, t1]}")
            windows.append((float(t0), float(t1)))
    rate = mean = None
    if c.has("rate") or c.has("mean_duration"):
        rate = c.number("rate", positive=True)
        mean = c.number("mean_duration", positive=True)
        if mean < dt:
            raise ConfigError(c.field("mean_duration"), f"must be >= dt = {dt} s, got {mean}")
    if not windows and rate is None:
        raise ConfigError(c.field("windows"), "give windows, or rate and mean_duration")
    c.finish()
    return DropoutSpec(channels, kind, tuple(windows), rate, mean)


def parse_sensors(table: Any, dt: float) -> SensorConfig:
    """Validate the ``[sensors]`` table (``dt``: the controller sample time, s)."""
    c = ConfigTable(table, "sensors")
    per = {key: np.zeros(12) for key in _KEYS}
    latency = np.zeros(12, dtype=np.int64)
    for group, j0 in GROUPS.items():
        if not c.has(group):
            continue
        g = ConfigTable(c.raw(group), f"sensors.{group}")
        for key in _KEYS:
            per[key][j0 : j0 + 3] = g.array(
                key, (3,), 0.0, nonnegative=key != "bias", scalar_ok=True
            )
        latency[j0 : j0 + 3] = g.integer("latency", 0, minimum=0)
        g.finish()
    seed = c.integer("seed", minimum=0) if c.has("seed") else None
    raw = c.raw("dropouts", [])
    if not isinstance(raw, list):
        raise ConfigError("sensors.dropouts", "must be an array of tables ([[sensors.dropouts]])")
    dropouts = tuple(_parse_dropout(d, i, dt) for i, d in enumerate(raw))
    c.finish()
    return SensorConfig(
        **{key: tuple(float(x) for x in per[key]) for key in _KEYS},
        latency=tuple(int(x) for x in latency),
        dropouts=dropouts,
        seed=seed,
    )
