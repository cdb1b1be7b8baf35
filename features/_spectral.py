"""Spectra, line amplitudes, band powers, spectral shape, spectral kurtosis, envelope.

Every function works on a batch: the last axis of ``x`` is time (or carrier
angle), any leading axes are windows and channels, and the FFTs run over the
whole batch at once (``numpy.fft.rfft(..., axis=-1)``).

Scaling conventions (a tone ``A cos(2 pi f t)`` in the channel's unit):

* :func:`spectrum` is an *amplitude* spectrum: ``2 |X_k| / sum(w)``, the
  window's coherent gain divided out, so a tone centred on a bin reads ``A``.
  Between bins a Hann window reads low by at most 1.42 dB (its scalloping
  loss); :func:`line_amplitude` has no such loss.
* :func:`power_spectrum` is the mean-square per bin, ``|X_k|^2 / (n
  sum(w^2))`` doubled on the one-sided bins, so that its sum is the
  window-weighted mean square ``mean(x^2 w^2) / mean(w^2)`` (Parseval; with a
  rectangular window exactly ``mean(x^2)``), and a tone contributes ``A^2/2``
  whatever its frequency.
* :func:`line_amplitude` fits ``a cos + b sin`` at each known frequency, all
  lines of a window jointly, by weighted least squares (weights: the
  window).  A tone's amplitude comes out exactly on or between bins, and a
  neighbouring line of the model does not leak into it; the Hann weights
  make the leakage of unmodelled lines fall as the cube of their distance in
  bins.  A line the window cannot resolve from its neighbours is NaN, never
  a number: closer than a quarter of a bin to another (:data:`MERGE_BINS`),
  or in a cluster of lines whose joint fit amplifies the noise on its
  amplitude more than tenfold (a variance inflation factor above
  :data:`VIF_MAX`; Marquardt 1970, "Generalized inverses, ridge regression,
  biased linear estimation, and nonlinear estimation", Technometrics
  12(3)).  The other lines of such a cluster keep their values: the fit is
  solved by a truncated pseudo-inverse that drops only the directions the
  window cannot see.
"""
from __future__ import annotations

import functools
import warnings

import numpy as np
import scipy.signal

from planetvib.errors import ConfigError

from . import _kernels

__all__ = [
    "spectrum", "power_spectrum", "order_spectrum", "line_amplitude", "band_powers",
    "spectral_shape", "spectral_kurtosis", "envelope",
]

#: lines closer than this many frequency bins (1/T) cannot be told apart (NaN)
MERGE_BINS = 0.25
#: largest variance inflation factor of a line's fit that is reported: the
#: factor by which fitting the line jointly with its neighbours multiplies
#: the variance of its (a, b) over fitting it alone, from the weighted Gram
#: matrix scaled to a unit diagonal (Marquardt 1970).  100 (noise on the
#: amplitude x10, 20 dB) is a choice: two Hann-weighted lines at the merge
#: distance, a quarter bin apart, give 13, and the worst line of the paper
#: set's 4-revolution windows 12.8; lines that no window of that length
#: resolves (a planet sideband 0.5 bin from the mesh line, with its
#: harmonics and cross terms 0.5 bin apart) give 1e9 and more
VIF_MAX = 100.0
#: singular values below this fraction of the largest are dropped when a fit's
#: block is solved (a truncated pseudo-inverse; double precision keeps ~1e-6
#: of the well-resolved lines' coefficients at this conditioning)
RCOND = 1e-10


def _check_rate(sample_rate: float, name: str = "sample_rate") -> float:
    try:
        fs = float(sample_rate)
    except (TypeError, ValueError):
        raise ConfigError(name, sample_rate, "a finite rate > 0") from None
    if not (np.isfinite(fs) and fs > 0):
        raise ConfigError(name, sample_rate, "a finite rate > 0")
    return fs


def _as_batch(x, *, name: str = "x", min_len: int = 2) -> np.ndarray:
    a = np.asarray(x, dtype=np.float64)
    if a.ndim == 0 or a.shape[-1] < min_len:
        raise ConfigError(name, a.shape, f"an array whose last axis has >= {min_len} samples")
    return a


@functools.lru_cache(maxsize=16)
def _window(window: str, n: int) -> np.ndarray:
    try:
        w = scipy.signal.get_window(window, n, fftbins=True)
    except (ValueError, TypeError) as exc:
        raise ConfigError("window", window, "a window name scipy.signal.get_window knows "
                          "('hann', 'boxcar', 'flattop', ...)", hint=str(exc)) from None
    w = np.asarray(w, dtype=np.float64)
    w.setflags(write=False)
    return w


def spectrum(x, *, sample_rate: float, window: str = "hann") -> tuple[np.ndarray, np.ndarray]:
    """One-sided amplitude spectrum, scaled so that a tone reads its amplitude.

    Parameters
    ----------
    x : array_like, shape (..., n)
        Signal batch; the last axis is time, in the channel's unit.
    sample_rate : float
        Sample rate, Hz (> 0).  For an order-tracked signal pass the samples
        per revolution: the axis is then in orders (see :func:`order_spectrum`).
    window : str
        A ``scipy.signal.get_window`` name; ``"hann"`` by default.

    Returns
    -------
    freqs : ndarray, shape (n // 2 + 1,)
        Frequency axis, Hz (bin k at ``k sample_rate / n``).
    amplitude : ndarray, shape (..., n // 2 + 1)
        ``2 |rfft(x w)| / sum(w)`` (the DC and Nyquist bins not doubled), in
        the channel's unit: ``A`` for ``A cos(2 pi f t)`` with f on a bin.

    Examples
    --------
    A tone of amplitude 2 at 50 Hz, on a bin of a 1 s window, reads 2 at
    50 Hz; half a bin off, the Hann window's scalloping loss shows
    (:func:`line_amplitude` has none):

    >>> import numpy as np
    >>> from planetvib.features import spectrum
    >>> fs = 1000.0
    >>> t = np.arange(1000) / fs
    >>> freqs, amp = spectrum(2.0 * np.cos(2 * np.pi * 50.0 * t), sample_rate=fs)
    >>> k = int(np.argmax(amp))
    >>> float(freqs[k]), round(float(amp[k]), 3)
    (50.0, 2.0)
    >>> _, amp = spectrum(2.0 * np.cos(2 * np.pi * 50.5 * t), sample_rate=fs)
    >>> round(float(amp.max()), 3)
    1.698
    """
    fs = _check_rate(sample_rate)
    a = _as_batch(x)
    n = a.shape[-1]
    w = _window(window, n)
    amp = np.abs(np.fft.rfft(a * w, axis=-1)) * (2.0 / w.sum())
    amp[..., 0] *= 0.5
    if n % 2 == 0:
        amp[..., -1] *= 0.5
    return np.fft.rfftfreq(n, 1.0 / fs), amp


def order_spectrum(x, *, samples_per_rev: int, window: str = "hann") -> tuple[np.ndarray, np.ndarray]:
    """Amplitude spectrum of an order-tracked signal, against carrier orders.

    Parameters
    ----------
    x : array_like, shape (..., n)
        Signal sampled at constant carrier-angle steps (``order_track``).
    samples_per_rev : int
        Samples per carrier revolution (> 0).
    window : str
        Window name, ``"hann"`` by default.

    Returns
    -------
    orders : ndarray, shape (n // 2 + 1,)
        Order axis (multiples of the carrier rotation), resolution
        ``samples_per_rev / n`` = 1 / revolutions in the window.
    amplitude : ndarray, shape (..., n // 2 + 1)
        As :func:`spectrum`, in the channel's unit.

    Examples
    --------
    Eight carrier revolutions of 64 samples each, with a line of amplitude
    0.5 at carrier order 5: the axis is in orders, 1/8 order apart:

    >>> import numpy as np
    >>> from planetvib.features import order_spectrum
    >>> spr = 64
    >>> phi = 2 * np.pi * np.arange(8 * spr) / spr  # carrier angle, rad
    >>> orders, amp = order_spectrum(0.5 * np.sin(5 * phi), samples_per_rev=spr)
    >>> k = int(np.argmax(amp))
    >>> float(orders[k]), round(float(amp[k]), 3), float(orders[1])
    (5.0, 0.5, 0.125)
    """
    return spectrum(x, sample_rate=float(samples_per_rev), window=window)


def power_spectrum(x, *, sample_rate: float, window: str = "hann") -> tuple[np.ndarray, np.ndarray]:
    """One-sided mean-square spectrum (power per bin), summing to the mean square.

    Parameters
    ----------
    x : array_like, shape (..., n)
        Signal batch, last axis time, channel unit U.
    sample_rate : float
        Hz (> 0).
    window : str
        Window name, ``"hann"`` by default.

    Returns
    -------
    freqs : ndarray, shape (n // 2 + 1,)
        Hz.
    power : ndarray, shape (..., n // 2 + 1)
        U^2 per bin; ``power.sum(-1) == mean(x^2 w^2) / mean(w^2)``
        (Parseval), ``mean(x^2)`` for a rectangular window; a tone of
        amplitude A contributes ``A^2 / 2`` in total over its bins.  Divide by
        the bin width ``sample_rate / n`` for a density (U^2/Hz).

    Examples
    --------
    A tone of amplitude 2 holds ``A^2 / 2 = 2`` of power, all within two
    bins of 50 Hz (the Hann window spreads it over three):

    >>> import numpy as np
    >>> from planetvib.features import power_spectrum
    >>> fs = 1000.0
    >>> t = np.arange(1000) / fs
    >>> freqs, p = power_spectrum(2.0 * np.cos(2 * np.pi * 50.0 * t), sample_rate=fs)
    >>> round(float(p.sum()), 3), round(float(p[(freqs >= 48) & (freqs <= 52)].sum()), 3)
    (2.0, 2.0)
    """
    fs = _check_rate(sample_rate)
    a = _as_batch(x)
    n = a.shape[-1]
    w = _window(window, n)
    p = np.abs(np.fft.rfft(a * w, axis=-1)) ** 2 * (2.0 / (n * float(np.sum(w * w))))
    p[..., 0] *= 0.5
    if n % 2 == 0:
        p[..., -1] *= 0.5
    return np.fft.rfftfreq(n, 1.0 / fs), p


def _merged_mask(groups: np.ndarray, merged, n_groups: int) -> np.ndarray:
    """(G,) bool: the groups of the lines in ``merged``."""
    out = np.zeros(n_groups, dtype=bool)
    for m in merged:
        out[groups[m]] = True
    return out


def _group_lines(f: np.ndarray, n: int):
    """Every line its own column of the fit, in order of frequency; drop those at DC or Nyquist.

    ``f`` in cycles per sample.  Returns (centres (G,) ascending, groups (L,)
    with -1 for a dropped line, merged: lists of line indices closer than
    MERGE_BINS bins in a chain, which no window of this length tells apart).
    Close lines stay separate columns (the truncated pseudo-inverse of
    :func:`_solve_block` copes with coincident ones), so that the lines the
    window does resolve keep an exact model of their neighbours.
    """
    res = 1.0 / n
    ok = (f >= MERGE_BINS * res) & (f <= 0.5 - MERGE_BINS * res)
    groups = np.full(f.size, -1, dtype=np.int64)
    centres: list[float] = []
    members: list[list[int]] = []
    for i in np.argsort(f, kind="stable"):
        if not ok[i]:
            continue
        if centres and abs(f[i] - centres[-1]) < MERGE_BINS * res:
            members[-1].append(int(i))
        else:
            members.append([int(i)])
        centres.append(float(f[i]))
        groups[i] = len(centres) - 1
    merged = [sorted(m) for m in members if len(m) > 1]
    return np.asarray(centres, dtype=np.float64), groups, merged


def _solve_block(A: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(inverse, variance inflation of each column) of a symmetric normal-equation block.

    The block is scaled to a unit diagonal; the inflation of column j is
    the diagonal of the scaled block's inverse (Marquardt 1970), from its
    SVD with the singular values floored at the double precision's reach
    (so that a rank-deficient block gives a huge, finite factor).  The
    inverse is the truncated pseudo-inverse (singular values below
    :data:`RCOND` of the largest dropped), the plain inverse when none is.
    """
    d = np.sqrt(np.abs(np.diag(A)))
    d[d == 0] = 1.0
    As = A / d[:, None] / d[None, :]
    U, sv, Vt = np.linalg.svd(As, hermitian=True)
    top = sv.max() if sv.size else 1.0
    vif = (Vt ** 2 / np.maximum(sv, 1e-16 * top)[:, None]).sum(axis=0)
    keep = sv > RCOND * top
    inv_s = np.where(keep, 1.0 / np.where(keep, sv, 1.0), 0.0)
    inv = (Vt.T * inv_s) @ U.T / d[:, None] / d[None, :]
    return inv, vif


def _unresolved_groups(vif_cols: np.ndarray, merged_groups: np.ndarray) -> np.ndarray:
    """(G,) bool: groups NaN to the fit: merged ones and those whose (a, b) inflation exceeds VIF_MAX."""
    v = np.maximum(vif_cols[1::2], vif_cols[2::2])
    return merged_groups | ~(v <= VIF_MAX)


def _mark_unresolved(groups: np.ndarray, bad: np.ndarray, merged) -> tuple[np.ndarray, list[int]]:
    """groups with -1 for the lines of bad groups; and the lines unresolved but not merged."""
    out = groups.copy()
    in_merge = {i for m in merged for i in m}
    hit = np.zeros(groups.size, dtype=bool)
    fitted = groups >= 0
    hit[fitted] = bad[groups[fitted]]
    lost = [int(i) for i in np.flatnonzero(hit) if int(i) not in in_merge]
    out[hit] = -1
    out.setflags(write=False)
    return out, lost


def _dirichlet(d: np.ndarray, n: int) -> np.ndarray:
    """``E(d) = sum_{j<n} exp(-2 pi i d j / n)`` for real d (bins), exactly.

    ``= exp(-i pi d (n - 1) / n) sin(pi d) / sin(pi d / n)``; n where d is a
    multiple of n, 0 at the other integers.
    """
    d = np.asarray(d, dtype=np.float64)
    r = np.round(d)
    on = np.abs(d - r) < 1e-12
    with np.errstate(invalid="ignore", divide="ignore"):
        val = np.exp(-1j * np.pi * d * (n - 1) / n) * (np.sin(np.pi * d) / np.sin(np.pi * d / n))
    return np.where(on, np.where(np.mod(r, n) == 0, float(n), 0.0), val)


def _hann_dtft(f: np.ndarray, n: int) -> np.ndarray:
    """DTFT of the periodic Hann window ``0.5 - 0.5 cos(2 pi j / n)`` at f bins."""
    return 0.5 * _dirichlet(f, n) - 0.25 * _dirichlet(f - 1.0, n) - 0.25 * _dirichlet(f + 1.0, n)


#: half-width, in bins, of the kernel that evaluates a Hann-windowed DTFT
#: from the FFT; what it leaves out falls as the cube of the distance
#: (Hann's sidelobes), below 2e-6 of a line's amplitude at 48 bins
LINE_KERNEL_BINS = 48
#: lines further apart than this, in bins, are solved in separate blocks
BLOCK_GAP_BINS = 64


@functools.lru_cache(maxsize=8)
def _hann_line_solver(n: int, cycles: tuple[float, ...]):
    """Hann-weighted least squares of lines, evaluated from the FFT of the window.

    The normal equations need ``sum_j w_j y_j cos/sin(2 pi f j / n)``: the
    Hann-windowed DTFT of y at f, which the rfft X gives as ``(1/n) sum_k
    X_k [0.5 E(f - k) - 0.25 E(f - 1 - k) - 0.25 E(f + 1 - k)]`` (E the
    Dirichlet kernel).  The bracket falls as 1/|f - k|^3, so
    :data:`LINE_KERNEL_BINS` bins either side suffice; the Gram matrix
    ``X^T W X`` comes in closed form from the window's DTFT.  Work per
    window: one FFT and ~100 multiply-adds per line, instead of n per line.
    Returns (starts, weights, blocks, groups, merged, lost): ``blocks`` the
    (column indices, inverse Gram block) of each cluster of lines;
    ``groups[i]`` -1 for a line not reported (at DC or Nyquist, merged, or
    unresolved); ``merged`` the lists of lines closer than
    :data:`MERGE_BINS`; ``lost`` the other lines whose variance inflation
    exceeds :data:`VIF_MAX`.
    """
    f = np.asarray(cycles, dtype=np.float64)
    centres, groups, merged = _group_lines(f, n)
    fb = np.concatenate([[0.0], centres * n])  # bins; the constant as a line at 0
    K = LINE_KERNEL_BINS
    starts = np.floor(fb).astype(np.int64) - K
    k = starts[:, None] + np.arange(2 * K + 2)[None, :]
    d = fb[:, None] - k
    weights = (0.5 * _dirichlet(d, n) - 0.25 * _dirichlet(d - 1.0, n) - 0.25 * _dirichlet(d + 1.0, n)) / n
    # Gram matrix of the columns [1, cos_1, sin_1, ...] under the weights:
    # sum w cos_a cos_b = Re(W(a - b) + W(a + b)) / 2, and so on.
    g = centres * n
    size = 1 + 2 * g.size
    A = np.empty((size, size))
    A[0, 0] = n / 2.0
    W1 = _hann_dtft(g, n)
    A[0, 1::2] = A[1::2, 0] = W1.real
    A[0, 2::2] = A[2::2, 0] = -W1.imag
    Wm = _hann_dtft(g[:, None] - g[None, :], n)
    Wp = _hann_dtft(g[:, None] + g[None, :], n)
    A[1::2, 1::2] = 0.5 * (Wm.real + Wp.real)
    A[2::2, 2::2] = 0.5 * (Wm.real - Wp.real)
    # sum w cos_a sin_b = (-Im W(a + b) - Im W(b - a)) / 2
    A[1::2, 2::2] = 0.5 * (-Wp.imag - Wm.T.imag)
    A[2::2, 1::2] = A[1::2, 2::2].T
    # Lines further apart than BLOCK_GAP_BINS hardly couple (the Gram entry
    # falls as the cube of the distance: below 1e-6 of the diagonal at 64
    # bins), so the normal equations split into independent blocks, one per
    # cluster of lines (a mesh harmonic with its sidebands): solving them
    # apart costs the sum of the squared block sizes instead of the square
    # of the sum.
    cols = [[0]]  # the constant goes with the first cluster if it is near DC, else alone
    for i, gi in enumerate(g):
        col = [1 + 2 * i, 2 + 2 * i]
        if i == 0:
            if gi < BLOCK_GAP_BINS:
                cols[0] += col
            else:
                cols.append(col)
        elif gi - g[i - 1] < BLOCK_GAP_BINS:
            cols[-1] += col
        else:
            cols.append(col)
    blocks = []
    vif = np.ones(size)
    for c in cols:
        idx = np.asarray(c, dtype=np.int64)
        inv, v = _solve_block(A[np.ix_(idx, idx)])
        vif[idx] = v
        idx.setflags(write=False)
        inv.setflags(write=False)
        blocks.append((idx, inv))
    for arr in (starts, weights):
        arr.setflags(write=False)
    bad = _unresolved_groups(vif, _merged_mask(groups, merged, g.size))
    groups, lost = _mark_unresolved(groups, bad, merged)
    return starts, np.ascontiguousarray(weights), blocks, groups, merged, lost


@functools.lru_cache(maxsize=8)
def _line_solver(n: int, cycles: tuple[float, ...], window: str):
    """Weighted least-squares solver for lines at ``cycles`` (cycles per sample), any window.

    Returns (S, groups, merged, lost): ``coef = x @ S.T`` gives the constant
    and (a, b) per fitted line; ``groups[i]`` is the column group of line
    i (-1 for a line not reported: at or next to DC, beyond Nyquist, merged
    with another or unresolved; see :func:`_hann_line_solver`).  Cached:
    every window of a recording shares one geometry.
    The explicit design matrix costs n multiply-adds per line and window;
    Hann windows take :func:`_hann_line_solver` instead.
    """
    f = np.asarray(cycles, dtype=np.float64)
    centres, groups, merged = _group_lines(f, n)
    c = centres
    k = np.arange(n, dtype=np.float64)
    # phase in whole cycles taken modulo 1 before 2 pi: keeps the argument of
    # cos small for high lines in long windows
    ph = 2.0 * np.pi * np.mod(np.outer(k, c), 1.0)
    X = np.empty((n, 1 + 2 * c.size))
    X[:, 0] = 1.0
    X[:, 1::2] = np.cos(ph)
    X[:, 2::2] = np.sin(ph)
    w = _window(window, n)
    Xw = X * w[:, None]
    inv, vif = _solve_block(Xw.T @ X)
    S = inv @ Xw.T
    S.setflags(write=False)
    bad = _unresolved_groups(vif, _merged_mask(groups, merged, c.size))
    groups, lost = _mark_unresolved(groups, bad, merged)
    return S, groups, merged, lost


@functools.lru_cache(maxsize=8)
def _hann_line_packed(n: int, cycles: tuple[float, ...]):
    """:func:`_hann_line_solver`'s kernels and blocks packed as flat arrays for ``_kernels.hann_line_fit``."""
    starts, weights, blocks, groups, merged, lost = _hann_line_solver(n, cycles)
    idx = np.concatenate([i for i, _ in blocks]).astype(np.int64)
    ptr = np.cumsum([0] + [i.size for i, _ in blocks]).astype(np.int64)
    inv = np.concatenate([np.ascontiguousarray(g).ravel() for _, g in blocks])
    inv_ptr = np.cumsum([0] + [g.size for _, g in blocks]).astype(np.int64)
    packed = (starts, np.ascontiguousarray(weights.real), np.ascontiguousarray(weights.imag), idx, ptr, inv, inv_ptr)
    for arr in packed:
        arr.setflags(write=False)
    return packed, groups, merged, lost


def _hann_fit_rfft(X: np.ndarray, n: int, cycles: tuple[float, ...]):
    """Hann-weighted line fit from rffts ``X`` (B, n // 2 + 1) of rows of length n.

    Returns (coef (B, 1 + 2G): constant, then a, b per group; groups;
    merged; lost), as :func:`_hann_line_solver` describes.  One kernel
    (``_kernels.hann_line_fit``) evaluates the windowed DTFTs from the FFT
    and solves the blocks of the normal equations (not BLAS: a multithreaded
    BLAS spends far more waking its threads than these small products take,
    17 ms against 0.5 ms).
    """
    packed, groups, merged, lost = _hann_line_packed(n, cycles)
    X = np.ascontiguousarray(X)
    if X.dtype not in (np.complex64, np.complex128):
        X = X.astype(np.complex128)
    Xf = X.view(np.float32 if X.dtype == np.complex64 else np.float64)
    return _kernels.hann_line_fit(Xf, n, *packed), groups, merged, lost


def _fit_warnings(freqs, merged, lost, resolution: float, *, stacklevel: int,
                  longer: str = "use a longer window") -> None:
    """Warn of the lines a fit could not resolve (NaN); ``longer`` says how to get a longer window."""
    if merged:
        names = "; ".join(" & ".join(f"{freqs[i]:g}" for i in m) for m in merged)
        warnings.warn(f"lines closer than {MERGE_BINS} of the resolution ({resolution:g}) cannot be told apart: "
                      f"NaN: {names}; {longer} to separate them", UserWarning, stacklevel=stacklevel)
    if lost:
        names = ", ".join(f"{freqs[i]:g}" for i in lost)
        warnings.warn(f"lines the window's resolution ({resolution:g}) cannot separate from their neighbours "
                      f"(the fit would amplify their noise more than {VIF_MAX ** 0.5:g}x): NaN: {names}; "
                      f"{longer}", UserWarning, stacklevel=stacklevel)


def _amplitudes(coef: np.ndarray, groups: np.ndarray) -> np.ndarray:
    """Line amplitudes (B, L) from fit coefficients; NaN for lines not fitted."""
    valid = groups >= 0
    if not valid.any():
        return np.full((coef.shape[0], groups.size), np.nan)
    a, b = coef[:, 1::2], coef[:, 2::2]
    # sqrt(a^2 + b^2): 7x faster than np.hypot, the same to rounding; hypot
    # only where the squares overflow
    with np.errstate(over="ignore"):
        amp_g = np.sqrt(a * a + b * b)
    if np.isinf(amp_g).any():
        amp_g = np.hypot(a, b)
    return np.where(valid, amp_g[:, np.where(valid, groups, 0)], np.nan)


def line_amplitude(
    x, *, sample_rate: float, frequencies, window: str = "hann", return_phase: bool = False
):
    """Peak amplitude (and phase) of sinusoidal lines at known frequencies.

    All lines are fitted jointly with a constant, ``x ~ c + sum_i a_i cos(2
    pi f_i t) + b_i sin(2 pi f_i t)``, by least squares weighted with the
    window, over every window of the batch at once (one matrix product).
    Lines the window cannot resolve are NaN and a warning names them: lines
    closer together than a quarter of the resolution ``sample_rate / n``,
    and lines whose joint fit would amplify their noise more than tenfold
    (:data:`VIF_MAX`).  They stay in the fit, so that the lines it does
    resolve keep their exact values.

    Parameters
    ----------
    x : array_like, shape (..., n)
        Signal batch, last axis time (or carrier angle), channel unit U.
    sample_rate : float
        Hz; for an order-tracked signal the samples per revolution, and then
        ``frequencies`` are orders.
    frequencies : array_like, shape (L,)
        Line frequencies, Hz (or orders).  Lines within a quarter of a bin of
        0 or of the Nyquist frequency, or beyond it, get NaN, and so do
        lines the window cannot resolve.
    window : str
        Weights of the fit; ``"hann"`` (default) keeps lines that the model
        leaves out from leaking in; ``"boxcar"`` is the plain fit.
    return_phase : bool
        Also return the phases.

    Returns
    -------
    amplitude : ndarray, shape (..., L)
        ``sqrt(a^2 + b^2)``, U: ``A`` for a tone ``A cos(2 pi f t + phi)``.
    phase : ndarray, shape (..., L)
        Only with ``return_phase``: ``phi`` in rad, t = 0 at the first sample.

    Warns
    -----
    UserWarning
        If lines were merged or cannot be resolved (NaN).

    Examples
    --------
    Two tones, one between bins: their amplitudes and the phase of the first
    come out exactly, with no scalloping loss:

    >>> import numpy as np
    >>> from planetvib.features import line_amplitude
    >>> fs = 1000.0
    >>> t = np.arange(1000) / fs
    >>> x = 1.5 * np.cos(2 * np.pi * 52.3 * t + 0.4) + 0.3 * np.cos(2 * np.pi * 120.0 * t)
    >>> amp, phase = line_amplitude(x, sample_rate=fs, frequencies=[52.3, 120.0], return_phase=True)
    >>> np.round(amp, 3).tolist(), round(float(phase[0]), 3)
    ([1.5, 0.3], 0.4)
    """
    fs = _check_rate(sample_rate)
    a = _as_batch(x, min_len=4)
    freqs = np.atleast_1d(np.asarray(frequencies, dtype=np.float64))
    if freqs.ndim != 1 or not np.all(np.isfinite(freqs)):
        raise ConfigError("frequencies", frequencies, "a 1-D array of finite frequencies")
    n = a.shape[-1]
    key = tuple(float(v) for v in freqs / fs)
    lead = a.shape[:-1]
    flat = a.reshape(-1, n)
    if window == "hann":
        coef, groups, merged, lost = _hann_fit_rfft(np.fft.rfft(flat, axis=-1), n, key)
    else:
        S, groups, merged, lost = _line_solver(n, key, window)
        coef = flat @ S.T
    _fit_warnings(freqs, merged, lost, fs / n, stacklevel=3)
    amp = _amplitudes(coef, groups).reshape(*lead, freqs.size)
    if not return_phase:
        return amp
    valid = groups >= 0
    ph = np.full((coef.shape[0], freqs.size), np.nan)
    if valid.any():
        ph = np.where(valid, np.arctan2(-coef[:, 2::2], coef[:, 1::2])[:, np.where(valid, groups, 0)], np.nan)
    return amp, ph.reshape(*lead, freqs.size)


def band_powers(x, *, sample_rate: float, bands_hz, window: str = "hann") -> np.ndarray:
    """Mean-square power in frequency bands.

    Parameters
    ----------
    x : array_like, shape (..., n)
        Signal batch, channel unit U.  Remove the mean first if DC must not
        count in the lowest band.
    sample_rate : float
        Hz.
    bands_hz : sequence of (lo, hi)
        Band edges, Hz, ``0 <= lo < hi``; a bin at f counts in ``[lo, hi)``.
    window : str
        Window of the power spectrum.

    Returns
    -------
    ndarray, shape (..., n_bands)
        U^2: the sum of :func:`power_spectrum` over the band's bins.  A band
        that starts at or above the Nyquist frequency is NaN; one that
        straddles it holds what lies below.

    Examples
    --------
    Tones of amplitude 1 at 50 Hz and 2 at 200 Hz put ``A^2 / 2`` into the
    band that holds each:

    >>> import numpy as np
    >>> from planetvib.features import band_powers
    >>> fs = 1000.0
    >>> t = np.arange(1000) / fs
    >>> x = np.cos(2 * np.pi * 50 * t) + 2 * np.cos(2 * np.pi * 200 * t)
    >>> p = band_powers(x, sample_rate=fs, bands_hz=[(0, 100), (100, 300), (300, 500)])
    >>> np.round(p, 3).tolist()
    [0.5, 2.0, 0.0]
    """
    freqs, p = power_spectrum(x, sample_rate=sample_rate, window=window)
    fs = _check_rate(sample_rate)
    bands = np.asarray(bands_hz, dtype=np.float64)
    if bands.ndim != 2 or bands.shape[1] != 2 or np.any(bands[:, 0] < 0) or np.any(bands[:, 1] <= bands[:, 0]):
        raise ConfigError("bands_hz", bands_hz, "a sequence of (lo, hi) pairs in Hz with 0 <= lo < hi")
    # cumulative sum once, then each band is a difference of two entries
    cum = np.concatenate([np.zeros(p.shape[:-1] + (1,)), np.cumsum(p, axis=-1)], axis=-1)
    lo = np.searchsorted(freqs, bands[:, 0], side="left")
    hi = np.searchsorted(freqs, bands[:, 1], side="left")
    out = cum[..., hi] - cum[..., lo]
    out[..., bands[:, 0] >= fs / 2] = np.nan
    return out


def spectral_shape(x, *, sample_rate: float, window: str = "hann") -> tuple[np.ndarray, np.ndarray]:
    """Spectral centroid and spread of the power spectrum.

    Parameters
    ----------
    x : array_like, shape (..., n)
        Signal batch.
    sample_rate : float
        Hz.
    window : str
        Window of the power spectrum.

    Returns
    -------
    centroid : ndarray, shape (...)
        ``sum f P / sum P``, Hz (Peeters 2004, "A large set of audio
        features", sec. 6.1); NaN for a row with no power.
    spread : ndarray, shape (...)
        ``sqrt(sum (f - centroid)^2 P / sum P)``, Hz.

    Examples
    --------
    Two equal tones at 100 and 300 Hz: the power's centroid lies midway, its
    spread is half their distance:

    >>> import numpy as np
    >>> from planetvib.features import spectral_shape
    >>> fs = 1000.0
    >>> t = np.arange(1000) / fs
    >>> centroid, spread = spectral_shape(np.cos(2 * np.pi * 100 * t) + np.cos(2 * np.pi * 300 * t),
    ...                                   sample_rate=fs)
    >>> round(float(centroid), 1), round(float(spread), 1)
    (200.0, 100.0)
    """
    freqs, p = power_spectrum(x, sample_rate=sample_rate, window=window)
    total = p.sum(axis=-1)
    with np.errstate(invalid="ignore", divide="ignore"):
        c = np.einsum("...k,k->...", p, freqs) / total
        m2 = np.einsum("...k,k->...", p, freqs ** 2) / total - c ** 2
    return c, np.sqrt(np.maximum(m2, 0.0))


def spectral_kurtosis(x, *, sample_rate: float, nperseg: int = 256) -> tuple[np.ndarray, np.ndarray]:
    """Spectral kurtosis over the short-time Fourier transform.

    ``SK(f) = <|X(t, f)|^4> / <|X(t, f)|^2>^2 - 2``, the average over the
    STFT frames: 0 for stationary
    Gaussian noise, large where the signal is impulsive (Antoni 2006, "The
    spectral kurtosis: a useful tool for characterising non-stationary
    signals", Mech. Syst. Signal Process. 20, eq. 11).  Frames: Hann,
    ``nperseg`` samples, side by side (no overlap).

    Parameters
    ----------
    x : array_like, shape (..., n)
        Signal batch, n >= 2 nperseg.
    sample_rate : float
        Hz.
    nperseg : int
        Frame length, samples (>= 8).

    Returns
    -------
    freqs : ndarray, shape (nperseg // 2 - 2,)
        Hz, bins 2 .. nperseg/2 - 1: DC and Nyquist are left out (their STFT
        values are real, so their SK is not comparable), and so is bin 1,
        where the Hann window leaks each frame's mean.
    sk : ndarray, shape (..., nperseg // 2 - 2)
        Dimensionless; NaN where a frequency holds no power.

    Examples
    --------
    Gaussian noise has a spectral kurtosis near 0; the same noise with an
    impulse every 2048 samples (every eighth frame) has a large one:

    >>> import numpy as np
    >>> from planetvib.features import spectral_kurtosis
    >>> noise = np.random.default_rng(0).standard_normal(8192)
    >>> freqs, sk = spectral_kurtosis(noise, sample_rate=8192.0)
    >>> freqs.size, float(freqs[0]), round(float(sk.mean()), 1)
    (126, 64.0, -0.1)
    >>> impulsive = noise.copy()
    >>> impulsive[128::2048] += 40.0
    >>> round(float(spectral_kurtosis(impulsive, sample_rate=8192.0)[1].mean()), 1)
    2.8
    """
    fs = _check_rate(sample_rate)
    nperseg = int(nperseg)
    if nperseg < 8:
        raise ConfigError("nperseg", nperseg, "a frame length >= 8 samples")
    a = _as_batch(x, min_len=2 * nperseg)
    count = a.shape[-1] // nperseg
    # frames side by side, no overlap: half the work of half-overlapping
    # frames, for an estimator variance (about 4 / count for Gaussian noise)
    # that depends on the number of independent frames anyway
    frames = a[..., : count * nperseg].reshape(*a.shape[:-1], count, nperseg)
    w = _window("hann", nperseg)
    spec = np.fft.rfft(frames * w, axis=-1)[..., 2:nperseg // 2]
    p2 = spec.real ** 2 + spec.imag ** 2
    m2 = p2.mean(axis=-2)
    m4 = (p2 * p2).mean(axis=-2)
    with np.errstate(invalid="ignore", divide="ignore"):
        sk = m4 / m2 ** 2 - 2.0
    sk[~(m2 > 0)] = np.nan
    freqs = np.fft.rfftfreq(nperseg, 1.0 / fs)[2:nperseg // 2]
    return freqs, sk


def envelope(x) -> np.ndarray:
    """Envelope of each row: the magnitude of the analytic signal of ``x - mean``.

    Parameters
    ----------
    x : array_like, shape (..., n)
        Signal batch, unit U.

    Returns
    -------
    ndarray, shape (..., n)
        ``|hilbert(x - mean(x))|``, U (``scipy.signal.hilbert``, FFT-based
        over the batch axis).

    Examples
    --------
    A 100 Hz carrier amplitude-modulated 50 % at 5 Hz: the envelope swings
    between 0.5 and 1.5:

    >>> import numpy as np
    >>> from planetvib.features import envelope
    >>> t = np.arange(1000) / 1000.0
    >>> x = (1 + 0.5 * np.cos(2 * np.pi * 5 * t)) * np.cos(2 * np.pi * 100 * t)
    >>> env = envelope(x)
    >>> round(float(env.min()), 3), round(float(env.max()), 3)
    (0.5, 1.5)
    """
    a = _as_batch(x)
    return np.abs(scipy.signal.hilbert(a - a.mean(axis=-1, keepdims=True), axis=-1))
