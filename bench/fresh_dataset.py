"""A model trained on one dataset, scored on another whose runs it never saw, by sensor set.

Cross-validation holds out runs (or dataset seeds) of one table; this holds
out a whole dataset generated with another ``--base-seed``: new
eccentricity phases, loads, speeds and noise, none of which a fold could
have leaked.  For each sensor set (accelerometers, encoders, both) and each
named model it trains on TRAIN, predicts every window of TEST and scores
every file (``TrainedModel.score_table``), and prints per nominal speed the
window-level and the file-level balanced accuracy, the MAE of the
eccentricity estimate (µm) and the file confusion matrix.  Nothing here is
timed.

Run (the figures of issue 14's closing note)::

    planetvib generate -o ds32 --eccentricities-um 0:80:10 --speeds 121,378 --seeds 32 --snr-db 20 --duration 2
    planetvib generate -o dsfresh --eccentricities-um 0:80:10 --speeds 121,378 --seeds 16 --snr-db 20 \\
        --duration 2 --base-seed 99
    planetvib features ds32 -o ds32.parquet; planetvib features dsfresh -o dsfresh.parquet
    python bench/fresh_dataset.py ds32.parquet dsfresh.parquet [--models patterns,svm] [--json out.json]
"""
from __future__ import annotations

import argparse
import json
import warnings

import numpy as np
import pandas as pd
from sklearn.metrics import balanced_accuracy_score, confusion_matrix

from planetvib.detect import train
from planetvib.labels import DEFAULT_BINS


def figures(tm, test: pd.DataFrame) -> list[dict]:
    """Per nominal speed: window and file balanced accuracy, MAE (µm), file confusion matrix."""
    win = tm.predict(test)
    files = pd.DataFrame(tm.score_table(test)).set_index("file")
    truth = test.groupby("file")[["severity", "eccentricity_um", "speed_nominal_rad_s"]].first()
    classes = list(DEFAULT_BINS.names)
    out = []
    for s in sorted(test["speed_nominal_rad_s"].unique()):
        w = test["speed_nominal_rad_s"] == s
        f = truth["speed_nominal_rad_s"] == s
        ft = truth[f]
        fp = files.loc[ft.index, "class"]
        out.append({
            "speed_rad_s": float(s),
            "window_balanced_accuracy": float(balanced_accuracy_score(test.loc[w, "severity"], win.loc[w, "class"])),
            "file_balanced_accuracy": float(balanced_accuracy_score(ft["severity"], fp)),
            "mae_um": float(np.nanmean(np.abs(win.loc[w, "eccentricity_um"] - test.loc[w, "eccentricity_um"]))),
            "file_confusion_matrix": confusion_matrix(ft["severity"], fp, labels=classes).tolist(),
            "n_files": int(f.sum()), "n_windows": int(w.sum()),
        })
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("train", help="training feature table")
    ap.add_argument("test", help="feature table of another dataset")
    ap.add_argument("--models", default="patterns,svm", help="comma list of candidates (default patterns,svm)")
    ap.add_argument("--sensors", default="accel,encoders,all", help="comma list of sensor sets")
    ap.add_argument("--json", help="write the figures here")
    a = ap.parse_args()
    tr, te = pd.read_parquet(a.train), pd.read_parquet(a.test)
    print(f"train {a.train}: {tr['file'].nunique()} runs; test {a.test}: {te['file'].nunique()} runs")
    res = {}
    for model in a.models.split(","):
        for sensors in a.sensors.split(","):
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", UserWarning)
                tm = train(tr, model=model, sensors=sensors)
            rows = figures(tm, te)
            res[f"{model}/{sensors}"] = rows
            for r in rows:
                print(f"  {model:8s} {sensors:8s} {r['speed_rad_s']:5.0f} rad/s: windows "
                      f"{r['window_balanced_accuracy']:.3f}, files {r['file_balanced_accuracy']:.3f}, "
                      f"MAE {r['mae_um']:.2f} µm, file confusion {r['file_confusion_matrix']}", flush=True)
    if a.json:
        with open(a.json, "w") as fh:
            json.dump(res, fh, indent=1)


if __name__ == "__main__":
    main()
