"""docs/scenarios.md documents every key the scenario parser accepts, and its examples load.

The page's layout, which this test reads:

- a section heading (``##`` or ``###``) names the table(s) it documents in backticks,
  ``[controller]``, ``[[disturbance]]``, ``[sensors.position]``, ...; a reference or
  disturbance kind adds ``type = "spiral"``; the top level is the heading with
  "Top-level";
- under it, a Markdown table whose rows start with the key in backticks:
  ``| `Tp` | number > 0 | s | required | ... |``;
- ```` ```toml ```` blocks are examples: a complete scenario (it has ``dt``) or a fragment,
  whose top-level tables and keys replace those of the bundled ``realistic_dive`` (a
  ``[reference] type = "table"`` example gets a generated CSV for its ``file``);
  ```` ```python ```` blocks run in order in one namespace.

Which keys the parser accepts is read from the parser itself, two ways, so that a key added
to the code without a row here fails the test:

1. at run time: every key that :class:`msvctl._config.ConfigTable` is asked for (``raw``,
   ``has`` and the typed readers built on them) while every bundled scenario and every
   example of the page is parsed, with its table and, for references and disturbances, the
   entry's ``type`` (tables read while a vehicle file is parsed are not scenario keys);
2. from the source: every string literal passed as the key to a ConfigTable reader in the
   modules whose ConfigTables the parse created (a key only read in a branch no example
   takes).
"""

from __future__ import annotations

import ast
import copy
import importlib
import re
import shlex
import subprocess
import sys
import tomllib
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from msvctl import _config
from msvctl.scenario.disturbances import DISTURBANCE_TYPES
from msvctl.scenario.references import REFERENCE_TYPES
from msvctl.scenario.scenario import list_scenarios, load_scenario, parse_scenario

ROOT = Path(__file__).resolve().parents[1]
PAGE = ROOT / "docs" / "scenarios.md"
# pages whose key tables document a table of their own (their examples are not scenarios)
KEY_PAGES = (ROOT / "docs" / "nav_sensors.md",)
FRAGMENT_BASE = "realistic_dive"  # long enough (560 s) for the examples' event times
_READERS = ("raw", "has", "number", "integer", "boolean", "string", "array")
_HEADING = re.compile(r"^(#{2,3})\s+(.*)$")
_TABLE = re.compile(r"`\[\[?([A-Za-z_][\w.]*)\]\]?`")
_TYPE = re.compile(r'type = "(\w+)"')
_ROW = re.compile(r"^\|\s*`([A-Za-z_]\w*)`\s*\|")
_FENCE = re.compile(r"^```(\w*)[^\n]*\n(.*?)^```\s*$", re.S | re.M)


# ------------------------------------------------------------------------- the page


@dataclass
class Page:
    """What docs/scenarios.md documents."""

    tables: set[str] = field(default_factory=set)  #: tables with a section ("" = top level)
    keys: dict[tuple[str, str | None], set[str]] = field(default_factory=dict)
    blocks: list[tuple[str, str, int]] = field(default_factory=list)  #: (lang, code, line)

    def documents(self, table: str, kind: str | None, key: str) -> bool:
        """Whether ``key`` of ``table`` (an entry of type ``kind``) is documented."""
        full = f"{table}.{key}" if table else key
        if full in self.tables:  # a sub-table with its own section
            return True
        return key in self.keys.get((table, kind), set()) | self.keys.get((table, None), set())

    def all_keys(self) -> set[str]:
        return set().union(*self.keys.values()) | {t.rsplit(".", 1)[-1] for t in self.tables}


def read_page(text: str | None = None) -> Page:
    """docs/scenarios.md (or ``text``) and, with the page itself, the key tables of
    KEY_PAGES (``[nav_sensors]``'s, docs/nav_sensors.md; their code blocks are not read)."""
    if text is not None:
        return _read(text)
    page = _read(PAGE.read_text(encoding="utf-8"))
    for extra in KEY_PAGES:
        more = _read(extra.read_text(encoding="utf-8"))
        page.tables |= more.tables
        for sec, keys in more.keys.items():
            page.keys.setdefault(sec, set()).update(keys)
    return page


def _read(text: str) -> Page:
    page = Page()
    current: list[tuple[str, str | None]] = []
    in_fence = False
    for line in text.splitlines():
        if line.startswith("```"):
            in_fence = not in_fence
            continue
        if in_fence:
            continue
        h = _HEADING.match(line)
        if h:
            title = h.group(2)
            tables = ["" if "Top-level" in title else None, *_TABLE.findall(title)]
            kind = _TYPE.search(title)
            current = [(t, kind.group(1) if kind else None) for t in tables if t is not None]
            page.tables.update(t for t, _ in current)
            continue
        row = _ROW.match(line)
        if row:
            for sec in current:
                page.keys.setdefault(sec, set()).add(row.group(1))
    for m in _FENCE.finditer(text):
        page.blocks.append((m.group(1), m.group(2), text.count("\n", 0, m.start()) + 1))
    return page


def test_the_page_reader() -> None:
    page = read_page(
        "## Top-level keys\n| `dt` | number |\n## `[reference]`\n| `type` | string |\n"
        '### `[reference]` type = "station"\n| `pose` | [6] |\n'
        "### `[sensors.position]`, `[sensors.velocity]`\n| `bias` | x |\n"
        "```toml\n| `not_a_key` |\n```\n"
    )
    assert page.tables == {"", "reference", "sensors.position", "sensors.velocity"}
    assert page.documents("", None, "dt") and page.documents("", None, "reference")
    assert page.documents("reference", "station", "pose")
    assert page.documents("reference", "station", "type")
    assert not page.documents("reference", "spiral", "pose")
    assert page.documents("sensors.velocity", None, "bias")
    assert not page.documents("", None, "not_a_key") and not page.documents("", None, "durr")
    assert [b[0] for b in page.blocks] == ["toml"]


# ------------------------------------------------------------------- what the parser reads


@dataclass
class Reads:
    """Keys read through ConfigTable: (table without indices, entry type, key)."""

    keys: set[tuple[str, str | None, str]] = field(default_factory=set)
    modules: set[str] = field(default_factory=set)  #: modules that created a ConfigTable


def _in_vehicle_parse() -> bool:
    f = sys._getframe(2)
    while f is not None:
        if f.f_globals.get("__name__") == "msvctl.model.vehicle":
            return True
        f = f.f_back
    return False


@contextmanager
def recording(monkeypatch: pytest.MonkeyPatch) -> Iterator[Reads]:
    reads = Reads()
    live: dict[int, tuple[Any, str, str | None]] = {}
    cls = _config.ConfigTable
    init, raw, has = cls.__init__, cls.raw, cls.has

    def rec_init(self: Any, table: Any, *args: Any, **kwargs: Any) -> None:
        init(self, table, *args, **kwargs)
        if _in_vehicle_parse():
            return
        prefix = str(args[0] if args else kwargs.get("prefix", ""))
        kind = table.get("type") if isinstance(table, Mapping) else None
        live[id(self)] = (self, re.sub(r"\[\d+\]", "", prefix),
                          kind if isinstance(kind, str) else None)  # fmt: skip
        reads.modules.add(sys._getframe(1).f_globals["__name__"])

    def note(self: Any, key: str) -> None:
        entry = live.get(id(self))
        if entry is not None and entry[0] is self:
            reads.keys.add((entry[1], entry[2], key))

    def rec_raw(self: Any, key: str, *args: Any, **kwargs: Any) -> Any:
        note(self, key)
        return raw(self, key, *args, **kwargs)

    def rec_has(self: Any, key: str) -> bool:
        note(self, key)
        return has(self, key)

    monkeypatch.setattr(cls, "__init__", rec_init)
    monkeypatch.setattr(cls, "raw", rec_raw)
    monkeypatch.setattr(cls, "has", rec_has)
    yield reads


def _examples(page: Page) -> list[tuple[int, dict[str, Any]]]:
    return [(line, tomllib.loads(code)) for lang, code, line in page.blocks if lang == "toml"]


def _document(fragment: dict[str, Any]) -> dict[str, Any]:
    if "dt" in fragment:
        return copy.deepcopy(fragment)
    base = dict(load_scenario(FRAGMENT_BASE).raw)
    return {**copy.deepcopy(base), **copy.deepcopy(fragment)}


def _write_table_csv(doc: dict[str, Any], folder: Path) -> None:
    ref = doc.get("reference", {})
    if ref.get("type") != "table":
        return
    t = np.linspace(0.0, float(doc["duration"]), 50)
    rows = ["t,x,y,z,phi,theta,psi"] + [
        f"{x},{0.1 * x},0.0,{20.0 + 0.01 * x},0.0,0.0,{0.001 * x}" for x in t
    ]
    (folder / ref["file"]).write_text("\n".join(rows) + "\n", encoding="utf-8")


def load_example(line: int, fragment: dict[str, Any], folder: Path) -> None:
    """Parse one example of the page as a scenario (ConfigError if it is not valid)."""
    doc = _document(fragment)
    _write_table_csv(doc, folder)
    parse_scenario(doc, name=f"scenarios_md_{line}", base_dir=folder,
                   source=f"docs/scenarios.md:{line}")  # fmt: skip


@pytest.fixture(scope="module")
def page() -> Page:
    return read_page()


@pytest.fixture(scope="module")
def reads(page: Page, tmp_path_factory: pytest.TempPathFactory) -> Reads:
    folder = tmp_path_factory.mktemp("scenarios_md")
    with pytest.MonkeyPatch.context() as mp, recording(mp) as r:
        for name in list_scenarios():
            load_scenario(name)
        for line, fragment in _examples(page):
            load_example(line, fragment, folder)
    return r


def test_every_example_loads(page: Page, tmp_path: Path) -> None:
    examples = _examples(page)
    assert len(examples) >= 10
    for line, fragment in examples:
        load_example(line, fragment, tmp_path)  # raises ConfigError naming the field


def test_python_examples_run(page: Page, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    ns: dict[str, Any] = {"__name__": "__scenarios_md__"}
    blocks = [(code, line) for lang, code, line in page.blocks if lang == "python"]
    assert blocks
    for code, line in blocks:
        exec(compile(code, f"docs/scenarios.md:{line}", "exec"), ns)


def test_every_key_the_parser_reads_is_documented(page: Page, reads: Reads) -> None:
    assert ("controller", None, "Tp") in reads.keys  # the recording works
    assert ("reference", "spiral", "radius") in reads.keys
    missing = sorted(
        (f"[{t}] {k}" if t else f"top level: {k}") + (f' (type = "{kind}")' if kind else "")
        for t, kind, k in reads.keys
        if not page.documents(t, kind, k)
    )
    assert not missing, "keys the parser reads, not in docs/scenarios.md: " + ", ".join(missing)


def _literal_keys(module: str) -> set[str]:
    """String keys passed to ConfigTable readers in ``module``'s source (see the docstring)."""
    src = Path(importlib.import_module(module).__file__ or "").read_text(encoding="utf-8")
    tree = ast.parse(src)

    def is_ct(ann: ast.expr | None) -> bool:
        return ann is not None and "ConfigTable" in ast.unparse(ann)

    helpers = {
        f.name for f in tree.body
        if isinstance(f, ast.FunctionDef) and f.args.args and is_ct(f.args.args[0].annotation)
    }  # fmt: skip
    keys: set[str] = set()
    for fn in ast.walk(tree):
        if not isinstance(fn, ast.FunctionDef):
            continue
        tables = {a.arg for a in fn.args.args if is_ct(a.annotation)}
        for node in ast.walk(fn):
            if (isinstance(node, ast.Assign) and isinstance(node.value, ast.Call)
                    and ast.unparse(node.value.func).endswith("ConfigTable")):
                tables.update(t.id for t in node.targets if isinstance(t, ast.Name))
        for node in ast.walk(fn):
            if not isinstance(node, ast.Call):
                continue
            f = node.func
            arg: ast.expr | None = None
            if (isinstance(f, ast.Attribute) and f.attr in _READERS
                    and isinstance(f.value, ast.Name) and f.value.id in tables and node.args):
                arg = node.args[0]
            elif isinstance(f, ast.Name) and f.id in helpers and len(node.args) >= 2:
                arg = node.args[1]
            if isinstance(arg, ast.Constant) and isinstance(arg.value, str):
                keys.add(arg.value)
    return keys


def test_every_key_in_the_parser_source_is_documented(page: Page, reads: Reads) -> None:
    modules = sorted(m for m in reads.modules if m.startswith("msvctl."))
    assert {
        "msvctl.scenario.scenario", "msvctl.scenario.references", "msvctl.scenario.disturbances"
    } <= set(modules)
    documented = page.all_keys()
    missing = {m: sorted(_literal_keys(m) - documented) for m in modules}
    missing = {m: k for m, k in missing.items() if k}
    assert not missing, f"keys in the parser's source, not in docs/scenarios.md: {missing}"


def test_every_documented_key_is_one_the_parser_reads(page: Page, reads: Reads) -> None:
    """No stale or misspelt rows: each documented key is read by the parser somewhere."""
    read = {k for _, _, k in reads.keys}
    for m in reads.modules:
        read |= _literal_keys(m)
    rows = set().union(*page.keys.values())
    assert not rows - read, f"documented but never read: {sorted(rows - read)}"
    tables = {t for t, _, _ in reads.keys} | {f"{t}.{k}".lstrip(".") for t, _, k in reads.keys}
    assert not page.tables - tables, f"sections of unknown tables: {page.tables - tables}"


def test_every_reference_and_disturbance_type_has_a_section_and_an_example(page: Page) -> None:
    examples = _examples(page)
    for table, types in (("reference", REFERENCE_TYPES), ("disturbance", DISTURBANCE_TYPES)):
        for kind in types:
            assert (table, kind) in page.keys, f'no section for [{table}] type = "{kind}"'
            used = [1 for _, ex in examples
                    for entry in (ex.get(table) if isinstance(ex.get(table), list)
                                  else [ex.get(table, {})])
                    if entry.get("type") == kind]  # fmt: skip
            assert used, f'no example of [{table}] type = "{kind}"'


def test_every_section_has_an_example(page: Page) -> None:
    shown: set[str] = set()

    def walk(node: Mapping[str, Any], prefix: str) -> None:
        for k, v in node.items():
            path = f"{prefix}.{k}" if prefix else k
            for item in (v if isinstance(v, list) else [v]):
                if isinstance(item, Mapping):
                    shown.add(path)
                    walk(item, path)

    for _, ex in _examples(page):
        if "dt" in ex:
            shown.add("")
        walk(ex, "")
    assert not page.tables - shown, f"sections without a TOML example: {page.tables - shown}"


def test_shell_examples_run_on_the_complete_examples(page: Page, tmp_path: Path) -> None:
    """The page's ``msvctl`` commands run on its complete examples, saved as ``<name>.toml``."""
    for _, ex in _examples(page):
        if "dt" in ex:
            (tmp_path / f"{ex['name']}.toml").write_text(
                next(code for lang, code, _ in page.blocks if lang == "toml"
                     and tomllib.loads(code) == ex), encoding="utf-8")  # fmt: skip
    commands = [shlex.split(line, comments=True) for lang, code, _ in page.blocks
                if lang == "sh" for line in code.splitlines() if line.strip()]  # fmt: skip
    assert commands
    for cmd in commands:
        assert cmd[0] == "msvctl", cmd
        proc = subprocess.run([sys.executable, "-m", "msvctl", *cmd[1:]], cwd=tmp_path,
                              capture_output=True, text=True, check=False)  # fmt: skip
        assert proc.returncode == 0, f"{' '.join(cmd)}:\n{proc.stderr[-2000:]}"
        out = tmp_path / cmd[cmd.index("--out") + 1] if "--out" in cmd else None
        assert out is None or any(out.iterdir())
