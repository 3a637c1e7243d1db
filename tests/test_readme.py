"""The README's firmware example compiles as written (C99, warnings as errors)."""

from __future__ import annotations

import re
import subprocess
from pathlib import Path

from toolcheck import require_c_compiler

ROOT = Path(__file__).resolve().parents[1]


def test_readme_c_example_compiles(tmp_path: Path) -> None:
    cc = require_c_compiler()
    text = (ROOT / "README.md").read_text()
    blocks = re.findall(r"```c\n(.*?)```", text, re.S)
    assert len(blocks) == 1, "expected one C example in README.md"
    src = tmp_path / "example.c"
    src.write_text(blocks[0])
    for define in ([], ["-DMSV_USE_FLOAT"]):
        proc = subprocess.run(
            [cc, "-std=c99", "-Wall", "-Wextra", "-Wpedantic", "-Wconversion", "-Werror",
             *define, "-I", str(ROOT / "include"), "-c", str(src), "-o", str(tmp_path / "e.o")],
            capture_output=True, text=True, check=False,
        )  # fmt: skip
        assert proc.returncode == 0, proc.stderr
