"""Windowing and order tracking (angular resampling to the carrier angle).

Order tracking resamples a signal at constant steps of carrier angle, so that
every component locked to the gear set's rotation (mesh harmonics, their
sidebands, the time-synchronous average) sits at a fixed order whatever the
speed does.  The carrier angle comes from:

* the tachometer, when the recording has one and the kinematics give the
  input member's frequency: the tachometer gives one pulse per revolution of
  the INPUT member (docs/design.md, "Sensor"), so the rising edge k is at input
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

The signal is interpolated at the resampling instants by a band-limited
kernel (``_kernels.resample_sinc``; Smith & Gossett 1984, Crochiere & Rabiner
1983): a 48-tap Kaiser-windowed sinc, tabulated at 64 phases between input
samples with linear interpolation between phases (:func:`_sinc_table`).
Stated and tested (``tests/test_true_lines.py``):

* passband: up to :data:`PASSBAND` (0.9) of the original Nyquist frequency,
  a line keeps its amplitude within 0.05 % (1 % is what the tests demand);
* image rejection: everything at or above 0.55 of the original sample rate
  (the first image of the passband edge) is at least 76 dB down (60 dB
  demanded), so the images of passband content stay 60 dB down wherever the
  resampling folds them.

Content between the passband edge and the Nyquist frequency, and its first
images, come out attenuated by an amount that depends on frequency: the
features treat orders above the passband (:attr:`OrderTracked.passband_hz`
at the fastest revolution) as outside the signal (lines there are NaN, and
the TSA is band-limited there; see ``_extract`` and ``_tsa``).

The default number of samples per carrier revolution is the smallest
5-smooth number (2^a 3^b 5^c, a fast FFT length) at which the angular
sampling is at least as fast as the original sampling at the lowest carrier
speed of the file.  Sampled at that rate fs' >= fs, what the kernel passes
(up to 0.55 fs: the passband, the content between it and the Nyquist
frequency and that content's first images) folds to fs' - 0.55 fs >= 0.45 fs
or above, never into the passband, and the images of the passband itself
(from 0.55 fs on) are 76 dB down wherever they fold.  A smaller ``samples_per_rev`` low-passes the signal first
(zero phase Butterworth, 8th order, at 0.8 of the new Nyquist frequency),
lowers the passband to 0.78 of that cut-off (where the filter's gain is
within 1 %) and warns.
"""
from __future__ import annotations

import functools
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
#: the order tracker's stated passband, as a fraction of the original Nyquist frequency
PASSBAND = 0.9
#: taps of the interpolation kernel: six SIMD vectors of eight single-precision lanes (see _sinc_table)
SINC_TAPS = 48
#: its Kaiser beta: ``scipy.signal.kaiser_beta`` of the 76.9 dB that Kaiser's formula gives 48 taps over the
#: transition 0.45 .. 0.55 fs
SINC_BETA = 7.51
#: phases of the kernel's table between two input samples
SINC_PHASES = 64


@functools.lru_cache(maxsize=4)
def _sinc_table(taps: int = SINC_TAPS, phases: int = SINC_PHASES, beta: float = SINC_BETA,
                dtype=np.float64) -> tuple[np.ndarray, np.ndarray]:
    """The tracker's interpolation kernel as ``(table, slope)``, each (phases, taps), for ``_kernels.resample_sinc``.

    The kernel is a Kaiser-windowed sinc (Kaiser 1974, "Nonrecursive digital
    filter design using the I0-sinh window function", Proc. IEEE ISCAS;
    Smith & Gossett 1984, "A flexible sampling-rate conversion method",
    ICASSP): ``h(tau) = sinc(tau) I0(beta sqrt(1 - (2 tau / taps)^2)) /
    I0(beta)`` for ``|tau| < taps / 2`` input samples, cut off at the
    original Nyquist frequency, so that it is 1 at tau = 0 and 0 at the
    other whole samples (a resampling instant on a sample returns that
    sample).  Its transition band is centred there: passband to 0.45 fs
    (:data:`PASSBAND`, 0.9 of the Nyquist frequency), stopband from 0.55 fs,
    the first image of the passband edge (Crochiere & Rabiner 1983,
    *Multirate Digital Signal Processing*, sec. 4.3: an interpolator's
    stopband must reject the images of the band it keeps).  Kaiser's
    formulas (``scipy.signal.kaiserord(65, 0.2)``) ask for 41 coefficients
    (a kernel 40 input samples long, beta 6.20) for 65 dB; 48 taps is a
    choice: the sums then fill whole SIMD vectors with no scalar tail, which
    makes them faster than 40 taps (16.6 against 20.2 ns per output of three
    channels), and give 76.9 dB (beta 7.51), 17 dB over the 60 dB demanded.
    Measured: passband gain within 0.015 %, rejection 76.8 dB from 0.55 fs,
    and at the worst phase (a resampling ratio that folds every image onto
    the line) the error stays below 0.05 % up to 0.45 fs.  An equiripple
    design needs fewer taps for the same rejection of each image, but its
    flat stopband adds up over the images at a fixed phase (2 % error with
    32 taps): the Kaiser window's falling sidelobes do not.  Nor can the
    stopband start above 0.55 fs with a faster angular rate (fewer taps for
    a wider transition): the images of the passband's top would then sit
    just above the passband, and the TSA of a few revolutions, a
    rectangular window over the revolution, leaks those that are not
    synchronous back into it (ER 0.012 for a tone at 0.9 of Nyquist).

    Row l of ``table`` is h at the offsets ``l / phases + taps / 2 - 1 - k``
    of the taps k; each row is normalised to sum to 1 (a DC gain of exactly
    1 at every phase), and ``slope`` is the difference to the next row
    (linear interpolation between the phases; its error and the images of
    the piecewise-linear kernel are below -80 dB with 64 phases).
    """
    m = np.arange(taps * phases + 1)
    tau = m / phases - taps / 2
    window = np.i0(beta * np.sqrt(np.clip(1.0 - (2.0 * tau / taps) ** 2, 0.0, None))) / np.i0(beta)
    h = np.sinc(tau) * window
    k = np.arange(taps)
    rows = np.arange(phases + 1)[:, None] + (taps - 1 - k)[None, :] * phases
    full = h[rows]
    full /= full.sum(axis=1, keepdims=True)
    table = np.ascontiguousarray(full[:-1], dtype=dtype)
    slope = np.ascontiguousarray(np.diff(full, axis=0), dtype=dtype)
    table.setflags(write=False)
    slope.setflags(write=False)
    return table, slope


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
    passband_hz : float
        The tracker's passband edge, Hz: a line up to this frequency keeps
        its amplitude (within 0.05 %) and its images are >= 60 dB down; above
        it the signal is not to be trusted (the module docstring says why).
        0.9 of the original Nyquist frequency, lower after the low-pass that
        a small ``samples_per_rev`` forces.

    Examples
    --------
    Two seconds at 2048 Hz of a carrier turning at a steady 5 Hz (the
    nominal speed: no tachometer), resampled at 432 samples per revolution
    (the smallest 5-smooth count not slower than 2048 Hz):

    >>> import numpy as np
    >>> from planetvib.features import Kinematics, order_track
    >>> fs = 2048.0
    >>> t = np.arange(4096) / fs
    >>> ot = order_track(np.cos(2 * np.pi * 100.0 * t), sample_rate=fs,
    ...                  kinematics=Kinematics(mesh_hz=100.0, carrier_hz=5.0))
    >>> ot.source, ot.samples_per_rev, ot.n_revs, ot.signal.shape
    ('nominal', 432, 9, (1, 3888))
    >>> ot.rev_times_s[:3].tolist(), ot.passband_hz, round(ot.passband_order, 2)
    ([0.0, 0.2, 0.4], 921.6, 184.32)
    """

    signal: np.ndarray
    samples_per_rev: int
    times_s: np.ndarray
    rev_times_s: np.ndarray
    source: str
    passband_hz: float = math.nan

    @property
    def passband_order(self) -> float:
        """The passband edge in carrier orders at the fastest revolution (the lowest such order)."""
        return self.passband_hz / float(np.max(self.carrier_hz))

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

    Examples
    --------
    Windows of 2 s of a signal sampled at 2 Hz, side by side, then
    overlapping by half:

    >>> import numpy as np
    >>> from planetvib.features import window_signal
    >>> windows, starts = window_signal(np.arange(10.0), sample_rate=2.0, length=2.0)
    >>> windows.tolist(), starts.tolist()
    ([[0.0, 1.0, 2.0, 3.0], [4.0, 5.0, 6.0, 7.0]], [0.0, 2.0])
    >>> windows, starts = window_signal(np.arange(10.0), sample_rate=2.0, length=2.0, hop=1.0)
    >>> windows.shape, starts.tolist()
    ((4, 4), [0.0, 1.0, 2.0, 3.0])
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
        5-smooth number at which the angular sampling is at least the
        original rate at the slowest revolution, so that no image of the
        passband folds into it (3000 at 25.6 kHz and 8.56 Hz).
    tacho_smoothing : int
        Pulses in the quadratic smoothing of the edge times (odd, >= 5), or 0
        / 1 for none.
    threshold : float, optional
        Tachometer threshold, in its unit.

    Returns
    -------
    OrderTracked
        The resampled channels over the whole carrier revolutions that the
        tachometer (from its first to its last pulse) or the recording spans,
        and the tracker's passband (``passband_hz``: 0.9 of the original
        Nyquist frequency; see the module docstring for the kernel).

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

    Examples
    --------
    A carrier that speeds up from 4 to 6 Hz in 2 s, a line at carrier
    order 12, and a tachometer pulse per revolution of the input member
    (3 per carrier revolution).  In time the sweep smears the line; order
    tracking puts it back on order 12 with its amplitude:

    >>> import numpy as np
    >>> from planetvib.features import Kinematics, order_spectrum, order_track, spectrum
    >>> fs = 4096.0
    >>> t = np.arange(int(2 * fs)) / fs
    >>> phi = 2 * np.pi * (4.0 * t + 0.5 * t ** 2)  # carrier angle, rad
    >>> x = np.cos(12 * phi)
    >>> tacho = (np.sin(3 * phi) > 0).astype(float)  # input angle 3 phi
    >>> round(float(spectrum(x, sample_rate=fs)[1].max()), 3)
    0.289
    >>> kin = Kinematics(mesh_hz=60.0, carrier_hz=5.0, input_hz=15.0)
    >>> ot = order_track(x, sample_rate=fs, kinematics=kin, tacho=tacho, tacho_rate=fs)
    >>> ot.source, ot.samples_per_rev, ot.n_revs
    ('tacho', 1024, 9)
    >>> orders, amp = order_spectrum(ot.signal[0], samples_per_rev=ot.samples_per_rev)
    >>> float(orders[np.argmax(amp)]), round(float(amp.max()), 3)
    (12.0, 1.0)
    """
    plan, x = _plan_angle(samples, sample_rate=sample_rate, kinematics=kinematics, tacho=tacho,
                          tacho_rate=tacho_rate, samples_per_rev=samples_per_rev,
                          tacho_smoothing=tacho_smoothing, threshold=threshold, stacklevel=3)
    channels = plan.channels(x)
    m = plan.n_revs * plan.samples_per_rev
    out = np.empty((channels.shape[0], m))
    for j0 in range(0, m, _CHUNK):
        count = min(_CHUNK, m - j0)
        out[:, j0:j0 + count] = plan.resample(channels, j0, count)
    return OrderTracked(signal=out, samples_per_rev=plan.samples_per_rev, times_s=plan.times(0, m),
                        rev_times_s=plan.rev_times_s, source=plan.source, passband_hz=plan.passband_hz)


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
    passband_hz: float  # the tracker's passband edge (OrderTracked.passband_hz)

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

        One kernel (``_kernels.resample_sinc``): the spline's times and the
        band-limited interpolation at them, block by block, so that memory
        stays proportional to count.
        """
        table, slope = _sinc_table(dtype=rows.dtype.type)
        return _kernels.resample_sinc(rows, self.coef, self.step, j0, count, self.sample_rate, table, slope)


def _plan_angle(samples, *, sample_rate, kinematics, tacho, tacho_rate, samples_per_rev, tacho_smoothing,
                threshold, stacklevel: int, tacho_range=None):
    """Validate, find the tachometer's edges, fit the spline: all of order tracking but the resampling.

    Returns the plan and the signal as an (n, C) float64 array.  Warnings go
    to ``stacklevel``.  ``tacho_range``: the tachometer's (min, max), if
    the caller has them.
    """
    fs, x, smoothing = _checked_signal(samples, sample_rate=sample_rate, kinematics=kinematics,
                                       tacho_smoothing=tacho_smoothing, samples_per_rev=samples_per_rev)
    n = x.shape[0]
    edges = None
    if tacho is not None:
        edges = _usable_edges(tacho, tacho_rate, kinematics, threshold, tacho_range, stacklevel=stacklevel + 1)
    if edges is not None:
        ratio = kinematics.carrier_per_input
        spline, t_k = _edge_spline(edges, kinematics, smoothing, stacklevel=stacklevel + 1)
        n_revs = int(math.floor((edges.size - 1) * ratio + 1e-9))
        carrier_min = ratio / float(np.max(np.diff(t_k)))
        source = "tacho"
    else:
        ratio = None
        carrier_min = kinematics.carrier_hz
        n_revs = int(math.floor((n - 1) / fs * kinematics.carrier_hz + 1e-9))
        source = "nominal"
    if n_revs > n:
        raise ConfigError("carrier_hz", kinematics.carrier_hz, "a carrier that turns fewer times than the recording "
                          f"has samples ({n})", f"the {source} speed gives {n_revs} revolutions: check the kinematics")
    if n_revs < 1:
        raise RecordingError("signal", f"spans less than one carrier revolution "
                             f"({(n - 1) / fs:.4g} s at carrier {kinematics.carrier_hz:g} Hz, "
                             f"{source} speed)")

    spr = _default_samples_per_rev(fs, carrier_min) if samples_per_rev is None else int(samples_per_rev)
    sos, passband = _anti_alias(fs, spr, carrier_min, stacklevel=stacklevel + 1)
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
                      step=step, rev_times_s=rev_times, sos=sos, passband_hz=passband)
    return plan, x


def _checked_signal(samples, *, sample_rate, kinematics, tacho_smoothing, samples_per_rev):
    """The arguments of order tracking checked: ``(fs, x, smoothing)``, x the signal as (n, C) float64."""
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
    if not kinematics.carrier_hz < 0.5 * fs:
        raise ConfigError("carrier_hz", kinematics.carrier_hz, f"a carrier frequency below the recording's Nyquist "
                          f"frequency, {0.5 * fs:g} Hz", "a carrier revolution shorter than two samples cannot be "
                          "order-tracked: check the kinematics (speed_rad_s, the preset or carrier_hz)")
    smoothing = int(tacho_smoothing)
    if smoothing > 1 and (smoothing < 5 or smoothing % 2 == 0):
        raise ConfigError("tacho_smoothing", tacho_smoothing, "an odd number of pulses >= 5, or 0 for none")
    if samples_per_rev is not None:
        spr_user = int(samples_per_rev)
        if spr_user != samples_per_rev or spr_user < MIN_SAMPLES_PER_REV:
            raise ConfigError("samples_per_rev", samples_per_rev, f"an integer >= {MIN_SAMPLES_PER_REV}")
    return fs, x, smoothing


def _usable_edges(tacho, tacho_rate, kinematics: Kinematics, threshold, tacho_range, *,
                  stacklevel: int) -> np.ndarray | None:
    """The tachometer's edge times if order tracking can follow them (3 pulses or more, and an ``input_hz``);
    else None, with a warning (at ``stacklevel``) that the nominal speed is used."""
    if tacho_rate is None or not float(tacho_rate) > 0:
        raise ConfigError("tacho_rate", tacho_rate, "the tachometer's sample rate in Hz (> 0)")
    if kinematics.carrier_per_input is None:
        warnings.warn("the recording has a tachometer but the kinematics give no input_hz (the frequency "
                      "of the member the tachometer sees): order tracking uses the nominal carrier speed "
                      f"{kinematics.carrier_hz:g} Hz instead (give preset= and speed_rad_s to use the tachometer)",
                      UserWarning, stacklevel=stacklevel)
        return None
    edges = _edge_times(np.asarray(tacho, dtype=np.float64).ravel(), float(tacho_rate), threshold, tacho_range)
    if edges is None or edges.size < 3:
        found = "no pulses" if edges is None else f"{edges.size} pulse(s)"
        warnings.warn(f"the tachometer shows {found} (3 needed): order tracking uses the nominal "
                      f"carrier speed {kinematics.carrier_hz:g} Hz instead", UserWarning, stacklevel=stacklevel)
        return None
    return edges


def _edge_spline(edges: np.ndarray, kinematics: Kinematics, smoothing: int, *, stacklevel: int):
    """The cubic spline of the (smoothed) edge times against the pulse number, and those times; warns (at
    ``stacklevel``) when the tachometer's mean speed differs from ``input_hz`` by more than SPEED_MISMATCH."""
    k = np.arange(edges.size, dtype=np.float64)
    t_k = edges
    if smoothing > 1 and edges.size >= smoothing:
        t_k = scipy.signal.savgol_filter(edges, smoothing, 2, mode="interp")
    measured = (edges.size - 1) / (edges[-1] - edges[0])
    if abs(measured / kinematics.input_hz - 1.0) > SPEED_MISMATCH:
        warnings.warn(f"the tachometer gives an input frequency of {measured:.4g} Hz, the kinematics "
                      f"{kinematics.input_hz:.4g} Hz: orders follow the tachometer and the kinematic "
                      f"ratios, so check preset=, speed_rad_s or mesh_hz and carrier_hz",
                      UserWarning, stacklevel=stacklevel)
    spline = scipy.interpolate.CubicSpline(k, t_k)
    if np.any(np.diff(t_k) <= 0):
        raise RecordingError("tachometer", "pulse times do not increase after smoothing; "
                             "pass tacho_smoothing=0 or check the tachometer threshold")
    return spline, t_k


def _anti_alias(fs: float, spr: int, carrier_min: float, *, stacklevel: int) -> tuple[np.ndarray | None, float]:
    """The low-pass that ``spr`` samples per revolution need first (or None) and the tracker's passband, Hz."""
    angular_rate = spr * carrier_min  # slowest angular sampling, samples/s
    sos = None
    passband = PASSBAND * 0.5 * fs
    if angular_rate < fs * (1 - 1e-9):
        cutoff = 0.8 * 0.5 * angular_rate
        warnings.warn(f"samples_per_rev={spr} samples the slowest revolution at {angular_rate:.4g} samples/s, "
                      f"below the recording's {fs:g} Hz: low-passing at {cutoff:.4g} Hz first to avoid aliasing",
                      UserWarning, stacklevel=stacklevel)
        sos = scipy.signal.butter(8, cutoff, fs=fs, output="sos")
        # sosfiltfilt's gain 1 / (1 + (f / cutoff)^16) is within 1 % up to 0.78 cutoff
        passband = min(passband, 0.78 * cutoff)
    return sos, passband
