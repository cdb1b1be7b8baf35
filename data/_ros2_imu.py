"""ROS 2 ``sensor_msgs`` messages in CDR, decoded a whole topic at a time: Imu and JointState.

``sensor_msgs/msg/JointState`` (:data:`JOINT_STATE_SCHEMA_TEXT`), the ROS way
of publishing a shaft's angle, is in the second half of this module:
:func:`decode_joint_positions` reads the header stamps and ``position`` of
every joint, a whole topic at once wherever the messages share a layout, and
:func:`angle_edges` turns an angle into the edges of a virtual encoder.

ROS 2 drivers and Foxglove record an IMU as one message per sample, so a
minute at 1 kHz is 60 000 messages; decoding them one by one in Python (what a
generic decoder such as ``mcap_ros2`` does) costs tens of microseconds each.
Apart from the ``header.frame_id`` string, every field of the message has a
fixed size, so all messages with the same frame_id length (in practice: all
of them) share one byte layout.  :func:`decode_imu_rows` therefore stacks the
raw messages into a 2-D ``uint8`` array, one row per message, and reads every
field of every message at once through a numpy structured dtype whose offsets
are that layout.

The message
-----------
``sensor_msgs/msg/Imu`` (ros2/common_interfaces, ``sensor_msgs/msg/Imu.msg``;
the text is :data:`IMU_SCHEMA_TEXT`)::

    std_msgs/Header header                 # stamp (sec, nanosec), frame_id
    geometry_msgs/Quaternion orientation   # x, y, z, w
    float64[9] orientation_covariance      # row major about x, y, z
    geometry_msgs/Vector3 angular_velocity         # rad/s
    float64[9] angular_velocity_covariance
    geometry_msgs/Vector3 linear_acceleration      # m/s^2
    float64[9] linear_acceleration_covariance

Units are those of REP 103 (rad/s, m/s^2).  The message's own comments say
that a driver without an estimate of one of the three quantities sets
element 0 of its covariance to -1.

The CDR layout
--------------
Classic CDR as ROS 2 middlewares put it on the wire (XCDR version 1,
DDS-XTypes 1.3 §7.4.3; RTPS encapsulation header, DDSI-RTPS 2.5 §10.5).
Every primitive is aligned to its own size, counted from the end of the
4-byte encapsulation header (byte 4), with at most 8-byte alignment; a string
is a uint32 length that counts its terminating NUL, then the bytes and the NUL
(OMG CORBA 3.3 part 2, §9.3.2.7); a fixed-size array such as ``float64[9]``
has no length prefix (§9.3.2.5).  Offsets from the start of the message, with
``L`` the frame_id length field::

    0      4 bytes  encapsulation: 0x00 0x01 (CDR_LE) or 0x00 0x00 (CDR_BE), 2 option bytes
    4      int32    header.stamp.sec
    8      uint32   header.stamp.nanosec
    12     uint32   L = len(frame_id in UTF-8) + 1
    16     L bytes  header.frame_id and its NUL
           0-7 pad  up to p = 4 + ceil8(12 + L), the next multiple of 8 after byte 4
    p      4 float64   orientation
    p+32   9 float64   orientation_covariance
    p+104  3 float64   angular_velocity
    p+128  9 float64   angular_velocity_covariance
    p+200  3 float64   linear_acceleration
    p+224  9 float64   linear_acceleration_covariance
    p+296           end; a serialiser may pad the message further, which is ignored

Everything after the string is float64, so once ``p`` is 8-aligned no other
padding occurs.  Some serialisers write an empty string as ``L = 0`` with no
NUL; the layout above covers that too.  Parameter-list (PL_CDR) and XCDR2
encapsulations are refused: ROS 2 middlewares do not use them for this type.
"""

from __future__ import annotations

import struct
from typing import NamedTuple, Sequence

import numpy as np

from planetvib.data._schema import HEADER_DEPENDENCIES

__all__ = [
    "IMU_SCHEMA_NAME",
    "IMU_SCHEMA_TEXT",
    "ImuDecodeError",
    "ImuMessages",
    "decode_imu_messages",
    "decode_imu_rows",
    "JOINT_STATE_SCHEMA_NAME",
    "JOINT_STATE_SCHEMA_TEXT",
    "JointPositions",
    "decode_joint_positions",
    "angle_edges",
]

IMU_SCHEMA_NAME = "sensor_msgs/msg/Imu"
"""The ROS 2 type name, as rosbag2 and Foxglove write it in the MCAP Schema record."""

IMU_SCHEMA_NAMES = frozenset({IMU_SCHEMA_NAME, "sensor_msgs/Imu"})
"""Names under which MCAP writers record the type (some drop the ``/msg/``)."""

_SEPARATOR = "=" * 80

IMU_SCHEMA_TEXT = f"""\
std_msgs/Header header
geometry_msgs/Quaternion orientation
float64[9] orientation_covariance
geometry_msgs/Vector3 angular_velocity
float64[9] angular_velocity_covariance
geometry_msgs/Vector3 linear_acceleration
float64[9] linear_acceleration_covariance
{HEADER_DEPENDENCIES}{_SEPARATOR}
MSG: geometry_msgs/Quaternion
float64 x 0
float64 y 0
float64 z 0
float64 w 1
{_SEPARATOR}
MSG: geometry_msgs/Vector3
float64 x
float64 y
float64 z
"""
"""The message definition with its dependencies, in the concatenated ``.msg``
form that rosbag2 stores as MCAP schema data (MCAP registry, "ros2msg")."""

_NS_PER_S = 1_000_000_000
_HEAD = 16  # encapsulation, sec, nanosec, frame_id length
# (field, offset after p, float64 count): the fixed part of the layout above.
_FIELDS = (
    ("orientation", 0, 4),
    ("orientation_covariance", 32, 9),
    ("angular_velocity", 104, 3),
    ("angular_velocity_covariance", 128, 9),
    ("linear_acceleration", 200, 3),
    ("linear_acceleration_covariance", 224, 9),
)
_FIXED = 296  # bytes from p to the end: 37 float64
_MIN_SIZE = 4 + 16 + _FIXED  # L = 0: p = 4 + ceil8(12) = 20


def fixed_offset(frame_id_length: int | np.ndarray) -> int | np.ndarray:
    """Offset ``p`` of ``orientation``: the first multiple of 8 after byte 4 past the string.

    Parameters
    ----------
    frame_id_length : int or ndarray of int
        The string's length field ``L`` (bytes, NUL included).
    """
    return 4 + (12 + frame_id_length + 7) // 8 * 8


def message_size(frame_id_length: int | np.ndarray) -> int | np.ndarray:
    """Bytes an Imu message with frame_id length field ``L`` needs (without trailing padding)."""
    return fixed_offset(frame_id_length) + _FIXED


class ImuMessages(NamedTuple):
    """The fields of n Imu messages, as arrays in message order.

    Attributes
    ----------
    stamp_ns : ndarray, shape (n,), int64
        ``header.stamp`` as integer nanoseconds (``sec * 1e9 + nanosec``).
    frame_id : ndarray, shape (n,), object (str)
        ``header.frame_id``.
    orientation : ndarray, shape (n, 4), float64
        Quaternion x, y, z, w.
    orientation_covariance : ndarray, shape (n, 9), float64
        Row-major 3x3, rad^2.
    angular_velocity : ndarray, shape (n, 3), float64
        x, y, z, rad/s.
    angular_velocity_covariance : ndarray, shape (n, 9), float64
        (rad/s)^2.
    linear_acceleration : ndarray, shape (n, 3), float64
        x, y, z, m/s^2.
    linear_acceleration_covariance : ndarray, shape (n, 9), float64
        (m/s^2)^2.

    Examples
    --------
    Two messages as a ROS 2 driver serialises them (little-endian CDR,
    frame_id ``imu``; the layout of the module docstring), decoded at once:

    >>> import struct
    >>> def imu(sec, ax):  # header, then the 37 float64 of orientation, angular_velocity, ...
    ...     head = struct.pack("<4siII4s", b"\\x00\\x01\\x00\\x00", sec, 0, 4, b"imu\\x00")
    ...     return head + struct.pack("<37d", 0, 0, 0, 1, *[0] * 9, 0, 0, 0.5, *[0] * 9, ax, 0, 9.81, *[0] * 9)
    >>> msgs = decode_imu_messages([imu(1, 0.1), imu(2, 0.2)])
    >>> msgs.stamp_ns.tolist(), msgs.frame_id.tolist()
    ([1000000000, 2000000000], ['imu', 'imu'])
    >>> msgs.linear_acceleration.tolist(), msgs.angular_velocity[:, 2].tolist()
    ([[0.1, 0.0, 9.81], [0.2, 0.0, 9.81]], [0.5, 0.5])
    """

    stamp_ns: np.ndarray
    frame_id: np.ndarray
    orientation: np.ndarray
    orientation_covariance: np.ndarray
    angular_velocity: np.ndarray
    angular_velocity_covariance: np.ndarray
    linear_acceleration: np.ndarray
    linear_acceleration_covariance: np.ndarray


class ImuDecodeError(ValueError):
    """Bytes that are not a plain-CDR Imu message.

    Attributes
    ----------
    index : int
        Which message (row) is wrong.
    problem : str
        What is wrong with it.

    Examples
    --------
    The error names the message that is wrong, here the second, cut short:

    >>> import struct
    >>> ok = struct.pack("<4siII4s37d", b"\\x00\\x01\\x00\\x00", 1, 0, 4, b"imu\\x00", *[0.0] * 37)
    >>> try:
    ...     decode_imu_messages([ok, ok[:-8], ok])
    ... except ImuDecodeError as exc:
    ...     print(exc.index, "-", exc.problem)
    1 - 308 bytes, shorter than the 316 bytes of any Imu message
    """

    def __init__(self, index: int, problem: str):
        self.index = int(index)
        self.problem = problem
        super().__init__(f"message {self.index}: {problem}")

    def renumbered(self, index: np.ndarray) -> "ImuDecodeError":
        """The same error for the caller's numbering, where row i is message ``index[i]``."""
        return ImuDecodeError(int(index[self.index]), self.problem)


def _empty(n: int) -> ImuMessages:
    return ImuMessages(
        np.empty(n, np.int64),
        np.empty(n, object),
        *(np.empty((n, count)) for _, _, count in _FIELDS),
    )


def _layout(frame_id_length: int, itemsize: int, order: str) -> np.dtype:
    """Structured dtype of one message row: the layout of the module docstring."""
    p = int(fixed_offset(frame_id_length))
    return np.dtype(
        {
            "names": ["sec", "nanosec"] + [name for name, _, _ in _FIELDS],
            "formats": [order + "i4", order + "u4"] + [(order + "f8", (count,)) for _, _, count in _FIELDS],
            "offsets": [4, 8] + [p + offset for _, offset, _ in _FIELDS],
            "itemsize": itemsize,
        }
    )


def decode_imu_rows(rows: np.ndarray) -> ImuMessages:
    """Decode Imu messages of equal byte length, stacked one per row.

    Messages are grouped by byte order and frame_id length; each group is
    read through one structured-dtype view of ``rows``, so the cost is a few
    numpy passes over the bytes whatever the number of messages.

    Parameters
    ----------
    rows : ndarray, shape (n, size), uint8
        One CDR message per row, encapsulation header included, all ``size``
        bytes long.

    Returns
    -------
    ImuMessages
        Native-endian arrays; values are bit-for-bit those of the message.

    Raises
    ------
    ImuDecodeError
        A ValueError naming the first offending row (``index``): an
        encapsulation other than plain CDR_LE/CDR_BE, a message shorter than
        its frame_id length implies, or a frame_id that is not UTF-8.
    """
    rows = np.ascontiguousarray(rows, dtype=np.uint8)
    if rows.ndim != 2:
        raise ValueError(f"rows must be a 2-D uint8 array (messages, bytes), got shape {rows.shape}")
    n, size = rows.shape
    out = _empty(n)
    if n == 0:
        return out
    if size < _MIN_SIZE:
        raise ImuDecodeError(0, f"{size} bytes, shorter than the {_MIN_SIZE} bytes of any Imu message")
    kind = rows[:, 1]
    bad = (rows[:, 0] != 0) | (kind > 1)
    if bad.any():
        i = int(np.argmax(bad))
        raise ImuDecodeError(
            i,
            f"encapsulation {bytes(rows[i, :2]).hex(' ')}; only plain CDR "
            f"(00 01 little-endian, 00 00 big-endian) is supported",
        )
    little = kind == 1
    length_bytes = np.ascontiguousarray(rows[:, 12:16])
    lengths = np.where(little, length_bytes.view("<u4")[:, 0], length_bytes.view(">u4")[:, 0]).astype(np.int64)
    need = message_size(lengths)
    short = need > size
    if short.any():
        i = int(np.argmax(short))
        raise ImuDecodeError(
            i, f"{size} bytes, but its frame_id length field {lengths[i]} needs at least {need[i]}"
        )
    for order, is_little in (("<", True), (">", False)):
        in_order = little == is_little
        if not in_order.any():
            continue
        for length in np.unique(lengths[in_order]):
            length = int(length)
            select = in_order & (lengths == length)
            everything = bool(select.all())
            # A view of all rows with this group's offsets (no copy); only
            # this group's rows are then taken from it.
            view = rows.view(_layout(length, size, order))[:, 0]
            where = slice(None) if everything else np.flatnonzero(select)
            part = view if everything else view[where]
            out.stamp_ns[where] = part["sec"].astype(np.int64) * _NS_PER_S + part["nanosec"]
            for name, _, _ in _FIELDS:
                getattr(out, name)[where] = part[name]
            out.frame_id[where] = _frame_ids(rows, where, length)
    return out


def _frame_ids(rows: np.ndarray, where: slice | np.ndarray, length: int) -> np.ndarray:
    """Decode each distinct frame_id once, then spread them to their messages."""
    count = rows.shape[0] if isinstance(where, slice) else len(where)
    if length <= 1:  # "" written as L = 1 (just the NUL) or L = 0 (nothing)
        return np.full(count, "", dtype=object)
    # The string without its NUL, as one opaque item per row so that np.unique
    # compares whole strings.
    text = np.ascontiguousarray(rows[where, _HEAD : _HEAD + length - 1]).view(f"V{length - 1}")[:, 0]
    unique, inverse = np.unique(text, return_inverse=True)
    decoded = np.empty(len(unique), dtype=object)
    for j, raw in enumerate(unique):
        try:
            decoded[j] = bytes(raw).decode("utf-8")
        except UnicodeDecodeError as exc:
            first = int(np.flatnonzero(inverse == j)[0])
            raise ImuDecodeError(first, f"header.frame_id is not UTF-8 ({exc})") from None
    return decoded[inverse.reshape(-1)]


def decode_imu_messages(messages: Sequence[bytes | bytearray | memoryview]) -> ImuMessages:
    """Decode a sequence of ``sensor_msgs/msg/Imu`` CDR messages at once.

    Messages are grouped by byte length, each group joined into one buffer
    and decoded by :func:`decode_imu_rows`; no field is parsed per message.

    Parameters
    ----------
    messages : sequence of bytes-like
        Raw CDR messages (MCAP ``Message.data``), encapsulation header included.

    Returns
    -------
    ImuMessages
        Arrays in the order of ``messages``.

    Raises
    ------
    ImuDecodeError
        A ValueError, if a message is not a plain-CDR Imu message (see
        :func:`decode_imu_rows`); its ``index`` is that of ``messages``.

    Examples
    --------
    The raw messages of an Imu topic, as an MCAP reader gives them (here a
    bag written in memory with ``mcap_ros2``), decoded in one call:

    >>> import io
    >>> from mcap.reader import make_reader
    >>> from mcap_ros2.writer import Writer
    >>> buffer = io.BytesIO()
    >>> bag = Writer(buffer)
    >>> schema = bag.register_msgdef(IMU_SCHEMA_NAME, IMU_SCHEMA_TEXT)
    >>> for i in range(3):
    ...     header = {"stamp": {"sec": 10, "nanosec": i * 1_000_000}, "frame_id": "imu_link"}
    ...     accel = {"x": 0.5 * i, "y": 0.0, "z": 9.81}
    ...     bag.write_message("/imu", schema, {"header": header, "linear_acceleration": accel}, log_time=i)
    >>> bag.finish()
    >>> raw = [message.data for _, _, message in make_reader(io.BytesIO(buffer.getvalue())).iter_messages()]
    >>> msgs = decode_imu_messages(raw)
    >>> msgs.stamp_ns.tolist()
    [10000000000, 10001000000, 10002000000]
    >>> msgs.linear_acceleration[:, 0].tolist(), msgs.frame_id[0]
    ([0.0, 0.5, 1.0], 'imu_link')
    """
    n = len(messages)
    sizes = np.fromiter(map(len, messages), dtype=np.int64, count=n)
    distinct = np.unique(sizes)
    if len(distinct) <= 1:  # the usual case: one frame_id, one message size
        size = int(distinct[0]) if n else _MIN_SIZE
        return decode_imu_rows(np.frombuffer(b"".join(messages), dtype=np.uint8).reshape(n, size))
    out = _empty(n)
    for size in distinct:
        index = np.flatnonzero(sizes == size)
        joined = b"".join([messages[i] for i in index])
        rows = np.frombuffer(joined, dtype=np.uint8).reshape(len(index), int(size))
        try:
            part = decode_imu_rows(rows)
        except ImuDecodeError as exc:
            raise exc.renumbered(index) from None
        for mine, theirs in zip(out, part):
            mine[index] = theirs
    return out



# --- sensor_msgs/msg/JointState ------------------------------------------------------------

JOINT_STATE_SCHEMA_NAME = "sensor_msgs/msg/JointState"
"""The ROS 2 type name of a joint state message."""

JOINT_STATE_SCHEMA_NAMES = frozenset({JOINT_STATE_SCHEMA_NAME, "sensor_msgs/JointState"})
"""Names under which MCAP writers record the type."""

JOINT_STATE_SCHEMA_TEXT = f"""\
std_msgs/Header header
string[] name
float64[] position
float64[] velocity
float64[] effort
{HEADER_DEPENDENCIES}"""
"""``sensor_msgs/msg/JointState`` (ros2/common_interfaces, ``sensor_msgs/msg/JointState.msg``)
with its dependencies: "The header specifies the time at which the joint states
were recorded"; position is in rad for a revolute joint; "All arrays in this
message should have the same size, or be empty"."""

_MAX_LAYOUTS = 64  # distinct name layouts decoded as blocks before falling back to one by one


class JointPositions(NamedTuple):
    """The positions of each joint found in n JointState messages.

    Attributes
    ----------
    positions : dict of str to (ndarray, ndarray)
        Joint name -> (header stamps, int64 ns; positions, float64, rad for
        a revolute joint), one entry per message that gives the joint a
        position, in message order.
    names : list of str
        Every joint name the messages mention, in order of appearance,
        including those that never have a position.
    """

    positions: dict[str, tuple[np.ndarray, np.ndarray]]
    names: list[str]


def _align(offset: int, size: int) -> int:
    # CDR aligns counting from the end of the encapsulation header (byte 4).
    return 4 + (offset - 4 + size - 1) // size * size


def _joint_layout(data: bytes | np.ndarray) -> tuple[str, list[str], int, int]:
    """(byte order, names, offset of position[0], len(position)) of one JointState message.

    CDR layout (XCDR1, as in the module docstring): header; ``string[] name``
    as a uint32 count and the strings (each a 4-aligned uint32 length with
    the NUL, then the bytes); ``float64[] position`` as a 4-aligned uint32
    count, then, if the count is not 0, the float64s 8-aligned (a serialiser
    aligns a sequence's elements only when there are any).
    """
    data = bytes(data)
    size = len(data)
    if size < 16:
        raise ValueError(f"{size} bytes, too short for a JointState header")
    if data[0] != 0 or data[1] > 1:
        raise ValueError(
            f"encapsulation {data[:2].hex(' ')}; only plain CDR (00 01 little-endian, 00 00 big-endian) is supported"
        )
    order = "<" if data[1] == 1 else ">"
    u32 = struct.Struct(order + "I")

    def count_at(offset: int, what: str) -> tuple[int, int]:
        offset = _align(offset, 4)
        if offset + 4 > size:
            raise ValueError(f"{size} bytes end before {what}")
        return u32.unpack_from(data, offset)[0], offset + 4

    (length,) = u32.unpack_from(data, 12)
    offset = 16 + length
    n_names, offset = count_at(offset, "the name count")
    if n_names > size:
        raise ValueError(f"declares {n_names} joint names in {size} bytes")
    names = []
    for _ in range(n_names):
        length, offset = count_at(offset, "a joint name")
        if offset + length > size:
            raise ValueError(f"a joint name of {length} bytes runs past the end of the {size}-byte message")
        raw = data[offset : offset + length]
        names.append((raw[:-1] if raw.endswith(b"\x00") else raw).decode("utf-8"))
        offset += length
    n_positions, offset = count_at(offset, "the position count")
    if n_positions:
        offset = _align(offset, 8)
    if offset + 8 * n_positions > size:
        raise ValueError(f"declares {n_positions} positions but the message is only {size} bytes")
    return order, names, offset, n_positions


def decode_joint_positions(messages: Sequence[bytes | bytearray | memoryview]) -> JointPositions:
    """Header stamps and positions of every joint in ``sensor_msgs/msg/JointState`` CDR messages.

    A joint-state publisher sends the same joints in the same order in every
    message, so the bytes from ``header.frame_id`` to the first position are
    the same in all of them.  Messages are grouped by size; in each group the
    first message's layout is parsed, every message whose bytes match it up
    to the positions is read at once through numpy views, and the rest are
    grouped again, so a topic costs a few numpy passes however long it is.

    Parameters
    ----------
    messages : sequence of bytes-like
        Raw CDR messages (MCAP ``Message.data``), encapsulation header included.

    Returns
    -------
    JointPositions
        A joint's entries skip the messages whose ``position`` is empty or
        shorter than ``name`` (the message allows the arrays to be empty).

    Raises
    ------
    ValueError
        Naming the message (``message i: ...``) that is not a plain-CDR
        JointState message.

    Examples
    --------
    A ``/joint_states`` topic of two joints, as ``robot_state_publisher``'s
    inputs look (here written in memory with ``mcap_ros2``):

    >>> import io
    >>> from mcap.reader import make_reader
    >>> from mcap_ros2.writer import Writer
    >>> buffer = io.BytesIO()
    >>> bag = Writer(buffer)
    >>> schema = bag.register_msgdef(JOINT_STATE_SCHEMA_NAME, JOINT_STATE_SCHEMA_TEXT)
    >>> for i in range(4):
    ...     message = {"header": {"stamp": {"sec": 0, "nanosec": i * 10_000_000}},
    ...                "name": ["motor", "wheel"], "position": [0.5 * i, 0.25 * i]}
    ...     bag.write_message("/joint_states", schema, message, log_time=i)
    >>> bag.finish()
    >>> raw = [message.data for _, _, message in make_reader(io.BytesIO(buffer.getvalue())).iter_messages()]
    >>> joints = decode_joint_positions(raw)
    >>> joints.names
    ['motor', 'wheel']
    >>> stamps, angles = joints.positions["motor"]
    >>> stamps.tolist(), angles.tolist()
    ([0, 10000000, 20000000, 30000000], [0.0, 0.5, 1.0, 1.5])
    """
    n = len(messages)
    sizes = np.fromiter(map(len, messages), dtype=np.int64, count=n)
    found: dict[str, list[tuple[np.ndarray, np.ndarray, np.ndarray]]] = {}  # name -> (index, stamps, values)
    names: dict[str, None] = {}
    for size in np.unique(sizes):
        index = np.flatnonzero(sizes == size)
        rows = np.frombuffer(b"".join([messages[i] for i in index]), dtype=np.uint8).reshape(len(index), int(size))
        left = np.arange(len(index))
        layouts = 0
        while left.size:
            first = int(left[0])
            try:
                order, joint_names, start, count = _joint_layout(rows[first])
            except (ValueError, struct.error, UnicodeDecodeError) as exc:
                raise ValueError(f"message {int(index[first])}: {exc}") from None
            layouts += 1
            if layouts < _MAX_LAYOUTS:
                # Same encapsulation, frame_id, names and position count: the same layout.
                same = (rows[left, :4] == rows[first, :4]).all(axis=1) & (
                    rows[left, 12:start] == rows[first, 12:start]
                ).all(axis=1)
                pick = left[same]
            else:
                pick = left[:1]
            left = left[~same] if layouts < _MAX_LAYOUTS else left[1:]
            part = rows[pick]
            sec = np.ascontiguousarray(part[:, 4:8]).view(order + "i4")[:, 0].astype(np.int64)
            nanosec = np.ascontiguousarray(part[:, 8:12]).view(order + "u4")[:, 0].astype(np.int64)
            stamps = sec * 1_000_000_000 + nanosec
            values = np.ascontiguousarray(part[:, start : start + 8 * count]).view(order + "f8").astype(np.float64)
            for name in joint_names:
                names.setdefault(name, None)
            if count < len(joint_names):
                continue  # no positions (or fewer than names): nothing to say which angle is whose
            seen = set()
            for j, name in enumerate(joint_names):
                if name in seen:
                    continue
                seen.add(name)
                found.setdefault(name, []).append((index[pick], stamps, values[:, j]))
    positions = {}
    for name, parts in found.items():
        where = np.concatenate([p[0] for p in parts])
        order_ = np.argsort(where, kind="stable")
        positions[name] = (
            np.concatenate([p[1] for p in parts])[order_],
            np.concatenate([p[2] for p in parts])[order_],
        )
    return JointPositions(positions=positions, names=list(names))


def angle_edges(times_s: np.ndarray, angle_rad: np.ndarray, *, lines_per_rev: int) -> np.ndarray:
    """The edges a ``lines_per_rev``-line encoder would give on a shaft whose angle was sampled.

    The angle is unwrapped (:func:`numpy.unwrap`: a step beyond pi between
    samples is taken as a wrap, so the shaft must be sampled more than twice
    per revolution) and interpolated with a monotone piecewise cubic (PCHIP,
    Fritsch & Carlson, SIAM J. Numer. Anal. 17 (1980) 238-246;
    :class:`scipy.interpolate.PchipInterpolator`), which is monotone between
    any two samples and so crosses each level at most once there.  An edge is
    a time at which it crosses a line, an angle ``2 pi k / lines_per_rev``,
    in either direction (a single-channel encoder does not tell the
    direction); the crossing is solved by bracketed Newton iteration on the
    interval's cubic, to float64 precision.

    Parameters
    ----------
    times_s : ndarray, shape (n,), float64
        Sample times, s, strictly increasing, n >= 2.
    angle_rad : ndarray, shape (n,), float64
        Shaft angle, rad, wrapped or not.
    lines_per_rev : int
        Lines per revolution of the virtual encoder, >= 1.

    Returns
    -------
    ndarray, shape (n_edges,), float64
        Edge times, s, strictly increasing.

    Examples
    --------
    A shaft turning at 10 rev/s, its angle sampled at 100 Hz and wrapped to
    [-pi, pi) as a joint-state publisher reports it: a 4-line encoder gives
    an edge every 25 ms.

    >>> t = np.linspace(0.0, 0.1, 11)
    >>> wrapped = np.remainder(2 * np.pi * 10 * t + np.pi, 2 * np.pi) - np.pi
    >>> edges = angle_edges(t, wrapped, lines_per_rev=4)
    >>> [round(float(e), 6) for e in edges]
    [0.025, 0.05, 0.075, 0.1]
    """
    from scipy.interpolate import PchipInterpolator

    t = np.asarray(times_s, dtype=np.float64)
    # In units of lines: line k is the integer k.
    theta = np.unwrap(np.asarray(angle_rad, dtype=np.float64)) * (lines_per_rev / (2.0 * np.pi))
    c = PchipInterpolator(t, theta).c  # (4, n - 1): theta = c0 s^3 + c1 s^2 + c2 s + c3, s = time - t_i
    a, b = theta[:-1], theta[1:]
    up = b > a
    # Half-open so that a line at a sample is counted once: (a, b] rising, [b, a) falling.
    low = np.where(up, np.floor(a) + 1, np.ceil(b))
    high = np.where(up, np.floor(b), np.ceil(a) - 1)
    counts = np.where(a == b, 0, np.maximum(high - low + 1, 0)).astype(np.int64)
    total = int(counts.sum())
    if total == 0:
        return np.empty(0)
    interval = np.repeat(np.arange(len(a)), counts)
    rank = np.arange(total) - np.repeat(np.cumsum(counts) - counts, counts)
    rising = up[interval]
    # Falling, the higher line comes first.
    line = np.where(rising, low[interval] + rank, high[interval] - rank)
    c0, c1, c2, c3 = c[0, interval], c[1, interval], c[2, interval], c[3, interval] - line
    h = (t[1:] - t[:-1])[interval]
    sign = np.where(rising, 1.0, -1.0)
    lo, hi = np.zeros(total), h.copy()
    ratio = (line - a[interval]) / (b[interval] - a[interval])
    s = np.clip(ratio, 0.0, 1.0) * h
    active = np.arange(total)
    for _ in range(100):
        ss = s[active]
        f = ((c0[active] * ss + c1[active]) * ss + c2[active]) * ss + c3[active]
        slope = (3.0 * c0[active] * ss + 2.0 * c1[active]) * ss + c2[active]
        g = sign[active] * f  # increasing in s on the interval
        below = g < 0
        lo[active] = np.where(below, ss, lo[active])
        hi[active] = np.where(below, hi[active], ss)
        with np.errstate(divide="ignore", invalid="ignore"):
            step = ss - f / slope
        inside = np.isfinite(step) & (step > lo[active]) & (step < hi[active])
        new = np.where(inside, step, 0.5 * (lo[active] + hi[active]))
        new = np.where(f == 0, ss, new)
        s[active] = new
        done = (np.abs(new - ss) <= 4 * np.finfo(float).eps * h[active]) | (f == 0)
        active = active[~done]
        if not active.size:
            break
    edges = t[:-1][interval] + s
    # Lines a hair apart on a near-flat stretch can round to one time: keep one edge.
    keep = np.concatenate(([True], np.diff(edges) > 0))
    return edges[keep]
