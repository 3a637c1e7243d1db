"""The build itself: the C library under CMake (plain, sanitised, float), its ctest suite,
the no-heap property of the object code, the installed CMake package as a consumer
sees it, and the cffi modules' coverage of the public C API.

These tests configure and build real CMake trees in temporary directories; each
configuration is built once per session and shared by the tests that need it.
"""

from __future__ import annotations

import importlib
import importlib.metadata
import importlib.util
import json
import os
import re
import shlex
import shutil
import subprocess
from collections.abc import Callable, Sequence
from pathlib import Path
from types import ModuleType

import pytest

from toolcheck import require, require_c_compiler, require_tool

ROOT = Path(__file__).resolve().parents[1]
HEADER_DIR = ROOT / "include" / "msvctl"
C_TESTS = sorted((ROOT / "tests" / "c").glob("test_*.c"))
CONSUMER = ROOT / "examples" / "consumer"
TIMEOUT_S = 900

# Heap and process-control functions that onboard code must never reference.
FORBIDDEN_SYMBOLS = {
    "malloc", "calloc", "realloc", "free", "aligned_alloc", "posix_memalign", "memalign",
    "valloc", "reallocarray", "exit", "_exit", "abort", "printf", "fprintf", "puts",
    "putchar", "perror",
}  # fmt: skip


def _load_gen_cffi() -> ModuleType:
    """Import cmake/gen_cffi.py (the cdef generator) as a module."""
    spec = importlib.util.spec_from_file_location("gen_cffi", ROOT / "cmake" / "gen_cffi.py")
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _run(cmd: Sequence[str | os.PathLike[str]], **kw: object) -> subprocess.CompletedProcess[str]:
    """Run a command; fail the test with its output when it exits non-zero."""
    proc = subprocess.run(
        [str(c) for c in cmd], check=False, capture_output=True, text=True, timeout=TIMEOUT_S, **kw
    )
    if proc.returncode != 0:
        pytest.fail(
            f"command failed ({proc.returncode}): {' '.join(map(str, cmd))}\n"
            f"--- stdout ---\n{proc.stdout[-6000:]}\n--- stderr ---\n{proc.stderr[-6000:]}"
        )
    return proc


def _configure_and_build(src: Path, build: Path, defs: Sequence[str]) -> Path:
    cmake = require_tool("cmake")
    require_c_compiler()
    gen = ["-G", "Ninja"] if shutil.which("ninja") else []
    _run([cmake, "-S", src, "-B", build, *gen, *defs])
    _run([cmake, "--build", build, "--parallel", "2"])
    return build


BuildFactory = Callable[..., Path]


@pytest.fixture(scope="session")
def c_build(tmp_path_factory: pytest.TempPathFactory) -> BuildFactory:
    """Factory: the library built with the given -D options (cached per option set)."""
    cache: dict[tuple[str, ...], Path] = {}

    def build(*defs: str) -> Path:
        key = tuple(sorted(defs))
        if key not in cache:
            tmp = tmp_path_factory.mktemp("build")
            cache[key] = _configure_and_build(ROOT, tmp, ["-DMSVCTL_BUILD_TESTS=ON", *defs])
        return cache[key]

    return build


def _ctest(build: Path) -> str:
    ctest = require_tool("ctest")
    env = dict(os.environ)
    env.setdefault("ASAN_OPTIONS", "abort_on_error=1:detect_stack_use_after_return=1")
    env.setdefault("UBSAN_OPTIONS", "print_stacktrace=1:halt_on_error=1")
    out = _run([ctest, "--test-dir", build, "--output-on-failure"], env=env).stdout
    # a suite that found no test would pass vacuously: count them
    m = re.search(r"(\d+)% tests passed(?:, (\d+) tests failed)? out of (\d+)", out)
    assert m is not None, out
    assert (m.group(1), m.group(2) or "0", int(m.group(3))) == ("100", "0", len(C_TESTS)), out
    return out


def _static_lib(build: Path) -> Path:
    libs = [p for p in build.rglob("*msvctl.a") if p.name in ("libmsvctl.a", "msvctl.a")]
    assert len(libs) == 1, libs
    return libs[0]


def _nm(path: Path) -> list[tuple[str, str]]:
    """(type letter, name) of every symbol in an object or archive."""
    nm = require_tool("nm")
    out = _run([nm, "-A", path]).stdout
    syms = []
    for line in out.splitlines():
        parts = line.split()
        if len(parts) >= 2 and len(parts[-2]) == 1:
            syms.append((parts[-2], parts[-1]))
    return syms


def test_there_are_c_tests() -> None:
    names = {p.stem for p in C_TESTS}
    for module in ("types", "model", "alloc", "ndob", "mpc", "ctrl", "plant"):
        assert f"test_{module}" in names


def test_ctest_double(c_build: BuildFactory) -> None:
    _ctest(c_build("-DCMAKE_BUILD_TYPE=Release"))


def test_ctest_sanitized(c_build: BuildFactory) -> None:
    build = c_build("-DMSVCTL_SANITIZE=ON", "-DCMAKE_BUILD_TYPE=Debug")
    # the instrumentation really is in the test binaries (not just a flag name)
    names = {n for _, n in _nm(build / "tests" / "c" / "test_ctrl")}
    assert any(n.startswith("__asan_") for n in names), "ASan not linked in"
    assert any(n.startswith("__ubsan_") for n in names), "UBSan not linked in"
    _ctest(build)


def test_ctest_float(c_build: BuildFactory) -> None:
    build = c_build("-DMSVCTL_USE_FLOAT=ON", "-DCMAKE_BUILD_TYPE=Release")
    _ctest(build)
    out = _run([build / "tests" / "c" / "test_types"]).stdout
    assert "msv_real = float" in out, out


@pytest.mark.parametrize("flavour", ["double", "float"])
def test_static_library_has_no_heap_no_io(c_build: BuildFactory, flavour: str) -> None:
    defs = ["-DCMAKE_BUILD_TYPE=Release"]
    if flavour == "float":
        defs.append("-DMSVCTL_USE_FLOAT=ON")
    syms = _nm(_static_lib(c_build(*defs)))
    names = {n for _, n in syms}
    defined_api = {n for t, n in syms if t == "T" and n.startswith("msv_")}
    assert "msv_ctrl_step" in defined_api  # the archive really holds the library
    assert not (names & FORBIDDEN_SYMBOLS), sorted(names & FORBIDDEN_SYMBOLS)
    # no static mutable state: nothing in .data or .bss (two controllers are independent)
    writable = sorted(n for t, n in syms if t in "BbDdGgSs")
    assert not writable, writable


def test_static_library_exports_every_header_function(c_build: BuildFactory) -> None:
    gen = _load_gen_cffi()
    declared = set()
    for h in sorted(HEADER_DIR.glob("*.h")):
        declared |= set(gen.public_functions(h.read_text(encoding="utf-8")))
    defined = {n for t, n in _nm(_static_lib(c_build("-DCMAKE_BUILD_TYPE=Release"))) if t == "T"}
    assert declared, "no msv_* prototypes found in the headers"
    assert declared <= defined, sorted(declared - defined)


def _readme_configures() -> dict[str, list[str]]:
    """The ``cmake -S . -B DIR ...`` configure commands of the README's C build block, by
    DIR, with the comment that says what each builds as the command's last item."""
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    m = re.search(r"<!-- readme-test: skip=C builds;[^>]*-->\n```sh\n(.*?)```", text, re.DOTALL)
    assert m is not None, "README.md: no C build block"
    cmds: dict[str, list[str]] = {}
    for line in m.group(1).replace("\\\n", " ").splitlines():
        code, _, comment = line.partition("#")
        for part in code.split("&&"):
            words = shlex.split(part)
            if words[:2] == ["cmake", "-S"]:
                build = words[words.index("-B") + 1]
                cmds[build] = [*words[1:], comment.strip()]
    return cmds


def _configure_only(defs: Sequence[str], build: Path) -> tuple[str, list[str]]:
    """Configure ROOT in ``build`` with ``defs``: (CMAKE_BUILD_TYPE of the cache, the
    compile command of every c_src file)."""
    cmake = require_tool("cmake")
    gen = ["-G", "Ninja"] if shutil.which("ninja") else []
    _run([cmake, "-S", ROOT, "-B", build, *gen, "-DCMAKE_EXPORT_COMPILE_COMMANDS=ON", *defs])
    cache = (build / "CMakeCache.txt").read_text(encoding="utf-8")
    bt = re.search(r"^CMAKE_BUILD_TYPE:\w+=(.*)$", cache, re.MULTILINE)
    assert bt is not None, "no CMAKE_BUILD_TYPE in the cache"
    entries = json.loads((build / "compile_commands.json").read_text(encoding="utf-8"))
    commands = [e["command"] for e in entries if "/c_src/" in e["file"].replace("\\", "/")]
    assert commands, "no c_src file in compile_commands.json"
    return bt.group(1), commands


def _last_opt(command: str) -> str:
    """The -O flag that takes effect (GCC and Clang: the last one), "" for none (-O0)."""
    opts = [w for w in shlex.split(command) if re.fullmatch(r"-O[0-3sgz]?|-Ofast", w)]
    return opts[-1] if opts else ""


@pytest.mark.parametrize("target", ["host", "arm"])
def test_readme_build_is_release_by_default(tmp_path: Path, target: str) -> None:
    """The README's configure lines give no build type, and build Release (-O3), as their
    comments say, on the host and for the Cortex-M4F (a -O0 step costs 4 times its budget)."""
    cmds = _readme_configures()
    assert set(cmds) == {"build", "build-arm"}, cmds
    args = cmds["build-arm" if target == "arm" else "build"]
    *words, comment = args
    assert "Release" in comment, comment
    assert not any(w.startswith("-DCMAKE_BUILD_TYPE") for w in words), words
    defs = [w for w in words if w.startswith("-D")]
    if target == "arm":
        require_tool("arm-none-eabi-gcc")
        defs = [d.replace("=cmake/", f"={ROOT / 'cmake'}/") for d in defs]
        assert any(d.startswith("-DCMAKE_TOOLCHAIN_FILE=/") for d in defs), defs
    else:
        require_c_compiler()
    env_build_type = os.environ.pop("CMAKE_BUILD_TYPE", None)  # the README's way: none
    try:
        build_type, commands = _configure_only(defs, tmp_path / "b")
    finally:
        if env_build_type is not None:
            os.environ["CMAKE_BUILD_TYPE"] = env_build_type
    assert build_type == "Release"
    assert {_last_opt(c) for c in commands} == {"-O3"}, commands[0]
    if target == "arm":
        assert all("arm-none-eabi-gcc" in c and "-mcpu=cortex-m4" in c for c in commands)


@pytest.mark.parametrize(("given", "opt"), [("Debug", ""), ("MinSizeRel", "-Os"), ("", "")])
def test_explicit_build_type_is_kept(tmp_path: Path, given: str, opt: str) -> None:
    """-DCMAKE_BUILD_TYPE=X stays X; the empty type too (tools/footprint.py passes its own
    -O in CMAKE_C_FLAGS with it)."""
    require_c_compiler()
    build_type, commands = _configure_only([f"-DCMAKE_BUILD_TYPE={given}"], tmp_path / "b")
    assert build_type == given
    assert {_last_opt(c) for c in commands} == {opt}, commands[0]


def _consumer_expected() -> tuple[float, float]:
    """(surge force, per-thruster thrust) of the consumer's first step, from its own numbers.

    At rest on a level vehicle with the reference 1 m ahead and W_hat = 0 on the first
    step, tau = M (k0 e) = (m + X_udot) k0 * 1 m in surge only, k0 = 10 / (3 Tp^2) with
    the default Tp = 2 s, split equally over the two surge thrusters (minimum norm).
    """
    text = (CONSUMER / "main.c").read_text(encoding="utf-8")
    mass = float(re.search(r"#define MASS ([0-9.eE+-]+)", text).group(1))  # type: ignore[union-attr]
    added = float(re.search(r"#define ADDED_SURGE ([0-9.eE+-]+)", text).group(1))  # type: ignore[union-attr]
    tp = 2.0
    k0 = 10.0 / (3.0 * tp * tp)
    force = (mass + added) * k0
    return force, force / 2.0


@pytest.mark.parametrize("flavour", ["double", "float"])
def test_installed_package_consumer(tmp_path: Path, flavour: str) -> None:
    cmake = require_tool("cmake")
    prefix = tmp_path / "prefix"
    defs = ["-DMSVCTL_BUILD_TESTS=OFF", "-DCMAKE_BUILD_TYPE=Release",
            f"-DCMAKE_INSTALL_PREFIX={prefix}"]  # fmt: skip
    if flavour == "float":
        defs.append("-DMSVCTL_USE_FLOAT=ON")
    build = _configure_and_build(ROOT, tmp_path / "lib", defs)
    _run([cmake, "--install", build])
    assert (prefix / "include" / "msvctl" / "msvctl.h").is_file()
    assert not list(prefix.rglob("msv_internal.h")), "private header installed"
    cfg = list(prefix.rglob("msvctlConfig.cmake"))
    assert len(cfg) == 1 and (cfg[0].parent / "msvctlConfigVersion.cmake").is_file()

    cbuild = _configure_and_build(
        CONSUMER, tmp_path / "consumer", [f"-DCMAKE_PREFIX_PATH={prefix}"]
    )
    exe = cbuild / "msvctl_consumer"
    out = _run([exe]).stdout
    assert f"({flavour})" in out, out
    assert "status: ok" in out, out
    tau = [float(x) for x in re.search(r"^tau:(.*)$", out, re.MULTILINE).group(1).split()]  # type: ignore[union-attr]
    thrust = [float(x) for x in re.search(r"^thrust:(.*)$", out, re.MULTILINE).group(1).split()]  # type: ignore[union-attr]
    force, each = _consumer_expected()
    # printed with 6 significant digits
    rel = 1e-5
    assert len(tau) == 6 and len(thrust) == 6
    assert tau[0] == pytest.approx(force, rel=rel)
    assert tau[1:] == pytest.approx([0.0] * 5, abs=rel * force)
    assert thrust[:2] == pytest.approx([each, each], rel=rel)
    assert thrust[2:] == pytest.approx([0.0] * 4, abs=rel * force)

    # another thruster count (issue 22, docs/c_api.md "The object's integrity and the ABI"):
    # asked for in CMake, the package is not found (configure fails, naming both counts) ...
    gen = ["-G", "Ninja"] if shutil.which("ninja") else []
    proc = subprocess.run(
        [cmake, "-S", str(CONSUMER), "-B", str(tmp_path / "six"), *gen,
         f"-DCMAKE_PREFIX_PATH={prefix}", "-DMSVCTL_MAX_THRUSTERS=6"],
        check=False, capture_output=True, text=True, timeout=TIMEOUT_S,
    )  # fmt: skip
    assert proc.returncode != 0, proc.stdout
    assert "built with MSV_MAX_THRUSTERS = 8" in proc.stderr, proc.stderr
    assert "MSVCTL_MAX_THRUSTERS = 6" in proc.stderr, proc.stderr
    # ... and defined in the consumer's own compile flags (after the package's definition:
    # it wins, with a redefinition warning), msv_ctrl_config_default refuses the layout
    # with MSV_E_ABI and writes nothing, before init could be given the wrong struct
    sbuild = _configure_and_build(
        CONSUMER, tmp_path / "six_flags",
        [f"-DCMAKE_PREFIX_PATH={prefix}", "-DCMAKE_C_FLAGS=-DMSV_MAX_THRUSTERS=6"],
    )  # fmt: skip
    proc = subprocess.run([str(sbuild / "msvctl_consumer")], check=False, capture_output=True,
                          text=True, timeout=TIMEOUT_S)  # fmt: skip
    assert proc.returncode == 1, proc.stdout + proc.stderr
    assert "config_default: compiled against another layout" in proc.stderr, proc.stderr


def test_cdef_is_generated_per_precision() -> None:
    gen = _load_gen_cffi()
    texts = [(p.name, p.read_text(encoding="utf-8")) for p in sorted(HEADER_DIR.glob("*.h"))]
    dbl = gen.make_cdef(texts, {})
    flt = gen.make_cdef(texts, {"MSV_USE_FLOAT": ""})
    assert "typedef double msv_real;" in dbl and "typedef float" not in dbl
    assert "typedef float msv_real;" in flt and "typedef double msv_real" not in flt
    for cdef in (dbl, flt):
        assert "extern" not in cdef and "/*" not in cdef and "#if" not in cdef
        assert "MSV_MAX_THRUSTERS]" not in cdef  # sizes substituted for cffi
        assert "#define MSV_MAX_THRUSTERS ..." in cdef  # and re-exported from C
    with pytest.raises(gen.HeaderError):
        gen.make_cdef([("bad.h", "#if MSV_X > 1\nint a;\n#endif\n")], {})


def _import_ext(name: str) -> ModuleType:
    try:
        return importlib.import_module(name)
    except ImportError as exc:
        require(False, f"{name} not importable ({exc}); run: python -m pip install .")
        raise


@pytest.mark.parametrize(("module", "size", "is_float"),
                         [("msvctl._msvctl_d", 8, 0), ("msvctl._msvctl_f", 4, 1)])  # fmt: skip
def test_extension_exposes_every_public_function(module: str, size: int, is_float: int) -> None:
    gen = _load_gen_cffi()
    ext = _import_ext(module)
    declared: set[str] = set()
    for h in sorted(HEADER_DIR.glob("*.h")):
        declared |= set(gen.public_functions(h.read_text(encoding="utf-8")))
    assert "msv_ctrl_step" in declared and len(declared) >= 20, sorted(declared)
    missing = sorted(n for n in declared if not hasattr(ext.lib, n))
    assert not missing, missing
    assert ext.ffi.sizeof("msv_real") == size
    assert ext.lib.msv_real_is_float() == is_float
    assert ext.lib.MSV_MAX_THRUSTERS >= 8 and ext.lib.MSV_NDOF == 6
    # the cdef's struct layout is the compiler's (API mode checks it); spot-check a call
    assert ext.ffi.string(ext.lib.msv_status_str(ext.lib.MSV_E_RANK)) != b""


def test_versions_agree() -> None:
    ext = _import_ext("msvctl._msvctl_d")
    header = (HEADER_DIR / "types.h").read_text(encoding="utf-8")
    parts = [
        re.search(rf"#define MSV_VERSION_{p} (\d+)", header).group(1)  # type: ignore[union-attr]
        for p in ("MAJOR", "MINOR", "PATCH")
    ]
    want = ".".join(parts)
    assert ext.ffi.string(ext.lib.msv_version()).decode() == want
    assert importlib.metadata.version("msvctl") == want


def test_package_data_installed() -> None:
    _import_ext("msvctl._msvctl_d")
    import msvctl

    pkg = Path(msvctl.__file__).parent
    for sub in ("vehicles", "scenarios", "sensor_suites"):
        src = sorted(p.name for p in (ROOT / "python" / "msvctl" / sub).glob("*.toml"))
        assert src, f"no {sub}/*.toml in the source tree"
        got = sorted(p.name for p in (pkg / sub).glob("*.toml"))
        assert got == src, (sub, got, src)
