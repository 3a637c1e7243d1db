"""The linear noise model of the sampled loop, one axis (docs/noise.md, "The linear model").

The plant ``m e_ddot = tau``, the pose and velocity pre-filters, the observer of order 1 or
2 and the law ``tau = m (-k0 p_f - k1 v_f) - W_hat`` with white position and velocity noise
of std ``sig_p``, ``sig_v`` at the inputs: the stationary noise response by a discrete
Lyapunov equation (bench/noise_tradeoff.py compares it with closed-loop runs;
:mod:`msvctl.studies.tuning` uses it to tune the controller on a navigator's estimate).
"""

from __future__ import annotations

import math
import warnings

import numpy as np
from scipy.linalg import LinAlgWarning, solve_discrete_lyapunov

__all__ = ["axis_model"]


def _lyap_std(A: np.ndarray, G: np.ndarray, sig: np.ndarray, C: np.ndarray, D: np.ndarray
              ) -> np.ndarray:
    """Stationary std of y = C x + D w for x+ = A x + G w, w white with std sig."""
    S = np.diag(sig**2)
    with warnings.catch_warnings():  # ill-conditioned only near the stability limit
        warnings.simplefilter("ignore", LinAlgWarning)
        P = solve_discrete_lyapunov(A, G @ S @ G.T)
    return np.sqrt(np.maximum(np.diag(C @ P @ C.T + D @ S @ D.T), 0.0))


def axis_model(m: float, k0: float, k1: float, h: float, lam: float, order: int,
               pose_gain: float, vel_bw: float, sig_p: float, sig_v: float
               ) -> dict[str, float]:
    """Noise response of one axis of the sampled loop (ctrl.h, ndob.h), in deviations.

    State ``[e, e_dot, p_f, v_f, S, W_hat, tau_prev]`` at the start of a sample (the
    wrench states divided by ``m``: the loop is linear in m, which then only scales the
    wrench outputs, and the Lyapunov equation stays well conditioned); noise ``[n_p, n_v]``
    white with std ``sig_p``, ``sig_v``. Returns the stationary std of the true error e,
    of tau, of tau_k - tau_(k-1) and of W_hat, and the spectral radius.
    """
    phi = math.exp(-lam * h)
    alpha = 1.0 - math.exp(-pose_gain * h)
    phv = math.exp(-vel_bw * h)

    def step(x: np.ndarray, w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        e, ed, pf, vf, s, wh, taup = x
        yp, yv = e + w[0], ed + w[1]
        vf_n = phv * vf + (1.0 - phv) * yv if vel_bw > 0 else yv
        pf_n = alpha * yp + (1.0 - alpha) * (pf + h * yv) if pose_gain > 0 else yp
        r = (vf_n - vf) / h - taup  # [M (nu_k - nu_(k-1)) / h - B T_(k-1)] / m
        if order == 1:
            s_n, wh_n = 0.0, phi * wh + (1.0 - phi) * r
        else:
            s_n = phi * s + (1.0 - phi) * r
            wh_n = phi * wh + (1.0 - phi) * s_n
        tau = -k0 * pf_n - k1 * vf_n - wh_n  # law (13) / m
        x_n = np.array([e + h * ed + h * h / 2.0 * tau, ed + h * tau,
                        pf_n, vf_n, s_n, wh_n, tau])
        out = np.array([e, m * tau, m * (tau - taup), m * wh_n])
        return x_n, out

    n = 7
    z = np.zeros(n)
    A = np.column_stack([step(col, np.zeros(2))[0] for col in np.eye(n)])
    G = np.column_stack([step(z, col)[0] for col in np.eye(2)])
    C = np.column_stack([step(col, np.zeros(2))[1] for col in np.eye(n)])
    D = np.column_stack([step(z, col)[1] for col in np.eye(2)])
    rho = float(np.max(np.abs(np.linalg.eigvals(A))))
    if rho >= 1.0:
        inf = math.inf
        return {"e": inf, "tau": inf, "dtau": inf, "w": inf, "rho": rho}
    std = _lyap_std(A, G, np.array([sig_p, sig_v]), C, D)
    return {"e": std[0], "tau": std[1], "dtau": std[2], "w": std[3], "rho": rho}
