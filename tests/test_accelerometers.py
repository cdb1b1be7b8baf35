"""Positioned accelerometers on ring 2's rim and the planet-pass transfer path (issue 16)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from planetvib import vocab
from planetvib.errors import ConfigError
from planetvib.sim import Scenario, load_preset, simulate
from planetvib.sim._accelerometer import (effective_mass, rigid_channels, rim_radius, ring_meshes,
                                          transfer_path_channels, window)

ANGLES = (0, 90, 225)


@pytest.fixture(scope="session")
def system():
    return load_preset("paper_compound")


@pytest.fixture(scope="session")
def runs(system):
    """The same short noise-free run with and without the transfer path (one integration each)."""
    out = {}
    for path in vocab.TRANSFER_PATHS:
        sc = Scenario(duration_s=0.3, transient_s=0.05, encoders=(), accelerometers_deg=ANGLES, transfer_path=path)
        out[path] = simulate(sc, system=system)
    return out


def _rigid_by_hand(sim, deg):
    """R alpha_z - a_x sin(theta) + a_y cos(theta) and a_x cos(theta) + a_y sin(theta), from the rigid channels."""
    R = 0.148                               # sim/presets/paper_compound.toml: ring2 rim_radius_mm = 148
    th = math.radians(deg)
    a, x, y = (sim.channel(f"ring2.{c}").astype(np.float64) for c in ("alpha_z", "ax", "ay"))
    return R * a - x * math.sin(th) + y * math.cos(th), x * math.cos(th) + y * math.sin(th)


@pytest.mark.parametrize("deg", ANGLES)
def test_without_transfer_path_the_channels_are_the_rigid_body_kinematics(runs, deg):
    sim = runs["none"]
    tan, rad = _rigid_by_hand(sim, deg)
    for got, want in ((sim.channel(f"ring2.tan{deg}"), tan), (sim.channel(f"ring2.rad{deg}"), rad)):
        scale = np.max(np.abs(sim.samples[:, :3])) * 0.148 + np.max(np.abs(sim.samples[:, 1:3]))
        assert np.max(np.abs(got - want)) <= np.finfo(np.float32).eps * scale
    assert np.std(tan) > 0                  # the run moves the rim


def test_channels_units_and_the_rigid_channels_kept(runs):
    sim = runs["planet-pass"]
    assert sim.channels[:3] == ["ring2.alpha_z", "ring2.ax", "ring2.ay"]
    assert sim.channels[3:] == vocab.accelerometer_channels("ring2", ANGLES)
    assert sim.units[3:] == ["m/s^2"] * 6
    # the transfer path adds to the positioned channels only: the rigid ones are the same integration's
    np.testing.assert_array_equal(sim.samples[:, :3], runs["none"].samples[:, :3])


def test_a_scenario_without_accelerometers_keeps_its_hash_and_samples(system):
    sc = Scenario(duration_s=0.02, transient_s=0.0, encoders=())
    assert sc.to_dict()["scenario_version"] == 1 and "accelerometers_deg" not in sc.to_dict()
    with_acc = sc.replace(accelerometers_deg=(0,))
    assert with_acc.hash != sc.hash and Scenario.from_json(with_acc.to_json()) == with_acc
    a, b = simulate(sc, system=system), simulate(with_acc, system=system)
    np.testing.assert_array_equal(a.samples, b.samples[:, :3])


def test_window_is_one_at_the_sensor_zero_at_the_sector_edge_and_even():
    d = np.linspace(-math.pi, math.pi, 721)
    w = window(d, 3)
    assert window(np.array([0.0]), 3)[0] == 1.0
    assert np.all(w[np.abs(d) >= math.pi / 3] == 0.0)
    np.testing.assert_allclose(w, w[::-1], atol=1e-15)
    # the windows of three equally spaced planets sum to (1 + cos 3 d) / 2
    s = sum(window(d + 2 * math.pi * p / 3, 3) for p in range(3))
    np.testing.assert_allclose(s, (1 + np.cos(3 * d)) / 2, atol=1e-12)


def test_a_planets_contribution_peaks_when_it_passes_the_sensor(system):
    """One ring mesh with a dynamic force of constant amplitude: its share at the sensor is largest when
    the mesh's pitch point passes the sensor's angle, and zero a sector away."""
    sm = system.body_index("ring2")
    j = ring_meshes(system, sm)[0]
    wc = 2 * math.pi * 8.0                       # carrier, rad/s
    t = np.arange(0, 2 * math.pi / wc, 1e-5)
    force = np.zeros((len(t), len(system.meshes), 2))
    force[:, j, 0] = 1000.0 + 100.0 * np.sin(2 * math.pi * 900.0 * t)
    out = transfer_path_channels(system, sm, mesh_force=force, t=t, carrier_speed=wc, angles_deg=(90,))
    tan = out[:, 0]
    pp = system.meshes[j].pitch_point
    phi = np.angle(np.exp(1j * (wc * t + math.atan2(pp[1], pp[0]) - math.radians(90))))
    block = len(t) // 100                        # envelope: the peak of each 1/100 revolution
    env = np.abs(tan[: block * 100]).reshape(100, block).max(axis=1)
    at = phi[: block * 100].reshape(100, block)[:, block // 2]
    assert abs(at[np.argmax(env)]) < 2 * math.pi / 100 + 1e-9
    assert np.all(env[np.abs(at) > math.pi / 3 + 2 * math.pi / 100] == 0.0)
    # at the peak the tangential share is the force's tangential part (the line of action is inclined by
    # the pressure angle to the tangent) over the sector's mass
    m_eff = effective_mass(system, sm, 3)
    assert m_eff == pytest.approx(system.bodies[sm].mass / 3)
    assert env.max() <= 100.0 / m_eff * (1 + 1e-9) and env.max() >= 0.5 * 100.0 / m_eff


def _envelope_planet_pass(x, fs, f_m, f_pp):
    import scipy.signal
    X = np.fft.rfft(x - x.mean())
    f = np.fft.rfftfreq(len(x), 1 / fs)
    X[np.abs(f - f_m) > 1.5 * f_pp] = 0
    env = np.abs(scipy.signal.hilbert(np.fft.irfft(X, len(x))))
    E = np.abs(np.fft.rfft(env - env.mean())) * 2 / len(env)
    k = np.argmin(np.abs(f - f_pp))
    return E[k - 1:k + 2].max() / env.mean()


def test_the_mesh_lines_envelope_shows_the_planet_pass_frequency_that_the_rigid_channel_lacks(runs):
    on, off = runs["planet-pass"], runs["none"]
    fs, f_m = on.sample_rate, on.labels["mesh_hz"]
    f_pp = 3 * on.labels["carrier_hz"]
    assert on.labels["planet_pass_hz"] == pytest.approx(f_pp)
    m_on = _envelope_planet_pass(on.channel("ring2.tan0"), fs, f_m, f_pp)
    m_off = _envelope_planet_pass(off.channel("ring2.tan0"), fs, f_m, f_pp)
    assert m_on > 0.3 and m_off < 0.05 * m_on


def test_rigid_channels_by_hand():
    r = rigid_channels(np.array([[2.0, 3.0, 5.0]]), radius=0.5, angles_deg=[0, 90, 180])
    np.testing.assert_allclose(r, [[1 + 5, 3, 1 - 3, 5, 1 - 5, -3]], atol=1e-15)


def test_bad_angles_and_paths_are_one_clear_error():
    with pytest.raises(ConfigError, match="accelerometers_deg.*whole degrees"):
        Scenario(accelerometers_deg=(10.5,))
    with pytest.raises(ConfigError, match="accelerometers_deg"):
        Scenario(accelerometers_deg=(0, 0))
    with pytest.raises(ConfigError, match="accelerometers_deg"):
        Scenario(accelerometers_deg="0")
    with pytest.raises(ConfigError, match="transfer_path.*planet-pass"):
        Scenario(transfer_path="window")
    with pytest.raises(ConfigError, match="scenario.accelerometers_deg"):
        Scenario.from_dict({"scenario_version": 2, "accelerometers_deg": [0]})


def test_a_lumped_preset_has_no_rim():
    s = load_preset("lin_parker_1999")
    ring = next(i for i, b in enumerate(s.bodies) if b.gear is not None and getattr(b.gear, "internal", False))
    with pytest.raises(ConfigError, match="accelerometers_deg"):
        rim_radius(s, ring)


def test_dataset_spec_carries_the_accelerometers():
    from planetvib.data import DatasetSpec
    from planetvib.data._dataset import plan_runs
    spec = DatasetSpec(eccentricities_um=(0.0,), speeds_rad_s=(121.0,), seeds=1, duration_s=0.1,
                       accelerometers_deg=(0, 120), transfer_path="none")
    back = DatasetSpec.from_json(spec.to_json())
    assert back == spec
    sc = Scenario.from_json(plan_runs(spec)[0].scenario_json)
    assert sc.accelerometers_deg == (0, 120) and sc.transfer_path == "none"
    assert "accelerometers_deg" not in DatasetSpec().to_json()


def test_cli_simulate_records_the_positioned_channels(tmp_path, capsys):
    from planetvib.cli.main import main
    from planetvib.data import read_recording
    out = tmp_path / "a.mcap"
    rc = main(["simulate", "--duration", "0.02", "--transient", "0", "--encoders", "none", "--accelerometers", "0,90",
               "--transfer-path", "none", "-o", str(out), "--quiet"])
    assert rc == 0
    rec = read_recording(out)
    assert list(rec.channels) == ["ring2.alpha_z", "ring2.ax", "ring2.ay", "ring2.tan0", "ring2.rad0",
                                  "ring2.tan90", "ring2.rad90"]
    assert list(rec.units)[3:] == ["m/s^2"] * 4


@pytest.mark.parametrize("value", ["0,0", "10.5", "360", "x"])
@pytest.mark.parametrize("command", ["simulate", "generate"])
def test_cli_bad_angles_name_the_flag(tmp_path, capsys, command, value):
    from planetvib.cli.main import main
    out = tmp_path / ("a.mcap" if command == "simulate" else "ds")
    try:
        rc = main([command, "--accelerometers", value, "-o", str(out)])
    except SystemExit as exc:           # argparse's own refusal of a value that is no number
        rc = exc.code
    assert rc == 2
    err = capsys.readouterr().err
    assert "--accelerometers" in err and "accelerometers_deg" not in err and "Traceback" not in err
    assert not out.exists()
