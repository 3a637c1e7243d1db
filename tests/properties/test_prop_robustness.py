"""Robustness of the controller's C step: non-finite inputs, extreme inputs, determinism."""

from __future__ import annotations

import numpy as np
from hypothesis import event, example, given, settings
from hypothesis import strategies as st
from prop_harness import (
    PAPER,
    VEHICLE,
    harmonic_disturbances,
    n_examples,
    run_loop,
    state_except_reprime,
    state_fields_bytes,
)

import msvctl
from msvctl.scenario.disturbances import Harmonic

FIELDS = ("eta", "nu", "eta_r", "eta_dot_r", "eta_ddot_r")
kinds = st.sampled_from(sorted(msvctl.KINDS))
bad_values = st.sampled_from([np.nan, np.inf, -np.inf])
finite = st.floats(allow_nan=False, allow_infinity=False)


def _warm(kind: str, steps: int = 3) -> tuple[msvctl.Controller, list[np.ndarray]]:
    """A controller with some history (observer primed, integral nonzero)."""
    ctrl = msvctl.Controller(VEHICLE, kind, thrust_limits=True)
    ref = PAPER.reference()
    eta_r, v_r, a_r = ref.evaluate(1.0)
    inp = [eta_r + 0.1, np.full(6, 0.05), eta_r, v_r, a_r]
    for _ in range(steps):
        ctrl.step(*inp)
    return ctrl, inp


@settings(max_examples=n_examples(100))
@given(kind=kinds, field=st.sampled_from(FIELDS), idx=st.integers(0, 5), bad=bad_values,
       extra=st.lists(st.tuples(st.sampled_from(FIELDS), st.integers(0, 5), bad_values),
                      max_size=3))
def test_nonfinite_input_rejected(kind, field, idx, bad, extra) -> None:  # type: ignore[no-untyped-def]
    """NaN/Inf anywhere: MSV_E_NONFINITE, zero thrust, state bit-for-bit unchanged except
    the documented re-prime flag, which is set."""
    ctrl, inp = _warm(kind)
    args = [a.copy() for a in inp]
    args[FIELDS.index(field)][idx] = bad
    for f, i, v in extra:
        args[FIELDS.index(f)][i] = v
    assert ctrl.cdata.reprime == 0
    before = state_except_reprime(ctrl)
    try:
        ctrl.step(*args)
    except msvctl.ControllerError as err:
        assert err.status_name == "MSV_E_NONFINITE"
        out = err.output  # type: ignore[attr-defined]
        assert np.all(out.thrust == 0.0)
        assert out.status == err.status
    else:
        raise AssertionError("non-finite input accepted")
    assert state_except_reprime(ctrl) == before
    assert ctrl.cdata.reprime == 1
    # and the controller still works, identically to one that never saw the bad input but
    # was told the sample was missing (skip)
    twin, _ = _warm(kind)
    twin.skip()
    assert twin.state_bytes() == ctrl.state_bytes()
    a = ctrl.step(*inp)
    b = twin.step(*inp)
    assert a.thrust.tobytes() == b.thrust.tobytes()


@settings(max_examples=n_examples(50))
@given(kind=kinds, idx=st.integers(0, VEHICLE.n_thrusters - 1), bad=bad_values)
def test_nonfinite_applied_thrust_rejected(kind: str, idx: int, bad: float) -> None:
    """report_applied with NaN/Inf: MSV_E_NONFINITE and the state unchanged."""
    ctrl, _ = _warm(kind)
    t = np.zeros(VEHICLE.n_thrusters)
    t[idx] = bad
    before = ctrl.state_bytes()
    try:
        ctrl.report_applied(t)
    except msvctl.ControllerError as err:
        assert err.status_name == "MSV_E_NONFINITE"
    else:
        raise AssertionError("non-finite applied thrust accepted")
    assert ctrl.state_bytes() == before


def _six(lo: float, hi: float) -> st.SearchStrategy[list[float]]:
    return st.lists(st.floats(lo, hi), min_size=6, max_size=6)


#: the valid range: every input a vehicle can see (positions and references up to 10 km,
#: angles over several turns, pitch inside the 80 deg limit with a margin, speeds up to
#: 5 m/s and 1 rad/s, reference rates likewise); the step must succeed on all of it
valid_inputs = st.tuples(
    st.tuples(*[st.floats(-1e4, 1e4)] * 3, st.floats(-20.0, 20.0), st.floats(-1.3, 1.3),
              st.floats(-20.0, 20.0)).map(list),
    st.tuples(*[st.floats(-5.0, 5.0)] * 3, *[st.floats(-1.0, 1.0)] * 3).map(list),
    st.tuples(*[st.floats(-1e4, 1e4)] * 3, *[st.floats(-20.0, 20.0)] * 3).map(list),
    _six(-5.0, 5.0),
    _six(-2.0, 2.0),
).map(list)
#: beyond it: any finite double (up to 1e308), the pitch anywhere
wild_inputs = st.lists(st.lists(finite, min_size=6, max_size=6), min_size=5, max_size=5)

VALID_EXAMPLE = [[1.0, 2.0, 3.0, 0.1, 0.2, 0.3], [0.5] * 6, [0.0] * 6, [0.1] * 6, [0.0] * 6]
WILD_EXAMPLE = [[1e308] * 6, [0.0] * 6, [0.0] * 6, [0.0] * 6, [0.0] * 6]
BRANCHES: dict[str, int] = {}


@settings(max_examples=n_examples(150))
@given(kind=kinds, case=st.one_of(valid_inputs.map(lambda a: ("valid", a)),
                                  wild_inputs.map(lambda a: ("wild", a))))
@example(kind="dob-mpc", case=("valid", VALID_EXAMPLE))
@example(kind="i-mpc", case=("wild", WILD_EXAMPLE))
def finite_input_property(kind: str, case: tuple[str, list[list[float]]]) -> None:
    """Any finite input: finite output, or a ControllerError with zero thrust and the state
    unchanged but the re-prime flag (e.g. MSV_E_PITCH beyond 80 deg, MSV_E_NONFINITE on
    overflow). Inside the valid range only the first: the step succeeds."""
    where, args = case
    ctrl, _ = _warm(kind)
    before = state_except_reprime(ctrl)
    try:
        out = ctrl.step(*[np.array(a) for a in args])
    except msvctl.ControllerError as err:
        assert where == "wild", f"valid input refused: {err}"
        assert np.all(err.output.thrust == 0.0)  # type: ignore[attr-defined]
        assert err.status != 0
        assert state_except_reprime(ctrl) == before
        assert ctrl.cdata.reprime == 1
        BRANCHES[f"{where} error"] = BRANCHES.get(f"{where} error", 0) + 1
        event(f"{where}: {err.status_name}")
        return
    for name in ("thrust", "tau", "tau_achieved", "w_hat"):
        assert np.all(np.isfinite(getattr(out, name))), name
    assert np.all(out.thrust <= VEHICLE.thrust_max) and np.all(out.thrust >= VEHICLE.thrust_min)
    BRANCHES[f"{where} ok"] = BRANCHES.get(f"{where} ok", 0) + 1
    event(f"{where}: ok")


def test_finite_input_finite_output_or_clean_error() -> None:
    """The property above over both ranges, with its branches counted: the success branch
    runs in every valid example, and valid examples are a good share of all (one_of draws
    both alternatives; at least a quarter once there are 20 examples or more); the wild
    range reaches the error branch."""
    BRANCHES.clear()
    finite_input_property()
    total = sum(BRANCHES.values())
    valid = BRANCHES.get("valid ok", 0)
    assert BRANCHES.get("valid error", 0) == 0  # (the property asserts it already)
    assert valid >= 1 and BRANCHES.get("wild error", 0) >= 1, BRANCHES
    if total >= 20:
        assert valid >= total / 4, BRANCHES


@settings(max_examples=n_examples(10))
@given(d=harmonic_disturbances(), kind=kinds, scales=st.just({"mass": 1.05, "damping": 0.95}))
def test_identical_runs_are_bitwise_identical(d: Harmonic, kind: str, scales) -> None:  # type: ignore[no-untyped-def]
    """Two identical closed-loop runs give bit-for-bit the same logs and final C state."""
    ref = PAPER.reference()
    eta0, nu0 = PAPER.initial_state(ref)
    runs, states = [], []
    for _ in range(2):
        ctrl = msvctl.Controller(VEHICLE, kind, dt=PAPER.dt)
        runs.append(run_loop(VEHICLE.perturbed(scales), VEHICLE, d, ref, 60, dt=PAPER.dt,
                             n_sub=PAPER.plant_substeps, eta0=eta0, nu0=nu0, controller=ctrl))
        states.append(state_fields_bytes(ctrl))
    a, b = runs
    for name in ("eta_f", "nu_f", "thrust", "w_hat", "w_minus"):
        assert getattr(a, name).tobytes() == getattr(b, name).tobytes(), name
    assert states[0] == states[1]


def test_state_bytes_identical_across_instances() -> None:
    a = msvctl.Controller(VEHICLE)
    b = msvctl.Controller(VEHICLE)
    assert a.state_bytes() == b.state_bytes()
