"""The allocation's wrench weighting S (issue 20): its specification and checks, the default
with thrust limits (S = L M^-1 L of the nominal vehicle, full: M couples surge with pitch and
sway with roll through z_g; L the vehicle's attitude lengths), and what it does in closed
loop on ``current_step`` and on the saturated cut of ``msvctl bench``."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest

from msvctl import Allocator
from msvctl.control.controller import Controller
from msvctl.errors import ConfigError, ControllerError
from msvctl.model.dynamics import mass_matrix
from msvctl.model.vehicle import attitude_lengths, load_vehicle
from msvctl.scenario.axes import wrench_weight_matrix
from msvctl.scenario.scenario import load_scenario, scenario_replace
from msvctl.sim.loop import simulate

VEH = load_vehicle("jiaolong")
M = mass_matrix(VEH)
RESULTS = Path(__file__).resolve().parents[1] / "bench" / "results"


def test_acceleration_weighting_is_the_normalised_inverse_mass_matrix() -> None:
    S = wrench_weight_matrix("acceleration", M)
    inv = np.linalg.inv(M)
    # symmetric to the bit (the C library checks exact symmetry), largest diagonal 1
    assert np.array_equal(S, S.T)
    assert np.max(np.diag(S)) == 1.0
    # the inverse up to its normalisation: relative rounding of a 6 x 6 inverse of a
    # matrix of condition ~10 (M: 24,200 to 129,680 kg(m^2) and small couplings) is a few
    # 1e-16; 1e-12 leaves room and still fails on a wrong normalisation or a transpose
    np.testing.assert_allclose(S * np.max(np.diag(inv)), inv, rtol=1e-12, atol=0.0)
    # full: the z_g coupling of M_RB puts surge-pitch and sway-roll terms in M^-1
    assert S[0, 4] != 0.0 and S[1, 3] != 0.0
    assert np.array_equal(wrench_weight_matrix("identity"), np.eye(6))
    assert np.array_equal(wrench_weight_matrix(2.0), 2.0 * np.eye(6))


@pytest.mark.parametrize(
    ("spec", "words"),
    [
        ("newtons", "must be one of"),
        ([1.0, 1.0, 0.0, 1.0, 1.0, 1.0], "> 0"),
        ([1.0] * 5, "shape (5,)"),
        (np.full((6, 6), np.nan), "finite"),
        (np.eye(6) + np.triu(np.full((6, 6), 0.01), 1), "symmetric, but [0][1]"),
        (np.diag([1.0, 1.0, 1.0, -1.0, 1.0, 1.0]), "positive definite"),
    ],
)
def test_bad_wrench_weights_are_refused_naming_the_field(spec: object, words: str) -> None:
    with pytest.raises(ValueError, match=r"^wrench_weights") as exc:
        wrench_weight_matrix(spec)  # type: ignore[arg-type]
    assert words in str(exc.value)


def test_scenario_key_is_validated_with_its_dotted_name() -> None:
    sc = load_scenario("current_step")
    full = wrench_weight_matrix("acceleration", M).tolist()
    ok = scenario_replace(sc, **{"allocation.wrench_weights": full})
    assert ok.allocation.wrench_weights is not None
    assert np.array_equal(np.asarray(ok.allocation.wrench_weights), np.asarray(full))
    assert scenario_replace(sc, **{"allocation.method": "scale"}).allocation.method == "scale"
    bad = [row[:] for row in full]
    bad[0][4] *= 1.5
    with pytest.raises(ConfigError) as exc:
        scenario_replace(sc, **{"allocation.wrench_weights": bad})
    assert exc.value.field == "allocation.wrench_weights"
    assert "symmetric" in str(exc.value)
    with pytest.raises(ConfigError) as exc:
        scenario_replace(sc, **{"allocation.wrench_weights": "mass"})
    assert exc.value.field == "allocation.wrench_weights"
    # a full S with axis priorities (they are per axis): refused by the parser
    with pytest.raises(ConfigError, match="priorities") as exc:
        scenario_replace(sc, **{"allocation.wrench_weights": "acceleration",
                                "allocation.step_iterations": 0,
                                "allocation.priorities": [["heave"]]})
    assert exc.value.field == "allocation.wrench_weights"


def test_default_weighting_follows_the_thrust_limits() -> None:
    limited = Controller(VEH, thrust_limits=True)
    assert limited.cdata.alloc.wrench_full == 1
    free = Controller(VEH)  # the letter's S = I, the C default: the paper runs unchanged
    assert free.cdata.alloc.wrench_full == 0
    assert list(free.cdata.alloc.wrench_weight) == [1.0] * 6
    ident = Controller(VEH, thrust_limits=True, wrench_weights="identity")
    assert ident.cdata.alloc.wrench_full == 0
    # with priorities the default falls back to M^-1's diagonal; an explicit full S is refused
    prio = Controller(VEH, thrust_limits=True, priorities=[["heave"]])
    assert prio.cdata.alloc.wrench_full == 0
    d = np.diag(wrench_weight_matrix("acceleration", M, attitude_length=VEH.attitude_length))
    np.testing.assert_array_equal(np.asarray(list(prio.cdata.alloc.wrench_weight)), d)
    with pytest.raises(ValueError, match="priorities"):
        Controller(VEH, thrust_limits=True, priorities=[["heave"]], wrench_weights="acceleration")
    # the C checks behind the Python ones: a matrix the Python check cannot see (Python
    # passes exact symmetry; a pivot within 64 EPS of the largest diagonal is C's refusal)
    near = np.eye(6)
    near[0, 1] = near[1, 0] = 1.0 - 1e-17  # rounds to 1.0: singular
    with pytest.raises((ValueError, ControllerError)):
        Controller(VEH, thrust_limits=True, wrench_weights=near)


def test_allocator_with_a_full_s_reports_b_in_vehicle_units() -> None:
    a = Allocator(VEH, wrench_weights="acceleration")
    b = Allocator(VEH)
    # B recovered from U B by a triangular solve: relative rounding cond(U) EPS ~ 1e-15
    np.testing.assert_allclose(a.B, b.B, rtol=0.0, atol=1e-12)
    tau = np.array([3000.0, -500.0, 2500.0, 300.0, -2000.0, 400.0])  # saturates
    r = a.run(tau)
    assert r.iterations > 0
    np.testing.assert_allclose(r.tau_achieved, b.B @ r.thrust, rtol=0.0, atol=1e-9)
    # its own objective ||S (B T - tau)|| is no worse than S = I's answer's
    S = wrench_weight_matrix("acceleration", M)
    ri = b.run(tau)
    assert np.linalg.norm(S @ (r.tau_achieved - tau)) <= np.linalg.norm(
        S @ (ri.tau_achieved - tau)
    ) * (1.0 + 1e-12)


def test_current_step_on_the_path_with_the_default_weighting() -> None:
    """Issue 20's bounds for DOB-MPC on current_step with the scenario's settings: position
    RMS <= 5 mm and max <= 2 cm (3.3 / 10.8 mm measured; the run is deterministic, the
    bounds are the requirement, not a fit). With the letter's S = I the same run is 44 /
    162 mm: the weighting is what moves it, so S = I must stay above the bounds (a factor
    8 above the RMS bound measured; asserting the RMS above 2x the bound cannot pass by
    accident of rounding)."""
    sc = load_scenario("current_step")
    r = simulate(sc, "dob-mpc")
    m = r.metrics()
    assert m["position_error_rms"] <= 0.005
    assert m["position_error_max"] <= 0.020
    ident = dataclasses.replace(
        sc, allocation=dataclasses.replace(sc.allocation, wrench_weights="identity")
    )
    mi = simulate(ident, "dob-mpc").metrics()
    assert mi["position_error_rms"] > 2 * 0.005


def test_attitude_lengths_scale_the_rotation_rows_and_columns() -> None:
    """S(l) = L M^-1 L / max diag, L = diag(1, 1, 1, l_roll, l_pitch, l_yaw): the
    translation block is M^-1's, each rotation row and column is scaled by its length (the
    same relative rounding bound as the inverse's above), one number is all three."""
    ell = (0.7, 0.4, 3.0)
    S = wrench_weight_matrix("acceleration", M, attitude_length=ell)
    L = np.diag([1.0, 1.0, 1.0, *ell])
    ref = L @ np.linalg.inv(M) @ L
    assert np.array_equal(S, S.T)
    np.testing.assert_allclose(S * np.max(np.diag(ref)), ref, rtol=1e-12, atol=0.0)
    np.testing.assert_array_equal(wrench_weight_matrix("acceleration", M, attitude_length=0.5),
                                  wrench_weight_matrix("acceleration", M,
                                                       attitude_length=(0.5, 0.5, 0.5)))
    with pytest.raises(ValueError, match="attitude_length"):
        wrench_weight_matrix("acceleration", M, attitude_length=(1.0, 0.0, 1.0))
    # the controller's default with limits is the vehicle's lengths
    c = Controller(VEH, thrust_limits=True)
    one = dataclasses.replace(VEH, attitude_length=1.0)
    assert VEH.attitude_length != (1.0, 1.0, 1.0)
    u_veh = list(c.cdata.alloc.wrench_factor)
    u_one = list(Controller(one, thrust_limits=True).cdata.alloc.wrench_factor)
    assert u_veh != u_one


@pytest.mark.parametrize("bad", [0.0, -1.0, float("nan"), 101.0, [1.0, 1.0], [1.0] * 4, True,
                                 "long"])
def test_bad_attitude_lengths_are_refused_naming_the_field(bad: object) -> None:
    with pytest.raises(ConfigError) as exc:
        attitude_lengths(bad, "allocation.attitude_length")
    assert exc.value.field == "allocation.attitude_length"
    with pytest.raises(ConfigError) as exc:
        dataclasses.replace(VEH, attitude_length=bad)
    assert exc.value.field == "attitude_length"
    sc = load_scenario("current_step")
    with pytest.raises(ConfigError) as exc:
        scenario_replace(sc, **{"allocation.attitude_length": bad})
    assert exc.value.field == "allocation.attitude_length"


def test_vehicle_file_lengths_are_read_and_checked(tmp_path: Path) -> None:
    src = Path(VEH.source).read_text(encoding="utf-8")
    assert "attitude_length" in src
    bad = src.replace("    2.0,  # yaw, m per rad", "    -2.0,  # yaw, m per rad")
    assert bad != src
    f = tmp_path / "bad.toml"
    f.write_text(bad, encoding="utf-8")
    with pytest.raises(ConfigError) as exc:
        load_vehicle(f)
    assert exc.value.field == "allocation.attitude_length"
    sc = scenario_replace(load_scenario("current_step"), **{"allocation.attitude_length": 1.0})
    assert sc.allocation.attitude_length == (1.0, 1.0, 1.0)


def test_vehicle_lengths_are_the_trade_study_pick() -> None:
    """jiaolong.toml's attitude lengths are the minimax row of bench/alloc_weights.py's
    results (the rule its docstring states: least worst ratio to the best row, ties broken
    by the least departure from l = 1), run with this vehicle file; the study's own rows
    back the pick (recomputed here from the rows, not read from its summary)."""
    d = json.loads((RESULTS / "alloc_weights.json").read_text(encoding="utf-8"))
    assert tuple(d["vehicle_attitude_length"]) == VEH.attitude_length
    assert tuple(d["minimax"]["attitude_length"]) == VEH.attitude_length
    runs = ("current_step", "saturated cut", "cross-current cut")
    best = {r: min(row[r]["position_rms_m"] for row in d["rows"]) for r in runs}
    q = {row["allocation"]: [row[r]["position_rms_m"] / best[r] for r in runs]
         for row in d["rows"] if "attitude_length" in row and "method" not in row["keys"]}
    dep = {row["allocation"]: float(np.sum(np.abs(np.log(row["attitude_length"]))))
           for row in d["rows"] if row["allocation"] in q}
    pick = min(q, key=lambda k: (round(max(q[k]), 6), dep[k]))
    assert pick == d["minimax"]["allocation"]
    assert "(default)" in pick


def test_saturated_cut_within_twice_the_online_nmpc() -> None:
    """Issue 20: on the saturated cut of ``msvctl bench`` DOB-MPC's position RMS within 2x
    DOB-NMPC's. DOB-NMPC's figure is bench/results/nmpc_bench.json's (CasADi and IPOPT, a
    minute: ``msvctl bench``); DOB-MPC is run here, deterministic, and must be the same run
    as the results file's (relative 1e-9: the same C code and inputs, only the host's libm
    may differ in the last bits) and within 2x."""
    from msvctl.studies.bench import saturation_scenario

    d = json.loads((RESULTS / "nmpc_bench.json").read_text(encoding="utf-8"))["saturated"]
    sat = d["controllers"]
    res = simulate(saturation_scenario(d["duration_s"]), "dob-mpc")
    pos = np.linalg.norm(res.error()[:, :3], axis=1)
    rms = float(np.sqrt(np.mean(pos**2)))
    assert rms == pytest.approx(sat["dob-mpc"]["position_rms_m"], rel=1e-9)
    assert rms <= 2.0 * sat["dob-nmpc"]["position_rms_m"]
