"""Reading a recording: the MCAP reader, the Imu path, and the dispatcher.

:func:`read_recording` looks at a file's first bytes (then the end of its
name) and hands it to the reader of its kind, listed in :data:`_FORMATS`;
MCAP, the format planetvib writes, is the first, the foreign formats of
:mod:`._foreign` follow.  A reader for another kind is a function
``(path: Path, *, stacklevel: int, options: ReadOptions) -> Recording`` plus
one line in that table; :class:`~._base.ReadOptions` carries what the user
said about the file (sample rate, columns, ...), checked once.

The MCAP reader (:func:`read_mcap`) first trusts the file's summary section
(MCAP spec, "Summary Section" and "Footer": the footer's ``summary_start``
points at the schemas, channels and chunk indexes), read with
``mcap.reader.SeekingReader``; chunks without a channel it wants are never
decompressed.  A file whose last 37 bytes are not a Footer record and the
closing magic was cut short (a crash, a full disk, a copy in progress); it is
then walked record by record from the start, each record taken only if its
declared length fits in the file, which is exactly the set of complete
records: every complete chunk is kept, the recording is marked ``truncated``
and a :class:`RecordingWarning` says how much was recovered.  The same walk
reads complete files that were written without a summary.

Inside a chunk, records are split by :func:`_add_chunk`, not by the MCAP
library: a ROS 2 IMU logs one message per sample, and building a Python
object per record would cost more than decoding the samples.  The messages of
``sensor_msgs/msg/Imu`` channels are cut out as rows of a 2-D ``uint8`` array
and decoded all at once by :mod:`._ros2_imu`.

Shaft encoders: every ``planetvib_msgs/msg/EncoderBlock`` channel (topic
``/encoders/<name>``) becomes an :class:`~planetvib.encoders.EncoderTrack`
in :attr:`Recording.encoders`, its blocks joined in stamp order, its ticks
divided by the clock once (so ``.times`` is exactly ``ticks / clock_hz``).
A truncated file gives the edges of its complete chunks, which the writer
fills with the signal and edges of the same stretch.  With ``joints=``, the
angles of ``sensor_msgs/msg/JointState`` joints become encoders too (virtual
edges, :func:`~._ros2_imu.angle_edges`).

Blocks are joined in header-stamp order.  A gap or an overlap between
consecutive blocks (a start more than half a sample away from where the
previous block ends) raises :class:`~planetvib.errors.RecordingError` rather
than warning: every later stage assumes one uniform time axis, and joining
across a gap would silently shift every later sample.  Imu samples are put in
header-stamp order too; their gaps only warn, because per-sample stamps of
real IMUs always jitter and lose the odd sample, and the user can judge.
"""

from __future__ import annotations

import io
import json
import math
import os
import struct
import warnings
import zlib
from dataclasses import dataclass, field
from fractions import Fraction
from pathlib import Path
from typing import Any, Callable, Iterator, NamedTuple

import numpy as np
from mcap.data_stream import ReadDataStream
from mcap.exceptions import McapError
from mcap.opcode import Opcode
from mcap.reader import SeekingReader
from mcap.records import Attachment, Channel, Chunk, Message, Metadata, Schema

from planetvib.encoders import EncoderTrack
from planetvib.errors import ConfigError, RecordingError

from ._base import DEFAULT_JOINT_LINES, ReadOptions, Recording, RecordingWarning, build_recording, make_options
from ._base import missing_rate
from ._base import check_file as _check_file
from ._base import open_file as _open
from ._base import select_columns
from ._base import show_bytes as _show
from ._foreign import CSV_SUFFIXES, _read_csv, _read_mat, _read_npy, _read_wav
from ._foreign import _csv_encoders, _edge_columns, _load_csv, _numeric_column, _time_column
from ._ros2_imu import IMU_SCHEMA_NAME, IMU_SCHEMA_NAMES, ImuDecodeError, ImuMessages, decode_imu_rows
from ._ros2_imu import JOINT_STATE_SCHEMA_NAME, JOINT_STATE_SCHEMA_NAMES, angle_edges, decode_joint_positions
from ._schema import (
    CHANNEL_NAMES_KEY,
    CLOCK_KEY,
    ENCODER_NAME_KEY,
    ENCODER_SCHEMA_NAME,
    ENCODER_TOPIC_PREFIX,
    LINES_KEY,
    MEMBER_KEY,
    LABELS_JSON_KEY,
    MCAP_MAGIC,
    MESSAGE_ENCODING,
    METADATA_NAME,
    SAMPLE_RATE_KEY,
    SCENARIO_ATTACHMENT,
    SCHEMA_ENCODING,
    SCHEMA_NAME,
    SIGNAL_TOPIC,
    TACHO_TOPIC,
    UNITS_KEY,
    decode_block,
    decode_encoder_block,
)

try:
    import zstandard
    from zstandard import ZstdError as _ZstdError
except ImportError:  # pragma: no cover - zstandard comes with mcap
    zstandard = None

    class _ZstdError(Exception):
        pass


try:
    import lz4.frame as lz4_frame
except ImportError:  # pragma: no cover - lz4 comes with mcap
    lz4_frame = None


__all__ = ["Recording", "RecordingWarning", "read_recording", "read_mcap", "read_labels", "read_encoders"]

_NS_PER_S = 1_000_000_000
# Footer record (opcode 1 byte, length 8, body 8 + 8 + 4) and the closing magic.
_FOOTER_BODY = 20
_FOOTER_TAIL = 1 + 8 + _FOOTER_BODY + len(MCAP_MAGIC)
# Short names of the same type (ROS 1 style, or with the /msg/ dropped) that
# other ROS 2 writers use for this schema.
_SCHEMA_NAMES = {SCHEMA_NAME, SCHEMA_NAME.replace("/msg/", "/")}
_ENCODER_SCHEMA_NAMES = {ENCODER_SCHEMA_NAME, ENCODER_SCHEMA_NAME.replace("/msg/", "/")}
# What the mcap library, struct and the decompressors raise on bytes that are
# not what they claim to be; each is turned into one RecordingError.
# OverflowError: a corrupt length too large for a read (io, zstandard).
_CORRUPT = (McapError, struct.error, ValueError, KeyError, IndexError, EOFError, RuntimeError, OverflowError,
            _ZstdError)


# --- MCAP: finding the records ------------------------------------------------------


class _RawMessages:
    """The raw messages of one Imu channel, kept for the vectorised decoder.

    Messages are stored as 2-D ``uint8`` blocks, one message per row, one
    block per message size and chunk, with their position in file order and
    their MCAP ``log_time``; :meth:`decode` stacks the blocks of each size and
    hands them to :func:`~._ros2_imu.decode_imu_rows`.
    """

    def __init__(self) -> None:
        self.count = 0
        # size -> list of (positions, rows, log_times); singles: size -> (positions, bytes, log_times)
        self._blocks: dict[int, list[tuple[np.ndarray, np.ndarray, np.ndarray]]] = {}
        self._singles: dict[int, tuple[list[int], list[bytes], list[int]]] = {}

    def add_rows(self, rows: np.ndarray, log_times: np.ndarray) -> None:
        n = rows.shape[0]
        positions = np.arange(self.count, self.count + n)
        self._blocks.setdefault(rows.shape[1], []).append((positions, rows, log_times))
        self.count += n

    def add_one(self, data: bytes, log_time: int) -> None:
        positions, datas, times = self._singles.setdefault(len(data), ([], [], []))
        positions.append(self.count)
        datas.append(data)
        times.append(log_time)
        self.count += 1

    def decode(self) -> tuple[ImuMessages, np.ndarray]:
        """All messages decoded, in file order, and their log times (ns, int64)."""
        groups: dict[int, list[tuple[np.ndarray, np.ndarray, np.ndarray]]] = {
            size: list(blocks) for size, blocks in self._blocks.items()
        }
        for size, (positions, datas, times) in self._singles.items():
            rows = np.frombuffer(b"".join(datas), dtype=np.uint8).reshape(len(datas), size)
            groups.setdefault(size, []).append(
                (np.asarray(positions), rows, np.asarray(times, dtype=np.uint64))
            )
        parts = []
        for blocks in groups.values():
            positions = np.concatenate([b[0] for b in blocks])
            rows = blocks[0][1] if len(blocks) == 1 else np.concatenate([b[1] for b in blocks])
            times = np.concatenate([b[2] for b in blocks])
            try:
                decoded = decode_imu_rows(rows)
            except ImuDecodeError as exc:
                raise exc.renumbered(positions) from None
            parts.append((positions, decoded, times))
        if len(parts) == 1 and np.array_equal(parts[0][0], np.arange(self.count)):
            return parts[0][1], parts[0][2].astype(np.int64)
        out = ImuMessages(*(np.empty((self.count,) + a.shape[1:], a.dtype) for a in parts[0][1]))
        log_times = np.empty(self.count, np.int64)
        for positions, decoded, times in parts:
            for mine, theirs in zip(out, decoded):
                mine[positions] = theirs
            log_times[positions] = times
        return out, log_times


@dataclass
class _Contents:
    """The records of an MCAP file that a Recording is built from."""

    size: int
    schemas: dict[int, Schema] = field(default_factory=dict)
    channels: dict[int, Channel] = field(default_factory=dict)
    messages: dict[int, list[bytes]] = field(default_factory=dict)  # planetvib blocks, encoder blocks
    imu: dict[int, _RawMessages] = field(default_factory=dict)  # sensor_msgs/msg/Imu
    joints: dict[int, list[bytes]] = field(default_factory=dict)  # sensor_msgs/msg/JointState
    want_joints: bool = False  # keep JointState messages (only when joints are asked for)
    metadata: list[Metadata] = field(default_factory=list)
    attachments: list[Attachment] = field(default_factory=list)
    complete: bool = True
    stop_offset: int = 0  # where the complete records end, when not complete
    problem: str = ""  # why they end there
    _kinds: dict[int, str | None] = field(default_factory=dict)

    def kind(self, channel_id: int) -> str | None:
        """What to keep of a channel's messages: ``"block"``, ``"encoder"``, ``"imu"``, ``"joint"`` or None."""
        try:
            return self._kinds[channel_id]
        except KeyError:
            pass
        channel = self.channels.get(channel_id)
        kind = None
        if channel is not None:
            schema = self.schemas.get(channel.schema_id)
            # Only our two topics and IMUs: a foreign file may hold gigabytes of others.
            if channel.topic in (SIGNAL_TOPIC, TACHO_TOPIC):
                kind = "block"
            elif _is_encoder(channel, schema):
                kind = "encoder"
            elif _is_imu(channel, schema):
                kind = "imu"
            elif self.want_joints and _is_joint_state(channel, schema):
                kind = "joint"
        self._kinds[channel_id] = kind
        return kind

    def add(self, record: Any) -> None:
        if isinstance(record, Schema):
            self.schemas[record.id] = record
            self._kinds.clear()  # a channel's kind depends on its schema
        elif isinstance(record, Channel):
            self.channels[record.id] = record
            self._kinds.pop(record.id, None)
        elif isinstance(record, Message):
            kind = self.kind(record.channel_id)
            if kind in ("block", "encoder"):
                self.messages.setdefault(record.channel_id, []).append(record.data)
            elif kind == "joint":
                self.joints.setdefault(record.channel_id, []).append(record.data)
            elif kind == "imu":
                self.imu.setdefault(record.channel_id, _RawMessages()).add_one(record.data, record.log_time)
        elif isinstance(record, Metadata):
            if record.name == METADATA_NAME:
                self.metadata.append(record)
        elif isinstance(record, Attachment):
            if record.name == SCENARIO_ATTACHMENT:
                self.attachments.append(record)


def _is_imu(channel: Channel, schema: Schema | None) -> bool:
    # The schema encoding (ros2msg or ros2idl) does not change the bytes: the
    # message encoding does, and the layout is only known for CDR.
    return (
        schema is not None
        and schema.name in IMU_SCHEMA_NAMES
        and channel.message_encoding == MESSAGE_ENCODING
    )


def _is_encoder(channel: Channel, schema: Schema | None) -> bool:
    return (
        schema is not None
        and schema.name in _ENCODER_SCHEMA_NAMES
        and schema.encoding == SCHEMA_ENCODING
        and channel.message_encoding == MESSAGE_ENCODING
    )


def _is_joint_state(channel: Channel, schema: Schema | None) -> bool:
    return (
        schema is not None
        and schema.name in JOINT_STATE_SCHEMA_NAMES
        and channel.message_encoding == MESSAGE_ENCODING
    )


def _opcode_name(opcode: int) -> str:
    try:
        return Opcode(opcode).name.replace("_", " ").title().replace(" ", "")
    except ValueError:
        return f"opcode 0x{opcode:02x}"


class _Walk:
    """Walk an MCAP file record by record, stopping at the first incomplete one.

    MCAP records are ``opcode (uint8), length (uint64), body`` one after the
    other from byte 8 (MCAP spec, "Records"), so a record is complete exactly
    when its declared length fits in what is left of the file.
    """

    def __init__(self, f: io.BufferedReader, size: int):
        self.f = f
        self.size = size
        self.complete = False
        self.stop_offset = len(MCAP_MAGIC)
        self.problem = ""

    def records(self, keep: frozenset[int]) -> Iterator[tuple[int, int, bytes | None]]:
        """Yield ``(offset, opcode, body)``; the body only for opcodes in ``keep``."""
        f, size = self.f, self.size
        offset = len(MCAP_MAGIC)
        f.seek(offset)
        while True:
            self.stop_offset = offset
            if offset + 9 > size:
                self.problem = (
                    "the file ends without a Footer record"
                    if offset == size
                    else f"the file ends inside a record header at byte {offset}"
                )
                return
            opcode, length = struct.unpack("<BQ", f.read(9))
            end = offset + 9 + length
            if end > size:
                self.problem = (
                    f"the {_opcode_name(opcode)} record at byte {offset} declares "
                    f"{length} bytes but only {size - offset - 9} remain"
                )
                return
            if opcode in keep or opcode == Opcode.FOOTER:
                body = f.read(length)
            else:
                f.seek(length, io.SEEK_CUR)
                body = None
            yield offset, opcode, body
            offset = end
            if opcode == Opcode.FOOTER:
                self.stop_offset = offset
                if f.read(len(MCAP_MAGIC)) != MCAP_MAGIC:
                    self.problem = f"the closing magic after the Footer at byte {offset} is missing"
                    return
                self.complete = True
                return


_STREAM_KEEP = frozenset(
    {Opcode.SCHEMA, Opcode.CHANNEL, Opcode.MESSAGE, Opcode.CHUNK, Opcode.METADATA, Opcode.ATTACHMENT}
)


def _parse(opcode: int, body: bytes) -> list[Any]:
    stream = ReadDataStream(io.BytesIO(body))
    if opcode == Opcode.MESSAGE:
        return [Message.read(stream, len(body))]
    reader = {
        Opcode.SCHEMA: Schema.read,
        Opcode.CHANNEL: Channel.read,
        Opcode.METADATA: Metadata.read,
        Opcode.ATTACHMENT: Attachment.read,
    }.get(opcode)
    return [reader(stream)] if reader else []


def _chunk_data(chunk: Chunk) -> bytes:
    """The chunk's records, decompressed, checked against the chunk's CRC."""
    if chunk.compression == "zstd":
        if zstandard is None:  # pragma: no cover - zstandard comes with mcap
            raise ValueError("the chunk is zstd-compressed and the zstandard module is missing")
        # Streamed, not zstandard.decompress: that allocates the size the chunk (or the
        # frame header) declares up front, and a corrupt size is a MemoryError.
        data = zstandard.ZstdDecompressor().decompressobj().decompress(chunk.data)
    elif chunk.compression == "lz4":
        if lz4_frame is None:  # pragma: no cover - lz4 comes with mcap
            raise ValueError("the chunk is lz4-compressed and the lz4 module is missing")
        data = lz4_frame.decompress(chunk.data)
    elif chunk.compression == "":
        data = chunk.data
    else:
        raise ValueError(f"unknown chunk compression {chunk.compression!r}")
    if len(data) != chunk.uncompressed_size:
        raise ValueError(f"chunk decompresses to {len(data)} bytes, not the {chunk.uncompressed_size} it declares")
    # The chunk's CRC catches a chunk whose bytes are all there but wrong.
    if chunk.uncompressed_crc and zlib.crc32(data) != chunk.uncompressed_crc:
        raise ValueError("chunk CRC mismatch: its records are corrupt")
    return bytes(data)


_RECORD = struct.Struct("<BQ")  # opcode, length
_MESSAGE_HEAD = struct.Struct("<HIQQ")  # channel_id, sequence, log_time, publish_time
_CHANNEL_ID = struct.Struct("<H")
_RUN_WINDOW = 64  # records checked at once when following a run, doubled while it lasts


class _Picked:
    """Where one channel's messages lie in a chunk: data start, data end, log time.

    Single records found by the walk go to Python lists; runs found by
    :func:`_run_length` arrive as arrays.  The lists are flushed into an
    array segment before each run, so that file order is kept.
    """

    __slots__ = ("starts", "ends", "times", "segments")

    def __init__(self) -> None:
        self.starts: list[int] = []
        self.ends: list[int] = []
        self.times: list[int] = []
        self.segments: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []

    def flush(self) -> None:
        if self.starts:
            self.segments.append(
                (
                    np.asarray(self.starts, dtype=np.int64),
                    np.asarray(self.ends, dtype=np.int64),
                    np.asarray(self.times, dtype=np.uint64),
                )
            )
            self.starts, self.ends, self.times = [], [], []

    def arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        self.flush()
        if len(self.segments) == 1:
            return self.segments[0]
        return tuple(np.concatenate(parts) for parts in zip(*self.segments))  # type: ignore[return-value]


def _run_length(u8: np.ndarray, first: int, size: int, length: int, channel_id: int) -> int:
    """How many records from ``first`` on, every ``size`` bytes, are Messages like the one before.

    A chunk of an IMU topic is mostly one message after another, all of one
    size.  Each record's header (opcode, length, channel id: 11 bytes) is
    checked for being a Message of ``length`` bytes on ``channel_id``; as
    each one found says where the next begins, all that pass in a row are
    record boundaries.  Windows of records are checked with numpy, growing
    while the run lasts, so that a chunk of n such messages costs
    O(log n) numpy calls rather than n Python iterations.
    """
    limit = (len(u8) - first) // size  # records of this size that fit
    heads = np.lib.stride_tricks.sliding_window_view(u8, 11)
    count, window = 0, _RUN_WINDOW
    while count < limit:
        k = min(window, limit - count)
        head = heads[first + size * (count + np.arange(k))]
        ok = (
            (head[:, 0] == Opcode.MESSAGE)
            & (np.ascontiguousarray(head[:, 1:9]).view("<u8")[:, 0] == length)
            & (np.ascontiguousarray(head[:, 9:11]).view("<u2")[:, 0] == channel_id)
        )
        if not ok.all():
            return count + int(np.argmin(ok))
        count += k
        window *= 2
    return count


def _add_chunk(contents: _Contents, chunk: Chunk) -> None:
    """Add the records of one chunk to ``contents``: its messages all or (on an error) none.

    The MCAP library parses every record of a chunk into a Python object;
    at one Imu sample per message that costs more than decoding them.  This
    walk reads only each record's opcode and length (MCAP spec, "Records";
    Message body: channel_id uint16, sequence uint32, log_time uint64,
    publish_time uint64, data), follows runs of equal Imu messages with
    :func:`_run_length`, and then cuts all of a channel's messages of one
    size out of the chunk with a single numpy gather.
    """
    data = _chunk_data(chunk)
    u8 = np.frombuffer(data, dtype=np.uint8)
    end_of_chunk = len(data)
    blocks: list[tuple[int, bytes]] = []
    joints: list[tuple[int, bytes]] = []
    imu: dict[int, _Picked] = {}
    kind = contents.kind
    unpack_record, unpack_message = _RECORD.unpack_from, _MESSAGE_HEAD.unpack_from
    unpack_channel = _CHANNEL_ID.unpack_from
    head = _MESSAGE_HEAD.size
    offset = 0
    while offset < end_of_chunk:
        if offset + 9 > end_of_chunk:
            raise ValueError(f"the chunk ends inside a record header at chunk byte {offset}")
        opcode, length = unpack_record(data, offset)
        body = offset + 9
        end = body + length
        if end > end_of_chunk:
            raise ValueError(f"a record at chunk byte {offset} runs past the end of the chunk")
        if opcode == Opcode.MESSAGE:
            if length < head:
                raise ValueError(f"the Message record at chunk byte {offset} is too short")
            channel_id, _, log_time, _ = unpack_message(data, body)
            what = kind(channel_id)
            if what == "imu":
                picked = imu.get(channel_id)
                if picked is None:
                    picked = imu[channel_id] = _Picked()
                picked.starts.append(body + head)
                picked.ends.append(end)
                picked.times.append(log_time)
                # One look at the next record in Python; only if it continues
                # a run is the run followed with numpy (interleaved topics
                # would make every numpy check a miss).
                if (
                    end + 9 + length <= end_of_chunk
                    and unpack_record(data, end) == (opcode, length)
                    and unpack_channel(data, end + 9)[0] == channel_id
                ):
                    end = _take_run(picked, u8, end, length, channel_id)
            elif what in ("block", "encoder"):
                blocks.append((channel_id, data[body + head : end]))
            elif what == "joint":
                joints.append((channel_id, data[body + head : end]))
        elif opcode in (Opcode.SCHEMA, Opcode.CHANNEL):
            (record,) = _parse(opcode, data[body:end])
            contents.add(record)  # later messages of this chunk need it
        offset = end
    _commit_chunk(contents, u8, blocks, joints, imu)


def _take_run(picked: _Picked, u8: np.ndarray, end: int, length: int, channel_id: int) -> int:
    """Pick the run of Imu messages like the one before that starts at ``end``; return where the run ends."""
    size = 9 + length
    head = _MESSAGE_HEAD.size
    count = _run_length(u8, end, size, length, channel_id)
    records = end + size * np.arange(count, dtype=np.int64)
    picked.flush()
    starts = records + (9 + head)
    times = np.lib.stride_tricks.sliding_window_view(u8, 8)[records + 9 + 6]
    picked.segments.append((starts, starts + (length - head), np.ascontiguousarray(times).view("<u8")[:, 0]))
    return end + size * count


def _commit_chunk(
    contents: _Contents,
    u8: np.ndarray,
    blocks: list[tuple[int, bytes]],
    joints: list[tuple[int, bytes]],
    imu: dict[int, _Picked],
) -> None:
    """Add the messages a whole chunk parsed into: blocks, joint states, and Imu rows cut out of ``u8``."""
    # Schemas and channels were added as they came (adding one twice is
    # harmless); messages only now that the whole chunk parsed, so that a
    # corrupt chunk adds none of its samples.
    for channel_id, message in blocks:
        contents.messages.setdefault(channel_id, []).append(message)
    for channel_id, message in joints:
        contents.joints.setdefault(channel_id, []).append(message)
    for channel_id, picked in imu.items():
        start, stop, log_times = picked.arrays()
        sizes = stop - start
        raw = contents.imu.setdefault(channel_id, _RawMessages())
        for size in np.unique(sizes):
            size = int(size)
            pick = slice(None) if (sizes == size).all() else sizes == size
            if size == 0:
                rows = np.zeros((int(np.count_nonzero(sizes == 0)), 0), np.uint8)
            else:
                # Row i is the window of `size` bytes at start[i]: a view, then one gather.
                rows = np.lib.stride_tricks.sliding_window_view(u8, size)[start[pick]]
            raw.add_rows(rows, log_times[pick])


def _read_streaming(f: io.BufferedReader, size: int, *, joints: bool = False) -> _Contents:
    contents = _Contents(size=size, want_joints=joints)
    walk = _Walk(f, size)
    for offset, opcode, body in walk.records(_STREAM_KEEP):
        if body is None:
            continue
        try:
            if opcode == Opcode.CHUNK:
                _add_chunk(contents, Chunk.read(ReadDataStream(io.BytesIO(body))))
            else:
                for record in _parse(opcode, body):
                    contents.add(record)
        except _CORRUPT as exc:
            # A record that is all there but does not parse ends the recovery
            # like a cut would: what came before it is still good.
            walk.complete = False
            walk.stop_offset = offset
            walk.problem = f"the {_opcode_name(opcode)} record at byte {offset} is corrupt ({exc})"
            break
    contents.complete = walk.complete
    contents.stop_offset = walk.stop_offset
    contents.problem = walk.problem
    return contents


def _footer_summary_start(f: io.BufferedReader, size: int) -> int | None:
    """The Footer's ``summary_start`` (0: no summary), or None if there is no Footer."""
    if size < len(MCAP_MAGIC) + _FOOTER_TAIL:
        return None
    f.seek(size - _FOOTER_TAIL)
    tail = f.read(_FOOTER_TAIL)
    opcode, length, summary_start = struct.unpack_from("<BQQ", tail)
    if tail[-len(MCAP_MAGIC) :] != MCAP_MAGIC or opcode != Opcode.FOOTER or length != _FOOTER_BODY:
        return None
    if summary_start >= size - _FOOTER_TAIL:
        return None
    return summary_start


class _Capped:
    """The file, with every ``read(n)`` cut to what is left of it: the mcap library reads
    the lengths a record declares, and a corrupt one would otherwise allocate that many
    bytes (a MemoryError) instead of reading short and failing to parse."""

    def __init__(self, f: io.BufferedReader, size: int):
        self._f = f
        self._size = size

    def read(self, n: int | None = -1) -> bytes:
        if n is None or n < 0:
            return self._f.read()
        return self._f.read(max(0, min(n, self._size - self._f.tell())))

    def __getattr__(self, name: str) -> Any:
        return getattr(self._f, name)


def _read_indexed(f: io.BufferedReader, size: int, *, joints: bool = False) -> _Contents:
    f.seek(0)  # the reader checks the opening magic from where the stream stands
    reader = SeekingReader(_Capped(f, size), validate_crcs=True)
    summary = reader.get_summary()
    if summary is None or not summary.chunk_indexes:
        # Messages outside chunks: only a walk finds them.
        return _read_streaming(f, size, joints=joints)
    contents = _Contents(
        size=size, schemas=dict(summary.schemas), channels=dict(summary.channels), want_joints=joints
    )
    wanted = {cid for cid in contents.channels if contents.kind(cid) is not None}
    # File order: the blocks and IMU samples are sorted by their own stamps later.
    for index in sorted(summary.chunk_indexes, key=lambda c: c.chunk_start_offset):
        # A chunk index lists the channels it holds (when the writer kept
        # message indexes): skip chunks of cameras and other topics unread.
        if index.message_index_offsets and not wanted.intersection(index.message_index_offsets):
            continue
        f.seek(index.chunk_start_offset)
        opcode, length = _RECORD.unpack(f.read(9))
        if opcode != Opcode.CHUNK or length != index.chunk_length - 9 or index.chunk_start_offset + 9 + length > size:
            raise ValueError(f"the chunk index points at byte {index.chunk_start_offset}, which is no chunk")
        _add_chunk(contents, Chunk.read(ReadDataStream(io.BytesIO(f.read(length)))))
    for record in reader.iter_metadata():
        contents.add(record)
    if any(a.name == SCENARIO_ATTACHMENT for a in summary.attachment_indexes):
        for record in reader.iter_attachments():
            contents.add(record)
    return contents


def _read_contents(path: Path, size: int, *, stacklevel: int, joints: bool = False) -> _Contents:
    with _open(path) as f:
        try:
            head = f.read(len(MCAP_MAGIC))
            if head != MCAP_MAGIC:
                if len(head) < len(MCAP_MAGIC) and MCAP_MAGIC.startswith(head):
                    raise RecordingError(path, f"is only {size} bytes long, too short to be an MCAP file")
                raise RecordingError(
                    path,
                    f"is not an MCAP file: it starts with {_show(head)}, where MCAP files "
                    f"start with the magic {_show(MCAP_MAGIC)}",
                )
            summary_start = _footer_summary_start(f, size)
            if summary_start:
                try:
                    return _read_indexed(f, size, joints=joints)
                except _CORRUPT as exc:
                    warnings.warn(
                        f"{path}: the summary section is unreadable ({exc}); "
                        f"reading the file record by record instead",
                        RecordingWarning,
                        stacklevel=stacklevel,
                    )
            return _read_streaming(f, size, joints=joints)
        except OSError as exc:
            raise RecordingError(path, f"cannot read the file: {exc.strerror or exc}") from None


# --- MCAP: from records to a Recording ------------------------------------------------


class _Stream(NamedTuple):
    samples: np.ndarray  # (n, channels), float64
    rate: float
    start_ns: int
    n_blocks: int


def _is_block_channel(contents: _Contents, channel: Channel) -> bool:
    schema = contents.schemas.get(channel.schema_id)
    return (
        channel.message_encoding == MESSAGE_ENCODING
        and schema is not None
        and schema.encoding == SCHEMA_ENCODING
        and schema.name in _SCHEMA_NAMES
    )


def _find_channel(path: Path, contents: _Contents, topic: str, *, required: bool) -> Channel | None:
    for channel in contents.channels.values():
        if channel.topic == topic and _is_block_channel(contents, channel):
            return channel
    if not required:
        return None
    topics = []
    for channel in sorted(contents.channels.values(), key=lambda c: c.topic):
        schema = contents.schemas.get(channel.schema_id)
        topics.append(
            f"{channel.topic} ({schema.name if schema else 'no schema'}, {channel.message_encoding})"
        )
    cut = (
        ""
        if contents.complete
        else (
            f"; the file is truncated after byte {contents.stop_offset} ({contents.problem}), "
            f"before any complete chunk with that channel"
        )
    )
    raise RecordingError(
        path,
        f"has no {topic} channel of {SCHEMA_NAME} ({SCHEMA_ENCODING}/{MESSAGE_ENCODING}) "
        f"and no {IMU_SCHEMA_NAME} ({MESSAGE_ENCODING}) channel; "
        f"its topics are: {', '.join(topics) if topics else 'none'}{cut}",
    )


def _split(channel: Channel, key: str) -> list[str] | None:
    value = channel.metadata.get(key)
    return value.split(",") if value else None


def _join_blocks(
    path: Path, channel: Channel, datas: list[bytes], n_channels: int | None, meta_rate: float | None
) -> _Stream:
    """Decode, order, check and concatenate the blocks of one channel."""
    topic = channel.topic
    blocks = []
    for i, data in enumerate(datas):
        try:
            blocks.append(decode_block(data))
        except ValueError as exc:
            raise RecordingError(
                path, f"message {i} on {topic} is not a valid VibrationBlock: {exc}"
            ) from None
    blocks.sort(key=lambda b: b.start_ns)
    if not blocks:
        if meta_rate is None:
            raise RecordingError(path, f"{topic} has no blocks and no {SAMPLE_RATE_KEY} metadata")
        return _Stream(np.empty((0, n_channels or 0)), meta_rate, 0, 0)
    rate = blocks[0].sample_rate
    width = blocks[0].samples.shape[1] if n_channels is None else n_channels
    if meta_rate is not None and rate != meta_rate:
        raise RecordingError(
            path,
            f"{topic} blocks are sampled at {rate!r} Hz, but its channel " f"metadata says {meta_rate!r} Hz",
        )
    half = 0.5 * _NS_PER_S / rate
    expected = None
    for i, block in enumerate(blocks):
        if block.sample_rate != rate:
            raise RecordingError(
                path,
                f"{topic} block {i} (t = {block.start_ns} ns) is sampled at "
                f"{block.sample_rate!r} Hz, the first block at {rate!r} Hz",
            )
        if block.samples.shape[1] != width:
            raise RecordingError(
                path,
                f"{topic} block {i} (t = {block.start_ns} ns) has "
                f"{block.samples.shape[1]} channels, expected {width}",
            )
        if expected is not None and abs(block.start_ns - expected) > half:
            delta = block.start_ns - expected
            kind = "a gap" if delta > 0 else "an overlap"
            raise RecordingError(
                path,
                f"{topic} has {kind} of {abs(delta) / _NS_PER_S * rate:.1f} samples "
                f"({abs(delta):.0f} ns) before block {i} of {len(blocks)} (t = {block.start_ns} ns); "
                f"blocks must be contiguous",
            )
        expected = block.start_ns + block.samples.shape[0] * _NS_PER_S / rate
    total = sum(b.samples.shape[0] for b in blocks)
    out = np.empty((total, width), dtype=np.float64)
    row = 0
    for block in blocks:
        n = block.samples.shape[0]
        out[row : row + n] = block.samples  # float32 -> float64 while copying, one pass
        row += n
    return _Stream(out, rate, blocks[0].start_ns, len(blocks))


def _metadata_rate(path: Path, channel: Channel) -> float | None:
    value = channel.metadata.get(SAMPLE_RATE_KEY)
    if not value:
        return None
    try:
        return float(value)
    except ValueError:
        raise RecordingError(
            path, f"{channel.topic} metadata {SAMPLE_RATE_KEY}={value!r} is not a number"
        ) from None


def _labels(path: Path, records: list[Metadata]) -> dict:
    if not records:
        return {}
    data = records[0].metadata
    if LABELS_JSON_KEY not in data:
        return dict(data)
    try:
        labels = json.loads(data[LABELS_JSON_KEY])
    except ValueError as exc:
        raise RecordingError(
            path, f"metadata {METADATA_NAME}: {LABELS_JSON_KEY} is not valid JSON ({exc})"
        ) from None
    if not isinstance(labels, dict):
        raise RecordingError(path, f"metadata {METADATA_NAME}: {LABELS_JSON_KEY} is not a JSON object")
    return labels


def _scenario(path: Path, attachments: list[Attachment]) -> Any:
    if not attachments:
        return None
    try:
        return json.loads(attachments[0].data)
    except ValueError as exc:
        raise RecordingError(path, f"attachment {SCENARIO_ATTACHMENT} is not valid JSON ({exc})") from None


def _read_mcap(path: Path, *, stacklevel: int, options: ReadOptions | None = None) -> Recording:
    """Format reader for MCAP (see :data:`_FORMATS`); warns at ``stacklevel``.

    A file with planetvib's ``/ring2/accel`` blocks is read as planetvib
    wrote it, unless ``options.topic`` names another topic; otherwise its
    ``sensor_msgs/msg/Imu`` channel (the one ``options.topic`` names, when
    there are several) is read.
    """
    options = options or ReadOptions()
    path, size = _check_file(path)
    contents = _read_contents(path, size, stacklevel=stacklevel + 1, joints=options.joints is not None)
    signal = _find_channel(path, contents, SIGNAL_TOPIC, required=False)
    imu_topics = sorted({c.topic for c in contents.channels.values() if contents.kind(c.id) == "imu"})
    readable = ([SIGNAL_TOPIC] if signal is not None else []) + imu_topics
    if options.topic is not None and options.topic not in readable:
        raise ConfigError(
            "topic",
            options.topic,
            f"one of the readable topics of {path}: {readable}"
            if readable
            else f"nothing: {path} has no readable topic",
        )
    if signal is not None and options.topic in (None, SIGNAL_TOPIC):
        return _planetvib_recording(path, size, contents, signal, options, stacklevel=stacklevel + 1)
    if imu_topics:
        return _imu_recording(path, size, contents, imu_topics, options, stacklevel=stacklevel + 1)
    _find_channel(path, contents, SIGNAL_TOPIC, required=True)  # raises, listing the topics
    raise AssertionError("unreachable")  # pragma: no cover


# --- MCAP: encoders ---------------------------------------------------------------------


def _encoder_name(channel: Channel) -> str:
    name = channel.metadata.get(ENCODER_NAME_KEY)
    if name:
        return name
    if channel.topic.startswith(ENCODER_TOPIC_PREFIX):
        return channel.topic[len(ENCODER_TOPIC_PREFIX) :]
    return channel.topic.strip("/").rsplit("/", 1)[-1] or channel.topic


def _metadata_encoder(path: Path, channel: Channel) -> tuple[str | None, int | None, float | None]:
    """(member, lines, clock_hz or 0.0 for none) from an encoder channel's metadata; None where it does not say."""
    meta = channel.metadata
    member = meta.get(MEMBER_KEY) or None
    lines = clock = None
    try:
        if meta.get(LINES_KEY):
            lines = int(meta[LINES_KEY])
        if CLOCK_KEY in meta:
            clock = float(meta[CLOCK_KEY]) if meta[CLOCK_KEY] else 0.0
    except ValueError:
        raise RecordingError(
            path,
            f"{channel.topic} metadata {LINES_KEY}={meta.get(LINES_KEY)!r}, {CLOCK_KEY}={meta.get(CLOCK_KEY)!r} "
            f"are not numbers",
        ) from None
    return member, lines, clock


def _encoder_track(
    path: Path, channel: Channel, datas: list[bytes], origin_ns: int, *, stacklevel: int
) -> tuple[EncoderTrack | None, int]:
    """One encoder channel as an EncoderTrack (None if it says nothing), and its block count."""
    topic = channel.topic
    blocks = _encoder_blocks(path, topic, datas)
    member, lines, clock = _metadata_encoder(path, channel)
    counter_start = origin_ns
    if blocks:
        member, lines, clock, counter_start = _encoder_header(path, topic, blocks, member, lines, clock)
    if member is None or lines is None:
        return None, 0  # a foreign channel that says nothing
    if not lines >= 1 or not (clock is None or (math.isfinite(clock) and clock >= 0)):
        raise RecordingError(
            path, f"{topic} has lines_per_rev={lines!r}, clock_hz={clock!r}; expected >= 1 and >= 0 Hz"
        )
    has_clock = bool(clock)
    edges = _encoder_edges(path, topic, blocks, has_clock)
    # Times count from the recording's start; the writer puts the counter's zero there.
    times, clock_hz = _edge_times_s(path, topic, edges, clock if has_clock else None, counter_start - origin_ns,
                                    stacklevel=stacklevel + 1)
    if not np.all(np.isfinite(times)) or (times.size > 1 and not np.all(np.diff(times) > 0)):
        raise RecordingError(path, f"{topic}: its edge times in s are not finite and strictly increasing")
    track = EncoderTrack(
        member=member, lines_per_rev=lines, times=times, clock_hz=clock_hz, name=_encoder_name(channel)
    )
    return track, len(blocks)


def _encoder_blocks(path: Path, topic: str, datas: list[bytes]) -> list:
    """The EncoderBlocks of a channel, decoded, in stamp order."""
    blocks = []
    for i, data in enumerate(datas):
        try:
            blocks.append(decode_encoder_block(data))
        except ValueError as exc:
            raise RecordingError(path, f"message {i} on {topic} is not a valid EncoderBlock: {exc}") from None
    blocks.sort(key=lambda b: b.start_ns)
    return blocks


def _encoder_header(
    path: Path, topic: str, blocks: list, member: str | None, lines: int | None, clock: float | None
) -> tuple[str, int, float, int]:
    """(member, lines, clock_hz, counter_start_ns) that every block says alike, and the channel metadata agrees with."""
    first = blocks[0]
    said = {"member": member, "lines_per_rev": lines, "clock_hz": clock}
    found = {"member": first.member, "lines_per_rev": first.lines_per_rev, "clock_hz": first.clock_hz}
    for key, value in said.items():
        if value is not None and value != found[key]:
            raise RecordingError(
                path, f"{topic} blocks say {key}={found[key]!r}, but its channel metadata says {value!r}"
            )
    member, lines, clock, counter_start = first.member, first.lines_per_rev, first.clock_hz, first.counter_start_ns
    for i, block in enumerate(blocks):
        now = (block.member, block.lines_per_rev, block.clock_hz, block.counter_start_ns)
        if now != (member, lines, clock, counter_start):
            raise RecordingError(
                path,
                f"{topic} block {i} (t = {block.start_ns} ns) has member, lines_per_rev, clock_hz, "
                f"counter_start {now}, the first block {(member, lines, clock, counter_start)}",
            )
        if clock > 0 and block.times_s.size or clock == 0 and block.ticks.size:
            raise RecordingError(
                path,
                f"{topic} block {i} (t = {block.start_ns} ns) has edges in "
                f"{'edge_times_s' if clock > 0 else 'edge_ticks'} with clock_hz={clock!r}; "
                f"edge_ticks go with a clock > 0, edge_times_s with 0",
            )
    return member, lines, clock, counter_start


def _encoder_edges(path: Path, topic: str, blocks: list, has_clock: bool) -> np.ndarray:
    """The blocks' edges joined (ticks with a clock, else s), checked to increase."""
    edges = np.concatenate([b.ticks if has_clock else b.times_s for b in blocks]) if blocks else np.empty(0)
    if edges.size > 1:
        steps = np.diff(edges)
        if not np.all(steps > 0):
            k = int(np.argmax(~(steps > 0)))
            raise RecordingError(
                path,
                f"{topic}: edge {k + 1} of {edges.size} is not after edge {k} "
                f"({edges[k + 1].item()!r} after {edges[k].item()!r} {'ticks' if has_clock else 's'}); "
                f"edges must increase",
            )
    return edges


def _edge_times_s(
    path: Path, topic: str, edges: np.ndarray, clock: float | None, offset_ns: int, *, stacklevel: int
) -> tuple[np.ndarray, float | None]:
    """Edge times in s from the recording's start, the counter starting ``offset_ns`` after it, and the clock kept.

    The clock is kept (the ticks shifted exactly) when the offset is a whole
    number of ticks; otherwise the times are given without it, with a warning.
    """
    if clock is None:
        times = edges.astype(np.float64) + offset_ns / 1e9 if offset_ns else edges.astype(np.float64)
        return times, None
    shift = Fraction(offset_ns) * Fraction(clock) / 10**9
    if shift.denominator == 1:
        edges = edges + int(shift)
        return edges / clock, clock
    warnings.warn(
        f"{path}: the counter of {topic} starts {offset_ns} ns from the recording's start, not a whole "
        f"number of its {clock!r} Hz ticks; its edge times are given in s without a clock",
        RecordingWarning,
        stacklevel=stacklevel,
    )
    return edges / clock + offset_ns / 1e9, None


def _joint_tracks(
    path: Path, contents: _Contents, options: ReadOptions, origin_ns: int | None
) -> dict[str, EncoderTrack]:
    """The ``joints`` of ``options`` as virtual encoders (see :func:`~._ros2_imu.angle_edges`);
    times from ``origin_ns``, or (None) from the earliest stamp of the joints read."""
    lines = options.encoder_lines or DEFAULT_JOINT_LINES
    ids = sorted(cid for cid in contents.channels if contents.kind(cid) == "joint")
    where: dict[str, list[tuple[str, tuple[np.ndarray, np.ndarray]]]] = {}
    names: dict[str, None] = {}
    for cid in ids:
        topic = contents.channels[cid].topic
        try:
            decoded = decode_joint_positions(contents.joints.get(cid, []))
        except ValueError as exc:
            raise RecordingError(path, f"{topic}: {exc} (not a CDR {JOINT_STATE_SCHEMA_NAME} message)") from None
        names.update(dict.fromkeys(decoded.names))
        for joint, series in decoded.positions.items():
            where.setdefault(joint, []).append((topic, series))
    series = {}
    for joint, member in options.joints.items():
        found = where.get(joint, [])
        if not found:
            if not ids:
                topics = sorted(
                    f"{c.topic} ({getattr(contents.schemas.get(c.schema_id), 'name', 'no schema')})"
                    for c in contents.channels.values()
                )
                expected = f"a joint of a {JOINT_STATE_SCHEMA_NAME} topic, but {path} has none (its topics: {topics})"
            elif joint in names:
                expected = f"a joint with positions; in {path} {joint!r} has only velocity or effort"
            else:
                expected = f"one of the joints of {path}: {list(names)}"
            cut = "" if contents.complete else f" (the file is truncated after byte {contents.stop_offset})"
            raise ConfigError(f"joints[{joint!r}]", joint, expected + cut)
        if len(found) > 1:
            raise ConfigError(
                f"joints[{joint!r}]",
                joint,
                f"a joint of one {JOINT_STATE_SCHEMA_NAME} topic; {path} has it on {[t for t, _ in found]}",
            )
        topic, (stamps, positions) = found[0]
        order = np.argsort(stamps, kind="stable")
        stamps, positions = stamps[order], positions[order]
        ok = np.isfinite(positions) & np.concatenate(([True], np.diff(stamps) > 0))  # one angle per stamp
        stamps, positions = stamps[ok], positions[ok]
        if len(stamps) < 2:
            raise RecordingError(
                path, f"{topic}: joint {joint!r} has {len(stamps)} finite position at distinct stamps; an angle needs 2"
            )
        series[member] = (stamps, positions)
    if origin_ns is None:
        origin_ns = min(int(stamps[0]) for stamps, _ in series.values())
    tracks = {}
    for member, (stamps, positions) in series.items():
        times = (stamps - origin_ns) / 1e9
        tracks[member] = EncoderTrack(
            member=member, lines_per_rev=lines, times=angle_edges(times, positions, lines_per_rev=lines), name=member
        )
    return tracks


def _mcap_encoders(
    path: Path, contents: _Contents, options: ReadOptions, origin_ns: int | None, *, stacklevel: int
) -> tuple[dict[str, EncoderTrack], str]:
    """Every encoder of an MCAP file, and what to say of them in a truncation warning."""
    tracks: dict[str, EncoderTrack] = {}
    notes = []
    for channel in sorted(contents.channels.values(), key=lambda c: c.topic):
        if contents.kind(channel.id) != "encoder":
            continue
        track, n_blocks = _encoder_track(
            path, channel, contents.messages.get(channel.id, []), 0 if origin_ns is None else origin_ns,
            stacklevel=stacklevel + 1,
        )
        if track is None:
            continue
        if track.name in tracks:
            raise RecordingError(path, f"has two encoder channels named {track.name!r}")
        tracks[track.name] = track
        until = f", to {track.times[-1]:.3f} s" if track.n_edges else ""
        notes.append(f"{n_blocks} {channel.topic} blocks ({track.n_edges} edges{until})")
    if options.joints:
        for name, track in _joint_tracks(path, contents, options, origin_ns).items():
            if name in tracks:
                raise ConfigError(
                    "joints", options.joints, f"members other than {sorted(tracks)}",
                    hint=f"{path} already has an encoder named {name!r}",
                )
            tracks[name] = track
            notes.append(f"{track.n_edges} edges of joint encoder {name!r}")
    return tracks, "; encoders: " + ", ".join(notes) if notes else ""


def _planetvib_recording(
    path: Path, size: int, contents: _Contents, signal: Channel, options: ReadOptions, *, stacklevel: int
) -> Recording:
    names = _split(signal, CHANNEL_NAMES_KEY)
    units = _split(signal, UNITS_KEY)
    if names is not None and units is not None and len(units) != len(names):
        raise RecordingError(
            path, f"{SIGNAL_TOPIC} metadata names {len(names)} channels but {len(units)} units"
        )
    stream = _join_blocks(
        path,
        signal,
        contents.messages.get(signal.id, []),
        None if names is None else len(names),
        _metadata_rate(path, signal),
    )
    if options.sample_rate is not None and not math.isclose(options.sample_rate, stream.rate, rel_tol=1e-9):
        raise ConfigError(
            "sample_rate",
            options.sample_rate,
            f"None or {stream.rate!r} Hz, the rate {path} records in its blocks",
            hint="leave the sample rate out for planetvib recordings",
        )
    width = stream.samples.shape[1]
    # A foreign writer of our message may leave out the channel metadata.
    names = names or [f"ch{i}" for i in range(width)]
    units = units or [""] * width
    tacho_channel = _find_channel(path, contents, TACHO_TOPIC, required=False)
    tacho = None
    if tacho_channel is not None:
        tacho = _join_blocks(
            path,
            tacho_channel,
            contents.messages.get(tacho_channel.id, []),
            1,
            _metadata_rate(path, tacho_channel),
        )
    start_ns = stream.start_ns
    if not stream.n_blocks:
        # No signal block to say when the run started: the encoders' counter start does.
        start_ns = _counter_origin(path, contents) or 0
    encoders, encoder_note = _mcap_encoders(path, contents, options, start_ns, stacklevel=stacklevel + 1)
    recording = Recording(
        path=path,
        sample_rate=stream.rate,
        channels=names,
        units=units,
        samples=stream.samples,
        tacho=None if tacho is None else tacho.samples[:, 0].copy(),
        tacho_rate=None if tacho is None else tacho.rate,
        labels=_labels(path, contents.metadata),
        scenario=_scenario(path, contents.attachments),
        truncated=not contents.complete,
        start_ns=start_ns,
        encoders=encoders,
    )
    if not contents.complete:
        tacho_note = "" if tacho is None else f" and {tacho.n_blocks} tachometer blocks"
        warnings.warn(
            f"{path} is truncated: {contents.problem}. Recovered {stream.n_blocks} complete "
            f"{SIGNAL_TOPIC} blocks ({recording.n_samples} samples, {recording.duration:.3f} s of "
            f"signal){tacho_note} from the first {contents.stop_offset} of {size} bytes{encoder_note}",
            RecordingWarning,
            stacklevel=stacklevel,
        )
    return recording


# --- MCAP: sensor_msgs/msg/Imu -------------------------------------------------------------

# (channel, unit, Imu field, axis): the channels an Imu topic gives, units from
# REP 103 and the message definition.
_IMU_CHANNELS = (
    ("imu.ax", "m/s^2", "linear_acceleration", 0),
    ("imu.ay", "m/s^2", "linear_acceleration", 1),
    ("imu.az", "m/s^2", "linear_acceleration", 2),
    ("imu.wx", "rad/s", "angular_velocity", 0),
    ("imu.wy", "rad/s", "angular_velocity", 1),
    ("imu.wz", "rad/s", "angular_velocity", 2),
)
_RATE_TOLERANCE = 0.01  # stamps within 1 % of the median interval count as uniform
_GAP = 1.5  # an interval beyond 1.5 median intervals has lost at least one sample


def _imu_recording(
    path: Path,
    size: int,
    contents: _Contents,
    imu_topics: list[str],
    options: ReadOptions,
    *,
    stacklevel: int,
) -> Recording:
    """One Imu topic as a Recording: ``imu.ax, imu.ay, imu.az`` (m/s^2), ``imu.wx, ...`` (rad/s)."""
    topic = _imu_topic(path, imu_topics, options)
    messages, log_times = _imu_messages(path, contents, topic)
    order, stamps, source = _imu_order(path, topic, messages, log_times, stacklevel=stacklevel + 1)
    rate = _stamp_rate(path, topic, stamps, source, options, stacklevel=stacklevel + 1)
    names, units, columns = _imu_columns(path, topic, messages, order)
    selection = select_columns(path, names, options)
    encoders, encoder_note = _mcap_encoders(path, contents, options, int(stamps[0]), stacklevel=stacklevel + 1)
    recording = build_recording(
        path,
        source_format="ros2_imu_mcap",
        columns=columns,
        units=units,
        selection=selection,
        sample_rate=rate,
        options=options,
        start_ns=int(stamps[0]),
        truncated=not contents.complete,
        encoders=encoders,
    )
    if not contents.complete:
        warnings.warn(
            f"{path} is truncated: {contents.problem}. Recovered {len(stamps)} {topic} messages "
            f"({recording.duration:.3f} s of signal) from the first {contents.stop_offset} of {size} bytes"
            f"{encoder_note}",
            RecordingWarning,
            stacklevel=stacklevel,
        )
    frames = np.unique(messages.frame_id.astype(str))
    if len(frames) > 1:
        warnings.warn(
            f"{path}: {topic} carries messages of {len(frames)} frame_ids {list(frames)}; "
            f"they are read as one signal",
            RecordingWarning,
            stacklevel=stacklevel,
        )
    return recording


def _imu_topic(path: Path, imu_topics: list[str], options: ReadOptions) -> str:
    """The Imu topic to read: the one ``options.topic`` names, or the file's only one."""
    if options.topic is None and len(imu_topics) > 1:
        raise ConfigError(
            "topic",
            None,
            f"one of the {IMU_SCHEMA_NAME} topics of {path}: {imu_topics}",
            hint="the file has several IMUs; say which to read",
        )
    return options.topic if options.topic is not None else imu_topics[0]


def _imu_messages(path: Path, contents: _Contents, topic: str) -> tuple[ImuMessages, np.ndarray]:
    """Every message of ``topic`` decoded, in file order, and their MCAP log times (ns)."""
    ids = sorted(c.id for c in contents.channels.values() if c.topic == topic and contents.kind(c.id) == "imu")
    parts = []
    for channel_id in ids:  # rosbag2 writes one channel per topic; others may write several
        raw = contents.imu.get(channel_id)
        if raw is not None and raw.count:
            try:
                parts.append(raw.decode())
            except ImuDecodeError as exc:
                raise RecordingError(
                    path, f"{topic}: message {exc.index} is not a CDR {IMU_SCHEMA_NAME} message: {exc.problem}"
                ) from None
    if not parts:
        cut = "" if contents.complete else f" (the file is truncated after byte {contents.stop_offset})"
        raise RecordingError(path, f"{topic} ({IMU_SCHEMA_NAME}) has no messages{cut}")
    if len(parts) == 1:
        return parts[0]
    messages = ImuMessages(*(np.concatenate(f) for f in zip(*(m for m, _ in parts))))
    return messages, np.concatenate([t for _, t in parts])


def _imu_order(
    path: Path, topic: str, messages: ImuMessages, log_times: np.ndarray, *, stacklevel: int
) -> tuple[np.ndarray, np.ndarray, str]:
    """The samples' order, their sorted stamps (ns) and the clock they come from (header stamps or log times)."""
    # Messages are stored in arrival order; the samples belong in stamp order.
    order = np.argsort(messages.stamp_ns, kind="stable")
    stamps = messages.stamp_ns[order]
    source = "header stamps"
    if len(stamps) > 1 and not np.median(np.diff(stamps)) > 0 and np.median(np.diff(np.sort(log_times))) > 0:
        # Drivers that leave header.stamp at zero exist; the recorder's
        # log_time is the next best clock.
        order = np.argsort(log_times, kind="stable")
        stamps = log_times[order]
        source = "MCAP log times"
        warnings.warn(
            f"{path}: the header stamps of {topic} do not advance; using the MCAP log times instead",
            RecordingWarning,
            stacklevel=stacklevel,
        )
    return order, stamps, source


def _imu_columns(
    path: Path, topic: str, messages: ImuMessages, order: np.ndarray
) -> tuple[list[str], list[str], list[np.ndarray]]:
    """The channels of :data:`_IMU_CHANNELS` the messages hold: names, units and columns in ``order``."""
    names, units, columns = [], [], []
    for name, unit, field_name, axis in _IMU_CHANNELS:
        values = getattr(messages, field_name)
        covariance = getattr(messages, field_name + "_covariance")
        # Imu.msg: "If you have no estimate for one of the data elements ...
        # please set element 0 of the associated covariance matrix to -1".
        if np.all(covariance[:, 0] == -1.0):
            continue
        names.append(name)
        units.append(unit)
        columns.append(values[order, axis])
    if not columns:
        raise RecordingError(
            path, f"{topic}: every message marks both linear_acceleration and angular_velocity as absent"
        )
    return names, units, columns


def _stamp_rate(
    path: Path, topic: str, stamps: np.ndarray, source: str, options: ReadOptions, *, stacklevel: int
) -> float:
    """Sample rate of sorted stamps (ns), Hz; warns about gaps and jitter.

    The median interval tells regular intervals from gaps (over 1.5 median
    intervals); the rate is the reciprocal of the mean regular interval,
    which, unlike the median, is not held to whole nanoseconds.
    """
    if len(stamps) < 2:
        if options.sample_rate is None:
            raise missing_rate(path, f"has only {len(stamps)} message on {topic}, and one stamp gives no rate")
        return options.sample_rate
    intervals = np.diff(stamps).astype(np.float64)
    median = float(np.median(intervals))
    if not median > 0:
        if options.sample_rate is None:
            raise missing_rate(path, f"has {source} on {topic} that do not advance")
        return options.sample_rate
    gaps = intervals > _GAP * median
    regular = intervals[~gaps]
    estimate = _NS_PER_S / float(regular.mean())
    if gaps.any():
        missing = int(np.round(intervals[gaps] / median).sum()) - int(gaps.sum())
        warnings.warn(
            f"{path}: the {source} of {topic} have {int(gaps.sum())} gaps (the longest "
            f"{intervals[gaps].max() / _NS_PER_S:.6g} s, about {missing} samples missing in all); "
            f"the samples are joined as if contiguous",
            RecordingWarning,
            stacklevel=stacklevel,
        )
    jitter = float(np.abs(regular - median).max()) / median
    if options.sample_rate is not None:
        if abs(options.sample_rate / estimate - 1.0) > _RATE_TOLERANCE:
            warnings.warn(
                f"{path}: sample_rate={options.sample_rate:g} Hz was given, but the {source} of "
                f"{topic} say {estimate:.6g} Hz; using {options.sample_rate:g} Hz",
                RecordingWarning,
                stacklevel=stacklevel,
            )
        return options.sample_rate
    if jitter > _RATE_TOLERANCE:
        warnings.warn(
            f"{path}: the {source} of {topic} jitter by up to {jitter:.1%} of the median interval "
            f"({median:.0f} ns, more than {_RATE_TOLERANCE:.0%}); using their mean rate {estimate:.6g} Hz "
            f"(pass sample_rate= to set it)",
            RecordingWarning,
            stacklevel=stacklevel,
        )
    return estimate


# --- the dispatch table ------------------------------------------------------------------


class _Format(NamedTuple):
    name: str
    suffixes: tuple[str, ...]  # how the file name ends, lower case (".csv.gz" counts)
    magic: tuple[bytes, ...]  # leading bytes that identify the kind; () if it has none
    read: Callable[..., Recording]  # (path: Path, *, stacklevel: int, options: ReadOptions) -> Recording


_FORMATS: tuple[_Format, ...] = (
    _Format("MCAP", (".mcap",), (MCAP_MAGIC,), _read_mcap),
    # RIFF is little-endian WAV, RIFX big-endian, RF64 the 64-bit form (EBU Tech 3306).
    _Format("WAV", (".wav",), (b"RIFF", b"RIFX", b"RF64"), _read_wav),
    # A v4 MAT-file has no text header, so only its suffix tells it.
    _Format("MATLAB", (".mat",), (b"MATLAB",), _read_mat),
    _Format("NPY", (".npy",), (b"\x93NUMPY",), _read_npy),
    _Format("CSV", CSV_SUFFIXES, (), _read_csv),
)
"""The kinds of file :func:`read_recording` can read, tried in order: first by
magic, then by suffix.  Add a reader here; its ``read`` takes the path, the
``stacklevel`` that a warning raised in its own body should use, and the
checked :class:`~._base.ReadOptions` (each reader uses those that apply)."""

_SNIFF_BYTES = 64


def read_recording(
    path: str | os.PathLike,
    *,
    sample_rate: float | None = None,
    columns: list[str] | None = None,
    channels: dict[str, str] | None = None,
    variable: str | None = None,
    time_column: str | None = None,
    speed_rad_s: float | None = None,
    topic: str | None = None,
    joints: dict[str, str] | None = None,
    encoders: dict[str, str] | None = None,
    encoder_lines: int | None = None,
    channel_units: dict[str, str] | None = None,
) -> Recording:
    """Read a recording of any kind planetvib knows: MCAP, CSV, WAV, MATLAB, NPY.

    The kind is told by the file's first bytes, then by its name's suffix
    (see :mod:`planetvib.data` for the table).  A file that does not describe
    itself needs the options below; each reader uses those that apply to its
    format and ignores the others, and an error names any that is missing.

    Parameters
    ----------
    path : str or os.PathLike
        The file.
    sample_rate : float, optional
        Sample rate, Hz, > 0.  Required for NPY files, for CSV files without
        a time column and for MATLAB files without a rate variable.  A rate
        the file declares itself (planetvib MCAP, WAV header, MATLAB ``fs``)
        must not be contradicted; one measured from time stamps (ROS 2 Imu
        stamps, a CSV time column) is overridden.
    columns : list of str, optional
        Names of the columns of a file that has none: CSV without a header
        row, WAV, MATLAB and NPY arrays.  Default ``ch0, ch1, ...``; for a
        CSV with a header they replace the header.
    channels : dict of str to str, optional
        ``{channel: column}``: read only these columns, in this order, under
        these names (``{"ring2.ax": "a1"}``).  A column is a name or a
        0-based position.  The name ``tacho`` makes its column the
        tachometer.  Ignored for planetvib MCAP files.
    channel_units : dict of str to str, optional
        ``{channel: unit}``: the unit of a channel's column, converted to
        m/s^2 on read: ``"g"`` (standard gravity, exactly 9.80665 m/s^2,
        CGPM 1901 and ISO 80000-3), ``"m/s^2"`` or ``"mm/s^2"``; the
        channel's unit is then ``"m/s^2"``.  Keyed by channel name (the name
        in ``channels``, else the column's own).  A unit the file declares
        (a ROS 2 Imu) may only be repeated.  Ignored for planetvib MCAP
        files, which record their units.
    variable : str, optional
        The MATLAB variable that holds the signal (``s.x`` for a struct
        field); required when the file holds several arrays.
    time_column : str, optional
        The CSV column that holds the time in seconds; by default one named
        ``t``, ``time``, ``time_s`` or ``timestamp``.
    speed_rad_s : float, optional
        Input speed, rad/s, stored as the label ``speed_rad_s`` of a foreign
        file.  Ignored for planetvib MCAP files, whose labels hold their
        speeds.
    topic : str, optional
        The MCAP topic to read, required when a file has several
        ``sensor_msgs/msg/Imu`` topics.
    joints : dict of str to str, optional
        ``{joint: member}`` (MCAP files): the angle (``position``, rad) of
        each ``sensor_msgs/msg/JointState`` joint becomes a virtual encoder
        named by the member, of ``encoder_lines`` lines (default 1024), its
        edges where the unwrapped, PCHIP-interpolated angle crosses a line.
    encoders : dict of str to str, optional
        ``{name: column}`` (CSV files): the column holds an encoder's edge
        times, s, on the time column's clock (``NaN`` or empty cells at the
        end pad a shorter column); ``name`` is also the member it sits on.
        Edge columns are never signal channels.
    encoder_lines : int, optional
        Lines per revolution of those encoders; required with ``encoders``.

    Returns
    -------
    Recording
        Signal (float64, shape (n_samples, n_channels), channel units), sample
        rate (Hz), tachometer, labels, scenario and shaft encoders
        (``.encoders``: a planetvib file's own, and those asked for).

    Raises
    ------
    RecordingError
        If the file is missing, empty, a directory, of no known kind, or
        unreadable as its kind; the message names the file and the problem.
    ConfigError
        If an option is invalid, contradicts the file, names a column,
        variable, topic or joint the file does not have (the message lists
        those it has), or is missing (the error's field names it:
        ``sample_rate``, ``variable``, ``topic``, ``encoder_lines``).
        A unit of ``channel_units`` that is not one of ``g``, ``m/s^2``,
        ``mm/s^2`` is refused before the file is read (the message names the
        channel, the unit and those accepted).

    Warns
    -----
    RecordingWarning
        If the file is truncated (the message says how much was recovered),
        or its time stamps have gaps or jitter.

    Examples
    --------
    A CSV of two accelerometers on ring 2's rim, at 0 deg in g and at 90 deg
    in mm/s^2, read in m/s^2:

    >>> import pathlib, tempfile
    >>> with tempfile.TemporaryDirectory() as folder:
    ...     path = pathlib.Path(folder) / "rig.csv"
    ...     _ = path.write_text("a1,a2\\n0.5,1000\\n-1,250\\n")
    ...     rec = read_recording(path, sample_rate=2560.0,
    ...                          channels={"ring2.tan0": "a1", "ring2.tan90": "a2"},
    ...                          channel_units={"ring2.tan0": "g", "ring2.tan90": "mm/s^2"})
    >>> rec.channels, rec.units
    (['ring2.tan0', 'ring2.tan90'], ['m/s^2', 'm/s^2'])
    >>> rec.channel("ring2.tan0").tolist(), rec.channel("ring2.tan90").tolist()
    ([4.903325, -9.80665], [1.0, 0.25])
    """
    options = make_options(
        sample_rate=sample_rate,
        columns=columns,
        channels=channels,
        variable=variable,
        time_column=time_column,
        speed_rad_s=speed_rad_s,
        topic=topic,
        joints=joints,
        encoders=encoders,
        encoder_lines=encoder_lines,
        channel_units=channel_units,
    )
    p, _ = _check_file(path)
    with _open(p) as f:
        try:
            head = f.read(_SNIFF_BYTES)
        except OSError as exc:
            raise RecordingError(p, f"cannot read the file: {exc.strerror or exc}") from None
    for fmt in _FORMATS:
        if any(head.startswith(magic) for magic in fmt.magic):
            return fmt.read(p, stacklevel=3, options=options)
    name = p.name.lower()
    for fmt in _FORMATS:
        if name.endswith(fmt.suffixes):
            return fmt.read(p, stacklevel=3, options=options)  # its reader says what is wrong with the bytes
    known = "; ".join(f"{fmt.name} ({', '.join(fmt.suffixes)})" for fmt in _FORMATS)
    raise RecordingError(
        p,
        f"is not a kind of recording planetvib can read: it starts with "
        f"{_show(head[:16])} and has suffix {p.suffix!r}; readable kinds: {known}",
    )


def read_mcap(
    path: str | os.PathLike,
    *,
    topic: str | None = None,
    sample_rate: float | None = None,
    channels: dict[str, str] | None = None,
    speed_rad_s: float | None = None,
    joints: dict[str, str] | None = None,
    encoder_lines: int | None = None,
    channel_units: dict[str, str] | None = None,
) -> Recording:
    """Read an MCAP recording: planetvib's own blocks, or a ROS 2 IMU topic.

    The summary section is used when the file has one; a file without a
    Footer is walked record by record and every complete chunk is kept.

    A file with planetvib's ``/ring2/accel`` channel
    (``planetvib_msgs/msg/VibrationBlock``) is read as planetvib wrote it.
    Otherwise its ``sensor_msgs/msg/Imu`` topic (CDR, one sample per
    message, as ROS 2 drivers, rosbag2 and Foxglove record it) gives the
    channels ``imu.ax, imu.ay, imu.az`` (m/s^2, ``linear_acceleration``) and
    ``imu.wx, imu.wy, imu.wz`` (rad/s, ``angular_velocity``); a quantity
    whose covariance element 0 is -1 in every message (the message's mark
    for "no estimate") is left out.  All messages of the topic are decoded
    at once (:func:`~planetvib.data.decode_imu_messages`).  Samples are put
    in header-stamp order; the sample rate is the mean of the regular stamp
    intervals (those within 1.5 times the median).

    Parameters
    ----------
    path : str or os.PathLike
        An MCAP file.
    topic : str, optional
        The Imu topic to read; required if the file has several.
        ``"/ring2/accel"`` (or None) reads planetvib's blocks when present.
    sample_rate : float, optional
        Hz.  For an Imu topic it overrides the rate from the stamps (with a
        warning if they differ by more than 1 %); for a planetvib file it
        must equal the recorded rate.
    channels : dict of str to str, optional
        ``{channel: imu column}`` to select and rename Imu channels
        (``{"ring2.ax": "imu.ax"}``).  Ignored for planetvib files.
    speed_rad_s : float, optional
        Input speed, rad/s, stored as the label ``speed_rad_s`` of an Imu
        recording.  Ignored for planetvib files.
    joints : dict of str to str, optional
        ``{joint: member}``: ``sensor_msgs/msg/JointState`` joints whose
        angles become virtual encoders (see :func:`read_recording`).
    encoder_lines : int, optional
        Lines per revolution of those virtual encoders, default 1024.
    channel_units : dict of str to str, optional
        ``{channel: unit}``, as for :func:`read_recording`: an Imu channel
        declares its unit (m/s^2, rad/s), which this may only repeat.
        Ignored for planetvib files.

    Returns
    -------
    Recording
        ``truncated`` is True when the file was cut short.  An Imu
        recording's labels are ``{"source_format": "ros2_imu_mcap"}`` (plus
        ``speed_rad_s``), its ``start_ns`` the first header stamp.
        ``encoders`` holds the file's ``/encoders/<name>`` topics (of a cut
        file, the edges of its complete chunks) and the joints asked for.

    Raises
    ------
    RecordingError
        If the file is not MCAP (missing, empty, a directory, wrong magic), is
        corrupt, has neither a ``/ring2/accel`` block channel nor an Imu
        channel (the message lists the topics it has), its blocks have a gap
        or an overlap, or an Imu message is not plain CDR.
    ConfigError
        If ``topic`` is needed or names no readable topic (the message lists
        them), or ``sample_rate`` contradicts a planetvib file.

    Warns
    -----
    RecordingWarning
        If the file is truncated (how many blocks and seconds were recovered),
        its summary is unreadable and it was read record by record, or Imu
        stamps have gaps, jitter by more than 1 %, or do not advance (the
        MCAP log times are used instead).

    Examples
    --------
    An IMU bag as a ROS 2 driver and rosbag2 record it (one message per
    sample, here 500 Hz, written with ``mcap_ros2``): the rate comes from the
    header stamps.

    >>> import pathlib, tempfile
    >>> from mcap_ros2.writer import Writer
    >>> from planetvib.data import IMU_SCHEMA_NAME, IMU_SCHEMA_TEXT
    >>> def imu(stamp_ns, ax):  # the fields a driver fills; the others are zero
    ...     stamp = {"sec": stamp_ns // 10**9, "nanosec": stamp_ns % 10**9}
    ...     return {"header": {"stamp": stamp, "frame_id": "imu_link"},
    ...             "linear_acceleration": {"x": ax, "y": 0.0, "z": 9.81}}
    >>> t0 = 1_700_000_000 * 10**9  # ROS time: ns since 1970
    >>> with tempfile.TemporaryDirectory() as folder:
    ...     path = pathlib.Path(folder) / "bag.mcap"
    ...     with open(path, "wb") as f:
    ...         bag = Writer(f)
    ...         schema = bag.register_msgdef(IMU_SCHEMA_NAME, IMU_SCHEMA_TEXT)
    ...         for i in range(500):
    ...             stamp = t0 + i * 2_000_000
    ...             bag.write_message("/imu", schema, imu(stamp, 0.01 * i), log_time=stamp)
    ...         bag.finish()
    ...     rec = read_mcap(path, channels={"ring2.ax": "imu.ax", "ring2.az": "imu.az"})
    >>> rec.channels, rec.units, rec.sample_rate
    (['ring2.ax', 'ring2.az'], ['m/s^2', 'm/s^2'], 500.0)
    >>> rec.start_ns == t0, rec.labels
    (True, {'source_format': 'ros2_imu_mcap'})
    >>> rec.channel("ring2.ax")[:3].tolist()
    [0.0, 0.01, 0.02]
    """
    options = make_options(
        sample_rate=sample_rate,
        channels=channels,
        speed_rad_s=speed_rad_s,
        topic=topic,
        joints=joints,
        encoder_lines=encoder_lines,
        channel_units=channel_units,
    )
    return _read_mcap(path, stacklevel=3, options=options)


def read_encoders(
    path: str | os.PathLike,
    *,
    joints: dict[str, str] | None = None,
    encoders: dict[str, str] | None = None,
    encoder_lines: int | None = None,
    columns: list[str] | None = None,
    start_ns: int | None = None,
) -> dict[str, EncoderTrack]:
    """Read only the shaft encoders of a file, for a file that holds encoders and no signal.

    A CSV file of edge-time columns, or an MCAP file of ``JointState``
    joints, recorded beside the vibration file: read the vibration with
    :func:`read_recording`, these with ``start_ns=recording.start_ns`` when
    both files share a clock, and join them with
    ``dataclasses.replace(recording, encoders=...)``.

    Parameters
    ----------
    path : str or os.PathLike
        An MCAP or CSV file.
    joints, encoders, encoder_lines, columns
        As for :func:`read_recording` (``encoders`` and ``columns`` for CSV,
        ``joints`` for MCAP; ``encoder_lines`` for both).
    start_ns : int, optional
        The time, integer ns on the file's clock, that the edge times count
        from.  Default: for MCAP, the start of its ``/ring2/accel`` signal,
        else the counter start of its first encoder topic, else the earliest
        stamp of the joints read; for CSV, the first value of its time
        column if it has one (it is not an edge column), else 0.

    Returns
    -------
    dict of str to EncoderTrack
        By name; empty if the file has none and none were asked for.

    Raises
    ------
    RecordingError
        If the file is not MCAP or CSV, or is unreadable.
    ConfigError
        As for :func:`read_recording`.

    Examples
    --------
    A CSV of edge times from two counters, beside the vibration file: the
    sun's edges end earlier, so its column ends with empty cells.

    >>> import pathlib, tempfile
    >>> with tempfile.TemporaryDirectory() as folder:
    ...     path = pathlib.Path(folder) / "edges.csv"
    ...     _ = path.write_text("t_ring1,t_sun\\n0.010,0.020\\n0.035,0.045\\n0.060,\\n")
    ...     tracks = read_encoders(path, encoders={"ring1": "t_ring1", "sun": "t_sun"}, encoder_lines=1024)
    >>> tracks["sun"]
    EncoderTrack(name='sun', member='sun', lines_per_rev=1024, 2 edges, unknown clock)
    >>> tracks["ring1"].times.tolist()
    [0.01, 0.035, 0.06]
    """
    options = make_options(joints=joints, encoders=encoders, encoder_lines=encoder_lines, columns=columns)
    if start_ns is not None and (isinstance(start_ns, bool) or not isinstance(start_ns, (int, np.integer))):
        raise ConfigError("start_ns", start_ns, "an integer number of nanoseconds, or None")
    p, size = _check_file(path)
    with _open(p) as f:
        head = f.read(_SNIFF_BYTES)
    if head.startswith(MCAP_MAGIC):
        contents = _read_contents(p, size, stacklevel=3, joints=options.joints is not None)
        origin = start_ns
        if origin is None:
            signal = _find_channel(p, contents, SIGNAL_TOPIC, required=False)
            stamps = [] if signal is None else [
                decode_block(d).start_ns for d in contents.messages.get(signal.id, [])
            ]
            origin = min(stamps) if stamps else _counter_origin(p, contents)
        tracks, note = _mcap_encoders(p, contents, options, origin, stacklevel=2)
        if not contents.complete:
            warnings.warn(
                f"{p} is truncated: {contents.problem}. Read the complete chunks, the first "
                f"{contents.stop_offset} of {size} bytes{note}",
                RecordingWarning,
                stacklevel=2,
            )
        return tracks
    if not p.name.lower().endswith(CSV_SUFFIXES):
        raise RecordingError(
            p,
            f"holds no encoders planetvib reads: encoders come from MCAP files ({ENCODER_SCHEMA_NAME} topics, "
            f"{JOINT_STATE_SCHEMA_NAME} joints) and CSV files of edge times ({', '.join(CSV_SUFFIXES)})",
        )
    frame, names, first_line = _load_csv(p, options)
    edge_columns = _edge_columns(p, names, options)
    if start_ns is None:
        time_index = _time_column(p, names, options, skip=set(edge_columns.values()))
        start_ns = 0
        if time_index is not None:
            column = frame.iloc[:, time_index]
            rows = int(np.flatnonzero(column.notna().to_numpy())[-1]) + 1 if column.notna().any() else 0
            if rows:
                start_ns = round(float(_numeric_column(p, column.iloc[:rows], names[time_index], first_line)[0]) * 1e9)
    return _csv_encoders(p, frame, names, first_line, edge_columns, options, int(start_ns))


def _counter_origin(path: Path, contents: _Contents) -> int | None:
    """The counter start of the first encoder topic with a block (None if there is none):
    the recording's start when there is no signal to say it."""
    for _, cid in sorted((c.topic, c.id) for c in contents.channels.values() if contents.kind(c.id) == "encoder"):
        datas = contents.messages.get(cid)
        if datas:
            try:
                return decode_encoder_block(datas[0]).counter_start_ns
            except ValueError as exc:
                raise RecordingError(
                    path, f"message 0 on {contents.channels[cid].topic} is not a valid EncoderBlock: {exc}"
                ) from None
    return None


def read_labels(path: str | os.PathLike) -> dict:
    """Read only the labels of an MCAP recording, without touching its chunks.

    Parameters
    ----------
    path : str or os.PathLike
        An MCAP file.

    Returns
    -------
    dict
        The labels of the ``planetvib.run`` metadata record, with their JSON
        types (including ``planetvib_version``); empty if there is none.

    Raises
    ------
    RecordingError
        If the file is not MCAP or the record is unreadable.

    Examples
    --------
    The labels of a run, without reading its signal (what a dataset index
    does for thousands of files):

    >>> import pathlib, tempfile
    >>> from planetvib.data import write_recording
    >>> with tempfile.TemporaryDirectory() as folder:
    ...     path = write_recording(pathlib.Path(folder) / "run.mcap", samples=np.zeros((256, 1)),
    ...                            sample_rate=2560.0, channels=["ring2.ax"], units=["m/s^2"],
    ...                            labels={"eccentricity_um": 20.0, "severity": "mild"})
    ...     labels = read_labels(path)
    >>> labels["eccentricity_um"], labels["severity"], sorted(labels)
    (20.0, 'mild', ['eccentricity_um', 'planetvib_version', 'severity'])
    """
    p, size = _check_file(path)
    with _open(p) as f:
        try:
            if f.read(len(MCAP_MAGIC)) != MCAP_MAGIC:
                raise RecordingError(p, "is not an MCAP file (its first 8 bytes are not the MCAP magic)")
            records: list[Metadata] = []
            try:
                if _footer_summary_start(f, size):
                    # The metadata index points straight at the record.
                    f.seek(0)
                    records = [m for m in SeekingReader(f).iter_metadata() if m.name == METADATA_NAME]
                    return _labels(p, records)
            except _CORRUPT:
                pass  # an unreadable summary: walk the records instead
            walk = _Walk(f, size)
            for _, opcode, body in walk.records(frozenset({Opcode.METADATA})):
                if opcode == Opcode.METADATA and body is not None:
                    record = Metadata.read(ReadDataStream(io.BytesIO(body)))
                    if record.name == METADATA_NAME:
                        records.append(record)
                        break
            return _labels(p, records)
        except _CORRUPT as exc:
            raise RecordingError(p, f"unreadable metadata: {exc}") from None
        except OSError as exc:
            raise RecordingError(p, f"cannot read the file: {exc.strerror or exc}") from None
