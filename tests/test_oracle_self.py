"""Checks of the numpy oracle (tests/oracle.py) against mathematics, without the C code."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import oracle
from msvctl.model.vehicle import Vehicle, load_vehicle

EPS = np.finfo(np.float64).eps


@pytest.fixture(scope="module")
def veh() -> Vehicle:
    return load_vehicle("jiaolong")


def angles(max_theta: float = 1.2) -> st.SearchStrategy[np.ndarray]:
    """eta with |theta| <= max_theta (away from the gimbal singularity)."""
    pos = st.floats(-50.0, 50.0)
    ang = st.floats(-np.pi, np.pi)
    th = st.floats(-max_theta, max_theta)
    return st.tuples(pos, pos, pos, ang, th, ang).map(np.array)


def velocities(scale: float = 2.0) -> st.SearchStrategy[np.ndarray]:
    return st.lists(st.floats(-scale, scale), min_size=6, max_size=6).map(np.array)


# ---------------------------------------------------------------- kinematics


@given(angles())
def test_rotation_is_orthogonal_and_proper(eta: np.ndarray) -> None:
    R = oracle.rotation(eta)
    np.testing.assert_allclose(R.T @ R, np.eye(3), atol=8 * EPS)
    assert np.linalg.det(R) == pytest.approx(1.0, abs=8 * EPS)


@given(angles())
def test_rotation_matches_fossen_closed_form(eta: np.ndarray) -> None:
    """Fossen (2011) eq. 2.18, written out entry by entry."""
    ph, th, ps = eta[3:6]
    c, s = np.cos, np.sin
    expected = np.array(
        [
            [c(ps) * c(th), -s(ps) * c(ph) + c(ps) * s(th) * s(ph),
             s(ps) * s(ph) + c(ps) * c(ph) * s(th)],
            [s(ps) * c(th), c(ps) * c(ph) + s(ph) * s(th) * s(ps),
             -c(ps) * s(ph) + s(th) * s(ps) * c(ph)],
            [-s(th), c(th) * s(ph), c(th) * c(ph)],
        ]
    )
    np.testing.assert_allclose(oracle.rotation(eta), expected, atol=8 * EPS)


def test_rotation_known_heading() -> None:
    """psi = 90 deg: body x (surge) points east (NED y)."""
    R = oracle.rotation([0, 0, 0, 0, 0, np.pi / 2])
    np.testing.assert_allclose(R @ [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], atol=4 * EPS)


@given(angles())
def test_J_inv_times_J_is_identity(eta: np.ndarray) -> None:
    # T has entries up to 1/cos(theta); the product's rounding error scales with it.
    cond = 1.0 / np.cos(eta[4]) ** 2
    np.testing.assert_allclose(oracle.J_inv(eta) @ oracle.J(eta), np.eye(6), atol=32 * EPS * cond)
    np.testing.assert_allclose(oracle.J(eta) @ oracle.J_inv(eta), np.eye(6), atol=32 * EPS * cond)


@given(angles(), velocities())
def test_rotation_rate_is_R_S_omega(eta: np.ndarray, nu: np.ndarray) -> None:
    """The chain-rule R_dot of the oracle equals R S(omega) (the context's formula)."""
    r_dot = oracle.J_dot(eta, nu)[:3, :3]
    expected = oracle.rotation(eta) @ oracle.skew(nu[3:6])
    scale = np.abs(nu[3:6]).sum() / np.cos(eta[4])
    np.testing.assert_allclose(r_dot, expected, atol=64 * EPS * max(scale, 1.0))


def _fd_J(eta: np.ndarray, v: np.ndarray, step: float) -> np.ndarray:
    return (oracle.J(eta + step * v) - oracle.J(eta - step * v)) / (2.0 * step)


@settings(max_examples=200)
@given(angles(), velocities())
def test_J_dot_matches_finite_difference(eta: np.ndarray, nu: np.ndarray) -> None:
    """Central difference of J along eta_dot = J nu.

    The central difference has error c step^2 + O(step^4) + rounding ~ eps |J| / step. Halving
    the step divides the truncation part by 4, so |FD(s) - FD(s/2)| / 3 estimates the error of
    FD(s/2) (Richardson); the tolerance is twice that plus the rounding bound.
    """
    v = oracle.J(eta) @ nu
    step = 1e-3
    fd_coarse, fd_fine = _fd_J(eta, v, step), _fd_J(eta, v, step / 2)
    trunc = np.abs(fd_coarse - fd_fine) / 3.0
    j_max = np.max(np.abs(oracle.J(eta)))
    rounding = 16 * EPS * j_max / (step / 2)
    err = np.abs(oracle.J_dot(eta, nu) - fd_fine)
    assert np.all(err <= 2.0 * trunc + rounding + 1e-14), np.max(err - 2 * trunc)


def test_J_dot_zero_at_rest() -> None:
    eta = np.array([1.0, 2.0, 3.0, 0.3, -0.4, 2.0])
    nu = np.array([0.5, -0.2, 0.1, 0.0, 0.0, 0.0])  # translation only: angles constant
    np.testing.assert_array_equal(oracle.J_dot(eta, nu), np.zeros((6, 6)))


# ---------------------------------------------------------------- kinetics


def test_mass_matrix_spd_and_blocks(veh: Vehicle) -> None:
    M = oracle.mass_matrix(veh)
    np.testing.assert_allclose(M, M.T, atol=0.0)
    assert np.min(np.linalg.eigvalsh(M)) > 0.0
    # Context's block form of M_RB, built differently from the oracle's H' M_CG H.
    S = oracle.skew(veh.r_g)
    m = veh.mass
    m_rb = np.block([[m * np.eye(3), -m * S], [m * S, veh.inertia_cg - m * S @ S]])
    np.testing.assert_allclose(M, m_rb + veh.added_mass, rtol=0, atol=8 * EPS * np.abs(M).max())
    # z_g = 0.15 m couples surge and pitch: M[0, 4] = m z_g.
    assert M[0, 4] == pytest.approx(m * veh.r_g[2])


@given(velocities(3.0))
def test_coriolis_is_skew_and_conserves_energy(nu: np.ndarray) -> None:
    M = oracle.mass_matrix(load_vehicle("jiaolong"))
    C = oracle.coriolis(M, nu)
    # C = [[0, -S(a)], [-S(a), -S(b)]] with S skew: C + C' = 0 exactly.
    np.testing.assert_array_equal(C + C.T, np.zeros((6, 6)))
    np.testing.assert_array_equal(C[:3, :3], np.zeros((3, 3)))
    power = nu @ C @ nu
    assert abs(power) <= 16 * EPS * np.abs(M).max() * np.abs(nu).sum() ** 3


@given(velocities(3.0))
def test_coriolis_matches_kirchhoff(nu: np.ndarray) -> None:
    """C nu = [omega x p1; v x p1 + omega x p2] with (p1, p2) = M nu (Kirchhoff's equations)."""
    M = oracle.mass_matrix(load_vehicle("jiaolong"))
    p = M @ nu
    v, w = nu[:3], nu[3:]
    expected = np.concatenate([np.cross(w, p[:3]), np.cross(v, p[:3]) + np.cross(w, p[3:])])
    scale = np.abs(M).max() * np.abs(nu).sum() ** 2
    np.testing.assert_allclose(oracle.coriolis(M, nu) @ nu, expected, atol=16 * EPS * scale)


@given(velocities(3.0))
def test_damping_dissipates(nu: np.ndarray) -> None:
    D = oracle.damping(load_vehicle("jiaolong"), nu)
    assert nu @ D @ nu >= 0.0
    np.testing.assert_array_equal(D, np.diag(np.diag(D)))


def _restoring_fossen_46(veh: Vehicle, eta: np.ndarray) -> np.ndarray:
    """Context's expanded g(eta) (Fossen eq. 4.6)."""
    W, B = veh.weight, veh.buoyancy
    xg, yg, zg = veh.r_g
    xb, yb, zb = veh.r_b
    ph, th = eta[3], eta[4]
    sph, cph, sth, cth = np.sin(ph), np.cos(ph), np.sin(th), np.cos(th)
    return np.array(
        [
            (W - B) * sth,
            -(W - B) * cth * sph,
            -(W - B) * cth * cph,
            -(yg * W - yb * B) * cth * cph + (zg * W - zb * B) * cth * sph,
            (zg * W - zb * B) * sth + (xg * W - xb * B) * cth * cph,
            -(xg * W - xb * B) * cth * sph - (yg * W - yb * B) * sth,
        ]
    )


@given(
    angles(),
    st.lists(st.floats(-0.5, 0.5), min_size=6, max_size=6),
    st.floats(1e5, 3e5),
    st.floats(1e5, 3e5),
)
def test_restoring_matches_expanded_formula(
    eta: np.ndarray, offsets: list[float], weight: float, buoyancy: float
) -> None:
    veh = dataclasses.replace(
        load_vehicle("jiaolong"),
        r_g=offsets[:3], r_b=offsets[3:], weight=weight, buoyancy=buoyancy,
    )
    expected = _restoring_fossen_46(veh, eta)
    np.testing.assert_allclose(
        oracle.restoring(veh, eta), expected, atol=16 * EPS * max(weight, buoyancy)
    )


def test_restoring_known_cases(veh: Vehicle) -> None:
    W = veh.weight
    zg = veh.r_g[2]
    assert veh.weight == veh.buoyancy and np.all(veh.r_b == 0) and zg > 0
    # Upright, CG straight below CB, neutral: no restoring force or moment.
    np.testing.assert_allclose(oracle.restoring(veh, np.zeros(6)), np.zeros(6), atol=0.0)
    # Position and heading do not matter.
    np.testing.assert_allclose(
        oracle.restoring(veh, [5.0, -3.0, 100.0, 0.0, 0.0, 1.0]), np.zeros(6), atol=1e-9 * W
    )
    for phi in (0.1, -0.3, 0.7):
        g = oracle.restoring(veh, [0, 0, 0, phi, 0, 0])
        np.testing.assert_allclose(g, [0, 0, 0, zg * W * np.sin(phi), 0, 0], atol=1e-9 * W)
        # g is on the left of M nu_dot + ... + g = tau: the moment on the vehicle is -g[3],
        # a righting moment -z_g W sin(phi) opposing the heel.
        assert np.sign(-g[3]) == -np.sign(phi)
    theta = 0.2
    g = oracle.restoring(veh, [0, 0, 0, 0, theta, 0])
    np.testing.assert_allclose(g, [0, 0, 0, 0, zg * W * np.sin(theta), 0], atol=1e-9 * W)
    # A heavy vehicle (W > B) sinks: the force on it, -g[2], points down (+z).
    heavy = dataclasses.replace(veh, weight=1.1 * W)
    assert -oracle.restoring(heavy, np.zeros(6))[2] == pytest.approx(0.1 * W)


def test_residual_is_sum(veh: Vehicle) -> None:
    M = oracle.mass_matrix(veh)
    eta = np.array([0, 0, 5, 0.1, -0.05, 0.3])
    nu = np.array([1.0, 0.2, -0.1, 0.02, 0.01, -0.03])
    expected = oracle.coriolis(M, nu) @ nu + oracle.damping(veh, nu) @ nu + oracle.restoring(
        veh, eta
    )
    np.testing.assert_allclose(oracle.residual(veh, M, eta, nu), expected, rtol=1e-15)


# ---------------------------------------------------------------- thrusters and allocation


def test_thruster_matrix_geometry(veh: Vehicle) -> None:
    B = oracle.thruster_matrix(veh)
    assert B.shape == (6, 8)
    assert np.linalg.matrix_rank(B) == 6
    np.testing.assert_allclose(np.linalg.norm(B[:3], axis=0), 1.0, atol=4 * EPS)
    # Vertical thruster T5 at (0.8, 1.4, 0) pushing +z: moment r x z = (1.4, -0.8, 0).
    np.testing.assert_allclose(B[:, 4], [0, 0, 1, 1.4, -0.8, 0], atol=4 * EPS)


@given(st.lists(st.floats(-5e3, 5e3), min_size=6, max_size=6))
def test_pinv_exact_and_min_norm(tau_list: list[float]) -> None:
    B = oracle.thruster_matrix(load_vehicle("jiaolong"))
    tau = np.array(tau_list)
    T = oracle.allocate(B, tau)
    scale = np.abs(B).max() * (np.abs(tau).max() + 1.0) * np.linalg.cond(B)
    np.testing.assert_allclose(B @ T, tau, atol=64 * EPS * scale)
    # numpy's least-squares solution of an underdetermined full-rank system is min-norm.
    T_ls = np.linalg.lstsq(B, tau, rcond=None)[0]
    np.testing.assert_allclose(T, T_ls, atol=64 * EPS * scale)
    # Every other exact solution T + z (z in null(B)) is longer: |T + z|^2 = |T|^2 + |z|^2.
    null = np.linalg.svd(B)[2][6:].T
    for z in (null @ np.ones(2), null @ np.array([1.0, -3.0]) * 100.0):
        assert np.linalg.norm(T + z) > np.linalg.norm(T)


def test_weighted_pinv_minimises_weighted_norm(veh: Vehicle) -> None:
    B = oracle.thruster_matrix(veh)
    w = np.array([1.0, 2.0, 3.0, 4.0, 0.5, 0.5, 1.5, 2.5])
    tau = np.array([500.0, -200.0, 300.0, 100.0, -400.0, 250.0])
    T = oracle.allocate(B, tau, w)
    np.testing.assert_allclose(B @ T, tau, atol=1e-9 * np.abs(tau).max())
    null = np.linalg.svd(B)[2][6:].T
    rng = np.random.default_rng(7)
    cost = T @ (w * T)
    for _ in range(20):
        z = null @ rng.normal(size=2)
        assert (T + z) @ (w * (T + z)) > cost
    # Unit weights give the ordinary pseudo-inverse.
    np.testing.assert_allclose(oracle.weighted_pinv(B), np.linalg.pinv(B), atol=1e-12)


# ---------------------------------------------------------------- MPC gains


def test_mpc_gains_letter_value() -> None:
    k0, k1 = oracle.mpc_gains(2.0)
    assert k0 == pytest.approx(10.0 / 12.0, rel=1e-14)
    assert k1 == pytest.approx(1.25, rel=1e-14)


@given(st.floats(0.01, 100.0))
def test_mpc_gains_closed_form_and_hurwitz(Tp: float) -> None:
    k0, k1 = oracle.mpc_gains(Tp)
    assert k0 == pytest.approx(10.0 / (3.0 * Tp**2), rel=1e-12)
    assert k1 == pytest.approx(5.0 / (2.0 * Tp), rel=1e-12)
    assert np.all(np.roots([1.0, k1, k0]).real < 0.0)


def test_mpc_gains_reject_nonpositive_horizon() -> None:
    for bad in (0.0, -1.0, float("nan")):
        with pytest.raises(ValueError):
            oracle.mpc_gains(bad)


# ---------------------------------------------------------------- control laws


def _closed_loop_accel(veh: Vehicle, M, eta, nu, tau, w):
    """eta_ddot = J nu_dot + J_dot nu for the nominal plant M nu_dot = tau + W - n."""
    nu_dot = np.linalg.solve(M, tau + w - oracle.residual(veh, M, eta, nu))
    return oracle.J(eta) @ nu_dot + oracle.J_dot(eta, nu) @ nu


CASE = {
    "eta": np.array([1.0, -2.0, 30.0, 0.1, -0.05, 0.7]),
    "nu": np.array([0.8, 0.3, 0.1, 0.02, -0.01, 0.05]),
    "eta_r": np.array([1.2, -1.9, 30.5, 0.05, 0.0, 0.6]),
    "eta_dot_r": np.array([0.5, 0.6, 0.2, 0.01, 0.0, 0.016]),
    "eta_ddot_r": np.array([-0.05, 0.04, 0.0, 0.0, 0.001, 0.0]),
    "w": np.array([300.0, -200.0, 150.0, 80.0, -120.0, 60.0]),
}


def test_dob_mpc_with_exact_observer_gives_commanded_acceleration(veh: Vehicle) -> None:
    M = oracle.mass_matrix(veh)
    c = CASE
    k0, k1 = oracle.mpc_gains(2.0)
    tau = oracle.dob_mpc_tau(
        veh, M, c["eta"], c["nu"], c["eta_r"], c["eta_dot_r"], c["eta_ddot_r"], k0, k1, c["w"]
    )
    a_cmd = (
        -k0 * (c["eta"] - c["eta_r"])
        - k1 * (oracle.J(c["eta"]) @ c["nu"] - c["eta_dot_r"])
        + c["eta_ddot_r"]
    )
    accel = _closed_loop_accel(veh, M, c["eta"], c["nu"], tau, c["w"])
    np.testing.assert_allclose(accel, a_cmd, atol=1e-10)


def test_smc_with_exact_observer_gives_reaching_law(veh: Vehicle) -> None:
    M = oracle.mass_matrix(veh)
    c = CASE
    c_s, k_s = 5.0, 0.5
    tau = oracle.smc_tau(
        veh, M, c["eta"], c["nu"], c["eta_r"], c["eta_dot_r"], c["eta_ddot_r"], c_s, k_s, c["w"]
    )
    e_dot = oracle.J(c["eta"]) @ c["nu"] - c["eta_dot_r"]
    eps = e_dot + c_s * (c["eta"] - c["eta_r"])
    accel = _closed_loop_accel(veh, M, c["eta"], c["nu"], tau, c["w"])
    eps_dot = accel - c["eta_ddot_r"] + c_s * e_dot
    np.testing.assert_allclose(eps_dot, -k_s * np.sign(eps), atol=1e-10)
    # Boundary layer: sat(eps / b) instead of sign(eps).
    b = 0.5
    tau_b = oracle.smc_tau(
        veh, M, c["eta"], c["nu"], c["eta_r"], c["eta_dot_r"], c["eta_ddot_r"], c_s, k_s, c["w"],
        boundary_layer=b,
    )
    eps_dot_b = _closed_loop_accel(veh, M, c["eta"], c["nu"], tau_b, c["w"]) - c[
        "eta_ddot_r"
    ] + c_s * e_dot
    np.testing.assert_allclose(eps_dot_b, -k_s * np.clip(eps / b, -1, 1), atol=1e-10)


def test_impc_subtracts_integral_term(veh: Vehicle) -> None:
    M = oracle.mass_matrix(veh)
    c = CASE
    k0, k1 = oracle.mpc_gains(2.0)
    args = (veh, M, c["eta"], c["nu"], c["eta_r"], c["eta_dot_r"], c["eta_ddot_r"], k0, k1)
    integral = np.array([0.1, -0.2, 0.3, 0.01, -0.02, 0.03])
    tau = oracle.impc_tau(*args, 50.0, integral)
    np.testing.assert_allclose(
        tau,
        oracle.dob_mpc_tau(*args, np.zeros(6)) - 50.0 * oracle.J(c["eta"]).T @ integral,
        rtol=1e-15,
    )


def test_impc_integral_acts_in_the_body_frame(veh: Vehicle) -> None:
    """Heading 90 deg, level: a north (x) integral is a body sway (y) wrench, not surge."""
    M = oracle.mass_matrix(veh)
    k0, k1 = oracle.mpc_gains(2.0)
    eta = np.array([0.0, 0.0, 0.0, 0.0, 0.0, np.pi / 2.0])
    z = np.zeros(6)
    args = (veh, M, eta, z, eta, z, z, k0, k1)
    d = oracle.impc_tau(*args, 50.0, np.array([1.0, 0, 0, 0, 0, 0])) - oracle.impc_tau(
        *args, 50.0, z
    )
    # -K_I R(psi)' e_x = -K_I [cos psi, -sin psi, 0] = [0, +K_I, 0]
    np.testing.assert_allclose(d, [0.0, 50.0, 0.0, 0.0, 0.0, 0.0], atol=1e-12)


# ---------------------------------------------------------------- observer


def _rk4_plant(veh, M, eta, nu, tau, w, dt, substeps):
    """Nominal plant eta_dot = J nu, M nu_dot = tau + W - n(eta, nu), RK4, ZOH on tau."""
    M_inv = np.linalg.inv(M)

    def f(x):
        e, v = x[:6], x[6:]
        return np.concatenate(
            [oracle.J(e) @ v, M_inv @ (tau + w - oracle.residual(veh, M, e, v))]
        )

    x = np.concatenate([eta, nu])
    hs = dt / substeps
    n_hist = []
    for _ in range(substeps):
        k1 = f(x)
        k2 = f(x + 0.5 * hs * k1)
        k3 = f(x + 0.5 * hs * k2)
        k4 = f(x + hs * k3)
        x = x + hs / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        n_hist.append(oracle.residual(veh, M, x[:6], x[6:]))
    return x[:6], x[6:], np.array(n_hist)


@pytest.mark.parametrize("bandwidth", [2.0, 70.0])
def test_observer_converges_to_constant_disturbance(veh: Vehicle, bandwidth: float) -> None:
    """Exact model, constant W, constant thrust: the estimate error obeys

        e_k = phi e_{k-1} + (1 - phi) b_k,  b_k = n_{k-1} - (1/h) int n dt over the sample,

    since M (nu_k - nu_{k-1}) / h = (1/h) int (tau + W - n) dt exactly. |b_k| <= (h/2) max|n_dot|,
    so |e_k| <= phi^k |W| + (h/2) max|n_dot| per axis (discrete Lemma 1 for constant W).
    """
    h = 0.05
    substeps = 20  # RK4 at 2.5 ms: (step x fastest rate ~1 1/s)^4 ~ 4e-11, negligible
    M = oracle.mass_matrix(veh)
    B = oracle.thruster_matrix(veh)
    w = np.array([400.0, -300.0, 200.0, 150.0, -250.0, 100.0])
    thrust = np.full(8, 50.0)
    tau = B @ thrust
    obs = oracle.OracleNDOB(bandwidth, h)
    eta = np.array([0.0, 0.0, 10.0, 0.0, 0.0, 0.1])
    nu = np.zeros(6)
    t_end = max(10.0 / bandwidth, 20 * h)
    steps = int(np.ceil(t_end / h))
    assert np.all(obs.step(M, nu, np.zeros(6), np.zeros(6)) == 0.0)  # first call: W_hat = 0
    n_dot_max = np.zeros(6)
    n_prev = oracle.residual(veh, M, eta, nu)
    for _ in range(steps):
        eta, nu, n_hist = _rk4_plant(veh, M, eta, nu, tau, w, h, substeps)
        n_all = np.vstack([n_prev, n_hist])
        n_dot_max = np.maximum(n_dot_max, np.abs(np.diff(n_all, axis=0)).max(axis=0) * substeps / h)
        w_hat = obs.step(M, nu, n_prev, tau)
        n_prev = n_hist[-1]
    phi_k = np.exp(-bandwidth * h * steps)
    # 1.5: margin for n_dot sampled on the substep grid (n is smooth: its derivative varies
    # by far less than 50 % within one 2.5 ms substep).
    bound = phi_k * np.abs(w) + 1.5 * 0.5 * h * n_dot_max + 1e-9 * np.abs(w).max()
    err = np.abs(w_hat - w)
    assert np.all(err <= bound), (err, bound)
    # The bound is meaningful: within 3 % of |W| on every axis (the roll/pitch pendulum
    # excited by W makes n vary fastest there).
    assert np.all(bound <= 0.03 * np.abs(w)), bound / np.abs(w)


def test_observer_exact_when_residual_constant(veh: Vehicle) -> None:
    """Vehicle held at rest by tau = g - W: r_k = W exactly, W_hat_k = (1 - phi^k) W."""
    h, lam = 0.05, 3.0
    M = oracle.mass_matrix(veh)
    w = np.array([100.0, 0, -50.0, 0, 20.0, 0])
    eta = np.array([0, 0, 0, 0.1, 0, 0])
    n0 = oracle.residual(veh, M, eta, np.zeros(6))
    tau = n0 - w
    obs = oracle.OracleNDOB(lam, h)
    obs.step(M, np.zeros(6), n0, tau)
    for k in range(1, 6):
        w_hat = obs.step(M, np.zeros(6), n0, tau)
        np.testing.assert_allclose(w_hat, (1 - np.exp(-lam * h * k)) * w, rtol=1e-13)
    obs.reset()
    assert np.all(obs.step(M, np.ones(6), n0, tau) == 0.0)
