"""What the pattern estimator's error is made of, on held-out dataset seeds (issues 14 and 15).

The pattern estimator (``planetvib.detect._patterns``) learns each planet
set's in-phase and sequential part as a ridge of the features.  This script
fits it on held-out dataset seeds, with the splitter of ``planetvib
evaluate``'s held-out seeds (``GroupKFold(5)`` over ``dataset_seed``) and prints, per nominal speed:

1. each part's RMS error (µm, windows), the error of the estimate ``Ê``
   against the planets' RMS eccentricity, and the held-out-seed balanced
   accuracy of the windows;
2. for the sequential parts, the run-to-run spread of the error (the SD
   of each run's mean error) beside the spread within a run (the mean SD of
   a run's windows about its mean): what averaging windows can remove and
   what it cannot;
3. how much of the per-run error of the sequential parts (relative to the
   part, runs with a part above 8 µm) the run's nuisance draws explain: the
   5-fold cross-validated R^2 of a random forest
   (``RandomForestRegressor(200, min_samples_leaf=5)``) from (a) the load
   torque and the speed, (b) the planet sets' pattern energies and the
   pairwise phase differences of the complex patterns ``D_k``
   (``planetvib.sim.planet_set_patterns``' DFT), (c) the encoders' pitch and
   runout draws.  An R^2 near 0 (or below) says the draw does not explain
   the error: the error is then the linear estimator's own (its weights
   learned from a finite set of runs, and what a linear map of line
   amplitudes cannot follow), and more runs or another model form is what
   can cut it.

The channels default to ring 2's rigid-body channels and the encoders (the
default sensors of ``planetvib generate``); ``--channels`` takes other
feature-name prefixes.  The shared ``input.speed_rad_s`` stays in.

Run::

    planetvib generate -o ds32 --accelerometers 0 --seeds 32 --base-seed 2 --snr-db 20
    planetvib features ds32 -o ds32.parquet
    python bench/pattern_residuals.py ds32.parquet [--channels ring2.alpha_z.,ring2.ax.,ring2.ay.,enc.,te.]

Measured (2026-12-25) on that dataset (576 runs: 9 levels x 121, 378 rad/s x
32 seeds, random phases, 20 dB), default channels:

| speed | parts RMSE (in-phase 1, 2; sequential 1, 2), µm | Ê vs RMS | windows | sequential SD per run / within a run, µm | relative per-run SD | CV R^2: load + speed / patterns / encoders |
| --- | --- | --- | --- | --- | --- | --- |
| 121 | 0.82, 0.89, 3.21, 3.21 | 3.00 µm | 0.972 | 2.60, 2.64 / 1.83, 1.74 | 0.116, 0.162 | -0.10, -0.08 / -0.06, 0.14 / -0.08, -0.10 |
| 378 | 0.65, 0.67, 2.33, 1.97 | 1.97 µm | 0.984 | 1.92, 1.54 / 1.21, 1.13 | 0.087, 0.080 | -0.24, -0.05 / -0.14, 0.03 / -0.07, -0.14 |

No nuisance draw explains the per-run error (at most 14 % of its variance, the
patterns of set 2 at 121 rad/s), and it is larger than the spread within a
run: the linear estimator's own error, which averaging a run's windows does
not remove.  The run takes about 3 minutes on 2 cores; it measures no speed.
"""
from __future__ import annotations

import argparse
import json
import warnings

import numpy as np
import pandas as pd
from sklearn.ensemble import RandomForestRegressor
from sklearn.metrics import balanced_accuracy_score
from sklearn.model_selection import GroupKFold, KFold, cross_val_predict

from _pattern_table import DEFAULT_CHANNELS, load  # bench/_pattern_table.py (bench/ is first on sys.path)
from planetvib import vocab
from planetvib.detect._patterns import PatternRegressor
from planetvib.labels import DEFAULT_BINS, severity
from planetvib.sim import load_preset, planet_set_dft

#: More nominal speeds than this is a speed-range table, whose figures per nominal speed would be one run each.
MAX_SPEEDS = 10


def _list(v) -> list[float]:
    return [float(x) for x in vocab.label_list(v)]


def complex_patterns(rows: pd.DataFrame) -> np.ndarray:
    """Per row, every planet set's complex patterns ``D_k`` (µm, :func:`planetvib.sim.planet_set_dft`), in a row."""
    systems, out = {}, []
    for preset, e, ph in zip(rows[vocab.LABEL_PRESET], rows[vocab.LABEL_PLANET_ECCENTRICITY_UM],
                             rows[vocab.LABEL_PLANET_PHASE_DEG]):
        if preset not in systems:
            systems[preset] = load_preset(preset)
        system = systems[preset]
        out.append(np.concatenate(planet_set_dft(system, np.array(_list(e)) * 1e-6, np.radians(_list(ph)))) * 1e6)
    return np.array(out)


def _r2(F: np.ndarray, y: np.ndarray) -> float:
    forest = RandomForestRegressor(200, min_samples_leaf=5, random_state=0, n_jobs=1)
    pred = cross_val_predict(forest, F, y, cv=KFold(5, shuffle=True, random_state=0))
    return float(1.0 - np.mean((pred - y) ** 2) / np.var(y))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("table", help="a feature table (planetvib features) of a generated dataset")
    ap.add_argument("--channels", default=DEFAULT_CHANNELS,
                    help="feature-name prefixes to keep, comma separated, or 'all' (default ring 2's rigid channels + "
                         "encoders)")
    ap.add_argument("--json", help="write the figures here")
    args = ap.parse_args(argv)
    warnings.simplefilter("ignore")
    df, X, P = load(args.table, args.channels)
    speed = df[vocab.LABEL_SPEED_NOMINAL_RAD_S].to_numpy(dtype=float)
    if len(np.unique(speed)) > MAX_SPEEDS:
        raise SystemExit(f"{args.table}: {len(np.unique(speed))} nominal speeds; the figures are per nominal speed, "
                         f"for a table of a few (a --speeds dataset, at most {MAX_SPEEDS})")
    run = pd.factorize(df["file"])[0]
    seeds = df[vocab.LABEL_DATASET_SEED].to_numpy()
    oof = np.full_like(P, np.nan)
    est = np.full(len(df), np.nan)
    for tr, te in GroupKFold(5).split(X, groups=seeds):
        reg = PatternRegressor().fit(X[tr], P[tr])
        oof[te], est[te] = reg.predict_parts(X[te]), reg.predict(X[te])
    rms = np.sqrt(np.sum(P ** 2, axis=1))
    first = pd.Series(np.arange(len(df))).groupby(run).first().to_numpy()
    D = complex_patterns(df.loc[first])
    n_sets = P.shape[1] // 2
    ang, mag = np.angle(D), np.abs(D) ** 2
    pairs = [(i, j) for i in range(D.shape[1]) for j in range(i + 1, D.shape[1])]
    phases = np.column_stack([mag / np.maximum(mag.sum(axis=1, keepdims=True), 1e-12)]
                             + [f(ang[:, i] - ang[:, j]) for i, j in pairs for f in (np.cos, np.sin)])
    enc_cols = [c for c in df.columns if c.startswith("encoder_") and c.endswith(("_arcsec", "_deg"))]
    encoders = df.loc[first, enc_cols].to_numpy(dtype=float) if enc_cols else None
    nuisance = df.loc[first, [vocab.LABEL_LOAD_NM, vocab.LABEL_SPEED_RAD_S]].to_numpy(dtype=float)
    names = list(DEFAULT_BINS.names)
    out = {}
    for v in np.unique(speed):
        m = speed == v
        truth = [names.index(c) for c in df.loc[m, vocab.LABEL_SEVERITY]]
        row = {"parts_rmse_um": np.sqrt(np.mean((oof[m] - P[m]) ** 2, axis=0)).round(2).tolist(),
               "estimate_rmse_um": round(float(np.sqrt(np.mean((est[m] - rms[m]) ** 2))), 2),
               "windows_balanced_accuracy": round(float(balanced_accuracy_score(
                   truth, [names.index(severity(e)) for e in est[m]])), 3),
               "sequential": []}
        runs_v = np.isin(np.arange(len(first)), np.unique(run[m]))
        for s in range(n_sets):
            j = n_sets + s
            err = pd.Series(oof[:, j] - P[:, j])
            per_run = err.groupby(run).mean().to_numpy()
            within = float(err[m].groupby(run[m]).std().mean())
            big = runs_v & (P[first, j] > 8.0)
            rel = per_run[big] / P[first, j][big]
            r2 = {"load_speed": _r2(nuisance[big], rel), "patterns": _r2(phases[big], rel)}
            if encoders is not None:
                r2["encoders"] = _r2(encoders[big], rel)
            row["sequential"].append({"set": s, "per_run_sd_um": round(float(per_run[runs_v].std()), 2),
                                      "within_run_sd_um": round(within, 2),
                                      "relative_per_run_sd": round(float(rel.std()), 3),
                                      "r2": {k: round(x, 2) for k, x in r2.items()}})
        out[str(v)] = row
        print(f"{v:g} rad/s: parts RMSE {row['parts_rmse_um']} µm, Ê vs RMS {row['estimate_rmse_um']} µm, "
              f"windows {row['windows_balanced_accuracy']}")
        for q in row["sequential"]:
            print(f"   set {q['set']} sequential: per run {q['per_run_sd_um']} µm, within a run "
                  f"{q['within_run_sd_um']} µm, relative per-run SD {q['relative_per_run_sd']}, "
                  f"CV R^2 from " + ", ".join(f"{k} {x}" for k, x in q["r2"].items()), flush=True)
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(out, fh, indent=1)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
