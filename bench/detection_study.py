"""Where the severity detector errs, and how it grows with data.

Reads one or more feature tables of ``planetvib generate`` datasets
(``planetvib features DATASET -o F.parquet``) and prints, at one SNR
(default 20 dB) and per nominal speed:

1. **Per level**: the fraction of windows classified correctly, for every
   eccentricity level, out of fold with whole dataset seeds held out
   (``GroupKFold`` over the seed, 4 folds), one model per speed.  It shows
   whether the errors sit at the bin edges.
   Beside it, the mean share of the run's eccentricity energy in the
   in-phase pattern of its planet sets, which ring 2 barely sees, over the
   windows classified too high, right and too low (``planetvib.sim.in_phase_share``;
   ``bench/phase_visibility.py``, ``bench/detection_bound.py``).
2. **Learning curve**: balanced accuracy (windows / files) on held-out
   blocks of seeds, against the number of seeds trained on.  A file's
   verdict is the class of the highest mean window probability, as
   ``planetvib score`` gives it.  Seeds of different datasets are distinct
   groups (a dataset is the folder its runs sit in).

The model is a standardised logistic regression (``C = 0.1``), the fastest of
planetvib's candidates and within 0.02 of the best on these tables; ``--model
hgb`` uses histogram gradient boosting instead.  Severity bins are
planetvib's defaults (edges 0, 5, 35, 65 µm).  The numbers describe the
simulated data, not a speed: nothing here is timed.

Run::

    planetvib generate -o ds --seeds 16 --snr-db 10,20,30 --duration 2 --jobs 2
    planetvib features ds -o ds.parquet --jobs 2
    python bench/detection_study.py ds.parquet [more.parquet ...] [--snr-db 20] [--model logreg]
"""
from __future__ import annotations

import argparse
import json
import warnings
from pathlib import Path

import numpy as np
import pandas as pd
from sklearn.ensemble import HistGradientBoostingClassifier
from sklearn.linear_model import LogisticRegression
from sklearn.metrics import balanced_accuracy_score
from sklearn.model_selection import GroupKFold
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler

from planetvib.detect import feature_columns
from planetvib.detect._cv import file_report
from planetvib.labels import DEFAULT_BINS
from planetvib.sim import load_preset, planet_set_patterns


def hidden_share(df: pd.DataFrame) -> np.ndarray:
    """Per row: the share of its run's eccentricity energy in the in-phase patterns (NaN at 0 µm)."""
    cache: dict = {}
    systems: dict = {}
    out = np.full(len(df), np.nan)
    for i, key in enumerate(zip(df["preset"], df["planet_eccentricity_um"], df["planet_phase_deg"])):
        if key not in cache:
            preset, e, ph = key
            if preset not in systems:
                systems[preset] = load_preset(preset)
            d = planet_set_patterns(systems[preset], np.array(json.loads(e)) * 1e-6, np.radians(json.loads(ph)))
            total = sum(float(x.sum()) for x in d)
            cache[key] = sum(float(x[0]) for x in d) / total if total > 0 else np.nan
        out[i] = cache[key]
    return out


def make_model(kind: str):
    if kind == "hgb":
        return HistGradientBoostingClassifier(max_iter=300, random_state=0)
    return make_pipeline(StandardScaler(), LogisticRegression(C=0.1, max_iter=4000))


def file_balanced_accuracy(y, proba, runs) -> float:
    """Balanced accuracy of file verdicts, as ``planetvib evaluate`` computes them."""
    return file_report(y, proba, runs, ["c"] * proba.shape[1])["balanced_accuracy"]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("tables", nargs="+", help="feature tables (parquet) of generated datasets")
    ap.add_argument("--snr-db", type=float, default=20.0, help="the SNR studied (default 20)")
    ap.add_argument("--model", choices=("logreg", "hgb"), default="logreg")
    ap.add_argument("--train-seeds", default="6,12,24,36", help="learning-curve points (seeds trained on)")
    a = ap.parse_args()
    warnings.filterwarnings("ignore", category=UserWarning)

    frames = []
    for t in a.tables:
        df = pd.read_parquet(t)
        df = df[np.isclose(pd.to_numeric(df["snr_nominal_db"], errors="coerce"), a.snr_db)]
        frames.append(df)
    df = pd.concat(frames, ignore_index=True)
    if df.empty:
        raise SystemExit(f"no rows at {a.snr_db:g} dB in {a.tables}")
    bins = DEFAULT_BINS
    level = df["eccentricity_um"].to_numpy(float)
    classes = list(bins.names)
    y = np.array([classes.index(bins.classify(v)) for v in level])
    X = np.nan_to_num(df[feature_columns(df)].to_numpy(float))
    dataset = df["file"].map(lambda f: str(Path(f).parent.parent)).to_numpy()
    seed = np.array([f"{d}#{s}" for d, s in zip(dataset, df["dataset_seed"])])
    speed = df["speed_nominal_rad_s"].to_numpy(float)
    runs = df["scenario_hash"].to_numpy()
    hidden = hidden_share(df)
    print(f"{len(df)} windows, {len(np.unique(runs))} runs, {len(np.unique(seed))} seeds at {a.snr_db:g} dB; "
          f"model {a.model}; classes {classes} (edges {list(bins.edges_um)} µm)")

    print("\n1. per level, out of fold (4 folds of held-out seeds): fraction of windows correct")
    for v in np.unique(speed):
        at = np.where(speed == v)[0]
        pred = np.empty(len(at), dtype=int)
        for tr, te in GroupKFold(4).split(at, y[at], seed[at]):
            pred[te] = make_model(a.model).fit(X[at[tr]], y[at[tr]]).predict(X[at[te]])
        cells = [f"{lv:g} µm {np.mean(pred[level[at] == lv] == y[at][level[at] == lv]):.2f}"
                 for lv in np.unique(level[at])]
        print(f"  {v:g} rad/s: balanced accuracy {balanced_accuracy_score(y[at], pred):.3f}; " + ", ".join(cells))
        sh, yt = hidden[at], y[at]
        parts = [f"{name} {np.nanmean(sh[m]):.2f} ({int(m.sum())})" for name, m in
                 (("too high", pred > yt), ("right", (pred == yt) & (level[at] > 0)), ("too low", pred < yt))
                 if m.any()]
        print("     mean in-phase share of the eccentric windows classified " + ", ".join(parts)
              + " (random phases: 1/3)")

    print("\n2. learning curve: balanced accuracy windows / files on 4 held-out blocks of seeds")
    points = [int(n) for n in a.train_seeds.split(",")]
    order = np.random.default_rng(0).permutation(np.unique(seed))
    blocks = [order[i::4] for i in range(4)]
    for v in np.unique(speed):
        out = []
        for n in points:
            w, f = [], []
            for test in blocks:
                pool = [s for s in order if s not in set(test)]
                if n > len(pool):
                    break
                tr = np.where(np.isin(seed, pool[:n]) & (speed == v))[0]
                te = np.where(np.isin(seed, test) & (speed == v))[0]
                proba = make_model(a.model).fit(X[tr], y[tr]).predict_proba(X[te])
                w.append(balanced_accuracy_score(y[te], proba.argmax(axis=1)))
                f.append(file_balanced_accuracy(y[te], proba, runs[te]))
            if len(w) == len(blocks):
                out.append(f"{n} seeds {np.mean(w):.3f} / {np.mean(f):.3f}")
        print(f"  {v:g} rad/s: " + "; ".join(out))


if __name__ == "__main__":
    main()
