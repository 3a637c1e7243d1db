"""The pitch limit of the controller's step (ctrl.h): a step whose measured pitch theta has
|cos theta| < cos(pitch_limit) fails with MSV_E_PITCH and zero thrust, and changes nothing
but the re-prime flag; any other pose (whatever its roll and yaw) is served.

Poses within 1e-9 of the boundary in |cos theta| are left out: there the C's cos and
numpy's may differ by an ulp (1e-16), far below that band. With the pose pre-filter on,
the measured pitch is checked before the filtered one; at rest (nu = 0) the filtered pitch
lies between the last used pitch and the measured one, inside the limit when both are.
"""

from __future__ import annotations

import math

import numpy as np
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from prop_harness import VEHICLE, n_examples, state_except_reprime

import msvctl

kinds = st.sampled_from(sorted(msvctl.KINDS))
HALF = math.pi / 2


def _beyond(theta: float, limit: float) -> bool:
    return abs(math.cos(theta)) < math.cos(limit)


@settings(max_examples=n_examples(40))
@given(kind=kinds, limit=st.floats(0.05, 1.5), roll=st.floats(-math.pi, math.pi),
       pitch=st.floats(-HALF + 1e-3, HALF - 1e-3), yaw=st.floats(-math.pi, math.pi),
       kc=st.sampled_from([0.0, 1.0, 20.0]), filtered=st.booleans())
def test_pitch_limit_refuses_exactly_the_poses_beyond_it(kind, limit, roll, pitch, yaw, kc,
                                                         filtered) -> None:  # type: ignore[no-untyped-def]
    assume(abs(abs(math.cos(pitch)) - math.cos(limit)) > 1e-9)
    ctrl = msvctl.Controller(VEHICLE, kind, pitch_limit=limit, pose_filter_gain=kc)
    z = np.zeros(6)
    eta = np.array([1.0, -2.0, 30.0, roll, pitch, yaw])
    if filtered:
        # one good step at a level pose first: the next one runs the pre-filter's branch
        level = np.array([1.0, -2.0, 30.0, roll, 0.0, yaw])
        ctrl.step(level, z, level, z, z)
    before = state_except_reprime(ctrl)
    if _beyond(pitch, limit):
        try:
            ctrl.step(eta, z, eta, z, z)
        except msvctl.ControllerError as err:
            assert err.status_name == "MSV_E_PITCH"
            assert np.all(err.output.thrust == 0.0)  # type: ignore[attr-defined]
        else:
            raise AssertionError(f"pitch {pitch:.4f} beyond the limit {limit:.4f} was served")
        assert state_except_reprime(ctrl) == before
    else:
        out = ctrl.step(eta, z, eta, z, z)
        assert np.all(np.isfinite(out.thrust))
