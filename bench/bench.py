"""Benchmarks: the C controller step (native), the same step through cffi, and whole runs.

Usage: python bench/bench.py [--scenario paper]. Prints medians over repeats measured in
this one run, and the ratios between them; machines are shared, so compare within a run.
"""

from __future__ import annotations

import argparse
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import msvctl
from msvctl.control.factory import controller_for
from msvctl.sim.loop import simulate

HERE = Path(__file__).resolve().parent


def c_bench(scenario: str, precision: str, workdir: Path) -> str:
    """Build bench_ctrl for ``precision`` and run it on the scenario's DOB-MPC config."""
    sc = msvctl.load_scenario(scenario)
    ctrl = controller_for(sc, "dob-mpc", precision=precision)  # type: ignore[arg-type]
    cfg_file = workdir / f"cfg_{precision}.bin"
    cfg_file.write_bytes(bytes(ctrl.backend.ffi.buffer(ctrl._cfg)))
    build = workdir / f"build_{precision}"
    flag = "ON" if precision == "float" else "OFF"
    subprocess.run(
        ["cmake", "-S", str(HERE), "-B", str(build), "-DCMAKE_BUILD_TYPE=Release",
         f"-DMSVCTL_USE_FLOAT={flag}"],
        check=True, capture_output=True,
    )
    subprocess.run(["cmake", "--build", str(build)], check=True, capture_output=True)
    res = subprocess.run(
        [str(build / "bench_ctrl"), str(cfg_file)], check=True, capture_output=True, text=True
    )
    return res.stdout


def py_step_bench(scenario: str, repeats: int = 15, calls: int = 2000) -> float:
    """Median microseconds per Controller.step through cffi (numpy in, numpy out)."""
    sc = msvctl.load_scenario(scenario)
    ctrl = controller_for(sc, "dob-mpc")
    eta, nu, z = np.zeros(6), np.array([0.5, 0, 0, 0, 0, 0.0]), np.zeros(6)
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(calls):
            ctrl.step(eta, nu, z, z, z)
        times.append((time.perf_counter() - t0) / calls * 1e6)
    return statistics.median(times)


def sim_bench(scenario: str, repeats: int = 5) -> dict[str, float]:
    """Median wall time of one whole simulation per controller, s."""
    out = {}
    for kind in msvctl.KINDS:
        out[kind] = statistics.median(
            simulate(scenario, kind).wall_time for _ in range(repeats)
        )
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--scenario", default="paper", help="scenario name or path (default paper)")
    args = ap.parse_args()
    if shutil.which("cmake") is None:
        print("bench: cmake not found", file=sys.stderr)
        return 2
    with tempfile.TemporaryDirectory() as tmp:
        for precision in ("double", "float"):
            print(f"== C, {precision} (native, -O2/Release)")
            print(c_bench(args.scenario, precision, Path(tmp)), end="")
    us = py_step_bench(args.scenario)
    print(f"== Python Controller.step through cffi: median {us:.2f} us per call")
    sims = sim_bench(args.scenario)
    sc = msvctl.load_scenario(args.scenario)
    for kind, s in sims.items():
        print(f"== simulate({args.scenario!r}, {kind!r}): median {s:.3f} s for {sc.n_steps} "
              f"steps ({sc.duration / s:.0f}x real time)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
