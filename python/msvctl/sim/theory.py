"""Error bounds of the implemented controller: the discrete NDOB and the letter's Theorem 1.

Everything here is pure numpy/scipy (no C extension) and follows ``docs/theory.md``, which
has the full derivations. Summary:

**Discrete observer (the one in c_src/ndob.c).** Per axis j, with phi = exp(-lambda h),

    W_hat_k = phi W_hat_{k-1} + (1 - phi) r_k,
    r_k     = M (nu_k - nu_{k-1}) / h + n(eta_{k-1}, nu_{k-1}) - B T_{k-1}.

The thrust is held over [t_{k-1}, t_k] and the lumped disturbance is *defined* by
M nu_dot = -n(eta, nu) + B T + W (letter eq. 2 with the nominal model), so integrating over
the sample gives the exact identity

    r_k = Wbar_k + delta_k,   Wbar_k = (1/h) int W dt,
    delta_k = (1/h) int (n(t_{k-1}) - n(t)) dt   (the variation of n inside the sample).

With W_k the disturbance at the end of the sample (t_k, left limit) and e_k = W_k - W_hat_k:

    e_k = phi e_{k-1} + u_k,
    u_k = phi (W_k - W_{k-1}) + (1 - phi) (W_k - Wbar_k) - (1 - phi) delta_k,

so |u_k| <= phi Dw + (1 - phi) (rho + dn) with Dw = sup |W_k - W_{k-1}| (change over one
sample), rho = sup |W_k - Wbar_k| (end value against the sample mean, <= h/2 sup |W_dot|) and
dn = sup |delta_k|. Summing the geometric series:

    |e_k| <= phi^k |e_0| + (1 - phi^k) e_bar,   e_bar = phi Dw / (1 - phi) + rho + dn.

As lambda h -> 0 the first term tends to sup |W_dot| / lambda (the letter's eq. 8); the
terms rho and dn are new: the one-sample delay of the residual and the sampled model.

**Theorem 1.** With r_c = 0 the error e_eta = eta - eta_r obeys (continuous law)
e_ddot + k1 e_dot + k0 e = omega, omega = J M^-1 e_W, i.e. sigma_dot = A sigma + B omega with
A = [[0, I], [-k0 I, -k1 I]] (the letter prints k0 and k1 swapped). For V = sigma' P sigma,
A' P + P A = -Q: V_dot <= -sigma' Q sigma + 2 |sigma| lmax(P) |omega|, which is negative for
|sigma| > mu = 2 lmax(P) omega_bar / (alpha lmin(Q)), hence the ultimate bound (25)
sigma_bar = sqrt(lmax(P) / lmin(P)) mu and the level-set envelope
|sigma(t)| <= max(sqrt(V(sigma_0) / lmin(P)), sigma_bar) for all t.

The sampled (zero-order-hold) loop is the continuous one with omega replaced by
J M^-1 [(W(t) - W_hat_k) + (tau_0(t_k) - tau_0(t))], tau_0 the law without W_hat evaluated
along the trajectory; see :func:`sampled_loop_omega_bound`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
import scipy.integrate
import scipy.linalg

__all__ = [
    "DisturbanceBounds",
    "LinearISS",
    "ObserverBound",
    "Theorem1Bound",
    "continuous_observer_bound",
    "error_dynamics_matrix",
    "harmonic_bounds",
    "harmonic_observer_amplitude",
    "kinematic_gain_bound",
    "letter_printed_A_sigma",
    "linear_iss",
    "observer_error_bound",
    "omega_bound",
    "sampled_loop_omega_bound",
    "theorem1_bound",
]

FloatArray = npt.NDArray[np.float64]


def _axis6(x: npt.ArrayLike, name: str, *, positive: bool = False) -> FloatArray:
    """Broadcast a scalar or 6 values to a finite float64 (6,) array (>= 0 or > 0)."""
    a = np.broadcast_to(np.asarray(x, dtype=np.float64), (6,)).copy()
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name}: must be finite, got {a}")
    if positive and not np.all(a > 0.0):
        raise ValueError(f"{name}: must be > 0, got {a}")
    if not np.all(a >= 0.0):
        raise ValueError(f"{name}: must be >= 0, got {a}")
    return a


def _positive(x: float, name: str) -> float:
    v = float(x)
    if not (math.isfinite(v) and v > 0.0):
        raise ValueError(f"{name}: must be finite and > 0, got {x}")
    return v


# --------------------------------------------------------------------------------------------
# Disturbance bounds


@dataclass(frozen=True)
class DisturbanceBounds:
    """Per-axis bounds of the lumped disturbance W(t) seen at sample time ``h``.

    Attributes:
        w_max: sup |W_j(t)|.
        step_max: sup over |t - s| <= h of |W_j(t) - W_j(s)| (change within one sample; it
            bounds both |W_k - W_{k-1}| and the drift of W inside a held sample).
        mean_dev_max: sup_k |W_j(t_k) - (1/h) int_{t_{k-1}}^{t_k} W_j dt| (end value against
            the sample mean; <= h/2 sup |W_dot_j|).
        rate_max: sup |W_dot_j(t)| (for the letter's continuous bound (8)); ``None`` if unknown.
        h: the sample time the step/mean bounds refer to, s.
    """

    w_max: FloatArray
    step_max: FloatArray
    mean_dev_max: FloatArray
    rate_max: FloatArray | None
    h: float


def harmonic_bounds(
    cos_amplitudes: npt.ArrayLike,
    sin_amplitudes: npt.ArrayLike,
    omegas: npt.ArrayLike,
    h: float,
) -> DisturbanceBounds:
    """Exact per-harmonic bounds of W_j(t) = sum_i A1_ij cos(w_i t + a_i) + A2_ij sin(w_i t + a_i).

    Each harmonic is c_ij cos(w_i t + theta_ij) with c_ij = hypot(A1_ij, A2_ij); the sums over
    i of the single-harmonic suprema are bounds for any phases (triangle inequality), reached
    when the phases line up:

    - |W_j| <= sum c_ij; |W_dot_j| <= sum c_ij w_i;
    - change over s <= h: |cos(x) - cos(x - w s)| <= 2 |sin(w s / 2)| <= 2 sin(min(w h, pi) / 2);
    - end value minus the mean over the last sample: the mean of cos over [t - h, t] is
      sinc(b) cos(x - b) with b = w h / 2, sinc(b) = sin(b) / b, so the deviation has the
      amplitude |1 - sinc(b) e^{-i b}| = sqrt(1 - 2 sinc(b) cos(b) + sinc(b)^2).

    Args:
        cos_amplitudes, sin_amplitudes: (N_h, 6). omegas: (N_h,) rad/s. h: sample time, s.
    """
    hh = _positive(h, "h")
    w = np.abs(np.asarray(omegas, dtype=np.float64).reshape(-1))
    A1 = np.asarray(cos_amplitudes, dtype=np.float64).reshape(w.size, 6)
    A2 = np.asarray(sin_amplitudes, dtype=np.float64).reshape(w.size, 6)
    if not (np.all(np.isfinite(w)) and np.all(np.isfinite(A1)) and np.all(np.isfinite(A2))):
        raise ValueError("harmonic_bounds: amplitudes and omegas must be finite")
    c = np.hypot(A1, A2)
    step = 2.0 * np.sin(np.minimum(w * hh, math.pi) / 2.0)
    b = w * hh / 2.0
    sinc = np.sinc(b / math.pi)  # numpy's sinc is sin(pi x) / (pi x)
    mean_dev = np.sqrt(np.maximum(1.0 - 2.0 * sinc * np.cos(b) + sinc**2, 0.0))
    return DisturbanceBounds(
        w_max=c.sum(axis=0),
        step_max=(c * step[:, None]).sum(axis=0),
        mean_dev_max=(c * mean_dev[:, None]).sum(axis=0),
        rate_max=(c * w[:, None]).sum(axis=0),
        h=hh,
    )


# --------------------------------------------------------------------------------------------
# Discrete observer


@dataclass(frozen=True)
class ObserverBound:
    """Bound of the implemented discrete NDOB's error e_k = W(t_k) - W_hat_k, per axis.

    Attributes:
        phi: exp(-lambda_j h).
        drive: bound of the per-sample input u_k, phi Dw + (1 - phi)(rho + dn).
        ultimate: e_bar = drive / (1 - phi) = phi Dw / (1 - phi) + rho + dn.
        continuous: the letter's eq. (8) limit sup|W_dot| / lambda (``None`` if no rate bound).
    """

    phi: FloatArray
    drive: FloatArray
    ultimate: FloatArray
    continuous: FloatArray | None

    def transient(self, k: int | npt.ArrayLike, e0: npt.ArrayLike) -> FloatArray:
        """Bound of |e_k| from |e_0|: phi^k |e_0| + (1 - phi^k) e_bar (shape (..., 6)).

        ``k`` may be an array of sample counts (>= 0); e_0 = W_0 after init (W_hat_0 = 0).
        """
        kk = np.asarray(k, dtype=np.float64)[..., None]
        if np.any(kk < 0):
            raise ValueError("k: must be >= 0")
        pk = self.phi**kk
        return pk * np.abs(np.asarray(e0, dtype=np.float64)) + (1.0 - pk) * self.ultimate

    def settle_samples(self, e0: npt.ArrayLike, fraction: float) -> int:
        """Smallest k with phi^k |e_0| <= fraction * e_bar on every axis (transient decayed)."""
        f = _positive(fraction, "fraction")
        e = np.abs(np.asarray(e0, dtype=np.float64))
        need = 0
        for j in range(6):
            if e[j] <= f * self.ultimate[j]:
                continue
            if self.ultimate[j] <= 0.0:
                raise ValueError("settle_samples: zero ultimate bound, transient never decays")
            k = math.log(f * self.ultimate[j] / e[j]) / math.log(self.phi[j])
            need = max(need, math.ceil(k))
        return int(need)


def observer_error_bound(
    bandwidth: float | npt.ArrayLike,
    h: float,
    disturbance: DisturbanceBounds,
    n_variation: float | npt.ArrayLike = 0.0,
) -> ObserverBound:
    """Ultimate and transient bound of the discrete NDOB (c_src/ndob.c), per axis.

    Derivation (docs/theory.md section 1): with the exact one-sample identity
    r_k = Wbar_k + delta_k the error obeys e_k = phi e_{k-1} + u_k with
    u_k = phi (W_k - W_{k-1}) + (1 - phi)(W_k - Wbar_k) - (1 - phi) delta_k, hence
    |u_k| <= phi Dw + (1 - phi)(rho + dn) and e_bar = phi Dw / (1 - phi) + rho + dn.

    Args:
        bandwidth: lambda_j, 1/s (> 0), scalar or 6 values.
        h: controller sample time, s (> 0); must equal ``disturbance.h``.
        disturbance: bounds of W (``step_max`` = Dw, ``mean_dev_max`` = rho).
        n_variation: dn, bound of |(1/h) int (n(t_{k-1}) - n(t)) dt| (nominal model residual
            n = C nu + D nu + g along the trajectory), e.g. sup of |n(t) - n(t_{k-1})| inside
            a sample. Zero when the vehicle does not move.
    """
    lam = _axis6(bandwidth, "bandwidth", positive=True)
    hh = _positive(h, "h")
    if not math.isclose(hh, disturbance.h, rel_tol=1e-12):
        raise ValueError(f"h = {hh} differs from the disturbance bounds' h = {disturbance.h}")
    dn = _axis6(n_variation, "n_variation")
    phi = np.exp(-lam * hh)
    one_m = -np.expm1(-lam * hh)  # 1 - phi without cancellation
    drive = phi * disturbance.step_max + one_m * (disturbance.mean_dev_max + dn)
    ultimate = phi * disturbance.step_max / one_m + disturbance.mean_dev_max + dn
    cont = None
    if disturbance.rate_max is not None:
        cont = continuous_observer_bound(lam, disturbance.rate_max)
    return ObserverBound(phi=phi, drive=drive, ultimate=ultimate, continuous=cont)


def continuous_observer_bound(
    bandwidth: float | npt.ArrayLike, rate_max: npt.ArrayLike
) -> FloatArray:
    """The letter's Lemma 1, eq. (8), limit: e_bar = sup|W_dot| / (L G2) = sup|W_dot_j| / lambda_j.

    Valid for the continuous observer (3) with L = Lambda M; the sampled implementation adds
    the one-sample delay (see :func:`observer_error_bound`), so this is *not* a bound of the
    implemented observer when lambda h is not small.
    """
    lam = _axis6(bandwidth, "bandwidth", positive=True)
    return _axis6(rate_max, "rate_max") / lam


def harmonic_observer_amplitude(
    bandwidth: float | npt.ArrayLike,
    h: float,
    cos_amplitudes: npt.ArrayLike,
    sin_amplitudes: npt.ArrayLike,
    omegas: npt.ArrayLike,
) -> FloatArray:
    """Exact steady-state error amplitude bound for a harmonic W (no model motion, dn = 0).

    The residual is the sample mean, r_k = sinc(b) e^{-i b} W_k in phasor form (b = w h / 2),
    and the filter gives W_hat = (1 - phi) r / (1 - phi e^{-i w h}); so each harmonic's error
    has the amplitude c |1 - (1 - phi) sinc(b) e^{-i b} / (1 - phi e^{-i w h})|, summed over the
    harmonics (tight when the phases align). Sharper than :func:`observer_error_bound`.
    """
    lam = _axis6(bandwidth, "bandwidth", positive=True)
    hh = _positive(h, "h")
    w = np.asarray(omegas, dtype=np.float64).reshape(-1)
    c = np.hypot(
        np.asarray(cos_amplitudes, dtype=np.float64).reshape(w.size, 6),
        np.asarray(sin_amplitudes, dtype=np.float64).reshape(w.size, 6),
    )
    phi = np.exp(-lam * hh)[None, :]
    b = (w * hh / 2.0)[:, None]
    sinc = np.sinc(b / math.pi)
    zinv = np.exp(-2j * b)
    gain = np.abs(1.0 - (1.0 - phi) * sinc * np.exp(-1j * b) / (1.0 - phi * zinv))
    return np.asarray((c * gain).sum(axis=0), dtype=np.float64)


# --------------------------------------------------------------------------------------------
# Theorem 1


def error_dynamics_matrix(k0: float, k1: float, n: int = 6) -> FloatArray:
    """A_sigma = [[0, I], [-k0 I, -k1 I]] of sigma_dot = A sigma + B omega (eq. 22, corrected).

    From e_ddot + k1 e_dot + k0 e = omega (eq. 21) with sigma = [e; e_dot]. The letter prints
    [[0, I], [-k1 I, -k0 I]] (see :func:`letter_printed_A_sigma`), which is not eq. (21).
    """
    eye = np.eye(n)
    return np.block([[np.zeros((n, n)), eye], [-float(k0) * eye, -float(k1) * eye]])


def letter_printed_A_sigma(k0: float, k1: float, n: int = 6) -> FloatArray:
    """The letter's printed (wrong) A_sigma = [[0, I], [-k1 I, -k0 I]], for comparison only."""
    return error_dynamics_matrix(k1, k0, n)


@dataclass(frozen=True)
class Theorem1Bound:
    """The Lyapunov data and ultimate bound of the letter's Theorem 1 (eqs. 22-25).

    Attributes:
        A: A_sigma (12, 12). Q: Q_sigma. P: solution of A' P + P A = -Q.
        alpha: the split 0 < alpha <= 1 of eq. (23).
        lam_max_P, lam_min_P, lam_min_Q: the eigenvalues used in (24)-(25).
        gain: sigma_bar per unit |omega|, sqrt(lmax/lmin(P)) 2 lmax(P) / (alpha lmin(Q)).
    """

    A: FloatArray
    Q: FloatArray
    P: FloatArray
    alpha: float
    lam_max_P: float
    lam_min_P: float
    lam_min_Q: float
    gain: float

    def mu(self, omega_bar: float) -> float:
        """Radius outside which V decreases, 2 lmax(P) omega_bar / (alpha lmin(Q)) (eq. 24)."""
        return 2.0 * self.lam_max_P * float(omega_bar) / (self.alpha * self.lam_min_Q)

    def sigma_bar(self, omega_bar: float) -> float:
        """Ultimate bound (25): sqrt(lmax(P) / lmin(P)) mu."""
        return self.gain * float(omega_bar)

    def V(self, sigma: npt.ArrayLike) -> FloatArray:
        """V(sigma) = sigma' P sigma (sigma of shape (..., 12))."""
        s = np.asarray(sigma, dtype=np.float64)
        return np.asarray(np.einsum("...i,ij,...j->...", s, self.P, s), dtype=np.float64)

    def envelope(self, sigma0: npt.ArrayLike, omega_bar: float) -> float:
        """Bound of |sigma(t)| for all t >= t0 from sigma(t0) = sigma0 while |omega| <= omega_bar.

        V cannot grow above max(V(sigma0), lmax(P) mu^2): where V is larger, |sigma| > mu and
        V_dot < 0. So |sigma(t)| <= sqrt(max(V(sigma0), lmax(P) mu^2) / lmin(P)), i.e.
        max(sqrt(V(sigma0) / lmin(P)), sigma_bar) <= max(sqrt(lmax/lmin) |sigma0|, sigma_bar).
        """
        v0 = float(self.V(sigma0))
        vmu = self.lam_max_P * self.mu(omega_bar) ** 2
        return math.sqrt(max(v0, vmu) / self.lam_min_P)


def theorem1_bound(
    k0: float,
    k1: float,
    Q_sigma: npt.ArrayLike | None = None,
    alpha: float = 1.0,
) -> Theorem1Bound:
    """Solve A_sigma' P + P A_sigma = -Q_sigma (scipy) and form the ultimate-bound gain of (25).

    Args:
        k0, k1: MPC gains (s^2 + k1 s + k0 must be Hurwitz: k0, k1 > 0).
        Q_sigma: (12, 12) symmetric positive definite, default the identity.
        alpha: the split of eq. (23). The letter takes 0 < alpha < 1 (it buys a decay rate
            (1 - alpha) lmin(Q) / lmax(P) outside the bound); alpha = 1 is the limit, still a
            valid invariance bound (V_dot < 0 for |sigma| > mu) and the smallest sigma_bar.

    Raises:
        ValueError: non-Hurwitz gains, Q_sigma not SPD, alpha outside (0, 1].
    """
    k0f, k1f = _positive(k0, "k0"), _positive(k1, "k1")
    a = float(alpha)
    if not (0.0 < a <= 1.0):
        raise ValueError(f"alpha: must be in (0, 1], got {alpha}")
    A = error_dynamics_matrix(k0f, k1f)
    Q = np.eye(12) if Q_sigma is None else np.asarray(Q_sigma, dtype=np.float64)
    if Q.shape != (12, 12) or not np.allclose(Q, Q.T, rtol=0.0, atol=1e-12 * np.abs(Q).max()):
        raise ValueError("Q_sigma: must be a symmetric (12, 12) matrix")
    lq = np.linalg.eigvalsh(Q)
    if not lq[0] > 0.0:
        raise ValueError("Q_sigma: must be positive definite")
    # scipy solves a X + X a^H = q; with a = A' this is A' P + P A = -Q
    P = scipy.linalg.solve_continuous_lyapunov(A.T, -Q)
    P = 0.5 * (P + P.T)
    lp = np.linalg.eigvalsh(P)
    if not lp[0] > 0.0:
        raise ValueError("Lyapunov solution is not positive definite (gains not Hurwitz?)")
    lmax, lmin = float(lp[-1]), float(lp[0])
    gain = math.sqrt(lmax / lmin) * 2.0 * lmax / (a * float(lq[0]))
    return Theorem1Bound(
        A=A, Q=Q, P=P, alpha=a, lam_max_P=lmax, lam_min_P=lmin, lam_min_Q=float(lq[0]), gain=gain
    )


@dataclass(frozen=True)
class LinearISS:
    """The exact ISS estimate of the linear error system, per unit of sup |omega|.

    For sigma_dot = A sigma + B omega (A = A2 kron I, B = [0; 1] kron I),
    |sigma(t)| <= |e^{A (t - t0)} sigma(t0)| + gain sup|omega|, gain = int_0^inf |e^{A2 s} b| ds.

    Attributes:
        A2: the 2x2 companion matrix [[0, 1], [-k0, -k1]]. gain: the L1 norm above.
    """

    A2: FloatArray
    gain: float

    def free_response_norm(self, sigma0: npt.ArrayLike, t: npt.ArrayLike) -> FloatArray:
        """|e^{A t} sigma0| for an array of times t >= 0 (sigma0 = [e (6); e_dot (6)])."""
        s0 = np.asarray(sigma0, dtype=np.float64).reshape(2, 6)
        ts = np.atleast_1d(np.asarray(t, dtype=np.float64))
        out = np.empty(ts.size)
        for i, ti in enumerate(ts):
            out[i] = np.linalg.norm(scipy.linalg.expm(self.A2 * ti) @ s0)
        return out

    def envelope(self, sigma0: npt.ArrayLike, t: npt.ArrayLike, omega_bar: float) -> FloatArray:
        """|e^{A t} sigma0| + gain omega_bar at the times t (measured from t0)."""
        return self.free_response_norm(sigma0, t) + self.gain * float(omega_bar)


def linear_iss(k0: float, k1: float) -> LinearISS:
    """L1 gain int_0^inf |e^{A2 s} [0, 1]'| ds of the error system (quadrature to 1e-10)."""
    A2 = np.array([[0.0, 1.0], [-_positive(k0, "k0"), -_positive(k1, "k1")]])
    b = np.array([0.0, 1.0])
    decay = -float(np.max(np.linalg.eigvals(A2).real))
    t_end = 40.0 / decay

    def integrand(s: float) -> float:
        return float(np.linalg.norm(scipy.linalg.expm(A2 * s) @ b))

    val, _ = scipy.integrate.quad(integrand, 0.0, t_end, limit=400, epsabs=1e-12, epsrel=1e-10)
    return LinearISS(A2=A2, gain=float(val))


# --------------------------------------------------------------------------------------------
# omega = J G2 e


def kinematic_gain_bound(theta_max: float) -> float:
    """sup ||J(eta)||_2 over |theta| <= theta_max (any phi, psi): max(1, 1/sqrt(1 - sin theta_max)).

    J = blockdiag(R, T) with R orthogonal, so ||J|| = max(1, ||T||). T' T has the eigenvalue 1
    and those of [[1, t], [t, 1 + 2 t^2]] (t = tan theta) whatever phi, so
    ||T||^2 = 1 + t^2 + |t| sqrt(1 + t^2) = 1 / (1 - |sin theta|). J is not orthogonal in the
    angular block: the bound grows without limit towards theta = +-90 deg.
    """
    th = float(theta_max)
    if not (math.isfinite(th) and 0.0 <= th < math.pi / 2.0):
        raise ValueError(f"theta_max: must be in [0, pi/2), got {theta_max}")
    return max(1.0, 1.0 / math.sqrt(1.0 - math.sin(th)))


def omega_bound(M: npt.ArrayLike, e_bar: npt.ArrayLike, theta_max: float) -> float:
    """sup ||omega|| = sup ||J M^-1 e|| for |e_j| <= e_bar_j and |theta| <= theta_max.

    ||J M^-1 e|| <= ||J|| ||M^-1 e|| and, componentwise, |M^-1 e| <= |M^-1| e_bar, so
    ||omega|| <= kinematic_gain_bound(theta_max) || |M^-1| e_bar ||_2 (no worse than
    ||M^-1|| ||e_bar||, sharper when M is nearly diagonal).
    """
    Mi = np.linalg.inv(np.asarray(M, dtype=np.float64))
    e = _axis6(e_bar, "e_bar")
    return kinematic_gain_bound(theta_max) * float(np.linalg.norm(np.abs(Mi) @ e))


def sampled_loop_omega_bound(
    M: npt.ArrayLike,
    observer_error: npt.ArrayLike,
    w_step: npt.ArrayLike,
    hold_variation: npt.ArrayLike,
    theta_max: float,
) -> float:
    """Bound of omega for the sampled loop (zero-order hold, exact allocation, no saturation).

    Over [t_k, t_{k+1}) the thrust gives B T_k = tau_0(t_k) - W_hat_k, where tau_0(t) =
    M J^-1 (a(t) - J_dot nu) + n(eta, nu) is the law without W_hat along the trajectory and
    a(t) = eta_ddot_r - k0 e - k1 e_dot. Substituting into eta_ddot = J nu_dot + J_dot nu with
    M nu_dot = -n + B T + W gives exactly

        e_ddot + k1 e_dot + k0 e = J M^-1 [(W(t) - W_hat_k) + (tau_0(t_k) - tau_0(t))],

    and |W(t) - W_hat_k| <= |e_k| + |W(t) - W(t_k)|, so per axis the bracket is at most
    observer_error + w_step + hold_variation; then :func:`omega_bound`.

    Args:
        M: nominal mass matrix. observer_error: bound of |e_k| per axis (after the transient).
        w_step: bound of |W(t) - W(t_k)| inside a sample (DisturbanceBounds.step_max).
        hold_variation: bound of |tau_0(t_k) - tau_0(t)| inside a sample (the hold error).
        theta_max: pitch range of the trajectory, rad.
    """
    total = (
        _axis6(observer_error, "observer_error")
        + _axis6(w_step, "w_step")
        + _axis6(hold_variation, "hold_variation")
    )
    return omega_bound(M, total, theta_max)
