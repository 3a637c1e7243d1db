"""Scenario files: the bundled ones load; every invalid field is reported by name."""

from __future__ import annotations

import copy
import json
import math
import tomllib
from collections.abc import Callable
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from msvctl.errors import ConfigError
from msvctl.model.vehicle import load_vehicle
from msvctl.scenario.disturbances import Harmonic
from msvctl.scenario.references import LawnMower, Spiral, StationKeeping
from msvctl.scenario.scenario import (
    Scenario,
    list_scenarios,
    load_scenario,
    parse_scenario,
    scenario_replace,
)

BUNDLED = ("paper", "realistic_dive", "station_keeping")


# --- a minimal TOML writer for the test documents -------------------------------------


def _value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, list):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    raise TypeError(v)


def _toml(doc: dict[str, Any]) -> str:
    lines: list[str] = []
    tables: list[tuple[str, Any]] = []
    for k, v in doc.items():
        if isinstance(v, dict) or (isinstance(v, list) and v and isinstance(v[0], dict)):
            tables.append((k, v))
        else:
            lines.append(f"{k} = {_value(v)}")
    for k, v in tables:
        for table, head in [(v, f"[{k}]")] if isinstance(v, dict) else [(t, f"[[{k}]]") for t in v]:
            lines.append(head)
            lines += [f"{kk} = {_value(vv)}" for kk, vv in table.items()]
    return "\n".join(lines) + "\n"


def _paper_doc() -> dict[str, Any]:
    res = resources.files("msvctl").joinpath("scenarios", "paper.toml")
    return tomllib.loads(res.read_text(encoding="utf-8"))


def _load_doc(tmp_path: Path, doc: dict[str, Any]) -> Scenario:
    f = tmp_path / "case.toml"
    f.write_text(_toml(doc))
    return load_scenario(f)


# --- bundled files --------------------------------------------------------------------


def test_bundled_scenarios_are_listed_and_load() -> None:
    assert set(BUNDLED) <= set(list_scenarios())
    for name in BUNDLED:
        sc = load_scenario(name)
        assert sc.name == name
        assert sc.description
        assert sc.duration / sc.dt == pytest.approx(sc.n_steps, abs=1e-9)
        ref = sc.reference()
        p, _v, _a = ref.evaluate(np.linspace(0.0, sc.duration, 11))
        assert np.all(np.isfinite(p)) and p.shape == (11, 6)
        d = sc.disturbance().evaluate(np.linspace(0.0, sc.duration, 11))
        assert d.shape == (11, 6)
        eta0, nu0 = sc.initial_state()
        assert eta0.shape == nu0.shape == (6,)
        veh = sc.nominal_vehicle()
        sc.plant_vehicle(veh)


def test_paper_scenario_is_the_letters() -> None:
    sc = load_scenario("paper")
    assert (sc.dt, sc.duration, sc.plant_substeps) == (0.05, 100.0, 10)
    c = sc.controller
    assert (c.Tp, c.rc, c.Q, c.k_i, c.c_s, c.k_s, c.boundary_layer) == (
        2.0,
        0,
        2.0,
        50.0,
        5.0,
        0.5,
        0.0,
    )
    assert c.observer_bandwidth == (70.0,) * 6
    assert sc.thrust_limits is False
    assert sc.initial.mode == "reference"
    ref = sc.reference()
    assert isinstance(ref, Spiral)
    assert ref.omega == pytest.approx(0.04 * math.pi, rel=1e-15)
    assert ref.r_psi == pytest.approx(0.005 * math.pi, rel=1e-15)
    dist = sc.disturbance()
    assert isinstance(dist, Harmonic)
    assert dist.omegas.size == 3 and np.all((dist.omegas >= 0.1) & (dist.omegas <= 0.5))
    # Uncertainty: every group times 1.1.
    veh = sc.nominal_vehicle()
    plant = sc.plant_vehicle(veh)
    assert plant.mass == pytest.approx(1.1 * veh.mass, rel=1e-15)
    np.testing.assert_allclose(plant.d_lin, 1.1 * veh.d_lin, rtol=1e-15)
    np.testing.assert_allclose(plant.added_mass, 1.1 * veh.added_mass, rtol=1e-15)
    assert plant.buoyancy == pytest.approx(1.1 * veh.buoyancy, rel=1e-15)


def _J(eta: np.ndarray) -> np.ndarray:
    """J(eta) written out independently (Fossen, zyx)."""
    ph, th, ps = eta[3:6]

    def rx(a: float) -> np.ndarray:
        return np.array([[1, 0, 0], [0, math.cos(a), -math.sin(a)], [0, math.sin(a), math.cos(a)]])

    def ry(a: float) -> np.ndarray:
        return np.array([[math.cos(a), 0, math.sin(a)], [0, 1, 0], [-math.sin(a), 0, math.cos(a)]])

    def rz(a: float) -> np.ndarray:
        return np.array([[math.cos(a), -math.sin(a), 0], [math.sin(a), math.cos(a), 0], [0, 0, 1]])

    T = np.array(
        [
            [1, math.sin(ph) * math.tan(th), math.cos(ph) * math.tan(th)],
            [0, math.cos(ph), -math.sin(ph)],
            [0, math.sin(ph) / math.cos(th), math.cos(ph) / math.cos(th)],
        ]
    )
    J = np.zeros((6, 6))
    J[:3, :3] = rz(ps) @ ry(th) @ rx(ph)
    J[3:, 3:] = T
    return J


def test_initial_state_on_the_reference() -> None:
    sc = load_scenario("paper")
    eta0, nu0 = sc.initial_state()
    p, v, _ = sc.reference().evaluate(0.0)
    np.testing.assert_array_equal(eta0, p)
    np.testing.assert_allclose(_J(eta0) @ nu0, v, rtol=0, atol=1e-14)


def test_initial_modes_rest_and_given() -> None:
    dive = load_scenario("realistic_dive")
    assert isinstance(dive.reference(), LawnMower)
    assert dive.thrust_limits is True and dive.initial.mode == "rest"
    eta0, nu0 = dive.initial_state()
    p, v, a = dive.reference().evaluate(0.0)
    np.testing.assert_array_equal(eta0, p)
    assert not nu0.any() and not v.any() and not a.any()  # the reference starts at rest too
    sk = load_scenario("station_keeping")
    assert isinstance(sk.reference(), StationKeeping)
    eta0, nu0 = sk.initial_state()
    np.testing.assert_array_equal(eta0, [0.5, -0.5, 100.3, 0.0, 0.0, 0.75])
    assert not nu0.any()


def test_random_uncertainty_is_seeded_and_bounded() -> None:
    sc = load_scenario("station_keeping")
    veh = sc.nominal_vehicle()
    a = sc.plant_vehicle(veh)
    b = sc.plant_vehicle(veh)
    c = sc.plant_vehicle(veh, seed=123)
    assert np.array_equal(a.added_mass, b.added_mass)
    assert not np.array_equal(a.added_mass, c.added_mass)
    assert a.mass == veh.mass  # "mass" is not among the scenario's groups
    for seed in range(50):
        scales = sc.uncertainty.scales(seed)
        assert set(scales) == set(sc.uncertainty.groups)
        assert all(0.9 <= s <= 1.1 for s in scales.values())


def test_none_uncertainty_returns_the_nominal(tmp_path: Path) -> None:
    doc = _paper_doc()
    doc["uncertainty"] = {"mode": "none"}
    sc = _load_doc(tmp_path, doc)
    veh = load_vehicle("jiaolong")
    assert sc.plant_vehicle(veh) is veh


def test_vehicle_path_relative_to_the_scenario(tmp_path: Path) -> None:
    src = resources.files("msvctl").joinpath("vehicles", "jiaolong.toml")
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "my.toml").write_bytes(src.read_bytes())
    doc = _paper_doc()
    doc["vehicle"] = "sub/my.toml"
    sc = _load_doc(tmp_path, doc)
    assert Path(sc.vehicle) == (tmp_path / "sub" / "my.toml").resolve()
    assert sc.nominal_vehicle().mass == load_vehicle("jiaolong").mass


def test_table_reference_file_relative_to_the_scenario(tmp_path: Path) -> None:
    t = np.linspace(0.0, 100.0, 51)
    rows = ["t,x,y,z,phi,theta,psi"] + [f"{ti!r},{0.1 * ti!r},0,0,0,0,0" for ti in t.tolist()]
    (tmp_path / "ref.csv").write_text("\n".join(rows) + "\n")
    doc = _paper_doc()
    doc["reference"] = {"type": "table", "file": "ref.csv", "smoothing": 0.0}
    sc = _load_doc(tmp_path, doc)
    _, v, _ = sc.reference().evaluate(50.0)
    assert v[0] == pytest.approx(0.1, abs=1e-12)


def test_scenario_replace_validates_again() -> None:
    sc = load_scenario("paper")
    sc2 = scenario_replace(sc, dt=0.1, controller__Tp=3.0, **{"reference.radius": 5.0})
    assert (sc2.dt, sc2.controller.Tp, sc2.reference().radius) == (0.1, 3.0, 5.0)  # type: ignore[attr-defined]
    assert (sc.dt, sc.controller.Tp) == (0.05, 2.0)  # the original is untouched
    with pytest.raises(ConfigError) as info:
        scenario_replace(sc, controller__Tp=-1.0)
    assert info.value.field == "controller.Tp"


def test_unknown_name_and_bad_toml(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="unknown scenario"):
        load_scenario("no_such_scenario")
    f = tmp_path / "bad.toml"
    f.write_text("dt = = 1\n")
    with pytest.raises(ConfigError, match="not a valid TOML file") as info:
        load_scenario(f)
    assert info.value.source == str(f)
    with pytest.raises(FileNotFoundError):
        load_scenario(tmp_path / "missing.toml")


# --- one case per validation ----------------------------------------------------------

Mut = Callable[[dict[str, Any]], None]


def _set(path: str, value: Any) -> Mut:
    def f(doc: dict[str, Any]) -> None:
        *head, last = path.split(".")
        node = doc
        for p in head:
            node = node[p] if not p.isdigit() else node[int(p)]
        node[last] = value

    return f


def _del(path: str) -> Mut:
    def f(doc: dict[str, Any]) -> None:
        *head, last = path.split(".")
        node = doc
        for p in head:
            node = node[p]
        del node[last]

    return f


def _both(*muts: Mut) -> Mut:
    def f(doc: dict[str, Any]) -> None:
        for m in muts:
            m(doc)

    return f


def _table_too_short(doc: dict[str, Any], tmp: Path) -> None:
    rows = ["t,x,y,z,phi,theta,psi"] + [f"{float(ti)},0,0,0,0,0,0" for ti in range(10)]
    (tmp / "short.csv").write_text("\n".join(rows) + "\n")
    doc["reference"] = {"type": "table", "file": "short.csv"}


GIVEN = {"mode": "given", "eta": [0.0] * 6, "nu": [0.0] * 6}
RANDOM = {"mode": "random", "percent": 10.0, "seed": 1}

CASES: list[tuple[str, Mut]] = [
    # top level
    ("name", _set("name", 5)),
    ("description", _set("description", ["x"])),
    ("vehicle", _del("vehicle")),
    ("vehicle", _set("vehicle", "no_such_vehicle")),
    ("vehicle", _set("vehicle", "missing/vehicle.toml")),
    ("seed", _set("seed", -1)),
    ("seed", _set("seed", 1.5)),
    ("dt", _del("dt")),
    ("dt", _set("dt", 0.0)),
    ("dt", _set("dt", -0.05)),
    ("dt", _set("dt", "fast")),
    ("dt", _set("dt", math.nan)),
    ("dt", _set("dt", 200.0)),
    ("duration", _set("duration", 0.0)),
    ("duration", _set("duration", math.inf)),
    ("duration", _set("duration", 100.01)),
    ("plant_substeps", _set("plant_substeps", 0)),
    ("plant_substeps", _set("plant_substeps", 2.5)),
    ("plant_substeps", _set("plant_substeps", True)),
    ("thrust_limits", _del("thrust_limits")),
    ("thrust_limits", _set("thrust_limits", 1)),
    ("settle_time", _set("settle_time", -1.0)),
    ("settle_time", _set("settle_time", 100.0)),
    ("banana", _set("banana", 1)),
    # controller
    ("controller", _del("controller")),
    ("controller", _set("controller", 3)),
    ("controller.Tp", _set("controller.Tp", 0.0)),
    ("controller.Tp", _del("controller.Tp")),
    ("controller.rc", _set("controller.rc", 1)),
    ("controller.rc", _set("controller.rc", -1)),
    ("controller.Q", _set("controller.Q", -2.0)),
    ("controller.observer_bandwidth", _set("controller.observer_bandwidth", [70.0] * 5)),
    ("controller.observer_bandwidth", _set("controller.observer_bandwidth", 0.0)),
    ("controller.observer_bandwidth", _set("controller.observer_bandwidth", [70.0] * 5 + [-1.0])),
    ("controller.k_i", _set("controller.k_i", -50.0)),
    ("controller.integral_limit", _set("controller.integral_limit", 0.0)),
    ("controller.c_s", _set("controller.c_s", 0.0)),
    ("controller.k_s", _set("controller.k_s", -0.5)),
    ("controller.boundary_layer", _set("controller.boundary_layer", -0.1)),
    ("controller.L", _set("controller.L", 70.0)),
    # reference
    ("reference", _del("reference")),
    ("reference.type", _set("reference.type", "helix")),
    ("reference.radius", _del("reference.radius")),
    ("reference.radius", _set("reference.radius", "ten")),
    ("reference.origin", _set("reference.origin", [0.0, 0.0])),
    ("reference.pitch", _set("reference.pitch", 1.0)),
    # disturbance
    ("disturbance", _set("disturbance", 5)),
    ("disturbance[0].omegas", _set("disturbance.0.omegas", [])),
    ("disturbance[0].phases", _set("disturbance.0.omegas", [0.1, 0.2])),
    ("disturbance[0].omegas", _set("disturbance.0.omegas", 0.1)),
    (
        "disturbance[0].sin_amplitudes",
        _set("disturbance.0.sin_amplitudes", [[0.0] * 6] * 3 + [[1.0]]),
    ),
    ("disturbance[0].type", _set("disturbance.0.type", "storm")),
    ("disturbance[0].gain", _set("disturbance.0.gain", 2.0)),
    (
        "disturbance[1].values",
        lambda d: d["disturbance"].append({"type": "constant", "values": [1.0, 2.0]}),
    ),
    # uncertainty
    ("uncertainty", _set("uncertainty", "10%")),
    ("uncertainty.mode", _set("uncertainty.mode", "gaussian")),
    ("uncertainty.factor", _set("uncertainty.factor", 0.0)),
    ("uncertainty.factor", _del("uncertainty.factor")),
    ("uncertainty.factor", _set("uncertainty", {**RANDOM, "factor": 1.1})),
    ("uncertainty.percent", _set("uncertainty", {**RANDOM, "percent": 100.0})),
    ("uncertainty.percent", _set("uncertainty", {**RANDOM, "percent": -5.0})),
    ("uncertainty.percent", _set("uncertainty", {"mode": "random", "seed": 1})),
    ("uncertainty.percent", _set("uncertainty", {"mode": "scale", "factor": 1.1, "percent": 5.0})),
    ("uncertainty.seed", _set("uncertainty", {"mode": "random", "percent": 10.0})),
    ("uncertainty.groups", _set("uncertainty.groups", ["mass", "hull"])),
    ("uncertainty.groups", _set("uncertainty.groups", ["mass", "mass"])),
    ("uncertainty.groups", _set("uncertainty.groups", "mass")),
    ("uncertainty.spread", _set("uncertainty.spread", 1.0)),
    # initial
    ("initial", _set("initial", [1, 2])),
    ("initial.mode", _set("initial.mode", "somewhere")),
    ("initial.eta", _set("initial.eta", [0.0] * 6)),
    ("initial.nu", _set("initial.nu", [0.0] * 6)),
    ("initial.eta", _set("initial", {**GIVEN, "eta": [0.0] * 5})),
    ("initial.eta", _set("initial", {**GIVEN, "eta": [0, 0, 0, 0, math.pi / 2, 0]})),
    ("initial.nu", _set("initial", {"mode": "given", "eta": [0.0] * 6})),
    ("initial.nu", _set("initial", {**GIVEN, "nu": [0.0] * 6 + [1.0]})),
    ("initial.omega", _set("initial", {**GIVEN, "omega": 1.0})),
]


@pytest.mark.parametrize(
    ("field", "mutate"), CASES, ids=[f"{i}-{c[0]}" for i, c in enumerate(CASES)]
)
def test_bad_field_is_named(tmp_path: Path, field: str, mutate: Mut) -> None:
    doc = copy.deepcopy(_paper_doc())
    mutate(doc)
    f = tmp_path / "case.toml"
    f.write_text(_toml(doc))
    with pytest.raises(ConfigError) as info:
        load_scenario(f)
    assert info.value.field == field, str(info.value)
    assert field in str(info.value)
    assert info.value.source == str(f)


def test_table_not_covering_the_run_is_named(tmp_path: Path) -> None:
    doc = _paper_doc()
    _table_too_short(doc, tmp_path)
    with pytest.raises(ConfigError) as info:
        _load_doc(tmp_path, doc)
    assert info.value.field == "reference.file"
    assert "[0, 100.0]" in str(info.value)


def test_parse_without_file() -> None:
    sc = parse_scenario(_paper_doc(), name="in_memory")
    assert sc.name == "paper" and sc.source is None
    doc = _paper_doc()
    del doc["name"]
    assert parse_scenario(doc, name="in_memory").name == "in_memory"
