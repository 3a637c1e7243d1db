"""Exceptions raised by msvctl.

Every error the package raises on purpose derives from :class:`MsvError`, so callers can
catch the package's errors with one ``except`` clause.
"""

from __future__ import annotations

__all__ = ["ConfigError", "ControllerError", "MsvError"]


class MsvError(Exception):
    """Base class of every error raised by msvctl."""


class ConfigError(MsvError, ValueError):
    """A configuration file or value is invalid.

    Attributes:
        field: dotted path of the offending entry, e.g. ``"thrusters[3].direction"``
            (thruster indices are 0-based, in file order); ``""`` for the whole file.
        message: what is wrong with it.
        source: the file it came from, or ``None`` for values built in code.
    """

    def __init__(self, field: str, message: str, source: str | None = None) -> None:
        super().__init__(field, message, source)
        self.field = field
        self.message = message
        self.source = source

    def __str__(self) -> str:
        text = f"{self.field}: {self.message}" if self.field else self.message
        if self.source:
            text += f" (in {self.source})"
        return text


class ControllerError(MsvError):
    """A C library call returned an error status.

    Attributes:
        status: the numeric ``msv_status`` code.
        status_name: its enumerator name, e.g. ``"MSV_E_NONFINITE"``.
        message: human-readable text (``msv_status_str`` plus context).
        field: the setting an init refused, when known: a :class:`~msvctl.Controller`
            argument (``"Tp"``, ``"observer_bandwidth"``) or ``"vehicle.<field>"``
            (``"vehicle.mass"``); ``""`` otherwise.
    """

    def __init__(self, status: int, status_name: str, message: str = "", field: str = "") -> None:
        super().__init__(status, status_name, message, field)
        self.status = status
        self.status_name = status_name
        self.message = message
        self.field = field

    def __str__(self) -> str:
        text = f"{self.status_name} ({self.status})"
        if self.message:
            text += f": {self.message}"
        return text
