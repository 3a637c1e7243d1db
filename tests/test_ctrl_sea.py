"""The controller on real sensors (issue 8), through the Python binding: re-prime after a
drop-out, the pitch limit, the order-2 observer and the measurement pre-filters.

Noise statistics are checked against the analytic variance of the filters for white input:
a first-order section x_k = p x_{k-1} + (1 - p) u_k passes the variance (1 - p) / (1 + p);
two identical sections in cascade pass (1 - p)^4 (1 + p^2) / (1 - p^2)^3 (the sum of the
squared impulse response (1 - p)^2 (k + 1) p^k).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import msvctl
from msvctl.control.controller import controller_defaults
from msvctl.errors import ConfigError
from msvctl.model.plant import Plant
from msvctl.scenario.scenario import load_scenario, scenario_replace

PAPER = load_scenario("paper")
VEHICLE = PAPER.nominal_vehicle()
DEG = math.pi / 180.0


# ------------------------------------------------------------------ drop-out / re-prime


def _paper_loop(
    lam: float, gap: range, mode: str, n_steps: int
) -> tuple[np.ndarray, np.ndarray]:
    """DOB-MPC on the letter's scenario (10 % heavier plant, harmonic disturbance) with the
    samples in ``gap`` lost. mode "nan": the sensors deliver NaN (the step fails, zero
    thrust); "skip": no step, Controller.skip(), zero thrust; "silent": no step and no
    skip() (zero thrust) - the observer then differences across the gap with the pre-gap
    wrench, which is what a failed step did before the re-prime fix.
    Returns W_hat per sample (NaN where no estimate) and the plant's true W."""
    sc = PAPER
    ctrl = msvctl.Controller(VEHICLE, "dob-mpc", dt=sc.dt, Tp=2.0, observer_bandwidth=lam)
    plant = Plant(sc.plant_vehicle(VEHICLE), VEHICLE)
    dt, n_sub = sc.dt, sc.plant_substeps
    h = dt / n_sub
    ref = sc.reference()
    er, edr, eddr = ref.evaluate(np.arange(n_steps + 1) * dt)
    d = np.ascontiguousarray(
        sc.disturbance().evaluate(np.arange(2 * n_sub * n_steps + 1) * (h / 2.0))
    )
    eta, nu = sc.initial_state(ref)
    n = VEHICLE.n_thrusters
    w_hat = np.full((n_steps, 6), np.nan)
    w_true = np.zeros((n_steps, 6))
    _, w_now = plant.accel(eta, nu, np.zeros(n), d[0])
    for k in range(n_steps):
        w_true[k] = w_now
        thrust = np.zeros(n)
        if k in gap and mode != "nan":
            if mode == "skip":
                ctrl.skip()
        else:
            nu_meas = np.full(6, np.nan) if k in gap else nu
            try:
                out = ctrl.step(eta, nu_meas, er[k], edr[k], eddr[k])
                thrust, w_hat[k] = out.thrust, out.w_hat
            except msvctl.ControllerError as err:
                assert k in gap and err.status_name == "MSV_E_NONFINITE"
        stages = d[2 * n_sub * k : 2 * n_sub * (k + 1) + 1]
        eta, nu, w_now, _ = plant.step(eta, nu, thrust, stages, h)
    return w_hat, w_true


# The gap: 3 samples (150 ms) at t = 10 s, after the start-up transient (settle_time).
# The comparison window: 2 s from the first good sample.
K0, GAP, WINDOW = 200, 3, 40


@pytest.mark.parametrize("lam", [70.0, 2.0])
@pytest.mark.parametrize("mode", ["nan", "skip"])
def test_dropout_reprime_w_hat_within_5_percent(lam: float, mode: str) -> None:
    """From the first good sample after a drop-out, W_hat is within 5 % of |W| of the run
    without the drop-out (the issue's requirement), at Lambda = 70 and 2 1/s.

    Why 5 % can be asked for: at the first good sample the estimate is held, so it equals
    the no-drop-out run's W_hat at the last sample before the gap *exactly* (same history);
    the difference is then that run's change of W_hat over the gap, bounded by
    (GAP + 1) h sup|dW/dt|. The letter's disturbance changes by at most
    sum_i w_i |A_i| ~ 0.5 kN/s per axis, about 0.1 kN over 0.2 s, against |W| ~ 24 kN
    (0.4 %); the 10 % model error in W moves with the vehicle's acceleration, which the
    150 ms of zero thrust and the recovery change by a few per cent of M nu_dot. Measured:
    at most 1.9 % (Lambda 70) and 1.4 % (Lambda 2) over the window; before the fix the
    first good sample was off by 310 % and 30 % (see the "silent" test below).
    """
    n_steps = K0 + GAP + WINDOW
    gap = range(K0, K0 + GAP)
    w_ref, w_true = _paper_loop(lam, range(0), mode, n_steps)
    w_gap, _ = _paper_loop(lam, gap, mode, n_steps)
    first = K0 + GAP
    # held: bit for bit the estimate of the last sample before the gap
    assert w_gap[first].tobytes() == w_ref[K0 - 1].tobytes()
    win = slice(first, first + WINDOW)
    err = np.linalg.norm(w_gap[win] - w_ref[win], axis=1)
    mag = np.linalg.norm(w_true[win], axis=1)
    assert np.max(err / mag) < 0.05, np.max(err / mag)


@pytest.mark.parametrize("lam", [70.0, 2.0])
def test_dropout_without_reprime_fails_the_criterion(lam: float) -> None:
    """The criterion above can fail: the same gap with no skip() (the observer differences
    nu over 4 samples divided by one h, with the pre-gap wrench: the old behaviour of a
    failed step) is off by far more than 5 % at the first good sample."""
    n_steps = K0 + GAP + 2
    w_ref, w_true = _paper_loop(lam, range(0), "silent", n_steps)
    w_gap, _ = _paper_loop(lam, range(K0, K0 + GAP), "silent", n_steps)
    first = K0 + GAP
    rel = np.linalg.norm(w_gap[first] - w_ref[first]) / np.linalg.norm(w_true[first])
    assert rel > 0.2, rel


def test_failed_step_marks_reprime_only() -> None:
    """The documented contract: zero thrust, status, state untouched but the flag."""
    ctrl = msvctl.Controller(VEHICLE)
    z = np.zeros(6)
    for _ in range(3):
        ctrl.step(z + 0.1, z + 0.05, z, z, z)
    assert ctrl.cdata.reprime == 0
    before = ctrl.state_bytes()
    with pytest.raises(msvctl.ControllerError, match="MSV_E_NONFINITE") as ei:
        ctrl.step(z, np.full(6, np.nan), z, z, z)
    assert np.all(ei.value.output.thrust == 0.0)  # type: ignore[attr-defined]
    assert ctrl.cdata.reprime == 1
    off = ctrl.backend.ffi.offsetof("msv_ctrl", "reprime")
    size = ctrl.backend.ffi.sizeof("int")
    after = ctrl.state_bytes()
    assert after[:off] == before[:off] and after[off + size :] == before[off + size :]


# ------------------------------------------------------------------ pitch limit


def test_pitch_89_9_deg_refused_just_inside_accepted() -> None:
    ctrl = msvctl.Controller(VEHICLE)
    limit = controller_defaults()["pitch_limit"]
    assert limit == pytest.approx(80.0 * DEG, rel=1e-15)
    z = np.zeros(6)
    eta = np.array([0, 0, 0, 0, 89.9 * DEG, 0])
    with pytest.raises(msvctl.ControllerError, match="MSV_E_PITCH") as ei:
        ctrl.step(eta, z, eta, z, z)
    assert np.all(ei.value.output.thrust == 0.0)  # type: ignore[attr-defined]
    eta[4] = limit * (1.0 - 1e-9)
    ctrl.step(eta, z, eta, z, z)
    eta[4] = -limit * (1.0 - 1e-9)
    ctrl.step(eta, z, eta, z, z)


def test_pitch_limit_kwarg_and_validation() -> None:
    z = np.zeros(6)
    eta = np.array([0, 0, 0, 0, 50.0 * DEG, 0])
    msvctl.Controller(VEHICLE).step(eta, z, eta, z, z)
    with pytest.raises(msvctl.ControllerError, match="MSV_E_PITCH"):
        msvctl.Controller(VEHICLE, pitch_limit=45.0 * DEG).step(eta, z, eta, z, z)
    for bad in (0.0, -0.1, math.pi / 2.0 + 1e-6):
        with pytest.raises(msvctl.ControllerError, match="MSV_E_PARAM"):
            msvctl.Controller(VEHICLE, pitch_limit=bad)
    with pytest.raises(msvctl.ControllerError, match="MSV_E_NONFINITE"):
        msvctl.Controller(VEHICLE, pitch_limit=math.nan)


def test_status_table_covers_pitch_nav_and_no_thrust() -> None:
    lib = msvctl.Controller(VEHICLE).backend.lib
    last = lib.MSV_STATUS_COUNT - 1
    assert lib.MSV_E_PITCH + 2 == lib.MSV_E_NAV + 1 == lib.MSV_E_NO_THRUST == 17
    assert (lib.MSV_E_POSITION, lib.MSV_E_ANGLE, lib.MSV_E_THRUST, lib.MSV_E_ABI,
            lib.MSV_E_CORRUPT) == (18, 19, 20, 21, last)
    ffi = msvctl.Controller(VEHICLE).backend.ffi
    assert b"pitch_limit" in ffi.string(lib.msv_status_str(lib.MSV_E_PITCH))
    assert b"invalid_std" in ffi.string(lib.msv_status_str(lib.MSV_E_NAV))
    assert b"no healthy thruster" in ffi.string(lib.msv_status_str(lib.MSV_E_NO_THRUST))


def test_scenario_controller_keys_default_to_c() -> None:
    cs = PAPER.controller
    d = controller_defaults()
    assert cs.pitch_limit == d["pitch_limit"]
    assert cs.observer_order == 1 == d["observer_order"]
    assert cs.pose_filter_gain == d["pose_filter_gain"] == (0.0,) * 6
    assert cs.velocity_filter_bandwidth == d["velocity_filter_bandwidth"] == (0.0,) * 6
    sc = scenario_replace(
        PAPER,
        **{
            "controller.pitch_limit": 1.0,
            "controller.observer_order": 2,
            "controller.pose_filter_gain": 0.5,
            "controller.velocity_filter_bandwidth": [1, 2, 3, 4, 5, 6],
        },
    )
    assert sc.controller.pitch_limit == 1.0 and sc.controller.observer_order == 2
    assert sc.controller.pose_filter_gain == (0.5,) * 6
    assert sc.controller.velocity_filter_bandwidth == (1.0, 2.0, 3.0, 4.0, 5.0, 6.0)
    for key, value in (
        ("pitch_limit", 2.0),
        ("pitch_limit", 0.0),
        ("observer_order", 3),
        ("pose_filter_gain", -1.0),
        ("velocity_filter_bandwidth", [1.0, 2.0]),
    ):
        with pytest.raises(ConfigError, match=f"controller.{key}"):
            scenario_replace(PAPER, **{f"controller.{key}": value})


# ------------------------------------------------------------------ observer order 2


def _ndob_white(order: int, lam: float, h: float, n: int, seed: int) -> np.ndarray:
    """The C observer driven by a white residual r_k = u_k (nu = n = 0, tau = -u)."""
    be = msvctl.Controller(VEHICLE).backend
    ffi, lib = be.ffi, be.lib
    o = ffi.new("msv_ndob *")
    bw = ffi.new("msv_real[6]", [lam] * 6)
    assert lib.msv_ndob_init_order(o, bw, h, order) == 0
    M = ffi.new("msv_real[6][6]", np.eye(6).tolist())
    z = ffi.new("msv_real[6]")
    tau = ffi.new("msv_real[6]")
    w = ffi.new("msv_real[6]")
    u = np.random.default_rng(seed).standard_normal((n, 6))
    out = np.empty((n, 6))
    assert lib.msv_ndob_commit(o, M, z, z, tau) == 0
    for k in range(n):
        for j in range(6):
            tau[j] = -u[k, j]
        assert lib.msv_ndob_commit(o, M, z, z, tau) == 0
        assert lib.msv_ndob_estimate(o, M, z, w) == 0
        out[k] = list(w)
    return out


def _var_first(p: float) -> float:
    return (1.0 - p) / (1.0 + p)


def _var_second(p: float) -> float:
    return (1.0 - p) ** 4 * (1.0 + p * p) / (1.0 - p * p) ** 3


@pytest.mark.parametrize(("order", "var"), [(1, _var_first), (2, _var_second)])
def test_observer_noise_variance(order: int, var) -> None:  # type: ignore[no-untyped-def]
    """White residual of unit variance: W_hat's variance is the analytic one. 6 axes x
    20000 samples; the estimator's relative standard deviation for an AR(1) process with pole
    p is about sqrt(2 (1 + p^2) / ((1 - p^2) N)) = 1.3 % for p = 0.905, N = 6 x 19800 (about
    twice that for the cascade, whose correlation is longer); 6 % is > 2 sigma of the
    cascade's and > 4 sigma of the single section's."""
    lam, h = 2.0, 0.05
    p = math.exp(-lam * h)
    w = _ndob_white(order, lam, h, 20000, seed=order)[200:]  # after the start transient
    got = float(np.var(w))
    assert got == pytest.approx(var(p), rel=0.06)
    if order == 2:  # white residual: half the variance of order 1 at the same pole
        assert var(p) == pytest.approx(_var_first(p) / 2.0, rel=0.01)


def test_order2_constant_disturbance_no_bias() -> None:
    """Closed loop, plant = nominal, constant W: both orders converge to W (Lemma 1)."""
    W = np.array([800.0, -500.0, 1200.0, 60.0, -90.0, 150.0])
    for order in (1, 2):
        ctrl = msvctl.Controller(VEHICLE, dt=0.05, observer_bandwidth=5.0, observer_order=order)
        plant = Plant(VEHICLE, VEHICLE)
        eta, nu, z = np.zeros(6), np.zeros(6), np.zeros(6)
        d = np.tile(W, (21, 1))
        for _ in range(600):
            out = ctrl.step(eta, nu, z, z, z)
            eta, nu, _, _ = plant.step(eta, nu, out.thrust, d, 0.005)
        np.testing.assert_allclose(out.w_hat, W, rtol=1e-6, atol=1e-6 * np.max(np.abs(W)))
        np.testing.assert_allclose(eta, 0.0, atol=1e-6)


# ------------------------------------------------------------------ pre-filters


def _filter_run(ctrl: msvctl.Controller, eta_true: np.ndarray, noise_eta: np.ndarray,
                noise_nu: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    z = np.zeros(6)
    n = noise_eta.shape[0]
    eu, nuu = np.empty((n, 6)), np.empty((n, 6))
    for k in range(n):
        out = ctrl.step(eta_true + noise_eta[k], noise_nu[k], eta_true, z, z)
        eu[k], nuu[k] = out.eta_used, out.nu_used
    return eu, nuu


def test_pose_and_velocity_filter_noise_variance() -> None:
    """At rest: white pose noise through the complementary filter (nu = 0 exactly) is a
    first-order section with pole p = exp(-K_c h); velocity noise through the low-pass
    with pole exp(-bw h). Tolerance as in test_observer_noise_variance (p = 0.905, 0.78)."""
    h, kc, bw, n = 0.05, 2.0, 5.0, 20000
    rng = np.random.default_rng(7)
    sig_eta = np.array([0.05, 0.05, 0.01, 0.002, 0.002, 0.002])  # m, m, m, rad
    eta0 = np.array([1.0, -2.0, 50.0, 0.05, -0.03, 1.0])
    ctrl = msvctl.Controller(VEHICLE, dt=h, pose_filter_gain=kc, thrust_limits=True)
    eu, _ = _filter_run(ctrl, eta0, rng.standard_normal((n, 6)) * sig_eta, np.zeros((n, 6)))
    ratio = np.var(eu[200:] - eta0, axis=0) / sig_eta**2
    np.testing.assert_allclose(ratio, _var_first(math.exp(-kc * h)), rtol=0.06)
    sig_nu = np.array([0.01, 0.01, 0.01, 0.1 * DEG, 0.1 * DEG, 0.1 * DEG])
    ctrl = msvctl.Controller(VEHICLE, dt=h, velocity_filter_bandwidth=bw, thrust_limits=True)
    _, nuu = _filter_run(ctrl, eta0, np.zeros((n, 6)), rng.standard_normal((n, 6)) * sig_nu)
    ratio = np.var(nuu[200:], axis=0) / sig_nu**2
    np.testing.assert_allclose(ratio, _var_first(math.exp(-bw * h)), rtol=0.06)


def test_filters_off_by_default_bit_identical() -> None:
    """0 = off: the defaults use the measurement as it is (eta_used == eta, bit for bit)."""
    rng = np.random.default_rng(3)
    ctrl = msvctl.Controller(VEHICLE)
    z = np.zeros(6)
    for _ in range(5):
        eta, nu = rng.normal(0, 0.3, 6), rng.normal(0, 0.2, 6)
        out = ctrl.step(eta, nu, z, z, z)
        assert out.eta_used.tobytes() == eta.tobytes()
        assert out.nu_used.tobytes() == nu.tobytes()


def test_filter_kwarg_validation() -> None:
    with pytest.raises(msvctl.ControllerError, match="MSV_E_PARAM"):
        msvctl.Controller(VEHICLE, pose_filter_gain=-1.0)
    with pytest.raises(msvctl.ControllerError, match="MSV_E_PARAM"):
        msvctl.Controller(VEHICLE, velocity_filter_bandwidth=[1, 1, 1, 1, 1, -1])
    with pytest.raises(ValueError, match="pose_filter_gain"):
        msvctl.Controller(VEHICLE, pose_filter_gain=[1.0, 2.0])
    with pytest.raises(ValueError, match="observer_order"):
        msvctl.Controller(VEHICLE, observer_order=3)
