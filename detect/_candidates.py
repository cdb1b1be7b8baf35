"""The candidate pipelines, the eccentricity regressor and the domain detector.

Fixed, sensible hyperparameters instead of a grid search: the comparison
runs on two cores, and with tens of runs a grid would mostly fit the noise
of the folds.  Every pipeline starts with a median imputer (a feature family
that could not be computed for a window is NaN) so that the learners never
see a NaN; scaling precedes the learners that need it (logistic regression,
SVM) and is left out before trees.

Choices that keep the grouped figures honest:

* The histogram gradient boosting gets its features as quantile-bin codes
  (``KBinsDiscretizer(n_bins=255, strategy="quantile")``, unweighted):
  with ``class_weight="balanced"``, scikit-learn 1.9 bins each feature by
  *weighted* percentiles, one Python call per threshold, which took 55 of
  the 59 s of one fit on the demo's 431 windows x 647 features (3.2 s with
  the codes; the trees split on the same 255 quantiles, only unweighted).
* ``HistGradientBoostingClassifier(early_stopping=False)``: its automatic
  early stopping (on for more than 10 000 rows) would hold out a
  *window-random* validation set, i.e. choose the number of trees on windows
  of the training runs themselves.
* The SVM gets its probabilities from
  ``CalibratedClassifierCV(SVC(), method="temperature", ensemble=False)``
  (``SVC(probability=True)`` is deprecated since scikit-learn 1.9).
  Temperature scaling is a single parameter and keeps the SVM's ranking, so
  the class it predicts is the SVM's own; its internal folds are not grouped
  (scikit-learn routes no groups to them without global metadata routing),
  so its probabilities may be somewhat overconfident.  The outer grouped
  folds, which give every reported figure, still hold out whole runs.
* ``class_weight="balanced"`` everywhere: the models are compared on
  balanced accuracy.

The scikit-learn classes are imported inside the functions that build the
pipelines: scoring loads a fitted model (``_files.py``) and needs none of the
learners it was not made of (issue 18: ``planetvib score`` from a cold start).
"""
from __future__ import annotations

from planetvib.errors import ConfigError

from ._patterns import PatternClassifier

__all__ = ["CANDIDATES", "DEFAULT_MODEL", "make_classifier", "make_regressor", "make_domain_detector"]

#: Candidate classifiers, in the order used to break ties (simplest first).  ``"patterns"`` (the bin of
#: the eccentricity estimated pattern by pattern, ``_patterns.py``) needs the pattern labels of simulated
#: runs and a severity binned from µm; on other tables it drops out of the comparison and says why.
CANDIDATES = ("logreg", "rf", "hgb", "svm", "patterns")

#: Used when the candidates cannot be compared (a class with fewer than two groups):
#: a random forest needs no scaling, has no hyperparameter that matters much and
#: degrades gracefully with few, noisy rows.
DEFAULT_MODEL = "rf"


def _imputer():
    from sklearn.impute import SimpleImputer
    return SimpleImputer(strategy="median", keep_empty_features=True)


def make_classifier(name: str, *, feature_select: int | None = None, random_state: int = 0,
                    class_edges_um=None):
    """An unfitted candidate pipeline.

    Parameters
    ----------
    name : {"logreg", "rf", "hgb", "svm", "patterns"}
        Logistic regression, random forest, histogram gradient boosting, an
        RBF support vector machine, or the severity bin of the eccentricity
        estimated pattern by pattern
        (:class:`~planetvib.detect._patterns.PatternClassifier`, fitted on
        :func:`~planetvib.detect._cv.fit_target`).
    feature_select : int, optional
        Keep the ``k`` features with the highest ANOVA F-value
        (``SelectKBest(f_classif)``), fitted inside each training fold.
    random_state : int
        Seed of the randomised learners.
    class_edges_um : tuple of (float, float), optional
        For ``"patterns"``: each class code's eccentricity interval in µm
        (:func:`~planetvib.detect._patterns.class_edges`).

    Returns
    -------
    sklearn.pipeline.Pipeline or PatternClassifier
        ``impute -> [scale] -> [select] -> clf``; the pattern classifier
        holds the same steps inside.

    Examples
    --------
    >>> make_classifier("logreg").steps[-1][0]
    'clf'
    >>> make_classifier("patterns", class_edges_um=((-float("inf"), 5.0), (5.0, float("inf"))))
    PatternClassifier(class_edges_um=((-inf, 5.0), (5.0, inf)))
    """
    if name not in CANDIDATES:
        raise ConfigError("model", name, f"'auto' or one of {list(CANDIDATES)}")
    if name == "patterns":
        if not class_edges_um:
            raise ConfigError("model", name, "a severity target binned from eccentricity_um (µm)",
                              hint="the pattern estimator gives µm; its classes are the bins of the estimate")
        return PatternClassifier(class_edges_um=tuple(class_edges_um), feature_select=feature_select)
    from sklearn.calibration import CalibratedClassifierCV
    from sklearn.ensemble import HistGradientBoostingClassifier, RandomForestClassifier
    from sklearn.feature_selection import SelectKBest, f_classif
    from sklearn.linear_model import LogisticRegression
    from sklearn.pipeline import Pipeline
    from sklearn.preprocessing import KBinsDiscretizer, StandardScaler
    from sklearn.svm import SVC

    steps = [("impute", _imputer())]
    if name in ("logreg", "svm"):
        steps.append(("scale", StandardScaler()))
    if feature_select is not None:
        steps.append(("select", SelectKBest(f_classif, k=int(feature_select))))
    if name == "hgb":
        steps.append(("bin", KBinsDiscretizer(n_bins=255, encode="ordinal", strategy="quantile",
                                              quantile_method="averaged_inverted_cdf")))
    if name == "logreg":
        clf = LogisticRegression(C=1.0, class_weight="balanced", max_iter=5000)
    elif name == "rf":
        clf = RandomForestClassifier(n_estimators=200, class_weight="balanced", random_state=random_state,
                                     n_jobs=1)
    elif name == "hgb":
        clf = HistGradientBoostingClassifier(max_iter=100, learning_rate=0.1, max_leaf_nodes=15,
                                             l2_regularization=1.0, early_stopping=False,
                                             class_weight="balanced", random_state=random_state)
    else:
        clf = CalibratedClassifierCV(SVC(C=1.0, kernel="rbf", gamma="scale", class_weight="balanced"),
                                     method="temperature", cv=3, ensemble=False)
    steps.append(("clf", clf))
    return Pipeline(steps)


def make_regressor(*, random_state: int = 0) -> Pipeline:
    """The eccentricity regressor (µm): impute -> HistGradientBoostingRegressor."""
    from sklearn.ensemble import HistGradientBoostingRegressor
    from sklearn.pipeline import Pipeline

    return Pipeline([("impute", _imputer()),
                     ("reg", HistGradientBoostingRegressor(max_iter=100, learning_rate=0.1, max_leaf_nodes=15,
                                                           l2_regularization=1.0, early_stopping=False,
                                                           random_state=random_state))])


def make_domain_detector(n_rows: int, *, random_state: int = 0) -> Pipeline:
    """The novelty detector of the training domain: impute -> scale -> IsolationForest."""
    from sklearn.ensemble import IsolationForest
    from sklearn.pipeline import Pipeline
    from sklearn.preprocessing import StandardScaler

    return Pipeline([("impute", _imputer()), ("scale", StandardScaler()),
                     ("detector", IsolationForest(n_estimators=100, max_samples=min(256, int(n_rows)),
                                                  random_state=random_state))])
