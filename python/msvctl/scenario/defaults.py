"""The C library's defaults of the controller and navigator settings a scenario file may
leave out.

Read from ``msv_ctrl_config_default`` and ``msv_nav_config_default`` (their one home is the
C library); below both the scenario files that fall back on them
(:mod:`msvctl.scenario.scenario`, :mod:`msvctl.scenario.navigation`) and the controller and
navigator (:mod:`msvctl.control.controller`, :mod:`msvctl.control.navigator`, which
re-export :func:`controller_defaults` and :func:`navigator_defaults`).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from msvctl._core import Backend, Precision, backend, check, put

__all__ = ["NAV_SETTINGS", "controller_defaults", "nav_config_struct", "navigator_defaults"]


def controller_defaults(precision: Precision = "double") -> dict[str, Any]:
    """The C library's defaults (``msv_ctrl_config_default``) of the settings that scenario
    files may leave out: pitch_limit (rad), observer_order, pose_filter_gain and
    velocity_filter_bandwidth (6 values each, 0 = off), boundary_layer,
    step_iterations (``alloc_step_iter``, ``MSV_CTRL_STEP_ITER_DEFAULT``: the step budget,
    with or without axis priorities), and thrust_lag_gain
    (``MSV_CTRL_LAG_GAIN_DEFAULT``, the largest gain of the thruster lag compensation),
    safe_mode ("zero"), safe_hold_time (s) and the health thresholds (0: off)."""
    be = backend(precision)
    cfg = be.ffi.new("msv_ctrl_config *")
    check(be, be.ctrl_config_default(cfg), "msv_ctrl_config_default")
    return {
        "pitch_limit": float(cfg.pitch_limit),
        "observer_order": int(cfg.observer_order),
        "pose_filter_gain": tuple(float(x) for x in cfg.pose_filter_gain),
        "velocity_filter_bandwidth": tuple(float(x) for x in cfg.velocity_filter_bandwidth),
        "boundary_layer": float(cfg.boundary_layer),
        "step_iterations": int(cfg.alloc_step_iter),
        "thrust_lag_gain": float(cfg.thrust_lag_gain),
        "safe_mode": ("zero", "hold", "ramp")[int(cfg.safe_mode)],
        "safe_hold_time": float(cfg.safe_hold_time),
        "health_position_error": float(cfg.health_position_error),
        "health_attitude_error": float(cfg.health_attitude_error),
        "health_saturation_time": float(cfg.health_saturation_time),
    }


#: Settings of ``msv_nav_config`` (all but ``dt``, which is the controller's sample time):
#: name -> number of values.
NAV_SETTINGS: dict[str, int] = {
    "accel_psd": 1,
    "bias_walk_psd": 1,
    "fix_std": 3,
    "fix_range_std": 1,
    "dvl_std": 1,
    "dvl_speed_std": 1,
    "depth_std": 1,
    "depth_bias_std": 1,
    "init_pos_std": 1,
    "init_vel_std": 1,
    "gate": 1,
    "gate_reset": 1,
    "fix_timeout": 1,
    "dvl_timeout": 1,
    "depth_timeout": 1,
    "ahrs_timeout": 1,
    "degraded_std": 1,
    "invalid_std": 1,
    "degraded_vel_std": 1,
}


def nav_config_struct(be: Backend, dt: float | None, settings: Mapping[str, Any]) -> Any:
    """``msv_nav_config`` with the C defaults, ``dt`` and ``settings`` over them."""
    cfg = be.ffi.new("msv_nav_config *")
    check(be, be.lib.msv_nav_config_default(cfg), "nav_config_default")
    if dt is not None:
        cfg.dt = float(dt)
    for name, value in settings.items():
        if name not in NAV_SETTINGS:
            raise ValueError(
                f"unknown navigator setting {name!r} (known: {', '.join(NAV_SETTINGS)})"
            )
        if value is None:
            continue
        if NAV_SETTINGS[name] == 3:
            a = np.broadcast_to(np.asarray(value, dtype=np.float64), (3,))
            put(be, getattr(cfg, name), a)
        elif name == "gate_reset":
            if isinstance(value, bool) or int(value) != value or value < 0:
                raise ValueError(f"gate_reset must be a whole number >= 1, got {value!r}")
            cfg.gate_reset = int(value)
        else:
            setattr(cfg, name, float(value))
    return cfg


def navigator_defaults(precision: Precision = "double") -> dict[str, Any]:
    """The C library's navigator defaults (``msv_nav_config_default``), by setting name,
    with ``dt``."""
    be = backend(precision)
    cfg = nav_config_struct(be, None, {})
    out: dict[str, Any] = {"dt": float(cfg.dt)}
    for name, n in NAV_SETTINGS.items():
        v = getattr(cfg, name)
        out[name] = [float(v[i]) for i in range(3)] if n == 3 else (
            int(v) if name == "gate_reset" else float(v))  # fmt: skip
    return out
