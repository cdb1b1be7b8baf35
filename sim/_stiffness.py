"""Time-varying mesh stiffness of spur gear pairs by the potential energy method.

The paper's Eqs. (9)-(20) (its reference [20]) are the potential energy
method: the tooth is a non-uniform cantilever on the gear body, and the
stiffness of one tooth pair along the line of action is the series
combination of

- Hertzian contact (Yang & Sun 1985, as used by Tian 2004),
- bending, shear and axial compression of each tooth (Yang & Lin 1987;
  Tian 2004; paper Eqs. 12-14), integrated over the involute,
- the fillet-foundation (gear body) deflection of each gear (Sainsot,
  Velex & Duverger 2004; paper Eqs. 16-18 with the signed coefficients of
  docs/design.md),

and the mesh stiffness at an instant is the sum over the tooth pairs then in
contact (paper Eq. 20 for one pair).  Everything is linear in the face width.

References
----------
- D. C. H. Yang, J. Y. Lin, "Hertzian damping, tooth friction and bending
  elasticity in gear impact dynamics", J. Mech. Transm. Autom. Des. 109
  (1987) 189-196.
- D. C. H. Yang, Z. S. Sun, "A rotary model for spur gear dynamics",
  J. Mech. Transm. Autom. Des. 107 (1985) 529-535 (Hertzian stiffness).
- X. Tian, "Dynamic simulation for system response of gearbox including
  localized gear faults", MSc thesis, University of Alberta, 2004, ch. 2.
- Z. Chen, Y. Shao, "Analytical mesh stiffness calculation of a spur gear
  pair with tooth root crack", Eng. Fail. Anal. 18 (2011) 2149-2164 (root
  circle below the base circle: a straight section between the two).
- P. Sainsot, P. Velex, O. Duverger, "Contribution of gear body to tooth
  deflections - a new bidimensional analytical formula", J. Mech. Design
  126 (2004) 748-752.
- Z. Chen, Y. Shao, "Mesh stiffness of an internal spur gear pair with ring
  gear rim deformation", Mech. Mach. Theory 69 (2013) 1-12 (internal-gear
  tooth as a cantilever bounded by the involutes of the mating space).
- X. Liang, M. J. Zuo, M. Pandey, "Analytical evaluation of time-varying
  mesh stiffness for planetary gear sets", Mech. Mach. Theory 76 (2014)
  20-38 (the same tooth integrals for sun, planet and ring).
"""
from __future__ import annotations

import math
import numbers
import warnings
from dataclasses import dataclass

import numpy as np

from planetvib.errors import ConfigError
from planetvib.sim._geometry import (
    DEFAULT_BORE_FRACTION,
    Gear,
    LineOfAction,
    _check_mesh,
)

__all__ = [
    "SAINSOT_TABLE",
    "sainsot_coefficients",
    "hertz_stiffness",
    "tooth_compliance",
    "SinglePairStiffness",
    "MeshStiffness",
    "mesh_stiffness",
]

#: Sainsot, Velex & Duverger (2004), Table 1, with the signs that the
#: paper's Table 2 lost (docs/design.md): X* = A/θf² + B·hfi² + C·hfi/θf + D/θf + E·hfi + F.
SAINSOT_TABLE: dict[str, tuple[float, float, float, float, float, float]] = {
    "L": (-5.574e-5, -1.9986e-3, -2.3015e-4, 4.7702e-3, 0.0271, 6.8045),
    "M": (60.111e-5, 28.100e-3, -83.431e-4, -9.9256e-3, 0.1624, 0.9086),
    "P": (-50.952e-5, 185.50e-3, 0.0538e-4, 53.300e-3, 0.2895, 0.9236),
    "Q": (-6.2042e-5, 9.0889e-3, -4.0964e-4, 7.8297e-3, -0.1472, 0.6904),
}

_SHEAR_FACTOR = 1.2  # Timoshenko shear coefficient of a rectangular section (paper Eq. 12)


def sainsot_coefficients(hfi, theta_f) -> dict:
    """Coefficients L*, M*, P*, Q* of Sainsot's fillet-foundation formula.

    ``X*(hfi, theta_f) = A/theta_f^2 + B hfi^2 + C hfi/theta_f + D/theta_f + E hfi + F``
    (Sainsot, Velex & Duverger 2004, Eq. (5) and Table 1; paper Eq. 17 with
    Table 2, whose signs are lost there: the signed values are
    :data:`SAINSOT_TABLE`, from docs/design.md).

    Parameters
    ----------
    hfi : float or ndarray
        Ratio ``r_f / r_int`` of the root radius to the bore radius (> 1 for a
        real gear).
    theta_f : float or ndarray
        Half angle of the tooth at the root circle, rad (> 0), broadcastable
        with ``hfi``.

    Returns
    -------
    dict
        ``{"L": ..., "M": ..., "P": ..., "Q": ...}``, dimensionless, floats or
        arrays of the broadcast shape.

    Examples
    --------
    The coefficients for the long planet of the paper's set (27 teeth, module
    2.5 mm, bore 21.585 mm):

    >>> from planetvib.sim import Gear, sainsot_coefficients
    >>> planet = Gear(teeth=27, module=2.5e-3, face_width=20e-3, rim_radius=21.585e-3)
    >>> hfi = planet.root_radius / planet.effective_rim_radius
    >>> round(hfi, 4), round(planet.root_half_angle, 4)
    (1.4188, 0.1116)
    >>> c = sainsot_coefficients(hfi, planet.root_half_angle)
    >>> {k: round(v, 3) for k, v in c.items()}
    {'L': 6.874, 'M': 1.049, 'P': 2.145, 'Q': 0.56}
    """
    h = np.asarray(hfi, dtype=float)
    th = np.asarray(theta_f, dtype=float)
    if np.any(~np.isfinite(th)) or np.any(th <= 0.0):
        raise ConfigError("theta_f", theta_f, "a root half angle > 0 rad")
    if np.any(~np.isfinite(h)) or np.any(h <= 0.0):
        raise ConfigError("hfi", hfi, "a radius ratio r_f / r_int > 0")
    out = {}
    for key, (a, b, c, d, e, f) in SAINSOT_TABLE.items():
        v = a / th**2 + b * h**2 + c * h / th + d / th + e * h + f
        out[key] = float(v) if v.ndim == 0 else v
    return out


def hertz_stiffness(gear1: Gear, gear2: Gear, face_width: float | None = None) -> float:
    """Hertzian contact stiffness of a tooth pair, N/m.

    ``K_h = pi W / (2 [(1 - nu1^2)/E1 + (1 - nu2^2)/E2])``, which for one
    material is ``pi E W / (4 (1 - nu^2))`` (Yang & Sun 1985; Tian 2004,
    ch. 2).  The paper's Eq. (15) prints the inverse (a compliance) by
    mistake.  Independent of the contact position (linearised Hertz).

    Parameters
    ----------
    gear1, gear2 : Gear
        The two gears (materials from ``youngs_modulus`` and ``poisson``).
    face_width : float, optional
        Contact width, m; default the smaller face width.

    Returns
    -------
    float
        Contact stiffness along the line of action, N/m.
    """
    w = min(gear1.face_width, gear2.face_width) if face_width is None else float(face_width)
    c = (1.0 - gear1.poisson**2) / gear1.youngs_modulus + (1.0 - gear2.poisson**2) / gear2.youngs_modulus
    return math.pi * w / (2.0 * c)


def _gauss(n: int):
    x, w = np.polynomial.legendre.leggauss(n)
    return x, w


def _foundation_params(gear: Gear) -> tuple[float, float, str | None]:
    """(hfi, theta_f, warning or None) for Sainsot's formula, with the
    documented assumptions."""
    rf = gear.root_radius
    if gear.internal:
        # No published foundation fit exists for a ring.  We use Sainsot's
        # external form with the bore ratio that gives an external annulus
        # the same shear (torsional) compliance as the ring's rim clamped at
        # its outside: 1/r_int^2 - 1/r_f^2 = 1/r_f^2 - 1/R_o^2, i.e.
        # hfi = sqrt(2 - (r_f / R_o)^2), so that a thicker rim is softer, as a
        # smaller bore is for an external gear.
        ro = gear.effective_rim_radius
        return math.sqrt(2.0 - (rf / ro) ** 2), gear.root_half_angle, None
    rint = gear.effective_rim_radius
    msg = None
    if rint <= 0.0:
        rint = DEFAULT_BORE_FRACTION * rf
        msg = (f"{gear}: rim_radius=0 (solid gear) has no bore for Sainsot's fillet-foundation "
               f"formula (hfi = r_f / r_int); used r_int = {DEFAULT_BORE_FRACTION} r_f = "
               f"{rint * 1e3:.4g} mm. Set rim_radius to the shaft radius to avoid this.")
    return rf / rint, gear.root_half_angle, msg


def tooth_compliance(gear: Gear, roll, *, face_width: float | None = None,
                     quadrature_nodes: int = 48) -> dict:
    """Compliances of one tooth loaded on its involute, m/N.

    External tooth (Yang & Lin 1987; Tian 2004, ch. 2; paper Eqs. 12-14): with the
    base half angle ``a2 = (pi/2 + 2x tan a)/z + inv a`` and the load angle
    ``a1 = t - a2`` (``t = roll / r_b``, the roll angle of the contact), a
    profile point with tangent angle ``u`` lies at half thickness
    ``h = r_b [sin u + (a2 - u) cos u]`` and height
    ``x = r_b [cos u - (a2 - u) sin u]``, and

    - ``1/K_b = int (((x_k - x) cos a1 - h_k sin a1)^2 / (E I)) dx``, ``I = 2 h^3 W / 3``,
    - ``1/K_s = int 1.2 cos^2 a1 / (G A) dx``, ``A = 2 h W``, ``G = E / (2 (1 + nu))``,
    - ``1/K_a = int sin^2 a1 / (E A) dx``,

    integrated by Gauss-Legendre from the root to the load point: from the
    root circle along the involute when the root circle lies above the base
    circle, else along the whole involute from the base circle plus a
    straight section of constant half thickness ``r_b sin a2`` between the
    root and the base circles (Chen & Shao 2011; Liang et al. 2014), in
    closed form.  The undercut of a small pinion is not modelled.

    Internal tooth (Chen & Shao 2013; Liang et al. 2014): the ring tooth is
    bounded by the involutes of the mating space, with the (virtual) base half
    angle ``g2 = (pi/2 + 2x tan a)/z - inv a`` and load angle
    ``phi_k = g2 + t``; a profile point with tangent angle ``phi`` lies at
    ``h = r_b [sin phi - (phi - g2) cos phi]``,
    ``x = r_b [cos phi + (phi - g2) sin phi]``, and the same three integrals
    run from the load point outwards to the ring's root circle.

    Fillet foundation (Sainsot et al. 2004; paper Eq. 16):
    ``delta_f / F = cos^2 a_m / (W E) [L* (u_f/S_f)^2 + M* (u_f/S_f) + P* (1 + Q* tan^2 a_m)]``
    with ``a_m`` the load angle, ``u_f`` the distance from the root circle
    to where the line of force crosses the tooth centre line,
    ``S_f = 2 r_f theta_f`` and ``theta_f`` :attr:`Gear.root_half_angle`
    (the half angle of the tooth at the root circle, as Sainsot defines it;
    the paper's text speaks of the base circle and of the central angle of a
    whole tooth, which is not Sainsot's definition); ``hfi = r_f / r_int``
    for an external gear.  For a ring (no published
    fit) the external form with ``hfi = sqrt(2 - (r_f / R_o)^2)``, the bore
    ratio of an external annulus with the same shear compliance as the rim
    (an assumption, see the module source).

    Parameters
    ----------
    gear : Gear
        The gear whose tooth is loaded.
    roll : float or ndarray, shape (n,)
        Roll distance of the contact point, i.e. its distance along the line
        of action from the gear's base-circle tangent point, m, > 0 and on
        the flank: from ``sqrt(max(r_f, r_b)^2 - r_b^2)`` to
        ``sqrt(r_a^2 - r_b^2)`` (external) or from ``sqrt(r_a^2 - r_b^2)``
        to ``sqrt(r_f^2 - r_b^2)`` (internal).
    face_width : float, optional
        Loaded face width, m; default the gear's face width.
    quadrature_nodes : int
        Gauss-Legendre nodes of the tooth integrals, >= 4.

    Returns
    -------
    dict
        ``bending``, ``shear``, ``axial``, ``fillet``: compliances along the
        line of action, m/N, arrays shaped like ``roll``.
    """
    n = _check_nodes(quadrature_nodes)
    roll = np.atleast_1d(np.asarray(roll, dtype=float))
    w = gear.face_width if face_width is None else float(face_width)
    if not (math.isfinite(w) and w > 0.0):
        raise ConfigError("face_width", face_width, "a face width > 0 m")
    rb = gear.base_radius
    lo_r, hi_r = ((gear.tip_radius, gear.root_radius) if gear.internal
                  else (max(gear.root_radius, rb), gear.tip_radius))
    lo_s, hi_s = math.sqrt(max(lo_r**2 - rb**2, 0.0)), math.sqrt(hi_r**2 - rb**2)
    tol = 1e-9 * hi_s
    if (np.any(~np.isfinite(roll)) or np.any(roll <= 0.0)
            or np.any(roll < lo_s - tol) or np.any(roll > hi_s + tol)):
        raise ConfigError("roll", roll,
                          f"roll distances on the involute flank, in [{lo_s:.6g}, {hi_s:.6g}] m "
                          "(between the root or base circle and the tip circle)")
    hfi, theta_f, msg = _foundation_params(gear)
    if msg:
        warnings.warn(msg, UserWarning, stacklevel=2)
    return _tooth_compliance(gear, roll, w, n, hfi, theta_f)


def _tooth_compliance(gear: Gear, roll: np.ndarray, w: float, n: int,
                      hfi: float, theta_f: float) -> dict:
    e, nu = gear.youngs_modulus, gear.poisson
    rb, rf = gear.base_radius, gear.root_radius
    x, wq = _gauss(n)
    t = roll / rb
    if gear.internal:
        g2 = gear.base_half_angle
        phik = g2 + t
        ck, sk = np.cos(phik), np.sin(phik)
        hk = rb * (sk - t * ck)
        xk = rb * (ck + t * sk)
        lo = phik
        hi = np.full_like(phik, g2 + math.sqrt((rf / rb) ** 2 - 1.0))
        half = 0.5 * (hi - lo)[:, None]
        u = half * x[None, :] + 0.5 * (hi + lo)[:, None]
        h = rb * (np.sin(u) - (u - g2) * np.cos(u))
        xx = rb * (np.cos(u) + (u - g2) * np.sin(u))
        dx = rb * (u - g2) * np.cos(u) * half * wq[None, :]
        arm = (xx - xk[:, None]) * ck[:, None] - hk[:, None] * sk[:, None]
        load_angle = phik
        uf = rf - (xk + hk * np.tan(phik))
        straight = None
    else:
        a2 = gear.base_half_angle
        a1 = t - a2
        ck, sk = np.cos(a1), np.sin(a1)
        hk = rb * (-sk + (a1 + a2) * ck)
        xk = rb * (ck + (a1 + a2) * sk)
        top = a2 - math.sqrt((rf / rb) ** 2 - 1.0) if rf > rb else a2
        lo = -a1
        hi = np.full_like(a1, top)
        half = 0.5 * (hi - lo)[:, None]
        u = half * x[None, :] + 0.5 * (hi + lo)[:, None]
        h = rb * (np.sin(u) + (a2 - u) * np.cos(u))
        xx = rb * (np.cos(u) - (a2 - u) * np.sin(u))
        dx = rb * (a2 - u) * np.cos(u) * half * wq[None, :]
        arm = (xk[:, None] - xx) * ck[:, None] - hk[:, None] * sk[:, None]
        load_angle = a1
        uf = xk - hk * np.tan(a1) - rf
        straight = None
        if rf < rb:
            hb = rb * math.sin(a2)
            x_b = rb * math.cos(a2)
            x_f = math.sqrt(rf**2 - hb**2)
            straight = (hb, x_f, x_b)
    c2, s2 = np.cos(load_angle) ** 2, np.sin(load_angle) ** 2
    bending = np.sum(arm**2 / (e * (2.0 / 3.0) * h**3 * w) * dx, axis=1)
    inv_h = np.sum(dx / h, axis=1)
    shear = _SHEAR_FACTOR * 2.0 * (1.0 + nu) * c2 / (e * 2.0 * w) * inv_h
    axial = s2 / (e * 2.0 * w) * inv_h
    if straight is not None:
        hb, x_f, x_b = straight
        # Closed form of the bending integral over the constant section:
        # with q = (x_k - x) cos a1 - h_k sin a1, dq = -cos a1 dx.
        q_f = (xk - x_f) * ck - hk * sk
        q_b = (xk - x_b) * ck - hk * sk
        bending = bending + (q_f**3 - q_b**3) / (3.0 * ck) / (e * (2.0 / 3.0) * hb**3 * w)
        shear = shear + _SHEAR_FACTOR * 2.0 * (1.0 + nu) * c2 * (x_b - x_f) / (e * 2.0 * hb * w)
        axial = axial + s2 * (x_b - x_f) / (e * 2.0 * hb * w)
    co = sainsot_coefficients(hfi, theta_f)
    sf = 2.0 * rf * theta_f
    r = uf / sf
    fillet = c2 / (w * e) * (co["L"] * r**2 + co["M"] * r + co["P"] * (1.0 + co["Q"] * np.tan(load_angle) ** 2))
    return {"bending": bending, "shear": shear, "axial": axial, "fillet": fillet}


def _check_nodes(n) -> int:
    if not isinstance(n, numbers.Integral) or isinstance(n, bool) or not (4 <= n <= 1024):
        raise ConfigError("quadrature_nodes", n, "an integer in [4, 1024]")
    return int(n)


@dataclass(frozen=True, eq=False)
class SinglePairStiffness:
    """Stiffness of one tooth pair over its whole engagement path.

    All arrays have shape (n,), ordered from the start of active profile to
    its end (direction of travel when gear 1 drives forward).

    Attributes
    ----------
    position : ndarray
        Contact position along the line of action relative to the pitch
        point, m (negative: approach, on gear 1's flank below the pitch circle).
    hertz : ndarray
        Hertzian contact stiffness, N/m (constant).
    bending1, shear1, axial1, fillet1 : ndarray
        Bending, shear, axial-compression and fillet-foundation stiffness of
        gear 1's tooth, N/m.
    bending2, shear2, axial2, fillet2 : ndarray
        The same for gear 2's tooth, N/m.
    total : ndarray
        Series combination of all of them (paper Eq. 20), N/m.
    """

    position: np.ndarray
    hertz: np.ndarray
    bending1: np.ndarray
    shear1: np.ndarray
    axial1: np.ndarray
    fillet1: np.ndarray
    bending2: np.ndarray
    shear2: np.ndarray
    axial2: np.ndarray
    fillet2: np.ndarray
    total: np.ndarray

    def __getitem__(self, key: str) -> np.ndarray:
        # Lets callers treat it as the dict the brief allows for.
        return getattr(self, key)

    def keys(self):
        """Names of the arrays (as for a dict)."""
        return ("position", "hertz", "bending1", "shear1", "axial1", "fillet1",
                "bending2", "shear2", "axial2", "fillet2", "total")


@dataclass(frozen=True, eq=False)
class MeshStiffness:
    """Time-varying mesh stiffness of a gear pair over one mesh period.

    Phase convention (the integrator and Parker & Lin's mesh phasing rely on
    it): the phase is the fraction of one mesh period, i.e. of one base pitch
    of travel of the contact point along the line of action, in [0, 1).
    Phase 0 is the instant at which some tooth pair's contact point is at the
    pitch point; the phase increases as gear 1 rotates forward in mesh, the
    contact points moving from the start of active profile (gear 1's root)
    towards its end (gear 1's tip).  A phase advance of 1 is a rotation of
    gear 1 by ``period_angle1 = 2 pi / z1``.

    Attributes
    ----------
    phase : ndarray, shape (samples,)
        Mesh phase ``i / samples``, in [0, 1).
    stiffness : ndarray, shape (samples,)
        Total mesh stiffness along the line of action (sum over the pairs in
        contact), N/m.
    position : ndarray, shape (samples,)
        Contact position of the pair nearest the pitch point, m along the
        line of action from the pitch point, in [-p_b/2, p_b/2)
        (``position = wrap(phase) * base_pitch``).
    pairs : ndarray of int, shape (samples,)
        Number of tooth pairs in contact.
    contact_ratio : float
        Transverse contact ratio.
    mean, maximum, minimum : float
        Mean over the period, maximum and minimum of ``stiffness``, N/m.
    single_pair : SinglePairStiffness
        One pair's stiffness and its components over its engagement path.
    gear1, gear2 : Gear
        The external gear and its mate.
    internal : bool
        True for an internal mesh.
    period_angle1 : float
        Rotation of gear 1 per mesh period, ``2 pi / z1``, rad.
    base_pitch : float
        Base pitch, m.
    line_of_action : LineOfAction
        The path of contact (positions from T1).

    Examples
    --------
    >>> from planetvib.sim import Gear, mesh_stiffness
    >>> sun = Gear(teeth=30, module=2.5e-3, face_width=20e-3)
    >>> planet = Gear(teeth=27, module=2.5e-3, face_width=20e-3, rim_radius=21.585e-3)
    >>> ms = mesh_stiffness(sun, planet)
    >>> ms.phase[:3], round(ms.period_angle1, 5)
    (array([0.        , 0.00390625, 0.0078125 ]), 0.20944)
    >>> int(ms.pairs[0]), round(ms.at(0.0) / 1e8, 3)        # one pair at the pitch point
    (1, 3.036)
    >>> int(ms.pairs[128]), round(ms.at(0.5) / 1e8, 3)      # half a base pitch later, two pairs
    (2, 5.244)
    """

    phase: np.ndarray
    stiffness: np.ndarray
    position: np.ndarray
    pairs: np.ndarray
    contact_ratio: float
    mean: float
    maximum: float
    minimum: float
    single_pair: SinglePairStiffness
    gear1: Gear
    gear2: Gear
    internal: bool
    period_angle1: float
    base_pitch: float
    line_of_action: LineOfAction

    def at(self, phase):
        """Mesh stiffness at arbitrary phases, by periodic linear interpolation.

        Parameters
        ----------
        phase : float or ndarray
            Mesh phase (any real; taken modulo 1), same convention as
            :attr:`phase`.

        Returns
        -------
        float or ndarray
            Stiffness, N/m, shaped like ``phase``.
        """
        p = np.mod(np.asarray(phase, dtype=float), 1.0)
        xp = np.append(self.phase, 1.0)
        fp = np.append(self.stiffness, self.stiffness[0])
        out = np.interp(p, xp, fp)
        return float(out) if out.ndim == 0 else out


def mesh_stiffness(gear1: Gear, gear2: Gear, *, internal: bool | None = None,
                   samples: int = 256, quadrature_nodes: int = 48,
                   path_points: int = 201) -> MeshStiffness:
    """Time-varying mesh stiffness of a spur pair by the potential energy method.

    One pair's stiffness is the series combination of the Hertzian contact
    stiffness and, for each tooth, the bending, shear, axial-compression
    and fillet-foundation stiffnesses (paper Eqs. 12-20; Tian 2004; Sainsot
    et al. 2004; internal teeth after Chen & Shao 2013; see
    :func:`tooth_compliance` and :func:`hertz_stiffness`).  The mesh
    stiffness at a phase is the sum over the pairs whose contact point lies
    on the active path ``[start, end)`` of the line of action; pairs are one
    base pitch apart, so 1 or 2 pairs are in contact for
    ``1 < contact_ratio < 2``.  Loaded face width: the smaller of the two.

    Phase convention: phase 0 is the instant at which some tooth pair's
    contact point is at the pitch point; the phase increases as gear 1
    rotates forward in mesh (contact moving from the start of active profile
    towards its end); one period is one base pitch of travel, i.e. ``2 pi/z1``
    of gear 1's rotation.

    Parameters
    ----------
    gear1 : Gear
        External gear (pinion, planet or sun).
    gear2 : Gear
        Mating gear, external or internal (ring).
    internal : bool, optional
        Whether the mesh is internal; None infers it from ``gear2.internal``,
        an explicit value must agree with it.
    samples : int
        Number of phase samples over one mesh period, >= 8.
    quadrature_nodes : int
        Gauss-Legendre nodes of each tooth integral, >= 4 (48 converges to
        better than 1e-9 relative).
    path_points : int
        Points of :attr:`MeshStiffness.single_pair` along the path, >= 2.

    Returns
    -------
    MeshStiffness
        Stiffness over one period with its phase and position axes, N/m.

    Raises
    ------
    ConfigError
        The gears do not form a valid mesh (see
        :func:`~planetvib.sim._geometry.check_mesh`), or an argument is out of
        range.

    Examples
    --------
    The sun-planet mesh of the paper's compound set, in 1e8 N/m:

    >>> from planetvib.sim import Gear, mesh_stiffness
    >>> sun = Gear(teeth=30, module=2.5e-3, face_width=20e-3)
    >>> planet = Gear(teeth=27, module=2.5e-3, face_width=20e-3, rim_radius=21.585e-3)
    >>> ms = mesh_stiffness(sun, planet)
    >>> round(ms.mean / 1e8, 3), round(ms.minimum / 1e8, 3), round(ms.maximum / 1e8, 3)
    (4.393, 2.98, 5.244)
    >>> round(ms.contact_ratio, 3), sorted(set(ms.pairs.tolist()))
    (1.642, [1, 2])
    """
    if internal is not None and bool(internal) != bool(getattr(gear2, "internal", False)):
        raise ConfigError("internal", internal,
                          f"{bool(getattr(gear2, 'internal', False))} (what gear2.internal says)",
                          "leave internal=None to infer it from gear2")
    if not isinstance(samples, numbers.Integral) or isinstance(samples, bool) or samples < 8:
        raise ConfigError("samples", samples, "an integer >= 8")
    if not isinstance(path_points, numbers.Integral) or isinstance(path_points, bool) or path_points < 2:
        raise ConfigError("path_points", path_points, "an integer >= 2")
    n = _check_nodes(quadrature_nodes)
    loa = _check_mesh(gear1, gear2, None, stacklevel=3)
    is_internal = loa.internal
    w = min(gear1.face_width, gear2.face_width)
    kh = hertz_stiffness(gear1, gear2, w)
    pb = loa.base_pitch

    found = []
    for g in (gear1, gear2):
        hfi, theta_f, msg = _foundation_params(g)
        if msg:
            warnings.warn(msg, UserWarning, stacklevel=2)
        found.append((hfi, theta_f))

    def components(s):
        c1 = _tooth_compliance(gear1, s, w, n, *found[0])
        c2 = _tooth_compliance(gear2, np.asarray(loa.roll_distance2(s)), w, n, *found[1])
        return c1, c2

    # One pair along its whole path.
    s_path = np.linspace(loa.start, loa.end, int(path_points))
    c1, c2 = components(s_path)
    total_c = (1.0 / kh + c1["bending"] + c1["shear"] + c1["axial"] + c1["fillet"]
               + c2["bending"] + c2["shear"] + c2["axial"] + c2["fillet"])
    single = SinglePairStiffness(
        position=s_path - loa.pitch,
        hertz=np.full_like(s_path, kh),
        bending1=1.0 / c1["bending"], shear1=1.0 / c1["shear"],
        axial1=1.0 / c1["axial"], fillet1=1.0 / c1["fillet"],
        bending2=1.0 / c2["bending"], shear2=1.0 / c2["shear"],
        axial2=1.0 / c2["axial"], fillet2=1.0 / c2["fillet"],
        total=1.0 / total_c,
    )

    # All pairs over one period: pair k sits at s_P + (phase + k) p_b.
    phase = np.arange(int(samples)) / int(samples)
    k_lo = math.floor((loa.start - loa.pitch) / pb) - 1
    k_hi = math.ceil((loa.end - loa.pitch) / pb) + 1
    ks = np.arange(k_lo, k_hi + 1)
    s_all = loa.pitch + (phase[:, None] + ks[None, :]) * pb
    # Half-open path so that a pair at the exact hand-over instant counts once.
    active = (s_all >= loa.start) & (s_all < loa.end)
    sa = s_all[active]
    a1, a2 = components(sa)
    k_pair = 1.0 / (1.0 / kh + a1["bending"] + a1["shear"] + a1["axial"] + a1["fillet"]
                    + a2["bending"] + a2["shear"] + a2["axial"] + a2["fillet"])
    grid = np.zeros_like(s_all)
    grid[active] = k_pair
    stiffness = grid.sum(axis=1)
    pairs = active.sum(axis=1)
    wrapped = np.where(phase < 0.5, phase, phase - 1.0)
    return MeshStiffness(
        phase=phase, stiffness=stiffness, position=wrapped * pb, pairs=pairs,
        contact_ratio=loa.contact_ratio, mean=float(stiffness.mean()),
        maximum=float(stiffness.max()), minimum=float(stiffness.min()),
        single_pair=single, gear1=gear1, gear2=gear2, internal=is_internal,
        period_angle1=2.0 * math.pi / gear1.teeth, base_pitch=pb, line_of_action=loa,
    )
