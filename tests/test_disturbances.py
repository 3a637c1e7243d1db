"""Disturbances: harmonic against hand values, Gauss-Markov determinism and statistics."""

from __future__ import annotations

import math

import numpy as np
import pytest

from msvctl.errors import ConfigError
from msvctl.scenario.disturbances import (
    Constant,
    GaussMarkov,
    Harmonic,
    Sum,
    Zero,
    make_disturbance,
)


def _two_harmonics() -> Harmonic:
    A1 = np.zeros((2, 6))
    A2 = np.zeros((2, 6))
    A1[0, 0], A2[0, 0] = 100.0, 50.0
    A1[1, 0], A2[1, 0] = -20.0, 0.0
    A1[1, 5], A2[1, 5] = 0.0, 300.0
    return Harmonic(A1, A2, omegas=[0.1, 0.5], phases=[0.3, -1.0])


def test_harmonic_against_hand_computed_value() -> None:
    d = _two_harmonics()
    t = 2.0
    # X = 100 cos(0.1*2 + 0.3) + 50 sin(0.5) - 20 cos(0.5*2 - 1.0) = 100 cos 0.5 + 50 sin 0.5 - 20
    x = 100 * math.cos(0.5) + 50 * math.sin(0.5) - 20.0
    # N = 300 sin(0.5*2 - 1.0) = 0
    out = d.evaluate(t)
    assert out.shape == (6,)
    assert out[0] == pytest.approx(x, rel=1e-15)
    assert out[0] == pytest.approx(91.72953, abs=1e-5)  # worked by hand: 87.75826 + 23.97128 - 20
    np.testing.assert_allclose(out[1:], 0.0, atol=1e-12)
    # At t = 0: X = 100 cos 0.3 + 50 sin 0.3 - 20 cos(-1); N = 300 sin(-1).
    out0 = d.evaluate(np.array([0.0, 2.0]))
    assert out0.shape == (2, 6)
    assert out0[0, 0] == pytest.approx(
        100 * math.cos(0.3) + 50 * math.sin(0.3) - 20 * math.cos(1.0)
    )
    assert out0[0, 5] == pytest.approx(300 * math.sin(-1.0))


def test_harmonic_draw_is_seeded_and_in_range() -> None:
    a = Harmonic.draw(3, (0.1, 0.5), 300.0, np.random.default_rng(1))
    b = Harmonic.draw(3, (0.1, 0.5), 300.0, np.random.default_rng(1))
    np.testing.assert_array_equal(a.cos_amplitudes, b.cos_amplitudes)
    assert np.all((a.omegas >= 0.1) & (a.omegas <= 0.5))
    assert np.all((a.phases >= 0.0) & (a.phases < 2 * math.pi))
    assert np.max(np.abs(a.sin_amplitudes)) <= 300.0
    # Bound of the sum: per axis sum_i |A_i1| + |A_i2|.
    t = np.linspace(0, 200, 4001)
    bound = np.sum(np.abs(a.cos_amplitudes) + np.abs(a.sin_amplitudes), axis=0)
    assert np.all(np.max(np.abs(a.evaluate(t)), axis=0) <= bound)


def test_paper_harmonic_matches_its_documented_draw() -> None:
    # paper.toml says its numbers are Harmonic.draw(3, (0.1, 0.5), 300, default_rng(2024))
    # rounded to 1e-4 (omegas, phases) and 0.1 (amplitudes).
    from msvctl.scenario.scenario import load_scenario

    cfg = load_scenario("paper").disturbance_config[0]
    h = Harmonic.draw(3, (0.1, 0.5), 300.0, np.random.default_rng(2024))
    np.testing.assert_allclose(cfg["omegas"], h.omegas, atol=0.5e-4)
    np.testing.assert_allclose(cfg["phases"], h.phases, atol=0.5e-4)
    np.testing.assert_allclose(cfg["cos_amplitudes"], h.cos_amplitudes, atol=0.05 + 1e-9)
    np.testing.assert_allclose(cfg["sin_amplitudes"], h.sin_amplitudes, atol=0.05 + 1e-9)


def test_constant_zero_and_sum() -> None:
    c = Constant([1, 2, 3, 4, 5, 6])
    t = np.array([0.0, 3.0])
    np.testing.assert_array_equal(c.evaluate(t), [[1, 2, 3, 4, 5, 6]] * 2)
    np.testing.assert_array_equal(Zero().evaluate(1.0), np.zeros(6))
    h = _two_harmonics()
    s = Sum([c, h])
    np.testing.assert_allclose(s.evaluate(t), c.evaluate(t) + h.evaluate(t), rtol=0, atol=1e-12)
    np.testing.assert_array_equal(Sum([]).evaluate(t), np.zeros((2, 6)))


def _gm(seed: int | list[int], duration: float = 100.0) -> GaussMarkov:
    return GaussMarkov(
        time_constant=[5.0, 10.0, 20.0, 5.0, 5.0, 5.0],
        std=[100.0, 200.0, 50.0, 0.0, 10.0, 10.0],
        duration=duration,
        step=0.05,
        seed=seed,
    )


def test_gauss_markov_is_deterministic() -> None:
    t = np.linspace(0.0, 100.0, 777)
    a, b, c = _gm(3), _gm(3), _gm(4)
    np.testing.assert_array_equal(a.evaluate(t), b.evaluate(t))  # bitwise
    assert np.max(np.abs(a.evaluate(t) - c.evaluate(t))) > 1.0
    # Axis with std 0 is exactly zero.
    assert not a.evaluate(t)[:, 3].any()


def test_gauss_markov_exact_on_grid_and_linear_between() -> None:
    g = _gm(1)
    k = 123
    tk = g.grid[k]
    np.testing.assert_array_equal(g.evaluate(tk), g.values[k])
    mid = g.evaluate(tk + 0.25 * g.step)
    np.testing.assert_allclose(mid, 0.75 * g.values[k] + 0.25 * g.values[k + 1], rtol=1e-12)
    # Covers [0, duration], errors outside.
    g.evaluate(100.0)
    with pytest.raises(ValueError, match="t:"):
        g.evaluate(-0.1)
    with pytest.raises(ValueError, match="t:"):
        g.evaluate(200.0)


def test_gauss_markov_stationary_std_and_correlation() -> None:
    # A long run, T = 2 s, h = 0.05 s: N = 200000 grid values cover 5000 time constants.
    T, sigma, h, dur = 2.0, 150.0, 0.05, 10000.0
    g = GaussMarkov(T, sigma, dur, h, seed=12)
    x = g.values[:, 0]
    # The sample variance of an AR(1) with lag-one correlation phi has a relative standard
    # error of about sqrt(2 (1 + phi^2) / ((1 - phi^2) N)); allow 4 of those.
    phi = math.exp(-h / T)
    n = x.size
    rel = math.sqrt(2 * (1 + phi**2) / ((1 - phi**2) * n))
    assert abs(np.var(x) / sigma**2 - 1.0) <= 4 * rel
    # Lag-one autocorrelation phi: standard error about sqrt((1 - phi^2) / N).
    r1 = np.corrcoef(x[:-1], x[1:])[0, 1]
    assert abs(r1 - phi) <= 4 * math.sqrt((1 - phi**2) / n)
    # Started from the stationary law: the first samples over many seeds have std sigma.
    x0 = np.array([GaussMarkov(T, sigma, 1.0, h, seed=s).values[0, 0] for s in range(400)])
    # std of a sample std from 400 normals: sigma / sqrt(2 * 400); allow 4 of those.
    assert abs(np.std(x0) - sigma) <= 4 * sigma / math.sqrt(800)


def test_factory_sum_seeds_and_empty() -> None:
    cfgs = [
        {"type": "constant", "values": [1, 0, 0, 0, 0, 0]},
        {"type": "gauss_markov", "time_constant": 10.0, "std": 5.0, "step": 0.1},
        {"type": "harmonic", "n_harmonics": 2, "omega_range": [0.1, 0.5], "amplitude_max": 10.0},
    ]
    t = np.linspace(0.0, 50.0, 101)
    a = make_disturbance(cfgs, 50.0, seed=1).evaluate(t)
    b = make_disturbance(cfgs, 50.0, seed=1).evaluate(t)
    c = make_disturbance(cfgs, 50.0, seed=2).evaluate(t)
    np.testing.assert_array_equal(a, b)
    assert np.max(np.abs(a - c)) > 0.1
    # An entry's own seed wins over the scenario seed.
    own = [dict(cfgs[1], seed=9)]
    np.testing.assert_array_equal(
        make_disturbance(own, 50.0, seed=1).evaluate(t),
        make_disturbance(own, 50.0, seed=2).evaluate(t),
    )
    assert isinstance(make_disturbance([], 50.0, seed=0), Zero)


@pytest.mark.parametrize(
    ("cfg", "field"),
    [
        ({"type": "wind"}, "disturbance[0].type"),
        ({"type": "constant", "values": [1, 2, 3]}, "disturbance[0].values"),
        ({"type": "constant", "values": [0] * 6, "scale": 2}, "disturbance[0].scale"),
        (
            {
                "type": "harmonic",
                "omegas": [0.1, 0.2],
                "phases": [0.0],
                "cos_amplitudes": [[0] * 6] * 2,
                "sin_amplitudes": [[0] * 6] * 2,
            },
            "disturbance[0].phases",
        ),
        (
            {
                "type": "harmonic",
                "omegas": [0.1],
                "phases": [0.0],
                "cos_amplitudes": [[0] * 5],
                "sin_amplitudes": [[0] * 6],
            },
            "disturbance[0].cos_amplitudes",
        ),
        (
            {
                "type": "harmonic",
                "omegas": [0.1, math.inf],
                "phases": [0.0, 0.0],
                "cos_amplitudes": [[0] * 6] * 2,
                "sin_amplitudes": [[0] * 6] * 2,
            },
            "disturbance[0].omegas",
        ),
        ({"type": "harmonic", "n_harmonics": 0}, "disturbance[0].n_harmonics"),
        (
            {"type": "harmonic", "n_harmonics": 2, "omega_range": [0.5, 0.1], "amplitude_max": 1.0},
            "disturbance[0].omega_range",
        ),
        (
            {"type": "gauss_markov", "time_constant": 0.0, "std": 1.0, "step": 0.1},
            "disturbance[0].time_constant",
        ),
        (
            {"type": "gauss_markov", "time_constant": 1.0, "std": -1.0, "step": 0.1},
            "disturbance[0].std",
        ),
        (
            {"type": "gauss_markov", "time_constant": 1.0, "std": 1.0, "step": 100.0},
            "disturbance[0].step",
        ),
        (
            {"type": "gauss_markov", "time_constant": 1.0, "std": 1.0, "step": 0.1, "seed": -1},
            "disturbance[0].seed",
        ),
    ],
)
def test_factory_errors_name_the_field(cfg: dict, field: str) -> None:
    with pytest.raises(ConfigError) as info:
        make_disturbance([cfg], 50.0, seed=0)
    assert info.value.field == field


def test_factory_error_index_counts_entries() -> None:
    ok = {"type": "constant", "values": [0] * 6}
    with pytest.raises(ConfigError) as info:
        make_disturbance([ok, {"type": "constant"}], 10.0, seed=0)
    assert info.value.field == "disturbance[1].values"
