"""The shaft-encoder sensor model: the edge times of an incremental encoder.

Why: the in-phase eccentricity pattern of a planet set is mostly a
transmission error that the shafts carry and ring accelerometers barely see
(docs/design.md, "What a sensor can see").  Condition monitoring measures it with
shaft encoders, by the elapsed-time method: a counter clock times the edges
of an incremental encoder, the instantaneous angular speed (IAS) of each
interval is ``(2 pi / N) / dt_k`` and the transmission error is the
difference of two encoders' angles (André, Girardin, Bourdon, Antoni &
Rémond, "Precision of the IAS monitoring system based on the elapsed time
method", Mech. Syst. Signal Process., 2014; Li, Kong, Xu, Liu & Liang,
"Application of instantaneous rotational speed to detect gearbox faults
based on double encoders", Chinese J. Mech. Eng., 2019,
doi:10.1186/s10033-019-0324-z).

The model follows the error sources that Leclère, Girardin & Rémond list
("An analysis of instantaneous angular speed measurement errors",
INSA-Lyon LVA / LaMCoS, researchgate.net/publication/281923513): the IAS is
an average over one increment (nothing to add: it follows from timing the
edges), the time between edges is counted by a high-frequency clock
("typically several tens of MHz"), and the marks of the disc are not where
they should be.  Concretely:

* **Marks.**  ``N = lines`` marks per revolution, one edge per mark (the
  rising edges of one TTL track, as elapsed-time IAS systems count them).
  Mark ``k`` sits at ``theta_k = 2 pi k / N + eps_k + A sin(psi - theta_k0)``,
  ``theta_k0 = 2 pi k / N``, repeating every revolution:

  - ``eps_k``, the pitch errors: independent, Gaussian, zero mean, standard
    deviation ``pitch_sigma_arcsec``.
  - ``A sin(psi - theta)``, the once-per-revolution term of a disc whose
    graduation centre sits ``e`` off the axis of rotation, at angle ``psi``
    on the disc: the mark at radius ``R`` is seen from the axis at
    ``theta + (e/R) sin(psi - theta)`` to first order in ``e/R``, so
    ``A = e/R = 2e/D``; HEIDENHAIN's form is ``dphi = +-412 e/D`` (arcsec, e
    in um, D the mean graduation diameter in mm; 2 * 206 265 / 1000 = 412.5)
    (HEIDENHAIN, *Position Encoders for Servo Drives*, catalog, Sept. 2005,
    p. 29, "Error due to eccentricity of the graduation to the bearing";
    the same formula in Celera Motion's MicroE FAQ "How does scale
    eccentricity or bearing runout affect angular error?" and the Numerik
    Jena RIK 4 manual, sec. 6.3).  The offset vector is drawn as two
    independent Gaussian components of standard deviation
    ``runout_sigma_arcsec`` (in units of e/R): ``A`` is Rayleigh, ``psi``
    uniform, and ``runout_sigma`` is the RMS over a revolution of the
    runout error, in the mean square over discs (E[A^2] / 2).

* **Edges.**  An edge is where the member's total angle (nominal rotation
  plus vibration) crosses a mark, located inside the integrator's step on
  the cubic Hermite interpolant of the angle and angular velocity the
  integrator holds at every step (:func:`planetvib.sim._kernels.edge_times`),
  not at output samples.

* **Counter clock.**  Each edge time is latched at the next tick of the
  clock, ``t_q = ceil(t f) / f`` with the counter started at the first step
  (the recording's start): a capture register takes the count at the first
  clock edge after the input edge, so a latched time never precedes the
  event.  (Latching with floor would shift every edge by one tick and leave
  every interval unchanged.)  The quantisation error of each edge lies in
  [0, 1/f), that of an interval in (-1/f, 1/f), so the elapsed-time IAS
  ``w_k = (2 pi / N) / dt_q`` of a constant speed ``w`` obeys
  ``|w_k - w| / w < 1 / (f dt_q)``: one tick in the counted interval
  (the resolution André et al. 2014 give for the elapsed-time method).

Default sizes, and where they come from:

* ``lines = 1024`` (the issue's default; HEIDENHAIN's ERO/ERN ranges offer it).
* ``clock_hz = 80e6``: the maximum timebase of NI 660x counter/timers
  (NI 6602: 80 MHz unprescaled), within Leclère et al.'s "several tens of MHz".
* ``pitch_sigma_arcsec = 38 / 3 = 12.7``: HEIDENHAIN (2005, p. 29) bounds
  the position error within one signal period of a 1024-line ERO at +-38"
  with TTL output (+-13" with 1 Vpp), about 3 % of the 1265.6" signal
  period.  ASSUMPTION: that bound read as +-3 sigma of independent,
  Gaussian per-mark errors (the catalog gives a maximum, not a
  distribution, nor how the error varies from mark to mark).
* ``runout_sigma_arcsec = 412.5 * 3 / 38.5 = 32.1``: the catalog's
  formula at the ERO 1225/1285's mean graduation diameter (38.5 mm, 10.7"
  per um, same page) with ASSUMPTION 3 um of mounting eccentricity per axis
  (a disc hub centred on a shaft seat of about 6 um total indicated runout;
  the catalog takes e as half the indicated runout).

Random draws: one generator per encoder, seeded through numpy's
:class:`~numpy.random.SeedSequence` by the run's seed and a stable hash of
the encoder's name (``spawn_key``).  The accelerometer noise of
:mod:`planetvib.sim._sensor` uses its own generator,
``default_rng([seed, 0x5E50])``, so adding, removing or renaming an encoder
never changes it, and two encoders never share a stream.

Units: SI inside (rad, s, Hz); arcseconds only in the fields whose names say
so.
"""
from __future__ import annotations

import hashlib
import math
import re
from dataclasses import dataclass, field

import numpy as np

from planetvib.encoders import EncoderTrack
from planetvib.errors import ConfigError
from planetvib.sim import _kernels
from planetvib.vocab import (DEFAULT_ENCODER_CLOCK_HZ, DEFAULT_ENCODER_LINES, ENCODER_ROLES, check_encoder_clock_hz,
                             check_encoder_lines, check_encoders)

__all__ = ["EncoderSpec", "EncoderErrors", "draw_encoder_errors", "encoder_edges", "encoder_track",
           "encoder_tracks", "encoder_labels", "resolve_encoder_members", "runout_arcsec"]

#: rad per arcsecond
ARCSEC = math.pi / (180.0 * 3600.0)
#: marks per revolution (the issue's default; :mod:`planetvib.vocab` holds it)
DEFAULT_LINES = DEFAULT_ENCODER_LINES
#: counter clock, Hz: the 80 MHz timebase of NI 660x counter/timers (:mod:`planetvib.vocab`)
DEFAULT_CLOCK_HZ = DEFAULT_ENCODER_CLOCK_HZ
#: arcsec: position error within one signal period of a 1024-line HEIDENHAIN
#: ERO with TTL output (Position Encoders for Servo Drives, 2005, p. 29)
TTL_PERIOD_ERROR_1024_ARCSEC = 38.0
#: ASSUMPTION: the catalog's bound taken as 3 sigma of independent per-mark errors
DEFAULT_PITCH_SIGMA_ARCSEC = TTL_PERIOD_ERROR_1024_ARCSEC / 3.0
#: arcsec per (um of eccentricity / mm of graduation diameter): 2 * 206264.8 / 1000
#: (HEIDENHAIN's "412", same page)
ECCENTRICITY_ARCSEC_PER_UM_MM = 2.0 * (180.0 * 3600.0 / math.pi) / 1000.0
#: mm: mean graduation diameter of the ERO 1225/1285 (same page)
GRADUATION_DIAMETER_MM = 38.5
#: ASSUMPTION: mounting eccentricity of the disc, um per axis (1 sigma)
MOUNT_ECCENTRICITY_UM = 3.0
#: counter ticks between edges below which a clock is refused (at the mean speed)
MIN_TICKS_PER_EDGE = 2.0
#: spawn_key tag of the encoder streams (the sensor noise uses [seed, 0x5E50])
ENCODER_STREAM = 0xE2C0DE
#: roles a user may name instead of a member (:mod:`planetvib.vocab`)
ROLES = ENCODER_ROLES

_NAME = re.compile(r"^[A-Za-z0-9_]+$")


def runout_arcsec(*, eccentricity_um: float, graduation_diameter_mm: float) -> float:
    """Amplitude of the once-per-revolution error of an eccentric disc, arcsec.

    ``dphi = 412.5 e / D`` (HEIDENHAIN, *Position Encoders for Servo Drives*,
    2005, p. 29): ``e`` the eccentricity of the graduation to the axis of
    rotation, um (for a bearing's radial runout, half the indicated runout);
    ``D`` the mean graduation diameter, mm.

    Examples
    --------
    A disc of 50 mm graduation diameter mounted 5 µm off its axis:

    >>> from planetvib.sim import runout_arcsec
    >>> round(runout_arcsec(eccentricity_um=5.0, graduation_diameter_mm=50.0), 2)
    41.25
    """
    return ECCENTRICITY_ARCSEC_PER_UM_MM * eccentricity_um / graduation_diameter_mm


#: arcsec, 1 sigma per axis of the runout term (e/R): 32.1"
DEFAULT_RUNOUT_SIGMA_ARCSEC = runout_arcsec(eccentricity_um=MOUNT_ECCENTRICITY_UM,
                                            graduation_diameter_mm=GRADUATION_DIAMETER_MM)


def _check_clock(clock_hz, field_name="clock_hz"):
    """None (exact edge times) or a finite clock > 0 Hz (:func:`planetvib.vocab.check_encoder_clock_hz`)."""
    if clock_hz is None:
        return None
    if isinstance(clock_hz, np.floating):
        clock_hz = float(clock_hz)
    try:
        return check_encoder_clock_hz(clock_hz, field=field_name)
    except ConfigError as exc:
        raise ConfigError(field_name, clock_hz, exc.expected + ", or None for exact edge times") from None


def _check_lines(lines, field_name="lines"):
    """An int >= 1 (:func:`planetvib.vocab.check_encoder_lines`)."""
    if isinstance(lines, np.integer):
        lines = int(lines)
    return check_encoder_lines(lines, field=field_name)


def _check_sigma(v, field_name):
    if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)) or not math.isfinite(v) \
            or v < 0:
        raise ConfigError(field_name, v, "a standard deviation in arcsec, finite and >= 0")
    return float(v)


@dataclass(frozen=True)
class EncoderSpec:
    """One incremental encoder on a member.

    Parameters
    ----------
    member : str
        The member it sits on (a central member that turns: ``sun``,
        ``carrier``, ``ring1``); :func:`resolve_encoder_members` turns roles
        (``input``, ``output``, ``carrier``) into names.
    lines : int
        Marks per revolution, >= 1; one edge per mark.
    clock_hz : float or None
        Counter clock, Hz (finite, > 0); None keeps the exact edge times.
    pitch_sigma_arcsec : float
        Standard deviation of the independent per-mark position errors,
        arcsec (>= 0).
    runout_sigma_arcsec : float
        Standard deviation per axis of the disc's eccentricity over its
        graduation radius, arcsec (>= 0): the once-per-revolution error.
    name : str
        The encoder's name (letters, digits, ``_``), used in labels, topics
        and the seed of its draws; defaults to ``member``.

    Notes
    -----
    Defaults and their sources: :mod:`planetvib.sim._encoder`.

    Examples
    --------
    >>> from planetvib.sim import EncoderSpec
    >>> EncoderSpec("sun").name, EncoderSpec("sun").lines
    ('sun', 1024)
    """

    member: str
    lines: int = DEFAULT_LINES
    clock_hz: float | None = DEFAULT_CLOCK_HZ
    pitch_sigma_arcsec: float = DEFAULT_PITCH_SIGMA_ARCSEC
    runout_sigma_arcsec: float = DEFAULT_RUNOUT_SIGMA_ARCSEC
    name: str = ""

    def __post_init__(self):
        if not isinstance(self.member, str) or not self.member:
            raise ConfigError("member", self.member, "a member name such as 'sun'")
        object.__setattr__(self, "lines", _check_lines(self.lines))
        object.__setattr__(self, "clock_hz", _check_clock(self.clock_hz))
        object.__setattr__(self, "pitch_sigma_arcsec", _check_sigma(self.pitch_sigma_arcsec, "pitch_sigma_arcsec"))
        object.__setattr__(self, "runout_sigma_arcsec",
                           _check_sigma(self.runout_sigma_arcsec, "runout_sigma_arcsec"))
        name = self.name or self.member
        if not isinstance(name, str) or not _NAME.match(name):
            raise ConfigError("name", name, "an encoder name of letters, digits and '_'")
        object.__setattr__(self, "name", name)


@dataclass(frozen=True, eq=False)
class EncoderErrors:
    """The drawn errors of one encoder's disc.

    Attributes
    ----------
    name : str
    lines : int
    pitch_rad : ndarray, shape (lines,)
        Position error of each mark, rad.
    runout_rad : float
        Amplitude ``A = e/R`` of the once-per-revolution term, rad (>= 0).
    runout_phase_rad : float
        Direction ``psi`` of the graduation centre's offset on the disc,
        rad from mark 0, in the direction of travel.

    Examples
    --------
    A perfect disc of four marks, and one whose graduation centre is offset
    toward mark 0 by a runout of 1 mrad (the marks at 90 deg and 270 deg
    move by -1 and +1 mrad):

    >>> import numpy as np
    >>> from planetvib.sim import EncoderErrors
    >>> EncoderErrors.ideal(4, name="sun").mark_angles()
    array([0.        , 1.57079633, 3.14159265, 4.71238898])
    >>> e = EncoderErrors(name="sun", lines=4, pitch_rad=np.zeros(4), runout_rad=1e-3)
    >>> np.round(e.mark_angles(), 6)
    array([0.      , 1.569796, 3.141593, 4.713389])
    """

    name: str
    lines: int
    pitch_rad: np.ndarray = field(repr=False)
    runout_rad: float = 0.0
    runout_phase_rad: float = 0.0

    def __post_init__(self):
        lines = _check_lines(self.lines)
        object.__setattr__(self, "lines", lines)
        p = np.array(self.pitch_rad, dtype=np.float64).reshape(-1)
        if p.shape != (lines,) or not np.all(np.isfinite(p)):
            raise ConfigError("pitch_rad", f"shape {p.shape}", f"{lines} finite mark errors in rad, one per line")
        object.__setattr__(self, "pitch_rad", p)
        for f_name in ("runout_rad", "runout_phase_rad"):
            v = float(getattr(self, f_name))
            if not math.isfinite(v):
                raise ConfigError(f_name, v, "a finite angle in rad")
            object.__setattr__(self, f_name, v)
        if self.runout_rad < 0:
            raise ConfigError("runout_rad", self.runout_rad, "an amplitude >= 0 rad")

    @classmethod
    def ideal(cls, lines: int, name: str = "") -> "EncoderErrors":
        """A perfect disc: marks exactly at ``2 pi k / lines``."""
        lines = _check_lines(lines)
        return cls(name=name, lines=lines, pitch_rad=np.zeros(lines))

    def mark_angles(self) -> np.ndarray:
        """The marks' angles within one revolution, rad, shape (lines,).

        ``2 pi k / N + eps_k + A sin(psi - 2 pi k / N)`` (module docstring).

        Raises
        ------
        ConfigError
            When the errors are so large against the pitch that two marks
            change places: a disc's marks are in order by construction.
        """
        n = self.lines
        nominal = 2.0 * np.pi * np.arange(n) / n
        marks = nominal + self.pitch_rad + self.runout_rad * np.sin(self.runout_phase_rad - nominal)
        gaps = np.diff(np.append(marks, marks[0] + 2.0 * np.pi))
        if not np.all(gaps > 0):
            pitch_as = 360.0 * 3600.0 / n
            raise ConfigError("pitch_sigma_arcsec", f"errors up to {np.abs(self.pitch_rad).max() / ARCSEC:.4g} arcsec",
                              f"mark errors small against the pitch (360 deg / {n} = {pitch_as:.4g} arcsec) so "
                              "that the marks stay in order",
                              "give a smaller pitch_sigma_arcsec or runout_sigma_arcsec, or fewer lines")
        return marks

    @property
    def pitch_rms_arcsec(self) -> float:
        """RMS of the drawn pitch errors, arcsec."""
        return float(np.sqrt(np.mean(self.pitch_rad ** 2)) / ARCSEC)


def _name_key(name: str) -> int:
    """A stable 64-bit hash of an encoder name (blake2b: the same on every
    platform and Python run, unlike ``hash``)."""
    return int.from_bytes(hashlib.blake2b(name.encode("utf-8"), digest_size=8).digest(), "little")


def encoder_rng(seed: int, name: str) -> np.random.Generator:
    """The generator of one encoder's draws: PCG64 from
    ``SeedSequence(seed, spawn_key=(ENCODER_STREAM, hash(name)))``.

    A spawn key appends words after the seed's padded entropy pool (numpy
    ``SeedSequence`` docs), so the stream differs from the sensor noise's
    ``default_rng([seed, 0x5E50])`` and from every other encoder's.
    """
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ConfigError("seed", seed, "an integer >= 0")
    ss = np.random.SeedSequence(int(seed), spawn_key=(ENCODER_STREAM, _name_key(name)))
    return np.random.Generator(np.random.PCG64(ss))


def draw_encoder_errors(spec: EncoderSpec, *, seed: int) -> EncoderErrors:
    """Draw the pitch errors and the runout of one encoder's disc.

    Parameters
    ----------
    spec : EncoderSpec
        Gives the line count, the two standard deviations and the name that
        seeds the draws.
    seed : int
        The run's seed (>= 0).

    Returns
    -------
    EncoderErrors

    Notes
    -----
    Draw order: the two runout components first, then one standard normal
    per mark, each scaled by its sigma.  So the runout does not depend on the
    line count, and changing a sigma scales the same draws (common random
    numbers across a sweep).

    Examples
    --------
    The default 1024-line encoder on the sun, drawn for the run of seed 0
    (the same draw on every platform):

    >>> from planetvib.sim import EncoderSpec, draw_encoder_errors
    >>> errors = draw_encoder_errors(EncoderSpec("sun"), seed=0)
    >>> errors.lines, round(errors.pitch_rms_arcsec, 2), round(errors.runout_rad * 1e6, 2)   # arcsec, µrad
    (1024, 12.86, 217.17)
    """
    rng = encoder_rng(seed, spec.name)
    ax, ay = rng.standard_normal(2) * (spec.runout_sigma_arcsec * ARCSEC)
    pitch = rng.standard_normal(spec.lines) * (spec.pitch_sigma_arcsec * ARCSEC)
    return EncoderErrors(name=spec.name, lines=spec.lines, pitch_rad=pitch, runout_rad=float(math.hypot(ax, ay)),
                         runout_phase_rad=float(math.atan2(ay, ax)))


def encoder_edges(t: np.ndarray, angle: np.ndarray, rate: np.ndarray, *, lines: int,
                  clock_hz: float | None, errors: EncoderErrors | None = None,
                  member: str = "the member") -> np.ndarray:
    """Edge times of an incremental encoder from the integrator's steps.

    Parameters
    ----------
    t : ndarray, shape (n,)
        Step times, s, uniform step, n >= 2.
    angle : ndarray, shape (n,)
        The member's total angle (nominal rotation plus vibration), rad,
        sign-normalised so that it increases.
    rate : ndarray, shape (n,)
        Its angular velocity, rad/s (>= 0).
    lines : int
        Marks per revolution, >= 1.
    clock_hz : float or None
        Counter clock, Hz (finite, > 0); None returns the exact crossing times.
        At least ``MIN_TICKS_PER_EDGE`` (2) ticks per edge at the mean speed.
    errors : EncoderErrors, optional
        The disc's errors (``errors.lines == lines``); None for a perfect disc.
    member : str
        Named in error messages.

    Returns
    -------
    ndarray, shape (n_edges,), float64
        Edge times, s from ``t[0]`` (the counter's start), strictly
        increasing; one per mark position in ``(angle[0], angle[-1]]``.
        With a clock, whole ticks ``k / clock_hz`` latched at the tick after
        the edge (``ceil``, module docstring).

    Raises
    ------
    ConfigError
        ``rate`` when the member reverses; ``clock_hz`` when the clock gives
        fewer than 2 ticks per edge, or two edges fall in one tick; ``t``
        for a step that is not uniform; ``lines`` / ``errors`` on a mismatch.

    Notes
    -----
    Each crossing is located on the step's cubic Hermite interpolant of
    (angle, rate), fourth-order accurate for smooth motion (de Boor 2001,
    ch. IV), by Newton's method with a bisection safeguard
    (:func:`planetvib.sim._kernels.edge_times`).

    Examples
    --------
    >>> import numpy as np
    >>> from planetvib.sim import encoder_edges
    >>> t = np.linspace(0.0, 1.0, 101)
    >>> edges = encoder_edges(t, 2 * np.pi * t + 0.1, np.full(101, 2 * np.pi), lines=4, clock_hz=None)
    >>> np.round(edges, 6)
    array([0.234085, 0.484085, 0.734085, 0.984085])
    """
    lines = _check_lines(lines)
    clock = _check_clock(clock_hz)
    if errors is None:
        errors = EncoderErrors.ideal(lines)
    elif not isinstance(errors, EncoderErrors):
        raise ConfigError("errors", type(errors).__name__, "an EncoderErrors (draw_encoder_errors) or None")
    elif errors.lines != lines:
        raise ConfigError("lines", lines, f"the line count of the errors given ({errors.lines})")
    t = np.asarray(t, dtype=np.float64)
    angle = np.ascontiguousarray(angle, dtype=np.float64)
    rate = np.ascontiguousarray(rate, dtype=np.float64)
    n = t.shape[0] if t.ndim == 1 else -1
    if n < 2 or angle.shape != (n,) or rate.shape != (n,):
        raise ConfigError("t", f"shapes {t.shape}, {angle.shape}, {rate.shape}",
                          "t, angle and rate of one shape (n,), n >= 2")
    for f_name, a in (("t", t), ("angle", angle), ("rate", rate)):
        # one pass without a temporary: a nan or inf anywhere makes the sum non-finite
        if not math.isfinite(float(np.sum(a))) and not np.all(np.isfinite(a)):
            raise ConfigError(f_name, "non-finite values", "finite values")
    dt = (t[-1] - t[0]) / (n - 1)
    steps = np.diff(t)
    if not dt > 0 or steps.max() - dt > 1e-6 * dt or dt - steps.min() > 1e-6 * dt:
        raise ConfigError("t", "a non-uniform or non-increasing step", "step times of a uniform step",
                          "pass the integrator's own step times")
    drop = np.diff(angle)
    if rate.min() < 0 or drop.min() < 0:
        if rate.min() < 0:
            i = int(np.argmin(rate))
            where = f"down to {rate[i]:.6g} rad/s at t = {t[i]:.6g} s"
        else:
            i = int(np.argmin(drop))
            where = f"the angle falls by {-drop[i]:.6g} rad after t = {t[i]:.6g} s"
        raise ConfigError("rate", where, "an angle that never decreases (rate >= 0)",
                          f"{member} reversed: an incremental single-track encoder counts one way and cannot "
                          "follow a reversal (a quadrature encoder would be needed)")
    span = angle[-1] - angle[0]
    edge_rate = lines * span / (2.0 * np.pi * (t[-1] - t[0]))
    if clock is not None and clock < MIN_TICKS_PER_EDGE * edge_rate:
        raise ConfigError("clock_hz", clock,
                          f"a clock of at least {MIN_TICKS_PER_EDGE:g} ticks per edge, >= "
                          f"{MIN_TICKS_PER_EDGE * edge_rate:.6g} Hz",
                          f"{member} gives {edge_rate:.6g} edges/s ({lines} lines at "
                          f"{span / (t[-1] - t[0]):.6g} rad/s): give a faster clock or fewer lines")
    marks = errors.mark_angles()
    times = _kernels.edge_times(dt, angle, rate, marks, 0.0 if clock is None else clock)
    if times.size > 1 and not np.all(np.diff(times) > 0):
        j = int(np.flatnonzero(np.diff(times) <= 0)[0])
        raise ConfigError("clock_hz", clock, "a clock fast enough that no two edges share a tick",
                          f"two edges of {member} fell in one tick at t = {times[j]:.9g} s (local edge rate above "
                          f"the clock): give a faster clock or fewer lines")
    return times


def encoder_track(spec: EncoderSpec, *, t: np.ndarray, q: np.ndarray, v: np.ndarray, speed_rad_s: float,
                  errors: EncoderErrors) -> EncoderTrack:
    """One encoder's :class:`~planetvib.encoders.EncoderTrack` from a run.

    Parameters
    ----------
    spec : EncoderSpec
    t : ndarray, shape (n,)
        The integrator's step times, s (``RawResponse.t``: from the start of
        the simulation, so the nominal rotation is ``speed_rad_s * t``).
    q, v : ndarray, shape (n,)
        The member's vibration angle (rad) and angular velocity (rad/s)
        about its nominal rotation, at every step.
    speed_rad_s : float
        The member's nominal angular speed, rad/s, signed as
        ``System.speeds`` gives it (``!= 0``).
    errors : EncoderErrors
        From :func:`draw_encoder_errors` for this spec.

    Returns
    -------
    EncoderTrack
        Times from ``t[0]`` (the recording's start), ``clock_hz`` as given.

    Notes
    -----
    The encoder counts in the member's direction of travel: with a negative
    nominal speed the angle is mirrored, ``-(speed t + q)``, so that it
    increases, and the disc's marks (and ``runout_phase``) are numbered in
    that direction.

    Examples
    --------
    A perfect 4-line encoder on a member turning at 10 rev/s, 0.1 rad ahead of
    its nominal angle, for 0.1 s: an edge every 25 ms, on the 80 MHz clock.

    >>> import numpy as np
    >>> from planetvib.sim import EncoderErrors, EncoderSpec, encoder_track
    >>> t = np.linspace(0.0, 0.1, 1001)
    >>> track = encoder_track(EncoderSpec("sun", lines=4), t=t, q=np.full(t.size, 0.1), v=np.zeros(t.size),
    ...                       speed_rad_s=2 * np.pi * 10.0, errors=EncoderErrors.ideal(4, name="sun"))
    >>> track
    EncoderTrack(name='sun', member='sun', lines_per_rev=4, 4 edges, 8e+07 Hz clock)
    >>> np.round(track.times, 6)
    array([0.023408, 0.048408, 0.073408, 0.098408])
    """
    if not isinstance(spec, EncoderSpec):
        raise ConfigError("spec", type(spec).__name__, "an EncoderSpec")
    w = float(speed_rad_s)
    if not math.isfinite(w) or w == 0.0:
        raise ConfigError("speed_rad_s", speed_rad_s, f"the nominal speed of {spec.member}, a finite number != 0",
                          "an encoder on a member that does not turn gives no edges")
    if errors.name != spec.name or errors.lines != spec.lines:
        raise ConfigError("errors", f"{errors.name!r} with {errors.lines} lines",
                          f"the errors drawn for encoder {spec.name!r} ({spec.lines} lines)")
    t = np.asarray(t, dtype=np.float64)
    s = 1.0 if w > 0 else -1.0
    angle = s * (w * t + np.asarray(q, dtype=np.float64))
    rate = s * (w + np.asarray(v, dtype=np.float64))
    times = encoder_edges(t, angle, rate, lines=spec.lines, clock_hz=spec.clock_hz, errors=errors,
                          member=f"encoder {spec.name!r} on {spec.member}")
    return EncoderTrack(member=spec.member, lines_per_rev=spec.lines, times=times, clock_hz=spec.clock_hz,
                        name=spec.name)


def encoder_labels(spec: EncoderSpec, errors: EncoderErrors) -> dict:
    """The labels of one encoder: flat ``encoder_<name>_*`` keys, JSON-able.

    ``member``; ``lines``; ``clock_hz`` (None when unquantised);
    ``pitch_sigma_arcsec`` and the drawn ``pitch_rms_arcsec``;
    ``runout_sigma_arcsec`` and the drawn amplitude ``runout_arcsec`` and
    direction ``runout_phase_deg`` (mark 0 = 0, direction of travel).

    Examples
    --------
    >>> from planetvib.sim import EncoderSpec, draw_encoder_errors, encoder_labels
    >>> spec = EncoderSpec("sun")
    >>> labels = encoder_labels(spec, draw_encoder_errors(spec, seed=0))
    >>> {k: round(v, 2) if isinstance(v, float) else v for k, v in labels.items()}
    {'encoder_sun_member': 'sun', 'encoder_sun_lines': 1024, 'encoder_sun_clock_hz': 80000000.0,
     'encoder_sun_pitch_sigma_arcsec': 12.67, 'encoder_sun_pitch_rms_arcsec': 12.86,
     'encoder_sun_runout_sigma_arcsec': 32.15, 'encoder_sun_runout_arcsec': 44.79,
     'encoder_sun_runout_phase_deg': -145.45}
    """
    p = f"encoder_{spec.name}_"
    return {
        p + "member": spec.member,
        p + "lines": int(spec.lines),
        p + "clock_hz": None if spec.clock_hz is None else float(spec.clock_hz),
        p + "pitch_sigma_arcsec": float(spec.pitch_sigma_arcsec),
        p + "pitch_rms_arcsec": errors.pitch_rms_arcsec,
        p + "runout_sigma_arcsec": float(spec.runout_sigma_arcsec),
        p + "runout_arcsec": float(errors.runout_rad / ARCSEC),
        p + "runout_phase_deg": float(math.degrees(errors.runout_phase_rad)),
    }


def encoder_tracks(system, specs, *, t: np.ndarray, q: np.ndarray, v: np.ndarray, input_speed_rad_s: float,
                   seed: int) -> tuple[list[EncoderTrack], dict]:
    """Every encoder of a run: draws, tracks and labels in one call.

    Parameters
    ----------
    system : System
    specs : sequence of EncoderSpec
        Names unique.
    t : ndarray, shape (n,)
        Step times, s (``RawResponse.t``).
    q, v : ndarray, shape (n, len(specs))
        Vibration angle (rad) and angular velocity (rad/s) of each spec's
        member, in spec order: the theta DOF ``3 * body + 2`` of the member.
    input_speed_rad_s : float
        The run's input speed; each member's nominal speed is
        ``system.speeds(input_speed_rad_s)[member]``.
    seed : int
        The run's seed.

    Returns
    -------
    tracks : list of EncoderTrack
    labels : dict
        ``encoders`` (the names, in order) and every :func:`encoder_labels`.

    Examples
    --------
    Encoders of 64 lines on the sun and the carrier of Lin & Parker's set,
    the sun turning at 100 rad/s without vibration for 0.1 s:

    >>> import numpy as np
    >>> from planetvib.sim import EncoderSpec, encoder_tracks, load_preset
    >>> t = np.linspace(0.0, 0.1, 1001)
    >>> tracks, labels = encoder_tracks(load_preset("lin_parker_1999"),
    ...                                 [EncoderSpec("sun", lines=64), EncoderSpec("carrier", lines=64)],
    ...                                 t=t, q=np.zeros((t.size, 2)), v=np.zeros((t.size, 2)),
    ...                                 input_speed_rad_s=100.0, seed=0)
    >>> [(tr.name, tr.n_edges) for tr in tracks], labels["encoders"]
    ([('sun', 101), ('carrier', 29)], ['sun', 'carrier'])
    """
    specs = list(specs)
    names = [s.name for s in specs]
    if len(set(names)) != len(names):
        raise ConfigError("encoders", names, "encoders of distinct names")
    q = np.asarray(q, dtype=np.float64).reshape(len(t), -1) if specs else np.zeros((len(t), 0))
    v = np.asarray(v, dtype=np.float64).reshape(len(t), -1) if specs else np.zeros((len(t), 0))
    if q.shape[1] != len(specs) or v.shape != q.shape:
        raise ConfigError("q", f"shapes {q.shape}, {v.shape}", f"(n, {len(specs)}): one column per encoder")
    speeds = system.speeds(input_speed_rad_s)
    tracks, labels = [], {"encoders": names}
    for j, spec in enumerate(specs):
        if spec.member not in speeds:
            resolve_encoder_members(system, [spec.member])      # raises the full message
        err = draw_encoder_errors(spec, seed=seed)
        tracks.append(encoder_track(spec, t=t, q=q[:, j], v=v[:, j], speed_rad_s=speeds[spec.member], errors=err))
        labels.update(encoder_labels(spec, err))
    return tracks, labels


def _turning_members(system) -> list[str]:
    """Central members whose nominal speed is not zero."""
    ratios = np.asarray(system.speed_ratios, float)
    scale = float(np.max(np.abs(ratios))) or 1.0
    return [b.name for i, b in enumerate(system.bodies)
            if b.kind == "central" and abs(ratios[i]) > 1e-9 * scale]


def resolve_encoder_members(system, names) -> list[str]:
    """Member names of the encoders a user asks for.

    Parameters
    ----------
    system : System
    names : tuple or list of str
        Member names or the roles ``input``, ``output``, ``carrier``
        (:data:`planetvib.vocab.ENCODER_ROLES`), each at most once, in the
        form :func:`planetvib.vocab.check_encoders` takes; ``()`` for no
        encoder (the word ``none`` is the command line's, which turns it
        into ``()``).

    Returns
    -------
    list of str
        Member names in the order asked, each once.

    Raises
    ------
    ConfigError
        Field ``encoders``: not a list of names (:func:`check_encoders`), an
        unknown member, a planet, a member that does not turn, or ``output``
        on a preset without one; the message lists the members that can
        carry an encoder.

    Examples
    --------
    >>> from planetvib.sim import load_preset, resolve_encoder_members
    >>> resolve_encoder_members(load_preset("paper_compound"), ("input", "output"))
    ['ring1', 'sun']
    """
    items = check_encoders(names, field="encoders")
    bodies = system.bodies
    role_of = {"input": system.input_body, "output": system.output_body, "carrier": system.carrier_body}
    turning = _turning_members(system)
    allowed = (f"member names or roles ({', '.join(ROLES)}), or none (an empty list); members of "
               f"{system.name} that turn: {', '.join(turning)}")
    out: list[str] = []
    for s in items:
        if s in role_of:
            i = role_of[s]
            if i < 0:
                raise ConfigError("encoders", s, allowed, f"{system.name} has no {s} member")
            name = bodies[i].name
        else:
            name = s
        if name not in turning:
            kind = {b.name: b for b in bodies}.get(name)
            if kind is None:
                hint = f"{system.name} has no member {name!r}"
            elif kind.kind == "planet":
                hint = f"{name} is a planet, which turns with the carrier: put the encoder on a central member"
            else:
                hint = f"{name} does not turn (role {kind.role})"
            raise ConfigError("encoders", s, allowed, hint)
        if name not in out:
            out.append(name)
    return out
