"""msvctl: robust 6-DOF control (NDOB + explicit nonlinear MPC) for underwater vehicles.

The onboard controller is a fixed-size C99 library; this package binds the same C code
(cffi) to simulate the vehicle in the loop, reproduce the letter's results and test the
controller. See README.md for the equations and the fixes to the letter.
"""

from __future__ import annotations

from importlib import import_module
from typing import Any

from msvctl import model
from msvctl.allocation import Allocator
from msvctl.controller import KINDS, Controller, StepOutput, mpc_gains
from msvctl.errors import ConfigError, ControllerError, MsvError
from msvctl.plant import Plant
from msvctl.vehicle import Vehicle, list_vehicles, load_vehicle


def _version() -> str:
    from msvctl._core import backend

    be = backend("double")
    return str(be.ffi.string(be.lib.msv_version()).decode())


#: The C library's version (MSV_VERSION_* in include/msvctl/types.h, the one source of it).
__version__ = _version()

__all__ = [
    "KINDS",
    "Allocator",
    "ConfigError",
    "Controller",
    "ControllerError",
    "MsvError",
    "Plant",
    "StepOutput",
    "Vehicle",
    "__version__",
    "campaign",
    "list_vehicles",
    "load_run",
    "load_scenario",
    "load_vehicle",
    "model",
    "mpc_gains",
    "simulate",
]

# Ground-side modules load on first use, so that the core API imports fast.
_LAZY: dict[str, tuple[str, str | None]] = {
    "load_scenario": ("msvctl.scenario", "load_scenario"),
    "list_scenarios": ("msvctl.scenario", "list_scenarios"),
    "Scenario": ("msvctl.scenario", "Scenario"),
    "simulate": ("msvctl.sim", "simulate"),
    "SimResult": ("msvctl.sim", "SimResult"),
    # the module, callable: msvctl.campaign(...) is msvctl.campaign.campaign(...)
    "campaign": ("msvctl.campaign", None),
    "load_run": ("msvctl.sim", "load_run"),
}


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        mod, attr = _LAZY[name]
        module = import_module(mod)
        return module if attr is None else getattr(module, attr)
    raise AttributeError(f"module 'msvctl' has no attribute {name!r}")
