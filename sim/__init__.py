"""planetvib.sim: gear geometry, mesh stiffness, the system model, modal
analysis, the integrator and the sensor model.

Public API
----------
Gear, centre_distance, contact_ratio, check_mesh
    Involute spur-gear geometry (external and internal).
mesh_stiffness, sainsot_coefficients
    Time-varying mesh stiffness by the potential energy method.
RollingBearing, roller_bearing, ball_bearing
    Rolling-bearing load-deflection laws.
load_preset, load_system, preset_names, System
    Gear sets described in TOML.
modes, static_equilibrium, ModalResult
    The linear time-averaged model.
Scenario, simulate, Simulation, characteristic_frequencies, planet_arrays
    Dynamic simulation of a run and its sensor signals; a scenario's
    per-planet eccentricities (m) and phases (rad) on a system.
planet_set_members, planet_set_dft, planet_set_patterns, in_phase_share, pattern_labels
    How planet eccentricities split into cyclic patterns (complex, or their energies), and the share in
    the in-phase pattern that a ring sensor barely sees.
plot_mesh_stiffness
EncoderSpec, EncoderErrors, draw_encoder_errors, encoder_edges, encoder_track,
encoder_tracks, encoder_labels, resolve_encoder_members, runout_arcsec
    The shaft-encoder sensor model: edge times of an incremental encoder.
"""
from planetvib.sim._geometry import Gear, centre_distance, check_mesh, contact_ratio
from planetvib.sim._stiffness import MeshStiffness, mesh_stiffness, sainsot_coefficients
from planetvib.sim._bearings import RollingBearing, ball_bearing, roller_bearing
from planetvib.sim._scenario import Scenario
from planetvib.sim._simulate import Simulation, characteristic_frequencies, planet_arrays, simulate
from planetvib.sim._system import System, load_preset, load_system, preset_names
from planetvib.sim._modal import ModalResult, modes, static_equilibrium
from planetvib.sim._plots import plot_mesh_stiffness
from planetvib.sim._patterns import (in_phase_share, pattern_labels, pattern_labels_of_run, planet_set_dft,
                                     planet_set_members, planet_set_patterns)
from planetvib.sim._encoder import (EncoderErrors, EncoderSpec, draw_encoder_errors, encoder_edges, encoder_labels,
                                    encoder_track, encoder_tracks, resolve_encoder_members, runout_arcsec)

__all__ = [
    "Gear", "centre_distance", "check_mesh", "contact_ratio",
    "MeshStiffness", "mesh_stiffness", "sainsot_coefficients",
    "RollingBearing", "ball_bearing", "roller_bearing",
    "System", "load_preset", "load_system", "preset_names",
    "ModalResult", "modes", "static_equilibrium",
    "Scenario", "Simulation", "characteristic_frequencies", "planet_arrays", "simulate",
    "planet_set_members", "planet_set_dft", "planet_set_patterns", "in_phase_share", "pattern_labels",
    "pattern_labels_of_run",
    "plot_mesh_stiffness",
]
__all__ += ["EncoderSpec", "EncoderErrors", "draw_encoder_errors", "encoder_edges", "encoder_track",
            "encoder_tracks", "encoder_labels", "resolve_encoder_members", "runout_arcsec"]
