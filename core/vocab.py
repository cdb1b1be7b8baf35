"""The vocabulary of a run, in one place.

Every stage meets the others through a few names and conventions: the
defaults of a run, the keys of its labels and of a dataset's manifest, how
"no noise" is written, and the rule that tells a feature column of a feature
table from a label column.  They live here once; :class:`planetvib.sim.Scenario`,
:class:`planetvib.data.DatasetSpec`, :mod:`planetvib.detect` and the
command line read them from here, so that no stage can disagree with
another about them (issue 17).

Defaults
    :data:`DEFAULT_PRESET`, :data:`DEFAULT_SAMPLE_RATE_HZ`,
    :data:`DEFAULT_DURATION_S` (2 s, the one duration of a run whether it is
    made by ``Scenario()``, ``DatasetSpec()`` or ``planetvib simulate``),
    :data:`DEFAULT_TRANSIENT_S`, :data:`DEFAULT_WINDOW_REVS`, the encoder
    defaults (:data:`DEFAULT_ENCODERS`, :data:`DEFAULT_ENCODER_LINES`,
    :data:`DEFAULT_ENCODER_CLOCK_HZ`).
Label keys
    ``LABEL_*`` (the labels of a run, ``planetvib.run`` in a recording),
    ``MANIFEST_*`` (the columns of ``manifest.parquet``), ``COLUMN_*`` (the
    fixed columns of a feature table).
No noise
    ``snr_db = inf`` (:data:`NO_NOISE_SNR_DB`) in the API, ``null`` in JSON
    (:func:`snr_to_json`, :func:`snr_from_json`); the word ``none`` is
    accepted by the command line only, which turns it into ``inf`` at once.
Feature and label columns
    :data:`FEATURE_RULE`, :func:`is_feature_name`,
    :func:`is_feature_column`, :func:`label_column`: a label column can never
    be taken for a feature.

Errors name the API field (``speed_rad_s``, ``snr_db``); only the command
line knows its flags, and maps each field to its flag where it reports an
error.

Examples
--------
>>> from planetvib import vocab
>>> vocab.DEFAULT_PRESET, vocab.DEFAULT_SAMPLE_RATE_HZ, vocab.DEFAULT_DURATION_S
('paper_compound', 25600.0, 2.0)
>>> vocab.LABEL_SCENARIO_HASH
'scenario_hash'
"""
from __future__ import annotations

import json
import math
from collections.abc import Container
from typing import Any

from planetvib.errors import ConfigError

__all__ = [
    # defaults
    "DEFAULT_PRESET", "DEFAULT_SAMPLE_RATE_HZ", "DEFAULT_DURATION_S", "DEFAULT_TRANSIENT_S",
    "DEFAULT_SPEED_RAD_S", "DEFAULT_SPEEDS_RAD_S", "DEFAULT_ECCENTRICITIES_UM", "DEFAULT_WINDOW_REVS",
    "DEFAULT_SIDEBANDS", "MAX_SPEED_RAD_S",
    # encoders
    "ENCODER_ROLES", "DEFAULT_ENCODERS", "DEFAULT_ENCODER_LINES", "DEFAULT_ENCODER_CLOCK_HZ",
    "check_encoders", "check_encoder_lines", "check_encoder_clock_hz",
    # positioned accelerometers
    "DEFAULT_ACCELEROMETERS_DEG", "TRANSFER_PATHS", "DEFAULT_TRANSFER_PATH", "check_accelerometers_deg",
    "check_transfer_path", "accelerometer_channels",
    # no noise
    "NO_NOISE_SNR_DB", "check_snr_db", "is_noise_free", "snr_to_json", "snr_from_json",
    # labels and columns
    "RUN_LABEL_KEYS", "DATASET_LABEL_KEYS", "MANIFEST_LABEL_KEYS", "MANIFEST_COLUMNS", "RESERVED_COLUMNS",
    "GROUP_COLUMNS", "member_hz_label", "planet_set_hz_label",
    "FEATURE_SEPARATOR", "LABEL_PREFIX", "FEATURE_RULE", "FEATURE_HEADS", "is_feature_name", "is_feature_column", "label_column",
    "label_list",
]

# ============================================================== defaults
#: The gear set of a run when none is named (``sim/presets/paper_compound.toml``).
DEFAULT_PRESET = "paper_compound"
#: Sensor sample rate, Hz.
DEFAULT_SAMPLE_RATE_HZ = 25600.0
#: Recorded duration of a run, s, after the transient.  One value for
#: ``Scenario``, ``DatasetSpec`` and the command line; 2 s is what the
#: command line always gave (``Scenario`` alone said 1 s before).
DEFAULT_DURATION_S = 2.0
#: Simulated and discarded before recording, s.
DEFAULT_TRANSIENT_S = 0.2
#: Input member speed of one run, rad/s: the paper's lower speed.
DEFAULT_SPEED_RAD_S = 121.0
#: The input speeds of a dataset's sweep, rad/s: the paper's two.
DEFAULT_SPEEDS_RAD_S = (121.0, 378.0)
#: The highest input speed a run takes, rad/s: ``Scenario`` accepts
#: ``0 < speed_rad_s <= MAX_SPEED_RAD_S``, and a dataset's speed range
#: (``DatasetSpec.speed_range_rad_s``) is checked against it before any run
#: is planned, spread included.
MAX_SPEED_RAD_S = 1e5
#: The eccentricity levels of a dataset's sweep, µm: the paper's 0-80 µm in 10 µm steps.
DEFAULT_ECCENTRICITIES_UM = (0.0, 10.0, 20.0, 30.0, 40.0, 50.0, 60.0, 70.0, 80.0)
#: Analysis window length, carrier revolutions.
DEFAULT_WINDOW_REVS = 4.0
#: Mesh sidebands +-1..+-K of the feature extraction.
DEFAULT_SIDEBANDS = 3

# ============================================================== encoders
#: The roles an encoder entry may name instead of a member; the simulator
#: resolves each to the preset's member (``input`` is ring 1 on paper_compound).
ENCODER_ROLES = ("input", "output", "carrier")
#: A run records an encoder on the input and one on the output member
#: unless told otherwise (issue 14); ``()`` records none.
DEFAULT_ENCODERS = ("input", "output")
#: Marks per revolution of every encoder.
DEFAULT_ENCODER_LINES = 1024
#: The counter clock that times the edges, Hz (edge times are whole ticks).
DEFAULT_ENCODER_CLOCK_HZ = 80e6

_NAME_FORBIDDEN = set(",/ \t\n\r")


def check_encoders(encoders: Any, *, field: str = "encoders") -> tuple[str, ...]:
    """Check the form of an encoder list and return it as a tuple.

    Only the form: each entry is a member name (``ring1``) or a role of
    :data:`ENCODER_ROLES`; the simulator resolves names against the preset.

    Parameters
    ----------
    encoders : tuple or list of str
        Member names or roles, each at most once; ``()`` for no encoder.
    field : str
        The field an error names.

    Returns
    -------
    tuple of str

    Raises
    ------
    ConfigError
        A string instead of a list, an empty or blank entry, an entry with a
        comma, slash or white space, the word ``none`` (write ``()``), or an
        entry given twice.

    Examples
    --------
    >>> check_encoders(["input", "ring2"])
    ('input', 'ring2')
    >>> check_encoders(())
    ()
    >>> check_encoders(("input", "input"))
    Traceback (most recent call last):
    ...
    planetvib.errors.ConfigError: encoders: got ('input', 'input'), expected each member or role at most once
    """
    if isinstance(encoders, str) or not isinstance(encoders, (tuple, list)):
        raise ConfigError(field, encoders, "a list of member names or roles "
                          f"({', '.join(ENCODER_ROLES)}), or an empty list for none",
                          hint=f"e.g. {list(DEFAULT_ENCODERS)}")
    out = tuple(encoders)
    for e in out:
        if not isinstance(e, str) or not e or e != e.strip() or _NAME_FORBIDDEN & set(e):
            raise ConfigError(field, out, "member names or roles: non-empty, without commas, slashes or spaces",
                              hint=f"roles: {', '.join(ENCODER_ROLES)}")
        if e.lower() == "none":
            raise ConfigError(field, out, "member names or roles", hint="an empty list records no encoder")
    if len(set(out)) != len(out):
        raise ConfigError(field, out, "each member or role at most once")
    return out


def check_encoder_lines(lines: Any, *, field: str = "encoder_lines") -> int:
    """Check an encoder's marks per revolution (an integer >= 1).

    Examples
    --------
    >>> check_encoder_lines(1024)
    1024
    >>> check_encoder_lines(0)
    Traceback (most recent call last):
    ...
    planetvib.errors.ConfigError: encoder_lines: got 0, expected an integer number of marks per revolution >= 1
    """
    if isinstance(lines, bool) or not isinstance(lines, int) or lines < 1:
        raise ConfigError(field, lines, "an integer number of marks per revolution >= 1")
    return int(lines)


def check_encoder_clock_hz(clock_hz: Any, *, field: str = "encoder_clock_hz") -> float:
    """Check an encoder counter clock, Hz (finite, > 0).

    Examples
    --------
    >>> check_encoder_clock_hz(80e6)
    80000000.0
    >>> check_encoder_clock_hz(float("inf"))
    Traceback (most recent call last):
    ...
    planetvib.errors.ConfigError: encoder_clock_hz: got inf, expected a finite counter clock frequency > 0 Hz
    """
    if (isinstance(clock_hz, bool) or not isinstance(clock_hz, (int, float)) or not math.isfinite(clock_hz)
            or clock_hz <= 0):
        raise ConfigError(field, clock_hz, "a finite counter clock frequency > 0 Hz")
    return float(clock_hz)


# ============================================================== positioned accelerometers
#: The angles (integer degrees, fixed frame) of the accelerometers on the sensor member's rim; ``()``
#: records none, and a run records the rigid-body channels (``ring2.alpha_z``, ``ring2.ax``,
#: ``ring2.ay``) alone, as every run did before positioned accelerometers (issue 16).
DEFAULT_ACCELEROMETERS_DEG: tuple[int, ...] = ()
#: How a planet's ring-mesh force reaches a positioned accelerometer (``planetvib.sim._accelerometer``):
#: ``"planet-pass"`` adds each planet's dynamic mesh force weighted by a window of its angular distance
#: from the sensor (McFadden & Smith 1985); ``"none"`` gives the rigid-body kinematics of the rim alone.
TRANSFER_PATHS = ("planet-pass", "none")
DEFAULT_TRANSFER_PATH = "planet-pass"


def check_accelerometers_deg(angles: Any, *, field: str = "accelerometers_deg") -> tuple[int, ...]:
    """Check a list of accelerometer angles and return it as a tuple of ints.

    Each angle is a whole number of degrees in [0, 360), the place of one
    accelerometer on the rim in the fixed frame, each at most once (the
    angle names the channels ``<member>.tan<deg>`` and ``<member>.rad<deg>``).

    Examples
    --------
    >>> check_accelerometers_deg([0, 90, 225])
    (0, 90, 225)
    >>> check_accelerometers_deg([45.0])
    (45,)
    >>> check_accelerometers_deg([360])
    Traceback (most recent call last):
    ...
    planetvib.errors.ConfigError: accelerometers_deg: got [360], expected whole degrees in [0, 360), each at most once
    """
    expected = "whole degrees in [0, 360), each at most once"
    if isinstance(angles, (str, bytes)) or not isinstance(angles, (tuple, list)):
        raise ConfigError(field, angles, "a list of " + expected, hint="e.g. [0, 90]; an empty list for none")
    out = []
    for a in angles:
        if (isinstance(a, bool) or not isinstance(a, (int, float)) or not math.isfinite(a) or a != int(a)
                or not 0 <= a < 360):
            raise ConfigError(field, list(angles), expected)
        out.append(int(a))
    if len(set(out)) != len(out):
        raise ConfigError(field, list(angles), expected)
    return tuple(out)


def check_transfer_path(path: Any, *, field: str = "transfer_path") -> str:
    """Check a transfer-path model name (one of :data:`TRANSFER_PATHS`).

    Examples
    --------
    >>> check_transfer_path("none")
    'none'
    """
    if path not in TRANSFER_PATHS:
        raise ConfigError(field, path, "one of " + ", ".join(repr(t) for t in TRANSFER_PATHS))
    return path


def accelerometer_channels(member: str, angles_deg) -> list[str]:
    """The channel names of positioned accelerometers: tangential then radial per angle.

    Examples
    --------
    >>> accelerometer_channels("ring2", (0, 225))
    ['ring2.tan0', 'ring2.rad0', 'ring2.tan225', 'ring2.rad225']
    """
    return [f"{member}.{kind}{int(a)}" for a in angles_deg for kind in ("tan", "rad")]


# ============================================================== no noise
#: The one spelling of "no measurement noise" in the API: an infinite SNR.
#: JSON (scenarios, specs, labels) writes it as ``null``; the command line
#: also takes the word ``none``.
NO_NOISE_SNR_DB = math.inf


def check_snr_db(snr_db: Any, *, field: str = "snr_db") -> float:
    """Check an SNR in dB: a number, or ``inf`` for no noise.

    Examples
    --------
    >>> check_snr_db(20)
    20.0
    >>> check_snr_db(NO_NOISE_SNR_DB)
    inf
    >>> check_snr_db(None)
    Traceback (most recent call last):
    ...
    planetvib.errors.ConfigError: snr_db: got None, expected a number in dB, or inf for no noise
    """
    if (isinstance(snr_db, bool) or not isinstance(snr_db, (int, float)) or math.isnan(snr_db)
            or snr_db == -math.inf):
        raise ConfigError(field, snr_db, "a number in dB, or inf for no noise")
    return float(snr_db)


def is_noise_free(snr_db: float | None) -> bool:
    """True for the no-noise SNR, in the API's form (inf) or JSON's (None).

    Examples
    --------
    >>> is_noise_free(float("inf")), is_noise_free(None), is_noise_free(20.0)
    (True, True, False)
    """
    return snr_db is None or snr_db == NO_NOISE_SNR_DB


def snr_to_json(snr_db: float) -> float | None:
    """An SNR as JSON holds it: ``None`` (``null``) for no noise, else a float.

    Examples
    --------
    >>> snr_to_json(float("inf")), snr_to_json(20)
    (None, 20.0)
    """
    return None if is_noise_free(snr_db) else float(snr_db)


def snr_from_json(value: float | None) -> float:
    """An SNR read from JSON: ``null`` (None) is no noise, ``inf``.

    Examples
    --------
    >>> snr_from_json(None), snr_from_json(20)
    (inf, 20.0)
    """
    return NO_NOISE_SNR_DB if value is None else check_snr_db(value)


# ============================================================== label keys
# The labels of a run (planetvib.sim's run_labels; docs/design.md, "Recording").
LABEL_PRESET = "preset"
LABEL_SCENARIO_HASH = "scenario_hash"
LABEL_PLANETVIB_VERSION = "planetvib_version"
LABEL_ECCENTRICITY_UM = "eccentricity_um"
LABEL_SEVERITY = "severity"
LABEL_PLANETS = "planets"
LABEL_PLANET_ECCENTRICITY_UM = "planet_eccentricity_um"
LABEL_PLANET_PHASE_DEG = "planet_phase_deg"
#: Each planet set's eccentricity split by cyclic pattern (``planetvib.sim.pattern_labels``): the in-phase
#: amplitude ``sqrt(|D_0|^2 / N)`` and the sequential one ``sqrt(sum_{k != 0} |D_k|^2 / N)``, µm, one value
#: per planet set; over all sets, the squares sum to the planets' sum of squared eccentricities (Parseval).
LABEL_PATTERN_IN_PHASE_UM = "pattern_in_phase_um"
LABEL_PATTERN_SEQUENTIAL_UM = "pattern_sequential_um"
LABEL_SPEED_RAD_S = "speed_rad_s"
LABEL_LOAD_NM = "load_nm"
LABEL_SEED = "seed"
LABEL_SNR_DB = "snr_db"
LABEL_SAMPLE_RATE_HZ = "sample_rate_hz"
LABEL_DURATION_S = "duration_s"
LABEL_INPUT_MEMBER = "input_member"
# the kinematic labels, Hz (besides one ``<member>_hz`` per central member
# and one ``planet_<set>_hz`` per planet set: see the functions below)
LABEL_CARRIER_HZ = "carrier_hz"
LABEL_MESH_HZ = "mesh_hz"
LABEL_PLANET_PASS_HZ = "planet_pass_hz"
# the labels a dataset adds to each of its runs (planetvib.data)
LABEL_SPEED_NOMINAL_RAD_S = "speed_nominal_rad_s"
LABEL_DATASET_SEED = "dataset_seed"
LABEL_SNR_NOMINAL_DB = "snr_nominal_db"

#: The fixed keys of a run's labels, in the order a run writes them.
RUN_LABEL_KEYS = (LABEL_PRESET, LABEL_SCENARIO_HASH, LABEL_PLANETVIB_VERSION, LABEL_ECCENTRICITY_UM,
                  LABEL_SEVERITY, LABEL_PLANETS, LABEL_PLANET_ECCENTRICITY_UM, LABEL_PLANET_PHASE_DEG,
                  LABEL_PATTERN_IN_PHASE_UM, LABEL_PATTERN_SEQUENTIAL_UM, LABEL_SPEED_RAD_S, LABEL_LOAD_NM, LABEL_SEED, LABEL_SNR_DB, LABEL_SAMPLE_RATE_HZ,
                  LABEL_DURATION_S, LABEL_INPUT_MEMBER, LABEL_CARRIER_HZ, LABEL_MESH_HZ, LABEL_PLANET_PASS_HZ)
#: The keys a dataset adds to the labels of each run.
DATASET_LABEL_KEYS = (LABEL_SPEED_NOMINAL_RAD_S, LABEL_DATASET_SEED, LABEL_SNR_NOMINAL_DB)

# the columns of a dataset's manifest.parquet, besides the labels
MANIFEST_RUN_ID = "run_id"
MANIFEST_FILE = "file"
MANIFEST_STATUS = "status"
MANIFEST_ERROR = "error"
MANIFEST_BYTES = "bytes"
#: The labels a manifest row carries, in column order.
MANIFEST_LABEL_KEYS = (LABEL_ECCENTRICITY_UM, LABEL_SEVERITY, LABEL_SPEED_NOMINAL_RAD_S, LABEL_SPEED_RAD_S,
                       LABEL_LOAD_NM, LABEL_SNR_DB, LABEL_SNR_NOMINAL_DB, LABEL_DATASET_SEED, LABEL_SEED,
                       LABEL_PRESET, LABEL_DURATION_S, LABEL_SAMPLE_RATE_HZ, LABEL_MESH_HZ, LABEL_CARRIER_HZ)
#: Every column of a manifest, in order.
MANIFEST_COLUMNS = (MANIFEST_RUN_ID, MANIFEST_FILE, MANIFEST_STATUS, MANIFEST_ERROR, MANIFEST_BYTES,
                    LABEL_SCENARIO_HASH) + MANIFEST_LABEL_KEYS

# the fixed columns of a feature table, before its labels and features
COLUMN_FILE = "file"
COLUMN_WINDOW = "window"
COLUMN_T_START_S = "t_start_s"
#: Columns of a feature table that no label may take.
RESERVED_COLUMNS = (COLUMN_FILE, COLUMN_WINDOW, COLUMN_T_START_S)
#: The columns that name a run's group, in the order a detector tries them.
GROUP_COLUMNS = (LABEL_SCENARIO_HASH, COLUMN_FILE)


def member_hz_label(member: str) -> str:
    """The label key of a central member's rotation frequency, Hz.

    Examples
    --------
    >>> member_hz_label("ring1")
    'ring1_hz'
    """
    return f"{member}_hz"


def planet_set_hz_label(planet_set: str) -> str:
    """The label key of a planet set's rotation relative to the carrier, Hz.

    Examples
    --------
    >>> planet_set_hz_label("long")
    'planet_long_hz'
    """
    return f"planet_{planet_set}_hz"


# ============================================================== features and labels
#: Separates a feature's channel from its name: ``<channel>.<feature>``.
FEATURE_SEPARATOR = "."
#: The prefix of a label column whose own name would read as a feature
#: (a dot in it) or that clashes with another column: no feature starts with it.
LABEL_PREFIX = "label."

#: How a feature column is recognised (also written into the model card).
FEATURE_RULE = ("a feature column is a numeric, non-boolean column whose name contains a dot "
                "('<channel>.<feature>', e.g. 'ring2.ax.rms') and does not start with 'label.'; "
                "a label column's name has no dot, or starts with 'label.'")

#: The first word after the channel of every per-channel feature of the feature stage
#: (``features/FEATURES.md``; ``rms`` of ``ring2.ax.rms``, ``env`` of ``ring2.ax.env.mean``), besides the
#: ``band_*`` and ``mesh<h>`` words: where a channel name (which may hold dots) ends.  Kept here so that
#: scoring finds a feature's channel without importing the feature stage (numba; issue 18's cold
#: ``score``); ``tests/test_cold_score.py`` checks it against ``planetvib.features.feature_names``.
FEATURE_HEADS = frozenset((
    "centroid_hz", "clearance", "crest", "env", "er", "fm0", "fm4", "impulse", "kurtosis", "m6a", "m8a",
    "mean", "na4", "p2p", "peak", "rms", "shape", "sk_max", "sk_max_hz", "sk_mean", "skewness",
    "speed_rad_s", "spread_hz", "std"))


def is_feature_name(name: Any) -> bool:
    """Whether a column name is a feature's by :data:`FEATURE_RULE` (the name part).

    Parameters
    ----------
    name : any
        A column name; a name that is not a string is never a feature's.

    Examples
    --------
    >>> is_feature_name("ring2.ax.rms")
    True
    >>> is_feature_name("eccentricity_um"), is_feature_name("label.ring2.ax.rms")
    (False, False)
    """
    return isinstance(name, str) and FEATURE_SEPARATOR in name and not name.startswith(LABEL_PREFIX)


def is_feature_column(name: Any, dtype: Any) -> bool:
    """Whether a column is a feature column: its name by :func:`is_feature_name`,
    its dtype numeric and not boolean.

    Parameters
    ----------
    name : any
        The column name.
    dtype : numpy or pandas dtype
        The column's dtype (``df[name].dtype``).

    Examples
    --------
    >>> import numpy as np
    >>> is_feature_column("ring2.ax.rms", np.dtype("float64"))
    True
    >>> is_feature_column("ring2.ax.flag", np.dtype("bool")), is_feature_column("rms", np.dtype("float64"))
    (False, False)
    """
    if not is_feature_name(name):
        return False
    from pandas.api.types import is_bool_dtype, is_numeric_dtype
    return bool(is_numeric_dtype(dtype) and not is_bool_dtype(dtype))


def label_list(value: Any) -> list | None:
    """A list-valued label (``planets``, ``planet_eccentricity_um``, ...) as a list, or None.

    A run's labels hold lists; a feature table or a manifest holds them as
    JSON text.  Anything else (a number, a missing value, text that is not a
    JSON list) gives None.

    Examples
    --------
    >>> label_list('[1.5, 2.0]'), label_list(["p1", "p2"]), label_list("p1"), label_list(None)
    ([1.5, 2.0], ['p1', 'p2'], None, None)
    """
    if isinstance(value, str):
        try:
            value = json.loads(value)
        except ValueError:
            return None
    if isinstance(value, (list, tuple)) or type(value).__name__ == "ndarray":
        return list(value)
    return None


def label_column(name: Any, *, taken: Container[str] = ()) -> str:
    """The column a label is stored under in a feature table.

    A label keeps its name unless the name would read as a feature's (it has
    a dot) or is ``taken`` (a reserved column, a feature, an earlier label);
    then it gets :data:`LABEL_PREFIX`, as often as it takes to be free.  The
    result is never a feature name, whatever the label's value.

    Parameters
    ----------
    name : any
        The label's key (converted with ``str``).
    taken : container of str
        Column names already in use (anything ``in`` works on: a set, a
        dict's keys, ``RESERVED_COLUMNS``).

    Returns
    -------
    str

    Examples
    --------
    >>> label_column("eccentricity_um")
    'eccentricity_um'
    >>> label_column("ring2.ax.rms")
    'label.ring2.ax.rms'
    >>> label_column("rms", taken={"rms"})
    'label.rms'
    >>> label_column("file", taken={*RESERVED_COLUMNS, "label.file"})
    'label.label.file'
    """
    name = str(name)
    if is_feature_name(name) or name in taken:
        name = LABEL_PREFIX + name
        while name in taken:
            name = LABEL_PREFIX + name
    return name
