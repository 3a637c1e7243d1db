"""Campaign wall time: N runs of a scenario on 1 and 2 local workers and a 2-worker Dask
LocalCluster (msvctl.studies.campaign), and what one run costs.

Usage: python bench/campaign_speed.py [--runs 1000] [--scenario paper]
[--controllers dob-mpc] [--no-dask]. Prints, in one run: the time of one simulation and of
one campaign row (simulation, draws and metrics) in this process, then the wall time of
the whole campaign per backend (without the output files), runs per second, the CPU time
of all its processes, and whether the three tables are byte-identical. The machine is
shared: the load average is printed; compare within one run.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import os
import resource
import statistics
import time
from pathlib import Path

import msvctl
from msvctl.sim.loop import simulate
from msvctl.studies import campaign as cmp


def cpu_seconds() -> float:
    """User + system CPU time of this process and of its waited-for descendants (the
    worker processes, once their pool or cluster is closed)."""
    total = 0.0
    for who in (resource.RUSAGE_SELF, resource.RUSAGE_CHILDREN):
        r = resource.getrusage(who)
        total += r.ru_utime + r.ru_stime
    return total


def main() -> None:
    """Parse the arguments, run the campaigns and print the figures."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=1000, help="runs per campaign (default 1000)")
    ap.add_argument("--scenario", default="paper", help="scenario name or TOML file")
    ap.add_argument("--controllers", nargs="+", default=["dob-mpc"], help="controller kinds")
    ap.add_argument("--seed", type=int, default=0, help="campaign seed (default 0)")
    ap.add_argument("--no-dask", action="store_true", help="skip the Dask LocalCluster")
    ap.add_argument("--json", type=Path, help="also write the figures to this JSON file "
                    "(bench/results/campaign_speed.json feeds docs/performance.md)")
    args = ap.parse_args()
    sc = msvctl.load_scenario(args.scenario)
    kinds = args.controllers

    sim_times = []
    for _ in range(5):
        t = time.perf_counter()
        simulate(sc, kinds[0])
        sim_times.append(time.perf_counter() - t)
    sim = statistics.median(sim_times)
    row_times = []
    for i in range(5):
        t = time.perf_counter()
        cmp.run_row(sc, i, seed=args.seed, controllers=kinds)
        row_times.append(time.perf_counter() - t)
    row = statistics.median(row_times)
    print(f"scenario {sc.name}: {sc.duration:g} s simulated, {sc.n_steps} steps, "
          f"controllers {' '.join(kinds)}")  # fmt: skip
    print(f"one simulate() ({kinds[0]}): {sim * 1e3:.1f} ms "
          f"({sc.duration / sim:.0f}x real time); one campaign row: {row * 1e3:.1f} ms "
          f"(median of 5)")  # fmt: skip

    backends: list[tuple[str, dict[str, object]]] = [
        ("1 worker", {"workers": 1}),
        ("2 workers", {"workers": 2}),
    ]
    if not args.no_dask:
        if importlib.util.find_spec("distributed") is None:
            print("Dask LocalCluster: skipped (pip install 'msvctl[dask]')")
        else:
            backends.append(("Dask LocalCluster, 2 workers", {"dask_local": 2}))
    tables = []
    rows: list[dict[str, object]] = []
    load = os.getloadavg()[0]
    print(f"load average before the campaigns: {os.getloadavg()[0]:.1f} on "
          f"{os.cpu_count()} CPUs (the machine may be shared)")  # fmt: skip
    print(f"\n| backend | wall time for {args.runs} runs (s) | runs/s | ms per run | "
          "CPU s (all processes) |")  # fmt: skip
    print("|---|---|---|---|---|")
    for label, kw in backends:
        c = cpu_seconds()
        t = time.perf_counter()
        res = cmp.campaign(
            sc, args.runs, seed=args.seed, controllers=kinds, **kw  # type: ignore[arg-type]
        )
        wall = time.perf_counter() - t  # includes pool / cluster start-up and shut-down
        cpu = cpu_seconds() - c
        tables.append(res.csv_text())
        rows.append({"backend": label, "wall_s": wall, "cpu_s": cpu})
        print(f"| {label} | {wall:.1f} | {args.runs / wall:.1f} | {wall / args.runs * 1e3:.1f} "
              f"| {cpu:.1f} |", flush=True)  # fmt: skip
    same = all(t == tables[0] for t in tables)
    print(f"\nruns.csv byte-identical across the {len(tables)} backends: {same}")
    if args.json:
        args.json.write_text(json.dumps({
            "scenario": sc.name, "runs": args.runs, "controllers": kinds, "load": load,
            "cpu_count": os.cpu_count(), "identical": same, "backends": rows,
        }, indent=2) + "\n", encoding="utf-8")  # fmt: skip
        print(f"wrote {args.json}")


if __name__ == "__main__":
    main()
