"""The exceptions of planetvib.

One root, :class:`PlanetvibError`, so that the CLI (and a user's script) can
catch everything the package raises on purpose in one place and turn it into
one line and a non-zero exit.  The subclasses carry the details that make the
message useful: the field, the value received and what was expected.
"""
from __future__ import annotations

from typing import Any


def _rebuilt(cls, args: tuple, state: dict) -> "PlanetvibError":
    """An error as :meth:`PlanetvibError.__reduce__` stored it (its class, its ``args``, its attributes)."""
    exc = cls.__new__(cls)
    exc.args = args
    exc.__dict__.update(state)
    return exc


class PlanetvibError(Exception):
    """Root of every error that planetvib raises on purpose.

    Every subclass pickles with its message and its attributes (``field``,
    ``value``, ...), whatever its ``__init__`` takes (the default pickling
    of an exception calls ``cls(*args)``, which a ``ConfigError(field,
    value, expected)`` cannot take), so that an error raised in a worker
    process (joblib, dask, ``planetvib score``'s feature process) reaches
    the parent as itself.

    Examples
    --------
    One ``except`` for everything the package refuses on purpose:

    >>> from planetvib.sim import Scenario
    >>> try:
    ...     Scenario(speed_rad_s=-121.0)
    ... except PlanetvibError as exc:
    ...     print(exc)
    speed_rad_s: got -121.0, expected a number > 0.0

    It crosses a process boundary as itself:

    >>> import pickle
    >>> e = pickle.loads(pickle.dumps(ConfigError("window_revs", 0, "a number > 0")))
    >>> type(e).__name__, e.field, str(e)
    ('ConfigError', 'window_revs', 'window_revs: got 0, expected a number > 0')
    """

    def __reduce__(self):
        return (_rebuilt, (type(self), self.args, dict(self.__dict__)))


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

    Examples
    --------
    >>> e = ConfigError("window_revs", 0, "a number of carrier revolutions > 0", hint="e.g. 1")
    >>> print(e)
    window_revs: got 0, expected a number of carrier revolutions > 0 (e.g. 1)
    >>> e.field, e.value, isinstance(e, ValueError)
    ('window_revs', 0, True)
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
    """A recording cannot be read or written (not MCAP, unreadable, missing data).

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from planetvib.data import read_recording
    >>> with tempfile.TemporaryDirectory() as d:
    ...     bad = pathlib.Path(d) / "run.mcap"
    ...     _ = bad.write_bytes(b"not an mcap file")
    ...     try:
    ...         read_recording(bad)
    ...     except RecordingError as exc:
    ...         print(exc.path == str(bad), exc.problem[:40])
    True ...
    """

    def __init__(self, path: Any, problem: str):
        self.path = str(path)
        self.problem = problem
        super().__init__(f"{self.path}: {problem}")


class ModelError(PlanetvibError):
    """A model file is unsafe, incompatible, or does not fit the input.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from planetvib.detect import TrainedModel
    >>> with tempfile.TemporaryDirectory() as d:
    ...     bad = pathlib.Path(d) / "model.skops"
    ...     _ = bad.write_bytes(b"not a model")
    ...     try:
    ...         TrainedModel.from_file(bad)
    ...     except ModelError as exc:
    ...         print(type(exc).__name__)
    ModelError
    """
