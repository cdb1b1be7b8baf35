"""The command line under bad input: every command, missing, malformed and
out-of-range arguments exit non-zero with one line that names the argument,
and never a traceback (issue 8's matrix: the commands of the simulation and
dataset stages, then features, score, train, evaluate, demo and presets).

The argument is named as the user typed it: the flag (``--speed``), never
the library's field behind it (``speed_rad_s``); issue 17.

A case whose other arguments must be valid names its files as ``{rec}``,
``{model}``, ... (see :func:`cli_files`); they are made once per module."""
from __future__ import annotations

import os
import pickle
import re
import resource
import shutil
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from planetvib.cli.main import FLAGS, main

GFD_CSV = Path(__file__).parent / "data" / "gfd" / "h30hz0.csv.gz"

CASES = [
    # (argv, the argument the message must name)
    (["modes"], "PRESET"),
    (["modes", "no_such_preset"], "PRESET"),
    (["modes", "lin_parker_1999", "--planets", "0"], "--planets"),
    (["modes", "lin_parker_1999", "--planets", "two"], "--planets"),
    (["modes", "lin_parker_1999", "--speed", "-3"], "--speed"),
    (["modes", "lin_parker_1999", "--speed", "nan"], "--speed"),
    (["stiffness", "nope"], "PRESET"),
    (["stiffness", "single_stage", "--planets", "0"], "--planets"),
    (["stiffness", "single_stage", "--plot", "/no/such/dir/x.png"], "--plot"),
    (["simulate"], "--output"),
    (["simulate", "-o", "x.txt"], "--output"),
    (["simulate", "-o", "/no/such/dir/x.mcap"], "--output"),
    (["simulate", "--speed", "-1", "-o", "r.mcap"], "--speed"),
    (["simulate", "--speed", "-121", "-o", "r.mcap"], "--speed: got -121.0, expected"),
    (["simulate", "--speed", "fast", "-o", "r.mcap"], "--speed"),
    (["simulate", "--eccentricity-um", "-5", "-o", "r.mcap"], "--eccentricity-um"),
    (["simulate", "--eccentricity-um", "5000", "-o", "r.mcap"], "--eccentricity-um"),
    (["simulate", "--planet-eccentricity-um", "9=40", "-o", "r.mcap"], "--planet-eccentricity-um"),
    (["simulate", "--planet-eccentricity-um", "1:40", "-o", "r.mcap"], "--planet-eccentricity-um"),
    (["simulate", "--planet-eccentricity-um", "p1=lots", "-o", "r.mcap"], "--planet-eccentricity-um"),
    (["simulate", "--planet-eccentricity-um", "1=-5", "-o", "r.mcap"], "--planet-eccentricity-um (entry 1)"),
    (["simulate", "--planet-phase-deg", "2=inf", "-o", "r.mcap"], "--planet-phase-deg (entry 2)"),
    (["simulate", "--load-nm", "-5", "-o", "r.mcap"], "--load-nm"),
    (["simulate", "--transient", "-1", "-o", "r.mcap"], "--transient"),
    (["simulate", "--duration", "0", "-o", "r.mcap"], "--duration"),
    (["simulate", "--sample-rate", "10", "-o", "r.mcap"], "--sample-rate"),
    (["simulate", "--sample-rate", "100", "-o", "r.mcap"], "--sample-rate: got 100.0, expected >= 2300.66 Hz"),
    (["simulate", "--snr-db", "nan", "-o", "r.mcap"], "--snr-db"),
    (["simulate", "--snr-db=-inf", "-o", "r.mcap"], "--snr-db: got -inf"),
    (["simulate", "--snr-db", "loud", "-o", "r.mcap"], "--snr-db"),
    (["simulate", "--seed", "-2", "-o", "r.mcap"], "--seed"),
    (["simulate", "--steps-per-sample", "0", "-o", "r.mcap"], "--steps-per-sample"),
    (["simulate", "--preset", "nope", "-o", "r.mcap"], "--preset"),
    (["simulate", "--encoders", "", "-o", "r.mcap"], "--encoders"),
    (["simulate", "--encoders", "input,,output", "-o", "r.mcap"], "--encoders"),
    (["simulate", "--encoders", "input,input", "-o", "r.mcap"], "--encoders"),
    (["simulate", "--encoders", "none,sun", "-o", "r.mcap"], "--encoders"),
    (["simulate", "--encoder-lines", "0", "-o", "r.mcap"], "--encoder-lines"),
    (["simulate", "--encoder-lines", "many", "-o", "r.mcap"], "--encoder-lines"),
    (["simulate", "--encoder-clock-hz", "0", "-o", "r.mcap"], "--encoder-clock-hz"),
    (["simulate", "--encoder-clock-hz", "inf", "-o", "r.mcap"], "--encoder-clock-hz"),
    # refused before the integration: a clock slower than 2 ticks per edge, a member that is not there
    (["simulate", "--encoder-clock-hz", "10000", "-o", "r.mcap"], "--encoder-clock-hz: got 10000.0, expected a "
                                                                   "counter clock of at least 2 ticks per edge"),
    (["simulate", "--encoders", "bogus", "-o", "r.mcap"], "--encoders: got 'bogus'"),
    (["simulate", "--encoders", "ring2", "-o", "r.mcap"], "ring2 does not turn"),
    (["generate"], "-o/--output"),
    (["generate", "--resume", "a", "-o", "b"], "--resume"),
    (["generate", "--resume", "no_such_folder"], "--resume"),
    (["generate", "-o", "ds", "--eccentricities-um", "0:80"], "--eccentricities-um"),
    (["generate", "-o", "ds", "--eccentricities-um", "a,b"], "--eccentricities-um"),
    (["generate", "-o", "ds", "--speeds", "0"], "--speeds"),
    (["generate", "-o", "ds", "--seeds", "0"], "--seeds"),
    (["generate", "-o", "ds", "--jobs", "0"], "--jobs"),
    (["generate", "-o", "ds", "--load-spread", "3"], "--load-spread"),
    (["generate", "-o", "ds", "--speed-spread", "0.9"], "--speed-spread"),
    (["generate", "-o", "ds", "--planet-spread", "-1"], "--planet-spread"),
    (["generate", "-o", "ds", "--eccentricities-um", "-10,0"], "--eccentricities-um"),
    (["generate", "-o", "ds", "--speeds", "-121"], "--speeds: got [-121.0], expected"),
    (["generate", "-o", "ds", "--snr-db", "nan"], "--snr-db"),
    (["generate", "-o", "ds", "--snr-db", "20,loud"], "--snr-db"),
    (["generate", "-o", "ds", "--duration", "0"], "--duration"),
    (["generate", "-o", "ds", "--transient", "-1"], "--transient"),
    (["generate", "-o", "ds", "--sample-rate", "10"], "--sample-rate"),
    (["generate", "-o", "ds", "--load-nm", "-1"], "--load-nm"),
    (["generate", "-o", "ds", "--base-seed", "-1"], "--base-seed"),
    (["generate", "-o", "ds", "--encoders", "input,input"], "--encoders"),
    (["generate", "-o", "ds", "--encoder-lines", "0"], "--encoder-lines"),
    (["generate", "-o", "ds", "--encoder-clock-hz", "-1"], "--encoder-clock-hz"),
    (["generate", "-o", "ds", "--preset", "nope"], "--preset: got 'nope'"),
    (["generate", "-o", "ds", "--speed-range", "100"], "--speed-range"),
    (["generate", "-o", "ds", "--speed-range", "a:b"], "--speed-range"),
    (["generate", "-o", "ds", "--speed-range", "400:100"], "--speed-range: got '400:100', expected LO < HI"),
    (["generate", "-o", "ds", "--speed-range", "-1:100"], "--speed-range: got '-1:100'"),
    (["generate", "-o", "ds", "--speed-range", "100:100"], "--speed-range: got '100:100'"),
    (["generate", "-o", "ds", "--speed-range", "100:99000"], "--speed-spread"),
    (["generate", "-o", "ds", "--speeds", "121", "--speed-range", "100:400"], "--speed-range"),
    (["inspect"], "FILE_OR_DATASET"),
    (["inspect", "no_such_file.mcap"], "no_such_file.mcap"),
    (["plot", "x.mcap"], "--output"),
    (["reproduce", "--jobs", "0"], "--jobs"),
    (["nonsense"], "COMMAND"),
    # features: the recording is valid unless the case is about it
    (["features"], "DATASET_OR_FILE"),
    (["features", "{rec}"], "-o/--output"),
    (["features", "{rec}", "-o", "f.parquet", "--window-revs", "two"], "--window-revs"),
    (["features", "{rec}", "-o", "f.parquet", "--window-revs", "0", "--quiet"], "--window-revs"),
    (["features", "{rec}", "-o", "f.parquet", "--window-revs", "2.5", "--quiet"], "--window-revs"),
    (["features", "{rec}", "-o", "f.parquet", "--window-revs", "nan", "--quiet"], "--window-revs"),
    (["features", "{rec}", "-o", "f.parquet", "--window-revs", "1000", "--quiet"], "--window-revs"),
    (["features", "{rec}", "-o", "f.parquet", "--window-s", "-1", "--quiet"], "--window-s"),
    (["features", "{rec}", "-o", "f.parquet", "--window-s", "0.01", "--quiet"], "--window-s"),
    (["features", "{rec}", "-o", "f.parquet", "--sidebands", "x"], "--sidebands"),
    (["features", "{rec}", "-o", "f.parquet", "--window-revs", "1", "--sidebands", "-1", "--quiet"], "--sidebands"),
    (["features", "{rec}", "-o", "f.parquet", "--jobs", "0"], "--jobs"),
    (["features", "{rec}", "-o", "f.parquet", "--jobs", "two"], "--jobs"),
    (["features", "{csv}", "-o", "f.parquet", "--quiet"], "--sample-rate"),
    (["features", "{csv}", "-o", "f.parquet", "--sample-rate", "-1", "--quiet"], "--sample-rate"),
    (["features", "{csv}", "-o", "f.parquet", "--sample-rate", "fast"], "--sample-rate"),
    (["features", "no_such_file.mcap", "-o", "f.parquet", "--quiet"], "no_such_file.mcap"),
    (["features", "{table}", "-o", "f.parquet", "--quiet"], "not a kind of recording"),
    (["features", "{rec}", "-o", "/no/such/dir/f.parquet"], "--output"),
    (["features", "{rec}", "-o", "."], "--output"),
    (["features", "{rec}", "-o", "f.parquet", "--labels", "no_such.csv"], "--labels"),
    (["features", "{rec}", "-o", "f.parquet", "--mesh-hz", "100"], "--mesh-hz/--carrier-hz"),
    (["features", "{rec}", "-o", "f.parquet", "--mesh-hz", "-100", "--carrier-hz", "2"], "--mesh-hz"),
    (["features", "{rec}", "-o", "f.parquet", "--mesh-hz", "100", "--carrier-hz", "2", "--planet-hz", "abc"],
     "--planet-hz"),
    (["features", "{rec}", "-o", "f.parquet", "--preset", "paper_compound"], "--speed"),
    (["features", "{rec}", "-o", "f.parquet", "--preset", "paper_compound", "--speed", "-5"], "--speed"),
    (["features", "{rec}", "-o", "f.parquet", "--channels", "nosuch", "--quiet"], "--channels"),
    (["features", "{csv}", "-o", "f.parquet", "--sample-rate", "2560", "--channel", "a1"], "--channel"),
    (["features", "{rec}", "-o", "f.parquet", "--scheduler", "notanaddress"], "--scheduler"),
    # the reader's shaft encoders (not simulate's --encoders): NAME=COLUMN, a count with them
    (["features", "{csv}", "-o", "f.parquet", "--sample-rate", "2560", "--encoder", "x"], "--encoder: got 'x'"),
    (["features", "{csv}", "-o", "f.parquet", "--sample-rate", "2560", "--encoder", "=t"], "--encoder: got '=t'"),
    (["features", "{csv}", "-o", "f.parquet", "--encoder", "sun=a", "--encoder", "sun=b"], "--encoder: got 'sun=b'"),
    (["features", "{csv}", "-o", "f.parquet", "--sample-rate", "2560", "--encoder", "sun=a1"], "--encoder-lines"),
    (["features", "{csv}", "-o", "f.parquet", "--encoder-lines", "0"], "--encoder-lines"),
    (["features", "{csv}", "-o", "f.parquet", "--encoder-lines", "many"], "--encoder-lines"),
    (["features", "{csv}", "-o", "f.parquet", "--sample-rate", "2560", "--encoder", "sun=nosuch",
      "--encoder-lines", "8", "--quiet"], "--encoder sun: got 'nosuch'"),
    (["features", "{rec}", "-o", "f.parquet", "--joint", "shaft"], "--joint: got 'shaft'"),
    (["features", "{rec}", "-o", "f.parquet", "--joint", "a=sun", "--joint", "b=sun", "--quiet"], "--joint"),
    # score: the model is valid unless the case is about it
    (["score"], "--model"),
    (["score", "{rec}"], "--model"),
    (["score", "{rec}", "--model", "no_such_model.skops"], "no_such_model.skops"),
    (["score", "{rec}", "--model", "{junk}"], "junk.skops: not a skops model file"),
    (["score", "{rec}", "--model", "{pickle}"], "pickled.skops: not a skops model file"),
    (["score", "{rec}", "--model", "{nocard}"], "nocard.card.json"),
    (["score", "{rec}", "--model", "{truncated}"], "truncated.skops"),
    (["score", "{rec}", "--model", "{labelled}"], "labelled.parquet: not a skops model file"),
    (["score", "no_such_file.mcap", "--model", "{model}"], "no_such_file.mcap"),
    (["score", "{csv}", "--model", "{model}"], "--sample-rate"),
    (["score", "{csv}", "--model", "{model}", "--sample-rate", "-1"], "--sample-rate"),
    (["score", "{csv}", "--model", "{model}", "--sample-rate", "two"], "--sample-rate"),
    (["score", "{csv}", "--model", "{model}", "--sample-rate", "2560", "--json", "--csv"], "--csv"),
    (["score", "{csv}", "--model", "{model}", "--sample-rate", "2560", "--mesh-hz", "5", "--carrier-hz", "1",
      "--planet-hz", "x"], "--planet-hz"),
    (["score", "{other}", "--model", "{model}", "--sample-rate", "2560"], "the feature table lacks"),
    (["score", "{rec}", "--model", "{model}", "--preset", "paper_compound", "--speed", "-5"], "--speed"),
    (["score", "{rec}", "--model", "{model}", "--mesh-hz", "-1", "--carrier-hz", "1"], "--mesh-hz"),
    (["score", "{csv}", "--model", "{model}", "--sample-rate", "2560", "--encoder", "x"], "--encoder: got 'x'"),
    (["score", "{csv}", "--model", "{model}", "--sample-rate", "2560", "--encoder", "sun=a1"], "--encoder-lines"),
    (["score", "{csv}", "--model", "{model}", "--encoder-lines", "0"], "--encoder-lines"),
    (["score", "{rec}", "--model", "{model}", "--joint", "a"], "--joint: got 'a'"),
    # train: the feature table is valid unless the case is about it
    (["train"], "FEATURES.parquet"),
    (["train", "{labelled}"], "-o/--output"),
    (["train", "no_such.parquet", "-o", "m.skops"], "FEATURES.parquet"),
    (["train", "{table}", "-o", "m.skops"], "FEATURES.parquet"),
    (["train", "{labelled}", "-o", "m.skops", "--model", "nosuchkind"], "--model: got 'nosuchkind'"),
    (["train", "{unlabelled}", "-o", "m.skops"], "--target: got 'severity'"),
    (["train", "{labelled}", "-o", "m.skops", "--target", "nosuchcol"], "--target: got 'nosuchcol'"),
    (["train", "{labelled}", "-o", "m.skops", "--target", "u.rms"], "--target: got 'u.rms'"),
    (["train", "{labelled}", "-o", "m.skops", "--target", "condition", "--group", "nosuchcol"],
     "--group: got 'nosuchcol'"),
    (["train", "{labelled}", "-o", "m.skops", "--bins", "none0,mild5"], "--bins"),
    (["train", "{labelled}", "-o", "m.skops", "--bins", "none:x,mild:5"], "--bins"),
    (["train", "{labelled}", "-o", "m.skops", "--bins", "none:0,mild:nan"], "--bins"),
    (["train", "{labelled}", "-o", "m.skops", "--bins", "mild:5,none:0"], "--bins"),
    (["train", "{labelled}", "-o", "m.skops", "--bins", "none:0"], "--bins"),
    (["train", "{labelled}", "-o", "m.skops", "--select", "0"], "--select"),
    (["train", "{labelled}", "-o", "m.skops", "--select", "two"], "--select"),
    (["train", "{labelled}", "-o", "/no/such/dir/m.skops"], "--output"),
    (["train", "{labelled}", "-o", "m.skops", "--sensors", "bogus"], "--sensors"),
    (["train", "{labelled}", "-o", "m.skops", "--target", "condition", "--sensors", "encoders"],
     "--sensors: got 'encoders', expected a sensor set the feature table has features of: 'accel', 'all'"),
    (["train", "{labelled}", "-o", "."], "--output"),
    # evaluate
    (["evaluate"], "FEATURES.parquet"),
    (["evaluate", "no_such.parquet"], "FEATURES.parquet"),
    (["evaluate", "{table}"], "FEATURES.parquet"),
    (["evaluate", "{labelled}", "--model", "nosuchkind"], "--model: got 'nosuchkind'"),
    (["evaluate", "{labelled}", "--model", "no_such_model.skops"], "no_such_model.skops"),
    (["evaluate", "{labelled}", "--model", "{junk}"], "junk.skops: not a skops model file"),
    (["evaluate", "{unlabelled}"], "--target: got 'severity'"),
    (["evaluate", "{labelled}", "--target", "condition", "--group", "nosuchcol"], "--group: got 'nosuchcol'"),
    (["evaluate", "{labelled}", "--bins", "none0"], "--bins"),
    (["evaluate", "{labelled}", "--select", "0"], "--select"),
    (["evaluate", "{labelled}", "--model", "{model}", "--select", "3"], "--select: got 3"),
    (["evaluate", "{labelled}", "--target", "condition", "--report", "{rec}"], "--report"),
    (["evaluate", "{labelled}", "--sensors", "bogus"], "--sensors"),
    (["evaluate", "{labelled}", "--target", "condition", "--sensors", "encoders"], "--sensors: got 'encoders'"),
    (["evaluate", "{labelled}", "--model", "{model}", "--sensors", "encoders"], "--sensors: got 'encoders'"),
    (["evaluate", "{labelled}", "--held-out-speeds", "abc"], "--held-out-speeds: expected LO:HI"),
    (["evaluate", "{labelled}", "--held-out-speeds", "300:150"], "--held-out-speeds: LO must be below HI"),
    (["evaluate", "{labelled}", "--held-out-speeds=-1:150"], "--held-out-speeds: speeds must be >= 0"),
    (["evaluate", "{labelled}", "--target", "condition", "--held-out-speeds", "100:200"],
     "--held-out-speeds: got (100.0, 200.0), expected a feature table whose rows carry the runs' speed"),
    (["evaluate", "{labelled}", "--target", "condition", "--leave-speed-out"], "--leave-speed-out: got 6"),
    (["evaluate", "{labelled}", "--leave-speed-out", "1"], "--leave-speed-out: N_BINS must be an integer >= 2"),
    # demo and presets (nothing runs: each case fails on its arguments)
    (["demo", "--jobs", "0"], "--jobs"),
    (["demo", "--jobs", "two"], "--jobs"),
    (["demo", "-o", "{rec}"], "--output"),
    (["demo", "--bogus"], "--bogus"),
    (["presets", "extra"], "extra"),
    (["presets", "--json"], "--json"),
]


@pytest.fixture(scope="module")
def cli_files(tmp_path_factory, short_runs):
    """The valid (and the deliberately invalid) files the cases name as ``{key}``."""
    from planetvib.data import write_recording
    d = tmp_path_factory.mktemp("cli_inputs")
    sim = short_runs[0.0]
    f = {"rec": d / "rec.mcap", "csv": GFD_CSV, "other": d / "other.csv", "labelled": d / "labelled.parquet",
         "unlabelled": d / "unlabelled.parquet", "model": d / "model.skops", "junk": d / "junk.skops",
         "pickle": d / "pickled.skops", "nocard": d / "nocard.skops", "truncated": d / "truncated.skops",
         "table": d / "table.parquet"}
    write_recording(f["rec"], samples=sim.samples, sample_rate=sim.sample_rate, channels=sim.channels,
                    units=sim.units, labels=sim.labels, tacho=sim.tacho)
    # 2.5 s of two channels the model has never seen
    pd.DataFrame(np.random.default_rng(0).standard_normal((6400, 2)), columns=["u", "v"]).to_csv(f["other"],
                                                                                               index=False)
    assert main(["features", str(GFD_CSV), str(GFD_CSV.with_name("b30hz0.csv.gz")), "--sample-rate", "2560",
                 "--window-s", "1", "-o", str(f["unlabelled"]), "--quiet"]) == 0
    df = pd.read_parquet(f["unlabelled"])
    df["condition"] = np.where(df["file"].str.contains("h30"), "healthy", "broken")
    df.to_parquet(f["labelled"])
    assert main(["train", str(f["labelled"]), "--target", "condition", "--group", "file", "-o", str(f["model"]),
                 "--quiet"]) == 0
    f["junk"].write_text("not a model\n")
    f["pickle"].write_bytes(pickle.dumps({"a": 1}))
    shutil.copy(f["model"], f["nocard"])
    data = f["model"].read_bytes()
    f["truncated"].write_bytes(data[: len(data) // 2])
    shutil.copy(d / "model.card.json", d / "truncated.card.json")
    f["table"].write_text("not a parquet file\n")
    return {k: str(v) for k, v in f.items()}


@pytest.mark.parametrize("argv, name", CASES, ids=[" ".join(c[0]) or "(none)" for c in CASES])
def test_bad_input_is_one_line_naming_the_argument(argv, name, capsys, tmp_path, monkeypatch, request):
    if any("{" in a for a in argv):
        files = request.getfixturevalue("cli_files")
        capsys.readouterr()  # what making the files printed (on first use) is not this case's output
        argv = [a.format(**files) for a in argv]
    monkeypatch.chdir(tmp_path)
    try:
        code = main(argv)
    except SystemExit as exc:  # argparse's own errors exit through SystemExit
        code = exc.code
    err = capsys.readouterr().err
    assert code not in (0, None)
    assert name in err
    assert "Traceback" not in err
    lines = [ln for ln in err.strip().splitlines() if not ln.startswith("usage:") and not ln.startswith("  ")]
    assert len(lines) == 1, err
    command = next((a for a in argv if not a.startswith("-")), None)
    assert not _internal_names(err, command), err


def _internal_names(err: str, command: str | None) -> list[str]:
    """The API fields of ``command`` that ``err`` names in place of their
    flag: a field with an underscore anywhere as a word, any field where a
    field stands (``target: got``, ``group=``)."""
    found = []
    for field in FLAGS.get(command, {}):
        word = rf"(?<![\w./-]){re.escape(field)}"
        pattern = word + (r"(?!\w)" if "_" in field else r"(: got|=)")
        if re.search(pattern, err):
            found.append(field)
    return found


def test_every_command_has_a_flag_table():
    """The matrix covers every command, and each has its field -> flag table."""
    from planetvib.cli.main import COMMANDS
    covered = {next(a for a in argv if not a.startswith("-")) for argv, _ in CASES if argv}
    assert set(COMMANDS) <= covered | {"inspect", "plot"} and set(COMMANDS) == set(FLAGS)
    for command, table in FLAGS.items():
        for field, flag in table.items():
            assert flag.startswith("-") or flag.isupper() or "." in flag, (command, field, flag)


@pytest.mark.parametrize("command, field, flag", [("simulate", "speed_rad_s", "--speed"),
                                                  ("simulate", "encoder_lines", "--encoder-lines"),
                                                  ("generate", "speeds_rad_s", "--speeds"),
                                                  ("generate", "speed_range_rad_s", "--speed-range"),
                                                  ("features", "window_revs", "--window-revs"),
                                                  ("train", "feature_select", "--select"),
                                                  ("features", "encoder_lines", "--encoder-lines"),
                                                  ("score", "encoder_lines", "--encoder-lines")])
def test_cli_message_names_the_flag_in_the_field_and_the_words(command, field, flag):
    from planetvib.cli.main import cli_message
    from planetvib.errors import ConfigError
    exc = ConfigError(field, -1, f"a value, see {field}", hint=f"pass {field}=2")
    msg = cli_message(exc, command)
    assert msg == f"{flag}: got -1, expected a value, see {flag} (pass {flag} 2)"
    assert cli_message(ConfigError(f"{field}[2]", -1, "x"), command) == f"{flag} (entry 3): got -1, expected x"
    assert cli_message(ConfigError("no_such_field", 1, "x"), command) == "no_such_field: got 1, expected x"


@pytest.mark.parametrize("command, field, flag", [("train", "sensors", "--sensors"),
                                                  ("evaluate", "sensors", "--sensors"),
                                                  ("features", "encoders", "--encoder"),
                                                  ("score", "encoders", "--encoder"),
                                                  ("score", "joints", "--joint")])
def test_cli_message_names_the_flag_of_a_one_word_field(command, field, flag):
    """A field without an underscore is a flag where it stands as the field or as a keyword."""
    from planetvib.cli.main import cli_message
    from planetvib.errors import ConfigError
    exc = ConfigError(field, "x", "a value", hint=f"pass {field}=y")
    assert cli_message(exc, command) == f"{flag}: got 'x', expected a value (pass {flag} y)"


def test_cli_message_takes_the_flag_a_field_is_written_with():
    """``name (--flag)``, a field written with its flag beside it: the flag alone."""
    from planetvib.cli.main import cli_message
    from planetvib.errors import ConfigError
    exc = ConfigError("sample_rate (--sample-rate)", None, "a rate",
                      hint="name a column with time_column=, --time-column, or pass sample_rate=HZ")
    assert cli_message(exc, "features") == ("--sample-rate: got None, expected a rate (name a column with "
                                            "--time-column, or pass --sample-rate HZ)")


@pytest.mark.parametrize("command, field, flag", [
    ("score", "channels['tacho']", "--channel tacho"),
    # features' --channels is the extraction's selection; a keyed channels is the reader's map
    ("features", "channels['ring2.ax']", "--channel ring2.ax"),
    ("features", "channel_units['a1']", "--channel a1"),
    ("features", "encoders['sun']", "--encoder sun"),
    ("score", "joints['shaft']", "--joint shaft"),
])
def test_a_field_keyed_by_the_users_name_reads_as_the_flag_and_the_name(command, field, flag):
    """The readers' maps name their entries by the name the user gave (``encoders['sun']``): the
    command line reads the flag and that name, as the user typed them before the ``=``."""
    from planetvib.cli.main import cli_message
    from planetvib.errors import ConfigError
    assert cli_message(ConfigError(field, "x", "a column"), command) == f"{flag}: got 'x', expected a column"


def test_full_disk_during_simulate_leaves_no_file_and_says_so(tmp_path):
    """A file-size limit (as a full disk) while writing the recording: one
    line naming the problem, a non-zero exit, and nothing under the final name."""
    out = tmp_path / "run.mcap"
    out_old = tmp_path / "old.mcap"
    out_old.write_bytes(b"previous output")

    def limit():
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)  # write() fails with EFBIG instead of killing us
        resource.setrlimit(resource.RLIMIT_FSIZE, (20_000, 20_000))

    r = subprocess.run([sys.executable, "-m", "planetvib.cli.main", "simulate", "--duration", "0.2",
                        "--transient", "0.01", "--quiet", "-o", str(out)], preexec_fn=limit,
                       capture_output=True, text=True, cwd=tmp_path)
    assert r.returncode != 0, r.stderr
    assert "File too large" in r.stderr and "Traceback" not in r.stderr
    assert not out.exists()
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]
    assert out_old.read_bytes() == b"previous output"


def test_a_csv_without_a_rate_is_explained_once_with_flags_only(tmp_path, capsys):
    # a new user once got a 400-character reason twice, with the API's sample_rate= beside the flag
    code = main(["features", str(GFD_CSV), "-o", str(tmp_path / "f.parquet"), "--quiet"])
    out, err = capsys.readouterr()
    assert code != 0
    both = out + err
    assert both.count("does not record its sample rate") == 1
    assert "(give it: --sample-rate HZ)" in both and "--time-column" in both
    assert "sample_rate=" not in both and "time_column=" not in both
    assert "every file was skipped" in err and "Traceback" not in both


@pytest.mark.parametrize("command", ["generate", "features", "demo", "reproduce"])
def test_jobs_default_to_the_free_cores_and_help_says_so(capsys, command):
    from planetvib.cli.main import free_cores
    n, why = free_cores()
    assert n >= 1 and f"here {n}" in why
    with pytest.raises(SystemExit):
        main([command, "--help"])
    out = " ".join(capsys.readouterr().out.split())
    # (the load average may move between the two readings: the number itself is not compared)
    assert re.search(r"\(default the free cores: \d+ cores less a load of [\d.]+, here [1-9]\d*\)", out)


def test_several_unreadable_files_are_each_explained_once_above_the_error(tmp_path, capsys):
    code = main(["features", str(GFD_CSV), str(GFD_CSV.with_name("b30hz0.csv.gz")), "-o",
                 str(tmp_path / "f.parquet"), "--quiet"])
    out, err = capsys.readouterr()
    assert code != 0
    assert (out + err).count("does not record its sample rate") == 2
    assert "every file was skipped (the reasons are above)" in err


@pytest.mark.parametrize("command, text, flag", [
    ("features", "no sample rate in the file: give sample_rate= (Hz)", "--sample-rate"),
    ("score", "the mesh line is not where the model's kinematics put it: check sample_rate and speed_rad_s",
     "--speed"),
    ("features", "no kinematics: give mesh_hz, carrier_hz and planet_hz", "--planet-hz"),
])
def test_every_library_text_reads_with_the_flags(command, text, flag):
    """Not only a ConfigError's field: a recording's error, a warning or a domain reason names the
    API keywords, and the command line prints them as its flags (issue 17: the library never
    spells a flag; the CLI alone maps)."""
    from planetvib.cli._flags import cli_message, cli_text
    from planetvib.errors import RecordingError
    for out in (cli_message(RecordingError("run.csv", text), command), cli_text(text, command)):
        assert flag in out, out
        assert not _internal_names(out, command), out


def test_a_warning_reads_with_the_flags(monkeypatch, capsys):
    """A warning raised inside a command is printed on one line, with the flags of that command;
    a command without the flag leaves the API's keyword as it is."""
    import warnings

    from planetvib.cli import main as cli_main
    from planetvib.errors import PlanetvibError

    def warn_then_fail(args):
        warnings.simplefilter("always")  # the same warning twice, from two commands
        warnings.warn("the stamps disagree with sample_rate=25600")
        raise PlanetvibError("stop")

    monkeypatch.setattr(warnings, "filters", list(warnings.filters))
    monkeypatch.setattr(warnings, "showwarning", warnings.showwarning)
    monkeypatch.setitem(cli_main.COMMANDS, "features", warn_then_fail)
    monkeypatch.setitem(cli_main.COMMANDS, "presets", warn_then_fail)
    assert cli_main.main(["features", "x.csv", "-o", "f.parquet"]) != 0
    assert "features: warning: the stamps disagree with --sample-rate 25600\n" in capsys.readouterr().err
    assert cli_main.main(["presets"]) != 0
    assert "presets: warning: the stamps disagree with sample_rate=25600\n" in capsys.readouterr().err
