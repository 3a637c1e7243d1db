"""Every thruster failed is an error (issue 22; ctrl.h, alloc.h): ``set_faults`` raises
ControllerError MSV_E_NO_THRUST with the mask applied, each step raises it with the safe
output until a thruster is back; in a simulation the run goes on with error steps, the C
loop and the Python loop alike.
"""

from __future__ import annotations

import numpy as np
import pytest

import msvctl
from msvctl.errors import ControllerError
from msvctl.scenario.scenario import scenario_replace

VEHICLE = msvctl.load_vehicle("jiaolong")
ALL = list(range(VEHICLE.n_thrusters))
PRECISIONS = ["double", "float"]


def _input() -> list[np.ndarray]:
    """A sample 1 m off in surge, moving: every kind commands a wrench."""
    eta = np.array([1.0, 0.0, 0.0, 0.0, 0.0, 0.1])
    nu = np.array([0.2, 0.0, 0.0, 0.0, 0.0, 0.0])
    z = np.zeros(6)
    return [eta, nu, z, z, z]


@pytest.mark.parametrize("precision", PRECISIONS)
@pytest.mark.parametrize("kind", sorted(msvctl.KINDS))
def test_every_thruster_failed_is_an_error(kind: str, precision: str) -> None:
    ctrl = msvctl.Controller(VEHICLE, kind, thrust_limits=True, precision=precision)  # type: ignore[arg-type]
    ctrl.step(*_input())
    with pytest.raises(ControllerError) as info:
        ctrl.set_faults(ALL)
    assert info.value.status_name == "MSV_E_NO_THRUST"
    assert "no healthy thruster" in str(info.value)
    lost = ctrl.lost()  # the mask was applied: all 6 wrench directions lost
    assert lost.rank == 0 and len(lost.axes) == 6
    for _ in range(3):
        with pytest.raises(ControllerError) as info:
            ctrl.step(*_input())
        assert info.value.status_name == "MSV_E_NO_THRUST"
        out = info.value.output  # type: ignore[attr-defined]
        assert not out.thrust.any() and not out.tau.any() and out.status == info.value.status
    # the laterals back: the call succeeds and the steps give thrust again, on them only
    assert ctrl.set_faults(ALL[:6]) >= 1
    out = ctrl.step(*_input())
    assert out.status == 0 and not out.thrust[:6].any() and out.thrust[6:].any()


@pytest.mark.parametrize("precision", PRECISIONS)
def test_the_allocator_refuses_with_zero_thrust(precision: str) -> None:
    al = msvctl.Allocator(VEHICLE, thrust_limits=True, precision=precision)  # type: ignore[arg-type]
    with pytest.raises(ControllerError, match="MSV_E_NO_THRUST"):
        al.set_faults(ALL)
    assert al.lost().rank == 0
    with pytest.raises(ControllerError, match="MSV_E_NO_THRUST"):
        al.run(np.array([100.0, 0.0, 50.0, 0.0, 0.0, 10.0]))
    al.set_faults([0])
    assert np.abs(al.run(np.array([100.0, 0.0, 50.0, 0.0, 0.0, 10.0])).thrust).max() > 0.0


@pytest.mark.parametrize("engine", ["c", "python"])
def test_a_run_goes_on_with_error_steps(engine: str) -> None:
    """Every thruster failing 1 s into a 3 s run (known 0.5 s later): the steps from then
    on are error steps with zero thrust and 6 DOF lost; both loops give the same run."""
    sc = msvctl.load_scenario("thruster_failure")
    names = list(VEHICLE.thruster_names)
    ev = dict(sc.raw["events"][0], time=1.0, thrusters=names)
    short = scenario_replace(sc, duration=3.0, events=[ev])
    res = msvctl.simulate(short, "dob-mpc", engine=engine)  # type: ignore[arg-type]
    known = res.fault_known == (1 << len(names)) - 1
    k0 = int(np.argmax(known))
    assert known[k0:].all() and not known[:k0].any()
    assert k0 == round((1.0 + ev["detection_delay"]) / sc.dt)
    no_thrust = int(msvctl.Controller(VEHICLE).backend.lib.MSV_E_NO_THRUST)
    assert (res.status[k0:] == no_thrust).all() and not res.status[:k0].any()
    assert not res.thrust[k0:].any() and (res.lost_dof[k0:] == 6).all()
    assert res.meta["faults"][-1]["lost_dof"] == 6
    other = msvctl.simulate(short, "dob-mpc", engine="python" if engine == "c" else "c")  # type: ignore[arg-type]
    assert np.array_equal(res.status, other.status)
    assert np.array_equal(res.thrust, other.thrust) and np.array_equal(res.eta, other.eta)
