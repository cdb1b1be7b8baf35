"""The system model: a planetary gear set described as data (TOML).

Model
-----
Planar lumped-parameter model in the tradition of Kahraman (1994, J. Mech.
Des. 116:713) and Lin & Parker (1999, J. Vib. Acoust. 121:316): every member
(sun, carrier, rings) and every planet has two translations and one rotation.
Vibration is solved about the nominal rigid-body motion.

Coordinates (all perturbations from the nominal motion, SI):

* central members (sun, carrier, rings): ``x, y`` in the fixed frame, m, and
  ``theta`` the rotation perturbation, rad;
* planets: ``zeta`` (radial) and ``eta`` (tangential) in the frame that turns
  with the carrier at its nominal speed, as Lin & Parker (1999) use, m, and
  ``theta`` the absolute rotation perturbation, rad.

The fixed frame for the central members makes the ring-gear accelerations
the ones a housing-mounted accelerometer sees; the carrier frame for the
planets makes the planet meshes' geometry constant.  Gyroscopic (Coriolis)
terms of the planets are neglected, as in Lin & Parker (1999); the constant
centripetal force ``m_p Omega_c^2 r`` on each planet is kept because it loads
the planet bearings, whose clearance makes the load matter.

Mesh deflection
---------------
A mesh between gear A (the external gear; a planet or the sun) and gear B
(external or internal) acts along a line of action with unit vector ``n``
(the direction of the tooth force on B) through the pitch point ``P``.
The compression of the tooth pair is

    delta = (d_A - d_B) . n + theta_A m_A - theta_B m_B,
    m_X = z . ((P - C_X) x n)            (signed base radius of X),

the relative approach of the two material points at the contact, projected on
``n`` (this is Lin & Parker's (1999) Eq. (1) written for any pair, including
planet-planet meshes of compound sets; Kiracofe & Parker 2007, J. Vib.
Acoust. 129:1).  Both flanks are kept: the working flank, chosen from the
static load, and the back flank, which closes after the backlash.
"""
from __future__ import annotations

import dataclasses
import math
import tomllib
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from planetvib.errors import ConfigError
from planetvib.sim._toml import Table

ROLES = ("input", "output", "grounded", "free")

#: Assumption, not from the paper: torsional stiffness of the drive that holds
#: the input member at its prescribed speed, as a multiple of the largest
#: mean mesh stiffness times the input gear's base radius squared (a stiff
#: coupling).  Overridable per member (``drive_stiffness_n_m_rad``).
DRIVE_STIFFNESS_FACTOR = 10.0


@dataclass(frozen=True)
class LumpedGear:
    """A gear known only by lumped parameters (as in Lin & Parker 1999).

    Parameters
    ----------
    name : str
    pitch_radius, base_radius : float
        m.  Only their ratio to the other gears' and the base radius enter
        the model; lumped presets choose them and say so.
    pressure_angle : float
        rad, of the mesh this gear takes part in.
    mass : float
        kg.
    polar_inertia : float
        kg m^2.
    internal : bool
        True for a ring gear.
    teeth : int or None
        Needed only for mesh phasing.
    """

    name: str
    pitch_radius: float
    base_radius: float
    pressure_angle: float
    mass: float
    polar_inertia: float
    internal: bool = False
    teeth: int | None = None


@dataclass(frozen=True)
class Body:
    """One rigid body with three degrees of freedom.

    ``kind`` is ``"central"`` (sun, carrier, ring: fixed-frame coordinates)
    or ``"planet"`` (carrier-frame coordinates).  ``radius`` and ``angle``
    place a planet's centre on the carrier (m, rad, at t = 0); they are zero
    for central members.
    """

    name: str
    kind: str
    role: str
    mass: float
    inertia: float
    gear: Any = None
    radius: float = 0.0
    angle: float = 0.0
    planet_set: str | None = None

    @property
    def center(self) -> np.ndarray:
        """Nominal centre in the carrier frame at t = 0, m."""
        return np.array([self.radius * math.cos(self.angle), self.radius * math.sin(self.angle)])


@dataclass(frozen=True)
class Support:
    """Linear spring-damper from a central member to ground (fixed frame).

    Stiffness in N/m (translations) and N m/rad (rotation); damping in N s/m
    and N m s/rad.
    """

    body: int
    kx: float
    ky: float
    ktheta: float
    cx: float = 0.0
    cy: float = 0.0
    ctheta: float = 0.0


@dataclass(frozen=True)
class BearingLink:
    """A rolling bearing (or a linear bearing) between two bodies.

    ``inner`` is the body that carries the inner ring (the carrier's pin for
    a planet bearing, the sun for the sun bearing), ``outer`` the body in
    whose bore the outer ring sits (the planet), or -1 for ground.  For a
    planet bearing the deflection is expressed in the planet's carrier-frame
    basis (radial, tangential); for a ground bearing in the fixed frame.
    ``bearing`` is a :class:`~planetvib.sim._bearings.RollingBearing` or None
    for a linear bearing with stiffness ``k`` (N/m) and damping ``c`` (N s/m).
    """

    name: str
    inner: int
    outer: int
    bearing: Any
    k: float
    c: float
    planet: int = -1  # planet body index when this is a planet bearing


@dataclass(frozen=True)
class Mesh:
    """One gear mesh, its geometry in the carrier frame at t = 0 and its stiffness.

    Attributes
    ----------
    a, b : int
        Body indices; ``a`` is the external gear (sun or planet), ``b`` the
        other (planet, or ring for an internal mesh).
    n : ndarray, shape (2, 2)
        Unit line-of-action vectors (direction of the force on B), row 0 the
        working flank, row 1 the back flank, in the carrier frame.
    arm_a, arm_b : ndarray, shape (2,)
        Signed moment arms m_A, m_B (m) for the two flanks.
    pitch_point : ndarray, shape (2,)
        m, carrier frame.
    stiffness : ndarray, shape (n_phase,)
        N/m over one mesh period, oriented so that the phase increases with
        time in the nominal motion; phase 0 = a tooth pair at the pitch point.
    phase0 : float
        Mesh phase at t = 0, in [0, 1) (Parker & Lin 2004 phasing).
    teeth_per_rev : float
        Mesh cycles per radian of relative rotation of gear A to the carrier
        frame (its tooth count / 2 pi), for the mesh frequency.
    damping : float
        N s/m, viscous, along the line of action.
    backlash : float
        m, along the line of action (total clearance before the back flank
        closes).
    """

    name: str
    kind: str
    a: int
    b: int
    internal: bool
    n: np.ndarray
    arm_a: np.ndarray
    arm_b: np.ndarray
    pitch_point: np.ndarray
    stiffness: np.ndarray
    phase0: float = 0.0
    damping: float = 0.0
    backlash: float = 0.0
    contact_ratio: float = float("nan")

    @property
    def mean_stiffness(self) -> float:
        return float(np.mean(self.stiffness))


@dataclass(frozen=True)
class System:
    """A planetary gear set ready for analysis.

    Build it with :func:`load_preset` or :func:`load_system`.  All arrays are
    SI.  DOF ``3*i + j`` is coordinate ``j`` (x|zeta, y|eta, theta) of body
    ``i``.

    Examples
    --------
    The single-stage preset (sun input, ring grounded, carrier output) at a
    sun speed of 100 rad/s: the members' nominal speeds (planets relative to
    the carrier) and the mesh frequency, Hz.

    >>> from planetvib.sim import load_preset
    >>> s = load_preset("single_stage")
    >>> s.n_dof, s.dof_names()[:3], [m.name for m in s.meshes[:2]]
    (18, ['sun.x', 'sun.y', 'sun.theta'], ['sun-p1', 'p1-ring'])
    >>> {name: round(w, 3) for name, w in s.speeds(100.0).items()}
    {'sun': 100.0, 'carrier': 25.0, 'ring': 0.0, 'p1': -75.0, 'p2': -75.0, 'p3': -75.0}
    >>> round(float(s.mesh_frequency(0, 100.0)), 3)
    250.669
    """

    name: str
    description: str
    bodies: tuple[Body, ...]
    meshes: tuple[Mesh, ...]
    supports: tuple[Support, ...]
    bearings: tuple[BearingLink, ...]
    input_body: int
    output_body: int
    carrier_body: int
    load_torque: float
    speed_ratios: np.ndarray
    mesh_damping_ratio: float
    source: str = ""
    eccentricity_toward: dict = field(default_factory=dict)
    raw: dict = field(default_factory=dict, repr=False, compare=False)

    # ---- bookkeeping -------------------------------------------------
    @property
    def n_dof(self) -> int:
        return 3 * len(self.bodies)

    def body_index(self, name: str) -> int:
        for i, b in enumerate(self.bodies):
            if b.name == name:
                return i
        raise ConfigError("body", name, "one of " + ", ".join(b.name for b in self.bodies))

    @property
    def planets(self) -> list[int]:
        return [i for i, b in enumerate(self.bodies) if b.kind == "planet"]

    def dof_names(self) -> list[str]:
        out = []
        for b in self.bodies:
            c = ("zeta", "eta", "theta") if b.kind == "planet" else ("x", "y", "theta")
            out += [f"{b.name}.{k}" for k in c]
        return out

    def mass_matrix(self) -> np.ndarray:
        """Diagonal mass matrix, shape (n_dof, n_dof): kg and kg m^2."""
        m = np.empty(self.n_dof)
        for i, b in enumerate(self.bodies):
            m[3 * i:3 * i + 3] = (b.mass, b.mass, b.inertia)
        return np.diag(m)

    # ---- kinematics --------------------------------------------------
    def speeds(self, input_speed: float) -> dict[str, float]:
        """Nominal angular speeds, rad/s, for an input speed in rad/s.

        Central members: absolute speed; planets: speed relative to the
        carrier (the omega_m of the paper's Eqs. 21-22).
        """
        return {b.name: float(r * input_speed) for b, r in zip(self.bodies, self.speed_ratios)}

    def carrier_speed(self, input_speed: float) -> float:
        return float(self.speed_ratios[self.carrier_body] * input_speed)

    def mesh_frequency(self, mesh: int, input_speed: float) -> float:
        """Mesh frequency of mesh ``mesh`` in Hz at ``input_speed`` rad/s."""
        m = self.meshes[mesh]
        ga = self.bodies[m.a]
        rel = self.speed_ratios[m.a] * input_speed
        if ga.kind == "central":
            rel -= self.carrier_speed(input_speed)
        return abs(rel) * _teeth(ga.gear) / (2 * math.pi)

    # ---- linear model ------------------------------------------------
    def mesh_projection(self, mesh: int, flank: int = 0, carrier_angle: float = 0.0) -> np.ndarray:
        """Row vector p with delta = p . q for one mesh flank; shape (n_dof,)."""
        m = self.meshes[mesh]
        p = np.zeros(self.n_dof)
        n = m.n[flank]
        c, s = math.cos(carrier_angle), math.sin(carrier_angle)
        for body, sign, arm in ((m.a, 1.0, m.arm_a[flank]), (m.b, -1.0, -m.arm_b[flank])):
            bd = self.bodies[body]
            if bd.kind == "planet":
                er = np.array([math.cos(bd.angle), math.sin(bd.angle)])
                et = np.array([-math.sin(bd.angle), math.cos(bd.angle)])
                p[3 * body] += sign * n @ er
                p[3 * body + 1] += sign * n @ et
            else:
                nf = np.array([c * n[0] - s * n[1], s * n[0] + c * n[1]])
                p[3 * body] += sign * nf[0]
                p[3 * body + 1] += sign * nf[1]
            p[3 * body + 2] += arm
        return p

    def bearing_map(self, link: int, carrier_angle: float = 0.0) -> np.ndarray:
        """Matrix G, shape (2, n_dof): relative deflection e = G q of a bearing.

        e = (inner-ring displacement) - (outer-ring displacement), in the
        planet's (radial, tangential) basis for a planet bearing, in the
        fixed frame for a bearing to ground.
        """
        bl = self.bearings[link]
        g = np.zeros((2, self.n_dof))
        if bl.planet >= 0:
            pl = self.bodies[bl.planet]
            cidx = bl.inner
            psi = pl.angle + carrier_angle
            cp, sp = math.cos(psi), math.sin(psi)
            # carrier pin displacement in the planet's radial/tangential basis
            g[0, 3 * cidx:3 * cidx + 3] = (cp, sp, 0.0)
            g[1, 3 * cidx:3 * cidx + 3] = (-sp, cp, pl.radius)
            g[0, 3 * bl.planet] -= 1.0
            g[1, 3 * bl.planet + 1] -= 1.0
        else:
            g[0, 3 * bl.inner] = 1.0
            g[1, 3 * bl.inner + 1] = 1.0
            if bl.outer >= 0:
                g[0, 3 * bl.outer] -= 1.0
                g[1, 3 * bl.outer + 1] -= 1.0
        return g

    def stiffness_matrix(self, bearing_stiffness: dict[int, np.ndarray] | None = None,
                         carrier_angle: float = 0.0) -> np.ndarray:
        """Time-averaged linear stiffness matrix, shape (n_dof, n_dof).

        Meshes at their mean stiffness on the working flank; bearings at the
        2x2 stiffness given in ``bearing_stiffness`` (index -> N/m matrix),
        or their linear stiffness ``k``.
        """
        n = self.n_dof
        k = np.zeros((n, n))
        for j, m in enumerate(self.meshes):
            p = self.mesh_projection(j, 0, carrier_angle)
            k += m.mean_stiffness * np.outer(p, p)
        for s in self.supports:
            i = 3 * s.body
            k[i, i] += s.kx
            k[i + 1, i + 1] += s.ky
            k[i + 2, i + 2] += s.ktheta
        for j, bl in enumerate(self.bearings):
            g = self.bearing_map(j, carrier_angle)
            kb = (bearing_stiffness or {}).get(j)
            if kb is None:
                kb = bl.k * np.eye(2)
            k += g.T @ kb @ g
        return 0.5 * (k + k.T)

    def eccentricity_direction(self, planet: int, toward: str | None = None) -> float:
        """Angle (rad, carrier frame) of the line of action from planet
        ``planet`` toward the member ``toward`` along their working-flank
        line of action (the paper's Fig. 5 directions; default: the preset's
        ``[eccentricity] toward`` entry, else the planet's first mesh)."""
        pname = self.bodies[planet].name
        toward = toward or self.eccentricity_toward.get(pname)
        for m in self.meshes:
            if planet not in (m.a, m.b):
                continue
            other = m.b if m.a == planet else m.a
            if toward is not None and self.bodies[other].name != toward:
                continue
            n = m.n[0] if m.a == planet else -m.n[0]
            return math.atan2(n[1], n[0])
        raise ConfigError("toward", toward, f"a member that {pname} meshes with")


def _teeth(gear) -> float:
    t = getattr(gear, "teeth", None)
    if t is None:
        raise ConfigError(f"gears.{getattr(gear, 'name', '?')}.teeth", None,
                          "a tooth count", "mesh frequencies and phasing need it")
    return float(t)


# ======================================================================
# loading
# ======================================================================

def preset_names() -> list[str]:
    """Names of the built-in presets (``sim/presets/*.toml``).

    Examples
    --------
    >>> from planetvib.sim import preset_names
    >>> preset_names()
    ['lin_parker_1999', 'paper_compound', 'single_stage']
    """
    folder = resources.files("planetvib.sim") / "presets"
    return sorted(p.name[:-5] for p in folder.iterdir() if p.name.endswith(".toml"))


def load_preset(name: str, **overrides) -> System:
    """Load a built-in preset, or a TOML file if ``name`` is a path.

    Parameters
    ----------
    name : str
        A preset name (see :func:`preset_names`) or the path of a TOML file.
    **overrides
        ``planets=N`` sets the number of planets of every planet set (equally
        spaced); any other key is a dotted path into the TOML with ``__`` for
        the dots, e.g. ``gears__sun__teeth=31`` or
        ``system__load_torque_nm=200``.

    Raises
    ------
    ConfigError
        Unknown preset (the message lists the presets) or invalid content.

    Examples
    --------
    The compound set of the eccentricity paper: ring 1 drives, ring 2 is
    grounded, the sun is the output; 3 long and 3 short planets.

    >>> from planetvib.sim import load_preset
    >>> s = load_preset("paper_compound")
    >>> [b.name for b in s.bodies], s.bodies[s.input_body].name, s.load_torque
    (['sun', 'carrier', 'ring1', 'ring2', 'p1', 'p2', 'p3', 'p4', 'p5', 'p6'], 'ring1', 400.0)
    >>> s.meshes[0].name, round(s.meshes[0].mean_stiffness / 1e8, 3)     # 1e8 N/m
    ('sun-p1', 4.473)

    Overrides: three planets instead of four, a key of the TOML by its path:

    >>> s = load_preset("lin_parker_1999", planets=3, system__load_torque_nm=50.0)
    >>> [s.bodies[i].name for i in s.planets], s.load_torque
    (['p1', 'p2', 'p3'], 50.0)
    >>> load_preset("paper")
    Traceback (most recent call last):
    ...
    planetvib.errors.ConfigError: preset: got 'paper', expected one of lin_parker_1999, paper_compound, single_stage ...
    """
    p = Path(name)
    if name.endswith(".toml") or p.is_file():
        return load_system(p, **overrides)
    names = preset_names()
    if name not in names:
        raise ConfigError("preset", name, "one of " + ", ".join(names),
                          "or the path of a TOML file")
    text = (resources.files("planetvib.sim") / "presets" / f"{name}.toml").read_text()
    return _build(_parse(text, f"preset {name}"), source=f"preset:{name}", **overrides)


def load_system(path: str | Path, **overrides) -> System:
    """Load a system description from a TOML file (see :func:`load_preset`).

    Examples
    --------
    A description of one's own, here a copy of a preset with five planets:

    >>> import pathlib, tempfile
    >>> from importlib import resources
    >>> from planetvib.sim import load_system
    >>> text = (resources.files("planetvib.sim") / "presets" / "lin_parker_1999.toml").read_text()
    >>> with tempfile.TemporaryDirectory() as folder:
    ...     path = pathlib.Path(folder) / "five_planets.toml"
    ...     _ = path.write_text(text.replace("count = 4", "count = 5"))
    ...     s = load_system(path)
    >>> [s.bodies[i].name for i in s.planets]
    ['p1', 'p2', 'p3', 'p4', 'p5']
    """
    path = Path(path)
    if not path.is_file():
        raise ConfigError("preset", str(path), "an existing TOML file or a preset name",
                          "presets: " + ", ".join(preset_names()))
    return _build(_parse(path.read_text(), str(path)), source=str(path), **overrides)


def _parse(text: str, where: str) -> dict:
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(where, "(file)", "valid TOML", str(exc)) from None


def _apply_overrides(data: dict, overrides: dict) -> dict:
    import copy
    data = copy.deepcopy(data)
    for key, value in overrides.items():
        if key == "planets":
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ConfigError("planets", value, "an integer >= 1")
            changed = False
            for ps in data.get("planet_sets", []):
                if ps.get("count") != value:
                    changed = True
                    ps["count"] = value
                    ps.pop("angles_deg", None)
                    ps.pop("names", None)
            if changed:
                # the preset's per-planet eccentricity directions name planets
                # that no longer exist: fall back to each planet's first mesh
                data.pop("eccentricity", None)
            continue
        parts = key.split("__")
        d = data
        for part in parts[:-1]:
            if part not in d or not isinstance(d[part], dict):
                raise ConfigError(".".join(parts), value, "a path into the preset",
                                  f"no table {part!r}")
            d = d[part]
        d[parts[-1]] = value
    return data


# ---- gears -------------------------------------------------------------

_GEAR_KEYS = {"teeth", "module_mm", "face_width_mm", "pressure_angle_deg", "internal",
              "addendum_coeff", "dedendum_coeff", "profile_shift", "rim_radius_mm",
              "youngs_modulus_gpa", "poisson", "density_kg_m3", "mass_kg", "inertia_kg_m2",
              "lumped", "pitch_radius_mm", "base_radius_mm", "inertia_over_r2_kg"}


def _gear(t: Table, name: str):
    t.check_keys(_GEAR_KEYS)
    if t.boolean("lumped", False):
        pa = t.number("pressure_angle_deg", math.radians(20.0))
        rp = t.number("pitch_radius_mm", positive=True)
        rb = t.number("base_radius_mm", rp * math.cos(pa), positive=True)
        mass = t.number("mass_kg", positive=True)
        if t.has("inertia_over_r2_kg"):
            inertia = t.number("inertia_over_r2_kg", positive=True) * rb ** 2
        else:
            inertia = t.number("inertia_kg_m2", positive=True)
        return LumpedGear(name=name, pitch_radius=rp, base_radius=rb, pressure_angle=pa, mass=mass,
                          polar_inertia=inertia, internal=t.boolean("internal", False),
                          teeth=t.integer("teeth", None, minimum=1))
    from planetvib.sim._geometry import Gear
    kw = dict(
        teeth=t.raw("teeth"),
        module=t.number("module_mm"),
        face_width=t.number("face_width_mm"),
        pressure_angle_deg=t.number("pressure_angle_deg", 20.0, si=False),
        internal=t.boolean("internal", False),
        addendum_coeff=t.number("addendum_coeff", 1.0, si=False),
        dedendum_coeff=t.number("dedendum_coeff", 1.25, si=False),
        profile_shift=t.number("profile_shift", 0.0, si=False),
        rim_radius=t.number("rim_radius_mm", None),
        youngs_modulus=t.number("youngs_modulus_gpa", 206.0) if t.has("youngs_modulus_gpa") else 2.06e11,
        poisson=t.number("poisson", 0.3, si=False),
        density=t.number("density_kg_m3", 7850.0),
        name=name,
    )
    try:
        gear = Gear(**kw)
    except ConfigError as exc:
        # name the TOML key and the value as written, not the SI attribute
        key = _GEAR_FIELD_KEYS.get(exc.field, exc.field)
        value = t.raw(key, exc.value) if t.has(key) else exc.value
        raise ConfigError(t.field(key), value, exc.expected, exc.hint) from None
    return gear


#: Gear attribute -> the TOML key that sets it
_GEAR_FIELD_KEYS = {"module": "module_mm", "face_width": "face_width_mm", "rim_radius": "rim_radius_mm",
                    "youngs_modulus": "youngs_modulus_gpa", "density": "density_kg_m3"}


def _gear_mass(gear, t: Table | None) -> tuple[float, float]:
    """Mass (kg) and polar inertia (kg m^2): explicit values win over geometry."""
    mass = getattr(gear, "mass")
    inertia = getattr(gear, "polar_inertia")
    if t is not None:
        mass = t.number("mass_kg", mass, positive=True)
        inertia = t.number("inertia_kg_m2", inertia, positive=True)
    return float(mass), float(inertia)


def _pitch_radius(g) -> float:
    return float(g.pitch_radius)


def _base_radius(g) -> float:
    return float(g.base_radius)


def _pressure_angle(g) -> float:
    return float(g.pressure_angle)


# ---- bearings ----------------------------------------------------------

_BEARING_KEYS = {"kind", "n_elements", "pitch_diameter_mm", "element_diameter_mm", "roller_length_mm",
                 "clearance_um", "damping_n_s_m", "inner_groove_radius_mm", "outer_groove_radius_mm",
                 "contact_angle_deg", "stiffness_n_m"}


def _bearing(t: Table):
    """(RollingBearing or None, linear stiffness N/m, damping N s/m)."""
    t.check_keys(_BEARING_KEYS)
    kind = t.string("kind", choices=("roller", "ball", "linear"))
    damping = t.number("damping_n_s_m", 0.0, nonnegative=True)
    if kind == "linear":
        return None, t.number("stiffness_n_m", positive=True), damping
    from planetvib.sim import _bearings as B
    try:
        if kind == "roller":
            rb = B.roller_bearing(n_rollers=t.integer("n_elements", minimum=3),
                                  pitch_diameter=t.number("pitch_diameter_mm", positive=True),
                                  roller_diameter=t.number("element_diameter_mm", positive=True),
                                  roller_length=t.number("roller_length_mm", positive=True),
                                  clearance=t.number("clearance_um", 0.0, nonnegative=True),
                                  damping=damping)
        else:
            rb = B.ball_bearing(n_balls=t.integer("n_elements", minimum=3),
                                pitch_diameter=t.number("pitch_diameter_mm", positive=True),
                                ball_diameter=t.number("element_diameter_mm", positive=True),
                                inner_groove_radius=t.number("inner_groove_radius_mm", positive=True),
                                outer_groove_radius=t.number("outer_groove_radius_mm", positive=True),
                                contact_angle=t.number("contact_angle_deg", 0.0, nonnegative=True),
                                clearance=t.number("clearance_um", 0.0, nonnegative=True),
                                damping=damping)
    except ConfigError as exc:
        raise ConfigError(t.field(exc.field), exc.value, exc.expected, exc.hint) from None
    # a nominal linear stiffness, used only to choose the working flanks
    k_nom = float(B.mean_radial_stiffness(rb, 1000.0))
    return rb, k_nom, damping


# ---- build -------------------------------------------------------------

_MEMBER_KEYS = {"gear", "role", "mass_kg", "inertia_kg_m2", "support", "bearing", "support_stiffness_n_m",
                "torsional_stiffness_n_m_rad", "drive_stiffness_n_m_rad", "support_damping_n_s_m",
                "torsional_damping_n_m_s_rad", "torsional_stiffness_u_n_m"}
_PSET_KEYS = {"name", "gear", "count", "angles_deg", "first_angle_deg", "meshes", "bearing", "names",
              "partner", "side", "mass_kg", "inertia_kg_m2"}
_SYSTEM_KEYS = {"name", "description", "mesh_damping_ratio", "backlash_um", "load_torque_nm",
                "mesh_stiffness_n_m", "mesh_samples"}


def _build(data: dict, source: str, **overrides) -> System:
    """The System a parsed TOML description (and its overrides) describes."""
    data = _apply_overrides(data, overrides)
    root = Table(data, "")
    root.check_keys({"system", "gears", "bearings", "members", "planet_sets", "eccentricity"})
    opts = _system_options(root.table("system"))
    gears_t = root.table("gears")
    gears = {g: _gear(gears_t.table(g), g) for g in gears_t.data}
    bearings = _bearing_tables(root)
    bodies, supports, links, drive_k_given = _central_members(root.table("members"), gears, bearings)
    carrier = _carrier_of(bodies)
    planet_meshes, pp_meshes = _planet_sets(data.get("planet_sets"), gears, bearings, bodies, links, carrier)
    _check_geometry(bodies, planet_meshes, pp_meshes)

    input_body = next(i for i, b in enumerate(bodies) if b.role == "input")
    out = [i for i, b in enumerate(bodies) if b.role == "output"]
    output_body = out[0] if out else -1
    ratios = _kinematics(bodies, carrier, input_body, planet_meshes, pp_meshes)

    mesh_list = _mesh_list(bodies, planet_meshes, pp_meshes)
    tables = _stiffness_tables(mesh_list, bodies, opts["k_const"], opts["samples"])
    supports = _with_drive(supports, bodies, input_body, drive_k_given, tables)
    proto = System(name=opts["name"], description=opts["description"], bodies=tuple(bodies), meshes=(),
                   supports=tuple(supports), bearings=tuple(links), input_body=input_body, output_body=output_body,
                   carrier_body=carrier, load_torque=opts["load"], speed_ratios=ratios,
                   mesh_damping_ratio=opts["zeta_mesh"], source=source, raw=data)
    sysj, forces = _working_flanks(proto, mesh_list, tables, opts["backlash"])
    sysj = _mesh_damping(sysj, opts["zeta_mesh"])
    sysj = _phase_meshes(sysj, forces)
    return dataclasses.replace(sysj, eccentricity_toward=_eccentricity_toward(root, sysj))


def _system_options(st: Table) -> dict:
    """The ``[system]`` table's options, SI."""
    st.check_keys(_SYSTEM_KEYS)
    return dict(name=st.string("name"),
                description=st.string("description", ""),
                zeta_mesh=st.number("mesh_damping_ratio", 0.05, nonnegative=True),
                backlash=st.number("backlash_um", 0.0, nonnegative=True),
                load=st.number("load_torque_nm", 0.0, nonnegative=True),
                k_const=st.number("mesh_stiffness_n_m", None, positive=True),
                samples=st.integer("mesh_samples", 256, minimum=16))


def _bearing_tables(root: Table) -> dict:
    """The ``[bearings]`` tables by name: (RollingBearing or None, k N/m, c N s/m)."""
    if not root.has("bearings"):
        return {}
    bt = root.table("bearings")
    return {b: _bearing(bt.table(b)) for b in bt.data}


def _get_bearing(bearings: dict, t: Table, key: str):
    """The bearing a member or planet set names in ``key``: (name, bearing tuple)."""
    bname = t.string(key)
    if bname not in bearings:
        raise ConfigError(t.field(key), bname, "the name of a [bearings] table",
                          "defined: " + (", ".join(bearings) or "none"))
    return bname, bearings[bname]


def _central_members(mt: Table, gears: dict, bearings: dict):
    """The ``[members]`` tables: their bodies, supports, ground bearings and
    given drive stiffnesses (body index -> N m/rad)."""
    bodies: list[Body] = []
    supports: list[Support] = []
    links: list[BearingLink] = []
    drive_k_given = {}
    for mname in mt.data:
        idx = len(bodies)
        body, support, link, kd = _central_member(mt.table(mname), mname, idx, gears, bearings)
        bodies.append(body)
        if kd is not None:
            drive_k_given[idx] = kd
        if link is not None:
            links.append(link)
        supports.append(support)
    return bodies, supports, links, drive_k_given


def _central_member(t: Table, mname: str, idx: int, gears: dict, bearings: dict):
    """One member's Body, Support, ground BearingLink (or None) and drive stiffness (or None)."""
    t.check_keys(_MEMBER_KEYS)
    role = t.string("role", choices=ROLES)
    gname = t.string("gear", None)
    if gname is not None:
        if gname not in gears:
            raise ConfigError(t.field("gear"), gname, "the name of a [gears] table",
                              "defined: " + ", ".join(gears))
        gear = gears[gname]
        mass, inertia = _gear_mass(gear, t)
    else:
        gear = None
        mass = t.number("mass_kg", positive=True)
        inertia = t.number("inertia_kg_m2", positive=True)
    body = Body(name=mname, kind="central", role=role, mass=mass, inertia=inertia, gear=gear)
    ksup = t.number("support_stiffness_n_m", 0.0, nonnegative=True)
    csup = t.number("support_damping_n_s_m", 0.0, nonnegative=True)
    if t.has("torsional_stiffness_u_n_m"):
        # Lin & Parker give torsional stiffness in N/m of u = r_b theta
        if gear is None:
            raise ConfigError(t.field("torsional_stiffness_u_n_m"), t.raw("torsional_stiffness_u_n_m"),
                              "a member with a gear", "use torsional_stiffness_n_m_rad for the carrier")
        kth = t.number("torsional_stiffness_u_n_m", nonnegative=True) * _base_radius(gear) ** 2
    else:
        kth = t.number("torsional_stiffness_n_m_rad", 0.0, nonnegative=True)
    kd = None
    if role == "input" and t.has("drive_stiffness_n_m_rad"):
        kd = t.number("drive_stiffness_n_m_rad", nonnegative=True)
    cth = t.number("torsional_damping_n_m_s_rad", 0.0, nonnegative=True)
    if role == "grounded" and kth == 0.0:
        raise ConfigError(t.field("torsional_stiffness_n_m_rad"), 0.0, "a stiffness > 0 for a grounded member")
    link = None
    if t.has("bearing"):
        bname, (rb, kb, cb) = _get_bearing(bearings, t, "bearing")
        link = BearingLink(name=f"{mname}.{bname}", inner=idx, outer=-1, bearing=rb, k=kb, c=cb)
    support = Support(body=idx, kx=ksup, ky=ksup, ktheta=kth, cx=csup, cy=csup, ctheta=cth)
    return body, support, link, kd


def _carrier_of(bodies: list[Body]) -> int:
    """Check the members' roles (one input, at most one output, one member
    without a gear) and return the carrier's body index."""
    roles = [b.role for b in bodies]
    for role in ("input",):
        if sum(r == role for r in roles) != 1:
            raise ConfigError("members.*.role", sorted(roles), f"exactly one member with role {role!r}")
    if sum(r == "output" for r in roles) > 1:
        raise ConfigError("members.*.role", sorted(roles), "at most one member with role 'output'")
    carrier = [i for i, b in enumerate(bodies) if b.gear is None]
    if len(carrier) != 1:
        raise ConfigError("members", [b.name for b in bodies], "exactly one member without a gear (the carrier)")
    return carrier[0]


def _planet_sets(psets, gears: dict, bearings: dict, bodies: list[Body], links: list[BearingLink], carrier: int):
    """Place the ``[[planet_sets]]``' planets: appends their bodies and
    bearings, returns the (planet, central member) and (partner planet,
    planet) mesh pairs."""
    if not isinstance(psets, list) or not psets:
        raise ConfigError("planet_sets", psets, "an array of tables [[planet_sets]]")
    member_index = {b.name: i for i, b in enumerate(bodies)}
    set_members: dict[str, list[int]] = {}
    planet_meshes: list[tuple[int, int]] = []  # (planet, central member) pairs
    pp_meshes: list[tuple[int, int]] = []  # (partner planet, planet)
    for k, raw_ps in enumerate(psets):
        t = Table(raw_ps, f"planet_sets[{k}]")
        t.check_keys(_PSET_KEYS)
        sname = t.string("name")
        gname, g = _planet_gear(t, gears)
        count = t.integer("count", minimum=1)
        meshes_with = _planet_meshes_with(t, bodies, member_index)
        partner = t.string("partner", None)
        names = t.strings("names", [f"{sname}{i + 1}" for i in range(count)])
        if len(names) != count:
            raise ConfigError(t.field("names"), names, f"{count} names (one per planet)")
        mass, inertia = _gear_mass(g, t)
        radius = _planet_radius(t, g, meshes_with, bodies, member_index)
        angles = _planet_angles(t, count)
        if partner is not None:
            angles = _partner_angles(t, g, gname, count, radius, meshes_with, partner, set_members, bodies)
        if radius is None:
            raise ConfigError(t.field("meshes"), meshes_with, "at least one central member to mesh with")
        idxs = []
        for i in range(count):
            idx = len(bodies)
            bodies.append(Body(name=names[i], kind="planet", role="planet", mass=mass, inertia=inertia, gear=g,
                               radius=radius, angle=angles[i], planet_set=sname))
            idxs.append(idx)
            for c in meshes_with:
                planet_meshes.append((idx, member_index[c]))
            if partner is not None:
                pp_meshes.append((set_members[partner][i], idx))
            bname, (rb, kb, cb) = _get_bearing(bearings, t, "bearing")
            links.append(BearingLink(name=f"{names[i]}.{bname}", inner=carrier, outer=idx, bearing=rb, k=kb, c=cb,
                                     planet=idx))
        set_members[sname] = idxs
    return planet_meshes, pp_meshes


def _planet_gear(t: Table, gears: dict):
    """A planet set's gear: (name, gear), an external gear of ``[gears]``."""
    gname = t.string("gear")
    if gname not in gears:
        raise ConfigError(t.field("gear"), gname, "the name of a [gears] table", "defined: " + ", ".join(gears))
    g = gears[gname]
    if g.internal:
        raise ConfigError(t.field("gear"), gname, "an external gear for a planet")
    return gname, g


def _planet_meshes_with(t: Table, bodies: list[Body], member_index: dict) -> list[str]:
    """The central members (with a gear) a planet set meshes with."""
    meshes_with = t.strings("meshes", [])
    for c in meshes_with:
        if c not in member_index:
            raise ConfigError(t.field("meshes"), c, "names of [members]", "defined: " + ", ".join(member_index))
        if bodies[member_index[c]].gear is None:
            raise ConfigError(t.field("meshes"), c, "a member with a gear (not the carrier)")
    return meshes_with


def _planet_radius(t: Table, g, meshes_with: list[str], bodies: list[Body], member_index: dict) -> float | None:
    """The planets' centre radius (m) from the first central mesh's centre
    distance, the same for every central mesh; None without a central mesh."""
    if not meshes_with:
        return None
    cg = bodies[member_index[meshes_with[0]]].gear
    radius = (_pitch_radius(cg) - _pitch_radius(g)) if cg.internal else (_pitch_radius(cg) + _pitch_radius(g))
    for c in meshes_with[1:]:
        cg2 = bodies[member_index[c]].gear
        r2 = (_pitch_radius(cg2) - _pitch_radius(g)) if cg2.internal else (_pitch_radius(cg2) + _pitch_radius(g))
        if abs(r2 - radius) > 1e-9 + 1e-6 * radius:
            raise ConfigError(t.field("meshes"), meshes_with,
                              "central gears at the same centre distance from the planet",
                              f"{meshes_with[0]} puts the planet at r = {radius * 1e3:.4f} mm, "
                              f"{c} at r = {r2 * 1e3:.4f} mm: change the tooth counts")
    return radius


def _planet_angles(t: Table, count: int) -> list[float]:
    """The planets' angles on the carrier (rad): as listed, else equally spaced."""
    if t.has("angles_deg"):
        angles = t.numbers("angles_deg")
        if len(angles) != count:
            raise ConfigError(t.field("angles_deg"), t.raw("angles_deg"), f"{count} angles")
        return angles
    first = t.number("first_angle_deg", 0.0)
    return [first + 2 * math.pi * i / count for i in range(count)]


def _partner_angles(t: Table, g, gname: str, count: int, radius: float | None, meshes_with: list[str],
                    partner: str, set_members: dict, bodies: list[Body]) -> list[float]:
    """Angles (rad) of planets that each mesh with a planet of an earlier set
    and with a central gear: the triangle of the three centres."""
    if partner not in set_members:
        raise ConfigError(t.field("partner"), partner, "the name of an earlier planet set",
                          "defined so far: " + (", ".join(set_members) or "none"))
    partners = set_members[partner]
    if len(partners) != count:
        raise ConfigError(t.field("count"), count, f"{len(partners)} (the count of set {partner!r})")
    side = t.integer("side", 1)
    if side not in (-1, 1):
        raise ConfigError(t.field("side"), side, "+1 or -1 (which side of its partner)")
    new_angles = []
    for i, pidx in enumerate(partners):
        pb = bodies[pidx]
        d = _pitch_radius(pb.gear) + _pitch_radius(g)  # external planet-planet mesh
        if radius is None:
            raise ConfigError(t.field("meshes"), meshes_with,
                              "at least one central member", "a planet meshing only a planet is not placed")
        # law of cosines: angle between the two planets seen from the centre
        cosg = (pb.radius ** 2 + radius ** 2 - d ** 2) / (2 * pb.radius * radius)
        if not -1.0 < cosg < 1.0:
            raise ConfigError(t.field("gear"), gname, "a planet that can reach both its partner and its central gear",
                              f"partner at r = {pb.radius * 1e3:.3f} mm, this planet at r = {radius * 1e3:.3f} mm, "
                              f"centre distance {d * 1e3:.3f} mm do not close a triangle")
        new_angles.append(pb.angle + side * math.acos(cosg))
    return new_angles


def _check_geometry(bodies: list[Body], planet_meshes, pp_meshes) -> None:
    """Geometric checks of every mesh and of the planets' clearance."""
    for (pidx, cidx) in planet_meshes:
        _check_pair(bodies[pidx], bodies[cidx])
    for (aidx, bidx) in pp_meshes:
        _check_pair(bodies[aidx], bodies[bidx])
    _check_no_overlap(bodies, pp_meshes)


def _mesh_list(bodies: list[Body], planet_meshes, pp_meshes) -> list[dict]:
    """Every mesh's geometry (:func:`_mesh_geometry`), central meshes first."""
    mesh_list = []
    for (pidx, cidx) in planet_meshes:
        cb = bodies[cidx]
        if cb.gear.internal:
            mesh_list.append(_mesh_geometry(bodies, pidx, cidx, internal=True, kind="ring-planet"))
        else:
            mesh_list.append(_mesh_geometry(bodies, cidx, pidx, internal=False, kind="sun-planet"))
    for (aidx, bidx) in pp_meshes:
        mesh_list.append(_mesh_geometry(bodies, aidx, bidx, internal=False, kind="planet-planet"))
    return mesh_list


def _stiffness_tables(mesh_list: list[dict], bodies: list[Body], k_const: float | None,
                      samples: int) -> list[tuple[np.ndarray, float]]:
    """Each mesh's stiffness table (N/m) and contact ratio: the constant
    stiffness if given, else :func:`mesh_stiffness` (once per gear pair)."""
    stiff_cache: dict[tuple, Any] = {}
    tables = []
    for mg in mesh_list:
        ga, gb = bodies[mg["a"]].gear, bodies[mg["b"]].gear
        if k_const is not None:
            tables.append((np.full(samples, k_const), float("nan")))
            continue
        if isinstance(ga, LumpedGear) or isinstance(gb, LumpedGear):
            raise ConfigError("system.mesh_stiffness_n_m", None, "a constant mesh stiffness",
                              "lumped gears have no geometry to compute it from")
        key = (id(ga), id(gb))
        if key not in stiff_cache:
            from planetvib.sim._stiffness import mesh_stiffness
            stiff_cache[key] = mesh_stiffness(ga, gb, internal=gb.internal, samples=samples)
        ms = stiff_cache[key]
        tables.append((np.asarray(ms.stiffness, float), float(ms.contact_ratio)))
    return tables


def _with_drive(supports: list[Support], bodies: list[Body], input_body: int, drive_k_given: dict,
                tables: list) -> list[Support]:
    """The supports with the input's drive added: a stiff coupling
    (:data:`DRIVE_STIFFNESS_FACTOR`) unless its stiffness is given."""
    kmax = max(float(np.mean(tb[0])) for tb in tables)
    sup2 = []
    for s in supports:
        if s.body == input_body:
            kd = drive_k_given.get(input_body)
            if kd is None:
                rb = _base_radius(bodies[input_body].gear) if bodies[input_body].gear is not None else 0.05
                kd = DRIVE_STIFFNESS_FACTOR * kmax * rb ** 2
            s = dataclasses.replace(s, ktheta=s.ktheta + kd)
        sup2.append(s)
    return sup2


def _working_flanks(proto: System, mesh_list: list[dict], tables: list, backlash: float):
    """The system with its meshes on the working flanks the static load
    chooses, and the mean mesh forces (N): a mesh in tension takes the other
    flank, iterated up to 4 times."""
    flank = [0] * len(mesh_list)
    for _ in range(4):
        meshes = tuple(_make_mesh(mg, tables[j], flank[j], backlash) for j, mg in enumerate(mesh_list))
        sysj = dataclasses.replace(proto, meshes=meshes)
        forces = _linear_mesh_forces(sysj)
        fmax = float(np.max(np.abs(forces)))
        # an unloaded mesh (|F| at round-off level) keeps its flank
        newf = [f ^ (1 if F < -1e-6 * fmax else 0) for f, F in zip(flank, forces)]
        if newf == flank:
            break
        flank = newf
    return sysj, forces


def _mesh_damping(system: System, zeta_mesh: float) -> System:
    """Mesh damping from the damping ratio on the mean stiffness and the
    mesh's equivalent mass (Kahraman & Singh 1991 style)."""
    minv = 1.0 / np.diag(system.mass_matrix())
    meshes = []
    for j, m in enumerate(system.meshes):
        p = system.mesh_projection(j)
        m_eq = 1.0 / float(np.sum(p * p * minv))
        c = 2.0 * zeta_mesh * math.sqrt(m.mean_stiffness * m_eq)
        meshes.append(dataclasses.replace(m, damping=c))
    return dataclasses.replace(system, meshes=tuple(meshes))


def _eccentricity_toward(root: Table, system: System) -> dict:
    """The ``[eccentricity.toward]`` table: planet -> the member its
    eccentricity points at by default (the paper's Fig. 5)."""
    toward = {}
    if not root.has("eccentricity"):
        return toward
    bodies = system.bodies
    et = root.table("eccentricity")
    et.check_keys({"toward"})
    tt = et.table("toward")
    for pname, target in tt.data.items():
        if pname not in [b.name for b in bodies if b.kind == "planet"]:
            raise ConfigError(tt.field(pname), target, "a planet name",
                              "planets: " + ", ".join(b.name for b in bodies if b.kind == "planet"))
        tt.string(pname)
        pi = system.body_index(pname)
        ti = system.body_index(target) if target in [b.name for b in bodies] else -1
        if not any({m.a, m.b} == {pi, ti} for m in system.meshes):
            raise ConfigError(tt.field(pname), target, f"a member that {pname} meshes with",
                              "the eccentricity points along one of the planet's lines of action")
        toward[pname] = target
    return toward


def _check_pair(pa: Body, pb: Body) -> None:
    ga, gb = pa.gear, pb.gear
    if isinstance(ga, LumpedGear) or isinstance(gb, LumpedGear):
        if abs(ga.pressure_angle - gb.pressure_angle) > 1e-12:
            raise ConfigError(f"gears.{gb.name}.pressure_angle_deg", math.degrees(gb.pressure_angle),
                              f"{math.degrees(ga.pressure_angle)} (that of {ga.name})")
        return
    from planetvib.sim._geometry import check_mesh
    ext, other = (ga, gb) if not ga.internal else (gb, ga)
    try:
        check_mesh(ext, other)
    except ConfigError as exc:
        raise ConfigError(f"mesh {pa.name}-{pb.name}: {exc.field}", exc.value, exc.expected, exc.hint) from None


def _check_no_overlap(bodies: list[Body], pp_meshes) -> None:
    """Planets must not overlap each other (tip circles), except meshing pairs."""
    planets = [b for b in bodies if b.kind == "planet"]
    meshing = {frozenset((bodies[a].name, bodies[b].name)) for a, b in pp_meshes}
    for i, p in enumerate(planets):
        for q in planets[i + 1:]:
            if frozenset((p.name, q.name)) in meshing:
                continue
            d = float(np.linalg.norm(p.center - q.center))
            tip = getattr(p.gear, "tip_radius", p.gear.pitch_radius) + getattr(q.gear, "tip_radius", q.gear.pitch_radius)
            if d < tip:
                raise ConfigError(f"planets {p.name} and {q.name}", round(d * 1e3, 3),
                                  f"a centre distance >= {tip * 1e3:.3f} mm (the sum of their tip radii)",
                                  "fewer planets or other tooth counts")


def _kinematics(bodies, carrier, input_body, planet_meshes, pp_meshes) -> np.ndarray:
    """Speed ratios to the input: absolute for central members, relative to
    the carrier for planets (pitch-line rolling without slip, Willis)."""
    nb = len(bodies)
    rows, rhs = [], []

    def r(i):
        return _pitch_radius(bodies[i].gear)

    for (p, c) in planet_meshes:
        row = np.zeros(nb)
        # central gear c relative to the carrier, planet p relative to the carrier
        row[c] += r(c)
        row[carrier] -= r(c)
        row[p] += -r(p) if bodies[c].gear.internal else r(p)
        rows.append(row)
        rhs.append(0.0)
    for (a, b) in pp_meshes:
        row = np.zeros(nb)
        row[a] = r(a)
        row[b] = r(b)
        rows.append(row)
        rhs.append(0.0)
    for i, b in enumerate(bodies):
        if b.role == "grounded":
            row = np.zeros(nb)
            row[i] = 1.0
            rows.append(row)
            rhs.append(0.0)
    row = np.zeros(nb)
    row[input_body] = 1.0
    rows.append(row)
    rhs.append(1.0)
    a = np.array(rows)
    rank = np.linalg.matrix_rank(a)
    if rank < nb:
        raise ConfigError("members.*.role", [f"{b.name}={b.role}" for b in bodies if b.kind == "central"],
                          "roles that fix every speed (one input and enough grounded members)",
                          f"the gear train keeps {nb - rank} free kinematic degree(s) of freedom")
    sol, *_ = np.linalg.lstsq(a, np.array(rhs), rcond=None)
    if np.max(np.abs(a @ sol - rhs)) > 1e-9:
        raise ConfigError("members.*.role", [f"{b.name}={b.role}" for b in bodies if b.kind == "central"],
                          "a gear train that can move", "grounded and input members lock it")
    return sol


def _mesh_geometry(bodies, a: int, b: int, internal: bool, kind: str) -> dict:
    """Pitch point, the two flanks' lines of action and moment arms (carrier frame)."""
    ba, bb = bodies[a], bodies[b]
    ca, cb = ba.center, bb.center
    ra = _pitch_radius(ba.gear)
    alpha = _pressure_angle(ba.gear)
    if internal:
        # ring B is centred at the origin; the pitch point lies beyond the
        # planet centre, on the ray from the ring centre through the planet
        u = ca - cb
    else:
        u = cb - ca
    u = u / np.linalg.norm(u)
    pp = ca + ra * u
    uperp = np.array([-u[1], u[0]])
    n = np.array([math.sin(alpha) * u + math.cos(alpha) * uperp,
                  math.sin(alpha) * u - math.cos(alpha) * uperp])

    def arm(c, nn):
        d = pp - c
        return d[0] * nn[1] - d[1] * nn[0]

    return dict(a=a, b=b, internal=internal, kind=kind, n=n, pitch_point=pp,
                arm_a=np.array([arm(ca, n[0]), arm(ca, n[1])]), arm_b=np.array([arm(cb, n[0]), arm(cb, n[1])]),
                name=f"{ba.name}-{bb.name}")


def _make_mesh(mg: dict, table, flank: int, backlash: float) -> Mesh:
    order = [flank, 1 - flank]
    k, cr = table
    return Mesh(name=mg["name"], kind=mg["kind"], a=mg["a"], b=mg["b"], internal=mg["internal"],
                n=mg["n"][order].copy(), arm_a=mg["arm_a"][order].copy(), arm_b=mg["arm_b"][order].copy(),
                pitch_point=mg["pitch_point"], stiffness=np.asarray(k, float), backlash=backlash,
                contact_ratio=cr)


def external_load(system: System, input_speed: float = 0.0, load_torque: float | None = None) -> np.ndarray:
    """Constant generalised force vector, shape (n_dof,): the output's load
    torque (N m, resisting its nominal rotation) and the planets' centripetal
    load m r Omega_c^2 (N) at ``input_speed`` (rad/s)."""
    f = np.zeros(system.n_dof)
    t = system.load_torque if load_torque is None else load_torque
    if system.output_body >= 0 and t:
        sgn = np.sign(system.speed_ratios[system.output_body]) or 1.0
        f[3 * system.output_body + 2] -= sgn * t
    oc = system.carrier_speed(input_speed) if input_speed else 0.0
    for i in system.planets:
        b = system.bodies[i]
        f[3 * i] += b.mass * b.radius * oc ** 2
    return f


def _linear_mesh_forces(system: System) -> np.ndarray:
    """Mean mesh forces (N, positive = working flank compressed) of the linear
    model under the nominal load."""
    k = system.stiffness_matrix()
    f = external_load(system)
    if not np.any(f):
        f = external_load(system, load_torque=1.0)
    if np.linalg.cond(k) > 1e12:
        # a torsionally free input (Lin & Parker's k_su = 0) leaves a rigid-body
        # mode: choose the flanks as if the input were held by a stiff drive
        i = 3 * system.input_body + 2
        kmax = max(m.mean_stiffness for m in system.meshes)
        rb = _base_radius(system.bodies[system.input_body].gear)
        k = k.copy()
        k[i, i] += DRIVE_STIFFNESS_FACTOR * kmax * rb ** 2
    q = np.linalg.solve(k, f)
    return np.array([m.mean_stiffness * (system.mesh_projection(j) @ q) for j, m in enumerate(system.meshes)])


def _phase_meshes(system: System, forces: np.ndarray) -> System:
    """Mesh phases at t = 0 from the gears' tooth positions (Parker & Lin
    2004, J. Mech. Des. 126:365), generalised to any gear graph.

    For mesh j on gear X with tooth count z, pitch point at angle phi_j seen
    from X's centre, tooth 0 at angle Theta_X and the loaded flank on side
    tau (+1: the flank lies at +beta from its tooth's centre line, beta the
    half tooth angle at the pitch circle), the mesh phase is

        phase_j = frac( s z (Theta_X - phi_j + tau beta) / (2 pi) ),

    s = sign of X's rotation relative to the frame the pitch point is fixed
    in, so that the phase grows with time.  Phase 0 means a loaded flank of X
    at the pitch point, the convention of :func:`mesh_stiffness`.  The first
    gear reached fixes its own orientation (Theta = 0); each further gear is
    oriented by its first mesh; a mesh whose two gears are both oriented
    already must give the same phase from either, or the set cannot be
    assembled.  Gears with no tooth count (lumped) get phase 0 everywhere.
    """
    if any(getattr(b.gear, "teeth", None) is None for b in system.bodies if b.gear is not None):
        return system
    phase = _mesh_phases(system, forces)
    out = []
    for j, m in enumerate(system.meshes):
        k = m.stiffness
        # Orient the table: mesh_stiffness tabulates along the line of action
        # from gear A's root toward its tip, the path when A drives.  When A is
        # driven the contact runs the other way: mirror about the pitch point.
        torque_a = -m.arm_a[0] * (forces[j] if forces[j] != 0 else 1.0)
        a_drives = torque_a * _relative_rate(system, m.a) < 0
        if not a_drives:
            k = np.roll(k[::-1], 1)
        out.append(dataclasses.replace(m, phase0=float(phase[j]), stiffness=k))
    return dataclasses.replace(system, meshes=tuple(out))


def _mesh_phases(system: System, forces: np.ndarray) -> list[float]:
    """Each mesh's phase at t = 0 (see :func:`_phase_meshes`): orient the
    gears one mesh at a time from the input member's gear outward."""
    bodies = system.bodies
    meshes = list(system.meshes)
    theta: dict[int, float] = {}
    phase = [None] * len(meshes)
    # start from the input member's gear, then sweep until all meshes are phased
    start = system.input_body if bodies[system.input_body].gear is not None else meshes[0].b
    theta[start] = 0.0
    for _ in range(len(meshes) + 1):
        progress = False
        for j, m in enumerate(meshes):
            ia, ib = m.a, m.b
            if ia in theta and ib in theta:
                pa = _phase_from(system, forces, j, ia, theta[ia])
                pb = _phase_from(system, forces, j, ib, theta[ib])
                d = (pa - pb + 0.5) % 1.0 - 0.5
                if abs(d) > 1e-6:
                    raise ConfigError(f"mesh {m.name}", round(d, 6), "the same mesh phase from both gears (0)",
                                      "the planets cannot be assembled at these angles: check the tooth counts "
                                      "(for equally spaced planets (z_sun + z_ring) / N must be an integer) "
                                      "or the planet angles")
                if phase[j] is None:
                    phase[j] = pa
                    progress = True
            elif ia in theta or ib in theta:
                known, other = (ia, ib) if ia in theta else (ib, ia)
                ph = _phase_from(system, forces, j, known, theta[known])
                theta[other] = _orientation(system, forces, j, other, ph)
                phase[j] = ph
                progress = True
        if not progress:
            break
    if any(p is None for p in phase):
        raise ConfigError("planet_sets", [m.name for j, m in enumerate(meshes) if phase[j] is None],
                          "meshes connected to the input member")
    return phase


def _relative_rate(system: System, i: int) -> float:
    """Speed ratio of body i relative to the carrier frame (planet ratios are relative already)."""
    ratios = system.speed_ratios
    return ratios[i] - (ratios[system.carrier_body] if system.bodies[i].kind == "central" else 0.0)


def _flank_side(system: System, forces: np.ndarray, j: int, i: int) -> float:
    """tau for gear i in mesh j: from the torque the mesh force puts on it."""
    m = system.meshes[j]
    torque = -m.arm_a[0] if i == m.a else m.arm_b[0]
    f = forces[j] if abs(forces[j]) > 0 else 1.0
    return -1.0 if torque * f > 0 else 1.0


def _half_tooth_angle(gear) -> float:
    """beta, the half tooth angle at the pitch circle (standard teeth), rad."""
    return math.pi / (2.0 * gear.teeth)


def _pitch_angle(system: System, j: int, i: int) -> float:
    """phi_j, the angle of mesh j's pitch point seen from body i's centre, rad."""
    d = system.meshes[j].pitch_point - system.bodies[i].center
    return math.atan2(d[1], d[0])


def _phase_from(system: System, forces: np.ndarray, j: int, i: int, theta: float) -> float:
    """Phase of mesh j given Theta_X = ``theta`` of its gear i."""
    g = system.bodies[i].gear
    s = 1.0 if _relative_rate(system, i) >= 0 else -1.0
    return (s * g.teeth * (theta - _pitch_angle(system, j, i) + _flank_side(system, forces, j, i)
                           * _half_tooth_angle(g)) / (2 * math.pi)) % 1.0


def _orientation(system: System, forces: np.ndarray, j: int, i: int, phase: float) -> float:
    """Theta_X at t = 0 that gives mesh j the phase ``phase`` on gear i."""
    g = system.bodies[i].gear
    s = 1.0 if _relative_rate(system, i) >= 0 else -1.0
    return (s * phase * 2 * math.pi / g.teeth + _pitch_angle(system, j, i)
            - _flank_side(system, forces, j, i) * _half_tooth_angle(g))
