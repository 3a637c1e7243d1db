"""The campaigns behind docs/campaign.md's tables of lost runs and of the letter's ordering.

Usage: python bench/campaign_ordering.py [--runs 200] [--dask-local 2] [--update-docs]
[--from NAME=DIR ...]. For each campaign of :data:`CAMPAIGNS` (the commands are in
docs/campaign.md): run it (``msvctl campaign`` with the same arguments), copy its
``summary.json`` to ``bench/results/campaign_<name>/`` (``runs.csv``, some 190 kB per
campaign, stays in the campaign's folder) and print its
status and ordering tables; ``--from NAME=DIR`` takes a campaign already run into DIR by
that command instead. ``--update-docs`` rewrites the generated blocks of
docs/campaign.md from the results files (tests/test_campaign.py checks that they agree).
"""

from __future__ import annotations

import argparse
import json
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "bench" / "results"
DOCS = ROOT / "docs" / "campaign.md"

#: name -> the arguments of ``msvctl campaign`` after ``--runs N``
_COMMON = "current_step --controllers all --seed 7"
CAMPAIGNS: dict[str, list[str]] = {
    # the example docs/campaign.md had, with the vehicle trimmed (it is refused without)
    "example_trim": f"{_COMMON} --set percent=5 --set trim=true".split(),
    # each coefficient on its own: added mass and damping +-30 %, gains, tilts, CG
    "coefficients": f"{_COMMON} --set uncertainty=coefficients".split(),
}


def block(name: str, summary: dict) -> str:
    """The generated Markdown of one campaign: its status table and ordering tables."""
    from msvctl import campaign as cmp

    return (
        "\n".join(cmp.status_markdown(summary["statuses"]))
        + "\n\n"
        + cmp.ordering_markdown(summary["statistics"])
    )


def marker(name: str) -> tuple[str, str]:
    """The comments around the generated block of campaign ``name`` in docs/campaign.md."""
    src = f"bench/results/campaign_{name}/summary.json"
    return (
        f"<!-- generated from {src} by bench/campaign_ordering.py --update-docs -->",
        f"<!-- end of the block generated from {src} -->",
    )


def update_docs(text: str, name: str, summary: dict) -> str:
    """``text`` with the block of campaign ``name`` replaced by its generated Markdown."""
    start, end = marker(name)
    pattern = re.compile(re.escape(start) + r"\n.*?" + re.escape(end), re.S)
    if not pattern.search(text):
        raise SystemExit(f"docs/campaign.md: no block {start!r} ... {end!r}")
    return pattern.sub(lambda _: f"{start}\n{block(name, summary)}{end}", text)


def main() -> None:
    """Run or collect the campaigns, store their results, print (and write) the tables."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=200, help="runs per campaign (default 200)")
    ap.add_argument(
        "--dask-local",
        type=int,
        default=None,
        metavar="K",
        help="run on a Dask LocalCluster of K workers (default: local processes)",
    )
    ap.add_argument(
        "--from",
        dest="given",
        action="append",
        default=[],
        metavar="NAME=DIR",
        help="the campaign NAME already run into DIR (not run again)",
    )
    ap.add_argument("--update-docs", action="store_true", help="rewrite docs/campaign.md")
    args = ap.parse_args()
    given = dict(item.split("=", 1) for item in args.given)
    for name, argv in CAMPAIGNS.items():
        if name in given:
            src = Path(given[name])
        else:
            src = Path(tempfile.mkdtemp()) / name
            where = ["--dask-local", str(args.dask_local)] if args.dask_local else []
            cmd = [sys.executable, "-m", "msvctl", "campaign", argv[0], "--runs",
                   str(args.runs), *argv[1:], *where, "--quiet", "--out", str(src)]  # fmt: skip
            t = time.perf_counter()
            subprocess.run(cmd, check=True)
            print(f"{name}: {' '.join(cmd[2:])}: {time.perf_counter() - t:.1f} s")
        summary = json.loads((src / "summary.json").read_text())
        dest = RESULTS / f"campaign_{name}"
        dest.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(src / "summary.json", dest / "summary.json")  # runs.csv stays in DIR
        print(f"## {name} ({summary['runs']} runs; {dest.relative_to(ROOT)})\n")
        print(block(name, summary))
        if args.update_docs:
            DOCS.write_text(update_docs(DOCS.read_text(), name, summary))


if __name__ == "__main__":
    main()
