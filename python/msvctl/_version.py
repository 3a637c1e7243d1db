"""``msvctl.__version__``: the C library's version (MSV_VERSION_* in
include/msvctl/types.h, the one source of it), read from the compiled extension.

A module of its own, below everything that prints it (the command line, the reports), so
that none of them imports the package's ``__init__``.
"""

from __future__ import annotations

from msvctl._core import backend

__all__ = ["__version__"]


def _version() -> str:
    be = backend("double")
    return str(be.ffi.string(be.lib.msv_version()).decode())


#: The C library's version, e.g. ``"0.1.0"``.
__version__ = _version()
