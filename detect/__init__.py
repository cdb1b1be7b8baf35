"""planetvib.detect: severity classes, classifiers, grouped evaluation, scoring.

The public API (docs/design.md, section 2.7 "Model file"; issues 6 and 9):

* :func:`train` — compare candidate pipelines under grouped cross-validation
  and refit the best (or the named one), with an eccentricity regressor (µm)
  and a description of the training domain (with the trained speed range,
  ``trained_speed_range_rad_s``: ``score`` flags a recording outside it).
* :func:`evaluate` — grouped figures of a configuration, cross-speed,
  held-out seeds, against SNR, and the leaky window-random figure beside them;
  over speed (issue 15): a held-out speed band and leave one speed bin out
  (:func:`plot_speed`).
* :class:`TrainedModel` — ``predict`` per window, ``score_files`` per file
  (recording paths) and ``score_table`` per file of a feature table (with the
  out-of-domain verdict), ``save`` and ``from_file`` (skops, with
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
import importlib

#: Where each public name is defined.  The submodules are imported when a name is first used (PEP 562's
#: module ``__getattr__``): ``planetvib score`` needs the model and its files, not the candidates'
#: learners nor the evaluation (issue 18, a cold start).
_WHERE = {
    "CANDIDATES": "_candidates", "DEFAULT_MODEL": "_candidates", "make_classifier": "_candidates",
    "grouped_folds": "_cv",
    "evaluate": "_evaluate", "plot_confusion": "_evaluate", "plot_speed": "_evaluate",
    "report_markdown": "_evaluate", "write_report": "_evaluate",
    "ALLOWED_TYPES": "_files", "CARD_VERSION": "_files", "card_path": "_files", "read_card": "_files",
    "TrainedModel": "_model", "card_sensors": "_model", "scores_frame": "_model", "train": "_model",
    "PatternClassifier": "_patterns", "PatternRegressor": "_patterns",
    "SENSOR_SETS": "_sensors", "SET_HEADS": "_sensors", "MissingSensorsError": "_sensors",
    "select_sensors": "_sensors", "sensor_needs": "_sensors", "sensor_of": "_sensors", "sensor_text": "_sensors",
    "FEATURE_RULE": "_table", "feature_columns": "_table",
}


def __getattr__(name: str):
    """A public name, imported from its submodule on first use (and kept in the package)."""
    where = _WHERE.get(name)
    if where is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f"{__name__}.{where}"), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_WHERE))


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
