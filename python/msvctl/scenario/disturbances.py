"""External disturbances d(t) acting on the plant (letter eq. 1), in body axes.

Every disturbance maps times ``t`` (``(N,)``) to wrenches ``(N, 6)`` ordered
``[X Y Z K M N]`` (forces in N first, moments in N m second); a scalar ``t`` gives ``(6,)``.
All are deterministic functions of time once built, so the plant's RK4 sub-steps can
evaluate them anywhere.

Scenario ``[[disturbance]]`` entries (summed; none = zero disturbance). Indices in error
messages are 0-based, in file order (``disturbance[0]`` is the first entry):

``type = "harmonic"`` -- the letter's ``d_j(t) = sum_i A_i1[j] cos(w_i t + a_i)
  + A_i2[j] sin(w_i t + a_i)``. Either explicit: ``omegas`` (N_h, rad/s), ``phases`` (N_h,
  rad), ``cos_amplitudes`` and ``sin_amplitudes`` (N_h x 6, N or N m); or drawn:
  ``n_harmonics``, ``omega_range`` ([lo, hi] rad/s), ``amplitude_max`` (scalar or 6, N /
  N m), optional ``seed``: omegas uniform in the range, phases uniform in [0, 2 pi),
  amplitudes uniform in [-max, max] (see :meth:`Harmonic.draw`).

``type = "constant"`` -- ``values`` (6).

``type = "gauss_markov"`` -- first-order Gauss-Markov process per axis,
  ``dx = -x / T dt + sigma sqrt(2 / T) dW``: ``time_constant`` (T, s, scalar or 6, > 0),
  ``std`` (stationary sigma, scalar or 6, >= 0), ``step`` (grid step h, s), optional ``seed``.
  It is generated exactly on the grid ``t_k = k h`` covering [0, duration] by
  ``x_{k+1} = e^{-h/T} x_k + sigma sqrt(1 - e^{-2h/T}) w_k``, ``x_0 ~ N(0, sigma^2)``
  (stationary from the start), and interpolated linearly in between.

Seeds: an entry's own ``seed`` wins; otherwise the scenario seed ``s`` and the entry
index ``i`` seed ``numpy.random.default_rng([s, i])``.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from msvctl._config import ConfigTable, as_times
from msvctl.errors import ConfigError

__all__ = [
    "DISTURBANCE_TYPES",
    "Constant",
    "Disturbance",
    "GaussMarkov",
    "Harmonic",
    "Sum",
    "Zero",
    "make_disturbance",
]

Array = NDArray[np.float64]

DISTURBANCE_TYPES = ("harmonic", "constant", "gauss_markov")


class Disturbance(ABC):
    """A deterministic wrench d(t) in body axes."""

    def evaluate(self, t: ArrayLike) -> Array:
        """Return d(t): ``(N, 6)`` for ``t`` of shape ``(N,)``, ``(6,)`` for a scalar.

        Raises ``ValueError`` naming ``t`` for non-finite or out-of-range times.
        """
        ts, scalar = as_times(t)
        d = self._evaluate(ts)
        return d[0] if scalar else d

    @abstractmethod
    def _evaluate(self, t: Array) -> Array:
        """Evaluate at a 1-D array of finite times."""


class Zero(Disturbance):
    """No disturbance."""

    def _evaluate(self, t: Array) -> Array:
        return np.zeros((t.size, 6))


class Constant(Disturbance):
    """A constant wrench."""

    def __init__(self, values: ArrayLike) -> None:
        v = np.asarray(values, dtype=float)
        if v.shape != (6,) or not np.all(np.isfinite(v)):
            raise ValueError(f"values: must be 6 finite numbers, got {v!r}")
        self.values = v.copy()

    def _evaluate(self, t: Array) -> Array:
        return np.tile(self.values, (t.size, 1))


class Harmonic(Disturbance):
    """Sum of harmonics, the letter's d_j(t) (see the module docstring).

    Args:
        cos_amplitudes: ``A_i1``, shape ``(N_h, 6)``.
        sin_amplitudes: ``A_i2``, shape ``(N_h, 6)``.
        omegas: ``w_i`` (rad/s), shape ``(N_h,)``.
        phases: ``a_i`` (rad), shape ``(N_h,)``.
    """

    def __init__(
        self,
        cos_amplitudes: ArrayLike,
        sin_amplitudes: ArrayLike,
        omegas: ArrayLike,
        phases: ArrayLike,
    ) -> None:
        w = np.asarray(omegas, dtype=float)
        a = np.asarray(phases, dtype=float)
        A1 = np.asarray(cos_amplitudes, dtype=float)
        A2 = np.asarray(sin_amplitudes, dtype=float)
        if w.ndim != 1 or w.size < 1:
            raise ValueError(f"omegas: must be a non-empty 1-D array, got shape {w.shape}")
        n = w.size
        for name, x, shape in (
            ("phases", a, (n,)),
            ("cos_amplitudes", A1, (n, 6)),
            ("sin_amplitudes", A2, (n, 6)),
        ):
            if x.shape != shape:
                raise ValueError(f"{name}: must have shape {shape}, got {x.shape}")
        for name, x in (
            ("omegas", w),
            ("phases", a),
            ("cos_amplitudes", A1),
            ("sin_amplitudes", A2),
        ):
            if not np.all(np.isfinite(x)):
                raise ValueError(f"{name}: must be finite")
        self.omegas, self.phases = w.copy(), a.copy()
        self.cos_amplitudes, self.sin_amplitudes = A1.copy(), A2.copy()

    @classmethod
    def draw(
        cls,
        n_harmonics: int,
        omega_range: tuple[float, float],
        amplitude_max: ArrayLike,
        rng: np.random.Generator,
    ) -> Harmonic:
        """Draw a harmonic disturbance from ``rng``.

        In this order: omegas uniform in ``omega_range`` (``(n,)``), phases uniform in
        [0, 2 pi) (``(n,)``), cos amplitudes then sin amplitudes uniform in
        [-amplitude_max, amplitude_max] (``(n, 6)`` each, per axis).
        """
        if n_harmonics < 1:
            raise ValueError(f"n_harmonics: must be >= 1, got {n_harmonics}")
        lo, hi = float(omega_range[0]), float(omega_range[1])
        amax = np.broadcast_to(np.asarray(amplitude_max, dtype=float), (6,))
        omegas = rng.uniform(lo, hi, n_harmonics)
        phases = rng.uniform(0.0, 2.0 * np.pi, n_harmonics)
        A1 = rng.uniform(-1.0, 1.0, (n_harmonics, 6)) * amax
        A2 = rng.uniform(-1.0, 1.0, (n_harmonics, 6)) * amax
        return cls(A1, A2, omegas, phases)

    def _evaluate(self, t: Array) -> Array:
        # cos(arg) @ A1 + sin(arg) @ A2, the same operations (the same numbers) with two
        # fewer (N, N_h) and (N, 6) temporaries: the SIL samples it on the RK4 stage grid
        arg = np.multiply.outer(t, self.omegas)  # (N, N_h)
        arg += self.phases
        d = np.cos(arg) @ self.cos_amplitudes
        d += np.sin(arg, out=arg) @ self.sin_amplitudes
        return d


class GaussMarkov(Disturbance):
    """First-order Gauss-Markov process per axis, exact on a grid, linear in between.

    Args:
        time_constant: T per axis (s, > 0), scalar or 6.
        std: stationary standard deviation per axis (>= 0), scalar or 6.
        duration: the process is defined on [0, duration] (s).
        step: grid step h (s, > 0).
        seed: anything :func:`numpy.random.default_rng` accepts (int or list of ints).
    """

    def __init__(
        self,
        time_constant: ArrayLike,
        std: ArrayLike,
        duration: float,
        step: float,
        seed: int | Sequence[int],
    ) -> None:
        T = np.broadcast_to(np.asarray(time_constant, dtype=float), (6,)).copy()
        sig = np.broadcast_to(np.asarray(std, dtype=float), (6,)).copy()
        if not np.all(np.isfinite(T)) or not np.all(T > 0.0):
            raise ValueError("time_constant: must be finite and > 0")
        if not np.all(np.isfinite(sig)) or not np.all(sig >= 0.0):
            raise ValueError("std: must be finite and >= 0")
        if not math.isfinite(duration) or not duration > 0.0:
            raise ValueError(f"duration: must be finite and > 0, got {duration}")
        if not math.isfinite(step) or not step > 0.0 or step > duration:
            raise ValueError(f"step: must be in (0, duration], got {step}")
        self.time_constant, self.std = T, sig
        self.duration, self.step = float(duration), float(step)
        # One spare interval so that t = duration (and round-off past it) is inside the grid.
        n = math.ceil(duration / step) + 1
        self.grid = np.arange(n + 1) * step
        rng = np.random.default_rng(seed)
        w = rng.standard_normal((n + 1, 6))
        phi = np.exp(-step / T)
        gain = sig * np.sqrt(-np.expm1(-2.0 * step / T))  # sigma sqrt(1 - e^{-2h/T})
        from scipy.signal import lfilter  # here: scipy.signal takes seconds to import

        x = np.empty((n + 1, 6))
        for j in range(6):
            u = gain[j] * w[:, j]
            u[0] = sig[j] * w[0, j]  # x_0 from the stationary law
            x[:, j] = lfilter([1.0], [1.0, -phi[j]], u)
        self.values = x

    def _evaluate(self, t: Array) -> Array:
        if t.size and (t.min() < 0.0 or t.max() > self.grid[-1]):
            raise ValueError(
                f"t: Gauss-Markov disturbance is defined on [0, {self.grid[-1]}] s, asked "
                f"for [{t.min()}, {t.max()}] s"
            )
        return np.stack([np.interp(t, self.grid, self.values[:, j]) for j in range(6)], axis=1)


class Sum(Disturbance):
    """Sum of disturbances (zero for an empty list)."""

    def __init__(self, parts: Sequence[Disturbance]) -> None:
        self.parts = tuple(parts)

    def _evaluate(self, t: Array) -> Array:
        d = np.zeros((t.size, 6))
        for p in self.parts:
            d += p.evaluate(t)
        return d


def _entry_seed(c: ConfigTable, index: int, seed: int | None) -> int | list[int]:
    if c.has("seed"):
        return c.integer("seed", minimum=0)
    if seed is None:
        raise ConfigError(c.field("seed"), "needed (no scenario seed given)")
    return [int(seed), index]


def _make_one(cfg: Any, index: int, duration: float, seed: int | None) -> Disturbance:
    c = ConfigTable(cfg, f"disturbance[{index}]")
    kind = c.string("type", choices=DISTURBANCE_TYPES)
    d: Disturbance
    if kind == "constant":
        d = Constant(c.array("values", (6,)))
    elif kind == "harmonic":
        if c.has("omegas"):
            omegas = c.array("omegas", (-1,))
            n = omegas.size
            phases = c.array("phases", (n,))
            A1 = c.array("cos_amplitudes", (n, 6))
            A2 = c.array("sin_amplitudes", (n, 6))
            d = Harmonic(A1, A2, omegas, phases)
        else:
            n = c.integer("n_harmonics", minimum=1)
            rng_w = c.array("omega_range", (2,))
            if not rng_w[0] <= rng_w[1]:
                raise ConfigError(c.field("omega_range"), "must be [lo, hi] with lo <= hi")
            amax = c.array("amplitude_max", (6,), nonnegative=True, scalar_ok=True)
            rng = np.random.default_rng(_entry_seed(c, index, seed))
            d = Harmonic.draw(n, (float(rng_w[0]), float(rng_w[1])), amax, rng)
    else:  # gauss_markov
        T = c.array("time_constant", (6,), positive=True, scalar_ok=True)
        sig = c.array("std", (6,), nonnegative=True, scalar_ok=True)
        step = c.number("step", positive=True)
        if step > duration:
            raise ConfigError(c.field("step"), f"must be <= duration ({duration} s), got {step}")
        d = GaussMarkov(T, sig, duration, step, _entry_seed(c, index, seed))
    c.finish()
    return d


def make_disturbance(
    cfgs: Sequence[Mapping[str, Any]], duration: float, seed: int | None = None
) -> Disturbance:
    """Build the total disturbance from a scenario's ``[[disturbance]]`` entries.

    ``duration`` (s) bounds the Gauss-Markov grids; ``seed`` seeds entries that have no
    ``seed`` of their own (with the entry index, see the module docstring). An empty list
    gives :class:`Zero`. Raises :class:`~msvctl.errors.ConfigError` naming
    ``disturbance[i].<key>``.
    """
    if not isinstance(cfgs, (list, tuple)):
        raise ConfigError("disturbance", "must be an array of tables ([[disturbance]])")
    if not math.isfinite(duration) or not duration > 0.0:
        raise ConfigError("duration", f"must be finite and > 0, got {duration}")
    parts = [_make_one(cfg, i, duration, seed) for i, cfg in enumerate(cfgs)]
    if not parts:
        return Zero()
    if len(parts) == 1:
        return parts[0]
    return Sum(parts)
