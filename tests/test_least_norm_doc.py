"""docs/allocation.md's least-norm sweep figures are bench/results/least_norm.json's.

The paragraph "Least norm, judged by exact enumeration" quotes the counts of
``python bench/least_norm_sweep.py``; this test reads both and compares them, so the figure
in the note cannot drift from the run that produced it.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "allocation.md"
RESULTS = ROOT / "bench" / "results" / "least_norm.json"


def _int(text: str) -> int:
    return int(text.replace(",", ""))


def test_least_norm_paragraph_matches_the_results() -> None:
    """Every count of the paragraph equals the results file's (both precisions)."""
    res = json.loads(RESULTS.read_text())
    doc = DOC.read_text()
    start = doc.index("### Least norm, judged by exact enumeration")
    para = " ".join(doc[start:doc.index("\n#", start + 1)].split())
    d = re.search(r"double, \*\*([\d,]+) of ([\d,]+)\*\* saturated problems", para)
    assert d, "the double figure is missing from the paragraph"
    assert (_int(d[1]), _int(d[2])) == (res["double"]["above_rel_1e-6"],
                                        res["double"]["saturated"])
    f = re.search(r"float, \*\*([\d,]+) of ([\d,]+)\*\* above relative 1e-6, ([\d,]+) above "
                  r"the derived tolerance and ([\d,]+) with the wrench", para)
    assert f, "the float figure is missing from the paragraph"
    fl = res["float"]
    assert tuple(_int(x) for x in f.groups()) == (
        fl["above_rel_1e-6"], fl["saturated"], fl["above_derived_tolerance"],
        fl["wrench_not_optimal"])
    assert res["problems"] >= 100_000 and res["double"]["saturated"] >= 100_000
    drawn = re.search(r"draws ([\d,]+) problems", para)
    assert drawn and _int(drawn[1]) == res["problems"]


def test_least_norm_paragraph_worst_cases_match_the_results() -> None:
    """The worst excess of each build and the float build's per-problem tolerance."""
    res = json.loads(RESULTS.read_text())
    doc = DOC.read_text()
    start = doc.index("### Least norm, judged by exact enumeration")
    para = " ".join(doc[start:doc.index("\n#", start + 1)].split())
    d, f = res["double"], res["float"]
    for phrase in (f"(the worst {d['worst_relative_excess']:.2g} above)",
                   f"(the worst {f['worst_relative_excess']:.1e} above)".replace("e-0", "e-"),
                   f"rounded to float32 is at most {f['rounded_optimum_worst_excess']:.1e} "
                   "above the least norm".replace("e-0", "e-"),
                   f"by a median {f['wrench_error_eps_sums']['p50']:.2f} and a 99th percentile "
                   f"{f['wrench_error_eps_sums']['p99']:.1f} EPS of the wrench's sums",
                   f"tolerance of median {f['median_derived_tolerance']:.1e}, at most "
                   f"{f['max_derived_tolerance']:.1e})".replace("e-0", "e-")):  # fmt: skip
        assert phrase in para, phrase
