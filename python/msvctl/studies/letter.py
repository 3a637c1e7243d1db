"""Published reference values from the letter that msvctl implements.

These are the letter's printed results, kept here as data to compare against; they are
not parameters of anything (the scenario files hold those).

Source: the letter "Robust Control of Manned Submersible Vehicle With Nonlinear MPC and
Disturbance Observer" (JIAOLONG 7000 m manned submersible), section "Simulation tests",
Table 1 "The RMS of Tracking Error". Positions in m, angles in rad, 100 s spiral run.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "AXES",
    "AXIS_LABELS",
    "CITATION",
    "CONTROLLER_LABELS",
    "TABLE1",
    "UNITS",
    "table1",
]

#: Full citation of the values below.
CITATION = (
    'Letter "Robust Control of Manned Submersible Vehicle With Nonlinear MPC and '
    'Disturbance Observer", section "Simulation tests", Table 1 "The RMS of Tracking Error"'
)

#: Row names of Table 1, in eta order [x y z phi theta psi].
AXES: tuple[str, ...] = ("e_x", "e_y", "e_z", "e_phi", "e_theta", "e_psi")

#: Human-readable row labels (for figures and Markdown).
AXIS_LABELS: tuple[str, ...] = ("x", "y", "z", "phi", "theta", "psi")

#: Unit of each row.
UNITS: tuple[str, ...] = ("m", "m", "m", "rad", "rad", "rad")

#: The letter's names of the controllers, by msvctl controller kind.
CONTROLLER_LABELS: dict[str, str] = {
    "dob-mpc": "DOB-MPC",
    "i-mpc": "I-MPC",
    "dob-smc": "DOB-SMC",
}

#: Table 1 columns, by controller kind, rows in :data:`AXES` order.
TABLE1: dict[str, tuple[float, float, float, float, float, float]] = {
    "dob-mpc": (0.0097, 0.0126, 0.0214, 0.0154, 0.0301, 0.0303),
    "i-mpc": (0.7396, 0.3916, 0.5654, 0.1981, 0.1209, 0.1350),
    "dob-smc": (0.2736, 0.2359, 0.1114, 0.0347, 0.0421, 0.0736),
}


def table1(controller: str) -> NDArray[np.float64]:
    """The letter's RMS tracking errors (6,) for ``controller`` ("dob-mpc", "i-mpc", "dob-smc").

    Raises:
        KeyError: the letter has no column for ``controller``.
    """
    if controller not in TABLE1:
        raise KeyError(f"the letter's Table 1 has no column {controller!r}; has {list(TABLE1)}")
    return np.array(TABLE1[controller], dtype=np.float64)
