#!/usr/bin/env python3
"""Footprint of the msvctl library on Cortex-M (docs/firmware.md, "Footprint").

Cross-builds the library with cmake/arm-none-eabi.cmake and reports:

- flash (.text + .rodata) and RAM (.data + .bss) of the library for Cortex-M4F, float,
  at -O2 and -Os: the whole archive, and what a firmware that calls init and step pays
  after --gc-sections (firmware/link_check.c linked with a map file; libm and libc
  listed apart);
- sizeof(msv_ctrl) and of its members for float (M4F) and double (Cortex-M7,
  -mfpu=fpv5-d16), from a probe object (nm -S);
- the worst stack of msv_ctrl_step, msv_ctrl_init (and the allocator) from
  -fstack-usage with the call graph of -fcallgraph-info=su: the largest sum of frames
  along a call path from the function (no recursion and no indirect calls in the
  library; frames of libm/libc functions are not in the graph and count 0: the
  measurement below includes them);
- the same measured on the target by stack painting (PIL firmware in QEMU, python/
  msvctl/target/pil.py): init, and steps with thrusters free and saturated;
- the undefined symbols of the archive: no heap (malloc & co.), no stdio, and, in the
  float build, no soft-float double helper (__aeabi_d*: a double operation by mistake);
- every figure above against its budget in firmware/budgets.toml (flash, stack static and
  painted, sizeof(msv_ctrl) in float): a table of budget, limit and figure, and exit
  status 1 when one is exceeded (``--budgets FILE`` reads another file).

Usage: python tools/footprint.py [--json OUT.json] [--markdown OUT.md] [--no-pil]
       [--build-dir DIR] [--budgets FILE]. tests/test_firmware_build.py runs it in CI and
       asserts the budgets (check_budgets).
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
M4F = "-mcpu=cortex-m4 -mthumb -mfpu=fpv4-sp-d16 -mfloat-abi=hard"
M7D = "-mcpu=cortex-m7 -mthumb -mfpu=fpv5-d16 -mfloat-abi=hard"
HEAP = {"malloc", "calloc", "realloc", "free", "_sbrk", "_sbrk_r", "_malloc_r", "_free_r",
        "_calloc_r", "_realloc_r", "memalign", "aligned_alloc"}  # fmt: skip
STDIO_RE = re.compile(r"^_?_?(v?s?n?f?printf|puts|putchar|fputs|fputc|fopen|fclose|fwrite|fread|"
                      r"fflush|scanf|sscanf|fscanf|perror|_write|_read|_open|_close|_lseek|"
                      r"_fstat|_isatty|__sfp|__swbuf_r|__swsetup_r|_impure_ptr)(_r)?$")  # fmt: skip
SOFT_DOUBLE_RE = re.compile(r"^__aeabi_(d\w+|f2d|l2d|ul2d|i2d|ui2d)$")
ENTRY_POINTS = ("msv_ctrl_step", "msv_ctrl_init", "msv_alloc_run", "msv_ctrl_set_faults")
#: the general (priority) solver's entry (c_src/alloc/general.inc): left out of the one-level path
PRIORITY_SOLVER = "general_solve"


def _run(cmd: list[Any], cwd: Path | None = None) -> str:
    proc = subprocess.run([str(c) for c in cmd], capture_output=True, text=True, cwd=cwd,
                          check=False)  # fmt: skip
    if proc.returncode != 0:
        raise RuntimeError(f"{' '.join(map(str, cmd))} failed:\n{proc.stdout[-3000:]}"
                           f"{proc.stderr[-3000:]}")  # fmt: skip
    return proc.stdout


def _tool(name: str) -> str:
    path = shutil.which(name)
    if path is None:
        raise RuntimeError(f"{name} not found (Debian: gcc-arm-none-eabi, cmake)")
    return path


# ---- builds -------------------------------------------------------------------------------


def build_library(build: Path, cpu: str, use_float: bool, opt: str) -> Path:
    """libmsvctl.a cross-built with the project's CMake (warnings as errors), plus the
    stack-usage and call-graph files of every object."""
    cmake = _tool("cmake")
    gen = ["-G", "Ninja"] if shutil.which("ninja") else []
    if not (build / "CMakeCache.txt").is_file():
        _run([cmake, "-S", ROOT, "-B", build, *gen,
              f"-DCMAKE_TOOLCHAIN_FILE={ROOT / 'cmake' / 'arm-none-eabi.cmake'}",
              f"-DMSVCTL_ARM_FLAGS={cpu}", f"-DMSVCTL_USE_FLOAT={'ON' if use_float else 'OFF'}",
              "-DMSVCTL_BUILD_TESTS=OFF", "-DMSVCTL_INSTALL=OFF", "-DCMAKE_BUILD_TYPE=",
              # CMAKE_C_FLAGS replaces the toolchain file's CMAKE_C_FLAGS_INIT: repeat them
              f"-DCMAKE_C_FLAGS={cpu} -ffunction-sections -fdata-sections {opt} "
              "-fstack-usage -fcallgraph-info=su"])  # fmt: skip
    _run([cmake, "--build", build])
    lib = build / "libmsvctl.a"
    if not lib.is_file():
        raise RuntimeError(f"no {lib}")
    return lib


def archive_sizes(lib: Path) -> dict[str, dict[str, int]]:
    """flash (.text*, .rodata*) and RAM (.data*, .bss*) of every object in the archive."""
    text = _run([_tool("arm-none-eabi-size"), "-A", lib])
    objs: dict[str, dict[str, int]] = {}
    cur = None
    for line in text.splitlines():
        m = re.match(r"^(\S+)\s+\(ex .*\):$", line)
        if m:
            cur = Path(m.group(1)).name.split(".")[0]
            objs[cur] = {"flash": 0, "ram": 0}
            continue
        m = re.match(r"^(\.\S+)\s+(\d+)\s+\d+$", line)
        if m and cur is not None:
            name, size = m.group(1), int(m.group(2))
            if name.startswith((".text", ".rodata")):
                objs[cur]["flash"] += size
            elif name.startswith((".data", ".bss")):
                objs[cur]["ram"] += size
    return objs


_ORIGINS = (("msvctl", "libmsvctl.a"), ("libm", "libm.a"), ("libc", "libc"), ("libgcc", "libgcc"))


def linked_sizes(lib: Path, cpu: str, use_float: bool, opt: str, work: Path) -> dict[str, Any]:
    """firmware/link_check.c (init + one step) linked with --gc-sections: the bytes each
    archive contributes (from the map file)."""
    gcc = _tool("arm-none-eabi-gcc")
    elf, mapf = work / "link_check.elf", work / "link_check.map"
    _run([gcc, *cpu.split(), "-std=c99", opt, "-ffunction-sections", "-fdata-sections",
          *(["-DMSV_USE_FLOAT"] if use_float else []), "-I", ROOT / "include",
          ROOT / "firmware" / "link_check.c", lib, "-lm", "--specs=nosys.specs",
          "-Wl,--gc-sections", f"-Wl,-Map={mapf}", "-o", elf])  # fmt: skip
    groups: dict[str, dict[str, int]] = {}
    started, pending = False, None
    for line in mapf.read_text().splitlines():
        if line.startswith("Linker script and memory map"):
            started = True
            continue
        if not started:
            continue
        m = re.match(r"^ (\.[\w.$]+|COMMON)\s*$", line)
        if m:
            pending = m.group(1)
            continue
        m = re.match(r"^ (\.[\w.$]+|COMMON)?\s+0x[0-9a-f]+\s+0x([0-9a-f]+)\s+(\S.*)$", line)
        if not m:
            pending = None
            continue
        name = m.group(1) or pending
        pending = None
        if name is None:
            continue
        size, origin = int(m.group(2), 16), m.group(3)
        g = next((k for k, v in _ORIGINS if v in origin), "other")
        d = groups.setdefault(g, {"flash": 0, "ram": 0})
        if name.startswith((".text", ".rodata")):
            d["flash"] += size
        elif name.startswith(".data"):
            d["flash"] += size
            d["ram"] += size
        elif name.startswith((".bss", "COMMON")):
            d["ram"] += size
    return groups


# the fused multiply-adds the C asks for: the TwoProducts of dot2 and lean_resid_w
# (c_src/alloc/lean.inc: the exact error of a product through fma(), rounded once on every
# target); a function's clones (dot2.constprop.0, ...) count as the function
EXPLICIT_FMA = frozenset(("dot2", "lean_resid_w"))


def fused_by_function(lib: Path) -> dict[str, int]:
    """Fused multiply-add instructions in the archive, per function (its clones merged)."""
    out = _run([_tool("arm-none-eabi-objdump"), "-d", lib])
    fused: dict[str, int] = {}
    fn = "?"
    for line in out.splitlines():
        head = re.match(r"^[0-9a-f]+ <([^>.]+)[^>]*>:", line)
        if head:
            fn = head.group(1)
        elif re.search(r"\tv?f(n)?m[as]\.f(32|64)\b", line):
            fused[fn] = fused.get(fn, 0) + 1
    return fused


def fused_ops(lib: Path) -> int:
    """Fused multiply-add instructions in the archive that the C does not ask for (0 under
    -ffp-contract=off): those outside EXPLICIT_FMA."""
    return sum(n for fn, n in fused_by_function(lib).items() if fn not in EXPLICIT_FMA)


def undefined_symbols(lib: Path) -> list[str]:
    """Symbols the archive needs from elsewhere (its objects' references to each other
    left out)."""
    out = _run([_tool("arm-none-eabi-nm"), lib])
    undefined = set(re.findall(r"^\s+U (\S+)$", out, re.M))
    defined = set(re.findall(r"^[0-9a-f]+ [TDBR] (\S+)$", out, re.M))
    return sorted(undefined - defined)


# ---- sizeof ----------------------------------------------------------------------------------

STRUCTS = {
    "msv_ctrl": None, "msv_alloc": None, "msv_ndob": None, "msv_vehicle": None,
    "msv_ctrl_config": None, "msv_ctrl_input": None, "msv_ctrl_output": None,
}  # fmt: skip


def _msvctl() -> Any:
    """The msvctl package (installed, or this checkout's python/), building from ROOT."""
    os.environ.setdefault("MSVCTL_SOURCE_DIR", str(ROOT))
    try:
        import msvctl
    except ImportError:
        sys.path.insert(0, str(ROOT / "python"))
        import msvctl
    return msvctl


def _members(struct: str, use_float: bool) -> list[str]:
    _msvctl()
    from msvctl.target import pil

    ffi = pil._target_ffi(4 if use_float else 8, 8)
    return [name for name, _ in ffi.typeof(struct).fields]


def sizeof_probe(cpu: str, use_float: bool, work: Path) -> dict[str, Any]:
    """sizeof of the public structs and of every member of msv_ctrl and msv_alloc."""
    lines = ['#include "msvctl/msvctl.h"']
    for s in STRUCTS:
        lines.append(f"char probe__{s}[sizeof({s})];")
    for s in ("msv_ctrl", "msv_alloc"):
        for mem in _members(s, use_float):
            lines.append(f"char probe__{s}__{mem}[sizeof((({s} *)0)->{mem})];")
    src, obj = work / "probe.c", work / "probe.o"
    src.write_text("\n".join(lines) + "\n")
    _run([_tool("arm-none-eabi-gcc"), *cpu.split(), "-std=c99", "-fno-common",
          *(["-DMSV_USE_FLOAT"] if use_float else []), "-I", ROOT / "include", "-c", src,
          "-o", obj])  # fmt: skip
    sizes: dict[str, int] = {}
    for line in _run([_tool("arm-none-eabi-nm"), "-S", obj]).splitlines():
        m = re.match(r"^[0-9a-f]+ ([0-9a-f]+) [BbDdCc] probe__(\S+)$", line)
        if m:
            sizes[m.group(2)] = int(m.group(1), 16)
    out: dict[str, Any] = {s: sizes[s] for s in STRUCTS}
    for s in ("msv_ctrl", "msv_alloc"):
        out[f"{s}_members"] = {k.split("__", 1)[1]: v for k, v in sizes.items()
                               if k.startswith(f"{s}__")}  # fmt: skip
    return out


# ---- static stack ----------------------------------------------------------------------------


Key = tuple[str, str]


def _parse_callgraph(build: Path) -> tuple[dict[Key, int], dict[Key, set[str]], dict[str, str]]:
    """Frames and edges of every function defined in the library, keyed (file, name)."""
    frames: dict[tuple[str, str], int] = {}
    edges: dict[tuple[str, str], set[str]] = {}
    qualifiers: dict[str, str] = {}
    for ci in sorted(build.rglob("*.ci")):
        text = ci.read_text()
        unit = ci.name.split(".")[0]
        for title, label in re.findall(r'node: \{ title: "([^"]+)" label: "([^"]*)"', text):
            m = re.search(r"\\n(\d+) bytes \(([^)]*)\)", label)
            if m:
                frames[(unit, title)] = int(m.group(1))
                qualifiers[f"{unit}:{title}"] = m.group(2)
        for src, dst in re.findall(r'edge: \{ sourcename: "([^"]+)" targetname: "([^"]+)"', text):
            edges.setdefault((unit, src), set()).add(dst)
    return frames, edges, qualifiers


def static_stack(build: Path) -> dict[str, Any]:
    """Worst stack (bytes) and the deepest call path of each entry point."""
    frames, edges, qualifiers = _parse_callgraph(build)
    by_name: dict[str, list[tuple[str, str]]] = {}
    for key in frames:
        by_name.setdefault(key[1], []).append(key)
    external: set[str] = set()

    def resolve(unit: str, name: str) -> tuple[str, str] | None:
        if (unit, name) in frames:
            return (unit, name)  # a static function of the same file shadows
        cands = by_name.get(name, [])
        return cands[0] if len(cands) == 1 else None

    def worst_of(skip: str | None) -> Any:
        """The worst path function, leaving out the callees whose name starts with skip."""
        memo: dict[tuple[str, str], tuple[int, list[str]]] = {}

        def worst(key: Key, stack: tuple[Key, ...]) -> tuple[int, list[str]]:
            if key in memo:
                return memo[key]
            if key in stack:
                raise RuntimeError(f"recursion through {key[1]}: no static bound")
            best, path = 0, []
            for callee in sorted(edges.get(key, ())):
                if skip is not None and callee.rsplit(":", 1)[-1].startswith(skip):
                    continue
                ck = resolve(key[0], callee)
                if ck is None:
                    external.add(callee)
                    continue
                d, p = worst(ck, (*stack, key))
                if d > best:
                    best, path = d, p
            label = f"{key[1].rsplit(':', 1)[-1]} ({frames[key]} B)"
            memo[key] = (frames[key] + best, [label, *path])
            return memo[key]

        return worst

    worst = worst_of(None)
    out: dict[str, Any] = {}
    for fn in ENTRY_POINTS:
        key = resolve("", fn)
        if key is None:
            continue
        total, path = worst(key, ())
        out[fn] = {"bytes": total, "path": path}
    # the step without axis priorities (one level: the letter's allocation, every scenario
    # but two_thruster_failure): the priority solver's subtree left out
    key = resolve("", "msv_ctrl_step")
    if key is not None:
        total, path = worst_of(PRIORITY_SOLVER)(key, ())
        out["msv_ctrl_step_one_level"] = {"bytes": total, "path": path}
    out["external_callees"] = sorted(external)
    out["non_static_frames"] = sorted(k for k, v in qualifiers.items() if v != "static")
    return out


# ---- measured on the target ----------------------------------------------------------------


def measured_on_target() -> dict[str, Any]:
    """Stack and instructions of init and step by painting, on the PIL firmware (QEMU):
    the paper scenario (thrusters free) and steps far from the reference on the
    realistic_dive configuration (limits on: saturated allocations)."""
    import numpy as np

    msvctl = _msvctl()
    from msvctl.control.factory import controller_for
    from msvctl.target import pil

    out: dict[str, Any] = {}
    tools = pil.find_tools()
    elf = pil.build_firmware(8, "float", tools=tools)
    for kind in msvctl.KINDS:
        sc = msvctl.load_scenario("realistic_dive")
        with pil.PilTarget(elf, 8, qemu=tools.qemu) as target:
            c = pil.PilController(controller_for(sc, kind, precision="float"), target)
            # far from the reference on every axis: a wrench beyond the thrusters
            st = pil.drive_far_from_reference(c, sc, 200, np.random.default_rng(1))
            sat = st[:, 6] != 0
            out[kind] = {
                "init_stack": c.init.stack, "init_instructions": c.init.instructions,
                "saturated_steps": int(sat.sum()), "steps": len(st),
                "step_stack_max": int(st[:, 2].max()),
                "step_instructions_max": int(st[:, 1].max()),
                "alloc_stack_max": int(st[:, 4].max()),
                "sizeof_ctrl": int(c.sizeof_ctrl),
            }  # fmt: skip
    res = pil.simulate_pil("paper", "dob-mpc")
    s = pil.target_summary(res)
    out["paper_dob_mpc"] = {"step_stack_max": s["stack_step"], "median": s["median"],
                            "max": s["max"], "init_stack": s["stack_init"]}  # fmt: skip
    return out


# ---- the budgets (firmware/budgets.toml) ---------------------------------------------------

BUDGETS = ROOT / "firmware" / "budgets.toml"
#: the budgets this report measures (the instruction budgets: tests/test_pil.py)
FOOTPRINT_BUDGETS = frozenset({
    "flash.init_step_O2", "flash.init_step_Os", "stack.step_static",
    "stack.step_static_priorities", "stack.init_static", "ram.sizeof_ctrl_float",
    "stack.step_painted", "stack.init_painted",
})  # fmt: skip


def budget_figures(rep: dict[str, Any]) -> dict[str, tuple[float, str]]:
    """The report's figure for each budget it measures: name -> (figure, where measured)."""
    o2, os_ = rep["builds"]["m4f_float_O2"], rep["builds"]["m4f_float_Os"]
    st = o2["stack_static"]
    out: dict[str, tuple[float, str]] = {
        "flash.init_step_O2": (o2["linked_init_step"]["msvctl"]["flash"],
                               "link_check.c, M4F float -O2, --gc-sections"),
        "flash.init_step_Os": (os_["linked_init_step"]["msvctl"]["flash"],
                               "link_check.c, M4F float -Os, --gc-sections"),
        "stack.step_static": (st["msv_ctrl_step_one_level"]["bytes"],
                              "msv_ctrl_step without priorities, -fstack-usage, M4F -O2"),
        "stack.step_static_priorities": (st["msv_ctrl_step"]["bytes"],
                                         "msv_ctrl_step, -fstack-usage, M4F -O2"),
        "stack.init_static": (st["msv_ctrl_init"]["bytes"],
                              "msv_ctrl_init, -fstack-usage, M4F -O2"),
        "ram.sizeof_ctrl_float": (rep["sizeof_float_m4f"]["msv_ctrl"], "probe object, M4F float"),
    }  # fmt: skip
    m = rep.get("measured")
    if m:
        kinds = [k for k in m if k != "paper_dob_mpc"]
        painted = [float(m[k]["step_stack_max"]) for k in kinds]
        out["stack.step_painted"] = (
            max([*painted, float(m["paper_dob_mpc"]["step_stack_max"])]),
            "painted, far-off saturated steps of every kind and the paper scenario (PIL)",
        )
        out["stack.init_painted"] = (max(float(m[k]["init_stack"]) for k in kinds),
                                     "painted, msv_ctrl_init of every kind (PIL)")  # fmt: skip
    return out


def check_budgets(rep: dict[str, Any], path: Path = BUDGETS) -> tuple[list[str], list[str]]:
    """Every figure of the report that has a budget in ``path``, against it.

    Returns (rows, exceeded): a Markdown row per budget (name, limit, figure, verdict) and
    the message of each budget exceeded (its name, limit and figure; empty: all met).
    """
    _msvctl()
    from msvctl.target import pil

    budgets = pil.load_budgets(path)
    rows, exceeded = [], []
    for name, (value, what) in budget_figures(rep).items():
        b = budgets.get(name)
        if b is None:
            raise RuntimeError(f"{path} has no budget {name}")
        try:
            b.check(value, what)
            verdict = "met"
        except pil.BudgetExceeded as exc:
            exceeded.append(str(exc))
            verdict = "**EXCEEDED**"
        rows.append(f"| {name} | {b.limit:,} {b.unit} | {value:,.0f} {b.unit} | {verdict} |")
    return rows, exceeded


# ---- the report ------------------------------------------------------------------------------


def collect(build_root: Path, pil_run: bool = True) -> dict[str, Any]:
    """Every figure of the report, as a dict (see the module docstring)."""
    rep: dict[str, Any] = {"builds": {}}
    for tag, cpu, use_float, opt in (("m4f_float_O2", M4F, True, "-O2"),
                                     ("m4f_float_Os", M4F, True, "-Os"),
                                     ("m7_double_O2", M7D, False, "-O2")):  # fmt: skip
        build = build_root / tag
        lib = build_library(build, cpu, use_float, opt)
        objs = archive_sizes(lib)
        onboard = {k: v for k, v in objs.items() if k != "plant"}
        undefined = undefined_symbols(lib)
        work = build / "link"
        work.mkdir(exist_ok=True)
        rep["builds"][tag] = {
            "cpu": cpu, "float": use_float, "opt": opt,
            "archive": {"flash": sum(v["flash"] for v in objs.values()),
                        "ram": sum(v["ram"] for v in objs.values())},
            "archive_without_plant": {"flash": sum(v["flash"] for v in onboard.values()),
                                      "ram": sum(v["ram"] for v in onboard.values())},
            "objects": objs,
            "linked_init_step": linked_sizes(lib, cpu, use_float, opt, work),
            "undefined": undefined,
            "heap": sorted(set(undefined) & HEAP),
            "stdio": sorted(s for s in undefined if STDIO_RE.match(s)),
            "soft_double": sorted(s for s in undefined if SOFT_DOUBLE_RE.match(s)),
            "fused_ops": fused_ops(lib),
            "stack_static": static_stack(build),
        }  # fmt: skip
    probe = build_root / "probe"
    probe.mkdir(exist_ok=True)
    rep["sizeof_float_m4f"] = sizeof_probe(M4F, True, probe)
    rep["sizeof_double_m7"] = sizeof_probe(M7D, False, probe)
    rep["measured"] = measured_on_target() if pil_run else None
    return rep


def markdown(rep: dict[str, Any]) -> str:
    """The report as Markdown tables."""
    b = rep["builds"]
    lines = [
        "| build | archive flash / RAM (B) | without plant.c | linked (init + step): msvctl"
        " / libm / libc flash (B) | worst stack, -fstack-usage: step / init (B) |"
        " step without priorities (B) |",
        "|---|---|---|---|---|---|",
    ]
    for tag, d in b.items():
        ln, st = d["linked_init_step"], d["stack_static"]
        a, w = d["archive"], d["archive_without_plant"]
        flash = [ln.get(k, {}).get("flash", 0) for k in ("msvctl", "libm", "libc")]
        lines.append(
            f"| {tag} | {a['flash']} / {a['ram']} | {w['flash']} / {w['ram']} | "
            f"{flash[0]} / {flash[1]} / {flash[2]} | "
            f"{st['msv_ctrl_step']['bytes']} / {st['msv_ctrl_init']['bytes']} | "
            f"{st['msv_ctrl_step_one_level']['bytes']} |"
        )
    lines.append("")
    for key, label in (("sizeof_float_m4f", "float (M4F)"), ("sizeof_double_m7", "double (M7)")):
        s = rep[key]
        members = sorted(s["msv_ctrl_members"].items(), key=lambda kv: -kv[1])[:6]
        alloc = sorted(s["msv_alloc_members"].items(), key=lambda kv: -kv[1])[:6]
        lines.append(
            f"sizeof(msv_ctrl), {label}: {s['msv_ctrl']} B; largest members: "
            + ", ".join(f"{k} {v}" for k, v in members)
            + f"; msv_alloc {s['msv_alloc']} B: "
            + ", ".join(f"{k} {v}" for k, v in alloc)
        )
    lines.append("")
    st = b["m4f_float_O2"]["stack_static"]
    for fn, what in (
        ("msv_ctrl_step", "msv_ctrl_step"),
        ("msv_ctrl_step_one_level", "msv_ctrl_step without priorities"),
        ("msv_ctrl_init", "msv_ctrl_init"),
    ):
        lines.append(f"deepest static path of {what} (M4F -O2): " + " -> ".join(st[fn]["path"]))
    lines.append("not in the call graph (libm, libc; 0 B counted): "
                 + ", ".join(st["external_callees"]))  # fmt: skip
    for tag, d in b.items():
        lines.append(
            f"{tag}: undefined symbols {', '.join(d['undefined'])}; heap {d['heap'] or 'none'}, "
            f"stdio {d['stdio'] or 'none'}, soft-float double {d['soft_double'] or 'none'}, "
            f"fused multiply-adds {d['fused_ops']}"
        )
    m = rep.get("measured")
    if m:
        lines += [
            "",
            "| measured on the target (painting) | init stack (B) | step stack max (B) |"
            " of which the allocator alone (B) | saturated steps |",
            "|---|---|---|---|---|",
        ]
        for kind in ("dob-mpc", "i-mpc", "dob-smc"):
            d = m[kind]
            lines.append(
                f"| {kind}, far from the reference (realistic_dive limits) | {d['init_stack']} | "
                f"{d['step_stack_max']} | {d['alloc_stack_max']} | "
                f"{d['saturated_steps']} / {d['steps']} |"
            )
        p = m["paper_dob_mpc"]
        lines.append(f"| dob-mpc, paper (free) | {p['init_stack']:.0f} | "
                     f"{p['step_stack_max']:.0f} | - | 0 |")  # fmt: skip
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    """Command line (see the module docstring)."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", type=Path, help="write the figures as JSON")
    ap.add_argument("--markdown", type=Path, help="write the tables as Markdown")
    ap.add_argument("--no-pil", action="store_true", help="skip the measurement on the target")
    ap.add_argument("--build-dir", type=Path, help="build folder (default: a temporary one)")
    ap.add_argument("--budgets", type=Path, default=BUDGETS, help="the budgets file")
    args = ap.parse_args(argv)
    tmp = None
    build_root = args.build_dir
    if build_root is None:
        tmp = tempfile.mkdtemp(prefix="msvctl-footprint-")
        build_root = Path(tmp)
    try:
        rep = collect(build_root, pil_run=not args.no_pil)
    finally:
        if tmp is not None and os.environ.get("MSVCTL_KEEP_BUILD") is None:
            shutil.rmtree(tmp, ignore_errors=True)
    rows, exceeded = check_budgets(rep, args.budgets)
    text = markdown(rep) + "\n".join(
        ["", f"| budget ({args.budgets.name}) | limit | measured | |", "|---|---|---|---|", *rows]
    ) + "\n"
    print(text)
    for msg in exceeded:
        print(f"footprint: {msg}", file=sys.stderr)
    if args.json:
        args.json.write_text(json.dumps(rep, indent=1))
    if args.markdown:
        args.markdown.write_text(text)
    return 1 if exceeded else 0


if __name__ == "__main__":
    sys.exit(main())
