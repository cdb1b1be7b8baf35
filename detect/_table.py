"""From a feature table to the arrays a classifier needs.

The feature table is the contract of ``docs/design.md``, section 2.6
"Feature table": one row per analysis window, label columns, and feature
columns named ``<channel>.<feature>``.  The rule that tells them apart is
:data:`FEATURE_RULE`; it lives once in :mod:`planetvib.vocab`, where the
feature extraction names its label columns by it too
(:func:`planetvib.vocab.label_column`), so that extraction, training and
scoring can never disagree about it.
"""
from __future__ import annotations

import warnings
from dataclasses import dataclass, field

import numpy as np
import pandas as pd
from pandas.api.types import is_bool_dtype, is_float_dtype, is_integer_dtype, is_numeric_dtype

from planetvib import vocab
from planetvib.errors import ConfigError, ModelError
from planetvib.labels import DEFAULT_BINS, SeverityBins
from planetvib.vocab import FEATURE_RULE

from ._patterns import pattern_parts

__all__ = ["FEATURE_RULE", "feature_columns", "label_columns"]

#: A float target column with at most this many distinct values is taken as classes.
MAX_FLOAT_CLASSES = 20

#: Group columns tried, in order, when none is named: the run, then the recording.
DEFAULT_GROUPS = vocab.GROUP_COLUMNS

#: The feature column of the input member's speed measured over each window (tachometer or input
#: encoder), rad/s: the feature stage's ``SPEED_FEATURE`` (``features/_extract.py``; a test keeps the
#: two equal).  Beside it the label ``speed_rad_s`` is the run's set speed.
MEASURED_SPEED = "input.speed_rad_s"


def feature_columns(df: pd.DataFrame) -> list[str]:
    """The feature columns of a feature table, in table order.

    Parameters
    ----------
    df : pandas.DataFrame
        A feature table.

    Returns
    -------
    list of str
        Names of the columns that satisfy :data:`FEATURE_RULE`
        (:func:`planetvib.vocab.is_feature_column`): numeric (not boolean)
        columns whose name contains a dot and does not start with ``label.``.

    Examples
    --------
    >>> import pandas as pd
    >>> table = pd.DataFrame({"file": ["rig.csv"], "window": [0], "eccentricity_um": [40.0],
    ...                       "ring2.tan0.rms": [1.3], "enc.sun.ias.rms": [0.02], "label.operator": ["A. N."],
    ...                       "ring2.tan0.ok": [True]})
    >>> feature_columns(table)
    ['ring2.tan0.rms', 'enc.sun.ias.rms']
    """
    return [c for c in df.columns if vocab.is_feature_column(c, df[c].dtype)]


def label_columns(df: pd.DataFrame) -> list[str]:
    """The columns whose names are not features' (no dot, or ``label.`` first)."""
    return [str(c) for c in df.columns if not vocab.is_feature_name(c)]


def as_matrix(df: pd.DataFrame, names: list[str]) -> np.ndarray:
    """The named columns as a float64 array, shape (n_rows, n_features); ±inf kept."""
    try:
        return df.loc[:, names].to_numpy(dtype=np.float64, na_value=np.nan)
    except (TypeError, ValueError) as exc:
        bad = [c for c in names if not is_numeric_dtype(df[c]) or is_bool_dtype(df[c])]
        raise ModelError(f"feature columns are not numeric: {', '.join(bad[:5]) or exc}") from None


def finite_or_nan(X: np.ndarray) -> np.ndarray:
    """A copy with ±inf replaced by NaN (the imputer then fills them)."""
    X = np.array(X, dtype=np.float64, copy=True)
    X[~np.isfinite(X)] = np.nan
    return X


def _short(names, n=5) -> str:
    names = list(names)
    s = ", ".join(map(str, names[:n]))
    return s + (f", ... ({len(names)} in all)" if len(names) > n else "")


@dataclass
class Prepared:
    """A feature table made ready for scikit-learn (rows with a label only)."""

    X: np.ndarray                      # (n, F) float64, inf kept
    y: np.ndarray                      # (n,) int codes into classes
    groups: np.ndarray                 # (n,) int codes of the group column
    group_names: np.ndarray            # (n_groups,) group labels as str
    classes: list[str]
    feature_names: list[str]
    target: str
    target_source: str
    bins: SeverityBins | None
    group_column: str
    rows: pd.DataFrame                 # the label columns of the kept rows
    eccentricity_um: np.ndarray | None  # (n,) µm, NaN where unknown
    dropped: dict = field(default_factory=dict)
    measured_speed: np.ndarray | None = None   # (n,) rad/s of MEASURED_SPEED, NaN where unknown; None without it
    patterns: np.ndarray | None = None   # (n, 2 S) µm, the pattern estimator's parts (_patterns.pattern_parts)

    @property
    def n_groups(self) -> int:
        return len(self.group_names)


def _class_labels(values: pd.Series, target: str) -> tuple[pd.Series, list[str]]:
    """Labels of an arbitrary target column as str (None where missing) and their order."""
    missing = values.isna()
    present = values[~missing]
    if is_bool_dtype(values.dtype) or (len(present) and present.map(type).eq(bool).all()):
        labels = present.astype(bool).map(lambda v: str(bool(v)))
        order = sorted(labels.unique())
    elif is_integer_dtype(values.dtype):
        uniq = sorted(int(v) for v in present.unique())
        labels = present.map(lambda v: str(int(v)))
        order = [str(v) for v in uniq]
    elif is_float_dtype(values.dtype):
        uniq = np.unique(present.to_numpy(dtype=float))
        if len(uniq) > MAX_FLOAT_CLASSES:
            raise ConfigError("target", target,
                              f"a column of class labels (a float column with at most {MAX_FLOAT_CLASSES} "
                              f"distinct values); {target!r} has {len(uniq)}",
                              hint="bin it into a label column in your labels CSV (e.g. 'low'/'high'), "
                                   "or train on target='severity', which bins eccentricity_um")
        labels = present.map(lambda v: f"{float(v):g}")
        order = [f"{v:g}" for v in uniq]
    else:
        labels = present.map(str)
        order = sorted(labels.unique())
    out = pd.Series([None] * len(values), index=values.index, dtype=object)
    out[~missing] = labels
    return out, order


def resolve_target(df: pd.DataFrame, target: str, bins: SeverityBins | None):
    """Per-row class labels (str, None where unknown), class order, source, bins used."""
    if not isinstance(target, str) or not target:
        raise ConfigError("target", target, "the name of a label column, or 'severity'")
    if vocab.is_feature_name(target):
        raise ConfigError("target", target, f"a label column, not a feature column ({FEATURE_RULE})")
    bins = DEFAULT_BINS if bins is None else bins
    ecc_col, sev_col = vocab.LABEL_ECCENTRICITY_UM, vocab.LABEL_SEVERITY
    ecc = (pd.to_numeric(df[ecc_col], errors="coerce").to_numpy(dtype=float)
           if ecc_col in df.columns else None)
    if ecc is not None and not np.isfinite(ecc).any() and sev_col in df.columns:
        ecc = None     # an empty eccentricity column beside users' severity labels
    if target == sev_col and ecc is not None:
        labels = pd.Series([bins.classify(e) if np.isfinite(e) else None for e in ecc], index=df.index,
                           dtype=object)
        return labels, list(bins.names), f"eccentricity_um binned with {bins.to_dict()['names']}", bins
    if target not in df.columns:
        raise ConfigError("target", target, f"one of the label columns {label_columns(df)}",
                          hint=("target 'severity' needs an 'eccentricity_um' or 'severity' column"
                                if target == "severity" else "name a column of your labels CSV"))
    labels, order = _class_labels(df[target], target)
    if target == "severity":
        # a severity column without eccentricity (users' labels): taken as given, in the bins' order
        known = [n for n in bins.names if n in set(order)]
        order = known + [o for o in order if o not in known]
        return labels, order, "column 'severity' as given (no eccentricity_um)", None
    return labels, order, f"column {target!r} as given", None


def resolve_group(df: pd.DataFrame, group: str | None) -> str:
    """The group column: the one named, else scenario_hash, else file."""
    if group is None:
        for g in DEFAULT_GROUPS:
            if g in df.columns and df[g].notna().any():
                return g
        raise ConfigError("group", None, "a column that names the run or recording",
                          hint=f"the table has none of {list(DEFAULT_GROUPS)}; pass group=<column>")
    if group not in df.columns:
        raise ConfigError("group", group, f"one of the label columns {label_columns(df)}")
    return group


def prepare(df: pd.DataFrame, *, target: str, group: str | None, bins: SeverityBins | None,
            feature_names: list[str] | None = None, drop_useless: bool = True) -> Prepared:
    """Validate a feature table and turn it into arrays (see :func:`planetvib.detect.train`)."""
    if not isinstance(df, pd.DataFrame):
        raise ConfigError("features", type(df).__name__, "a pandas DataFrame (a feature table)")
    if feature_names is None:
        feature_names = feature_columns(df)
        if not feature_names:
            raise ConfigError("features", f"{df.shape[1]} columns", "at least one feature column",
                              hint=FEATURE_RULE)
    else:
        from ._sensors import missing_features_error   # _sensors reads this module's helpers
        err = missing_features_error(feature_names, df)
        if err is not None:
            raise err
    labels, order, source, bins_used = resolve_target(df, target, bins)
    gcol = resolve_group(df, group)

    keep = labels.notna().to_numpy()
    if not keep.any():
        raise ConfigError("target", target, "a column with at least one known value", hint="every row is missing")
    if not keep.all():
        warnings.warn(f"{int((~keep).sum())} of {len(keep)} rows have no {target!r} label and are left out",
                      stacklevel=3)
    gvals = df[gcol][keep]
    if gvals.isna().any():
        raise ConfigError("group", gcol, "a column without missing values",
                          hint=f"{int(gvals.isna().sum())} labelled rows have no {gcol!r}")
    lab = labels[keep].to_numpy()
    present = set(lab)
    classes = [c for c in order if c in present]
    if len(classes) < 2:
        raise ConfigError("target", target, "at least two classes in the training rows",
                          hint=f"every labelled row is {classes[0]!r}")
    code = {c: i for i, c in enumerate(classes)}
    y = np.array([code[v] for v in lab], dtype=np.int64)
    groups, gnames = pd.factorize(gvals.astype(str), sort=False)

    X = as_matrix(df.loc[keep], feature_names)
    dropped: dict = {}
    if drop_useless:
        Xf = finite_or_nan(X)
        nan_only = np.isnan(Xf).all(axis=0)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            constant = ~nan_only & (np.nanmax(Xf, axis=0) == np.nanmin(Xf, axis=0))
        bad = nan_only | constant
        if bad.any():
            names = np.asarray(feature_names, dtype=object)
            dropped = {"nan_only": list(names[nan_only]), "constant": list(names[constant])}
            parts = []
            if nan_only.any():
                parts.append(f"{int(nan_only.sum())} NaN in every row ({_short(dropped['nan_only'], 3)})")
            if constant.any():
                parts.append(f"{int(constant.sum())} constant ({_short(dropped['constant'], 3)})")
            if bad.all():
                raise ConfigError("features", f"{len(feature_names)} feature columns",
                                  "at least one feature column that varies between rows",
                                  hint="every feature column is " + " or ".join(parts))
            warnings.warn("feature columns left out, they carry no information: " + "; ".join(parts),
                          stacklevel=3)
            feature_names = [n for n, b in zip(feature_names, bad) if not b]
            X = X[:, ~bad]
    ecc = None
    if vocab.LABEL_ECCENTRICITY_UM in df.columns:
        ecc = pd.to_numeric(df.loc[keep, vocab.LABEL_ECCENTRICITY_UM], errors="coerce").to_numpy(dtype=float)
    measured = None
    if MEASURED_SPEED in df.columns:
        measured = np.array(pd.to_numeric(df.loc[keep, MEASURED_SPEED], errors="coerce"), dtype=float)
        measured[~np.isfinite(measured)] = np.nan
    lab_cols = [c for c in label_columns(df) if c in df.columns]
    return Prepared(X=X, y=y, groups=groups.astype(np.int64), group_names=np.asarray(gnames, dtype=str),
                    classes=classes, feature_names=list(feature_names), target=target, target_source=source,
                    bins=bins_used, group_column=gcol, rows=df.loc[keep, lab_cols].reset_index(drop=True),
                    eccentricity_um=ecc, dropped=dropped, measured_speed=measured,
                    patterns=pattern_parts(df.loc[keep]) if ecc is not None else None)


def _values(rows: pd.DataFrame, col: str) -> list:
    if col not in rows.columns:
        return []
    v = rows[col].dropna().unique()
    try:
        v = sorted(v)
    except TypeError:
        v = sorted(map(str, v))
    return [x.item() if hasattr(x, "item") else x for x in v]


def training_summary(p: Prepared) -> dict:
    """The card's ``training_data``: rows, groups, classes, speeds, SNRs, presets."""
    per_class_rows = {c: int((p.y == i).sum()) for i, c in enumerate(p.classes)}
    per_class_groups = {c: int(len(np.unique(p.groups[p.y == i]))) for i, c in enumerate(p.classes)}
    speed_col = (vocab.LABEL_SPEED_NOMINAL_RAD_S if vocab.LABEL_SPEED_NOMINAL_RAD_S in p.rows.columns
                 else vocab.LABEL_SPEED_RAD_S)
    snr_col = vocab.LABEL_SNR_NOMINAL_DB if vocab.LABEL_SNR_NOMINAL_DB in p.rows.columns else vocab.LABEL_SNR_DB
    out = {
        "rows": int(len(p.y)),
        "groups": int(p.n_groups),
        "files": int(p.rows[vocab.COLUMN_FILE].nunique()) if vocab.COLUMN_FILE in p.rows.columns else None,
        "rows_per_class": per_class_rows,
        "groups_per_class": per_class_groups,
        "speeds_rad_s": [round(float(s), 3) for s in _values(p.rows, speed_col)][:50],
        "snrs_db": [round(float(s), 3) for s in _values(p.rows, snr_col)][:50],
        "presets": [str(s) for s in _values(p.rows, vocab.LABEL_PRESET)][:50],
    }
    if p.eccentricity_um is not None:
        e = p.eccentricity_um[np.isfinite(p.eccentricity_um)]
        out["eccentricity_um"] = sorted({round(float(v), 3) for v in e})[:50]
    return out
