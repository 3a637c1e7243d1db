"""The firmware half: the C library cross-built for Cortex-M4F (cmake/arm-none-eabi.cmake,
single precision), with no heap, no writable data, and a bare-metal program that links;
the floating-point policy (no contraction, -ffast-math refused); the footprint report of
tools/footprint.py (flash, RAM, sizeof, stack static and measured on the target), asserted
against firmware/budgets.toml, and the Cortex-M7 double build.

Needs Debian's gcc-arm-none-eabi and libnewlib-arm-none-eabi (installed by .ci/run); without
them the tests skip, except under CI=true where that is a failure.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

from toolcheck import require, require_c_compiler, require_tool

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tools"))
TIMEOUT_S = 600
HEAP = {"malloc", "calloc", "realloc", "free", "_sbrk", "_malloc_r", "_free_r"}


def _run(cmd: list[object], cwd: Path | None = None) -> str:
    proc = subprocess.run(
        [str(c) for c in cmd], capture_output=True, text=True, timeout=TIMEOUT_S, cwd=cwd,
        check=False,
    )  # fmt: skip
    assert proc.returncode == 0, f"{cmd}\n{proc.stdout[-4000:]}\n{proc.stderr[-4000:]}"
    return proc.stdout


@pytest.fixture(scope="module")
def arm_lib(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """libmsvctl.a for Cortex-M4F, float, warnings as errors."""
    gcc = require_tool("arm-none-eabi-gcc")
    cmake = require_tool("cmake")
    probe = subprocess.run([gcc, "-print-file-name=libc.a"], capture_output=True, text=True)
    require(Path(probe.stdout.strip()).is_file(), "newlib (libnewlib-arm-none-eabi) not found")
    build = tmp_path_factory.mktemp("arm")
    toolchain = ROOT / "cmake" / "arm-none-eabi.cmake"
    _run([cmake, "-S", ROOT, "-B", build, f"-DCMAKE_TOOLCHAIN_FILE={toolchain}",
          "-DCMAKE_BUILD_TYPE=MinSizeRel", "-DMSVCTL_USE_FLOAT=ON", "-DMSVCTL_BUILD_TESTS=OFF",
          "-DMSVCTL_INSTALL=OFF"])  # fmt: skip
    _run([cmake, "--build", build])
    lib = build / "libmsvctl.a"
    assert lib.is_file()
    return lib


def test_arm_library_has_no_heap_and_no_writable_data(arm_lib: Path) -> None:
    nm = require_tool("arm-none-eabi-nm")
    size = require_tool("arm-none-eabi-size")
    symbols = _run([nm, arm_lib])
    undefined = set(re.findall(r"^\s+U (\S+)$", symbols, re.M))
    assert not (undefined & HEAP), f"heap functions referenced: {sorted(undefined & HEAP)}"
    # no data or bss in any object: no globals, no static mutable state
    rows = [ln.split() for ln in _run([size, arm_lib]).splitlines()[1:] if ln.strip()]
    text = sum(int(r[0]) for r in rows)
    data_bss = sum(int(r[1]) + int(r[2]) for r in rows)
    print(f"\ncortex-m4f libmsvctl.a (float, -Os): text {text} B, data+bss {data_bss} B")
    assert data_bss == 0


def test_arm_bare_metal_program_links(arm_lib: Path, tmp_path: Path) -> None:
    gcc = require_tool("arm-none-eabi-gcc")
    size = require_tool("arm-none-eabi-size")
    elf = tmp_path / "link_check.elf"
    flags = ["-mcpu=cortex-m4", "-mthumb", "-mfpu=fpv4-sp-d16", "-mfloat-abi=hard"]
    _run([gcc, *flags, "-std=c99", "-Os", "-Wall", "-Wextra", "-Werror", "-DMSV_USE_FLOAT",
          "-I", ROOT / "include", ROOT / "firmware" / "link_check.c", arm_lib, "-lm",
          "--specs=nosys.specs", "-Wl,--gc-sections", "-o", elf])  # fmt: skip
    out = _run([size, elf])
    print("\n" + out)
    text, _, bss = (int(x) for x in out.splitlines()[1].split()[:3])
    assert text > 0 and bss > 0  # the controller object is the program's, in its .bss


# ---- the floating-point policy ---------------------------------------------------------------


def test_fast_math_is_refused_at_compile_time(tmp_path: Path) -> None:
    """-ffast-math (and -ffinite-math-only) would delete every NaN check: every library
    source refuses to compile with it (c_src/msv_internal.h), naming the reason."""
    cc = require_c_compiler()
    for flag in ("-ffast-math", "-ffinite-math-only"):
        for src in sorted((ROOT / "c_src").glob("*.c")):
            proc = subprocess.run(
                [cc, "-std=c99", flag, "-I", str(ROOT / "include"), "-c", str(src), "-o",
                 str(tmp_path / "x.o")], capture_output=True, text=True, check=False,
            )  # fmt: skip
            assert proc.returncode != 0, f"{src.name} compiled with {flag}"
            assert "must not be compiled with -ffast-math" in proc.stderr, proc.stderr


def test_no_contraction_in_the_arm_library(arm_lib: Path) -> None:
    """-ffp-contract=off comes with the library target: no fused multiply-add in the M4F
    build (the same rounding as the host, which has no FMA without -march), but for the
    explicit fma() of dot2 (tools/footprint.py, EXPLICIT_FMA), which every C99 libm rounds
    the same way."""
    require_tool("arm-none-eabi-objdump")
    import footprint as fp  # tools/footprint.py

    fused = fp.fused_by_function(arm_lib)
    contracted = {f: n for f, n in fused.items() if f not in fp.EXPLICIT_FMA}
    assert not contracted, f"fused multiply-adds the C does not ask for: {contracted}"


# ---- footprint report (tools/footprint.py) and the Cortex-M7 double build ------------------


@pytest.fixture(scope="module")
def footprint(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Any]:
    """tools/footprint.py's figures: M4F float -O2 / -Os and M7 double builds, sizeof,
    static and measured (PIL, QEMU) stack."""
    require_tool("arm-none-eabi-gcc")
    require_tool("cmake")
    require_tool("qemu-system-arm")
    import footprint as fp  # tools/footprint.py

    build = tmp_path_factory.mktemp("footprint")
    old = os.environ.get("MSVCTL_PIL_BUILD_DIR")
    os.environ["MSVCTL_PIL_BUILD_DIR"] = str(build / "pil")
    try:
        rep = fp.collect(build, pil_run=True)
    finally:
        if old is None:
            os.environ.pop("MSVCTL_PIL_BUILD_DIR", None)
        else:
            os.environ["MSVCTL_PIL_BUILD_DIR"] = old
    print("\n" + fp.markdown(rep))
    return rep


def test_footprint_no_heap_no_stdio_no_data(footprint: dict[str, Any]) -> None:
    """Every build: no heap or stdio symbol referenced, no .data/.bss in the library, no
    soft-float double helper (float on the M4F, hardware double on the M7), no fused
    multiply-add, and libm's functions are the only outside symbols besides memset/memcpy."""
    for tag, b in footprint["builds"].items():
        assert b["heap"] == [] and b["stdio"] == [], tag
        assert b["archive"]["ram"] == 0, tag
        assert b["linked_init_step"]["msvctl"]["ram"] == 0, tag
        assert b["soft_double"] == [], (tag, b["soft_double"])
        assert b["fused_ops"] == 0, tag
        sfx = "f" if b["float"] else ""
        libm = ("sin", "cos", "exp", "atan2", "sqrt")
        allowed = {"memcpy", "memset", *(f"{f}{sfx}" for f in libm)}
        assert set(b["undefined"]) <= allowed, (tag, b["undefined"])
        assert 0 < b["linked_init_step"]["msvctl"]["flash"] <= b["archive"]["flash"], tag


def test_cortex_m7_double_builds_and_links(footprint: dict[str, Any]) -> None:
    """-mcpu=cortex-m7 -mfpu=fpv5-d16, double: the library builds (-Werror) and
    firmware/link_check.c links against it, with double arithmetic in hardware."""
    b = footprint["builds"]["m7_double_O2"]
    assert "fpv5-d16" in b["cpu"] and not b["float"]
    assert b["linked_init_step"]["msvctl"]["flash"] > 0
    assert footprint["sizeof_double_m7"]["msv_ctrl"] > footprint["sizeof_float_m4f"]["msv_ctrl"]


def test_footprint_stack_static_bounds_the_measured(footprint: dict[str, Any]) -> None:
    """Worst stack from -fstack-usage along the call graph (every frame static: no VLA, no
    alloca), with the frames of the libm/libc functions it calls read from the linked image
    (objdump -d: every one counted, none left at 0), bounds what painting measured on the
    target, at -O2, -Os and -O3; the far-off steps run the one-level allocation (no
    priorities), so the worst path without the priority solver bounds them too, and it is
    a path of the whole graph (no larger than its worst)."""
    outside = {"sinf", "cosf", "expf", "atan2f", "sqrtf", "memcpy", "memset"}
    for tag, m in (("m4f_float_O2", footprint["measured"]),
                   ("m4f_float_Os", footprint["measured_Os"]),
                   ("m4f_float_O3", footprint["measured_O3"])):  # fmt: skip
        st = footprint["builds"][tag]["stack_static"]
        assert st["non_static_frames"] == [], tag
        assert set(st["external_callees"]) <= outside, (tag, st["external_callees"])
        assert set(st["external_callees"]) <= set(st["libm_paths"]), tag  # each counted
        # sinf/cosf of a large argument: newlib's reduction, the deepest of libm
        for fn in ("sinf", "cosf"):
            path = st["libm_paths"][fn]["path"]
            assert any(f.startswith("__kernel_rem_pio2f (") for f in path), (tag, path)
        assert st["libm_deepest"]["bytes"] >= st["libm_frames"]["__kernel_rem_pio2f"] > 0
        one = st["msv_ctrl_step_one_level"]
        assert one["bytes"] <= st["msv_ctrl_step"]["bytes"], tag
        assert not any(f.startswith("general_") for f in one["path"]), (tag, one["path"])
        for kind in ("dob-mpc", "i-mpc", "dob-smc"):
            assert 0 < m[kind]["init_stack"] <= st["msv_ctrl_init"]["bytes"], (tag, kind)
            assert 0 < m[kind]["step_stack_max"] <= one["bytes"], (tag, kind)
            assert m[kind]["saturated_steps"] > 0, (tag, kind)  # the far-off steps saturate
    m = footprint["measured"]
    assert 0 < m["paper_dob_mpc"]["step_stack_max"] <= m["dob-mpc"]["step_stack_max"]


def _listing(funcs: dict[str, list[str]]) -> str:
    """An objdump -d listing (Thumb) of ``funcs``: name -> 'mnemonic\toperands' lines,
    laid out from 0x1000, 4 bytes each; '<name+0xN>' in an operand is resolved."""
    addr, starts, body = 0x1000, {}, []
    for name, insns in funcs.items():
        starts[name] = addr
        addr += 4 * len(insns) + 0x10

    def sym(mt: re.Match[str]) -> str:
        name, off = mt.group(1), mt.group(2) or ""
        return f"{starts[name] + int(off or '0', 16):x} <{name}{'+' * bool(off)}{off}>"

    for name, insns in funcs.items():
        body.append(f"\n{starts[name]:08x} <{name}>:")
        for k, ins in enumerate(insns):
            ins = re.sub(r"<(\w+)(?:\+(0x[0-9a-f]+))?>", sym, ins)
            body.append(f"    {starts[name] + 4 * k:x}:\tf000 f000 \t{ins}")
    return "\n".join(body) + "\n"


def test_disassembly_stack_frames_calls_and_failures() -> None:
    """tools/footprint.py's reading of libm/libc frames from a disassembly: push, vpush,
    stmdb sp!, sub sp (every form) add up along each path (the deepest point, not only the
    prologue; an epilogue in the middle and a conditional pop in an IT block followed); a
    tail call counts from within the frame; the worst path sums the frames; recursion, an
    indirect call and an sp change it cannot follow fail naming the function."""
    import footprint as fp  # tools/footprint.py

    funcs = {
        "outer": ["push\t{r4, lr}", "sub\tsp, #16", "bl\t<mid>", "add\tsp, #16",
                  "cmp\tr0, #0", "it\teq", "popeq\t{r4, pc}", "cmp\tr0, #1",
                  "beq.n\t<outer+0x2c>", "pop\t{r4, pc}", ".word\t0x12345678",
                  "ldmia.w\tsp!, {r4, lr}", "b.w\t<leaf>", ".word\t0x12345678"],
        "mid": ["stmdb\tsp!, {r4, r5, r6, r7, r8, r9, sl, fp, lr}", "vpush\t{d8-d9}",
                "sub.w\tsp, sp, #364", "bl\t<leaf>", "addw\tsp, sp, #364",
                "vpop\t{d8-d9}", "ldmia.w\tsp!, {r4, r5, r6, r7, r8, r9, sl, fp, pc}"],
        "leaf": ["cbz\tr0, <leaf+0x1c>", "str.w\tlr, [sp, #-4]!", "vpush\t{s16-s17}",
                 "subw\tsp, sp, #4", "add\tsp, #4", "vpop\t{s16-s17}",
                 "ldr.w\tpc, [sp], #4", "bx\tlr"],
    }  # fmt: skip
    out = fp.disassembly_stack(_listing(funcs), ["outer", "leaf"])
    assert out["frames"] == {"leaf": 16, "mid": 416, "outer": 24}, out["frames"]
    path = ["outer (24 B)", "mid (416 B)", "leaf (16 B)"]
    assert out["paths"]["outer"] == {"bytes": 24 + 416 + 16, "path": path}, out["paths"]
    assert out["paths"]["leaf"]["bytes"] == 16
    bad = {
        "recursion": {"a": ["push\t{lr}", "bl\t<b>", "pop\t{pc}"],
                      "b": ["b.w\t<a>"]},
        "a: indirect call": {"a": ["push\t{lr}", "blx\tr3", "pop\t{pc}"]},
        "a: 'mov sp, r7' moves sp": {"a": ["push\t{r7, lr}", "mov\tr7, sp",
                                           "mov\tsp, r7", "pop\t{r7, pc}"]},
        "a: 'sub sp, sp, r3' moves sp": {"a": ["sub\tsp, sp, r3", "bx\tlr"]},
        "a: jump table": {"a": ["tbb\t[pc, r3]", "bx\tlr"]},
    }  # fmt: skip
    for msg, f in bad.items():
        with pytest.raises(RuntimeError, match=re.escape(msg)):
            fp.disassembly_stack(_listing(f), ["a"])


def test_footprint_within_budgets(footprint: dict[str, Any]) -> None:
    """Flash (init + step at -O2 and -Os), stack (static and painted, init and step),
    sizeof(msv_ctrl) in float: each figure of the report against firmware/budgets.toml; a
    figure above its limit fails naming the budget, its limit and the figure."""
    import footprint as fp  # tools/footprint.py

    assert set(fp.budget_figures(footprint)) == fp.FOOTPRINT_BUDGETS  # every one measured
    rows, exceeded = fp.check_budgets(footprint)
    print("\n" + "\n".join(rows))
    assert not exceeded, "\n".join(exceeded)


def test_firmware_doc_main_loop_compiles(tmp_path: Path) -> None:
    """docs/firmware.md's main loop compiles as written: host (double and float) and
    Cortex-M4F (float), C99, warnings as errors."""
    text = (ROOT / "docs" / "firmware.md").read_text()
    blocks = re.findall(r"```c\n(.*?)```", text, re.S)
    assert len(blocks) == 1, "expected one C example in docs/firmware.md"
    src = tmp_path / "main_loop.c"
    src.write_text(blocks[0])
    warn = ["-std=c99", "-Wall", "-Wextra", "-Wpedantic", "-Wconversion", "-Werror"]
    cc = require_c_compiler()
    for define in ([], ["-DMSV_USE_FLOAT"]):
        _run([cc, *warn, *define, "-I", ROOT / "include", "-c", src, "-o", tmp_path / "h.o"])
    gcc = require_tool("arm-none-eabi-gcc")
    m4f = ["-mcpu=cortex-m4", "-mthumb", "-mfpu=fpv4-sp-d16", "-mfloat-abi=hard"]
    _run([gcc, *m4f, *warn, "-DMSV_USE_FLOAT", "-I", ROOT / "include", "-c", src, "-o",
          tmp_path / "t.o"])  # fmt: skip
