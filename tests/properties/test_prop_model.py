"""Properties of the C model functions (msvctl.model) against the maths and tests/oracle.py."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from prop_harness import (
    VEHICLE,
    batch_J_nu,
    batch_law0,
    batch_residual,
    n_examples,
    uncertainty_scales,
    vectors6,
)

import msvctl
import oracle
from msvctl import model

EPS = np.finfo(np.float64).eps

# attitudes away from the Euler singularity (|theta| <= 80 deg), any heading
poses = st.tuples(vectors6(-50.0, 50.0), st.floats(-np.pi, np.pi), st.floats(-1.4, 1.4),
                  st.floats(-np.pi, np.pi)).map(
    lambda a: np.concatenate([a[0][:3], [a[1], a[2], a[3]]])
)
velocities = st.tuples(vectors6(-3.0, 3.0), vectors6(-0.5, 0.5)).map(
    lambda a: np.concatenate([a[0][:3], a[1][3:]])
)
vehicles = uncertainty_scales(30.0).map(VEHICLE.perturbed)


@settings(max_examples=n_examples(100))
@given(veh=vehicles, nu=velocities)
def test_coriolis_is_power_free(veh: msvctl.Vehicle, nu: np.ndarray) -> None:
    """nu' C(nu) nu = 0 (skew-symmetric parametrisation), to round-off of |C nu| |nu|."""
    C = model.coriolis(veh, nu)
    scale = np.abs(C).sum() * np.abs(nu).max() ** 2 + 1e-300
    assert abs(nu @ C @ nu) <= 64 * EPS * scale
    # and C is skew-symmetric itself for this parametrisation
    np.testing.assert_allclose(C, -C.T, rtol=0, atol=64 * EPS * np.abs(C).max())


@settings(max_examples=n_examples(50))
@given(veh=vehicles)
def test_mass_matrix_spd(veh: msvctl.Vehicle) -> None:
    """M = M_RB + M_A is symmetric positive definite and equals the oracle's CG transform."""
    M = model.mass_matrix(veh)
    np.testing.assert_allclose(M, M.T, rtol=0, atol=8 * EPS * np.abs(M).max())
    np.linalg.cholesky(M)
    np.testing.assert_allclose(M, oracle.mass_matrix(veh), rtol=1e-12, atol=1e-9)


@settings(max_examples=n_examples(100))
@given(veh=vehicles, nu=velocities)
def test_damping_dissipative(veh: msvctl.Vehicle, nu: np.ndarray) -> None:
    """nu' D(nu) nu >= 0."""
    D = model.damping(veh, nu)
    assert nu @ D @ nu >= 0.0
    np.testing.assert_allclose(D, oracle.damping(veh, nu), rtol=1e-14, atol=0)


@settings(max_examples=n_examples(100))
@given(eta=poses)
def test_J_inverse(eta: np.ndarray) -> None:
    """J^-1 J = I for the C J and J^-1."""
    JiJ = model.J_inv(eta) @ model.J(eta)
    cond = np.linalg.cond(model.J(eta))
    np.testing.assert_allclose(JiJ, np.eye(6), rtol=0, atol=32 * EPS * cond)


@settings(max_examples=n_examples(100))
@given(eta=poses, nu=velocities)
def test_J_dot_finite_difference(eta: np.ndarray, nu: np.ndarray) -> None:
    """J_dot(eta, nu) = d/ds J(eta + s J nu) at s = 0 (central difference, O(s^2) error)."""
    eta_dot = model.J(eta) @ nu
    s = 1e-5
    fd = (model.J(eta + s * eta_dot) - model.J(eta - s * eta_dot)) / (2 * s)
    Jd = model.J_dot(eta, nu)
    # truncation s^2/6 |J'''| + round-off eps |J| / s; |J| and its derivatives grow like
    # 1/cos(theta)^k
    c = np.cos(eta[4])
    tol = (s**2 * (1 + np.abs(eta_dot).max()) ** 3 + 10 * EPS / s) * 50 / c**4
    np.testing.assert_allclose(Jd, fd, rtol=0, atol=tol)


@settings(max_examples=n_examples(100))
@given(veh=vehicles, eta=poses, nu=velocities)
def test_residual_is_C_plus_D_plus_g(veh: msvctl.Vehicle, eta: np.ndarray, nu: np.ndarray) -> None:
    """n(eta, nu) = C(nu) nu + D(nu) nu + g(eta), as the parts and as the oracle compute it."""
    n = model.residual(veh, eta, nu)
    parts = model.coriolis(veh, nu) @ nu + model.damping(veh, nu) @ nu + model.restoring(veh, eta)
    M = oracle.mass_matrix(veh)
    ref = oracle.residual(veh, M, eta, nu)
    scale = np.abs(model.coriolis(veh, nu) @ nu).max() + np.abs(parts).max() + 1.0
    np.testing.assert_allclose(n, parts, rtol=0, atol=1e-12 * scale)
    np.testing.assert_allclose(n, ref, rtol=0, atol=1e-11 * scale)
    # the batch model used to measure the property suite's bounds agrees with the oracle
    np.testing.assert_allclose(batch_residual(veh, M, eta[None], nu[None])[0], ref,
                               rtol=0, atol=1e-11 * scale)
    np.testing.assert_allclose(batch_J_nu(eta[None], nu[None])[0], oracle.J(eta) @ nu,
                               rtol=0, atol=1e-12 * (1 + np.abs(nu).max()) / np.cos(eta[4]) ** 2)


@settings(max_examples=n_examples(50))
@given(eta=poses, nu=velocities, eta_r=poses, v_r=vectors6(-1, 1), a_r=vectors6(-1, 1))
def test_batch_law_matches_oracle(eta, nu, eta_r, v_r, a_r) -> None:  # type: ignore[no-untyped-def]
    """The harness's tau_0 is the oracle's DOB-MPC law with W_hat = 0 (for the hold bound)."""
    eta_r = eta.copy()  # errors small as in tracking (no angle wrap ambiguity)
    eta_r[:3] += 0.5
    M = oracle.mass_matrix(VEHICLE)
    k0, k1 = oracle.mpc_gains(2.0)
    ref = oracle.dob_mpc_tau(VEHICLE, M, eta, nu, eta_r, v_r, a_r, k0, k1, np.zeros(6))
    got = batch_law0(VEHICLE, M, k0, k1, eta[None], nu[None], eta_r[None], v_r[None], a_r[None])
    np.testing.assert_allclose(got[0], ref, rtol=1e-10, atol=1e-8 * (1 + np.abs(ref).max()))


@settings(max_examples=n_examples(50))
@given(veh=vehicles, eta=poses, nu=velocities, thrust=vectors6(-900, 900), d=vectors6(-500, 500))
def test_plant_acceleration_and_W(veh, eta, nu, thrust, d) -> None:  # type: ignore[no-untyped-def]
    """Plant.accel: M_t nu_dot = -n_t + B T + d (truth) and W = M_n nu_dot + n_n - B T."""
    T = np.concatenate([thrust, thrust[:2]])
    p = msvctl.Plant(veh, VEHICLE)
    acc, W = p.accel(eta, nu, T, d)
    Mt = oracle.mass_matrix(veh)
    Mn = oracle.mass_matrix(VEHICLE)
    B = oracle.thruster_matrix(VEHICLE)
    rhs = -oracle.residual(veh, Mt, eta, nu) + B @ T + d
    np.testing.assert_allclose(Mt @ acc, rhs, rtol=0, atol=1e-9 * (1 + np.abs(rhs).max()))
    w_ref = Mn @ acc + oracle.residual(VEHICLE, Mn, eta, nu) - B @ T
    np.testing.assert_allclose(W, w_ref, rtol=0, atol=1e-9 * (1 + np.abs(rhs).max()))
