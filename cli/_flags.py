"""Field -> flag: how an error of the library, which names its arguments by
their API fields (``speed_rad_s``), reads on the command line, which names
them by the flags the user typed (``--speed``).

:data:`FLAGS` maps, per command, each field to the flag that sets it, and
:func:`cli_message` applies it where a command's error is reported.
"""
from __future__ import annotations

import re

from planetvib.errors import ConfigError, PlanetvibError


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
              "channels": "--channel NAME=COLUMN",
              # a speed verdict's reason points to evaluate's option
              "leave_speed_out": "--leave-speed-out"},
    "train": {**_MODEL_FLAGS, **_PARALLEL_FLAGS, "output": "--output"},
    "evaluate": {**_MODEL_FLAGS, **_PARALLEL_FLAGS, "allow_window_split": "--allow-window-split", "report_dir": "--report",
                 "held_out_speeds": "--held-out-speeds", "leave_speed_out": "--leave-speed-out"},
    "plot": {"path": "FILE", "revs": "--revs", "output": "--output"},
}

_INDEXED = re.compile(r"^(?P<base>[A-Za-z_]\w*)\[(?P<index>\d+)\]$")
#: a field of a reader's map, keyed by the name the user gave: ``encoders['sun']``, ``channels['ring2.ax']``
_KEYED = re.compile(r"^(?P<base>[A-Za-z_]\w*)\[(?P<quote>['\"])(?P<key>.*)(?P=quote)\]$")
#: a keyed field whose flag is the reader's, whatever else the command calls by that name: ``channels['ring2.ax']``
#: is the reader's map (``--channel NAME=COLUMN``), never the extraction's selection (features ``--channels``)
_KEYED_FLAGS = {"channels": "--channel", "channel_units": "--channel", "encoders": "--encoder", "joints": "--joint"}


_KEYED_IN_TEXT = re.compile(r"(?<![\w./-])[A-Za-z_]\w*\[(['\"])[^'\"]*\1\](?=: got )")


def _keyed_flag(field: str, flags: dict[str, str]) -> str | None:
    """``encoders['sun']`` -> ``--encoder sun``: the flag of a reader's map and the name the user
    typed before its ``=``; None when the command has no such flag."""
    m = _KEYED.match(field)
    if m is None or m["base"] not in flags:
        return None
    word = _KEYED_FLAGS.get(m["base"], flags[m["base"]].split()[0])
    return f"{word} {m['key']}" if word.startswith("-") else None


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
    # a reader's keyed field leading an error quoted in the words: encoders['sun']: got ...
    text = _KEYED_IN_TEXT.sub(lambda m: _keyed_flag(m[0], flags) or m[0], text)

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
    reads ``--speed: got -121.0, expected a number > 0``; any other error's
    words are mapped the same way (``give sample_rate=`` reads ``give
    --sample-rate``).
    """
    if callable(getattr(exc, "with_flags", None)):
        # an error that says how to map a file's sensors (planetvib.detect.MissingSensorsError)
        return exc.with_flags(_SENSOR_MAP_FLAGS)
    flags = FLAGS.get(command or "", {})
    if type(exc) is not ConfigError:
        # a recording's, a model's or a dataset's error names the API keywords it needs
        # (``sample_rate``, ``speed_rad_s``): the command line reads them as its flags
        return _flags_in_text(str(exc), flags)
    field = str(exc.field)
    flag = flags.get(field)
    if flag is None:
        flag = _keyed_flag(field, flags)
    if flag is None and (m := _INDEXED.match(field)) and m["base"] in flags:
        flag = f"{flags[m['base']]} (entry {int(m['index']) + 1})"
    if flag is None:
        flag = _flags_in_text(field, flags)
    expected = _flags_in_text(str(exc.expected), flags)
    hint = _flags_in_text(str(exc.hint), flags) if exc.hint else None
    return str(ConfigError(flag, exc.value, expected, hint))


def cli_text(text: str, command: str | None) -> str:
    """Any words of the library (a warning, a skipped file's reason, a domain
    verdict's reason) as ``command`` prints them: the API fields named in them
    replaced by the command's flags (:data:`FLAGS`, :func:`_flags_in_text`).

    >>> cli_text("give sample_rate= (Hz)", "features")
    'give --sample-rate (Hz)'
    >>> cli_text("check sample_rate and speed_rad_s", "score")
    'check --sample-rate and --speed'
    """
    return _flags_in_text(str(text), FLAGS.get(command or "", {}))
