"""The stages together: simulated runs -> features -> detector, and users' own
recordings (the two real gearbox files in tests/data/gfd) through the
command line."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from planetvib.cli.main import main
from planetvib.data import Recording
from planetvib.features import extract_features

GFD = Path(__file__).parent / "data" / "gfd"


def _recording(sim) -> Recording:
    return Recording(path=Path("sim.mcap"), sample_rate=sim.sample_rate, channels=list(sim.channels),
                     units=list(sim.units), samples=sim.samples, tacho=sim.tacho, tacho_rate=sim.sample_rate,
                     labels=dict(sim.labels), scenario=None, truncated=False, start_ns=0)


def test_planet_rotation_sidebands_grow_with_eccentricity(short_runs):
    """Eccentric planets modulate the mesh at their rotation relative to the
    carrier: the first planet-order sidebands of the first mesh harmonic in
    ring-2 X acceleration grow from 0 to 40 µm."""
    f0 = extract_features(_recording(short_runs[0.0]))
    f40 = extract_features(_recording(short_runs[40.0]))
    cols = [c for c in f0.columns if c.startswith("ring2.ax.mesh1.sb") and c.endswith("1p")]
    assert set(cols) == {"ring2.ax.mesh1.sb-1p", "ring2.ax.mesh1.sb+1p"}
    for c in cols:
        assert f40[c].median() > 10 * max(f0[c].median(), 1e-12), c
    # and in the angular acceleration, where the healthy set already has mesh content
    for c in ("ring2.alpha_z.mesh1.sb-1p", "ring2.alpha_z.mesh1.sb+1p"):
        assert f40[c].median() > 2 * f0[c].median(), c


def _labels_csv(tmp_path) -> Path:
    p = tmp_path / "labels.csv"
    pd.DataFrame({"file": ["h30hz0.csv.gz", "b30hz0*"], "condition": ["healthy", "broken_tooth"],
                  "load": [0, 0]}).to_csv(p, index=False)
    return p


@pytest.fixture(scope="module")
def real_features(tmp_path_factory):
    d = tmp_path_factory.mktemp("real")
    out = d / "real.parquet"
    code = main(["features", str(GFD / "h30hz0.csv.gz"), str(GFD / "b30hz0.csv.gz"), "--sample-rate", "2560",
                 "--labels", str(_labels_csv(d)), "--window-s", "1.0", "-o", str(out), "--quiet"])
    assert code == 0
    return out


def test_real_recordings_features_carry_labels_and_skip_kinematic_families(real_features):
    df = pd.read_parquet(real_features)
    assert set(df["condition"]) == {"healthy", "broken_tooth"}
    assert {"a1.rms", "a4.kurtosis"} <= set(df.columns)
    assert not any(".mesh" in c or c.endswith(".fm4") for c in df.columns)  # no kinematics: no mesh, no TSA


def test_real_recordings_train_score_and_refuse_a_grouped_figure(real_features, tmp_path, capsys):
    model = tmp_path / "real.skops"
    assert main(["train", str(real_features), "--target", "condition", "--group", "file", "-o", str(model),
                 "--quiet"]) == 0
    capsys.readouterr()
    assert main(["evaluate", str(real_features), "--target", "condition", "--group", "file", "--json",
                 "--quiet"]) == 0
    rep = json.loads(capsys.readouterr().out)
    assert rep["grouped_possible"] is False and rep["balanced_accuracy"] is None and "group" in rep["reason"]
    assert main(["score", str(GFD / "b30hz0.csv.gz"), "--sample-rate", "2560", "--model", str(model),
                 "--json"]) == 0
    res = json.loads(capsys.readouterr().out)
    assert res[0]["class"] == "broken_tooth" and res[0]["in_domain"] is True


def test_csv_without_a_sample_rate_is_a_clear_error(capsys, tmp_path):
    code = main(["features", str(GFD / "h30hz0.csv.gz"), "-o", str(tmp_path / "x.parquet"), "--quiet"])
    err = capsys.readouterr()
    assert code != 0 or "skipped" in err.out
    assert "sample rate" in (err.err + err.out) and "--sample-rate" in (err.err + err.out)


def test_a_simulation_model_scores_the_real_recordings_out_of_domain(tmp_path, capsys, short_runs):
    """A detector trained on the paper preset's simulated ring-2 channels,
    given the real files with their first three accelerometers named as
    ring-2 channels, says they lie outside its training domain."""
    from planetvib.detect import train
    from planetvib.features import extract_features as ef
    rows = []
    for ecc, sim in short_runs.items():
        f = ef(_recording(sim), window_revs=1)
        f["scenario_hash"] = sim.labels["scenario_hash"]
        rows.append(f)
    # two more simulated groups per class, from the same runs' second halves
    df = pd.concat(rows, ignore_index=True)
    df["scenario_hash"] = df["scenario_hash"] + "-" + (df["window"] % 2).astype(str)
    tm = train(df, model="rf", target="severity")
    tm.card["extraction"] = {"window_revs": 1.0, "sidebands": 3}
    model = tmp_path / "sim.skops"
    tm.save(model)
    code = main(["score", str(GFD / "h30hz0.csv.gz"), "--sample-rate", "2560", "--model", str(model),
                 "--channel", "ring2.alpha_z=a1", "--channel", "ring2.ax=a2", "--channel", "ring2.ay=a3",
                 "--preset", "paper_compound", "--speed", "121", "--json"])
    assert code == 0
    res = json.loads(capsys.readouterr().out)
    assert res[0]["in_domain"] is False and res[0]["domain_reason"]


def test_labels_join_by_path_base_name_and_glob_and_report_the_rest(tmp_path):
    """A labels CSV row matches a file by its path, its base name or a glob;
    files without a label and label rows without a file are reported."""
    from planetvib.features import feature_table
    import shutil
    for name in ("h30hz0.csv.gz", "b30hz0.csv.gz"):
        shutil.copy(GFD / name, tmp_path / name)
    shutil.copy(GFD / "h30hz0.csv.gz", tmp_path / "extra_run.csv.gz")
    labels = pd.DataFrame({"file": [str(tmp_path / "h30hz0.csv.gz"), "b30hz0.csv.gz", "*_run.csv.gz", "gone.csv"],
                           "condition": ["healthy", "broken", "third", "nothing"]})
    files = [tmp_path / "h30hz0.csv.gz", tmp_path / "b30hz0.csv.gz", tmp_path / "extra_run.csv.gz"]
    df, rep = feature_table(files, progress=False, labels=labels, read_options={"sample_rate": 2560.0},
                            window_s=2.0)
    got = df.groupby("file")["condition"].first().to_dict()
    assert got == {str(files[0]): "healthy", str(files[1]): "broken", str(files[2]): "third"}
    assert rep.unused_labels == ["gone.csv"] and rep.unlabelled == []
    assert "matched no file: gone.csv" in rep.summary()
    _, rep2 = feature_table(files, progress=False, labels=labels.iloc[:1], read_options={"sample_rate": 2560.0},
                            window_s=2.0)
    assert sorted(rep2.unlabelled) == sorted(map(str, files[1:]))


def test_a_feature_folder_trains_and_evaluates_as_its_file(real_features, tmp_path, capsys):
    """``features -o DIR/`` writes a folder of parquet files; train and evaluate read it as the one file."""
    out = tmp_path / "real"
    assert main(["features", str(GFD / "h30hz0.csv.gz"), str(GFD / "b30hz0.csv.gz"), "--sample-rate", "2560",
                 "--labels", str(_labels_csv(tmp_path)), "--window-s", "1.0", "-o", f"{out}/", "--quiet"]) == 0
    said = capsys.readouterr().out
    assert f"wrote {out}/ (1 parquet file)" in said
    pd.testing.assert_frame_equal(pd.read_parquet(out), pd.read_parquet(real_features))
    assert main(["train", str(out), "--target", "condition", "-o", str(tmp_path / "m.skops"), "--quiet"]) == 0
    assert main(["evaluate", str(out), "--target", "condition", "--json", "--quiet"]) == 0
    capsys.readouterr()
    # a folder that holds no feature files, as input or as output: one line, a non-zero exit
    (tmp_path / "other").mkdir()
    (tmp_path / "other" / "notes.txt").write_text("x")
    assert main(["train", str(tmp_path / "other"), "--target", "condition", "-o", str(tmp_path / "n.skops")]) != 0
    assert main(["features", str(GFD / "h30hz0.csv.gz"), "--sample-rate", "2560", "-o",
                 str(tmp_path / "other")]) != 0
    err = capsys.readouterr().err
    assert "holds none" in err and "it holds notes.txt" in err and "Traceback" not in err
    assert [p.name for p in (tmp_path / "other").iterdir()] == ["notes.txt"]
