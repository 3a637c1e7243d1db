"""The onboard navigator over the C core (``msv_nav``, include/msvctl/nav.h).

One :class:`Navigator` per vehicle: at every control sample :meth:`Navigator.step` takes the
sample's measurements (a mapping with the fields of the C struct ``msv_nav_meas``, as
:mod:`msvctl.scenario.nav_sensors` delivers them) and returns the estimate with its
uncertainty, health word and mode (:class:`NavOutput`). :meth:`Controller.step_nav
<msvctl.control.controller.Controller.step_nav>` runs the navigator and the controller on
its estimate in one C call (``msv_navctl_step``, include/msvctl/navctl.h). Settings left out
take the C defaults (``msv_nav_config_default``), so they have one home; docs/navigation.md
has the filter's equations.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from msvctl._core import Backend, FloatArray, Precision, backend, check, get, put
from msvctl.scenario.defaults import NAV_SETTINGS, nav_config_struct, navigator_defaults

__all__ = [
    "HEALTH_BITS",
    "MEAS_FIELDS",
    "MODES",
    "NAV_SETTINGS",
    "NavOutput",
    "Navigator",
    "navigator_defaults",
]

#: Navigator modes by their C value (``msv_nav_mode``).
MODES = {0: "ok", 1: "degraded", 2: "invalid"}

#: Health-word bits (``MSV_NAV_H_*``) by name.
HEALTH_BITS = {
    "fix_stale": 0x01,
    "dvl_stale": 0x02,
    "depth_stale": 0x04,
    "ahrs_stale": 0x08,
    "fix_rejected": 0x10,
    "fix_frozen": 0x20,
    "dvl_frozen": 0x40,
    "too_old": 0x80,
    "no_init": 0x100,
    "fix_reset": 0x200,
    "dvl_rejected": 0x400,
    "dvl_reset": 0x800,
    "input": 0x1000,
    "depth_frozen": 0x2000,
    "ahrs_frozen": 0x4000,
}

#: Fields of ``msv_nav_meas``: name -> number of values (0: a flag, unsigned char).
MEAS_FIELDS: dict[str, int] = {
    "fix_valid": 0,
    "dvl_valid": 0,
    "depth_valid": 0,
    "ahrs_valid": 0,
    "accel_valid": 0,
    "fix": 3,
    "fix_age": 1,
    "fix_range": 1,
    "dvl": 3,
    "dvl_age": 1,
    "depth": 1,
    "depth_age": 1,
    "att": 3,
    "rates": 3,
    "ahrs_age": 1,
    "accel": 3,
}

#: The navigator's counters (``msv_nav``), in the order of :attr:`Navigator.counters`.
COUNTERS = (
    "fix_fused", "fix_rejected", "fix_stale", "fix_too_old", "fix_forced",
    "dvl_fused", "dvl_rejected", "dvl_stale", "dvl_too_old", "dvl_forced",
    "depth_fused", "depth_rejected", "depth_stale", "depth_too_old",
    "ahrs_rejected", "ahrs_stale", "accel_rejected", "replays", "replay_samples",
)  # fmt: skip


@dataclass(frozen=True)
class NavOutput:
    """The navigator's output at one sample (arrays float64)."""

    eta: FloatArray  #: (6,) estimated NED pose
    nu: FloatArray  #: (6,) estimated body velocity
    pos_std: FloatArray  #: (3,) 1-sigma position uncertainty, m (1e6: not initialised)
    vel_std: FloatArray  #: (3,) 1-sigma NED velocity uncertainty, m/s
    depth_bias: float  #: estimated depth-sensor bias, m
    health: int  #: MSV_NAV_H_* bits (:data:`HEALTH_BITS`)
    mode: int  #: 0 ok, 1 degraded, 2 invalid (:data:`MODES`)

    @property
    def mode_name(self) -> str:
        """``"ok"``, ``"degraded"`` or ``"invalid"``."""
        return MODES.get(self.mode, f"mode {self.mode}")

    @property
    def flags(self) -> list[str]:
        """The names of the health bits set."""
        return [name for name, bit in HEALTH_BITS.items() if self.health & bit]


class Navigator:
    """One onboard navigator (caller-owned C struct ``msv_nav``).

    Args:
        dt: control sample time, s (default: the C default, 0.05).
        precision: "double" or "float" (the C build).
        **settings: any of :data:`NAV_SETTINGS` (docs/navigation.md, "Settings"); the
            others take the C defaults.

    Raises:
        ControllerError: the C init refused the configuration (MSV_E_PARAM, MSV_E_DT,
            MSV_E_NONFINITE; the message names the status).
        ValueError: an unknown setting, or one of the wrong shape.
    """

    def __init__(self, dt: float | None = None, precision: Precision = "double",
                 **settings: Any) -> None:  # fmt: skip
        self._be = be = backend(precision)
        cfg = nav_config_struct(be, dt, settings)
        self._n = be.ffi.new("msv_nav *")
        check(be, be.lib.msv_nav_init(self._n, cfg), "nav_init")
        self._m = be.ffi.new("msv_nav_meas *")
        self._o = be.ffi.new("msv_nav_out *")
        self.dt = float(cfg.dt)
        self.precision: Precision = precision

    @property
    def backend(self) -> Backend:
        """The compiled module in use."""
        return self._be

    @property
    def cdata(self) -> Any:
        """The underlying ``msv_nav *``."""
        return self._n

    def _load(self, meas: Mapping[str, Any]) -> Any:
        """Fill the C measurement struct from ``meas`` (missing fields: 0, not given)."""
        be, m = self._be, self._m
        be.ffi.memmove(m, b"\0" * be.ffi.sizeof("msv_nav_meas"), be.ffi.sizeof("msv_nav_meas"))
        for name, value in meas.items():
            n = MEAS_FIELDS.get(name)
            if n is None:
                raise ValueError(f"unknown measurement field {name!r}")
            if n == 0:
                setattr(m, name, int(value))
            elif n == 3:
                put(be, getattr(m, name), np.asarray(value, dtype=np.float64).reshape(3))
            else:
                setattr(m, name, float(value))
        return m

    def _output(self) -> NavOutput:
        be, o = self._be, self._o
        return NavOutput(
            eta=get(be, o.eta, (6,)), nu=get(be, o.nu, (6,)), pos_std=get(be, o.pos_std, (3,)),
            vel_std=get(be, o.vel_std, (3,)), depth_bias=float(o.depth_bias),
            health=int(o.health), mode=int(o.mode),
        )  # fmt: skip

    def step(self, meas: Mapping[str, Any]) -> NavOutput:
        """One control sample: predict to it, fuse ``meas`` (replaying when delayed).

        ``meas`` has fields of ``msv_nav_meas`` (:data:`MEAS_FIELDS`); a field left out is
        0 (a sensor not given). A bad measurement is that sensor's rejection (counted,
        flagged ``input``), never an exception.
        """
        be = self._be
        check(be, be.lib.msv_nav_step(self._n, self._load(meas), self._o), "nav_step")
        return self._output()

    def reset(self) -> None:
        """Back to no position, history cleared, counters 0 (configuration kept)."""
        check(self._be, self._be.lib.msv_nav_reset(self._n), "nav_reset")

    @property
    def counters(self) -> dict[str, int]:
        """Fused, rejected, stale, too-old and forced counts per sensor, and replays."""
        return {name: int(getattr(self._n, name)) for name in COUNTERS}

    def state_bytes(self) -> bytes:
        """A copy of the navigator's whole C state."""
        return bytes(self._be.ffi.buffer(self._n))
