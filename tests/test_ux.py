"""What a new user trips over (issue 11): clean one-line errors with the right exit status,
interruptions that leave no folder looking finished, saved runs that load back, one TOML
reader, warnings for a controller that lost the vehicle."""

from __future__ import annotations

import contextlib
import io
import json
import os
import re
import signal
import subprocess
import sys
import time
import tracemalloc
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import msvctl
from msvctl.cli.main import EXIT_INTERRUPTED, Progress, main
from msvctl.cli.output import MANIFEST
from msvctl.errors import ConfigError, MsvError
from msvctl.model.vehicle import load_vehicle
from msvctl.scenario.scenario import load_scenario, run_memory, scenario_replace
from msvctl.sim.checks import lost_vehicle
from msvctl.sim.loop import SimResult, load_run, simulate
from msvctl.studies import paper as harness
from msvctl.studies import report
from msvctl.studies.seatable import shorten

REPO = Path(__file__).resolve().parents[1]
SCENARIOS = REPO / "python" / "msvctl" / "scenarios"
VEHICLES = REPO / "python" / "msvctl" / "vehicles"


def run_cli(argv: list[str]) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = main(argv)
    return rc, out.getvalue(), err.getvalue()


def one_line_error(stderr: str) -> None:
    assert stderr.startswith("msvctl"), stderr
    assert stderr.count("\n") == 1, stderr  # one line
    assert "Traceback" not in stderr


def _edited(tmp_path: Path, name: str, pattern: str, replacement: str, extra: str = "") -> Path:
    text = (SCENARIOS / f"{name}.toml").read_text(encoding="utf-8")
    text, n = re.subn(pattern, replacement, text, count=1)
    assert n == 1, pattern
    path = tmp_path / f"{name}_edited.toml"
    path.write_text(text + extra, encoding="utf-8")
    return path


def _short(tmp_path: Path, name: str = "paper", duration: float = 5.0, extra: str = "") -> Path:
    """A bundled scenario cut to ``duration`` s (settle_time 0)."""
    path = _edited(tmp_path, name, r"(?m)^duration = .*$", f"duration = {duration}", extra)
    text = re.sub(r"(?m)^settle_time = .*$", "settle_time = 0.0", path.read_text())
    path.write_text(text, encoding="utf-8")
    return path


def _no_partial_left(parent: Path) -> None:
    left = [p.name for p in parent.iterdir() if ".partial-" in p.name or ".old-" in p.name]
    assert not left, left


# ------------------------------------------------------------------ absurd duration, dt


@pytest.mark.parametrize(
    ("pattern", "replacement"),
    [(r"(?m)^duration = .*$", "duration = 1.0e9"), (r"(?m)^dt = .*$", "dt = 1e-9")],
)
def test_absurd_run_length_is_refused_before_allocating(
    tmp_path: Path, pattern: str, replacement: str
) -> None:
    """Today: numpy's _ArrayMemoryError traceback ("Unable to allocate 149. GiB")."""
    path = _edited(tmp_path, "paper", pattern, replacement)
    t0 = time.perf_counter()
    rc, _, stderr = run_cli(["run", str(path), "--out", str(tmp_path / "o"), "--quiet"])
    assert time.perf_counter() - t0 < 30.0  # refused, not attempted
    assert rc == 2
    one_line_error(stderr)
    assert stderr.startswith("msvctl: error: duration: ")
    assert "dt = " in stderr and "limit" in stderr and "memory" in stderr
    assert not (tmp_path / "o").exists()


def test_memory_limit_key_sets_the_limit(tmp_path: Path) -> None:
    sc = load_scenario("paper")
    need = run_memory(sc.n_steps, sc.plant_substeps)
    ok = scenario_replace(sc, log={"memory_limit": 1.01 * need})
    assert ok.log.memory_limit == pytest.approx(1.01 * need)
    with pytest.raises(ConfigError) as info:
        scenario_replace(sc, log={"memory_limit": 0.99 * need})
    assert info.value.field == "duration" and "log.memory_limit" in str(info.value)


@pytest.mark.parametrize("name", ["paper", "noisy_sensors"])
def test_memory_estimate_bounds_what_a_run_allocates(name: str) -> None:
    """run_memory is what the refusal compares: an upper bound of the run's peak (tracemalloc
    counts numpy's buffers), and not loose by more than a factor 3 (else it refuses runs that
    fit)."""
    sc = load_scenario(name)
    sc = scenario_replace(sc, duration=40.0 * sc.dt * 50, settle_time=0.0)  # 2000 steps
    tracemalloc.start()
    try:
        res = simulate(sc, "dob-mpc")
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    need = run_memory(sc.n_steps, sc.plant_substeps, res.thrust.shape[1])
    assert peak <= need <= 3.0 * peak, (peak, need)


# --------------------------------------------------------------------- [log] every


def test_log_every_keeps_every_kth_sample(tmp_path: Path) -> None:
    sc = scenario_replace(load_scenario("paper"), duration=10.0, settle_time=0.0)
    full = simulate(sc, "dob-mpc")
    k = 5
    dec = simulate(scenario_replace(sc, log={"every": k}), "dob-mpc")
    assert dec.meta["log_every"] == k and "log_every" not in full.meta
    assert len(dec.t) == len(dec.thrust) + 1 == sc.n_steps // k + 1
    for name in ("t", "eta", "nu", "eta_r", "eta_dot_r"):  # t_0, t_k, ..., t_N
        np.testing.assert_array_equal(getattr(dec, name), getattr(full, name)[::k])
    for name in ("thrust", "tau", "w_hat", "w_true", "sat_mask", "status", "eta_meas"):
        np.testing.assert_array_equal(getattr(dec, name), getattr(full, name)[::k])
    np.testing.assert_array_equal(dec.t_steps, full.t_steps[::k])
    a = full.save(tmp_path / "full.npz").stat().st_size
    b = dec.save(tmp_path / "dec.npz").stat().st_size
    assert b < a / (k - 1)  # the saved run shrinks with k


def test_log_every_must_divide_the_steps() -> None:
    sc = load_scenario("paper")  # 2000 steps
    with pytest.raises(ConfigError) as info:
        scenario_replace(sc, log={"every": 3})
    assert info.value.field == "log.every" and "2000" in str(info.value)
    with pytest.raises(ConfigError) as info:
        scenario_replace(sc, log={"every": 0})
    assert info.value.field == "log.every"
    with pytest.raises(ConfigError) as info:
        scenario_replace(sc, log={"evry": 4})
    assert info.value.field == "log.evry" and "did you mean 'every'" in str(info.value)


# ---------------------------------------------------------------- bad command-line values


@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (["run", "station_keeping", "--seed", "-5"], "--seed"),
        (["run", "station_keeping", "--seed", "five"], "--seed"),
        (["run", "station_keeping", "--controller", "pid"], "--controller"),
        (["paper", "--bogus"], "--bogus"),
        (["sea", "--duration", "abc"], "--duration"),
        (["plot"], "RUN.npz"),
    ],
)
def test_bad_command_line_values_one_line_exit_2(
    argv: list[str], needle: str, tmp_path: Path
) -> None:
    rc, _, stderr = run_cli([*argv, "--out", str(tmp_path / "o")])
    assert rc == 2
    one_line_error(stderr)
    assert needle in stderr and "--help" in stderr
    assert not (tmp_path / "o").exists()


def test_negative_seed_in_a_subprocess_no_traceback(tmp_path: Path) -> None:
    """Today: a traceback ending in ``ValueError: expected non-negative integer``."""
    p = subprocess.run(
        [sys.executable, "-m", "msvctl", "run", "station_keeping", "--seed", "-5"],
        capture_output=True, text=True, cwd=tmp_path, timeout=120, check=False,
    )
    assert p.returncode == 2
    one_line_error(p.stderr)
    assert "--seed" in p.stderr and "-5" in p.stderr
    assert not (tmp_path / "results").exists()


# --------------------------------------------------------------------------- Ctrl-C


def _interrupt_at(monkeypatch: pytest.MonkeyPatch, label: str, fraction: float) -> None:
    """Progress hook that raises KeyboardInterrupt once ``label`` reaches ``fraction``."""
    original = Progress.__call__

    def hook(self: Progress, lab: str, frac: float) -> None:
        original(self, lab, frac)
        if lab == label and frac >= fraction:
            raise KeyboardInterrupt

    monkeypatch.setattr(Progress, "__call__", hook)


def test_ctrl_c_in_paper_exits_130_and_leaves_no_folder(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Today: a KeyboardInterrupt traceback, and figures without report.md in --out."""
    _interrupt_at(monkeypatch, "i-mpc", 0.5)  # DOB-MPC done, I-MPC half-way
    out = tmp_path / "paper"
    rc, stdout, stderr = run_cli(["paper", "--out", str(out)])
    assert rc == EXIT_INTERRUPTED == 130
    assert stderr.endswith("msvctl: interrupted\n") and "Traceback" not in stderr
    assert stdout == ""
    assert not out.exists()
    _no_partial_left(tmp_path)


def test_ctrl_c_keeps_an_earlier_run_intact(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    sc = _short(tmp_path)
    out = tmp_path / "o"
    rc, _, _ = run_cli(["run", str(sc), "--controller", "i-mpc", "--out", str(out), "--quiet"])
    assert rc == 0
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    _interrupt_at(monkeypatch, "dob-smc", 0.5)
    rc, _, stderr = run_cli(["run", str(sc), "--controller", "dob-smc", "--out", str(out)])
    assert rc == 130 and stderr.endswith("msvctl: interrupted\n")
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before  # the old run, whole
    _no_partial_left(tmp_path)


def _signal_paper(tmp_path: Path, sig: signal.Signals) -> tuple[int, str, Path]:
    """``msvctl paper --out DIR`` in a subprocess, ``sig`` sent once its I-MPC run has
    started; (exit status, the stderr after the signal, DIR)."""
    out = tmp_path / "paper"
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    proc = subprocess.Popen(
        [sys.executable, "-m", "msvctl", "paper", "--out", str(out)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=tmp_path, env=env,
    )
    lines = []
    try:
        assert proc.stderr is not None
        for line in proc.stderr:  # non-terminal stderr: one line per run start and end
            lines.append(line)
            if line.startswith("[i-mpc]"):
                break
        proc.send_signal(sig)
        _, rest = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert any(x.startswith("[i-mpc]") for x in lines), lines  # it was running
    return proc.returncode, rest, out


def test_sigint_to_msvctl_paper_subprocess(tmp_path: Path) -> None:
    """A real Ctrl-C (SIGINT) in the middle of ``msvctl paper``: exit 130, one line, and no
    folder that looks finished (no --out at all; the temporary one removed)."""
    code, rest, out = _signal_paper(tmp_path, signal.SIGINT)
    assert code == 130, rest
    assert rest.endswith("msvctl: interrupted\n") and "Traceback" not in rest
    assert rest.count("\n") <= 2  # at most the progress line's end and the message
    assert not out.exists()
    _no_partial_left(tmp_path)


# --------------------------------------------------------------------------- --out


def test_out_pointing_at_a_file_is_refused_before_simulating(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Today: the simulations run first, then the write fails."""

    def no_sim(*args: object, **kwargs: object) -> None:
        raise AssertionError("simulated before checking --out")

    from msvctl.studies import seatable

    monkeypatch.setattr(harness, "simulate", no_sim)
    monkeypatch.setattr(seatable, "simulate", no_sim)
    blocker = tmp_path / "file.txt"
    blocker.write_text("mine", encoding="utf-8")
    for argv in (["paper"], ["run", "paper"], ["sea", "--scenarios", "dropouts"]):
        rc, _, stderr = run_cli([*argv, "--out", str(blocker), "--quiet"])
        assert rc == 2, argv
        one_line_error(stderr)
        assert "is a file" in stderr and str(blocker) in stderr
    assert blocker.read_text(encoding="utf-8") == "mine"


def test_reused_out_replaces_the_earlier_run(tmp_path: Path) -> None:
    """Today: the old run's files stay beside the new report."""
    sc = _short(tmp_path)
    out = tmp_path / "o"
    assert run_cli(["run", str(sc), "--controller", "all", "--out", str(out), "--quiet"])[0] == 0
    assert (out / "dob-smc.npz").is_file() and (out / "rms.md").is_file()
    assert run_cli(["run", str(sc), "--controller", "i-mpc", "--out", str(out),
                    "--quiet"])[0] == 0  # fmt: skip
    names = {p.name for p in out.iterdir()}
    assert "dob-smc.npz" not in names and "rms.md" not in names and "i-mpc.npz" in names
    manifest = json.loads((out / MANIFEST).read_text(encoding="utf-8"))
    assert sorted(manifest["files"]) == sorted(names - {MANIFEST})
    assert manifest["msvctl"] == msvctl.__version__ and manifest["command"] == "run"


def test_out_with_other_files_needs_force(tmp_path: Path) -> None:
    sc = _short(tmp_path)
    out = tmp_path / "o"
    assert run_cli(["run", str(sc), "--controller", "dob-smc", "--out", str(out),
                    "--quiet"])[0] == 0  # fmt: skip
    (out / "notes.txt").write_text("mine", encoding="utf-8")
    rc, _, stderr = run_cli(["run", str(sc), "--controller", "i-mpc", "--out", str(out),
                             "--quiet"])  # fmt: skip
    assert rc == 2
    one_line_error(stderr)
    assert "notes.txt" in stderr and "--force" in stderr
    assert (out / "dob-smc.npz").is_file()  # untouched
    rc, _, _ = run_cli(["run", str(sc), "--controller", "i-mpc", "--out", str(out), "--quiet",
                        "--force"])  # fmt: skip
    assert rc == 0
    names = {p.name for p in out.iterdir()}
    assert "notes.txt" in names and "i-mpc.npz" in names and "dob-smc.npz" not in names
    assert (out / "notes.txt").read_text(encoding="utf-8") == "mine"
    _no_partial_left(tmp_path)


def test_out_dot_writes_into_the_working_directory(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """``--out .``: the working directory is written into, never renamed away; an earlier
    run there is still replaced file by file."""
    sc = _short(tmp_path)
    work = tmp_path / "work"
    work.mkdir()
    monkeypatch.chdir(work)
    for kind in ("dob-smc", "i-mpc"):
        assert run_cli(["run", str(sc), "--controller", kind, "--out", ".", "--quiet"])[0] == 0
        assert Path.cwd() == work and work.is_dir()
    names = {p.name for p in work.iterdir()}
    assert "i-mpc.npz" in names and "dob-smc.npz" not in names and MANIFEST in names
    _no_partial_left(tmp_path)


# ----------------------------------------------------------------- did you mean


def test_misspelt_required_key_names_the_typo(tmp_path: Path) -> None:
    """Today: only "duration: missing (required)"."""
    path = _edited(tmp_path, "paper", r"(?m)^duration = ", "durration = ")
    rc, _, stderr = run_cli(["run", str(path), "--quiet", "--out", str(tmp_path / "o")])
    assert rc == 2
    one_line_error(stderr)
    assert "duration: missing" in stderr
    assert "'durration'" in stderr and "did you mean 'duration'" in stderr


@pytest.mark.parametrize(
    ("pattern", "replacement", "field", "meant"),
    [
        (r"(?m)^settle_time = ", "settle_tme = ", "settle_tme", "settle_time"),
        (r"(?m)^k_s = .*$", "k_s = 0.5\nk_sss = 1.0", "controller.k_sss", "k_s"),
        (r"(?m)^\[uncertainty\]", "[uncertainity]", "uncertainity", "uncertainty"),
    ],
)
def test_unknown_key_gets_a_did_you_mean(
    tmp_path: Path, pattern: str, replacement: str, field: str, meant: str
) -> None:
    path = _edited(tmp_path, "paper", pattern, replacement)
    with pytest.raises(ConfigError) as info:
        load_scenario(path)
    assert info.value.field == field
    assert f"did you mean {meant!r}" in str(info.value)


def test_unrelated_unknown_key_gets_no_suggestion(tmp_path: Path) -> None:
    path = _edited(tmp_path, "paper", r"(?m)^k_s = .*$", "k_s = 0.5\ncolour = 1.0")
    with pytest.raises(ConfigError) as info:
        load_scenario(path)
    assert info.value.field == "controller.colour"
    assert str(info.value).startswith("controller.colour: unknown key (in")


def test_vehicle_errors_share_the_scenario_wording(tmp_path: Path) -> None:
    """One TOML reader: vehicle files go through _config.ConfigTable (no own _Parser), so
    their errors read as the scenarios' do."""
    import msvctl.model.vehicle as vehicle_module

    assert not hasattr(vehicle_module, "_Parser")
    text = (VEHICLES / "jiaolong.toml").read_text(encoding="utf-8")
    bad = tmp_path / "v.toml"
    bad.write_text(text.replace("mass = 22000.0", "mas = 22000.0", 1), encoding="utf-8")
    with pytest.raises(ConfigError) as info:
        load_vehicle(bad)
    assert info.value.field == "rigid_body.mass"
    assert info.value.message.startswith("missing (required)")
    assert "did you mean 'mass'" in info.value.message
    bad.write_text(text.replace("gravity = 9.81", "gravity = 9.81\ngravty = 9.8", 1),
                   encoding="utf-8")
    with pytest.raises(ConfigError) as info:
        load_vehicle(bad)
    assert str(info.value).startswith(
        "environment.gravty: unknown key; did you mean 'gravity'?"
    )


# ----------------------------------------------------------------- a lost vehicle


def test_lost_vehicle_warns_on_the_console_and_in_the_report(tmp_path: Path) -> None:
    """DOB-SMC with the letter's sign() under real limits (realistic_dive): saturated all
    the time. The warning says so on the console and in the report, naming the checks."""
    sc = _short(tmp_path, "realistic_dive", 60.0)
    out = tmp_path / "o"
    rc, _, stderr = run_cli(["run", str(sc), "--controller", "all", "--out", str(out),
                             "--quiet"])  # fmt: skip
    assert rc == 0
    warnings = [x for x in stderr.splitlines() if x.startswith("msvctl: warning: ")]
    assert len(warnings) == 1, stderr
    assert "dob-smc lost the vehicle" in warnings[0]
    # the checks the run fails are named: saturated all the time; metres off the path no
    # longer since the acceleration-space allocation (issue 20), so position only if so
    m = simulate(load_scenario(sc), "dob-smc").metrics()
    checks = load_scenario(sc).checks
    assert "checks.saturation_fraction" in warnings[0]
    assert ("checks.position_rms" in warnings[0]) == (
        float(m["position_error_rms"]) > checks.position_rms)
    text = (out / "report.md").read_text(encoding="utf-8")
    assert "## Warnings" in text and "dob-smc lost the vehicle" in text
    assert "dob-mpc lost" not in text and "i-mpc lost" not in text


def test_lost_vehicle_thresholds_come_from_the_scenario(tmp_path: Path) -> None:
    sc = shorten(load_scenario("realistic_dive"), 60.0)
    res = simulate(sc, "dob-smc")
    m = res.metrics()
    assert lost_vehicle(res, sc.checks) is not None
    pos, sat = float(m["position_error_rms"]), float(m["saturation_fraction"])
    loose = scenario_replace(sc, checks={"position_rms": 2.0 * pos, "saturation_fraction": 1.0})
    assert lost_vehicle(res, loose.checks) is None
    only_pos = scenario_replace(sc, checks={"position_rms": 0.5 * pos,
                                            "saturation_fraction": 1.0})  # fmt: skip
    why = lost_vehicle(res, only_pos.checks)
    assert why is not None and "position" in why and "limit" not in why
    assert sat > sc.checks.saturation_fraction
    with pytest.raises(ConfigError) as info:
        scenario_replace(sc, checks={"saturation_fraction": 1.5})
    assert info.value.field == "checks.saturation_fraction"


# ------------------------------------------------------------------ saved runs


def _assert_same_run(a: SimResult, b: SimResult) -> None:
    import dataclasses

    for f in dataclasses.fields(SimResult):
        x, y = getattr(a, f.name), getattr(b, f.name)
        if isinstance(x, np.ndarray):
            assert isinstance(y, np.ndarray), f.name
            assert x.dtype == y.dtype and x.shape == y.shape, f.name
            np.testing.assert_array_equal(x, y, err_msg=f.name)
        elif f.name == "meta":
            assert json.loads(json.dumps(x)) == y, f.name
        else:
            assert x == y, f.name


def test_load_run_round_trips_every_array_and_meta(tmp_path: Path) -> None:
    """Today: nothing loads a saved run back."""
    res = simulate(shorten(load_scenario("two_thruster_failure"), 30.0), "dob-mpc")
    assert res.meta["faults"] and res.wall_time > 0.0  # there is meta to lose
    back = msvctl.load_run(res.save(tmp_path / "run.npz"))
    _assert_same_run(res, back)
    np.testing.assert_array_equal(back.rms(), res.rms())
    assert back.metrics()["lost_axes"] == res.metrics()["lost_axes"]


def test_load_run_keeps_array_meta(tmp_path: Path) -> None:
    res = simulate(scenario_replace(load_scenario("paper"), duration=2.0, settle_time=0.0), "i-mpc")
    res.meta["target_instructions"] = np.arange(len(res.thrust), dtype=np.int64)
    back = load_run(res.save(tmp_path / "r"))
    np.testing.assert_array_equal(back.meta["target_instructions"], np.arange(len(res.thrust)))


def test_load_run_refuses_what_is_not_a_run(tmp_path: Path) -> None:
    np.savez(tmp_path / "x.npz", t=np.zeros(3))
    with pytest.raises(MsvError, match="missing eta"):
        load_run(tmp_path / "x.npz")
    (tmp_path / "y.npz").write_text("not a zip", encoding="utf-8")
    with pytest.raises(MsvError, match="not a saved run"):
        load_run(tmp_path / "y.npz")
    with pytest.raises(FileNotFoundError):
        load_run(tmp_path / "none.npz")


def test_msvctl_plot_draws_a_saved_run(tmp_path: Path) -> None:
    sc = _short(tmp_path)
    out = tmp_path / "o"
    assert run_cli(["run", str(sc), "--controller", "dob-mpc", "--out", str(out),
                    "--quiet"])[0] == 0  # fmt: skip
    rc, stdout, _ = run_cli(["plot", str(out / "dob-mpc.npz"), "--out", str(tmp_path / "p")])
    assert rc == 0
    for name in ("fig1_disturbance.png", "fig2_trajectory3d.png", "fig3_thrust.png",
                 "fig_errors.png"):
        assert (tmp_path / "p" / name).stat().st_size > 10_000, name
        assert str(tmp_path / "p" / name) in stdout
    rc, _, stderr = run_cli(["plot", str(tmp_path / "none.npz")])
    assert rc == 2
    one_line_error(stderr)


def test_t_has_one_sample_more_than_the_step_logs_and_says_so() -> None:
    sc = scenario_replace(load_scenario("paper"), duration=1.0, settle_time=0.0)
    res = simulate(sc, "dob-mpc")
    assert len(res.t) == len(res.eta) == len(res.thrust) + 1
    np.testing.assert_array_equal(res.t_steps, res.t[:-1])
    assert "t_steps" in (SimResult.__doc__ or "") and "one sample more" in (SimResult.__doc__ or "")


# -------------------------------------------------------------------------- report.md


def test_report_names_no_install_path_and_records_the_build(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Today: /.../site-packages/msvctl/scenarios/paper.toml, no version, no precision."""
    monkeypatch.chdir(tmp_path)  # a user's file below the working directory: relative
    sc = _short(tmp_path)
    out = tmp_path / "o"
    assert run_cli(["run", str(sc), "--controller", "all", "--out", str(out), "--quiet"])[0] == 0
    text = (out / "report.md").read_text(encoding="utf-8")
    assert "site-packages" not in text
    for quoted in re.findall(r"`([^`]+)`", text):
        assert not os.path.isabs(quoted.split(",")[0]), quoted
    assert "msvctl/vehicles/jiaolong.toml" in text and "`paper_edited.toml`" in text
    assert f"msvctl {msvctl.__version__}" in text and "double precision" in text
    rms = (out / "rms.md").read_text(encoding="utf-8")
    assert not rms.startswith("# Table 1") and "Table 1" not in rms.splitlines()[0]
    bundled = load_scenario("paper").source  # where the installed package has it
    assert report.source_text(bundled) == "msvctl/scenarios/paper.toml"


def test_report_module_only_renders() -> None:
    """Running simulations lives in msvctl.studies.paper; report.py renders what it is given."""
    assert not hasattr(report, "simulate") and not hasattr(report, "run_paper")
    assert not hasattr(report, "run_controllers")
    assert callable(harness.run_paper) and callable(harness.run_controllers)


# ------------------------------------------------------- the C tests' vehicle, generated


def _gen_module() -> Any:  # the module tools/gen_test_vehicle.py
    import importlib.util

    spec = importlib.util.spec_from_file_location("gen_test_vehicle",
                                                  REPO / "tools" / "gen_test_vehicle.py")
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _c_array(text: str, name: str) -> np.ndarray:
    m = re.search(rf"{name}\[[^=]*= (\{{.*?\}});", text, re.S)
    assert m is not None, name
    return np.array([float(x) for x in re.findall(r"-?[0-9.]+(?:e-?[0-9]+)?", m.group(1))])


def test_c_test_vehicle_is_generated_from_the_vehicle_file(tmp_path: Path) -> None:
    """tests/c/test_vehicle.h re-typed the vehicle (another thruster order, rounded
    inertias, 900 N limits); now tests/c/CMakeLists.txt generates its data from
    jiaolong.toml, so every number is the file's, in the file's order, exactly."""
    out = tmp_path / "test_vehicle_data.h"
    assert _gen_module().main([str(VEHICLES / "jiaolong.toml"), str(out)]) == 0
    text = out.read_text(encoding="utf-8")
    veh = load_vehicle(VEHICLES / "jiaolong.toml")
    np.testing.assert_array_equal(_c_array(text, "tv_pos"), veh.thruster_pos.ravel())
    np.testing.assert_array_equal(_c_array(text, "tv_direction"), veh.thruster_dir.ravel())
    np.testing.assert_array_equal(_c_array(text, "tv_inertia"), np.diag(veh.inertia_cg))
    np.testing.assert_array_equal(_c_array(text, "tv_added"), np.diag(veh.added_mass))
    np.testing.assert_array_equal(_c_array(text, "tv_thrust_max"), veh.thrust_max)
    np.testing.assert_array_equal(_c_array(text, "tv_thrust_min"), veh.thrust_min)
    assert f"#define TV_MASS {veh.mass!r}" in text
    header = (REPO / "tests" / "c" / "test_vehicle.h").read_text(encoding="utf-8")
    assert '#include "test_vehicle_data.h"' in header and "2.26e4" not in header
    cmake = (REPO / "tests" / "c" / "CMakeLists.txt").read_text(encoding="utf-8")
    assert "gen_test_vehicle.py" in cmake and "jiaolong.toml" in cmake


def test_generator_refuses_what_the_c_references_cannot_handle(tmp_path: Path) -> None:
    text = (VEHICLES / "jiaolong.toml").read_text(encoding="utf-8")
    bad = tmp_path / "v.toml"
    bad.write_text(text.replace("[22616.0, 0.0, 0.0]", "[22616.0, 5.0, 0.0]", 1)
                   .replace("[0.0, 86680.0, 0.0]", "[5.0, 86680.0, 0.0]", 1),
                   encoding="utf-8")  # fmt: skip
    err = io.StringIO()
    with contextlib.redirect_stderr(err):
        rc = _gen_module().main([str(bad), str(tmp_path / "x.h")])
    assert rc == 1 and "inertia_cg is not diagonal" in err.getvalue()
    assert not (tmp_path / "x.h").exists()


def test_simresult_repr_is_one_short_line() -> None:
    """repr(SimResult) says what ran and how long in one line (it printed every array:
    about 10,000 characters for the paper run), not the arrays."""
    res = msvctl.simulate("paper", "dob-mpc")
    text = repr(res)
    assert "\n" not in text and len(text) < 200, text
    assert "scenario='paper'" in text and "controller='dob-mpc'" in text
    assert f"steps={res.thrust.shape[0]}" in text and "refused_steps=0" in text


def test_a_changed_scenario_s_error_names_the_change_not_an_internal_function() -> None:
    """``msvctl sea --duration 0.01``: the error says which file and which setting given
    beside it (it said "modified by scenario_replace", the name of an internal function)."""
    from msvctl.errors import ConfigError
    from msvctl.scenario.scenario import load_scenario, scenario_replace

    with pytest.raises(ConfigError) as exc:
        scenario_replace(load_scenario("realistic_dive"), duration=0.01)
    msg = str(exc.value)
    assert "scenario_replace" not in msg and "realistic_dive.toml, with duration set" in msg, msg


def test_a_file_that_is_not_a_run_is_one_clear_error(tmp_path: Path) -> None:
    """``msvctl plot`` / ``load_run`` on an empty file, a text file and a single .npy array
    named .npz: one MsvError naming the file and what it is (an empty file gave a traceback
    of EOFError, a text file numpy's advice to allow pickles)."""
    import numpy as np

    from msvctl.errors import MsvError

    empty, text, arr = tmp_path / "empty.npz", tmp_path / "text.npz", tmp_path / "arr.npz"
    empty.write_bytes(b"")
    text.write_text("hello\n")
    with arr.open("wb") as f:
        np.save(f, np.zeros(3))
    for path, words in ((empty, "the file is empty"), (text, "not an .npz archive"),
                        (arr, "a single array, not an archive")):  # fmt: skip
        with pytest.raises(MsvError) as exc:
            msvctl.load_run(path)
        msg = str(exc.value)
        assert str(path) in msg and words in msg and "pickle" not in msg, msg


def test_sigterm_to_msvctl_paper_cleans_up_like_ctrl_c(tmp_path: Path) -> None:
    """SIGTERM in the middle of ``msvctl paper``: exit 143 (128 + SIGTERM), one line, and
    nothing left behind (it left an empty hidden .partial folder)."""
    code, rest, out = _signal_paper(tmp_path, signal.SIGTERM)
    assert code == 143, rest
    assert rest.endswith("msvctl: terminated\n") and "Traceback" not in rest
    assert not out.exists()
    _no_partial_left(tmp_path)
