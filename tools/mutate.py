#!/usr/bin/env python3
"""Mutation check of the property suite (tests/properties).

For each mutation: copy the repository to a temporary directory (the working tree is never
touched), apply the mutation to the copy's C sources, rebuild the cffi extension there
(``cmake -S copy -B copy/build -DMSVCTL_PYTHON=ON -DMSVCTL_BUILD_TESTS=OFF``), copy the two
``_msvctl_*.so`` into the copy's ``python/msvctl`` and run the property suite with
``PYTHONPATH=copy/python:copy/tests`` (hypothesis profile ``mutation``: the ci examples
without shrinking, unless HYPOTHESIS_PROFILE is set). A mutation is *caught* when at least
one property fails. The unmutated copy is run first as the baseline (it must pass).

Usage::

    python tools/mutate.py [--repo .] [--jobs 2] [--only NAME ...] [--markdown OUT.md]

Exit status 0 when the baseline passes and every mutation is caught, 1 otherwise.
"""

from __future__ import annotations

import argparse
import concurrent.futures
import os
import shutil
import subprocess
import sys
import tempfile
import time
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path


@dataclass(frozen=True)
class Mutation:
    """Replace ``old`` by ``new`` in ``path`` (``count`` occurrences expected)."""

    name: str
    path: str
    old: str
    new: str
    count: int
    what: str


MUTATIONS: tuple[Mutation, ...] = (
    Mutation(
        "law-w_hat-sign",
        "c_src/mpc.c",
        "tau[j] = v[j] + n_k[j] - w_hat[j];",
        "tau[j] = v[j] + n_k[j] + w_hat[j];",
        1,
        "sign of W_hat flipped in the law (mpc.c)",
    ),
    Mutation(
        "ndob-forward-euler",
        "c_src/ndob.c",
        "o->phi[j] = MSV_EXP(-bandwidth[j] * h);",
        "o->phi[j] = MSV_R(1) - bandwidth[j] * h;",
        1,
        "observer pole by forward Euler, phi = 1 - lambda h (ndob.c)",
    ),
    Mutation(
        "residual-no-coriolis",
        "c_src/model.c",
        "n[i] = Cn[i] + ",
        "n[i] = MSV_R(0) * Cn[i] + ",
        1,
        "C(nu) nu dropped from the residual n (model.c: law, observer and plant)",
    ),
    Mutation(
        "alloc-weights-ignored",
        "c_src/alloc/geometry.inc",
        "(sc[j] * B[MSV_MAX_THRUSTERS * j + k]) / weight[k];",
        "(sc[j] * B[MSV_MAX_THRUSTERS * j + k]) / (MSV_R(0) * weight[k] + MSV_R(1));",
        1,
        "allocation weights ignored in the Gram matrix (alloc.c)",
    ),
    Mutation(
        "alloc-limits-not-clipped",
        "c_src/alloc/box.inc",
        "    if ((lo_set | hi_set) != 0u) {",
        "    if (0) {",
        1,
        "thrust limits never applied: the pseudo-inverse is returned as it is (alloc.c)",
    ),
    Mutation(
        "alloc-faults-not-redistributed",
        "c_src/alloc/geometry.inc",
        "lex_pinv(a, healthy, a->pinv);",
        "lex_pinv(a, all_mask(a->n), a->pinv);",
        1,
        "set_faults keeps the healthy pseudo-inverse (failed thrusters' share lost) (alloc.c)",
    ),
    Mutation(
        "alloc-never-release",
        "c_src/alloc/lean.inc",
        "            if (pick == NM) {\n                *its = it + 1u;\n                *unique",
        "            if (1) {\n                *its = it + 1u;\n                *unique",
        1,
        "a thruster clamped at a limit is never released (the old heuristic) (alloc.c)",
    ),
    Mutation(
        "mpc-gains-swapped",
        "c_src/mpc.c",
        "*k0 = MSV_R(10) / (MSV_R(3) * Tp * Tp);\n    *k1 = MSV_R(5) / (MSV_R(2) * Tp);",
        "*k1 = MSV_R(10) / (MSV_R(3) * Tp * Tp);\n    *k0 = MSV_R(5) / (MSV_R(2) * Tp);",
        1,
        "k0 and k1 swapped, as in the letter's printed A_sigma (mpc.c)",
    ),
)

_IGNORE = shutil.ignore_patterns(
    ".git", "build*", "_skbuild", "__pycache__", ".hypothesis", ".pytest_cache",
    ".ruff_cache", "results", "*.so", ".venv", ".benchmarks",
)


@dataclass
class Outcome:
    name: str
    built: bool
    failed: list[str]
    passed: int
    seconds: float
    log: str


def _copy(repo: Path, dst: Path) -> Path:
    root = dst / "repo"
    shutil.copytree(repo, root, ignore=_IGNORE, symlinks=True)
    return root


def _apply(root: Path, m: Mutation) -> None:
    p = root / m.path
    text = p.read_text()
    n = text.count(m.old)
    if n != m.count:
        raise RuntimeError(f"{m.name}: expected {m.count} occurrence(s) of {m.old!r} in "
                           f"{m.path}, found {n} (the source changed: update the mutation)")
    p.write_text(text.replace(m.old, m.new))


def _build(root: Path, jobs: int) -> tuple[bool, str]:
    build = root / "build"
    # cmake/gen_cffi.py writes its .cdef next to the generated .c and does not create the
    # directory; with the Makefile generator a fresh tree has no build/cffi yet
    (build / "cffi").mkdir(parents=True, exist_ok=True)
    cmds = [
        ["cmake", "-S", str(root), "-B", str(build), "-DMSVCTL_PYTHON=ON",
         "-DMSVCTL_BUILD_TESTS=OFF", "-DCMAKE_BUILD_TYPE=Release",
         f"-DPython_EXECUTABLE={sys.executable}"],
        ["cmake", "--build", str(build), "-j", str(jobs)],
    ]
    log = []
    for c in cmds:
        r = subprocess.run(c, capture_output=True, text=True)
        log.append(r.stdout + r.stderr)
        if r.returncode != 0:
            return False, "\n".join(log)
    sos = list(build.rglob("_msvctl_*.so"))
    if len(sos) != 2:
        return False, "\n".join(log) + f"\nexpected 2 extension modules, found {sos}"
    for so in sos:
        shutil.copy2(so, root / "python" / "msvctl" / so.name)
    return True, "\n".join(log)


def _run_suite(root: Path, pytest_args: list[str]) -> tuple[list[str], int, str]:
    xml = root / "props.xml"
    env = dict(os.environ)
    env["PYTHONPATH"] = f"{root / 'python'}:{root / 'tests'}"
    env.setdefault("HYPOTHESIS_PROFILE", "mutation")
    env.pop("MSVCTL_RATIOS_FILE", None)
    cmd = [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-p", "no:randomly",
           f"--junitxml={xml}", str(root / "tests" / "properties"), *pytest_args]
    r = subprocess.run(cmd, capture_output=True, text=True, env=env, cwd=root)
    failed: list[str] = []
    passed = 0
    if xml.exists():
        for case in ET.parse(xml).getroot().iter("testcase"):
            module = (case.get("classname") or "").split(".")[-1]
            name = f"{module}::{case.get('name')}"
            if case.find("failure") is not None or case.find("error") is not None:
                failed.append(name)
            elif case.find("skipped") is None:
                passed += 1
    elif r.returncode != 0:
        failed.append(f"<suite crashed, exit {r.returncode}>")
    return sorted(failed), passed, r.stdout[-4000:] + r.stderr[-4000:]


def run_one(repo: Path, m: Mutation | None, jobs: int, pytest_args: list[str],
            keep: bool) -> Outcome:
    """Copy, mutate, build and test; returns the failing properties."""
    t0 = time.perf_counter()
    tmp = Path(tempfile.mkdtemp(prefix="msvctl-mut-"))
    try:
        root = _copy(repo, tmp)
        if m is not None:
            _apply(root, m)
        ok, blog = _build(root, jobs)
        if not ok:
            return Outcome(m.name if m else "baseline", False, ["<build failed>"], 0,
                           time.perf_counter() - t0, blog[-4000:])
        failed, passed, log = _run_suite(root, pytest_args)
        return Outcome(m.name if m else "baseline", True, failed, passed,
                       time.perf_counter() - t0, log)
    finally:
        if not keep:
            shutil.rmtree(tmp, ignore_errors=True)


def markdown(outcomes: list[Outcome]) -> str:
    by = {m.name: m for m in MUTATIONS}
    lines = ["| mutation | what | properties that caught it |", "|---|---|---|"]
    for o in outcomes:
        what = by[o.name].what if o.name in by else "none (must pass)"
        caught = ", ".join(f"`{f}`" for f in o.failed) if o.failed else "**none**"
        if o.name == "baseline":
            caught = "none (all pass)" if not o.failed else f"**FAILS**: {caught}"
        lines.append(f"| {o.name} | {what} | {caught} |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repo", type=Path, default=Path(__file__).resolve().parents[1])
    ap.add_argument("--jobs", type=int, default=2, help="mutants built/tested in parallel")
    ap.add_argument("--only", nargs="*", help="mutation names to run (default all)")
    ap.add_argument("--no-baseline", action="store_true")
    ap.add_argument("--markdown", type=Path, help="write the result table here")
    ap.add_argument("--keep", action="store_true", help="keep the temporary copies")
    ap.add_argument("pytest_args", nargs="*", help="extra pytest arguments (after --)")
    a = ap.parse_args(argv)
    repo = a.repo.resolve()
    muts: list[Mutation | None] = [] if a.no_baseline else [None]
    known = {m.name: m for m in MUTATIONS}
    for name in a.only or list(known):
        if name not in known:
            ap.error(f"unknown mutation {name!r}; known: {', '.join(known)}")
        muts.append(known[name])
    t0 = time.perf_counter()
    with concurrent.futures.ThreadPoolExecutor(max_workers=max(1, a.jobs)) as pool:
        futs = [pool.submit(run_one, repo, m, 1, a.pytest_args, a.keep) for m in muts]
        outcomes = [f.result() for f in futs]
    ok = True
    for o in outcomes:
        status = ("pass" if not o.failed else "FAIL") if o.name == "baseline" else (
            "caught" if o.failed else "NOT CAUGHT")
        if not o.built:
            status, ok = "BUILD FAIL", False
        print(f"{o.name:32s} {status:10s} {o.seconds:6.1f} s  {', '.join(o.failed)}")
        if (o.name == "baseline") == bool(o.failed):
            ok = False
            print(o.log)
    table = markdown(outcomes)
    print()
    print(table)
    print(f"total {time.perf_counter() - t0:.0f} s")
    if a.markdown:
        a.markdown.write_text(table)
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
