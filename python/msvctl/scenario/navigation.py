"""The ``[navigator]`` table of a scenario: the onboard navigator's settings (issue 21).

With ``[navigator]`` (and ``[nav_sensors]``, :mod:`msvctl.scenario.nav_sensors`, which it
needs) the SIL loop feeds the navigation sensors to the onboard navigator
(``msv_nav``, include/msvctl/nav.h; docs/navigation.md) and the controller steps on its
estimate (``msv_navctl_step``): a missing or rejected measurement no longer means zero
thrust while the estimate is valid::

    [navigator]
    from_sensors = true   # default: the measurement noise settings from [nav_sensors]
                          #   (below); false: the C defaults and the keys given here
    aid = "reference"     # "reference" (default): the reference's NED acceleration aids
                          #   the prediction (the controller makes the vehicle follow it);
                          #   "none": a white-acceleration model only
    pre_roll = 5.0        # s (>= 0, whole samples; default 5): the navigator runs this long
                          #   before the run starts, the vehicle at rest at its initial
                          #   state, as it would have on its way there (the first fix is
                          #   latency late: without it the first samples have no position)
    rejoin_limit = 1.0    # m (>= 0; default 1, 0 = off): the horizontal reference at most
                          #   this far from the estimate (a bounded pull back to the plan
                          #   after a degraded spell; msv_nav_ctrl_input)
    accel_psd = 1e-3      # any setting of msv_nav_config (docs/navigation.md,
    gate = 3.5            #   "Settings"): given keys win over the derived ones
    degraded_std = 5.0
    invalid_std = 25.0

Settings derived from the sensor suite (``from_sensors``), each only where the sensor is
in the suite: ``fix_std`` and ``fix_range_std`` from ``usbl.std`` and ``usbl.range_std``;
``dvl_std`` and ``dvl_speed_std`` from ``dvl.std`` and ``dvl.speed_std``; ``depth_std``
from ``depth.std``; ``depth_bias_std`` = sqrt(bias^2 + bias_std^2) of ``depth`` (the prior
the filter needs to cover the bias the run draws); the timeouts ``fix_timeout``,
``dvl_timeout``, ``depth_timeout``, ``ahrs_timeout`` = latency + 3 / rate of each sensor
(three samples missed). A std of 0 (an exact sensor) becomes :data:`STD_FLOOR`, since the
filter needs a positive variance. The navigator's ``dt`` is the scenario's.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from msvctl._config import ConfigTable
from msvctl._core import backend
from msvctl.errors import ConfigError
from msvctl.scenario.defaults import NAV_SETTINGS, nav_config_struct
from msvctl.scenario.nav_sensors import NavSensors

__all__ = ["AIDS", "STD_FLOOR", "NavigatorSettings", "parse_navigator"]

#: ``aid`` values: the prediction's acceleration input.
AIDS = ("reference", "none")
#: The std taken for a sensor the suite makes exact (m or m/s).
STD_FLOOR = 1e-4
#: Missed samples after which a sensor counts as stale (``*_timeout`` derived).
MISSED_SAMPLES = 3.0


@dataclass(frozen=True)
class NavigatorSettings:
    """A scenario's ``[navigator]`` table (see the module docstring)."""

    explicit: Mapping[str, Any] = field(default_factory=dict)  #: keys given in the table
    from_sensors: bool = True
    aid: str = "reference"
    pre_roll: float = 5.0  #: s, the navigator's run before the scenario's start
    rejoin_limit: float = 1.0  #: m, the largest horizontal error the law is given (0: off)

    def config(self, sensors: NavSensors | None) -> dict[str, Any]:
        """The navigator's settings (``msv_nav_config`` names, without ``dt``): derived
        from ``sensors`` (when ``from_sensors``), then the explicit keys over them."""
        out: dict[str, Any] = {}
        if self.from_sensors and sensors is not None:
            out.update(derived_settings(sensors))
        out.update(self.explicit)
        return out


def _std(x: float) -> float:
    return max(float(x), STD_FLOOR)


def derived_settings(s: NavSensors) -> dict[str, Any]:
    """The navigator settings a sensor suite gives (see the module docstring)."""
    out: dict[str, Any] = {}
    if s.usbl is not None:
        out["fix_std"] = [_std(v) for v in s.usbl.std]
        out["fix_range_std"] = float(s.usbl.range_std)
        out["fix_timeout"] = s.usbl.latency + MISSED_SAMPLES / s.usbl.rate
    if s.dvl is not None:
        out["dvl_std"] = _std(s.dvl.std)
        out["dvl_speed_std"] = float(s.dvl.speed_std)
        out["dvl_timeout"] = s.dvl.latency + MISSED_SAMPLES / s.dvl.rate
    if s.depth is not None:
        out["depth_std"] = _std(s.depth.std)
        out["depth_bias_std"] = math.hypot(s.depth.bias, s.depth.bias_std)
        out["depth_timeout"] = s.depth.latency + MISSED_SAMPLES / s.depth.rate
    if s.ahrs is not None:
        out["ahrs_timeout"] = s.ahrs.latency + MISSED_SAMPLES / s.ahrs.rate
    return out


def parse_navigator(table: Any, sensors: NavSensors | None, dt: float) -> NavigatorSettings:
    """Validate a ``[navigator]`` table (errors name the field, ``navigator.gate``); the
    settings it makes are checked by the C init once (``msv_nav_init``), so that a table
    that parses also builds a navigator."""
    c = ConfigTable(table, "navigator")
    from_sensors = c.boolean("from_sensors", True)
    aid = c.string("aid", "reference")
    if aid not in AIDS:
        raise ConfigError(c.field("aid"), f"must be one of {', '.join(AIDS)}, got {aid!r}")
    pre_roll = c.number("pre_roll", 5.0, nonnegative=True)
    rejoin_limit = c.number("rejoin_limit", 1.0, nonnegative=True)
    steps = pre_roll / dt
    if abs(steps - round(steps)) > 1e-9 * max(steps, 1.0):
        raise ConfigError(c.field("pre_roll"), f"must be a whole number of dt = {dt} s, "
                          f"got {pre_roll}")  # fmt: skip
    explicit: dict[str, Any] = {}
    for name, n in NAV_SETTINGS.items():
        if not c.has(name):
            continue
        if n == 3:
            explicit[name] = [float(v) for v in c.array(name, (3,), scalar_ok=True)]
        elif name == "gate_reset":
            explicit[name] = c.integer(name, minimum=1)
        else:
            explicit[name] = c.number(name)
    c.finish()
    if sensors is None:
        raise ConfigError("navigator", "needs a [nav_sensors] table: what the navigator is fed")
    out = NavigatorSettings(explicit=explicit, from_sensors=from_sensors, aid=aid,
                            pre_roll=pre_roll, rejoin_limit=rejoin_limit)  # fmt: skip
    _check(out.config(sensors), dt)
    check_latencies(sensors, dt)
    return out


def history_span(dt: float) -> float:
    """The oldest age the navigator fuses, s: (MSV_NAV_HISTORY - 1) dt."""
    return (int(backend("double").lib.MSV_NAV_HISTORY) - 1) * dt


def check_latencies(sensors: NavSensors, dt: float) -> None:
    """Refuse a sensor whose measurements arrive older than the navigator's history (it
    would drop every one as too old), naming the field."""
    span = history_span(dt)
    for kind in ("usbl", "dvl", "depth", "ahrs"):
        spec = getattr(sensors, kind)
        # the age at arrival is the latency rounded up to the control grid
        if spec is not None and math.ceil(spec.latency / dt - 1e-9) * dt > span + 1e-12:
            raise ConfigError(
                f"nav_sensors.{kind}.latency",
                f"{spec.latency} s is beyond the navigator's history, {span:g} s "
                "(MSV_NAV_HISTORY - 1 samples at this dt): every measurement would be "
                "dropped as too old")  # fmt: skip


def _check(settings: Mapping[str, Any], dt: float) -> None:
    """Build the C config once (``msv_nav_init``); a refusal names the first setting that
    the C init refuses when the settings are laid over the defaults one by one."""
    be = backend("double")
    given: dict[str, Any] = {}
    for name, value in [*settings.items(), (None, None)]:
        if name is not None:
            given[name] = value
        try:
            cfg = nav_config_struct(be, dt, given)
        except ValueError as exc:
            raise ConfigError(f"navigator.{name}", str(exc)) from None
        st = int(be.lib.msv_nav_init(be.ffi.new("msv_nav *"), cfg))
        if st != 0:
            text = be.ffi.string(be.lib.msv_status_str(st)).decode()
            where = "navigator" if name is None else f"navigator.{name}"
            raise ConfigError(where, f"{value!r} refused by msv_nav_init: {text} "
                              "(invalid_std must exceed degraded_std)")  # fmt: skip
