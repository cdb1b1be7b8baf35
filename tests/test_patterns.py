"""Cyclic eccentricity patterns: the DFT bookkeeping, and what ring 2 sees of each pattern.

The simulation checks are symmetry checks: an in-phase pattern keeps the
cyclic symmetry of the set, so ring 2's translations stay zero, and its
torsion carries the pattern far below a sequential pattern of the same size
(sim/_patterns.py).  Short runs keep them cheap.
"""
from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from planetvib.errors import ConfigError
from planetvib.sim import Scenario, in_phase_share, load_preset, planet_set_members, planet_set_patterns, simulate


@pytest.fixture(scope="module")
def system():
    return load_preset("paper_compound")


def _angles(system):
    return np.array([system.bodies[p].angle for p in system.planets])


def test_in_phase_and_sequential_patterns(system):
    psi = _angles(system)
    e = np.full(6, 20e-6)
    # every planet eccentric the same way relative to its radial line: all in index 0
    assert in_phase_share(system, e, psi + 0.7) == pytest.approx([1.0, 1.0])
    # every planet eccentric in the same carrier-frame direction: none in index 0
    assert in_phase_share(system, e, np.full(6, 0.7)) == pytest.approx([0.0, 0.0], abs=1e-12)
    assert np.isnan(in_phase_share(system, np.zeros(6), psi)).all()


@settings(max_examples=60, deadline=None)
@given(st.lists(st.floats(0.0, 100e-6), min_size=6, max_size=6),
       st.lists(st.floats(-10.0, 10.0), min_size=6, max_size=6))
def test_parseval_whatever_the_phases(e, ph):
    system = load_preset("paper_compound")
    e = np.array(e)
    d = planet_set_patterns(system, e, ph)
    assert len(d) == 2 and all(len(x) == 3 for x in d)
    assert np.all(np.concatenate(d) >= 0)
    for x, s in zip(d, (slice(0, 3), slice(3, 6))):
        assert x.sum() == pytest.approx(np.sum(e[s] ** 2), rel=1e-9, abs=1e-24)


def test_random_phases_put_one_nth_in_phase_on_average(system):
    rng = np.random.default_rng(0)
    shares = np.array([in_phase_share(system, np.full(6, 30e-6), rng.uniform(0, 2 * np.pi, 6))
                       for _ in range(4000)])
    assert shares.mean(axis=0) == pytest.approx([1 / 3, 1 / 3], abs=0.02)


def test_bad_input_names_the_field(system):
    with pytest.raises(ConfigError, match="eccentricity_m"):
        planet_set_patterns(system, [1e-6] * 5, [0.0] * 6)
    with pytest.raises(ConfigError, match="phase_rad"):
        planet_set_patterns(system, [1e-6] * 6, [0.0, 1.0, np.nan, 0.0, 0.0, 0.0])
    with pytest.raises(ConfigError, match="eccentricity_m"):
        planet_set_patterns(system, [-1e-6] + [0.0] * 5, [0.0] * 6)


@pytest.fixture(scope="module")
def short_set_runs(system):
    """Noise-free 0.4 s runs at 121 rad/s: no eccentricity, and 15 µm on the short planets in two patterns."""
    psi = _angles(system)
    out = {}
    for name, ph in (("zero", None), ("in_phase", psi + 0.4), ("sequential", np.full(6, 0.4))):
        ecc = (0.0,) * 6 if ph is None else (0.0, 0.0, 0.0, 15.0, 15.0, 15.0)
        sc = Scenario(speed_rad_s=121.0, eccentricity_um=15.0, planet_eccentricity_um=ecc,
                      planet_phase_deg=tuple(np.degrees(ph if ph is not None else np.zeros(6))),
                      duration_s=0.4, transient_s=0.1, snr_db=float("inf"), seed=1)
        out[name] = simulate(sc, system=system).samples.astype(float)
    return out


def test_ring_translation_stays_zero_for_an_in_phase_pattern(short_set_runs):
    seq = short_set_runs["sequential"][:, 1:] - short_set_runs["zero"][:, 1:]
    inp = short_set_runs["in_phase"][:, 1:] - short_set_runs["zero"][:, 1:]
    assert np.sqrt(np.mean(seq ** 2)) > 50.0        # m/s²: the sequential pattern moves ring 2
    assert np.max(np.abs(inp)) <= 1e-9 * np.max(np.abs(seq))


def test_ring_torsion_barely_sees_an_in_phase_pattern_at_121_rad_s(short_set_runs):
    seq = short_set_runs["sequential"][:, 0] - short_set_runs["zero"][:, 0]
    inp = short_set_runs["in_phase"][:, 0] - short_set_runs["zero"][:, 0]
    ratio_db = 20 * np.log10(np.sqrt(np.mean(inp ** 2)) / np.sqrt(np.mean(seq ** 2)))
    assert ratio_db < -30.0


def test_planet_set_members_in_carrier_angle_order(system):
    sets = planet_set_members(system)
    assert sorted(sets) == ["long", "short"]
    assert sorted(i for m in sets.values() for i in m) == list(range(len(system.planets)))
    for name, members in sets.items():
        assert all(system.bodies[system.planets[i]].planet_set == name for i in members)
        angles = [system.bodies[system.planets[i]].angle % (2 * np.pi) for i in members]
        assert angles == sorted(angles)
