"""The feature table of many recordings, in parallel, and its parquet file.

Parallel work goes through one executor (docs/design.md, "Speed and scale"):
joblib's process pool on one machine, a ``dask.distributed`` cluster when a
scheduler address is given.  numba's cache is warmed in the parent first, so
that the workers load the compiled kernels instead of each compiling them.

A file that cannot be read or whose features cannot be computed (a
:class:`~planetvib.errors.PlanetvibError`) is skipped and reported with its
reason in the :class:`FeatureReport`; it is never dropped silently.  An
error of any other kind (a bug) is reported the same way, marked as
unexpected, so that one file never takes a whole table down.
"""
from __future__ import annotations

import fnmatch
import itertools
import json
import os
import time
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterable, Mapping

import numpy as np
import pandas as pd

from planetvib.errors import ConfigError, PlanetvibError, RecordingError

from ._extract import FAMILIES, extract_features

__all__ = ["feature_table", "write_feature_table", "save_features", "FeatureReport", "warm_kernels"]

#: Rows (windows) per row group of a table written by :func:`write_feature_table`, at least (whole files
#: go into a group until it has this many): the parent holds one group's rows at once (about 35 MB
#: of ~1,000 float32 features), and the file's footer, which the writer keeps until it closes, has one
#: entry per group and column (with 64 one-window files a group it grew by 26 MB per 1,000 files).
ROWS_PER_ROW_GROUP = 8192
#: Part tables read before they are combined into one chunk per column (a one-window part's ~1,000 column
#: arrays cost about half a megabyte of buffers and metadata).
PARTS_PER_COMBINE = 32
#: A feature run of at least this many files to compute says first about how long it will take (with a progress
#: bar), from the time of its first file.
ESTIMATE_FROM_FILES = 10

MANIFEST = "manifest.parquet"


@dataclass
class FeatureReport:
    """What :func:`feature_table` did, file by file.

    Attributes
    ----------
    n_files : int
        Inputs after expanding dataset folders.
    n_ok : int
        Files whose features are in the table.
    n_windows : int
        Rows of the table.
    skipped : list of (str, str)
        ``(file, reason)`` for every file left out.
    warnings : list of (str, str)
        ``(file, message)`` for every warning raised while processing a file
        (in the workers too).
    families : dict of str to dict
        Per file, ``{"computed": [...], "skipped": {family: reason}}``.
    """

    n_files: int = 0
    n_ok: int = 0
    n_windows: int = 0
    skipped: list[tuple[str, str]] = field(default_factory=list)
    warnings: list[tuple[str, str]] = field(default_factory=list)
    families: dict[str, dict] = field(default_factory=dict)
    unlabelled: list[str] = field(default_factory=list)
    unused_labels: list[str] = field(default_factory=list)
    #: files whose rows came from the checkpoint of an interrupted run
    n_resumed: int = 0

    @property
    def n_skipped(self) -> int:
        return len(self.skipped)

    def summary(self) -> str:
        """One line for the CLI, then one line per skipped file."""
        skipped_fams: dict[str, list] = {}   # family -> [files, first reason]
        nan_lines: dict[str, list] = {}      # feature -> [files, first reason]
        for fam in self.families.values():
            for name, why in fam.get("skipped", {}).items():
                skipped_fams.setdefault(name, [0, why])[0] += 1
            for name, why in (fam.get("nan") or {}).items():
                nan_lines.setdefault(name, [0, why])[0] += 1
        line = (f"features: {self.n_files} files, {self.n_ok} processed ({self.n_windows} windows), "
                f"{self.n_skipped} skipped")
        if self.n_resumed:
            line += f"; {self.n_resumed} of them from the checkpoint of an interrupted run"
        extra = []
        for k, (n, why) in sorted(skipped_fams.items()):
            extra.append(f"  family {k} skipped in {n} file(s): {why}")
        if nan_lines:
            first, (n, why) = next(iter(nan_lines.items()))
            extra.append(f"  {len(nan_lines)} line feature(s) NaN in every window of some files (e.g. {first} "
                         f"in {n} file(s): {why})")
        if self.unlabelled:
            extra.append(f"  {len(self.unlabelled)} file(s) matched no row of the labels: "
                         + ", ".join(self.unlabelled[:5]) + (" ..." if len(self.unlabelled) > 5 else ""))
        if self.unused_labels:
            extra.append(f"  {len(self.unused_labels)} label row(s) matched no file: "
                         + ", ".join(self.unused_labels[:5]) + (" ..." if len(self.unused_labels) > 5 else ""))
        return "\n".join([line] + [f"  skipped {f}: {why}" for f, why in self.skipped] + extra)

    def to_dict(self) -> dict:
        return {"n_files": self.n_files, "n_ok": self.n_ok, "n_windows": self.n_windows,
                "n_skipped": self.n_skipped, "skipped": [list(s) for s in self.skipped],
                "warnings": [list(w) for w in self.warnings], "families": self.families,
                "unlabelled": list(self.unlabelled), "unused_labels": list(self.unused_labels),
                "n_resumed": self.n_resumed}


# --- the checkpoint of a long run --------------------------------------------------


def _task_key(file: str, labels: dict, options: Mapping, read_options: Mapping) -> str | None:
    """What a file's rows depend on: the file (path, size, modification time),
    its labels, the options and planetvib's version.  None if the file cannot
    be stat'ed (it is then always read, and reported if unreadable)."""
    import hashlib

    from planetvib import __version__
    try:
        st = os.stat(file)
    except OSError:
        return None
    text = repr((os.path.abspath(file), st.st_size, st.st_mtime_ns, sorted(labels.items(), key=lambda kv: kv[0]),
                 sorted(options.items()), sorted(read_options.items()), __version__))
    return hashlib.sha256(text.encode()).hexdigest()[:24]


def _save_part(folder: Path, key: str, df: pd.DataFrame, ws: list[str]) -> None:
    """One file's rows into the checkpoint folder (atomically; a failure only costs the resume)."""
    import pyarrow.parquet as pq

    from planetvib._io import atomic_path

    # the attrs go into the file's metadata by hand: pandas deep-copies a frame's attrs on every column
    # access, which made writing a part with its ~1,000 feature names cost seconds
    attrs = {**df.attrs, "warnings": list(ws)}
    table = _arrow_table(df).replace_schema_metadata(_attrs_metadata(attrs))
    try:
        folder.mkdir(exist_ok=True)
        with atomic_path(folder / f"{key}.parquet") as tmp:
            pq.write_table(table, tmp)
    except OSError as exc:
        warnings.warn(f"checkpoint {folder}: {exc}; an interrupted run would start over", stacklevel=3)


def _attrs_metadata(attrs: dict) -> dict:
    """A frame's ``attrs`` as parquet schema metadata, under the key ``pandas.read_parquet`` restores them from."""
    return {b"PANDAS_ATTRS": json.dumps(attrs).encode()}


def _arrow_table(df: pd.DataFrame):
    """``df`` as a pyarrow Table, its numeric columns a block per dtype (pyarrow's ``from_pandas`` took 0.09 s
    for a window table's ~1,000 columns, this 0.01 s); the others through pyarrow's pandas conversion.
    ``pandas.read_parquet`` gives the same frame back (``tests/test_feature_stream.py``)."""
    import pyarrow as pa

    arrays: list = [None] * df.shape[1]
    groups: dict = {}
    attrs, df.attrs = df.attrs, {}            # every iloc would deep-copy them
    try:
        for j, dt in enumerate(df.dtypes):
            if isinstance(dt, np.dtype) and dt.kind in "fiu":
                groups.setdefault(dt, []).append(j)
            else:
                arrays[j] = pa.Array.from_pandas(df.iloc[:, j])
        for dt, idx in groups.items():
            block = np.ascontiguousarray(df.iloc[:, idx].to_numpy(dtype=dt).T)
            for k, j in enumerate(idx):
                arrays[j] = pa.array(block[k])
    finally:
        df.attrs = attrs
    return pa.Table.from_arrays(arrays, names=[str(c) for c in df.columns])


def _load_part(folder: Path, key: str):
    """The rows of a file from the checkpoint as ``(df, "", warnings)``, or None."""
    path = folder / f"{key}.parquet"
    if not path.is_file():
        return None
    try:
        df = pd.read_parquet(path)
    except Exception:  # a damaged part is recomputed
        return None
    ws = list(df.attrs.pop("warnings", []))
    return df, "", ws


def warm_kernels() -> None:
    """Compile (or load from numba's cache) every kernel of the stage, with the dtypes it uses.

    Runs :func:`extract_features` once on a small synthetic recording with
    kinematics and a tachometer, so that every kernel meets the float32 and
    float64 arrays of a real run.  Call it in the parent before starting
    workers: they then load the kernels from the on-disk cache instead of
    each compiling them.
    """
    from types import SimpleNamespace

    fs, speed = 4096.0, 2 * np.pi * 20.0
    t = np.arange(int(1.5 * fs)) / fs
    x = np.cos(2 * np.pi * 300.0 * t) + 0.1 * np.sin(2 * np.pi * 37.0 * t)
    rec = SimpleNamespace(
        path=Path("warm-up"), sample_rate=fs, channels=["a"], units=[""], samples=x[:, None],
        tacho=np.where(np.mod(speed * t / (2 * np.pi), 1.0) < 0.05, 5.0, 0.0), tacho_rate=fs,
        labels={"mesh_hz": 300.0, "carrier_hz": 10.0, "planet_a_hz": 27.0, "speed_rad_s": speed})
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        extract_features(rec, window_revs=4, sidebands=1, harmonics=1)
        extract_features(SimpleNamespace(**{**vars(rec), "labels": {}}), window_s=0.5)


# --- inputs ---------------------------------------------------------------------


def _known_suffixes() -> tuple[str, ...]:
    try:
        from planetvib.data import RECORDING_SUFFIXES

        return tuple(RECORDING_SUFFIXES)
    except (ImportError, AttributeError):  # the reader table is data's; fall back to ours
        return (".mcap",)


#: manifest columns that describe the run's file, not the run: not carried as labels
_MANIFEST_ONLY = ("status", "error", "bytes")


def _expand(paths: Iterable[Any]) -> list[tuple[str, dict, str]]:
    """(file, labels, reason to skip or "") for every input, dataset folders expanded.

    A dataset folder's manifest gives its files and their labels; a run the
    manifest does not mark done is listed with the reason it is skipped.
    """
    out: list[tuple[str, dict, str]] = []
    if isinstance(paths, (str, os.PathLike)):
        paths = [paths]
    for p in paths:
        p = Path(os.fspath(p))
        if not p.is_dir():
            out.append((str(p), {}, ""))
            continue
        manifest = p / MANIFEST
        if manifest.is_file():
            try:
                table = pd.read_parquet(manifest)
            except Exception as exc:  # pyarrow raises several types for a damaged file
                raise RecordingError(manifest, f"unreadable dataset manifest: {exc}") from None
            if "file" not in table.columns:
                raise RecordingError(manifest, "the manifest has no 'file' column")
            for row in table.to_dict(orient="records"):
                f = Path(str(row.pop("file")))
                if not f.is_absolute():
                    f = p / f
                status = row.get("status")
                reason = "" if status in (None, "done") else f"the manifest says status {status!r}"
                if row.get("error"):
                    reason += f" ({row['error']})"
                labels = {k: v for k, v in row.items() if k not in _MANIFEST_ONLY and not _missing(v)}
                out.append((str(f), labels, reason))
            continue
        suffixes = _known_suffixes()
        found = sorted(q for folder in (p, p / "runs") if folder.is_dir() for q in folder.iterdir()
                       if q.is_file() and q.suffix.lower() in suffixes)
        if not found:
            raise RecordingError(p, f"is a folder with no {MANIFEST} and no recordings ({', '.join(suffixes)})")
        out += [(str(q), {}, "") for q in found]
    return out


def _missing(v: Any) -> bool:
    try:
        return v is None or (isinstance(v, float) and np.isnan(v))
    except TypeError:
        return False


def _user_labels(labels: Any) -> list[tuple[str, dict]] | None:
    """Rows of a labels table (DataFrame, CSV path or mapping) as (pattern, labels)."""
    if labels is None:
        return None
    if isinstance(labels, Mapping):
        return [(str(k), dict(v)) for k, v in labels.items()]
    if isinstance(labels, (str, os.PathLike)):
        try:
            labels = pd.read_csv(labels)
        except (OSError, ValueError) as exc:
            raise ConfigError("labels", str(labels), "a readable CSV with a 'file' column", hint=str(exc)) from None
    if not isinstance(labels, pd.DataFrame) or "file" not in labels.columns:
        raise ConfigError("labels", type(labels).__name__, "a DataFrame or CSV with a 'file' column, or a mapping "
                                                           "file -> labels")
    rows = []
    for row in labels.to_dict(orient="records"):
        pattern = str(row.pop("file"))
        rows.append((pattern, {k: v for k, v in row.items() if not _missing(v)}))
    return rows


def _match(rows: list[tuple[str, dict]] | None, file: str, used: set | None = None) -> dict:
    """Labels for a file: an exact path, then the base name, then a glob on
    either; the matching pattern is added to ``used``."""
    if not rows:
        return {}
    p = Path(file)
    for test in (lambda pat: Path(pat) == p or os.path.abspath(pat) == os.path.abspath(file),
                 lambda pat: pat == p.name,
                 lambda pat: fnmatch.fnmatch(file, pat) or fnmatch.fnmatch(p.name, pat)):
        for pattern, lab in rows:
            if test(pattern):
                if used is not None:
                    used.add(pattern)
                return lab
    return {}


# --- one file ---------------------------------------------------------------------


def _one(task):
    """Read and extract one file in a worker: (df or None, reason, warnings).

    ``task`` is ``(index, file, labels, options, read_options)``; top level,
    so that the process pool can pickle it.
    """
    _, file, extra, options, read_options = task
    from planetvib.data import read_recording as read

    with warnings.catch_warnings(record=True) as ws:
        warnings.simplefilter("always")
        try:
            rec = read(file, **read_options)
            df = extract_features(rec, labels=extra, **options)
        except RecordingError as exc:
            # the report names the file already
            return None, exc.problem if exc.path == str(file) else str(exc), [str(w.message) for w in ws]
        except PlanetvibError as exc:
            return None, str(exc), [str(w.message) for w in ws]
    return df, "", [str(w.message) for w in ws]


# --- the table ---------------------------------------------------------------------


def feature_table(
    paths: Iterable[str | os.PathLike] | str | os.PathLike,
    *,
    jobs: int = 1,
    scheduler: str | None = None,
    progress: bool = True,
    labels=None,
    read_options: Mapping[str, Any] | None = None,
    checkpoint: str | os.PathLike | None = None,
    **options,
) -> tuple[pd.DataFrame, FeatureReport]:
    """Features of many recordings, one row per window, in parallel.

    Parameters
    ----------
    paths : path or iterable of paths
        Recording files, and dataset folders: a folder with
        ``manifest.parquet`` gives the files it lists and their labels; one
        without gives the recordings directly in it and in ``runs/``.
    jobs : int
        Worker processes (>= 1; 1 works in this process).  The executor is
        the one dataset generation uses (``planetvib._executor.run_tasks``:
        joblib's process pool).
    scheduler : str, optional
        Address of a ``dask.distributed`` scheduler (``tcp://host:8786``):
        the work goes to that cluster through joblib's dask backend
        (``pip install 'planetvib[dask]'``).
    progress : bool
        Show a progress bar (tqdm) over files.
    labels : DataFrame, str or mapping, optional
        A user's labels: a table (or CSV) with a ``file`` column (path, base
        name or glob) and label columns, or ``{file: {label: value}}``.  They
        update the manifest's and the recording's labels.
    read_options : mapping, optional
        Keyword arguments for ``planetvib.data.read_recording`` (for foreign
        files: ``sample_rate``, ``channels``, ``columns``, ``speed_rad_s``,
        ...).
    checkpoint : path, optional
        A folder that keeps each file's rows as they are computed (one
        parquet file per recording, written atomically, keyed by the file's
        path, size and modification time, its labels, the options and
        planetvib's version).  A run that was killed and is started again
        with the same folder reads the rows it had and computes only the
        rest; the table is the same as that of an uninterrupted run.  The
        caller removes the folder once the table is saved (``planetvib
        features`` keeps it beside its output as ``.<name>.parts``).
    **options
        Passed to :func:`extract_features` (``kinematics``, ``window_revs``,
        ``window_s``, ``sidebands``, ``channels``, ...).

    Returns
    -------
    table : pandas.DataFrame
        The rows of every processed file, in input order; columns as
        :func:`extract_features` (a column missing in a file is NaN there).
        ``attrs["families"]`` has the families computed in any file and
        those skipped in some, ``attrs["report"]`` the report as a dict.
    report : FeatureReport
        Files processed and skipped (with reasons), warnings, families.

    Raises
    ------
    ConfigError
        If ``scheduler`` is given but ``distributed`` is not installed, or an
        option is invalid.
    """
    tasks, report = _plan(paths, labels=labels, options=options, jobs=jobs, scheduler=scheduler)
    frames: dict[int, pd.DataFrame] = {}
    metas = _run(tasks, report, jobs=jobs, scheduler=scheduler, progress=progress, read_options=read_options,
                 options=options, checkpoint=checkpoint, keep=lambda i, df, key: frames.__setitem__(i, df))
    order = _collect(tasks, metas, report)
    feature_cols = _feature_order([metas[i] for i in order])
    if order:
        parts = [frames[i] for i in order]
        for f in parts:
            f.attrs = {}
        table = pd.concat(parts, ignore_index=True, sort=False)
        # file, window, start, then every label column, then the features
        first = [c for c in table.columns if c not in feature_cols]
        table = table[first + [c for c in feature_cols if c in table.columns]]
    else:
        table = _empty_table()
    table.attrs = _table_attrs(metas, order, report)
    return table, report


def write_feature_table(
    paths,
    path: str | os.PathLike,
    *,
    jobs: int = 1,
    scheduler: str | None = None,
    progress: bool = True,
    labels=None,
    read_options: Mapping[str, Any] | None = None,
    checkpoint: str | os.PathLike | None = None,
    rows_per_row_group: int = ROWS_PER_ROW_GROUP,
    attrs: Mapping[str, Any] | None = None,
    write_empty: bool = True,
    **options,
) -> "FeatureReport":
    """The table of :func:`feature_table`, written to one parquet file as it grows, on bounded memory.

    Each file's rows go to the checkpoint folder as they are computed (one
    parquet file per recording, as :func:`feature_table`'s ``checkpoint``);
    the parent keeps only what it reports (reasons, warnings, families,
    column names).  At the end the parts are streamed, in input order, into
    one parquet file through :class:`pyarrow.parquet.ParquetWriter`, a row
    group of whole files holding at least ``rows_per_row_group`` rows, under the union of their
    columns (a column a file lacks is null there), written to a temporary
    name and renamed into place.  The parent's memory so holds one row group,
    whatever the number of files.  ``pandas.read_parquet(path)`` gives the
    table :func:`feature_table` returns, ``attrs`` included.

    Parameters
    ----------
    paths, jobs, scheduler, progress, labels, read_options, **options
        As :func:`feature_table`.
    path : str or os.PathLike
        The parquet file to write; its folder must exist.
    checkpoint : path, optional
        The folder of the parts, kept for a resumed run (``planetvib
        features`` keeps it beside its output); default a temporary folder
        beside ``path``, removed once the table is written.
    rows_per_row_group : int
        >= 1 (:data:`ROWS_PER_ROW_GROUP`).
    attrs : mapping, optional
        Added to the table's ``attrs`` (``planetvib features`` stores the
        extraction options there, for scoring).
    write_empty : bool
        Write the file when no input gave rows (a table without rows); False
        leaves ``path`` untouched then.

    Returns
    -------
    FeatureReport
    """
    import shutil

    target = Path(os.fspath(path))
    folder = target.parent if str(target.parent) else Path(".")
    if not folder.is_dir():
        raise ConfigError("path", str(target), "a file in an existing folder", hint=f"create {folder} first")
    if isinstance(rows_per_row_group, bool) or not isinstance(rows_per_row_group, int) or rows_per_row_group < 1:
        raise ConfigError("rows_per_row_group", rows_per_row_group, "an integer >= 1")
    tasks, report = _plan(paths, labels=labels, options=options, jobs=jobs, scheduler=scheduler)
    own = checkpoint is None
    parts = folder / f".{target.name}.parts-{os.getpid()}" if own else Path(os.fspath(checkpoint))
    parts.mkdir(exist_ok=True)
    unkeyed: dict[int, str] = {}                       # a file that could not be stat'ed has no checkpoint key

    def keep(i, df, key):
        if key is None:                                # _run saved the keyed ones as its checkpoint
            unkeyed[i] = f"unkeyed-{i}"
            _save_part(parts, unkeyed[i], df, [])

    try:
        metas = _run(tasks, report, jobs=jobs, scheduler=scheduler, progress=progress, read_options=read_options,
                     options=options, checkpoint=parts, keep=keep)
        order = _collect(tasks, metas, report)
        files = [parts / f"{metas[i].key or unkeyed[i]}.parquet" for i in order]
        if files or write_empty:
            _stream_parts(files, target, feature_cols=_feature_order([metas[i] for i in order]),
                          attrs={**_table_attrs(metas, order, report), **dict(attrs or {})},
                          rows_per_group=rows_per_row_group)
    finally:
        if own:
            shutil.rmtree(parts, ignore_errors=True)
        else:
            for name in unkeyed.values():
                (parts / f"{name}.parquet").unlink(missing_ok=True)
    return report


def _stream_parts(files: list[Path], target: Path, *, feature_cols: list[str], attrs: dict,
                  rows_per_group: int) -> None:
    """Concatenate the part files into ``target`` a row group at a time, under the union of their columns."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    from planetvib._io import atomic_path

    if not files:
        table = _empty_table()
        table.attrs = attrs
        with atomic_path(target) as tmp:
            table.to_parquet(tmp, index=False)
        return
    # one schema at a time: the parent never holds every file's schema
    unified, last = None, None
    for f in files:
        sch = pq.read_schema(f).remove_metadata()
        if last is not None and sch.equals(last):
            continue
        unified = sch if unified is None else pa.unify_schemas([unified, sch], promote_options="permissive")
        last = sch
    names = [n for n in unified.names if n not in set(feature_cols)] + [n for n in feature_cols if n in unified.names]
    schema = pa.schema([unified.field(n) for n in names], metadata=_attrs_metadata(attrs))
    with atomic_path(target) as tmp:
        with pq.ParquetWriter(tmp, schema) as writer:
            group, pending = None, []
            for f in files:
                pending.append(_conform(pq.read_table(f), schema))
                if len(pending) >= PARTS_PER_COMBINE:
                    # many one-window tables cost far more than their values: one chunk per column instead
                    group, pending = pa.concat_tables(([group] if group else []) + pending).combine_chunks(), []
                if (len(group) if group else 0) + sum(len(t) for t in pending) >= rows_per_group:
                    group, pending = pa.concat_tables(([group] if group else []) + pending), []
                    writer.write_table(group, row_group_size=len(group))
                    group = None
            if group is not None or pending:
                group = pa.concat_tables(([group] if group else []) + pending)
                writer.write_table(group, row_group_size=len(group))


def _conform(table, schema):
    """``table`` with every column of ``schema``, in its order and types (nulls for the columns it lacks)."""
    import pyarrow as pa

    cols = []
    have = set(table.column_names)
    for f in schema:
        if f.name in have:
            cols.append(table.column(f.name).cast(f.type))
        else:
            cols.append(pa.nulls(len(table), type=f.type))
    return pa.Table.from_arrays(cols, schema=schema)


def _empty_table() -> pd.DataFrame:
    return pd.DataFrame({"file": pd.Series(dtype=str), "window": pd.Series(dtype=np.int64),
                         "t_start_s": pd.Series(dtype=np.float64)})


def _plan(paths, *, labels, options, jobs, scheduler) -> tuple[list, "FeatureReport"]:
    """Check the options, expand the inputs and match the user's labels: the tasks ``(file, labels)``."""
    bad = set(options) - {"kinematics", "window_revs", "window_s", "sidebands", "channels", "harmonics",
                          "bands_hz", "samples_per_rev"}
    if bad:
        raise ConfigError("options", sorted(bad), "options of extract_features")
    if isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1:
        raise ConfigError("jobs", jobs, "an integer >= 1 (worker processes)")
    if scheduler is not None:
        try:
            import distributed  # noqa: F401 - only to say what is missing before any work starts
        except ImportError:
            raise ConfigError("scheduler", scheduler, "a dask.distributed scheduler address, with distributed "
                              "installed", hint="pip install 'planetvib[dask]'") from None
    user = _user_labels(labels)
    items = _expand(paths)
    report = FeatureReport(n_files=len(items))
    tasks = []
    used: set[str] = set()
    for f, lab, reason in items:
        if reason:
            report.skipped.append((f, reason))
        else:
            mine = _match(user, f, used)
            if user is not None and not mine:
                report.unlabelled.append(f)
            tasks.append((f, {**lab, **mine}))
    if user is not None:
        report.unused_labels = [pat for pat, _ in user if pat not in used]
    return tasks, report


@dataclass
class _Meta:
    """What the parent keeps of one file's result: never its rows (they go to ``keep`` or the checkpoint)."""

    reason: str
    warnings: list
    ok: bool = False
    families: dict = field(default_factory=dict)
    features: list = field(default_factory=list)
    columns: list = field(default_factory=list)
    n_rows: int = 0
    key: str | None = None

    @classmethod
    def of(cls, df, reason, ws, key=None) -> "_Meta":
        if df is None:
            return cls(reason=reason, warnings=list(ws), key=key)
        return cls(reason="", warnings=list(ws), ok=True, families=dict(df.attrs.get("families", {})),
                   features=list(df.attrs.get("features", [])), columns=[str(c) for c in df.columns],
                   n_rows=len(df), key=key)


def _run(tasks, report, *, jobs, scheduler, progress, read_options, options, checkpoint, keep) -> list:
    """Compute (or resume) every task; each file's rows go to ``keep(index, df, key)`` (``key`` its checkpoint
    part's name, None when the file has none); returns a :class:`_Meta` each."""
    from planetvib._executor import TaskFailure, run_tasks, say_estimate

    if jobs > 1 or scheduler is not None:
        warm_kernels()  # compile once here; the workers load the kernels from numba's cache
    read_options = dict(read_options or {})
    metas: list = [None] * len(tasks)
    parts = Path(os.fspath(checkpoint)) if checkpoint is not None else None
    keys = [_task_key(f, lab, options, read_options) if parts is not None else None for f, lab in tasks]
    work = []
    seen: dict = {}
    for i, (f, lab) in enumerate(tasks):
        done = _load_part(parts, keys[i]) if keys[i] is not None else None
        if done is not None:
            metas[i] = _share(_Meta.of(*done, key=keys[i]), seen)
            keep(i, done[0], keys[i])
            report.n_resumed += 1
        else:
            work.append((i, f, lab, options, read_options))
    first = []
    if progress and len(work) >= ESTIMATE_FROM_FILES:
        # the first file in this process, timed: how long the rest will take, said before they start
        t0 = time.perf_counter()
        first = [_guarded_one(work[0])]
        first_s = time.perf_counter() - t0
        say_estimate(f"features: {len(work)} files to read", len(work) - 1, first_s,
                     workers=None if scheduler else jobs, basis=f"the first took {first_s:.1f} s")
        work = work[1:]
    results = run_tasks(_one, work, jobs=jobs, scheduler=scheduler, progress=progress, desc="features", unit="file")
    for task, res in itertools.chain(first, results):
        i = task[0]
        if isinstance(res, TaskFailure):
            # not a PlanetvibError: a bug, reported with its type rather than lost
            res = (None, f"unexpected error (please report): {res.message}", [])
        elif res[0] is not None and keys[i] is not None:
            _save_part(parts, keys[i], res[0], res[2])
        metas[i] = _share(_Meta.of(*res, key=keys[i]), seen)
        if res[0] is not None:
            keep(i, res[0], keys[i])
    return metas


def _guarded_one(task):
    """``_one(task)`` as the executor runs it: ``(task, result or TaskFailure)``."""
    from planetvib._executor import guarded
    return guarded(_one, task)


def _share(meta: "_Meta", seen: dict) -> "_Meta":
    """One copy of each list of column names, however many files share it (the parent's memory per
    file is then a few hundred bytes, not the ~1,000 names of a file's features)."""
    for name in ("features", "columns"):
        v = tuple(getattr(meta, name))
        setattr(meta, name, seen.setdefault(v, v))
    if meta.families:
        key = json.dumps(meta.families, sort_keys=True, default=str)
        meta.families = seen.setdefault(key, meta.families)
    return meta


def _collect(tasks, metas, report) -> list[int]:
    """Fill the report from the results; the indices of the files with rows, in input order."""
    order = []
    for i, ((file, _), m) in enumerate(zip(tasks, metas)):
        report.warnings += [(file, w) for w in m.warnings]
        if not m.ok:
            report.skipped.append((file, m.reason))
            continue
        report.n_ok += 1
        report.n_windows += m.n_rows
        report.families[file] = m.families
        order.append(i)
    return order


def _feature_order(metas) -> list[str]:
    cols: dict[str, None] = {}
    for m in metas:
        cols.update(dict.fromkeys(m.features))
    return list(cols)


def _table_attrs(metas, order, report) -> dict:
    computed: set[str] = set()
    skipped_any: dict[str, str] = {}
    for i in order:
        fams = metas[i].families
        computed.update(fams.get("computed", []))
        for k, v in fams.get("skipped", {}).items():
            skipped_any.setdefault(k, v)
    return {"families": {"computed": [f for f in FAMILIES if f in computed], "skipped": skipped_any},
            "report": report.to_dict()}


def save_features(df: pd.DataFrame, path: str | os.PathLike) -> Path:
    """Write a feature table to parquet, atomically.

    The table goes to a temporary file in the target's folder that is then
    synced and renamed over the target (``os.replace``, through
    ``planetvib._io.atomic_path``): a crash leaves either the old file or
    the new one, never half of one.  ``df.attrs`` (families, report) is
    kept in the parquet metadata.

    Parameters
    ----------
    df : pandas.DataFrame
        A feature table (:func:`extract_features`, :func:`feature_table`).
    path : str or os.PathLike
        Target file (``features.parquet``); its folder must exist.

    Returns
    -------
    pathlib.Path
        The path written.

    Raises
    ------
    ConfigError
        If ``df`` is not a DataFrame or the folder does not exist.
    """
    if not isinstance(df, pd.DataFrame):
        raise ConfigError("df", type(df).__name__, "a pandas DataFrame")
    target = Path(os.fspath(path))
    folder = target.parent if str(target.parent) else Path(".")
    if not folder.is_dir():
        raise ConfigError("path", str(target), "a file in an existing folder", hint=f"create {folder} first")
    from planetvib._io import atomic_path

    with atomic_path(target) as tmp:
        df.to_parquet(tmp, index=False)
    return target
