"""The sea (issue 8): current in the plant, thruster dynamics, failures, sensors, scenarios.

Statistical tolerances are bounds at a false-alarm probability of 1e-9 per check (chi-square
quantiles for variances, normal quantiles for means), with fixed seeds: a check that fails
is a real defect, not bad luck.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from scipy import stats

import msvctl
import oracle
from msvctl import model
from msvctl.errors import ConfigError
from msvctl.model.plant import Plant
from msvctl.scenario.scenario import load_scenario, scenario_replace
from msvctl.scenario.sea import Current, parse_current
from msvctl.scenario.sensors import FREEZE, NAN, SensorConfig, parse_sensors
from msvctl.sim import metrics
from msvctl.sim.loop import simulate

ALPHA = 1e-9  # false-alarm probability per statistical check
Z = stats.norm.ppf(1.0 - ALPHA / 2.0)  # two-sided normal bound, about 6.1
NEW = ("current_step", "noisy_sensors", "thruster_failure", "two_thruster_failure", "dropouts")


def _chi2_bounds(dof: int) -> tuple[float, float]:
    """Bounds on s^2 / sigma^2 for a sample variance with ``dof`` degrees of freedom."""
    return stats.chi2.ppf(ALPHA / 2, dof) / dof, stats.chi2.ppf(1 - ALPHA / 2, dof) / dof


@pytest.fixture(scope="module")
def jiaolong() -> msvctl.Vehicle:
    return msvctl.load_vehicle("jiaolong")


# ---------------------------------------------------------------------------------------
# plant


def test_vehicle_drifts_with_the_water(jiaolong: msvctl.Vehicle) -> None:
    """Zero thrust, a constant 3-D current, a rotating start: nu_r = nu - [R' v_c; 0] decays
    at least as fast as exp(-t / T_max) in the M-norm, T_max = max_i M_ii / d_lin_i.

    Proof of the bound: with the CG at the CB and W = B (g = 0) M is diagonal, and for a
    current constant in NED the model is M nu_r_dot + C(nu_r) nu_r + D(nu_r) nu_r = 0
    (Galilean invariance, C skew); V = nu_r' M nu_r / 2 has V_dot = -nu_r' D nu_r
    <= -2 V / T_max.
    """
    veh = dataclasses.replace(jiaolong, r_g=np.zeros(3))
    plant = Plant(veh, veh)
    M = model.mass_matrix(veh)
    assert np.count_nonzero(M - np.diag(np.diag(M))) == 0
    t_max = float(np.max(np.diag(M) / veh.d_lin))
    vc = np.array([0.2, -0.15, 0.05])
    row = np.concatenate([vc, np.zeros(3)])
    n_sub, h = 10, 0.02
    cur = np.tile(row, (2 * n_sub + 1, 1))
    d = np.zeros((2 * n_sub + 1, 6))
    eta = np.array([0.0, 0.0, 50.0, 0.1, -0.1, 0.7])
    nu = np.array([0.1, 0.0, 0.0, 0.0, 0.0, 0.05])
    zero = np.zeros(veh.n_thrusters)

    def rel(eta: np.ndarray, nu: np.ndarray) -> np.ndarray:
        nr = nu.copy()
        nr[:3] -= model.J_inv(eta)[:3, :3] @ vc
        return nr

    def mnorm(x: np.ndarray) -> float:
        return float(np.sqrt(x @ M @ x))

    n0 = mnorm(rel(eta, nu))
    steps = 1500  # 300 s = 15 T_max
    for k in range(1, steps + 1):
        eta, nu, _, _, _, _ = plant.step_sea(eta, nu, zero, zero, d, h, cur)
        t = k * n_sub * h
        assert mnorm(rel(eta, nu)) <= n0 * math.exp(-t / t_max) * (1 + 1e-9) + 1e-12
    # ... and the position moves with the water: |R nu_r| <= |nu_r|_M / sqrt(min M_ii)
    eta_dot = model.J(eta) @ nu
    bound = n0 * math.exp(-300 / t_max) / math.sqrt(np.min(np.diag(M)))
    assert np.linalg.norm(eta_dot[:3] - vc) <= bound


def _numpy_sea_accel(truth: msvctl.Vehicle, eta, nu, T, d, row):  # type: ignore[no-untyped-def]
    """Independent Fossen 2011 Sec. 10.3 right-hand side (numpy, via tests/oracle.py)."""
    M = oracle.mass_matrix(truth)
    MA = truth.added_mass
    MRB = M - MA
    R = oracle.rotation(eta)
    vcb = R.T @ row[:3]
    ncd = np.concatenate([-np.cross(nu[3:], vcb) + R.T @ row[3:], np.zeros(3)])
    nur = nu - np.concatenate([vcb, np.zeros(3)])
    rhs = (
        oracle.thruster_matrix(truth) @ T + d
        - oracle.coriolis(MRB, nu) @ nu
        - oracle.coriolis(MA, nur) @ nur
        - oracle.damping(truth, nur) @ nur
        - oracle.restoring(truth, eta)
        + MA @ ncd
    )
    return np.linalg.solve(M, rhs)


def test_current_accel_matches_numpy_and_w_identity(jiaolong: msvctl.Vehicle) -> None:
    truth = jiaolong.perturbed({"added_mass": 1.2, "damping": 0.9, "restoring": 1.05})
    plant = Plant(truth, jiaolong)
    rng = np.random.default_rng(8)
    Mn, Bn = model.mass_matrix(jiaolong), model.thruster_matrix(jiaolong)
    for _ in range(20):
        eta = np.concatenate([rng.uniform(-5, 5, 3), rng.uniform(-0.5, 0.5, 3)])
        nu = rng.uniform(-0.5, 0.5, 6)
        T = rng.uniform(-800, 800, 8)
        d = rng.uniform(-300, 300, 6)
        row = np.concatenate([rng.uniform(-0.5, 0.5, 3), rng.uniform(-0.01, 0.01, 3)])
        acc, w = plant.accel(eta, nu, T, d, row)
        want = _numpy_sea_accel(truth, eta, nu, T, d, row)
        np.testing.assert_allclose(acc, want, rtol=1e-10, atol=1e-12)
        lhs = Mn @ acc
        rhs = -model.residual(jiaolong, eta, nu) + Bn @ T + w
        np.testing.assert_allclose(lhs, rhs, rtol=0, atol=1e-9 * (1 + np.abs(lhs).max()))
        # a zero current is the current-free model (to rounding)
        a0, _ = plant.accel(eta, nu, T, d, np.zeros(6))
        a1, _ = plant.accel(eta, nu, T, d)
        np.testing.assert_allclose(a0, a1, rtol=1e-12, atol=1e-15)


def test_w_identity_with_lag_at_the_end_of_a_step(jiaolong: msvctl.Vehicle) -> None:
    truth = jiaolong.perturbed({"added_mass": 1.1, "damping": 1.1})
    plant = Plant(truth, jiaolong)
    plant.set_thrusters(time_constant=0.3, rate_limit=2000.0)
    cur = np.tile([0.3, 0.1, 0.0, 0.0, 0.0, 0.0], (21, 1))
    eta, nu = np.array([0, 0, 50, 0, 0, 0.3]), np.array([0.3, 0, 0, 0, 0, 0.02])
    eta, nu, th, mean, w, acc = plant.step_sea(
        eta, nu, np.zeros(8), np.full(8, 400.0), np.zeros((21, 6)), 0.005, cur
    )
    assert np.all(th > mean) and np.all(th < 400.0)  # a lagging thrust rises
    lhs = model.mass_matrix(jiaolong) @ acc
    rhs = -model.residual(jiaolong, eta, nu) + model.thruster_matrix(jiaolong) @ th + w
    np.testing.assert_allclose(lhs, rhs, atol=1e-9 * np.abs(lhs).max())


def test_thruster_lag_and_rate_limit(jiaolong: msvctl.Vehicle) -> None:
    plant = Plant(jiaolong, jiaolong)
    tc, rate, c = 0.4, 1500.0, 600.0
    plant.set_thrusters(time_constant=[tc, 0, 0, 0, 0, 0, 0, 0],
                        rate_limit=[0, rate, 0, 0, 0, 0, 0, 0])  # fmt: skip
    eta, nu, th = np.array([0, 0, 50.0, 0, 0, 0]), np.zeros(6), np.zeros(8)
    n_sub, h = 10, 0.005
    d = np.zeros((2 * n_sub + 1, 6))
    for k in range(1, 41):
        eta, nu, th, mean, _, _ = plant.step_sea(eta, nu, th, np.full(8, c), d, h)
        t = k * n_sub * h
        assert th[0] == pytest.approx(c * (1 - math.exp(-t / tc)), abs=1e-9)
        assert th[1] == pytest.approx(min(rate * t, c), abs=1e-9)
        assert th[2] == c and mean[2] == c  # instant
        # the mean is the trapezoid of the exact lag: error <= h^2 / 12 max|T''|
        t0 = t - n_sub * h
        exact = c - c * tc / (n_sub * h) * (math.exp(-t0 / tc) - math.exp(-t / tc))
        assert abs(mean[0] - exact) <= h**2 / 12 * c / tc**2
    with pytest.raises(msvctl.ControllerError, match="MSV_E_PARAM"):
        plant.set_thrusters(dead_band=-1.0)


# ---------------------------------------------------------------------------------------
# current spec


def test_current_step_ramp_and_rates() -> None:
    cur = parse_current(
        {"velocity": [0.1, 0, 0], "step_time": 10.0, "step_velocity": [0.1, 0.3, 0],
         "step_ramp": 4.0, "harmonic": {"amplitude": [0, 0, 0.02], "period": 50.0}},
        100.0, 0,
    )  # fmt: skip
    t = np.linspace(0, 30, 30001)
    v = cur.evaluate(t)
    assert v[0, 1] == 0.0 and v[-1, 1] == pytest.approx(0.3)
    assert np.all(np.diff(v[:, 1]) >= 0) and v[t <= 10, 1].max() == 0.0
    # the rates are the derivatives of the velocities: central differences, whose error is
    # at most dt/2 max|v''| where v'' jumps (ramp ends), max|v''| = dv pi^2 / (2 ramp^2)
    dv = np.gradient(v[:, :3], t, axis=0)
    tol = (t[1] - t[0]) / 2 * 0.3 * math.pi**2 / (2 * 4.0**2)
    np.testing.assert_allclose(dv[1:-1], v[1:-1, 3:], atol=tol)


def test_current_gauss_markov_rate_is_the_slope() -> None:
    cur = parse_current(
        {"gauss_markov": {"std": [0.05, 0.05, 0.01], "time_constant": 100.0, "step": 1.0}},
        50.0, 3,
    )
    assert isinstance(cur, Current)
    t = np.arange(0, 50, 0.25)
    v = cur.evaluate(t)
    np.testing.assert_allclose(np.diff(v[:, :3], axis=0) / 0.25, v[:-1, 3:], atol=1e-12)


@pytest.mark.parametrize(
    "table,field",
    [
        ({"current": {"step_time": 10.0}}, "current.step_velocity"),
        ({"current": {"step_time": 10.0, "step_velocity": [0, 1, 0]}}, "current.step_ramp"),
        ({"current": {"step_ramp": 3.0}}, "current.step_ramp"),
        ({"current": {"velocity": [0, 1]}}, "current.velocity"),
        ({"current": {"seed": 3}}, "current.seed"),
        ({"current": {"gauss_markov": {"std": 0.1, "step": 1.0}}},
         "current.gauss_markov.time_constant"),
        ({"thruster_dynamics": {"time_constant": -1.0}}, "thruster_dynamics.time_constant"),
        ({"thruster_dynamics": {"rate_limit": [1.0, 2.0]}}, "thruster_dynamics.rate_limit"),
        ({"thruster_dynamics": {"lag": 1.0}}, "thruster_dynamics.lag"),
        ({"events": [{"time": 1.0, "thrusters": ["T9"]}]}, "events[0].thrusters"),
        ({"events": [{"time": 1.0, "thrusters": [8]}]}, "events[0].thrusters"),
        ({"events": [{"time": 1.0, "thrusters": ["T1", 0]}]}, "events[0].thrusters"),
        ({"events": [{"time": 1e4, "thrusters": ["T1"]}]}, "events[0].time"),
        ({"events": [{"thrusters": ["T1"]}]}, "events[0].time"),
        ({"sensors": {"velocity": {"noise_std": [1, 2]}}}, "sensors.velocity.noise_std"),
        ({"sensors": {"velocity": {"latency": 1.5}}}, "sensors.velocity.latency"),
        ({"sensors": {"position": {"nosie_std": 1.0}}}, "sensors.position.nosie_std"),
        ({"sensors": {"gps": {}}}, "sensors.gps"),
        ({"sensors": {"dropouts": [{"channels": ["dvl"], "kind": "nan", "windows": [[1, 2]]}]}},
         "sensors.dropouts[0].channels"),
        ({"sensors": {"dropouts": [{"channels": ["u"], "kind": "zero", "windows": [[1, 2]]}]}},
         "sensors.dropouts[0].kind"),
        ({"sensors": {"dropouts": [{"channels": ["u"], "kind": "nan", "windows": [[2, 1]]}]}},
         "sensors.dropouts[0].windows"),
        ({"sensors": {"dropouts": [{"channels": ["u"], "kind": "nan"}]}},
         "sensors.dropouts[0].windows"),
        ({"sensors": {"dropouts": [{"channels": ["u"], "kind": "nan", "rate": 0.1,
                                    "mean_duration": 0.01}]}}, "sensors.dropouts[0].mean_duration"),
    ],
)  # fmt: skip
def test_validation_names_the_field(table: dict, field: str) -> None:  # type: ignore[type-arg]
    sc = load_scenario("realistic_dive")
    with pytest.raises(ConfigError) as exc:
        scenario_replace(sc, **table)
    assert exc.value.field == field, str(exc.value)


# ---------------------------------------------------------------------------------------
# sensors


def _cfg(**groups: dict) -> SensorConfig:  # type: ignore[type-arg]
    return parse_sensors(groups, 0.05)


def test_white_noise_std_and_bias() -> None:
    n = 20000
    cfg = _cfg(velocity={"noise_std": [0.01, 0.02, 0.03], "bias": [0.1, 0, -0.2]})
    run = cfg.realise(n, 0.05, seed=1)
    e = run.apply(np.zeros((n, 12)))
    lo, hi = _chi2_bounds(n - 1)
    for j, sig in zip((6, 7, 8), (0.01, 0.02, 0.03), strict=True):
        ratio = np.var(e[:, j], ddof=1) / sig**2
        assert lo <= ratio <= hi
    np.testing.assert_allclose(np.mean(e[:, 6:9], axis=0), [0.1, 0, -0.2],
                               atol=Z * 0.03 / math.sqrt(n))  # fmt: skip
    assert np.all(e[:, :6] == 0.0) and np.all(e[:, 9:] == 0.0)  # other channels untouched


def test_drawn_bias_std_over_runs() -> None:
    cfg = _cfg(position={"bias_std": 0.5})
    b = np.array([cfg.realise(2, 0.05, seed=s).bias[:3] for s in range(400)]).ravel()
    lo, hi = _chi2_bounds(b.size)  # mean known (0): b.size degrees of freedom
    assert lo <= np.mean(b**2) / 0.25 <= hi


def test_random_walk_variance_grows_like_t() -> None:
    """Var r(t) = sigma_rw^2 t across realisations (and the increments are N(0, s^2 dt))."""
    sig, dt, n, runs = 0.02, 0.05, 2001, 100
    cfg = _cfg(position={"random_walk": sig}, attitude={"random_walk": sig},
               velocity={"random_walk": sig}, angular_rate={"random_walk": sig})  # fmt: skip
    paths = np.concatenate([cfg.realise(n, dt, seed=s).additive for s in range(runs)], axis=1)
    m = paths.shape[1]  # 1200 independent paths
    assert np.all(paths[0] == 0.0)
    lo, hi = _chi2_bounds(m)
    for k in (100, 500, 2000):
        ratio = np.mean(paths[k] ** 2) / (sig**2 * k * dt)
        assert lo <= ratio <= hi, (k, ratio)
    inc = np.diff(paths, axis=0).ravel()
    lo, hi = _chi2_bounds(inc.size)
    assert lo <= np.mean(inc**2) / (sig**2 * dt) <= hi


def test_quantisation_and_latency() -> None:
    n, q, lag = 500, 0.01, 3
    cfg = _cfg(position={"quantisation": q, "noise_std": 0.004, "latency": lag})
    run = cfg.realise(n, 0.05, seed=2)
    truth = np.zeros((n, 12))
    truth[:, 0] = np.linspace(0, 3, n)
    y = run.apply(truth)
    steps = y[:, 0] / q
    np.testing.assert_allclose(steps, np.round(steps), atol=1e-9)  # on the grid
    delayed = np.concatenate([np.full(lag, truth[0, 0]), truth[:-lag, 0]])
    assert np.all(np.abs(y[:, 0] - (delayed + run.additive[:, 0])) <= q / 2 + 1e-12)
    # latency alone: an exact shift
    truth2 = truth + 1.0
    truth2[:, 6] = np.arange(n)
    y2 = _cfg(velocity={"latency": 2}).realise(n, 0.05, seed=0).apply(truth2)
    np.testing.assert_array_equal(y2[2:, 6], np.arange(n - 2))
    np.testing.assert_array_equal(y2[:2, 6], [0, 0])


def test_dropout_windows_nan_and_freeze() -> None:
    n, dt = 200, 0.05
    cfg = parse_sensors({"dropouts": [
        {"channels": ["velocity"], "kind": "nan", "windows": [[1.0, 1.5]]},
        {"channels": ["x", "psi"], "kind": "freeze", "windows": [[2.0, 3.0], [0.0, 0.1]]},
    ]}, dt)  # fmt: skip
    run = cfg.realise(n, dt, seed=0)
    truth = np.tile(np.arange(n, dtype=float)[:, None], (1, 12))
    y = run.apply(truth)
    k = np.arange(n)
    nan_rows = (k >= 20) & (k < 30)
    assert np.all(np.isnan(y[nan_rows, 6:9])) and not np.any(np.isnan(y[~nan_rows]))
    frz = (k >= 40) & (k < 60)
    assert np.all(y[frz, 0] == 39.0) and np.all(y[frz, 5] == 39.0)
    assert np.all(y[:2, 0] == 0.0)  # a burst at the start repeats the k = 0 value
    assert np.all(y[~frz & (k >= 2), 0] == k[~frz & (k >= 2)])
    assert np.all(y[:, 1] == k)  # y is not in the burst
    assert np.count_nonzero(run.dropout == NAN) == 3 * 10  # 3 channels x 10 samples
    assert np.count_nonzero(run.dropout == FREEZE) == 2 * 22


def test_random_bursts_lengths_and_fraction() -> None:
    """Alternating renewal: burst lengths geometric with mean L = mean_duration / dt, the
    dropped fraction L / (L + 1/p); CLT bounds over the observed bursts."""
    n, dt, rate, mean_d = 400_000, 0.05, 0.2, 0.5
    cfg = parse_sensors({"dropouts": [{"channels": ["u"], "kind": "nan", "rate": rate,
                                       "mean_duration": mean_d}]}, dt)  # fmt: skip
    bad = cfg.realise(n, dt, seed=4).dropout[:, 6] == NAN
    edges = np.diff(bad.astype(np.int8), prepend=0, append=0)
    starts, ends = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
    lengths = (ends - starts)[:-1]  # the last burst may be cut by the end of the run
    q = dt / mean_d
    p = -math.expm1(-rate * dt)
    mean_len, var_len = 1 / q, (1 - q) / q**2
    assert abs(lengths.mean() - mean_len) <= Z * math.sqrt(var_len / lengths.size)
    f = mean_len / (mean_len + 1 / p)
    cycles = starts.size
    var_g = (1 - p) / p**2
    var_f = ((1 - f) ** 2 * var_len + f**2 * var_g) / (cycles * (mean_len + 1 / p) ** 2)
    assert abs(bad.mean() - f) <= Z * math.sqrt(var_f) + 1.0 / n


# ---------------------------------------------------------------------------------------
# the SIL loop


def test_events_act_at_the_right_sample() -> None:
    sc = scenario_replace(
        load_scenario("realistic_dive"), duration=6.0,
        events=[{"time": 2.0, "thrusters": ["T5", 5], "detection_delay": 0.5}],
    )  # fmt: skip
    r = simulate(sc, "dob-mpc")
    k = np.arange(sc.n_steps)
    assert np.all(r.fault_mask == np.where(k >= 40, 0b110000, 0))
    assert np.all(r.fault_known == np.where(k >= 50, 0b110000, 0))
    assert np.all(r.thrust_applied[40:, 4:6] == 0.0) and np.any(r.thrust_applied[:40, 4:6] != 0)
    # instant thrusters: the mean of n_sub equal values (to the rounding of the sum)
    np.testing.assert_allclose(r.thrust_applied[:40], r.thrust[:40], rtol=1e-14, atol=1e-12)
    assert np.all(r.thrust[50:, 4:6] == 0.0)  # the controller no longer uses them
    assert np.all(r.lost_dof[50:] == 1) and np.all(r.lost_dof[:50] == 0)  # heave/pitch pair


def test_controller_sees_the_sensor_output() -> None:
    sc = scenario_replace(load_scenario("noisy_sensors"), duration=5.0)
    r = simulate(sc, "dob-mpc")
    assert sc.sensors is not None
    run = sc.sensors.realise(sc.n_steps, sc.dt, sc.seed)
    truth = np.concatenate([r.eta[:-1], r.nu[:-1]], axis=1)
    meas = np.concatenate([r.eta_meas, r.nu_meas], axis=1)
    np.testing.assert_array_equal(meas, run.apply(truth))
    assert np.all(r.status == 0)


def test_nan_dropout_gives_zero_thrust_and_the_run_goes_on() -> None:
    from legacy_scenarios import sensor_dropouts

    sc = sensor_dropouts(duration=110.0)  # the direct mode: a NaN sample is refused
    r = simulate(sc, "dob-mpc")
    bad = np.isnan(r.nu_meas).any(axis=1)
    assert np.count_nonzero(bad) >= 10
    assert np.all(r.status[bad] != 0) and np.all(r.thrust[bad] == 0.0)
    assert np.all(r.status[~bad] == 0)


def test_feedback_reports_the_applied_thrust() -> None:
    """With lagging thrusters the observer without feedback sees B (T_cmd - T_applied) as
    disturbance; with feedback = true it is told the applied thrust and sees less."""
    base = scenario_replace(load_scenario("realistic_dive"), duration=30.0,
                            thruster_dynamics={"time_constant": 0.5})  # fmt: skip
    fb = scenario_replace(base, thruster_dynamics={"time_constant": 0.5, "feedback": True})
    err = []
    for sc in (base, fb):
        r = simulate(sc, "dob-mpc")
        err.append(float(np.sqrt(np.mean((r.w_hat - r.w_true)[:, :3] ** 2))))
    assert err[1] < 0.5 * err[0], err


def test_current_step_scenario_drifts_the_observer_estimate() -> None:
    sc = scenario_replace(load_scenario("current_step"), duration=300.0)
    r = simulate(sc, "dob-mpc")
    assert r.current[-1, 0] == pytest.approx(0.3) and r.current[0, 0] == 0.0
    m = r.metrics()
    assert m["within_1m"] and 0.0 <= m["saturation_fraction"] <= 1.0


@pytest.mark.parametrize("name", NEW)
def test_new_scenarios_load(name: str) -> None:
    sc = load_scenario(name)
    assert sc.name == name and sc.duration == 560.0


def test_summarize_new_keys() -> None:
    n = 101
    t = np.arange(n) * 0.1
    eta = np.zeros((n, 6))
    eta[:, 0], eta[:, 1] = 0.3, 0.4  # |e| = 0.5 m
    eta[50, 2] = 1.2  # one sample 1.3 m off
    thrust = np.zeros((n, 2))
    thrust[::2, 0] = 10.0  # flips 10 N every sample on one of two thrusters
    sat = np.zeros(n, dtype=np.int64)
    sat[:25] = 1
    m = metrics.summarize(t, eta, np.zeros((n, 6)), thrust, sat_mask=sat)
    assert m["position_error_max"] == pytest.approx(1.3)
    assert m["position_error_rms"] == pytest.approx(math.sqrt((100 * 0.25 + 1.69) / n))
    assert m["within_1m"] is False
    assert m["thrust_rate"] == pytest.approx(10.0 / 2 / 0.1)
    assert m["saturation_fraction"] == pytest.approx(25 / n)
    eta[50, 2] = 0.0
    assert metrics.summarize(t, eta, np.zeros((n, 6)), thrust)["within_1m"] is True


# ---------------------------------------------------------------------------------------
# lost DOF: the controller says which (logged per step and in meta), guidance "release"


def _two_thruster(duration: float, **changes: object) -> msvctl.Scenario:
    from msvctl.studies.seatable import shorten

    sc = shorten(load_scenario("two_thruster_failure"), duration)
    return scenario_replace(sc, **changes) if changes else sc


def test_lost_axes_are_logged_per_step_and_in_meta(jiaolong: msvctl.Vehicle) -> None:
    sc = _two_thruster(40.0)  # T7 + T8 fail at 280 / 560 x 40 = 20 s, known 0.5 s later
    assert sc.events[0].time == pytest.approx(20.0)
    r = simulate(sc, "dob-mpc")
    k_known = round(20.5 / sc.dt)
    sway_yaw = (1 << 1) | (1 << 5)  # bits of msvctl.control.allocation.AXES
    assert r.lost_axes is not None
    assert np.all(r.lost_axes[:k_known] == 0) and np.all(r.lost_axes[k_known:] == sway_yaw)
    assert np.all(r.lost_dof[k_known:] == 1) and np.all(r.lost_dof[:k_known] == 0)
    (f,) = r.meta["faults"]
    assert f["t"] == pytest.approx(20.5) and f["failed"] == [6, 7]
    assert f["lost_dof"] == 1 and f["lost_axes"] == ["sway", "yaw"]
    assert f["released"] == ["x", "y", "psi"]  # the shipped [guidance] lost_dof = "release"
    # the reported direction is a unit wrench no healthy thrust can produce
    v = np.asarray(f["lost_directions"])
    B = model.thruster_matrix(jiaolong)[:, :6]  # T1..T6 healthy
    assert v.shape == (1, 6) and np.linalg.norm(v) == pytest.approx(1.0, abs=1e-12)
    np.testing.assert_allclose(v @ B, 0.0, atol=1e-12)
    assert np.count_nonzero(np.abs(v[0]) > 1e-12) == 2 and v[0, 1] != 0 and v[0, 5] != 0
    m = r.metrics()
    assert m["lost_dof"] == 1 and m["lost_axes"] == ("sway", "yaw")
    assert r.metrics(settle_time=10.0)["lost_axes"] == ("sway", "yaw")


def test_lost_axes_saved_and_zero_without_loss(tmp_path: object) -> None:
    from msvctl.studies.seatable import shorten

    r = simulate(shorten(load_scenario("thruster_failure"), 20.0), "dob-mpc")
    (f,) = r.meta["faults"]  # T1 alone: B keeps rank 6
    assert f["failed"] == [0] and f["lost_dof"] == 0 and f["lost_axes"] == []
    assert r.lost_axes is not None and np.all(r.lost_axes == 0)
    assert r.metrics()["lost_axes"] == () and r.metrics()["lost_dof"] == 0
    path = r.save(f"{tmp_path}/run.npz")
    with np.load(path) as z:
        np.testing.assert_array_equal(z["lost_axes"], r.lost_axes)


def test_release_guidance_holds_depth_and_attitude() -> None:
    """After the sway/yaw loss, "release" stops the law asking for x, y and psi; depth and
    attitude stay at the level of the healthy vehicle, while "track" lets the unreachable
    horizontal demand leak into them (measured over the full scenario: depth RMS after the
    failure 0.03 mm with release and priorities under the default step budget, 0.02 mm
    without it, 0.27 m with track)."""
    after = {}
    for mode in ("release", "track"):
        r = simulate(_two_thruster(120.0, guidance={"lost_dof": mode}), "dob-mpc")
        e = r.error()[:-1]
        keep = r.t_steps >= 60.5
        after[mode] = np.max(np.abs(e[keep, 2:5]), axis=0)  # z, phi, theta
        assert r.meta["faults"][0]["released"] == (["x", "y", "psi"] if mode == "release"
                                                   else [])
    # held: depth within 1 mm, pitch 1 mrad; roll 5 mrad (0.3 deg: the sway drift couples
    # into roll through M's sway-roll term, measured 2.2 mrad)
    assert np.all(after["release"] < [1e-3, 5e-3, 1e-3]), after
    assert np.all(after["track"] > 3 * after["release"]), after


def test_guidance_table_is_validated() -> None:
    sc = load_scenario("realistic_dive")
    assert sc.guidance == "track"
    with pytest.raises(ConfigError, match=r"guidance\.lost_dof"):
        scenario_replace(sc, guidance={"lost_dof": "drop"})
    with pytest.raises(ConfigError, match=r"guidance\.mode"):
        scenario_replace(sc, guidance={"mode": "release"})


def test_released_axes_map_body_axes_to_the_pose() -> None:
    from msvctl.scenario.sea import released_axes

    assert released_axes(["sway", "yaw"]) == (0, 1, 5)
    assert released_axes(["heave", "pitch"]) == (2, 4)
    assert released_axes(["surge"]) == (0, 1) and released_axes([]) == ()
    with pytest.raises(ValueError, match="lost_axes"):
        released_axes(["x"])


def test_shorten_moves_the_mid_run_events() -> None:
    from msvctl.studies.seatable import shorten

    cur = shorten(load_scenario("current_step"), 56.0)
    assert cur.duration == 56.0 and cur.current is not None
    assert cur.current.step_time == pytest.approx(28.0)
    from legacy_scenarios import sensor_dropouts

    drop = shorten(sensor_dropouts(), 112.0)
    assert drop.sensors is not None
    windows = drop.sensors.dropouts[0].windows
    assert windows[0] == pytest.approx((20.0, 20.5))  # 100 s of 560 -> 20 s, length kept
    with pytest.raises(ValueError, match="duration"):
        shorten(drop, 0.0)
    nav = shorten(load_scenario("dropouts"), 112.0).nav_sensors  # the navigator's windows
    assert nav is not None and nav.usbl is not None and nav.dvl is not None
    assert nav.usbl.frozen[0] == pytest.approx((40.0, 45.0))
    assert nav.dvl.lock_loss[1] == pytest.approx((60.0, 62.0))
