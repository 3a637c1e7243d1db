"""The firmware half: the C library cross-built for Cortex-M4F (cmake/arm-none-eabi.cmake,
single precision), with no heap, no writable data, and a bare-metal program that links.

Needs Debian's gcc-arm-none-eabi and libnewlib-arm-none-eabi (installed by .ci/run); without
them the tests skip, except under CI=true where that is a failure.
"""

from __future__ import annotations

import re
import subprocess
from pathlib import Path

import pytest

from toolcheck import require, require_tool

ROOT = Path(__file__).resolve().parents[1]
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
