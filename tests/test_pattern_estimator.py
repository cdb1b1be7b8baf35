"""The pattern estimator (detect/_patterns.py) and the pattern labels it learns from (sim/_patterns.py).

The labels split each planet set's eccentricity into its in-phase and its
sequential part; Parseval makes the squares add up to the planets' sum of
squared eccentricities, which these tests check on random draws.  The
estimator learns each part linearly and combines them as a norm: on a
synthetic problem where the total is fixed but its split between two
sensors varies, it recovers the total while a ridge on the total cannot.
"""
from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from sklearn.linear_model import RidgeCV

from planetvib import vocab
from planetvib.detect import train
from planetvib.detect._patterns import PatternClassifier, PatternRegressor, class_edges, pattern_parts
from planetvib.errors import ConfigError
from planetvib.labels import DEFAULT_BINS
from planetvib.sim import pattern_labels, pattern_labels_of_run


@given(e=st.lists(st.floats(0.0, 100.0), min_size=6, max_size=6),
       ph=st.lists(st.floats(0.0, 360.0), min_size=6, max_size=6))
@settings(max_examples=60, deadline=None)
def test_pattern_labels_obey_parseval(paper_system, e, ph):
    lab = pattern_labels(paper_system, np.array(e) * 1e-6, np.radians(ph))
    parts = np.array(lab[vocab.LABEL_PATTERN_IN_PHASE_UM] + lab[vocab.LABEL_PATTERN_SEQUENTIAL_UM])
    assert len(parts) == 4 and np.all(parts >= 0)
    assert np.sum(parts ** 2) == pytest.approx(np.sum(np.square(e)), rel=1e-9, abs=1e-9)


def test_an_in_phase_set_has_no_sequential_part(paper_system):
    psi = np.array([paper_system.bodies[p].angle for p in paper_system.planets])
    lab = pattern_labels(paper_system, np.full(6, 20e-6), psi + 0.3)     # same direction relative to each radial line
    assert lab[vocab.LABEL_PATTERN_SEQUENTIAL_UM] == pytest.approx([0.0, 0.0], abs=1e-9)
    assert lab[vocab.LABEL_PATTERN_IN_PHASE_UM] == pytest.approx([20 * np.sqrt(3)] * 2, rel=1e-12)


def test_a_simulated_run_carries_the_pattern_labels(short_runs, paper_system):
    lab = short_runs[40.0].labels
    again = pattern_labels(paper_system, np.array(lab["planet_eccentricity_um"]) * 1e-6,
                           np.radians(lab["planet_phase_deg"]))
    assert lab[vocab.LABEL_PATTERN_IN_PHASE_UM] == again[vocab.LABEL_PATTERN_IN_PHASE_UM]
    assert lab[vocab.LABEL_PATTERN_SEQUENTIAL_UM] == again[vocab.LABEL_PATTERN_SEQUENTIAL_UM]


def test_an_older_run_gets_them_back_from_its_planet_labels(short_runs):
    lab = dict(short_runs[40.0].labels)
    want = {k: lab.pop(k) for k in (vocab.LABEL_PATTERN_IN_PHASE_UM, vocab.LABEL_PATTERN_SEQUENTIAL_UM)}
    lab["planets"] = json.dumps(lab["planets"])               # as a feature table stores it
    back = pattern_labels_of_run(lab)
    for k, v in want.items():
        assert back[k] == pytest.approx(v, rel=1e-12)
    assert pattern_labels_of_run({**lab, "preset": "no_such_preset"}) is None
    assert pattern_labels_of_run({**lab, "planets": '["a", "b"]'}) is None
    assert pattern_labels_of_run({"preset": "paper_compound"}) is None   # a user's recording


def _parts_table(rows_parts, planets=3):
    return pd.DataFrame({
        "pattern_in_phase_um": [json.dumps(list(r[: len(r) // 2])) for r in rows_parts],
        "pattern_sequential_um": [json.dumps(list(r[len(r) // 2:])) for r in rows_parts],
        "planets": [json.dumps([f"p{i}" for i in range(planets)])] * len(rows_parts)})


def test_pattern_parts_scale_to_the_rms_and_refuse_what_they_cannot_read():
    t = _parts_table([[3.0, 4.0], [0.0, 0.0]])
    np.testing.assert_allclose(pattern_parts(t), [[3 / np.sqrt(3), 4 / np.sqrt(3)], [0, 0]])
    assert pattern_parts(t.drop(columns="planets")) is None
    t.loc[1, "pattern_in_phase_um"] = "not json"
    out = pattern_parts(t)
    assert np.isnan(out[1]).all() and np.isfinite(out[0]).all()
    mixed = pd.concat([_parts_table([[1.0, 2.0]]), _parts_table([[1.0, 2.0, 3.0, 4.0]])], ignore_index=True)
    assert pattern_parts(mixed) is None


def _split_problem(n=800, seed=0):
    """A total of 10-80 µm split at random between two parts, each seen linearly by its own 'sensor'."""
    rng = np.random.default_rng(seed)
    total = rng.uniform(10.0, 80.0, n)
    angle = rng.uniform(0.0, np.pi / 2, n)
    parts = np.column_stack([total * np.cos(angle), total * np.sin(angle)])
    X = np.column_stack([parts @ [[2.0, 0.0], [0.0, 0.5]], rng.normal(0, 1, (n, 8))])
    X[:, :2] += rng.normal(0, 0.2, (n, 2))
    return X, parts, total


def test_the_norm_of_linear_parts_recovers_what_a_linear_total_cannot():
    X, parts, total = _split_problem()
    Xt, pt, tt = _split_problem(seed=1)
    reg = PatternRegressor().fit(X, parts)
    direct = RidgeCV().fit(X, total)
    err_parts = np.mean(np.abs(reg.predict(Xt) - tt))
    err_direct = np.mean(np.abs(direct.predict(Xt) - tt))
    assert err_parts < 0.5
    assert err_direct > 5 * err_parts


def test_the_classifier_gives_the_bin_of_its_estimate_with_probabilities_that_sum_to_one():
    X, parts, total = _split_problem()
    classes = ["mild", "moderate", "severe"]
    edges = class_edges(classes, DEFAULT_BINS)
    assert edges == ((5.0, 35.0), (35.0, 65.0), (65.0, np.inf))     # mild starts at its bin edge
    codes = np.array([classes.index(DEFAULT_BINS.classify(v)) for v in total])
    clf = PatternClassifier(class_edges_um=edges).fit(X, np.column_stack([codes, total, parts]))
    est = clf.estimate_um(X)
    proba = clf.predict_proba(X)
    np.testing.assert_allclose(proba.sum(axis=1), 1.0)
    want = np.array([classes.index(DEFAULT_BINS.classify(v)) for v in est])
    clear = np.abs(est[:, None] - np.array([35.0, 65.0])).min(axis=1) > 3 * clf.sigma_um_
    np.testing.assert_array_equal(clf.predict(X)[clear], want[clear])
    assert np.mean(clf.predict(X) == codes) > 0.97


def test_an_estimate_outside_every_trained_bin_goes_to_the_nearest():
    X, parts, total = _split_problem()
    keep = total < 60                               # mild and moderate only
    classes = ["none", "mild", "moderate", "severe"]
    edges = class_edges(classes, DEFAULT_BINS)
    codes = np.array([classes.index(DEFAULT_BINS.classify(v)) for v in total])
    clf = PatternClassifier(class_edges_um=edges).fit(X[keep], np.column_stack([codes, total, parts])[keep])
    assert list(clf.classes_) == [1, 2]
    far = X[np.argmax(total)][None, :] * 3          # an estimate near 240 µm, in no trained bin
    assert clf.predict(far)[0] == 2 and clf.predict_proba(far)[0].tolist() == [0.0, 1.0]


def test_class_edges_need_binned_severity():
    assert class_edges(["healthy", "faulty"], DEFAULT_BINS) is None
    assert class_edges(["none", "mild"], None) is None


def test_train_patterns_on_a_table_without_the_labels_names_them():
    rng = np.random.default_rng(0)
    rows = [{"scenario_hash": f"{lv}-{k}", "file": f"/rec/{lv}-{k}.mcap", "window": w, "eccentricity_um": lv,
             "planets": '["p1", "p2", "p3"]', **{f"ring2.ax.f{i}": rng.normal(lv / 10.0 if i < 2 else 0.0)
                                                 for i in range(5)}}
            for lv in (0.0, 20.0, 50.0, 75.0) for k in range(3) for w in range(3)]
    df = pd.DataFrame(rows)
    with pytest.raises(ConfigError, match="pattern_in_phase_um"):
        train(df, model="patterns")
    tm = train(df, model="auto")
    assert "pattern labels" in tm.card["cv"]["candidates"]["patterns"]["error"]
    assert tm.card["selected_model"] != "patterns"


def _labelled_table(runs_per_level=3, windows=3, seed=0):
    """Runs at 0-80 µm, a random in-phase / sequential split per run; two features follow the two parts."""
    rng = np.random.default_rng(seed)
    rows = []
    for lv in (0.0, 10.0, 20.0, 30.0, 40.0, 50.0, 60.0, 70.0, 80.0):
        for k in range(runs_per_level):
            a = rng.uniform(0, np.pi / 2)
            tot = lv * np.sqrt(3.0)                          # one set of three planets at lv µm
            inp, seq = tot * np.cos(a), tot * np.sin(a)
            for w in range(windows):
                rows.append({"scenario_hash": f"{lv}-{k}", "file": f"/rec/{lv}-{k}.mcap", "window": w,
                             "eccentricity_um": lv, "planets": '["p1", "p2", "p3"]', "dataset_seed": k,
                             "pattern_in_phase_um": json.dumps([inp]), "pattern_sequential_um": json.dumps([seq]),
                             "te.ring1-sun.p": 2.0 * inp + rng.normal(0, 0.5),
                             "ring2.ax.mesh1.sb-1p": 0.5 * seq + rng.normal(0, 0.2),
                             "ring2.ax.rms": rng.normal(0, 1)})
    return pd.DataFrame(rows)


def test_a_pattern_model_trains_evaluates_saves_and_scores(tmp_path):
    from planetvib.detect import TrainedModel, evaluate
    df = _labelled_table()
    tm = train(df, model="patterns")
    assert tm.card["selected_model"] == "patterns" and tm.card["regressor"]["model"] == "PatternRegressor"
    rep = evaluate(df, model=tm)             # a TrainedModel's configuration (the demo's path)
    assert rep["model"] == "patterns" and rep["balanced_accuracy"] > 0.9 and rep["mae_um"] < 3.0
    tm.save(tmp_path / "m.skops")
    back = TrainedModel.from_file(tmp_path / "m.skops")
    got = back.score_table(df)
    assert got == tm.score_table(df)
    est = {r["file"]: r["eccentricity_um"] for r in got}
    truth = df.groupby("file")["eccentricity_um"].first()
    assert np.mean([abs(est[f] - truth[f]) for f in truth.index]) < 3.0


def test_the_noise_of_the_parts_is_taken_out_of_their_norm():
    """A healthy set's parts are 0 and their estimates noise: the plain norm of the clipped estimates sits at
    about sqrt(sum v_j / 2) above 0, which the correction removes; a large eccentricity moves by ~v / (2 E)."""
    import numpy as np

    from planetvib.detect._patterns import PatternRegressor

    rng = np.random.default_rng(3)
    n = 600
    parts = np.zeros((n, 2))
    parts[200:] = rng.uniform(0.0, 40.0, size=(n - 200, 2))          # the first 200 rows healthy
    sd = 3.0
    X = np.column_stack([parts + rng.normal(0.0, sd, (n, 2)), rng.normal(size=(n, 3))])
    idx = rng.permutation(n)                                             # healthy rows in every fold
    reg = PatternRegressor().fit(X[idx], parts[idx])
    # each part's clipped out-of-fold error: the feature noise, less where clipping at 0 halves it (healthy rows)
    assert np.all((reg.noise_var_ > 0.6 * sd ** 2) & (reg.noise_var_ < 1.1 * sd ** 2))
    Xt = np.column_stack([rng.normal(0.0, sd, (400, 2)), rng.normal(size=(400, 3))])   # fresh healthy rows
    plain = np.sqrt((reg.predict_parts(Xt) ** 2).sum(axis=1))
    corrected = reg.predict(Xt)
    assert plain.mean() > 2.0 and corrected.mean() < 0.6 * plain.mean()
    # the mean square of the plain norm at zero is half the error variance of each part (half-normal): the
    # correction subtracts less than that, never more on average
    assert reg.noise_var_.sum() / 2 < np.mean(plain ** 2) < 2 * sd ** 2
    big = np.array([[40.0, 40.0, 0.0, 0.0, 0.0]])
    shift = np.sqrt((reg.predict_parts(big) ** 2).sum()) - reg.predict(big)[0]
    assert 0.0 < shift < reg.noise_var_.sum() / (2 * 50.0)               # ~v / (2 E) at E = 57 µm


def test_a_part_the_features_cannot_see_keeps_its_estimate_uncorrected():
    import numpy as np

    from planetvib.detect._patterns import PatternRegressor

    rng = np.random.default_rng(4)
    parts = rng.uniform(0.0, 20.0, size=(300, 2))
    X = np.column_stack([parts[:, 0] + rng.normal(0.0, 1.0, 300), rng.normal(size=(300, 2))])  # part 1 unseen
    reg = PatternRegressor().fit(X, parts)
    assert reg.noise_var_[0] > 0.0 and reg.noise_var_[1] == 0.0
