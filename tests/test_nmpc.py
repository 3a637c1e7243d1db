"""The online NMPC peers (msvctl.control.nmpc: kinds "nmpc", "dob-nmpc") and ``msvctl bench``.

CasADi is an optional extra ([nmpc], also in [test]): without it these tests skip, and
fail under CI=true (toolcheck). The closed-loop tests use CasADi's virtual machine
(``codegen = false``): compiling the generated C takes minutes on this machine, once per
cache; bench/ and docs/nmpc.md measure the compiled solver.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

import msvctl
from msvctl import model
from msvctl.control.nmpc import casadi_available, casadi_model, nominal_matrices
from msvctl.errors import ConfigError
from msvctl.scenario.nmpc_settings import parse_nmpc
from msvctl.scenario.scenario import load_scenario, scenario_replace
from msvctl.sim.loop import simulate
from toolcheck import require

SLICE = 4.0  # s of the paper spiral per closed-loop test (80 NMPC steps)


@pytest.fixture
def casadi() -> None:
    """Skip (fail under CI=true) without CasADi."""
    require(casadi_available(), "casadi is not installed (pip install '.[nmpc]')")


def _paper(**changes: object) -> msvctl.Scenario:
    sc = load_scenario("paper")
    return scenario_replace(sc, duration=SLICE, settle_time=0.0, nmpc={"codegen": False}, **changes)


def test_casadi_model_matches_c_model(casadi: None) -> None:
    """f(x, T, W) = [J(eta) nu; M^-1 (B T + W - n(eta, nu))] with J, M, B, n from C."""
    veh = msvctl.load_vehicle("jiaolong")
    M, B = nominal_matrices(veh)
    Mc, Bc = model.mass_matrix(veh), model.thruster_matrix(veh)
    eps = np.finfo(float).eps
    assert np.abs(M - Mc).max() <= 8 * eps * np.abs(Mc).max()
    assert np.abs(B - Bc).max() <= 8 * eps
    f = casadi_model(veh)
    rng = np.random.default_rng(7)
    for _ in range(50):
        eta = np.concatenate([rng.normal(0, 10, 3), rng.uniform(-1.2, 1.2, 3)])
        nu = np.concatenate([rng.normal(0, 1.5, 3), rng.normal(0, 0.3, 3)])
        T = rng.normal(0, 900, veh.n_thrusters)
        W = rng.normal(0, 500, 6)
        xd = np.asarray(f(np.concatenate([eta, nu]), T, W)).ravel()
        eta_dot = model.J(eta) @ nu
        nu_dot = np.linalg.solve(Mc, Bc @ T + W - model.residual(veh, eta, nu))
        # the same formulas in a different order: a few ulps of the largest term
        scale_e = np.abs(model.J(eta)).max() * np.abs(nu).max()
        assert np.abs(xd[:6] - eta_dot).max() <= 64 * eps * scale_e
        terms = np.abs(Bc @ T).max() + np.abs(W).max() + np.abs(model.residual(veh, eta, nu)).max()
        assert np.abs(xd[6:] - nu_dot).max() <= 1e3 * eps * terms / np.linalg.eigvalsh(Mc).min()


def test_nmpc_tracks_the_spiral_on_the_nominal_plant(casadi: None) -> None:
    """On the exact model (no uncertainty, no disturbance) the NMPC tracks the spiral.

    Bound: the NMPC is given the letter's Taylor prediction (15) of the reference, whose
    distance from the true spiral at tau is at most tau^3/6 R w^3 per horizontal axis; its
    RMS over the horizon is R w^3 Tp^3 / (6 sqrt 7). Tracking the predicted reference
    closer than the prediction is worth cannot be asked; tracking it worse than that
    means the optimisation failed (metres for a wrong model or sign). And on the exact
    model the NMPC, which optimises objective (9) that the explicit law approximates
    with r_c = 0, must not track worse than the explicit DOB-MPC.
    """
    sc = _paper(uncertainty={"mode": "none"}, disturbance=[])
    ref = sc.reference_config
    jerk = float(ref["radius"]) * float(ref["omega"]) ** 3
    bound = jerk * sc.controller.Tp**3 / (6.0 * math.sqrt(7.0))
    res = simulate(sc, "nmpc")
    explicit = simulate(sc, "dob-mpc")
    rms = res.rms()
    assert np.all(res.status == 0)
    assert rms[0] < bound and rms[1] < bound
    pos = float(np.linalg.norm(rms[:3]))
    assert pos < float(np.linalg.norm(explicit.rms()[:3]))


def test_dob_nmpc_beats_nmpc_under_the_paper_disturbance(casadi: None) -> None:
    """With the paper's 10 % heavier plant and harmonic disturbance, W_hat from the NDOB
    removes most of the NMPC's model error: position RMS at least halved, and every
    thrust finite."""
    sc = _paper()
    plain = simulate(sc, "nmpc")
    dob = simulate(sc, "dob-nmpc")
    for r in (plain, dob):
        assert np.all(np.isfinite(r.thrust)) and np.all(r.status == 0)
    p_plain = float(np.linalg.norm(plain.rms()[:3]))
    p_dob = float(np.linalg.norm(dob.rms()[:3]))
    assert p_dob < 0.5 * p_plain
    assert np.any(dob.w_hat != 0.0) and np.all(plain.w_hat == 0.0)


def test_nmpc_settings_are_validated() -> None:
    s = parse_nmpc({"thrust_weight": 2e-6, "q": 3.0})
    assert s.thrust_weight == 2e-6 and s.q == (3.0,) * 6
    with pytest.raises(ConfigError, match=r"nmpc\.thrust_weigth"):
        parse_nmpc({"thrust_weigth": 1.0})
    with pytest.raises(ConfigError, match=r"nmpc\.thrust_weight"):
        parse_nmpc({"thrust_weight": -1.0})
    with pytest.raises(ConfigError, match=r"nmpc\.hessian"):
        parse_nmpc({"hessian": "bfgs"})
    with pytest.raises(ConfigError, match=r"nmpc\.q"):
        parse_nmpc({"q": [1.0, 2.0]})
    with pytest.raises(ConfigError, match=r"nmpc\.rk4_substeps"):
        scenario_replace(load_scenario("paper"), nmpc={"rk4_substeps": 0})


def test_nmpc_rejects_bad_input_like_the_c_step(casadi: None) -> None:
    """A non-finite measurement: ControllerError (MSV_E_NONFINITE) from the input check with
    the zero-thrust safe output, no solve, and in the SIL zero thrust logged at exactly the
    refused samples (the same contract as the C controllers)."""
    from msvctl.control.factory import controller_for
    from msvctl.errors import ControllerError

    sc = _paper()
    ctrl = controller_for(sc, "nmpc")
    z = np.zeros(6)
    with pytest.raises(ControllerError) as exc:
        ctrl.step(np.full(6, np.nan), z, z, z, z)
    assert exc.value.status_name == "MSV_E_NONFINITE"
    safe = exc.value.output  # type: ignore[attr-defined]
    assert safe.thrust.shape == (ctrl.n_thrusters,) and np.all(safe.thrust == 0.0)
    assert ctrl.solve_times == []  # refused before any optimisation

    # the SIL: the velocity sensor drops out (NaN) over [0.5, 0.65) s = samples 10, 11, 12
    sc = scenario_replace(
        _paper(), duration=1.0,
        sensors={"dropouts": [{"channels": ["velocity"], "kind": "nan",
                               "windows": [[0.5, 0.65]]}]},
    )
    res = simulate(sc, "nmpc")
    bad = np.flatnonzero(res.status != 0)
    assert bad.tolist() == [10, 11, 12], res.status
    assert np.all(res.thrust[bad] == 0.0)  # the safe output, logged
    good = np.setdiff1d(np.arange(res.status.size), bad)
    # every accepted sample solved and applied a thrust (the spiral needs several kN)
    assert np.all(np.abs(res.thrust[good]).max(axis=1) > 0.0)


def test_bench_cli_runs_briefly(
    casadi: None, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from msvctl.cli.main import main

    out = tmp_path / "bench.json"
    rc = main(
        [
            "bench",
            "--duration",
            "0.5",
            "--sat-duration",
            "0.5",
            "--no-codegen",
            "--quiet",
            "--json",
            str(out),
        ]
    )
    text = capsys.readouterr().out
    assert rc == 0
    for label in (
        "explicit DOB-MPC",
        "explicit MPC, no observer",
        "online NMPC",
        "online DOB-NMPC",
        "time ratio",
        "Saturated steps",
    ):
        assert label in text
    data = json.loads(out.read_text())
    ctrl = data["controllers"]
    assert set(ctrl) == {"dob-mpc", "mpc", "nmpc", "dob-nmpc"}
    for k, v in ctrl.items():
        assert v["steps"] == 10, k
        assert 0.0 < v["median_us"] <= v["p99_us"] <= v["max_us"]
    # one IPOPT solve is many C steps (each ratio of medians > 1)
    assert all(r > 1.0 for r in data["ratios"].values())
    # the markdown beside the JSON is what was printed (docs/nmpc.md takes it)
    md = out.with_suffix(".md").read_text()
    assert md.strip() and md.strip() in text


def test_run_cli_accepts_nmpc(casadi: None, tmp_path: Path) -> None:
    from msvctl.cli.main import main

    text = Path(load_scenario("paper").source or "").read_text()
    text = text.replace("duration = 100.0", "duration = 0.5")
    text = text.replace("settle_time = 10.0", "settle_time = 0.0")
    scen = tmp_path / "short.toml"
    scen.write_text(text + "\n[nmpc]\ncodegen = false\n")
    rc = main(
        ["run", str(scen), "--controller", "dob-nmpc", "--out", str(tmp_path / "o"), "--quiet"]
    )
    assert rc == 0
    assert (tmp_path / "o" / "report.md").is_file()


def test_nmpc_keeps_thrust_limits_and_faults(casadi: None) -> None:
    """With thrust limits the limits are constraints of the NLP: a 5 m position error asks
    for far more than the limits, the thrust stays inside them and the saturated ones are
    flagged; a failed thruster gives exactly zero."""
    from msvctl.control.factory import controller_for

    sc = scenario_replace(load_scenario("current_step"), nmpc={"codegen": False})
    assert sc.thrust_limits
    veh = sc.nominal_vehicle()
    ctrl = controller_for(sc, "nmpc")
    eta_r, eta_dot_r, eta_ddot_r = sc.reference().evaluate(0.0)
    eta = eta_r + np.array([5.0, -5.0, 5.0, 0.0, 0.0, 0.0])
    out = ctrl.step(eta, np.zeros(6), eta_r, eta_dot_r, eta_ddot_r)
    assert np.all(out.thrust <= veh.thrust_max) and np.all(out.thrust >= veh.thrust_min)
    assert out.sat_mask != 0
    assert ctrl.set_faults([0]) == 0  # 7 thrusters still span the 6 DOF
    out = ctrl.step(eta, np.zeros(6), eta_r, eta_dot_r, eta_ddot_r)
    assert out.thrust[0] == 0.0 and not out.sat_mask & 1
    assert np.all(out.thrust <= veh.thrust_max) and np.all(out.thrust >= veh.thrust_min)


def test_nlp_size_is_docs_nmpc_figure(casadi: None) -> None:
    """docs/nmpc.md's "812 variables, 492 equality constraints" is the size of the NLP the
    controller builds for `paper` (N = Tp / h shooting intervals: 12 (N + 1) states and
    n N thrusts; 12 (N + 1) equalities: the initial state and N interval ends)."""
    from msvctl.control.factory import controller_for

    ctrl = controller_for(_paper(), "nmpc")
    solver = ctrl._prob.solver  # type: ignore[attr-defined]
    nx, ng = int(solver.size1_in("x0")), int(solver.size1_in("lbg"))
    N, n = ctrl.N, ctrl.n_thrusters  # type: ignore[attr-defined]
    assert (nx, ng) == (12 * (N + 1) + n * N, 12 * (N + 1))
    doc = " ".join((Path(__file__).resolve().parents[1] / "docs" / "nmpc.md").read_text().split())
    assert f"{nx} variables, {ng} equality constraints" in doc
