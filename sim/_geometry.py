"""Involute spur gears, external and internal, and the geometry of their mesh.

Everything here is SI inside (metres, radians, kilograms); the only argument
that carries another unit says so in its name (``pressure_angle_deg``).

Sources
-------
- Involute geometry, tooth thickness, operating pressure angle, contact ratio,
  internal-gear interference: *Elements of Metric Gear Technology* (SDP/SI,
  after KHK's *Gear Technical Reference*), sections 3-5 and T-45;
  J. R. Colbourne, *The Geometry of Involute Gears*, Springer 1987, ch. 2-3
  (external) and ch. 8 (internal gears); F. L. Litvin & A. Fuentes,
  *Gear Geometry and Applied Theory*, 2nd ed., CUP 2004, ch. 10.
- Profile-shift sign for internal gears follows ISO 21771: a positive
  ``profile_shift`` always adds material to the tooth, so that an internal
  gear's tip circle moves towards the gear axis (``r_a = r - m (h_a* + x)``)
  and its tooth is thicker at the pitch circle (``s = m (pi/2 + 2 x tan a)``).
"""
from __future__ import annotations

import math
import numbers
import warnings
from dataclasses import dataclass

import numpy as np

from planetvib.errors import ConfigError

__all__ = [
    "Gear",
    "LineOfAction",
    "involute",
    "inverse_involute",
    "operating_pressure_angle",
    "centre_distance",
    "contact_ratio",
    "line_of_action",
    "check_mesh",
    "MIN_TEETH_EXTERNAL",
    "MIN_TEETH_INTERNAL",
]

#: Smallest tooth count of an external gear.  Below five teeth the tooth
#: thickness and the contact ratio of any practical rack geometry collapse.
MIN_TEETH_EXTERNAL = 5

#: Smallest tooth count of an internal gear.  A ring must take a pinion and
#: keep a tooth difference of about ten for 20 deg teeth (trochoid
#: interference, SDP/SI T-45); a pinion that is not hopelessly undercut has
#: at least ~10 teeth, hence 20.  The tip-above-base-circle rule
#: (:meth:`Gear._min_internal_teeth`) is usually the stricter one.
MIN_TEETH_INTERNAL = 20

_PA_MIN_DEG, _PA_MAX_DEG = 10.0, 35.0

#: Default bore of an external gear as a fraction of its root radius,
#: ``r_int = 0.5 r_f`` (``h_fi = 2`` in Sainsot's fillet formula): a gear on
#: a shaft of half its root diameter, the middle of the usual range.
DEFAULT_BORE_FRACTION = 0.5

#: Default rim of an internal gear: rim thickness below the root circle equal
#: to 1.2 x the whole depth, AGMA 2101-D04's backup ratio m_B = t_R / h_t = 1.2,
#: above which the rim does not reduce the tooth strength (K_B = 1).
DEFAULT_BACKUP_RATIO = 1.2


def involute(angle):
    """Involute function ``inv(a) = tan(a) - a``.

    Parameters
    ----------
    angle : float or ndarray
        Pressure angle, rad, in [0, pi/2).

    Returns
    -------
    float or ndarray
        Polar angle of the involute point, rad.
    """
    return np.tan(angle) - angle


def inverse_involute(value: float) -> float:
    """Pressure angle whose involute is ``value`` (Newton iteration).

    Parameters
    ----------
    value : float
        Involute value, rad, >= 0 and below inv(80 deg) ~ 4.5.

    Returns
    -------
    float
        Angle ``a`` in [0, pi/2) with ``tan(a) - a = value``, rad.
    """
    if not (0.0 <= value < 4.5):
        raise ConfigError("involute value", value, "a number in [0, 4.5)")
    if value == 0.0:
        return 0.0
    # Start from the cube-root series inv(a) ~ a^3/3, good near 0, then Newton:
    # d inv / da = tan^2 a, convex and monotone, so Newton converges from above.
    a = min((3.0 * value) ** (1.0 / 3.0), 1.4)
    for _ in range(60):
        f = math.tan(a) - a - value
        step = f / math.tan(a) ** 2
        a -= step
        if abs(step) < 1e-15:
            break
    return a


def _is_int(value) -> bool:
    return isinstance(value, numbers.Integral) and not isinstance(value, bool)


def _finite(value) -> bool:
    try:
        return math.isfinite(float(value))
    except (TypeError, ValueError):
        return False


@dataclass(frozen=True, kw_only=True)
class Gear:
    """An involute spur gear, external or internal (a ring).

    Parameters
    ----------
    teeth : int
        Number of teeth; >= 5 for an external gear, >= 20 for an internal
        gear, and large enough that an internal gear's tip circle lies
        outside its base circle (34 for 20 deg full-depth teeth).
    module : float
        Module, m, > 0.
    face_width : float
        Face width, m, > 0.
    pressure_angle_deg : float
        Pressure angle of the basic rack, deg, in (10, 35).
    internal : bool
        True for an internal gear (ring).
    addendum_coeff, dedendum_coeff : float
        Addendum and dedendum in modules, > 0 (ISO 53 basic rack: 1.0, 1.25).
    profile_shift : float
        Profile shift coefficient x (ISO 21771 sign: positive adds material
        to the tooth, for internal gears too), dimensionless, in [-1, 1.5].
    rim_radius : float, optional
        External gear: bore (inner) radius of the gear body, m, in
        [0, root radius); default 0.5 x root radius.  Internal gear: outer
        radius of the ring's rim, m, > root radius; default root radius +
        1.2 x whole depth (AGMA 2101 backup ratio 1.2).
    youngs_modulus : float
        Young's modulus, Pa, > 0 (steel 2.06e11).
    poisson : float
        Poisson's ratio, in [0, 0.5).
    density : float
        Density, kg/m^3, > 0.
    name : str
        Label used in messages.

    Raises
    ------
    ConfigError
        A field out of range; the message names the field, the value and
        the allowed range.

    Notes
    -----
    The tooth is generated by a rack with full-radius tip rounding
    ``rho* = (h_f* - h_a*) / (1 - sin a)`` (0.38 for the ISO 53 rack); the
    rounding only enters the root angle used by the fillet-foundation term of
    :mod:`planetvib.sim._stiffness`.

    Examples
    --------
    The sun of the paper's compound set (30 teeth, module 2.5 mm, 20 mm face
    width), SI in and out:

    >>> from planetvib.sim import Gear
    >>> sun = Gear(teeth=30, module=2.5e-3, face_width=20e-3, name="sun")
    >>> round(sun.pitch_radius * 1e3, 3), round(sun.base_radius * 1e3, 3), round(sun.tip_radius * 1e3, 3)
    (37.5, 35.238, 40.0)
    >>> round(sun.mass, 3)
    0.548
    """

    teeth: int
    module: float
    face_width: float
    pressure_angle_deg: float = 20.0
    internal: bool = False
    addendum_coeff: float = 1.0
    dedendum_coeff: float = 1.25
    profile_shift: float = 0.0
    rim_radius: float | None = None
    youngs_modulus: float = 2.06e11
    poisson: float = 0.3
    density: float = 7850.0
    name: str = ""

    # ------------------------------------------------------------------ checks
    def _field(self, name: str) -> str:
        # The bare field name: callers that know where the gear came from
        # (a preset's ``gears.sun`` table) prefix their own path.
        return name

    def __post_init__(self):
        f = self._field
        if not _is_int(self.teeth):
            raise ConfigError(f("teeth"), self.teeth, "an integer number of teeth",
                              "teeth must be a whole number such as 24")
        object.__setattr__(self, "teeth", int(self.teeth))
        if not isinstance(self.internal, (bool, np.bool_)):
            raise ConfigError(f("internal"), self.internal, "True or False")
        object.__setattr__(self, "internal", bool(self.internal))
        for key, lo in (("module", 0.0), ("face_width", 0.0),
                        ("youngs_modulus", 0.0), ("density", 0.0)):
            v = getattr(self, key)
            if not _finite(v) or float(v) <= lo:
                unit = {"module": "m", "face_width": "m",
                        "youngs_modulus": "Pa", "density": "kg/m^3"}[key]
                raise ConfigError(f(key), v, f"a finite number > 0 ({unit})")
            object.__setattr__(self, key, float(v))
        pa = self.pressure_angle_deg
        if not _finite(pa) or not (_PA_MIN_DEG < float(pa) < _PA_MAX_DEG):
            raise ConfigError(f("pressure_angle_deg"), pa,
                              f"a pressure angle in ({_PA_MIN_DEG:g}, {_PA_MAX_DEG:g}) deg",
                              "standard gears use 20 deg")
        object.__setattr__(self, "pressure_angle_deg", float(pa))
        nu = self.poisson
        if not _finite(nu) or not (0.0 <= float(nu) < 0.5):
            raise ConfigError(f("poisson"), nu, "a Poisson's ratio in [0, 0.5)")
        object.__setattr__(self, "poisson", float(nu))
        for key, lo, hi in (("addendum_coeff", 0.0, 2.0), ("dedendum_coeff", 0.0, 2.5)):
            v = getattr(self, key)
            if not _finite(v) or not (lo < float(v) <= hi):
                raise ConfigError(f(key), v, f"a coefficient in ({lo:g}, {hi:g}] modules")
            object.__setattr__(self, key, float(v))
        x = self.profile_shift
        if not _finite(x) or not (-1.0 <= float(x) <= 1.5):
            raise ConfigError(f("profile_shift"), x, "a profile shift coefficient in [-1, 1.5]")
        object.__setattr__(self, "profile_shift", float(x))
        if not isinstance(self.name, str):
            raise ConfigError("name", self.name, "a string")

        z = self.teeth
        if self.internal:
            zmin = self._min_internal_teeth()
            if z < zmin:
                raise ConfigError(
                    f("teeth"), z,
                    f"an internal gear with >= {zmin} teeth for this pressure angle, "
                    "addendum and shift",
                    f"fewer than {MIN_TEETH_INTERNAL} teeth leave no room for a pinion "
                    "(trochoid interference), and the ring's tip circle must lie outside "
                    "its base circle; use more teeth, a shorter addendum or a larger "
                    "pressure angle")
        elif z < MIN_TEETH_EXTERNAL:
            raise ConfigError(f("teeth"), z, f"an integer >= {MIN_TEETH_EXTERNAL}")

        if self.root_radius <= 0.0:
            raise ConfigError(f("dedendum_coeff"), self.dedendum_coeff,
                              "a dedendum that leaves a positive root radius")
        # A pointed tooth has no tip land: its involutes cross below the tip.
        if self.tooth_half_thickness_angle_at(self.tip_radius) <= 0.0:
            raise ConfigError(f("profile_shift"), self.profile_shift,
                              "a shift that leaves a tooth thickness > 0 at the tip circle",
                              "the tooth is pointed; reduce the shift or the addendum")

        rr = self.rim_radius
        if rr is not None:
            if not _finite(rr):
                raise ConfigError(f("rim_radius"), rr, "a finite radius in m, or None")
            rr = float(rr)
            if self.internal and rr <= self.root_radius:
                raise ConfigError(f("rim_radius"), rr,
                                  f"an outer rim radius > the root radius {self.root_radius:.6g} m")
            if not self.internal and not (0.0 <= rr < self.root_radius):
                raise ConfigError(f("rim_radius"), rr,
                                  f"a bore radius in [0, {self.root_radius:.6g}) m "
                                  "(below the root radius)")
            object.__setattr__(self, "rim_radius", rr)

    def _min_internal_teeth(self) -> int:
        # The ring's tip must lie outside its base circle so that the whole
        # flank is involute: z m/2 (1 - cos a) > m (h_a + x).
        need = 2.0 * (self.addendum_coeff + self.profile_shift) / (1.0 - math.cos(self.pressure_angle))
        return max(MIN_TEETH_INTERNAL, math.floor(need) + 1)

    # -------------------------------------------------------------- geometry
    @property
    def pressure_angle(self) -> float:
        """Pressure angle of the basic rack, rad."""
        return math.radians(self.pressure_angle_deg)

    @property
    def pitch_radius(self) -> float:
        """Reference (pitch) radius ``r = z m / 2``, m."""
        return 0.5 * self.teeth * self.module

    @property
    def base_radius(self) -> float:
        """Base radius ``r_b = r cos a``, m."""
        return self.pitch_radius * math.cos(self.pressure_angle)

    @property
    def tip_radius(self) -> float:
        """Tip radius, m: ``r + m (h_a* + x)`` external, ``r - m (h_a* + x)`` internal
        (an internal gear's tip circle lies inside its pitch circle)."""
        h = self.module * (self.addendum_coeff + self.profile_shift)
        return self.pitch_radius - h if self.internal else self.pitch_radius + h

    @property
    def root_radius(self) -> float:
        """Root radius, m: ``r - m (h_f* - x)`` external, ``r + m (h_f* - x)`` internal."""
        h = self.module * (self.dedendum_coeff - self.profile_shift)
        return self.pitch_radius + h if self.internal else self.pitch_radius - h

    @property
    def circular_pitch(self) -> float:
        """Circular pitch on the reference circle ``p = pi m``, m."""
        return math.pi * self.module

    @property
    def base_pitch(self) -> float:
        """Base pitch ``p_b = pi m cos a`` (normal pitch along the line of action), m."""
        return self.circular_pitch * math.cos(self.pressure_angle)

    @property
    def tooth_angle(self) -> float:
        """Central angle of one tooth pitch ``2 pi / z``, rad."""
        return 2.0 * math.pi / self.teeth

    @property
    def effective_rim_radius(self) -> float:
        """``rim_radius``, or its documented default when None, m."""
        if self.rim_radius is not None:
            return self.rim_radius
        if self.internal:
            depth = (self.addendum_coeff + self.dedendum_coeff) * self.module
            return self.root_radius + DEFAULT_BACKUP_RATIO * depth
        return DEFAULT_BORE_FRACTION * self.root_radius

    @property
    def cutter_tip_radius_coeff(self) -> float:
        """Tip radius of the generating rack in modules, ``rho* = c* / (1 - sin a)``.

        The full-radius rack tip that fits the bottom clearance
        ``c* = h_f* - h_a*`` (ISO 53 profile A: 0.38)."""
        c = max(self.dedendum_coeff - self.addendum_coeff, 0.0)
        return c / (1.0 - math.sin(self.pressure_angle))

    def pressure_angle_at(self, radius):
        """Pressure angle of the involute at a radius, ``arccos(r_b / r)``.

        Parameters
        ----------
        radius : float or ndarray
            Radius, m, >= base radius.

        Returns
        -------
        float or ndarray
            Pressure angle, rad, in [0, pi/2).
        """
        r = np.asarray(radius, dtype=float)
        if np.any(r < self.base_radius * (1.0 - 1e-12)):
            raise ConfigError("radius", radius,
                              f"radii >= the base radius {self.base_radius:.6g} m "
                              "(the involute starts at the base circle)")
        out = np.arccos(np.minimum(self.base_radius / r, 1.0))
        return float(out) if out.ndim == 0 else out

    def tooth_half_thickness_angle_at(self, radius):
        """Half the angular thickness of a tooth at a radius (involute function).

        External: ``psi(r) = (pi/2 + 2 x tan a)/z + inv a - inv a_r``;
        internal (the tooth is the space of an external gear):
        ``psi(r) = (pi/2 + 2 x tan a)/z - inv a + inv a_r``, with
        ``a_r = arccos(r_b / r)`` (SDP/SI section 10, Table 10-1; Colbourne
        ch. 2 and 8).

        Parameters
        ----------
        radius : float or ndarray
            Radius, m, >= base radius.

        Returns
        -------
        float or ndarray
            Half-thickness angle seen from the gear centre, rad (the tooth's
            circular thickness at ``r`` is ``2 r psi``).
        """
        a = self.pressure_angle
        ar = self.pressure_angle_at(radius)
        pitch_half = (0.5 * math.pi + 2.0 * self.profile_shift * math.tan(a)) / self.teeth
        if self.internal:
            return pitch_half - involute(a) + involute(ar)
        return pitch_half + involute(a) - involute(ar)

    @property
    def base_half_angle(self) -> float:
        """Half-thickness angle at the base circle, rad (Tian's ``alpha_2``;
        for an internal gear the extrapolated value, possibly < 0)."""
        return float(self.tooth_half_thickness_angle_at(self.base_radius))

    @property
    def root_half_angle(self) -> float:
        """Half angle of the tooth at the root circle, rad (Sainsot's ``theta_f``).

        External: where the fillet generated by the rack's rounded tip meets
        the root circle; a rack point at distance ``d`` from the tooth centre
        line on the pitch line generates the root point at angle ``d / r``:
        ``theta_f = [pi/2 + 2 x tan a + 2 h_f* tan a + 2 rho* tan(pi/4 - a/2)] / z``.
        Internal: the involute half angle at the root circle plus the same
        fillet allowance ``rho* m tan(pi/4 - a/2) / r_f`` (the shaper cutter
        taken as a rack).  Capped at half the tooth pitch ``pi / z``."""
        a = self.pressure_angle
        fillet = self.cutter_tip_radius_coeff * math.tan(0.25 * math.pi - 0.5 * a)
        if self.internal:
            th = (float(self.tooth_half_thickness_angle_at(self.root_radius))
                  + fillet * self.module / self.root_radius)
        else:
            th = (0.5 * math.pi + 2.0 * self.profile_shift * math.tan(a)
                  + 2.0 * (self.dedendum_coeff - self.profile_shift) * math.tan(a)
                  + 2.0 * fillet) / self.teeth
        return min(th, math.pi / self.teeth)

    def undercut(self) -> bool:
        """Whether a rack cutter undercuts this gear (external gears only).

        Standard rack criterion: the cutter's addendum line passes below the
        interference point when ``(h_a* - x) > z sin^2(a) / 2``; for 20 deg
        and x = 0 that is z <= 17 (SDP/SI section 4.3; Colbourne ch. 3).

        Returns
        -------
        bool
            True if the involute is undercut; always False for internal gears.
        """
        if self.internal:
            return False
        return (self.addendum_coeff - self.profile_shift) > 0.5 * self.teeth * math.sin(self.pressure_angle) ** 2

    # ------------------------------------------------------------- inertia
    @property
    def mass(self) -> float:
        """Mass of the gear body, kg.

        The body is taken as a solid annulus of the face width: external,
        between the bore (``effective_rim_radius``) and the pitch radius
        (teeth and spaces above the pitch circle roughly cancel those below);
        internal, between the pitch radius and the rim's outer radius."""
        r_in, r_out = self._annulus()
        return self.density * math.pi * self.face_width * (r_out**2 - r_in**2)

    @property
    def polar_inertia(self) -> float:
        """Polar moment of inertia about the gear axis, kg m^2, of the annulus of
        :attr:`mass`: ``m (r_in^2 + r_out^2) / 2``."""
        r_in, r_out = self._annulus()
        return 0.5 * self.mass * (r_in**2 + r_out**2)

    def _annulus(self) -> tuple[float, float]:
        if self.internal:
            return self.pitch_radius, self.effective_rim_radius
        return self.effective_rim_radius, self.pitch_radius

    def __str__(self) -> str:
        kind = "internal" if self.internal else "external"
        label = f"{self.name!r} " if self.name else ""
        shift = f", x={self.profile_shift:+.3g}" if self.profile_shift else ""
        return (f"Gear {label}({kind}, z={self.teeth}, m={self.module * 1e3:.4g} mm, "
                f"a={self.pressure_angle_deg:.4g} deg, W={self.face_width * 1e3:.4g} mm{shift})")


# ====================================================================== mesh
@dataclass(frozen=True)
class LineOfAction:
    """The path of contact of a gear pair, along the line of action.

    Positions are distances along the line of action measured from T1, the
    point where it touches gear 1's base circle, increasing in the direction
    the contact point travels when gear 1 drives forward (from gear 1's root
    towards its tip).

    Attributes
    ----------
    operating_pressure_angle : float
        Working pressure angle, rad.
    centre_distance : float
        Operating centre distance, m.
    internal : bool
        True for an external pinion in an internal gear.
    tangent_length : float
        Distance T1-T2 between the two base-circle tangent points, m
        (``a sin a_w``).
    start : float
        Start of active profile on gear 1 (where gear 2's tip circle cuts the
        line of action), m from T1.
    pitch : float
        Pitch point, m from T1 (``r_b1 tan a_w``).
    end : float
        End of active profile (gear 1's tip circle), m from T1.
    length : float
        Length of the active line of action ``end - start``, m.
    base_pitch : float
        Base pitch, m.
    contact_ratio : float
        Transverse contact ratio ``length / base_pitch``.
    """

    operating_pressure_angle: float
    centre_distance: float
    internal: bool
    tangent_length: float
    start: float
    pitch: float
    end: float
    length: float
    base_pitch: float
    contact_ratio: float

    def roll_distance2(self, position):
        """Roll distance on gear 2 (distance from T2) of a contact point, m.

        Parameters
        ----------
        position : float or ndarray
            Position along the line of action, m from T1.
        """
        s = np.asarray(position, dtype=float)
        return s + self.tangent_length if self.internal else self.tangent_length - s


def _pair_kind(g1: Gear, g2: Gear) -> bool:
    if not isinstance(g1, Gear) or not isinstance(g2, Gear):
        raise ConfigError("gears", (type(g1).__name__, type(g2).__name__), "two Gear objects")
    if g1.internal:
        raise ConfigError("gear1.internal", True,
                          "gear 1 to be the external gear (pinion, planet or sun)",
                          "pass the ring as the second gear")
    return g2.internal


def operating_pressure_angle(g1: Gear, g2: Gear, centre_distance: float | None = None) -> float:
    """Working pressure angle of a pair, rad.

    Without ``centre_distance`` the pair runs at its zero-backlash distance,
    from the involute equation ``inv a_w = inv a + 2 tan a (x1 + x2)/(z1 + z2)``
    (external) or ``inv a - 2 tan a (x1 + x2)/(z2 - z1)`` (internal, ISO 21771
    shift sign) (SDP/SI, *Elements of Metric Gear Technology*, sections 4.6
    and 5.1).  With it,
    ``cos a_w = (r_b2 +- r_b1) / a``.

    Parameters
    ----------
    g1 : Gear
        External gear.
    g2 : Gear
        Mating gear, external or internal.
    centre_distance : float, optional
        Operating centre distance, m.

    Returns
    -------
    float
        Working pressure angle, rad.
    """
    internal = _pair_kind(g1, g2)
    if centre_distance is not None:
        rbsum = g2.base_radius - g1.base_radius if internal else g1.base_radius + g2.base_radius
        a = float(centre_distance)
        if not _finite(a) or a <= rbsum:
            raise ConfigError("centre_distance", centre_distance,
                              f"a centre distance > {rbsum:.6g} m (the base circles' "
                              f"{'difference' if internal else 'sum'})")
        return math.acos(rbsum / a)
    alpha = g1.pressure_angle
    xs = g1.profile_shift + g2.profile_shift
    if xs == 0.0:
        return alpha
    if internal:
        val = involute(alpha) - 2.0 * math.tan(alpha) * xs / (g2.teeth - g1.teeth)
    else:
        val = involute(alpha) + 2.0 * math.tan(alpha) * xs / (g1.teeth + g2.teeth)
    if val <= 0.0:
        raise ConfigError("profile_shift", (g1.profile_shift, g2.profile_shift),
                          "shifts that leave a positive working pressure angle")
    return inverse_involute(val)


def centre_distance(g1: Gear, g2: Gear) -> float:
    """Zero-backlash operating centre distance of a pair, m.

    External ``a = (r1 + r2) cos a / cos a_w``, internal
    ``a = (r2 - r1) cos a / cos a_w``; for unshifted gears (or
    ``x1 + x2 = 0``) this is ``r1 + r2`` or ``r2 - r1``.  The tip circles are
    not shortened for the shifted distance (no tip-clearance correction).

    Parameters
    ----------
    g1 : Gear
        External gear (pinion, planet, sun).
    g2 : Gear
        Mating gear; internal when ``g2.internal``.

    Returns
    -------
    float
        Centre distance, m.

    Examples
    --------
    A planet of the paper's set sits at the same centre distance from the
    sun (30 teeth) and from ring 1 (84 teeth):

    >>> from planetvib.sim import Gear, centre_distance
    >>> sun = Gear(teeth=30, module=2.5e-3, face_width=20e-3)
    >>> planet = Gear(teeth=27, module=2.5e-3, face_width=20e-3)
    >>> ring = Gear(teeth=84, module=2.5e-3, face_width=20e-3, internal=True)
    >>> round(centre_distance(sun, planet) * 1e3, 3), round(centre_distance(planet, ring) * 1e3, 3)
    (71.25, 71.25)
    """
    internal = _pair_kind(g1, g2)
    a0 = g2.pitch_radius - g1.pitch_radius if internal else g1.pitch_radius + g2.pitch_radius
    aw = operating_pressure_angle(g1, g2)
    return a0 * math.cos(g1.pressure_angle) / math.cos(aw)


# line_of_action and friends take an argument named centre_distance.
_zero_backlash_distance = centre_distance


def line_of_action(g1: Gear, g2: Gear, centre_distance: float | None = None) -> LineOfAction:
    """Path of contact of a pair along the line of action.

    External pair (Colbourne ch. 3; Litvin & Fuentes sec. 10.8):
    ``T1T2 = a sin a_w``, start ``= T1T2 - sqrt(r_a2^2 - r_b2^2)``, end
    ``= sqrt(r_a1^2 - r_b1^2)``.  Internal pair (Colbourne ch. 8): T1 lies
    between the pitch point and T2, ``T1T2 = a sin a_w``, start
    ``= sqrt(r_a2^2 - r_b2^2) - T1T2``, end ``= sqrt(r_a1^2 - r_b1^2)``.
    Contact ratio ``= (end - start) / p_b``.

    Parameters
    ----------
    g1 : Gear
        External gear.
    g2 : Gear
        Mating gear, external or internal.
    centre_distance : float, optional
        Operating centre distance, m; default :func:`centre_distance`.

    Returns
    -------
    LineOfAction
        Positions in m from T1; see :class:`LineOfAction`.
    """
    internal = _pair_kind(g1, g2)
    if g1.module != g2.module and not math.isclose(g1.module, g2.module, rel_tol=1e-9):
        raise ConfigError("module", (g1.module, g2.module), "equal modules for both gears")
    a = centre_distance if centre_distance is not None else _zero_backlash_distance(g1, g2)
    aw = operating_pressure_angle(g1, g2, a if centre_distance is not None else None)
    t12 = a * math.sin(aw)
    rb1, rb2 = g1.base_radius, g2.base_radius
    tip1 = math.sqrt(g1.tip_radius**2 - rb1**2)
    tip2 = math.sqrt(max(g2.tip_radius**2 - rb2**2, 0.0))
    start = tip2 - t12 if internal else t12 - tip2
    end = tip1
    pb = 2.0 * math.pi * rb1 / g1.teeth
    return LineOfAction(
        operating_pressure_angle=aw, centre_distance=a, internal=internal,
        tangent_length=t12, start=start, pitch=rb1 * math.tan(aw), end=end,
        length=end - start, base_pitch=pb, contact_ratio=(end - start) / pb,
    )


def contact_ratio(g1: Gear, g2: Gear, centre_distance: float | None = None) -> float:
    """Transverse contact ratio of a spur pair.

    External: ``[sqrt(r_a1^2 - r_b1^2) + sqrt(r_a2^2 - r_b2^2) - a sin a_w] / p_b``;
    internal: ``[sqrt(r_a1^2 - r_b1^2) - sqrt(r_a2^2 - r_b2^2) + a sin a_w] / p_b``
    (Colbourne, *The Geometry of Involute Gears*, ch. 3 and ch. 8;
    SDP/SI *Elements of Metric Gear Technology*, section 3.2.1 and the
    internal-gear table of section 5.1).

    Parameters
    ----------
    g1 : Gear
        External gear.
    g2 : Gear
        Mating gear, external or internal.
    centre_distance : float, optional
        Operating centre distance, m; default :func:`centre_distance`.

    Returns
    -------
    float
        Contact ratio (dimensionless); > 1 for a working pair.

    Examples
    --------
    >>> from planetvib.sim import Gear, contact_ratio
    >>> sun = Gear(teeth=30, module=2.5e-3, face_width=20e-3)
    >>> planet = Gear(teeth=27, module=2.5e-3, face_width=20e-3)
    >>> ring = Gear(teeth=84, module=2.5e-3, face_width=20e-3, internal=True)
    >>> round(contact_ratio(sun, planet), 3), round(contact_ratio(planet, ring), 3)
    (1.642, 1.919)
    """
    return line_of_action(g1, g2, centre_distance).contact_ratio


def _trochoid_margin(g1: Gear, g2: Gear, loa: LineOfAction) -> float:
    """Margin of SDP/SI Eq. (5-6) against trochoid interference, rad (>= 0 is clear).

    ``theta1 z1/z2 + inv a_w - inv a_a2 >= theta2`` with
    ``theta1 = acos((r_a2^2 - r_a1^2 - a^2) / (2 a r_a1)) + inv a_a1 - inv a_w`` and
    ``theta2 = acos((a^2 + r_a2^2 - r_a1^2) / (2 a r_a2))`` (Eq. 5-7): the
    pinion's tip must clear the ring's tooth tips as it leaves the mesh."""
    a, aw = loa.centre_distance, loa.operating_pressure_angle
    ra1, ra2 = g1.tip_radius, g2.tip_radius
    aa1 = math.acos(g1.base_radius / ra1)
    aa2 = math.acos(min(g2.base_radius / ra2, 1.0))
    c1 = np.clip((ra2**2 - ra1**2 - a**2) / (2.0 * a * ra1), -1.0, 1.0)
    c2 = np.clip((a**2 + ra2**2 - ra1**2) / (2.0 * a * ra2), -1.0, 1.0)
    th1 = math.acos(c1) + involute(aa1) - involute(aw)
    th2 = math.acos(c2)
    return th1 * g1.teeth / g2.teeth + involute(aw) - involute(aa2) - th2


def check_mesh(g1: Gear, g2: Gear, centre_distance: float | None = None) -> LineOfAction:
    """Validate that two gears form a working spur mesh.

    Raises :class:`~planetvib.errors.ConfigError` for: an internal ``g1``;
    different modules or pressure angles; involute (tip) interference, i.e.
    an active path that runs past a base-circle tangent point (SDP/SI
    Eq. 5-5 for internal gears); contact below a gear's root circle; trochoid
    interference of an internal pair (SDP/SI T-45, Eqs. 5-6/5-7; for 20 deg
    standard gears it needs a tooth difference z2 - z1 of about 9-10 or
    more); a contact ratio <= 1.  Warns (``UserWarning``) when an external
    gear is undercut by its rack cutter.

    Parameters
    ----------
    g1 : Gear
        External gear (pinion, planet, sun).
    g2 : Gear
        Mating gear, external or internal.
    centre_distance : float, optional
        Operating centre distance, m; default :func:`centre_distance`.

    Returns
    -------
    LineOfAction
        The validated path of contact.

    Examples
    --------
    >>> from planetvib.sim import Gear, check_mesh
    >>> sun = Gear(teeth=30, module=2.5e-3, face_width=20e-3)
    >>> planet = Gear(teeth=27, module=2.5e-3, face_width=20e-3)
    >>> loa = check_mesh(sun, planet)
    >>> round(loa.contact_ratio, 3), round(loa.base_pitch * 1e3, 3), round(loa.length * 1e3, 3)
    (1.642, 7.38, 12.115)

    A ring only six teeth larger than its planet fouls it (trochoid
    interference):

    >>> check_mesh(Gear(teeth=78, module=2.5e-3, face_width=20e-3),
    ...            Gear(teeth=84, module=2.5e-3, face_width=20e-3, internal=True))
    Traceback (most recent call last):
    ...
    planetvib.errors.ConfigError: teeth: got (78, 84), expected an internal pair free of trochoid interference ...
    """
    return _check_mesh(g1, g2, centre_distance, stacklevel=3)


def _check_mesh(g1: Gear, g2: Gear, centre_distance, stacklevel: int) -> LineOfAction:
    internal = _pair_kind(g1, g2)
    if not math.isclose(g1.module, g2.module, rel_tol=1e-9):
        raise ConfigError("module", (g1.module, g2.module),
                          "the same module for both gears of a mesh")
    if not math.isclose(g1.pressure_angle_deg, g2.pressure_angle_deg, rel_tol=1e-9):
        raise ConfigError("pressure_angle_deg", (g1.pressure_angle_deg, g2.pressure_angle_deg),
                          "the same pressure angle for both gears of a mesh")
    if internal and g2.teeth <= g1.teeth:
        raise ConfigError("teeth", (g1.teeth, g2.teeth),
                          "an internal gear with more teeth than its pinion")
    loa = line_of_action(g1, g2, centre_distance)
    pair = f"{g1.name or 'gear1'}/{g2.name or 'gear2'}"
    if loa.start < 0.0:
        raise ConfigError(
            "teeth", (g1.teeth, g2.teeth),
            "a mesh without tip interference: the tip of gear 2 runs below the base "
            f"circle of gear 1 ({pair}: start of active profile {loa.start * 1e3:.3f} mm "
            "before T1)", "use more pinion teeth, a positive pinion shift or a shorter addendum")
    if not internal and loa.end > loa.tangent_length:
        raise ConfigError(
            "teeth", (g1.teeth, g2.teeth),
            "a mesh without tip interference: the tip of gear 1 runs below the base "
            f"circle of gear 2 ({pair})",
            "use more teeth on gear 2, a positive shift on gear 2 or a shorter addendum")
    # The mating tip must not reach below a gear's root circle (no bottom clearance).
    r1_start = math.hypot(g1.base_radius, loa.start)
    if r1_start < g1.root_radius * (1.0 - 1e-12):
        raise ConfigError("dedendum_coeff", g1.dedendum_coeff,
                          f"a root circle of gear 1 below its lowest contact point ({pair})")
    if not internal:
        r2_end = math.hypot(g2.base_radius, float(loa.roll_distance2(loa.end)))
        if r2_end < g2.root_radius * (1.0 - 1e-12):
            raise ConfigError("dedendum_coeff", g2.dedendum_coeff,
                              f"a root circle of gear 2 below its lowest contact point ({pair})")
    else:
        r2_end = math.hypot(g2.base_radius, float(loa.roll_distance2(loa.end)))
        if r2_end > g2.root_radius * (1.0 + 1e-12):
            raise ConfigError("dedendum_coeff", g2.dedendum_coeff,
                              f"a root circle of the internal gear beyond the pinion's tip ({pair})")
    if internal:
        margin = _trochoid_margin(g1, g2, loa)
        if margin < 0.0:
            raise ConfigError(
                "teeth", (g1.teeth, g2.teeth),
                "an internal pair free of trochoid interference (SDP/SI Eq. 5-6; "
                "for 20 deg standard gears a tooth difference z2 - z1 of about 10 or more)",
                f"tooth difference {g2.teeth - g1.teeth} fouls by {margin:.2e} rad; "
                "use more ring teeth or fewer pinion teeth")
    if loa.contact_ratio <= 1.0:
        raise ConfigError("contact_ratio", round(loa.contact_ratio, 6),
                          f"a contact ratio > 1 ({pair})",
                          "use more teeth, a smaller pressure angle or a longer addendum")
    for g, label in ((g1, "gear 1"), (g2, "gear 2")):
        if g.undercut():
            warnings.warn(
                f"{label} {g} is undercut by its rack cutter (z={g.teeth} below the "
                f"minimum {2 * (g.addendum_coeff - g.profile_shift) / math.sin(g.pressure_angle) ** 2:.1f} "
                "for its pressure angle and shift); its tooth stiffness is overestimated",
                UserWarning, stacklevel=stacklevel)
    return loa
