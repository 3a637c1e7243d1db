#!/usr/bin/env python3
"""Opt-in long fuzz run of fuzz/fuzz_ctrl.c: a given number of executions under ASan + UBSan.

Builds the harness with clang (every sanitizer report is a crash: -fno-sanitize-recover=all)
and runs libFuzzer for N executions in all (``--runs``, or ``$MSVCTL_FUZZ_RUNS``, default
10 million), split over ``--workers`` processes, from a working copy of fuzz/corpus (kept
in ``--work`` between runs: a second run continues from the grown corpus). Prints the
executions, the rate and the corpus size; exits 1 on any finding (the crash inputs are in
WORK/artifacts, each replayable with ``WORK/fuzz_ctrl FILE``), 0 when every execution ran
clean.

Build: the harness gets libFuzzer's full instrumentation; the library sources (c_src/)
get the coverage counters and both sanitizers but not the comparison tracing
(``-fno-sanitize-coverage=trace-cmp``): traced 64-bit compares of the library's loops took
half of the run time, and the integer inputs that matter (thruster count, masks, kinds,
priorities) are compared in the harness, which keeps it. tests/test_hardening.py builds
everything with the full set for its short run.

``--json FILE`` also writes the run's figures (executions, wall time, rate, workers, corpus
size, findings, the commit) to FILE: docs/hardening.md's figures are generated from
``bench/results/fuzz_long.json``.

Usage: python fuzz/run_long.py [--runs N] [--workers W] [--work DIR] [--max-len B] [--json F]
  e.g. MSVCTL_FUZZ_RUNS=10000000 python fuzz/run_long.py --workers 2
"""

from __future__ import annotations

import argparse
import json
import math
import os
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
COMMON = [
    "-std=c99", "-g", "-O1", "-fno-omit-frame-pointer", "-fno-sanitize-recover=all",
    "-Wall", "-Wextra", "-Wpedantic", "-Wconversion", "-Wshadow", "-Werror",
]  # fmt: skip
LIB_SAN = ["-fsanitize=fuzzer-no-link,address,undefined", "-fno-sanitize-coverage=trace-cmp"]
HARNESS_SAN = ["-fsanitize=fuzzer,address,undefined"]
MAX_LEN = 8192  # as tests/test_hardening.py (FUZZ_MAX_LEN)
UNIT_TIMEOUT_S = 25  # a hang, not a slow input (tests/test_hardening.py)


def build(work: Path, clang: str) -> Path:
    """The harness binary in ``work`` (library objects without comparison tracing)."""
    objs = work / "obj"
    objs.mkdir(parents=True, exist_ok=True)
    inc = ["-I", str(ROOT / "include")]
    out = []
    for src in sorted((ROOT / "c_src").glob("*.c")):
        obj = objs / (src.stem + ".o")
        subprocess.run([clang, *COMMON, *LIB_SAN, *inc, "-c", str(src), "-o", str(obj)],
                       check=True)  # fmt: skip
        out.append(str(obj))
    exe = work / "fuzz_ctrl"
    subprocess.run([clang, *COMMON, *HARNESS_SAN, *inc, str(ROOT / "fuzz" / "fuzz_ctrl.c"), *out,
                    "-lm", "-o", str(exe)], check=True)  # fmt: skip
    return exe


def main() -> int:
    """Command line (see the module docstring)."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=int(os.environ.get("MSVCTL_FUZZ_RUNS", "10000000")))
    ap.add_argument("--workers", type=int, default=1)
    ap.add_argument("--work", type=Path, default=Path("/tmp/msvctl-fuzz-long"))
    ap.add_argument("--max-len", type=int, default=MAX_LEN)
    ap.add_argument("--json", type=Path, help="also write the run's figures to this file")
    args = ap.parse_args()
    if args.runs < 1 or args.workers < 1:
        ap.error("--runs and --workers must be >= 1")
    clang = shutil.which("clang")
    if clang is None:
        print("clang not found (Debian: clang, with the libFuzzer runtime)", file=sys.stderr)
        return 2
    work = args.work.resolve()
    corpus, artifacts = work / "corpus", work / "artifacts"
    work.mkdir(parents=True, exist_ok=True)
    artifacts.mkdir(exist_ok=True)
    if not corpus.is_dir():
        shutil.copytree(ROOT / "fuzz" / "corpus", corpus)
    exe = build(work, clang)
    per_job = math.ceil(args.runs / args.workers)
    env = dict(os.environ)
    env.setdefault("ASAN_OPTIONS", "abort_on_error=1:detect_leaks=1")
    env.setdefault("UBSAN_OPTIONS", "print_stacktrace=1:halt_on_error=1")
    cmd = [str(exe), str(corpus), f"-runs={per_job}", f"-max_len={args.max_len}",
           f"-timeout={UNIT_TIMEOUT_S}", "-print_final_stats=1",
           f"-artifact_prefix={artifacts}/"]  # fmt: skip
    if args.workers > 1:
        cmd += [f"-jobs={args.workers}", f"-workers={args.workers}"]
    for old in work.glob("fuzz-*.log"):
        old.unlink()
    t0 = time.monotonic()
    log = work / "fuzz.log"
    with open(log, "w") as f:
        proc = subprocess.run(cmd, cwd=work, env=env, stdout=f, stderr=subprocess.STDOUT,
                              check=False)  # fmt: skip
    wall = time.monotonic() - t0
    # with -jobs, libFuzzer copies each job's log (fuzz-N.log) into its own output
    # (fuzz.log): count the jobs' logs only, or every execution is counted twice
    logs = sorted(work.glob("fuzz-*.log")) or [log]
    text = "\n".join(p.read_text(errors="replace") for p in logs)
    execs = sum(int(m) for m in re.findall(r"stat::number_of_executed_units:\s*(\d+)", text))
    crashes = sorted(p.name for p in artifacts.iterdir())
    seeds = len(list((ROOT / "fuzz" / "corpus").iterdir()))
    if args.json:
        commit = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--short", "HEAD"],
                                capture_output=True, text=True, check=False).stdout.strip()
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps({
            "runs_asked": args.runs, "executions": execs, "wall_s": wall, "workers": args.workers,
            "rate_per_s": execs / max(wall, 1e-9), "seeds": seeds,
            "corpus": len(list(corpus.iterdir())), "findings": len(crashes),
            "libfuzzer_exit": proc.returncode, "commit": commit, "max_len": args.max_len,
        }, indent=1) + "\n")  # fmt: skip
    print(f"{execs} executions in {wall:.0f} s ({execs / max(wall, 1e-9):.0f}/s, "
          f"{args.workers} worker(s)), corpus {len(list(corpus.iterdir()))} inputs, "
          f"findings {len(crashes)}; logs {work}/fuzz*.log")  # fmt: skip
    if proc.returncode != 0 or crashes or execs < args.runs:
        for name in crashes:
            print(f"finding: {artifacts / name}  (replay: {exe} {artifacts / name})")
        print(f"libFuzzer exit {proc.returncode}; executions {execs} of {args.runs}",
              file=sys.stderr)  # fmt: skip
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
