"""Dataset folders: a sweep of simulated runs, resumable, with a manifest.

Layout (docs/design.md, "Dataset folder")::

    DATASET/
      dataset.json        the spec (what to generate); resuming reads it
      manifest.parquet    one row per run: file, labels, scenario hash, status
      runs/<hash>.mcap    one recording per run, named by its scenario hash

The files are the truth and the manifest a summary of them: a run is done
when its recording exists under its final name and its labels read back
with the right scenario hash.  Recordings are written to a temporary name
and renamed (``planetvib.data.RecordingWriter``) and the manifest is
rewritten atomically after every finished run, so a generation killed at any
moment (kill -9 included) loses only the runs in flight, leaves no half file
under a final name, and a rerun finishes what is missing without rewriting
a finished run.

Speeds.  A sweep runs at listed nominal input speeds (``speeds_rad_s``,
every level at every speed) or draws them from a range
(``speed_range_rad_s = (LO, HI)``): then each run (a level, an SNR and a
seed) takes its own nominal speed U(LO, HI), drawn reproducibly from
``(base_seed, seed, level, snr)`` alone, so that a resumed dataset draws the
same speeds and adding a level, an SNR or seeds moves no other run's speed.
Either way the nominal speed is the label ``speed_nominal_rad_s``.

Nuisance variation.  So that a detector must learn the eccentricity and not
the seed, every run draws, reproducibly from ``(base_seed, seed, level,
nominal speed, snr)`` (numpy ``SeedSequence``), and stores in its labels and
scenario:

* load torque: the preset's times U(1 - load_spread, 1 + load_spread);
* input speed (``speed_rad_s``, the run's actual speed): the nominal times
  U(1 - speed_spread, 1 + speed_spread), for a drawn nominal speed as for a
  listed one (the set point and the speed a controller holds);
* each planet's eccentricity: the nominal level times
  U(1 - planet_spread, 1 + planet_spread) (0 stays 0);
* each planet's eccentricity phase: U(0, 360) deg (random orientation
  relative to the line of action) unless ``random_phase`` is false (then the
  preset's directions, the paper's Fig. 5);
* the noise seed.

Generation imports the simulator lazily inside the worker: a dataset is
where simulation output meets the recording format, and keeping it here
(rather than in the command line) keeps the CLI to argument parsing.
"""
from __future__ import annotations

import dataclasses
import functools
import itertools
import json
import math
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from planetvib import vocab
from planetvib._io import atomic_path
from planetvib.errors import ConfigError, RecordingError

SPEC_FILE = "dataset.json"
MANIFEST_FILE = "manifest.parquet"
#: Rows of a row group of ``manifest.parquet``: a reader of its rows in batches (``planetvib features``) decodes
#: a whole row group at a time, so one group of every run made the feature stage's parent hold ~0.3 kB a run
#: (reading a manifest of 500 / 20,000 runs in batches raised the RSS by 2.3 / 7.9 MB, with these groups 2.3
#: / 4.3 MB; the bookkeeping's peak with the stubs of ``bench/features_memory.py --bookkeeping``, 500 / 5,000 /
#: 20,000 runs: +11.7 / 14.2 / 17.6 MB before, +11.6 / 11.5 / 11.7 MB after, the report grouped too); the
#: footer's entries of the groups, ~0.5 kB each a column, make groups of 1,024 rows cost about 1 MB at 100,000
#: runs.
MANIFEST_ROW_GROUP_ROWS = 1024
RUNS_DIR = "runs"
#: Version 2 added the encoder fields; a version-1 spec (every dataset made
#: before encoders) reads back with ``encoders=()``, so that its runs, and
#: their hashes, are the ones it made.  ``speed_range_rad_s`` needs no new
#: version: a spec without it (every ``dataset.json`` before it, and every
#: spec with a speed list, which does not write it) has no range.
SPEC_VERSION = 2
#: The bins of ``dataset_summary``'s speed histogram over a drawn speed
#: range (a listed speed has a bin of its own).
SPEED_HISTOGRAM_BINS = 10
#: The spawn key of the nominal speed draw, so that its stream is never one
#: of the nuisance draws' (numpy ``SeedSequence(..., spawn_key=)``).
_SPEED_DRAW = (1,)
#: A generation of at least this many runs to make says first about how long it will take (with a progress bar).
ESTIMATE_FROM_RUNS = 10


def parse_levels(text: str, option: str) -> list[float]:
    """``"0:80:10"`` (start:stop:step, stop included) or ``"0,20,40"`` -> floats.

    ``option`` is the field an error names (``eccentricities_um``).

    Examples
    --------
    >>> from planetvib.data import parse_levels
    >>> parse_levels("0:80:20", "eccentricities_um")
    [0.0, 20.0, 40.0, 60.0, 80.0]
    >>> parse_levels("0, 35.5", "eccentricities_um")
    [0.0, 35.5]
    >>> parse_levels("80:0:20", "eccentricities_um")
    Traceback (most recent call last):
    ...
    planetvib.errors.ConfigError: eccentricities_um: got '80:0:20', expected start:stop:step with step > 0 and stop >= start
    """
    text = str(text).strip()
    try:
        parts = [float(x) for x in text.split(":")] if ":" in text else None
        vals = None if parts else [float(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise ConfigError(option, text, "start:stop:step (stop included) or a comma list of numbers") from None
    if parts is not None:
        if len(parts) != 3:
            raise ConfigError(option, text, "start:stop:step (stop included) or a comma list of numbers")
        start, stop, step = parts
        if step <= 0 or stop < start:
            raise ConfigError(option, text, "start:stop:step with step > 0 and stop >= start")
        n = int(math.floor((stop - start) / step + 1e-9)) + 1
        return [round(start + i * step, 9) for i in range(n)]
    if not vals:
        raise ConfigError(option, text, "at least one value")
    return vals


@dataclass(frozen=True)
class DatasetSpec:
    """What a dataset holds: the sweep and the nuisance variation.

    Units in the field names; ``snr_db`` entries ``inf`` mean noise-free
    (``null`` in ``dataset.json``).  Defaults come from
    :mod:`planetvib.vocab`; ``duration_s``, ``transient_s``,
    ``sample_rate_hz``, ``encoders``, ``encoder_lines`` and
    ``encoder_clock_hz`` go into every run's :class:`planetvib.sim.Scenario`
    as they are (see there).  A spec read from a version-1 ``dataset.json``
    has ``encoders=()``.  ``accelerometers_deg`` and ``transfer_path`` (the
    positioned accelerometers, see :class:`planetvib.sim.Scenario`) go into
    every run's scenario too; a spec without accelerometers writes neither
    field, as every ``dataset.json`` before them.

    The nominal input speeds come from one of two fields:

    speeds_rad_s : tuple of float, rad/s
        Listed speeds (each > 0): ``len(eccentricities_um) x
        len(speeds_rad_s) x len(snr_db) x seeds`` runs.
    speed_range_rad_s : (float, float), rad/s, optional
        ``(LO, HI)`` with ``0 < LO < HI``, both finite, and ``HI x (1 +
        speed_spread) <= vocab.MAX_SPEED_RAD_S`` (the fastest run a
        ``Scenario`` takes).  Each run draws its own nominal speed U(LO, HI)
        (seeded by ``base_seed`` and the run's seed, level and SNR):
        ``len(eccentricities_um) x len(snr_db) x seeds`` runs, ``seeds``
        runs per level and SNR.  With a range, ``speeds_rad_s`` is stored
        as ``()``; it may be left at its default or given as ``()``, and
        any other list with a range is an error (one or the other).  None
        (the default) uses ``speeds_rad_s``.

    ``speed_spread`` applies to either: a run's actual speed
    (``speed_rad_s`` in its labels) is its nominal speed
    (``speed_nominal_rad_s``) times U(1 - speed_spread, 1 + speed_spread),
    so with a range the actual speeds lie within ``speed_spread`` of
    ``[LO, HI]``; ``speed_spread=0`` keeps them in it.

    Examples
    --------
    Two levels at two listed speeds, two seeds each (8 runs), and the same
    levels with each run's speed drawn from 100-400 rad/s (4 runs):

    >>> from planetvib.data import DatasetSpec
    >>> spec = DatasetSpec(eccentricities_um=(0, 40), speeds_rad_s=(121.0, 200.0), seeds=2)
    >>> spec.eccentricities_um, spec.snr_db, spec.duration_s
    ((0.0, 40.0), (20.0,), 2.0)
    >>> DatasetSpec.from_json(spec.to_json()) == spec      # what dataset.json holds
    True
    >>> drawn = DatasetSpec(eccentricities_um=(0, 40), speed_range_rad_s=(100, 400), seeds=2)
    >>> drawn.speeds_rad_s, drawn.nominal_speed_bounds()
    ((), (100.0, 400.0))
    """

    preset: str = vocab.DEFAULT_PRESET
    eccentricities_um: tuple = vocab.DEFAULT_ECCENTRICITIES_UM
    speeds_rad_s: tuple = vocab.DEFAULT_SPEEDS_RAD_S
    seeds: int = 4
    snr_db: tuple = (20.0,)
    duration_s: float = vocab.DEFAULT_DURATION_S
    transient_s: float = vocab.DEFAULT_TRANSIENT_S
    sample_rate_hz: float = vocab.DEFAULT_SAMPLE_RATE_HZ
    load_nm: float | None = None
    load_spread: float = 0.2
    speed_spread: float = 0.02
    planet_spread: float = 0.15
    random_phase: bool = True
    base_seed: int = 0
    encoders: tuple = vocab.DEFAULT_ENCODERS
    encoder_lines: int = vocab.DEFAULT_ENCODER_LINES
    encoder_clock_hz: float = vocab.DEFAULT_ENCODER_CLOCK_HZ
    speed_range_rad_s: tuple[float, float] | None = None
    accelerometers_deg: tuple = vocab.DEFAULT_ACCELEROMETERS_DEG
    transfer_path: str = vocab.DEFAULT_TRANSFER_PATH

    def __post_init__(self):
        if not isinstance(self.preset, str) or not self.preset:
            raise ConfigError("preset", self.preset, "a preset name or TOML path")
        for name in ("eccentricities_um", "speeds_rad_s", "snr_db"):
            v = getattr(self, name)
            if not isinstance(v, (list, tuple)) or any(isinstance(x, bool) or not isinstance(x, (int, float))
                                                       for x in v):
                raise ConfigError(name, v, "a list of numbers")
            object.__setattr__(self, name, tuple(float(x) for x in v))
            if name == "speeds_rad_s" and self.speed_range_rad_s is not None:
                if self.speeds_rad_s not in ((), vocab.DEFAULT_SPEEDS_RAD_S):
                    raise ConfigError(name, list(self.speeds_rad_s), "no speed list together with speed_range_rad_s",
                                      "give one of speeds_rad_s and speed_range_rad_s")
                object.__setattr__(self, name, ())  # the range replaces the list
            elif not getattr(self, name):
                raise ConfigError(name, v, "at least one value",
                                  "or a speed_range_rad_s to draw from" if name == "speeds_rad_s" else None)
        if any(e < 0 or not math.isfinite(e) for e in self.eccentricities_um):
            raise ConfigError("eccentricities_um", list(self.eccentricities_um), "levels >= 0 µm")
        if any(s <= 0 or not math.isfinite(s) for s in self.speeds_rad_s):
            raise ConfigError("speeds_rad_s", list(self.speeds_rad_s), "speeds > 0 rad/s")
        for s in self.snr_db:
            vocab.check_snr_db(s, field="snr_db")
        if isinstance(self.seeds, bool) or not isinstance(self.seeds, int) or self.seeds < 1:
            raise ConfigError("seeds", self.seeds, "an integer >= 1 (the number of seeds)")
        for name, lo, hi in (("load_spread", 0, 0.9), ("speed_spread", 0, 0.5), ("planet_spread", 0, 0.9)):
            v = getattr(self, name)
            if isinstance(v, bool) or not (isinstance(v, (int, float)) and lo <= v <= hi):
                raise ConfigError(name, v, f"a fraction in [{lo}, {hi}]")
        if self.speed_range_rad_s is not None:
            object.__setattr__(self, "speed_range_rad_s", _check_speed_range(self.speed_range_rad_s,
                                                                             self.speed_spread))
        for name, lo, open_ in (("duration_s", 0.0, True), ("transient_s", 0.0, False),
                                ("sample_rate_hz", 100.0, False)):
            v = getattr(self, name)
            if (isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v)
                    or v < lo or (open_ and v == lo)):
                raise ConfigError(name, v, f"a finite number {'>' if open_ else '>='} {lo:g}")
        if self.load_nm is not None and (isinstance(self.load_nm, bool) or not isinstance(self.load_nm, (int, float))
                                         or not math.isfinite(self.load_nm) or self.load_nm < 0):
            raise ConfigError("load_nm", self.load_nm, "a finite load torque >= 0 N m, or None for the preset's")
        if not isinstance(self.random_phase, bool):
            raise ConfigError("random_phase", self.random_phase, "True or False")
        if isinstance(self.base_seed, bool) or not isinstance(self.base_seed, int) or self.base_seed < 0:
            raise ConfigError("base_seed", self.base_seed, "an integer >= 0")
        object.__setattr__(self, "encoders", vocab.check_encoders(self.encoders))
        vocab.check_encoder_lines(self.encoder_lines)
        object.__setattr__(self, "encoder_clock_hz", vocab.check_encoder_clock_hz(self.encoder_clock_hz))
        object.__setattr__(self, "accelerometers_deg", vocab.check_accelerometers_deg(self.accelerometers_deg))
        vocab.check_transfer_path(self.transfer_path)

    def to_json(self) -> str:
        d = dataclasses.asdict(self)
        d["snr_db"] = [vocab.snr_to_json(x) for x in d["snr_db"]]
        d["encoders"] = list(d["encoders"])
        if d["speed_range_rad_s"] is None:
            # a spec with a speed list writes what it wrote before ranges, so
            # its dataset.json stays readable by a planetvib without them
            del d["speed_range_rad_s"]
        else:
            d["speed_range_rad_s"] = list(d["speed_range_rad_s"])
        if not d["accelerometers_deg"] and d["transfer_path"] == vocab.DEFAULT_TRANSFER_PATH:
            # as with the range: a spec without positioned accelerometers writes what it wrote before them
            del d["accelerometers_deg"], d["transfer_path"]
        else:
            d["accelerometers_deg"] = list(d["accelerometers_deg"])
        d["spec_version"] = SPEC_VERSION
        return json.dumps(d, indent=1, sort_keys=True)

    def nominal_speed_bounds(self) -> tuple[float, float]:
        """The lowest and highest nominal input speed, rad/s: the range's
        ``(LO, HI)``, or the least and greatest listed speed."""
        if self.speed_range_rad_s is not None:
            return self.speed_range_rad_s
        return min(self.speeds_rad_s), max(self.speeds_rad_s)

    @classmethod
    def from_json(cls, text: str, where: str = SPEC_FILE) -> "DatasetSpec":
        try:
            d = json.loads(text)
        except json.JSONDecodeError as exc:
            raise ConfigError(where, text[:40], "a dataset spec in JSON", str(exc)) from None
        if not isinstance(d, dict):
            raise ConfigError(where, d, "a dataset spec (a JSON object)")
        ver = d.pop("spec_version", SPEC_VERSION)
        if isinstance(ver, bool) or not isinstance(ver, int) or ver < 1:
            raise ConfigError(f"{where}: spec_version", ver, f"an integer 1..{SPEC_VERSION}")
        if ver > SPEC_VERSION:
            raise ConfigError(f"{where}: spec_version", ver, f"<= {SPEC_VERSION}", "written by a newer planetvib")
        if isinstance(d.get("snr_db"), list):
            d["snr_db"] = [vocab.NO_NOISE_SNR_DB if x is None else x for x in d["snr_db"]]
        if ver == 1:
            d.setdefault("encoders", ())  # version 1 knew no encoders: its runs recorded none
        known = {f.name for f in dataclasses.fields(cls)}
        extra = sorted(set(d) - known)
        if extra:
            raise ConfigError(f"{where}: {extra[0]}", d[extra[0]], "a known spec field")
        return cls(**d)


def _check_speed_range(value, speed_spread: float) -> tuple[float, float]:
    """``speed_range_rad_s`` as a ``(LO, HI)`` tuple of floats, or ConfigError."""
    expected = ("LO < HI in rad/s, both finite and > 0, with HI x (1 + speed_spread) "
                f"<= {vocab.MAX_SPEED_RAD_S:g} rad/s")
    shown = list(value) if isinstance(value, (list, tuple)) else value
    if (not isinstance(value, (list, tuple)) or len(value) != 2
            or any(isinstance(x, bool) or not isinstance(x, (int, float)) for x in value)):
        raise ConfigError("speed_range_rad_s", shown, expected, "two numbers (LO, HI), e.g. (100.0, 400.0)")
    lo, hi = (float(x) for x in value)
    if not (math.isfinite(lo) and math.isfinite(hi)):
        raise ConfigError("speed_range_rad_s", shown, expected, "a bound is not a finite number")
    if lo <= 0:
        raise ConfigError("speed_range_rad_s", shown, expected, "LO must be > 0 rad/s")
    if lo >= hi:
        raise ConfigError("speed_range_rad_s", shown, expected,
                          "the lower bound first" if lo > hi else "an empty range: for one speed give speeds_rad_s")
    if hi * (1.0 + speed_spread) > vocab.MAX_SPEED_RAD_S:
        raise ConfigError("speed_range_rad_s", shown, expected,
                          f"HI x (1 + speed_spread) = {hi * (1.0 + speed_spread):g} rad/s is faster than a run "
                          "takes: lower HI or speed_spread")
    return lo, hi


def _snr_key(snr: float) -> int:
    # no noise keys as 2**31, outside the finite SNRs' [0, 2**31) (SeedSequence takes no negative)
    return 2 ** 31 if vocab.is_noise_free(snr) else int(round(snr * 1000)) % (2 ** 31)


def draw_nominal_speed(spec: DatasetSpec, *, eccentricity_um: float, snr_db: float, seed: int) -> float:
    """The nominal input speed of one run of a speed range, rad/s.

    U(LO, HI) over ``spec.speed_range_rad_s``, from a numpy ``SeedSequence``
    of ``(base_seed, seed, level in nm, snr in mdB)`` on a stream of its own
    (spawn key ``(1,)``; the nuisance draws have none): the same run always
    draws the same speed, whatever else the sweep holds.  Changing only the
    bounds maps every run's draw linearly onto the new range.

    Parameters
    ----------
    spec : DatasetSpec
        A spec with a ``speed_range_rad_s``.
    eccentricity_um : float
        The run's level, µm.
    snr_db : float
        The run's nominal SNR, dB (``inf`` for none).
    seed : int
        The run's dataset seed, ``0 <= seed < spec.seeds``.

    Returns
    -------
    float
        rad/s, in ``[LO, HI)``.
    """
    if spec.speed_range_rad_s is None:
        raise ConfigError("speed_range_rad_s", None, "a speed range to draw from")
    lo, hi = spec.speed_range_rad_s
    key = [spec.base_seed, int(seed), int(round(eccentricity_um * 1000)), _snr_key(snr_db)]
    rng = np.random.default_rng(np.random.SeedSequence(key, spawn_key=_SPEED_DRAW))
    return float(rng.uniform(lo, hi))


def _sweep(spec: DatasetSpec):
    """(level, nominal speed, snr, seed) of every run, in a fixed order."""
    if spec.speed_range_rad_s is None:
        yield from itertools.product(spec.eccentricities_um, spec.speeds_rad_s, spec.snr_db, range(spec.seeds))
        return
    for ecc, snr, seed in itertools.product(spec.eccentricities_um, spec.snr_db, range(spec.seeds)):
        yield ecc, draw_nominal_speed(spec, eccentricity_um=ecc, snr_db=snr, seed=seed), snr, seed


@dataclass(frozen=True)
class PlannedRun:
    run_id: str
    scenario_json: str
    labels: dict = field(default_factory=dict)


def _uniform(rng, spread, size=None):
    return rng.uniform(1.0 - spread, 1.0 + spread, size)


def plan_runs(spec: DatasetSpec) -> list[PlannedRun]:
    """Every run of the spec with its nuisance draws, in a fixed order."""
    from planetvib.sim import Scenario, load_preset

    system = load_preset(spec.preset)
    npl = len(system.planets)
    base_load = system.load_torque if spec.load_nm is None else spec.load_nm
    runs = []
    for ecc, speed, snr, seed in _sweep(spec):
        key = [spec.base_seed, seed, int(round(ecc * 1000)), int(round(speed * 1000)), _snr_key(snr)]
        rng = np.random.default_rng(np.random.SeedSequence(key))
        load = float(base_load * _uniform(rng, spec.load_spread))
        spd = float(speed * _uniform(rng, spec.speed_spread))
        pe = tuple(float(ecc * x) for x in _uniform(rng, spec.planet_spread, npl))
        ph = tuple(float(x) for x in rng.uniform(0.0, 360.0, npl)) if spec.random_phase else None
        noise_seed = int(rng.integers(0, 2 ** 31 - 1))
        sc = Scenario(preset=spec.preset, speed_rad_s=spd, load_nm=load, eccentricity_um=float(ecc),
                      planet_eccentricity_um=pe, planet_phase_deg=ph, duration_s=spec.duration_s,
                      transient_s=spec.transient_s, sample_rate_hz=spec.sample_rate_hz, snr_db=snr, seed=noise_seed,
                      encoders=spec.encoders, encoder_lines=spec.encoder_lines,
                      encoder_clock_hz=spec.encoder_clock_hz, accelerometers_deg=spec.accelerometers_deg,
                      transfer_path=spec.transfer_path)
        labels = {vocab.LABEL_SPEED_NOMINAL_RAD_S: float(speed), vocab.LABEL_DATASET_SEED: int(seed),
                  vocab.LABEL_SNR_NOMINAL_DB: vocab.snr_to_json(snr)}
        runs.append(PlannedRun(run_id=sc.hash, scenario_json=sc.to_json(), labels=labels))
    ids = [r.run_id for r in runs]
    if len(set(ids)) != len(ids):
        raise ConfigError("dataset spec", spec.preset, "distinct runs", "two runs of the sweep are identical")
    return runs


@functools.lru_cache(maxsize=4)
def _system(preset: str):
    from planetvib.sim import load_preset
    return load_preset(preset)


def _generate_one(task) -> dict:
    """Worker: simulate one run and write its recording (atomically)."""
    folder, run = task
    from planetvib.data._mcap import write_recording
    from planetvib.sim import Scenario, simulate

    sc = Scenario.from_json(run.scenario_json)
    path = Path(folder) / RUNS_DIR / f"{run.run_id}.mcap"
    t0 = time.perf_counter()
    res = simulate(sc, system=_system(sc.preset))
    labels = dict(res.labels)
    labels.update(run.labels)
    write_recording(path, samples=res.samples, sample_rate=res.sample_rate, channels=res.channels, units=res.units,
                    labels=labels, scenario_json=sc.to_json(), tacho=res.tacho, encoders=res.encoders)
    return {"labels": labels, "wall_s": time.perf_counter() - t0, "bytes": path.stat().st_size}


def _is_done(folder: Path, run: PlannedRun) -> dict | None:
    """The labels of a finished run's recording, or None if it is missing or unreadable."""
    from planetvib.data._recording import read_labels
    path = folder / RUNS_DIR / f"{run.run_id}.mcap"
    if not path.is_file():
        return None
    try:
        lab = read_labels(path)
    except (RecordingError, OSError):
        return None
    return lab if lab.get(vocab.LABEL_SCENARIO_HASH) == run.run_id else None


def _row(run: PlannedRun, status: str, labels: dict | None, error: str = "", size: int = 0) -> dict:
    """One manifest row: the run's recorded labels when it is done, else what
    its plan says (the scenario and the dataset's own labels)."""
    from planetvib.labels import severity
    sc = json.loads(run.scenario_json)
    planned = {**{k: sc[k] for k in (vocab.LABEL_ECCENTRICITY_UM, vocab.LABEL_SPEED_RAD_S, vocab.LABEL_SEED,
                                     vocab.LABEL_PRESET, vocab.LABEL_DURATION_S)},
               **run.labels, vocab.LABEL_SEVERITY: severity(float(sc[vocab.LABEL_ECCENTRICITY_UM]))}
    lab = {**planned, **{k: v for k, v in (labels or {}).items() if v is not None}}
    row = {vocab.MANIFEST_RUN_ID: run.run_id, vocab.MANIFEST_FILE: f"{RUNS_DIR}/{run.run_id}.mcap",
           vocab.MANIFEST_STATUS: status, vocab.MANIFEST_ERROR: error, vocab.MANIFEST_BYTES: int(size),
           vocab.LABEL_SCENARIO_HASH: run.run_id}
    row.update({k: lab.get(k) for k in vocab.MANIFEST_LABEL_KEYS})
    return row


def write_manifest(folder: Path, rows: list[dict]) -> Path:
    """Write ``manifest.parquet`` atomically (temporary name, then rename), in row groups of
    :data:`MANIFEST_ROW_GROUP_ROWS` rows."""
    import pandas as pd
    df = pd.DataFrame(rows)
    path = Path(folder) / MANIFEST_FILE
    with atomic_path(path) as tmp:
        df.to_parquet(tmp, index=False, row_group_size=MANIFEST_ROW_GROUP_ROWS)
    return path


def read_manifest(folder):
    """The manifest of a dataset folder (RecordingError if absent or unreadable).

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> from planetvib.data import DatasetSpec, generate_dataset, read_manifest
    >>> tmp = tempfile.TemporaryDirectory()
    >>> folder = Path(tmp.name) / "ds"
    >>> _ = generate_dataset(folder, DatasetSpec(eccentricities_um=(0.0, 40.0), speeds_rad_s=(121.0,), seeds=1, duration_s=0.05,
    ...                    transient_s=0.0, sample_rate_hz=5120.0), progress=False)
    >>> m = read_manifest(folder)
    >>> print(m[["status", "eccentricity_um", "severity", "speed_rad_s"]].round(2).to_string())
      status  eccentricity_um  severity  speed_rad_s
    0   done              0.0      none       119.38
    1   done             40.0  moderate       122.61
    >>> bool(m["file"].str.startswith("runs/").all())
    True
    >>> read_manifest(tmp.name)
    Traceback (most recent call last):
    ...
    planetvib.errors.RecordingError: ...: not a planetvib dataset folder (no manifest.parquet)
    >>> tmp.cleanup()
    """
    import pandas as pd
    path = Path(folder) / MANIFEST_FILE
    if not path.is_file():
        raise RecordingError(folder, f"not a planetvib dataset folder (no {MANIFEST_FILE})")
    try:
        return pd.read_parquet(path)
    except Exception as exc:  # pyarrow raises several types for a damaged file
        raise RecordingError(path, f"unreadable manifest: {exc}") from None


def is_dataset(path) -> bool:
    """Whether ``path`` is a dataset folder: a folder with ``dataset.json`` or ``manifest.parquet``.

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> from planetvib.data import DatasetSpec, is_dataset
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     before = is_dataset(tmp)
    ...     _ = (Path(tmp) / "dataset.json").write_text(DatasetSpec().to_json())
    ...     after = is_dataset(tmp)
    >>> before, after
    (False, True)
    """
    p = Path(path)
    return p.is_dir() and ((p / SPEC_FILE).is_file() or (p / MANIFEST_FILE).is_file())


@dataclass
class GenerationReport:
    planned: int
    already_done: int
    generated: int
    failed: list
    wall_s: float

    def summary(self) -> str:
        s = (f"{self.planned} runs planned: {self.already_done} already done, {self.generated} generated now, "
             f"{len(self.failed)} failed, in {self.wall_s:.1f} s")
        if self.failed:
            s += "\n" + "\n".join(f"  failed {rid}: {msg}" for rid, msg in self.failed[:10])
            if len(self.failed) > 10:
                s += f"\n  ... and {len(self.failed) - 10} more (see the manifest's error column)"
        return s


def _clean_temporaries(folder: Path) -> int:
    n = 0
    for p in (folder / RUNS_DIR).glob(".*.tmp*"):
        try:
            p.unlink()
            n += 1
        except OSError:
            pass
    for p in folder.glob(f".{MANIFEST_FILE}.tmp-*"):
        try:
            p.unlink()
        except OSError:
            pass
    return n


def generate_dataset(folder, spec: DatasetSpec | None = None, *, jobs: int = 1, scheduler: str | None = None,
                     progress: bool = True, manifest_every_s: float = 2.0) -> GenerationReport:
    """Generate (or finish) a dataset folder.

    Parameters
    ----------
    folder : path
        Created if missing.  If it holds a ``dataset.json`` already, ``spec``
        must be None or equal to it (the dataset is resumed).
    spec : DatasetSpec, optional
        None resumes the folder's own spec.
    jobs : int
        Local worker processes (joblib).
    scheduler : str, optional
        A dask.distributed scheduler address (``tcp://HOST:PORT``).
    manifest_every_s : float
        Rewrite the manifest at most this often while running (and always at
        the end); the recordings are the truth, so a lost manifest update
        costs nothing on resume.

    Returns
    -------
    GenerationReport
        Runs planned, already done, generated now and failed (with their
        messages), and the wall time.

    Examples
    --------
    Two runs of 0.05 s; a second call resumes the folder's own spec and finds
    nothing left to make:

    >>> import tempfile
    >>> from pathlib import Path
    >>> from planetvib.data import DatasetSpec, generate_dataset
    >>> tmp = tempfile.TemporaryDirectory()
    >>> folder = Path(tmp.name) / "ds"
    >>> rep = generate_dataset(folder, DatasetSpec(eccentricities_um=(0.0, 40.0), speeds_rad_s=(121.0,), seeds=1, duration_s=0.05,
    ...                    transient_s=0.0, sample_rate_hz=5120.0), progress=False)
    >>> rep.planned, rep.generated, rep.failed
    (2, 2, [])
    >>> sorted(p.name for p in folder.iterdir()), len(list((folder / "runs").glob("*.mcap")))
    (['dataset.json', 'manifest.parquet', 'runs'], 2)
    >>> again = generate_dataset(folder, progress=False)
    >>> again.already_done, again.generated
    (2, 0)
    >>> tmp.cleanup()
    """
    from planetvib._executor import TaskFailure, run_tasks

    folder = Path(folder)
    spec_path = folder / SPEC_FILE
    if spec_path.is_file():
        saved = DatasetSpec.from_json(spec_path.read_text(), str(spec_path))
        if spec is not None and spec != saved:
            raise ConfigError("folder", str(folder), "a new folder, or this folder's own spec to resume it",
                              "it holds a dataset with a different spec")
        spec = saved
    elif spec is None:
        raise ConfigError("folder", str(folder), f"a dataset folder (with {SPEC_FILE}) to resume")
    t0 = time.perf_counter()
    # planned first: a spec whose runs cannot be made (an unknown preset, a
    # drawn speed out of range) leaves no dataset folder behind
    runs = plan_runs(spec)
    folder.mkdir(parents=True, exist_ok=True)
    (folder / RUNS_DIR).mkdir(exist_ok=True)
    if not spec_path.is_file():
        with atomic_path(spec_path) as tmp:
            tmp.write_text(spec.to_json())
    _clean_temporaries(folder)
    rows = {}
    todo = []
    for r in runs:
        lab = _is_done(folder, r)
        if lab is not None:
            size = (folder / RUNS_DIR / f"{r.run_id}.mcap").stat().st_size
            rows[r.run_id] = _row(r, "done", lab, size=size)
        else:
            rows[r.run_id] = _row(r, "pending", None)
            todo.append(r)
    already = len(runs) - len(todo)
    write_manifest(folder, list(rows.values()))
    if progress and len(todo) >= ESTIMATE_FROM_RUNS:
        # its trial runs warm the cache too
        _say_estimate(spec, len(todo), already, workers=None if scheduler else jobs)
    elif todo and (jobs > 1 or scheduler):
        _warm_numba_cache(spec)
    failed = []
    generated = 0
    last = time.monotonic()
    tasks = [(str(folder), r) for r in todo]
    try:
        for (fold, run), res in run_tasks(_generate_one, tasks, jobs=jobs, scheduler=scheduler, progress=progress,
                                          desc="generating", unit="run"):
            if isinstance(res, TaskFailure):
                failed.append((run.run_id, res.message))
                rows[run.run_id] = _row(run, "failed", None, error=res.message)
            else:
                generated += 1
                rows[run.run_id] = _row(run, "done", res["labels"], size=res["bytes"])
            if time.monotonic() - last > manifest_every_s:
                write_manifest(folder, list(rows.values()))
                last = time.monotonic()
    finally:
        write_manifest(folder, list(rows.values()))
    return GenerationReport(planned=len(runs), already_done=already, generated=generated, failed=failed,
                            wall_s=time.perf_counter() - t0)


def estimate_run_s(spec: DatasetSpec) -> float:
    """About how long one run of the spec takes in one worker, s, from four short trial runs.

    At the lowest and the highest nominal speed, runs of 0.01 and 0.03 s
    (no transient) give the setup time (static equilibrium, the step) and the
    time per simulated second; a run costs the setup plus its duration and
    transient at that rate, averaged over the two speeds.  The kernels are
    compiled (or loaded from numba's cache) first, outside the timing.
    """
    from planetvib.sim import Scenario, simulate

    _warm_numba_cache(spec)
    system = _system(spec.preset)
    per_run = []
    for speed in spec.nominal_speed_bounds():
        t = []
        for dur in (0.01, 0.03):
            sc = Scenario(preset=spec.preset, speed_rad_s=speed, duration_s=dur, transient_s=0.0,
                          sample_rate_hz=spec.sample_rate_hz, encoders=spec.encoders,
                          encoder_lines=spec.encoder_lines, encoder_clock_hz=spec.encoder_clock_hz,
                          accelerometers_deg=spec.accelerometers_deg, transfer_path=spec.transfer_path)
            t0 = time.perf_counter()
            simulate(sc, system=system)
            t.append(time.perf_counter() - t0)
        rate = max((t[1] - t[0]) / 0.02, 0.0)
        setup = max(t[0] - 0.01 * rate, 0.0)
        per_run.append(setup + rate * (spec.duration_s + spec.transient_s))
    return float(sum(per_run) / len(per_run))


def _say_estimate(spec: DatasetSpec, n_todo: int, n_done: int, *, workers: int | None) -> None:
    """One line on stderr before a long generation: the runs to make and about how long they take."""
    from planetvib._executor import say_estimate

    per = estimate_run_s(spec)
    say_estimate(f"generate: {n_todo} runs to make ({n_done} already done)", n_todo, per, workers=workers,
                 basis=f"{per:.1f} s a run, from 4 short trial runs")


def _warm_numba_cache(spec: DatasetSpec) -> None:
    """Compile the kernels once in the parent, so the workers load them from
    numba's on-disk cache instead of each compiling them."""
    from planetvib.sim import Scenario, simulate
    simulate(Scenario(preset=spec.preset, speed_rad_s=spec.nominal_speed_bounds()[0], duration_s=0.002,
                      transient_s=0.0, sample_rate_hz=spec.sample_rate_hz, encoders=spec.encoders,
                      encoder_lines=spec.encoder_lines, encoder_clock_hz=spec.encoder_clock_hz,
                      accelerometers_deg=spec.accelerometers_deg, transfer_path=spec.transfer_path),
             system=_system(spec.preset))


def _spec_speed_range(spec_json) -> tuple[float, float] | None:
    """The speed range of a ``dataset.json`` as read, or None (a list, or no usable range)."""
    r = spec_json.get("speed_range_rad_s") if isinstance(spec_json, dict) else None
    if (isinstance(r, list) and len(r) == 2 and all(isinstance(x, (int, float)) and not isinstance(x, bool)
                                                     for x in r) and math.isfinite(r[0]) and math.isfinite(r[1])
            and r[0] < r[1]):
        return float(r[0]), float(r[1])
    return None


def speed_histogram(manifest, *, speed_range: tuple[float, float] | None = None,
                    bins: int = SPEED_HISTOGRAM_BINS) -> dict:
    """How a dataset's runs spread over their nominal input speed.

    Parameters
    ----------
    manifest : DataFrame
        A dataset's manifest (:func:`read_manifest`); its
        ``speed_nominal_rad_s`` column (``speed_rad_s`` in a manifest
        without it), rad/s, and its ``status`` column.
    speed_range : (float, float), optional
        The spec's ``speed_range_rad_s``, rad/s: ``bins`` equal bins over it.
        None gives one bin per distinct speed (a listed sweep), or ``bins``
        equal bins over the speeds' span when there are more distinct speeds
        than ``bins``.
    bins : int
        The number of bins over a range.

    Returns
    -------
    dict
        ``column`` (the manifest column counted), ``range_rad_s`` (``[LO,
        HI]`` of the bins, or None for one bin per speed) and ``bins``: one
        dict per bin with ``lo_rad_s`` and ``hi_rad_s`` (equal for a bin of
        one listed speed; a range's bins are ``[lo, hi)``, the last
        ``[lo, hi]``), ``runs`` (every run of the plan) and ``done``.
    """
    col = (vocab.LABEL_SPEED_NOMINAL_RAD_S if vocab.LABEL_SPEED_NOMINAL_RAD_S in manifest
           else vocab.LABEL_SPEED_RAD_S)
    import pandas as pd
    speeds = pd.to_numeric(manifest[col], errors="coerce").to_numpy(dtype=float)
    done = (manifest[vocab.MANIFEST_STATUS] == "done").to_numpy()
    ok = np.isfinite(speeds)
    distinct = np.unique(speeds[ok])
    if speed_range is None and len(distinct) > bins:
        speed_range = (float(distinct[0]), float(distinct[-1]))
    if speed_range is None:
        out = [{"lo_rad_s": float(v), "hi_rad_s": float(v), "runs": int(np.sum(speeds == v)),
                "done": int(np.sum((speeds == v) & done))} for v in distinct]
        return {"column": col, "range_rad_s": None, "bins": out}
    edges = np.linspace(speed_range[0], speed_range[1], bins + 1)
    runs, _ = np.histogram(speeds[ok], edges)
    fin, _ = np.histogram(speeds[ok & done], edges)
    out = [{"lo_rad_s": float(a), "hi_rad_s": float(b), "runs": int(n), "done": int(m)}
           for a, b, n, m in zip(edges[:-1], edges[1:], runs, fin)]
    return {"column": col, "range_rad_s": [float(speed_range[0]), float(speed_range[1])], "bins": out}


def dataset_summary(folder) -> dict:
    """Runs per class and speed, the speed histogram, missing or failed runs,
    total duration and size.

    A dataset drawn from a speed range counts its runs per class over the
    whole range (``"none @ 100-400 rad/s"``), since every run has a speed of
    its own; ``speed_histogram`` (:func:`speed_histogram`) shows how they
    spread over it, in :data:`SPEED_HISTOGRAM_BINS` bins.

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> from planetvib.data import DatasetSpec, dataset_summary, generate_dataset
    >>> tmp = tempfile.TemporaryDirectory()
    >>> folder = Path(tmp.name) / "ds"
    >>> _ = generate_dataset(folder, DatasetSpec(eccentricities_um=(0.0,), speeds_rad_s=(121.0,), seeds=1, duration_s=0.05,
    ...                    transient_s=0.0, sample_rate_hz=5120.0), progress=False)
    >>> s = dataset_summary(folder)
    >>> s["runs"], s["done"], s["failed"], round(s["total_duration_s"], 3), s["missing_files"]
    (1, 1, 0, 0.05, [])
    >>> s["per_class_speed"]
    {'none @ 121 rad/s': {'done': 1}}
    >>> s["speed_histogram"]["bins"]
    [{'lo_rad_s': 121.0, 'hi_rad_s': 121.0, 'runs': 1, 'done': 1}]
    >>> tmp.cleanup()
    """
    folder = Path(folder)
    df = read_manifest(folder)
    spec_json = json.loads((folder / SPEC_FILE).read_text()) if (folder / SPEC_FILE).is_file() else None
    df, on_disk = _with_recordings_on_disk(folder, df)
    status = df[vocab.MANIFEST_STATUS]
    done = df[status == "done"]
    out = {"folder": str(folder), "runs": int(len(df)), "done": int(len(done)),
           "pending": int((status == "pending").sum()), "failed": int((status == "failed").sum()),
           "total_duration_s": float(done[vocab.LABEL_DURATION_S].sum()) if len(done) else 0.0,
           "total_bytes": int(done[vocab.MANIFEST_BYTES].sum()) if len(done) else 0}
    hist = speed_histogram(df, speed_range=_spec_speed_range(spec_json))
    speed_col = hist["column"]
    if hist["range_rad_s"] is not None:
        lo, hi = hist["range_rad_s"]
        table = df.groupby([vocab.LABEL_SEVERITY, vocab.MANIFEST_STATUS]).size().unstack(vocab.MANIFEST_STATUS,
                                                                                         fill_value=0)
        out["per_class_speed"] = {f"{sev} @ {lo:g}-{hi:g} rad/s": {k: int(v) for k, v in row.items()}
                                  for sev, row in table.iterrows()}
    else:
        table = (df.groupby([vocab.LABEL_SEVERITY, speed_col, vocab.MANIFEST_STATUS]).size()
                 .unstack(vocab.MANIFEST_STATUS, fill_value=0))
        out["per_class_speed"] = {f"{sev} @ {spd:g} rad/s": {k: int(v) for k, v in row.items()}
                                  for (sev, spd), row in table.iterrows()}
    out["speed_histogram"] = hist
    missing = []
    for _, r in done.iterrows():
        if not (folder / r[vocab.MANIFEST_FILE]).is_file():
            missing.append(r[vocab.MANIFEST_FILE])
    out["missing_files"] = missing
    if spec_json is not None:
        out["spec"] = spec_json
    out["failed_runs"] = df.loc[status == "failed", [vocab.MANIFEST_RUN_ID, vocab.MANIFEST_ERROR]].to_dict("records")
    out["done_not_in_manifest"] = on_disk
    return out


def _with_recordings_on_disk(folder: Path, df: pd.DataFrame) -> tuple[pd.DataFrame, int]:
    """The manifest with every run whose complete recording is on disk counted as done, and how many
    the manifest did not know.

    A killed ``generate`` writes its manifest only every few seconds, so a run
    can be finished on disk and still "pending" there; ``--resume`` trusts the
    recording (``_is_done``: it exists, reads and carries the run's scenario
    hash), and so does this, so that ``inspect`` and ``--resume`` tell the
    same truth.
    """
    from planetvib.data._recording import read_labels
    df = df.copy()
    n = 0
    for i, r in df[df[vocab.MANIFEST_STATUS] != "done"].iterrows():
        path = folder / RUNS_DIR / f"{r[vocab.MANIFEST_RUN_ID]}.mcap"
        if not path.is_file():
            continue
        try:
            lab = read_labels(path)
        except (RecordingError, OSError):
            continue
        if lab.get(vocab.LABEL_SCENARIO_HASH) != r[vocab.MANIFEST_RUN_ID]:
            continue
        df.loc[i, vocab.MANIFEST_STATUS] = "done"
        df.loc[i, vocab.MANIFEST_BYTES] = path.stat().st_size
        if vocab.LABEL_DURATION_S in lab:
            df.loc[i, vocab.LABEL_DURATION_S] = lab[vocab.LABEL_DURATION_S]
        n += 1
    return df, n
