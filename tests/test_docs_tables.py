"""The generated tables of README.md and docs/ are what their results files give.

``tools/docs_tables.py`` renders each ``<!-- generated: NAME -->`` block from the results
file its command wrote under ``bench/results/``; here every block must equal that rendering,
every renderer must have a block somewhere (no dead renderer), and the checker must notice a
block edited by hand.
"""

from __future__ import annotations

import importlib.util
import shutil
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
_SPEC = importlib.util.spec_from_file_location("docs_tables", ROOT / "tools" / "docs_tables.py")
assert _SPEC is not None and _SPEC.loader is not None
docs_tables = importlib.util.module_from_spec(_SPEC)
_SPEC.loader.exec_module(docs_tables)


def test_every_generated_block_is_its_results_file() -> None:
    assert docs_tables.main(["--check", "--root", str(ROOT)]) == 0, (
        "a generated block differs from its results file: run python tools/docs_tables.py"
    )


def test_every_renderer_has_a_block() -> None:
    used = set()
    for path in docs_tables.markdown_files(ROOT):
        used.update(docs_tables.blocks_in(path.read_text(encoding="utf-8")))
    assert used == set(docs_tables.RENDERERS), (
        f"renderers without a block: {sorted(set(docs_tables.RENDERERS) - used)}; "
        f"blocks without a renderer: {sorted(used - set(docs_tables.RENDERERS))}"
    )


def test_a_figure_typed_into_a_block_is_caught(tmp_path: Path) -> None:
    shutil.copytree(ROOT / "bench" / "results", tmp_path / "bench" / "results")
    (tmp_path / "docs").mkdir()
    page = next(p for p in docs_tables.markdown_files(ROOT) if p.is_file()
                and docs_tables.blocks_in(p.read_text(encoding="utf-8")))  # fmt: skip
    text = page.read_text(encoding="utf-8")
    name = docs_tables.blocks_in(text)[0]
    start = text.index(f"<!-- generated: {name}")
    body = text.index("\n", start) + 1
    edited = text[:body] + "| a figure typed by hand |\n" + text[body:]
    (tmp_path / "README.md").write_text(edited, encoding="utf-8")
    assert docs_tables.main(["--check", "--root", str(tmp_path)]) == 1
    assert docs_tables.main(["--root", str(tmp_path)]) == 0  # rewrites it
    assert docs_tables.main(["--check", "--root", str(tmp_path)]) == 0
    assert "typed by hand" not in (tmp_path / "README.md").read_text(encoding="utf-8")


def test_an_unknown_block_is_an_error() -> None:
    text = "<!-- generated: no-such-table (x) -->\n| 1 |\n<!-- end generated: no-such-table -->\n"
    with pytest.raises(KeyError, match="no-such-table"):
        docs_tables.render_file(ROOT, text, "x.md")
