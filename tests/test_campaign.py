"""Monte-Carlo campaigns (python/msvctl/studies/campaign.py, ``msvctl campaign``): small N,
short runs."""

from __future__ import annotations

import contextlib
import csv
import dataclasses
import importlib.util
import io
import json
import math
import re
from pathlib import Path

import numpy as np
import pytest

import msvctl
from msvctl.cli.main import _campaign_overrides, main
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
        campaign={"fault_time_jitter": 1.0, "groups": ["added_mass", "damping"]},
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
        campaign={"groups": ["added_mass", "damping", "restoring"]},  # thrust limits: no mass
        disturbance=[{
            "type": "harmonic", "omegas": [1e-3], "phases": [0.0],
            "cos_amplitudes": [[1e8, 0, 0, 0, 0, 0]], "sin_amplitudes": [[0, 0, 0, 0, 0, 0]],
        }],
    )  # fmt: skip


def test_diverging_run_is_recorded_not_raised(tmp_path: Path) -> None:
    sc = diverging_scenario()
    res = cmp.campaign(sc, 8, seed=1, workers=2, out=tmp_path)
    statuses = [r["status"] for r in res.rows]
    # the runs that finish are pushed far off by up to 1e8 N: lost, by [checks]
    assert "diverged" in statuses and "lost" in statuses, statuses
    for r in res.rows:
        sc_i, _ = cmp.run_scenario(sc, r["seed"])
        if r["status"] == "diverged":
            assert "plant step" in r["dob-mpc_message"]
            assert r["dob-mpc_position_rms"] is None
            with pytest.raises(SimulationError):
                simulate(sc_i, "dob-mpc")
        else:
            assert r["status"] == "lost" and "lost the vehicle" in r["dob-mpc_message"]
            assert math.isfinite(r["dob-mpc_position_rms"])
    rows = csv_rows((tmp_path / "runs.csv").read_text())
    bad = [r for r in rows if r["status"] == "diverged"]
    assert bad and all(r["dob-mpc_position_rms"] == "" for r in bad)
    summary = (tmp_path / "summary.md").read_text()
    counts = res.status_counts("dob-mpc")
    c = counts
    assert f"| dob-mpc | {c['lost']} | {c['ok']} | {c['diverged']} | 0 | 0 |" in summary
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


# ---------------------------------------------------------------------------------------
# Lost runs (issue 18): the scenario's [checks], counted apart
# ---------------------------------------------------------------------------------------


def _lossy(sc, table_1):
    """``sc`` with [checks] position_rms between the 3rd and 4th smallest DOB-MPC position
    RMS of table_1 (six distinct values: test_table_identical_across_worker_counts), so
    that three of its six runs lose the vehicle; the checks do not change a simulation."""
    v = sorted(r["dob-mpc_position_rms"] for r in table_1.rows)
    threshold = 0.5 * (v[2] + v[3])
    return scenario_replace(sc, checks={"position_rms": threshold}), threshold


def test_lost_runs_are_counted_apart_and_kept_out_of_the_percentiles(
    sc, table_1, tmp_path: Path
) -> None:
    lossy, threshold = _lossy(sc, table_1)
    res = cmp.campaign(lossy, 6, seed=3, controllers=["dob-mpc", "i-mpc"], workers=1,
                       out=tmp_path)  # fmt: skip
    lost_idx = []
    for r, r0 in zip(res.rows, table_1.rows, strict=True):
        for kind in ("dob-mpc", "i-mpc"):
            pos = r0[f"{kind}_position_rms"]
            assert r[f"{kind}_position_rms"] == pos  # the same simulation
            assert r[f"{kind}_status"] == ("lost" if pos > threshold else "ok")
            if r[f"{kind}_status"] == "lost":
                assert "checks.position_rms" in r[f"{kind}_message"]
        first = next((r[f"{k}_status"] for k in res.controllers if r[f"{k}_status"] != "ok"),
                     "ok")  # fmt: skip
        assert r["status"] == first
        if r["dob-mpc_status"] == "lost":
            lost_idx.append(r["index"])
    assert len(lost_idx) == 3
    counts = res.status_counts("dob-mpc")
    assert counts["lost"] == 3 and counts["ok"] == 3
    # the percentiles are over the ok runs only: the three below the threshold
    ok = sorted(x for x in (r["dob-mpc_position_rms"] for r in res.rows) if x <= threshold)
    assert sorted(res.values("dob-mpc", "position_rms")) == ok
    summary = (tmp_path / "summary.md").read_text()
    cells = [f"{x:.4g}" for x in (*np.percentile(ok, cmp.PERCENTILES), max(ok))]
    assert "| dob-mpc | position_rms | m | " + " | ".join(cells) + " |" in summary
    # lost runs first: their section opens the summary, each run listed with its reason
    assert summary.index("## Lost runs") < summary.index("## Settings") < summary.index(
        "## Status") < summary.index("## Percentiles")  # fmt: skip
    assert "- dob-mpc: 3 of 6 runs lost the vehicle" in summary
    for i in lost_idx:
        assert f"- run {i} (run seed {res.rows[i]['seed']}): dob-mpc: dob-mpc lost" in summary
    assert "| dob-mpc | 3 | 3 | 0 | 0 | 0 |" in summary
    data = json.loads((tmp_path / "summary.json").read_text())
    assert next(iter(data)) == "lost"
    assert [e["index"] for e in data["lost"] if e["controller"] == "dob-mpc"] == lost_idx
    assert data["statuses"]["dob-mpc"]["lost"] == 3
    # the worst run to replay is a lost one (the largest position RMS of the runs that ran)
    rep = json.loads((tmp_path / "replay.json").read_text())
    assert rep["dob-mpc"]["status"] == "lost"
    assert rep["dob-mpc"]["position_rms"] == max(r["dob-mpc_position_rms"] for r in res.rows)


def test_cli_prints_the_lost_runs_first(sc, table_1, short_file: Path, tmp_path: Path) -> None:
    _, threshold = _lossy(sc, table_1)
    f = tmp_path / "lossy.toml"
    f.write_text(short_file.read_text() + f"\n[checks]\nposition_rms = {threshold!r}\n")
    rc, out, err = run_cli(["campaign", str(f), "--runs", "6", "--seed", "3", "--workers", "1",
                            "--quiet", "--out", str(tmp_path / "c")])  # fmt: skip
    assert rc == 0, err
    lines = out.splitlines()
    assert lines[0].startswith("LOST: dob-mpc lost the vehicle in 3 of 6 runs"), out
    assert lines[1].startswith("dob-mpc: 3 lost, 3 ok; position RMS of the ok runs"), out


# ---------------------------------------------------------------------------------------
# A mass drawn against thrust limits: refused unless trimmed
# ---------------------------------------------------------------------------------------


def _upward_capacity(veh) -> float:
    """The thrusters' largest upward force: sum over thrusters of |u_z| x limit (the
    jiaolong: 2 x 872.8 N vertical + 4 x 872.8 N x sin 20 deg / sqrt 2 stern = 2.59 kN)."""
    u = veh.thruster_dir / np.linalg.norm(veh.thruster_dir, axis=1, keepdims=True)
    return float(np.sum(np.abs(u[:, 2]) * np.maximum(veh.thrust_max, -veh.thrust_min)))


@pytest.mark.parametrize(
    ("settings", "field", "percent"),
    [
        ({}, "campaign.groups", 10.0),  # the defaults draw "mass" at 10 %
        ({"percent": 5.0}, "campaign.groups", 5.0),  # the example docs/campaign.md had
        ({"uncertainty": "coefficients", "mass_percent": 2.0}, "campaign.mass_percent", 2.0),
    ],
)
def test_mass_drawn_against_thrust_limits_is_refused(settings, field, percent) -> None:
    sc = load_scenario("current_step")  # thrust_limits = true
    veh = sc.nominal_vehicle()
    for call in (lambda: cmp.campaign(sc, 1, workers=1, settings=settings),
                 lambda: cmp.run_scenario(sc, 1, settings),
                 lambda: cmp.check_settings(sc, cmp._settings(sc, settings))):  # fmt: skip
        with pytest.raises(ConfigError) as exc:
            call()
        assert exc.value.field == field
        msg = exc.value.message
        assert f"{percent / 100.0 * veh.weight / 1e3:.1f} kN" in msg  # 5 %: 10.8 kN
        assert f"{_upward_capacity(veh) / 1e3:.1f} kN of vertical thrust" in msg  # 2.6 kN
        assert "thrust_limits = true" in msg and "trim = true" in msg
    # the scenario's own random [uncertainty] with "mass" is refused the same way
    own = scenario_replace(
        sc, uncertainty={"mode": "random", "percent": 3.0, "seed": 1, "groups": ["mass"]}
    )
    with pytest.raises(ConfigError) as exc:
        cmp.run_scenario(own, 1, {"uncertainty": "scenario"})
    assert exc.value.field == "uncertainty.groups"


def test_cli_refuses_the_mass_draw_before_writing(tmp_path: Path) -> None:
    d = tmp_path / "c"
    # the example docs/campaign.md had (current_step has thrust limits)
    argv = ["campaign", "current_step", "--runs", "200", "--controllers", "all", "--seed", "7",
            "--set", "percent=5", "--out", str(d)]  # fmt: skip
    rc, out, err = run_cli(argv)
    assert rc == 2 and out == "" and "Traceback" not in err
    assert "msvctl: error: campaign.groups: draws the mass (+-5 %)" in err
    assert "10.8 kN" in err and "trim = true" in err
    assert not d.exists()


def test_trim_draws_the_buoyancy_with_the_mass() -> None:
    sc = load_scenario("current_step")
    nominal = sc.nominal_vehicle()
    ratio = nominal.buoyancy / nominal.weight  # 1: neutrally buoyant (vehicle file)
    for settings in (
        {"percent": 5.0, "trim": True},
        {"uncertainty": "coefficients", "mass_percent": 5.0, "trim": True},
    ):
        sc_i, draws = cmp.run_scenario(sc, 11, settings)
        plant = sc_i.plant_vehicle(nominal)
        s = draws["scale_mass"]
        assert s != 1.0 and abs(s - 1.0) <= 0.05
        assert plant.mass == pytest.approx(nominal.mass * s, rel=1e-15)
        w = nominal.weight * s * draws.get("scale_restoring", 1.0)
        assert plant.weight == pytest.approx(w, rel=1e-15)
        assert plant.buoyancy == pytest.approx(plant.weight * ratio, rel=1e-15)  # W = B
    # groups without "mass", or the mass not drawn (0 %): nothing to trim, accepted
    cmp.run_scenario(sc, 11, {"groups": ["added_mass", "damping"]})
    cmp.run_scenario(sc, 11, {"percent": 0.0})
    # without thrust limits (the letter's scenario) the untrimmed mass draw stays allowed
    paper = load_scenario("paper")
    sc_i, draws = cmp.run_scenario(paper, 11)
    plant = sc_i.plant_vehicle(paper.nominal_vehicle())
    b = paper.nominal_vehicle().buoyancy * draws["scale_restoring"]  # "restoring": W and B
    assert plant.buoyancy == pytest.approx(b, rel=1e-15)
    assert plant.weight == pytest.approx(b * draws["scale_mass"], rel=1e-15)  # a net weight


# ---------------------------------------------------------------------------------------
# Per-coefficient draws: the plant perturbed as drawn, the controller nominal
# ---------------------------------------------------------------------------------------

COEF = {"uncertainty": "coefficients", "mass_percent": 3.0, "trim": True}


def test_each_coefficient_is_drawn_on_its_own_in_the_plant(sc) -> None:
    cfg = cmp._settings(sc, COEF)
    sc_i, d = cmp.run_scenario(sc, 5, COEF)
    nominal = sc.nominal_vehicle()
    truth = sc_i.plant_vehicle(nominal)
    # the controller's model is the nominal vehicle, untouched
    np.testing.assert_array_equal(sc_i.nominal_vehicle().added_mass, nominal.added_mass)
    np.testing.assert_array_equal(sc_i.nominal_vehicle().thruster_dir, nominal.thruster_dir)
    axes = cmp._AXES
    # added mass: each diagonal coefficient times its own factor, the rest zero as nominal
    am = [d[f"scale_added_mass_{a}"] for a in axes]
    np.testing.assert_allclose(np.diag(truth.added_mass), np.diag(nominal.added_mass) * am,
                               rtol=1e-15)  # fmt: skip
    off = ~np.eye(6, dtype=bool)
    np.testing.assert_array_equal(truth.added_mass[off], nominal.added_mass[off])
    for key in ("d_lin", "d_quad"):
        f = np.array([d[f"scale_{key}_{a}"] for a in axes])
        np.testing.assert_allclose(getattr(truth, key), getattr(nominal, key) * f, rtol=1e-15)
    factors = {
        "added_mass": (am, cfg.added_mass_percent),
        "d_lin": ([d[f"scale_d_lin_{a}"] for a in axes], cfg.damping_percent),
        "d_quad": ([d[f"scale_d_quad_{a}"] for a in axes], cfg.damping_percent),
        "gain": ([d[f"gain_{t}"] for t in nominal.thruster_names], cfg.thruster_gain_percent),
    }
    for name, (f, percent) in factors.items():
        f = np.asarray(f)
        assert np.all(np.abs(f - 1.0) <= percent / 100.0), name
        assert len(set(f.tolist())) == len(f), name  # each drawn on its own
    assert truth.mass == pytest.approx(nominal.mass * d["scale_mass"], rel=1e-15)
    np.testing.assert_allclose(truth.inertia_cg, nominal.inertia_cg * d["scale_mass"],
                               rtol=1e-15)  # fmt: skip
    # CG offset in the plant
    off_cg = np.array([d[f"cg_offset_{a}"] for a in "xyz"])
    np.testing.assert_allclose(truth.r_g - nominal.r_g, off_cg, atol=1e-15)
    assert np.all(np.abs(off_cg) <= np.array(cfg.cg_offset)) and np.all(off_cg != 0.0)
    # misalignment: the angle between nominal and true thrust axis is the drawn tilt
    for i, t in enumerate(nominal.thruster_names):
        u, v = nominal.thruster_dir[i], truth.thruster_dir[i]
        # atan2(|u x v|, u . v) is accurate at small angles (arccos is not)
        angle = math.degrees(math.atan2(np.linalg.norm(np.cross(u, v)), float(u @ v)))
        assert angle == pytest.approx(d[f"tilt_{t}"], abs=1e-9)  # float64 rounding, << 1e-9
        assert 0.0 <= d[f"tilt_{t}"] <= cfg.misalignment
        assert np.linalg.norm(v) == pytest.approx(np.linalg.norm(u), rel=1e-15)  # a rotation
    np.testing.assert_allclose(truth.thruster_gain, factors["gain"][0], rtol=0)


def test_the_plant_applies_gain_and_tilt_in_its_thrust_matrix(sc) -> None:
    from msvctl.model.plant import Plant
    from msvctl.model.vehicle import _mass_matrix

    sc_i, _ = cmp.run_scenario(sc, 5, COEF)
    nominal = sc.nominal_vehicle()
    truth = sc_i.plant_vehicle(nominal)
    assert np.all(truth.thruster_gain != 1.0)
    plant = Plant(truth, nominal)
    for i in range(nominal.n_thrusters):
        u = truth.thruster_dir[i] / np.linalg.norm(truth.thruster_dir[i])
        col = truth.thruster_gain[i] * np.concatenate([u, np.cross(truth.thruster_pos[i], u)])
        got = np.array([plant._p.B_t[r][i] for r in range(6)])
        np.testing.assert_allclose(got, col, rtol=1e-14, atol=1e-14)
        # and in the dynamics: 1 kN on thruster i moves nu_dot by M_t^-1 B_t[:, i] x 1 kN
        eta, nu = np.zeros(6), np.zeros(6)
        e = np.zeros(nominal.n_thrusters)
        e[i] = 1000.0
        a1, _ = plant.accel(eta, nu, e, np.zeros(6))
        a0, _ = plant.accel(eta, nu, np.zeros_like(e), np.zeros(6))
        np.testing.assert_allclose(a1 - a0, np.linalg.solve(_mass_matrix(truth), col) * 1e3,
                                   rtol=1e-10, atol=1e-12)  # fmt: skip


def test_zero_spreads_give_the_nominal_plant_and_a_gain_alone_changes_the_run(sc) -> None:
    still = {"position_offset": 0.0, "attitude_offset": 0.0, "disturbance": "fixed"}
    zero = {**still, "uncertainty": "coefficients", "added_mass_percent": 0.0,
            "damping_percent": 0.0, "thruster_gain_percent": 0.0, "misalignment": 0.0,
            "cg_offset": [0.0, 0.0, 0.0]}  # fmt: skip
    row = cmp.run_row(sc, 0, settings=zero)
    nominal = simulate(scenario_replace(sc, uncertainty={"mode": "none"}), "dob-mpc")
    assert row["dob-mpc_position_rms"] == nominal.metrics()["position_error_rms"]
    gain = cmp.run_row(sc, 0, settings={**zero, "thruster_gain_percent": 10.0})
    assert gain["dob-mpc_position_rms"] != row["dob-mpc_position_rms"]
    # the streams do not shift with the spreads: the same added-mass draw either way
    a = cmp.run_scenario(sc, 9, {"uncertainty": "coefficients"})[1]
    b = cmp.run_scenario(sc, 9, {"uncertainty": "coefficients", "damping_percent": 0.0})[1]
    assert all(a[f"scale_added_mass_{x}"] == b[f"scale_added_mass_{x}"] for x in cmp._AXES)
    assert all(b[f"scale_d_lin_{x}"] == 1.0 for x in cmp._AXES)


# ---------------------------------------------------------------------------------------
# Statistics: Wilson intervals, best controller, the letter's ordering
# ---------------------------------------------------------------------------------------


def test_wilson_interval_against_hand_derived_values() -> None:
    # z = 1.959964 (95 %), z^2 = 3.841459. k = 5, n = 10: p = 0.5, the centre is 0.5 and
    # the half width z sqrt(p (1 - p) / n + z^2 / 4 n^2) / (1 + z^2 / n)
    # = 1.959964 x sqrt(0.025 + 0.0096036) / 1.3841459 = 1.959964 x 0.1860205 / 1.3841459
    # = 0.2634069: [0.2365931, 0.7634069] (the tabulated Wilson interval of 5 / 10).
    lo, hi = cmp.wilson_interval(5, 10, 0.95)
    assert lo == pytest.approx(0.2365931, abs=1e-7) and hi == pytest.approx(0.7634069, abs=1e-7)
    # k = 0: p = 0, the interval is [0, z^2 / (n + z^2)] = [0, 3.841459 / 13.841459]
    # = [0, 0.2775328]; k = n mirrors it: [n / (n + z^2), 1] = [0.7224672, 1]
    assert cmp.wilson_interval(0, 10, 0.95) == (0.0, pytest.approx(0.2775328, abs=1e-7))
    assert cmp.wilson_interval(10, 10, 0.95) == (pytest.approx(0.7224672, abs=1e-7), 1.0)
    # k = 1, n = 4: p = 1/4, centre (0.25 + 0.4801824) / 1.9603647 = 0.3724727, half width
    # 1.959964 sqrt(0.046875 + 0.0600228) / 1.9603647 = 1.959964 x 0.3269523 / 1.9603647
    # = 0.3268854: [0.0455873, 0.6993582]
    lo, hi = cmp.wilson_interval(1, 4, 0.95)
    assert lo == pytest.approx(0.0455873, abs=1e-6) and hi == pytest.approx(0.6993582, abs=1e-6)
    assert cmp.wilson_interval(0, 0) == (0.0, 1.0)
    for bad in ((3, 2), (-1, 2), (1, -1)):
        with pytest.raises(ValueError):
            cmp.wilson_interval(*bad)
    with pytest.raises(ValueError, match="confidence"):
        cmp.wilson_interval(1, 2, 1.0)


def _row(values: dict[str, tuple[str, float | None]]) -> dict[str, object]:
    r: dict[str, object] = {}
    for k, (status, v) in values.items():
        r[f"{k}_status"] = status
        for a in cmp._AXES:
            r[f"{k}_rms_{a}"] = v
    return r


def test_ordering_stats_rank_kept_before_lost_before_failed() -> None:
    kinds = ("dob-mpc", "i-mpc", "dob-smc")
    rows = [
        _row({"dob-mpc": ("ok", 1.0), "dob-smc": ("ok", 2.0), "i-mpc": ("ok", 3.0)}),  # holds
        _row({"dob-mpc": ("ok", 2.0), "dob-smc": ("ok", 1.0), "i-mpc": ("ok", 3.0)}),
        # a lost DOB-MPC ranks after the runs that kept the vehicle, whatever its error
        _row({"dob-mpc": ("lost", 0.5), "dob-smc": ("ok", 2.0), "i-mpc": ("ok", 3.0)}),
        # a DOB-SMC that did not finish ranks after a lost I-MPC
        _row({"dob-mpc": ("ok", 1.0), "dob-smc": ("diverged", None), "i-mpc": ("lost", 5.0)}),
    ]
    st = cmp.ordering_stats(rows, kinds, confidence=0.95)
    lo, hi = cmp.wilson_interval(1, 4, 0.95)
    for a in cmp._AXES:
        assert {k: v["count"] for k, v in st["best"][a].items()} == {
            "dob-mpc": 2, "i-mpc": 0, "dob-smc": 2}  # fmt: skip
        h = st["ordering"][a]
        assert (h["count"], h["runs"], h["low"], h["high"]) == (1, 4, lo, hi)
        assert h["order"] == ["dob-mpc", "dob-smc", "i-mpc"]  # the letter's Table 1
        assert h["verdict"] == "undecided"  # [4.6 %, 69.9 %] straddles 50 %
    assert st["ordering"]["all"]["count"] == 1
    # a tie is no one's win
    tie = [_row({"dob-mpc": ("ok", 1.0), "dob-smc": ("ok", 1.0), "i-mpc": ("ok", 3.0)})]
    st = cmp.ordering_stats(tie * 20, kinds)
    assert st["best"]["x"]["dob-mpc"]["count"] == st["best"]["x"]["dob-smc"]["count"] == 0
    assert st["ordering"]["x"]["count"] == 0 and st["ordering"]["x"]["verdict"] == "fails"
    md = cmp.ordering_markdown(st)
    assert "| x | 0 of 20: 0.0 [0.0, 16.1] | fails |" in md  # 3.841 / 23.841 = 16.1 %


# ---------------------------------------------------------------------------------------
# docs/campaign.md's results files are what their commands give (bench/campaign_ordering.py)
# ---------------------------------------------------------------------------------------

ROOT = Path(__file__).resolve().parents[1]


def _bench_ordering():
    spec = importlib.util.spec_from_file_location(
        "campaign_ordering", ROOT / "bench" / "campaign_ordering.py"
    )
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.mark.parametrize("name", ["example_trim", "coefficients"])
def test_docs_tables_are_generated_from_the_results_file(name: str) -> None:
    bench = _bench_ordering()
    summary = json.loads((ROOT / "bench" / "results" / f"campaign_{name}" / "summary.json")
                         .read_text())  # fmt: skip
    docs = (ROOT / "docs" / "campaign.md").read_text()
    # the tables themselves: tests/test_docs_tables.py (tools/docs_tables.py renders them)
    assert docs.count(f"<!-- generated: campaign-{name} ") == 1
    # the file is what that command gives: its settings, and numbers that agree
    argv = bench.CAMPAIGNS[name]
    sc = load_scenario(argv[0])
    sets = [argv[i + 1] for i, a in enumerate(argv) if a == "--set"]
    cfg = cmp._settings(sc, _campaign_overrides(sets))  # as the command line reads them
    assert summary["settings"] == json.loads(json.dumps(dataclasses.asdict(cfg)))
    assert summary["seed"] == int(argv[argv.index("--seed") + 1]) and summary["runs"] >= 100
    n = summary["runs"]
    for kind, counts in summary["statuses"].items():
        assert sum(counts.values()) == n
        assert counts["lost"] == sum(e["controller"] == kind for e in summary["lost"])
    st = summary["statistics"]
    shares = [*(v for per in st["best"].values() for v in per.values()),
              *st["ordering"].values()]  # fmt: skip
    for v in shares:
        assert v["runs"] == n and v["share"] == v["count"] / n
        assert (v["low"], v["high"]) == cmp.wilson_interval(v["count"], n, st["confidence"])
    for per in st["best"].values():
        assert sum(v["count"] for v in per.values()) <= n  # one best per draw at most
    # the page's words about the tables
    assert summary["statuses"]["dob-smc"]["lost"] == n  # "loses the vehicle in every run"
    assert st["ordering"]["all"]["verdict"] == "fails"
    if name == "example_trim":
        assert "it loses the vehicle in every run" in docs
    else:
        assert "DOB-SMC loses the vehicle again in every run" in docs
        assert "on z I-MPC is best in a quarter of the draws" in docs
        z = st["best"]["z"]["i-mpc"]
        assert z["low"] <= 0.25 <= z["high"]  # "a quarter", at the Wilson level
        assert any(v["dob-mpc"]["count"] < n for v in st["best"].values())  # "not in every"
