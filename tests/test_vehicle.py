"""Vehicle loading, validation and perturbation (python/msvctl/model/vehicle.py)."""

from __future__ import annotations

import copy
import dataclasses
import math
import re
import tomllib
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import oracle
from msvctl.errors import ConfigError, MsvError
from msvctl.model.vehicle import (
    MAX_THRUSTERS,
    PERTURBATION_GROUPS,
    Vehicle,
    list_vehicles,
    load_vehicle,
)

REPO = Path(__file__).resolve().parents[1]
JIAOLONG_TOML = REPO / "python" / "msvctl" / "vehicles" / "jiaolong.toml"


@pytest.fixture(scope="module")
def veh() -> Vehicle:
    return load_vehicle("jiaolong")


@pytest.fixture()
def raw() -> dict[str, Any]:
    with JIAOLONG_TOML.open("rb") as f:
        return tomllib.load(f)


# ------------------------------------------------------------------ a minimal TOML writer


def _value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, int):
        return str(v)
    if isinstance(v, list):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{k} = {_value(x)}" for k, x in v.items()) + "}"
    raise TypeError(type(v))


def _is_table_array(v: Any) -> bool:
    return isinstance(v, list) and bool(v) and all(isinstance(x, dict) for x in v)


def dump_toml(data: dict[str, Any]) -> str:
    lines = []
    for k, v in data.items():
        if not isinstance(v, dict) and not _is_table_array(v):
            lines.append(f"{k} = {_value(v)}")
    for k, v in data.items():
        if isinstance(v, dict):
            lines.append(f"[{k}]")
            lines.extend(f"{kk} = {_value(vv)}" for kk, vv in v.items())
    for k, v in data.items():
        if _is_table_array(v):
            for item in v:
                lines.append(f"[[{k}]]")
                lines.extend(f"{kk} = {_value(vv)}" for kk, vv in item.items())
    return "\n".join(lines) + "\n"


def test_writer_round_trips(raw: dict[str, Any], tmp_path: Path) -> None:
    path = tmp_path / "copy.toml"
    path.write_text(dump_toml(raw))
    assert tomllib.loads(path.read_text()) == raw
    v = load_vehicle(path)
    ref = load_vehicle("jiaolong")
    for f in dataclasses.fields(Vehicle):
        if f.name != "source":
            np.testing.assert_array_equal(getattr(v, f.name), getattr(ref, f.name))
    assert v.source == str(path)


# ------------------------------------------------------------------ the bundled vehicle


def test_jiaolong_loads(veh: Vehicle) -> None:
    assert veh.name == "jiaolong"
    assert veh.mass == 22000.0
    assert veh.n_thrusters == 8
    assert veh.thruster_names == tuple(f"T{i}" for i in range(1, 9))
    assert veh.weight == pytest.approx(22000.0 * 9.81)
    assert veh.buoyancy == veh.weight  # neutrally buoyant
    np.testing.assert_array_equal(veh.r_g, [0.0, 0.0, 0.15])
    B = oracle.thruster_matrix(veh)
    assert np.linalg.matrix_rank(B) == 6
    # docs/design.md section 3: condition number about 4.5 (4.452 for this geometry).
    assert np.linalg.cond(B) == pytest.approx(4.452, abs=1e-3)
    assert Path(veh.source).name == "jiaolong.toml"


def test_jiaolong_arrays_are_float64_readonly(veh: Vehicle) -> None:
    shapes = {
        "inertia_cg": (3, 3), "r_g": (3,), "r_b": (3,), "added_mass": (6, 6), "d_lin": (6,),
        "d_quad": (6,), "thruster_pos": (8, 3), "thruster_dir": (8, 3), "thrust_min": (8,),
        "thrust_max": (8,),
    }
    for name, shape in shapes.items():
        arr = getattr(veh, name)
        assert arr.dtype == np.float64 and arr.shape == shape, name
        assert not arr.flags.writeable, name
        with pytest.raises(ValueError):
            arr[(0,) * len(shape)] = 1.0
    with pytest.raises(dataclasses.FrozenInstanceError):
        veh.mass = 1.0  # type: ignore[misc]


def test_jiaolong_stern_thrusters_tilted_20_deg(veh: Vehicle) -> None:
    for i in range(4):
        u = veh.thruster_dir[i]
        assert np.linalg.norm(u) == pytest.approx(1.0, abs=1e-15)
        assert math.degrees(math.acos(u[0])) == pytest.approx(20.0, abs=1e-12)
        y, z = veh.thruster_pos[i, 1:]
        # Tilt towards -y sign(y) and -z sign(z), split equally.
        assert np.sign(u[1]) == -np.sign(y) and np.sign(u[2]) == -np.sign(z)
        assert abs(u[1]) == pytest.approx(abs(u[2]), abs=0.0)


def test_jiaolong_physics(veh: Vehicle) -> None:
    M = oracle.mass_matrix(veh)
    assert np.min(np.linalg.eigvalsh(M)) > 0.0
    # Solid ellipsoid with half-axes 4.1/1.5/1.7 m.
    np.testing.assert_allclose(
        np.diag(veh.inertia_cg),
        22000.0 / 5 * np.array([1.5**2 + 1.7**2, 4.1**2 + 1.7**2, 4.1**2 + 1.5**2]),
        rtol=1e-12,
    )
    assert np.all(veh.thrust_min < 0.0) and np.all(veh.thrust_max > 0.0)
    np.testing.assert_allclose(veh.thrust_max, 89 * 9.80665, rtol=1e-4)  # 89 kgf


def test_every_number_in_the_file_has_a_comment() -> None:
    number = re.compile(r"(?<![\w.])-?\d+(\.\d+)?([eE][-+]?\d+)?(?![\w.])")
    for lineno, line in enumerate(JIAOLONG_TOML.read_text().splitlines(), 1):
        code = line.split("#", 1)[0]
        if '"' in code:  # strings (names) carry no numbers that need a source
            continue
        if number.search(code):
            assert "#" in line, f"line {lineno} has a number without a comment: {line!r}"


def test_list_vehicles_and_load_by_path(veh: Vehicle) -> None:
    assert "jiaolong" in list_vehicles()
    by_str = load_vehicle(str(JIAOLONG_TOML))
    by_path = load_vehicle(JIAOLONG_TOML)
    for v in (by_str, by_path):
        np.testing.assert_array_equal(v.added_mass, veh.added_mass)
        assert v.thruster_names == veh.thruster_names


def test_unknown_bundled_name() -> None:
    with pytest.raises(ConfigError, match="jiaolong"):  # message lists the known ones
        load_vehicle("nautilus")


def test_missing_file() -> None:
    with pytest.raises(FileNotFoundError):
        load_vehicle("/nonexistent/dir/v.toml")


def test_toml_syntax_error(tmp_path: Path) -> None:
    path = tmp_path / "bad.toml"
    path.write_text("name = \n")
    with pytest.raises(ConfigError, match="TOML") as info:
        load_vehicle(path)
    assert info.value.source == str(path)


def test_max_thrusters_mirrors_c_header() -> None:
    header = REPO / "include" / "msvctl" / "types.h"
    if not header.exists():
        pytest.skip("C headers not in this checkout")
    m = re.search(r"#define\s+MSV_MAX_THRUSTERS\s+(\d+)", header.read_text())
    assert m is not None
    assert int(m.group(1)) == MAX_THRUSTERS


# ------------------------------------------------------------------ validation, one case each

Edit = Callable[[dict[str, Any]], None]


def _set(path: list[Any], value: Any) -> Edit:
    def edit(d: dict[str, Any]) -> None:
        for key in path[:-1]:
            d = d[key]
        d[path[-1]] = value

    return edit


def _delete(path: list[Any]) -> Edit:
    def edit(d: dict[str, Any]) -> None:
        for key in path[:-1]:
            d = d[key]
        del d[path[-1]]

    return edit


def _nine_thrusters(d: dict[str, Any]) -> None:
    extra = copy.deepcopy(d["thrusters"][0])
    extra["name"] = "T9"
    d["thrusters"].append(extra)


def _all_surge(d: dict[str, Any]) -> None:
    for t in d["thrusters"]:
        t["direction"] = [1.0, 0.0, 0.0]


def _asymmetric_inertia(d: dict[str, Any]) -> None:
    d["rigid_body"]["inertia_cg"][0][1] = 100.0


def _asymmetric_added_mass(d: dict[str, Any]) -> None:
    d["hydrodynamics"]["added_mass"][2][4] = 50.0


def _inertia_triangle(d: dict[str, Any]) -> None:
    d["rigid_body"]["inertia_cg"][1][1] = -10.0


def _five_thrusters(d: dict[str, Any]) -> None:
    del d["thrusters"][5:]


CASES: dict[str, tuple[Edit, str]] = {
    "missing key": (_delete(["rigid_body", "mass"]), "rigid_body.mass"),
    "missing table": (_delete(["hydrodynamics"]), "hydrodynamics"),
    "missing thruster key": (_delete(["thrusters", 2, "thrust_max"]), "thrusters[2].thrust_max"),
    "unknown key": (_set(["rigid_body", "volume"], 21.5), "rigid_body.volume"),
    "unknown top-level key": (_set(["colour"], "orange"), "colour"),
    "unknown thruster key": (_set(["thrusters", 3, "rpm"], 1000), "thrusters[3].rpm"),
    "wrong type": (_set(["rigid_body", "mass"], "heavy"), "rigid_body.mass"),
    "wrong type bool": (_set(["environment", "gravity"], True), "environment.gravity"),
    "wrong type table": (_set(["rigid_body"], 5.0), "rigid_body"),
    "wrong type name": (_set(["thrusters", 1, "name"], 7), "thrusters[1].name"),
    "thrusters not tables": (_set(["thrusters"], [1, 2]), "thrusters"),
    "wrong shape vector": (_set(["rigid_body", "r_g"], [0.0, 0.15]), "rigid_body.r_g"),
    "wrong shape matrix": (
        _set(["rigid_body", "inertia_cg", 1], [0.0, 1.0]),
        "rigid_body.inertia_cg[1]",
    ),
    "wrong shape position": (
        _set(["thrusters", 4, "position"], [0.8, [1.4], 0.0]),
        "thrusters[4].position[1]",
    ),
    "NaN": (_set(["hydrodynamics", "d_lin", 2], float("nan")), "hydrodynamics.d_lin[2]"),
    "Inf": (_set(["thrusters", 0, "position", 1], float("inf")), "thrusters[0].position[1]"),
    "NaN scalar": (_set(["rigid_body", "mass"], float("nan")), "rigid_body.mass"),
    "negative mass": (_set(["rigid_body", "mass"], -22000.0), "rigid_body.mass"),
    "zero mass": (_set(["rigid_body", "mass"], 0.0), "rigid_body.mass"),
    "zero gravity": (_set(["environment", "gravity"], 0.0), "environment.gravity"),
    "negative buoyancy": (
        _set(["rigid_body", "buoyancy_ratio"], -1.0),
        "rigid_body.buoyancy_ratio",
    ),
    "negative linear damping": (
        _set(["hydrodynamics", "d_lin", 0], -1.0),
        "hydrodynamics.d_lin[0]",
    ),
    "negative quadratic damping": (
        _set(["hydrodynamics", "d_quad", 4], -1.0),
        "hydrodynamics.d_quad[4]",
    ),
    "non-symmetric inertia": (_asymmetric_inertia, "rigid_body.inertia_cg"),
    "non-PD inertia": (_inertia_triangle, "rigid_body.inertia_cg"),
    "non-symmetric added mass": (_asymmetric_added_mass, "hydrodynamics.added_mass"),
    "M not SPD": (_set(["hydrodynamics", "added_mass", 0, 0], -30000.0),
                  "hydrodynamics.added_mass"),
    "0 thrusters": (_set(["thrusters"], []), "thrusters"),
    "9 thrusters": (_nine_thrusters, "thrusters"),
    "duplicate name": (_set(["thrusters", 3, "name"], "T1"), "thrusters[3].name"),
    "zero direction": (_set(["thrusters", 5, "direction"], [0.0, 0.0, 0.0]),
                       "thrusters[5].direction"),
    "thrust_min > 0": (_set(["thrusters", 1, "thrust_min"], 10.0), "thrusters[1].thrust_min"),
    "thrust_max < 0": (_set(["thrusters", 6, "thrust_max"], -10.0), "thrusters[6].thrust_max"),
    "rank deficient": (_all_surge, "thrusters"),
    "too few for rank 6": (_five_thrusters, "thrusters"),
}


@pytest.mark.parametrize("case", list(CASES), ids=list(CASES))
def test_validation_names_the_field(
    case: str, raw: dict[str, Any], tmp_path: Path
) -> None:
    edit, field = CASES[case]
    edit(raw)
    path = tmp_path / "variant.toml"
    path.write_text(dump_toml(raw))
    with pytest.raises(ConfigError) as info:
        load_vehicle(path)
    err = info.value
    assert err.field == field
    assert field in str(err)
    assert err.source == str(path)
    assert isinstance(err, ValueError) and isinstance(err, MsvError)


def test_count_and_rank_messages(raw: dict[str, Any], tmp_path: Path) -> None:
    path = tmp_path / "v.toml"
    _nine_thrusters(raw)
    path.write_text(dump_toml(raw))
    with pytest.raises(ConfigError, match=f"1..{MAX_THRUSTERS}"):
        load_vehicle(path)
    del raw["thrusters"][8]
    _all_surge(raw)
    path.write_text(dump_toml(raw))
    with pytest.raises(ConfigError, match="rank 3"):
        load_vehicle(path)


def test_direct_construction_is_validated(veh: Vehicle) -> None:
    bad_dir = np.array(veh.thruster_dir)
    bad_dir[2] = 0.0
    with pytest.raises(ConfigError) as info:
        dataclasses.replace(veh, thruster_dir=bad_dir)
    assert info.value.field == "thruster_dir[2]"
    with pytest.raises(ConfigError) as info:
        dataclasses.replace(veh, d_lin=np.ones(5))
    assert info.value.field == "d_lin"
    with pytest.raises(ConfigError) as info:
        dataclasses.replace(veh, mass=float("nan"))
    assert info.value.field == "mass"


def test_construction_copies_input(veh: Vehicle) -> None:
    d_lin = np.ones(6)
    v = dataclasses.replace(veh, d_lin=d_lin)
    d_lin[0] = 99.0
    assert v.d_lin[0] == 1.0
    assert d_lin.flags.writeable


# ------------------------------------------------------------------ perturbed()


UNSCALED = {
    "mass": ("added_mass", "d_lin", "d_quad", "buoyancy"),
    "added_mass": ("mass", "inertia_cg", "weight", "buoyancy", "d_lin", "d_quad"),
    "damping": ("mass", "inertia_cg", "weight", "buoyancy", "added_mass"),
    "restoring": ("mass", "inertia_cg", "added_mass", "d_lin", "d_quad"),
}
SCALED = {
    "mass": ("mass", "inertia_cg", "weight"),
    "added_mass": ("added_mass",),
    "damping": ("d_lin", "d_quad"),
    "restoring": ("weight", "buoyancy"),
}


@pytest.mark.parametrize("group", PERTURBATION_GROUPS)
def test_perturbed_scales_its_group_only(veh: Vehicle, group: str) -> None:
    s = 1.1
    p = veh.perturbed({group: s})
    for name in SCALED[group]:
        np.testing.assert_allclose(getattr(p, name), s * np.asarray(getattr(veh, name)),
                                   rtol=1e-15, err_msg=name)
    for name in UNSCALED[group]:
        np.testing.assert_array_equal(getattr(p, name), getattr(veh, name), err_msg=name)
    for name in ("r_g", "r_b", "thruster_pos", "thruster_dir", "thrust_min", "thrust_max"):
        np.testing.assert_array_equal(getattr(p, name), getattr(veh, name), err_msg=name)
    assert p.thruster_names == veh.thruster_names and p.name == veh.name
    assert veh.mass == 22000.0  # the original is untouched


def test_perturbed_mass_leaves_net_weight(veh: Vehicle) -> None:
    p = veh.perturbed({"mass": 1.1})
    g = oracle.restoring(p, np.zeros(6))
    assert -g[2] == pytest.approx(0.1 * veh.weight)  # 10 % heavy: sinks with 0.1 W


def test_perturbed_restoring_scales_g_exactly(veh: Vehicle) -> None:
    eta = np.array([0.0, 0.0, 0.0, 0.3, -0.2, 1.0])
    p = veh.perturbed({"restoring": 0.9})
    np.testing.assert_allclose(oracle.restoring(p, eta), 0.9 * oracle.restoring(veh, eta),
                               rtol=1e-14, atol=1e-9)


def test_perturbed_groups_combine(veh: Vehicle) -> None:
    p = veh.perturbed({"mass": 1.1, "restoring": 0.8, "damping": 1.2, "added_mass": 0.9})
    assert p.weight == pytest.approx(veh.weight * 1.1 * 0.8, rel=1e-15)
    assert p.buoyancy == pytest.approx(veh.buoyancy * 0.8, rel=1e-15)
    np.testing.assert_allclose(p.d_quad, 1.2 * veh.d_quad, rtol=1e-15)
    assert veh.perturbed({}).mass == veh.mass


@pytest.mark.parametrize(
    ("scale", "field"),
    [
        ({"bogus": 1.1}, "scale.bogus"),
        ({"mass": 0.0}, "scale.mass"),
        ({"damping": -1.0}, "scale.damping"),
        ({"added_mass": float("nan")}, "scale.added_mass"),
        ({"restoring": "1.1"}, "scale.restoring"),
    ],
)
def test_perturbed_rejects_bad_scale(veh: Vehicle, scale: dict[str, Any], field: str) -> None:
    with pytest.raises(ConfigError) as info:
        veh.perturbed(scale)
    assert info.value.field == field
    assert field in str(info.value)


def test_perturbed_that_breaks_spd_is_rejected(veh: Vehicle) -> None:
    # A non-diagonal added mass that is fine at scale 1 but indefinite when scaled up.
    am = np.array(veh.added_mass)
    am[0, 4] = am[4, 0] = 0.0
    am[2, 4] = am[4, 2] = 4.0e4
    v = dataclasses.replace(veh, added_mass=am)
    with pytest.raises(ConfigError) as info:
        v.perturbed({"added_mass": 20.0})
    assert info.value.field == "added_mass"
