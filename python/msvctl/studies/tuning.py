"""Tuning from a sensor suite: the navigator's and the controller's settings, with the
position and thrust noise they are predicted to give, checked against a run (issue 21;
docs/navigation.md, "Tuning from a sensor suite"; ``msvctl tune SUITE``).

The procedure:

1. **The navigator's settings** come from the suite's figures
   (:func:`msvctl.scenario.navigation.derived_settings`: the measurement noise, the depth
   bias prior, the timeouts); the process noise and the mode limits keep their defaults.
2. **The estimate's noise**: the navigator alone on the suite's sensors over a straight
   survey leg (``speed`` m/s north at ``depth`` m, the attitude level, for ``duration`` s;
   the first ``settle`` s left out): per NED axis the std of the position error and of the
   velocity error's increments from sample to sample. The controller tracks the position
   error as it is (it is slow: it enters the true position error whole); the velocity
   increments are what the observer differentiates, white with the std
   ``sigma_v = std(increment) / sqrt(2)`` for the noise model.
3. **The controller's setting**: every candidate of :data:`CANDIDATES` (observer bandwidth,
   order, velocity low-pass; Tp the letter's 2 s) through the linear noise model of the
   sampled loop (:func:`msvctl.studies.noise_model.axis_model`, docs/noise.md), with the
   velocity noise above and the AHRS's attitude and rate noise for the angles; predicted
   position RMS = sqrt(estimate error^2 + the model's noise part^2), predicted thrust rate
   the model's mean |T_k - T_(k-1)| / dt and thrust noise std through B^+. Chosen: among
   the stable candidates whose thrust noise std is within :data:`T_SHARE_MAX` of the
   smallest thrust limit and whose predicted position RMS is within 5 % of the best of
   them, the one of least thrust rate (the noise study's rule, docs/noise.md).
4. **The check**: the scenario (default ``real_sensors``; its ``[navigator]`` table kept,
   the defaults without one) with the suite, one closed-loop
   run per candidate in the order of step 3 (least predicted thrust rate first), until one
   is saturated less than :data:`SAT_MAX` of the time with no refused step: its position
   RMS, thrust rate and saturation beside the prediction. The linear model knows neither
   the DVL's sample-and-hold nor the navigator's filtering in the loop, so that a setting
   it finds quiet may still ring in the closed loop: the check is part of the procedure.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from msvctl.control.controller import mpc_gains
from msvctl.control.navigator import Navigator
from msvctl.errors import MsvError
from msvctl.model.dynamics import mass_matrix, thruster_matrix
from msvctl.scenario.nav_sensors import NavSensors, parse_nav_sensors
from msvctl.scenario.navigation import check_latencies, derived_settings
from msvctl.scenario.scenario import Scenario, load_scenario, scenario_replace
from msvctl.studies.noise_model import axis_model

__all__ = ["CANDIDATES", "T_SHARE_MAX", "Candidate", "TuneResult", "estimate_noise", "tune"]

#: The largest thrust noise std a chosen setting may have, as a share of the smallest
#: thrust limit: 4 sigma within the limit, so that noise alone seldom saturates.
T_SHARE_MAX = 0.25
#: A checked setting passes when the run is saturated less than this share of the time
#: (and refuses no step): issue 21's aim for real_sensors.
SAT_MAX = 0.05


@dataclass(frozen=True)
class Candidate:
    """A controller setting the tuning considers."""

    observer_bandwidth: float  #: Lambda, 1/s
    observer_order: int  #: 1 or 2
    velocity_filter_bandwidth: float  #: 1/s, 0 = off
    Tp: float = 2.0  #: s

    def keys(self) -> dict[str, Any]:
        """The [controller] keys of this setting (scenario_replace keyword arguments)."""
        return {
            "controller__observer_bandwidth": self.observer_bandwidth,
            "controller__observer_order": self.observer_order,
            "controller__velocity_filter_bandwidth": self.velocity_filter_bandwidth,
            "controller__Tp": self.Tp,
            "controller__pose_filter_gain": 0.0,
        }

    def label(self) -> str:
        """A short text of the setting."""
        v = self.velocity_filter_bandwidth
        vel = "off" if v == 0.0 else f"{v:g}"
        return (f"Lambda {self.observer_bandwidth:g}, order {self.observer_order}, "
                f"velocity filter {vel}")  # fmt: skip


#: The settings the tuning chooses from: Lambda from the letter's 70 down to 0.5 1/s (it must
#: stay above the loop's natural frequency sqrt(k0) = 0.91 1/s, or near it), both observer
#: orders, the velocity low-pass off or at 3 1/s.
CANDIDATES: tuple[Candidate, ...] = tuple(
    Candidate(lam, order, vel)
    for lam in (1.0, 2.0, 5.0, 10.0, 20.0, 70.0)
    for order in (1, 2)
    for vel in (0.0, 3.0)
)


@dataclass
class TuneResult:
    """What :func:`tune` found (JSON-able with :meth:`as_dict`)."""

    suite: str
    scenario: str
    navigator: dict[str, Any]
    estimate_noise: dict[str, list[float]]
    candidates: list[dict[str, Any]]
    choice: dict[str, Any]
    check: dict[str, float] | None = None
    checks: list[dict[str, Any]] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)

    def as_dict(self) -> dict[str, Any]:
        """The result as plain data."""
        return dataclasses.asdict(self)

    def markdown(self) -> str:
        """The tables ``msvctl tune`` prints."""
        lines = [f"Tuning for the sensor suite `{self.suite}` (scenario `{self.scenario}`)", ""]
        lines += ["Navigator settings (from the suite):", ""]
        lines += [f"- `{k}` = {v}" for k, v in self.navigator.items()]
        en = self.estimate_noise
        lines += ["", "Estimate noise (navigator alone, straight leg): position error std "
                  + ", ".join(f"{v:.3g}" for v in en["pos"]) + " m; velocity increment std "
                  + ", ".join(f"{v:.3g}" for v in en["dvel"]) + " m/s (x y z)", ""]  # fmt: skip
        lines += ["| controller setting | stable | predicted position RMS (cm) | "
                  "predicted thrust rate (N/s) | predicted thrust std (N) |",
                  "|---|---|---|---|---|"]  # fmt: skip
        for c in self.candidates:
            mark = " **(chosen)**" if c["label"] == self.choice["label"] else ""
            pos = "-" if not c["stable"] else f"{100 * c['pos']:.2f}"
            rate = "-" if not c["stable"] else f"{c['rate']:.0f}"
            tstd = "-" if not c["stable"] else f"{c['T_std']:.0f}"
            lines.append(f"| {c['label']}{mark} | {'yes' if c['stable'] else 'no'} | {pos} "
                         f"| {rate} | {tstd} |")  # fmt: skip
        if self.checks:
            lines += ["", f"Checks, one run of `{self.scenario}` each, in the order above:", "",
                      "| setting | position RMS (cm) | max (cm) | thrust rate (N/s) | "
                      "saturated | refused steps |", "|---|---|---|---|---|---|"]  # fmt: skip
            for ch in self.checks:
                lines.append(
                    f"| {ch['label']} | {100 * ch['pos_rms']:.2f} | {100 * ch['pos_max']:.1f} "
                    f"| {ch['thrust_rate']:.0f} | {100 * ch['saturation']:.1f} % | "
                    f"{ch['error_steps']:.0f} |"
                )
        if self.check is not None:
            ch = self.check
            lines += ["", f"Chosen: {self.choice['label']}; one run of `{self.scenario}`: "
                      f"position RMS {100 * ch['pos_rms']:.2f} cm (predicted "
                      f"{100 * self.choice['pos']:.2f}), thrust rate {ch['thrust_rate']:.0f} "
                      f"N/s (predicted {self.choice['rate']:.0f}), saturated "
                      f"{100 * ch['saturation']:.2f} % of the time, {ch['error_steps']:.0f} "
                      "refused steps"]  # fmt: skip
        lines += [*self.notes]
        return "\n".join(lines) + "\n"


def _leg(dt: float, n: int, speed: float, depth: float) -> tuple[np.ndarray, np.ndarray]:
    t = np.arange(n) * dt
    eta = np.zeros((n, 6))
    eta[:, 0], eta[:, 2] = speed * t, depth
    nu = np.zeros((n, 6))
    nu[:, 0] = speed
    return eta, nu


def estimate_noise(sensors: NavSensors, dt: float = 0.05, duration: float = 300.0,
                   settle: float = 60.0, speed: float = 0.5, depth: float = 50.0,
                   seed: int = 0) -> dict[str, list[float]]:  # fmt: skip
    """The navigator's estimate noise on ``sensors`` over a straight leg (see the module
    docstring, step 2): ``pos`` (std of the position error, m), ``dvel`` (std of the NED
    velocity error's sample-to-sample increments, m/s), ``vel`` (std of the velocity error)
    per NED axis."""
    n = round(duration / dt)
    eta, nu = _leg(dt, n, speed, depth)
    ns = sensors if sensors.seed is not None else dataclasses.replace(sensors, seed=seed)
    meas = ns.realise(eta, nu, dt)
    nav = Navigator(dt=dt, **derived_settings(sensors))
    perr, verr = np.full((n, 3), np.nan), np.full((n, 3), np.nan)
    for k in range(n):
        out = nav.step(meas.record(k))
        if out.mode != 2:
            c, s = math.cos(out.eta[5]), math.sin(out.eta[5])
            v_ned = np.array([c * out.nu[0] - s * out.nu[1], s * out.nu[0] + c * out.nu[1],
                              out.nu[2]])  # fmt: skip
            perr[k], verr[k] = out.eta[:3] - eta[k, :3], v_ned - nu[k, :3]
    keep = slice(round(settle / dt), n)
    p, v = perr[keep], verr[keep]
    if np.isnan(p).any():
        raise MsvError("the navigator had no valid estimate on the leg after the settling "
                         "time: the suite lacks a position sensor")  # fmt: skip
    return {"pos": np.std(p, axis=0).tolist(), "vel": np.std(v, axis=0).tolist(),
            "dvel": np.std(np.diff(v, axis=0), axis=0).tolist()}  # fmt: skip


def _predict(c: Candidate, sc: Scenario, noise: dict[str, list[float]],
             att_std: np.ndarray, rate_std: np.ndarray) -> dict[str, Any]:  # fmt: skip
    veh = sc.nominal_vehicle()
    M = np.diag(mass_matrix(veh))
    B = thruster_matrix(veh)
    Bp = B.T @ np.linalg.inv(B @ B.T)
    k0, k1 = mpc_gains(c.Tp)
    sig_v = np.concatenate([np.asarray(noise["dvel"]) / math.sqrt(2.0), rate_std])
    sig_p = np.concatenate([np.zeros(3), att_std])  # the position error enters whole
    ax = [axis_model(float(M[j]), k0, k1, sc.dt, c.observer_bandwidth, c.observer_order, 0.0,
                     c.velocity_filter_bandwidth, float(sig_p[j]), float(sig_v[j]))
          for j in range(6)]  # fmt: skip
    stable = max(a["rho"] for a in ax) < 1.0
    if not stable:
        return {"label": c.label(), "stable": False, "pos": math.inf, "rate": math.inf,
                "T_std": math.inf, "T_share": math.inf, "keys": c.keys()}  # fmt: skip
    std_dT = np.sqrt(Bp**2 @ np.array([a["dtau"] ** 2 for a in ax]))
    std_T = np.sqrt(Bp**2 @ np.array([a["tau"] ** 2 for a in ax]))
    pos = math.sqrt(float(np.sum(np.square(noise["pos"]))) + sum(a["e"] ** 2 for a in ax[:3]))
    rate = math.sqrt(2.0 / math.pi) * float(np.mean(std_dT)) / sc.dt
    limit = float(np.min(np.minimum(np.abs(veh.thrust_min), np.abs(veh.thrust_max))))
    return {"label": c.label(), "stable": True, "pos": pos, "rate": rate,
            "T_std": float(np.max(std_T)), "T_share": float(np.max(std_T)) / limit,
            "keys": c.keys()}  # fmt: skip


def tune(
    suite: str,
    scenario: str | Scenario = "real_sensors",
    *,
    check: bool = True,
    candidates: tuple[Candidate, ...] = CANDIDATES,
    max_checks: int = 6,
) -> TuneResult:
    """The procedure of the module docstring for the bundled suite (or suite file) ``suite``;
    ``check`` runs the scenario with the suite (DOB-MPC) for the predicted best settings in
    turn, at most ``max_checks``, until one passes."""
    sensors = parse_nav_sensors({"suite": suite})
    sc = scenario if isinstance(scenario, Scenario) else load_scenario(scenario)
    check_latencies(sensors, sc.dt)
    nav = derived_settings(sensors)
    noise = estimate_noise(sensors, dt=sc.dt)
    att = np.zeros(3) if sensors.ahrs is None else np.asarray(sensors.ahrs.att_std, float)
    rate = np.zeros(3) if sensors.ahrs is None else np.asarray(sensors.ahrs.rate_std, float)
    rows = [_predict(c, sc, noise, att, rate) for c in candidates]
    ok = [r for r in rows if r["stable"] and r["T_share"] <= T_SHARE_MAX]
    if not ok:
        raise MsvError("no candidate setting is stable with its thrust noise std within "
                         f"{T_SHARE_MAX:g} of the thrust limits on this suite's noise")  # fmt: skip
    best = min(r["pos"] for r in ok)
    ranked = sorted((r for r in ok if r["pos"] <= 1.05 * best), key=lambda r: r["rate"])
    res = TuneResult(suite=suite, scenario=sc.name, navigator=nav, estimate_noise=noise,
                     candidates=rows, choice=ranked[0])  # fmt: skip
    if not check:
        return res
    from msvctl.sim.loop import simulate

    res.checks = []
    for r in ranked[:max_checks]:
        # the suite's sensors, the scenario's [navigator] (or the defaults without one)
        extra: dict[str, Any] = {} if sc.navigator is not None else {"navigator": {}}
        run_sc = scenario_replace(sc, nav_sensors={"suite": suite, "seed": 21}, **extra,
                                  **r["keys"])  # fmt: skip
        run = simulate(run_sc, "dob-mpc")
        pe = np.linalg.norm(run.error()[:-1, :3], axis=1)
        m = run.metrics()
        got = {"label": r["label"], "pos_rms": math.sqrt(float(np.mean(pe**2))),
               "pos_max": float(pe.max()), "thrust_rate": float(m["thrust_rate"]),
               "saturation": float(m["saturation_fraction"]),
               "error_steps": float(m["error_steps"])}  # fmt: skip
        res.checks.append(got)
        if got["saturation"] < SAT_MAX and got["error_steps"] == 0:
            res.choice, res.check = r, got
            break
    else:
        res.notes.append(f"No checked setting saturated under {100 * SAT_MAX:g} % of the time "
                         "without refused steps: the prediction's first is kept.")  # fmt: skip
        res.check = res.checks[0]
    return res
