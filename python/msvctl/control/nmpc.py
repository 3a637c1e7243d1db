"""Online nonlinear MPC peers of the explicit law: controller kinds ``nmpc`` and ``dob-nmpc``.

The letter argues that its explicit MPC "alleviates the computational burden largely"
against MPC that optimises online, without measuring it. These controllers are that
online MPC, solved with CasADi and IPOPT (optional extra ``[nmpc]``), so that the two can
be compared in the same SIL, on the same scenarios, with the same metrics
(``msvctl bench``, docs/nmpc.md).

Problem solved at every sample t_k (horizon Tp = N h, h the controller period):

    min   sum_{j=1..N} h/2 (eta_j - eta_r(t_k + j h))' Q (eta_j - eta_r(t_k + j h))
        + sum_{j=0..N-1} h/2 r |T_j / s|^2
    s.t.  x_0 = [eta_k; nu_k],  x_{j+1} = RK4_h(x_j, T_j, W)   (multiple shooting)
          T_min <= T_j <= T_max   (when the scenario has thrust limits; failed thrusters 0)

the letter's objective (9) on the nominal model (1) (d = 0, nominal parameters), with a
small thrust cost (r on the thrust scaled by s) that makes the problem regular. The
reference over the horizon is the letter's Taylor prediction (15), eta_r + tau eta_dot_r +
tau^2/2 eta_ddot_r: the same information the explicit law gets. ``nmpc`` takes W = 0;
``dob-nmpc`` takes the NDOB's W_hat at t_k (the C observer of the DOB-MPC controller,
driven with the thrust the NMPC applied) as a constant over the horizon, so that
``dob-nmpc`` against ``dob-mpc`` isolates online optimisation from disturbance estimation.

The settings (weights, scaling, solver) are the ``[nmpc]`` table of a scenario, each key
defaulting to ``msvctl/nmpc_defaults.toml`` (see
:class:`~msvctl.scenario.nmpc_settings.NmpcSettings`). The NLP's
functions are generated as C by CasADi and compiled once with gcc -O3 into a user cache
directory (``$MSVCTL_CACHE_DIR``, else ``$XDG_CACHE_HOME/msvctl``, else ``~/.cache/msvctl``),
keyed by a hash of the generated source; ``codegen = false`` uses CasADi's own virtual
machine instead. CasADi is imported only when a controller is built.
"""

from __future__ import annotations

import dataclasses
import hashlib
import os
import shutil
import subprocess
import sys
import tempfile
import time
import warnings
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from msvctl.control.allocation import LostDirections
from msvctl.control.configure import c_controller_for
from msvctl.control.controller import Controller, StepOutput
from msvctl.control.interface import ControllerLike
from msvctl.errors import ConfigError, MsvError
from msvctl.model.vehicle import Vehicle
from msvctl.scenario.nmpc_settings import NmpcSettings

if TYPE_CHECKING:
    from msvctl._core import Precision
    from msvctl.scenario.scenario import Scenario

__all__ = [
    "NMPC_KINDS",
    "NmpcController",
    "NmpcUnavailable",
    "cache_dir",
    "casadi_available",
    "casadi_model",
    "make_nmpc",
    "nominal_matrices",
]

FloatArray = npt.NDArray[np.float64]

#: The controller kinds of this module.
NMPC_KINDS = ("nmpc", "dob-nmpc")

#: Length of the NLP's parameter vector: x_k, eta_r, eta_dot_r, eta_ddot_r, W, q, r.
N_PARAMS = 43


class NmpcUnavailable(MsvError):
    """CasADi (the optional extra ``[nmpc]``) is not installed."""


def casadi_available() -> bool:
    """Whether CasADi can be imported (``pip install "msvctl[nmpc]"``)."""
    try:
        import casadi  # noqa: F401
    except ImportError:
        return False
    return True


def _casadi() -> Any:
    try:
        import casadi
    except ImportError as exc:
        raise NmpcUnavailable(
            'the nmpc controllers need CasADi: pip install "msvctl[nmpc]" (casadi>=3.6)'
        ) from exc
    return casadi


# ---------------------------------------------------------------------------------------
# The nominal model in CasADi
# ---------------------------------------------------------------------------------------


def nominal_matrices(veh: Vehicle) -> tuple[FloatArray, FloatArray]:
    """M = M_RB + M_A (6, 6) and B (6, n) from the vehicle's data, in numpy (the same
    formulas as c_src/model.c and c_src/alloc.c; tests compare them with the C values)."""
    m = veh.mass
    rg = np.asarray(veh.r_g, dtype=float)
    s = np.array([[0.0, -rg[2], rg[1]], [rg[2], 0.0, -rg[0]], [-rg[1], rg[0], 0.0]])
    mrb = np.zeros((6, 6))
    mrb[:3, :3] = m * np.eye(3)
    mrb[:3, 3:] = -m * s
    mrb[3:, :3] = m * s
    mrb[3:, 3:] = np.asarray(veh.inertia_cg) - m * s @ s
    M = mrb + np.asarray(veh.added_mass)
    n = veh.n_thrusters
    B = np.zeros((6, n))
    for i in range(n):
        u = np.asarray(veh.thruster_dir[i], dtype=float)
        u = u / np.linalg.norm(u)
        B[:3, i] = u
        B[3:, i] = np.cross(np.asarray(veh.thruster_pos[i], dtype=float), u)
    return M, B


def casadi_model(veh: Vehicle) -> Any:
    """The nominal model (1) as a CasADi function ``f(x, T, W) -> x_dot``.

    x = [eta; nu] (12), T thrust (n, N), W lumped disturbance (6): eta_dot = J(eta) nu,
    nu_dot = M^-1 (B T + W - C(nu) nu - D(nu) nu - g(eta)), with C the skew-symmetric
    parametrisation from M, D = diag(d_lin + d_quad |nu|) and g Fossen's restoring vector,
    all from the vehicle's data (as c_src/model.c).
    """
    ca = _casadi()
    M, B = nominal_matrices(veh)
    Minv = np.linalg.inv(M)
    n = veh.n_thrusters
    x = ca.SX.sym("x", 12)
    T = ca.SX.sym("T", n)
    W = ca.SX.sym("W", 6)
    eta, nu = x[:6], x[6:]
    ph, th, ps = eta[3], eta[4], eta[5]
    cph, sph, cth, sth = ca.cos(ph), ca.sin(ph), ca.cos(th), ca.sin(th)
    cps, sps = ca.cos(ps), ca.sin(ps)
    R = ca.vertcat(
        ca.horzcat(cps * cth, -sps * cph + cps * sth * sph, sps * sph + cps * cph * sth),
        ca.horzcat(sps * cth, cps * cph + sph * sth * sps, -cps * sph + sth * sps * cph),
        ca.horzcat(-sth, cth * sph, cth * cph),
    )
    v, w = nu[:3], nu[3:]
    eta_dot = ca.vertcat(
        R @ v,
        w[0] + sph * sth / cth * w[1] + cph * sth / cth * w[2],
        cph * w[1] - sph * w[2],
        sph / cth * w[1] + cph / cth * w[2],
    )
    ab = ca.mtimes(ca.DM(M), nu)
    a, b = ab[:3], ab[3:]
    c_nu = ca.vertcat(-ca.cross(a, w), -ca.cross(a, v) - ca.cross(b, w))
    # C(nu) nu = [-S(a) w; -S(a) v - S(b) w] = [-(a x w); -(a x v) - (b x w)]
    d_nu = (ca.DM(veh.d_lin) + ca.DM(veh.d_quad) * ca.fabs(nu)) * nu
    wmb = veh.weight - veh.buoyancy
    mom = np.asarray(veh.r_g) * veh.weight - np.asarray(veh.r_b) * veh.buoyancy
    dx, dy, dz = (float(z) for z in mom)
    g = ca.vertcat(
        wmb * sth,
        -wmb * cth * sph,
        -wmb * cth * cph,
        -dy * cth * cph + dz * cth * sph,
        dz * sth + dx * cth * cph,
        -dx * cth * sph - dy * sth,
    )
    nu_dot = ca.mtimes(ca.DM(Minv), ca.mtimes(ca.DM(B), T) + W - c_nu - d_nu - g)
    return ca.Function("msv_f", [x, T, W], [ca.vertcat(eta_dot, nu_dot)], ["x", "T", "W"], ["xdot"])


# ---------------------------------------------------------------------------------------
# The NLP and its solver
# ---------------------------------------------------------------------------------------


def cache_dir() -> Path:
    """Where compiled NLP code is kept: ``$MSVCTL_CACHE_DIR``, else
    ``$XDG_CACHE_HOME/msvctl/nmpc``, else ``~/.cache/msvctl/nmpc``."""
    env = os.environ.get("MSVCTL_CACHE_DIR")
    if env:
        return Path(env)
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "msvctl" / "nmpc"


@dataclasses.dataclass
class _Problem:
    solver: Any
    n_x: int
    n_w: int
    n_g: int
    N: int
    n: int
    codegen: bool
    build_time: float


def _build_problem(
    veh: Vehicle, dt: float, N: int, settings: NmpcSettings, scale: float
) -> _Problem:
    ca = _casadi()
    t0 = time.perf_counter()
    n = veh.n_thrusters
    f = casadi_model(veh)
    # one shooting interval: rk4_substeps RK4 steps with the thrust held (ZOH)
    x = ca.SX.sym("x", 12)
    u = ca.SX.sym("u", n)
    W = ca.SX.sym("W", 6)
    m = settings.rk4_substeps
    hs = dt / m
    xe = x
    for _ in range(m):
        k1 = f(xe, scale * u, W)
        k2 = f(xe + hs / 2 * k1, scale * u, W)
        k3 = f(xe + hs / 2 * k2, scale * u, W)
        k4 = f(xe + hs * k3, scale * u, W)
        xe = xe + hs / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    F = ca.Function("msv_rk4", [x, u, W], [xe])
    # decision variables, interleaved for a banded KKT matrix: x_0 u_0 x_1 u_1 ... x_N; the
    # N intervals are one mapped call of F (the generated code holds F and its derivatives
    # once, not N copies)
    blk = 12 + n
    # MX for generated code (compact: F and its derivatives once); SX for CasADi's virtual
    # machine (the whole NLP inlined, evaluated fastest there)
    sym = ca.MX if settings.codegen else ca.SX
    wv = sym.sym("w", N * blk + 12)
    Z = ca.reshape(wv[: N * blk], blk, N)
    X = ca.horzcat(Z[:12, :], wv[N * blk :])
    U = Z[12:, :]
    # parameters: x_k (12), eta_r, eta_dot_r, eta_ddot_r (18), W (6), the weights q (6) and
    # r (1): one compiled NLP serves every weight
    P = sym.sym("p", N_PARAMS)
    x0, r0, r1, r2, Wp = P[:12], P[12:18], P[18:24], P[24:30], P[30:36]
    qp, rp = P[36:42], P[42]
    taus = (np.arange(1, N + 1) * dt).reshape(1, N)
    ref = ca.repmat(r0, 1, N) + ca.mtimes(r1, ca.DM(taus)) + ca.mtimes(r2, ca.DM(taus**2 / 2))
    e = X[:6, 1:] - ref
    J = dt / 2 * ca.sum1(ca.sum2(ca.repmat(qp, 1, N) * e**2))
    J = J + dt / 2 * rp * ca.sumsqr(U)
    Xn = F.map(N)(X[:, :N], U, ca.repmat(Wp, 1, N))
    g = [X[:, 0] - x0, ca.vec(Xn - X[:, 1:])]
    nlp = {"x": wv, "p": P, "f": J, "g": ca.vertcat(*g)}
    opts: dict[str, Any] = {
        "print_time": False,
        "ipopt": {
            "print_level": 0,
            "sb": "yes",
            "max_iter": settings.max_iter,
            "tol": settings.tol,
            "hessian_approximation": settings.hessian,
            # no gradient-based NLP scaling: saves its evaluations at every solve and does
            # not change the solution (the problem is scaled by the thrust scale s)
            "nlp_scaling_method": "none",
            "mu_strategy": settings.mu_strategy,
        },
    }
    if settings.warm_start_duals:
        opts["ipopt"].update(
            {
                "warm_start_init_point": "yes",
                "warm_start_bound_push": 1e-9,
                "warm_start_mult_bound_push": 1e-9,
                "mu_init": 1e-4,
            }
        )
    used_codegen = False
    solver = None
    if settings.codegen:
        lib = _compiled(ca.nlpsol("msv_nmpc", "ipopt", nlp, opts))
        if lib is not None:
            solver = ca.nlpsol("msv_nmpc", "ipopt", str(lib), opts)
            used_codegen = True
    if solver is None:  # CasADi's virtual machine on the expanded (SX) graph
        solver = ca.nlpsol(
            "msv_nmpc", "ipopt", nlp if not settings.codegen else _expanded(nlp), opts
        )
    n_w = int(nlp["x"].numel())
    return _Problem(
        solver, 12, n_w, int(nlp["g"].numel()), N, n, used_codegen, time.perf_counter() - t0
    )


def _expanded(nlp: dict[str, Any]) -> dict[str, Any]:
    """The MX NLP as SX (the fallback when no C compiler is found)."""
    ca = _casadi()
    f = ca.Function("nlp", [nlp["x"], nlp["p"]], [nlp["f"], nlp["g"]]).expand()
    x = ca.SX.sym("w", nlp["x"].numel())
    p = ca.SX.sym("p", nlp["p"].numel())
    fo, go = f(x, p)
    return {"x": x, "p": p, "f": fo, "g": go}


def _compiled(solver: Any) -> Path | None:
    """The NLP's generated C compiled to a shared library in :func:`cache_dir` (once per
    distinct source), or None (with a warning) when no C compiler is found or the build
    fails: the caller then falls back to CasADi's virtual machine."""
    cc = os.environ.get("CC", "gcc")
    if shutil.which(cc) is None:
        warnings.warn(f"msvctl.control.nmpc: no C compiler {cc!r}; using CasADi's VM", stacklevel=3)
        return None
    with tempfile.TemporaryDirectory() as tmp:
        src = Path(tmp) / "msv_nmpc.c"
        cwd = os.getcwd()
        try:
            os.chdir(tmp)
            solver.generate_dependencies("msv_nmpc.c")
        finally:
            os.chdir(cwd)
        key = hashlib.sha256(src.read_bytes() + cc.encode() + b" -O3").hexdigest()[:20]
        out = cache_dir() / f"msv_nmpc_{key}.so"
        if out.is_file():
            return out
        sys.stderr.write(
            f"msvctl.control.nmpc: compiling the NLP with {cc} -O3 (once; minutes), "
            f"cached as {out}\n"
        )
        part = Path(tmp) / out.name
        try:
            subprocess.run(
                [cc, "-O3", "-fPIC", "-shared", str(src), "-o", str(part), "-lm"],
                check=True,
                capture_output=True,
            )
            out.parent.mkdir(parents=True, exist_ok=True)
            # copy next to the target, then an atomic rename: concurrent builders (campaign
            # workers) never load a half-written library
            staged = out.with_name(f"{out.name}.{os.getpid()}.tmp")
            shutil.copyfile(part, staged)
            os.replace(staged, out)
        except (OSError, subprocess.CalledProcessError) as exc:
            detail = getattr(exc, "stderr", b"") or b""
            warnings.warn(
                f"msvctl.control.nmpc: compiling the generated NLP failed ({exc}; "
                f"{detail.decode(errors='replace')[:200]}); using CasADi's VM",
                stacklevel=3,
            )
            return None
    return out


def _vehicle_key(veh: Vehicle) -> str:
    h = hashlib.sha256()
    for name in ("mass", "weight", "buoyancy"):
        h.update(np.float64(getattr(veh, name)).tobytes())
    for name in (
        "inertia_cg",
        "r_g",
        "r_b",
        "added_mass",
        "d_lin",
        "d_quad",
        "thruster_pos",
        "thruster_dir",
    ):
        h.update(np.ascontiguousarray(getattr(veh, name), dtype=np.float64).tobytes())
    return h.hexdigest()


_PROBLEMS: dict[tuple[Any, ...], _Problem] = {}


def _problem(veh: Vehicle, dt: float, N: int, settings: NmpcSettings, scale: float) -> _Problem:
    """One built solver per (vehicle model, dt, N, scale, solver settings) in this process
    (the weights are parameters of the NLP)."""
    solver_keys = dataclasses.replace(settings, q=None, thrust_weight=1.0)
    key = (_vehicle_key(veh), dt, N, solver_keys, scale)
    if key not in _PROBLEMS:
        _PROBLEMS[key] = _build_problem(veh, dt, N, settings, scale)
    return _PROBLEMS[key]


# ---------------------------------------------------------------------------------------
# The controller
# ---------------------------------------------------------------------------------------


class NmpcController(ControllerLike):
    """Online NMPC (``kind="nmpc"``) or NMPC with the NDOB's W_hat (``"dob-nmpc"``).

    Same interface as :class:`msvctl.control.controller.Controller` as far as the SIL uses it
    (``step``, ``set_faults``, ``lost``, ``report_applied``, ``reset``). ``inner`` is a C
    DOB-MPC controller of the same configuration: its step checks the inputs (non-finite
    values, pitch limit: the same errors and safe output), gives the observer's W_hat (used
    by ``dob-nmpc`` only; it is told the thrust the NMPC applied) and the explicit thrust
    that seeds the first solve, and it keeps the fault set.

    Attributes (per step, appended): ``solve_times`` (s, wall time of the IPOPT call),
    ``iterations`` and ``solver_status`` (IPOPT's return status; a step whose solve did
    not converge still applies the returned thrust, clipped to the box, and counts in
    ``failures``).
    """

    def __init__(
        self,
        inner: Controller,
        kind: str,
        *,
        settings: NmpcSettings,
        Tp: float,
        Q: float,
        use_limits: bool,
    ) -> None:
        if kind not in NMPC_KINDS:
            raise ValueError(f"kind must be one of {NMPC_KINDS}, not {kind!r}")
        self.kind = kind
        self.inner = inner
        self.settings = settings
        veh = inner.vehicle
        self.vehicle = veh
        self.dt = inner.dt
        self.n_thrusters = n = veh.n_thrusters
        self.N = max(1, round(Tp / self.dt))
        self.q = np.asarray(settings.q if settings.q is not None else (Q,) * 6, dtype=float)
        lim = np.maximum(np.abs(veh.thrust_min), np.abs(veh.thrust_max))
        self.scale = float(
            settings.thrust_scale if settings.thrust_scale is not None else np.max(lim)
        )
        if not self.scale > 0.0:
            raise ConfigError(
                "nmpc.thrust_scale",
                "the vehicle has no thrust limits to scale by; give thrust_scale in N",
            )
        self.use_limits = use_limits
        self._prob = _problem(veh, self.dt, self.N, settings, self.scale)
        self._M, self._B = nominal_matrices(veh)
        self._failed = np.zeros(n, dtype=bool)
        self._set_bounds()
        self.solve_times: list[float] = []
        self.iterations: list[int] = []
        self.solver_status: list[str] = []
        self.failures = 0
        self._w: FloatArray | None = None
        self._lam_x: FloatArray | None = None
        self._lam_g: FloatArray | None = None

    @property
    def codegen(self) -> bool:
        """Whether the solver runs generated, compiled C (else CasADi's VM)."""
        return self._prob.codegen

    @property
    def build_time(self) -> float:
        """Seconds spent building (and compiling, unless cached) the solver."""
        return self._prob.build_time

    def _set_bounds(self) -> None:
        n, N = self.n_thrusters, self.N
        veh = self.vehicle
        if self.use_limits:
            lo, hi = veh.thrust_min / self.scale, veh.thrust_max / self.scale
        else:
            lo, hi = np.full(n, -np.inf), np.full(n, np.inf)
        lo = np.where(self._failed, 0.0, lo)
        hi = np.where(self._failed, 0.0, hi)
        blk_lo = np.concatenate([np.full(12, -np.inf), lo])
        blk_hi = np.concatenate([np.full(12, np.inf), hi])
        self._lbx = np.concatenate([np.tile(blk_lo, N), np.full(12, -np.inf)])
        self._ubx = np.concatenate([np.tile(blk_hi, N), np.full(12, np.inf)])
        self._ulo, self._uhi = lo * self.scale, hi * self.scale

    def _shift(self, v: FloatArray, blk: int, tail: int) -> FloatArray:
        body = v[: self.N * blk].reshape(self.N, blk)
        last = v[self.N * blk :]
        shifted = np.vstack([body[1:], body[-1:]])
        shifted[-1, :tail] = last
        return np.concatenate([shifted.ravel(), last])

    def step(
        self,
        eta: npt.ArrayLike,
        nu: npt.ArrayLike,
        eta_r: npt.ArrayLike,
        eta_dot_r: npt.ArrayLike,
        eta_ddot_r: npt.ArrayLike,
    ) -> StepOutput:
        """One NMPC step (solve and apply the first thrust of the horizon).

        Raises:
            ControllerError: as :meth:`Controller.step` for inputs the C step refuses
                (e.g. MSV_E_NONFINITE, MSV_E_PITCH); the safe output is zero thrust.
        """
        ref = self.inner.step(eta, nu, eta_r, eta_dot_r, eta_ddot_r)  # raises on bad input
        # the state the explicit law used: the measurement, or its pre-filtered value when
        # the scenario sets [controller] pose_filter_gain / velocity_filter_bandwidth
        e, v = ref.eta_used, ref.nu_used
        r0 = np.array(eta_r, dtype=float)
        # angles: the reference branch nearest the measurement (errors wrapped as metrics do)
        r0[3:] -= 2.0 * np.pi * np.round((r0[3:] - e[3:]) / (2.0 * np.pi))
        w_hat = ref.w_hat if self.kind == "dob-nmpc" else np.zeros(6)
        p = np.concatenate(
            [
                e,
                v,
                r0,
                np.asarray(eta_dot_r, float),
                np.asarray(eta_ddot_r, float),
                w_hat,
                self.q,
                [self.settings.thrust_weight],
            ]
        )
        n, N = self.n_thrusters, self.N
        blk = 12 + n
        if self._w is None:
            u0 = np.clip(ref.thrust, self._ulo, self._uhi) / self.scale
            body = np.empty((N, blk))
            for j in range(N):
                tau = j * self.dt
                body[j, :6] = r0 + tau * p[18:24] + tau**2 / 2 * p[24:30]
                body[j, 6:12] = v
                body[j, 12:] = u0
            w0 = np.concatenate([body.ravel(), body[-1, :12]])
            args: dict[str, Any] = {}
        else:
            w0 = self._shift(self._w, blk, 12)
            args = {}
            if self.settings.warm_start_duals and self._lam_x is not None:
                args = {
                    "lam_x0": self._shift(self._lam_x, blk, 12),
                    "lam_g0": np.concatenate([self._lam_g[12:], self._lam_g[-12:]]),
                }
        w0[:12] = p[:12]
        t0 = time.perf_counter()
        sol = self._prob.solver(x0=w0, p=p, lbx=self._lbx, ubx=self._ubx, lbg=0.0, ubg=0.0, **args)
        dt_solve = time.perf_counter() - t0
        stats = self._prob.solver.stats()
        w = np.asarray(sol["x"], dtype=float).ravel()
        self.solve_times.append(dt_solve)
        self.iterations.append(int(stats.get("iter_count", -1)))
        self.solver_status.append(str(stats.get("return_status", "")))
        if not stats.get("success", False):
            self.failures += 1
        if np.all(np.isfinite(w)):
            self._w = w
            self._lam_x = np.asarray(sol["lam_x"], dtype=float).ravel()
            self._lam_g = np.asarray(sol["lam_g"], dtype=float).ravel()
            thrust = np.clip(w[12 : 12 + n] * self.scale, self._ulo, self._uhi)
        else:  # keep the last good plan (shifted), or the explicit law's thrust
            thrust = np.clip(w0[12 : 12 + n] * self.scale, self._ulo, self._uhi)
            self._w = None
        self.inner.report_applied(thrust)
        tau = self._B @ thrust
        sat = 0
        if self.use_limits:
            tol = 1e-3 * self.scale
            at = (thrust >= self._uhi - tol) | (thrust <= self._ulo + tol)
            sat = int(sum(1 << i for i in range(n) if at[i] and not self._failed[i]))
        return StepOutput(
            thrust=thrust,
            tau=tau,
            tau_achieved=tau,
            w_hat=np.asarray(w_hat, dtype=float),
            sat_mask=sat,
            axis_limited=0,
            status=0,
            eta_used=ref.eta_used,
            nu_used=ref.nu_used,
        )

    def set_faults(self, failed: npt.ArrayLike) -> int:
        """Mark thrusters as failed (their thrust is held at 0); returns the DOF lost.

        Raises:
            ControllerError: ``MSV_E_NO_THRUST`` when every thruster is failed (the inner C
                controller's; the mask is applied here and there all the same).
        """
        from msvctl.control.allocation import fault_mask

        mask = fault_mask(failed, self.n_thrusters)
        self._failed = np.array([(mask >> i) & 1 for i in range(self.n_thrusters)], dtype=bool)
        self._set_bounds()
        return self.inner.set_faults(failed)

    def lost(self) -> LostDirections:
        """The wrench directions that the current fault set makes unreachable."""
        return self.inner.lost()

    def report_applied(self, thrust: npt.ArrayLike) -> None:
        """Tell the observer the thrust really applied over the last step."""
        self.inner.report_applied(thrust)

    def reset(self) -> None:
        """Clear the observer and the warm start (configuration kept)."""
        self.inner.reset()
        self._w = self._lam_x = self._lam_g = None


def make_nmpc(
    sc: Scenario, kind: str, vehicle: Vehicle | None = None, precision: Precision = "double"
) -> NmpcController:
    """The ``kind`` NMPC controller configured from the scenario's ``[controller]``,
    ``[allocation]`` and ``[nmpc]`` tables (the factory
    :data:`msvctl.control.factory.PYTHON_KINDS` registers)."""
    _casadi()
    inner = c_controller_for(sc, "dob-mpc", vehicle, precision)
    settings = sc.nmpc
    return NmpcController(
        inner,
        kind,
        settings=settings,
        Tp=sc.controller.Tp,
        Q=sc.controller.Q,
        use_limits=sc.thrust_limits,
    )
