"""The C library's defaults of the controller settings a scenario file may leave out.

Read from ``msv_ctrl_config_default`` (their one home is the C library); below both the
scenario files that fall back on them (:mod:`msvctl.scenario.scenario`) and the controller
(:mod:`msvctl.control.controller`, which re-exports :func:`controller_defaults`).
"""

from __future__ import annotations

from typing import Any

from msvctl._core import Precision, backend, check

__all__ = ["controller_defaults"]


def controller_defaults(precision: Precision = "double") -> dict[str, Any]:
    """The C library's defaults (``msv_ctrl_config_default``) of the settings that scenario
    files may leave out: pitch_limit (rad), observer_order, pose_filter_gain and
    velocity_filter_bandwidth (6 values each, 0 = off), boundary_layer,
    step_iterations (``alloc_step_iter``, ``MSV_CTRL_STEP_ITER_DEFAULT``: the step budget
    of a configuration without axis priorities; with them it is 0), and thrust_lag_gain
    (``MSV_CTRL_LAG_GAIN_DEFAULT``, the largest gain of the thruster lag compensation)."""
    be = backend(precision)
    cfg = be.ffi.new("msv_ctrl_config *")
    check(be, be.lib.msv_ctrl_config_default(cfg), "msv_ctrl_config_default")
    return {
        "pitch_limit": float(cfg.pitch_limit),
        "observer_order": int(cfg.observer_order),
        "pose_filter_gain": tuple(float(x) for x in cfg.pose_filter_gain),
        "velocity_filter_bandwidth": tuple(float(x) for x in cfg.velocity_filter_bandwidth),
        "boundary_layer": float(cfg.boundary_layer),
        "step_iterations": int(cfg.alloc_step_iter),
        "thrust_lag_gain": float(cfg.thrust_lag_gain),
    }
