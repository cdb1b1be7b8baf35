"""Grouped evaluation of a model configuration, and its report files."""
from __future__ import annotations

import json
import math
import sys
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from sklearn.base import clone
from sklearn.model_selection import GroupKFold

from planetvib import vocab
from planetvib.errors import ConfigError
from planetvib.labels import DEFAULT_BINS, SeverityBins

from . import _cv
from ._candidates import CANDIDATES, DEFAULT_MODEL, make_classifier
from ._model import TrainedModel, _check_model_arg, _check_select, _regression_target, _splitter_text, \
    best_candidate, compare_candidates, estimator_name, make_candidate, regressor_for
from ._sensors import SENSOR_SETS, SENSOR_WORDS, SET_HEADS, _families, select_sensors, sensor_columns, \
    sensor_needs, sensor_of
from ._speed import Arm, check_band, check_bins, figure_text, has_speed_plot, plan_speed, plot_speed, \
    require_speeds, speed_markdown, speed_report
from ._table import MAX_FLOAT_CLASSES, Prepared, feature_columns, finite_or_nan, prepare

__all__ = ["evaluate", "plot_speed"]


def _jsonable(obj):
    """numpy scalars to Python, NaN/inf to None, recursively (strict JSON)."""
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _jsonable(obj.tolist())
    if isinstance(obj, (bool, np.bool_)):
        return bool(obj)
    if isinstance(obj, (int, np.integer)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        return float(obj) if math.isfinite(obj) else None
    return obj


def _bins_from_card(d) -> SeverityBins | None:
    if not d:
        return None
    return SeverityBins(names=tuple(d["names"]), edges_um=tuple(float(e) for e in d["edges_um"]),
                        ranges_um=tuple(tuple(float(x) for x in r) for r in d["ranges_um"]))


def _group_level(rows: pd.DataFrame, col: str, groups: np.ndarray, transform=None) -> np.ndarray | None:
    """Per row, the most common value of ``col`` in its group (so a group is never split)."""
    if col not in rows.columns:
        return None
    v = pd.to_numeric(rows[col], errors="coerce")
    if v.notna().sum() == 0:
        return None
    s = pd.Series(v.to_numpy(dtype=float), index=groups)
    if transform == "median":
        level = s.groupby(level=0).median()
    else:
        level = s.groupby(level=0).agg(lambda x: x.mode().iloc[0] if x.notna().any() else np.nan)
    return level.reindex(groups).to_numpy(dtype=float)


def _fmt(v: float) -> str:
    return f"{v:g}"


def _speed_levels(p: Prepared) -> tuple[str, np.ndarray] | None:
    """Per row, its group's nominal speed (rad/s) and the column it came from; None without one."""
    if "speed_nominal_rad_s" in p.rows.columns and p.rows["speed_nominal_rad_s"].notna().any():
        speed = _group_level(p.rows, "speed_nominal_rad_s", p.groups)
        return "speed_nominal_rad_s", np.round(speed, 1)
    speed = _group_level(p.rows, "speed_rad_s", p.groups, transform="median")
    if speed is None:
        return None
    return "speed_rad_s", np.array([float(f"{v:.2g}") if np.isfinite(v) else np.nan for v in speed])


def _snr_keys(p: Prepared) -> tuple[str | None, np.ndarray | None, list[str]]:
    """Per row, its SNR as a key ("20", "noise-free"), the column, and the keys in order."""
    for col in ("snr_nominal_db", "snr_db"):
        if col in p.rows.columns:
            break
    else:
        return None, None, []
    v = pd.to_numeric(p.rows[col], errors="coerce").to_numpy(dtype=float)
    if col == "snr_db":
        v = np.round(v)
    keys = np.array(["noise-free" if not np.isfinite(x) else _fmt(x) for x in v], dtype=object)
    uniq = pd.unique(keys)
    finite = sorted((float(k) for k in uniq if k != "noise-free"))
    return col, keys, [_fmt(k) for k in finite] + (["noise-free"] if "noise-free" in uniq else [])


def _by_condition(p: Prepared, proba: np.ndarray, idx: np.ndarray) -> list[dict]:
    """Window- and file-level figures of the rows ``idx`` for each (speed, SNR) present."""
    sp = _speed_levels(p)
    speed = sp[1] if sp is not None else np.full(len(p.y), np.nan)
    _, snr, order = _snr_keys(p)
    if snr is None:
        snr, order = np.full(len(p.y), "", dtype=object), [""]
    pred = proba.argmax(axis=1)
    out = []
    for v in np.unique(speed[idx]) if np.isfinite(speed[idx]).any() else [np.nan]:
        for k in order:
            sel = idx[((speed[idx] == v) | (np.isnan(v) & np.isnan(speed[idx]))) & (snr[idx] == k)]
            if not len(sel):
                continue
            w = _cv.scores(p.y[sel], pred[sel])
            f = _cv.file_report(p.y[sel], proba[sel], p.groups[sel], p.classes)
            out.append({"speed_rad_s": None if np.isnan(v) else float(v), "snr_db": k or None,
                        "n_rows": int(len(sel)), "n_files": f["n_files"],
                        "balanced_accuracy": w["balanced_accuracy"], "macro_f1": w["macro_f1"],
                        "file_balanced_accuracy": f["balanced_accuracy"],
                        "file_confusion_matrix": f["confusion_matrix"]})
    return out


def _per_level(p: Prepared, proba: np.ndarray) -> list[dict] | None:
    """Out-of-fold verdicts broken down by eccentricity level (µm), when the classes are bins of it.

    A class pools several levels (mild is 10–30 µm by default); this says
    where inside a class the detector errs, which is where an engineer
    would move a bin edge or add data.  For each level present (at most
    ``MAX_FLOAT_CLASSES`` distinct values, else None): the true class, the
    window and file counts, the fraction correct of each, and the windows'
    predicted classes as counts in the order of ``classes``.  A file's
    verdict is :func:`planetvib.detect._cv.per_file`'s, as ``score`` gives it.
    """
    e = p.eccentricity_um
    if p.bins is None or e is None or not np.isfinite(e).all():
        return None
    levels = np.unique(e)
    if len(levels) > MAX_FLOAT_CLASSES:
        return None
    pred = proba.argmax(axis=1)
    ids, _, fpred = _cv.per_file(p.y, proba, p.groups)
    verdict = dict(zip(ids.tolist(), fpred.tolist()))
    out = []
    for v in levels:
        sel = np.flatnonzero(e == v)
        true = int(np.bincount(p.y[sel]).argmax())
        files = np.unique(p.groups[sel])
        out.append({"eccentricity_um": float(v), "true_class": p.classes[true],
                    "n_rows": int(len(sel)), "n_files": int(len(files)),
                    "window_accuracy": float(np.mean(pred[sel] == p.y[sel])),
                    "file_accuracy": float(np.mean([verdict[g] == true for g in files.tolist()])),
                    "predicted_windows": np.bincount(pred[sel], minlength=len(p.classes)).astype(int).tolist()})
    return out


@dataclass
class SeedSplit:
    """The held-out-seed folds: rows with a dataset seed, folds over the seed, per row its seed."""

    column: str
    seed: np.ndarray                              # (n,) the group's dataset seed, NaN where unknown
    idx: np.ndarray                               # rows with a seed
    folds: list[tuple[np.ndarray, np.ndarray]]    # (train, test) row indices
    splitter: str


def _seed_split(p: Prepared) -> SeedSplit | None:
    """GroupKFold over ``dataset_seed``, None without two seeds.

    The seed is taken per group (its most common value), so the windows of
    one run share it and a run is never on both sides of a fold.
    """
    col = vocab.LABEL_DATASET_SEED
    seed = _group_level(p.rows, col, p.groups)
    if seed is None:
        return None
    ok = np.isfinite(seed)
    values = np.unique(seed[ok])
    if len(values) < 2:
        return None
    idx = np.flatnonzero(ok)
    k = min(5, len(values))
    folds = [(idx[tr], idx[te]) for tr, te in GroupKFold(n_splits=k).split(idx, groups=seed[idx])]
    return SeedSplit(column=col, seed=seed, idx=idx, folds=folds,
                     splitter=f"GroupKFold(n_splits={k}) over {col}: train on some seeds, test on the others")


def _seed_figures(p: Prepared, split: SeedSplit, proba: np.ndarray) -> dict:
    """Pooled, per-fold, file-level and per-condition figures of held-out-seed probabilities."""
    pred = proba.argmax(axis=1)
    out_folds = []
    for _, te in split.folds:
        s = _cv.scores(p.y[te], pred[te])
        out_folds.append({"test_seeds": [int(v) if float(v).is_integer() else float(v)
                                         for v in np.unique(split.seed[te])],
                          "n_test": int(len(te)), **s})
    idx = split.idx
    pooled = _cv.scores(p.y[idx], pred[idx])
    files = _cv.file_report(p.y[idx], proba[idx], p.groups[idx], p.classes)
    return {"folds": out_folds, **pooled, "file_balanced_accuracy": files["balanced_accuracy"],
            "n_files": files["n_files"], "by_condition": _by_condition(p, proba, idx)}


def _held_out_seeds(p: Prepared, est, X, split: SeedSplit | None, *, n_jobs) -> tuple[dict | None, np.ndarray | None]:
    """The held-out-seed report and its out-of-fold probabilities (None, None without seeds)."""
    if split is None:
        return None, None
    proba = _cv.oof_proba(est, X, _cv.fit_target(est, p), split.folds, len(p.classes), n_jobs=n_jobs)
    return {"column": split.column, "splitter": split.splitter, **_seed_figures(p, split, proba)}, proba


def _narrow(est, n_features: int):
    """``est`` for a table of ``n_features`` columns: a feature selection of more keeps them all."""
    select = getattr(est, "named_steps", {}).get("select")
    k = getattr(select, "k", "all")
    if k != "all" and int(k) >= n_features:
        return clone(est).set_params(select__k="all")
    return est


def _check_sets(sensor_sets) -> tuple[str, ...]:
    if sensor_sets is None:
        return SENSOR_SETS
    if isinstance(sensor_sets, str) or not all(s in SENSOR_SETS for s in sensor_sets) \
            or len(set(sensor_sets)) != len(sensor_sets):
        raise ConfigError("sensor_sets", sensor_sets, f"None (all of {list(SENSOR_SETS)}) or a list of distinct "
                                                      "names from it; [] for no comparison")
    return tuple(sensor_sets)


def _kinds_reason(df: pd.DataFrame) -> str | None:
    """Why the sensor sets cannot be compared on this table (one kind of sensor), None when they can."""
    names = feature_columns(df)
    kinds = [k for k in ("accel", "encoders") if any(sensor_of(n) == k for n in names)]
    if len(kinds) >= 2:
        return None
    only = SENSOR_WORDS[kinds[0]] if kinds else "no sensor"
    return (f"the table has features of the {only} only; the side-by-side comparison needs accelerometer and "
            "shaft-encoder (enc.*, te.*) features")


@dataclass
class SetColumns:
    """The table prepared on every feature, and each sensor set's columns of it."""

    q: Prepared
    cols: dict[str, list[int]]

    def names(self, s: str) -> list[str]:
        return [self.q.feature_names[i] for i in self.cols[s]]


def _set_columns(p: Prepared, df: pd.DataFrame, *, sets, prepare_args: dict) -> SetColumns | str:
    """Every feature of the table prepared as the main figure's rows, and each set's columns (or why not)."""
    with warnings.catch_warnings():
        # the main figure has said it already (unlabelled rows, useless columns)
        warnings.simplefilter("ignore", UserWarning)
        q = prepare(df, feature_names=feature_columns(df), drop_useless=True, **prepare_args)
    if not (np.array_equal(q.y, p.y) and np.array_equal(q.groups, p.groups)):   # pragma: no cover - same rows
        return "the rows of the full feature table differ from the main figure's"
    # the shared features (the measured input speed) belong to every set
    return SetColumns(q=q, cols={s: [i for i, n in enumerate(q.feature_names)
                                     if s == "all" or sensor_of(n) in (s, "shared")] for s in sets})


def _sensor_sets(p: Prepared, sc: SetColumns | None, reason: str | None, est, reg_est, split: SeedSplit | None,
                 main_proba, *, sets, n_jobs, progress, notes: list) -> dict | None:
    """The held-out-seed figures of ``est``'s configuration refitted on each sensor set's columns.

    Every set is scored on the same held-out-seed folds (``split``) as
    :func:`_held_out_seeds`, so the columns of the report differ only by the
    features; a set whose columns are those of the main figure reuses its
    out-of-fold probabilities.  The regressor (µm) is refitted on the same
    folds.
    """
    if not sets:
        return None
    if reason is not None:
        notes.append(f"sensor_sets: none, {reason}")
        return None
    if split is None:
        notes.append("sensor_sets: none, the comparison is over held-out dataset seeds and the table has "
                     f"fewer than two values of {vocab.LABEL_DATASET_SEED}")
        return None
    q = sc.q
    ecc = _regression_target(q)
    reg_target = _cv.regression_target(reg_est, q) if reg_est is not None else None
    K = len(q.classes)
    out = {}
    for s in sets:
        cols = sc.cols[s]
        fnames = sc.names(s)
        entry: dict[str, Any] = {"n_features": len(cols), "families": _families(sensor_needs(fnames)),
                                 "splitter": split.splitter}
        if not cols:
            entry.update({"balanced_accuracy": None, "macro_f1": None, "file_balanced_accuracy": None,
                          "mae_um": None, "folds": [], "by_condition": [],
                          "reason": f"no {s} feature varies between the rows"})
            out[s] = entry
            continue
        X = finite_or_nan(q.X[:, cols])
        if main_proba is not None and fnames == list(p.feature_names):
            proba = main_proba
        else:
            proba = _cv.oof_proba(_narrow(est, len(cols)), X, _cv.fit_target(est, q), split.folds, K,
                                  n_jobs=n_jobs)
        entry.update(_seed_figures(q, split, proba))
        entry["mae_um"] = None
        if ecc is not None and reg_target is not None:
            rp = _cv.oof_regression(reg_est, X, reg_target, split.folds, n_jobs=n_jobs)
            ok = np.isfinite(rp) & np.isfinite(ecc)
            entry["mae_um"] = float(np.mean(np.abs(rp[ok] - ecc[ok]))) if ok.any() else None
        out[s] = entry
        if progress:
            print(f"[planetvib evaluate] sensors {s}: held-out-seed balanced accuracy "
                  f"{entry['balanced_accuracy']:.3f} ({len(cols)} features)", file=sys.stderr, flush=True)
    notes.append("sensor_sets: the same model configuration refitted on the features of each sensor set "
                 "(accel: the vibration channels; encoders: enc.* and te.*; all: both), scored on the same "
                 "held-out dataset seeds as held_out_seeds (no seed, so no run, on both sides of a fold)")
    return out


def _speed_arms(p: Prepared, sc: SetColumns | None, est) -> tuple[Arm, dict[str, Arm] | None]:
    """The main feature set and (with both kinds of sensor) each sensor set, for the speed figures."""
    main = Arm(X=finite_or_nan(p.X), est=est, n_features=len(p.feature_names),
               families=_families(sensor_needs(p.feature_names)))
    if sc is None:
        return main, None
    arms = {}
    for s, cols in sc.cols.items():
        fnames = sc.names(s)
        if not cols:
            arms[s] = Arm(X=None, est=None, n_features=0, families=[],
                          reason=f"no {s} feature varies between the rows")
            continue
        arms[s] = Arm(X=finite_or_nan(sc.q.X[:, cols]), est=_narrow(est, len(cols)), n_features=len(cols),
                      families=_families(sensor_needs(fnames)), same_as_main=fnames == list(p.feature_names))
    return main, arms


#: ``cross_speed`` (every ordered pair of speeds) only up to this many speeds: beyond, the pairs grow as
#: the square of the speeds and say less than ``held_out_speeds`` / ``leave_speed_out`` (issue 15).
CROSS_SPEED_MAX_LEVELS = 4


def _cross_speed(p: Prepared, est, X, *, n_jobs, notes: list | None = None) -> list[dict] | None:
    sp = _speed_levels(p)
    if sp is None:
        return None
    col, speed = sp
    values = np.unique(speed[np.isfinite(speed)])
    if len(values) < 2:
        return None
    if len(values) > CROSS_SPEED_MAX_LEVELS:
        if notes is not None:
            notes.append(f"cross_speed: none, the table has {len(values)} speeds ({col}), more than "
                         f"{CROSS_SPEED_MAX_LEVELS}: evaluate over a speed range with held_out_speeds or "
                         "leave_speed_out instead")
        return None
    out = []
    for a in values:
        for b in values:
            if a == b:
                continue
            tr, te = np.flatnonzero(speed == a), np.flatnonzero(speed == b)
            entry: dict[str, Any] = {"train_speed_rad_s": float(a), "test_speed_rad_s": float(b),
                                     "speed_column": col, "n_train": int(len(tr)), "n_test": int(len(te))}
            if len(np.unique(p.y[tr])) < 2:
                entry.update({"balanced_accuracy": None, "macro_f1": None,
                              "reason": f"the rows at {a:g} rad/s hold a single class"})
            else:
                pr = _cv.fit_predict_proba(est, X[tr], _cv.fit_target(est, p)[tr], X[te],
                                           len(p.classes)).argmax(axis=1)
                entry.update(_cv.scores(p.y[te], pr))
            out.append(entry)
    return out


def _snr_curve(p: Prepared, pred: np.ndarray) -> tuple[str | None, dict | None]:
    col, keys, order = _snr_keys(p)
    if col is None or len(order) < 2:
        return col, None
    return col, {k: _cv.scores(p.y[keys == k], pred[keys == k])["balanced_accuracy"] for k in order}


def evaluate(df: pd.DataFrame, *, model: str | TrainedModel = "auto", target: str | None = None,
             group: str | None = None, bins: SeverityBins | None = None, feature_select: int | None = None,
             n_splits: int = 5, sensors: str = "all", sensor_sets=None, held_out_speeds=None,
             leave_speed_out: bool | int = False, allow_window_split: bool = False, report_dir=None,
             random_state: int = 0, n_jobs: int = 1, progress: bool = False) -> dict:
    """Grouped evaluation of a model configuration on a feature table.

    Every headline figure comes from out-of-fold predictions of
    :class:`~sklearn.model_selection.StratifiedGroupKFold` with the run (or
    recording) as the group, so no run is ever in both the training and the
    test rows (scikit-learn user guide, "Cross-validation iterators for
    grouped data").  Beside it, the same configuration under a
    window-random :class:`~sklearn.model_selection.StratifiedKFold` shows
    how much a leaky split would overstate.

    Parameters
    ----------
    df : pandas.DataFrame
        A feature table (see :func:`~planetvib.detect.train`).
    model : {"auto", "logreg", "rf", "hgb", "svm", "patterns"} or TrainedModel
        A candidate name; ``"auto"`` compares the candidates on the grouped
        folds and reports the best (its figure is slightly optimistic, since
        the choice was made on the same folds: the report says so); a
        :class:`TrainedModel` means *its configuration*: its pipeline (and
        regressor) is refitted in every fold on the table's rows, with its
        feature names, target, bins and group column as defaults.  The
        fitted model itself is not scored.
    target, group, bins, feature_select, n_splits, random_state, n_jobs, progress
        As in :func:`~planetvib.detect.train` (``target`` defaults to
        ``"severity"``, or the model's target).
    sensors : {"all", "accel", "encoders"}
        The sensor set of the main figures, as in
        :func:`~planetvib.detect.train`; with a :class:`TrainedModel`, the
        model's features of that set.
    sensor_sets : sequence of str, optional
        The sensor sets compared side by side under ``sensor_sets`` (default
        None: ``("accel", "encoders", "all")``; ``()`` for none).  Each set
        refits the same configuration (the selected candidate for
        ``"auto"``) on the table's features of that set, on the held-out
        dataset-seed folds of ``held_out_seeds``.  Only when the table has
        both accelerometer and encoder features and two dataset seeds
        (otherwise None, and a note says why).
    held_out_speeds : (float, float), optional
        ``(lo, hi)`` in rad/s, ``0 <= lo < hi``: the same configuration
        trained on the runs whose speed lies outside ``[lo, hi]`` and tested
        on the runs inside (interpolation when training runs lie on both
        sides, else extrapolation), under ``speed["held_out"]``.  A run's
        speed is the median of its rows' measured ``input.speed_rad_s``,
        else of the label ``speed_rad_s``, else of ``speed_nominal_rad_s``
        (:func:`planetvib.detect._speed.run_speeds`), so a run is never on
        both sides.
    leave_speed_out : bool or int
        ``True`` (6 bins, :data:`~planetvib.detect._speed.LEAVE_SPEED_OUT_BINS`)
        or a number of bins >= 2: the runs binned by speed (equal-width
        bins over their speeds, or one bin per distinct speed when there
        are no more than the bins; empty bins left out), each bin held out
        in turn and the configuration trained on the others, under
        ``speed["leave_speed_out"]``.
    allow_window_split : bool
        When grouped cross-validation is impossible (a class with fewer than
        two groups), report the window-random figure anyway, labelled leaky.
        When it is possible, the leaky figure is always reported beside the
        grouped one.
    report_dir : path, optional
        Write ``confusion_matrix.png`` (when there is a headline figure),
        ``speed.png`` (with a speed evaluation: :func:`plot_speed`),
        ``report.json`` and ``report.md`` there, each atomically.

    Returns
    -------
    dict
        JSON-serialisable (strict: no NaN).  Keys: ``classes``, ``target``,
        ``group_column``, ``n_rows``, ``n_groups``, ``model``,
        ``model_source``, ``grouped_possible``, ``reason`` (None when
        possible), ``splitter``, ``n_splits``, ``balanced_accuracy``
        (pooled out-of-fold), ``balanced_accuracy_folds``, ``macro_f1``,
        ``mae_um`` (µm, None without ``eccentricity_um``),
        ``confusion_matrix`` (rows true, columns predicted, in the order of
        ``classes``), ``per_class`` ({class: {precision, recall, f1,
        support}}), ``per_file`` (the same out-of-fold predictions as file
        verdicts, the class of the highest mean window probability as
        ``planetvib score`` gives it: ``balanced_accuracy``, ``macro_f1``,
        ``n_files``, ``confusion_matrix``), ``per_level`` (the same
        predictions per eccentricity level when the classes are bins of
        ``eccentricity_um``: ``eccentricity_um``, ``true_class``,
        ``n_rows``, ``n_files``, ``window_accuracy``, ``file_accuracy``,
        ``predicted_windows`` as counts in the order of ``classes``; None
        otherwise), ``candidates`` (for ``"auto"``),
        ``held_out_seeds`` (None without two ``dataset_seed`` values; its
        ``by_condition`` lists window- and file-level figures per speed and
        SNR), ``sensors`` (the set of the main figures), ``n_features``,
        ``sensor_sets`` ({set: {``n_features``, ``families``, ``splitter``,
        ``balanced_accuracy``, ``macro_f1``, ``file_balanced_accuracy``,
        ``n_files``, ``mae_um``, ``folds``, ``by_condition``}} as in
        ``held_out_seeds``, in the order of ``sensor_sets``; None when the
        table has one kind of sensor or one seed), ``cross_speed`` (list of
        ``{train_speed_rad_s, test_speed_rad_s, balanced_accuracy, macro_f1,
        n_train, n_test}``, both ways, None with one speed or more than
        :data:`CROSS_SPEED_MAX_LEVELS`: see ``speed``), ``snr_column``
        and ``snr_curve`` ({snr_db: balanced_accuracy}, "noise-free" for
        NaN; None with one SNR), ``leaky_balanced_accuracy``,
        ``leaky_macro_f1``, ``leaky_splitter``, ``leaky`` (True when a leaky
        figure is given), ``leaky_overstatement`` (leaky minus grouped),
        ``speed`` (below), ``notes``.  Without grouped CV every headline
        figure is None.

        ``speed`` is ``{"source", "n_runs", "n_runs_without_speed",
        "held_out", "leave_speed_out", "speed_bins"}``, every value None
        without ``held_out_speeds`` and ``leave_speed_out``.  ``held_out``:
        ``band_rad_s``, ``kind`` ("interpolation" or "extrapolation"),
        ``extrapolation``, ``train_speed_range_rad_s``,
        ``test_speed_range_rad_s``, ``train_speeds_rad_s``,
        ``test_speeds_rad_s`` (the distinct run speeds to 0.1 rad/s), ``n_train_runs``, ``n_test_runs``,
        ``n_train_rows``, ``n_test_rows``, ``train_runs`` and ``test_runs``
        (the group names), ``sensors``, ``n_features``; the test windows'
        ``balanced_accuracy``, ``macro_f1``, ``confusion_matrix``,
        ``per_class`` and the file verdicts' ``file_balanced_accuracy``,
        ``file_macro_f1``, ``n_files``, ``file_confusion_matrix``;
        ``by_speed`` (the test runs in speed bins: ``lo_rad_s``, ``hi_rad_s``,
        ``centre_rad_s``, ``speed_rad_s`` (the median run speed),
        ``n_runs``, ``n_rows``, ``balanced_accuracy``, ``macro_f1``,
        ``file_balanced_accuracy``, ``n_files``); ``sensor_sets`` (the same
        figures per sensor set, in the order of ``sensor_sets``, when the
        table has accelerometer and encoder features; else None).
        ``leave_speed_out``: one entry per bin, ``bin``, ``lo_rad_s``,
        ``hi_rad_s``, ``centre_rad_s``, ``speed_rad_s``,
        ``run_speed_range_rad_s``, ``n_runs``, ``n_rows``, ``test_runs``,
        ``n_train_runs``, ``train_speed_range_rad_s``, ``extrapolation``
        (a test speed beyond every training speed), ``balanced_accuracy``,
        ``macro_f1``, ``file_balanced_accuracy``, ``n_files``, ``reason``
        (why the figures are None: one class to train on), ``sensor_sets``.
        ``speed_bins``: ``n_bins``, ``rule``, ``edges_rad_s``.

    Raises
    ------
    ConfigError
        Besides the arguments of :func:`~planetvib.detect.train`: a
        malformed ``held_out_speeds`` or ``leave_speed_out``; a band with no
        run inside or outside it (or one class outside it); runs whose
        speeds fall in one bin; a table without speeds.  All before any
        model is fitted.

    Examples
    --------
    Six recordings of a rig, four windows each, labelled by a ``condition``
    column of the user's labels; the recording (``file``) is the group:

    >>> import numpy as np
    >>> import pandas as pd
    >>> rng = np.random.default_rng(0)
    >>> table = pd.DataFrame({"file": np.repeat([f"rig{i}.csv" for i in range(6)], 4),
    ...                       "condition": ["healthy"] * 12 + ["worn"] * 12})
    >>> table["ring2.tan0.rms"] = np.where(table["condition"] == "worn", 2.0, 1.0) + rng.normal(0.0, 0.2, 24)
    >>> table["ring2.tan0.kurtosis"] = rng.normal(3.0, 0.2, 24)
    >>> rep = evaluate(table, model="logreg", target="condition", n_splits=3)
    >>> rep["classes"], rep["group_column"], rep["n_splits"]
    (['healthy', 'worn'], 'file', 3)
    >>> round(rep["balanced_accuracy"], 3), rep["confusion_matrix"], rep["per_file"]["balanced_accuracy"]
    (0.958, [[12, 0], [1, 11]], 1.0)
    >>> print(rep["splitter"])
    StratifiedGroupKFold(n_splits=3, shuffle=True, random_state=0) with 'file' as the group: no group in both
    the training and the test rows of a fold

    A simulated dataset's table (``eccentricity_um``, ``dataset_seed``,
    speeds) adds the severity classes, the regressor's ``mae_um``, the
    held-out seeds and, asked for, the speed figures:

    >>> rep = evaluate(features, model="auto", leave_speed_out=True,
    ...                report_dir="report")  # doctest: +SKIP
    """
    band = check_band(held_out_speeds)
    n_bins = check_bins(leave_speed_out)
    require_speeds(df, band=band, n_bins=n_bins)
    if isinstance(model, TrainedModel):
        card = model.card
        target = target or card.get("target", "severity")
        bins = bins if bins is not None else _bins_from_card(card.get("bins"))
        if group is None and card.get("group_column") in df.columns:
            group = card["group_column"]
        select_sensors([], sensors)
        names = select_sensors(model.feature_names, sensors)
        if not names:
            raise ConfigError("sensors", sensors, "a sensor set the model has features of: "
                              + ", ".join(repr(k) for k in list(sensor_needs(model.feature_names)) + ["all"]))
        prepare_args = {"target": target, "group": group, "bins": bins}
        p = prepare(df, feature_names=names, drop_useless=False, **prepare_args)
        est = model.classifier
        reg_est = model.regressor
        name = card.get("selected_model") or estimator_name(model.classifier)
        how = card.get("selected_by")
        source = ("the configuration of the given model" + (f" (chosen by train: {how})" if how else "")
                  + ": its pipeline is refitted in every fold on this table; the fitted model itself is not scored")
        if feature_select is not None:
            raise ConfigError("feature_select", feature_select, "None when model is a TrainedModel",
                              hint="the model's pipeline already fixes its feature selection")
        k_sel = None
    else:
        _check_model_arg(model)
        target = target or "severity"
        prepare_args = {"target": target, "group": group, "bins": bins if bins is not None else DEFAULT_BINS}
        p = prepare(df, feature_names=sensor_columns(df, sensors), **prepare_args)
        k_sel = _check_select(feature_select, len(p.feature_names))
        est = None if model == "auto" else make_candidate(model, p, feature_select=k_sel, random_state=random_state)
        reg_est = regressor_for(p, random_state=random_state)
        name = model
        source = "named by the user" if model != "auto" else None
    sets = _check_sets(sensor_sets)
    plan = plan_speed(p, band=band, n_bins=n_bins)     # its errors before any fit
    with _cv.few_threads(len(p.y)):
        rep, est, split, seed_proba = _evaluate(p, est, reg_est, name, source, k_sel=k_sel, n_splits=n_splits,
                                                allow_window_split=allow_window_split,
                                                random_state=random_state, n_jobs=n_jobs, progress=progress)
        rep["sensors"] = sensors
        rep["n_features"] = len(p.feature_names)
        reason = _kinds_reason(df) if sets else None
        sc = None
        if sets and reason is None and (split is not None or plan is not None):
            sc = _set_columns(p, df, sets=sets, prepare_args=prepare_args)
            if isinstance(sc, str):   # pragma: no cover - same rows
                reason, sc = sc, None
        rep["sensor_sets"] = _sensor_sets(p, sc, reason, est, reg_est, split, seed_proba, sets=sets,
                                          n_jobs=n_jobs, progress=progress, notes=rep["notes"])
        main, arms = _speed_arms(p, sc, est)
        rep["speed"] = speed_report(p, plan, main=main, arms=arms, sensors=sensors, n_jobs=n_jobs,
                                    progress=progress)
    if plan is not None:
        rep["notes"].append(
            "speed: the same model configuration trained on the runs outside the held-out speeds (the band, or "
            "each bin in turn) and tested on the runs inside (a run's speed is " + plan.speeds.source
            + "; no run on both sides)"
            + (f"; {rep['speed']['n_runs_without_speed']} runs without a speed are in neither side"
               if rep["speed"]["n_runs_without_speed"] else "")
            + ("; per sensor set as in sensor_sets" if arms else
               (f"; the main sensor set only: {reason}" if reason and sets else ""))
            + ("; the model was chosen on grouped folds over every speed, so these figures are slightly "
               "optimistic" if isinstance(model, str) and model == "auto" else ""))
    rep = _jsonable(rep)
    if report_dir is not None:
        write_report(rep, report_dir)
    return rep


def _empty_report(p: Prepared, name, source, problem: str | None, notes: list[str]) -> dict[str, Any]:
    """The report's keys, every figure None until a step fills it in."""
    return {
        "classes": list(p.classes), "target": p.target, "target_source": p.target_source,
        "group_column": p.group_column, "n_rows": int(len(p.y)), "n_groups": int(p.n_groups),
        "model": name, "model_source": source, "grouped_possible": problem is None, "reason": problem,
        "splitter": None, "n_splits": 0, "balanced_accuracy": None, "balanced_accuracy_folds": None,
        "macro_f1": None, "mae_um": None, "confusion_matrix": None, "per_class": None, "candidates": None,
        "per_file": None, "per_level": None, "held_out_seeds": None, "cross_speed": None, "snr_column": None,
        "snr_curve": None,
        "leaky_balanced_accuracy": None, "leaky_macro_f1": None, "leaky_splitter": None, "leaky": False,
        "leaky_overstatement": None, "notes": notes,
    }


def _warned_folds(p: Prepared, *, n_splits, random_state) -> list:
    """The grouped folds, their warnings (fewer splits than asked) told at the caller of :func:`evaluate`."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        folds = _cv.grouped_folds(p.y, p.groups, n_splits=n_splits, random_state=random_state, classes=p.classes)
    for w in caught:
        # this function, _grouped, _evaluate, evaluate: the fifth frame is evaluate's caller
        warnings.warn(str(w.message), stacklevel=5)
    return folds


def _best_of_candidates(p: Prepared, folds, rep: dict, *, k_sel, random_state, n_jobs, progress):
    """``"auto"``: the candidates compared on the grouped folds; the best and its out-of-fold probabilities."""
    comp = compare_candidates(p, CANDIDATES, folds, feature_select=k_sel, random_state=random_state,
                              n_jobs=n_jobs, progress=progress)
    name = best_candidate(comp["figures"])
    est = make_candidate(name, p, feature_select=k_sel, random_state=random_state)
    rep["candidates"] = {n: f.get("balanced_accuracy_mean") for n, f in comp["figures"].items()}
    rep["model"] = name
    rep["model_source"] = ("auto: the best of " + ", ".join(CANDIDATES) + " on these same folds, so its "
                           "figure is slightly optimistic; name a model for an unbiased figure")
    return est, comp["oof"][name]


def _grouped_mae(p: Prepared, reg_est, X, folds, *, n_jobs) -> float | None:
    """The regressor's out-of-fold mean absolute error (µm) on the grouped folds, None without a target."""
    ecc = _regression_target(p)
    reg_target = _cv.regression_target(reg_est, p) if reg_est is not None else None
    if ecc is None or reg_target is None:
        return None
    rp = _cv.oof_regression(reg_est, X, reg_target, folds, n_jobs=n_jobs)
    ok = np.isfinite(rp) & np.isfinite(ecc)
    return float(np.mean(np.abs(rp[ok] - ecc[ok]))) if ok.any() else None


def _grouped(p: Prepared, est, reg_est, X, rep: dict, *, k_sel, n_splits, random_state, n_jobs, progress):
    """The headline figures from the grouped folds' out-of-fold predictions; returns the estimator scored."""
    folds = _warned_folds(p, n_splits=n_splits, random_state=random_state)
    if est is None:   # "auto": compare, keep the best, reuse its out-of-fold predictions
        est, oof = _best_of_candidates(p, folds, rep, k_sel=k_sel, random_state=random_state, n_jobs=n_jobs,
                                       progress=progress)
    else:
        oof = _cv.oof_proba(est, X, _cv.fit_target(est, p), folds, len(p.classes), n_jobs=n_jobs)
    pred = oof.argmax(axis=1)
    rep.update(_cv.full_report(p.y, pred, p.classes))
    rep["per_file"] = _cv.file_report(p.y, oof, p.groups, p.classes)
    rep["per_level"] = _per_level(p, oof)
    rep["balanced_accuracy_folds"] = _cv.fold_scores(p.y, pred, folds)
    rep["splitter"] = _splitter_text(len(folds), p.group_column, random_state)
    rep["n_splits"] = len(folds)
    rep["notes"].append("balanced_accuracy, macro_f1, per_class and confusion_matrix pool the out-of-fold "
                        "predictions of all folds; balanced_accuracy_folds gives each fold's figure")
    rep["mae_um"] = _grouped_mae(p, reg_est, X, folds, n_jobs=n_jobs)
    rep["snr_column"], rep["snr_curve"] = _snr_curve(p, pred)
    if progress:
        print(f"[planetvib evaluate] {rep['model']}: grouped balanced accuracy {rep['balanced_accuracy']:.3f}",
              file=sys.stderr, flush=True)
    return est


def _leaky(p: Prepared, est, X, rep: dict, *, n_splits, random_state, n_jobs) -> None:
    """The window-random figure beside the grouped one: what a leaky split would claim."""
    wf = _cv.window_folds(p.y, n_splits=n_splits, random_state=random_state)
    lp = _cv.oof_proba(est, X, _cv.fit_target(est, p), wf, len(p.classes), n_jobs=n_jobs).argmax(axis=1)
    s = _cv.scores(p.y, lp)
    rep.update({"leaky_balanced_accuracy": s["balanced_accuracy"], "leaky_macro_f1": s["macro_f1"],
                "leaky": True,
                "leaky_splitter": (f"StratifiedKFold(n_splits={len(wf)}, shuffle=True, random_state="
                                   f"{random_state}) over windows: LEAKY, windows of one run in both the "
                                   "training and the test rows")})
    if rep["balanced_accuracy"] is not None:
        rep["leaky_overstatement"] = s["balanced_accuracy"] - rep["balanced_accuracy"]
    rep["notes"].append("the leaky figure lets the model recognise runs it trained on: it overstates what the "
                        "model does on a new run")


def _evaluate(p: Prepared, est, reg_est, name, source, *, k_sel, n_splits, allow_window_split, random_state,
              n_jobs, progress):
    """The report (not yet JSON), the configuration it settled on, the seed split and its probabilities."""
    X = finite_or_nan(p.X)
    notes: list[str] = []
    _, problem = _cv.grouping_problem(p.y, p.groups, p.classes)
    rep = _empty_report(p, name, source, problem, notes)
    if problem is None:
        est = _grouped(p, est, reg_est, X, rep, k_sel=k_sel, n_splits=n_splits, random_state=random_state,
                       n_jobs=n_jobs, progress=progress)
    else:
        if est is None:
            est = make_classifier(DEFAULT_MODEL, feature_select=k_sel, random_state=random_state)
            rep["model"] = DEFAULT_MODEL
            rep["model_source"] = f"default ({DEFAULT_MODEL}): the candidates cannot be compared without grouped folds"
        notes.append("no headline figure: " + problem)
    if problem is None or allow_window_split:
        _leaky(p, est, X, rep, n_splits=n_splits, random_state=random_state, n_jobs=n_jobs)
    else:
        notes.append("a window-random figure is available with allow_window_split; it would be leaky")
    split = _seed_split(p)
    rep["held_out_seeds"], seed_proba = _held_out_seeds(p, est, X, split, n_jobs=n_jobs)
    rep["cross_speed"] = _cross_speed(p, est, X, n_jobs=n_jobs, notes=notes)
    return rep, est, split, seed_proba


# ------------------------------------------------------------------ report files
def plot_confusion(rep: dict, *, ax=None):
    """The confusion matrix of a report (rows true, columns predicted); returns the figure.

    Parameters
    ----------
    rep : dict
        A report of :func:`evaluate` with a headline figure; the plot reads
        ``classes``, ``confusion_matrix``, ``target``, ``model`` and
        ``balanced_accuracy``.
    ax : matplotlib.axes.Axes, optional
        Draw there; by default on a new :class:`matplotlib.figure.Figure`
        (no pyplot, no window).

    Returns
    -------
    matplotlib.figure.Figure
        Each cell shaded by its fraction of the true class and labelled
        with its count of windows.

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> rep = {"classes": ["healthy", "worn"], "confusion_matrix": [[12, 0], [1, 11]], "target": "condition",
    ...        "model": "logreg", "balanced_accuracy": 0.958}
    >>> fig = plot_confusion(rep)
    >>> print(fig.axes[0].get_title())
    condition (logreg), grouped CV
    balanced accuracy 0.958
    >>> with tempfile.TemporaryDirectory() as folder:
    ...     fig.savefig(Path(folder) / "confusion_matrix.png")
    ...     print(sorted(p.name for p in Path(folder).iterdir()))
    ['confusion_matrix.png']
    """
    from matplotlib.figure import Figure

    cm = np.asarray(rep["confusion_matrix"], dtype=float)
    classes = rep["classes"]
    k = len(classes)
    if ax is None:
        fig = Figure(figsize=(1.1 * k + 2.2, 1.0 * k + 1.6))
        ax = fig.add_subplot()
    else:
        fig = ax.figure
    rows = cm.sum(axis=1, keepdims=True)
    frac = np.divide(cm, rows, out=np.zeros_like(cm), where=rows > 0)
    im = ax.imshow(frac, cmap="Blues", vmin=0.0, vmax=1.0)
    for i in range(k):
        for j in range(k):
            ax.text(j, i, f"{int(cm[i, j])}", ha="center", va="center",
                    color="white" if frac[i, j] > 0.5 else "black")
    ax.set_xticks(range(k), classes, rotation=30, ha="right")
    ax.set_yticks(range(k), classes)
    ax.set_xlabel("predicted")
    ax.set_ylabel("true")
    ax.set_title(f"{rep['target']} ({rep['model']}), grouped CV\nbalanced accuracy {rep['balanced_accuracy']:.3f}",
                 fontsize=10)
    fig.colorbar(im, ax=ax, fraction=0.046, pad=0.04, label="fraction of true class")
    return fig


_f = figure_text


def report_markdown(rep: dict) -> str:
    """The report as Markdown tables: the headline figures, per class, the confusion matrix, then each figure
    the report holds (per level, cross-speed, SNR, held-out seeds, sensor sets, speed) and the notes.

    Examples
    --------
    >>> import numpy as np
    >>> import pandas as pd
    >>> rng = np.random.default_rng(0)
    >>> table = pd.DataFrame({"file": np.repeat([f"rig{i}.csv" for i in range(6)], 4),
    ...                       "condition": ["healthy"] * 12 + ["worn"] * 12})
    >>> table["ring2.tan0.rms"] = np.where(table["condition"] == "worn", 2.0, 1.0) + rng.normal(0.0, 0.2, 24)
    >>> table["ring2.tan0.kurtosis"] = rng.normal(3.0, 0.2, 24)
    >>> rep = evaluate(table, model="logreg", target="condition", n_splits=3)
    >>> print(report_markdown(rep))
    # Evaluation: condition with logreg
    <BLANKLINE>
    - rows: 24, groups (file): 6
    - model: named by the user
    - sensors: all (2 features)
    - splitter: StratifiedGroupKFold(n_splits=3, shuffle=True, random_state=0) with 'file' as the group: ...
    <BLANKLINE>
    | figure | grouped | leaky (window-random) |
    | --- | --- | --- |
    | balanced accuracy | 0.958 | 0.958 |
    | macro-F1 | 0.958 | 0.958 |
    | balanced accuracy of file verdicts (6 files) | 1.000 | |
    ...
    | true \\ predicted | healthy | worn |
    | --- | --- | --- |
    | healthy | 12 | 0 |
    | worn | 1 | 11 |
    ...
    """
    L = [f"# Evaluation: {rep['target']} with {rep['model']}", ""]
    L += [f"- rows: {rep['n_rows']}, groups ({rep['group_column']}): {rep['n_groups']}",
          f"- model: {rep['model_source'] or rep['model']}"]
    if rep.get("sensors") is not None:
        L.append(f"- sensors: {rep['sensors']} ({rep.get('n_features')} features)")
    if not rep["grouped_possible"]:
        L += ["", f"**No headline figure.** {rep['reason']}."]
    else:
        L += [f"- splitter: {rep['splitter']}", "",
              "| figure | grouped | leaky (window-random) |", "| --- | --- | --- |",
              f"| balanced accuracy | {_f(rep['balanced_accuracy'])} | {_f(rep['leaky_balanced_accuracy'])} |",
              f"| macro-F1 | {_f(rep['macro_f1'])} | {_f(rep['leaky_macro_f1'])} |"]
        if rep["mae_um"] is not None:
            L.append(f"| MAE eccentricity (µm) | {_f(rep['mae_um'], 2)} | |")
        if rep.get("per_file"):
            L.append(f"| balanced accuracy of file verdicts ({rep['per_file']['n_files']} files) | "
                     f"{_f(rep['per_file']['balanced_accuracy'])} | |")
        L += ["", "## Per class", "", "| class | precision | recall | F1 | support |", "| --- | --- | --- | --- | --- |"]
        for c, d in rep["per_class"].items():
            L.append(f"| {c} | {_f(d['precision'])} | {_f(d['recall'])} | {_f(d['f1'])} | {d['support']} |")
        L += ["", "## Confusion matrix (rows true, columns predicted)", "",
              "| true \\ predicted | " + " | ".join(rep["classes"]) + " |",
              "| --- |" + " --- |" * len(rep["classes"])]
        for c, row in zip(rep["classes"], rep["confusion_matrix"]):
            L.append(f"| {c} | " + " | ".join(str(v) for v in row) + " |")
    if rep["grouped_possible"] is False and rep["leaky"]:
        L += ["", f"Leaky (window-random) balanced accuracy, **not** a figure for new runs: "
                  f"{_f(rep['leaky_balanced_accuracy'])}"]
    if rep.get("per_level"):
        L += ["", "## Per eccentricity level (grouped out-of-fold)", "",
              "| level (µm) | class | windows | files | windows correct | files correct | windows predicted as "
              + ", ".join(rep["classes"]) + " |", "| --- | --- | --- | --- | --- | --- | --- |"]
        for e in rep["per_level"]:
            L.append(f"| {e['eccentricity_um']:g} | {e['true_class']} | {e['n_rows']} | {e['n_files']} | "
                     f"{_f(e['window_accuracy'])} | {_f(e['file_accuracy'])} | "
                     f"{' / '.join(str(c) for c in e['predicted_windows'])} |")
    if rep["cross_speed"]:
        L += ["", "## Cross-speed", "", "| train (rad/s) | test (rad/s) | balanced accuracy | macro-F1 |",
              "| --- | --- | --- | --- |"]
        for e in rep["cross_speed"]:
            L.append(f"| {e['train_speed_rad_s']:g} | {e['test_speed_rad_s']:g} | {_f(e['balanced_accuracy'])} | "
                     f"{_f(e['macro_f1'])} |")
    if rep["snr_curve"]:
        L += ["", "## Against SNR (grouped out-of-fold)", "", "| SNR (dB) | balanced accuracy |", "| --- | --- |"]
        for k, v in rep["snr_curve"].items():
            L.append(f"| {k} | {_f(v)} |")
    if rep["held_out_seeds"]:
        h = rep["held_out_seeds"]
        L += ["", "## Held-out dataset seeds", "", f"{h['splitter']}; pooled balanced accuracy "
              f"{_f(h['balanced_accuracy'])} (windows), {_f(h.get('file_balanced_accuracy'))} (files), "
              f"macro-F1 {_f(h['macro_f1'])}", "",
              "| test seeds | rows | balanced accuracy |", "| --- | --- | --- |"]
        for e in h["folds"]:
            L.append(f"| {', '.join(map(str, e['test_seeds']))} | {e['n_test']} | {_f(e['balanced_accuracy'])} |")
        if h.get("by_condition"):
            L += ["", "| speed (rad/s) | SNR (dB) | windows | files | balanced accuracy, windows | "
                      "balanced accuracy, files |", "| --- | --- | --- | --- | --- | --- |"]
            for e in h["by_condition"]:
                sp = "–" if e["speed_rad_s"] is None else f"{e['speed_rad_s']:g}"
                L.append(f"| {sp} | {e['snr_db'] or '–'} | {e['n_rows']} | {e['n_files']} | "
                         f"{_f(e['balanced_accuracy'])} | {_f(e['file_balanced_accuracy'])} |")
    if rep.get("sensor_sets"):
        L += [""] + _sensor_table(rep["sensor_sets"])
    speed = speed_markdown(rep)
    if speed:
        L += [""] + speed
    if rep["notes"]:
        L += ["", "## Notes", ""] + [f"- {n}" for n in rep["notes"]]
    return "\n".join(L) + "\n"


def _condition_key(e: dict) -> tuple:
    return (e["speed_rad_s"], e["snr_db"])


def _sensor_table(sets: dict) -> list[str]:
    """The held-out-seed figures of each sensor set side by side: a row per speed and SNR."""
    names = list(sets)
    first = next(iter(sets.values()))
    L = ["## By sensor set (held-out dataset seeds)", "",
         f"{first['splitter']}; the same model configuration refitted on each set's features. Each cell: "
         "balanced accuracy of the windows / of the file verdicts.", "",
         "| speed (rad/s) | SNR (dB) | files | " + " | ".join(f"{SET_HEADS.get(n, n)} ({n})" for n in names) + " |",
         "| --- | --- | --- |" + " --- |" * len(names)]
    conds: dict[tuple, dict] = {}
    for n in names:
        for e in sets[n].get("by_condition") or []:
            conds.setdefault(_condition_key(e), {})[n] = e
    for key, by_set in conds.items():
        sp, snr = key
        files = next(iter(by_set.values()))["n_files"]
        cells = [f"{_f(by_set[n]['balanced_accuracy'])} / {_f(by_set[n]['file_balanced_accuracy'])}"
                 if n in by_set else "–" for n in names]
        L.append(f"| {'–' if sp is None else f'{sp:g}'} | {snr or '–'} | {files} | " + " | ".join(cells) + " |")
    files = next((sets[n].get("n_files") for n in names if sets[n].get("n_files") is not None), None)
    L.append(f"| all conditions | | {files if files is not None else '–'} | "
             + " | ".join(f"**{_f(sets[n]['balanced_accuracy'])}** / {_f(sets[n]['file_balanced_accuracy'])}"
                          for n in names) + " |")
    L.append("| MAE eccentricity (µm) | | | " + " | ".join(_f(sets[n].get("mae_um"), 2) for n in names) + " |")
    L.append("| features | | | " + " | ".join(str(sets[n]["n_features"]) for n in names) + " |")
    return L


def write_report(rep: dict, report_dir) -> list[Path]:
    """Write ``report.json``, ``report.md``, (with a headline) ``confusion_matrix.png`` and (with a speed
    evaluation) ``speed.png`` atomically; returns the paths written.

    ``report_dir`` is made if it does not exist (a file of that name is a
    :class:`~planetvib.errors.ConfigError`).  ``evaluate(...,
    report_dir=)`` calls it.

    Examples
    --------
    >>> import tempfile
    >>> import numpy as np
    >>> import pandas as pd
    >>> rng = np.random.default_rng(0)
    >>> table = pd.DataFrame({"file": np.repeat([f"rig{i}.csv" for i in range(6)], 4),
    ...                       "condition": ["healthy"] * 12 + ["worn"] * 12})
    >>> table["ring2.tan0.rms"] = np.where(table["condition"] == "worn", 2.0, 1.0) + rng.normal(0.0, 0.2, 24)
    >>> table["ring2.tan0.kurtosis"] = rng.normal(3.0, 0.2, 24)
    >>> rep = evaluate(table, model="logreg", target="condition", n_splits=3)
    >>> with tempfile.TemporaryDirectory() as folder:
    ...     print([p.name for p in write_report(rep, Path(folder) / "report")])
    ['confusion_matrix.png', 'report.json', 'report.md']
    """
    from planetvib._io import atomic_path, save_figure

    d = Path(report_dir)
    if d.exists() and not d.is_dir():
        raise ConfigError("report_dir", str(d), "a folder", hint="a file of that name exists")
    d.mkdir(parents=True, exist_ok=True)
    written = []
    if rep["confusion_matrix"] is not None:
        save_figure(plot_confusion(rep), d / "confusion_matrix.png")
        written.append(d / "confusion_matrix.png")
    if has_speed_plot(rep):
        save_figure(plot_speed(rep), d / "speed.png")
        written.append(d / "speed.png")
    with atomic_path(d / "report.json") as tmp:
        tmp.write_text(json.dumps(rep, indent=1, allow_nan=False, ensure_ascii=False) + "\n", encoding="utf-8")
    with atomic_path(d / "report.md") as tmp:
        tmp.write_text(report_markdown(rep), encoding="utf-8")
    return written + [d / "report.json", d / "report.md"]
