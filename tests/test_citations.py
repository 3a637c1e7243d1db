"""Every file of the project that a tracked text cites exists.

README, docs, code comments and data files name files of the project (``docs/design.md``,
``bench/results/footprint.json``, ``c_src/alloc/lean.inc``, ...). A citation of a file the
project lacks (a moved module, a renamed doc, a design note kept elsewhere) fails here, with
the file that cites it. Globs (``c_src/*.c``) and prefixes that code completes
(``bench/results/campaign_``) are not citations of one file.
"""

from __future__ import annotations

import re
import subprocess
from pathlib import Path

import pytest

from toolcheck import require_tool

ROOT = Path(__file__).resolve().parents[1]
_TOP = ("docs", "bench", "tools", "tests", "firmware", "fuzz", "cmake", "c_src", "include",
        "python", "examples", ".ci")  # fmt: skip
_PATH = re.compile(r"(?<![\w./-])((?:" + "|".join(re.escape(t) for t in _TOP)
                   + r")/[\w./*{}-]*[\w*}])")  # fmt: skip
_TEXT = {".md", ".py", ".toml", ".c", ".h", ".inc", ".cmake", ".txt", ".cff", ".in", ""}


def tracked_texts() -> list[Path]:
    """The tracked files whose text may cite others (sources, docs, data, build files); not
    the Python test modules, whose fixtures name files they create (a file a test reads and
    the project lacks fails that test anyway)."""
    git = require_tool("git")
    out = subprocess.run([git, "ls-files"], cwd=ROOT, capture_output=True, text=True,
                         check=True).stdout.split()  # fmt: skip
    return [ROOT / f for f in out if Path(f).suffix in _TEXT and (ROOT / f).is_file()
            and not (Path(f).name.startswith("test_") and f.endswith(".py"))]


def cited_paths(text: str) -> list[str]:
    """The project paths a text names, without globs and completed prefixes."""
    out = []
    for m in _PATH.finditer(text):
        path = m.group(1).rstrip(".")
        if any(c in path for c in "*{}") or path.endswith("_"):
            continue
        out.append(path)
    return out


def test_the_pattern_of_this_test() -> None:
    text = "see docs/design.md section 1, `bench/results/x.json`, c_src/*.c, results/paper"
    assert cited_paths(text) == ["docs/design.md", "bench/results/x.json"]


def test_no_design_note_outside_the_project() -> None:
    for path in tracked_texts():
        text = path.read_text(encoding="utf-8", errors="replace")
        assert re.search(r"(?<![\w/])DESIGN\.md", text) is None, (
            f"{path.relative_to(ROOT)} cites DESIGN.md: the project's design is docs/design.md"
        )


@pytest.mark.parametrize("top", _TOP)
def test_every_cited_file_exists(top: str) -> None:
    missing = []
    for path in tracked_texts():
        text = path.read_text(encoding="utf-8", errors="replace")
        for cited in cited_paths(text):
            if cited.split("/", 1)[0] == top and not (ROOT / cited).exists():
                missing.append(f"{path.relative_to(ROOT)} cites {cited}")
    assert not missing, "citations of files the project lacks:\n" + "\n".join(sorted(missing))
