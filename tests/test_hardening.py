"""Hardening (issue 8, item 1): no input crashes a reader or the feature stage.

Every reader gets random bytes under its suffix (and behind its magic), and a
valid file mutated (truncated, bytes flipped, bytes inserted, a range
deleted): each read gives a well-formed :class:`Recording` or one
:class:`~planetvib.errors.PlanetvibError`, never another exception or a hang.
A truncated planetvib MCAP file gives an exact prefix marked ``truncated``, or
a ``RecordingError``.  The feature stage gets random finite signals, NaN/Inf,
constant signals, windows shorter than a revolution and sample rates below
twice the mesh frequency, and must do what ``features/FEATURES.md`` says
("Errors and undefined values").

How many inputs each property tried is counted in ``TRIED`` and printed by
the last test (run with ``-s`` to see it).  ``PLANETVIB_FUZZ_EXAMPLES`` sets
the examples of each reader property (default 150) and scales those of the
feature properties alike; ``docs/testing.md`` gives the deep run's command.
"""
from __future__ import annotations

import collections
import gzip
import importlib.util
import io
import os
import re
import signal
import warnings
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import scipy.io
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.io import wavfile

from planetvib.data import IMU_SCHEMA_NAME, IMU_SCHEMA_TEXT, Recording, read_recording, write_recording
from planetvib.errors import ConfigError, PlanetvibError, RecordingError
from planetvib.features import Kinematics, extract_features

FS = 1000.0
#: seconds one read may take before it counts as a hang
HANG_S = 20
#: inputs tried, per property
TRIED: collections.Counter = collections.Counter()
#: of those, how many gave a result ("ok") and how many a PlanetvibError ("error")
OUTCOME: collections.Counter = collections.Counter()

#: examples per reader property (the deep run of docs/testing.md sets it; default 150)
EXAMPLES = int(os.environ.get("PLANETVIB_FUZZ_EXAMPLES", "150"))
FUZZ = settings(max_examples=EXAMPLES, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])


def _scaled(default: int) -> int:
    """Examples of a feature property: its default, scaled as PLANETVIB_FUZZ_EXAMPLES is from 150."""
    return max(1, round(default * EXAMPLES / 150))

# the options each format needs to get past its option checks and into its parser
OPTIONS = {
    ".mcap": {},
    ".zstd.mcap": {},
    ".imu.mcap": {},
    ".csv": {"sample_rate": FS},
    ".csv.gz": {"sample_rate": FS},
    ".t.csv": {},  # a time column gives the rate
    ".wav": {},
    ".f32.wav": {},
    ".mat": {},
    ".v4.mat": {"sample_rate": FS},
    ".z.mat": {"variable": "s.x"},  # compressed, with a struct
    ".npy": {"sample_rate": FS},
}
MAGIC = {
    ".mcap": b"\x89MCAP0\r\n",
    ".zstd.mcap": b"\x89MCAP0\r\n",
    ".imu.mcap": b"\x89MCAP0\r\n",
    ".csv": b"",
    ".csv.gz": b"\x1f\x8b",
    ".t.csv": b"t,",
    ".wav": b"RIFF",
    ".f32.wav": b"RIFF",
    ".mat": b"MATLAB 5.0 MAT-file",
    ".v4.mat": b"",
    ".z.mat": b"MATLAB 5.0 MAT-file",
    ".npy": b"\x93NUMPY",
}


class _Hang(BaseException):
    """Raised by the alarm: BaseException so that no reader's except clause swallows it."""


def _on_alarm(signum, frame):
    raise _Hang()


def _read(path, kind: str, **options):
    """read_recording(path): a Recording or None (a PlanetvibError); any other outcome fails the test."""
    TRIED[kind] += 1
    old = signal.signal(signal.SIGALRM, _on_alarm)
    signal.alarm(HANG_S)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            rec = read_recording(path, **options)
    except PlanetvibError as exc:
        assert str(path) in str(exc) or isinstance(exc, ConfigError), f"error does not name the file: {exc}"
        OUTCOME[kind, "error"] += 1
        return None
    except _Hang:
        pytest.fail(f"{kind}: read_recording hung for more than {HANG_S} s on {path}")
    except Exception as exc:  # noqa: BLE001 - the point of the test
        pytest.fail(f"{kind}: read_recording raised {type(exc).__module__}.{type(exc).__name__}: {exc}")
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)
    assert isinstance(rec, Recording)
    assert rec.samples.dtype == np.float64 and rec.samples.ndim == 2, (rec.samples.dtype, rec.samples.shape)
    assert rec.samples.shape[0] >= 0 and rec.samples.shape[1] == len(rec.channels) == len(rec.units)
    assert np.isfinite(rec.sample_rate) and rec.sample_rate > 0
    OUTCOME[kind, "ok"] += 1
    return rec


# --- valid files ------------------------------------------------------------------------


def _signal(n: int = 600, c: int = 2) -> np.ndarray:
    t = np.arange(n) / FS
    return np.column_stack([np.sin(2 * np.pi * (37.0 + 11 * k) * t) * (k + 1) for k in range(c)])


def _imu_bytes() -> bytes:
    from mcap_ros2.writer import Writer as Ros2Writer

    x = _signal(200)
    f = io.BytesIO()
    writer = Ros2Writer(f, chunk_size=2048)
    schema = writer.register_msgdef(IMU_SCHEMA_NAME, IMU_SCHEMA_TEXT)
    for i in range(len(x)):
        stamp = 10**9 + i * 10**6
        sec, nanosec = divmod(stamp, 10**9)
        writer.write_message("/imu", schema, {
            "header": {"stamp": {"sec": sec, "nanosec": nanosec}, "frame_id": "imu_link"},
            "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0},
            "orientation_covariance": [0.0] * 9,
            "angular_velocity": {"x": 0.0, "y": 0.0, "z": 0.1},
            "angular_velocity_covariance": [0.0] * 9,
            "linear_acceleration": {"x": float(x[i, 0]), "y": float(x[i, 1]), "z": 9.81},
            "linear_acceleration_covariance": [0.0] * 9,
        }, log_time=stamp)
    writer.finish()
    return f.getvalue()


class _Files(dict):
    """{suffix: bytes}, with a short repr for hypothesis's falsifying examples."""

    def __repr__(self) -> str:
        return f"<valid files {sorted(self)}>"


@pytest.fixture(scope="module")
def valid(tmp_path_factory):
    """{suffix: bytes of a valid file}, each one read back once to be sure it is valid."""
    d = tmp_path_factory.mktemp("valid")
    x = _signal()
    out = _Files()
    write_recording(d / "run.mcap", samples=x, sample_rate=FS, channels=["a", "b"], units=["m/s^2"] * 2,
                    labels={"seed": 1}, tacho=(np.arange(len(x)) % 100 == 0).astype(float),
                    block_size=64, chunk_size=1024, compression="none")
    out[".mcap"] = (d / "run.mcap").read_bytes()
    write_recording(d / "run.zstd.mcap", samples=x, sample_rate=FS, channels=["a", "b"], units=["m/s^2"] * 2,
                    labels={"seed": 1}, block_size=64, chunk_size=1024, compression="zstd")
    out[".zstd.mcap"] = (d / "run.zstd.mcap").read_bytes()
    out[".imu.mcap"] = _imu_bytes()
    buf = io.StringIO()
    pd.DataFrame(x, columns=["a", "b"]).iloc[:200].to_csv(buf, index=False)
    out[".csv"] = buf.getvalue().encode()
    out[".csv.gz"] = gzip.compress(out[".csv"], mtime=0)
    buf = io.StringIO()
    timed = pd.DataFrame(x[:200], columns=["a", "b"])
    timed.insert(0, "t", np.arange(200) / FS)
    timed.to_csv(buf, index=False)
    out[".t.csv"] = buf.getvalue().encode()
    wbuf = io.BytesIO()
    wavfile.write(wbuf, int(FS), (x * 8000).astype(np.int16))
    out[".wav"] = wbuf.getvalue()
    wbuf = io.BytesIO()
    wavfile.write(wbuf, int(FS), x.astype(np.float32))
    out[".f32.wav"] = wbuf.getvalue()
    mbuf = io.BytesIO()
    scipy.io.savemat(mbuf, {"x": x[:200], "fs": FS})
    out[".mat"] = mbuf.getvalue()
    mbuf = io.BytesIO()
    scipy.io.savemat(mbuf, {"x": x[:200]}, format="4")
    out[".v4.mat"] = mbuf.getvalue()
    mbuf = io.BytesIO()
    scipy.io.savemat(mbuf, {"s": {"x": x[:200], "fs": FS, "note": "run 1"}, "cell": np.array([1, "a"], dtype=object)},
                     do_compression=True)
    out[".z.mat"] = mbuf.getvalue()
    nbuf = io.BytesIO()
    np.save(nbuf, x[:200])
    out[".npy"] = nbuf.getvalue()
    for suffix, data in out.items():
        (d / f"ok{suffix}").write_bytes(data)
        rec = read_recording(d / f"ok{suffix}", **OPTIONS[suffix])
        assert rec.n_samples > 0, suffix
    return out


SUFFIXES = list(OPTIONS)


_mspec = importlib.util.spec_from_file_location("mutations", Path(__file__).with_name("mutations.py"))
mutations = importlib.util.module_from_spec(_mspec)
_mspec.loader.exec_module(mutations)
MUTATIONS, _mutate = mutations.MUTATIONS, mutations._mutate


# --- (a) random bytes -------------------------------------------------------------------


@pytest.mark.parametrize("suffix", SUFFIXES)
@FUZZ
@given(data=st.binary(max_size=4096), behind_magic=st.booleans())
def test_random_bytes_never_crash(tmp_path, suffix, data, behind_magic):
    """Random bytes under the suffix, and behind the format's magic (so its own parser sees them)."""
    path = tmp_path / f"random{suffix}"
    path.write_bytes((MAGIC[suffix] if behind_magic else b"") + data)
    _read(path, f"random{suffix}", **OPTIONS[suffix])


# --- (b) valid files mutated ----------------------------------------------------------------


@pytest.mark.parametrize("suffix", SUFFIXES)
@FUZZ
@given(plan=MUTATIONS)
def test_mutated_files_never_crash(valid, tmp_path, suffix, plan):
    path = tmp_path / f"mutated{suffix}"
    path.write_bytes(_mutate(valid[suffix], plan))
    _read(path, f"mutated{suffix}", **OPTIONS[suffix])


@FUZZ
@given(data=st.data())
def test_truncated_mcap_is_an_exact_prefix_or_an_error(valid, tmp_path, data):
    """A planetvib MCAP file cut anywhere: the complete blocks before the cut, marked
    ``truncated``, or one RecordingError (cut before the first complete block)."""
    full_bytes = valid[".mcap"]
    whole = tmp_path / "whole.mcap"
    whole.write_bytes(full_bytes)
    full = read_recording(whole)
    cut = data.draw(st.integers(0, len(full_bytes) - 1), label="cut")
    path = tmp_path / "cut.mcap"
    path.write_bytes(full_bytes[:cut])
    TRIED["truncated.mcap"] += 1
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            rec = read_recording(path)
    except RecordingError as exc:
        assert str(path) in str(exc)
        return
    except Exception as exc:  # noqa: BLE001
        pytest.fail(f"cut at {cut}: {type(exc).__module__}.{type(exc).__name__}: {exc}")
    assert rec.truncated, f"cut at byte {cut} of {len(full_bytes)} but not marked truncated"
    assert 0 < rec.n_samples <= full.n_samples
    np.testing.assert_array_equal(rec.samples, full.samples[: rec.n_samples])
    assert rec.channels == full.channels and rec.sample_rate == full.sample_rate


def test_whole_mcap_is_not_truncated(valid, tmp_path):
    path = tmp_path / "whole.mcap"
    path.write_bytes(valid[".mcap"])
    rec = read_recording(path)
    assert not rec.truncated
    np.testing.assert_array_equal(rec.samples, _signal().astype(np.float32))


# --- the crashes these properties found, as fixed examples ---------------------------------


@pytest.mark.parametrize("flips", [
    [(2787, 180), (12846, 165), (7376, 13)],  # was MemoryError (zstandard's declared output size)
    [(15483, 75), (14468, 148), (10700, 5), (13666, 102), (1558, 243), (4463, 187)],  # was OverflowError (io)
    [(11358, 93), (8308, 47), (8279, 28), (1946, 151)],  # was OverflowError (zstandard)
])
def test_imu_mcap_flips_that_crashed(valid, tmp_path, flips):
    """Byte flips (offset, xor mask) of the Imu MCAP file that crashed the reader before the fix."""
    data = bytearray(valid[".imu.mcap"])
    assert len(data) == 18193  # the flips were found on this very file
    for at, mask in flips:
        data[at] ^= mask
    path = tmp_path / "flipped.mcap"
    path.write_bytes(bytes(data))
    _read(path, "regression.mcap")


def _mat5(x) -> bytearray:
    buf = io.BytesIO()
    scipy.io.savemat(buf, {"x": x})
    return bytearray(buf.getvalue())


def test_mat_element_of_an_unknown_data_type(tmp_path):
    """Was a segmentation fault in scipy.io.loadmat: a matrix's data element of type 128."""
    data = _mat5(_signal(50))
    # the matrix at 128: its tag, then flags (16 bytes), dims (16), name "x" (8), then the data tag
    assert int.from_bytes(data[176:180], "little") == 9  # miDOUBLE
    data[176:180] = (128).to_bytes(4, "little")
    path = tmp_path / "type128.mat"
    path.write_bytes(bytes(data))
    with pytest.raises(RecordingError, match=r"type128\.mat: .*data type 128, which is not a MAT v5 type"):
        read_recording(path, sample_rate=FS)


def test_mat_complex_flag_without_an_imaginary_part(tmp_path):
    """Was a segmentation fault in scipy.io.loadmat: the complex flag set on a real array."""
    data = _mat5(_signal(50))
    data[145] |= 0x08  # array flags: class mxDOUBLE, flags byte
    path = tmp_path / "complex.mat"
    path.write_bytes(bytes(data))
    with pytest.raises(RecordingError, match=r"complex\.mat: .*class 6, complex\) has 1 data elements, not the 2"):
        read_recording(path, sample_rate=FS)


def test_mat_v4_header_declaring_more_than_the_file(valid, tmp_path):
    """Was a MemoryError: a v4 header whose name length is 1.3 GB."""
    path = tmp_path / "cut.mat"
    path.write_bytes(valid[".v4.mat"][23:])
    with pytest.raises(RecordingError, match=r"cut\.mat: is not a readable MATLAB \(v4\) MAT-file: .*declares"):
        read_recording(path, sample_rate=FS)


# --- features -----------------------------------------------------------------------------


def _recording(x: np.ndarray, fs: float, tacho=None) -> Recording:
    x = np.asarray(x, dtype=np.float64)
    if x.ndim == 1:
        x = x[:, None]
    names = [f"ch{k}" for k in range(x.shape[1])]
    return Recording(path="mem.npy", sample_rate=fs, channels=names, units=["m/s^2"] * len(names), samples=x,
                     tacho=None if tacho is None else tacho[0], tacho_rate=None if tacho is None else tacho[1])


def _features(rec, kind: str, **kwargs):
    """extract_features: a DataFrame or None (a PlanetvibError); any other outcome fails the test."""
    TRIED[kind] += 1
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            df = extract_features(rec, **kwargs)
    except PlanetvibError as exc:
        OUTCOME[kind, "error"] += 1
        if os.environ.get("PLANETVIB_FUZZ_SHOW"):
            print("  ", type(exc).__name__, str(exc)[:150])
        return None
    except Exception as exc:  # noqa: BLE001
        pytest.fail(f"extract_features raised {type(exc).__module__}.{type(exc).__name__}: {exc} "
                    f"({rec!r}, {kwargs})")
    OUTCOME[kind, "ok"] += 1
    return df


@st.composite
def _kinematics(draw, fs: float):
    carrier = draw(st.floats(0.5, 20.0))
    # mostly below the Nyquist frequency, sometimes above it
    order = draw(st.floats(3.0, min(60.0, max(3.0, 0.6 * fs / carrier))))
    planets = draw(st.lists(st.floats(0.3, 8.0), max_size=2))
    return Kinematics.from_values(mesh_hz=carrier * order, carrier_hz=carrier,
                                  planet_hz=tuple(p * carrier for p in planets))


@settings(max_examples=_scaled(150), deadline=None)
@given(data=st.data())
def test_random_finite_signals_give_features_or_an_error(data):
    fs = data.draw(st.floats(200.0, 20_000.0), label="fs")
    kin = data.draw(_kinematics(fs), label="kinematics")
    # lengths in carrier revolutions, so that most inputs hold some windows
    revs_in_file = data.draw(st.one_of(st.floats(0.0, 1.5), st.floats(1.5, 12.0)), label="revolutions in the file")
    n = min(int(revs_in_file * fs / kin.carrier_hz), 30_000)
    c = data.draw(st.integers(1, 2), label="channels")
    seed = data.draw(st.integers(0, 2**32 - 1), label="seed")
    # 1e30, 1e300: finite float64 that a float32 copy cannot hold
    scale = data.draw(st.sampled_from([1e-30, 1e-12, 1e-3, 1.0, 1e6, 1e30, 1e300]), label="scale")
    rng = np.random.default_rng(seed)
    x = rng.standard_normal((n, c)) * scale
    tacho = None
    tacho_kind = data.draw(st.sampled_from(["none", "pulses", "constant", "noise"]), label="tacho")
    if tacho_kind != "none":
        t_rate = data.draw(st.sampled_from([fs, fs / 2, 2 * fs]), label="tacho_rate")
        m = data.draw(st.integers(0, 2 * n + 10), label="tacho_len")
        if tacho_kind == "pulses":
            period = data.draw(st.integers(1, 2000), label="pulse_period")
            tacho = ((np.arange(m) % period) == 0).astype(float), t_rate
        elif tacho_kind == "constant":
            tacho = np.full(m, data.draw(st.sampled_from([0.0, 1.0, 5.0]))), t_rate
        else:
            tacho = rng.standard_normal(m), t_rate
    how = data.draw(st.sampled_from(["revs", "seconds", "none"]), label="windows")
    if how == "revs":
        kwargs = {"kinematics": kin, "window_revs": data.draw(st.integers(1, 4))}
    elif how == "seconds":
        kwargs = {"kinematics": kin, "window_s": data.draw(st.floats(0.5, 6.0)) / kin.carrier_hz}
    else:
        # a fraction of the file (a little more, sometimes: one window too long)
        kwargs = {"window_s": data.draw(st.floats(0.05, 1.2)) * max(n, 10) / fs}
    df = _features(_recording(x, fs, tacho), "features.random", **kwargs)
    if df is not None:
        assert len(df) >= 1 and list(df["window"]) == list(range(len(df)))
        assert all(col in df.columns for col in df.attrs["features"])


@settings(max_examples=_scaled(40), deadline=None)
@given(n=st.integers(2000, 6000), where=st.data(), bad=st.sampled_from([np.nan, np.inf, -np.inf]),
       channel=st.integers(0, 1))
def test_nan_or_inf_is_an_error_naming_the_position(n, where, bad, channel):
    """FEATURES.md: NaN or Inf in a selected channel is a RecordingError naming the channel,
    the count and the first sample."""
    TRIED["features.nonfinite"] += 1
    i = where.draw(st.integers(0, n - 1), label="position")
    x = _signal(n)
    x[i, channel] = bad
    kin = Kinematics.from_values(mesh_hz=100.0, carrier_hz=5.0)
    with pytest.raises(RecordingError, match=rf"ch{channel}: 1 NaN/Inf samples, the first at sample {i} "):
        extract_features(_recording(x, FS), kinematics=kin, window_revs=1)


# constants: 0, and magnitudes a float32 copy keeps (below ~1e-38 it flushes them to 0)
CONSTANTS = st.one_of(st.just(0.0), st.builds(lambda m, sign: sign * m, st.floats(1e-30, 1e6),
                                              st.sampled_from([-1.0, 1.0])))


@settings(max_examples=_scaled(30), deadline=None)
@given(value=CONSTANTS)
def test_constant_signal_has_the_documented_nan_features(value):
    """FEATURES.md: a constant window has NaN skewness and kurtosis (and, see Precision, NaN
    FM4, M6A, M8A, NA4); an all-zero window also NaN crest, shape, impulse, clearance.  The
    rest is finite.  (env.kurtosis: see the test below.)"""
    TRIED["features.constant"] += 1
    rec = _recording(np.full((4000, 1), value), FS)
    kin = Kinematics.from_values(mesh_hz=100.0, carrier_hz=5.0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        df = extract_features(rec, kinematics=kin, window_revs=2)
    nan = ["skewness", "kurtosis", "fm4", "m6a", "m8a", "na4"]
    if value == 0.0:
        nan += ["crest", "shape", "impulse", "clearance"]
    for name in nan:
        assert df[f"ch0.{name}"].isna().all(), (value, name, df[f"ch0.{name}"].tolist())
    for name in ("mean", "rms", "std", "peak", "p2p"):
        assert np.isfinite(df[f"ch0.{name}"]).all(), (value, name)
    np.testing.assert_allclose(df["ch0.mean"], value, rtol=1e-6)
    np.testing.assert_allclose(df["ch0.p2p"], 0.0, atol=1e-6 * max(1.0, abs(value)))
    if value != 0.0:
        np.testing.assert_allclose(df["ch0.crest"], 1.0, rtol=1e-6)


@pytest.mark.parametrize("value", [3.0, -7.5, 1e3])
def test_constant_signal_env_kurtosis_is_nan(value):
    rec = _recording(np.full((4000, 1), value), FS)
    df = _quiet(extract_features, rec, kinematics=Kinematics.from_values(mesh_hz=100.0, carrier_hz=5.0),
                window_revs=2)
    assert df["ch0.env.kurtosis"].isna().all(), df["ch0.env.kurtosis"].tolist()


@settings(max_examples=_scaled(30), deadline=None)
@given(revs=st.one_of(st.floats(-5.0, 0.999), st.floats(1.01, 3.99).filter(lambda r: r != round(r)),
                      st.just(float("nan")), st.just(float("inf"))),
       carrier=st.floats(1.0, 20.0))
def test_window_shorter_than_a_revolution_is_a_config_error(revs, carrier):
    """FEATURES.md: window_revs < 1 or not whole, or window_s < 1 / carrier_hz: ConfigError."""
    TRIED["features.short_window"] += 1
    kin = Kinematics.from_values(mesh_hz=10.0 * carrier, carrier_hz=carrier)
    rec = _recording(_signal(4000), FS)
    with pytest.raises(ConfigError, match="window_revs.*carrier revolutions >= 1"):
        extract_features(rec, kinematics=kin, window_revs=revs)
    with pytest.raises(ConfigError, match="window_s.*at least one carrier revolution"):
        extract_features(rec, kinematics=kin, window_s=0.99 / carrier)


@settings(max_examples=_scaled(30), deadline=None)
@given(carrier=st.floats(1.0, 20.0), fraction=st.floats(0.01, 0.99))
def test_recording_shorter_than_one_revolution_is_a_recording_error(carrier, fraction):
    """FEATURES.md: a recording shorter than one window is a RecordingError (the window,
    here one revolution, is itself valid)."""
    TRIED["features.short_recording"] += 1
    kin = Kinematics.from_values(mesh_hz=10.0 * carrier, carrier_hz=carrier)
    n = max(int(fraction * FS / carrier), 4)
    with pytest.raises(RecordingError, match="mem.npy: "):
        _quiet(extract_features, _recording(_signal(n), FS), kinematics=kin, window_revs=1)


@pytest.mark.parametrize("n", [1, 3])
def test_recording_of_under_4_samples_is_a_recording_error(n):
    kin = Kinematics.from_values(mesh_hz=50.0, carrier_hz=5.0)
    with pytest.raises(RecordingError, match="mem.npy: "):
        _quiet(extract_features, _recording(_signal(n), FS), kinematics=kin, window_revs=1)


@settings(max_examples=_scaled(30), deadline=None)
@given(mesh=st.floats(10.0, 5000.0), below=st.floats(0.05, 0.999))
def test_rate_below_twice_the_mesh_frequency_is_a_recording_error(mesh, below):
    """FEATURES.md: a sample rate below twice the mesh frequency is a RecordingError giving both."""
    TRIED["features.low_rate"] += 1
    fs = 2.0 * mesh * below
    kin = Kinematics.from_values(mesh_hz=mesh, carrier_hz=mesh / 20.0)
    rec = _recording(np.random.default_rng(0).standard_normal((4096, 1)), fs)
    with pytest.raises(RecordingError, match=rf"sample rate {re.escape(f'{fs:g}')} Hz is below twice the mesh "
                                             rf"frequency \({re.escape(f'{mesh:g}')} Hz"):
        extract_features(rec, kinematics=kin)


def _quiet(fn, *args, **kwargs):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return fn(*args, **kwargs)


def test_zz_summary():
    """Print how many inputs each property tried (pytest -s shows it)."""
    print("\ninputs tried per property (of which a result / a PlanetvibError):")
    for kind in sorted(TRIED):
        split = ""
        if (kind, "ok") in OUTCOME or (kind, "error") in OUTCOME:
            split = f"  ({OUTCOME[kind, 'ok']} / {OUTCOME[kind, 'error']})"
        print(f"  {kind:28s} {TRIED[kind]:6d}{split}")
    print(f"  {'total':28s} {sum(TRIED.values())}")
    assert sum(TRIED.values()) > 0
