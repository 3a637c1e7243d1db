"""The ranges msv_ctrl_init checks (include/msvctl/ctrl.h, model.h; issue 22) as the Python
side sees them: a refused configuration raises ControllerError naming the setting (the
Controller argument, or vehicle.<field>) with the status of its meaning; every bundled
scenario's controllers still initialise and take a zero-input step; docs/c_api.md's table
quotes the headers' values.
"""

from __future__ import annotations

import dataclasses
import math
import re
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import msvctl
from msvctl._core import backend
from msvctl.control.factory import controller_for
from msvctl.errors import ControllerError

ROOT = Path(__file__).resolve().parents[1]
VEHICLE = msvctl.load_vehicle("jiaolong")
PRECISIONS = ["double", "float"]
C_KINDS = ["dob-mpc", "i-mpc", "dob-smc"]

# (Controller arguments, the status, the setting named): the settings issue 22 found
# accepted, then one of each other kind of limit
REFUSED: list[tuple[dict[str, Any], str, str]] = [
    ({"Tp": 1e-20}, "MSV_E_HORIZON", "Tp"),
    ({"Tp": 0.02}, "MSV_E_HORIZON", "Tp"),  # Tp < dt = 0.05
    ({"dt": 1e-30}, "MSV_E_DT", "dt"),
    ({"dt": 1e30}, "MSV_E_DT", "dt"),
    ({"observer_bandwidth": 1e-30}, "MSV_E_BANDWIDTH", "observer_bandwidth"),
    ({"observer_bandwidth": 1e30}, "MSV_E_BANDWIDTH", "observer_bandwidth"),
    ({"observer_bandwidth": [70.0] * 5 + [1e3]}, "MSV_E_BANDWIDTH", "observer_bandwidth"),
    ({"Tp": 2e3}, "MSV_E_HORIZON", "Tp"),
    ({"pose_filter_gain": 1e4}, "MSV_E_PARAM", "pose_filter_gain"),
    ({"velocity_filter_bandwidth": 1e-30}, "MSV_E_PARAM", "velocity_filter_bandwidth"),
    ({"thrust_time_constants": [1e3] * 8}, "MSV_E_PARAM", "thrust_time_constants"),
    ({"kind": "dob-smc", "c_s": 100.0}, "MSV_E_PARAM", "c_s"),  # c_s dt = 5
    ({"kind": "dob-smc", "boundary_layer": 1e-6}, "MSV_E_PARAM", "boundary_layer"),
    ({"kind": "dob-smc", "k_s": 20.0}, "MSV_E_PARAM", "k_s"),
    ({"kind": "i-mpc", "k_i": 1e6}, "MSV_E_PARAM", "k_i"),
    ({"kind": "i-mpc", "integral_limit": 1e7}, "MSV_E_PARAM", "integral_limit"),
]


@pytest.mark.parametrize("precision", PRECISIONS)
@pytest.mark.parametrize(("kwargs", "status", "field"), REFUSED)
def test_a_refused_setting_is_named(
    precision: str, kwargs: dict[str, Any], status: str, field: str
) -> None:
    with pytest.raises(ControllerError) as info:
        msvctl.Controller(VEHICLE, precision=precision, **kwargs)  # type: ignore[arg-type]
    err = info.value
    assert (err.status_name, err.field) == (status, field), str(err)
    assert f"refused: {field}" in str(err) and "init" in str(err)


@pytest.mark.parametrize("precision", PRECISIONS)
@pytest.mark.parametrize(
    ("change", "field"),
    [
        ({"mass": 1e-30}, "vehicle.mass"),
        ({"mass": 2e8}, "vehicle.mass"),
        ({"weight": VEHICLE.mass * 1e3 * 9.81}, "vehicle.weight"),  # the mass in t
        ({"r_b": np.array([0.0, 0.0, 2e3])}, "vehicle.r_b"),
    ],
)
def test_a_refused_vehicle_field_is_named(
    precision: str, change: dict[str, Any], field: str
) -> None:
    veh = dataclasses.replace(VEHICLE, **change)
    with pytest.raises(ControllerError) as info:
        msvctl.Controller(veh, precision=precision)  # type: ignore[arg-type]
    assert (info.value.status_name, info.value.field) == ("MSV_E_PARAM", field), str(info.value)


def test_the_settings_an_accepted_default_leaves_alone() -> None:
    """The diagnosis only names what changes init's status: a setting refused together with
    another (Tp below 1.25 dt with dt = 0.2) names both, the setting at fault first."""
    with pytest.raises(ControllerError) as info:
        msvctl.Controller(VEHICLE, dt=0.2, Tp=0.2, observer_bandwidth=10.0)
    assert info.value.status_name == "MSV_E_HORIZON"
    assert info.value.field == "dt" and "refused: dt = 0.2, Tp = 0.2" in str(info.value)


@pytest.mark.parametrize("precision", PRECISIONS)
@pytest.mark.parametrize("name", msvctl.list_scenarios())
def test_every_bundled_scenario_initialises(name: str, precision: str) -> None:
    """Each bundled scenario's C controllers pass the ranges and take a zero-input step."""
    sc = msvctl.load_scenario(name)
    zero = np.zeros(6)
    for kind in C_KINDS:
        ctrl = controller_for(sc, kind, precision=precision)  # type: ignore[arg-type]
        out = ctrl.step(zero, zero, zero, zero, zero)
        assert out.status == 0 and np.all(np.isfinite(out.thrust)), (name, kind)


def _header_floats(*names: str) -> tuple[dict[str, float], dict[str, str]]:
    """The range macros of the headers with their values, and the aliases among them (a
    macro defined as another one, e.g. ``MSV_CTRL_DT_MIN`` as ndob.h's ``MSV_NDOB_H_MIN``:
    one home for the number) with the name they stand for."""
    macros: dict[str, float] = {}
    aliases: dict[str, str] = {}
    for header in names:
        text = (ROOT / "include" / "msvctl" / header).read_text(encoding="utf-8")
        for m in re.finditer(r"^#define (MSV_(?:CTRL|VEHICLE)_\w+) ([0-9.eE+-]+)$", text, re.M):
            macros[m.group(1)] = float(m.group(2))
        for m in re.finditer(r"^#define (MSV_CTRL_\w+) (MSV_\w+)(?: /\*.*\*/)?$", text, re.M):
            aliases[m.group(1)] = m.group(2)
        # the allocator's, the navigator's, the observer's and the gains' ranges (their other
        # macros are not ranges)
        for m in re.finditer(r"^#define (MSV_(?:ALLOC|NAV|NDOB|MPC)_\w+_(?:MIN|MAX)) "
                             r"([0-9.eE+-]+)$", text, re.M):  # fmt: skip
            macros[m.group(1)] = float(m.group(2))
    for alias, target in aliases.items():
        macros[alias] = macros[target]
    return macros, aliases


def test_the_ranges_table_quotes_the_headers() -> None:
    """docs/c_api.md's table gives every range macro of the headers (ctrl.h, model.h,
    alloc.h, nav.h, ndob.h, mpc.h) with the value the header defines (and the build exports
    to Python)."""
    macros, aliases = _header_floats("ctrl.h", "model.h", "alloc.h", "nav.h", "ndob.h", "mpc.h")
    ranges = {k: v for k, v in macros.items() if not k.endswith("_DEFAULT") and "GIMBAL" not in k}
    # 13 of ctrl.h checked at init (5 of them ndob.h's and mpc.h's, by name), 3 by a step;
    # 6 of model.h; 3 of alloc.h, 2 of nav.h; 4 of ndob.h, 2 of mpc.h
    assert len(ranges) == 33, sorted(ranges)
    assert len(aliases) == 5, aliases
    doc = (ROOT / "docs" / "c_api.md").read_text(encoding="utf-8")
    section = doc.split("## Ranges checked at init", 1)[1].split("\n## ", 1)[0]
    section += doc.split("## Inputs refused by a step", 1)[1].split("\n## ", 1)[0]
    quoted = {m.group(1): float(m.group(2))
              for m in re.finditer(r"`(MSV_\w+)` = ([0-9.e+-]+)", section)}  # fmt: skip
    assert set(quoted) == set(ranges), sorted(set(ranges) ^ set(quoted))
    lib = backend("double").lib
    for name, value in ranges.items():
        assert quoted[name] == value, name
        # (an alias is a C macro of a macro, which the bindings do not export: its target is)
        exported = aliases.get(name, name)
        assert math.isclose(float(getattr(lib, exported)), value, rel_tol=1e-15), name
