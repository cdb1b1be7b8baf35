"""Writing a run to MCAP: one file per run, renamed into place when complete.

Layout of a file (MCAP spec, https://mcap.dev/spec; record order as written):

1. Header record, profile ``ros2``, library ``planetvib/<version> mcap-python/<version>``.
2. Metadata record :data:`~._schema.METADATA_NAME` (the labels) and the
   attachment :data:`~._schema.SCENARIO_ATTACHMENT`, both *before* the first
   chunk, so that a file cut short still says what run it was.
3. Chunks (compressed; each closed once it holds ``chunk_s`` seconds of
   signal, 0.25 s by default, or ``chunk_size`` bytes uncompressed, 1 MiB,
   whichever comes first: see "Chunk size" below) holding the Schemas,
   the Channel records of :data:`~._schema.SIGNAL_TOPIC`,
   :data:`~._schema.TACHO_TOPIC` and one ``/encoders/<name>`` per shaft
   encoder, and the blocks, in time order: a signal block, then the
   tachometer and encoder blocks of the same stretch, so that a chunk holds
   all that was measured in its stretch.  Each block's MCAP ``log_time`` and
   ``publish_time`` equal its header stamp.
4. Summary (schemas, channels, statistics, chunk, attachment and metadata
   indexes), Footer, closing magic, all written by ``mcap.writer.Writer``.

Channel metadata (strings, as MCAP requires): ``channel_names`` and ``units``,
comma-separated and in sample order; ``sample_rate_hz``; and
``offered_qos_profiles`` left empty, which rosbag2 reads as the default QoS.
An encoder channel has ``encoder`` (its name), ``member``, ``lines_per_rev``
and ``clock_hz`` (empty without a counter clock) instead of the first three.

Encoders: the edge times of :class:`~planetvib.encoders.EncoderTrack` are
seconds from the recording's start, the time of the first signal sample; the
file stores them as counter ticks (``rint(times * clock_hz)``, exact for the
times a counter gives) counted from that start, or as float64 seconds for a
track without a clock (``planetvib_msgs/msg/EncoderBlock``, see
:mod:`._schema`).

Labels: every label under its own key as a string (``str`` values as they are,
anything else as JSON) so that Foxglove and ``mcap info`` show them, plus the
whole dict as JSON under ``labels_json``, from which planetvib reads them back
with their types.  ``planetvib_version`` is added to the labels unless the
caller gave one.

Chunk size: a reader of a file cut short (a copy interrupted, a disk full, a
recorder killed) keeps the complete chunks before the cut, so a cut loses at
most the chunk it falls in.  Chunks are therefore bounded in *time*: the
writer closes the open chunk before a signal block that would take it past
``chunk_s`` seconds of signal, whatever the channels, rates and encoders
make of the bytes (a default ``planetvib simulate`` run, 3 channels, the
tachometer and 2 encoders of 1024 lines at 121 rad/s, writes ~0.75 MB/s: a
1 MiB chunk held 1.4 s of it, and 2.6 s of a run without encoders).  With
the default 0.1 s blocks of :func:`write_recording` a chunk holds 0.2 s, so
a cut loses at most 0.2 s of signal.  ``chunk_size`` stays as a cap on the
bytes held in memory (64 channels at 25.6 kHz fill 1 MiB in 0.16 s).
Measured with ``python bench/read.py --chunks`` (old 1 MiB chunks against
the 0.25 s rule, same run, same files; figures in the bench's docstring):
the files grow by 0.34 % and read in 0.93x-1.10x the time (two runs: the
run-to-run noise).  An mcap library without ``Writer.flush`` (before 1.6)
cannot close a chunk on demand; there
the chunk is bounded in bytes instead, by the bytes of ``chunk_s`` of the
signal alone (tachometer and encoders only make such a chunk shorter).

Compression defaults to zstd.  Measured on a 60 s, 3-channel, 25.6 kHz run
with a tachometer (the sensor model's noise makes the float32 mantissas nearly
incompressible): zstd writes 72 % of the raw bytes, lz4 77 % and none 100 %,
because the tachometer's pulse train compresses to almost nothing while the
signal shrinks by only ~6 % with zstd and not at all with lz4; zstd still
decompresses at several hundred MB/s, so reading stays fast.  zstd is also
the MCAP library's default and every MCAP reader (Foxglove, rosbag2, the
``mcap`` CLI) supports it.
"""

from __future__ import annotations

import json
import math
import operator
import os
import re
from fractions import Fraction
from pathlib import Path
from types import TracebackType
from typing import Any, Mapping, Sequence

import numpy as np
from mcap.writer import LIBRARY_IDENTIFIER, CompressionType
from mcap.writer import Writer as _McapWriter

from planetvib import __version__
from planetvib.encoders import EncoderTrack
from planetvib.errors import ConfigError, RecordingError

from ._schema import (
    CHANNEL_NAMES_KEY,
    CLOCK_KEY,
    ENCODER_NAME_KEY,
    ENCODER_SCHEMA_NAME,
    ENCODER_SCHEMA_TEXT,
    ENCODER_TOPIC_PREFIX,
    LABELS_JSON_KEY,
    LINES_KEY,
    MEMBER_KEY,
    MESSAGE_ENCODING,
    METADATA_NAME,
    PROFILE,
    QOS_KEY,
    SAMPLE_RATE_KEY,
    SCENARIO_ATTACHMENT,
    SCENARIO_MEDIA_TYPE,
    SCHEMA_ENCODING,
    SCHEMA_NAME,
    SCHEMA_TEXT,
    SIGNAL_FRAME_ID,
    SIGNAL_TOPIC,
    TACHO_CHANNEL_NAME,
    TACHO_FRAME_ID,
    TACHO_TOPIC,
    TACHO_UNIT,
    UNITS_KEY,
    VERSION_KEY,
    encode_block,
    encode_encoder_block,
)

__all__ = ["RecordingWriter", "write_recording", "DEFAULT_COMPRESSION", "DEFAULT_CHUNK_SIZE", "DEFAULT_CHUNK_S"]

DEFAULT_COMPRESSION = "zstd"
"""Chunk compression unless told otherwise (see the module docstring for why)."""

DEFAULT_CHUNK_SIZE = 1 << 20
"""Largest uncompressed chunk, bytes: 1 MiB, the MCAP library's default (a cap on memory;
:data:`DEFAULT_CHUNK_S` is what bounds a chunk in practice)."""

DEFAULT_CHUNK_S = 0.25
"""Most seconds of signal in one chunk: what a file cut short loses at most (module docstring)."""

# mcap >= 1.6: Writer.flush() closes the open chunk (older: chunks bounded in bytes only)
_CAN_CLOSE_CHUNK = callable(getattr(_McapWriter, "flush", None))

DEFAULT_BLOCK_SIZE = 2560
"""Samples per block in :func:`write_recording`: 0.1 s at 25.6 kHz."""

_COMPRESSIONS = {"zstd": CompressionType.ZSTD, "lz4": CompressionType.LZ4, "none": CompressionType.NONE}
_NS_PER_S = 1_000_000_000
_MAX_START_NS = 2**31 * _NS_PER_S  # int32 seconds in builtin_interfaces/Time
# A ROS 2 name token (design article "Topic and Service name mapping to DDS"):
# letters, digits and underscores, not starting with a digit.
_ROS_TOKEN = re.compile(r"[A-Za-z][A-Za-z0-9_]*")


def _json_default(value: Any) -> Any:
    # numpy scalars and arrays turn up in labels computed by the simulation;
    # store them as the Python values they stand for.
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, Path):
        return str(value)
    raise TypeError(f"{type(value).__name__} is not JSON serialisable")


def _check_rate(field: str, value: Any) -> float:
    try:
        rate = float(value)
    except (TypeError, ValueError):
        rate = math.nan
    if not (math.isfinite(rate) and rate > 0):
        raise ConfigError(field, value, "a finite sample rate in Hz > 0")
    return rate


def _check_chunk_s(value: Any) -> float:
    is_number = isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool)
    seconds = float(value) if is_number else math.nan
    if not (math.isfinite(seconds) and seconds > 0):
        raise ConfigError("chunk_s", value, "a finite number of seconds > 0, or None for chunks bounded in bytes only")
    return seconds


def _check_names(field: str, names: Any, count: int | None = None) -> list[str]:
    if isinstance(names, str) or not isinstance(names, Sequence):
        raise ConfigError(field, names, "a list of strings", hint=f"pass {field}=[{names!r}] for one")
    names = list(names)
    if not names or not all(isinstance(n, str) and n for n in names):
        raise ConfigError(field, names, "a non-empty list of non-empty strings")
    if any("," in n for n in names):
        raise ConfigError(
            field, names, "names without commas", hint="the channel metadata joins them with ','"
        )
    if count is not None and len(names) != count:
        raise ConfigError(field, names, f"{count} entries, one per channel")
    return names


def _label_metadata(labels: Mapping[str, Any]) -> dict[str, str]:
    if not isinstance(labels, Mapping):
        raise ConfigError("labels", labels, "a dict of label name -> value")
    if LABELS_JSON_KEY in labels:
        raise ConfigError(
            "labels", sorted(labels), f"no label named {LABELS_JSON_KEY!r}", hint="that key is reserved"
        )
    for key in labels:
        if not isinstance(key, str) or not key:
            raise ConfigError("labels", key, "label names that are non-empty strings")
    full = dict(labels)
    full.setdefault(VERSION_KEY, __version__)
    try:
        # Round-trip once so that what is stored (and read back) is plain JSON
        # types, whatever numpy scalars the caller passed.
        plain = json.loads(json.dumps(full, default=_json_default))
    except (TypeError, ValueError) as exc:
        raise ConfigError(
            "labels", labels, "JSON-serialisable values (numbers, strings, lists, dicts)", hint=str(exc)
        ) from None
    record = {k: v if isinstance(v, str) else json.dumps(v) for k, v in plain.items()}
    record[LABELS_JSON_KEY] = json.dumps(plain)
    return record


def _start_ns(field: str, value: Any) -> int:
    try:
        start = operator.index(value)
    except TypeError:
        raise ConfigError(field, value, "an integer number of nanoseconds") from None
    if not 0 <= start < _MAX_START_NS:
        # MCAP log_time is a uint64 and the header stamp keeps int32 seconds.
        raise ConfigError(field, value, f"0 <= {field} < {_MAX_START_NS} ns (2**31 s)")
    return start


def _offset_ns(count: int, rate: float) -> int:
    """Time of sample ``count`` after a block start, ns, rounded to the nearest ns.

    Exact rational arithmetic so that long runs do not drift.
    """
    return round(Fraction(count * _NS_PER_S) / Fraction(rate))


class _Stream:
    """Bookkeeping of one topic: its channel id, rate and where the next block must start."""

    def __init__(self, channel_id: int, rate: float, n_channels: int, frame_id: str, topic: str):
        self.channel_id = channel_id
        self.rate = rate
        self.n_channels = n_channels
        self.frame_id = frame_id
        self.topic = topic
        self.sequence = 0
        self.next_ns: float | None = None


class _EncoderStream:
    """Bookkeeping of one encoder topic: its channel, what it measures, where it stands."""

    def __init__(self, channel_id: int, name: str, member: str, lines: int, clock_hz: float | None):
        self.channel_id = channel_id
        self.name = name
        self.member = member
        self.lines = lines
        self.clock_hz = clock_hz
        self.topic = ENCODER_TOPIC_PREFIX + name
        self.sequence = 0
        self.last_stamp: int | None = None
        self.last_edge: float | None = None


def _check_encoder_name(field: str, name: Any) -> str:
    if not isinstance(name, str) or not _ROS_TOKEN.fullmatch(name):
        raise ConfigError(
            field,
            name,
            "an encoder name of letters, digits and underscores that starts with a letter",
            hint="it becomes the ROS 2 topic /encoders/<name>",
        )
    return name


class RecordingWriter:
    """Write one run to an MCAP file, atomically.

    The file is written to ``.<name>.tmp-<pid>`` beside ``path``; :meth:`finish`
    flushes and fsyncs it and renames it onto ``path`` (``os.replace``, which
    replaces an older file of that name), so ``path`` never holds half a run.
    :meth:`abort`, or an exception inside a ``with`` block, deletes the
    temporary file; a writer that is neither finished nor aborted leaves it
    behind, as a crash would, and ``path`` untouched.

    Parameters
    ----------
    path : str or os.PathLike
        Final file name; its directory must exist.
    sample_rate : float
        Sample rate of the signal channels, Hz, > 0.
    channels : list of str
        Channel names, in column order (``["ring2.alpha_z", "ring2.ax", "ring2.ay"]``).
        No commas.
    units : list of str
        Unit of each channel (``["rad/s^2", "m/s^2", "m/s^2"]``), same length.
    labels : dict
        Label name -> JSON-serialisable value (µm, rad, rad/s, N·m: the names
        should carry the units, ``eccentricity_um``).  ``labels_json`` is
        reserved; ``planetvib_version`` is added unless given.
    scenario_json : str, optional
        The resolved scenario as JSON text, stored as the ``scenario.json``
        attachment.
    tacho_rate : float, optional
        Sample rate of the tachometer, Hz; default ``sample_rate``.  The
        ``/tacho`` channel appears only if :meth:`write_tacho` is called.
    chunk_size : int, optional
        Largest uncompressed MCAP chunk, bytes (default 1 MiB).
    chunk_s : float or None, optional
        Most seconds of signal per chunk (default 0.25): the open chunk is
        closed before a signal block that would take it past ``chunk_s``
        (a block longer than that gets a chunk of its own).  A file cut
        short loses at most one chunk.  None: chunks bounded by
        ``chunk_size`` alone (the behaviour before 0.25 s chunks).
    compression : {"zstd", "lz4", "none"}, optional
        Chunk compression, default ``"zstd"`` (see the module docstring).
    start_ns : int, optional
        The recording's start, integer ns: the time of the first signal
        sample, from which encoder edge times count.  Default: the start of
        the first signal block; needed only to write encoder blocks before
        any signal block.

    Examples
    --------
    A run streamed block by block as it is measured, with a shaft encoder on
    the sun (its edges are written with the signal block of their stretch),
    and read back:

    >>> import pathlib, tempfile
    >>> from planetvib.data import read_recording
    >>> t = np.arange(300) / 1000.0
    >>> x = np.column_stack([np.sin(2 * np.pi * 50 * t), np.cos(2 * np.pi * 50 * t)])
    >>> with tempfile.TemporaryDirectory() as folder:
    ...     path = pathlib.Path(folder) / "run.mcap"
    ...     with RecordingWriter(path, sample_rate=1000.0, channels=["ring2.ax", "ring2.ay"],
    ...                          units=["m/s^2", "m/s^2"], labels={"severity": "none"}) as w:
    ...         w.add_encoder("sun", member="sun", lines_per_rev=4)
    ...         for k in range(3):  # three contiguous blocks of 0.1 s
    ...             w.write_block(x[100 * k : 100 * (k + 1)], start_ns=k * 100_000_000)
    ...             w.write_encoder_block("sun", np.array([0.025, 0.075]) + 0.1 * k, k * 100_000_000)
    ...     rec = read_recording(path)
    >>> rec.channels, rec.sample_rate, rec.n_samples
    (['ring2.ax', 'ring2.ay'], 1000.0, 300)
    >>> rec.labels["severity"], rec.encoders["sun"].n_edges
    ('none', 6)
    >>> bool((rec.samples == x.astype(np.float32)).all())  # stored as float32
    True
    """

    def __init__(
        self,
        path: str | os.PathLike,
        *,
        sample_rate: float,
        channels: list[str],
        units: list[str],
        labels: dict,
        scenario_json: str | None = None,
        tacho_rate: float | None = None,
        chunk_size: int = DEFAULT_CHUNK_SIZE,
        compression: str = DEFAULT_COMPRESSION,
        start_ns: int | None = None,
        chunk_s: float | None = DEFAULT_CHUNK_S,
    ):
        self.path = Path(path)
        self.sample_rate = _check_rate("sample_rate", sample_rate)
        self.channels = _check_names("channels", channels)
        if len(set(self.channels)) != len(self.channels):
            raise ConfigError("channels", channels, "unique names")
        self.units = _check_names("units", units, count=len(self.channels))
        self._metadata = _label_metadata(labels)
        if scenario_json is not None:
            if not isinstance(scenario_json, str):
                raise ConfigError(
                    "scenario_json",
                    type(scenario_json).__name__,
                    "JSON text (str) or None",
                    hint="serialise the scenario with its to_json() first",
                )
            try:
                json.loads(scenario_json)
            except ValueError as exc:
                raise ConfigError(
                    "scenario_json", scenario_json[:60], "valid JSON text", hint=str(exc)
                ) from None
        self._scenario = scenario_json
        self.tacho_rate = self.sample_rate if tacho_rate is None else _check_rate("tacho_rate", tacho_rate)
        if isinstance(chunk_size, bool) or not isinstance(chunk_size, int) or chunk_size < 1:
            raise ConfigError("chunk_size", chunk_size, "an integer number of bytes >= 1")
        self.chunk_size = chunk_size
        self.chunk_s = None if chunk_s is None else _check_chunk_s(chunk_s)
        self._chunk_start_ns: int | None = None  # first signal sample of the open chunk
        if compression not in _COMPRESSIONS:
            raise ConfigError("compression", compression, f"one of {sorted(_COMPRESSIONS)}")
        self.compression = compression
        self.start_ns = None if start_ns is None else _start_ns("start_ns", start_ns)
        self._encoders: dict[str, _EncoderStream] = {}
        self._encoder_schema_id: int | None = None
        self.temp_path = self.path.with_name(f".{self.path.name}.tmp-{os.getpid()}")
        self._file = None
        self._writer: _McapWriter | None = None
        self._signal: _Stream | None = None
        self._tacho: _Stream | None = None
        self._state = "new"

    # --- life cycle ---------------------------------------------------------

    def start(self) -> "RecordingWriter":
        """Create the temporary file and write the header, labels and scenario.

        Returns
        -------
        RecordingWriter
            ``self``, so that ``w = RecordingWriter(...).start()`` reads well.

        Raises
        ------
        RecordingError
            If the directory does not exist or the file cannot be created.
        """
        if self._state != "new":
            raise RecordingError(self.path, f"start() called on a writer that is already {self._state}")
        parent = self.path.parent
        if not parent.is_dir():
            raise RecordingError(self.path, f"cannot write: directory {str(parent)!r} does not exist")
        try:
            self._file = open(self.temp_path, "wb")
            writer = _McapWriter(
                self._file,
                chunk_size=self._mcap_chunk_size(),
                compression=_COMPRESSIONS[self.compression],
            )
            writer.start(profile=PROFILE, library=f"planetvib/{__version__} {LIBRARY_IDENTIFIER}")
            self._schema_id = writer.register_schema(SCHEMA_NAME, SCHEMA_ENCODING, SCHEMA_TEXT.encode())
            channel_id = writer.register_channel(
                SIGNAL_TOPIC,
                MESSAGE_ENCODING,
                self._schema_id,
                self._channel_metadata(self.channels, self.units, self.sample_rate),
            )
            # Before any chunk: a file cut short keeps its labels and scenario.
            writer.add_metadata(METADATA_NAME, self._metadata)
            if self._scenario is not None:
                # Times 0: the same run gives the same bytes, whenever it is written.
                writer.add_attachment(0, 0, SCENARIO_ATTACHMENT, SCENARIO_MEDIA_TYPE, self._scenario.encode())
        except OSError as exc:
            self._discard()
            raise RecordingError(self.path, f"cannot write {self.temp_path.name}: {exc}") from exc
        except BaseException:
            self._discard()
            raise
        self._writer = writer
        self._signal = _Stream(
            channel_id, self.sample_rate, len(self.channels), SIGNAL_FRAME_ID, SIGNAL_TOPIC
        )
        self._state = "started"
        return self

    def finish(self) -> Path:
        """Write the summary and footer, fsync, and rename the file into place.

        Returns
        -------
        pathlib.Path
            The final path.

        Raises
        ------
        RecordingError
            If writing or renaming fails; the temporary file is removed.
        """
        self._require_started("finish")
        try:
            self._writer.finish()
            self._file.flush()
            os.fsync(self._file.fileno())
            self._file.close()
            os.replace(self.temp_path, self.path)
        except OSError as exc:
            self._discard()
            self._state = "aborted"
            raise RecordingError(self.path, f"cannot finish writing: {exc}") from exc
        except BaseException:
            self._discard()
            self._state = "aborted"
            raise
        self._fsync_directory()
        self._state = "finished"
        self._file = None
        self._writer = None
        return self.path

    def abort(self) -> None:
        """Discard the run: close and delete the temporary file.  Idempotent."""
        if self._state == "finished":
            return
        self._discard()
        self._state = "aborted"

    def __enter__(self) -> "RecordingWriter":
        if self._state == "new":
            self.start()
        return self

    def __exit__(
        self, exc_type: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        if exc_type is not None:
            self.abort()
        elif self._state == "started":
            self.finish()

    # --- data ---------------------------------------------------------------

    def write_block(self, samples: np.ndarray, start_ns: int) -> None:
        """Append one block of the signal to ``/ring2/accel``.

        Parameters
        ----------
        samples : ndarray, shape (n, n_channels)
            Samples in the channels' units, n >= 1; stored as float32.  A 1-D
            array is accepted when there is one channel.
        start_ns : int
            Time of the block's first sample, integer ns, 0 <= start_ns < 2**31 s.
            Must continue the previous block: ``previous start + n_previous /
            sample_rate`` within half a sample.

        Raises
        ------
        ConfigError
            On a wrong shape, an empty block or a gap or overlap with the previous block.
        """
        self._write("samples", samples, start_ns, self._signal_stream())

    def write_tacho(self, samples: np.ndarray, start_ns: int) -> None:
        """Append one block of the tachometer signal to ``/tacho``.

        Parameters
        ----------
        samples : ndarray, shape (n,)
            Tachometer samples (dimensionless pulse train), n >= 1; stored as float32.
        start_ns : int
            Time of the first sample, integer ns; contiguous with the previous
            tachometer block at ``tacho_rate``, as for :meth:`write_block`.

        Raises
        ------
        ConfigError
            On a wrong shape, an empty block or a gap or overlap.
        """
        samples = np.asarray(samples)
        if samples.ndim != 1:
            raise ConfigError("samples", samples.shape, "a 1-D tachometer array of shape (n,)")
        self._write("samples", samples[:, None], start_ns, self._tacho_stream())

    def add_encoder(self, name: str, *, member: str, lines_per_rev: int, clock_hz: float | None = None) -> None:
        """Register a shaft encoder: its topic ``/encoders/<name>`` and channel metadata.

        Parameters
        ----------
        name : str
            Encoder name: letters, digits, underscores, starting with a letter
            (a ROS 2 name token); usually the member (``sun``, ``ring1``).
        member : str
            The member the encoder sits on.
        lines_per_rev : int
            Lines (marks) per revolution, >= 1.
        clock_hz : float or None
            The counter clock that timed the edges, Hz; None stores the edge
            times as float64 seconds.

        Raises
        ------
        ConfigError
            On an invalid name, member, line count or clock, or a name that
            is already registered.
        """
        self._require_started("add_encoder")
        name = _check_encoder_name("name", name)
        if name in self._encoders:
            raise ConfigError("name", name, f"a new encoder name, not one of {sorted(self._encoders)}")
        # EncoderTrack checks member, lines and clock the one way every stage does.
        spec = EncoderTrack(member=member, lines_per_rev=lines_per_rev, times=(), clock_hz=clock_hz, name=name)
        if "\x00" in spec.member:
            raise ConfigError("member", member, "a member name without NUL characters")
        if spec.lines_per_rev > 0xFFFFFFFF:
            raise ConfigError("lines_per_rev", lines_per_rev, "at most 2**32 - 1 lines (a uint32)")
        if self._encoder_schema_id is None:
            self._encoder_schema_id = self._writer.register_schema(
                ENCODER_SCHEMA_NAME, SCHEMA_ENCODING, ENCODER_SCHEMA_TEXT.encode()
            )
        metadata = {
            ENCODER_NAME_KEY: name,
            MEMBER_KEY: spec.member,
            LINES_KEY: str(spec.lines_per_rev),
            CLOCK_KEY: "" if spec.clock_hz is None else repr(spec.clock_hz),
            QOS_KEY: "",
        }
        channel_id = self._writer.register_channel(
            ENCODER_TOPIC_PREFIX + name, MESSAGE_ENCODING, self._encoder_schema_id, metadata
        )
        self._encoders[name] = _EncoderStream(channel_id, name, spec.member, spec.lines_per_rev, spec.clock_hz)

    def write_encoder_block(self, name: str, times: np.ndarray, start_ns: int) -> None:
        """Append one block of edges to the topic of encoder ``name`` (see :meth:`add_encoder`).

        Parameters
        ----------
        name : str
            A registered encoder.
        times : ndarray, shape (n_edges,), float64
            The block's edge times, s from the recording's start (see
            ``start_ns`` of the writer), strictly increasing and after the
            previous block's; may be empty.  With a counter clock they are
            stored as ``rint(times * clock_hz)`` ticks.
        start_ns : int
            Start of the block's stretch, integer ns (the header stamp and
            log time): that of the signal block it goes with.  Increasing
            from block to block.

        Raises
        ------
        ConfigError
            If the encoder is not registered, the times are not finite and
            strictly increasing, or the stamps do not increase.
        """
        self._require_started("write_encoder_block")
        stream = self._encoders.get(name)
        if stream is None:
            raise ConfigError(
                "name", name, f"a registered encoder: one of {sorted(self._encoders)}", hint="call add_encoder first"
            )
        times = np.asarray(times, dtype=np.float64).reshape(-1)
        if times.size and not np.all(np.isfinite(times)):
            raise ConfigError("times", "non-finite values", f"finite edge times in s for {stream.topic}")
        if times.size > 1 and not np.all(np.diff(times) > 0):
            raise ConfigError("times", "not strictly increasing", f"edge times in s for {stream.topic}, increasing")
        if times.size and stream.last_edge is not None and not times[0] > stream.last_edge:
            raise ConfigError(
                "times",
                float(times[0]),
                f"edges after {stream.last_edge!r} s, the previous {stream.topic} block's last",
            )
        start = _start_ns("start_ns", start_ns)
        if stream.last_stamp is not None and start <= stream.last_stamp:
            raise ConfigError(
                "start_ns", start, f"> {stream.last_stamp} ns, the stamp of the previous {stream.topic} block"
            )
        origin = self.start_ns
        if origin is None:
            raise ConfigError(
                "start_ns",
                None,
                "the recording's start in ns, which the encoder times count from",
                hint="write the first signal block first, or pass start_ns= to RecordingWriter",
            )
        if stream.clock_hz is None:
            data = encode_encoder_block(
                start_ns=start, member=stream.member, lines_per_rev=stream.lines, clock_hz=0.0,
                counter_start_ns=origin, times_s=times,
            )
        else:
            ticks = np.rint(times * stream.clock_hz)
            if ticks.size and not np.abs(ticks).max() < 2.0**63:
                raise ConfigError("times", float(np.abs(times).max()), "edge times whose ticks fit an int64")
            data = encode_encoder_block(
                start_ns=start, member=stream.member, lines_per_rev=stream.lines, clock_hz=stream.clock_hz,
                counter_start_ns=origin, ticks=ticks.astype(np.int64),
            )
        self._add(stream.channel_id, start, data, stream.sequence)
        stream.sequence = (stream.sequence + 1) & 0xFFFFFFFF
        stream.last_stamp = start
        if times.size:
            stream.last_edge = float(times[-1])

    # --- internals ----------------------------------------------------------

    def _add(self, channel_id: int, start: int, data: bytes, sequence: int) -> None:
        try:
            self._writer.add_message(channel_id, log_time=start, data=data, publish_time=start, sequence=sequence)
        except OSError as exc:
            self._discard()
            self._state = "aborted"
            raise RecordingError(self.path, f"cannot write: {exc}") from exc

    def _mcap_chunk_size(self) -> int:
        if self.chunk_s is None or _CAN_CLOSE_CHUNK:
            return self.chunk_size
        # No way to close a chunk on demand: bound it by the bytes of chunk_s of
        # the signal (float32) alone; the tachometer and encoders only shorten it.
        return max(1, min(self.chunk_size, int(4 * len(self.channels) * self.sample_rate * self.chunk_s)))

    def _bound_chunk(self, start: int, n: int) -> None:
        """Close the open chunk before a signal block that would take it past ``chunk_s``."""
        if self.chunk_s is None or not _CAN_CLOSE_CHUNK:
            return
        end = start + n * _NS_PER_S / self.sample_rate
        tolerance = 0.5 * _NS_PER_S / self.sample_rate
        if self._chunk_start_ns is not None and end - self._chunk_start_ns > self.chunk_s * _NS_PER_S + tolerance:
            try:
                self._writer.flush()  # writes the open chunk (if it holds a message) and its index
            except OSError as exc:
                self._discard()
                self._state = "aborted"
                raise RecordingError(self.path, f"cannot write: {exc}") from exc
            self._chunk_start_ns = None
        if self._chunk_start_ns is None:
            self._chunk_start_ns = start

    @staticmethod
    def _channel_metadata(names: list[str], units: list[str], rate: float) -> dict[str, str]:
        return {
            CHANNEL_NAMES_KEY: ",".join(names),
            UNITS_KEY: ",".join(units),
            SAMPLE_RATE_KEY: repr(rate),
            QOS_KEY: "",
        }

    def _signal_stream(self) -> _Stream:
        self._require_started("write_block")
        return self._signal

    def _tacho_stream(self) -> _Stream:
        self._require_started("write_tacho")
        if self._tacho is None:
            # Registered on first use, so a run without a tachometer has no /tacho.
            channel_id = self._writer.register_channel(
                TACHO_TOPIC,
                MESSAGE_ENCODING,
                self._schema_id,
                self._channel_metadata([TACHO_CHANNEL_NAME], [TACHO_UNIT], self.tacho_rate),
            )
            self._tacho = _Stream(channel_id, self.tacho_rate, 1, TACHO_FRAME_ID, TACHO_TOPIC)
        return self._tacho

    def _write(self, field: str, samples: Any, start_ns: Any, stream: _Stream) -> None:
        samples = np.asarray(samples)
        if samples.ndim == 1 and stream.n_channels == 1:
            samples = samples[:, None]
        if samples.ndim != 2 or samples.shape[1] != stream.n_channels:
            raise ConfigError(
                field, samples.shape, f"an array of shape (n, {stream.n_channels}) for {stream.topic}"
            )
        if samples.shape[0] == 0:
            raise ConfigError(field, samples.shape, "at least one sample")
        if samples.dtype.kind not in "fiu":
            raise ConfigError(field, samples.dtype, "real numbers (float or int)")
        start = _start_ns("start_ns", start_ns)
        if stream.next_ns is not None and abs(start - stream.next_ns) > 0.5 * _NS_PER_S / stream.rate:
            kind = "gap" if start > stream.next_ns else "overlap"
            raise ConfigError(
                "start_ns",
                start,
                f"{round(stream.next_ns)} ns, where the previous {stream.topic} block ends",
                hint=f"a {kind} of {abs(start - stream.next_ns):.0f} ns; blocks must be contiguous",
            )
        if stream is self._signal and stream.next_ns is None:
            if self.start_ns is None:
                self.start_ns = start
            elif start != self.start_ns:
                raise ConfigError(
                    "start_ns",
                    start,
                    f"{self.start_ns} ns, the recording's start given to the writer (the first sample's time)",
                    hint="encoder edge times count from it",
                )
        data = encode_block(samples, sample_rate=stream.rate, start_ns=start, frame_id=stream.frame_id)
        if stream is self._signal:
            self._bound_chunk(start, samples.shape[0])
        self._add(stream.channel_id, start, data, stream.sequence)
        stream.sequence = (stream.sequence + 1) & 0xFFFFFFFF
        stream.next_ns = start + samples.shape[0] * _NS_PER_S / stream.rate

    def _require_started(self, what: str) -> None:
        if self._state != "started":
            hint = (
                "call start() first, or use the writer in a with block"
                if self._state == "new"
                else "write a new file with a new writer"
            )
            raise RecordingError(self.path, f"{what}() on a writer that is {self._state} ({hint})")

    def _discard(self) -> None:
        if self._file is not None:
            try:
                self._file.close()
            except OSError:
                pass
            self._file = None
        self._writer = None
        try:
            os.unlink(self.temp_path)
        except FileNotFoundError:
            pass

    def _fsync_directory(self) -> None:
        # The rename is durable only once the directory entry is on disk; not
        # every platform lets a directory be opened for that, hence best effort.
        try:
            fd = os.open(self.path.parent, os.O_RDONLY)
        except OSError:
            return
        try:
            os.fsync(fd)
        except OSError:
            pass
        finally:
            os.close(fd)

    def __repr__(self) -> str:
        return (
            f"RecordingWriter({str(self.path)!r}, {len(self.channels)} channels at "
            f"{self.sample_rate:g} Hz, {self.compression}, {self._state})"
        )


def write_recording(
    path: str | os.PathLike,
    *,
    samples: np.ndarray,
    sample_rate: float,
    channels: list[str],
    units: list[str],
    labels: dict,
    scenario_json: str | None = None,
    tacho: np.ndarray | None = None,
    tacho_rate: float | None = None,
    block_size: int = DEFAULT_BLOCK_SIZE,
    start_ns: int = 0,
    chunk_size: int = DEFAULT_CHUNK_SIZE,
    compression: str = DEFAULT_COMPRESSION,
    encoders: Mapping[str, EncoderTrack] | None = None,
    chunk_s: float | None = DEFAULT_CHUNK_S,
) -> Path:
    """Write a whole run at once, split into blocks of ``block_size`` samples.

    Parameters
    ----------
    path : str or os.PathLike
        Final file name (written atomically, see :class:`RecordingWriter`).
    samples : ndarray, shape (n_samples, n_channels)
        The signal, in the channels' units; stored as float32.
    sample_rate : float
        Hz, > 0.
    channels, units : list of str
        Channel names and units, one per column.
    labels : dict
        Run labels (see :class:`RecordingWriter`).
    scenario_json : str, optional
        Resolved scenario JSON, stored as the ``scenario.json`` attachment.
    tacho : ndarray, shape (n_tacho,), optional
        Tachometer pulse train, sampled at ``tacho_rate``.
    tacho_rate : float, optional
        Hz; default ``sample_rate``.
    block_size : int, optional
        Samples per block (default 2560, 0.1 s at 25.6 kHz); the tachometer
        is cut into blocks of the same duration.
    start_ns : int, optional
        Time of the first sample, integer ns (default 0).
    chunk_size : int, optional
        Largest uncompressed MCAP chunk, bytes.
    compression : {"zstd", "lz4", "none"}, optional
        Chunk compression.
    encoders : dict of str to EncoderTrack, optional
        Shaft encoders, ``{name: track}`` (``track.name`` must be ``name``),
        each on its topic ``/encoders/<name>``.  Their times are s from the
        first sample (``start_ns``).  The edges are cut into blocks at the
        signal blocks' starts, block ``k`` holding the edges in
        ``[start of signal block k, start of block k + 1)``, the first block
        also any before 0 s and the last any after the signal's end (more
        blocks of the same duration are added when the edges outlast the
        signal by more than one).  Every stretch gets a block, empty or not.
    chunk_s : float or None, optional
        Most seconds of signal per chunk (default 0.25; see
        :class:`RecordingWriter`).

    Returns
    -------
    pathlib.Path
        The written file.

    Examples
    --------
    One second of two channels, a tachometer pulse per 0.1 s and an encoder
    of 8 lines on a sun turning at 10 rev/s, written and read back:

    >>> import pathlib, tempfile
    >>> from planetvib.data import read_recording
    >>> from planetvib.encoders import EncoderTrack
    >>> t = np.arange(2560) / 2560.0
    >>> x = np.column_stack([np.sin(2 * np.pi * 50 * t), np.cos(2 * np.pi * 50 * t)])
    >>> sun = EncoderTrack(member="sun", lines_per_rev=8, times=np.arange(1, 80) / 80.0)
    >>> with tempfile.TemporaryDirectory() as folder:
    ...     path = write_recording(pathlib.Path(folder) / "run.mcap", samples=x, sample_rate=2560.0,
    ...                            channels=["ring2.ax", "ring2.ay"], units=["m/s^2", "m/s^2"],
    ...                            labels={"speed_rad_s": 62.8}, tacho=(np.arange(2560) % 256 == 0) * 1.0,
    ...                            encoders={"sun": sun})
    ...     rec = read_recording(path)
    >>> rec
    Recording('...run.mcap', channels=['ring2.ax', 'ring2.ay'], 2560 samples at 2560 Hz = 1.000 s,
              tacho at 2560 Hz, encoders=['sun'])
    >>> rec.labels["speed_rad_s"], rec.encoders["sun"].n_edges, int(rec.tacho.sum())
    (62.8, 79, 10)
    """
    samples = np.asarray(samples)
    if samples.ndim != 2:
        raise ConfigError("samples", samples.shape, "a 2-D array of shape (n_samples, n_channels)")
    if isinstance(block_size, bool) or not isinstance(block_size, int) or block_size < 1:
        raise ConfigError("block_size", block_size, "an integer number of samples >= 1")
    start = _start_ns("start_ns", start_ns)
    tracks = _check_tracks(encoders)
    writer = RecordingWriter(
        path,
        sample_rate=sample_rate,
        channels=channels,
        units=units,
        labels=labels,
        scenario_json=scenario_json,
        tacho_rate=tacho_rate,
        chunk_size=chunk_size,
        compression=compression,
        start_ns=start,
        chunk_s=chunk_s,
    )
    if tacho is not None:
        tacho = np.asarray(tacho)
        if tacho.ndim != 1:
            raise ConfigError("tacho", tacho.shape, "a 1-D array of shape (n_tacho,)")
    plan = _block_plan(writer, start, len(samples), block_size, tacho, tracks)
    with writer:
        for name, track in tracks.items():
            writer.add_encoder(name, member=track.member, lines_per_rev=track.lines_per_rev, clock_hz=track.clock_hz)
        for t_ns, _, kind, i0, i1, *name in plan:
            if kind == "signal":
                writer.write_block(samples[i0:i1], t_ns)
            elif kind == "tacho":
                writer.write_tacho(tacho[i0:i1], t_ns)
            else:
                writer.write_encoder_block(name[0], tracks[name[0]].times[i0:i1], t_ns)
    return writer.path


def _block_plan(
    writer: RecordingWriter,
    start: int,
    n_samples: int,
    block_size: int,
    tacho: np.ndarray | None,
    tracks: dict[str, EncoderTrack],
) -> list[tuple]:
    """Every block to write, sorted: ``(time ns, order, kind, first, last[, encoder name])``.

    The blocks of every stream in time order (signal, then tachometer, then
    the encoders, at the same time), so that each chunk holds the signal,
    tachometer and encoder edges of one stretch.
    """
    plan: list[tuple] = [
        (start + _offset_ns(i, writer.sample_rate), 0, "signal", i, min(i + block_size, n_samples))
        for i in range(0, n_samples, block_size)
    ]
    if tacho is not None:
        tacho_block = max(1, round(block_size * writer.tacho_rate / writer.sample_rate))
        plan += [
            (start + _offset_ns(i, writer.tacho_rate), 1, "tacho", i, min(i + tacho_block, len(tacho)))
            for i in range(0, len(tacho), tacho_block)
        ]
    if tracks:
        plan += _encoder_plan(writer.sample_rate, start, n_samples, block_size, tracks)
    plan.sort()
    return plan


def _encoder_plan(
    rate: float, start: int, n_samples: int, block_size: int, tracks: dict[str, EncoderTrack]
) -> list[tuple]:
    """The encoder blocks: one per stretch of ``block_size`` samples and encoder, holding the edges in it."""
    # Stretch k starts at sample k * block_size; enough stretches for the signal and every edge.
    last = max((float(t.times[-1]) for t in tracks.values() if t.n_edges), default=0.0)
    n_stretches = max(-(-n_samples // block_size), math.floor(last * rate / block_size) + 1, 1)
    starts_ns = [_offset_ns(k * block_size, rate) for k in range(n_stretches)]
    starts_s = np.asarray(starts_ns, dtype=np.float64) / _NS_PER_S
    plan = []
    for order, (name, track) in enumerate(tracks.items(), start=2):
        cuts = np.searchsorted(track.times, starts_s[1:], side="left")
        bounds = np.concatenate(([0], cuts, [track.n_edges]))
        plan += [
            (start + starts_ns[k], order, "encoder", int(bounds[k]), int(bounds[k + 1]), name)
            for k in range(n_stretches)
        ]
    return plan


def _check_tracks(encoders: Any) -> dict[str, EncoderTrack]:
    if encoders is None:
        return {}
    if not isinstance(encoders, Mapping):
        raise ConfigError(
            "encoders", type(encoders).__name__, "a dict {name: EncoderTrack}", hint="e.g. {track.name: track}"
        )
    tracks = {}
    for name, track in encoders.items():
        _check_encoder_name("encoders", name)
        if not isinstance(track, EncoderTrack):
            raise ConfigError(f"encoders[{name!r}]", type(track).__name__, "a planetvib.encoders.EncoderTrack")
        if track.name != name:
            raise ConfigError(f"encoders[{name!r}].name", track.name, f"{name!r}, the key it is stored under")
        tracks[name] = track
    return tracks
