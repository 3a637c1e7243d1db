"""The SIL loop in C (engine "c", c_src/ground/sil.c) against the Python loop (engine "python").

Both engines call the same C controller and plant with the same inputs in the same order:
the measurement model, the fault handling and the released reference are the same
operations in C as in numpy/Python (sil.c documents them; the released rate is summed left to
right in both). So the logs must be **bit-identical**, not only close: every array of
SimResult is compared with ``np.array_equal`` (NaN in the same places). A tolerance would
hide a step done in another order. The sea scenarios are shortened (event times, the
current step and drop-out windows scaled with the duration) to keep the Python runs short.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import msvctl
from msvctl.errors import ControllerError
from msvctl.scenario.scenario import Scenario
from msvctl.sim.loop import ENGINES, SimulationError, simulate

LOGS = (
    "t", "eta", "nu", "eta_r", "eta_dot_r", "thrust", "tau", "tau_achieved", "w_hat", "w_true",
    "disturbance", "sat_mask", "status", "eta_meas", "nu_meas", "thrust_applied", "current",
    "fault_mask", "fault_known", "lost_dof", "lost_axes",
)  # fmt: skip


def _short(sc: Scenario, duration: float) -> Scenario:
    """``sc`` over ``duration`` s with its event times, current step and drop-out windows
    scaled by the same factor (so that each still happens inside the run)."""
    f = duration / sc.duration
    events = tuple(dataclasses.replace(e, time=e.time * f) for e in sc.events)
    current = sc.current
    if current is not None and current.step_time is not None:
        current = dataclasses.replace(current, step_time=current.step_time * f)
    sensors = sc.sensors
    if sensors is not None:
        drops = tuple(
            dataclasses.replace(d, windows=tuple((a * f, b * f) for a, b in d.windows))
            for d in sensors.dropouts
        )
        sensors = dataclasses.replace(sensors, dropouts=drops)
    return dataclasses.replace(
        sc, duration=duration, events=events, current=current, sensors=sensors
    )


SCENARIOS = {
    "paper": None,  # whole run
    "current_step": 60.0,
    "noisy_sensors": 40.0,
    "sensor_dropouts": 70.0,  # the direct mode's drop-outs (dropouts runs the navigator)
    "thruster_failure": 40.0,
    "two_thruster_failure": 40.0,  # [guidance] lost_dof = "release"
    "realistic_dive": 40.0,
    "station_keeping": 40.0,
}


def _scenario(name: str) -> Scenario:
    from legacy_scenarios import sensor_dropouts

    sc = sensor_dropouts() if name == "sensor_dropouts" else msvctl.load_scenario(name)
    d = SCENARIOS[name]
    return sc if d is None else _short(sc, d)


def _assert_same(a: msvctl.SimResult, b: msvctl.SimResult) -> None:
    for name in LOGS:
        x, y = getattr(a, name), getattr(b, name)
        assert x.shape == y.shape, name
        assert x.dtype == y.dtype, name
        assert np.array_equal(x, y, equal_nan=True), (
            f"{name}: differs at {np.argwhere(~((x == y) | (np.isnan(x) & np.isnan(y))))[:5]}"
            if x.dtype.kind == "f"
            else f"{name}: differs"
        )
    assert a.meta["faults"] == b.meta["faults"]
    for key in ("vehicle", "plant_substeps", "precision"):
        assert a.meta[key] == b.meta[key]


@pytest.mark.parametrize("kind", sorted(msvctl.KINDS))
@pytest.mark.parametrize("name", sorted(SCENARIOS))
def test_c_loop_equals_python_loop(name: str, kind: str) -> None:
    sc = _scenario(name)
    py = simulate(sc, kind, engine="python")
    c = simulate(sc, kind, engine="c")
    assert py.meta["engine"] == "python" and c.meta["engine"] == "c"
    _assert_same(py, c)


def test_the_sea_is_exercised() -> None:
    """The shortened scenarios still contain what they are there for (else the comparison
    above would pass on a run without it)."""
    fail = simulate(_scenario("two_thruster_failure"), "dob-mpc")
    assert fail.meta["faults"] and fail.meta["faults"][0]["released"]
    assert fail.lost_dof is not None and fail.lost_dof.max() >= 1
    drops = simulate(_scenario("sensor_dropouts"), "dob-mpc")
    assert np.isnan(drops.nu_meas).any() and np.count_nonzero(drops.status) > 0
    cur = simulate(_scenario("current_step"), "dob-mpc")
    assert cur.current is not None and np.ptp(cur.current[:, 0]) > 0.1
    assert np.count_nonzero(simulate(_scenario("realistic_dive"), "dob-smc").sat_mask) > 0


def test_the_navigator_runs_the_python_loop() -> None:
    """A [navigator] scenario runs the Python loop (its engine says so), "c" is refused."""
    sc = _short(msvctl.load_scenario("dropouts"), 2.0)
    assert simulate(sc).meta["engine"] == "python"
    with pytest.raises(ValueError, match="navigator"):
        simulate(sc, engine="c")


def test_default_engine_is_c_and_python_where_it_must_be() -> None:
    sc = _short(msvctl.load_scenario("paper"), 5.0)
    assert simulate(sc).meta["engine"] == "c"
    assert simulate(sc, precision="float").meta["engine"] == "python"
    assert simulate(sc, make_controller=lambda c: _Wrapped(c)).meta["engine"] == "python"
    with pytest.raises(ValueError, match="engine"):
        simulate(sc, engine="c", precision="float")
    with pytest.raises(ValueError, match="engine"):
        simulate(sc, engine="c", make_controller=lambda c: _Wrapped(c))
    with pytest.raises(ValueError, match="engine must be one of"):
        simulate(sc, engine="fortran")  # type: ignore[arg-type]
    assert set(ENGINES) == {"auto", "c", "python"}


class _Wrapped:
    """A controller object that is not the library's Controller (as PIL or a Python law)."""

    def __init__(self, inner: msvctl.Controller) -> None:
        self._inner = inner
        self.vehicle = inner.vehicle

    def __getattr__(self, name: str) -> object:
        return getattr(self._inner, name)


def test_progress_is_reported_the_same() -> None:
    """The C run in pieces for the progress callback: same calls, same numbers."""
    sc = _scenario("noisy_sensors")
    calls: dict[str, list[float]] = {"python": [], "c": []}
    res = {
        e: simulate(sc, "dob-mpc", engine=e, progress=calls[e].append)  # type: ignore[arg-type]
        for e in ("python", "c")
    }
    assert calls["c"] == calls["python"]
    assert calls["c"][0] == 0.0 and calls["c"][-1] == 1.0 and len(calls["c"]) > 10
    _assert_same(res["python"], res["c"])
    _assert_same(res["c"], simulate(sc, "dob-mpc", engine="c"))


def test_divergence_raises_the_same_error() -> None:
    sc = _short(msvctl.load_scenario("paper"), 5.0)
    huge = {"type": "constant", "values": [1e300] * 6}
    bad = dataclasses.replace(sc, disturbance_config=(huge,))
    msgs = []
    for engine in ("python", "c"):
        with pytest.raises(SimulationError) as err:
            simulate(bad, "dob-mpc", engine=engine)  # type: ignore[arg-type]
        msgs.append(str(err.value))
    assert msgs[0] == msgs[1]
    assert "plant step at t = 0.000 s failed with dob-mpc" in msgs[1]


def test_bad_initial_state_raises_the_same_error() -> None:
    sc = _short(msvctl.load_scenario("paper"), 5.0)
    init = dataclasses.replace(sc.initial, mode="given", eta=(0.0,) * 4 + (np.nan, 0.0),
                               nu=(0.0,) * 6)  # fmt: skip
    bad = dataclasses.replace(sc, initial=init)
    msgs = []
    for engine in ("python", "c"):
        with pytest.raises(ControllerError) as err:
            simulate(bad, "dob-mpc", engine=engine)  # type: ignore[arg-type]
        msgs.append(str(err.value))
    assert msgs[0] == msgs[1] and "plant accel" in msgs[0]


def test_c_functions_reachable_and_checked() -> None:
    """The ground API is in the extension (both precisions) and refuses a NULL state."""
    for precision in ("double", "float"):
        be = msvctl._core.backend(precision)  # type: ignore[arg-type]
        lib, ffi = be.lib, be.ffi
        assert lib.msv_sil_release_mask(1 << 1) == 0b11
        assert lib.msv_sil_start(ffi.NULL, ffi.NULL, ffi.NULL, ffi.NULL, ffi.NULL) == lib.MSV_E_NULL
        s = ffi.new("msv_sil_state *")
        assert lib.msv_sil_run(s, ffi.NULL, ffi.NULL, ffi.NULL, ffi.NULL, 0) == lib.MSV_E_NOT_INIT


def test_seeded_runs_and_the_vehicle_cache() -> None:
    """A campaign's seeds (random parameter uncertainty, the disturbance): each seed the
    same in both engines, seeds differ from each other, and a seed run again after another
    (vehicles cached per nominal, uncertainty and seed) gives its first result again."""
    sc = _short(msvctl.load_scenario("station_keeping"), 10.0)
    assert sc.uncertainty.mode == "random"
    first = {s: simulate(sc, "dob-mpc", seed=s) for s in (1, 2)}
    for s in (1, 2):
        _assert_same(simulate(sc, "dob-mpc", seed=s, engine="python"), first[s])
    assert not np.array_equal(first[1].eta, first[2].eta)
    _assert_same(simulate(sc, "dob-mpc", seed=1), first[1])
