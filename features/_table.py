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

import array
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

#: The writer's memory per column chunk of the file it writes (:func:`write_feature_table`), kept until it
#: closes (the footer's entry of each row group and column): 0.55-0.6 MB more per row group of 701 float64
#: columns, whatever its rows (50 to 2,000), with pyarrow 27's ``ParquetWriter``, about 800 bytes a chunk.
FOOTER_BYTES_PER_COLUMN_CHUNK = 800
#: The parent's memory per value of a row group as it is assembled: a float64 feature in the group's blocks
#: (:class:`_RowGroup`; the few other columns, file name and labels, are a little more, 8.6 bytes a value on
#: average over a window table's ~700 columns).
GROUP_BYTES_PER_VALUE = 8
#: Rows of a chunk of a row group as it is assembled (:class:`_RowGroup`), at most: a block of the features'
#: values (5.5 MB for ~700 float64 features; a smaller group's blocks have its rows), the most rows a merge of
#: the other columns' tables copies at once.
ROWS_PER_CHUNK = 1024
#: Rows of each file of a feature folder (:func:`write_feature_table` with a folder: one row group each), by
#: default: the parent holds one such group as it is assembled (8.6 MB for ~1,000 float64 features) and its
#: file's footer (0.8 kB a column), whatever the table's rows.
FOLDER_FILE_ROWS = 1024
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
    family_kinds : list of dict
        The files grouped by the families computed in them, one entry per
        kind of file in the order of its first file: ``{"families":
        {"computed": [...], "skipped": {family: reason}, ...}, "n_files":
        k, "files": [...]}``, where the kind with the most files has
        ``"files": None`` (every processed file listed under no other kind;
        :meth:`families_of`).  A dataset's files are usually all of one
        kind: the report then holds no name of a processed file.
    unlabelled : list of str
        The files no row of the user's labels matched (with ``labels=``).
    unused_labels : list of str
        The user's label rows (their ``file`` patterns) that matched no file.
    n_resumed : int
        Files whose rows came from the checkpoint of an interrupted run.

    Every list is part of the table's ``attrs["report"]`` (:meth:`to_dict`),
    so it is kept whole.  It grows with the files only by the files that
    need saying: the skipped ones, those with warnings, those of a rarer
    kind (a list of every file's families was ~0.13 kB a file in the
    parent, and as much again in the footer; ``bench/features_memory.py
    --bookkeeping``), while the rows never stay in the parent
    (:func:`write_feature_table`).

    Examples
    --------
    >>> from planetvib.features import FeatureReport
    >>> rep = FeatureReport(n_files=4, n_ok=3, n_windows=6, skipped=[("c.mcap", "holds no whole window")],
    ...                     family_kinds=[{"families": {"computed": ["time"], "skipped": {"mesh": "no kinematics"}},
    ...                                    "n_files": 2, "files": None},
    ...                                   {"families": {"computed": ["time", "mesh"], "skipped": {}},
    ...                                    "n_files": 1, "files": ["d.mcap"]}])
    >>> print(rep.summary())
    features: 4 files, 3 processed (6 windows), 1 skipped
      skipped c.mcap: holds no whole window
      family mesh skipped in 2 file(s): no kinematics
    >>> rep.families_of("d.mcap")["computed"], rep.families_of("a.mcap")["computed"]
    (['time', 'mesh'], ['time'])
    >>> rep.n_skipped, rep.to_dict()["skipped"]
    (1, [['c.mcap', 'holds no whole window']])
    """

    n_files: int = 0
    n_ok: int = 0
    n_windows: int = 0
    skipped: list[tuple[str, str]] = field(default_factory=list)
    warnings: list[tuple[str, str]] = field(default_factory=list)
    family_kinds: list[dict] = field(default_factory=list)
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
        for kind in self.family_kinds:
            fam, n = kind["families"], kind["n_files"]
            for name, why in fam.get("skipped", {}).items():
                skipped_fams.setdefault(name, [0, why])[0] += n
            for name, why in (fam.get("nan") or {}).items():
                nan_lines.setdefault(name, [0, why])[0] += n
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

    def families_of(self, file: str) -> dict | None:
        """The families of a processed file (its kind's, :attr:`family_kinds`); None when no file was processed.

        A file that is not one of the report's processed files gets the most
        common kind's families: the report does not list that kind's files."""
        common = None
        for kind in self.family_kinds:
            if kind["files"] is None:
                common = kind["families"]
            elif file in kind["files"]:
                return kind["families"]
        return common

    def to_dict(self) -> dict:
        return {"n_files": self.n_files, "n_ok": self.n_ok, "n_windows": self.n_windows,
                "n_skipped": self.n_skipped, "skipped": [list(s) for s in self.skipped],
                "warnings": [list(w) for w in self.warnings], "family_kinds": self.family_kinds,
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
    try:
        _write_part(folder, key, df, ws)
    except OSError as exc:
        warnings.warn(f"checkpoint {folder}: {exc}; an interrupted run would start over", stacklevel=3)


def _write_part(folder: Path, key: str, df: pd.DataFrame, ws: list[str]) -> None:
    """One file's rows as ``folder/<key>.parquet``, written atomically (OSError if it cannot be)."""
    import pyarrow.parquet as pq

    from planetvib._io import atomic_path

    # the attrs go into the file's metadata by hand: pandas deep-copies a frame's attrs on every column
    # access, which made writing a part with its ~1,000 feature names cost seconds.  A part is a few rows of
    # ~1,000 columns, so its footer is most of it: no statistics, no dictionary pages, no Arrow schema (which
    # held the attrs a second time), the attrs once in the footer: 0.42 times the size of pyarrow's defaults,
    # written in 0.79 times the time, read as fast, the same frame back (bench/part_files.py)
    attrs = {**df.attrs, "warnings": list(ws)}
    table = _arrow_table(df)
    folder.mkdir(exist_ok=True)
    with atomic_path(folder / f"{key}.parquet") as tmp:
        with pq.ParquetWriter(tmp, table.schema, store_schema=False, write_statistics=False,
                              use_dictionary=False) as writer:
            writer.write_table(table)
            writer.add_key_value_metadata(_attrs_metadata(attrs))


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

    Examples
    --------
    Before a process pool of one's own (:func:`feature_table` with
    ``jobs > 1`` does it itself):

    >>> from planetvib.features import warm_kernels
    >>> warm_kernels()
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


#: Manifest rows read and turned into Python values at a time (the parent never holds every row's labels, nor the
#: manifest's table): a batch's dicts are ~1.1 kB a row of a generated dataset's 20 columns.
MANIFEST_ROWS_PER_SLICE = 128


class _Inputs:
    """Every input file in order, with its labels and a reason to skip it or "": walked as often as needed.

    A dataset folder's manifest gives its files and their labels
    (:class:`_Manifest`: read from its file a batch of rows at a time, at
    every walk, never held whole); a run the manifest does not mark done is
    listed with the reason it is skipped.  A folder without a manifest gives
    the recordings in it and in ``runs/``; any other path is a file.  Every
    manifest's footer is read and every folder listed here, so that a bad
    input is an error before any work starts (a manifest damaged past its
    footer, at the first walk, which reads every row before any file is
    computed).
    """

    def __init__(self, paths: Iterable[Any]):
        if isinstance(paths, (str, os.PathLike)):
            paths = [paths]
        self.sources: list[tuple[Path, Any]] = []   # (folder, _Manifest) | (folder, [files]) | (file, None)
        for p in paths:
            p = Path(os.fspath(p))
            if not p.is_dir():
                self.sources.append((p, None))
            elif (p / MANIFEST).is_file():
                self.sources.append((p, _Manifest(p / MANIFEST)))
            else:
                self.sources.append((p, _recordings_in(p)))
        self.n = sum(1 if src is None else len(src) for _, src in self.sources)

    def __len__(self) -> int:
        return self.n

    def __iter__(self):
        """``(file, labels, reason)`` of every input, in order."""
        for p, src in self.sources:
            if src is None:
                yield str(p), {}, ""
            elif isinstance(src, list):
                for q in src:
                    yield q, {}, ""
            else:
                for row in src:
                    yield _manifest_item(p, row)


class _Manifest:
    """A dataset folder's manifest, read a batch of :data:`MANIFEST_ROWS_PER_SLICE` rows at a time at every walk
    (RecordingError if it is unreadable or has no ``file`` column).

    Its rows come as dicts of Python values, each column's own type (an
    integer column with a null stays integers, where pandas would make it
    floats); :func:`_manifest_item` makes the ``file`` a path.  Read
    through the system allocator:
    pyarrow's default (mimalloc) kept the memory of decoding the text
    columns for the rest of the process (18 MB for a manifest of 5,000 runs
    read whole).  Held whole, the manifest's table was 1.1 MB at 5,000 runs,
    and 2 MB more of the allocator's holes that its freeing never gave back
    (``bench/features_memory.py``): a walk over 5,000 rows from the file
    takes about 0.1 s."""

    def __init__(self, path: Path):
        import pyarrow.parquet as pq

        self.path = path
        try:
            with pq.ParquetFile(path) as pf:
                self.n = pf.metadata.num_rows
                names = pf.schema_arrow.names
        except Exception as exc:  # pyarrow raises several types for a damaged file
            raise RecordingError(path, f"unreadable dataset manifest: {exc}") from None
        if "file" not in names:
            raise RecordingError(path, "the manifest has no 'file' column")

    def __len__(self) -> int:
        return self.n

    def __iter__(self):
        import pyarrow as pa
        import pyarrow.parquet as pq

        own = pa.default_memory_pool()
        try:
            pa.set_memory_pool(pa.system_memory_pool())   # for the reader and each batch it decodes
            try:
                with pq.ParquetFile(self.path, pre_buffer=False) as pf:
                    batches = pf.iter_batches(batch_size=MANIFEST_ROWS_PER_SLICE, use_threads=False,
                                              use_pandas_metadata=False)
                    while (batch := next(batches, None)) is not None:
                        rows = batch.to_pylist()
                        del batch
                        pa.set_memory_pool(own)
                        yield from rows
                        pa.set_memory_pool(pa.system_memory_pool())
            except Exception as exc:  # pyarrow raises several types for a manifest damaged past its footer
                raise RecordingError(self.path, f"unreadable dataset manifest: {exc}") from None
        finally:
            pa.set_memory_pool(own)


def _manifest_item(folder: Path, row: dict) -> tuple[str, dict, str]:
    """``(file, labels, reason to skip or "")`` of one manifest row (a dict of its columns; its file a path, or
    relative to ``folder``), the file as text: :mod:`pathlib` interns every name it parses."""
    f = str(row.pop("file"))
    if not os.path.isabs(f):
        f = os.path.join(folder, f)
    status = row.get("status")
    reason = "" if status in (None, "done") else f"the manifest says status {status!r}"
    if row.get("error"):
        reason += f" ({row['error']})"
    labels = {k: v for k, v in row.items() if k not in _MANIFEST_ONLY and not _missing(v)}
    return f, labels, reason


def _recordings_in(folder: Path) -> list[str]:
    """The recordings of a folder without a manifest, in it and in ``runs/``, sorted (RecordingError if none)."""
    suffixes = _known_suffixes()
    found = sorted(q for sub in (folder, folder / "runs") if sub.is_dir() for q in sub.iterdir()
                   if q.is_file() and q.suffix.lower() in suffixes)
    if not found:
        raise RecordingError(folder, f"is a folder with no {MANIFEST} and no recordings ({', '.join(suffixes)})")
    return [str(q) for q in found]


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


@dataclass(frozen=True)
class _Saved:
    """A file's rows, written by the worker to its part file: what the parent keeps of them."""

    n_rows: int
    families: dict
    features: tuple
    columns: tuple

    @classmethod
    def of(cls, df: pd.DataFrame) -> "_Saved":
        return cls(n_rows=len(df), families=dict(df.attrs.get("families", {})),
                   features=tuple(df.attrs.get("features", [])), columns=tuple(str(c) for c in df.columns))


def _one(task):
    """Read and extract one file in a worker: (rows, reason, warnings), rows a DataFrame, a :class:`_Saved` or
    None.

    ``task`` is ``(index, file, labels, options, read_options, part)``; top
    level, so that the process pool can pickle it.  ``part`` is None (the
    rows come back as a DataFrame) or ``(folder, name, with_warnings)``: the
    worker writes the rows to ``folder/<name>.parquet`` itself and sends back
    only their :class:`_Saved` shape, so that the parent never holds (or
    queues) a file's rows; if it cannot, the DataFrame comes back as without
    ``part``.
    """
    _, file, extra, options, read_options, part = task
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
    messages = [str(w.message) for w in ws]
    if part is not None:
        folder, name, with_warnings = part
        try:
            _write_part(Path(folder), name, df, messages if with_warnings else [])
        except Exception:  # noqa: BLE001 - the parent saves it then, and says what went wrong, as without part
            return df, "", messages
        return _Saved.of(df), "", messages
    return df, "", messages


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
        those skipped in some, ``attrs["report"]`` the report as a dict,
        ``attrs["extraction"]`` the options the features were extracted with
        (:func:`extraction_attrs`: a model trained on the table scores with
        them).
    report : FeatureReport
        Files processed and skipped (with reasons), warnings, families.

    Raises
    ------
    ConfigError
        If ``scheduler`` is given but ``distributed`` is not installed, or an
        option is invalid.

    Examples
    --------
    A folder of two recordings (a second of a synthetic channel each, with a
    label) and a file that is no recording.  Without kinematics only the
    families that need none are computed; windows of 0.5 s:

    >>> import tempfile
    >>> from pathlib import Path
    >>> import numpy as np
    >>> from planetvib.data import write_recording
    >>> from planetvib.features import feature_table
    >>> tmp = tempfile.TemporaryDirectory()
    >>> folder = Path(tmp.name)
    >>> t = np.arange(4096) / 4096.0
    >>> for i, a in enumerate([0.1, 0.3]):
    ...     x = np.cos(2 * np.pi * 300.0 * t) + a * np.sin(2 * np.pi * 37.0 * t)
    ...     _ = write_recording(folder / f"run{i}.mcap", samples=x[:, None], sample_rate=4096.0,
    ...                         channels=["acc"], units=["m/s^2"], labels={"seed": i})
    >>> _ = (folder / "broken.mcap").write_bytes(b"not a recording")
    >>> df, report = feature_table([folder], progress=False, window_s=0.5)
    >>> print(report.summary())
    features: 3 files, 2 processed (4 windows), 1 skipped
      skipped .../broken.mcap: is not an MCAP file: ...
    >>> df["file"] = df["file"].map(lambda f: Path(f).name)
    >>> print(df[["file", "window", "t_start_s", "seed", "acc.rms"]].round(3).to_string())
            file  window  t_start_s  seed  acc.rms
    0  run0.mcap       0        0.0     0    0.711
    1  run0.mcap       1        0.5     0    0.711
    2  run1.mcap       0        0.0     1    0.738
    3  run1.mcap       1        0.5     1    0.738
    >>> df.attrs["families"]["computed"]
    ['time', 'bands', 'spectral', 'envelope']
    >>> tmp.cleanup()
    """
    inputs, user, report = _plan(paths, labels=labels, options=options, jobs=jobs, scheduler=scheduler)
    frames: dict[int, pd.DataFrame] = {}
    results = _run(inputs, user, report, jobs=jobs, scheduler=scheduler, progress=progress,
                   read_options=read_options, options=options, checkpoint=checkpoint,
                   keep=lambda i, df, key: frames.__setitem__(i, df))
    order = _collect(inputs, results, report)
    feature_cols = _feature_order(results, order)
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
    table.attrs = _table_attrs(results, order, report, options)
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
    rows_per_row_group: int | None = None,
    attrs: Mapping[str, Any] | None = None,
    write_empty: bool = True,
    layout: str = "auto",
    **options,
) -> "FeatureReport":
    """The table of :func:`feature_table`, written to one parquet file, or a folder of them, on bounded memory.

    Each file's rows go to the checkpoint folder as they are computed (one
    parquet file per recording, as :func:`feature_table`'s ``checkpoint``),
    written by the worker that computed them (on a dask cluster, whose
    workers may not see this folder, by the parent).  The parent keeps what
    it reports (reasons, warnings, the files of each kind but the most
    common, one copy of each set of column names) and a few bytes a file;
    a dataset's manifest is read from its file a batch of rows at a time,
    and the tasks are made from it as the workers take them.  At the end
    the parts are streamed, in input order, into one parquet file through :class:`pyarrow.parquet.ParquetWriter`, a row group
    of whole files holding at least ``rows_per_row_group`` rows, under the
    union of their columns (a column a file lacks is null there), written to
    a temporary name and renamed into place.  The parent holds one row group
    as it is assembled, and the writer the footer's entry of every group
    and column until it closes (about 0.8 kB each): by default a group has
    about ``10 sqrt(n)`` of the table's ``n`` rows, the size that makes the
    sum of the two least, so that the peak grows as the square root of the
    rows (``_rows_per_group``; with a fixed size it grew as the rows, either
    the group's or the footer's).  One parquet file cannot do better: its
    footer, written last, lists every group and column.

    A folder (``layout="folder"``, or a ``path`` that ends with a separator
    or is a feature folder already) holds the table as a partitioned
    parquet dataset instead: files ``part-00000.parquet``, ``part-00001...``
    of :data:`FOLDER_FILE_ROWS` rows (``rows_per_row_group``), one row group
    each, all under the same schema, each written and closed in turn, the
    folder written under a temporary name and renamed into place.  The
    parent then holds one group and one file's footer whatever the rows:
    its peak does not grow with the files (the bookkeeping is a few tens of
    bytes a file and the report names only the files that need it,
    :class:`FeatureReport`).  ``pandas.read_parquet``,
    ``pyarrow.parquet.read_table`` and ``dask.dataframe.read_parquet`` read
    the folder as one table, in order (``planetvib train`` and ``evaluate``
    take it as they take a file).

    The table's ``attrs`` (families, report, extraction options) go into the
    footer once (the first file's, in a folder); no Arrow schema is stored
    (which would hold them a second time): text columns read back in
    pyarrow as ``string``, not ``large_string``, and ``pandas.read_parquet``
    gives the table :func:`feature_table` returns, ``attrs`` included.
    ``bench/features_memory.py`` measures the parent's peak against the
    number of files, for both layouts.

    Parameters
    ----------
    paths, jobs, scheduler, progress, labels, read_options, **options
        As :func:`feature_table`.
    path : str or os.PathLike
        The parquet file, or the folder, to write; its parent folder must
        exist.  A folder already there must be a feature folder (only
        ``part-*.parquet`` files in it) or empty: it is replaced.
    checkpoint : path, optional
        The folder of the parts, kept for a resumed run (``planetvib
        features`` keeps it beside its output); default a temporary folder
        beside ``path``, removed once the table is written.
    rows_per_row_group : int, optional
        >= 1; default (None) about ``10 sqrt(n)`` for a table of ``n`` rows
        (224 rows for 500, 708 for 5,000, 3,163 for 100,000) in a file, and
        :data:`FOLDER_FILE_ROWS` a file in a folder.
    attrs : mapping, optional
        Added to the table's ``attrs``, over the ones it has (its
        ``extraction`` is :func:`extraction_attrs` of ``options`` already).
    write_empty : bool
        Write the file when no input gave rows (a table without rows); False
        leaves ``path`` untouched then.
    layout : {"auto", "file", "folder"}
        One parquet file, or a folder of them; "auto" (the default): a
        folder when ``path`` ends with a path separator or is a folder.

    Returns
    -------
    FeatureReport

    Examples
    --------
    Two recordings of a second each, their windows of 0.5 s, written to one
    parquet file; it reads back as the table :func:`feature_table` gives:

    >>> import tempfile
    >>> from pathlib import Path
    >>> import numpy as np
    >>> import pandas as pd
    >>> from planetvib.data import write_recording
    >>> from planetvib.features import feature_table, write_feature_table
    >>> tmp = tempfile.TemporaryDirectory()
    >>> folder = Path(tmp.name)
    >>> t = np.arange(4096) / 4096.0
    >>> for i, a in enumerate([0.1, 0.3]):
    ...     x = np.cos(2 * np.pi * 300.0 * t) + a * np.sin(2 * np.pi * 37.0 * t)
    ...     _ = write_recording(folder / f"run{i}.mcap", samples=x[:, None], sample_rate=4096.0,
    ...                         channels=["acc"], units=["m/s^2"], labels={})
    >>> out = folder / "features.parquet"
    >>> report = write_feature_table([folder], out, progress=False, window_s=0.5)
    >>> report.n_ok, report.n_windows
    (2, 4)
    >>> table = pd.read_parquet(out)
    >>> print(table[["window", "acc.rms"]].round(3).to_string())
       window  acc.rms
    0       0    0.711
    1       1    0.711
    2       0    0.738
    3       1    0.738
    >>> table.equals(feature_table([folder], progress=False, window_s=0.5)[0])
    True
    >>> tmp.cleanup()
    """
    import shutil

    as_folder = _output_layout(path, layout)
    target = Path(os.fspath(path))
    folder = target.parent if str(target.parent) else Path(".")
    if not folder.is_dir():
        raise ConfigError("path", str(target), f"a {'folder' if as_folder else 'file'} in an existing folder",
                          hint=f"create {folder} first")
    if rows_per_row_group is not None and (isinstance(rows_per_row_group, bool)
                                           or not isinstance(rows_per_row_group, int) or rows_per_row_group < 1):
        raise ConfigError("rows_per_row_group", rows_per_row_group, "an integer >= 1, or None (chosen from the rows)")
    inputs, user, report = _plan(paths, labels=labels, options=options, jobs=jobs, scheduler=scheduler)
    own = checkpoint is None
    parts = folder / f".{target.name}.parts-{os.getpid()}" if own else Path(os.fspath(checkpoint))
    parts.mkdir(exist_ok=True)
    def keep(i, df, key):
        if key is None:                                # _run saved the keyed ones as its checkpoint
            _save_part(parts, f"unkeyed-{i}", df, [])

    try:
        # local workers write their files' parts themselves: the parent never receives (or queues) rows
        results = _run(inputs, user, report, jobs=jobs, scheduler=scheduler, progress=progress,
                       read_options=read_options, options=options, checkpoint=parts, keep=keep,
                       parts_by_worker=scheduler is None)
        order = _collect(inputs, results, report)
        if order or write_empty:
            # the parts' paths as text: pathlib would intern each name (see _manifest_item)
            files = _Walk(lambda: (os.path.join(parts, f"{results.part_name(i)}.parquet") for i in order),
                          len(order))
            _stream_parts(files, target, feature_cols=_feature_order(results, order),
                          attrs={**_table_attrs(results, order, report, options), **dict(attrs or {})},
                          rows_per_group=rows_per_row_group or (FOLDER_FILE_ROWS if as_folder
                                                                else _rows_per_group(report.n_windows)),
                          folder=as_folder)
    finally:
        if own:
            shutil.rmtree(parts, ignore_errors=True)
        else:
            for q in parts.glob("unkeyed-*.parquet"):  # a file that could not be stat'ed has no checkpoint key
                q.unlink(missing_ok=True)
    return report


def _output_layout(path, layout: str) -> bool:
    """Whether :func:`write_feature_table` writes ``path`` as a folder (ConfigError for a path that cannot be
    the layout asked for, or a folder that is not a feature folder: it would be replaced)."""
    if layout not in ("auto", "file", "folder"):
        raise ConfigError("layout", layout, "'auto', 'file' or 'folder'")
    text = os.fspath(path)
    p = Path(text)
    if layout == "auto":
        layout = "folder" if text.endswith(("/", os.sep)) or p.is_dir() else "file"
    if layout == "file":
        if p.is_dir():
            raise ConfigError("path", text, "a file name, not a folder", hint="or layout='folder'")
        return False
    if p.exists() and not p.is_dir():
        raise ConfigError("path", text, "a folder for the feature table, not a file")
    here = Path.cwd().resolve()
    if p.is_dir() and (p.resolve() == here or p.resolve() in here.parents):
        raise ConfigError("path", text, "a file, or a folder for the feature table, not the working folder or one "
                          "that holds it (it would be replaced)", hint="name a folder in it, e.g. features/")
    if p.is_dir():
        others = sorted(q.name for q in p.iterdir() if not is_feature_folder_file(q.name))
        if others:
            raise ConfigError("path", text, "a new folder, or a feature folder (part-*.parquet files only): it is "
                              "replaced", hint=f"it holds {', '.join(others[:3])}" + (" ..." if len(others) > 3
                                                                                       else ""))
    return True


def is_feature_folder_file(name: str) -> bool:
    """Whether ``name`` is the name of a file of a feature folder (``part-NNNNN.parquet``)."""
    return name.startswith("part-") and name.endswith(".parquet") and name[5:-8].isdigit()


class _Walk:
    """An iterable that starts again at every ``iter()`` (``make()`` gives a fresh iterator), of ``n`` items."""

    def __init__(self, make, n: int):
        self.make, self.n = make, n

    def __iter__(self):
        return iter(self.make())

    def __len__(self) -> int:
        return self.n


def _rows_per_group(n_rows: int) -> int:
    """The rows of a row group that make the parent's peak while it writes a table of ``n_rows`` rows least.

    The parent holds one group as it is assembled, ``v`` bytes a value
    (:data:`GROUP_BYTES_PER_VALUE`), and the writer every group's footer
    entries until it closes, ``m`` bytes a column chunk
    (:data:`FOOTER_BYTES_PER_COLUMN_CHUNK`): with ``C`` columns and groups
    of ``R`` rows, ``C (v R + m n_rows / R)``.  The sum of two terms whose
    product does not depend on ``R`` is least where they are equal (the
    inequality of arithmetic and geometric means), at
    ``R = sqrt(m n_rows / v)``, and is then ``2 C sqrt(m v n_rows)``: the
    peak grows as the square root of the rows, whatever the columns (a
    fixed ``R`` made it grow as the rows, either the group's or the
    footer's).  About ``10 sqrt(n_rows)``: 224 rows for 500, 708 for 5,000,
    3,163 for 100,000.

    Examples
    --------
    >>> from planetvib.features._table import _rows_per_group
    >>> [_rows_per_group(n) for n in (0, 1, 500, 5000, 100_000)]
    [1, 10, 224, 708, 3163]
    """
    import math

    return max(1, math.ceil(math.sqrt(FOOTER_BYTES_PER_COLUMN_CHUNK * n_rows / GROUP_BYTES_PER_VALUE)))


def _stream_parts(files, target: Path, *, feature_cols: list[str], attrs: dict, rows_per_group: int,
                  folder: bool = False) -> None:
    """Concatenate the part files into ``target`` a row group at a time, under the union of their columns.

    ``files`` is walked twice (the schemas, then the rows): a list, or a
    :class:`_Walk`.  With ``folder``, ``target`` becomes a folder of parquet
    files (a partitioned dataset) of one row group each, ``part-00000.parquet``
    on, the first of them holding the attrs; else one parquet file."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    from planetvib._io import atomic_folder, atomic_path

    if not len(files):
        table = _empty_table()
        table.attrs = attrs
        with (atomic_folder(target) if folder else atomic_path(target)) as tmp:
            table.to_parquet(tmp / _part_file(0) if folder else tmp, index=False)
        return
    # one schema at a time: the parent never holds every file's schema
    unified, last = None, None
    for f in files:
        sch = pq.read_schema(f).remove_metadata()
        if last is not None and sch.equals(last):
            continue
        unified = sch if unified is None else pa.unify_schemas([unified, sch], promote_options="permissive")
        last = sch
    features = set(feature_cols)
    names = [n for n in unified.names if n not in features] + [n for n in feature_cols if n in unified.names]
    schema = pa.schema([unified.field(n) for n in names])
    block = min(ROWS_PER_CHUNK, rows_per_group)
    if folder:
        # each file of the folder is written and closed in turn: the parent holds one group and one footer
        # whatever the rows; the attrs go into the first file's footer, where pandas and pyarrow read a
        # folder's schema from (the dataset's first file in name order)
        k = 0
        with atomic_folder(target) as tmp:
            def write(group):
                nonlocal k
                with pq.ParquetWriter(tmp / _part_file(k), schema, store_schema=False) as writer:
                    writer.write_table(group.table(), row_group_size=group.rows)
                    if k == 0:
                        writer.add_key_value_metadata(_attrs_metadata(attrs))
                k += 1
            _fill_groups(files, schema, block, rows_per_group, write)
        return
    with atomic_path(target) as tmp:
        # the attrs go into the footer once, as the last rows are written; in the
        # schema the writer kept them from the start, twice (the second time in the Arrow schema it stores,
        # which would also restore string columns as large_string rather than string: the same frame in pandas)
        with pq.ParquetWriter(tmp, schema, store_schema=False) as writer:
            _fill_groups(files, schema, block, rows_per_group,
                         lambda group: writer.write_table(group.table(), row_group_size=group.rows))
            writer.add_key_value_metadata(_attrs_metadata(attrs))


def _fill_groups(files, schema, block: int, rows_per_group: int, write) -> None:
    """The part files' rows, in order, as :class:`_RowGroup` s of at least ``rows_per_group`` rows (the last
    fewer), each passed to ``write`` as it fills and then dropped."""
    group = _RowGroup(schema, block)
    for f in files:
        group.add(_read_part(f))
        if group.rows >= rows_per_group:
            write(group)
            group = _RowGroup(schema, block)
    if group.rows:
        write(group)


def _part_file(k: int) -> str:
    """The name of the ``k``-th file of a feature folder (:func:`write_feature_table` with a folder)."""
    return f"part-{k:05d}.parquet"


def _read_part(path: str | Path):
    """A part file's table, without its metadata (one file of a few rows: no read-ahead, no threads, which made
    reading it four times slower)."""
    import pyarrow.parquet as pq

    with pq.ParquetFile(path, pre_buffer=False) as pf:
        return pf.read(use_threads=False).replace_schema_metadata()


class _RowGroup:
    """The rows of one row group, in order, as they are read, at about the size of their values.

    Every pyarrow table costs about 0.5-1.2 kB a column whatever its rows
    (its arrays, buffers and statistics: a one-window part read back holds
    0.85 MB for the 5.5 kB of its ~700 values), so the parts are not kept as
    tables: their float64 columns (the features) are copied into blocks of
    :data:`ROWS_PER_CHUNK` rows, one contiguous numpy row per column (a
    boolean mask beside it once a value is null), which become the group's
    arrays without a copy; the few other columns (file, labels, version) are
    kept as tables merged by :class:`_Tables`.
    """

    def __init__(self, schema, block_rows: int | None = None):
        import pyarrow as pa

        self.schema = schema
        self.block_rows = block_rows or ROWS_PER_CHUNK
        self.dense = {f.name: k for k, f in enumerate(f for f in schema if f.type == pa.float64())}
        self.other_schema = pa.schema([f for f in schema if f.name not in self.dense])
        self.blocks: list[_Block] = []
        self.others = _Tables()
        self.rows = 0

    def add(self, part) -> None:
        """Append the rows of a part file's table (any columns of the schema, in any order and castable types)."""
        n = len(part)
        self.others.add(_conform(part.select([c for c in part.column_names if c not in self.dense]),
                                 self.other_schema))
        cols = [(self.dense[name], part.column(j)) for j, name in enumerate(part.column_names) if name in self.dense]
        missing = sorted(set(self.dense.values()) - {k for k, _ in cols})
        start = 0
        while start < n:
            if not self.blocks or self.blocks[-1].full:
                self.blocks.append(_Block(len(self.dense), self.block_rows))
            start += self.blocks[-1].fill(cols, missing, start, n - start)
        self.rows += n

    def table(self):
        """The group's rows as one table, in the schema's columns (the blocks' values not copied)."""
        import pyarrow as pa

        others = self.others.table()
        tables, start = [], 0
        for block in self.blocks:
            rows = others.slice(start, block.used)
            cols = [rows.column(f.name) if f.name not in self.dense else block.array(self.dense[f.name])
                    for f in self.schema]
            tables.append(pa.Table.from_arrays(cols, schema=self.schema))
            start += block.used
        return pa.concat_tables(tables)


class _Block:
    """``rows`` rows (at most :data:`ROWS_PER_CHUNK`) of a row group's float64 columns: ``values[k]`` is column
    ``k``'s row."""

    def __init__(self, n_columns: int, rows: int):
        self.values = np.empty((n_columns, rows))
        self.mask = None                 # (n_columns, rows) bool, True where null; once there is one
        self.used = 0

    @property
    def full(self) -> bool:
        return self.used == self.values.shape[1]

    def fill(self, cols, missing, start: int, n: int) -> int:
        """Copy rows ``start:start + n`` of ``cols`` (``(k, ChunkedArray)``) in, as many as fit; ``missing``:
        the columns the part lacks (null).  Returns the rows copied."""
        import pyarrow as pa

        take = min(n, self.values.shape[1] - self.used)
        at = slice(self.used, self.used + take)
        for k, col in cols:
            col = col.slice(start, take)
            if col.type != pa.float64():
                col = col.cast(pa.float64())
            self.values[k, at] = col.to_numpy()
            if col.null_count:
                self._nulls()[k, at] = col.is_null().to_numpy()
        if missing:
            self._nulls()[missing, at] = True
        self.used += take
        return take

    def _nulls(self):
        if self.mask is None:
            self.mask = np.zeros(self.values.shape, dtype=bool)
        return self.mask

    def array(self, k: int):
        """Column ``k``'s rows as a pyarrow array on the block's memory."""
        import pyarrow as pa

        mask = self.mask[k, :self.used] if self.mask is not None else None
        return pa.array(self.values[k, :self.used], mask=mask if mask is not None and mask.any() else None)


class _Tables:
    """Small tables of the same schema, in order, in few tables: the newest two are merged while the older is
    no longer than the newer and the two have at most :data:`ROWS_PER_CHUNK` rows (a binary counter), so that
    there are about log2(ROWS_PER_CHUNK) small tables and chunks of ROWS_PER_CHUNK / 2 to ROWS_PER_CHUNK rows."""

    def __init__(self):
        self.tables: list = []           # oldest rows first

    def add(self, table) -> None:
        import pyarrow as pa

        self.tables.append(table)
        while (len(self.tables) >= 2 and len(self.tables[-2]) <= len(self.tables[-1])
               and len(self.tables[-2]) + len(self.tables[-1]) <= ROWS_PER_CHUNK):
            newer = self.tables.pop()
            self.tables[-1] = pa.concat_tables([self.tables[-1], newer]).combine_chunks()

    def table(self):
        """The rows as one table (its chunks as they are; nothing copied)."""
        import pyarrow as pa

        return pa.concat_tables(self.tables)


def _conform(table, schema):
    """``table`` with every column of ``schema``, in its order and types (nulls for the columns it lacks)."""
    import pyarrow as pa

    if table.schema.equals(schema):
        return table
    cols = []
    have = set(table.column_names)
    for f in schema:
        if f.name not in have:
            cols.append(pa.nulls(len(table), type=f.type))
            continue
        col = table.column(f.name)
        cols.append(col if col.type == f.type else col.cast(f.type))
    return pa.Table.from_arrays(cols, schema=schema)


def _empty_table() -> pd.DataFrame:
    return pd.DataFrame({"file": pd.Series(dtype=str), "window": pd.Series(dtype=np.int64),
                         "t_start_s": pd.Series(dtype=np.float64)})


def _plan(paths, *, labels, options, jobs, scheduler) -> tuple[_Inputs, list | None, "FeatureReport"]:
    """Check the options, read the inputs and the user's labels: ``(inputs, user label rows, report)``."""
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
    inputs = _Inputs(paths)
    return inputs, user, FeatureReport(n_files=len(inputs))


#: The states of an input in :class:`_Results`.
_TODO, _SKIPPED_BY_MANIFEST, _OK, _FAILED = 0, 1, 2, 3


class _Results:
    """What the parent keeps of each input file's outcome, in arrays of a few bytes a file: never its rows (they
    go to ``keep`` or the checkpoint), never its labels (they are in the inputs)."""

    def __init__(self, n: int, *, keyed: bool):
        self.keyed = keyed                             # with a checkpoint: each file has its key
        self.state = bytearray(n)                      # _TODO ... _FAILED
        self.rows = array.array("q", bytes(8 * n))     # rows of an _OK file
        self.shape = array.array("l", bytes(array.array("l").itemsize * n))  # index into self.shapes
        self.shapes: list[tuple[dict, tuple, tuple]] = []   # distinct (families, features, columns), first seen first
        self._shape_ids: dict = {}
        self._keys = bytearray(_KEY_BYTES * n if keyed else 0)
        self._keyless: set[int] = set()
        self.reasons: dict[int, str] = {}              # why an input failed
        self.warnings: dict[int, list] = {}            # the warnings of an input that had any

    def set_key(self, i: int, key: str | None) -> None:
        if key is None:
            self._keyless.add(i)
        else:
            self._keys[_KEY_BYTES * i:_KEY_BYTES * (i + 1)] = bytes.fromhex(key)

    def key(self, i: int) -> str | None:
        """The checkpoint key of input ``i`` (None without a checkpoint, or for a file that could not be stat'ed)."""
        if not self.keyed or i in self._keyless:
            return None
        return self._keys[_KEY_BYTES * i:_KEY_BYTES * (i + 1)].hex()

    def part_name(self, i: int) -> str:
        """The name of input ``i``'s part file in the checkpoint folder: its key, else ``unkeyed-<i>``."""
        return self.key(i) or f"unkeyed-{i}"

    def record(self, i: int, rows, reason: str, ws) -> None:
        """The outcome of input ``i``: the shape of its rows (a DataFrame or a :class:`_Saved`), or why it has
        none (``rows`` None); its warnings."""
        if ws:
            self.warnings[i] = list(ws)
        if rows is None:
            self.state[i], self.reasons[i] = _FAILED, reason
            return
        saved = rows if isinstance(rows, _Saved) else _Saved.of(rows)
        # one copy of each shape, however many files share it (a file's ~1,000 feature names are kept once)
        sid = (json.dumps(saved.families, sort_keys=True, default=str), saved.features, saved.columns)
        if sid not in self._shape_ids:
            self._shape_ids[sid] = len(self.shapes)
            self.shapes.append((saved.families, saved.features, saved.columns))
        self.state[i], self.rows[i], self.shape[i] = _OK, saved.n_rows, self._shape_ids[sid]


#: Bytes of a checkpoint key (:func:`_task_key`'s 24 hexadecimal digits).
_KEY_BYTES = 12


def _run(inputs, user, report, *, jobs, scheduler, progress, read_options, options, checkpoint, keep,
         parts_by_worker=False) -> _Results:
    """Compute (or resume) every input; each file's rows go to ``keep(index, df, key)`` (``key`` its checkpoint
    part's name, None when the file has none), or, with ``parts_by_worker``, the worker writes them to the
    checkpoint folder as :meth:`_Results.part_name` itself and ``keep`` never sees them."""
    from planetvib._executor import TaskFailure, run_tasks, say_estimate

    if jobs > 1 or scheduler is not None:
        warm_kernels()  # compile once here; the workers load the kernels from numba's cache
    read_options = dict(read_options or {})
    parts = Path(os.fspath(checkpoint)) if checkpoint is not None else None
    results = _Results(len(inputs), keyed=parts is not None)
    n_work = _resume(inputs, user, report, results, parts=parts, options=options, read_options=read_options,
                     keep=keep)
    by_worker = parts_by_worker and parts is not None
    # the tasks are made as the executor asks for them: never every file's labels at once
    work = ((i, f, {**lab, **_match(user, f)}, options, read_options,
             (str(parts), results.part_name(i), results.key(i) is not None) if by_worker else None)
            for i, (f, lab, _) in enumerate(inputs) if results.state[i] == _TODO)
    first = []
    if progress and n_work >= ESTIMATE_FROM_FILES:
        # the first file in this process, timed: how long the rest will take, said before they start
        t0 = time.perf_counter()
        first = [_guarded_one(next(work))]
        first_s = time.perf_counter() - t0
        say_estimate(f"features: {n_work} files to read", n_work - 1, first_s,
                     workers=None if scheduler else jobs, basis=f"the first took {first_s:.1f} s")
        n_work -= 1
    done = run_tasks(_one, work, total=n_work, jobs=jobs, scheduler=scheduler, progress=progress, desc="features",
                     unit="file")
    for task, res in itertools.chain(first, done):
        i = task[0]
        if isinstance(res, TaskFailure):
            # not a PlanetvibError: a bug, reported with its type rather than lost
            res = (None, f"unexpected error (please report): {res.message}", [])
        elif isinstance(res[0], pd.DataFrame) and results.key(i) is not None:
            _save_part(parts, results.key(i), res[0], res[2])
        results.record(i, *res)
        if isinstance(res[0], pd.DataFrame):
            keep(i, res[0], results.key(i))
    return results


def _resume(inputs, user, report, results, *, parts, options, read_options, keep) -> int:
    """The first walk over the inputs: the manifest's skips and the user's labels reported, each file's
    checkpoint key, the rows of an interrupted run read back; returns the number of files left to compute."""
    used: set[str] = set()
    n_work = 0
    for i, (f, lab, reason) in enumerate(inputs):
        if reason:
            report.skipped.append((f, reason))
            results.state[i] = _SKIPPED_BY_MANIFEST
            continue
        mine = _match(user, f, used)
        if user is not None and not mine:
            report.unlabelled.append(f)
        key = None
        if parts is not None:
            key = _task_key(f, {**lab, **mine}, options, read_options)
            results.set_key(i, key)
        done = _load_part(parts, key) if key is not None else None
        if done is None:
            n_work += 1
            continue
        results.record(i, *done)
        keep(i, done[0], key)
        report.n_resumed += 1
    if user is not None:
        report.unused_labels = [pat for pat, _ in user if pat not in used]
    return n_work


def _guarded_one(task):
    """``_one(task)`` as the executor runs it: ``(task, result or TaskFailure)``."""
    from planetvib._executor import guarded
    return guarded(_one, task)


def _collect(inputs, results: _Results, report) -> array.array:
    """Fill the report from the results; the indices of the files with rows, in input order.

    The files are grouped by the families computed in them
    (:attr:`FeatureReport.family_kinds`): counted first from the results'
    arrays, then walked, and only the files of the kinds other than the
    most common are named."""
    kind_of: dict[int, int] = {}                    # shape index -> kind index
    index: dict[str, int] = {}                      # the families as JSON -> kind index
    kinds: list[dict] = []
    for k, (fams, _, _) in enumerate(results.shapes):
        key = json.dumps(fams, sort_keys=True, default=str)
        if key not in index:
            index[key] = len(kinds)
            kinds.append({"families": fams, "n_files": 0, "files": []})
        kind_of[k] = index[key]
    first: dict[int, int] = {}                      # kind -> its first file's position, for the order
    for i in range(len(results.state)):
        if results.state[i] == _OK:
            k = kind_of[results.shape[i]]
            kinds[k]["n_files"] += 1
            first.setdefault(k, i)
    used = sorted(first, key=first.get)
    common = max(used, key=lambda k: kinds[k]["n_files"]) if used else None
    if common is not None:
        kinds[common]["files"] = None
    order = array.array("q")
    for i, (file, _, _) in enumerate(inputs):
        state = results.state[i]
        if state == _SKIPPED_BY_MANIFEST:
            continue
        report.warnings += [(file, w) for w in results.warnings.get(i, ())]
        if state != _OK:
            report.skipped.append((file, results.reasons[i]))
            continue
        report.n_ok += 1
        report.n_windows += results.rows[i]
        k = kind_of[results.shape[i]]
        if k != common:
            kinds[k]["files"].append(file)
        order.append(i)
    report.family_kinds = [kinds[k] for k in used]
    return order


def _shapes_in_order(results: _Results, order) -> list[tuple[dict, tuple, tuple]]:
    """The distinct shapes of the files with rows, in the order of their first file."""
    return [results.shapes[k] for k in dict.fromkeys(results.shape[i] for i in order)]


def _feature_order(results: _Results, order) -> list[str]:
    cols: dict[str, None] = {}
    for _, features, _ in _shapes_in_order(results, order):
        cols.update(dict.fromkeys(features))
    return list(cols)


def _table_attrs(results: _Results, order, report, options: Mapping) -> dict:
    computed: set[str] = set()
    skipped_any: dict[str, str] = {}
    for fams, _, _ in _shapes_in_order(results, order):
        computed.update(fams.get("computed", []))
        for k, v in fams.get("skipped", {}).items():
            skipped_any.setdefault(k, v)
    return {"families": {"computed": [f for f in FAMILIES if f in computed], "skipped": skipped_any},
            "report": report.to_dict(), "extraction": extraction_attrs(options)}


def extraction_attrs(options: Mapping) -> dict:
    """The options a table's features were extracted with, as its ``attrs["extraction"]`` keeps them.

    A model trained on the table keeps them in its card, and scoring
    extracts a recording's features with them
    (``planetvib.detect._files.card_extraction``): the window length and the
    sidebands always (their defaults when not given), the window in seconds,
    the channels, the harmonics, the bands and the samples per revolution
    when given; never the kinematics, which belong to each recording.

    Examples
    --------
    >>> extraction_attrs({})
    {'window_revs': 4.0, 'sidebands': 3}
    >>> extraction_attrs({"window_revs": 8, "channels": ("ring2.ax",), "kinematics": object()})
    {'window_revs': 8, 'sidebands': 3, 'channels': ['ring2.ax']}
    """
    from planetvib import vocab

    ext = {"window_revs": options.get("window_revs", vocab.DEFAULT_WINDOW_REVS),
           "sidebands": options.get("sidebands", vocab.DEFAULT_SIDEBANDS)}
    for k in ("window_s", "channels", "harmonics", "bands_hz", "samples_per_rev"):
        v = options.get(k)
        if v is not None:
            ext[k] = [list(x) if isinstance(x, tuple) else x for x in v] if isinstance(v, (list, tuple)) else v
    return ext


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

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> import pandas as pd
    >>> from planetvib.features import save_features
    >>> df = pd.DataFrame({"file": ["a.mcap", "a.mcap"], "window": [0, 1], "t_start_s": [0.0, 0.5],
    ...                    "acc.rms": [0.711, 0.709]})
    >>> df.attrs["families"] = {"computed": ["time"], "skipped": {}}
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     path = save_features(df, Path(tmp) / "features.parquet")
    ...     back = pd.read_parquet(path)
    >>> path.name, back.equals(df), back.attrs
    ('features.parquet', True, {'families': {'computed': ['time'], 'skipped': {}}})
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
