"""End-to-end tests of the ``msvctl`` command line (python/msvctl/cli/main.py)."""

from __future__ import annotations

import contextlib
import csv
import io
import math
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from matplotlib import image as mpimg

import msvctl
from msvctl.cli.main import build_parser, main
from msvctl.control.factory import PYTHON_KINDS
from msvctl.model.vehicle import list_vehicles
from msvctl.scenario.scenario import list_scenarios, load_scenario
from msvctl.sim import metrics
from msvctl.sim.loop import simulate
from msvctl.studies import letter

REPO = Path(__file__).resolve().parents[1]
SCENARIOS = REPO / "python" / "msvctl" / "scenarios"
PAPER_FILES = (
    "table1.csv",
    "table1.md",
    "report.md",
    "summary.csv",
    "fig1_disturbance.png",
    "fig2_trajectory3d.png",
    "fig3_thrust.png",
    "fig_errors.png",
    "dob-mpc.npz",
    "i-mpc.npz",
    "dob-smc.npz",
)
PNGS = [f for f in PAPER_FILES if f.endswith(".png")]


def run_cli(argv: list[str]) -> tuple[int, str, str]:
    """main(argv) with stdout and stderr captured."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = main(argv)
    return rc, out.getvalue(), err.getvalue()


@pytest.fixture(scope="module")
def paper(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, int, str, str]:
    """One full ``msvctl paper`` run (with the progress line on) shared by the tests."""
    out = tmp_path_factory.mktemp("paper")
    rc, stdout, stderr = run_cli(["paper", "--out", str(out)])
    return out, rc, stdout, stderr


def _table(path: Path) -> list[dict[str, str]]:
    with path.open(newline="", encoding="utf-8") as fh:
        return list(csv.DictReader(fh))


def _summary(path: Path) -> dict[str, dict[str, str]]:
    return {row["controller"]: row for row in _table(path)}


# ---------------------------------------------------------------------------------- paper


def test_paper_succeeds_and_writes_every_file(paper: tuple[Path, int, str, str]) -> None:
    out, rc, stdout, _ = paper
    assert rc == 0
    for name in PAPER_FILES:
        assert (out / name).is_file(), name
        assert (out / name).stat().st_size > 0, name
    # stdout: the Markdown table and where the files are
    assert "| e_x | m |" in stdout and "| e_psi | rad |" in stdout
    assert str(out / "report.md") in stdout


def test_paper_shows_progress_on_stderr(paper: tuple[Path, int, str, str]) -> None:
    _, _, _, stderr = paper
    # captured stderr is not a terminal: one line at the start and one at the end per run
    for kind in msvctl.KINDS:
        assert f"[{kind}]   0%\n" in stderr and f"[{kind}] 100%\n" in stderr
    assert "\r" not in stderr
    assert stderr.endswith("\n")


def test_progress_redraws_in_place_on_a_terminal() -> None:
    import io

    from msvctl.cli.main import Progress

    class Tty(io.StringIO):
        def isatty(self) -> bool:
            return True

    stream = Tty()
    bar = Progress(stream)
    for k in range(101):
        bar("dob-mpc", k / 100)
    bar.close()
    text = stream.getvalue()
    assert text.count("\r[dob-mpc]") == 101 and text.endswith("100%\n")


def test_quiet_suppresses_progress(tmp_path: Path) -> None:
    rc, _, stderr = run_cli(
        ["run", "paper", "--controller", "i-mpc", "--out", str(tmp_path), "--quiet"]
    )
    assert rc == 0
    assert stderr == ""


@pytest.mark.parametrize("name", PNGS)
def test_paper_figures_decode_and_are_not_blank(
    paper: tuple[Path, int, str, str], name: str
) -> None:
    img = mpimg.imread(paper[0] / name)
    assert img.ndim == 3 and img.shape[2] in (3, 4)
    assert img.shape[0] >= 600 and img.shape[1] >= 600  # figure inches x 120 dpi
    rgb = img[..., :3].reshape(-1, 3)
    codes = np.round(rgb * 255.0).astype(np.uint32) @ np.array([1, 256, 65536], np.uint32)
    assert len(np.unique(codes)) > 16  # text, grid, lines: not a flat image
    # the data are drawn in colour (controllers, thrusters): some saturated pixels
    chroma = rgb.max(axis=1) - rgb.min(axis=1)
    assert np.count_nonzero(chroma > 0.3) > 1e-3 * rgb.shape[0]


def test_table1_csv_parses_with_six_positive_finite_rows(
    paper: tuple[Path, int, str, str],
) -> None:
    rows = _table(paper[0] / "table1.csv")
    assert [r["axis"] for r in rows] == list(letter.AXES)
    assert [r["unit"] for r in rows] == list(letter.UNITS)
    numeric = [k for k in rows[0] if k not in ("axis", "unit")]
    for kind in msvctl.KINDS:
        col = kind.replace("-", "_")
        assert {col, f"letter_{col}", f"whole_{col}"} <= set(numeric)
    for r in rows:
        for k in numeric:
            x = float(r[k])
            assert math.isfinite(x) and x > 0.0, (r["axis"], k, r[k])


def test_table1_letter_columns_are_the_letters_table(paper: tuple[Path, int, str, str]) -> None:
    rows = _table(paper[0] / "table1.csv")
    for kind, values in letter.TABLE1.items():
        col = f"letter_{kind.replace('-', '_')}"
        assert [float(r[col]) for r in rows] == list(values)


def test_table1_matches_the_simulation(paper: tuple[Path, int, str, str]) -> None:
    """The CSV holds the RMS of the saved runs (the .npz files) to its printed precision."""
    out = paper[0]
    rows = _table(out / "table1.csv")
    for kind in msvctl.KINDS:
        with np.load(out / f"{kind}.npz") as z:
            e = metrics.tracking_error(z["eta"], z["eta_r"])
            keep = z["t"] >= float(z["settle_time"])
            rms = np.sqrt(np.mean(e[keep] ** 2, axis=0))
        got = np.array([float(r[kind.replace("-", "_")]) for r in rows])
        np.testing.assert_allclose(got, rms, rtol=1e-9)  # CSV keeps 10 significant digits


def test_letter_claim_dob_mpc_best_and_i_mpc_worst_in_every_row(
    paper: tuple[Path, int, str, str],
) -> None:
    """The letter's Table 1 claim: DOB-MPC has the smallest RMS in all six rows, I-MPC the
    largest. The product must reproduce the ordering (absolute values differ)."""
    rows = _table(paper[0] / "table1.csv")
    for r in rows:
        ours = {k: float(r[k.replace("-", "_")]) for k in msvctl.KINDS}
        assert min(ours, key=ours.__getitem__) == "dob-mpc", (r["axis"], ours)
        assert max(ours, key=ours.__getitem__) == "i-mpc", (r["axis"], ours)


def test_letter_claim_dob_smc_chatters(paper: tuple[Path, int, str, str]) -> None:
    """Letter Fig. 3: DOB-MPC thrust is smooth, DOB-SMC's chatters (sign() at 20 Hz)."""
    s = _summary(paper[0] / "summary.csv")
    assert set(s) == set(msvctl.KINDS)
    smc = float(s["dob-smc"]["chattering_index_N"])
    mpc = float(s["dob-mpc"]["chattering_index_N"])
    assert mpc > 0.0
    assert smc >= 10.0 * mpc


def test_summary_observer_estimates_the_disturbance(paper: tuple[Path, int, str, str]) -> None:
    """Letter Fig. 1: the NDOB estimates W "quickly and accurately".

    With phi = exp(-70 x 0.05) = 0.03 the filter settles within two samples; its lag on
    harmonics up to 0.5 rad/s is about w h = 0.025 of |W|, and the first sample (W_hat = 0)
    adds sqrt(1/2000) = 0.022 to the RMS ratio: 0.1 leaves margin, a broken observer
    (ratio ~ 1, as I-MPC's W_hat = 0) fails.
    """
    s = _summary(paper[0] / "summary.csv")
    for kind in ("dob-mpc", "dob-smc"):
        for part in ("force", "moment"):
            assert float(s[kind][f"observer_error_ratio_{part}"]) < 0.1, (kind, part)
    for part in ("force", "moment"):  # no observer: the error is W itself
        assert float(s["i-mpc"][f"observer_error_ratio_{part}"]) == pytest.approx(1.0, rel=1e-12)
    for row in s.values():
        assert int(row["controller_errors"]) == 0
        assert float(row["saturation_time_s"]) == 0.0  # the paper scenario has no limits
        assert float(row["wall_time_s"]) > 0.0


def test_table1_md_has_both_columns_and_the_ordering_check(
    paper: tuple[Path, int, str, str],
) -> None:
    text = (paper[0] / "table1.md").read_text(encoding="utf-8")
    assert "DOB-MPC (ours)" in text and "DOB-MPC (letter)" in text
    assert "0.7396" in text  # I-MPC e_x, letter
    assert "Ordering check" in text
    assert letter.CITATION in text


def test_report_md_links_existing_files_and_explains_differences(
    paper: tuple[Path, int, str, str],
) -> None:
    out = paper[0]
    text = (out / "report.md").read_text(encoding="utf-8")
    links = re.findall(r"\]\(([^)\s]+)\)", text)
    assert {"fig1_disturbance.png", "fig2_trajectory3d.png", "fig3_thrust.png"} <= set(links)
    for link in links:
        assert not os.path.isabs(link), link
        assert (out / link).is_file(), link
    assert "## Differences from the letter and why" in text
    for needle in ("L = Lambda M", "lambda h = 3.5", "positive feedback", "eta_ddot_d",
                   "not public", "settle_time"):
        assert needle in text, needle


# ------------------------------------------------------------------------------------ run


def _short_station_keeping(tmp_path: Path) -> Path:
    """station_keeping cut to 5 s (its random uncertainty and Gauss-Markov use the seed)."""
    text = (SCENARIOS / "station_keeping.toml").read_text(encoding="utf-8")
    text, n1 = re.subn(r"(?m)^duration = .*$", "duration = 5.0", text)
    text, n2 = re.subn(r"(?m)^settle_time = .*$", "settle_time = 0.0", text)
    assert n1 == 1 and n2 == 1
    path = tmp_path / "short.toml"
    path.write_text(text, encoding="utf-8")
    return path


def test_run_single_controller_writes_its_files(tmp_path: Path) -> None:
    sc = _short_station_keeping(tmp_path)
    out = tmp_path / "out"
    rc, stdout, _ = run_cli(
        ["run", str(sc), "--controller", "dob-smc", "--out", str(out), "--quiet"]
    )
    assert rc == 0
    for name in ("dob-smc.npz", "summary.csv", "report.md", "fig1_disturbance.png",
                 "fig2_trajectory3d.png", "fig3_thrust.png", "fig_errors.png"):
        assert (out / name).is_file(), name
    assert list(_summary(out / "summary.csv")) == ["dob-smc"]
    assert "dob-smc: RMS error" in stdout


def test_run_seed_reaches_the_simulation(tmp_path: Path) -> None:
    """--seed N gives the run simulate(..., seed=N) makes; another seed another run."""
    sc_path = _short_station_keeping(tmp_path)
    expected = simulate(load_scenario(sc_path), "i-mpc", seed=1)
    w = {}
    for seed in ("1", "2"):
        out = tmp_path / seed
        rc, _, _ = run_cli(
            ["run", str(sc_path), "--controller", "i-mpc", "--out", str(out), "--seed", seed,
             "--quiet"]
        )
        assert rc == 0
        with np.load(out / "i-mpc.npz") as z:
            w[seed] = (z["disturbance"].copy(), z["eta"].copy())
    np.testing.assert_array_equal(w["1"][0], expected.disturbance)
    np.testing.assert_array_equal(w["1"][1], expected.eta)
    assert not np.allclose(w["1"][0], w["2"][0])


def test_run_all_compares_three_controllers(tmp_path: Path) -> None:
    sc = _short_station_keeping(tmp_path)
    out = tmp_path / "all"
    rc, _, _ = run_cli(["run", str(sc), "--controller", "all", "--out", str(out), "--quiet"])
    assert rc == 0
    rows = _table(out / "rms.csv")
    assert len(rows) == 6
    assert not any(k.startswith("letter_") for k in rows[0])
    assert set(_summary(out / "summary.csv")) == set(msvctl.KINDS)


def _paper_text() -> str:
    return (SCENARIOS / "paper.toml").read_text(encoding="utf-8")


@pytest.mark.parametrize(
    ("pattern", "replacement", "field"),
    [
        (r"(?m)^dt = .*$", "dt = -0.05", "dt"),
        (r"(?m)^Tp = .*$", "Tp = 0.0", "controller.Tp"),
        (r"(?m)^k_s = .*$", "k_s = 0.5\nk_sss = 1.0", "controller.k_sss"),
        (r"(?m)^vehicle = .*$", 'vehicle = "no_such_vehicle"', "vehicle"),
    ],
)
def test_run_bad_scenario_exits_2_naming_the_field(
    tmp_path: Path, pattern: str, replacement: str, field: str
) -> None:
    text, n = re.subn(pattern, replacement, _paper_text(), count=1)
    assert n == 1
    bad = tmp_path / "bad.toml"
    bad.write_text(text, encoding="utf-8")
    rc, _, stderr = run_cli(["run", str(bad), "--out", str(tmp_path / "o"), "--quiet"])
    assert rc == 2
    assert stderr.startswith("msvctl: error: ")
    assert stderr.count("\n") == 1  # one line, no traceback
    assert field in stderr
    assert not (tmp_path / "o").exists()


def test_missing_scenario_file_and_unknown_name_exit_2(tmp_path: Path) -> None:
    missing = tmp_path / "nope.toml"
    rc, _, stderr = run_cli(["run", str(missing), "--quiet"])
    assert rc == 2 and stderr.startswith("msvctl: error: ") and str(missing) in stderr
    rc, _, stderr = run_cli(["paper", "--scenario", "no_such_scenario", "--quiet"])
    assert rc == 2 and "no_such_scenario" in stderr and "paper" in stderr


def test_output_directory_that_is_a_file_exits_2(tmp_path: Path) -> None:
    blocker = tmp_path / "file"
    blocker.write_text("x", encoding="utf-8")
    rc, _, stderr = run_cli(
        ["run", "paper", "--controller", "i-mpc", "--out", str(blocker / "sub"), "--quiet"]
    )
    assert rc == 2
    assert stderr.startswith("msvctl: error: ") and stderr.count("\n") == 1


def test_subprocess_python_m_msvctl(tmp_path: Path) -> None:
    env = dict(os.environ)  # the installed package (or whatever PYTHONPATH the run has)
    out = tmp_path / "sp"
    ok = subprocess.run(
        [sys.executable, "-m", "msvctl", "run", str(_short_station_keeping(tmp_path)),
         "--controller", "i-mpc", "--out", str(out), "--quiet"],
        capture_output=True, text=True, env=env, cwd=tmp_path, timeout=300, check=False,
    )
    assert ok.returncode == 0, ok.stderr
    assert (out / "i-mpc.npz").is_file() and (out / "report.md").is_file()
    assert "i-mpc: RMS error" in ok.stdout
    bad = tmp_path / "bad.toml"
    bad.write_text(re.sub(r"(?m)^dt = .*$", "dt = -1.0", _paper_text(), count=1),
                   encoding="utf-8")
    err = subprocess.run(
        [sys.executable, "-m", "msvctl", "run", str(bad)],
        capture_output=True, text=True, env=env, cwd=tmp_path, timeout=300, check=False,
    )
    assert err.returncode == 2
    assert err.stderr.startswith("msvctl: error: dt")
    assert "Traceback" not in err.stderr


# ----------------------------------------------------------------------------------- list


def _description(folder: str, name: str) -> str:
    import tomllib

    text = (REPO / "python" / "msvctl" / folder / f"{name}.toml").read_text(encoding="utf-8")
    return str(tomllib.loads(text)["description"])


def test_list_everything() -> None:
    """Every bundled item on its own indented line, with its description (issue 11)."""
    rc, stdout, _ = run_cli(["list"])
    assert rc == 0
    lines = stdout.splitlines()
    for header in ("vehicles:", "scenarios:", "controllers:"):
        assert header in lines
    for folder, names in (("vehicles", list_vehicles()), ("scenarios", list_scenarios())):
        for name in names:
            line = next(x for x in lines if x.split() and x.split()[0] == name)
            assert line.startswith(f"  {name} ")
            assert line.endswith(_description(folder, name)), line
    for kind in msvctl.KINDS:
        assert any(x.startswith(f"  {kind} ") for x in lines), kind
    assert "jiaolong" in list_vehicles() and "paper" in list_scenarios()


@pytest.mark.parametrize(
    ("what", "expected"),
    [("vehicles", list_vehicles()), ("scenarios", list_scenarios()),
     ("controllers", [*msvctl.KINDS, *PYTHON_KINDS])],
)
def test_list_one_group(what: str, expected: list[str]) -> None:
    rc, stdout, _ = run_cli(["list", what])
    assert rc == 0
    lines = stdout.splitlines()
    assert [x.split()[0] for x in lines] == expected
    assert all(len(x.split()) > 1 for x in lines)  # a description on every line
    if what == "scenarios":
        paper = lines[expected.index("paper")]
        assert paper.endswith(_description("scenarios", "paper"))


def test_list_unknown_group_is_a_usage_error() -> None:
    rc, _, stderr = run_cli(["list", "thrusters"])
    assert rc == 2
    assert "invalid choice" in stderr


# ----------------------------------------------------------------------------- help, version


def test_version() -> None:
    rc, stdout, _ = run_cli(["--version"])
    assert rc == 0
    assert stdout.strip() == f"msvctl {msvctl.__version__}"


def _subparsers() -> dict[str, object]:
    import argparse

    parser = build_parser()
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            return dict(action.choices)
    raise AssertionError("no subcommands")


@pytest.mark.parametrize(
    ("argv", "must_mention"),
    [
        (["--help"], ["--version", "paper", "run", "sea", "list"]),
        (["paper", "--help"], ["--scenario", "--out", "--quiet", "default: paper",
                               "default: results/paper"]),
        (["run", "--help"], ["SCENARIO", "--controller", "--out", "--seed", "--quiet",
                             "dob-mpc", "i-mpc", "dob-smc", "all", "default: dob-mpc"]),
        (["list", "--help"], ["vehicles", "scenarios", "controllers", "default: all three"]),
        (["sea", "--help"], ["--out", "--scenarios", "--controller", "--duration", "--quiet",
                             "default: results/sea", "realistic_dive", "two_thruster_failure",
                             "sea.md", "sea.csv"]),
    ],
)
def test_help_exits_0_and_mentions_every_option(
    argv: list[str], must_mention: list[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("COLUMNS", "200")  # argparse wraps at hyphens: keep lines whole
    rc, stdout, _ = run_cli(argv)
    assert rc == 0
    for word in must_mention:
        assert word in stdout, word
    # and every option the parser actually has is listed, with a help text
    if len(argv) == 2:
        sub = _subparsers()[argv[0]]
        for action in sub._actions:  # type: ignore[attr-defined]
            names = action.option_strings or [action.metavar or action.dest]
            assert any(n in stdout for n in names), names
            assert action.help, names


def test_no_command_is_a_usage_error() -> None:
    rc, _, stderr = run_cli([])
    assert rc == 2
    assert stderr.startswith("msvctl: error: ") and stderr.count("\n") == 1  # one line
    assert "COMMAND" in stderr and "'msvctl --help'" in stderr


# ---------------------------------------------------------------------------------------
# msvctl sea (issue 8) and the metrics msvctl run prints


def _csv_rows(path: Path) -> list[dict[str, str]]:
    with path.open(newline="", encoding="utf-8") as fh:
        return list(csv.DictReader(fh))


def _expected_row(res: msvctl.SimResult) -> dict[str, object]:
    m = res.metrics()
    return {
        "position_rms_m": m["position_error_rms"],
        "position_max_m": m["position_error_max"],
        "attitude_rms_deg": math.degrees(m["attitude_error_rms"]),
        "saturation_percent": 100.0 * m["saturation_fraction"],
        "thrust_rate_N_per_s": m["thrust_rate"],
        "within_1m": "true" if m["within_1m"] else "false",
        "error_steps": str(m["error_steps"]),
        "lost_dof": str(m["lost_dof"]),
        "lost_axes": " ".join(m["lost_axes"]),
        **{f"rms_{a}_{u}": float(v) for a, u, v in zip(letter.AXES, letter.UNITS,
                                                        m["rms_error"], strict=True)},
    }


def test_sea_writes_the_table_from_the_metrics(tmp_path: Path) -> None:
    """A 30 s slice of two sea scenarios: the columns, and every value is SimResult.metrics()
    of the same run (CSV numbers carry 10 significant digits)."""
    from msvctl.studies.seatable import SEA_COLUMNS, shorten

    out = tmp_path / "sea"
    names = ["two_thruster_failure", "dropouts"]
    rc, stdout, _ = run_cli(["sea", "--out", str(out), "--scenarios", *names,
                             "--controller", "dob-mpc", "--duration", "30", "--quiet"])
    assert rc == 0
    with (out / "sea.csv").open(newline="", encoding="utf-8") as fh:
        assert next(csv.reader(fh)) == list(SEA_COLUMNS)
    rows = _csv_rows(out / "sea.csv")
    assert [(r["scenario"], r["controller"]) for r in rows] == [(n, "dob-mpc") for n in names]
    for row, name in zip(rows, names, strict=True):
        res = simulate(shorten(load_scenario(name), 30.0), "dob-mpc")
        for key, want in _expected_row(res).items():
            if isinstance(want, float):
                assert float(row[key]) == pytest.approx(want, rel=1e-9, abs=1e-300), key
            else:
                assert row[key] == want, key
    two, drop = rows
    # the faults (T7 + T8 at 280 / 560 x 30 = 15 s) cost the sway/yaw direction, and say so
    assert (two["lost_dof"], two["lost_axes"]) == ("1", "sway yaw")
    # through the navigator the drop-outs refuse no step (the DVL loss at 100 s of 560 ->
    # 5.36 s is dead-reckoned through)
    assert int(drop["error_steps"]) == 0 and drop["error_kinds"] == ""
    assert (drop["lost_dof"], drop["lost_axes"]) == ("0", "")
    md = (out / "sea.md").read_text(encoding="utf-8")
    assert "| two_thruster_failure | dob-mpc |" in md and "1 (sway yaw)" in md
    assert "| dropouts | dob-mpc |" in md and "## RMS error per axis" in md
    assert "## After the controller knows of the faults" in md
    assert "| two_thruster_failure | dob-mpc | 15.5 | 1 (sway yaw) | x y psi |" in md
    assert "| scenario | controller | pos RMS (m) |" in stdout
    assert str(out / "sea.csv") in stdout


@pytest.mark.parametrize("value", ["0", "-5", "1000", "nan"])
def test_sea_bad_duration_exits_2(value: str, tmp_path: Path) -> None:
    rc, _, stderr = run_cli(["sea", "--out", str(tmp_path), "--scenarios", "dropouts",
                             "--duration", value, "--quiet"])
    assert rc == 2
    assert "msvctl: error: --duration" in stderr
    assert not (tmp_path / "sea.csv").exists()


def test_sea_bad_scenario_exits_2_before_simulating(tmp_path: Path) -> None:
    rc, _, stderr = run_cli(["sea", "--out", str(tmp_path), "--scenarios", "no_such_sea",
                             "--quiet"])
    assert rc == 2 and "no_such_sea" in stderr


def test_run_prints_the_sea_metrics(tmp_path: Path) -> None:
    sc = _short_station_keeping(tmp_path)
    rc, stdout, _ = run_cli(["run", str(sc), "--controller", "dob-mpc",
                             "--out", str(tmp_path / "o"), "--quiet"])
    assert rc == 0
    m = simulate(load_scenario(sc), "dob-mpc").metrics()
    line = next(x for x in stdout.splitlines() if x.startswith("dob-mpc: position RMS"))
    got = re.match(
        r"dob-mpc: position RMS (\S+) m, max (\S+) m, within 1 m: (yes|no); attitude RMS "
        r"(\S+) deg; saturated (\S+) % of the time; thrust rate (\S+) N/s; error steps "
        r"(\d+); lost DOF none$", line)
    assert got is not None, line
    assert float(got[1]) == pytest.approx(m["position_error_rms"], rel=1e-3)
    assert float(got[2]) == pytest.approx(m["position_error_max"], rel=1e-3)
    assert got[3] == ("yes" if m["within_1m"] else "no")
    assert float(got[4]) == pytest.approx(math.degrees(m["attitude_error_rms"]), rel=1e-3)
    assert float(got[5]) == pytest.approx(100 * m["saturation_fraction"], abs=0.051)
    assert float(got[6]) == pytest.approx(m["thrust_rate"], rel=1e-3)
    assert int(got[7]) == m["error_steps"]
