"""Tests of planetvib.detect: training, grouped evaluation and the feature-table rules.

Every feature table here is synthetic (runs x windows, features drawn from
class-dependent normal distributions plus nuisance columns), so these tests
never depend on the simulation or feature stages.
"""
from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from planetvib.errors import ConfigError
from planetvib.labels import DEFAULT_BINS, SeverityBins
from planetvib.detect import (
    CANDIDATES,
    FEATURE_RULE,
    evaluate,
    feature_columns,
    grouped_folds,
    report_markdown,
    train,
)

# few runs per class in these small tables: the splitter's reduction warning is expected
pytestmark = pytest.mark.filterwarnings("ignore:n_splits=5 reduced")

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
LEVELS = {"none": (0.0,), "mild": (10.0, 30.0), "moderate": (40.0, 60.0), "severe": (70.0, 80.0)}


def make_table(*, runs_per_class=3, windows=6, n_feat=8, sep=3.0, run_offset=0.0, shift=0.0, scale=1.0,
               speeds=(121.0,), snrs=(20.0,), dataset_seeds=(1,), classes=tuple(LEVELS), seed=0,
               prefix="run") -> pd.DataFrame:
    """A feature table of ``runs_per_class`` runs per class, speed, SNR and dataset seed.

    The first three features have a class-dependent mean (``sep`` times the
    class index); ``run_offset`` adds a per-run random offset to every
    feature (a fingerprint of the run); ``shift``/``scale`` move the whole
    table (another kind of data).
    """
    rng = np.random.default_rng(seed)
    rows = []
    r = 0
    for ds in dataset_seeds:
        for speed in speeds:
            for snr in snrs:
                for ci, cls in enumerate(classes):
                    for k in range(runs_per_class):
                        r += 1
                        lvl = LEVELS[cls][k % len(LEVELS[cls])]
                        off = rng.normal(0.0, run_offset, n_feat) if run_offset else np.zeros(n_feat)
                        h = f"{prefix}{seed}-{r:04d}"
                        for w in range(windows):
                            f = rng.normal(0.0, 1.0, n_feat) + off
                            f[:3] += sep * ci
                            f = f * scale + shift
                            row = {"file": f"/data/{h}.mcap", "window": w, "t_start_s": 0.5 * w,
                                   "eccentricity_um": lvl, "severity": cls,
                                   "speed_rad_s": speed * (1.0 + 1e-3 * rng.normal()),
                                   "speed_nominal_rad_s": speed, "load_nm": 100.0, "snr_db": snr,
                                   "snr_nominal_db": snr, "seed": r, "dataset_seed": ds, "scenario_hash": h,
                                   "preset": "paper_compound"}
                            row.update({f"ring2.ax.f{i:03d}": f[i] for i in range(n_feat)})
                            rows.append(row)
    return pd.DataFrame(rows)


def strict_json(text):
    def bad(token):
        raise ValueError(f"not JSON: {token}")
    return json.loads(text, parse_constant=bad)


@pytest.fixture(scope="module")
def table():
    return make_table(runs_per_class=3, windows=4, speeds=(121.0, 378.0), snrs=(10.0, 30.0), dataset_seeds=(1, 2))


@pytest.fixture(scope="module")
def evaluated(table, tmp_path_factory):
    """One grouped evaluation of the separable table, with its report folder."""
    folder = tmp_path_factory.mktemp("report") / "rep"
    return evaluate(table, model="logreg", report_dir=folder), folder


# ---------------------------------------------------------------- feature rule
def test_feature_columns_follow_the_dot_rule():
    df = pd.DataFrame({"file": ["a"], "window": [0], "severity": ["none"], "eccentricity_um": [0.0],
                       "ring2.ax.rms": [1.0], "ring2.alpha_z.mesh1.sb-2c": [np.float32(2.0)],
                       "ring2.ax.flag": [True], "ring2.ax.note": ["x"], "ring2.ax.n": [3]})
    assert feature_columns(df) == ["ring2.ax.rms", "ring2.alpha_z.mesh1.sb-2c", "ring2.ax.n"]
    assert "dot" in FEATURE_RULE


# ---------------------------------------------------------------- grouped folds
def test_grouped_folds_never_share_a_run(table):
    y = table["severity"].to_numpy()
    g = table["scenario_hash"].to_numpy()
    folds = grouped_folds(y, g, n_splits=5, random_state=0)
    assert len(folds) == 5
    tested = np.zeros(len(table), dtype=int)
    for tr, te in folds:
        assert set(g[tr]).isdisjoint(g[te])
        assert set(y[te]) == set(y)              # stratified: every class tested in every fold
        tested[te] += 1
    assert (tested == 1).all()


def test_grouped_folds_reduce_splits_with_a_warning_and_refuse_one_group():
    df = make_table(runs_per_class=2)
    y, g = df["severity"].to_numpy(), df["scenario_hash"].to_numpy()
    with pytest.warns(UserWarning, match="n_splits=5 reduced to 2"):
        folds = grouped_folds(y, g, n_splits=5)
    assert len(folds) == 2
    one = make_table(runs_per_class=1)
    with pytest.raises(ConfigError, match="fewer than two groups"):
        grouped_folds(one["severity"].to_numpy(), one["scenario_hash"].to_numpy())


# ---------------------------------------------------------------- evaluate
def test_separable_set_grouped_figures_and_report_keys(table, evaluated):
    rep, _ = evaluated
    strict_json(json.dumps(rep, allow_nan=False))
    assert rep["classes"] == ["none", "mild", "moderate", "severe"]
    assert rep["grouped_possible"] and rep["reason"] is None
    assert "StratifiedGroupKFold" in rep["splitter"] and "scenario_hash" in rep["splitter"]
    assert rep["balanced_accuracy"] > 0.9 and rep["macro_f1"] > 0.9
    assert rep["leaky"] is True and rep["leaky_balanced_accuracy"] >= rep["balanced_accuracy"]
    cm = np.array(rep["confusion_matrix"])
    assert cm.shape == (4, 4) and cm.sum() == len(table)
    assert cm.sum(axis=1).tolist() == [rep["per_class"][c]["support"] for c in rep["classes"]]
    assert set(rep["per_class"]["mild"]) == {"precision", "recall", "f1", "support"}
    assert rep["mae_um"] is not None and rep["mae_um"] >= 0
    assert [(e["train_speed_rad_s"], e["test_speed_rad_s"]) for e in rep["cross_speed"]] == [(121.0, 378.0),
                                                                                           (378.0, 121.0)]
    assert all(e["balanced_accuracy"] > 0.9 for e in rep["cross_speed"])
    assert list(rep["snr_curve"]) == ["10", "30"]
    h = rep["held_out_seeds"]
    assert h["column"] == "dataset_seed" and sorted(s for f in h["folds"] for s in f["test_seeds"]) == [1, 2]
    # one entry per speed x SNR, each counting its own windows and files
    cond = {(e["speed_rad_s"], e["snr_db"]): e for e in h["by_condition"]}
    assert set(cond) == {(121.0, "10"), (121.0, "30"), (378.0, "10"), (378.0, "30")}
    assert sum(e["n_rows"] for e in cond.values()) == len(table)
    assert all(e["n_files"] == 4 * 3 * 2 and np.array(e["file_confusion_matrix"]).sum() == e["n_files"]
               for e in cond.values())
    assert rep["per_file"]["n_files"] == table["scenario_hash"].nunique()
    assert np.array(rep["per_file"]["confusion_matrix"]).sum() == rep["per_file"]["n_files"]


def test_file_verdicts_are_the_mean_window_probability_argmax():
    """per_file: the class of the highest mean probability over a file's windows, its true class the mode."""
    from planetvib.detect._cv import file_report, per_file
    y = np.array([0, 0, 0, 1, 1, 2])
    groups = np.array(["b", "b", "b", "a", "a", "c"])
    proba = np.array([[0.6, 0.4, 0.0], [0.1, 0.9, 0.0], [0.2, 0.8, 0.0],   # b: mean (0.30, 0.70): class 1
                      [0.0, 0.6, 0.4], [0.0, 0.4, 0.6],                   # a: tie broken to the first (1)
                      [0.1, 0.1, 0.8]])                                   # c: class 2
    ids, yt, yp = per_file(y, proba, groups)
    assert ids.tolist() == ["a", "b", "c"] and yt.tolist() == [1, 0, 2] and yp.tolist() == [1, 1, 2]
    rep = file_report(y, proba, groups, ["x", "y", "z"])
    assert rep["n_files"] == 3 and rep["confusion_matrix"] == [[0, 1, 0], [0, 1, 0], [0, 0, 1]]
    assert rep["balanced_accuracy"] == pytest.approx(2 / 3)


def test_a_run_fingerprint_makes_the_leaky_split_overstate():
    """A per-run random offset on every feature identifies the run: a window-random split lets the model
    look its test windows' runs up, a grouped split does not.  The demonstration that grouping matters."""
    df = make_table(runs_per_class=4, windows=8, n_feat=12, sep=0.3, run_offset=3.0, seed=3)
    rep = evaluate(df, model="logreg")
    assert rep["leaky_balanced_accuracy"] > rep["balanced_accuracy"] + 0.3
    assert rep["leaky_overstatement"] == pytest.approx(rep["leaky_balanced_accuracy"] - rep["balanced_accuracy"])


def test_no_headline_figure_with_one_group_per_class(tmp_path):
    df = make_table(runs_per_class=1, windows=8)
    rep = evaluate(df, model="logreg", report_dir=tmp_path)
    assert rep["grouped_possible"] is False
    assert "fewer than two groups" in rep["reason"] and "'none'" in rep["reason"]
    for k in ("balanced_accuracy", "macro_f1", "mae_um", "confusion_matrix", "per_class", "leaky_balanced_accuracy"):
        assert rep[k] is None
    assert rep["leaky"] is False and any("allow_window_split" in n for n in rep["notes"])
    assert not (tmp_path / "confusion_matrix.png").exists()
    assert "No headline figure" in (tmp_path / "report.md").read_text()

    rep = evaluate(df, model="logreg", allow_window_split=True)
    assert rep["balanced_accuracy"] is None
    assert rep["leaky"] is True and rep["leaky_balanced_accuracy"] is not None
    assert "LEAKY" in rep["leaky_splitter"]


def test_report_files(evaluated):
    rep, folder = evaluated
    png = (folder / "confusion_matrix.png").read_bytes()
    assert png[:8] == PNG_MAGIC
    assert strict_json((folder / "report.json").read_text()) == rep
    md = (folder / "report.md").read_text()
    assert "| balanced accuracy |" in md and "Cross-speed" in md and "| true \\ predicted |" in md
    assert sorted(p.name for p in folder.iterdir()) == ["confusion_matrix.png", "report.json", "report.md"]


def test_evaluate_a_trained_model_refits_its_configuration():
    df = make_table(runs_per_class=3, windows=4, sep=1.0)
    tm = train(df, model="logreg", n_splits=3)
    rep = evaluate(df, model=tm)
    assert rep["model"] == "logreg" and "refitted in every fold" in rep["model_source"]
    assert "chosen by train: named by the user" in rep["model_source"]
    assert rep["classes"] == tm.classes
    again = evaluate(df, model="logreg", n_splits=3)
    assert rep["balanced_accuracy"] == pytest.approx(again["balanced_accuracy"])
    assert rep["confusion_matrix"] == again["confusion_matrix"]


# ---------------------------------------------------------------- train
def test_auto_compares_all_candidates_and_keeps_the_best():
    df = make_table(runs_per_class=3, windows=5, n_feat=6)
    tm = train(df)
    card = tm.card
    cands = card["cv"]["candidates"]
    assert list(cands) == list(CANDIDATES)
    # this table has no pattern labels: the pattern estimator leaves the comparison and says why
    assert "pattern labels" in cands.pop("patterns")["error"]
    best = max(cands.values(), key=lambda c: c["balanced_accuracy_mean"])["balanced_accuracy_mean"]
    assert cands[card["selected_model"]]["balanced_accuracy_mean"] == best
    assert card["selected_by"].startswith("highest mean grouped balanced accuracy")
    assert len(cands["rf"]["balanced_accuracy_folds"]) == card["cv"]["n_splits"] == 3
    strict_json(json.dumps(card, allow_nan=False))


def test_a_model_train_chose_is_reported_as_chosen_not_as_named(table):
    # the demo evaluates the model train chose; its report once said "named by the user"
    tm = train(make_table(runs_per_class=3, windows=3, n_feat=5))
    rep = evaluate(make_table(runs_per_class=3, windows=3, n_feat=5), model=tm)
    assert "chosen by train: highest mean grouped balanced accuracy" in rep["model_source"]
    assert "named by the user" not in report_markdown(rep)


def test_card_fields(table):
    tm = train(table, model="logreg")
    c = tm.card
    for k in ("card_version", "planetvib_version", "sklearn_version", "created", "target", "classes", "bins",
              "feature_names", "group_column", "training_data", "domain", "cv", "evaluation", "selected_model"):
        assert k in c
    assert c["target"] == "severity" and c["classes"] == ["none", "mild", "moderate", "severe"]
    assert c["bins"] == DEFAULT_BINS.to_dict()
    assert c["group_column"] == "scenario_hash"
    td = c["training_data"]
    assert td["rows"] == len(table) and td["groups"] == table["scenario_hash"].nunique()
    assert td["rows_per_class"]["none"] == int((table["severity"] == "none").sum())
    assert td["speeds_rad_s"] == [121.0, 378.0] and td["snrs_db"] == [10.0, 30.0]
    assert td["presets"] == ["paper_compound"]
    assert c["feature_names"] == tm.feature_names == feature_columns(table)
    assert set(c["domain"]["features"]) == set(tm.feature_names)
    assert c["domain"]["features"]["ring2.ax.f000"]["p1"] < c["domain"]["features"]["ring2.ax.f000"]["p99"]
    assert c["regressor"]["mae_um"] is not None


def test_custom_bins_recompute_severity_from_eccentricity(table):
    bins = SeverityBins(names=("ok", "faulty"), edges_um=(0.0, 35.0), ranges_um=((0.0, 30.0), (40.0, 80.0)))
    tm = train(table, model="logreg", bins=bins)          # the table's 'severity' column has the default names
    assert tm.classes == ["ok", "faulty"]
    assert tm.card["bins"]["names"] == ["ok", "faulty"]
    pred = tm.predict(table)
    truth = np.where(table["eccentricity_um"] >= 35.0, "faulty", "ok")
    assert (pred["class"].to_numpy() == truth).mean() > 0.9


def test_users_recordings_target_and_group_columns():
    df = make_table(runs_per_class=3, windows=5, classes=("none", "severe"))
    df = df.drop(columns=["eccentricity_um", "severity", "scenario_hash", "speed_nominal_rad_s", "snr_nominal_db"])
    df["condition"] = np.where(df["ring2.ax.f000"].groupby(df["file"]).transform("mean") > 1.5, "worn", "healthy")
    df["machine"] = "rig-A"
    tm = train(df, target="condition", model="logreg")
    assert tm.classes == ["healthy", "worn"] and tm.regressor is None
    assert tm.card["group_column"] == "file" and tm.card["bins"] is None
    res = tm.score_table(df)
    assert all(r["eccentricity_um"] is None for r in res)
    with pytest.raises(ConfigError, match=r"target: got 'wear'.*condition"):
        train(df, target="wear")
    with pytest.raises(ConfigError, match="at least two classes"):
        train(df, target="machine")
    df["load"] = np.random.default_rng(0).normal(size=len(df))
    with pytest.raises(ConfigError, match="float column with at most 20 distinct values"):
        train(df, target="load")


def test_a_severity_column_without_eccentricity_is_taken_as_given():
    df = make_table(runs_per_class=2, windows=4, classes=("none", "moderate", "severe"))
    df["eccentricity_um"] = np.nan                         # users' labels: a class, no µm
    tm = train(df, model="logreg")
    assert tm.classes == ["none", "moderate", "severe"] and tm.regressor is None
    assert tm.card["bins"] is None and "as given" in tm.card["target_source"]


def test_bad_tables():
    df = make_table(runs_per_class=2, windows=4)
    with pytest.raises(ConfigError, match="at least one feature column"):
        train(df[[c for c in df.columns if "." not in c]])
    nan = df.copy()
    nan["ring2.ay.dead"] = np.nan
    nan["ring2.ay.const"] = 1.0
    nan.loc[0, "ring2.ax.f001"] = np.inf
    with pytest.warns(UserWarning, match="1 NaN in every row .*ring2.ay.dead.*1 constant"):
        tm = train(nan, model="logreg")
    assert "ring2.ay.dead" not in tm.feature_names and tm.card["dropped_features"]["nan_only"] == ["ring2.ay.dead"]
    assert np.isfinite(tm.predict(nan)["prob_none"]).all()
    allnan = df.copy()
    allnan[feature_columns(df)] = np.nan
    with pytest.raises(ConfigError, match="every feature column is"):
        train(allnan)
    with pytest.raises(ConfigError, match="model: got 'xgboost'"):
        train(df, model="xgboost")


def test_one_group_per_class_trains_the_default_and_says_so():
    df = make_table(runs_per_class=1, windows=6)
    with pytest.warns(UserWarning, match="grouped cross-validation is impossible"):
        tm = train(df)
    assert tm.card["selected_model"] == "rf" and tm.card["selected_by"].startswith("default")
    assert tm.card["cv"]["grouped_possible"] is False and "fewer than two groups" in tm.card["cv"]["reason"]


@pytest.fixture(scope="module")
def hard_evaluated():
    """A table whose classes overlap, so that some windows and files are misclassified."""
    t = make_table(runs_per_class=6, windows=4, sep=0.7, run_offset=0.5, dataset_seeds=(1, 2), seed=3)
    return t, evaluate(t, model="logreg")


@pytest.mark.parametrize("which", ["separable", "hard"])
def test_per_level_breaks_the_out_of_fold_verdicts_down_by_eccentricity(which, table, evaluated, hard_evaluated):
    rep = evaluated[0] if which == "separable" else hard_evaluated[1]
    table = table if which == "separable" else hard_evaluated[0]
    if which == "hard":
        assert 0.3 < rep["balanced_accuracy"] < 0.95 and rep["per_file"]["balanced_accuracy"] < 1.0
    levels = sorted(table["eccentricity_um"].unique())
    pl = rep["per_level"]
    assert [e["eccentricity_um"] for e in pl] == levels
    for e in pl:
        at = table["eccentricity_um"] == e["eccentricity_um"]
        assert e["n_rows"] == int(at.sum()) and e["n_files"] == table.loc[at, "scenario_hash"].nunique()
        assert e["true_class"] == DEFAULT_BINS.classify(e["eccentricity_um"])
        assert sum(e["predicted_windows"]) == e["n_rows"]
        correct = e["predicted_windows"][rep["classes"].index(e["true_class"])]
        assert e["window_accuracy"] == pytest.approx(correct / e["n_rows"])
        assert 0.0 <= e["file_accuracy"] <= 1.0
    # the level rows add up to the confusion matrix, class by class
    cm = np.zeros((4, 4), dtype=int)
    for e in pl:
        cm[rep["classes"].index(e["true_class"])] += e["predicted_windows"]
    assert cm.tolist() == rep["confusion_matrix"]
    # files: the level counts add up to the file confusion matrix's diagonal
    correct_files = sum(round(e["file_accuracy"] * e["n_files"]) for e in pl)
    assert correct_files == int(np.trace(rep["per_file"]["confusion_matrix"]))
    md = report_markdown(rep)
    assert "## Per eccentricity level" in md and f"| {levels[-1]:g} | severe |" in md


def test_per_level_is_none_without_binned_eccentricity(table):
    t = table.drop(columns=["eccentricity_um"]).assign(kind=lambda d: d["severity"])
    rep = evaluate(t, model="logreg", target="kind")
    assert rep["per_level"] is None and "Per eccentricity level" not in report_markdown(rep)
