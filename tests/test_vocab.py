"""The run's vocabulary (planetvib.vocab, issue 17): one set of defaults read
by Scenario, DatasetSpec and the command line; one no-noise convention; the
feature/label column rule, under which a label can never become a feature;
and the scenario's encoder fields (issue 14) with version-1 scenarios read
back as they were made."""
from __future__ import annotations

import doctest
import hashlib
import json
import math

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from planetvib import vocab
from planetvib.cli.main import build_parser
from planetvib.data import DatasetSpec, parse_levels
from planetvib.detect import FEATURE_RULE, feature_columns
from planetvib.detect._table import label_columns, resolve_target
from planetvib.errors import ConfigError
from planetvib.sim import Scenario
from planetvib.sim._scenario import SCENARIO_VERSION


def test_the_examples_run():
    res = doctest.testmod(vocab, optionflags=doctest.ELLIPSIS)
    assert res.attempted > 10 and res.failed == 0


# ================================================================ defaults
def _simulate_args(*extra):
    return build_parser().parse_args(["simulate", "-o", "x.mcap", *extra])


def _generate_args(*extra):
    return build_parser().parse_args(["generate", "-o", "ds", *extra])


def test_scenario_spec_and_command_line_share_their_defaults():
    sc, spec, sim, gen = Scenario(), DatasetSpec(), _simulate_args(), _generate_args()
    # (scenario field, spec field, argparse dest): every default read from the objects
    shared = [("preset", "preset", "preset"), ("duration_s", "duration_s", "duration"),
              ("transient_s", "transient_s", "transient"), ("sample_rate_hz", "sample_rate_hz", "sample_rate"),
              ("encoders", "encoders", "encoders"), ("encoder_lines", "encoder_lines", "encoder_lines"),
              ("encoder_clock_hz", "encoder_clock_hz", "encoder_clock_hz")]
    for sc_field, spec_field, dest in shared:
        values = {getattr(sc, sc_field), getattr(spec, spec_field), getattr(sim, dest), getattr(gen, dest)}
        assert len(values) == 1, (sc_field, values)
    assert sc.speed_rad_s == sim.speed
    assert sc.snr_db == sim.snr_db and vocab.is_noise_free(sc.snr_db)
    assert tuple(parse_levels(gen.eccentricities_um, "eccentricities_um")) == spec.eccentricities_um
    assert tuple(parse_levels(gen.speeds, "speeds_rad_s")) == spec.speeds_rad_s
    assert tuple(gen.snr_db) == spec.snr_db
    # and the one duration is 2 s, what users of the command line always had
    assert sc.duration_s == 2.0


def test_extraction_defaults_are_the_vocabulary_s():
    import inspect

    from planetvib.features import extract_features
    fe = build_parser().parse_args(["features", "x.mcap", "-o", "f.parquet"])
    params = inspect.signature(extract_features).parameters
    assert fe.window_revs == params["window_revs"].default == vocab.DEFAULT_WINDOW_REVS
    assert fe.sidebands == params["sidebands"].default == vocab.DEFAULT_SIDEBANDS


def test_the_help_explains_the_encoder_flags(capsys):
    for command in ("simulate", "generate"):
        with pytest.raises(SystemExit):
            build_parser().parse_args([command, "--help"])
        out = " ".join(capsys.readouterr().out.split())
        for flag in ("--encoders MEMBER,...", "--encoder-lines N", "--encoder-clock-hz HZ"):
            assert flag in out
        assert "input,output,carrier" in out and "'none' for none" in out and "/encoders/<name>" in out


# ================================================================ encoders
def test_encoder_flags_reach_the_scenario_and_the_spec():
    a = _simulate_args("--encoders", "ring1, sun", "--encoder-lines", "256", "--encoder-clock-hz", "1e6")
    assert (a.encoders, a.encoder_lines, a.encoder_clock_hz) == (("ring1", "sun"), 256, 1e6)
    assert _simulate_args("--encoders", "none").encoders == ()
    assert _generate_args("--encoders", "NONE").encoders == ()
    sc = Scenario(encoders=list(a.encoders), encoder_lines=a.encoder_lines, encoder_clock_hz=a.encoder_clock_hz)
    assert sc.encoders == ("ring1", "sun")


@pytest.mark.parametrize("changes, field", [
    (dict(encoders="input"), "encoders"), (dict(encoders=("",)), "encoders"), (dict(encoders=(" sun",)), "encoders"),
    (dict(encoders=("sun,ring1",)), "encoders"), (dict(encoders=("sun", "sun")), "encoders"),
    (dict(encoders=("none",)), "encoders"), (dict(encoders=(3,)), "encoders"), (dict(encoder_lines=0), "encoder_lines"),
    (dict(encoder_lines=True), "encoder_lines"), (dict(encoder_lines=1024.0), "encoder_lines"),
    (dict(encoder_clock_hz=0.0), "encoder_clock_hz"), (dict(encoder_clock_hz=math.inf), "encoder_clock_hz"),
    (dict(encoder_clock_hz=math.nan), "encoder_clock_hz"), (dict(speed_rad_s=-121.0), "speed_rad_s"),
    (dict(snr_db=math.nan), "snr_db"), (dict(snr_db=-math.inf), "snr_db"), (dict(snr_db=None), "snr_db"),
    (dict(duration_s=0.0), "duration_s"), (dict(sample_rate_hz=10.0), "sample_rate_hz"),
])
def test_scenario_errors_name_the_api_field(changes, field):
    with pytest.raises(ConfigError, match=f"^{field}: got ") as info:
        Scenario(**changes)
    assert "--" not in str(info.value)


def test_scenario_json_round_trips_the_encoder_fields():
    sc = Scenario(encoders=("ring1", "carrier"), encoder_lines=360, encoder_clock_hz=50e6, duration_s=0.5)
    d = json.loads(sc.to_json())
    # written in the version-2 form: version 3 added the positioned accelerometers, which it has none of
    assert d["scenario_version"] == 2 and SCENARIO_VERSION == 3 and "accelerometers_deg" not in d
    assert (d["encoders"], d["encoder_lines"], d["encoder_clock_hz"]) == (["ring1", "carrier"], 360, 50e6)
    again = Scenario.from_json(sc.to_json())
    assert again == sc and again.hash == sc.hash
    none = Scenario(encoders=(), encoder_lines=360)  # no encoders but a setting: still version 2
    assert Scenario.from_json(none.to_json()) == none
    assert Scenario(encoders=("input",)).hash != Scenario(encoders=("output",)).hash


#: A scenario as planetvib wrote it before encoders (version 1), and its hash.
V1 = {"duration_s": 2.0, "eccentricity_um": 40.0, "load_nm": 400.0, "planet_eccentricity_um": [40.0] * 6,
      "planet_phase_deg": None, "planets": None, "preset": "paper_compound", "sample_rate_hz": 25600.0,
      "scenario_version": 1, "seed": 7, "snr_db": None, "speed_rad_s": 121.0, "steps_per_sample": None,
      "transient_s": 0.2}


def test_a_version_1_scenario_reads_back_with_no_encoders_and_its_name():
    text = json.dumps(V1, sort_keys=True)
    sc = Scenario.from_json(text)
    assert sc.encoders == () and sc.snr_db == math.inf
    # written again exactly as it was, so its hash (its run's and recording's name) is the same
    assert sc.to_json() == text
    assert sc.hash == hashlib.sha256(text.encode()).hexdigest()[:16]
    with pytest.raises(ConfigError, match="scenario.encoders"):
        Scenario.from_dict({**V1, "encoders": ["input"]})
    with pytest.raises(ConfigError, match="scenario_version"):
        Scenario.from_dict({**V1, "scenario_version": SCENARIO_VERSION + 1})
    with pytest.raises(ConfigError, match="scenario_version"):
        Scenario.from_dict({**V1, "scenario_version": "1"})


# ================================================================ no noise
def test_one_no_noise_convention():
    assert vocab.NO_NOISE_SNR_DB == math.inf
    sc = Scenario()
    assert json.loads(sc.to_json())["snr_db"] is None
    assert Scenario.from_json(sc.to_json()).snr_db == math.inf
    assert vocab.snr_from_json(vocab.snr_to_json(math.inf)) == math.inf
    assert vocab.snr_from_json(vocab.snr_to_json(20)) == 20.0
    # "none" is the command line's word, nowhere else
    assert _simulate_args("--snr-db", "none").snr_db == math.inf
    assert _simulate_args("--snr-db", "inf").snr_db == math.inf
    assert _generate_args("--snr-db", "none,20").snr_db == [math.inf, 20.0]
    with pytest.raises(ConfigError, match="^snr_db"):
        vocab.snr_from_json("none")
    with pytest.raises(ConfigError, match="^snr_db"):
        DatasetSpec(snr_db=("none",))


# ================================================================ feature and label columns
def test_the_rule_lives_in_the_vocabulary():
    assert FEATURE_RULE is vocab.FEATURE_RULE and "dot" in FEATURE_RULE and vocab.LABEL_PREFIX in FEATURE_RULE


@pytest.mark.parametrize("label", ["ring2.ax.rms", "rms", "file", "window", "t_start_s", "label.rms",
                                   "ring2.ax.env.peak_hz", ".", "a.b.c"])
def test_a_numeric_label_named_like_a_feature_never_becomes_a_feature(label):
    """A table made as the extraction makes it: fixed columns, features, then
    each label under :func:`vocab.label_column`, whatever its name."""
    features = {"ring2.ax.rms": [1.0, 2.0], "ring2.ax.env.peak_hz": [3.0, 4.0]}
    cols = {"file": ["a", "b"], "window": [0, 1], "t_start_s": [0.0, 0.1]}
    taken = {*vocab.RESERVED_COLUMNS, *features, *cols, "label.rms"}
    name = vocab.label_column(label, taken=taken)
    assert not vocab.is_feature_name(name) and name not in taken
    assert not vocab.is_feature_column(name, np.dtype("float64"))
    df = pd.DataFrame({**cols, "label.rms": [0.5, 0.5], name: [40.0, 40.0], **features})
    assert name not in feature_columns(df)
    assert feature_columns(df) == list(features)
    assert name in label_columns(df)


def test_a_clashing_label_as_the_extraction_names_it_today_is_no_feature():
    """Tables written before the rule moved here: a label that clashed was
    stored as ``label.<name>``, a numeric one would have been taken as a
    feature; under the rule it is a label, and a target."""
    df = pd.DataFrame({"file": ["a", "b", "c", "d"], "label.ring2.ax.rms": [1.0, 1.0, 2.0, 2.0],
                       "ring2.ax.rms": [0.1, 0.2, 0.3, 0.4]})
    assert feature_columns(df) == ["ring2.ax.rms"]
    labels, order, _, _ = resolve_target(df, "label.ring2.ax.rms", None)
    assert order == ["1", "2"]
    with pytest.raises(ConfigError, match="not a feature column"):
        resolve_target(df, "ring2.ax.rms", None)


@settings(max_examples=200, deadline=None)
@given(label=st.text(alphabet="abr2.x_-:l", min_size=1, max_size=14),
       taken=st.sets(st.text(alphabet="abr2.x_-:l", min_size=1, max_size=14), max_size=8))
def test_no_label_name_is_ever_a_feature_name(label, taken):
    name = vocab.label_column(label, taken=taken)
    assert not vocab.is_feature_name(name)
    assert name not in taken
    if not vocab.is_feature_name(label) and label not in taken:
        assert name == label  # a label that reads as a label keeps its name


def test_label_keys_are_the_ones_a_run_writes(short_runs):
    """The constants are the keys of sim's run_labels (read, not copied)."""
    labels = short_runs[0.0].labels
    assert set(vocab.RUN_LABEL_KEYS) <= set(labels)
    assert vocab.member_hz_label(labels[vocab.LABEL_INPUT_MEMBER]) in labels
    assert set(vocab.MANIFEST_LABEL_KEYS) - set(vocab.DATASET_LABEL_KEYS) <= set(labels)
