"""The thrusters known to the controller (issue 20, docs/thrusters.md): the configuration's
checks with named fields, and the closed-loop figures of ``thruster_lag`` (DOB-MPC, the
scenario's settings, one run each; the C SIL engine, under a second a run).

The aims are issue 20's: saturated under 5 % of the time and position RMS <= 5 mm with the
1 s lag told, the thrust rate of the 0.3 s lag told within 2x of the lag-free run. Where the
figures sit against them (bench/thruster_lag.py, bench/results/thruster_lag.json): 0 %
saturated, 1.3 mm, 1.45x. The thrust rate's margin is the maths of the compensation: the
command c = T_hat + G (T_w - T_hat) passes the part of the wanted thrust that changes from
sample to sample (the Gauss-Markov disturbance, white steps of dt: mean |d2T| ~ mean |dT| in
the lag-free run) with gain G, while T_hat, T_w through a lag of tc / G (6 samples for 0.3 s),
moves little within one: for white steps of T_w the rate of c is sqrt(G^2 + (G - 1)^2 b / 2)
times theirs (b = a G, the share of T_hat's step per sample, 0.23 at 0.3 s: 1.5 * 1.005),
and the smooth part passes with gain 1: about G = 1.5 times the lag-free rate, not 2.
"""

from __future__ import annotations

import numpy as np
import pytest

import msvctl
from msvctl.control.controller import controller_defaults
from msvctl.errors import ConfigError, ControllerError
from msvctl.scenario.scenario import load_scenario, scenario_replace


def _metrics(sc: msvctl.Scenario | str) -> dict[str, float]:
    m = msvctl.simulate(sc, "dob-mpc").metrics()
    return {k: float(m[k]) for k in ("position_error_rms", "saturation_fraction", "thrust_rate")}


def _lag(tc: float, told: bool) -> msvctl.Scenario:
    base = load_scenario("realistic_dive")
    alloc = dict(base.raw["allocation"], time_constant=tc if told else 0.0)
    return scenario_replace(base, thruster_dynamics={"time_constant": tc}, allocation=alloc)


def test_thruster_lag_scenario_is_realistic_dive_with_the_lag_told() -> None:
    sc, base = load_scenario("thruster_lag"), load_scenario("realistic_dive")
    assert sc.thruster_dynamics is not None
    assert sc.thruster_dynamics.time_constant == (1.0,) * 8
    assert sc.allocation.time_constant == (1.0,) * 8
    assert sc.allocation.lag_gain is None  # the C default
    assert (sc.controller, sc.reference_config, sc.disturbance_config, sc.dt, sc.duration) == (
        base.controller, base.reference_config, base.disturbance_config, base.dt, base.duration)


def test_thruster_lag_figures() -> None:
    free = _metrics("realistic_dive")
    told = _metrics("thruster_lag")
    not_told = _metrics(_lag(1.0, told=False))
    # the aims (module docstring)
    assert told["saturation_fraction"] < 0.05
    assert told["position_error_rms"] <= 5e-3
    # the controller not told is what the issue measured: saturated most of the time
    assert not_told["saturation_fraction"] > 0.5
    # the 0.3 s lag told: the rate within 2x of the lag-free run; by the docstring's maths
    # between 1 (the smooth part) and 1.005 G (the white part) times it, G = 1.5 < 2
    g = controller_defaults()["thrust_lag_gain"]
    ratio = _metrics(_lag(0.3, told=True))["thrust_rate"] / free["thrust_rate"]
    # (1 %: the lagged loop's wanted thrust is not quite the lag-free one's)
    assert 1.0 < ratio <= 1.005 * g * 1.01 <= 2.0


def test_lag_gain_one_predicts_only_and_larger_gains_track_better() -> None:
    """G = 1 leaves the command the wanted thrust (the observer still told): its thrust rate
    is the lag-free run's to the smoothing of the lag; a larger G shortens the effective lag
    tc / G, so the error falls and the rate rises, in order."""
    base = _lag(0.3, told=True)
    runs = [
        _metrics(scenario_replace(base, allocation=dict(base.raw["allocation"], lag_gain=g)))
        for g in (1.0, 2.0, 3.0)
    ]
    rms = [r["position_error_rms"] for r in runs]
    rates = [r["thrust_rate"] for r in runs]
    assert rms[0] > rms[1] > rms[2]
    assert rates[0] < rates[1] < rates[2]


def test_tc_zero_is_bit_for_bit() -> None:
    """time_constant = 0 (told nothing) runs exactly the scenario without the key."""
    base = load_scenario("realistic_dive")
    zero = scenario_replace(base, allocation=dict(base.raw["allocation"], time_constant=0.0,
                                                  lag_gain=4.0))  # fmt: skip
    a, b = msvctl.simulate(base, "dob-mpc"), msvctl.simulate(zero, "dob-mpc")
    assert np.array_equal(a.thrust, b.thrust) and np.array_equal(a.eta, b.eta)


def test_configuration_errors_name_the_field() -> None:
    base = load_scenario("realistic_dive")
    alloc = dict(base.raw["allocation"])
    with pytest.raises(ConfigError, match=r"allocation\.time_constant"):
        scenario_replace(base, allocation=dict(alloc, time_constant=-1.0))
    with pytest.raises(ConfigError, match=r"allocation\.time_constant"):
        scenario_replace(base, allocation=dict(alloc, time_constant=[1.0, 2.0]))
    with pytest.raises(ConfigError, match=r"allocation\.lag_gain"):
        scenario_replace(base, allocation=dict(alloc, lag_gain=0.5))
    with pytest.raises(ValueError, match="thrust_time_constants"):
        msvctl.Controller("jiaolong", thrust_time_constants=[-1.0] * 8)
    with pytest.raises(ValueError, match="thrust_lag_gain"):
        msvctl.Controller("jiaolong", thrust_lag_gain=0.9)
    with pytest.raises(ValueError, match="thrust_time_constants"):
        msvctl.Controller("jiaolong", thrust_time_constants=[1.0] * 3)
    with pytest.raises(ValueError, match="thrust_time_constants"):
        msvctl.Controller("jiaolong", thrust_time_constants=[float("nan")] * 8)
    # what the Python checks do not see, the C init refuses (MSV_E_NONFINITE)
    with pytest.raises(ControllerError, match="NONFINITE"):
        msvctl.Controller("jiaolong", thrust_lag_gain=float("inf"))
