"""The controller on real sensors through the onboard navigator (issue 21; docs/navigation.md).

Closed-loop runs of the shipped scenarios ``real_sensors`` and ``dropouts`` and of variants
(multipath outliers, a 60 s DVL loss, a 60 s loss of DVL and fixes), each judged against
the truth the SIL loop logs; and the Python binding's contract (settings, errors, modes).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import msvctl
from msvctl.control.navigator import HEALTH_BITS, Navigator, navigator_defaults
from msvctl.errors import ConfigError, ControllerError
from msvctl.scenario.scenario import scenario_replace

Z6 = np.zeros(6)


def _pos_error(r: msvctl.SimResult) -> np.ndarray:
    return np.linalg.norm(r.error()[:-1, :3], axis=1)


@pytest.fixture(scope="module")
def real() -> msvctl.SimResult:
    return msvctl.simulate("real_sensors", "dob-mpc")


def test_real_sensors_meets_the_aims(real: msvctl.SimResult) -> None:
    """Issue 21: DOB-MPC on realistic_dive through 1 Hz fixes 1 s late (0.3 m), a 5 Hz DVL,
    depth and an AHRS: true position RMS <= 10 cm, max <= 30 cm, saturated under 5 % of
    the time, no refused step."""
    pe = _pos_error(real)
    rms, peak = math.sqrt(float(np.mean(pe**2))), float(pe.max())
    m = real.metrics()
    print(f"\nreal_sensors: RMS {100 * rms:.2f} cm, max {100 * peak:.2f} cm, saturated "
          f"{100 * m['saturation_fraction']:.2f} %, {real.meta['navigator']}")  # fmt: skip
    assert rms <= 0.10 and peak <= 0.30
    assert m["saturation_fraction"] < 0.05
    assert np.all(real.status == 0) and np.all(real.nav_mode < 2)
    # degraded only while the DVL has lost bottom lock (the suite's random losses)
    degraded = real.nav_mode == 1
    lost = (real.nav_health & HEALTH_BITS["dvl_stale"]) != 0
    assert np.all(lost[degraded]) and degraded.mean() < 0.01
    # the fixes arrive 1 s late: every one is fused by a replay of about 20 samples
    nav = real.meta["navigator"]
    assert nav["fix_fused"] >= 0.95 * real.t[-1] and nav["replays"] >= nav["fix_fused"]


def test_reported_uncertainty_bounds_the_estimate_error(real: msvctl.SimResult) -> None:
    """The navigator's 2-sigma bounds the error of its estimate against the truth on at
    least 95 % of the samples of every axis (a Gaussian error would be inside 95.4 %)."""
    err = np.abs(real.eta_meas[:, :3] - real.eta[:-1, :3])
    inside = np.mean(err <= 2.0 * real.nav_pos_std, axis=0)
    assert np.all(inside >= 0.95), inside


def test_dropouts_keep_control_and_flag_the_frozen_fix() -> None:
    """dropouts through the navigator: no zero-thrust step while the estimate is valid,
    the position error at most 5 cm at its peak (1.19 m before the navigator), and each
    frozen fix (200-205 s, 420-422 s) flagged within 1 s of its start."""
    r = msvctl.simulate("dropouts", "dob-mpc")
    valid = r.nav_mode < 2
    zero = np.all(r.thrust == 0.0, axis=1)
    assert not np.any(zero & valid) and np.all(r.status[valid] == 0)
    assert np.all(valid)
    assert _pos_error(r).max() <= 0.05
    frozen = r.t_steps[(r.nav_health & HEALTH_BITS["fix_frozen"]) != 0]
    for start, end in ((200.0, 205.0), (420.0, 422.0)):
        inside = frozen[(frozen >= start) & (frozen < end + 0.5)]
        assert inside.size and inside[0] - start <= 1.0, (start, inside[:3])
    assert r.meta["navigator"]["fix_stale"] >= 0.9 * (5.0 + 2.0) / r.dt


def _open_loop(sc: msvctl.Scenario, truth: msvctl.SimResult, seed: int) -> tuple[int, int]:
    """The navigator alone on the sensors of ``sc`` (seeded ``seed``) over the truth of a
    run, the pre-roll included: (outlier fixes delivered, those the gate rejected). The
    outliers are the fixes that differ by more than 1 m from the same suite's without
    outliers (the same draws: the jump is drawn after the noise)."""
    pre = round(sc.navigator.pre_roll / sc.dt)
    eta = np.vstack([np.repeat(truth.eta[:1], pre, axis=0), truth.eta[:-1]])
    nu = np.vstack([np.repeat(truth.nu[:1], pre, axis=0), truth.nu[:-1]])
    ns = dataclasses.replace(sc.nav_sensors, seed=seed).shifted(pre * sc.dt)
    clean = dataclasses.replace(ns, usbl=dataclasses.replace(ns.usbl, outlier_probability=0.0))
    got, ref = ns.realise(eta, nu, sc.dt), clean.realise(eta, nu, sc.dt)
    jumped = (got.fix_valid != 0) & (np.linalg.norm(got.fix - ref.fix, axis=1) > 1.0)
    nav = Navigator(dt=sc.dt, **sc.navigator.config(sc.nav_sensors))
    rejected = np.zeros(got.n, dtype=bool)
    for k in range(got.n):
        rec = got.record(k)
        rec["accel"], rec["accel_valid"] = truth.eta_r[0, :3] * 0.0, 0
        rejected[k] = bool(nav.step(rec).health & HEALTH_BITS["fix_rejected"])
    return int(jumped.sum()), int((jumped & rejected).sum())


def test_acoustic_outliers_are_rejected(real: msvctl.SimResult) -> None:
    """Multipath jumps of 10 m in 1 % of the fixes: at least 99 % of them rejected by the
    gate (the navigator alone on 30 draws of the sensors over real_sensors' truth: about
    170 outliers), and the closed loop's position RMS within 10 % of the same run without
    them."""
    base = msvctl.load_scenario("real_sensors")
    sc = scenario_replace(base, nav_sensors__usbl__outlier_probability=0.01,
                          nav_sensors__usbl__outlier_magnitude=10.0)  # fmt: skip
    counts = np.array([_open_loop(sc, real, seed) for seed in range(30)])
    n, rej = counts.sum(axis=0)
    clean = scenario_replace(base, nav_sensors__usbl__outlier_probability=0.0)
    r, r0 = msvctl.simulate(sc, "dob-mpc"), msvctl.simulate(clean, "dob-mpc")
    rms = math.sqrt(float(np.mean(_pos_error(r) ** 2)))
    rms0 = math.sqrt(float(np.mean(_pos_error(r0) ** 2)))
    print(f"\n{n} outliers, {rej} rejected ({100 * rej / n:.1f} %); closed loop RMS "
          f"{100 * rms:.2f} cm against {100 * rms0:.2f} cm without them")  # fmt: skip
    assert n >= 100 and rej >= 0.99 * n
    assert abs(rms - rms0) <= 0.10 * rms0


DVL_LOSS = {"nav_sensors__dvl__lock_loss": [[200.0, 260.0]],
            "nav_sensors__dvl__lock_loss_rate": 0.0}


@pytest.fixture(scope="module")
def dvl_loss() -> tuple[msvctl.Scenario, msvctl.SimResult]:
    sc = scenario_replace(msvctl.load_scenario("real_sensors"), **DVL_LOSS)
    return sc, msvctl.simulate(sc, "dob-mpc")


def _mode_rule(sc: msvctl.Scenario, r: msvctl.SimResult) -> np.ndarray:
    """docs/navigation.md's mode rule on the logged stds: 2 invalid, 1 degraded, 0 ok."""
    cfg = {**navigator_defaults(), **sc.navigator.config(sc.nav_sensors)}
    sh = np.hypot(r.nav_pos_std[:, 0], r.nav_pos_std[:, 1])
    svh = np.hypot(r.nav_vel_std[:, 0], r.nav_vel_std[:, 1])
    slow = (sh > cfg["degraded_std"]) | (svh > cfg["degraded_vel_std"])
    return np.where(sh > cfg["invalid_std"], 2, np.where(slow, 1, 0))


def test_a_60_s_dvl_loss_is_bounded_and_degrades(
    dvl_loss: tuple[msvctl.Scenario, msvctl.SimResult],
) -> None:
    """The DVL loses bottom lock for 60 s (200-260 s), the fixes go on: the 2-sigma of the
    estimate bounds its error on at least 95 % of the samples of the loss; the mode turns
    degraded as documented (the horizontal velocity std past degraded_vel_std: the
    velocity from 1 Hz fixes a second late is not one to track on) within 5 s, stays so
    through the loss, follows the rule sample by sample, and no step is refused."""
    sc, r = dvl_loss
    w = (r.t_steps >= 200.0) & (r.t_steps < 260.0)
    err = np.abs(r.eta_meas[w, :3] - r.eta[:-1][w, :3])
    inside = np.mean(err <= 2.0 * r.nav_pos_std[w], axis=0)
    assert np.all(inside >= 0.95), inside
    assert np.all((r.nav_health[w][20:] & HEALTH_BITS["dvl_stale"]) != 0)
    late = w & (r.t_steps >= 205.0)
    assert np.all(r.nav_mode[late] == 1)
    assert np.array_equal(r.nav_mode, _mode_rule(sc, r))
    assert np.all(r.status == 0)


def test_the_vehicle_returns_to_the_plan_after_the_dvl_loss(
    dvl_loss: tuple[msvctl.Scenario, msvctl.SimResult],
) -> None:
    """Within 60 s of the DVL's return the true position is back within 30 cm of the plan
    (the real_sensors aim) and stays there (with S = M^-1 alone the saturated allocation
    gave up yaw and the run stayed metres off: the vehicle's attitude lengths hold it)."""
    _, r = dvl_loss
    assert _pos_error(r)[r.t_steps >= 320.0].max() <= 0.30


def test_dead_reckoning_degrades_then_recovers() -> None:
    """DVL and fixes lost together for 60 s (200-260 s): the navigator dead-reckons, its
    stds grow and the mode turns degraded (the horizontal reference released, thrust on:
    no refused step), the mode following the documented rule sample by sample and the
    2-sigma bounding the error on at least 95 % of the samples; the fixes back, it returns
    to ok."""
    sc = scenario_replace(msvctl.load_scenario("real_sensors"), **DVL_LOSS,
                          nav_sensors__usbl__frozen=[[200.0, 260.0]])  # fmt: skip
    r = msvctl.simulate(sc, "dob-mpc")
    assert np.any(r.nav_mode == 1) and np.all(r.status == 0)
    assert np.array_equal(r.nav_mode, _mode_rule(sc, r))
    w = (r.t_steps >= 200.0) & (r.t_steps < 260.0)
    err = np.abs(r.eta_meas[w, :3] - r.eta[:-1][w, :3])
    assert np.all(np.mean(err <= 2.0 * r.nav_pos_std[w], axis=0) >= 0.95)
    assert np.all(r.nav_mode[r.t_steps > 275.0] == 0)
    # degraded: x and y are not tracked, depth still is
    assert np.abs(r.error()[:-1, 2])[r.nav_mode == 1].max() <= 0.30


def test_navigator_binding_contract() -> None:
    """Settings take the C defaults; bad ones are refused with the C status; an
    uninitialised estimate is MSV_E_NAV with the safe output; bad measurements are that
    sensor's rejection, never NaN in the estimate."""
    d = navigator_defaults()
    assert d["dt"] == 0.05 and d["invalid_std"] > d["degraded_std"] > 0.0
    with pytest.raises(ValueError, match="unknown navigator setting"):
        Navigator(gatee=3.0)
    with pytest.raises(ControllerError, match=r"MSV_E_PARAM|MSV_E_NONFINITE"):
        Navigator(gate=-1.0)
    nav = Navigator()
    ctrl = msvctl.Controller("jiaolong")
    ahrs = {"ahrs_valid": 1, "att": [0.0, 0.0, 0.1], "rates": [0.0, 0.0, 0.0]}
    with pytest.raises(ControllerError, match="MSV_E_NAV") as exc:
        ctrl.step_nav(nav, ahrs, Z6, Z6, Z6)
    assert np.all(exc.value.output.thrust == 0.0)  # type: ignore[attr-defined]
    assert "no_init" in exc.value.nav_output.flags  # type: ignore[attr-defined]
    good = {**ahrs, "fix_valid": 7, "fix": [1.0, 2.0, 3.0], "depth_valid": 1, "depth": 3.0}
    _, nout = ctrl.step_nav(nav, good, Z6, Z6, Z6)
    # a position, but the velocity known only to init_vel_std: degraded, thrust on
    assert nout.mode_name == "degraded"
    assert np.allclose(nout.eta[:3], [1.0, 2.0, 3.0], atol=0.5)
    bad = {**good, "fix": [math.nan, 2.0, 3.0], "dvl_valid": 1, "dvl": [math.inf, 0, 0]}
    nout = nav.step(bad)
    assert "input" in nout.flags and np.all(np.isfinite(nout.eta))
    with pytest.raises(ValueError, match="unknown measurement field"):
        nav.step({"gps": 1})
    with pytest.raises(ValueError, match="share the C build"):
        ctrl.step_nav(Navigator(precision="float"), good, Z6, Z6, Z6)


def test_navigator_table_is_validated() -> None:
    """[navigator] errors name the field; it needs [nav_sensors]; [sensors] beside it is
    refused; the C init's refusal of a value names the setting."""
    base = msvctl.load_scenario("real_sensors")
    with pytest.raises(ConfigError, match=r"navigator\.aid"):
        scenario_replace(base, navigator__aid="gps")
    with pytest.raises(ConfigError, match=r"navigator\.gate"):
        scenario_replace(base, navigator__gate=-2.0)
    with pytest.raises(ConfigError, match=r"navigator\.pre_roll"):
        scenario_replace(base, navigator__pre_roll=0.01)
    with pytest.raises(ConfigError, match=r"navigator\.invalid_std"):
        scenario_replace(base, navigator__degraded_std=10.0, navigator__invalid_std=5.0)
    with pytest.raises(ConfigError, match="sensors"):
        scenario_replace(base, sensors={"seed": 1})
    with pytest.raises(ValueError, match="navigator"):
        msvctl.simulate(base, "dob-mpc", engine="c")


def test_tuning_from_a_sensor_suite() -> None:
    """msvctl tune: from usbl_dvl_ahrs, the navigator's settings (the suite's figures), a
    controller setting whose closed-loop check meets real_sensors' aims, and predictions of
    the position RMS and the thrust rate within 40 % of that run's; the shipped
    real_sensors scenario has the chosen setting."""
    from msvctl.studies.tuning import tune

    res = tune("usbl_dvl_ahrs")
    assert res.navigator["fix_std"] == [0.3, 0.3, 0.3] and res.navigator["dvl_std"] == 0.002
    ch = res.check
    assert ch is not None and ch["saturation"] < 0.05 and ch["error_steps"] == 0
    assert ch["pos_rms"] <= 0.10
    assert abs(res.choice["pos"] - ch["pos_rms"]) <= 0.4 * ch["pos_rms"]
    assert abs(res.choice["rate"] - ch["thrust_rate"]) <= 0.4 * ch["thrust_rate"]
    cs = msvctl.load_scenario("real_sensors").controller
    keys = res.choice["keys"]
    assert (cs.observer_bandwidth[0], cs.observer_order, cs.velocity_filter_bandwidth[0]) == (
        keys["controller__observer_bandwidth"], keys["controller__observer_order"],
        keys["controller__velocity_filter_bandwidth"])
    with pytest.raises(ConfigError, match=r"usbl\.latency"):
        from msvctl.scenario.nav_sensors import parse_nav_sensors
        from msvctl.scenario.navigation import check_latencies

        check_latencies(parse_nav_sensors({"usbl": {"latency": 2.0}}), 0.05)
