"""Performance metrics over logged runs (pure functions of numpy arrays).

Conventions: ``t`` has shape ``(N,)``; signals have shape ``(N,)`` or ``(N, m)`` with one
row per sample; results are per column. ``settle_time`` keeps the samples with
``t >= settle_time``. RMS values are sample RMS, ``sqrt(mean_k x_k^2)`` (on the uniform
controller grid this is the time RMS, as in the letter's Table 1). Units follow the
inputs: m and rad for pose errors, N for thrust.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from msvctl.scenario.scenario import STAY_RADIUS

__all__ = [
    "STAY_RADIUS",
    "chattering_index",
    "control_effort",
    "max_abs",
    "observer_rms_error",
    "rms",
    "saturation_time",
    "summarize",
    "thrust_peak",
    "thrust_rms",
    "tracking_error",
    "wrap_angle",
]

Array = NDArray[np.float64]



def _signal(x: ArrayLike, name: str) -> Array:
    a = np.asarray(x, dtype=float)
    if a.ndim not in (1, 2) or a.shape[0] == 0:
        raise ValueError(f"{name}: must have shape (N,) or (N, m) with N >= 1, got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name}: must be finite")
    return a


def _window(x: Array, t: ArrayLike | None, settle_time: float, name: str) -> Array:
    if t is None:
        if settle_time != 0.0:
            raise ValueError("t: needed when settle_time is given")
        return x
    tt = _signal(t, "t")
    if tt.ndim != 1 or tt.shape[0] != x.shape[0]:
        raise ValueError(f"t: must have shape ({x.shape[0]},) to match {name}, got {tt.shape}")
    if not math.isfinite(settle_time):
        raise ValueError(f"settle_time: must be finite, got {settle_time}")
    keep = tt >= settle_time
    if not np.any(keep):
        raise ValueError(f"settle_time: {settle_time} s leaves no samples (t ends at {tt[-1]} s)")
    return x[keep]


def wrap_angle(a: ArrayLike) -> Array:
    """Wrap angles to (-pi, pi]."""
    x = np.asarray(a, dtype=float)
    return np.pi - np.mod(np.pi - x, 2.0 * np.pi)


def tracking_error(eta: ArrayLike, eta_r: ArrayLike) -> Array:
    """``eta - eta_r`` with the angle columns (3:6) wrapped to (-pi, pi].

    Shapes ``(N, 6)`` or ``(6,)``; both must match.
    """
    e = np.asarray(eta, dtype=float)
    r = np.asarray(eta_r, dtype=float)
    if e.shape != r.shape or e.shape[-1:] != (6,):
        raise ValueError(f"eta, eta_r: need equal shapes (..., 6), got {e.shape} and {r.shape}")
    out = e - r
    out[..., 3:6] = wrap_angle(out[..., 3:6])
    return out


def rms(x: ArrayLike, t: ArrayLike | None = None, settle_time: float = 0.0) -> Array | float:
    """Sample RMS per column over samples with ``t >= settle_time`` (float for 1-D ``x``)."""
    a = _window(_signal(x, "x"), t, settle_time, "x")
    r = np.sqrt(np.mean(a**2, axis=0))
    return float(r) if a.ndim == 1 else r


def max_abs(x: ArrayLike, t: ArrayLike | None = None, settle_time: float = 0.0) -> Array | float:
    """Largest absolute value per column over samples with ``t >= settle_time``."""
    a = _window(_signal(x, "x"), t, settle_time, "x")
    m = np.max(np.abs(a), axis=0)
    return float(m) if a.ndim == 1 else m


def thrust_rms(
    thrust: ArrayLike, t: ArrayLike | None = None, settle_time: float = 0.0
) -> Array | float:
    """RMS thrust per thruster, N (``thrust`` of shape ``(N, n)``)."""
    return rms(thrust, t, settle_time)


def thrust_peak(
    thrust: ArrayLike, t: ArrayLike | None = None, settle_time: float = 0.0
) -> Array | float:
    """Peak absolute thrust per thruster, N."""
    return max_abs(thrust, t, settle_time)


def control_effort(thrust: ArrayLike, t: ArrayLike) -> float:
    """``integral sum_i T_i(t)^2 dt`` by the trapezoid rule over the samples, in N^2 s.

    ``thrust`` is ``(N,)`` or ``(N, n)`` sampled at ``t`` (``(N,)``, N >= 2).
    """
    a = _signal(thrust, "thrust")
    tt = _signal(t, "t")
    if tt.ndim != 1 or tt.shape[0] != a.shape[0] or tt.shape[0] < 2:
        raise ValueError(f"t: need shape ({a.shape[0]},) with N >= 2, got {tt.shape}")
    p = a**2 if a.ndim == 1 else np.sum(a**2, axis=1)
    return float(np.trapezoid(p, tt))


def chattering_index(thrust: ArrayLike) -> float:
    """Mean absolute sample-to-sample thrust change, N.

    ``(1 / ((N - 1) n)) sum_{k=1}^{N-1} sum_{i=1}^{n} |T_{k,i} - T_{k-1,i}|`` for ``thrust``
    of shape ``(N, n)`` (``(N,)`` counts as n = 1), N >= 2. A thrust that flips between
    -a and +a every sample scores 2a; a constant one 0; a smooth one about
    ``dt mean|dT/dt|``.
    """
    a = _signal(thrust, "thrust")
    if a.shape[0] < 2:
        raise ValueError(f"thrust: need at least 2 samples, got {a.shape[0]}")
    return float(np.mean(np.abs(np.diff(a, axis=0))))


def saturation_time(sat_flags: ArrayLike, dt: float) -> float:
    """Time (s) during which at least one thruster is at a limit.

    ``sat_flags``: ``(N,)`` integer bit masks (``sat_mask`` of the controller, non-zero =
    saturated) or booleans, or ``(N, n)`` booleans per thruster; each sample counts ``dt``.
    """
    f = np.asarray(sat_flags)
    if f.ndim not in (1, 2):
        raise ValueError(f"sat_flags: must be (N,) or (N, n), got shape {f.shape}")
    if not (np.issubdtype(f.dtype, np.integer) or f.dtype == np.bool_):
        raise ValueError(f"sat_flags: must be integer masks or booleans, got {f.dtype}")
    if not math.isfinite(dt) or dt <= 0.0:
        raise ValueError(f"dt: must be finite and > 0, got {dt}")
    any_sat = f != 0 if f.ndim == 1 else np.any(f != 0, axis=1)
    return float(np.count_nonzero(any_sat)) * dt


def observer_rms_error(
    w_hat: ArrayLike, w_true: ArrayLike, t: ArrayLike | None = None, settle_time: float = 0.0
) -> Array | float:
    """RMS of the observer error ``w_hat - w_true`` per axis (N, N m)."""
    a = _signal(w_hat, "w_hat")
    b = _signal(w_true, "w_true")
    if a.shape != b.shape:
        raise ValueError(f"w_hat, w_true: shapes differ, {a.shape} and {b.shape}")
    return rms(a - b, t, settle_time)


def summarize(
    t: ArrayLike,
    eta: ArrayLike,
    eta_r: ArrayLike,
    thrust: ArrayLike,
    w_hat: ArrayLike | None = None,
    w_true: ArrayLike | None = None,
    sat_mask: ArrayLike | None = None,
    settle_time: float = 0.0,
) -> dict[str, Array | float]:
    """All metrics of one run, over samples with ``t >= settle_time``.

    Inputs share the sample axis: ``t`` (N,), ``eta``/``eta_r`` (N, 6), ``thrust`` (N, n),
    ``w_hat``/``w_true`` (N, 6) (both or neither), ``sat_mask`` (N,) or (N, n).
    Keys: ``rms_error`` (6,), ``max_error`` (6,), ``thrust_rms`` (n,), ``thrust_peak`` (n,),
    ``control_effort`` (N^2 s), ``chattering_index`` (N), and when given
    ``observer_rms_error`` (6,), ``saturation_time`` (s, each sample counts the mean step).
    Also: ``position_error_rms`` and ``position_error_max`` (m, of the norm of the x y z
    error), ``attitude_error_rms`` and ``attitude_error_max`` (rad, of the norm of the
    wrapped phi theta psi error), ``within_1m`` (bool: ``position_error_max < STAY_RADIUS``),
    ``thrust_rate`` (N/s: ``chattering_index / dt``, the mean of |T_k - T_(k-1)| / dt over
    thrusters and samples, dt the mean step) and, with ``sat_mask``,
    ``saturation_fraction`` (0..1 of the samples with a thruster at a limit).
    """
    tt = _signal(t, "t")
    if tt.ndim != 1 or tt.shape[0] < 2:
        raise ValueError(f"t: need shape (N,) with N >= 2, got {tt.shape}")
    keep = tt >= settle_time
    if np.count_nonzero(keep) < 2:
        raise ValueError(f"settle_time: {settle_time} s leaves fewer than 2 samples")
    e = tracking_error(eta, eta_r)
    T = _signal(thrust, "thrust")
    for name, x in (("eta", e), ("thrust", T)):
        if x.shape[0] != tt.shape[0]:
            raise ValueError(f"{name}: has {x.shape[0]} samples, t has {tt.shape[0]}")
    out: dict[str, Array | float] = {
        "rms_error": rms(e[keep]),
        "max_error": max_abs(e[keep]),
        "thrust_rms": thrust_rms(T[keep]),
        "thrust_peak": thrust_peak(T[keep]),
        "control_effort": control_effort(T[keep], tt[keep]),
        "chattering_index": chattering_index(T[keep]),
    }
    pos = np.linalg.norm(e[keep, :3], axis=1)
    dt_mean = float(np.mean(np.diff(tt[keep])))
    out["position_error_rms"] = float(np.sqrt(np.mean(pos**2)))
    out["position_error_max"] = float(np.max(pos))
    att = np.linalg.norm(e[keep, 3:6], axis=1)
    out["attitude_error_rms"] = float(np.sqrt(np.mean(att**2)))
    out["attitude_error_max"] = float(np.max(att))
    out["within_1m"] = bool(out["position_error_max"] < STAY_RADIUS)
    out["thrust_rate"] = float(out["chattering_index"]) / dt_mean
    if (w_hat is None) != (w_true is None):
        raise ValueError("w_hat, w_true: give both or neither")
    if w_hat is not None and w_true is not None:
        out["observer_rms_error"] = observer_rms_error(w_hat, w_true, tt, settle_time)
    if sat_mask is not None:
        s = np.asarray(sat_mask)
        if s.shape[0] != tt.shape[0]:
            raise ValueError(f"sat_mask: has {s.shape[0]} samples, t has {tt.shape[0]}")
        dt = float(np.mean(np.diff(tt)))
        out["saturation_time"] = saturation_time(s[keep], dt)
        out["saturation_fraction"] = out["saturation_time"] / (np.count_nonzero(keep) * dt)
    return out
