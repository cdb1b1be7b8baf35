"""Sensors as they are installed (issue 16): what a model needs, said by channel, and mapping a
file's columns to it with units.

* :func:`~planetvib.detect._sensors.describe_channel` and ``describe_encoder``: quantity, unit and
  place of a channel (``ring2.tan0``: tangential acceleration, m/s^2, ring 2 rim at 0 deg) and of an
  encoder (by member);
* the model card lists them (``sensor_needs.*.described``), older cards are described on reading,
  ``planetvib train`` and ``planetvib inspect MODEL.skops`` print them;
* ``channel_units=`` (``--channel NAME=COLUMN:UNIT``) converts g, m/s^2 and mm/s^2 to m/s^2 on read,
  bit for bit as ``x * 9.80665`` and ``x / 1000``;
* scoring a file without the model's channels is one error that names each channel, what it
  measures, the file's columns and the exact option that maps them.

The models are trained on small synthetic feature tables whose columns are named as the feature
stage names a recording's (``ring2.tan0.rms``); the recordings are tiny CSV files written here.
"""
from __future__ import annotations

import json
from fractions import Fraction

import numpy as np
import pandas as pd
import pytest

from planetvib.cli.main import ACCELERATION_UNIT_NAMES, _channel_map, main
from planetvib.data import read_npy_recording, read_recording
from planetvib.data._base import ACCELERATION_UNITS, STANDARD_GRAVITY, Selection, build_recording, make_options
from planetvib.detect import MissingSensorsError, TrainedModel, card_path, train
from planetvib.detect._model import card_sensors
from planetvib.detect._sensors import describe_channel, describe_encoder, missing_features_error, sensor_text
from planetvib.errors import ConfigError

# few runs per class in these small tables: the splitter's reduction warning is expected
pytestmark = pytest.mark.filterwarnings("ignore:n_splits=5 reduced")

RATE = 2560.0
#: what the feature stage computes from a CSV without kinematics (no mesh or TSA families)
FEATURES = ("rms", "kurtosis", "env.mean")
#: the extraction options score uses again (a window of 1 s, whatever the speed)
EXTRACTION = {"window_revs": 4.0, "sidebands": 3, "window_s": 1.0}
TAN0 = {"name": "ring2.tan0", "quantity": "tangential acceleration", "unit": "m/s^2", "place": "ring 2 rim at 0 deg"}


def feature_table(columns, *, runs=3, windows=4, seed=0) -> pd.DataFrame:
    """Four severity classes x ``runs`` runs x ``windows`` windows; the first column carries the class."""
    rng = np.random.default_rng(seed)
    rows = []
    for c, cls in enumerate(("none", "mild", "moderate", "severe")):
        for k in range(runs):
            for w in range(windows):
                row = {"file": f"/rec/{cls}{k}.mcap", "window": w, "scenario_hash": f"{cls}{k}", "severity": cls,
                       "speed_rad_s": 121.0}
                row.update({n: rng.normal() + (2.0 * c if i == 0 else 0.0) for i, n in enumerate(columns)})
                rows.append(row)
    return pd.DataFrame(rows)


def saved_model(folder, columns):
    tm = train(feature_table(columns), model="logreg")
    tm.card["extraction"] = dict(EXTRACTION)
    path = folder / "model.skops"
    tm.save(path)
    return path


@pytest.fixture(scope="session")
def tan0_model(tmp_path_factory):
    """A model of ring2.tan0's features only."""
    return saved_model(tmp_path_factory.mktemp("tan0"), [f"ring2.tan0.{f}" for f in FEATURES])


@pytest.fixture(scope="session")
def mixed_model(tmp_path_factory):
    """A model of two positioned accelerometers, the rigid-body alpha_z and a sun encoder."""
    names = ([f"ring2.tan0.{f}" for f in FEATURES] + ["ring2.rad90.rms", "ring2.alpha_z.rms", "enc.sun.ias.rms"])
    return saved_model(tmp_path_factory.mktemp("mixed"), names)


@pytest.fixture(scope="session")
def rig_csv(tmp_path_factory):
    """3 s at 2560 Hz of two columns a1, a2, the values printed exactly (repr)."""
    path = tmp_path_factory.mktemp("rig") / "rig.csv"
    x = np.random.default_rng(1).standard_normal((int(3 * RATE), 2))
    pd.DataFrame(x, columns=["a1", "a2"]).to_csv(path, index=False, float_format="%.17g")
    return path


def one_error_line(capsys, code):
    out, err = capsys.readouterr()
    assert code == 2 and out == "", (code, out, err)
    assert "Traceback" not in err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    return lines[0]


# ----------------------------------------------------------------- what a channel is
@pytest.mark.parametrize("name, quantity, unit, place", [
    ("ring2.tan0", "tangential acceleration", "m/s^2", "ring 2 rim at 0 deg"),
    ("ring2.rad225", "radial acceleration", "m/s^2", "ring 2 rim at 225 deg"),
    ("ring2.alpha_z", "angular acceleration", "rad/s^2", "ring 2 (rigid body)"),
    ("ring2.ax", "acceleration along fixed X", "m/s^2", "ring 2 centre"),
    ("ring2.ay", "acceleration along fixed Y", "m/s^2", "ring 2 centre"),
    ("imu.az", "acceleration along the IMU's z axis", "m/s^2", "the IMU (its own frame)"),
    ("a1", "unknown", "as recorded", "unknown"),
    ("ring2.tan360", "unknown", "as recorded", "unknown"),        # not an angle of the fixed frame
    ("ring2.tan045", "unknown", "as recorded", "unknown"),        # the simulator writes tan45
])
def test_a_channel_is_described_by_its_name(name, quantity, unit, place):
    assert describe_channel(name) == {"name": name, "quantity": quantity, "unit": unit, "place": place}


def test_descriptions_in_words():
    assert sensor_text(describe_channel("ring2.tan0")) == "tangential acceleration, m/s^2, ring 2 rim at 0 deg"
    assert sensor_text(describe_channel("a1")) == "quantity unknown, unit as recorded"
    assert describe_encoder("sun") == {"name": "sun", "quantity": "edge times of an incremental encoder",
                                       "unit": "s", "place": "on member sun"}


# ----------------------------------------------------------------- unit conversion
VALUES = np.array([1.0, -0.5, 0.1, 1 / 3, 2.0 ** -1074, 1e300, 123.456789012345678, -7.25e-9, 0.0])


def written(tmp_path, values):
    path = tmp_path / "acc.csv"
    pd.DataFrame({"a1": values, "a2": values[::-1]}).to_csv(path, index=False, float_format="%.17g")
    return path


def test_g_is_converted_exactly(tmp_path):
    path = written(tmp_path, VALUES)
    plain = read_recording(path, sample_rate=RATE)
    assert plain.units == ["unknown", "unknown"]
    assert plain.channel("a1").tobytes() == VALUES.tobytes()          # the file holds the values exactly
    rec = read_recording(path, sample_rate=RATE, channels={"ring2.tan0": "a1", "ring2.rad0": "a2"},
                         channel_units={"ring2.tan0": "g"})
    assert rec.channels == ["ring2.tan0", "ring2.rad0"] and rec.units == ["m/s^2", "unknown"]
    assert STANDARD_GRAVITY == 9.80665
    assert rec.channel("ring2.tan0").tobytes() == (VALUES * 9.80665).tobytes()      # bit for bit, float64
    assert rec.channel("ring2.rad0").tobytes() == VALUES[::-1].tobytes()            # no unit: as recorded


def test_mm_per_s2_is_converted_exactly_and_m_per_s2_is_left_alone(tmp_path):
    path = written(tmp_path, VALUES)
    rec = read_recording(path, sample_rate=RATE, channel_units={"a1": "mm/s^2", "a2": "m/s^2"})
    assert rec.units == ["m/s^2", "m/s^2"]
    got = rec.channel("a1")
    assert got.tobytes() == (VALUES / 1000.0).tobytes()
    # the correctly rounded quotient of each exact value, which x * 0.001 is not for every x (-7.25e-9 here)
    assert [float(Fraction(float(x)) / 1000) for x in VALUES] == got.tolist()
    assert (VALUES * 0.001 != got).any()
    assert rec.channel("a2").tobytes() == VALUES[::-1].tobytes()


def test_every_reader_takes_the_units(tmp_path):
    path = tmp_path / "acc.npy"
    np.save(path, np.column_stack([VALUES, VALUES]))
    rec = read_npy_recording(path, sample_rate=RATE, columns=["a1", "a2"], channel_units={"a2": "g"})
    assert rec.units == ["unknown", "m/s^2"] and rec.channel("a2").tobytes() == (VALUES * 9.80665).tobytes()


def test_an_unknown_unit_is_one_clear_error(tmp_path):
    path = written(tmp_path, VALUES)
    with pytest.raises(ConfigError) as exc:
        read_recording(path, sample_rate=RATE, channels={"ring2.tan0": "a1"}, channel_units={"ring2.tan0": "gee"})
    err = exc.value
    assert err.field == "channel_units['ring2.tan0']" and err.value == "gee"
    assert "one of g, m/s^2, mm/s^2 (converted to m/s^2)" in err.expected


@pytest.mark.parametrize("kwargs, field, expected", [
    ({"channel_units": {"nosuch": "g"}}, "['nosuch']", "one of the channels of"),
    ({"channels": {"ring2.tan0": "a1"}, "channel_units": {"a2": "g"}}, "['a2']", "that channels= reads"),
    ({"channel_units": {"tacho": "g"}}, "['tacho']", "the tachometer is a pulse train"),
])
def test_a_unit_for_no_signal_channel_is_refused(tmp_path, kwargs, field, expected):
    with pytest.raises(ConfigError, match=expected) as exc:
        read_recording(written(tmp_path, VALUES), sample_rate=RATE, **kwargs)
    assert exc.value.field.endswith(field)


def test_a_unit_the_file_declares_is_not_converted_again(tmp_path):
    """A ROS 2 Imu declares rad/s and m/s^2: a unit may repeat it, not contradict it."""
    kw = {"source_format": "ros2_imu_mcap", "columns": [VALUES, VALUES], "units": ["m/s^2", "rad/s"],
          "selection": Selection(channels=[("imu.ax", 0), ("imu.wz", 1)]), "sample_rate": RATE}
    rec = build_recording(tmp_path / "x.mcap", options=make_options(channel_units={"imu.ax": "m/s^2"}), **kw)
    assert rec.units == ["m/s^2", "rad/s"] and rec.channel("imu.ax").tobytes() == VALUES.tobytes()
    with pytest.raises(ConfigError, match=r"expected 'rad/s', the unit .* records for it"):
        build_recording(tmp_path / "x.mcap", options=make_options(channel_units={"imu.wz": "g"}), **kw)


# ----------------------------------------------------------------- the command line's --channel
def test_channel_flag_takes_an_optional_unit():
    assert ACCELERATION_UNIT_NAMES == tuple(ACCELERATION_UNITS)       # the parser's list is the readers'
    assert _channel_map(["ring2.tan0=a1:g", " ring2.ax = a2 ", "ring2.rad90=2:mm/s^2"]) == (
        {"ring2.tan0": "a1", "ring2.ax": "a2", "ring2.rad90": "2"}, {"ring2.tan0": "g", "ring2.rad90": "mm/s^2"})
    assert _channel_map(["x=Acc:X:m/s^2"]) == ({"x": "Acc:X"}, {"x": "m/s^2"})     # the unit after the last ':'
    for bad in ("ring2.tan0", "ring2.tan0=", "ring2.tan0=a1:", "=a1"):
        with pytest.raises(ConfigError, match="NAME=COLUMN or NAME=COLUMN:UNIT"):
            _channel_map([bad])
    with pytest.raises(ConfigError, match="given twice"):
        _channel_map(["a=a1", "a=a2"])


@pytest.mark.parametrize("command", ["score", "features"])
def test_cli_unknown_unit_is_one_line_and_exit_2(capsys, tmp_path, rig_csv, tan0_model, command):
    argv = ([command, str(rig_csv), "--sample-rate", "2560", "--channel", "ring2.tan0=a1:gee"]
            + (["--model", str(tan0_model)] if command == "score" else ["-o", str(tmp_path / "f.parquet")]))
    line = one_error_line(capsys, main(argv))
    assert line == (f"planetvib {command}: error: --channel ring2.tan0=a1:gee: got 'gee', expected a unit of "
                    "acceleration: one of g, m/s^2, mm/s^2 (converted to m/s^2) (the unit follows the last ':' of "
                    "NAME=COLUMN:UNIT; name a column whose name holds ':' by its 0-based position)")


# ----------------------------------------------------------------- a file without the model's channels
def test_missing_channel_error_names_it_its_quantity_and_the_files_channels():
    table = pd.DataFrame({"file": ["rig.csv"], **{f"a{i}.rms": [0.0] for i in range(1, 5)}})
    err = missing_features_error(["ring2.tan0.rms", "ring2.alpha_z.rms"], table)
    assert isinstance(err, MissingSensorsError)
    msg = str(err)
    assert ("the model needs the accelerometer channels ring2.tan0 [tangential acceleration, m/s^2, ring 2 rim at "
            "0 deg], ring2.alpha_z [angular acceleration, rad/s^2, ring 2 (rigid body)]") in msg
    assert "the file has the channels a1, a2, a3, a4 but not ring2.tan0, ring2.alpha_z" in msg
    # the API's spelling: a unit for the linear acceleration only
    assert 'channels={"ring2.tan0": COLUMN, "ring2.alpha_z": COLUMN} and channel_units={"ring2.tan0": UNIT}' in msg
    assert "COLUMN one of the file's columns a1, a2, a3, a4; UNIT one of g, m/s^2, mm/s^2" in msg
    assert "--channel" not in msg


def test_cli_score_without_the_channel_names_the_mapping(capsys, rig_csv, tan0_model):
    line = one_error_line(capsys, main(["score", str(rig_csv), "--model", str(tan0_model), "--sample-rate", "2560"]))
    assert line == (
        "planetvib score: error: the feature table lacks 3 of the model's 3 features: the model needs the "
        "accelerometer channel ring2.tan0 [tangential acceleration, m/s^2, ring 2 rim at 0 deg] (features "
        "ring2.tan0.*); the file has the channels a1, a2 but not ring2.tan0: map it with "
        "--channel ring2.tan0=COLUMN:UNIT (COLUMN one of the file's columns a1, a2; UNIT one of g, m/s^2, mm/s^2, "
        "converted to m/s^2; a column without a unit is read as recorded) to name the vibration columns of a CSV, "
        "WAV, MATLAB or NPY file")


def test_cli_score_with_the_mapping_scores(capsys, rig_csv, tan0_model):
    code = main(["score", str(rig_csv), "--model", str(tan0_model), "--sample-rate", "2560",
                 "--channel", "ring2.tan0=a1:g", "--json"])
    out, err = capsys.readouterr()
    assert code == 0, err
    (result,) = json.loads(out)
    assert result["file"] == str(rig_csv) and result["n_windows"] == 3


def test_cli_score_with_part_of_the_mapping_lists_all_the_files_columns(capsys, rig_csv, mixed_model):
    """--channel read a1 only: the file's other columns come from reading it again, unmapped."""
    line = one_error_line(capsys, main(["score", str(rig_csv), "--model", str(mixed_model), "--sample-rate", "2560",
                                        "--channel", "ring2.tan0=a1:g"]))
    assert "the file has the channels ring2.tan0 but not ring2.rad90, ring2.alpha_z" in line
    assert ("map them with --channel ring2.rad90=COLUMN:UNIT --channel ring2.alpha_z=COLUMN (COLUMN one of the "
            "file's columns a1, a2;") in line
    assert "--channel NAME=COLUMN reads only the columns it names: name ring2.tan0 with it too" in line
    assert "the model needs the encoder sun (edge times of an incremental encoder on that member" in line
    assert "--encoder NAME=COLUMN --encoder-lines N" in line


# ----------------------------------------------------------------- the card
def test_the_card_lists_channels_and_encoders_with_quantity_unit_place(mixed_model):
    card = json.loads(card_path(mixed_model).read_text())
    needs = card["sensor_needs"]
    assert needs["accel"]["described"] == [
        TAN0,
        {"name": "ring2.rad90", "quantity": "radial acceleration", "unit": "m/s^2", "place": "ring 2 rim at 90 deg"},
        {"name": "ring2.alpha_z", "quantity": "angular acceleration", "unit": "rad/s^2",
         "place": "ring 2 (rigid body)"}]
    assert needs["encoders"]["described"] == [describe_encoder("sun")]


def test_train_and_inspect_print_what_the_model_needs(capsys, tmp_path, mixed_model):
    table = tmp_path / "t.parquet"
    feature_table(["ring2.tan0.rms", "enc.sun.ias.rms"]).to_parquet(table)
    assert main(["train", str(table), "--model", "logreg", "-o", str(tmp_path / "m.skops"), "--quiet"]) == 0
    out = capsys.readouterr().out
    assert "    channel ring2.tan0: tangential acceleration, m/s^2, ring 2 rim at 0 deg\n" in out
    assert "    encoder sun: edge times of an incremental encoder, s, on member sun\n" in out
    assert main(["inspect", str(mixed_model)]) == 0
    out = capsys.readouterr().out
    assert "    channel ring2.rad90: radial acceleration, m/s^2, ring 2 rim at 90 deg\n" in out
    assert "    channel ring2.alpha_z: angular acceleration, rad/s^2, ring 2 (rigid body)\n" in out
    assert main(["inspect", str(mixed_model), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["sensor_needs"]["accel"]["described"][0] == TAN0


@pytest.mark.parametrize("strip", ["described", "sensor_needs"])
def test_an_older_card_is_read_and_described(capsys, tmp_path, tan0_model, strip):
    """Cards from before the descriptions (and from before sensor_needs) still load and describe."""
    model = tmp_path / "old.skops"
    model.write_bytes(tan0_model.read_bytes())
    card = json.loads(card_path(tan0_model).read_text())
    if strip == "described":
        del card["sensor_needs"]["accel"]["described"]
    else:
        del card["sensor_needs"]
    card["model_file"] = model.name
    card_path(model).write_text(json.dumps(card))
    assert card_sensors(card)["accel"]["described"] == [TAN0]
    tm = TrainedModel.from_file(model)
    assert tm.card["sensor_needs"]["accel"]["described"] == [TAN0]
    assert json.loads(card_path(model).read_text()) == card                  # the file is left as it was
    assert main(["inspect", str(model)]) == 0
    assert "channel ring2.tan0: tangential acceleration, m/s^2, ring 2 rim at 0 deg" in capsys.readouterr().out


@pytest.fixture(scope="session")
def order_model(tmp_path_factory):
    """A model of ring2.tan0 that leans on its mesh line and a sideband (order-domain features)."""
    names = [f"ring2.tan0.{f}" for f in FEATURES] + ["ring2.tan0.mesh1", "ring2.tan0.mesh1.sb-1p"]
    return saved_model(tmp_path_factory.mktemp("order"), names)


def test_cli_score_without_kinematics_names_the_order_features_and_the_flags(capsys, rig_csv, order_model):
    """The channel is mapped, but a CSV has no tachometer and no speed label: the mesh line cannot be found."""
    line = one_error_line(capsys, main(["score", str(rig_csv), "--model", str(order_model), "--sample-rate", "2560",
                                        "--channel", "ring2.tan0=a1:g"]))
    assert "2 of them are order-domain features (ring2.tan0.mesh1, ring2.tan0.mesh1.sb-1p" in line
    assert "give --preset PRESET --speed RAD_S (or --mesh-hz, --carrier-hz and --planet-hz)" in line
    assert "kinematics=" not in line


def test_cli_score_with_kinematics_scores(capsys, rig_csv, order_model):
    code = main(["score", str(rig_csv), "--model", str(order_model), "--sample-rate", "2560",
                 "--channel", "ring2.tan0=a1:g", "--preset", "paper_compound", "--speed", "121", "--json"])
    out, err = capsys.readouterr()
    assert code == 0, err
    (result,) = json.loads(out)
    assert result["speed_rad_s"] == 121.0
