#!/usr/bin/env python3
"""Footprint of the msvctl library on Cortex-M (docs/firmware.md, "Footprint").

Cross-builds the library with cmake/arm-none-eabi.cmake and reports:

- flash (.text + .rodata) and RAM (.data + .bss) of the library for Cortex-M4F, float,
  at -O2, -Os and -O3 (flash budgets at -O2 and -Os): the whole archive, and what a
  firmware that calls init and step pays after --gc-sections (firmware/link_check.c
  linked with a map file; libm and libc listed apart);
- sizeof(msv_ctrl) and of its members for float (M4F) and double (Cortex-M7,
  -mfpu=fpv5-d16), from a probe object (nm -S);
- the worst stack of msv_ctrl_step, msv_ctrl_init (and the allocator) from
  -fstack-usage with the call graph of -fcallgraph-info=su: the largest sum of frames
  along a call path from the function (no recursion and no indirect calls in the
  library); the libm/libc functions it calls are not in that graph: their frames and
  calls come from the linked image (link_check.c with each of them kept, objdump -d: the
  deepest sp of each function's body, its calls and tail calls), and each one's worst
  path is added where the library calls it (the deepest libm path is reported);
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


def stack_link(
    lib: Path, cpu: str, use_float: bool, opt: str, work: Path, symbols: list[str]
) -> Path:
    """firmware/link_check.c linked as linked_sizes does, every symbol of ``symbols`` kept
    (``-u``: the libm/libc functions the library calls but init + step do not reach, e.g.
    memcpy of msv_ctrl_set_faults): the image whose libm/libc code libm_stack reads."""
    elf = work / "link_stack.elf"
    _run([_tool("arm-none-eabi-gcc"), *cpu.split(), "-std=c99", opt, "-ffunction-sections",
          "-fdata-sections", *(["-DMSV_USE_FLOAT"] if use_float else []), "-I",
          ROOT / "include", ROOT / "firmware" / "link_check.c", lib, "-lm",
          "--specs=nosys.specs", "-Wl,--gc-sections", *(f"-Wl,-u,{s}" for s in symbols),
          "-o", elf])  # fmt: skip
    return elf


_CONDS = "eq|ne|cs|hs|cc|lo|mi|pl|vs|vc|hi|ls|ge|lt|gt|le|al"
_INSN_RE = re.compile(r"^\s*([0-9a-f]+):\t[0-9a-f]{4}(?: [0-9a-f]{4})?\s*\t(\S+)(?:\t(.*))?$")
_DATA_RE = re.compile(r"^\s*[0-9a-f]+:\t[0-9a-f]+\s*\t\.(word|short|byte)\b")
_REGS_RE = re.compile(r"\{([^}]*)\}")
#: mnemonics whose first operand is not a destination (sp there is read, not written)
_READS_FIRST = re.compile(r"^(str|stm|vstr|vstm|cmp|cmn|tst|teq|push|vpush|pld|pli)")


def _reg_bytes(ops: str) -> tuple[int, bool]:
    """Bytes of a register list ({r4-r7, lr}, {d8-d9}, {s16}: 4 per r/s, 8 per d) and
    whether it holds pc."""
    m = _REGS_RE.search(ops)
    if m is None:
        raise ValueError(ops)
    total, pc = 0, False
    for item in (x.strip() for x in m.group(1).split(",")):
        r = re.fullmatch(r"([rsd])(\d+)-[rsd](\d+)", item)
        n, kind = (int(r.group(3)) - int(r.group(2)) + 1, r.group(1)) if r else (1, item[0])
        total += n * (8 if kind == "d" else 4)
        pc = pc or item == "pc"
    return total, pc


def _parse_disassembly(text: str) -> dict[str, list[tuple[int, str, str]]]:
    """objdump -d: the instructions (address, mnemonic, operands; data words as '.word')
    of every function symbol, in address order."""
    funcs: dict[str, list[tuple[int, str, str]]] = {}
    cur: list[tuple[int, str, str]] | None = None
    for line in text.splitlines():
        head = re.match(r"^([0-9a-f]+) <([^>]+)>:$", line)
        if head:
            name = head.group(2)
            if name in funcs:  # two local symbols of one name: the second by its address
                name = f"{name}@{head.group(1)}"
            cur = funcs[name] = []
            continue
        if cur is None or not re.match(r"^\s*[0-9a-f]+:\t", line):
            continue
        if _DATA_RE.match(line):
            cur.append((int(line.split(":")[0], 16), ".word", ""))
            continue
        m = _INSN_RE.match(line)
        if m is None:
            raise RuntimeError(f"objdump line not understood (not Thumb?): {line!r}")
        ops = (m.group(3) or "").split("@")[0].split(";")[0].strip()
        cur.append((int(m.group(1), 16), m.group(2), ops))
    return funcs


def _sp_effect(fn: str, mn: str, ops: str) -> tuple[int, bool]:
    """(bytes the instruction pushes on the stack: > 0 grows it, < 0 releases; whether it
    returns) of a non-branch instruction; RuntimeError naming ``fn`` when it moves sp in a
    way this does not know."""
    base = mn.split(".")[0]
    if base in ("push", "vpush"):
        return _reg_bytes(ops)[0], False
    if base in ("pop", "vpop"):
        n, pc = _reg_bytes(ops)
        return -n, pc
    if ops.startswith("sp!"):
        n, pc = _reg_bytes(ops)
        if re.match(r"^v?stm(db|fd)$", base):
            return n, False
        if re.match(r"^v?ldm(ia|fd)?$", base):
            return -n, pc
    elif re.search(r"\[sp(, #-?\d+)?\]!|\[sp\], #-?\d+", ops):  # ldr/str with writeback
        pre = re.search(r"\[sp, #(-?\d+)\]!", ops)
        post = re.search(r"\[sp\], #(-?\d+)", ops)
        imm = int((pre or post).group(1)) if (pre or post) else 0
        if base.startswith(("ldr", "str", "vldr", "vstr")):
            return -imm, base.startswith("ldr") and ops.startswith("pc,")
    elif re.match(r"^sp,", ops) and not _READS_FIRST.match(base):
        m = re.fullmatch(r"sp, (?:sp, )?#(\d+)", ops)
        if m and base in ("sub", "subw"):
            return int(m.group(1)), False
        if m and base in ("add", "addw"):
            return -int(m.group(1)), False
    elif ops.startswith("pc,") and not _READS_FIRST.match(base):
        raise RuntimeError(f"{fn}: indirect jump '{mn} {ops}': no static stack bound")
    else:
        return 0, False
    raise RuntimeError(f"{fn}: '{mn} {ops}' moves sp in a way tools/footprint.py does not "
                       "follow: no static stack bound")  # fmt: skip


def _function_stack(fn: str, insns: list[tuple[int, str, str]], owner: Any) -> tuple[int, set[str]]:
    """The largest sp depth a function reaches (its frame, bytes: every path of its body
    followed from the entry, branches within it included) and the functions it calls or
    tail-calls. ``owner(address)`` names the function holding an address."""
    index = {a: i for i, (a, _, _) in enumerate(insns)}
    # the instructions of IT blocks (executed or skipped: both successors)
    cond = [False] * len(insns)
    i = 0
    while i < len(insns):
        m = re.fullmatch(r"it([te]{0,3})", insns[i][1])
        if m:
            for k in range(1, 2 + len(m.group(1))):
                if i + k < len(insns):
                    cond[i + k] = True
        i += 1
    calls: set[str] = set()
    depth_at: dict[int, int] = {}
    frame = 0
    work = [(0, 0)]
    while work:
        i, d = work.pop()
        if i >= len(insns):
            raise RuntimeError(f"{fn}: runs past its end: no static stack bound")
        if i in depth_at:
            if depth_at[i] != d:
                raise RuntimeError(f"{fn}: sp depth {depth_at[i]} and {d} B at "
                                   f"{insns[i][0]:#x}: no static stack bound")  # fmt: skip
            continue
        depth_at[i] = d
        addr, mn, ops = insns[i]
        if mn == ".word" or mn.startswith("udf"):
            continue  # data after a call that does not return
        base = mn.split(".")[0]
        if cond[i]:
            base = re.sub(f"({_CONDS})$", "", base)
        succ: list[tuple[int, int]] = []
        target = re.match(r"^(?:r\d+, )?([0-9a-f]+) <", ops)
        br = re.fullmatch(f"b({_CONDS})?|cbn?z", base)
        if base in ("bl", "blx") or br:
            if target is None:
                raise RuntimeError(f"{fn}: indirect call or jump '{mn} {ops}': no static "
                                   "stack bound")  # fmt: skip
            t = int(target.group(1), 16)
            # (a branch to its own entry with a frame on the stack: a call of itself)
            inside = owner(t) == fn and (t != insns[0][0] or d == 0)
            if base in ("bl", "blx") or not inside:
                calls.add(owner(t))  # a call, or a tail call counted as one from the frame
            elif t in index:
                succ.append((index[t], d))
            else:
                raise RuntimeError(f"{fn}: branch into an instruction at {t:#x}")
            unconditional = base == "b" and not cond[i]
            if not unconditional:
                succ.append((i + 1, d))
        elif base == "bx" or (base == "mov" and ops.startswith("pc,")):
            if ops not in ("lr", "pc, lr"):
                raise RuntimeError(f"{fn}: indirect jump '{mn} {ops}': no static stack bound")
            if cond[i]:
                succ.append((i + 1, d))
        elif base in ("tbb", "tbh"):
            raise RuntimeError(f"{fn}: jump table '{mn} {ops}': no static stack bound")
        else:
            delta, returns = _sp_effect(fn, base, ops)
            if d + delta < 0:
                raise RuntimeError(f"{fn}: sp above its entry at {addr:#x}")
            frame = max(frame, d + delta)
            if not returns:
                succ.append((i + 1, d + delta))
            if cond[i]:
                succ.append((i + 1, d))
        work.extend(succ)
    return frame, calls


def libm_stack(elf: Path, entries: list[str]) -> dict[str, Any]:
    """Stack of the libm/libc functions ``entries`` (the library's calls out of its call
    graph) in a linked image (objdump -d): see disassembly_stack."""
    return disassembly_stack(_run([_tool("arm-none-eabi-objdump"), "-d", elf]), entries,
                             elf.name)  # fmt: skip


def disassembly_stack(text: str, entries: list[str], image: str = "the image") -> dict[str, Any]:
    """Each function reachable from ``entries`` in an objdump -d listing (Thumb): its frame,
    the largest sp depth of its body (push, vpush, stmdb sp!, sub sp, ... along every path
    from its entry), and its calls and tail calls (a tail call counted as a call from
    within the frame); the worst path from each entry, the sum of frames along it.

    Returns {"frames": {function: bytes}, "paths": {entry: {"bytes", "path"}}}.
    RuntimeError (naming the function) on recursion, an indirect call or jump, or an sp
    change it does not follow."""
    funcs = _parse_disassembly(text)
    starts = sorted((ins[0][0], name) for name, ins in funcs.items() if ins)
    addrs = [a for a, _ in starts]

    def owner(addr: int) -> str:
        import bisect

        k = bisect.bisect_right(addrs, addr) - 1
        if k < 0:
            raise RuntimeError(f"no function at {addr:#x} in {image}")
        return starts[k][1]

    frames: dict[str, int] = {}
    calls: dict[str, set[str]] = {}
    todo = list(entries)
    while todo:
        fn = todo.pop()
        if fn in frames:
            continue
        if not funcs.get(fn):
            raise RuntimeError(f"{fn} is not in {image}")
        frames[fn], calls[fn] = _function_stack(fn, funcs[fn], owner)
        todo.extend(calls[fn])
    memo: dict[str, tuple[int, list[str]]] = {}

    def worst(fn: str, stack: tuple[str, ...]) -> tuple[int, list[str]]:
        if fn in stack:
            raise RuntimeError(f"recursion through {fn} ({' -> '.join(stack)}): no static "
                               "bound")  # fmt: skip
        if fn not in memo:
            best, path = 0, []
            for c in sorted(calls[fn]):
                d, p = worst(c, (*stack, fn))
                if d > best:
                    best, path = d, p
            memo[fn] = (frames[fn] + best, [f"{fn} ({frames[fn]} B)", *path])
        return memo[fn]

    paths = {}
    for fn in entries:
        total, path = worst(fn, ())
        paths[fn] = {"bytes": total, "path": path}
    return {"frames": dict(sorted(frames.items())), "paths": paths}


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


def static_stack(build: Path, libm: dict[str, Any] | None = None) -> dict[str, Any]:
    """Worst stack (bytes) and the deepest call path of each entry point. ``libm`` (from
    libm_stack): the worst path of each function outside the graph (libm, libc), added
    where the library calls it; without it those count 0."""
    frames, edges, qualifiers = _parse_callgraph(build)
    outside = libm["paths"] if libm is not None else {}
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
                    if libm is None:
                        continue
                    if callee not in outside:
                        raise RuntimeError(
                            f"{key[1]} calls {callee}: neither in the call "
                            "graph nor in the linked image's libm/libc"
                        )
                    d, p = outside[callee]["bytes"], outside[callee]["path"]
                else:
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
    if libm is not None and external:
        out["libm_frames"] = libm["frames"]
        out["libm_paths"] = libm["paths"]
        # the deepest path of what the library calls outside its graph
        deepest = max(sorted(external), key=lambda f: outside[f]["bytes"])
        out["libm_deepest"] = {"entry": deepest, **outside[deepest]}
    out["non_static_frames"] = sorted(k for k, v in qualifiers.items() if v != "static")
    return out


# ---- measured on the target ----------------------------------------------------------------


def measured_on_target(opt: str = "-O2") -> dict[str, Any]:
    """Stack and instructions of init and step by painting, on the PIL firmware (QEMU)
    built with ``opt``: steps far from the reference on the realistic_dive configuration
    (limits on: saturated allocations) and, at -O2, the paper scenario (thrusters free)."""
    import numpy as np

    msvctl = _msvctl()
    from msvctl.control.factory import controller_for
    from msvctl.target import pil

    out: dict[str, Any] = {}
    tools = pil.find_tools()
    elf = pil.build_firmware(8, "float", opt=opt, tools=tools)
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
    if opt != "-O2":
        return out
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
    "stack.step_static_Os", "stack.step_static_O3",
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
        "stack.step_static_Os": (
            os_["stack_static"]["msv_ctrl_step_one_level"]["bytes"],
            "msv_ctrl_step without priorities, -fstack-usage, M4F -Os"),
        "stack.step_static_O3": (
            rep["builds"]["m4f_float_O3"]["stack_static"]["msv_ctrl_step_one_level"]["bytes"],
            "msv_ctrl_step without priorities, -fstack-usage, M4F -O3"),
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
                                     ("m4f_float_O3", M4F, True, "-O3"),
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
            "stack_static": static_stack(build, libm_stack(
                stack_link(lib, cpu, use_float, opt, work, undefined), undefined)),
        }  # fmt: skip
    probe = build_root / "probe"
    probe.mkdir(exist_ok=True)
    rep["sizeof_float_m4f"] = sizeof_probe(M4F, True, probe)
    rep["sizeof_double_m7"] = sizeof_probe(M7D, False, probe)
    rep["measured"] = measured_on_target() if pil_run else None
    # the far-off steps at -Os and -O3 too: the static figures bound them at every level
    rep["measured_Os"] = measured_on_target("-Os") if pil_run else None
    rep["measured_O3"] = measured_on_target("-O3") if pil_run else None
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
    lines.append("not in the call graph (libm, libc; their frames from the linked image, "
                 "objdump -d, counted on the paths above): "
                 + ", ".join(st["external_callees"]))  # fmt: skip
    if "libm_frames" in st:
        lines.append(
            "libm/libc frames (M4F -O2, B): "
            + ", ".join(f"{k} {v}" for k, v in st["libm_frames"].items())
        )
    for tag, d in b.items():
        lm = d["stack_static"].get("libm_deepest")
        if lm:
            lines.append(
                f"deepest libm/libc path ({tag}): "
                + " -> ".join(lm["path"])
                + f" = {lm['bytes']} B"
            )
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
        for level in ("Os", "O3"):
            for kind, d in (rep.get(f"measured_{level}") or {}).items():
                lines.append(
                    f"| {kind}, -{level} firmware, far from the reference | {d['init_stack']} | "
                    f"{d['step_stack_max']} | {d['alloc_stack_max']} | "
                    f"{d['saturated_steps']} / {d['steps']} |"
                )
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
