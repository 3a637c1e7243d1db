#!/usr/bin/env python3
"""MISRA C:2012 check of the msvctl library with cppcheck's misra addon (docs/misra.md).

Runs ``cppcheck --addon=misra --std=c99`` over the library's translation units
(``c_src/*.c``; ``c_src/alloc.c`` includes ``c_src/alloc/*.inc``) with ``-I include -I
c_src``, once for the double build (``-UMSV_USE_FLOAT``) and once for the float build
(``-DMSV_USE_FLOAT``), each on one preprocessor configuration (``--max-configs=1``: the
configuration the compiler sees, apart from the ``__GNUC__`` attribute macros). Every
``misra-c2012-N.M`` finding (file, line, rule) is classified as mandatory, required or
advisory with the table :data:`RULES` below (MISRA C:2012 with Amendments 1 and 2: the
rules the addon of cppcheck 2.x checks; numbers and categories only, the descriptions are
our own short summaries, not the standard's text) and compared with the deviation record
(the table of docs/misra.md whose columns are Rule, Category, Scope, Reason).

Exit status:

- 0: no mandatory or required finding outside a deviation that is allowed for it, and
  every advisory finding covered by a deviation whose scope includes its file (or its
  function);
- 1: otherwise (or the deviation record is invalid: a mandatory rule deviated, a category
  that is not the rule's, an empty reason); each uncovered finding is printed as
  ``file:line: rule (category)``, then a table of counts per rule and category;
- 2: cppcheck or its misra addon is missing, or cppcheck could not analyse a file.

A scope is a comma-separated list of files (``fnmatch`` patterns relative to the
repository root, ``*`` matches ``/`` too) or ``file:function`` (the function's lines from
its name to its closing brace, taken from cppcheck's dump). Messages of cppcheck's own
checkers (e.g. ``uninitvar``) are listed as notes, not classified: tests/test_hardening.py
checks them.

Usage: python tools/misra.py [--cppcheck PATH] [--precision {double,float,both}]
       [--record docs/misra.md] [--markdown OUT.md] [--json OUT.json] [--update-record]
       [--rule-texts FILE] [--root DIR]. ``--update-record`` rewrites the record's generated
       section "Open required-rule findings" (between its two markers). tests/test_misra.py runs it.
"""

from __future__ import annotations

import argparse
import fnmatch
import json
import re
import shutil
import subprocess
import sys
import tempfile
import xml.etree.ElementTree as ET
from collections import Counter, defaultdict
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_RECORD = Path("docs/misra.md")
TIMEOUT_S = 1800

MANDATORY = "mandatory"
REQUIRED = "required"
ADVISORY = "advisory"
UNKNOWN = "unknown"  # a rule id the table does not know: handled as required

# The two builds of the library (CMake option MSVCTL_FLOAT defines MSV_USE_FLOAT).
PRECISIONS: dict[str, str] = {"double": "-UMSV_USE_FLOAT", "float": "-DMSV_USE_FLOAT"}

# cppcheck messages that say a file was not (fully) analysed: the findings are incomplete.
ANALYSIS_FAILURES = frozenset({
    "syntaxError", "internalError", "internalAstError", "cppcheckError",
    "preprocessorErrorDirective", "unknownMacro", "misra-config",
})  # fmt: skip
# cppcheck notes about the run itself, not about the code.
IGNORED_NOTES = frozenset({"toomanyconfigs", "missingInclude", "missingIncludeSystem",
                           "checkersReport", "unmatchedSuppression"})  # fmt: skip

# MISRA C:2012 rules (with Amendment 1, 2016, and Amendment 2, 2020): category and a short
# summary in our own words. Amendment 3 and later rules (1.5, 6.3, 7.5, ...) are not checked
# by cppcheck 2.10's addon and not listed.
RULES: dict[str, tuple[str, str]] = {
    "1.1": (REQUIRED, "standard C syntax and constraints, within translation limits"),
    "1.2": (ADVISORY, "no language extensions"),
    "1.3": (REQUIRED, "no undefined or critical unspecified behaviour"),
    "1.4": (REQUIRED, "no emergent (C11) language features"),
    "2.1": (REQUIRED, "no unreachable code"),
    "2.2": (REQUIRED, "no dead code (operations whose removal changes nothing)"),
    "2.3": (ADVISORY, "no unused type declarations"),
    "2.4": (ADVISORY, "no unused tag declarations"),
    "2.5": (ADVISORY, "no unused macro definitions"),
    "2.6": (ADVISORY, "no unused labels"),
    "2.7": (ADVISORY, "no unused function parameters"),
    "3.1": (REQUIRED, "no comment openers inside comments"),
    "3.2": (REQUIRED, "no line splicing in // comments"),
    "4.1": (REQUIRED, "octal and hexadecimal escapes terminated"),
    "4.2": (ADVISORY, "no trigraphs"),
    "5.1": (REQUIRED, "external identifiers distinct"),
    "5.2": (REQUIRED, "identifiers in one scope and name space distinct"),
    "5.3": (REQUIRED, "an inner identifier does not hide an outer one"),
    "5.4": (REQUIRED, "macro identifiers distinct"),
    "5.5": (REQUIRED, "identifiers distinct from macro names"),
    "5.6": (REQUIRED, "typedef names unique"),
    "5.7": (REQUIRED, "tag names unique"),
    "5.8": (REQUIRED, "identifiers with external linkage unique"),
    "5.9": (ADVISORY, "identifiers with internal linkage unique"),
    "6.1": (REQUIRED, "bit-fields only of allowed types"),
    "6.2": (REQUIRED, "no single-bit signed bit-fields"),
    "7.1": (REQUIRED, "no octal constants"),
    "7.2": (REQUIRED, "u suffix on constants of unsigned type"),
    "7.3": (REQUIRED, "no lowercase l in literal suffixes"),
    "7.4": (REQUIRED, "string literals only to pointers to const char"),
    "8.1": (REQUIRED, "types stated explicitly"),
    "8.2": (REQUIRED, "prototypes with named parameters"),
    "8.3": (REQUIRED, "declarations of one entity use the same names and qualifiers"),
    "8.4": (REQUIRED, "a declaration visible where an external object or function is defined"),
    "8.5": (REQUIRED, "an external declaration in one file only"),
    "8.6": (REQUIRED, "one external definition per external identifier"),
    "8.7": (ADVISORY, "no external linkage for what only one translation unit uses"),
    "8.8": (REQUIRED, "static in every declaration of an internal-linkage entity"),
    "8.9": (ADVISORY, "objects used by one function defined at block scope"),
    "8.10": (REQUIRED, "inline functions declared static"),
    "8.11": (ADVISORY, "external arrays declared with an explicit size"),
    "8.12": (REQUIRED, "implicit enumerator values unique"),
    "8.13": (ADVISORY, "pointers to const where possible"),
    "8.14": (REQUIRED, "no restrict qualifier"),
    "9.1": (MANDATORY, "no read of an automatic object before it is set"),
    "9.2": (REQUIRED, "aggregate initialisers in braces"),
    "9.3": (REQUIRED, "no partially initialised arrays"),
    "9.4": (REQUIRED, "no element initialised twice"),
    "9.5": (REQUIRED, "explicit size for arrays with designated initialisers"),
    "10.1": (REQUIRED, "operands of an appropriate essential type"),
    "10.2": (REQUIRED, "character types used appropriately in + and -"),
    "10.3": (REQUIRED, "no assignment to a narrower or different essential type"),
    "10.4": (REQUIRED, "arithmetic operands of one essential type category"),
    "10.5": (ADVISORY, "no cast to an inappropriate essential type"),
    "10.6": (REQUIRED, "no composite expression assigned to a wider type"),
    "10.7": (REQUIRED, "no wider operand against a composite expression"),
    "10.8": (REQUIRED, "no composite expression cast to another category or a wider type"),
    "11.1": (REQUIRED, "no conversions of function pointers"),
    "11.2": (REQUIRED, "no conversions of pointers to incomplete types"),
    "11.3": (REQUIRED, "no casts between pointers to different object types"),
    "11.4": (ADVISORY, "no conversions between object pointers and integers"),
    "11.5": (ADVISORY, "no conversions from void pointers to object pointers"),
    "11.6": (REQUIRED, "no casts between void pointers and arithmetic types"),
    "11.7": (REQUIRED, "no casts between object pointers and non-integer arithmetic types"),
    "11.8": (REQUIRED, "no cast that removes const or volatile"),
    "11.9": (REQUIRED, "NULL as the only integer null pointer constant"),
    "12.1": (ADVISORY, "operator precedence made explicit with parentheses"),
    "12.2": (REQUIRED, "shift counts within the width of the left operand"),
    "12.3": (ADVISORY, "no comma operator"),
    "12.4": (ADVISORY, "no unsigned wrap-around in constant expressions"),
    "12.5": (MANDATORY, "no sizeof of an array parameter"),
    "13.1": (REQUIRED, "no persistent side effects in initialiser lists"),
    "13.2": (REQUIRED, "same result under every evaluation order"),
    "13.3": (ADVISORY, "++ and -- without other side effects in the full expression"),
    "13.4": (ADVISORY, "result of an assignment not used"),
    "13.5": (REQUIRED, "no persistent side effects in the right operand of && and ||"),
    "13.6": (MANDATORY, "no side effects in the operand of sizeof"),
    "14.1": (REQUIRED, "no floating loop counters"),
    "14.2": (REQUIRED, "well-formed for loops"),
    "14.3": (REQUIRED, "no invariant controlling expressions"),
    "14.4": (REQUIRED, "controlling expressions essentially Boolean"),
    "15.1": (ADVISORY, "no goto"),
    "15.2": (REQUIRED, "goto only forward within the function"),
    "15.3": (REQUIRED, "goto only to a label in the same or an enclosing block"),
    "15.4": (ADVISORY, "at most one break or goto out of a loop"),
    "15.5": (ADVISORY, "one point of exit at the end of a function"),
    "15.6": (REQUIRED, "compound statements as loop and selection bodies"),
    "15.7": (REQUIRED, "if ... else if chains end with else"),
    "16.1": (REQUIRED, "well-formed switch statements"),
    "16.2": (REQUIRED, "switch labels only directly in the switch body"),
    "16.3": (REQUIRED, "every switch clause ends with an unconditional break"),
    "16.4": (REQUIRED, "every switch has a default label"),
    "16.5": (REQUIRED, "default label first or last"),
    "16.6": (REQUIRED, "at least two switch clauses"),
    "16.7": (REQUIRED, "switch expression not essentially Boolean"),
    "17.1": (REQUIRED, "no <stdarg.h>"),
    "17.2": (REQUIRED, "no recursion"),
    "17.3": (MANDATORY, "no implicit function declarations"),
    "17.4": (MANDATORY, "every path of a non-void function returns a value"),
    "17.5": (ADVISORY, "array arguments with enough elements"),
    "17.6": (MANDATORY, "no static in array parameter brackets"),
    "17.7": (REQUIRED, "return values of non-void functions used"),
    "17.8": (ADVISORY, "function parameters not modified"),
    "18.1": (REQUIRED, "pointer arithmetic stays within the array"),
    "18.2": (REQUIRED, "pointer subtraction only within one array"),
    "18.3": (REQUIRED, "relational pointer comparison only within one object"),
    "18.4": (ADVISORY, "no +, -, += or -= on pointers"),
    "18.5": (ADVISORY, "at most two levels of pointer nesting"),
    "18.6": (REQUIRED, "no address of an automatic object outliving it"),
    "18.7": (REQUIRED, "no flexible array members"),
    "18.8": (REQUIRED, "no variable-length arrays"),
    "19.1": (MANDATORY, "no assignment or copy between overlapping objects"),
    "19.2": (ADVISORY, "no union"),
    "20.1": (ADVISORY, "#include only after preprocessor directives or comments"),
    "20.2": (REQUIRED, "no quote, backslash or comment characters in header names"),
    "20.3": (REQUIRED, "#include followed by <file> or \"file\""),
    "20.4": (REQUIRED, "no macro named like a keyword"),
    "20.5": (ADVISORY, "no #undef"),
    "20.6": (REQUIRED, "no directive-like tokens in macro arguments"),
    "20.7": (REQUIRED, "macro parameters parenthesised in expansions"),
    "20.8": (REQUIRED, "#if and #elif conditions evaluate to 0 or 1"),
    "20.9": (REQUIRED, "identifiers in #if and #elif defined before use"),
    "20.10": (ADVISORY, "no # or ## operators"),
    "20.11": (REQUIRED, "no ## right after a # parameter"),
    "20.12": (REQUIRED, "a # or ## parameter not also macro-replaced"),
    "20.13": (REQUIRED, "lines starting with # are valid directives"),
    "20.14": (REQUIRED, "#else, #elif, #endif in the file of their #if"),
    "21.1": (REQUIRED, "no #define or #undef of reserved names"),
    "21.2": (REQUIRED, "no declaration of reserved names"),
    "21.3": (REQUIRED, "no malloc, calloc, realloc, free"),
    "21.4": (REQUIRED, "no <setjmp.h>"),
    "21.5": (REQUIRED, "no <signal.h>"),
    "21.6": (REQUIRED, "no standard input/output functions"),
    "21.7": (REQUIRED, "no atof, atoi, atol, atoll"),
    "21.8": (REQUIRED, "no library termination functions"),
    "21.9": (REQUIRED, "no bsearch or qsort"),
    "21.10": (REQUIRED, "no time and date functions"),
    "21.11": (REQUIRED, "no <tgmath.h>"),
    "21.12": (ADVISORY, "no floating-point exception features of <fenv.h>"),
    "21.13": (MANDATORY, "<ctype.h> arguments representable as unsigned char or EOF"),
    "21.14": (REQUIRED, "no memcmp of null-terminated strings"),
    "21.15": (REQUIRED, "memcpy, memmove, memcmp on compatible pointer types"),
    "21.16": (REQUIRED, "memcmp only on pointer, integer, Boolean or enum data"),
    "21.17": (MANDATORY, "<string.h> functions stay within their objects"),
    "21.18": (MANDATORY, "size arguments of <string.h> functions valid"),
    "21.19": (MANDATORY, "pointers from localeconv, getenv, ... used as const only"),
    "21.20": (MANDATORY, "pointers from getenv, strerror, ... not used after the next call"),
    "21.21": (REQUIRED, "no system()"),
    "22.1": (REQUIRED, "dynamically obtained resources released"),
    "22.2": (MANDATORY, "only allocated memory freed"),
    "22.3": (REQUIRED, "a file not open for reading and writing on two streams"),
    "22.4": (MANDATORY, "no write to a read-only stream"),
    "22.5": (MANDATORY, "no dereference of a FILE pointer"),
    "22.6": (MANDATORY, "no use of a FILE pointer after fclose"),
    "22.7": (REQUIRED, "EOF compared only with unmodified library results"),
    "22.8": (REQUIRED, "errno zeroed before an errno-setting call"),
    "22.9": (REQUIRED, "errno tested after an errno-setting call"),
    "22.10": (REQUIRED, "errno tested only right after an errno-setting call"),
}


def rule_key(rule: str) -> tuple[int, int]:
    """Sort key of a rule number "N.M" (numeric, so that 10.1 follows 9.5)."""
    a, _, b = rule.partition(".")
    return (int(a) if a.isdigit() else 999, int(b) if b.isdigit() else 999)


def category_of(rule: str) -> str:
    """The MISRA category of ``rule`` (UNKNOWN when the table does not list it)."""
    return RULES[rule][0] if rule in RULES else UNKNOWN


class ToolMissing(Exception):
    """cppcheck or its misra addon cannot be run (exit status 2)."""


class AnalysisFailed(Exception):
    """cppcheck ran but could not analyse every file (exit status 2)."""


@dataclass
class Finding:
    """One misra finding at one place (merged over the precisions that report it)."""

    file: str
    line: int
    column: int
    rule: str
    precisions: set[str] = field(default_factory=set)
    function: str | None = None
    covered_by: int | None = None  # index of the deviation row, None when uncovered

    @property
    def category(self) -> str:
        """The rule's MISRA category."""
        return category_of(self.rule)


@dataclass
class Deviation:
    """One row of the deviation record."""

    row: int  # 1-based position in the record's table(s)
    rule: str
    category: str
    scope: list[str]
    reason: str
    line: int  # line of the row in the record file

    def matches(self, f: Finding) -> bool:
        """True when ``f`` is of this row's rule and inside one of its scope entries."""
        if f.rule != self.rule:
            return False
        for entry in self.scope:
            path, sep, func = entry.rpartition(":") if ":" in entry else (entry, "", "")
            if not fnmatch.fnmatchcase(f.file, path):
                continue
            if not sep or (f.function is not None and fnmatch.fnmatchcase(f.function, func)):
                return True
        return False


@dataclass
class Other:
    """A message of cppcheck's own checkers (not classified)."""

    id: str
    severity: str
    file: str
    line: int
    message: str
    precision: str


@dataclass
class RunResult:
    """What one cppcheck run (one precision) produced."""

    precision: str
    command: list[str]
    findings: list[tuple[str, int, int, str, str | None]]  # file, line, column, rule, function
    others: list[Other]


# ---------------------------------------------------------------------------------------
# running cppcheck
# ---------------------------------------------------------------------------------------


def find_cppcheck(name: str) -> str:
    """The full path of the cppcheck executable ``name``; ToolMissing when absent."""
    path = shutil.which(name)
    if path is None:
        raise ToolMissing(f"cppcheck not found ({name!r}): install it (Debian: apt-get "
                          "install cppcheck) or pass --cppcheck PATH")  # fmt: skip
    return path


def cppcheck_version(cppcheck: str) -> str:
    """``cppcheck --version`` without the program name, e.g. "2.10"."""
    proc = subprocess.run([cppcheck, "--version"], capture_output=True, text=True,
                          timeout=60, check=False)  # fmt: skip
    if proc.returncode != 0:
        raise ToolMissing(f"{cppcheck} --version failed: {proc.stderr.strip()}")
    return proc.stdout.strip().removeprefix("Cppcheck").strip()


def addon_args(tmp: Path, rule_texts: Path | None) -> list[str]:
    """The --addon option: the bare addon, or a JSON config that passes the rule texts."""
    if rule_texts is None:
        return ["--addon=misra"]
    cfg = tmp / "misra.json"
    cfg.write_text(json.dumps({"script": "misra.py",
                               "args": [f"--rule-texts={rule_texts.resolve()}"]}))  # fmt: skip
    return [f"--addon={cfg}"]


def probe_addon(cppcheck: str, rule_texts: Path | None) -> None:
    """Run the addon on a tiny file with two known findings; ToolMissing when it reports
    none (cppcheck prints "Did not find addon" and still exits 0 when it is missing)."""
    with tempfile.TemporaryDirectory(prefix="misra-probe-") as d:
        tmp = Path(d)
        src = tmp / "probe.c"
        src.write_text("int probe(int x);\nint probe(int x)\n{\n    if (x) {\n"
                       "        return 1;\n    }\n    return 0;\n}\n")  # fmt: skip
        (tmp / "build").mkdir()
        proc = subprocess.run(
            [cppcheck, *addon_args(tmp, rule_texts), "--std=c99", "--quiet",
             f"--cppcheck-build-dir={tmp / 'build'}", "--template={id}", str(src)],
            capture_output=True, text=True, timeout=300, check=False,
        )  # fmt: skip
    out = proc.stdout + proc.stderr
    if "misra-c2012-" not in out:
        raise ToolMissing("cppcheck's misra addon did not run (Debian: the cppcheck package "
                          "ships it in /usr/lib/x86_64-linux-gnu/cppcheck/addons/misra.py; it "
                          f"needs python3): {out.strip()[-800:]}")  # fmt: skip


def library_sources(root: Path) -> list[str]:
    """The library's translation units, relative to ``root`` (c_src/*.c, not ground/)."""
    return sorted(p.relative_to(root).as_posix() for p in (root / "c_src").glob("*.c"))


def rel(root: Path, path: str) -> str:
    """``path`` as cppcheck printed it, relative to ``root`` in POSIX form."""
    p = Path(path)
    if p.is_absolute():
        try:
            p = p.resolve().relative_to(root.resolve())
        except ValueError:
            return p.as_posix()
    return Path(*[s for s in p.parts if s != "."]).as_posix()


class FunctionIndex:
    """Line ranges of the function definitions in a set of cppcheck dump files."""

    def __init__(self) -> None:
        self._ranges: dict[str, list[tuple[int, int, str]]] = defaultdict(list)

    def add_dump(self, dump: Path, root: Path) -> None:
        """Read the function scopes of one dump file (every configuration in it)."""
        tokens: dict[str, tuple[str, int]] = {}
        scopes: list[tuple[str, str, str, str]] = []  # name, bodyStart, bodyEnd, function id
        functions: dict[str, str] = {}  # function id -> name token id
        for _, el in ET.iterparse(dump, events=("end",)):
            tag = el.tag
            if tag == "token":
                tokens[el.get("id", "")] = (el.get("file", ""), int(el.get("linenr", "0")))
            elif tag == "scope" and el.get("type") == "Function":
                scopes.append((el.get("className", ""), el.get("bodyStart", ""),
                               el.get("bodyEnd", ""), el.get("function", "")))  # fmt: skip
            elif tag == "function":
                functions[el.get("id", "")] = el.get("token", "")
            if tag != "dump":  # keep the tree small; children are read as they end
                el.clear()
        seen: set[tuple[str, int, int, str]] = set()
        for name, start, end, fid in scopes:
            if start not in tokens or end not in tokens:
                continue
            file, first = tokens[start]
            name_tok = tokens.get(functions.get(fid, ""))
            if name_tok is not None and name_tok[0] == file:
                first = min(first, name_tok[1])
            key = (rel(root, file), first, tokens[end][1], name)
            if key not in seen:
                seen.add(key)
                self._ranges[key[0]].append((key[1], key[2], name))

    def function_at(self, file: str, line: int) -> str | None:
        """The innermost function whose definition spans ``file:line``."""
        best: tuple[int, str] | None = None
        for first, last, name in self._ranges.get(file, []):
            if first <= line <= last and (best is None or last - first < best[0]):
                best = (last - first, name)
        return None if best is None else best[1]


def run_precision(
    cppcheck: str, root: Path, precision: str, rule_texts: Path | None
) -> RunResult:
    """One cppcheck run over the library for ``precision``; its misra findings and notes."""
    with tempfile.TemporaryDirectory(prefix=f"misra-{precision}-") as d:
        tmp = Path(d)
        build = tmp / "build"
        build.mkdir()
        # the build dir keeps the dump files out of the source tree (and lets us read them)
        cmd = [cppcheck, *addon_args(tmp, rule_texts), "--std=c99", "--language=c",
               "-I", "include", "-I", "c_src", PRECISIONS[precision], "--max-configs=1",
               "--quiet", "--xml", f"--cppcheck-build-dir={build}",
               *library_sources(root)]  # fmt: skip
        proc = subprocess.run(cmd, capture_output=True, text=True, cwd=root,
                              timeout=TIMEOUT_S, check=False)  # fmt: skip
        if "Did not find addon" in proc.stdout + proc.stderr:
            raise ToolMissing(f"cppcheck's misra addon is missing: {proc.stdout.strip()}")
        xml_start = proc.stderr.find("<?xml")
        if proc.returncode != 0 or xml_start < 0:
            raise AnalysisFailed(f"cppcheck exited {proc.returncode}:\n{proc.stdout[-2000:]}"
                                 f"\n{proc.stderr[-2000:]}")  # fmt: skip
        funcs = FunctionIndex()
        for dump in sorted(build.glob("*.dump")):
            funcs.add_dump(dump, root)
        found: list[tuple[str, int, int, str, str | None]] = []
        others: list[Other] = []
        failures: list[str] = []
        for err in ET.fromstring(proc.stderr[xml_start:]).iter("error"):
            eid = err.get("id", "")
            loc = err.find("location")
            file = rel(root, loc.get("file", "")) if loc is not None else ""
            line = int(loc.get("line", "0")) if loc is not None else 0
            col = int(loc.get("column", "0")) if loc is not None else 0
            if eid.startswith("misra-c2012-"):
                rule = eid.removeprefix("misra-c2012-")
                found.append((file, line, col, rule, funcs.function_at(file, line)))
            elif eid in ANALYSIS_FAILURES:
                failures.append(f"{file}:{line}: {eid}: {err.get('msg', '')}")
            elif eid not in IGNORED_NOTES:
                others.append(Other(eid, err.get("severity", ""), file, line,
                                    err.get("msg", ""), precision))  # fmt: skip
        if failures:
            raise AnalysisFailed(f"cppcheck could not analyse the {precision} build:\n"
                                 + "\n".join(failures))  # fmt: skip
    shown = [c if not c.startswith("--cppcheck-build-dir=") else "--cppcheck-build-dir=TMP"
             for c in cmd]  # fmt: skip
    shown[0] = Path(cppcheck).name
    return RunResult(precision, shown, found, others)


def merge(runs: list[RunResult]) -> list[Finding]:
    """The findings of all runs, one per (file, line, column, rule), sorted."""
    merged: dict[tuple[str, int, int, str], Finding] = {}
    for run in runs:
        for file, line, col, rule, func in run.findings:
            key = (file, line, col, rule)
            f = merged.setdefault(key, Finding(file, line, col, rule, function=func))
            f.precisions.add(run.precision)
            if f.function is None:
                f.function = func
    return sorted(merged.values(), key=lambda f: (f.file, f.line, f.column, rule_key(f.rule)))


# ---------------------------------------------------------------------------------------
# the deviation record
# ---------------------------------------------------------------------------------------

_COLUMNS = ("rule", "category", "scope", "reason")
# the generated section of the record (--update-record)
OPEN_BEGIN = "<!-- misra.py --update-record: begin -->"
OPEN_END = "<!-- misra.py --update-record: end -->"


def _cells(line: str) -> list[str]:
    """The cells of one markdown table row (outer pipes stripped, \\| kept)."""
    body = line.strip()
    body = body[1:] if body.startswith("|") else body
    body = body[:-1] if body.endswith("|") and not body.endswith("\\|") else body
    return [c.strip().replace("\\|", "|") for c in re.split(r"(?<!\\)\|", body)]


def parse_record(text: str) -> tuple[list[Deviation], list[str]]:
    """The deviation rows of every markdown table whose header names the columns Rule,
    Category, Scope and Reason, and the problems found in them."""
    rows: list[Deviation] = []
    problems: list[str] = []
    lines = text.splitlines()
    i = 0
    while i < len(lines):
        if not lines[i].lstrip().startswith("|"):
            i += 1
            continue
        header = [c.lower() for c in _cells(lines[i])]
        start = i
        i += 1
        while i < len(lines) and lines[i].lstrip().startswith("|"):
            i += 1
        if not all(c in header for c in _COLUMNS):
            continue
        col = {c: header.index(c) for c in _COLUMNS}
        for n in range(start + 2, i):  # header, separator, rows
            cells = _cells(lines[n])
            if len(cells) < len(header):
                problems.append(f"line {n + 1}: {len(cells)} cells, expected {len(header)}")
                continue
            m = re.search(r"(\d+)\.(\d+)", cells[col["rule"]])
            if m is None:
                problems.append(f"line {n + 1}: no rule number in {cells[col['rule']]!r}")
                continue
            rule = f"{int(m.group(1))}.{int(m.group(2))}"
            scope = [s.strip().strip("`").strip()
                     for s in re.split(r",|;|<br\s*/?>", cells[col["scope"]])]  # fmt: skip
            rows.append(Deviation(len(rows) + 1, rule, cells[col["category"]].strip().lower(),
                                  [s for s in scope if s], cells[col["reason"]].strip(),
                                  n + 1))  # fmt: skip
    for d in rows:
        where = f"line {d.line} (rule {d.rule})"
        cat = category_of(d.rule)
        if cat == UNKNOWN:
            problems.append(f"{where}: rule {d.rule} is not a MISRA C:2012 rule of the table")
        elif d.category != cat:
            problems.append(f"{where}: category {d.category!r}, the rule is {cat}")
        if cat == MANDATORY:
            problems.append(f"{where}: a mandatory rule cannot be deviated")
        if not d.scope:
            problems.append(f"{where}: empty scope")
        if len(d.reason) < 20:
            problems.append(f"{where}: no written reason")
    return rows, problems


def apply_deviations(findings: list[Finding], rows: list[Deviation]) -> None:
    """Mark each finding with the first deviation row (of a rule that may be deviated)
    that covers it."""
    allowed = [d for d in rows if category_of(d.rule) in (REQUIRED, ADVISORY)]
    for f in findings:
        f.covered_by = next((d.row for d in allowed if d.matches(f)), None)


# ---------------------------------------------------------------------------------------
# reports
# ---------------------------------------------------------------------------------------


def per_rule(findings: list[Finding]) -> list[dict[str, object]]:
    """Counts per rule: category, per precision, covered, uncovered."""
    by: dict[str, list[Finding]] = defaultdict(list)
    for f in findings:
        by[f.rule].append(f)
    out: list[dict[str, object]] = []
    for rule in sorted(by, key=rule_key):
        fs = by[rule]
        out.append({
            "rule": rule, "category": category_of(rule),
            "summary": RULES.get(rule, ("", "?"))[1],
            **{p: sum(p in f.precisions for f in fs) for p in PRECISIONS},
            "total": len(fs),
            "covered": sum(f.covered_by is not None for f in fs),
            "uncovered": sum(f.covered_by is None for f in fs),
        })  # fmt: skip
    return out


def per_category(findings: list[Finding]) -> dict[str, dict[str, int]]:
    """Counts per category: per precision, total, uncovered."""
    out: dict[str, dict[str, int]] = {}
    for cat in (MANDATORY, REQUIRED, ADVISORY, UNKNOWN):
        fs = [f for f in findings if f.category == cat]
        if fs or cat != UNKNOWN:
            out[cat] = {**{p: sum(p in f.precisions for f in fs) for p in PRECISIONS},
                        "total": len(fs),
                        "uncovered": sum(f.covered_by is None for f in fs)}  # fmt: skip
    return out


def text_table(findings: list[Finding]) -> str:
    """The summary printed on stdout: counts per rule and per category."""
    lines = [f"{'rule':<7} {'category':<10} {'double':>7} {'float':>7} {'covered':>8} "
             f"{'open':>6}"]  # fmt: skip
    for r in per_rule(findings):
        lines.append(f"{r['rule']!s:<7} {r['category']!s:<10} {r['double']!s:>7} "
                     f"{r['float']!s:>7} {r['covered']!s:>8} {r['uncovered']!s:>6}")  # fmt: skip
    lines.append("")
    for cat, c in per_category(findings).items():
        lines.append(f"{cat:<18} {c['double']:>7} {c['float']:>7} "
                     f"{c['total'] - c['uncovered']:>8} {c['uncovered']:>6}")  # fmt: skip
    return "\n".join(lines)


def open_section(findings: list[Finding]) -> str:
    """The open (uncovered) mandatory and required findings: counts per rule (with the
    files) and per file."""
    open_req = [f for f in findings if f.covered_by is None and f.category != ADVISORY]
    if not open_req:
        return "No open mandatory or required finding.\n"
    out = [f"{len(open_req)} open mandatory or required findings (both precisions merged: "
           f"double {sum('double' in f.precisions for f in open_req)}, float "
           f"{sum('float' in f.precisions for f in open_req)}).", "",
           "| Rule | Category | double | float | files (count) |",
           "| --- | --- | ---: | ---: | --- |"]  # fmt: skip
    for rule in sorted({f.rule for f in open_req}, key=rule_key):
        fs = [f for f in open_req if f.rule == rule]
        cnt = Counter(f.file for f in fs)
        files = ", ".join(f"`{x}` {n}" for x, n in sorted(cnt.items(), key=lambda kv: -kv[1]))
        out.append(f"| {rule} | {category_of(rule)} | {sum('double' in f.precisions for f in fs)}"
                   f" | {sum('float' in f.precisions for f in fs)} | {files} |")  # fmt: skip
    out += ["", "| File | open | rules (count) |", "| --- | ---: | --- |"]
    by_file: dict[str, list[Finding]] = defaultdict(list)
    for f in open_req:
        by_file[f.file].append(f)
    for file in sorted(by_file, key=lambda x: (-len(by_file[x]), x)):
        cnt = Counter(f.rule for f in by_file[file])
        rules = ", ".join(f"{r} {cnt[r]}" for r in sorted(cnt, key=rule_key))
        out.append(f"| `{file}` | {len(by_file[file])} | {rules} |")
    return "\n".join(out) + "\n"


def update_record(record: Path, section: str) -> bool:
    """Replace the text between the markers OPEN_BEGIN and OPEN_END of the record with
    ``section``; False when the markers are missing."""
    text = record.read_text(encoding="utf-8")
    a, b = text.find(OPEN_BEGIN), text.find(OPEN_END)
    if a < 0 or b < a:
        return False
    record.write_text(text[: a + len(OPEN_BEGIN)] + "\n" + section + text[b:], encoding="utf-8")
    return True


def markdown(findings: list[Finding], rows: list[Deviation], runs: list[RunResult],
             version: str) -> str:  # fmt: skip
    """A markdown summary: counts per rule and category, covered or not, and the open
    required-rule findings per rule and per file."""
    out = [f"Generated by `python tools/misra.py --markdown OUT` (cppcheck {version}, "
           f"precisions: {', '.join(r.precision for r in runs)}).", ""]  # fmt: skip
    out += ["| Category | double | float | covered | open |", "| --- | ---: | ---: | ---: | ---: |"]
    for cat, c in per_category(findings).items():
        out.append(f"| {cat} | {c['double']} | {c['float']} | {c['total'] - c['uncovered']} "
                   f"| {c['uncovered']} |")  # fmt: skip
    out += ["", "| Rule | Category | what (summary) | double | float | covered | open | "
            "deviation rows |",
            "| --- | --- | --- | ---: | ---: | ---: | ---: | --- |"]  # fmt: skip
    for r in per_rule(findings):
        devs = sorted({f.covered_by for f in findings
                       if f.rule == r["rule"] and f.covered_by is not None})  # fmt: skip
        out.append(f"| {r['rule']} | {r['category']} | {r['summary']} | {r['double']} | "
                   f"{r['float']} | "
                   f"{r['covered']} | {r['uncovered']} | "
                   f"{', '.join(str(d) for d in devs) or '-'} |")  # fmt: skip
    out += ["", open_section(findings)]
    unused = [d for d in rows if not any(f.covered_by == d.row for f in findings)]
    if unused:
        out += ["", "Deviation rows that cover no finding: "
                + ", ".join(f"{d.row} ({d.rule})" for d in unused) + "."]  # fmt: skip
    return "\n".join(out) + "\n"


def to_json(findings: list[Finding], rows: list[Deviation], problems: list[str],
            runs: list[RunResult], version: str, status: int) -> dict[str, object]:  # fmt: skip
    """Everything the run found, for other tools."""
    return {
        "cppcheck_version": version,
        "commands": {r.precision: r.command for r in runs},
        "status": status,
        "per_category": per_category(findings),
        "per_rule": per_rule(findings),
        "findings": [{"file": f.file, "line": f.line, "column": f.column, "rule": f.rule,
                      "category": f.category, "precisions": sorted(f.precisions),
                      "function": f.function, "deviation": f.covered_by}
                     for f in findings],
        "deviations": [{"row": d.row, "rule": d.rule, "category": d.category,
                        "scope": d.scope, "reason": d.reason} for d in rows],
        "record_problems": problems,
        "other_messages": [o.__dict__ for r in runs for o in r.others],
    }


# ---------------------------------------------------------------------------------------
# main
# ---------------------------------------------------------------------------------------


def main(argv: list[str] | None = None) -> int:
    """Command line entry point; returns the exit status (0, 1 or 2, see the module doc)."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--cppcheck", default="cppcheck", help="cppcheck executable")
    ap.add_argument("--precision", choices=["double", "float", "both"], default="both")
    ap.add_argument("--root", type=Path, default=ROOT, help="repository root")
    ap.add_argument("--record", type=Path, default=None,
                    help="deviation record (default: ROOT/docs/misra.md)")
    ap.add_argument("--markdown", type=Path, metavar="OUT", help="write a markdown summary")
    ap.add_argument("--json", type=Path, metavar="OUT", help="write every finding as JSON")
    ap.add_argument("--update-record", action="store_true",
                    help="rewrite the record's generated section (open required findings)")
    ap.add_argument("--rule-texts", type=Path, default=None,
                    help="rule-texts file for the addon (your own copy of the standard's "
                         "headlines; only changes cppcheck's messages)")  # fmt: skip
    args = ap.parse_args(argv)
    root: Path = args.root.resolve()
    record: Path = args.record if args.record is not None else root / DEFAULT_RECORD
    precisions = list(PRECISIONS) if args.precision == "both" else [args.precision]

    try:
        cppcheck = find_cppcheck(args.cppcheck)
        version = cppcheck_version(cppcheck)
        probe_addon(cppcheck, args.rule_texts)
        runs = [run_precision(cppcheck, root, p, args.rule_texts) for p in precisions]
    except (ToolMissing, AnalysisFailed) as exc:
        print(f"misra.py: {exc}", file=sys.stderr)
        return 2

    findings = merge(runs)
    if record.is_file():
        rows, problems = parse_record(record.read_text(encoding="utf-8"))
    else:
        rows, problems = [], [f"deviation record {record} not found"]
    apply_deviations(findings, rows)

    for o in (o for r in runs for o in r.others):
        print(f"note: {o.file}:{o.line}: cppcheck {o.severity} [{o.id}] ({o.precision}) "
              f"{o.message} -- not a misra finding, see tests/test_hardening.py", file=sys.stderr)
    uncovered = [f for f in findings if f.covered_by is None]
    for f in uncovered:
        only = "" if len(f.precisions) == len(precisions) else f" [{min(f.precisions)} only]"
        print(f"{f.file}:{f.line}: {f.rule} ({f.category}){only}")
    for p in problems:
        print(f"{record}: {p}", file=sys.stderr)
    status = 1 if uncovered or problems else 0
    print(("\n" if uncovered else "") + text_table(findings))
    cats = per_category(findings)
    print(f"\ncppcheck {version}, {', '.join(precisions)}: {len(findings)} findings, "
          + ", ".join(f"{c}: {v['uncovered']} open" for c, v in cats.items())
          + f"; {len(rows)} deviation rows; exit {status}")  # fmt: skip
    if args.markdown is not None:
        args.markdown.write_text(markdown(findings, rows, runs, version), encoding="utf-8")
    if args.update_record and not update_record(record, open_section(findings)):
        print(f"misra.py: {record} has no markers {OPEN_BEGIN!r} ... {OPEN_END!r}",
              file=sys.stderr)  # fmt: skip
        status = max(status, 1)
    if args.json is not None:
        args.json.write_text(json.dumps(to_json(findings, rows, problems, runs, version,
                                                status), indent=1) + "\n")  # fmt: skip
    return status


if __name__ == "__main__":
    sys.exit(main())
