"""The one-line progress display of the command line and of campaigns.

It sits below both (:mod:`msvctl.cli.main` draws it, :mod:`msvctl.studies.campaign` extends
it with an ETA), so that a study does not import the command line.
"""

from __future__ import annotations

import sys
from typing import TextIO

__all__ = ["Progress"]


class Progress:
    """One-line progress on a text stream: ``\\r[dob-mpc]  45%``, redrawn in place.

    Redraws only when the whole percentage changes; :meth:`close` ends the line. A
    disabled instance does nothing.
    """

    def __init__(self, stream: TextIO | None = None, enabled: bool = True) -> None:
        self.stream = sys.stderr if stream is None else stream
        self.enabled = enabled
        self._last: tuple[str, int] | None = None
        self._open = False

    def __call__(self, label: str, fraction: float) -> None:
        """Show ``fraction`` (0..1) done for ``label``."""
        if not self.enabled:
            return
        pct = round(100.0 * min(max(fraction, 0.0), 1.0))
        if self._last == (label, pct):
            return
        if not self._interactive():
            # a log file gets one line per task (start and end), not hundreds of redraws
            if pct not in (0, 100) and self._last is not None and self._last[0] == label:
                return
            self.stream.write(f"[{label}] {pct:3d}%\n")
            self.stream.flush()
            self._last = (label, pct)
            return
        self._last = (label, pct)
        self.stream.write(f"\r[{label}] {pct:3d}%")
        self.stream.flush()
        self._open = True

    def _interactive(self) -> bool:
        isatty = getattr(self.stream, "isatty", None)
        return bool(isatty and isatty())

    def close(self) -> None:
        """Finish the progress line (newline) if one was drawn."""
        if self.enabled and self._open:
            self.stream.write("\n")
            self.stream.flush()
        self._open = False
        self._last = None
