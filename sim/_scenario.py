"""A scenario: preset + operating point + errors + sensor + duration.

A frozen dataclass that serialises to and from JSON; the hash of its
canonical JSON names the run (docs/design.md, "A scenario").  It is an edge of the
program, so its fields carry their units in their names (µm, rad/s, deg);
:func:`planetvib.sim.simulate` converts them to SI once.
"""
from __future__ import annotations

import dataclasses
import hashlib
import json
import math
from dataclasses import dataclass

from planetvib import vocab
from planetvib.errors import ConfigError

#: Version 2 added the encoder fields.  A scenario without encoders (and
#: with the default encoder settings) is still written in the version-1 form,
#: which it is exactly: its JSON, and so its hash (the name of its run and of
#: every recording in a dataset made before encoders), do not change.
#: Version 3 added the positioned accelerometers; a scenario without them
#: (and with the default transfer path) is written without their fields, in
#: the form of its version, so its hash does not change either.
SCENARIO_VERSION = 3
_ENCODER_FIELDS = ("encoders", "encoder_lines", "encoder_clock_hz")
_ACCEL_FIELDS = ("accelerometers_deg", "transfer_path")


def _finite(name, v, lo=None, hi=None, lo_open=False):
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise ConfigError(name, v, "a finite number")
    if lo is not None and (v < lo or (lo_open and v == lo)):
        raise ConfigError(name, v, f"a number {'>' if lo_open else '>='} {lo}")
    if hi is not None and v > hi:
        raise ConfigError(name, v, f"a number <= {hi}")
    return float(v)


@dataclass(frozen=True)
class Scenario:
    """One simulated run.

    Parameters
    ----------
    preset : str
        Preset name or TOML path.
    planets : int, optional
        Override of the number of planets per set.
    speed_rad_s : float
        Input member speed, rad/s (> 0).
    load_nm : float, optional
        Output load torque, N m (>= 0); None takes the preset's.
    eccentricity_um : float
        Nominal eccentricity level of every planet, µm (0-1000); the label.
    planet_eccentricity_um : tuple of float, optional
        Per-planet eccentricity, µm, one per planet in the preset's order;
        None means every planet at ``eccentricity_um``.
    planet_phase_deg : tuple of float, optional
        Per-planet initial phase of the eccentricity vector (carrier frame,
        deg); None means the preset's directions (the paper's Fig. 5).
    duration_s : float
        Recorded duration, s, after the transient.
    transient_s : float
        Simulated and discarded before recording, s.
    sample_rate_hz : float
        Sensor sample rate, Hz.
    snr_db : float
        Measurement noise as signal-to-noise ratio in dB; ``inf`` for none
        (:data:`planetvib.vocab.NO_NOISE_SNR_DB`; ``null`` in the JSON).
    seed : int
        Seed of the noise (and of any nuisance draws made from it).
    steps_per_sample : int, optional
        Integrator steps per output sample; None chooses it from the highest
        natural frequency and the mesh period.
    encoders : tuple of str
        The members that carry an incremental shaft encoder, by member name
        (``ring1``) or role (``input``, ``output``, ``carrier``), each at most
        once; ``()`` for none.  Default: the input and the output member.
        Only the form is checked here; the simulator resolves the names.
    encoder_lines : int
        Marks per revolution of every encoder (>= 1).
    encoder_clock_hz : float
        The counter clock that times the encoder edges, Hz (finite, > 0).
    accelerometers_deg : tuple of int
        Positioned accelerometers on the outer radius of the sensor member's
        rim (ring 2 on the paper preset), by their angle in the fixed frame,
        whole degrees in [0, 360): each records ``<member>.tan<deg>`` and
        ``<member>.rad<deg>`` (m/s^2) beside the rigid-body channels.
        Default ``()``: none (:mod:`planetvib.sim._accelerometer`).
    transfer_path : {"planet-pass", "none"}
        ``"planet-pass"`` (default) adds each planet's dynamic ring-mesh force
        through a window of its angular distance from the accelerometer;
        ``"none"`` records the rim's rigid-body kinematics alone.

    Defaults come from :mod:`planetvib.vocab`.  A scenario read from a
    version-1 JSON (every recording made before encoders) has
    ``encoders=()``: those runs recorded none.

    Examples
    --------
    The paper preset at its default operating point with every planet 20 µm
    eccentric; the hash of its JSON names the run:

    >>> from planetvib.sim import Scenario
    >>> sc = Scenario(eccentricity_um=20.0)
    >>> sc.preset, sc.speed_rad_s, sc.sample_rate_hz, sc.duration_s, sc.encoders
    ('paper_compound', 121.0, 25600.0, 2.0, ('input', 'output'))
    >>> sc.hash
    'ce1709852b9fb7e8'
    >>> Scenario.from_json(sc.to_json()) == sc, sc.replace(seed=1).hash == sc.hash
    (True, False)
    >>> Scenario(sample_rate_hz=50.0)
    Traceback (most recent call last):
    ...
    planetvib.errors.ConfigError: sample_rate_hz: got 50.0, expected a number >= 100.0
    """

    preset: str = vocab.DEFAULT_PRESET
    planets: int | None = None
    speed_rad_s: float = vocab.DEFAULT_SPEED_RAD_S
    load_nm: float | None = None
    eccentricity_um: float = 0.0
    planet_eccentricity_um: tuple | None = None
    planet_phase_deg: tuple | None = None
    duration_s: float = vocab.DEFAULT_DURATION_S
    transient_s: float = vocab.DEFAULT_TRANSIENT_S
    sample_rate_hz: float = vocab.DEFAULT_SAMPLE_RATE_HZ
    snr_db: float = vocab.NO_NOISE_SNR_DB
    seed: int = 0
    steps_per_sample: int | None = None
    encoders: tuple[str, ...] = vocab.DEFAULT_ENCODERS
    encoder_lines: int = vocab.DEFAULT_ENCODER_LINES
    encoder_clock_hz: float = vocab.DEFAULT_ENCODER_CLOCK_HZ
    accelerometers_deg: tuple[int, ...] = vocab.DEFAULT_ACCELEROMETERS_DEG
    transfer_path: str = vocab.DEFAULT_TRANSFER_PATH

    def __post_init__(self):
        if not isinstance(self.preset, str) or not self.preset:
            raise ConfigError("preset", self.preset, "a preset name or TOML path")
        if self.planets is not None and (isinstance(self.planets, bool) or not isinstance(self.planets, int)
                                         or self.planets < 1):
            raise ConfigError("planets", self.planets, "an integer >= 1")
        _finite("speed_rad_s", self.speed_rad_s, 0.0, 1e5, lo_open=True)
        if self.load_nm is not None:
            _finite("load_nm", self.load_nm, 0.0, 1e7)
        _finite("eccentricity_um", self.eccentricity_um, 0.0, 1000.0)
        for name in ("planet_eccentricity_um", "planet_phase_deg"):
            v = getattr(self, name)
            if v is None:
                continue
            if isinstance(v, list):
                object.__setattr__(self, name, tuple(v))
                v = getattr(self, name)
            if not isinstance(v, tuple) or not v:
                raise ConfigError(name, v, "a non-empty list of numbers, one per planet")
            for i, x in enumerate(v):
                _finite(f"{name}[{i}]", x, 0.0 if name == "planet_eccentricity_um" else None,
                        1000.0 if name == "planet_eccentricity_um" else None)
        _finite("duration_s", self.duration_s, 0.0, 3600.0, lo_open=True)
        _finite("transient_s", self.transient_s, 0.0, 3600.0)
        _finite("sample_rate_hz", self.sample_rate_hz, 100.0, 1e7)
        vocab.check_snr_db(self.snr_db)
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ConfigError("seed", self.seed, "an integer >= 0")
        if self.steps_per_sample is not None and (isinstance(self.steps_per_sample, bool)
                                                  or not isinstance(self.steps_per_sample, int)
                                                  or self.steps_per_sample < 1):
            raise ConfigError("steps_per_sample", self.steps_per_sample, "an integer >= 1")
        object.__setattr__(self, "encoders", vocab.check_encoders(self.encoders))
        vocab.check_encoder_lines(self.encoder_lines)
        object.__setattr__(self, "encoder_clock_hz", vocab.check_encoder_clock_hz(self.encoder_clock_hz))
        object.__setattr__(self, "accelerometers_deg", vocab.check_accelerometers_deg(self.accelerometers_deg))
        vocab.check_transfer_path(self.transfer_path)

    # ---- JSON ----------------------------------------------------------
    def to_dict(self) -> dict:
        """The scenario as JSON types: lists for tuples, ``None`` for no noise,
        and ``scenario_version`` (1 when the scenario has no encoders and the
        default encoder settings: the version-1 form, hash unchanged)."""
        d = dataclasses.asdict(self)
        for k in ("planet_eccentricity_um", "planet_phase_deg"):
            if d[k] is not None:
                d[k] = [float(x) for x in d[k]]
        d["snr_db"] = vocab.snr_to_json(d["snr_db"])  # JSON has no infinity: null means noise-free
        d["encoders"] = list(d["encoders"])
        d["accelerometers_deg"] = list(d["accelerometers_deg"])
        if self._without_accelerometers():
            for k in _ACCEL_FIELDS:
                del d[k]
            d["scenario_version"] = 2
        else:
            d["scenario_version"] = SCENARIO_VERSION
        if d["scenario_version"] == 2 and self._version_1_form():
            for k in _ENCODER_FIELDS:
                del d[k]
            d["scenario_version"] = 1
        return d

    def _without_accelerometers(self) -> bool:
        return not self.accelerometers_deg and self.transfer_path == vocab.DEFAULT_TRANSFER_PATH

    def _version_1_form(self) -> bool:
        return (not self.encoders and self.encoder_lines == vocab.DEFAULT_ENCODER_LINES
                and self.encoder_clock_hz == vocab.DEFAULT_ENCODER_CLOCK_HZ)

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), sort_keys=True)

    @classmethod
    def from_dict(cls, d: dict) -> "Scenario":
        d = dict(d)
        ver = d.pop("scenario_version", SCENARIO_VERSION)
        if isinstance(ver, bool) or not isinstance(ver, int) or ver < 1:
            raise ConfigError("scenario_version", ver, f"an integer 1..{SCENARIO_VERSION}")
        if ver > SCENARIO_VERSION:
            raise ConfigError("scenario_version", ver, f"<= {SCENARIO_VERSION}",
                              "written by a newer planetvib: upgrade")
        if d.get("snr_db", 0) is None:
            d["snr_db"] = vocab.NO_NOISE_SNR_DB  # JSON's null: no noise
        if ver == 1:
            # version 1 knew no encoders: every run made then recorded none
            extra = sorted(set(_ENCODER_FIELDS) & set(d))
            if extra:
                raise ConfigError(f"scenario.{extra[0]}", d[extra[0]], "no encoder field in a version-1 scenario",
                                  "write scenario_version 2 with encoder fields")
            d["encoders"] = ()
        if ver < 3:
            extra = sorted(set(_ACCEL_FIELDS) & set(d))
            if extra:
                raise ConfigError(f"scenario.{extra[0]}", d[extra[0]],
                                  f"no accelerometer field in a version-{ver} scenario",
                                  "write scenario_version 3 with accelerometer fields")
        known = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(d) - known)
        if unknown:
            raise ConfigError(f"scenario.{unknown[0]}", d[unknown[0]], "a known scenario field",
                              "known: " + ", ".join(sorted(known)))
        return cls(**d)

    @classmethod
    def from_json(cls, text: str) -> "Scenario":
        try:
            d = json.loads(text)
        except json.JSONDecodeError as exc:
            raise ConfigError("scenario", text[:40], "JSON", str(exc)) from None
        if not isinstance(d, dict):
            raise ConfigError("scenario", d, "a JSON object")
        return cls.from_dict(d)

    @property
    def hash(self) -> str:
        """16 hex digits of the SHA-256 of the canonical JSON: the run's name."""
        return hashlib.sha256(self.to_json().encode()).hexdigest()[:16]

    def replace(self, **changes) -> "Scenario":
        return dataclasses.replace(self, **changes)
