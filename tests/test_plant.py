"""The C RK4 plant against scipy's solve_ivp, and the lumped-disturbance identity."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import msvctl
import oracle
from msvctl.scenario.disturbances import Harmonic


@pytest.fixture(scope="module")
def vehicles() -> tuple[msvctl.Vehicle, msvctl.Vehicle]:
    nominal = msvctl.load_vehicle("jiaolong")
    truth = nominal.perturbed({"mass": 1.1, "added_mass": 1.1, "damping": 1.1, "restoring": 1.1})
    return truth, nominal


def oracle_rhs(truth: msvctl.Vehicle, thrust: np.ndarray, dist: Harmonic):  # type: ignore[no-untyped-def]
    M = oracle.mass_matrix(truth)
    B = oracle.thruster_matrix(truth)

    def f(t: float, x: np.ndarray) -> np.ndarray:
        eta, nu = x[:6], x[6:]
        rhs = B @ thrust + dist.evaluate(t) - oracle.residual(truth, M, eta, nu)
        return np.concatenate([oracle.J(eta) @ nu, np.linalg.solve(M, rhs)])

    return f


def test_rk4_matches_solve_ivp(vehicles: tuple[msvctl.Vehicle, msvctl.Vehicle]) -> None:
    """100 s, thrust piecewise constant (1 s holds), harmonic disturbance: within 1e-6 m."""
    truth, nominal = vehicles
    rng = np.random.default_rng(3)
    dist = Harmonic(
        cos_amplitudes=rng.uniform(-300, 300, (3, 6)),
        sin_amplitudes=rng.uniform(-300, 300, (3, 6)),
        omegas=np.array([0.37, 0.19, 0.22]),
        phases=np.array([0.5, 2.0, 4.0]),
    )
    # a constant wrench: surge ahead while turning, the perturbed plant's weight surplus held
    B = oracle.thruster_matrix(nominal)
    wrench = np.array([2000.0, 0.0, truth.buoyancy - truth.weight, 0.0, 0.0, 800.0])
    trim = oracle.weighted_pinv(B) @ wrench
    plant = msvctl.Plant(truth, nominal)
    hold, n_sub = 1.0, 200
    h = hold / n_sub
    eta, nu = np.zeros(6), np.zeros(6)
    x = np.zeros(12)
    for k in range(100):
        thrust = trim + rng.uniform(-150, 150, truth.n_thrusters)
        t_stages = k * hold + np.arange(2 * n_sub + 1) * (h / 2)
        eta, nu, _, _ = plant.step(eta, nu, thrust, dist.evaluate(t_stages), h)
        sol = solve_ivp(
            oracle_rhs(truth, thrust, dist), (k * hold, (k + 1) * hold), x,
            method="DOP853", rtol=1e-9, atol=1e-12,
        )
        x = sol.y[:, -1]
    assert np.max(np.abs(x[:3])) > 10.0 and abs(x[5]) > 0.5, "the test must move the vehicle"
    print(f"RK4 vs solve_ivp after 100 s: {np.max(np.abs(eta[:3] - x[:3])):.2e} m, pose {x[:3]}")
    assert np.max(np.abs(eta[:3] - x[:3])) <= 1e-6
    assert np.max(np.abs(eta[3:] - x[3:6])) <= 1e-6
    assert np.max(np.abs(nu - x[6:])) <= 1e-6


def test_lumped_disturbance_identity(vehicles: tuple[msvctl.Vehicle, msvctl.Vehicle]) -> None:
    """M_n nu_dot = -n_n + B_n T + W with the plant's true nu_dot and W (letter eq. 2)."""
    truth, nominal = vehicles
    plant = msvctl.Plant(truth, nominal)
    rng = np.random.default_rng(5)
    Mn, Bn = oracle.mass_matrix(nominal), oracle.thruster_matrix(nominal)
    for _ in range(50):
        eta = np.concatenate([rng.uniform(-20, 20, 3), rng.uniform(-0.8, 0.8, 3)])
        nu = np.concatenate([rng.uniform(-1.5, 1.5, 3), rng.uniform(-0.3, 0.3, 3)])
        thrust = rng.uniform(-3000, 3000, truth.n_thrusters)
        d = rng.uniform(-1000, 1000, 6)
        nu_dot, w = plant.accel(eta, nu, thrust, d)
        lhs = Mn @ nu_dot
        rhs = -oracle.residual(nominal, Mn, eta, nu) + Bn @ thrust + w
        scale = max(np.max(np.abs(Bn @ thrust)), np.max(np.abs(w)), np.max(np.abs(lhs)))
        assert np.max(np.abs(lhs - rhs)) <= 1e-9 * scale
        # and the step's reported pair satisfies it at the end state too
        d_st = np.tile(d, (3, 1))
        eta2, nu2, w2, acc2 = plant.step(eta, nu, thrust, d_st, 0.005)
        rhs2 = -oracle.residual(nominal, Mn, eta2, nu2) + Bn @ thrust + w2
        assert np.max(np.abs(Mn @ acc2 - rhs2)) <= 1e-9 * scale


def test_plant_rejects_bad_input(vehicles: tuple[msvctl.Vehicle, msvctl.Vehicle]) -> None:
    truth, nominal = vehicles
    plant = msvctl.Plant(truth, nominal)
    d = np.zeros((3, 6))
    with pytest.raises(msvctl.ControllerError, match="MSV_E_NONFINITE"):
        plant.step(np.full(6, np.nan), np.zeros(6), np.zeros(8), d, 0.005)
    with pytest.raises(msvctl.ControllerError, match="MSV_E_DT"):
        plant.step(np.zeros(6), np.zeros(6), np.zeros(8), d, 0.0)
    with pytest.raises(ValueError, match="d_stages"):
        plant.step(np.zeros(6), np.zeros(6), np.zeros(8), np.zeros((2, 6)), 0.005)
    with pytest.raises(msvctl.ControllerError, match="MSV_E_GIMBAL"):
        plant.step(np.array([0, 0, 0, 0, np.pi / 2, 0]), np.zeros(6), np.zeros(8), d, 0.005)
