"""Scenarios the tests keep from earlier builds: the letter's direct mode with [sensors]
drop-outs (what ``dropouts`` was before the onboard navigator, issue 21)."""

from __future__ import annotations

import msvctl
from msvctl.scenario.scenario import Scenario, scenario_replace

#: the [sensors] table of the direct-mode ``dropouts``: NaN bursts of the DVL and gyro,
#: random NaN bursts of the DVL and a frozen position fix (explicit and random)
SENSOR_DROPOUTS = {
    "seed": 8,
    "dropouts": [
        {"channels": ["velocity", "angular_rate"], "kind": "nan",
         "windows": [[100.0, 100.5], [300.0, 302.0]]},
        {"channels": ["velocity"], "kind": "nan", "rate": 0.01, "mean_duration": 0.25},
        {"channels": ["position"], "kind": "freeze", "windows": [[200.0, 205.0]],
         "rate": 0.005, "mean_duration": 2.0},
    ],
}  # fmt: skip


def sensor_dropouts(**changes: object) -> Scenario:
    """realistic_dive measured through the direct-mode drop-outs (no navigator)."""
    sc = scenario_replace(msvctl.load_scenario("realistic_dive"), name="sensor_dropouts",
                          sensors=SENSOR_DROPOUTS)  # fmt: skip
    return scenario_replace(sc, **changes) if changes else sc
