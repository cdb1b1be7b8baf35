"""The feature stage's parent holds a few bytes a file, not the file's rows or labels (issue 18).

The pieces ``write_feature_table`` keeps memory flat with, each checked
against what it replaces: the manifest's rows turned into labels a slice at
a time (the same values as the whole table's), the tasks taken from a
generator as the executor needs them, a worker writing its file's part
itself, a row group assembled from few tables, of the rows that make the
group held plus the writer's footer least (about the square root of the
table's rows), the attrs stored once; and, with the extraction stubbed out,
the parent's Python memory over 200 and 2,000 files.
"""
from __future__ import annotations

import os
import tracemalloc
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

import planetvib.features._table as T
from planetvib._executor import run_tasks


def _manifest(folder, n):
    """A dataset folder of ``n`` runs (empty files: nothing reads them here), with an integer label that is
    missing in one run (pandas reads that column as floats) and runs the manifest does not mark done."""
    runs = folder / "runs"
    runs.mkdir(parents=True)
    for i in range(n):
        (runs / f"r{i:05d}.mcap").touch()
    import pyarrow.parquet as pq

    pq.write_table(pa.table({"file": [f"runs/r{i:05d}.mcap" for i in range(n)],
                             "status": ["failed" if i % 50 == 9 else "done" for i in range(n)],
                             "error": ["diverged" if i % 50 == 9 else "" for i in range(n)],
                             "seed": pa.array([None if i == 3 else i % 7 for i in range(n)], pa.int64()),
                             "eccentricity_um": np.linspace(0.0, 80.0, n), "preset": ["paper_compound"] * n}),
                   folder / "manifest.parquet")
    return folder


def test_a_manifest_read_a_slice_at_a_time_gives_the_whole_tables_labels(tmp_path, monkeypatch):
    folder = _manifest(tmp_path / "ds", 25)
    whole = [T._manifest_item(folder, row) for row in pq.read_table(folder / "manifest.parquet").to_pylist()]
    monkeypatch.setattr(T, "MANIFEST_ROWS_PER_SLICE", 4)
    items = list(T._Inputs([folder]))
    assert items == whole and len(T._Inputs([folder])) == 25
    assert items[0][0] == str(folder / "runs" / "r00000.mcap")              # a relative file joined to the folder
    # the manifest's own types: an integer label stays an integer (pandas makes a column with a null float)
    assert [type(lab["seed"]) for _, lab, _ in items[:3]] == [int] * 3
    assert "seed" not in items[3][1] and items[9][2] == "the manifest says status 'failed' (diverged)"
    assert list(T._Inputs([folder])) == items                                # walked again, the same


def test_the_executor_takes_a_generator_as_it_needs_it():
    pulled = []

    def tasks():
        for i in range(5):
            pulled.append(i)
            yield i

    done = run_tasks(abs, tasks(), total=5, progress=False)
    first = next(done)
    assert first == (0, 0) and pulled == [0]                                 # not listed first
    assert [t for t, _ in done] == [1, 2, 3, 4]


def _one_file(tmp_path):
    from planetvib.data import write_recording

    t = np.arange(4096) / 4096.0
    x = np.cos(2 * np.pi * 300.0 * t) + 0.2 * np.sin(2 * np.pi * 37.0 * t)
    return write_recording(tmp_path / "run.mcap", samples=x[:, None], sample_rate=4096.0, channels=["acc"],
                           units=["m/s^2"], labels={"seed": 1})


def test_a_worker_writes_its_files_part_and_sends_back_only_its_shape(tmp_path):
    f = str(_one_file(tmp_path))
    options = {"window_s": 0.5}
    df, reason, ws = T._one((0, f, {}, options, {}, None))
    saved, reason2, ws2 = T._one((0, f, {}, options, {}, (str(tmp_path / "parts"), "k0", True)))
    assert isinstance(saved, T._Saved) and (reason2, ws2) == (reason, ws)
    assert saved == T._Saved.of(df) and saved.n_rows == 2
    back = pd.read_parquet(tmp_path / "parts" / "k0.parquet")
    pd.testing.assert_frame_equal(back, df)
    # a part that cannot be written: the rows come back, for the parent to save (and warn) as before
    (tmp_path / "file").write_text("")
    rows, _, _ = T._one((0, f, {}, options, {}, (str(tmp_path / "file"), "k0", True)))
    assert isinstance(rows, pd.DataFrame)
    pd.testing.assert_frame_equal(rows, df)


@pytest.mark.parametrize("block_rows", [None, 10])
def test_a_row_group_is_the_concatenation_of_its_parts(monkeypatch, block_rows):
    """Its features' values in blocks, the other columns in few tables: the same table as the parts, conformed
    and concatenated (nulls where a part lacks a column or has one, NaN kept a value, an integer cast); the
    blocks of ROWS_PER_CHUNK rows, or of a smaller group's rows."""
    monkeypatch.setattr(T, "ROWS_PER_CHUNK", 64)
    schema = pa.schema([("file", pa.string()), ("window", pa.int64()), ("a", pa.float64()), ("b", pa.float64())])
    rng = np.random.default_rng(0)
    parts, start = [], 0
    for n in [1] * 150 + [3, 5, 200, 2, 1, 7, 64] + [1] * 30:
        cols = {"file": [f"f{start}"] * n, "window": np.arange(n), "a": rng.normal(size=n)}
        if start % 3:
            cols["b"] = np.where(np.arange(n) % 4 == 1, np.nan, rng.normal(size=n))
        if start % 7 == 0:
            cols["a"] = pa.array(np.arange(n))                                       # an integer column there
        if start % 11 == 0:
            cols["a"] = pa.array([None] + list(rng.normal(size=n - 1)), pa.float64())  # a null in a column
        parts.append(pa.table(cols))
        start += n
    group = T._RowGroup(schema, block_rows)
    for t in parts:
        group.add(t)
    want = pa.concat_tables([T._conform(t, schema) for t in parts])
    got = group.table()
    assert group.rows == start == len(got) and got.schema == schema
    pd.testing.assert_frame_equal(got.to_pandas(), want.to_pandas())                # NaN equal to NaN
    for name in ("a", "b"):
        assert got.column(name).is_null().equals(want.column(name).is_null())
    assert got.column("a").null_count > 0 and got.column("b").null_count > 0
    assert np.isnan(got.column("b").to_numpy()).sum() > got.column("b").null_count  # NaN values, not nulls
    rows = block_rows or 64
    assert len(group.blocks) == -(-start // rows) and {b.values.shape[1] for b in group.blocks} == {rows}
    assert len(group.others.tables) <= 2 * np.log2(64) + 2


def test_a_few_tables_keep_their_rows_in_order(monkeypatch):
    monkeypatch.setattr(T, "ROWS_PER_CHUNK", 64)
    tables, start = T._Tables(), 0
    for n in [1] * 300 + [3, 5, 2, 200, 1, 1, 7] + [1] * 50:
        tables.add(pa.table({"i": np.arange(start, start + n)}))
        start += n
        assert len(tables.tables) <= start / 32 + 2 * np.log2(64) + 2
    assert tables.table().column("i").to_pylist() == list(range(start))
    assert max(len(t) for t in tables.tables) == 200                          # a big part stays as it is


def test_a_row_group_has_the_rows_that_make_the_parents_peak_least():
    """The group held (v bytes a value) plus the footer the writer keeps (m bytes a column chunk), per column:
    v R + m n / R, least at the rows _rows_per_group gives (against every R up to 4 times it)."""
    v, m = T.GROUP_BYTES_PER_VALUE, T.FOOTER_BYTES_PER_COLUMN_CHUNK
    for n in (1, 7, 500, 5000, 123_456):
        best = T._rows_per_group(n)
        cost = [v * r + m * n / r for r in range(1, 4 * best + 2)]
        assert cost[best - 1] <= min(cost) * 1.001, (n, best, 1 + int(np.argmin(cost)))


def _tiny_parts(monkeypatch):
    """The extraction stubbed: each task's worker writes a part of one row (two features) and sends back its
    shape, as _one does."""
    families = {"computed": ["time"], "skipped": {}}

    def one(task):
        i, file, _, _, _, (folder, name, _) = task
        df = pd.DataFrame({"file": [file], "window": [0], "t_start_s": [0.0], "seed": [i % 7],
                           "acc.rms": [0.1 * i], "acc.kurtosis": [3.0 + i]})
        df.attrs = {"families": families, "features": ["acc.rms", "acc.kurtosis"]}
        T._write_part(Path(folder), name, df, [])
        return T._Saved.of(df), "", []

    monkeypatch.setattr(T, "_one", one)


def test_the_table_of_many_files_is_written_in_groups_of_about_the_square_root_of_its_rows(tmp_path, monkeypatch):
    _tiny_parts(monkeypatch)
    folder = _manifest(tmp_path / "ds", 153)                 # 3 runs not done: 150 files of one row
    out = tmp_path / "f.parquet"
    report = T.write_feature_table([folder], out, progress=False)
    meta = pq.ParquetFile(out).metadata
    assert report.n_ok == 150 and T._rows_per_group(150) == 123
    assert [meta.row_group(g).num_rows for g in range(meta.num_row_groups)] == [123, 27]
    # the attrs once in the footer, no Arrow schema beside them (that held them a second time)
    assert list(meta.metadata) == [b"PANDAS_ATTRS"]
    back = pd.read_parquet(out)
    assert back.attrs["report"]["n_ok"] == 150
    # one kind of file: the report names none of the 150 (a list of every file's families grew with them)
    assert back.attrs["report"]["family_kinds"] == [{"families": {"computed": ["time"], "skipped": {}},
                                                     "n_files": 150, "files": None}]
    assert back["acc.rms"].tolist() == [0.1 * i for i in range(153) if i % 50 != 9]


def _python_peak(tmp_path, n) -> float:
    """write_feature_table's peak of Python memory over a dataset of ``n`` runs (extraction and parts stubbed)."""
    folder = _manifest(tmp_path / f"ds{n}", n)
    tracemalloc.start()
    try:
        report = T.write_feature_table([folder], tmp_path / f"f{n}.parquet", progress=False)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert report.n_ok == n - n // 50 and report.n_skipped == n // 50
    return peak


def test_the_parents_bookkeeping_is_a_few_tens_of_bytes_a_file(tmp_path, monkeypatch):
    shape = T._Saved(n_rows=1, families={"computed": ["time"], "skipped": {}}, features=("acc.rms",),
                     columns=("file", "window", "t_start_s", "seed", "acc.rms"))
    monkeypatch.setattr(T, "_one", lambda task: (shape, "", []))
    monkeypatch.setattr(T, "_stream_parts", lambda files, target, **kw: None)
    monkeypatch.setattr(T, "MANIFEST_ROWS_PER_SLICE", 100)    # a slice's dicts the same at both sizes
    _python_peak(tmp_path / "warm", 2000)       # the interpreter's own tables (interned path parts) grown once
    per_file = (_python_peak(tmp_path, 2000) - _python_peak(tmp_path, 200)) / 1800
    # what stays is the results' arrays (29 bytes a file) and the report's skipped files (one in 50 here): 59
    # bytes a file measured; the lists of tasks, labels and results per file cost 1.8 kB a file before, every
    # file's name and families in the report 166 bytes
    assert per_file < 120, f"{per_file:.0f} bytes a file"


def test_a_bad_manifest_is_one_error_before_any_work(tmp_path):
    from planetvib.errors import RecordingError

    bad = tmp_path / "bad"
    bad.mkdir()
    (bad / "manifest.parquet").write_bytes(b"PAR1 this is not a parquet file PAR1")
    with pytest.raises(RecordingError, match="unreadable dataset manifest"):
        T.write_feature_table([bad], tmp_path / "f.parquet", progress=False)
    nofile = tmp_path / "nofile"
    nofile.mkdir()
    pq.write_table(pa.table({"run": ["a"]}), nofile / "manifest.parquet")
    with pytest.raises(RecordingError, match="no 'file' column"):
        T.write_feature_table([nofile], tmp_path / "f.parquet", progress=False)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad", "nofile"]


def test_a_dataset_named_relative_to_the_working_folder_finds_its_runs(tmp_path, monkeypatch):
    # the manifest's files are relative to the dataset folder; the folder relative to the working folder:
    # joined once (they were joined twice, "ds/ds/runs/...", and every run was "no such file")
    _manifest(tmp_path / "ds", 3)
    monkeypatch.chdir(tmp_path)
    files = [f for f, _, _ in T._Inputs(["ds"])]
    assert files == [os.path.join("ds", "runs", f"r{i:05d}.mcap") for i in range(3)]
    assert all(os.path.isfile(f) for f in files)


def test_a_manifest_is_written_in_row_groups_a_batch_reader_can_take_one_at_a_time(tmp_path, monkeypatch):
    # a reader in batches decodes a whole row group: one group of every run held ~0.3 kB a run in the parent
    from planetvib.data import _dataset as D

    monkeypatch.setattr(D, "MANIFEST_ROW_GROUP_ROWS", 100)
    rows = [{"file": f"runs/r{i:05d}.mcap", "status": "done", "seed": i} for i in range(250)]
    path = D.write_manifest(tmp_path, rows)
    meta = pq.ParquetFile(path).metadata
    assert (meta.num_row_groups, meta.row_group(0).num_rows, meta.row_group(2).num_rows) == (3, 100, 50)
    assert [lab["seed"] for _, lab, _ in T._Inputs([tmp_path])] == list(range(250))


def test_the_report_names_only_the_files_of_the_rarer_kinds(tmp_path):
    from planetvib.features import FeatureReport

    results = T._Results(5, keyed=False)
    a = T._Saved(n_rows=1, families={"computed": ["time"], "skipped": {"mesh": "no kinematics"}},
                 features=("x.rms",), columns=("file", "x.rms"))
    b = T._Saved(n_rows=2, families={"computed": ["time", "mesh"], "skipped": {}}, features=("x.rms", "x.mesh1"),
                 columns=("file", "x.rms", "x.mesh1"))
    a2 = T._Saved(n_rows=1, families=a.families, features=("x.rms", "y.rms"), columns=("file", "x.rms", "y.rms"))
    for i, shape in [(0, b), (1, a), (2, a2), (4, a)]:      # a2: other columns, the same families as a
        results.record(i, shape, "", [])
    results.record(3, None, "unreadable", [])
    files = [(f"f{i}.mcap", {}, "") for i in range(5)]
    report = FeatureReport(n_files=5)
    order = T._collect(files, results, report)
    assert list(order) == [0, 1, 2, 4] and report.n_windows == 5 and report.skipped == [("f3.mcap", "unreadable")]
    assert report.family_kinds == [{"families": b.families, "n_files": 1, "files": ["f0.mcap"]},
                                   {"families": a.families, "n_files": 3, "files": None}]
    assert [report.families_of(f"f{i}.mcap")["computed"] for i in (0, 1, 2, 4)] == [["time", "mesh"]] + [["time"]] * 3
    assert "family mesh skipped in 3 file(s): no kinematics" in report.summary()
    assert FeatureReport().families_of("x.mcap") is None
