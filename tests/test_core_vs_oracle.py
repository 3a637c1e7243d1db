"""The C core against the independent numpy oracle (tests/oracle.py), double and float builds.

Agreement is norm-wise relative: max|C - oracle| <= rtol * max(|oracle|, floor). The double
build must agree to 1e-12 (a few hundred ulps of the 6x6 products involved); the float build
to 1e-4 (float epsilon 1.2e-7 times the condition of the computations, ~1e2 at most here).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import msvctl
import oracle
from msvctl import model

RTOL = {"double": 1e-12, "float": 1e-4}
PRECISIONS = ["double", "float"]


def close(got: np.ndarray, want: np.ndarray, precision: str, floor: float = 1.0) -> None:
    scale = max(float(np.max(np.abs(want))), floor)
    err = float(np.max(np.abs(np.asarray(got) - want)))
    assert err <= RTOL[precision] * scale, f"max error {err:.3e} vs scale {scale:.3e}"


@pytest.fixture(scope="module")
def veh() -> msvctl.Vehicle:
    return msvctl.load_vehicle("jiaolong")


@pytest.fixture(scope="module")
def odd_vehicle(veh: msvctl.Vehicle) -> msvctl.Vehicle:
    """jiaolong with every restoring term non-zero (W != B, r_g and r_b off-axis)."""
    return dataclasses.replace(
        veh,
        r_g=np.array([0.05, -0.03, 0.15]),
        r_b=np.array([-0.02, 0.04, -0.01]),
        buoyancy=veh.weight * 0.97,
    )


def random_state(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    eta = np.concatenate([rng.uniform(-50, 50, 3), rng.uniform(-1.2, 1.2, 3)])
    nu = np.concatenate([rng.uniform(-2, 2, 3), rng.uniform(-0.5, 0.5, 3)])
    return eta, nu


@pytest.mark.parametrize("precision", PRECISIONS)
def test_model_terms(precision: str, veh: msvctl.Vehicle, odd_vehicle: msvctl.Vehicle) -> None:
    rng = np.random.default_rng(7)
    for v in (veh, odd_vehicle):
        M = oracle.mass_matrix(v)
        close(model.mass_matrix(v, precision), M, precision)
        close(model.thruster_matrix(v, precision), oracle.thruster_matrix(v), precision)
        for _ in range(50):
            eta, nu = random_state(rng)
            close(model.J(eta, precision), oracle.J(eta), precision)
            close(model.J_inv(eta, precision), oracle.J_inv(eta), precision)
            close(model.J_dot(eta, nu, precision), oracle.J_dot(eta, nu), precision)
            close(model.coriolis(v, nu, precision), oracle.coriolis(M, nu), precision)
            close(model.damping(v, nu, precision), oracle.damping(v, nu), precision)
            close(model.restoring(v, eta, precision), oracle.restoring(v, eta), precision)
            close(model.residual(v, eta, nu, precision), oracle.residual(v, M, eta, nu), precision)


@pytest.mark.parametrize("precision", PRECISIONS)
def test_mpc_gains(precision: str) -> None:
    k0, k1 = msvctl.mpc_gains(2.0, precision=precision)
    assert k0 == pytest.approx(10.0 / 12.0, rel=RTOL[precision])
    assert k1 == pytest.approx(1.25, rel=RTOL[precision])
    for tp in (0.1, 0.7, 3.0, 40.0):
        want = oracle.mpc_gains(tp)
        got = msvctl.mpc_gains(tp, precision=precision)
        close(np.array(got), np.array(want), precision, floor=0.0)


@pytest.mark.parametrize("precision", PRECISIONS)
def test_first_step_is_the_law_with_zero_estimate(precision: str, veh: msvctl.Vehicle) -> None:
    """DOB-MPC at the first call (W_hat = 0): T = B^+ (M J^-1 (a - J_dot nu) + C nu + D nu + G)."""
    rng = np.random.default_rng(11)
    M = oracle.mass_matrix(veh)
    Bp = oracle.weighted_pinv(oracle.thruster_matrix(veh))
    k0, k1 = oracle.mpc_gains(2.0)
    for _ in range(30):
        ctrl = msvctl.Controller(veh, "dob-mpc", dt=0.05, Tp=2.0, precision=precision)
        eta, nu = random_state(rng)
        eta_r = eta + rng.normal(0, 0.5, 6) * np.array([1, 1, 1, 0.2, 0.2, 0.2])
        deta_r, dd_r = rng.normal(0, 1, 6), rng.normal(0, 0.2, 6)
        out = ctrl.step(eta, nu, eta_r, deta_r, dd_r)
        tau = oracle.dob_mpc_tau(veh, M, eta, nu, eta_r, deta_r, dd_r, k0, k1, np.zeros(6))
        close(out.tau, tau, precision)
        close(out.thrust, Bp @ tau, precision)
        close(out.tau_achieved, tau, precision)
        assert np.all(out.w_hat == 0.0)


@pytest.mark.parametrize("precision", PRECISIONS)
@pytest.mark.parametrize("kind", ["dob-mpc", "dob-smc", "i-mpc"])
def test_sequence_against_oracle(precision: str, kind: str, odd_vehicle: msvctl.Vehicle) -> None:
    """A run of random samples: observer update, laws and integral agree step by step."""
    veh = odd_vehicle
    rng = np.random.default_rng({"dob-mpc": 1, "dob-smc": 2, "i-mpc": 3}[kind])
    h, bw = 0.05, np.array([70.0, 50.0, 30.0, 20.0, 10.0, 5.0])
    c_s, k_s, layer, k_i = 5.0, 0.5, (0.2 if kind == "dob-smc" else 0.0), 50.0
    ctrl = msvctl.Controller(
        veh, kind, dt=h, Tp=2.0, observer_bandwidth=bw, c_s=c_s, k_s=k_s,
        boundary_layer=layer, k_i=k_i, integral_limit=1e6, precision=precision,
    )
    M, B = oracle.mass_matrix(veh), oracle.thruster_matrix(veh)
    Bp = oracle.weighted_pinv(B)
    k0, k1 = oracle.mpc_gains(2.0)
    ndob = oracle.OracleNDOB(bw, h)
    integral = np.zeros(6)
    n_prev = tau_prev = np.zeros(6)
    eta, nu = random_state(rng)
    for _ in range(40):
        eta = eta + rng.normal(0, 0.05, 6)
        nu = nu + rng.normal(0, 0.05, 6)
        eta_r = eta + rng.normal(0, 0.2, 6) * np.array([1, 1, 1, 0.3, 0.3, 0.3])
        deta_r, dd_r = rng.normal(0, 0.5, 6), rng.normal(0, 0.1, 6)
        out = ctrl.step(eta, nu, eta_r, deta_r, dd_r)
        if kind == "i-mpc":
            integral = integral + (eta - eta_r) * h
            tau = oracle.impc_tau(veh, M, eta, nu, eta_r, deta_r, dd_r, k0, k1, k_i, integral)
        else:
            w_hat = ndob.step(M, nu, n_prev, tau_prev)
            close(out.w_hat, w_hat, precision)
            if kind == "dob-mpc":
                tau = oracle.dob_mpc_tau(veh, M, eta, nu, eta_r, deta_r, dd_r, k0, k1, w_hat)
            else:
                tau = oracle.smc_tau(veh, M, eta, nu, eta_r, deta_r, dd_r, c_s, k_s, w_hat, layer)
        close(out.tau, tau, precision)
        close(out.thrust, Bp @ tau, precision)
        # the observer is driven with the thrust the controller applied (here: its output)
        n_prev, tau_prev = oracle.residual(veh, M, eta, nu), B @ out.thrust
