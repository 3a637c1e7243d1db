"""Generate the cffi (API mode) C source of one msvctl extension module from the headers.

The cdef is derived from the public headers at build time, never hand-copied: comments
are stripped, the few preprocessor conditionals the headers use (include guards,
``extern "C"`` guards, ``#ifdef MSV_USE_FLOAT``, overridable sizes) are evaluated for
the requested precision, integer macros are substituted into the declarations (so that
array sizes are literals, as cffi needs) and re-exported as ``#define NAME ...`` so
that the C compiler supplies their values. In API mode the compiler then checks every
declaration and struct layout against the real headers.

Used by cmake/python.cmake; tests/test_build.py imports it to list the public functions.
"""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

_TOKEN = re.compile(r'("(?:\\.|[^"\\])*")|(/\*.*?\*/)|(//[^\n]*)', re.DOTALL)
_DIRECTIVE = re.compile(r"^\s*#\s*(\w+)\s*(.*?)\s*$")
_INT_LITERAL = re.compile(r"^\(?\s*(-?(?:0[xX][0-9a-fA-F]+|\d+))[uUlL]*\s*\)?$")
_FLOAT_LITERAL = re.compile(r"^\(?\s*(-?(?:\d+\.\d*|\.\d+|\d+)(?:[eE][-+]?\d+)?)[fFlL]?\s*\)?$")
_FUNCTION = re.compile(r"\b(msv_\w+)\s*\(")


def strip_comments(text: str) -> str:
    """Return ``text`` without C comments (string literals are kept as they are)."""

    def repl(m: re.Match[str]) -> str:
        if m.group(1):
            return m.group(1)
        # Keep line structure so that a comment cannot glue two directives together.
        return "\n" * m.group(0).count("\n") if m.group(2) else ""

    return _TOKEN.sub(repl, text)


def public_functions(text: str) -> list[str]:
    """Names of the ``msv_*`` functions declared in header text (comments ignored)."""
    code = strip_comments(text)
    lines = [ln for ln in code.splitlines() if not ln.lstrip().startswith("#")]
    return sorted(set(_FUNCTION.findall("\n".join(lines))))


class HeaderError(RuntimeError):
    """A header uses a preprocessor construct this small evaluator does not handle."""


def preprocess(texts: list[tuple[str, str]], defines: dict[str, str]) -> tuple[str, dict[str, str]]:
    """Evaluate the headers' conditionals; return the declarations and the macros defined.

    ``texts`` is a list of (name, text); ``defines`` are the macros predefined by the
    compile command (e.g. MSV_USE_FLOAT). Only #ifdef/#ifndef/#if defined/#else/#endif,
    #define and #include are accepted: anything else is an error, not a silent guess.
    """
    macros = dict(defines)
    out: list[str] = []
    for name, text in texts:
        code = strip_comments(text).replace("\\\n", " ")
        stack: list[tuple[bool, bool]] = []  # (this branch active, an earlier branch taken)
        for lineno, line in enumerate(code.splitlines(), 1):
            active = all(s[0] for s in stack)
            m = _DIRECTIVE.match(line)
            if not m:
                if active and line.strip():
                    out.append(line)
                continue
            word, rest = m.group(1), m.group(2)
            if word in ("ifdef", "ifndef", "if"):
                if word == "if":
                    dm = re.fullmatch(r"(!?)\s*defined\s*\(?\s*(\w+)\s*\)?", rest)
                    if not dm:
                        raise HeaderError(f"{name}:{lineno}: unsupported #if {rest!r}")
                    cond = (dm.group(2) in macros) != bool(dm.group(1))
                else:
                    cond = (rest in macros) == (word == "ifdef")
                stack.append((cond, cond))
            elif word == "else":
                if not stack:
                    raise HeaderError(f"{name}:{lineno}: #else without #if")
                _, taken = stack.pop()
                stack.append((not taken, True))
            elif word == "endif":
                if not stack:
                    raise HeaderError(f"{name}:{lineno}: #endif without #if")
                stack.pop()
            elif word == "define":
                if active:
                    parts = rest.split(None, 1)
                    if "(" in parts[0]:
                        if parts[0].startswith("msv_"):
                            # an API wrapper of a declared function (msv_ctrl_config_default
                            # passes the caller's MSV_CTRL_ABI): C only, the binding calls
                            # the function it wraps
                            continue
                        raise HeaderError(f"{name}:{lineno}: function-like macro {parts[0]}")
                    macros[parts[0]] = parts[1] if len(parts) > 1 else ""
            elif word == "include":
                continue  # every public header is processed in order anyway
            else:
                raise HeaderError(f"{name}:{lineno}: unsupported directive #{word}")
        if stack:
            raise HeaderError(f"{name}: unterminated #if")
    return "\n".join(out), macros


def make_cdef(texts: list[tuple[str, str]], defines: dict[str, str]) -> str:
    """Build the cffi cdef from header texts for the given predefined macros."""
    body, macros = preprocess(texts, defines)
    ints = {k: _INT_LITERAL.match(v).group(1) for k, v in macros.items() if _INT_LITERAL.match(v)}
    floats = [k for k, v in macros.items() if k not in ints and _FLOAT_LITERAL.match(v)]
    for key, value in ints.items():
        body = re.sub(rf"\b{re.escape(key)}\b", value, body)
    body = re.sub(r"[ \t]+", " ", body)
    header = [f"#define {k} ..." for k in sorted(ints) if k.startswith("MSV_")]
    header += [f"static const double {k};" for k in sorted(floats) if k.startswith("MSV_")]
    return "\n".join(header) + "\n" + body + "\n"


def main(argv: list[str] | None = None) -> int:
    """Command line: write the module's C source (and optionally the cdef) for CMake."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--module", required=True, help="full module name, e.g. msvctl._msvctl_d")
    p.add_argument("--precision", choices=("double", "float"), required=True)
    p.add_argument("--output", required=True, type=Path, help="C source to write")
    p.add_argument("--cdef-output", type=Path, help="also write the cdef here (for inspection)")
    p.add_argument("-D", "--define", action="append", default=[], help="NAME or NAME=VALUE")
    p.add_argument("--include", action="append", default=[],
                   help="a header the module source includes besides msvctl/msvctl.h")
    p.add_argument("headers", nargs="+", type=Path)
    args = p.parse_args(argv)

    import cffi  # imported late: the helpers above are used by tests without cffi

    defines: dict[str, str] = {}
    for d in args.define:
        k, _, v = d.partition("=")
        defines[k] = v
    if args.precision == "float":
        defines["MSV_USE_FLOAT"] = ""
    texts = [(str(h), h.read_text(encoding="utf-8")) for h in args.headers]
    cdef = make_cdef(texts, defines)
    if args.cdef_output:
        args.cdef_output.parent.mkdir(parents=True, exist_ok=True)
        args.cdef_output.write_text(cdef, encoding="utf-8")

    # The prelude refuses to compile if the build passed the wrong precision.
    want = "ifndef" if args.precision == "float" else "ifdef"
    prelude = (
        f"#{want} MSV_USE_FLOAT\n"
        f'#error "{args.module}: MSV_USE_FLOAT must be {"set" if want == "ifndef" else "unset"}"\n'
        "#endif\n"
        '#include "msvctl/msvctl.h"\n'
    ) + "".join(f'#include "{h}"\n' for h in args.include)
    ffi = cffi.FFI()
    ffi.cdef(cdef)
    ffi.set_source(args.module, prelude)
    args.output.parent.mkdir(parents=True, exist_ok=True)
    tmp = args.output.with_suffix(args.output.suffix + ".tmp")
    ffi.emit_c_code(str(tmp))
    tmp.replace(args.output)
    return 0


if __name__ == "__main__":
    sys.exit(main())
