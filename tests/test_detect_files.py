"""Tests of planetvib.detect model files and scoring: skops round trip, refusal of
unsafe or incompatible files, missing features, the training domain, and
per-file verdicts equal to the per-window predictions aggregated by hand.
"""
from __future__ import annotations

import json
import os
import pickle
import shutil
import time
import zipfile
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import skops.io as sio

from planetvib.errors import ModelError
from planetvib.detect import ALLOWED_TYPES, CANDIDATES, CARD_VERSION, TrainedModel, card_path, scores_frame, train

# few runs per class in these small tables: the splitter's reduction warning is expected
pytestmark = pytest.mark.filterwarnings("ignore:n_splits=5 reduced")

CLASSES = ("none", "mild", "moderate", "severe")
LEVEL = {"none": 0.0, "mild": 20.0, "moderate": 50.0, "severe": 75.0}


def pattern_labels(level_um: float) -> dict:
    """The pattern labels of one set of three planets at ``level_um``, 36 % of the energy in phase."""
    a = level_um * np.sqrt(3.0)
    return {"planets": '["p1", "p2", "p3"]', "pattern_in_phase_um": json.dumps([0.6 * a]),
            "pattern_sequential_um": json.dumps([0.8 * a])}


def make_table(*, runs_per_class=3, windows=6, n_feat=10, loc=0.0, sep=2.0, seed=0, prefix="run") -> pd.DataFrame:
    """Runs x windows; features ~ N(loc, 1), the first three shifted by ``sep`` x class index."""
    rng = np.random.default_rng(seed)
    rows = []
    for ci, cls in enumerate(CLASSES):
        for k in range(runs_per_class):
            h = f"{prefix}{seed}-{cls}-{k}"
            for w in range(windows):
                f = rng.normal(loc, 1.0, n_feat)
                f[:3] += sep * ci
                row = {"file": f"/rec/{h}.mcap", "window": w, "t_start_s": 0.25 * w, "scenario_hash": h,
                       "eccentricity_um": LEVEL[cls], "severity": cls, **pattern_labels(LEVEL[cls])}
                row.update({f"ring2.ax.f{i:03d}": f[i] for i in range(n_feat)})
                rows.append(row)
    return pd.DataFrame(rows)


@pytest.fixture(scope="module")
def trained():
    df = make_table()
    return df, train(df, model="logreg")


@pytest.fixture()
def saved(tmp_path, trained):
    df, tm = trained
    path = tmp_path / "model.skops"
    tm.save(path)
    return df, tm, path


# ---------------------------------------------------------------- round trip
def test_save_writes_model_and_card_and_round_trips(saved):
    df, tm, path = saved
    cp = path.with_name("model.card.json")
    assert card_path(path) == cp and cp.is_file() and zipfile.is_zipfile(path)
    card = json.loads(cp.read_text())
    assert card["card_version"] == CARD_VERSION and card["model_file"] == "model.skops"
    assert not [p for p in path.parent.iterdir() if p.name.startswith(".")]       # atomic: no temporaries left
    back = TrainedModel.from_file(path)
    assert back.classes == tm.classes and back.feature_names == tm.feature_names
    pd.testing.assert_frame_equal(back.predict(df), tm.predict(df))
    assert back.score_table(df) == tm.score_table(df)


@pytest.mark.parametrize("name", CANDIDATES)
def test_every_candidate_is_on_the_allow_list(tmp_path, name):
    df = make_table(runs_per_class=2, windows=4, n_feat=6)
    tm = train(df, model=name, feature_select=3)
    tm.save(tmp_path / "m.skops")
    with zipfile.ZipFile(tmp_path / "m.skops") as z:
        assert z.read("schema.json")
    assert set(sio.get_untrusted_types(file=tmp_path / "m.skops")) <= ALLOWED_TYPES
    back = TrainedModel.from_file(tmp_path / "m.skops")
    np.testing.assert_array_equal(back.predict(df)[[f"prob_{c}" for c in CLASSES]].to_numpy(),
                                  tm.predict(df)[[f"prob_{c}" for c in CLASSES]].to_numpy())


# ---------------------------------------------------------------- refusals
class _Payload:
    """Unpickling this runs ``Path(marker).touch()``."""

    def __init__(self, marker):
        self.marker = str(marker)

    def __reduce__(self):
        return (Path.touch, (Path(self.marker),))


def test_a_malicious_pickle_named_model_skops_is_refused_without_running(saved, tmp_path):
    _, _, good = saved
    canary = tmp_path / "canary"
    pickle.loads(pickle.dumps(_Payload(canary)))          # the payload is live: unpickling it does run
    assert canary.exists()

    marker = tmp_path / "PWNED"
    evil = tmp_path / "evil" / "model.skops"
    evil.parent.mkdir()
    evil.write_bytes(pickle.dumps({"classifier": _Payload(marker)}))
    shutil.copy(card_path(good), card_path(evil))         # a valid card beside it changes nothing
    with pytest.raises(ModelError, match="not a skops model file .*pickle"):
        TrainedModel.from_file(evil)
    assert not marker.exists()


def _bundle_with(tmp_path, obj, good) -> Path:
    bad = tmp_path / "bad" / "model.skops"
    bad.parent.mkdir(exist_ok=True)
    sio.dump({"format": "planetvib.detect.model", "classifier": obj}, bad)
    shutil.copy(card_path(good), card_path(bad))
    return bad


def test_a_type_outside_the_allow_list_is_refused_and_named(saved, tmp_path):
    from sklearn.dummy import DummyClassifier
    from sklearn.preprocessing import FunctionTransformer

    _, _, good = saved
    X, y = np.zeros((4, 2)), np.array([0, 1, 0, 1])
    # skops itself trusts every scikit-learn estimator; planetvib trusts only its own pipelines' types
    bad = _bundle_with(tmp_path, DummyClassifier().fit(X, y), good)
    assert "sklearn.dummy.DummyClassifier" not in sio.get_untrusted_types(file=bad)
    with pytest.raises(ModelError, match=r"does not trust: sklearn\.dummy\.DummyClassifier"):
        TrainedModel.from_file(bad)
    bad = _bundle_with(tmp_path, FunctionTransformer(np.log1p).fit(X), good)
    with pytest.raises(ModelError, match=r"does not trust:.*numpy\.log1p"):
        TrainedModel.from_file(bad)
    bad = _bundle_with(tmp_path, os.system, good)          # a reference to a function that runs commands
    with pytest.raises(ModelError, match=rf"does not trust: {os.system.__module__}\.system"):
        TrainedModel.from_file(bad)


def test_a_newer_card_version_is_refused_naming_both_versions(saved):
    _, _, path = saved
    cp = card_path(path)
    card = json.loads(cp.read_text())
    card["card_version"] = CARD_VERSION + 1
    card["planetvib_version"] = "9.0.0"
    cp.write_text(json.dumps(card))
    with pytest.raises(ModelError, match=rf"card has version {CARD_VERSION + 1}, newer than version "
                                         rf"{CARD_VERSION}.*9\.0\.0.*upgrade"):
        TrainedModel.from_file(path)


def test_a_missing_or_foreign_card_is_refused(saved, tmp_path):
    df, _, path = saved
    other = train(make_table(seed=5), model="logreg")
    other.save(tmp_path / "other.skops")
    shutil.copy(card_path(tmp_path / "other.skops"), card_path(path))
    with pytest.raises(ModelError, match="belongs to another model file"):
        TrainedModel.from_file(path)
    card_path(path).unlink()
    with pytest.raises(ModelError, match="model card model.card.json is missing"):
        TrainedModel.from_file(path)
    with pytest.raises(ModelError, match="no such model file"):
        TrainedModel.from_file(tmp_path / "nothing.skops")
    junk = tmp_path / "junk.skops"
    with zipfile.ZipFile(junk, "w") as z:
        z.writestr("hello.txt", "hi")
    with pytest.raises(ModelError, match="not a skops model file"):
        TrainedModel.from_file(junk)


def test_scoring_a_table_without_the_models_features_is_refused(trained):
    df, tm = trained
    short = df.drop(columns=["ring2.ax.f002", "ring2.ax.f007", "ring2.ax.f009"])
    with pytest.raises(ModelError, match=r"lacks 3 of the model's 10 features: ring2\.ax\.f002, ring2\.ax\.f007, "
                                         r"ring2\.ax\.f009"):
        tm.score_table(short)
    with pytest.raises(ModelError, match="lacks 3"):
        tm.predict(short)


# ---------------------------------------------------------------- scoring
def _leaves(obj, path=""):
    if isinstance(obj, dict):
        out = [(path + ".keys", sorted(obj))]
        for k in sorted(obj):
            out += _leaves(obj[k], f"{path}.{k}")
        return out
    if isinstance(obj, (list, tuple)):
        out = [(path + ".len", len(obj))]
        for i, v in enumerate(obj):
            out += _leaves(v, f"{path}[{i}]")
        return out
    return [(path, obj)]


def _assert_same(a, b):
    """Equal structure, strings, ints and booleans; floats equal to 1e-12."""
    la, lb = _leaves(a), _leaves(b)
    assert [p for p, _ in la] == [p for p, _ in lb]
    for (p, x), (_, y) in zip(la, lb):
        if isinstance(x, float) and not isinstance(x, bool):
            assert isinstance(y, float) and y == pytest.approx(x, rel=1e-12, abs=1e-12), p
        else:
            assert x == y, p


def test_score_files_equals_predict_aggregated_by_hand(trained):
    df, tm = trained
    new = make_table(runs_per_class=1, windows=7, seed=11, prefix="new")
    res = tm.score_table(new)
    pred = tm.predict(new)
    assert [r["file"] for r in res] == list(dict.fromkeys(new["file"]))
    probs = [f"prob_{c}" for c in tm.classes]
    for r in res:
        rows = pred[pred["file"] == r["file"]]
        mean = rows[probs].mean()
        assert r["class"] == tm.classes[int(np.argmax(mean.to_numpy()))]
        assert r["probabilities"] == pytest.approx({c: mean[f"prob_{c}"] for c in tm.classes}, abs=1e-12)
        assert r["eccentricity_um"] == pytest.approx(float(rows["eccentricity_um"].median()))
        assert [w["class"] for w in r["windows"]] == rows["class"].tolist()
        assert [w["window"] for w in r["windows"]] == rows["window"].tolist()
        assert r["n_windows"] == len(rows) == 7
        # one file alone gets the same verdict as inside the whole table (floats to
        # rounding: BLAS blocks a batch of other size differently in the last bit)
        alone = tm.score_table(new[new["file"] == r["file"]])
        assert len(alone) == 1
        _assert_same(alone[0], r)
    json.dumps(res, allow_nan=False)
    assert np.mean([r["class"] == c for r, c in zip(res, CLASSES)]) >= 0.75
    # evaluate's file verdicts (detect._cv.per_file) are the same as score's
    from planetvib.detect._cv import per_file
    ids, _, verdict = per_file(np.zeros(len(pred), dtype=int), pred[probs].to_numpy(), pred["file"].to_numpy())
    assert {f: tm.classes[v] for f, v in zip(ids, verdict)} == {r["file"]: r["class"] for r in res}


def test_out_of_domain_files_are_marked_unreliable():
    df = make_table(runs_per_class=3, windows=8, n_feat=20, sep=0.0)          # features ~ N(0, 1)
    tm = train(df, model="logreg")
    inside = make_table(runs_per_class=1, windows=8, n_feat=20, sep=0.0, seed=21, prefix="in")
    outside = make_table(runs_per_class=1, windows=8, n_feat=20, sep=0.0, loc=8.0, seed=22, prefix="out")
    res_in = tm.score_table(inside)
    assert all(r["in_domain"] and r["domain_reason"] is None for r in res_in)
    res_out = tm.score_table(outside)
    for r in res_out:
        assert r["in_domain"] is False and r["reliable"] is False
        assert "8 of 8 windows lie outside the training domain" in r["domain_reason"]
        assert "ring2.ax.f0" in r["domain_reason"] and "above" in r["domain_reason"]
        assert r["domain"]["mean_novelty_score"] > r["domain"]["novelty_threshold"]
        assert not any(w["in_domain"] for w in r["windows"])
    table = scores_frame(res_in + res_out)
    assert table["in_domain"].tolist() == [True] * 4 + [False] * 4
    assert table["verdict"].str.contains("unreliable").tolist() == [False] * 4 + [True] * 4
    assert {"file", "class", "prob_none", "eccentricity_um", "domain_reason"} <= set(table.columns)


def test_score_files_is_fast_after_the_first_call():
    """Not a timing assertion (docs/design.md: tests never assert timings); prints the figure for the record."""
    df = make_table(runs_per_class=2, windows=5, n_feat=200)
    tm = train(df, model="logreg")
    one = make_table(runs_per_class=1, windows=10, n_feat=200, seed=3).head(40)
    one["file"] = "/rec/ten_seconds.mcap"
    tm.score_table(one)
    t = time.perf_counter()
    res = tm.score_table(one)
    dt = time.perf_counter() - t
    print(f"score_files, 40 windows x 200 features: {dt * 1e3:.1f} ms")
    assert len(res) == 1 and res[0]["n_windows"] == 40
