"""Reference trajectories eta_r(t) with analytic first and second derivatives.

Every reference maps times ``t`` (shape ``(N,)``) to ``(eta_r, eta_dot_r, eta_ddot_r)``,
each of shape ``(N, 6)`` in the order ``[x y z phi theta psi]`` (NED, z down, radians);
a scalar ``t`` gives three ``(6,)`` arrays. The derivatives are exact (closed form or the
exact derivative of a spline), never finite differences, because the control law
(letter eq. 13) feeds ``eta_ddot_r`` forward.

Scenario ``[reference]`` table (``type`` selects the class; unknown keys are an error):

``type = "spiral"`` -- the letter's spiral::

    x = x0 + R sin(w t),  y = y0 - R cos(w t) + R,  z = z0 + vz t,
    phi = a_phi sin(w_att t),  theta = a_theta sin(w_att t),  psi = psi0 + r_psi t

  keys ``radius`` (R, m), ``omega`` (w, rad/s), ``vz`` (m/s), ``a_phi``, ``a_theta`` (rad),
  ``omega_att`` (rad/s), ``r_psi`` (rad/s); optional ``origin`` ([x0, y0, z0], m, default 0)
  and ``psi0`` (rad, default 0).

``type = "station"`` -- constant pose: ``pose`` (6 values).

``type = "line"`` -- from ``start`` to ``end`` (6 values each) over ``duration`` (s), starting
  at ``t_start`` (s, default 0), with the quintic time law s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5
  (zero velocity and acceleration at both ends, so the reference is C2 when it is held
  before and after the move). Angles are interpolated as given (no wrapping).

``type = "lawnmower"`` -- a boustrophedon survey at constant speed: ``start`` ([x, y, z], m),
  ``heading`` (rad, direction of the first leg), ``leg_length`` (m), ``spacing`` (m, between
  legs), ``n_legs`` (>= 1), ``speed`` (m/s), ``side`` (+1: legs stack to starboard of the first
  one, -1: to port), optional ``descent_rate`` (m/s of path, default 0), ``ramp_time`` (s,
  default 0: the speed rises from 0 with a quintic smoothstep over that time, so a vehicle
  at rest can follow it). The heading follows the path (psi = course). Each turn rotates the
  course by pi with a quintic smoothstep in time, so course rate and lateral acceleration
  are continuous (the path is C2, in fact C3); the turn duration is set so that the legs
  are exactly ``spacing`` apart. Position inside a turn is the exact integral of the
  velocity, evaluated by Gauss-Legendre quadrature (error at round-off level). After the
  last leg the reference continues straight.

``type = "waypoints"`` -- ``times`` (K >= 2 strictly increasing, s) and ``points`` (K x 6):
  per axis, a quintic interpolating spline with zero velocity and acceleration at the first
  and last way-point (C4 inside, C2 when held before the first and after the last time).

``type = "table"`` -- ``file`` (CSV path, relative to the scenario file) with header
  ``t,x,y,z,phi,theta,psi``; optional ``smoothing`` (lam of
  :func:`scipy.interpolate.make_smoothing_spline`, in s^3, or ``"gcv"`` (default) to choose
  it by generalised cross-validation). The cubic smoothing spline minimises
  ``sum (y_k - f(t_k))^2 + lam * integral f''(t)^2 dt``; for samples ``h`` seconds apart
  (the sum is about ``integral (y - f)^2 dt / h``) it acts as a low-pass filter of gain
  ``1 / (1 + lam h w^4)``, i.e. a cut-off ``w_c = (lam h)^(-1/4)`` rad/s: choose
  ``lam = 1 / (h w_c^4)``. ``lam = 0`` interpolates. Angle columns are unwrapped.
  Evaluating outside the table's time span is an error.
"""

from __future__ import annotations

import csv
import math
from abc import ABC, abstractmethod
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

if TYPE_CHECKING:  # scipy.interpolate is imported where it is used: it is slow to import
    from scipy.interpolate import BSpline

from msvctl._config import ConfigTable, as_number, as_times
from msvctl.errors import ConfigError

__all__ = [
    "REFERENCE_TYPES",
    "LawnMower",
    "Reference",
    "Spiral",
    "StationKeeping",
    "StraightLine",
    "TableReference",
    "WaypointPath",
    "make_reference",
]

Array = NDArray[np.float64]
RefValue = tuple[Array, Array, Array]

REFERENCE_TYPES = ("spiral", "station", "line", "lawnmower", "waypoints", "table")
TABLE_COLUMNS = ("t", "x", "y", "z", "phi", "theta", "psi")

# ---------------------------------------------------------------------------------------
# References
# ---------------------------------------------------------------------------------------


class Reference(ABC):
    """A pose reference eta_r(t) with exact first and second time derivatives."""

    #: Times on which the reference is defined, ``None`` = all real t.
    time_span: tuple[float, float] | None = None

    def evaluate(self, t: ArrayLike) -> RefValue:
        """Return ``(eta_r, eta_dot_r, eta_ddot_r)`` at times ``t``.

        ``t`` of shape ``(N,)`` gives three ``(N, 6)`` arrays; a scalar gives ``(6,)`` arrays.
        Raises ``ValueError`` (naming ``t``) for non-finite times, times outside
        :attr:`time_span`, or more than one dimension.
        """
        ts, scalar = as_times(t)
        if self.time_span is not None and ts.size:
            lo, hi = self.time_span
            if ts.min() < lo or ts.max() > hi:
                raise ValueError(
                    f"t: reference is defined on [{lo}, {hi}] s, asked for "
                    f"[{ts.min()}, {ts.max()}] s"
                )
        p, v, a = self._evaluate(ts)
        if scalar:
            return p[0], v[0], a[0]
        return p, v, a

    @abstractmethod
    def _evaluate(self, t: Array) -> RefValue:
        """Evaluate at a 1-D array of finite times."""


def _vec(x: ArrayLike, n: int, name: str) -> Array:
    a = np.asarray(x, dtype=float)
    if a.shape != (n,):
        raise ValueError(f"{name}: must have shape ({n},), got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name}: must be finite")
    return a.copy()


def _finite(x: float, name: str, *, positive: bool = False) -> float:
    v = float(x)
    if not math.isfinite(v) or (positive and not v > 0.0):
        raise ValueError(f"{name}: must be finite{' and > 0' if positive else ''}, got {x}")
    return v


class Spiral(Reference):
    """The letter's spiral (see the module docstring for the formula)."""

    def __init__(
        self,
        radius: float,
        omega: float,
        vz: float,
        a_phi: float,
        a_theta: float,
        omega_att: float,
        r_psi: float,
        origin: ArrayLike = (0.0, 0.0, 0.0),
        psi0: float = 0.0,
    ) -> None:
        self.radius = _finite(radius, "radius")
        self.omega = _finite(omega, "omega")
        self.vz = _finite(vz, "vz")
        self.a_phi = _finite(a_phi, "a_phi")
        self.a_theta = _finite(a_theta, "a_theta")
        self.omega_att = _finite(omega_att, "omega_att")
        self.r_psi = _finite(r_psi, "r_psi")
        self.origin = _vec(origin, 3, "origin")
        self.psi0 = _finite(psi0, "psi0")

    def _evaluate(self, t: Array) -> RefValue:
        n = t.size
        p = np.zeros((n, 6))
        v = np.zeros((n, 6))
        a = np.zeros((n, 6))
        R, w, wa = self.radius, self.omega, self.omega_att
        s, c = np.sin(w * t), np.cos(w * t)
        sa, ca = np.sin(wa * t), np.cos(wa * t)
        p[:, 0] = self.origin[0] + R * s
        v[:, 0] = R * w * c
        a[:, 0] = -R * w * w * s
        p[:, 1] = self.origin[1] - R * c + R
        v[:, 1] = R * w * s
        a[:, 1] = R * w * w * c
        p[:, 2] = self.origin[2] + self.vz * t
        v[:, 2] = self.vz
        for j, amp in ((3, self.a_phi), (4, self.a_theta)):
            p[:, j] = amp * sa
            v[:, j] = amp * wa * ca
            a[:, j] = -amp * wa * wa * sa
        p[:, 5] = self.psi0 + self.r_psi * t
        v[:, 5] = self.r_psi
        return p, v, a


class StationKeeping(Reference):
    """A constant pose (zero velocity and acceleration)."""

    def __init__(self, pose: ArrayLike) -> None:
        self.pose = _vec(pose, 6, "pose")

    def _evaluate(self, t: Array) -> RefValue:
        n = t.size
        return np.tile(self.pose, (n, 1)), np.zeros((n, 6)), np.zeros((n, 6))


def _quintic_step(tau: Array) -> tuple[Array, Array, Array]:
    """s = 10 tau^3 - 15 tau^4 + 6 tau^5 on [0, 1] (held outside), s' and s'' in tau."""
    x = np.clip(tau, 0.0, 1.0)
    inside = (tau > 0.0) & (tau < 1.0)
    s = x**3 * (10.0 + x * (-15.0 + 6.0 * x))
    ds = np.where(inside, 30.0 * x**2 * (1.0 - x) ** 2, 0.0)
    dds = np.where(inside, 60.0 * x * (1.0 - x) * (1.0 - 2.0 * x), 0.0)
    return s, ds, dds


class StraightLine(Reference):
    """From ``start`` to ``end`` over ``duration`` seconds with a quintic time law.

    Before ``t_start`` the reference holds ``start``; after ``t_start + duration`` it holds
    ``end``. Velocity and acceleration are zero at both ends, so the whole reference is C2.
    The peak speed is ``1.875 |end - start| / duration``.
    """

    def __init__(
        self, start: ArrayLike, end: ArrayLike, duration: float, t_start: float = 0.0
    ) -> None:
        self.start = _vec(start, 6, "start")
        self.end = _vec(end, 6, "end")
        self.duration = _finite(duration, "duration", positive=True)
        self.t_start = _finite(t_start, "t_start")

    def _evaluate(self, t: Array) -> RefValue:
        T = self.duration
        s, ds, dds = _quintic_step((t - self.t_start) / T)
        d = self.end - self.start
        return (
            self.start + s[:, None] * d,
            (ds / T)[:, None] * d,
            (dds / T**2)[:, None] * d,
        )


# Gauss-Legendre rule for the position integral inside lawn-mower turns. The integrand
# U [cos chi, sin chi] is entire and chi changes by at most pi over a turn, so 24 nodes give
# round-off-level accuracy (the error of an n-point rule falls like (pi/2)^(2n)/(2n)!).
_GL_NODES, _GL_WEIGHTS = np.polynomial.legendre.leggauss(24)


def _turn_lateral_constant() -> float:
    """c = integral_0^1 sin(pi s(tau)) dtau for the quintic smoothstep s."""
    tau = 0.5 * (_GL_NODES + 1.0)
    s, _, _ = _quintic_step(tau)
    return float(0.5 * np.sum(_GL_WEIGHTS * np.sin(np.pi * s)))


class LawnMower(Reference):
    """Constant-speed boustrophedon survey with smooth (C2) turns; heading follows the path.

    The course chi is constant on each leg and, during each turn of duration ``T_turn``,
    ``chi = chi_k + d_k pi s((sigma) / T_turn)`` with the quintic smoothstep ``s`` and the turn
    direction ``d_k = side (-1)^k``. Because ``s(1 - tau) = 1 - s(tau)``, a turn has no
    net along-track displacement and a cross-track one of ``U T_turn c`` with
    ``c = integral_0^1 sin(pi s) dtau``; ``T_turn = spacing / (U c)`` makes legs exactly
    ``spacing`` apart. An optional smooth speed ramp from rest: the path is traversed in
    "path time" ``g(t)`` with ``g' = s(t / ramp_time)`` (0 to 1), so speed is ``U g'``.
    Depth is ``z0 + descent_rate g(t)``.
    """

    def __init__(
        self,
        start: ArrayLike,
        heading: float,
        leg_length: float,
        spacing: float,
        n_legs: int,
        speed: float,
        side: int = 1,
        descent_rate: float = 0.0,
        ramp_time: float = 0.0,
    ) -> None:
        self.start = _vec(start, 3, "start")
        self.heading = _finite(heading, "heading")
        self.leg_length = _finite(leg_length, "leg_length", positive=True)
        self.spacing = _finite(spacing, "spacing", positive=True)
        if isinstance(n_legs, bool) or int(n_legs) != n_legs or n_legs < 1:
            raise ValueError(f"n_legs: must be an integer >= 1, got {n_legs}")
        self.n_legs = int(n_legs)
        self.speed = _finite(speed, "speed", positive=True)
        if side not in (1, -1):
            raise ValueError(f"side: must be +1 or -1, got {side}")
        self.side = int(side)
        self.descent_rate = _finite(descent_rate, "descent_rate")
        self.ramp_time = _finite(ramp_time, "ramp_time")
        if self.ramp_time < 0.0:
            raise ValueError(f"ramp_time: must be >= 0, got {ramp_time}")
        U = self.speed
        self.t_leg = self.leg_length / U
        self.t_turn = self.spacing / (U * _turn_lateral_constant())
        # Segments in path time: leg 0, turn 0, leg 1, ..., leg n-1 (then straight on).
        starts: list[float] = []
        kinds: list[int] = []  # 0 leg, 1 turn
        chis: list[float] = []  # course at the start of the segment
        dirs: list[float] = []
        pos: list[Array] = []
        tp = 0.0
        chi = self.heading
        xy = self.start[:2].copy()
        for k in range(self.n_legs):
            starts.append(tp)
            kinds.append(0)
            chis.append(chi)
            dirs.append(0.0)
            pos.append(xy.copy())
            xy = xy + U * self.t_leg * np.array([math.cos(chi), math.sin(chi)])
            tp += self.t_leg
            if k < self.n_legs - 1:
                d = float(self.side * (-1) ** k)
                starts.append(tp)
                kinds.append(1)
                chis.append(chi)
                dirs.append(d)
                pos.append(xy.copy())
                xy = xy + self._turn_displacement(np.array([self.t_turn]), chi, d)[0]
                tp += self.t_turn
                chi = chi + d * math.pi
        self._seg_start = np.array(starts)
        self._seg_kind = np.array(kinds)
        self._seg_chi = np.array(chis)
        self._seg_dir = np.array(dirs)
        self._seg_pos = np.array(pos)
        self.path_duration = tp

    @property
    def survey_time(self) -> float:
        """Time (s) to the end of the last leg, ramp included."""
        return self.path_duration + 0.5 * self.ramp_time

    def _turn_course(self, sigma: Array, chi0: Array | float, d: Array | float) -> RefValue:
        s, ds, dds = _quintic_step(sigma / self.t_turn)
        T = self.t_turn
        return chi0 + d * np.pi * s, d * np.pi * ds / T, d * np.pi * dds / T**2

    def _turn_displacement(self, sigma: Array, chi0: Array | float, d: Array | float) -> Array:
        """Exact integral of U [cos chi, sin chi] over [0, sigma] (Gauss-Legendre)."""
        sig = np.asarray(sigma, dtype=float)[:, None]
        nodes = 0.5 * sig * (_GL_NODES[None, :] + 1.0)
        chi0_a = np.broadcast_to(np.asarray(chi0, dtype=float), sig.shape[:1])[:, None]
        d_a = np.broadcast_to(np.asarray(d, dtype=float), sig.shape[:1])[:, None]
        chi, _, _ = self._turn_course(nodes, chi0_a, d_a)
        w = 0.5 * sig * _GL_WEIGHTS[None, :]
        U = self.speed
        return np.stack(
            [U * np.sum(w * np.cos(chi), axis=1), U * np.sum(w * np.sin(chi), axis=1)], axis=1
        )

    def _path_time(self, t: Array) -> RefValue:
        """g(t), g'(t), g''(t): path time with the smooth speed ramp from rest."""
        Tr = self.ramp_time
        if Tr == 0.0:
            return t.copy(), np.ones_like(t), np.zeros_like(t)
        x = np.clip(t / Tr, 0.0, 1.0)
        s, ds, _ = _quintic_step(t / Tr)
        # integral of the smoothstep: 2.5 x^4 - 3 x^5 + x^6
        g_in = Tr * x**4 * (2.5 + x * (-3.0 + x))
        g = np.where(t <= 0.0, t * 0.0, np.where(t < Tr, g_in, t - 0.5 * Tr))
        g1 = np.where(t <= 0.0, 0.0, s)
        g2 = np.where((t > 0.0) & (t < Tr), ds / Tr, 0.0)
        return g, g1, g2

    def _evaluate(self, t: Array) -> RefValue:
        n = t.size
        g, g1, g2 = self._path_time(t)
        idx = np.searchsorted(self._seg_start, g, side="right") - 1
        idx = np.clip(idx, 0, len(self._seg_start) - 1)
        sigma = g - self._seg_start[idx]
        kind = self._seg_kind[idx]
        chi0 = self._seg_chi[idx]
        d = self._seg_dir[idx]
        U = self.speed
        # Course and its path-time derivatives.
        chi = chi0.copy()
        dchi = np.zeros(n)
        ddchi = np.zeros(n)
        xy = self._seg_pos[idx] + U * sigma[:, None] * np.stack([np.cos(chi0), np.sin(chi0)], 1)
        turn = kind == 1
        if np.any(turn):
            c, dc, ddc = self._turn_course(sigma[turn], chi0[turn], d[turn])
            chi[turn], dchi[turn], ddchi[turn] = c, dc, ddc
            xy[turn] = self._seg_pos[idx[turn]] + self._turn_displacement(
                sigma[turn], chi0[turn], d[turn]
            )
        # Before t = 0 (g < 0) the path extends straight back along the first leg.
        cs, sn = np.cos(chi), np.sin(chi)
        dP = U * np.stack([cs, sn], 1)  # dP/dg
        ddP = U * dchi[:, None] * np.stack([-sn, cs], 1)  # d2P/dg2
        p = np.zeros((n, 6))
        v = np.zeros((n, 6))
        a = np.zeros((n, 6))
        p[:, 0:2] = xy
        v[:, 0:2] = dP * g1[:, None]
        a[:, 0:2] = ddP * (g1**2)[:, None] + dP * g2[:, None]
        p[:, 2] = self.start[2] + self.descent_rate * g
        v[:, 2] = self.descent_rate * g1
        a[:, 2] = self.descent_rate * g2
        p[:, 5] = chi
        v[:, 5] = dchi * g1
        a[:, 5] = ddchi * g1**2 + dchi * g2
        return p, v, a


class WaypointPath(Reference):
    """Quintic interpolating spline in time through way-points, per axis.

    Zero velocity and acceleration at the first and the last way-point; the pose is held
    before ``times[0]`` and after ``times[-1]``, so the reference is C2 everywhere.
    """

    def __init__(self, times: ArrayLike, points: ArrayLike) -> None:
        tt = np.asarray(times, dtype=float)
        pp = np.asarray(points, dtype=float)
        if tt.ndim != 1 or tt.size < 2:
            raise ValueError("times: need at least 2 way-points")
        if not np.all(np.isfinite(tt)) or not np.all(np.diff(tt) > 0.0):
            bad = int(np.argmax(~(np.diff(tt) > 0.0))) + 1 if tt.size > 1 else 0
            raise ValueError(f"times: must be finite and strictly increasing (entry {bad})")
        if pp.shape != (tt.size, 6) or not np.all(np.isfinite(pp)):
            raise ValueError(f"points: must be finite with shape ({tt.size}, 6), got {pp.shape}")
        self.times = tt.copy()
        self.points = pp.copy()
        from scipy.interpolate import make_interp_spline

        zero = [(1, np.zeros(6)), (2, np.zeros(6))]
        self._spl: BSpline = make_interp_spline(tt, pp, k=5, bc_type=(zero, zero), axis=0)
        self._d1 = self._spl.derivative(1)
        self._d2 = self._spl.derivative(2)

    def _evaluate(self, t: Array) -> RefValue:
        tc = np.clip(t, self.times[0], self.times[-1])
        inside = ((t > self.times[0]) & (t < self.times[-1]))[:, None]
        return (
            self._spl(tc),
            np.where(inside, self._d1(tc), 0.0),
            np.where(inside, self._d2(tc), 0.0),
        )


class TableReference(Reference):
    """A reference read from a CSV table, smoothed and differentiated by a smoothing spline.

    Each column is fitted with :func:`scipy.interpolate.make_smoothing_spline` (cubic,
    penalty ``lam * integral f''^2``; ``lam=None`` = GCV choice); derivatives are the exact
    derivatives of that spline. See the module docstring for how ``lam`` sets the cut-off.
    """

    def __init__(self, t: ArrayLike, eta: ArrayLike, smoothing: float | None = None) -> None:
        tt = np.asarray(t, dtype=float)
        ee = np.asarray(eta, dtype=float)
        _check_table(tt, ee, source="table")
        if smoothing is not None and (not math.isfinite(smoothing) or smoothing < 0.0):
            raise ValueError(f"smoothing: must be >= 0 or None (GCV), got {smoothing}")
        ee = ee.copy()
        ee[:, 3:6] = np.unwrap(ee[:, 3:6], axis=0)
        self.t = tt.copy()
        self.eta = ee
        self.smoothing = smoothing
        from scipy.interpolate import make_smoothing_spline

        self._spl = [make_smoothing_spline(tt, ee[:, j], lam=smoothing) for j in range(6)]
        self._d1 = [s.derivative(1) for s in self._spl]
        self._d2 = [s.derivative(2) for s in self._spl]
        self.time_span = (float(tt[0]), float(tt[-1]))

    @classmethod
    def from_csv(cls, path: str | Path, smoothing: float | None = None) -> TableReference:
        """Read ``path`` (header ``t,x,y,z,phi,theta,psi``) and build the reference.

        Errors (``ValueError``) name the file, the line and the column at fault.
        """
        t, eta = read_reference_csv(path)
        return cls(t, eta, smoothing=smoothing)

    def _evaluate(self, t: Array) -> RefValue:
        p = np.stack([s(t) for s in self._spl], axis=1)
        v = np.stack([s(t) for s in self._d1], axis=1)
        a = np.stack([s(t) for s in self._d2], axis=1)
        return p, v, a


# make_smoothing_spline needs at least 5 samples.
_TABLE_MIN_ROWS = 5


def _check_table(t: Array, eta: Array, source: str) -> None:
    if t.ndim != 1 or eta.shape != (t.size, 6):
        raise ValueError(f"{source}: need t (N,) and eta (N, 6), got {t.shape} and {eta.shape}")
    if t.size < _TABLE_MIN_ROWS:
        raise ValueError(f"{source}: need at least {_TABLE_MIN_ROWS} rows, got {t.size}")
    for j, col in enumerate(TABLE_COLUMNS):
        x = t if j == 0 else eta[:, j - 1]
        bad = np.flatnonzero(~np.isfinite(x))
        if bad.size:
            raise ValueError(f"{source}: column '{col}' row {bad[0] + 1}: not finite")
    bad = np.flatnonzero(~(np.diff(t) > 0.0))
    if bad.size:
        raise ValueError(
            f"{source}: column 't' row {bad[0] + 2}: times must be strictly increasing "
            f"({t[bad[0] + 1]} after {t[bad[0]]})"
        )


def read_reference_csv(path: str | Path) -> tuple[Array, Array]:
    """Read a reference CSV (header ``t,x,y,z,phi,theta,psi``, any column order).

    Returns ``(t (N,), eta (N, 6))``. Raises ``ValueError`` naming the line (1-based, the
    header is line 1) and the column of a bad value, a missing or unknown column, or
    non-increasing times.
    """
    p = Path(path)
    with p.open(newline="", encoding="utf-8") as fh:
        rows = list(csv.reader(fh))
    if not rows:
        raise ValueError(f"{p}: empty file")
    header = [h.strip() for h in rows[0]]
    missing = [c for c in TABLE_COLUMNS if c not in header]
    if missing:
        raise ValueError(f"{p}: missing column(s) {', '.join(missing)} in header {header}")
    extra = [h for h in header if h not in TABLE_COLUMNS]
    if extra or len(set(header)) != len(header):
        raise ValueError(f"{p}: unknown or repeated column(s) in header {header}")
    order = [header.index(c) for c in TABLE_COLUMNS]
    data: list[list[float]] = []
    for lineno, row in enumerate(rows[1:], start=2):
        if not row or all(not c.strip() for c in row):
            continue
        if len(row) != len(header):
            raise ValueError(f"{p}: line {lineno}: {len(row)} values, header has {len(header)}")
        vals: list[float] = []
        for col, k in zip(TABLE_COLUMNS, order, strict=True):
            try:
                x = float(row[k])
            except ValueError:
                raise ValueError(
                    f"{p}: line {lineno} column '{col}': not a number {row[k]!r}"
                ) from None
            if not math.isfinite(x):
                raise ValueError(f"{p}: line {lineno} column '{col}': not finite ({row[k]})")
            vals.append(x)
        data.append(vals)
    if len(data) < _TABLE_MIN_ROWS:
        raise ValueError(f"{p}: need at least {_TABLE_MIN_ROWS} data rows, got {len(data)}")
    arr = np.array(data)
    t, eta = arr[:, 0], arr[:, 1:]
    _check_table(t, eta, source=str(p))
    return t, eta


# ---------------------------------------------------------------------------------------
# Factory
# ---------------------------------------------------------------------------------------


def make_reference(cfg: Mapping[str, Any], base_dir: Path | None = None) -> Reference:
    """Build a :class:`Reference` from a scenario's ``[reference]`` table.

    ``base_dir`` resolves a relative ``file`` of a table reference (the scenario's folder).
    Raises :class:`~msvctl.errors.ConfigError` naming ``reference.<key>`` for a missing,
    unknown or invalid key.
    """
    c = ConfigTable(cfg, "reference")
    kind = c.string("type", choices=REFERENCE_TYPES)
    ref: Reference
    if kind == "spiral":
        ref = Spiral(
            radius=c.number("radius"),
            omega=c.number("omega"),
            vz=c.number("vz"),
            a_phi=c.number("a_phi"),
            a_theta=c.number("a_theta"),
            omega_att=c.number("omega_att"),
            r_psi=c.number("r_psi"),
            origin=c.array("origin", (3,), [0.0, 0.0, 0.0]),
            psi0=c.number("psi0", 0.0),
        )
    elif kind == "station":
        ref = StationKeeping(c.array("pose", (6,)))
    elif kind == "line":
        ref = StraightLine(
            start=c.array("start", (6,)),
            end=c.array("end", (6,)),
            duration=c.number("duration", positive=True),
            t_start=c.number("t_start", 0.0),
        )
    elif kind == "lawnmower":
        side = c.integer("side", 1)
        if side not in (1, -1):
            raise ConfigError(c.field("side"), f"must be 1 or -1, got {side}")
        ref = LawnMower(
            start=c.array("start", (3,)),
            heading=c.number("heading"),
            leg_length=c.number("leg_length", positive=True),
            spacing=c.number("spacing", positive=True),
            n_legs=c.integer("n_legs", minimum=1),
            speed=c.number("speed", positive=True),
            side=side,
            descent_rate=c.number("descent_rate", 0.0),
            ramp_time=c.number("ramp_time", 0.0, nonnegative=True),
        )
        if ref.ramp_time > 0.0 and 0.5 * ref.speed * ref.ramp_time > ref.leg_length:
            raise ConfigError(
                c.field("ramp_time"),
                f"the speed ramp covers {0.5 * ref.speed * ref.ramp_time:.3g} m, longer than "
                f"the first leg ({ref.leg_length:.3g} m)",
            )
    elif kind == "waypoints":
        times = c.array("times", (-1,))
        if times.size < 2:
            raise ConfigError(c.field("times"), "need at least 2 way-points")
        bad = np.flatnonzero(~(np.diff(times) > 0.0))
        if bad.size:
            raise ConfigError(c.field("times"), f"must be strictly increasing (entry {bad[0] + 1})")
        points = c.array("points", (times.size, 6))
        ref = WaypointPath(times, points)
    else:  # table
        file = c.string("file")
        sm = c.raw("smoothing", "gcv")
        lam: float | None
        if sm == "gcv":
            lam = None
        elif isinstance(sm, str):
            raise ConfigError(c.field("smoothing"), f'must be a number >= 0 or "gcv", got {sm!r}')
        else:
            lam = as_number(sm, c.field("smoothing"), nonnegative=True)
        path = Path(file)
        if not path.is_absolute() and base_dir is not None:
            path = Path(base_dir) / path
        if not path.is_file():
            raise ConfigError(c.field("file"), f"no such file: {path}")
        try:
            ref = TableReference.from_csv(path, smoothing=lam)
        except ValueError as exc:
            raise ConfigError(c.field("file"), str(exc)) from exc
    c.finish()
    return ref
