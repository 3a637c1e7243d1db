"""The sea as it is: ocean current, thruster dynamics and thruster failures.

Scenario tables (all optional; without them a run is bit-identical to one without this
module). Errors name the field (``current.step_velocity``, ``events[1].thrusters``)::

    [current]                   # ocean current, NED (x north, y east, z down), m/s
    velocity = [0.2, 0.0, 0.0]  # constant part (default 0 0 0)
    step_time = 280.0           # optional step: at this time (s, 0 <= . < duration) ...
    step_velocity = [0.5, 0, 0] #   ... the constant part ramps to this value (required with
    step_ramp = 10.0            #   step_time) over step_ramp s (> 0, half-cosine ramp)
    seed = 5                    # Gauss-Markov draws (default: scenario seed, see below)
    [current.gauss_markov]      # optional slowly varying part, per NED axis
    std = [0.05, 0.05, 0.01]    #   stationary std, m/s (scalar or 3, >= 0)
    time_constant = 120.0       #   s (scalar or 3, > 0)
    step = 0.5                  #   s, grid of the exact discretisation (<= duration)
    [current.harmonic]          # optional periodic part (e.g. tidal / internal waves)
    amplitude = [0.05, 0, 0]    #   m/s (scalar or 3)
    period = 600.0              #   s (> 0)
    phase = 0.0                 #   rad (default 0)

    [thruster_dynamics]         # plant side only: the controller never sees these
    time_constant = 0.3         # first-order lag, s: scalar or one per thruster (0 = none)
    rate_limit = 2000.0         # N/s, |dT/dt| bound (0 = none)
    dead_band = 5.0             # N: |command| <= dead_band gives zero thrust (0 = none)
    feedback = false            # true: the vehicle measures its thrust, and the SIL passes the
                                #   mean applied thrust of each sample to
                                #   Controller.report_applied (the observer's drive term)

    [[events]]                  # thruster failures, any number, cumulative
    time = 280.0                # s (0 <= . < duration)
    thrusters = ["T1"]          # vehicle thruster names or 0-based indices (may be mixed)
    detection_delay = 0.5       # s before the controller is told (Controller.set_faults)

    [guidance]                  # what the reference does when faults remove wrench DOF
    lost_dof = "track"          # "track" (default): the reference goes on as planned;
                                # "release": once the controller reports lost DOF
                                #   (Controller.lost()), the reference of the NED axes they
                                #   make uncontrollable follows the measurement (see
                                #   released_axes), so the law stops asking for what no
                                #   thrust can give and holds the other axes

Timing: the current is evaluated at every RK4 stage time. A failure acts on the plant from
the first controller instant ``t_k >= time`` (the thrust of a failed thruster is zero from
there on) and reaches the controller at the first ``t_k >= time + detection_delay``.

Seeds: the current's Gauss-Markov part uses its ``seed``, else
``numpy.random.default_rng([scenario seed, 8, 1])`` (8 = the issue; three entries, so the
stream differs from every ``[[disturbance]]`` stream, which have two).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from msvctl._config import ConfigTable, as_times
from msvctl.errors import ConfigError
from msvctl.scenario.disturbances import GaussMarkov

__all__ = [
    "GUIDANCE_MODES",
    "Current",
    "FaultEvent",
    "ThrusterDynamics",
    "fault_schedule",
    "has_sea",
    "parse_current",
    "parse_events",
    "parse_guidance",
    "parse_thruster_dynamics",
    "released_axes",
]

Array = NDArray[np.float64]

#: Seed-stream tag of the current's random part (see the module docstring).
SEED_STREAM_CURRENT = (8, 1)

#: ``[guidance] lost_dof`` values (see the module docstring).
GUIDANCE_MODES = ("track", "release")

# Body wrench axis -> the NED pose axes it controls (eta = x y z phi theta psi). Surge and
# sway rotate with the heading into both x and y; heave is z at small roll and pitch.
_RELEASE = {
    "surge": (0, 1), "sway": (0, 1), "heave": (2,), "roll": (3,), "pitch": (4,), "yaw": (5,),
}

# Round-off allowance when an event time is compared with the controller grid, in dt.
_GRID_RTOL = 1e-9


@dataclasses.dataclass(frozen=True)
class Current:
    """Ocean current v_c(t) in NED (m/s) with its rate (see the module docstring).

    ``evaluate(t)`` returns ``(N, 6)`` rows ``[v_c, v_c_dot]``, the layout
    ``msv_plant_step_sea`` reads at the RK4 stage times. The Gauss-Markov part is linear
    between its grid points (exact discretisation on the grid), so its rate is the slope of
    the interval that starts at or before ``t``.
    """

    velocity: tuple[float, float, float] = (0.0, 0.0, 0.0)
    step_time: float | None = None
    step_velocity: tuple[float, float, float] | None = None
    step_ramp: float | None = None
    harmonic_amplitude: tuple[float, float, float] | None = None
    harmonic_period: float | None = None
    harmonic_phase: float = 0.0
    gauss_markov: GaussMarkov | None = dataclasses.field(default=None, compare=False)

    def evaluate(self, t: ArrayLike) -> Array:
        """``[v_c, v_c_dot]`` (NED) at times ``t``: ``(N, 6)``, or ``(6,)`` for a scalar."""
        ts, scalar = as_times(t)
        out = np.zeros((ts.size, 6))
        out[:, :3] = self.velocity
        if self.step_time is not None:
            assert self.step_velocity is not None and self.step_ramp is not None
            dv = np.asarray(self.step_velocity) - np.asarray(self.velocity)
            s = np.clip((ts - self.step_time) / self.step_ramp, 0.0, 1.0)
            inside = (s > 0.0) & (s < 1.0)
            out[:, :3] += np.outer(0.5 * (1.0 - np.cos(np.pi * s)), dv)
            rate = np.where(inside, 0.5 * np.pi / self.step_ramp * np.sin(np.pi * s), 0.0)
            out[:, 3:] += np.outer(rate, dv)
        if self.harmonic_amplitude is not None:
            assert self.harmonic_period is not None
            w = 2.0 * np.pi / self.harmonic_period
            arg = w * ts + self.harmonic_phase
            a = np.asarray(self.harmonic_amplitude)
            out[:, :3] += np.outer(np.sin(arg), a)
            out[:, 3:] += np.outer(w * np.cos(arg), a)
        if self.gauss_markov is not None:
            gm = self.gauss_markov
            out[:, :3] += gm.evaluate(ts)[:, :3]
            k = np.clip(np.floor(ts / gm.step).astype(np.int64), 0, gm.grid.size - 2)
            out[:, 3:] += (gm.values[k + 1, :3] - gm.values[k, :3]) / gm.step
        return out[0] if scalar else out


@dataclasses.dataclass(frozen=True)
class ThrusterDynamics:
    """The ``[thruster_dynamics]`` table, one value per thruster (0 = off)."""

    time_constant: tuple[float, ...]
    rate_limit: tuple[float, ...]
    dead_band: tuple[float, ...]
    feedback: bool = False


@dataclasses.dataclass(frozen=True)
class FaultEvent:
    """One ``[[events]]`` entry: thrusters (0-based indices) failing at ``time``."""

    time: float
    thrusters: tuple[int, ...]
    detection_delay: float = 0.0

    @property
    def mask(self) -> int:
        """Bit mask of the failed thrusters (bit i = thruster i)."""
        m = 0
        for i in self.thrusters:
            m |= 1 << i
        return m


def _vec3(c: ConfigTable, key: str, default: Any = None, **kw: Any) -> tuple[float, float, float]:
    a = c.array(key, (3,), default, scalar_ok=True, **kw)
    return (float(a[0]), float(a[1]), float(a[2]))


def parse_current(table: Any, duration: float, seed: int) -> Current:
    """Validate the ``[current]`` table and build the :class:`Current`."""
    c = ConfigTable(table, "current")
    velocity = _vec3(c, "velocity", [0.0, 0.0, 0.0])
    step_time = step_velocity = step_ramp = None
    if c.has("step_time"):
        step_time = c.number("step_time", nonnegative=True)
        if step_time >= duration:
            raise ConfigError("current.step_time", f"must be < duration ({duration} s)")
        step_velocity = _vec3(c, "step_velocity")
        # a current cannot jump: the added-mass term M_A nu_c_dot would be an impulse
        step_ramp = c.number("step_ramp", positive=True)
    else:
        for key in ("step_velocity", "step_ramp"):
            if c.has(key):
                raise ConfigError(f"current.{key}", "only allowed with step_time")
    own_seed = c.has("seed")
    gm_seed: int | list[int] = (
        c.integer("seed", minimum=0) if own_seed else [int(seed), *SEED_STREAM_CURRENT]
    )
    amp = period = None
    phase = 0.0
    if c.has("harmonic"):
        h = ConfigTable(c.raw("harmonic"), "current.harmonic")
        amp = _vec3(h, "amplitude")
        period = h.number("period", positive=True)
        phase = h.number("phase", 0.0)
        h.finish()
    gm = None
    if c.has("gauss_markov"):
        g = ConfigTable(c.raw("gauss_markov"), "current.gauss_markov")
        std = np.zeros(6)
        tc = np.ones(6)
        std[:3] = g.array("std", (3,), nonnegative=True, scalar_ok=True)
        tc[:3] = g.array("time_constant", (3,), positive=True, scalar_ok=True)
        step = g.number("step", positive=True)
        if step > duration:
            raise ConfigError("current.gauss_markov.step", f"must be <= duration ({duration} s)")
        g.finish()
        gm = GaussMarkov(tc, std, duration, step, gm_seed)
    elif own_seed:
        raise ConfigError("current.seed", "only used by [current.gauss_markov]")
    c.finish()
    return Current(
        velocity=velocity,
        step_time=step_time,
        step_velocity=step_velocity,
        step_ramp=step_ramp,
        harmonic_amplitude=amp,
        harmonic_period=period,
        harmonic_phase=phase,
        gauss_markov=gm,
    )


def parse_thruster_dynamics(table: Any, n_thrusters: int) -> ThrusterDynamics:
    """Validate ``[thruster_dynamics]`` for a vehicle with ``n_thrusters`` thrusters."""
    c = ConfigTable(table, "thruster_dynamics")
    vals = {
        key: tuple(float(x) for x in c.array(key, (n_thrusters,), 0.0, nonnegative=True,
                                             scalar_ok=True))
        for key in ("time_constant", "rate_limit", "dead_band")
    }  # fmt: skip
    feedback = c.boolean("feedback", False)
    c.finish()
    return ThrusterDynamics(feedback=feedback, **vals)


def _thruster_index(item: Any, names: Sequence[str], field: str) -> int:
    if isinstance(item, str):
        if item not in names:
            known = ", ".join(names)
            raise ConfigError(field, f"unknown thruster {item!r}; the vehicle has {known}")
        return names.index(item)
    if isinstance(item, bool) or not isinstance(item, int):
        raise ConfigError(field, f"must list thruster names or 0-based indices, got {item!r}")
    if not 0 <= item < len(names):
        raise ConfigError(field, f"thruster index {item} out of range 0..{len(names) - 1}")
    return int(item)


def parse_events(
    entries: Any, thruster_names: Sequence[str], duration: float
) -> tuple[FaultEvent, ...]:
    """Validate the ``[[events]]`` array (thrusters named by the vehicle's names)."""
    if not isinstance(entries, list):
        raise ConfigError("events", "must be an array of tables ([[events]])")
    out = []
    for i, e in enumerate(entries):
        c = ConfigTable(e, f"events[{i}]")
        t = c.number("time", nonnegative=True)
        if t >= duration:
            raise ConfigError(c.field("time"), f"must be < duration ({duration} s), got {t}")
        raw = c.raw("thrusters")
        field = c.field("thrusters")
        if not isinstance(raw, list) or not raw:
            raise ConfigError(field, f"must be a non-empty list, got {raw!r}")
        idx = tuple(sorted({_thruster_index(x, thruster_names, field) for x in raw}))
        if len(idx) != len(raw):
            raise ConfigError(field, "names a thruster twice")
        delay = c.number("detection_delay", 0.0, nonnegative=True)
        c.finish()
        out.append(FaultEvent(time=t, thrusters=idx, detection_delay=delay))
    return tuple(out)


def fault_schedule(
    events: Sequence[FaultEvent], n_steps: int, dt: float
) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """Fault masks per controller step ``k`` (``t_k = k dt``): (plant, controller).

    The plant's mask holds every event with ``t_k >= time``, the controller's every event
    with ``t_k >= time + detection_delay`` (both to a round-off of 1e-9 dt).
    """
    t = np.arange(n_steps) * dt
    plant = np.zeros(n_steps, dtype=np.int64)
    ctrl = np.zeros(n_steps, dtype=np.int64)
    tol = _GRID_RTOL * dt
    for e in events:
        plant[t >= e.time - tol] |= e.mask
        ctrl[t >= e.time + e.detection_delay - tol] |= e.mask
    return plant, ctrl


def has_sea(current: Current | None, dynamics: ThrusterDynamics | None,
            events: Sequence[FaultEvent]) -> bool:
    """Whether a run needs ``msv_plant_step_sea`` (any of the three present)."""
    return current is not None or dynamics is not None or len(events) > 0


def parse_guidance(table: Any) -> str:
    """Validate the ``[guidance]`` table; returns its ``lost_dof`` mode."""
    c = ConfigTable(table, "guidance")
    mode = c.string("lost_dof", "track", choices=GUIDANCE_MODES)
    c.finish()
    return mode


def released_axes(lost_axes: Sequence[str]) -> tuple[int, ...]:
    """NED pose axes (0..5 of eta) released by ``[guidance] lost_dof = "release"`` when the
    body axes ``lost_axes`` (names of :data:`msvctl.control.allocation.AXES`) enter a lost
    direction: surge or sway -> x and y, heave -> z, roll -> phi, pitch -> theta, yaw -> psi."""
    out: set[int] = set()
    for a in lost_axes:
        if a not in _RELEASE:
            raise ValueError(f"lost_axes: unknown axis {a!r}; axes: {', '.join(_RELEASE)}")
        out.update(_RELEASE[a])
    return tuple(sorted(out))
