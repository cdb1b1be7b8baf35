"""Rolling-element bearings of the planar gear model.

The planets turn on cylindrical roller bearings (CRB) on the carrier pins and
the sun on an angular contact ball bearing (ACB) to ground (paper Table 1;
docs/design.md, "3.8 Bearings").  A bearing is a :class:`RollingBearing`:
its rolling elements, the radial clearance, one load-deflection constant per
element and a viscous damping.  The constructors :func:`roller_bearing` and
:func:`ball_bearing` compute that constant from the geometry; the functions
below give the force, its Jacobian, the static deflection under a load and the
cage-averaged stiffness for the modal analysis and the step-size choice, and
the kinematic frequencies for the feature stage.  The integrator's numba
twin is :func:`planetvib.sim._kernels.rolling_force` (tested through
:func:`planetvib.sim._kernels.bearing_force_kernel`, which takes
:meth:`RollingBearing.kernel_arguments`).

Conventions
-----------
* ``(ex, ey)`` is the displacement of the inner ring centre relative to the
  outer ring centre, m, and ``(vx, vy)`` its rate, m/s, in any planar frame;
  the cage angle (rad) is the angle of rolling element 0 from that frame's x
  axis, and element ``j`` sits at ``phi_j = cage_angle + 2 pi j / Z``.
* Forces are the force **on the inner ring**, N; the outer ring receives the
  opposite.  They are restoring: a deflection along +x gives a force along -x.
* ``clearance`` is the gap c between an element and its raceways, along the
  contact normal, with the rings concentric: element ``j`` carries load only
  when ``(ex cos phi_j + ey sin phi_j) cos(alpha) > c``.  For a roller bearing
  (alpha = 0) c is the radial play per side, and the total play of the inner
  ring from one extreme to the other (ISO 5753 "radial internal clearance",
  Harris's diametral clearance P_d) is ``2 c``; for a ball bearing the inner
  ring moves freely inside a circle of radius ``c / cos(alpha)``.
* ``stiffness_matrix`` is ``K = -dF/de`` (positive semi-definite), so that
  ``F(e + de) ~= F(e) - K de``.

Paper Table 1 and what it leaves out (assumptions)
-------------------------------------------------
* "Radial clearance" 50 um (long planets) and 32.5 um (short planets) is
  taken as the per-element gap ``c`` above, the form in which lumped
  bearing models of the kind the paper cites (Liu et al., its refs [13]-[17])
  write their radial clearance, ``delta_j = x cos phi_j + y sin phi_j - c_r``;
  it is also the larger, more nonlinear reading.  If the figures were ISO
  radial internal clearance (total play), pass half of them.
* The planet CRB: the roller length is not given.  2.6 mm rollers on a 38 mm
  pin (inner raceway diameter ``d_m - D`` = 37.97 mm) are needle rollers, long
  against their diameter; we take ``roller_length = 15 mm`` (about 5.8 D).
  K_n scales with ``l**(8/9)``.  Note also that 50 rollers of 2.6 mm do not
  fit on one 40.57 mm pitch circle (the centre distance of neighbours,
  ``d_m sin(pi/Z)`` = 2.547 mm, is below D; at most 48 fit), so the bearing
  is presumably two rows of 25; the model takes the table's 50 rollers at
  face value, which sets the varying-compliance frequency to 50 x cage.
* The sun ACB: the contact angle is not given.  The pitch diameter,
  170 mm, is the mean diameter of a 150 x 190 mm thin-section bearing (e.g.
  the 718 series of angular contact bearings, offered with 15 and 25 deg
  contact angles); we take 25 deg.  The radial stiffness of the planar model
  scales with about cos(alpha)**2.5.  The clearance is not given either; an ACB
  is mounted without play, so ``clearance = 0``.
* The sun ACB's outer groove radius, 6.238 mm, is smaller than the ball
  radius, 6.5 mm: the ball could not enter the groove.  Swapping the two radii
  does not help (6.238 mm is below 6.5 mm for either raceway).  We read the
  table's offset from the ball radius, 6.5 - 6.238 = 0.262 mm, as the groove
  clearance with its sign lost, i.e. ``outer_groove_radius = 6.762 mm``,
  conformity ``f_o = r_o / D = 0.520``, which is also the typical outer
  conformity of ball bearings (near 0.52; Harris & Kotzalas 2007, geometry
  chapter).
  :func:`ball_bearing` refuses a groove radius that is not larger than the
  ball radius.  The inner groove radius, 6.612 mm (f_i = 0.5086), is kept.

References
----------
Harris, T. A. & Kotzalas, M. N. (2007). *Essential Concepts of Bearing
Technology* (Rolling Bearing Analysis, 5th ed., vol. 1). CRC Press; cited
below by chapter subject: the geometry chapter (conformity, curvature sums),
the contact stress and deformation chapter (Hertz point contact, Palmgren's
line-contact formula), the internal load distribution chapter (J_r(eps)) and
the kinematics chapter (cage speed).
Johnson, K. L. (1985). *Contact Mechanics*. Cambridge University Press,
sec. 4.2 (Hertz contact of non-conforming bodies).
Hamrock, B. J. & Brewe, D. (1983). Simplified solution for stresses and
deformations. *J. Lubr. Technol.* 105(2), 171-177 (curve fits, used only to
check the exact solution in the tests).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from scipy.optimize import brentq
from scipy.special import ellipe, ellipkm1

from planetvib.errors import ConfigError, PlanetvibError
from planetvib.sim._kernels import BearingArgs

__all__ = [
    "RollingBearing",
    "roller_bearing",
    "ball_bearing",
    "cage_speed",
    "BallPassFrequencies",
    "ball_pass_frequencies",
    "bearing_force",
    "stiffness_matrix",
    "static_deflection",
    "mean_radial_stiffness",
    "LINE_CONTACT_EXPONENT",
    "POINT_CONTACT_EXPONENT",
]

#: Load-deflection exponent of a line (roller) contact, Q ~ delta**(10/9)
#: (Palmgren; Harris & Kotzalas 2007, contact deformation chapter).
LINE_CONTACT_EXPONENT = 10.0 / 9.0
#: Load-deflection exponent of a Hertzian point (ball) contact, Q ~ delta**1.5.
POINT_CONTACT_EXPONENT = 1.5

_KINDS = ("roller", "ball")

# Palmgren's line-contact formula delta = 3.84e-5 Q**0.9 / l**0.8 (mm, N),
# per raceway contact, for bearing steel (Harris & Kotzalas 2007, contact
# deformation chapter).
_PALMGREN_COEFF_MM = 3.84e-5
# The steel Palmgren's constant is for; the constructor defaults.  Other
# materials scale K_n with E' = E/(1 - nu**2): by dimensional analysis the
# formula is delta = C (Q / (E' l))**0.9 * l**0.1, so K_n ~ E'.
_STEEL_E = 2.06e11
_STEEL_NU = 0.3


def _reduced_modulus(youngs_modulus: float, poisson: float) -> float:
    return youngs_modulus / (1.0 - poisson**2)


# --------------------------------------------------------------------------
# validation helpers
# --------------------------------------------------------------------------

def _finite_real(field, value):
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ConfigError(field, value, "a real number")
    value = float(value)
    if not math.isfinite(value):
        raise ConfigError(field, value, "a finite number")
    return value


def _positive(field, value, unit, hint=None):
    value = _finite_real(field, value)
    if value <= 0.0:
        raise ConfigError(field, value, f"a finite number > 0 {unit}".rstrip(), hint)
    return value


def _non_negative(field, value, unit, hint=None):
    value = _finite_real(field, value)
    if value < 0.0:
        raise ConfigError(field, value, f"a finite number >= 0 {unit}".rstrip(), hint)
    return value


def _count(field, value, minimum, hint=None):
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise ConfigError(field, value, f"an integer >= {minimum}", hint)
    value = int(value)
    if value < minimum:
        raise ConfigError(field, value, f"an integer >= {minimum}", hint)
    return value


_ELEMENTS_HINT = ("a planar bearing needs at least three rolling elements to carry a "
                  "load in every direction")


_CLEARANCE_HINT = "the radial gap per element in metres, e.g. 50 um is 5e-5"


def _contact_angle(value):
    alpha = _finite_real("contact_angle", value)
    if not 0.0 <= alpha < 0.5 * math.pi:
        raise ConfigError("contact_angle", alpha, "an angle in [0, pi/2) rad",
                          "the contact angle is in radians")
    return alpha


def _material(youngs_modulus, poisson):
    """E' = E / (1 - nu**2), Pa, of rolling elements and rings of one material."""
    e = _positive("youngs_modulus", youngs_modulus, "Pa")
    nu = _finite_real("poisson", poisson)
    if not 0.0 <= nu < 0.5:
        raise ConfigError("poisson", nu, "a Poisson's ratio in [0, 0.5)")
    return _reduced_modulus(e, nu)


# --------------------------------------------------------------------------
# the bearing
# --------------------------------------------------------------------------

@dataclass(frozen=True)
class RollingBearing:
    """A rolling-element bearing of the planar model (all SI).

    Build it with :func:`roller_bearing` or :func:`ball_bearing`, which compute
    ``contact_stiffness`` from the geometry, or directly when a lumped
    load-deflection constant is known.

    Parameters
    ----------
    kind : {"roller", "ball"}
        Cylindrical roller bearing (line contact) or ball bearing (point
        contact).
    n_elements : int
        Number of rolling elements Z, >= 3.
    pitch_diameter : float
        Pitch (cage) diameter d_m, m, > 0.
    element_diameter : float
        Roller or ball diameter D, m, in (0, d_m).
    clearance : float
        Gap c per element along its contact normal with the rings concentric,
        m, in [0, element_diameter): for a roller bearing the radial play per
        side, half the ISO radial internal clearance (see the module's
        conventions).
    contact_stiffness : float
        Load-deflection constant K_n of one element with both raceway contacts
        in series, N/m**exponent: ``Q = K_n * delta**exponent``, delta the
        element's total elastic approach, m.  > 0.
    exponent : float
        Load-deflection exponent n, in [1, 2]: 10/9 for line contact, 3/2 for
        point contact (1 gives a piecewise-linear spring).
    contact_angle : float, default 0
        Contact angle alpha, rad, in [0, pi/2); 0 for a CRB.
    damping : float, default 0
        Viscous damping of the bearing, N*s/m, >= 0 (paper Table 1: 500).
    roller_length : float or None, default None
        Effective roller length l of a roller bearing, m, > 0, or None when
        unknown; must be None for a ball bearing.

    Raises
    ------
    ConfigError
        A field is out of its range; the message names it.

    Examples
    --------
    A lumped roller bearing (12 rollers, K_n = 1e9 N/m**(10/9), 10 µm
    clearance) under a radial load of 1 kN: the inner ring crosses the
    clearance, then the rollers deflect.

    >>> from planetvib.sim import RollingBearing
    >>> from planetvib.sim._bearings import static_deflection
    >>> rb = RollingBearing(kind="roller", n_elements=12, pitch_diameter=0.05, element_diameter=0.008,
    ...                     clearance=10e-6, contact_stiffness=1e9, exponent=10 / 9)
    >>> ex, ey = static_deflection(rb, 1000.0, 0.0)
    >>> print(f"{ex * 1e6:.3f} µm along the load, {abs(ey) * 1e6:.3f} µm across it")
    12.665 µm along the load, 0.000 µm across it
    """

    kind: str
    n_elements: int
    pitch_diameter: float
    element_diameter: float
    clearance: float
    contact_stiffness: float
    exponent: float
    contact_angle: float = 0.0
    damping: float = 0.0
    roller_length: float | None = None

    def __post_init__(self):
        if self.kind not in _KINDS:
            raise ConfigError("kind", self.kind, 'one of "roller", "ball"')
        z = _count("n_elements", self.n_elements, 3, _ELEMENTS_HINT)
        dm = _positive("pitch_diameter", self.pitch_diameter, "m")
        d = _positive("element_diameter", self.element_diameter, "m")
        if d >= dm:
            raise ConfigError("element_diameter", d, f"a diameter < pitch_diameter = {dm!r} m")
        c = _non_negative("clearance", self.clearance, "m", _CLEARANCE_HINT)
        if c >= d:
            raise ConfigError("clearance", c, f"a gap < element_diameter = {d!r} m",
                              _CLEARANCE_HINT)
        kn = _positive("contact_stiffness", self.contact_stiffness, "N/m**exponent")
        n = _finite_real("exponent", self.exponent)
        if not 1.0 <= n <= 2.0:
            raise ConfigError("exponent", n, "a number in [1, 2] (10/9 line, 3/2 point contact)")
        alpha = _contact_angle(self.contact_angle)
        damping = _non_negative("damping", self.damping, "N*s/m")
        length = self.roller_length
        if self.kind == "ball":
            if length is not None:
                raise ConfigError("roller_length", length, "None for a ball bearing")
        elif length is not None:
            length = _positive("roller_length", length, "m")
        for name, value in (("n_elements", z), ("pitch_diameter", dm),
                            ("element_diameter", d), ("clearance", c),
                            ("contact_stiffness", kn), ("exponent", n),
                            ("contact_angle", alpha), ("damping", damping),
                            ("roller_length", length)):
            object.__setattr__(self, name, value)

    @property
    def diameter_ratio(self) -> float:
        """gamma = D cos(alpha) / d_m, dimensionless (Harris & Kotzalas 2007, geometry)."""
        return self.element_diameter * math.cos(self.contact_angle) / self.pitch_diameter

    def kernel_arguments(self) -> BearingArgs:
        """The bearing as ``bearing_force_kernel`` takes it.

        Returns
        -------
        planetvib.sim._kernels.BearingArgs
            Named fields ``n_elements``, ``clearance`` (m), ``kn`` (the
            contact stiffness), ``exponent``, ``cos_alpha`` (cos of the
            contact angle), ``damping`` (N s/m), and ``cos_off``, ``sin_off``:
            float64 arrays of shape (n_elements,) holding cos(2 pi j/Z),
            sin(2 pi j/Z).  Call
            ``bearing_force_kernel(ex, ey, vx, vy, cage_angle, args)``.
        """
        offsets = 2.0 * np.pi * np.arange(self.n_elements) / self.n_elements
        return BearingArgs(n_elements=self.n_elements, clearance=self.clearance, kn=self.contact_stiffness,
                           exponent=self.exponent, cos_alpha=math.cos(self.contact_angle), damping=self.damping,
                           cos_off=np.ascontiguousarray(np.cos(offsets)),
                           sin_off=np.ascontiguousarray(np.sin(offsets)))


# --------------------------------------------------------------------------
# constructors: K_n from the geometry
# --------------------------------------------------------------------------

def _series(k_inner: float, k_outer: float, exponent: float) -> float:
    # The two contacts carry the same load Q, so their approaches add:
    # delta = (Q/K_i)**(1/n) + (Q/K_o)**(1/n).
    inv = 1.0 / exponent
    return ((1.0 / k_inner) ** inv + (1.0 / k_outer) ** inv) ** (-exponent)


def _palmgren_contact_stiffness(length: float, reduced_modulus: float) -> float:
    """K of one roller-raceway line contact, N/m**(10/9), from Palmgren's formula."""
    length_mm = length * 1e3
    # delta_mm = C Q**0.9 / l_mm**0.8  ->  Q = (delta_mm l_mm**0.8 / C)**(10/9),
    # and delta_mm = 1e3 delta_m.
    k_mm = (length_mm**0.8 / _PALMGREN_COEFF_MM) ** (1.0 / 0.9)
    k_si = k_mm * 1e3 ** (1.0 / 0.9)
    return k_si * reduced_modulus / _reduced_modulus(_STEEL_E, _STEEL_NU)


def roller_bearing(*, n_rollers: int, pitch_diameter: float, roller_diameter: float,
                   roller_length: float, clearance: float, damping: float,
                   youngs_modulus: float = 2.06e11, poisson: float = 0.3) -> RollingBearing:
    """A cylindrical roller bearing with its load-deflection constant from Palmgren.

    Parameters
    ----------
    n_rollers : int
        Number of rollers Z, >= 3.
    pitch_diameter : float
        Pitch diameter d_m, m, > roller_diameter.
    roller_diameter : float
        Roller diameter D, m, > 0.
    roller_length : float
        Effective (straight) roller length l, m, > 0.
    clearance : float
        Radial gap per roller with the rings concentric, m, in [0, D)
        (half the ISO radial internal clearance; see the module notes).
    damping : float
        Viscous damping, N*s/m, >= 0.
    youngs_modulus : float, default 2.06e11
        Young's modulus of rollers and rings, Pa, > 0.
    poisson : float, default 0.3
        Poisson's ratio, in [0, 0.5).

    Returns
    -------
    RollingBearing
        ``kind="roller"``, ``exponent=10/9``, ``contact_angle=0``.

    Examples
    --------
    The long planets' bearing of the paper (Table 1: 50 rollers of 2.6 mm on
    a 40.57 mm pitch circle, 50 µm clearance), its contact constant and its
    mean radial stiffness at 1 kN:

    >>> from planetvib.sim import roller_bearing
    >>> from planetvib.sim._bearings import mean_radial_stiffness
    >>> crb = roller_bearing(n_rollers=50, pitch_diameter=40.57e-3, roller_diameter=2.6e-3,
    ...                      roller_length=15e-3, clearance=50e-6, damping=500.0)
    >>> round(crb.contact_stiffness / 1e8, 3), round(crb.exponent, 4)
    (8.924, 1.1111)
    >>> round(float(mean_radial_stiffness(crb, 1000.0)) / 1e8, 3)   # 1e8 N/m
    9.047

    Notes
    -----
    Each roller-raceway contact follows Palmgren's empirical line-contact
    formula ``delta = 3.84e-5 Q**0.9 / l**0.8`` (delta in mm, Q in N, l in mm;
    Harris & Kotzalas 2007, contact deformation chapter), so that one contact
    has
    ``K = (l**0.8 / 3.84e-5)**(10/9)`` N/mm**(10/9), independent of the roller
    diameter.  The inner and outer contacts carry the same load and are in
    series, ``K_n = [K_i**(-1/n) + K_o**(-1/n)]**(-n)`` = ``K / 2**(10/9)``.
    Palmgren's constant is for bearing steel (E = 2.06e11 Pa, nu = 0.3, the
    defaults); for another material K_n is scaled by E'/E'_steel with
    ``E' = E / (1 - nu**2)``, which dimensional analysis of the formula gives
    (``delta = C (Q/(E' l))**0.9 l**0.1``).  This is exact for the defaults and
    an extrapolation otherwise.
    """
    z = _count("n_rollers", n_rollers, 3, _ELEMENTS_HINT)
    dm = _positive("pitch_diameter", pitch_diameter, "m")
    d = _positive("roller_diameter", roller_diameter, "m")
    if d >= dm:
        raise ConfigError("roller_diameter", d, f"a diameter < pitch_diameter = {dm!r} m")
    length = _positive("roller_length", roller_length, "m",
                       "the effective roller length in metres, e.g. 15 mm is 0.015")
    c = _non_negative("clearance", clearance, "m", _CLEARANCE_HINT)
    k_contact = _palmgren_contact_stiffness(length, _material(youngs_modulus, poisson))
    kn = _series(k_contact, k_contact, LINE_CONTACT_EXPONENT)
    return RollingBearing(kind="roller", n_elements=z, pitch_diameter=dm, element_diameter=d,
                          clearance=c, contact_stiffness=kn, exponent=LINE_CONTACT_EXPONENT,
                          contact_angle=0.0, damping=damping, roller_length=length)


def _curvature_difference(t: float) -> float:
    """Harris's F(rho) as a function of t = ln(kappa), kappa = a/b >= 1."""
    m = -math.expm1(-2.0 * t)          # elliptic parameter 1 - 1/kappa**2
    if m < 1e-4:
        # Series of the closed form below, which cancels badly as m -> 0.
        return 0.375 * m * (1.0 + 0.5 * m)
    p = math.exp(-2.0 * t)             # 1 - m, kept apart for conformal contacts
    k_int = ellipkm1(p)
    e_int = ellipe(m)
    return ((2.0 - m) * e_int - 2.0 * p * k_int) / (m * e_int)


def _hertz_ellipse(f_rho: float) -> tuple[float, float, float]:
    """Exact Hertz ellipticity kappa = a/b and the integrals (F, E) for F(rho).

    Solves Harris's ``F(rho) = [(kappa**2 + 1) E - 2 F] / [(kappa**2 - 1) E]``
    (Harris & Kotzalas 2007, contact deformation chapter), F and E the complete
    elliptic integrals of the first and second kind with parameter
    ``m = 1 - 1/kappa**2``.
    """
    if f_rho < 3.0e-5:
        # F(rho) ~ 3m/8 near the circular contact; a relative error O(m) in m
        # changes kappa by O(m**2).
        t = -0.5 * math.log1p(-f_rho / 0.375)
    else:
        # Root in t = ln(kappa), which keeps conformal contacts resolved.
        t = brentq(lambda x: _curvature_difference(x) - f_rho,
                   -0.5 * math.log1p(-1e-4), 30.0, xtol=1e-15, rtol=1e-15)
    m = -math.expm1(-2.0 * t)
    return math.exp(t), float(ellipkm1(math.exp(-2.0 * t))), float(ellipe(m))


def _point_contact_stiffness(rho: tuple[float, float, float, float],
                             reduced_modulus: float) -> float:
    """K of one Hertzian point contact, N/m**1.5, from its four principal curvatures.

    ``rho = (rho_I1, rho_I2, rho_II1, rho_II2)``, 1/m, convex positive: body I
    (ball) and body II (raceway), 1 = rolling plane, 2 = transverse plane.
    Harris & Kotzalas (2007), contact deformation chapter:
    ``delta = delta* [3 Q eta / (2 sum_rho)]**(2/3) sum_rho / 2`` with
    ``eta = 2/E'`` for two bodies of one material and
    ``delta* = (2 F / pi) (pi / (2 kappa**2 E))**(1/3)``.
    """
    sum_rho = sum(rho)
    f_rho = abs((rho[0] - rho[1]) + (rho[2] - rho[3])) / sum_rho
    kappa, k_int, e_int = _hertz_ellipse(f_rho)
    delta_star = 2.0 * k_int / math.pi * (math.pi / (2.0 * kappa**2 * e_int)) ** (1.0 / 3.0)
    eta = 2.0 / reduced_modulus
    compliance = delta_star * (1.5 * eta / sum_rho) ** (2.0 / 3.0) * 0.5 * sum_rho
    return compliance ** -1.5


def ball_bearing(*, n_balls: int, pitch_diameter: float, ball_diameter: float,
                 inner_groove_radius: float, outer_groove_radius: float,
                 contact_angle: float, clearance: float, damping: float,
                 youngs_modulus: float = 2.06e11, poisson: float = 0.3) -> RollingBearing:
    """A ball bearing with its load-deflection constant from Hertz point contact.

    Parameters
    ----------
    n_balls : int
        Number of balls Z, >= 3.
    pitch_diameter : float
        Pitch diameter d_m, m, > ball_diameter.
    ball_diameter : float
        Ball diameter D, m, > 0.
    inner_groove_radius, outer_groove_radius : float
        Cross-section radii r_i, r_o of the raceway grooves, m, > D/2
        (conformity f = r/D > 0.5).
    contact_angle : float
        Contact angle alpha, rad, in [0, pi/2) (0 for a deep-groove bearing).
    clearance : float
        Gap per ball along its contact normal with the rings concentric, m, in
        [0, D); the inner ring moves freely within a radius
        ``clearance / cos(contact_angle)``.
    damping : float
        Viscous damping, N*s/m, >= 0.
    youngs_modulus : float, default 2.06e11
        Young's modulus of balls and rings, Pa, > 0.
    poisson : float, default 0.3
        Poisson's ratio, in [0, 0.5).

    Returns
    -------
    RollingBearing
        ``kind="ball"``, ``exponent=3/2``.

    Raises
    ------
    ConfigError
        A groove radius is not larger than the ball radius (the paper's
        6.238 mm outer groove for a 13 mm ball, for one; see the module notes
        for the value planetvib uses instead), or another argument is out of
        range.

    Examples
    --------
    The sun's angular-contact bearing of the paper (Table 1: 20 balls of
    13 mm, 25 deg), with the outer groove read as 6.762 mm:

    >>> import math
    >>> from planetvib.sim import ball_bearing
    >>> acb = ball_bearing(n_balls=20, pitch_diameter=170.034e-3, ball_diameter=13e-3,
    ...                    inner_groove_radius=6.612e-3, outer_groove_radius=6.762e-3,
    ...                    contact_angle=math.radians(25.0), clearance=0.0, damping=500.0)
    >>> acb.kind, acb.exponent, round(acb.contact_stiffness / 1e9, 3)
    ('ball', 1.5, 13.639)

    The 6.238 mm the paper prints is tighter than the ball:

    >>> ball_bearing(n_balls=20, pitch_diameter=170.034e-3, ball_diameter=13e-3,
    ...              inner_groove_radius=6.612e-3, outer_groove_radius=6.238e-3,
    ...              contact_angle=math.radians(25.0), clearance=0.0, damping=500.0)
    Traceback (most recent call last):
    ...
    planetvib.errors.ConfigError: outer_groove_radius: got 0.006238, expected a groove radius > ball radius ...

    Notes
    -----
    Curvatures (Harris & Kotzalas 2007, geometry chapter),
    ``gamma = D cos(alpha)/d_m``:
    ball ``2/D`` in both planes; inner raceway ``2 gamma/(D (1 - gamma))``
    (rolling plane) and ``-1/r_i`` (groove); outer raceway
    ``-2 gamma/(D (1 + gamma))`` and ``-1/r_o``.  Each contact uses the exact
    Hertz solution: the ellipticity from the curvature difference F(rho) by a
    root solve with the complete elliptic integrals
    (``scipy.special.ellipkm1``/``ellipe``), and the approach
    ``delta = delta* [3 Q eta/(2 sum_rho)]**(2/3) sum_rho/2`` (Harris &
    Kotzalas 2007, contact deformation chapter).  The inner and outer contacts
    are in series.

    In the planar model the contact angle enters only through the radial
    projection: a ball's normal approach is its radial approach times
    cos(alpha) and its radial force is its normal load times cos(alpha).  The
    bearing has no axial degree of freedom; the axial force a radially loaded
    ACB produces and the change of contact angle under load are not modelled,
    nor is an axial preload (a preload ``delta_a`` would add ``delta_a
    sin(alpha)`` to every ball's approach, which the kernel would take as a
    negative clearance).  With zero clearance and no preload the bearing has
    zero stiffness at zero load (Q ~ delta**1.5): linearise it at its static
    load with :func:`mean_radial_stiffness`, never at zero deflection.
    """
    z = _count("n_balls", n_balls, 3, _ELEMENTS_HINT)
    dm = _positive("pitch_diameter", pitch_diameter, "m")
    d = _positive("ball_diameter", ball_diameter, "m")
    if d >= dm:
        raise ConfigError("ball_diameter", d, f"a diameter < pitch_diameter = {dm!r} m")
    grooves = {}
    for name, value in (("inner_groove_radius", inner_groove_radius),
                        ("outer_groove_radius", outer_groove_radius)):
        r = _positive(name, value, "m")
        if r <= 0.5 * d:
            raise ConfigError(
                name, r, f"a groove radius > ball radius D/2 = {0.5 * d!r} m",
                "a groove tighter than the ball cannot hold it; typical conformities "
                "r/D are 0.515-0.53 (the paper's 6.238 mm outer groove for a 13 mm "
                "ball is read as 6.762 mm, r/D = 0.52)")
        grooves[name] = r
    alpha = _contact_angle(contact_angle)
    c = _non_negative("clearance", clearance, "m", _CLEARANCE_HINT)
    e_red = _material(youngs_modulus, poisson)
    gamma = d * math.cos(alpha) / dm
    ball = 2.0 / d
    k_inner = _point_contact_stiffness(
        (ball, ball, 2.0 * gamma / (d * (1.0 - gamma)), -1.0 / grooves["inner_groove_radius"]),
        e_red)
    k_outer = _point_contact_stiffness(
        (ball, ball, -2.0 * gamma / (d * (1.0 + gamma)), -1.0 / grooves["outer_groove_radius"]),
        e_red)
    kn = _series(k_inner, k_outer, POINT_CONTACT_EXPONENT)
    return RollingBearing(kind="ball", n_elements=z, pitch_diameter=dm, element_diameter=d,
                          clearance=c, contact_stiffness=kn, exponent=POINT_CONTACT_EXPONENT,
                          contact_angle=alpha, damping=damping, roller_length=None)


# --------------------------------------------------------------------------
# kinematics
# --------------------------------------------------------------------------

def cage_speed(bearing: RollingBearing, *, inner_speed: float, outer_speed: float) -> float:
    """Angular speed of the cage for rolling without slip.

    Parameters
    ----------
    bearing : RollingBearing
    inner_speed, outer_speed : float
        Signed angular speeds of the inner and outer ring about the bearing
        axis, rad/s, in one frame (for a planet bearing in the carrier frame:
        the pin's 0 and the planet's speed relative to the carrier).

    Returns
    -------
    float
        Cage speed, rad/s, in the same frame:
        ``0.5 [w_i (1 - gamma) + w_o (1 + gamma)]``, ``gamma = D cos(alpha)/d_m``
        (Harris & Kotzalas 2007, kinematics chapter).
    """
    wi = _finite_real("inner_speed", inner_speed)
    wo = _finite_real("outer_speed", outer_speed)
    gamma = bearing.diameter_ratio
    return 0.5 * (wi * (1.0 - gamma) + wo * (1.0 + gamma))


class BallPassFrequencies(NamedTuple):
    """Ball-pass frequencies of a bearing, rad/s (>= 0)."""

    outer: float
    """Rate at which elements pass a point of the outer race, Z |w_c - w_o|."""
    inner: float
    """Rate at which elements pass a point of the inner race, Z |w_i - w_c|."""


def ball_pass_frequencies(bearing: RollingBearing, *, inner_speed: float,
                          outer_speed: float) -> BallPassFrequencies:
    """Outer- and inner-race ball-pass frequencies (BPFO, BPFI).

    Parameters
    ----------
    bearing : RollingBearing
    inner_speed, outer_speed : float
        Signed angular speeds of the rings, rad/s, in one frame (see
        :func:`cage_speed`).

    Returns
    -------
    BallPassFrequencies
        ``(outer, inner)``, rad/s: ``Z |w_c - w_o|`` and ``Z |w_i - w_c|``
        with the cage speed w_c of :func:`cage_speed` (Harris & Kotzalas 2007,
        kinematics chapter).  Their sum is ``Z |w_i - w_o|``.  Divide by 2 pi for Hz.
    """
    wc = cage_speed(bearing, inner_speed=inner_speed, outer_speed=outer_speed)
    z = bearing.n_elements
    return BallPassFrequencies(outer=z * abs(wc - float(outer_speed)),
                               inner=z * abs(float(inner_speed) - wc))


# --------------------------------------------------------------------------
# force, stiffness, static load
# --------------------------------------------------------------------------

def _element_approach(bearing: RollingBearing, ex, ey, cage_angle):
    """cos(phi_j), sin(phi_j) and the approach beyond the clearance, m (< 0: no contact).

    Arrays of shape ``broadcast(ex, ey, cage_angle).shape + (Z,)``.
    """
    z = bearing.n_elements
    phi = np.asarray(cage_angle, dtype=float)[..., None] + 2.0 * np.pi * np.arange(z) / z
    cos_phi, sin_phi = np.cos(phi), np.sin(phi)
    projection = (np.asarray(ex, dtype=float)[..., None] * cos_phi
                  + np.asarray(ey, dtype=float)[..., None] * sin_phi)
    return cos_phi, sin_phi, projection * math.cos(bearing.contact_angle) - bearing.clearance


def bearing_force(bearing: RollingBearing, ex, ey, cage_angle, *, vx=0.0, vy=0.0):
    """Force of the bearing on its inner ring: the slow, readable reference.

    Parameters
    ----------
    bearing : RollingBearing
    ex, ey : float or array_like
        Deflection of the inner ring centre relative to the outer ring
        centre, m (any real values; broadcast together with ``cage_angle``).
    cage_angle : float or array_like
        Angle of element 0 from the frame's x axis, rad.
    vx, vy : float or array_like, default 0
        Relative velocity of the inner ring, m/s, for the damping force.

    Returns
    -------
    fx, fy : float or ndarray
        Force on the inner ring, N, shape of the broadcast inputs:
        ``F = -sum_j K_n delta_j**n cos(alpha) (cos phi_j, sin phi_j)
        - damping (vx, vy)``, with ``phi_j = cage_angle + 2 pi j/Z`` and
        ``delta_j = max((ex cos phi_j + ey sin phi_j) cos(alpha) - c, 0)``
        (Harris & Kotzalas 2007, load distribution chapter, for the element
        approach).  Restoring: a deflection along +x pushes the inner ring
        along -x.  The damping is viscous and acts always, in or out of
        contact (the oil in the gap damps the free flight too, and a damping
        that switched on with contact would make the force jump there).

    Notes
    -----
    The integrator's twin is ``bearing_force_kernel``; both must agree to
    rounding.
    """
    ex, ey, cage, vx, vy = np.broadcast_arrays(*(np.asarray(v, dtype=float)
                                                 for v in (ex, ey, cage_angle, vx, vy)))
    cos_phi, sin_phi, approach = _element_approach(bearing, ex, ey, cage)
    cos_a = math.cos(bearing.contact_angle)
    load = bearing.contact_stiffness * np.where(approach > 0.0, approach, 0.0) ** bearing.exponent
    fx = -cos_a * np.sum(load * cos_phi, axis=-1) - bearing.damping * vx
    fy = -cos_a * np.sum(load * sin_phi, axis=-1) - bearing.damping * vy
    if fx.ndim == 0:
        return float(fx), float(fy)
    return fx, fy


def stiffness_matrix(bearing: RollingBearing, ex: float, ey: float,
                     cage_angle: float) -> np.ndarray:
    """Tangent stiffness of the bearing, the analytic Jacobian ``K = -dF/de``.

    Parameters
    ----------
    bearing : RollingBearing
    ex, ey : float
        Deflection of the inner ring relative to the outer ring, m.
    cage_angle : float
        Angle of element 0, rad.

    Returns
    -------
    ndarray, shape (2, 2), N/m
        ``K = sum_j n K_n delta_j**(n-1) cos(alpha)**2 u_j u_j^T`` over the
        loaded elements, ``u_j = (cos phi_j, sin phi_j)``; symmetric, positive
        semi-definite.  Zero inside the clearance circle, and zero at zero
        deflection for a bearing without clearance when n > 1 (point and line
        contact have no stiffness at zero load): linearise at the static load
        (:func:`static_deflection`, :func:`mean_radial_stiffness`).
    """
    cos_phi, sin_phi, approach = _element_approach(bearing, float(ex), float(ey),
                                                   float(cage_angle))
    loaded = approach > 0.0
    n = bearing.exponent
    k_elem = (n * bearing.contact_stiffness * math.cos(bearing.contact_angle) ** 2
              * approach[loaded] ** (n - 1.0))
    u = np.stack([cos_phi[loaded], sin_phi[loaded]])
    return (u * k_elem) @ u.T


def _potential(bearing: RollingBearing, e: np.ndarray, cage_angle: float) -> float:
    """Elastic energy of the elements, J: ``sum_j K_n delta_j**(n+1) / (n+1)``.

    ``e`` is the deflection (ex, ey), m.  Its gradient is ``-bearing_force``
    (without damping) and its Hessian ``stiffness_matrix``; being convex in
    ``e``, it makes the static problem a convex minimisation (used here and
    by the modal analysis's equilibrium search).
    """
    _, _, approach = _element_approach(bearing, e[0], e[1], cage_angle)
    n = bearing.exponent
    return float(bearing.contact_stiffness / (n + 1.0)
                 * np.sum(np.where(approach > 0.0, approach, 0.0) ** (n + 1.0)))


def _check_load(load):
    return _positive("load", load, "N",
                     "a bearing with clearance, or with point or line contact and no "
                     "preload, has zero stiffness at zero load; pass the static bearing load")


def static_deflection(bearing: RollingBearing, load: float, direction: float, *,
                      cage_angle: float = 0.0) -> np.ndarray:
    """Static deflection of the inner ring under a radial load.

    Parameters
    ----------
    bearing : RollingBearing
    load : float
        Magnitude W of the radial load applied to the inner ring, N, > 0.
    direction : float
        Direction of that load from the frame's x axis, rad.
    cage_angle : float, default 0
        Angle of element 0, rad.

    Returns
    -------
    ndarray, shape (2,), m
        ``(ex, ey)`` with ``bearing_force(bearing, ex, ey, cage_angle) =
        -W (cos direction, sin direction)`` to a relative 1e-10.  The
        deflection points along the load, beyond the clearance, with a small
        sideways component when the elements are not symmetric about the
        load.

    Raises
    ------
    ConfigError
        ``load`` is not a finite number > 0.
    PlanetvibError
        The Newton iteration did not converge (not expected: the problem is
        the minimum of a convex energy).

    Notes
    -----
    First the load balance along the load direction is solved for the
    deflection's magnitude by a bracketed root search (it is monotonic), then
    the full planar balance by Newton's method on the convex elastic energy
    with the analytic stiffness and a backtracking line search.
    """
    w = _check_load(load)
    direction = _finite_real("direction", direction)
    cage_angle = _finite_real("cage_angle", cage_angle)
    u = np.array([math.cos(direction), math.sin(direction)])
    target = w * u
    cos_a = math.cos(bearing.contact_angle)

    def along(s):
        fx, fy = bearing_force(bearing, s * u[0], s * u[1], cage_angle)
        return -(fx * u[0] + fy * u[1]) - w

    s0 = bearing.clearance / cos_a
    # One element carrying everything is a lower bound on the approach needed
    # (several share it); grow the bracket from there.
    step = (w / bearing.contact_stiffness) ** (1.0 / bearing.exponent) / cos_a
    s1 = s0 + step
    while along(s1) <= 0.0:
        step *= 2.0
        s1 = s0 + step
    s = brentq(along, s0, s1, xtol=1e-14 * s1, rtol=1e-15)
    e = s * u

    for _ in range(60):
        fx, fy = bearing_force(bearing, e[0], e[1], cage_angle)
        residual = np.array([fx, fy]) + target
        if np.hypot(*residual) <= 1e-11 * w:
            return e
        k = stiffness_matrix(bearing, e[0], e[1], cage_angle)
        try:
            de = np.linalg.solve(k, residual)
        except np.linalg.LinAlgError:
            de = np.linalg.lstsq(k, residual, rcond=None)[0]
        energy = _potential(bearing, e, cage_angle)
        phi0 = energy - target @ e
        slope = -residual @ de
        # Near the minimum the energy changes by less than its rounding, and
        # the Armijo test needs that slack to accept the Newton step.
        slack = 1e-12 * (energy + abs(target @ e))
        t = 1.0
        while t > 1e-8:
            trial = e + t * de
            if _potential(bearing, trial, cage_angle) - target @ trial \
                    <= phi0 + 1e-4 * t * slope + slack:
                break
            t *= 0.5
        e = e + t * de
    raise PlanetvibError(f"static_deflection: no convergence for load {w!r} N, "
                         f"direction {direction!r} rad, cage angle {cage_angle!r} rad")


def mean_radial_stiffness(bearing: RollingBearing, load: float, *, n_positions: int = 24) -> float:
    """Cage-averaged radial stiffness of the bearing at its static deflection.

    Parameters
    ----------
    bearing : RollingBearing
    load : float
        Radial load W on the bearing, N, > 0.
    n_positions : int, default 24
        Cage positions sampled, evenly, over one element pitch 2 pi/Z, >= 1.

    Returns
    -------
    float, N/m
        Mean over the cage positions of ``u^T K u``: the tangent stiffness
        along the load direction u (``stiffness_matrix``) at the static
        deflection under W (``static_deflection``), i.e. the slope of the
        load-deflection curve dW/d(delta_r).  The average over a full pitch
        does not depend on the load direction.  The stiffness across the load
        is lower (fewer elements, at steep angles, carry it); average
        ``stiffness_matrix`` yourself when the modal model needs both.

    Raises
    ------
    ConfigError
        ``load`` is not a finite number > 0 (the stiffness at zero load is
        zero for a bearing with clearance or without preload).
    """
    w = _check_load(load)
    n_pos = _count("n_positions", n_positions, 1)
    pitch = 2.0 * math.pi / bearing.n_elements
    total = 0.0
    for k in range(n_pos):
        theta = k * pitch / n_pos
        e = static_deflection(bearing, w, 0.0, cage_angle=theta)
        total += stiffness_matrix(bearing, e[0], e[1], theta)[0, 0]
    return total / n_pos
