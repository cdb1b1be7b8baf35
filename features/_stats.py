"""Time-domain statistics of a window batch.

Definitions (population moments, ``x`` one window of n samples; Caesarendra &
Tjahjowidodo 2017, "A review of feature extraction methods in vibration-based
condition monitoring ...", Machines 5(4), 21, Table 1, which collects them):

===========  ===================================  =====================
name         definition                           Gaussian noise
===========  ===================================  =====================
mean         sum x / n                            0
std          sqrt(mean (x - mean)^2)              sigma
rms          sqrt(mean x^2)                       sigma
peak         max |x|                              ~ sigma sqrt(2 ln n)
p2p          max x - min x                        ~ 2 peak
skewness     m3 / m2^1.5                          0
kurtosis     m4 / m2^2 (not the excess)           3
crest        peak / rms
shape        rms / mean |x|                       sqrt(pi / 2) = 1.2533
impulse      peak / mean |x|
clearance    peak / (mean sqrt|x|)^2
===========  ===================================  =====================

Undefined values are NaN, never an error: skewness and kurtosis of a
constant window (variance within 1e-24 of the squared peak, i.e. rounding
noise), and the four factors of an all-zero window.
"""
from __future__ import annotations

import numpy as np

from planetvib.errors import ConfigError

from . import _kernels

__all__ = ["time_features", "TIME_FEATURES"]

#: names returned by :func:`time_features`, in this order
TIME_FEATURES = ("mean", "rms", "std", "peak", "p2p", "skewness", "kurtosis", "crest", "shape", "impulse",
                 "clearance")


def time_features(x) -> dict[str, np.ndarray]:
    """Time-domain statistics of each window.

    Parameters
    ----------
    x : array_like, shape (..., n)
        Window batch, last axis time (n >= 2), channel unit U.

    Returns
    -------
    dict of str to ndarray, shape (...) each
        Keys as :data:`TIME_FEATURES`: ``mean, rms, std, peak, p2p`` in U,
        the rest dimensionless (see the module docstring).

    Raises
    ------
    ConfigError
        If a window has fewer than 2 samples.

    Examples
    --------
    A sine of amplitude 2 over whole periods: RMS ``2 / sqrt(2)``, crest
    factor ``sqrt(2)``, kurtosis 1.5; a batch of windows gives one value
    per window:

    >>> import numpy as np
    >>> from planetvib.features import time_features
    >>> t = np.arange(1000) / 1000.0
    >>> f = time_features(2.0 * np.sin(2 * np.pi * 5 * t))
    >>> {k: round(float(f[k]), 3) for k in ("rms", "peak", "p2p", "kurtosis", "crest", "shape")}
    {'rms': 1.414, 'peak': 2.0, 'p2p': 4.0, 'kurtosis': 1.5, 'crest': 1.414, 'shape': 1.111}
    >>> batch = np.stack([np.sin(2 * np.pi * 5 * t), 3 * np.sin(2 * np.pi * 5 * t)])
    >>> np.round(time_features(batch)["rms"], 3).tolist()
    [0.707, 2.121]
    """
    a = np.asarray(x)
    if a.dtype != np.float32:
        a = a.astype(np.float64, copy=False)  # float32 stays: the kernel sums in float64
    if a.ndim == 0 or a.shape[-1] < 2:
        raise ConfigError("x", a.shape, "an array whose last axis has >= 2 samples")
    lead = a.shape[:-1]
    s = _kernels.time_stats(np.ascontiguousarray(a.reshape(-1, a.shape[-1])))
    return _from_stats(s, lead)


def _from_stats(s: np.ndarray, lead: tuple = None) -> dict[str, np.ndarray]:
    """The features of :data:`TIME_FEATURES` from :func:`_kernels.time_stats`' (B, 9) columns."""
    if lead is None:
        lead = s.shape[:1]
    col = {name: s[:, i].reshape(lead) for i, name in enumerate(_kernels.TIME_STATS)}
    with np.errstate(invalid="ignore", divide="ignore"):
        rms, peak, am, sq = col["rms"], col["peak"], col["abs_mean"], col["sqrt_abs_mean"]
        nz = rms > 0
        out = {
            "mean": col["mean"], "rms": rms, "std": col["std"], "peak": peak, "p2p": col["p2p"],
            "skewness": col["skewness"], "kurtosis": col["kurtosis"],
            "crest": np.where(nz, peak / rms, np.nan),
            "shape": np.where(nz, rms / am, np.nan),
            "impulse": np.where(nz, peak / am, np.nan),
            "clearance": np.where(nz, peak / sq ** 2, np.nan),
        }
    return out
