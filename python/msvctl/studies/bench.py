"""``msvctl bench``: explicit against online MPC, side by side in the same SIL.

Four controllers on the letter's scenario (``paper``):

- ``dob-mpc``: the explicit DOB-MPC (the C step);
- ``mpc``: the explicit MPC law (13) without the observer (W_hat = 0). It is the C I-MPC
  kind with its integral gain K_I = 0 ([controller] k_i = 0), which is exactly law (13)
  with W_hat = 0: no C change, no separate code path;
- ``nmpc``: the online NMPC of :mod:`msvctl.control.nmpc` (no disturbance estimate);
- ``dob-nmpc``: the same NMPC given the NDOB's W_hat.

Per controller: compute time per step (median, p99, max), RMS tracking error per axis
(after the scenario's ``settle_time``) and the ratio of online to explicit step time
(``nmpc`` / ``mpc`` and ``dob-nmpc`` / ``dob-mpc``). The explicit step time is that of the
C call ``msv_ctrl_step`` alone, timed around the cffi call (so it includes the ~0.1-0.3 us
of the call itself); the NMPC step time is the whole Python step (input checks through the
C controller, IPOPT, output). The saturated-step cost: the same four on a scenario with
thrust limits (``current_step`` cut to ``sat_duration`` s with its 0.3 m/s current turned
against the first survey leg from 5 s on, so that thrusters saturate within the cut),
times per step split into steps with a thruster at a limit and the others.

Machines are shared: compare figures from one run, and read ``load`` (the 1-minute load
average at the start) next to them.
"""

from __future__ import annotations

import json
import os
import platform
import time
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
import numpy.typing as npt

from msvctl.control.allocation import LostDirections
from msvctl.control.controller import Controller, StepOutput
from msvctl.control.interface import ControllerLike
from msvctl.scenario.scenario import Scenario, load_scenario, scenario_replace
from msvctl.sim.loop import SimResult, simulate

__all__ = ["BENCH_KINDS", "bench_markdown", "run_bench", "saturation_scenario"]

#: The controllers ``msvctl bench`` compares, in table order.
BENCH_KINDS = ("dob-mpc", "mpc", "nmpc", "dob-nmpc")

#: The explicit controller each online one is timed against.
_PEERS = {"nmpc": "mpc", "dob-nmpc": "dob-mpc"}

ProgressFn = Callable[[str, float], None]


class _Timed(ControllerLike):
    """Proxy that times every ``step`` of the controller it wraps (same interface).

    ``c_times``: the C call ``msv_ctrl_step`` alone (C controllers); ``step_times``: the
    whole step as the SIL calls it; ``cpu_times``: the process CPU time of what is timed
    (the C call, or the whole step), which a loaded machine inflates less than wall time.
    """

    def __init__(self, ctrl: ControllerLike) -> None:
        self.ctrl = ctrl
        self.step_times: list[float] = []
        self.c_times: list[float] = []
        self.cpu_times: list[float] = []
        self._c = isinstance(ctrl, Controller)

    def step(
        self,
        eta: npt.ArrayLike,
        nu: npt.ArrayLike,
        eta_r: npt.ArrayLike,
        eta_dot_r: npt.ArrayLike,
        eta_ddot_r: npt.ArrayLike,
    ) -> StepOutput:
        t0 = time.perf_counter()
        if not self._c:
            p0 = time.process_time()
            out: StepOutput = self.ctrl.step(eta, nu, eta_r, eta_dot_r, eta_ddot_r)
            self.cpu_times.append(time.process_time() - p0)
            self.step_times.append(time.perf_counter() - t0)
            return out
        from msvctl._core import check, put, vector

        c = self.ctrl
        be, inp = c.backend, c._in
        put(be, inp.eta, vector(eta, 6, "eta"))
        put(be, inp.nu, vector(nu, 6, "nu"))
        put(be, inp.eta_r, vector(eta_r, 6, "eta_r"))
        put(be, inp.eta_dot_r, vector(eta_dot_r, 6, "eta_dot_r"))
        put(be, inp.eta_ddot_r, vector(eta_ddot_r, 6, "eta_ddot_r"))
        lib, cs, co = be.lib, c.cdata, c._out
        p1 = time.process_time()
        t1 = time.perf_counter()
        status = lib.msv_ctrl_step(cs, inp, co)
        t2 = time.perf_counter()
        self.cpu_times.append(time.process_time() - p1)
        out = c._output(status)
        self.c_times.append(t2 - t1)
        self.step_times.append(time.perf_counter() - t0)
        check(be, status, f"{c.kind} step")
        return out

    def set_faults(self, failed: npt.ArrayLike) -> int:
        return int(self.ctrl.set_faults(failed))

    def lost(self) -> LostDirections:
        return self.ctrl.lost()

    def report_applied(self, thrust: npt.ArrayLike) -> None:
        self.ctrl.report_applied(thrust)


def saturation_scenario(duration: float = 30.0) -> Scenario:
    """``current_step`` cut to ``duration`` s, its 0.3 m/s current against the first survey
    leg (south-going, ``[current] step_velocity = [-0.3, 0, 0]``) from 5 s with a 5 s ramp
    (both a quarter of the run if it is shorter than 20 s): the thrusters saturate from
    about 13 s on (thrust limits on)."""
    d = float(duration)
    start = min(5.0, 0.25 * d)
    return scenario_replace(
        load_scenario("current_step"),
        duration=d,
        **{
            "current.step_time": start,
            "current.step_velocity": [-0.3, 0.0, 0.0],
            "current.step_ramp": start,
        },
    )


def _kind_run(sc: Scenario, kind: str, progress: ProgressFn | None) -> tuple[SimResult, _Timed]:
    box: list[_Timed] = []

    def wrap(ctrl: ControllerLike) -> _Timed:
        box.append(_Timed(ctrl))
        return box[0]

    run_sc, run_kind = sc, kind
    if kind == "mpc":  # law (13) with W_hat = 0: I-MPC with K_I = 0
        run_sc, run_kind = scenario_replace(sc, controller__k_i=0.0), "i-mpc"
    cb = None if progress is None else (lambda f: progress(kind, f))
    res = simulate(run_sc, run_kind, make_controller=wrap, progress=cb)
    return res, box[0]


def _stats(times: Sequence[float]) -> dict[str, float]:
    a = np.asarray(times, dtype=float) * 1e6
    if a.size == 0:
        return {"median_us": float("nan"), "p99_us": float("nan"), "max_us": float("nan")}
    return {
        "median_us": float(np.median(a)),
        "p99_us": float(np.percentile(a, 99)),
        "max_us": float(a.max()),
    }


def _entry(res: SimResult, tm: _Timed) -> dict[str, Any]:
    times = tm.c_times if tm.c_times else tm.step_times
    out: dict[str, Any] = {
        "timed": "C msv_ctrl_step" if tm.c_times else "whole step (IPOPT)",
        **_stats(times),
        "cpu": _stats(tm.cpu_times),
        "rms": [float(x) for x in res.rms()],
        "steps": len(times),
        "saturated_steps": int(np.count_nonzero(res.sat_mask)),
        "error_steps": int(np.count_nonzero(res.status)),
    }
    inner = tm.ctrl
    if hasattr(inner, "solve_times"):
        out["ipopt_iterations_median"] = float(np.median(inner.iterations))
        out["ipopt_iterations_max"] = int(max(inner.iterations))
        out["solver_failures"] = int(inner.failures)
        out["codegen"] = bool(inner.codegen)
    return out


def _saturated_entry(res: SimResult, tm: _Timed) -> dict[str, Any]:
    times = np.asarray(tm.c_times if tm.c_times else tm.step_times)
    sat = np.asarray(res.sat_mask != 0)[: times.size]
    pos = np.linalg.norm(res.error()[:, :3], axis=1)
    out: dict[str, Any] = {
        "saturated_steps": int(sat.sum()),
        "saturated": _stats(times[sat]),
        "unsaturated": _stats(times[~sat]),
        "position_rms_m": float(np.sqrt(np.mean(pos**2))),
    }
    inner = tm.ctrl
    if hasattr(inner, "iterations"):
        it = np.asarray(inner.iterations)[: sat.size]
        out["ipopt_iterations_median"] = {
            "saturated": float(np.median(it[sat])) if sat.any() else float("nan"),
            "unsaturated": float(np.median(it[~sat])) if (~sat).any() else float("nan"),
        }
        out["solver_failures"] = int(inner.failures)
    return out


def run_bench(
    scenario: Scenario | str = "paper",
    *,
    duration: float | None = None,
    sat_duration: float | None = 30.0,
    kinds: Sequence[str] = BENCH_KINDS,
    nmpc: dict[str, Any] | None = None,
    progress: ProgressFn | None = None,
) -> dict[str, Any]:
    """Run the comparison; returns a JSON-ready dict (see :func:`bench_markdown`).

    Args:
        scenario: the tracking scenario (default the letter's ``paper``).
        duration: cut it to this many seconds (default: whole); ``settle_time`` is then
            limited to half the cut.
        sat_duration: length of :func:`saturation_scenario` (``None``: no saturated run).
        kinds: a subset of :data:`BENCH_KINDS`.
        nmpc: ``[nmpc]`` keys to override in both scenarios (e.g. ``{"codegen": False}``).
        progress: called as ``progress(label, fraction)``.
    """
    for k in kinds:
        if k not in BENCH_KINDS:
            raise ValueError(f"kinds: {k!r} is not one of {', '.join(BENCH_KINDS)}")
    sc = scenario if isinstance(scenario, Scenario) else load_scenario(scenario)
    if duration is not None:
        sc = scenario_replace(
            sc, duration=float(duration), settle_time=min(sc.settle_time, 0.5 * float(duration))
        )
    if nmpc:
        sc = scenario_replace(sc, nmpc={**dict(sc.raw.get("nmpc", {})), **nmpc})
    out: dict[str, Any] = {
        "scenario": sc.name,
        "duration_s": sc.duration,
        "settle_time_s": sc.settle_time,
        "dt_s": sc.dt,
        "host": platform.node(),
        "cpu_count": os.cpu_count(),
        "load": os.getloadavg()[0] if hasattr(os, "getloadavg") else None,
        "controllers": {},
        "ratios": {},
        "cpu_ratios": {},
        "saturated": None,
    }
    for kind in kinds:
        res, tm = _kind_run(sc, kind, progress)
        out["controllers"][kind] = _entry(res, tm)
    ctrl = out["controllers"]
    for online, explicit in _PEERS.items():
        if online in ctrl and explicit in ctrl:
            out["ratios"][f"{online}/{explicit}"] = (
                ctrl[online]["median_us"] / ctrl[explicit]["median_us"]
            )
            out["cpu_ratios"][f"{online}/{explicit}"] = (
                ctrl[online]["cpu"]["median_us"] / ctrl[explicit]["cpu"]["median_us"]
            )
    if sat_duration is not None:
        ssc = saturation_scenario(sat_duration)
        if nmpc:
            ssc = scenario_replace(ssc, nmpc=dict(nmpc))
        sat: dict[str, Any] = {
            "scenario": f"{ssc.name} (cut, current against)",
            "duration_s": ssc.duration,
            "controllers": {},
        }
        for kind in kinds:
            res, tm = _kind_run(ssc, kind, progress)
            sat["controllers"][kind] = _saturated_entry(res, tm)
        out["saturated"] = sat
    return out


_LABELS = {
    "dob-mpc": "explicit DOB-MPC (C)",
    "mpc": "explicit MPC, no observer (C)",
    "nmpc": "online NMPC (IPOPT)",
    "dob-nmpc": "online DOB-NMPC (IPOPT)",
}
_AXES = ("x (m)", "y (m)", "z (m)", "phi (rad)", "theta (rad)", "psi (rad)")


def _us(x: float) -> str:
    return "-" if not np.isfinite(x) else (f"{x:.3g}" if x < 1e4 else f"{x:.4g}")


def bench_markdown(b: dict[str, Any]) -> str:
    """The result of :func:`run_bench` as markdown tables."""
    ctrl = b["controllers"]
    kinds = list(ctrl)
    lines = [
        f"Scenario `{b['scenario']}`, {b['duration_s']:g} s at h = {b['dt_s'] * 1e3:g} ms "
        f"(RMS after {b['settle_time_s']:g} s); load average {b['load']:.2f} on "
        f"{b['cpu_count']} CPUs.",
        "",
        "| | " + " | ".join(_LABELS.get(k, k) for k in kinds) + " |",
        "|---" * (len(kinds) + 1) + "|",
    ]
    for name, key in (
        ("step median (us)", "median_us"),
        ("step p99 (us)", "p99_us"),
        ("step max (us)", "max_us"),
    ):
        lines.append(f"| {name} | " + " | ".join(_us(ctrl[k][key]) for k in kinds) + " |")
    for name, key in (("CPU median (us)", "median_us"), ("CPU p99 (us)", "p99_us")):
        lines.append(f"| {name} | " + " | ".join(_us(ctrl[k]["cpu"][key]) for k in kinds) + " |")
    for j, ax in enumerate(_AXES):
        lines.append(
            f"| RMS e_{ax} | " + " | ".join(f"{ctrl[k]['rms'][j]:.3g}" for k in kinds) + " |"
        )
    lines.append(
        "| IPOPT iterations (median / max) | "
        + " | ".join(
            f"{ctrl[k]['ipopt_iterations_median']:g} / {ctrl[k]['ipopt_iterations_max']}"
            if "ipopt_iterations_median" in ctrl[k]
            else "-"
            for k in kinds
        )
        + " |"
    )
    lines.append("")
    for name, r in b["ratios"].items():
        lines.append(f"- time ratio {name} (medians, wall): {r:,.0f}")
    for name, r in b.get("cpu_ratios", {}).items():
        lines.append(f"- time ratio {name} (medians, CPU): {r:,.0f}")
    lines.append("- timed: explicit = the C call msv_ctrl_step; online = the whole step")
    sat = b.get("saturated")
    if sat:
        sk = list(sat["controllers"])
        lines += [
            "",
            f"Saturated steps: `{sat['scenario']}`, {sat['duration_s']:g} s, thrust limits on.",
            "",
            "| | " + " | ".join(_LABELS.get(k, k) for k in sk) + " |",
            "|---" * (len(sk) + 1) + "|",
            "| saturated steps | "
            + " | ".join(str(sat["controllers"][k]["saturated_steps"]) for k in sk)
            + " |",
        ]
        for part in ("saturated", "unsaturated"):
            for name, key in (("median", "median_us"), ("p99", "p99_us"), ("max", "max_us")):
                lines.append(
                    f"| {part} step {name} (us) | "
                    + " | ".join(_us(sat["controllers"][k][part][key]) for k in sk)
                    + " |"
                )
        lines.append(
            "| IPOPT iterations, median (saturated / not) | "
            + " | ".join(
                "{:g} / {:g}".format(*sat["controllers"][k]["ipopt_iterations_median"].values())
                if "ipopt_iterations_median" in sat["controllers"][k]
                else "-"
                for k in sk
            )
            + " |"
        )
        lines.append(
            "| position RMS (m) | "
            + " | ".join(f"{sat['controllers'][k]['position_rms_m']:.3g}" for k in sk)
            + " |"
        )
    return "\n".join(lines) + "\n"


def bench_json(b: dict[str, Any]) -> str:
    """The result of :func:`run_bench` as JSON text."""
    return json.dumps(b, indent=2, sort_keys=False)
