"""Tests of shaft encoders in recordings and in users' files.

Mirrors the encoder parts of ``data/_schema.py`` (the ``EncoderBlock`` codec),
``data/_mcap.py`` (``write_recording(encoders=)``, ``RecordingWriter.add_encoder``
and ``write_encoder_block``), ``data/_recording.py`` (``Recording.encoders``,
truncated files, ``read_encoders``), ``data/_ros2_imu.py`` (``JointState``
decoding and the virtual edges of :func:`angle_edges`) and ``data/_foreign.py``
(CSV edge-time columns).  ``mcap_ros2``'s decoder and writer are the slow,
independent twins of the codecs: on the same bytes they must agree exactly.
"""

from __future__ import annotations

import io
import math
import re
import struct
import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from mcap.reader import make_reader
from mcap.records import Schema
from mcap.writer import Writer as McapWriter
from mcap_ros2.decoder import DecoderFactory
from mcap_ros2.writer import Writer as Ros2Writer
from scipy.optimize import brentq

from planetvib.data import (
    ENCODER_SCHEMA_NAME,
    ENCODER_SCHEMA_TEXT,
    IMU_SCHEMA_NAME,
    IMU_SCHEMA_TEXT,
    JOINT_STATE_SCHEMA_NAME,
    JOINT_STATE_SCHEMA_TEXT,
    Recording,
    RecordingWarning,
    RecordingWriter,
    angle_edges,
    decode_joint_positions,
    read_encoders,
    read_mcap,
    read_recording,
    write_recording,
)
from planetvib.data._schema import (
    MESSAGE_ENCODING,
    SCHEMA_ENCODING,
    SCHEMA_NAME,
    SCHEMA_TEXT,
    SIGNAL_TOPIC,
    decode_encoder_block,
    encode_block,
    encode_encoder_block,
)
from planetvib.encoders import EncoderTrack
from planetvib.errors import ConfigError, RecordingError

FS = 25600.0
CHANNELS = ["ring2.alpha_z", "ring2.ax", "ring2.ay"]
UNITS = ["rad/s^2", "m/s^2", "m/s^2"]
CLOCK = 80e6  # a typical counter-timer clock, Hz: ticks of 12.5 ns
_ENCODER_SCHEMA = Schema(id=1, name=ENCODER_SCHEMA_NAME, encoding="ros2msg", data=ENCODER_SCHEMA_TEXT.encode())


def _signal(n: int, seed: int = 0) -> np.ndarray:
    return np.random.default_rng(seed).standard_normal((n, 3))


def _ticks(n: int, seed: int = 0, *, low=2000, high=4000) -> np.ndarray:
    """Increasing counter ticks, as a counter on a turning shaft gives them."""
    return np.cumsum(np.random.default_rng(seed).integers(low, high, n)).astype(np.int64)


def _tracks(duration_s: float) -> dict[str, EncoderTrack]:
    """The paper preset's two encoders: ring1 with a counter clock, sun without one."""
    ring1 = _ticks(int(duration_s * CLOCK / 3000) - 10, seed=1)
    sun = np.sort(np.random.default_rng(2).uniform(0.0, duration_s, 700))
    return {
        "ring1": EncoderTrack(member="ring1", lines_per_rev=1024, times=ring1 / CLOCK, clock_hz=CLOCK),
        "sun": EncoderTrack(member="sun", lines_per_rev=360, times=sun),
    }


def _write(path, n=12_800, *, encoders=None, **kwargs):
    kwargs.setdefault("block_size", 512)
    x = _signal(n)
    write_recording(
        path,
        samples=x,
        sample_rate=FS,
        channels=CHANNELS,
        units=UNITS,
        labels={"severity": "none", "seed": 3},
        tacho=(np.arange(n) % 640 < 16).astype(float),
        encoders=encoders,
        **kwargs,
    )
    return x


def _ros2_decode(data: bytes):
    return DecoderFactory().decoder_for(MESSAGE_ENCODING, _ENCODER_SCHEMA)(data)


# --- the EncoderBlock codec --------------------------------------------------------------


def test_encoder_cdr_layout_golden_bytes():
    """frame_id "sun" (L = 4) ends at 16 after the encapsulation: clock_hz at 16 needs no pad;
    edge_ticks start 8-aligned right after their count; edge_times_s, when present, after 4 pad bytes."""
    data = encode_encoder_block(
        start_ns=2_000_000_003, member="sun", lines_per_rev=1024, clock_hz=CLOCK, counter_start_ns=7,
        ticks=np.array([5, 9]),
    )
    expected = (
        b"\x00\x01\x00\x00"
        + struct.pack("<iII", 2, 3, 4)
        + b"sun\x00"
        + struct.pack("<diIII", CLOCK, 0, 7, 1024, 2)
        + struct.pack("<2q", 5, 9)
        + struct.pack("<I", 0)
    )
    assert data == expected
    clockless = encode_encoder_block(
        start_ns=0, member="sun", lines_per_rev=1, clock_hz=0.0, counter_start_ns=0, times_s=np.array([0.5])
    )
    assert clockless.endswith(struct.pack("<I", 1) + bytes(4) + struct.pack("<d", 0.5))
    block = decode_encoder_block(data)
    assert (block.start_ns, block.member, block.clock_hz, block.counter_start_ns, block.lines_per_rev) == (
        2_000_000_003, "sun", CLOCK, 7, 1024,
    )
    assert block.ticks.tolist() == [5, 9] and block.times_s.size == 0


_members = st.text(st.characters(exclude_characters="\x00", exclude_categories=("Cs",)), max_size=12)


@settings(max_examples=60, deadline=None)
@given(
    member=_members,
    ticks=st.lists(st.integers(-(2**63), 2**63 - 1), max_size=6),
    times=st.lists(st.floats(allow_nan=False), max_size=6),
    clocked=st.booleans(),
    start_ns=st.integers(0, 2**31 * 10**9 - 1),
    counter_start_ns=st.integers(-(2**31) * 10**9, 2**31 * 10**9 - 1),
    lines=st.integers(1, 2**32 - 1),
)
def test_encoder_codec_agrees_with_mcap_ros2(member, ticks, times, clocked, start_ns, counter_start_ns, lines):
    """Our encoder and decoder, mcap_ros2's decoder, and mcap_ros2's own serialiser read back
    by ours: the same fields, every length of both sequences (empty ones included)."""
    fields = dict(
        start_ns=start_ns, member=member, lines_per_rev=lines, counter_start_ns=counter_start_ns,
        clock_hz=CLOCK if clocked else 0.0,
    )
    fields.update(ticks=np.array(ticks, dtype=np.int64)) if clocked else fields.update(times_s=np.array(times))
    data = encode_encoder_block(**fields)
    ours = decode_encoder_block(data)
    theirs = _ros2_decode(data)
    assert theirs.header.stamp.sec * 10**9 + theirs.header.stamp.nanosec == ours.start_ns == start_ns
    assert theirs.header.frame_id == ours.member == member
    assert theirs.counter_start.sec * 10**9 + theirs.counter_start.nanosec == ours.counter_start_ns
    assert theirs.lines_per_rev == ours.lines_per_rev == lines and theirs.clock_hz == ours.clock_hz
    assert list(theirs.edge_ticks) == ours.ticks.tolist() == (ticks if clocked else [])
    assert list(theirs.edge_times_s) == ours.times_s.tolist() == ([] if clocked else times)
    # The other direction: what mcap_ros2 serialises from the message definition, we decode.
    buffer = io.BytesIO()
    writer = Ros2Writer(buffer)
    schema = writer.register_msgdef(ENCODER_SCHEMA_NAME, ENCODER_SCHEMA_TEXT)
    sec, nanosec = divmod(start_ns, 10**9)
    zero_sec, zero_nanosec = divmod(counter_start_ns, 10**9)
    writer.write_message("/encoders/x", schema, {
        "header": {"stamp": {"sec": sec, "nanosec": nanosec}, "frame_id": member},
        "clock_hz": fields["clock_hz"],
        "counter_start": {"sec": zero_sec, "nanosec": zero_nanosec},
        "lines_per_rev": lines,
        "edge_ticks": ticks if clocked else [],
        "edge_times_s": [] if clocked else times,
    }, log_time=0)
    writer.finish()
    buffer.seek(0)
    (message,) = [m for _, _, m in make_reader(buffer).iter_messages()]
    again = decode_encoder_block(message.data)
    assert again._replace(ticks=None, times_s=None) == ours._replace(ticks=None, times_s=None)
    assert again.ticks.tolist() == ours.ticks.tolist() and again.times_s.tolist() == ours.times_s.tolist()


@pytest.mark.parametrize(
    ("data", "match"),
    [
        (b"\x00\x01\x00", "too short"),
        (b"\x00\x00\x00\x00" + bytes(40), "not little-endian"),
        (b"\x00\x01\x00\x00" + struct.pack("<iII", 0, 0, 99) + bytes(8), "runs past the end"),
        (
            b"\x00\x01\x00\x00" + struct.pack("<iII", 0, 0, 1) + bytes(4) + struct.pack("<diII", 1.0, 0, 0, 1),
            "too short",
        ),
        (
            b"\x00\x01\x00\x00" + struct.pack("<iII", 0, 0, 1) + bytes(4) + struct.pack("<diIII", 1.0, 0, 0, 1, 5),
            "declares 5 edge_ticks",
        ),
        (
            b"\x00\x01\x00\x00" + struct.pack("<iII", 0, 0, 1) + bytes(4)
            + struct.pack("<diIII", 0.0, 0, 0, 1, 0) + struct.pack("<I", 3) + bytes(8),
            "declares 3 edge_times_s",
        ),
    ],
)
def test_encoder_decoder_rejects_malformed_messages(data, match):
    with pytest.raises(ValueError, match=match):
        decode_encoder_block(data)


def test_encoder_encoder_rejects_bad_input():
    base = dict(start_ns=0, member="sun", lines_per_rev=4, counter_start_ns=0)
    with pytest.raises(ValueError, match="NUL"):
        encode_encoder_block(**base | {"member": "s\x00"}, clock_hz=0.0)
    with pytest.raises(ValueError, match="lines_per_rev"):
        encode_encoder_block(**base | {"lines_per_rev": 0}, clock_hz=0.0)
    with pytest.raises(ValueError, match="clock_hz must be > 0 for ticks"):
        encode_encoder_block(**base, clock_hz=0.0, ticks=[1])
    with pytest.raises(ValueError, match="not times_s"):
        encode_encoder_block(**base, clock_hz=1.0, times_s=[1.0])


# --- writing and reading back --------------------------------------------------------------


def test_round_trip_exact(tmp_path):
    """Ticks come back exactly, `.times` is exactly ticks / clock, clockless times bit for bit;
    nothing else of the recording changes."""
    tracks = _tracks(0.5)
    with_enc, without = tmp_path / "enc.mcap", tmp_path / "plain.mcap"
    x = _write(with_enc, encoders=tracks, start_ns=3 * 10**9)
    _write(without, start_ns=3 * 10**9)
    rec, old = read_recording(with_enc), read_recording(without)
    assert sorted(rec.encoders) == ["ring1", "sun"] and old.encoders == {}
    ring1, sun = rec.encoders["ring1"], rec.encoders["sun"]
    assert isinstance(ring1, EncoderTrack)
    assert (ring1.name, ring1.member, ring1.lines_per_rev, ring1.clock_hz) == ("ring1", "ring1", 1024, CLOCK)
    np.testing.assert_array_equal(ring1.ticks(), tracks["ring1"].ticks())
    assert ring1.times.dtype == np.float64
    np.testing.assert_array_equal(ring1.times, tracks["ring1"].ticks() / CLOCK)
    assert (sun.member, sun.lines_per_rev, sun.clock_hz) == ("sun", 360, None)
    np.testing.assert_array_equal(sun.times.view(np.uint64), tracks["sun"].times.view(np.uint64))
    # The accelerometer side is what it was without encoders.
    np.testing.assert_array_equal(rec.samples, x.astype(np.float32))
    for field in ("sample_rate", "channels", "units", "tacho_rate", "labels", "scenario", "truncated", "start_ns"):
        assert getattr(rec, field) == getattr(old, field), field
    np.testing.assert_array_equal(rec.samples, old.samples)
    np.testing.assert_array_equal(rec.tacho, old.tacho)
    assert read_mcap(with_enc).encoders.keys() == rec.encoders.keys()
    assert "encoders=['ring1', 'sun']" in repr(rec)


def test_layout_on_disk(tmp_path):
    """Topics, schema, channel metadata; blocks interleaved in time with the signal blocks,
    each holding the edges of its stretch, one block per stretch."""
    tracks = _tracks(0.25)
    path = tmp_path / "run.mcap"
    _write(path, n=6400, encoders=tracks, block_size=640)
    with open(path, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        records = [(c.topic, m) for _, c, m in reader.iter_messages(log_time_order=False)]
    channels = {c.topic: c for c in summary.channels.values()}
    assert set(channels) == {SIGNAL_TOPIC, "/tacho", "/encoders/ring1", "/encoders/sun"}
    assert channels["/encoders/ring1"].metadata == {
        "encoder": "ring1", "member": "ring1", "lines_per_rev": "1024", "clock_hz": "80000000.0",
        "offered_qos_profiles": "",
    }
    assert channels["/encoders/sun"].metadata["clock_hz"] == ""
    schema = summary.schemas[channels["/encoders/sun"].schema_id]
    assert (schema.name, schema.encoding) == (ENCODER_SCHEMA_NAME, "ros2msg")
    log_times = [m.log_time for _, m in records]
    assert log_times == sorted(log_times)  # file order is time order: a chunk holds one stretch
    stamps = [m.log_time for topic, m in records if topic == SIGNAL_TOPIC]
    bounds = [(s - stamps[0]) / 1e9 for s in stamps] + [math.inf]
    for name in ("ring1", "sun"):
        blocks = [decode_encoder_block(m.data) for topic, m in records if topic == f"/encoders/{name}"]
        assert [b.start_ns for b in blocks] == stamps and all(b.counter_start_ns == stamps[0] for b in blocks)
        for k, block in enumerate(blocks):
            times = block.ticks / block.clock_hz if block.clock_hz else block.times_s
            assert np.all((times >= bounds[k]) & (times < bounds[k + 1]))


def test_mcap_ros2_decodes_the_same_edge_times(tmp_path):
    tracks = _tracks(0.3)
    path = tmp_path / "run.mcap"
    _write(path, n=7680, encoders=tracks, block_size=700)
    rec = read_recording(path)
    ticks, seconds = [], []
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for _, channel, message, msg in reader.iter_decoded_messages(topics=["/encoders/ring1", "/encoders/sun"]):
            assert msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec == message.log_time
            assert msg.header.frame_id == channel.topic.rsplit("/", 1)[1]
            assert msg.counter_start.sec * 10**9 + msg.counter_start.nanosec == rec.start_ns
            (ticks if channel.topic.endswith("ring1") else seconds).append(msg)
    assert {m.clock_hz for m in ticks} == {CLOCK} and {m.lines_per_rev for m in ticks} == {1024}
    assert {m.clock_hz for m in seconds} == {0.0} and {m.lines_per_rev for m in seconds} == {360}
    theirs_ticks = np.array([t for m in ticks for t in m.edge_ticks], dtype=np.int64)
    np.testing.assert_array_equal(theirs_ticks, rec.encoders["ring1"].ticks())
    np.testing.assert_array_equal(theirs_ticks / CLOCK, rec.encoders["ring1"].times)
    np.testing.assert_array_equal([t for m in seconds for t in m.edge_times_s], rec.encoders["sun"].times)


@settings(max_examples=15, deadline=None)
@given(
    n_edges=st.integers(0, 300),
    clock=st.sampled_from([1e6, 80e6, 1e9, 48_000.0, 3.0e7 / 7]),
    block_size=st.integers(1, 3000),
    n_samples=st.integers(0, 3000),
    start_ns=st.integers(0, 10**12),
    seed=st.integers(0, 2**16),
)
def test_round_trip_any_track(tmp_path_factory, n_edges, clock, block_size, n_samples, start_ns, seed):
    """Any ticks, any clock, any block size, edges outlasting the signal or not: exact."""
    rng = np.random.default_rng(seed)
    ticks = np.cumsum(rng.integers(1, max(2, int(clock / 1000)), n_edges)).astype(np.int64)
    track = EncoderTrack(member="carrier", lines_per_rev=7, times=ticks / clock, clock_hz=clock)
    path = tmp_path_factory.mktemp("any") / "run.mcap"
    write_recording(path, samples=_signal(n_samples), sample_rate=FS, channels=CHANNELS, units=UNITS, labels={},
                    encoders={"carrier": track}, block_size=block_size, start_ns=start_ns)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        rec = read_recording(path)
    got = rec.encoders["carrier"]
    assert rec.start_ns == start_ns
    np.testing.assert_array_equal(got.ticks(), ticks)
    np.testing.assert_array_equal(got.times, ticks / clock)
    assert got.clock_hz == clock


def test_old_files_still_read(tmp_path):
    """A file from a writer that knows no encoders (bare mcap, the VibrationBlock schema only)."""
    path = tmp_path / "old.mcap"
    x = _signal(300).astype(np.float32)
    with open(path, "wb") as f:
        writer = McapWriter(f)
        writer.start(profile="ros2")
        schema = writer.register_schema(SCHEMA_NAME, SCHEMA_ENCODING, SCHEMA_TEXT.encode())
        channel = writer.register_channel(SIGNAL_TOPIC, MESSAGE_ENCODING, schema, {})
        writer.add_message(channel, log_time=0, data=encode_block(x, sample_rate=FS, start_ns=0), publish_time=0)
        writer.finish()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        rec = read_recording(path)
    assert rec.encoders == {} and rec.n_samples == 300
    # Readers of other formats build Recordings positionally, as before.
    old_style = Recording(path, FS, ["a"], ["1"], np.zeros((2, 1)), None, None, {}, None, False, 0)
    assert old_style.encoders == {}


def test_features_ignore_encoders(tmp_path):
    """A model of the accelerometer channels reads a recording with encoders as one without:
    every feature it had is there, with the same value, except the measured input speed and the
    speed-normalised twins, which take the input encoder's speed when there is one (FEATURES.md, "Speed")."""
    from planetvib.features import extract_features

    with_enc, without = tmp_path / "enc.mcap", tmp_path / "plain.mcap"
    _write(with_enc, encoders=_tracks(0.5))
    _write(without)
    a = extract_features(read_recording(without), window_s=0.1)
    b = extract_features(read_recording(with_enc), window_s=0.1)
    assert len(a) == len(b) and set(a.columns) <= set(b.columns)
    speed_derived = [c for c in a.columns if c == "input.speed_rad_s" or c.endswith((".w1", ".w2"))]
    assert "input.speed_rad_s" in speed_derived
    for column in a.columns.drop(["file", *speed_derived]):
        assert a[column].equals(b[column]), column


# --- the streaming writer ----------------------------------------------------------------------


def test_writer_encoder_api(tmp_path):
    path = tmp_path / "run.mcap"
    with RecordingWriter(path, sample_rate=1000.0, channels=["a"], units=["1"], labels={}) as w:
        with pytest.raises(ConfigError, match=r"name: got 'no such'.*letters, digits and underscores"):
            w.add_encoder("no such", member="sun", lines_per_rev=4)
        with pytest.raises(ConfigError, match=r"lines_per_rev: got 0, expected an integer"):
            w.add_encoder("sun", member="sun", lines_per_rev=0)
        with pytest.raises(ConfigError, match="clock_hz"):
            w.add_encoder("sun", member="sun", lines_per_rev=4, clock_hz=-1.0)
        w.add_encoder("sun", member="sun", lines_per_rev=4, clock_hz=1e6)
        with pytest.raises(ConfigError, match="a new encoder name"):
            w.add_encoder("sun", member="sun", lines_per_rev=4)
        with pytest.raises(ConfigError, match=r"start_ns: got None, expected the recording's start"):
            w.write_encoder_block("sun", [0.001], 0)  # before any signal block, no start_ns: unknown origin
        w.write_block(np.zeros(10), 0)
        with pytest.raises(ConfigError, match=r"name: got 'ring1', expected a registered encoder"):
            w.write_encoder_block("ring1", [0.001], 0)
        w.write_encoder_block("sun", [0.001, 0.002], 0)
        with pytest.raises(ConfigError, match="not strictly increasing"):
            w.write_encoder_block("sun", [0.02, 0.015], 10_000_000)
        with pytest.raises(ConfigError, match=r"times: got 0.002, expected edges after 0.002 s"):
            w.write_encoder_block("sun", [0.002], 10_000_000)
        with pytest.raises(ConfigError, match=r"start_ns: got 0, expected > 0 ns"):
            w.write_encoder_block("sun", [0.02], 0)
        w.write_encoder_block("sun", [], 10_000_000)
        w.write_block(np.zeros(10), 10_000_000)
    track = read_recording(path).encoders["sun"]
    assert track.ticks().tolist() == [1000, 2000] and track.clock_hz == 1e6
    with pytest.raises(ConfigError, match=r"start_ns: got 5, expected 0 ns, the recording's start"):
        with RecordingWriter(tmp_path / "b.mcap", sample_rate=1000.0, channels=["a"], units=["1"], labels={},
                             start_ns=0) as w:
            w.write_block(np.zeros(3), 5)


def test_edges_before_the_start_and_after_the_end(tmp_path):
    """Edges outside the signal go to the first and last blocks; with no signal at all, still written."""
    track = EncoderTrack(member="sun", lines_per_rev=1, times=[-0.5, -0.1], clock_hz=1e3)
    path = tmp_path / "neg.mcap"
    write_recording(path, samples=np.zeros((0, 3)), sample_rate=FS, channels=CHANNELS, units=UNITS, labels={},
                    encoders={"sun": track})
    assert read_recording(path).encoders["sun"].ticks().tolist() == [-500, -100]
    late = EncoderTrack(member="sun", lines_per_rev=1, times=[-0.001, 0.001, 0.5], clock_hz=1e3)
    write_recording(path, samples=np.zeros((100, 3)), sample_rate=FS, channels=CHANNELS, units=UNITS, labels={},
                    encoders={"sun": late}, block_size=50)
    assert read_recording(path).encoders["sun"].ticks().tolist() == [-1, 1, 500]


@pytest.mark.parametrize(
    ("encoders", "match"),
    [
        ([1, 2], r"encoders: got 'list', expected a dict"),
        ({"sun": np.zeros(3)}, r"encoders\['sun'\]: got 'ndarray', expected a planetvib.encoders.EncoderTrack"),
        ({"ring1": EncoderTrack(member="sun", lines_per_rev=1, times=[])}, r"encoders\['ring1'\].name: got 'sun'"),
        ({"1st": EncoderTrack(member="sun", lines_per_rev=1, times=[], name="1st")}, "starts with a letter"),
    ],
)
def test_write_recording_checks_encoders(tmp_path, encoders, match):
    with pytest.raises(ConfigError, match=match):
        _write(tmp_path / "x.mcap", n=10, encoders=encoders)
    assert list(tmp_path.iterdir()) == []


def test_recording_checks_its_encoders(tmp_path):
    args = dict(path=tmp_path, sample_rate=FS, channels=["a"], units=["1"], samples=np.zeros((3, 1)))
    with pytest.raises(ConfigError, match=r"encoders\['x'\]: got 'list'"):
        Recording(**args, encoders={"x": [0.1]})
    with pytest.raises(ConfigError, match=r"encoders\['x'\].name: got 'sun'"):
        Recording(**args, encoders={"x": EncoderTrack(member="sun", lines_per_rev=1, times=[])})


# --- truncated files ------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def chunked(tmp_path_factory):
    """A 1 s run of ~25 chunks (32 KiB each) with the two encoders, and what was written."""
    path = tmp_path_factory.mktemp("chunked") / "run.mcap"
    tracks = _tracks(1.0)
    _write(path, n=25_600, encoders=tracks, block_size=256, chunk_size=32 * 1024)
    return path, tracks, path.read_bytes()


def test_truncated_file_gives_the_edges_of_its_complete_chunks(chunked, tmp_path):
    _, tracks, data = chunked
    block_s = 256 / FS
    counts = []
    for fraction in (0.3, 0.6, 0.9):
        path = tmp_path / f"cut{fraction}.mcap"
        path.write_bytes(data[: int(len(data) * fraction)])
        with pytest.warns(
            RecordingWarning,
            match=r"is truncated: .*Recovered \d+ complete /ring2/accel blocks .*; encoders: "
            r"\d+ /encoders/ring1 blocks \(\d+ edges, to [\d.]+ s\), \d+ /encoders/sun blocks",
        ) as record:
            rec = read_recording(path)
        assert record[0].filename == __file__
        assert rec.truncated
        for name, track in tracks.items():
            got = rec.encoders[name]
            assert 0 < got.n_edges < track.n_edges
            np.testing.assert_array_equal(got.times, track.times[: got.n_edges])  # an exact prefix
            # Edges and samples are lost together: the edges cover the recovered signal, to a block.
            end = rec.duration
            assert np.all(track.times[: got.n_edges] < end + block_s)
            assert np.all(track.times[got.n_edges :] >= end - 2 * block_s)
        counts.append(rec.encoders["ring1"].n_edges)
    assert counts == sorted(counts)


def test_truncated_before_any_encoder_block(chunked, tmp_path):
    """A cut inside the first chunk: nothing to read, one clear error (as without encoders)."""
    full, _, data = chunked
    with open(full, "rb") as f:
        first = make_reader(f).get_summary().chunk_indexes[0].chunk_start_offset
    path = tmp_path / "cut.mcap"
    path.write_bytes(data[: first + 50])
    with pytest.raises(RecordingError, match="has no /ring2/accel channel.*truncated"):
        read_recording(path)


# --- a foreign writer of our message: the counter's zero elsewhere -----------------------------------


def _write_foreign(path, *, counter_start_ns, clock_hz, ticks=None, times_s=None, metadata=None):
    with open(path, "wb") as f:
        writer = McapWriter(f)
        writer.start(profile="ros2")
        schema = writer.register_schema(SCHEMA_NAME, SCHEMA_ENCODING, SCHEMA_TEXT.encode())
        channel = writer.register_channel(SIGNAL_TOPIC, MESSAGE_ENCODING, schema, {})
        writer.add_message(channel, log_time=10**9, data=encode_block(np.zeros((100, 1)), sample_rate=1000.0,
                                                                       start_ns=10**9), publish_time=10**9)
        enc_schema = writer.register_schema(ENCODER_SCHEMA_NAME, SCHEMA_ENCODING, ENCODER_SCHEMA_TEXT.encode())
        enc = writer.register_channel("/encoders/sun", MESSAGE_ENCODING, enc_schema, metadata or {})
        data = encode_encoder_block(start_ns=10**9, member="sun", lines_per_rev=8, clock_hz=clock_hz,
                                    counter_start_ns=counter_start_ns, ticks=ticks, times_s=times_s)
        writer.add_message(enc, log_time=10**9, data=data, publish_time=10**9)
        writer.finish()
    return path


def test_counter_start_elsewhere_is_shifted(tmp_path):
    """Whole ticks: shifted exactly, clock kept; a fraction of a tick: seconds without a clock, and a warning."""
    # The counter started 1 ms (1000 ticks) before the first sample.
    path = _write_foreign(tmp_path / "a.mcap", counter_start_ns=10**9 - 10**6, clock_hz=1e6, ticks=[1000, 1500])
    track = read_recording(path).encoders["sun"]
    assert track.clock_hz == 1e6 and track.ticks().tolist() == [0, 500]
    np.testing.assert_array_equal(track.times, np.array([0, 500]) / 1e6)
    # 1000.5 ticks before it.
    path = _write_foreign(tmp_path / "b.mcap", counter_start_ns=10**9 - 1_000_500, clock_hz=1e6, ticks=[1001, 1501])
    with pytest.warns(RecordingWarning, match="not a whole number of its 1000000.0 Hz ticks"):
        track = read_recording(path).encoders["sun"]
    assert track.clock_hz is None and track.times == pytest.approx([5e-7, 5.005e-4], abs=1e-15)
    path = _write_foreign(tmp_path / "c.mcap", counter_start_ns=10**9 + 10**6, clock_hz=0.0, times_s=[0.0, 0.25])
    assert read_recording(path).encoders["sun"].times == pytest.approx([0.001, 0.251], abs=1e-15)


def test_foreign_encoder_inconsistencies_are_errors(tmp_path):
    path = _write_foreign(tmp_path / "a.mcap", counter_start_ns=10**9, clock_hz=1e6, ticks=[5, 5])
    with pytest.raises(RecordingError, match=r"/encoders/sun: edge 1 of 2 is not after edge 0.*must increase"):
        read_recording(path)
    path = _write_foreign(tmp_path / "b.mcap", counter_start_ns=10**9, clock_hz=1e6, ticks=[5],
                          metadata={"lines_per_rev": "16"})
    with pytest.raises(RecordingError, match="blocks say lines_per_rev=8, but its channel metadata says 16"):
        read_recording(path)


# --- ROS 2 JointState -------------------------------------------------------------------------------------

_TWO_PI = 2.0 * np.pi


def _joint_message(stamp_ns, names, positions, velocity=()):
    sec, nanosec = divmod(int(stamp_ns), 10**9)
    return {
        "header": {"stamp": {"sec": sec, "nanosec": nanosec}, "frame_id": ""},
        "name": list(names),
        "position": [float(p) for p in positions],
        "velocity": [float(v) for v in velocity],
        "effort": [],
    }


def _imu_message(stamp_ns, ax):
    sec, nanosec = divmod(int(stamp_ns), 10**9)
    return {
        "header": {"stamp": {"sec": sec, "nanosec": nanosec}, "frame_id": "imu"},
        "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0},
        "orientation_covariance": [0.0] * 9,
        "angular_velocity": {"x": 0.0, "y": 0.0, "z": 0.0},
        "angular_velocity_covariance": [0.0] * 9,
        "linear_acceleration": {"x": float(ax), "y": 0.0, "z": 9.81},
        "linear_acceleration_covariance": [0.0] * 9,
    }


T0 = 1_700_000_000 * 10**9  # ROS time stamps: seconds since 1970


def _bag(path, *, angle, n=500, rate_hz=500.0, imu=True, extra_joint=True, wrap=True, chunk_size=1 << 20,
         start_ns=T0):
    """An Imu topic at 1 kHz from T0 and a /joint_states topic (joint "motor" at ``angle(t)``,
    wrapped to (-pi, pi] as a driver reports it, and "wheel") from T0 + 3 ms, written with mcap_ros2."""
    with open(path, "wb") as f:
        writer = Ros2Writer(f, chunk_size=chunk_size)
        records = []
        if imu:
            imu_schema = writer.register_msgdef(IMU_SCHEMA_NAME, IMU_SCHEMA_TEXT)
            for i in range(2 * n):
                t = T0 + i * 10**6
                records.append((t, 0, imu_schema, "/imu", _imu_message(t, math.sin(i / 10))))
        js = writer.register_msgdef(JOINT_STATE_SCHEMA_NAME, JOINT_STATE_SCHEMA_TEXT)
        for i in range(n):
            t = start_ns + 3 * 10**6 + round(i * 1e9 / rate_hz)
            theta = angle((t - T0) / 1e9)
            position = math.remainder(theta, _TWO_PI) if wrap else theta
            names, positions = (["wheel", "motor"], [0.1 * i, position]) if extra_joint else (["motor"], [position])
            records.append((t, 1, js, "/joint_states", _joint_message(t, names, positions, velocity=positions)))
        for t, _, schema, topic, message in sorted(records, key=lambda r: r[:2]):
            writer.write_message(topic, schema, message, log_time=t)
        writer.finish()
    return path


def _crossings(angle, t_lo, t_hi, lines, offset=0.0):
    """Reference edges: every line an increasing angle(t) crosses, by Brent's method."""
    step = _TWO_PI / lines
    k0, k1 = math.floor((angle(t_lo) + offset) / step) + 1, math.floor((angle(t_hi) + offset) / step)
    return np.array([brentq(lambda t: angle(t) + offset - k * step, t_lo, t_hi, xtol=1e-14)
                     for k in range(k0, k1 + 1)])


def test_joint_state_constant_speed_gives_exact_virtual_edges(tmp_path):
    """A shaft at 50 rad/s: PCHIP of a linear angle is that line, so the edges are exact (1e-12 s)."""
    omega = 50.0
    path = _bag(tmp_path / "bag.mcap", angle=lambda t: omega * t + 0.2)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        rec = read_recording(path, joints={"motor": "sun"})
    assert rec.start_ns == T0 and rec.channels[0] == "imu.ax"
    track = rec.encoders["sun"]
    assert (track.name, track.member, track.lines_per_rev, track.clock_hz) == ("sun", "sun", 1024, None)
    first, last = 0.003, 0.003 + 499 / 500.0
    reference = _crossings(lambda t: omega * t + 0.2, first, last, 1024)
    assert track.n_edges == len(reference)
    np.testing.assert_allclose(track.times, reference, rtol=0, atol=1e-12)
    coarse = read_recording(path, joints={"motor": "sun", "wheel": "carrier"}, encoder_lines=16).encoders
    assert coarse["sun"].lines_per_rev == 16 and coarse["sun"].n_edges == len(_crossings(
        lambda t: omega * t + 0.2, first, last, 16))
    assert coarse["carrier"].n_edges == len(_crossings(lambda t: 50 * (t - 0.003), first, last, 16))


def test_joint_state_varying_speed_and_unwrapped_positions(tmp_path):
    """A speed that swings by 20 %, positions reported unwrapped: edges within 1 µs of the truth;
    the same angle reported wrapped gives the same edges."""
    def angle(t):
        return 40.0 * t + 0.4 * math.sin(_TWO_PI * 5.0 * t)

    unwrapped = read_recording(_bag(tmp_path / "u.mcap", angle=angle, wrap=False), joints={"motor": "sun"})
    wrapped = read_recording(_bag(tmp_path / "w.mcap", angle=angle), joints={"motor": "sun"})
    reference = _crossings(angle, 0.003, 0.003 + 499 / 500.0, 1024)
    track = unwrapped.encoders["sun"]
    assert track.n_edges == len(reference)
    np.testing.assert_allclose(track.times, reference, rtol=0, atol=1e-6)
    np.testing.assert_allclose(wrapped.encoders["sun"].times, track.times, rtol=0, atol=1e-9)


@settings(max_examples=20, deadline=None)
@given(
    speed=st.floats(0.5, 300.0),
    lines=st.integers(1, 4096),
    phase=st.floats(-10.0, 10.0),
    sign=st.sampled_from([1.0, -1.0]),
)
def test_angle_edges_at_constant_speed_are_evenly_spaced(speed, lines, phase, sign):
    """Either direction: one edge per line crossed, 2 pi / (lines * speed) apart."""
    t = np.linspace(0.0, 1.0, 201)
    edges = angle_edges(t, sign * speed * t + phase, lines_per_rev=lines)
    step = _TWO_PI / lines
    a, b = sorted((phase, sign * speed + phase))
    expected = math.floor(b / step) - math.ceil(a / step) + 1
    assert abs(len(edges) - expected) <= 1  # a line at an end sample counts by the half-open rule
    if len(edges) > 1:
        np.testing.assert_allclose(np.diff(edges), step / speed, rtol=1e-6)
    assert np.all(np.diff(edges) > 0) and np.all((edges >= 0) & (edges <= 1))


def test_angle_edges_at_reversals():
    """Back and forth across one line: an edge each time it is crossed, none at a turn on a line."""
    t = np.arange(5.0)
    step = _TWO_PI / 4
    assert angle_edges(t, np.array([0.5, 1.5, 0.5, 1.5, 0.5]) * step, lines_per_rev=4).size == 4
    assert angle_edges(t, np.array([0.5, 1.0, 0.5, 1.0, 0.5]) * step, lines_per_rev=4).size == 2


def test_decode_joint_positions_agrees_with_mcap_ros2():
    """Messages with other joint orders, names of other lengths, empty position arrays, both
    decoded in blocks and one by one: the same positions as mcap_ros2's decoder."""
    rng = np.random.default_rng(4)
    layouts = [["motor", "wheel"], ["wheel", "motor"], ["motor"], ["a_long_joint_name", "motor", "x"], ["motor"]]
    buffer = io.BytesIO()
    writer = Ros2Writer(buffer)
    schema = writer.register_msgdef(JOINT_STATE_SCHEMA_NAME, JOINT_STATE_SCHEMA_TEXT)
    for i in range(200):
        names = layouts[i % len(layouts)]
        positions = [] if i % 7 == 3 else rng.standard_normal(len(names)).tolist()
        writer.write_message("/js", schema, _joint_message(i * 1000 + 7, names, positions), log_time=i)
    writer.finish()
    buffer.seek(0)
    reader = make_reader(buffer, decoder_factories=[DecoderFactory()])
    raw, reference = [], {}
    for _, _, message, msg in reader.iter_decoded_messages():
        raw.append(message.data)
        for name, position in zip(msg.name, msg.position):
            stamps, values = reference.setdefault(name, ([], []))
            stamps.append(msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec)
            values.append(position)
    decoded = decode_joint_positions(raw)
    assert decoded.names == ["motor", "wheel", "a_long_joint_name", "x"]
    assert sorted(decoded.positions) == sorted(reference)
    for name, (stamps, values) in reference.items():
        np.testing.assert_array_equal(decoded.positions[name][0], stamps)
        np.testing.assert_array_equal(decoded.positions[name][1], values)
    with pytest.raises(ValueError, match="message 1: encapsulation 00 03"):
        decode_joint_positions([raw[0], b"\x00\x03" + raw[1][2:]])


def test_decode_joint_positions_with_many_layouts():
    """More distinct layouts than are decoded in blocks (64): the rest one by one, the same result."""
    buffer = io.BytesIO()
    writer = Ros2Writer(buffer)
    schema = writer.register_msgdef(JOINT_STATE_SCHEMA_NAME, JOINT_STATE_SCHEMA_TEXT)
    for i in range(150):
        writer.write_message("/js", schema, _joint_message(i, [f"j{i % 90}", "motor"], [i, -i]), log_time=i)
    writer.finish()
    buffer.seek(0)
    raw = [m.data for _, _, m in make_reader(buffer).iter_messages()]
    decoded = decode_joint_positions(raw)
    np.testing.assert_array_equal(decoded.positions["motor"][0], np.arange(150))
    np.testing.assert_array_equal(decoded.positions["motor"][1], -np.arange(150.0))
    assert decoded.positions["j5"][1].tolist() == [5.0, 95.0] and len(decoded.names) == 91


def test_joint_state_errors(tmp_path):
    path = _bag(tmp_path / "bag.mcap", angle=lambda t: 10.0 * t)
    with pytest.raises(
        ConfigError,
        match=re.escape("joints['shaft']: got 'shaft', expected one of the joints of ")
        + r".*bag\.mcap: \['wheel', 'motor'\]",
    ):
        read_recording(path, joints={"shaft": "sun"})
    with pytest.raises(ConfigError, match=r"encoder_lines: got 0, expected an integer"):
        read_recording(path, joints={"motor": "sun"}, encoder_lines=0)
    with pytest.raises(ConfigError, match=r"joints: got .*one joint per member"):
        read_recording(path, joints={"motor": "sun", "wheel": "sun"})
    with pytest.raises(ConfigError, match=r"joints: got \['motor=sun'\], expected a dict"):
        read_recording(path, joints=["motor=sun"])
    plain = tmp_path / "plain.mcap"
    _write(plain, n=100)
    with pytest.raises(ConfigError, match=r"\['motor'\].*but .*plain\.mcap has none \(its topics: \['/ring2/accel"):
        read_recording(plain, joints={"motor": "sun"})


def test_joint_state_only_bag_and_truncated_bag(tmp_path):
    """A bag of joint states alone is read with read_encoders; a cut bag keeps its complete chunks."""
    path = _bag(tmp_path / "js.mcap", angle=lambda t: 30.0 * t, imu=False, n=2000)
    with pytest.raises(RecordingError, match="has no /ring2/accel channel.*sensor_msgs/msg/JointState"):
        read_recording(path, joints={"motor": "sun"})
    tracks = read_encoders(path, joints={"motor": "sun"})
    reference = _crossings(lambda t: 30.0 * (t + 0.003), 0.0, 1999 / 500.0, 1024)
    np.testing.assert_allclose(tracks["sun"].times, reference, rtol=0, atol=1e-11)  # from the first stamp
    shifted = read_encoders(path, joints={"motor": "sun"}, start_ns=T0)
    np.testing.assert_allclose(shifted["sun"].times, tracks["sun"].times + 0.003, rtol=0, atol=1e-12)
    full = _bag(tmp_path / "full.mcap", angle=lambda t: 30.0 * t, n=2000, chunk_size=32 * 1024)
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(full.read_bytes()[: full.stat().st_size // 2])
    with pytest.warns(RecordingWarning, match=r"is truncated: .*encoders: \d+ edges of joint encoder 'sun'"):
        rec = read_recording(cut, joints={"motor": "sun"})
    whole = read_recording(full, joints={"motor": "sun"}).encoders["sun"]
    got = rec.encoders["sun"]
    assert 0 < got.n_edges < whole.n_edges
    np.testing.assert_allclose(got.times[:-50], whole.times[: got.n_edges - 50], rtol=0, atol=1e-12)


# --- CSV edge times --------------------------------------------------------------------------------------


def _edge_csv(path, n=200, *, rate=1000.0, t0=2.0):
    """A time column from t0, two signal columns, and edge columns of two encoders (padded with empty cells)."""
    t = t0 + np.arange(n) / rate
    sun = t0 + np.arange(1, 3 * n) / (3 * rate)  # longer than the signal
    ring = t0 + np.arange(1, n // 4) * 4 / rate  # shorter
    rows = ["time,a1,a2,sun_edges,ring_edges"]
    for i in range(max(n, len(sun))):
        cells = [repr(float(t[i])), repr(math.sin(i)), repr(math.cos(i))] if i < n else ["", "", ""]
        cells += [repr(float(sun[i])) if i < len(sun) else "", repr(float(ring[i])) if i < len(ring) else ""]
        rows.append(",".join(cells))
    path.write_text("\n".join(rows) + "\n")
    return sun - t0, ring - t0


def test_csv_edge_columns(tmp_path):
    path = tmp_path / "run.csv"
    sun, ring = _edge_csv(path)
    rec = read_recording(path, encoders={"sun": "sun_edges", "ring1": "ring_edges"}, encoder_lines=256)
    assert rec.channels == ["a1", "a2"] and rec.n_samples == 200 and rec.sample_rate == pytest.approx(1000.0)
    assert rec.start_ns == 2 * 10**9
    assert sorted(rec.encoders) == ["ring1", "sun"]
    track = rec.encoders["sun"]
    assert (track.member, track.lines_per_rev, track.clock_hz) == ("sun", 256, None)
    np.testing.assert_allclose(track.times, sun, rtol=0, atol=1e-12)  # from the time column's start
    np.testing.assert_allclose(rec.encoders["ring1"].times, ring, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(rec.samples[:, 0], np.sin(np.arange(200)))
    # Without the option the same file is all signal, and its padding an error as ever.
    with pytest.raises(RecordingError, match="empty, NaN or infinite cells"):
        read_recording(path)


def test_csv_of_edge_times_alone(tmp_path):
    path = tmp_path / "edges.csv"
    path.write_text("sun\n0.001\n0.002\n0.0035\n")
    with pytest.raises(RecordingError, match="no signal column left.*hold encoder edge times.*read_encoders"):
        read_recording(path, encoders={"sun": "sun"}, encoder_lines=1, sample_rate=1000.0)
    tracks = read_encoders(path, encoders={"sun": "sun"}, encoder_lines=1)
    assert tracks["sun"].times.tolist() == [0.001, 0.002, 0.0035]
    headerless = tmp_path / "edges.txt"
    headerless.write_text("0.001\n0.002\n")
    assert read_encoders(headerless, encoders={"sun": "0"}, encoder_lines=2)["sun"].n_edges == 2
    wav = tmp_path / "x.wav"
    wav.write_bytes(b"RIFF....")
    with pytest.raises(RecordingError, match="holds no encoders planetvib reads"):
        read_encoders(wav, encoders={"sun": "0"}, encoder_lines=2)


@pytest.mark.parametrize(
    ("text", "kwargs", "error", "match"),
    [
        ("t,a,e\n0,1,0.5\n0.001,2,0.4\n", {}, RecordingError,
         r"column 'e' \(edge times of encoder 'sun'\) does not increase: line 3 holds 0.4 s after 0.5 s"),
        ("t,a,e\n0,1,0.5\n0.001,2,\n0.002,3,0.7\n", {}, RecordingError,
         r"column 'e' .* empty, NaN or infinite cell on line 3, before its last edge"),
        ("t,a,e\n0,1,x\n0.001,2,0.6\n", {}, RecordingError, r"line 2, column 'e': 'x' is not a number"),
        ("t,a,e\n0,1,0.5\n", {"encoders": {"sun": "f"}}, ConfigError,
         re.escape("encoders['sun']: got 'f', expected one of the columns of"),),
        ("t,a,e\n0,1,0.5\n", {"encoder_lines": None}, ConfigError,
         r"encoder_lines: got None, expected the lines per revolution.*pass encoder_lines=N with encoders="),
        ("t,a,e\n0,1,0.5\n", {"encoder_lines": 0}, ConfigError, r"encoder_lines: got 0"),
        ("t,a,e\n0,1,0.5\n", {"encoder_lines": 2.5}, ConfigError, r"encoder_lines: got 2.5"),
        ("t,a,e\n0,1,0.5\n", {"channels": {"x": "e"}}, ConfigError,
         r"channels\['x'\]: got 'e', expected a signal column, not 'e'"),
        ("t,a,e\n0,1,0.5\n", {"time_column": "e"}, ConfigError, r"time_column: got 'e'"),
        ("t,a,e\n0,1,0.5\n", {"encoders": {"sun": "e", "ring1": "e"}}, ConfigError, "a column of its own"),
    ],
)
def test_csv_edge_column_errors(tmp_path, text, kwargs, error, match):
    path = tmp_path / "bad.csv"
    path.write_text(text)
    options = {"encoders": {"sun": "e"}, "encoder_lines": 4, "sample_rate": 1000.0} | kwargs
    with pytest.raises(error, match=match):
        read_recording(path, **options)
