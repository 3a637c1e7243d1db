"""msvctl: robust 6-DOF control (NDOB + explicit nonlinear MPC) for underwater vehicles.

The onboard controller is a fixed-size C99 library; this package binds the same C code
(cffi) to simulate the vehicle in the loop, reproduce the letter's results and test the
controller. See docs/design.md for the equations and the fixes to the letter.

The package, by responsibility (its module import graph has no cycle, even through
imports inside functions: tests/test_layout.py):

- ``errors``, ``_core`` (the cffi binding), ``_config`` (TOML tables), ``_version``,
  ``_progress``: what everything stands on;
- ``model/``: the vehicle, its rigid-body model and the simulated plant;
- ``control/``: the controllers (C, NMPC), allocation, the interface the loop drives
  (``control.interface.ControllerLike``) and the factories by kind;
- ``scenario/``: the scenario file and its parts (references, disturbances, sea, sensors);
- ``sim/``: the closed loop (``sim.loop.simulate``), its metrics, checks and theory;
- ``target/``: the controller on a target (PIL); ``studies/``: paper, sea table,
  campaigns, bench, reports and figures; ``cli/``: the command line.
"""

from __future__ import annotations

from importlib import import_module
from typing import Any

from msvctl import model
from msvctl._version import __version__
from msvctl.control.allocation import Allocator
from msvctl.control.controller import KINDS, Controller, StepOutput, mpc_gains
from msvctl.errors import ConfigError, ControllerError, MsvError
from msvctl.model.plant import Plant
from msvctl.model.vehicle import Vehicle, list_vehicles, load_vehicle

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
_LAZY: dict[str, tuple[str, str]] = {
    "load_scenario": ("msvctl.scenario.scenario", "load_scenario"),
    "list_scenarios": ("msvctl.scenario.scenario", "list_scenarios"),
    "Scenario": ("msvctl.scenario.scenario", "Scenario"),
    "simulate": ("msvctl.sim.loop", "simulate"),
    "SimResult": ("msvctl.sim.loop", "SimResult"),
    # the function msvctl.campaign(...); its module's other names (replay, run_row,
    # run_scenario, CampaignResult) are in msvctl.studies.campaign
    "campaign": ("msvctl.studies.campaign", "campaign"),
    "load_run": ("msvctl.sim.loop", "load_run"),
}


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        mod, attr = _LAZY[name]
        return getattr(import_module(mod), attr)
    raise AttributeError(f"module 'msvctl' has no attribute {name!r}")


def __dir__() -> list[str]:
    """The module's names and the lazy ones (``dir(msvctl)`` lists ``simulate`` before its
    first use)."""
    return sorted({*globals(), *_LAZY})
