"""The C core against the independent numpy oracle (tests/oracle.py), double and float builds.

The model terms and the first step: agreement norm-wise relative, max|C - oracle| <= rtol *
max(|oracle|, floor). The double build must agree to 1e-12 (a few hundred ulps of the 6x6
products involved); the float build to 1e-4 (float epsilon 1.2e-7 times the condition of the
computations, ~1e2 at most here).

The step sequences (below ``in_precision``): componentwise a-priori rounding bounds, with
the pitch refusals, re-primes, wrapped angle errors, the I-MPC clamp and anti-windup each
engaged and counted (the worst |C - oracle| / bound seen is 0.01-0.11: ``pytest -s``).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import msvctl
import oracle
from msvctl import model
from msvctl.control.allocation import wrench_weight_matrix
from msvctl.control.controller import LIMITED_WRENCH_WEIGHTS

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


# --------------------------------------------------------------------------------------------
# step-by-step sequences against OracleController, with the a-priori rounding bounds of
# tests/oracle.py ("rounding bounds"): |C - oracle| <= gamma_m |f|_abs per component, m the
# roundings of the longest path in either implementation (OracleController.ROUNDINGS), with
# u = 2^-53 (double build) or 2^-24 (float build) for the C and 2^-53 for numpy. The float
# build gets its inputs and vehicle rounded to float first (the oracle computes the exact
# result of what the C received). The recursive states add up their one-step bounds: the
# observer's sections are contractions (dX_k <= phi dX_{k-1} + new rounding), the integral
# is non-expansive (the clamp is 1-Lipschitz), so over K compared steps its bound grows by
# K one-step bounds and no more.


def in_precision(x: np.ndarray, precision: str) -> np.ndarray:
    """x as the build stores it (float: rounded to the nearest float32)."""
    x = np.asarray(x, dtype=float)
    return x.astype(np.float32).astype(float) if precision == "float" else x.copy()


def vehicle_in(veh: msvctl.Vehicle, precision: str) -> msvctl.Vehicle:
    """The vehicle with every number as the build stores it."""
    if precision == "double":
        return veh
    f = {k: in_precision(getattr(veh, k), precision) for k in (
        "inertia_cg", "r_g", "r_b", "added_mass", "d_lin", "d_quad", "thruster_pos",
        "thruster_dir", "thrust_min", "thrust_max")}
    for k in ("mass", "weight", "buoyancy"):
        f[k] = float(in_precision(getattr(veh, k), precision))
    return dataclasses.replace(veh, **f)


@dataclasses.dataclass
class Counts:
    """What a driven sequence exercised, and the worst |C - oracle| / bound per quantity."""

    accepted: int = 0
    refused: int = 0
    wrapped: int = 0
    clamped: int = 0
    held: int = 0
    projected: int = 0
    integrated: int = 0
    primed: int = 0
    reprimed: int = 0
    pose: int = 0
    pose_wrapped: int = 0
    vel: int = 0
    worst: dict[str, float] = dataclasses.field(default_factory=dict)

    def check(self, name: str, got: np.ndarray, want: np.ndarray, bound: np.ndarray) -> None:
        err = np.abs(np.asarray(got, dtype=float) - want)
        ratio = float(np.max(err / np.maximum(bound, np.finfo(float).tiny)))
        self.worst[name] = max(self.worst.get(name, 0.0), ratio)
        assert np.all(err <= bound), (
            f"{name}: |C - oracle| {err} above the rounding bound {bound} "
            f"(step {self.accepted + self.refused})")


def drive(ctrl: msvctl.Controller, orc: oracle.OracleController, veh: msvctl.Vehicle,
          inputs: list[tuple[np.ndarray, ...]], limits: bool) -> Counts:
    """Steps the C controller and the oracle on the same inputs and compares every step:
    refusals (MSV_E_PITCH, zero thrust), the pose and velocity used, the observer (W_hat and
    the order-2 section), the integral and the commanded wrench. The oracle gets what it
    does not model from the C's last accepted step: the applied wrench B T and the axes its
    allocation fell short on, found here from their definition (alloc.h: |(B T)_j - tau_j|
    beyond MSV_ALLOC_SHORT_ULPS EPS (|tau_j| + max_i |T_i| z_j), z = sum_i |B_ji|, or with
    a full S the bound <U>^-1 r of what U^-1 carries, r_k = sum_i |(U B)_ki|, U'U = S S) and
    checked against axis_limited, as whether a thruster was at a limit is checked against
    sat_mask. With limits the controller's S is the default one (``"acceleration"``)."""
    c = Counts()
    B = oracle.thruster_matrix(veh)
    S = (wrench_weight_matrix(LIMITED_WRENCH_WEIGHTS, oracle.mass_matrix(veh),
                              check_diagonal=False)
         if limits else np.eye(6))
    U = np.abs(np.linalg.qr(S)[1])  # |U|, U upper triangular with U'U = S'S = S S
    r = np.abs(U @ B).sum(axis=1) if limits else np.abs(B).sum(axis=1)
    z = np.zeros(6)
    for j in range(5, -1, -1):  # <U>^-1 r by back substitution (<U>: U's comparison matrix)
        z[j] = (r[j] + U[j, j + 1:] @ z[j + 1:]) / U[j, j] if limits else r[j]
    last_t = np.zeros(veh.n_thrusters)
    limited, eta_f_prev = 0, None
    eps = float(np.finfo(np.float32 if ctrl.precision == "float" else np.float64).eps)
    short = float(ctrl.backend.lib.MSV_ALLOC_SHORT_ULPS) * eps
    for inp in inputs:
        try:
            out, err = ctrl.step(*inp), None
        except msvctl.ControllerError as e:
            out, err = None, e
        o = orc.step(*inp, tau_applied=B @ last_t, tau_applied_abs=np.abs(B) @ np.abs(last_t),
                     limited=limited, eta_f_prev=eta_f_prev,
                     at=None if out is None else (out.eta_used, out.nu_used))
        if o is None:
            assert err is not None and err.status_name == "MSV_E_PITCH", err
            assert np.all(err.output.thrust == 0.0)  # type: ignore[attr-defined]
            c.refused += 1
            continue
        assert out is not None, f"the C refused a step the oracle accepts: {err}"
        c.check("eta_used", out.eta_used, o.eta_used, o.eta_used_bound)
        c.check("nu_used", out.nu_used, o.nu_used, o.nu_used_bound)
        c.check("w_hat", out.w_hat, o.w_hat, o.w_hat_bound)
        c.check("stage", list(ctrl.cdata.ndob.stage), o.stage, o.stage_bound)
        c.check("integral", list(ctrl.cdata.integral), o.integral, o.integral_bound)
        c.check("tau", out.tau, o.tau, o.tau_bound)
        at_limit = (out.thrust >= veh.thrust_max) | (out.thrust <= veh.thrust_min)
        saturated = bool(limits and at_limit.any())
        # sat_mask: the bounds that limit the wrench; a thruster may end on a bound that
        # does not (the wrench met, every axis delivered)
        assert (out.sat_mask != 0) <= saturated, (out.thrust, out.sat_mask)
        assert saturated == (out.sat_mask != 0) or out.axis_limited == 0, (
            out.thrust, out.sat_mask, out.axis_limited)
        # B T here in double: within n EPS of the C's, far below the margin between the
        # roundings (a few EPS of the scale) and the shortfalls these inputs make
        miss = np.abs(B @ out.thrust - out.tau)
        scale = np.abs(out.tau) + np.max(np.abs(out.thrust)) * z
        limited = int(sum(1 << j for j in range(6) if miss[j] > short * scale[j]))
        assert limited == out.axis_limited, (miss / scale / eps, out.axis_limited)
        last_t, eta_f_prev = out.thrust, out.eta_used
        c.accepted += 1
        c.wrapped += o.wrapped
        c.clamped += o.clamped
        c.held += o.held
        c.projected += o.projected
        c.integrated += orc.kind == "i-mpc" and not o.held and not o.projected
        c.primed += o.primed
        c.reprimed += orc.kind != "i-mpc" and not o.primed
        c.pose += o.pose_filtered
        c.pose_wrapped += o.pose_wrapped
        c.vel += o.vel_filtered
    return c


PITCH_LIMIT = 0.7  # rad: the draws keep |theta| <= 0.55 or >= 0.85, away from the margin


def walk(rng: np.random.Generator, n: int, precision: str, *, refuse: bool = True,
         err_scale: float = 0.2, err_bias: float = 0.0,
         nu_scale: float = 1.0) -> list[tuple[np.ndarray, ...]]:
    """A random walk of the state with references around it (tracking errors
    N(err_bias, err_scale), halved for the angles): angle references shifted by whole turns
    (so that the wrap is needed), measured roll and heading reported a whole turn off with
    probability 0.2 (the same attitude: the pose filter's prediction must wrap) and, if
    ``refuse``, a pitch beyond PITCH_LIMIT at steps 9, 19, ... and 8, 28, ... (refused
    samples, alone and in pairs)."""
    eta = np.concatenate([rng.uniform(-50, 50, 3), rng.uniform(-np.pi, np.pi, 3)])
    eta[4] = 0.0
    nu = rng.uniform(-0.5, 0.5, 6) * nu_scale
    out = []
    for k in range(n):
        eta = eta + rng.normal(0, 0.05, 6)
        eta[4] = np.clip(eta[4], -0.55, 0.55)
        nu = np.clip(nu + rng.normal(0, 0.05, 6) * nu_scale, -2.0, 2.0)
        e = rng.normal(err_bias, err_scale, 6) * np.array([1, 1, 1, 0.5, 0.5, 0.5])
        eta_r = eta - e
        eta_r[3:] += 2.0 * np.pi * rng.integers(-1, 2, 3)
        m = eta.copy()
        if rng.random() < 0.2:
            m[[3, 5]] += 2.0 * np.pi * rng.choice([-1.0, 1.0], 2)
        if refuse and (k % 10 == 9 or k % 20 == 8):
            m[4] = rng.choice([-1.0, 1.0]) * rng.uniform(0.85, 1.4)
        deta_r, dd_r = rng.normal(0, 0.5, 6), rng.normal(0, 0.1, 6)
        out.append(tuple(in_precision(x, precision) for x in (m, nu, eta_r, deta_r, dd_r)))
    return out


def pair(veh: msvctl.Vehicle, kind: str, precision: str, limits: bool = False,
         **kw: object) -> tuple[msvctl.Controller, oracle.OracleController]:
    """The C controller and its oracle with the same settings (h as the build stores it)."""
    ctrl = msvctl.Controller(veh, kind, dt=0.05, Tp=2.0, pitch_limit=PITCH_LIMIT,
                             thrust_limits=limits, precision=precision, **kw)  # type: ignore[arg-type]
    names = {"observer_bandwidth": "bandwidth", "observer_order": "order"}
    okw = {names.get(k, k): v for k, v in kw.items()}
    orc = oracle.OracleController(vehicle_in(veh, precision), kind, ctrl.dt, precision=precision,
                                  pitch_limit=PITCH_LIMIT, **okw)  # type: ignore[arg-type]
    return ctrl, orc


@pytest.mark.parametrize("precision", PRECISIONS)
@pytest.mark.parametrize("kind", ["dob-mpc", "dob-smc", "i-mpc"])
def test_sequence_against_oracle(precision: str, kind: str, odd_vehicle: msvctl.Vehicle) -> None:
    """A random walk with wrapped angle references and refused samples (pitch beyond the
    limit): refusals, re-prime, observer, integral (with a clamp it reaches) and laws agree
    step by step within the rounding bounds."""
    rng = np.random.default_rng({"dob-mpc": 1, "dob-smc": 2, "i-mpc": 3}[kind])
    bw = np.array([70.0, 50.0, 30.0, 20.0, 10.0, 5.0])
    layer = 0.25 if kind == "dob-smc" else 0.0
    ctrl, orc = pair(odd_vehicle, kind, precision, observer_bandwidth=bw, c_s=5.0, k_s=0.5,
                     boundary_layer=layer, k_i=50.0, integral_limit=0.125)
    # I-MPC: a persistent error (0.3 m, 0.15 rad) fills the 0.125 clamp in about 8 steps
    bias = 0.3 if kind == "i-mpc" else 0.0
    c = drive(ctrl, orc, vehicle_in(odd_vehicle, precision),
              walk(rng, 60, precision, err_bias=bias), False)
    print(kind, precision, c)
    assert c.refused == 9 and c.accepted == 51, c
    assert c.wrapped >= 40, c
    if kind == "i-mpc":
        assert c.clamped >= 10, c  # the clamp is reached and held
    else:
        # re-primes: the first step and one after each refused run; the rest difference
        assert c.reprimed >= 6 and c.primed >= 40, c


def calm_and_hard(rng: np.random.Generator, n: int, precision: str) -> list[tuple[np.ndarray, ...]]:
    """Steps that alternate at random between calm (millimetre errors, level, slow: far
    inside the thrust limits) and hard (half-metre errors, fast, 0.3 rad attitudes: beyond
    them; one in five of these with a pitch beyond PITCH_LIMIT). Calm errors have a bias,
    so that the integral grows towards its clamp; every heading reference is a whole turn
    away from the measurement's branch (the wrap)."""
    out = []
    for _ in range(n):
        hard = rng.random() < 0.5
        s = 1.0 if hard else 0.0
        eta = np.concatenate([rng.uniform(-50, 50, 3),
                              rng.uniform(-0.01, 0.01, 2) + s * rng.uniform(-0.3, 0.3, 2),
                              rng.uniform(-np.pi, np.pi, 1)])
        nu = rng.normal(0, 0.01 + s, 6) * np.array([1, 1, 1, 0.2, 0.2, 0.2])
        e = (rng.normal(0.5, 0.3, 6) if hard else rng.normal(0.004, 0.002, 6)) * np.array(
            [1, 1, 1, 0.2, 0.2, 1])
        eta_r = eta - e
        eta_r[5] += 2.0 * np.pi * rng.choice([-1, 1])
        if hard and rng.random() < 0.2:
            eta[4] = rng.choice([-1.0, 1.0]) * rng.uniform(0.85, 1.4)
        z = np.zeros(6)
        out.append(tuple(in_precision(x, precision) for x in (eta, nu, eta_r, z, z)))
    return out


@pytest.mark.parametrize("precision", PRECISIONS)
def test_impc_anti_windup_and_clamp_against_oracle(precision: str, veh: msvctl.Vehicle) -> None:
    """I-MPC with the thrust limits on: the integral is held exactly at the steps that
    follow a saturated one and grows otherwise, up to its clamp; refusals hold it too."""
    rng = np.random.default_rng(5)
    ctrl, orc = pair(veh, "i-mpc", precision, limits=True, k_i=50.0, integral_limit=0.001)
    c = drive(ctrl, orc, vehicle_in(veh, precision), calm_and_hard(rng, 120, precision), True)
    print(precision, c)
    assert c.refused >= 5, c
    assert c.held >= 20 and c.integrated >= 20, c  # the anti-windup both ways
    assert c.clamped >= 20, c
    assert c.wrapped == c.accepted, c


def one_axis_hard(rng: np.random.Generator, n: int, precision: str) -> list[tuple[np.ndarray, ...]]:
    """Calm steps (millimetre errors, slow, tilted up to 0.05 rad, any heading); at every
    other one, one axis in turn has an error of 0.05 .. 1 m (or 0.01 .. 0.2 rad): beyond
    what its thrusters
    give on that axis and the axes they share, within them on the others, so that the
    allocation falls short on some axes and not on all."""
    out = []
    for k in range(n):
        eta = np.concatenate([rng.uniform(-50, 50, 3), rng.uniform(-0.05, 0.05, 2),
                              rng.uniform(-np.pi, np.pi, 1)])
        nu = rng.normal(0, 0.01, 6)
        e = rng.normal(0.004, 0.002, 6) * np.array([1, 1, 1, 0.2, 0.2, 1])
        if k % 2:
            j = (k // 2) % 6
            e[j] = rng.choice([-1.0, 1.0]) * rng.uniform(0.05, 1.0) * (1.0 if j < 3 else 0.2)
        eta_r = eta - e
        z = np.zeros(6)
        out.append(tuple(in_precision(x, precision) for x in (eta, nu, eta_r, z, z)))
    return out


@pytest.mark.parametrize("precision", PRECISIONS)
def test_impc_per_axis_integration_against_oracle(precision: str, veh: msvctl.Vehicle) -> None:
    """I-MPC with the thrust limits on and one axis at a time beyond them: the integral
    integrates per axis (ctrl.h: dI = J'^-1 P J' e h, the body axes the last step fell
    short on dropped), as the oracle's independent solve J' dI = P J' e h does, within the
    rounding bounds; the limited axes agree with their definition at every step."""
    rng = np.random.default_rng(7)
    ctrl, orc = pair(veh, "i-mpc", precision, limits=True, k_i=50.0, integral_limit=10.0)
    c = drive(ctrl, orc, vehicle_in(veh, precision), one_axis_hard(rng, 120, precision), True)
    print(precision, c)
    # some steps follow a partly limited one (the per-axis rule), some a free one
    assert c.projected >= 20 and c.integrated >= 20, c
