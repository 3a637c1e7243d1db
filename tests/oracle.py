"""Independent pure-numpy reference ("oracle") for the msvctl C code.

Written from the maths in DESIGN.md section 1 and not from the C sources; where a natural
alternative derivation exists it is used on purpose, so that the oracle and the C code do
not share a mistake:

- R is built as Rz @ Ry @ Rx from elementary rotations;
- R_dot is the chain rule through the three elementary rotations (Rx' = Rx S(e1), ...),
  not R S(omega); T_dot uses the analytic partial derivatives of T;
- M_RB is the CG-frame mass matrix moved to CO by the transform H(r_g)' M_CG H(r_g);
- g(eta) sums the gravity and buoyancy forces rotated into body axes and their moments
  about CO (Fossen eq. 4.5), not the expanded eq. 4.6;
- the MPC gains come from the normal equations of the horizon cost evaluated with
  Gauss-Legendre quadrature, not from the closed form.

Never imports the C binding; msvctl.model.vehicle provides only the Vehicle dataclass.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from msvctl.model.vehicle import Vehicle

Array = npt.NDArray[np.float64]

E1, E2, E3 = np.eye(3)


def skew(a: npt.ArrayLike) -> Array:
    """S(a) with S(a) b = a x b, built column by column from cross products."""
    a = np.asarray(a, dtype=float)
    return np.column_stack([np.cross(a, e) for e in np.eye(3)])


def rot_x(phi: float) -> Array:
    """Elementary rotation about x."""
    c, s = np.cos(phi), np.sin(phi)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rot_y(theta: float) -> Array:
    """Elementary rotation about y."""
    c, s = np.cos(theta), np.sin(theta)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rot_z(psi: float) -> Array:
    """Elementary rotation about z."""
    c, s = np.cos(psi), np.sin(psi)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def rotation(eta: npt.ArrayLike) -> Array:
    """R_zyx = Rz(psi) Ry(theta) Rx(phi), body to NED."""
    phi, theta, psi = np.asarray(eta, dtype=float)[3:6]
    return rot_z(psi) @ rot_y(theta) @ rot_x(phi)


def t_matrix(eta: npt.ArrayLike) -> Array:
    """T_zyx(phi, theta): Euler-angle rates from body angular velocity."""
    phi, theta = np.asarray(eta, dtype=float)[3:5]
    sp, cp, ct, tt = np.sin(phi), np.cos(phi), np.cos(theta), np.tan(theta)
    return np.array([[1.0, sp * tt, cp * tt], [0.0, cp, -sp], [0.0, sp / ct, cp / ct]])


def t_inverse(eta: npt.ArrayLike) -> Array:
    """T_zyx^-1, regular for every theta."""
    phi, theta = np.asarray(eta, dtype=float)[3:5]
    sp, cp, st, ct = np.sin(phi), np.cos(phi), np.sin(theta), np.cos(theta)
    return np.array([[1.0, 0.0, -st], [0.0, cp, ct * sp], [0.0, -sp, ct * cp]])


def _blockdiag(a: Array, b: Array) -> Array:
    out = np.zeros((6, 6))
    out[:3, :3] = a
    out[3:, 3:] = b
    return out


def J(eta: npt.ArrayLike) -> Array:
    """J(eta) = blockdiag(R, T)."""
    return _blockdiag(rotation(eta), t_matrix(eta))


def J_inv(eta: npt.ArrayLike) -> Array:
    """J(eta)^-1 = blockdiag(R', T^-1)."""
    return _blockdiag(rotation(eta).T, t_inverse(eta))


def J_dot(eta: npt.ArrayLike, nu: npt.ArrayLike) -> Array:
    """dJ/dt along eta_dot = J(eta) nu, by the chain rule through phi, theta, psi."""
    eta = np.asarray(eta, dtype=float)
    nu = np.asarray(nu, dtype=float)
    phi, theta, psi = eta[3:6]
    phi_d, theta_d, psi_d = t_matrix(eta) @ nu[3:6]
    rx, ry, rz = rot_x(phi), rot_y(theta), rot_z(psi)
    # d/da Rk(a) = Rk(a) S(e_k) for an elementary rotation about axis k.
    r_dot = (
        rz @ skew(E3) @ ry @ rx * psi_d
        + rz @ ry @ skew(E2) @ rx * theta_d
        + rz @ ry @ rx @ skew(E1) * phi_d
    )
    sp, cp, ct, tt = np.sin(phi), np.cos(phi), np.cos(theta), np.tan(theta)
    dt_dphi = np.array([[0.0, cp * tt, -sp * tt], [0.0, -sp, -cp], [0.0, cp / ct, -sp / ct]])
    sec2 = 1.0 / ct**2
    dt_dtheta = np.array(
        [[0.0, sp * sec2, cp * sec2], [0.0, 0.0, 0.0], [0.0, sp * tt / ct, cp * tt / ct]]
    )
    return _blockdiag(r_dot, dt_dphi * phi_d + dt_dtheta * theta_d)


def mass_matrix(veh: Vehicle) -> Array:
    """M = M_RB + M_A, with M_RB = H(r_g)' blockdiag(m I, I_g) H(r_g), H = [[I, -S], [0, I]]."""
    h = np.eye(6)
    h[:3, 3:] = -skew(veh.r_g)
    m_cg = _blockdiag(veh.mass * np.eye(3), np.asarray(veh.inertia_cg))
    return h.T @ m_cg @ h + np.asarray(veh.added_mass)


def coriolis(M: npt.ArrayLike, nu: npt.ArrayLike) -> Array:
    """C(nu) from a symmetric M (Fossen Thm 3.2): [[0, -S(a)], [-S(a), -S(b)]]."""
    M = np.asarray(M, dtype=float)
    nu = np.asarray(nu, dtype=float)
    ab = M @ nu
    a, b = ab[:3], ab[3:]
    return np.block([[np.zeros((3, 3)), -skew(a)], [-skew(a), -skew(b)]])


def damping(veh: Vehicle, nu: npt.ArrayLike) -> Array:
    """D(nu) = diag(d_lin + d_quad |nu|)."""
    return np.diag(np.asarray(veh.d_lin) + np.asarray(veh.d_quad) * np.abs(np.asarray(nu)))


def restoring(veh: Vehicle, eta: npt.ArrayLike) -> Array:
    """g(eta) = -[f_g + f_b; r_g x f_g + r_b x f_b], f_g = R' [0 0 W], f_b = -R' [0 0 B]."""
    rt = rotation(eta).T
    f_g = rt @ np.array([0.0, 0.0, veh.weight])
    f_b = -(rt @ np.array([0.0, 0.0, veh.buoyancy]))
    force = f_g + f_b
    moment = np.cross(veh.r_g, f_g) + np.cross(veh.r_b, f_b)
    return -np.concatenate([force, moment])


def thruster_matrix(veh: Vehicle) -> Array:
    """B (6 x n): column i = [u_i; r_i x u_i], u_i the normalised direction."""
    cols = []
    for r, d in zip(veh.thruster_pos, veh.thruster_dir, strict=True):
        u = np.asarray(d) / np.linalg.norm(d)
        cols.append(np.concatenate([u, np.cross(r, u)]))
    return np.array(cols).T


def residual(veh: Vehicle, M: npt.ArrayLike, eta: npt.ArrayLike, nu: npt.ArrayLike) -> Array:
    """n(eta, nu) = C(nu) nu + D(nu) nu + g(eta)."""
    nu = np.asarray(nu, dtype=float)
    return (coriolis(M, nu) + damping(veh, nu)) @ nu + restoring(veh, eta)


def mpc_gains(Tp: float) -> tuple[float, float]:
    """(k0, k1) for r_c = 0, relative degree 2.

    The predicted error over the horizon is e(tau) = e + tau e_dot + tau^2/2 a (a the
    commanded acceleration error, constant for r_c = 0); minimising the integral of e(tau)^2
    over [0, Tp] in a gives a = -(k0 e + k1 e_dot) with k0 = <p2, 1>/<p2, p2>,
    k1 = <p2, tau>/<p2, p2>, p2 = tau^2/2 and <f, g> = integral of f g over [0, Tp].
    The integrands are polynomials of degree <= 4, so 3-point Gauss-Legendre is exact.
    """
    if not Tp > 0.0:
        raise ValueError(f"Tp must be > 0, got {Tp}")
    x, w = np.polynomial.legendre.leggauss(3)
    tau = 0.5 * Tp * (x + 1.0)
    w = 0.5 * Tp * w
    p2 = tau**2 / 2.0
    gram = float(np.sum(w * p2 * p2))
    return float(np.sum(w * p2)) / gram, float(np.sum(w * p2 * tau)) / gram


def weighted_pinv(B: npt.ArrayLike, weights: npt.ArrayLike | None = None) -> Array:
    """B_W^+ = W^-1 B' (B W^-1 B')^-1 (B of full row rank); weights default to 1."""
    B = np.asarray(B, dtype=float)
    w = np.ones(B.shape[1]) if weights is None else np.asarray(weights, dtype=float)
    w_inv_bt = B.T / w[:, None]
    return w_inv_bt @ np.linalg.solve(B @ w_inv_bt, np.eye(B.shape[0]))


def allocate(B: npt.ArrayLike, tau: npt.ArrayLike, weights: npt.ArrayLike | None = None) -> Array:
    """T = B_W^+ tau (no limits)."""
    return weighted_pinv(B, weights) @ np.asarray(tau, dtype=float)


class OracleNDOB:
    """Discrete NDOB: W_hat_k = phi W_hat_{k-1} + (1 - phi) r_k, phi = exp(-lambda h),
    r_k = M (nu_k - nu_{k-1}) / h + n(eta_{k-1}, nu_{k-1}) - B T_{k-1}.
    """

    def __init__(self, bandwidth: float | npt.ArrayLike, h: float) -> None:
        lam = np.broadcast_to(np.asarray(bandwidth, dtype=float), (6,)).copy()
        if not (np.all(lam > 0.0) and h > 0.0):
            raise ValueError("bandwidth and h must be > 0")
        self.h = float(h)
        self.phi = np.exp(-lam * h)
        self.reset()

    def reset(self) -> None:
        """Back to W_hat = 0 with no stored sample."""
        self.w_hat = np.zeros(6)
        self.nu_prev: Array | None = None

    def step(
        self,
        M: npt.ArrayLike,
        nu_k: npt.ArrayLike,
        n_prev: npt.ArrayLike,
        tau_prev: npt.ArrayLike,
    ) -> Array:
        """Estimate at sample k. n_prev = n(eta_{k-1}, nu_{k-1}), tau_prev = B T_{k-1}
        (ignored on the first call after init/reset, which returns 0 and stores nu_k).
        """
        nu_k = np.asarray(nu_k, dtype=float).copy()
        if self.nu_prev is not None:
            r = (
                np.asarray(M, dtype=float) @ (nu_k - self.nu_prev) / self.h
                + np.asarray(n_prev, dtype=float)
                - np.asarray(tau_prev, dtype=float)
            )
            self.w_hat = self.phi * self.w_hat + (1.0 - self.phi) * r
        self.nu_prev = nu_k
        return self.w_hat.copy()


def _wrench(
    veh: Vehicle,
    M: Array,
    eta: Array,
    nu: Array,
    a_cmd: Array,
    w_hat: npt.ArrayLike,
) -> Array:
    """tau = M J^-1 (a_cmd - J_dot nu) + n(eta, nu) - W_hat (letter eq. 13, wrench form)."""
    return (
        M @ J_inv(eta) @ (a_cmd - J_dot(eta, nu) @ nu)
        + residual(veh, M, eta, nu)
        - np.asarray(w_hat, dtype=float)
    )


def dob_mpc_tau(
    veh: Vehicle,
    M: npt.ArrayLike,
    eta: npt.ArrayLike,
    nu: npt.ArrayLike,
    eta_r: npt.ArrayLike,
    eta_dot_r: npt.ArrayLike,
    eta_ddot_r: npt.ArrayLike,
    k0: float,
    k1: float,
    w_hat: npt.ArrayLike,
) -> Array:
    """DOB-MPC: a_cmd = -k0 (eta - eta_r) - k1 (J nu - eta_dot_r) + eta_ddot_r."""
    M, eta, nu = (np.asarray(x, dtype=float) for x in (M, eta, nu))
    a_cmd = (
        -k0 * (eta - np.asarray(eta_r))
        - k1 * (J(eta) @ nu - np.asarray(eta_dot_r))
        + np.asarray(eta_ddot_r)
    )
    return _wrench(veh, M, eta, nu, a_cmd, w_hat)


def impc_tau(
    veh: Vehicle,
    M: npt.ArrayLike,
    eta: npt.ArrayLike,
    nu: npt.ArrayLike,
    eta_r: npt.ArrayLike,
    eta_dot_r: npt.ArrayLike,
    eta_ddot_r: npt.ArrayLike,
    k0: float,
    k1: float,
    k_i: float,
    integral: npt.ArrayLike,
) -> Array:
    """I-MPC: the MPC law with W_hat = 0 minus K_I J(eta)' integral(eta - eta_r) dt.

    The integral is of the NED / Euler-angle error; J(eta)' takes it into the body frame
    as Fossen's nonlinear PID does (tau = ... - J' K_i integral).
    """
    tau = dob_mpc_tau(veh, M, eta, nu, eta_r, eta_dot_r, eta_ddot_r, k0, k1, np.zeros(6))
    return tau - k_i * (J(eta).T @ np.asarray(integral, dtype=float))


def smc_tau(
    veh: Vehicle,
    M: npt.ArrayLike,
    eta: npt.ArrayLike,
    nu: npt.ArrayLike,
    eta_r: npt.ArrayLike,
    eta_dot_r: npt.ArrayLike,
    eta_ddot_r: npt.ArrayLike,
    c_s: float,
    k_s: float,
    w_hat: npt.ArrayLike,
    boundary_layer: float = 0.0,
) -> Array:
    """DOB-SMC: eps = (J nu - eta_dot_r) + c_s (eta - eta_r);
    a_cmd = eta_ddot_r - c_s (J nu - eta_dot_r) - K_s sign(eps) (sat(eps / boundary_layer)
    when boundary_layer > 0), tau = M J^-1 (a_cmd - J_dot nu) + n - W_hat.
    """
    M, eta, nu = (np.asarray(x, dtype=float) for x in (M, eta, nu))
    e_dot = J(eta) @ nu - np.asarray(eta_dot_r)
    eps = e_dot + c_s * (eta - np.asarray(eta_r))
    switch = np.sign(eps) if boundary_layer <= 0.0 else np.clip(eps / boundary_layer, -1, 1)
    a_cmd = np.asarray(eta_ddot_r) - c_s * e_dot - k_s * switch
    return _wrench(veh, M, eta, nu, a_cmd, w_hat)
