"""Chunk size (issue 18): a recording cut short loses at most 0.5 s of signal.

A reader keeps the complete chunks before a cut, so a cut loses the chunk it
falls in.  The writer bounds chunks in time (``chunk_s``, 0.25 s by default:
with the 0.1 s blocks of ``write_recording`` a chunk holds 0.2 s), whatever
the channels and encoders make of the bytes.  The recordings here are
synthetic and written with the writer directly (no simulation), shaped like
what a default ``planetvib simulate`` writes: 3 channels at 25.6 kHz, the
tachometer, and encoders ``ring1`` and ``sun`` of 1024 lines on an 80 MHz
clock.
"""
from __future__ import annotations

import warnings

import numpy as np
import pytest
from mcap.reader import make_reader

from planetvib.data import RecordingWriter, read_encoders, read_recording, write_recording
from planetvib.data import _mcap
from planetvib.encoders import EncoderTrack
from planetvib.errors import ConfigError

FS = 25600.0
#: the most signal a cut file may lose, s (issue 18)
MAX_LOST_S = 0.5


def _run(duration_s: float, n_channels: int = 3, encoders: bool = True, seed: int = 0):
    rng = np.random.default_rng(seed)
    n = int(round(duration_s * FS))
    x = (rng.standard_normal((n, n_channels)) * 40.0).astype(np.float32).astype(np.float64)
    tacho = (np.arange(n) % 1330 < 10).astype(float)
    tracks = {}
    if encoders:
        clock = 80e6
        for name, per_s in (("ring1", 19_720.0), ("sun", 22_700.0)):
            t = np.arange(int(duration_s * per_s)) / per_s + 1e-6
            tracks[name] = EncoderTrack(member=name, lines_per_rev=1024, times=np.rint(t * clock) / clock,
                                        clock_hz=clock, name=name)
    return x, tacho, tracks


def _write(path, duration_s=10.0, n_channels=3, encoders=True, **kwargs):
    x, tacho, tracks = _run(duration_s, n_channels, encoders)
    write_recording(path, samples=x, sample_rate=FS, channels=[f"ring2.c{k}" for k in range(n_channels)],
                    units=["m/s^2"] * n_channels, labels={"severity": "none"}, scenario_json='{"run": 1}',
                    tacho=tacho, encoders=tracks or None, **kwargs)
    return x, tracks


def _cut(path, fraction, tmp_path):
    data = path.read_bytes()
    cut = tmp_path / f"cut-{fraction:.4f}.mcap"
    cut.write_bytes(data[: int(fraction * len(data))])
    return cut


def _read_quiet(path):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return read_recording(path)


def _chunk_spans_s(path) -> list[float]:
    """Each chunk's span of log times, s (the first block's start to the last block's start)."""
    with open(path, "rb") as f:
        idx = make_reader(f).get_summary().chunk_indexes
    return [(c.message_end_time - c.message_start_time) / 1e9 for c in idx]


@pytest.fixture(scope="module")
def ten_s(tmp_path_factory):
    """A 10 s simulate-like recording written with the defaults, and its signal and tracks."""
    path = tmp_path_factory.mktemp("chunks") / "run.mcap"
    x, tracks = _write(path)
    return path, x, tracks


@pytest.mark.parametrize("encoders", [False, True])
def test_cut_at_60_percent_reads_back_at_least_5_5_s(ten_s, tmp_path, encoders):
    """The issue's case: 10 s of 3 channels and the tachometer, cut at 60 % of its bytes, gave
    5.2 s of its 6 s with 1 MiB chunks (5.6 s with the default simulate's two encoders)."""
    if encoders:
        path, x, _ = ten_s
    else:
        path = tmp_path / "no-encoders.mcap"
        x, _ = _write(path, encoders=False)
    rec = _read_quiet(_cut(path, 0.6, tmp_path))
    assert rec.truncated
    assert rec.duration >= 6.0 - MAX_LOST_S, rec.duration
    np.testing.assert_array_equal(rec.samples, x[: rec.n_samples])  # an exact prefix


@pytest.mark.parametrize("fraction", np.round(np.linspace(0.2, 0.95, 16), 4).tolist())
def test_a_cut_anywhere_loses_at_most_half_a_second(ten_s, tmp_path, fraction):
    """Wherever the cut falls, what reads back reaches to within 0.5 s of the signal whose bytes
    are before the cut (the bytes of a stretch are its signal, tacho and encoder blocks)."""
    path, x, tracks = ten_s
    cut = _cut(path, fraction, tmp_path)
    rec = _read_quiet(cut)
    # the end of the chunk the cut falls in (at least what the bytes before the cut held)
    with open(path, "rb") as f:
        chunks = make_reader(f).get_summary().chunk_indexes
    size = int(fraction * path.stat().st_size)
    written_s = max(c.message_end_time for c in chunks if c.chunk_start_offset < size) / 1e9 + 0.1
    assert rec.duration >= written_s - MAX_LOST_S, (fraction, rec.duration, written_s)
    np.testing.assert_array_equal(rec.samples, x[: rec.n_samples])
    # the encoders' edges are cut with the same chunks
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        enc = read_encoders(cut)
    for name, track in tracks.items():
        got = enc[name].times
        np.testing.assert_array_equal(got, track.times[: len(got)])
        assert got[-1] >= rec.duration - MAX_LOST_S, (name, got[-1], rec.duration)


@pytest.mark.parametrize("n_channels, encoders", [(1, False), (12, False), (64, False), (12, True)])
def test_more_channels_also_lose_at_most_half_a_second(tmp_path, n_channels, encoders):
    path = tmp_path / "run.mcap"
    x, _ = _write(path, duration_s=10.0 if n_channels < 64 else 8.0, n_channels=n_channels, encoders=encoders)
    duration = len(x) / FS
    rec = _read_quiet(_cut(path, 0.6, tmp_path))
    assert rec.truncated and rec.duration >= 0.6 * duration - MAX_LOST_S, (rec.duration, duration)
    np.testing.assert_array_equal(rec.samples, x[: rec.n_samples])


def test_chunks_hold_at_most_chunk_s_of_signal(ten_s):
    """0.1 s blocks, chunk_s 0.25: two blocks per chunk (a chunk's log times span the starts of its blocks)."""
    path, _, _ = ten_s
    spans = _chunk_spans_s(path)
    assert len(spans) == 50, len(spans)
    assert max(spans) <= _mcap.DEFAULT_CHUNK_S - 0.1 + 1e-9, max(spans)


def test_a_block_longer_than_chunk_s_gets_a_chunk_of_its_own(tmp_path):
    path = tmp_path / "long.mcap"
    x, _ = _write(path, duration_s=2.0, encoders=False, block_size=int(0.4 * FS))
    spans = _chunk_spans_s(path)
    assert len(spans) == 5 and max(spans) == 0.0, spans  # one 0.4 s signal block (and its tacho) each
    np.testing.assert_array_equal(read_recording(path).samples, x)


def test_the_streaming_writer_bounds_chunks_by_time_too(tmp_path):
    """Blocks of varying length through RecordingWriter: no chunk holds more than chunk_s of signal."""
    rng = np.random.default_rng(5)
    path = tmp_path / "stream.mcap"
    lengths = rng.integers(100, 3000, 60)
    x = rng.standard_normal((int(lengths.sum()), 2)).astype(np.float32)
    with RecordingWriter(path, sample_rate=FS, channels=["a", "b"], units=["g", "g"], labels={}, chunk_s=0.1) as w:
        at = 0
        for n in lengths:
            w.write_block(x[at: at + n], _mcap._offset_ns(at, FS))
            at += n
    starts = np.concatenate(([0], np.cumsum(lengths)))
    with open(path, "rb") as f:
        idx = make_reader(f).get_summary().chunk_indexes
    for c in idx:
        first = int(np.searchsorted(starts, c.message_start_time * FS / 1e9 - 0.5))
        last = int(np.searchsorted(starts, c.message_end_time * FS / 1e9 - 0.5))
        held_s = (starts[last + 1] - starts[first]) / FS
        assert held_s <= 0.1 + 0.5 / FS or last == first, (held_s, first, last)
    np.testing.assert_array_equal(read_recording(path).samples, x)


def test_without_writer_flush_chunks_are_bounded_by_the_signal_bytes(tmp_path, monkeypatch):
    """An mcap library without Writer.flush (before 1.6): the chunk is bounded in bytes, by
    chunk_s of the signal alone, so the tachometer and encoders only make it shorter."""
    monkeypatch.setattr(_mcap, "_CAN_CLOSE_CHUNK", False)
    path = tmp_path / "old-mcap.mcap"
    x, _ = _write(path, duration_s=4.0)
    spans = _chunk_spans_s(path)
    assert len(spans) > 16 and max(spans) <= _mcap.DEFAULT_CHUNK_S, (len(spans), max(spans))
    np.testing.assert_array_equal(read_recording(path).samples, x)
    rec = _read_quiet(_cut(path, 0.6, tmp_path))
    assert rec.duration >= 0.6 * 4.0 - MAX_LOST_S


def test_recordings_with_the_old_1_mib_chunks_still_read(tmp_path):
    """chunk_s=None writes what planetvib wrote before (chunks of 1 MiB, 1.4 s of this run):
    read whole, and cut."""
    path = tmp_path / "old.mcap"
    x, tracks = _write(path, duration_s=6.0, chunk_s=None)
    spans = _chunk_spans_s(path)
    assert 1.0 < max(spans) < 2.0 and len(spans) <= 6, spans
    rec = read_recording(path)
    assert not rec.truncated
    np.testing.assert_array_equal(rec.samples, x)
    enc = read_encoders(path)
    for name, track in tracks.items():
        np.testing.assert_array_equal(enc[name].times, track.times)
    cut = _read_quiet(_cut(path, 0.6, tmp_path))
    assert cut.truncated and 0 < cut.n_samples < len(x)
    np.testing.assert_array_equal(cut.samples, x[: cut.n_samples])


@pytest.mark.parametrize("bad", [0, -0.1, float("nan"), float("inf"), "0.25", True, [0.25]])
def test_chunk_s_must_be_a_positive_number_of_seconds(tmp_path, bad):
    with pytest.raises(ConfigError, match=r"^chunk_s: got .*expected a finite number of seconds > 0, or None"):
        RecordingWriter(tmp_path / "x.mcap", sample_rate=FS, channels=["a"], units=["g"], labels={}, chunk_s=bad)
