"""MISRA C:2012 check of the C library: tools/misra.py against the deviation record of
docs/misra.md (cppcheck's misra addon, double and float builds).

- The record parses, deviates no mandatory rule and, of the required rules, only the
  reviewed ones of :data:`REQUIRED_DEVIATIONS` (docs/misra.md's policy: a required finding
  is fixed, or deviated after a review; a new required row must be added here on purpose),
  and each scope names files (and functions) that exist (no cppcheck needed).
- tools/misra.py exits 2 with a clear message when cppcheck is missing.
- With cppcheck (tests/toolcheck.py: missing, the tests skip locally and fail under
  CI=true): no mandatory finding, every advisory finding inside a deviation row, the record
  valid, and the full check clean (exit status 0: no required finding outside a row; the
  411 open when the check was set up were fixed in the code, four reviewed ones deviated).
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

#: The required rules docs/misra.md deviates, each after a review (rows 12.2, 5.7 and 20.9:
#: false positives of the addon; 11.8: the const cast of the C99 API), with the files their
#: rows may name.
REQUIRED_DEVIATIONS: dict[str, tuple[str, ...]] = {
    "12.2": ("c_src/alloc.c:all_mask",),
    "5.7": ("include/msvctl/ctrl.h", "c_src/alloc/lean.inc"),
    "20.9": ("c_src/msv_internal.h",),
    "11.8": ("c_src/plant.c:sea_residual",),
}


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


def test_record_deviates_no_mandatory_and_only_reviewed_required_rules() -> None:
    rows, problems = misra.parse_record(RECORD.read_text(encoding="utf-8"))
    files = [p.relative_to(ROOT).as_posix() for top in ("c_src", "include")
             for p in (ROOT / top).rglob("*") if p.is_file()]  # fmt: skip
    assert not problems, problems
    assert rows, "docs/misra.md has no deviation table"
    mandatory = [d.rule for d in rows if misra.category_of(d.rule) == "mandatory"]
    assert not mandatory, f"mandatory rules in the deviation table: {mandatory}"
    required = {d.rule: tuple(d.scope) for d in rows if misra.category_of(d.rule) == "required"}
    assert required == REQUIRED_DEVIATIONS, (
        f"required-rule rows {required} differ from the reviewed set {REQUIRED_DEVIATIONS}"
    )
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


def test_misra_clean(misra_run: dict[str, Any]) -> None:
    """Exit status 0: no required finding outside a row (and the rest as above)."""
    open_req = [f"{f['file']}:{f['line']}: {f['rule']}" for f in misra_run["findings"]
                if f["category"] == "required" and f["deviation"] is None]  # fmt: skip
    assert not open_req, "required findings open:\n" + "\n".join(open_req[:50])
    assert misra_run["status"] == 0, misra_run["stdout"][-4000:]
