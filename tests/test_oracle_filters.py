"""The order-2 observer and the measurement pre-filters of the C controller against the exact
discrete-time equations of the numpy oracle (tests/oracle.py, OracleController), step by step
through the Python package, double and float builds.

tests/properties/test_prop_observer.py and test_prop_filters.py check these through
invariants (fixed points, no lag on consistent motion, bounds); here every value is
compared with the equations of docs/theory.md ("Order 2", "Pre-filters") and ctrl.h: the
order-2 sections S_k and W_hat_k, eta_f_k and nu_f_k, and the law evaluated on them. The
tolerances are the a-priori rounding bounds of the oracle (derivation in tests/oracle.py,
"rounding bounds", and in tests/test_core_vs_oracle.py above ``in_precision``).
"""

from __future__ import annotations

import numpy as np
import pytest

import msvctl
import oracle
from test_core_vs_oracle import PRECISIONS, drive, pair, vehicle_in, walk

BW = np.array([70.0, 50.0, 30.0, 20.0, 10.0, 5.0])


@pytest.fixture(scope="module")
def veh() -> msvctl.Vehicle:
    return msvctl.load_vehicle("jiaolong")


@pytest.mark.parametrize("precision", PRECISIONS)
@pytest.mark.parametrize("kind", ["dob-mpc", "dob-smc"])
def test_order2_observer_against_oracle(precision: str, kind: str, veh: msvctl.Vehicle) -> None:
    """Order 2: both sections (S_k from the C state, W_hat_k from the output) and the law,
    through re-primes after refused samples; the thrust limits on (B T applied, not B B^+)."""
    rng = np.random.default_rng(21 if kind == "dob-mpc" else 22)
    layer = 0.25 if kind == "dob-smc" else 0.0
    ctrl, orc = pair(veh, kind, precision, limits=True, observer_bandwidth=BW,
                     observer_order=2, boundary_layer=layer)
    c = drive(ctrl, orc, vehicle_in(veh, precision), walk(rng, 60, precision), True)
    print(kind, precision, c)
    assert c.refused == 9 and c.primed >= 40 and c.reprimed >= 6, c


def test_order2_differs_from_order1(veh: msvctl.Vehicle) -> None:
    """The same inputs with order 1 and 2 give W_hat far apart (beyond both bounds): the
    order-2 comparison above cannot pass with an order-1 C observer."""
    rng = np.random.default_rng(23)
    inputs = walk(rng, 20, "double", refuse=False)
    w = []
    for order in (1, 2):
        ctrl, _ = pair(veh, "dob-mpc", "double", observer_bandwidth=BW, observer_order=order)
        w.append(np.array([ctrl.step(*x).w_hat for x in inputs]))
    assert np.max(np.abs(w[0] - w[1])) > 1e3 * np.max(np.abs(w[0])) * 2.0**-52


@pytest.mark.parametrize("precision", PRECISIONS)
@pytest.mark.parametrize("order", [1, 2])
def test_prefilters_against_oracle(precision: str, order: int, veh: msvctl.Vehicle) -> None:
    """Pose (complementary) and velocity (low-pass) pre-filters on some axes, off on others:
    eta_f_k from the pose the C used at the last accepted step, nu_f_k recursively from the
    oracle's own state; re-started after every refused sample; the observer and the law on
    the filtered values. The walk's measured angles a turn off make the pose filter wrap."""
    rng = np.random.default_rng(31 + order)
    kc = np.array([2.0, 0.0, 5.0, 1.0, 0.0, 20.0])
    bv = np.array([0.0, 4.0, 10.0, 0.0, 2.0, 30.0])
    ctrl, orc = pair(veh, "dob-mpc", precision, observer_bandwidth=BW, observer_order=order,
                     pose_filter_gain=kc, velocity_filter_bandwidth=bv)
    inputs = walk(rng, 60, precision)
    c = drive(ctrl, orc, vehicle_in(veh, precision), inputs, False)
    print(order, precision, c)
    assert c.refused == 9 and c.pose >= 40 and c.vel >= 40 and c.pose_wrapped >= 5, c
    # the filters changed what the law used (else the comparison would only see the input)
    changed_eta = changed_nu = 0
    ctrl2 = msvctl.Controller(veh, "dob-mpc", dt=0.05, Tp=2.0, pitch_limit=0.7,
                              observer_bandwidth=BW, observer_order=order,
                              pose_filter_gain=kc, velocity_filter_bandwidth=bv,
                              precision=precision)  # type: ignore[arg-type]
    for x in inputs:
        try:
            out = ctrl2.step(*x)
        except msvctl.ControllerError:
            continue
        changed_eta += bool(np.any(out.eta_used[kc > 0] != x[0][kc > 0]))
        changed_nu += bool(np.any(out.nu_used[bv > 0] != x[1][bv > 0]))
        assert np.array_equal(out.eta_used[kc == 0], x[0][kc == 0])  # off: the measurement
        assert np.array_equal(out.nu_used[bv == 0], x[1][bv == 0])
    assert changed_eta >= 40 and changed_nu >= 40


def test_pose_filter_wraps_the_angle_difference() -> None:
    """The oracle's pose filter: a prediction a whole turn from the measurement is the
    measurement's branch (eta_f stays within pi of it)."""
    veh = msvctl.load_vehicle("jiaolong")
    orc = oracle.OracleController(veh, "dob-mpc", 0.05, pose_filter_gain=1.0)
    eta = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 3.1])
    z = np.zeros(6)
    kw = {"tau_applied": z, "tau_applied_abs": z, "limited": 0}
    assert orc.step(eta, z, eta, z, z, **kw) is not None  # re-prime: the measurement
    prev = eta.copy()
    prev[5] = 3.1 - 2.0 * np.pi  # the same heading on the other branch
    o = orc.step(eta, z, eta, z, z, eta_f_prev=prev, **kw)
    assert o is not None and o.pose_filtered
    assert o.eta_used[5] == pytest.approx(3.1, abs=1e-12)
