"""SIL speed: x real time of msvctl.simulate per controller and engine (Python loop, C loop).

Usage: python bench/sil_speed.py [--scenario paper] [--repeats 7]

One process, the scenario loaded once (as a campaign does); each figure is the median
over ``--repeats`` runs of ``simulate(...).wall_time``, which includes all of simulate's
Python setup (vehicles, controller, plant, pre-sampling the reference, the disturbance
and the sensors) and the loop. Also prints where the C engine's time goes (median of
each setup part, timed separately) so that the remaining Python share is visible.
The machine is shared: compare figures of one run with each other.
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections.abc import Callable

import numpy as np

import msvctl
from msvctl.sim import controller_for


def _median_ms(fn: Callable[[], object], repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return 1e3 * statistics.median(times)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--scenario", default="paper", help="scenario name or path (default paper)")
    ap.add_argument("--repeats", type=int, default=7, help="runs per figure (median)")
    args = ap.parse_args()
    sc = msvctl.load_scenario(args.scenario)
    duration = sc.n_steps * sc.dt
    print(
        f"scenario {sc.name}: {duration:g} s simulated, {sc.n_steps} steps, "
        f"{sc.plant_substeps} RK4 sub-steps each; median of {args.repeats} runs"
    )
    print(f"{'controller':<10} {'engine':<7} {'wall (ms)':>10} {'x real time':>12}")
    speed: dict[tuple[str, str], float] = {}
    for kind in msvctl.KINDS:
        for engine in ("python", "c"):
            msvctl.simulate(sc, kind, engine=engine)  # warm-up (imports, caches)
            walls = [msvctl.simulate(sc, kind, engine=engine).wall_time
                     for _ in range(args.repeats)]  # fmt: skip
            wall = statistics.median(walls)
            speed[(kind, engine)] = duration / wall
            print(f"{kind:<10} {engine:<7} {1e3 * wall:>10.2f} {duration / wall:>12.0f}")
    for kind in msvctl.KINDS:
        print(f"{kind}: C loop / Python loop = {speed[(kind, 'c')] / speed[(kind, 'python')]:.1f}x")

    # where the C engine's time goes (dob-mpc): each setup part alone
    nominal = sc.nominal_vehicle()
    n_sub = sc.plant_substeps
    t = np.arange(sc.n_steps + 1) * sc.dt
    t_fine = np.arange(2 * n_sub * sc.n_steps + 1) * (sc.dt / n_sub / 2.0)
    ref = sc.reference()
    dist = sc.disturbance(None)
    parts = {
        "nominal vehicle": lambda: sc.nominal_vehicle(),
        "plant vehicle": lambda: sc.plant_vehicle(nominal, None),
        "controller init": lambda: controller_for(sc, "dob-mpc", nominal),
        "reference (N+1 samples)": lambda: ref.evaluate(t),
        "disturbance (RK4 stage grid)": lambda: dist.evaluate(t_fine),
    }
    print("C engine, dob-mpc: setup parts (median ms)")
    for name, fn in parts.items():
        print(f"  {name:<30} {_median_ms(fn, args.repeats):8.3f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
