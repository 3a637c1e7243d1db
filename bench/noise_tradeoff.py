"""Noise trade-off study: DOB-MPC on ``noisy_sensors`` against the observer
bandwidth Lambda, the horizon Tp, the observer order and the two pre-filters, each setting
checked on the noise-free ``realistic_dive`` and on ``current_step``.

    python bench/noise_tradeoff.py [--duration S] [--csv PATH] [--json PATH] [--no-checks]

``--json bench/results/noise_tradeoff.json`` keeps every run, the replay, the linear
model's figures and the selection; tools/docs_tables.py renders docs/noise.md's tables
from it.

Design of experiments (not the full grid, 5 x 3 x 2 x 4 x 6 = 720 runs):

1. one knob at a time from the letter's setting (Lambda 70, Tp 2, order 1, filters off):
   what each tool does alone;
2. one-factor sweeps around a centre chosen from the physics (docs/noise.md) and step 1;
3. a small full grid near the best of step 2 (Lambda x Tp x order x velocity filter, the
   pose filter at its variance optimum);
4. the selection rule below on the settings of steps 2 and 3; the chosen setting again on
   other sensor-noise seeds (the scenario's noise is one realisation).

Every run is the full scenario (560 s) unless ``--duration`` shortens it (``shorten``:
mid-run events keep their fraction of the run); everything is seeded (the scenario files'
seeds), so the tables are deterministic for a given build. 154 runs, about 3 min.
docs/noise.md's tables are generated from the JSON of a full run.

Beside the measured figures, a linear single-axis model of the sampled loop (plant
``m e_ddot = tau``, the pose and velocity pre-filters, the observer of order 1 or 2, the
law ``tau = m (-k0 p_f - k1 v_f) - W_hat``) gives the stationary noise response exactly by
a discrete Lyapunov equation: position and attitude RMS due to noise, the thrust noise
and the mean thrust rate through ``B_W^+``, and whether the loop is stable at all (the
velocity filter's lag can destabilise it). docs/noise.md derives it and compares.

Columns: pos RMS / max (m, norm of the x y z error against the truth), att RMS (deg, norm
of the phi theta psi error), sat (% of samples with a thruster at a limit), rate (N/s,
mean |T_k - T_(k-1)| / dt), 1 m (stayed within 1 m), and for the model: pos, att (noise
part only), rate, T std (largest thrust noise std over the thrusters, N; the limits are
+-872.8 N).
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import json
import math
import time
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

import msvctl
from msvctl.control.factory import controller_for
from msvctl.scenario.scenario import Scenario, load_scenario, scenario_replace
from msvctl.sim.loop import simulate
from msvctl.studies.noise_model import axis_model
from msvctl.studies.seatable import shorten

NOISY, CLEAN, CURRENT = "noisy_sensors", "realistic_dive", "current_step"


@dataclasses.dataclass(frozen=True)
class Setting:
    """One point of the study: the [controller] keys it sets (attitude pose filter off)."""

    lam: float = 70.0  #: observer_bandwidth, 1/s
    Tp: float = 2.0  #: s
    order: int = 1  #: observer_order
    pose: tuple[float, float] = (0.0, 0.0)  #: pose_filter_gain (x y, z), 1/s; attitude 0
    vel: float = 0.0  #: velocity_filter_bandwidth, 1/s

    def label(self) -> str:
        pose = "off" if self.pose == (0.0, 0.0) else f"{self.pose[0]:g}/{self.pose[1]:g}"
        vel = "off" if self.vel == 0.0 else f"{self.vel:g}"
        return f"L={self.lam:g} Tp={self.Tp:g} o{self.order} pose={pose} vel={vel}"

    def pose_gains(self) -> list[float]:
        return [self.pose[0], self.pose[0], self.pose[1], 0.0, 0.0, 0.0]

    def controller_keys(self) -> dict[str, object]:
        """The scenario_replace keyword arguments of this setting."""
        return {
            "controller__observer_bandwidth": self.lam,
            "controller__Tp": self.Tp,
            "controller__observer_order": self.order,
            "controller__pose_filter_gain": self.pose_gains(),
            "controller__velocity_filter_bandwidth": self.vel,
        }


LETTER = Setting()


# ---------------------------------------------------------------- the linear model


def model_prediction(s: Setting, sc: Scenario) -> dict[str, float]:
    """Noise figures of the linear model for setting ``s`` with the sensors of ``sc``."""
    veh = sc.nominal_vehicle()
    M = msvctl.model.mass_matrix(veh)
    B = msvctl.model.thruster_matrix(veh)
    Bp = B.T @ np.linalg.inv(B @ B.T)  # B_W^+ with W = I (the scenario's weights)
    k0, k1 = msvctl.mpc_gains(s.Tp)
    assert sc.sensors is not None
    sig = np.asarray(sc.sensors.noise_std)
    gains = s.pose_gains()
    ax = [axis_model(float(M[j, j]), k0, k1, sc.dt, s.lam, s.order, gains[j], s.vel,
                     float(sig[j]), float(sig[6 + j])) for j in range(6)]
    var_dtau = np.array([a["dtau"] ** 2 for a in ax])
    var_tau = np.array([a["tau"] ** 2 for a in ax])
    with np.errstate(invalid="ignore"):
        std_dT = np.sqrt(Bp**2 @ var_dtau)
        std_T = np.sqrt(Bp**2 @ var_tau)
    return {
        "pos": math.sqrt(sum(a["e"] ** 2 for a in ax[:3])),
        "att_deg": math.degrees(math.sqrt(sum(a["e"] ** 2 for a in ax[3:]))),
        "rate": math.sqrt(2.0 / math.pi) * float(np.mean(std_dT)) / sc.dt,
        "T_std": float(np.max(std_T)),
        "W_std": [a["w"] for a in ax],
        "tau_std": [a["tau"] for a in ax],
        "stable": max(a["rho"] for a in ax) < 1.0,
    }


def pose_filter_optimum(sig_p: float, sig_v: float, h: float) -> float:
    """K_c (1/s) minimising the pose filter's output noise variance.

    p = [alpha n_p + (1 - alpha) h n_v] / (1 - (1 - alpha) z^-1) has the variance
    (alpha^2 sig_p^2 + (1 - alpha)^2 h^2 sig_v^2) / (1 - (1 - alpha)^2).
    """
    a = np.linspace(1e-4, 0.9999, 200000)
    f = (a**2 * sig_p**2 + (1 - a) ** 2 * h**2 * sig_v**2) / (1 - (1 - a) ** 2)
    return float(-math.log(1.0 - a[int(np.argmin(f))]) / h)


# ---------------------------------------------------------------- the runs


class Study:
    """Runs and caches (scenario, setting) -> figures."""

    def __init__(self, duration: float | None) -> None:
        self.duration = duration
        self.base = {n: self._load(n) for n in (NOISY, CLEAN, CURRENT)}
        self.cache: dict[tuple[str, Setting, int | None], dict[str, float]] = {}
        self.runs = 0
        self.wall = 0.0

    def _load(self, name: str) -> Scenario:
        sc = load_scenario(name)
        return sc if self.duration is None else shorten(sc, self.duration)

    def run(self, name: str, s: Setting, sensor_seed: int | None = None) -> dict[str, float]:
        key = (name, s, sensor_seed)
        if key not in self.cache:
            extra: dict[str, object] = {}
            if sensor_seed is not None:
                extra["sensors__seed"] = sensor_seed
            sc = scenario_replace(self.base[name], **s.controller_keys(), **extra)
            t0 = time.perf_counter()
            r = simulate(sc, "dob-mpc")
            self.wall += time.perf_counter() - t0
            self.runs += 1
            m = r.metrics()
            self.cache[key] = {
                "pos_rms": float(m["position_error_rms"]),
                "pos_max": float(m["position_error_max"]),
                "att_deg": math.degrees(float(m["attitude_error_rms"])),
                "sat": 100.0 * float(m["saturation_fraction"]),
                "rate": float(m["thrust_rate"]),
                "within": bool(m["within_1m"]),
                "errors": int(np.count_nonzero(r.status)),
            }
        return self.cache[key]


def _row(fig: dict[str, float]) -> str:
    return (f"{fig['pos_rms']:.4f} | {fig['pos_max']:.3f} | {fig['att_deg']:.3f} | "
            f"{fig['sat']:.1f} | {fig['rate']:.0f} | {'yes' if fig['within'] else 'NO'}")


def _model_row(p: dict[str, float]) -> str:
    if not p["stable"]:
        return "unstable | - | - | -"
    return f"{p['pos']:.4f} | {p['att_deg']:.3f} | {p['rate']:.0f} | {p['T_std']:.0f}"


def print_noisy_table(study: Study, title: str, settings: Sequence[Setting]) -> None:
    sc = study.base[NOISY]
    print(f"\n### {title}\n")
    print("| setting | pos RMS | pos max | att RMS (deg) | sat % | rate N/s | 1 m "
          "| model: pos | att | rate | T std |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for s in settings:
        fig = study.run(NOISY, s)
        print(f"| {s.label()} | {_row(fig)} | {_model_row(model_prediction(s, sc))} |",
              flush=True)


def print_check_table(study: Study, title: str, settings: Sequence[Setting]) -> None:
    print(f"\n### {title}\n")
    print("| setting | noisy: pos RMS / max | sat % | rate | realistic_dive: pos RMS / max "
          "| sat % | current_step: pos RMS / max | sat % |")
    print("|---|---|---|---|---|---|---|---|")
    for s in settings:
        a, b, c = (study.run(n, s) for n in (NOISY, CLEAN, CURRENT))
        print(f"| {s.label()} | {a['pos_rms']:.4f} / {a['pos_max']:.3f} | {a['sat']:.1f} | "
              f"{a['rate']:.0f} | {b['pos_rms']:.4f} / {b['pos_max']:.3f} | {b['sat']:.1f} | "
              f"{c['pos_rms']:.4f} / {c['pos_max']:.3f} | {c['sat']:.1f} |", flush=True)


# Selection (stated in docs/noise.md): the aim with a factor 2 margin on noisy_sensors,
# the clean case and the current step kept at the centimetre level (a bound relative to the
# letter's setting, 10 % above it, held while the allocation's S = I left 44 mm there; with
# the acceleration-space allocation the letter's unfiltered setting reaches 3.3 mm and any
# pre-filter's own lag adds millimetres), and an observer at least as fast as the tracking
# loop it serves
# (Lambda >= omega_n = sqrt(k0), the usual separation of a disturbance observer from its
# loop); among those, the RMS is flat (the sensor-seed spread is about +-10 %), so every
# setting within 5 % of the smallest noisy position RMS ties, and the lowest thrust rate wins.
SAT_MAX, RMS_MAX = 5.0, 0.025  # % and m: half the 10 % and 5 cm
CLEAN_RMS_MAX = 0.01  # m
CURRENT_RMS_MAX = 0.01  # m
RMS_TIE = 1.05


def feasible(study: Study, s: Setting) -> bool:
    a, b, c = (study.run(n, s) for n in (NOISY, CLEAN, CURRENT))
    k0, _ = msvctl.mpc_gains(s.Tp)
    return (a["sat"] < SAT_MAX and a["pos_rms"] < RMS_MAX and a["within"]
            and b["pos_rms"] < CLEAN_RMS_MAX and b["within"]
            and c["pos_rms"] < CURRENT_RMS_MAX and c["within"]
            and s.lam >= math.sqrt(k0))


def select(study: Study, settings: Iterable[Setting]) -> Setting | None:
    ok = [s for s in settings if feasible(study, s)]
    if not ok:
        return None
    best = min(study.run(NOISY, s)["pos_rms"] for s in ok)
    tied = [s for s in ok if study.run(NOISY, s)["pos_rms"] <= RMS_TIE * best]
    return min(tied, key=lambda s: study.run(NOISY, s)["rate"])


def replay(study: Study, settings: Sequence[Setting]) -> list[dict[str, Any]]:
    """Open loop: the controller on the true states of the clean run, with and without the
    sensor noise (the same applied thrust reported to both), against the linear model.

    The differences of W_hat and tau between the two are the noise response of the
    observer and of the whole law, free of the closed loop and of saturation.
    """
    sc = study.base[NOISY]
    assert sc.sensors is not None
    clean = simulate(study.base[CLEAN], "dob-mpc")
    assert clean.thrust_applied is not None
    n = sc.n_steps
    sens = sc.sensors.realise(n, sc.dt, sc.seed)
    _, _, eta_ddot_r = sc.reference().evaluate(clean.t)
    print("\n### 0. Open-loop replay: noise std of W_hat and tau per axis (X Y Z N, K M N N m),"
          " measured / linear model\n")
    print("| setting | W_hat noise | tau noise |")
    print("|---|---|---|")
    out: list[dict[str, Any]] = []
    for s in settings:
        sc_s = scenario_replace(sc, **s.controller_keys())
        c_true, c_meas = controller_for(sc_s, "dob-mpc"), controller_for(sc_s, "dob-mpc")
        dw = np.empty((n, 6))
        dtau = np.empty((n, 6))
        for k in range(n):
            eta, nu = clean.eta[k], clean.nu[k]
            ref = (clean.eta_r[k], clean.eta_dot_r[k], eta_ddot_r[k])
            a = c_true.step(eta, nu, *ref)
            b = c_meas.step(*sens.measure(k, eta, nu), *ref)
            dw[k], dtau[k] = b.w_hat - a.w_hat, b.tau - a.tau
            c_true.report_applied(clean.thrust_applied[k])
            c_meas.report_applied(clean.thrust_applied[k])
        skip = min(n // 2, round(20.0 / sc.dt))  # the filters' start-up
        mw, mt = dw[skip:].std(axis=0), dtau[skip:].std(axis=0)
        p = model_prediction(s, sc)
        w = " ".join(f"{a:.0f}/{b:.0f}" for a, b in zip(mw, p["W_std"], strict=True))
        t = " ".join(f"{a:.0f}/{b:.0f}" for a, b in zip(mt, p["tau_std"], strict=True))
        print(f"| {s.label()} | {w} | {t} |", flush=True)
        out.append({"setting": setting_dict(s), "w_measured": mw.tolist(),
                    "w_model": list(p["W_std"]), "tau_measured": mt.tolist(),
                    "tau_model": list(p["tau_std"])})  # fmt: skip
    return out


def setting_dict(s: Setting) -> dict[str, Any]:
    """A setting as JSON (the results file's key of a run)."""
    return {"lam": s.lam, "Tp": s.Tp, "order": s.order, "pose": list(s.pose), "vel": s.vel}


def derived(sc: Scenario) -> dict[str, Any]:
    """The closed-form figures of docs/noise.md section 1 for the sensors of ``sc``: per axis
    the diagonal of M, the velocity noise's one-step residual std sqrt(2) M sigma_v / h, the
    law's k0 M sigma_p and k1 M sigma_v (Tp = 2 and 4); the surge observer's noise at
    Lambda 70 and 1 by the white-input estimate and exactly (order 1 and 2)."""
    assert sc.sensors is not None
    veh = sc.nominal_vehicle()
    M = np.diag(msvctl.model.mass_matrix(veh))
    sig = np.asarray(sc.sensors.noise_std)
    sp, sv, h = sig[:6], sig[6:], sc.dt
    out: dict[str, Any] = {"h": h, "M": M.tolist(), "sigma_p": sp.tolist(),
                           "sigma_v": sv.tolist(),
                           "residual_std": (math.sqrt(2.0) * M * sv / h).tolist(),
                           "thrust_max": float(np.max(veh.thrust_max))}  # fmt: skip
    for tp in (2.0, 4.0):
        k0, k1 = msvctl.mpc_gains(tp)
        out[f"Tp{tp:g}"] = {"k0": k0, "k1": k1, "k0_M_sigma_p": (k0 * M * sp).tolist(),
                            "k1_M_sigma_v": (k1 * M * sv).tolist()}  # fmt: skip
    obs = []
    for lam in (70.0, 1.0):
        phi = math.exp(-lam * h)
        base = M[0] * sv[0] / h
        obs.append({"lam": lam, "phi": phi, "white_pass": (1 - phi) / (1 + phi),
                    "white": math.sqrt(2.0) * base * math.sqrt((1 - phi) / (1 + phi)),
                    "exact": base * (1 - phi) * math.sqrt(2.0 / (1 + phi)),
                    "exact_order2": math.sqrt(2.0) * base * ((1 - phi) / (1 + phi)) ** 1.5})
    out["observer_surge"] = obs
    # the pose filter at the study's gains (x y 0.2, z 1): its output std, and the law's
    # k0 M sigma_p term through it (Tp = 2)
    k0, k1 = msvctl.mpc_gains(2.0)
    gains = [0.2, 0.2, 1.0]
    pstd = []
    for j, kc in enumerate(gains):
        a = 1.0 - math.exp(-kc * h)
        var = (a**2 * sp[j] ** 2 + (1 - a) ** 2 * h**2 * sv[j] ** 2) / (1 - (1 - a) ** 2)
        pstd.append(math.sqrt(var))
    out["pose_filter"] = {"gains": gains, "std": pstd,
                          "k0_M_std": [k0 * M[j] * pstd[j] for j in range(3)]}  # fmt: skip
    # the velocity low-pass at w_v = 3: the share of the white variance it passes, its std
    # and the law's k1 M sigma_v term through it (Tp = 2)
    phv = math.exp(-3.0 * h)
    share = (1 - phv) / (1 + phv)
    out["velocity_filter"] = {"bandwidth": 3.0, "variance_share": share,
                              "std": (sv * math.sqrt(share)).tolist(),
                              "k1_M_std": (k1 * M * sv * math.sqrt(share)).tolist()}  # fmt: skip
    # the stability limit of the velocity filter: the least w_v at which the sampled
    # single-axis loop (surge, its pose gain 0.2) is stable, by bisection on the spectral
    # radius of axis_model
    limits = []
    for lam, order, tp in ((1.0, 2, 2.0), (1.0, 1, 2.0), (70.0, 1, 2.0), (1.0, 2, 4.0)):
        k0t, k1t = msvctl.mpc_gains(tp)

        def stable(wv: float, lam: float = lam, order: int = order, k0t: float = k0t,
                   k1t: float = k1t) -> bool:
            return axis_model(1.0, k0t, k1t, h, lam, order, 0.2, wv, 1.0, 1.0)["rho"] < 1.0

        lo, hi = 1e-3, 20.0
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            lo, hi = (lo, mid) if stable(mid) else (mid, hi)
        limits.append({"lam": lam, "order": order, "Tp": tp, "min_velocity_bandwidth": hi})
    out["velocity_stability"] = limits
    return out


def _unique(settings: Iterable[Setting]) -> list[Setting]:
    out: list[Setting] = []
    for s in settings:
        if s not in out:
            out.append(s)
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--duration", type=float, default=None,
                    help="shorten every scenario to this many seconds (default: full 560 s)")
    ap.add_argument("--csv", type=Path, default=None, help="also write every run to this CSV")
    ap.add_argument("--json", type=Path, default=None,
                    help="also write the study to this JSON (bench/results/noise_tradeoff.json)")
    ap.add_argument("--no-checks", action="store_true",
                    help="only noisy_sensors (no realistic_dive / current_step checks)")
    args = ap.parse_args()
    study = Study(args.duration)
    sc = study.base[NOISY]
    assert sc.sensors is not None
    sig = np.asarray(sc.sensors.noise_std)
    opt = [pose_filter_optimum(float(sig[j]), float(sig[6 + j]), sc.dt) for j in range(6)]
    print("# Noise trade-off, DOB-MPC on noisy_sensors"
          + ("" if args.duration is None else f" (duration {args.duration:g} s)"))
    print(f"\nsensor std: pose {sig[:6].tolist()}, velocity {sig[6:].tolist()}")
    print("variance-optimal pose filter gain K_c per axis (1/s): "
          + ", ".join(f"{k:.3g}" for k in opt) + "  (the study uses x y 0.2, z 1, attitude off)")
    pose_opt = (0.2, 1.0)
    r = dataclasses.replace
    centre = Setting(lam=1.0, Tp=2.0, order=2, pose=pose_opt, vel=2.0)
    replayed = replay(study, [LETTER, r(LETTER, lam=1.0), r(LETTER, lam=1.0, order=2),
                   r(LETTER, lam=1.0, pose=pose_opt), r(centre, vel=3.0)])

    # 1. one knob at a time from the letter's setting
    step1 = _unique([LETTER]
                    + [r(LETTER, lam=v) for v in (10.0, 3.0, 1.0, 0.3)]
                    + [r(LETTER, Tp=v) for v in (4.0, 8.0)]
                    + [r(LETTER, order=2), r(LETTER, pose=pose_opt), r(LETTER, vel=2.0)])
    print_noisy_table(study, "1. One knob at a time from the letter's setting", step1)

    # 2. one-factor sweeps around the centre
    step2 = _unique([centre]
                    + [r(centre, lam=v) for v in (70.0, 10.0, 3.0, 0.3)]
                    + [r(centre, Tp=v) for v in (4.0, 8.0)]
                    + [r(centre, order=1)]
                    + [r(centre, pose=v) for v in ((0.0, 0.0), (0.1, 0.5), (0.5, 2.0))]
                    + [r(centre, vel=v) for v in (0.0, 1.0, 3.0, 5.0, 10.0)])
    print_noisy_table(study, f"2. One-factor sweeps around {centre.label()}", step2)

    # 3. a small grid near the best
    step3 = _unique(Setting(lam=lam, Tp=tp, order=o, pose=pose_opt, vel=v)
                    for tp in (2.0, 3.0) for lam in (0.3, 1.0, 3.0) for o in (1, 2)
                    for v in (2.0, 3.0, 5.0))
    print_noisy_table(study, "3. Grid near the best (pose filter 0.2/1)", step3)
    res: dict[str, Any] = {
        "duration": args.duration, "sensor_std": sig.tolist(), "pose_filter_optimum": opt,
        "letter": setting_dict(LETTER), "centre": setting_dict(centre),
        "replay": replayed, "derived": derived(sc),
        "step1": [setting_dict(s) for s in step1], "step2": [setting_dict(s) for s in step2],
        "step3": [setting_dict(s) for s in step3], "selected": None, "seeds": [],
    }  # fmt: skip
    if args.no_checks:
        _write(args.json, study, res)
        return

    # checks on the clean dive and the current step
    print_check_table(study, "Checks: the same settings without noise and with a current step",
                      _unique([LETTER, *step2, *step3]))

    # 4. selection
    best = select(study, _unique([*step2, *step3]))
    print(f"\n### 4. Selection\n\nrule: noisy sat < {SAT_MAX:g} %, noisy pos RMS < "
          f"{RMS_MAX:g} m, realistic_dive pos RMS < {CLEAN_RMS_MAX:g} m, current_step pos "
          f"RMS < {CURRENT_RMS_MAX:g} m, all within 1 m, Lambda >= "
          f"sqrt(k0); then, among those within {RMS_TIE:g} x the smallest noisy position RMS,"
          " the lowest thrust rate")
    res["rule"] = {"sat_max": SAT_MAX, "rms_max": RMS_MAX, "clean_rms_max": CLEAN_RMS_MAX,
                   "current_rms_max": CURRENT_RMS_MAX, "rms_tie": RMS_TIE}  # fmt: skip
    if best is None:
        print("\nno setting meets the rule")
        _write(args.json, study, res)
        return
    res["selected"] = setting_dict(best)
    print(f"\nselected: {best.label()}")
    print("\n| sensor seed | pos RMS | pos max | att RMS (deg) | sat % | rate N/s | 1 m |")
    print("|---|---|---|---|---|---|---|")
    seeds: list[int | None] = [None, 1, 2, 3, 4]
    res["seeds"] = [sc.sensors.seed if seed is None else seed for seed in seeds]
    for seed in seeds:
        fig = study.run(NOISY, best, seed)
        name = f"{sc.sensors.seed} (scenario)" if seed is None else str(seed)
        print(f"| {name} | {_row(fig)} |", flush=True)
    p = model_prediction(best, sc)
    print("\nmodel, selected setting: W_hat noise std per axis "
          + ", ".join(f"{w:.0f}" for w in p["W_std"]) + "; tau noise std "
          + ", ".join(f"{w:.0f}" for w in p["tau_std"]) + " (N, N m)")
    pl = model_prediction(LETTER, sc)
    print("model, letter's setting: W_hat noise std per axis "
          + ", ".join(f"{w:.0f}" for w in pl["W_std"]) + "; tau noise std "
          + ", ".join(f"{w:.0f}" for w in pl["tau_std"]) + " (N, N m)")
    print(f"\n{study.runs} runs, {study.wall:.0f} s of simulation")
    _write(args.json, study, res)
    if args.csv is not None:
        with args.csv.open("w", newline="") as f:
            w = csv.writer(f)
            w.writerow(["scenario", "setting", "sensor_seed", "pos_rms", "pos_max", "att_deg",
                        "sat_percent", "thrust_rate", "within_1m", "error_steps"])
            for (name, s, seed), fig in study.cache.items():
                w.writerow([name, s.label(), "" if seed is None else seed, fig["pos_rms"],
                            fig["pos_max"], fig["att_deg"], fig["sat"], fig["rate"],
                            fig["within"], fig["errors"]])


def _write(path: Path | None, study: Study, res: dict[str, Any]) -> None:
    """``res`` and every run of ``study`` (scenario, setting, sensor seed, figures) as JSON."""
    if path is None:
        return
    sc = study.base[NOISY]
    res["models"] = [{"setting": setting_dict(s), **model_prediction(s, sc)}
                     for s in _unique(s for _, s, _ in study.cache)]  # fmt: skip
    res["runs"] = [{"scenario": name, "setting": setting_dict(s), "sensor_seed": seed, **fig}
                   for (name, s, seed), fig in study.cache.items()]  # fmt: skip
    res["run_count"], res["wall_s"] = study.runs, study.wall
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(res, indent=1) + "\n", encoding="utf-8")


if __name__ == "__main__":
    main()
