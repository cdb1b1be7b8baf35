"""The pattern estimator's sequential parts learned by a neural network instead of a ridge (issues 14, 15).

A design study, not a model of the package: ``bench/pattern_residuals.py``
shows that what is left of the pattern estimator's error is its own (no
nuisance draw explains it), so a more flexible map from the features to the
sequential parts might cut it.  This script compares, on held-out dataset seeds (the splitter of
``planetvib evaluate``'s held-out seeds, ``GroupKFold(5)`` over
``dataset_seed``) or a held-out band of speeds, the package's estimator
(``planetvib.detect._patterns.PatternRegressor``: a ridge per part) with a
hybrid: the same ridge for the in-phase parts, and for the sequential parts
a multilayer perceptron (``sklearn.neural_network.MLPRegressor``, one
hidden layer of ``--hidden`` ReLU units, L2 penalty ``--alpha`` on the
standardised features, early stopping on 10 % of the training rows, seed 0).
Both estimates are the plain root-sum-square of the clipped parts (no
noise-bias correction, for either), and the class is its severity bin.
The figures are windows' balanced accuracies and the parts' RMS errors (µm).

The settings (128 units, alpha 3) were chosen on ds32 below among (128, 1),
(128, 3), (256, 3), (64 + 64, 1), and then checked on the other tables.

Run::

    python bench/nonlinear_parts.py ds32.parquet [--channels ring2.alpha_z.,ring2.ax.,ring2.ay.,enc.,te.]
    python bench/nonlinear_parts.py ds15x.parquet --bands 220:280,150:210,300:360 --channels all

Measured (2026-12-25; ring 2's rigid channels and the encoders; windows,
ridge -> hybrid):

| table (runs) | condition | ridge | hybrid | sequential RMSE, µm |
| --- | --- | --- | --- | --- |
| ds32 (576) | seeds held out, 121 / 378 rad/s | 0.971 / 0.983 | 0.982 / 0.992 | 3.21, 3.21 -> 2.91, 2.88 (121) |
| ds16a + ds16b (576) | seeds held out, 121 / 378 rad/s | 0.960 / 0.986 | 0.970 / 0.986 | 3.27, 2.84 -> 2.78, 2.61 (121) |
| ds16a (288) | seeds held out, 121 / 378 rad/s | 0.960 / 0.978 | 0.961 / 0.978 | 3.58, 3.57 -> 3.41, 3.66 (121) |
| ds16b (288) | seeds held out, 121 / 378 rad/s | 0.956 / 0.976 | 0.955 / 0.987 | 4.38, 3.19 -> 3.67, 3.10 (121) |
| ds15x (612, 100-400 rad/s) | band 220-280 held out | 0.867 | 0.872 | 5.95, 6.66 -> 5.83, 5.93 |
| ds15x | band 150-210 held out | 0.904 | 0.868 | 5.38, 5.50 -> 5.12, 5.07 |
| ds15x | band 300-360 held out | 0.949 | 0.947 | 4.08, 4.47 -> 3.90, 4.20 |

ds32: ``planetvib generate -o ds32 --accelerometers 0 --seeds 32
--base-seed 2 --snr-db 20``; ds16a / ds16b: the same with ``--seeds 16``
and base seeds 0 / 1 (``planetvib features`` of each), their tables
concatenated with ds16b's seeds renumbered after ds16a's::

    a, b = pd.read_parquet("ds16a.parquet"), pd.read_parquet("ds16b.parquet")
    b["dataset_seed"] += 16
    pd.concat([a, b], ignore_index=True).to_parquet("ds16ab.parquet")

 ds15x: ``planetvib generate --speed-range 100:400
--seeds 68 --base-seed 3 --snr-db 20 --duration 2``.  The network pays
at 576 runs of two speeds (+0.010 at 121 rad/s on both tables), not at 288,
and not over a speed range of 612 runs, where every band's runs are few:
it needs more runs than the ridge to learn its map, so the package keeps
the ridge.  Each network fit takes about 25 s on 4,000 windows (2 cores),
against 0.5 s for the ridge.
"""
from __future__ import annotations

import argparse
import warnings

import numpy as np
import pandas as pd
from sklearn.impute import SimpleImputer
from sklearn.metrics import balanced_accuracy_score
from sklearn.model_selection import GroupKFold
from sklearn.neural_network import MLPRegressor
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler

from _pattern_table import DEFAULT_CHANNELS, load  # bench/_pattern_table.py (bench/ is first on sys.path)
from planetvib import vocab
from planetvib.detect._patterns import PatternRegressor
from planetvib.labels import DEFAULT_BINS, severity


def network(hidden: int, alpha: float):
    return make_pipeline(SimpleImputer(strategy="median", keep_empty_features=True), StandardScaler(),
                         MLPRegressor(hidden_layer_sizes=(hidden,), alpha=alpha, early_stopping=True, max_iter=500,
                                      random_state=0))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("table", help="a feature table (planetvib features) of a generated dataset")
    ap.add_argument("--channels", default=DEFAULT_CHANNELS,
                    help="feature-name prefixes to keep, comma separated, or 'all' (default ring 2's rigid "
                         "channels + encoders)")
    ap.add_argument("--bands", help="hold out these speed bands in turn (LO:HI,...) instead of seeds")
    ap.add_argument("--hidden", type=int, default=128, help="hidden units (default 128)")
    ap.add_argument("--alpha", type=float, default=3.0, help="the network's L2 penalty (default 3)")
    args = ap.parse_args(argv)
    warnings.simplefilter("ignore")
    df, X, P = load(args.table, args.channels)
    S = P.shape[1] // 2
    names = list(DEFAULT_BINS.names)
    y = np.array([names.index(c) for c in df[vocab.LABEL_SEVERITY]])

    def fit_predict(tr, te):
        ridge = PatternRegressor().fit(X[tr], P[tr]).predict_parts(X[te])
        hybrid = ridge.copy()
        hybrid[:, S:] = np.clip(network(args.hidden, args.alpha).fit(X[tr], P[tr][:, S:]).predict(X[te]), 0.0, None)
        return ridge, hybrid

    def line(label, m, ridge, hybrid):
        def ba(q):
            return balanced_accuracy_score(y[m], [names.index(severity(e)) for e in np.sqrt((q ** 2).sum(axis=1))])
        rmse = [np.sqrt(np.mean((q - P[m]) ** 2, axis=0)).round(2).tolist() for q in (ridge, hybrid)]
        print(f"{label:30s} ridge {ba(ridge):.3f} {rmse[0]}   hybrid {ba(hybrid):.3f} {rmse[1]}", flush=True)

    if args.bands:
        run = pd.factorize(df["file"])[0]
        speed = pd.Series(df[vocab.LABEL_SPEED_RAD_S].to_numpy(dtype=float)).groupby(run).transform("median").to_numpy()
        for band in args.bands.split(","):
            lo, hi = (float(v) for v in band.split(":"))
            inside = (speed >= lo) & (speed <= hi)
            ridge, hybrid = fit_predict(np.flatnonzero(~inside), np.flatnonzero(inside))
            line(f"band {lo:g}-{hi:g} held out", inside, ridge, hybrid)
        return 0
    seeds = df[vocab.LABEL_DATASET_SEED].to_numpy()
    ridge, hybrid = np.full_like(P, np.nan), np.full_like(P, np.nan)
    for tr, te in GroupKFold(5).split(X, groups=seeds):
        ridge[te], hybrid[te] = fit_predict(tr, te)
    speed = df[vocab.LABEL_SPEED_NOMINAL_RAD_S].to_numpy(dtype=float)
    for v in np.unique(speed):
        m = speed == v
        line(f"seeds held out, {v:g} rad/s", m, ridge[m], hybrid[m])
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
