"""``python -m msvctl``: the command line (see :mod:`msvctl.cli.main`)."""

from __future__ import annotations

import sys

from msvctl.cli.main import main

if __name__ == "__main__":
    sys.exit(main())
