#!/usr/bin/env python3
"""The controller on real sensors through the onboard navigator (issue 21): the figures of
docs/navigation.md's table, DOB-MPC, one run each (seeded, deterministic for a build).

    python bench/navigation.py --json bench/results/navigation.json

Runs: ``real_sensors``; ``dropouts``; ``real_sensors`` with multipath jumps of 10 m in
1 % of the fixes (the closed loop, and the navigator alone on 30 draws of the sensors over
the real_sensors run's truth: how many jumps the gate rejects) and without any;
``real_sensors`` with a 60 s DVL loss (200-260 s); and with DVL and fixes lost together for
60 s. tools/docs_tables.py renders the
table from the JSON; tests/test_navigation.py asserts issue 21's aims on the same runs.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

import msvctl
from msvctl.control.navigator import HEALTH_BITS, Navigator
from msvctl.scenario.scenario import scenario_replace

DVL_LOSS = {"nav_sensors__dvl__lock_loss": [[200.0, 260.0]],
            "nav_sensors__dvl__lock_loss_rate": 0.0}  # fmt: skip
OUTLIERS = {"nav_sensors__usbl__outlier_probability": 0.01,
            "nav_sensors__usbl__outlier_magnitude": 10.0}  # fmt: skip
LOSS = (200.0, 260.0)


def pos_error(r: msvctl.SimResult) -> np.ndarray:
    """|true position - plan| per controller sample, m."""
    return np.linalg.norm(r.error()[:-1, :3], axis=1)


def figures(r: msvctl.SimResult) -> dict[str, Any]:
    """The closed-loop figures of a run."""
    pe = pos_error(r)
    m = r.metrics()
    w = (r.t_steps >= LOSS[0]) & (r.t_steps < LOSS[1])
    err = np.abs(r.eta_meas[:, :3] - r.eta[:-1, :3])
    inside = err <= 2.0 * r.nav_pos_std
    return {
        "pos_rms": math.sqrt(float(np.mean(pe**2))), "pos_max": float(pe.max()),
        "saturation": float(m["saturation_fraction"]), "thrust_rate": float(m["thrust_rate"]),
        "refused": int(np.count_nonzero(r.status)),
        "zero_thrust_valid": int(np.count_nonzero(np.all(r.thrust == 0.0, axis=1)
                                                  & (r.nav_mode < 2))),
        "degraded": int(np.count_nonzero(r.nav_mode == 1)),
        "degraded_in_loss": int(np.count_nonzero(r.nav_mode[w] == 1)),
        "loss_samples": int(np.count_nonzero(w)),
        "inside_2sigma": np.mean(inside, axis=0).tolist(),
        "inside_2sigma_loss": np.mean(inside[w], axis=0).tolist(),
        "after_loss_max": float(pe[r.t_steps >= LOSS[1] + 60.0].max()),
        "navigator": r.meta["navigator"],
    }  # fmt: skip


def open_loop_outliers(sc: msvctl.Scenario, truth: msvctl.SimResult,
                       seed: int) -> tuple[int, int]:  # fmt: skip
    """The navigator alone on the sensors of ``sc`` drawn with ``seed`` over the truth of a
    run (the pre-roll included): (fixes carrying a multipath jump, those the gate rejected).
    A jump is a fix more than 1 m from the same draw's without outliers (the jump is drawn
    after the noise, which stays the same)."""
    assert sc.navigator is not None and sc.nav_sensors is not None
    pre = round(sc.navigator.pre_roll / sc.dt)
    eta = np.vstack([np.repeat(truth.eta[:1], pre, axis=0), truth.eta[:-1]])
    nu = np.vstack([np.repeat(truth.nu[:1], pre, axis=0), truth.nu[:-1]])
    ns = dataclasses.replace(sc.nav_sensors, seed=seed).shifted(pre * sc.dt)
    assert ns.usbl is not None
    clean = dataclasses.replace(ns, usbl=dataclasses.replace(ns.usbl, outlier_probability=0.0))
    got, ref = ns.realise(eta, nu, sc.dt), clean.realise(eta, nu, sc.dt)
    jumped = (got.fix_valid != 0) & (np.linalg.norm(got.fix - ref.fix, axis=1) > 1.0)
    nav = Navigator(dt=sc.dt, **sc.navigator.config(sc.nav_sensors))
    rejected = np.zeros(got.n, dtype=bool)
    for k in range(got.n):
        rejected[k] = bool(nav.step(got.record(k)).health & HEALTH_BITS["fix_rejected"])
    return int(jumped.sum()), int((jumped & rejected).sum())


def main(argv: list[str] | None = None) -> int:
    """Command line: run, print, write the JSON."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", type=Path, help="write the figures to this file")
    ap.add_argument("--draws", type=int, default=30, help="sensor draws of the outlier count")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    base = msvctl.load_scenario("real_sensors")
    runs: dict[str, Any] = {}
    real = msvctl.simulate(base, "dob-mpc")
    runs["real_sensors"] = figures(real)
    runs["dropouts"] = figures(msvctl.simulate("dropouts", "dob-mpc"))
    out_sc = scenario_replace(base, **OUTLIERS)
    runs["outliers"] = figures(msvctl.simulate(out_sc, "dob-mpc"))
    clean = scenario_replace(base, nav_sensors__usbl__outlier_probability=0.0)
    runs["no_outliers"] = figures(msvctl.simulate(clean, "dob-mpc"))
    counts = np.array([open_loop_outliers(out_sc, real, s) for s in range(args.draws)])
    runs["outliers"]["open_loop"] = {"draws": args.draws, "jumps": int(counts[:, 0].sum()),
                                     "rejected": int(counts[:, 1].sum())}  # fmt: skip
    runs["dvl_loss"] = figures(msvctl.simulate(scenario_replace(base, **DVL_LOSS), "dob-mpc"))
    both = scenario_replace(base, **DVL_LOSS, nav_sensors__usbl__frozen=[list(LOSS)])
    runs["dvl_fix_loss"] = figures(msvctl.simulate(both, "dob-mpc"))
    for name, f in runs.items():
        print(f"{name:13s} RMS {100 * f['pos_rms']:6.2f} cm  max {100 * f['pos_max']:7.1f} cm  "
              f"saturated {100 * f['saturation']:5.1f} %  refused {f['refused']}  degraded "
              f"{f['degraded']}  2-sigma in the loss "
              + " ".join(f"{100 * v:.1f}" for v in f["inside_2sigma_loss"]),
              flush=True)  # fmt: skip
    ol = runs["outliers"]["open_loop"]
    print(f"outliers, navigator alone: {ol['rejected']} of {ol['jumps']} jumps rejected")
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        meta = {"command": "python bench/navigation.py " + " ".join(argv or sys.argv[1:]),
                "wall_s": time.perf_counter() - t0}  # fmt: skip
        args.json.write_text(json.dumps({"meta": meta, "runs": runs}, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
