"""The eccentricity estimated pattern by pattern: a detector that adds up what each sensor sees.

The physics (``planetvib.sim.planet_set_patterns``; docs/design.md, "What
a sensor can see"): the eccentricities of a set of ``N`` planets split into
cyclic patterns ``D_k`` (a DFT over the planets), and Parseval's theorem
gives ``sum_k |D_k|^2 / N = sum_n E_n^2`` whatever the phases.  The
in-phase pattern (``k = 0``) is a transmission error: the shaft encoders see
it (the ``te.*.p`` and ``te.*.p2`` lines follow it with a correlation of
0.998 on the ds14 dataset below) and the ring accelerometer barely does.
The sequential patterns (``k != 0``) are ring vibrations: the mesh sidebands
of the accelerometers carry them.  So the planets' RMS eccentricity is

    E_rms = sqrt( sum_s (a_s^2 + b_s^2) / n_planets ),

with ``a_s`` and ``b_s`` the in-phase and the sequential amplitude of set
``s`` (the labels ``pattern_in_phase_um`` and ``pattern_sequential_um`` of
a simulated run, ``planetvib.sim.pattern_labels``).

The estimator learns each of the ``2 S`` parts as a *linear* function of the
standardised features (ridge regression, its penalty chosen per part by
generalised cross-validation, ``sklearn.linear_model.RidgeCV``), and
combines the parts as Parseval says: ``Ê = sqrt(sum_j max(p̂_j, 0)^2)``, the
parts scaled by ``1 / sqrt(n_planets)`` in training.  Each part is close to
linear in the line amplitudes of its own sensor; the norm, which no linear
model can form and a flexible one would need many more runs to learn, is
computed, not learned.  The severity class is the bin of ``Ê``
(:class:`PatternClassifier`).

How it was chosen: on the feature table of the dataset
``DatasetSpec(eccentricities_um=(0, 10, ..., 80), speeds_rad_s=(121, 378),
seeds=16, snr_db=(20,), duration_s=2)`` (288 runs, random phases,
:func:`planetvib.data.generate_dataset`), with both sensor sets, scored per
window on held-out dataset seeds (``GroupKFold(5)`` over ``dataset_seed``),
at 121 / 378 rad/s, by a design script outside the package: the RBF SVM
gave 0.897 / 0.913; a ridge on the eccentricity directly 0.932 / 0.970 (MAE
3.03 µm); a ridge per pattern ``|D_k|`` (six parts) 0.941 / 0.976; the two
parts per set here 0.957 / 0.973 (MAE 2.45 µm).  The split between the two
sequential patterns of a set is what the sideband amplitudes (magnitudes of
sums) do not determine; their sum they do.  Reproducible with the package
itself, on the same dataset with ``seeds=32`` (576 runs):
``evaluate(table, model="patterns")`` gives 0.967 / 0.985 per
window (0.979 / 0.987 per file), MAE 2.09 µm, with both sensor sets on
held-out seeds.  With the noise-bias correction of :class:`PatternRegressor`,
on ring 2's rigid channels and the encoders (``python
bench/channel_subsets.py``): 0.972 / 0.984 on ds32 (``planetvib generate
-o ds32 --accelerometers 0 --seeds 32 --base-seed 2 --snr-db 20``, 576
runs) and 0.961 / 0.988 on a second table of that size (the 16-seed ds16a
and ds16b of :class:`PatternRegressor` together); what is left is the
sequential parts' error per run, which no nuisance draw explains
(``bench/pattern_residuals.py``), and a network instead of the ridge for
those parts cuts it only with this many runs (``bench/nonlinear_parts.py``).

Probabilities: a Gaussian of width ``sigma_um_`` around ``Ê``, integrated
over each class's bin.  ``sigma_um_`` is the RMS of ``Ê`` against the
``eccentricity_um`` label on the training rows, an in-sample figure, so the
probabilities are somewhat overconfident (as the SVM's, see
``_candidates.py``); the class is their argmax, the bin of ``Ê`` whenever
the bins are wider than ``sigma_um_``.
"""
from __future__ import annotations

import math

import numpy as np
import pandas as pd
from scipy.special import ndtr
from sklearn.base import BaseEstimator, ClassifierMixin, RegressorMixin
from sklearn.feature_selection import SelectKBest, f_classif
from sklearn.impute import SimpleImputer
from sklearn.linear_model import RidgeCV
from sklearn.model_selection import KFold
from sklearn.pipeline import Pipeline
from sklearn.preprocessing import StandardScaler

from planetvib import vocab
from planetvib.errors import ConfigError

__all__ = ["PATTERN_LABELS", "PatternRegressor", "PatternClassifier", "pattern_parts", "class_edges", "needs_parts"]

#: The labels the pattern estimator learns from (``planetvib.sim.pattern_labels``).
PATTERN_LABELS = (vocab.LABEL_PATTERN_IN_PHASE_UM, vocab.LABEL_PATTERN_SEQUENTIAL_UM)

#: Ridge penalties tried by generalised cross-validation, per part (standardised features).
ALPHAS = tuple(float(a) for a in np.logspace(-3, 4, 15))

#: Smallest probability width, µm: a perfect in-sample fit must not give probabilities of exactly 0 and 1.
MIN_SIGMA_UM = 0.5

#: Folds of the training rows, in their order (a run's windows are contiguous in a feature table, so they fall
#: mostly into one fold), over which :class:`PatternRegressor` measures the noise of each part's estimate.
NOISE_FOLDS = 5
#: The out-of-fold R^2 above which a part's estimate counts as the part plus noise, and its noise is taken out
#: of the norm (below it the estimate is mostly the training mean, a sensor that cannot see the part).
NOISE_MIN_R2 = 0.75


def _floats(v) -> list[float] | None:
    v = vocab.label_list(v)
    try:
        return None if v is None else [float(x) for x in v]
    except (TypeError, ValueError):
        return None


def pattern_parts(rows: pd.DataFrame) -> np.ndarray | None:
    """The training target of the pattern estimator: (n, 2 S) µm, NaN where a row lacks the labels.

    Columns: the in-phase amplitude of each planet set, then the sequential
    one, each divided by ``sqrt(n_planets)`` (``n_planets`` the length of
    the row's ``planets`` label), so that the root-sum-square of a row is
    the planets' RMS eccentricity (module docstring).

    Returns None when no row has both :data:`PATTERN_LABELS` (a user's
    recordings, or a table made before the labels existed) or when the rows
    disagree on the number of planet sets.

    Examples
    --------
    >>> import pandas as pd
    >>> rows = pd.DataFrame({"pattern_in_phase_um": ["[17.32, 0.0]"], "pattern_sequential_um": ["[0.0, 17.32]"],
    ...                      "planets": ['["p1", "p2", "p3", "p4", "p5", "p6"]']})
    >>> pattern_parts(rows).round(3).tolist()    # six planets at 10 µm: RMS sqrt(2 * 122.47) = 10 µm
    [[7.071, 0.0, 0.0, 7.071]]
    """
    if not all(c in rows.columns for c in PATTERN_LABELS + (vocab.LABEL_PLANETS,)):
        return None
    parts, width = [], None
    for a, b, pl in zip(rows[PATTERN_LABELS[0]], rows[PATTERN_LABELS[1]], rows[vocab.LABEL_PLANETS]):
        a, b, planets = _floats(a), _floats(b), vocab.label_list(pl)
        if a is None or b is None or len(a) != len(b) or not planets:
            parts.append(None)
            continue
        if width is None:
            width = 2 * len(a)
        elif width != 2 * len(a):
            return None
        parts.append((np.array(a + b) / math.sqrt(len(planets))))
    if width is None:
        return None
    out = np.full((len(parts), width), np.nan)
    for i, v in enumerate(parts):
        if v is not None:
            out[i] = v
    return out


def class_edges(classes, bins) -> tuple[tuple[float, float], ...] | None:
    """Each class's eccentricity interval ``[lo, hi)`` in µm from its severity bin, or None.

    None when a class is not one of the bins' names (a target other than
    binned severity).  The first bin reaches down to -inf and the last up
    to +inf, so every estimate falls in one.
    """
    if bins is None:
        return None
    names = list(bins.names)
    if any(c not in names for c in classes):
        return None
    out = []
    for c in classes:
        i = names.index(c)
        lo = -math.inf if i == 0 else float(bins.edges_um[i])
        hi = math.inf if i + 1 == len(names) else float(bins.edges_um[i + 1])
        out.append((lo, hi))
    return tuple(out)


def _linear(feature_select: int | None = None, alphas=ALPHAS) -> Pipeline:
    steps = [("impute", SimpleImputer(strategy="median", keep_empty_features=True)), ("scale", StandardScaler())]
    if feature_select is not None:
        steps.append(("select", SelectKBest(f_classif, k=int(feature_select))))
    steps.append(("ridge", RidgeCV(alphas=alphas, alpha_per_target=True)))
    return Pipeline(steps)


class PatternRegressor(RegressorMixin, BaseEstimator):
    """The planets' RMS eccentricity (µm) from each planet set's in-phase and sequential part.

    ``fit(X, parts)`` takes the target of :func:`pattern_parts` (rows with a
    NaN part are left out); ``predict(X)`` gives
    ``sqrt(max(sum_j max(p̂_j, 0)^2 - sum_j v_j / 2, 0))`` in µm: the norm
    of the module docstring, less the bias its noise adds.

    The noise bias: each part's estimate is its true value plus an error
    of variance ``v_j``, so the sum of squares exceeds the true ``E^2`` on
    average.  For a part at zero (a healthy set), clipped at zero,
    ``E[max(p̂, 0)^2] = v / 2`` (the second moment of a half-normal error);
    for a part well above zero the excess is ``v``.  Subtracting
    ``sum_j v_j / 2`` removes the bias of a healthy run exactly and half
    of it for a faulty one, where it moves ``Ê`` by about ``v / (2 Ê)``
    (0.1 µm at 60 µm): the same correction as the one for the noise bias
    of a magnitude (Gudbjartsson & Patz 1995, Magn. Reson. Med. 34:910, the
    Rician bias of MR magnitude images, ``A^2 = E[M^2] - 2 sigma^2``).
    ``v_j`` is the mean squared error of part ``j``'s clipped out-of-fold
    estimate over :data:`NOISE_FOLDS` contiguous folds of the training
    rows (attribute ``noise_var_``; a model saved before it existed
    predicts without it), and 0 for a part whose out-of-fold R^2 is below
    :data:`NOISE_MIN_R2`: such an estimate is mostly the training mean (the
    accelerometers alone barely see the in-phase parts, R^2 0.3-0.45), its
    error the part itself rather than noise on it.  Clipping halves the
    error of the rows whose part is near zero, so ``v_j`` is below the
    error's variance there, and the correction takes out somewhat less than
    a healthy run's bias, never more on average
    (``tests/test_pattern_estimator.py``).

    Measured, windows, the plain norm -> this, with the package itself:

    * held-out seeds, ring 2's rigid channels and the encoders
      (``python bench/channel_subsets.py``, its row "ring2 alpha_z, ax, ay +
      encoders"), on ``planetvib generate -o ds16a --accelerometers 0
      --seeds 16 --snr-db 20`` (288 runs; ds16b the same with
      ``--base-seed 1``) and ``planetvib features``: ds16a 0.960 -> 0.969
      at 121 rad/s, 0.978 -> 0.982 at 378 rad/s; ds16b 0.956 -> 0.956,
      0.976 -> 0.977;
    * the held-out band 220-280 rad/s, both sensor sets (``planetvib
      evaluate ds15.parquet --model patterns --held-out-speeds 220:280``)
      of ``planetvib generate --speed-range 100:400 --seeds 34 --snr-db 20
      --duration 2 -o ds15`` (306 runs): 0.862 -> 0.917.

    How the form was chosen, by a design script outside the package (a
    ridge per part as here, predicted out of fold): ``v / 2`` over ``v``,
    and the seen parts only over every part, on ds16a (held-out seeds;
    ring 2's rigid channels and the encoders, and its accelerometers alone)
    and on ds15 with the bands 150-210 and 300-360 rad/s held out (both
    sensor sets); then confirmed on ds16b and the band 220-280.  With every
    part corrected, the accelerometers alone on ds16a fell from 0.861 /
    0.840 to 0.799 / 0.811 at 121 / 378 rad/s; with the seen parts only
    they give 0.865 / 0.845, and with both sensor sets every part is seen
    (R^2 > 0.87).

    Parameters
    ----------
    alphas : tuple of float
        Ridge penalties tried per part (generalised cross-validation).

    Examples
    --------
    One planet set: an in-phase and a sequential part (µm, already scaled
    by ``1 / sqrt(n_planets)``), each seen by one feature, and a feature
    that sees neither:

    >>> import numpy as np
    >>> rng = np.random.default_rng(0)
    >>> parts = rng.uniform(0.0, 20.0, size=(60, 2))
    >>> X = np.column_stack([parts, rng.normal(size=60)]) + rng.normal(0.0, 0.1, (60, 3))
    >>> reg = PatternRegressor().fit(X, parts)
    >>> reg.predict(X[:3]).round(2).tolist()      # the root-sum-square of the parts' estimates, less their noise
    [13.67, 0.81, 24.48]
    >>> np.hypot(parts[:3, 0], parts[:3, 1]).round(2).tolist()   # the true one
    [13.83, 0.88, 24.45]
    >>> reg.predict_parts(X[:1]).round(2).tolist()
    [[12.56, 5.39]]
    """

    def __init__(self, alphas=ALPHAS):
        self.alphas = alphas

    def fit(self, X, y):
        return self._fit(X, y, None)

    def _fit(self, X, parts, codes, feature_select=None):
        parts = np.asarray(parts, dtype=float)
        if parts.ndim != 2 or parts.shape[0] != len(X):
            raise ConfigError("parts", getattr(parts, "shape", None),
                              "an (n_rows, 2 * n_planet_sets) array of pattern parts (pattern_parts)")
        known = np.isfinite(parts).all(axis=1)
        if known.sum() < 2:
            raise ValueError("the pattern estimator needs at least two rows with the pattern labels")
        X = np.asarray(X, dtype=float)
        if feature_select is not None:
            feature_select = min(int(feature_select), X.shape[1])
        X, parts = X[known], parts[known]
        codes = codes[known] if codes is not None else None
        self.linear_ = self._linear_fit(X, parts, codes, feature_select)
        # each part's noise: the mean squared error of its out-of-fold estimate over the training rows
        self.noise_var_ = np.zeros(parts.shape[1])
        if len(X) >= 2 * NOISE_FOLDS:
            oof = np.empty_like(parts)
            for fit_rows, rest in KFold(NOISE_FOLDS).split(X):
                inner = self._linear_fit(X[fit_rows], parts[fit_rows],
                                         codes[fit_rows] if codes is not None else None, feature_select)
                oof[rest] = np.clip(inner.predict(X[rest]), 0.0, None).reshape(len(rest), -1)
            self.noise_var_ = np.mean((oof - parts) ** 2, axis=0)
            # a part the features barely see is estimated near its training mean: its error is the part
            # itself, not noise on it, and subtracting it would pull every estimate down
            spread = np.var(parts, axis=0)
            seen = self.noise_var_ < (1.0 - NOISE_MIN_R2) * np.where(spread > 0, spread, np.inf)
            self.noise_var_ = np.where(seen, self.noise_var_, 0.0)
        self.n_parts_ = parts.shape[1]
        self.n_features_in_ = X.shape[1]
        return self

    def _linear_fit(self, X, parts, codes, feature_select):
        """The pipeline of :func:`_linear` fitted to the parts (the selection, if any, ranks by the codes)."""
        linear = _linear(feature_select, self.alphas)
        if feature_select is not None:
            # the selection ranks features by the class codes (f_classif), the ridge learns the parts
            pre = Pipeline(linear.steps[:-1])
            Z = pre.fit(X, codes).transform(X)
            linear.steps[-1][1].fit(Z, parts)
        else:
            linear.fit(X, parts)
        return linear

    def predict_parts(self, X) -> np.ndarray:
        """Each part's estimate (n, 2 S), µm, clipped at 0."""
        return np.clip(self.linear_.predict(np.asarray(X, dtype=float)), 0.0, None).reshape(len(X), -1)

    def predict(self, X) -> np.ndarray:
        bias = 0.5 * float(np.sum(getattr(self, "noise_var_", 0.0)))
        return np.sqrt(np.clip(np.sum(self.predict_parts(X) ** 2, axis=1) - bias, 0.0, None))


class PatternClassifier(ClassifierMixin, BaseEstimator):
    """The severity class as the bin of the pattern estimate :class:`PatternRegressor`.

    ``fit(X, Y)`` takes ``Y`` of shape (n, 2 + 2 S): the class code, the
    ``eccentricity_um`` label (µm, for the probability width) and the parts
    of :func:`pattern_parts` (``planetvib.detect._cv.fit_target`` builds it).

    Parameters
    ----------
    class_edges_um : tuple of (float, float)
        Each class code's interval ``[lo, hi)`` in µm (:func:`class_edges`).
    feature_select : int, optional
        Keep the ``k`` features with the highest ANOVA F-value against the
        classes before the ridge.
    alphas : tuple of float
        Ridge penalties tried per part.

    Examples
    --------
    Two classes split at 15 µm (:func:`class_edges` gives the intervals of
    a :class:`~planetvib.labels.SeverityBins`), learned from the parts of
    one planet set as in :class:`PatternRegressor`:

    >>> import math
    >>> import numpy as np
    >>> rng = np.random.default_rng(0)
    >>> parts = rng.uniform(0.0, 20.0, size=(60, 2))
    >>> X = np.column_stack([parts, rng.normal(size=60)]) + rng.normal(0.0, 0.1, (60, 3))
    >>> ecc = np.hypot(parts[:, 0], parts[:, 1])                 # the label eccentricity_um
    >>> codes = (ecc >= 15.0).astype(int)
    >>> clf = PatternClassifier(class_edges_um=((-math.inf, 15.0), (15.0, math.inf)))
    >>> clf = clf.fit(X, np.column_stack([codes, ecc, parts]))
    >>> clf.predict(X[:5]).tolist(), codes[:5].tolist()
    ([0, 0, 1, 1, 1], [0, 0, 1, 1, 1])
    >>> clf.estimate_um(X[:1]).round(2).tolist(), clf.predict_proba(X[:1]).round(3).tolist()
    ([13.67], [[0.996, 0.004]])
    """

    def __init__(self, class_edges_um=(), feature_select=None, alphas=ALPHAS):
        self.class_edges_um = class_edges_um
        self.feature_select = feature_select
        self.alphas = alphas

    def fit(self, X, y):
        Y = np.asarray(y, dtype=float)
        if Y.ndim != 2 or Y.shape[1] < 4:
            raise ConfigError("y", getattr(Y, "shape", None),
                              "(n_rows, 2 + 2 * n_planet_sets): class codes, eccentricity_um and the pattern "
                              "parts (planetvib.detect._cv.fit_target)")
        codes = Y[:, 0].astype(np.int64)
        if len(self.class_edges_um) <= codes.max():
            raise ConfigError("class_edges_um", self.class_edges_um, f"an interval for each of the "
                              f"{codes.max() + 1} class codes")
        self.classes_ = np.unique(codes)
        self.reg_ = PatternRegressor(alphas=self.alphas)._fit(X, Y[:, 2:], codes, self.feature_select)
        est = self.reg_.predict(X)
        ok = np.isfinite(Y[:, 1]) & np.isfinite(Y[:, 2:]).all(axis=1)
        resid = est[ok] - Y[ok, 1]
        self.sigma_um_ = float(max(np.sqrt(np.mean(resid ** 2)) if ok.any() else MIN_SIGMA_UM, MIN_SIGMA_UM))
        self.n_features_in_ = self.reg_.n_features_in_
        return self

    def predict_proba(self, X) -> np.ndarray:
        e = self.reg_.predict(X)[:, None]
        lo = np.array([self.class_edges_um[c][0] for c in self.classes_])[None, :]
        hi = np.array([self.class_edges_um[c][1] for c in self.classes_])[None, :]
        p = ndtr((hi - e) / self.sigma_um_) - ndtr((lo - e) / self.sigma_um_)
        s = p.sum(axis=1, keepdims=True)
        # an estimate far outside the bins of the classes trained on: all mass to the nearest bin
        far = ~(s[:, 0] > 0)
        if far.any():
            dist = np.maximum(np.maximum(lo - e[far], e[far] - hi), 0.0)
            p[far] = 0.0
            p[far, np.argmin(dist, axis=1)] = 1.0
            s = p.sum(axis=1, keepdims=True)
        return p / s

    def predict(self, X) -> np.ndarray:
        return self.classes_[np.argmax(self.predict_proba(X), axis=1)]

    def estimate_um(self, X) -> np.ndarray:
        """The planets' RMS eccentricity estimate, µm."""
        return self.reg_.predict(X)


def needs_parts(est) -> bool:
    """Whether ``est`` is fitted on the pattern parts rather than on the class codes or µm alone."""
    return isinstance(est, (PatternClassifier, PatternRegressor))

