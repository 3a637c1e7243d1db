"""Processor-in-the-loop: the C controller on an emulated Cortex-M4F (QEMU mps2-an386,
float), the plant on the host (python/msvctl/target/pil.py, firmware/pil/).

Tolerances (docs/firmware.md, "Same numbers on host and target"): host and target build the same C
with -ffp-contract=off and IEEE single precision (round to nearest, subnormals); what
differs is libm (glibc on the host, newlib on the target: sinf, cosf, expf may differ by
one unit in the last place). A one-ulp change of a trigonometric value moves the wrench by
about FLT_EPSILON |tau| and the closed loop does not amplify it (the observer returns a
thrust difference as the same force difference): the thrust sequences of DOB-MPC agree to
THRUST_RTOL of the run's largest thrust (measured: 6.4e-6), and Table 1 to TABLE_RTOL (the
issue's 1 %; measured: 1.9e-5).

Budgets: instructions, stack and sizeof measured on the target are asserted against
firmware/budgets.toml (msvctl.target.pil.check_budget: a figure above its limit fails naming the
budget, the limit and the figure). Instruction counts are exact to one SysTick tick (40
instructions) and deterministic, so they may be asserted.

Needs gcc-arm-none-eabi, libnewlib-arm-none-eabi, qemu-system-arm and cmake; without them
the tests skip (and fail under CI=true, tests/toolcheck.py).
"""

from __future__ import annotations

import dataclasses
import importlib.util
import json
import os
import re
import struct
import sys
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

import msvctl
from msvctl.cli.main import main
from msvctl.control.controller import LIMITED_WRENCH_WEIGHTS
from msvctl.errors import ControllerError
from msvctl.target import pil
from toolcheck import require

ROOT = Path(__file__).resolve().parents[1]
PROTO = ROOT / "firmware" / "pil" / "pil_proto.h"
BUDGETS = ROOT / "firmware" / "budgets.toml"
ADVERSARIAL = ROOT / "bench" / "results" / "pil_adversarial.json"
ADVERSARIAL_SEARCHES = [ROOT / "bench" / "results" / f"pil_adversarial_{s}.json"
                        for s in ("seed5", "history3")]  # fmt: skip
THRUST_RTOL = 1e-4
TABLE_RTOL = 0.01
#: the budgets these tests assert (the others: tests/test_firmware_build.py via footprint)
PIL_BUDGETS = {"instructions.step_free", "instructions.step_saturated_default",
               "instructions.step_saturated_budget3", "instructions.navstep_median",
               "instructions.navstep_worst", "stack.navstep_painted",
               "ram.sizeof_nav_float",
               # the worst case per optimisation level: its results files, tests/test_worst_case.py
               "instructions.step_saturated_default_Os",
               "instructions.step_saturated_default_O3",
               # with axis priorities: its results file, tests/test_worst_case.py
               "instructions.step_saturated_priorities"}  # fmt: skip


def _budgets() -> dict[str, pil.Budget]:
    return pil.load_budgets(BUDGETS)


def _bench_adversarial():  # type: ignore[no-untyped-def]
    """bench/pil_adversarial.py as a module (its generators drive the CI sample)."""
    spec = importlib.util.spec_from_file_location("pil_adversarial",
                                                  ROOT / "bench" / "pil_adversarial.py")
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    sys.modules.setdefault("pil_adversarial", mod)
    spec.loader.exec_module(mod)
    return mod


# ---- no tools needed ---------------------------------------------------------------------


def _defines(text: str) -> dict[str, str]:
    return dict(re.findall(r"^#define (MSV_PIL_\w+) +(\S+)", text, re.M))


def test_protocol_constants_match_the_firmware_header() -> None:
    d = _defines(PROTO.read_text())
    num = {
        k: int(v.rstrip("u"), 0) for k, v in d.items() if re.fullmatch(r"0x[0-9A-Fa-f]+u?|\d+u?", v)
    }
    assert num["MSV_PIL_MAGIC_HOST"] == pil.MAGIC_HOST
    assert num["MSV_PIL_MAGIC_TARGET"] == pil.MAGIC_TARGET
    assert num["MSV_PIL_VERSION"] == pil.VERSION
    assert num["MSV_PIL_HEADER_BYTES"] == pil.HEADER_BYTES
    assert num["MSV_PIL_REPLY"] == pil.REPLY
    for name in ("INIT", "STEP", "SKIP", "RESET", "SET_FAULTS", "REPORT_APPLIED", "ALLOC",
                 "QUIT", "HELLO", "ERROR", "STACK_OVERFLOW", "STEP_TIME_ALLOC",
                 "HELLO_WORDS", "NAV_INIT", "NAVSTEP", "NAVSTEP_NAV_ONLY", "LAST"):  # fmt: skip
        assert num[f"MSV_PIL_{name}"] == getattr(pil, name), name
    assert num["MSV_PIL_N_OFFSETS"] == len(pil.OFFSETS)
    assert d["MSV_PIL_IN_NAME"].strip('"') == pil.IN_NAME
    assert d["MSV_PIL_OUT_NAME"].strip('"') == pil.OUT_NAME
    body = PROTO.read_text().split("#define MSV_PIL_OFFSETS(X)", 1)[1].split("#endif")[0]
    pairs = re.findall(r"X\((\w+), ([\w.]+)\)", body)
    assert [(s, tuple(m.split("."))) for s, m in pairs] == list(pil.OFFSETS)


def test_missing_tools_name_the_debian_package(monkeypatch: pytest.MonkeyPatch,
                                               tmp_path: Path) -> None:  # fmt: skip
    monkeypatch.setenv("PATH", str(tmp_path))
    for env in ("MSVCTL_ARM_GCC", "MSVCTL_QEMU", "MSVCTL_CMAKE"):
        monkeypatch.delenv(env, raising=False)
    with pytest.raises(pil.ToolchainError, match="gcc-arm-none-eabi"):
        pil.find_tools()


def test_missing_qemu_names_its_package(monkeypatch: pytest.MonkeyPatch) -> None:
    try:
        pil.find_tools(need_qemu=False)
    except pil.ToolchainError as exc:
        require(False, str(exc))  # a skip, but a failure under CI=true
    monkeypatch.setenv("MSVCTL_QEMU", "/nonexistent/qemu-system-arm")
    with pytest.raises(pil.ToolchainError, match="Debian package qemu-system-arm"):
        pil.find_tools()


def test_every_budget_has_a_check() -> None:
    """Every entry of firmware/budgets.toml is asserted somewhere: the instruction budgets
    here, the others by tools/footprint.py (tests/test_firmware_build.py)."""
    sys.path.insert(0, str(ROOT / "tools"))
    import footprint

    names = set(_budgets())
    assert names == PIL_BUDGETS | footprint.FOOTPRINT_BUDGETS, names ^ (
        PIL_BUDGETS | footprint.FOOTPRINT_BUDGETS)


def test_a_figure_above_its_budget_fails_naming_budget_limit_and_figure(tmp_path: Path) -> None:
    b = _budgets()["instructions.step_free"]
    b.check(b.limit)  # at the limit: met
    with pytest.raises(pil.BudgetExceeded) as ei:
        pil.check_budget("instructions.step_free", b.limit + 40, "a planted step", _budgets())
    msg = str(ei.value)
    assert "instructions.step_free" in msg and f"limit {b.limit:,}" in msg, msg
    assert f"measured {b.limit + 40:,}" in msg and "a planted step" in msg, msg
    with pytest.raises(pil.PilError, match="no budget"):
        pil.check_budget("instructions.nothing", 1, budgets=_budgets())
    bad = tmp_path / "budgets.toml"
    bad.write_text("[instructions]\nstep_free = 2.5\n")
    with pytest.raises(pil.PilError, match="step_free must be a non-negative integer"):
        pil.load_budgets(bad)
    bad.write_text("[speed]\nstep = 1\n")
    with pytest.raises(pil.PilError, match=r"unknown budget table \[speed\]"):
        pil.load_budgets(bad)


# ---- on the target -------------------------------------------------------------------------


@pytest.fixture(scope="module")
def tools() -> pil.Tools:
    try:
        return pil.find_tools()
    except pil.ToolchainError as exc:
        require(False, str(exc))
        raise


@pytest.fixture(scope="module")
def elf(tools: pil.Tools, tmp_path_factory: pytest.TempPathFactory) -> Iterator[Path]:
    """The firmware for 8 thrusters (the bundled vehicle), float, -O2, built once into a
    fresh cache folder that every run of this module then uses ($MSVCTL_PIL_BUILD_DIR)."""
    old = os.environ.get("MSVCTL_PIL_BUILD_DIR")
    os.environ["MSVCTL_PIL_BUILD_DIR"] = str(tmp_path_factory.mktemp("pil-cache"))
    try:
        yield pil.build_firmware(8, "float", tools=tools)
    finally:
        if old is None:
            os.environ.pop("MSVCTL_PIL_BUILD_DIR", None)
        else:
            os.environ["MSVCTL_PIL_BUILD_DIR"] = old


@pytest.fixture(scope="module")
def paper_short() -> msvctl.Scenario:
    return dataclasses.replace(msvctl.load_scenario("paper"), duration=5.0)


def test_short_pil_run_matches_the_host_float_build(
    paper_short: msvctl.Scenario, elf: Path
) -> None:
    """A few seconds of the paper scenario on the target: every step succeeds, the thrust
    sequence is the host float build's within THRUST_RTOL, and the target reports its
    instructions and stack for every step."""
    res = pil.simulate_pil(paper_short, "dob-mpc")
    host = msvctl.simulate(paper_short, "dob-mpc", precision="float")
    n = paper_short.n_steps
    assert res.thrust.shape == host.thrust.shape == (n, 8)
    assert not res.status.any()
    scale = np.abs(host.thrust).max()
    err = np.abs(res.thrust - host.thrust).max()
    print(f"\nPIL vs host float, {n} steps: max |dT| = {err:.3g} N of max |T| {scale:.4g} N")
    assert err <= THRUST_RTOL * scale
    np.testing.assert_allclose(res.eta, host.eta, rtol=0, atol=1e-6 * (1 + np.abs(host.eta)).max())
    m = res.meta
    ins, stack = m["target_instructions"], m["target_stack"]
    assert ins.shape == stack.shape == (n,)
    # the counters run (a step is two 6x6 products at least, ~100 multiply-adds each; a
    # frame at least): lower bounds of sanity; the upper ones are the budgets
    assert (ins > 500).all() and (stack > 64).all()
    assert m["target_init_instructions"] > 0 and m["target_init_stack"] > 64
    assert not res.sat_mask.any()  # the paper scenario has no thrust limits: free steps
    budgets = _budgets()
    pil.check_budget("instructions.step_free", ins.max(), "paper, first 5 s", budgets)
    pil.check_budget("stack.step_painted", stack.max(), "paper, first 5 s", budgets)
    pil.check_budget("stack.init_painted", m["target_init_stack"], "paper init", budgets)
    pil.check_budget("ram.sizeof_ctrl_float", m["target_sizeof_ctrl"], "HELLO record", budgets)
    alloc = m["target_alloc_instructions"]
    assert (alloc > 0).all() and (alloc < ins).all()


def test_paper_table1_on_the_target_within_1_percent_of_the_host(elf: Path) -> None:
    """The whole paper scenario (DOB-MPC, 2000 steps) PIL: Table 1 (RMS over the settle
    window) within 1 % of the host float build, thrust within THRUST_RTOL."""
    sc = msvctl.load_scenario("paper")
    res = pil.simulate_pil(sc, "dob-mpc")
    host = msvctl.simulate(sc, "dob-mpc", precision="float")
    rel = np.abs(res.rms() - host.rms()) / host.rms()
    scale = np.abs(host.thrust).max()
    err = np.abs(res.thrust - host.thrust).max()
    s = pil.target_summary(res)
    print(f"\nTable 1 PIL/host - 1: {np.array2string(rel, precision=2)}; max |dT| {err:.3g} N "
          f"of {scale:.4g} N; instructions median {s['median']:.0f} max {s['max']:.0f}; "
          f"stack step {s['stack_step']:.0f} B init {s['stack_init']:.0f} B")  # fmt: skip
    assert (rel <= TABLE_RTOL).all(), rel
    assert err <= THRUST_RTOL * scale
    assert not res.sat_mask.any()
    pil.check_budget("instructions.step_free", s["max"], "paper, every step", _budgets())


def _host_and_target(elf: Path, kind: str = "dob-mpc"):  # type: ignore[no-untyped-def]
    from msvctl.control.factory import controller_for  # (not imported by msvctl itself)

    sc = msvctl.load_scenario("realistic_dive")
    host = controller_for(sc, kind, precision="float")
    twin = controller_for(sc, kind, precision="float")
    target = pil.PilTarget(elf, 8)
    return sc, host, pil.PilController(twin, target), target


def test_every_call_agrees_with_the_host(elf: Path) -> None:
    """step, set_faults (lost DOF), report_applied, skip, reset and an error (NaN input:
    MSV_E_NONFINITE with zero thrust) give the host's results on the target."""
    sc, host, tgt, target = _host_and_target(elf)
    try:
        ref = sc.reference()
        t = np.arange(40) * sc.dt
        eta_r, eta_dot_r, eta_ddot_r = ref.evaluate(t)
        eta, nu = sc.initial_state(ref)
        rng = np.random.default_rng(7)
        for k in range(40):
            e = eta + 0.01 * rng.standard_normal(6)
            v = nu + 0.01 * rng.standard_normal(6)
            args = (e, v, eta_r[k], eta_dot_r[k], eta_ddot_r[k])
            if k == 10:
                assert tgt.set_faults([0, 3]) == host.set_faults([0, 3])
                assert tgt.lost().rank == host.lost().rank
                assert tgt.lost().axes == host.lost().axes
            if k == 15:
                applied = 0.5 * np.ones(8) * 100.0
                host.report_applied(applied)
                tgt.report_applied(applied)
            if k == 20:
                host.skip()
                tgt.skip()
            if k == 25:
                bad = (np.full(6, np.nan), *args[1:])
                with pytest.raises(ControllerError, match="MSV_E_NONFINITE") as ei:
                    tgt.step(*bad)
                assert not ei.value.output.thrust.any()  # type: ignore[attr-defined]
                with pytest.raises(ControllerError):
                    host.step(*bad)
                continue
            if k == 30:
                host.reset()
                tgt.reset()
            a, b = host.step(*args), tgt.step(*args)
            scale = 1.0 + np.abs(a.thrust).max()
            assert np.abs(a.thrust - b.thrust).max() <= THRUST_RTOL * scale, k
            assert a.sat_mask == b.sat_mask
        statuses = [s[0] for s in tgt.steps]
        assert statuses.count(2) == 1  # MSV_E_NONFINITE, the one bad sample
    finally:
        target.close()


def test_fault_scenario_runs_on_the_target(elf: Path) -> None:
    """A scenario with a thruster fault (thruster_failure, the fault 1 s into a 3 s run and
    reported 0.5 s later) runs PIL: the simulation loop asks the controller for its lost
    directions after set_faults, and the thrust agrees with the host float build."""
    from msvctl.scenario.scenario import scenario_replace

    sc = msvctl.load_scenario("thruster_failure")
    ev = dict(sc.raw["events"][0], time=1.0)
    short = scenario_replace(sc, duration=3.0, events=[ev])
    res = pil.simulate_pil(short, "dob-mpc")
    host = msvctl.simulate(short, "dob-mpc", precision="float")
    assert not res.status.any()
    assert res.fault_known.any() and (res.fault_known == host.fault_known).all()
    scale = np.abs(host.thrust).max()
    assert np.abs(res.thrust - host.thrust).max() <= THRUST_RTOL * scale
    failed = res.fault_known != 0
    assert not res.thrust[failed, 0].any()  # T1 (index 0) at zero once the fault is known


def test_every_thruster_failed_on_the_target(elf: Path) -> None:
    """Every thruster failing 1 s into a 3 s run: set_faults is MSV_E_NO_THRUST on the
    target and the host alike (the mask applied on both, 6 DOF lost), and every later step
    an error step with zero thrust, as in the host float build's run."""
    from msvctl.scenario.scenario import scenario_replace

    sc = msvctl.load_scenario("thruster_failure")
    names = list(sc.nominal_vehicle().thruster_names)
    ev = dict(sc.raw["events"][0], time=1.0, thrusters=names)
    short = scenario_replace(sc, duration=3.0, events=[ev])
    res = pil.simulate_pil(short, "dob-mpc")
    host = msvctl.simulate(short, "dob-mpc", precision="float")
    known = res.fault_known != 0
    assert known.any() and (res.fault_known == host.fault_known).all()
    assert (res.status == host.status).all() and res.status[known].all()
    assert not res.thrust[known].any() and (res.lost_dof[known] == 6).all()
    scale = np.abs(host.thrust).max()
    assert np.abs(res.thrust - host.thrust).max() <= THRUST_RTOL * scale


def test_saturated_allocation_is_timed_on_the_target(elf: Path) -> None:
    """ALLOC: msv_alloc_run of the controller's allocator on wrenches beyond the thrust
    limits; the thrust is within the limits and equals the host allocator's."""
    sc, _, tgt, target = _host_and_target(elf)
    try:
        veh = sc.nominal_vehicle()
        # the controller's allocator: with thrust limits its default wrench weighting
        alloc = msvctl.Allocator(veh, thrust_limits=True, precision="float",
                                 wrench_weights=LIMITED_WRENCH_WEIGHTS)
        # the same C, no contraction, and the solver uses + - * / and sqrt only (correctly
        # rounded on both): the target's thrust is the host's, bit for bit
        rng = np.random.default_rng(3)
        for _ in range(5):
            tau = rng.uniform(-4, 4, 6) * 872.8
            m, thrust, iters = tgt.alloc(tau)
            ref = alloc.run(tau)
            assert m.status == 0 and m.instructions > 0 and iters == ref.iterations > 0
            assert np.all(thrust <= np.asarray(veh.thrust_max, dtype=np.float32))
            assert np.all(thrust >= np.asarray(veh.thrust_min, dtype=np.float32))
            np.testing.assert_array_equal(thrust, ref.thrust)
    finally:
        target.close()


@pytest.mark.parametrize(
    ("budget", "step_iter"),
    [("instructions.step_saturated_default", None), ("instructions.step_saturated_budget3", 3)],
)
def test_worst_saturated_step_on_adversarial_inputs_is_within_its_budget(
    elf: Path, tools: pil.Tools, budget: str, step_iter: int | None
) -> None:
    """The worst-case step (docs/firmware.md, "A bounded worst-case step"): DOB-MPC with
    thrust limits, in the default configuration (alloc_step_iter not set: the C default)
    and with the sea scenarios' budget of 3, on adversarial inputs: the worst ones
    bench/pil_adversarial.py's searches found (bench/results/pil_adversarial.json and the
    longer searches' _seed5 and _history3 files, replayed from a reset with their fault
    sets) and a fresh seeded sample of each of its generators
    (far-off random states, cold starts, reversals, sweeps, 1 and 2 failed thrusters). The
    counts are exact to 40 instructions: the worst saturated step is held to its budget,
    the stack of every step to the painted-stack budget."""
    adv = _bench_adversarial()
    budgets = _budgets()
    rig = adv.Rig(elf, tools.qemu, "dob-mpc", step_iter)
    runs = json.loads(ADVERSARIAL.read_text())["runs"]
    run = [r for r in runs if r["kind"] == "dob-mpc" and r["alloc_step_iter"] == rig.step_iter]
    # the longer searches' worst inputs too (budget 3 and 2 only)
    longer = [r for f in ADVERSARIAL_SEARCHES for r in json.loads(f.read_text())["runs"]
              if r["kind"] == "dob-mpc" and r["alloc_step_iter"] == rig.step_iter]  # fmt: skip
    try:
        assert run, (f"{ADVERSARIAL} has no run with alloc_step_iter = {rig.step_iter}: rerun "
                     "python bench/pil_adversarial.py (its docstring has the command)")  # fmt: skip
        steps = []
        for case in [c for r in run + longer for c in r["worst_cases"]]:
            got = rig.case(case["faults"], [np.asarray(x) for x in case["inputs"]])
            assert got.status == 0 and got.sat_mask != 0, case
            steps.append(got)
        replayed = max(s.instructions for s in steps)
        rng = np.random.default_rng(2718)
        for gen in adv.GENERATORS.values():
            steps += [s for _, _, s in gen(rig, rng, 40)]
    finally:
        rig.close()
    sat = [s for s in steps if s.sat_mask != 0 and s.status == 0]
    worst = max(s.instructions for s in sat)
    print(f"\nalloc_step_iter {rig.step_iter}: {len(sat)} saturated steps, worst {worst} "
          f"(the searches' worst replayed: {replayed}, in the results files "
          f"{max(r['worst'] for r in run + longer)}); "
          f"stack {max(s.stack for s in steps)} B")  # fmt: skip
    assert len(sat) >= 200  # the sample saturates (it is meant to)
    assert all(s.iterations <= rig.step_iter for s in sat) or rig.step_iter == 0
    what = f"DOB-MPC, alloc_step_iter {rig.step_iter}, adversarial sample"
    pil.check_budget(budget, worst, what, budgets)
    pil.check_budget("stack.step_painted", max(s.stack for s in steps), what, budgets)


def test_real_sensors_through_the_navigator_on_the_target_matches_the_host(elf: Path) -> None:
    """The first 60 s of real_sensors (issue 21) with navigator and controller on the target
    (NAVSTEP per sample, the pre-roll too): the thrust is the host float build's within
    THRUST_RTOL of the run's largest thrust, the estimate the controller was given and the
    pose within the paper test's tolerance, the navigator's modes and health words the
    same; delayed fixes were replayed; the pair's figures are within their budgets
    (median, worst, painted stack) and sizeof(msv_nav) within its RAM budget."""
    sc = dataclasses.replace(msvctl.load_scenario("real_sensors"), duration=60.0)
    res = pil.simulate_pil(sc, "dob-mpc")
    host = msvctl.simulate(sc, "dob-mpc", precision="float")
    n = sc.n_steps
    assert res.thrust.shape == host.thrust.shape == (n, 8)
    assert (res.status == host.status).all()
    scale = np.abs(host.thrust).max()
    err = np.abs(res.thrust - host.thrust).max()
    atol = 1e-6 * (1 + np.abs(host.eta)).max()
    np.testing.assert_allclose(res.eta, host.eta, rtol=0, atol=atol)
    np.testing.assert_allclose(res.eta_meas, host.eta_meas, rtol=0, atol=atol)
    assert (res.nav_mode == host.nav_mode).all() and (res.nav_health == host.nav_health).all()
    assert res.meta["navigator"] == host.meta["navigator"]
    m = res.meta
    ins, stack, replayed = m["target_instructions"], m["target_stack"], m["target_nav_replayed"]
    assert ins.shape == stack.shape == replayed.shape == (n,)
    assert (m["target_nav_instructions"] + m["target_ctrl_instructions"] == ins).all()
    assert (np.maximum(m["target_nav_stack"], m["target_ctrl_stack"]) == stack).all()
    assert m["target_nav_host_diff"] <= atol
    print(f"\nreal_sensors 60 s PIL vs host float: max |dT| = {err:.3g} N of {scale:.4g} N; "
          f"navigator+controller instructions median {np.median(ins):.0f}, worst "
          f"{ins.max()} (replaying {replayed[ins.argmax()]} samples); stack {stack.max()} B; "
          f"sizeof(msv_nav) {m['target_sizeof_nav']} B")  # fmt: skip
    assert err <= THRUST_RTOL * scale
    assert replayed.max() >= 10  # delayed fixes replayed (the acoustic fix's latency)
    budgets = _budgets()
    what = "real_sensors, first 60 s, navigator and controller"
    pil.check_budget("instructions.navstep_median", float(np.median(ins)), what, budgets)
    pil.check_budget("instructions.navstep_worst", ins.max(), what, budgets)
    pil.check_budget("stack.navstep_painted", stack.max(), what, budgets)
    pil.check_budget("ram.sizeof_nav_float", m["target_sizeof_nav"], "NAV_INIT reply", budgets)


def test_navstep_errors_mirror_the_host(elf: Path) -> None:
    """step_nav on the target raises as Controller.step_nav does: MSV_E_NAV before the
    navigator has a position (err.output the safe output, err.nav_output its invalid
    output); a navigator of another precision is a ValueError, one already stepped on the
    host a PilError (the target's would start from its configuration)."""
    from msvctl.control.navigator import Navigator

    sc, host, tgt, target = _host_and_target(elf)
    try:
        zero = np.zeros(6)
        errs = []
        for c in (host, tgt):
            nav = Navigator(dt=sc.dt, precision="float")
            with pytest.raises(ControllerError, match="MSV_E_NAV") as ei:
                c.step_nav(nav, {}, zero, zero, zero)
            errs.append(ei.value)
        for e in errs:
            assert not e.output.thrust.any()  # type: ignore[attr-defined]
            assert e.nav_output.mode == 2  # type: ignore[attr-defined]
        assert errs[0].nav_output.health == errs[1].nav_output.health  # type: ignore[attr-defined]
        assert tgt.nav_steps[-1][0] == errs[0].status
        # the old requests still work beside the navigator (both re-prime after the skip)
        ref = sc.reference()
        eta, nu = sc.initial_state(ref)
        r = ref.evaluate(np.zeros(1))
        a = host.step(eta, nu, r[0][0], r[1][0], r[2][0])
        b = tgt.step(eta, nu, r[0][0], r[1][0], r[2][0])
        assert np.abs(a.thrust - b.thrust).max() <= THRUST_RTOL * (1 + np.abs(a.thrust).max())
        with pytest.raises(ValueError, match="must share the C build"):
            pil.PilController(controller_for_float(sc), target).step_nav(
                Navigator(dt=sc.dt), {}, zero, zero, zero)
        stepped = Navigator(dt=sc.dt, precision="float")
        stepped.step({})
        with pytest.raises(pil.PilError, match="run 1 samples on the host"):
            pil.PilController(controller_for_float(sc), target).step_nav(
                stepped, {}, zero, zero, zero)
    finally:
        target.close()


def controller_for_float(sc: msvctl.Scenario) -> msvctl.Controller:
    from msvctl.control.factory import controller_for

    return controller_for(sc, "dob-mpc", precision="float")


def test_bad_records_get_a_clear_error(elf: Path) -> None:
    """A record without the magic word, or with a payload of the wrong length, makes the
    firmware answer with an ERROR record (PilError naming the fault) and exit 1."""
    with pil.PilTarget(elf, 8) as target:
        os.write(target._wfd, struct.pack("<IHHII", 0x12345678, pil.VERSION, pil.STEP, 1, 0))
        with pytest.raises(pil.PilError, match="bad magic word"):
            target._record()
        assert target.close() == 1
    with pil.PilTarget(elf, 8) as target:
        with pytest.raises(pil.PilError, match="payload length differs"):
            target.request(pil.STEP, b"\0" * 12)
        assert target.close() == 1
    with pil.PilTarget(elf, 8) as target:
        with pytest.raises(pil.PilError, match="protocol version"):
            os.write(target._wfd, struct.pack("<IHHII", pil.MAGIC_HOST, 99, pil.QUIT, 1, 0))
            target._record()


def test_firmware_for_another_thruster_count_is_refused(elf: Path) -> None:
    with pytest.raises(pil.PilError, match="MSV_MAX_THRUSTERS = 8, expected 6"):
        pil.PilTarget(elf, 6)


def test_cli_run_pil(tmp_path: Path, elf: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """`msvctl run SCENARIO --pil` runs the scenario on the target and reports its
    instructions per step; the per-step log is written."""
    src = (ROOT / "python" / "msvctl" / "scenarios" / "paper.toml").read_text()
    scen = tmp_path / "short.toml"
    src = re.sub(r"(?m)^duration = .*$", "duration = 2.0", src)
    src = re.sub(r"(?m)^settle_time = .*$", "settle_time = 0.0", src)
    scen.write_text(src.replace('name = "paper"', 'name = "short"'))
    out = tmp_path / "out"
    assert main(["run", str(scen), "--pil", "--quiet", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "instructions per step median" in text and "Cortex-M4F" in text
    rows = (out / "target_dob-mpc.csv").read_text().splitlines()
    assert rows[0].startswith("t,status,instructions") and len(rows) == 1 + 40
