"""The exceptions of planetvib.

One root, :class:`PlanetvibError`, so that the CLI (and a user's script) can
catch everything the package raises on purpose in one place and turn it into
one line and a non-zero exit.  The subclasses carry the details that make the
message useful: the field, the value received and what was expected.
"""
from __future__ import annotations

from typing import Any


class PlanetvibError(Exception):
    """Root of every error that planetvib raises on purpose."""


class ConfigError(PlanetvibError, ValueError):
    """A parameter, a preset field or a command-line argument is invalid.

    Parameters
    ----------
    field : str
        Dotted name of the offending API field (``gears.sun.teeth``,
        ``speed_rad_s``); never a command-line flag: the command line maps
        fields to its flags where it reports the error
        (``planetvib.cli._flags.FLAGS``).
    value : Any
        The value received.
    expected : str
        What is allowed, in words (``"an integer >= 12"``).
    hint : str, optional
        How to fix it.
    """

    def __init__(self, field: str, value: Any, expected: str, hint: str | None = None):
        self.field = field
        self.value = value
        self.expected = expected
        self.hint = hint
        msg = f"{field}: got {value!r}, expected {expected}"
        if hint:
            msg += f" ({hint})"
        super().__init__(msg)


class RecordingError(PlanetvibError):
    """A recording cannot be read or written (not MCAP, unreadable, missing data)."""

    def __init__(self, path: Any, problem: str):
        self.path = str(path)
        self.problem = problem
        super().__init__(f"{self.path}: {problem}")


class ModelError(PlanetvibError):
    """A model file is unsafe, incompatible, or does not fit the input."""
