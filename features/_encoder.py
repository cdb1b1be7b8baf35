"""Features from shaft-encoder edges: instantaneous angular speed and transmission error.

An incremental encoder gives one edge per mark (``EncoderTrack``: ``lines_per_rev``
marks, edge times in s).  Edge i is at the member's angle ``2 pi i / N``
(N = ``lines_per_rev``; angle 0 at the first edge, counted positive in the
member's own direction of rotation: edges carry no direction).  Every mark is
assumed counted: a missed edge would shift every later angle by ``2 pi / N``,
so windows with an interval over 1.5 times their mean interval are NaN.

Two signals come from the edges (``features/ENCODER_FEATURES.md``):

* the instantaneous angular speed (IAS) of each encoder by the elapsed-time
  method, ``(2 pi / N) / (t_{i+1} - t_i)``, one value per mark interval, at
  the interval's mid-angle: uniform samples in the member's own angle
  (:func:`ias`);
* the transmission error (TE) between an input and an output encoder,
  ``theta_out - ratio theta_in`` with ``ratio = output speed / input speed``,
  at the output edges, resampled uniformly in carrier angle
  (:func:`transmission_error`).

:func:`encoder_features` cuts both into the acceleration features' analysis
windows (start and end times, s) and gives per window their RMS and
peak-to-peak about the window mean and their lines at carrier order 1, each
planet set's rotation order relative to the carrier, its +-1 carrier-order
sidebands and the mesh order, peak amplitudes as for the acceleration lines
(``A cos(k phi)`` reads ``A``).  :func:`encoder_feature_names` lists the
columns without data.

Lines come from a least-squares fit on each window (constant, linear trend
and the named lines, Hann-weighted like the acceleration lines' fit in
``_spectral``).  Lines closer together than the window resolves, closer to
order 0, or above what the encoders sample, are NaN (:data:`MIN_SEPARATION_BINS`).

Cost: 0.25 µs per edge (0.6 s for 60 s of two 1024-line encoders on the
paper set, 2.5 million edges, 128 windows), most of it building and
evaluating the two cubic splines (scipy); per window only a product of the
samples with a cached (columns, n) solver.  Nothing here is a loop over
samples in Python, so no numba kernel.
"""
from __future__ import annotations

import functools
import math
import warnings
from dataclasses import dataclass, field
from typing import Any, Mapping, Sequence

import numpy as np
import scipy.interpolate

from planetvib.encoders import EncoderTrack
from planetvib.errors import ConfigError

from ._kinematics import Kinematics

__all__ = [
    "ias", "transmission_error", "encoder_features", "encoder_feature_names", "encoder_pair",
    "EncoderFeatures", "ENCODER_FAMILIES",
]

#: the encoder feature families, in column order
ENCODER_FAMILIES = ("ias", "te")
#: the per-window statistics before the lines
_STATS = ("rms", "p2p")
#: lines closer than this many bins (1 / T carrier orders, T the window's
#: length in carrier revolutions) to another line, to order 0 or to the top
#: of the encoders' band are NaN.  One bin is the Rayleigh resolution; there
#: two Hann-weighted lines' coefficient variance is 1.33 times that of a line
#: alone (3.6 at half a bin, 12.9 at a quarter, where the acceleration fit
#: merges lines).
MIN_SEPARATION_BINS = 1.0
#: lines closer than this many bins are one column of the fit (and NaN):
#: keeps the normal equations solvable for coincident orders
_MERGE_BINS = 0.25
#: an interval longer than this times the window's mean interval is a missed edge
GAP_FACTOR = 1.5
#: fewest samples a window needs for its statistics and lines
MIN_WINDOW_SAMPLES = 16
#: Gram matrices above this condition number give NaN lines
_COND_LIMIT = 1e10
#: µrad per rad: the unit of the TE features
_URAD = 1e6

# reasons a line is NaN in a window, by code
_OK, _NEAR_DC, _ABOVE, _UNRESOLVED, _ILL = range(5)
_REASONS = {
    _NEAR_DC: "within {sep:g} bin of order 0 (the constant and trend of the fit)",
    _ABOVE: "within {sep:g} bin of, or above, the highest order the encoders sample ({top:.4g})",
    _UNRESOLVED: "closer than {sep:g} bin (1/T carrier orders) to another line",
    _ILL: "the fit's normal equations are ill-conditioned",
}


# --- names -------------------------------------------------------------------------


def _planet_suffix(i: int) -> str:
    # the acceleration features' planet-set suffixes (FEATURES.md): p, p2, p3, ...
    return "p" if i == 0 else f"p{i + 1}"


def _line_suffixes(n_planet_sets: int) -> list[str]:
    out = ["c1"]
    for s in range(n_planet_sets):
        p = _planet_suffix(s)
        out += [p, f"{p}-1c", f"{p}+1c"]
    return out + ["mesh1"]


def _line_orders(kinematics: Kinematics) -> np.ndarray:
    """Carrier orders of the lines, in :func:`_line_suffixes` order (a negative P - 1 taken as |P - 1|)."""
    orders = [1.0]
    for p in kinematics.planet_orders:
        orders += [p, abs(p - 1.0), p + 1.0]
    return np.array(orders + [kinematics.mesh_order], dtype=np.float64)


def _ias_prefix(name: str) -> str:
    return f"enc.{name}.ias"


def _te_prefix(input_name: str, output_name: str) -> str:
    return f"te.{input_name}-{output_name}"


#: the suffix of an IAS line's speed-normalised twin: the line over the input speed (FEATURES.md, "Speed")
W1_SUFFIX = "w1"


def encoder_feature_names(
    *,
    encoders: Sequence[str],
    n_planet_sets: int,
    input_name: str | None = None,
    output_name: str | None = None,
    speed_twins: bool = False,
) -> list[str]:
    """The columns that :func:`encoder_features` returns, in order, without data.

    Parameters
    ----------
    encoders : sequence of str
        Encoder names (``EncoderTrack.name``), in the order the tracks are given.
    n_planet_sets : int
        Planet sets of the kinematics (``len(kinematics.planet_hz)``), >= 0.
    input_name, output_name : str, optional
        The encoder pair of the transmission error; both or neither.
    speed_twins : bool
        Whether the columns hold the IAS lines' speed-normalised twins (the
        ones :func:`encoder_features` adds when given ``speed_rad_s``, as
        ``extract_features`` does).

    Returns
    -------
    list of str
        ``enc.<name>.ias.<suffix>`` for every encoder, then
        ``te.<input>-<output>.<suffix>``; suffixes ``rms``, ``p2p``, ``c1``,
        then per planet set ``p``, ``p-1c``, ``p+1c`` (``p2``, ``p2-1c``, ...
        for the next sets), then ``mesh1``.  IAS columns in rad/s, TE columns
        in µrad.  With ``speed_twins``, each encoder's IAS columns are
        followed by its lines' twins ``enc.<name>.ias.<line>.w1``
        (dimensionless: the line over the input speed); the TE lines, angles,
        have none.

    Examples
    --------
    >>> from planetvib.features import encoder_feature_names
    >>> names = encoder_feature_names(encoders=["ring1", "sun"], n_planet_sets=1, input_name="ring1",
    ...                               output_name="sun")
    >>> names[:7]
    ['enc.ring1.ias.rms', 'enc.ring1.ias.p2p', 'enc.ring1.ias.c1', 'enc.ring1.ias.p', 'enc.ring1.ias.p-1c',
     'enc.ring1.ias.p+1c', 'enc.ring1.ias.mesh1']
    >>> names[-2:], len(names)
    (['te.ring1-sun.p+1c', 'te.ring1-sun.mesh1'], 21)
    """
    names = [str(e) for e in encoders]
    if len(set(names)) != len(names):
        raise ConfigError("encoders", names, "distinct encoder names")
    if isinstance(n_planet_sets, bool) or not isinstance(n_planet_sets, (int, np.integer)) or n_planet_sets < 0:
        raise ConfigError("n_planet_sets", n_planet_sets, "a whole number of planet sets >= 0")
    if (input_name is None) != (output_name is None):
        raise ConfigError("input_name/output_name", (input_name, output_name),
                          "both encoder names of the transmission error, or neither")
    lines = _line_suffixes(int(n_planet_sets))
    sufs = list(_STATS) + lines
    twins = [f"{ln}.{W1_SUFFIX}" for ln in lines] if speed_twins else []
    out = [f"{_ias_prefix(e)}.{s}" for e in names for s in sufs + twins]
    if input_name is not None:
        out += [f"{_te_prefix(input_name, output_name)}.{s}" for s in sufs]
    return out


def encoder_pair(tracks: Sequence[EncoderTrack], *, input_member: str | None) -> tuple[str, str] | None:
    """The (input, output) encoder names of the transmission error, or None.

    Parameters
    ----------
    tracks : sequence of EncoderTrack
        A recording's encoders.
    input_member : str or None
        The member driven at the input (a simulated run's label
        ``input_member``).

    Returns
    -------
    (str, str) or None
        The one encoder on ``input_member`` and the one encoder on another
        member; None when there is not exactly one of each.
    """
    if not input_member:
        return None
    inp = [t for t in tracks if t.member == input_member]
    out = [t for t in tracks if t.member != input_member]
    if len(inp) != 1 or len(out) != 1:
        return None
    return inp[0].name, out[0].name


# --- the two signals ---------------------------------------------------------------


def _intervals(track: EncoderTrack) -> np.ndarray:
    """Mark intervals, s; from the integer counter ticks when the clock is known (exact differences)."""
    if track.clock_hz is not None:
        return np.diff(track.ticks()).astype(np.float64) / track.clock_hz
    return np.diff(track.times)


def ias(track: EncoderTrack) -> tuple[np.ndarray, np.ndarray]:
    """Instantaneous angular speed by the elapsed-time method, in the member's angle.

    ``omega_i = (2 pi / N) / (t_{i+1} - t_i)``: the mean speed over the
    interval between edges i and i + 1, placed at the interval's mid-angle
    ``2 pi (i + 1/2) / N`` (exact for a speed linear in angle).  Elapsed-time
    method after André, Girardin, Bourdon, Antoni & Rémond (2014),
    "Precision of the IAS monitoring system based on the elapsed time method
    in the spectral domain", Mech. Syst. Signal Process. 44, 14-30, who
    analyse its two errors: the average over one mark interval (to first
    order a moving average over ``2 pi / N`` of angle, response
    ``sinc(q / N)`` at q cycles per revolution; :func:`encoder_features`
    divides its lines by it) and the quantisation of the times.

    Parameters
    ----------
    track : EncoderTrack
        The edges (>= 2).  With ``clock_hz`` the intervals are taken from
        the integer counter ticks, so their differences are exact.

    Returns
    -------
    angle_rad : ndarray, shape (n_edges - 1,)
        Mid-angle of each interval, rad, in the member's own angle (0 at the
        first edge, positive in its direction of rotation): uniform steps of
        ``2 pi / N``.
    speed_rad_s : ndarray, shape (n_edges - 1,)
        Mean speed over each interval, rad/s (> 0).  With a counter clock of
        ``f`` Hz each interval is known to within ``1 / f`` s, so the speed
        to within a relative ``1 / (f (t_{i+1} - t_i) - 1)``.

    Raises
    ------
    ConfigError
        If the track has fewer than 2 edges, or two edges on one clock tick.

    Examples
    --------
    A 256-line encoder on a member turning at 10 rev/s (62.83 rad/s) with an
    angle fluctuation ``0.01 sin(2 pi 2.5 t)`` rad, whose speed swings by
    ``0.01 2 pi 2.5 = 0.157`` rad/s either way:

    >>> import numpy as np
    >>> from planetvib.encoders import EncoderTrack
    >>> from planetvib.features import ias
    >>> t = np.linspace(0.0, 1.0, 100001)
    >>> theta = 2 * np.pi * 10.0 * t + 0.01 * np.sin(2 * np.pi * 2.5 * t)
    >>> edges = np.interp(np.arange(2560) * (2 * np.pi / 256), theta, t)  # when each mark passes
    >>> angle, speed = ias(EncoderTrack(member="ring1", lines_per_rev=256, times=edges))
    >>> angle.size, round(float(angle[1] - angle[0]), 5)  # 2 pi / 256 apart
    (2559, 0.02454)
    >>> round(float(speed.mean()), 2), round(float(speed.max() - speed.min()), 3)
    (62.83, 0.314)
    """
    if not isinstance(track, EncoderTrack):
        raise ConfigError("track", type(track).__name__, "a planetvib.encoders.EncoderTrack")
    if track.n_edges < 2:
        raise ConfigError("track", repr(track), "an encoder track with at least 2 edges")
    dt = _intervals(track)
    if not np.all(dt > 0):
        raise ConfigError("track", repr(track), "edges on distinct clock ticks",
                          hint="the counter clock is too slow for this speed and line count")
    step = 2.0 * np.pi / track.lines_per_rev
    angle = (np.arange(dt.size, dtype=np.float64) + 0.5) * step
    return angle, step / dt


def _angles(track: EncoderTrack) -> np.ndarray:
    return np.arange(track.n_edges, dtype=np.float64) * (2.0 * np.pi / track.lines_per_rev)


def _increasing(c: np.ndarray, h: np.ndarray) -> bool:
    """Whether a piecewise cubic (``CubicSpline.c``, shape (4, m); piece i on [0, h_i]) has a
    slope > 0 everywhere: its slope ``3 c0 s^2 + 2 c1 s + c2`` at both ends of every piece and,
    where it is convex with its vertex inside, at the vertex ``s = -c1 / (3 c0)``."""
    c0, c1, c2 = c[0], c[1], c[2]
    if not (np.all(c2 > 0) and np.all(3 * c0 * h * h + 2 * c1 * h + c2 > 0)):
        return False
    with np.errstate(divide="ignore", invalid="ignore"):
        s = -c1 / (3 * c0)
        inside = (c0 > 0) & (s > 0) & (s < h)
        return bool(np.all(c2[inside] - c1[inside] ** 2 / (3 * c0[inside]) > 0))


def _angle_interpolant(track: EncoderTrack, *, stacklevel: int):
    """The member's angle (rad) as a function of time (s) through its edges.

    A not-a-knot cubic spline through (t_i, 2 pi i / N): on an angle
    fluctuation of 1e-4 rad its error is 1.5e-10 of the fluctuation at
    carrier order 1, 8e-6 at the mesh order with 22 edges per mesh period,
    against 2e-4 for PCHIP and 5e-3 for straight lines (1024 lines on the
    paper set's input at 121 rad/s; ``tests/test_encoder_features.py``
    measures it).  PCHIP's limited slopes make it shape-safe but only
    third-order accurate; the curve here is an almost straight line, on which
    the spline stays monotone.  If it does not (its slope <= 0 anywhere:
    checked exactly, piece by piece), PCHIP is used instead, with a warning.
    """
    t = track.times
    th = _angles(track)
    spline = scipy.interpolate.CubicSpline(t, th)
    if _increasing(spline.c, np.diff(t)):
        return spline
    warnings.warn(f"encoder {track.name!r}: the cubic spline through its edges is not monotone (a stalled or "
                  f"reversing shaft?); PCHIP used instead, less accurate between edges", UserWarning,
                  stacklevel=stacklevel)
    return scipy.interpolate.PchipInterpolator(t, th)


def _check_ratio(name: str, value: Any, meaning: str) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ConfigError(name, value, f"{meaning}, a finite number > 0") from None
    if not (math.isfinite(v) and v > 0):
        raise ConfigError(name, value, f"{meaning}, a finite number > 0",
                          hint="edge counts carry no direction: give the ratio of the speeds' magnitudes")
    return v


@dataclass(frozen=True, eq=False)
class _TeSignal:
    """The TE on its uniform carrier-angle grid, and how times map to that grid."""

    te_rad: np.ndarray  # (m,), on grid points k_first .. k_first + m - 1
    k_first: int
    samples_per_rev: int
    carrier_per_input: float
    input_angle: Any  # interpolant: input angle (rad) at a time (s)
    top_order: float  # highest carrier order the two encoders sample


def _te_signal(input_track: EncoderTrack, output_track: EncoderTrack, *, ratio, carrier_per_input,
               samples_per_rev, stacklevel: int) -> _TeSignal:
    for nm, tr in (("input_track", input_track), ("output_track", output_track)):
        if not isinstance(tr, EncoderTrack):
            raise ConfigError(nm, type(tr).__name__, "a planetvib.encoders.EncoderTrack")
        if tr.n_edges < 4:
            raise ConfigError(nm, repr(tr), "an encoder track with at least 4 edges")
    r = _check_ratio("ratio", ratio, "the output speed over the input speed")
    c = _check_ratio("carrier_per_input", carrier_per_input, "carrier revolutions per input revolution")
    out_per_carrier = r / c  # output revolutions per carrier revolution
    if samples_per_rev is None:
        spr = int(math.ceil(output_track.lines_per_rev * out_per_carrier - 1e-9))
    else:
        spr = samples_per_rev
        if isinstance(spr, bool) or not isinstance(spr, (int, np.integer)) or spr < 8:
            raise ConfigError("samples_per_rev", samples_per_rev, "a whole number of samples per carrier "
                              "revolution >= 8, or None for the output encoder's edges per revolution")
        spr = int(spr)
    spr = max(spr, 8)
    t_in = input_track.times
    t_out = output_track.times
    inside = (t_out >= t_in[0]) & (t_out <= t_in[-1])
    if np.count_nonzero(inside) < 4:
        raise ConfigError("output_track", repr(output_track),
                          f"edges inside the input encoder's span ({t_in[0]:.6g} .. {t_in[-1]:.6g} s)")
    theta_in = _angle_interpolant(input_track, stacklevel=stacklevel + 1)
    # TE at the output edges, where the output angle is exact (Smith 2003):
    # theta_out - ratio theta_in, theta_in interpolated at the output edges
    th_in = theta_in(t_out[inside])
    te = _angles(output_track)[inside] - r * th_in
    phi = c * th_in  # the reference: carrier angle from the input encoder, rad
    # mean and linear trend in carrier angle removed (least squares): the
    # arbitrary zero of the two encoders and any error of the nominal ratio
    # (which grows linearly with the input angle)
    A = np.column_stack([np.ones_like(phi), phi - phi.mean()])
    te = te - A @ np.linalg.lstsq(A, te, rcond=None)[0]
    # the same not-a-knot spline resamples the (small, smooth) TE uniformly in carrier angle
    k0 = int(math.ceil(phi[0] * spr / (2 * np.pi) - 1e-9))
    k1 = int(math.floor(phi[-1] * spr / (2 * np.pi) + 1e-9))
    if k1 - k0 + 1 < 4:
        raise ConfigError("samples_per_rev", spr, "enough samples per carrier revolution for 4 TE samples")
    grid = np.arange(k0, k1 + 1, dtype=np.float64) * (2 * np.pi / spr)
    te_u = scipy.interpolate.CubicSpline(phi, te)(grid)
    top = 0.5 * min(input_track.lines_per_rev / c, output_track.lines_per_rev * out_per_carrier, float(spr))
    return _TeSignal(te_rad=te_u, k_first=k0, samples_per_rev=spr, carrier_per_input=c, input_angle=theta_in,
                     top_order=top)


def transmission_error(
    input_track: EncoderTrack,
    output_track: EncoderTrack,
    *,
    ratio: float,
    carrier_per_input: float,
    samples_per_rev: int | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Transmission error between an input and an output encoder, uniform in carrier angle.

    ``TE = theta_out - ratio theta_in``, ``ratio = output speed / input
    speed``: the issue's "output angle minus the input angle over the
    kinematic ratio" with the kinematic ratio taken as the reduction
    ``input speed / output speed = 1 / ratio``.  So the TE is an angle of
    the output shaft: how far the output is from where a perfect
    transmission would put it (the definition of Smith, J.D. (2003), *Gear
    Noise and Vibration*, 2nd ed., Marcel Dekker; measured with an encoder on
    each shaft as in Rémond, D. (1998), "Practical performances of high-speed
    measurement of gear transmission error or torsional vibrations with
    optical encoders", Meas. Sci. Technol. 9, 347-353, and, for gear faults,
    Li et al. (2019), Chinese J. Mech. Eng., doi 10.1186/s10033-019-0324-z,
    who difference the input and output encoders' signals).  Each encoder's angle
    is ``2 pi i / N`` at its edge i, positive in its own direction of
    rotation, so ``ratio`` is the ratio of the speeds' magnitudes.

    The input angle is interpolated at the output edges by a not-a-knot cubic
    spline through its edges (see ``_angle_interpolant``: 1.5e-10 of a
    1e-4 rad fluctuation at carrier order 1, 8e-6 at 22 edges per period,
    against 2e-4 for PCHIP).  The TE's mean and linear trend in carrier
    angle are removed (least squares over the whole overlap of the two
    tracks: the encoders' arbitrary zeros and any error of the nominal
    ratio), and the TE is resampled by the same kind of spline at uniform
    steps of carrier angle ``phi = carrier_per_input theta_in``, so that its
    orders are carrier orders like the acceleration lines'.

    Parameters
    ----------
    input_track, output_track : EncoderTrack
        The input and output member's edges (>= 4 each), on one time base.
    ratio : float
        Output speed over input speed, > 0 (magnitudes; for a simulated run
        ``labels[f"{output}_hz"] / labels[f"{input}_hz"]``).
    carrier_per_input : float
        Carrier revolutions per input revolution, > 0
        (``kinematics.carrier_hz / input_hz``).
    samples_per_rev : int, optional
        Samples per carrier revolution of the result (>= 8); by default the
        output encoder's edges per carrier revolution, rounded up.

    Returns
    -------
    angle_rad : ndarray, shape (m,)
        Carrier angle, rad, uniform steps of ``2 pi / samples_per_rev``;
        0 at the input encoder's first edge.
    te_rad : ndarray, shape (m,)
        Transmission error, rad of output angle, mean and linear trend
        removed.  Only output edges inside the input's span are used.

    Raises
    ------
    ConfigError
        If a track is not an EncoderTrack with >= 4 edges, a ratio is not
        > 0 (edge counts carry no direction), or the tracks do not overlap.

    Examples
    --------
    An input encoder turning at 10 rev/s and an output encoder on the
    carrier at a quarter of its speed, the output lagging and leading by
    100 µrad at carrier order 20:

    >>> import numpy as np
    >>> from planetvib.encoders import EncoderTrack
    >>> from planetvib.features import line_amplitude, transmission_error
    >>> t = np.linspace(0.0, 1.0, 100001)
    >>> theta_in = 2 * np.pi * 10.0 * t
    >>> phi = 0.25 * theta_in  # carrier angle
    >>> theta_out = phi + 1e-4 * np.sin(20 * phi)
    >>> def marks(theta, lines=256):  # the times at which the marks of an encoder on angle theta pass
    ...     return np.interp(np.arange(int(theta[-1] * lines / (2 * np.pi))) * (2 * np.pi / lines), theta, t)
    >>> tin = EncoderTrack(member="ring1", lines_per_rev=256, times=marks(theta_in))
    >>> tout = EncoderTrack(member="carrier", lines_per_rev=256, times=marks(theta_out))
    >>> angle, te = transmission_error(tin, tout, ratio=0.25, carrier_per_input=0.25)
    >>> round(float(angle[1] - angle[0]), 5)  # 256 samples per carrier revolution
    0.02454
    >>> amp = line_amplitude(te, sample_rate=256, frequencies=[20.0])  # carrier order 20, rad
    >>> round(float(amp[0]) * 1e6, 1)
    100.0
    """
    sig = _te_signal(input_track, output_track, ratio=ratio, carrier_per_input=carrier_per_input,
                     samples_per_rev=samples_per_rev, stacklevel=3)
    k = sig.k_first + np.arange(sig.te_rad.size, dtype=np.float64)
    return k * (2 * np.pi / sig.samples_per_rev), sig.te_rad


# --- the line fit ------------------------------------------------------------------


@functools.lru_cache(maxsize=16)
def _solver(n: int, cycles: tuple[float, ...], top: float, min_sep: float):
    """Hann-weighted least squares of a constant, a linear trend and lines on n uniform samples.

    ``cycles``: each line's frequency in cycles per sample; ``top``: the
    highest frequency the samples carry (cycles per sample, <= 0.5).
    Returns (S (1 + 1 + 2G, n), column group of each line (-1: not in the
    fit), reason code per line (:data:`_OK` for a reported line)).  The
    weights are the periodic Hann window of the acceleration lines' fit
    (``_spectral.line_amplitude``): the lines that the model leaves out (the
    planet orders' harmonics, mesh sidebands) leak in as the cube of their
    distance in bins.  Cached: a recording's windows have a few lengths.
    """
    f = np.asarray(cycles, dtype=np.float64)
    res = 1.0 / n
    reason = np.full(f.size, _OK, dtype=np.int64)
    reason[f < min_sep * res] = _NEAR_DC
    reason[f > top - min_sep * res] = _ABOVE
    in_fit = (f >= _MERGE_BINS * res) & (f <= min(top, 0.5) - _MERGE_BINS * res)
    idx = np.flatnonzero(in_fit)
    idx = idx[np.argsort(f[idx], kind="stable")]
    groups = np.full(f.size, -1, dtype=np.int64)
    centres: list[list[int]] = []
    for i in idx:
        if centres and f[i] - f[centres[-1][-1]] < _MERGE_BINS * res:
            centres[-1].append(int(i))
        else:
            centres.append([int(i)])
        groups[i] = len(centres) - 1
    # a line the fit leaves out, or shares a column with another, is never reported
    reason[~in_fit & (reason == _OK)] = np.where(f[~in_fit & (reason == _OK)] < 0.25, _NEAR_DC, _ABOVE)
    fs_ = f[idx]
    for i in idx:
        close = np.count_nonzero(np.abs(fs_ - f[i]) < max(min_sep, _MERGE_BINS) * res)
        if close > 1 and reason[i] == _OK:  # itself and another
            reason[i] = _UNRESOLVED
    g = np.array([np.mean(f[m]) for m in centres], dtype=np.float64)
    j = np.arange(n, dtype=np.float64)
    X = np.empty((n, 2 + 2 * g.size))
    X[:, 0] = 1.0
    X[:, 1] = (j - 0.5 * (n - 1)) / n
    ph = 2.0 * np.pi * np.mod(np.outer(j, g), 1.0)  # phase in cycles mod 1: small arguments
    X[:, 2::2] = np.cos(ph)
    X[:, 3::2] = np.sin(ph)
    w = 0.5 - 0.5 * np.cos(2.0 * np.pi * j / n)
    Xw = X * w[:, None]
    A = Xw.T @ X
    cond = np.linalg.cond(A)
    if not (np.isfinite(cond) and cond <= _COND_LIMIT):
        reason[reason == _OK] = _ILL
        S = np.linalg.pinv(A) @ Xw.T
    else:
        S = np.linalg.solve(A, Xw.T)
    for arr in (S, groups, reason):
        arr.setflags(write=False)
    return S, groups, reason


def _fit_lines(rows: np.ndarray, cycles: np.ndarray, top: float, min_sep: float):
    """Line amplitudes (B, L) of rows (B, n) and the reason codes (L,)."""
    n = rows.shape[1]
    S, groups, reason = _solver(n, tuple(float(v) for v in cycles), float(top), float(min_sep))
    coef = rows @ S.T
    a, b = coef[:, 2::2], coef[:, 3::2]
    amp_g = np.hypot(a, b)
    amp = np.full((rows.shape[0], cycles.size), np.nan)
    ok = reason == _OK
    amp[:, ok] = amp_g[:, groups[ok]]
    return amp, reason


# --- windows -----------------------------------------------------------------------


def _check_windows(windows) -> np.ndarray:
    try:
        w = np.array(windows, dtype=np.float64)
    except (TypeError, ValueError):
        raise ConfigError("windows", type(windows).__name__, "an array (n_windows, 2) of start and end times, s") \
            from None
    if w.size == 0:
        return w.reshape(0, 2)
    if w.ndim != 2 or w.shape[1] != 2:
        raise ConfigError("windows", w.shape, "shape (n_windows, 2): start and end times, s")
    good = np.isfinite(w).all(axis=1)
    if np.any(w[good, 1] <= w[good, 0]):
        bad = int(np.flatnonzero(good & (w[:, 1] <= w[:, 0]))[0])
        raise ConfigError(f"windows[{bad}]", tuple(w[bad]), "a window whose end is after its start, s")
    return w


def _covered(track: EncoderTrack, windows: np.ndarray) -> np.ndarray:
    """Windows (W,) that lie within the track's edges, without a missed edge.

    A missed edge doubles one interval; an interval longer than
    :data:`GAP_FACTOR` times the window's mean interval flags it (the mean,
    not the median: one doubled interval among thousands moves it by their
    inverse count).
    """
    t = track.times
    ok = np.isfinite(windows).all(axis=1)
    if t.size < 3:
        return np.zeros(windows.shape[0], dtype=bool)
    ok &= (windows[:, 0] >= t[0]) & (windows[:, 1] <= t[-1])
    if not ok.any():
        return ok
    dt = np.diff(t)
    sel = np.flatnonzero(ok)
    i0 = np.searchsorted(t, windows[sel, 0], side="right") - 1  # the edge at or before the start
    i1 = np.searchsorted(t, windows[sel, 1], side="left")  # the edge at or after the end
    count = i1 - i0
    enough = count >= 2
    longest = np.zeros(sel.size)
    if enough.any():
        # the largest interval dt[i0:i1] of each window: reduceat over (start, end) pairs, on dt
        # with a sentinel so that an end at the last edge is a valid index
        bounds = np.column_stack([i0[enough], i1[enough]]).ravel()
        longest[enough] = np.maximum.reduceat(np.append(dt, 0.0), bounds)[::2]
    mean = (t[i1] - t[i0]) / np.maximum(count, 1)
    ok[sel] = enough & (longest <= GAP_FACTOR * mean)
    return ok


def _window_block(y: np.ndarray, starts: np.ndarray, stops: np.ndarray, ok: np.ndarray, cycles: np.ndarray,
                  top: float, min_sep: float, gain: np.ndarray | None, scale: float):
    """Statistics and lines of the windows ``y[starts:stops]``: (W, 2 + L) and the reason codes (W, L)."""
    W = starts.size
    L = cycles.size
    out = np.full((W, 2 + L), np.nan)
    reasons = np.full((W, L), -1, dtype=np.int64)  # -1: the window itself has no data
    lengths = stops - starts
    ok = ok & (lengths >= MIN_WINDOW_SAMPLES)
    for n in np.unique(lengths[ok]):
        sel = np.flatnonzero(ok & (lengths == n))
        rows = np.stack([y[s:s + n] for s in starts[sel]])
        dev = rows - rows.mean(axis=1, keepdims=True)
        out[sel, 0] = np.sqrt(np.mean(dev * dev, axis=1))
        out[sel, 1] = rows.max(axis=1) - rows.min(axis=1)
        amp, reason = _fit_lines(rows, cycles, top, min_sep)
        if gain is not None:
            amp = amp / gain
        out[sel, 2:] = amp
        reasons[sel] = reason
    return out * scale, reasons


# --- the features ------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class EncoderFeatures:
    """The encoder features of one recording's windows.

    Attributes
    ----------
    columns : dict of str to ndarray, shape (n_windows,)
        In :func:`encoder_feature_names` order; empty without encoders.
        IAS columns in rad/s, TE columns in µrad.
    computed : tuple of str
        The families computed, from :data:`ENCODER_FAMILIES` (``"ias"``, ``"te"``).
    skipped : dict of str to str
        Each family not computed, and why (for ``df.attrs["families"]["skipped"]``).
    notes : tuple of str
        Why some values of the computed families are NaN: windows the
        encoders do not cover or with a missed edge, lines the windows
        cannot resolve or the encoders do not sample.

    Examples
    --------
    What :func:`encoder_features` returns for a recording without encoders:
    no columns, and both families skipped with the reason:

    >>> from planetvib.features import Kinematics, encoder_features
    >>> feats = encoder_features([], kinematics=Kinematics(mesh_hz=50.0, carrier_hz=2.5), windows=[[0.0, 0.8]],
    ...                          member_hz={})
    >>> feats.columns, feats.computed, feats.skipped["te"]
    ({}, (), 'the recording has no encoders')
    """

    columns: dict[str, np.ndarray]
    computed: tuple[str, ...] = ()
    skipped: dict[str, str] = field(default_factory=dict)
    notes: tuple[str, ...] = ()


def _window_list(idx: np.ndarray, total: int) -> str:
    shown = ", ".join(str(int(i)) for i in idx[:8]) + (", ..." if idx.size > 8 else "")
    return f"window{'s' if idx.size > 1 else ''} {shown} ({idx.size} of {total})"


def _line_notes(prefix: str, suffixes: list[str], reasons: np.ndarray, top: float, min_sep: float,
                revs: float) -> list[str]:
    notes = []
    W = reasons.shape[0]
    for li, suf in enumerate(suffixes):
        for code in (_NEAR_DC, _ABOVE, _UNRESOLVED, _ILL):
            hit = np.flatnonzero(reasons[:, li] == code)
            if hit.size:
                why = _REASONS[code].format(sep=min_sep, top=top)
                notes.append(f"{prefix}.{suf}: NaN in {_window_list(hit, W)}: {why}; windows of about "
                             f"{revs:.3g} carrier revolutions resolve {min_sep / revs:.3g} orders")
    return notes


def encoder_features(
    tracks: Sequence[EncoderTrack],
    *,
    kinematics: Kinematics,
    windows,
    member_hz: Mapping[str, float],
    input_name: str | None = None,
    output_name: str | None = None,
    samples_per_rev: int | None = None,
    min_separation: float = MIN_SEPARATION_BINS,
    speed_rad_s=None,
) -> EncoderFeatures:
    """IAS and transmission-error features of a recording's encoders, per analysis window.

    For every window ``[t0, t1)`` (s) and every encoder, the IAS
    (:func:`ias`, elapsed-time method, André et al. 2014) over the intervals
    whose mid-time lies in the window: ``rms`` and ``p2p`` of its
    fluctuation about the window mean (rad/s; averages over the member's
    angle, in which the samples are uniform) and its lines.  For the input
    and output pair, the same of the transmission error
    (:func:`transmission_error`) on its carrier-angle grid, in µrad.

    Lines, in carrier orders: ``c1`` (order 1), per planet set s
    ``p``/``p2``/... (P_s = planet_hz_s / carrier_hz, the planet's rotation
    relative to the carrier), ``p-1c`` and ``p+1c`` (P_s -+ 1; |P_s - 1| if
    negative), ``mesh1`` (mesh_hz / carrier_hz).  Each is the peak amplitude
    ``sqrt(a^2 + b^2)`` of ``a cos(k phi) + b sin(k phi)`` (phi the carrier
    angle) in a joint least-squares fit with a constant and a linear trend,
    weighted by a Hann window over the window's samples, as the acceleration
    lines are (``FEATURES.md``): ``A cos(k phi + c)`` reads ``A``.  The IAS
    samples are uniform in the member's angle theta, and phi = theta
    carrier_hz / member_hz: a carrier order k is ``k carrier_hz / member_hz``
    cycles per member revolution.  IAS lines are divided by the elapsed-time
    estimator's response at their order, ``sinc(q / N)`` (q cycles per
    member revolution; 0.9972 at the paper set's mesh order on a 1024-line
    sun encoder), so that a speed fluctuation ``A cos(k phi)`` reads ``A``;
    an angle fluctuation ``a sin(k phi)`` reads ``a k 2 pi carrier_hz`` in
    the IAS lines and ``1e6 a`` in the TE lines.

    A line is NaN in a window (and ``notes`` says why) when it lies closer
    than ``min_separation`` bins (1 / T carrier orders for a window of T
    carrier revolutions) to another line or to order 0, or within that of
    the highest order the encoders sample (half the edges per carrier
    revolution; for the TE, of the coarser of the two encoders).  A window
    is NaN when an encoder's edges do not span it, when it holds an interval
    longer than 1.5 times its mean interval (a missed edge), when it holds fewer
    than 16 samples, or when its start or end is NaN.

    Parameters
    ----------
    tracks : sequence of EncoderTrack
        The recording's encoders, on the recording's time base (s from its
        start, like ``windows``); distinct names.  Empty: no columns, both
        families skipped.
    kinematics : Kinematics
        ``carrier_hz``, ``planet_hz``, ``mesh_hz`` (Hz).
    windows : array_like, shape (n_windows, 2)
        Start and end of each analysis window, s: the acceleration features'
        windows (whole carrier revolutions); a row of NaN gives a NaN row.
    member_hz : mapping of str to float
        Rotation frequency of each encoder's member, Hz (> 0, magnitudes):
        a simulated run's labels ``<member>_hz``.  Only ratios are used
        (member_hz / carrier_hz, output over input), so the nominal values
        serve at any speed.
    input_name, output_name : str, optional
        Names of the encoders on the input and the output member
        (:func:`encoder_pair`); both or neither.  Neither: no TE family.
    samples_per_rev : int, optional
        TE samples per carrier revolution; see :func:`transmission_error`.
    min_separation : float
        Bins (1 / T carrier orders) within which lines are NaN; > 0,
        default :data:`MIN_SEPARATION_BINS` = 1.
    speed_rad_s : array_like, shape (n_windows,), optional
        The input member's mean speed over each window, rad/s (NaN where
        unknown; ``extract_features`` passes its ``input.speed_rad_s``).
        When given, each IAS line gets a twin ``<line>.w1``, the line divided
        by it: dimensionless, constant across speed for a fixed angular
        fluctuation (an angle ``a sin(k phi)`` gives the IAS line ``a k
        2 pi carrier_hz``, proportional to the speed; FEATURES.md, "Speed").

    Returns
    -------
    EncoderFeatures
        ``columns`` (named as :func:`encoder_feature_names` gives them,
        shape (n_windows,) each; IAS in rad/s, TE in µrad), ``computed``,
        ``skipped`` (family -> reason) and ``notes``.

    Raises
    ------
    ConfigError
        If an argument is invalid: a member missing from ``member_hz``,
        duplicate encoder names, an unknown ``input_name``/``output_name``,
        windows not of shape (n, 2) or ending before they start.

    Examples
    --------
    A 256-line input encoder (10 rev/s, an angle fluctuation of 0.01 rad at
    carrier order 1) and one on the carrier (2.5 rev/s, a transmission
    error of 100 µrad at the mesh order 20), over one window of two carrier
    revolutions.  The input's IAS line ``c1`` reads ``0.01 2 pi 2.5`` rad/s,
    the TE's ``mesh1`` 100 µrad:

    >>> import numpy as np
    >>> from planetvib.encoders import EncoderTrack
    >>> from planetvib.features import Kinematics, encoder_features
    >>> t = np.linspace(0.0, 1.0, 100001)
    >>> phi = 2 * np.pi * 2.5 * t  # carrier angle
    >>> theta_in = 4 * phi + 0.01 * np.sin(phi)
    >>> theta_out = theta_in / 4 + 1e-4 * np.sin(20 * phi)
    >>> def marks(theta, lines=256):  # the times at which the marks of an encoder on angle theta pass
    ...     return np.interp(np.arange(int(theta[-1] * lines / (2 * np.pi))) * (2 * np.pi / lines), theta, t)
    >>> tracks = [EncoderTrack(member="ring1", lines_per_rev=256, times=marks(theta_in)),
    ...           EncoderTrack(member="carrier", lines_per_rev=256, times=marks(theta_out))]
    >>> kin = Kinematics(mesh_hz=50.0, carrier_hz=2.5, planet_hz=(7.5,))
    >>> feats = encoder_features(tracks, kinematics=kin, windows=[[0.05, 0.85]],
    ...                          member_hz={"ring1": 10.0, "carrier": 2.5}, input_name="ring1", output_name="carrier")
    >>> feats.computed, feats.skipped
    (('ias', 'te'), {})
    >>> round(float(feats.columns["enc.ring1.ias.c1"][0]), 4), round(float(feats.columns["te.ring1-carrier.mesh1"][0]))
    (0.1571, 100)
    """
    if not isinstance(kinematics, Kinematics):
        raise ConfigError("kinematics", type(kinematics).__name__, "a planetvib.features.Kinematics")
    tracks = list(tracks) if tracks is not None else []
    for i, tr in enumerate(tracks):
        if not isinstance(tr, EncoderTrack):
            raise ConfigError(f"tracks[{i}]", type(tr).__name__, "a planetvib.encoders.EncoderTrack")
    names = [t.name for t in tracks]
    win = _check_windows(windows)
    W = win.shape[0]
    sep = float(min_separation)
    if not (math.isfinite(sep) and sep > 0):
        raise ConfigError("min_separation", min_separation, "a separation in bins > 0 (default 1)")
    by_name = {t.name: t for t in tracks}
    _check_pair(input_name, output_name, names)
    inv_speed = _inverse_speed(speed_rad_s, W) if speed_rad_s is not None else None
    all_names = encoder_feature_names(encoders=names, n_planet_sets=len(kinematics.planet_hz),
                                      input_name=input_name, output_name=output_name,
                                      speed_twins=speed_rad_s is not None)
    freq = _member_frequencies(tracks, member_hz)
    if not tracks:
        reason = "the recording has no encoders"
        return EncoderFeatures(columns={}, skipped={"ias": reason, "te": reason})

    orders = _line_orders(kinematics)
    sufs = _line_suffixes(len(kinematics.planet_hz))
    columns: dict[str, np.ndarray] = {}
    notes: list[str] = []
    computed: list[str] = []
    skipped: dict[str, str] = {}
    ias_any = False
    for tr in tracks:
        ias_any |= _ias_family(tr, win, orders, sufs, freq[tr.name] / kinematics.carrier_hz, sep, inv_speed,
                               columns, notes)
    if ias_any:
        computed.append("ias")
    else:
        skipped["ias"] = "no window lies within an encoder's edges: " + "; ".join(
            n for n in notes if n.startswith("enc."))
    if input_name is None:
        skipped["te"] = ("no input and output encoder pair: the transmission error needs an encoder on the "
                         "input member and one on the output member")
    else:
        why_not = _te_family(by_name[input_name], by_name[output_name], win, orders, sufs,
                             ratio=freq[output_name] / freq[input_name],
                             carrier_per_input=kinematics.carrier_hz / freq[input_name],
                             samples_per_rev=samples_per_rev, sep=sep, columns=columns, notes=notes)
        if why_not is None:
            computed.append("te")
        else:
            skipped["te"] = why_not
    assert list(columns) == all_names
    return EncoderFeatures(columns=columns, computed=tuple(computed), skipped=skipped, notes=tuple(notes))


def _check_pair(input_name: str | None, output_name: str | None, names: list[str]) -> None:
    """Refuse a transmission-error pair that is half given, names an unknown encoder or one encoder twice."""
    if (input_name is None) != (output_name is None):
        raise ConfigError("input_name/output_name", (input_name, output_name),
                          "both encoder names of the transmission error, or neither")
    if input_name is not None:
        for arg, nm in (("input_name", input_name), ("output_name", output_name)):
            if nm not in names:
                raise ConfigError(arg, nm, f"one of the encoders {names}")
        if input_name == output_name:
            raise ConfigError("output_name", output_name, "an encoder other than input_name")


def _inverse_speed(speed_rad_s, W: int) -> np.ndarray:
    """1 / the input speed of each of the W windows, s/rad (NaN where it is unknown or not > 0)."""
    try:
        speed = np.array(speed_rad_s, dtype=np.float64).reshape(-1)
    except (TypeError, ValueError):
        raise ConfigError("speed_rad_s", type(speed_rad_s).__name__,
                          "an array of the input speed per window, rad/s") from None
    if speed.size != W:
        raise ConfigError("speed_rad_s", speed.size, f"one input speed per window ({W} values), rad/s")
    with np.errstate(divide="ignore"):
        return np.where(speed > 0, 1.0 / speed, np.nan)


def _member_frequencies(tracks: list[EncoderTrack], member_hz: Mapping[str, float]) -> dict[str, float]:
    """Each encoder's member rotation frequency from ``member_hz``, Hz, by encoder name (checked > 0)."""
    freq = {}
    for tr in tracks:
        if tr.member not in member_hz:
            raise ConfigError("member_hz", sorted(member_hz), f"a frequency for member {tr.member!r} "
                              f"(encoder {tr.name!r})", hint=f"a simulated run's label {tr.member}_hz")
        freq[tr.name] = _check_ratio(f"member_hz[{tr.member!r}]", member_hz[tr.member],
                                     "the member's rotation frequency in Hz")
    return freq


def _ias_family(tr: EncoderTrack, win: np.ndarray, orders: np.ndarray, sufs: list[str], member_per_carrier: float,
                sep: float, inv_speed: np.ndarray | None, columns: dict, notes: list) -> bool:
    """One encoder's IAS columns (and their ``.w1`` twins) into ``columns``, why some are NaN into ``notes``;
    whether any window has them."""
    prefix = _ias_prefix(tr.name)
    block = np.full((win.shape[0], 2 + orders.size), np.nan)
    W = win.shape[0]
    any_window = False
    if tr.n_edges < MIN_WINDOW_SAMPLES + 1:
        notes.append(f"{prefix}: NaN: the encoder has {tr.n_edges} edges, fewer than one window needs "
                     f"({MIN_WINDOW_SAMPLES + 1})")
    else:
        _, speed = ias(tr)
        mid_t = 0.5 * (tr.times[1:] + tr.times[:-1])
        ok = _covered(tr, win)
        safe = np.where(np.isfinite(win), win, 0.0)
        starts = np.searchsorted(mid_t, safe[:, 0], side="left")
        stops = np.searchsorted(mid_t, safe[:, 1], side="left")
        per_member_rev = tr.lines_per_rev  # samples per member revolution
        cycles = orders / member_per_carrier / per_member_rev  # cycles per sample
        top_cycles = 0.5
        # the elapsed-time average's response (ias); lines at or above 0.5 cycles are NaN anyway
        gain = np.where(cycles < top_cycles, np.sinc(cycles), 1.0)
        block, reasons = _window_block(speed, starts, stops, ok, cycles, top_cycles, sep, gain=gain, scale=1.0)
        uncovered = np.flatnonzero(reasons[:, 0] == -1)
        if uncovered.size:
            notes.append(f"{prefix}: NaN in {_window_list(uncovered, W)}: the encoder's edges do not span "
                         f"the window, it misses an edge, or it holds fewer than {MIN_WINDOW_SAMPLES} "
                         f"intervals")
        revs = float(np.median(stops[ok] - starts[ok])) / per_member_rev / member_per_carrier \
            if ok.any() else float("nan")
        notes += _line_notes(prefix, sufs, reasons, top_cycles * per_member_rev * member_per_carrier, sep, revs)
        any_window = bool(np.isfinite(block[:, 0]).any())
    for j, s in enumerate(list(_STATS) + sufs):
        columns[f"{prefix}.{s}"] = block[:, j]
    if inv_speed is not None:
        # the lines over the input speed: one division per line (FEATURES.md, "Speed")
        for j, s in enumerate(sufs):
            columns[f"{prefix}.{s}.{W1_SUFFIX}"] = block[:, len(_STATS) + j] * inv_speed
    return any_window


def _te_family(tin: EncoderTrack, tout: EncoderTrack, win: np.ndarray, orders: np.ndarray, sufs: list[str], *,
               ratio: float, carrier_per_input: float, samples_per_rev, sep: float, columns: dict,
               notes: list) -> str | None:
    """The transmission error's columns into ``columns``, why some are NaN into ``notes``; None if any window
    has them, else why the family is skipped."""
    prefix = _te_prefix(tin.name, tout.name)
    W = win.shape[0]
    block = np.full((W, 2 + orders.size), np.nan)
    c = carrier_per_input
    why_not = None
    try:
        sig = _te_signal(tin, tout, ratio=ratio, carrier_per_input=c, samples_per_rev=samples_per_rev,
                         stacklevel=4)
    except ConfigError as exc:
        sig = None
        why_not = f"the transmission error {prefix} cannot be formed: {exc}"
    if sig is not None:
        ok = _covered(tin, win) & _covered(tout, win)
        safe = np.where(np.isfinite(win), win, 0.0)
        t_lo, t_hi = tin.times[0], tin.times[-1]
        phi = c * sig.input_angle(np.clip(safe, t_lo, t_hi))  # (W, 2) carrier angle, rad
        k = np.ceil(phi * sig.samples_per_rev / (2 * np.pi) - 1e-9).astype(np.int64) - sig.k_first
        starts = np.clip(k[:, 0], 0, sig.te_rad.size)
        stops = np.clip(k[:, 1], 0, sig.te_rad.size)
        spr = sig.samples_per_rev
        block, reasons = _window_block(sig.te_rad, starts, stops, ok, orders / spr,
                                       min(0.5, sig.top_order / spr), sep, gain=None, scale=_URAD)
        uncovered = np.flatnonzero(reasons[:, 0] == -1)
        if uncovered.size:
            notes.append(f"{prefix}: NaN in {_window_list(uncovered, W)}: the two encoders' edges do not "
                         f"span the window, one misses an edge, or it holds fewer than "
                         f"{MIN_WINDOW_SAMPLES} samples")
        revs = float(np.median(stops[ok] - starts[ok])) / spr if ok.any() else float("nan")
        notes += _line_notes(prefix, sufs, reasons, sig.top_order, sep, revs)
        if not np.isfinite(block[:, 0]).any():
            why_not = f"no window lies within both encoders' edges ({tin.name}, {tout.name})"
    for j, s in enumerate(list(_STATS) + sufs):
        columns[f"{prefix}.{s}"] = block[:, j]
    return why_not
