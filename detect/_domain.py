"""The training domain: what the training features looked like, and whether
a recording lies inside it (issue 9, "Out-of-distribution warning").

Two checks, both fitted on the training rows and stored in the model file:

* **Per-feature ranges.**  For every feature, the 1st and 99th percentiles
  of the training rows, widened on each side by :data:`RANGE_MARGIN` times
  their distance (the full training range when the two coincide).  A value
  outside, or a NaN in a feature that was never NaN in training, counts as
  *outside*.
* **A novelty detector.**  An :class:`~sklearn.ensemble.IsolationForest`
  on median-imputed, standardised features.  The novelty score of a window
  is ``-score_samples`` (about 0.5 for typical rows, towards 1 for isolated
  ones); the threshold is the :data:`NOVELTY_QUANTILE` quantile of the
  training windows' scores *from detectors that did not see their group*
  (``GroupKFold`` over the runs, :data:`CALIBRATION_FOLDS` folds), so it
  describes a new run of the training kind, not the training rows
  themselves (which a detector always finds a little more familiar).

A window is *outside* when more than :data:`WINDOW_FEATURE_FRAC` of its
features are outside their ranges or its novelty score exceeds the
threshold (or by one of the issue-18 rules below).  A file is **out of
domain** when more than :data:`FILE_WINDOW_FRAC` of its windows are
outside, or when its mean novelty score exceeds the threshold; the reason
names the features that fell outside most often.  Thresholds are per-window
quantiles of the training data, so an in-domain file (whose mean score sits
near the training mean) is far from them: the checks are meant to catch
data of a different kind (another machine, sensor, unit, speed range), not
to grade small drifts.

A third check is on the **speed** (issue 15).  The model records the range
of its training runs' speeds (:func:`speed_domain`; a run's speed is the
median of its rows' ``input.speed_rad_s``, the input member's speed measured
over each window from the tachometer or the input encoder, else of the label
``speed_rad_s``, else of ``speed_nominal_rad_s``).  A file whose speed,
taken the same way (``input.speed_rad_s``, else ``speed_rad_s``), lies
outside that range by more than
the tolerance (:func:`speed_tolerance`: the larger of
:data:`SPEED_RANGE_TOLERANCE` of the range's width and
:data:`SPEED_TOLERANCE` of the nearer end, so that a model trained at one
speed still takes the small drift of a real drive) is out of domain,
whatever its features look like: a model trained at 100-300 rad/s has never
seen the mesh at 450 rad/s.  A file without a speed in its rows, or
a model that records no speed range (trained before planetvib recorded
one), is not checked for speed, and the verdict's details say so.

Issue 18 ("Verdicts that refuse a wrong input") adds three rules, because
the 10 % rule above is diluted by the number of features: five time-domain
statistics out of 300 features, far outside their range in every window,
left a file in domain.

* **Families** (:func:`feature_family`, :class:`DomainRules`).  The
  features are grouped by the family of ``features/FEATURES.md`` (time,
  bands, spectral, envelope, mesh, tsa of one channel; the ias of one
  encoder; the te of one encoder pair), split by the kind of the feature's
  unit in its table: *amplitude* (U, U^2, rad/s, µrad and their
  speed-normalised twins), *shape* (dimensionless) and *frequency* (Hz).
  The split is what makes a wrong input visible: a gain or unit error moves
  every amplitude statistic of a channel (rms, std, peak, p2p) and no shape
  statistic, a wrong sample rate every frequency.  A window is outside when
  one family has more than :data:`FAMILY_FRAC` of its features outside
  their range, and at least :data:`FAMILY_MIN_OUT` of them (one feature
  alone never decides), whatever the other families do.
* **What the model leans on** (:func:`model_importance`).  Each feature's
  share of the fitted model's importance: the random forest's impurity
  importances, the absolute standardised coefficients of the logistic
  regression and of the pattern estimator's ridges, else (gradient
  boosting, SVM) a permutation importance of whole families.  The families
  the model leans on most are the fewest, by importance, that hold
  :data:`LEAN_MASS` of it (at most :data:`LEAN_MAX`).  A window is outside
  when, in one of them, the features outside hold more than
  :data:`FAMILY_FRAC` of that family's importance.
* **Kinematics** (:func:`kinematics_domain`, :func:`kinematics_check`).
  The model records the mesh order per input revolution (and the carrier
  and planet orders) its training labels give.  A file is out of domain
  when its measured speed (tachometer or input encoder) and its stated
  speed (``speed_rad_s`` as the reader was given it, else the recording's
  label of that name) disagree, when its kinematic labels give another
  mesh order, or, when its signals are given
  (``score_table(..., read_options=)`` or ``score_files(paths)``), when the mesh line and its
  sidebands do not sit in its spectrum where the model's kinematics and the
  file's speed put them (:func:`mesh_line_check`).  The tolerances and their
  grounds are stated beside the constants below.

The family and importance rules count in ``windows_outside`` and in the file
rule above; each that alone puts more than :data:`FILE_WINDOW_FRAC` of the
windows outside says so in the reason, naming the families.
"""
from __future__ import annotations

import math
import re

import numpy as np
import pandas as pd
from sklearn.model_selection import GroupKFold

from planetvib import vocab

from ._candidates import make_domain_detector
from ._sensors import accel_channel, encoder_names, sensor_of
from ._table import MEASURED_SPEED, finite_or_nan

__all__ = ["RANGE_PERCENTILES", "RANGE_MARGIN", "WINDOW_FEATURE_FRAC", "FILE_WINDOW_FRAC", "NOVELTY_QUANTILE",
           "SPEED_RANGE_TOLERANCE", "SPEED_TOLERANCE", "speed_domain", "speed_tolerance", "speed_check",
           "FAMILY_FRAC", "FAMILY_MIN_OUT", "LEAN_MASS", "LEAN_MAX", "feature_family", "DomainRules",
           "model_importance", "kinematics_domain", "kinematics_check", "mesh_line_check"]

RANGE_PERCENTILES = (1.0, 99.0)
RANGE_MARGIN = 0.10
WINDOW_FEATURE_FRAC = 0.10
FILE_WINDOW_FRAC = 0.25
NOVELTY_QUANTILE = 0.99
CALIBRATION_FOLDS = 5
TOP_FEATURES = 5
#: A file's speed may lie this fraction of the trained range's width outside it ...
SPEED_RANGE_TOLERANCE = 0.05
#: ... or this fraction of the nearer end of the range, whichever is larger.
SPEED_TOLERANCE = 0.02
#: The card lists the trained speeds when there are at most this many distinct ones (to 0.1 rad/s).
MAX_LISTED_SPEEDS = 12
#: Run speeds that round to the same multiple of this (rad/s) count as one speed.
SPEED_RESOLUTION_RAD_S = 0.1

#: A family counts as outside in a window when more than this fraction of its features (by count, or
#: for the families the model leans on, by importance) lie outside their range: "most of them".
FAMILY_FRAC = 0.5
#: ... and at least this many of them: one feature out of range never decides on its own (the 10 % rule
#: and the novelty score weigh single features).
FAMILY_MIN_OUT = 2
#: The families the model leans on most: the fewest, by importance, that hold this share of it ...
LEAN_MASS = 0.5
#: ... at most this many.
LEAN_MAX = 3
#: The permutation importance (models without their own): at most this many training rows, each family's
#: columns permuted together this many times.
PERMUTATION_ROWS = 400
PERMUTATION_REPEATS = 3


def _held_out_scores(X: np.ndarray, groups, *, random_state: int) -> np.ndarray | None:
    """Novelty scores of every row from a detector that did not see its group (None if < 2 groups)."""
    if groups is None or len(np.unique(groups)) < 2:
        return None
    folds = GroupKFold(n_splits=min(CALIBRATION_FOLDS, len(np.unique(groups)))).split(X, groups=groups)
    out = np.empty(len(X))
    for tr, te in folds:
        det = make_domain_detector(len(tr), random_state=random_state).fit(X[tr])
        out[te] = -det.score_samples(X[te])
    return out


def fit_domain(X: np.ndarray, groups=None, *, random_state: int = 0) -> dict:
    """Fit both checks on the training rows ``X`` (n, F) of ``groups`` (n,); the bundle's ``domain``."""
    Xf = finite_or_nan(X)
    p_lo, p_hi = np.nanpercentile(Xf, RANGE_PERCENTILES, axis=0)
    width = p_hi - p_lo
    full = np.nanmax(Xf, axis=0) - np.nanmin(Xf, axis=0)
    width = np.where(width > 0, width, full)
    det = make_domain_detector(len(Xf), random_state=random_state).fit(Xf)
    score = -det.score_samples(Xf)
    held_out = _held_out_scores(Xf, groups, random_state=random_state)
    calib = held_out if held_out is not None else score
    return {
        "p_lo": p_lo, "p_hi": p_hi,
        "lo": p_lo - RANGE_MARGIN * width, "hi": p_hi + RANGE_MARGIN * width,
        "had_nan": np.isnan(Xf).any(axis=0),
        "detector": det,
        "threshold": float(np.quantile(calib, NOVELTY_QUANTILE)),
        "threshold_from": "held-out groups" if held_out is not None else "training rows",
        "train_mean_score": float(score.mean()),
        "window_feature_frac": WINDOW_FEATURE_FRAC,
        "file_window_frac": FILE_WINDOW_FRAC,
    }




# -------------------------------------------------------------------- families
_TIME = frozenset({"mean", "rms", "std", "peak", "p2p", "skewness", "kurtosis", "crest", "shape", "impulse",
                   "clearance"})
_SPECTRAL = frozenset({"centroid_hz", "spread_hz", "sk_max", "sk_max_hz", "sk_mean"})
_TSA = frozenset({"fm0", "fm4", "m6a", "m8a", "na4", "er"})
#: The dimensionless features of FEATURES.md's tables (unit "-"): the "shape" kind.
_SHAPE = frozenset({"skewness", "kurtosis", "crest", "shape", "impulse", "clearance", "sk_max", "sk_mean",
                    "env.kurtosis"}) | _TSA
_MESH = re.compile(r"^mesh\d+(\.|$)")


def accel_family(name: str) -> str:
    """The family of ``features/FEATURES.md`` an accelerometer feature belongs to: ``time``, ``bands``,
    ``spectral``, ``envelope``, ``mesh``, ``tsa`` (the names of ``planetvib.features.FAMILIES``) or ``other``.

    Examples
    --------
    >>> accel_family("ring2.tan0.rms"), accel_family("ring2.tan0.mesh1.sb-1p"), accel_family("a1.fm4")
    ('time', 'mesh', 'tsa')
    """
    suffix = name[len(accel_channel(name)) + 1:]
    return ("time" if suffix in _TIME else "bands" if suffix.startswith("band_") else
            "spectral" if suffix in _SPECTRAL else "envelope" if suffix.startswith("env.") else
            "mesh" if _MESH.match(suffix) else "tsa" if suffix in _TSA else "other")


def feature_family(name: str) -> str | None:
    """The family a feature counts in for the family rule (module docstring); None for ``input.speed_rad_s``.

    ``"<channel> <family> (<kind>)"`` with the family of ``features/FEATURES.md`` and the kind of its
    unit (amplitude, shape, frequency); ``"enc.<name> ias (amplitude)"`` and ``"te.<in>-<out> te
    (amplitude)"`` for the encoders; ``"<channel> other (...)"`` for a feature of no documented family.

    Examples
    --------
    >>> feature_family("ring2.tan0.rms"), feature_family("ring2.tan0.kurtosis")
    ('ring2.tan0 time (amplitude)', 'ring2.tan0 time (shape)')
    >>> feature_family("a1.env.peak_hz"), feature_family("ring2.ax.mesh1.sb-1c.w2"), feature_family("a1.mesh2.ser")
    ('a1 envelope (frequency)', 'ring2.ax mesh (amplitude)', 'a1 mesh (shape)')
    >>> feature_family("enc.sun.ias.p"), feature_family("te.ring1-sun.c1"), feature_family("input.speed_rad_s")
    ('enc.sun ias (amplitude)', 'te.ring1-sun te (amplitude)', None)
    """
    kind = sensor_of(name)
    if kind == "shared":
        return None
    if kind == "encoders":
        names = encoder_names(name)
        return f"enc.{names[0]} ias (amplitude)" if name.startswith("enc.") else f"te.{'-'.join(names)} te (amplitude)"
    ch = accel_channel(name)
    suffix = name[len(ch) + 1:]
    fam = accel_family(name)
    unit = ("frequency" if suffix.endswith("_hz") else
            "shape" if suffix in _SHAPE or suffix.endswith(".ser") else "amplitude")
    return f"{ch} {fam} ({unit})"


class DomainRules:
    """The families of a model's features and the importance the model gives them (made once per model).

    Parameters
    ----------
    feature_names : list of str
        The model's features, in its order.
    importance : array of float, optional
        Per feature, >= 0 (normalised here to sum 1); None: the leaning rule is not applied.
    method : str, optional
        How the importance was found (said in reasons and in the card), or why there is none.
    """

    def __init__(self, feature_names, importance=None, method: str | None = None):
        labels = [feature_family(n) for n in feature_names]
        self.families = list(dict.fromkeys(lab for lab in labels if lab is not None))
        index = {f: i for i, f in enumerate(self.families)}
        self.member = np.zeros((len(labels), len(self.families)))
        for j, lab in enumerate(labels):
            if lab is not None:
                self.member[j, index[lab]] = 1.0
        self.size = self.member.sum(axis=0)
        self.method = method
        self.importance = None
        self.family_importance = None
        self.lean = np.zeros(0, dtype=int)
        w = None if importance is None else np.nan_to_num(np.asarray(importance, dtype=float).clip(0.0))
        if w is not None and len(w) == len(labels) and w.sum() > 0:
            self.importance = w / w.sum()
            self.family_importance = self.importance @ self.member
            order = np.argsort(-self.family_importance, kind="stable")
            mass = np.cumsum(self.family_importance[order])
            n = int(np.searchsorted(mass, LEAN_MASS - 1e-12) + 1)
            self.lean = np.array([g for g in order[:min(n, LEAN_MAX)] if self.family_importance[g] > 0], dtype=int)

    def families_outside(self, outside: np.ndarray) -> np.ndarray:
        """(n, G) bool: the families with most of their features outside, per window (the family rule)."""
        counts = outside.astype(float) @ self.member
        return (counts > FAMILY_FRAC * self.size) & (counts >= FAMILY_MIN_OUT)

    def leaning_outside(self, outside: np.ndarray) -> np.ndarray:
        """(n, L) bool: per window, the leaned-on families whose features outside hold most of their importance."""
        if not len(self.lean):
            return np.zeros((len(outside), 0), dtype=bool)
        mass = (outside * self.importance) @ self.member[:, self.lean]
        return mass > FAMILY_FRAC * self.family_importance[self.lean]


# ------------------------------------------------------------------ importance
def _final_and_select(est):
    """The last step of a pipeline and its SelectKBest step (None without one)."""
    if hasattr(est, "steps"):
        return est.steps[-1][1], est.named_steps.get("select")
    return est, None


def _unselect(w_sel: np.ndarray, select, n_features: int) -> np.ndarray:
    """Importances of the selected features put back on all ``n_features`` (0 for the others)."""
    if select is None:
        return np.asarray(w_sel, dtype=float)
    w = np.zeros(n_features)
    w[select.get_support()] = w_sel
    return w


def _native_importance(clf, n_features: int):
    """The model's own importances and their description, or (None, None)."""
    if hasattr(clf, "reg_") and hasattr(clf.reg_, "linear_"):          # the pattern estimator's ridges
        ridge, select = _final_and_select(clf.reg_.linear_)
        coef = np.abs(np.atleast_2d(ridge.coef_)).sum(axis=0)
        return (_unselect(coef, select, n_features),
                "absolute standardised coefficients of the pattern estimator's ridges, summed over the parts")
    final, select = _final_and_select(clf)
    if hasattr(final, "feature_importances_"):
        return (_unselect(final.feature_importances_, select, n_features),
                f"mean decrease in impurity of the {type(final).__name__} (its feature_importances_)")
    if hasattr(final, "coef_") and hasattr(clf, "named_steps") and "scale" in clf.named_steps:
        coef = np.abs(np.atleast_2d(final.coef_)).mean(axis=0)
        return (_unselect(coef, select, n_features),
                f"absolute standardised coefficients of the {type(final).__name__}, mean over the classes")
    return None, None


def _log_loss(clf, X: np.ndarray, y: np.ndarray) -> float:
    proba = clf.predict_proba(X)
    col = np.searchsorted(np.asarray(clf.classes_), y)
    return float(-np.mean(np.log(np.clip(proba[np.arange(len(y)), col], 1e-12, None))))


def _family_permutation(clf, X: np.ndarray, y: np.ndarray, feature_names, random_state: int) -> np.ndarray:
    """Per feature: the rise of the log loss when its family's columns are permuted together, spread
    evenly over the family (the shared speed feature alone is a family of its own here)."""
    rng = np.random.default_rng(random_state)
    rows = np.sort(rng.choice(len(X), size=min(len(X), PERMUTATION_ROWS), replace=False))
    Xs, ys = X[rows], y[rows]
    base = _log_loss(clf, Xs, ys)
    labels = [feature_family(n) or n for n in feature_names]
    w = np.zeros(len(labels))
    for fam in dict.fromkeys(labels):
        cols = np.array([j for j, lab in enumerate(labels) if lab == fam])
        rise = 0.0
        for _ in range(PERMUTATION_REPEATS):
            Xp = Xs.copy()
            Xp[:, cols] = Xs[rng.permutation(len(Xs))][:, cols]
            rise += _log_loss(clf, Xp, ys) - base
        w[cols] = max(rise / PERMUTATION_REPEATS, 0.0) / len(cols)
    return w


def model_importance(clf, X: np.ndarray | None = None, y: np.ndarray | None = None, feature_names=None, *,
                     random_state: int = 0) -> tuple[np.ndarray | None, str]:
    """What a fitted classifier leans on: per feature importances (>= 0) and how they were found.

    The model's own where it has them: a random forest's impurity importances
    (``feature_importances_``), the absolute coefficients of the logistic
    regression (on standardised features, so comparable between features)
    and of the pattern estimator's ridges.  Otherwise (gradient boosting, the
    calibrated SVM) a permutation importance: the rise of the log loss on up
    to :data:`PERMUTATION_ROWS` training rows when all the columns of one
    family are permuted together (:data:`PERMUTATION_REPEATS` times), each
    family's rise spread evenly over its features.  Whole families are
    permuted because the features of a family are strongly correlated, and
    permuting one of them alone leaves its twins to the model (scikit-learn's
    user guide, "Permutation feature importance", on correlated features);
    on training rows, because the question is what the model uses, not how
    well it generalises.  Without ``X`` and ``y`` (a model file from before
    the importances were stored) such a model has none: ``(None, why)``.
    """
    n = len(feature_names) if feature_names is not None else getattr(clf, "n_features_in_", 0)
    w, method = _native_importance(clf, n)
    if w is not None:
        return w, method
    if X is None or y is None:
        return None, ("none: the model has no importances of its own, and its file was written before "
                      "planetvib stored a permutation importance")
    w = _family_permutation(clf, finite_or_nan(X), np.asarray(y), feature_names, random_state)
    if not w.sum() > 0:
        return None, "none: permuting any one family leaves the model's training log loss as it is"
    return w, (f"permutation importance: the rise of the log loss on up to {PERMUTATION_ROWS} training rows "
               f"when a family's columns are permuted together ({PERMUTATION_REPEATS} repeats), spread over "
               "the family's features")


# ---------------------------------------------------------------- the windows
def window_checks(domain: dict, rules: DomainRules, X: np.ndarray) -> dict:
    """Per window: ``outside`` (n, F) bool, ``novelty`` (n,), the rules that put it outside (``many``,
    ``novel``: (n,) bool; ``families`` (n, G), ``leaning`` (n, L) bool) and ``win_out`` (n,) bool."""
    nan = np.isnan(X)
    with np.errstate(invalid="ignore"):
        outside = (X < domain["lo"]) | (X > domain["hi"]) | (nan & ~domain["had_nan"])
    novelty = -domain["detector"].score_samples(finite_or_nan(X))
    out = {"outside": outside, "novelty": novelty,
           "many": outside.mean(axis=1) > domain["window_feature_frac"], "novel": novelty > domain["threshold"],
           "families": rules.families_outside(outside), "leaning": rules.leaning_outside(outside)}
    out["win_out"] = out["many"] | out["novel"] | out["families"].any(axis=1) | out["leaning"].any(axis=1)
    return out


def _where(col: np.ndarray, out: np.ndarray, hi: float) -> str:
    """``above``, ``below`` or ``missing``: where a feature's outside values lie."""
    if np.isnan(col).all() or np.isnan(col[out]).all():
        return "missing"
    return "above" if np.nanmedian(col[out]) > hi else "below"


def _top_features(domain, feature_names, X, outside, n) -> list[dict]:
    counts = outside.sum(axis=0)
    top = [int(i) for i in np.argsort(-counts, kind="stable")[:TOP_FEATURES] if counts[i] > 0]
    return [{"feature": feature_names[i], "windows_outside": int(counts[i]),
             "where": _where(X[:, i], outside[:, i], domain["hi"][i]),
             "training_range": [float(domain["p_lo"][i]), float(domain["p_hi"][i])]} for i in top]


def _family_entries(domain, rules, feature_names, X, outside, fam_out) -> list[dict]:
    """The families outside most often: windows, features (the most often outside first), where."""
    counts = fam_out.sum(axis=0)
    entries = []
    for g in [int(g) for g in np.argsort(-counts, kind="stable")[:TOP_FEATURES] if counts[g] > 0]:
        cols = np.flatnonzero(rules.member[:, g])
        sub = outside[fam_out[:, g]][:, cols]
        per = sub.sum(axis=0)
        named = [int(cols[i]) for i in np.argsort(-per, kind="stable") if per[i] > 0]
        wheres = [_where(X[:, j], outside[:, j], domain["hi"][j]) for j in named]
        ch = rules.families[g].split(" ")[0]
        entries.append({"family": rules.families[g], "windows": int(counts[g]), "n_features": int(rules.size[g]),
                        "features_outside": int(np.median(sub.sum(axis=1))),
                        "features": [feature_names[j][len(ch) + 1:] or feature_names[j] for j in named],
                        "where": max(set(wheres), key=wheres.count)})
    return entries


def _family_text(e: dict) -> str:
    shown = ", ".join(e["features"][:5]) + (", ..." if len(e["features"]) > 5 else "")
    text = (f"{e['family']} in {e['windows']} windows ({e['features_outside']} of its {e['n_features']} "
            f"features outside, {e['where']}: {shown})")
    if " mesh (amplitude)" in e["family"] and e["where"] == "below":
        text += (" - the mesh lines are weaker than in training at the orders the kinematics give: the mesh "
                 "sits elsewhere (check sample_rate, speed_rad_s, the preset) or the gear set is another")
    return text


def _rule_details(domain, rules, feature_names, X, c) -> dict:
    """The figures of each window rule for one file's windows (``c``: :func:`window_checks` rows)."""
    lean = c["leaning"].sum(axis=0)
    return {
        "features": {"windows": int(c["many"].sum()), "frac": domain["window_feature_frac"]},
        "novelty": {"windows": int(c["novel"].sum())},
        "families": {"windows": int(c["families"].any(axis=1).sum()), "frac": FAMILY_FRAC,
                     "min_outside": FAMILY_MIN_OUT,
                     "outside": _family_entries(domain, rules, feature_names, X, c["outside"], c["families"])},
        "leaning": {"windows": int(c["leaning"].any(axis=1).sum()), "importance_method": rules.method,
                    "families": [{"family": rules.families[g], "importance": float(rules.family_importance[g]),
                                  "windows": int(k)} for g, k in zip(rules.lean, lean)]},
    }


def _rule_reasons(rules: dict, n: int, frac: float) -> list[str]:
    out = []
    fam = rules["families"]
    if fam["windows"] > frac * n:
        out.append(f"in {fam['windows']} of {n} windows most features of a family lie outside their training "
                   "range: " + "; ".join(_family_text(e) for e in fam["outside"][:3])
                   + ("; ..." if len(fam["outside"]) > 3 else ""))
    lean = rules["leaning"]
    if lean["windows"] > frac * n:
        hit = [e for e in lean["families"] if e["windows"]]
        out.append(f"in {lean['windows']} of {n} windows the features outside hold most of the importance of "
                   "a family the model leans on most: " + ", ".join(
                       f"{e['family']} ({e['importance']:.0%} of the model's importance, {e['windows']} windows)"
                       for e in hit) + f" (importance: {lean['importance_method']})")
    return out


def file_verdict(domain: dict, rules: DomainRules, feature_names: list[str], X: np.ndarray,
                 checks: dict) -> tuple[bool, str | None, dict]:
    """In domain?, the reason when not, and the figures behind the verdict, for one file's windows.

    ``checks`` is :func:`window_checks` of the file's rows ``X``.
    """
    novelty, win_out = checks["novelty"], checks["win_out"]
    n = len(novelty)
    n_out = int(win_out.sum())
    mean_score = float(novelty.mean())
    thr = domain["threshold"]
    frac = domain["file_window_frac"]
    top_features = _top_features(domain, feature_names, X, checks["outside"], n)
    details = {"windows_outside": n_out, "n_windows": n, "mean_novelty_score": mean_score,
               "novelty_threshold": thr, "top_features_outside": top_features,
               "rules": _rule_details(domain, rules, feature_names, X, checks)}
    reasons = []
    if n_out > frac * n:
        reasons.append(f"{n_out} of {n} windows lie outside the training domain (more than {frac:.0%})")
        reasons += _rule_reasons(details["rules"], n, frac)
    if mean_score > thr:
        reasons.append(f"mean novelty score {mean_score:.3f} exceeds the training threshold {thr:.3f}")
    if not reasons:
        return True, None, details
    if top_features:
        reasons.append("features outside their training range: " + ", ".join(
            f"{t['feature']} ({t['windows_outside']}/{n} windows, {t['where']})" for t in top_features))
    return False, "; ".join(reasons), details


def domain_card(domain: dict, feature_names: list[str], rules: DomainRules | None = None) -> dict:
    """The card's ``domain`` section (JSON)."""
    rules = rules if rules is not None else DomainRules(feature_names)
    fam_imp = rules.family_importance
    return {
        "method": ("per-feature training percentiles widened by a margin, and an IsolationForest novelty "
                   "score on median-imputed standardised features"),
        "percentiles": list(RANGE_PERCENTILES),
        "margin": RANGE_MARGIN,
        "rule": (f"a window is outside when more than {WINDOW_FEATURE_FRAC:.0%} of its features lie outside "
                 f"their widened range (or are NaN where training never was), its novelty score exceeds "
                 f"the threshold, a family has more than {FAMILY_FRAC:.0%} of its features (and at least "
                 f"{FAMILY_MIN_OUT}) outside, or in a family the model leans on most the features outside hold "
                 f"more than {FAMILY_FRAC:.0%} of the family's importance; a file is out of domain when more "
                 f"than {FILE_WINDOW_FRAC:.0%} of its windows are outside, its mean novelty score exceeds the "
                 "threshold, its speed lies outside the trained range, or its kinematics disagree with the "
                 "model's (kinematics)"),
        "window_feature_frac": WINDOW_FEATURE_FRAC,
        "file_window_frac": FILE_WINDOW_FRAC,
        "novelty": {"detector": "IsolationForest(n_estimators=100), score = -score_samples",
                    "threshold_quantile": NOVELTY_QUANTILE, "threshold": domain["threshold"],
                    "threshold_from": domain["threshold_from"],
                    "train_mean_score": domain["train_mean_score"]},
        "families": {"rule": (f"features grouped by family (features/FEATURES.md) per channel or encoder, split "
                              "by unit kind: amplitude (U, U^2, rad/s, µrad, their speed-normalised twins), shape "
                              "(dimensionless), frequency (Hz); input.speed_rad_s is in none (the speed check)"),
                     "frac": FAMILY_FRAC, "min_outside": FAMILY_MIN_OUT,
                     "sizes": {f: int(s) for f, s in zip(rules.families, rules.size)}},
        "leaning": {"importance_method": rules.method, "lean_mass": LEAN_MASS, "lean_max": LEAN_MAX,
                    "leaned_on": [rules.families[g] for g in rules.lean],
                    "family_importance": None if fam_imp is None else
                    {rules.families[g]: float(fam_imp[g]) for g in np.argsort(-fam_imp, kind="stable")[:12]}},
        "speed": {"range_rad_s": (domain.get("speed") or {}).get("range_rad_s"),
                  "rule": (f"a file whose speed (the median of its rows' input.speed_rad_s, else speed_rad_s) lies "
                           f"outside the trained range by more than the larger of {SPEED_RANGE_TOLERANCE:.0%} of "
                           f"the range's width and {SPEED_TOLERANCE:.0%} of the nearer end is out of domain; a "
                           "file without a speed is not checked for it"),
                  "range_tolerance": SPEED_RANGE_TOLERANCE, "speed_tolerance": SPEED_TOLERANCE},
        "kinematics": kinematics_card(domain.get("kinematics")),
        "features": {n: {"p1": float(a), "p99": float(b), "low": float(lo), "high": float(hi)}
                     for n, a, b, lo, hi in zip(feature_names, domain["p_lo"], domain["p_hi"],
                                                 domain["lo"], domain["hi"])},
    }


# ---------------------------------------------------------------------- speed
def speed_text(v: float) -> str:
    """A speed in rad/s as reports and reasons write it: ``450``, ``449.9``."""
    t = f"{float(v):.1f}".rstrip("0").rstrip(".")
    return "0" if t == "-0" else t


def range_text(lo: float, hi: float) -> str:
    """``100-300`` (rad/s); one number when the range is one speed."""
    a, b = speed_text(lo), speed_text(hi)
    return a if a == b else f"{a}-{b}"


def distinct_speeds(v) -> list[float]:
    """The distinct speeds of ``v`` (rad/s) to :data:`SPEED_RESOLUTION_RAD_S` (0.1 rad/s), increasing."""
    return sorted({round(float(x), 1) for x in v})


def speed_domain(run_speeds: np.ndarray, source: str) -> dict | None:
    """The trained speeds, from the training runs' speeds (rad/s, NaN unknown); None without any.

    Returns
    -------
    dict or None
        ``range_rad_s`` ([min, max]), ``speeds_rad_s`` (the distinct speeds
        to 0.1 rad/s when there are at most :data:`MAX_LISTED_SPEEDS`, else
        None), ``n_runs``, ``source`` (how a run's speed was found).
    """
    s = np.asarray(run_speeds, dtype=float)
    s = s[np.isfinite(s)]
    if not len(s):
        return None
    distinct = distinct_speeds(s)
    return {"range_rad_s": [float(s.min()), float(s.max())],
            "speeds_rad_s": distinct if len(distinct) <= MAX_LISTED_SPEEDS else None,
            "n_runs": int(len(s)), "source": source}


def speed_tolerance(lo: float, hi: float, speed: float) -> float:
    """How far (rad/s) ``speed`` may lie outside the trained range ``[lo, hi]``."""
    end = lo if speed < lo else hi
    return max(SPEED_RANGE_TOLERANCE * (hi - lo), SPEED_TOLERANCE * abs(end))


def speed_check(speed_dom: dict | None, speed: float | None) -> tuple[bool, str | None, dict]:
    """Whether a file's speed (rad/s, None unknown) lies in the trained range; the reason when not; details.

    Details: ``speed_rad_s``, ``trained_range_rad_s``, ``tolerance_rad_s``,
    ``in_range`` (None when not checked) and ``check`` (the verdict in words,
    also when not checked).
    """
    rng = (speed_dom or {}).get("range_rad_s")
    details = {"speed_rad_s": None if speed is None else float(speed), "trained_range_rad_s": rng,
               "tolerance_rad_s": None, "in_range": None}
    if rng is None:
        details["check"] = ("speed not checked: the model records no trained speed range (its training "
                            "rows gave no speed, or it was written before planetvib recorded one)")
        return True, None, details
    lo, hi = float(rng[0]), float(rng[1])
    if speed is None:
        details["check"] = "speed not checked: the file's rows carry no input.speed_rad_s or speed_rad_s"
        return True, None, details
    tol = speed_tolerance(lo, hi, speed)
    details["tolerance_rad_s"] = tol
    off = lo - speed if speed < lo else speed - hi
    trained = f"the trained range {range_text(lo, hi)} rad/s"
    if off > tol:
        details["in_range"] = False
        details["check"] = (f"speed {speed_text(speed)} rad/s lies outside {trained} "
                            f"({speed_text(off)} rad/s {'below' if speed < lo else 'above'} it, more than the "
                            f"tolerance of {speed_text(tol)} rad/s)")
        return False, details["check"], details
    details["in_range"] = True
    details["check"] = f"speed {speed_text(speed)} rad/s within {trained} (tolerance {speed_text(tol)} rad/s)"
    listed = (speed_dom or {}).get("speeds_rad_s")
    if listed:
        near = min(listed, key=lambda v: abs(v - speed))
        if abs(near - speed) > tol:
            details["check"] += (f"; between the trained speeds {', '.join(speed_text(v) for v in listed)} "
                                 f"rad/s, {speed_text(abs(near - speed))} rad/s from the nearest (how a model does "
                                 "between its speeds: evaluate with leave_speed_out)")
    return True, None, details


# ------------------------------------------------------------------ kinematics
#: A file's measured speed (tachometer, input encoder) and its stated speed (``speed_rad_s`` as given,
#: else the recording's label) may differ by this fraction, or by the 99th percentile of the training rows'
#: differences if larger.  The same allowance as :data:`SPEED_TOLERANCE`, the drift of a real drive
#: at the trained range's ends (an assumption, not a cited figure).
SPEED_AGREEMENT = SPEED_TOLERANCE
#: A file's kinematic labels (``mesh_hz``, ``speed_rad_s``) must give one of the model's mesh orders per
#: input revolution within this fraction.  Labels are exact ratios of tooth counts; one tooth more or
#: less on a ring of 100 changes the order by 1 %, ten times this.
KINEMATIC_LABEL_TOLERANCE = 1e-3
#: The mesh-line check's spectrum: Welch segments (Hann, half overlapping) of this many carrier
#: revolutions, the feature windows' default, so that the carrier sidebands (one carrier order apart)
#: are resolved as the features resolve them; at most :data:`MESH_MAX_SEGMENTS` of them.
MESH_SEGMENT_REVS = vocab.DEFAULT_WINDOW_REVS
MESH_MAX_SEGMENTS = 32
#: The mesh pattern (the mesh line and the sidebands of the mesh family) is tried at these scales of its
#: frequencies: a sample rate or a speed wrong by up to a factor of two either way.
MESH_SCALES = (0.5, 2.0)
#: Lines are counted below this fraction of the Nyquist frequency (the order tracker's passband edge,
#: features/FEATURES.md, "The order tracker's passband").
MESH_PASSBAND = 0.9
#: The pattern holds the first this many mesh harmonics, each with the first harmonic's sidebands and
#: weights (amplitude and phase modulation by the carrier and the planets repeat around every harmonic,
#: McFadden & Smith 1985).  With the first harmonic alone, a pattern scaled by two fitted the second
#: harmonic (stronger than the first on the paper preset's ring 2 between some 110 and 250 rad/s) better
#: than the first fitted itself; with three, a scale of two or a half matches only one harmonic in two
#: and half the sidebands.  Harmonics above :data:`MESH_PASSBAND` at a scale tried are left out there.
MESH_HARMONICS = 3
#: Each channel's amplitude spectrum is divided by its running median over this many carrier orders
#: (its floor: the structural resonances and the noise), so that a line counts by how far it stands out
#: of its neighbourhood, not by the resonance it sits on.  Eight orders hold some 60 bins of
#: :data:`MESH_SEGMENT_REVS`-revolution segments, against the few bins of a line's Hann main lobe and
#: resonances hundreds of hertz wide (an assumption; ``bench/mesh_line_check.py`` with 4 and 16 orders
#: gave the same verdicts at the right rate and at 0.8-1.25 times it, one or two runs apart at 0.5 and 2).
MESH_FLOOR_ORDERS = 8
#: A line counts at most this many times its floor: one mesh harmonic on a structural resonance (tens
#: of times its floor on the simulated ring) must not outweigh the pattern, else a scale that puts any
#: one line on it fits best (``tests/test_domain_kinematics.py``'s run read at 0.8 times its rate was
#: "found" at 1.87 times, the seventh harmonic, without the cap).  An assumption: 5, 10 and 20 gave the
#: same verdicts in ``bench/mesh_line_check.py``; 10 put the found scale of that run where it is (0.80).
MESH_LINE_CAP = 10.0
#: The pattern's match at a scale is the weighted mean of the whitened amplitudes at its lines; the
#: spectrum's typical match (the median over the scales tried) is its floor.  Above the floor, the
#: pattern where the kinematics put it must match at least this fraction as well as at the scale that
#: fits best.  An assumption, set between what ``bench/mesh_line_check.py`` measured (the paper preset's
#: ring 2 channels at 110-390 rad/s, 0 and 40 µm, 1 s at 20 dB, the weights of their own features): at
#: the right rate 0.62-1.00, at 0.95, 0.9, 0.8 and 1.25 times the rate at most 0.41, at 2 times at most
#: 0.57 (1 run of 10 in place); at 0.5 times 0.37-0.86 (read at half its rate, a recording shows its
#: second harmonic where the first is expected, with every other sideband: the check cannot tell these
#: apart; the speed agreement and the feature ranges remain for it).
MESH_MATCH_FRAC = 0.5
#: The best-fitting scale's match must be at least this many times the floor for the check to say
#: anything: else no mesh pattern stands out of the spectrum (a recording too short or too noisy, or of
#: another machine) and the rule is not checked.  An assumption: the measured runs gave 1.9-3.5 times at
#: any rate and 2.0-3.4 at the right one, Gaussian white noise of 1 and 10 s 1.02-1.10 times.
MESH_MIN_PROMINENCE = 1.5
#: Distinct gear sets a model's kinematics record at most (the most frequent, by training rows).
MAX_KINEMATIC_SETS = 12
_PLANET_LABEL = re.compile(r"^planet_(?P<name>.+)_hz$")
#: The first mesh harmonic's lines of the mesh family (features/FEATURES.md): mesh1, mesh1.sb+2c,
#: mesh1.sb-1p2, mesh1.sb+1p-1c, ...
_LINE = re.compile(r"^mesh1(?:\.sb(?P<k>[+-]\d+)(?:(?P<c>c)|p(?P<set>\d*)(?P<pc>[+-]1c)?))?$")
_TWO_PI = 2.0 * math.pi


def _numeric(rows: pd.DataFrame, col: str) -> np.ndarray:
    """A column as float (NaN where missing, not finite or not > 0)."""
    if col not in rows.columns:
        return np.full(len(rows), np.nan)
    v = np.array(pd.to_numeric(rows[col], errors="coerce"), dtype=float)
    v[~(np.isfinite(v) & (v > 0))] = np.nan
    return v


def _stated_speed(rows: pd.DataFrame) -> np.ndarray:
    """The label ``speed_rad_s`` (the set or the user's speed), else ``speed_nominal_rad_s``, rad/s."""
    s = _numeric(rows, vocab.LABEL_SPEED_RAD_S)
    return np.where(np.isfinite(s), s, _numeric(rows, vocab.LABEL_SPEED_NOMINAL_RAD_S))


def _kinematic_rows(rows: pd.DataFrame) -> tuple[np.ndarray, list[str]]:
    """Per row: mesh and carrier frequency per input revolution, then each planet set's order (carrier
    orders), from the labels (``Kinematics.from_labels``' names, planet sets sorted by name)."""
    f_in = _stated_speed(rows) / _TWO_PI
    carrier = _numeric(rows, vocab.LABEL_CARRIER_HZ)
    planets = sorted(str(c) for c in rows.columns
                     if (m := _PLANET_LABEL.match(str(c))) and m["name"] != "pass")
    cols = [_numeric(rows, vocab.LABEL_MESH_HZ) / f_in, carrier / f_in] + [_numeric(rows, c) / carrier
                                                                             for c in planets]
    return np.column_stack(cols), planets


def _within_run_spread(measured: np.ndarray, groups) -> float:
    """The 99th percentile of ``|v / (its run's median) - 1|`` over the rows with a measured speed."""
    v = pd.Series(np.asarray(measured, dtype=float))
    med = v.groupby(np.asarray(groups)).transform("median")
    dev = (v / med - 1.0).abs().to_numpy()
    dev = dev[np.isfinite(dev)]
    return float(np.percentile(dev, 99)) if len(dev) else 0.0


def _line_weights(X: np.ndarray, feature_names) -> dict | None:
    """The first mesh harmonic's lines and their typical training amplitudes: per channel the median of
    each line over the training rows, over the channel's sum (channels in any unit weigh alike), averaged
    over the channels; None without mesh lines among the features."""
    per: dict[str, dict[str, float]] = {}
    for j, n in enumerate(feature_names):
        if sensor_of(n) != "accel":
            continue
        ch = accel_channel(n)
        line = n[len(ch) + 1:]
        if _LINE.match(line) and np.isfinite(X[:, j]).any():
            per.setdefault(ch, {})[line] = float(np.nanmedian(np.abs(X[:, j])))
    out: dict[str, float] = {}
    for lines in per.values():
        total = sum(lines.values())
        for line, a in lines.items():
            out[line] = out.get(line, 0.0) + (a / total if total > 0 else 0.0) / len(per)
    return out if out and sum(out.values()) > 0 else None


def kinematics_domain(rows: pd.DataFrame, measured=None, groups=None, X=None, feature_names=None) -> dict | None:
    """The kinematics of the training rows, from their labels; None without ``mesh_hz``, ``carrier_hz``
    and a speed label.

    Returns
    -------
    dict or None
        ``sets``: each distinct gear set (at most :data:`MAX_KINEMATIC_SETS`) as ``mesh_per_input_rev``
        (mesh periods per revolution of the input member: ``mesh_hz / (speed_rad_s / 2 pi)``),
        ``carrier_per_input_rev``, ``mesh_order`` (carrier orders) and ``planet_orders``;
        ``planet_labels``; ``speed_spread`` (the 99th percentile of the measured speed's relative
        departure from its run's median: how much a training run's speed wandered); ``speed_agreement``
        (the 99th percentile of ``|measured / stated - 1|`` over the training rows, None without both);
        ``line_weights`` (the first mesh harmonic's lines, ``{"mesh1": w, "mesh1.sb+3c": w, ...}``, by
        their typical training amplitude, when ``X`` and ``feature_names`` give them: the mesh-line
        check's template); ``n_rows``; ``source``.
    """
    table, planets = _kinematic_rows(rows)
    ok = np.isfinite(table).all(axis=1)
    if not ok.any():
        return None
    sets, counts = np.unique(np.round(table[ok], 6), axis=0, return_counts=True)
    keep = np.argsort(-counts, kind="stable")[:MAX_KINEMATIC_SETS]
    out_sets = [{"mesh_per_input_rev": float(r[0]), "carrier_per_input_rev": float(r[1]),
                 "mesh_order": float(r[0] / r[1]), "planet_orders": [float(v) for v in r[2:]]} for r in sets[keep]]
    agreement, spread = None, 0.0
    if measured is not None:
        m = np.asarray(measured, dtype=float)
        stated = _stated_speed(rows)
        both = np.isfinite(m) & np.isfinite(stated)
        if both.any():
            agreement = float(np.percentile(np.abs(m[both] / stated[both] - 1.0), 99))
        if groups is not None and np.isfinite(m).any():
            spread = _within_run_spread(m, groups)
    weights = _line_weights(np.asarray(X, dtype=float), feature_names) if X is not None else None
    return {"sets": out_sets, "planet_labels": planets, "speed_spread": spread, "speed_agreement": agreement,
            "line_weights": weights, "n_rows": int(ok.sum()),
            "source": (f"the labels {vocab.LABEL_MESH_HZ}, {vocab.LABEL_CARRIER_HZ}, {vocab.LABEL_SPEED_RAD_S} "
                       f"(else {vocab.LABEL_SPEED_NOMINAL_RAD_S}) and {', '.join(planets) or 'no planet sets'} "
                       f"of {int(ok.sum())} training rows")}


def kinematics_card(kin: dict | None) -> dict:
    """The card's ``domain.kinematics``: what the model records and the rules with their tolerances."""
    return {
        **(kin or {"sets": None}),
        "rules": {
            "speed_agreement": (f"the measured speed (input.speed_rad_s from a tachometer or input encoder) and "
                                f"the stated one (speed_rad_s as given, else the recording's speed label) agree within "
                                f"{SPEED_AGREEMENT:.0%} (or the training rows' 99th percentile difference if "
                                "larger): a wrong sample rate scales the measured speed, not the stated one"),
            "labels": (f"a file's labels mesh_hz and speed_rad_s give the model's mesh periods per input "
                       f"revolution within {KINEMATIC_LABEL_TOLERANCE:g} (relative): else another gear set"),
            "mesh_line": (f"given the signals, the first mesh harmonic and its sidebands (the mesh family's lines, "
                          f"weighted by their training amplitudes, repeated around the first {MESH_HARMONICS} "
                          "harmonics) at the file's speed: Welch amplitude spectrum "
                          f"of {MESH_SEGMENT_REVS:g}-carrier-revolution Hann segments, divided by its running "
                          f"median over {MESH_FLOOR_ORDERS:g} carrier orders and capped at {MESH_LINE_CAP:g}, each line read as the "
                          "largest bin within 1 bin (plus the speed spread) of it; the pattern tried at scales "
                          f"{MESH_SCALES[0]:g}-{MESH_SCALES[1]:g} below {MESH_PASSBAND:g} of the Nyquist "
                          f"frequency; not checked unless its best match is {MESH_MIN_PROMINENCE:g} times the "
                          "median match over the scales; where the kinematics put it, it must match, above that "
                          f"median, at least {MESH_MATCH_FRAC:.0%} as well as at the best-fitting scale, or that "
                          "scale must lie within the tolerance"),
        },
        "speed_agreement_tolerance": SPEED_AGREEMENT, "label_tolerance": KINEMATIC_LABEL_TOLERANCE,
        "mesh_match_frac": MESH_MATCH_FRAC, "mesh_scales": list(MESH_SCALES), "mesh_harmonics": MESH_HARMONICS,
        "mesh_floor_orders": MESH_FLOOR_ORDERS, "mesh_line_cap": MESH_LINE_CAP, "mesh_min_prominence": MESH_MIN_PROMINENCE,
    }


def _line_order(line: str, planet_orders: list[float]) -> float | None:
    """A first-harmonic line's offset from the mesh order, in carrier orders (None: a planet set not known)."""
    m = _LINE.match(line)
    if m is None:
        return None
    if m["k"] is None:
        return 0.0
    k = float(m["k"])
    if m["c"]:
        return k
    s = int(m["set"] or 1) - 1
    if s >= len(planet_orders):
        return None
    return k * planet_orders[s] + (float(m["pc"][:-1]) if m["pc"] else 0.0)


def _pattern(kset: dict, sidebands: int, weights: dict | None) -> tuple[np.ndarray, np.ndarray]:
    """The carrier orders of the first mesh harmonic's lines and their weights: the training amplitudes'
    lines, else the mesh family's lines with ``sidebands`` (FEATURES.md) weighted alike."""
    P = [float(p) for p in kset.get("planet_orders") or []]
    if not weights:
        K = int(sidebands)
        names = ["mesh1"] + [f"mesh1.sb{s * k:+d}c" for k in range(1, K + 1) for s in (-1, 1)]
        names += [f"mesh1.sb{s * k:+d}p{i + 1 if i else ''}" for i in range(len(P)) for k in range(1, K + 1)
                  for s in (-1, 1)]
        names += [f"mesh1.sb{k:+d}p{i + 1 if i else ''}{c:+d}c" for i in range(len(P)) for k in (-1, 1)
                  for c in (-1, 1)] if K >= 1 else []
        weights = dict.fromkeys(names, 1.0)
    pairs = [(_line_order(n, P), float(w)) for n, w in weights.items()]
    pairs = [(float(kset["mesh_order"]) + o, w) for o, w in pairs if o is not None]
    o = np.array([o for o, _ in pairs])
    w = np.array([w for _, w in pairs])
    keep = (o > 0) & (w > 0)
    return o[keep], w[keep] / w[keep].sum()


def _pattern_match(A: np.ndarray, df: float, lines: np.ndarray, w: np.ndarray, tol_bins: int, s_lo: float,
                   s_hi: float, top: float):
    """The scales tried (1 among them) and how well the scaled lines match the whitened amplitude spectrum
    ``A``: per scale the weighted mean of ``A`` at the lines below ``top`` Hz (each read as the largest bin
    within ``tol_bins`` of it)."""
    from scipy.ndimage import maximum_filter1d

    A3 = maximum_filter1d(A, size=2 * tol_bins + 1, mode="constant")
    n_s = int(math.ceil(math.log(s_hi / s_lo) / math.log1p(0.5 * df / lines.max()))) + 1
    scales = np.unique(np.append(np.geomspace(s_lo, s_hi, n_s), 1.0))
    F = np.outer(scales, lines)
    W = np.where(F <= top, w, 0.0)
    idx = np.clip(np.rint(F / df).astype(np.int64), 0, len(A3) - 1)
    wsum = W.sum(axis=1)
    return scales, np.where(wsum > 0, (A3[idx] * W).sum(axis=1) / np.where(wsum > 0, wsum, 1.0), 0.0)


def mesh_line_check(kset: dict, x, fs: float, speed_rad_s: float, *, sidebands: int = vocab.DEFAULT_SIDEBANDS,
                    spread: float = 0.0, weights: dict | None = None) -> dict:
    """Whether the mesh line sits in a recording's spectrum where the kinematics ``kset`` put it.

    The expected mesh frequency is ``mesh_per_input_rev * speed_rad_s / 2 pi``.  The pattern is the
    first :data:`MESH_HARMONICS` mesh harmonics, each with the first harmonic's sidebands (the mesh
    family's lines, weighted by their typical training amplitudes ``weights``: so that a sideband
    stronger than the mesh line, as a planetary set's ring often shows, McFadden & Smith 1985, is
    expected as such).  The spectrum is the Welch amplitude spectrum of each channel divided by its
    running median over :data:`MESH_FLOOR_ORDERS` carrier orders (whitened: a line counts by how far it
    stands out of its neighbourhood, not by the structural resonance under it), averaged over the
    channels and capped at :data:`MESH_LINE_CAP`.  The pattern is scaled by every factor of :data:`MESH_SCALES` and matched with it: the
    weighted mean of the whitened amplitudes at the scaled lines (those below :data:`MESH_PASSBAND` of
    the Nyquist frequency).  The median match over the scales is the floor; the best-matching scale
    gives the frequency where the mesh line is *found*.  Checked when the best match stands
    :data:`MESH_MIN_PROMINENCE` times above the floor; then in place when the pattern where expected
    matches, above the floor, at least :data:`MESH_MATCH_FRAC` as well, or the best scale is within the
    tolerance (1 bin of the spectrum plus the speed ``spread``, relative, times the first harmonic's
    highest line; the lines are read within the spread times the highest line of all).

    Parameters
    ----------
    kset : dict
        One of :func:`kinematics_domain`'s ``sets``.
    x : array (n,) or (n, C)
        The channels' samples.
    fs : float
        Their sample rate, Hz (as the file was read).
    speed_rad_s : float
        The input member's speed, rad/s.
    sidebands : int
        K of the mesh family (the pattern's lines without ``weights``).
    spread : float
        The relative speed spread (a smeared line).
    weights : dict, optional
        :func:`kinematics_domain`'s ``line_weights``; None: the lines weighted alike.

    Returns
    -------
    dict
        ``checked``, ``in_place`` (when checked), ``expected_mesh_hz``, ``found_mesh_hz``, ``scale``
        (found / expected), ``match_ratio`` (where expected over best, each above the floor),
        ``prominence`` (best over floor), ``resolution_hz``, ``tolerance_hz``, ``sample_rate_hz``,
        ``speed_rad_s``, ``mesh_per_input_rev``; ``why`` when not checked.

    Examples
    --------
    A synthetic ring signal: a 40 Hz mesh with carrier sidebands (1 Hz carrier) and two harmonics, in
    noise, read at its rate and at 0.8 times it:

    >>> import numpy as np
    >>> kset = {"mesh_per_input_rev": 40.0, "carrier_per_input_rev": 1.0, "mesh_order": 40.0,
    ...         "planet_orders": []}
    >>> fs, t = 1000.0, np.arange(20000) / 1000.0
    >>> rng = np.random.default_rng(0)
    >>> x = sum(np.cos(2 * np.pi * h * 40.0 * t) * (1 + 0.5 * np.cos(2 * np.pi * 1.0 * t)) / h
    ...         for h in (1, 2, 3)) + 0.1 * rng.standard_normal(len(t))
    >>> speed = 2 * np.pi * 1.0          # one input revolution a second
    >>> d = mesh_line_check(kset, x, fs, speed, sidebands=1)
    >>> d["in_place"], round(d["expected_mesh_hz"], 1)
    (True, 40.0)
    >>> d = mesh_line_check(kset, x, 0.8 * fs, speed, sidebands=1)
    >>> d["in_place"], round(d["scale"], 2)
    (False, 0.8)
    """
    from scipy.fft import next_fast_len
    from scipy.ndimage import percentile_filter
    from scipy.signal import welch

    f_in = float(speed_rad_s) / _TWO_PI
    f_c = kset["carrier_per_input_rev"] * f_in
    f_e = kset["mesh_per_input_rev"] * f_in
    orders, w = _pattern(kset, sidebands, weights)
    M = float(kset["mesh_order"])
    orders = np.concatenate([orders + (h - 1) * M for h in range(1, MESH_HARMONICS + 1)])
    w = np.tile(w, MESH_HARMONICS)
    first = orders[: len(orders) // MESH_HARMONICS]
    lines = orders * f_c
    top = MESH_PASSBAND * fs / 2.0
    d = {"checked": False, "expected_mesh_hz": f_e, "speed_rad_s": float(speed_rad_s), "sample_rate_hz": float(fs),
         "mesh_per_input_rev": kset["mesh_per_input_rev"]}
    s_lo, s_hi = MESH_SCALES[0], min(MESH_SCALES[1], top / (first.max() * f_c))
    x = np.asarray(x, dtype=float).reshape(len(x), -1)
    nseg = int(min(len(x), next_fast_len(int(math.ceil(MESH_SEGMENT_REVS * fs / f_c)))))
    if s_hi <= 1.0 or nseg < 16:
        d["why"] = (f"the recording holds {len(x)} samples, too few for a spectrum" if s_hi > 1.0 else
                    f"the mesh line and its sidebands, expected up to {first.max() * f_c:.1f} Hz, lie above "
                    f"{MESH_PASSBAND:g} of the Nyquist frequency ({top:.1f} Hz at {fs:g} Hz)")
        return d
    f, P = welch(x[: nseg * (MESH_MAX_SEGMENTS + 1) // 2], fs=fs, window="hann", nperseg=nseg,
                 noverlap=nseg // 2, detrend="constant", scaling="spectrum", axis=0)
    df = fs / nseg
    A = np.sqrt(P)
    floor = percentile_filter(A, 50, size=(2 * int(MESH_FLOOR_ORDERS * f_c / (2 * df)) + 1, 1), mode="nearest")
    live = (floor > 0).all(axis=0) & (A.max(axis=0) > 0)
    if not live.any():
        d["why"] = "the channels are silent around the mesh frequency"
        return d
    A = np.minimum((A[:, live] / floor[:, live]).mean(axis=1), MESH_LINE_CAP)
    tol_bins = 1 + int(float(spread) * lines.max() / df)        # whole bins the speed spread smears a line by
    tol_hz = (1 + int(float(spread) * first.max() * f_c / df)) * df   # ... the first harmonic: where it is found
    scales, E = _pattern_match(A, df, lines, w, tol_bins, s_lo, s_hi, top)
    best = int(np.argmax(E))
    base = float(np.median(E))
    at_one = float(E[np.searchsorted(scales, 1.0)])
    prominence = float(E[best] / base) if base > 0 else float("inf")
    ratio = float(max(at_one - base, 0.0) / (E[best] - base)) if E[best] > base else 1.0
    d.update(found_mesh_hz=float(scales[best] * f_e), scale=float(scales[best]), match_ratio=ratio,
             prominence=prominence, resolution_hz=df, tolerance_hz=tol_hz, lines=int(len(first)))
    if prominence < MESH_MIN_PROMINENCE:
        d["why"] = (f"no mesh pattern stands out of the spectrum (its best match is {prominence:.2f} times the "
                    f"spectrum's typical one, less than {MESH_MIN_PROMINENCE:g}): too short, too noisy, or "
                    "another machine")
        return d
    d["checked"] = True
    d["in_place"] = bool(ratio >= MESH_MATCH_FRAC or abs(scales[best] - 1.0) * f_e <= tol_hz)
    return d


def _mesh_text(d: dict, source: str) -> str:
    """A mesh-line check in words: in place, or expected and found with what would put it there."""
    fe, fs, v = d["expected_mesh_hz"], d["sample_rate_hz"], d["speed_rad_s"]
    expected = (f"expected at {fe:.1f} Hz ({d['mesh_per_input_rev']:.4g} mesh periods per input revolution at "
                f"{speed_text(v)} rad/s, {source})")
    if d["in_place"]:
        return (f"mesh line where the model's kinematics put it: {expected}; the mesh line and its sidebands "
                f"match the spectrum there {d['match_ratio']:.0%} as well as at the best-fitting scale, above its floor "
                f"(at least {MESH_MATCH_FRAC:.0%}; bins of {d['resolution_hz']:.2g} Hz)")
    s = d["scale"]
    return (f"the mesh line is not where the model's kinematics put it: {expected}, found at "
            f"{d['found_mesh_hz']:.1f} Hz, {s:.3f} times that (the mesh line and its sidebands match the "
            f"spectrum best there; where expected only {d['match_ratio']:.0%} as well above the spectrum's floor, less than "
            f"{MESH_MATCH_FRAC:.0%}); at {speed_text(v)} rad/s the recording's sample rate would be "
            f"{fs / s:.6g} Hz, not the {fs:.6g} Hz it was read with (check sample_rate), or a speed of "
            f"{speed_text(v * s)} rad/s would put it there (check speed_rad_s), or the gear set is another "
            "(check the preset)")


def _median(v: np.ndarray) -> float | None:
    v = v[np.isfinite(v)]
    return float(np.median(v)) if len(v) else None


def _speed_agreement(measured: np.ndarray, stated: np.ndarray, kin: dict | None) -> tuple[bool | None, str, dict]:
    """Rule 1: the measured and the stated speed agree (None: not checked); the text; the figures."""
    m, s = _median(measured), _median(stated)
    both = np.isfinite(measured) & np.isfinite(stated)
    nominal = bool(both.any() and np.all(np.abs(measured[both] / stated[both] - 1.0) < 1e-9))
    tol = max(SPEED_AGREEMENT, (kin or {}).get("speed_agreement") or 0.0)
    d = {"measured_speed_rad_s": None if nominal else m, "stated_speed_rad_s": s, "tolerance": tol}
    if s is None or m is None or nominal:
        why = ("no stated speed (speed_rad_s as given, else the recording's speed label)" if s is None else
               "no measured speed" if m is None else
               "the file's input.speed_rad_s is its stated speed (no tachometer or input encoder measured it)")
        return None, f"speed agreement not checked: {why}", d
    r = m / s
    d["ratio"] = r
    if abs(r - 1.0) <= tol:
        return True, (f"measured speed {speed_text(m)} rad/s agrees with the stated {speed_text(s)} rad/s "
                      f"(within {tol:.0%})"), d
    return False, (f"the measured speed {speed_text(m)} rad/s (tachometer or input encoder) is {r:.3f} times "
                   f"the stated {speed_text(s)} rad/s (speed_rad_s as given, else the recording's speed label), more than "
                   f"the {tol:.0%} they may differ: a sample rate given as {r:.3f} times the true one reads "
                   f"every frequency, the tachometer's too, at {r:.3f} times its true value (check sample_rate), "
                   "or the stated speed is wrong (check speed_rad_s)"), d


def _label_agreement(rows: pd.DataFrame, kin: dict) -> tuple[bool | None, str, dict]:
    """Rule 2: the file's kinematic labels give one of the model's mesh orders per input revolution."""
    table, _ = _kinematic_rows(rows)
    o = _median(table[:, 0])
    if o is None:
        return None, "kinematic labels not checked: the file's rows have no mesh_hz and speed_rad_s labels", {}
    near = min(kin["sets"], key=lambda k: abs(k["mesh_per_input_rev"] / o - 1.0))["mesh_per_input_rev"]
    d = {"file_mesh_per_input_rev": o, "model_mesh_per_input_rev": near}
    if abs(near / o - 1.0) <= KINEMATIC_LABEL_TOLERANCE:
        return True, f"kinematic labels agree ({o:.4g} mesh periods per input revolution)", d
    return False, (f"the recording's labels put the mesh at {o:.4g} periods per input revolution "
                   f"(mesh_hz / (speed_rad_s / 2 pi)), the model's kinematics at {near:.4g}: another gear set"), d


def kinematics_check(kin: dict | None, rows: pd.DataFrame, *, recorded: bool = True, signal=None,
                     sidebands: int = vocab.DEFAULT_SIDEBANDS) -> tuple[bool, str | None, dict]:
    """The kinematic rules for one file's rows (module docstring): in domain?, the reason, the figures.

    Parameters
    ----------
    kin : dict or None
        The model's :func:`kinematics_domain` (None: its training table had no kinematic labels).
    rows : pandas.DataFrame
        The file's rows of the feature table (``input.speed_rad_s``, labels).
    recorded : bool
        False for a model file from before planetvib recorded kinematics (``kin`` is then None).
    signal : tuple or str, optional
        ``(samples (n, C), sample_rate_hz, channel names)`` of the file's channels the model uses, or
        why there are none; None when the features alone were given.
    sidebands : int
        K of the mesh family (the model's extraction).

    Returns
    -------
    (bool, str or None, dict)
        The dict holds ``speed_agreement``, ``labels``, ``mesh_line`` (each with ``ok``: True, False or
        None when not checked) and ``check``, every rule's verdict in words.
    """
    measured, stated = _numeric(rows, MEASURED_SPEED), _numeric(rows, vocab.LABEL_SPEED_RAD_S)
    ok1, text1, d1 = _speed_agreement(measured, stated, kin)
    results = [("speed_agreement", ok1, text1, d1)]
    if kin is None:
        why = ("the model file records no kinematics (written before planetvib recorded them)" if not recorded
               else "the training table had no kinematic labels (mesh_hz, carrier_hz, speed_rad_s)")
        results.append(("labels", None, f"kinematics not checked: {why}", {}))
    else:
        results.append(("labels", *_label_agreement(rows, kin)))
        results.append(("mesh_line", *_mesh_rule(kin, measured, stated, d1, signal, sidebands)))
    details = {name: {"ok": ok, "check": text, **d} for name, ok, text, d in results}
    details["check"] = "; ".join(text for _, _, text, _ in results)
    bad = [text for _, ok, text, _ in results if ok is False]
    return not bad, "; ".join(bad) or None, details


def _mesh_rule(kin: dict, measured, stated, d1: dict, signal, sidebands) -> tuple[bool | None, str, dict]:
    """Rule 3: the mesh line in the file's spectrum (given its signals), at its measured else stated speed."""
    m = d1.get("measured_speed_rad_s")
    speed, source = (m, "the measured speed") if m is not None else (_median(stated), "the stated speed")
    if speed is None and _median(measured) is not None:
        speed, source = _median(measured), "the file's input.speed_rad_s"
    if signal is None or isinstance(signal, str) or speed is None:
        why = (signal if isinstance(signal, str) else "the file's rows give no speed" if speed is None else
               "score_table was given the features only (pass read_options=, the options the features were "
               "read with, or recordings=)")
        return None, f"mesh line not checked: {why}", {}
    x, fs, channels = signal
    spread = float(kin.get("speed_spread") or 0.0)
    found = [mesh_line_check(k, x, fs, speed, sidebands=sidebands, spread=spread, weights=kin.get("line_weights"))
             for k in kin["sets"]]
    checked = [d for d in found if d["checked"]]
    if not checked:
        return None, f"mesh line not checked: {found[0]['why']}", found[0]
    best = max(checked, key=lambda d: d["match_ratio"])
    best["channels"] = list(channels)
    return best["in_place"], _mesh_text(best, source), best
