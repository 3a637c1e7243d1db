"""Reference trajectories: analytic derivatives against finite differences, joins, tables."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from msvctl.errors import ConfigError
from msvctl.scenario.references import (
    LawnMower,
    Reference,
    Spiral,
    StationKeeping,
    StraightLine,
    TableReference,
    WaypointPath,
    make_reference,
    read_reference_csv,
)

EPS = np.finfo(float).eps

# Maxima of the quintic smoothstep s(x) = 10x^3 - 15x^4 + 6x^5 derivatives on [0, 1]:
# s' = 30x^2(1-x)^2 -> 15/8 at 1/2; s'' = 60x(1-x)(1-2x) -> 10/sqrt(3) at (3-sqrt(3))/6;
# s''' = 60(1 - 6x + 6x^2) -> 60 at the ends; s'''' = 60(12x - 6) -> 360 at the ends.
S1, S2, S3, S4 = 15.0 / 8.0, 10.0 / math.sqrt(3.0), 60.0, 360.0


def _fd_check(ref: Reference, t: np.ndarray, h: float, b3: np.ndarray, b4: np.ndarray) -> None:
    """Central differences with step h against the analytic derivatives.

    (f(t+h) - f(t-h)) / 2h - f'(t) = h^2/6 f'''(xi), so |error| <= h^2/6 max|f'''| plus the
    round-off of the difference, bounded by 4 eps max|f| / h (a few ulps of each value over
    2h). The second derivative is checked the same way as the difference of the analytic
    first derivative, with max|f''''|. b3, b4: per-axis bounds of |f'''|, |f''''|.
    """
    p, v, a = ref.evaluate(t)
    pp, vp, _ = ref.evaluate(t + h)
    pm, vm, _ = ref.evaluate(t - h)
    fd_v = (pp - pm) / (2 * h)
    fd_a = (vp - vm) / (2 * h)
    scale_p = np.max(np.abs(np.concatenate([p, pp, pm])), axis=0)
    scale_v = np.max(np.abs(np.concatenate([v, vp, vm])), axis=0)
    tol_v = h**2 / 6 * b3 + 4 * EPS * scale_p / h + 1e-300
    tol_a = h**2 / 6 * b4 + 4 * EPS * scale_v / h + 1e-300
    err_v = np.max(np.abs(fd_v - v), axis=0)
    err_a = np.max(np.abs(fd_a - a), axis=0)
    assert np.all(err_v <= tol_v), (err_v, tol_v)
    assert np.all(err_a <= tol_a), (err_a, tol_a)


def _letter_spiral() -> Spiral:
    return Spiral(
        radius=10.0,
        omega=0.04 * math.pi,
        vz=0.2,
        a_phi=0.1,
        a_theta=-0.05,
        omega_att=0.02,
        r_psi=0.005 * math.pi,
    )


def test_spiral_values_match_the_letter() -> None:
    ref = _letter_spiral()
    t = 7.3
    p, v, a = ref.evaluate(t)
    w = 0.04 * math.pi
    expected = [
        10 * math.sin(w * t),
        -10 * math.cos(w * t) + 10,
        0.2 * t,
        0.1 * math.sin(0.02 * t),
        -0.05 * math.sin(0.02 * t),
        0.005 * math.pi * t,
    ]
    np.testing.assert_allclose(p, expected, rtol=0, atol=1e-14)
    assert p.shape == v.shape == a.shape == (6,)
    # Speed 10 * 0.04 pi = 1.2566 m/s in the horizontal plane, the letter's 1.26 m/s.
    assert math.hypot(v[0], v[1]) == pytest.approx(10 * w, rel=1e-14)


def test_spiral_derivatives() -> None:
    ref = _letter_spiral()
    w, wa = 0.04 * math.pi, 0.02
    # |f'''| and |f''''| bounds: R w^3, R w^4 for x, y; a w_att^3, a w_att^4 for phi, theta.
    b3 = np.array([10 * w**3, 10 * w**3, 0, 0.1 * wa**3, 0.05 * wa**3, 0])
    b4 = np.array([10 * w**4, 10 * w**4, 0, 0.1 * wa**4, 0.05 * wa**4, 0])
    _fd_check(ref, np.linspace(0, 100, 201), 1e-3, b3, b4)


def test_station_keeping_is_constant() -> None:
    pose = [1.0, -2.0, 30.0, 0.01, -0.02, 1.5]
    p, v, a = StationKeeping(pose).evaluate(np.array([0.0, 5.0, 1e4]))
    np.testing.assert_array_equal(p, np.tile(pose, (3, 1)))
    assert not v.any() and not a.any()


def test_line_end_points_and_derivatives() -> None:
    start = np.array([0.0, 0.0, 10.0, 0.0, 0.0, 0.0])
    end = np.array([40.0, -30.0, 60.0, 0.05, -0.1, 1.0])
    T, t0 = 80.0, 5.0
    ref = StraightLine(start, end, T, t_start=t0)
    p, v, a = ref.evaluate(np.array([0.0, t0, t0 + T, 200.0]))
    np.testing.assert_array_equal(p[:2], [start, start])
    np.testing.assert_allclose(p[2:], [end, end], rtol=0, atol=1e-12)
    assert not v.any() and not a.any()
    # Peak speed 15/8 |d| / T at mid-course.
    _, vm, _ = ref.evaluate(t0 + T / 2)
    np.testing.assert_allclose(vm, S1 * (end - start) / T, rtol=1e-14)
    d = np.abs(end - start)
    t = np.linspace(t0 + 0.01, t0 + T - 0.01, 301)
    _fd_check(ref, t, 1e-3, S3 * d / T**3, S4 * d / T**4)


def test_line_is_c2_at_its_ends() -> None:
    ref = StraightLine(np.zeros(6), np.ones(6) * 5, 20.0)
    for tj in (0.0, 20.0):
        d = 1e-6
        _p, v, a = ref.evaluate(np.array([tj - d, tj + d]))
        # Jerk is bounded by S3 |d| / T^3, so the acceleration changes by at most 2 d S3 5 / T^3.
        assert np.max(np.abs(a[1] - a[0])) <= 2 * d * S3 * 5 / 20.0**3
        assert np.max(np.abs(v[1] - v[0])) <= 2 * d * S2 * 5 / 20.0**2


def _lawnmower() -> LawnMower:
    return LawnMower(
        start=[5.0, -3.0, 20.0],
        heading=0.3,
        leg_length=40.0,
        spacing=12.0,
        n_legs=4,
        speed=0.8,
        side=-1,
        descent_rate=0.05,
        ramp_time=15.0,
    )


def _lawnmower_bounds(lm: LawnMower) -> tuple[np.ndarray, np.ndarray]:
    """|f'''|, |f''''| bounds per axis from the course law chi = pi s(sigma / T_turn)."""
    U, T, Tr = lm.speed, lm.t_turn, lm.ramp_time
    c1, c2, c3, c4 = math.pi * S1 / T, math.pi * S2 / T**2, math.pi * S3 / T**3, math.pi * S4 / T**4
    # In a turn (g' = 1): p''' = U (chi'' n - chi'^2 t), p'''' = U (chi''' n - 3 chi' chi'' t
    # - chi'^3 n). On the ramp (chi constant): p''' = U s''/Tr^2, p'''' = U s'''/Tr^3.
    jerk = max(U * (c2 + c1**2), U * S2 / Tr**2)
    snap = max(U * (c3 + 3 * c1 * c2 + c1**3), U * S3 / Tr**3)
    dz3, dz4 = lm.descent_rate * S2 / Tr**2, lm.descent_rate * S3 / Tr**3
    b3 = np.array([jerk, jerk, dz3, 0, 0, c3])
    b4 = np.array([snap, snap, dz4, 0, 0, c4])
    return b3, b4


def test_lawnmower_derivatives() -> None:
    lm = _lawnmower()
    b3, b4 = _lawnmower_bounds(lm)
    t = np.linspace(0.0, lm.survey_time + 20.0, 2001)
    _fd_check(lm, t, 1e-3, b3, b4)


def test_lawnmower_geometry() -> None:
    lm = _lawnmower()
    # Real time = path time + ramp_time / 2 once the ramp is over (path time >= ramp / 2).
    off = lm.ramp_time / 2
    chi0 = lm.heading
    along = np.array([math.cos(chi0), math.sin(chi0)])
    cross = -np.array([-math.sin(chi0), math.cos(chi0)])  # side = -1: legs stack to port
    t_leg, t_turn = lm.t_leg, lm.t_turn
    for k in range(lm.n_legs):
        t_start = off + k * (t_leg + t_turn) if k else 0.0
        p0, v0, _ = lm.evaluate(t_start)
        p1, _v1, _ = lm.evaluate(off + k * (t_leg + t_turn) + t_leg)
        base = np.array([5.0, -3.0]) + k * 12.0 * cross
        np.testing.assert_allclose(p0[:2], base + (k % 2) * 40.0 * along, atol=1e-9)
        np.testing.assert_allclose(p1[:2], base + ((k + 1) % 2) * 40.0 * along, atol=1e-9)
        # Heading follows the path: psi is the course of the velocity.
        if k > 0:
            assert math.atan2(v0[1], v0[0]) == pytest.approx(
                math.atan2(math.sin(p0[5]), math.cos(p0[5])), abs=1e-12
            )
            assert math.hypot(v0[0], v0[1]) == pytest.approx(lm.speed, rel=1e-14)
    # Starts at rest with zero acceleration (ramp), so a vehicle at rest can follow it.
    p, v, a = lm.evaluate(0.0)
    np.testing.assert_allclose(p, [5.0, -3.0, 20.0, 0.0, 0.0, 0.3], atol=1e-15)
    assert not v.any() and not a.any()


def test_lawnmower_joins_are_c2() -> None:
    lm = _lawnmower()
    b3, _ = _lawnmower_bounds(lm)
    off = lm.ramp_time / 2
    joins = [0.0, lm.ramp_time]
    for k in range(lm.n_legs - 1):
        ts = off + (k + 1) * lm.t_leg + k * lm.t_turn
        joins += [ts, ts + lm.t_turn]
    d = 1e-6
    for tj in joins:
        _p, _v, a = lm.evaluate(np.array([tj - d, tj + d]))
        # Across a C2 join |a(t+d) - a(t-d)| <= 2 d max|a'| (plus round-off of a).
        assert np.all(np.abs(a[1] - a[0]) <= 2 * d * b3 + 1e-12), tj


def test_lawnmower_rejects_bad_parameters() -> None:
    with pytest.raises(ValueError, match="n_legs"):
        LawnMower([0, 0, 0], 0.0, 10.0, 5.0, 0, 1.0)
    with pytest.raises(ValueError, match="side"):
        LawnMower([0, 0, 0], 0.0, 10.0, 5.0, 2, 1.0, side=0)


def _waypoints() -> WaypointPath:
    times = [0.0, 20.0, 45.0, 60.0, 90.0]
    points = [
        [0, 0, 0, 0, 0, 0],
        [10, 5, 2, 0.02, 0.0, 0.4],
        [25, 5, 8, 0.0, -0.03, 0.9],
        [30, -4, 9, -0.02, 0.0, 1.6],
        [40, -10, 15, 0, 0, 2.0],
    ]
    return WaypointPath(times, points)


def _spline_bound(ref: WaypointPath, order: int) -> np.ndarray:
    # The quintic spline's k-th derivative is piecewise polynomial of degree 5 - k; a dense
    # grid (with the knots) bounds it to within a few per cent for k >= 3: add 10 %.
    d = ref._spl.derivative(order)
    tt = np.union1d(np.linspace(ref.times[0], ref.times[-1], 20001), ref.times)
    return 1.1 * np.max(np.abs(d(tt)), axis=0)


def test_waypoints_interpolate_and_rest_at_ends() -> None:
    ref = _waypoints()
    p, v, a = ref.evaluate(ref.times)
    np.testing.assert_allclose(p, ref.points, atol=1e-12)
    assert np.max(np.abs(v[[0, -1]])) == 0.0 and np.max(np.abs(a[[0, -1]])) == 0.0
    _, v_in, a_in = ref.evaluate(np.array([1e-9, 90.0 - 1e-9]))
    assert np.max(np.abs(v_in)) < 1e-9 and np.max(np.abs(a_in)) < 1e-6
    p_out, v_out, a_out = ref.evaluate(np.array([-5.0, 100.0]))
    np.testing.assert_allclose(p_out, ref.points[[0, -1]], atol=1e-12)
    assert not v_out.any() and not a_out.any()


def test_waypoints_derivatives_and_joins() -> None:
    ref = _waypoints()
    b3, b4 = _spline_bound(ref, 3), _spline_bound(ref, 4)
    t = np.linspace(0.01, 89.99, 1001)
    _fd_check(ref, t, 1e-3, b3, b4)
    d = 1e-6
    for tj in ref.times:
        _, v, a = ref.evaluate(np.array([tj - d, tj + d]))
        assert np.all(np.abs(a[1] - a[0]) <= 2 * d * b3 + 1e-12)
        assert np.all(np.abs(v[1] - v[0]) <= 2 * d * _spline_bound(ref, 2) + 1e-12)


def test_waypoints_reject_bad_times() -> None:
    with pytest.raises(ValueError, match="times"):
        WaypointPath([0.0, 2.0, 1.0], np.zeros((3, 6)))
    with pytest.raises(ValueError, match="points"):
        WaypointPath([0.0, 1.0], np.zeros((3, 6)))


# --- table reference ------------------------------------------------------------------

A_X, W_X = 3.0, 0.2  # x = 3 sin(0.2 t): |x''''| = 3 * 0.2^4


def _signal(t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    eta = np.zeros((t.size, 6))
    vel = np.zeros_like(eta)
    acc = np.zeros_like(eta)
    eta[:, 0] = A_X * np.sin(W_X * t)
    vel[:, 0] = A_X * W_X * np.cos(W_X * t)
    acc[:, 0] = -A_X * W_X**2 * np.sin(W_X * t)
    eta[:, 2] = 10.0 + 0.5 * t  # linear: recovered exactly
    vel[:, 2] = 0.5
    eta[:, 5] = 0.02 * t**2  # psi, quadratic: recovered exactly in the interior
    vel[:, 5] = 0.04 * t
    acc[:, 5] = 0.04
    return eta, vel, acc


def _write_csv(path: Path, t: np.ndarray, eta: np.ndarray) -> None:
    lines = ["t,x,y,z,phi,theta,psi"]
    lines += [",".join(repr(float(x)) for x in [ti, *row]) for ti, row in zip(t, eta, strict=True)]
    path.write_text("\n".join(lines) + "\n")


def test_table_recovers_derivatives_of_a_smooth_signal(tmp_path: Path) -> None:
    h = 0.1
    t = np.arange(0.0, 60.0 + h / 2, h)
    eta, _, _ = _signal(t)
    f = tmp_path / "ref.csv"
    _write_csv(f, t, eta)
    ref = TableReference.from_csv(f, smoothing=0.0)  # lam = 0: interpolating cubic spline
    # Interior points (the natural end conditions' error decays by 2 - sqrt(3) per knot:
    # after 30 knots it is < 1e-17 of the end error).
    tq = np.linspace(3.0, 57.0, 777)
    p, v, a = ref.evaluate(tq)
    pe, ve, ae = _signal(tq)
    # Cubic spline interpolation error bounds (Hall & Meyer 1976) with |f''''| = A w^4:
    # |f - s| <= 5/384 h^4 M4, |f' - s'| <= 1/24 h^3 M4, |f'' - s''| <= 3/8 h^2 M4.
    m4 = A_X * W_X**4
    assert np.max(np.abs(p - pe)) <= 5 / 384 * h**4 * m4 + 1e-12
    assert np.max(np.abs(v - ve)) <= 1 / 24 * h**3 * m4 + 1e-10
    assert np.max(np.abs(a - ae)) <= 3 / 8 * h**2 * m4 + 1e-8
    assert ref.time_span == (0.0, t[-1])


def test_table_smoothing_follows_the_documented_cutoff() -> None:
    # Noisy samples, lam = 1 / (h w_c^4) for a cut-off w_c = 2 rad/s (10x the signal's).
    h, sigma, wc = 0.1, 1e-3, 2.0
    t = np.arange(0.0, 200.0 + h / 2, h)
    eta, _, _ = _signal(t)
    rng = np.random.default_rng(5)
    ref = TableReference(
        t, eta + sigma * rng.standard_normal(eta.shape), smoothing=1.0 / (h * wc**4)
    )
    tq = t[(t > 10.0) & (t < 190.0)]
    _, v, _ = ref.evaluate(tq)
    _, ve, _ = _signal(tq)
    # Filter H(w) = 1 / (1 + (w / w_c)^4): the derivative noise has variance
    # sigma^2 h / pi * integral_0^inf w^2 |H|^2 dw = sigma^2 h w_c^3 / pi * pi / (8 sqrt 2);
    # the bias at w = 0.2 is (w / w_c)^4 = 1e-4 of A w. Tolerance: bias + 4 std (per sample).
    std = sigma * math.sqrt(h * wc**3 / (8 * math.sqrt(2)))
    bias = (W_X / wc) ** 4 * A_X * W_X
    err = np.abs(v[:, 0] - ve[:, 0])
    assert np.sqrt(np.mean(err**2)) <= bias + 1.5 * std
    assert np.max(err) <= bias + 5 * std
    # And it really filters: the noise std on velocity is far below the raw difference's.
    assert std < sigma * math.sqrt(2) / (2 * h) / 10


def test_table_outside_span_is_an_error() -> None:
    t = np.linspace(0.0, 10.0, 11)
    ref = TableReference(t, np.zeros((11, 6)))
    with pytest.raises(ValueError, match="t:"):
        ref.evaluate(10.5)


@pytest.mark.parametrize(
    ("body", "match"),
    [
        ("t,x,y,z,phi,theta\n0,0,0,0,0,0\n", "missing column.*psi"),
        ("t,x,y,z,phi,theta,psi,extra\n", "unknown or repeated"),
        ("t,x,y,z,phi,theta,psi\n0,0,0,0,0,0,0\n1,0,abc,0,0,0,0\n", "line 3 column 'y'"),
        ("t,x,y,z,phi,theta,psi\n0,0,0,0,0,0,0\n1,0,0,nan,0,0,0\n", "line 3 column 'z'"),
        ("t,x,y,z,phi,theta,psi\n0,0,0,0,0,0,0\n1,0,0,0,0,0\n", "line 3: 6 values"),
        (
            "t,x,y,z,phi,theta,psi\n" + "".join(f"{ti},0,0,0,0,0,0\n" for ti in (0, 1, 2, 2, 3, 4)),
            "column 't' row 4",
        ),
        ("t,x,y,z,phi,theta,psi\n0,0,0,0,0,0,0\n1,0,0,0,0,0,0\n", "at least 5"),
    ],
)
def test_table_csv_errors_name_the_place(tmp_path: Path, body: str, match: str) -> None:
    f = tmp_path / "bad.csv"
    f.write_text(body)
    with pytest.raises(ValueError, match=match):
        read_reference_csv(f)


def test_table_columns_in_any_order_and_angles_unwrapped(tmp_path: Path) -> None:
    t = np.linspace(0.0, 10.0, 41)
    psi = np.mod(0.8 * t + math.pi, 2 * math.pi) - math.pi  # wrapped, jumps by 2 pi
    f = tmp_path / "r.csv"
    rows = ["psi,t,x,y,z,phi,theta"] + [
        f"{float(p)!r},{float(ti)!r},1,2,3,0,0" for p, ti in zip(psi, t, strict=True)
    ]
    f.write_text("\n".join(rows) + "\n")
    ref = TableReference.from_csv(f, smoothing=0.0)
    _, v, _ = ref.evaluate(np.linspace(1.0, 9.0, 50))
    np.testing.assert_allclose(v[:, 5], 0.8, atol=1e-9)


# --- factory --------------------------------------------------------------------------


def test_factory_builds_every_type(tmp_path: Path) -> None:
    t = np.linspace(0.0, 10.0, 21)
    _write_csv(tmp_path / "tab.csv", t, np.zeros((21, 6)))
    cfgs = {
        "spiral": {
            "type": "spiral",
            "radius": 10.0,
            "omega": 0.1,
            "vz": 0.2,
            "a_phi": 0.1,
            "a_theta": -0.05,
            "omega_att": 0.02,
            "r_psi": 0.01,
        },
        "station": {"type": "station", "pose": [0, 0, 10, 0, 0, 0]},
        "line": {"type": "line", "start": [0] * 6, "end": [1] * 6, "duration": 10.0},
        "lawnmower": {
            "type": "lawnmower",
            "start": [0, 0, 5],
            "heading": 0.0,
            "leg_length": 20.0,
            "spacing": 5.0,
            "n_legs": 2,
            "speed": 0.5,
        },
        "waypoints": {"type": "waypoints", "times": [0, 10], "points": [[0] * 6, [1] * 6]},
        "table": {"type": "table", "file": "tab.csv", "smoothing": 0.0},
    }
    classes = {
        "spiral": Spiral,
        "station": StationKeeping,
        "line": StraightLine,
        "lawnmower": LawnMower,
        "waypoints": WaypointPath,
        "table": TableReference,
    }
    for kind, cfg in cfgs.items():
        ref = make_reference(cfg, tmp_path)
        assert isinstance(ref, classes[kind])
        p, v, a = ref.evaluate(np.array([0.0, 1.0]))
        assert p.shape == v.shape == a.shape == (2, 6)


@pytest.mark.parametrize(
    ("cfg", "field"),
    [
        ({"type": "circle"}, "reference.type"),
        ({"pose": [0] * 6}, "reference.type"),
        ({"type": "station", "pose": [0] * 6, "speed": 1.0}, "reference.speed"),
        ({"type": "station", "pose": [0] * 5}, "reference.pose"),
        ({"type": "station", "pose": [0, 0, 0, 0, 0, "a"]}, "reference.pose"),
        ({"type": "line", "start": [0] * 6, "end": [1] * 6, "duration": 0.0}, "reference.duration"),
        ({"type": "waypoints", "times": [0, 0], "points": [[0] * 6] * 2}, "reference.times"),
        ({"type": "table", "file": "nope.csv"}, "reference.file"),
        ({"type": "table", "file": "x.csv", "smoothing": "auto"}, "reference.smoothing"),
        (
            {
                "type": "lawnmower",
                "start": [0, 0, 5],
                "heading": 0.0,
                "leg_length": 2.0,
                "spacing": 5.0,
                "n_legs": 2,
                "speed": 0.5,
                "ramp_time": 20.0,
            },
            "reference.ramp_time",
        ),
    ],
)
def test_factory_errors_name_the_field(tmp_path: Path, cfg: dict, field: str) -> None:
    (tmp_path / "x.csv").write_text("t,x,y,z,phi,theta,psi\n")
    with pytest.raises(ConfigError) as info:
        make_reference(cfg, tmp_path)
    assert info.value.field == field
    assert field in str(info.value)


def test_evaluate_rejects_bad_times() -> None:
    ref = StationKeeping(np.zeros(6))
    with pytest.raises(ValueError, match="t:"):
        ref.evaluate(np.array([0.0, np.nan]))
    with pytest.raises(ValueError, match="t:"):
        ref.evaluate(np.zeros((2, 2)))
