"""The package's layout: subpackages by responsibility, one import style, no import cycle.

The module graph is read from the sources with :mod:`ast` (nothing is imported), so that
it holds every import a module can execute, not only those a test run happens to reach:

- ``import`` and ``from ... import`` statements anywhere in a module: at module level,
  inside functions and methods, under ``if TYPE_CHECKING:`` and in ``try`` blocks;
- imports written as strings, the form a lazy table or a registry hands to
  :func:`importlib.import_module`: a string constant (not a docstring) that is exactly a
  module of the package, or ``"module:attribute"``;
- the package ``__init__`` a module runs on first import: ``from msvctl.control.nmpc
  import X`` in a module outside ``msvctl.control`` also runs ``msvctl/control/__init__.py``
  first, so it depends on it. The root ``msvctl/__init__.py`` is the exception: Python
  runs it before any module of the package, and it is the public façade (it imports its
  modules, lazily or not); an import *of* a name from the root (``from msvctl import
  __version__``) is an edge like any other.

``from msvctl.x import name`` is an edge to ``msvctl.x.name`` when that is a module, else
to ``msvctl.x``. The compiled cffi extensions (``msvctl._msvctl_d``, ``_msvctl_f``) are
leaves. A cycle in this graph is an order in which some first import finds a module
half-initialised, or a layer that reaches back up; the test prints every cycle it finds.
"""

from __future__ import annotations

import ast
import inspect
import itertools
from collections.abc import Iterator
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SRC = ROOT / "python"
PKG = "msvctl"
#: the cffi extension modules (cmake/python.cmake), built into the installed package
EXTENSIONS = (f"{PKG}._msvctl_d", f"{PKG}._msvctl_f")


def _modules() -> dict[str, Path]:
    """Dotted name -> source file of every module of the package (packages: __init__)."""
    out: dict[str, Path] = {}
    for path in sorted((SRC / PKG).rglob("*.py")):
        parts = list(path.relative_to(SRC).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts.pop()
        out[".".join(parts)] = path
    return out


def _package_of(name: str, path: Path) -> str:
    """The package a module's relative imports start from."""
    return name if path.name == "__init__.py" else name.rpartition(".")[0]


def _docstrings(tree: ast.Module) -> set[int]:
    """ids of the docstring nodes (module, class, function): prose, not imports."""
    out: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Module | ast.ClassDef | ast.FunctionDef | ast.AsyncFunctionDef):
            body = node.body
            if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant):
                out.add(id(body[0].value))
    return out


def _imports(name: str, path: Path, known: set[str]) -> Iterator[tuple[str, int, str]]:
    """(imported module, line, how it was written) for every import of the package."""
    tree = ast.parse(path.read_text("utf-8"), filename=str(path))
    docs = _docstrings(tree)
    package = _package_of(name, path)

    def owner(dotted: str) -> str | None:
        # longest prefix of ``dotted`` that is a module of the package
        parts = dotted.split(".")
        for i in range(len(parts), 0, -1):
            cand = ".".join(parts[:i])
            if cand in known or cand in EXTENSIONS:
                return cand
        return None

    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name == PKG or alias.name.startswith(PKG + "."):
                    target = owner(alias.name)
                    assert target is not None, f"{path}:{node.lineno}: import {alias.name}"
                    yield target, node.lineno, f"import {alias.name}"
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - (node.level - 1)]
                mod = ".".join([*base, *([node.module] if node.module else [])])
            else:
                mod = node.module or ""
            if mod != PKG and not mod.startswith(PKG + "."):
                continue
            text = f"from {'.' * node.level}{node.module or ''} import"
            for alias in node.names:
                sub = f"{mod}.{alias.name}"
                target = sub if (sub in known or sub in EXTENSIONS) else owner(mod)
                assert target is not None, f"{path}:{node.lineno}: {text} {alias.name}"
                yield target, node.lineno, f"{text} {alias.name}"
        elif (
            isinstance(node, ast.Constant)
            and isinstance(node.value, str)
            and id(node) not in docs
        ):
            target = node.value.partition(":")[0]
            if target in known and target != PKG:
                yield target, node.lineno, repr(node.value)


def import_graph() -> dict[str, dict[str, tuple[int, str]]]:
    """module -> {imported module: (line, statement)} over the whole package."""
    mods = _modules()
    known = set(mods)
    graph: dict[str, dict[str, tuple[int, str]]] = {m: {} for m in mods}
    for name, path in mods.items():
        for target, line, text in _imports(name, path, known):
            if target in EXTENSIONS or target == name:
                continue
            graph[name].setdefault(target, (line, text))
            # the __init__ of every package of the target that does not hold the importer
            parts = target.split(".")
            for i in range(2, len(parts)):
                pkg = ".".join(parts[:i])
                if pkg in known and not (name == pkg or name.startswith(pkg + ".")):
                    graph[name].setdefault(pkg, (line, f"{text} (runs {pkg}/__init__)"))
    return graph


def components(graph: dict[str, dict[str, tuple[int, str]]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan): each is a set
    of modules that all reach each other, i.e. one or more cycles."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    comps: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                comps.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return comps


def _shortest_cycle(graph: dict[str, dict[str, tuple[int, str]]], start: str,
                    members: set[str]) -> list[str]:
    """The shortest cycle from ``start`` back to it inside ``members`` (breadth first)."""
    prev: dict[str, str] = {start: start}
    frontier = [start]
    while frontier:
        nxt = []
        for v in frontier:
            for w in sorted(graph[v]):
                if w == start:
                    path = [v]
                    while path[-1] != start:
                        path.append(prev[path[-1]])
                    return [*reversed(path), start]
                if w in members and w not in prev:
                    prev[w] = v
                    nxt.append(w)
        frontier = nxt
    raise AssertionError(f"{start} is in a component but on no cycle")  # pragma: no cover


def find_cycles(graph: dict[str, dict[str, tuple[int, str]]]) -> list[list[str]]:
    """The shortest cycle through each module of each component, duplicates dropped."""
    cycles: list[list[str]] = []
    seen: set[frozenset[str]] = set()
    for comp in components(graph):
        for start in comp:
            cyc = _shortest_cycle(graph, start, set(comp))
            key = frozenset(itertools.pairwise(cyc))
            if key not in seen:
                seen.add(key)
                cycles.append(cyc)
    return cycles


def package_of(module: str) -> str:
    """The subpackage a module belongs to (``msvctl.control.nmpc`` -> ``msvctl.control``);
    a module at the top of the package is its own (``msvctl.errors``)."""
    return ".".join(module.split(".")[:2])


def package_graph(
    graph: dict[str, dict[str, tuple[int, str]]],
) -> dict[str, dict[str, list[str]]]:
    """subpackage -> {subpackage it imports: ["module -> module", ...]}, the module graph
    condensed onto subpackages (the root façade ``msvctl`` left out: it imports its
    modules by design)."""
    out: dict[str, dict[str, list[str]]] = {}
    for a, targets in graph.items():
        if a == PKG:
            continue
        pa = package_of(a)
        out.setdefault(pa, {})
        for b in targets:
            pb = package_of(b)
            if pb != pa and b != PKG:
                out[pa].setdefault(pb, []).append(f"{a} -> {b}")
                out.setdefault(pb, {})
    return out


def levels(graph: dict[str, dict[str, tuple[int, str]]]) -> dict[str, int]:
    """Level of each module: 0 imports no module of the package, else 1 + the highest
    level it imports (defined when the graph has no cycle)."""
    out: dict[str, int] = {}

    def level(v: str) -> int:
        if v not in out:
            out[v] = -1
            out[v] = 1 + max((level(w) for w in graph[v]), default=-1)
        return out[v]

    for v in graph:
        level(v)
    return out


def _describe(graph: dict[str, dict[str, tuple[int, str]]], cycle: list[str]) -> str:
    mods = _modules()
    lines = []
    for a, b in itertools.pairwise(cycle):
        line, text = graph[a][b]
        lines.append(f"  {a} -> {b}   ({mods[a].relative_to(ROOT)}:{line}: {text})")
    return "\n".join(lines)


def test_graph_sees_every_kind_of_import(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    # The reader itself, on a small package with each kind of import and one cycle of
    # each: a function-level import, a TYPE_CHECKING import, a string registry and a
    # package __init__ that re-exports. A reader that missed any kind would miss its cycle.
    pkg = tmp_path / PKG
    (pkg / "sub").mkdir(parents=True)
    (pkg / "__init__.py").write_text("from msvctl import sub\n")
    (pkg / "sub" / "__init__.py").write_text("from msvctl.sub.a import f\n")
    (pkg / "sub" / "a.py").write_text('"""msvctl.c"""\ndef f():\n    from . import b\n')
    (pkg / "sub" / "b.py").write_text(
        "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from msvctl.sub.a import f\n"
    )
    (pkg / "c.py").write_text('REG = {"k": "msvctl.d:make"}\n')
    (pkg / "d.py").write_text("def make():\n    import msvctl.c\n")
    (pkg / "e.py").write_text("from msvctl.sub.b import x\n")  # runs sub/__init__
    monkeypatch.setattr(f"{__name__}.SRC", tmp_path)
    g = import_graph()
    assert g["msvctl.sub.a"] == {"msvctl.sub.b": (3, "from . import b")}
    assert set(g["msvctl.e"]) == {"msvctl.sub.b", "msvctl.sub"}
    assert set(g["msvctl.sub.b"]) == {"msvctl.sub.a"}  # sub/__init__ already running
    cycles = {tuple(c) for c in find_cycles(g)}
    assert cycles == {
        ("msvctl.c", "msvctl.d", "msvctl.c"),
        ("msvctl.sub.a", "msvctl.sub.b", "msvctl.sub.a"),
    }


def test_no_import_cycle() -> None:
    graph = import_graph()
    cycles = find_cycles(graph)
    report = "\n\n".join(" -> ".join(c) + "\n" + _describe(graph, c) for c in cycles)
    assert not cycles, f"{len(cycles)} import cycle(s) in {PKG}:\n{report}"


def test_package_graph_sees_a_two_way_dependence() -> None:
    # the condensation itself: a.x -> b.y and b.z -> a.w is one cycle a <-> b, whatever
    # the modules; a module of the top and the root façade are handled as documented
    g: dict[str, dict[str, tuple[int, str]]] = {
        PKG: {f"{PKG}.a.x": (1, "")},
        f"{PKG}.a.x": {f"{PKG}.b.y": (1, ""), f"{PKG}.errors": (2, "")},
        f"{PKG}.b.y": {}, f"{PKG}.b.z": {f"{PKG}.a.w": (1, "")}, f"{PKG}.a.w": {},
        f"{PKG}.errors": {},
    }  # fmt: skip
    pg = package_graph(g)
    assert pg[f"{PKG}.a"] == {f"{PKG}.b": [f"{PKG}.a.x -> {PKG}.b.y"],
                              f"{PKG}.errors": [f"{PKG}.a.x -> {PKG}.errors"]}  # fmt: skip
    assert PKG not in pg
    cond = {k: {t: (0, "") for t in v} for k, v in pg.items()}
    assert components(cond) == [[f"{PKG}.a", f"{PKG}.b"]]


def test_subpackages_depend_one_way() -> None:
    # No module cycle is not enough: control.factory -> scenario.scenario and
    # scenario.scenario -> control.allocation make no module cycle, yet neither package can
    # be understood, tested or moved without the other. Condensed onto subpackages (every
    # import counted, as above), the graph must have no cycle either.
    pg = package_graph(import_graph())
    cond = {k: {t: (0, "") for t in v} for k, v in pg.items()}
    comps = components(cond)
    report = []
    for comp in comps:
        members = set(comp)
        for a in comp:
            for b, edges in sorted(pg[a].items()):
                if b in members:
                    report.append(f"  {a} -> {b}: " + "; ".join(edges[:3]))
    assert not comps, "subpackages that depend on each other:\n" + "\n".join(report)


def test_subpackages_by_responsibility() -> None:
    subpackages = sorted(
        p.name for p in (SRC / PKG).iterdir() if (p / "__init__.py").is_file()
    )
    assert len(subpackages) >= 4, subpackages
    # every module but the shared bottom (errors, config, cffi binding, version,
    # progress) and the entry points lives in a subpackage
    top = sorted(p.stem for p in (SRC / PKG).glob("*.py"))
    assert top == [
        "__init__", "__main__", "_config", "_core", "_progress", "_version", "errors",
    ], top


def test_one_import_style() -> None:
    # absolute imports everywhere (``from msvctl.sim.loop import simulate``): a module's
    # imports read the same wherever it sits, and moving it changes no import inside it
    relative = []
    for path in _modules().values():
        for node in ast.walk(ast.parse(path.read_text("utf-8"))):
            if isinstance(node, ast.ImportFrom) and node.level:
                relative.append(f"{path.relative_to(ROOT)}:{node.lineno}")
    assert not relative, "relative imports: " + ", ".join(relative)


def test_levels_are_layers() -> None:
    # the bottom is the bottom: errors imports nothing of the package, and no subpackage
    # module is imported by the modules the whole package stands on
    lv = levels(import_graph())
    assert lv[f"{PKG}.errors"] == 0
    for bottom in ("_core", "_config", "_version", "_progress"):
        assert lv[f"{PKG}.{bottom}"] <= 2, (bottom, lv[f"{PKG}.{bottom}"])
    assert max(lv.values()) == lv[f"{PKG}.__main__"], sorted(lv.items(), key=lambda kv: kv[1])


def test_public_api_is_in_dir() -> None:
    import msvctl

    names = dir(msvctl)
    for name in msvctl.__all__:
        assert name in names, name
        assert getattr(msvctl, name) is not None, name
    # the lazy names resolve to the objects of their modules
    from msvctl.scenario.scenario import load_scenario
    from msvctl.sim.loop import load_run, simulate
    from msvctl.studies.campaign import campaign

    assert msvctl.simulate is simulate
    assert msvctl.load_scenario is load_scenario
    assert msvctl.load_run is load_run
    assert msvctl.campaign is campaign
    assert "Scenario" in names and "SimResult" in names
    # msvctl.model: the rigid-body model's functions, as before the subpackages
    assert callable(msvctl.model.mass_matrix) and callable(msvctl.model.thruster_matrix)


def test_controller_protocol_is_shared() -> None:
    # One interface, msvctl.control.interface.ControllerLike: the C controller, the NMPC
    # peer, the PIL proxy and the bench's timing proxy all have its methods with its
    # parameters, and the closed loop takes it as the type of what it drives.
    from msvctl.control.controller import Controller
    from msvctl.control.interface import ControllerLike
    from msvctl.control.nmpc import NmpcController
    from msvctl.sim import loop
    from msvctl.studies.bench import _Timed
    from msvctl.target.pil import PilController

    methods = ("step", "set_faults", "lost", "report_applied")
    for cls in (Controller, NmpcController, PilController, _Timed):
        assert issubclass(cls, ControllerLike), cls
        for m in methods:
            want = list(inspect.signature(getattr(ControllerLike, m)).parameters)
            got = list(inspect.signature(getattr(cls, m)).parameters)
            assert got == want, (cls.__name__, m, got, want)
    hints = inspect.get_annotations(loop._Run, eval_str=False)
    assert "ControllerLike" in str(hints["ctrl"]), hints["ctrl"]
