"""The 6-DOF vehicle model of letter eq. (1), evaluated by the C library.

Conventions (Fossen/SNAME): ``eta = [x, y, z, phi, theta, psi]`` in NED (z down),
``nu = [u, v, w, p, q, r]`` in body axes, forces before moments, SI units. Every function
returns new float64 numpy arrays; ``precision="float"`` evaluates the single-precision build.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from msvctl._core import FloatArray, Precision, backend, check, get, put, vector
from msvctl.model.vehicle import Vehicle, vehicle_struct

__all__ = [
    "J",
    "J_dot",
    "J_inv",
    "coriolis",
    "damping",
    "mass_matrix",
    "residual",
    "restoring",
    "thruster_matrix",
]


def _real6(be_name: Precision, x: npt.ArrayLike, name: str):  # type: ignore[no-untyped-def]
    be = backend(be_name)
    arr = be.ffi.new("msv_real[6]")
    put(be, arr, vector(x, 6, name))
    return be, arr


def J(eta: npt.ArrayLike, precision: Precision = "double") -> FloatArray:
    """Kinematic transformation J(eta) = blockdiag(R_zyx, T_zyx), (6, 6).

    Raises ControllerError (MSV_E_GIMBAL) where |cos(theta)| < MSV_GIMBAL_COS_MIN.
    """
    be, e = _real6(precision, eta, "eta")
    out = be.ffi.new("msv_real[6][6]")
    check(be, be.lib.msv_model_J(e, out), "J(eta)")
    return get(be, out, (6, 6))


def J_inv(eta: npt.ArrayLike, precision: Precision = "double") -> FloatArray:
    """Inverse kinematics J(eta)^-1 = blockdiag(R', T^-1), regular for every pitch, (6, 6)."""
    be, e = _real6(precision, eta, "eta")
    out = be.ffi.new("msv_real[6][6]")
    check(be, be.lib.msv_model_J_inv(e, out), "J_inv(eta)")
    return get(be, out, (6, 6))


def J_dot(eta: npt.ArrayLike, nu: npt.ArrayLike, precision: Precision = "double") -> FloatArray:
    """Time derivative of J along the motion eta_dot = J(eta) nu, (6, 6)."""
    be, e = _real6(precision, eta, "eta")
    _, n = _real6(precision, nu, "nu")
    out = be.ffi.new("msv_real[6][6]")
    check(be, be.lib.msv_model_J_dot(e, n, out), "J_dot(eta, nu)")
    return get(be, out, (6, 6))


def mass_matrix(veh: Vehicle, precision: Precision = "double") -> FloatArray:
    """M = M_RB + M_A, (6, 6)."""
    be = backend(precision)
    out = be.ffi.new("msv_real[6][6]")
    check(be, be.lib.msv_model_mass_matrix(vehicle_struct(be, veh), out), "mass_matrix")
    return get(be, out, (6, 6))


def coriolis(veh: Vehicle, nu: npt.ArrayLike, precision: Precision = "double") -> FloatArray:
    """C(nu) = C_RB(nu) + C_A(nu), skew-symmetric parametrisation from M, (6, 6)."""
    be, n = _real6(precision, nu, "nu")
    m = be.ffi.new("msv_real[6][6]")
    put(be, m, mass_matrix(veh, precision))
    out = be.ffi.new("msv_real[6][6]")
    check(be, be.lib.msv_model_coriolis(m, n, out), "coriolis")
    return get(be, out, (6, 6))


def damping(veh: Vehicle, nu: npt.ArrayLike, precision: Precision = "double") -> FloatArray:
    """D(nu) = diag(d_lin + d_quad |nu|), (6, 6)."""
    be, n = _real6(precision, nu, "nu")
    out = be.ffi.new("msv_real[6][6]")
    check(be, be.lib.msv_model_damping(vehicle_struct(be, veh), n, out), "damping")
    return get(be, out, (6, 6))


def restoring(veh: Vehicle, eta: npt.ArrayLike, precision: Precision = "double") -> FloatArray:
    """Restoring forces and moments g(eta) from weight, buoyancy, r_g and r_b, (6,)."""
    be, e = _real6(precision, eta, "eta")
    out = be.ffi.new("msv_real[6]")
    check(be, be.lib.msv_model_restoring(vehicle_struct(be, veh), e, out), "restoring")
    return get(be, out, (6,))


def residual(
    veh: Vehicle, eta: npt.ArrayLike, nu: npt.ArrayLike, precision: Precision = "double"
) -> FloatArray:
    """Model residual n(eta, nu) = C(nu) nu + D(nu) nu + g(eta), (6,)."""
    be, e = _real6(precision, eta, "eta")
    _, n = _real6(precision, nu, "nu")
    m = be.ffi.new("msv_real[6][6]")
    put(be, m, mass_matrix(veh, precision))
    out = be.ffi.new("msv_real[6]")
    check(be, be.lib.msv_model_residual(vehicle_struct(be, veh), m, e, n, out), "residual")
    return get(be, out, (6,))


def thruster_matrix(veh: Vehicle, precision: Precision = "double") -> FloatArray:
    """Effectiveness matrix B (6 x n): column i = [u_i; r_i x u_i] with u_i normalised."""
    be = backend(precision)
    out = be.ffi.new(f"msv_real[6][{int(be.lib.MSV_MAX_THRUSTERS)}]")
    check(be, be.lib.msv_thruster_matrix(vehicle_struct(be, veh), out), "thruster_matrix")
    full = get(be, out, (6, int(be.lib.MSV_MAX_THRUSTERS)))
    return np.ascontiguousarray(full[:, : veh.n_thrusters])
