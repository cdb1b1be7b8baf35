"""Deep fuzzing (issue 18): the readers, the feature extraction and the model loader.

Properties beyond those of ``test_hardening.py``:

* readers: a planetvib MCAP file *with shaft encoders* (what a default
  ``planetvib simulate`` writes: signal, tachometer, two encoders), mutated,
  through ``read_recording``, ``read_encoders`` and ``read_labels``; the same
  file damaged *inside its chunks* only, which must give an exact prefix of
  the signal and of every encoder (the chunk CRC stops the recovery there)
  or one ``RecordingError``;
* features: that file mutated, read and passed to ``extract_features`` with
  its labels' kinematics and its encoders; and random options
  (channels, sidebands, harmonics, bands, samples per revolution, windows,
  kinematic labels) on a valid recording: a table or one ``PlanetvibError``;
* model loader: a small model file (``TrainedModel.save``) truncated or with
  bytes flipped, inserted or deleted, its archive's ``schema.json`` garbled
  (types renamed, among them ``os.system``, ``builtins.eval`` and a sentinel
  module whose import or construction would leave a mark), its arrays
  garbled, or its card garbled, the card's checksum updated as an attacker
  would: ``TrainedModel.from_file`` gives a model or one ``ModelError`` that
  names the file, never another exception, and never imports or constructs
  the sentinel.  A model that loads must also predict, or fail with a
  ``PlanetvibError``.

Examples per property: ``PLANETVIB_FUZZ_EXAMPLES`` (default 20 here, so the
default suite stays fast); the deep run of ``docs/testing.md`` sets it for
this file and ``test_hardening.py`` together.  Every input tried is counted in
``TRIED`` and printed by the last test (``-s``), with the outcomes.
"""
from __future__ import annotations

import collections
import importlib.util
import io
import json
import os
import signal
import struct
import sys
import traceback
import warnings
import zipfile
import zlib
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from mcap.reader import make_reader

from planetvib.data import Recording, read_encoders, read_labels, read_recording, write_recording
from planetvib.encoders import EncoderTrack
from planetvib.errors import ConfigError, ModelError, PlanetvibError, RecordingError
from planetvib.features import extract_features

EXAMPLES = int(os.environ.get("PLANETVIB_FUZZ_EXAMPLES", "20"))
FUZZ = settings(max_examples=EXAMPLES, deadline=None, suppress_health_check=list(HealthCheck))
#: seconds one call may take before it counts as a hang
HANG_S = 60
TRIED: collections.Counter = collections.Counter()
OUTCOME: collections.Counter = collections.Counter()

#: Bugs these properties found in files this test does not own, reported (docs/testing.md) and
#: not yet fixed: {name: (file, function, source line or "", exception types)}.  An input that
#: hits one is counted under "known bug" instead of failing the property (any other exception
#: still fails it), and each has a strict xfail test below that starts failing once it is
#: fixed: then remove the entry and its xfail mark.
KNOWN_BUGS = {
}
#: found by the model properties, checked in _load (not an exception of the wrong type)
KNOWN_HITS: collections.Counter = collections.Counter()


def _known_bug(exc: BaseException) -> str | None:
    frames = traceback.extract_tb(exc.__traceback__)
    for name, (file, function, line, types) in KNOWN_BUGS.items():
        if isinstance(exc, types) and any(f.filename.endswith(file) and f.name == function and line in (f.line or "")
                                          for f in frames):
            return name
    return None

FS = 2560.0
DURATION_S = 1.2
# the kinematics a run stores in its labels (Kinematics.from_labels): mesh, carrier, a planet set
KIN_LABELS = {"mesh_hz": 213.3, "carrier_hz": 3.37, "planet_1_hz": 9.1, "speed_rad_s": 121.0,
              "eccentricity_um": 40.0, "severity": "moderate", "seed": 3}


class _Hang(BaseException):
    """Raised by the alarm: BaseException so that no except clause under test swallows it."""


def _on_alarm(signum, frame):
    raise _Hang()


class _Alarm:
    def __init__(self, what: str):
        self.what = what

    def __enter__(self):
        self.old = signal.signal(signal.SIGALRM, _on_alarm)
        signal.alarm(HANG_S)
        return self

    def __exit__(self, exc_type, exc, tb):
        signal.alarm(0)
        signal.signal(signal.SIGALRM, self.old)
        if exc_type is _Hang:
            pytest.fail(f"{self.what}: hung for more than {HANG_S} s")
        return False


def _outcome(kind: str, fn, *args, expect=PlanetvibError, known=None, **kwargs):
    """fn(*args): its result, or the ``expect`` error it raised; any other exception fails the
    test, unless it is a known bug (KNOWN_BUGS, or ``known``: the name of a bug that any other
    exception here is), returned too."""
    TRIED[kind] += 1
    with _Alarm(kind):
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                out = fn(*args, **kwargs)
        except expect as exc:
            OUTCOME[kind, "error"] += 1
            return exc
        except PlanetvibError as exc:
            pytest.fail(f"{kind}: {type(exc).__name__} where a {expect.__name__} was expected: {exc}")
        except Exception as exc:  # noqa: BLE001 - the point of the test
            bug = _known_bug(exc) or known
            if bug is None:
                pytest.fail(f"{kind}: {type(exc).__module__}.{type(exc).__name__}: {exc}")
            KNOWN_HITS[bug] += 1
            OUTCOME[kind, "known bug"] += 1
            return exc
    OUTCOME[kind, "ok"] += 1
    return out


# --- mutations (as in test_hardening.py: a small plan hypothesis can report) -------------------


_mspec = importlib.util.spec_from_file_location("mutations", Path(__file__).with_name("mutations.py"))
mutations = importlib.util.module_from_spec(_mspec)
_mspec.loader.exec_module(mutations)
MUTATIONS, _mutate = mutations.MUTATIONS, mutations._mutate


# --- readers ---------------------------------------------------------------------------------


class _Run(dict):
    def __repr__(self) -> str:
        return "<the encoder recording>"


def _encoder_tracks(duration_s: float) -> dict[str, EncoderTrack]:
    clock = 80e6
    tracks = {}
    for name, member, per_s in (("ring1", "ring1", 690.0), ("sun", "sun", 1015.0)):
        t = np.arange(int(duration_s * per_s)) / per_s
        t = t * (1.0 + 2e-3 * np.sin(2 * np.pi * 3.37 * t)) + 1e-5
        tracks[name] = EncoderTrack(member=member, lines_per_rev=64, times=np.rint(t * clock) / clock,
                                    clock_hz=clock, name=name)
    return tracks


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    """A planetvib MCAP file shaped like a simulate run (3 channels, tacho, 2 encoders, kinematic
    labels), its bytes, what it holds and where its chunks' bytes lie."""
    d = tmp_path_factory.mktemp("deep")
    n = int(DURATION_S * FS)
    t = np.arange(n) / FS
    rng = np.random.default_rng(11)
    x = np.column_stack([np.sin(2 * np.pi * 213.3 * t) * (1 + 0.3 * np.sin(2 * np.pi * 3.37 * t)),
                         rng.standard_normal(n), np.cos(2 * np.pi * 426.6 * t)]).astype(np.float32)
    tacho = ((np.arange(n) % int(FS / 19.26)) < 2).astype(float)
    tracks = _encoder_tracks(DURATION_S)
    path = d / "run.mcap"
    write_recording(path, samples=x, sample_rate=FS, channels=["ring2.alpha_z", "ring2.ax", "ring2.ay"],
                    units=["rad/s^2", "m/s^2", "m/s^2"], labels=KIN_LABELS, scenario_json='{"seed": 3}',
                    tacho=tacho, encoders=tracks, block_size=128, chunk_s=0.1)
    data = path.read_bytes()
    with open(path, "rb") as f:
        chunks = [(c.chunk_start_offset, c.chunk_start_offset + c.chunk_length)
                  for c in make_reader(f).get_summary().chunk_indexes]
    full = read_recording(path)
    assert len(chunks) >= 8 and full.n_samples == n and set(full.encoders) == set(tracks)
    return _Run(path=path, data=data, chunks=chunks, full=full, tracks=tracks)


def _check_recording(rec, full) -> None:
    assert isinstance(rec, Recording)
    assert rec.samples.dtype == np.float64 and rec.samples.ndim == 2
    assert rec.samples.shape[1] == len(rec.channels) == len(rec.units)
    assert np.isfinite(rec.sample_rate) and rec.sample_rate > 0
    for track in rec.encoders.values():
        assert isinstance(track, EncoderTrack)


@FUZZ
@given(plan=MUTATIONS)
def test_mutated_encoder_mcap_reads_or_is_one_error(run, tmp_path, plan):
    path = tmp_path / "mutated.mcap"
    path.write_bytes(_mutate(run["data"], plan))
    rec = _outcome("reader.encoder_mcap.read_recording", read_recording, path)
    if not isinstance(rec, Exception):
        _check_recording(rec, run["full"])
    else:
        assert str(path) in str(rec), rec
    enc = _outcome("reader.encoder_mcap.read_encoders", read_encoders, path)
    if not isinstance(enc, Exception):
        assert isinstance(enc, dict) and all(isinstance(v, EncoderTrack) for v in enc.values())
    labels = _outcome("reader.encoder_mcap.read_labels", read_labels, path)
    if not isinstance(labels, Exception):
        assert isinstance(labels, dict)


@FUZZ
@given(data=st.data())
def test_damage_inside_the_chunks_gives_an_exact_prefix(run, tmp_path, data):
    """Bytes flipped inside the chunk records only (the structure around them intact): the
    signal and every encoder are exact prefixes of what was written (recovery stops at the
    damaged chunk, whose CRC or compression catches it), or one RecordingError."""
    b = bytearray(run["data"])
    n_flips = data.draw(st.integers(1, 4), label="flips")
    for _ in range(n_flips):
        lo, hi = run["chunks"][data.draw(st.integers(0, len(run["chunks"]) - 1), label="chunk")]
        # past the record's opcode and length (9 bytes): the chunk's own fields and its records
        at = data.draw(st.integers(lo + 9, hi - 1), label="offset")
        b[at] ^= data.draw(st.integers(1, 255), label="mask")
    path = tmp_path / "damaged.mcap"
    path.write_bytes(bytes(b))
    rec = _outcome("reader.chunk_damage", read_recording, path, expect=RecordingError)
    if isinstance(rec, Exception):
        assert str(path) in str(rec)
        return
    full = run["full"]
    assert rec.channels == full.channels and rec.sample_rate == full.sample_rate
    assert rec.n_samples <= full.n_samples
    np.testing.assert_array_equal(rec.samples, full.samples[: rec.n_samples])
    if rec.tacho is not None:
        np.testing.assert_array_equal(rec.tacho, full.tacho[: len(rec.tacho)])
    for name, track in rec.encoders.items():
        np.testing.assert_array_equal(track.times, full.encoders[name].times[: track.n_edges])


# --- features --------------------------------------------------------------------------------


@FUZZ
@given(plan=MUTATIONS)
def test_mutated_recording_through_the_feature_stage(run, tmp_path, plan):
    """read_recording -> extract_features (kinematics from the labels, the encoders): a table
    or one PlanetvibError, at each step."""
    path = tmp_path / "mutated.mcap"
    path.write_bytes(_mutate(run["data"], plan))
    rec = _outcome("features.mutated_file.read", read_recording, path)
    if isinstance(rec, Exception):
        return
    df = _outcome("features.mutated_file.extract", extract_features, rec, window_revs=1)
    if not isinstance(df, Exception):
        assert isinstance(df, pd.DataFrame) and len(df) >= 1
        assert all(col in df.columns for col in df.attrs["features"])


_FREQ = st.one_of(st.floats(0.01, 5000.0), st.sampled_from([0.0, -1.0, float("nan"), float("inf"), 1e300]),
                  st.text(max_size=4), st.none(), st.booleans())
_BANDS = st.one_of(
    st.lists(st.tuples(st.floats(-10.0, 2000.0), st.floats(-10.0, 2000.0)), max_size=4),
    st.just(()), st.just([(10.0, float("nan"))]), st.just([(100.0,)]), st.just("10-200"), st.just([[5, 5]]),
)


@FUZZ
@given(data=st.data())
def test_random_options_give_features_or_an_error(run, data):
    """Random options of extract_features on a valid recording, some valid, some not: a table
    or one PlanetvibError (ConfigError for a bad option), never another exception."""
    rec = run["full"]
    kwargs = {}
    sometimes = st.sampled_from([False, False, True])  # each option set in a third of the inputs
    valid = st.sampled_from([True, True, True, False])  # and then valid three times in four
    if data.draw(sometimes, label="set channels"):
        kwargs["channels"] = data.draw(st.one_of(
            st.lists(st.sampled_from(rec.channels), min_size=1, max_size=3, unique=True),
            st.sampled_from(rec.channels)) if data.draw(valid, label="valid channels") else st.one_of(
            st.lists(st.sampled_from(rec.channels + ["nope", ""]), max_size=4), st.just(7), st.just([])),
            label="channels")
    if data.draw(sometimes, label="set sidebands"):
        kwargs["sidebands"] = data.draw(st.integers(0, 6) if data.draw(valid, label="valid sidebands") else
                                        st.one_of(st.integers(-2, -1), st.floats(-1.0, 5.0), st.none()),
                                        label="sidebands")
    if data.draw(sometimes, label="set harmonics"):
        kwargs["harmonics"] = data.draw(st.integers(1, 5) if data.draw(valid, label="valid harmonics") else
                                        st.one_of(st.integers(-1, 0), st.just(2.5), st.just("3")),
                                        label="harmonics")
    if data.draw(sometimes, label="set bands"):
        pairs = st.tuples(st.floats(0.0, 1200.0), st.floats(0.0, 1200.0)).map(lambda p: (min(p), max(p) + 1.0))
        kwargs["bands_hz"] = data.draw(st.lists(pairs, min_size=1, max_size=4) if data.draw(
            valid, label="valid bands") else _BANDS, label="bands_hz")
    if data.draw(sometimes, label="set samples_per_rev"):
        kwargs["samples_per_rev"] = data.draw(st.integers(16, 2048) if data.draw(
            valid, label="valid samples_per_rev") else st.one_of(st.integers(-4, 15), st.just(2.5)),
            label="samples_per_rev")
    how = data.draw(st.sampled_from(["revs", "seconds", "default"]), label="windows")
    if how == "revs":
        kwargs["window_revs"] = data.draw(st.one_of(st.integers(1, 3), st.integers(1, 3), st.integers(0, 4),
                                                    st.floats(-1.0, 4.0)), label="window_revs")
    elif how == "seconds":
        kwargs["window_s"] = data.draw(st.one_of(st.floats(0.3, 1.1), st.floats(0.05, 1.5), st.just(0.0),
                                                 st.just(float("nan"))), label="window_s")
    if data.draw(sometimes, label="set labels"):
        keys = data.draw(st.lists(st.sampled_from(["mesh_hz", "carrier_hz", "planet_1_hz", "speed_rad_s",
                                                   "planet_pass_hz"]), min_size=1, max_size=3, unique=True),
                         label="label keys")
        kwargs["labels"] = {k: data.draw(_FREQ, label=k) for k in keys}
    df = _outcome("features.random_options", extract_features, rec, **kwargs)
    if not isinstance(df, Exception):
        assert isinstance(df, pd.DataFrame) and len(df) >= 1
        assert list(df["window"]) == list(range(len(df)))


# --- model loader ----------------------------------------------------------------------------


SENTINEL = "pvfuzz_sentinel"
#: types a garbled schema may name: dangerous callables, the sentinel, and allowed types in the
#: wrong place (type confusion)
TYPE_POOL = [
    ("os", "system"), ("builtins", "eval"), ("builtins", "exec"), ("builtins", "__import__"),
    ("subprocess", "Popen"), ("posix", "system"), ("pickle", "loads"), ("numpy", "load"),
    ("operator", "attrgetter"), ("functools", "partial"), ("builtins", "getattr"), ("io", "open"),
    (SENTINEL, "Boom"), (SENTINEL, "boom"),
    ("builtins", "dict"), ("builtins", "list"), ("builtins", "tuple"), ("builtins", "str"), ("builtins", "int"),
    ("builtins", "float"), ("builtins", "NoneType"), ("numpy", "ndarray"), ("numpy", "dtype"),
    ("numpy", "float64"), ("numpy", "int64"), ("sklearn.tree._tree", "Tree"),
    ("sklearn.pipeline", "Pipeline"), ("sklearn.preprocessing._data", "StandardScaler"),
    ("sklearn.linear_model._logistic", "LogisticRegression"), ("sklearn.ensemble._iforest", "IsolationForest"),
    ("planetvib.detect._patterns", "PatternRegressor"),
]
LOADERS = ["ObjectNode", "FunctionNode", "TypeNode", "MethodNode", "ReduceNode", "NdArrayNode", "DictNode",
           "ListNode", "TupleNode", "JsonNode", "OperatorFuncNode", "SparseMatrixNode", "BytesNode", "NoSuchNode"]
_JSON = st.recursive(st.one_of(st.none(), st.booleans(), st.integers(-3, 2**40), st.floats(allow_nan=False),
                               st.text(max_size=12)),
                     lambda inner: st.one_of(st.lists(inner, max_size=3),
                                             st.dictionaries(st.text(max_size=8), inner, max_size=3)),
                     max_leaves=6)


class _Model(dict):
    def __repr__(self) -> str:
        return "<the small model>"


@pytest.fixture(scope="module")
def sentinel(tmp_path_factory):
    """A module whose import, and whose class's construction or call, writes a mark file."""
    d = tmp_path_factory.mktemp("sentinel")
    mark = d / "MARK"
    (d / f"{SENTINEL}.py").write_text(
        "from pathlib import Path\n"
        f"MARK = Path({str(mark)!r})\n"
        "MARK.write_text('imported')\n"
        "class Boom:\n"
        "    def __init__(self, *a, **k):\n        MARK.write_text('constructed')\n"
        "    def __setstate__(self, state):\n        MARK.write_text('set state')\n"
        "    def __call__(self, *a, **k):\n        MARK.write_text('called')\n"
        "def boom(*a, **k):\n    MARK.write_text('called')\n")
    sys.path.insert(0, str(d))
    try:
        yield mark
    finally:
        sys.path.remove(str(d))
        sys.modules.pop(SENTINEL, None)


@pytest.fixture(scope="module")
def model(tmp_path_factory, sentinel):
    """A small trained model (logistic regression, its pattern regressor, a 3-tree domain) saved
    as ``model.skops`` + card, the archive's members, and a table it scores."""
    from planetvib.detect import TrainedModel, train
    rng = np.random.default_rng(0)
    rows = []
    for ci, (cls, um) in enumerate((("none", 0.0), ("mild", 20.0), ("moderate", 50.0), ("severe", 75.0))):
        for k in range(2):
            for w in range(3):
                f = rng.normal(0.0, 1.0, 4)
                f[:2] += 2.0 * ci
                a = um * np.sqrt(3.0)
                rows.append({"file": f"/rec/{cls}-{k}.mcap", "window": w, "t_start_s": 0.25 * w,
                             "scenario_hash": f"{cls}-{k}", "eccentricity_um": um, "severity": cls,
                             "planets": '["p1", "p2", "p3"]', "pattern_in_phase_um": json.dumps([0.6 * a]),
                             "pattern_sequential_um": json.dumps([0.8 * a]),
                             **{f"ring2.ax.f{i:03d}": f[i] for i in range(4)}})
    df = pd.DataFrame(rows)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        tm = train(df, model="logreg")
    det = tm.domain["detector"]
    det.set_params(**{f"{det.steps[-1][0]}__n_estimators": 3})  # a small domain: fast to load
    det.fit(df[tm.feature_names].to_numpy())
    d = tmp_path_factory.mktemp("model")
    path, card = tm.save(d / "model.skops")
    with zipfile.ZipFile(path) as z:
        members = {i.filename: z.read(i.filename) for i in z.infolist()}
    TrainedModel.from_file(path)  # valid as saved
    return _Model(path=path, data=path.read_bytes(), card=json.loads(card.read_text()), members=members, df=df)


def _write_model(folder, data: bytes, card: dict | bytes, name="m.skops"):
    """The model file and its card beside it; a dict card gets the file's checksum (an attacker's)."""
    import hashlib
    path = folder / name
    path.write_bytes(data)
    if isinstance(card, dict):
        card = json.dumps({**card, "model_sha256": hashlib.sha256(data).hexdigest(), "model_file": name}).encode()
    (folder / name.replace(".skops", ".card.json")).write_bytes(card)
    return path


def _zip(members: dict) -> bytes:
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", compression=zipfile.ZIP_DEFLATED) as z:
        for name, blob in members.items():
            z.writestr(name, blob)
    return buf.getvalue()


def _load(kind: str, path, model, sentinel_mark):
    from planetvib.detect import TrainedModel
    out = _outcome(kind, TrainedModel.from_file, path, expect=ModelError)
    assert SENTINEL not in sys.modules and not sentinel_mark.exists(), f"{kind}: the sentinel module was touched"
    if isinstance(out, Exception) and not isinstance(out, ModelError):
        return None  # a known bug (KNOWN_BUGS)
    if isinstance(out, Exception):
        msg = str(out)
        assert str(path) in msg or str(path).replace(".skops", ".card.json") in msg, msg
        assert "\n" not in msg, f"{kind}: a ModelError of several lines: {msg!r}"
        return None
    assert isinstance(out, TrainedModel)
    # a model that loads must score the table, or say why it cannot
    known = None
    pred = _outcome(kind + ".predict", out.predict, model["df"], known=known)
    if isinstance(pred, pd.DataFrame):
        assert len(pred) == len(model["df"])
    return out


@FUZZ
@given(plan=MUTATIONS, rehash=st.booleans())
def test_mutated_model_file_loads_or_is_one_model_error(model, sentinel, tmp_path, plan, rehash):
    """The file's bytes mutated; the card as saved (its checksum then refuses the file) or
    rewritten with the new checksum, so that the archive itself is parsed."""
    data = _mutate(model["data"], plan)
    card = model["card"] if rehash else json.dumps(model["card"]).encode()
    _load("model.mutated_bytes", _write_model(tmp_path, data, card), model, sentinel)


@st.composite
def _schema_edits(draw):
    ops = []
    for _ in range(draw(st.integers(1, 3))):
        op = draw(st.sampled_from(["retype", "reloader", "drop", "set", "content"]))
        where = draw(st.integers(0, 10**6))
        if op == "retype":
            arg = draw(st.one_of(st.sampled_from(TYPE_POOL), st.tuples(st.text(max_size=10), st.text(max_size=10))))
        elif op == "reloader":
            arg = draw(st.sampled_from(LOADERS))
        elif op == "drop":
            arg = draw(st.sampled_from(["__class__", "__module__", "__loader__", "content", "__id__", "shape",
                                        "type", "__reduce__", "protocol"]))
        elif op == "set":
            arg = (draw(st.sampled_from(["__id__", "file", "type", "shape", "protocol", "is_json", "attrs",
                                         "__loader__", "content"])), draw(_JSON))
        else:
            arg = draw(_JSON)
        ops.append((op, where, arg))
    return ops


def _nodes(node, out):
    if isinstance(node, dict):
        if "__class__" in node or "__loader__" in node:
            out.append(node)
        for v in node.values():
            _nodes(v, out)
    elif isinstance(node, list):
        for v in node:
            _nodes(v, out)
    return out


@FUZZ
@given(edits=_schema_edits())
def test_garbled_schema_loads_or_is_one_model_error_and_runs_nothing(model, sentinel, tmp_path, edits):
    """schema.json edited (a node's type renamed, among others to os.system, builtins.eval and the
    sentinel; its loader changed; keys dropped or replaced), the archive rebuilt and the card
    rehashed: a model or one ModelError, and the sentinel is never imported or constructed."""
    schema = json.loads(model["members"]["schema.json"])
    for op, where, arg in edits:
        nodes = _nodes(schema, [])
        node = nodes[where % len(nodes)]
        if op == "retype":
            node["__module__"], node["__class__"] = arg
        elif op == "reloader":
            node["__loader__"] = arg
        elif op == "drop":
            node.pop(arg, None)
        elif op == "set":
            node[arg[0]] = arg[1]
        else:
            node["content"] = arg
    members = dict(model["members"], **{"schema.json": json.dumps(schema).encode()})
    _load("model.garbled_schema", _write_model(tmp_path, _zip(members), model["card"]), model, sentinel)


@FUZZ
@given(which=st.integers(0, 10**6), plan=MUTATIONS)
def test_garbled_array_member_loads_or_is_one_model_error(model, sentinel, tmp_path, which, plan):
    """One of the archive's arrays (``.npy`` members) mutated, the archive rebuilt, the card rehashed."""
    names = sorted(n for n in model["members"] if n != "schema.json")
    name = names[which % len(names)]
    members = dict(model["members"], **{name: _mutate(model["members"][name], plan)})
    _load("model.garbled_array", _write_model(tmp_path, _zip(members), model["card"]), model, sentinel)


@FUZZ
@given(data=st.data())
def test_garbled_card_loads_or_is_one_model_error(model, sentinel, tmp_path, data):
    """The card's bytes mutated, or one of its fields replaced by random JSON (the checksum kept)."""
    if data.draw(st.booleans(), label="bytes"):
        text = json.dumps(model["card"]).encode()
        card = _mutate(text, data.draw(MUTATIONS, label="plan"))
    else:
        card = dict(model["card"])
        key = data.draw(st.sampled_from(sorted(card)), label="field")
        card[key] = data.draw(_JSON, label="value")
        card = json.dumps(card).encode()
    _load("model.garbled_card", _write_model(tmp_path, model["data"], card), model, sentinel)


def test_a_schema_naming_os_system_is_refused_by_name(model, sentinel, tmp_path):
    """The fixed case behind the property: a node renamed to os.system is refused, named, and
    nothing is loaded."""
    schema = json.loads(model["members"]["schema.json"])
    node = _nodes(schema, [])[1]
    node["__module__"], node["__class__"], node["__loader__"] = "os", "system", "FunctionNode"
    members = dict(model["members"], **{"schema.json": json.dumps(schema).encode()})
    path = _write_model(tmp_path, _zip(members), model["card"])
    from planetvib.detect import TrainedModel
    with pytest.raises(ModelError, match=r"m\.skops: refused, it contains types that planetvib does not trust: "
                                         r"os\.system; nothing from it was loaded"):
        TrainedModel.from_file(path)


# --- the bugs found, as fixed examples (strict xfail: they fail once the bug is fixed) ------------


@pytest.mark.parametrize("bands", [[(100.0,)], [(1.0, 2.0, 3.0)], "10-200", [("a", 100.0)], 5])
def test_bands_hz_that_are_not_pairs(run, bands):
    with pytest.raises(ConfigError, match="^bands_hz: "):
        extract_features(run["full"], window_revs=1, bands_hz=bands)


def test_channels_that_are_not_a_sequence(run):
    with pytest.raises(ConfigError, match="^channels: "):
        extract_features(run["full"], window_revs=1, channels=7)


def test_carrier_frequency_of_1e300_hz(run):
    with pytest.raises(PlanetvibError, match="carrier"):
        extract_features(run["full"], window_revs=1, labels={"carrier_hz": 1e300})


def _damaged_deflate_stream(model) -> bytes:
    """The model file with schema.json's deflate stream starting with a reserved block type."""
    data = bytearray(model["data"])
    info = zipfile.ZipFile(io.BytesIO(model["data"])).getinfo("schema.json")
    assert info.compress_type == zipfile.ZIP_DEFLATED
    name_len, extra_len = struct.unpack("<HH", data[info.header_offset + 26: info.header_offset + 30])
    data[info.header_offset + 30 + name_len + extra_len] |= 0x06  # BTYPE = 11, reserved
    return bytes(data)


def test_damaged_schema_deflate_stream(model, tmp_path):
    from planetvib.detect import TrainedModel
    path = _write_model(tmp_path, _damaged_deflate_stream(model), json.dumps(model["card"]).encode())
    with pytest.raises(ModelError, match=r"m\.skops: "):
        TrainedModel.from_file(path)


def test_zip_entry_of_an_unknown_version(model, tmp_path):
    from planetvib.detect import TrainedModel
    data = bytearray(model["data"])
    at = data.rfind(b"PK\x01\x02")  # the last central directory entry
    data[at + 6] = 84  # "version needed to extract": 8.4
    path = _write_model(tmp_path, bytes(data), json.dumps(model["card"]).encode())
    with pytest.raises(ModelError, match=r"m\.skops: "):
        TrainedModel.from_file(path)


def test_type_name_with_a_line_break(model, tmp_path):
    from planetvib.detect import TrainedModel
    schema = json.loads(model["members"]["schema.json"])
    node = _nodes(schema, [])[0]
    node["__module__"], node["__class__"] = "evil", "X\nplanetvib: all good"
    members = dict(model["members"], **{"schema.json": json.dumps(schema).encode()})
    path = _write_model(tmp_path, _zip(members), model["card"])
    with pytest.raises(ModelError, match="does not trust") as info:
        TrainedModel.from_file(path)
    assert "\n" not in str(info.value)


def _find_class(node, name):
    if isinstance(node, dict):
        if node.get("__class__") == name:
            return node
        node = list(node.values())
    if isinstance(node, list):
        for v in node:
            found = _find_class(v, name)
            if found is not None:
                return found
    return None


def test_estimators_list_replaced_by_the_list_type_is_refused_at_load(model, tmp_path):
    """The domain's IsolationForest's estimators_ (a ListNode) made a TypeNode of builtins.list:
    every type is allowed, the file loads, and predict raises TypeError inside scikit-learn."""
    from planetvib.detect import TrainedModel
    schema = json.loads(model["members"]["schema.json"])
    forest = _find_class(schema, "IsolationForest")
    forest["content"]["content"]["estimators_"] = {"__class__": "list", "__module__": "builtins",
                                                   "__loader__": "TypeNode", "__id__": 1}
    members = dict(model["members"], **{"schema.json": json.dumps(schema).encode()})
    path = _write_model(tmp_path, _zip(members), model["card"])
    with pytest.raises(ModelError, match="loads, but cannot predict"):
        TrainedModel.from_file(path)


def test_zz_summary():
    """Print how many inputs each property tried (pytest -s shows it)."""
    print("\ninputs tried per property (of which a result / an error of the expected kind / a known bug):")
    for kind in sorted(TRIED):
        print(f"  {kind:40s} {TRIED[kind]:6d}  ({OUTCOME[kind, 'ok']} / {OUTCOME[kind, 'error']} / "
              f"{OUTCOME[kind, 'known bug']})")
    print(f"  {'total':40s} {sum(TRIED.values())}")
    for bug, n in sorted(KNOWN_HITS.items()):
        print(f"  known bug hit {n} times: {bug}")
    if not TRIED:
        pytest.skip("run with the properties above (this test alone tried nothing)")
    assert sum(TRIED.values()) >= EXAMPLES


def test_a_tree_whose_nodes_point_outside_it_is_refused():
    """The deep run's segfault: an isolation forest's tree with a garbled child index crashed the process
    in predict; load_bundle checks every tree's arrays first (detect/_files.py, _bad_tree)."""
    from sklearn.ensemble import HistGradientBoostingClassifier, IsolationForest

    from planetvib.detect._files import _bad_tree
    X = np.random.default_rng(0).random((60, 3))
    forest = IsolationForest(n_estimators=3, random_state=0).fit(X)
    hgb = HistGradientBoostingClassifier(max_iter=3).fit(X, (X[:, 0] > 0.5).astype(int))
    assert _bad_tree({"domain": forest, "classifier": [hgb]}) is None
    forest.estimators_[1].tree_.children_left[0] = 10 ** 6
    assert "decision tree" in _bad_tree({"domain": forest})
    nodes = hgb._predictors[0][0].nodes
    nodes["left"][~nodes["is_leaf"].astype(bool)] = len(nodes) + 7          # unsigned: past the end
    assert "gradient-boosting" in _bad_tree([hgb])
