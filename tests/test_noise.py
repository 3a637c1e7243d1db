"""The recommended setting for real sensors (issue 8, docs/noise.md) does what is claimed.

The claims (docs/sea.md, the comment in noisy_sensors.toml) are for the full
560 s scenarios, which take about 1.5 s each: the tests run them whole. Bounds have a factor
of about 2 on the measured figures (position RMS 1.03 cm, max 3.3 cm, saturated 1.0 %,
659 N/s; over five sensor-noise seeds RMS 0.93-1.15 cm, saturation 0.8-1.6 %).
"""

from __future__ import annotations

import math

import pytest

from msvctl.control.controller import controller_defaults
from msvctl.scenario.scenario import load_scenario, scenario_replace
from msvctl.sim.loop import simulate

#: The [controller] keys of the recommended setting (noisy_sensors.toml).
RECOMMENDED = {
    "observer_bandwidth": (1.0,) * 6,
    "Tp": 2.0,
    "observer_order": 2,
    "pose_filter_gain": (0.2, 0.2, 1.0, 0.0, 0.0, 0.0),
    "velocity_filter_bandwidth": (3.0,) * 6,
}

#: The letter's setting (the C defaults).
LETTER = {
    "observer_bandwidth": 70.0,
    "Tp": 2.0,
    "observer_order": 1,
    "pose_filter_gain": 0.0,
    "velocity_filter_bandwidth": 0.0,
}


def _with(name: str, keys: dict[str, object]) -> object:
    return scenario_replace(
        load_scenario(name),
        **{f"controller__{k}": list(v) if isinstance(v, tuple) else v for k, v in keys.items()},
    )


def test_noisy_sensors_ships_the_recommended_setting() -> None:
    c = load_scenario("noisy_sensors").controller
    for key, want in RECOMMENDED.items():
        got = getattr(c, key)
        assert (tuple(got) if isinstance(got, tuple) else got) == want, key


def test_c_defaults_and_the_clean_scenarios_stay_the_letters() -> None:
    d = controller_defaults()
    assert d["observer_order"] == 1
    assert all(x == 0.0 for x in d["pose_filter_gain"])
    assert all(x == 0.0 for x in d["velocity_filter_bandwidth"])
    for name in ("realistic_dive", "current_step", "thruster_failure", "dropouts"):
        c = load_scenario(name).controller
        assert c.observer_bandwidth == (70.0,) * 6 and c.Tp == 2.0 and c.observer_order == 1
        assert set(c.pose_filter_gain) == {0.0} and set(c.velocity_filter_bandwidth) == {0.0}


def test_recommended_setting_meets_the_issue_aim_on_noisy_sensors() -> None:
    """Issue 8's aim: saturated under 10 % of the time with position RMS under 5 cm."""
    m = simulate("noisy_sensors", "dob-mpc").metrics()
    assert m["saturation_fraction"] < 0.05  # measured 1.0 %
    assert m["position_error_rms"] < 0.025  # 1.03 cm
    assert m["position_error_max"] < 0.1 and m["within_1m"]  # 3.3 cm
    assert math.degrees(m["attitude_error_rms"]) < 0.1  # 0.049 deg
    assert m["thrust_rate"] < 1500.0  # 659 N/s (the linear model of docs/noise.md: 693)
    assert m["error_steps"] == 0


def test_letters_setting_saturates_on_noisy_sensors() -> None:
    """The contrast: the letter's Lambda = 70 differentiates the noise (W_hat noise about
    6.5 kN in surge against 873 N thrusters): every sample saturated."""
    m = simulate(_with("noisy_sensors", LETTER), "dob-mpc").metrics()  # type: ignore[arg-type]
    assert m["saturation_fraction"] > 0.95  # measured 100 %
    assert m["thrust_rate"] > 10000.0  # 20 kN/s


@pytest.mark.parametrize(("name", "rms_max", "max_max"), [
    ("realistic_dive", 0.01, 0.05),  # measured 0.30 cm / 1.9 cm (letter's: 0.006 / 0.03 cm)
    ("current_step", 0.0484, 0.2),  # 4.41 / 16.1 cm; bound: 1.1 x the letter's 4.40 cm
])
def test_recommended_setting_keeps_the_noise_free_cases(
    name: str, rms_max: float, max_max: float
) -> None:
    m = simulate(_with(name, RECOMMENDED), "dob-mpc").metrics()  # type: ignore[arg-type]
    assert m["position_error_rms"] < rms_max
    assert m["position_error_max"] < max_max and m["within_1m"]
