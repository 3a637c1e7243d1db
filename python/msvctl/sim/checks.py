"""Whether a run lost the vehicle, by its scenario's ``[checks]`` table.

Below the studies that report it (:mod:`msvctl.studies.report`, the command line), beside
the metrics it reads.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from msvctl.scenario.scenario import Checks
from msvctl.sim.loop import SimResult

__all__ = ["lost_vehicle"]


def lost_vehicle(
    res: SimResult, checks: Checks, metrics: Mapping[str, Any] | None = None
) -> str | None:
    """Why ``res`` lost the vehicle by ``checks`` (``[checks]`` of its scenario), else None.

    Over the samples after ``res.settle_time``: the position error RMS (norm of x y z)
    above ``checks.position_rms``, or a thruster at its limit in more than
    ``checks.saturation_fraction`` of the samples (the commanded wrench mostly not
    delivered). The text names both figures and the keys that set the thresholds.
    ``metrics``: ``res.metrics()`` if the caller has it already (campaigns), else computed.
    """
    m = res.metrics() if metrics is None else metrics
    why = []
    pos = float(m["position_error_rms"])
    if pos > checks.position_rms:
        why.append(
            f"position error RMS {pos:.3g} m > {checks.position_rms:g} m (checks.position_rms)"
        )
    sat = float(m.get("saturation_fraction", 0.0))
    if sat > checks.saturation_fraction:
        why.append(
            f"a thruster at its limit in {100.0 * sat:.0f} % of the samples > "
            f"{100.0 * checks.saturation_fraction:g} % (checks.saturation_fraction)"
        )
    if not why:
        return None
    return f"{res.controller} lost the vehicle on {res.scenario}: " + "; ".join(why)
