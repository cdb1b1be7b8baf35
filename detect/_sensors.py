"""Sensor sets: which feature columns come from which kind of sensor.

A feature column is named ``<channel>.<feature>`` (``features/FEATURES.md``).
The shaft-encoder families are named ``enc.<encoder>.<...>`` (instantaneous
angular speed of one encoder) and ``te.<input>-<output>.<...>``
(transmission error between two encoders); every other feature comes from
the vibration channels (the ring-gear accelerometers and the tachometer
that order-tracks them).

Why it matters: a ring-gear accelerometer barely sees the in-phase
eccentricity pattern of a planet set, which is a transmission error that
the shafts carry (``docs/design.md``, "What a sensor can see"); an
encoder sees it.  ``train(sensors=...)`` restricts a model to one set, and
``evaluate`` reports the held-out-seed figures of each set side by side.
"""
from __future__ import annotations

import re
from collections.abc import Mapping

import pandas as pd

from planetvib import vocab
from planetvib.errors import ConfigError, ModelError

from ._table import _short, feature_columns

__all__ = ["SENSOR_SETS", "SET_HEADS", "ENCODER_PREFIXES", "SHARED_FEATURES", "SENSOR_WORDS", "sensor_of",
           "select_sensors", "sensor_columns", "accel_channel", "encoder_names", "describe_channel",
           "describe_encoder", "sensor_text", "accepted_units", "sensor_needs", "MissingSensorsError",
           "missing_features_error"]

#: The sensor sets a model can be restricted to.
SENSOR_SETS = ("accel", "encoders", "all")

#: Name prefixes of the shaft-encoder feature families.
ENCODER_PREFIXES = ("enc.", "te.")

#: Features that every sensor set may use, by exact name: the input member's measured speed
#: (``features/FEATURES.md``, "Speed"), which comes from the tachometer or the input encoder, whichever
#: the recording has.  No channel or encoder of its own: a model of either set can use it as a covariate.
SHARED_FEATURES = ("input.speed_rad_s",)

#: How messages and reports call each kind of sensor.
SENSOR_WORDS = {"accel": "accelerometers", "encoders": "shaft encoders"}
#: How report tables, plots and the demo head each sensor set (:data:`SENSOR_SETS`).
SET_HEADS = {**SENSOR_WORDS, "all": "both"}


def sensor_of(name: str) -> str:
    """The sensor kind of one feature column: ``"encoders"``, ``"accel"`` or ``"shared"`` (:data:`SHARED_FEATURES`).

    Examples
    --------
    >>> sensor_of("te.ring1-sun.rms"), sensor_of("ring2.alpha_z.mesh1"), sensor_of("input.speed_rad_s")
    ('encoders', 'accel', 'shared')
    """
    if name in SHARED_FEATURES:
        return "shared"
    return "encoders" if name.startswith(ENCODER_PREFIXES) else "accel"


def select_sensors(names: list[str], sensors: str) -> list[str]:
    """The feature columns of ``names`` that belong to the sensor set ``sensors``.

    Parameters
    ----------
    names : list of str
        Feature column names.
    sensors : {"accel", "encoders", "all"}
        ``"accel"``: the vibration channels (and the tachometer's order
        tracking); ``"encoders"``: the ``enc.*`` and ``te.*`` families;
        ``"all"``: every feature.  Both sets also take the
        :data:`SHARED_FEATURES` (the measured input speed).

    Returns
    -------
    list of str
        In the order of ``names``; may be empty (the caller says why).

    Examples
    --------
    >>> select_sensors(["ring2.ax.rms", "enc.sun.ias.rms"], "encoders")
    ['enc.sun.ias.rms']
    >>> select_sensors(["input.speed_rad_s", "ring2.ax.rms", "enc.sun.ias.rms"], "encoders")
    ['input.speed_rad_s', 'enc.sun.ias.rms']
    """
    if sensors not in SENSOR_SETS:
        raise ConfigError("sensors", sensors, "one of " + ", ".join(repr(s) for s in SENSOR_SETS))
    if sensors == "all":
        return list(names)
    return [n for n in names if sensor_of(n) in (sensors, "shared")]


def sensor_columns(df, sensors: str) -> list[str] | None:
    """The feature columns of the table ``df`` in the sensor set ``sensors``.

    Returns
    -------
    list of str or None
        None when ``df`` is not a table or has no feature column at all (the
        caller's own check says so); otherwise a non-empty list.

    Raises
    ------
    ConfigError
        ``sensors`` is not one of :data:`SENSOR_SETS`, or the table has no
        feature of that set (the message names the kinds it has).
    """
    select_sensors([], sensors)            # the value itself, whatever the table
    if not isinstance(df, pd.DataFrame):
        return None
    names = feature_columns(df)
    if not names:
        return None
    chosen = select_sensors(names, sensors)
    if all(sensor_of(n) == "shared" for n in chosen):   # the speed alone is no sensor set
        has = [k for k in ("accel", "encoders") if any(sensor_of(n) == k for n in names)]
        raise ConfigError("sensors", sensors, "a sensor set the feature table has features of: "
                          + ", ".join(repr(k) for k in has + ["all"]),
                          hint=f"the table's {len(names)} feature columns all come from the "
                               f"{SENSOR_WORDS[has[0]]}: {_short(_families(sensor_needs(names)))}; "
                               + ("encoder features (enc.*, te.*) come from recordings with shaft encoders"
                                  if sensors == "encoders" else
                                  "accelerometer features come from recordings with vibration channels"))
    return chosen


# ------------------------------------------------------------ what a model needs
def _feature_heads() -> frozenset[str]:
    """The first word of every per-channel feature (``rms``, ``env``; ``mesh1`` and ``band_*`` by
    :data:`_HEAD`): :data:`planetvib.vocab.FEATURE_HEADS`."""
    return vocab.FEATURE_HEADS


_HEAD = re.compile(r"^(mesh\d+|band_\w+)$")


def accel_channel(name: str) -> str:
    """The channel of an accelerometer feature: ``ring2.alpha_z`` of ``ring2.alpha_z.mesh1.sb+1p``.

    Channel names may hold dots and so may feature names (``env.mean``); the
    channel ends before the first word that starts a feature of the feature
    stage (``features/FEATURES.md``), else before the last word.

    Examples
    --------
    >>> accel_channel("ring2.ax.env.mean"), accel_channel("a1.rms"), accel_channel("ring2.ay.custom")
    ('ring2.ax', 'a1', 'ring2.ay')
    """
    words = name.split(".")
    heads = _feature_heads()
    for i in range(1, len(words)):
        if words[i] in heads or _HEAD.match(words[i]):
            return ".".join(words[:i])
    return ".".join(words[:-1]) or name


def encoder_names(name: str) -> tuple[str, ...]:
    """The encoders an encoder feature comes from: one for ``enc.<name>.ias.*``, two for ``te.<in>-<out>.*``.

    Examples
    --------
    >>> encoder_names("enc.sun.ias.rms"), encoder_names("te.ring1-sun.c1")
    (('sun',), ('ring1', 'sun'))
    """
    if name.startswith("enc."):
        rest = name[len("enc."):]
        cut = rest.find(".ias.")
        return (rest[:cut] if cut > 0 else rest.split(".", 1)[0],)
    pair = name[len("te."):].split(".", 1)[0]
    a, sep, b = pair.partition("-")
    return (a, b) if sep and a and b else (pair,)


# ------------------------------------------------------------ what a channel is
#: The quantity (and unit, and place) of a channel whose name planetvib does not know: a user's column.
UNKNOWN = "unknown"
#: The unit of such a channel: whatever the file recorded (planetvib does not convert it).
AS_RECORDED = "as recorded"

_RIM = re.compile(r"^(?P<member>[A-Za-z]\w*)\.(?P<kind>tan|rad)(?P<deg>0|[1-9]\d{0,2})$")
_RIGID = {"alpha_z": ("angular acceleration", "rad/s^2", "{m} (rigid body)"),
          "ax": ("acceleration along fixed X", "m/s^2", "{m} centre"),
          "ay": ("acceleration along fixed Y", "m/s^2", "{m} centre")}
#: sensor_msgs/msg/Imu: linear_acceleration (m/s^2) and angular_velocity (rad/s) in the IMU's own frame
_IMU = {f"imu.{q}{axis}": (f"{what} along the IMU's {axis} axis", unit, "the IMU (its own frame)")
        for q, what, unit in (("a", "acceleration", "m/s^2"), ("w", "angular velocity", "rad/s")) for axis in "xyz"}


def _member_words(member: str) -> str:
    """``ring 2`` of ``ring2``: a member's name as a person reads it."""
    m = re.match(r"^(?P<word>[A-Za-z_]*[A-Za-z])(?P<number>\d+)$", member)
    return f"{m['word']} {m['number']}" if m else member


def describe_channel(name: str) -> dict:
    """What a vibration channel measures, by its name: ``{"name", "quantity", "unit", "place"}``.

    The channels of a simulated run: ``<member>.tan<deg>`` and
    ``<member>.rad<deg>``, the tangential and radial acceleration (m/s^2)
    of an accelerometer on the outer radius of the member's rim at ``deg``
    whole degrees of the fixed frame (issue 16); ``<member>.alpha_z``, the
    member's rigid-body angular acceleration (rad/s^2); ``<member>.ax``,
    ``<member>.ay``, the acceleration of its centre along the fixed X and Y
    axes (m/s^2).  A ROS 2 Imu's ``imu.ax`` ... ``imu.wz`` are those of
    ``sensor_msgs/msg/Imu``, in the IMU's own frame.  Any other name (a
    user's column) is of quantity :data:`UNKNOWN`, unit :data:`AS_RECORDED`.

    Examples
    --------
    >>> describe_channel("ring2.tan0")
    {'name': 'ring2.tan0', 'quantity': 'tangential acceleration', 'unit': 'm/s^2', 'place': 'ring 2 rim at 0 deg'}
    >>> describe_channel("ring2.rad225")["quantity"], describe_channel("ring2.alpha_z")["unit"]
    ('radial acceleration', 'rad/s^2')
    >>> sensor_text(describe_channel("ring2.ax")), sensor_text(describe_channel("a1"))
    ('acceleration along fixed X, m/s^2, ring 2 centre', 'quantity unknown, unit as recorded')
    """
    m = _RIM.match(name)
    if m and int(m["deg"]) < 360:
        what = "tangential" if m["kind"] == "tan" else "radial"
        return {"name": name, "quantity": f"{what} acceleration", "unit": "m/s^2",
                "place": f"{_member_words(m['member'])} rim at {int(m['deg'])} deg"}
    member, _, tail = name.rpartition(".")
    if name in _IMU:
        quantity, unit, place = _IMU[name]
    elif member and re.match(r"^[A-Za-z]\w*$", member) and tail in _RIGID:
        quantity, unit, place = _RIGID[tail]
        place = place.format(m=_member_words(member))
    else:
        quantity, unit, place = UNKNOWN, AS_RECORDED, UNKNOWN
    return {"name": name, "quantity": quantity, "unit": unit, "place": place}


def describe_encoder(member: str) -> dict:
    """What a shaft encoder records, by the member it sits on (its name): ``{"name", "quantity", "unit", "place"}``.

    Examples
    --------
    >>> sensor_text(describe_encoder("sun"))
    'edge times of an incremental encoder, s, on member sun'
    """
    return {"name": member, "quantity": "edge times of an incremental encoder", "unit": "s",
            "place": f"on member {member}"}


def sensor_text(d: Mapping) -> str:
    """``"tangential acceleration, m/s^2, ring 2 rim at 0 deg"``: a description of :func:`describe_channel` in words.

    Parameters
    ----------
    d : mapping
        A description with ``quantity``, ``unit`` and ``place``
        (:func:`describe_channel`, :func:`describe_encoder`, or an entry of
        a model card's ``sensor_needs``).

    Returns
    -------
    str
        Quantity, unit and place; for a channel planetvib does not know
        (quantity :data:`UNKNOWN`), the unit alone.

    Examples
    --------
    >>> sensor_text(describe_channel("ring2.tan0"))
    'tangential acceleration, m/s^2, ring 2 rim at 0 deg'
    >>> sensor_text({"name": "a1", "quantity": "unknown", "unit": "as recorded", "place": "unknown"})
    'quantity unknown, unit as recorded'
    """
    if d.get("quantity") == UNKNOWN:
        return f"quantity unknown, unit {d.get('unit', AS_RECORDED)}"
    return f"{d['quantity']}, {d['unit']}, {d['place']}"


def _family(name: str) -> str:
    """``enc.sun.*``, ``te.ring1-sun.*`` or ``ring2.ax.*``: the family pattern of one feature."""
    if sensor_of(name) == "shared":
        return name
    if sensor_of(name) == "accel":
        return accel_channel(name) + ".*"
    if name.startswith("enc."):
        return f"enc.{encoder_names(name)[0]}.*"
    return "te." + name[len("te."):].split(".", 1)[0] + ".*"


def sensor_needs(names) -> dict:
    """What a model on the features ``names`` needs of a recording, per kind of sensor (the card's ``sensor_needs``).

    Returns
    -------
    dict
        Only the kinds present.  ``{"accel": {"channels": [...], "families":
        ["ring2.ax.*", ...], "n_features": n}, "encoders": {"encoders":
        ["ring1", "sun"], "families": ["enc.ring1.*", "te.ring1-sun.*"],
        "n_features": m}, "shared": {"features": ["input.speed_rad_s"],
        "n_features": 1}}``; names in the order of first appearance.  The
        accelerometer and encoder entries also hold ``"described"``: per
        channel :func:`describe_channel`, per encoder
        :func:`describe_encoder` (quantity, unit, place).  The shared
        features need no channel or encoder of their own (the tachometer or
        the input encoder gives the speed).

    Examples
    --------
    >>> sensor_needs(["ring2.ax.rms", "te.ring1-sun.c1"])["encoders"]["encoders"]
    ['ring1', 'sun']
    """
    out: dict = {}
    for n in names:
        kind = sensor_of(n)
        if kind == "shared":
            entry = out.setdefault("shared", {"features": [], "n_features": 0})
            entry["features"].append(n)
            entry["n_features"] += 1
            continue
        entry = out.setdefault(kind, {("channels" if kind == "accel" else "encoders"): [], "families": [],
                                      "n_features": 0})
        parts = [accel_channel(n)] if kind == "accel" else list(encoder_names(n))
        key = "channels" if kind == "accel" else "encoders"
        entry[key] += [x for x in parts if x not in entry[key]]
        fam = _family(n)
        if fam not in entry["families"]:
            entry["families"].append(fam)
        entry["n_features"] += 1
    if "accel" in out:
        out["accel"]["described"] = [describe_channel(c) for c in out["accel"]["channels"]]
    if "encoders" in out:
        out["encoders"]["described"] = [describe_encoder(e) for e in out["encoders"]["encoders"]]
    return out


def _families(needs: dict) -> list[str]:
    return [f for kind in ("accel", "encoders") for f in needs.get(kind, {}).get("families", [])]


# ----------------------------------------------------------- a missing sensor
#: How a reader is told about each kind of sensor, as (field, API spelling,
#: what for): the fields and keywords of :func:`planetvib.data.read_recording`;
#: the command line passes its flags to :meth:`MissingSensorsError.with_flags`.
_MAPPING = {
    "accel": [("channels", "channels={NAME: COLUMN}", "to name the vibration columns of a CSV, WAV, MATLAB or NPY "
                                                       "file")],
    "encoders": [("encoders", "encoders={NAME: COLUMN}", "for the edge-time columns (s) of a CSV file"),
                 ("joints", "joints={JOINT: MEMBER}", "for the joint angles of a ROS 2 JointState bag")],
}
_LINES = ("encoder_lines", "encoder_lines=N")
#: The reader field that converts a channel to m/s^2, and the unit it converts to.
_UNITS_FIELD, _SI_ACCEL = "channel_units", "m/s^2"


def accepted_units() -> tuple[str, ...]:
    """The units a reader converts to m/s^2 (``channel_units``, :data:`planetvib.data.ACCELERATION_UNITS`)."""
    from planetvib.data import ACCELERATION_UNITS    # the readers' table: one list of units
    return tuple(ACCELERATION_UNITS)


def is_kinematic(name: str) -> bool:
    """Whether an accelerometer feature needs the kinematics (an order-domain line or a TSA indicator).

    Examples
    --------
    >>> is_kinematic("ring2.tan0.mesh1.sb-1p"), is_kinematic("ring2.tan0.rms")
    (True, False)
    """
    from planetvib.features import KINEMATIC_FAMILIES

    from ._domain import accel_family       # _domain imports this module: here, not at the top
    return accel_family(name) in KINEMATIC_FAMILIES


def _some(n: int, one: str, many: str) -> str:
    return one if n == 1 else many


class MissingSensorsError(ModelError):
    """A feature table lacks features a model needs, said per sensor.

    The message names the sensors (encoders, accelerometer channels) whose
    features are missing, what each measures (quantity, unit, place:
    :func:`describe_channel`, :func:`describe_encoder`), which channels the
    table has, and how a reader is told where they are in a file.

    Attributes
    ----------
    missing : list of str
        The model's features that the table lacks.
    n_model : int
        How many features the model has.
    needs : dict
        :func:`sensor_needs` of the model's features.
    lacking : dict
        Per kind of sensor with missing features: ``{"needed": [...],
        "absent": [...], "present": [...]}`` (channel or encoder names; an
        absent one has no feature at all in the table); for ``"accel"`` also
        ``"channels"``, every accelerometer channel the table has features of.
    n_files : int or None
        Files in the table (for the wording).
    columns : list of str or None
        The file's columns, when the caller read them (:meth:`with_columns`):
        the columns the message offers to map.  None: the table's channels
        that the model does not use.

    Examples
    --------
    A table extracted from a file without shaft encoders, for a model that
    uses both kinds of sensor (:func:`missing_features_error` builds the
    error; :meth:`planetvib.detect.TrainedModel.predict` raises it):

    >>> import pandas as pd
    >>> table = pd.DataFrame({"file": ["rig.csv"] * 2, "ring2.tan0.rms": [0.8, 0.9]})
    >>> err = missing_features_error(["ring2.tan0.rms", "enc.sun.ias.rms", "te.ring1-sun.c1"], table)
    >>> err.missing_of("encoders"), err.lacking["encoders"]["absent"]
    (['enc.sun.ias.rms', 'te.ring1-sun.c1'], ['sun', 'ring1'])
    >>> print(err)
    the feature table lacks 2 of the model's 3 features: the model needs the encoders sun, ring1 (edge times of
    an incremental encoder on each of those members; features enc.sun.*, te.ring1-sun.*); the file has none:
    map them with encoders={NAME: COLUMN} and encoder_lines=N for the edge-time columns (s) of a CSV file or
    joints={JOINT: MEMBER} for the joint angles of a ROS 2 JointState bag
    """

    def __init__(self, *, missing: list[str], n_model: int, needs: dict, lacking: dict, n_files: int | None):
        self.missing = list(missing)
        self.n_model = int(n_model)
        self.needs = needs
        self.lacking = lacking
        self.n_files = n_files
        self.columns: list[str] | None = None
        super().__init__(self.with_flags(None))

    def with_columns(self, columns) -> "MissingSensorsError":
        """The same error, offering ``columns`` (the file's own, as read) to map; returns itself."""
        self.columns = [str(c) for c in columns] if columns is not None else None
        self.args = (self.with_flags(None),)
        return self

    def with_flags(self, flags: Mapping[str, str] | None) -> str:
        """The message, naming the reader options as ``flags`` spells them (API field -> a front end's option).

        Without ``flags`` (None), or for a field it lacks, the option is
        named by its keyword of :func:`planetvib.data.read_recording`
        (``encoders={NAME: COLUMN}``, ``encoder_lines=N``): the error's
        own text.  A spelling without a space takes the value part of the
        keyword's (``encoders`` spelled ``E`` reads ``E NAME=COLUMN``); the
        spellings of ``channels`` and ``channel_units`` hold ``NAME`` and
        are written once per channel to map, ``NAME`` replaced by the
        channel.  The command line passes its own mapping
        (``planetvib.cli._flags``).
        """
        parts = []
        for kind in ("encoders", "accel"):
            d = self.lacking.get(kind)
            if d and d["absent"]:
                parts.append(self._encoder_text(d, flags) if kind == "encoders" else self._accel_text(d, flags))
        head = f"the feature table lacks {len(self.missing)} of the model's {self.n_model} features"
        absent = set(self.lacking.get("accel", {}).get("absent", []))
        kin = [n for n in self.missing if sensor_of(n) == "accel" and accel_channel(n) not in absent
               and is_kinematic(n)]
        if kin:
            parts.append(f"{len(kin)} of them are order-domain features ({_short(kin)}: mesh lines, their sidebands "
                         "and time-synchronous averages), which need the gear set's kinematics, and the "
                         f"{'file gives' if self.n_files == 1 else 'files give'} none (no tachometer, no speed "
                         "label): give " + _option(flags, "kinematics",
                                                   "kinematics=Kinematics.from_preset(PRESET, speed_rad_s=SPEED)"))
        shared = [n for n in self.missing if sensor_of(n) == "shared"]
        if shared:
            parts.append(f"{_short(shared)} (the measured input speed) is missing: extract the features again with "
                         "this planetvib (every row carries it since issue 15)")
        if parts:
            return head + ": " + "; ".join(parts)
        return (f"{head}: {_short(self.missing)}; extract features with the options used for training")

    def _has(self) -> str:
        return "the file has" if self.n_files == 1 else "the files have"

    def _encoder_text(self, d: dict, flags) -> str:
        has = "none" if not d["present"] else f"{_short(d['present'])} but not {_short(d['absent'])}"
        how = []
        for field, api, why in _MAPPING["encoders"]:
            text = _option(flags, field, api)
            if field == "encoders":
                text += (" " if flags else " and ") + _option(flags, *_LINES)
            how.append(f"{text} {why}")
        needed = d["needed"]
        return (f"the model needs the {_some(len(needed), 'encoder', 'encoders')} {_short(needed)} (edge times of "
                f"an incremental encoder on {_some(len(needed), 'that member', 'each of those members')}; features "
                f"{_short(self.needs['encoders']['families'])}); {self._has()} {has}: map "
                f"{_some(len(d['absent']), 'it', 'them')} with " + " or ".join(how))

    def _accel_text(self, d: dict, flags) -> str:
        needed, absent = d["needed"], d["absent"]
        there = d.get("channels", d["present"])
        listed = _short([f"{c} [{sensor_text(describe_channel(c))}]" for c in needed])
        has = "none" if not there else f"the channels {_short(there, 12)} but not {_short(absent)}"
        linear = [c for c in absent if describe_channel(c)["unit"] == _SI_ACCEL]
        columns = self.columns if self.columns is not None else [c for c in there if c not in needed]
        whose = "the file's" if self.n_files == 1 else "the files'"
        notes = [f"COLUMN one of {whose} columns {_short(columns, 12)}" if columns
                 else f"COLUMN one of {whose} columns"]
        if linear:
            notes.append(f"UNIT one of {', '.join(accepted_units())}, converted to {_SI_ACCEL}; a column without a "
                         "unit is read as recorded")
        if d["present"]:
            notes.append(f"{_option(flags, 'channels', 'channels={NAME: COLUMN}')} reads only the columns it names: "
                         f"name {_short(d['present'])} with it too")
        return (f"the model needs the accelerometer {_some(len(needed), 'channel', 'channels')} {listed} (features "
                f"{_short(self.needs['accel']['families'])}); {self._has()} {has}: map "
                f"{_some(len(absent), 'it', 'them')} with {_channel_options(flags, absent, linear)} "
                f"({'; '.join(notes)}) {_MAPPING['accel'][0][2]}")

    def missing_of(self, kind: str) -> list[str]:
        """The missing features of one kind of sensor."""
        return [n for n in self.missing if sensor_of(n) == kind]


def _option(flags, field: str, api: str) -> str:
    """``api`` (``encoders={NAME: COLUMN}``) as ``flags`` spells ``field`` (``E`` reads ``E NAME=COLUMN``), else itself."""
    if not flags or field not in flags:
        return api
    flag = flags[field]
    return flag if " " in flag else f"{flag} {api.split('=', 1)[1].strip('{}').replace(': ', '=')}"


def _channel_options(flags, absent: list[str], linear: list[str]) -> str:
    """How to map the ``absent`` channels: one flag per channel, or the reader's two dicts.

    ``linear``: those whose unit is m/s^2, which take a unit to convert from.
    """
    if flags and "channels" in flags:
        plain = flags["channels"]
        with_unit = flags.get(_UNITS_FIELD, plain)
        return " ".join((with_unit if c in linear else plain).replace("NAME", c, 1) for c in absent)
    text = "channels={" + ", ".join(f'"{c}": COLUMN' for c in absent) + "}"
    if linear:
        text += f" and {_UNITS_FIELD}={{" + ", ".join(f'"{c}": UNIT' for c in linear) + "}"
    return text


def missing_features_error(model_names, df) -> MissingSensorsError | None:
    """The error for a table ``df`` that lacks some of ``model_names``, or None when it has them all."""
    columns = [str(c) for c in df.columns]
    present = set(columns)
    missing = [n for n in model_names if n not in present]
    if not missing:
        return None
    needs = sensor_needs(model_names)
    have = sensor_needs([c for c in columns if vocab.is_feature_name(c)])
    lacking = {}
    for kind in ("accel", "encoders"):
        if not any(sensor_of(n) == kind for n in missing):
            continue
        key = "channels" if kind == "accel" else "encoders"
        found = have.get(kind, {}).get(key, [])
        needed = needs[kind][key]
        lacking[kind] = {"needed": needed, "absent": [x for x in needed if x not in found],
                         "present": [x for x in needed if x in found]}
        if kind == "accel":
            lacking[kind]["channels"] = list(found)
    n_files = int(df["file"].nunique()) if "file" in df.columns else None
    return MissingSensorsError(missing=missing, n_model=len(model_names), needs=needs, lacking=lacking,
                               n_files=n_files)
