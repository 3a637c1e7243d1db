"""Software-in-the-loop simulation: the C controller at dt, the C RK4 plant at dt / substeps.

One run: load the scenario's nominal vehicle (what the controller knows) and its perturbed
plant, build the reference and the disturbance, then for k = 0 .. N-1 call the controller
with the measured state and the reference at t_k, and advance the plant over
[t_k, t_k + dt] with the commanded thrust held (zero-order hold) and the disturbance read at
the RK4 stage times. Everything is logged at the controller's instants.

The sea (issue 8; scenario tables of :mod:`msvctl.sea` and :mod:`msvctl.sensors`): with
``[sensors]`` the controller gets the sensor output (:class:`msvctl.sensors.SensorRun`)
instead of the truth; with ``[current]``, ``[thruster_dynamics]`` or ``[[events]]`` the
plant is advanced by ``msv_plant_step_sea`` (current at the RK4 stage times, thrusters as
a plant state, failed thrusters giving zero from their event on), the controller is told of
a failure after its ``detection_delay`` (``Controller.set_faults``), and with
``feedback = true`` it gets the mean applied thrust of each sample
(``Controller.report_applied``). Without these tables a run is bit-identical to one before
them.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from msvctl import metrics
from msvctl._core import Precision
from msvctl.allocation import AXES
from msvctl.controller import KINDS, Controller
from msvctl.errors import ControllerError, MsvError
from msvctl.model import J
from msvctl.plant import Plant
from msvctl.scenario import Scenario, load_scenario
from msvctl.sea import fault_schedule, has_sea, released_axes
from msvctl.vehicle import Vehicle

__all__ = ["PYTHON_KINDS", "SimResult", "SimulationError", "controller_for", "simulate"]

FloatArray = npt.NDArray[np.float64]


class SimulationError(MsvError):
    """The plant could not be advanced (it diverged or reached the Euler-angle singularity)."""


@dataclass
class SimResult:
    """Logged closed-loop run. Arrays have one row per controller instant t_k.

    ``eta``/``nu`` (N + 1, 6) include the final state; the per-step logs ``thrust`` (N, n),
    ``tau``/``tau_achieved``/``w_hat`` (N, 6), ``sat_mask``/``status`` (N,) are the
    controller's outputs at t_k; ``w_true`` (N, 6) is the plant's lumped disturbance at t_k
    (end of the previous interval; at t_0 with zero thrust).

    The sea (always filled): ``eta_meas``/``nu_meas`` (N, 6) what the controller was given
    (NaN in a drop-out; the truth without ``[sensors]``), ``thrust_applied`` (N, n) the mean
    thrust the plant applied over [t_k, t_k + dt] (= ``thrust`` for instant thrusters),
    ``current`` (N, 3) the current at t_k (NED, m/s), ``fault_mask`` (N,) the plant's failed
    thrusters, ``fault_known`` (N,) the controller's, ``lost_dof`` (N,) the DOF count
    ``set_faults`` returned, ``lost_axes`` (N,) the bit mask of the axes (bit j =
    :data:`msvctl.allocation.AXES` [j]) that enter a lost wrench direction
    (``Controller.lost()``). ``meta["faults"]`` lists every change of the controller's
    fault set: ``t`` (s), ``failed`` (thruster indices), ``lost_dof``, ``lost_axes``
    (names), ``lost_directions`` (rows of unit wrench directions, forces before
    moments) and ``released`` (the NED axes whose reference follows the measurement with
    ``[guidance] lost_dof = "release"``; ``eta_r`` stays the planned reference, so the
    errors of released axes are against the plan).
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

    @property
    def t_steps(self) -> FloatArray:
        """Controller instants t_0 .. t_{N-1} (the rows of the per-step logs)."""
        return self.t[:-1]

    def error(self) -> FloatArray:
        """Tracking error eta - eta_r, angles wrapped to (-pi, pi], (N + 1, 6)."""
        return metrics.tracking_error(self.eta, self.eta_r)

    def rms(self) -> FloatArray:
        """RMS tracking error per axis (m, m, m, rad, rad, rad) after ``settle_time``."""
        return np.asarray(metrics.rms(self.error(), self.t, self.settle_time), dtype=np.float64)

    def metrics(self, settle_time: float | None = None) -> dict[str, Any]:
        """All metrics of :func:`msvctl.metrics.summarize` for this run, and the sea's.

        Over the samples with ``t >= settle_time`` (default: the scenario's). Added keys:
        ``error_steps`` (steps at which the controller returned an error status and gave
        the safe output), ``lost_dof`` (largest number of wrench DOF lost to thruster
        faults) and ``lost_axes`` (names of the axes in a lost direction, in
        :data:`msvctl.allocation.AXES` order), all over the same window.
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
        """Write every array to a compressed ``.npz`` (plus scenario/controller names)."""
        p = Path(path)
        arrays = {
            k: getattr(self, k)
            for k in (
                "t", "eta", "nu", "eta_r", "eta_dot_r", "thrust", "tau", "tau_achieved",
                "w_hat", "w_true", "disturbance", "sat_mask", "status",
            )
        }
        arrays.update({k: v for k in _SEA_LOGS if (v := getattr(self, k)) is not None})
        np.savez_compressed(
            p,
            scenario=np.array(self.scenario),
            controller=np.array(self.controller),
            dt=np.array(self.dt),
            settle_time=np.array(self.settle_time),
            **arrays,
        )
        return p if p.suffix == ".npz" else p.with_name(p.name + ".npz")


_SEA_LOGS = (
    "eta_meas", "nu_meas", "thrust_applied", "current", "fault_mask", "fault_known", "lost_dof",
    "lost_axes",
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
            r1[idx] = (J(eta_m) @ nu_m)[idx]
        except ControllerError:  # at the Euler singularity the step refuses anyway
            r1[idx] = np.nan
    else:
        r1[idx] = np.nan  # a drop-out: the step refuses (MSV_E_NONFINITE) as it would anyway
    r2[idx] = 0.0
    return r0, r1, r2


#: Controllers written in Python (run by the Python loop), by kind: "module:factory", the
#: factory called as ``factory(scenario, kind, vehicle, precision)`` and returning an object
#: with the interface of :class:`Controller` that the loop uses (``step``, ``set_faults``,
#: ``lost``, ``report_applied``). Imported on first use (optional dependencies).
PYTHON_KINDS: dict[str, str] = {
    "nmpc": "msvctl.nmpc:make_nmpc",
    "dob-nmpc": "msvctl.nmpc:make_nmpc",
}


def controller_for(
    sc: Scenario, kind: str, vehicle: Vehicle | None = None, precision: Precision = "double"
) -> Controller:
    """The controller of ``kind`` configured from the scenario's [controller] and
    [allocation] tables (a kind of :data:`PYTHON_KINDS`: built by its factory)."""
    if kind in PYTHON_KINDS:
        import importlib

        module, name = PYTHON_KINDS[kind].split(":")
        factory: Any = getattr(importlib.import_module(module), name)
        return factory(sc, kind, vehicle, precision)  # type: ignore[no-any-return]
    cs, al = sc.controller, sc.allocation
    return Controller(
        vehicle if vehicle is not None else sc.nominal_vehicle(),
        kind,
        dt=sc.dt,
        Tp=cs.Tp,
        rc=cs.rc,
        observer_bandwidth=np.asarray(cs.observer_bandwidth),
        k_i=cs.k_i,
        integral_limit=cs.integral_limit,
        c_s=cs.c_s,
        k_s=cs.k_s,
        boundary_layer=cs.boundary_layer,
        pitch_limit=cs.pitch_limit,
        observer_order=cs.observer_order,
        pose_filter_gain=np.asarray(cs.pose_filter_gain),
        velocity_filter_bandwidth=np.asarray(cs.velocity_filter_bandwidth),
        thrust_limits=sc.thrust_limits,
        alloc_weights=al.thrust_weights,
        wrench_weights=al.wrench_weights,
        priorities=al.priorities,
        thrust_rate_limits=al.rate_limit,
        alloc_method=al.method,
        precision=precision,
    )


def simulate(
    scenario: Scenario | str,
    controller: str = "dob-mpc",
    *,
    seed: int | None = None,
    precision: Precision = "double",
    progress: Callable[[float], None] | None = None,
    make_controller: Callable[[Controller], Any] | None = None,
) -> SimResult:
    """Run one closed-loop simulation of ``scenario`` with ``controller``.

    Args:
        scenario: a :class:`Scenario` or a name/path for :func:`load_scenario`.
        controller: "dob-mpc", "i-mpc", "dob-smc", or a kind of :data:`PYTHON_KINDS`
            ("nmpc", "dob-nmpc": :mod:`msvctl.nmpc`).
        seed: overrides the seeds of the disturbance and of random parameter uncertainty
            (campaigns draw one per run); ``None`` keeps the scenario's.
        precision: "double" or "float" build of the controller (the plant is always double).
        progress: called with the fraction done (0..1) about every 2 % of the run.
        make_controller: given the configured host controller, returns the object the loop
            calls instead (same ``step``/``set_faults``/``report_applied`` interface), e.g.
            :class:`msvctl.pil.PilController`, the controller on a target (PIL).

    A controller error at a step (e.g. MSV_E_GIMBAL) is logged in ``status`` and the plant
    gets the controller's safe output, zero thrust, for that step.

    Raises:
        SimulationError: the plant diverged (non-finite state) or hit the Euler singularity.
    """
    sc = scenario if isinstance(scenario, Scenario) else load_scenario(scenario)
    if controller not in KINDS and controller not in PYTHON_KINDS:
        raise ValueError(
            f"controller must be one of {sorted([*KINDS, *PYTHON_KINDS])}, not {controller!r}"
        )
    t_start = time.perf_counter()
    nominal = sc.nominal_vehicle()
    truth = sc.plant_vehicle(nominal, seed)
    ctrl = controller_for(sc, controller, nominal, precision)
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
    n_thr = nominal.n_thrusters
    log_eta = np.empty((n_steps + 1, 6))
    log_nu = np.empty((n_steps + 1, 6))
    thrust = np.zeros((n_steps, n_thr))
    tau = np.zeros((n_steps, 6))
    tau_ach = np.zeros((n_steps, 6))
    w_hat = np.zeros((n_steps, 6))
    w_true = np.zeros((n_steps, 6))
    sat = np.zeros(n_steps, dtype=np.int64)
    status = np.zeros(n_steps, dtype=np.int64)
    # the sea (issue 8): None / zeros when its tables are absent
    sea = has_sea(sc.current, sc.thruster_dynamics, sc.events)
    td = sc.thruster_dynamics
    if td is not None:
        plant.set_thrusters(td.time_constant, td.rate_limit, td.dead_band)
    c_fine = None if sc.current is None else sc.current.evaluate(t_fine)
    f_plant, f_ctrl = fault_schedule(sc.events, n_steps, dt)
    sens = None
    if sc.sensors is not None:
        cfg = sc.sensors if seed is None else dataclasses.replace(sc.sensors, seed=seed)
        sens = cfg.realise(n_steps, dt, sc.seed)
    eta_meas, nu_meas = np.empty((n_steps, 6)), np.empty((n_steps, 6))
    applied, thrust_applied = np.zeros(n_thr), np.zeros((n_steps, n_thr))
    lost = np.zeros(n_steps, dtype=np.int64)
    lost_axes = np.zeros(n_steps, dtype=np.int64)
    faults: list[dict[str, Any]] = []
    known, lost_now, axes_now = 0, 0, 0
    release: tuple[int, ...] = ()  # NED axes whose reference follows the measurement
    if sea:
        _, w_now = plant.accel_sea(
            eta, nu, applied, d_fine[0], None if c_fine is None else c_fine[0]
        )
    else:
        _, w_now = plant.accel(eta, nu, np.zeros(n_thr), d_fine[0])
    every = max(1, n_steps // 50)
    stride = 2 * n_sub
    for k in range(n_steps):
        log_eta[k], log_nu[k], w_true[k] = eta, nu, w_now
        eta_m, nu_m = (eta, nu) if sens is None else sens.measure(k, eta, nu)
        eta_meas[k], nu_meas[k] = eta_m, nu_m
        if f_ctrl[k] != known:
            known = int(f_ctrl[k])
            lost_now = ctrl.set_faults(np.array([(known >> i) & 1 for i in range(n_thr)]) != 0)
            ld = ctrl.lost()
            axes_now = sum(1 << AXES.index(a) for a in ld.axes)
            release = released_axes(ld.axes) if sc.guidance == "release" else ()
            faults.append({
                "t": float(t[k]),
                "failed": [i for i in range(n_thr) if (known >> i) & 1],
                "lost_dof": lost_now,
                "lost_axes": list(ld.axes),
                "lost_directions": ld.directions.tolist(),
                "released": [_POSE_NAMES[j] for j in release],
            })
        lost[k], lost_axes[k] = lost_now, axes_now
        ref = (eta_r[k], eta_dot_r[k], eta_ddot_r[k])
        if release:
            ref = _released_reference(ref, release, eta_m, nu_m)
        try:
            out = ctrl.step(eta_m, nu_m, *ref)
            thrust[k], tau[k], tau_ach[k], w_hat[k] = (
                out.thrust, out.tau, out.tau_achieved, out.w_hat
            )
            sat[k] = out.sat_mask
        except ControllerError as err:
            status[k] = err.status  # thrust[k] stays zero: the safe output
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
            raise SimulationError(
                f"plant step at t = {t[k]:.3f} s failed with {controller}: {err}"
            ) from err
        if td is not None and td.feedback:
            ctrl.report_applied(thrust_applied[k])
        if progress is not None and (k % every == 0):
            progress(k / n_steps)
    log_eta[n_steps], log_nu[n_steps] = eta, nu
    if progress is not None:
        progress(1.0)
    return SimResult(
        scenario=sc.name,
        controller=controller,
        t=t,
        eta=log_eta,
        nu=log_nu,
        eta_r=eta_r,
        eta_dot_r=eta_dot_r,
        thrust=thrust,
        tau=tau,
        tau_achieved=tau_ach,
        w_hat=w_hat,
        w_true=w_true,
        disturbance=d_fine[::stride][:n_steps],
        sat_mask=sat,
        status=status,
        dt=dt,
        settle_time=sc.settle_time,
        wall_time=time.perf_counter() - t_start,
        meta={
            "vehicle": nominal.name, "plant_substeps": n_sub, "precision": precision,
            "faults": faults,
        },
        eta_meas=eta_meas,
        nu_meas=nu_meas,
        thrust_applied=thrust_applied,
        current=np.zeros((n_steps, 3)) if c_fine is None else c_fine[::stride][:n_steps, :3],
        fault_mask=f_plant,
        fault_known=f_ctrl,
        lost_dof=lost,
        lost_axes=lost_axes,
    )
