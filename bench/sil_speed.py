"""SIL speed: x real time of msvctl.simulate per controller and engine (Python loop, C loop).

Usage: python bench/sil_speed.py [--scenario paper] [--repeats 7]

One process, the scenario loaded once (as a campaign does); each figure is the median
over ``--repeats`` runs of ``simulate(...).wall_time``, which includes all of simulate's
Python setup (vehicles, controller, plant, pre-sampling the reference, the disturbance
and the sensors) and the loop, and of the process CPU time of the same call (on a shared
machine the wall time also counts the time other processes hold the cores; the CPU time
is closer to what an idle machine gives). Then where the C engine's time goes: the loop
(``msv_sil_run``) and each setup part, timed separately (CPU, median).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

import msvctl
from msvctl.control.factory import controller_for
from msvctl.sim.loop import _loop_c, _prepare


def _median_ms(fn: Callable[[], object], repeats: int) -> float:
    """Median process CPU time of ``fn()``, ms."""
    times = []
    for _ in range(repeats):
        t0 = time.process_time()
        fn()
        times.append(time.process_time() - t0)
    return 1e3 * statistics.median(times)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--scenario", default="paper", help="scenario name or path (default paper)")
    ap.add_argument("--repeats", type=int, default=7, help="runs per figure (median)")
    ap.add_argument("--json", type=Path, help="also write the figures to this JSON file "
                    "(bench/results/sil_speed.json feeds docs/performance.md)")
    args = ap.parse_args()
    sc = msvctl.load_scenario(args.scenario)
    duration = sc.n_steps * sc.dt
    print(
        f"scenario {sc.name}: {duration:g} s simulated, {sc.n_steps} steps, "
        f"{sc.plant_substeps} RK4 sub-steps each; median of {args.repeats} runs"
    )
    print(
        f"{'controller':<10} {'engine':<7} {'wall (ms)':>10} {'x real time':>12} "
        f"{'CPU (ms)':>10} {'x real time':>12}"
    )
    speed: dict[tuple[str, str], float] = {}
    figures: dict[str, dict[str, dict[str, float]]] = {}
    for kind in msvctl.KINDS:
        for engine in ("python", "c"):
            msvctl.simulate(sc, kind, engine=engine)  # warm-up (imports, caches)
            walls, cpus = [], []
            for _ in range(args.repeats):
                c0 = time.process_time()
                walls.append(msvctl.simulate(sc, kind, engine=engine).wall_time)
                cpus.append(time.process_time() - c0)
            wall, cpu = statistics.median(walls), statistics.median(cpus)
            speed[(kind, engine)] = duration / cpu
            figures.setdefault(kind, {})[engine] = {"wall_ms": 1e3 * wall, "cpu_ms": 1e3 * cpu}
            print(
                f"{kind:<10} {engine:<7} {1e3 * wall:>10.2f} {duration / wall:>12.0f} "
                f"{1e3 * cpu:>10.2f} {duration / cpu:>12.0f}"
            )
    for kind in msvctl.KINDS:
        ratio = speed[(kind, "c")] / speed[(kind, "python")]
        print(f"{kind}: C loop / Python loop = {ratio:.1f}x (CPU)")

    # where the C engine's time goes (dob-mpc): the loop and each setup part alone
    runs = [_prepare(sc, "dob-mpc", None, "double", None) for _ in range(args.repeats)]
    it = iter(runs)
    loop = _median_ms(lambda: _loop_c(next(it), None), args.repeats)
    nominal = sc.nominal_vehicle()
    n_sub = sc.plant_substeps
    t = np.arange(sc.n_steps + 1) * sc.dt
    t_fine = np.arange(2 * n_sub * sc.n_steps + 1) * (sc.dt / n_sub / 2.0)
    ref = sc.reference()
    dist = sc.disturbance(None)
    parts = {
        "the loop in C (msv_sil_run)": lambda: None,
        "all of the setup (_prepare)": lambda: _prepare(sc, "dob-mpc", None, "double", None),
        "nominal vehicle, uncached": lambda: sc.nominal_vehicle(),
        "plant vehicle, uncached": lambda: sc.plant_vehicle(nominal, None),
        "controller init": lambda: controller_for(sc, "dob-mpc", nominal),
        "reference (N+1 samples)": lambda: ref.evaluate(t),
        "disturbance (RK4 stage grid)": lambda: dist.evaluate(t_fine),
    }
    print("C engine, dob-mpc: where the time goes (CPU, median ms)")
    where: dict[str, float] = {}
    for name, fn in parts.items():
        ms = loop if name.startswith("the loop") else _median_ms(fn, args.repeats)
        where[name] = ms
        print(f"  {name:<30} {ms:8.3f}")
    if args.json:
        args.json.write_text(json.dumps({
            "scenario": sc.name, "duration_s": duration, "repeats": args.repeats,
            "load": os.getloadavg()[0], "cpu_count": os.cpu_count(), "controllers": figures,
            "c_engine_dob_mpc_cpu_ms": where,
        }, indent=2) + "\n", encoding="utf-8")  # fmt: skip
        print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
