"""The ``planetvib`` command.

Argument parsing only: every subcommand calls the public functions of the
stages.  Errors that planetvib raises on purpose (:class:`PlanetvibError`)
become one line on stderr and exit status 2, never a traceback.

The library names its arguments by their API fields (``speed_rad_s``); the
command line alone knows its flags.  :data:`FLAGS` maps, per command, each
field to the flag that sets it, and :func:`cli_message` applies it where a
command's error is reported, so every error names the flag the user typed
(``--speed``).  Defaults come from :mod:`planetvib.vocab`.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import re
import shutil
import sys
from pathlib import Path
from typing import Callable

import planetvib
from planetvib import vocab
from planetvib.errors import ConfigError, PlanetvibError

EXIT_USAGE = 2

COMMANDS: dict[str, Callable] = {}


def command(name: str):
    def deco(fn):
        COMMANDS[name] = fn
        return fn
    return deco


class _Parser(argparse.ArgumentParser):
    """argparse that reports errors in planetvib's one-line form."""

    def error(self, message):  # pragma: no cover - exercised through the CLI tests
        self.print_usage(sys.stderr)
        # the top-level parser reports unknown arguments of every command as itself
        name = " ".join(["planetvib"] + self.prog.split()[1:][-1:])
        self.exit(EXIT_USAGE, f"{name}: error: {message}\n")


def _positive_int(name):
    def conv(text):
        try:
            v = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} must be an integer, got {text!r}") from None
        if v < 1:
            raise argparse.ArgumentTypeError(f"{name} must be >= 1, got {v}")
        return v
    return conv


#: the schemes of a dask scheduler address that a command line can reach
_SCHEDULER_SCHEMES = ("tcp", "tls", "ws", "wss", "ucx")


def _scheduler_address(text):
    """tcp://HOST:PORT (or HOST:PORT): checked here, since dask raises a bare ValueError on a malformed one."""
    scheme, sep, rest = text.rpartition("://")
    host, colon, port = rest.rpartition(":")
    if (sep and scheme not in _SCHEDULER_SCHEMES) or not host or not port.isdigit():
        raise argparse.ArgumentTypeError(f"--scheduler must be a dask scheduler address tcp://HOST:PORT, got {text!r}")
    return text


#: The word the command line takes for "nothing" (no noise, no encoders);
#: the API spells these ``snr_db=inf`` and ``encoders=()`` (planetvib.vocab).
NONE_WORD = "none"


def _snr_db(text: str) -> float:
    """An SNR in dB; ``inf`` or ``none`` for no noise."""
    t = text.strip().lower()
    if t in (NONE_WORD, "inf"):
        return vocab.NO_NOISE_SNR_DB
    try:
        return float(t)
    except ValueError:
        raise argparse.ArgumentTypeError(f"--snr-db must be a number in dB, or inf or none for no noise, "
                                         f"got {text!r}") from None


def _snr_db_list(text: str) -> list[float]:
    """A comma list of SNRs in dB; ``inf`` or ``none`` for no noise."""
    return [_snr_db(x) for x in text.split(",")]


def _speed_range(text: str) -> tuple[float, float]:
    """``LO:HI`` in rad/s -> ``(LO, HI)``: the form only; the library checks
    the bounds (``DatasetSpec.speed_range_rad_s``), so both say the same."""
    parts = text.split(":")
    try:
        if len(parts) != 2:
            raise ValueError(text)
        lo, hi = (float(x) for x in parts)
    except ValueError:
        raise argparse.ArgumentTypeError(f"--speed-range must be LO:HI in rad/s with 0 < LO < HI, e.g. 100:400, "
                                         f"got {text!r}") from None
    return lo, hi


class _StoreGiven(argparse.Action):
    """Store the value and set ``<dest>_given``: a flag whose default must
    not count as the user's choice (``--speeds`` beside ``--speed-range``)."""

    def __call__(self, parser, namespace, values, option_string=None):
        setattr(namespace, self.dest, values)
        setattr(namespace, f"{self.dest}_given", True)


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


def _add_kinematics_args(p) -> None:
    g = p.add_argument_group("kinematics (when the recordings' labels do not give them)")
    g.add_argument("--speed", type=float, metavar="RAD_S", help="input speed, rad/s (with --preset)")
    g.add_argument("--preset", help="the gear set, to derive the kinematics from --speed")
    g.add_argument("--mesh-hz", type=float, metavar="HZ")
    g.add_argument("--carrier-hz", type=float, metavar="HZ")
    g.add_argument("--planet-hz", metavar="HZ[,HZ]", help="planet rotation relative to the carrier, per planet set")


def _add_extraction_args(p) -> None:
    _add_kinematics_args(p)
    g = p.add_argument_group("windows and features")
    g.add_argument("--window-revs", type=float, default=vocab.DEFAULT_WINDOW_REVS,
                   help=f"window length in carrier revolutions (default {vocab.DEFAULT_WINDOW_REVS:g})")
    g.add_argument("--window-s", type=float, metavar="S", help="window length in seconds instead")
    g.add_argument("--sidebands", type=int, default=vocab.DEFAULT_SIDEBANDS, metavar="K",
                   help=f"sidebands +-1..+-K (default {vocab.DEFAULT_SIDEBANDS})")
    g.add_argument("--channels", metavar="A,B", help="channels to use (default all)")


#: The units ``--channel NAME=COLUMN:UNIT`` converts to m/s^2 (planetvib.data._base.ACCELERATION_UNITS,
#: without importing the readers to build the parser; a test checks that both say the same).
ACCELERATION_UNIT_NAMES = ("g", "m/s^2", "mm/s^2")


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


def _extraction_options(args) -> dict:
    opts = {"window_revs": args.window_revs, "sidebands": args.sidebands}
    if args.window_s is not None:
        opts["window_s"] = args.window_s
    if args.channels:
        opts["channels"] = [c.strip() for c in args.channels.split(",")]
    return opts


def _add_model_args(p) -> None:
    p.add_argument("--model", dest="model_arg", default="auto", metavar="NAME",
                   help="auto (compare and keep the best), logreg, rf, hgb, svm, or patterns (the severity "
                        "bin of the eccentricity estimated pattern by pattern: each planet set's in-phase part "
                        "from the encoders, its sequential part from the accelerometers; needs a simulated "
                        "dataset's pattern labels) (default auto)")
    p.add_argument("--target", default="severity",
                   help="label column to predict (default severity, binned from eccentricity_um)")
    p.add_argument("--group", help="column that identifies a run/recording (default scenario_hash, else file)")
    p.add_argument("--bins", metavar="NAME:EDGE_UM,...",
                   help="severity classes by lower edge in µm (default none:0,mild:5,moderate:35,severe:65)")
    p.add_argument("--select", type=_positive_int("--select"), metavar="K", help="keep the K best features")
    p.add_argument("--sensors", choices=SENSOR_CHOICES, default="all",
                   help="the features the model uses: accel (the vibration channels: ring2.ax.*, ...), encoders "
                        "(the shaft encoders: enc.*, te.*) or all (default: every feature the table has)")


#: The sensor sets of ``--sensors`` (planetvib.detect.SENSOR_SETS, without importing scikit-learn to parse).
SENSOR_CHOICES = ("accel", "encoders", "all")


def _speed_band(text: str) -> tuple[float, float]:
    """``LO:HI`` in rad/s (``--held-out-speeds``): two finite speeds, 0 <= LO < HI."""
    lo_t, sep, hi_t = text.partition(":")
    try:
        if not sep:
            raise ValueError
        lo, hi = float(lo_t), float(hi_t)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected LO:HI, two speeds in rad/s (e.g. 150:300), got {text!r}") from None
    if not (math.isfinite(lo) and math.isfinite(hi)):
        raise argparse.ArgumentTypeError(f"expected two finite speeds in rad/s, got {text!r}")
    if lo < 0 or hi < 0:
        raise argparse.ArgumentTypeError(f"speeds must be >= 0 rad/s, got {text!r}")
    if lo >= hi:
        raise argparse.ArgumentTypeError(f"LO must be below HI (the band LO:HI in rad/s), got {text!r}")
    return lo, hi


def _speed_bin_count(text: str) -> int:
    """N_BINS of ``--leave-speed-out``: an integer >= 2."""
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"N_BINS must be an integer >= 2 (speed bins), got {text!r}") from None
    if n < 2:
        raise argparse.ArgumentTypeError(f"N_BINS must be an integer >= 2 (speed bins), got {n}")
    return n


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
    p = Path(path)
    if not p.is_file():
        raise ConfigError("FEATURES.parquet", str(p), "an existing feature table (planetvib features ... -o F)")
    try:
        return pd.read_parquet(p)
    except Exception as exc:  # pyarrow raises several types for a non-parquet file
        raise ConfigError("FEATURES.parquet", str(p), "a parquet feature table", f"cannot read it: {exc}") from None


def free_cores() -> tuple[int, str]:
    """The worker processes a command uses by default, and how that number came about (for ``--help``).

    The cores this process may run on (``os.sched_getaffinity``, else
    ``os.cpu_count``) less the one-minute load average, rounded, and at least
    one: on an idle 2-core machine 2, with another job running 1.
    """
    try:
        cores = len(os.sched_getaffinity(0))
    except AttributeError:   # pragma: no cover - not Linux
        cores = os.cpu_count() or 1
    try:
        load = os.getloadavg()[0]
    except (AttributeError, OSError):   # pragma: no cover - no load average here
        load = 0.0
    n = max(1, cores - int(round(load)))
    return n, f"the free cores: {cores} cores less a load of {load:.1f}, here {n}"


def _add_jobs(parser, what: str = "worker processes") -> None:
    n, why = free_cores()
    parser.add_argument("--jobs", type=_positive_int("--jobs"), default=n, help=f"{what} (default {why})")


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="planetvib",
                description="Vibration of planetary gear sets with eccentric planets: simulate, record to MCAP, "
                            "extract condition features, train and run eccentricity-severity detectors.",
                formatter_class=argparse.RawDescriptionHelpFormatter,
                epilog="Run 'planetvib COMMAND --help' for the options of a command.")
    p.add_argument("--version", action="version", version=f"planetvib {planetvib.__version__}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)

    m = sub.add_parser("modes", help="natural frequencies and mode types of the linear time-averaged model",
                       description="Natural frequencies (Hz) and mode shapes of the linear, time-averaged model "
                                   "(meshes at mean stiffness, bearings at their tangent stiffness under the "
                                   "nominal load). Modes are classified as rotational, translational or planet "
                                   "modes (Lin & Parker 1999) when the planets are equally spaced.")
    m.add_argument("preset", metavar="PRESET", help="a preset name (see 'planetvib presets') or a TOML file")
    m.add_argument("--planets", type=_positive_int("--planets"), help="number of planets per set (equally spaced)")
    m.add_argument("--speed", type=float, default=0.0, metavar="RAD_S",
                   help="input speed in rad/s (sets the planets' centripetal bearing load; default 0)")
    m.add_argument("--json", action="store_true", help='print {"frequencies_hz": [...], "kinds": [...]}')

    s = sub.add_parser("stiffness", help="mesh stiffness of every mesh over one mesh period",
                       description="Time-varying mesh stiffness of every mesh of a preset over one mesh period "
                                   "(potential energy method: bending, shear, axial compression, Hertzian "
                                   "contact, fillet foundation after Sainsot et al. 2004).")
    s.add_argument("preset", metavar="PRESET", help="a preset name or a TOML file")
    s.add_argument("--planets", type=_positive_int("--planets"), help="number of planets per set")
    s.add_argument("--plot", metavar="FILE.png", help="write a plot of stiffness against mesh phase")
    s.add_argument("--json", action="store_true", help="print the stiffness tables as JSON")

    sub.add_parser("presets", help="list the built-in presets",
                   description="List the built-in gear-set presets with their descriptions.")

    sm = sub.add_parser("simulate", help="simulate one run and write it as an MCAP recording",
                        formatter_class=argparse.RawDescriptionHelpFormatter,
                        description="Simulate the vibration of the preset's sensor member (ring gear 2 for "
                                    "paper_compound) with eccentric planets, pass it through the sensor model "
                                    "(anti-alias decimation, noise, tachometer) and write an MCAP recording.",
                        epilog="examples:\n"
                               "  planetvib simulate --speed 121 --eccentricity-um 40 -o run.mcap\n"
                               "  planetvib simulate --planet-eccentricity-um 1=40,2=0,3=0,4=0,5=0,6=0 "
                               "--snr-db 20 -o p1.mcap")
    sm.add_argument("--preset", default=vocab.DEFAULT_PRESET,
                    help=f"preset name or TOML file (default {vocab.DEFAULT_PRESET})")
    sm.add_argument("--planets", type=_positive_int("--planets"), help="number of planets per set")
    sm.add_argument("--speed", type=float, default=vocab.DEFAULT_SPEED_RAD_S, metavar="RAD_S",
                    help=f"input member speed in rad/s (default {vocab.DEFAULT_SPEED_RAD_S:g}, the paper's lower speed)")
    sm.add_argument("--load-nm", type=float, metavar="NM", help="output load torque in N m (default: the preset's)")
    sm.add_argument("--eccentricity-um", type=float, default=0.0, metavar="UM",
                    help="eccentricity of every planet in µm (default 0)")
    sm.add_argument("--planet-eccentricity-um", metavar="I=UM,...",
                    help="per-planet eccentricity in µm, by planet number (1-based, preset order) or name, "
                         "e.g. 1=40,2=0 or p1=40; planets not named take --eccentricity-um")
    sm.add_argument("--planet-phase-deg", metavar="I=DEG,...",
                    help="per-planet initial angle of the eccentricity vector (carrier frame, deg); "
                         "default: the preset's directions (the paper's Fig. 5)")
    sm.add_argument("--duration", type=float, default=vocab.DEFAULT_DURATION_S, metavar="S",
                    help=f"recorded duration in s (default {vocab.DEFAULT_DURATION_S:g})")
    sm.add_argument("--transient", type=float, default=vocab.DEFAULT_TRANSIENT_S, metavar="S",
                    help=f"simulated and discarded before recording, s (default {vocab.DEFAULT_TRANSIENT_S:g})")
    sm.add_argument("--sample-rate", type=float, default=vocab.DEFAULT_SAMPLE_RATE_HZ, metavar="HZ",
                    help=f"sample rate in Hz (default {vocab.DEFAULT_SAMPLE_RATE_HZ:g})")
    sm.add_argument("--snr-db", type=_snr_db, default=vocab.NO_NOISE_SNR_DB, metavar="DB",
                    help=f"measurement noise as SNR in dB; inf or {NONE_WORD} (default) for none")
    sm.add_argument("--seed", type=int, default=0, help="noise seed (default 0)")
    sm.add_argument("--steps-per-sample", type=_positive_int("--steps-per-sample"),
                    help="integrator steps per output sample (default: chosen from the highest natural frequency)")
    _add_encoder_args(sm)
    _add_accelerometer_args(sm)
    sm.add_argument("-o", "--output", required=True, metavar="FILE.mcap", help="the recording to write")
    sm.add_argument("--quiet", action="store_true", help="no progress bar")

    g = sub.add_parser("generate", help="generate a labelled dataset of simulated runs (parallel, resumable)",
                       formatter_class=argparse.RawDescriptionHelpFormatter,
                       description="Generate a sweep of eccentricity levels x input speeds (--speeds, or one "
                                   "drawn per run from --speed-range) x seeds (x SNRs) on a "
                                   "preset into a dataset folder (manifest.parquet + runs/*.mcap). Each seed draws "
                                   "nuisance variation (load torque, a small speed offset, per-planet spread "
                                   "around the level, eccentricity phases, noise), stored in the labels. A killed "
                                   "generation loses no finished run; --resume finishes it.",
                       epilog="examples:\n"
                              "  planetvib generate --eccentricities-um 0:80:10 --speeds 121,378 --seeds 10 "
                              "--duration 2 --snr-db 20 -o datasets/paper\n"
                              "  planetvib generate --speed-range 100:400 --seeds 20 -o datasets/speeds\n"
                              "  planetvib generate --resume datasets/paper --jobs 2\n"
                              "  planetvib generate ... --scheduler tcp://10.0.0.5:8786   (needs planetvib[dask])")
    g.add_argument("-o", "--output", metavar="DATASET", help="the dataset folder to create")
    g.add_argument("--resume", metavar="DATASET", help="finish the dataset in this folder (its own spec)")
    g.add_argument("--preset", default=vocab.DEFAULT_PRESET,
                   help=f"preset name or TOML file (default {vocab.DEFAULT_PRESET})")
    levels = vocab.DEFAULT_ECCENTRICITIES_UM
    g.add_argument("--eccentricities-um", default=",".join(f"{x:g}" for x in levels), metavar="LEVELS",
                   help="start:stop:step (stop included) or a comma list, µm "
                        f"(default {levels[0]:g}:{levels[-1]:g}:{levels[1] - levels[0]:g})")
    speeds = ",".join(f"{x:g}" for x in vocab.DEFAULT_SPEEDS_RAD_S)
    g.add_argument("--speeds", default=speeds, metavar="RAD_S", action=_StoreGiven,
                   help=f"input speeds in rad/s, a comma list or start:stop:step; every level runs at each "
                        f"(default {speeds}; or --speed-range)")
    g.add_argument("--speed-range", type=_speed_range, metavar="LO:HI",
                   help="instead of --speeds: draw each run's nominal input speed uniformly in [LO, HI] rad/s "
                        "(0 < LO < HI, e.g. 100:400), one seeded draw per run (level x SNR x seed: --seeds runs "
                        "per level), the same on --resume and unmoved by adding levels; stored as the label "
                        "speed_nominal_rad_s, around which --speed-spread still draws the run's actual speed "
                        "(speed_rad_s). 'planetvib inspect DATASET' shows the speed histogram")
    # "-1:100" is a (bad) value of --speed-range, not an unknown option: let the library say why
    g._negative_number_matcher = re.compile(r"^-\d+$|^-\d*\.\d+$|^-[\d.eE+-]*:")
    g.add_argument("--seeds", type=_positive_int("--seeds"), default=4,
                   help="seeds per level and speed, or per level with --speed-range (default 4)")
    g.add_argument("--snr-db", type=_snr_db_list, default=[20.0], metavar="DB",
                   help=f"noise SNR(s) in dB, comma list; inf or {NONE_WORD} for none (default 20)")
    g.add_argument("--duration", type=float, default=vocab.DEFAULT_DURATION_S, metavar="S",
                   help=f"recorded seconds per run (default {vocab.DEFAULT_DURATION_S:g})")
    g.add_argument("--transient", type=float, default=vocab.DEFAULT_TRANSIENT_S, metavar="S",
                   help=f"discarded seconds per run (default {vocab.DEFAULT_TRANSIENT_S:g})")
    g.add_argument("--sample-rate", type=float, default=vocab.DEFAULT_SAMPLE_RATE_HZ, metavar="HZ",
                   help=f"sample rate in Hz (default {vocab.DEFAULT_SAMPLE_RATE_HZ:g})")
    g.add_argument("--load-nm", type=float, metavar="NM", help="nominal load torque (default: the preset's)")
    g.add_argument("--load-spread", type=float, default=0.2, help="load torque drawn in nominal x (1 +- spread) (default 0.2)")
    g.add_argument("--speed-spread", type=float, default=0.02, help="speed drawn in nominal x (1 +- spread) (default 0.02)")
    g.add_argument("--planet-spread", type=float, default=0.15,
                   help="each planet's eccentricity drawn in level x (1 +- spread) (default 0.15)")
    g.add_argument("--fixed-phase", action="store_true",
                   help="keep the preset's eccentricity directions (the paper's Fig. 5) instead of random phases")
    g.add_argument("--base-seed", type=int, default=0, help="seed of all draws (default 0)")
    _add_encoder_args(g)
    _add_accelerometer_args(g)
    _add_jobs(g, "local worker processes")
    g.add_argument("--scheduler", type=_scheduler_address, metavar="tcp://HOST:PORT",
                   help="run on a dask.distributed cluster")
    g.add_argument("--quiet", action="store_true", help="no progress bar")

    ins = sub.add_parser("inspect", help="describe a recording, a dataset folder or a model file",
                         description="Describe a recording (channels and units, duration, sample rate, labels, "
                                     "whether it was truncated), a dataset folder (runs per class and speed, "
                                     "a histogram of the runs' nominal input speeds, missing or failed runs, "
                                     "total duration and size) or a model file (MODEL.skops: from its card, the "
                                     "channels the model needs with their quantity, unit and place, its encoders "
                                     "by member, its trained speeds).")
    ins.add_argument("path", metavar="FILE_OR_DATASET", help="a recording, a dataset folder or a MODEL.skops")
    ins.add_argument("--json", action="store_true", help="print JSON")

    dm = sub.add_parser("demo", help="the main job on built-in defaults: dataset, features, detector, a fresh score",
                        description="Generate a small labelled dataset on the paper preset (9 eccentricity levels x "
                                    "6 seeds, each run at its own input speed in 100-400 rad/s, 20 dB, ring-2 "
                                    "accelerometers and two shaft encoders), extract features, train and evaluate a "
                                    "detector under grouped cross-validation (by sensor set too), simulate one fresh "
                                    "recording it never saw at a speed no training run had and score it; write "
                                    "report.md linking every output. About 5-10 minutes on 2 cores.")
    dm.add_argument("-o", "--output", default="demo", metavar="DIR", help="output folder (default ./demo)")
    _add_jobs(dm)
    dm.add_argument("--quick", action="store_true", help="a much smaller dataset (a test of the pipeline)")
    dm.add_argument("--quiet", action="store_true", help="no progress bars")

    rp = sub.add_parser("reproduce", help="reproduce the paper's numerical study (Figs. 6-8) with a report",
                        description="The paper's study: eccentricity 0-80 µm in 10 µm steps on all six planets "
                                    "(the paper's directions) at 121 and 378 rad/s; time histories, RMS and PTP "
                                    "against eccentricity, spectra with the mesh and sideband lines, "
                                    "statistics.csv and report.md setting the paper's conclusions beside "
                                    "planetvib's.")
    rp.add_argument("-o", "--output", default="reproduce", metavar="DIR", help="output folder (default ./reproduce)")
    rp.add_argument("--quick", action="store_true", help="shorter runs: the same report in a few minutes")
    _add_jobs(rp)
    rp.add_argument("--quiet", action="store_true", help="no progress bar")

    fe = sub.add_parser("features", help="extract condition features from recordings or datasets",
                        formatter_class=argparse.RawDescriptionHelpFormatter,
                        description="Per analysis window and channel: time-domain statistics, spectra and order "
                                    "spectra, mesh harmonics and their carrier and planet sidebands, band "
                                    "energies, the time-synchronous average and FM0, FM4, M6A, M8A, NA4, ER "
                                    "(names in features/FEATURES.md). Kinematics come from the recording's labels, "
                                    "--mesh-hz/--carrier-hz/--planet-hz, or --preset with --speed; without them "
                                    "only the families that need none are computed (and the summary says so). "
                                    "Each file's rows are kept in .OUTPUT.parts beside the output until the table "
                                    "is written: a killed run started again with the same arguments resumes.",
                        epilog="examples:\n"
                               "  planetvib features datasets/paper -o features.parquet --jobs 2\n"
                               "  planetvib features my/*.csv.gz --sample-rate 25600 --labels labels.csv "
                               "-o mine.parquet\n"
                               "  planetvib features rig.csv --time-column t --encoder ring1=t_in "
                               "--encoder sun=t_out --encoder-lines 2048 -o rig.parquet\n"
                               "  planetvib features bag.mcap --joint input_shaft=ring1 --joint output_shaft=sun "
                               "-o bag.parquet")
    fe.add_argument("inputs", nargs="+", metavar="DATASET_OR_FILE", help="dataset folders and/or recordings")
    fe.add_argument("-o", "--output", required=True, metavar="FEATURES.parquet", help="the feature table to write")
    fe.add_argument("--labels", metavar="LABELS.csv",
                    help="a CSV with a 'file' column (path, base name or glob) and label columns")
    _add_extraction_args(fe)
    _add_read_args(fe)
    _add_jobs(fe)
    fe.add_argument("--scheduler", type=_scheduler_address, metavar="tcp://HOST:PORT",
                    help="run on a dask.distributed cluster")
    fe.add_argument("--quiet", action="store_true", help="no progress bar")

    sc = sub.add_parser("score", help="score recordings with a trained detector",
                        description="Read recordings (any format read_recording reads), extract the model's "
                                    "features with the options it was trained with, and print per file the "
                                    "severity class, the probability of each class, the estimated eccentricity "
                                    "(µm) and whether the recording lies inside the model's training domain: "
                                    "its features, and its speed (the median of the windows' measured "
                                    "input.speed_rad_s, else the recording's speed label or --speed) against the "
                                    "model's trained speed range (card: trained_speed_range_rad_s), the reason "
                                    "naming both when it lies outside. "
                                    "A model that uses shaft-encoder features (enc.*, te.*; see its card's "
                                    "sensor_needs) needs the recordings' encoders: planetvib recordings carry "
                                    "them; name them with --encoder NAME=COLUMN --encoder-lines N in a CSV file, "
                                    "or --joint JOINT=MEMBER in a ROS 2 JointState bag. A model's accelerometer "
                                    "channels (ring2.tan0: tangential acceleration, m/s^2, ring 2 rim at 0 deg; "
                                    "'planetvib inspect MODEL.skops' lists them) are named in a CSV, WAV, MATLAB "
                                    "or NPY file with --channel NAME=COLUMN:UNIT, which converts g, m/s^2 or "
                                    "mm/s^2 to m/s^2; a file without them is refused with the exact options.")
    sc.add_argument("inputs", nargs="+", metavar="FILE", help="recordings to score")
    sc.add_argument("--model", required=True, metavar="MODEL.skops", help="a model from planetvib train")
    out = sc.add_mutually_exclusive_group()
    out.add_argument("--json", action="store_true", help="one JSON list: per file, with its windows")
    out.add_argument("--csv", action="store_true", help="one CSV row per file")
    _add_kinematics_args(sc)
    _add_read_args(sc)

    tr = sub.add_parser("train", help="train a severity detector on a feature table",
                        formatter_class=argparse.RawDescriptionHelpFormatter,
                        description="Compare logistic regression, random forest, histogram gradient boosting and "
                                    "an SVM under the same grouped cross-validation (StratifiedGroupKFold, the run "
                                    "as the group), keep the best (or --model), refit it on all rows, and write "
                                    "it with skops plus a JSON model card beside it. With eccentricity_um in the "
                                    "table an eccentricity regressor (µm) is trained beside the classifier.",
                        epilog="examples:\n  planetvib train features.parquet -o model.skops\n"
                               "  planetvib train real.parquet --target condition --group file -o real.skops\n"
                               "  planetvib train features.parquet --sensors encoders -o encoders.skops")
    tr.add_argument("features", metavar="FEATURES.parquet", help="a feature table (planetvib features)")
    tr.add_argument("-o", "--output", required=True, metavar="MODEL.skops", help="the model file to write")
    _add_model_args(tr)
    tr.add_argument("--quiet", action="store_true", help="no progress bar")

    ev = sub.add_parser("evaluate", help="grouped evaluation: per-class figures, confusion matrix, cross-speed, SNR",
                        description="Grouped cross-validation of a model configuration on a feature table: "
                                    "balanced accuracy, macro-F1, per-class precision and recall, MAE in µm, the "
                                    "confusion matrix; held-out seeds, cross-speed (both ways), accuracy against "
                                    "SNR, and the same model under a leaky window-random split beside it. With "
                                    "accelerometer and shaft-encoder features in the table, the same configuration "
                                    "refitted on accelerometers only, encoders only and both, side by side per "
                                    "speed and SNR on held-out dataset seeds ('sensor_sets' in --json). Over a "
                                    "speed range: --held-out-speeds trains outside a band of speeds and tests "
                                    "inside it, --leave-speed-out holds each speed bin out in turn; a run's speed "
                                    "is the median of its windows' measured input.speed_rad_s (else of its "
                                    "speed_rad_s or speed_nominal_rad_s label) and a run is never split "
                                    "('speed' in --json, tables in report.md, speed.png with --report).",
                        formatter_class=argparse.RawDescriptionHelpFormatter,
                        epilog="examples:\n"
                               "  planetvib evaluate features.parquet --held-out-speeds 180:300 --report rep\n"
                               "  planetvib evaluate features.parquet --leave-speed-out 8 --json")
    ev.add_argument("features", metavar="FEATURES.parquet", help="a feature table")
    ev.add_argument("--model", dest="model_arg", default="auto", metavar="MODEL.skops|NAME",
                    help="a model file (its configuration is refitted per fold) or a candidate "
                         "(auto, logreg, rf, hgb, svm, patterns; default auto)")
    ev.add_argument("--target", help="label column to predict (default: severity from eccentricity_um)")
    ev.add_argument("--group", help="column that identifies a run/recording (default scenario_hash, else file)")
    ev.add_argument("--bins", metavar="NAME:EDGE_UM,...", help="severity classes by lower edge in µm, "
                                                              "e.g. none:0,mild:5,moderate:35,severe:65")
    ev.add_argument("--select", type=_positive_int("--select"), metavar="K", help="keep the K best features")
    ev.add_argument("--sensors", choices=SENSOR_CHOICES, default="all",
                    help="the features of the main figures: accel, encoders or all (default all). Whatever it "
                         "is, the report sets accelerometers, encoders and both side by side on held-out "
                         "dataset seeds when the table has both kinds of feature")
    ev.add_argument("--held-out-speeds", type=_speed_band, metavar="LO:HI",
                    help="train on the runs whose speed lies outside LO..HI rad/s and test on the runs inside "
                         "(interpolation when runs lie on both sides, else extrapolation): balanced accuracy, "
                         "macro-F1, confusion matrix of windows and file verdicts, per sensor set and by speed "
                         "inside the band, e.g. --held-out-speeds 180:300")
    ev.add_argument("--leave-speed-out", nargs="?", const=True, default=False, type=_speed_bin_count,
                    metavar="N_BINS",
                    help="bin the runs by speed (N_BINS equal-width bins, default 6, or one bin per distinct "
                         "speed when there are no more) and hold each bin out in turn, training on the others; "
                         "the end bins are extrapolation. Give it after FEATURES.parquet")
    ev.add_argument("--allow-window-split", action="store_true",
                    help="when grouped CV is impossible, report the window-random figure (labelled leaky)")
    ev.add_argument("--json", action="store_true", help="print the report as one JSON object")
    ev.add_argument("--report", metavar="DIR", help="write report.md, report.json, confusion_matrix.png (and speed.png "
                                                   "with a speed evaluation) there")
    ev.add_argument("--quiet", action="store_true", help="no progress bar")

    pl = sub.add_parser("plot", help="plot a recording: time histories and spectra",
                        description="Time histories of the recorded channels (as the paper's Fig. 6) and their "
                                    "amplitude spectra with the mesh frequency, its harmonics and the carrier and "
                                    "planet-rotation sidebands marked (from the recording's labels).")
    pl.add_argument("path", metavar="FILE", help="a recording")
    pl.add_argument("-o", "--output", required=True, metavar="FIG.png", help="the figure to write")
    pl.add_argument("--revs", type=float, default=2.0,
                    help="carrier revolutions shown in the time histories (default 2)")
    return p


# ----------------------------------------------------------------- field -> flag
# What each command's flags set, by the API field the library names in its
# errors.  The one place the command line's spelling meets the library's.
_SCENARIO_FLAGS = {
    "preset": "--preset", "planets": "--planets", "speed_rad_s": "--speed", "load_nm": "--load-nm",
    "eccentricity_um": "--eccentricity-um", "planet_eccentricity_um": "--planet-eccentricity-um",
    "planet_phase_deg": "--planet-phase-deg", "duration_s": "--duration", "transient_s": "--transient",
    "sample_rate_hz": "--sample-rate", "snr_db": "--snr-db", "seed": "--seed", "steps_per_sample": "--steps-per-sample",
}
_ENCODER_FLAGS = {"encoders": "--encoders", "encoder_lines": "--encoder-lines", "encoder_clock_hz": "--encoder-clock-hz",
                  "accelerometers_deg": "--accelerometers", "transfer_path": "--transfer-path"}
_PARALLEL_FLAGS = {"jobs": "--jobs", "scheduler": "--scheduler"}
_SPEC_FLAGS = {
    "preset": "--preset", "eccentricities_um": "--eccentricities-um", "speeds_rad_s": "--speeds", "seeds": "--seeds",
    "snr_db": "--snr-db", "duration_s": "--duration", "transient_s": "--transient", "sample_rate_hz": "--sample-rate",
    "load_nm": "--load-nm", "load_spread": "--load-spread", "speed_spread": "--speed-spread",
    "planet_spread": "--planet-spread", "random_phase": "--fixed-phase", "base_seed": "--base-seed",
    "speed_range_rad_s": "--speed-range",
    # the runs' scenarios, drawn from the sweep
    "speed_rad_s": "--speeds", "eccentricity_um": "--eccentricities-um", "folder": "-o/--output",
}
_KINEMATICS_FLAGS = {"preset": "--preset", "speed_rad_s": "--speed", "mesh_hz": "--mesh-hz", "carrier_hz": "--carrier-hz",
                     "planet_hz": "--planet-hz"}
_READ_FLAGS = {"sample_rate": "--sample-rate", "columns": "--columns", "time_column": "--time-column",
               "variable": "--variable", "topic": "--topic", "joints": "--joint", "encoders": "--encoder",
               "encoder_lines": "--encoder-lines", "channel_units": "--channel NAME=COLUMN:UNIT"}
#: How a file's sensors are mapped, for the message of a model's missing sensors (any command); the
#: message writes a channel's flag once per channel, NAME replaced by the channel
_SENSOR_MAP_FLAGS = {**_READ_FLAGS, "channels": "--channel NAME=COLUMN",
                     "kinematics": "--preset PRESET --speed RAD_S (or --mesh-hz, --carrier-hz and --planet-hz)"}
_EXTRACTION_FLAGS = {"window_revs": "--window-revs", "window_s": "--window-s", "sidebands": "--sidebands",
                     "channels": "--channels"}
_MODEL_FLAGS = {"model": "--model", "target": "--target", "group": "--group", "bins": "--bins",
                "feature_select": "--select", "sensors": "--sensors", "features": "FEATURES.parquet"}

#: Per command: API field -> the flag (or positional) that sets it.
FLAGS: dict[str, dict[str, str]] = {
    "modes": {"preset": "PRESET", "planets": "--planets", "input_speed": "--speed"},
    "stiffness": {"preset": "PRESET", "planets": "--planets"},
    "presets": {},
    "simulate": {**_SCENARIO_FLAGS, **_ENCODER_FLAGS, "output": "--output"},
    "generate": {**_SPEC_FLAGS, **_ENCODER_FLAGS, **_PARALLEL_FLAGS},
    "inspect": {"path": "FILE_OR_DATASET"},
    "demo": {**_PARALLEL_FLAGS, "folder": "--output", "output": "--output"},
    "reproduce": {**_PARALLEL_FLAGS, "folder": "--output", "output": "--output"},
    "features": {**_READ_FLAGS, **_KINEMATICS_FLAGS, **_EXTRACTION_FLAGS, **_PARALLEL_FLAGS,
                 "labels": "--labels", "inputs": "DATASET_OR_FILE", "output": "--output"},
    # score's channels are the model's: a recording without them names its columns with --channel
    "score": {**_READ_FLAGS, **_KINEMATICS_FLAGS, "model": "--model", "inputs": "FILE",
              "channels": "--channel NAME=COLUMN"},
    "train": {**_MODEL_FLAGS, "output": "--output"},
    "evaluate": {**_MODEL_FLAGS, "allow_window_split": "--allow-window-split", "report_dir": "--report",
                 "held_out_speeds": "--held-out-speeds", "leave_speed_out": "--leave-speed-out"},
    "plot": {"path": "FILE", "revs": "--revs", "output": "--output"},
}

_INDEXED = re.compile(r"^(?P<base>[A-Za-z_]\w*)\[(?P<index>\d+)\]$")


_VALUE_START = r"(?=[\w'\"<\[({.+-])"
#: a field the library still names with its flag beside it: ``sample_rate (--sample-rate)``
_FIELD_WITH_FLAG = re.compile(r"(?<![\w./-])(?P<name>[A-Za-z_]\w*) \((?P<flag>--[^()]*)\)")


def _flags_in_text(text: str, flags: dict[str, str]) -> str:
    """The fields named in an error's words, as flags: a name with an
    underscore (``window_s``) wherever it stands as a word, any name where it
    is written as a keyword (``group=2`` reads ``--group 2``) or leads an
    error quoted in the words (``sidebands: got -1``, a skipped file's
    reason).  A field written with its flag beside it, ``name (--flag)``,
    becomes the flag alone."""
    text = _FIELD_WITH_FLAG.sub(lambda m: m["flag"] if m["name"] in flags else m[0], text)

    def keyword(m, flag):
        return flag + (" " if m.group(1) else "")

    for name in sorted(flags, key=len, reverse=True):
        flag, word = flags[name], rf"(?<![\w./-]){re.escape(name)}"
        text = re.sub(word + r"(?=: got )", flag, text)
        if flag.startswith("-"):
            if "_" in name:
                text = re.sub(word + rf"(?!\w)(?:(={_VALUE_START})|=)?", lambda m, f=flag: keyword(m, f), text)
            else:
                text = re.sub(word + rf"(?:(={_VALUE_START})|=(?![\w=]))", lambda m, f=flag: keyword(m, f), text)
    # "time_column=, --time-column" has become the flag twice
    return re.sub(r"(?<![\w-])(--[\w-]+), \1(?![\w-])", r"\1", text)


def cli_message(exc: PlanetvibError, command: str | None) -> str:
    """An error as the command line reports it: a :class:`ConfigError`'s
    API field (and the fields named in its words) replaced by the flag that
    sets it in ``command`` (:data:`FLAGS`); any other error as it is.

    ``ConfigError("speed_rad_s", -121.0, "a number > 0")`` in ``simulate``
    reads ``--speed: got -121.0, expected a number > 0``.
    """
    if callable(getattr(exc, "with_flags", None)):
        # an error that says how to map a file's sensors (planetvib.detect.MissingSensorsError)
        return exc.with_flags(_SENSOR_MAP_FLAGS)
    if type(exc) is not ConfigError:
        return str(exc)
    flags = FLAGS.get(command or "", {})
    field = str(exc.field)
    flag = flags.get(field)
    if flag is None and (m := _INDEXED.match(field)) and m["base"] in flags:
        flag = f"{flags[m['base']]} (entry {int(m['index']) + 1})"
    if flag is None:
        flag = _flags_in_text(field, flags)
    expected = _flags_in_text(str(exc.expected), flags)
    hint = _flags_in_text(str(exc.hint), flags) if exc.hint else None
    return str(ConfigError(flag, exc.value, expected, hint))


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    import warnings

    def _one_line(message, category, filename, lineno, file=None, line=None):
        # warnings are for the user here: one line each, no source lines
        print(f"planetvib {args.command or ''}: warning: {message}", file=sys.stderr)

    warnings.showwarning = _one_line
    if not args.command:
        parser.print_help()
        return EXIT_USAGE
    try:
        return COMMANDS[args.command](args) or 0
    except PlanetvibError as exc:
        print(f"planetvib {args.command}: error: {cli_message(exc, args.command)}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print(f"planetvib {args.command}: interrupted", file=sys.stderr)
        return 130
    except OSError as exc:
        if isinstance(exc, BrokenPipeError):
            try:
                sys.stdout = open(os.devnull, "w")
            except OSError:
                pass
            return 0
        # a full disk, a file-size limit, a read-only folder: one line, and
        # (written through temporary names) no output was half written
        where = f" ({exc.filename})" if getattr(exc, "filename", None) else ""
        print(f"planetvib {args.command}: error: {exc.strerror or exc}{where}; nothing was left half-written, "
              "earlier outputs are intact", file=sys.stderr)
        return 1
    except BrokenPipeError:
        # output piped into a reader that stopped early (| head): not an error
        try:
            sys.stdout = open(os.devnull, "w")
        except OSError:
            pass
        return 0


def _check_output(path: str, option: str) -> Path:
    """An output file must go into an existing folder: say so before any work."""
    p = Path(path)
    folder = p.parent if str(p.parent) else Path(".")
    if not folder.is_dir():
        raise ConfigError(option, str(p), "a path in an existing folder", f"{folder} does not exist")
    if p.is_dir():
        raise ConfigError(option, str(p), "a file name, not a folder")
    return p


def _output_folder(path, option: str) -> Path:
    """An output folder: created later by the command; refuse a file in its place."""
    folder = Path(path)
    if folder.exists() and not folder.is_dir():
        raise ConfigError(option, str(folder), "a folder", "a file of that name exists")
    return folder


def _load(args):
    from planetvib.sim import load_preset
    kw = {}
    if getattr(args, "planets", None):
        kw["planets"] = args.planets
    return load_preset(args.preset, **kw)


@command("presets")
def _cmd_presets(args) -> int:
    from planetvib.sim import load_preset, preset_names
    for name in preset_names():
        try:
            desc = load_preset(name).description
        except PlanetvibError as exc:  # a broken preset is reported, not hidden
            desc = f"(does not load: {exc})"
        print(f"{name:<20} {desc}")
    return 0


@command("modes")
def _cmd_modes(args) -> int:
    from planetvib.sim import modes
    if not math.isfinite(args.speed) or args.speed < 0:
        raise ConfigError("--speed", args.speed, "a finite input speed >= 0 in rad/s")
    system = _load(args)
    res = modes(system, input_speed=args.speed)
    if args.json:
        print(res.to_json())
    else:
        print(f"{system.name}: {len(res.frequencies_hz)} modes")
        print(res.table())
    return 0


@command("stiffness")
def _cmd_stiffness(args) -> int:
    import numpy as np
    system = _load(args)
    rows = []
    for m in system.meshes:
        k = np.asarray(m.stiffness)
        rows.append({"mesh": m.name, "kind": m.kind,
                     "contact_ratio": m.contact_ratio if math.isfinite(m.contact_ratio) else None,
                     "mean_n_m": float(k.mean()), "min_n_m": float(k.min()), "max_n_m": float(k.max()),
                     "phase0": m.phase0, "stiffness_n_m": [float(v) for v in k]})
    if args.json:
        print(json.dumps(allow_nan=False, obj={"system": system.name, "phase": [i / len(rows[0]["stiffness_n_m"]) for i in
                                                             range(len(rows[0]["stiffness_n_m"]))],
                          "meshes": rows}, indent=1))
    else:
        print(f"{system.name}: {len(rows)} meshes (stiffness along the line of action, N/m)")
        print(f"{'mesh':<14} {'kind':<14} {'eps':>5} {'mean':>10} {'min':>10} {'max':>10} {'phase0':>7}")
        for r in rows:
            eps = "  -  " if r["contact_ratio"] is None else f"{r['contact_ratio']:>5.3f}"
            print(f"{r['mesh']:<14} {r['kind']:<14} {eps} {r['mean_n_m']:>10.4g} "
                  f"{r['min_n_m']:>10.4g} {r['max_n_m']:>10.4g} {r['phase0']:>7.4f}")
    if args.plot:
        _check_output(args.plot, "--plot")
        from planetvib.sim import plot_mesh_stiffness
        plot_mesh_stiffness(system, path=args.plot)
        if not args.json:
            print(f"wrote {args.plot}")
    return 0



def _parse_planet_map(text: str, option: str, names: list[str]) -> dict[int, float]:
    """'1=40,p2=0' -> {0: 40.0, 1: 0.0} (planet index -> value)."""
    out = {}
    for item in text.split(","):
        item = item.strip()
        if not item:
            continue
        if "=" not in item:
            raise ConfigError(option, item, "PLANET=VALUE pairs separated by commas (e.g. 1=40,2=0)")
        key, val = item.split("=", 1)
        key = key.strip()
        if key.isdigit():
            idx = int(key) - 1
            if not 0 <= idx < len(names):
                raise ConfigError(option, key, f"a planet number 1..{len(names)} or a name ({', '.join(names)})")
        elif key in names:
            idx = names.index(key)
        else:
            raise ConfigError(option, key, f"a planet number 1..{len(names)} or a name ({', '.join(names)})")
        try:
            out[idx] = float(val)
        except ValueError:
            raise ConfigError(option, val, "a number") from None
    return out


@command("simulate")
def _cmd_simulate(args) -> int:
    from planetvib.data import write_recording
    from planetvib.sim import Scenario, load_preset, simulate

    kw = {"planets": args.planets} if args.planets else {}
    system = load_preset(args.preset, **kw)
    names = [system.bodies[i].name for i in system.planets]
    ecc = None
    if args.planet_eccentricity_um:
        m = _parse_planet_map(args.planet_eccentricity_um, "--planet-eccentricity-um", names)
        ecc = tuple(m.get(i, args.eccentricity_um) for i in range(len(names)))
    phase = None
    if args.planet_phase_deg:
        m = _parse_planet_map(args.planet_phase_deg, "--planet-phase-deg", names)
        default = [math.degrees(system.eccentricity_direction(i)) for i in system.planets]
        phase = tuple(m.get(i, default[i]) for i in range(len(names)))
    out = _check_output(args.output, "--output")
    if out.suffix.lower() != ".mcap":
        raise ConfigError("--output", str(out), "a file name ending in .mcap")
    sc = Scenario(preset=args.preset, planets=args.planets, speed_rad_s=args.speed, load_nm=args.load_nm,
                  eccentricity_um=args.eccentricity_um, planet_eccentricity_um=ecc, planet_phase_deg=phase,
                  duration_s=args.duration, transient_s=args.transient, sample_rate_hz=args.sample_rate,
                  snr_db=args.snr_db, seed=args.seed, steps_per_sample=args.steps_per_sample,
                  encoders=args.encoders, encoder_lines=args.encoder_lines, encoder_clock_hz=args.encoder_clock_hz,
                  accelerometers_deg=args.accelerometers, transfer_path=args.transfer_path)
    res = simulate(sc, system=system, progress=not args.quiet)
    write_recording(out, samples=res.samples, sample_rate=res.sample_rate, channels=res.channels, units=res.units,
                    labels=res.labels, scenario_json=sc.to_json(), tacho=res.tacho, encoders=res.encoders)
    rt = (sc.duration_s + sc.transient_s) / max(res.raw.wall_s, 1e-9)
    print(f"wrote {out}: {res.samples.shape[0]} samples x {len(res.channels)} channels at {res.sample_rate:g} Hz "
          f"({sc.duration_s:g} s), run {sc.hash}; integrator {res.steps_per_sample} steps/sample "
          f"(dt {res.raw.dt * 1e6:.3f} µs), {rt:.2f}x real time")
    return 0


def _describe(rec) -> dict:
    return {"file": str(rec.path), "channels": list(rec.channels), "units": list(rec.units),
            "sample_rate_hz": rec.sample_rate, "n_samples": rec.n_samples, "duration_s": rec.duration,
            "tacho": rec.tacho is not None, "truncated": bool(rec.truncated), "labels": rec.labels}


@command("generate")
def _cmd_generate(args) -> int:
    from planetvib.data import DatasetSpec, generate_dataset, parse_levels
    from planetvib.data._dataset import SPEC_FILE

    if args.resume and args.output:
        raise ConfigError("--resume", args.resume, "either --resume DATASET or -o DATASET, not both")
    if args.resume:
        folder = Path(args.resume)
        if not (folder / SPEC_FILE).is_file():
            raise ConfigError("--resume", str(folder), f"a dataset folder (with {SPEC_FILE})")
        spec = None
    else:
        if not args.output:
            raise ConfigError("-o/--output", None, "a dataset folder to create (or --resume DATASET)")
        folder = Path(args.output)
        if args.speed_range is not None and getattr(args, "speeds_given", False):
            raise ConfigError("--speed-range", ":".join(f"{x:g}" for x in args.speed_range),
                              "either --speeds RAD_S,... or --speed-range LO:HI, not both")
        speeds = () if args.speed_range is not None else parse_levels(args.speeds, "speeds_rad_s")
        try:
            spec = DatasetSpec(preset=args.preset, eccentricities_um=parse_levels(args.eccentricities_um,
                                                                                  "eccentricities_um"),
                               speeds_rad_s=speeds, speed_range_rad_s=args.speed_range, seeds=args.seeds,
                               snr_db=args.snr_db, duration_s=args.duration, transient_s=args.transient,
                               sample_rate_hz=args.sample_rate, load_nm=args.load_nm,
                               load_spread=args.load_spread, speed_spread=args.speed_spread,
                               planet_spread=args.planet_spread, random_phase=not args.fixed_phase,
                               base_seed=args.base_seed, encoders=args.encoders, encoder_lines=args.encoder_lines,
                               encoder_clock_hz=args.encoder_clock_hz, accelerometers_deg=args.accelerometers,
                               transfer_path=args.transfer_path)
        except ConfigError as exc:
            if exc.field != "speed_range_rad_s":
                raise
            # the range as it was typed, LO:HI, not the library's (LO, HI)
            raise ConfigError(exc.field, ":".join(f"{x:g}" for x in args.speed_range), exc.expected,
                              exc.hint) from None
        _output_folder(folder, "-o/--output")
    rep = generate_dataset(folder, spec, jobs=args.jobs, scheduler=args.scheduler, progress=not args.quiet)
    print(f"{folder}: {rep.summary()}")
    if rep.failed:
        first = " ".join(str(rep.failed[0][1]).split())
        print(f"planetvib generate: error: {len(rep.failed)} of {rep.planned} runs failed (the first: {first}); "
              f"the finished runs are kept, 'planetvib generate --resume {folder}' retries the others",
              file=sys.stderr)
        return 1
    return 0


def _print_dataset(d: dict) -> None:
    print(f"{d['folder']}: {d['runs']} runs, {d['done']} done, {d['pending']} pending, {d['failed']} failed; "
          f"{d['total_duration_s']:.1f} s of signal, {d['total_bytes'] / 1e6:.1f} MB")
    print("  runs per class and speed:")
    for k, v in d["per_class_speed"].items():
        print(f"    {k:<28} " + ", ".join(f"{s}={n}" for s, n in v.items()))
    _print_speed_histogram(d.get("speed_histogram"))
    if d.get("done_not_in_manifest"):
        print(f"  {d['done_not_in_manifest']} of the done runs are recorded on disk but not yet in the manifest "
              "(a generate was stopped); 'planetvib generate --resume' records them")
    if d["missing_files"]:
        print(f"  MISSING files of done runs: {len(d['missing_files'])} (e.g. {d['missing_files'][0]})")
    for r in d["failed_runs"][:5]:
        print(f"  failed {r['run_id']}: {r['error']}")


def _print_speed_histogram(h: dict | None, width: int = 30) -> None:
    """The runs per bin of nominal speed as a bar of '#' (data.dataset_summary's speed_histogram)."""
    if not h or not h["bins"]:
        return
    bins = h["bins"]
    if h["range_rad_s"] is None:
        print(f"  runs per nominal input speed ({h['column']}):")
        names = [f"{b['lo_rad_s']:g} rad/s" for b in bins]
    else:
        lo, hi = h["range_rad_s"]
        print(f"  nominal input speed ({h['column']}), {len(bins)} bins over [{lo:g}, {hi:g}] rad/s:")
        names = [f"[{b['lo_rad_s']:.5g}, {b['hi_rad_s']:.5g}{']' if i == len(bins) - 1 else ')'}"
                 for i, b in enumerate(bins)]
    top = max(b["runs"] for b in bins) or 1
    pad = max(len(n) for n in names)
    for name, b in zip(names, bins):
        bar = "#" * round(width * b["runs"] / top)
        done = "" if b["done"] == b["runs"] else f" ({b['done']} done)"
        print(f"    {name:<{pad}}  {bar:<{width}} {b['runs']}{done}")


def _needs_lines(card: dict) -> list[str]:
    """``channel ring2.tan0: tangential acceleration, m/s^2, ring 2 rim at 0 deg``, one line per channel and
    encoder a model card says the model needs (older cards too: planetvib.detect._model.card_sensors)."""
    from planetvib.detect._model import card_sensors
    from planetvib.detect._sensors import sensor_text
    needs = card_sensors(card)
    return ([f"  channel {d['name']}: {sensor_text(d)}" for d in needs.get("accel", {}).get("described", [])]
            + [f"  encoder {d['name']}: {sensor_text(d)}" for d in needs.get("encoders", {}).get("described", [])]
            + [f"  feature {n}: the measured input speed (tachometer or input encoder)"
               for n in needs.get("shared", {}).get("features", [])])


def _inspect_model(path: Path, as_json: bool) -> int:
    """``inspect MODEL.skops``: what its card says, first what the model needs of a recording."""
    from planetvib.detect._files import read_card
    from planetvib.detect._model import card_sensors
    from planetvib.errors import ModelError
    if not path.is_file():
        raise ModelError(f"{path}: no such model file")
    card = read_card(path)
    if as_json:
        print(json.dumps({**card, "sensor_needs": card_sensors(card)}, indent=1, default=str))
        return 0
    classes = ", ".join(map(str, card.get("classes") or []))
    print(f"{path}: {card.get('selected_model')} model of {card.get('target')} ({classes}), trained "
          f"{card.get('created')} with planetvib {card.get('planetvib_version')}")
    print(f"  sensors: {card.get('sensors', 'all')}; a recording must give:")
    for line in _needs_lines(card):
        print("  " + line)
    rng = card.get("trained_speed_range_rad_s")
    print(f"  trained speeds: {rng[0]:.6g}-{rng[1]:.6g} rad/s" if rng else "  trained speeds: unknown")
    return 0


@command("inspect")
def _cmd_inspect(args) -> int:
    import warnings
    from planetvib.data import dataset_summary, is_dataset
    if str(args.path).lower().endswith(".skops"):
        return _inspect_model(Path(args.path), args.json)
    if is_dataset(args.path):
        d = dataset_summary(args.path)
        if args.json:
            print(json.dumps(d, indent=1, default=str))
        else:
            _print_dataset(d)
        return 0
    from planetvib.data import read_recording
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        rec = read_recording(args.path)
    d = _describe(rec)
    d["warnings"] = [str(w.message) for w in caught]
    if args.json:
        print(json.dumps(d, indent=1, default=str))
        return 0
    print(f"{d['file']}")
    print(f"  {d['n_samples']} samples at {d['sample_rate_hz']:g} Hz = {d['duration_s']:.4g} s"
          f"{'  (TRUNCATED: recovered the complete part)' if d['truncated'] else ''}")
    for c, u in zip(d["channels"], d["units"]):
        print(f"  channel {c} [{u}]")
    print(f"  tachometer: {'yes' if d['tacho'] else 'no'}")
    if d["labels"]:
        print("  labels:")
        for k, v in d["labels"].items():
            print(f"    {k} = {v}")
    for w in d["warnings"]:
        print(f"  warning: {w}")
    return 0


@command("demo")
def _cmd_demo(args) -> int:
    from planetvib.demo import run_demo
    folder = _output_folder(args.output, "--output")
    run_demo(folder, jobs=args.jobs, progress=not args.quiet, quick=args.quick)
    return 0


@command("reproduce")
def _cmd_reproduce(args) -> int:
    from planetvib.sim._reproduce import reproduce
    folder = _output_folder(args.output, "--output")
    res = reproduce(folder, quick=args.quick, jobs=args.jobs, progress=not args.quiet)
    agree = sum(f["agrees"] for f in res.findings)
    print(f"wrote {folder}/report.md, statistics.csv and figures in {res.wall_s:.0f} s; "
          f"{agree} of {len(res.findings)} of the paper's claims agree")
    for f in res.findings:
        print(f"  [{'agrees' if f['agrees'] else 'DIFFERS'}] {f['claim']}: {f['planetvib']}")
    return 0


def _nothing_readable(inputs, rep, *, shown: bool = False) -> ConfigError:
    """Every input was skipped: one error that says why (the first file's reason), or, when the
    summary above has ``shown`` every reason, that points to it rather than repeating it."""
    hint = "every file was skipped"
    if shown:
        hint += " (the reasons are above)"
    elif rep.skipped:
        f, why = rep.skipped[0]
        hint += f"; {f}: {' '.join(str(why).split())}"
        if len(rep.skipped) > 1:
            hint += f"; and {len(rep.skipped) - 1} more"
    return ConfigError("inputs", inputs, "at least one readable recording", hint)


@command("features")
def _cmd_features(args) -> int:
    from planetvib.features import feature_table, save_features
    out = _check_output(args.output, "--output")
    if args.labels and not Path(args.labels).is_file():
        raise ConfigError("--labels", args.labels, "an existing CSV file with a 'file' column")
    opts = _extraction_options(args)
    kin = _kinematics(args)
    if kin is not None:
        opts["kinematics"] = kin
    # each file's rows are kept here as they come: a killed run started again resumes
    parts = out.parent / f".{out.name}.parts"
    df, rep = feature_table(args.inputs, jobs=args.jobs, scheduler=args.scheduler, progress=not args.quiet,
                            labels=args.labels, read_options=_read_options(args), checkpoint=parts, **opts)
    # what scoring must do again to get the same features
    df.attrs["extraction"] = {k: v for k, v in _extraction_options(args).items()}
    summary = _flags_in_text(rep.summary(), FLAGS["features"])
    if rep.n_ok == 0 and len(rep.skipped) == 1:
        # one file, skipped: its reason goes into the error line alone, not twice
        print(summary.splitlines()[0])
        raise _nothing_readable(args.inputs, rep)
    print(summary)
    if rep.n_ok == 0:
        raise _nothing_readable(args.inputs, rep, shown=True)
    save_features(df, out)
    shutil.rmtree(parts, ignore_errors=True)
    print(f"wrote {out}: {len(df)} windows x {sum(vocab.is_feature_column(c, df[c].dtype) for c in df.columns)} "
          "features")
    return 0


def _file_columns(path, args) -> list[str] | None:
    """The signal columns of ``path`` as the readers see them without ``--channel`` (None if unreadable)."""
    import warnings
    from planetvib.data import read_recording
    opts = {k: v for k, v in _read_options(args).items() if k not in ("channels", "channel_units")}
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return list(read_recording(path, **opts).channels)
    except PlanetvibError:
        return None


def _score_files(tm, df, args) -> list[dict]:
    """``tm.score_files(df)``; a file that lacks the model's channels while ``--channel`` picked some of its
    columns is read once more, to offer all of its columns in the error (the table has the picked ones only)."""
    from planetvib.detect import MissingSensorsError
    try:
        return tm.score_files(df)
    except MissingSensorsError as exc:
        if args.channel and "accel" in exc.lacking and "file" in df.columns and len(df):
            columns = _file_columns(df["file"].iloc[0], args)
            if columns:
                exc.with_columns(columns)
        raise


@command("score")
def _cmd_score(args) -> int:
    from planetvib.detect import TrainedModel, scores_frame
    from planetvib.features import feature_table
    tm = TrainedModel.from_file(args.model)
    opts = dict(tm.card.get("extraction") or {"window_revs": vocab.DEFAULT_WINDOW_REVS,
                                              "sidebands": vocab.DEFAULT_SIDEBANDS})
    # the channel selection of the training table (features --channels) is not a reading option: the
    # model picks its features by name, and a file without those channels gets the mapping message
    opts.pop("channels", None)
    kin = _kinematics(args)
    if kin is not None:
        opts["kinematics"] = kin
    df, rep = feature_table(args.inputs, progress=False, read_options=_read_options(args), **opts)
    if rep.n_ok == 0:
        raise _nothing_readable(args.inputs, rep)
    for f, why in rep.skipped:
        print(f"planetvib score: skipped {f}: {_flags_in_text(str(why), FLAGS['score'])}", file=sys.stderr)
    results = _score_files(tm, df, args)
    if args.json:
        print(json.dumps(results, indent=1, allow_nan=False, default=str))
    elif args.csv:
        print(scores_frame(results).to_csv(index=False), end="")
    else:
        classes = [str(c) for c in tm.classes]
        cw = max([5] + [len(c) for c in classes])
        pw = [max(10, len(c) + 3) for c in classes]
        print(f"{'file':<32} {'class':<{cw}} " + " ".join(f"{'P(' + c + ')':>{w}}" for c, w in zip(classes, pw))
              + f" {'ecc (µm)':>9}  domain")
        for r in results:
            probs = " ".join(f"{r['probabilities'].get(c, 0.0):>{w}.3f}" for c, w in zip(classes, pw))
            ecc = "-" if r.get("eccentricity_um") is None else f"{r['eccentricity_um']:.1f}"
            dom = "in" if r["in_domain"] else f"OUT: verdict unreliable ({r['domain_reason']})"
            print(f"{Path(r['file']).name:<32} {str(r['class']):<{cw}} {probs} {ecc:>9}  {dom}")
    return 0


@command("train")
def _cmd_train(args) -> int:
    from planetvib.detect import train
    out = _check_output(args.output, "--output")
    df = _read_features(args.features)
    tm = train(df, target=args.target, group=args.group, model=args.model_arg, bins=_parse_bins(args.bins),
               feature_select=args.select, sensors=args.sensors, progress=not args.quiet)
    tm.card["extraction"] = df.attrs.get("extraction")
    mpath, cpath = tm.save(out)
    card = tm.card
    print(f"trained {card['selected_model']} on {card['training_data']['rows']} windows of "
          f"{card['training_data']['groups']} {card['group_column']} groups; target {card['target']} "
          f"(classes {', '.join(map(str, card['classes']))})")
    cv = card.get("cv") or {}
    for name, fig in (cv.get("candidates") or {}).items():
        if "error" in fig:
            print(f"  {name:<7} left out: {fig['error']}")
        else:
            print(f"  {name:<7} grouped CV balanced accuracy {fig['balanced_accuracy_mean']:.3f} "
                  f"± {fig['balanced_accuracy_std']:.3f}")
    if card.get("selected_by"):
        print(f"  selected by: {card['selected_by']}")
    print(f"  sensors: {card['sensors']}; needs " + "; ".join(
        f"{kind} {', '.join(d.get('channels') or d.get('encoders') or d.get('features') or [])}"
        for kind, d in card["sensor_needs"].items()))
    for line in _needs_lines(card):
        print("  " + line)
    rng = card.get("trained_speed_range_rad_s")
    if rng:
        listed = card.get("trained_speeds_rad_s")
        print(f"  trained speeds: {rng[0]:.6g}-{rng[1]:.6g} rad/s"
              + (f" ({', '.join(f'{v:g}' for v in listed)})" if listed else "")
              + "; score marks a recording outside this range as out of domain")
    else:
        print("  trained speeds: unknown (no input.speed_rad_s, speed_rad_s or speed_nominal_rad_s in the table); "
              "score does not check the recordings' speed")
    print(f"wrote {mpath} and {cpath}")
    return 0


@command("evaluate")
def _cmd_evaluate(args) -> int:
    from planetvib.detect import TrainedModel, evaluate
    df = _read_features(args.features)
    model = args.model_arg
    if model.endswith(".skops") or Path(model).is_file():
        model = TrainedModel.from_file(model)
    if args.report:
        _output_folder(args.report, "--report").mkdir(parents=True, exist_ok=True)
    rep = evaluate(df, model=model, target=args.target, group=args.group, bins=_parse_bins(args.bins),
                   feature_select=args.select, sensors=args.sensors, held_out_speeds=args.held_out_speeds,
                   leave_speed_out=args.leave_speed_out, allow_window_split=args.allow_window_split,
                   report_dir=args.report, progress=not args.quiet)
    if args.json:
        print(json.dumps(rep, indent=1, allow_nan=False))
        return 0
    from planetvib.detect import report_markdown
    print(report_markdown(rep))
    if args.report:
        speed = rep.get("speed") or {}
        print(f"wrote {args.report}/report.md, report.json"
              + (", confusion_matrix.png" if rep["grouped_possible"] else "")
              + (", speed.png" if speed.get("held_out") or speed.get("leave_speed_out") else ""))
    return 0


@command("plot")
def _cmd_plot(args) -> int:
    from planetvib.data import plot_recording, read_recording
    _check_output(args.output, "--output")
    rec = read_recording(args.path)
    plot_recording(rec, path=args.output, revs=args.revs)
    print(f"wrote {args.output}")
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
