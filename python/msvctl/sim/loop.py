"""Software-in-the-loop simulation: the C controller at dt, the C RK4 plant at dt / substeps.

One run: load the scenario's nominal vehicle (what the controller knows) and its perturbed
plant, build the reference and the disturbance, then for k = 0 .. N-1 call the controller
with the measured state and the reference at t_k, and advance the plant over
[t_k, t_k + dt] with the commanded thrust held (zero-order hold) and the disturbance read at
the RK4 stage times. Everything is logged at the controller's instants.

The sea ( scenario tables of :mod:`msvctl.scenario.sea` and
:mod:`msvctl.scenario.sensors`): with ``[sensors]`` the controller gets the sensor output
(:class:`msvctl.scenario.sensors.SensorRun`) instead of the truth; with ``[current]``,
``[thruster_dynamics]`` or ``[[events]]`` the plant is advanced by ``msv_plant_step_sea``
(current at the RK4 stage times, thrusters as a plant state, failed thrusters giving zero
from their event on), the controller is told of a failure after its ``detection_delay``
(``Controller.set_faults``), and with ``feedback = true`` it gets the mean applied thrust
of each sample (``Controller.report_applied``). Without these tables a run is bit-identical
to one before them.

Two engines run this loop (``simulate(..., engine=...)``): "c", the whole loop in one C call
(``msv_sil_run`` of c_src/ground/sil.c, ground-only code that firmware never links: about
8,600x real time on the paper scenario against about 740x, bench/sil_speed.py), and
"python", one cffi call per controller and plant step, kept for controllers that are not
the library's (PIL through ``make_controller``, controllers written in Python) and for the
float build. Both prepare
the same inputs (:func:`_prepare`: the reference at t_k, the disturbance and the current at
the RK4 stage times, the fault schedules, the sensor errors drawn by numpy) and give
bit-identical logs (tests/test_sil_c.py).
"""

from __future__ import annotations

import dataclasses
import json
import os
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any, Literal

import numpy as np
import numpy.typing as npt

from msvctl._config import is_path
from msvctl._core import Backend, Precision, backend, check
from msvctl.control.allocation import AXES
from msvctl.control.controller import KINDS, Controller
from msvctl.control.factory import PYTHON_KINDS, controller_for
from msvctl.control.interface import ControllerLike
from msvctl.control.navigator import Navigator
from msvctl.errors import ControllerError, MsvError
from msvctl.model.dynamics import J
from msvctl.model.plant import Plant
from msvctl.model.vehicle import Vehicle
from msvctl.scenario.nav_sensors import NavSensorStream
from msvctl.scenario.scenario import Scenario, load_scenario
from msvctl.scenario.sea import fault_schedule, has_sea, released_axes
from msvctl.scenario.sensors import SensorRun
from msvctl.sim import metrics

__all__ = [
    "ENGINES",
    "SimResult",
    "SimulationError",
    "load_run",
    "simulate",
]

FloatArray = npt.NDArray[np.float64]

#: Loop engines of :func:`simulate`: "auto" (the C loop whenever it can run the
#: controller), "c" (``msv_sil_run``, c_src/ground/sil.c) and "python" (the loop below).
ENGINES = ("auto", "c", "python")
Engine = Literal["auto", "c", "python"]


class SimulationError(MsvError):
    """The plant could not be advanced (it diverged or reached the Euler-angle singularity)."""


@dataclass
class SimResult:
    """Logged closed-loop run. Arrays have one row per controller instant t_k.

    ``t`` (N + 1,) holds t_0 .. t_N, the instants of the states: ``eta``/``nu`` (N + 1, 6)
    include the final state (and ``eta_r``/``eta_dot_r`` the reference there), so ``t`` has
    one sample more than the per-step logs; :attr:`t_steps` (``t[:-1]``, N samples) is the
    time axis of those. The per-step logs ``thrust`` (N, n),
    ``tau``/``tau_achieved``/``w_hat`` (N, 6), ``sat_mask``/``status`` (N,) are the
    controller's outputs at t_k; ``w_true`` (N, 6) is the plant's lumped disturbance at t_k
    (end of the previous interval; at t_0 with zero thrust).

    The sea (always filled): ``eta_meas``/``nu_meas`` (N, 6) what the controller was given
    (NaN in a drop-out; the truth without ``[sensors]``), ``thrust_applied`` (N, n) the mean
    thrust the plant applied over [t_k, t_k + dt] (= ``thrust`` for instant thrusters),
    ``current`` (N, 3) the current at t_k (NED, m/s), ``fault_mask`` (N,) the plant's failed
    thrusters, ``fault_known`` (N,) the controller's, ``lost_dof`` (N,) the DOF count
    ``set_faults`` returned, ``lost_axes`` (N,) the bit mask of the axes (bit j =
    :data:`msvctl.control.allocation.AXES` [j]) that enter a lost wrench direction
    (``Controller.lost()``). ``meta["faults"]`` lists every change of the controller's
    fault set: ``t`` (s), ``failed`` (thruster indices), ``lost_dof``, ``lost_axes``
    (names), ``lost_directions`` (rows of unit wrench directions, forces before
    moments) and ``released`` (the NED axes whose reference follows the measurement with
    ``[guidance] lost_dof = "release"``; ``eta_r`` stays the planned reference, so the
    errors of released axes are against the plan).

    With ``[log] every = k`` the run keeps every k-th controller instant (``meta["log_every"]
    = k``, rows t_0, t_k, t_2k ...; ``dt`` stays the controller's sample time): metrics are
    those of the kept samples (a thrust rate over k dt, not dt). :meth:`save` writes a run
    and :func:`load_run` reads it back.

    With the onboard navigator (``[navigator]``): ``eta_meas``/``nu_meas`` are its estimate
    (what the controller was given), ``nav_pos_std`` and ``nav_vel_std`` (N, 3) its 1-sigma
    position (m) and NED velocity (m/s) uncertainty, ``nav_mode`` (N,) its mode (0 ok, 1
    degraded, 2 invalid) and ``nav_health`` (N,) its health word (``MSV_NAV_H_*``,
    :data:`msvctl.control.navigator.HEALTH_BITS`); None without it.
    """

    scenario: str
    controller: str
    t: FloatArray
    eta: FloatArray
    nu: FloatArray
    eta_r: FloatArray
    eta_dot_r: FloatArray
    thrust: FloatArray
    tau: FloatArray
    tau_achieved: FloatArray
    w_hat: FloatArray
    w_true: FloatArray
    disturbance: FloatArray
    sat_mask: npt.NDArray[np.int64]
    status: npt.NDArray[np.int64]
    dt: float
    settle_time: float
    wall_time: float = 0.0
    meta: dict[str, Any] = field(default_factory=dict)
    eta_meas: FloatArray | None = None
    nu_meas: FloatArray | None = None
    thrust_applied: FloatArray | None = None
    current: FloatArray | None = None
    fault_mask: npt.NDArray[np.int64] | None = None
    fault_known: npt.NDArray[np.int64] | None = None
    lost_dof: npt.NDArray[np.int64] | None = None
    lost_axes: npt.NDArray[np.int64] | None = None
    nav_pos_std: FloatArray | None = None
    nav_vel_std: FloatArray | None = None
    nav_mode: npt.NDArray[np.int64] | None = None
    nav_health: npt.NDArray[np.int64] | None = None

    @property
    def t_steps(self) -> FloatArray:
        """Controller instants t_0 .. t_{N-1} (the rows of the per-step logs)."""
        return self.t[:-1]

    def __repr__(self) -> str:
        """One line: what was run, its length and whether any step was refused (the arrays
        are attributes; ``metrics()`` gives the figures)."""
        n = int(np.asarray(self.status).size)
        refused = int(np.count_nonzero(np.asarray(self.status)))
        t_end = float(self.t[-1]) if np.asarray(self.t).size else 0.0
        return (f"SimResult(scenario={self.scenario!r}, controller={self.controller!r}, "
                f"steps={n}, t=0..{t_end:g} s, thrusters={np.asarray(self.thrust).shape[-1]}, "
                f"refused_steps={refused})")

    def error(self) -> FloatArray:
        """Tracking error eta - eta_r, angles wrapped to (-pi, pi], (N + 1, 6)."""
        return metrics.tracking_error(self.eta, self.eta_r)

    def rms(self) -> FloatArray:
        """RMS tracking error per axis (m, m, m, rad, rad, rad) after ``settle_time``."""
        return np.asarray(metrics.rms(self.error(), self.t, self.settle_time), dtype=np.float64)

    def metrics(self, settle_time: float | None = None) -> dict[str, Any]:
        """All metrics of :func:`msvctl.sim.metrics.summarize` for this run, and the sea's.

        Over the samples with ``t >= settle_time`` (default: the scenario's). Added keys:
        ``error_steps`` (steps at which the controller returned an error status and gave
        the safe output), ``lost_dof`` (largest number of wrench DOF lost to thruster
        faults) and ``lost_axes`` (names of the axes in a lost direction, in
        :data:`msvctl.control.allocation.AXES` order), all over the same window.
        """
        st = self.settle_time if settle_time is None else settle_time
        out: dict[str, Any] = metrics.summarize(
            self.t_steps,
            self.eta[:-1],
            self.eta_r[:-1],
            self.thrust,
            self.w_hat,
            self.w_true,
            self.sat_mask,
            st,
        )
        keep = self.t_steps >= st
        out["error_steps"] = int(np.count_nonzero(self.status[keep]))
        lost = np.zeros(0, np.int64) if self.lost_dof is None else self.lost_dof[keep]
        out["lost_dof"] = int(lost.max()) if lost.size else 0
        mask = 0
        if self.lost_axes is not None:
            for v in np.unique(self.lost_axes[keep]):
                mask |= int(v)
        out["lost_axes"] = tuple(a for j, a in enumerate(AXES) if mask >> j & 1)
        return out

    def save(self, path: str | Path) -> Path:
        """Write the run to a compressed ``.npz`` that :func:`load_run` reads back.

        Entries: every array of the run under its attribute name, ``scenario``,
        ``controller``, ``dt``, ``settle_time``, ``wall_time`` (0-d), ``meta_json`` (the
        JSON of ``meta`` without its arrays) and ``meta.<key>`` for each array in ``meta``.
        Returns the path written (numpy adds ``.npz`` when missing).
        """
        p = Path(path)
        arrays = {k: getattr(self, k) for k in _RUN_LOGS}
        arrays.update({k: v for k in _SEA_LOGS if (v := getattr(self, k)) is not None})
        meta = {k: v for k, v in self.meta.items() if not isinstance(v, np.ndarray)}
        arrays.update(
            {f"meta.{k}": v for k, v in self.meta.items() if isinstance(v, np.ndarray)}
        )
        np.savez_compressed(
            p,
            scenario=np.array(self.scenario),
            controller=np.array(self.controller),
            dt=np.array(self.dt),
            settle_time=np.array(self.settle_time),
            wall_time=np.array(self.wall_time),
            meta_json=np.array(json.dumps(meta, default=_json_default)),
            **arrays,
        )
        return p if p.suffix == ".npz" else p.with_name(p.name + ".npz")

    def decimated(self, every: int) -> SimResult:
        """The run with every ``every``-th controller instant (``[log] every``).

        Keeps t_0, t_k, ... t_N of the states (N must be a multiple of ``every``) and the
        per-step rows 0, k, 2k ...; ``meta["log_every"]`` records ``every``.
        """
        if isinstance(every, bool) or not isinstance(every, int) or every < 1:
            raise ValueError(f"every: must be an integer >= 1, got {every!r}")
        n = len(self.t) - 1
        if n % every:
            raise ValueError(f"every: must divide the number of steps {n}, got {every}")
        if every == 1:
            return self
        changes: dict[str, Any] = {}
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            if isinstance(v, np.ndarray) and v.ndim >= 1:
                changes[f.name] = np.ascontiguousarray(v[::every])
        meta = dict(self.meta)
        meta["log_every"] = every * int(meta.get("log_every", 1))
        return dataclasses.replace(self, meta=meta, **changes)


_RUN_LOGS = (
    "t", "eta", "nu", "eta_r", "eta_dot_r", "thrust", "tau", "tau_achieved", "w_hat", "w_true",
    "disturbance", "sat_mask", "status",
)


_SEA_LOGS = (
    "eta_meas", "nu_meas", "thrust_applied", "current", "fault_mask", "fault_known", "lost_dof",
    "lost_axes", "nav_pos_std", "nav_vel_std", "nav_mode", "nav_health",
)


def _json_default(v: Any) -> Any:
    if isinstance(v, np.generic):
        return v.item()
    if isinstance(v, np.ndarray):
        return v.tolist()
    raise TypeError(f"meta: {type(v).__name__} is not JSON serialisable")


def load_run(path: str | Path) -> SimResult:
    """Read a run written by :meth:`SimResult.save` (``msvctl run``/``paper`` write them).

    Raises:
        FileNotFoundError: no such file.
        MsvError: the file is not a saved run (names the entry that is missing or bad).
    """
    p = Path(path)
    try:
        z = np.load(p, allow_pickle=False)
    except FileNotFoundError:
        raise
    except EOFError:
        raise MsvError(f"{p}: not a saved run (.npz): the file is empty") from None
    except (OSError, ValueError) as exc:
        # (numpy's text for a non-.npz file advises allow_pickle: not a user's remedy here)
        why = "not an .npz archive" if "pickle" in str(exc) else str(exc)
        raise MsvError(f"{p}: not a saved run (.npz): {why}") from None
    if not hasattr(z, "files"):  # a plain .npy array, not an archive of a run's logs
        raise MsvError(f"{p}: not a saved run (.npz): a single array, not an archive")
    with z:
        missing = [k for k in (*_RUN_LOGS, "scenario", "controller", "dt", "settle_time")
                   if k not in z.files]  # fmt: skip
        if missing:
            raise MsvError(f"{p}: not a saved run: missing {', '.join(missing)}")
        meta: dict[str, Any] = {}
        if "meta_json" in z.files:
            try:
                meta = json.loads(str(z["meta_json"]))
            except ValueError as exc:
                raise MsvError(f"{p}: meta_json: not valid JSON ({exc})") from None
        meta.update({k[5:]: z[k] for k in z.files if k.startswith("meta.")})
        optional = {k: z[k] for k in _SEA_LOGS if k in z.files}
        return SimResult(
            scenario=str(z["scenario"]),
            controller=str(z["controller"]),
            dt=float(z["dt"]),
            settle_time=float(z["settle_time"]),
            wall_time=float(z["wall_time"]) if "wall_time" in z.files else 0.0,
            meta=meta,
            **{k: z[k] for k in _RUN_LOGS},
            **optional,
        )


_POSE_NAMES = ("x", "y", "z", "phi", "theta", "psi")


def _released_reference(
    ref: tuple[FloatArray, FloatArray, FloatArray],
    axes: tuple[int, ...],
    eta_m: FloatArray,
    nu_m: FloatArray,
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """``[guidance] lost_dof = "release"``: the reference of ``axes`` is the measured pose,
    its rate the measured ``J(eta) nu`` and its acceleration zero (no error, no demand)."""
    r0, r1, r2 = (np.array(x, dtype=float) for x in ref)
    idx = list(axes)
    r0[idx] = eta_m[idx]
    if np.all(np.isfinite(eta_m)) and np.all(np.isfinite(nu_m)):
        try:
            jm = J(eta_m)
            for j in idx:  # (J nu)_j summed left to right, as the C loop does (sil.c)
                acc = 0.0
                for i in range(6):
                    acc += float(jm[j, i]) * float(nu_m[i])
                r1[j] = acc
        except ControllerError:  # at the Euler singularity the step refuses anyway
            r1[idx] = np.nan
    else:
        r1[idx] = np.nan  # a drop-out: the step refuses (MSV_E_NONFINITE) as it would anyway
    r2[idx] = 0.0
    return r0, r1, r2


def _fault_entry(
    t: float, known: int, n_thr: int, lost_dof: int, ld: Any, guidance: str
) -> tuple[dict[str, Any], tuple[int, ...]]:
    """One ``meta["faults"]`` entry, and the NED axes released with it."""
    release = released_axes(ld.axes) if guidance == "release" else ()
    return {
        "t": t,
        "failed": [i for i in range(n_thr) if (known >> i) & 1],
        "lost_dof": lost_dof,
        "lost_axes": list(ld.axes),
        "lost_directions": ld.directions.tolist(),
        "released": [_POSE_NAMES[j] for j in release],
    }, release


@dataclass
class _Run:
    """Everything one run needs, prepared the same way for both engines, and its logs."""

    sc: Scenario
    controller: str
    ctrl: ControllerLike
    plant: Plant
    t: FloatArray
    eta_r: FloatArray
    eta_dot_r: FloatArray
    eta_ddot_r: FloatArray
    d_fine: FloatArray
    c_fine: FloatArray | None
    f_plant: npt.NDArray[np.int64]
    f_ctrl: npt.NDArray[np.int64]
    sens: SensorRun | None
    eta0: FloatArray
    nu0: FloatArray
    sea: bool
    feedback: bool
    n_thr: int
    vehicle: str
    nav: Navigator | None = None
    nav_stream: NavSensorStream | None = None
    nav_aid: bool = False
    nav_offset: int = 0  # the stream's samples before the run (the navigator's pre-roll)
    nav_accel: Any = None  # the aid of the next sample
    # the logs (filled by the engine)
    log_eta: FloatArray = field(init=False)
    log_nu: FloatArray = field(init=False)
    thrust: FloatArray = field(init=False)
    tau: FloatArray = field(init=False)
    tau_ach: FloatArray = field(init=False)
    w_hat: FloatArray = field(init=False)
    w_true: FloatArray = field(init=False)
    sat: npt.NDArray[np.int64] = field(init=False)
    status: npt.NDArray[np.int64] = field(init=False)
    eta_meas: FloatArray = field(init=False)
    nu_meas: FloatArray = field(init=False)
    thrust_applied: FloatArray = field(init=False)
    lost: npt.NDArray[np.int64] = field(init=False)
    lost_axes: npt.NDArray[np.int64] = field(init=False)
    nav_pos_std: FloatArray = field(init=False)
    nav_vel_std: FloatArray = field(init=False)
    nav_mode: npt.NDArray[np.int64] = field(init=False)
    nav_health: npt.NDArray[np.int64] = field(init=False)
    faults: list[dict[str, Any]] = field(default_factory=list)

    def __post_init__(self) -> None:
        n, m = self.sc.n_steps, self.n_thr
        self.log_eta, self.log_nu = np.empty((n + 1, 6)), np.empty((n + 1, 6))
        self.thrust, self.thrust_applied = np.zeros((n, m)), np.zeros((n, m))
        self.tau, self.tau_ach = np.zeros((n, 6)), np.zeros((n, 6))
        self.w_hat, self.w_true = np.zeros((n, 6)), np.zeros((n, 6))
        self.sat, self.status = np.zeros(n, dtype=np.int64), np.zeros(n, dtype=np.int64)
        self.eta_meas, self.nu_meas = np.empty((n, 6)), np.empty((n, 6))
        self.lost, self.lost_axes = np.zeros(n, dtype=np.int64), np.zeros(n, dtype=np.int64)
        self.nav_pos_std, self.nav_vel_std = np.zeros((n, 3)), np.zeros((n, 3))
        self.nav_mode, self.nav_health = np.zeros(n, dtype=np.int64), np.zeros(n, dtype=np.int64)

    def plant_error(self, k: int, err: ControllerError) -> SimulationError:
        """The error a plant failure at step ``k`` raises (the same for both engines)."""
        return SimulationError(
            f"plant step at t = {self.t[k]:.3f} s failed with {self.controller}: {err}"
        )


_VEHICLE_CACHE: dict[Any, Vehicle] = {}
_VEHICLE_CACHE_SIZE = 64


def _cached(key: Any, make: Callable[[], Vehicle]) -> Vehicle:
    """``make()``, remembered under ``key`` (the oldest entry goes when the cache is full)."""
    veh = _VEHICLE_CACHE.get(key)
    if veh is None:
        veh = make()
        if len(_VEHICLE_CACHE) >= _VEHICLE_CACHE_SIZE:
            _VEHICLE_CACHE.pop(next(iter(_VEHICLE_CACHE)))
        _VEHICLE_CACHE[key] = veh
    return veh


def _vehicles(sc: Scenario, seed: int | None) -> tuple[Vehicle, Vehicle]:
    """``(sc.nominal_vehicle(), sc.plant_vehicle(nominal, seed))``, each parsed, perturbed
    and checked once per input: the nominal per content of its TOML file, the plant per
    (nominal, ``[uncertainty]``, seed). Vehicles are frozen values, and building them costs
    more than a run's loop in C (campaigns run one scenario thousands of times)."""
    spec = os.fspath(sc.vehicle)
    try:
        if is_path(spec):
            raw = Path(spec).read_bytes()
        else:
            raw = resources.files("msvctl").joinpath("vehicles", f"{spec}.toml").read_bytes()
        key: Any = ("nominal", spec, raw)
        nominal = _cached(key, sc.nominal_vehicle)
        tkey = ("plant", key, sc.uncertainty, seed)
        hash(tkey)
    except (OSError, TypeError):  # not cacheable: build as the scenario does
        nominal = sc.nominal_vehicle()  # (its own error for a missing file)
        return nominal, sc.plant_vehicle(nominal, seed)
    return nominal, _cached(tkey, lambda: sc.plant_vehicle(nominal, seed))


def _prepare(
    sc: Scenario,
    controller: str,
    seed: int | None,
    precision: Precision,
    make_controller: Callable[[Controller], ControllerLike] | None,
) -> _Run:
    """Vehicles, controller, plant, and every pre-sampled input of one run."""
    nominal, truth = _vehicles(sc, seed)
    ctrl: ControllerLike = controller_for(sc, controller, nominal, precision)
    if make_controller is not None:
        ctrl = make_controller(ctrl)
    plant = Plant(truth, nominal)
    n_steps, n_sub, dt = sc.n_steps, sc.plant_substeps, sc.dt
    h = dt / n_sub
    t = np.arange(n_steps + 1) * dt
    reference = sc.reference()
    eta_r, eta_dot_r, eta_ddot_r = reference.evaluate(t)
    # the disturbance at every RK4 stage time: t_k + j h / 2, j = 0 .. 2 n_sub
    t_fine = np.arange(2 * n_sub * n_steps + 1) * (h / 2.0)
    d_fine = np.ascontiguousarray(sc.disturbance(seed).evaluate(t_fine), dtype=np.float64)
    eta, nu = sc.initial_state(reference)
    td = sc.thruster_dynamics
    if td is not None:
        plant.set_thrusters(td.time_constant, td.rate_limit, td.dead_band)
    c_fine = None if sc.current is None else sc.current.evaluate(t_fine)
    f_plant, f_ctrl = fault_schedule(sc.events, n_steps, dt)
    sens = None
    if sc.sensors is not None:
        cfg = sc.sensors if seed is None else dataclasses.replace(sc.sensors, seed=seed)
        sens = cfg.realise(n_steps, dt, sc.seed)
    nav, nav_stream = None, None
    if sc.navigator is not None:
        if not callable(getattr(ctrl, "step_nav", None)):
            raise ValueError(
                "the onboard navigator ([navigator]) runs with a controller that has "
                f"step_nav: the library's kinds {', '.join(KINDS)} (on the host, or on the "
                f"target with make_controller=PilController), not {controller!r}"
            )
        nav = Navigator(dt=dt, precision=precision, **sc.navigator.config(sc.nav_sensors))
        if sc.nav_sensors is not None:
            ns = sc.nav_sensors if seed is None else dataclasses.replace(sc.nav_sensors, seed=seed)
            pre = round(sc.navigator.pre_roll / dt)
            # the sensors' stream starts pre_roll before the run (its windows stay put)
            nav_stream = ns.shifted(pre * dt).start(dt, pre + n_steps, sc.seed)
    return _Run(
        sc=sc, controller=controller, ctrl=ctrl, plant=plant, t=t, eta_r=eta_r,
        eta_dot_r=eta_dot_r, eta_ddot_r=eta_ddot_r, d_fine=d_fine, c_fine=c_fine,
        f_plant=f_plant, f_ctrl=f_ctrl, sens=sens, eta0=np.asarray(eta, dtype=np.float64),
        nu0=np.asarray(nu, dtype=np.float64),
        sea=has_sea(sc.current, sc.thruster_dynamics, sc.events),
        feedback=td is not None and td.feedback, n_thr=nominal.n_thrusters,
        vehicle=nominal.name, nav=nav, nav_stream=nav_stream,
        nav_aid=sc.navigator is not None and sc.navigator.aid == "reference",
    )  # fmt: skip


def _loop_python(run: _Run, progress: Callable[[float], None] | None) -> None:
    """The closed loop in Python, one controller and plant call per step."""
    sc, ctrl, plant, sens = run.sc, run.ctrl, run.plant, run.sens
    n_steps, n_sub, dt = sc.n_steps, sc.plant_substeps, sc.dt
    h = dt / n_sub
    n_thr, sea, t = run.n_thr, run.sea, run.t
    d_fine, c_fine, f_plant, f_ctrl = run.d_fine, run.c_fine, run.f_plant, run.f_ctrl
    eta_r, eta_dot_r, eta_ddot_r = run.eta_r, run.eta_dot_r, run.eta_ddot_r
    log_eta, log_nu, w_true = run.log_eta, run.log_nu, run.w_true
    thrust, tau, tau_ach, w_hat = run.thrust, run.tau, run.tau_ach, run.w_hat
    sat, status, thrust_applied = run.sat, run.status, run.thrust_applied
    eta_meas, nu_meas, lost, lost_axes = run.eta_meas, run.nu_meas, run.lost, run.lost_axes
    eta, nu = run.eta0, run.nu0
    applied = np.zeros(n_thr)
    known, lost_now, axes_now = 0, 0, 0
    release: tuple[int, ...] = ()  # NED axes whose reference follows the measurement
    row0 = c_fine[0] if sea and c_fine is not None else None  # the current row at t_0
    _, w_now = plant.accel(eta, nu, applied, d_fine[0], row0)
    every = max(1, n_steps // 50)
    stride = 2 * n_sub
    nav, nav_stream = run.nav, run.nav_stream
    nav_mode = 2  # the navigator's mode at the last sample (2: invalid, none yet)
    pre = 0
    if nav is not None and nav_stream is not None:
        # the pre-roll: the navigator alone, the vehicle at rest at its initial state
        pre = round(run.sc.navigator.pre_roll / run.sc.dt) if run.sc.navigator else 0
        # (on a target, PilController.step_nav_alone: its navigator runs the pre-roll too)
        alone = getattr(run.ctrl, "step_nav_alone", None)
        for j in range(pre):
            rec = nav_stream.measure(j, eta, nu)
            nav_mode = (nav.step(rec) if alone is None else alone(nav, rec)).mode
    run.nav_offset = pre
    for k in range(n_steps):
        log_eta[k], log_nu[k], w_true[k] = eta, nu, w_now
        if nav is not None:
            # what the controller is given is the navigator's estimate (below); the
            # released reference of a fault takes the last one
            eta_m, nu_m = (eta_meas[k - 1], nu_meas[k - 1]) if k else (eta, nu)
        else:
            eta_m, nu_m = (eta, nu) if sens is None else sens.measure(k, eta, nu)
            eta_meas[k], nu_meas[k] = eta_m, nu_m
        if f_ctrl[k] != known:
            known = int(f_ctrl[k])
            lost_now = _set_faults(ctrl, np.array([(known >> i) & 1 for i in range(n_thr)]) != 0)
            ld = ctrl.lost()
            axes_now = sum(1 << AXES.index(a) for a in ld.axes)
            entry, release = _fault_entry(float(t[k]), known, n_thr, lost_now, ld, sc.guidance)
            run.faults.append(entry)
        lost[k], lost_axes[k] = lost_now, axes_now
        ref = (eta_r[k], eta_dot_r[k], eta_ddot_r[k])
        if release:
            ref = _released_reference(ref, release, eta_m, nu_m)
        try:
            if nav is None:
                out = ctrl.step(eta_m, nu_m, *ref)
            else:
                out = _nav_step(run, k, nav, nav_stream, eta, nu, ref, nav_mode)
                nav_mode = int(run.nav_mode[k])
            thrust[k], tau[k], tau_ach[k], w_hat[k] = (
                out.thrust, out.tau, out.tau_achieved, out.w_hat
            )
            sat[k] = out.sat_mask
        except ControllerError as err:
            status[k] = err.status
            safe = getattr(err, "output", None)
            if safe is not None:  # the safe output (zero thrust unless safe_mode)
                thrust[k] = safe.thrust
            if nav is not None:
                _nav_log(run, k, err.nav_output)  # type: ignore[attr-defined]
                nav_mode = int(run.nav_mode[k])
        sl = slice(stride * k, stride * (k + 1) + 1)
        try:
            if sea:
                eta, nu, applied, thrust_applied[k], w_now, _ = plant.step_sea(
                    eta, nu, applied, thrust[k], d_fine[sl], h,
                    None if c_fine is None else c_fine[sl], int(f_plant[k]),
                )  # fmt: skip
            else:
                eta, nu, w_now, _ = plant.step(eta, nu, thrust[k], d_fine[sl], h)
                thrust_applied[k] = thrust[k]
        except ControllerError as err:
            raise run.plant_error(k, err) from err
        if run.feedback:
            ctrl.report_applied(thrust_applied[k])
        if progress is not None and (k % every == 0):
            progress(k / n_steps)
    log_eta[n_steps], log_nu[n_steps] = eta, nu


def _set_faults(ctrl: ControllerLike, failed: npt.ArrayLike) -> int:
    """``ctrl.set_faults(failed)``, the DOF lost. Every thruster failed is applied with
    ``MSV_E_NO_THRUST`` (ctrl.h): the run goes on, each step then an error step with the safe
    output (as the C loop, msv_sil_run, does), all 6 DOF lost."""
    try:
        return ctrl.set_faults(failed)
    except ControllerError as err:
        if err.status_name != "MSV_E_NO_THRUST":
            raise
        return 6


def _nav_log(run: _Run, k: int, nout: Any) -> None:
    """Log the navigator's output of step ``k``: the estimate the controller was given."""
    run.eta_meas[k], run.nu_meas[k] = nout.eta, nout.nu
    run.nav_pos_std[k], run.nav_vel_std[k] = nout.pos_std, nout.vel_std
    run.nav_mode[k], run.nav_health[k] = nout.mode, nout.health


def _nav_step(run: _Run, k: int, nav: Navigator, stream: NavSensorStream | None,
              eta: FloatArray, nu: FloatArray, ref: tuple[FloatArray, FloatArray, FloatArray],
              last_mode: int) -> Any:  # fmt: skip
    """One sample with the onboard navigator: the sensors' record of step ``k`` (the truth
    up to now) with the prediction's aid (``aid = "reference"``, while the estimate is
    valid), then the controller on the estimate (``Controller.step_nav``). The aid: the
    law's commanded NED acceleration (in degraded mode, the plan's own horizontally: the
    released x and y get no feedback), when the last step's allocation delivered it."""
    rec: dict[str, Any] = {} if stream is None else stream.measure(k + run.nav_offset, eta, nu)
    if run.nav_aid and last_mode < 2 and run.nav_accel is not None:
        rec["accel"] = run.nav_accel
        rec["accel_valid"] = 1
    run.nav_accel = None
    assert run.sc.navigator is not None
    out, nout = run.ctrl.step_nav(  # type: ignore[attr-defined]
        nav, rec, *ref, rejoin_limit=run.sc.navigator.rejoin_limit)
    _nav_log(run, k, nout)
    # the aid of the next interval: the MPC law's commanded NED acceleration of the
    # position, eta_ddot_r - k0 e - k1 e_dot on the estimate (law (13); for DOB-SMC the
    # same form, an approximation of its own law), when the allocation delivered the
    # command (no axis limited): a saturated command is not the vehicle's acceleration
    if out.axis_limited:
        return out
    k0, k1 = run.ctrl.gains  # type: ignore[attr-defined]
    e = nout.eta[:3] - ref[0][:3]
    e_dot = J(nout.eta)[:3, :3] @ nout.nu[:3] - ref[1][:3]
    if nout.mode == 1:
        e[:2] = e_dot[:2] = 0.0  # degraded: x and y released, the plan's feedforward flown
    run.nav_accel = ref[2][:3] - k0 * e - k1 * e_dot
    return out


def _c_engine_ok(run: _Run, precision: Precision) -> bool:
    """Whether the C loop can run this controller: the library's own double build, without
    the onboard navigator (the Python loop runs it)."""
    return precision == "double" and type(run.ctrl) is Controller and run.nav is None


def _loop_c(run: _Run, progress: Callable[[float], None] | None) -> None:
    """The closed loop in C (``msv_sil_run``): same steps, same numbers as ``_loop_python``."""
    sc, ctrl = run.sc, run.ctrl
    be: Backend = backend("double")
    ffi, lib = be.ffi, be.lib
    n_steps = sc.n_steps
    keep: list[Any] = []  # every buffer handed to C stays alive until the run ends

    def buf(a: npt.NDArray[Any], ctype: str = "msv_real *") -> Any:
        keep.append(a)
        return ffi.cast(ctype, ffi.from_buffer(a))

    def real(a: npt.ArrayLike) -> Any:
        return buf(np.ascontiguousarray(a, dtype=np.float64))

    su = ffi.new("msv_sil_setup *")
    su.n_steps = n_steps
    su.n_sub = sc.plant_substeps
    su.h = sc.dt / sc.plant_substeps
    su.eta_r = real(run.eta_r)
    su.eta_dot_r = real(run.eta_dot_r)
    su.eta_ddot_r = real(run.eta_ddot_r)
    su.d = real(run.d_fine)
    su.current = ffi.NULL if run.c_fine is None else real(run.c_fine)
    su.f_plant = buf(np.ascontiguousarray(run.f_plant, dtype=np.int64), "int64_t *")
    su.f_ctrl = buf(np.ascontiguousarray(run.f_ctrl, dtype=np.int64), "int64_t *")
    su.sea, su.feedback = int(run.sea), int(run.feedback)
    su.release = int(sc.guidance == "release")
    sens = ffi.NULL
    if run.sens is not None:
        sr = run.sens
        sens = ffi.new("msv_sil_sensors *")
        sens.additive = real(sr.additive)
        sens.dropout = buf(np.ascontiguousarray(sr.dropout).view(np.uint8), "unsigned char *")
        for j in range(12):
            sens.latency[j] = int(sr.latency[j])
            sens.quantisation[j] = float(sr.quantisation[j])
    su.sensors = sens
    log = ffi.new("msv_sil_log *")
    for name, arr in (
        ("eta", run.log_eta), ("nu", run.log_nu), ("eta_meas", run.eta_meas),
        ("nu_meas", run.nu_meas), ("thrust", run.thrust), ("thrust_applied", run.thrust_applied),
        ("tau", run.tau), ("tau_achieved", run.tau_ach), ("w_hat", run.w_hat),
        ("w_true", run.w_true),
    ):  # fmt: skip
        setattr(log, name, buf(arr))
    for name, arr in (
        ("sat_mask", run.sat), ("status", run.status), ("lost_dof", run.lost),
        ("lost_axes", run.lost_axes),
    ):  # fmt: skip
        setattr(log, name, buf(arr, "int64_t *"))
    state = ffi.new("msv_sil_state *")
    plant_p = run.plant._p
    st = lib.msv_sil_start(state, plant_p, su, real(run.eta0), real(run.nu0))
    if st != 0:
        _raise_c(run, be, st, state)
    c = ctrl.cdata
    # with a progress callback, the run in pieces: the Python loop reports after the
    # steps k = 0, every, 2 every, ... (the state carries over, the numbers are the same)
    marks = [] if progress is None else list(range(0, n_steps, max(1, n_steps // 50)))
    for k in [*marks, None]:
        st = lib.msv_sil_run(state, c, plant_p, su, log, n_steps if k is None else k + 1)
        if st != 0:
            _raise_c(run, be, st, state)
        if progress is not None and k is not None:
            progress(k / n_steps)
    run.faults = _fault_log(run)


def _raise_c(run: _Run, be: Backend, status: int, state: Any) -> None:
    """Raise what the Python loop raises for the failure the C loop reports."""
    stage, k = int(state.fail_stage), int(state.fail_step)
    lib = be.lib
    sea = "_sea" if run.sea else ""
    if stage == lib.MSV_SIL_STAGE_PLANT:
        try:
            check(be, status, f"plant step{sea}")
        except ControllerError as err:
            raise run.plant_error(k, err) from err
    context = {
        int(lib.MSV_SIL_STAGE_START): f"plant accel{sea}",
        int(lib.MSV_SIL_STAGE_FAULTS): "set_faults",
        int(lib.MSV_SIL_STAGE_FEEDBACK): "report_applied",
    }.get(stage, "msv_sil_run")
    check(be, status, context)
    raise AssertionError("unreachable: a failed msv_sil call returned MSV_OK")  # pragma: no cover


def _fault_log(run: _Run) -> list[dict[str, Any]]:
    """``meta["faults"]`` of a C run: the controller's fault set at each change, replayed on
    a controller of the same configuration (what is lost depends on the set only)."""
    out: list[dict[str, Any]] = []
    f_ctrl = run.f_ctrl
    changes = np.flatnonzero(np.diff(f_ctrl, prepend=0) != 0)
    if changes.size == 0:
        return out
    scratch = controller_for(run.sc, run.controller, run.ctrl.vehicle)
    for k in changes:
        known = int(f_ctrl[k])
        lost_now = _set_faults(scratch, [i for i in range(run.n_thr) if (known >> i) & 1])
        entry, _ = _fault_entry(float(run.t[k]), known, run.n_thr, lost_now, scratch.lost(),
                                run.sc.guidance)  # fmt: skip
        out.append(entry)
    return out


def simulate(
    scenario: Scenario | str,
    controller: str = "dob-mpc",
    *,
    seed: int | None = None,
    precision: Precision = "double",
    progress: Callable[[float], None] | None = None,
    make_controller: Callable[[Controller], ControllerLike] | None = None,
    engine: Engine = "auto",
) -> SimResult:
    """Run one closed-loop simulation of ``scenario`` with ``controller``.

    Args:
        scenario: a :class:`Scenario` or a name/path for :func:`load_scenario`.
        controller: "dob-mpc", "i-mpc", "dob-smc", or a kind of
            :data:`~msvctl.control.factory.PYTHON_KINDS` ("nmpc", "dob-nmpc":
            :mod:`msvctl.control.nmpc`).
        seed: overrides the seeds of the disturbance and of random parameter uncertainty
            (campaigns draw one per run); ``None`` keeps the scenario's.
        precision: "double" or "float" build of the controller (the plant is always double).
        progress: called with the fraction done (0..1) about every 2 % of the run.
        make_controller: given the configured host controller, returns the object the loop
            calls instead (a :class:`~msvctl.control.interface.ControllerLike`), e.g.
            :class:`msvctl.target.pil.PilController`, the controller on a target (PIL).
        engine: "c" runs the whole loop in C (``msv_sil_run``, c_src/ground/sil.c: about
            10x faster, the same numbers); "python" the loop in Python, one cffi call per
            controller and plant step; "auto" (default) is "c" whenever it can run the
            controller: the library's own :class:`Controller` in double precision (not an
            object from ``make_controller``, e.g. PIL). "c" with ``make_controller`` or
            ``precision="float"`` raises ValueError before anything is built (the float
            controller and the double plant are two builds of the library).

    A controller error at a step (e.g. MSV_E_GIMBAL) is logged in ``status`` and the plant
    gets the controller's safe output for that step (zero thrust unless the scenario's
    ``[controller] safe_mode`` is "hold" or "ramp").

    Raises:
        SimulationError: the plant diverged (non-finite state) or hit the Euler singularity.
    """
    sc = scenario if isinstance(scenario, Scenario) else load_scenario(scenario)
    if controller not in KINDS and controller not in PYTHON_KINDS:
        raise ValueError(
            f"controller must be one of {sorted([*KINDS, *PYTHON_KINDS])}, not {controller!r}"
        )
    if engine not in ENGINES:
        raise ValueError(f"engine must be one of {list(ENGINES)}, not {engine!r}")
    if engine == "c" and (
        make_controller is not None or precision != "double" or controller in PYTHON_KINDS
        or sc.navigator is not None
    ):
        raise ValueError(
            'engine="c" runs the library\'s double-precision controller only, without the '
            'onboard navigator; use engine="python" (or "auto") with make_controller, '
            'precision="float", [navigator] or a controller written in Python (PYTHON_KINDS)'
        )
    t_start = time.perf_counter()
    run = _prepare(sc, controller, seed, precision, make_controller)
    use_c = engine == "c" or (engine == "auto" and _c_engine_ok(run, precision))
    (_loop_c if use_c else _loop_python)(run, progress)
    if progress is not None:
        progress(1.0)
    n_steps, stride = sc.n_steps, 2 * sc.plant_substeps
    c_fine = run.c_fine
    res = SimResult(
        scenario=sc.name,
        controller=controller,
        t=run.t,
        eta=run.log_eta,
        nu=run.log_nu,
        eta_r=run.eta_r,
        eta_dot_r=run.eta_dot_r,
        thrust=run.thrust,
        tau=run.tau,
        tau_achieved=run.tau_ach,
        w_hat=run.w_hat,
        w_true=run.w_true,
        disturbance=run.d_fine[::stride][:n_steps],
        sat_mask=run.sat,
        status=run.status,
        dt=sc.dt,
        settle_time=sc.settle_time,
        wall_time=time.perf_counter() - t_start,
        meta={
            "vehicle": run.vehicle,
            "plant_substeps": sc.plant_substeps,
            "precision": precision,
            "faults": run.faults,
            "engine": "c" if use_c else "python",
            "thrust_limits": bool(sc.thrust_limits),  # and the allocator's box (N), cached:
            "thrust_min": [float(x) for x in _vehicles(sc, seed)[0].thrust_min],
            "thrust_max": [float(x) for x in _vehicles(sc, seed)[0].thrust_max],
        },
        eta_meas=run.eta_meas,
        nu_meas=run.nu_meas,
        thrust_applied=run.thrust_applied,
        current=np.zeros((n_steps, 3)) if c_fine is None else c_fine[::stride][:n_steps, :3],
        fault_mask=run.f_plant,
        fault_known=run.f_ctrl,
        lost_dof=run.lost,
        lost_axes=run.lost_axes,
        nav_pos_std=None if run.nav is None else run.nav_pos_std,
        nav_vel_std=None if run.nav is None else run.nav_vel_std,
        nav_mode=None if run.nav is None else run.nav_mode,
        nav_health=None if run.nav is None else run.nav_health,
    )
    if run.nav is not None:
        res.meta["navigator"] = run.nav.counters
    return res.decimated(sc.log.every)  # [log] every (a post-step on the whole-run logs)
