"""Independent pure-numpy reference ("oracle") for the msvctl C code.

Written from the maths in docs/design.md section 1 and not from the C sources; where a natural
alternative derivation exists it is used on purpose, so that the oracle and the C code do
not share a mistake:

- R is built as Rz @ Ry @ Rx from elementary rotations;
- R_dot is the chain rule through the three elementary rotations (Rx' = Rx S(e1), ...),
  not R S(omega); T_dot uses the analytic partial derivatives of T;
- M_RB is the CG-frame mass matrix moved to CO by the transform H(r_g)' M_CG H(r_g);
- g(eta) sums the gravity and buoyancy forces rotated into body axes and their moments
  about CO (Fossen eq. 4.5), not the expanded eq. 4.6;
- the MPC gains come from the normal equations of the horizon cost evaluated with
  Gauss-Legendre quadrature, not from the closed form;
- angles are wrapped by a - 2 pi ceil((a - pi) / 2 pi), not atan2(sin a, cos a); the pitch
  margin is the distance of theta to the nearest multiple of pi, not |cos theta|.

The stateful :class:`OracleController` follows the controller contract of docs/theory.md
and ctrl.h (re-prime, pre-filters, observer of order 1 or 2, I-MPC integral with clamp and
anti-windup, pitch limit); the allocation is not modelled (the caller gives the applied
wrench and the axes the last accepted step's allocation fell short on). Each value comes
with an a-priori
rounding bound (the section "rounding bounds" below).

Never imports the C binding; msvctl.model.vehicle provides only the Vehicle dataclass.
"""

from __future__ import annotations

from typing import ClassVar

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
    dt_dphi, dt_dtheta = _t_partials(eta)
    return _blockdiag(r_dot, dt_dphi * phi_d + dt_dtheta * theta_d)


def _t_partials(eta: npt.ArrayLike) -> tuple[Array, Array]:
    """dT/dphi and dT/dtheta, the analytic partial derivatives of T_zyx."""
    phi, theta = np.asarray(eta, dtype=float)[3:5]
    sp, cp, ct, tt = np.sin(phi), np.cos(phi), np.cos(theta), np.tan(theta)
    dt_dphi = np.array([[0.0, cp * tt, -sp * tt], [0.0, -sp, -cp], [0.0, cp / ct, -sp / ct]])
    sec2 = 1.0 / ct**2
    dt_dtheta = np.array(
        [[0.0, sp * sec2, cp * sec2], [0.0, 0.0, 0.0], [0.0, sp * tt / ct, cp * tt / ct]]
    )
    return dt_dphi, dt_dtheta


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


# ------------------------------------------------------------------------------------------
# angles, pitch margin


def wrap_angle(a: npt.ArrayLike) -> Array:
    """Angles to (-pi, pi]: a - 2 pi ceil((a - pi) / (2 pi))."""
    a = np.asarray(a, dtype=float)
    return a - 2.0 * np.pi * np.ceil((a - np.pi) / (2.0 * np.pi))


def tracking_error(eta: npt.ArrayLike, eta_r: npt.ArrayLike) -> Array:
    """eta - eta_r with the three angle differences wrapped to (-pi, pi]."""
    e = np.asarray(eta, dtype=float) - np.asarray(eta_r, dtype=float)
    e[3:] = wrap_angle(e[3:])
    return e


def pitch_beyond(theta: float, pitch_limit: float) -> bool:
    """Whether theta is more than pitch_limit (0 < limit <= pi/2) from every multiple of pi,
    the pitch margin of the controller (|cos theta| < cos(pitch_limit))."""
    return bool(abs(theta - np.pi * np.round(theta / np.pi)) > pitch_limit)


# ------------------------------------------------------------------------------------------
# observer


class OracleNDOB:
    """Discrete NDOB of order 1 or 2 (docs/theory.md, "Order 2"), phi = exp(-lambda h),
    r_k = M (nu_k - nu_{k-1}) / h + n(eta_{k-1}, nu_{k-1}) - B T_{k-1}:

    order 1: W_hat_k = phi W_hat_{k-1} + (1 - phi) r_k;
    order 2: S_k = phi S_{k-1} + (1 - phi) r_k, W_hat_k = phi W_hat_{k-1} + (1 - phi) S_k.

    Without a stored sample (after init, reset or :meth:`reprime`) a step holds W_hat and S
    and only stores nu_k.
    """

    def __init__(self, bandwidth: float | npt.ArrayLike, h: float, order: int = 1) -> None:
        lam = np.broadcast_to(np.asarray(bandwidth, dtype=float), (6,)).copy()
        if not (np.all(lam > 0.0) and h > 0.0):
            raise ValueError("bandwidth and h must be > 0")
        if order not in (1, 2):
            raise ValueError(f"order must be 1 or 2, got {order}")
        self.h = float(h)
        self.lam = lam
        self.order = order
        self.phi = np.exp(-lam * h)
        self.reset()

    def reset(self) -> None:
        """Back to W_hat = S = 0 with no stored sample."""
        self.w_hat = np.zeros(6)
        self.stage = np.zeros(6)
        self.nu_prev: Array | None = None

    def reprime(self) -> None:
        """Forget the stored sample, keep W_hat and S (after a failed or skipped sample)."""
        self.nu_prev = None

    def residual(
        self, M: npt.ArrayLike, nu_k: npt.ArrayLike, n_prev: npt.ArrayLike,
        tau_prev: npt.ArrayLike,
    ) -> Array:
        """r_k (needs a stored sample)."""
        assert self.nu_prev is not None
        return (
            np.asarray(M, dtype=float) @ (np.asarray(nu_k, dtype=float) - self.nu_prev) / self.h
            + np.asarray(n_prev, dtype=float)
            - np.asarray(tau_prev, dtype=float)
        )

    def step(
        self,
        M: npt.ArrayLike,
        nu_k: npt.ArrayLike,
        n_prev: npt.ArrayLike,
        tau_prev: npt.ArrayLike,
    ) -> Array:
        """Estimate at sample k. n_prev = n(eta_{k-1}, nu_{k-1}), tau_prev = B T_{k-1}
        (ignored without a stored sample: the estimate is held and nu_k stored).
        """
        nu_k = np.asarray(nu_k, dtype=float).copy()
        if self.nu_prev is not None:
            r = self.residual(M, nu_k, n_prev, tau_prev)
            if self.order == 2:
                self.stage = self.phi * self.stage + (1.0 - self.phi) * r
                self.w_hat = self.phi * self.w_hat + (1.0 - self.phi) * self.stage
            else:
                self.w_hat = self.phi * self.w_hat + (1.0 - self.phi) * r
        self.nu_prev = nu_k
        return self.w_hat.copy()


# ------------------------------------------------------------------------------------------
# control laws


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
    """DOB-MPC: a_cmd = -k0 e - k1 (J nu - eta_dot_r) + eta_ddot_r, e = eta - eta_r with
    the angles wrapped (:func:`tracking_error`)."""
    M, eta, nu = (np.asarray(x, dtype=float) for x in (M, eta, nu))
    a_cmd = (
        -k0 * tracking_error(eta, eta_r)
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
    as Fossen's nonlinear PID does (tau = ... - J' K_i integral). The integral itself, with
    its clamp and anti-windup, is :class:`OracleController`'s.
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
    """DOB-SMC: eps = (J nu - eta_dot_r) + c_s e (e wrapped as in :func:`tracking_error`);
    a_cmd = eta_ddot_r - c_s (J nu - eta_dot_r) - K_s sign(eps) (sat(eps / boundary_layer)
    when boundary_layer > 0), tau = M J^-1 (a_cmd - J_dot nu) + n - W_hat.
    """
    M, eta, nu = (np.asarray(x, dtype=float) for x in (M, eta, nu))
    e_dot = J(eta) @ nu - np.asarray(eta_dot_r)
    eps = e_dot + c_s * tracking_error(eta, eta_r)
    switch = np.sign(eps) if boundary_layer <= 0.0 else np.clip(eps / boundary_layer, -1, 1)
    a_cmd = np.asarray(eta_ddot_r) - c_s * e_dot - k_s * switch
    return _wrench(veh, M, eta, nu, a_cmd, w_hat)


# ------------------------------------------------------------------------------------------
# rounding bounds
#
# A floating-point evaluation of an expression made of +, -, *, / and correctly rounded (or
# 1-ulp) library functions, in which no path from an exact input to the result passes more
# than m roundings, has |fl(f) - f| <= gamma_m |f|_abs, gamma_m = m u / (1 - m u) ~ m u, where
# |f|_abs is the same expression with every input, constant and intermediate replaced by its
# absolute value (sums of magnitudes: cancellation is not allowed to hide an error; Higham,
# "Accuracy and Stability of Numerical Algorithms", 2nd ed., sec. 3.1-3.4). The functions
# below give |f|_abs ("magnitudes") of the controller's quantities; the constants m are the
# roundings counted along the longest path of each computation (OracleController.ROUNDINGS).


def _cross_mag(a: Array, b: Array) -> Array:
    """|a x b|_abs for a, b >= 0: (a2 b3 + a3 b2, a3 b1 + a1 b3, a1 b2 + a2 b1)."""
    return np.array([a[1] * b[2] + a[2] * b[1], a[2] * b[0] + a[0] * b[2],
                     a[0] * b[1] + a[1] * b[0]])


def mass_magnitude(veh: Vehicle) -> Array:
    """|M|_abs = |H|' blockdiag(m I, |I_g|) |H| + |M_A| (the sums that form M)."""
    h = np.eye(6)
    h[:3, 3:] = np.abs(skew(veh.r_g))
    m_cg = _blockdiag(veh.mass * np.eye(3), np.abs(np.asarray(veh.inertia_cg)))
    return h.T @ m_cg @ h + np.abs(np.asarray(veh.added_mass))


def residual_magnitude(veh: Vehicle, M_abs: Array, eta: npt.ArrayLike,
                       nu: npt.ArrayLike) -> Array:
    """|n(eta, nu)|_abs: C(nu) nu from |M| |nu|, D(nu) nu, and g with W and B apart."""
    nu_a = np.abs(np.asarray(nu, dtype=float))
    ab = M_abs @ nu_a
    a, b = ab[:3], ab[3:]
    c_nu = np.concatenate([_cross_mag(a, nu_a[3:]),
                           _cross_mag(a, nu_a[:3]) + _cross_mag(b, nu_a[3:])])
    d_nu = (np.asarray(veh.d_lin) + np.asarray(veh.d_quad) * nu_a) * nu_a
    z = np.abs(rotation(eta)[2, :])  # |R' e3|
    force = z * (veh.weight + veh.buoyancy)
    moment = _cross_mag(np.abs(veh.r_g), z * veh.weight) + _cross_mag(
        np.abs(veh.r_b), z * veh.buoyancy
    )
    return c_nu + d_nu + np.concatenate([force, moment])


def law_magnitude(veh: Vehicle, M_abs: Array, eta: npt.ArrayLike, nu: npt.ArrayLike,
                  a_abs: npt.ArrayLike, w_hat: npt.ArrayLike) -> Array:
    """|M J^-1 (a - J_dot nu) + n - W_hat|_abs given |a|_abs (the commanded acceleration)."""
    eta = np.asarray(eta, dtype=float)
    nu_a = np.abs(np.asarray(nu, dtype=float))
    R_a, T_a = np.abs(rotation(eta)), np.abs(t_matrix(eta))
    # J_dot nu = [R (omega x v); (dT/dphi phi_dot + dT/dtheta theta_dot) omega]
    rates = T_a @ nu_a[3:]
    dphi, dtheta = (np.abs(x) for x in _t_partials(eta))
    jdn = np.concatenate([R_a @ _cross_mag(nu_a[3:], nu_a[:3]),
                          (dphi * rates[0] + dtheta * rates[1]) @ nu_a[3:]])
    nud = np.abs(J_inv(eta)) @ (np.asarray(a_abs) + jdn)
    return M_abs @ nud + residual_magnitude(veh, M_abs, eta, nu) + np.abs(w_hat)


def eta_dot_magnitude(eta: npt.ArrayLike, nu: npt.ArrayLike) -> Array:
    """|J(eta) nu|_abs."""
    return np.abs(J(eta)) @ np.abs(np.asarray(nu, dtype=float))


# ------------------------------------------------------------------------------------------
# the controller


UNIT_ROUNDOFF = {"double": 2.0**-53, "float": 2.0**-24}


class OracleStep:
    """One accepted step of :class:`OracleController`: values and their rounding bounds
    (``*_bound``: componentwise bounds on |C - oracle| for the build the oracle was made
    for), and what the step exercised (wrapped angles, clamp, anti-windup hold)."""

    eta_used: Array
    nu_used: Array
    eta_used_bound: Array
    nu_used_bound: Array
    tau: Array
    tau_bound: Array
    w_hat: Array
    w_hat_bound: Array
    stage: Array
    stage_bound: Array
    integral: Array
    integral_bound: Array
    wrapped: bool  #: an angle error was outside (-pi, pi] before wrapping
    clamped: bool  #: the integral hit its clamp on some axis
    held: bool  #: anti-windup: the integral was held whole (every axis limited last step)
    projected: bool  #: anti-windup on some axes only: the increment lost the limited axes
    primed: bool  #: the observer differenced against a stored sample (not a re-prime step)
    pose_filtered: bool  #: the pose pre-filter ran
    pose_wrapped: bool  #: an angle difference of the pose filter was outside (-pi, pi]
    vel_filtered: bool  #: the velocity pre-filter ran


class OracleController:
    """The controller contract (ctrl.h, docs/theory.md) in numpy, for one kind.

    Per step, in order: the pitch margin on the measured pitch (refused beyond it); the
    pre-filters unless the step re-primes (pose: eta_p = eta_f + h J(eta_f) nu_k, eta_f_k =
    eta_k + (1 - alpha)(eta_p - eta_k), alpha = 1 - exp(-K_c h), angle differences wrapped;
    velocity: nu_f_k = nu_k + phi_v (nu_f_{k-1} - nu_k)); the pitch margin on the filtered
    pose; the law at the used pose and velocity, with e = eta - eta_r wrapped; for the DOB
    kinds the observer (held while re-priming); for I-MPC the integral
    I_k = clamp(I_{k-1} + dI_k, +-integral_limit) with conditional integration per axis:
    dI_k the solution of J(eta)' dI = P J(eta)' e_k h (P zero on the body axes the last
    accepted step's allocation fell short on, one elsewhere; solved here with
    numpy.linalg.solve, not with an explicit inverse), so e_k h when nothing was limited and
    0 when every axis was. A refused step changes nothing but sets re-prime; the integral
    is held over it.

    ``step(..., at=(eta_used, nu_used))`` evaluates the law and the observer at the pose and
    velocity the C reports it used (its filters are compared on their own: the pose filter
    from the C's previous pose, the velocity filter recursively), so that the law's bound is
    that of one step.
    """

    #: roundings along the longest path of each computation, per implementation (C, numpy),
    #: counted on c_src/ctrl.c, msv_internal.h and on this file, then rounded up:
    #: law: trig 1 + tan/1-over-cos 2 + T entries 2, J nu 3 (8), - eta_dot_r (9), x k1
    #:   (10, k1 itself 2 in the float build: 12), J_dot nu (dT entries 5 x rates 8 + 3:
    #:   ~18), the 4-term a - J_dot nu (21), J^-1 (entries 3 + 3: 27), M entries (the float
    #:   build forms M: 6) and the 6-term product (27 + 7 + 6 = 40) and + n - W_hat (42);
    #:   n: C nu from M nu (13 + M 6), D nu 3, g 8, sums 3 (~25). numpy: J^-1 and M J^-1
    #:   as full products, the same order of magnitude. 48 for both.
    #: residual r_k: M nu (6 + M 6) twice, difference, / h, + n - B T (n 25, B T 8 + B 6):
    #:   ~30 -> 32.   filter update (phi S, (1 - phi) r, sum, 1 - phi): 4.
    #: error e: difference 1, wrap (sin, cos, atan2 of C, or ceil and 2 pi k here) 4 -> 6.
    #: integral update (e h, sum): 2.   K_I J' I: J entries 5, 3-term sum, x K_I: 10.
    #: per-axis increment (C: J' (entries 5, 3-term sum 3), J'^-1 (entries 3, 3-term sum 3);
    #:   numpy: J' 5 + 3 and an LU solve of a 6 x 6 block-diagonal system, ~ 8): 16.
    #: pose filter (J nu 8, x h, + eta_f, - eta, wrap 4, x (1 - alpha) with 1 - alpha
    #:   formed in two roundings, + eta): 20.   velocity filter: 4.
    ROUNDINGS: ClassVar[dict[str, int]] = {
        "law": 48, "residual": 32, "filter": 4, "error": 6, "integral": 2,
        "integral_law": 10, "project": 16, "pose": 20, "velocity": 4,
    }

    def __init__(
        self,
        veh: Vehicle,
        kind: str,
        h: float,
        *,
        precision: str = "double",
        Tp: float = 2.0,
        bandwidth: float | npt.ArrayLike = 70.0,
        order: int = 1,
        k_i: float = 50.0,
        integral_limit: float = 1000.0,
        c_s: float = 5.0,
        k_s: float = 0.5,
        boundary_layer: float = 0.0,
        pitch_limit: float = np.deg2rad(80.0),
        pose_filter_gain: float | npt.ArrayLike = 0.0,
        velocity_filter_bandwidth: float | npt.ArrayLike = 0.0,
    ) -> None:
        if kind not in ("dob-mpc", "i-mpc", "dob-smc"):
            raise ValueError(f"unknown kind {kind!r}")
        if kind == "dob-smc" and boundary_layer <= 0.0:
            # sign() is discontinuous at eps = 0: a rounding bound cannot cover it
            raise ValueError("the oracle's bounds need a boundary layer > 0 for dob-smc")
        self.veh, self.kind, self.h = veh, kind, float(h)
        self.M = mass_matrix(veh)
        self.M_abs = mass_magnitude(veh)
        self.k0, self.k1 = mpc_gains(Tp)
        self.k_i, self.lim = float(k_i), float(integral_limit)
        self.c_s, self.k_s, self.layer = float(c_s), float(k_s), float(boundary_layer)
        self.pitch_limit = float(pitch_limit)
        self.ndob = OracleNDOB(bandwidth, h, order)
        kc = np.broadcast_to(np.asarray(pose_filter_gain, dtype=float), (6,))
        bv = np.broadcast_to(np.asarray(velocity_filter_bandwidth, dtype=float), (6,))
        self.pose_on, self.vel_on = kc > 0.0, bv > 0.0
        self.keep = np.exp(-kc * h)  # 1 - alpha
        self.phi_v = np.exp(-bv * h)
        # one rounding budget per C build, plus the numpy side's in double
        uc, uo = UNIT_ROUNDOFF[precision], UNIT_ROUNDOFF["double"]
        self._u = {k: m * (uc + uo) for k, m in self.ROUNDINGS.items()}
        # exp(-x) with x = lambda h rounded once: relative error (1 + x) u + 1 ulp, per side
        self._dphi = (2.0 + self.ndob.lam * h) * (uc + uo) * self.ndob.phi
        self._dphi_v = (2.0 + bv * h) * (uc + uo) * self.phi_v
        self.reset()

    def reset(self) -> None:
        """Init / reset: integral, observer and filters cleared, re-prime set."""
        self.ndob.reset()
        self.reprime = True
        self.integral = np.zeros(6)
        self.integral_b = np.zeros(6)
        self.w_b = np.zeros(6)
        self.stage_b = np.zeros(6)
        self.nu_f = np.zeros(6)  # the velocity filter's state: nu used at the last step
        self.nu_f_b = np.zeros(6)
        self.n_prev = np.zeros(6)
        self.n_prev_abs = np.zeros(6)
        self.nu_prev_abs = np.zeros(6)

    def skip(self) -> None:
        """A missing or failed sample: the next good one re-primes."""
        self.reprime = True

    def _filters(self, eta: Array, nu: Array, eta_f_prev: Array | None) -> tuple[
            Array, Array, Array, Array, bool, bool]:
        """(eta_used, nu_used, their bounds, pose filtered, velocity filtered)."""
        self._pose_wrapped = False
        eta_u, nu_u = eta.copy(), nu.copy()
        eta_b, nu_b = np.zeros(6), np.zeros(6)
        pose = bool(not self.reprime and self.pose_on.any())
        vel = bool(not self.reprime and self.vel_on.any())
        if pose:
            assert eta_f_prev is not None, "the pose filter is checked from the C's last pose"
            rate = J(eta_f_prev) @ nu
            d = eta_f_prev + self.h * rate - eta
            d_abs = np.abs(eta_f_prev) + self.h * eta_dot_magnitude(eta_f_prev, nu) + np.abs(eta)
            d[3:] = wrap_angle(d[3:])
            d_abs[3:] += 2.0 * np.pi  # the wrap's multiple of 2 pi
            on = self.pose_on
            self._pose_wrapped = bool(np.any((np.abs(d[3:] - (eta_f_prev + self.h * rate
                                                             - eta)[3:]) > 0.0) & on[3:]))
            eta_u[on] = eta[on] + self.keep[on] * d[on]
            eta_b[on] = self._u["pose"] * (np.abs(eta[on]) + d_abs[on])
        if vel:
            on = self.vel_on
            diff = self.nu_f - nu
            nu_u[on] = nu[on] + self.phi_v[on] * diff[on]
            nu_b[on] = (self.phi_v[on] * self.nu_f_b[on]
                        + self._u["velocity"] * (np.abs(nu[on]) + self.phi_v[on]
                                                 * (np.abs(self.nu_f[on]) + np.abs(nu[on])))
                        + self._dphi_v[on] * np.abs(diff[on]))
        return eta_u, nu_u, eta_b, nu_b, pose, vel

    def step(
        self,
        eta: npt.ArrayLike,
        nu: npt.ArrayLike,
        eta_r: npt.ArrayLike,
        eta_dot_r: npt.ArrayLike,
        eta_ddot_r: npt.ArrayLike,
        *,
        tau_applied: npt.ArrayLike,
        tau_applied_abs: npt.ArrayLike,
        limited: int,
        eta_f_prev: npt.ArrayLike | None = None,
        at: tuple[npt.ArrayLike, npt.ArrayLike] | None = None,
    ) -> OracleStep | None:
        """One step; None when the pitch margin refuses it (re-prime set, nothing else
        changed).

        tau_applied: B T of the thrust applied since the last accepted step (its magnitude
        |B| |T| in tau_applied_abs); limited: the axes that step's allocation fell short on
        (bit j: body axis j, its axis_limited);
        eta_f_prev: the pose the C used at the last accepted step (pose filter on);
        at: evaluate the law and the observer there (see the class docstring).
        """
        eta, nu = np.asarray(eta, dtype=float), np.asarray(nu, dtype=float)
        eta_r, eta_dot_r = np.asarray(eta_r, dtype=float), np.asarray(eta_dot_r, dtype=float)
        eta_ddot_r = np.asarray(eta_ddot_r, dtype=float)
        if pitch_beyond(eta[4], self.pitch_limit):
            self.reprime = True
            return None
        efp = None if eta_f_prev is None else np.asarray(eta_f_prev, dtype=float)
        eta_u, nu_u, eta_b, nu_b, pose, vel = self._filters(eta, nu, efp)
        if pose and pitch_beyond(eta_u[4], self.pitch_limit):
            self.reprime = True
            return None
        o = OracleStep()
        o.eta_used, o.nu_used, o.eta_used_bound, o.nu_used_bound = eta_u, nu_u, eta_b, nu_b
        o.pose_filtered, o.vel_filtered = pose, vel
        o.pose_wrapped = self._pose_wrapped
        ev, nv = (eta_u, nu_u) if at is None else (np.asarray(at[0], float),
                                                   np.asarray(at[1], float))
        u = self._u
        # the tracking error and its magnitude (the wrap adds its multiple of 2 pi)
        e_raw = ev - eta_r
        e = tracking_error(ev, eta_r)
        e_abs = np.abs(e_raw) + np.abs(e_raw - e)
        o.wrapped = bool(np.any(np.abs(e_raw[3:]) > np.pi))
        ed_abs = eta_dot_magnitude(ev, nv) + np.abs(eta_dot_r)
        n_k = residual(self.veh, self.M, ev, nv)
        n_abs = residual_magnitude(self.veh, self.M_abs, ev, nv)
        o.held = o.clamped = o.projected = False
        o.primed = False
        if self.kind == "i-mpc":
            w_hat, w_b = np.zeros(6), np.zeros(6)
            o.stage, o.stage_bound = np.zeros(6), np.zeros(6)
            integ, integ_b = self.integral.copy(), self.integral_b.copy()
            keep = np.array([not (limited >> j) & 1 for j in range(6)], dtype=float)
            o.held = not keep.any()
            o.projected = bool(keep.any() and not keep.all())
            if keep.all():
                integ_b += u["integral"] * (np.abs(integ) + 2.0 * np.abs(e) * self.h) + (
                    u["error"] * e_abs * self.h)
                integ = integ + e * self.h
            elif not o.held:
                jt = J(ev).T
                d = np.linalg.solve(jt, keep * (jt @ (e * self.h)))
                # first order: the error of e and the roundings of both products pass
                # |J'^-1| P |J'|; the sum adds its own
                amp = np.abs(np.linalg.inv(jt)) @ (keep[:, None] * np.abs(jt))
                integ_b += u["integral"] * (np.abs(integ) + 2.0 * np.abs(d)) + amp @ (
                    (u["error"] * e_abs + u["project"] * np.abs(e)) * self.h)
                integ = integ + d
            o.clamped = bool(np.any(np.abs(integ) > self.lim))
            integ = np.clip(integ, -self.lim, self.lim)  # 1-Lipschitz: the bound carries over
            o.integral, o.integral_bound = integ, integ_b
            a_abs = np.abs(eta_ddot_r) + self.k0 * e_abs + self.k1 * ed_abs
            tau = impc_tau(self.veh, self.M, ev, nv, eta_r, eta_dot_r, eta_ddot_r,
                           self.k0, self.k1, self.k_i, integ)
            jt_abs = np.abs(J(ev)).T
            tau_b = (u["law"] * law_magnitude(self.veh, self.M_abs, ev, nv, a_abs, w_hat)
                     + self.k_i * (jt_abs @ integ_b + u["integral_law"] * jt_abs @ np.abs(integ)))
        else:
            o.integral, o.integral_bound = np.zeros(6), np.zeros(6)
            w_hat, w_b = self._observer(nv, tau_applied, tau_applied_abs, o)
            if self.kind == "dob-mpc":
                a_abs = np.abs(eta_ddot_r) + self.k0 * e_abs + self.k1 * ed_abs
                tau = dob_mpc_tau(self.veh, self.M, ev, nv, eta_r, eta_dot_r, eta_ddot_r,
                                  self.k0, self.k1, w_hat)
            else:
                # sat(eps / layer) is (1 / layer)-Lipschitz: the error of eps enters K_s / layer
                eps_abs = ed_abs + self.c_s * e_abs
                a_abs = (np.abs(eta_ddot_r) + self.c_s * ed_abs + self.k_s
                         + self.k_s / self.layer * eps_abs)
                tau = smc_tau(self.veh, self.M, ev, nv, eta_r, eta_dot_r, eta_ddot_r,
                              self.c_s, self.k_s, w_hat, self.layer)
            tau_b = u["law"] * law_magnitude(self.veh, self.M_abs, ev, nv, a_abs, w_hat) + w_b
        o.tau, o.tau_bound, o.w_hat, o.w_hat_bound = tau, tau_b, w_hat, w_b
        # commit
        if self.kind == "i-mpc":
            self.integral, self.integral_b = o.integral, o.integral_bound
        self.nu_f, self.nu_f_b = nu_u, nu_b
        self.n_prev, self.n_prev_abs, self.nu_prev_abs = n_k, n_abs, np.abs(nv)
        self.reprime = False
        return o

    def _observer(self, nv: Array, tau_applied: npt.ArrayLike, tau_applied_abs: npt.ArrayLike,
                  o: OracleStep) -> tuple[Array, Array]:
        """The observer's step with the error recursion of its bound: a contraction,
        dX_k <= phi dX_{k-1} + (1 - phi) dIn_k + u_f (phi |X_{k-1}| + (1 - phi) |In_k|)
        + dphi |X_{k-1} - In_k| for each section X with input In."""
        nd, u = self.ndob, self._u
        phi, dphi = nd.phi, self._dphi
        if self.reprime or nd.nu_prev is None:
            nd.reprime()
            nd.step(self.M, nv, self.n_prev, tau_applied)  # held, stores nu
            o.stage, o.stage_bound = nd.stage.copy(), self.stage_b.copy()
            return nd.w_hat.copy(), self.w_b.copy()
        o.primed = True
        r = nd.residual(self.M, nv, self.n_prev, tau_applied)
        r_abs = (self.M_abs @ (np.abs(nv) + self.nu_prev_abs) / self.h + self.n_prev_abs
                 + np.abs(np.asarray(tau_applied_abs)))
        r_b = u["residual"] * r_abs
        s_prev, w_prev = nd.stage.copy(), nd.w_hat.copy()
        nd.step(self.M, nv, self.n_prev, tau_applied)
        if nd.order == 2:
            self.stage_b = (phi * self.stage_b + (1.0 - phi) * r_b
                            + u["filter"] * (phi * np.abs(s_prev) + (1.0 - phi) * np.abs(r))
                            + dphi * np.abs(s_prev - r))
            inp, inp_b = nd.stage, self.stage_b
        else:
            inp, inp_b = r, r_b
        self.w_b = (phi * self.w_b + (1.0 - phi) * inp_b
                    + u["filter"] * (phi * np.abs(w_prev) + (1.0 - phi) * np.abs(inp))
                    + dphi * np.abs(w_prev - inp))
        o.stage, o.stage_bound = nd.stage.copy(), self.stage_b.copy()
        return nd.w_hat.copy(), self.w_b.copy()
