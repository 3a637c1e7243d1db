"""Monte-Carlo campaigns (python/msvctl/studies/campaign.py, ``msvctl campaign``): small N,
short runs."""

from __future__ import annotations

import contextlib
import csv
import importlib.util
import io
import json
import math
import re
from pathlib import Path

import numpy as np
import pytest

import msvctl
from msvctl.cli.main import main
from msvctl.errors import ConfigError
from msvctl.scenario.scenario import CampaignSettings, load_scenario, scenario_replace
from msvctl.sim import metrics
from msvctl.sim.loop import SimulationError, simulate
from msvctl.studies import campaign as cmp
from toolcheck import require

PAPER = Path(msvctl.__file__).parent / "scenarios" / "paper.toml"
# A short slice of the letter's scenario keeps each run at a few milliseconds.
DURATION, SETTLE = 4.0, 1.0


def short_paper():
    return scenario_replace(load_scenario("paper"), duration=DURATION, settle_time=SETTLE)


@pytest.fixture(scope="module")
def sc():
    return short_paper()


@pytest.fixture(scope="module")
def short_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """paper.toml with the short duration, as a file for the command line."""
    text = PAPER.read_text()
    text, n1 = re.subn(r"(?m)^duration = .*$", f"duration = {DURATION}", text)
    text, n2 = re.subn(r"(?m)^settle_time = .*$", f"settle_time = {SETTLE}", text)
    assert n1 == n2 == 1
    p = tmp_path_factory.mktemp("scenario") / "short_paper.toml"
    p.write_text(text)
    return p


@pytest.fixture(scope="module")
def table_1(sc) -> cmp.CampaignResult:
    """Six runs, two controllers, in this process."""
    return cmp.campaign(sc, 6, seed=3, controllers=["dob-mpc", "i-mpc"], workers=1)


def csv_rows(text: str) -> list[dict[str, str]]:
    return list(csv.DictReader(io.StringIO(text)))


# ---------------------------------------------------------------------------------------
# The table does not depend on where it runs
# ---------------------------------------------------------------------------------------


def test_table_identical_across_worker_counts(sc, table_1, tmp_path: Path) -> None:
    res2 = cmp.campaign(
        sc, 6, seed=3, controllers=["dob-mpc", "i-mpc"], workers=2, chunk_size=2,
        out=tmp_path / "w2",
    )  # fmt: skip
    res2b = cmp.campaign(sc, 6, seed=3, controllers=["dob-mpc", "i-mpc"], workers=2, chunk_size=1)
    assert res2.csv_text() == table_1.csv_text() == res2b.csv_text()
    written = (tmp_path / "w2" / "runs.csv").read_bytes()
    assert written == table_1.csv_text().encode()
    rows = csv_rows(table_1.csv_text())
    assert [int(r["index"]) for r in rows] == list(range(6))
    assert all(r["status"] == "ok" for r in rows)
    # every run is different: draws and results
    assert len({r["seed"] for r in rows}) == 6
    assert len({r["dob-mpc_position_rms"] for r in rows}) == 6


def test_table_identical_on_dask_local_cluster(sc, table_1) -> None:
    require(
        importlib.util.find_spec("distributed") is not None,
        "Dask distributed is not installed (it comes with the test extra)",
    )
    res = cmp.campaign(sc, 6, seed=3, controllers=["dob-mpc", "i-mpc"], dask_local=2)
    assert res.csv_text() == table_1.csv_text()
    assert "Dask LocalCluster" in res.backend
    # an existing cluster, by its scheduler's address (one worker: chunks sized for it)
    import logging

    from distributed import LocalCluster

    with LocalCluster(
        n_workers=1, threads_per_worker=1, dashboard_address=None, silence_logs=logging.ERROR
    ) as cluster:
        res = cmp.campaign(
            sc, 6, seed=3, controllers=["dob-mpc", "i-mpc"], scheduler=cluster.scheduler_address
        )
    assert res.csv_text() == table_1.csv_text()
    assert cluster.scheduler_address in res.backend


# ---------------------------------------------------------------------------------------
# Seeds
# ---------------------------------------------------------------------------------------


def test_run_seeds_are_seedsequence_children() -> None:
    children = np.random.SeedSequence(42).spawn(5)
    for i, ch in enumerate(children):
        assert cmp.run_seed(42, i) == int(ch.generate_state(1, np.uint64)[0])
    with pytest.raises(ValueError, match="seed"):
        cmp.run_seed(-1, 0)
    with pytest.raises(ValueError, match="index"):
        cmp.run_seed(0, -1)


def test_row_depends_only_on_seed_and_index(sc, table_1) -> None:
    rows = csv_rows(table_1.csv_text())
    # run 4 alone, values formatted as runs.csv formats them, is the same row
    alone = cmp.run_row(sc, 4, seed=3, controllers=["dob-mpc", "i-mpc"])
    assert {c: cmp.format_value(alone.get(c)) for c in table_1.columns} == rows[4]
    # a shorter campaign with the same seed is a prefix of the longer one
    short = cmp.campaign(sc, 3, seed=3, controllers=["dob-mpc", "i-mpc"], workers=1)
    assert csv_rows(short.csv_text()) == rows[:3]
    # another campaign seed draws other runs
    other = cmp.campaign(sc, 3, seed=4, controllers=["dob-mpc", "i-mpc"], workers=1)
    other_rows = csv_rows(other.csv_text())
    assert all(a["seed"] != b["seed"] for a, b in zip(other_rows, rows[:3], strict=True))


def test_replay_reproduces_the_row(sc, table_1) -> None:
    row = table_1.rows[2]
    res = cmp.replay(sc, 2, seed=3, controller="i-mpc")
    m = res.metrics()
    assert m["position_error_rms"] == row["i-mpc_position_rms"]
    np.testing.assert_array_equal(m["rms_error"], [row[f"i-mpc_rms_{a}"] for a in cmp._AXES])
    # the run's scenario from its seed alone gives the same simulation
    sc2, draws = cmp.run_scenario(sc, row["seed"])
    assert simulate(sc2, "i-mpc").metrics()["position_error_rms"] == row["i-mpc_position_rms"]
    assert all(draws[k] == row[k] for k in draws)


# ---------------------------------------------------------------------------------------
# What a run draws
# ---------------------------------------------------------------------------------------


def test_draws_respect_the_campaign_settings(sc, table_1) -> None:
    cfg = sc.campaign
    if "campaign" not in sc.raw:  # no [campaign] table: the schema's defaults
        assert cfg == CampaignSettings()
    for r in table_1.rows:
        for g in cfg.groups:
            assert abs(r[f"scale_{g}"] - 1.0) <= cfg.percent / 100.0
        for j, a in enumerate(cmp._AXES):
            bound = cfg.position_offset if j < 3 else cfg.attitude_offset
            assert abs(r[f"offset_{a}"]) <= bound
        for i in range(3):  # paper.toml: one explicit harmonic entry of 3 harmonics
            assert 0.0 <= r[f"phase_d0_{i}"] < 2.0 * math.pi
    # the drawn scenario: the plant scaled, the start moved, the phases replaced
    r = table_1.rows[1]
    sc1, _ = cmp.run_scenario(sc, r["seed"])
    nominal = sc1.nominal_vehicle()
    plant = sc1.plant_vehicle(nominal)
    assert plant.mass == pytest.approx(nominal.mass * r["scale_mass"], rel=1e-15)
    np.testing.assert_allclose(
        plant.d_lin, nominal.d_lin * r["scale_damping"], rtol=1e-15
    )  # fmt: skip
    eta0, _ = sc1.initial_state()
    eta_base, _ = sc.initial_state()
    np.testing.assert_allclose(
        eta0 - eta_base, [r[f"offset_{a}"] for a in cmp._AXES], atol=1e-15
    )  # fmt: skip
    assert sc1.disturbance_config[0]["phases"] == [r[f"phase_d0_{i}"] for i in range(3)]
    assert sc1.disturbance_config[0]["omegas"] == sc.disturbance_config[0]["omegas"]


def test_settings_override_the_draws(sc) -> None:
    res = cmp.campaign(
        sc, 2, workers=1,
        settings={"percent": 0.0, "position_offset": 0.0, "attitude_offset": 0.0,
                  "disturbance": "fixed"},
    )  # fmt: skip
    assert not any(c.startswith("phase_") for c in res.columns)
    for r in res.rows:
        assert all(r[f"scale_{g}"] == 1.0 for g in res.settings.groups)
        assert all(r[f"offset_{a}"] == 0.0 for a in cmp._AXES)
    # nothing left to draw: every run is the nominal plant from the reference, the same run
    a, b = res.rows
    assert a["dob-mpc_position_rms"] == b["dob-mpc_position_rms"]
    nominal = simulate(scenario_replace(sc, uncertainty={"mode": "none"}), "dob-mpc")
    assert a["dob-mpc_position_rms"] == nominal.metrics()["position_error_rms"]
    # "scenario": the file's own [uncertainty] (paper: every group x 1.1), no scale columns
    res = cmp.campaign(sc, 1, workers=1, settings={"uncertainty": "scenario"})
    assert not any(c.startswith("scale_") for c in res.columns)


def test_sensor_noise_and_fault_times_are_drawn() -> None:
    sc = scenario_replace(
        load_scenario("thruster_failure"), duration=6.0, settle_time=1.0,
        events=[{"time": 3.0, "thrusters": ["T1"], "detection_delay": 0.5}],
        sensors={"seed": 1, "velocity": {"noise_std": 0.01}},
        campaign={"fault_time_jitter": 1.0},
    )  # fmt: skip
    res = cmp.campaign(sc, 3, workers=1)
    times = [r["fault_time_0"] for r in res.rows]
    assert all(2.0 <= t <= 4.0 for t in times) and len(set(times)) == 3
    seeds = set()
    for r in res.rows:
        sc_i, _ = cmp.run_scenario(sc, r["seed"])
        assert sc_i.events[0].time == r["fault_time_0"]
        seeds.add(sc_i.sensors.seed)
        run = simulate(sc_i, "dob-mpc")
        first = int(np.argmax(run.fault_mask != 0))
        assert run.t[first] >= r["fault_time_0"] - 1e-9 > run.t[first] - sc.dt
    assert len(seeds) == 3  # new sensor noise in every run


# ---------------------------------------------------------------------------------------
# A diverging run is a row, not an exception
# ---------------------------------------------------------------------------------------


def diverging_scenario():
    """A surge force of up to 1e8 N (phase drawn per run) against RK4 at 50 ms: the plant's
    quadratic damping makes the integration unstable where |cos(phase)| is large."""
    return scenario_replace(
        load_scenario("station_keeping"), duration=3.0, settle_time=0.5, plant_substeps=1,
        disturbance=[{
            "type": "harmonic", "omegas": [1e-3], "phases": [0.0],
            "cos_amplitudes": [[1e8, 0, 0, 0, 0, 0]], "sin_amplitudes": [[0, 0, 0, 0, 0, 0]],
        }],
    )  # fmt: skip


def test_diverging_run_is_recorded_not_raised(tmp_path: Path) -> None:
    sc = diverging_scenario()
    res = cmp.campaign(sc, 8, seed=1, workers=2, out=tmp_path)
    statuses = [r["status"] for r in res.rows]
    assert "diverged" in statuses and "ok" in statuses, statuses
    for r in res.rows:
        sc_i, _ = cmp.run_scenario(sc, r["seed"])
        if r["status"] == "diverged":
            assert "plant step" in r["dob-mpc_message"]
            assert r["dob-mpc_position_rms"] is None
            with pytest.raises(SimulationError):
                simulate(sc_i, "dob-mpc")
        else:
            assert r["status"] == "ok" and r["dob-mpc_message"] == ""
            assert math.isfinite(r["dob-mpc_position_rms"])
    rows = csv_rows((tmp_path / "runs.csv").read_text())
    bad = [r for r in rows if r["status"] == "diverged"]
    assert bad and all(r["dob-mpc_position_rms"] == "" for r in bad)
    summary = (tmp_path / "summary.md").read_text()
    counts = res.status_counts("dob-mpc")
    assert f"| dob-mpc | {counts['ok']} | {counts['diverged']} | 0 | 0 |" in summary
    assert "Runs that did not finish" in summary


# ---------------------------------------------------------------------------------------
# Output files
# ---------------------------------------------------------------------------------------


def test_outputs_summary_plots_and_worst_run(sc, tmp_path: Path) -> None:
    res = cmp.campaign(sc, 5, seed=7, controllers=["dob-mpc", "i-mpc"], workers=1, out=tmp_path)
    for name in ("runs.csv", "summary.md", "hist.png", "box.png", "replay.json"):
        assert (tmp_path / name).stat().st_size > 0, name
    assert (tmp_path / "hist.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    rep = json.loads((tmp_path / "replay.json").read_text())
    for kind in ("dob-mpc", "i-mpc"):
        v = res.values(kind, "position_rms")
        worst = int(np.argmax(v))
        assert rep[kind]["index"] == res.rows[worst]["index"]
        assert rep[kind]["replayed_position_rms"] == v.max()
        saved = np.load(tmp_path / f"worst_{kind}.npz")
        assert str(saved["controller"]) == kind
        err = metrics.tracking_error(saved["eta"], saved["eta_r"])
        keep = saved["t"][:-1] >= SETTLE
        pos = np.linalg.norm(err[:-1][keep, :3], axis=1)
        assert float(np.sqrt(np.mean(pos**2))) == pytest.approx(v.max(), rel=1e-12)
        assert f"--replay {rep[kind]['index']}" in rep[kind]["command"]
    summary = (tmp_path / "summary.md").read_text()
    assert f"msvctl {msvctl.__version__}" in summary
    v = res.values("dob-mpc", "position_rms")
    cells = [f"{x:.4g}" for x in (*np.percentile(v, cmp.PERCENTILES), v.max())]
    assert "| dob-mpc | position_rms | m | " + " | ".join(cells) + " |" in summary


def test_eta_progress_writes_counts_and_eta() -> None:
    now = [100.0]
    buf = io.StringIO()
    p = cmp.EtaProgress("campaign x", buf, min_interval=0.0, clock=lambda: now[0])
    p.update(0, 10)
    for done in range(1, 11):
        now[0] += 0.5  # 0.5 s per run: after k runs, (10 - k) x 0.5 s left
        p.update(done, 10)
    p.close()
    lines = buf.getvalue().splitlines()
    assert lines[0] == "[campaign x]   0% 0/10, ETA -"
    assert "[campaign x]  40% 4/10, ETA 3 s" in lines  # 2 s for 4 runs, 6 to go
    assert lines[-1] == "[campaign x] 100% 10/10, done in 5.0 s"
    assert len(lines) == 11  # one line per 10 % (not a terminal)


# ---------------------------------------------------------------------------------------
# Bad input
# ---------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("table", "field"),
    [
        ({"percent": 100.0}, "campaign.percent"),
        ({"percent": -1.0}, "campaign.percent"),
        ({"attitude_offset": 0.6}, "campaign.attitude_offset"),
        ({"position_offset": "far"}, "campaign.position_offset"),
        ({"groups": ["mass", "hull"]}, "campaign.groups"),
        ({"uncertainty": "gaussian"}, "campaign.uncertainty"),
        ({"disturbance": "none"}, "campaign.disturbance"),
        ({"fault_time_jitter": -2.0}, "campaign.fault_time_jitter"),
        ({"spread": 5.0}, "campaign.spread"),
    ],
)
def test_campaign_table_errors_name_the_field(sc, table, field) -> None:
    with pytest.raises(ConfigError) as exc:
        scenario_replace(sc, campaign=table)
    assert exc.value.field == field


def test_api_argument_errors(sc) -> None:
    for kwargs, name in (
        ({"runs": 0}, "runs"),
        ({"runs": 2, "workers": 0}, "workers"),
        ({"runs": 2, "controllers": ["pid"]}, "controllers"),
        ({"runs": 2, "controllers": []}, "controllers"),
        ({"runs": 2, "seed": -3}, "seed"),
        ({"runs": 2, "dask_local": 2, "scheduler": "tcp://x:1"}, "dask_local"),
        ({"runs": 2, "settings": {"percent": 200.0}}, "campaign.percent"),
    ):
        with pytest.raises(ValueError, match=name):
            cmp.campaign(sc, **kwargs)


def run_cli(argv: list[str]) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = main(argv)
    return rc, out.getvalue(), err.getvalue()


def test_cli_campaign_and_replay(short_file: Path, tmp_path: Path) -> None:
    d = tmp_path / "c"
    rc, out, err = run_cli(
        ["campaign", str(short_file), "--runs", "3", "--workers", "2", "--seed", "5",
         "--set", "percent=5", "--out", str(d)]
    )  # fmt: skip
    assert rc == 0, err
    assert "3 ok" in out and "3 runs in" in out
    assert "100% 3/3" in err  # the progress line
    rows = csv_rows((d / "runs.csv").read_text())
    assert len(rows) == 3
    assert all(abs(float(r["scale_mass"]) - 1.0) <= 0.05 for r in rows)
    # the Python API with the same settings writes the same table
    res = cmp.campaign(short_file, 3, seed=5, workers=1, settings={"percent": 5.0})
    assert res.csv_text() == (d / "runs.csv").read_text()
    # --replay: run 1 alone, saved, with the row's numbers
    rc, out, err = run_cli(
        ["campaign", str(short_file), "--seed", "5", "--set", "percent=5", "--replay", "1",
         "--out", str(d)]
    )  # fmt: skip
    assert rc == 0, err
    assert (d / "replay_1_dob-mpc.npz").is_file()
    assert f"run seed {rows[1]['seed']}" in out
    assert f"position_rms {rows[1]['dob-mpc_position_rms']}" in out
    # the command that replay.json gives for the worst run names its settings
    rep = json.loads((d / "replay.json").read_text())
    assert "--set percent=5.0" in rep["dob-mpc"]["command"]


def _leftovers(parent: Path) -> list[str]:
    return [p.name for p in parent.iterdir() if ".partial" in p.name or ".old-" in p.name]


@pytest.mark.parametrize("where", ["runs", "outputs"])
def test_cli_interrupted_campaign_leaves_no_folder(
    short_file: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, where: str
) -> None:
    """Ctrl-C during the runs or while the outputs are written: exit 130, no DIR at all."""
    if where == "runs":
        def hook(self, done: int, total: int) -> None:
            if done >= 1:
                raise KeyboardInterrupt
        monkeypatch.setattr(cmp.EtaProgress, "update", hook)
    else:  # the worst run is simulated again after runs.csv is written
        def boom(*args, **kwargs):
            raise KeyboardInterrupt
        monkeypatch.setattr(cmp, "replay", boom)
    d = tmp_path / "c"
    rc, out, err = run_cli(["campaign", str(short_file), "--runs", "3", "--workers", "1",
                            "--out", str(d)])  # fmt: skip
    assert rc == 130 and err.endswith("msvctl: interrupted\n"), err
    assert "Traceback" not in err and out == ""
    assert not d.exists()  # nothing under DIR that could pass for a finished campaign
    assert not _leftovers(tmp_path)


def test_cli_campaign_out_folder_convention(short_file: Path, tmp_path: Path) -> None:
    """--out as msvctl run: checked first, --force for other files, replays join the run."""
    base = ["campaign", str(short_file), "--runs", "2", "--workers", "1", "--quiet"]
    d = tmp_path / "c"
    d.mkdir()
    (d / "notes.txt").write_text("mine")
    rc, _, err = run_cli([*base, "--out", str(d)])
    assert rc == 2 and "--force" in err and "notes.txt" in err
    assert sorted(p.name for p in d.iterdir()) == ["notes.txt"]  # refused before running
    rc, _, err = run_cli([*base, "--out", str(d), "--force"])
    assert rc == 0, err
    manifest = json.loads((d / "msvctl-run.json").read_text())
    assert manifest["command"] == "campaign" and manifest["runs"] == 2
    assert {"runs.csv", "summary.md", "replay.json", "worst_dob-mpc.npz"} <= set(
        manifest["files"]
    )
    assert (d / "notes.txt").read_text() == "mine"
    # a replay adds its file to the finished campaign (atomically) ...
    rc, _, err = run_cli(["campaign", str(short_file), "--replay", "1", "--out", str(d)])
    assert rc == 0, err
    manifest = json.loads((d / "msvctl-run.json").read_text())
    assert "replay_1_dob-mpc.npz" in manifest["files"] and (d / "replay_1_dob-mpc.npz").is_file()
    assert not _leftovers(d)
    # ... so that a new campaign into the folder replaces all of the old one
    rc, _, err = run_cli([*base, "--seed", "1", "--out", str(d), "--force"])
    assert rc == 0, err
    assert not (d / "replay_1_dob-mpc.npz").exists() and (d / "notes.txt").is_file()
    assert json.loads((d / "msvctl-run.json").read_text())["seed"] == 1
    # a file as --out is refused, replay or not
    f = tmp_path / "file"
    f.write_text("x")
    for args in (base, ["campaign", str(short_file), "--replay", "0"]):
        rc, _, err = run_cli([*args, "--out", str(f)])
        assert rc == 2 and "is a file" in err


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--runs", "0"], "--runs"),
        (["--runs", "many"], "--runs"),
        ([], "--runs: required"),
        (["--runs", "2", "--workers", "0"], "--workers"),
        (["--runs", "2", "--seed", "-1"], "--seed"),
        (["--runs", "2", "--controllers", "pid"], "--controllers"),
        (["--runs", "2", "--dask-local", "2", "--scheduler", "tcp://h:1"], "not allowed"),
        (["--runs", "2", "--set", "percent=150"], "--set percent: must be < 100"),
        (["--runs", "2", "--set", "bogus=1"], "--set bogus: unknown key"),
        (["--runs", "2", "--set", "percent"], "--set: expected KEY=VALUE"),
    ],
)
def test_cli_bad_input_exits_2(short_file: Path, tmp_path: Path, args, message) -> None:
    rc, _, err = run_cli(["campaign", str(short_file), "--out", str(tmp_path), *args])
    assert rc == 2
    assert message in err
    assert "Traceback" not in err
    assert not (tmp_path / "runs.csv").exists()


def test_cli_unknown_scenario_exits_2(tmp_path: Path) -> None:
    rc, _, err = run_cli(["campaign", "no_such_scenario", "--runs", "2", "--out", str(tmp_path)])
    assert rc == 2 and "msvctl: error:" in err and "no_such_scenario" in err


def test_cli_help_lists_every_option(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("COLUMNS", "200")
    rc, out, _ = run_cli(["campaign", "--help"])
    assert rc == 0
    for word in ("--runs", "--workers", "--dask-local", "--scheduler", "--seed",
                 "--controllers", "--set", "--out", "--replay", "--quiet", "runs.csv"):
        assert word in out, word
    rc, out, _ = run_cli(["--help"])
    assert rc == 0 and "campaign" in out
