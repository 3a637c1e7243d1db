"""The controller object (DOB-MPC, I-MPC, DOB-SMC) and the explicit-MPC gains, over the C core.

Parameters left as ``None`` take the C library's defaults (``msv_ctrl_config_default``: the
letter's settings), so the values have one home; scenario files set them explicitly.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from msvctl._core import (
    Backend,
    FloatArray,
    Precision,
    backend,
    check,
    get,
    put,
    vector,
)
from msvctl.control.allocation import (
    METHODS,
    LostDirections,
    PrioritySpec,
    WrenchWeightSpec,
    fault_mask,
    priority_levels,
    set_wrench_weights,
    wrench_weight_matrix,
)
from msvctl.control.navigator import Navigator, NavOutput
from msvctl.errors import ControllerError
from msvctl.model.dynamics import mass_matrix
from msvctl.model.vehicle import Vehicle, load_vehicle, vehicle_range_field, vehicle_struct
from msvctl.scenario.defaults import controller_defaults

__all__ = [
    "KINDS",
    "LIMITED_WRENCH_WEIGHTS",
    "SAFE_MODES",
    "Controller",
    "StepOutput",
    "controller_defaults",
    "mpc_gains",
]

#: Controller kinds by their names in files and on the command line.
KINDS: dict[str, str] = {
    "dob-mpc": "MSV_CTRL_DOB_MPC",
    "i-mpc": "MSV_CTRL_I_MPC",
    "dob-smc": "MSV_CTRL_DOB_SMC",
}

#: Controller(safe_mode=...) -> the C enumerator (ctrl.h, msv_safe_mode)
SAFE_MODES: dict[str, str] = {
    "zero": "MSV_SAFE_ZERO",
    "hold": "MSV_SAFE_HOLD",
    "ramp": "MSV_SAFE_RAMP",
}
#: msv_ctrl_output.safe (MSV_SAFE_OUT_*) -> StepOutput.safe
_SAFE_OUT: dict[int, str] = {0: "", 1: "zero", 2: "hold", 3: "ramp"}


#: The wrench weighting of a controller with thrust limits and no ``wrench_weights`` given:
#: the wrench error weighed by the acceleration error it causes, S = M^-1 of the nominal
#: vehicle (docs/allocation.md, "The wrench weighting"). Without limits the allocation is
#: exact and S does not enter it: the C default (S = I, the letter's) stays, bit for bit.
LIMITED_WRENCH_WEIGHTS = "acceleration"


def mpc_gains(Tp: float, rc: int = 0, precision: Precision = "double") -> tuple[float, float]:
    """Gains (k0, k1) of the explicit MPC law for horizon ``Tp`` (s) and control order ``rc``.

    With relative degree 2 and r_c = 0: k0 = 10 / (3 Tp^2), k1 = 5 / (2 Tp). Only r_c = 0
    is implemented (the letter's choice); other orders raise ControllerError (MSV_E_PARAM).
    """
    if rc < 0:
        raise ValueError(f"rc must be >= 0, got {rc}")
    be = backend(precision)
    k0 = be.ffi.new("msv_real *")
    k1 = be.ffi.new("msv_real *")
    check(be, be.lib.msv_mpc_gains(float(Tp), int(rc), k0, k1), f"mpc_gains(Tp={Tp}, rc={rc})")
    return float(k0[0]), float(k1[0])


#: The ``msv_ctrl_config`` fields a :class:`Controller` sets, each with the argument that
#: sets it: the names a refused init gives (:attr:`ControllerError.field`).
_SETTINGS: tuple[tuple[str, str], ...] = (
    ("dt", "dt"),
    ("Tp", "Tp"),
    ("rc", "rc"),
    ("observer_bandwidth", "observer_bandwidth"),
    ("k_i", "k_i"),
    ("integral_limit", "integral_limit"),
    ("c_s", "c_s"),
    ("k_s", "k_s"),
    ("boundary_layer", "boundary_layer"),
    ("pitch_limit", "pitch_limit"),
    ("observer_order", "observer_order"),
    ("pose_filter_gain", "pose_filter_gain"),
    ("velocity_filter_bandwidth", "velocity_filter_bandwidth"),
    ("thrust_time_constant", "thrust_time_constants"),
    ("thrust_lag_gain", "thrust_lag_gain"),
    ("alloc_weight", "alloc_weights"),
    ("thrust_rate_limit", "thrust_rate_limits"),
    ("wrench_weight", "wrench_weights"),
    ("wrench_matrix", "wrench_weights"),
    ("axis_priority", "priorities"),
    ("alloc_method", "alloc_method"),
    ("alloc_step_iter", "alloc_step_iterations"),
    ("safe_hold_time", "safe_hold_time"),  # (before safe_mode: the value, not the mode)
    ("safe_mode", "safe_mode"),
    ("health_position_error", "health_position_error"),
    ("health_attitude_error", "health_attitude_error"),
    ("health_saturation_time", "health_saturation_time"),
)


def refused_settings(be: Backend, cfg: Any, status: int) -> list[str]:
    """The settings of the ``msv_ctrl_config *`` ``cfg`` that ``msv_ctrl_init`` refused with
    ``status``: ``["vehicle.<field>"]`` when ``msv_vehicle_check`` refuses the vehicle, else
    every setting (by its :class:`Controller` argument) whose C default
    (``msv_ctrl_config_default``), put in alone, changes the status init returns. The limits
    stay the C library's: nothing is compared here but statuses.
    """
    lib, ffi = be.lib, be.ffi
    vehicle = ffi.addressof(cfg[0], "vehicle")
    if lib.msv_vehicle_check(vehicle) != 0:
        return [vehicle_range_field(be, vehicle) or "vehicle"]
    default = ffi.new("msv_ctrl_config *")
    check(be, be.ctrl_config_default(default), "msv_ctrl_config_default")
    scratch = ffi.new("msv_ctrl *")
    names: list[str] = []
    for field, name in _SETTINGS:
        trial = ffi.new("msv_ctrl_config *", cfg[0])
        dst = ffi.addressof(trial[0], field)
        ffi.memmove(dst, ffi.addressof(default[0], field), ffi.sizeof(ffi.typeof(dst).item))
        if lib.msv_ctrl_init(scratch, trial) != status and name not in names:
            names.append(name)
    return names


def _refuse(be: Backend, cfg: Any, status: int, context: str) -> None:
    """Raise the :class:`ControllerError` of a refused init, naming the setting at fault
    (:func:`refused_settings`) with its value in the message."""
    names = refused_settings(be, cfg, status)
    try:
        check(be, status, context)
    except ControllerError as err:
        shown = []
        for name in names:
            field = next((f for f, n in _SETTINGS if n == name), "")
            value = getattr(cfg, field) if field else None
            scalar = isinstance(value, float)  # a real setting: its value too
            shown.append(f"{name} = {value:g}" if scalar else name)
        text = f"{err.message} (refused: {', '.join(shown)})" if shown else err.message
        field = names[0] if names else ""
        raise ControllerError(err.status, err.status_name, text, field) from None


def _six(value: float | npt.ArrayLike, name: str) -> FloatArray:
    """A scalar or 6 values as a (6,) float array (ValueError naming ``name`` otherwise)."""
    a = np.asarray(value, dtype=np.float64)
    if a.shape not in ((), (6,)):
        raise ValueError(f"{name} must be one number or 6 values, got shape {a.shape}")
    return np.broadcast_to(a, (6,)).copy()


@dataclass(frozen=True)
class StepOutput:
    """Result of one controller step (arrays float64)."""

    thrust: FloatArray  #: (n,) thrust per thruster, N
    tau: FloatArray  #: (6,) commanded wrench
    tau_achieved: FloatArray  #: (6,) B T
    w_hat: FloatArray  #: (6,) lumped-disturbance estimate used in this step
    sat_mask: int  #: bit i set: thruster i at a limit
    axis_limited: int  #: bit j set: achieved wrench differs from the command on axis j
    status: int  #: msv_status (0 = ok)
    eta_used: FloatArray  #: (6,) pose the law used (the measurement, or its pre-filtered value)
    nu_used: FloatArray  #: (6,) velocity the law used (the measurement, or its pre-filtered value)
    alloc_iterations: int = 0  #: active-set iterations of the allocation (0: none needed)
    alloc_capped: bool = False  #: an iteration budget ended the allocation early (feasible)
    #: health flags of a computed step: "tracking" (error beyond health_position_error or
    #: health_attitude_error), "saturated" (a thruster at a limit for longer than
    #: health_saturation_time); empty when none is raised or the thresholds are off
    health: frozenset[str] = frozenset()
    #: "" for the step's own thrust; else the safe output in ``thrust``: "zero", "hold" or
    #: "ramp" (ctrl.h, safe_mode)
    safe: str = ""


class Controller:
    """One controller instance (caller-owned C struct ``msv_ctrl``).

    Args:
        vehicle: nominal model (a :class:`Vehicle` or a name/path for :func:`load_vehicle`).
        kind: "dob-mpc" (the letter), "i-mpc" or "dob-smc".
        dt: sample time, s. Tp: prediction horizon, s. rc: control order (0).
        observer_bandwidth: Lambda, 1/s, scalar or 6 values (L = Lambda M, docs/design.md
            section 1).
        k_i, integral_limit: I-MPC integral gain and clamp. c_s, k_s, boundary_layer: DOB-SMC
            surface slope, switching gain, and boundary layer (0 = sign()).
        thrust_limits: clip each thruster to the vehicle's thrust_min/thrust_max.
        alloc_weights: per-thruster allocation weights W (> 0), default all 1.
        wrench_weights: allocation wrench weighting S
            (:func:`msvctl.control.allocation.wrench_weight_matrix`): "acceleration"
            (M^-1 of the nominal vehicle), "identity" (the letter's S = I), one number or 6
            per axis (> 0), or a symmetric positive-definite 6 x 6 (not with priorities).
            None: :data:`LIMITED_WRENCH_WEIGHTS` with thrust limits (with priorities its
            diagonal), the C default S = I without.
        priorities: allocation axis priorities (:func:`msvctl.control.allocation.priority_levels`:
            groups of axis names, highest first, e.g. ``[["heave", "roll", "pitch"]]``).
        thrust_rate_limits: N/s per thruster (>= 0, 0 = none): |T_k - T_(k-1)| <= rate dt.
        thrust_time_constants: the thrusters' first-order lag, s per thruster (>= 0, 0 =
            none, the default): the observer uses the thrust the lag model predicts and the
            command compensates the lag (ctrl.h, docs/thrusters.md).
        thrust_lag_gain: the largest gain of that compensation (>= 1; None: the C default,
            ``MSV_CTRL_LAG_GAIN_DEFAULT``; 1: the lag predicted, not compensated).
        alloc_method: "optimal" (default), "clip" (the pseudo-inverse clipped to the box) or
            "scale" (direction-preserving: the pseudo-inverse of the largest s tau, s <= 1,
            whose thrust fits the box).
        alloc_step_iterations: active-set iterations per step over all allocation levels
            (0 .. 255; 0: no bound but the per-level one; with priorities too). None: the C
            default, ``MSV_CTRL_STEP_ITER_DEFAULT`` (3: the bounded worst-case step of
            docs/firmware.md), priorities or not. A capped allocation
            (:attr:`StepOutput.alloc_capped`) is feasible, no worse than clipping, and goes
            on from its warm start at the next sample (with priorities from the level it
            stopped in). Without priorities a budgeted step leaves out the non-negative
            least squares of a degenerate vertex (its wrench is the optimum's; the thrust
            norm may stay above the least while the vertex lasts); with them that test is
            the later levels' only multiplier test and counts as one of the iterations.
        pitch_limit: rad (0 < . <= pi/2); a step whose measured (or pre-filtered) pitch is
            beyond it raises ControllerError MSV_E_PITCH with zero thrust. C default 80 deg.
        observer_order: NDOB residual filter order, 1 (the letter's) or 2 (two cascaded
            exact first-order sections at Lambda: second-order roll-off of sensor noise).
        pose_filter_gain: complementary pose filter crossover K_c, 1/s, scalar or 6 values
            (>= 0, 0 = off on that axis, the default).
        velocity_filter_bandwidth: first-order low-pass of nu, 1/s, scalar or 6 values
            (>= 0, 0 = off, the default). See ctrl.h for both pre-filters.
        safe_mode: the thrust of a sample the controller does not compute (a failed step,
            :meth:`skip`): "zero" (the C default), "hold" (the last thrust for
            ``safe_hold_time`` s, then "ramp") or "ramp" (towards 0 by at most
            ``thrust_rate_limits`` dt per sample; a thruster without a rate limit goes to 0).
        safe_hold_time: s, "hold" only (0 < . <= 60; C default 1 s).
        health_position_error: m, :attr:`StepOutput.health` "tracking" beyond it (0 = off,
            the C default). health_attitude_error: rad, the same for the largest angle error.
        health_saturation_time: s, "saturated" when a thruster stays at a limit longer than
            this (0 = off, the C default).
        precision: "double" or "float" (the single-precision build of the same C code).

    Every number is checked by the C init against the ranges of ``ctrl.h`` and ``model.h``
    (docs/c_api.md, "Ranges checked at init": e.g. dt within 1e-4 .. 1 s, 1.25 dt < Tp,
    observer_bandwidth dt within 1e-5 .. 20).

    Raises:
        ControllerError: the C init rejected the configuration (its status and message);
            ``field`` names the setting refused (the argument, or ``vehicle.<field>``;
            :func:`refused_settings`).
    """

    def __init__(
        self,
        vehicle: Vehicle | str,
        kind: str = "dob-mpc",
        *,
        dt: float | None = None,
        Tp: float | None = None,
        rc: int | None = None,
        observer_bandwidth: float | npt.ArrayLike | None = None,
        k_i: float | None = None,
        integral_limit: float | None = None,
        c_s: float | None = None,
        k_s: float | None = None,
        boundary_layer: float | None = None,
        thrust_limits: bool = False,
        alloc_weights: npt.ArrayLike | None = None,
        wrench_weights: WrenchWeightSpec = None,
        priorities: PrioritySpec = None,
        thrust_rate_limits: npt.ArrayLike | None = None,
        thrust_time_constants: npt.ArrayLike | None = None,
        thrust_lag_gain: float | None = None,
        alloc_method: str | None = None,
        alloc_step_iterations: int | None = None,
        pitch_limit: float | None = None,
        observer_order: int | None = None,
        pose_filter_gain: float | npt.ArrayLike | None = None,
        velocity_filter_bandwidth: float | npt.ArrayLike | None = None,
        safe_mode: str | None = None,
        safe_hold_time: float | None = None,
        health_position_error: float | None = None,
        health_attitude_error: float | None = None,
        health_saturation_time: float | None = None,
        precision: Precision = "double",
    ) -> None:
        if kind not in KINDS:
            raise ValueError(f"kind must be one of {sorted(KINDS)}, not {kind!r}")
        self.vehicle = vehicle if isinstance(vehicle, Vehicle) else load_vehicle(vehicle)
        self.kind = kind
        self.precision: Precision = precision
        be = self._be = backend(precision)
        cfg = be.ffi.new("msv_ctrl_config *")
        check(be, be.ctrl_config_default(cfg), "msv_ctrl_config_default")
        cfg.kind = getattr(be.lib, KINDS[kind])
        cfg.vehicle = vehicle_struct(be, self.vehicle, thrust_limits)[0]
        for name, value in (
            ("dt", dt),
            ("Tp", Tp),
            ("k_i", k_i),
            ("integral_limit", integral_limit),
            ("c_s", c_s),
            ("k_s", k_s),
            ("boundary_layer", boundary_layer),
            ("pitch_limit", pitch_limit),
            ("safe_hold_time", safe_hold_time),
            ("health_position_error", health_position_error),
            ("health_attitude_error", health_attitude_error),
            ("health_saturation_time", health_saturation_time),
        ):
            if value is not None:
                setattr(cfg, name, float(value))
        if safe_mode is not None:
            if safe_mode not in SAFE_MODES:
                raise ValueError(f"safe_mode must be one of {list(SAFE_MODES)}, not {safe_mode!r}")
            cfg.safe_mode = getattr(be.lib, SAFE_MODES[safe_mode])
        if rc is not None:
            if rc < 0:
                raise ValueError(f"rc must be >= 0, got {rc}")
            cfg.rc = int(rc)
        if observer_order is not None:
            if observer_order not in (1, 2):
                raise ValueError(f"observer_order must be 1 or 2, got {observer_order}")
            cfg.observer_order = int(observer_order)
        for name, arr in (
            ("observer_bandwidth", observer_bandwidth),
            ("pose_filter_gain", pose_filter_gain),
            ("velocity_filter_bandwidth", velocity_filter_bandwidth),
        ):
            if arr is not None:
                put(be, getattr(cfg, name), _six(arr, name))
        n = self.vehicle.n_thrusters
        if alloc_weights is not None:
            put(be, cfg.alloc_weight, vector(alloc_weights, n, "alloc_weights"))
        if thrust_rate_limits is not None:
            put(be, cfg.thrust_rate_limit, vector(thrust_rate_limits, n, "thrust_rate_limits"))
        if thrust_time_constants is not None:
            tcs = vector(thrust_time_constants, n, "thrust_time_constants")
            if not np.all(tcs >= 0.0):
                raise ValueError(f"thrust_time_constants must be >= 0 s, got {tcs.tolist()}")
            put(be, cfg.thrust_time_constant, tcs)
        if thrust_lag_gain is not None:
            if not float(thrust_lag_gain) >= 1.0:
                raise ValueError(f"thrust_lag_gain must be >= 1, got {thrust_lag_gain}")
            cfg.thrust_lag_gain = float(thrust_lag_gain)
        levels = priority_levels(priorities)
        default_s = wrench_weights is None and thrust_limits
        if default_s:
            wrench_weights = LIMITED_WRENCH_WEIGHTS
        if wrench_weights is not None:
            S = wrench_weight_matrix(
                wrench_weights,
                mass_matrix(self.vehicle) if isinstance(wrench_weights, str) else None,
                attitude_length=self.vehicle.attitude_length,
                check_diagonal=False,
            )
            if len(set(levels)) > 1 and np.count_nonzero(S - np.diag(np.diag(S))):
                if default_s:
                    S = np.diag(np.diag(S))  # the default with priorities: its diagonal
                else:
                    raise ValueError(
                        "wrench_weights: a full (non-diagonal) S mixes the axes and cannot be "
                        "combined with axis priorities (they are per axis)"
                    )
            full = set_wrench_weights(be, cfg.wrench_weight, S)
            if full is not None:
                put(be, cfg.wrench_matrix, full)
        for j, level in enumerate(levels):
            cfg.axis_priority[j] = level
        if alloc_method is not None:
            if alloc_method not in METHODS:
                raise ValueError(f"alloc_method must be one of {sorted(METHODS)}, "
                                 f"not {alloc_method!r}")
            cfg.alloc_method = getattr(be.lib, METHODS[alloc_method])
        if alloc_step_iterations is not None:
            n_it = alloc_step_iterations
            if isinstance(n_it, bool) or int(n_it) != n_it or not 0 <= int(n_it) <= 255:
                raise ValueError(f"alloc_step_iterations must be an integer 0..255, got {n_it!r}")
            cfg.alloc_step_iter = int(alloc_step_iterations)
        self._cfg = cfg
        self._c = be.ffi.new("msv_ctrl *")
        status = be.lib.msv_ctrl_init(self._c, cfg)
        if status != 0:
            _refuse(be, cfg, status, f"Controller({kind!r}) init")
        self._in = be.ffi.new("msv_ctrl_input *")
        self._out = be.ffi.new("msv_ctrl_output *")
        self.n_thrusters = n
        self.dt = float(cfg.dt)
        self.gains = (float(self._c.k0), float(self._c.k1))

    @property
    def backend(self) -> Backend:
        """The compiled module in use (for tests and tools)."""
        return self._be

    @property
    def cdata(self) -> Any:
        """The underlying ``msv_ctrl *`` (for tests that compare states)."""
        return self._c

    def step(
        self,
        eta: npt.ArrayLike,
        nu: npt.ArrayLike,
        eta_r: npt.ArrayLike,
        eta_dot_r: npt.ArrayLike,
        eta_ddot_r: npt.ArrayLike,
    ) -> StepOutput:
        """One control step from the measured state and the reference with its derivatives.

        Raises:
            ControllerError: on any error status (e.g. MSV_E_NONFINITE for NaN/Inf inputs,
                MSV_E_PITCH beyond ``pitch_limit``). The C step then output zero thrust and
                left the controller's state untouched except the re-prime flag: the next good
                sample re-primes the observer (W_hat held, the difference starts again) and
                the pre-filters. ``err.output`` holds that safe output.
        """
        be, inp = self._be, self._in
        put(be, inp.eta, vector(eta, 6, "eta"))
        put(be, inp.nu, vector(nu, 6, "nu"))
        put(be, inp.eta_r, vector(eta_r, 6, "eta_r"))
        put(be, inp.eta_dot_r, vector(eta_dot_r, 6, "eta_dot_r"))
        put(be, inp.eta_ddot_r, vector(eta_ddot_r, 6, "eta_ddot_r"))
        status = be.lib.msv_ctrl_step(self._c, inp, self._out)
        out = self._output(status)
        if status != 0:
            try:
                check(be, status, f"{self.kind} step")
            except ControllerError as err:
                err.output = out  # type: ignore[attr-defined]
                raise
        return out

    def step_nav(
        self,
        nav: Navigator,
        meas: Mapping[str, Any],
        eta_r: npt.ArrayLike,
        eta_dot_r: npt.ArrayLike,
        eta_ddot_r: npt.ArrayLike,
        rejoin_limit: float = 0.0,
    ) -> tuple[StepOutput, NavOutput]:
        """One sample with the onboard navigator (C ``msv_navctl_step``, navctl.h): the
        navigator fuses ``meas`` (:meth:`Navigator.step`), then the controller steps on its
        estimate. In the navigator's ``degraded`` mode the horizontal reference is released
        (x, y follow the estimate: depth and attitude are held); in ``invalid`` mode the
        step gives the safe output with MSV_E_NAV. ``rejoin_limit`` (m, 0 = off): in the
        other modes the horizontal reference is moved to at most this far from the
        estimate, towards the plan (``msv_nav_ctrl_input``).

        Raises:
            ControllerError: any error status (MSV_E_NAV included): ``err.output`` holds
                the safe output and ``err.nav_output`` the navigator's output.
            ValueError: the navigator is of another precision.
        """
        be, inp = self._be, self._in
        if nav.backend is not be:
            raise ValueError(
                f"the navigator is {nav.precision}, the controller {self.precision}: "
                "they must share the C build"
            )
        put(be, inp.eta_r, vector(eta_r, 6, "eta_r"))
        put(be, inp.eta_dot_r, vector(eta_dot_r, 6, "eta_dot_r"))
        put(be, inp.eta_ddot_r, vector(eta_ddot_r, 6, "eta_ddot_r"))
        status = be.lib.msv_navctl_step(self._c, nav.cdata, nav._load(meas), float(rejoin_limit),
                                        inp, self._out, nav._o)  # fmt: skip
        out, nout = self._output(status), nav._output()
        if status != 0:
            try:
                check(be, status, f"{self.kind} step on the navigator ({nout.mode_name})")
            except ControllerError as err:
                err.output = out  # type: ignore[attr-defined]
                err.nav_output = nout  # type: ignore[attr-defined]
                raise
        return out, nout

    def _output(self, status: int) -> StepOutput:
        be, o, n = self._be, self._out, self.n_thrusters
        return StepOutput(
            thrust=get(be, o.thrust, (n,)),
            tau=get(be, o.tau_cmd, (6,)),
            tau_achieved=get(be, o.tau_achieved, (6,)),
            w_hat=get(be, o.w_hat, (6,)),
            sat_mask=int(o.sat_mask),
            axis_limited=int(o.axis_limited),
            status=int(status),
            eta_used=get(be, o.eta_used, (6,)),
            nu_used=get(be, o.nu_used, (6,)),
            alloc_iterations=int(o.alloc_iterations),
            alloc_capped=bool(o.alloc_capped),
            health=frozenset(
                name for name, bit in (("tracking", 1), ("saturated", 2)) if int(o.health) & bit
            ),
            safe=_SAFE_OUT[int(o.safe)],
        )

    def skip(self) -> FloatArray:
        """No sample this period (e.g. the sensors dropped out and no step is run): the
        observer and the pre-filters re-prime from the next good sample, as after a failed
        step. Returns the safe output to apply meanwhile (``safe_mode``: zero thrust by
        default; C ``msv_ctrl_safe_output``), which counts as applied."""
        be = self._be
        thrust = be.ffi.new("msv_real[]", self.n_thrusters)
        check(be, be.lib.msv_ctrl_safe_output(self._c, thrust, be.ffi.NULL), "skip")
        return get(be, thrust, (self.n_thrusters,))

    def reset(self) -> None:
        """Clear observer, integral, pre-filters and counters (configuration kept)."""
        check(self._be, self._be.lib.msv_ctrl_reset(self._c), "reset")

    def set_faults(self, failed: npt.ArrayLike) -> int:
        """Mark thrusters as failed (indices or a boolean mask); returns the DOF lost.

        :meth:`lost` then says which wrench directions are lost.

        Raises:
            ControllerError: ``MSV_E_NO_THRUST`` when every thruster is failed. The mask is
                applied all the same (ctrl.h: those thrusters are gone; :meth:`lost` gives
                all 6 DOF), and every :meth:`step` raises ``MSV_E_NO_THRUST`` with the safe
                output (zero thrust) until a mask with a healthy thruster is set.
        """
        mask = fault_mask(failed, self.n_thrusters)
        lost = self._be.ffi.new("unsigned *")
        check(self._be, self._be.lib.msv_ctrl_set_faults(self._c, mask, lost), "set_faults")
        return int(lost[0])

    def lost(self) -> LostDirections:
        """The wrench directions that the current fault set makes unreachable."""
        return LostDirections.of(self._be, self._be.ffi.addressof(self._c, "alloc"))

    def report_applied(self, thrust: npt.ArrayLike) -> None:
        """Tell the observer the thrust really applied over the last step."""
        be = self._be
        t = be.ffi.new(f"msv_real[{self.n_thrusters}]")
        put(be, t, vector(thrust, self.n_thrusters, "thrust"))
        check(be, be.lib.msv_ctrl_report_applied(self._c, t), "report_applied")

    def state_bytes(self) -> bytes:
        """A copy of the controller's whole C state (for determinism/untouched-state checks)."""
        return bytes(self._be.ffi.buffer(self._c))
