"""Every controller kind, built from a scenario: the C kinds and those written in Python.

:func:`controller_for` is what the closed loop (:mod:`msvctl.sim.loop`), the studies and
the tools call; :data:`PYTHON_KINDS` is the registry of the controllers written in Python.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from msvctl.control.configure import c_controller_for
from msvctl.control.interface import ControllerLike

if TYPE_CHECKING:
    from msvctl._core import Precision
    from msvctl.model.vehicle import Vehicle
    from msvctl.scenario.scenario import Scenario

__all__ = ["PYTHON_KINDS", "controller_for"]

#: Controllers written in Python (run by the Python loop), by kind: "module:factory", the
#: factory called as ``factory(scenario, kind, vehicle, precision)`` and returning a
#: :class:`~msvctl.control.interface.ControllerLike`. Imported on first use (optional
#: dependencies).
PYTHON_KINDS: dict[str, str] = {
    "nmpc": "msvctl.control.nmpc:make_nmpc",
    "dob-nmpc": "msvctl.control.nmpc:make_nmpc",
}


def controller_for(
    sc: Scenario, kind: str, vehicle: Vehicle | None = None, precision: Precision = "double"
) -> ControllerLike:
    """The controller of ``kind`` configured from the scenario's [controller] and
    [allocation] tables: a :class:`msvctl.Controller` for the C kinds
    (:func:`~msvctl.control.configure.c_controller_for`), else built by the factory of
    :data:`PYTHON_KINDS`."""
    if kind in PYTHON_KINDS:
        module, name = PYTHON_KINDS[kind].split(":")
        factory: Any = getattr(importlib.import_module(module), name)
        return factory(sc, kind, vehicle, precision)  # type: ignore[no-any-return]
    return c_controller_for(sc, kind, vehicle, precision)
