"""How a set of planet eccentricities splits into the patterns a ring sensor can and cannot see.

Write planet ``n`` of a planet set of ``N`` equally spaced planets (carrier
angle ``psi_n``) as the phasor ``z_n = E_n exp(i (eps_n - psi_n))``: its
eccentricity ``E_n`` with the initial direction ``eps_n`` measured from the
planet's own radial line (both in the carrier frame, docs/design.md Eqs. 21-22).
The discrete Fourier transform over the planets,

    D_k = sum_n z_n exp(-2 pi i k n / N),    k = 0 .. N-1,

splits the set's eccentricity into cyclic patterns, and Parseval's theorem
gives ``sum_k |D_k|^2 = N sum_n E_n^2`` whatever the phases.  For a
cyclically symmetric set, the pattern of index ``k`` excites only the modes
of the same cyclic index: index 0 (every planet eccentric the same way
relative to its own meshes, "in phase") the rotational modes, indices ±1
the translational modes, the others the planet modes (Lin & Parker 1999,
*Analytical characterization of the unique properties of planetary gear
free vibration*, J. Vib. Acoust. 121, 316-321; the same index algebra as the
mesh-phasing rules of Parker & Lin 2004, J. Mech. Des. 126, 365-370).

What planetvib's simulation shows about the in-phase pattern
(``bench/phase_visibility.py``, 2-4 s noise-free runs): ring 2's
translations stay exactly zero (symmetry), and its torsion carries the
pattern 37-51 dB below a sequential (index ±1) pattern of the same size at
121 rad/s, from 15 to 70 µm, and about 21 dB below at 378 rad/s.  The
patterns superpose within 2 % at 15 µm; from 30 µm on, where contact is
lost, they do not (errors 0.2 at 30 µm, about 1 at 50-70 µm), so there an
in-phase part mixed with a sequential one can reach the sensor through the
nonlinearity.  At the planet rotation frequency (tens of Hz) the
in-phase pattern is a kinematic error that the rigid-body rotations of the
carrier and the planets take up without deflecting a mesh, so it reaches
the sensor only through inertia, which grows with the square of the speed.
A detector on ring 2 therefore sees ``sum_{k != 0} |D_k|^2``, not the whole
eccentricity: :func:`in_phase_share` says how much it misses.
"""
from __future__ import annotations

import numpy as np

from planetvib import vocab
from planetvib.errors import ConfigError

__all__ = ["planet_set_members", "planet_set_dft", "planet_set_patterns", "in_phase_share", "pattern_labels",
           "pattern_labels_of_run"]


def planet_set_members(system) -> dict[str, list[int]]:
    """Each planet set's planets as indices into ``system.planets``, in increasing carrier angle.

    The order in which :func:`planet_set_patterns` takes the DFT; sets in the
    order of their first planet.

    Examples
    --------
    >>> from planetvib.sim import load_preset, planet_set_members
    >>> planet_set_members(load_preset("lin_parker_1999"))        # one set of four planets
    {'p': [0, 1, 2, 3]}
    """
    planets = list(system.planets)
    sets: dict = {}
    for i, p in enumerate(planets):
        sets.setdefault(system.bodies[p].planet_set, []).append(i)
    return {name: sorted(m, key=lambda i: system.bodies[planets[i]].angle % (2 * np.pi))
            for name, m in sets.items()}


def planet_set_dft(system, eccentricity_m, phase_rad) -> list[np.ndarray]:
    """The complex cyclic patterns ``D_k`` (m) of each planet set, ``k = 0 .. N-1`` (module docstring).

    Parameters
    ----------
    system : planetvib.sim.System
    eccentricity_m : array_like, shape (n_planets,)
        Each planet's eccentricity (m), in the order of ``system.planets``.
    phase_rad : array_like, shape (n_planets,)
        Each planet's initial eccentricity direction (rad, carrier frame),
        as ``Scenario.planet_phase_deg`` in radians.

    Returns
    -------
    list of ndarray
        One complex array per planet set (in the order of the sets' first
        planets, planets in increasing carrier angle,
        :func:`planet_set_members`), of length N, index 0 the in-phase
        pattern: ``D_k = sum_n E_n exp(i (eps_n - psi_n)) exp(-2 pi i k n / N)``.

    Examples
    --------
    Lin & Parker's set of four planets: all four eccentric by 10 µm along
    their own radial lines are one in-phase pattern of ``N x 10`` µm.

    >>> import numpy as np
    >>> from planetvib.sim import load_preset, planet_set_dft
    >>> s = load_preset("lin_parker_1999")
    >>> radial = np.array([s.bodies[p].angle for p in s.planets])
    >>> [np.round(d * 1e6, 3) for d in planet_set_dft(s, np.full(4, 10e-6), radial)]
    [array([40.+0.j,  0.+0.j,  0.+0.j,  0.+0.j])]
    """
    planets = list(system.planets)
    e = np.asarray(eccentricity_m, dtype=float)
    ph = np.asarray(phase_rad, dtype=float)
    for name, v in (("eccentricity_m", e), ("phase_rad", ph)):
        if v.shape != (len(planets),) or not np.all(np.isfinite(v)):
            raise ConfigError(name, v.tolist() if v.ndim else float(v),
                              f"{len(planets)} finite values, one per planet")
    if np.any(e < 0):
        raise ConfigError("eccentricity_m", e.tolist(), "values >= 0 m")
    out = []
    for idx in planet_set_members(system).values():
        psi = np.array([system.bodies[planets[i]].angle for i in idx])
        out.append(np.fft.fft(e[idx] * np.exp(1j * (ph[idx] - psi))))
    return out


def planet_set_patterns(system, eccentricity_m, phase_rad) -> list[np.ndarray]:
    """Pattern energies ``|D_k|^2 / N`` (m²) of each planet set, ``k = 0 .. N-1``.

    Parameters
    ----------
    system : planetvib.sim.System
    eccentricity_m : array_like, shape (n_planets,)
        Each planet's eccentricity (m), in the order of ``system.planets``.
    phase_rad : array_like, shape (n_planets,)
        Each planet's initial eccentricity direction (rad, carrier frame),
        as ``Scenario.planet_phase_deg`` in radians.

    Returns
    -------
    list of ndarray
        One array per planet set (in the order of the sets' first planets),
        of length N, index 0 the in-phase pattern.  Each sums to the set's
        ``sum_n E_n^2`` (Parseval).

    Examples
    --------
    Lin & Parker's set of four planets, in µm²: one planet eccentric by 10 µm
    spreads over every pattern; all four eccentric along their own radial
    lines are one in-phase pattern.

    >>> import numpy as np
    >>> from planetvib.sim import load_preset, planet_set_patterns
    >>> s = load_preset("lin_parker_1999")
    >>> radial = np.array([s.bodies[p].angle for p in s.planets])
    >>> [np.round(d * 1e12, 3) for d in planet_set_patterns(s, [10e-6, 0, 0, 0], radial)]
    [array([25., 25., 25., 25.])]
    >>> [np.round(d * 1e12, 3) for d in planet_set_patterns(s, np.full(4, 10e-6), radial)]
    [array([400.,   0.,   0.,   0.])]
    """
    return [np.abs(d) ** 2 / len(d) for d in planet_set_dft(system, eccentricity_m, phase_rad)]


def in_phase_share(system, eccentricity_m, phase_rad) -> list[float]:
    """Share of each planet set's eccentricity energy in the in-phase pattern (index 0).

    ``|D_0|^2 / (N sum_n E_n^2)``: 1 when every planet of the set is eccentric
    in the same direction relative to its own radial line, 0 for a
    sequential pattern, 1/N on average over uniformly random phases; NaN for
    a set without eccentricity.  The part a ring sensor cannot see at low
    speed (module docstring).

    Examples
    --------
    >>> import numpy as np
    >>> from planetvib.sim import in_phase_share, load_preset
    >>> s = load_preset("lin_parker_1999")
    >>> radial = np.array([s.bodies[p].angle for p in s.planets])
    >>> [round(v, 3) for v in in_phase_share(s, np.full(4, 10e-6), radial)]       # each along its radial line
    [1.0]
    >>> [round(v, 3) for v in in_phase_share(s, np.full(4, 10e-6), np.zeros(4))]  # all the same way
    [0.0]
    """
    shares = []
    for d in planet_set_patterns(system, eccentricity_m, phase_rad):
        total = float(d.sum())
        shares.append(float(d[0] / total) if total > 0 else float("nan"))
    return shares


def pattern_labels(system, eccentricity_m, phase_rad) -> dict[str, list[float]]:
    """Each planet set's in-phase and sequential eccentricity amplitude (µm), as a run's labels.

    ``pattern_in_phase_um`` is ``sqrt(|D_0|^2 / N)`` and
    ``pattern_sequential_um`` is ``sqrt(sum_{k != 0} |D_k|^2 / N)`` of
    :func:`planet_set_patterns`, one value per planet set in the order of
    :func:`planet_set_members`: the root-sum-square over the set's planets
    of the eccentricity each pattern carries (a set of three planets at
    10 µm, all in one pattern, gives 17.3 µm there).  By Parseval, the
    squares of both lists sum to ``sum_n E_n^2`` over all planets, so
    ``sqrt(sum(in^2 + seq^2) / n_planets)`` is the planets' RMS eccentricity.
    The split is the one the sensors make (module docstring): the in-phase
    part is a transmission error that the shaft encoders see, the
    sequential part a ring vibration that the accelerometers see; the
    detector learns each part from its own sensor (``detect/_patterns.py``).

    Examples
    --------
    >>> import numpy as np
    >>> from planetvib.sim import load_preset
    >>> s = load_preset("paper_compound")
    >>> lab = pattern_labels(s, np.full(6, 10e-6), np.zeros(6))   # every planet at 10 µm, directions 0 deg
    >>> [round(v, 3) for v in lab["pattern_sequential_um"]], [round(v, 3) for v in lab["pattern_in_phase_um"]]
    ([17.321, 17.321], [0.0, 0.0])
    >>> e = np.array(lab["pattern_in_phase_um"] + lab["pattern_sequential_um"])
    >>> round(float(np.sqrt(np.sum(e ** 2) / 6)), 6)   # the RMS of six planets at 10 µm
    10.0
    """
    ins, seqs = [], []
    for d in planet_set_patterns(system, eccentricity_m, phase_rad):
        ins.append(float(np.sqrt(d[0])) * 1e6)
        seqs.append(float(np.sqrt(max(float(d[1:].sum()), 0.0))) * 1e6)
    return {vocab.LABEL_PATTERN_IN_PHASE_UM: ins, vocab.LABEL_PATTERN_SEQUENTIAL_UM: seqs}


def pattern_labels_of_run(labels) -> dict[str, list[float]] | None:
    """:func:`pattern_labels` from a run's other labels, for recordings made before they existed.

    Needs ``preset`` (a preset name), ``planets`` (the preset's planet names,
    in its order), ``planet_eccentricity_um`` and ``planet_phase_deg``
    (lists or their JSON text).  None when any is missing or does not fit
    the preset: a user's recording has no planets to split.

    Examples
    --------
    >>> from planetvib.sim import pattern_labels_of_run
    >>> labels = {"preset": "lin_parker_1999", "planets": ["p1", "p2", "p3", "p4"],
    ...           "planet_eccentricity_um": [10.0, 0.0, 0.0, 0.0], "planet_phase_deg": "[0, 0, 0, 0]"}
    >>> {k: [round(v, 3) for v in vals] for k, vals in pattern_labels_of_run(labels).items()}
    {'pattern_in_phase_um': [5.0], 'pattern_sequential_um': [8.66]}
    >>> print(pattern_labels_of_run({"preset": "lin_parker_1999"}))       # the planets' labels are missing
    None
    """
    from planetvib.sim._system import load_preset

    _list = vocab.label_list
    try:
        preset = labels.get(vocab.LABEL_PRESET)
        planets = _list(labels.get(vocab.LABEL_PLANETS))
        ecc = _list(labels.get(vocab.LABEL_PLANET_ECCENTRICITY_UM))
        ph = _list(labels.get(vocab.LABEL_PLANET_PHASE_DEG))
        if not isinstance(preset, str) or planets is None or ecc is None or ph is None:
            return None
        system = _preset(preset, load_preset)
        if system is None or [system.bodies[p].name for p in system.planets] != [str(p) for p in planets]:
            return None
        return pattern_labels(system, np.asarray(ecc, dtype=float) * 1e-6, np.radians(np.asarray(ph, dtype=float)))
    except (ConfigError, TypeError, ValueError):
        return None


_PRESETS: dict = {}


def _preset(name: str, load):
    """A preset's system, loaded once per process (None when there is no such preset)."""
    if name not in _PRESETS:
        try:
            _PRESETS[name] = load(name)
        except ConfigError:   # not one of the presets (a user's TOML path, say): no split
            _PRESETS[name] = None
    return _PRESETS[name]
