"""write_feature_table: the feature table written as it grows, on bounded memory (issue 18)."""
from __future__ import annotations

import math

import pandas as pd
import pyarrow.parquet as pq
import pytest

from planetvib.data import write_recording
from planetvib.errors import ConfigError
from planetvib.features._table import _rows_per_group, feature_table, write_feature_table
from planetvib.sim import Scenario, simulate


@pytest.fixture(scope="session")
def mixed_folder(tmp_path_factory):
    """Five recordings, two kinds of channel set (with and without a positioned accelerometer), and a file
    that is no recording: the columns differ between files."""
    folder = tmp_path_factory.mktemp("mixed")
    for i, acc in enumerate([(), (0,), (), (0,), ()]):
        res = simulate(Scenario(duration_s=0.5, transient_s=0.05, snr_db=20.0, seed=i, eccentricity_um=10.0 * i,
                                accelerometers_deg=acc, transfer_path="none"))
        write_recording(folder / f"r{i}.mcap", samples=res.samples, sample_rate=res.sample_rate,
                        channels=res.channels, units=res.units, labels=res.labels, tacho=res.tacho,
                        encoders=res.encoders)
    (folder / "broken.mcap").write_bytes(b"not an mcap file")
    return folder


@pytest.fixture(scope="session")
def in_memory(mixed_folder):
    return feature_table([mixed_folder], progress=False)


@pytest.mark.parametrize("per_group", [1, 2, 8192, None])
def test_the_streamed_table_is_the_in_memory_table(tmp_path, mixed_folder, in_memory, per_group):
    want, want_report = in_memory
    out = tmp_path / "f.parquet"
    report = write_feature_table([mixed_folder], out, progress=False, rows_per_row_group=per_group)
    got = pd.read_parquet(out)
    assert "ring2.tan0.rms" in got.columns and got["ring2.tan0.rms"].isna().any() and got["ring2.tan0.rms"].notna().any()
    pd.testing.assert_frame_equal(got, want)
    assert got.attrs == want.attrs
    assert report.summary() == want_report.summary() and report.n_ok == 5 and len(report.skipped) == 1
    per_group = per_group or _rows_per_group(5)                               # by default 23 for 5 rows
    assert pq.ParquetFile(out).metadata.num_row_groups == math.ceil(5 / per_group)      # one window a file
    assert sorted(p.name for p in tmp_path.iterdir()) == ["f.parquet"]       # no parts, no temporary left


def test_a_second_run_with_the_checkpoint_computes_nothing(tmp_path, mixed_folder, in_memory):
    parts = tmp_path / "parts"
    write_feature_table([mixed_folder], tmp_path / "a.parquet", progress=False, checkpoint=parts)
    again = write_feature_table([mixed_folder], tmp_path / "b.parquet", progress=False, checkpoint=parts)
    assert again.n_resumed == 5
    pd.testing.assert_frame_equal(pd.read_parquet(tmp_path / "b.parquet"), in_memory[0])
    assert len(list(parts.glob("*.parquet"))) == 5                          # kept for the caller


def test_nothing_readable_gives_an_empty_table(tmp_path):
    (tmp_path / "x.csv").write_text("a\n")
    out = tmp_path / "f.parquet"
    report = write_feature_table([tmp_path / "x.csv"], out, progress=False)
    assert report.n_ok == 0 and len(pd.read_parquet(out)) == 0


@pytest.mark.parametrize("value", [0, 1.5, True])
def test_bad_row_group_size_is_one_clear_error(tmp_path, mixed_folder, value):
    with pytest.raises(ConfigError, match="rows_per_row_group"):
        write_feature_table([mixed_folder], tmp_path / "f.parquet", progress=False, rows_per_row_group=value)


def test_a_missing_folder_is_one_clear_error(tmp_path, mixed_folder):
    with pytest.raises(ConfigError, match="existing folder"):
        write_feature_table([mixed_folder], tmp_path / "no" / "f.parquet", progress=False)


def test_a_long_run_says_first_about_how_long_it_takes(tmp_path, mixed_folder, capsys):
    import os
    for i in range(10):
        os.symlink(mixed_folder / "r0.mcap", tmp_path / f"c{i}.mcap")
    report = write_feature_table([tmp_path], tmp_path / "f.parquet", progress=True)
    err = capsys.readouterr().err
    assert report.n_ok == 10
    assert "features: 10 files to read, about " in err and "(the first took " in err


# --- a folder of parquet files (a partitioned dataset): the parent's memory does not grow with the files ---


@pytest.mark.parametrize("per_file", [1, 2, None])
def test_a_folder_reads_back_as_the_in_memory_table(tmp_path, mixed_folder, in_memory, per_file):
    from planetvib.features._table import FOLDER_FILE_ROWS

    want, want_report = in_memory
    out = tmp_path / "f"
    report = write_feature_table([mixed_folder], f"{out}/", progress=False, rows_per_row_group=per_file)
    names = sorted(p.name for p in out.iterdir())
    n = math.ceil(5 / (per_file or FOLDER_FILE_ROWS))                        # one window a file
    assert names == [f"part-{k:05d}.parquet" for k in range(n)]
    assert all(pq.ParquetFile(out / q).metadata.num_row_groups == 1 for q in names)
    # every file holds the whole schema (pyarrow takes a folder's schema from its first file)
    assert len({pq.read_schema(out / q).remove_metadata() for q in names}) == 1
    got = pd.read_parquet(out)
    pd.testing.assert_frame_equal(got, want)
    assert got.attrs == want.attrs                                            # from the first file's footer
    assert pq.read_table(out).num_rows == 5
    assert report.summary() == want_report.summary()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["f"]               # no parts, no temporary left


def test_dask_reads_a_feature_folder_as_one_table(tmp_path, mixed_folder, in_memory):
    dd = pytest.importorskip("dask.dataframe")
    write_feature_table([mixed_folder], tmp_path / "f", progress=False, layout="folder", rows_per_row_group=2)
    got = dd.read_parquet(tmp_path / "f").compute().reset_index(drop=True)
    want = in_memory[0]
    assert list(got["file"]) == list(want["file"])
    pd.testing.assert_series_equal(got["ring2.ax.rms"], want["ring2.ax.rms"], check_dtype=False)


def test_a_feature_folder_is_replaced_whole(tmp_path, mixed_folder):
    out = tmp_path / "f"
    write_feature_table([mixed_folder], out, progress=False, layout="folder", rows_per_row_group=1)
    assert len(list(out.iterdir())) == 5
    # written again into the folder (now a feature folder: "auto" sees it), with fewer files
    write_feature_table([mixed_folder / "r0.mcap"], out, progress=False)
    assert [p.name for p in out.iterdir()] == ["part-00000.parquet"] and len(pd.read_parquet(out)) == 1
    assert sorted(p.name for p in tmp_path.iterdir()) == ["f"]


def test_a_folder_of_other_files_is_refused_before_any_work(tmp_path, mixed_folder):
    with pytest.raises(ConfigError, match=r"feature folder .*it holds broken.mcap, r0.mcap, r1.mcap \.\.\."):
        write_feature_table([mixed_folder], mixed_folder, progress=False)
    assert sorted(p.name for p in mixed_folder.iterdir()) == ["broken.mcap"] + [f"r{i}.mcap" for i in range(5)]
    (tmp_path / "x").write_text("a file")
    with pytest.raises(ConfigError, match="not a file"):
        write_feature_table([mixed_folder], tmp_path / "x", progress=False, layout="folder")
    with pytest.raises(ConfigError, match="not a folder"):
        write_feature_table([mixed_folder], tmp_path, progress=False, layout="file")
    with pytest.raises(ConfigError, match="layout"):
        write_feature_table([mixed_folder], tmp_path / "y", progress=False, layout="parts")
    assert (tmp_path / "x").read_text() == "a file"


def test_an_empty_result_gives_a_folder_of_one_empty_file(tmp_path):
    (tmp_path / "x.csv").write_text("a\n")
    report = write_feature_table([tmp_path / "x.csv"], tmp_path / "f", progress=False, layout="folder")
    assert report.n_ok == 0 and len(pd.read_parquet(tmp_path / "f")) == 0
    assert [p.name for p in (tmp_path / "f").iterdir()] == ["part-00000.parquet"]


def test_the_working_folder_is_never_a_feature_folder(tmp_path, mixed_folder, monkeypatch):
    work = tmp_path / "work"
    work.mkdir()
    monkeypatch.chdir(work)
    for target in (".", "./", str(tmp_path)):
        with pytest.raises(ConfigError, match="not the working folder"):
            write_feature_table([mixed_folder], target, progress=False)
    assert list(work.iterdir()) == []


def test_a_table_made_in_python_keeps_its_extraction_options_for_scoring(mixed_folder, in_memory, tmp_path):
    # feature_table and write_feature_table store them as `planetvib features` does: a model trained on an API
    # table scored with planetvib's default windows, whatever windows it was trained on
    from planetvib.detect._files import card_extraction
    from planetvib.detect._model import _attrs_extraction

    assert in_memory[0].attrs["extraction"] == {"window_revs": 4.0, "sidebands": 3}
    files = [mixed_folder / "r0.mcap", mixed_folder / "r1.mcap"]
    df, _ = feature_table(files, progress=False, window_s=0.2, sidebands=2)
    assert df.attrs["extraction"] == {"window_revs": 4.0, "sidebands": 2, "window_s": 0.2}
    assert card_extraction({"extraction": _attrs_extraction(df)}) == {"window_revs": 4.0, "sidebands": 2,
                                                                       "window_s": 0.2}
    write_feature_table(files, tmp_path / "f.parquet", progress=False, window_s=0.2, sidebands=2)
    assert pd.read_parquet(tmp_path / "f.parquet").attrs["extraction"] == df.attrs["extraction"]
