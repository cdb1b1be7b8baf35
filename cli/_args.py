"""The argument groups that several commands share, and what they become in
the library's calls: the simulated sensors (``--encoders``,
``--accelerometers``), the reading of files that do not describe themselves
(``--sample-rate``, ``--channel``, ``--encoder``, ``--joint``; :func:`_read_options`),
the kinematics and the windows of feature extraction, the severity classes
(``--bins``) and the feature table of ``train`` and ``evaluate``.
"""
from __future__ import annotations

import argparse
import math
from pathlib import Path

from planetvib import vocab
from planetvib.cli._common import NONE_WORD, _positive_int
from planetvib.errors import ConfigError


def _encoders(text: str) -> tuple[str, ...]:
    """``input,output`` or ``ring1,sun`` -> a tuple; ``none`` -> ()."""
    if text.strip().lower() == NONE_WORD:
        return ()
    return tuple(x.strip() for x in text.split(","))


def _add_encoder_args(p) -> None:
    g = p.add_argument_group("shaft encoders (recorded as edge times, topic /encoders/<name>)")
    roles = ",".join(vocab.ENCODER_ROLES)
    g.add_argument("--encoders", type=_encoders, default=vocab.DEFAULT_ENCODERS, metavar="MEMBER,...",
                   help="the members that carry an incremental shaft encoder: member names of the preset "
                        f"(e.g. ring1,sun) or the roles {roles}; '{NONE_WORD}' for none. Each encoder "
                        "records the time of every line that passes, the raw data of instantaneous angular "
                        "speed and transmission error (default " + ",".join(vocab.DEFAULT_ENCODERS) + ")")
    g.add_argument("--encoder-lines", type=int, default=vocab.DEFAULT_ENCODER_LINES, metavar="N",
                   help=f"lines (marks) per revolution of every encoder (default {vocab.DEFAULT_ENCODER_LINES})")
    g.add_argument("--encoder-clock-hz", type=float, default=vocab.DEFAULT_ENCODER_CLOCK_HZ, metavar="HZ",
                   help="the counter clock that times the edges: every edge time is a whole number of its "
                        f"ticks (default {vocab.DEFAULT_ENCODER_CLOCK_HZ:g} = "
                        f"{vocab.DEFAULT_ENCODER_CLOCK_HZ / 1e6:g} MHz)")


def _angles_deg(text: str) -> tuple[float, ...]:
    """``0,90,225`` -> a tuple of numbers; ``none`` -> ().  The form only: the library checks
    the angles (``Scenario.accelerometers_deg``), so both say the same."""
    if text.strip().lower() == NONE_WORD:
        return ()
    try:
        return tuple(float(x) for x in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"--accelerometers must be a comma list of whole degrees in [0, 360), "
                                         f"e.g. 0,90, or {NONE_WORD}, got {text!r}") from None


def _add_accelerometer_args(p) -> None:
    g = p.add_argument_group("positioned accelerometers (on the outer radius of ring 2's rim)")
    g.add_argument("--accelerometers", type=_angles_deg, default=vocab.DEFAULT_ACCELEROMETERS_DEG, metavar="DEG,...",
                   help="accelerometers at these angles (whole degrees, fixed frame, counter-clockwise from x) on "
                        "the sensor member's rim, each recording its tangential and radial acceleration as the "
                        "channels ring2.tan<DEG> and ring2.rad<DEG> (m/s^2), beside the rigid-body channels "
                        f"ring2.alpha_z, ring2.ax, ring2.ay; '{NONE_WORD}' (the default) for none")
    g.add_argument("--transfer-path", choices=vocab.TRANSFER_PATHS, default=vocab.DEFAULT_TRANSFER_PATH,
                   help="planet-pass (default): each planet's dynamic ring-mesh force also reaches the sensor, "
                        "weighted by a window of its angular distance from it (McFadden & Smith 1985; "
                        "docs/design.md, section 3.12); none: the rim's rigid-body kinematics alone")


#: The units ``--channel NAME=COLUMN:UNIT`` converts to m/s^2 (planetvib.data._base.ACCELERATION_UNITS,
#: without importing the readers to build the parser; a test checks that both say the same).
ACCELERATION_UNIT_NAMES = ("g", "m/s^2", "mm/s^2")


def _add_read_args(p) -> None:
    g = p.add_argument_group("reading files that do not describe themselves")
    g.add_argument("--sample-rate", type=float, metavar="HZ", help="sample rate, when the file has no time base")
    g.add_argument("--channel", action="append", metavar="NAME=COLUMN[:UNIT]",
                   help="name a column (repeatable), e.g. --channel ring2.ax=a1; with :UNIT the column is an "
                        "acceleration recorded in UNIT and is converted to m/s^2 on read, UNIT one of "
                        f"{', '.join(ACCELERATION_UNIT_NAMES)} (g: standard gravity, 9.80665 m/s^2), e.g. "
                        "--channel ring2.tan0=a1:g. With --channel only the columns named are read. The unit "
                        "follows the last ':'; name a column whose name holds ':' by its 0-based position")
    g.add_argument("--columns", metavar="A,B,...", help="column names for a CSV without a header row")
    g.add_argument("--time-column", metavar="NAME", help="a CSV column of time in s")
    g.add_argument("--variable", metavar="NAME", help="the array of a .mat file to read")
    g.add_argument("--topic", metavar="NAME", help="the topic of an MCAP file to read")
    # what a file's shaft encoders are; not simulate/generate's --encoders/--encoder-lines, which say
    # which encoders to simulate
    e = p.add_argument_group("reading shaft encoders (for the enc.* and te.* features)")
    e.add_argument("--encoder", action="append", metavar="NAME=COLUMN",
                   help="a CSV column of encoder edge times in s (repeatable), named by the member the encoder "
                        "sits on, e.g. --encoder ring1=t_in --encoder sun=t_out; needs --encoder-lines")
    e.add_argument("--encoder-lines", dest="read_encoder_lines", type=_positive_int("--encoder-lines"),
                   metavar="N", help="lines (marks) per revolution of the real encoders behind --encoder columns "
                                     "(required with --encoder), or of the virtual encoders of --joint "
                                     f"(default {vocab.DEFAULT_ENCODER_LINES} there)")
    e.add_argument("--joint", action="append", metavar="JOINT=MEMBER",
                   help="a sensor_msgs/msg/JointState joint of a ROS 2 MCAP bag whose angle becomes the encoder "
                        "of that member (repeatable), e.g. --joint input_shaft=ring1 --joint output_shaft=sun")


def _channel_map(items) -> tuple[dict[str, str], dict[str, str]]:
    """``--channel NAME=COLUMN[:UNIT]`` as the readers' ``channels`` and ``channel_units``.

    The unit follows the last ``:`` and must be one of :data:`ACCELERATION_UNIT_NAMES`, checked here,
    before any file is read, so that a mistyped unit is one error, not a reason per skipped file.
    """
    channels: dict[str, str] = {}
    units: dict[str, str] = {}
    for item in items:
        name, sep, rest = (x.strip() for x in item.partition("="))
        column, colon, unit = (x.strip() for x in rest.rpartition(":")) if ":" in rest else (rest, "", "")
        if not sep or not name or not column or (colon and not unit):
            raise ConfigError("--channel", item, "NAME=COLUMN or NAME=COLUMN:UNIT (e.g. ring2.ax=a1, ring2.tan0=a1:g)")
        if name in channels:
            raise ConfigError("--channel", item, f"one column per channel; {name!r} is given twice")
        if colon and unit not in ACCELERATION_UNIT_NAMES:
            raise ConfigError(f"--channel {item}", unit, "a unit of acceleration: one of "
                              f"{', '.join(ACCELERATION_UNIT_NAMES)} (converted to m/s^2)",
                              hint="the unit follows the last ':' of NAME=COLUMN:UNIT; name a column whose name "
                                   "holds ':' by its 0-based position")
        channels[name] = column
        if colon:
            units[name] = unit
    return channels, units


def _read_options(args) -> dict:
    opts = {}
    if args.sample_rate is not None:
        opts["sample_rate"] = args.sample_rate
    if args.channel:
        opts["channels"], units = _channel_map(args.channel)
        if units:
            opts["channel_units"] = units
    if args.columns:
        opts["columns"] = [c.strip() for c in args.columns.split(",")]
    for key in ("time_column", "variable", "topic"):
        if getattr(args, key, None):
            opts[key] = getattr(args, key)
    if getattr(args, "speed", None) is not None:
        opts["speed_rad_s"] = args.speed
    joints = _pairs(getattr(args, "joint", None), "joints", "JOINT=MEMBER pairs: a JointState joint and the member "
                    "its angle is the encoder of", "input_shaft=ring1")
    if joints:
        opts["joints"] = joints
    encoders = _pairs(getattr(args, "encoder", None), "encoders", "NAME=COLUMN pairs: an encoder, named by its "
                      "member, and the CSV column of its edge times in s", "sun=t_sun")
    lines = getattr(args, "read_encoder_lines", None)
    if encoders:
        if lines is None:
            raise ConfigError("encoder_lines", None, "the lines per revolution of the encoders of --encoder",
                              hint="edge times alone do not say how far a shaft turned between them; "
                                   "pass --encoder-lines N")
        opts["encoders"] = encoders
    if lines is not None:
        opts["encoder_lines"] = lines
    return opts


def _pairs(items, field: str, expected: str, example: str) -> dict[str, str]:
    """``["a=b", ...]`` of a repeatable ``NAME=VALUE`` flag as a dict; a name given twice is refused."""
    out: dict[str, str] = {}
    for item in items or ():
        k, sep, v = item.partition("=")
        k, v = k.strip(), v.strip()
        if not sep or not k or not v:
            raise ConfigError(field, item, expected, hint=f"e.g. {example}")
        if k in out:
            raise ConfigError(field, item, f"one value per name; {k!r} is given twice")
        out[k] = v
    return out


def _add_kinematics_args(p) -> None:
    g = p.add_argument_group("kinematics (when the recordings' labels do not give them)")
    g.add_argument("--speed", type=float, metavar="RAD_S", help="input speed, rad/s (with --preset)")
    g.add_argument("--preset", help="the gear set, to derive the kinematics from --speed")
    g.add_argument("--mesh-hz", type=float, metavar="HZ")
    g.add_argument("--carrier-hz", type=float, metavar="HZ")
    g.add_argument("--planet-hz", metavar="HZ[,HZ]", help="planet rotation relative to the carrier, per planet set")


def _kinematics(args):
    from planetvib.features import Kinematics
    given = [args.mesh_hz, args.carrier_hz]
    if any(v is not None for v in given) or args.planet_hz:
        if args.mesh_hz is None or args.carrier_hz is None:
            raise ConfigError("--mesh-hz/--carrier-hz", given, "both, when either is given")
        try:
            planets = [float(x) for x in args.planet_hz.split(",")] if args.planet_hz else []
        except ValueError:
            raise ConfigError("--planet-hz", args.planet_hz, "planet rotation frequencies in Hz, comma-separated "
                              "(one per planet set)") from None
        return Kinematics.from_values(mesh_hz=args.mesh_hz, carrier_hz=args.carrier_hz, planet_hz=planets)
    if args.preset:
        if args.speed is None:
            raise ConfigError("--speed", None, "the input speed in rad/s, with --preset")
        return Kinematics.from_preset(args.preset, speed_rad_s=args.speed)
    return None


def _add_extraction_args(p) -> None:
    _add_kinematics_args(p)
    g = p.add_argument_group("windows and features")
    g.add_argument("--window-revs", type=float, default=vocab.DEFAULT_WINDOW_REVS,
                   help=f"window length in carrier revolutions (default {vocab.DEFAULT_WINDOW_REVS:g})")
    g.add_argument("--window-s", type=float, metavar="S", help="window length in seconds instead")
    g.add_argument("--sidebands", type=int, default=vocab.DEFAULT_SIDEBANDS, metavar="K",
                   help=f"sidebands +-1..+-K (default {vocab.DEFAULT_SIDEBANDS})")
    g.add_argument("--channels", metavar="A,B", help="channels to use (default all)")


def _extraction_options(args) -> dict:
    opts = {"window_revs": args.window_revs, "sidebands": args.sidebands}
    if args.window_s is not None:
        opts["window_s"] = args.window_s
    if args.channels:
        opts["channels"] = [c.strip() for c in args.channels.split(",")]
    return opts


#: The sensor sets of ``--sensors`` (planetvib.detect.SENSOR_SETS, without importing scikit-learn to parse).
SENSOR_CHOICES = ("accel", "encoders", "all")


def _parse_bins(text):
    from planetvib.labels import SeverityBins
    if not text:
        return None
    names, edges = [], []
    for item in text.split(","):
        if ":" not in item:
            raise ConfigError("--bins", text, "NAME:EDGE_UM pairs, e.g. none:0,mild:5,moderate:35,severe:65")
        n, e = item.split(":", 1)
        try:
            edges.append(float(e))
        except ValueError:
            raise ConfigError("--bins", e, "a lower edge in µm") from None
        if not math.isfinite(edges[-1]):
            raise ConfigError("--bins", e, "a finite lower edge in µm")
        names.append(n.strip())
    try:
        return SeverityBins(names=tuple(names), edges_um=tuple(edges),
                            ranges_um=tuple((lo, hi) for lo, hi in zip(edges, edges[1:] + [math.inf])))
    except ConfigError as exc:
        raise ConfigError("--bins", text, exc.expected, "e.g. none:0,mild:5,moderate:35,severe:65") from None


def _read_features(path):
    import pandas as pd
    from planetvib.features._table import is_feature_folder_file
    p = Path(path)
    if p.is_dir():
        if not any(is_feature_folder_file(q.name) for q in p.iterdir()):
            raise ConfigError("FEATURES.parquet", str(p), "a feature table: a parquet file, or a folder of "
                              "part-*.parquet files (planetvib features ... -o DIR/)", "this folder holds none")
    elif not p.is_file():
        raise ConfigError("FEATURES.parquet", str(p), "an existing feature table (planetvib features ... -o F)")
    try:
        return pd.read_parquet(p)
    except Exception as exc:  # pyarrow raises several types for a non-parquet file
        raise ConfigError("FEATURES.parquet", str(p), "a parquet feature table", f"cannot read it: {exc}") from None
