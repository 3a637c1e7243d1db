"""Thin layer over the cffi extension modules: precision choice, struct filling, statuses.

Two extension modules are built from the same C sources: ``_msvctl_d`` (``msv_real`` =
double) and ``_msvctl_f`` (float, ``MSV_USE_FLOAT``). Everything in this module is private;
the public API is in :mod:`msvctl.model`, :mod:`msvctl.control.controller` and
:mod:`msvctl.model.plant`. It imports no other module of the package but the errors: the
vehicle's C struct is filled in :mod:`msvctl.model.vehicle`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
import numpy.typing as npt

from msvctl.errors import ControllerError

Precision = Literal["double", "float"]
FloatArray = npt.NDArray[np.float64]


@dataclass(frozen=True)
class Backend:
    """One compiled precision: its cffi ``ffi``/``lib`` pair and numpy dtype."""

    ffi: Any
    lib: Any
    dtype: type[np.floating[Any]]
    status_names: dict[int, str]

    @property
    def itemsize(self) -> int:
        """Bytes of one ``msv_real``."""
        return int(np.dtype(self.dtype).itemsize)

    def ctrl_config_default(self, cfg: Any) -> int:
        """``msv_ctrl_config_default(cfg)``: in C a macro that passes the caller's
        ``MSV_CTRL_ABI`` (ctrl.h); here the sizes of the structs as cffi sees them, so a
        binding built against other headers gets ``MSV_E_ABI`` (status returned)."""
        abi = self.ffi.sizeof("msv_ctrl_config") | (self.ffi.sizeof("msv_ctrl") << 16)
        version = int(self.lib.MSV_VERSION_MAJOR) * 256 + int(self.lib.MSV_VERSION_MINOR)
        return int(self.lib.msv_ctrl_config_default_abi(cfg, abi, version))


_BACKENDS: dict[str, Backend] = {}


def backend(precision: Precision = "double") -> Backend:
    """The compiled module for ``precision`` ("double" or "float"), loaded once."""
    if precision not in ("double", "float"):
        raise ValueError(f"precision must be 'double' or 'float', not {precision!r}")
    if precision not in _BACKENDS:
        if precision == "double":
            from msvctl import _msvctl_d as mod
        else:
            from msvctl import _msvctl_f as mod
        names = {
            int(getattr(mod.lib, n)): n
            for n in dir(mod.lib)
            if n == "MSV_OK" or n.startswith("MSV_E_")
        }
        dtype = np.float32 if precision == "float" else np.float64
        if bool(mod.lib.msv_real_is_float()) != (precision == "float"):
            raise RuntimeError(f"extension for {precision} was built with the other precision")
        _BACKENDS[precision] = Backend(mod.ffi, mod.lib, dtype, names)
    return _BACKENDS[precision]


def check(be: Backend, status: int, context: str) -> None:
    """Raise :class:`ControllerError` for a non-zero ``msv_status``."""
    if status != 0:
        name = be.status_names.get(int(status), f"status {int(status)}")
        text = be.ffi.string(be.lib.msv_status_str(status)).decode()
        raise ControllerError(int(status), name, f"{context}: {text}")


def vector(x: npt.ArrayLike, n: int, name: str) -> FloatArray:
    """``x`` as a float64 vector of length ``n``, or ValueError naming the argument."""
    a = np.asarray(x, dtype=np.float64)
    if a.shape != (n,):
        raise ValueError(f"{name} must have shape ({n},), got {a.shape}")
    return a


def put(be: Backend, dst: Any, values: npt.ArrayLike) -> None:
    """Copy ``values`` (any shape matching ``dst``'s size) into the C array ``dst``."""
    a = np.ascontiguousarray(values, dtype=be.dtype)
    nbytes = be.ffi.sizeof(dst)
    if a.nbytes > nbytes:
        raise ValueError(f"{a.size} values do not fit a C array of {nbytes // be.itemsize}")
    be.ffi.memmove(dst, be.ffi.from_buffer(a), a.nbytes)


def get(be: Backend, src: Any, shape: tuple[int, ...]) -> FloatArray:
    """A float64 copy of the first ``prod(shape)`` values of the C array ``src``."""
    count = int(np.prod(shape))
    raw = np.frombuffer(be.ffi.buffer(src), dtype=be.dtype, count=count)
    return raw.astype(np.float64).reshape(shape)
