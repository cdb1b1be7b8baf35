"""Tests of detection by sensor set (issue 14, item 6): ``train(sensors=...)``,
the side-by-side ``sensor_sets`` of ``evaluate``, and the error of a model
whose sensors a file lacks (in the library and on the command line).

The feature tables are built here (no simulation): runs x windows of four
severity classes over dataset seeds, speeds and SNRs.  The accelerometer
columns carry only part of the class signal (severe-or-moderate against
the rest), the encoder columns another part (mild-or-severe against the
rest, and severe alone), so that on held-out seeds

* accelerometers alone tell two pairs of classes apart: balanced accuracy ~0.5;
* encoders alone confuse none with moderate only: ~0.75;
* both separate every class: ~1.

Every figure below is checked against that construction.
"""
from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from planetvib.cli.main import cli_message, main
from planetvib.detect import (
    SENSOR_SETS,
    MissingSensorsError,
    evaluate,
    report_markdown,
    select_sensors,
    sensor_needs,
    sensor_of,
    train,
)
from planetvib.detect._evaluate import _seed_split
from planetvib.detect._sensors import accel_channel, encoder_names
from planetvib.detect._table import prepare
from planetvib.errors import ConfigError, ModelError

# few runs per class: the splitter's reduction warning is expected
pytestmark = pytest.mark.filterwarnings("ignore:n_splits=5 reduced")

LEVELS = {"none": 0.0, "mild": 20.0, "moderate": 50.0, "severe": 75.0}
ACCEL = ["ring2.ax.rms", "ring2.alpha_z.mesh1.sb+1p", "ring2.ay.env.mean"]
ENCODERS = ["enc.ring1.ias.rms", "enc.sun.ias.c1", "te.ring1-sun.p"]


def make_sensor_table(*, seeds=(1, 2, 3), speeds=(121.0, 378.0), snrs=(10.0, 30.0), windows=4, sep=4.0,
                      seed=0, accel=ACCEL, encoders=ENCODERS) -> pd.DataFrame:
    """One run per class, dataset seed, speed and SNR; ``windows`` windows each.

    Class index c (none 0 .. severe 3): ``accel[0]`` is ``sep * (c >= 2)``,
    ``encoders[0]`` is ``sep * (c odd)``, ``encoders[2]`` is ``sep * (c == 3)``,
    each plus unit normal noise; the other columns are noise only.
    """
    rng = np.random.default_rng(seed)
    rows = []
    r = 0
    for ds in seeds:
        for speed in speeds:
            for snr in snrs:
                for c, cls in enumerate(LEVELS):
                    r += 1
                    h = f"run{r:04d}"
                    for w in range(windows):
                        n = rng.normal(0.0, 1.0, 6)
                        row = {"file": f"/data/{h}.mcap", "window": w, "t_start_s": 0.5 * w,
                               "eccentricity_um": LEVELS[cls], "severity": cls, "speed_rad_s": speed,
                               "speed_nominal_rad_s": speed, "snr_db": snr, "snr_nominal_db": snr,
                               "dataset_seed": ds, "scenario_hash": h}
                        signal = [sep * (c >= 2), 0.0, 0.0, sep * (c % 2), 0.0, sep * (c == 3)]
                        for name, s, x in zip(list(accel) + list(encoders), signal, n):
                            row[name] = s + x
                        rows.append(row)
    return pd.DataFrame(rows)


def strict_json(text):
    def bad(token):
        raise ValueError(f"not JSON: {token}")
    return json.loads(text, parse_constant=bad)


@pytest.fixture(scope="module")
def table():
    return make_sensor_table()


@pytest.fixture(scope="module")
def report(table):
    return evaluate(table, model="logreg")


# ------------------------------------------------------------------ the sets
def test_sensor_of_and_select_sensors():
    names = ACCEL[:2] + ENCODERS + ACCEL[2:]
    assert [sensor_of(n) for n in names] == ["accel", "accel", "encoders", "encoders", "encoders", "accel"]
    assert select_sensors(names, "accel") == ACCEL
    assert select_sensors(names, "encoders") == ENCODERS
    assert select_sensors(names, "all") == names
    assert select_sensors(ACCEL, "encoders") == []
    assert SENSOR_SETS == ("accel", "encoders", "all")
    with pytest.raises(ConfigError, match=r"sensors: got 'both', expected one of 'accel', 'encoders', 'all'"):
        select_sensors(names, "both")


def test_what_a_model_needs_per_sensor():
    assert accel_channel("ring2.alpha_z.mesh1.sb+1p") == "ring2.alpha_z"
    assert accel_channel("ring2.ax.env.mean") == "ring2.ax"
    assert accel_channel("a1.band_0_250hz") == "a1"
    assert encoder_names("enc.ring1.ias.p2-1c") == ("ring1",)
    assert encoder_names("te.ring1-sun.p-1c") == ("ring1", "sun")
    needs = sensor_needs(ACCEL + ENCODERS)
    # "described" (quantity, unit, place of each): tests/test_channel_mapping.py
    assert [d["name"] for d in needs["accel"].pop("described")] == ["ring2.ax", "ring2.alpha_z", "ring2.ay"]
    assert [d["name"] for d in needs["encoders"].pop("described")] == ["ring1", "sun"]
    assert needs["accel"] == {"channels": ["ring2.ax", "ring2.alpha_z", "ring2.ay"],
                              "families": ["ring2.ax.*", "ring2.alpha_z.*", "ring2.ay.*"], "n_features": 3}
    assert needs["encoders"] == {"encoders": ["ring1", "sun"],
                                 "families": ["enc.ring1.*", "enc.sun.*", "te.ring1-sun.*"], "n_features": 3}
    assert list(sensor_needs(ENCODERS)) == ["encoders"]


# ----------------------------------------------------------------- training
@pytest.mark.parametrize("sensors, expected", [("accel", ACCEL), ("encoders", ENCODERS),
                                               ("all", ACCEL + ENCODERS)])
def test_train_uses_only_the_sets_columns(table, sensors, expected):
    tm = train(table, model="logreg", sensors=sensors)
    assert tm.feature_names == expected
    assert tm.card["feature_names"] == expected
    assert tm.classifier.n_features_in_ == len(expected)
    assert tm.regressor.n_features_in_ == len(expected)
    assert list(tm.card["domain"]["features"]) == expected
    assert tm.card["sensors"] == sensors
    assert tm.card["sensor_needs"] == sensor_needs(expected)
    # the model scores a table of the set's columns alone
    tm.predict(table[expected])


def test_train_default_is_every_feature(table):
    tm = train(table, model="logreg")
    assert tm.card["sensors"] == "all" and tm.feature_names == ACCEL + ENCODERS
    assert set(tm.card["sensor_needs"]) == {"accel", "encoders"}


def test_train_a_set_the_table_lacks_is_one_clear_error(table):
    accel_only = table.drop(columns=ENCODERS)
    with pytest.raises(ConfigError, match=r"^sensors: got 'encoders', expected a sensor set the feature table "
                                          r"has features of: 'accel', 'all' \(.*accelerometers: ring2\.ax\.\*"):
        train(accel_only, model="logreg", sensors="encoders")
    with pytest.raises(ConfigError, match=r"sensors: got 'accel'.* 'encoders', 'all'"):
        train(table.drop(columns=ACCEL), model="logreg", sensors="accel")
    with pytest.raises(ConfigError, match=r"sensors: got 'vibration'"):
        train(table, sensors="vibration")


# --------------------------------------------------------------- evaluation
def test_evaluate_sets_the_three_sensor_sets_side_by_side(report):
    sets = report["sensor_sets"]
    assert list(sets) == ["accel", "encoders", "all"]
    assert [sets[s]["n_features"] for s in sets] == [3, 3, 6]
    acc, enc, both = (sets[s]["balanced_accuracy"] for s in ("accel", "encoders", "all"))
    # the construction: ~0.5, ~0.75, ~1
    assert acc < 0.65 and 0.65 < enc < 0.85 and both > 0.95
    assert acc + 0.1 < enc < both - 0.1
    files = [sets[s]["file_balanced_accuracy"] for s in ("accel", "encoders", "all")]
    assert files[0] < files[2] and files[1] < files[2] and files[2] == pytest.approx(1.0)
    # the regressor: only both sets together tell every level apart
    assert sets["all"]["mae_um"] < 5.0 < min(sets["accel"]["mae_um"], sets["encoders"]["mae_um"])
    for s in sets.values():
        assert s["splitter"].startswith("GroupKFold(n_splits=3) over dataset_seed")
        conds = [(e["speed_rad_s"], e["snr_db"]) for e in s["by_condition"]]
        assert conds == [(121.0, "10"), (121.0, "30"), (378.0, "10"), (378.0, "30")]
        assert sum(e["n_rows"] for e in s["by_condition"]) == report["n_rows"]
        assert all(e["n_files"] == 12 for e in s["by_condition"])
    # the set of the main figures is the held-out-seed report itself
    assert sets["all"]["balanced_accuracy"] == report["held_out_seeds"]["balanced_accuracy"]
    assert sets["all"]["by_condition"] == report["held_out_seeds"]["by_condition"]
    assert report["sensors"] == "all" and report["n_features"] == 6
    strict_json(json.dumps(report, allow_nan=False))


def test_held_out_seed_folds_never_share_a_seed_or_a_run(table, report):
    p = prepare(table, target="severity", group=None, bins=None)
    split = _seed_split(p)
    seeds = table["dataset_seed"].to_numpy()
    runs = table["scenario_hash"].to_numpy()
    tested = []
    for tr, te in split.folds:
        assert not set(seeds[tr]) & set(seeds[te])
        assert not set(runs[tr]) & set(runs[te])
        tested += list(te)
    assert sorted(tested) == list(range(len(table)))        # every row tested once
    for s in report["sensor_sets"].values():
        test_seeds = [tuple(f["test_seeds"]) for f in s["folds"]]
        assert sorted(v for t in test_seeds for v in t) == [1, 2, 3]
        assert test_seeds == [tuple(f["test_seeds"]) for f in report["held_out_seeds"]["folds"]]


def test_report_md_has_the_side_by_side_table(report):
    md = report_markdown(report)
    assert "## By sensor set (held-out dataset seeds)" in md
    lines = md.split("## By sensor set")[1].splitlines()
    head = next(ln for ln in lines if ln.startswith("| speed"))
    assert head == ("| speed (rad/s) | SNR (dB) | files | accelerometers (accel) | shaft encoders (encoders) "
                    "| both (all) |")
    rows = [ln for ln in lines if ln.startswith("| 121 ") or ln.startswith("| 378 ")]
    assert len(rows) == 4 and all(ln.count("|") == 7 for ln in rows)
    s = report["sensor_sets"]
    pooled = next(ln for ln in lines if ln.startswith("| all conditions"))
    for name in ("accel", "encoders", "all"):
        assert f"**{s[name]['balanced_accuracy']:.3f}** / {s[name]['file_balanced_accuracy']:.3f}" in pooled
    mae = next(ln for ln in lines if ln.startswith("| MAE"))
    assert f"{s['all']['mae_um']:.2f}" in mae
    assert "- sensors: all (6 features)" in md


def test_evaluate_main_figures_on_one_set(table, report):
    rep = evaluate(table, model="logreg", sensors="encoders")
    assert rep["sensors"] == "encoders" and rep["n_features"] == 3
    # the side-by-side comparison is there whatever the main set, and the same
    assert list(rep["sensor_sets"]) == list(SENSOR_SETS)
    for name in SENSOR_SETS:
        assert rep["sensor_sets"][name]["balanced_accuracy"] == report["sensor_sets"][name]["balanced_accuracy"]
    assert rep["held_out_seeds"]["balanced_accuracy"] == rep["sensor_sets"]["encoders"]["balanced_accuracy"]
    assert rep["balanced_accuracy"] < report["balanced_accuracy"] - 0.1


def test_sensor_sets_need_both_kinds_and_seeds(table):
    rep = evaluate(table.drop(columns=ENCODERS), model="logreg")
    assert rep["sensor_sets"] is None
    assert any("sensor_sets: none, the table has features of the accelerometers only" in n for n in rep["notes"])
    assert "By sensor set" not in report_markdown(rep)
    rep = evaluate(table.drop(columns=["dataset_seed"]), model="logreg")
    assert rep["sensor_sets"] is None and rep["held_out_seeds"] is None
    assert any("fewer than two values of dataset_seed" in n for n in rep["notes"])
    rep = evaluate(table, model="logreg", sensor_sets=())
    assert rep["sensor_sets"] is None
    with pytest.raises(ConfigError, match=r"sensor_sets: got \['accel', 'both'\]"):
        evaluate(table, model="logreg", sensor_sets=["accel", "both"])
    with pytest.raises(ConfigError, match=r"sensors: got 'encoders'"):
        evaluate(table.drop(columns=ENCODERS), model="logreg", sensors="encoders")


def test_sensor_sets_of_a_trained_models_configuration(table):
    tm = train(table, model="logreg", sensors="accel", feature_select=2)
    rep = evaluate(table, model=tm, sensor_sets=("encoders", "all"))
    assert rep["n_features"] == 3 and rep["sensors"] == "all"       # the model's own features
    assert list(rep["sensor_sets"]) == ["encoders", "all"]
    # its pipeline (select 2 best) refitted on the 6 columns of both
    assert rep["sensor_sets"]["all"]["n_features"] == 6
    assert rep["sensor_sets"]["all"]["balanced_accuracy"] > rep["held_out_seeds"]["balanced_accuracy"]
    with pytest.raises(ConfigError, match=r"sensors: got 'encoders', expected a sensor set the model has "
                                          r"features of: 'accel', 'all'"):
        evaluate(table, model=tm, sensors="encoders")


# ------------------------------------------------------------------ scoring
@pytest.fixture(scope="module")
def both_model(table):
    return train(table, model="logreg")


def test_score_without_the_encoders_names_them_and_the_mapping(table, both_model):
    with pytest.raises(MissingSensorsError) as exc:
        both_model.score_table(table.drop(columns=ENCODERS))
    err = exc.value
    assert isinstance(err, ModelError)
    msg = str(err)
    assert msg.startswith("the feature table lacks 3 of the model's 6 features: the model needs the encoders "
                          "ring1, sun (edge times of an incremental encoder on each of those members; features "
                          "enc.ring1.*, enc.sun.*, te.ring1-sun.*); the files have none")
    assert "encoders={NAME: COLUMN} and encoder_lines=N for the edge-time columns (s) of a CSV file" in msg
    assert "joints={JOINT: MEMBER} for the joint angles of a ROS 2 JointState bag" in msg
    assert "accelerometer" not in msg
    cli = cli_message(err, "score")
    assert "--encoder NAME=COLUMN --encoder-lines N for the edge-time columns" in cli
    assert "--joint JOINT=MEMBER for the joint angles" in cli
    assert "encoder_lines" not in cli and "joints=" not in cli


def test_score_with_one_encoder_says_which_is_missing(table, both_model):
    one = table[table["file"] == table["file"].iloc[0]].drop(columns=["enc.ring1.ias.rms", "te.ring1-sun.p"])
    with pytest.raises(MissingSensorsError, match=r"the model needs the encoders ring1, sun .*; the file has sun "
                                                  r"but not ring1: map it with encoders="):
        both_model.predict(one)


def test_score_without_the_accelerometers_names_the_channels(table, both_model):
    with pytest.raises(MissingSensorsError, match=r"the model needs the accelerometer channels ring2\.ax \[.*\], "
                                                  r"ring2\.alpha_z \[.*\], ring2\.ay \[.*\] \(features "
                                                  r"ring2\.ax\.\*.*\); the files have none: map them with "
                                                  r"channels=\{\"ring2\.ax\": COLUMN, "):
        both_model.predict(table.drop(columns=ACCEL))


def test_score_with_the_sensors_but_other_features_says_so(table, both_model):
    """Every channel is there, with other features (other extraction options): no sensor to map."""
    other = table.rename(columns={"ring2.ay.env.mean": "ring2.ay.env.std"})
    with pytest.raises(MissingSensorsError, match=r"lacks 1 of the model's 6 features: ring2\.ay\.env\.mean; "
                                                  r"extract features with the options used for training$"):
        both_model.predict(other)


def test_cli_score_of_a_file_without_the_encoders_is_one_line(tmp_path, capsys):
    """A CSV recording with two vibration columns, scored by a model that also needs encoders."""
    rec = tmp_path / "rig.csv"
    pd.DataFrame(np.random.default_rng(0).standard_normal((3 * 2560, 2)), columns=["a1", "a2"]).to_csv(
        rec, index=False)
    df = make_sensor_table(seeds=(1, 2), speeds=(121.0,), snrs=(20.0,), windows=3,
                           accel=["a1.rms", "a2.kurtosis", "a1.env.mean"])
    tm = train(df, model="logreg")
    tm.card["extraction"] = {"window_revs": 4.0, "sidebands": 3, "window_s": 1.0}
    model = tmp_path / "model.skops"
    tm.save(model)
    code = main(["score", str(rec), "--model", str(model), "--sample-rate", "2560"])
    out, err = capsys.readouterr()
    assert code == 2 and out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err
    assert lines[0].startswith("planetvib score: error: the feature table lacks 3 of the model's 6 features: "
                               "the model needs the encoders ring1, sun")
    assert "the file has none" in lines[0]
    assert "--encoder NAME=COLUMN --encoder-lines N" in lines[0] and "--joint JOINT=MEMBER" in lines[0]


# ----------------------------------------------------------------- the CLI
def test_cli_reader_flags_become_read_options():
    from planetvib.cli.main import _read_options, build_parser
    args = build_parser().parse_args(["features", "x.csv", "-o", "f.parquet", "--encoder", "ring1=t_in",
                                      "--encoder", " sun = t_out ", "--encoder-lines", "2048",
                                      "--joint", "input_shaft=ring1"])
    opts = _read_options(args)
    assert opts["encoders"] == {"ring1": "t_in", "sun": "t_out"}
    assert opts["encoder_lines"] == 2048 and opts["joints"] == {"input_shaft": "ring1"}
    from planetvib.data._base import make_options
    make_options(**opts)                        # what the readers take
    args = build_parser().parse_args(["score", "x.mcap", "--model", "m.skops", "--joint", "a=sun"])
    opts = _read_options(args)
    assert opts == {"joints": {"a": "sun"}}     # no count: the virtual encoders' default
    # simulate's --encoders / --encoder-lines say what to simulate, and stay its own
    args = build_parser().parse_args(["simulate", "-o", "r.mcap", "--encoders", "sun", "--encoder-lines", "64"])
    assert args.encoders == ("sun",) and args.encoder_lines == 64


@pytest.mark.parametrize("argv, expected", [
    (["features", "--help"], ["--encoder NAME=COLUMN", "--encoder-lines N", "--joint JOINT=MEMBER", "JointState"]),
    (["score", "--help"], ["--encoder NAME=COLUMN", "--joint JOINT=MEMBER", "sensor_needs"]),
    (["train", "--help"], ["--sensors {accel,encoders,all}", "enc.*, te.*"]),
    (["evaluate", "--help"], ["--sensors {accel,encoders,all}", "side by side"]),
])
def test_help_explains_the_sensor_flags(capsys, argv, expected):
    with pytest.raises(SystemExit) as exc:
        main(argv)
    out = " ".join(capsys.readouterr().out.split())
    assert exc.value.code == 0
    for text in expected:
        assert text in out, text


def test_cli_train_and_evaluate_by_sensor_set(tmp_path, capsys, table):
    f = tmp_path / "t.parquet"
    table.to_parquet(f)
    code = main(["train", str(f), "--model", "logreg", "--sensors", "encoders", "-o", str(tmp_path / "m.skops"),
                 "--quiet"])
    out, err = capsys.readouterr()
    assert code == 0, err
    assert "sensors: encoders; needs encoders ring1, sun" in out
    card = json.loads((tmp_path / "m.card.json").read_text())
    assert card["sensors"] == "encoders" and card["feature_names"] == ENCODERS
    code = main(["evaluate", str(f), "--model", "logreg", "--sensors", "accel", "--json", "--quiet"])
    out, err = capsys.readouterr()
    assert code == 0, err
    rep = strict_json(out)
    assert rep["sensors"] == "accel" and rep["n_features"] == 3
    assert list(rep["sensor_sets"]) == ["accel", "encoders", "all"]


def test_cli_train_names_the_shared_speed_feature_among_the_needs(tmp_path, capsys, table):
    # a table from today's feature stage carries input.speed_rad_s, a feature of no sensor kind:
    # the summary line once joined None for it (a TypeError after the model was trained)
    t = table.copy()
    t["input.speed_rad_s"] = t["speed_rad_s"] * (1.0 + 0.001 * np.arange(len(t)) % 3)
    f = tmp_path / "t.parquet"
    t.to_parquet(f)
    code = main(["train", str(f), "--model", "logreg", "-o", str(tmp_path / "m.skops"), "--quiet"])
    out, err = capsys.readouterr()
    assert code == 0, err
    assert "shared input.speed_rad_s" in out and (tmp_path / "m.skops").is_file()
