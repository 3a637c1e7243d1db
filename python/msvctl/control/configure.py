"""A C controller configured from a scenario: its ``[controller]`` and ``[allocation]``
tables, the vehicle's thrust limits when the scenario uses them.

Below both controller factories that need it: :func:`msvctl.control.factory.controller_for`
(every kind) and the NMPC peers' (:func:`msvctl.control.nmpc.make_nmpc`, whose observer is
a DOB-MPC controller).
"""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING

import numpy as np

from msvctl.control.controller import Controller

if TYPE_CHECKING:
    from msvctl._core import Precision
    from msvctl.model.vehicle import Vehicle
    from msvctl.scenario.scenario import Scenario

__all__ = ["c_controller_for"]


def c_controller_for(
    sc: Scenario, kind: str, vehicle: Vehicle | None = None, precision: Precision = "double"
) -> Controller:
    """The C controller of ``kind`` (:data:`msvctl.KINDS`) configured from the scenario's
    [controller] and [allocation] tables, on ``vehicle`` (default: the scenario's nominal
    vehicle; ``[allocation] attitude_length``, when given, replaces the vehicle's)."""
    cs, al = sc.controller, sc.allocation
    veh = vehicle if vehicle is not None else sc.nominal_vehicle()
    if al.attitude_length is not None:
        veh = dataclasses.replace(veh, attitude_length=al.attitude_length)
    return Controller(
        veh,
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
        safe_mode=cs.safe_mode,
        safe_hold_time=cs.safe_hold_time,
        health_position_error=cs.health_position_error,
        health_attitude_error=cs.health_attitude_error,
        health_saturation_time=cs.health_saturation_time,
        thrust_limits=sc.thrust_limits,
        alloc_weights=al.thrust_weights,
        wrench_weights=al.wrench_weights,
        priorities=al.priorities,
        thrust_rate_limits=al.rate_limit,
        thrust_time_constants=al.time_constant,
        thrust_lag_gain=al.lag_gain,
        alloc_method=al.method,
        alloc_step_iterations=al.step_iterations,
        precision=precision,
    )
