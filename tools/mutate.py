#!/usr/bin/env python3
"""Mutation check of the property suite (tests/properties).

For each mutation: copy the repository to a temporary directory (the working tree is never
touched), apply the mutation to the copy's C sources, rebuild the cffi extension there
(``cmake -S copy -B copy/build -DMSVCTL_PYTHON=ON -DMSVCTL_BUILD_TESTS=OFF``), copy the two
``_msvctl_*.so`` into the copy's ``python/msvctl`` and run the property suite with
``PYTHONPATH=copy/python:copy/tests`` under ``python -S`` (:func:`suite_env`: an editable
install would otherwise import the working tree; the run checks that the copy's package is
the one imported) (hypothesis profile ``mutation``: the ci examples
without shrinking, unless HYPOTHESIS_PROFILE is set). A mutation is *caught* when at least
one property fails; a mutant stops at its first failing property (``-x``; the property
files the mutation names in ``first`` run before the others), unless ``--every-property``
asks for all of them. The unmutated copy is run as the baseline, every property (it must
pass).

Each mutation names its file (``path``, relative to the repository) and the exact text it
replaces, with the number of times that text must occur there (``count``). A mutation that
no longer applies stops the run before anything is built; ``tests/test_mutate.py`` checks
every mutation against the current sources in well under a second, so a refactor that moves
or rewrites a mutated line fails CI at once, naming the mutation and its file (and the
other C files where the text is found, when it moved).

Usage::

    python tools/mutate.py [--repo .] [--jobs 2] [--only NAME ...] [--markdown OUT.md]
    python tools/mutate.py --check       # only check that every mutation applies

``--markdown`` writes the result table with the command, the commit, the date and the time
taken (docs/mutation.md is this file: generated, never typed). Exit status 0 when the
baseline passes and every mutation is caught, 1 otherwise.
"""

from __future__ import annotations

import argparse
import concurrent.futures
import datetime
import os
import shutil
import subprocess
import sys
import sysconfig
import tempfile
import time
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path


@dataclass(frozen=True)
class Mutation:
    """Replace ``old`` by ``new`` in ``path`` (``count`` occurrences expected).

    ``first``: property files (in tests/properties) to run before the others, the ones
    expected to catch the mutant; only the order of the suite (the time to the first
    failure), never which properties run."""

    name: str
    path: str
    old: str
    new: str
    count: int
    what: str
    first: tuple[str, ...] = ()


MUTATIONS: tuple[Mutation, ...] = (
    # ---- the law, the model, the observer
    Mutation(
        "law-w_hat-sign",
        "c_src/msv_internal.h",
        "tau[j] = v[j] + n_k[j] - w_hat[j];",
        "tau[j] = v[j] + n_k[j] + w_hat[j];",
        1,
        "sign of W_hat flipped in the law (msv_mpc_tau)",
        first=("test_prop_closed_loop.py",),
    ),
    Mutation(
        "mpc-gains-swapped",
        "c_src/mpc.c",
        "*k0 = MSV_R(10) / (MSV_R(3) * Tp * Tp);\n    *k1 = MSV_R(5) / (MSV_R(2) * Tp);",
        "*k1 = MSV_R(10) / (MSV_R(3) * Tp * Tp);\n    *k0 = MSV_R(5) / (MSV_R(2) * Tp);",
        1,
        "k0 and k1 swapped, as in the letter's printed A_sigma (msv_mpc_gains)",
        first=("test_prop_closed_loop.py",),
    ),
    Mutation(
        "residual-no-coriolis",
        "c_src/msv_internal.h",
        "n[i] = cn[i] + ",
        "n[i] = MSV_R(0) * cn[i] + ",
        1,
        "C(nu) nu dropped from the residual n (msv_residual_terms: law, observer and plant)",
        first=("test_prop_model.py",),
    ),
    Mutation(
        "ndob-forward-euler",
        "c_src/ndob.c",
        "o->phi[j] = MSV_EXP(-bandwidth[j] * h);",
        "o->phi[j] = MSV_R(1) - bandwidth[j] * h;",
        1,
        "observer pole by forward Euler, phi = 1 - lambda h (msv_ndob_init_order)",
        first=("test_prop_observer_exact.py",),
    ),
    Mutation(
        "ndob-order2-skips-stage",
        "c_src/msv_internal.h",
        "w_hat[j] = phi * o->w_hat[j] + (MSV_R(1) - phi) * stage[j];",
        "w_hat[j] = phi * o->w_hat[j] + (MSV_R(1) - phi) * r;",
        1,
        "order-2 observer: the second section filters the raw residual r, not the first "
        "section's output (msv_ndob_filter)",
        first=("test_prop_observer_exact.py",),
    ),
    # ---- the controller's pre-filters and pitch limit
    Mutation(
        "prefilter-pose-body-rate",
        "c_src/ctrl.c",
        "msv_real d = (c->pose_off[j] + (c->eta_prev[j] - in->eta[j])) + h * rate[j];",
        "msv_real d = (c->pose_off[j] + (c->eta_prev[j] - in->eta[j])) + h * in->nu[j];",
        1,
        "pose pre-filter predicts with the body velocity nu instead of J(eta_f) nu (prefilter)",
        first=("test_prop_prefilter_exact.py", "test_prop_filters.py"),
    ),
    Mutation(
        "prefilter-velocity-pole-as-gain",
        "c_src/ctrl.c",
        "nu_m[j] = in->nu[j] + c->vel_phi[j] * (c->ndob.nu_prev[j] - in->nu[j]);",
        "nu_m[j] = in->nu[j] + (MSV_R(1) - c->vel_phi[j]) * (c->ndob.nu_prev[j] - in->nu[j]);",
        1,
        "velocity pre-filter weighs the old value by 1 - phi instead of phi (prefilter)",
        first=("test_prop_prefilter_exact.py",),
    ),
    Mutation(
        "pitch-limit-on-roll",
        "c_src/ctrl.c",
        "        msv_att_eval(in->eta, &att);\n        if (!pitch_ok(c, att.cth)) {",
        "        msv_att_eval(in->eta, &att);\n        if (!pitch_ok(c, att.cph)) {",
        1,
        "the pitch limit tested on cos(roll) instead of cos(pitch) (step_law, no pose filter)",
        first=("test_prop_pitch_limit.py",),
    ),
    # ---- the allocator: set-up
    Mutation(
        "alloc-weights-ignored",
        "c_src/alloc/geometry.inc",
        "(sc[j] * B[NM * j + k]) / weight[k];",
        "(sc[j] * B[NM * j + k]) / (MSV_R(0) * weight[k] + MSV_R(1));",
        1,
        "allocation weights ignored in the Gram matrix (pinv_subset)",
        first=("test_prop_allocation.py",),
    ),
    Mutation(
        "alloc-faults-not-redistributed",
        "c_src/alloc/geometry.inc",
        "lex_pinv(a, healthy, a->pinv);",
        "lex_pinv(a, all_mask(a->n), a->pinv);",
        1,
        "set_faults keeps the all-thruster pseudo-inverse (failed thrusters' share lost) "
        "(msv_alloc_set_faults)",
        first=("test_prop_allocation.py",),
    ),
    Mutation(
        "alloc-limits-not-clipped",
        "c_src/alloc/box.inc",
        "    if ((lo_set | hi_set) != 0u) {\n        /* clip: the first working set",
        "    if (0) {\n        /* clip: the first working set",
        1,
        "the pseudo-inverse is not clipped into the box: the solve starts (and its fixed "
        "thrusters stay) beyond their limits (alloc_start)",
        first=("test_prop_allocation.py",),
    ),
    # ---- the lean one-level solver
    Mutation(
        "alloc-never-release",
        "c_src/alloc/lean.inc",
        "            if (pick == (unsigned)NM) {\n                if (tiny != 0) {",
        "            if (1) {\n                if (tiny != 0) {",
        1,
        "a thruster clamped at a limit is never released (the old heuristic) (lean_level)",
        first=("test_prop_alloc_optimal.py",),
    ),
    Mutation(
        "lean-vertex-interval-reversed",
        "c_src/alloc/lean.inc",
        "    return tlo <= thi;\n",
        "    return thi <= tlo;\n",
        1,
        "the degenerate vertex's interval test reversed: an empty interval of t proves it "
        "optimal (lean_vertex_ok)",
        first=("test_prop_alloc_optimal.py",),
    ),
    Mutation(
        "lean-lost-test-inverted",
        "c_src/alloc/lean.inc",
        "if (e1 > rounding_limit(e0, del)) {",
        "if (!(e1 > rounding_limit(e0, del))) {",
        1,
        "a least-norm step's lost-wrench test inverted: a step that keeps the wrench within "
        "its rounding allowance is undone, one that loses it is kept (lean_lost)",
        first=("test_prop_alloc_optimal.py",),
    ),
    Mutation(
        "lean-warm-start-worse",
        "c_src/alloc/lean.inc",
        "if (e <= lean_obj(prob, T, r0)) {",
        "if (e >= lean_obj(prob, T, r0)) {",
        1,
        "the warm start replaces the clipped pseudo-inverse when it is worse, not when it is "
        "not worse (lean_warm_pick)",
        first=("test_prop_alloc_budget.py",),
    ),
    Mutation(
        "lean-exit-guard-half-weighted",
        "c_src/alloc/box.inc",
        "const msv_real d = S[j] * y[j] - S[j] * tau[j];",
        "const msv_real d = S[j] * y[j] - tau[j];",
        1,
        "the exit guard's objective drops the wrench weight of tau: it compares another "
        "objective than the start's and replaces good ends by the clipped start (alloc_finish)",
        first=("test_prop_alloc_optimal.py",),
    ),
    Mutation(
        "lean-step-budget-off-by-one",
        "c_src/alloc/lean.inc",
        "    budget -= its;\n",
        "    budget -= its - 1u;\n",
        1,
        "the step budget left to the least-norm level is one too many (lean_solve: "
        "alloc_step_iter, msv_alloc_run_warm's max_iter)",
        first=("test_prop_alloc_budget.py",),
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


def problems(root: Path, muts: tuple[Mutation, ...] = MUTATIONS) -> list[str]:
    """Why mutations do not apply to the sources under ``root`` (empty: all apply).

    A mutation applies when its file exists and holds its text exactly ``count`` times; when
    it does not, the message names the mutation, its file, the count found and the other C
    files (c_src/, include/) that hold the text, if any (the code moved: update ``path``)."""
    out: list[str] = []
    seen: set[str] = set()
    for m in muts:
        if m.name in seen:
            out.append(f"{m.name}: the name is used twice")
        seen.add(m.name)
        if m.old == m.new:
            out.append(f"{m.name}: the mutation changes nothing")
        p = root / m.path
        n = p.read_text().count(m.old) if p.is_file() else -1
        if n == m.count:
            continue
        where = sorted(
            str(q.relative_to(root)) for d in ("c_src", "include") if (root / d).is_dir()
            for q in sorted((root / d).rglob("*.[ch]")) if q != p and m.old in q.read_text()
        )
        found = "the file does not exist" if n < 0 else f"found {n} time(s)"
        moved = f"; the text is in {', '.join(where)} (update the path)" if where else ""
        out.append(f"{m.name}: expected {m.count} occurrence(s) of {m.old!r} in {m.path}, "
                   f"{found}{moved}: the source changed, update the mutation")
    return out


def _apply(root: Path, m: Mutation) -> None:
    bad = problems(root, (m,))
    if bad:
        raise RuntimeError(bad[0])
    p = root / m.path
    p.write_text(p.read_text().replace(m.old, m.new))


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


def suite_env(root: Path) -> tuple[list[str], dict[str, str]]:
    """The interpreter command and environment that run the copy at ``root``: its
    ``python`` and ``tests`` folders first on the path, then the interpreter's own
    site-packages, under ``python -S``. Without -S an editable install of msvctl (pip
    install -e ., a meta-path finder that a .pth file of site-packages installs) takes
    ``import msvctl`` to the working tree whatever PYTHONPATH says: every mutant would then
    be tested against the unmutated library (and a working tree edited during the run).
    -S leaves the .pth files out; the site-packages folders are on the path explicitly."""
    paths = sysconfig.get_paths()
    site = [paths["purelib"]] + ([paths["platlib"]] if paths["platlib"] != paths["purelib"] else [])
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(root / "python"), str(root / "tests"), *site])
    env.pop("PYTHONHOME", None)
    return [sys.executable, "-S"], env


def imported_package(root: Path) -> str:
    """The folder ``import msvctl`` resolves to under :func:`suite_env` (without importing
    it: its extension modules may not be built yet)."""
    py, env = suite_env(root)
    code = ("import importlib.util; s = importlib.util.find_spec('msvctl'); "
            "print(s.origin if s else '')")  # fmt: skip
    r = subprocess.run([*py, "-c", code], capture_output=True, text=True, env=env, cwd=root)
    return r.stdout.strip()


def _run_suite(root: Path, pytest_args: list[str], first: tuple[str, ...] = (),
               stop: bool = False) -> tuple[list[str], int, str]:
    xml = root / "props.xml"
    props = root / "tests" / "properties"
    py, env = suite_env(root)
    origin = imported_package(root)
    if not origin.startswith(str(root / "python" / "msvctl")):
        raise RuntimeError(f"the copy at {root} imports msvctl from {origin!r}, not its own "
                           "python/msvctl: the mutants would not be what is tested")
    env.setdefault("HYPOTHESIS_PROFILE", "mutation")
    env.pop("MSVCTL_RATIOS_FILE", None)
    # every property file once, the hinted ones first (pytest keeps the order of the files
    # it is given)
    files = [props / f for f in first]
    files += [f for f in sorted(props.glob("test_*.py")) if f not in files]
    cmd = [*py, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-p", "no:randomly",
           f"--junitxml={xml}", *(["-x"] if stop else []), *map(str, files), *pytest_args]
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
            keep: bool, every: bool = False) -> Outcome:
    """Copy, mutate, build and test; returns the failing properties (a mutant stops at its
    first failing property unless ``every``; the baseline always runs them all)."""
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
        failed, passed, log = _run_suite(root, pytest_args, m.first if m else (),
                                         stop=m is not None and not every)
        return Outcome(m.name if m else "baseline", True, failed, passed,
                       time.perf_counter() - t0, log)
    finally:
        if not keep:
            shutil.rmtree(tmp, ignore_errors=True)


def _commit(repo: Path) -> str:
    """The commit the run is on (with a note when the working tree differs from it)."""
    def git(*args: str) -> str:
        r = subprocess.run(["git", "-C", str(repo), *args], capture_output=True, text=True)
        return r.stdout.strip() if r.returncode == 0 else ""
    head = git("rev-parse", "--short=12", "HEAD") or "unknown (not a git checkout)"
    dirty = git("status", "--porcelain", "--", "c_src", "include",
                "tests/properties", "python", "cmake", "CMakeLists.txt")
    return head + (" with uncommitted changes to the sources or properties" if dirty else "")


STATUS_CAUGHT = "caught"


def status_of(o: Outcome) -> str:
    """caught / NOT CAUGHT / BUILD FAIL for a mutant; pass / FAIL for the baseline."""
    if not o.built:
        return "BUILD FAIL"
    if o.name == "baseline":
        return "pass" if not o.failed else "FAIL"
    return STATUS_CAUGHT if o.failed else "NOT CAUGHT"


def markdown(outcomes: list[Outcome], command: str = "", commit: str = "",
             seconds: float | None = None, jobs: int = 1,
             started: datetime.datetime | None = None, every: bool = False) -> str:
    """The result table (docs/mutation.md), with the run's command, commit, date and time."""
    by = {m.name: m for m in MUTATIONS}
    muts = [o for o in outcomes if o.name != "baseline"]
    caught = sum(status_of(o) == STATUS_CAUGHT for o in muts)
    base = [o for o in outcomes if o.name == "baseline"]
    head = [
        "# Mutation check",
        "",
        "Generated by `tools/mutate.py`: do not edit (run the command again). Each mutant is "
        "a plausible bug planted in a copy of the C sources; it is *caught* when at least one "
        "property of `tests/properties` fails on it. `tests/test_mutate.py` checks that this "
        "table lists exactly the tool's current mutations, every one caught, and that every "
        "mutation still applies to the sources.",
        "",
        f"- command: `{command}`" if command else "- command: (not recorded)",
        f"- commit: {commit}" if commit else "- commit: (not recorded)",
        f"- date: {started or datetime.datetime.now(datetime.UTC):%Y-%m-%d %H:%M} UTC (start)",
    ]
    if seconds is not None:
        head.append(f"- time taken: {seconds:.0f} s ({seconds / 60:.1f} min) with {jobs} "
                    f"mutant(s) at a time")
    head.append(f"- result: baseline {status_of(base[0]) if base else 'not run'}, "
                f"{caught} of {len(muts)} mutants caught")
    head.append("- mode: every property on every mutant (`--every-property`)" if every else
                "- mode: a mutant stops at its first failing property (`--every-property` runs "
                "them all); the baseline runs every property")
    col = "properties that caught it" if every else "property that caught it first"
    lines = [*head, "", f"| mutation | file | what | status | {col} |", "|---|---|---|---|---|"]
    for o in outcomes:
        m = by.get(o.name)
        what = m.what if m is not None else "none (must pass)"
        path = f"`{m.path}`" if m is not None else "-"
        failed = ", ".join(f"`{f}`" for f in o.failed) if o.failed else "none"
        if o.name == "baseline" and not o.failed:
            failed = f"none ({o.passed} properties pass)"
        lines.append(f"| {o.name} | {path} | {what} | {status_of(o)} | {failed} |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repo", type=Path, default=Path(__file__).resolve().parents[1])
    ap.add_argument("--jobs", type=int, default=2, help="mutants built/tested in parallel")
    ap.add_argument("--only", nargs="*", help="mutation names to run (default all)")
    ap.add_argument("--no-baseline", action="store_true")
    ap.add_argument("--markdown", type=Path, help="write the result table here")
    ap.add_argument("--keep", action="store_true", help="keep the temporary copies")
    ap.add_argument("--every-property", action="store_true",
                    help="run every property on every mutant (default: stop at the first "
                         "failure; slower, but the table lists every property that fails)")
    ap.add_argument("--check", action="store_true",
                    help="only check that every mutation applies to the sources")
    ap.add_argument("pytest_args", nargs="*", help="extra pytest arguments (after --)")
    a = ap.parse_args(argv)
    repo = a.repo.resolve()
    bad = problems(repo)
    if bad:
        print("\n".join(bad), file=sys.stderr)
        return 1
    if a.check:
        print(f"all {len(MUTATIONS)} mutations apply")
        return 0
    muts: list[Mutation | None] = [] if a.no_baseline else [None]
    known = {m.name: m for m in MUTATIONS}
    for name in a.only or list(known):
        if name not in known:
            ap.error(f"unknown mutation {name!r}; known: {', '.join(known)}")
        muts.append(known[name])
    commit = _commit(repo)
    started = datetime.datetime.now(datetime.UTC)
    t0 = time.perf_counter()
    with concurrent.futures.ThreadPoolExecutor(max_workers=max(1, a.jobs)) as pool:
        futs = [pool.submit(run_one, repo, m, 1, a.pytest_args, a.keep, a.every_property)
                for m in muts]
        outcomes = [f.result() for f in futs]
    seconds = time.perf_counter() - t0
    ok = True
    for o in outcomes:
        status = status_of(o)
        print(f"{o.name:32s} {status:10s} {o.seconds:6.1f} s  {', '.join(o.failed)}")
        if status not in ("pass", STATUS_CAUGHT):
            ok = False
            print(o.log)
    args = sys.argv[1:] if argv is None else argv
    command = " ".join(["python tools/mutate.py", *args])
    table = markdown(outcomes, command, commit, seconds, a.jobs, started, a.every_property)
    print()
    print(table)
    print(f"total {seconds:.0f} s")
    if a.markdown:
        a.markdown.write_text(table)
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
