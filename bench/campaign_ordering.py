"""The campaigns behind docs/campaign.md's tables of lost runs and of the letter's ordering.

Usage: python bench/campaign_ordering.py [--runs 200] [--dask-local 2]
[--from NAME=DIR ...]. For each campaign of :data:`CAMPAIGNS` (the commands are in
docs/campaign.md): run it (``msvctl campaign`` with the same arguments), copy its
``summary.json`` to ``bench/results/campaign_<name>/`` (``runs.csv``, some 190 kB per
campaign, stays in the campaign's folder); ``--from NAME=DIR`` takes a campaign already
run into DIR by that command instead. ``python tools/docs_tables.py`` then rewrites
docs/campaign.md's generated blocks from the results files (tests/test_docs_tables.py
checks that they agree).
"""

from __future__ import annotations

import argparse
import json
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "bench" / "results"

#: name -> the arguments of ``msvctl campaign`` after ``--runs N``
_COMMON = "current_step --controllers all --seed 7"
CAMPAIGNS: dict[str, list[str]] = {
    # the example docs/campaign.md had, with the vehicle trimmed (it is refused without)
    "example_trim": f"{_COMMON} --set percent=5 --set trim=true".split(),
    # each coefficient on its own: added mass and damping +-30 %, gains, tilts, CG
    "coefficients": f"{_COMMON} --set uncertainty=coefficients".split(),
}


def main() -> None:
    """Run or collect the campaigns, store their results."""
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
        print(f"{name}: {summary['runs']} runs, {dest.relative_to(ROOT)}; "
              "python tools/docs_tables.py puts its tables in docs/campaign.md")  # fmt: skip


if __name__ == "__main__":
    main()
