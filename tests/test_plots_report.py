"""Figures (python/msvctl/studies/plots.py), reports (report.py) and the letter's data
(letter.py)."""

from __future__ import annotations

import csv
import dataclasses
import re
from pathlib import Path

import numpy as np
import pytest
from matplotlib import image as mpimg
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

import msvctl
from msvctl.scenario.scenario import Scenario, load_scenario, scenario_replace
from msvctl.sim import metrics
from msvctl.sim.loop import SimResult, simulate
from msvctl.studies import letter, plots, report

SHORT_S = 4.0  # s of the paper scenario: enough for every figure, fast


@pytest.fixture(scope="module")
def short_scenario() -> Scenario:
    return scenario_replace(load_scenario("paper"), duration=SHORT_S, settle_time=1.0)


@pytest.fixture(scope="module")
def runs(short_scenario: Scenario) -> dict[str, SimResult]:
    return {kind: simulate(short_scenario, kind) for kind in msvctl.KINDS}


@pytest.fixture(scope="module")
def paper_files(
    runs: dict[str, SimResult], short_scenario: Scenario, tmp_path_factory: pytest.TempPathFactory
) -> dict[str, Path]:
    return report.write_paper(tmp_path_factory.mktemp("paper"), runs, short_scenario)


def _decode(path: Path) -> np.ndarray:
    img = mpimg.imread(path)
    assert img.ndim == 3 and img.shape[2] in (3, 4)
    rgb = img[..., :3].reshape(-1, 3)
    codes = np.round(rgb * 255.0).astype(np.uint32) @ np.array([1, 256, 65536], np.uint32)
    assert len(np.unique(codes)) > 16, path  # not blank
    return img


def _pixels(figsize: tuple[float, float]) -> tuple[int, int]:
    """(rows, columns) of a PNG of ``figsize`` inches at plots.DPI."""
    return round(figsize[1] * plots.DPI), round(figsize[0] * plots.DPI)


# ------------------------------------------------------------------------------- figures


def test_fig_disturbance(runs: dict[str, SimResult], tmp_path: Path) -> None:
    p = plots.fig_disturbance(runs["dob-mpc"], tmp_path / "sub" / "f1.png")
    assert p == tmp_path / "sub" / "f1.png"  # parent directories are created
    assert _decode(p).shape[:2] == _pixels((12, 11))


def _line(ax: Axes, label: str) -> Line2D:
    found = [ln for ln in ax.get_lines() if ln.get_label() == label]
    assert len(found) == 1, (label, [ln.get_label() for ln in ax.get_lines()])
    return found[0]


def _spans(ax: Axes) -> list[Patch]:
    return [p for p in ax.patches if p.get_gid() == plots.SETTLE_GID]


def _span_x(patch: Patch) -> tuple[float, float]:
    x = patch.get_path().transformed(patch.get_patch_transform()).vertices[:, 0]
    return float(x.min()), float(x.max())


def test_fig1_shows_the_estimation_error_and_is_scaled_past_the_first_sample(
    runs: dict[str, SimResult],
) -> None:
    res = runs["dob-mpc"]
    fig = plots.disturbance_figure(res)
    axes = fig.get_axes()
    assert len(axes) == 12  # a W / W_hat panel and a W - W_hat panel per component
    main = [ax for ax in axes if any(ln.get_label() == "true W" for ln in ax.get_lines())]
    err = [ax for ax in axes if any(ln.get_label() == "W - W_hat" for ln in ax.get_lines())]
    assert len(main) == len(err) == 6
    k1 = slice(1, None)
    settled = (res.t_steps >= res.settle_time) & (np.arange(res.t_steps.size) >= 1)
    for j in range(6):
        np.testing.assert_array_equal(_line(err[j], "W - W_hat").get_ydata(),
                                      res.w_true[:, j] - res.w_hat[:, j])  # fmt: skip
        # W panel: every sample from k = 1 inside, scaled to them (margin 6 % per side)
        data = np.concatenate([res.w_true[k1, j], res.w_hat[k1, j]])
        lo, hi = main[j].get_ylim()
        assert lo <= data.min() and data.max() <= hi
        assert hi - lo <= (1 + 2 * 0.06) * np.ptp(data) * (1 + 1e-9)
        # error panel: scaled to the Table 1 window, the window marked
        e = res.w_true[settled, j] - res.w_hat[settled, j]
        elo, ehi = err[j].get_ylim()
        assert elo <= e.min() and e.max() <= ehi <= elo + (1 + 2 * 0.06) * np.ptp(e) * (1 + 1e-9)
        (span,) = _spans(err[j])
        assert _span_x(span) == pytest.approx((0.0, res.settle_time))
        assert f"over t >= {res.settle_time:g} s" in err[j].get_title(loc="left")
    # heave: W_hat(0) = 0 against ~24 kN would stretch the panel; it is off scale and said so
    heave = main[2]
    assert res.w_hat[0, 2] == 0.0 and heave.get_ylim()[0] > 0.0
    assert "W_hat(0) = 0 N" in heave.get_title() and "off scale" in heave.get_title()
    labels = [t.get_text() for t in fig.legends[0].get_texts()]
    assert "estimation error W - W_hat" in labels


def test_fig2_has_errors_along_the_path_that_separate_the_two_best(
    runs: dict[str, SimResult], tmp_path: Path
) -> None:
    p = plots.fig_trajectory_3d(runs, tmp_path / "f2.png")
    assert _decode(p).shape[:2] == _pixels((15, 7.5))
    fig = plots.trajectory_figure(runs)
    (ax3d,) = [ax for ax in fig.get_axes() if ax.name == "3d"]
    (pos,) = [ax for ax in fig.get_axes() if ax.get_ylabel() == "|p - p_r| [m]"]
    assert pos.get_yscale() == "log"
    ref = runs["dob-mpc"].eta_r[:, :3]
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(ref, axis=0), axis=1))])
    for kind, res in runs.items():
        line = _line(pos, report._label(kind))
        np.testing.assert_allclose(line.get_xdata(), s)
        np.testing.assert_allclose(np.ma.filled(line.get_ydata(), 0.0),
                                   np.linalg.norm(res.error()[:, :3], axis=1))  # fmt: skip
    # DOB-MPC and DOB-SMC: within a few mm of each other, invisible at the 3-D path's scale
    # (metres), apart on the log axis by a visible share of its height after the transient
    a, b = runs["dob-mpc"], runs["dob-smc"]
    gap = np.max(np.linalg.norm(a.eta[:, :3] - b.eta[:, :3], axis=1))
    scale = max(np.ptp(ax3d.get_xlim()), np.ptp(ax3d.get_ylim()), np.ptp(ax3d.get_zlim()))
    assert gap < 0.01 * scale
    keep = a.t >= a.settle_time
    ea = np.linalg.norm(a.error()[keep, :3], axis=1)
    eb = np.linalg.norm(b.error()[keep, :3], axis=1)
    decades = np.log10(pos.get_ylim()[1]) - np.log10(pos.get_ylim()[0])
    assert np.median(np.abs(np.log10(ea) - np.log10(eb))) / decades > 0.05
    assert len(_spans(pos)) == 1


@pytest.mark.parametrize("n", [1, 3])
def test_fig_thrust_one_panel_per_controller(
    runs: dict[str, SimResult], tmp_path: Path, n: int
) -> None:
    subset = dict(list(runs.items())[:n])
    p = plots.fig_thrust(subset, tmp_path / "f3.png")
    assert _decode(p).shape[:2] == _pixels((11, 2.9 * n + 0.9))


def _limit_levels(ax: Axes) -> list[float]:
    return sorted({float(ln.get_ydata()[0]) for ln in ax.get_lines()
                   if ln.get_gid() == "thrust_limit"})  # fmt: skip


def _texts(ax: Axes) -> str:
    return " | ".join(t.get_text() for t in ax.texts)


def test_fig3_draws_the_limits_and_says_they_are_off(runs: dict[str, SimResult]) -> None:
    """The paper scenario runs without limits: 12-60 kN against the 872.8 N rating."""
    veh = msvctl.load_vehicle("jiaolong")
    fig = plots.thrust_figure(runs)
    for ax, res in zip(fig.get_axes(), runs.values(), strict=True):
        assert _limit_levels(ax) == [veh.thrust_min.min(), veh.thrust_max.max()]
        peak = np.max(np.abs(res.thrust))
        assert peak > veh.thrust_max.max()
        text = _texts(ax)
        assert "thrust limits OFF" in text and "thrust_limits = false" in text
        ratio = peak / veh.thrust_max.max()
        assert f"{ratio:.3g} x" in text
    assert "thrust limits off" in fig._suptitle.get_text()


def test_fig3_with_limits_on(short_scenario: Scenario) -> None:
    on = scenario_replace(short_scenario, thrust_limits=True, duration=1.0, settle_time=0.0)
    res = simulate(on, "dob-mpc")
    assert np.any(res.sat_mask)  # the spiral needs several kN: saturated
    fig = plots.thrust_figure({"dob-mpc": res})
    (ax,) = fig.get_axes()
    assert _limit_levels(ax) == [-872.8, 872.8]
    assert "thrust limits on" in _texts(ax) and "OFF" not in _texts(ax)
    # explicit arguments win over what the run shows
    fig = plots.thrust_figure({"dob-mpc": res}, thrust_limits=False, thrust_min=-500.0,
                              thrust_max=[600.0] * res.thrust.shape[1])  # fmt: skip
    (ax,) = fig.get_axes()
    assert _limit_levels(ax) == [-500.0, 600.0] and "OFF" in _texts(ax)


def test_fig3_draws_the_run_s_own_limits_for_a_custom_vehicle_with_a_bundled_name(
    short_scenario: Scenario, tmp_path: Path
) -> None:
    """A vehicle file named "jiaolong" with other ratings: the run records its limits
    (meta), and Fig. 3 draws those, not the bundled JIAOLONG's 872.8 N."""
    text = (Path(msvctl.__file__).parent / "vehicles" / "jiaolong.toml").read_text()
    text, n_lo = re.subn(r"(?m)^thrust_min = -872\.8", "thrust_min = -1200.0", text)
    text, n_hi = re.subn(r"(?m)^thrust_max = 872\.8", "thrust_max = 1500.0", text)
    assert n_lo == n_hi == 8 and re.search(r'(?m)^name = "jiaolong"', text)
    (tmp_path / "jiaolong_uprated.toml").write_text(text)
    sc = scenario_replace(short_scenario, vehicle=str(tmp_path / "jiaolong_uprated.toml"),
                          thrust_limits=True, duration=1.0, settle_time=0.0)  # fmt: skip
    res = simulate(sc, "dob-mpc")
    assert res.meta["vehicle"] == "jiaolong" and res.meta["thrust_limits"] is True
    assert res.meta["thrust_min"] == [-1200.0] * 8 and res.meta["thrust_max"] == [1500.0] * 8
    assert np.any(res.sat_mask) and res.thrust.max() <= 1500.0 * (1 + 1e-12)
    for run in (res, msvctl.load_run(res.save(tmp_path / "run.npz"))):
        (ax,) = plots.thrust_figure({"dob-mpc": run}).get_axes()
        assert _limit_levels(ax) == [-1200.0, 1500.0]
        assert "thrust limits on: -1200 .. 1500 N" in _texts(ax)
    # the scenario's thrust_limits = false is recorded too (not guessed from the thrust)
    off = simulate(scenario_replace(sc, thrust_limits=False), "dob-mpc")
    assert off.meta["thrust_limits"] is False
    (ax,) = plots.thrust_figure({"dob-mpc": off}).get_axes()
    assert _limit_levels(ax) == [-1200.0, 1500.0] and "OFF" in _texts(ax)


def test_fig3_unknown_vehicle_says_so(runs: dict[str, SimResult]) -> None:
    res = dataclasses.replace(runs["i-mpc"], meta={"vehicle": "no-such-vehicle"})
    (ax,) = plots.thrust_figure({"i-mpc": res}).get_axes()
    assert _limit_levels(ax) == [] and "thrust limits unknown" in _texts(ax)


def test_fig_errors(runs: dict[str, SimResult], tmp_path: Path) -> None:
    p = plots.fig_errors(runs, tmp_path / "fe.png")
    assert _decode(p).shape[:2] == _pixels((11, 8.5))


def test_error_figure_has_one_legend_off_the_data_and_the_table1_window(
    runs: dict[str, SimResult],
) -> None:
    fig = plots.errors_figure(runs)
    axes = fig.get_axes()
    assert len(axes) == 6 and all(ax.get_legend() is None for ax in axes)
    (legend,) = fig.legends
    labels = [t.get_text() for t in legend.get_texts()]
    settle = next(iter(runs.values())).settle_time
    assert labels[:3] == [report._label(k) for k in runs]
    assert f"settle_time = {settle:g} s" in labels[3]
    FigureCanvasAgg(fig).draw()
    box = legend.get_window_extent()
    for ax in axes:
        assert not box.overlaps(ax.get_window_extent()), "the legend covers an axes"
        (span,) = _spans(ax)
        assert _span_x(span) == pytest.approx((0.0, settle))
    assert f"Table 1 window t >= {settle:g} s" in fig._suptitle.get_text()


def test_fig2_of_a_station_is_against_time(short_scenario: Scenario) -> None:
    station = scenario_replace(short_scenario, reference={"type": "station",
                               "pose": [0.0, 0.0, 20.0, 0.0, 0.0, 0.0]})  # fmt: skip
    res = simulate(station, "dob-mpc")
    fig = plots.trajectory_figure({"dob-mpc": res})
    (pos,) = [ax for ax in fig.get_axes() if ax.get_ylabel() == "|p - p_r| [m]"]
    np.testing.assert_array_equal(_line(pos, "DOB-MPC").get_xdata(), res.t)
    (att,) = [ax for ax in fig.get_axes() if ax.get_ylabel().startswith("attitude")]
    assert att.get_xlabel() == "time t [s]"


def test_a_run_without_error_draws_linear_axes_with_a_note(runs: dict[str, SimResult]) -> None:
    """A run that never leaves its reference has exact zeros only: no log axis possible."""
    exact = {k: dataclasses.replace(r, eta=r.eta_r.copy()) for k, r in runs.items()}
    for fig in (plots.errors_figure(exact), plots.trajectory_figure(exact)):
        flat = [ax for ax in fig.get_axes() if ax.name != "3d"]
        assert flat and all(ax.get_yscale() == "linear" for ax in flat)
        assert all("exactly zero" in _texts(ax) for ax in flat)
        FigureCanvasAgg(fig).draw()  # lays out and renders


def test_no_window_marked_without_settle_time(runs: dict[str, SimResult]) -> None:
    whole = {k: dataclasses.replace(r, settle_time=0.0) for k, r in runs.items()}
    fig = plots.errors_figure(whole)
    assert all(not _spans(ax) for ax in fig.get_axes())
    assert len(fig.legends[0].get_texts()) == len(runs)
    fig1 = plots.disturbance_figure(whole["dob-mpc"])
    assert all(not _spans(ax) for ax in fig1.get_axes())


@pytest.mark.parametrize("fn", [plots.fig_trajectory_3d, plots.fig_thrust, plots.fig_errors])
def test_figures_need_a_run(fn, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    with pytest.raises(ValueError, match="results"):
        fn({}, tmp_path / "x.png")


# ------------------------------------------------------------------------------- reports


def _links(md: Path) -> list[str]:
    return re.findall(r"\]\(([^)\s]+)\)", md.read_text(encoding="utf-8"))


def _assert_links_exist(md: Path) -> list[str]:
    links = _links(md)
    assert links
    for link in links:
        assert not Path(link).is_absolute(), link
        assert (md.parent / link).is_file(), link
    return links


def test_write_paper_files_and_links(paper_files: dict[str, Path]) -> None:
    files = paper_files
    for key in ("table1_csv", "table1_md", "summary_csv", "report_md", "fig_disturbance",
                "fig_trajectory", "fig_thrust", "fig_errors",
                *(f"npz_{k}" for k in msvctl.KINDS)):
        assert files[key].is_file(), key
    links = _assert_links_exist(files["report_md"])
    assert {p.name for k, p in files.items() if k.startswith("fig_")} <= set(links)
    text = files["report_md"].read_text(encoding="utf-8")
    assert "## Differences from the letter and why" in text
    # the scenario's numbers are reported
    assert "dt = 0.05 s" in text and "Tp = 2 s" in text and "Lambda = 70 1/s" in text
    assert "0.3703" in text  # a harmonic's frequency from the scenario file
    assert "lambda h = 3.5" in text


def test_table1_csv_numpy_readable_with_whole_run_column(
    runs: dict[str, SimResult], paper_files: dict[str, Path]
) -> None:
    files = paper_files
    t = np.genfromtxt(files["table1_csv"], delimiter=",", names=True, dtype=None,
                      encoding="utf-8")
    assert t.shape == (6,)
    assert list(t["axis"]) == list(letter.AXES)
    for kind, res in runs.items():
        col = report.column_name(kind)
        np.testing.assert_allclose(t[col], res.rms(), rtol=1e-9)
        np.testing.assert_allclose(t[f"whole_{col}"], metrics.rms(res.error()), rtol=1e-9)
        np.testing.assert_array_equal(t[f"letter_{col}"], letter.table1(kind))
    # settle_time = 1 s of a 4 s run starting on the reference: the windows differ
    assert not np.allclose(t["dob_mpc"], t["whole_dob_mpc"])


def test_summary_row_agrees_with_metrics(runs: dict[str, SimResult]) -> None:
    for kind, res in runs.items():
        row = report.summary_row(res)
        keep = res.t_steps >= res.settle_time
        T = res.thrust[keep]
        assert row["thrust_peak_N"] == pytest.approx(np.max(np.abs(T)), rel=1e-15)
        assert row["chattering_index_N"] == pytest.approx(metrics.chattering_index(T), rel=1e-15)
        assert row["thrust_rms_N"] == pytest.approx(np.sqrt(np.mean(T**2)), rel=1e-15)
        np.testing.assert_allclose([row[f"rms_{a}_{u}"] for a, u in
                                    zip(letter.AXES, letter.UNITS, strict=True)], res.rms())
        err = res.w_hat[keep] - res.w_true[keep]
        expected = np.sqrt(np.mean(np.sum(err[:, :3] ** 2, axis=1)))
        assert row["observer_rms_error_force_N"] == pytest.approx(expected, rel=1e-12)
        assert row["controller"] == kind
    # I-MPC has no observer: W_hat = 0, the error is W itself
    assert report.summary_row(runs["i-mpc"])["observer_error_ratio_force"] == pytest.approx(1.0)


def test_summary_observer_ratio_empty_without_disturbance(runs: dict[str, SimResult]) -> None:
    """RMS |W| = 0 leaves the ratio undefined: an empty field, not a NaN or inf."""
    zero = np.zeros_like(runs["dob-mpc"].w_true)
    calm = dataclasses.replace(runs["dob-mpc"], w_true=zero, w_hat=zero)
    row = report.summary_row(calm)
    assert row["w_rms_force_N"] == 0.0 and row["w_rms_moment_Nm"] == 0.0
    assert row["observer_error_ratio_force"] == "" and row["observer_error_ratio_moment"] == ""


def test_write_run_without_observer_has_no_disturbance_figure(
    runs: dict[str, SimResult], short_scenario: Scenario, tmp_path: Path
) -> None:
    files = report.write_run(tmp_path, runs["i-mpc"], short_scenario)
    assert "fig_disturbance" not in files
    assert not (tmp_path / "fig1_disturbance.png").exists()
    for key in ("npz", "summary_csv", "report_md", "fig_trajectory", "fig_thrust", "fig_errors"):
        assert files[key].is_file(), key
    _assert_links_exist(files["report_md"])
    with files["summary_csv"].open(newline="", encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh))
    assert [r["controller"] for r in rows] == ["i-mpc"]
    assert list(rows[0]) == ["controller", *report.SUMMARY_COLUMNS]


def test_write_run_with_observer_links_fig1(
    runs: dict[str, SimResult], short_scenario: Scenario, tmp_path: Path
) -> None:
    files = report.write_run(tmp_path, runs["dob-smc"], short_scenario)
    assert "fig1_disturbance.png" in _assert_links_exist(files["report_md"])


def test_write_comparison_has_no_letter_columns(
    runs: dict[str, SimResult], short_scenario: Scenario, tmp_path: Path
) -> None:
    files = report.write_comparison(tmp_path, runs, short_scenario)
    header = files["rms_csv"].read_text(encoding="utf-8").splitlines()[0].split(",")
    assert header[:2] == ["axis", "unit"]
    assert not any(h.startswith("letter_") for h in header)
    text = files["report_md"].read_text(encoding="utf-8")
    assert "Differences from the letter" not in text
    _assert_links_exist(files["report_md"])


def test_npz_round_trip(runs: dict[str, SimResult], paper_files: dict[str, Path]) -> None:
    files = paper_files
    with np.load(files["npz_dob-mpc"]) as z:
        np.testing.assert_array_equal(z["eta"], runs["dob-mpc"].eta)
        np.testing.assert_array_equal(z["thrust"], runs["dob-mpc"].thrust)


def test_write_needs_runs(short_scenario: Scenario, tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="results"):
        report.write_paper(tmp_path, {}, short_scenario)


def test_ordering() -> None:
    values = {"a": [1, 5, 3, 2, 2, 9], "b": [2, 1, 3.5, 1, 3, 8], "c": [3, 2, 1, 0.5, 1, 7]}
    assert report.ordering(values) == [
        ("a", "c"), ("b", "a"), ("c", "b"), ("c", "a"), ("c", "b"), ("c", "a")
    ]


def test_table1_markdown_flags_rows_that_differ(
    runs: dict[str, SimResult], short_scenario: Scenario
) -> None:
    md = report.table1_markdown(runs, short_scenario, with_letter=True)
    ours = report.ordering({k: r.rms() for k, r in runs.items()})
    theirs = report.ordering(letter.TABLE1)
    n_diff = sum(1 for a, b in zip(ours, theirs, strict=True) if a != b)
    assert md.count("**no**") == n_diff
    assert md.count("| yes |") == 6 - n_diff


# -------------------------------------------------------------------------------- letter


def test_letter_table1_values() -> None:
    # spot checks against the printed Table 1
    assert letter.table1("dob-mpc")[0] == 0.0097
    assert letter.table1("i-mpc")[2] == 0.5654
    assert letter.table1("dob-smc")[5] == 0.0736
    assert set(letter.TABLE1) == set(msvctl.KINDS)
    # the letter's own claim: DOB-MPC best, I-MPC worst in every row
    assert report.ordering(letter.TABLE1) == [("dob-mpc", "i-mpc")] * 6
    with pytest.raises(KeyError, match="Table 1"):
        letter.table1("pid")
