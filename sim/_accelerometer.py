"""Positioned accelerometers: a sensor at one place on the ring gear's rim (issue 16).

Nobody measures a ring gear's angular acceleration directly: an
accelerometer is bolted to the housing at one place and hears each planet
louder as the planet passes it.  This module turns the simulated response
into what such a sensor records, at an angle ``theta`` (fixed frame,
counter-clockwise from the x axis) on the outer radius ``R`` of the sensor
member's rim (``rim_radius_mm`` of the preset's gear; ring 2 on
``paper_compound``).

Rigid-body part (``transfer_path="none"``)
    A point of a rigid body at ``R (cos theta, sin theta)`` from its centre
    accelerates by ``a_c + alpha x r - omega^2 r``.  The model's ring
    motions are small vibrations (Lin & Parker 1999 linearise the
    kinematics about the nominal motion; the ring's vibratory rotation is
    micro-radians), so the second-order term ``omega^2 R`` is dropped, as
    the equations of motion drop it:

    * tangential ``a_t = R alpha_z - a_x sin theta + a_y cos theta``,
    * radial ``a_r = a_x cos theta + a_y sin theta``

    with ``alpha_z``, ``a_x``, ``a_y`` the channels ``<member>.alpha_z``,
    ``<member>.ax``, ``<member>.ay``: exactly their linear combination.

Transfer path (``transfer_path="planet-pass"``, the default)
    A transducer on a planetary gearbox's housing hears the vibration of a
    planet's ring mesh through a path whose gain depends on the planet's
    angular distance from the transducer, largest when the planet passes it:
    McFadden & Smith (1985), "An explanation for the asymmetry of the
    modulation sidebands about the tooth meshing frequency in epicyclic gear
    vibration", Proc. IMechE C 199(1):65-70, model it as a window in the
    planet's angle; McFadden (1994), J. Vib. Acoust. 116:179-187, and
    Inalpolat & Kahraman (2009), J. Sound Vib. 323:677-696, use Hann-type
    windows.  Here each planet ``p`` meshing the member adds

        a_tp(t) = w(phi_p(t) - theta) * (F_p(t) - <F_p>) . e / m_eff

    to the channel of direction ``e`` (the sensor's tangential or radial unit
    vector), with ``phi_p`` the fixed-frame angle of its mesh's pitch point
    (the carrier turning at its nominal speed), ``F_p`` the mesh force
    vector on the member (both flanks) and ``<F_p>`` its mean over the run
    along the mesh's line of action (a steady force turning with the carrier
    accelerates nothing).

    ASSUMPTIONS (no source gives these numbers for this gearbox):

    * the window ``w(d) = cos^2(pi d / (2 h))`` for ``|d| < h``, else 0, a
      Hann window of half-width ``h = pi / N`` (``N`` planets on the
      member): each planet is heard while it is within its own sector of
      the rim, and the windows of neighbouring planets just touch
      (:data:`WINDOW_HALF_WIDTH_SECTORS`);
    * the effective mass ``m_eff`` is the mass of the rim sector under the
      window, ``2 h / (2 pi)`` of the member's mass (``m / N`` for the
      default width; :func:`effective_mass`): the local structure responds to
      the passing planet's force as that sector would, quasi-statically.

    With the transfer path the channel's mesh line is amplitude-modulated at
    the planet-pass frequency ``N f_c``; the rigid channel has no such
    modulation from a healthy set whose planets mesh in phase.
"""
from __future__ import annotations

import math

import numpy as np

from planetvib.errors import ConfigError

__all__ = ["WINDOW_HALF_WIDTH_SECTORS", "rim_radius", "ring_meshes", "window", "effective_mass",
           "rigid_channels", "transfer_path_channels"]

#: The window's half-width in planet sectors (``h = WINDOW_HALF_WIDTH_SECTORS x pi / N``).  ASSUMPTION:
#: 1, the neighbouring planets' windows just touch (see the module docstring).
WINDOW_HALF_WIDTH_SECTORS = 1.0


def rim_radius(system, member: int) -> float:
    """The outer radius of the member's rim, m: where a positioned accelerometer sits.

    The gear's ``rim_radius`` (``rim_radius_mm`` in the preset) or its
    documented default (:attr:`planetvib.sim.Gear.effective_rim_radius`).
    A gear known only by lumped parameters has none: one ConfigError names
    the member.
    """
    gear = system.bodies[member].gear
    r = getattr(gear, "effective_rim_radius", None)
    if r is None:
        raise ConfigError("accelerometers_deg", "(positioned accelerometers)",
                          f"a preset whose sensor member {system.bodies[member].name!r} has a gear geometry with a rim",
                          f"{system.name!r} gives {system.bodies[member].name} by lumped parameters only")
    return float(r)


def ring_meshes(system, member: int) -> list[int]:
    """The meshes whose gear B is ``member`` (a ring's planet meshes), by index into ``system.meshes``."""
    return [j for j, m in enumerate(system.meshes) if m.b == member]


def window(d: np.ndarray, n_planets: int, sectors: float = WINDOW_HALF_WIDTH_SECTORS) -> np.ndarray:
    """The transfer-path window of an angular distance ``d`` (rad), for ``n_planets`` on the member.

    ``cos^2(pi d / (2 h))`` for ``|d| < h``, else 0, with ``d`` wrapped to
    (-pi, pi] and ``h = sectors x pi / n_planets`` (module docstring).

    Examples
    --------
    >>> float(window(np.array([0.0]), 3)[0]), float(window(np.array([math.pi / 3]), 3)[0])
    (1.0, 0.0)
    """
    h = sectors * math.pi / n_planets
    d = np.angle(np.exp(1j * np.asarray(d, float)))
    return np.where(np.abs(d) < h, np.cos(np.pi * d / (2.0 * h)) ** 2, 0.0)


def effective_mass(system, member: int, n_planets: int, sectors: float = WINDOW_HALF_WIDTH_SECTORS) -> float:
    """The mass the passing planet's force accelerates at the sensor, kg: the rim sector under the window.

    ASSUMPTION (module docstring): ``m x 2 h / (2 pi)`` with ``h`` the
    window's half-width, ``m / n_planets`` for the default width.
    """
    h = sectors * math.pi / n_planets
    return float(system.bodies[member].mass) * min(2.0 * h / (2.0 * math.pi), 1.0)


def _directions(angles_deg) -> tuple[np.ndarray, np.ndarray]:
    th = np.radians(np.asarray(angles_deg, float))
    tangential = np.stack([-np.sin(th), np.cos(th)], axis=1)
    radial = np.stack([np.cos(th), np.sin(th)], axis=1)
    return tangential, radial


def rigid_channels(rigid: np.ndarray, *, radius: float, angles_deg) -> np.ndarray:
    """Tangential and radial rim accelerations from the rigid-body channels.

    Parameters
    ----------
    rigid : ndarray, shape (n, 3)
        ``alpha_z`` (rad/s^2), ``a_x``, ``a_y`` (m/s^2, fixed frame) of the member.
    radius : float
        m, where the sensors sit.
    angles_deg : sequence of int
        The sensors' angles, fixed frame.

    Returns
    -------
    ndarray, shape (n, 2 x len(angles_deg))
        Per angle, tangential then radial, m/s^2 (the order of
        :func:`planetvib.vocab.accelerometer_channels`).

    Examples
    --------
    >>> rigid_channels(np.array([[2.0, 3.0, 5.0]]), radius=0.5, angles_deg=[0, 90])
    array([[ 6.,  3., -2.,  5.]])
    """
    t, r = _directions(angles_deg)
    out = np.empty((rigid.shape[0], 2 * len(t)))
    out[:, 0::2] = radius * rigid[:, :1] + rigid[:, 1:3] @ t.T
    out[:, 1::2] = rigid[:, 1:3] @ r.T
    return out


def transfer_path_channels(system, member: int, *, mesh_force: np.ndarray, t: np.ndarray, carrier_speed: float,
                           angles_deg, sectors: float = WINDOW_HALF_WIDTH_SECTORS) -> np.ndarray:
    """The planets' share through the transfer path, per sensor, tangential then radial, m/s^2.

    Parameters
    ----------
    system : System
    member : int
        The body the sensors sit on (its planet meshes pass them).
    mesh_force : ndarray, shape (n, n_meshes, 2)
        Working- and back-flank contact forces of every mesh, N, at the times ``t``.
    t : ndarray, shape (n,)
        s, from the start of the simulation (the carrier frame's angle is
        ``carrier_speed x t``).
    carrier_speed : float
        rad/s, signed (``System.speeds``).
    angles_deg : sequence of int

    Returns
    -------
    ndarray, shape (n, 2 x len(angles_deg))
    """
    meshes = ring_meshes(system, member)
    if not meshes:
        raise ConfigError("transfer_path", "planet-pass", "a sensor member that meshes with planets",
                          f"{system.bodies[member].name} has no planet mesh: use transfer_path='none'")
    n_pl = len(meshes)
    m_eff = effective_mass(system, member, n_pl, sectors)
    tan, rad = _directions(angles_deg)
    theta = np.radians(np.asarray(angles_deg, float))
    psi = carrier_speed * np.asarray(t, float)
    c, s = np.cos(psi), np.sin(psi)
    out = np.zeros((len(psi), 2 * len(theta)))
    for j in meshes:
        m = system.meshes[j]
        f = mesh_force[:, j, :]
        dyn = f - f.mean(axis=0)                      # along each flank's line of action
        fx_c = dyn @ m.n[:, 0]                        # carrier frame, force on the member
        fy_c = dyn @ m.n[:, 1]
        fx, fy = c * fx_c - s * fy_c, s * fx_c + c * fy_c
        phi = psi + math.atan2(m.pitch_point[1], m.pitch_point[0])
        for k, th in enumerate(theta):
            w = window(phi - th, n_pl, sectors) / m_eff
            out[:, 2 * k] += w * (fx * tan[k, 0] + fy * tan[k, 1])
            out[:, 2 * k + 1] += w * (fx * rad[k, 0] + fy * rad[k, 1])
    return out
