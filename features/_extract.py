"""The features of one recording: windows, families, the feature table's rows.

A recording is cut into analysis windows, and every family of features is
computed for every (window, channel) pair at once:

============  ==================  ==========================================
family        needs kinematics    features (per channel)
============  ==================  ==========================================
time          no                  mean, rms, std, peak, p2p, skewness,
                                  kurtosis, crest, shape, impulse, clearance
bands         no                  mean-square power in fixed bands (Hz)
spectral      no                  spectral centroid and spread, spectral
                                  kurtosis (max, its frequency, mean)
envelope      no                  envelope mean, std, kurtosis; envelope
                                  spectrum peak, its frequency, centroid
mesh          yes                 mesh harmonics 1..H, their sidebands at
                                  +-1..+-K carrier orders and +-1..+-K
                                  planet-rotation orders (each planet set),
                                  sideband ratio per harmonic
tsa           yes                 FM0, FM4, M6A, M8A, NA4, ER of the TSA
============  ==================  ==========================================

Every row also carries the input member's mean angular speed over its window,
measured (``input.speed_rad_s``, rad/s: :func:`_input_speed`), and every mesh
line a speed-normalised twin, the line divided by that speed squared
(``<line>.w2``; issue 15: the inertial law, FEATURES.md, "Speed").
``features/FEATURES.md`` lists the names and units.  Windows:

* with kinematics, by default ``window_revs`` whole carrier revolutions of
  the order-tracked signal (tachometer or nominal speed).  The families that
  work in time (time, bands, spectral, envelope) take the same span of the
  raw samples; when the speed varies those spans differ by a few samples,
  and all are cut to the shortest so that the batch is rectangular.
* with ``window_s``, windows of that many seconds of raw samples; the
  kinematic families use R whole carrier revolutions from the first
  revolution boundary inside each window, R the smallest count that the
  typical windows hold (a window of T s holds floor(T f) or floor(T f) - 1);
  a window holding fewer, e.g. before the first tachometer pulse, gets NaN
  kinematic features.
* without kinematics, windows of ``window_s`` seconds (1 s if not given,
  with a warning), and the kinematic families are skipped and say why.

The time windows are cut to a 5-smooth length (a fast FFT size, see
:func:`fast_length`).  Work goes in chunks of :data:`CHUNK_ROWS` (window,
channel) rows, each chunk from resampling to features, in single precision
with double-precision sums (see FEATURES.md, "Precision"): at ~0.3 ms per
channel-window of 4 revolutions at 25.6 kHz, order tracking included, of
which ~0.1 ms are its FFTs (three of the window, the spectral kurtosis'
frames, the tracked window and the TSA's parts) and ~0.06 ms the order
tracking (band-limited, see ``_tracking``).  Each chunk stores what the
families need into (C, W, k) blocks; the features are computed from those
once per file.
"""
from __future__ import annotations

import functools
import json
import math
import warnings
from dataclasses import dataclass, field
from typing import Any, Iterable, Mapping, Sequence

import numpy as np
import pandas as pd
import scipy.fft

from planetvib.errors import ConfigError, RecordingError
from planetvib import vocab
from planetvib.vocab import LABEL_INPUT_MEMBER, LABEL_SPEED_RAD_S, label_column, member_hz_label

from . import _kernels
from ._encoder import ENCODER_FAMILIES, EncoderFeatures, _covered, encoder_features, encoder_pair
from ._kinematics import Kinematics
from ._spectral import _amplitudes, _fit_warnings, _hann_fit_rfft
from ._stats import TIME_FEATURES, _from_stats
from ._tracking import _edge_times, _plan_angle
from ._tsa import INDICATORS, _finish, _mesh_orders, _moments

__all__ = ["extract_features", "feature_names", "FAMILIES", "DEFAULT_BANDS_HZ", "KINEMATIC_FAMILIES",
           "SPEED_FEATURE", "W2_SUFFIX"]

#: the feature families, in column order
FAMILIES = ("time", "bands", "spectral", "envelope", "mesh", "tsa")
#: the families that need the gear set's kinematics
KINEMATIC_FAMILIES = ("mesh", "tsa")
#: default band edges, Hz: octaves from 250 Hz, the lowest band down to 0.
#: Fixed in Hz (not in fractions of the Nyquist frequency) so that the same
#: name means the same physical band on recordings of any sample rate.
DEFAULT_BANDS_HZ = ((0.0, 250.0), (250.0, 500.0), (500.0, 1000.0), (1000.0, 2000.0), (2000.0, 4000.0),
                    (4000.0, 8000.0), (8000.0, 16000.0))
#: default window when neither kinematics nor window_s are given, s
DEFAULT_WINDOW_S = 1.0
#: STFT frame of the spectral kurtosis, samples
SK_NPERSEG = 256
#: (window, channel) rows processed together: small enough that every
#: temporary of a chunk stays in cache and is reused by the allocator (fresh
#: pages for whole-recording temporaries cost as much as the FFTs)
CHUNK_ROWS = 12
#: a mesh order further than this from an integer warns that the TSA smears it
MESH_ORDER_TOLERANCE = 0.02
#: The feature column of the input member's measured mean speed over each window, rad/s.  A feature (a
#: dot in its name, ``vocab.FEATURE_RULE``) so that a model may use it as a covariate, named apart from
#: the label ``speed_rad_s`` (the run's nominal speed, which models never see); ``input`` is the member
#: role (``vocab.ENCODER_ROLES``), since it comes from the tachometer or the input encoder (FEATURES.md).
SPEED_FEATURE = "input.speed_rad_s"
#: The suffix of a mesh line's speed-normalised twin: the line over SPEED_FEATURE squared,
#: ``ring2.ax.mesh1.sb-1p.w2`` (the inertial law a = x omega^2; FEATURES.md, "Speed")
W2_SUFFIX = "w2"

_SPECTRAL = ("centroid_hz", "spread_hz", "sk_max", "sk_max_hz", "sk_mean")
_ENVELOPE = ("env.mean", "env.std", "env.kurtosis", "env.peak", "env.peak_hz", "env.centroid_hz")
_RESERVED = ("file", "window", "t_start_s")


def _band_name(lo: float, hi: float) -> str:
    return f"band_{lo:g}_{hi:g}hz"


def _planet_suffix(i: int) -> str:
    return "p" if i == 0 else f"p{i + 1}"


def _mesh_lines(harmonics: int, sidebands: int, n_planet_sets: int):
    """(suffix, h, kind, k, set) for every line of the mesh family, in column order.

    Kind ``"pc"`` is the planet sideband moved by one carrier order,
    ``h M + k P_s + c`` with c = -1 (suffix ``-1c``) or +1 (``+1c``), k = +-1:
    an eccentricity force, fixed to the planet, reaches a housing sensor in
    the fixed frame at the planet sideband shifted by the carrier rotation
    (the carrier-frame force vector turns once per revolution), so the
    translational channels carry the planets' eccentricity there, weighted
    by the planets' positions (McFadden and Smith 1985, Proc. IMechE 199(C1);
    Inalpolat and Kahraman 2009, J. Sound Vib. 323; see FEATURES.md)."""
    out = []
    for h in range(1, harmonics + 1):
        out.append((f"mesh{h}", h, "mesh", 0, -1))
        for s, kind in [(-1, "c")] + [(i, "p") for i in range(n_planet_sets)]:
            tag = "c" if kind == "c" else _planet_suffix(s)
            for k in list(range(-sidebands, 0)) + list(range(1, sidebands + 1)):
                out.append((f"mesh{h}.sb{k:+d}{tag}", h, kind, k, s))
        for s in range(n_planet_sets if sidebands >= 1 else 0):
            for k in (-1, 1):
                for c in (-1, 1):
                    out.append((f"mesh{h}.sb{k:+d}{_planet_suffix(s)}{c:+d}c", h, "pc", (k, c), s))
    return out


def _family_suffixes(family: str, *, harmonics: int, sidebands: int, n_planet_sets: int,
                     bands_hz) -> list[str]:
    if family == "time":
        return list(TIME_FEATURES)
    if family == "bands":
        return [_band_name(lo, hi) for lo, hi in bands_hz]
    if family == "spectral":
        return list(_SPECTRAL)
    if family == "envelope":
        return list(_ENVELOPE)
    if family == "mesh":
        names = []
        lines = _mesh_lines(harmonics, sidebands, n_planet_sets)
        for h in range(1, harmonics + 1):
            names += [ln[0] for ln in lines if ln[1] == h]
            names.append(f"mesh{h}.ser")
        # the speed-normalised twins of the lines (not of the dimensionless ratios), in the lines' order
        return names + [f"{ln[0]}.{W2_SUFFIX}" for ln in lines]
    if family == "tsa":
        return list(INDICATORS)
    raise ConfigError("family", family, f"one of {FAMILIES}")


def feature_names(
    *,
    channels: Sequence[str],
    n_planet_sets: int = 0,
    sidebands: int = 3,
    harmonics: int = 3,
    bands_hz=DEFAULT_BANDS_HZ,
    families: Iterable[str] = FAMILIES,
) -> list[str]:
    """The feature columns that :func:`extract_features` writes, in order.

    Parameters
    ----------
    channels : sequence of str
        Channel names.
    n_planet_sets : int
        Planet sets in the kinematics (sideband suffixes ``p``, ``p2``, ...).
    sidebands : int
        K: sidebands at +-1..+-K orders.
    harmonics : int
        H: mesh harmonics 1..H.
    bands_hz : sequence of (lo, hi)
        Band edges, Hz.
    families : iterable of str
        The families computed (a subset of :data:`FAMILIES`; order ignored).

    Returns
    -------
    list of str
        :data:`SPEED_FEATURE` (``input.speed_rad_s``, every table has it),
        then ``{channel}.{feature}``, channel by channel, each channel's
        features in :data:`FAMILIES` order; the mesh family ends with the
        lines' speed-normalised twins ``{line}.w2``, in the lines' order.
        The shaft-encoder columns follow in a table that has them
        (:func:`planetvib.features.encoder_feature_names`).

    Examples
    --------
    >>> from planetvib.features import feature_names
    >>> feature_names(channels=["acc"], families=["time"])[:4]
    ['input.speed_rad_s', 'acc.mean', 'acc.rms', 'acc.std']
    >>> feature_names(channels=["acc"], n_planet_sets=1, sidebands=1, harmonics=1, families=["mesh"])[:6]
    ['input.speed_rad_s', 'acc.mesh1', 'acc.mesh1.sb-1c', 'acc.mesh1.sb+1c', 'acc.mesh1.sb-1p', 'acc.mesh1.sb+1p']
    >>> len(feature_names(channels=["acc"], n_planet_sets=1))  # every family, the defaults
    141
    """
    fams = set(families)
    unknown = fams - set(FAMILIES)
    if unknown:
        raise ConfigError("families", sorted(unknown), f"names from {FAMILIES}")
    out = [SPEED_FEATURE]
    for ch in channels:
        for fam in FAMILIES:
            if fam in fams:
                out += [f"{ch}.{s}" for s in _family_suffixes(fam, harmonics=harmonics, sidebands=sidebands,
                                                             n_planet_sets=n_planet_sets, bands_hz=bands_hz)]
    return out


# --- shaft encoders ----------------------------------------------------------------


def _encoder_windows(rt: np.ndarray, revs: int, angle_ok: np.ndarray, angle_start: np.ndarray) -> np.ndarray:
    """The analysis windows as (start, end) times in s of whole carrier revolutions, shape (W, 2):
    the revolutions the mesh family uses (``rt`` the revolution times of the order tracker, a window
    ``revs`` revolutions from ``angle_start``); NaN rows where a window has none (``angle_ok``)."""
    n_revs = len(rt) - 1
    b = np.clip(np.minimum(np.asarray(angle_start), n_revs - revs), 0, None)
    win = np.column_stack([rt[b], rt[b + revs]]).astype(np.float64)
    win[~np.asarray(angle_ok, dtype=bool)] = np.nan
    return win


def _add_pattern_labels(labels: dict) -> None:
    """Give a simulated run recorded before the pattern labels existed its ``pattern_*_um`` labels.

    The detector learns each planet set's in-phase and sequential
    eccentricity from them (``detect/_patterns.py``); a run simulated by an
    earlier planetvib has the planets' eccentricities and phases, from which
    :func:`planetvib.sim.pattern_labels_of_run` recomputes them exactly.  A
    user's recording (no planet labels) is left as it is.
    """
    if (vocab.LABEL_PATTERN_IN_PHASE_UM in labels or vocab.LABEL_PLANET_ECCENTRICITY_UM not in labels
            or vocab.LABEL_PLANET_PHASE_DEG not in labels):
        return
    from planetvib.sim import pattern_labels_of_run   # the simulation's geometry, only for simulated runs
    lab = pattern_labels_of_run(labels)
    if lab is not None:
        labels.update(lab)


def _input_encoder(recording, labels: Mapping[str, Any]):
    """The recording's encoder on the input member, or None.

    The one encoder on the member the ``input_member`` label names; without
    that label, the first of exactly two encoders (the rule that pairs the
    transmission error's encoders, :func:`_encoder_block`: the first
    ``--encoder`` on the command line is the input).
    """
    tracks = list((getattr(recording, "encoders", None) or {}).values())
    member = labels.get(LABEL_INPUT_MEMBER)
    if member:
        on_input = [t for t in tracks if t.member == member]
        return on_input[0] if len(on_input) == 1 else None
    return tracks[0] if len(tracks) == 2 else None


def _nominal_speed(kin, labels: Mapping[str, Any]) -> float:
    """The input speed the user gave, rad/s (magnitude): the kinematics' ``input_hz`` (the labels'
    ``speed_rad_s``, or a preset's at ``speed_rad_s``) times 2 pi, else the label ``speed_rad_s``; NaN
    when neither is known."""
    if kin is not None and kin.input_hz:
        return 2.0 * math.pi * kin.input_hz
    try:
        v = abs(float(labels.get(LABEL_SPEED_RAD_S)))
    except (TypeError, ValueError):
        return math.nan
    return v if math.isfinite(v) and v > 0 else math.nan


def _input_speed(spans: np.ndarray, *, encoder, plan, revs: int | None, on_revs: np.ndarray | None, kin,
                 tacho_edges, nominal: float) -> tuple[np.ndarray, dict[str, int]]:
    """The input member's mean angular speed over each window, rad/s, and how many windows each source gave.

    ``omega = (theta(t1) - theta(t0)) / (t1 - t0)`` over the window's span ``spans[w] = (t0, t1)`` (s):
    its whole carrier revolutions where it has them (the span its mesh lines come from), else its raw
    samples.  Per window, the first source that covers it:

    1. the input encoder (``encoder``): theta(t) interpolated linearly between its edges (edge i at
       ``2 pi i / N``), over a span within its edges and without a missed edge (``_encoder._covered``);
       the end points are known to a fraction of a mark, so the error is below ``1 / (N R)`` for a span
       of R input revolutions (1e-4 for a 1024-line ring 1 over 4 carrier revolutions of the paper set),
       and a constant speed reads exactly;
    2. the tachometer, once per input revolution (``features/_tracking.py``): over whole carrier
       revolutions of the order tracker's plan, ``2 pi revs / (carrier_per_input (t1 - t0))`` (the plan
       pulse times, so this is the pulse rate the spline gives, not the kinematic ratio's guess); over
       other spans (no kinematics, or a window of seconds without whole carrier revolutions) the whole
       input revolutions between the first and the last pulse inside the span (at least two pulses);
    3. ``nominal``, the speed the user gave (:func:`_nominal_speed`), else NaN.
    """
    W = spans.shape[0]
    speed = np.full(W, np.nan)
    sources: dict[str, int] = {}
    finite = np.isfinite(spans).all(axis=1)
    safe = np.where(finite[:, None], spans, 0.0)
    dt = safe[:, 1] - safe[:, 0]
    finite &= dt > 0

    def take(name, mask, values):
        mask = mask & np.isnan(speed) & np.isfinite(values)
        if mask.any():
            speed[mask] = values[mask]
            sources[name] = int(np.count_nonzero(mask))

    with np.errstate(divide="ignore", invalid="ignore"):
        if encoder is not None and encoder.n_edges >= 3:
            ok = finite & _covered(encoder, np.where(finite[:, None], spans, np.nan))
            theta = np.interp(safe, encoder.times, np.arange(encoder.n_edges) * (2 * np.pi / encoder.lines_per_rev))
            take(f"encoder {encoder.name}", ok, (theta[:, 1] - theta[:, 0]) / dt)
        if plan is not None and plan.source == "tacho" and on_revs is not None and kin.carrier_per_input:
            take("tachometer", finite & on_revs, 2 * np.pi * revs / (kin.carrier_per_input * dt))
        if tacho_edges is not None and tacho_edges.size >= 2:
            first = np.searchsorted(tacho_edges, safe[:, 0], side="left")  # the first pulse in the span
            last = np.searchsorted(tacho_edges, safe[:, 1], side="right") - 1  # the last one
            enough = finite & (last - first >= 1)
            f, l_ = np.where(enough, first, 0), np.where(enough, last, 1)
            take("tachometer", enough, 2 * np.pi * (l_ - f) / (tacho_edges[l_] - tacho_edges[f]))
    if math.isfinite(nominal):
        take("nominal", np.ones(W, dtype=bool), np.full(W, nominal))
    missing = int(np.count_nonzero(np.isnan(speed)))
    if missing:
        sources["none"] = missing
    return speed, sources


def _encoder_block(recording, labels: dict, kin, windows: np.ndarray | None,
                   speed: np.ndarray | None = None) -> EncoderFeatures:
    """The encoder families (``enc.<name>.ias.*``, ``te.<in>-<out>.*``) of one recording's windows.

    Each member's rotation frequency comes from the labels (``<member>_hz``,
    a simulated run) or else from the encoder's own mean edge rate over the
    recording (edges per second / lines): only the ratios to the carrier and
    between the two encoders are used (:func:`planetvib.features.encoder_features`).
    The transmission error pairs the encoder on the ``input_member`` label
    with the other one; a recording without that label and with exactly two
    encoders takes the first as the input (``--encoder`` order on the CLI).
    """
    tracks = list((getattr(recording, "encoders", None) or {}).values())
    if not tracks:
        reason = "the recording has no shaft encoders"
        return EncoderFeatures(columns={}, skipped={fam: reason for fam in ENCODER_FAMILIES})
    if kin is None or windows is None:
        reason = ("no kinematics: the encoder features are lines at carrier orders, so they need the "
                  "kinematics (from the labels, or mesh_hz, carrier_hz and planet_hz given)")
        return EncoderFeatures(columns={}, skipped={fam: reason for fam in ENCODER_FAMILIES})
    member_hz = {}
    for t in tracks:
        v = labels.get(member_hz_label(t.member))
        if v is None and t.n_edges >= 2 and t.times[-1] > t.times[0]:
            v = (t.n_edges - 1) / (t.times[-1] - t.times[0]) / t.lines_per_rev
        if v is not None and math.isfinite(float(v)) and float(v) > 0:
            member_hz[t.member] = float(v)
    usable = [t for t in tracks if t.member in member_hz]
    input_member = labels.get(LABEL_INPUT_MEMBER)
    if not input_member and len(usable) == 2:
        input_member = usable[0].member
    pair = encoder_pair(usable, input_member=input_member)
    return encoder_features(usable, kinematics=kin, windows=windows, member_hz=member_hz,
                            input_name=pair and pair[0], output_name=pair and pair[1], speed_rad_s=speed)


# --- validation -----------------------------------------------------------------


def _whole(name: str, value: Any, minimum: int, expected: str, hint: str | None = None) -> int:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ConfigError(name, value, expected, hint) from None
    if not (math.isfinite(v) and v == round(v) and v >= minimum):
        raise ConfigError(name, value, expected, hint)
    return int(round(v))


def _check_finite(path, names: list[str], x: np.ndarray, fs: float) -> None:
    bad = ~np.isfinite(x)
    if not bad.any():
        return
    parts = []
    for c in np.flatnonzero(bad.any(axis=0)):
        rows = np.flatnonzero(bad[:, c])
        parts.append(f"{names[c]}: {rows.size} NaN/Inf samples, the first at sample {rows[0]} "
                     f"(t = {rows[0] / fs:.6g} s)")
    raise RecordingError(path, "non-finite samples (features are undefined): " + "; ".join(parts)
                         + "; select other channels (channels=...) or repair the file")


def _label_value(v: Any) -> Any:
    if v is None or isinstance(v, (str, bool, int, float)):
        return v
    if isinstance(v, np.generic):
        return v.item()
    try:
        return json.dumps(v, sort_keys=True, default=str)
    except (TypeError, ValueError):
        return str(v)


# --- the families ---------------------------------------------------------------


def fast_length(n: int) -> int:
    """Largest length <= n whose prime factors are all 2, 3 or 5.

    pocketfft is fastest on such lengths: near 12 000 samples a 5-smooth
    length transforms 1.7x faster than 11907 = 3^5 7^2 and 40x faster than
    11964 = 2^2 3 997.  The loss is at most ~3 % of the window near 10^4
    samples.
    """
    for m in range(int(n), 0, -1):
        k = m
        for p in (2, 3, 5):
            while k % p == 0:
                k //= p
        if k == 1:
            return m
    return 1


@functools.lru_cache(maxsize=16)
def _spectral_setup(n: int, fs: float, bands_hz: tuple):
    """Constants of the spectral families for windows of n samples at fs Hz (cached)."""
    freqs = np.fft.rfftfreq(n, 1.0 / fs)
    lo = np.searchsorted(freqs, np.array([b[0] for b in bands_hz], dtype=np.float64), side="left")
    hi = np.searchsorted(freqs, np.array([b[1] for b in bands_hz], dtype=np.float64), side="left")
    nper = SK_NPERSEG
    while nper > 8 and 2 * nper > n:
        nper //= 2
    if 2 * nper > n:
        nper = 0  # too short for two frames: no spectral kurtosis
    f_sk = np.fft.rfftfreq(nper, 1.0 / fs)[2:nper // 2] if nper else None
    return freqs, lo, hi, nper, f_sk


#: pocketfft transforms this many float32 rows at once in SIMD lanes; a batch
#: with fewer left over transforms those one by one, 3.7x slower per row
FFT_LANES = 4


def _rows_fft(fn, a: np.ndarray, **kw) -> np.ndarray:
    """``fn(a, axis=-1, **kw)`` (scipy.fft.rfft or irfft) of the rows of a 2-D batch, padded with zero rows
    to a multiple of :data:`FFT_LANES` rows (the last chunk of a file), the padding dropped."""
    b = a.shape[0]
    pad = -b % FFT_LANES
    if a.ndim != 2 or pad == 0 or b == 0:
        return fn(a, axis=-1, **kw)
    full = np.zeros((b + pad, a.shape[1]), dtype=a.dtype)
    full[:b] = a
    kw.pop("overwrite_x", None)
    return fn(full, axis=-1, overwrite_x=True, **kw)[:b]


def _real_view(z: np.ndarray) -> np.ndarray:
    """A C-contiguous complex array (..., m) as its real numbers (..., 2m), no copy (what the kernels take)."""
    z = np.ascontiguousarray(z)
    return z.view(np.float32 if z.dtype == np.complex64 else np.float64)


def _spectral_raw(xt: np.ndarray, fs: float, bands_hz, stats: np.ndarray | None = None) -> np.ndarray:
    """What the bands, spectral and envelope families need of a (B, n) batch: (B, nb + 12).

    Columns: the nb band powers, total power, centroid, spread
    (:func:`_kernels.hann_power_stats`); the spectral kurtosis' max, its bin
    and mean (:func:`_kernels.sk_stats`, NaN for windows too short);
    envelope mean, std, kurtosis (:func:`_kernels.envelope_stats`); envelope
    spectrum peak, its frequency, centroid (:func:`_kernels.hann_peak_stats`).
    :func:`_spectral_columns` names them.

    Three real FFTs of length n per row: the signal (its Hann spectrum taken
    from the plain one by a three-tap convolution in ``_kernels``), the
    inverse that gives its Hilbert transform, and the envelope; plus the
    STFT of the spectral kurtosis (of the plain frames, Hann-windowed by the
    same three-tap convolution).  The mean is removed by leaving out the DC
    bin, which is exact for everything computed from the spectra.
    ``stats``: the batch's :func:`_kernels.time_stats`, if already computed
    (the envelope needs each row's mean and largest magnitude).

    These FFTs run in single precision (``scipy.fft`` on float32, twice as
    fast as float64): a relative error near 1e-7, far below what a band
    power, a centroid or an envelope statistic can use; powers below ~1e-10
    of a window's total are rounding noise.  The time statistics and the
    kinematic families stay in double precision.
    """
    b, n = xt.shape
    freqs, band_lo, band_hi, nper, f_sk = _spectral_setup(n, fs, bands_hz)
    nb = len(bands_hz)
    out = np.empty((b, nb + 12))
    x32 = xt if xt.dtype == np.float32 else xt.astype(np.float32)
    if stats is None:
        stats = _kernels.time_stats(x32)
    X = _rows_fft(scipy.fft.rfft, x32)
    # H: the Hilbert spectrum, -i X without DC and Nyquist (the analytic
    # signal of scipy.signal.hilbert, with one real inverse FFT instead of a
    # complex one), written by the same pass that sums the power spectrum
    H = np.empty_like(X)
    out[:, : nb + 3] = _kernels.hann_power_stats(_real_view(X), n, freqs, band_lo, band_hi, _real_view(H))
    if nper:
        count = n // nper
        frames = x32[:, : count * nper].reshape(b, count, nper)  # a view: no copy
        # each frame's own mean is not removed: DC and the bin next to it,
        # where the window leaks it, are left out of the spectral kurtosis
        out[:, nb + 3: nb + 6] = _kernels.sk_stats(_real_view(scipy.fft.rfft(frames, axis=-1)), 2, nper // 2, True)
    else:
        out[:, nb + 3: nb + 6] = np.nan
    env, out[:, nb + 6: nb + 9] = _kernels.envelope_stats(x32, _rows_fft(scipy.fft.irfft, H, n=n, overwrite_x=True),
                                                          stats[:, 0], stats[:, 3])
    # the kernel takes the DC bin as 0; bins 0 and 1 hold the window's
    # leakage of the mean: the peak is sought from bin 2
    if n // 2 + 1 > 2:
        out[:, nb + 9:] = _kernels.hann_peak_stats(_real_view(_rows_fft(scipy.fft.rfft, env, overwrite_x=True)), n,
                                                   freqs, 2)
    else:
        out[:, nb + 9:] = np.nan
    return out


def _spectral_columns(raw: np.ndarray, n: int, fs: float, bands_hz) -> dict[str, np.ndarray]:
    """The named columns of the bands, spectral and envelope families from :func:`_spectral_raw` (..., nb + 12)."""
    f_sk = _spectral_setup(n, fs, bands_hz)[4]
    nb = len(bands_hz)
    out: dict[str, np.ndarray] = {}
    for j, (lo, hi) in enumerate(bands_hz):
        out[_band_name(lo, hi)] = raw[..., j] if lo < fs / 2 else np.full(raw.shape[:-1], np.nan)
    out["centroid_hz"] = raw[..., nb + 1]
    out["spread_hz"] = raw[..., nb + 2]
    out["sk_max"] = raw[..., nb + 3]
    kb = raw[..., nb + 4]
    ok = np.isfinite(kb)
    out["sk_max_hz"] = (np.where(ok, f_sk[np.where(ok, kb, 0).astype(np.int64)], np.nan) if f_sk is not None
                        else np.full(kb.shape, np.nan))
    out["sk_mean"] = raw[..., nb + 5]
    for i, k in enumerate(_ENVELOPE):
        out[k] = raw[..., nb + 6 + i]
    return out


@dataclass(frozen=True, eq=False)
class _MeshPlan:
    """The lines of the mesh family for one geometry: computed once per recording."""

    names: tuple[str, ...]  # the named columns (without the .ser ones)
    key: tuple[float, ...]  # every fitted line, cycles per sample (named first, then cross terms)
    n_named: int
    above: np.ndarray  # named lines above the order tracker's passband
    centre: np.ndarray  # per harmonic: index of mesh{h}
    sideband_sets: tuple[np.ndarray, ...]  # per harmonic: indices of its named sidebands
    n: int
    orders: np.ndarray  # every fitted line, carrier orders
    resolution: float  # orders per bin


def _mesh_plan(n: int, spr: int, kin: Kinematics, harmonics: int, sidebands: int,
               max_order: float) -> _MeshPlan:
    """Besides the named lines, the fit holds the cross-modulation lines
    ``h M +- 1 +- k P`` for k >= 2 (carrier order 1 and planet order P
    together: what amplitude modulation at the carrier and modulation at the
    planet make jointly, with amplitude ~ m/2 times the planet sideband's;
    for k = 1 they are the named ``sb{+-1}p{+-1}c`` lines).  They are not
    reported; left out, they would leak into the named lines they sit next
    to (for the paper set P = 3.889, so P - 1 is 0.11 orders, under half a
    bin of a 4-revolution window, from the third carrier sideband)."""
    lines = _mesh_lines(harmonics, sidebands, len(kin.planet_hz))
    m_order = kin.mesh_order
    p_orders = kin.planet_orders
    def order(h, kind, k, s):
        if kind == "c":
            return h * m_order + k
        if kind == "p":
            return h * m_order + k * p_orders[s]
        if kind == "pc":
            return h * m_order + k[0] * p_orders[s] + k[1]
        return h * m_order

    named = np.array([order(h, kind, k, s) for _, h, kind, k, s in lines])
    cross = [h * m_order + sc + sp * k * p for h in range(1, harmonics + 1) for p in p_orders
             for k in range(2, sidebands + 1) for sc in (-1.0, 1.0) for sp in (-1.0, 1.0)]
    orders = np.concatenate([named, np.array(cross, dtype=np.float64)])
    centre = np.array([i for i, ln in enumerate(lines) if ln[2] == "mesh"])
    sets = tuple(np.array([i for i, ln in enumerate(lines) if ln[1] == h and ln[2] in ("c", "p")], dtype=np.int64)
                 for h in range(1, harmonics + 1))
    return _MeshPlan(names=tuple(ln[0] for ln in lines), key=tuple(float(v) for v in orders / spr),
                     n_named=named.size, above=named > max_order * (1 + 1e-9), centre=centre, sideband_sets=sets, n=n,
                     orders=orders, resolution=spr / n)


def _mesh_coef(plan: _MeshPlan, X: np.ndarray) -> tuple[np.ndarray, np.ndarray, list]:
    """The line fit's coefficients (B, 1 + 2G) and groups from rffts X of angle windows; and the
    fit's warnings (merged named lines) to re-raise with the file name."""
    coef, groups, merged, lost = _hann_fit_rfft(X, plan.n, plan.key)
    # a line the fit cannot resolve is NaN: worth a warning if it is a named line, not if a nuisance line
    merged = [m for m in merged if min(m) < plan.n_named]
    lost = [i for i in lost if i < plan.n_named]
    caught: list = []
    if merged or lost:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            _fit_warnings(plan.orders, merged, lost, plan.resolution, stacklevel=2, longer=_longer(plan))
    return coef, groups, list(caught)


def _longer(plan: _MeshPlan) -> str:
    """What to do about lines a window cannot resolve: the fix, naming the option."""
    return f"use windows of more than {round(1 / plan.resolution):d} carrier revolutions (window_revs=)"


def _nan_reasons(plan: _MeshPlan, groups: np.ndarray, passband_hz: float, max_order: float) -> dict[str, str]:
    """Why each named mesh line that is NaN in every window is NaN: above the tracker's passband, or
    not resolved by the window (``groups`` -1)."""
    out = {}
    for i, name in enumerate(plan.names):
        if plan.above[i]:
            out[name] = (f"order {plan.orders[i]:.4g} lies above the order tracker's passband "
                         f"({passband_hz:.6g} Hz, order {max_order:.4g} at the fastest revolution)")
        elif groups[i] < 0:
            out[name] = (f"order {plan.orders[i]:.4g} cannot be resolved from its neighbours in windows of "
                         f"{round(1 / plan.resolution):d} carrier revolutions (resolution {plan.resolution:g} "
                         f"orders); {_longer(plan)}")
    return out


def _mesh_finish(plan: _MeshPlan, coef: np.ndarray, groups: np.ndarray) -> np.ndarray:
    """(B, named + H) amplitudes then sideband ratios, from the fit's coefficients (NaN rows stay NaN)."""
    amp = _amplitudes(coef, groups)[:, : plan.n_named]
    amp[:, plan.above] = np.nan
    out = np.empty((amp.shape[0], plan.n_named + len(plan.sideband_sets)))
    out[:, : plan.n_named] = amp
    with np.errstate(invalid="ignore", divide="ignore"):
        for h, idx in enumerate(plan.sideband_sets):
            # Sideband energy ratio after Hanna et al. (2011), "Detection of
            # wind turbine gear tooth defects using sideband energy ratio",
            # China Wind Power: sum of sideband amplitudes over the mesh line's.
            centre = amp[:, plan.centre[h]]
            out[:, plan.n_named + h] = np.where(centre > 0, amp[:, idx].sum(axis=-1) / centre, np.nan)
    return out


def _mesh_apply(plan: _MeshPlan, X: np.ndarray) -> tuple[np.ndarray, list]:
    """(B, named + H) amplitudes then sideband ratios, from rffts X of angle windows; and the
    fit's warnings (merged named lines) to re-raise with the file name."""
    coef, groups, caught = _mesh_coef(plan, X)
    return _mesh_finish(plan, coef, groups), caught


def _mesh_family(X: np.ndarray, n: int, spr: int, kin: Kinematics, harmonics: int, sidebands: int,
                 max_order: float) -> tuple[dict[str, np.ndarray], int, list]:
    """The mesh family's columns from the rffts X (B, n // 2 + 1) of angle windows of n samples.

    Returns the columns, the number of named lines above ``max_order``
    (NaN) and the fit's warnings; see :func:`_mesh_plan` for the fit.
    """
    plan = _mesh_plan(n, spr, kin, harmonics, sidebands, max_order)
    block, caught = _mesh_apply(plan, X)
    names = list(plan.names) + [f"mesh{h}.ser" for h in range(1, harmonics + 1)]
    return {k: block[:, i] for i, k in enumerate(names)}, int(plan.above.sum()), caught


# --- the entry point -------------------------------------------------------------


def extract_features(
    recording,
    *,
    kinematics: Kinematics | None = None,
    window_revs: float = 4.0,
    window_s: float | None = None,
    sidebands: int = 3,
    channels: Sequence[str] | str | None = None,
    harmonics: int = 3,
    bands_hz=DEFAULT_BANDS_HZ,
    samples_per_rev: int | None = None,
    labels: Mapping[str, Any] | None = None,
) -> pd.DataFrame:
    """Features of every analysis window and channel of a recording.

    Parameters
    ----------
    recording : planetvib.data.Recording
        The signal (channel units), sample rate (Hz), tachometer and labels.
    kinematics : Kinematics, optional
        The gear set's frequencies.  Default: from the labels
        (:meth:`Kinematics.from_labels`); without them the kinematic families
        (mesh, tsa) are skipped and ``df.attrs["families"]`` says why.
    window_revs : float
        Window length in whole carrier revolutions (a whole number >= 1;
        default 4).  Ignored when ``window_s`` is given.
    window_s : float, optional
        Window length, s, instead of revolutions.
    sidebands : int
        K >= 0: sidebands at +-1..+-K carrier orders and planet orders.
    channels : sequence of str or str, optional
        Channels to use; all by default.
    harmonics : int
        H >= 1: mesh harmonics 1..H (default 3).
    bands_hz : sequence of (lo, hi)
        Band edges, Hz (default :data:`DEFAULT_BANDS_HZ`).
    samples_per_rev : int, optional
        Samples per carrier revolution for order tracking; see
        :func:`order_track`.
    labels : mapping, optional
        Labels that update the recording's own (from a dataset manifest or a
        user's labels CSV); used for the label columns and, when
        ``kinematics`` is None, for the kinematics.

    Returns
    -------
    pandas.DataFrame
        One row per window: ``file`` (str), ``window`` (int, from 0),
        ``t_start_s`` (s from the first sample), the labels (scalars as they
        are, lists and dicts as JSON strings; a label whose name clashes with
        a column is prefixed ``label.``), then the features, named as
        :func:`feature_names` gives them: first ``input.speed_rad_s``, the
        input member's mean speed over the window (rad/s, a magnitude; from
        the input encoder, else the tachometer, else the nominal speed, else
        NaN: :func:`_input_speed`), and beside every mesh line its twin
        ``<line>.w2``, the line over that speed squared; then the encoder
        families, whose IAS lines have twins ``<line>.w1`` (the line over the
        speed).  ``df.attrs`` holds ``families``
        (``{"computed": [...], "skipped": {family: reason}}``),
        ``kinematics`` (dict or None), ``order_tracking`` (``"tacho"``,
        ``"nominal"`` or None), ``windows`` (how they were cut), ``speed``
        (``{"feature": "input.speed_rad_s", "sources": {source: windows}}``,
        sources ``"encoder <name>"``, ``"tachometer"``, ``"nominal"``,
        ``"none"``) and ``features`` (the feature column names, in order).

    Raises
    ------
    ConfigError
        If an argument is out of range: ``window_revs`` not a whole number of
        revolutions >= 1 (windows shorter than one carrier revolution),
        ``window_s`` shorter than a carrier revolution, unknown channel.
    RecordingError
        If a selected channel has NaN or Inf samples (the message says where),
        the sample rate is below twice the mesh frequency (it says both), or
        the recording is shorter than one window.

    Warns
    -----
    UserWarning
        When no kinematics and no ``window_s`` are given (windows of 1 s
        are used), when a tachometer cannot be used, when lines lie above
        the order tracker's passband or cannot be resolved by the window
        (NaN; ``df.attrs["families"]["nan"]`` gives each one's reason), and
        when the mesh order is not an integer (the TSA over the carrier
        revolution smears it).

    Examples
    --------
    Two seconds of a synthetic channel: a mesh line of 0.2 at carrier order
    40, its first carrier sideband (order 41) of 0.05 and a planet sideband
    (order 40 + 3.5) of 0.03.  With the kinematics given, the windows are 4
    carrier revolutions (0.8 s: two windows), and each line reads its
    amplitude:

    >>> import numpy as np
    >>> from planetvib.data import Recording
    >>> from planetvib.features import Kinematics, extract_features
    >>> fs = 5120.0
    >>> t = np.arange(int(2 * fs)) / fs
    >>> x = (0.2 * np.cos(2 * np.pi * 200.0 * t) + 0.05 * np.cos(2 * np.pi * 205.0 * t)
    ...      + 0.03 * np.cos(2 * np.pi * 217.5 * t))
    >>> rec = Recording(path="run.csv", sample_rate=fs, channels=["acc"], units=["m/s^2"], samples=x[:, None])
    >>> kin = Kinematics(mesh_hz=200.0, carrier_hz=5.0, planet_hz=(17.5,), input_hz=20.0)
    >>> df = extract_features(rec, kinematics=kin)
    >>> print(df[["window", "t_start_s", "acc.mesh1", "acc.mesh1.sb+1c", "acc.mesh1.sb+1p"]].round(3).to_string())
       window  t_start_s  acc.mesh1  acc.mesh1.sb+1c  acc.mesh1.sb+1p
    0       0        0.0        0.2             0.05             0.03
    1       1        0.8        0.2             0.05             0.03
    >>> round(float(df["input.speed_rad_s"][0]), 2), df.attrs["speed"]["sources"]
    (125.66, {'nominal': 2})
    >>> df.attrs["order_tracking"], df.attrs["windows"]["kind"], df.attrs["families"]["computed"]
    ('nominal', 'revolutions', ['time', 'bands', 'spectral', 'envelope', 'mesh', 'tsa'])
    >>> df.attrs["families"]["skipped"]["te"]
    'the recording has no shaft encoders'
    """
    return _extract(recording, kinematics=kinematics, window_revs=window_revs, window_s=window_s,
                    sidebands=sidebands, channels=channels, harmonics=harmonics, bands_hz=bands_hz,
                    samples_per_rev=samples_per_rev, labels=labels)


def _bands(bands_hz) -> tuple:
    """``bands_hz`` as a tuple of float pairs ``(lo, hi)`` with ``0 <= lo < hi``, finite; else one ConfigError."""
    expected = "(lo, hi) pairs in Hz with 0 <= lo < hi, both finite"
    if isinstance(bands_hz, (str, bytes)) or not isinstance(bands_hz, (list, tuple)):
        raise ConfigError("bands_hz", bands_hz, expected)
    out = []
    for b in bands_hz:
        if (isinstance(b, (str, bytes)) or not isinstance(b, (list, tuple)) or len(b) != 2
                or any(isinstance(v, bool) or not isinstance(v, (int, float, np.floating, np.integer)) for v in b)):
            raise ConfigError("bands_hz", bands_hz, expected)
        lo, hi = float(b[0]), float(b[1])
        if not (math.isfinite(lo) and math.isfinite(hi) and 0 <= lo < hi):
            raise ConfigError("bands_hz", bands_hz, expected)
        out.append((lo, hi))
    return tuple(out)


# --- the steps of the extraction ---------------------------------------------------

#: why the kinematic families are skipped when there are no kinematics
_NO_KINEMATICS = ("no kinematics: none in the labels and none given (mesh_hz, carrier_hz and planet_hz, "
                  "or preset= and speed_rad_s)")


def _check_recording(recording) -> None:
    """Refuse anything that lacks what the extraction reads of a Recording."""
    for attr in ("samples", "sample_rate", "channels", "labels", "path"):
        if not hasattr(recording, attr):
            raise ConfigError("recording", type(recording).__name__, "a planetvib.data.Recording")


def _channel_names(recording, channels) -> list[str]:
    """The channels selected (``channels``: a name, a list of names, or None for all), checked."""
    if channels is None:
        names = list(recording.channels)
    else:
        if not isinstance(channels, (str, list, tuple)):
            raise ConfigError("channels", channels, "a channel name or a list of channel names")
        names = [channels] if isinstance(channels, str) else list(channels)
        for nm in names:
            if nm not in recording.channels:
                raise ConfigError("channels", nm, f"one of {list(recording.channels)}", hint=f"in {recording.path}")
    if not names:
        raise ConfigError("channels", channels, "at least one channel")
    return names


def _channel_samples(recording, names: list[str], fs: float) -> tuple[np.ndarray, np.ndarray]:
    """The selected channels as (n, C) float64 and as (C, n) float32 rows; refuses too few or non-finite samples."""
    path = recording.path
    cidx = [list(recording.channels).index(nm) for nm in names]
    x = np.asarray(recording.samples, dtype=np.float64)
    if cidx != list(range(x.shape[1])):
        x = x[:, cidx]
    n = x.shape[0]
    if n < 4:
        raise RecordingError(path, f"holds {n} sample(s), fewer than one analysis window")
    # The table is computed in single precision: the values of our
    # recordings are float32 already (MCAP stores float32), a sensor's
    # resolution is coarser still, and half the bytes make the resampling
    # and the FFTs about twice as fast.  Every sum and moment accumulates in
    # float64.  The one pass that makes the float32 rows also checks that
    # every sample is finite.
    raw, finite = _kernels.rows_float32(x)
    if not finite:
        _check_finite(path, names, x, fs)
    return x, raw


def _tachometer(recording) -> tuple[Any, tuple[float, float] | None]:
    """The recording's tachometer (numeric: contiguous float64) and its (min, max); refuses NaN/Inf samples."""
    tacho = getattr(recording, "tacho", None)
    tacho_range = None
    if tacho is not None:
        t_arr = np.asarray(tacho)
        if t_arr.dtype.kind in "fiub" and t_arr.size:
            # one pass over the (long) tachometer for its finiteness and the
            # extremes that set its threshold
            tacho = np.ascontiguousarray(t_arr, dtype=np.float64).ravel()
            lo, hi, finite = _kernels.min_max_finite(tacho)
            tacho_range = (float(lo), float(hi))
        else:
            finite = bool(np.all(np.isfinite(tacho)))
        if not finite:
            raise RecordingError(recording.path, "the tachometer has NaN/Inf samples; repair it or drop it")
    return tacho, tacho_range


def _labels_and_kinematics(recording, labels, kinematics) -> tuple[dict, Kinematics | None]:
    """The recording's labels updated by ``labels`` (pattern labels added); the kinematics given, or the labels'."""
    all_labels = dict(recording.labels or {})
    if labels:
        all_labels.update(labels)
    _add_pattern_labels(all_labels)
    kin = kinematics if kinematics is not None else Kinematics.from_labels(all_labels)
    if kin is not None and not isinstance(kin, Kinematics):
        raise ConfigError("kinematics", type(kin).__name__, "a planetvib.features.Kinematics or None")
    return all_labels, kin


@dataclass(eq=False)
class _Windows:
    """How a recording is cut into analysis windows, and, with kinematics, their whole carrier revolutions."""

    count: int  # W
    starts: np.ndarray  # the first sample of each time window
    length: int  # samples of every time window (5-smooth)
    t_start: np.ndarray  # s
    attrs: dict  # df.attrs["windows"]
    hop: int | None = None  # samples between window starts: windows of seconds only
    plan: Any = None  # the order tracker's plan (_tracking._AnglePlan), with kinematics
    revs: int | None = None  # whole carrier revolutions per window of the kinematic families
    angle_ok: np.ndarray | None = None  # which windows hold them
    angle_start: np.ndarray | None = None  # the first of them, per window


def _window_request(path, fs: float, kin, window_revs, window_s) -> tuple[Any, int | None]:
    """``(window_s, revs)``: 1 s without kinematics (with a warning), else ``window_revs`` unless window_s is given.

    Refuses a sample rate below twice the mesh frequency.
    """
    revs = None
    if kin is None:
        if window_s is None:
            window_s = DEFAULT_WINDOW_S
            warnings.warn(f"{path}: no kinematics, so no windows of {window_revs:g} carrier revolutions: "
                          f"windows of {window_s:g} s used instead (pass window_s=)", UserWarning, stacklevel=4)
        return window_s, revs
    if fs < 2.0 * kin.mesh_hz:
        raise RecordingError(path, f"sample rate {fs:g} Hz is below twice the mesh frequency "
                                   f"({kin.mesh_hz:g} Hz, so at least {2 * kin.mesh_hz:g} Hz is needed): "
                                   f"the mesh harmonics cannot be measured; check mesh_hz (or preset= and "
                                   f"speed_rad_s), or use a recording sampled faster")
    if window_s is None:
        revs = _whole("window_revs", window_revs, 1, "a whole number of carrier revolutions >= 1",
                      hint="windows shorter than one carrier revolution hold no TSA and cannot resolve "
                           "carrier sidebands")
    return window_s, revs


def _second_windows(path, fs: float, n: int, kin, window_s) -> _Windows:
    """Windows that start every ``window_s`` seconds, each its first :func:`fast_length` samples."""
    try:
        ws = float(window_s)
    except (TypeError, ValueError):
        raise ConfigError("window_s", window_s, "a window length in s > 0") from None
    if not (math.isfinite(ws) and ws > 0):
        raise ConfigError("window_s", window_s, "a window length in s > 0")
    if kin is not None and ws * kin.carrier_hz < 1.0:
        raise ConfigError("window_s", window_s, f"a window of at least one carrier revolution "
                                                f"({1 / kin.carrier_hz:.4g} s at {kin.carrier_hz:g} Hz)",
                          hint="use window_revs= or a longer window_s")
    hop = int(round(ws * fs))
    if hop < 4:
        raise ConfigError("window_s", window_s, f"a window of at least 4 samples ({4 / fs:g} s)")
    # the time families use the first fast_length(hop) samples (a fast FFT length, at most ~3 % fewer)
    length = fast_length(hop)
    n_windows = n // hop
    if n_windows < 1:
        raise RecordingError(path, f"is {n / fs:.4g} s long, shorter than one window of {ws:g} s")
    starts = np.arange(n_windows) * hop
    return _Windows(count=n_windows, starts=starts, length=length, t_start=starts / fs,
                    attrs={"kind": "seconds", "window_s": ws, "time_samples": length}, hop=hop)


def _order_tracking(path, x: np.ndarray, fs: float, kin, tacho, tacho_rate, samples_per_rev, tacho_range):
    """The order tracker's plan of the recording (:func:`_plan_angle`), its warnings re-raised with the file."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            plan, _ = _plan_angle(x, sample_rate=fs, kinematics=kin, tacho=tacho, tacho_rate=tacho_rate,
                                  samples_per_rev=samples_per_rev, tacho_smoothing=9, threshold=None,
                                  stacklevel=2, tacho_range=tacho_range)
        except RecordingError as exc:
            raise RecordingError(path, exc.problem) from None
    for w in caught:
        warnings.warn(f"{path}: {w.message}", w.category, stacklevel=4)
    return plan


def _revolution_windows(path, fs: float, n: int, kin, plan, revs: int) -> _Windows:
    """Windows of ``revs`` whole carrier revolutions; the time families take the raw samples they span."""
    rt = plan.rev_times_s
    n_windows = plan.n_revs // revs
    if n_windows < 1:
        raise RecordingError(path, f"holds {plan.n_revs} whole carrier revolutions "
                                   f"({n / fs:.4g} s at about {kin.carrier_hz:g} Hz), fewer than one "
                                   f"window of {revs}; use a smaller window_revs")
    bounds = rt[np.arange(n_windows + 1) * revs]
    first = np.ceil(bounds[:-1] * fs - 1e-9).astype(np.int64)
    last = np.ceil(bounds[1:] * fs - 1e-9).astype(np.int64)
    # the spans differ by a few samples when the speed varies: all are cut to the shortest
    length = fast_length(int(min(np.min(last - first), n - first.max())))
    return _Windows(count=n_windows, starts=first, length=length, t_start=bounds[:-1],
                    attrs={"kind": "revolutions", "window_revs": revs, "time_samples": length}, plan=plan,
                    revs=revs, angle_ok=np.ones(n_windows, dtype=bool), angle_start=np.arange(n_windows) * revs)


def _revolutions_of_seconds(win: _Windows, fs: float, kin, plan, window_s) -> None:
    """Give windows of seconds the whole carrier revolutions the kinematic families use (in place)."""
    rt = plan.rev_times_s
    t0 = win.starts / fs
    t1 = (win.starts + win.hop) / fs
    b = np.searchsorted(rt, t0 - 1e-12, side="left")
    e = np.searchsorted(rt, t1 + 1e-12, side="right") - 1
    counts = e - b
    # A window of T s holds floor(T f) or floor(T f) - 1 whole
    # revolutions, depending on where it starts: take the smaller
    # count of the typical windows, so that all of them have the
    # kinematic features; only windows with fewer (before the first
    # tachometer pulse, or slower) get NaN.
    typical = int(np.median(counts))
    revs = int(np.min(counts[counts >= typical - 1]))
    if revs < 1:
        raise ConfigError("window_s", window_s, f"windows of at least two carrier revolutions "
                                                f"({2 / kin.carrier_hz:.4g} s)",
                          "a window of T s that starts mid-revolution holds only floor(T f_c) - 1 whole "
                          "revolutions; or use window_revs=")
    win.plan, win.revs, win.angle_start = plan, revs, b
    win.angle_ok = (counts >= revs) & (b + revs <= plan.n_revs)
    win.attrs["window_revs"] = revs


@dataclass(frozen=True, eq=False)
class _KinematicSetup:
    """What the kinematic families need, fixed per recording: the mesh lines' fit and the TSA's orders."""

    mesh: _MeshPlan
    names: list  # the mesh family's columns: its lines, then the mesh{h}.ser ratios
    max_order: float  # the order tracker's passband in carrier orders at the fastest revolution
    na: int  # tracked samples per window
    tsa_orders: Any  # the TSA's mesh orders (_tsa._mesh_orders), None if it cannot hold them
    tsa_top: float  # the TSA's band limit, orders


def _kinematic_setup(win: _Windows, kin, harmonics: int, sidebands: int, skipped: dict) -> _KinematicSetup:
    """The mesh plan and the TSA's orders for the windows' revolutions (``skipped`` says if the TSA cannot be)."""
    plan, spr, revs = win.plan, win.plan.samples_per_rev, win.revs
    carrier_max = float(np.max(1.0 / np.diff(plan.rev_times_s))) if plan.n_revs else kin.carrier_hz
    # the order tracker's passband, in orders: lines above it are NaN, and the TSA is band-limited there
    max_order = plan.passband_hz / carrier_max
    na = revs * spr
    tsa_top = min(max_order, spr / 2 - 1)
    try:
        tsa_orders = _mesh_orders(spr, kin.mesh_order, tsa_top)
    except ConfigError as exc:
        tsa_orders = None
        skipped["tsa"] = f"the TSA cannot hold the mesh harmonics: {exc}"
    mesh = _mesh_plan(na, spr, kin, harmonics, sidebands, max_order)
    names = list(mesh.names) + [f"mesh{h}.ser" for h in range(1, harmonics + 1)]
    return _KinematicSetup(mesh=mesh, names=names, max_order=max_order, na=na, tsa_orders=tsa_orders,
                           tsa_top=tsa_top)


@dataclass(eq=False)
class _Blocks:
    """What the families need of every (channel, window), filled chunk by chunk (:func:`_fill_blocks`)."""

    time_stats: np.ndarray  # (C, W, k): _kernels.time_stats
    spectral: np.ndarray  # (C, W, nb + 12): _spectral_raw
    coef: np.ndarray | None = None  # (C, W, 1 + 2G): the mesh fit's coefficients
    groups: np.ndarray | None = None  # the fit's groups of lines
    moments: np.ndarray | None = None  # (C, W, 10): the TSA's moments
    fit_warnings: dict = field(default_factory=dict)  # the fit's warnings, by message


def _windows_per_chunk(C: int, W: int) -> int:
    """Windows per chunk: about CHUNK_ROWS rows, and a multiple of 4 rows when there are enough windows:
    pocketfft transforms 4 float32 rows at once in SIMD lanes, and a remainder row costs 3.7x as much."""
    per_chunk = max(1, CHUNK_ROWS // C)
    lanes = 4 // math.gcd(C, 4)
    return min(-(-per_chunk // lanes) * lanes, max(W, 1))


def _fill_blocks(raw: np.ndarray, rows: np.ndarray, win: _Windows, fs: float, bands,
                 setup: _KinematicSetup | None) -> _Blocks:
    """Every chunk of windows from the samples to what the families need, into (C, W, k) blocks."""
    C, W = raw.shape[0], win.count
    starts = np.ascontiguousarray(win.starts, dtype=np.int64)
    blocks = _Blocks(time_stats=np.full((C, W, len(_kernels.TIME_STATS)), np.nan),
                     spectral=np.full((C, W, len(bands) + 12), np.nan))
    per_chunk = _windows_per_chunk(C, W)
    for w0 in range(0, W, per_chunk):
        w1 = min(W, w0 + per_chunk)
        nw = w1 - w0
        xt = _kernels.gather_windows(raw, starts[w0:w1], win.length)  # row c * (w1 - w0) + w
        ts = _kernels.time_stats(xt)
        blocks.time_stats[:, w0:w1] = ts.reshape(C, nw, -1)
        blocks.spectral[:, w0:w1] = _spectral_raw(xt, fs, bands, ts).reshape(C, nw, -1)
        if setup is not None:
            _fill_kinematic(blocks, rows, win, setup, w0, w1)
    return blocks


def _tracked(rows: np.ndarray, win: _Windows, ok: np.ndarray, na: int) -> np.ndarray:
    """The order-tracked samples of the windows ``ok``, (C, ok.size * na); consecutive windows are one stretch."""
    spr = win.plan.samples_per_rev
    if np.all(np.diff(win.angle_start[ok]) == win.revs):
        return win.plan.resample(rows, int(win.angle_start[ok[0]]) * spr, ok.size * na)
    ang = np.empty((rows.shape[0], ok.size * na))
    for i, w in enumerate(ok):
        ang[:, i * na:(i + 1) * na] = win.plan.resample(rows, int(win.angle_start[w]) * spr, na)
    return ang


def _fill_kinematic(blocks: _Blocks, rows: np.ndarray, win: _Windows, setup: _KinematicSetup, w0: int,
                    w1: int) -> None:
    """The mesh fit's coefficients and the TSA's moments of the windows w0 .. w1 - 1 with whole revolutions."""
    ok = np.arange(w0, w1)[win.angle_ok[w0:w1]]
    if ok.size == 0:
        return
    C, W, revs = rows.shape[0], win.count, win.revs
    X = _rows_fft(scipy.fft.rfft, _tracked(rows, win, ok, setup.na).reshape(C * ok.size, setup.na))
    coef, blocks.groups, caught = _mesh_coef(setup.mesh, X)
    for w in caught:
        blocks.fit_warnings.setdefault(str(w.message), w)
    if blocks.coef is None:
        blocks.coef = np.full((C, W, coef.shape[1]), np.nan)
    sel = slice(ok[0], ok[-1] + 1) if ok.size == ok[-1] - ok[0] + 1 else ok
    blocks.coef[:, sel] = coef.reshape(C, ok.size, -1)
    if setup.tsa_orders is not None:
        # The TSA's spectrum is every revs-th bin of the window's: bin m
        # of the average of R revolutions is bin m R of their
        # concatenation, divided by R.
        # The TSA itself comes from it too, band-limited to the tracker's passband (_tsa._moments).
        T = X[:, ::revs] * np.float32(1.0 / revs)
        if blocks.moments is None:
            blocks.moments = np.full((C, W, 10), np.nan)
        blocks.moments[:, sel] = _moments(T, win.plan.samples_per_rev, setup.tsa_orders,
                                          top=setup.tsa_top).reshape(C, ok.size, 10)


def _family_results(blocks: _Blocks, win: _Windows, fs: float, bands, setup: _KinematicSetup | None):
    """Each family's named (C, W) columns from the blocks; and the mesh family's (C, W, k) block (or None)."""
    C, W = blocks.time_stats.shape[:2]
    results: dict[str, dict[str, np.ndarray]] = {"time": _from_stats(blocks.time_stats.reshape(C * W, -1), (C, W))}
    sp = _spectral_columns(blocks.spectral, win.length, fs, bands)
    results["bands"] = {_band_name(lo, hi): sp[_band_name(lo, hi)] for lo, hi in bands}
    results["spectral"] = {k: sp[k] for k in _SPECTRAL}
    results["envelope"] = {k: sp[k] for k in _ENVELOPE}
    mesh_block = None
    if blocks.coef is not None:
        mesh_block = _mesh_finish(setup.mesh, blocks.coef.reshape(C * W, -1), blocks.groups).reshape(C, W, -1)
        results["mesh"] = {k: mesh_block[:, :, i] for i, k in enumerate(setup.names)}
    return results, mesh_block


def _tsa_indicators(mom: np.ndarray) -> dict[str, np.ndarray]:
    """FM0 .. ER from the TSA's moments (C, W, 10), NA4's baseline the mean residual variance of the windows so far."""
    r2 = mom[..., 6]
    # NA4's baseline: the residual variance averaged over this file's windows so far
    # (windows without a TSA left out of the average)
    valid = ~np.isnan(r2)
    count = np.cumsum(valid, axis=1)
    base = np.cumsum(np.where(valid, r2, 0.0), axis=1) / np.maximum(count, 1)
    with np.errstate(invalid="ignore"):
        return _finish(mom, base, floor=1e-12)


def _kinematic_outcome(path, kin, win: _Windows, setup: _KinematicSetup, blocks: _Blocks, results: dict,
                       computed: list, skipped: dict) -> dict[str, str]:
    """Finish the kinematic families: computed or why not, their warnings, the TSA's indicators; why lines are NaN."""
    if not win.angle_ok.any():
        reason = "no window holds the whole carrier revolutions of the others"
        skipped.update({"mesh": reason, "tsa": reason})
        return {}
    computed.append("mesh")
    for w in blocks.fit_warnings.values():
        warnings.warn(f"{path}: {w.message}", w.category, stacklevel=4)
    n_above = int(setup.mesh.above.sum())
    if n_above:
        warnings.warn(f"{path}: {n_above} mesh lines lie above the order tracker's passband "
                      f"({win.plan.passband_hz:g} Hz = order {setup.max_order:.4g}): NaN", UserWarning, stacklevel=4)
    # why lines are NaN, for the report (FeatureReport.families)
    nan_reasons = _nan_reasons(setup.mesh, blocks.groups, win.plan.passband_hz, setup.max_order)
    if setup.tsa_orders is not None:
        frac = abs(kin.mesh_order - round(kin.mesh_order))
        if frac > MESH_ORDER_TOLERANCE:
            warnings.warn(f"{path}: the mesh order {kin.mesh_order:.4g} (mesh_hz / carrier_hz) is not "
                          f"an integer: the TSA over the carrier revolution holds order "
                          f"{round(kin.mesh_order)} instead, and FM0..ER describe a smeared mesh",
                          UserWarning, stacklevel=4)
        results["tsa"] = _tsa_indicators(blocks.moments)  # NaN where no window
        computed.append("tsa")
    return nan_reasons


def _window_speed(recording, all_labels: dict, kin, win: _Windows, fs: float, tacho, tacho_range):
    """The input member's mean speed over each window (:func:`_input_speed`) and its sources; and the windows'
    whole carrier revolutions as (start, end) times, the encoder families' windows (None without kinematics)."""
    plan = win.plan
    enc_windows = _encoder_windows(plan.rev_times_s, win.revs, win.angle_ok, win.angle_start) \
        if kin is not None else None
    if win.hop is not None:
        starts = np.ascontiguousarray(win.starts, dtype=np.int64)
        spans = np.column_stack([starts / fs, (starts + win.hop) / fs])
    else:
        spans = enc_windows.copy()
    on_revs = None
    if enc_windows is not None:
        on_revs = np.isfinite(enc_windows).all(axis=1)
        spans[on_revs] = enc_windows[on_revs]
    tacho_edges = None
    rate = getattr(recording, "tacho_rate", None)
    if (tacho is not None and np.size(tacho) > 0 and rate is not None and float(rate) > 0
            and not (plan is not None and plan.source == "tacho" and on_revs.all())):
        tacho_edges = _edge_times(np.asarray(tacho, dtype=np.float64).ravel(), float(rate), None, tacho_range)
    speed, sources = _input_speed(spans, encoder=_input_encoder(recording, all_labels), plan=plan, revs=win.revs,
                                  on_revs=on_revs, kin=kin, tacho_edges=tacho_edges,
                                  nominal=_nominal_speed(kin, all_labels))
    return speed, sources, enc_windows


def _add_w2_twins(mesh: dict, mesh_block: np.ndarray, plan: _MeshPlan, speed: np.ndarray) -> None:
    """The mesh lines' speed-normalised twins ``<line>.w2``, the lines over the speed squared, into ``mesh``."""
    with np.errstate(divide="ignore", invalid="ignore"):
        inv_w2 = 1.0 / (speed * speed)
    # one product for the whole (C, W, lines) block; the columns are views of it
    twins = mesh_block[:, :, : len(plan.names)] * inv_w2[None, :, None]
    mesh.update({f"{name}.{W2_SUFFIX}": twins[:, :, i] for i, name in enumerate(plan.names)})


def _feature_columns(names: list[str], results: dict, computed: list, speed: np.ndarray, *, harmonics: int,
                     sidebands: int, n_sets: int, bands) -> dict[str, np.ndarray]:
    """The feature columns in :func:`feature_names` order: the speed, then channel by channel, family by family."""
    feats: dict[str, np.ndarray] = {SPEED_FEATURE: speed}
    suffixes = {fam: _family_suffixes(fam, harmonics=harmonics, sidebands=sidebands, n_planet_sets=n_sets,
                                      bands_hz=bands) for fam in FAMILIES if fam in results and fam in computed}
    for ci_, ch in enumerate(names):
        for fam, sufs in suffixes.items():
            store = results[fam]
            for s_ in sufs:
                feats[f"{ch}.{s_}"] = store[s_][ci_]
    return feats


def _id_and_label_columns(path, win: _Windows, all_labels: dict, feats: dict) -> dict[str, Any]:
    """``file``, ``window``, ``t_start_s`` and a column per label (renamed where it clashes with another)."""
    W = win.count
    cols_out: dict[str, Any] = {"file": [str(path)] * W, "window": np.arange(W, dtype=np.int64),
                                "t_start_s": np.asarray(win.t_start, dtype=np.float64)}
    for key, value in all_labels.items():
        name = label_column(key, taken=feats.keys() | cols_out.keys() | set(_RESERVED))
        cols_out[name] = [_label_value(value)] * W
    return cols_out


def _frame(cols_out: dict, feats: dict, enc: EncoderFeatures, W: int) -> pd.DataFrame:
    """The table: the id and label columns, the features and the encoder features, each set as one block."""
    # one float block for the features: far cheaper than a column at a time
    block = np.empty((W, len(feats)))
    for j, v in enumerate(feats.values()):
        block[:, j] = v
    enc_block = np.empty((W, len(enc.columns)))
    for j, v in enumerate(enc.columns.values()):
        enc_block[:, j] = v
    return pd.concat([pd.DataFrame(cols_out), pd.DataFrame(block, columns=list(feats)),
                      pd.DataFrame(enc_block, columns=list(enc.columns))], axis=1)


def _set_attrs(df: pd.DataFrame, *, computed: list, skipped: dict, enc: EncoderFeatures, nan_reasons: dict, kin,
               win: _Windows, speed_sources: dict, features: list) -> None:
    """``df.attrs``: the families computed and skipped, the kinematics, the tracking, the windows, the speed."""
    df.attrs["families"] = {"computed": [f for f in FAMILIES if f in computed] + list(enc.computed),
                            "skipped": skipped}
    if enc.notes:
        df.attrs["encoder_notes"] = list(enc.notes)
    if kin is not None and "mesh" in computed and nan_reasons:
        # {mesh feature: why it is NaN in every window} (every channel alike)
        df.attrs["families"]["nan"] = nan_reasons
    df.attrs["kinematics"] = None if kin is None else kin.to_dict()
    df.attrs["order_tracking"] = None if win.plan is None else win.plan.source
    df.attrs["windows"] = win.attrs
    # where input.speed_rad_s came from: windows per source ("encoder <name>", "tachometer", "nominal", "none")
    df.attrs["speed"] = {"feature": SPEED_FEATURE, "sources": speed_sources}
    df.attrs["features"] = features


def _extract(recording, *, kinematics, window_revs, window_s, sidebands, channels, harmonics, bands_hz,
             samples_per_rev, labels) -> pd.DataFrame:
    """The work of :func:`extract_features`: check, cut the windows, compute the families, assemble the table."""
    _check_recording(recording)
    path = recording.path
    fs = float(recording.sample_rate)
    sidebands = _whole("sidebands", sidebands, 0, "a whole number of sidebands >= 0")
    harmonics = _whole("harmonics", harmonics, 1, "a whole number of mesh harmonics >= 1")
    bands = _bands(bands_hz)
    names = _channel_names(recording, channels)
    x, raw = _channel_samples(recording, names, fs)
    n = x.shape[0]
    tacho, tacho_range = _tachometer(recording)
    all_labels, kin = _labels_and_kinematics(recording, labels, kinematics)

    computed = ["time", "bands", "spectral", "envelope"]
    skipped: dict[str, str] = {fam: _NO_KINEMATICS for fam in KINEMATIC_FAMILIES} if kin is None else {}
    window_s, revs = _window_request(path, fs, kin, window_revs, window_s)
    win = _second_windows(path, fs, n, kin, window_s) if window_s is not None else None
    setup = None
    if kin is not None:
        plan = _order_tracking(path, x, fs, kin, tacho, getattr(recording, "tacho_rate", None), samples_per_rev,
                               tacho_range)
        if win is None:
            win = _revolution_windows(path, fs, n, kin, plan, revs)
        else:
            _revolutions_of_seconds(win, fs, kin, plan, window_s)
        win.attrs["samples_per_rev"] = plan.samples_per_rev
        setup = _kinematic_setup(win, kin, harmonics, sidebands, skipped)

    # what the families need, filled chunk by chunk of windows into (C, W, k) blocks; the features from them
    rows = win.plan.channels(x, np.float32) if kin is not None and win.plan.sos is not None else raw
    blocks = _fill_blocks(raw, rows, win, fs, bands, setup)
    results, mesh_block = _family_results(blocks, win, fs, bands, setup)
    nan_reasons = {}
    if kin is not None:
        nan_reasons = _kinematic_outcome(path, kin, win, setup, blocks, results, computed, skipped)

    # the measured input speed over each window and the mesh lines' speed-normalised twins
    speed, speed_sources, enc_windows = _window_speed(recording, all_labels, kin, win, fs, tacho, tacho_range)
    if "mesh" in results:
        _add_w2_twins(results["mesh"], mesh_block, setup.mesh, speed)

    feats = _feature_columns(names, results, computed, speed, harmonics=harmonics, sidebands=sidebands,
                             n_sets=len(kin.planet_hz) if kin is not None else 0, bands=bands)
    cols_out = _id_and_label_columns(path, win, all_labels, feats)
    enc = _encoder_block(recording, all_labels, kin, enc_windows, speed)
    df = _frame(cols_out, feats, enc, win.count)
    feats.update(enc.columns)
    skipped.update(enc.skipped)
    _set_attrs(df, computed=computed, skipped=skipped, enc=enc, nan_reasons=nan_reasons, kin=kin, win=win,
               speed_sources=speed_sources, features=list(feats))
    return df
