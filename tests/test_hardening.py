"""C hardening: the libFuzzer harness, coverage of c_src/ by the C tests, and the static
analysers (cppcheck, clang-tidy). See docs/hardening.md.

- The fuzzer (fuzz/fuzz_ctrl.c, clang, ASan + UBSan, no recovery) runs for
  MSVCTL_FUZZ_SECONDS (default 60) on a copy of fuzz/corpus; it must exit 0 and leave no
  crash file. The execution count is printed for the CI log.
- Coverage: the ctest suite in a gcc --coverage build, measured by gcovr on c_src/ only.
  Every line must be covered except the ones listed in UNREACHABLE_LINES (defensive
  re-checks that cannot fail, see docs/hardening.md); branches >= BRANCH_TARGET percent.
- cppcheck and clang-tidy must report nothing, in the double and the float build.

Every tool goes through the CI-aware requirement of tests/toolcheck.py: missing, the test
skips locally and fails under CI=true.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest

from toolcheck import require_tool

ROOT = Path(__file__).resolve().parents[1]
FUZZ_DIR = ROOT / "fuzz"
# c_src/*.c (the firmware library) and c_src/ground/*.c (ground only, cmake/ground.cmake)
C_SOURCES = sorted((ROOT / "c_src").rglob("*.c"))
# the parts of the allocator's one translation unit (c_src/alloc.c includes them)
C_PARTS = sorted((ROOT / "c_src").rglob("*.inc"))
C_TESTS = sorted((ROOT / "tests" / "c").glob("test_*.c"))
TIMEOUT_S = 900

# Seconds of fuzzing per run; CI uses the default, longer runs on demand (docs/hardening.md).
FUZZ_SECONDS = int(os.environ.get("MSVCTL_FUZZ_SECONDS", "60"))
# Inputs larger than this are not useful: a full 8-thruster record with 256 steps of 30
# raw values is about 23 kB; libFuzzer's default would follow the seeds (about 3 kB).
FUZZ_MAX_LEN = 8192
# Per-input time limit, s: one input runs at most 256 operations (FZ_MAX_OPS), each well
# under a millisecond; 25 s only trips on a hang.
FUZZ_UNIT_TIMEOUT_S = 25
FUZZ_CFLAGS = [
    "-std=c99", "-g", "-O1", "-fno-omit-frame-pointer",
    "-fsanitize=fuzzer,address,undefined", "-fno-sanitize-recover=all",
    "-Wall", "-Wextra", "-Wpedantic", "-Wconversion", "-Wshadow", "-Werror",
]  # fmt: skip

BRANCH_TARGET = 95.0
GCOVR_OPTS = ["--exclude-unreachable-branches", "--exclude-throw-branches"]

# Lines allowed to stay uncovered: (file, anchor, reason, span): the line holding the anchor
# text and the span lines after it (the defensive re-checks that could never fail were
# turned into (void) calls; what is left is below, each with its reason).
_GUARD = ("the exit guard of a capped one-level solve that ends worse than its clipped "
          "start: no known input reaches it since the rank test counts a pivot's own "
          "rounding (its fuzz case, test_alloc_guard's capped_case, now converges); a guard "
          "of what the solver's steps cannot lose in exact arithmetic")
UNREACHABLE_LINES: tuple[tuple[str, str, str, int], ...] = (
    ("c_src/alloc/box.inc", "static MSV_NOINLINE msv_real wrench_rounding(", _GUARD, 12),
    ("c_src/alloc/box.inc", "e > rounding_limit(e0, wrench_rounding(a, T))) {", _GUARD, 8),
    ("c_src/alloc/lean.inc", "static MSV_NOINLINE void lean_step_refine(",
     "a least-norm step that loses its wrench beyond the rounding allowance: float rounding "
     "only (none in double over 20,000 generated cases, nor with their wrench weights cubed; "
     "test_alloc_leastnorm's float sweep case 43346 takes it)", 16),
    ("c_src/alloc/lean.inc", "lean_step_refine(prob, T, dlt, U, work);",
     "the call of the float-only refinement above and its count", 1),
    ("c_src/alloc/lean.inc", "if (v < -e && v < best) {",
     "a doubted multiplier beyond its own rounding bound: float rounding only (the coverage "
     "build is double; test_alloc_leastnorm's float cases 201 and 289 take it)", 2),
    ("c_src/alloc/box.inc", "(void)entry_fail(out, MSV_E_NONFINITE);",
     "a full S's wrench finite in U's units and not in the vehicle's (B T = U^-1 (U B T) "
     "overflows while U B T does not): only a tiny S with thrusts and lever arms near the "
     "range of msv_real, where the rank test refuses the geometry first in every case tried; "
     "the same guard as the diagonal path's overflow of B T", 1),
    ("c_src/alloc/lean.inc", "if (v < -MSV_EPS * e && v * prob->c[i] < best) {",
     "lean_recheck's release: a first-level multiplier that lean_level's tol_g took for zero, "
     "real beyond its own rounding: float rounding only (the coverage build is double; "
     "test_alloc_leastnorm's float cases 84363 and 97091 take it)", 2),
    ("c_src/alloc/general.inc",
     "if (step_worsens(p, a->level_mask[0], 0u, T0, T, steps) != 0) {",
     "the priority exit guard's fallback: reached in float only since the priority solver's "
     "float fixes (the coverage build is double; test_alloc_guard's float lateral_case takes "
     "it)", 5),
)


def test_every_unreachable_anchor_is_in_its_file() -> None:
    """Each allowed-uncovered entry names text that is in its file once: an anchor the code
    no longer has would allow nothing and hide that its reason went stale."""
    for file, anchor, _why, _span in UNREACHABLE_LINES:
        n = (ROOT / file).read_text(encoding="utf-8").count(anchor)
        assert n == 1, f"{file}: anchor {anchor!r} found {n} times"


# Both analysers run once per precision (see docs/hardening.md for why not both at once).
PRECISIONS = [("double", "-UMSV_USE_FLOAT"), ("float", "-DMSV_USE_FLOAT")]
# cppcheck suppressions, each with its reason in docs/hardening.md.
CPPCHECK_SUPPRESS = (
    "variableScope",
    "uninitvar:c_src/linalg.c",
)


def _run(
    cmd: list[object],
    *,
    ok: bool = True,
    cwd: Path | None = None,
    env: dict[str, str] | None = None,
) -> subprocess.CompletedProcess[str]:
    """Run ``cmd`` (paths allowed), capture text output; with ``ok`` assert exit 0."""
    proc = subprocess.run(
        [str(c) for c in cmd], capture_output=True, text=True, cwd=cwd, env=env,
        timeout=TIMEOUT_S, check=False,
    )  # fmt: skip
    if ok:
        assert proc.returncode == 0, f"{cmd}\n{proc.stdout[-4000:]}\n{proc.stderr[-4000:]}"
    return proc


# ---------------------------------------------------------------------------------------
# fuzzer
# ---------------------------------------------------------------------------------------


def _build_fuzzer(out: Path, *defs: str) -> Path:
    clang = require_tool("clang")
    _run([clang, *FUZZ_CFLAGS, *defs, "-I", ROOT / "include", FUZZ_DIR / "fuzz_ctrl.c",
          *C_SOURCES, "-lm", "-o", out])  # fmt: skip
    return out


@pytest.fixture(scope="module")
def fuzzer(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The libFuzzer binary with every check, built from fuzz/fuzz_ctrl.c and c_src/*.c."""
    return _build_fuzzer(tmp_path_factory.mktemp("fuzz") / "fuzz_ctrl")


def _fuzz_env() -> dict[str, str]:
    env = dict(os.environ)
    env.setdefault("ASAN_OPTIONS", "abort_on_error=1:detect_leaks=1")
    env.setdefault("UBSAN_OPTIONS", "print_stacktrace=1:halt_on_error=1")
    return env


def test_fuzzer_seeds_run_clean(fuzzer: Path) -> None:
    """Every seed input runs through the harness with no property violation."""
    seeds = sorted((FUZZ_DIR / "corpus").iterdir())
    assert seeds, "fuzz/corpus is empty"
    proc = _run([fuzzer, *seeds], env=_fuzz_env(), ok=False)
    assert proc.returncode == 0, proc.stderr[-3000:]


def test_fuzzer_bounded_run(fuzzer: Path, tmp_path: Path) -> None:
    """MSVCTL_FUZZ_SECONDS of coverage-guided fuzzing from the seeds: no crash, no
    sanitizer report, no property violation; prints the number of executions."""
    corpus = tmp_path / "corpus"
    shutil.copytree(FUZZ_DIR / "corpus", corpus)
    artifacts = tmp_path / "artifacts"
    artifacts.mkdir()
    proc = _run(
        [fuzzer, corpus, f"-max_total_time={FUZZ_SECONDS}", f"-max_len={FUZZ_MAX_LEN}",
         f"-timeout={FUZZ_UNIT_TIMEOUT_S}", "-print_final_stats=1",
         f"-artifact_prefix={artifacts}/"],
        env=_fuzz_env(), ok=False,
    )  # fmt: skip
    log = proc.stderr
    execs = re.search(r"stat::number_of_executed_units:\s*(\d+)", log)
    n_exec = int(execs.group(1)) if execs else 0
    print(f"\nfuzzer: {n_exec} executions in {FUZZ_SECONDS} s, "
          f"corpus {len(list(corpus.iterdir()))} inputs")  # fmt: skip
    crashes = sorted(p.name for p in artifacts.iterdir())
    assert proc.returncode == 0 and not crashes, (
        f"fuzzer exit {proc.returncode}, artifacts {crashes}\n{log[-8000:]}"
    )
    assert execs is not None, log[-3000:]
    assert n_exec > len(list((FUZZ_DIR / "corpus").iterdir()))


# The regression inputs reproduce defects the fuzzer found and that were fixed (fuzz/README.md):
# I-MPC returning MSV_OK with a NaN achieved wrench, report_applied storing an infinite
# wrench, plant_accel returning MSV_OK with a non-finite nu_dot. They guard against a return.
@pytest.mark.parametrize("name", sorted(p.name for p in (FUZZ_DIR / "regressions").iterdir()))
def test_fuzzer_regression_inputs(fuzzer: Path, name: str) -> None:
    """Each regression input runs clean."""
    proc = _run([fuzzer, FUZZ_DIR / "regressions" / name], env=_fuzz_env(), ok=False)
    violated = re.search(r"property violated at line \d+: .*", proc.stderr)
    assert proc.returncode == 0, violated.group(0) if violated else proc.stderr[-3000:]


# ---------------------------------------------------------------------------------------
# coverage
# ---------------------------------------------------------------------------------------


def _unreachable_reason(rel: str, line: int, src: list[str]) -> str | None:
    # line is 1-based: src[line - 1] is the line itself, the anchor at most span above it
    for file, anchor, why, span in UNREACHABLE_LINES:
        if file == rel and any(anchor in src[i] for i in range(max(0, line - 1 - span), line)):
            return why
    return None


def test_coverage_of_c_src(tmp_path: Path) -> None:
    """ctest in a --coverage build covers every reachable line of c_src/ and >= 95 % of
    its branches; the report and every uncovered line and branch are printed."""
    cmake = require_tool("cmake")
    ctest = require_tool("ctest")
    gcc = require_tool("gcc")
    gcov = require_tool("gcov")
    gcovr = require_tool("gcovr")
    build = tmp_path / "build"
    gen = ["-G", "Ninja"] if shutil.which("ninja") else []
    _run([cmake, "-S", ROOT, "-B", build, *gen, f"-DCMAKE_C_COMPILER={gcc}",
          "-DCMAKE_BUILD_TYPE=Debug", "-DMSVCTL_COVERAGE=ON", "-DMSVCTL_BUILD_TESTS=ON",
          "-DMSVCTL_PYTHON=OFF", "-DMSVCTL_INSTALL=OFF"])  # fmt: skip
    _run([cmake, "--build", build, "--parallel", "2"])
    out = _run([ctest, "--test-dir", build, "--output-on-failure"]).stdout
    assert re.search(rf"100% tests passed(, 0 tests failed)? out of {len(C_TESTS)}\b", out), out

    summary, details, text = tmp_path / "summary.json", tmp_path / "cov.json", tmp_path / "cov.txt"
    _run([gcovr, "--root", ROOT, "--filter", "c_src/", "--gcov-executable", gcov, *GCOVR_OPTS,
          "--txt", text, "--txt-metric", "line", "--txt-metric", "branch",
          "--json-summary", summary, "--json", details, build], cwd=ROOT)  # fmt: skip
    print("\n" + text.read_text())
    s = json.loads(summary.read_text())
    files = json.loads(details.read_text())["files"]
    # every c_src/*.c and c_src/alloc/*.inc, and the private header whose static inline
    # layers hold code
    want = sorted(
        p.relative_to(ROOT).as_posix()
        for p in [*C_SOURCES, *C_PARTS, ROOT / "c_src" / "msv_internal.h"]
    )
    assert sorted(f["file"] for f in files) == want

    missing_lines: list[str] = []
    excused: list[str] = []
    missing_branches: list[str] = []
    for f in files:
        rel = f["file"]
        src = (ROOT / rel).read_text().splitlines()
        for ln in f["lines"]:
            no = ln["line_number"]
            where = f"{rel}:{no}: {src[no - 1].strip()}"
            if ln["count"] == 0:
                why = _unreachable_reason(rel, no, src)
                (excused if why else missing_lines).append(where + (f"  [{why}]" if why else ""))
            taken = [b for b in ln.get("branches", []) if b["count"] > 0]
            total = len(ln.get("branches", []))
            if total and len(taken) < total:
                missing_branches.append(f"{where}  ({total - len(taken)} of {total} not taken)")
    line_pct = 100.0 * s["line_covered"] / s["line_total"]
    branch_pct = 100.0 * s["branch_covered"] / s["branch_total"]
    reachable = s["line_total"] - len(excused)
    print(
        f"c_src/ coverage: lines {s['line_covered']}/{s['line_total']} = {line_pct:.2f} % "
        f"({s['line_covered']}/{reachable} reachable = "
        f"{100.0 * s['line_covered'] / reachable:.2f} %), "
        f"branches {s['branch_covered']}/{s['branch_total']} = {branch_pct:.2f} %"
    )
    print("unreachable lines (by design):\n  " + "\n  ".join(excused or ["none"]))
    print("branches not taken:\n  " + "\n  ".join(missing_branches or ["none"]))
    assert not missing_lines, "uncovered lines:\n" + "\n".join(missing_lines)
    assert branch_pct >= BRANCH_TARGET, "branches not taken:\n" + "\n".join(missing_branches)


# ---------------------------------------------------------------------------------------
# static analysis
# ---------------------------------------------------------------------------------------


@pytest.mark.parametrize("precision,define", PRECISIONS)
def test_cppcheck_clean(precision: str, define: str) -> None:
    """cppcheck (warning, style, performance, portability) finds nothing in c_src/ and
    include/."""
    cppcheck = require_tool("cppcheck")
    # paths relative to ROOT (cwd): the suppressions name files that way
    cmd = [cppcheck, "--enable=warning,style,performance,portability", "--std=c99",
           "--error-exitcode=1", "--inline-suppr", "--quiet", define, "-I", "include",
           *[f"--suppress={s}" for s in CPPCHECK_SUPPRESS],
           "--template={file}:{line}: {severity} [{id}] {message}",
           "c_src", "include"]  # fmt: skip
    proc = _run(cmd, ok=False, cwd=ROOT)
    assert proc.returncode == 0 and not proc.stderr.strip(), proc.stderr + proc.stdout


@pytest.mark.parametrize("precision,define", PRECISIONS)
def test_clang_tidy_clean(precision: str, define: str) -> None:
    """clang-tidy with the checks of .clang-tidy, warnings as errors, on every c_src/*.c."""
    tidy = require_tool("clang-tidy")
    config = ROOT / ".clang-tidy"
    assert config.is_file()

    def one(src: Path) -> tuple[Path, subprocess.CompletedProcess[str]]:
        cmd = [tidy, "--quiet", f"--config-file={config}", "--warnings-as-errors=*", src,
               "--", "-std=c99", "-I", ROOT / "include", "-I", ROOT / "c_src", define]  # fmt: skip
        return src, _run(cmd, ok=False, cwd=ROOT)

    with ThreadPoolExecutor(max_workers=min(4, os.cpu_count() or 1)) as pool:
        results = list(pool.map(one, C_SOURCES))
    bad = [
        f"{src.name}: exit {p.returncode}\n{p.stdout[-4000:]}{p.stderr[-2000:]}"
        for src, p in results
        if p.returncode != 0 or re.search(r"(warning|error):", p.stdout)
    ]
    assert not bad, "\n".join(bad)
