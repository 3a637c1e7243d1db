"""The flight checks of the controller seen from Python (issue 22; ctrl.h, docs/c_api.md
"Inputs refused by a step", "Safe output and health"): the inputs a step refuses with their
own statuses, the safe output within the rate limits, a drifting loop flagged, and the float
pose pre-filter independent of the distance from the origin. The C side is
tests/c/test_flight.c and tests/c/test_corrupt.c."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

import msvctl
from msvctl.scenario.scenario import scenario_replace
from msvctl.sim.loop import simulate

Z = np.zeros(6)


def test_implausible_inputs_get_their_own_status() -> None:
    """eta = 1e6 m, psi = 1e7 rad and a reported thrust of 1e6 N: MSV_E_POSITION,
    MSV_E_ANGLE, MSV_E_THRUST (the safe output with them), at the limits accepted."""
    ctrl = msvctl.Controller("jiaolong", thrust_limits=True)
    lib = ctrl.backend.lib
    for eta, name in (([1e6, 0, 0, 0, 0, 0], "MSV_E_POSITION"),
                      ([0, 0, 0, 0, 0, 1e7], "MSV_E_ANGLE")):  # fmt: skip
        with pytest.raises(msvctl.ControllerError) as info:
            ctrl.step(eta, Z, Z, Z, Z)
        assert info.value.status_name == name
        assert info.value.output.safe == "zero"  # type: ignore[attr-defined]
        assert not np.any(info.value.output.thrust)  # type: ignore[attr-defined]
    at = [float(lib.MSV_CTRL_POSITION_MAX), 0, 0, 0, 0, float(lib.MSV_CTRL_ANGLE_MAX)]
    assert ctrl.step(at, Z, at, Z, Z).status == 0
    out = ctrl.step(Z, Z, Z, Z, Z)
    bad = out.thrust.copy()
    bad[3] = 1e6
    with pytest.raises(msvctl.ControllerError, match="MSV_E_THRUST"):
        ctrl.report_applied(bad)
    ctrl.report_applied(out.thrust)  # the thrust the step gave: taken


def test_one_bad_sample_moves_no_thruster_more_than_its_rate_allows() -> None:
    """Ramp mode, 200 N/s at 50 ms: a bad sample changes no thruster by more than 10 N, and
    the next good one counts its rate limit from the ramped thrust (zero mode: a drop to 0,
    the letter's)."""
    kw: dict[str, Any] = {"thrust_limits": True, "thrust_rate_limits": [200.0] * 8}
    eta_r = np.array([20.0, 0.0, 3.0, 0.0, 0.0, 0.0])
    step = 200.0 * 0.05 * (1.0 + 1e-12)
    for mode in ("ramp", "zero"):
        ctrl = msvctl.Controller("jiaolong", safe_mode=mode, **kw)
        for _ in range(120):
            last = ctrl.step(Z, Z, eta_r, Z, Z).thrust
        assert np.abs(last).max() > 300.0
        with pytest.raises(msvctl.ControllerError) as info:
            ctrl.step(Z, [np.nan, 0, 0, 0, 0, 0], eta_r, Z, Z)
        safe = info.value.output  # type: ignore[attr-defined]
        assert safe.safe == mode
        if mode == "ramp":
            assert np.abs(safe.thrust - last).max() <= step
        else:
            assert not np.any(safe.thrust)
        nxt = ctrl.step(Z, Z, eta_r, Z, Z).thrust
        assert np.abs(nxt - safe.thrust).max() <= step
        assert ctrl.skip().shape == (8,)
    with pytest.raises(msvctl.ControllerError, match="MSV_E_PARAM") as refused:
        msvctl.Controller("jiaolong", safe_mode="hold", safe_hold_time=61.0)
    assert refused.value.field == "safe_hold_time"
    with pytest.raises(ValueError, match="safe_mode"):
        msvctl.Controller("jiaolong", safe_mode="brake")


class _Recorder:
    """A controller that records the health flags of every step (make_controller)."""

    def __init__(self, ctrl: msvctl.Controller) -> None:
        self.ctrl = ctrl
        self.flags: list[frozenset[str]] = []

    def step(self, *args: Any) -> Any:
        out = self.ctrl.step(*args)
        self.flags.append(out.health)
        return out

    def __getattr__(self, name: str) -> Any:
        return getattr(self.ctrl, name)


def _flagged(sc: msvctl.Scenario, kind: str) -> tuple[msvctl.SimResult, list[frozenset[str]]]:
    box: list[_Recorder] = []

    def wrap(ctrl: msvctl.Controller) -> _Recorder:
        box.append(_Recorder(ctrl))
        return box[0]

    res = simulate(sc, kind, make_controller=wrap)  # type: ignore[arg-type]
    return res, box[0].flags


def test_a_drifting_loop_is_flagged_within_10_s() -> None:
    """DOB-SMC with the letter's sign() on noisy_sensors drifts off the path (9 m at the end
    with the vehicle's attitude lengths, 22 m with S = M^-1 alone; every step MSV_OK); with
    health_position_error = 1 m the flag is raised within 10 s of the true error passing
    1 m, and DOB-MPC on the same run never raises it."""
    sc = scenario_replace(msvctl.load_scenario("noisy_sensors"),
                          **{"controller.health_position_error": 1.0})  # fmt: skip
    res, flags = _flagged(sc, "dob-smc")
    t = np.asarray(res.t)[1:]
    err = np.linalg.norm((np.asarray(res.eta) - np.asarray(res.eta_r))[1:, :3], axis=1)
    # the drift (five times the threshold: not a brush with it), every step "ok"
    assert err.max() > 5.0 and np.all(np.asarray(res.status) == 0)
    drift = t[np.argmax(err > 1.0)]
    raised = [tk for tk, f in zip(t, flags, strict=True) if "tracking" in f]
    assert raised and raised[0] <= drift + 10.0, (drift, raised[:1])
    res_mpc, flags_mpc = _flagged(sc, "dob-mpc")
    assert not any(flags_mpc)
    assert res_mpc.metrics()["position_error_max"] < 1.0


def test_float_pose_prefilter_far_from_the_origin() -> None:
    """current_step with the pose pre-filter (noisy_sensors' gains) 10 km north of the NED
    origin, float: position RMS within 5 % of the run at the origin (the filter's state is
    relative to the measurement: its recursion never rounds at 10 km's spacing of 1 mm)."""
    base = scenario_replace(
        msvctl.load_scenario("current_step"),
        **{"controller.pose_filter_gain": [0.2, 0.2, 1.0, 0.0, 0.0, 0.0]},
    )
    rms = []
    for x0 in (0.0, 1.0e4):
        sc = scenario_replace(base, **{"reference.start": [x0, 0.0, 50.0]})
        rms.append(simulate(sc, "dob-mpc", precision="float").metrics()["position_error_rms"])
    assert abs(rms[1] - rms[0]) <= 0.05 * rms[0], rms


def test_the_simulation_applies_the_ramp_and_both_loops_agree() -> None:
    """sensor_dropouts (71 samples the controller refuses: a NaN measurement) with
    ``safe_mode = "ramp"`` and 200 N/s rate limits: every refused sample's thrust is the
    ramp (not zero), within 10 N of the sample before, and the C loop and the Python loop
    give the same run bit for bit (both apply the step's safe output to the plant)."""
    from legacy_scenarios import sensor_dropouts

    sc = scenario_replace(sensor_dropouts(), **{"controller.safe_mode": "ramp",
                                                "allocation.rate_limit": [200.0] * 8})  # fmt: skip
    runs = {e: simulate(sc, "dob-mpc", engine=e) for e in ("python", "c")}  # type: ignore[arg-type]
    for name in ("thrust", "status", "eta", "nu"):
        assert np.array_equal(getattr(runs["python"], name), getattr(runs["c"], name)), name
    status, thrust = np.asarray(runs["c"].status), np.asarray(runs["c"].thrust)
    err = np.flatnonzero(status != 0)
    assert err.size > 10 and err.min() > 0
    assert np.all(np.abs(thrust[err]).max(axis=1) > 0.0)  # the ramp, not zero
    assert np.abs(thrust[err] - thrust[err - 1]).max() <= 200.0 * sc.dt * (1.0 + 1e-9)
