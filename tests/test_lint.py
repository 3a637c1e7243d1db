"""The Python sources are ruff clean (the project's standard, enforced in CI)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

from toolcheck import require

ROOT = Path(__file__).resolve().parents[1]


def test_ruff_clean() -> None:
    probe = subprocess.run([sys.executable, "-m", "ruff", "--version"], capture_output=True)
    require(probe.returncode == 0, "ruff is not installed (it comes with the test extra)")
    paths = [p for p in ("python", "tests", "bench", "tools") if (ROOT / p).is_dir()]
    res = subprocess.run(
        [sys.executable, "-m", "ruff", "check", "--output-format", "concise", *paths],
        cwd=ROOT, capture_output=True, text=True,
    )
    assert res.returncode == 0, res.stdout + res.stderr
