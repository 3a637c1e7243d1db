"""Shared test helpers for outside tools (imported by name: ``from toolcheck import ...``).

A test that needs an outside tool (cmake, nm, a C compiler, the built extension)
skips with a clear reason when it is missing -- except under CI (CI=true), where a
missing tool means the CI script failed to install it, and the test fails instead.
"""

from __future__ import annotations

import os
import shutil

import pytest


def in_ci() -> bool:
    """True when running under CI (environment variable CI=true)."""
    return os.environ.get("CI", "").strip().lower() == "true"


def require(condition: bool, reason: str) -> None:
    """Skip the calling test (fail it under CI=true) unless ``condition`` holds."""
    if condition:
        return
    if in_ci():
        pytest.fail(f"{reason} (CI=true: a missing prerequisite is a failure, not a skip)")
    pytest.skip(reason)


def require_tool(name: str) -> str:
    """Return the full path of executable ``name``; skip (fail under CI) when absent."""
    path = shutil.which(name)
    require(path is not None, f"required tool {name!r} not found on PATH")
    assert path is not None
    return path


def require_c_compiler() -> str:
    """Return the C compiler CMake will pick ($CC, else cc); skip/fail when absent."""
    return require_tool(os.environ.get("CC", "cc"))
