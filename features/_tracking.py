"""Windowing and order tracking (angular resampling to the carrier angle).

Order tracking resamples a signal at constant steps of carrier angle, so that
every component locked to the gear set's rotation (mesh harmonics, their
sidebands, the time-synchronous average) sits at a fixed order whatever the
speed does.  The carrier angle comes from:

* the tachometer, when the recording has one and the kinematics give the
  input member's frequency: the tachometer gives one pulse per revolution of
  the INPUT member (DESIGN.md, "Sensor"), so the rising edge k is at input
  angle ``2 pi k``; the carrier angle is the input angle times
  ``carrier_hz / input_hz``.  The time of any input angle comes from a cubic
  spline through the (edge number, edge time) pairs: exact for a constant
  speed and, to the spline's accuracy, for a speed that changes smoothly
  between pulses.  Before that the edge times are smoothed by a quadratic
  Savitzky-Golay filter over ``tacho_smoothing`` pulses: a sampled pulse's
  edge is known only to within half a sample, and the mesh order (about 100
  carrier orders) multiplies that error into mesh phase jitter.  A quadratic
  filter leaves a constant acceleration untouched.  This is computed order
  tracking as analysed by Fyfe & Munck (1997), "Analysis of computed order
  tracking", Mech. Syst. Signal Process. 11(2), whose errors come from the
  fit of the pulse times and from the interpolation of the signal: both are
  of higher than linear order here.
* the nominal speed otherwise: carrier angle ``2 pi carrier_hz t``.

The signal is upsampled twice (band-limited: a 24-tap Kaiser half-band FIR) and then
interpolated at the resampling instants by four-point cubic Lagrange
interpolation (``_kernels.interp_cubic``); see ``order_track``'s
``oversample`` for why.  The default number of
samples per carrier revolution is the smallest 5-smooth number (2^a 3^b
5^c, a fast FFT length) at which the angular sampling is at least as fast as the original sampling at the lowest
carrier speed of the file, so nothing below the original Nyquist frequency
can alias.  A smaller ``samples_per_rev`` low-passes the signal first (zero
phase Butterworth, 8th order, at 0.8 of the new Nyquist frequency) and warns.
"""
from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np
import scipy.interpolate
import scipy.signal

from planetvib.errors import ConfigError, RecordingError

from . import _kernels
from ._kinematics import Kinematics

__all__ = ["OrderTracked", "order_track", "window_signal"]

#: most samples per carrier revolution the default choice goes to
MAX_SAMPLES_PER_REV = 1 << 16
#: fewest samples per carrier revolution accepted
MIN_SAMPLES_PER_REV = 16
def _halfband(taps: int = 6, beta: float = 4.0) -> np.ndarray:
    """Odd polyphase branch of a Kaiser-windowed half-band low-pass (``taps`` per side).

    Its half-sample response is flat within 1 % up to 0.35 of the original
    sample rate (0.97 at 0.4, 0.65 at 0.45); normalised to a DC gain of
    exactly 1.  Short on purpose: with 6 taps the kurtosis of resampled white
    noise reads 3.003 (4 taps 3.006, none 3.06; 2.8e6 samples, standard error
    0.003), and the upsampling is the costliest step of order tracking.
    """
    h = scipy.signal.firwin(4 * taps + 1, 0.5, window=("kaiser", beta))
    c = h[2 * taps + 1 :: 2][:taps]
    return np.ascontiguousarray(c / (2.0 * c.sum()))


_HALFBAND = _halfband()

#: relative difference between the tachometer's speed and the kinematics' input frequency that warns
SPEED_MISMATCH = 0.1


@dataclass(frozen=True, eq=False)
class OrderTracked:
    """A signal resampled at constant carrier-angle steps.

    Attributes
    ----------
    signal : ndarray, shape (n_channels, n_revs * samples_per_rev), float64
        One row per channel, sample j at carrier angle ``2 pi j /
        samples_per_rev`` from the first revolution boundary.  Channel units.
    samples_per_rev : int
        Samples per carrier revolution.
    times_s : ndarray, shape (n_revs * samples_per_rev,)
        Time of each angle sample, s from the recording's first sample.
    rev_times_s : ndarray, shape (n_revs + 1,)
        Time of each carrier revolution boundary, s (the last is the end of
        the last whole revolution).
    source : str
        ``"tacho"`` or ``"nominal"``.
    """

    signal: np.ndarray
    samples_per_rev: int
    times_s: np.ndarray
    rev_times_s: np.ndarray
    source: str

    @property
    def n_revs(self) -> int:
        """Whole carrier revolutions held."""
        return self.rev_times_s.size - 1

    @property
    def carrier_hz(self) -> np.ndarray:
        """Mean carrier frequency over each revolution, Hz, shape (n_revs,)."""
        return 1.0 / np.diff(self.rev_times_s)


def window_signal(x, *, sample_rate: float, length: float, hop: float | None = None):
    """Cut the last axis of a signal into consecutive windows.

    Parameters
    ----------
    x : array_like, shape (..., n)
        Signal; the last axis is time, or carrier angle for an order-tracked
        signal.
    sample_rate : float
        Samples per unit of ``length``: Hz for windows in seconds, samples per
        revolution for windows in carrier revolutions.
    length : float
        Window length, s (or revolutions); ``length * sample_rate`` must be
        a whole number of samples (to 1e-6) and >= 2.
    hop : float, optional
        Step between window starts, same unit; ``length`` by default (no
        overlap).

    Returns
    -------
    windows : ndarray, shape (..., n_windows, n_length)
        A copy; only whole windows are kept.
    starts : ndarray, shape (n_windows,)
        Start of each window, s (or revolutions) from the first sample.

    Raises
    ------
    ConfigError
        If the window is not a whole number of samples, or longer than ``x``.
    """
    a = np.asarray(x, dtype=np.float64)
    fs = float(sample_rate)
    if not (math.isfinite(fs) and fs > 0):
        raise ConfigError("sample_rate", sample_rate, "a finite rate > 0")
    size = float(length) * fs
    if not (math.isfinite(size) and size >= 2 and abs(size - round(size)) < 1e-6 * max(1.0, size)):
        raise ConfigError("length", length, f"a window of a whole number (>= 2) of samples at {fs:g} per unit",
                          hint=f"that is {size:g} samples")
    size = int(round(size))
    step = size if hop is None else float(hop) * fs
    if hop is not None and not (math.isfinite(step) and step >= 1 and abs(step - round(step)) < 1e-6 * step):
        raise ConfigError("hop", hop, "a step of a whole number (>= 1) of samples")
    step = int(round(step))
    n = a.shape[-1]
    if n < size:
        raise ConfigError("length", length, f"at most the signal's length ({n / fs:g}, {n} samples)")
    count = (n - size) // step + 1
    starts = np.arange(count) * step
    view = np.lib.stride_tricks.sliding_window_view(a, size, axis=-1)[..., ::step, :][..., :count, :]
    return np.ascontiguousarray(view), starts / fs


def _edge_times(tacho: np.ndarray, tacho_rate: float, threshold: float | None,
                tacho_range: tuple[float, float] | None = None) -> np.ndarray | None:
    """Rising-edge times (s), debounced; None if the tachometer shows no pulses.

    ``tacho_range``: its (min, max), if the caller has them already.
    """
    if tacho_range is not None:
        lo, hi = tacho_range
    elif tacho.size:
        lo, hi, finite = _kernels.min_max_finite(tacho)  # one pass instead of numpy's two
        if not finite:
            lo, hi = float(np.min(tacho)), float(np.max(tacho))  # numpy's NaN semantics
    else:
        lo, hi = float(np.min(tacho)), float(np.max(tacho))  # numpy's error for an empty one
    lo, hi = float(lo), float(hi)
    if not hi > lo:
        return None
    thr = 0.5 * (lo + hi) if threshold is None else float(threshold)
    edges = _kernels.rising_edges(np.ascontiguousarray(tacho, dtype=np.float64), thr) / tacho_rate
    if edges.size >= 3:
        # Noise on a slow edge can cross the threshold twice: keep edges at
        # least a third of the typical pulse interval apart.
        gap = np.median(np.diff(edges))
        keep = np.concatenate([[True], np.diff(edges) > gap / 3])
        edges = edges[keep]
    return edges


def _smooth_ceil(n: float) -> int:
    """Smallest integer >= n whose prime factors are all 2, 3 or 5."""
    m = max(int(math.ceil(n - 1e-9)), 1)
    while True:
        k = m
        for p in (2, 3, 5):
            while k % p == 0:
                k //= p
        if k == 1:
            return m
        m += 1


def _default_samples_per_rev(sample_rate: float, carrier_min_hz: float) -> int:
    # The smallest count at which the angular sampling is at least the
    # original rate at the slowest revolution, rounded up to a 5-smooth
    # number (2^a 3^b 5^c): the window and TSA lengths are then fast FFT
    # sizes, with far less excess than rounding to a power of two (3000
    # instead of 4096 for the paper set at 121 rad/s).
    need = max(sample_rate / carrier_min_hz, MIN_SAMPLES_PER_REV)
    return min(_smooth_ceil(need), MAX_SAMPLES_PER_REV)


def order_track(
    samples,
    *,
    sample_rate: float,
    kinematics: Kinematics,
    tacho=None,
    tacho_rate: float | None = None,
    samples_per_rev: int | None = None,
    tacho_smoothing: int = 9,
    threshold: float | None = None,
    oversample: int = 2,
) -> OrderTracked:
    """Resample a signal at constant steps of carrier angle.

    Parameters
    ----------
    samples : array_like, shape (n,) or (n, n_channels)
        The signal, channel units, sampled at ``sample_rate``.
    sample_rate : float
        Hz.
    kinematics : Kinematics
        Gives ``carrier_hz`` (nominal resampling) and ``carrier_hz /
        input_hz`` (tachometer resampling).
    tacho : array_like, shape (n_tacho,), optional
        Once-per-revolution pulse train of the input member (any levels: the
        threshold is midway between its extremes unless given).
    tacho_rate : float, optional
        Sample rate of ``tacho``, Hz; required with ``tacho``.  Its first
        sample is taken to coincide with the signal's.
    samples_per_rev : int, optional
        Samples per carrier revolution (>= 16); by default the smallest
        5-smooth number at which nothing below the original Nyquist frequency
        aliases (3000 at 25.6 kHz and 8.56 Hz).
    tacho_smoothing : int
        Pulses in the quadratic smoothing of the edge times (odd, >= 5), or 0
        / 1 for none.
    threshold : float, optional
        Tachometer threshold, in its unit.
    oversample : int
        2 (default): band-limited 2x upsampling (``_kernels.upsample2``)
        before the cubic interpolation, which keeps the kurtosis of resampled
        white noise at 3; 1: none.

    Returns
    -------
    OrderTracked
        The resampled channels over the whole carrier revolutions that the
        tachometer (from its first to its last pulse) or the recording spans.

    Raises
    ------
    ConfigError
        If an argument is out of range.
    RecordingError
        If the signal spans less than one carrier revolution.

    Warns
    -----
    UserWarning
        If a tachometer is given but cannot be used (no ``input_hz``, no
        pulses, fewer than 3), and the nominal speed is used instead; if the
        tachometer's mean speed differs from ``input_hz`` by more than 10 %;
        if ``samples_per_rev`` forces a low-pass filter.
    """
    plan, x = _plan_angle(samples, sample_rate=sample_rate, kinematics=kinematics, tacho=tacho,
                          tacho_rate=tacho_rate, samples_per_rev=samples_per_rev,
                          tacho_smoothing=tacho_smoothing, threshold=threshold, oversample=oversample,
                          stacklevel=3)
    channels = plan.channels(x)
    m = plan.n_revs * plan.samples_per_rev
    out = np.empty((channels.shape[0], m))
    for j0 in range(0, m, _CHUNK):
        count = min(_CHUNK, m - j0)
        out[:, j0:j0 + count] = plan.resample(channels, j0, count)
    return OrderTracked(signal=out, samples_per_rev=plan.samples_per_rev, times_s=plan.times(0, m),
                        rev_times_s=plan.rev_times_s, source=plan.source)


#: angle samples resampled per pass (bounds the working memory of order tracking)
_CHUNK = 1 << 16


@dataclass(frozen=True, eq=False)
class _AnglePlan:
    """How a recording maps to carrier angle: all that order tracking decides before resampling."""

    samples_per_rev: int
    n_revs: int
    source: str
    sample_rate: float
    n_samples: int
    coef: np.ndarray  # spline coefficients of time against input revolutions (or t = u, nominal speed)
    step: float  # input revolutions per angle sample (tachometer), or seconds per angle sample (nominal)
    rev_times_s: np.ndarray
    sos: np.ndarray | None  # a low-pass to apply first, or None
    oversample: int

    def times(self, j0: int, count: int) -> np.ndarray:
        """Times (s) of angle samples j0 .. j0 + count - 1."""
        return _kernels.spline_times(self.coef, self.step, j0, count)

    def channels(self, x: np.ndarray, dtype=np.float64) -> np.ndarray:
        """The signal (n, C) as contiguous rows (C, n) of ``dtype``, low-passed if need be."""
        if self.sos is not None:
            return np.ascontiguousarray(scipy.signal.sosfiltfilt(self.sos, x.T, axis=-1), dtype=dtype)
        return np.ascontiguousarray(x.T, dtype=dtype)

    def resample(self, rows: np.ndarray, j0: int, count: int) -> np.ndarray:
        """Angle samples j0 .. j0 + count - 1 of ``rows`` (C, n): (C, count).

        Only the stretch of the signal that these samples need, plus the
        filter's margin, is upsampled: memory stays proportional to count.
        """
        fs = self.sample_rate
        n = self.n_samples
        if self.oversample == 1:
            return _kernels.interp_cubic(rows, np.clip(self.times(j0, count) * fs, 0.0, n - 1.0))
        # Cubic interpolation passes everything at a whole-sample offset and
        # low-passes at a half-sample one, so broadband noise comes out with a
        # variance that swings with the offset: a mixture of Gaussians whose
        # kurtosis reads 3.08, not 3 (and M8A 12 % high).  A band-limited 2x
        # upsampling first leaves the cubic step only content below a quarter
        # of its rate, where its response hardly depends on the offset.
        # All in one kernel: the spline's times, the upsampling of only the
        # stretch of the signal they need (plus the filter's margin), and the
        # interpolation at 2 fs t on it (_kernels.resample_upsampled).
        return _kernels.resample_upsampled(rows, self.coef, self.step, j0, count, fs, _HALFBAND)


def _plan_angle(samples, *, sample_rate, kinematics, tacho, tacho_rate, samples_per_rev, tacho_smoothing,
                threshold, oversample, stacklevel: int, tacho_range=None):
    """Validate, find the tachometer's edges, fit the spline: all of order tracking but the resampling.

    Returns the plan and the signal as an (n, C) float64 array.  Warnings go
    to ``stacklevel``.  ``tacho_range``: the tachometer's (min, max), if
    the caller has them.
    """
    if not isinstance(kinematics, Kinematics):
        raise ConfigError("kinematics", type(kinematics).__name__, "a planetvib.features.Kinematics")
    fs = float(sample_rate)
    if not (math.isfinite(fs) and fs > 0):
        raise ConfigError("sample_rate", sample_rate, "a finite rate > 0 in Hz")
    x = np.asarray(samples, dtype=np.float64)
    if x.ndim == 1:
        x = x[:, None]
    if x.ndim != 2 or x.shape[0] < 4:
        raise ConfigError("samples", x.shape, "an array of shape (n >= 4,) or (n >= 4, n_channels)")
    n = x.shape[0]
    smoothing = int(tacho_smoothing)
    if smoothing > 1 and (smoothing < 5 or smoothing % 2 == 0):
        raise ConfigError("tacho_smoothing", tacho_smoothing, "an odd number of pulses >= 5, or 0 for none")
    if oversample not in (1, 2):
        raise ConfigError("oversample", oversample, "1 (none) or 2 (band-limited 2x upsampling)")
    oversample = int(oversample)
    if samples_per_rev is not None:
        spr_user = int(samples_per_rev)
        if spr_user != samples_per_rev or spr_user < MIN_SAMPLES_PER_REV:
            raise ConfigError("samples_per_rev", samples_per_rev, f"an integer >= {MIN_SAMPLES_PER_REV}")

    edges = None
    if tacho is not None:
        if tacho_rate is None or not float(tacho_rate) > 0:
            raise ConfigError("tacho_rate", tacho_rate, "the tachometer's sample rate in Hz (> 0)")
        ratio = kinematics.carrier_per_input
        if ratio is None:
            warnings.warn("the recording has a tachometer but the kinematics give no input_hz (the frequency "
                          "of the member the tachometer sees): order tracking uses the nominal carrier speed "
                          f"{kinematics.carrier_hz:g} Hz instead (give --speed or a preset to use the tachometer)",
                          UserWarning, stacklevel=stacklevel)
        else:
            edges = _edge_times(np.asarray(tacho, dtype=np.float64).ravel(), float(tacho_rate), threshold,
                                tacho_range)
            if edges is None or edges.size < 3:
                found = "no pulses" if edges is None else f"{edges.size} pulse(s)"
                warnings.warn(f"the tachometer shows {found} (3 needed): order tracking uses the nominal "
                              f"carrier speed {kinematics.carrier_hz:g} Hz instead", UserWarning, stacklevel=stacklevel)
                edges = None

    if edges is not None:
        ratio = kinematics.carrier_per_input
        k = np.arange(edges.size, dtype=np.float64)
        t_k = edges
        if smoothing > 1 and edges.size >= smoothing:
            t_k = scipy.signal.savgol_filter(edges, smoothing, 2, mode="interp")
        measured = (edges.size - 1) / (edges[-1] - edges[0])
        if abs(measured / kinematics.input_hz - 1.0) > SPEED_MISMATCH:
            warnings.warn(f"the tachometer gives an input frequency of {measured:.4g} Hz, the kinematics "
                          f"{kinematics.input_hz:.4g} Hz: orders follow the tachometer and the kinematic "
                          f"ratios, so check the preset, speed or --mesh-hz / --carrier-hz",
                          UserWarning, stacklevel=stacklevel)
        spline = scipy.interpolate.CubicSpline(k, t_k)
        if np.any(np.diff(t_k) <= 0):
            raise RecordingError("tachometer", "pulse times do not increase after smoothing; "
                                 "pass tacho_smoothing=0 or check the tachometer threshold")
        n_revs = int(math.floor((edges.size - 1) * ratio + 1e-9))
        carrier_min = ratio / float(np.max(np.diff(t_k)))
        source = "tacho"
    else:
        ratio = None
        carrier_min = kinematics.carrier_hz
        n_revs = int(math.floor((n - 1) / fs * kinematics.carrier_hz + 1e-9))
        source = "nominal"
    if n_revs < 1:
        raise RecordingError("signal", f"spans less than one carrier revolution "
                             f"({(n - 1) / fs:.4g} s at carrier {kinematics.carrier_hz:g} Hz, "
                             f"{source} speed)")

    spr = _default_samples_per_rev(fs, carrier_min) if samples_per_rev is None else int(samples_per_rev)
    angular_rate = spr * carrier_min  # slowest angular sampling, samples/s
    sos = None
    if angular_rate < fs * (1 - 1e-9):
        cutoff = 0.8 * 0.5 * angular_rate
        warnings.warn(f"samples_per_rev={spr} samples the slowest revolution at {angular_rate:.4g} samples/s, "
                      f"below the recording's {fs:g} Hz: low-passing at {cutoff:.4g} Hz first to avoid aliasing",
                      UserWarning, stacklevel=stacklevel)
        sos = scipy.signal.butter(8, cutoff, fs=fs, output="sos")
    if edges is not None:
        coef = np.ascontiguousarray(spline.c)
        step = 1.0 / (spr * ratio)  # time of carrier angle 2 pi j / spr: input revolution j / (spr ratio)
        rev_times = _kernels.spline_times(coef, 1.0 / ratio, 0, n_revs + 1)
    else:
        # the nominal speed as a one-piece "spline": t(u) = u, u = j step
        coef = np.array([[0.0], [0.0], [1.0], [0.0]])
        step = 1.0 / (spr * kinematics.carrier_hz)
        rev_times = np.arange(n_revs + 1, dtype=np.float64) / kinematics.carrier_hz
    plan = _AnglePlan(samples_per_rev=spr, n_revs=n_revs, source=source, sample_rate=fs, n_samples=n, coef=coef,
                      step=step, rev_times_s=rev_times, sos=sos, oversample=oversample)
    return plan, x
