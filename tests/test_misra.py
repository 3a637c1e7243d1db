"""MISRA C:2012 check of the C library: tools/misra.py against the deviation record of
docs/misra.md (cppcheck's misra addon, double and float builds).

- The record parses, deviates no mandatory and no required rule (docs/misra.md's policy:
  required findings are open until fixed), and each scope names files that exist (no
  cppcheck needed).
- tools/misra.py exits 2 with a clear message when cppcheck is missing.
- With cppcheck (tests/toolcheck.py: missing, the tests skip locally and fail under
  CI=true): no mandatory finding, every advisory finding inside a deviation row, the record
  valid -- these must hold now.
- The full check (exit status 0) is expected to fail while required findings are open: an
  ``xfail(strict=True)`` whose reason gives their counts (docs/misra.md, "Open required-rule
  findings"). Once they are fixed it passes, strict xfail reports XPASS as a failure, and the
  mark has to go. ``raises=AssertionError``: a missing tool under CI is a failure, not an
  expected one.
"""

from __future__ import annotations

import fnmatch
import importlib.util
import json
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

from toolcheck import require, require_tool

ROOT = Path(__file__).resolve().parents[1]
TOOL = ROOT / "tools" / "misra.py"
RECORD = ROOT / "docs" / "misra.md"
TIMEOUT_S = 1800

_spec = importlib.util.spec_from_file_location("msvctl_misra", TOOL)
assert _spec is not None and _spec.loader is not None
misra = importlib.util.module_from_spec(_spec)
sys.modules[_spec.name] = misra  # dataclasses look the module up by name
_spec.loader.exec_module(misra)

# The open required findings when the mark was set (python tools/misra.py, cppcheck 2.10,
# both precisions merged; no mandatory finding). Lower them as findings are fixed.
OPEN_REQUIRED = {
    "10.4": 248, "14.4": 88, "10.3": 29, "15.7": 19, "14.2": 7, "2.2": 5, "5.7": 2,
    "7.3": 2, "9.3": 2, "10.6": 2, "11.8": 2, "10.8": 1, "12.2": 1, "16.4": 1, "20.7": 1,
    "20.9": 1,
}  # fmt: skip
OPEN_DOUBLE, OPEN_FLOAT = 411, 411
_OPEN_REASON = (
    f"{sum(OPEN_REQUIRED.values())} open required-rule findings (double {OPEN_DOUBLE}, "
    f"float {OPEN_FLOAT}; "
    + ", ".join(f"{r}: {n}" for r, n in OPEN_REQUIRED.items())
    + "), to be fixed in c_src/ (docs/misra.md, 'Open required-rule findings')"
)


def _run_tool(*args: object) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, str(TOOL), *[str(a) for a in args]],
                          capture_output=True, text=True, cwd=ROOT, timeout=TIMEOUT_S,
                          check=False)  # fmt: skip


@pytest.fixture(scope="module")
def misra_run(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Any]:
    """One run of tools/misra.py over both precisions (about 30 s); its JSON report."""
    cppcheck = require_tool("cppcheck")
    out = tmp_path_factory.mktemp("misra") / "misra.json"
    proc = _run_tool("--cppcheck", cppcheck, "--json", out)
    if proc.returncode == 2 and "addon" in proc.stderr:
        require(False, f"cppcheck's misra addon is not usable: {proc.stderr.strip()[-400:]}")
    assert proc.returncode in (0, 1), f"exit {proc.returncode}\n{proc.stdout[-3000:]}\n" \
        f"{proc.stderr[-3000:]}"  # fmt: skip
    report: dict[str, Any] = json.loads(out.read_text())
    report["stdout"] = proc.stdout
    return report


def test_record_deviates_advisory_rules_only() -> None:
    rows, problems = misra.parse_record(RECORD.read_text(encoding="utf-8"))
    files = [p.relative_to(ROOT).as_posix() for top in ("c_src", "include")
             for p in (ROOT / top).rglob("*") if p.is_file()]  # fmt: skip
    assert not problems, problems
    assert rows, "docs/misra.md has no deviation table"
    not_advisory = [(d.rule, d.category) for d in rows if misra.category_of(d.rule) != "advisory"]
    assert not not_advisory, f"required or mandatory rules in the deviation table: {not_advisory}"
    for d in rows:
        for entry in d.scope:
            path = entry.split(":", 1)[0]
            hits = [f for f in files if fnmatch.fnmatchcase(f, path)]
            assert hits, f"row {d.row} (rule {d.rule}): scope {entry!r} names no file"
            if ":" in entry:
                func = entry.split(":", 1)[1]
                assert any(func in (ROOT / h).read_text(encoding="utf-8") for h in hits), entry


def test_rule_table_categories() -> None:
    """Spot checks of the table against the standard's categories."""
    assert misra.category_of("9.1") == "mandatory"
    assert misra.category_of("17.4") == "mandatory"
    assert misra.category_of("10.4") == "required"
    assert misra.category_of("21.21") == "required"  # Amendment 2
    assert misra.category_of("15.5") == "advisory"
    assert misra.category_of("12.1") == "advisory"
    assert misra.category_of("99.1") == "unknown"


def test_missing_cppcheck_is_exit_2() -> None:
    proc = _run_tool("--cppcheck", ROOT / "no-such-cppcheck")
    assert proc.returncode == 2, proc.stdout + proc.stderr
    assert "cppcheck not found" in proc.stderr


def test_no_mandatory_and_every_advisory_finding_deviated(misra_run: dict[str, Any]) -> None:
    assert not misra_run["record_problems"], misra_run["record_problems"]
    cats = misra_run["per_category"]
    assert cats["mandatory"]["total"] == 0, misra_run["stdout"][-4000:]
    open_adv = [f"{f['file']}:{f['line']}: {f['rule']}" for f in misra_run["findings"]
                if f["category"] == "advisory" and f["deviation"] is None]  # fmt: skip
    assert not open_adv, "advisory findings outside docs/misra.md's deviations:\n" + "\n".join(
        open_adv[:50]
    )
    assert "unknown" not in cats, "a rule id the table of tools/misra.py does not know"


@pytest.mark.xfail(strict=True, raises=AssertionError, reason=_OPEN_REASON)
def test_misra_clean(misra_run: dict[str, Any]) -> None:
    print(misra_run["stdout"][-3000:])
    assert misra_run["status"] == 0, misra_run["stdout"][-4000:]
