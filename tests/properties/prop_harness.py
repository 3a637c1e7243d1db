"""Shared machinery of the property suite: strategies, a fine-grained SIL loop, batch model.

The loop advances the C plant one RK4 sub-step at a time, so every quantity the bounds of
``msvctl.sim.theory`` need (the lumped disturbance W inside each sample, the nominal residual n and
the law without W_hat along the trajectory) is available on the sub-step grid. The batch model
functions are vectorised numpy re-implementations of tests/oracle.py (checked against it in
test_prop_model.py), so the measured quantities never come from the C code under test.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt
from hypothesis import strategies as st

import msvctl
from msvctl.model.vehicle import PERTURBATION_GROUPS, Vehicle
from msvctl.scenario.disturbances import Disturbance, Harmonic
from msvctl.scenario.references import Reference

Array = npt.NDArray[np.float64]

VEHICLE = msvctl.load_vehicle("jiaolong")
PAPER = msvctl.load_scenario("paper")

# --------------------------------------------------------------------------------------------
# strategies


@st.composite
def harmonic_disturbances(
    draw: Any,
    max_harmonics: int = 3,
    amplitude_max: float = 400.0,
    omega_range: tuple[float, float] = (0.05, 1.5),
) -> Harmonic:
    """Bounded harmonic sums: 1..max_harmonics terms, per-axis amplitudes, frequencies, phases."""
    n = draw(st.integers(1, max_harmonics))
    amp = st.floats(-amplitude_max, amplitude_max, allow_nan=False)
    w = draw(st.lists(st.floats(*omega_range), min_size=n, max_size=n))
    a = draw(st.lists(st.floats(0.0, 2.0 * np.pi), min_size=n, max_size=n))
    A1 = draw(st.lists(st.lists(amp, min_size=6, max_size=6), min_size=n, max_size=n))
    A2 = draw(st.lists(st.lists(amp, min_size=6, max_size=6), min_size=n, max_size=n))
    return Harmonic(np.array(A1), np.array(A2), np.array(w), np.array(a))


@st.composite
def uncertainty_scales(draw: Any, percent: float = 10.0) -> dict[str, float]:
    """Per-group scale factors 1 +- percent/100 (Vehicle.perturbed)."""
    p = percent / 100.0
    return {g: draw(st.floats(1.0 - p, 1.0 + p)) for g in PERTURBATION_GROUPS}


def vectors6(lo: float, hi: float) -> st.SearchStrategy[Array]:
    """Six bounded finite floats."""
    return st.lists(st.floats(lo, hi), min_size=6, max_size=6).map(np.array)


# --------------------------------------------------------------------------------------------
# batch model (vectorised over the first axis)


def _rot(eta: Array) -> Array:
    ph, th, ps = eta[:, 3], eta[:, 4], eta[:, 5]
    cf, sf, ct, stt, cp, sp = np.cos(ph), np.sin(ph), np.cos(th), np.sin(th), np.cos(ps), np.sin(ps)
    R = np.empty((eta.shape[0], 3, 3))
    R[:, 0, 0] = cp * ct
    R[:, 0, 1] = -sp * cf + cp * stt * sf
    R[:, 0, 2] = sp * sf + cp * cf * stt
    R[:, 1, 0] = sp * ct
    R[:, 1, 1] = cp * cf + sf * stt * sp
    R[:, 1, 2] = -cp * sf + stt * sp * cf
    R[:, 2, 0] = -stt
    R[:, 2, 1] = ct * sf
    R[:, 2, 2] = ct * cf
    return R


def _tmat(eta: Array) -> tuple[Array, Array, Array, Array]:
    """T, T^-1, dT/dphi, dT/dtheta."""
    ph, th = eta[:, 3], eta[:, 4]
    cf, sf, ct, stt = np.cos(ph), np.sin(ph), np.cos(th), np.sin(th)
    tt = stt / ct
    n = eta.shape[0]
    T = np.zeros((n, 3, 3))
    T[:, 0, 0] = 1.0
    T[:, 0, 1] = sf * tt
    T[:, 0, 2] = cf * tt
    T[:, 1, 1] = cf
    T[:, 1, 2] = -sf
    T[:, 2, 1] = sf / ct
    T[:, 2, 2] = cf / ct
    Ti = np.zeros((n, 3, 3))
    Ti[:, 0, 0] = 1.0
    Ti[:, 0, 2] = -stt
    Ti[:, 1, 1] = cf
    Ti[:, 1, 2] = ct * sf
    Ti[:, 2, 1] = -sf
    Ti[:, 2, 2] = ct * cf
    dTf = np.zeros((n, 3, 3))
    dTf[:, 0, 1] = cf * tt
    dTf[:, 0, 2] = -sf * tt
    dTf[:, 1, 1] = -sf
    dTf[:, 1, 2] = -cf
    dTf[:, 2, 1] = cf / ct
    dTf[:, 2, 2] = -sf / ct
    dTt = np.zeros((n, 3, 3))
    dTt[:, 0, 1] = sf / ct**2
    dTt[:, 0, 2] = cf / ct**2
    dTt[:, 2, 1] = sf * stt / ct**2
    dTt[:, 2, 2] = cf * stt / ct**2
    return T, Ti, dTf, dTt


def _skew_apply(a: Array, b: Array) -> Array:
    return np.cross(a, b)


def batch_J_nu(eta: Array, nu: Array) -> Array:
    """eta_dot = J(eta) nu, (N, 6)."""
    R = _rot(eta)
    T, _, _, _ = _tmat(eta)
    return np.concatenate(
        [np.einsum("nij,nj->ni", R, nu[:, :3]), np.einsum("nij,nj->ni", T, nu[:, 3:])], axis=1
    )


def batch_residual(veh: Vehicle, M: Array, eta: Array, nu: Array) -> Array:
    """n = C(nu) nu + D(nu) nu + g(eta), (N, 6)."""
    ab = nu @ M.T
    a, b = ab[:, :3], ab[:, 3:]
    nu1, nu2 = nu[:, :3], nu[:, 3:]
    cn = np.concatenate([-np.cross(a, nu2), -np.cross(a, nu1) - np.cross(b, nu2)], axis=1)
    dn = (veh.d_lin + veh.d_quad * np.abs(nu)) * nu
    R = _rot(eta)
    z = R[:, 2, :]  # R' e3 in body axes
    f_g = veh.weight * z
    f_b = -veh.buoyancy * z
    force = f_g + f_b
    moment = np.cross(np.broadcast_to(veh.r_g, f_g.shape), f_g) + np.cross(
        np.broadcast_to(veh.r_b, f_b.shape), f_b
    )
    g = -np.concatenate([force, moment], axis=1)
    return cn + dn + g


def batch_law0(
    veh: Vehicle,
    M: Array,
    k0: float,
    k1: float,
    eta: Array,
    nu: Array,
    eta_r: Array,
    eta_dot_r: Array,
    eta_ddot_r: Array,
) -> Array:
    """tau_0 = M J^-1 (a - J_dot nu) + n with a = eta_ddot_r - k0 e - k1 e_dot (no W_hat)."""
    R = _rot(eta)
    _, Ti, dTf, dTt = _tmat(eta)
    w = nu[:, 3:]
    eta_dot = batch_J_nu(eta, nu)
    e = tracking_error(eta, eta_r)
    a = eta_ddot_r - k0 * e - k1 * (eta_dot - eta_dot_r)
    # J_dot nu = [R S(w) v ; (dT/dphi phi_dot + dT/dtheta theta_dot) w]
    jdn_lin = np.einsum("nij,nj->ni", R, np.cross(w, nu[:, :3]))
    Tdot = dTf * eta_dot[:, 3, None, None] + dTt * eta_dot[:, 4, None, None]
    jdn_ang = np.einsum("nij,nj->ni", Tdot, w)
    rhs = a - np.concatenate([jdn_lin, jdn_ang], axis=1)
    nud = np.concatenate(
        [np.einsum("nji,nj->ni", R, rhs[:, :3]), np.einsum("nij,nj->ni", Ti, rhs[:, 3:])], axis=1
    )
    return nud @ M.T + batch_residual(veh, M, eta, nu)


def tracking_error(eta: Array, eta_r: Array) -> Array:
    """eta - eta_r with the angles wrapped to (-pi, pi]."""
    e = eta - eta_r
    e[..., 3:] = -np.remainder(-e[..., 3:] + np.pi, 2.0 * np.pi) + np.pi
    return e


# --------------------------------------------------------------------------------------------
# the fine-grained loop


@dataclass
class Run:
    """A logged run on the controller grid (k) and on the RK4 sub-step grid (fine)."""

    dt: float
    n_sub: int
    t: Array  # (N + 1,)
    eta: Array  # (N + 1, 6)
    nu: Array  # (N + 1, 6)
    w_hat: Array  # (N, 6) estimate used at step k
    w_minus: Array  # (N + 1, 6) W(t_k^-) (thrust of the previous sample; zero thrust at k = 0)
    w_int: Array  # (N, n_sub + 1, 6) W on the sub-step grid of [t_k, t_k+1], thrust T_k
    thrust: Array  # (N, n)
    t_f: Array  # (N n_sub + 1,)
    eta_f: Array
    nu_f: Array
    eta_r_f: Array
    eta_dot_r_f: Array
    eta_ddot_r_f: Array
    exact_w: bool  # True: W = d exactly (no model uncertainty)

    @property
    def n_steps(self) -> int:
        return self.w_hat.shape[0]

    def observer_error(self) -> Array:
        """e_k = W(t_k^-) - W_hat_k, (N, 6)."""
        return self.w_minus[:-1] - self.w_hat

    def per_interval(self, x_f: Array) -> Array:
        """Fine-grid values grouped per sample: (N, n_sub + 1, ...)."""
        idx = np.arange(self.n_steps)[:, None] * self.n_sub + np.arange(self.n_sub + 1)[None, :]
        return x_f[idx]

    def in_sample_variation(self, x_f: Array) -> Array:
        """max over samples and sub-steps of |x(t) - x(t_k)|, per component."""
        g = self.per_interval(x_f)
        return np.max(np.abs(g - g[:, :1]), axis=(0, 1))

    def sigma_f(self) -> Array:
        """sigma = [eta - eta_r; J nu - eta_dot_r] on the fine grid, (N n_sub + 1, 12)."""
        e = tracking_error(self.eta_f, self.eta_r_f)
        ed = batch_J_nu(self.eta_f, self.nu_f) - self.eta_dot_r_f
        return np.concatenate([e, ed], axis=1)

    def measured_w_bounds(self) -> tuple[Array, Array, Array]:
        """(w_max, step_max, mean_dev_max) of the W actually seen (for uncertain plants).

        step: |W(t) - W(t_k^-)| for t in (t_k, t_k+1] (covers |W_k+1 - W_k| and the drift of W
        while T_k is held, including the jump of -dM nu_dot at t_k); mean_dev: |W(t_k+1^-) -
        W(t)| over the sample (>= |W_k+1 - mean W|).
        """
        wk = self.w_minus[:-1, None, :]
        step = np.max(np.abs(self.w_int - wk), axis=(0, 1))
        mean_dev = np.max(np.abs(self.w_int[:, -1:, :] - self.w_int), axis=(0, 1))
        w_max = np.maximum(np.max(np.abs(self.w_int), axis=(0, 1)), np.abs(self.w_minus).max(0))
        return w_max, step, mean_dev


def run_loop(
    truth: Vehicle,
    nominal: Vehicle,
    disturbance: Disturbance,
    reference: Reference,
    n_steps: int,
    *,
    dt: float,
    n_sub: int,
    eta0: Array,
    nu0: Array,
    controller: msvctl.Controller | None = None,
    open_loop_thrust: Array | None = None,
    bandwidth: Array | None = None,
) -> Run:
    """Closed loop (``controller``) or open loop (constant thrust, standalone C NDOB)."""
    plant = msvctl.Plant(truth, nominal)
    exact_w = truth is nominal
    h = dt / n_sub
    n_thr = nominal.n_thrusters
    N = n_steps
    t = np.arange(N + 1) * dt
    t_f = np.arange(N * n_sub + 1) * h
    eta_r_f, eta_dot_r_f, eta_ddot_r_f = reference.evaluate(t_f)
    t_stage = np.arange(2 * N * n_sub + 1) * (h / 2.0)
    d_stage = np.ascontiguousarray(disturbance.evaluate(t_stage))
    eta_f = np.empty((N * n_sub + 1, 6))
    nu_f = np.empty_like(eta_f)
    w_hat = np.zeros((N, 6))
    w_minus = np.zeros((N + 1, 6))
    w_int = np.zeros((N, n_sub + 1, 6))
    thrust = np.zeros((N, n_thr))
    eta, nu = np.array(eta0, dtype=float), np.array(nu0, dtype=float)
    eta_f[0], nu_f[0] = eta, nu
    _, w_minus[0] = plant.accel(eta, nu, np.zeros(n_thr), d_stage[0])
    ndob = None
    if controller is None:
        assert open_loop_thrust is not None and bandwidth is not None
        ndob = _StandaloneNDOB(nominal, bandwidth, dt)
        B = msvctl.model.thruster_matrix(nominal)
    for k in range(N):
        i0 = k * n_sub
        if controller is not None:
            out = controller.step(
                eta, nu, eta_r_f[i0], eta_dot_r_f[i0], eta_ddot_r_f[i0]
            )
            thrust[k], w_hat[k] = out.thrust, out.w_hat
        else:
            assert ndob is not None and open_loop_thrust is not None
            thrust[k] = open_loop_thrust
            w_hat[k] = ndob.step(eta, nu, B @ thrust[k])
        if exact_w:
            w_int[k, 0] = d_stage[2 * i0]
        else:
            _, w_int[k, 0] = plant.accel(eta, nu, thrust[k], d_stage[2 * i0])
        for j in range(n_sub):
            s = 2 * (i0 + j)
            eta, nu, w, _ = plant.step(eta, nu, thrust[k], d_stage[s : s + 3], h)
            eta_f[i0 + j + 1], nu_f[i0 + j + 1] = eta, nu
            w_int[k, j + 1] = w
        w_minus[k + 1] = w_int[k, -1]
    return Run(
        dt=dt,
        n_sub=n_sub,
        t=t,
        eta=eta_f[::n_sub],
        nu=nu_f[::n_sub],
        w_hat=w_hat,
        w_minus=w_minus,
        w_int=w_int,
        thrust=thrust,
        t_f=t_f,
        eta_f=eta_f,
        nu_f=nu_f,
        eta_r_f=eta_r_f,
        eta_dot_r_f=eta_dot_r_f,
        eta_ddot_r_f=eta_ddot_r_f,
        exact_w=exact_w,
    )


class _StandaloneNDOB:
    """The C observer (msv_ndob_*) driven directly, outside the controller."""

    def __init__(self, nominal: Vehicle, bandwidth: Array, dt: float) -> None:
        from msvctl._core import backend, check, get, put

        self._be = be = backend("double")
        self._check, self._get, self._put = check, get, put
        self._o = be.ffi.new("msv_ndob *")
        bw = be.ffi.new("msv_real[6]")
        put(be, bw, np.broadcast_to(np.asarray(bandwidth, dtype=float), (6,)))
        check(be, be.lib.msv_ndob_init(self._o, bw, float(dt)), "ndob init")
        self._M = be.ffi.new("msv_real[6][6]")
        put(be, self._M, msvctl.model.mass_matrix(nominal))
        self._veh = nominal
        self._nu = be.ffi.new("msv_real[6]")
        self._w = be.ffi.new("msv_real[6]")
        self._n = be.ffi.new("msv_real[6]")
        self._tau = be.ffi.new("msv_real[6]")

    def step(self, eta: Array, nu: Array, tau_applied: Array) -> Array:
        be, put, check = self._be, self._put, self._check
        put(be, self._nu, nu)
        check(be, be.lib.msv_ndob_estimate(self._o, self._M, self._nu, self._w), "estimate")
        w = self._get(be, self._w, (6,))
        put(be, self._n, msvctl.model.residual(self._veh, eta, nu))
        put(be, self._tau, tau_applied)
        check(be, be.lib.msv_ndob_commit(self._o, self._M, self._nu, self._n, self._tau), "commit")
        return w


def n_examples(ci_count: int) -> int:
    """Examples for a property: ``ci_count`` x max_examples / 25 of the loaded profile.

    ``ci_count`` is a weight, not the ci count: the ci profile (100 examples) runs
    4 x ci_count examples, nightly (400) 16 x, dev (5) ci_count / 5 (at least 1). The
    callers' weights are chosen with this factor (e.g. the closed-loop properties pass 25:
    100 examples under ci, the figure docs/theory.md's ratio table reports).
    """
    from hypothesis import settings

    return max(1, round(ci_count * settings.default.max_examples / 25))


# --------------------------------------------------------------------------------------------
# ratio bookkeeping: worst observed error / bound per property, printed at the end of the run

RATIOS: dict[str, list[float]] = {}


def record(name: str, ratio: float) -> None:
    """Keep the ratio of observed error to bound for the end-of-run summary."""
    RATIOS.setdefault(name, []).append(float(ratio))


def ratio_table() -> list[tuple[str, int, float, float]]:
    """(name, examples, worst ratio, median ratio) per recorded property."""
    return [
        (k, len(v), float(np.max(v)), float(np.median(v))) for k, v in sorted(RATIOS.items())
    ]


def state_except_reprime(ctrl: msvctl.Controller) -> bytes:
    """The controller's whole C state with the re-prime flag (``msv_ctrl.reprime``) left
    out: on an error the C step leaves everything else untouched (ctrl.h)."""
    ffi = ctrl.backend.ffi
    raw = ctrl.state_bytes()
    off, size = ffi.offsetof("msv_ctrl", "reprime"), ffi.sizeof("int")
    return raw[:off] + raw[off + size :]


def state_fields_bytes(ctrl: msvctl.Controller) -> bytes:
    """The controller's C state field by field, leaving out struct padding.

    Padding bytes are indeterminate in C (msv_alloc_init builds its struct in an
    uninitialised local), so only the fields' bytes are comparable across instances.
    """
    ffi = ctrl.backend.ffi
    raw = ctrl.state_bytes()
    spans: list[tuple[int, int]] = []

    def walk(ctype: Any, base: int) -> None:
        if ctype.kind == "struct":
            for _, f in ctype.fields:
                walk(f.type, base + f.offset)
        elif ctype.kind == "array":
            step = ffi.sizeof(ctype.item)
            for i in range(ctype.length):
                walk(ctype.item, base + i * step)
        else:
            spans.append((base, ffi.sizeof(ctype)))

    walk(ffi.typeof("msv_ctrl"), 0)
    return b"".join(raw[o : o + n] for o, n in spans)
