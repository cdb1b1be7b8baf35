"""``planetvib features``: condition features of recordings or datasets, one row per window."""
from __future__ import annotations

import argparse
import os
import shutil
from pathlib import Path

from planetvib import vocab
from planetvib.cli._args import _add_extraction_args, _add_read_args, _extraction_options, _kinematics, _read_options
from planetvib.cli._common import _add_jobs, _nothing_readable, _scheduler_address, command
from planetvib.cli._flags import FLAGS, _flags_in_text
from planetvib.errors import ConfigError


def add_parser(sub) -> None:
    """``features INPUTS... -o FEATURES.parquet``: its flags and help."""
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
    fe.add_argument("-o", "--output", required=True, metavar="FEATURES.parquet",
                    help="the feature table to write: one parquet file, or, for a path that ends with / (or a "
                         "feature folder already there), a folder of them, part-00000.parquet on, that pandas, "
                         "pyarrow, dask, train and evaluate read as one table. A file's writing takes memory "
                         "that grows as the square root of the windows (about 15 MB at 5,000); a folder's does "
                         "not grow: use one for tens of thousands of runs")
    fe.add_argument("--labels", metavar="LABELS.csv",
                    help="a CSV with a 'file' column (path, base name or glob) and label columns")
    _add_extraction_args(fe)
    _add_read_args(fe)
    _add_jobs(fe)
    fe.add_argument("--scheduler", type=_scheduler_address, metavar="tcp://HOST:PORT",
                    help="run on a dask.distributed cluster")
    fe.add_argument("--quiet", action="store_true", help="no progress bar")


def _feature_output(text: str) -> tuple[Path, bool]:
    """``--output``: a file, or a folder (a path ending with a separator, or a feature folder there), in an
    existing folder, said before any work: ``(path, whether a folder)``."""
    from planetvib.features._table import _output_layout

    p = Path(text)
    parent = p.parent if str(p.parent) else Path(".")
    if not parent.is_dir():
        raise ConfigError("--output", text, "a path in an existing folder", f"{parent} does not exist")
    try:
        as_folder = _output_layout(text, "auto")
    except ConfigError as exc:
        hint = (exc.hint or "").replace("layout='folder'", "a path that ends with / for a folder of parquet files")
        raise ConfigError("--output", text, exc.expected, hint or None) from None
    return p, as_folder


@command("features")
def _cmd_features(args) -> int:
    import numpy as np
    import pyarrow.parquet as pq

    from planetvib.features import write_feature_table
    from planetvib.features._table import is_feature_folder_file
    out, as_folder = _feature_output(args.output)
    if args.labels and not Path(args.labels).is_file():
        raise ConfigError("--labels", args.labels, "an existing CSV file with a 'file' column")
    opts = _extraction_options(args)
    kin = _kinematics(args)
    if kin is not None:
        opts["kinematics"] = kin
    # each file's rows are kept here as they come: a killed run started again resumes
    parts = out.parent / f".{out.name}.parts"
    # written as it grows, on bounded memory; its attrs["extraction"] says what scoring must do again to get the
    # same features (features._table.extraction_attrs)
    rep = write_feature_table(args.inputs, out, jobs=args.jobs, scheduler=args.scheduler, progress=not args.quiet,
                              labels=args.labels, read_options=_read_options(args), checkpoint=parts,
                              write_empty=False, layout="folder" if as_folder else "file", **opts)
    summary = _flags_in_text(rep.summary(), FLAGS["features"])
    if rep.n_ok == 0 and len(rep.skipped) == 1:
        # one file, skipped: its reason goes into the error line alone, not twice
        print(summary.splitlines()[0])
        raise _nothing_readable(args.inputs, rep)
    print(summary)
    if rep.n_ok == 0:
        raise _nothing_readable(args.inputs, rep, shown=True)
    shutil.rmtree(parts, ignore_errors=True)
    files = sorted(q for q in out.iterdir() if is_feature_folder_file(q.name)) if as_folder else [out]
    schema = pq.read_schema(files[0])
    n_features = sum(vocab.is_feature_column(f.name, np.dtype(f.type.to_pandas_dtype())) for f in schema)
    where = f"{out}{os.sep} ({len(files)} parquet file{'s' * (len(files) != 1)})" if as_folder else f"{out}"
    print(f"wrote {where}: {rep.n_windows} windows x {n_features} features")
    return 0
