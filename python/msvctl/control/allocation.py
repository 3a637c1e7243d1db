"""Thrust allocation over the C core: box-constrained least squares with priorities.

:class:`Allocator` wraps ``msv_alloc``: for a wrench ``tau`` it returns the thrust ``T``
that minimises ``||S (B T - tau)||`` within the thrust limits (and, with a rate limit,
within ``rate * dt`` of the previous thrust), with failed thrusters at zero, and among
the minimisers the one of least weighted norm ``T' W T``. Optional axis priorities solve
it lexicographically (see ``include/msvctl/alloc.h`` and ``docs/allocation.md``).

Axis names (wrench order, forces first): ``surge, sway, heave, roll, pitch, yaw``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from msvctl._core import (
    Backend,
    FloatArray,
    Precision,
    backend,
    check,
    get,
    put,
    vector,
)
from msvctl.model.dynamics import mass_matrix
from msvctl.model.vehicle import Vehicle, load_vehicle, vehicle_struct
from msvctl.scenario.axes import (
    AXES,
    PrioritySpec,
    WrenchWeightSpec,
    priority_levels,
    wrench_weight_matrix,
)

__all__ = [
    "AXES",
    "METHODS",
    "AllocationResult",
    "Allocator",
    "LostDirections",
    "WrenchWeightSpec",
    "priority_levels",
    "set_wrench_weights",
    "wrench_weight_matrix",
]

#: Allocation methods by name: the bounded least-squares optimum, the clipped
#: pseudo-inverse (a baseline), or the direction-preserving scaled pseudo-inverse (the
#: whole wrench scaled down until its thrust fits, as ArduSub and PX4 desaturate).
METHODS: dict[str, str] = {
    "optimal": "MSV_ALLOC_OPTIMAL",
    "clip": "MSV_ALLOC_CLIP",
    "scale": "MSV_ALLOC_SCALE",
}


def set_wrench_weights(be: Backend, diag: Any, S: npt.ArrayLike) -> npt.NDArray[Any] | None:
    """Write the wrench weighting ``S`` (6 x 6, from :func:`wrench_weight_matrix`) into a C
    config: a diagonal S into ``diag`` (its ``wrench_weight``); a full one as the returned
    row-major (6, 6) array for the config's ``wrench_matrix`` (``None`` for a diagonal S)."""
    a = np.asarray(S, dtype=np.float64)
    if np.count_nonzero(a - np.diag(np.diag(a))) == 0:
        put(be, diag, np.diag(a))
        return None
    return a

@dataclass(frozen=True)
class AllocationResult:
    """One allocation (arrays float64)."""

    thrust: FloatArray  #: (n,) N, within the box, 0 for failed thrusters
    tau_achieved: FloatArray  #: (6,) B T
    sat_mask: int  #: bit i: a bound of thruster i limits the wrench
    axis_limited: int  #: bit j: achieved wrench differs from the command on axis j
    iterations: int  #: active-set iterations (0: the pseudo-inverse fitted the box)
    capped: bool  #: the iteration budget ran out (result feasible, no worse than clipping)


@dataclass(frozen=True)
class LostDirections:
    """What a fault set costs: the wrench directions no healthy thrust can produce."""

    rank: int  #: rank of B over the healthy thrusters
    directions: FloatArray  #: (6 - rank, 6) unit rows v with v' B T = 0 for every healthy T
    axes: tuple[str, ...]  #: the axes that enter a lost direction

    @property
    def lost_dof(self) -> int:
        """Degrees of freedom lost (6 - rank)."""
        return 6 - self.rank

    @classmethod
    def of(cls, be: Backend, alloc: Any) -> LostDirections:
        """Computed by ``msv_alloc_lost_dirs`` from a C ``msv_alloc *`` (``alloc``, cffi)
        of the backend ``be``."""
        dirs_c = be.ffi.new("msv_real[6][6]")
        count = be.ffi.new("unsigned *")
        check(be, be.lib.msv_alloc_lost_dirs(alloc, dirs_c, count), "msv_alloc_lost_dirs")
        rank = int(alloc.rank)
        dirs = get(be, dirs_c, (6, 6))[: int(count[0])].copy()
        mask = int(alloc.lost_axis_mask)
        return cls(rank, dirs, tuple(a for j, a in enumerate(AXES) if mask >> j & 1))


class Allocator:
    """The C allocator (``msv_alloc``) for one vehicle.

    Args:
        vehicle: a :class:`Vehicle` or a name/path for :func:`load_vehicle`.
        thrust_limits: apply the vehicle's thrust_min/thrust_max.
        thrust_weights: W, per thruster (> 0), default 1.
        wrench_weights: S (:func:`wrench_weight_matrix`): one number or 6 per axis (> 0),
            a symmetric positive-definite 6 x 6 (not with priorities), "identity" (the
            default: SI units, N against N m) or "acceleration" (M^-1 of the vehicle).
        priorities: see :func:`priority_levels`; default none.
        rate_limits: N/s per thruster (>= 0, 0 = none), used by :meth:`run` with ``t_prev``.
        method: "optimal" (default), "clip" (the pseudo-inverse clipped to the box) or
            "scale" (the pseudo-inverse of the largest s tau, s <= 1, that fits the box).
        max_iterations: active-set iterations per level (1 .. MSV_ALLOC_LEVEL_ITER);
            default the library's bound.
        precision: "double" or "float".

    Raises:
        ControllerError: the C init rejected the settings (its status and message).
        ValueError: an argument of the wrong shape or an invalid priority specification.
    """

    def __init__(
        self,
        vehicle: Vehicle | str,
        *,
        thrust_limits: bool = True,
        thrust_weights: npt.ArrayLike | None = None,
        wrench_weights: WrenchWeightSpec = None,
        priorities: PrioritySpec = None,
        rate_limits: npt.ArrayLike | None = None,
        method: str = "optimal",
        max_iterations: int | None = None,
        precision: Precision = "double",
    ) -> None:
        if method not in METHODS:
            raise ValueError(f"method must be one of {sorted(METHODS)}, not {method!r}")
        self.vehicle = vehicle if isinstance(vehicle, Vehicle) else load_vehicle(vehicle)
        be = self._be = backend(precision)
        n = self.n_thrusters = self.vehicle.n_thrusters
        cfg = be.ffi.new("msv_alloc_config *")
        check(be, be.lib.msv_alloc_config_default(cfg), "msv_alloc_config_default")
        if thrust_weights is not None:
            put(be, cfg.weight, vector(thrust_weights, n, "thrust_weights"))
        self._S: Any = None  # a full S: the buffer cfg.wrench_matrix points to (init reads it)
        if wrench_weights is not None:
            S = wrench_weight_matrix(
                wrench_weights,
                mass_matrix(self.vehicle) if isinstance(wrench_weights, str) else None,
                attitude_length=self.vehicle.attitude_length,
                check_diagonal=False,
            )
            full = set_wrench_weights(be, cfg.wrench_weight, S)
            if full is not None:
                self._S = be.ffi.new("msv_real[36]")
                put(be, self._S, full)
                cfg.wrench_matrix = self._S
        if rate_limits is not None:
            put(be, cfg.rate_limit, vector(rate_limits, n, "rate_limits"))
        cfg.method = getattr(be.lib, METHODS[method])
        if max_iterations is not None:
            if not 1 <= int(max_iterations) <= int(be.lib.MSV_ALLOC_LEVEL_ITER):
                raise ValueError(f"max_iterations must be 1..{int(be.lib.MSV_ALLOC_LEVEL_ITER)}, "
                                 f"got {max_iterations}")
            cfg.max_iter = int(max_iterations)
        self.priority = priority_levels(priorities)
        for j, v in enumerate(self.priority):
            cfg.priority[j] = v
        self._a = be.ffi.new("msv_alloc *")
        veh = vehicle_struct(be, self.vehicle, thrust_limits)
        check(be, be.lib.msv_alloc_init(self._a, veh, cfg), "Allocator init")
        self._tau = be.ffi.new("msv_real[6]")
        self._prev = be.ffi.new(f"msv_real[{n}]")
        self._out = be.ffi.new("msv_alloc_out *")

    @property
    def B(self) -> FloatArray:
        """The effectiveness matrix (6, n) (with a full S the C object holds U B: U^-1 of it)."""
        b = get(self._be, self._a.B, (6, int(self._be.lib.MSV_MAX_THRUSTERS)))[
            :, : self.n_thrusters
        ].copy()
        if self._a.wrench_full:
            f = get(self._be, self._a.wrench_factor, (21,))
            U = np.zeros((6, 6))
            U[np.triu_indices(6)] = f
            b = np.linalg.solve(U, b)
        return b

    @property
    def level_iteration_limit(self) -> int:
        """Active-set iterations allowed per level (MSV_ALLOC_LEVEL_ITER)."""
        return int(self._be.lib.MSV_ALLOC_LEVEL_ITER)

    @property
    def iteration_limit(self) -> int:
        """Iterations allowed per allocation for this allocator's levels and budget."""
        return int(self._a.max_iter) * (int(self._a.n_levels) + 1)

    def set_faults(self, failed: npt.ArrayLike) -> LostDirections:
        """Mark thrusters failed (indices or a boolean mask); returns what is lost.

        Raises:
            ControllerError: ``MSV_E_NO_THRUST`` when every thruster is failed; the mask is
                applied all the same (alloc.h) and every :meth:`run` raises it too, with
                zero thrust, until a thruster is back.
        """
        mask = fault_mask(failed, self.n_thrusters)
        lost = self._be.ffi.new("unsigned *")
        check(self._be, self._be.lib.msv_alloc_set_faults(self._a, mask, lost), "set_faults")
        return self.lost()

    def lost(self) -> LostDirections:
        """The wrench directions lost to the current fault set."""
        return LostDirections.of(self._be, self._a)

    def run(
        self, tau: npt.ArrayLike, t_prev: npt.ArrayLike | None = None, dt: float | None = None
    ) -> AllocationResult:
        """Allocate ``tau``; with ``t_prev`` and ``dt`` the rate limits apply too."""
        be = self._be
        put(be, self._tau, vector(tau, 6, "tau"))
        if t_prev is None:
            st = be.lib.msv_alloc_run(self._a, self._tau, self._out)
        else:
            if dt is None:
                raise ValueError("dt is required with t_prev")
            put(be, self._prev, vector(t_prev, self.n_thrusters, "t_prev"))
            st = be.lib.msv_alloc_run_rate(self._a, self._tau, self._prev, float(dt), self._out)
        check(be, st, "allocation")
        o = self._out
        return AllocationResult(
            thrust=get(be, o.thrust, (self.n_thrusters,)),
            tau_achieved=get(be, o.tau_achieved, (6,)),
            sat_mask=int(o.sat_mask),
            axis_limited=int(o.axis_limited),
            iterations=int(o.iterations),
            capped=bool(o.capped),
        )


def fault_mask(failed: npt.ArrayLike, n: int) -> int:
    """The bit mask of failed thrusters given as indices or a boolean mask of length n."""
    idx = np.asarray(failed)
    if idx.dtype == bool:
        if idx.shape != (n,):
            raise ValueError(f"fault mask must have shape ({n},)")
        idx = np.flatnonzero(idx)
    mask = 0
    for i in idx.ravel():
        if not 0 <= int(i) < n:
            raise ValueError(f"thruster index {int(i)} out of range 0..{n - 1}")
        mask |= 1 << int(i)
    return mask
