"""A feature table made ready for the pattern estimator's studies (pattern_residuals.py, nonlinear_parts.py)."""
from __future__ import annotations

import numpy as np
import pandas as pd

from planetvib import vocab
from planetvib.detect._patterns import pattern_parts
from planetvib.detect._table import MEASURED_SPEED

#: Ring 2's rigid-body channels and the encoders: the default sensors of ``planetvib generate``.
RIGID = ("ring2.alpha_z.", "ring2.ax.", "ring2.ay.")
ENCODERS = ("enc.", "te.")
DEFAULT_CHANNELS = ",".join(RIGID + ENCODERS)


def load(path: str, channels: str = DEFAULT_CHANNELS) -> tuple[pd.DataFrame, np.ndarray, np.ndarray]:
    """The table's rows, the features of ``channels`` (comma-separated name prefixes, or ``all``; the
    measured input speed always) with non-finite values as NaN, and the pattern parts (µm,
    :func:`planetvib.detect._patterns.pattern_parts`); exits when the table has no pattern labels."""
    df = pd.read_parquet(path).reset_index(drop=True)
    keep = None if channels == "all" else tuple(p for p in channels.split(",") if p)
    feats = [c for c in df.columns if vocab.is_feature_name(c)
             and (keep is None or c.startswith(keep) or c == MEASURED_SPEED)]
    X = df[feats].to_numpy(dtype=float, copy=True)
    X[~np.isfinite(X)] = np.nan
    P = pattern_parts(df)
    if P is None:
        raise SystemExit(f"{path}: no pattern labels (pattern_in_phase_um, pattern_sequential_um): a table of "
                         "simulated runs is needed")
    return df, X, P
