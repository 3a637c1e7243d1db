"""Every code block of README.md runs as printed.

How each fenced block is checked, by its language:

- ``python``: all blocks executed in order in one namespace (in a temporary folder);
- ``toml``: a scenario fragment, merged onto the bundled ``paper`` scenario and parsed
  (``msvctl.scenario.scenario.parse_scenario``): every key and value must be accepted;
- ``sh``: every command (lines joined at a trailing backslash, ``&&`` and ``;`` split,
  comments dropped) must be an ``msvctl`` command; each runs through the CLI
  (``python -m msvctl``) in a temporary folder and must exit 0, and every ``--out DIR`` it
  names must then hold files;
- ``c``: compiled as C99 with warnings as errors, in double and float.

A block that cannot run here says so in an HTML comment on the line just before its fence
(invisible on GitHub), and the test holds it to that:

- ``<!-- readme-test: msvctl; rest=FILE -->``: run the block's ``msvctl`` commands; the
  others (``pip install``, ``pytest``) are run by ``FILE`` (e.g. ``.ci/run``), which must
  exist;
- ``<!-- readme-test: slow -->``: runs only with ``CI=true`` or ``MSVCTL_README_SLOW=1``
  (a long run: tens of seconds); skipped otherwise;
- ``<!-- readme-test: skip=REASON -->``: not run here; ``REASON`` names where it is
  checked instead, and every path in it (``tests/...``, ``.ci/run``) must exist.

A new block without a comment is run; if it cannot be (a non-``msvctl`` shell command, an
unknown language), the test fails and says to mark it. The README's Table 1 ("ours"
columns) is compared with the ``table1.csv`` of the quick start's ``msvctl paper`` run.
"""

from __future__ import annotations

import copy
import csv
import os
import re
import shlex
import subprocess
import sys
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from msvctl.scenario.scenario import load_scenario, parse_scenario
from msvctl.studies import letter
from toolcheck import in_ci, require_c_compiler

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
LANGUAGES = ("python", "toml", "sh", "c")
_MARK = re.compile(r"<!--\s*readme-test:\s*(.*?)\s*-->")
_FENCE = re.compile(r"^```(\w*)[^\n]*\n(.*?)^```\s*$", re.S | re.M)


@dataclass(frozen=True)
class Block:
    """One fenced code block of the README."""

    lang: str
    code: str
    line: int  #: 1-based line of the opening fence
    mark: str  #: the readme-test comment's text, "" without one

    @property
    def where(self) -> str:
        return f"README.md:{self.line} ({self.lang})"


def readme_blocks(text: str | None = None) -> list[Block]:
    """The fenced blocks of README.md, with the readme-test mark of each."""
    text = README.read_text(encoding="utf-8") if text is None else text
    out = []
    for m in _FENCE.finditer(text):
        line = text.count("\n", 0, m.start()) + 1
        before = text[: m.start()].rstrip("\n").rsplit("\n", 1)[-1]
        mark = _MARK.fullmatch(before.strip())
        out.append(Block(m.group(1), m.group(2), line, mark.group(1) if mark else ""))
    return out


def _mode(block: Block) -> tuple[str, str]:
    """(mode, argument): ("run", ""), ("msvctl", FILE), ("slow", ""), ("skip", REASON)."""
    mark = block.mark
    if not mark:
        return "run", ""
    if mark == "slow":
        return "slow", ""
    if mark.startswith("skip="):
        return "skip", mark.removeprefix("skip=").strip()
    m = re.fullmatch(r"msvctl;\s*rest=(\S+)", mark)
    if m:
        return "msvctl", m.group(1)
    raise AssertionError(f"{block.where}: unknown readme-test mark {mark!r}")


def shell_commands(code: str) -> list[list[str]]:
    """The commands of a shell block: continuation lines joined, ``&&``/``;`` split."""
    joined = re.sub(r"\\\n", " ", code)
    out: list[list[str]] = []
    for line in joined.splitlines():
        lex = shlex.shlex(line, posix=True, punctuation_chars=True)
        lex.whitespace_split = True
        lex.commenters = "#"
        cmd: list[str] = []
        for tok in lex:
            if tok in ("&&", ";"):
                if cmd:
                    out.append(cmd)
                cmd = []
            else:
                cmd.append(tok)
        if cmd:
            out.append(cmd)
    return out


def _by_lang(lang: str) -> list[Block]:
    return [b for b in readme_blocks() if b.lang == lang]


# ------------------------------------------------------------------------- the marks


def test_the_parser_of_this_test() -> None:
    text = (
        "x\n<!-- readme-test: slow -->\n```sh\nmsvctl a --out o  # c\n```\n\n"
        "```python\nprint(1)\n```\n"
        "<!-- readme-test: msvctl; rest=.ci/run -->\n```sh\npip install . && msvctl b \\\n"
        "  --x 1; msvctl c\n```\n"
    )
    blocks = readme_blocks(text)
    assert [(b.lang, b.line, b.mark) for b in blocks] == [
        ("sh", 3, "slow"), ("python", 7, ""), ("sh", 11, "msvctl; rest=.ci/run")
    ]  # fmt: skip
    assert shell_commands(blocks[0].code) == [["msvctl", "a", "--out", "o"]]
    assert shell_commands(blocks[2].code) == [
        ["pip", "install", "."], ["msvctl", "b", "--x", "1"], ["msvctl", "c"]
    ]  # fmt: skip
    assert _mode(blocks[2]) == ("msvctl", ".ci/run")


def test_every_block_runs_here_or_says_where_it_is_checked() -> None:
    blocks = readme_blocks()
    assert blocks, "README.md has no code blocks?"
    for b in blocks:
        assert b.lang in LANGUAGES, f"{b.where}: unknown language; mark it (see this test)"
        mode, arg = _mode(b)
        if mode == "msvctl":
            assert b.lang == "sh", f"{b.where}: 'msvctl; rest=' is for shell blocks"
            assert (ROOT / arg).is_file(), f"{b.where}: {arg} does not exist"
        if mode == "skip":
            paths = re.findall(r"(?:tests|\.ci|bench|tools)/[\w./-]+", arg)
            assert paths, f"{b.where}: the skip reason must name where the block is checked"
            for p in paths:
                assert (ROOT / p).exists(), f"{b.where}: {p} does not exist"
        if b.lang == "sh" and mode in ("run", "slow"):
            for cmd in shell_commands(b.code):
                assert cmd[0] == "msvctl", (
                    f"{b.where}: {' '.join(cmd)!r} is not an msvctl command: mark the block "
                    "(see this test's docstring)"
                )


# ------------------------------------------------------------------------------ python


def test_python_blocks_run_in_order(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    blocks = _by_lang("python")
    assert blocks, "README.md lost its Python example"
    monkeypatch.chdir(tmp_path)
    namespace: dict[str, Any] = {"__name__": "__readme__"}
    for b in blocks:
        assert _mode(b)[0] == "run", f"{b.where}: Python blocks must run"
        exec(compile(b.code, b.where, "exec"), namespace)


# -------------------------------------------------------------------------------- toml


def _merge(base: dict[str, Any], fragment: dict[str, Any]) -> dict[str, Any]:
    out = copy.deepcopy(base)
    for k, v in fragment.items():
        if isinstance(v, dict) and isinstance(out.get(k), dict):
            out[k] = _merge(out[k], v)
        else:
            out[k] = copy.deepcopy(v)
    return out


def test_toml_blocks_are_valid_scenario_fragments() -> None:
    blocks = _by_lang("toml")
    assert blocks
    paper = load_scenario("paper")
    for b in blocks:
        fragment = tomllib.loads(b.code)
        assert fragment, f"{b.where}: empty"
        # raises ConfigError naming the field for an unknown key or a bad value
        parse_scenario(_merge(dict(paper.raw), fragment), name="readme", base_dir=paper.base_dir)


# ----------------------------------------------------------------------------------- C


def test_c_blocks_compile(tmp_path: Path) -> None:
    blocks = _by_lang("c")
    assert len(blocks) >= 1, "expected the firmware example in README.md"
    cc = require_c_compiler()
    for i, b in enumerate(blocks):
        src = tmp_path / f"example{i}.c"
        src.write_text(b.code)
        for define in ([], ["-DMSV_USE_FLOAT"]):
            proc = subprocess.run(
                [cc, "-std=c99", "-Wall", "-Wextra", "-Wpedantic", "-Wconversion", "-Werror",
                 *define, "-I", str(ROOT / "include"), "-c", str(src),
                 "-o", str(tmp_path / "e.o")],
                capture_output=True, text=True, check=False,
            )  # fmt: skip
            assert proc.returncode == 0, f"{b.where}:\n{proc.stderr}"


# ------------------------------------------------------------------------------- shell


def _run_msvctl(cmd: list[str], cwd: Path, where: str) -> None:
    proc = subprocess.run([sys.executable, "-m", "msvctl", *cmd[1:]], cwd=cwd,
                          capture_output=True, text=True, check=False)  # fmt: skip
    assert proc.returncode == 0, f"{where}: {' '.join(cmd)} exited {proc.returncode}\n" + (
        proc.stderr[-3000:]
    )
    if "--out" in cmd:
        out = cwd / cmd[cmd.index("--out") + 1]
        assert out.is_dir() and any(out.iterdir()), f"{where}: {out} is empty"


def _shell_blocks(modes: tuple[str, ...]) -> list[Block]:
    return [b for b in _by_lang("sh") if _mode(b)[0] in modes]


@pytest.fixture(scope="module")
def shell_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A folder in which every quick (not slow) block's msvctl commands ran, in order."""
    cwd = tmp_path_factory.mktemp("readme_sh")
    for b in _shell_blocks(("run", "msvctl")):
        for cmd in shell_commands(b.code):
            if cmd[0] == "msvctl":
                _run_msvctl(cmd, cwd, b.where)
    return cwd


def test_shell_blocks_run(shell_dir: Path) -> None:
    ran = [c for b in _shell_blocks(("run", "msvctl")) for c in shell_commands(b.code)
           if c[0] == "msvctl"]  # fmt: skip
    assert ran, "no msvctl command ran: the quick start lost its msvctl paper?"


def test_slow_shell_blocks_run(tmp_path: Path) -> None:
    blocks = _shell_blocks(("slow",))
    if not blocks:
        return  # the README has no slow block now; the mark stays for the next one
    if not (in_ci() or os.environ.get("MSVCTL_README_SLOW") == "1"):
        pytest.skip("slow README blocks run with CI=true or MSVCTL_README_SLOW=1")
    for b in blocks:
        for cmd in shell_commands(b.code):
            _run_msvctl(cmd, tmp_path, b.where)


# ------------------------------------------------------------------- Table 1 reproduces


def readme_table1(text: str | None = None) -> dict[str, np.ndarray]:
    """The "(ours)" columns of the README's Table 1, by controller kind, rows e_x .. e_psi."""
    text = README.read_text(encoding="utf-8") if text is None else text
    section = text[text.index("### Table 1 beside the letter's") :]
    rows = [ln for ln in section.splitlines() if ln.startswith("|")]
    header = [c.strip() for c in rows[0].strip("|").split("|")]
    body = {c[0]: c for c in ([x.strip() for x in r.strip("|").split("|")] for r in rows[2:8])}
    out = {}
    for kind, label in letter.CONTROLLER_LABELS.items():
        j = header.index(f"{label} (ours)")
        out[kind] = np.array(
            [float(body[f"{axis} ({unit})"][j]) for axis, unit in
             zip(letter.AXES, letter.UNITS, strict=True)]
        )  # fmt: skip
    return out


def test_readme_table1_is_what_msvctl_paper_gives(shell_dir: Path) -> None:
    """The README prints 3 significant digits (half a unit of the 3rd: 0.5 %); DOB-SMC's
    sign() chattering moves its last digits between builds by up to about 1 %: 2 % then."""
    with (shell_dir / "results" / "paper" / "table1.csv").open(encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh))
    for kind, printed in readme_table1().items():
        col = kind.replace("-", "_")
        measured = np.array([float(r[col]) for r in rows])
        rtol = 0.02 if kind == "dob-smc" else 0.005
        np.testing.assert_allclose(printed, measured, rtol=rtol, err_msg=f"README Table 1 {kind}")


# ------------------------------------------------------------------ the sea table reproduces


def readme_sea_table(text: str | None = None) -> dict[tuple[str, str], dict[str, str]]:
    """The README's sea table, by (scenario, controller): each row's cells by column name."""
    text = README.read_text(encoding="utf-8") if text is None else text
    section = text[text.index("### The sea as it is") :]
    rows = [ln for ln in section.splitlines() if ln.startswith("|")]
    header = [c.strip() for c in rows[0].strip("|").split("|")]
    out = {}
    for r in rows[2:]:
        cells = [c.strip() for c in r.strip("|").split("|")]
        if len(cells) != len(header):
            break
        out[(cells[0], cells[1])] = dict(zip(header, cells, strict=True))
    return out


#: README column -> sea.csv column (the numeric ones)
_SEA_NUMERIC = {
    "pos RMS (m)": "position_rms_m", "pos max (m)": "position_max_m",
    "att RMS (deg)": "attitude_rms_deg", "sat (%)": "saturation_percent",
    "thrust rate (N/s)": "thrust_rate_N_per_s", "error steps": "error_steps",
    "lost DOF (axes)": "lost_dof",
}  # fmt: skip


def test_readme_sea_table_is_what_msvctl_sea_gives(shell_dir: Path) -> None:
    """Every row of ``sea.csv`` is in the README and nothing else is. The README prints 3
    significant digits (0.5 %) and the saturation to 0.1 %: half a unit of the last digit,
    so rtol 0.5 % and atol 0.05 % of the samples; DOB-SMC's sign() chattering moves its last
    digits between builds by up to about 1 %: 2 % then. within 1 m is compared exactly."""
    with (shell_dir / "results" / "sea" / "sea.csv").open(encoding="utf-8") as fh:
        measured = {(r["scenario"], r["controller"]): r for r in csv.DictReader(fh)}
    printed = readme_sea_table()
    assert set(printed) == set(measured), "the README's sea rows are not msvctl sea's"
    for key, row in printed.items():
        m = measured[key]
        rtol = 0.02 if key[1] == "dob-smc" else 0.005
        for col, mcol in _SEA_NUMERIC.items():
            value = float(row[col].split(" ")[0])
            atol = 0.05 if col == "sat (%)" else 0.0
            np.testing.assert_allclose(value, float(m[mcol]), rtol=rtol, atol=atol,
                                       err_msg=f"README sea table {key} {col}")  # fmt: skip
        assert (row["within 1 m"] == "yes") == (m["within_1m"] == "true"), key
