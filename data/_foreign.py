"""Readers for files that others recorded: CSV (plain or gzip), WAV, MATLAB ``.mat``, ``.npy``.

Such files rarely say everything planetvib needs.  What a file lacks the user
gives (:class:`~._base.ReadOptions`: ``sample_rate``, ``columns``,
``channels``, ``variable``, ``time_column``, ``speed_rad_s``), and an error
says which one is missing; what a file *does* declare wins over a guess:

- A rate the file declares (WAV header, a MATLAB ``fs`` variable) is a fact:
  a ``sample_rate=`` that contradicts it is a :class:`ConfigError`.
- A rate measured from time stamps (a CSV time column) is an estimate:
  ``sample_rate=`` overrides it, with a warning when they differ by > 1 %.
- Units are unknown unless the format fixes them: ``"unknown"``, or ``"FS"``
  (digital full scale) for WAV.

Every reader turns whatever its parser raises on a broken file into one
:class:`RecordingError` that names the file and the problem.  The parsers
(pandas, scipy.io, numpy) raise many unrelated exception types on garbage, so
each parser *call* is wrapped in a broad ``except Exception``, and nothing
else is.
"""

from __future__ import annotations

import gzip
import math
import os
import warnings
import zlib
from pathlib import Path
from typing import Any

import numpy as np

from planetvib.encoders import EncoderTrack
from planetvib.errors import ConfigError, RecordingError

from ._base import (
    FULL_SCALE_UNIT,
    UNKNOWN_UNIT,
    ReadOptions,
    Recording,
    RecordingWarning,
    build_recording,
    check_file,
    make_options,
    default_names,
    missing_rate,
    open_file,
    resolve_column,
    select_columns,
    show_bytes,
)

__all__ = [
    "read_csv_recording",
    "read_wav_recording",
    "read_mat_recording",
    "read_npy_recording",
    "CSV_SUFFIXES",
    "TIME_COLUMN_NAMES",
    "MAT_RATE_NAMES",
]

CSV_SUFFIXES = (".csv", ".csv.gz", ".txt", ".txt.gz", ".tsv", ".tsv.gz")
"""File names that are read as delimited text (``.gz``: gzip-compressed)."""

TIME_COLUMN_NAMES = ("t", "time", "time_s", "timestamp")
"""Header names (any case) taken as the time column, in seconds, unless ``time_column`` is given."""

MAT_RATE_NAMES = ("fs", "sample_rate", "samplerate", "sampling_rate", "sr", "srate")
"""Names (any case) of a scalar MATLAB variable that holds the sample rate in Hz."""

RATE_TOLERANCE = 0.01
"""Time stamps within 1 % of a uniform grid count as uniform."""

_GZIP_MAGIC = b"\x1f\x8b"
_NPY_MAGIC = b"\x93NUMPY"
_ZIP_MAGIC = b"PK\x03\x04"
_HDF5_MAGIC = b"\x89HDF\r\n\x1a\n"
_PEEK_BYTES = 1 << 16
_CONTROL = bytes(set(range(32)) - {9, 10, 13})  # what text files do not contain, besides tab and newlines


def _parser_failed(path: Path, what: str, exc: BaseException) -> RecordingError:
    text = str(exc).strip().splitlines()
    detail = text[0] if text else type(exc).__name__
    return RecordingError(path, f"{what}: {detail}")


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


# --- CSV ------------------------------------------------------------------------------------


def _peek_text(path: Path, gzipped: bool) -> bytes:
    """The first 64 KiB of the (decompressed) file."""
    try:
        if gzipped:
            with gzip.open(path, "rb") as f:
                return f.read(_PEEK_BYTES)
        with open_file(path) as f:
            return f.read(_PEEK_BYTES)
    except (OSError, EOFError, zlib.error) as exc:
        raise RecordingError(
            path, f"is not a readable {'gzip-compressed ' if gzipped else ''}text file ({exc})"
        ) from None


def _delimiter(line: str) -> str:
    """Tab, semicolon or comma, in that order of preference; else runs of whitespace."""
    for sep in ("\t", ";", ","):
        if sep in line:
            return sep
    return r"\s+"


def _split_fields(line: str, sep: str) -> list[str]:
    parts = line.split() if sep == r"\s+" else line.split(sep)
    return [p.strip().strip("\"'").strip() for p in parts]


def _float_precision(pd: Any) -> dict:
    # The C parser of pandas < 3 converts floats with its own "high" precision
    # routine, which can be 1 ulp off; "round_trip" gives back exactly the
    # float that was printed.  pandas 3 converts exactly by default and
    # deprecates the argument.
    return {"float_precision": "round_trip"} if int(pd.__version__.split(".")[0]) < 3 else {}


def _load_csv(path: Path, options: ReadOptions) -> tuple[Any, list[str], int]:
    """The table of a delimited text file: the frame (blank rows at the end dropped), column names,
    and the 1-based line number of data row 0."""
    import pandas as pd  # the heaviest import of the stage, paid only for CSV

    path, _ = check_file(path)
    with open_file(path) as f:
        magic = f.read(2)
    gzipped = magic == _GZIP_MAGIC
    if not gzipped and path.name.lower().endswith(".gz"):
        raise RecordingError(path, f"is named .gz but is not gzip-compressed: it starts with {show_bytes(magic)}")
    peek = _peek_text(path, gzipped)
    if not peek:
        raise RecordingError(path, "holds no data (it decompresses to 0 bytes)")
    controls = sum(peek.count(c) for c in _CONTROL)
    if controls > len(peek) // 100 or b"\x00" in peek:
        raise RecordingError(
            path,
            f"is not a text file: {controls} of its first {len(peek)} bytes are control characters "
            f"(CSV files are text{'' if gzipped else ', or gzip-compressed text named .gz'})",
        )
    lines = peek.decode("utf-8", errors="replace").splitlines()
    if len(peek) == _PEEK_BYTES and lines:
        lines.pop()  # may be cut in the middle
    skip = 0
    while skip < len(lines) and (not lines[skip].strip() or lines[skip].lstrip().startswith("#")):
        skip += 1
    if skip == len(lines):
        raise RecordingError(path, "holds no data: only blank or '#' comment lines at its start")
    first = lines[skip]
    sep = _delimiter(first)
    # Empty fields (a trailing delimiter, a missing value) do not make a header.
    has_header = any(field and not _is_number(field) for field in _split_fields(first, sep))
    try:
        frame = pd.read_csv(
            path,
            sep=sep,
            header=0 if has_header else None,
            skiprows=skip,
            compression="gzip" if gzipped else None,
            # Blank lines stay rows (all NaN) so that row i is line
            # skip + header + i + 1 and errors can name the line.
            skip_blank_lines=False,
            index_col=False,
            **_float_precision(pd),
            encoding="utf-8",
            encoding_errors="replace",
            low_memory=False,
        )
    except MemoryError:
        raise
    except Exception as exc:
        raise _parser_failed(path, "cannot be parsed as delimited text", exc) from exc
    if has_header and options.columns is None:
        names = [str(c).strip() for c in frame.columns]
    else:  # no header, or the user's names replace it
        names = default_names(frame.shape[1], options, path)
    first_line = skip + (2 if has_header else 1)  # line number (1-based) of data row 0

    # Blank lines at the end are no samples.
    filled = ~frame.isna().all(axis=1).to_numpy()
    n_rows = int(np.flatnonzero(filled)[-1]) + 1 if filled.any() else 0
    frame = frame.iloc[:n_rows]
    if n_rows == 0:
        raise RecordingError(path, f"has {'a header but ' if has_header else ''}no data rows")
    return frame, names, first_line


def _read_csv(path: Path, *, stacklevel: int, options: ReadOptions) -> Recording:
    """Format reader for delimited text (see :func:`read_csv_recording`)."""
    path, _ = check_file(path)
    frame, names, first_line = _load_csv(path, options)
    edge_columns = _edge_columns(path, names, options)
    edge_set = set(edge_columns.values())
    time_index = _time_column(path, names, options, skip=edge_set)
    exclude = tuple(edge_set) + (() if time_index is None else (time_index,))
    if options.channels is not None:
        for channel, column in options.channels.items():
            i = resolve_column(path, names, column, field=f"channels[{channel!r}]")
            if i in edge_set:
                encoder = next(n for n, j in edge_columns.items() if j == i)
                raise ConfigError(
                    f"channels[{channel!r}]",
                    column,
                    f"a signal column, not {names[i]!r}, the edge-time column of encoder {encoder!r}",
                )
    try:
        selection = select_columns(path, names, options, exclude=exclude)
    except RecordingError as exc:
        if not edge_columns:
            raise
        raise RecordingError(
            path,
            f"{exc.problem}, and {[names[i] for i in edge_columns.values()]} hold encoder edge times, which are "
            f"not signals (read a file of edge times alone with read_encoders)",
        ) from None
    used = selection.used + ([] if time_index is None else [time_index])
    signal = frame
    if edge_columns:
        # Edge columns may run longer than the signal: its rows end where its own columns do.
        filled = ~frame.iloc[:, list(dict.fromkeys(used))].isna().all(axis=1).to_numpy()
        signal = frame.iloc[: int(np.flatnonzero(filled)[-1]) + 1 if filled.any() else 0]
    columns: list[np.ndarray] = [np.empty(0)] * len(names)
    for i in dict.fromkeys(used):
        columns[i] = _numeric_column(path, signal.iloc[:, i], names[i], first_line)

    start_ns = 0
    rate = options.sample_rate
    if time_index is not None:
        measured, start_ns = _time_rate(
            path, columns[time_index], names[time_index], first_line, checked=rate is None
        )
        if rate is None and measured is None:
            raise missing_rate(path, f"has a single data row, and one time in {names[time_index]!r} gives no rate")
        if rate is None:
            rate = measured
        elif measured is not None and abs(rate / measured - 1.0) > RATE_TOLERANCE:
            warnings.warn(
                f"{path}: sample_rate={rate:g} Hz was given, but its time column "
                f"{names[time_index]!r} says {measured:.6g} Hz; using {rate:g} Hz",
                RecordingWarning,
                stacklevel=stacklevel,
            )
    if rate is None:
        raise missing_rate(
            path,
            f"has no time column (none named {', '.join(TIME_COLUMN_NAMES)}; name one with "
            f"time_column=) and a CSV file does not record its sample rate",
        )
    return build_recording(
        path,
        source_format="csv",
        columns=columns,
        units=[UNKNOWN_UNIT] * len(names),
        selection=selection,
        sample_rate=rate,
        options=options,
        start_ns=start_ns,
        encoders=_csv_encoders(path, frame, names, first_line, edge_columns, options, start_ns),
    )


def _time_column(path: Path, names: list[str], options: ReadOptions, *, skip: set[int] = frozenset()) -> int | None:
    if options.time_column is not None:
        index = resolve_column(path, names, options.time_column, field="time_column")
        if index in skip:
            raise ConfigError(
                "time_column", options.time_column, "a column that is not an encoder's edge-time column"
            )
        return index
    for i, name in enumerate(names):
        if name.lower() in TIME_COLUMN_NAMES and i not in skip:
            return i
    return None


# --- CSV: encoder edge times ----------------------------------------------------------------


def _edge_columns(path: Path, names: list[str], options: ReadOptions) -> dict[str, int]:
    """``{encoder name: column index}`` of ``options.encoders``; checks ``encoder_lines`` is given."""
    if not options.encoders:
        return {}
    if options.encoder_lines is None:
        raise ConfigError(
            "encoder_lines",
            None,
            "the lines per revolution of the encoders whose edge times the columns hold (an integer >= 1)",
            hint="pass encoder_lines=N with encoders=",
        )
    found: dict[str, int] = {}
    for encoder, column in options.encoders.items():
        index = resolve_column(path, names, column, field=f"encoders[{encoder!r}]")
        if index in found.values():
            other = next(n for n, j in found.items() if j == index)
            raise ConfigError(
                f"encoders[{encoder!r}]", column, f"a column of its own, not that of {other!r}"
            )
        found[encoder] = index
    return found


def _edge_times(path: Path, column: Any, name: str, first_line: int, encoder: str) -> np.ndarray:
    """An edge-time column as float64 s: trailing empty cells dropped, the rest finite and increasing."""
    values = _float_column(path, column, name, first_line)
    finite = np.isfinite(values)
    n = int(np.flatnonzero(finite)[-1]) + 1 if finite.any() else 0
    if not finite[:n].all():
        row = int(np.argmin(finite[:n]))
        raise RecordingError(
            path,
            f"column {name!r} (edge times of encoder {encoder!r}) has an empty, NaN or infinite cell on line "
            f"{first_line + row}, before its last edge; only the end of an edge column may be empty",
        )
    values = values[:n]
    steps = np.diff(values)
    if not np.all(steps > 0):
        row = int(np.argmin(steps > 0))
        raise RecordingError(
            path,
            f"column {name!r} (edge times of encoder {encoder!r}) does not increase: line {first_line + row + 1} "
            f"holds {float(values[row + 1])!r} s after {float(values[row])!r} s; edge times must be strictly "
            f"increasing",
        )
    return values


def _csv_encoders(
    path: Path, frame: Any, names: list[str], first_line: int, edge_columns: dict[str, int], options: ReadOptions,
    start_ns: int,
) -> dict[str, EncoderTrack]:
    """The edge-time columns as EncoderTracks, times from ``start_ns`` (the time column's origin)."""
    tracks = {}
    for encoder, i in edge_columns.items():
        times = _edge_times(path, frame.iloc[:, i], names[i], first_line, encoder)
        if start_ns:
            times = times - start_ns / 1e9
        tracks[encoder] = EncoderTrack(
            member=encoder, lines_per_rev=options.encoder_lines, times=times, name=encoder
        )
    return tracks


def _float_column(path: Path, column: Any, name: str, first_line: int) -> np.ndarray:
    """The column as float64, empty cells as NaN; a RecordingError names the first cell that is not a number."""
    import pandas as pd

    if column.dtype.kind in "biuf":
        return column.to_numpy(dtype=np.float64)
    numbers = pd.to_numeric(column, errors="coerce")
    bad = (numbers.isna() & column.notna()).to_numpy()
    if bad.any():
        row = int(np.argmax(bad))
        raise RecordingError(
            path,
            f"line {first_line + row}, column {name!r}: {str(column.iloc[row])!r} is not a number "
            f"({int(bad.sum())} such cells in that column)",
        )
    return numbers.to_numpy(dtype=np.float64)


def _numeric_column(path: Path, column: Any, name: str, first_line: int) -> np.ndarray:
    """The column as float64, or a RecordingError naming the first bad cell's line.

    Decision: a non-numeric, empty or NaN cell in a column that is read is an
    error, not dropped or interpolated.  Dropping a row would shift every
    later sample on the time axis; filling one invents data; and NaN passed
    on would turn every spectrum of its window into NaN.  The message says
    how many cells and where the first is, so the user can fix the file.
    """
    values = _float_column(path, column, name, first_line)
    bad = ~np.isfinite(values)
    if bad.any():
        row = int(np.argmax(bad))
        raise RecordingError(
            path,
            f"column {name!r} has {int(bad.sum())} empty, NaN or infinite cells, the first on line "
            f"{first_line + row}; every sample must be a finite number (fill or drop them before reading)",
        )
    return values


def _print_step(times: np.ndarray) -> float:
    """The decimal step the times were printed to (1e-6 for ``0.000039``), or 0 if finer than 1e-12 s."""
    sample = times[:1000]
    for digits in range(13):
        scaled = sample * 10.0**digits
        if np.all(np.abs(scaled - np.rint(scaled)) < 1e-3):
            return 10.0**-digits
    return 0.0


def _time_rate(
    path: Path, times: np.ndarray, name: str, first_line: int, *, checked: bool
) -> tuple[float | None, int]:
    """Sample rate (Hz) and start (ns) from a time column in seconds.

    The interval is the least-squares slope of time against row number: on a
    uniform grid that is exact, and it averages away the rounding of times
    printed with few digits far better than the end points alone would.
    Uniform means every interval lies within 1 % of that interval, plus one
    step of the printed resolution (times printed as ``0.000039, 0.000078,
    0.000117`` for 25.6 kHz alternate between 39 and 40 µs, 2.5 % apart, and
    are still a uniform grid).  With ``checked`` false (the user gave the
    rate) a non-uniform column is not an error.
    """
    start_ns = round(float(times[0]) * 1e9)
    if len(times) < 2:
        return None, start_ns
    intervals = np.diff(times)
    rows = np.arange(len(times), dtype=np.float64)
    rows -= rows.mean()
    interval = float(np.dot(rows, times - times.mean()) / np.dot(rows, rows))
    if not interval > 0 or (checked and intervals.min() <= 0):
        if not checked:
            return None, start_ns
        row = int(np.argmax(intervals <= 0)) if (intervals <= 0).any() else 0
        raise RecordingError(
            path,
            f"its time column {name!r} does not increase (line {first_line + row + 1}: "
            f"{times[row + 1]!r} s after {times[row]!r} s); pass sample_rate= to ignore it",
        )
    if checked:
        step = _print_step(times)
        deviation = np.abs(intervals - interval)
        worst = int(np.argmax(deviation))
        if deviation[worst] > RATE_TOLERANCE * interval + step:
            raise RecordingError(
                path,
                f"its time column {name!r} is not uniform: the interval from line {first_line + worst} "
                f"to {first_line + worst + 1} is {intervals[worst]:.6g} s, {deviation[worst] / interval:.1%} "
                f"away from the fitted interval {interval:.6g} s (allowed: {RATE_TOLERANCE:.0%}"
                f"{f' plus the {step:g} s the times are printed to' if step else ''}); resample the "
                f"file, or pass sample_rate= to ignore the time column",
            )
    return 1.0 / interval, start_ns


# --- WAV ------------------------------------------------------------------------------------


def _read_wav(path: Path, *, stacklevel: int, options: ReadOptions) -> Recording:
    """Format reader for WAV (see :func:`read_wav_recording`)."""
    from scipy.io import wavfile

    path, _ = check_file(path)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            rate, data = wavfile.read(path, mmap=False)
        except MemoryError:
            raise
        except Exception as exc:
            raise _parser_failed(path, "is not a readable WAV file", exc) from exc
    for w in caught:
        # scipy's notes (skipped chunks, ...) concern this file: say which.
        category = RecordingWarning if issubclass(w.category, wavfile.WavFileWarning) else w.category
        warnings.warn(f"{path}: {w.message}", category, stacklevel=stacklevel)
    if not rate > 0:
        raise RecordingError(path, f"declares a sample rate of {rate} Hz in its header")
    if options.sample_rate is not None and not math.isclose(options.sample_rate, rate, rel_tol=1e-9):
        raise ConfigError(
            "sample_rate",
            options.sample_rate,
            f"None or {float(rate)!r} Hz, the rate in the header of {path}",
            hint="a WAV file records its own sample rate; leave the option out",
        )
    samples = _full_scale(data)
    if samples.ndim == 1:
        samples = samples[:, None]
    names = default_names(samples.shape[1], options, path, what="channels")
    selection = select_columns(path, names, options)
    return build_recording(
        path,
        source_format="wav",
        columns=[samples[:, j] for j in range(samples.shape[1])],
        units=[FULL_SCALE_UNIT] * len(names),
        selection=selection,
        sample_rate=float(rate),
        options=options,
    )


def _full_scale(data: np.ndarray) -> np.ndarray:
    """WAV samples as fractions of full scale (unit ``FS``).

    Integer PCM is divided by 2**(bits - 1), so the most negative code is
    exactly -1; scipy returns 24-bit PCM left-justified in int32, so 2**31 is
    right for it too.  8-bit PCM is unsigned with its zero at 128 (Microsoft
    RIFF spec, "Data Format of the Samples").  Float PCM is already in full
    scale and is kept as it is (not clipped).
    """
    if data.dtype == np.uint8:
        return (data.astype(np.float64) - 128.0) / 128.0
    if data.dtype.kind == "i":
        return data.astype(np.float64) / float(2 ** (8 * data.dtype.itemsize - 1))
    return data.astype(np.float64)


# --- MATLAB ---------------------------------------------------------------------------------


def _mat_entries(mat: dict, prefix: str = "", depth: int = 0):
    """(dotted name, value, parent prefix) of every variable and struct field."""
    for key, value in mat.items():
        if key.startswith("__"):  # __header__, __version__, __globals__
            continue
        name = f"{prefix}{key}"
        if isinstance(value, dict) and depth < 4:
            yield from _mat_entries(value, f"{name}.", depth + 1)
        else:
            yield name, value, prefix


def _is_signal(value: Any) -> bool:
    return isinstance(value, np.ndarray) and value.dtype.kind in "iuf" and value.ndim in (1, 2) and value.size > 1


def _scalar(value: Any) -> float | None:
    if isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool):
        return float(value)
    if isinstance(value, np.ndarray) and value.dtype.kind in "iuf" and value.size == 1:
        return float(value.reshape(-1)[0])
    return None


def _describe(value: Any) -> str:
    if isinstance(value, np.ndarray):
        return f"{value.dtype} array of shape {value.shape}"
    return type(value).__name__


# MAT v5 data types (MathWorks, "MAT-File Format", Table 1-1): 8, 10 and 11 are reserved,
# 14 is miMATRIX, 15 miCOMPRESSED (top level only).
_MAT5_DATA_TYPES = frozenset({1, 2, 3, 4, 5, 6, 7, 9, 12, 13, 16, 17, 18})
_MI_MATRIX, _MI_COMPRESSED = 14, 15


def _mat5_problem(data: bytes, start: int, end: int, order: str, depth: int, in_matrix: bool = False) -> str | None:
    """Why the v5 elements in ``data[start:end]`` are malformed, or None.

    scipy.io.loadmat (1.17) indexes a table by an element's data type without a
    check, so a corrupt type crashes the process (a segmentation fault) instead of
    raising: the tags are walked here first.  Each element is a tag (type, bytes;
    or, for a small element, both in one uint32) and its data, padded to 8 bytes.
    """
    o = start
    kinds: list[tuple[int, int]] = []  # (data type, offset of the data) of each element
    while o + 8 <= end:
        mdtype, nbytes = np.frombuffer(data, dtype=f"{order}u4", count=2, offset=o).tolist()
        at = o + 8
        if mdtype >> 16:  # small data element: bytes in the upper half, data in the tag
            mdtype, nbytes, size, at = mdtype & 0xFFFF, mdtype >> 16, 8, o + 4
            if nbytes > 4:
                return f"a small data element at byte {o} declares {nbytes} bytes (at most 4)"
        else:
            size = 8 + nbytes + (-nbytes % 8 if mdtype != _MI_COMPRESSED else 0)
        if at + nbytes > end:
            return f"the element at byte {o} declares {nbytes} bytes but only {end - at} remain"
        kinds.append((mdtype, at))
        if mdtype == _MI_MATRIX and size > 8:
            problem = _mat5_problem(data, o + 8, o + 8 + nbytes, order, depth + 1, True) if depth < 32 else None
            if problem:
                return problem
        elif mdtype == _MI_COMPRESSED and depth == 0:
            try:
                inner = zlib.decompress(data[o + 8: o + 8 + nbytes])
            except zlib.error as exc:
                return f"the compressed element at byte {o} does not decompress ({exc})"
            problem = _mat5_problem(inner, 0, len(inner), order, depth + 1)
            if problem:
                return f"in the compressed element at byte {o}: {problem}"
        elif mdtype not in _MAT5_DATA_TYPES and not (mdtype == _MI_MATRIX and size == 8):
            return f"the element at byte {o} has data type {mdtype}, which is not a MAT v5 type"
        o += size
    if depth and kinds and kinds[0][0] == 6 and kinds[0][1] + 4 <= end and in_matrix:
        # inside a matrix: array flags (uint32: class, flags), dimensions, name, then the data.
        # A complex numeric or char array has a real and an imaginary part; scipy reads the
        # second without checking that it is there (a crash), so count them here.
        flags = int(np.frombuffer(data, dtype=f"{order}u4", count=1, offset=kinds[0][1])[0])
        mx_class, complex_ = flags & 0xFF, bool(flags & 0x800)
        parts = len(kinds) - 3
        need = {5: 3}.get(mx_class, 1 if 4 <= mx_class <= 15 else 0) + (complex_ and 4 <= mx_class <= 15)
        if parts < need:
            return (f"the array at byte {start - 8} (class {mx_class}{', complex' if complex_ else ''}) "
                    f"has {max(parts, 0)} data elements, not the {need} it needs")
    return None


def _mat4_problem(data: bytes) -> str | None:
    """Why the v4 matrices of ``data`` do not fit in it, or None.

    A v4 header (five int32: type MOPT, rows, columns, imaginary flag, name
    length) declares its array's size; a corrupt one makes scipy allocate
    it, a MemoryError, before it finds the file too short.
    """
    o = 0
    while o + 20 <= len(data):
        for order in "<>":
            mopt, rows, cols, imagf, namlen = np.frombuffer(data, dtype=f"{order}i4", count=5, offset=o).tolist()
            if 0 <= mopt <= 5000:  # scipy's own test of the byte order
                break
        else:
            return None  # not a v4 header: scipy says what is wrong
        itemsize = {0: 8, 1: 4, 2: 4, 3: 2, 4: 2, 5: 1}.get(mopt // 10 % 10, 8)
        size = 20 + namlen + rows * cols * itemsize * (2 if imagf == 1 else 1)
        if min(rows, cols, namlen) < 0 or o + size > len(data):
            return (f"the matrix at byte {o} declares {rows} x {cols} values ({size} bytes) "
                    f"but only {len(data) - o} remain")
        o += size
    return None


def _read_mat(path: Path, *, stacklevel: int, options: ReadOptions) -> Recording:
    """Format reader for MATLAB files (see :func:`read_mat_recording`)."""
    import scipy.io

    path, _ = check_file(path)
    with open_file(path) as f:
        head = f.read(520)
    v73 = (
        f"is a MATLAB v7.3 MAT-file (HDF5), which planetvib does not read; save it as v7 in MATLAB "
        f"(save('{path.name}', '-v7')) or write the array to .npy with h5py and numpy"
    )
    if head.startswith(b"MATLAB 7.3") or head[512:520] == _HDF5_MAGIC or head.startswith(_HDF5_MAGIC):
        raise RecordingError(path, v73)
    if len(head) >= 128 and head[126:128] in (b"IM", b"MI"):  # a v5/v7 file: check its tags
        data = path.read_bytes()
        problem = _mat5_problem(data, 128, len(data), "<" if head[126:128] == b"IM" else ">", 0)
        if problem:
            raise RecordingError(path, f"is not a readable MATLAB (v5, v7) MAT-file: {problem}")
    elif not head.startswith(b"MATLAB"):  # no text header: a v4 file
        problem = _mat4_problem(path.read_bytes())
        if problem:
            raise RecordingError(path, f"is not a readable MATLAB (v4) MAT-file: {problem}")
    try:
        mat = scipy.io.loadmat(path, simplify_cells=True)
    except NotImplementedError:  # scipy's way of saying v7.3
        raise RecordingError(path, v73) from None
    except MemoryError:
        raise
    except Exception as exc:
        raise _parser_failed(path, "is not a readable MATLAB (v4, v5, v7) MAT-file", exc) from exc
    entries = list(_mat_entries(mat))
    signals = {name: (value, parent) for name, value, parent in entries if _is_signal(value)}
    listing = [f"{name} ({_describe(value)})" for name, (value, _) in signals.items()]
    if options.variable is not None:
        if options.variable not in signals:
            found = {name: value for name, value, _ in entries}
            what = (
                f"{options.variable!r} is a {_describe(found[options.variable])}, not a numeric 1-D or 2-D array"
                if options.variable in found
                else f"{path.name} has no variable {options.variable!r}"
            )
            raise ConfigError(
                "variable",
                options.variable,
                f"one of the numeric arrays of {path}: {listing or 'none'}",
                hint=what,
            )
        name = options.variable
    elif len(signals) == 1:
        (name,) = signals
    elif not signals:
        raise RecordingError(
            path,
            "holds no numeric 1-D or 2-D array; its variables are: "
            + (", ".join(f"{n} ({_describe(v)})" for n, v, _ in entries) or "none"),
        )
    else:
        raise ConfigError(
            "variable",
            None,
            f"one of the numeric arrays of {path}: {listing}",
            hint="the file holds several; say which is the signal",
        )
    value, parent = signals[name]
    rate = _mat_rate(path, entries, parent, options)
    samples = value[:, None] if value.ndim == 1 else value
    if samples.shape[0] < samples.shape[1]:
        samples = samples.T  # samples run along the longer axis, whichever way it was saved
    columns = [samples[:, j] for j in range(samples.shape[1])]
    names = default_names(len(columns), options, path)
    return build_recording(
        path,
        source_format="mat",
        columns=columns,
        units=[UNKNOWN_UNIT] * len(names),
        selection=select_columns(path, names, options),
        sample_rate=rate,
        options=options,
    )


def _mat_rate(path: Path, entries: list, parent: str, options: ReadOptions) -> float:
    """The rate a MATLAB file declares (a scalar ``fs``, ...), next to the signal first."""
    declared = [
        (name, _scalar(value), where)
        for name, value, where in entries
        if name.rsplit(".", 1)[-1].lower() in MAT_RATE_NAMES and _scalar(value) is not None
    ]
    near = [(name, rate) for name, rate, where in declared if where == parent]
    declared = [(name, rate) for name, rate, _ in declared]
    candidates = near or declared
    if candidates:
        values = {v for _, v in candidates}
        if len(values) > 1:
            raise RecordingError(
                path, f"declares several different sample rates: {', '.join(f'{n} = {v:g}' for n, v in candidates)}"
            )
        name, rate = candidates[0]
        if not (math.isfinite(rate) and rate > 0):
            raise RecordingError(path, f"declares the sample rate {name} = {rate!r}, not a rate in Hz > 0")
        if options.sample_rate is not None and not math.isclose(options.sample_rate, rate, rel_tol=1e-9):
            raise ConfigError(
                "sample_rate",
                options.sample_rate,
                f"None or {rate!r} Hz, the rate {path} declares in {name!r}",
                hint="leave the option out, or correct the file",
            )
        return rate
    if options.sample_rate is None:
        raise missing_rate(
            path, f"has no scalar variable that gives it (named any of {', '.join(MAT_RATE_NAMES)})"
        )
    return options.sample_rate


# --- NPY --------------------------------------------------------------------------------------


def _read_npy(path: Path, *, stacklevel: int, options: ReadOptions) -> Recording:
    """Format reader for NumPy ``.npy`` files (see :func:`read_npy_recording`)."""
    path, _ = check_file(path)
    with open_file(path) as f:
        head = f.read(len(_NPY_MAGIC))
    if head.startswith(_ZIP_MAGIC):
        raise RecordingError(
            path, "is a NumPy .npz archive, not a .npy file; save the signal array alone with numpy.save"
        )
    if head != _NPY_MAGIC:
        raise RecordingError(
            path,
            f"is not a NumPy .npy file: it starts with {show_bytes(head)}, where .npy files "
            f"start with {show_bytes(_NPY_MAGIC)}",
        )
    try:
        array = np.load(path, allow_pickle=False)
    except MemoryError:
        raise
    except ValueError as exc:
        if "pickle" in str(exc):
            raise RecordingError(
                path,
                "holds an object array, which only unpickling can read, and planetvib never unpickles "
                "a file (unpickling can run any code); save a numeric array instead "
                "(numpy.save(path, x.astype(float)))",
            ) from None
        raise _parser_failed(path, "is not a readable .npy file", exc) from exc
    except Exception as exc:
        raise _parser_failed(path, "is not a readable .npy file", exc) from exc
    if array.dtype.kind not in "biuf":
        raise RecordingError(
            path, f"holds a {array.dtype} array; planetvib reads real numbers (bool, int, float)"
        )
    if array.ndim not in (1, 2):
        raise RecordingError(
            path, f"holds an array of shape {array.shape}; expected 1-D (n,) or 2-D (n_samples, n_channels)"
        )
    samples = array[:, None] if array.ndim == 1 else array
    if samples.shape[0] < samples.shape[1]:
        samples = samples.T  # samples run along the longer axis, as for MATLAB files
    if options.sample_rate is None:
        raise missing_rate(path, "is a .npy array, which does not record its sample rate")
    names = default_names(samples.shape[1], options, path)
    return build_recording(
        path,
        source_format="npy",
        columns=[samples[:, j] for j in range(samples.shape[1])],
        units=[UNKNOWN_UNIT] * len(names),
        selection=select_columns(path, names, options),
        sample_rate=options.sample_rate,
        options=options,
    )


# --- public readers ---------------------------------------------------------------------------


def read_csv_recording(
    path: str | os.PathLike,
    *,
    sample_rate: float | None = None,
    columns: list[str] | None = None,
    channels: dict[str, str] | None = None,
    time_column: str | None = None,
    speed_rad_s: float | None = None,
    channel_units: dict[str, str] | None = None,
) -> Recording:
    """Read delimited text (``.csv``, ``.txt``, ``.tsv``, each optionally ``.gz``).

    Leading blank and ``#`` lines are skipped.  The delimiter is a tab, a
    semicolon or a comma, whichever the first line holds (in that order),
    else runs of whitespace; the decimal mark is ``.``.  The first line is the
    header unless every field of it is a number.  Gzip is recognised by its
    magic bytes (a ``.gz`` name without them is an error).  Floats are read
    exactly as printed.

    Parameters
    ----------
    path : str or os.PathLike
        The file.
    sample_rate : float, optional
        Hz.  Required unless there is a time column; overrides the time
        column (a warning says so if they differ by more than 1 %).
    columns : list of str, optional
        Column names: for a file without a header (default ``ch0, ch1, ...``),
        or to replace the header.
    channels : dict of str to str, optional
        ``{channel: column}``, a column by name or 0-based position; the
        name ``tacho`` makes its column the tachometer.
    time_column : str, optional
        The column of times in seconds; by default the first column named
        ``t``, ``time``, ``time_s`` or ``timestamp`` (any case).  It must be
        uniform within 1 % (plus the resolution the times are printed to);
        the rate is the reciprocal of the least-squares interval and
        ``start_ns`` its first value.
    speed_rad_s : float, optional
        Input speed, rad/s, stored as the label ``speed_rad_s``.
    channel_units : dict of str to str, optional
        ``{channel: unit}``: the unit a channel's column is recorded in,
        ``"g"`` (standard gravity, 9.80665 m/s^2 exactly), ``"m/s^2"`` or
        ``"mm/s^2"``; the channel is converted to m/s^2 on read and its unit
        is ``"m/s^2"``.  Keyed by channel name: the name in ``channels``,
        else the column's own.

    Returns
    -------
    Recording
        Every column except the time column and ``tacho`` becomes a channel
        (unit ``"unknown"``, or ``"m/s^2"`` where ``channel_units`` converted
        it), unless ``channels`` says otherwise.

    Raises
    ------
    RecordingError
        If the file is not text or not delimited text, has no data rows, a
        non-uniform time column, or a non-numeric, empty or NaN cell in a
        column that is read (the message gives the line and column: such
        cells are never dropped or filled, the module's decision).
    ConfigError
        If the sample rate is missing (the error's field is ``sample_rate``),
        an option names a column the file lacks, or a unit of
        ``channel_units`` is not one of ``g``, ``m/s^2``, ``mm/s^2``.

    Examples
    --------
    Two accelerometers on ring 2, one recorded in g and one in mm/s^2:

    >>> import pathlib, tempfile
    >>> with tempfile.TemporaryDirectory() as folder:
    ...     path = pathlib.Path(folder) / "rig.csv"
    ...     _ = path.write_text("a1,a2\\n0.5,1000\\n-1,250\\n")
    ...     rec = read_csv_recording(path, sample_rate=2560.0,
    ...                              channels={"ring2.tan0": "a1", "ring2.rad0": "a2"},
    ...                              channel_units={"ring2.tan0": "g", "ring2.rad0": "mm/s^2"})
    >>> rec.channels, rec.units
    (['ring2.tan0', 'ring2.rad0'], ['m/s^2', 'm/s^2'])
    >>> rec.samples.tolist()
    [[4.903325, 1.0], [-9.80665, 0.25]]
    >>> read_csv_recording(path, sample_rate=2560.0, channel_units={"a1": "G"})
    Traceback (most recent call last):
    ...
    planetvib.errors.ConfigError: channel_units['a1']: got 'G', expected ... one of g, m/s^2, mm/s^2 ...
    """
    options = make_options(
        sample_rate=sample_rate, columns=columns, channels=channels, time_column=time_column,
        speed_rad_s=speed_rad_s, channel_units=channel_units,
    )
    return _read_csv(path, stacklevel=3, options=options)


def read_wav_recording(
    path: str | os.PathLike,
    *,
    sample_rate: float | None = None,
    columns: list[str] | None = None,
    channels: dict[str, str] | None = None,
    speed_rad_s: float | None = None,
    channel_units: dict[str, str] | None = None,
) -> Recording:
    """Read a WAV file (integer PCM of 8 to 64 bits, or float; any channel count).

    Parameters
    ----------
    path : str or os.PathLike
        The file.
    sample_rate : float, optional
        Hz; the header's rate is used, and a different one is an error.
    columns : list of str, optional
        Names of the WAV channels, default ``ch0, ch1, ...``.
    channels : dict of str to str, optional
        ``{channel: column}``, as for :func:`read_csv_recording`.
    speed_rad_s : float, optional
        Input speed, rad/s, stored as the label ``speed_rad_s``.
    channel_units : dict of str to str, optional
        ``{channel: unit}``, converted to m/s^2, as for :func:`read_csv_recording`.

    Returns
    -------
    Recording
        Samples in unit ``"FS"``, fractions of digital full scale: integer
        PCM divided by 2**(bits - 1) (8-bit PCM centred on 128 first), so
        the range is [-1, 1); float PCM as stored.  A WAV file does not say
        what a full scale is in physical units.

    Raises
    ------
    RecordingError
        If the file is not a readable PCM or float WAV file.
    ConfigError
        If ``sample_rate`` contradicts the header.

    Examples
    --------
    A two-channel 16-bit recorder file, its samples as fractions of full scale:

    >>> import pathlib, tempfile
    >>> from scipy.io import wavfile
    >>> pcm = np.array([[0, 16384], [-32768, 8192], [16384, -16384]], dtype=np.int16)
    >>> with tempfile.TemporaryDirectory() as folder:
    ...     path = pathlib.Path(folder) / "rig.wav"
    ...     wavfile.write(path, 8000, pcm)
    ...     rec = read_wav_recording(path, columns=["ring2.ax", "ring2.ay"])
    >>> rec.sample_rate, rec.channels, rec.units
    (8000.0, ['ring2.ax', 'ring2.ay'], ['FS', 'FS'])
    >>> rec.samples.tolist()
    [[0.0, 0.5], [-1.0, 0.25], [0.5, -0.5]]
    """
    options = make_options(
        sample_rate=sample_rate, columns=columns, channels=channels, speed_rad_s=speed_rad_s,
        channel_units=channel_units,
    )
    return _read_wav(path, stacklevel=3, options=options)


def read_mat_recording(
    path: str | os.PathLike,
    *,
    variable: str | None = None,
    sample_rate: float | None = None,
    columns: list[str] | None = None,
    channels: dict[str, str] | None = None,
    speed_rad_s: float | None = None,
    channel_units: dict[str, str] | None = None,
) -> Recording:
    """Read a MATLAB MAT-file of version 4, 5 or 7 (``scipy.io.loadmat``).

    Version 7.3 files are HDF5 and are refused with a message that says how
    to convert them.

    Parameters
    ----------
    path : str or os.PathLike
        The file.
    variable : str, optional
        The numeric 1-D or 2-D array that holds the signal; a struct field
        is ``s.x``.  Required if the file holds several (the error lists them).
    sample_rate : float, optional
        Hz.  Required unless the file has a scalar variable named ``fs``,
        ``sample_rate``, ``samplerate``, ``sampling_rate``, ``sr`` or
        ``srate`` (any case; one in the signal's own struct first), which a
        different ``sample_rate`` must not contradict.
    columns : list of str, optional
        Names of the array's columns, default ``ch0, ch1, ...``.
    channels : dict of str to str, optional
        ``{channel: column}``, as for :func:`read_csv_recording`.
    speed_rad_s : float, optional
        Input speed, rad/s, stored as the label ``speed_rad_s``.
    channel_units : dict of str to str, optional
        ``{channel: unit}``, converted to m/s^2, as for :func:`read_csv_recording`.

    Returns
    -------
    Recording
        Samples run along the array's longer axis (a 4 x 100000 array is 4
        channels); a square array has one sample per row.  Units ``"unknown"``.

    Raises
    ------
    RecordingError
        If the file is not a readable MAT-file (v7.3 included) or holds no
        numeric array.
    ConfigError
        If ``variable`` is needed or names no numeric array, or the sample
        rate is missing or contradicts the file.

    Examples
    --------
    A MAT-file with the signal and its rate ``fs``, saved as MATLAB's
    ``save('rig.mat', 'x', 'fs')`` would:

    >>> import pathlib, tempfile
    >>> import scipy.io
    >>> x = np.column_stack([np.linspace(0.0, 1.0, 5), np.linspace(0.0, -2.0, 5)])
    >>> with tempfile.TemporaryDirectory() as folder:
    ...     path = pathlib.Path(folder) / "rig.mat"
    ...     scipy.io.savemat(path, {"x": x, "fs": 2560.0})
    ...     rec = read_mat_recording(path, variable="x", columns=["ring2.ax", "ring2.ay"])
    >>> rec.sample_rate, rec.channels, rec.units
    (2560.0, ['ring2.ax', 'ring2.ay'], ['unknown', 'unknown'])
    >>> rec.channel("ring2.ay").tolist()
    [0.0, -0.5, -1.0, -1.5, -2.0]
    """
    options = make_options(
        variable=variable, sample_rate=sample_rate, columns=columns, channels=channels, speed_rad_s=speed_rad_s,
        channel_units=channel_units,
    )
    return _read_mat(path, stacklevel=3, options=options)


def read_npy_recording(
    path: str | os.PathLike,
    *,
    sample_rate: float | None = None,
    columns: list[str] | None = None,
    channels: dict[str, str] | None = None,
    speed_rad_s: float | None = None,
    channel_units: dict[str, str] | None = None,
) -> Recording:
    """Read a NumPy ``.npy`` array (``numpy.load`` with ``allow_pickle=False``).

    Parameters
    ----------
    path : str or os.PathLike
        The file: a 1-D or 2-D bool, integer or float array.  An object
        array is refused: reading it means unpickling, which can run code.
    sample_rate : float
        Hz; required (an array does not record it).
    columns : list of str, optional
        Names of the array's columns, default ``ch0, ch1, ...``.
    channels : dict of str to str, optional
        ``{channel: column}``, as for :func:`read_csv_recording`.
    speed_rad_s : float, optional
        Input speed, rad/s, stored as the label ``speed_rad_s``.
    channel_units : dict of str to str, optional
        ``{channel: unit}``, converted to m/s^2, as for :func:`read_csv_recording`.

    Returns
    -------
    Recording
        Samples run along the longer axis, as for MATLAB files.  Units ``"unknown"``.

    Raises
    ------
    RecordingError
        If the file is not a .npy file (an .npz archive included), holds an
        object, complex or structured array, or is not 1-D or 2-D.
    ConfigError
        If ``sample_rate`` is missing (the error's field is ``sample_rate``).

    Examples
    --------
    An array saved with ``numpy.save``, one accelerometer in g, the other
    the tachometer:

    >>> import pathlib, tempfile
    >>> with tempfile.TemporaryDirectory() as folder:
    ...     path = pathlib.Path(folder) / "rig.npy"
    ...     np.save(path, np.array([[0.5, 0.0], [-1.0, 1.0], [0.25, 0.0]]))
    ...     rec = read_npy_recording(path, sample_rate=2560.0, channels={"ring2.tan0": "0", "tacho": "1"},
    ...                              channel_units={"ring2.tan0": "g"})
    >>> rec.channels, rec.units, rec.sample_rate
    (['ring2.tan0'], ['m/s^2'], 2560.0)
    >>> rec.samples[:, 0].tolist(), rec.tacho.tolist()
    ([4.903325, -9.80665, 2.4516625], [0.0, 1.0, 0.0])

    Without ``sample_rate`` (an array does not record it) the error names it:

    >>> with tempfile.TemporaryDirectory() as folder:
    ...     path = pathlib.Path(folder) / "rig.npy"
    ...     np.save(path, np.zeros((3, 2)))
    ...     read_npy_recording(path)
    Traceback (most recent call last):
    ...
    planetvib.errors.ConfigError: sample_rate: got None, expected the sample rate in Hz, because ...
    """
    options = make_options(
        sample_rate=sample_rate, columns=columns, channels=channels, speed_rad_s=speed_rad_s,
        channel_units=channel_units,
    )
    return _read_npy(path, stacklevel=3, options=options)
