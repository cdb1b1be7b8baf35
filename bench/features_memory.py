"""Peak memory of ``planetvib features``' parent process against the number of files (issue 18).

A small real dataset is generated once (``planetvib.data.generate_dataset``:
two levels x ``--distinct / 2`` seeds of ``--duration`` s at ``--speed``
rad/s, the default scenario's channels: ring 2's three, the tachometer, the
two shaft encoders).  For each ``N`` a dataset folder of ``N`` runs is made
from it: ``runs/`` holds ``N`` symbolic links to its recordings and
``manifest.parquet`` ``N`` rows (the source's rows in turn, each with its
own run id, file and scenario hash), so that the feature stage reads it as a
dataset: its files from the manifest, their labels with them.

``planetvib features DATASET -o FEATURES.parquet --quiet --jobs J`` then runs
in a fresh process for each ``N`` and ``J``, and the process reports its own
peak resident set (``VmHWM`` of ``/proc/self/status``; ``ru_maxrss`` of
``RUSAGE_SELF`` is the same figure): the parent alone, never its workers.
With ``--jobs 1`` the parent also extracts every file (one file's extraction
costs the same whatever ``N``); with ``--jobs 2`` it warms numba's cache
(``--quiet``: no first file timed for an estimate) and the workers extract.
Before any figure, one run on the source dataset warms numba's on-disk
cache.  ``--group-rows K`` adds :func:`planetvib.features.write_feature_table`
(the function the command calls, with the most ``--jobs``) with row groups
of ``K`` rows, so that a group is full before the smallest ``N``; ``--table`` adds
the in-memory :func:`planetvib.features.feature_table` and
``save_features`` (every row held until the one parquet file is written).

Printed per ``N`` and ``J``: the parent's peak RSS, the wall time, the rows
written; then the peak's growth per 1,000 files between the smallest and the
largest ``N``.

Measured (2026-12-25, AMD EPYC, 2 cores shared with other jobs, the defaults: ``--files 500,5000 --jobs 1,2``,
runs of 0.2 s at 400 rad/s, one window a file), before issue 18's bookkeeping work (commit e9bca43): the
parent's peak RSS 376.6 / 466.9 MiB at 500 / 5,000 files with ``--jobs 1`` (+20.1 MiB per 1,000 files),
413.8 / 918.4 MiB with ``--jobs 2`` (+112.1 MiB per 1,000 files: the workers' results, each file's rows,
queued in the parent faster than it wrote them to the checkpoint).

Measured again (2026-12-25, AMD EPYC, shared, ``python bench/features_memory.py --group-rows 500``), peak RSS
at 500 / 5,000 files, wall time:

============================  ===========================  ============================
                              commit 51b0b8a               9181c57 (groups ~10 sqrt(n))
============================  ===========================  ============================
``--jobs 1``                  349.8 / 391.7 MiB (+9.31)    340.8 / 353.5 MiB (+2.83)
                              39.7 / 650.8 s               21.6 / 258.9 s
``--jobs 2``                  326.1 / 372.1 MiB (+10.22)   321.3 / 335.1 MiB (+3.05)
                              49.2 / 441.1 s               17.5 / 179.7 s
groups of 500 rows, jobs 2    326.7 / 342.2 MiB (+3.45)    322.5 / 335.2 MiB (+2.82)
                              35.8 / 258.1 s               18.6 / 236.4 s
============================  ===========================  ============================

(+ MiB per 1,000 files.)  The wall times of the first column were taken with a diagnostic run of 5,000 files
beside them, those of the second on a quieter machine: they compare only within a column.  The part that
changed, writing the table from 5,000 parts (``_stream_parts`` alone, the same parts): 111-139 s before, 115-119
s after, its peak 299 MiB before, 268 MiB after.  What grew at 51b0b8a, with the default groups of 8,192 rows:
the one row group, 5,000 rows of ~700 float64 values (27 MB; +6 MiB per 1,000 files); the table's attrs (the
report, 0.16 kB a file) held from the start in the schema and again in the Arrow schema the writer stores
(4-8 MB at 5,000 files); the interpreter's table of interned strings, which pathlib's parsing of every run's
name at each walk over the inputs made double (1.9 MB, from ~10,000 names parsed); slices of 1,024 manifest rows
as dicts (1 MB).  What grows now, between 500 and 5,000 files (a run of each with ``--jobs 2``, the parent's
RSS at its phases): the row group (224 -> 708 rows, +2.6 MB) and the footer the writer keeps, ~0.8 kB a row
group and column (3 -> 8 groups, +2.9 MB), together the least this writer allows for one parquet file
(``planetvib.features._table._rows_per_group``: their sum grows as the square root of the rows); the manifest,
read and kept while the files are computed (1.1 MB live and 2 MB of the allocator's holes at 5,000 runs, freed
before the table is written but not given back); the report itself.  A single run's peak varies by 2-4 MiB.

Measured again (2026-12-25, AMD EPYC, 2 cores shared with another feature run, at 22e4bac: the manifest read 128
rows at a time, and ``--layouts file,folder``: ``-o F.parquet`` and ``-o DIR/``, a folder of parquet files of
1,024 rows each), peak RSS at 500 / 5,000 files (+ MiB per 1,000 files):

=====================  ==============================  ==============================
                       ``--jobs 1``                    ``--jobs 2``
=====================  ==============================  ==============================
one file               333.0 / 347.6 MiB (+3.26)       312.7 / 324.9 MiB (+2.72)
a folder               337.5 / 347.4 MiB (+2.21)       316.0 / 325.4 MiB (+2.08)
=====================  ==============================  ==============================

Streaming the manifest changed the one file's figures by less than a run's spread.  The folder's parent
still grows, in two places (``write_feature_table`` with ``--jobs 2``, RSS at its phases, 500 / 5,000
files): the first walk over the inputs (+4.2 / +7.0 MB) and the writing (+9.6 / +17.9 MB over its start; the
group holds the 500 rows of the whole table at 500 files and 1,024 at 5,000, 4.4 MB of values more).  With
the extraction and the writing stubbed out (the bookkeeping alone, ``--jobs 1``; ``--bookkeeping``, figures
from a one-off script that did the same), the peak rises +9.7 /
+14.2 / +17.6 MB at 500 / 5,000 / 20,000 files: 0.23 kB a file between the last two, about three times the
Python objects ``tracemalloc`` sees (each file's name and families in the report, the run's arrays).

And past the folder's first full group (``python bench/features_memory.py --files 2000,5000 --jobs 2 --layouts
folder``, the same machine): 321.7 / 323.1 MiB at 2,000 / 5,000 files, +0.47 MiB per 1,000 files, inside a single
run's spread of 2-4 MiB and near the bookkeeping's 0.23 kB a file.

Measured last (2026-12-25, AMD EPYC, shared, after the manifest's row groups of 1,024 rows, the report's
files grouped by kind and the slimmer checkpoint parts: ``python bench/features_memory.py --bookkeeping``,
then ``--files 2000,5000 --jobs 2 --layouts folder --bookkeeping``), peak RSS (+ MiB per 1,000 files):

=====================  ============================  ============================  ============================
                       ``--jobs 1``, 500 / 5,000     ``--jobs 2``, 500 / 5,000     ``--jobs 2``, 2,000 / 5,000
=====================  ============================  ============================  ============================
one file               334.5 / 342.8 MiB (+1.85)     312.9 / 327.8 MiB (+3.31)
a folder               338.1 / 346.4 MiB (+1.85)     312.9 / 324.4 MiB (+2.57)     324.3 / 322.4 MiB (-0.64)
bookkeeping            242.8 / 243.0 MiB (+0.03)                                   242.9 / 243.0 MiB (+0.02)
=====================  ============================  ============================  ============================

The bookkeeping is flat: the manifest's batch reader decoded its one row group of every run whole (0.3 kB a
run), the report named every file with its families (0.13 kB a file).  The folder's rise from 500 to 5,000
files is its one group filling up to its 1,024 rows (500 at 500 files: 4.4 MB of values, and the writer's
encoded pages of it); from 2,000 files on, every group is full and the peak stays within a run's spread.

Run::

    python bench/features_memory.py [--files 500,5000] [--jobs 1,2] [--layouts file,folder] [--folder DIR]
                                    [--group-rows K] [--table] [--bookkeeping]
"""
from __future__ import annotations

import argparse
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from _machine import cpu_name  # bench/_machine.py (bench/ is the script's folder, first on sys.path)

#: Runs ``planetvib features`` (or the in-memory table) in this process and prints its own peak RSS.
CHILD = r"""
import resource, sys, time
t = time.perf_counter()
mode, args = sys.argv[1], sys.argv[2:]
if mode == "table":
    from planetvib.features import feature_table, save_features
    df, rep = feature_table([args[0]], progress=False)
    save_features(df, args[1])
    rc = 0
elif mode == "groups":
    from planetvib.features import write_feature_table
    rep = write_feature_table([args[0]], args[1], progress=False, rows_per_row_group=int(args[2]), jobs=int(args[3]))
    rc = 0
elif mode == "bookkeeping":
    import planetvib.features._table as T
    shape = T._Saved(n_rows=1, families={"computed": ["time"], "skipped": {}}, features=("acc.rms",),
                     columns=("file", "window", "t_start_s", "acc.rms"))
    T._one = lambda task: (shape, "", [])          # no file read, no part written
    T._stream_parts = lambda files, target, **kw: None  # no table written
    rep = T.write_feature_table([args[0]], args[1], progress=False, layout="folder", jobs=1,
                                checkpoint=args[1] + ".parts")
    rc = 0
else:
    from planetvib.cli.main import main
    rc = main(args)
wall = time.perf_counter() - t
hwm = next(int(l.split()[1]) for l in open("/proc/self/status") if l.startswith("VmHWM:"))
print("BENCH", rc, wall, hwm, resource.getrusage(resource.RUSAGE_SELF).ru_maxrss)
"""


def make_source(folder: Path, *, distinct: int, duration_s: float, speed_rad_s: float) -> Path:
    """A real dataset of ``distinct`` runs (two levels, ``distinct // 2`` seeds each)."""
    from planetvib.data import DatasetSpec, generate_dataset

    spec = DatasetSpec(eccentricities_um=(0.0, 40.0), speeds_rad_s=(speed_rad_s,), seeds=max(1, distinct // 2),
                       duration_s=duration_s, transient_s=0.05)
    rep = generate_dataset(folder, spec, progress=False)
    if rep.failed:
        raise SystemExit(f"the source dataset failed: {rep.summary()}")
    return folder


def make_dataset(source: Path, folder: Path, n: int) -> Path:
    """A dataset folder of ``n`` runs: links to the source's recordings, a manifest row each."""
    import numpy as np

    from planetvib import vocab
    from planetvib.data import read_manifest
    from planetvib.data._dataset import RUNS_DIR, write_manifest

    rows = read_manifest(source)
    rows = rows[rows[vocab.MANIFEST_STATUS] == "done"].reset_index(drop=True)
    big = rows.iloc[np.arange(n) % len(rows)].reset_index(drop=True)
    ids = [f"{rid}-{i:06d}" for i, rid in enumerate(big[vocab.MANIFEST_RUN_ID])]
    (folder / RUNS_DIR).mkdir(parents=True)
    for new, old in zip(ids, big[vocab.MANIFEST_FILE]):
        os.symlink((source / old).resolve(), folder / RUNS_DIR / f"{new}.mcap")
    big[vocab.MANIFEST_RUN_ID] = ids
    big[vocab.LABEL_SCENARIO_HASH] = ids
    big[vocab.MANIFEST_FILE] = [f"{RUNS_DIR}/{x}.mcap" for x in ids]
    write_manifest(folder, big.to_dict(orient="records"))
    return folder


def measure(mode: str, args: list[str], out: Path) -> tuple[int, float, float]:
    """Run the child: (rows written to ``out``, a file or a folder of them; wall s; the process's peak RSS in
    MiB)."""
    import pyarrow.dataset as ds

    p = subprocess.run([sys.executable, "-c", CHILD, mode, *args], capture_output=True, text=True)
    line = [x for x in p.stdout.splitlines() if x.startswith("BENCH ")]
    if p.returncode != 0 or not line or line[-1].split()[1] != "0":
        raise SystemExit(f"failed: {mode} {' '.join(args)}\n{p.stdout}\n{p.stderr}")
    _, _, wall, hwm_kb, _ = line[-1].split()
    if mode == "bookkeeping":                        # nothing written
        return 0, float(wall), int(hwm_kb) / 1024.0
    return ds.dataset(out, format="parquet").count_rows(), float(wall), int(hwm_kb) / 1024.0


def plan(ds: Path, tmp: Path, n: int, jobs: list[int], group_rows: int | None, table: bool,
         layouts: list[str], bookkeeping: bool = False) -> list:
    """The measurements of one dataset: (name, child mode, child arguments, output)."""
    runs = []
    for layout in layouts:
        for j in jobs:
            out = tmp / f"f{n}-{j}{'.parquet' if layout == 'file' else ''}"
            runs.append((f"{layout}, jobs {j}", "cli",
                         ["features", str(ds), "-o", f"{out}{os.sep * (layout == 'folder')}", "--quiet", "--jobs",
                          str(j)], out))
    if group_rows:
        out = tmp / f"g{n}.parquet"
        runs.append((f"groups of {group_rows}", "groups", [str(ds), str(out), str(group_rows), str(max(jobs))], out))
    if table:
        out = tmp / f"t{n}.parquet"
        runs.append(("table", "table", [str(ds), str(out)], out))
    if bookkeeping:
        out = tmp / f"b{n}"
        runs.append(("bookkeeping", "bookkeeping", [str(ds), str(out)], out))
    return runs


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--files", default="500,5000", help="numbers of files, comma list")
    ap.add_argument("--jobs", default="1,2", help="worker counts, comma list")
    ap.add_argument("--distinct", type=int, default=4, help="distinct recordings the datasets link to")
    ap.add_argument("--duration", type=float, default=0.2,
                    help="s of each recording (at least one 4-revolution window: 0.14 s at 400 rad/s)")
    ap.add_argument("--speed", type=float, default=400.0, help="nominal input speed of the runs, rad/s")
    ap.add_argument("--folder", help="where to build the datasets (default the system's temporary folder)")
    ap.add_argument("--group-rows", type=int, help="also write_feature_table (the most --jobs) with row groups of "
                                                   "this many rows, so that a group is full before the smallest N")
    ap.add_argument("--table", action="store_true", help="also the in-memory feature_table (jobs 1)")
    ap.add_argument("--bookkeeping", action="store_true",
                    help="also write_feature_table with the extraction and the writing stubbed out (jobs 1): the "
                         "parent's bookkeeping alone")
    ap.add_argument("--layouts", default="file,folder",
                    help="the outputs of planetvib features, comma list: file (-o F.parquet), folder (-o DIR/)")
    args = ap.parse_args(argv)
    layouts = [x for x in args.layouts.split(",") if x]
    if not layouts or set(layouts) - {"file", "folder"}:
        ap.error(f"--layouts: got {args.layouts!r}, expected a comma list of file, folder")
    counts = [int(x) for x in args.files.split(",")]
    jobs = [int(x) for x in args.jobs.split(",")]
    print(f"CPU: {cpu_name()}; python {platform.python_version()}")
    with tempfile.TemporaryDirectory(prefix="pv-mem-", dir=args.folder) as tmp:
        tmp = Path(tmp)
        source = make_source(tmp / "source", distinct=args.distinct, duration_s=args.duration,
                             speed_rad_s=args.speed)
        # numba's cache warmed (and the rows checked) before any figure: a compilation would count in a peak
        rows, _, _ = measure("cli", ["features", str(source), "-o", str(tmp / "warm.parquet"), "--quiet"],
                             tmp / "warm.parquet")
        print(f"each file gives {rows / args.distinct:g} row(s)")
        peaks: dict = {}
        for n in counts:
            ds = make_dataset(source, tmp / f"n{n}", n)
            for name, mode, child_args, out in plan(ds, tmp, n, jobs, args.group_rows, args.table, layouts,
                                                    args.bookkeeping):
                t0 = time.perf_counter()
                rows, wall, peak = measure(mode, child_args, out)
                peaks[(n, name)] = peak
                print(f"{n:6d} files  {name:17s}: parent's peak RSS {peak:8.1f} MiB, {wall:7.1f} s, {rows} rows "
                      f"(process {time.perf_counter() - t0:.1f} s)", flush=True)
                for q in (out, Path(f"{out}.parts")):
                    if q.is_dir():
                        shutil.rmtree(q)
                    elif q.exists():
                        q.unlink()
        lo, hi = min(counts), max(counts)
        if hi > lo:
            for name in dict.fromkeys(k for _, k in peaks):
                g = (peaks[(hi, name)] - peaks[(lo, name)]) / (hi - lo) * 1000
                print(f"{name:17s}: peak RSS {peaks[(lo, name)]:.1f} MiB at {lo} files, {peaks[(hi, name)]:.1f} MiB "
                      f"at {hi}: {g:+.2f} MiB per 1,000 files")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
