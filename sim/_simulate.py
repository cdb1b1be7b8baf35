"""Dynamic simulation: pack a System for the numba kernels, choose the step,
integrate, and hand the result to the sensor model.

The equations of motion are those of :mod:`planetvib.sim._system` (meshes
along their lines of action with time-varying stiffness, contact loss and
back-side contact; planet eccentricity as a displacement excitation of every
mesh the planet takes part in, the paper's Eqs. 21-22 generalised to any
line of action; rolling bearings with clearance; linear supports; the input
held at its speed by a stiff drive; a load torque on the output), integrated
about the nominal rigid-body motion with the fixed-step velocity Verlet
kernel of :mod:`planetvib.sim._kernels` (classical fourth-order Runge-Kutta
is the reference the tests check it against).  The shaft encoders
(:mod:`planetvib.sim._encoder`) take each encoder member's angle and
angular velocity at every step.
"""
from __future__ import annotations

import functools
import math
import time as _time
import warnings
from dataclasses import dataclass, field

import numpy as np

from planetvib import vocab
from planetvib._version import __version__
from planetvib.errors import ConfigError
from planetvib.labels import severity
from planetvib.sim import _kernels
from planetvib.sim._kernels import Packed, Recorder
from planetvib.sim._accelerometer import rigid_channels, rim_radius, transfer_path_channels
from planetvib.sim._encoder import MIN_TICKS_PER_EDGE, EncoderSpec, encoder_tracks, resolve_encoder_members
from planetvib.sim._modal import linearised_stiffness, static_equilibrium
from planetvib.sim._patterns import pattern_labels
from planetvib.sim._scenario import Scenario
from planetvib.sim._system import System, external_load, load_preset

#: Accuracy target of the step: omega_max * dt <= STEP_OMEGA_DT, with
#: omega_max the highest natural frequency of the linearised model (rad/s).
#: Velocity Verlet is stable to omega dt = 2 and its relative phase error
#: per period on that mode is (omega dt)^2 / 24 = 0.17 % at 0.2.  Chosen by
#: the step-halving study (bench/convergence.py): at 0.2 halving the step
#: changes the ring-2 signals by well under 1 % without contact loss.
STEP_OMEGA_DT = 0.2
#: At most this fraction of a mesh period per step, so that the tabulated
#: stiffness (and the contact-ratio jumps in it) is resolved.
STEP_MESH_FRACTION = 1.0 / 40.0


def pack_system(system: System, *, input_speed: float, load_torque: float | None = None,
                eccentricity: np.ndarray | None = None, phase: np.ndarray | None = None,
                constant_stiffness: bool = False, bearing_tables: bool = True) -> Packed:
    """Arrays for the kernels at one operating point (SI).

    Parameters
    ----------
    input_speed : float
        rad/s.
    load_torque : float, optional
        N m; default the system's.
    eccentricity : ndarray, shape (n_planets,), optional
        m, per planet in the order of ``system.planets``; default zero.
    phase : ndarray, shape (n_planets,), optional
        rad, initial angle of each planet's eccentricity vector in the
        carrier frame; default the preset's directions.
    constant_stiffness : bool
        Every mesh at its mean stiffness (for tests against the linear model).
    bearing_tables : bool
        Interpolate the rolling-element sums in precomputed force tables
        (:func:`_kernels.rolling_force_table`, relative error below 1e-4 of
        the force, see ``tests/test_simulate.py``) instead of summing the
        elements at every evaluation.
    """
    ecc, ph = _planet_excitation(system, eccentricity, phase)
    speeds = system.speed_ratios * input_speed
    omega_c = float(speeds[system.carrier_body])
    pl_w = np.array([speeds[b] for b in system.planets])
    meshes = _pack_meshes(system, input_speed, constant_stiffness)
    bearings = _pack_bearings(system, speeds, bearing_tables)
    sup_k, sup_c = _pack_supports(system)
    f_const = external_load(system, input_speed, load_torque)
    minv = 1.0 / np.diag(system.mass_matrix())
    return Packed(minv=minv, omega_c=omega_c, **meshes, pl_e=ecc, pl_eps=ph, pl_w=pl_w, **bearings, sup_k=sup_k,
                  sup_c=sup_c, f_const=f_const)


def _planet_excitation(system: System, eccentricity: np.ndarray | None,
                       phase: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
    """The planets' eccentricities (m) and their angles (rad), checked: one per planet."""
    planets = system.planets
    npl = len(planets)
    ecc = np.zeros(npl) if eccentricity is None else np.asarray(eccentricity, float)
    if ecc.shape != (npl,):
        raise ConfigError("eccentricity", list(np.atleast_1d(ecc)), f"{npl} values, one per planet")
    if phase is None:
        ph = np.array([system.eccentricity_direction(b) for b in planets])
    else:
        ph = np.asarray(phase, float)
        if ph.shape != (npl,):
            raise ConfigError("phase", list(np.atleast_1d(ph)), f"{npl} values, one per planet")
    return ecc, ph


def _pack_meshes(system: System, input_speed: float, constant_stiffness: bool) -> dict[str, np.ndarray]:
    """The ``mesh_*`` fields of :class:`Packed`: bodies, line-of-action
    coefficients, stiffness tables, phases, frequencies, damping, backlash."""
    pl_index = {b: i for i, b in enumerate(system.planets)}
    nm = len(system.meshes)
    ns = len(system.meshes[0].stiffness)
    out = dict(mesh_body=np.zeros((nm, 2), np.int64), mesh_central=np.zeros((nm, 2), np.int64),
               mesh_coef=np.zeros((nm, 2, 2, 3)), mesh_exc=-np.ones((nm, 2), np.int64), mesh_n=np.zeros((nm, 2, 2)),
               mesh_table=np.zeros((nm, ns)), mesh_phase0=np.zeros(nm), mesh_freq=np.zeros(nm), mesh_c=np.zeros(nm),
               mesh_backlash=np.zeros(nm))
    for j, m in enumerate(system.meshes):
        if len(m.stiffness) != ns:
            raise ConfigError("mesh_samples", len(m.stiffness), f"{ns} samples for every mesh")
        for side, body in ((_kernels.SIDE_A, m.a), (_kernels.SIDE_B, m.b)):
            out["mesh_body"][j, side] = body
            bd = system.bodies[body]
            out["mesh_central"][j, side] = 1 if bd.kind == "central" else 0
            if bd.kind == "planet":
                out["mesh_exc"][j, side] = pl_index[body]
            _mesh_side_coefficients(out["mesh_coef"][j, :, side], m, side, bd)
        out["mesh_n"][j] = m.n
        out["mesh_table"][j] = m.mean_stiffness if constant_stiffness else m.stiffness
        out["mesh_phase0"][j] = m.phase0
        out["mesh_freq"][j] = system.mesh_frequency(j, input_speed)
        out["mesh_c"][j] = m.damping
        out["mesh_backlash"][j] = m.backlash
    return out


def _mesh_side_coefficients(coef: np.ndarray, m, side: int, bd) -> None:
    """Fill ``coef`` (shape (2 flanks, 3)) with one side's projection of a
    mesh's deflection: its x|zeta and y|eta coefficients and its moment arm."""
    sign = 1.0 if side == _kernels.SIDE_A else -1.0
    for fl in (_kernels.FLANK_WORK, _kernels.FLANK_BACK):
        n = m.n[fl]
        if bd.kind == "planet":
            er = np.array([math.cos(bd.angle), math.sin(bd.angle)])
            et = np.array([-math.sin(bd.angle), math.cos(bd.angle)])
            c0, c1 = sign * float(n @ er), sign * float(n @ et)
        else:
            c0, c1 = sign * n[0], sign * n[1]
        coef[fl, _kernels.MC_X] = c0
        coef[fl, _kernels.MC_Y] = c1
        arm = m.arm_a[fl] if side == _kernels.SIDE_A else -m.arm_b[fl]
        coef[fl, _kernels.MC_ARM] = arm


def _pack_bearings(system: System, speeds: np.ndarray, bearing_tables: bool) -> dict[str, np.ndarray]:
    """The ``br_*`` fields of :class:`Packed`: each bearing's bodies, law,
    cage speed and element angles, and the force tables they share."""
    nb = len(system.bearings)
    zmax = max([bl.bearing.n_elements for bl in system.bearings if bl.bearing is not None] + [1])
    br_int = np.zeros((nb, _kernels.BI_COLS), np.int64)
    tables: list[np.ndarray] = []
    table_of: dict = {}
    br_real = np.zeros((nb, _kernels.BR_COLS))
    br_cos = np.zeros((nb, zmax))
    br_sin = np.zeros((nb, zmax))
    for j, bl in enumerate(system.bearings):
        pl = system.bodies[bl.planet] if bl.planet >= 0 else None
        ang = pl.angle if pl else 0.0
        rad = pl.radius if pl else 0.0
        br_int[j, _kernels.BI_INNER] = bl.inner
        br_int[j, _kernels.BI_OUTER] = bl.outer
        br_int[j, _kernels.BI_PLANET] = bl.planet
        br_real[j, _kernels.BR_PLANET_COS] = math.cos(ang)
        br_real[j, _kernels.BR_PLANET_SIN] = math.sin(ang)
        br_real[j, _kernels.BR_PLANET_RADIUS] = rad
        if bl.bearing is not None:
            _pack_rolling_bearing(br_int[j], br_real[j], br_cos[j], br_sin[j], bl, pl, speeds,
                                  tables if bearing_tables else None, table_of)
        else:
            _pack_linear_bearing(br_int[j], br_real[j], bl)
    return dict(br_int=br_int, br_real=br_real, br_cos=br_cos, br_sin=br_sin,
                br_tab=np.array(tables) if tables else np.zeros((1, 2, 2, 2)))


def _pack_rolling_bearing(bi: np.ndarray, br: np.ndarray, bcos: np.ndarray, bsin: np.ndarray, bl, pl,
                          speeds: np.ndarray, tables: list | None, table_of: dict) -> None:
    """Fill one rolling bearing's rows; its force table is added to ``tables``
    (shared by identical bearings) unless ``tables`` is None."""
    rb = bl.bearing
    from planetvib.sim._bearings import cage_speed
    if pl is not None:
        # inner ring on the pin (turns with the carrier frame), outer
        # ring in the planet: relative speed = planet speed to carrier
        wc = cage_speed(rb, inner_speed=0.0, outer_speed=float(speeds[bl.planet]))
    else:
        wc = cage_speed(rb, inner_speed=float(speeds[bl.inner]), outer_speed=0.0)
    kind = _kernels.exponent_kind(rb.exponent)
    key = (rb.n_elements, rb.clearance, rb.contact_stiffness, rb.exponent, math.cos(rb.contact_angle))
    if tables is not None and key not in table_of:
        tab, h = _bearing_table(*key)
        table_of[key] = (len(tables), h)
        tables.append(tab)
    ti, h = table_of.get(key, (-1, 0.0))
    bi[_kernels.BI_KIND] = kind
    bi[_kernels.BI_N_EL] = rb.n_elements
    bi[_kernels.BI_TABLE] = ti
    br[_kernels.BR_K] = rb.contact_stiffness
    br[_kernels.BR_EXPONENT] = rb.exponent
    br[_kernels.BR_CLEARANCE] = rb.clearance
    br[_kernels.BR_COS_ALPHA] = math.cos(rb.contact_angle)
    br[_kernels.BR_DAMPING] = rb.damping
    br[_kernels.BR_CAGE_SPEED] = wc
    br[_kernels.BR_TABLE_STEP] = h
    z = rb.n_elements
    off = 2 * np.pi * np.arange(z) / z
    bcos[:z] = np.cos(off)
    bsin[:z] = np.sin(off)


def _pack_linear_bearing(bi: np.ndarray, br: np.ndarray, bl) -> None:
    """Fill one linear bearing's rows (stiffness ``k``, damping ``c``)."""
    bi[_kernels.BI_KIND] = _kernels.KIND_LINEAR
    bi[_kernels.BI_N_EL] = 0
    bi[_kernels.BI_TABLE] = -1
    br[_kernels.BR_K] = bl.k
    br[_kernels.BR_EXPONENT] = 1.0
    br[_kernels.BR_CLEARANCE] = 0.0
    br[_kernels.BR_COS_ALPHA] = 1.0
    br[_kernels.BR_DAMPING] = bl.c
    br[_kernels.BR_CAGE_SPEED] = 0.0
    br[_kernels.BR_TABLE_STEP] = 0.0


def _pack_supports(system: System) -> tuple[np.ndarray, np.ndarray]:
    """Per-DOF support stiffness and damping to ground, shape (n_dof,) each."""
    n = system.n_dof
    sup_k = np.zeros(n)
    sup_c = np.zeros(n)
    for s in system.supports:
        i = 3 * s.body
        sup_k[i:i + 3] += (s.kx, s.ky, s.ktheta)
        sup_c[i:i + 3] += (s.cx, s.cy, s.ctheta)
    return sup_k, sup_c


#: Deflection range beyond the clearance that the bearing force tables cover,
#: m: the paper preset's planet bearings deflect ~5 um beyond it under the
#: nominal load; beyond the table the exact sum is used.
BEARING_TABLE_SPAN = 60e-6


@functools.lru_cache(maxsize=16)
def _bearing_table(n_el, clearance, kn, exponent, cos_alpha):
    return _kernels.bearing_table(n_el=n_el, clearance=clearance, kn=kn, exponent=exponent, cos_alpha=cos_alpha,
                                  span=BEARING_TABLE_SPAN)


def highest_frequency(system: System, *, input_speed: float, load_torque: float | None = None,
                      q_static: np.ndarray | None = None) -> float:
    """Highest natural frequency (Hz) of the linearised model at the operating
    point (``q_static``: its static deflection, if already known)."""
    import scipy.linalg
    k = linearised_stiffness(system, input_speed=input_speed, load_torque=load_torque, q_static=q_static)
    lam = scipy.linalg.eigh(k, system.mass_matrix(), eigvals_only=True)
    return float(math.sqrt(max(lam.max(), 0.0)) / (2 * math.pi))


def choose_steps_per_sample(system: System, *, input_speed: float, sample_rate: float,
                            load_torque: float | None = None, q_static: np.ndarray | None = None) -> int:
    """Integrator steps per output sample so that omega_max dt <= STEP_OMEGA_DT
    and dt <= STEP_MESH_FRACTION of the shortest mesh period."""
    fmax = highest_frequency(system, input_speed=input_speed, load_torque=load_torque, q_static=q_static)
    fmesh = max(system.mesh_frequency(j, input_speed) for j in range(len(system.meshes)))
    dt = min(STEP_OMEGA_DT / (2 * math.pi * fmax), STEP_MESH_FRACTION / max(fmesh, 1e-9))
    return max(1, int(math.ceil(1.0 / (sample_rate * dt))))


@dataclass
class RawResponse:
    """Integrator-rate output.

    Attributes
    ----------
    t : ndarray, shape (n_rec,)
        s, the time of each recorded step (its start).
    acc, q, v : ndarray, shape (n_rec, len(dofs))
        Accelerations (m/s^2, rad/s^2), displacements (m, rad) and
        velocities (m/s, rad/s) of the recorded DOFs at ``t``, about the
        nominal rigid-body motion (a member's angle is its nominal speed
        times ``t`` plus ``q``, its speed the nominal speed plus ``v``).
        ``q`` and ``v`` are the integrator's own state at the start of each
        step (recording them does not change the trajectory), so a cubic
        Hermite interpolation of (q, v) between two records follows the
        motion inside a step.
    dofs : ndarray of int, shape (n_dofs,)
    dt : float
        s, the step.
    mesh_force : ndarray, shape (ceil(n_rec / force_stride), n_meshes, 2)
        N, the working- and back-flank contact forces every
        ``force_stride``-th record (empty if 0).
    q_end, v_end : ndarray, shape (n_dof,)
        The state after the last step.
    wall_s : float
        Wall-clock time of the integration, s.
    """

    t: np.ndarray
    acc: np.ndarray
    q: np.ndarray
    v: np.ndarray
    dofs: np.ndarray
    dt: float
    mesh_force: np.ndarray
    force_stride: int
    q_end: np.ndarray
    v_end: np.ndarray
    wall_s: float


def integrate(packed: Packed, *, q0: np.ndarray, v0: np.ndarray, dt: float, n_steps: int, record_from: int,
              dofs: np.ndarray, force_stride: int = 0, progress: bool = False, chunks: int = 50,
              align: int = 1, desc: str = "simulating", scheme: str = "verlet") -> RawResponse:
    """Run the kernel of ``scheme`` (``"verlet"``, the default, or
    ``"rk4"``) for ``n_steps`` steps of ``dt`` s from (q0, v0) at t = 0,
    recording the DOFs ``dofs`` from step ``record_from`` on, in chunks (for
    the progress bar; the chunks continue the same state exactly)."""
    dofs = np.asarray(dofs, np.int64)
    if scheme not in ("verlet", "rk4"):
        raise ConfigError("scheme", scheme, "'verlet' or 'rk4'")
    if scheme == "verlet":
        packed = packed.step_averaged(dt)
    n_rec = n_steps - record_from
    acc = np.zeros((n_rec, len(dofs)))
    qrec = np.zeros((n_rec, len(dofs)))
    vrec = np.zeros((n_rec, len(dofs)))
    nm = packed.mesh_body.shape[0]
    nf = (n_rec + force_stride - 1) // force_stride if force_stride > 0 else 0
    mforce = np.zeros((max(nf, 1), nm, 2))
    q = np.array(q0, float)
    v = np.array(v0, float)
    bar = None
    if progress:
        from tqdm.auto import tqdm
        bar = tqdm(total=n_steps, unit="s", unit_scale=dt, desc=desc, leave=False,
                   bar_format="{l_bar}{bar}| {n:.2f}/{total:.2f} s simulated [{elapsed}<{remaining}]")
    # chunk edges on multiples of ``align`` steps keep the force grid aligned
    if force_stride > 0:
        align = force_stride * max(1, align // force_stride)
    n_al = n_steps // align
    # a chunk restarts the kernel (scratch arrays, exact angles): keep chunks
    # long enough (>= 50 000 steps) that this costs nothing measurable
    chunks = max(1, min(chunks, n_steps // 50_000))
    edges = (np.linspace(0, n_al, max(1, min(chunks, n_al)) + 1).astype(int) * align)
    edges[-1] = n_steps
    t_wall = _time.perf_counter()
    for s0, s1 in zip(edges[:-1], edges[1:]):
        if s1 <= s0:
            continue
        # a chunk records into views of the full arrays
        r0 = max(s0 - record_from, 0)
        r1 = max(s1 - record_from, 0)
        sub_start = max(record_from - s0, 0)
        f_off = r0 // force_stride if force_stride > 0 else 0
        rec = Recorder(start=sub_start, dof=dofs, out_q=qrec[r0:r1], out_v=vrec[r0:r1], out_acc=acc[r0:r1],
                       out_force=mforce[f_off:], force_stride=force_stride)
        kern = _kernels.integrate_verlet if scheme == "verlet" else _kernels.integrate_rk4
        q, v = kern(q, v, s0 * dt, dt, s1 - s0, packed, rec)
        if bar is not None:
            bar.update(s1 - s0)
    wall = _time.perf_counter() - t_wall
    if bar is not None:
        bar.close()
    t = (record_from + np.arange(n_rec)) * dt
    return RawResponse(t=t, acc=acc, q=qrec, v=vrec, dofs=dofs, dt=dt, mesh_force=mforce[:nf],
                       force_stride=force_stride, q_end=q, v_end=v, wall_s=wall)


@dataclass
class Simulation:
    """A simulated run as the sensor records it.

    Attributes
    ----------
    scenario : Scenario
    samples : ndarray, shape (n, 3 + 2 k)
        ``<member>.alpha_z`` (rad/s^2), ``<member>.ax``, ``<member>.ay``
        (m/s^2, fixed frame) of the sensor member at ``sample_rate``, then
        per positioned accelerometer (``scenario.accelerometers_deg``, k of
        them) ``<member>.tan<deg>`` and ``<member>.rad<deg>`` (m/s^2).
    channels, units : list of str
    sample_rate : float
        Hz.
    tacho : ndarray, shape (n,)
        Once-per-revolution pulse train of the input member, V.
    labels : dict
        Everything a detector may learn from (docs/design.md, "Recording").
    raw : RawResponse
        Integrator-rate response (before the sensor).
    steps_per_sample : int
    encoders : dict of str to EncoderTrack
        The shaft encoders' edge times (``planetvib.sim._encoder``), by
        encoder name; empty for a scenario without encoders.
    encoder_wall_s : float
        Wall time spent making the encoder edges, s (``bench/sim_speed.py``
        reports its share of the run).

    Examples
    --------
    A short run of the single-stage preset at 20 rad/s (mesh frequency 50 Hz,
    so 200 Hz is enough): the sensor member is the grounded ring.

    >>> from planetvib.sim import Scenario, simulate
    >>> run = simulate(Scenario(preset="single_stage", speed_rad_s=20.0, eccentricity_um=20.0,
    ...                         duration_s=0.05, transient_s=0.0, sample_rate_hz=200.0))
    >>> run.channels, run.units
    (['ring.alpha_z', 'ring.ax', 'ring.ay'], ['rad/s^2', 'm/s^2', 'm/s^2'])
    >>> run.time[:3], run.channel("ring.alpha_z").shape, run.tacho.shape
    (array([0.   , 0.005, 0.01 ]), (10,), (10,))
    >>> run.steps_per_sample, run.raw.t.shape, list(run.encoders)
    (3886, (38860,), ['sun', 'carrier'])
    """

    scenario: Scenario
    samples: np.ndarray
    channels: list
    units: list
    sample_rate: float
    tacho: np.ndarray
    labels: dict
    raw: RawResponse
    steps_per_sample: int
    system: System = field(repr=False)
    encoders: dict = field(default_factory=dict)
    encoder_wall_s: float = 0.0

    @property
    def time(self) -> np.ndarray:
        return np.arange(self.samples.shape[0]) / self.sample_rate

    def channel(self, name: str) -> np.ndarray:
        if name not in self.channels:
            raise ConfigError("channel", name, "one of " + ", ".join(self.channels))
        return self.samples[:, self.channels.index(name)]


def sensor_member(system: System) -> int:
    """The member whose vibration is recorded: the preset's
    ``system.sensor_member``, else the first grounded member."""
    name = system.raw.get("system", {}).get("sensor_member")
    if name:
        return system.body_index(name)
    for i, b in enumerate(system.bodies):
        if b.role == "grounded":
            return i
    return 0


def planet_arrays(system: System, scenario: Scenario) -> tuple[np.ndarray, np.ndarray]:
    """Per-planet eccentricity (m) and initial phase (rad) of a scenario.

    Examples
    --------
    Every planet at the scenario's level in the preset's directions, or each
    planet given its own:

    >>> import numpy as np
    >>> from planetvib.sim import Scenario, load_preset, planet_arrays
    >>> s = load_preset("single_stage")
    >>> ecc, phase = planet_arrays(s, Scenario(preset="single_stage", eccentricity_um=20.0))
    >>> ecc * 1e6, np.round(np.degrees(phase), 3)
    (array([20., 20., 20.]), array([-110.,   10.,  130.]))
    >>> ecc, phase = planet_arrays(s, Scenario(preset="single_stage", planet_eccentricity_um=(20.0, 0.0, 0.0),
    ...                                        planet_phase_deg=(0.0, 90.0, 180.0)))
    >>> ecc * 1e6, np.round(np.degrees(phase), 3)
    (array([20.,  0.,  0.]), array([  0.,  90., 180.]))
    """
    planets = system.planets
    npl = len(planets)
    if scenario.planet_eccentricity_um is None:
        ecc = np.full(npl, scenario.eccentricity_um * 1e-6)
    else:
        if len(scenario.planet_eccentricity_um) != npl:
            raise ConfigError("planet_eccentricity_um", list(scenario.planet_eccentricity_um),
                              f"{npl} values, one per planet ({', '.join(system.bodies[p].name for p in planets)})")
        ecc = np.array(scenario.planet_eccentricity_um, float) * 1e-6
    if scenario.planet_phase_deg is None:
        ph = np.array([system.eccentricity_direction(b) for b in planets])
    else:
        if len(scenario.planet_phase_deg) != npl:
            raise ConfigError("planet_phase_deg", list(scenario.planet_phase_deg), f"{npl} values, one per planet")
        ph = np.radians(np.array(scenario.planet_phase_deg, float))
    return ecc, ph


def simulate(scenario: Scenario, *, system: System | None = None, progress: bool = False,
             record_forces: bool = False, scheme: str = "verlet") -> Simulation:
    """Simulate one run and pass it through the sensor model.

    Parameters
    ----------
    scenario : Scenario
    system : System, optional
        An already loaded system (must be the scenario's preset); saves the
        loading time in sweeps.
    progress : bool
        Show a tqdm progress bar.
    record_forces : bool
        Keep the mesh forces (every output sample) in ``raw.mesh_force``.

    Returns
    -------
    Simulation

    Examples
    --------
    50 ms of the paper preset at its default 121 rad/s with every planet 20 µm
    eccentric.  The mesh frequency is 899 Hz: a rate below twice it is
    refused, one below 2.56 times it (2301 Hz) draws a warning, so 2560 Hz is
    the lowest usual analyser rate.

    >>> from planetvib.sim import Scenario, simulate
    >>> sc = Scenario(eccentricity_um=20.0, duration_s=0.05, transient_s=0.05, sample_rate_hz=2560.0)
    >>> run = simulate(sc)
    >>> run.samples.shape, run.channels, list(run.encoders)
    ((128, 3), ['ring2.alpha_z', 'ring2.ax', 'ring2.ay'], ['ring1', 'sun'])
    >>> run.labels["severity"], round(run.labels["mesh_hz"], 2)
    ('mild', 898.69)
    >>> [round(float((run.channel(c) ** 2).mean() ** 0.5), 1) for c in run.channels]   # RMS
    [20.3, 3.0, 2.7]
    >>> simulate(sc.replace(sample_rate_hz=1000.0), system=run.system)
    Traceback (most recent call last):
    ...
    planetvib.errors.ConfigError: sample_rate_hz: got 1000.0, expected >= 2300.66 Hz (2.56 x the mesh frequency, ...
    """
    from planetvib.sim._sensor import sensor_output

    if system is None:
        kw = {"planets": scenario.planets} if scenario.planets else {}
        system = load_preset(scenario.preset, **kw)
    speed = scenario.speed_rad_s
    load = scenario.load_nm
    ecc, ph = planet_arrays(system, scenario)
    specs = encoder_specs(system, scenario)
    fs = scenario.sample_rate_hz
    check_sample_rate(system, scenario)
    # the static deflection is both the start of the run and the point the
    # step is chosen at: solve it once
    q0 = static_equilibrium(system, input_speed=speed, load_torque=load)
    m = scenario.steps_per_sample or choose_steps_per_sample(system, input_speed=speed, sample_rate=fs,
                                                             load_torque=load, q_static=q0)
    dt = 1.0 / (fs * m)
    packed = pack_system(system, input_speed=speed, load_torque=load, eccentricity=ecc, phase=ph)
    n_rec = int(round(scenario.duration_s * fs)) * m
    n_tr = int(round(scenario.transient_s * fs)) * m
    sm = sensor_member(system)
    # the sensor member's rotation and translations, the input's rotation (the
    # tachometer), then each encoder member's rotation (q and v at every step)
    dofs = np.array([3 * sm + 2, 3 * sm, 3 * sm + 1, 3 * system.input_body + 2]
                    + [3 * system.body_index(s.member) + 2 for s in specs])
    # a transfer path needs the mesh forces at every step (they are decimated like the accelerations)
    path = bool(scenario.accelerometers_deg) and scenario.transfer_path == "planet-pass"
    if scenario.accelerometers_deg:
        rim_radius(system, sm)                         # a preset without a rim fails before the integration
    raw = integrate(packed, q0=q0, v0=np.zeros(system.n_dof), dt=dt, n_steps=n_tr + n_rec, record_from=n_tr,
                    dofs=dofs, force_stride=1 if path else (m if record_forces else 0), progress=progress,
                    align=m, scheme=scheme)
    if not np.all(np.isfinite(raw.acc)):
        raise ConfigError("steps_per_sample", m, "a step small enough for a stable integration",
                          "the response diverged: give a larger steps_per_sample")
    name = system.bodies[sm].name
    channels = [f"{name}.alpha_z", f"{name}.ax", f"{name}.ay"]
    units = ["rad/s^2", "m/s^2", "m/s^2"]
    samples, tacho = sensor_output(raw.acc[:, :3], input_angle=speed * raw.t + raw.q[:, 3], steps_per_sample=m,
                                   snr_db=scenario.snr_db, seed=scenario.seed)
    if scenario.accelerometers_deg:
        positioned = positioned_samples(system, sm, scenario, raw, steps_per_sample=m)
        samples = np.hstack([samples, positioned])
        channels += vocab.accelerometer_channels(name, scenario.accelerometers_deg)
        units += ["m/s^2"] * positioned.shape[1]
    if path:                                           # what record_forces promises: every output sample, or none
        raw.mesh_force = raw.mesh_force[::m] if record_forces else raw.mesh_force[:0]
        raw.force_stride = m if record_forces else 0
    labels = run_labels(system, scenario, ecc, ph)
    t_enc = _time.perf_counter()
    tracks, enc_labels = encoder_tracks(system, specs, t=raw.t, q=raw.q[:, 4:], v=raw.v[:, 4:],
                                        input_speed_rad_s=speed, seed=scenario.seed)
    encoder_s = _time.perf_counter() - t_enc
    if specs:
        labels.update(enc_labels)
    return Simulation(scenario=scenario, samples=samples, channels=channels, units=units, sample_rate=fs,
                      tacho=tacho, labels=labels, raw=raw, steps_per_sample=m, system=system,
                      encoders={tr.name: tr for tr in tracks}, encoder_wall_s=encoder_s)


def positioned_samples(system: System, member: int, scenario: Scenario, raw: RawResponse, *,
                       steps_per_sample: int) -> np.ndarray:
    """The positioned accelerometers' samples (``planetvib.sim._accelerometer``), m/s^2.

    The rigid-body part (a linear combination of the member's accelerations)
    and the transfer path (from the mesh forces) are summed at the integrator
    rate and pass the anti-alias filter once; the filter is linear, so the
    rigid-body part equals the combination of the decimated channels.  Noise
    is added per channel at the scenario's SNR from its own stream (seeded by
    the scenario's seed), so that the rigid-body channels keep the noise they
    had before positioned accelerometers existed.
    """
    from planetvib.sim._sensor import add_noise, decimate

    angles = scenario.accelerometers_deg
    out = rigid_channels(raw.acc[:, :3], radius=rim_radius(system, member), angles_deg=angles)
    if scenario.transfer_path == "planet-pass":
        out += transfer_path_channels(system, member, mesh_force=raw.mesh_force[:raw.acc.shape[0]], t=raw.t,
                                      carrier_speed=system.carrier_speed(scenario.speed_rad_s), angles_deg=angles)
    out = decimate(out, steps_per_sample)
    rng = np.random.default_rng([scenario.seed, 0x5E51])
    return add_noise(out, snr_db=scenario.snr_db, rng=rng)


#: The sample rate a vibration analyser gives per hertz of usable bandwidth (its anti-alias filter's
#: roll-off takes the rest up to Nyquist): fs = 2.56 x f_max, e.g. 400 lines from a 1024-point FFT
#: (Randall, *Frequency Analysis*, Brüel & Kjær, 3rd ed. 1987, ch. 3, on anti-aliasing filters).
ANALYSER_RATIO = 2.56


def check_sample_rate(system: System, scenario: Scenario) -> None:
    """Refuse a sample rate at which no mesh line can exist; warn where the mesh line is in the roll-off.

    Below twice the mesh frequency the mesh line aliases (Nyquist), so a
    recording would hold no kinematic feature: a :class:`ConfigError` names
    the rate and the smallest useful one.  Between 2 and
    :data:`ANALYSER_RATIO` times it, one warning line says what is lost (the
    mesh line above an analyser's usable band; its harmonics alias).
    """
    mesh = characteristic_frequencies(system, scenario.speed_rad_s)["mesh_hz"]
    fs = scenario.sample_rate_hz
    if fs < 2.0 * mesh:
        raise ConfigError("sample_rate_hz", fs, f">= {ANALYSER_RATIO * mesh:.6g} Hz ({ANALYSER_RATIO:g} x the mesh "
                          f"frequency, {mesh:.6g} Hz at {scenario.speed_rad_s:g} rad/s)",
                          "below twice the mesh frequency the mesh line aliases and no kinematic feature exists")
    if fs < ANALYSER_RATIO * mesh:
        warnings.warn(f"the sample rate, {fs:g} Hz, is below {ANALYSER_RATIO:g} x the mesh frequency ({mesh:.6g} Hz at "
                      f"{scenario.speed_rad_s:g} rad/s): the mesh line lies above an analyser's usable band and "
                      "its harmonics alias", UserWarning, stacklevel=3)


def encoder_specs(system: System, scenario: Scenario) -> list:
    """The scenario's encoders as :class:`~planetvib.sim.EncoderSpec` (members
    resolved from names or the roles ``input``, ``output``, ``carrier``)."""
    members = resolve_encoder_members(system, scenario.encoders)
    speeds = system.speeds(scenario.speed_rad_s)
    for mb in members:
        # checked before the integration, at the nominal speed (the edge
        # kernel checks again at the run's mean speed)
        edge_rate = scenario.encoder_lines * abs(speeds[mb]) / (2.0 * math.pi)
        if scenario.encoder_clock_hz < MIN_TICKS_PER_EDGE * edge_rate:
            raise ConfigError("encoder_clock_hz", scenario.encoder_clock_hz,
                              f"a counter clock of at least {MIN_TICKS_PER_EDGE:g} ticks per edge, >= "
                              f"{MIN_TICKS_PER_EDGE * edge_rate:.6g} Hz",
                              f"the encoder on {mb} gives {edge_rate:.6g} edges/s ({scenario.encoder_lines} lines "
                              f"at {abs(speeds[mb]):.6g} rad/s): give a faster clock or fewer lines")
    return [EncoderSpec(mb, lines=scenario.encoder_lines, clock_hz=scenario.encoder_clock_hz) for mb in members]


def characteristic_frequencies(system: System, input_speed: float) -> dict:
    """Kinematic frequencies in Hz at ``input_speed`` rad/s: every member's
    rotation, the carrier, each planet set's rotation relative to the
    carrier, the mesh frequency, and the planet-pass frequency (planets per
    set times the carrier frequency, relative to a grounded member).

    Examples
    --------
    The single-stage preset (sun 21, planets 21, ring 63 teeth) with the sun
    at 100 rad/s:

    >>> from planetvib.sim import characteristic_frequencies, load_preset
    >>> freqs = characteristic_frequencies(load_preset("single_stage"), 100.0)
    >>> {name: round(float(f), 3) for name, f in freqs.items()}
    {'sun_hz': 15.915, 'carrier_hz': 3.979, 'ring_hz': 0.0, 'planet_p_hz': 11.937, 'mesh_hz': 250.669,
     'planet_pass_hz': 11.937}
    """
    sp = system.speeds(input_speed)
    out = {f"{b.name}_hz": abs(sp[b.name]) / (2 * math.pi) for b in system.bodies if b.kind == "central"}
    out["carrier_hz"] = abs(system.carrier_speed(input_speed)) / (2 * math.pi)
    sets = {}
    for i in system.planets:
        b = system.bodies[i]
        sets.setdefault(b.planet_set, []).append(abs(sp[b.name]) / (2 * math.pi))
    for sname, v in sets.items():
        out[f"planet_{sname}_hz"] = v[0]
    out["mesh_hz"] = system.mesh_frequency(0, input_speed)
    out["planet_pass_hz"] = len(sets[next(iter(sets))]) * out["carrier_hz"]
    return out


def run_labels(system: System, scenario: Scenario, ecc: np.ndarray, ph: np.ndarray) -> dict:
    """The labels of one run (docs/design.md, "Recording": ``planetvib.run``)."""
    kin = characteristic_frequencies(system, scenario.speed_rad_s)
    planets = [system.bodies[p].name for p in system.planets]
    lab = {
        "preset": system.name,
        "scenario_hash": scenario.hash,
        "planetvib_version": __version__,
        "eccentricity_um": float(scenario.eccentricity_um),
        "severity": severity(scenario.eccentricity_um),
        "planets": planets,
        "planet_eccentricity_um": [float(x * 1e6) for x in ecc],
        "planet_phase_deg": [float(np.degrees(x)) for x in ph],
        **pattern_labels(system, ecc, ph),
        "speed_rad_s": float(scenario.speed_rad_s),
        "load_nm": float(system.load_torque if scenario.load_nm is None else scenario.load_nm),
        "seed": int(scenario.seed),
        "snr_db": None if math.isinf(scenario.snr_db) else float(scenario.snr_db),
        "sample_rate_hz": float(scenario.sample_rate_hz),
        "duration_s": float(scenario.duration_s),
        "input_member": system.bodies[system.input_body].name,
    }
    lab.update({k: float(v) for k, v in kin.items()})
    return lab
