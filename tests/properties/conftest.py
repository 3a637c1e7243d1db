"""Hypothesis profiles of the property suite, selected by HYPOTHESIS_PROFILE (default "ci").

- ``ci``: derandomized (the same examples on every run, so CI is reproducible), enough
  examples per property to matter, the whole suite in a few minutes on 2 cores.
- ``nightly``: random, many more examples, no deadline.
- ``random``: random (not derandomized: a new seed each run, printed by hypothesis on a
  failure with ``--hypothesis-seed`` to replay it), the ci example counts, no example
  database; opt in with ``HYPOTHESIS_PROFILE=random``. CI's ``ci`` profile draws the same
  examples every run and so can never find what they miss (issue 18: the least-norm defect
  that only the nightly seed 3 found); docs/hardening.md, "Random property runs".
- ``dev``: a quick smoke run (a handful of examples).
- ``mutation``: ``ci`` without shrinking, for tools/mutate.py.

``too_slow`` is suppressed: every closed-loop example runs a whole simulation (hundreds of
controller steps), so data generation is cheap but each example is slow by design. Deadlines
are off for the same reason (an example's run time is the simulation's, not a regression).
"""

from __future__ import annotations

import os
from pathlib import Path

from hypothesis import HealthCheck, Phase, settings

_SLOW = [HealthCheck.too_slow]

settings.register_profile(
    "ci", max_examples=100, derandomize=True, database=None, deadline=None,
    suppress_health_check=_SLOW,
    print_blob=True,
)
settings.register_profile(
    "nightly", max_examples=400, deadline=None, suppress_health_check=_SLOW, print_blob=True
)
settings.register_profile(
    "random", max_examples=100, derandomize=False, database=None, deadline=None,
    suppress_health_check=_SLOW, print_blob=True,
)
settings.register_profile(
    "dev", max_examples=5, derandomize=True, deadline=None, suppress_health_check=_SLOW
)
# tools/mutate.py: the ci examples without shrinking (a mutant only has to fail, and shrinking
# diverging simulations costs minutes)
settings.register_profile(
    "mutation", parent=settings.get_profile("ci"),
    phases=[Phase.explicit, Phase.reuse, Phase.generate],
)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))


def pytest_terminal_summary(terminalreporter, exitstatus, config):  # type: ignore[no-untyped-def]
    """Print (and optionally save) the worst observed-error / bound ratios of the run."""
    import json

    from prop_harness import ratio_table

    rows = ratio_table()
    if not rows:
        return
    tr = terminalreporter
    tr.write_sep("-", "observed error / theoretical bound (msvctl.sim.theory)")
    tr.write_line(f"{'bound':58s} {'examples':>8s} {'worst':>8s} {'median':>8s}")
    for name, n, worst, med in rows:
        tr.write_line(f"{name:58s} {n:8d} {worst:8.3f} {med:8.3f}")
    out = os.environ.get("MSVCTL_RATIOS_FILE")
    if out:
        Path(out).write_text(json.dumps(
            [{"bound": r[0], "examples": r[1], "worst": r[2], "median": r[3]} for r in rows],
            indent=1))
