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
threshold.  A file is **out of domain** when more than
:data:`FILE_WINDOW_FRAC` of its windows are outside, or when its mean
novelty score exceeds the threshold; the reason names the features that
fell outside most often.  Thresholds are per-window quantiles of the
training data, so an in-domain file (whose mean score sits near the
training mean) is far from them: the checks are meant to catch data of a
different kind (another machine, sensor, unit, speed range), not to grade
small drifts.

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
"""
from __future__ import annotations

import numpy as np
from sklearn.model_selection import GroupKFold

from ._candidates import make_domain_detector
from ._table import finite_or_nan

__all__ = ["RANGE_PERCENTILES", "RANGE_MARGIN", "WINDOW_FEATURE_FRAC", "FILE_WINDOW_FRAC", "NOVELTY_QUANTILE",
           "SPEED_RANGE_TOLERANCE", "SPEED_TOLERANCE", "speed_domain", "speed_tolerance", "speed_check"]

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


def window_checks(domain: dict, X: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per window: features outside (n, F) bool, novelty score (n,), window outside (n,) bool."""
    nan = np.isnan(X)
    with np.errstate(invalid="ignore"):
        outside = (X < domain["lo"]) | (X > domain["hi"]) | (nan & ~domain["had_nan"])
    novelty = -domain["detector"].score_samples(finite_or_nan(X))
    win_out = (outside.mean(axis=1) > domain["window_feature_frac"]) | (novelty > domain["threshold"])
    return outside, novelty, win_out


def file_verdict(domain: dict, feature_names: list[str], X: np.ndarray, outside: np.ndarray,
                 novelty: np.ndarray, win_out: np.ndarray) -> tuple[bool, str | None, dict]:
    """In domain?, the reason when not, and the figures behind the verdict, for one file's windows."""
    n = len(novelty)
    n_out = int(win_out.sum())
    mean_score = float(novelty.mean())
    thr = domain["threshold"]
    counts = outside.sum(axis=0)
    top = [int(i) for i in np.argsort(-counts, kind="stable")[:TOP_FEATURES] if counts[i] > 0]
    top_features = []
    for i in top:
        col = X[:, i]
        if np.isnan(col).all() or (np.isnan(col[outside[:, i]]).all()):
            where = "missing"
        else:
            where = "above" if np.nanmedian(col[outside[:, i]]) > domain["hi"][i] else "below"
        top_features.append({"feature": feature_names[i], "windows_outside": int(counts[i]), "where": where,
                             "training_range": [float(domain["p_lo"][i]), float(domain["p_hi"][i])]})
    details = {"windows_outside": n_out, "n_windows": n, "mean_novelty_score": mean_score,
               "novelty_threshold": thr, "top_features_outside": top_features}
    reasons = []
    if n_out > domain["file_window_frac"] * n:
        reasons.append(f"{n_out} of {n} windows lie outside the training domain "
                       f"(more than {domain['file_window_frac']:.0%})")
    if mean_score > thr:
        reasons.append(f"mean novelty score {mean_score:.3f} exceeds the training threshold {thr:.3f}")
    if not reasons:
        return True, None, details
    if top_features:
        reasons.append("features outside their training range: " + ", ".join(
            f"{t['feature']} ({t['windows_outside']}/{n} windows, {t['where']})" for t in top_features))
    return False, "; ".join(reasons), details


def domain_card(domain: dict, feature_names: list[str]) -> dict:
    """The card's ``domain`` section (JSON)."""
    return {
        "method": ("per-feature training percentiles widened by a margin, and an IsolationForest novelty "
                   "score on median-imputed standardised features"),
        "percentiles": list(RANGE_PERCENTILES),
        "margin": RANGE_MARGIN,
        "rule": (f"a window is outside when more than {WINDOW_FEATURE_FRAC:.0%} of its features lie outside "
                 f"their widened range (or are NaN where training never was) or its novelty score exceeds "
                 f"the threshold; a file is out of domain when more than {FILE_WINDOW_FRAC:.0%} of its windows "
                 f"are outside or its mean novelty score exceeds the threshold"),
        "window_feature_frac": WINDOW_FEATURE_FRAC,
        "file_window_frac": FILE_WINDOW_FRAC,
        "novelty": {"detector": "IsolationForest(n_estimators=100), score = -score_samples",
                    "threshold_quantile": NOVELTY_QUANTILE, "threshold": domain["threshold"],
                    "threshold_from": domain["threshold_from"],
                    "train_mean_score": domain["train_mean_score"]},
        "speed": {"range_rad_s": (domain.get("speed") or {}).get("range_rad_s"),
                  "rule": (f"a file whose speed (the median of its rows' input.speed_rad_s, else speed_rad_s) lies "
                           f"outside the trained range by more than the larger of {SPEED_RANGE_TOLERANCE:.0%} of "
                           f"the range's width and {SPEED_TOLERANCE:.0%} of the nearer end is out of domain; a "
                           "file without a speed is not checked for it"),
                  "range_tolerance": SPEED_RANGE_TOLERANCE, "speed_tolerance": SPEED_TOLERANCE},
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
        details["check"] = ("speed not checked: the model records no trained speed range (trained before "
                            "planetvib recorded one)")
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
                                 "between its speeds: planetvib evaluate --leave-speed-out)")
    return True, None, details
