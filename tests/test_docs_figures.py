"""The figures docs/ quotes in its prose are those of the results files their commands write.

Tables and sentences that are all figures are generated (``tools/docs_tables.py``,
``tests/test_docs_tables.py``); the figures that sit inside an argument in prose are checked
here instead: each is formatted from its results file (``bench/results/...``) as the page
writes it, and must appear in the page (whitespace and line breaks ignored). A results file
measured again, or a figure edited by hand, fails the test with the figure the file gives.
"""

from __future__ import annotations

import json
import math
import re
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "bench" / "results"


def _page(name: str) -> str:
    """A page of docs/ with its whitespace collapsed (a figure may straddle a line break)."""
    return " ".join((ROOT / "docs" / name).read_text(encoding="utf-8").split())


def _results(name: str) -> Any:
    return json.loads((RESULTS / name).read_text(encoding="utf-8"))


def _missing(page: str, phrases: list[str]) -> list[str]:
    return [p for p in phrases if " ".join(p.split()) not in page]


# --------------------------------------------------------------------- docs/noise.md


class _Noise:
    def __init__(self) -> None:
        d = _results("noise_tradeoff.json")
        self.d, self.der = d, d["derived"]
        self.runs = {(r["scenario"], json.dumps(r["setting"], sort_keys=True), r["sensor_seed"]): r
                     for r in d["runs"]}  # fmt: skip
        self.models = {json.dumps(m["setting"], sort_keys=True): m for m in d["models"]}
        self.replay = {json.dumps(r["setting"], sort_keys=True): r for r in d["replay"]}

    def run(self, scenario: str, s: dict[str, Any], seed: int | None = None) -> dict[str, Any]:
        return self.runs[(scenario, json.dumps(s, sort_keys=True), seed)]

    def model(self, s: dict[str, Any]) -> dict[str, Any]:
        return self.models[json.dumps(s, sort_keys=True)]

    def rep(self, s: dict[str, Any]) -> dict[str, Any]:
        return self.replay[json.dumps(s, sort_keys=True)]


def test_noise_prose_figures_are_the_study_s() -> None:
    n = _Noise()
    der, L, C, R = n.der, n.d["letter"], n.d["centre"], n.d["selected"]
    page = _page("noise.md")
    res = der["residual_std"]
    obs = {o["lam"]: o for o in der["observer_surge"]}
    tp2, tp4 = der["Tp2"], der["Tp4"]
    k0, k1 = tp2["k0"], tp2["k1"]
    M = der["M"]
    phrases = [
        # symbols: the nominal inertia's diagonal, the gains at Tp = 2, the thrust limit
        f"surge {M[0]:.0f} kg, sway {M[1]:.0f}, heave {M[2]:.0f}, roll {M[3]:.0f} kg m^2, "
        f"pitch {M[4]:.0f}, yaw {M[5]:.0f}",
        f"(Tp = 2 s: {k0:.3f}, {k1:.2f})", f"+-{der['thrust_max']:g} N per thruster",
        # 1.1: the residual's velocity noise and the first-order filter at Lambda = 70
        f"{res[0] / 1e3:.1f} kN in surge, {res[1] / 1e3:.1f} kN in sway, {res[2] / 1e3:.1f} kN "
        f"in heave, {res[4] / 1e3:.1f} kN m in pitch",
        f"phi = {obs[70.0]['phi']:.3f} and it passes {100 * obs[70.0]['white_pass']:.0f} %",
        f"W_hat carries {obs[70.0]['white'] / 1e3:.1f} kN of noise in surge",
        f"{round(obs[70.0]['white'] / der['thrust_max']) } times the thrust of one thruster"
        .replace("8 times", "eight times"),
        f"{1 / math.sqrt(1 - obs[1.0]['phi']):.1f} times too large at Lambda = 1",
        f"a further factor {round(obs[1.0]['exact'] / obs[1.0]['exact_order2'])} at Lambda = 1 "
        f"({obs[1.0]['exact_order2']:.0f} N instead of {obs[1.0]['exact']:.0f} N)",
        # 1.2: the law's terms, and what Lambda alone leaves saturated
        f"asks for {tp2['k0_M_sigma_p'][0] / 1e3:.3g}-{tp2['k0_M_sigma_p'][1] / 1e3:.3g} kN",
        f"({n.run('noisy_sensors', dict(L, lam=1.0))['sat']:.1f} % at Lambda = 1, "
        f"{n.run('noisy_sensors', dict(L, lam=0.3))['sat']:.0f} % at 0.3, table 1 below)",
        f"(Tp = 4: {tp4['k0_M_sigma_p'][0]:.0f} N and {tp4['k1_M_sigma_v'][0]:.0f} N in surge)",
        # 1.3: the pose filter at the study's gains
        f"the std falls from 5 cm to {1e3 * der['pose_filter']['std'][0]:.1f} mm and from 1 cm "
        f"to {1e3 * der['pose_filter']['std'][2]:.1f} mm",
        f"to about {der['pose_filter']['k0_M_std'][0]:.0f} N in surge and "
        f"{der['pose_filter']['k0_M_std'][1]:.0f} N in sway",
        "the optimum is K_c = {:.0f}-{:.0f} 1/s".format(
            min(n.d["pose_filter_optimum"][3:]), max(n.d["pose_filter_optimum"][3:])),
        # 1.4: the velocity low-pass and its stability limits
        f"(w_v = 3: {100 * der['velocity_filter']['variance_share']:.1f} %, std "
        f"{1e3 * der['velocity_filter']['std'][0]:.1f} mm/s), so k1 M sigma_v falls to "
        f"{der['velocity_filter']['k1_M_std'][0]:.0f} N in surge",
    ]
    lim = {(v["lam"], v["order"], v["Tp"]): v["min_velocity_bandwidth"]
           for v in der["velocity_stability"]}  # fmt: skip
    v1 = n.run("noisy_sensors", dict(C, vel=1.0))
    phrases += [
        f"faster than **{lim[(1.0, 2, 2.0)]:.2f} 1/s** at Lambda = 1 order 2 "
        f"({lim[(1.0, 1, 2.0)]:.2f} at order 1, {lim[(70.0, 1, 2.0)]:.2f} at Lambda = 70); at "
        f"Tp = 4, {lim[(1.0, 2, 4.0)]:.2f}",
        f"(pos max {100 * v1['pos_max']:.1f} cm, attitude {v1['att_deg']:.2f} deg against "
        f"{n.run('noisy_sensors', R)['att_deg']:.2f}",
        f"w_v = 3 keeps a factor {R['vel'] / lim[(1.0, 2, 2.0)]:.1f}",
        # 1.5: the model against the replay
        f"the model's rate ({n.model(L)['rate'] / 1e3:.0f} kN/s at the letter's setting) is "
        f"clipped by the thrusters to about {n.run('noisy_sensors', L)['rate'] / 1e3:.0f} kN/s",
    ]
    worst = max(n.replay.values(), key=lambda r: r["tau_measured"][3] / r["tau_model"][3])
    o2 = n.rep(dict(L, lam=1.0, order=2))
    phrases += [
        f"(replay up to {worst['tau_measured'][3] / worst['tau_model'][3]:.1f} times the "
        f"model's roll noise, e.g. {o2['tau_measured'][3]:.0f} against "
        f"{o2['tau_model'][3]:.0f} N m at Lambda = 1, order 2)",
        f"(replay {n.rep(R)['w_measured'][0]:.0f} N, model {n.rep(R)['w_model'][0]:.0f} N in "
        "surge)",
    ]
    # 2.1: the runs that left the 1 m radius
    out = [s for s in n.d["step1"] if not n.run("noisy_sensors", s)["within"]]
    assert [s["Tp"] for s in out] == [4.0, 8.0] and all(s["lam"] == 70.0 for s in out)
    phrases.append("except Tp 4 and Tp 8 at Lambda 70 (max "
                   + " and ".join(f"{n.run('noisy_sensors', s)['pos_max']:.2f}" for s in out)
                   + " m)")
    # 2.2: the noise part of the centre, and the pose filter's share
    phrases += [
        f"about {100 * n.model(C)['pos']:.1f} cm by the model",
        f"the pose filter is indispensable "
        f"({n.run('noisy_sensors', dict(C, pose=[0.0, 0.0]))['sat']:.1f} % without it)",
    ]
    # 2.4: the rule and the selected setting with its neighbours
    v2, v5 = (n.run("noisy_sensors", dict(R, vel=v)) for v in (2.0, 5.0))
    phrases += [
        f"(Lambda >= sqrt(k0), {math.sqrt(k0):.2f} 1/s at Tp = 2",
        f"**Lambda {R['lam']:g}, Tp {R['Tp']:g}, order {R['order']}, pose "
        f"{R['pose'][0]:g}/{R['pose'][1]:g}, velocity {R['vel']:g}**",
        f"(velocity 2: {100 * v2['pos_rms']:.2f} cm, {v2['rate']:.0f} N/s but a "
        f"{100 * n.run('realistic_dive', dict(R, vel=2.0))['pos_max']:.1f} cm clean maximum; "
        f"velocity 5: {100 * v5['pos_rms']:.2f} cm at {v5['rate']:.0f} N/s)",
    ]
    # 3: the noise-free cost
    cr, cl = n.run("realistic_dive", R), n.run("realistic_dive", L)
    phrases.append(
        f"{100 * cr['pos_rms']:.2f} cm RMS and {100 * cr['pos_max']:.1f} cm max on "
        f"`realistic_dive` against {100 * cl['pos_rms']:.3f} cm / {100 * cl['pos_max']:.3f} cm "
        "at the letter's setting")
    assert not _missing(page, phrases), _missing(page, phrases)


def test_noise_selection_is_what_noisy_sensors_ships() -> None:
    """The study's selected setting is the one ``noisy_sensors.toml`` ships and the page's
    TOML block shows."""
    from msvctl.scenario.scenario import load_scenario

    best = _results("noise_tradeoff.json")["selected"]
    c = load_scenario("noisy_sensors").controller
    assert set(c.observer_bandwidth) == {best["lam"]} and c.Tp == best["Tp"]
    assert c.observer_order == best["order"]
    assert tuple(c.pose_filter_gain) == (best["pose"][0], best["pose"][0], best["pose"][1],
                                         0.0, 0.0, 0.0)  # fmt: skip
    assert set(c.velocity_filter_bandwidth) == {best["vel"]}
    page = _page("noise.md")
    for line in (f"observer_bandwidth = {best['lam']}", f"observer_order = {best['order']}",
                 f"velocity_filter_bandwidth = {best['vel']}"):  # fmt: skip
        assert line in page, line


def test_noise_dob_smc_gain_against_the_thrusters() -> None:
    """docs/noise.md: DOB-SMC's switching gain K_s M per force axis against the thrusters."""
    import msvctl
    from msvctl.scenario.scenario import load_scenario

    sc = load_scenario("noisy_sensors")
    M = msvctl.model.mass_matrix(sc.nominal_vehicle())
    k_s = np.broadcast_to(np.asarray(sc.controller.k_s, dtype=float), (6,))
    ks = [float(k_s[j]) * float(M[j, j]) for j in range(3)]
    lim = float(max(sc.nominal_vehicle().thrust_max))
    phrase = (f"K_s M is {min(ks) / 1e3:.0f}-{max(ks) / 1e3:.0f} kN per axis against {lim:g} N "
              "thrusters")
    assert phrase in _page("noise.md"), phrase


# ------------------------------------------------------------------ docs/campaign.md


def test_campaign_refusal_is_the_command_s() -> None:
    """The refusal docs/campaign.md prints is what the command prints, and the prose's
    figures (the net weight against the vertical thrust) are its."""
    text = (ROOT / "docs" / "campaign.md").read_text(encoding="utf-8")
    block = re.search(r"```text\n\s*\$ (msvctl campaign [^\n]*)\n(.*?)```", text, re.S)
    assert block, "the refusal's text block is missing from docs/campaign.md"
    argv = block[1].split()[1:]
    proc = subprocess.run([sys.executable, "-m", "msvctl", *argv], capture_output=True,
                          text=True, timeout=120, check=False)  # fmt: skip
    assert proc.returncode == 2, proc.stderr
    printed = " ".join(proc.stderr.split())
    assert " ".join(block[2].split()) == printed
    m = re.search(r"net weight of up to ([\d.]+ kN) against ([\d.]+ kN)", printed)
    assert m, printed
    page = _page("campaign.md")
    assert f"is {m[1]} against {m[2]} of vertical thrust" in page


# ------------------------------------------------------------------ docs/firmware.md


def test_firmware_prose_figures_are_the_results_files() -> None:
    page = _page("firmware.md")
    fp = _results("footprint.json")
    size = fp["sizeof_float_m4f"]["msv_ctrl"]
    paper = next(r for r in _results("pil_cost_after.json")["steps"]
                 if (r["scenario"], r["controller"]) == ("paper", "dob-mpc"))  # fmt: skip
    period = 0.05 * 168e6  # instructions in a 50 ms period at 168 MHz, one per cycle
    adv = _results("pil_adversarial.json")
    default = next(r for r in adv["runs"] if r["budget_arg"] == "default")
    # the worst budgeted step anywhere: the sea scenarios without priorities, adversarial
    sea = [r["max"] for f in ("pil_cost_after.json", "pil_cost_sea.json")
           for r in _results(f)["steps"] if r["scenario"] != "two_thruster_failure"]
    worst = max([*sea, default["worst"]])
    phrases = [
        f"/* {size / 1024:.1f} kB in float:",
        f"a step takes about {round(paper['free_median'], -2):,.0f} instructions when no "
        f"thruster saturates ({100 * paper['free_max'] / period:.2f} % of a 50 ms period",
        f"about {100 * worst / period:.2f} % of the period at most",
        f"{default['calls']:,} steps per budget",
        f"from the ten worst draws ({adv['meta']['search']:,} cases)",
    ]
    assert not _missing(page, phrases), _missing(page, phrases)


def test_allocation_step_budget_binds_where_the_page_says() -> None:
    """docs/allocation.md: on current_step (DOB-MPC) the default budget of 3 binds on one
    sample (bench/results/step_budget_closed_loop.json)."""
    rows = _results("step_budget_closed_loop.json")["rows"]
    row = next(r for r in rows if (r["scenario"], r["alloc_step_iter"]) == ("current_step", 3))
    words = {1: "one", 2: "two", 3: "three"}
    phrase = f"the budget binds on {words[row['samples_differ']]} sample"
    assert phrase in _page("allocation.md"), phrase


# ------------------------------------------------------------------ docs/sea.md


def test_sea_lost_direction_is_the_allocator_s() -> None:
    """docs/sea.md: the lost wrench direction of two_thruster_failure (T7, T8 failed) is the
    one the allocator reports for that fault set, to the printed digits."""
    import msvctl

    sc = msvctl.load_scenario("two_thruster_failure")
    lost = msvctl.Allocator(sc.nominal_vehicle()).set_faults([6, 7])
    assert lost.lost_dof == 1
    v = lost.directions[0] * np.sign(lost.directions[0][5])  # the sign is arbitrary
    assert np.all(np.abs(v[[0, 2, 3, 4]]) < 1e-9), v  # only sway and yaw enter it
    phrase = f"{v[1]:.3f} sway + {v[5]:.3f} yaw"
    assert phrase in _page("sea.md"), phrase


# ------------------------------------------------------------------ docs/theory.md


def test_theory_figures_are_the_bounds_and_the_property_runs() -> None:
    """docs/theory.md: Theorem 1's constants at Tp = 2 s (msvctl.sim.theory, closed form)
    and the open-loop excess over the letter's eq. (8) (bench/results/property_ratios.json,
    the property runs' ratios)."""
    import msvctl
    from msvctl.sim import theory

    page = _page("theory.md")
    k0, k1 = msvctl.mpc_gains(2.0)
    b = theory.theorem1_bound(k0, k1)
    iss = theory.linear_iss(k0, k1)
    eq8 = next(r for r in _results("property_ratios.json") if "letter eq. 8" in r["bound"])
    phrases = [
        f"(k0 = {k0:.3f}, k1 = {k1:.2f}), Q = I: lmax(P) = {b.lam_max_P:.3f}, lmin(P) = "
        f"{b.lam_min_P:.3f}, sigma_bar = {b.sigma_bar(1.0):.2f} omega_bar",
        f"gamma = int |e^{{A2 s}} b| ds = {iss.gain:.2f} (`linear_iss`), is "
        f"{b.sigma_bar(1.0) / iss.gain:.1f} times sharper",
        f"(`kinematic_gain_bound`; {theory.kinematic_gain_bound(0.1):.2f} at theta = 0.1 rad)",
        f"median factor {eq8['median']:.1f} (worst {eq8['worst']:.0f} when",
    ]
    assert not _missing(page, phrases), _missing(page, phrases)


# ------------------------------------------------------------------ docs/hardening.md


def test_fuzz_long_run_ran_clean_and_is_the_page_s() -> None:
    d = _results("fuzz_long.json")
    assert d["findings"] == 0 and d["libfuzzer_exit"] == 0
    assert d["executions"] >= d["runs_asked"]
    page = _page("hardening.md")
    assert f"--runs {d['runs_asked']} --workers {d['workers']}" in page


# --------------------------------------------------------------------- docs/peers.md


def _matched_peers() -> Any:
    """bench/matched_peers.py as a module (the bench scripts are not a package)."""
    import importlib.util

    path = ROOT / "bench" / "matched_peers.py"
    spec = importlib.util.spec_from_file_location("_matched_peers", path)
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod
    spec.loader.exec_module(mod)
    return mod


def test_peers_results_are_the_settings_file_s() -> None:
    """Each row of matched_peers.json was run with the change that
    bench/peers/matched_peers.toml gives now (a setting edited without running the bench
    again fails here), and the matched Tp matches: T(DOB-MPC) / T(DOB-NMPC) within the
    stated tolerance."""
    mp = _matched_peers()
    settings = mp.load_settings()
    d = _results("matched_peers.json")
    sc = mp.load_scenario(settings["scenario"])
    assert [r["row"] for r in d["rows"]] == list(mp.ROWS)
    for r in d["rows"]:
        kind, changes = mp.row_changes(r["row"], sc, settings)
        assert (r["controller"], r["changes"]) == (kind, changes), r["row"]
        assert r["command"] == f"python bench/matched_peers.py --row {r['row']}"
    bw = d["bandwidth"]
    assert abs(bw["ratio"] - 1.0) <= settings["bandwidth"]["tolerance"], bw["ratio"]
    # the explicit law's time constant scales with Tp (k0 ~ 1/Tp^2, k1 ~ 1/Tp): the matched
    # Tp is 2 s x T(NMPC) / T(2 s), to the TOML's two digits (0.005 s of 0.33: 1.5 %) plus
    # the sampling's departure from the continuous law (measured 0.2 %)
    t = {k: v["geo_mean"] for k, v in bw["rows"].items()}
    want_tp = sc.controller.Tp * t["dob-nmpc"] / t["dob-mpc-letter"]
    assert abs(settings["dob_mpc"]["matched_Tp"] / want_tp - 1.0) < 0.02, want_tp
    scale = t["dob-mpc-matched"] / t["dob-mpc-letter"]
    assert abs(scale / (settings["dob_mpc"]["matched_Tp"] / sc.controller.Tp) - 1.0) < 0.01


def test_peers_settings_follow_their_derivations() -> None:
    """The boundary layer is K_s h (the thinnest that does not chatter: the discrete pole
    1 - K_s h / layer >= 0), and it does not chatter while sign() does; I-MPC's scaled K_I
    is k_a M_11 with k_a = k0 k1 / margin inside the Routh limit k0 k1."""
    mp = _matched_peers()
    settings = mp.load_settings()
    sc = mp.load_scenario(settings["scenario"])
    layer = settings["dob_smc"]["boundary_layer"]
    assert math.isclose(layer, sc.controller.k_s * sc.dt, rel_tol=1e-12)
    rows = {r["row"]: r for r in _results("matched_peers.json")["rows"]}
    smooth = rows["dob-mpc-letter"]["chattering_index"]
    # the layer's chattering is the loop's own (DOB-MPC's) within 1 %; sign()'s is 100x more
    assert abs(rows["dob-smc-layer"]["chattering_index"] / smooth - 1.0) < 0.01
    assert rows["dob-smc-letter"]["chattering_index"] > 100.0 * smooth
    g = mp.impc_scaled_gain(sc, settings)
    assert g["k_a"] < g["routh_limit"]
    assert math.isclose(g["k_i"], rows["i-mpc-scaled"]["changes"]["k_i"], rel_tol=1e-12)


def test_peers_c_rows_are_what_the_code_gives() -> None:
    """The rows of the C controllers, run again (the C engine, a fraction of a second each),
    give the results file's RMS: the table is the code's, not a stale measurement. The
    runs are deterministic, so only the JSON's decimal round trip (17 digits) separates
    them; 1e-9 relative leaves room for a compiler's different but correct rounding."""
    mp = _matched_peers()
    settings = mp.load_settings()
    sc = mp.load_scenario(settings["scenario"])
    d = _results("matched_peers.json")
    for r in d["rows"]:
        if r["controller"] == "dob-nmpc":
            continue  # CasADi/IPOPT, about a minute: the bench's
        again = mp.run_row(r["row"], settings, sc)
        np.testing.assert_allclose(again["rms"], r["rms"], rtol=1e-9, err_msg=r["row"])
    probe = mp.bandwidth(settings, ["dob-mpc-letter", "dob-mpc-matched"], lambda s: None)
    for name, v in probe["rows"].items():
        np.testing.assert_allclose(v["iae_time"], d["bandwidth"]["rows"][name]["iae_time"],
                                   rtol=1e-9, err_msg=name)  # fmt: skip


def test_peers_prose_figures_are_the_results_file_s() -> None:
    """The figures docs/peers.md argues with, from matched_peers.json."""
    d = _results("matched_peers.json")
    rows = {r["row"]: r for r in d["rows"]}
    bw = d["bandwidth"]["rows"]
    g = d["impc_gain"]
    nmpc_t = bw["dob-nmpc"]["iae_time"]
    chat = rows["dob-smc-letter"]["chattering_index"] / rows["dob-smc-layer"]["chattering_index"]
    rate = {round(rows[k]["thrust_rate"], 1) for k in ("dob-mpc-letter", "dob-mpc-matched",
                                                         "dob-nmpc")}  # fmt: skip
    assert len(rate) == 1  # the thrust rate does not tell them apart
    page = _page("peers.md")
    phrases = [
        f"{min(nmpc_t):.2f} s to {max(nmpc_t):.2f} s",
        f"rounded to {rows['dob-mpc-matched']['changes']['Tp']:g} s",
        f"({rate.pop():.1f} N/s at Tp = 2 s and at "
        f"{rows['dob-mpc-matched']['changes']['Tp']:g} s alike, and for DOB-NMPC)",
        f"M_11 (surge with added mass, {g['m11']:,.0f} kg)",
        f"(Routh; {g['routh_limit']:.2f} 1/s^3 at Tp = 2 s)",
        f"k_a = {g['letter_k_a']:.4f} 1/s^3**, "
        f"1/{round(g['routh_limit'] / g['letter_k_a'], -2):.0f}",
        f"({1e3 * rows['i-mpc-letter']['rms'][2]:.0f} mm of e_z on the paper scenario against "
        f"{1e3 * rows['i-mpc-scaled']['rms'][2]:.0f} mm scaled)",
        f"{round(chat, -2):,.0f} times larger",
    ]
    assert not _missing(page, phrases), _missing(page, phrases)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(pytest.main([__file__, "-q"]))
