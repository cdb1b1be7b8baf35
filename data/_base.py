"""What every reader shares: the :class:`Recording` result, file checks, options.

The readers of :mod:`._recording` (MCAP) and :mod:`._foreign` (CSV, WAV, MAT,
NPY) all build the same :class:`Recording`; the options a user gives for a
file that does not describe itself (sample rate, speed, what the columns
mean) are checked once here, by :func:`make_options`, and the column
selection (``channels={"ring2.ax": "a1"}``, a ``tacho`` column) is done once,
by :func:`select_columns`, so that every format answers ``channels=`` the
same way and names the same options in its errors.  An error names an option
by its keyword (``sample_rate``, ``channels['ring2.ax']``); the command line
maps those names to its flags (:mod:`planetvib.cli._flags`).
"""

from __future__ import annotations

import math
import os
import stat
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from planetvib.encoders import EncoderTrack
from planetvib.errors import ConfigError, RecordingError
from planetvib.vocab import DEFAULT_ENCODER_LINES

__all__ = ["Recording", "RecordingWarning"]

UNKNOWN_UNIT = "unknown"
"""Unit of a channel whose file does not say what it measures."""

FULL_SCALE_UNIT = "FS"
"""Unit of WAV samples: fractions of digital full scale (±1 is the largest integer code)."""

TACHO_NAME = "tacho"
"""A column or channel of this name (any case) is the tachometer, not a signal channel."""

STANDARD_GRAVITY = 9.80665
"""The standard acceleration of free fall g_n, m/s^2, exact by definition: the 3rd General Conference
on Weights and Measures (CGPM, 1901, "Declaration on the unit of mass and on the definition of
weight", 980.665 cm/s^2) and ISO 80000-3:2019, "Quantities and units - Part 3: Space and time"
(standard acceleration of free fall, 9.806 65 m/s^2)."""

ACCELERATION_UNITS = {"g": (STANDARD_GRAVITY, 1.0), "m/s^2": (1.0, 1.0), "mm/s^2": (1.0, 1000.0)}
"""The units ``channel_units`` converts to m/s^2 on read, as ``(multiplier, divisor)``: a value ``x``
becomes ``x * multiplier / divisor`` in float64.  Standard gravity multiplies (``x * 9.80665``, the
one rounding of that product); mm/s^2 divides by 1000, the correctly rounded ``x / 1000``, where
a multiplication by 0.001 (not exact in binary) would be off by one unit in the last place for
some ``x``."""

SI_ACCELERATION = "m/s^2"
"""The unit of a channel converted with ``channel_units``."""

DEFAULT_JOINT_LINES = DEFAULT_ENCODER_LINES
"""Lines per revolution of the virtual encoder made from a JointState angle,
unless ``encoder_lines`` says otherwise: those of a simulated encoder (1024)."""


class RecordingWarning(UserWarning):
    """A recording was read, but not all of it as written or expected.

    Cut short, an unreadable index, time stamps with gaps or jitter, a given
    sample rate that differs from the stamps.

    Examples
    --------
    A recording cut in half (a copy interrupted) reads back as its complete
    chunks, with a warning that says how much was recovered:

    >>> import pathlib, tempfile, warnings
    >>> from planetvib.data import read_recording, write_recording
    >>> x = np.random.default_rng(0).standard_normal((2000, 1))
    >>> with tempfile.TemporaryDirectory() as folder:
    ...     path = pathlib.Path(folder) / "run.mcap"
    ...     _ = write_recording(path, samples=x, sample_rate=1000.0, channels=["ring2.ax"],
    ...                         units=["m/s^2"], labels={}, block_size=100)
    ...     data = path.read_bytes()
    ...     _ = path.write_bytes(data[: len(data) // 2])
    ...     with warnings.catch_warnings(record=True) as caught:
    ...         warnings.simplefilter("always")
    ...         rec = read_recording(path)
    >>> rec.truncated, rec.duration
    (True, 1.0)
    >>> caught[0].category.__name__
    'RecordingWarning'
    >>> print(str(caught[0].message).replace(str(path), "run.mcap"))
    run.mcap is truncated: the Chunk record at byte ... declares ... bytes but only ... remain.
    Recovered 10 complete /ring2/accel blocks (1000 samples, 1.000 s of signal) from the first ...
    """


# --- the result -----------------------------------------------------------------


@dataclass(frozen=True, eq=False, repr=False)
class Recording:
    """One run's signals, tachometer and labels, in memory.

    Frozen: the fields cannot be rebound; the arrays are the recording's own
    (fresh copies, shared with nothing) and stay writeable.  Readers of other
    formats construct it directly; ``samples`` and ``tacho`` are converted to
    float64 and the shapes checked against ``channels`` and ``units``.

    Attributes
    ----------
    path : pathlib.Path
        The file it was read from.
    sample_rate : float
        Sample rate of ``samples``, Hz.
    channels : list of str
        Channel names, one per column of ``samples`` (``ring2.alpha_z``, ...).
    units : list of str
        Unit of each channel (``rad/s^2``, ``m/s^2``, ...); ``"unknown"`` for a
        foreign file that does not say, ``"FS"`` (digital full scale) for WAV.
    samples : ndarray, shape (n_samples, n_channels), float64
        The signal.  A planetvib MCAP file holds float32, so its values are
        float32-exact; other formats keep what their file holds.
    tacho : ndarray, shape (n_tacho,), float64, or None
        Tachometer pulse train (dimensionless), if the file has one.
    tacho_rate : float or None
        Sample rate of ``tacho``, Hz.
    labels : dict
        Run labels with their JSON types (eccentricities in µm, speeds in
        rad/s, ...); empty for a planetvib file without them.  A foreign
        file's labels are ``{"source_format": ...}`` plus ``speed_rad_s``
        when the reader was given one.
    scenario : dict or None
        The resolved scenario, if attached.
    truncated : bool
        True if the file was cut short and ``samples`` is what was recovered.
    start_ns : int
        Time of the first sample, integer ns.
    encoders : dict of str to EncoderTrack
        Shaft encoders by name (``{"sun": EncoderTrack(...), ...}``): member,
        lines per revolution, edge times in float64 s from ``start_ns``, and
        the counter clock when known.  Empty for a file without encoders.
        Never part of ``samples``: a model of the signal channels reads a
        recording the same with or without them.

    Examples
    --------
    What every reader returns; a reader of another format builds one
    directly:

    >>> t = np.arange(1000) / 1000.0
    >>> rec = Recording(path="rig.npy", sample_rate=1000.0, channels=["ring2.ax", "ring2.ay"],
    ...                 units=["m/s^2", "m/s^2"],
    ...                 samples=np.column_stack([np.sin(2 * np.pi * 50 * t), np.cos(2 * np.pi * 50 * t)]))
    >>> rec
    Recording('rig.npy', channels=['ring2.ax', 'ring2.ay'], 1000 samples at 1000 Hz = 1.000 s)
    >>> rec.samples.dtype, rec.n_samples, rec.duration
    (dtype('float64'), 1000, 1.0)
    >>> round(float(rec.channel("ring2.ay")[0]), 3)
    1.0
    """

    path: Path
    sample_rate: float
    channels: list[str]
    units: list[str]
    samples: np.ndarray
    tacho: np.ndarray | None = None
    tacho_rate: float | None = None
    labels: dict = field(default_factory=dict)
    scenario: dict | None = None
    truncated: bool = False
    start_ns: int = 0
    encoders: dict[str, EncoderTrack] = field(default_factory=dict)

    def __post_init__(self) -> None:
        # Other readers construct Recordings too: catch a malformed one here,
        # not three stages later.
        object.__setattr__(self, "path", Path(self.path))
        # float64 is the contract with the feature stage, whatever a reader decoded.
        object.__setattr__(self, "samples", np.asarray(self.samples, dtype=np.float64))
        if self.tacho is not None:
            object.__setattr__(self, "tacho", np.asarray(self.tacho, dtype=np.float64))
        if not (np.isfinite(self.sample_rate) and self.sample_rate > 0):
            raise ConfigError("sample_rate", self.sample_rate, "a finite rate in Hz > 0")
        samples = self.samples
        if samples.ndim != 2:
            raise ConfigError("samples", samples.shape, "an ndarray of shape (n_samples, n_channels)")
        if samples.shape[1] != len(self.channels) or len(self.units) != len(self.channels):
            raise ConfigError(
                "channels",
                self.channels,
                f"one name and one unit per column of samples ({samples.shape[1]})",
                hint=f"units={self.units}",
            )
        if self.tacho is not None:
            if self.tacho.ndim != 1:
                raise ConfigError("tacho", self.tacho.shape, "a 1-D ndarray or None")
            if self.tacho_rate is None or not self.tacho_rate > 0:
                raise ConfigError("tacho_rate", self.tacho_rate, "a rate in Hz > 0 when tacho is given")
        encoders = self.encoders if self.encoders is not None else {}
        if not isinstance(encoders, Mapping):
            raise ConfigError("encoders", type(encoders).__name__, "a dict {name: EncoderTrack}")
        for name, track in encoders.items():
            if not isinstance(track, EncoderTrack):
                raise ConfigError(f"encoders[{name!r}]", type(track).__name__, "a planetvib.encoders.EncoderTrack")
            if track.name != name:
                raise ConfigError(f"encoders[{name!r}].name", track.name, f"{name!r}, the key it is stored under")
        object.__setattr__(self, "encoders", dict(encoders))

    @property
    def n_samples(self) -> int:
        """Number of samples per channel."""
        return self.samples.shape[0]

    @property
    def duration(self) -> float:
        """Length of the signal, s (``n_samples / sample_rate``)."""
        return self.n_samples / self.sample_rate

    def channel(self, name: str) -> np.ndarray:
        """One channel's samples.

        Parameters
        ----------
        name : str
            A name from :attr:`channels` (``"ring2.ax"``).

        Returns
        -------
        ndarray, shape (n_samples,), float64
            A contiguous copy, in the channel's unit (see :attr:`units`).

        Raises
        ------
        ConfigError
            If there is no channel of that name; the message lists the names.
        """
        try:
            index = self.channels.index(name)
        except ValueError:
            raise ConfigError(
                "channel", name, f"one of {self.channels}", hint=f"in {self.path.name}"
            ) from None
        return np.ascontiguousarray(self.samples[:, index])

    def __repr__(self) -> str:
        tacho = f", tacho at {self.tacho_rate:g} Hz" if self.tacho is not None else ""
        encoders = f", encoders={sorted(self.encoders)}" if self.encoders else ""
        cut = ", truncated" if self.truncated else ""
        return (
            f"Recording({str(self.path)!r}, channels={self.channels}, {self.n_samples} samples at "
            f"{self.sample_rate:g} Hz = {self.duration:.3f} s{tacho}{encoders}{cut})"
        )


# --- checks shared by every format ------------------------------------------------------


def check_file(path: Any) -> tuple[Path, int]:
    """Return the path and its size in bytes, or raise one clear RecordingError."""
    try:
        p = Path(os.fspath(path))
    except TypeError:
        raise ConfigError("path", path, "a file path (str or os.PathLike)") from None
    try:
        st = p.stat()
    except FileNotFoundError:
        raise RecordingError(p, "no such file") from None
    except OSError as exc:
        raise RecordingError(p, f"cannot access the file: {exc.strerror or exc}") from None
    if stat.S_ISDIR(st.st_mode):
        raise RecordingError(p, "is a directory, not a recording file")
    if not stat.S_ISREG(st.st_mode):
        raise RecordingError(p, "is not a regular file")
    if st.st_size == 0:
        raise RecordingError(p, "is empty (0 bytes), not a recording")
    return p, st.st_size


def open_file(path: Path):
    try:
        return open(path, "rb")
    except OSError as exc:
        raise RecordingError(path, f"cannot open the file: {exc.strerror or exc}") from None


def show_bytes(head: bytes) -> str:
    return f"{head!r} ({head.hex(' ')})"




# --- the options of a foreign file ------------------------------------------------------


@dataclass(frozen=True)
class ReadOptions:
    """What the user says about a file that does not say it itself.

    Built and checked by :func:`make_options`; every format reader takes the
    whole set and uses the options that apply to it (see each reader).

    Attributes
    ----------
    sample_rate : float or None
        Sample rate, Hz, > 0.
    columns : tuple of str or None
        Names for the file's columns, in order, for files without a header.
    channels : dict of str to str, or None
        ``{channel name: source column}``: which columns become channels, in
        this order, and what they are called.
    channel_units : dict of str to str, or None
        ``{channel name: unit}``: the unit a channel's column is recorded
        in, one of :data:`ACCELERATION_UNITS`; the channel is converted to
        m/s^2 on read.
    variable : str or None
        Which array of a MATLAB file holds the signal.
    time_column : str or None
        Which column of a CSV file holds the time, s.
    speed_rad_s : float or None
        Input speed, rad/s, recorded in the labels as ``speed_rad_s``.
    topic : str or None
        Which MCAP topic to read, when a file has several IMU topics.
    joints : dict of str to str, or None
        ``{joint name: member}``: the ``sensor_msgs/msg/JointState`` joints
        of an MCAP file whose angles become encoders, named by the member.
    encoders : dict of str to str, or None
        ``{encoder name: column}``: the CSV columns that hold encoder edge
        times in s; the name is also the member the encoder sits on.
    encoder_lines : int or None
        Lines per revolution of those encoders: of the real encoder behind
        an edge-time column (required with ``encoders``), or of the virtual
        encoder made from a joint's angle (default 1024).
    """

    sample_rate: float | None = None
    columns: tuple[str, ...] | None = None
    channels: dict[str, str] | None = None
    variable: str | None = None
    time_column: str | None = None
    speed_rad_s: float | None = None
    topic: str | None = None
    joints: dict[str, str] | None = None
    encoders: dict[str, str] | None = None
    encoder_lines: int | None = None
    channel_units: dict[str, str] | None = None


def _positive(name: str, value: Any, what: str) -> float | None:
    if value is None:
        return None
    try:
        number = float(value)
    except (TypeError, ValueError):
        number = math.nan
    if isinstance(value, bool) or not (math.isfinite(number) and number > 0):
        raise ConfigError(name, value, f"a finite {what} > 0, or None")
    return number


def _name(name: str, value: Any) -> str | None:
    if value is None:
        return None
    if not isinstance(value, str) or not value:
        raise ConfigError(name, value, "a non-empty string, or None")
    return value


def make_options(
    *,
    sample_rate: float | None = None,
    columns: Sequence[str] | None = None,
    channels: Mapping[str, str] | None = None,
    variable: str | None = None,
    time_column: str | None = None,
    speed_rad_s: float | None = None,
    topic: str | None = None,
    joints: Mapping[str, str] | None = None,
    encoders: Mapping[str, str] | None = None,
    encoder_lines: int | None = None,
    channel_units: Mapping[str, str] | None = None,
) -> ReadOptions:
    """Check the reader options once, whatever the format.

    Parameters are those of :func:`~planetvib.data.read_recording`.

    Returns
    -------
    ReadOptions

    Raises
    ------
    ConfigError
        Naming the option by its keyword (``sample_rate``), the value
        received and what is allowed.
    """
    if columns is not None:
        if isinstance(columns, str) or not isinstance(columns, Sequence):
            raise ConfigError(
                "columns", columns, "a list of column names", hint=f"[{columns!r}] for one"
            )
        columns = tuple(columns)
        if not columns or not all(isinstance(c, str) and c for c in columns):
            raise ConfigError("columns", list(columns), "a non-empty list of non-empty strings")
        if len(set(columns)) != len(columns):
            raise ConfigError("columns", list(columns), "unique names")
    if channels is not None:
        if not isinstance(channels, Mapping):
            raise ConfigError(
                "channels",
                channels,
                "a dict {channel name: source column}",
                hint='e.g. {"ring2.ax": "a1"}',
            )
        channels = dict(channels)
        if not channels or not all(
            isinstance(k, str) and k and isinstance(v, str) and v for k, v in channels.items()
        ):
            raise ConfigError(
                "channels", channels, "a non-empty dict of non-empty strings NAME -> COLUMN"
            )
    joints = _mapping("joints", joints, "{joint name: member}", '{"input_shaft": "sun"}')
    if joints is not None and len(set(joints.values())) != len(joints):
        raise ConfigError(
            "joints", joints, "one joint per member", hint="each member's encoder is named by the member"
        )
    encoders = _mapping("encoders", encoders, "{encoder name: column}", '{"sun": "t_sun"}')
    if encoder_lines is not None:
        if isinstance(encoder_lines, bool) or not isinstance(encoder_lines, (int, np.integer)) or encoder_lines < 1:
            raise ConfigError(
                "encoder_lines", encoder_lines, "an integer number of lines per revolution >= 1, or None"
            )
        encoder_lines = int(encoder_lines)
    channel_units = _channel_units(channel_units, channels)
    return ReadOptions(
        sample_rate=_positive("sample_rate", sample_rate, "sample rate in Hz"),
        columns=columns,
        channels=channels,
        variable=_name("variable", variable),
        time_column=_name("time_column", time_column),
        speed_rad_s=_positive("speed_rad_s", speed_rad_s, "speed in rad/s"),
        topic=_name("topic", topic),
        joints=joints,
        encoders=encoders,
        encoder_lines=encoder_lines,
        channel_units=channel_units,
    )


def _units_expected() -> str:
    return "a unit of acceleration: one of " + ", ".join(ACCELERATION_UNITS) + f" (converted to {SI_ACCELERATION})"


def _channel_units(value: Any, channels: Mapping[str, str] | None) -> dict[str, str] | None:
    """``channel_units`` checked: known units, and channels that ``channels`` (when given) reads."""
    units = _mapping("channel_units", value, "{channel name: unit}", '{"ring2.tan0": "g"}')
    if units is None:
        return None
    for name, unit in units.items():
        if unit not in ACCELERATION_UNITS:
            raise ConfigError(f"channel_units[{name!r}]", unit, _units_expected())
    if channels is not None:
        signals = [n for n in channels if n != TACHO_NAME]
        extra = [n for n in units if n not in signals]
        if extra:
            raise ConfigError(f"channel_units[{extra[0]!r}]", units[extra[0]],
                              f"the unit of a signal channel that channels= reads: {signals}")
    tacho = [n for n in units if n.lower() == TACHO_NAME]
    if channels is None and tacho:
        raise ConfigError(f"channel_units[{tacho[0]!r}]", units[tacho[0]],
                          "the unit of a signal channel (the tachometer is a pulse train, not an acceleration)")
    return units


def convert_acceleration(values: np.ndarray, unit: str) -> np.ndarray:
    """``values`` recorded in ``unit`` (one of :data:`ACCELERATION_UNITS`) in m/s^2, float64.

    Examples
    --------
    >>> convert_acceleration(np.array([1.0, -0.5]), "g")
    array([ 9.80665  , -4.903325])
    >>> convert_acceleration(np.array([1500.0]), "mm/s^2")
    array([1.5])
    """
    multiplier, divisor = ACCELERATION_UNITS[unit]
    return np.asarray(values, dtype=np.float64) * multiplier / divisor


def _mapping(name: str, value: Any, what: str, example: str) -> dict[str, str] | None:
    if value is None:
        return None
    if not isinstance(value, Mapping):
        raise ConfigError(
            name,
            value,
            f"a dict {what}",
            hint=f"e.g. {example}",
        )
    value = dict(value)
    if not value or not all(isinstance(k, str) and k and isinstance(v, str) and v for k, v in value.items()):
        raise ConfigError(name, value, "a non-empty dict of non-empty strings NAME -> VALUE")
    return value


def missing_rate(path: Path, why: str) -> ConfigError:
    """The error for a file that does not give its sample rate when none was passed."""
    return ConfigError(
        "sample_rate",
        None,
        f"the sample rate in Hz, because {path} {why}",
        hint="give it: sample_rate=HZ",
    )


def foreign_labels(source_format: str, options: ReadOptions) -> dict:
    """Labels of a foreign file: where it came from, and the speed if the user gave it."""
    labels: dict[str, Any] = {"source_format": source_format}
    if options.speed_rad_s is not None:
        labels["speed_rad_s"] = options.speed_rad_s
    return labels


def default_names(count: int, options: ReadOptions, path: Path, *, what: str = "columns") -> list[str]:
    """Column names for a file without any: ``columns=`` if given, else ``ch0, ch1, ...``."""
    if options.columns is None:
        return [f"ch{i}" for i in range(count)]
    if len(options.columns) != count:
        raise ConfigError(
            "columns",
            list(options.columns),
            f"{count} names, one per column of {path} ({count} {what})",
        )
    return list(options.columns)


def resolve_column(path: Path, names: Sequence[str], column: str, *, field: str) -> int:
    """Index of ``column`` among ``names``: by name, or by 0-based position if all digits.

    A position is accepted so that ``channels={"ring2.ax": "0"}`` works on a
    file whose columns have no names; a column that is really called ``"0"`` wins.

    Raises
    ------
    ConfigError
        Naming the option and listing the columns the file has.
    """
    try:
        return list(names).index(column)
    except ValueError:
        pass
    if column.isdigit() and int(column) < len(names):
        return int(column)
    raise ConfigError(
        field,
        column,
        f"one of the columns of {path}: {list(names)}",
        hint="or a 0-based column position",
    )


@dataclass(frozen=True)
class Selection:
    """Which source columns become which channels, and which is the tachometer.

    Attributes
    ----------
    channels : list of (str, int)
        Channel name and source column index, in channel order.
    tacho : int or None
        Source column index of the tachometer.
    """

    channels: list[tuple[str, int]] = field(default_factory=list)
    tacho: int | None = None

    @property
    def used(self) -> list[int]:
        """Source columns that are read, channels first, then the tachometer."""
        return [i for _, i in self.channels] + ([] if self.tacho is None else [self.tacho])


def select_columns(
    path: Path, names: Sequence[str], options: ReadOptions, *, exclude: Sequence[int] = ()
) -> Selection:
    """Apply ``channels={NAME: COLUMN}`` and find the tachometer.

    Without ``channels`` every column except ``exclude`` (a time column) and
    the tachometer becomes a channel under its own name.  With it, exactly
    the named columns do, in the mapping's order, renamed.  The tachometer is
    the column mapped to the name ``tacho``, else a column called ``tacho``
    (any case); it is never also a channel.

    Raises
    ------
    ConfigError
        If a mapped column does not exist (the message lists the columns).
    RecordingError
        If no signal column is left.
    """
    mapping = options.channels
    if mapping is not None and TACHO_NAME in mapping:
        tacho = resolve_column(
            path, names, mapping[TACHO_NAME], field=f"channels[{TACHO_NAME!r}]"
        )
    else:
        found = [i for i, n in enumerate(names) if n.lower() == TACHO_NAME and i not in exclude]
        tacho = found[0] if found else None
    if mapping is None:
        chosen = [(n, i) for i, n in enumerate(names) if i not in exclude and i != tacho]
    else:
        chosen = [
            (name, resolve_column(path, names, column, field=f"channels[{name!r}]"))
            for name, column in mapping.items()
            if name != TACHO_NAME
        ]
        if TACHO_NAME not in mapping and tacho in {i for _, i in chosen}:
            tacho = None  # the user mapped the "tacho" column to a channel: it is one
    if not chosen:
        raise RecordingError(
            path,
            f"has no signal column left to read: its columns are {list(names)}"
            + ("" if tacho is None else f", of which {names[tacho]!r} is the tachometer"),
        )
    return Selection(channels=chosen, tacho=tacho)


def _converted_units(path: Path, selection: Selection, units: Sequence[str], options: ReadOptions) -> list[str]:
    """The channels' units after ``channel_units``: m/s^2 where converted, else as the file records them.

    A unit the file itself declares (a ROS 2 Imu's m/s^2 or rad/s) is a fact: ``channel_units`` may
    only repeat it.  A file's ``"unknown"`` or ``"FS"`` (the number as recorded) takes any unit of
    :data:`ACCELERATION_UNITS`.
    """
    given = options.channel_units or {}
    names = [name for name, _ in selection.channels]
    extra = [n for n in given if n not in names]
    if extra:
        raise ConfigError(f"channel_units[{extra[0]!r}]", given[extra[0]],
                          f"the unit of one of the channels of {path}: {names}")
    out = []
    for name, i in selection.channels:
        declared = units[i]
        if name in given and declared not in (UNKNOWN_UNIT, FULL_SCALE_UNIT, given[name]):
            raise ConfigError(f"channel_units[{name!r}]", given[name],
                              f"{declared!r}, the unit {path} records for it, or no unit",
                              hint="a unit the file declares is not converted again")
        out.append(SI_ACCELERATION if name in given else declared)
    return out


def build_recording(
    path: Path,
    *,
    source_format: str,
    columns: Sequence[np.ndarray],
    units: Sequence[str],
    selection: Selection,
    sample_rate: float,
    options: ReadOptions,
    start_ns: int = 0,
    truncated: bool = False,
    encoders: Mapping[str, EncoderTrack] | None = None,
) -> Recording:
    """The :class:`Recording` of a foreign file, from its columns and a :class:`Selection`.

    Parameters
    ----------
    path : pathlib.Path
        The file.
    source_format : str
        ``"csv"``, ``"wav"``, ... (stored as the label ``source_format``).
    columns : sequence of ndarray, each shape (n,)
        The source columns in the file's order; only those in ``selection``
        are read (others may be placeholders).
    units : sequence of str
        Unit of each source column.
    selection : Selection
        Which columns become which channels, and the tachometer.
    sample_rate : float
        Hz; also the tachometer's rate (it is a column of the same table).
    options : ReadOptions
        For the labels (``speed_rad_s``).
    start_ns : int, optional
        Time of the first sample, integer ns.
    truncated : bool, optional
        The file was cut short and this is what was recovered.
    encoders : dict of str to EncoderTrack, optional
        The file's shaft encoders, by name.

    Returns
    -------
    Recording
        The channels of ``options.channel_units`` converted to m/s^2
        (:func:`convert_acceleration`), their unit ``"m/s^2"``.

    Raises
    ------
    RecordingError
        If the file holds no samples.
    ConfigError
        If ``options.channel_units`` names a channel the selection does not
        read, or contradicts a unit the file declares.
    """
    n = len(columns[selection.channels[0][1]])
    if n == 0:
        raise RecordingError(path, "holds no samples")
    samples = np.empty((n, len(selection.channels)), dtype=np.float64)
    for j, (_, i) in enumerate(selection.channels):
        samples[:, j] = columns[i]  # any numeric dtype -> float64 in the one copy
    channel_units = _converted_units(path, selection, units, options)
    for j, (name, _) in enumerate(selection.channels):
        if name in (options.channel_units or {}):
            samples[:, j] = convert_acceleration(samples[:, j], options.channel_units[name])
    tacho = None if selection.tacho is None else np.array(columns[selection.tacho], dtype=np.float64)
    return Recording(
        path=path,
        sample_rate=sample_rate,
        channels=[name for name, _ in selection.channels],
        units=channel_units,
        samples=samples,
        tacho=tacho,
        tacho_rate=None if tacho is None else sample_rate,
        labels=foreign_labels(source_format, options),
        truncated=truncated,
        start_ns=int(start_ns),
        encoders=dict(encoders or {}),
    )
