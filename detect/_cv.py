"""Grouped cross-validation and the figures computed from it.

Windows of one run are near copies of each other (same eccentricity, phase,
speed, noise seed).  A split that puts windows of one run into both the
training and the test set measures how well a model recognises that *run*,
not the fault.  Every figure planetvib reports therefore comes from
:class:`~sklearn.model_selection.StratifiedGroupKFold` with the run (or the
recording) as the group: a "stratified K-fold iterator variant with
non-overlapping groups", in which "each group will appear exactly once in
the test set across all folds" while the class proportions are kept as far
as the groups allow (scikit-learn API reference,
https://scikit-learn.org/stable/modules/generated/sklearn.model_selection.StratifiedGroupKFold.html,
and the user guide, "Cross-validation iterators for grouped data",
https://scikit-learn.org/stable/modules/cross_validation.html#group-cv).
The window-random :class:`~sklearn.model_selection.StratifiedKFold` is used
only to show how much such a leaky split would overstate.
"""
from __future__ import annotations

import contextlib
import warnings

import numpy as np
from joblib import Parallel, delayed
from threadpoolctl import threadpool_limits
from sklearn.base import clone
from sklearn.metrics import (
    balanced_accuracy_score,
    confusion_matrix,
    f1_score,
    precision_recall_fscore_support,
)
from sklearn.model_selection import StratifiedGroupKFold, StratifiedKFold

from planetvib.errors import ConfigError

from ._patterns import needs_parts

__all__ = ["grouped_folds", "grouping_problem"]

#: Below this many rows every fit and prediction runs single-threaded (see :func:`few_threads`).
MANY_ROWS = 20_000


@contextlib.contextmanager
def few_threads(n_rows: int):
    """Limit OpenMP/BLAS to one thread for tables of fewer than :data:`MANY_ROWS` rows.

    On a few hundred windows, threads buy nothing, and on a busy machine the
    OpenMP barriers of histogram gradient boosting wait for descheduled
    threads: measured on two shared cores, a training ran 4-5x slower with
    two threads than with one.  Larger tables keep the libraries' defaults.
    """
    if n_rows >= MANY_ROWS:
        yield
        return
    with threadpool_limits(limits=1):
        yield


def grouping_problem(y, groups, classes=None) -> tuple[int, str | None]:
    """The fewest groups of any class, and why grouped CV is impossible (None if possible)."""
    y = np.asarray(y)
    groups = np.asarray(groups)
    labels = np.unique(y)
    per = {c: len(np.unique(groups[y == c])) for c in labels}
    fewest = min(per.values())
    if fewest >= 2:
        return fewest, None
    name = (lambda c: classes[int(c)]) if classes is not None else (lambda c: c)
    short = sorted(name(c) for c, n in per.items() if n < 2)
    return fewest, (f"grouped cross-validation is impossible: class{'es' if len(short) > 1 else ''} "
                    f"{', '.join(repr(s) for s in short)} {'have' if len(short) > 1 else 'has'} fewer than two "
                    "groups (runs or recordings), so no fold could test a group of that class that it did not "
                    "train on; record more runs or recordings of that class")


def grouped_folds(y, groups, *, n_splits: int = 5, random_state: int = 0,
                  classes=None) -> list[tuple[np.ndarray, np.ndarray]]:
    """Folds of :class:`~sklearn.model_selection.StratifiedGroupKFold`.

    No group appears in both the training and the test indices of a fold
    (scikit-learn user guide, "Cross-validation iterators for grouped data").

    Parameters
    ----------
    y : array-like, shape (n,)
        Class of each row.
    groups : array-like, shape (n,)
        Group of each row (the run or the recording).
    n_splits : int
        Folds wanted (>= 2).  Reduced, with a warning, to the fewest groups
        of any class, so that every class can be tested in every fold.
    random_state : int
        Seed of the shuffling of groups.
    classes : list of str, optional
        Class names when ``y`` holds integer codes (for messages).

    Returns
    -------
    list of (ndarray, ndarray)
        ``(train_indices, test_indices)`` per fold.

    Raises
    ------
    ConfigError
        When a class has fewer than two groups.

    Examples
    --------
    Two classes of three runs each, two windows a run:

    >>> import numpy as np
    >>> y = np.repeat([0, 0, 0, 1, 1, 1], 2)
    >>> runs = np.repeat(["a", "b", "c", "d", "e", "f"], 2)
    >>> folds = grouped_folds(y, runs, n_splits=3)
    >>> [sorted(set(runs[test].tolist())) for _, test in folds]      # each run tested once, each fold both classes
    [['a', 'f'], ['c', 'd'], ['b', 'e']]
    >>> all(not set(runs[train]) & set(runs[test]) for train, test in folds)   # no run on both sides
    True
    """
    if int(n_splits) < 2:
        raise ConfigError("n_splits", n_splits, "an integer >= 2")
    fewest, problem = grouping_problem(y, groups, classes)
    if problem:
        raise ConfigError("groups", f"{len(np.unique(groups))} groups", "at least two groups per class",
                          hint=problem)
    k = min(int(n_splits), fewest)
    if k < n_splits:
        warnings.warn(f"n_splits={n_splits} reduced to {k}: the class with the fewest groups has {fewest}",
                      stacklevel=2)
    cv = StratifiedGroupKFold(n_splits=k, shuffle=True, random_state=random_state)
    return list(cv.split(np.zeros(len(y)), y, groups))


def window_folds(y, *, n_splits: int = 5, random_state: int = 0) -> list[tuple[np.ndarray, np.ndarray]]:
    """Window-random stratified folds: LEAKY, for the comparison figure only."""
    counts = np.bincount(np.asarray(y))
    k = max(2, min(int(n_splits), int(counts[counts > 0].min())))
    cv = StratifiedKFold(n_splits=k, shuffle=True, random_state=random_state)
    return list(cv.split(np.zeros(len(y)), y))


def fit_target(est, p) -> np.ndarray:
    """What a classifier ``est`` is fitted on for the prepared table ``p``.

    The class codes ``p.y``; for the pattern estimator
    (:class:`~planetvib.detect._patterns.PatternClassifier`), the columns
    ``[code, eccentricity_um, pattern parts...]`` it learns from (row by row,
    so fold indices slice it as they slice ``p.y``).
    """
    if not needs_parts(est):
        return p.y
    if p.patterns is None:
        raise ConfigError("model", "patterns", "a feature table with the pattern labels of simulated runs "
                          "(pattern_in_phase_um, pattern_sequential_um)",
                          hint="tables of users' recordings have none: choose another model")
    ecc = p.eccentricity_um if p.eccentricity_um is not None else np.full(len(p.y), np.nan)
    return np.column_stack([p.y.astype(float), ecc, p.patterns])


def regression_target(est, p) -> np.ndarray | None:
    """What a regressor ``est`` is fitted on: the pattern parts for the pattern estimator, else µm (or None)."""
    if needs_parts(est):
        return p.patterns
    return p.eccentricity_um


def codes(y: np.ndarray) -> np.ndarray:
    """The class codes of a fit target (:func:`fit_target`): ``y`` itself, or its first column."""
    return y if y.ndim == 1 else y[:, 0].astype(np.int64)


def fit_predict_proba(est, X_tr, y_tr, X_te, n_classes: int) -> np.ndarray:
    """Fit a clone on the training rows and return probabilities of all ``n_classes`` (n_te, K)."""
    out = np.zeros((len(X_te), n_classes))
    present = np.unique(codes(y_tr))
    if len(present) == 1:           # a training set of one class predicts that class
        out[:, present[0]] = 1.0
        return out
    e = clone(est)
    with warnings.catch_warnings():
        # constant features within a fold (f_classif) and similar fold-local noise
        warnings.simplefilter("ignore", UserWarning)
        warnings.simplefilter("ignore", RuntimeWarning)
        e.fit(X_tr, y_tr)
        p = e.predict_proba(X_te)
    out[:, np.asarray(e.classes_, dtype=int)] = p
    return out


def fit_predict(est, X_tr, y_tr, X_te) -> np.ndarray:
    e = clone(est)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        e.fit(X_tr, y_tr)
        return e.predict(X_te)


def oof_proba(est, X, y, folds, n_classes: int, *, n_jobs: int = 1) -> np.ndarray:
    """Out-of-fold probabilities (n, K): each row predicted by the fold that held it out."""
    parts = Parallel(n_jobs=n_jobs)(delayed(fit_predict_proba)(est, X[tr], y[tr], X[te], n_classes)
                                    for tr, te in folds)
    out = np.full((len(y), n_classes), np.nan)
    for (_, te), p in zip(folds, parts):
        out[te] = p
    return out


def oof_regression(est, X, target, folds, *, n_jobs: int = 1) -> np.ndarray:
    """Out-of-fold regression (n,), NaN where the target is unknown; trains on known rows only.

    ``target`` is (n,) µm, or (n, P) for the pattern estimator (a row is known when all its parts are).
    """
    known = np.isfinite(target) if target.ndim == 1 else np.isfinite(target).all(axis=1)
    jobs = [(tr[known[tr]], te[known[te]]) for tr, te in folds]
    jobs = [(tr, te) for tr, te in jobs if len(tr) and len(te)]
    parts = Parallel(n_jobs=n_jobs)(delayed(fit_predict)(est, X[tr], target[tr], X[te]) for tr, te in jobs)
    out = np.full(len(target), np.nan)
    for (_, te), p in zip(jobs, parts):
        out[te] = np.clip(p, 0.0, None)
    return out


def scores(y, pred) -> dict:
    """Balanced accuracy and macro-F1 over the classes present in ``y``."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")   # "y_pred contains classes not in y_true"
        return {"balanced_accuracy": float(balanced_accuracy_score(y, pred)),
                "macro_f1": float(f1_score(y, pred, labels=np.unique(y), average="macro", zero_division=0))}


def full_report(y, pred, classes: list[str]) -> dict:
    """Headline figures of pooled out-of-fold predictions."""
    k = len(classes)
    p, r, f, s = precision_recall_fscore_support(y, pred, labels=np.arange(k), zero_division=0)
    out = scores(y, pred)
    out["confusion_matrix"] = confusion_matrix(y, pred, labels=np.arange(k)).astype(int).tolist()
    out["per_class"] = {c: {"precision": float(p[i]), "recall": float(r[i]), "f1": float(f[i]),
                            "support": int(s[i])} for i, c in enumerate(classes)}
    return out


def fold_scores(y, pred, folds) -> list[float]:
    """Balanced accuracy of each fold's test rows."""
    return [scores(y[te], pred[te])["balanced_accuracy"] for _, te in folds]


def per_file(y, proba, groups) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """File-level verdicts from window probabilities, as ``planetvib score`` gives them.

    A file's (group's) verdict is the class of the highest mean window
    probability (:meth:`planetvib.detect.TrainedModel.score_table`); its true
    class is the most common one of its windows.  Returns ``(group_ids,
    y_true, y_pred)``, one entry per group, in sorted group order.
    """
    y = np.asarray(y)
    groups = np.asarray(groups)
    ids, inv = np.unique(groups, return_inverse=True)
    k = proba.shape[1]
    sums = np.zeros((len(ids), k))
    np.add.at(sums, inv, proba)
    counts = np.zeros((len(ids), int(y.max()) + 1 if len(y) else 1))
    np.add.at(counts, (inv, y), 1)
    return ids, counts.argmax(axis=1), sums.argmax(axis=1)


def file_report(y, proba, groups, classes: list[str]) -> dict:
    """Headline figures of file-level verdicts (see :func:`per_file`) of out-of-fold probabilities."""
    _, yt, yp = per_file(y, proba, groups)
    out = scores(yt, yp)
    out["n_files"] = int(len(yt))
    out["confusion_matrix"] = confusion_matrix(yt, yp, labels=np.arange(len(classes))).astype(int).tolist()
    return out
