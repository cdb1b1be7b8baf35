"""planetvib.detect: severity classes, classifiers, grouped evaluation, scoring.

The public API (DESIGN.md, "Model file"; issues 6 and 9):

* :func:`train` — compare candidate pipelines under grouped cross-validation
  and refit the best (or the named one), with an eccentricity regressor (µm)
  and a description of the training domain (with the trained speed range,
  ``trained_speed_range_rad_s``: ``score`` flags a recording outside it).
* :func:`evaluate` — grouped figures of a configuration, cross-speed,
  held-out seeds, against SNR, and the leaky window-random figure beside them;
  over speed (issue 15): a held-out speed band and leave one speed bin out
  (:func:`plot_speed`).
* :class:`TrainedModel` — ``predict`` per window, ``score_files`` per file
  (with the out-of-domain verdict), ``save`` and ``from_file`` (skops, with
  planetvib's allow-list of types; never a pickle).
* :func:`feature_columns` and :data:`FEATURE_RULE` — which columns are features.
* :func:`grouped_folds` — the grouped splitter every figure comes from.
* :func:`scores_frame` — score results as a one-row-per-file table.
* :data:`SENSOR_SETS`, :func:`select_sensors`, :func:`sensor_of`,
  :func:`sensor_needs` — which features come from the accelerometers and
  which from the shaft encoders (issue 14); :class:`MissingSensorsError`,
  raised when a table lacks a sensor a model needs.
* :func:`read_card`, :func:`card_sensors`, :func:`sensor_text` — a model's card read
  without loading the model, what it says the model needs of a recording, and one
  sensor described in words (``planetvib inspect MODEL.skops``).
* :class:`PatternClassifier`, :class:`PatternRegressor` — the eccentricity
  estimated pattern by pattern (each planet set's in-phase part from the
  encoders, its sequential part from the accelerometers, combined by
  Parseval), the candidate ``"patterns"`` and the regressor of simulated
  tables.
"""
from ._candidates import CANDIDATES, DEFAULT_MODEL, make_classifier
from ._cv import grouped_folds
from ._evaluate import evaluate, plot_confusion, plot_speed, report_markdown, write_report
from ._files import ALLOWED_TYPES, CARD_VERSION, card_path, read_card
from ._model import TrainedModel, card_sensors, scores_frame, train
from ._patterns import PatternClassifier, PatternRegressor
from ._sensors import SENSOR_SETS, SET_HEADS, MissingSensorsError, select_sensors, sensor_needs, sensor_of, sensor_text
from ._table import FEATURE_RULE, feature_columns

__all__ = [
    "train", "evaluate", "TrainedModel", "scores_frame",
    "feature_columns", "FEATURE_RULE", "grouped_folds",
    "CANDIDATES", "DEFAULT_MODEL", "make_classifier",
    "CARD_VERSION", "ALLOWED_TYPES", "card_path",
    "plot_confusion", "plot_speed", "report_markdown", "write_report",
    "SENSOR_SETS", "SET_HEADS", "select_sensors", "sensor_of", "sensor_needs", "MissingSensorsError",
    "PatternClassifier", "PatternRegressor",
    "read_card", "card_sensors", "sensor_text",
]
