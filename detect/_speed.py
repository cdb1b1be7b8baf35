"""Evaluation over speed: a detector for a speed range, not for two speeds (issue 15).

A model trained at some speeds is worth what it does at the others.  Two
evaluations measure it, both over whole runs (a run is never on both sides):

* **A held-out band** (``evaluate(held_out_speeds=(lo, hi))``): train on the
  runs whose speed lies outside ``[lo, hi]`` rad/s, test on the runs inside.
  A band with training speeds on both sides is interpolation; a band at an
  end of the speeds is extrapolation, and the report says which.
* **Leave one speed bin out** (``evaluate(leave_speed_out=True | n_bins)``):
  the runs binned by speed (:func:`speed_bins`), each bin held out in turn
  and the configuration trained on the runs of the others.  A bin beyond
  the training speeds of its turn (an end bin) is extrapolation.

A run's speed (:func:`run_speeds`) is the median over its rows of
``input.speed_rad_s`` (the input member's speed measured over each window
from the tachometer or the input encoder, rad/s), or, for a run without it,
of the label ``speed_rad_s`` (the run's set speed), else of
``speed_nominal_rad_s`` (the dataset's nominal speed).  The figures are those of the grouped evaluation,
for the windows and for the file verdicts (the class of the highest mean
window probability, as ``planetvib score`` gives it), for the main sensor
set and, when the table has accelerometer and shaft-encoder features, for
each sensor set.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd

from planetvib import vocab
from planetvib.errors import ConfigError

from . import _cv
from ._domain import SPEED_RESOLUTION_RAD_S, distinct_speeds, range_text, speed_text
from ._sensors import SET_HEADS
from ._table import MEASURED_SPEED, Prepared

__all__ = ["LEAVE_SPEED_OUT_BINS", "SPEED_RESOLUTION_RAD_S", "RunSpeeds", "run_speeds", "speed_bins",
           "plot_speed"]

#: Bins of ``leave_speed_out=True``.
LEAVE_SPEED_OUT_BINS = 6


# ----------------------------------------------------------------- run speeds
@dataclass
class RunSpeeds:
    """The speed of every run (group) of a prepared table."""

    speed: np.ndarray      # (n_groups,) rad/s, NaN for a run with none of the columns
    row: np.ndarray        # (n_rows,) the speed of each row's run
    source: str            # how they were found, in words
    counts: dict           # {column: runs whose speed came from it}, in the order tried


def _group_median(values: np.ndarray | None, groups: np.ndarray, n_groups: int) -> np.ndarray:
    if values is None:
        return np.full(n_groups, np.nan)
    med = pd.Series(values).groupby(np.asarray(groups)).median()
    return med.reindex(range(n_groups)).to_numpy(dtype=float)


def _column(rows: pd.DataFrame, col: str) -> np.ndarray | None:
    if col not in rows.columns:
        return None
    v = np.array(pd.to_numeric(rows[col], errors="coerce"), dtype=float)
    v[~np.isfinite(v)] = np.nan
    return v


#: Where a run's speed is taken from, in order: the speed measured over each window (a feature
#: column), the run's speed label, the dataset's nominal speed.
SPEED_COLUMNS = (MEASURED_SPEED, vocab.LABEL_SPEED_RAD_S, vocab.LABEL_SPEED_NOMINAL_RAD_S)


def run_speeds(p: Prepared) -> RunSpeeds | None:
    """Each run's speed in rad/s; None when no run has one.

    The median over the run's rows of the first of :data:`SPEED_COLUMNS`
    that the run has: ``input.speed_rad_s`` (measured over each window from
    the tachometer or the input encoder), the label ``speed_rad_s``, the
    label ``speed_nominal_rad_s``.  Every row of a run gets the run's speed,
    so a split by speed never splits a run.
    """
    G = p.n_groups
    values = {MEASURED_SPEED: p.measured_speed,
              vocab.LABEL_SPEED_RAD_S: _column(p.rows, vocab.LABEL_SPEED_RAD_S),
              vocab.LABEL_SPEED_NOMINAL_RAD_S: _column(p.rows, vocab.LABEL_SPEED_NOMINAL_RAD_S)}
    speed = np.full(G, np.nan)
    counts = {}
    for col in SPEED_COLUMNS:
        med = _group_median(values[col], p.groups, G)
        take = ~np.isfinite(speed) & np.isfinite(med)
        speed[take] = med[take]
        if take.any():
            counts[col] = int(take.sum())
    if not counts:
        return None
    first, *rest = counts
    source = f"the median of {first} over each run's rows"
    if rest:
        source += " (" + ", ".join(f"{counts[c]} runs without it: of {c}" if i == 0 else f"{counts[c]}: of {c}"
                                   for i, c in enumerate(rest)) + ")"
    return RunSpeeds(speed=speed, row=speed[p.groups], source=source, counts=counts)


# ------------------------------------------------------------------ arguments
def check_band(held_out_speeds) -> tuple[float, float] | None:
    """``held_out_speeds`` as ``(lo, hi)`` floats (rad/s), None for none."""
    if held_out_speeds is None:
        return None
    expected = "None or a pair (lo, hi) of speeds in rad/s with 0 <= lo < hi"
    hint = "e.g. (150, 300): train on the runs outside 150-300 rad/s, test on the runs inside"
    if isinstance(held_out_speeds, (str, bytes, dict)):
        raise ConfigError("held_out_speeds", held_out_speeds, expected, hint=hint)
    try:
        lo, hi = (float(v) for v in held_out_speeds)
    except (TypeError, ValueError):
        raise ConfigError("held_out_speeds", held_out_speeds, expected, hint=hint) from None
    if not (math.isfinite(lo) and math.isfinite(hi) and 0.0 <= lo < hi):
        raise ConfigError("held_out_speeds", held_out_speeds, expected, hint=hint)
    return lo, hi


def check_bins(leave_speed_out) -> int | None:
    """``leave_speed_out`` as a number of bins, None for none."""
    if leave_speed_out is None or leave_speed_out is False:
        return None
    if leave_speed_out is True:
        return LEAVE_SPEED_OUT_BINS
    if isinstance(leave_speed_out, (int, np.integer)) and not isinstance(leave_speed_out, bool) \
            and leave_speed_out >= 2:
        return int(leave_speed_out)
    raise ConfigError("leave_speed_out", leave_speed_out,
                      f"False, True ({LEAVE_SPEED_OUT_BINS} speed bins) or a number of speed bins >= 2")


# ----------------------------------------------------------------------- bins
def speed_bins(speeds, n_bins: int) -> tuple[list[dict], np.ndarray, str]:
    """Bins of speeds (rad/s): the bins, each speed's bin, and the rule in words.

    With at most ``n_bins`` distinct speeds (to
    :data:`SPEED_RESOLUTION_RAD_S`), one bin per distinct speed, its edges
    halfway to its neighbours (a two-speed dataset gives two bins whatever
    ``n_bins``); otherwise ``n_bins`` equal-width bins over the speeds'
    range.  Bins that hold no speed are left out.

    Parameters
    ----------
    speeds : array-like, shape (n,)
        rad/s; NaN for unknown.
    n_bins : int
        At most this many bins (>= 1).

    Returns
    -------
    bins : list of dict
        In increasing speed: ``lo_rad_s``, ``hi_rad_s`` (edges; the outer
        ones at the extreme speeds), ``centre_rad_s`` (the distinct speed, or
        the middle of the edges).
    index : ndarray of int, shape (n,)
        Each speed's bin in ``bins``, -1 for NaN.
    rule : str
    """
    s = np.asarray(speeds, dtype=float)
    ok = np.isfinite(s)
    index = np.full(len(s), -1, dtype=np.int64)
    if not ok.any():
        return [], index, "no speed"
    lo, hi = float(s[ok].min()), float(s[ok].max())
    distinct = np.unique(np.round(s[ok] / SPEED_RESOLUTION_RAD_S) * SPEED_RESOLUTION_RAD_S)
    if len(distinct) <= n_bins:
        inner = (distinct[1:] + distinct[:-1]) / 2.0
        lows, highs, centres = np.r_[lo, inner], np.r_[inner, hi], distinct
        rule = (f"one bin per distinct speed ({len(distinct)}, to {SPEED_RESOLUTION_RAD_S:g} rad/s), "
                "its edges halfway to its neighbours")
    else:
        edges = np.linspace(lo, hi, n_bins + 1)
        inner, lows, highs = edges[1:-1], edges[:-1], edges[1:]
        centres = (lows + highs) / 2.0
        rule = f"{n_bins} equal-width bins over {range_text(lo, hi)} rad/s"
    raw = np.searchsorted(inner, s[ok], side="right")
    used = np.unique(raw)
    if len(used) < len(lows):
        rule += f"; {len(lows) - len(used)} bins hold no run and are left out"
    remap = {int(b): i for i, b in enumerate(used)}
    index[ok] = [remap[int(b)] for b in raw]
    bins = [{"lo_rad_s": float(lows[b]), "hi_rad_s": float(highs[b]), "centre_rad_s": float(centres[b])}
            for b in used]
    return bins, index, rule


# ----------------------------------------------------------------------- plan
@dataclass
class SpeedPlan:
    """What the speed evaluation will hold out, checked before any model is fitted."""

    speeds: RunSpeeds
    band: tuple[float, float] | None = None
    band_split: tuple[np.ndarray, np.ndarray] | None = None    # (train, test) row indices
    n_bins: int | None = None
    bins: list[dict] | None = None
    bin_of_run: np.ndarray | None = None                       # (n_groups,) -1 without a speed
    bin_rule: str | None = None
    folds: list[tuple[np.ndarray, np.ndarray]] = field(default_factory=list)   # per bin (train, test)


def _class_names(p: Prepared, idx) -> list[str]:
    return [p.classes[int(c)] for c in np.unique(p.y[idx])]


def _no_speed_error(band, n_bins) -> ConfigError:
    name, value = ("held_out_speeds", band) if band is not None else ("leave_speed_out", n_bins)
    return ConfigError(name, value, "a feature table whose rows carry the runs' speed",
                       hint="no row has a value of " + ", ".join(SPEED_COLUMNS))


def require_speeds(df: pd.DataFrame, *, band, n_bins) -> None:
    """Refuse a speed evaluation of a table without any speed, before anything is prepared or fitted."""
    if band is None and n_bins is None or not isinstance(df, pd.DataFrame):
        return
    for col in SPEED_COLUMNS:
        if col in df.columns and np.isfinite(np.array(pd.to_numeric(df[col], errors="coerce"), dtype=float)).any():
            return
    raise _no_speed_error(band, n_bins)


def plan_speed(p: Prepared, *, band: tuple[float, float] | None, n_bins: int | None) -> SpeedPlan | None:
    """The runs each speed evaluation trains and tests on; None when none is asked for.

    Raises
    ------
    ConfigError
        The table has no speed (naming ``held_out_speeds`` or
        ``leave_speed_out``); the band leaves no run inside or outside it,
        or fewer than two classes outside it; the runs' speeds fall into one
        bin.
    """
    if band is None and n_bins is None:
        return None
    rs = run_speeds(p)
    if rs is None:
        raise _no_speed_error(band, n_bins)
    known = np.isfinite(rs.speed)
    span = (f"the {int(known.sum())} runs' speeds span {range_text(np.nanmin(rs.speed), np.nanmax(rs.speed))} "
            "rad/s")
    plan = SpeedPlan(speeds=rs, band=band, n_bins=n_bins)
    if band is not None:
        lo, hi = band
        s = rs.row
        inside = (s >= lo) & (s <= hi)
        outside = np.isfinite(s) & ~inside
        tr, te = np.flatnonzero(outside), np.flatnonzero(inside)
        if not len(tr) or not len(te):
            n_in = len(np.unique(p.groups[te]))
            raise ConfigError("held_out_speeds", band, "a band with runs inside it (to test) and outside it "
                              "(to train on)", hint=f"{span}: {n_in} inside the band, "
                                                    f"{int(known.sum()) - n_in} outside")
        if len(np.unique(p.y[tr])) < 2:
            raise ConfigError("held_out_speeds", band, "a band that leaves runs of at least two classes outside "
                              "it to train on", hint=f"every run outside the band is {_class_names(p, tr)[0]!r}")
        plan.band_split = (tr, te)
    if n_bins is not None:
        bins, idx, rule = speed_bins(rs.speed, n_bins)
        if len(bins) < 2:
            raise ConfigError("leave_speed_out", n_bins, "runs at speeds in at least two bins",
                              hint=f"{span}: one speed bin, nothing to train on when it is held out")
        plan.bins, plan.bin_of_run, plan.bin_rule = bins, idx, rule
        row_bin = idx[p.groups]
        plan.folds = [(np.flatnonzero((row_bin >= 0) & (row_bin != b)), np.flatnonzero(row_bin == b))
                      for b in range(len(bins))]
    return plan


# ------------------------------------------------------------------- figures
@dataclass
class Arm:
    """One feature set the speed figures are computed on (the main set, or one sensor set)."""

    X: np.ndarray | None          # (n, F) finite or NaN; None when the set has no usable column
    est: Any
    n_features: int
    families: list[str]
    reason: str | None = None     # why X is None
    same_as_main: bool = False    # the main set's columns: reuse its probabilities


def _figures(p: Prepared, proba: np.ndarray, idx: np.ndarray) -> dict:
    """Windows (with confusion matrix and per class) and file verdicts of the rows ``idx``."""
    pred = proba[idx].argmax(axis=1)
    w = _cv.full_report(p.y[idx], pred, p.classes)
    f = _cv.file_report(p.y[idx], proba[idx], p.groups[idx], p.classes)
    return {**w, "file_balanced_accuracy": f["balanced_accuracy"], "file_macro_f1": f["macro_f1"],
            "n_files": f["n_files"], "file_confusion_matrix": f["confusion_matrix"]}


def _light(p: Prepared, proba: np.ndarray, idx: np.ndarray) -> dict:
    """Balanced accuracy and macro-F1 of the windows, balanced accuracy of the file verdicts."""
    w = _cv.scores(p.y[idx], proba[idx].argmax(axis=1))
    f = _cv.file_report(p.y[idx], proba[idx], p.groups[idx], p.classes)
    return {**w, "file_balanced_accuracy": f["balanced_accuracy"], "n_files": f["n_files"]}


_NO_FIGURES = {"balanced_accuracy": None, "macro_f1": None, "file_balanced_accuracy": None, "n_files": None}


def _speeds_of(rs: RunSpeeds, p: Prepared, idx: np.ndarray) -> np.ndarray:
    return rs.speed[np.unique(p.groups[idx])]


def _by_speed(p: Prepared, rs: RunSpeeds, proba: np.ndarray, te: np.ndarray) -> list[dict]:
    """The test rows ``te`` in speed bins (:func:`speed_bins` of their runs' speeds), figures per bin."""
    g = np.unique(p.groups[te])
    bins, idx, _ = speed_bins(rs.speed[g], LEAVE_SPEED_OUT_BINS)
    bin_of = dict(zip(g.tolist(), idx.tolist()))
    row_bin = np.array([bin_of[int(x)] for x in p.groups[te]])
    out = []
    for b, edges in enumerate(bins):
        rows = te[row_bin == b]
        runs = np.unique(p.groups[rows])
        out.append({**edges, "speed_rad_s": float(np.median(rs.speed[runs])), "n_runs": int(len(runs)),
                    "n_rows": int(len(rows)), **_light(p, proba, rows)})
    return out


def _extrapolates(train_speeds: np.ndarray, test_speeds: np.ndarray) -> bool:
    """A test speed below every training speed or above every one."""
    return bool(test_speeds.min() < train_speeds.min() or test_speeds.max() > train_speeds.max())


def _held_out(p: Prepared, plan: SpeedPlan, main: Arm, arms: dict[str, Arm] | None, *, sensors, n_jobs) -> dict:
    rs = plan.speeds
    tr, te = plan.band_split
    K = len(p.classes)
    s_tr, s_te = _speeds_of(rs, p, tr), _speeds_of(rs, p, te)
    ext = _extrapolates(s_tr, s_te)
    folds = [(tr, te)]
    main_proba = _cv.oof_proba(main.est, main.X, _cv.fit_target(main.est, p), folds, K, n_jobs=n_jobs)
    entry: dict[str, Any] = {
        "band_rad_s": list(plan.band), "extrapolation": ext,
        "kind": "extrapolation" if ext else "interpolation",
        "train_speed_range_rad_s": [float(s_tr.min()), float(s_tr.max())],
        "test_speed_range_rad_s": [float(s_te.min()), float(s_te.max())],
        "train_speeds_rad_s": distinct_speeds(s_tr), "test_speeds_rad_s": distinct_speeds(s_te),
        "n_train_runs": int(len(s_tr)), "n_test_runs": int(len(s_te)),
        "n_train_rows": int(len(tr)), "n_test_rows": int(len(te)),
        "train_runs": sorted(p.group_names[np.unique(p.groups[tr])].tolist()),
        "test_runs": sorted(p.group_names[np.unique(p.groups[te])].tolist()),
        "sensors": sensors, "n_features": main.n_features,
        **_figures(p, main_proba, te), "by_speed": _by_speed(p, rs, main_proba, te), "sensor_sets": None,
    }
    if arms:
        sets = {}
        for name, arm in arms.items():
            e: dict[str, Any] = {"n_features": arm.n_features, "families": arm.families}
            if arm.X is None:
                e.update({**_NO_FIGURES, "macro_f1": None, "confusion_matrix": None, "per_class": None,
                          "by_speed": [], "reason": arm.reason})
            else:
                proba = main_proba if arm.same_as_main else _cv.oof_proba(arm.est, arm.X, _cv.fit_target(arm.est, p), folds, K,
                                                                          n_jobs=n_jobs)
                e.update({**_figures(p, proba, te), "by_speed": _by_speed(p, rs, proba, te), "reason": None})
            sets[name] = e
        entry["sensor_sets"] = sets
    return entry


def _leave_out(p: Prepared, plan: SpeedPlan, main: Arm, arms: dict[str, Arm] | None, *, n_jobs) -> list[dict]:
    rs = plan.speeds
    K = len(p.classes)
    probas: dict[str, np.ndarray] = {}

    def proba_of(arm: Arm) -> np.ndarray:
        return _cv.oof_proba(arm.est, arm.X, _cv.fit_target(arm.est, p), plan.folds, K, n_jobs=n_jobs)

    main_proba = proba_of(main)
    for name, arm in (arms or {}).items():
        if arm.X is not None:
            probas[name] = main_proba if arm.same_as_main else proba_of(arm)
    out = []
    for b, ((tr, te), edges) in enumerate(zip(plan.folds, plan.bins)):
        s_tr, s_te = _speeds_of(rs, p, tr), _speeds_of(rs, p, te)
        single = len(np.unique(p.y[tr])) < 2
        reason = (f"the runs outside this bin are all {_class_names(p, tr)[0]!r}: nothing to tell apart"
                  if single else None)
        entry: dict[str, Any] = {
            "bin": b + 1, **edges, "speed_rad_s": float(np.median(s_te)),
            "run_speed_range_rad_s": [float(s_te.min()), float(s_te.max())],
            "n_runs": int(len(s_te)), "n_rows": int(len(te)),
            "test_runs": sorted(p.group_names[np.unique(p.groups[te])].tolist()),
            "n_train_runs": int(len(s_tr)), "train_speed_range_rad_s": [float(s_tr.min()), float(s_tr.max())],
            "extrapolation": _extrapolates(s_tr, s_te),
            **(_NO_FIGURES if single else _light(p, main_proba, te)), "reason": reason, "sensor_sets": None,
        }
        if arms:
            sets = {}
            for name, arm in arms.items():
                if arm.X is None or single:
                    sets[name] = {**_NO_FIGURES, "reason": arm.reason if arm.X is None else reason}
                else:
                    sets[name] = {**_light(p, probas[name], te), "reason": None}
            entry["sensor_sets"] = sets
        out.append(entry)
    return out


def speed_report(p: Prepared, plan: SpeedPlan | None, *, main: Arm, arms: dict[str, Arm] | None, sensors: str,
                 n_jobs: int = 1, progress: bool = False) -> dict:
    """The report's ``speed`` section (not yet JSON; see :func:`planetvib.detect.evaluate`)."""
    out: dict[str, Any] = {"source": None, "n_runs": None, "n_runs_without_speed": None, "held_out": None,
                           "leave_speed_out": None, "speed_bins": None}
    if plan is None:
        return out
    rs = plan.speeds
    out.update({"source": rs.source, "n_runs": int(np.isfinite(rs.speed).sum()),
                "n_runs_without_speed": int((~np.isfinite(rs.speed)).sum())})
    if plan.band_split is not None:
        out["held_out"] = h = _held_out(p, plan, main, arms, sensors=sensors, n_jobs=n_jobs)
        if progress:
            import sys
            print(f"[planetvib evaluate] held-out speeds {range_text(*plan.band)} rad/s ({h['kind']}): balanced "
                  f"accuracy {h['balanced_accuracy']:.3f}, files {h['file_balanced_accuracy']:.3f}",
                  file=sys.stderr, flush=True)
    if plan.bins is not None:
        out["leave_speed_out"] = entries = _leave_out(p, plan, main, arms, n_jobs=n_jobs)
        out["speed_bins"] = {"n_bins": plan.n_bins, "rule": plan.bin_rule,
                             "edges_rad_s": [plan.bins[0]["lo_rad_s"]] + [b["hi_rad_s"] for b in plan.bins]}
        if progress:
            import sys
            figs = ", ".join(f"{speed_text(e['speed_rad_s'])}: {figure_text(e['balanced_accuracy'])}" for e in entries)
            print(f"[planetvib evaluate] leave one speed bin out (rad/s: balanced accuracy) {figs}",
                  file=sys.stderr, flush=True)
    return out


def figure_text(v, nd: int = 3) -> str:
    """A figure as report tables write it: ``nd`` decimals, ``–`` for none."""
    return "–" if v is None else f"{v:.{nd}f}"



# ------------------------------------------------------------------ markdown
def _cell(d: dict | None) -> str:
    if d is None or d.get("balanced_accuracy") is None:
        return "–"
    return f"{figure_text(d['balanced_accuracy'])} / {figure_text(d['file_balanced_accuracy'])}"


def speed_markdown(rep: dict) -> list[str]:
    """The report.md sections of ``rep["speed"]`` (empty when there is none)."""
    sp = rep.get("speed") or {}
    L: list[str] = []
    h = sp.get("held_out")
    if h:
        lo, hi = h["band_rad_s"]
        sets = h.get("sensor_sets")
        L += [f"## Held-out speed band: {range_text(lo, hi)} rad/s ({h['kind']})", "",
              f"Trained on the {h['n_train_runs']} runs outside the band (speeds "
              f"{range_text(*h['train_speed_range_rad_s'])} rad/s), tested on the {h['n_test_runs']} runs inside it "
              f"({range_text(*h['test_speed_range_rad_s'])} rad/s); no run on both sides. "
              + ("The band lies at an end of the speeds (no training run beyond it on one side): extrapolation. "
                 if h["extrapolation"] else "Training runs on both sides of the band: interpolation. ")
              + f"A run's speed: {sp['source']}.", "",
              "| sensors | features | balanced accuracy, windows | macro-F1, windows | balanced accuracy, files | "
              "macro-F1, files | files |", "| --- | --- | --- | --- | --- | --- | --- |"]
        rows = [(f"{SET_HEADS.get(n, n)} ({n})", e) for n, e in sets.items()] if sets else \
            [(f"{h['sensors']} (the main figures)", h)]
        for label, e in rows:
            L.append(f"| {label} | {e['n_features']} | {figure_text(e['balanced_accuracy'])} | {figure_text(e['macro_f1'])} | "
                     f"{figure_text(e['file_balanced_accuracy'])} | {figure_text(e.get('file_macro_f1'))} | "
                     f"{e['n_files'] if e.get('n_files') is not None else '–'} |")
        names = list(sets) if sets else [None]
        heads = [f"{SET_HEADS.get(n, n)} ({n})" for n in names] if sets else [h["sensors"]]
        L += ["", "Inside the band, by speed (each cell: balanced accuracy of the windows / of the file verdicts):",
              "", "| speed bin (rad/s) | speed (rad/s) | runs | " + " | ".join(heads) + " |",
              "| --- | --- | --- |" + " --- |" * len(heads)]
        for i, b in enumerate(h["by_speed"]):
            cells = [_cell((sets[n]["by_speed"][i] if sets[n]["by_speed"] else None) if sets else b)
                     for n in names]
            L.append(f"| {range_text(b['lo_rad_s'], b['hi_rad_s'])} | {speed_text(b['speed_rad_s'])} | "
                     f"{b['n_runs']} | " + " | ".join(cells) + " |")
        classes = rep["classes"]
        if h.get("confusion_matrix"):
            L += ["", f"Confusion matrix inside the band ({h['sensors']}; windows / files; rows true, columns "
                      "predicted):", "", "| true \\ predicted | " + " | ".join(classes) + " |",
                  "| --- |" + " --- |" * len(classes)]
            for c, rw, rf in zip(classes, h["confusion_matrix"], h["file_confusion_matrix"]):
                L.append(f"| {c} | " + " | ".join(f"{a} / {b}" for a, b in zip(rw, rf)) + " |")
    lso = sp.get("leave_speed_out")
    if lso:
        sets = lso[0].get("sensor_sets")
        names = list(sets) if sets else [None]
        heads = [f"{SET_HEADS.get(n, n)} ({n})" for n in names] if sets else [rep.get("sensors") or "main"]
        if L:
            L.append("")
        L += ["## Leave one speed bin out", "",
              f"{sp['speed_bins']['rule']}. Each bin held out in turn, the configuration trained on the runs of "
              "the others (no run on both sides); a bin beyond the training speeds of its turn is extrapolation. "
              "Each cell: balanced accuracy of the windows / of the file verdicts.", "",
              "| bin (rad/s) | speed (rad/s) | runs | extrapolation | " + " | ".join(heads) + " |",
              "| --- | --- | --- | --- |" + " --- |" * len(heads)]
        for e in lso:
            cells = [_cell(e["sensor_sets"][n] if sets else e) for n in names]
            L.append(f"| {range_text(e['lo_rad_s'], e['hi_rad_s'])} | {speed_text(e['speed_rad_s'])} | "
                     f"{e['n_runs']} | {'yes' if e['extrapolation'] else 'no'} | " + " | ".join(cells) + " |")
        reasons = sorted({e["reason"] for e in lso if e.get("reason")})
        L += [f"- {r}" for r in reasons]
    return L


# ---------------------------------------------------------------------- plot
def has_speed_plot(rep: dict) -> bool:
    """Whether :func:`plot_speed` has something to draw (a held-out band or speed bins)."""
    sp = rep.get("speed") or {}
    return bool(sp.get("held_out") or sp.get("leave_speed_out"))


_COLOURS = {"accel": "C0", "encoders": "C1", "all": "C2"}


def plot_speed(rep: dict, *, ax=None):
    """Balanced accuracy (windows) against speed, one line per sensor set; returns the figure.

    Leave-one-speed-bin-out figures are drawn at each bin's median run speed
    (hollow markers: extrapolation); the held-out band is shaded, with its
    figures by speed inside it (squares, dashed).  The dotted line is
    chance (one over the classes).

    Parameters
    ----------
    rep : dict
        A report of :func:`~planetvib.detect.evaluate` with
        ``held_out_speeds`` or ``leave_speed_out``; the plot reads
        ``speed["leave_speed_out"]`` (each bin's ``speed_rad_s``,
        ``balanced_accuracy``, ``extrapolation`` and ``sensor_sets``),
        ``speed["held_out"]``, ``classes``, ``sensors``, ``target`` and
        ``model``.
    ax : matplotlib.axes.Axes, optional
        Draw there; by default on a new :class:`matplotlib.figure.Figure`.

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    Three speed bins held out in turn, the outer two beyond the training
    speeds of their turn (the figures as ``evaluate(..., leave_speed_out=3)``
    reports them):

    >>> import tempfile
    >>> from pathlib import Path
    >>> bins = [{"speed_rad_s": v, "balanced_accuracy": a, "extrapolation": x, "sensor_sets": None}
    ...         for v, a, x in ((100.0, 0.62, True), (200.0, 0.91, False), (300.0, 0.55, True))]
    >>> rep = {"speed": {"leave_speed_out": bins, "held_out": None}, "classes": ["none", "mild", "severe"],
    ...        "sensors": "all", "target": "severity", "model": "logreg"}
    >>> fig = plot_speed(rep)
    >>> fig.axes[0].get_title()
    'severity (logreg) against speed: leave one speed bin out'
    >>> with tempfile.TemporaryDirectory() as folder:
    ...     fig.savefig(Path(folder) / "speed.png")
    ...     print(sorted(p.name for p in Path(folder).iterdir()))
    ['speed.png']
    """
    from matplotlib.figure import Figure

    sp = rep.get("speed") or {}
    if ax is None:
        fig = Figure(figsize=(8.4, 4.0))
        ax = fig.add_subplot()
    else:
        fig = ax.figure
    main = rep.get("sensors") or "main"
    lso = sp.get("leave_speed_out") or []
    h = sp.get("held_out")
    names = list((lso[0].get("sensor_sets") if lso else None) or (h.get("sensor_sets") if h else None) or [main])

    def figs(entry, name):
        sets = entry.get("sensor_sets")
        d = sets.get(name) if sets else entry
        return None if d is None else d.get("balanced_accuracy")

    for i, name in enumerate(names):
        colour = _COLOURS.get(name, f"C{i}")
        label = f"{SET_HEADS.get(name, name)} ({name})"
        if lso:
            x = [e["speed_rad_s"] for e in lso]
            y = [figs(e, name) for e in lso]
            y = [np.nan if v is None else v for v in y]
            ax.plot(x, y, "o-", color=colour, label=f"{label}, bin held out")
            for e, xv, yv in zip(lso, x, y):
                if e["extrapolation"]:
                    ax.plot([xv], [yv], "o", color=colour, mfc="white")
        if h:
            sets = h.get("sensor_sets")
            rows = (sets[name]["by_speed"] if sets else h["by_speed"]) or []
            x = [b["speed_rad_s"] for b in rows]
            y = [np.nan if b["balanced_accuracy"] is None else b["balanced_accuracy"] for b in rows]
            ax.plot(x, y, "s--", color=colour, label=f"{label}, inside the band")
    if any(e["extrapolation"] for e in lso):
        ax.plot([], [], "o", color="0.4", mfc="white", ls="none", label="hollow: extrapolation")
    if h:
        lo, hi = h["band_rad_s"]
        ax.axvspan(lo, hi, color="0.85", zorder=0, label=f"held-out band {range_text(lo, hi)} rad/s")
    k = len(rep.get("classes") or [])
    if k:
        ax.axhline(1.0 / k, color="0.5", ls=":", lw=1, label="chance")
    ax.set_ylim(0.0, 1.05)
    ax.set_xlabel("speed (rad/s)")
    ax.set_ylabel("balanced accuracy (windows)")
    what = " and ".join(w for w, on in (("held-out band", h), ("leave one speed bin out", lso)) if on)
    ax.set_title(f"{rep.get('target')} ({rep.get('model')}) against speed: {what}", fontsize=10)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    return fig
