"""The controller interface: what the closed loop calls on a controller, defined once.

:class:`ControllerLike` is the type of every controller the software-in-the-loop drives
(:func:`msvctl.sim.loop.simulate`): the C controllers (:class:`msvctl.Controller`, the
reference implementation, which has it structurally), the online NMPC peers
(:class:`msvctl.control.nmpc.NmpcController`), the controller on a target
(:class:`msvctl.target.pil.PilController`) and the bench's timing proxy
(:class:`msvctl.studies.bench._Timed`). The last three declare it as their base.
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy.typing as npt

from msvctl.control.allocation import LostDirections
from msvctl.control.controller import StepOutput

__all__ = ["ControllerLike"]


@runtime_checkable
class ControllerLike(Protocol):
    """A controller as the closed loop uses it (``isinstance`` checks the methods only)."""

    def step(
        self,
        eta: npt.ArrayLike,
        nu: npt.ArrayLike,
        eta_r: npt.ArrayLike,
        eta_dot_r: npt.ArrayLike,
        eta_ddot_r: npt.ArrayLike,
    ) -> StepOutput:
        """One control step from the measured pose ``eta`` and velocity ``nu`` (6 each) and
        the reference with its first two derivatives (6 each).

        Raises:
            ControllerError: the step refused its input (e.g. MSV_E_NONFINITE); the safe
                output, which the loop then applies, is zero thrust.
        """
        ...

    def set_faults(self, failed: npt.ArrayLike) -> int:
        """Mark thrusters as failed (a bool per thruster, or their indices); returns the
        degrees of freedom lost."""
        ...

    def lost(self) -> LostDirections:
        """The wrench directions the current fault set makes unreachable."""
        ...

    def report_applied(self, thrust: npt.ArrayLike) -> None:
        """Tell the observer the thrust really applied over the last step."""
        ...
