"""No configuration that passes init fails a zero-input step (issue 22; ctrl.h and model.h,
"the ranges msv_ctrl_init accepts"; docs/c_api.md, "Ranges checked at init").

Configurations are drawn log-uniformly across the accepted ranges and, in two of every three
examples, beyond them (by 1 or 4 decades on each side): the sample time, the horizon, the
observer's and pre-filters' bandwidths (as multiples of 1 / dt), the thrusters' lags, every
kind's law gains, and a vehicle of any mass and size (JIAOLONG's shape scaled: inertias as
the mass times the size squared, lever arms with the size, weight and buoyancy with the
mass) with or without thrust limits, in double and float. The C library is called directly
(cffi), so the only checks are the C's:

- refused: a non-OK status (a known code), and the controller object byte for byte as it was
  (init writes nothing when it fails, ctrl.h);
- accepted: three zero-input steps (eta = eta_r = 0, nu = 0, the reference still; the first
  primes the observer, the next two run it) return MSV_OK with finite thrust, wrench and
  estimate.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from hypothesis import event, given, settings
from hypothesis import strategies as st
from prop_harness import VEHICLE, n_examples

import msvctl
from msvctl._core import backend
from msvctl.model.vehicle import vehicle_struct

L_JIAOLONG = 4.1  # m, half its length: the size the drawn one is scaled from


def _log(lo: float, hi: float, spread: float) -> st.SearchStrategy[float]:
    """10^u, u uniform over [log10 lo - spread, log10 hi + spread]."""
    a, b = math.log10(lo) - spread, math.log10(hi) + spread
    return st.floats(a, b).map(lambda u: float(10.0**u))


def _maybe(strategy: st.SearchStrategy[float]) -> st.SearchStrategy[float]:
    """0 (off) or a draw of ``strategy``."""
    return st.one_of(st.just(0.0), strategy)


@st.composite
def configurations(draw: Any) -> dict[str, Any]:
    """A controller configuration and a vehicle, every number drawn (see the module doc)."""
    s = draw(st.sampled_from([0.0, 1.0, 4.0]))  # decades beyond each end of the ranges
    dt = draw(_log(1e-4, 1.0, s))
    mass = draw(_log(0.1, 1e8, s))
    return {
        "precision": draw(st.sampled_from(["double", "float"])),
        "kind": draw(st.sampled_from(sorted(msvctl.KINDS))),
        "spread": s,
        "dt": dt,
        "Tp": draw(_log(1e-4, 1e3, s)),
        "bandwidth": [draw(_log(1e-5, 20.0, s)) / dt for _ in range(6)],
        "pose_gain": draw(_maybe(_log(1e-5, 20.0, s))) / dt,
        "vel_bw": draw(_maybe(_log(1e-5, 20.0, s))) / dt,
        "tc": draw(_maybe(_log(1e-3, 100.0, s))),
        "lag_gain": draw(st.floats(1.0, 10.0)),
        "k_i": draw(_maybe(_log(1e-2, 1e6, s))),
        "integral_limit": draw(_log(1e-3, 1e6, s)),
        "c_s": draw(_log(1e-4, 2.0, s)) / dt,
        "k_s": draw(_maybe(_log(1e-3, 10.0, s))),
        "boundary_layer": draw(_maybe(_log(1e-4, 10.0, s))),
        "mass": mass,
        "size": draw(_log(0.01, 200.0, s)) / L_JIAOLONG,  # the length scale factor
        "g": draw(_log(1.0, 100.0, s)),  # weight per kg, N/kg
        "limits": draw(st.booleans()),
    }


def _fill(be: Any, c: dict[str, Any]) -> Any:
    """The msv_ctrl_config of the drawn configuration."""
    lib, ffi = be.lib, be.ffi
    cfg = ffi.new("msv_ctrl_config *")
    assert be.ctrl_config_default(cfg) == 0
    cfg.kind = getattr(lib, msvctl.KINDS[c["kind"]])
    v = vehicle_struct(be, VEHICLE, c["limits"])
    m, k = c["mass"], c["size"]
    sm, si = m / VEHICLE.mass, m / VEHICLE.mass * k * k  # mass and inertia scales
    v.mass = m
    v.weight = c["g"] * m
    v.buoyancy = c["g"] * m * VEHICLE.buoyancy / VEHICLE.weight
    for i in range(3):
        v.r_g[i] = VEHICLE.r_g[i] * k
        v.r_b[i] = VEHICLE.r_b[i] * k
        for j in range(3):
            v.inertia_cg[i][j] = VEHICLE.inertia_cg[i][j] * si
    for i in range(6):
        for j in range(6):
            # kg, kg m, kg m^2 by block
            v.added_mass[i][j] = VEHICLE.added_mass[i][j] * sm * k ** ((i >= 3) + (j >= 3))
        v.d_lin[i] = VEHICLE.d_lin[i] * sm
        v.d_quad[i] = VEHICLE.d_quad[i] * sm
    for i in range(VEHICLE.n_thrusters):
        for j in range(3):
            v.thruster_pos[i][j] = VEHICLE.thruster_pos[i][j] * k
        v.thrust_min[i] = VEHICLE.thrust_min[i] * sm
        v.thrust_max[i] = VEHICLE.thrust_max[i] * sm
    cfg.vehicle = v[0]
    cfg.dt, cfg.Tp = c["dt"], c["Tp"]
    for j in range(6):
        cfg.observer_bandwidth[j] = c["bandwidth"][j]
        cfg.pose_filter_gain[j] = c["pose_gain"]
        cfg.velocity_filter_bandwidth[j] = c["vel_bw"]
    for i in range(VEHICLE.n_thrusters):
        cfg.thrust_time_constant[i] = c["tc"]
    cfg.thrust_lag_gain = c["lag_gain"]
    cfg.k_i, cfg.integral_limit = c["k_i"], c["integral_limit"]
    cfg.c_s, cfg.k_s, cfg.boundary_layer = c["c_s"], c["k_s"], c["boundary_layer"]
    return cfg


@settings(max_examples=n_examples(100))
@given(c=configurations())
def test_init_refuses_or_a_zero_input_step_succeeds(c: dict[str, Any]) -> None:
    be = backend(c["precision"])
    lib, ffi = be.lib, be.ffi
    cfg = _fill(be, c)
    ctrl = ffi.new("msv_ctrl *")
    ffi.memmove(ctrl, b"\xa5" * ffi.sizeof("msv_ctrl"), ffi.sizeof("msv_ctrl"))
    before = bytes(ffi.buffer(ctrl))
    st_init = int(lib.msv_ctrl_init(ctrl, cfg))
    if st_init != 0:
        event(f"refused: {be.status_names.get(st_init, st_init)}")
        assert 0 < st_init < int(lib.MSV_STATUS_COUNT)
        assert bytes(ffi.buffer(ctrl)) == before, "a refused init wrote to the object"
        return
    event(f"accepted (spread {c['spread']:g} decades)")
    inp = ffi.new("msv_ctrl_input *")  # zero: eta = eta_r = 0, nu = 0, the reference still
    out = ffi.new("msv_ctrl_output *")
    n = VEHICLE.n_thrusters
    for k in range(3):
        st = int(lib.msv_ctrl_step(ctrl, inp, out))
        assert st == 0, (k, be.status_names.get(st, st), c)
        thrust = np.array([out.thrust[i] for i in range(n)])
        tau = np.array([out.tau_cmd[j] for j in range(6)])
        w_hat = np.array([out.w_hat[j] for j in range(6)])
        assert np.all(np.isfinite(thrust)) and np.all(np.isfinite(tau)), (k, c)
        assert np.all(np.isfinite(w_hat)), (k, c)
