"""Tests of the dynamic simulation (planetvib.sim._simulate, _kernels, _sensor).

Tiers (docs/design.md, "Code style"):
* the numba kernel against its slow twin (tests/naive.py);
* analytic limits: static equilibrium under constant stiffness equals the
  linear solve; the free response of the linear model rings at the natural
  frequencies of :func:`modes` (each modal coordinate is a pure cosine);
* convergence: halving the step changes the ring-2 signals by under 1 %;
* the physics the paper reports: eccentricity puts lines at the planets'
  rotation frequencies into the ring-gear spectrum.
"""
from __future__ import annotations

import dataclasses
import importlib.util
import math
from pathlib import Path

import numpy as np
import pytest

from planetvib.errors import ConfigError
from planetvib.sim import Scenario, load_preset, modes, simulate, static_equilibrium
from planetvib.sim import _kernels
from planetvib.sim._simulate import integrate, pack_system, planet_arrays

_spec = importlib.util.spec_from_file_location("naive", Path(__file__).with_name("naive.py"))
naive = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(naive)


def _kernel_acc(p, t, q, v):
    work = _kernels.new_work(p)
    _kernels.angles(t, p, work)
    acc = np.empty(len(q))
    _kernels.accelerations(t, q, v, acc, p, work)
    return acc, work.mesh_force


@pytest.mark.parametrize("preset", ["paper_compound", "single_stage"])
def test_kernel_equals_naive_twin(preset):
    system = load_preset(preset)
    rng = np.random.default_rng(1)
    npl = len(system.planets)
    ecc = rng.uniform(0, 60e-6, npl)
    ph = rng.uniform(0, 2 * np.pi, npl)
    speed = 200.0
    p = pack_system(system, input_speed=speed, eccentricity=ecc, phase=ph, bearing_tables=False)
    q0 = static_equilibrium(system, input_speed=speed)
    scale = np.where(np.arange(system.n_dof) % 3 == 2, 2e-4, 3e-5)
    lost = back = 0
    for _ in range(40):
        t = rng.uniform(0, 0.2)
        q = q0 + rng.normal(size=system.n_dof) * scale
        v = rng.normal(size=system.n_dof) * scale * 300
        got, mf = _kernel_acc(p, t, q, v)
        want = naive.accelerations(system, t, q, v, input_speed=speed, eccentricity=ecc, phase=ph)
        np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-9 * np.max(np.abs(want)))
        lost += int(np.sum(mf[:, 0] == 0))
        back += int(np.sum(mf[:, 1] > 0))
    # the random states must exercise contact loss and back-side contact too
    assert lost > 0
    if preset == "paper_compound":
        assert back > 0


@pytest.mark.parametrize("bearing", ["crb_long", "crb_short", "acb_sun"])
def test_bearing_force_table_against_exact_sum(bearing):
    """The tabulated rolling-element force (the kernels' fast path) against
    the exact element sum of the slow reference, over deflections up to the
    end of the table: the error stays below 0.2 % of max(force, 1 kN).  (The
    largest relative errors, up to ~1 %, sit at a few hundred newtons where a
    single element is entering contact and the force has a kink in the
    deflection's angle; the planet bearings carry ~3-4 kN.)"""
    from planetvib.sim._bearings import bearing_force
    from planetvib.sim._simulate import BEARING_TABLE_SPAN, _bearing_table
    system = load_preset("paper_compound")
    rb = next(b.bearing for b in system.bearings if b.name.endswith(bearing))
    key = (rb.n_elements, rb.clearance, rb.contact_stiffness, rb.exponent, math.cos(rb.contact_angle))
    tab, h = _bearing_table(*key)
    rng = np.random.default_rng(2)
    z = rb.n_elements
    off = 2 * np.pi * np.arange(z) / z
    co, so = np.cos(off), np.sin(off)
    worst = 0.0
    for _ in range(3000):
        r = rb.clearance / math.cos(rb.contact_angle) + rng.uniform(-2e-6, 0.95 * BEARING_TABLE_SPAN) * rng.uniform() ** 2
        ang, cage = rng.uniform(0, 2 * np.pi, 2)
        ex, ey = r * math.cos(ang), r * math.sin(ang)
        got = _kernels.rolling_force_table(ex, ey, math.cos(cage), math.sin(cage), z, rb.clearance,
                                           math.cos(rb.contact_angle), co, so, tab[None], 0, h)
        want = bearing_force(rb, ex, ey, cage)
        err = math.hypot(got[0] - want[0], got[1] - want[1])
        assert err <= 2e-3 * max(math.hypot(*want), 1000.0), (r, ang, cage, got, want)
        worst = max(worst, err / max(math.hypot(*want), 1.0))
    assert worst > 0  # it is an interpolation, not the same arithmetic
    # beyond the table: NaN, and the kernel falls back to the exact sum
    far = rb.clearance + 2 * BEARING_TABLE_SPAN
    assert math.isnan(_kernels.rolling_force_table(far, 0.0, 1.0, 0.0, z, rb.clearance, math.cos(rb.contact_angle),
                                                   co, so, tab[None], 0, h)[0])


def test_tabulated_and_exact_bearings_give_the_same_signals(paper_system):
    """A whole run with the bearing tables against the exact element sums."""
    sc = Scenario(eccentricity_um=20.0, duration_s=0.02, transient_s=0.02)
    ecc, ph = planet_arrays(paper_system, sc)
    q0 = static_equilibrium(paper_system, input_speed=sc.speed_rad_s)
    out = []
    for tables in (True, False):
        p = pack_system(paper_system, input_speed=sc.speed_rad_s, eccentricity=ecc, phase=ph, bearing_tables=tables)
        r = integrate(p, q0=q0, v0=np.zeros(paper_system.n_dof), dt=2e-6, n_steps=20000, record_from=0,
                      dofs=np.array([9, 10, 11]))
        out.append(r.acc)
    rel = np.sqrt(np.mean((out[0] - out[1]) ** 2, axis=0)) / np.sqrt(np.mean(out[1] ** 2, axis=0))
    assert np.all(rel < 1e-3), rel


@pytest.mark.parametrize("scheme", ["verlet", "rk4"])
def test_recorded_velocities_are_the_integrator_state(paper_system, scheme):
    """``raw.q`` and ``raw.v`` at record k are exactly the state a run of k
    steps ends in (recording reads the state, it does not change it), and
    ``v`` is the rate of ``q`` (central differences: O(dt^2), at worst 0.4 %
    of the largest speed, RK4 on the sun's torsion, at this step)."""
    sc = Scenario(eccentricity_um=20.0)
    ecc, ph = planet_arrays(paper_system, sc)
    q0 = static_equilibrium(paper_system, input_speed=sc.speed_rad_s)
    p = pack_system(paper_system, input_speed=sc.speed_rad_s, eccentricity=ecc, phase=ph)
    n, dt = paper_system.n_dof, 1e-6
    kw = dict(q0=q0, v0=np.zeros(n), dt=dt, dofs=np.arange(n), scheme=scheme)
    full = integrate(p, n_steps=3000, record_from=1000, **kw)
    part = integrate(p, n_steps=2500, record_from=2499, **kw)
    np.testing.assert_array_equal(full.q[1500], part.q_end)
    np.testing.assert_array_equal(full.v[1500], part.v_end)
    np.testing.assert_array_equal(full.q[1499], part.q[0])
    np.testing.assert_array_equal(full.v[1499], part.v[0])
    rate = (full.q[2:] - full.q[:-2]) / (2 * dt)
    scale = np.max(np.abs(full.v), axis=0)
    assert np.all(np.max(np.abs(rate - full.v[1:-1]), axis=0) <= 1e-2 * scale)


def test_step_averaged_stiffness():
    """The step-averaged table keeps the mean, equals a brute-force average,
    and tends to the table as the window shrinks."""
    system = load_preset("paper_compound")
    tab = pack_system(system, input_speed=121.0).mesh_table[:2]
    ns = tab.shape[1]
    w = np.array([0.01, 0.3 / ns])
    avg = _kernels.step_averaged_table(tab, w)
    np.testing.assert_allclose(avg.mean(axis=1), tab.mean(axis=1), rtol=1e-12)
    # brute force: average of the interpolated table on a fine grid
    for r in range(2):
        fine = np.linspace(-0.5 * w[r], 0.5 * w[r], 4001)
        for i in (0, 17, 100, 200):
            ph = i / ns + fine
            vals = np.interp(ph % 1.0, np.arange(ns + 1) / ns, np.append(tab[r], tab[r, 0]))
            assert avg[r, i] == pytest.approx(np.trapezoid(vals, fine) / w[r], rel=1e-6)
    tiny = _kernels.step_averaged_table(tab, np.array([1e-6, 1e-6]))
    np.testing.assert_allclose(tiny, tab, rtol=1e-3)


def test_static_equilibrium_matches_linear_solve():
    """Constant mesh stiffness, linear bearings, no eccentricity: the damped
    response settles on K^-1 F (the linear static solution)."""
    system = load_preset("single_stage")
    speed = 1e-6  # the frame hardly turns: a static test
    p = pack_system(system, input_speed=speed, constant_stiffness=True)
    k = system.stiffness_matrix()
    f = p.f_const
    q_lin = np.linalg.solve(k, f)
    np.testing.assert_allclose(static_equilibrium(system, input_speed=speed), q_lin, rtol=1e-8,
                               atol=1e-12 * np.abs(q_lin).max())
    dt = 2e-6
    n = 60000
    r = integrate(p, q0=np.zeros(system.n_dof), v0=np.zeros(system.n_dof), dt=dt, n_steps=n, record_from=n - 1,
                  dofs=np.arange(system.n_dof))
    np.testing.assert_allclose(r.q_end, q_lin, rtol=0, atol=1e-4 * np.abs(q_lin).max())


def test_free_response_rings_at_modal_frequencies():
    """Linear model (constant stiffness, preloaded contacts, no damping): each
    modal coordinate of the free response is A cos(omega_i t) with omega_i
    from modes(); step-halving shows the remaining error is the integrator's
    second-order phase error."""
    system = load_preset("single_stage", system__mesh_damping_ratio=0.0,
                         members__sun__support_damping_n_s_m=0.0, members__carrier__support_damping_n_s_m=0.0,
                         members__ring__support_damping_n_s_m=0.0, members__ring__torsional_damping_n_m_s_rad=0.0,
                         bearings__planet__damping_n_s_m=0.0)
    res = modes(system)
    speed = 1e-9
    p = pack_system(system, input_speed=speed, constant_stiffness=True)
    q_s = np.linalg.solve(system.stiffness_matrix(), p.f_const)
    picks = [0, 5, 11]  # a translational pair member, rotational, higher modes
    phi = res.shapes[:, picks]
    amp = 0.02 * np.abs(q_s).max() / np.abs(phi).max(axis=0)  # small: every contact stays closed
    q0 = q_s + phi @ amp
    m = system.mass_matrix()
    errs = []
    for dt in (4e-7, 2e-7):
        n = int(round(4e-3 / dt))
        r = integrate(p, q0=q0, v0=np.zeros(system.n_dof), dt=dt, n_steps=n, record_from=0,
                      dofs=np.arange(system.n_dof))
        eta = (r.q - q_s) @ m @ phi  # modal coordinates (mass-normalised shapes)
        w = 2 * np.pi * res.frequencies_hz[picks]
        expect = amp * np.cos(np.outer(r.t, w))
        errs.append(np.max(np.abs(eta - expect)) / np.max(amp))
    assert errs[1] < 0.01
    assert errs[0] / errs[1] == pytest.approx(4.0, rel=0.25)  # second order


def test_step_halving_changes_ring2_signals_by_under_one_percent(paper_system):
    """Paper preset, 121 rad/s, 10 µm (no contact loss): the automatic step
    and its half give ring-2 signals within 1 % (RMS of the difference over
    the RMS)."""
    sc = Scenario(eccentricity_um=10.0, duration_s=0.05, transient_s=0.05)
    a = simulate(sc, system=paper_system)
    b = simulate(sc.replace(steps_per_sample=2 * a.steps_per_sample), system=paper_system)
    for i, name in enumerate(a.channels):
        rel = np.sqrt(np.mean((a.samples[:, i] - b.samples[:, i]) ** 2)) / np.sqrt(np.mean(b.samples[:, i] ** 2))
        assert rel < 0.01, (name, rel)


def test_verlet_agrees_with_rk4_reference(paper_system):
    """The default (velocity Verlet) and the classical RK4 kernel converge to
    the same solution: at small steps they agree within 0.5 %."""
    sc = Scenario(eccentricity_um=20.0, duration_s=0.02, transient_s=0.02)
    a = simulate(sc.replace(steps_per_sample=40), system=paper_system, scheme="verlet")
    b = simulate(sc.replace(steps_per_sample=20), system=paper_system, scheme="rk4")
    rel = np.sqrt(np.mean((a.samples - b.samples) ** 2, axis=0)) / np.sqrt(np.mean(b.samples ** 2, axis=0))
    assert np.all(rel < 0.005), rel


def _line(x, fs, f0):
    """Amplitude of the line nearest f0 (Hann, coherent gain, +-2 bins max)."""
    n = len(x)
    w = np.hanning(n)
    s = np.abs(np.fft.rfft((x - x.mean()) * w)) * 2 / w.sum()
    k = int(round(f0 * n / fs))
    return float(s[max(k - 2, 0):k + 3].max())


def test_eccentricity_puts_planet_rotation_lines_into_ring2(short_runs):
    """With equal planets in phase the ring's translations cancel (0 µm);
    eccentric planets break that symmetry once per planet revolution
    relative to the carrier: ring-2 X acceleration gains a line at the long
    planets' rotation frequency and sidebands mesh +- planet rotation."""
    base, ecc = short_runs[0.0], short_runs[40.0]
    fs = base.sample_rate
    lab = ecc.labels
    fp, fm = lab["planet_long_hz"], lab["mesh_hz"]
    ax0, ax1 = base.channel("ring2.ax"), ecc.channel("ring2.ax")
    for f in (fm - fp, fm + fp):
        assert _line(ax1, fs, f) > 20 * max(_line(ax0, fs, f), 1e-9)
    az0, az1 = base.channel("ring2.alpha_z"), ecc.channel("ring2.alpha_z")
    assert _line(az1, fs, fm - fp) > 5 * _line(az0, fs, fm - fp)
    assert np.ptp(ax1) > 10 * np.ptp(ax0)


def test_sensor_noise_at_requested_snr(paper_system, short_runs):
    clean = short_runs[40.0]
    sc = clean.scenario.replace(snr_db=20.0, seed=3)
    noisy = simulate(sc, system=paper_system)
    noise = noisy.samples - clean.samples
    snr = 10 * np.log10(np.mean(clean.samples ** 2, axis=0) / np.mean(noise ** 2, axis=0))
    np.testing.assert_allclose(snr, 20.0, atol=0.3)
    again = simulate(sc, system=paper_system)
    np.testing.assert_array_equal(again.samples, noisy.samples)  # reproducible from the seed


def test_tacho_one_pulse_per_input_revolution(short_runs):
    r = short_runs[0.0]
    rising = np.flatnonzero(np.diff((r.tacho > 2.5).astype(int)) == 1)
    period = np.diff(rising) / r.sample_rate
    np.testing.assert_allclose(period, 2 * np.pi / r.scenario.speed_rad_s, rtol=2e-3)


def test_labels_carry_kinematics_and_truth(short_runs):
    lab = short_runs[40.0].labels
    assert lab["severity"] == "moderate"
    assert lab["planet_eccentricity_um"] == pytest.approx([40.0] * 6)
    assert lab["mesh_hz"] == pytest.approx(lab["carrier_hz"] * 105, rel=1e-9)  # ring 2 fixed: f_m = z_r2 f_c
    assert lab["scenario_hash"] == short_runs[40.0].scenario.hash


def test_scenario_json_round_trip_and_hash():
    sc = Scenario(eccentricity_um=30, planet_phase_deg=(0, 10, 20, 30, 40, 50), snr_db=20.0, seed=4)
    again = Scenario.from_json(sc.to_json())
    assert again == sc and again.hash == sc.hash
    assert Scenario(seed=5).hash != Scenario(seed=6).hash
    assert Scenario.from_json(Scenario().to_json()).snr_db == math.inf


@pytest.mark.parametrize("kw, field", [
    (dict(speed_rad_s=-1.0), "speed_rad_s"),
    (dict(speed_rad_s=float("nan")), "speed_rad_s"),
    (dict(eccentricity_um=-5.0), "eccentricity_um"),
    (dict(duration_s=0.0), "duration_s"),
    (dict(seed=-1), "seed"),
    (dict(planet_eccentricity_um=(10.0, -1.0)), r"planet_eccentricity_um\[1\]"),
    (dict(steps_per_sample=0), "steps_per_sample"),
])
def test_scenario_rejects_bad_values(kw, field):
    with pytest.raises(ConfigError, match=field):
        Scenario(**kw)


def test_wrong_number_of_planet_values(paper_system):
    sc = Scenario(planet_eccentricity_um=(1.0, 2.0), duration_s=0.01)
    with pytest.raises(ConfigError, match="6 values, one per planet"):
        planet_arrays(paper_system, sc)


def test_recording_round_trip_and_mcap_ros2_decoder(tmp_path, short_runs):
    """A simulated run written as MCAP reads back identically, and mcap_ros2's
    own decoder sees the same numbers."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    from planetvib.data._mcap import write_recording
    from planetvib.data._recording import read_recording

    r = short_runs[40.0]
    path = tmp_path / "run.mcap"
    write_recording(path, samples=r.samples, sample_rate=r.sample_rate, channels=r.channels, units=r.units,
                    labels=r.labels, scenario_json=r.scenario.to_json(), tacho=r.tacho)
    rec = read_recording(path)
    np.testing.assert_array_equal(rec.samples, r.samples.astype(np.float32))
    assert rec.channels == r.channels and rec.sample_rate == r.sample_rate
    assert rec.labels["eccentricity_um"] == 40.0
    assert Scenario.from_dict(rec.scenario) == r.scenario
    blocks = []
    with open(path, "rb") as f:
        for _, channel, _, msg in make_reader(f, decoder_factories=[DecoderFactory()]).iter_decoded_messages(
                topics=["/ring2/accel"]):
            blocks.append(np.asarray(msg.samples, np.float32).reshape(-1, msg.channel_count))
    np.testing.assert_array_equal(np.concatenate(blocks), rec.samples.astype(np.float32))


def test_a_sample_rate_below_twice_the_mesh_frequency_is_refused_and_the_rolloff_warned(paper_system):
    # the rule, 2.56 x the mesh frequency, on the kinematics checked above against f_m = z_r2 f_c
    from planetvib.sim import characteristic_frequencies
    mesh = characteristic_frequencies(paper_system, 121.0)["mesh_hz"]
    with pytest.raises(ConfigError, match=rf"sample_rate_hz.*>= {2.56 * mesh:.6g} Hz .*{mesh:.6g} Hz at 121 rad/s"):
        simulate(Scenario(sample_rate_hz=100.0, duration_s=0.01), system=paper_system)
    with pytest.warns(UserWarning, match=r"2000 Hz, is below 2.56 x the mesh frequency"):
        sim = simulate(Scenario(sample_rate_hz=2000.0, duration_s=0.01, transient_s=0.0), system=paper_system)
    assert sim.samples.shape[0] == 20
