"""Processor-in-the-loop (PIL): the C controller on an emulated Cortex-M4F, the plant here.

:func:`simulate_pil` runs the same closed loop as :func:`msvctl.simulate` (the RK4 plant,
the disturbance, the sensors and events of the scenario stay on the host), but every
controller call goes to the firmware in ``firmware/pil/`` running in QEMU's
``mps2-an386`` machine (Cortex-M4 with FPU): at every sample the host sends the
measurement and the reference, the firmware runs ``msv_ctrl_step`` and sends back the
thrust the plant then applies, with the instructions and the stack bytes the step took on
the target. Set-faults and applied-thrust reports of the scenario's events go to the
target too. With a ``[navigator]`` the onboard navigator runs on the target beside the
controller (NAVSTEP: navigator, then the controller on its estimate, per sample).

The firmware is built with CMake for the scenario's thruster count (``MSV_MAX_THRUSTERS``)
and cached in a build folder (``build_dir``, ``$MSVCTL_PIL_BUILD_DIR``, or the user's
cache directory); CMake rebuilds it when a source changes. Instructions are counted with
SysTick under ``-icount shift=0`` (one instruction = 1 ns of virtual time, one tick = 40
instructions at the machine's 25 MHz): exact to one tick. Protocol and transport (two
FIFOs opened through semihosting): ``firmware/pil/pil_proto.h``.

The limits of the target (instructions of a step, stack, sizeof, flash) are in
``firmware/budgets.toml``: :func:`load_budgets` reads them, :func:`check_budget` raises
:class:`BudgetExceeded` naming the budget, its limit and the figure.

Needs the Debian packages ``gcc-arm-none-eabi``, ``libnewlib-arm-none-eabi`` and
``qemu-system-arm``, and cmake; :class:`ToolchainError` names what is missing.
"""

from __future__ import annotations

import contextlib
import hashlib
import importlib.util
import os
import select
import shutil
import struct
import subprocess
import tempfile
import time
import tomllib
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from msvctl._core import Precision, backend, check, vector
from msvctl.control.allocation import LostDirections
from msvctl.control.controller import KINDS, Controller, StepOutput
from msvctl.control.interface import ControllerLike
from msvctl.control.navigator import Navigator, NavOutput
from msvctl.errors import ControllerError, MsvError

__all__ = [
    "Budget",
    "BudgetExceeded",
    "PilController",
    "PilError",
    "PilTarget",
    "TargetInfo",
    "ToolchainError",
    "Tools",
    "build_firmware",
    "check_budget",
    "find_tools",
    "load_budgets",
    "report_target",
    "run_controllers_pil",
    "simulate_pil",
    "source_dir",
    "target_summary",
]

# ---- pil_proto.h, mirrored (tests/test_pil.py checks the two agree) --------------------
MAGIC_HOST = 0x4856534D
MAGIC_TARGET = 0x5456534D
VERSION = 2
IN_NAME = "msvctl-pil.in"
OUT_NAME = "msvctl-pil.out"
HEADER_BYTES = 16
REPLY = 0x100
INIT, STEP, SKIP, RESET, SET_FAULTS, REPORT_APPLIED, ALLOC, QUIT, NAV_INIT, NAVSTEP = range(1, 11)
LAST = NAVSTEP
HELLO = 0x1F0
ERROR = 0x1FF
STACK_OVERFLOW = 0xFFFFFFFF
STEP_TIME_ALLOC = 1
NAVSTEP_NAV_ONLY = 1
HELLO_WORDS = 16
#: the offsets HELLO reports, in the order of MSV_PIL_OFFSETS (struct, member path)
OFFSETS: tuple[tuple[str, tuple[str, ...]], ...] = (
    ("msv_ctrl_config", ("vehicle",)),
    ("msv_ctrl_config", ("vehicle", "n_thrusters")),
    ("msv_ctrl_config", ("vehicle", "thrust_max")),
    ("msv_ctrl_config", ("dt",)),
    ("msv_ctrl_config", ("alloc_weight",)),
    ("msv_ctrl_config", ("alloc_method",)),
    ("msv_ctrl_config", ("velocity_filter_bandwidth",)),
    ("msv_ctrl_input", ("eta_ddot_r",)),
    ("msv_ctrl_output", ("status",)),
    ("msv_ctrl_output", ("nu_used",)),
    ("msv_alloc_out", ("iterations",)),
    ("msv_alloc_out", ("capped",)),
    ("msv_nav_config", ("gate_reset",)),
    ("msv_nav_config", ("invalid_std",)),
    ("msv_nav_meas", ("fix",)),
    ("msv_nav_meas", ("accel",)),
    ("msv_nav_out", ("health",)),
)
MEASURE_BYTES = 16

#: QEMU machine and the clock its SysTick counts (mps2: 25 MHz)
MACHINE = "mps2-an386"
SYSTICK_HZ = 25_000_000
#: instructions per SysTick tick under -icount shift=0 (1 ns per instruction)
INSNS_PER_TICK = 1_000_000_000 // SYSTICK_HZ
#: the target's core, for reports
CPU = "Cortex-M4F (fpv4-sp-d16, hard float)"

_DEBIAN = {
    "arm-none-eabi-gcc": "gcc-arm-none-eabi",
    "newlib": "libnewlib-arm-none-eabi",
    "qemu-system-arm": "qemu-system-arm",
    "cmake": "cmake (or: pip install cmake)",
}


class PilError(MsvError):
    """The PIL run failed: firmware build, QEMU, or the protocol (the message says which)."""


class ToolchainError(PilError):
    """A tool the PIL run needs is missing; the message names the Debian package."""


class BudgetExceeded(PilError):
    """A measured figure is above its budget of ``firmware/budgets.toml`` (the message
    names the budget, its limit and the figure)."""


# ---- the budgets (firmware/budgets.toml) -----------------------------------------------

#: the unit of each table of firmware/budgets.toml
BUDGET_UNITS = {"instructions": "instructions", "stack": "B", "ram": "B", "flash": "B"}


@dataclass(frozen=True)
class Budget:
    """One limit of ``firmware/budgets.toml``."""

    name: str  #: "table.key", e.g. "instructions.step_free"
    limit: int  #: the largest figure allowed
    unit: str  #: "instructions" or "B"
    path: str  #: the file it was read from

    def check(self, measured: float, what: str = "") -> None:
        """Raise :class:`BudgetExceeded` when ``measured`` is above the limit.

        Args:
            measured: the figure (instructions or bytes).
            what: where it was measured, for the message.
        """
        if not measured <= self.limit:
            where = f" ({what})" if what else ""
            raise BudgetExceeded(
                f"budget {self.name} exceeded{where}: measured {measured:,.0f} {self.unit}, "
                f"limit {self.limit:,} {self.unit} ({self.path})"
            )


def load_budgets(path: str | Path | None = None) -> dict[str, Budget]:
    """The budgets of ``path`` (default: ``firmware/budgets.toml`` of :func:`source_dir`),
    keyed ``"table.key"``.

    Raises:
        PilError: the file is missing, or an entry is not a non-negative integer of a known
            table.
    """
    file = Path(path) if path is not None else source_dir() / "firmware" / "budgets.toml"
    try:
        data = tomllib.loads(file.read_text(encoding="utf-8"))
    except (OSError, tomllib.TOMLDecodeError) as exc:
        raise PilError(f"cannot read the budgets {file}: {exc}") from None
    out: dict[str, Budget] = {}
    for table, entries in data.items():
        if table not in BUDGET_UNITS or not isinstance(entries, dict):
            raise PilError(f"{file}: unknown budget table [{table}] (known: "
                           f"{', '.join(BUDGET_UNITS)})")  # fmt: skip
        for key, value in entries.items():
            if isinstance(value, bool) or not isinstance(value, int) or value < 0:
                raise PilError(f"{file}: {table}.{key} must be a non-negative integer, "
                               f"got {value!r}")  # fmt: skip
            out[f"{table}.{key}"] = Budget(f"{table}.{key}", value, BUDGET_UNITS[table], str(file))
    return out


def check_budget(
    name: str,
    measured: float,
    what: str = "",
    budgets: dict[str, Budget] | None = None,
) -> None:
    """Check one figure against its budget (``name`` as ``"table.key"``).

    Raises:
        BudgetExceeded: the figure is above the limit. PilError: no such budget.
    """
    table = budgets if budgets is not None else load_budgets()
    if name not in table:
        raise PilError(f"no budget {name!r} (known: {', '.join(sorted(table))})")
    table[name].check(measured, what)


@dataclass(frozen=True)
class Tools:
    """Paths of the tools a PIL run uses."""

    gcc: str
    cmake: str
    qemu: str
    ninja: str | None


def _which(name: str, env: str) -> str | None:
    value = os.environ.get(env)
    return shutil.which(value) if value else shutil.which(name)


def find_tools(need_qemu: bool = True) -> Tools:
    """The cross compiler (with newlib), cmake and qemu-system-arm.

    ``$MSVCTL_ARM_GCC``, ``$MSVCTL_CMAKE`` and ``$MSVCTL_QEMU`` override the PATH lookup.

    Raises:
        ToolchainError: a tool is missing (the message names its Debian package).
    """
    gcc = _which("arm-none-eabi-gcc", "MSVCTL_ARM_GCC")
    if gcc is None:
        raise ToolchainError(
            "arm-none-eabi-gcc not found: install the Debian package "
            f"{_DEBIAN['arm-none-eabi-gcc']} (and {_DEBIAN['newlib']})"
        )
    probe = subprocess.run(
        [gcc, "-mcpu=cortex-m4", "-mthumb", "-mfpu=fpv4-sp-d16", "-mfloat-abi=hard",
         "-print-file-name=libc.a"], capture_output=True, text=True, check=False,
    )  # fmt: skip
    if not Path(probe.stdout.strip()).is_file():
        raise ToolchainError(
            f"newlib for {gcc} not found (no libc.a for Cortex-M4F): install the Debian "
            f"package {_DEBIAN['newlib']}"
        )
    cmake = _which("cmake", "MSVCTL_CMAKE")
    if cmake is None:
        raise ToolchainError(f"cmake not found: install {_DEBIAN['cmake']}")
    qemu = _which("qemu-system-arm", "MSVCTL_QEMU")
    if qemu is None and need_qemu:
        raise ToolchainError(
            "qemu-system-arm not found: install the Debian package "
            f"{_DEBIAN['qemu-system-arm']} (QEMU >= 7.2, machine {MACHINE})"
        )
    return Tools(gcc, cmake, qemu or "", shutil.which("ninja"))


# ---- sources and the firmware build ----------------------------------------------------


def source_dir() -> Path:
    """The msvctl source tree the firmware is built from.

    ``$MSVCTL_SOURCE_DIR``, else the copy installed with the package (``msvctl/_src``),
    else the checkout this module lives in.

    Raises:
        PilError: no tree with ``firmware/pil`` was found.
    """
    here = Path(__file__).resolve().parents[1]  # the package folder (this is msvctl/target)
    candidates = []
    env = os.environ.get("MSVCTL_SOURCE_DIR")
    if env:
        candidates.append(Path(env))
    candidates += [here / "_src", here.parents[1]]
    for c in candidates:
        if (c / "firmware" / "pil" / "CMakeLists.txt").is_file() and (c / "c_src").is_dir():
            return c.resolve()
    raise PilError(
        "the msvctl sources (firmware/pil, c_src, include) were not found; set "
        f"MSVCTL_SOURCE_DIR to a checkout (looked in {', '.join(map(str, candidates))})"
    )


def _cache_root() -> Path:
    env = os.environ.get("MSVCTL_PIL_BUILD_DIR")
    if env:
        return Path(env)
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "msvctl" / "pil"


def _run(cmd: Sequence[object], what: str, cwd: Path | None = None) -> str:
    proc = subprocess.run(
        [str(c) for c in cmd], capture_output=True, text=True, cwd=cwd, check=False
    )
    if proc.returncode != 0:
        tail = (proc.stdout + proc.stderr)[-4000:]
        raise PilError(f"{what} failed (exit {proc.returncode}): {' '.join(map(str, cmd))}\n{tail}")
    return proc.stdout


def build_firmware(
    max_thrusters: int = 8,
    precision: Precision = "float",
    *,
    build_dir: str | Path | None = None,
    opt: str = "-O2",
    tools: Tools | None = None,
) -> Path:
    """Build (or bring up to date) the PIL firmware; returns the ELF path.

    Args:
        max_thrusters: ``MSV_MAX_THRUSTERS`` of the firmware and its library (the
            scenario's thruster count).
        precision: ``msv_real`` on the target: "float" (the M4F's FPU) or "double"
            (soft-float on the M4F: runs, slowly).
        build_dir: the CMake build folder; default one per configuration under
            ``$MSVCTL_PIL_BUILD_DIR`` or ``~/.cache/msvctl/pil``.
        opt: optimisation flags of firmware and library.

    Raises:
        ToolchainError: a tool is missing. PilError: configure or build failed.
    """
    if precision not in ("float", "double"):
        raise ValueError(f"precision must be 'float' or 'double', not {precision!r}")
    if not 1 <= int(max_thrusters) <= 31:
        # (the library's MSVCTL_MAX_THRUSTERS range: n-bit masks in a 32-bit unsigned)
        raise ValueError(f"max_thrusters must be 1..31, got {max_thrusters}")
    tools = tools or find_tools(need_qemu=False)
    src = source_dir()
    if build_dir is None:
        key = hashlib.sha1(f"{src}|{tools.gcc}".encode()).hexdigest()[:10]
        tag = opt.replace(" ", "").replace("-", "")
        build = _cache_root() / f"m4f-{precision}-n{int(max_thrusters)}-{tag}-{key}"
    else:
        build = Path(build_dir)
    settings = {
        "CMAKE_TOOLCHAIN_FILE": str(src / "cmake" / "arm-none-eabi.cmake"),
        "MSVCTL_ARM_PREFIX": tools.gcc[: -len("gcc")],
        "MSVCTL_USE_FLOAT": "ON" if precision == "float" else "OFF",
        "MSVCTL_PIL_MAX_THRUSTERS": str(int(max_thrusters)),
        "MSVCTL_PIL_OPT": opt,
    }
    stamp = build / "msvctl-pil-settings.txt"
    wanted = "\n".join(f"{k}={v}" for k, v in sorted(settings.items())) + f"\nsrc={src}\n"
    if not stamp.is_file() or stamp.read_text() != wanted:
        if build.exists():
            shutil.rmtree(build)
        build.mkdir(parents=True)
        gen = ["-G", "Ninja"] if tools.ninja else []
        defs = [f"-D{k}={v}" for k, v in settings.items()]
        _run([tools.cmake, "-S", src / "firmware" / "pil", "-B", build, *gen, *defs],
             "configuring the PIL firmware")
        stamp.write_text(wanted)
    _run([tools.cmake, "--build", build], "building the PIL firmware")
    elf = build / "msvctl_pil.elf"
    if not elf.is_file():
        raise PilError(f"the firmware build produced no {elf}")
    return elf


# ---- the target's struct layout ----------------------------------------------------------

_FFI_CACHE: dict[tuple[int, int], Any] = {}


def _target_ffi(real_size: int, max_thrusters: int) -> Any:
    """A cffi FFI (ABI mode, no library) with the public structs as the target lays them
    out: msv_real of ``real_size`` bytes and ``MSV_MAX_THRUSTERS = max_thrusters``. The
    cdef comes from the headers by cmake/gen_cffi.py, as for the extension modules."""
    key = (real_size, max_thrusters)
    if key in _FFI_CACHE:
        return _FFI_CACHE[key]
    import cffi

    src = source_dir()
    spec = importlib.util.spec_from_file_location("_msv_gen_cffi", src / "cmake" / "gen_cffi.py")
    if spec is None or spec.loader is None:
        raise PilError(f"cannot load {src / 'cmake' / 'gen_cffi.py'}")
    gen = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(gen)
    order = [
        "types.h", "model.h", "alloc.h", "ndob.h", "mpc.h", "ctrl.h", "plant.h", "nav.h",
    ]  # fmt: skip
    texts = [(h, (src / "include" / "msvctl" / h).read_text(encoding="utf-8")) for h in order]
    defines = {"MSV_MAX_THRUSTERS": str(max_thrusters)}
    if real_size == 4:
        defines["MSV_USE_FLOAT"] = ""
    cdef = gen.make_cdef(texts, defines)
    # API-mode only constructs (constants whose values the compiler would supply)
    cdef = "\n".join(
        ln for ln in cdef.splitlines() if not ln.startswith(("#define", "static const"))
    )
    ffi = cffi.FFI()
    ffi.cdef(cdef)
    _FFI_CACHE[key] = ffi
    return ffi


def _copy_cdata(ctype: Any, src: Any, dst: Any) -> None:
    """Copy struct ``src`` (host layout) into ``dst`` (target layout), field by field;
    arrays up to the shorter length (the thruster dimension may differ)."""
    for name, f in ctype.fields:
        kind = f.type.kind
        if kind == "struct":
            _copy_cdata(f.type, getattr(src, name), getattr(dst, name))
        elif kind == "array":
            _copy_array(f.type, getattr(src, name), getattr(dst, name))
        else:
            setattr(dst, name, getattr(src, name))


def _copy_array(ctype: Any, src: Any, dst: Any) -> None:
    for i in range(min(len(src), len(dst))):
        item = ctype.item
        if item.kind == "array":
            _copy_array(item, src[i], dst[i])
        elif item.kind == "struct":
            _copy_cdata(item, src[i], dst[i])
        else:
            dst[i] = src[i]


# ---- one QEMU session --------------------------------------------------------------------


@dataclass(frozen=True)
class TargetInfo:
    """What the firmware reported at start (its HELLO record) and how it runs."""

    real_size: int  #: bytes of msv_real on the target (4: float)
    max_thrusters: int  #: MSV_MAX_THRUSTERS of the firmware
    version: str  #: the library version it was built from
    sizeof_ctrl: int  #: sizeof(msv_ctrl) on the target, bytes
    insns_per_tick: float  #: instructions per SysTick tick (40 under -icount shift=0)
    stack_available: int  #: bytes of stack the firmware paints for measurements
    fpscr: int  #: FPSCR at start (0: round to nearest, subnormals, no default NaN)
    elf: str  #: the firmware image
    #: MSV_CTRL_ABI on the target (sizeof(msv_ctrl_config) | sizeof(msv_ctrl) << 16) and
    #: MSV_CTRL_ABI_VERSION: the stamp its init checks (ctrl.h)
    ctrl_abi: tuple[int, int] = (0, 0)
    machine: str = MACHINE
    cpu: str = CPU


@dataclass(frozen=True)
class Measure:
    """One library call on the target."""

    status: int
    instructions: int  #: SysTick ticks x instructions per tick (exact to one tick)
    stack: int  #: bytes below the caller's SP, from painting (-1: painted region used up)


class PilTarget:
    """The PIL firmware running in QEMU; requests and replies of pil_proto.h.

    Use as a context manager (``with PilTarget(elf, 8) as t: ...``); :meth:`close` ends
    QEMU. Every reply is awaited at most ``timeout`` seconds, and an early QEMU exit or
    a firmware ERROR record raises :class:`PilError` with QEMU's output.
    """

    def __init__(
        self,
        elf: str | Path,
        max_thrusters: int,
        precision: Precision = "float",
        *,
        qemu: str | None = None,
        timeout: float = 60.0,
    ) -> None:
        self.elf = Path(elf)
        if not self.elf.is_file():
            raise PilError(f"no firmware image {self.elf}")
        qemu = qemu or find_tools().qemu
        self.timeout = float(timeout)
        self.precision: Precision = precision
        self._dtype = np.dtype("<f4" if precision == "float" else "<f8")
        self._seq = 0
        self._dir = Path(tempfile.mkdtemp(prefix="msvctl-pil-"))
        self._rfd = self._wfd = -1
        self._proc: subprocess.Popen[bytes] | None = None
        self._log = self._dir / "qemu.log"
        try:
            os.mkfifo(self._dir / IN_NAME)
            os.mkfifo(self._dir / OUT_NAME)
            # the read end first: the firmware's open for writing then never blocks
            self._rfd = os.open(self._dir / OUT_NAME, os.O_RDONLY | os.O_NONBLOCK)
            cmd = [
                qemu, "-M", MACHINE, "-nodefaults", "-display", "none", "-net", "none",
                "-icount", "shift=0", "-semihosting-config", "enable=on,target=native",
                "-kernel", str(self.elf.resolve()),
            ]  # fmt: skip
            with open(self._log, "wb") as log:
                self._proc = subprocess.Popen(
                    cmd, cwd=self._dir, stdin=subprocess.DEVNULL, stdout=log,
                    stderr=subprocess.STDOUT,
                )  # fmt: skip
            self._wfd = self._open_writer()
            self.info = self._hello(int(max_thrusters))
        except BaseException:
            self.close()
            raise
        self.ffi = _target_ffi(self.info.real_size, self.info.max_thrusters)

    # -- transport

    def _qemu_output(self) -> str:
        try:
            text = self._log.read_text(errors="replace").strip()
        except OSError:
            text = ""
        return text[-3000:] or "(no output)"

    def _dead(self, what: str) -> PilError:
        code = None if self._proc is None else self._proc.poll()
        state = "still running" if code is None else f"exited with code {code}"
        return PilError(f"PIL target: {what}; QEMU {state}. QEMU output:\n{self._qemu_output()}")

    def _open_writer(self) -> int:
        deadline = time.monotonic() + self.timeout
        while True:
            try:
                fd = os.open(self._dir / IN_NAME, os.O_WRONLY | os.O_NONBLOCK)
            except OSError:
                if self._proc is not None and self._proc.poll() is not None:
                    raise self._dead("the firmware never opened its input") from None
                if time.monotonic() > deadline:
                    raise self._dead(f"no connection within {self.timeout:g} s") from None
                time.sleep(0.002)
                continue
            os.set_blocking(fd, True)
            return fd

    def _read(self, n: int) -> bytes:
        buf = bytearray()
        deadline = time.monotonic() + self.timeout
        while len(buf) < n:
            left = deadline - time.monotonic()
            if left <= 0:
                raise self._dead(f"no reply within {self.timeout:g} s")
            ready, _, _ = select.select([self._rfd], [], [], min(left, 1.0))
            if not ready:
                if self._proc is not None and self._proc.poll() is not None:
                    raise self._dead("the firmware stopped")
                continue
            chunk = os.read(self._rfd, n - len(buf))
            if not chunk:
                raise self._dead("the firmware closed its output")
            buf += chunk
        return bytes(buf)

    def _record(self) -> tuple[int, int, bytes]:
        magic, version_type, seq, length = struct.unpack("<IIII", self._read(HEADER_BYTES))
        if magic != MAGIC_TARGET:
            raise self._dead(
                f"bad magic 0x{magic:08x} from the firmware (expected 0x{MAGIC_TARGET:08x}): "
                "not the msvctl PIL firmware, or the stream is out of step"
            )
        version, rtype = version_type & 0xFFFF, version_type >> 16
        if version != VERSION:
            raise PilError(f"the firmware speaks PIL protocol {version}, this host {VERSION}: "
                           "rebuild the firmware from this source tree")
        payload = self._read(length) if length else b""
        if rtype == ERROR:
            code = struct.unpack_from("<I", payload)[0]
            text = payload[4:].split(b"\0", 1)[0].decode(errors="replace")
            raise PilError(f"the firmware refused record {seq}: {text} (error {code})")
        return rtype, seq, payload

    def _hello(self, max_thrusters: int) -> TargetInfo:
        rtype, _, payload = self._record()
        if rtype != HELLO:
            raise PilError(f"expected the firmware's HELLO record, got type 0x{rtype:x}")
        w = struct.unpack(f"<{len(payload) // 4}I", payload)
        if len(w) < HELLO_WORDS or len(w) != HELLO_WORDS + w[14]:
            raise PilError(f"malformed HELLO record ({len(payload)} bytes)")
        want_real = 4 if self.precision == "float" else 8
        if w[1] != want_real:
            raise PilError(f"the firmware has msv_real of {w[1]} bytes, expected {want_real} "
                           f"({self.precision})")
        if w[2] != max_thrusters:
            raise PilError(f"the firmware was built for MSV_MAX_THRUSTERS = {w[2]}, "
                           f"expected {max_thrusters}")
        be = backend(self.precision)
        host_version = be.ffi.string(be.lib.msv_version()).decode()
        version = f"{w[3]}.{w[4]}.{w[5]}"
        if version != host_version:
            raise PilError(f"firmware built from msvctl {version}, host is {host_version}: "
                           "rebuild the firmware")
        ffi = _target_ffi(w[1], w[2])
        sizes = {
            "msv_ctrl_config": w[7], "msv_ctrl_input": w[8], "msv_ctrl_output": w[9],
            "msv_alloc_out": w[10],
        }  # fmt: skip
        for name, size in sizes.items():
            if ffi.sizeof(name) != size:
                raise PilError(f"sizeof({name}) is {size} on the target but {ffi.sizeof(name)} "
                               "in the host's model of its layout")
        for k, (name, path) in enumerate(OFFSETS):
            got = w[HELLO_WORDS + k]
            want = ffi.offsetof(name, *path)
            if got != want:
                raise PilError(f"offsetof({name}, {'.'.join(path)}) is {got} on the target, "
                               f"{want} in the host's model of its layout")
        if w[12] == 0:
            raise PilError("the SysTick calibration measured 0 ticks: is QEMU's SysTick running?")
        per_tick = w[11] / w[12]
        if abs(per_tick - INSNS_PER_TICK) > 0.01 * INSNS_PER_TICK:
            raise PilError(f"{per_tick:.2f} instructions per SysTick tick, expected "
                           f"{INSNS_PER_TICK}: QEMU must run with -icount shift=0")
        if w[15] & 0x03C00000:  # RMode, FZ, DN
            raise PilError(f"FPSCR is 0x{w[15]:08x} at start: not IEEE round-to-nearest "
                           "with subnormals (the host's arithmetic)")
        return TargetInfo(
            real_size=w[1], max_thrusters=w[2], version=version, sizeof_ctrl=w[6],
            ctrl_abi=(w[7] | (w[6] << 16), w[3] * 256 + w[4]),
            insns_per_tick=float(INSNS_PER_TICK), stack_available=w[13], fpscr=w[15],
            elf=str(self.elf),
        )  # fmt: skip

    def request(self, rtype: int, payload: bytes = b"") -> bytes:
        """Send one request and return its reply's payload."""
        if self._wfd < 0:
            raise PilError("the PIL target is closed")
        self._seq = (self._seq + 1) & 0xFFFFFFFF
        head = struct.pack("<IHHII", MAGIC_HOST, VERSION, rtype, self._seq, len(payload))
        try:
            os.write(self._wfd, head + payload)
        except OSError as exc:
            raise self._dead(f"cannot send request {rtype} ({exc.strerror})") from None
        got, seq, reply = self._record()
        if got != rtype | REPLY or seq != self._seq:
            raise PilError(f"reply type 0x{got:x} seq {seq} to request {rtype} seq {self._seq}")
        return reply

    def measure(self, payload: bytes, offset: int = 0) -> Measure:
        """The MEASURE block of a reply at ``offset``."""
        status, ticks, stack, _ = struct.unpack_from("<IIII", payload, offset)
        return Measure(
            status=int(status),
            instructions=round(ticks * self.info.insns_per_tick),
            stack=-1 if stack == STACK_OVERFLOW else int(stack),
        )

    def close(self) -> int | None:
        """Stop QEMU (QUIT, then terminate if needed); returns its exit code."""
        code = None
        if self._proc is not None:
            if self._wfd >= 0 and self._proc.poll() is None:
                with contextlib.suppress(OSError):
                    self._seq += 1
                    os.write(self._wfd, struct.pack("<IHHII", MAGIC_HOST, VERSION, QUIT,
                                                    self._seq, 0))
            try:
                code = self._proc.wait(timeout=5)
            except subprocess.TimeoutExpired:
                self._proc.kill()
                code = self._proc.wait()
        for fd in (self._wfd, self._rfd):
            if fd >= 0:
                with contextlib.suppress(OSError):
                    os.close(fd)
        self._wfd = self._rfd = -1
        self._proc = None
        shutil.rmtree(self._dir, ignore_errors=True)
        return code

    def __enter__(self) -> PilTarget:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


# ---- the controller on the target ----------------------------------------------------------


class PilController(ControllerLike):
    """A controller whose calls run on the target: the interface of
    :class:`msvctl.Controller` that :func:`msvctl.sim.loop.simulate` uses (``step``,
    ``set_faults``, ``lost``, ``report_applied``, ``skip``, ``reset``, and ``step_nav``
    with the onboard navigator on the target beside the controller).

    It is configured from a host :class:`Controller` (its ``msv_ctrl_config``, copied
    into the target's layout) so that both validate and use the same settings. Every
    call's measurement is logged (:attr:`steps`, :attr:`init`).

    Raises:
        ControllerError: the target's ``msv_ctrl_init`` refused the configuration.
    """

    def __init__(self, host: Controller, target: PilTarget, *, time_alloc: bool = True) -> None:
        if host.precision != target.precision:
            raise ValueError(f"host controller is {host.precision}, target {target.precision}")
        self.kind = host.kind
        self.precision = host.precision
        self.n_thrusters = host.n_thrusters
        self.dt = host.dt
        self.target = target
        self.time_alloc = bool(time_alloc)
        # the host twin follows the fault set (lost() reads its directions; set_faults
        # checks that both count the same lost DOF)
        self._host = host
        self._be = host.backend
        ffi = target.ffi
        self._ffi = ffi
        self._dtype = target._dtype
        cfg = ffi.new("msv_ctrl_config *")
        _copy_cdata(ffi.typeof("msv_ctrl_config"), host._cfg, cfg)
        # the host's stamp is its own layout's: the target's init checks the target's
        cfg.abi, cfg.abi_version = target.info.ctrl_abi
        reply = target.request(INIT, bytes(ffi.buffer(cfg)))
        self.init = target.measure(reply)
        self.sizeof_ctrl = struct.unpack_from("<I", reply, MEASURE_BYTES)[0]
        #: per step: (status, instructions, stack, alloc instructions, alloc stack,
        #: alloc iterations, sat_mask)
        self.steps: list[tuple[int, int, int, int, int, int, int]] = []
        self._inp = ffi.new("msv_ctrl_input *")
        self.gains = host.gains  # the law's (k0, k1): the loop's navigator aid reads them
        #: the navigator on the target (NAV_INIT from the first step_nav's Navigator)
        self._nav: Navigator | None = None
        self.nav_init: Measure | None = None
        self.sizeof_nav = 0
        #: per NAVSTEP: (status, instructions, stack of the pair, navigator instructions,
        #: stack, controller instructions, stack, alloc iterations, sat_mask, the target
        #: navigator's replay_samples after the step, its mode, nav only 1/0)
        self.nav_steps: list[tuple[int, ...]] = []
        #: per NAVSTEP: max |eta| difference, target navigator - the host Navigator (the
        #: reference instance, stepped on the same measurements)
        self.nav_host_diff: list[float] = []
        self._check(self.init.status, f"Controller({self.kind!r}) init on the target")

    def _check(self, status: int, context: str) -> None:
        check(self._be, status, context)

    def _reals(self, values: npt.ArrayLike, n: int, name: str) -> bytes:
        return vector(values, n, name).astype(self._dtype).tobytes()

    def step(
        self,
        eta: npt.ArrayLike,
        nu: npt.ArrayLike,
        eta_r: npt.ArrayLike,
        eta_dot_r: npt.ArrayLike,
        eta_ddot_r: npt.ArrayLike,
    ) -> StepOutput:
        """One control step on the target (see :meth:`msvctl.Controller.step`)."""
        ffi, inp = self._ffi, self._inp
        for field, value in (("eta", eta), ("nu", nu), ("eta_r", eta_r),
                             ("eta_dot_r", eta_dot_r), ("eta_ddot_r", eta_ddot_r)):  # fmt: skip
            ffi.memmove(getattr(inp, field), self._reals(value, 6, field), 6 * self._dtype.itemsize)
        flags = STEP_TIME_ALLOC if self.time_alloc else 0
        reply = self.target.request(STEP, struct.pack("<II", flags, 0) + bytes(ffi.buffer(inp)))
        m = self.target.measure(reply)
        a = self.target.measure(reply, MEASURE_BYTES)
        out = ffi.cast("msv_ctrl_output *", ffi.from_buffer(reply[2 * MEASURE_BYTES:]))
        res = self._output(out, m.status)
        self.steps.append((m.status, m.instructions, m.stack, a.instructions, a.stack,
                           res.alloc_iterations, res.sat_mask))  # fmt: skip
        if m.status != 0:
            try:
                self._check(m.status, f"{self.kind} step on the target")
            except ControllerError as err:
                err.output = res  # type: ignore[attr-defined]
                raise
        return res

    # -- the navigator beside the controller (NAV_INIT, NAVSTEP)

    def _nav_ready(self, nav: Navigator) -> None:
        """NAV_INIT with ``nav``'s C configuration the first time ``nav`` is given."""
        if self._nav is nav:
            return
        if nav.precision != self.precision:
            raise ValueError(
                f"the navigator is {nav.precision}, the controller {self.precision}: "
                "they must share the C build"
            )
        if self._nav is not None:
            raise PilError("this PilController's target already runs another Navigator")
        if int(nav.cdata.k) != 0:
            raise PilError(
                f"the navigator has run {int(nav.cdata.k)} samples on the host: the target's "
                "starts from the configuration; give it to the PilController before stepping "
                "it (step_nav_alone runs a pre-roll on the target)"
            )
        ffi = self._ffi
        cfg = ffi.new("msv_nav_config *")
        _copy_cdata(ffi.typeof("msv_nav_config"), nav.cdata.cfg, cfg)
        reply = self.target.request(NAV_INIT, bytes(ffi.buffer(cfg)))
        self.nav_init = self.target.measure(reply)
        self._check(self.nav_init.status, "Navigator init on the target")
        self.sizeof_nav = int(struct.unpack_from("<I", reply, MEASURE_BYTES)[0])
        self._nav = nav
        self._meas = ffi.new("msv_nav_meas *")

    def _navstep(self, nav: Navigator, meas: Any, ref: tuple[npt.ArrayLike, ...],
                 flags: int, rejoin_limit: float = 0.0,
                 ) -> tuple[Any, Any, NavOutput, tuple[Measure, ...]]:  # fmt: skip
        self._nav_ready(nav)
        ffi = self._ffi
        host_meas = nav._load(meas)  # the host layout, filled and checked as Navigator.step
        _copy_cdata(ffi.typeof("msv_nav_meas"), host_meas, self._meas)
        payload = struct.pack("<If", flags, float(rejoin_limit)) + bytes(ffi.buffer(self._meas))
        for name, value in zip(("eta_r", "eta_dot_r", "eta_ddot_r"), ref, strict=True):
            payload += self._reals(value, 6, name)
        reply = self.target.request(NAVSTEP, payload)
        tm = self.target.measure
        pair, mnav, mctrl = tm(reply), tm(reply, MEASURE_BYTES), tm(reply, 2 * MEASURE_BYTES)
        _, replay_samples, k = struct.unpack_from("<III", reply, 3 * MEASURE_BYTES)
        off = 4 * MEASURE_BYTES
        nav_off = off + ffi.sizeof("msv_ctrl_output")
        align = ffi.alignof("msv_nav_out")
        nav_off = (nav_off + align - 1) // align * align
        if len(reply) != nav_off + ffi.sizeof("msv_nav_out"):
            raise PilError(f"NAVSTEP reply of {len(reply)} bytes, expected "
                           f"{nav_off + ffi.sizeof('msv_nav_out')}")  # fmt: skip
        # copies (a cast of a temporary buffer would not keep its bytes alive)
        out = ffi.new("msv_ctrl_output *")
        ffi.memmove(out, reply[off:], ffi.sizeof("msv_ctrl_output"))
        o = ffi.new("msv_nav_out *")
        ffi.memmove(o, reply[nav_off:], ffi.sizeof("msv_nav_out"))
        nout = NavOutput(
            eta=self._get(o.eta, 6), nu=self._get(o.nu, 6), pos_std=self._get(o.pos_std, 3),
            vel_std=self._get(o.vel_std, 3), depth_bias=float(o.depth_bias),
            health=int(o.health), mode=int(o.mode),
        )  # fmt: skip
        # the reference instance: the host's navigator on the same measurements (its
        # counters are the run's meta["navigator"]; its estimate is compared)
        try:
            href = nav.step(meas)
            self.nav_host_diff.append(float(np.abs(href.eta - nout.eta).max()))
        except ControllerError:
            self.nav_host_diff.append(float("nan"))
        if int(k) != int(nav.cdata.k):
            raise PilError(f"the target's navigator is at sample {k}, the host's at "
                           f"{int(nav.cdata.k)}")  # fmt: skip
        return out, reply, nout, (pair, mnav, mctrl, replay_samples)

    def step_nav(
        self,
        nav: Navigator,
        meas: Any,
        eta_r: npt.ArrayLike,
        eta_dot_r: npt.ArrayLike,
        eta_ddot_r: npt.ArrayLike,
        rejoin_limit: float = 0.0,
    ) -> tuple[StepOutput, NavOutput]:
        """One sample with the navigator on the target (see
        :meth:`msvctl.Controller.step_nav`): NAVSTEP runs ``msv_nav_step``, then
        ``msv_nav_ctrl_input`` and ``msv_ctrl_step`` on the estimate (``msv_ctrl_skip`` and
        the safe output when the navigator is invalid), each call measured. The first call
        configures the target's navigator from ``nav``'s C configuration (NAV_INIT); ``nav``
        itself, the reference instance, steps on the same measurements on the host.

        Raises:
            ControllerError: any error status (MSV_E_NAV included): ``err.output`` holds
                the safe output and ``err.nav_output`` the navigator's output.
            ValueError: the navigator is of another precision. PilError: protocol failure.
        """
        out, _, nout, (pair, mnav, mctrl, rs) = self._navstep(
            nav, meas, (eta_r, eta_dot_r, eta_ddot_r), 0, rejoin_limit)
        res = self._output(out, pair.status)
        self.nav_steps.append((pair.status, pair.instructions, pair.stack, mnav.instructions,
                               mnav.stack, mctrl.instructions, mctrl.stack,
                               res.alloc_iterations, res.sat_mask, int(rs), nout.mode,
                               0))  # fmt: skip
        if pair.status != 0:
            try:
                self._check(pair.status, f"{self.kind} step on the navigator "
                                         f"({nout.mode_name}) on the target")  # fmt: skip
            except ControllerError as err:
                err.output = res  # type: ignore[attr-defined]
                err.nav_output = nout  # type: ignore[attr-defined]
                raise
        return res, nout

    def step_nav_alone(self, nav: Navigator, meas: Any) -> NavOutput:
        """The navigator alone on the target (NAVSTEP with NAVSTEP_NAV_ONLY: a pre-roll,
        the controller not stepped), as :meth:`Navigator.step` on the host; ``nav`` steps
        too. Logged in :attr:`nav_steps` with the last field 1.

        Raises:
            ControllerError: the navigator's error status (NULL, not initialised, corrupted).
        """
        zero = np.zeros(6)
        _, _, nout, (pair, mnav, _, rs) = self._navstep(nav, meas, (zero, zero, zero),
                                                        NAVSTEP_NAV_ONLY)  # fmt: skip
        self.nav_steps.append((mnav.status, pair.instructions, pair.stack, mnav.instructions,
                               mnav.stack, 0, 0, 0, 0, int(rs), nout.mode, 1))  # fmt: skip
        self._check(mnav.status, "nav_step on the target")
        return nout

    def _get(self, arr: Any, n: int) -> npt.NDArray[np.float64]:
        raw = np.frombuffer(self._ffi.buffer(arr), dtype=self._dtype, count=n)
        return raw.astype(np.float64)

    def _output(self, o: Any, status: int) -> StepOutput:
        n = self.n_thrusters
        return StepOutput(
            thrust=self._get(o.thrust, n),
            tau=self._get(o.tau_cmd, 6),
            tau_achieved=self._get(o.tau_achieved, 6),
            w_hat=self._get(o.w_hat, 6),
            sat_mask=int(o.sat_mask),
            axis_limited=int(o.axis_limited),
            status=int(status),
            eta_used=self._get(o.eta_used, 6),
            nu_used=self._get(o.nu_used, 6),
            alloc_iterations=int(o.alloc_iterations),
            alloc_capped=bool(o.alloc_capped),
        )

    def set_faults(self, failed: npt.ArrayLike) -> int:
        """Mark thrusters as failed on the target (and on the host twin that
        :meth:`lost` reads); returns the DOF lost.

        Raises:
            PilError: target and host disagree on the DOF lost.
            ControllerError: ``MSV_E_NO_THRUST`` when every thruster is failed, as
                :meth:`msvctl.Controller.set_faults` (the mask applied on both, checked).
        """
        from msvctl.control.allocation import fault_mask

        mask = fault_mask(failed, self.n_thrusters)
        reply = self.target.request(SET_FAULTS, struct.pack("<I", mask))
        status = self.target.measure(reply).status
        no_thrust = int(self._be.lib.MSV_E_NO_THRUST)
        if status != no_thrust:
            self._check(status, "set_faults on the target")
        lost = int(struct.unpack_from("<I", reply, MEASURE_BYTES)[0])
        try:
            host = self._host.set_faults(failed)
        except ControllerError as err:
            if err.status != no_thrust:
                raise
            host = 6
        if host != lost:
            raise PilError(f"set_faults: the target lost {lost} DOF, the host build {host}")
        self._check(status, "set_faults on the target")  # MSV_E_NO_THRUST: applied, raised
        return lost

    def lost(self) -> LostDirections:
        """The wrench directions lost to the fault set (from the host twin, whose lost DOF
        :meth:`set_faults` checked against the target's)."""
        return self._host.lost()

    def report_applied(self, thrust: npt.ArrayLike) -> None:
        """Tell the target's observer the thrust really applied over the last step."""
        given = np.asarray(thrust, dtype=np.float64)
        if given.shape != (self.n_thrusters,):
            raise ValueError(f"thrust must have shape ({self.n_thrusters},), got {given.shape}")
        t = np.zeros(self.target.info.max_thrusters)
        t[: self.n_thrusters] = given
        reply = self.target.request(REPORT_APPLIED, t.astype(self._dtype).tobytes())
        self._check(self.target.measure(reply).status, "report_applied on the target")

    def skip(self) -> None:
        """No sample this period (see :meth:`msvctl.Controller.skip`)."""
        self._check(self.target.measure(self.target.request(SKIP)).status, "skip on the target")

    def reset(self) -> None:
        """Clear observer, integral, pre-filters and counters on the target."""
        self._check(self.target.measure(self.target.request(RESET)).status, "reset on the target")

    def alloc(self, tau: npt.ArrayLike) -> tuple[Measure, npt.NDArray[np.float64], int]:
        """``msv_alloc_run`` of the controller's allocator on the target (no rate limit):
        its measurement, the thrust and the active-set iterations."""
        reply = self.target.request(ALLOC, self._reals(tau, 6, "tau"))
        m = self.target.measure(reply)
        ffi = self._ffi
        out = ffi.cast("msv_alloc_out *", ffi.from_buffer(reply[MEASURE_BYTES:]))
        return m, self._get(out.thrust, self.n_thrusters), int(out.iterations)

    def meta(self) -> dict[str, Any]:
        """The logged measurements as arrays, for :attr:`SimResult.meta`."""
        info = self.target.info
        if self.nav_steps:
            return self._nav_meta()
        s = np.asarray(self.steps, dtype=np.int64).reshape(-1, 7)
        return {
            "target": f"{info.cpu}, QEMU {info.machine}, -icount shift=0",
            "target_instructions": s[:, 1].copy(),
            "target_stack": s[:, 2].copy(),
            "target_alloc_instructions": s[:, 3].copy() if self.time_alloc else None,
            "target_alloc_stack": s[:, 4].copy() if self.time_alloc else None,
            "target_alloc_iterations": s[:, 5].copy(),
            "target_init_instructions": self.init.instructions,
            "target_init_stack": self.init.stack,
            "target_sizeof_ctrl": int(self.sizeof_ctrl),
            "target_status": s[:, 0].copy(),
        }


    def nav_figures(self) -> dict[str, npt.NDArray[np.int64]]:
        """The NAVSTEP log as arrays (the control samples, pre-roll left out): ``status``,
        ``instructions`` and ``stack`` of the pair, ``nav_instructions``, ``nav_stack``,
        ``ctrl_instructions``, ``ctrl_stack``, ``alloc_iterations``, ``sat_mask``,
        ``replayed`` (history samples the navigator replayed in the step), ``mode``."""
        every = np.asarray(self.nav_steps, dtype=np.int64).reshape(-1, 12)
        control = every[:, 11] == 0
        replayed = np.diff(every[:, 9], prepend=0)[control]
        a = every[control]
        names = ("status", "instructions", "stack", "nav_instructions", "nav_stack",
                 "ctrl_instructions", "ctrl_stack", "alloc_iterations", "sat_mask")  # fmt: skip
        out = {n: a[:, i].copy() for i, n in enumerate(names)}
        out["replayed"] = replayed
        out["mode"] = a[:, 10].copy()
        return out

    def _nav_meta(self) -> dict[str, Any]:
        f = self.nav_figures()
        info = self.target.info
        assert self.nav_init is not None
        return {
            "target": f"{info.cpu}, QEMU {info.machine}, -icount shift=0",
            # a sample's figures: the navigator and the controller together (NAVSTEP)
            "target_instructions": f["instructions"],
            "target_stack": f["stack"],
            "target_alloc_instructions": None,
            "target_alloc_stack": None,
            "target_alloc_iterations": f["alloc_iterations"],
            "target_init_instructions": self.init.instructions,
            "target_init_stack": self.init.stack,
            "target_sizeof_ctrl": int(self.sizeof_ctrl),
            "target_status": f["status"],
            "target_nav_instructions": f["nav_instructions"],
            "target_nav_stack": f["nav_stack"],
            "target_ctrl_instructions": f["ctrl_instructions"],
            "target_ctrl_stack": f["ctrl_stack"],
            "target_nav_replayed": f["replayed"],
            "target_nav_mode": f["mode"],
            "target_nav_init_instructions": self.nav_init.instructions,
            "target_nav_init_stack": self.nav_init.stack,
            "target_sizeof_nav": int(self.sizeof_nav),
            "target_nav_host_diff": float(np.nanmax(self.nav_host_diff)),
        }


def drive_far_from_reference(
    c: PilController,
    scenario: Any,
    n_steps: int,
    rng: np.random.Generator,
    faults: tuple[int, Sequence[int]] | None = None,
) -> npt.NDArray[np.int64]:
    """Step ``c`` ``n_steps`` times at states far from ``scenario``'s reference on every axis
    (pose off by up to 20 m in position, 1 rad in roll and pitch, 2.5 rad in yaw, velocity
    by 0.5 m/s: a wrench beyond the thrusters, so allocations saturate), drawn from
    ``rng``; with ``faults = (k,
    thrusters)`` those thrusters are marked failed before step k. A step the controller
    refuses is logged like the others. Returns :attr:`PilController.steps` as an array.
    """
    ref = scenario.reference()
    t = np.arange(n_steps) * scenario.dt
    eta_r, eta_dot_r, eta_ddot_r = ref.evaluate(t)
    _, nu = scenario.initial_state(ref)
    for k in range(n_steps):
        if faults is not None and k == faults[0]:
            c.set_faults(list(faults[1]))
        e = eta_r[k] + rng.uniform(-5, 5, 6) * np.array([4, 4, 4, 0.2, 0.2, 0.5])
        v = nu + rng.uniform(-0.5, 0.5, 6)
        try:
            c.step(e, v, eta_r[k], eta_dot_r[k], eta_ddot_r[k])
        except ControllerError:
            pass
    return np.asarray(c.steps, dtype=np.int64)


def simulate_pil(
    scenario: Any,
    controller: str = "dob-mpc",
    *,
    seed: int | None = None,
    precision: Precision = "float",
    build_dir: str | Path | None = None,
    time_alloc: bool = True,
    progress: Callable[[float], None] | None = None,
    timeout: float = 60.0,
) -> Any:
    """:func:`msvctl.simulate` with the controller on the emulated Cortex-M4F.

    The firmware is built (or reused) for the scenario's thruster count; QEMU runs for the
    length of the simulation. The result is a :class:`msvctl.sim.loop.SimResult` whose
    ``meta`` holds, besides the usual entries, per step: ``target_instructions`` (N,),
    ``target_stack`` (N,) bytes, ``target_alloc_instructions`` / ``target_alloc_stack``
    (N,) the allocator alone on the same wrench (with ``time_alloc``),
    ``target_alloc_iterations`` (N,) the step's active-set iterations, and
    ``target_status``; and ``target_init_instructions``, ``target_init_stack``,
    ``target_sizeof_ctrl``, ``target``. A scenario with ``[navigator]`` runs the navigator
    on the target too (:meth:`PilController.step_nav`, the firmware's NAVSTEP): then
    ``target_instructions`` and ``target_stack`` are the sample's (navigator and controller
    together: the sum of the instructions, the larger stack), ``target_nav_*`` and
    ``target_ctrl_*`` each call's, ``target_nav_replayed`` the history samples replayed,
    ``target_sizeof_nav`` sizeof(msv_nav), and no allocator timing.

    Raises:
        ToolchainError: a tool is missing. PilError: build, QEMU or protocol failure.
        SimulationError: the plant diverged (as in :func:`msvctl.simulate`).
    """
    from msvctl.scenario.scenario import Scenario, load_scenario
    from msvctl.sim.loop import simulate

    sc = scenario if isinstance(scenario, Scenario) else load_scenario(scenario)
    if controller not in KINDS:
        raise ValueError(f"controller must be one of {sorted(KINDS)}, not {controller!r}")
    tools = find_tools()
    n = sc.nominal_vehicle().n_thrusters
    elf = build_firmware(n, precision, build_dir=build_dir, tools=tools)
    made: list[PilController] = []
    with PilTarget(elf, n, precision, qemu=tools.qemu, timeout=timeout) as target:

        def on_target(host: Controller) -> PilController:
            made.append(PilController(host, target, time_alloc=time_alloc))
            return made[-1]

        res = simulate(sc, controller, seed=seed, precision=precision, progress=progress,
                       make_controller=on_target)  # fmt: skip
    res.meta.update(made[0].meta())
    res.meta["precision"] = precision
    return res


def run_controllers_pil(
    scenario: Any,
    controllers: Sequence[str] = tuple(KINDS),
    progress: Callable[[str, float], None] | None = None,
    seed: int | None = None,
    build_dir: str | Path | None = None,
) -> dict[str, Any]:
    """:func:`simulate_pil` once per controller kind (``progress(kind, fraction)``)."""
    results: dict[str, Any] = {}
    for kind in controllers:
        cb = None
        if progress is not None:
            def cb(fraction: float, _k: str = kind) -> None:
                progress(_k, fraction)
        results[kind] = simulate_pil(scenario, kind, seed=seed, progress=cb, build_dir=build_dir)
    return results


def target_summary(res: Any) -> dict[str, float]:
    """Median and max instructions per step (all steps, and those with a saturated
    thruster), the worst stack of step and init, and sizeof(msv_ctrl), from a PIL result."""
    m = res.meta
    ins = np.asarray(m["target_instructions"], dtype=np.int64)
    sat = np.asarray(res.sat_mask) != 0
    out: dict[str, float] = {
        "steps": float(ins.size),
        "median": float(np.median(ins)),
        "max": float(ins.max()),
        "saturated_steps": float(sat.sum()),
        "stack_step": float(np.max(m["target_stack"])),
        "stack_init": float(m["target_init_stack"]),
        "init_instructions": float(m["target_init_instructions"]),
        "sizeof_ctrl": float(m["target_sizeof_ctrl"]),
    }
    free = ins[~sat]
    if free.size:
        out["free_median"], out["free_max"] = float(np.median(free)), float(free.max())
    if sat.any():
        out["sat_median"], out["sat_max"] = float(np.median(ins[sat])), float(ins[sat].max())
    alloc = m.get("target_alloc_instructions")
    if alloc is not None:
        a = np.asarray(alloc, dtype=np.int64)
        out["alloc_median"] = float(np.median(a))
        out["alloc_max"] = float(a.max())
        if sat.any():
            out["alloc_sat_median"] = float(np.median(a[sat]))
            out["alloc_sat_max"] = float(a[sat].max())
    return out


def report_target(res: Any, outdir: str | Path) -> str:
    """Write ``target_<controller>.csv`` (per step: t, status, instructions, stack bytes,
    the allocator's instructions and stack, sat_mask) into ``outdir``; return a one-line
    summary of the target's figures."""
    out = Path(outdir)
    out.mkdir(parents=True, exist_ok=True)
    m = res.meta
    n = len(m["target_instructions"])
    none = np.full(n, -1, dtype=np.int64)
    alloc = m.get("target_alloc_instructions")
    alloc_stack = m.get("target_alloc_stack")
    cols = np.column_stack([
        res.t_steps, m["target_status"], m["target_instructions"], m["target_stack"],
        none if alloc is None else alloc, none if alloc_stack is None else alloc_stack,
        res.sat_mask,
    ])  # fmt: skip
    path = out / f"target_{res.controller}.csv"
    np.savetxt(path, cols, delimiter=",", fmt=["%.2f", "%d", "%d", "%d", "%d", "%d", "%d"],
               header="t,status,instructions,stack,alloc_instructions,alloc_stack,sat_mask",
               comments="")  # fmt: skip
    s = target_summary(res)
    nav = "target_nav_instructions" in m
    what = "per sample, navigator and controller," if nav else "per step"
    text = (f"{res.controller} on {m['target']}: instructions {what} median "
            f"{s['median']:.0f}, max {s['max']:.0f}")
    if "sat_median" in s:
        text += (f" (saturated steps: {s['saturated_steps']:.0f}, median {s['sat_median']:.0f}, "
                 f"max {s['sat_max']:.0f})")
    text += (f"; stack step {s['stack_step']:.0f} B, init {s['stack_init']:.0f} B; "
             f"sizeof(msv_ctrl) {s['sizeof_ctrl']:.0f} B")
    if nav:
        text += f", sizeof(msv_nav) {m['target_sizeof_nav']} B"
    text += f"; per step: {path}"
    return text
