"""The SIL navigation sensors (msvctl.scenario.nav_sensors): timing, noise, outliers, bottom
lock, drivers, validation, batch = incremental, determinism, and the shipped suites."""

from __future__ import annotations

import dataclasses
import math
import re
import tomllib
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import stats

from msvctl.errors import ConfigError
from msvctl.scenario.nav_sensors import (
    MEAS_FIELDS,
    AhrsSpec,
    DepthSpec,
    DvlSpec,
    NavMeasRun,
    NavSensors,
    UsblSpec,
    list_suites,
    parse_nav_sensors,
)

# A two-sided tail probability for the statistical checks: with the fixed seeds each check
# is deterministic; the bounds say how unusual a failure would be for a correct model.
ALPHA = 1e-6
# The fields of msv_nav_meas (NAV_SPEC.md, "C API"), in the struct's order.
C_FIELDS = (
    "fix_valid", "dvl_valid", "depth_valid", "ahrs_valid", "accel_valid",
    "fix", "fix_age", "fix_range", "dvl", "dvl_age", "depth", "depth_age",
    "att", "rates", "ahrs_age", "accel",
)  # fmt: skip


def line_truth(n: int, dt: float, z0: float = 50.0) -> tuple[np.ndarray, np.ndarray]:
    """A vehicle moving north at 0.5 m/s and diving at 0.1 m/s, turning at 0.01 rad/s."""
    t = np.arange(n) * dt
    eta = np.zeros((n, 6))
    nu = np.zeros((n, 6))
    eta[:, 0] = 0.5 * t + 3.0
    eta[:, 1] = -2.0 + 0.02 * t
    eta[:, 2] = z0 + 0.1 * t
    eta[:, 3] = 0.01 * np.sin(0.3 * t)
    eta[:, 4] = 0.02 * np.cos(0.2 * t)
    eta[:, 5] = 0.01 * t
    nu[:, 0] = 0.5 + 0.1 * np.sin(0.05 * t)
    nu[:, 1] = 0.02
    nu[:, 2] = 0.1
    nu[:, 5] = 0.01
    return eta, nu


def delivered_instants(run: NavMeasRun, field: str, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """(control samples with the flag set, the instants their measurements were taken)."""
    valid = getattr(run, f"{field}_valid")
    age = getattr(run, {"fix": "fix_age", "dvl": "dvl_age", "depth": "depth_age",
                        "ahrs": "ahrs_age"}[field])  # fmt: skip
    k = np.flatnonzero(valid)
    return k, k * dt - age[k]


def stream_run(s: NavSensors, eta: np.ndarray, nu: np.ndarray, dt: float,
               seed: int | None = None) -> dict[str, np.ndarray]:  # fmt: skip
    st_ = s.start(dt, len(eta), seed)
    recs = [st_.measure(k, eta[k], nu[k]) for k in range(len(eta))]
    return {f: np.array([r[f] for r in recs]) for f in MEAS_FIELDS}


def test_record_has_the_c_struct_fields() -> None:
    assert MEAS_FIELDS == C_FIELDS
    run = NavSensors(ahrs=AhrsSpec()).realise(*line_truth(10, 0.05), 0.05, seed=1)
    assert [f.name for f in dataclasses.fields(run)][: len(C_FIELDS)] == list(C_FIELDS)
    for f in C_FIELDS:
        a = getattr(run, f)
        assert len(a) == 10
        if f.endswith("_valid"):
            assert a.dtype == np.uint8
        elif f in ("fix", "dvl", "att", "rates", "accel"):
            assert a.shape == (10, 3) and a.dtype == np.float64
    assert not run.accel_valid.any() and not run.accel.any()
    assert set(run.record(3)) == set(C_FIELDS)


# ------------------------------------------------------------------ timing


@pytest.mark.parametrize(
    ("rate", "phase", "latency", "dt"),
    [(1.0, 0.0, 1.0, 0.05), (1.0, 0.3, 1.0, 0.05), (5.0, 0.01, 0.13, 0.05),
     (3.0, 0.1, 0.0, 0.05), (0.5, 1.2, 2.0, 0.1), (20.0, 0.0, 0.0, 0.05)],
)  # fmt: skip
def test_arrival_at_first_sample_at_or_after_t_plus_latency(
    rate: float, phase: float, latency: float, dt: float
) -> None:
    n = 400
    s = NavSensors(usbl=UsblSpec(rate=rate, phase=phase, latency=latency))
    run = s.realise(*line_truth(n, dt), dt, seed=4)
    t_i = phase + np.arange(int((n - 1) * dt * rate) + 2) / rate
    t_i = t_i[t_i <= (n - 1) * dt + 1e-12]
    k_i = np.ceil((t_i + latency) / dt - 1e-9).astype(int)
    keep = k_i <= n - 1
    k, t = delivered_instants(run, "fix", dt)
    np.testing.assert_array_equal(k, k_i[keep])
    np.testing.assert_allclose(t, t_i[keep], rtol=0, atol=1e-9)
    age = run.fix_age[k]
    assert np.all(age >= latency - 1e-9) and np.all(age < latency + dt + 1e-9)
    assert np.all(run.fix_valid[np.setdiff1d(np.arange(n), k)] == 0)


@settings(max_examples=60, deadline=None, derandomize=True, database=None)
@given(
    rate=st.floats(0.1, 40.0),
    phase_frac=st.floats(0.0, 0.999),
    latency=st.floats(0.0, 3.0),
    dt=st.sampled_from([0.01, 0.05, 0.1, 0.2]),
)
def test_delivery_times_property(rate: float, phase_frac: float, latency: float,
                                 dt: float) -> None:  # fmt: skip
    # Whatever the rate, phase and latency: a delivery's instant is on the sensor's clock,
    # its age is the latency rounded up to the grid (less than one dt more), the deliveries
    # are in time order, and each sample instant of the run that arrives in it is delivered
    # (the newest of those arriving at the same control sample).
    n = 200
    phase = phase_frac / rate
    s = NavSensors(depth=DepthSpec(rate=rate, phase=phase, latency=latency))
    run = s.realise(*line_truth(n, dt), dt, seed=2)
    k, t = delivered_instants(run, "depth", dt)
    i = np.rint((t - phase) * rate)
    np.testing.assert_allclose(t, phase + i / rate, rtol=0, atol=1e-8)
    age = run.depth_age[k]
    assert np.all(age >= latency - 1e-8) and np.all(age < latency + dt + 1e-8)
    assert np.all(np.diff(t) > 0)
    all_t = phase + np.arange(math.floor(((n - 1) * dt - phase) * rate + 1e-9) + 1) / rate
    all_k = np.ceil((all_t + latency) / dt - 1e-9).astype(int)
    arriving = all_k <= n - 1
    assert set(k) == set(all_k[arriving])
    # at each control sample, the newest arriving instant
    for kk, tt in zip(k, t, strict=True):
        assert tt == pytest.approx(all_t[all_k == kk].max(), abs=1e-8)


def test_latency_zero_at_the_control_rate_is_the_truth() -> None:
    dt = 0.05
    eta, nu = line_truth(300, dt)
    run = NavSensors(ahrs=AhrsSpec(rate=20.0), depth=DepthSpec(rate=20.0)).realise(
        eta, nu, dt, seed=1
    )
    assert np.all(run.ahrs_valid == 1) and np.all(run.depth_valid == 1)
    assert np.all(run.ahrs_age == 0.0) and np.all(run.depth_age == 0.0)
    np.testing.assert_array_equal(run.att, eta[:, 3:6])
    np.testing.assert_array_equal(run.rates, nu[:, 3:6])
    np.testing.assert_array_equal(run.depth, eta[:, 2])


def test_truth_between_samples_is_interpolated() -> None:
    # a 3 Hz sensor on a 20 Hz grid samples between control samples: a noise-free
    # measurement of a linear truth is the truth at its own instant
    dt = 0.05
    eta, nu = line_truth(400, dt)
    s = NavSensors(usbl=UsblSpec(rate=3.0, phase=0.01, latency=0.7),
                   dvl=DvlSpec(rate=3.0, phase=0.02, latency=0.0))  # fmt: skip
    run = s.realise(eta, nu, dt, seed=1)
    k, t = delivered_instants(run, "fix", dt)
    want = np.stack([0.5 * t + 3.0, -2.0 + 0.02 * t, 50.0 + 0.1 * t], axis=1)
    np.testing.assert_allclose(run.fix[k], want, rtol=0, atol=1e-10)
    rho = np.sqrt(np.sum((want - [3.0, -2.0, 0.0]) ** 2, axis=1))  # transducer above start
    np.testing.assert_allclose(run.fix_range[k], rho, rtol=1e-12)
    k, t = delivered_instants(run, "dvl", dt)
    np.testing.assert_allclose(run.dvl[k, 1], 0.02, rtol=0, atol=1e-12)
    np.testing.assert_allclose(run.dvl[k, 0], np.interp(t, np.arange(400) * dt, nu[:, 0]),
                               rtol=0, atol=1e-12)  # fmt: skip


def test_only_the_newest_of_a_burst_arrives() -> None:
    # a 100 Hz sensor on a 20 Hz grid: five instants per control sample, one delivered
    dt = 0.05
    run = NavSensors(ahrs=AhrsSpec(rate=100.0, latency=0.0)).realise(*line_truth(50, dt), dt, 1)
    k, t = delivered_instants(run, "ahrs", dt)
    np.testing.assert_array_equal(k, np.arange(50))
    np.testing.assert_allclose(run.ahrs_age, 0.0, atol=1e-12)
    np.testing.assert_allclose(t, k * dt, rtol=0, atol=1e-12)  # the newest: t_i = k dt


# ------------------------------------------------------------------ noise


def chi2_std_bounds(sigma: float, n: int) -> tuple[float, float]:
    """Bounds on the RMS of n zero-mean normal samples of std sigma (two-sided ALPHA)."""
    lo, hi = stats.chi2.ppf([ALPHA / 2, 1 - ALPHA / 2], n)
    return sigma * math.sqrt(lo / n), sigma * math.sqrt(hi / n)


@pytest.mark.parametrize("depth", [100.0, 1000.0, 4000.0])
def test_usbl_noise_grows_with_slant_range(depth: float) -> None:
    dt, n = 0.1, 30000  # 3000 fixes at 1 Hz
    eta = np.zeros((n, 6))
    eta[:, :3] = [30.0, -40.0, depth]
    nu = np.zeros((n, 6))
    spec = UsblSpec(rate=1.0, latency=1.0, std=(0.1, 0.2, 0.05), range_std=0.003,
                    transducer=(0.0, 0.0, 2.0))  # fmt: skip
    run = NavSensors(usbl=spec).realise(eta, nu, dt, seed=5)
    k = np.flatnonzero(run.fix_valid)
    rho = math.sqrt(30.0**2 + 40.0**2 + (depth - 2.0) ** 2)
    np.testing.assert_allclose(run.fix_range[k], rho, rtol=1e-13)
    err = run.fix[k] - eta[0, :3]
    for axis, base in enumerate(spec.std):
        sigma = math.sqrt(base**2 + (spec.range_std * rho) ** 2)
        rms = math.sqrt(np.mean(err[:, axis] ** 2))
        lo, hi = chi2_std_bounds(sigma, len(k))
        assert lo <= rms <= hi, (axis, rms, sigma, lo, hi)
        # zero mean: |mean| within the normal quantile of sigma / sqrt(N)
        z = stats.norm.ppf(1 - ALPHA / 2)
        assert abs(err[:, axis].mean()) <= z * sigma / math.sqrt(len(k))


def test_dvl_noise_grows_with_speed() -> None:
    dt, n = 0.05, 40000
    eta = np.zeros((n, 6))
    nu = np.zeros((n, 6))
    nu[:, :3] = [1.2, -0.5, 0.3]
    speed = math.sqrt(1.2**2 + 0.5**2 + 0.3**2)
    spec = DvlSpec(rate=5.0, std=0.002, speed_std=0.004)
    run = NavSensors(dvl=spec).realise(eta, nu, dt, seed=6)
    k = np.flatnonzero(run.dvl_valid)
    err = (run.dvl[k] - nu[0, :3]).ravel()
    sigma = math.sqrt(0.002**2 + (0.004 * speed) ** 2)
    lo, hi = chi2_std_bounds(sigma, len(err))
    assert lo <= math.sqrt(np.mean(err**2)) <= hi


def test_depth_bias_and_noise() -> None:
    dt, n = 0.05, 20000
    eta, nu = line_truth(n, dt)
    spec = DepthSpec(rate=10.0, latency=0.0, std=0.02, bias=0.5, bias_std=0.7)
    run = NavSensors(depth=spec).realise(eta, nu, dt, seed=7)
    k, t = delivered_instants(run, "depth", dt)
    err = run.depth[k] - (50.0 + 0.1 * t)
    assert run.depth_bias != 0.5  # drawn: 0.5 + 0.7 N(0, 1)
    lo, hi = chi2_std_bounds(0.02, len(err))
    assert lo <= math.sqrt(np.mean((err - run.depth_bias) ** 2)) <= hi
    assert abs(err.mean() - run.depth_bias) < 6 * 0.02 / math.sqrt(len(err))
    # the bias is one draw per run: over many seeds its std is bias_std
    biases = [NavSensors(depth=spec).start(dt, 10, s).depth_bias for s in range(2000)]
    lo, hi = chi2_std_bounds(0.7, 2000)
    assert lo <= math.sqrt(np.mean((np.array(biases) - 0.5) ** 2)) <= hi


def test_ahrs_noise_per_axis() -> None:
    dt, n = 0.05, 20000
    eta, nu = line_truth(n, dt)
    spec = AhrsSpec(att_std=(0.001, 0.002, 0.01), rate_std=(0.0005, 0.0005, 0.003))
    run = NavSensors(ahrs=spec).realise(eta, nu, dt, seed=8)
    for got, truth, stds in ((run.att, eta[:, 3:6], spec.att_std),
                             (run.rates, nu[:, 3:6], spec.rate_std)):  # fmt: skip
        for j in range(3):
            lo, hi = chi2_std_bounds(stds[j], n)
            assert lo <= math.sqrt(np.mean((got[:, j] - truth[:, j]) ** 2)) <= hi


# ------------------------------------------------------------------ outliers


@pytest.mark.parametrize("axes", [(0, 1, 2), (0, 1), (2,)])
def test_outlier_fraction_magnitude_and_axes(axes: tuple[int, ...]) -> None:
    dt, n = 0.1, 100000  # 10,000 fixes: a 10 % error in the probability is > 6 sigma
    eta, nu = np.zeros((n, 6)), np.zeros((n, 6))
    eta[:, 2] = 100.0
    p = 0.3
    spec = UsblSpec(rate=1.0, latency=1.0, outlier_probability=p, outlier_magnitude=7.5,
                    outlier_axes=axes)  # fmt: skip
    run = NavSensors(usbl=spec).realise(eta, nu, dt, seed=9)
    k = np.flatnonzero(run.fix_valid)
    err = run.fix[k] - eta[0, :3]
    norm = np.sqrt(np.sum(err**2, axis=1))
    jump = norm > 1e-9
    np.testing.assert_allclose(norm[jump], 7.5, rtol=1e-12)  # magnitude, no noise
    others = [j for j in range(3) if j not in axes]
    assert np.all(err[:, others] == 0.0)
    lo, hi = stats.binom.ppf([ALPHA / 2, 1 - ALPHA / 2], len(k), p)
    assert lo <= jump.sum() <= hi, (jump.sum(), lo, hi)
    if len(axes) > 1:  # a random direction: each spanned axis's mean near 0
        d = err[jump][:, list(axes)] / 7.5
        sd = 1.0 / math.sqrt(len(axes))
        assert np.all(np.abs(d.mean(axis=0)) < 6 * sd / math.sqrt(jump.sum()))
    else:  # a line: both signs
        assert 0 < (err[jump, axes[0]] > 0).sum() < jump.sum()


def test_fix_components() -> None:
    run = NavSensors(usbl=UsblSpec(components=(0, 1))).realise(*line_truth(100, 0.05), 0.05, 1)
    k = np.flatnonzero(run.fix_valid)
    assert set(run.fix_valid[k]) == {0b011}
    assert np.all(run.fix[k, 2] == 0.0)


# ------------------------------------------------------------------ bottom lock


def test_explicit_lock_loss_windows() -> None:
    dt, n = 0.05, 2000
    spec = DvlSpec(rate=5.0, latency=0.3, lock_loss=((10.0, 20.0), (50.0, 50.5)))
    run = NavSensors(dvl=spec).realise(*line_truth(n, dt), dt, seed=1)
    _, t = delivered_instants(run, "dvl", dt)
    lost = ((t >= 10.0 - 1e-9) & (t < 20.0 - 1e-9)) | ((t >= 50.0 - 1e-9) & (t < 50.5 - 1e-9))
    assert not lost.any()
    # every other instant of the run is delivered: 5 Hz over 99.95 s, minus the windows
    all_t = np.arange(500) / 5.0
    arrive = np.ceil((all_t + 0.3) / dt - 1e-9) <= n - 1
    in_win = ((all_t >= 10.0) & (all_t < 20.0)) | ((all_t >= 50.0) & (all_t < 50.5))
    assert len(t) == int((arrive & ~in_win).sum())


def test_random_lock_loss_fraction() -> None:
    dt, n = 0.05, 200000  # 10,000 s
    spec = DvlSpec(rate=5.0, lock_loss_rate=0.02, lock_loss_mean=4.0)
    s = NavSensors(dvl=spec)
    run = s.realise(np.zeros((n, 6)), np.zeros((n, 6)), dt, seed=3)
    lost = 1.0 - run.dvl_valid.sum() / (5.0 * (n - 1) * dt + 1)
    want = 4.0 / (4.0 + 1.0 / 0.02)  # mean loss / (mean loss + mean locked) = 0.074
    # ~185 loss cycles: the fraction's std is about want * sqrt(2 / 185)
    assert abs(lost - want) < 4 * want * math.sqrt(2.0 / 185.0), (lost, want)


def test_altitude_limit() -> None:
    dt, n = 0.05, 8000  # z from 50 to 90 m
    eta, nu = line_truth(n, dt)
    spec = DvlSpec(rate=5.0, seabed_depth=100.0, max_altitude=30.0)
    run = NavSensors(dvl=spec).realise(eta, nu, dt, seed=1)
    _, t = delivered_instants(run, "dvl", dt)
    z = 50.0 + 0.1 * t
    assert np.all(100.0 - z <= 30.0 + 1e-9)
    assert t.min() == pytest.approx(200.0)  # altitude 30 m at z = 70, t = 200 s
    assert len(t) == int(((np.arange(2000) / 5.0) >= 200.0 - 1e-9).sum())


# ------------------------------------------------------------------ drivers


def _same_record(run: NavMeasRun, a: int, b: int, fields: tuple[str, ...]) -> bool:
    return all(np.array_equal(getattr(run, f)[a], getattr(run, f)[b]) for f in fields)


def test_hold_repeats_the_last_delivery_bit_for_bit() -> None:
    dt, n = 0.05, 600
    s = NavSensors(usbl=UsblSpec(std=0.3, range_std=0.002, hold=True),
                   dvl=DvlSpec(std=0.01, hold=True, lock_loss=((5.0, 8.0),)))  # fmt: skip
    run = s.realise(*line_truth(n, dt), dt, seed=2)
    plain = dataclasses.replace(
        s, usbl=dataclasses.replace(s.usbl, hold=False),  # type: ignore[arg-type]
        dvl=dataclasses.replace(s.dvl, hold=False),  # type: ignore[arg-type]
    )
    ref = plain.realise(*line_truth(n, dt), dt, seed=2)
    first = int(np.flatnonzero(ref.fix_valid)[0])
    assert np.all(run.fix_valid[:first] == 0) and np.all(run.fix_valid[first:] == 7)
    new = np.flatnonzero(ref.fix_valid)
    for k in range(first, n):
        src = new[new <= k].max()  # the last delivery at or before k
        assert _same_record(run, k, src, ("fix", "fix_age", "fix_range"))
        assert _same_record(ref, src, k, ("fix",)) or k != src
    # the DVL through its lock loss: the last locked sample held, bit for bit
    assert np.all(run.dvl_valid[int(np.flatnonzero(ref.dvl_valid)[0]):] == 1)
    gap = np.flatnonzero((np.arange(n) * dt > 5.1) & (np.arange(n) * dt < 8.0))
    assert all(_same_record(run, k, gap[0], ("dvl", "dvl_age")) for k in gap)


def test_frozen_window_repeats_the_last_output() -> None:
    dt, n = 0.05, 1200
    eta, nu = line_truth(n, dt)
    spec = UsblSpec(std=0.3, frozen=((20.0, 30.0),))
    run = NavSensors(usbl=spec).realise(eta, nu, dt, seed=3)
    ref = NavSensors(usbl=dataclasses.replace(spec, frozen=())).realise(eta, nu, dt, seed=3)
    np.testing.assert_array_equal(run.fix_valid, ref.fix_valid)  # same delivery instants
    tk = np.arange(n) * dt
    k = np.flatnonzero(run.fix_valid)
    inside = k[(tk[k] >= 20.0) & (tk[k] < 30.0)]
    before = k[tk[k] < 20.0].max()
    assert len(inside) == 10
    for kk in inside:
        assert _same_record(run, kk, before, ("fix", "fix_age", "fix_range"))
    outside = np.setdiff1d(k, inside)
    for f in ("fix", "fix_age", "fix_range"):
        np.testing.assert_array_equal(getattr(run, f)[outside], getattr(ref, f)[outside])


def test_frozen_before_any_delivery_delivers_nothing() -> None:
    dt, n = 0.05, 200
    run = NavSensors(depth=DepthSpec(frozen=((0.0, 2.0),))).realise(*line_truth(n, dt), dt, 1)
    assert np.all(run.depth_valid[: int(2.0 / dt)] == 0)
    assert run.depth_valid[int(2.0 / dt)] == 1


# ------------------------------------------------------------------ batch = stream


@pytest.mark.parametrize("suite", ["usbl_dvl_ahrs", "inertial_grade"])
def test_stream_equals_batch_on_the_suites(suite: str) -> None:
    dt, n = 0.05, 3000
    eta, nu = line_truth(n, dt)
    s = parse_nav_sensors({"suite": suite, "dvl": {"hold": True, "frozen": [[30.0, 40.0]],
                                                   "seabed_depth": 100.0,
                                                   "max_altitude": 48.0}})  # fmt: skip
    run = s.realise(eta, nu, dt, seed=11)
    got = stream_run(s, eta, nu, dt, seed=11)
    for f in MEAS_FIELDS:
        np.testing.assert_array_equal(got[f], getattr(run, f), err_msg=f)
    assert run.fix_valid.any() and run.dvl_valid.any() and run.depth_valid.any()


@settings(max_examples=40, deadline=None, derandomize=True, database=None)
@given(
    rates=st.lists(st.floats(0.2, 50.0), min_size=4, max_size=4),
    latencies=st.lists(st.floats(0.0, 2.0), min_size=4, max_size=4),
    holds=st.lists(st.booleans(), min_size=4, max_size=4),
    seed=st.integers(0, 2**31),
    dt=st.sampled_from([0.02, 0.05, 0.1]),
)
def test_stream_equals_batch_property(rates: list[float], latencies: list[float],
                                      holds: list[bool], seed: int, dt: float) -> None:  # fmt: skip
    n = 150
    t = np.arange(n) * dt
    rng = np.random.default_rng(seed)
    eta = np.cumsum(rng.standard_normal((n, 6)), axis=0) * 0.1 + [0, 0, 60, 0, 0, 0]
    nu = rng.standard_normal((n, 6))
    win = ((float(t[n // 3]), float(t[n // 2])),)
    common = [{"rate": r, "latency": lat, "hold": h, "frozen": win}
              for r, lat, h in zip(rates, latencies, holds, strict=True)]  # fmt: skip
    s = NavSensors(
        usbl=UsblSpec(**common[0], std=(0.3, 0.3, 0.1), range_std=0.003,
                      outlier_probability=0.3, outlier_magnitude=4.0),
        dvl=DvlSpec(**common[1], std=0.01, speed_std=0.003, lock_loss_rate=0.5,
                    lock_loss_mean=1.0, seabed_depth=70.0, max_altitude=10.0),
        depth=DepthSpec(**common[2], std=0.02, bias_std=0.5),
        ahrs=AhrsSpec(**common[3], att_std=0.001, rate_std=0.002),
    )  # fmt: skip
    run = s.realise(eta, nu, dt, seed=seed)
    got = stream_run(s, eta, nu, dt, seed=seed)
    for f in MEAS_FIELDS:
        np.testing.assert_array_equal(got[f], getattr(run, f), err_msg=f)


def test_stream_needs_samples_in_order() -> None:
    st_ = NavSensors(ahrs=AhrsSpec()).start(0.05, 5, seed=1)
    st_.measure(0, np.zeros(6), np.zeros(6))
    with pytest.raises(ValueError, match="in order"):
        st_.measure(2, np.zeros(6), np.zeros(6))
    for k in range(1, 5):
        st_.measure(k, np.zeros(6), np.zeros(6))
    with pytest.raises(ValueError, match="past"):
        st_.measure(5, np.zeros(6), np.zeros(6))


def test_stream_uses_only_the_truth_so_far() -> None:
    # the record at k does not depend on the truth after k
    dt, n = 0.05, 400
    eta, nu = line_truth(n, dt)
    s = parse_nav_sensors({"suite": "usbl_dvl_ahrs", "seed": 4})
    run = s.realise(eta, nu, dt)
    eta2, nu2 = eta.copy(), nu.copy()
    eta2[200:] += 100.0
    nu2[200:] -= 3.0
    run2 = s.realise(eta2, nu2, dt)
    for f in MEAS_FIELDS:
        np.testing.assert_array_equal(getattr(run, f)[:200], getattr(run2, f)[:200], err_msg=f)


# ------------------------------------------------------------------ determinism


def test_seeded_and_deterministic() -> None:
    dt, n = 0.05, 1000
    eta, nu = line_truth(n, dt)
    s = parse_nav_sensors({"suite": "usbl_dvl_ahrs"})
    a = s.realise(eta, nu, dt, seed=5)
    b = s.realise(eta, nu, dt, seed=5)
    c = s.realise(eta, nu, dt, seed=6)
    for f in MEAS_FIELDS:
        np.testing.assert_array_equal(getattr(a, f), getattr(b, f))
    assert not np.array_equal(a.fix, c.fix)
    # the table's seed wins over the run's
    t = parse_nav_sensors({"suite": "usbl_dvl_ahrs", "seed": 5})
    np.testing.assert_array_equal(t.realise(eta, nu, dt, seed=99).fix, a.fix)
    with pytest.raises(ValueError, match="no seed"):
        s.realise(eta, nu, dt)
    # one stream per sensor: changing the DVL leaves the USBL's draws alone
    d = parse_nav_sensors({"suite": "usbl_dvl_ahrs", "dvl": {"std": 0.5, "rate": 7.0}})
    e = d.realise(eta, nu, dt, seed=5)
    np.testing.assert_array_equal(e.fix, a.fix)
    assert not np.array_equal(e.dvl, a.dvl)


def test_transducer_default_is_above_the_start() -> None:
    dt, n = 0.1, 50
    eta, nu = np.zeros((n, 6)), np.zeros((n, 6))
    eta[:, :3] = [12.0, -7.0, 80.0]
    run = NavSensors(usbl=UsblSpec(latency=0.0)).realise(eta, nu, dt, seed=1)
    assert np.all(run.fix_range[run.fix_valid > 0] == 80.0)
    run = NavSensors(usbl=UsblSpec(latency=0.0, transducer=(12.0, -7.0 + 60.0, 0.0))).realise(
        eta, nu, dt, seed=1
    )
    np.testing.assert_allclose(run.fix_range[run.fix_valid > 0], 100.0, rtol=1e-15)


# ------------------------------------------------------------------ validation


@pytest.mark.parametrize(
    ("table", "field", "text"),
    [
        ({"usbl": {"rate": 0.0}}, "nav_sensors.usbl.rate", "> 0"),
        ({"usbl": {"rate": 1.0, "phase": 1.0}}, "nav_sensors.usbl.phase", "< 1 / rate"),
        ({"dvl": {"latency": -0.1}}, "nav_sensors.dvl.latency", ">= 0"),
        ({"dvl": {"stdd": 0.1}}, "nav_sensors.dvl.stdd", "did you mean 'std'"),
        ({"dvl": {"std": "small"}}, "nav_sensors.dvl.std", "number"),
        ({"dvl": {"lock_loss": [[5.0, 2.0]]}}, "nav_sensors.dvl.lock_loss", "t0 < t1"),
        ({"dvl": {"lock_loss_mean": 0.0}}, "nav_sensors.dvl.lock_loss_mean", "> 0"),
        ({"dvl": {"seabed_depth": 100.0}}, "nav_sensors.dvl.max_altitude", "together"),
        ({"dvl": {"max_altitude": 10.0}}, "nav_sensors.dvl.seabed_depth", "together"),
        ({"depth": {"bias_std": -1.0}}, "nav_sensors.depth.bias_std", ">= 0"),
        ({"depth": {"frozen": [[1.0]]}}, "nav_sensors.depth.frozen", "shape"),
        ({"depth": {"hold": 1}}, "nav_sensors.depth.hold", "true or false"),
        ({"ahrs": {"att_std": [0.1, 0.2]}}, "nav_sensors.ahrs.att_std", "3"),
        ({"ahrs": {"rate_std": -0.1}}, "nav_sensors.ahrs.rate_std", ">= 0"),
        ({"usbl": {"outlier_probability": 1.5}}, "nav_sensors.usbl.outlier_probability",
         "<= 1"),
        ({"usbl": {"outlier_axes": ["x", "w"]}}, "nav_sensors.usbl.outlier_axes", "'w'"),
        ({"usbl": {"components": []}}, "nav_sensors.usbl.components", "non-empty"),
        ({"usbl": {"components": ["x", "x"]}}, "nav_sensors.usbl.components", "repeats"),
        ({"usbl": {"transducer": [0.0, 1.0]}}, "nav_sensors.usbl.transducer", "3"),
        ({"usbl": 3}, "nav_sensors.usbl", "table"),
        ({"gps": {}}, "nav_sensors.gps", "unknown key"),
        ({"seed": -1}, "nav_sensors.seed", ">= 0"),
        ({"suite": "no_such_suite"}, "nav_sensors.suite", "usbl_dvl_ahrs"),
        ({"suite": "usbl_dvl_ahrs", "usbl": {"latency": -1.0}}, "nav_sensors.usbl.latency",
         ">= 0"),
        ({"suite": "usbl_dvl_ahrs", "dvl": {"ratee": 2.0}}, "nav_sensors.dvl.ratee",
         "did you mean 'rate'"),
    ],
)  # fmt: skip
def test_validation_names_the_field(table: dict[str, Any], field: str, text: str) -> None:
    with pytest.raises(ConfigError) as exc:
        parse_nav_sensors(table)
    assert exc.value.field == field, str(exc.value)
    assert text in exc.value.message, str(exc.value)


def test_defaults_and_disabling() -> None:
    s = parse_nav_sensors({"usbl": {}, "dvl": {}, "depth": {}, "ahrs": {}})
    assert s.usbl == UsblSpec() and s.dvl == DvlSpec()
    assert s.depth == DepthSpec() and s.ahrs == AhrsSpec()
    assert (s.usbl.rate, s.usbl.latency, s.dvl.rate, s.depth.rate, s.ahrs.rate) == (
        1.0, 1.0, 5.0, 10.0, 20.0)  # fmt: skip
    s = parse_nav_sensors({"suite": "usbl_dvl_ahrs", "dvl": {"enabled": False}})
    assert s.dvl is None and s.usbl is not None and s.suite == "usbl_dvl_ahrs"
    run = s.realise(*line_truth(100, 0.05), 0.05, seed=1)
    assert not run.dvl_valid.any()
    assert parse_nav_sensors({}) == NavSensors()


def test_suite_overrides_key_by_key() -> None:
    base = parse_nav_sensors({"suite": "usbl_dvl_ahrs"})
    s = parse_nav_sensors({"suite": "usbl_dvl_ahrs", "usbl": {"latency": 2.0}, "seed": 3})
    assert s.usbl == dataclasses.replace(base.usbl, latency=2.0)  # type: ignore[arg-type]
    assert s.dvl == base.dvl and s.seed == 3


# ------------------------------------------------------------------ the shipped suites


def test_shipped_suites() -> None:
    assert {"usbl_dvl_ahrs", "inertial_grade"} <= set(list_suites())
    s = parse_nav_sensors({"suite": "usbl_dvl_ahrs"})
    # issue 21's real_sensors: fixes at 1 Hz, 1 s late, 0.3 m; a DVL at 5 Hz; depth; AHRS
    assert s.usbl is not None and (s.usbl.rate, s.usbl.latency) == (1.0, 1.0)
    assert s.usbl.std == (0.3, 0.3, 0.3)
    assert s.dvl is not None and s.dvl.rate == 5.0
    assert s.depth is not None and s.ahrs is not None
    assert parse_nav_sensors({"suite": "inertial_grade"}).ahrs is not None


@pytest.mark.parametrize("name", ["usbl_dvl_ahrs", "inertial_grade"])
def test_every_figure_of_a_suite_has_its_source(name: str) -> None:
    text = resources.files("msvctl").joinpath("sensor_suites", f"{name}.toml").read_text()
    for line in text.splitlines():
        if re.match(r"\s*\w+\s*=", line):  # a key with a value: a comment says where from
            assert "#" in line, line
            comment = line.split("#", 1)[1]
            assert re.search(r"datasheet|issue 21|assumed|control rate", comment), line


# ------------------------------------------------------------------ the reference page

DOC = Path(__file__).resolve().parents[1] / "docs" / "nav_sensors.md"


def test_the_page_documents_every_key() -> None:
    text = DOC.read_text(encoding="utf-8")
    rows = set(re.findall(r"^\| `(\w+)` \|", text, re.M))
    keys = {"suite", "seed", "enabled"}
    for cls in (UsblSpec, DvlSpec, DepthSpec, AhrsSpec):
        keys |= {f.name for f in dataclasses.fields(cls)}
    assert keys <= rows, sorted(keys - rows)
    # every documented default of a timing key is the dataclass's
    assert (UsblSpec().rate, DvlSpec().rate, DepthSpec().rate, AhrsSpec().rate) == (
        1.0, 5.0, 10.0, 20.0)  # fmt: skip
    # the page's TOML example parses
    blocks = re.findall(r"```toml\n(.*?)```", text, re.S)
    assert blocks
    for b in blocks:
        parse_nav_sensors(tomllib.loads(b)["nav_sensors"])


def test_suite_files_by_path(tmp_path: Path) -> None:
    good = tmp_path / "mine.toml"
    good.write_text("seed = 4\n[depth]\nstd = 0.05 # m\n")
    s = parse_nav_sensors({"suite": str(good), "depth": {"rate": 2.0}})
    assert s.depth == DepthSpec(rate=2.0, std=0.05) and s.seed == 4 and s.usbl is None
    bad = tmp_path / "bad.toml"
    bad.write_text("[dvl]\nstd = -1.0\n")
    with pytest.raises(ConfigError) as exc:
        parse_nav_sensors({"suite": str(bad)})
    assert exc.value.field == "nav_sensors.dvl.std" and exc.value.source == str(bad)
    nested = tmp_path / "nested.toml"
    nested.write_text('suite = "usbl_dvl_ahrs"\n')
    with pytest.raises(ConfigError) as exc:
        parse_nav_sensors({"suite": str(nested)})
    assert "another suite" in str(exc.value)


def test_stream_checks_the_truth_shape() -> None:
    st_ = NavSensors(ahrs=AhrsSpec()).start(0.05, 5, seed=1)
    with pytest.raises(ValueError, match=r"shape \(6,\)"):
        st_.measure(0, 0.0, np.zeros(6))


@settings(max_examples=40, deadline=None, derandomize=True, database=None)
@given(
    hold=st.booleans(),
    windows=st.lists(st.tuples(st.floats(0.0, 14.0), st.floats(0.05, 4.0)), max_size=3),
    rate=st.floats(0.3, 30.0),
    latency=st.floats(0.0, 1.5),
)
def test_drivers_property(hold: bool, windows: list[tuple[float, float]], rate: float,
                          latency: float) -> None:  # fmt: skip
    # The drivers against the spec's words, on the records of the same sensor without them:
    # a delivery outside a frozen window is the sensor's; inside one it repeats the last
    # record given (none yet: nothing); with hold, a sample without a delivery repeats it.
    dt, n = 0.05, 300
    frozen = tuple((a, a + d) for a, d in windows)
    spec = UsblSpec(rate=rate, latency=latency, std=0.3, range_std=0.01,
                    outlier_probability=0.2, outlier_magnitude=3.0)  # fmt: skip
    eta, nu = line_truth(n, dt)
    ref = NavSensors(usbl=spec).realise(eta, nu, dt, seed=13)
    run = NavSensors(usbl=dataclasses.replace(spec, hold=hold, frozen=frozen)).realise(
        eta, nu, dt, seed=13
    )
    fields = ("fix_valid", "fix", "fix_age", "fix_range")
    last: int | None = None  # the ref sample whose record was last given
    for k in range(n):
        tk = k * dt
        in_window = any(a <= tk < b for a, b in frozen)
        if ref.fix_valid[k]:
            src = last if in_window else k
        else:
            src = last if hold else None
        if src is None:
            assert run.fix_valid[k] == 0 and not run.fix[k].any() and run.fix_age[k] == 0.0
        else:
            for f in fields:
                assert np.array_equal(getattr(run, f)[k], getattr(ref, f)[src]), (k, f)
            last = src
