"""The vehicle and its rigid-body model: what the controller is designed on and the plant is.

- :mod:`msvctl.model.vehicle`: the vehicle description (``vehicles/*.toml``) and its C struct;
- :mod:`msvctl.model.dynamics`: the 6-DOF model of letter eq. (1), evaluated by the C library;
- :mod:`msvctl.model.plant`: the simulated vehicle (RK4 of the true model).

``msvctl.model`` itself offers the functions of :mod:`msvctl.model.dynamics`
(``msvctl.model.mass_matrix(...)``, ``msvctl.model.J(...)``, ...), as it always has.
"""

from __future__ import annotations

from msvctl.model import dynamics
from msvctl.model.dynamics import *  # noqa: F403  (the names of dynamics.__all__)

__all__ = list(dynamics.__all__)
