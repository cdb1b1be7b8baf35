"""Tests of the readers for files that others recorded: ROS 2 Imu MCAP, CSV, WAV, MAT, NPY.

Mirrors ``data/_ros2_imu.py`` (the vectorised Imu decoder), the Imu path of
``data/_recording.py``, ``data/_foreign.py`` and the options of
``data/_base.py``.  ``mcap_ros2``'s decoder is the slow, independent twin of
the Imu decoder: on the same bytes they must agree bit for bit.  Every
format round-trips a known signal (sines of known amplitude), and every
format turns a broken file into one RecordingError that names the file.
"""

from __future__ import annotations

import gzip
import io
import math
import re
import struct
import warnings
from pathlib import Path

import numpy as np
import pytest
import scipy.io
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp
from mcap.reader import make_reader
from mcap.writer import IndexType
from mcap.writer import Writer as McapWriter
from mcap_ros2.decoder import DecoderFactory
from mcap_ros2.writer import Writer as Ros2Writer
from scipy.io import wavfile

from planetvib.data import (
    IMU_SCHEMA_NAME,
    IMU_SCHEMA_TEXT,
    Recording,
    RecordingWarning,
    decode_imu_messages,
    read_csv_recording,
    read_mat_recording,
    read_mcap,
    read_npy_recording,
    read_recording,
    read_wav_recording,
    write_recording,
)
from planetvib.data._ros2_imu import decode_imu_rows, fixed_offset
from planetvib.errors import ConfigError, RecordingError

GFD = Path(__file__).parent / "data" / "gfd"
FS = 1000.0
NS = 1_000_000  # one sample at 1 kHz, ns
FIELDS = (
    "orientation",
    "orientation_covariance",
    "angular_velocity",
    "angular_velocity_covariance",
    "linear_acceleration",
    "linear_acceleration_covariance",
)


def _sines(n: int, rate: float, amplitudes=(2.0, 0.5), freqs=(50.0, 120.0)) -> np.ndarray:
    """Two sines of known amplitude and frequency, one per column."""
    t = np.arange(n) / rate
    return np.column_stack([a * np.sin(2 * np.pi * f * t) for a, f in zip(amplitudes, freqs)])


def _amplitude(x: np.ndarray) -> float:
    """Peak of a sine from its RMS (exact over whole periods)."""
    return math.sqrt(2.0) * float(np.sqrt(np.mean(x**2)))


def _bits(a) -> np.ndarray:
    return np.asarray(a, dtype=np.float64).view(np.uint64)


def _raises_with_path(exc, path, match):
    return pytest.raises(exc, match=f"^{re.escape(str(path))}: .*{match}")


# --- ROS 2 Imu: writing test files -----------------------------------------------------------


def _imu_message(stamp_ns, frame_id="imu_link", acc=(0.0, 0.0, 9.81), gyro=(0.0, 0.0, 0.0), **extra):
    sec, nanosec = divmod(int(stamp_ns), 10**9)
    message = {
        "header": {"stamp": {"sec": sec, "nanosec": nanosec}, "frame_id": frame_id},
        "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0},
        "orientation_covariance": [0.0] * 9,
        "angular_velocity": dict(zip("xyz", map(float, gyro))),
        "angular_velocity_covariance": [0.0] * 9,
        "linear_acceleration": dict(zip("xyz", map(float, acc))),
        "linear_acceleration_covariance": [0.0] * 9,
    }
    message.update(extra)
    return message


def _write_imu(path, topics: dict, *, chunk_size=1 << 20):
    """Write ``{topic: [(log_time, message dict), ...]}`` with mcap_ros2's own writer.

    Several topics are interleaved in log-time order, as a recorder writes them.
    """
    merged = sorted(
        ((log_time, k, i, topic, message) for k, (topic, messages) in enumerate(topics.items())
         for i, (log_time, message) in enumerate(messages)),
        key=lambda item: item[:3],
    )
    with open(path, "wb") as f:
        writer = Ros2Writer(f, chunk_size=chunk_size)
        schema = writer.register_msgdef(IMU_SCHEMA_NAME, IMU_SCHEMA_TEXT)
        for log_time, _, _, topic, message in merged:
            writer.write_message(topic, schema, message, log_time=log_time)
        writer.finish()
    return path


def _imu_run(n, *, start_ns=5 * 10**9, step_ns=NS, frame_ids=("imu_link",)):
    """n messages: ax, ay two sines, wz a third; frame_ids cycled."""
    x = _sines(n, 1e9 / step_ns)
    wz = 0.25 * np.cos(2 * np.pi * 10.0 * np.arange(n) * step_ns / 1e9)
    messages = []
    for i in range(n):
        stamp = start_ns + i * step_ns
        messages.append(
            (
                stamp,
                _imu_message(
                    stamp,
                    frame_id=frame_ids[i % len(frame_ids)],
                    acc=(x[i, 0], x[i, 1], 9.81),
                    gyro=(0.0, 0.0, wz[i]),
                ),
            )
        )
    return messages, x, wz


def _raw_messages(path, topic=None):
    with open(path, "rb") as f:
        reader = make_reader(f)
        return [m.data for _, _, m in reader.iter_messages(topics=topic, log_time_order=False)]


def _mcap_ros2_decoded(path):
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        return [m for _, _, _, m in reader.iter_decoded_messages(log_time_order=False)]


def _theirs(msg) -> dict:
    """An mcap_ros2 message as the arrays of one ImuMessages row."""
    o, w, a = msg.orientation, msg.angular_velocity, msg.linear_acceleration
    return {
        "stamp_ns": msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec,
        "frame_id": msg.header.frame_id,
        "orientation": [o.x, o.y, o.z, o.w],
        "orientation_covariance": list(msg.orientation_covariance),
        "angular_velocity": [w.x, w.y, w.z],
        "angular_velocity_covariance": list(msg.angular_velocity_covariance),
        "linear_acceleration": [a.x, a.y, a.z],
        "linear_acceleration_covariance": list(msg.linear_acceleration_covariance),
    }


def _assert_same_as_mcap_ros2(ours, decoded):
    theirs = [_theirs(m) for m in decoded]
    assert len(ours.stamp_ns) == len(theirs)
    assert ours.stamp_ns.tolist() == [t["stamp_ns"] for t in theirs]
    assert ours.frame_id.tolist() == [t["frame_id"] for t in theirs]
    for name in FIELDS:
        np.testing.assert_array_equal(_bits(getattr(ours, name)), _bits([t[name] for t in theirs]), err_msg=name)


_SPECIAL = [0.0, -0.0, math.inf, -math.inf, 5e-324, -2.2250738585072014e-308, 1.7976931348623157e308]


def _odd_message(i, frame_id, rng):
    """Every float field filled with random bits of many magnitudes and the special values."""
    values = rng.standard_normal(37) * 10.0 ** rng.integers(-300, 300, 37)
    values[rng.integers(0, 37, 3)] = rng.choice(_SPECIAL, 3)
    v = iter(values.tolist())
    return _imu_message(
        10**9 * i + 7 * i,
        frame_id=frame_id,
        orientation=dict(zip("xyzw", [next(v) for _ in range(4)])),
        orientation_covariance=[next(v) for _ in range(9)],
        angular_velocity=dict(zip("xyz", [next(v) for _ in range(3)])),
        angular_velocity_covariance=[next(v) for _ in range(9)],
        linear_acceleration=dict(zip("xyz", [next(v) for _ in range(3)])),
        linear_acceleration_covariance=[next(v) for _ in range(9)],
    )


# --- ROS 2 Imu: the decoder against mcap_ros2 -------------------------------------------------


def test_imu_layout_offsets():
    """p = 4 + ceil8(12 + L): the float64s start 8-aligned counted from byte 4 (XCDR1)."""
    assert [fixed_offset(L) for L in (0, 1, 4, 5, 9, 12, 13)] == [20, 20, 20, 28, 28, 28, 36]


def test_imu_decoder_equals_mcap_ros2_with_two_frame_id_lengths(tmp_path):
    """Interleaved frame_ids of different lengths L (with the NUL): "imu" (L=4, 316-byte
    messages), "imu_link" (L=9, 324 bytes), "accelerometer_frame_0" (L=22, 340 bytes), "" (L=1,
    316 bytes), and "imu0" (L=5), as long as "imu_link"'s message but with a shorter string."""
    rng = np.random.default_rng(3)
    frames = ["imu", "imu_link", "accelerometer_frame_0", "imu0", ""]
    messages = [(i, _odd_message(i, frames[i % len(frames)], rng)) for i in range(500)]
    path = _write_imu(tmp_path / "imu.mcap", {"/imu": messages}, chunk_size=8192)
    raw = _raw_messages(path)
    assert sorted({len(m) for m in raw}) == [316, 324, 340]
    decoded = _mcap_ros2_decoded(path)
    _assert_same_as_mcap_ros2(decode_imu_messages(raw), decoded)
    with pytest.warns(RecordingWarning, match="5 frame_ids"):
        rec = read_recording(path)
    assert rec.sample_rate == pytest.approx(1e9 / (1e9 + 7), rel=1e-12)
    # read_recording sorts by stamp, which here is file order.
    theirs = [_theirs(m) for m in decoded]
    np.testing.assert_array_equal(
        _bits(rec.samples),
        _bits([t["linear_acceleration"] + t["angular_velocity"] for t in theirs]),
    )


@settings(max_examples=40, deadline=None)
@given(
    frame_ids=st.lists(
        st.text(st.characters(exclude_characters="\x00", exclude_categories=("Cs",)), max_size=20),
        min_size=1,
        max_size=4,
    ),
    seed=st.integers(0, 2**32 - 1),
)
def test_imu_decoder_equals_mcap_ros2_for_any_frame_id(frame_ids, seed):
    rng = np.random.default_rng(seed)
    buffer = io.BytesIO()
    writer = Ros2Writer(buffer)
    schema = writer.register_msgdef(IMU_SCHEMA_NAME, IMU_SCHEMA_TEXT)
    for i in range(12):
        writer.write_message("/imu", schema, _odd_message(i, frame_ids[i % len(frame_ids)], rng), log_time=i)
    writer.finish()
    buffer.seek(0)
    reader = make_reader(buffer, decoder_factories=[DecoderFactory()])
    raw, decoded = [], []
    for _, _, message, msg in reader.iter_decoded_messages():
        raw.append(message.data)
        decoded.append(msg)
    _assert_same_as_mcap_ros2(decode_imu_messages(raw), decoded)


def _hand_encoded(frame: bytes, length_field: int, values, *, order="<", stamp=(3, 4), tail=b""):
    """An Imu message built with struct, following the layout in _ros2_imu's docstring."""
    head = (b"\x00\x01" if order == "<" else b"\x00\x00") + b"\x00\x00"
    body = struct.pack(order + "iII", stamp[0], stamp[1], length_field) + frame
    body += b"\x00" * (fixed_offset(length_field) - 4 - len(body))
    return head + body + struct.pack(order + "37d", *values) + tail


def _ros2_decoder():
    from mcap.records import Schema

    schema = Schema(id=1, name=IMU_SCHEMA_NAME, encoding="ros2msg", data=IMU_SCHEMA_TEXT.encode())
    return DecoderFactory().decoder_for("cdr", schema)


@pytest.mark.parametrize(
    ("frame", "length_field", "order", "tail"),
    [
        (b"", 0, "<", b""),  # empty string written without its NUL
        (b"\x00", 1, "<", b""),  # empty string with its NUL
        (b"base\x00", 5, ">", b""),  # big-endian CDR
        (b"imu_link\x00", 9, "<", b"\x00\x00\x00\x00"),  # trailing padding
    ],
)
def test_imu_decoder_hand_encoded_variants(frame, length_field, order, tail):
    values = np.random.default_rng(length_field).standard_normal(37).tolist()
    data = _hand_encoded(frame, length_field, values, order=order, tail=tail)
    ours = decode_imu_messages([data])
    _assert_same_as_mcap_ros2(ours, [_ros2_decoder()(data)])
    assert ours.stamp_ns.tolist() == [3 * 10**9 + 4]
    assert ours.linear_acceleration.dtype == np.float64 and ours.linear_acceleration.dtype.isnative


def test_imu_decoder_mixed_byte_orders_in_one_block():
    values = [np.random.default_rng(i).standard_normal(37).tolist() for i in range(2)]
    rows = np.frombuffer(
        _hand_encoded(b"a\x00", 2, values[0]) + _hand_encoded(b"b\x00", 2, values[1], order=">"), np.uint8
    ).reshape(2, -1)
    ours = decode_imu_rows(rows)
    assert ours.frame_id.tolist() == ["a", "b"]
    # linear_acceleration is float64 number 25-27 of the 37 (after 4 + 9 + 3 + 9).
    np.testing.assert_array_equal(ours.linear_acceleration, [values[0][25:28], values[1][25:28]])


@pytest.mark.parametrize(
    ("data", "match"),
    [
        (b"\x00\x03\x00\x00" + bytes(316), r"message 0: encapsulation 00 03; only plain CDR"),
        (b"\x00\x01\x00\x00" + bytes(100), "shorter than the 316 bytes"),
        (_hand_encoded(b"x" * 40, 41, [0.0] * 37)[:340], "frame_id length field 41 needs at least 356"),
        (_hand_encoded(b"\xff\xfe\x00", 3, [0.0] * 37), "frame_id is not UTF-8"),
    ],
)
def test_imu_decoder_rejects_malformed_messages(data, match):
    good = _hand_encoded(b"ok\x00", 3, [0.0] * 37)
    with pytest.raises(ValueError, match=match.replace("message 0", "message 1")):
        decode_imu_messages([good, data])  # the index is the caller's, whatever the size groups


# --- ROS 2 Imu: files to Recordings ------------------------------------------------------------


def test_imu_mcap_round_trip(tmp_path):
    messages, x, wz = _imu_run(2000)
    path = _write_imu(tmp_path / "imu.mcap", {"/imu/data": messages}, chunk_size=64 * 1024)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        rec = read_recording(path, speed_rad_s=121.0)
    assert isinstance(rec, Recording) and rec.n_samples == 2000
    assert rec.sample_rate == FS and rec.start_ns == 5 * 10**9
    assert rec.channels == ["imu.ax", "imu.ay", "imu.az", "imu.wx", "imu.wy", "imu.wz"]
    assert rec.units == ["m/s^2"] * 3 + ["rad/s"] * 3
    assert rec.labels == {"source_format": "ros2_imu_mcap", "speed_rad_s": 121.0}
    assert rec.tacho is None and not rec.truncated
    np.testing.assert_array_equal(rec.channel("imu.ax"), x[:, 0])
    np.testing.assert_array_equal(rec.channel("imu.ay"), x[:, 1])
    np.testing.assert_array_equal(rec.channel("imu.wz"), wz)
    assert _amplitude(rec.channel("imu.ax")) == pytest.approx(2.0, rel=1e-9)
    assert _amplitude(rec.channel("imu.ay")) == pytest.approx(0.5, rel=1e-9)
    assert read_mcap(path).samples.shape == (2000, 6)


def test_imu_mcap_unindexed_and_out_of_order(tmp_path):
    """A file without summary (streamed), messages logged out of order: samples in stamp order."""
    messages, x, _ = _imu_run(300)
    order = np.random.default_rng(0).permutation(300)
    path = tmp_path / "imu.mcap"
    with open(path, "wb") as f:
        writer = McapWriter(f, index_types=IndexType.NONE, use_summary_offsets=False, chunk_size=4096)
        writer.start(profile="ros2")
        schema = writer.register_schema(IMU_SCHEMA_NAME, "ros2msg", IMU_SCHEMA_TEXT.encode())
        channel = writer.register_channel("/imu", "cdr", schema)
        encoded = _raw_messages(_write_imu(tmp_path / "tmp.mcap", {"/imu": messages}))
        for i in order:
            writer.add_message(channel, log_time=messages[i][0], data=encoded[i], publish_time=0)
        writer.finish()
    rec = read_recording(path)
    np.testing.assert_array_equal(rec.samples[:, :2], x)
    assert rec.sample_rate == FS


def test_imu_mcap_truncated_keeps_complete_chunks(tmp_path):
    messages, x, _ = _imu_run(3000)
    full = _write_imu(tmp_path / "full.mcap", {"/imu": messages}, chunk_size=16 * 1024)
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(full.read_bytes()[: full.stat().st_size // 2])
    with pytest.warns(RecordingWarning, match=r"is truncated: .*Recovered \d+ /imu messages") as record:
        rec = read_recording(cut)
    assert record[0].filename == __file__
    assert rec.truncated and 0 < rec.n_samples < 3000
    np.testing.assert_array_equal(rec.samples[:, :2], x[: rec.n_samples])


def test_imu_topic_choice(tmp_path):
    a, xa, _ = _imu_run(100)
    b, _, _ = _imu_run(100, step_ns=2 * NS)
    path = _write_imu(tmp_path / "two.mcap", {"/imu/left": a, "/imu/right": b})
    with pytest.raises(
        ConfigError, match=r"topic: got None, expected one of the .*\['/imu/left', '/imu/right'\]"
    ):
        read_recording(path)
    left = read_recording(path, topic="/imu/left")
    np.testing.assert_array_equal(left.samples[:, :2], xa)
    assert read_recording(path, topic="/imu/right").sample_rate == FS / 2
    with pytest.raises(ConfigError, match=r"topic: got '/imu/up'.*'/imu/left', '/imu/right'"):
        read_recording(path, topic="/imu/up")


def test_imu_channel_mapping_and_missing_quantities(tmp_path):
    """Covariance element 0 = -1 marks a quantity as absent (Imu.msg): it gives no channels."""
    messages, x, _ = _imu_run(200)
    for _, message in messages:
        message["angular_velocity_covariance"] = [-1.0] + [0.0] * 8
    path = _write_imu(tmp_path / "imu.mcap", {"/imu": messages})
    assert read_recording(path).channels == ["imu.ax", "imu.ay", "imu.az"]
    rec = read_recording(path, channels={"ring2.ax": "imu.ax", "ring2.ay": "imu.ay"})
    assert rec.channels == ["ring2.ax", "ring2.ay"] and rec.units == ["m/s^2", "m/s^2"]
    np.testing.assert_array_equal(rec.samples, x)
    with pytest.raises(ConfigError, match=r"channels\['x'\].*'imu.ax', 'imu.ay', 'imu.az'"):
        read_recording(path, channels={"x": "imu.wx"})


def test_imu_rate_from_jittery_and_gappy_stamps(tmp_path):
    messages, _, _ = _imu_run(1000)
    rng = np.random.default_rng(1)
    stamps = 10**9 + np.arange(1000) * NS + rng.integers(-30_000, 30_000, 1000)  # ±3 % jitter
    stamps[500:] += 10 * NS  # ten samples lost
    for (_, message), stamp in zip(messages, stamps):
        sec, nanosec = divmod(int(stamp), 10**9)
        message["header"]["stamp"] = {"sec": sec, "nanosec": nanosec}
    path = _write_imu(tmp_path / "imu.mcap", {"/imu": messages})
    with pytest.warns(RecordingWarning) as record:
        rec = read_recording(path)
    text = " ".join(str(w.message) for w in record)
    assert "1 gaps" in text and "about 10 samples missing" in text and "jitter by up to" in text
    assert rec.sample_rate == pytest.approx(FS, rel=1e-3)
    with pytest.warns(RecordingWarning, match="gaps"):
        assert read_recording(path, sample_rate=1000.0).sample_rate == 1000.0
    with pytest.warns(RecordingWarning) as record:
        read_recording(path, sample_rate=1200.0)
    assert any("sample_rate=1200 Hz was given, but the header stamps" in str(w.message) for w in record)


def test_imu_zero_stamps_fall_back_to_log_time(tmp_path):
    messages, _, _ = _imu_run(100)
    for _, message in messages:
        message["header"]["stamp"] = {"sec": 0, "nanosec": 0}
    path = _write_imu(tmp_path / "imu.mcap", {"/imu": messages})
    with pytest.warns(RecordingWarning, match="do not advance; using the MCAP log times"):
        rec = read_recording(path)
    assert rec.sample_rate == FS and rec.start_ns == 5 * 10**9


def test_imu_single_message_needs_a_rate(tmp_path):
    messages, _, _ = _imu_run(1)
    path = _write_imu(tmp_path / "one.mcap", {"/imu": messages})
    with pytest.raises(ConfigError, match=r"sample rate.*give it: sample_rate=HZ"):
        read_recording(path)
    assert read_recording(path, sample_rate=FS).n_samples == 1


def test_imu_corrupt_message_names_topic_and_index(tmp_path):
    messages, _, _ = _imu_run(10)
    good = _raw_messages(_write_imu(tmp_path / "tmp.mcap", {"/imu": messages}))
    path = tmp_path / "bad.mcap"
    with open(path, "wb") as f:
        writer = McapWriter(f)
        writer.start(profile="ros2")
        schema = writer.register_schema(IMU_SCHEMA_NAME, "ros2msg", IMU_SCHEMA_TEXT.encode())
        channel = writer.register_channel("/imu", "cdr", schema)
        for i, data in enumerate(good):
            if i == 7:
                data = b"\x00\x03" + data[2:]  # PL_CDR_LE
            writer.add_message(channel, log_time=i, data=data, publish_time=i)
        writer.finish()
    with _raises_with_path(RecordingError, path, r"/imu: message 7 is not a CDR sensor_msgs/msg/Imu message"):
        read_recording(path)


def test_planetvib_mcap_rate_cannot_be_contradicted(tmp_path):
    path = tmp_path / "run.mcap"
    write_recording(path, samples=_sines(256, 25600.0), sample_rate=25600.0, channels=["a", "b"],
                    units=["m/s^2", "m/s^2"], labels={})
    assert read_recording(path, sample_rate=25600, speed_rad_s=3.0, channels={"x": "y"}).sample_rate == 25600.0
    with pytest.raises(ConfigError, match=r"sample_rate: got 1000.0, expected None or 25600.0 Hz"):
        read_recording(path, sample_rate=1000.0)


# --- CSV ----------------------------------------------------------------------------------------


def _csv_text(header, rows, sep=","):
    lines = [sep.join(header)] if header else []
    lines += [sep.join(repr(float(v)) for v in row) for row in rows]
    return "\n".join(lines) + "\n"


def test_csv_with_time_column_round_trip(tmp_path):
    rate = 2048.0
    x = _sines(2048, rate)
    t = np.arange(2048) / rate + 0.5
    path = tmp_path / "run.csv"
    path.write_text(_csv_text(["time", "a1", "a2"], np.column_stack([t, x])))
    rec = read_recording(path)
    assert rec.sample_rate == pytest.approx(rate, rel=1e-12) and rec.start_ns == 500_000_000
    assert rec.channels == ["a1", "a2"] and rec.units == ["unknown", "unknown"]
    assert rec.labels == {"source_format": "csv"}
    np.testing.assert_array_equal(rec.samples, x)
    assert _amplitude(rec.channel("a1")) == pytest.approx(2.0, rel=1e-9)


def test_csv_times_printed_with_few_digits_are_uniform(tmp_path):
    """25.6 kHz printed to 1 µs alternates 39 / 40 µs intervals: still a uniform grid."""
    rate = 25600.0
    x = _sines(1000, rate)
    lines = ["t,x"] + [f"{i / rate:.6f},{float(v)!r}" for i, v in enumerate(x[:, 0])]
    path = tmp_path / "daq.csv"
    path.write_text("\n".join(lines) + "\n")
    rec = read_recording(path)
    assert rec.sample_rate == pytest.approx(rate, rel=1e-6)  # the end points alone: 1e-5


def test_csv_jittery_time_column_is_an_error(tmp_path):
    t = np.arange(100) / 100.0
    t[40:] += 0.003  # one interval 30 % too long
    path = tmp_path / "bad.csv"
    path.write_text(_csv_text(["time_s", "x"], np.column_stack([t, np.zeros(100)])))
    with _raises_with_path(RecordingError, path, r"time column 'time_s' is not uniform: the interval from line 41 to 42"):
        read_recording(path)
    rec = read_recording(path, sample_rate=100.0)  # the user's rate overrides the stamps
    assert rec.sample_rate == 100.0 and rec.channels == ["x"]
    with pytest.warns(RecordingWarning, match=r"sample_rate=120 Hz was given, but its time column 'time_s'") as record:
        read_recording(path, sample_rate=120.0)
    assert record[0].filename == __file__


def test_csv_needs_a_sample_rate(tmp_path):
    path = tmp_path / "plain.csv"
    path.write_text(_csv_text(["a", "b"], _sines(10, 100.0)))
    with pytest.raises(ConfigError, match=r"sample rate.*has no time column.*give it: sample_rate=HZ"):
        read_recording(path)
    with pytest.raises(ConfigError, match=r"^sample_rate: got None, expected the sample rate in Hz") as err:
        read_csv_recording(path)
    assert "--" not in str(err.value)  # the API's keyword; the command line maps it to its flag


def test_csv_without_header(tmp_path):
    x = _sines(64, 100.0)
    path = tmp_path / "data.txt"
    path.write_text(_csv_text(None, x, sep="\t"))
    rec = read_recording(path, sample_rate=100.0)
    assert rec.channels == ["ch0", "ch1"]
    np.testing.assert_array_equal(rec.samples, x)
    named = read_recording(path, sample_rate=100.0, columns=["ax", "ay"])
    assert named.channels == ["ax", "ay"]
    headed = tmp_path / "headed.csv"
    headed.write_text(_csv_text(["a", "b"], x))
    assert read_recording(headed, sample_rate=100.0, columns=["ax", "ay"]).channels == ["ax", "ay"]
    with pytest.raises(ConfigError, match=r"columns: got \['ax'\], expected 2 names"):
        read_recording(path, sample_rate=100.0, columns=["ax"])
    by_position = read_recording(path, sample_rate=100.0, channels={"ring2.ay": "1"})
    np.testing.assert_array_equal(by_position.samples[:, 0], x[:, 1])


@pytest.mark.parametrize("sep", [";", " ", "   "])
def test_csv_other_delimiters_and_comments(tmp_path, sep):
    x = _sines(20, 100.0)
    path = tmp_path / "data.csv"
    path.write_text("# logger v1\n\n" + _csv_text(["a", "b"], x, sep=sep))
    rec = read_recording(path, sample_rate=100.0)
    assert rec.channels == ["a", "b"]
    np.testing.assert_array_equal(rec.samples, x)


def test_csv_gzip_round_trip_and_false_gz(tmp_path):
    x = _sines(500, 1000.0)
    path = tmp_path / "run.csv.gz"
    path.write_bytes(gzip.compress(_csv_text(["a1", "a2", "tacho"], np.column_stack([x, x[:, 0] > 0])).encode()))
    rec = read_recording(path, sample_rate=1000.0, speed_rad_s=188.5)
    np.testing.assert_array_equal(rec.samples, x)
    np.testing.assert_array_equal(rec.tacho, (x[:, 0] > 0).astype(float))
    assert rec.tacho_rate == 1000.0 and rec.channels == ["a1", "a2"]
    assert rec.labels == {"source_format": "csv", "speed_rad_s": 188.5}
    fake = tmp_path / "plain.csv.gz"
    fake.write_text("a\n1\n")
    with _raises_with_path(RecordingError, fake, "is named .gz but is not gzip-compressed"):
        read_recording(fake, sample_rate=1.0)


def test_csv_edge_rows(tmp_path):
    path = tmp_path / "trailing.csv"
    path.write_text("1,2,\n3,4,\n")  # a trailing delimiter is no header and no column of data
    with _raises_with_path(RecordingError, path, "column 'ch2' has 2 empty"):
        read_recording(path, sample_rate=1.0)
    np.testing.assert_array_equal(
        read_recording(path, sample_rate=1.0, channels={"a": "ch0", "b": "ch1"}).samples, [[1, 2], [3, 4]]
    )
    single = tmp_path / "single.csv"
    single.write_text("t,x\n0.5,1\n")
    with pytest.raises(ConfigError, match=r"sample rate.*single data row.*give it: sample_rate=HZ"):
        read_recording(single)
    rec = read_recording(single, sample_rate=10.0)
    assert rec.n_samples == 1 and rec.start_ns == 500_000_000


def test_csv_bad_cells_name_line_and_column(tmp_path):
    path = tmp_path / "bad.csv"
    path.write_text("a,b,c\n1,2,3\n4,oops,6\n7,8,\n10,11,12\n")
    with _raises_with_path(RecordingError, path, r"line 3, column 'b': 'oops' is not a number"):
        read_recording(path, sample_rate=1.0)
    with _raises_with_path(RecordingError, path, r"column 'c' has 1 empty, NaN or infinite cells, the first on line 4"):
        read_recording(path, sample_rate=1.0, channels={"c": "c"})
    # Bad cells in a column that is not read do not matter.
    rec = read_recording(path, sample_rate=1.0, channels={"x": "a"})
    np.testing.assert_array_equal(rec.samples[:, 0], [1, 4, 7, 10])


def test_csv_blank_lines(tmp_path):
    path = tmp_path / "gaps.csv"
    path.write_text("a\n1\n2\n\n3\n\n\n")
    with _raises_with_path(RecordingError, path, "first on line 4"):
        read_recording(path, sample_rate=1.0)
    path.write_text("a\n1\n2\n\n\n")  # blank lines at the end are no samples
    assert read_recording(path, sample_rate=1.0).n_samples == 2


def test_csv_mapping_errors_list_the_columns(tmp_path):
    path = tmp_path / "run.csv"
    path.write_text("a1,a2\n1,2\n")
    with pytest.raises(ConfigError, match=r"channels\['ring2.ax'\]: got 'a9', "
                                          r"expected one of the columns of .*\['a1', 'a2'\]"):
        read_recording(path, sample_rate=1.0, channels={"ring2.ax": "a9"})
    with pytest.raises(ConfigError, match=r"time_column: got 'when'"):
        read_recording(path, time_column="when")


_csv_shapes = st.tuples(st.integers(1, 40), st.integers(1, 5))


@settings(max_examples=60, deadline=None)
@given(data=st.data(), shape=_csv_shapes, header=st.booleans())
def test_csv_round_trip_any_shape(tmp_path_factory, data, shape, header):
    values = data.draw(hnp.arrays(np.float64, shape, elements=st.floats(allow_nan=False, allow_infinity=False)))
    path = tmp_path_factory.mktemp("csv") / "x.csv"
    names = [f"v{i}" for i in range(shape[1])]
    path.write_text(_csv_text(names if header else None, values))
    rec = read_recording(path, sample_rate=500.0)
    assert rec.channels == (names if header else [f"ch{i}" for i in range(shape[1])])
    np.testing.assert_array_equal(_bits(rec.samples), _bits(values))  # -0.0 and subnormals too


# --- the two real gearbox files ------------------------------------------------------------------


@pytest.mark.parametrize(("name", "rows"), [("h30hz0.csv.gz", 88_832), ("b30hz0.csv.gz", 88_320)])
def test_gfd_files(name, rows):
    path = GFD / name
    with pytest.raises(ConfigError, match=rf"sample rate.*{re.escape(name)}.*give it: sample_rate=HZ"):
        read_recording(path)
    rec = read_recording(path, sample_rate=2560.0, speed_rad_s=2 * math.pi * 30)
    assert rec.samples.shape == (rows, 4) and rec.channels == ["a1", "a2", "a3", "a4"]
    assert rec.units == ["unknown"] * 4 and rec.tacho is None
    assert rec.labels == {"source_format": "csv", "speed_rad_s": 2 * math.pi * 30}
    assert np.isfinite(rec.samples).all() and rec.samples.std(axis=0).min() > 0
    mapped = read_recording(path, sample_rate=2560.0, channels={"ring2.ax": "a1", "ring2.ay": "a2"})
    assert mapped.channels == ["ring2.ax", "ring2.ay"]
    np.testing.assert_array_equal(mapped.samples, rec.samples[:, :2])


def test_gfd_first_row_exact():
    rec = read_csv_recording(GFD / "h30hz0.csv.gz", sample_rate=1.0)
    assert rec.samples[0].tolist() == [4.63671, 0.516978, -3.20594, 1.82241]


# --- WAV ----------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("dtype", "scale", "offset"),
    [(np.int16, 2**15, 0), (np.int32, 2**31, 0), (np.uint8, 128, 128), (np.float32, 1, 0)],
)
def test_wav_round_trip(tmp_path, dtype, scale, offset):
    rate = 8000
    x = _sines(8000, rate, amplitudes=(0.5, 0.25))
    stored = (np.round(x * scale) + offset).astype(dtype) if dtype != np.float32 else x.astype(np.float32)
    path = tmp_path / "a.wav"
    wavfile.write(path, rate, stored)
    rec = read_recording(path)
    assert rec.sample_rate == 8000.0 and rec.channels == ["ch0", "ch1"] and rec.units == ["FS", "FS"]
    assert rec.labels == {"source_format": "wav"}
    np.testing.assert_array_equal(rec.samples, (stored.astype(np.float64) - offset) / scale)
    tolerance = 1.0 / scale if dtype != np.float32 else 1e-7
    assert _amplitude(rec.channel("ch0")) == pytest.approx(0.5, abs=tolerance)
    assert _amplitude(rec.channel("ch1")) == pytest.approx(0.25, abs=tolerance)


def test_wav_options(tmp_path):
    path = tmp_path / "mono.wav"
    wavfile.write(path, 44100, (np.arange(100) - 50).astype(np.int16))
    rec = read_wav_recording(path, columns=["mic"], channels={"ring2.ax": "mic"})
    assert rec.channels == ["ring2.ax"] and rec.samples[0, 0] == -50 / 32768
    assert read_recording(path, sample_rate=44100.0).sample_rate == 44100.0
    with pytest.raises(ConfigError, match=r"got 48000.0, expected None or 44100.0 Hz, the rate in the header"):
        read_recording(path, sample_rate=48000.0)


# --- MATLAB -------------------------------------------------------------------------------------


def test_mat_round_trip_with_rate_variable(tmp_path):
    x = _sines(4000, 2000.0)
    path = tmp_path / "run.mat"
    scipy.io.savemat(path, {"accel": x.T, "fs": 2000.0, "note": "bench test"})  # saved channels-first
    rec = read_recording(path)
    assert rec.sample_rate == 2000.0 and rec.samples.shape == (4000, 2) and rec.units == ["unknown"] * 2
    np.testing.assert_array_equal(rec.samples, x)
    assert rec.labels == {"source_format": "mat"}
    with pytest.raises(ConfigError, match="the rate .* declares in 'fs'"):
        read_recording(path, sample_rate=1000.0)


def test_mat_variable_choice_and_missing_rate(tmp_path):
    x = _sines(300, 100.0)
    path = tmp_path / "two.mat"
    scipy.io.savemat(path, {"de": x[:, 0], "fe": x[:, 1], "rpm": 1797})
    with pytest.raises(ConfigError, match=r"variable: got None, expected one of .*de \(.*fe \("):
        read_recording(path, sample_rate=100.0)
    with pytest.raises(ConfigError, match=r"sample rate.*no scalar variable.*give it: sample_rate=HZ"):
        read_recording(path, variable="fe")
    rec = read_mat_recording(path, variable="fe", sample_rate=100.0)
    np.testing.assert_array_equal(rec.samples[:, 0], x[:, 1])
    with pytest.raises(ConfigError, match=r"got 'rpm'.*'rpm' is a int"):
        read_recording(path, variable="rpm", sample_rate=100.0)


def test_mat_struct_field(tmp_path):
    x = _sines(200, 500.0)
    path = tmp_path / "s.mat"
    scipy.io.savemat(path, {"rec": {"x": x, "Fs": 500}, "other": np.arange(5.0)})
    rec = read_recording(path, variable="rec.x")
    assert rec.sample_rate == 500.0
    np.testing.assert_array_equal(rec.samples, x)


def test_mat_v4_has_no_magic_and_is_read_by_suffix(tmp_path):
    x = _sines(100, 100.0)
    path = tmp_path / "old.mat"
    scipy.io.savemat(path, {"x": x, "sr": 100.0}, format="4")
    assert not path.read_bytes().startswith(b"MATLAB")
    rec = read_recording(path, variable="x")
    assert rec.sample_rate == 100.0
    np.testing.assert_array_equal(rec.samples, x)


def test_mat_v73_is_refused_with_advice(tmp_path):
    path = tmp_path / "big.mat"
    header = b"MATLAB 7.3 MAT-file, Platform: GLNXA64, Created on: Mon Jan  1 00:00:00 2024 HDF5 schema 1.00 ."
    path.write_bytes(header.ljust(512, b" ") + b"\x89HDF\r\n\x1a\n" + bytes(200))
    with _raises_with_path(RecordingError, path, r"MATLAB v7.3 MAT-file \(HDF5\).*'-v7'"):
        read_recording(path)


# --- NPY ----------------------------------------------------------------------------------------


@settings(max_examples=40, deadline=None)
@given(
    array=hnp.arrays(
        st.sampled_from([np.float64, np.float32, np.int16, np.int64]),
        st.one_of(st.tuples(st.integers(1, 50)), st.tuples(st.integers(1, 50), st.integers(1, 6))),
        elements={"allow_nan": False, "allow_infinity": False},
    )
)
def test_npy_round_trip_any_shape(tmp_path_factory, array):
    path = tmp_path_factory.mktemp("npy") / "x.npy"
    np.save(path, array)
    rec = read_recording(path, sample_rate=10.0)
    expected = array.reshape(len(array), -1) if array.ndim == 1 else array
    if expected.shape[0] < expected.shape[1]:
        expected = expected.T
    assert rec.samples.shape == expected.shape and rec.channels == [f"ch{i}" for i in range(expected.shape[1])]
    np.testing.assert_array_equal(rec.samples, expected.astype(np.float64))


def test_npy_sines_and_refusals(tmp_path):
    x = _sines(1000, 1000.0)
    path = tmp_path / "x.npy"
    np.save(path, x)
    rec = read_npy_recording(path, sample_rate=1000.0, channels={"ring2.ax": "ch0"})
    assert _amplitude(rec.samples[:, 0]) == pytest.approx(2.0, rel=1e-9)
    with pytest.raises(ConfigError, match=r"sample rate.*\.npy array.*give it: sample_rate=HZ"):
        read_recording(path)
    pickled = tmp_path / "objects.npy"
    np.save(pickled, np.array([{"a": 1}, None], dtype=object), allow_pickle=True)
    with _raises_with_path(RecordingError, pickled, "object array.*never unpickles"):
        read_recording(pickled, sample_rate=1.0)
    cube = tmp_path / "cube.npy"
    np.save(cube, np.zeros((2, 3, 4)))
    with _raises_with_path(RecordingError, cube, r"shape \(2, 3, 4\)"):
        read_recording(cube, sample_rate=1.0)
    archive = tmp_path / "arch.npy"
    with open(archive, "wb") as f:
        np.savez(f, x=x)
    with _raises_with_path(RecordingError, archive, r"\.npz archive"):
        read_recording(archive, sample_rate=1.0)


# --- broken files, for every format ---------------------------------------------------------------

_RANDOM = bytes(np.random.default_rng(7).integers(0, 256, 4000, dtype=np.uint8))


@pytest.mark.parametrize("suffix", [".wav", ".mat", ".npy", ".csv", ".csv.gz", ".txt", ".mcap"])
@pytest.mark.parametrize("content", ["random", "empty", "truncated"])
def test_unparseable_files_raise_one_recording_error(tmp_path, suffix, content):
    path = tmp_path / f"broken{suffix}"
    if content == "random":
        data = _RANDOM
    elif content == "empty":
        data = b""
    else:  # a valid file of the kind, cut in its header
        good = tmp_path / f"good{suffix}"
        if suffix == ".wav":
            wavfile.write(good, 1000, np.zeros(100, np.int16))
        elif suffix == ".mat":
            scipy.io.savemat(good, {"x": np.arange(100.0)})
        elif suffix == ".npy":
            np.save(good, np.arange(100.0))
        elif suffix == ".csv.gz":  # random digits, so that 40 bytes end inside the deflate stream
            good.write_bytes(gzip.compress(_csv_text(["a"], np.random.default_rng(0).random((100, 1))).encode()))
        elif suffix == ".mcap":
            _write_imu(good, {"/imu": _imu_run(5)[0]})
        else:
            good.write_bytes(b"\x00\x01\x02" * 100)  # text cut short is still text: use binary
        data = good.read_bytes()[:40]
    path.write_bytes(data)
    with _raises_with_path(RecordingError, path, ""):
        read_recording(path, sample_rate=1000.0)


@pytest.mark.parametrize("reader", [read_csv_recording, read_wav_recording, read_mat_recording, read_npy_recording])
def test_direct_readers_reject_directories_and_missing_files(tmp_path, reader):
    with _raises_with_path(RecordingError, tmp_path, "is a directory"):
        reader(tmp_path, sample_rate=1.0)
    with _raises_with_path(RecordingError, tmp_path / "nope", "no such file"):
        reader(tmp_path / "nope", sample_rate=1.0)


def test_magic_wins_over_suffix(tmp_path):
    path = tmp_path / "signal.dat"
    np.save(tmp_path / "x.npy", np.arange(10.0))
    path.write_bytes((tmp_path / "x.npy").read_bytes())
    assert read_recording(path, sample_rate=1.0).n_samples == 10
    unknown = tmp_path / "notes.doc"
    unknown.write_text("hello")
    with _raises_with_path(RecordingError, unknown, r"readable kinds: MCAP \(.mcap\); WAV .*CSV \(.csv, .csv.gz"):
        read_recording(unknown)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"sample_rate": -1.0}, r"sample_rate: got -1.0, expected a finite sample rate"),
        ({"sample_rate": math.nan}, r"sample_rate: got nan"),
        ({"speed_rad_s": 0.0}, r"speed_rad_s: got 0.0"),
        ({"channels": ["ring2.ax=a1"]}, r"channels: .*expected a dict"),
        ({"channels": {"ring2.ax": ""}}, "non-empty"),
        ({"columns": "a1"}, r"columns: got 'a1', expected a list"),
        ({"columns": ["a", "a"]}, "unique"),
        ({"variable": 3}, r"variable: got 3"),
    ],
)
def test_options_are_checked(tmp_path, kwargs, match):
    path = tmp_path / "x.csv"
    path.write_text("a\n1\n")
    with pytest.raises(ConfigError, match=match) as err:
        read_recording(path, **kwargs)
    assert "--" not in str(err.value)  # named by the keyword, never by a command-line flag
