"""Shared reading of the package's TOML files: typed tables whose errors name the field,
bundled-file lookup, and the time-argument check of references and disturbances (private).
"""

from __future__ import annotations

import difflib
import math
import os
import tomllib
from collections.abc import Mapping, Sequence
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from msvctl.errors import ConfigError

Array = NDArray[np.float64]

MISSING: Any = object()

# difflib similarity from which a key in a file is taken for a misspelling of a known one
# ("durration" / "duration" = 0.94, "k_sss" / "k_s" = 0.75; unrelated keys of the same
# table such as "k_i" / "k_s" = 0.67 stay below it).
_SIMILAR = 0.7


def did_you_mean(word: str, candidates: Sequence[str] | set[str]) -> str:
    """``"; did you mean 'x'?"`` for the candidate closest to ``word`` (difflib), else ``""``."""
    close = difflib.get_close_matches(word, sorted(candidates), n=1, cutoff=_SIMILAR)
    return f"; did you mean {close[0]!r}?" if close else ""


# ---------------------------------------------------------------------------------------
# Typed reading of one TOML table, shared by references, disturbances and scenarios.
# ---------------------------------------------------------------------------------------


class ConfigTable:
    """Reads typed values from one TOML table; every error names the full field path."""

    def __init__(self, table: Any, prefix: str) -> None:
        if not isinstance(table, Mapping):
            raise ConfigError(prefix, f"must be a table, got {type(table).__name__}")
        self._table = dict(table)
        self._prefix = prefix
        self._used: set[str] = set()
        self._known: set[str] = set()  # keys asked about (has/raw): the "did you mean" pool

    def table(self, key: str, default: Any = MISSING) -> ConfigTable:
        """The sub-table ``key`` as a :class:`ConfigTable` (its fields named ``prefix.key.*``)."""
        return ConfigTable(self.raw(key, default), self.field(key))

    def tables(self, key: str, default: Any = MISSING) -> list[ConfigTable]:
        """An array of tables (``[[key]]``), one :class:`ConfigTable` per entry (``key[i]``)."""
        v = self.raw(key, default)
        name = self.field(key)
        if not isinstance(v, list) or not all(isinstance(t, Mapping) for t in v):
            raise ConfigError(name, f"must be an array of tables ([[{key}]]), got {v!r}")
        return [ConfigTable(t, f"{name}[{i}]") for i, t in enumerate(v)]

    def field(self, key: str) -> str:
        """Full dotted name of ``key``."""
        return f"{self._prefix}.{key}" if self._prefix else key

    def has(self, key: str) -> bool:
        """Whether ``key`` is present."""
        self._known.add(key)
        return key in self._table

    def raw(self, key: str, default: Any = MISSING) -> Any:
        """The value as parsed by tomllib (marks the key as used)."""
        self._used.add(key)
        if key in self._table:
            return self._table[key]
        if default is MISSING:
            # a misspelt required key: name the key the file has instead (not read so far)
            unread = [k for k in self._table if k not in self._used]
            close = difflib.get_close_matches(key, unread, n=1, cutoff=_SIMILAR)
            hint = (
                f"; the table has {self.field(close[0])!r} instead: did you mean {key!r}?"
                if close
                else ""
            )
            raise ConfigError(self.field(key), f"missing (required){hint}")
        return default

    def number(
        self,
        key: str,
        default: Any = MISSING,
        *,
        positive: bool = False,
        nonnegative: bool = False,
    ) -> float:
        """A finite real number (TOML int or float, not bool)."""
        v = self.raw(key, default)
        return as_number(v, self.field(key), positive=positive, nonnegative=nonnegative)

    def integer(
        self,
        key: str,
        default: Any = MISSING,
        *,
        minimum: int | None = None,
        maximum: int | None = None,
    ) -> int:
        """A TOML integer (not bool), optionally bounded below and above."""
        v = self.raw(key, default)
        name = self.field(key)
        if isinstance(v, bool) or not isinstance(v, int):
            raise ConfigError(name, f"must be an integer, got {v!r}")
        if minimum is not None and v < minimum:
            raise ConfigError(name, f"must be >= {minimum}, got {v}")
        if maximum is not None and v > maximum:
            raise ConfigError(name, f"must be <= {maximum}, got {v}")
        return int(v)

    def boolean(self, key: str, default: Any = MISSING) -> bool:
        """A TOML boolean."""
        v = self.raw(key, default)
        if not isinstance(v, bool):
            raise ConfigError(self.field(key), f"must be true or false, got {v!r}")
        return v

    def string(
        self,
        key: str,
        default: Any = MISSING,
        *,
        choices: Sequence[str] | None = None,
        nonempty: bool = False,
    ) -> str:
        """A TOML string, optionally one of ``choices`` or required to be non-empty."""
        v = self.raw(key, default)
        name = self.field(key)
        if not isinstance(v, str):
            raise ConfigError(name, f"must be a string, got {v!r}")
        if nonempty and not v:
            raise ConfigError(name, "must be a non-empty string")
        if choices is not None and v not in choices:
            raise ConfigError(name, f"must be one of {', '.join(choices)}; got {v!r}")
        return v

    def array(
        self,
        key: str,
        shape: tuple[int, ...],
        default: Any = MISSING,
        *,
        positive: bool = False,
        nonnegative: bool = False,
        scalar_ok: bool = False,
        per_element: bool = False,
    ) -> Array:
        """A finite float array of ``shape`` (-1 = any length >= 1).

        With ``scalar_ok`` a single number is broadcast to ``shape``. With ``per_element``
        (fixed shapes only) an error names the entry at fault, e.g. ``r_g[1]``.
        """
        v = self.raw(key, default)
        if per_element:
            return as_nested(v, self.field(key), shape)
        return as_array(
            v,
            self.field(key),
            shape,
            positive=positive,
            nonnegative=nonnegative,
            scalar_ok=scalar_ok,
        )

    def finish(self) -> None:
        """Raise for the first key that was never read (unknown key, with a "did you mean"
        among the keys the table knows, i.e. every key read so far)."""
        for key in self._table:
            if key not in self._used:
                raise ConfigError(
                    self.field(key), "unknown key" + did_you_mean(key, self._used | self._known)
                )


def as_nested(v: Any, name: str, shape: tuple[int, ...]) -> Array:
    """A finite float array of the fixed ``shape``; errors name the entry, ``name[i][j]``."""
    return np.array(_nested(v, name, shape), dtype=np.float64)


def _nested(v: Any, name: str, shape: tuple[int, ...]) -> Any:
    if not shape:
        return as_number(v, name)
    if not isinstance(v, (list, tuple)):
        raise ConfigError(name, f"must be an array of shape {shape_text(shape)}, got {v!r}")
    if len(v) != shape[0]:
        raise ConfigError(
            name, f"must have length {shape[0]} (shape {shape_text(shape)}), got {len(v)}"
        )
    return [_nested(x, f"{name}[{i}]", shape[1:]) for i, x in enumerate(v)]


def as_number(v: Any, name: str, *, positive: bool = False, nonnegative: bool = False) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise ConfigError(name, f"must be a number, got {v!r}")
    x = float(v)
    if not math.isfinite(x):
        raise ConfigError(name, f"must be finite, got {x}")
    if positive and not x > 0.0:
        raise ConfigError(name, f"must be > 0, got {x}")
    if nonnegative and not x >= 0.0:
        raise ConfigError(name, f"must be >= 0, got {x}")
    return x


def as_array(
    v: Any,
    name: str,
    shape: tuple[int, ...],
    *,
    positive: bool = False,
    nonnegative: bool = False,
    scalar_ok: bool = False,
) -> Array:
    if scalar_ok and not isinstance(v, (list, tuple)):
        x = as_number(v, name, positive=positive, nonnegative=nonnegative)
        if any(n < 0 for n in shape):
            raise ConfigError(name, "internal: scalar broadcast needs a fixed shape")
        return np.full(shape, x, dtype=float)
    if not isinstance(v, (list, tuple)) or (
        len(shape) > 1 and not all(isinstance(row, (list, tuple)) for row in v)
    ):
        raise ConfigError(name, f"must be an array of shape {shape_text(shape)}, got {v!r}")
    flat: list[Any] = []
    _flatten(v, flat)
    for item in flat:
        if isinstance(item, bool) or not isinstance(item, (int, float)):
            raise ConfigError(name, f"must contain numbers only, got {item!r}")
    try:
        a = np.array(v, dtype=float)
    except ValueError as exc:  # ragged nested lists
        raise ConfigError(
            name, f"must be a rectangular array of shape {shape_text(shape)}"
        ) from exc
    if a.ndim != len(shape) or any(n >= 0 and a.shape[i] != n for i, n in enumerate(shape)):
        want = f"shape {shape_text(shape)}"
        if scalar_ok:
            want = f"one number or {want}"
        raise ConfigError(name, f"must have {want}, got {shape_text(a.shape)}")
    if a.size == 0:
        raise ConfigError(name, "must not be empty")
    if not np.all(np.isfinite(a)):
        raise ConfigError(name, "must contain finite numbers only")
    if positive and not np.all(a > 0.0):
        raise ConfigError(name, "every entry must be > 0")
    if nonnegative and not np.all(a >= 0.0):
        raise ConfigError(name, "every entry must be >= 0")
    return a


def _flatten(v: Any, out: list[Any]) -> None:
    if isinstance(v, (list, tuple)):
        for item in v:
            _flatten(item, out)
    else:
        out.append(v)


def shape_text(shape: tuple[int, ...]) -> str:
    inner = ", ".join("N" if n < 0 else str(n) for n in shape)
    return f"({inner},)" if len(shape) == 1 else f"({inner})"


def as_times(t: ArrayLike) -> tuple[Array, bool]:
    """``t`` as a finite 1-D float array, and whether it was a scalar (ValueError naming t)."""
    ts = np.asarray(t, dtype=float)
    scalar = ts.ndim == 0
    ts = np.atleast_1d(ts)
    if ts.ndim != 1:
        raise ValueError(f"t: must be a scalar or 1-D, got shape {ts.shape}")
    if not np.all(np.isfinite(ts)):
        raise ValueError("t: must be finite")
    return ts, scalar


def is_path(name_or_path: str | os.PathLike[str]) -> bool:
    """True for a PathLike or a string with a suffix or a path separator (else a bundled name)."""
    if isinstance(name_or_path, os.PathLike):
        return True
    text = name_or_path
    seps = (os.sep, os.altsep) if os.altsep else (os.sep,)
    return Path(text).suffix != "" or any(sep in text for sep in seps)


def bundled_names(folder: str) -> list[str]:
    """Names (without .toml) of the files bundled in ``msvctl/<folder>/``."""
    return sorted(
        entry.name.removesuffix(".toml")
        for entry in resources.files("msvctl").joinpath(folder).iterdir()
        if entry.name.endswith(".toml") and entry.is_file()
    )


def read_toml(
    name_or_path: str | os.PathLike[str], folder: str, kind: str
) -> tuple[dict[str, Any], str, Path]:
    """Read a bundled ``msvctl/<folder>/<name>.toml`` or a TOML file path.

    Returns (document, source text for messages, path of the file). Raises ConfigError for an
    unknown bundled name (listing the ``kind``s there) or bad TOML, FileNotFoundError for a
    missing path.
    """
    text = os.fspath(name_or_path)
    if is_path(name_or_path):
        path = Path(text)
        raw = path.read_bytes()
    else:
        res = resources.files("msvctl").joinpath(folder, f"{text}.toml")
        if not res.is_file():
            known = ", ".join(bundled_names(folder))
            raise ConfigError("", f"unknown {kind} {text!r}; bundled: {known}")
        path = Path(str(res))
        raw = res.read_bytes()
    source = str(path)
    try:
        data = tomllib.loads(raw.decode("utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise ConfigError("", f"not a valid TOML file: {exc}", source) from None
    return data, source, path
