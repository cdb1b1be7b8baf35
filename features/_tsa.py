"""Time-synchronous averaging over the carrier revolution and gear condition indicators.

The TSA of an order-tracked signal is the average of its carrier
revolutions: components locked to the carrier (integer carrier orders) stay,
everything asynchronous averages out, its power falling as 1/N over N
revolutions (McFadden 1987, "A revised model for the extraction of
periodic waveforms by time domain averaging", Mech. Syst. Signal Process.
1(1)).  For a planetary set this is the global TSA over the carrier
revolution, all planets passing the sensor; it does not separate planets.

From the TSA, after Lebold, McClintic, Campbell, Byington & Maynard (2000),
"Review of vibration analysis methods for gearbox diagnostics and
prognostics", Proc. 54th MFPT, sec. 3 (the definitions used here):

* regular signal: the shaft frequency and its harmonics, the mesh harmonics
  and their first-order sidebands: carrier orders 1 .. ``shaft_orders``
  (default :data:`SHAFT_ORDERS` = 3), orders ``round(h M)`` and ``round(h M)
  +- 1`` for every harmonic h up to ``max_order`` (M the mesh order), and the
  mean;
* residual signal: the TSA minus the mean, the shaft orders and the mesh
  harmonics (Lebold et al.: "the shaft frequency and harmonics, and the
  primary meshing frequency and harmonics removed"; MATLAB's
  ``tsaresidual`` removes order 1 and the listed mesh orders);
* difference signal: the TSA minus the regular signal.

Lebold et al. give no count of shaft harmonics.  Three is a choice: the
once-, twice- and three-times-per-revolution components that eccentricity,
misalignment and out-of-roundness of the shaft (here the carrier) make, the
classic 1x, 2x, 3x of machinery diagnostics.  ``shaft_orders=0`` leaves
the shaft orders in the difference and residual signals (mesh components
only, as planetvib did before).

With ``max_order`` (the order tracker's passband, see ``_tracking``) the TSA
is band-limited first: orders above it hold no signal of the recording,
only what the resampling leaves of the content near the Nyquist frequency,
and are set to zero in all four signals.

The harmonic bins are those of the TSA's own DFT (one bin per carrier
order), so a mesh order that is not an integer is rounded: the TSA over the
carrier revolution only holds integer orders.
"""
from __future__ import annotations

import functools
from dataclasses import dataclass, field

import numpy as np
import scipy.fft

from planetvib.errors import ConfigError

from . import _kernels

__all__ = ["tsa", "TsaSignals", "tsa_signals", "condition_indicators", "INDICATORS", "SHAFT_ORDERS"]

#: names of :func:`condition_indicators`' results, in this order
INDICATORS = ("fm0", "fm4", "m6a", "m8a", "na4", "er")
#: carrier (shaft) orders 1 .. SHAFT_ORDERS counted in the regular signal (the module docstring says why 3)
SHAFT_ORDERS = 3


def tsa(x, *, samples_per_rev: int) -> np.ndarray:
    """Time-synchronous average over carrier revolutions.

    Parameters
    ----------
    x : array_like, shape (..., n)
        Order-tracked signal (``order_track``), channel unit U; only the
        first ``n // samples_per_rev`` whole revolutions are used.
    samples_per_rev : int
        Samples per carrier revolution (>= 4).

    Returns
    -------
    ndarray, shape (..., samples_per_rev)
        The average revolution, U; sample j at carrier angle ``2 pi j /
        samples_per_rev``.

    Raises
    ------
    ConfigError
        If ``x`` holds less than one revolution.

    Examples
    --------
    A line at carrier order 5 in unit noise, over 16 revolutions of 128
    samples: the average keeps the line and divides the noise's standard
    deviation by ``sqrt(16) = 4``:

    >>> import numpy as np
    >>> from planetvib.features import tsa
    >>> spr = 128
    >>> phi = 2 * np.pi * np.arange(16 * spr) / spr  # carrier angle, rad
    >>> x = np.cos(5 * phi) + np.random.default_rng(0).standard_normal(phi.size)
    >>> avg = tsa(x, samples_per_rev=spr)
    >>> avg.shape, round(float(np.std(avg - np.cos(5 * phi[:spr]))), 2)
    ((128,), 0.24)
    """
    a = np.asarray(x, dtype=np.float64)
    spr = int(samples_per_rev)
    if spr != samples_per_rev or spr < 4:
        raise ConfigError("samples_per_rev", samples_per_rev, "an integer >= 4")
    revs = a.shape[-1] // spr
    if revs < 1:
        raise ConfigError("x", a.shape, f"at least one revolution ({spr} samples) on the last axis")
    return a[..., : revs * spr].reshape(*a.shape[:-1], revs, spr).mean(axis=-2)


@dataclass(frozen=True, eq=False)
class TsaSignals:
    """The TSA and the signals derived from it (all shape (..., samples_per_rev)).

    Attributes
    ----------
    tsa, regular, residual, difference : ndarray
        Channel unit U; see the module docstring for the definitions.
    mesh_orders : ndarray of int, shape (H,)
        The carrier orders taken as mesh harmonics 1..H.
    mesh_amplitudes : ndarray, shape (..., H)
        Peak amplitude of each mesh harmonic in the TSA, U.
    shaft_orders : ndarray of int, shape (S,)
        The carrier orders taken as the shaft frequency and its harmonics.

    Examples
    --------
    >>> import numpy as np
    >>> from planetvib.features import tsa_signals
    >>> theta = 2 * np.pi * np.arange(256) / 256
    >>> s = tsa_signals(np.cos(20 * theta) + 0.1 * np.cos(7 * theta), mesh_order=20, max_order=60)
    >>> s.mesh_orders.tolist(), np.round(s.mesh_amplitudes, 3).tolist(), s.shaft_orders.tolist()
    ([20, 40, 60], [1.0, 0.0, 0.0], [1, 2, 3])
    >>> round(float(np.abs(s.difference).max()), 3)  # order 7: neither mesh nor shaft
    0.1
    """

    tsa: np.ndarray
    regular: np.ndarray
    residual: np.ndarray
    difference: np.ndarray
    mesh_orders: np.ndarray
    mesh_amplitudes: np.ndarray
    shaft_orders: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))


def _top_order(n: int, max_order: float | None) -> float:
    """The highest order a TSA of n samples keeps: ``max_order``, at most ``n // 2 - 1``."""
    return n // 2 - 1 if max_order is None else min(float(max_order), n // 2 - 1)


def _mesh_orders(n: int, mesh_order: float, max_order: float | None) -> np.ndarray:
    """The TSA orders of the mesh harmonics ``round(h M)`` up to the top order (to 1e-9 of it)."""
    top = _top_order(n, max_order)
    if not (np.isfinite(mesh_order) and mesh_order > 0):
        raise ConfigError("mesh_order", mesh_order, "a mesh order > 0 (mesh_hz / carrier_hz)")
    orders = []
    h = 1
    while round(h * mesh_order) <= top * (1 + 1e-9):
        orders.append(int(round(h * mesh_order)))
        h += 1
    if not orders or orders[0] < 2:
        raise ConfigError("mesh_order", mesh_order, f"a mesh order whose first harmonic lies in "
                          f"orders 2..{top:g} of a {n}-sample TSA (the order tracker's passband)")
    return np.asarray(orders)


def _check_shaft(shaft_orders) -> int:
    try:
        s = int(shaft_orders)
    except (TypeError, ValueError):
        s = -1
    if s != shaft_orders or s < 0:
        raise ConfigError("shaft_orders", shaft_orders, "a whole number of carrier orders >= 0",
                          hint=f"{SHAFT_ORDERS} (orders 1, 2, 3) by default, 0 for none")
    return s


@functools.lru_cache(maxsize=16)
def _part_bins(m: int, orders: tuple[int, ...], shaft: int, top: float | None) -> np.ndarray:
    """(3, m) bool: the bins of the regular signal (DC, shaft orders 1..shaft, mesh orders and their +-1),
    of the mesh part (DC, shaft orders, mesh orders) and of the band (orders <= top; all if None), all
    within the band."""
    o = np.asarray(orders, dtype=np.int64)
    bins = np.zeros((3, m), dtype=bool)
    bins[:2, 0] = True
    bins[:2, 1:min(shaft, m - 1) + 1] = True
    bins[:2, o] = True
    bins[0, o - 1] = True
    bins[0, np.minimum(o + 1, m - 1)] = True
    k = np.arange(m)
    bins[2] = True if top is None else k <= top * (1 + 1e-9)
    bins[:2] &= bins[2]
    bins.setflags(write=False)
    return bins


def _parts_from_spectrum(spec: np.ndarray, n: int, orders: np.ndarray, shaft: int = SHAFT_ORDERS,
                         top: float | None = None):
    """(regular, mesh part, band-limited TSA or None) of TSAs from their rfft ``spec`` (..., n // 2 + 1).

    All from one inverse FFT of the masked spectra stacked; scipy.fft keeps
    the spectrum's precision (complex64 -> float32).  The band-limited TSA
    (orders <= top) is None when the band holds every bin.
    """
    idx_reg, idx_mesh, width = _bin_index(spec.shape[-1], tuple(int(o) for o in orders), int(shaft),
                                          None if top is None else float(top))
    m = spec.shape[-1]
    parts_n = 3 if width < m else 2
    lead = spec.shape[:-1]
    rows = int(np.prod(lead, dtype=np.int64))
    flat = spec.reshape(rows, m)
    # the masked spectra as one batch of rows, padded with zero rows to a
    # multiple of 4 (pocketfft transforms 4 float32 rows at once in SIMD lanes);
    # the few bins of the regular and mesh parts by index, the band as a prefix
    total = parts_n * rows + (-parts_n * rows) % 4
    parts = np.zeros((total, m), dtype=spec.dtype if np.iscomplexobj(spec) else np.complex128)
    parts[:rows, idx_reg] = flat[:, idx_reg]
    parts[rows:2 * rows, idx_mesh] = flat[:, idx_mesh]
    if parts_n == 3:
        parts[2 * rows:3 * rows, :width] = flat[:, :width]
    out = scipy.fft.irfft(parts, n=n, axis=-1, overwrite_x=True)[: parts_n * rows]
    out = out.reshape((parts_n,) + lead + (n,))
    return out[0], out[1], (out[2] if parts_n == 3 else None)


@functools.lru_cache(maxsize=16)
def _bin_index(m: int, orders: tuple[int, ...], shaft: int, top: float | None):
    """The bins of :func:`_part_bins`' regular and mesh parts as index arrays, and the band's width (a
    prefix of the bins)."""
    bins = _part_bins(m, orders, shaft, top)
    idx_reg = np.flatnonzero(bins[0])
    idx_mesh = np.flatnonzero(bins[1])
    for a in (idx_reg, idx_mesh):
        a.setflags(write=False)
    return idx_reg, idx_mesh, int(np.count_nonzero(bins[2]))


def tsa_signals(tsa_signal, *, mesh_order: float, max_order: float | None = None,
                shaft_orders: int = SHAFT_ORDERS) -> TsaSignals:
    """Regular, residual and difference signals of a TSA (Lebold et al. 2000, sec. 3).

    Parameters
    ----------
    tsa_signal : array_like, shape (..., N)
        Time-synchronous average over the carrier revolution, N samples.
    mesh_order : float
        Mesh frequency in carrier orders (> 0); rounded to the nearest
        order for each harmonic.
    max_order : float, optional
        Highest order holding signal (e.g. the order tracker's passband,
        ``OrderTracked.passband_order``): the TSA is band-limited to it (the
        orders above are set to zero; ``tsa`` is then the band-limited TSA)
        and harmonics above it are left out.  Default ``N / 2 - 1`` (no band
        limit).
    shaft_orders : int
        Carrier orders 1 .. shaft_orders counted in the regular signal and
        removed from the residual (default :data:`SHAFT_ORDERS` = 3; 0 for
        none).

    Returns
    -------
    TsaSignals

    Raises
    ------
    ConfigError
        If not even the first mesh harmonic lies below ``max_order``, or
        ``shaft_orders`` is not a whole number >= 0.

    Examples
    --------
    A TSA with the mesh line (order 20), a first-order sideband (21) and a
    line at order 7: the regular signal holds the mesh line and its
    sideband, the difference signal the order-7 line alone, the residual
    both the sideband and the order-7 line:

    >>> import numpy as np
    >>> from planetvib.features import tsa_signals
    >>> theta = 2 * np.pi * np.arange(256) / 256  # one carrier revolution
    >>> x = np.cos(20 * theta) + 0.2 * np.cos(21 * theta) + 0.1 * np.cos(7 * theta)
    >>> s = tsa_signals(x, mesh_order=20)
    >>> s.mesh_orders.tolist()[:3], round(float(s.mesh_amplitudes[0]), 3)
    ([20, 40, 60], 1.0)
    >>> round(float(np.abs(s.difference).max()), 3), round(float(np.abs(s.residual).max()), 3)
    (0.1, 0.3)
    """
    a = np.asarray(tsa_signal, dtype=np.float64)
    n = a.shape[-1]
    shaft = _check_shaft(shaft_orders)
    orders = _mesh_orders(n, mesh_order, max_order)
    spec = np.fft.rfft(a, axis=-1)
    regular, mesh, band = _parts_from_spectrum(spec, n, orders, shaft, None if max_order is None else
                                               _top_order(n, max_order))
    if band is not None:
        a = band
    amps = np.abs(spec[..., orders]) * (2.0 / n)
    return TsaSignals(tsa=a, regular=regular, residual=a - mesh, difference=a - regular,
                      mesh_orders=orders, mesh_amplitudes=amps,
                      shaft_orders=np.arange(1, min(shaft, n // 2) + 1, dtype=np.int64))


def _moments(spec: np.ndarray, tsa_flat: np.ndarray, orders: np.ndarray, shaft: int = SHAFT_ORDERS,
             top: float | None = None) -> np.ndarray:
    """What the indicators need, per TSA row: (B, 10) as ``_kernels.ci_moments``, column 9 the
    sum of the mesh harmonic amplitudes.  ``spec`` (B, N // 2 + 1) = rfft of ``tsa_flat`` (B, N);
    ``top`` the band limit in orders (None: none), as :func:`tsa_signals`.  With a band limit below
    the Nyquist order the TSA comes from the spectrum, and ``tsa_flat`` may be just N."""
    n = tsa_flat if isinstance(tsa_flat, int) else tsa_flat.shape[-1]
    regular, mesh, band = _parts_from_spectrum(spec, n, orders, shaft, top)
    if band is None and isinstance(tsa_flat, int):
        raise ValueError("_moments without a band limit needs the TSA itself")
    mom = _kernels.ci_moments(tsa_flat if band is None else band, regular, mesh)
    mom[:, 9] = (np.abs(spec[:, orders]) * (2.0 / n)).sum(axis=-1)
    return mom


def _finish(mom: np.ndarray, base: np.ndarray | None = None, *, floor: float = 1e-24) -> dict[str, np.ndarray]:
    """The six indicators from moments (..., 10); ``base`` the NA4 baseline variance (same shape).

    A difference (residual) variance below ``floor`` times the squared peak
    of the TSA is rounding noise of a signal without that component: its
    standardised moments are 0/0, NaN.  1e-24 for double precision; the
    feature table, in single precision, uses 1e-12 (a standard deviation
    below 1e-6 of the peak).
    """
    pp, peak, d2, d4, d6, d8, r2, r4, reg_rms, mesh_sum = np.moveaxis(mom, -1, 0)
    scale = peak ** 2
    dvar_ok = d2 > floor * scale
    rvar_ok = r2 > floor * scale
    base = r2 if base is None else base
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        return {
            "fm0": np.where(mesh_sum > 0, pp / mesh_sum, np.nan),
            "fm4": np.where(dvar_ok, d4 / d2 ** 2, np.nan),
            "m6a": np.where(dvar_ok, d6 / d2 ** 3, np.nan),
            "m8a": np.where(dvar_ok, d8 / d2 ** 4, np.nan),
            "na4": np.where(rvar_ok & (base > 0), r4 / base ** 2, np.nan),
            "er": np.where(reg_rms > 0, np.sqrt(d2) / reg_rms, np.nan),
        }


def _running_mean(a: np.ndarray, axis: int) -> np.ndarray:
    """Mean of a[0..j] along ``axis`` for every j (NA4's baseline over the records so far)."""
    axis = axis % a.ndim
    shape = [1] * a.ndim
    shape[axis] = a.shape[axis]
    return np.cumsum(a, axis=axis) / np.arange(1, a.shape[axis] + 1).reshape(shape)


def _flat(a: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(a.reshape(-1, a.shape[-1]))


def condition_indicators(
    tsa_signal, *, mesh_order: float, max_order: float | None = None, na4_variance=None,
    shaft_orders: int = SHAFT_ORDERS,
) -> dict[str, np.ndarray]:
    """Gear condition indicators FM0, FM4, M6A, M8A, NA4 and the energy ratio.

    With ``d`` the difference signal, ``r`` the residual signal, ``N`` the
    samples of one TSA and moments about the signal's own mean (Lebold et al.
    2000, sec. 3, which collects them):

    * FM0 = peak-to-peak of the TSA / sum of the mesh harmonic amplitudes
      (Stewart 1977, "Some useful data analysis techniques for gearbox
      diagnostics", Univ. Southampton, report MHM/R/10/77);
    * FM4 = N sum d^4 / (sum d^2)^2, the kurtosis of d: 3 for Gaussian d
      (Stewart 1977);
    * M6A = N^2 sum d^6 / (sum d^2)^3: 15 for Gaussian d (Martin 1989,
      "Statistical moment analysis as a means of surface damage detection",
      Proc. 7th Int. Modal Analysis Conf.);
    * M8A = N^3 sum d^8 / (sum d^2)^4: 105 for Gaussian d (Martin 1989).
      The normaliser is N^3, the power that makes the ratio independent of
      N (``N^(k/2 - 1)`` for the k-th moment); with N^2 it would shrink as 1/N;
    * NA4 = N sum r^4 / ((1/M) sum_j sum r_j^2)^2, the residual's fourth
      moment normalised by its variance averaged over the M records so far
      (Zakrajsek, Townsend & Decker 1993, "An analysis of gear fault
      detection methods as applied to pitting fatigue failure data", NASA TM
      105950): the trend of kurtosis against a growing baseline;
    * ER = RMS(d) / RMS(regular without its mean) (Swansson 1980, "Gear
      condition monitoring by vibration", after Lebold et al. 2000).

    The regular signal counts the shaft orders 1 .. ``shaft_orders`` (the
    module docstring gives the convention).

    Parameters
    ----------
    tsa_signal : array_like, shape (..., N) or (M, ..., N)
        TSAs over the carrier revolution, unit U.  For NA4 the first axis is
        the record (window) order in time when ``na4_variance`` is None.
    mesh_order : float
        Mesh frequency in carrier orders.
    max_order : float, optional
        Highest order holding signal (the band limit); see :func:`tsa_signals`.
    shaft_orders : int
        Carrier orders counted in the regular signal; see :func:`tsa_signals`.
    na4_variance : array_like, optional
        The baseline residual variance (U^2) for NA4, broadcast against the
        leading axes.  Default: the running mean of the residual variance
        along the first axis (record j uses records 0..j), so that the first
        record's NA4 is its residual kurtosis.

    Returns
    -------
    dict of str to ndarray, shape (...) each
        Keys ``fm0, fm4, m6a, m8a, na4, er``, dimensionless.  A zero-variance
        difference (residual) signal gives NaN for FM4, M6A, M8A (NA4); FM0
        is NaN when the mesh harmonics are all zero.

    Examples
    --------
    The TSA of a healthy mesh (its line and a little noise) and the same
    with a local defect, a short bump on four samples: FM4, the difference
    signal's kurtosis, is near 3 for the first and far above it for the
    second:

    >>> import numpy as np
    >>> from planetvib.features import condition_indicators
    >>> theta = 2 * np.pi * np.arange(256) / 256
    >>> healthy = np.cos(20 * theta) + 0.01 * np.random.default_rng(0).standard_normal(256)
    >>> faulty = healthy.copy()
    >>> faulty[100:104] += 0.5
    >>> ci = condition_indicators(np.stack([healthy, faulty]), mesh_order=20)
    >>> sorted(ci)
    ['er', 'fm0', 'fm4', 'm6a', 'm8a', 'na4']
    >>> np.round(ci["fm4"], 1).tolist()
    [2.8, 37.8]
    """
    a = np.asarray(tsa_signal, dtype=np.float64)
    n = a.shape[-1]
    shaft = _check_shaft(shaft_orders)
    orders = _mesh_orders(n, mesh_order, max_order)
    lead = a.shape[:-1]
    flat = _flat(a)
    top = None if max_order is None else _top_order(n, max_order)
    mom = _moments(np.fft.rfft(flat, axis=-1), flat, orders, shaft, top).reshape(*lead, 10)
    r2 = mom[..., 6]
    if na4_variance is None:
        base = r2 if r2.ndim == 0 else _running_mean(r2, 0)
    else:
        base = np.broadcast_to(np.asarray(na4_variance, dtype=np.float64), r2.shape)
    return _finish(mom, base)
