"""Static equilibrium and modal analysis of the linear, time-averaged model.

The time-averaged model takes every mesh at its mean stiffness on its working
flank and every rolling bearing at its tangent stiffness at the static
deflection under the nominal load (Lin & Parker 1999, J. Vib. Acoust.
121:316, Sec. 2: "the mesh stiffnesses are taken as their average values").
The eigenproblem ``K phi = omega^2 M phi`` is solved with
:func:`scipy.linalg.eigh`.

Mode classification follows Lin & Parker (1999), Sec. 3, extended to
compound sets by Kiracofe & Parker (2007, J. Vib. Acoust. 129:1): for
equally spaced, identical planets every mode is

* **rotational**: the central members only rotate (no translation);
  distinct natural frequencies;
* **translational**: the central members only translate (no rotation);
  frequencies of multiplicity two;
* **planet**: the central members do not move; multiplicity N - 3 for N
  planets per set, and frequencies independent of N.

Where the planets are not equally spaced, or a set has fewer than three
planets, the structure does not exist and every mode is labelled
``"other"``.
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg

from planetvib.errors import ConfigError
from planetvib.sim._system import System, external_load


def _bearing_force(system: System, link: int, e: np.ndarray, cage_angle: float = 0.0) -> np.ndarray:
    """Restoring force on the inner ring (N, shape (2,)) for deflection e."""
    bl = system.bearings[link]
    if bl.bearing is None:
        return -bl.k * e
    from planetvib.sim._bearings import bearing_force
    fx, fy = bearing_force(bl.bearing, float(e[0]), float(e[1]), cage_angle)
    return np.array([fx, fy])


def _bearing_tangent(system: System, link: int, e: np.ndarray, cage_angle: float = 0.0) -> np.ndarray:
    """Tangent stiffness -dF/de of a bearing, N/m, shape (2, 2)."""
    bl = system.bearings[link]
    if bl.bearing is None:
        return bl.k * np.eye(2)
    from planetvib.sim._bearings import stiffness_matrix
    return np.asarray(stiffness_matrix(bl.bearing, float(e[0]), float(e[1]), cage_angle), float)


def _bearing_energy(system: System, link: int, e: np.ndarray, cage_angle: float = 0.0) -> float:
    bl = system.bearings[link]
    if bl.bearing is None:
        return 0.5 * bl.k * float(e @ e)
    from planetvib.sim._bearings import _potential
    return _potential(bl.bearing, e, cage_angle)


def static_equilibrium(system: System, *, input_speed: float = 0.0, load_torque: float | None = None,
                       tol: float = 1e-10, max_iter: int = 200) -> np.ndarray:
    """Static deflection under the constant loads, m and rad, shape (n_dof,).

    Meshes linear at their mean stiffness on the working flank; rolling
    bearings with their nonlinear load-deflection law and clearance.  The
    problem is conservative and convex (the bearings' elastic energy
    ``sum K_n delta_j^(n+1) / (n+1)`` of the positive approaches is convex),
    so the equilibrium is the minimum of the total potential energy; it is
    found by Newton's method with a backtracking (Armijo) line search on that
    energy (Nocedal & Wright, "Numerical Optimization", Alg. 3.1), which
    converges from any start, also when the bearings start inside their
    clearance where they have no stiffness.

    Parameters
    ----------
    input_speed : float
        rad/s; sets the planets' centripetal load.
    load_torque : float, optional
        N m on the output member; default the system's.

    Raises
    ------
    ConfigError
        If the supports cannot hold the set (singular stiffness) or the
        iteration does not converge.

    Examples
    --------
    The single-stage preset under its 300 N m load on the carrier: the
    carrier winds up against the sun, and each planet's bearing deflects
    tangentially; at speed the centripetal load also pushes the planets
    outward.

    >>> from planetvib.sim import load_preset, static_equilibrium
    >>> s = load_preset("single_stage")
    >>> q = static_equilibrium(s)
    >>> dof = s.dof_names()
    >>> print(f"carrier {q[dof.index('carrier.theta')] * 1e6:.2f} µrad, "
    ...       f"p1 tangential {q[dof.index('p1.eta')] * 1e6:.3f} µm")
    carrier -101.01 µrad, p1 tangential -3.189 µm
    >>> q = static_equilibrium(s, input_speed=300.0)
    >>> print(f"p1 radial {q[dof.index('p1.zeta')] * 1e6:.3f} µm")
    p1 radial 0.371 µm
    """
    f_ext = external_load(system, input_speed, load_torque)
    nb = len(system.bearings)
    k_mesh = system.stiffness_matrix(bearing_stiffness={j: np.zeros((2, 2)) for j in range(nb)})
    gmaps = [system.bearing_map(j) for j in range(nb)]
    if not np.any(f_ext):
        return np.zeros(system.n_dof)

    def energy(q):
        return 0.5 * q @ k_mesh @ q - f_ext @ q + sum(_bearing_energy(system, j, g @ q) for j, g in enumerate(gmaps))

    def gradient(q):
        gr = k_mesh @ q - f_ext
        for j, g in enumerate(gmaps):
            gr -= g.T @ _bearing_force(system, j, g @ q)
        return gr

    def hessian(q):
        h = k_mesh.copy()
        for j, g in enumerate(gmaps):
            h += g.T @ _bearing_tangent(system, j, g @ q) @ g
        return h

    # start: the linear solution with the bearings' nominal stiffness
    k_nom = system.stiffness_matrix()
    if np.linalg.cond(k_nom) > 1e13:
        raise ConfigError("members", system.name, "supports that hold the set under its load",
                          "the stiffness matrix is singular: a member turns or moves freely (for example an "
                          "input without drive stiffness); give it a support or a drive stiffness, or no load")
    q = np.linalg.solve(k_nom, f_ext)
    fscale = float(np.max(np.abs(f_ext)))
    d_reg = np.diag(np.maximum(np.diag(system.stiffness_matrix()), 1.0))
    for _ in range(max_iter):
        g = gradient(q)
        if np.max(np.abs(g)) <= tol * fscale:
            return q
        h = hessian(q)
        # A bearing inside its clearance has no stiffness, which can leave the
        # Hessian singular (a carrier turning freely until its pins touch the
        # planets): regularise with a small multiple of the nominal linear
        # stiffness (Levenberg-Marquardt) and let the line search take the step.
        # A Hessian can also pass the Cholesky test and still be singular to
        # working precision (condition ~1e19, seen at 122.3 rad/s, 344 N m):
        # then the solve fails or is not finite, and mu grows the same way.
        mu = 0.0
        while True:
            try:
                np.linalg.cholesky(h + mu * d_reg)
                d = -np.linalg.solve(h + mu * d_reg, g)
                if np.all(np.isfinite(d)):
                    break
            except np.linalg.LinAlgError:
                pass
            if mu > 1e6:
                raise ConfigError("members", system.name, "a static equilibrium under the load",
                                  "the stiffness stays singular however it is regularised")
            mu = 1e-9 if mu == 0.0 else mu * 10.0
        e0 = energy(q)
        slope = float(g @ d)
        step = 1.0
        # the energy change near the solution is at round-off level: allow it
        margin = 64 * np.finfo(float).eps * max(abs(e0), 1e-300)
        while energy(q + step * d) > e0 + 1e-4 * step * slope + margin and step > 1e-12:
            step *= 0.5
        q = q + step * d
    raise ConfigError("members", system.name, "a static equilibrium under the load",
                      f"Newton iteration did not converge in {max_iter} steps "
                      f"(residual {np.max(np.abs(gradient(q))):.3g} N)")


@dataclass(frozen=True)
class ModalResult:
    """Natural frequencies and mode shapes of the time-averaged model.

    Attributes
    ----------
    frequencies_hz : ndarray, shape (n_modes,)
        Ascending, Hz.
    shapes : ndarray, shape (n_dof, n_modes)
        Mass-normalised mode shapes (``shapes.T @ M @ shapes = I``).
    kinds : list of str
        ``rotational``, ``translational``, ``planet`` or ``other``.
    multiplicity : ndarray of int, shape (n_modes,)
        How many modes share each frequency (relative tolerance ``1e-6``).
    dof_names : list of str
    stiffness, mass : ndarray, shape (n_dof, n_dof)
        The matrices that were solved.

    Examples
    --------
    >>> from planetvib.sim import load_preset, modes
    >>> result = modes(load_preset("lin_parker_1999"))
    >>> result.shapes.shape, result.dof_names[:3]
    ((21, 21), ['sun.x', 'sun.y', 'sun.theta'])
    >>> print("\\n".join(result.table().splitlines()[:5]))
    mode        f (Hz)  kind          mult
       1          0.00  rotational       1
       2        727.27  translational    2
       3        727.27  translational    2
       4       1091.16  translational    2
    """

    frequencies_hz: np.ndarray
    shapes: np.ndarray
    kinds: list
    multiplicity: np.ndarray
    dof_names: list
    stiffness: np.ndarray
    mass: np.ndarray
    system_name: str = ""

    def to_dict(self) -> dict:
        return {"system": self.system_name, "frequencies_hz": [float(f) for f in self.frequencies_hz],
                "kinds": list(self.kinds), "multiplicity": [int(m) for m in self.multiplicity]}

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), indent=2)

    def table(self) -> str:
        lines = [f"{'mode':>4}  {'f (Hz)':>12}  {'kind':<13} {'mult':>4}"]
        for i, (f, k, m) in enumerate(zip(self.frequencies_hz, self.kinds, self.multiplicity)):
            lines.append(f"{i + 1:>4}  {f:>12.2f}  {k:<13} {m:>4}")
        return "\n".join(lines)


def linearised_stiffness(system: System, *, input_speed: float = 0.0, load_torque: float | None = None,
                         q_static: np.ndarray | None = None) -> np.ndarray:
    """Time-averaged stiffness matrix with bearings at their tangent
    stiffness at the static deflection, shape (n_dof, n_dof).

    ``q_static`` (m, rad; shape (n_dof,)) is that deflection when the caller
    has it already (:func:`static_equilibrium` at the same operating point)."""
    if not any(b.bearing is not None for b in system.bearings):
        return system.stiffness_matrix()
    q = q_static if q_static is not None else static_equilibrium(system, input_speed=input_speed,
                                                                 load_torque=load_torque)
    kb = {}
    for j in range(len(system.bearings)):
        g = system.bearing_map(j)
        kt = _bearing_tangent(system, j, g @ q)
        kb[j] = 0.5 * (kt + kt.T)
    return system.stiffness_matrix(bearing_stiffness=kb)


def _set_sizes(system: System) -> dict:
    sizes: dict[str, int] = {}
    for b in system.bodies:
        if b.kind == "planet":
            sizes[b.planet_set] = sizes.get(b.planet_set, 0) + 1
    return sizes


def _equally_spaced(system: System) -> bool:
    sets: dict[str, list[float]] = {}
    for b in system.bodies:
        if b.kind == "planet":
            sets.setdefault(b.planet_set, []).append(b.angle)
    for angles in sets.values():
        n = len(angles)
        a = np.sort(np.mod(np.array(angles) - angles[0], 2 * np.pi))
        if n > 1 and np.max(np.abs(np.diff(np.append(a, 2 * np.pi)) - 2 * np.pi / n)) > 1e-9:
            return False
    return True


def modes(system: System, *, input_speed: float = 0.0, load_torque: float | None = None,
          rel_tol: float = 1e-4) -> ModalResult:
    """Natural frequencies (Hz, ascending) and classified mode shapes.

    Parameters
    ----------
    system : System
    input_speed : float
        rad/s; only the planets' centripetal bearing load depends on it.
    load_torque : float, optional
        N m; default the system's nominal load (it sets the bearings' tangent
        stiffness).
    rel_tol : float
        Relative tolerance for repeated frequencies and for "no motion" of
        the central members in the classification.

    Examples
    --------
    Lin & Parker's (1999) single-stage example (their Table 1 parameters)
    with four planets: a rigid-body rotation (the sun is torsionally free),
    then translational pairs, distinct rotational modes and a planet mode:

    >>> from planetvib.sim import load_preset, modes
    >>> result = modes(load_preset("lin_parker_1999"))
    >>> [round(float(f), 1) for f in result.frequencies_hz[:7]]
    [0.0, 727.3, 727.3, 1091.2, 1091.2, 1536.5, 1808.2]
    >>> result.kinds[:7]
    ['rotational', 'translational', 'translational', 'translational', 'translational', 'rotational', 'planet']
    """
    k = linearised_stiffness(system, input_speed=input_speed, load_torque=load_torque)
    m = system.mass_matrix()
    lam, phi = scipy.linalg.eigh(k, m)
    lam = np.clip(lam, 0.0, None)
    freqs = np.sqrt(lam) / (2 * math.pi)
    n = len(freqs)
    mult = np.ones(n, int)
    scale = max(float(freqs.max()), 1.0)
    i = 0
    while i < n:
        j = i
        while j + 1 < n and abs(freqs[j + 1] - freqs[i]) <= rel_tol * max(freqs[i], 1e-3 * scale):
            j += 1
        mult[i:j + 1] = j - i + 1
        i = j + 1
    # the structure needs at least three equally spaced planets per set
    structured = _equally_spaced(system) and min(_set_sizes(system).values()) >= 3
    kinds = _classify(system, phi, rel_tol) if structured else ["other"] * n
    return ModalResult(frequencies_hz=freqs, shapes=phi, kinds=kinds, multiplicity=mult,
                       dof_names=system.dof_names(), stiffness=k, mass=m, system_name=system.name)


def _classify(system: System, phi: np.ndarray, tol: float) -> list[str]:
    central = [i for i, b in enumerate(system.bodies) if b.kind == "central"]
    trans = np.array([3 * i + j for i in central for j in (0, 1)])
    rot = np.array([3 * i + 2 for i in central])
    msqrt = np.sqrt(np.diag(system.mass_matrix()))
    kinds = []
    for v in (phi * msqrt[:, None]).T:  # kinetic-energy weighted
        total = float(v @ v)
        t = float(v[trans] @ v[trans]) / total
        r = float(v[rot] @ v[rot]) / total
        eps = math.sqrt(tol)
        if t < eps and r < eps:
            kinds.append("planet")
        elif t < eps:
            kinds.append("rotational")
        elif r < eps:
            kinds.append("translational")
        else:
            kinds.append("other")
    return kinds
