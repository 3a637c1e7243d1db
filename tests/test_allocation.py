"""Allocation settings through the Python API and the scenario file ([allocation])."""

from __future__ import annotations

import numpy as np
import pytest

import msvctl
from msvctl.control.allocation import AXES, priority_levels
from msvctl.errors import ConfigError, ControllerError
from msvctl.scenario.defaults import controller_defaults
from msvctl.scenario.scenario import scenario_replace

VEH = msvctl.load_vehicle("jiaolong")


def test_priority_levels_spec() -> None:
    assert priority_levels(None) == (0,) * 6
    assert priority_levels([["heave", "roll", "pitch"]]) == (1, 1, 0, 0, 0, 1)
    assert priority_levels([["yaw"], [0, "sway"]]) == (1, 1, 2, 2, 2, 0)
    assert priority_levels([0, 0, 1, 1, 0, 2]) == (0, 0, 1, 1, 0, 2)
    with pytest.raises(ValueError, match="unknown axis 'depth'"):
        priority_levels([["depth"]])
    with pytest.raises(ValueError, match="already in group 0"):
        priority_levels([["heave"], ["heave"]])
    with pytest.raises(ValueError, match=r"priorities\[0\]: must be a non-empty list"):
        priority_levels(["heave"])
    with pytest.raises(ValueError, match=r"levels must be 0\.\.5"):
        priority_levels([0, 0, 0, 0, 0, 6])


def test_controller_passes_allocation_settings_to_c() -> None:
    ctrl = msvctl.Controller(
        VEH, thrust_limits=True, wrench_weights=[1, 2, 3, 4, 5, 6],
        priorities=[["heave", "roll", "pitch"]], thrust_rate_limits=np.full(8, 500.0),
        alloc_method="clip",
    )
    a = ctrl.cdata.alloc
    assert [a.priority[j] for j in range(6)] == [1, 1, 0, 0, 0, 1]
    assert [a.wrench_weight[j] for j in range(6)] == [1, 2, 3, 4, 5, 6]
    assert a.use_rate == 1 and a.rate_limit[7] == 500.0
    assert a.method == ctrl.backend.lib.MSV_ALLOC_CLIP
    with pytest.raises(ValueError, match="alloc_method"):
        msvctl.Controller(VEH, alloc_method="best")


def test_rate_limit_in_the_controller_counts_from_the_last_thrust() -> None:
    """|T_k - T_(k-1)| <= rate dt between steps; the first step counts from zero."""
    rate, dt = 400.0, 0.05
    ctrl = msvctl.Controller(VEH, dt=dt, thrust_limits=True,
                             thrust_rate_limits=np.full(8, rate))
    eta_r = np.array([0, 0, 10.0, 0, 0, 0])
    prev = np.zeros(8)
    for k in range(5):
        out = ctrl.step(eta_r + np.array([2.0 * (k + 1), -1.0, 0.5, 0, 0, 0.1]), np.zeros(6), eta_r,
                        np.zeros(6), np.zeros(6))
        assert np.all(np.abs(out.thrust - prev) <= rate * dt * (1 + 1e-12))
        prev = out.thrust


def test_allocator_errors_are_clear() -> None:
    with pytest.raises(ControllerError, match="MSV_E_PARAM"):
        msvctl.Allocator(VEH, wrench_weights=[1, 1, 0, 1, 1, 1])
    with pytest.raises(ControllerError, match="MSV_E_PARAM"):
        msvctl.Allocator(VEH, rate_limits=np.full(8, -1.0))
    with pytest.raises(ValueError, match=r"max_iterations must be 1\.\.32"):
        msvctl.Allocator(VEH, max_iterations=0)
    with pytest.raises(ValueError, match="method must be one of"):
        msvctl.Allocator(VEH, method="fast")
    with pytest.raises(ValueError, match="dt is required"):
        msvctl.Allocator(VEH).run(np.zeros(6), t_prev=np.zeros(8))
    with pytest.raises(ValueError, match=r"tau must have shape \(6,\)"):
        msvctl.Allocator(VEH).run(np.zeros(5))


def test_budget_of_one_iteration_is_flagged_and_feasible() -> None:
    tau = np.array([3000.0, -2500, 1800, -900, 700, 1200])
    one = msvctl.Allocator(VEH, max_iterations=1).run(tau)
    full = msvctl.Allocator(VEH).run(tau)
    clip = msvctl.Allocator(VEH, method="clip").run(tau)
    B = msvctl.model.thruster_matrix(VEH)
    assert one.capped and not full.capped and clip.iterations == 0
    assert np.all(np.abs(one.thrust) <= VEH.thrust_max)
    err = [np.linalg.norm(B @ r.thrust - tau) for r in (full, one, clip)]
    assert err[0] <= err[1] + 1e-9 <= err[2] + 2e-9


def test_lost_directions_of_the_lateral_pair() -> None:
    """T7 + T8 (indices 6, 7) lost: one direction, involving sway and yaw, reported the same
    by the allocator and the controller."""
    lost = msvctl.Allocator(VEH).set_faults([6, 7])
    assert lost.lost_dof == 1 and lost.rank == 5
    assert set(lost.axes) >= {"sway", "yaw"}
    ctrl = msvctl.Controller(VEH)
    assert ctrl.set_faults([6, 7]) == 1
    np.testing.assert_allclose(np.abs(ctrl.lost().directions), np.abs(lost.directions),
                               atol=1e-12)
    assert ctrl.lost().axes == lost.axes
    assert all(a in AXES for a in lost.axes)


def test_scenario_allocation_table() -> None:
    sc = msvctl.load_scenario("realistic_dive")
    table = {"priorities": [["heave", "roll", "pitch"]], "wrench_weights": 2.0,
             "rate_limit": 1500.0, "method": "optimal"}
    s2 = scenario_replace(sc, allocation=table)
    assert s2.allocation.priorities == (1, 1, 0, 0, 0, 1)
    assert s2.allocation.wrench_weights == (2.0,) * 6
    assert s2.allocation.rate_limit == (1500.0,) * 8
    from msvctl.control.factory import controller_for
    a = controller_for(s2, "dob-mpc").cdata.alloc
    assert [a.priority[j] for j in range(6)] == [1, 1, 0, 0, 0, 1] and a.rate_limit[0] == 1500.0
    for bad, field, msg in (
        ({"priorities": [["depth"]]}, "allocation.priorities", "unknown axis 'depth'"),
        ({"priorities": "heave"}, "allocation.priorities", "list of groups"),
        ({"wrench_weights": [1, 1, 1, 1, 1, -1]}, "allocation.wrench_weights", ""),
        ({"method": "best"}, "allocation.method", "optimal, clip"),
        ({"rate_limit": -5.0}, "allocation.rate_limit", ""),
        ({"ratelimit": 5.0}, "allocation", "ratelimit"),
        ({"step_iterations": -1}, "allocation.step_iterations", ">= 0"),
        ({"step_iterations": 256}, "allocation.step_iterations", "<= 255"),
        ({"step_iterations": 2.5}, "allocation.step_iterations", "integer"),
    ):
        with pytest.raises(ConfigError) as exc:
            scenario_replace(sc, allocation=bad)
        assert field in str(exc.value) and msg in str(exc.value)
    # a step budget with priorities is accepted (it bounds the priority solve too), and the
    # default budget applies with them
    s3 = scenario_replace(sc, allocation={"step_iterations": 2, "priorities": [["heave"]]})
    assert s3.allocation.step_iterations == 2
    assert controller_for(s3, "dob-mpc").cdata.alloc_step_iter == 2
    s4 = scenario_replace(sc, allocation={"priorities": [["heave"]]})
    assert s4.allocation.step_iterations == controller_defaults()["step_iterations"] == 3


def test_optimal_allocation_beats_clipping_in_the_loop() -> None:
    """current_step saturates after its current step (about 19 % of the samples): over the
    run the optimal allocator achieves the commanded wrench better than clipping (it is the
    least-squares optimum at every sample) and the vehicle tracks better."""
    sc = msvctl.load_scenario("current_step")
    res = {}
    for method in ("optimal", "clip"):
        s = scenario_replace(sc, allocation={"method": method})
        res[method] = msvctl.simulate(s, controller="dob-mpc")
    B = msvctl.model.thruster_matrix(VEH)
    werr = {m: np.sqrt(np.mean(np.sum((r.thrust @ B.T - r.tau) ** 2, axis=1)))
            for m, r in res.items()}
    assert werr["optimal"] < werr["clip"]
    assert res["optimal"].metrics()["position_error_rms"] < res["clip"].metrics()[
        "position_error_rms"]


def test_step_budget_settings() -> None:
    """alloc_step_iterations reaches the C struct, with priorities too (the budget bounds
    the priority solve over all its levels; the C default applies with them); out of range
    it is refused in Python and in C."""
    assert msvctl.Controller(VEH, alloc_step_iterations=3).cdata.alloc_step_iter == 3
    for bad in (-1, 256, 2.5, True):
        with pytest.raises(ValueError, match=r"alloc_step_iterations must be an integer 0\.\.255"):
            msvctl.Controller(VEH, alloc_step_iterations=bad)
    prio = msvctl.Controller(VEH, alloc_step_iterations=2, priorities=[["heave"]])
    assert prio.cdata.alloc_step_iter == 2 and prio.cdata.alloc.n_levels == 2
    assert msvctl.Controller(VEH, priorities=[["heave"]]).cdata.alloc_step_iter == 3
    be = msvctl.Controller(VEH)._be
    cfg = be.ffi.new("msv_ctrl_config *")
    c = be.ffi.new("msv_ctrl *")
    for step_iter, prio, status in ((255, 0, 0), (256, 0, be.lib.MSV_E_PARAM),
                                    (3, 1, 0), (256, 1, be.lib.MSV_E_PARAM), (0, 1, 0)):
        assert be.ctrl_config_default(cfg) == 0
        cfg.vehicle = msvctl.Controller(VEH)._cfg.vehicle
        cfg.alloc_step_iter = step_iter
        cfg.axis_priority[2] = prio
        assert be.lib.msv_ctrl_init(c, cfg) == status, (step_iter, prio)


def test_step_budget_catches_up_from_the_warm_start() -> None:
    """current_step with a budget of 3 iterations per step (the scenario's setting) against
    no budget, on the same inputs (the run's measurements and references replayed into two
    controllers, so that both see the same samples): the budget binds only on the samples
    where the current sets in (a steady saturated sample needs 3), each capped thrust is in
    the box and its wrench error no larger than clipping's, and the next samples, warm
    started from the unfinished working set, return to the unbudgeted thrust."""
    from msvctl.control.factory import controller_for

    sc = msvctl.load_scenario("current_step")
    assert sc.allocation.step_iterations == 3
    res = msvctl.simulate(sc, controller="dob-mpc")
    _, _, eta_ddot_r = sc.reference().evaluate(res.t_steps)
    free = scenario_replace(sc, **{"allocation.step_iterations": 0})
    ctrls = {"budget": controller_for(sc, "dob-mpc"), "none": controller_for(free, "dob-mpc")}
    clip = msvctl.Allocator(VEH, method="clip")
    B = msvctl.model.thruster_matrix(VEH)
    lo, hi = VEH.thrust_min, VEH.thrust_max
    thrust = {k: np.zeros_like(res.thrust) for k in ctrls}
    capped = []
    for k in range(res.t_steps.size):
        args = (res.eta_meas[k], res.nu_meas[k], res.eta_r[k], res.eta_dot_r[k],
                eta_ddot_r[k])  # fmt: skip
        out = {name: c.step(*args) for name, c in ctrls.items()}
        for name, o in out.items():
            thrust[name][k] = o.thrust
        ob = out["budget"]
        assert ob.alloc_iterations <= 3
        if ob.alloc_capped:
            capped.append(k)
            assert np.all(ob.thrust >= lo) and np.all(ob.thrust <= hi)
            tc = clip.run(ob.tau).thrust
            err_b = np.linalg.norm(B @ ob.thrust - ob.tau)
            # the allocator's guarantee, to float-free rounding of a ~10 kN wrench
            assert err_b <= np.linalg.norm(B @ tc - ob.tau) * (1 + 1e-9) + 1e-9
    # the replay of the scenario's own setting reproduces the run
    np.testing.assert_array_equal(thrust["budget"], res.thrust)
    diff = np.abs(thrust["budget"] - thrust["none"]).max(axis=1)
    scale = float(np.max(hi))
    assert 1 <= len(capped) <= 10, capped
    late = [k for k in np.flatnonzero(diff > 1e-9 * scale)
            if not any(0 <= k - c <= 2 for c in capped)]
    assert late == [], late  # back on the unbudgeted thrust within two samples of a cap


@pytest.mark.parametrize("precision", ["double", "float"])
def test_pseudo_inverse_exact_under_a_wide_wrench_weight_spread(precision: str) -> None:
    """Unsaturated wrenches are met to the working precision whatever the spread of the wrench
    weights: the pseudo-inverse decides its rank on the equilibrated Gram, whose unit
    diagonal does not depend on S. With S from 0.05 to 20 the weighted Gram's eigenvalues
    spread beyond float's rank tolerance (1e-5) and the pitch column was dropped (2 of
    300 N m met, the failing case below). The bound is that of a solve through the
    normal equations with Jacobi scaling: c n eps kappa, kappa the condition number of the
    equilibrated Gram (n = 6, c = 6: at most 12 eps kappa measured over 437 random cases)."""
    eps = float(np.finfo(np.float32 if precision == "float" else np.float64).eps)
    B = msvctl.Allocator(VEH, precision=precision).B  # (as the allocator has it)
    rng = np.random.default_rng(7)
    cases = [(np.array([1, 1, 1, 1, 0.125, 9.0]), np.ones(8), [0],
              np.array([0, 0, 0, 0, 30.0, 0]))]
    while len(cases) < 40:
        f = sorted(rng.choice(8, int(rng.integers(0, 3)), replace=False).tolist())
        s = np.exp(rng.uniform(np.log(0.05), np.log(20.0), 6))
        w = np.exp(rng.uniform(np.log(0.1), np.log(10.0), 8))
        h = [i for i in range(8) if i not in f]
        if np.linalg.matrix_rank(B[:, h]) == 6:  # no direction lost
            cases.append((s, w, f, rng.normal(size=6) * [50, 50, 50, 30, 30, 30]))
    for s, w, f, tau in cases:
        h = [i for i in range(8) if i not in f]
        M = s[:, None] * B[:, h] / np.sqrt(w[h])
        G = M @ M.T
        d = 1.0 / np.sqrt(np.diag(G))
        kappa = np.linalg.cond(d[:, None] * G * d)
        a = msvctl.Allocator(VEH, thrust_weights=w, wrench_weights=s, precision=precision,
                             thrust_limits=False)
        a.set_faults(f)
        r = a.run(tau)
        err = np.linalg.norm(s * (B @ r.thrust - tau)) / np.linalg.norm(s * tau)
        assert err <= 36 * eps * kappa, (s, w, f, err, kappa)
        assert np.all(r.thrust[f] == 0.0)
