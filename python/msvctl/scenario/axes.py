"""The wrench axes by name, the axis-priority specification (``[allocation] priorities``
of a scenario file, ``Allocator(priorities=)``, ``Controller(priorities=)``) and the
wrench weighting S (``[allocation] wrench_weights``, ``wrench_weights=`` of both).

Below both the scenario files that parse it (:mod:`msvctl.scenario.scenario`) and the
allocator that uses it (:mod:`msvctl.control.allocation`, which re-exports these names).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

__all__ = [
    "AXES",
    "WRENCH_WEIGHT_NAMES",
    "PrioritySpec",
    "WrenchWeightSpec",
    "priority_levels",
    "wrench_weight_matrix",
]

#: Wrench axes in order (forces X Y Z, moments K M N).
AXES: tuple[str, ...] = ("surge", "sway", "heave", "roll", "pitch", "yaw")

PrioritySpec = Sequence[Sequence[str | int]] | Sequence[int] | None

#: Named wrench weightings: "identity" (S = I, the letter's SI units: newtons against
#: newton-metres) and "acceleration" (S = L M^-1 L of the nominal vehicle divided by its
#: largest diagonal entry, L = diag(1, 1, 1, l_roll, l_pitch, l_yaw) its attitude lengths:
#: the wrench error weighed by the acceleration error it causes, which the letter's law
#: turns into the same tracking error on every axis; docs/allocation.md).
WRENCH_WEIGHT_NAMES: tuple[str, ...] = ("identity", "acceleration")

#: A wrench weighting: a name of :data:`WRENCH_WEIGHT_NAMES`, one number or 6 (diagonal S),
#: or a symmetric positive-definite 6 x 6 matrix; ``None``: the caller's default.
WrenchWeightSpec = str | float | Sequence[float] | Sequence[Sequence[float]] | np.ndarray | None


def wrench_weight_matrix(
    spec: WrenchWeightSpec,
    mass: np.ndarray | None = None,
    field: str = "wrench_weights",
    *,
    check_diagonal: bool = True,
    attitude_length: float | Sequence[float] = 1.0,
) -> np.ndarray:
    """The wrench weighting S as a (6, 6) float array, validated.

    ``spec``: "identity", "acceleration" (needs ``mass``, the nominal M = M_RB + M_A, 6 x 6:
    S = L M^-1 L / max_j (L M^-1 L)_jj with L = diag(1, 1, 1, l_roll, l_pitch, l_yaw),
    ``attitude_length`` in m per rad (one number or three; the vehicle's,
    :class:`msvctl.Vehicle`; ones: S = M^-1 scaled), symmetrised to the bit), one positive
    number or 6 (a
    diagonal S), or a 6 x 6 matrix that must be finite, symmetric (exactly: the C library
    checks it so) and positive definite. Raises ValueError naming ``field``. With
    ``check_diagonal`` False per-axis values are left to the C library's check
    (``MSV_E_PARAM`` for a weight <= 0), as the Allocator and Controller always did.
    """
    if isinstance(spec, str):
        if spec == "identity":
            return np.eye(6)
        if spec == "acceleration":
            if mass is None:
                raise ValueError(f"{field}: 'acceleration' needs the vehicle's mass matrix")
            ell = np.broadcast_to(np.asarray(attitude_length, dtype=np.float64), (3,))
            if not (np.all(np.isfinite(ell)) and np.all(ell > 0.0)):
                raise ValueError(f"{field}: attitude_length must be finite and > 0, got "
                                 f"{ell.tolist()}")
            lev = np.concatenate([np.ones(3), ell])
            inv = np.linalg.inv(np.asarray(mass, dtype=np.float64)) * np.outer(lev, lev)
            inv = 0.5 * (inv + inv.T)
            return inv / float(np.max(np.diag(inv)))
        raise ValueError(f"{field}: must be one of {list(WRENCH_WEIGHT_NAMES)}, 6 numbers or "
                         f"a 6 x 6 matrix, got {spec!r}")
    try:
        a = np.asarray(spec, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"{field}: must be numbers, got {spec!r}") from None
    if a.shape in ((), (6,)):
        d = np.broadcast_to(a, (6,))
        if check_diagonal and (not np.all(np.isfinite(d)) or np.any(d <= 0.0)):
            raise ValueError(f"{field}: per-axis weights must be finite and > 0, got "
                             f"{d.tolist()}")
        return np.diag(d)
    if a.shape != (6, 6):
        raise ValueError(f"{field}: must be one number, 6 numbers or a 6 x 6 matrix, got "
                         f"shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{field}: the matrix must be finite")
    if not np.array_equal(a, a.T):
        i, j = (int(x[0]) for x in np.nonzero(a != a.T))
        raise ValueError(f"{field}: the matrix must be symmetric, but [{i}][{j}] = {a[i, j]!r} "
                         f"and [{j}][{i}] = {a[j, i]!r}")
    if np.linalg.eigvalsh(a)[0] <= 0.0:
        raise ValueError(f"{field}: the matrix must be positive definite (smallest "
                         f"eigenvalue {np.linalg.eigvalsh(a)[0]:.3g})")
    return a


def priority_levels(spec: PrioritySpec, field: str = "priorities") -> tuple[int, ...]:
    """The per-axis priority levels (0 served first) of a priority specification.

    ``spec`` is either ``None`` (no priorities: every axis level 0), six integers (a level
    per axis, 0..5), or a list of groups, each a list of axis names or indices, highest
    priority first; axes in no group form one last group. Raises ValueError naming
    ``field`` for unknown or repeated axes and out-of-range levels.
    """
    if spec is None:
        return (0,) * 6
    items = list(spec)
    if len(items) == 6 and all(isinstance(v, int | np.integer) and not isinstance(v, bool)
                               for v in items):
        levels = tuple(int(v) for v in items)
        if any(not 0 <= v <= 5 for v in levels):
            raise ValueError(f"{field}: levels must be 0..5, got {list(levels)}")
        return levels
    if len(items) > 6:
        raise ValueError(f"{field}: at most 6 groups, got {len(items)}")
    level = [-1] * 6
    for g, group in enumerate(items):
        if isinstance(group, str | int) or not isinstance(group, Sequence) or not group:
            raise ValueError(
                f"{field}[{g}]: must be a non-empty list of axis names ({', '.join(AXES)}) "
                f"or indices 0..5, got {group!r}"
            )
        for a in group:
            if isinstance(a, str):
                if a not in AXES:
                    raise ValueError(f"{field}[{g}]: unknown axis {a!r}; axes: {', '.join(AXES)}")
                j = AXES.index(a)
            elif isinstance(a, int | np.integer) and not isinstance(a, bool) and 0 <= a <= 5:
                j = int(a)
            else:
                raise ValueError(f"{field}[{g}]: axis must be a name or 0..5, got {a!r}")
            if level[j] >= 0:
                raise ValueError(f"{field}[{g}]: axis {AXES[j]!r} is already in group {level[j]}")
            level[j] = g
    last = len(items)
    if any(v < 0 for v in level) and last > 5:
        raise ValueError(f"{field}: axes left out of 6 groups")
    return tuple(v if v >= 0 else last for v in level)
