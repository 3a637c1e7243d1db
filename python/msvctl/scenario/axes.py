"""The wrench axes by name and the axis-priority specification (``[allocation] priorities``
of a scenario file, ``Allocator(priorities=)``, ``Controller(priorities=)``).

Below both the scenario files that parse it (:mod:`msvctl.scenario.scenario`) and the
allocator that uses it (:mod:`msvctl.control.allocation`, which re-exports these names).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

__all__ = ["AXES", "PrioritySpec", "priority_levels"]

#: Wrench axes in order (forces X Y Z, moments K M N).
AXES: tuple[str, ...] = ("surge", "sway", "heave", "roll", "pitch", "yaw")

PrioritySpec = Sequence[Sequence[str | int]] | Sequence[int] | None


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
