"""``planetvib score`` of one recording from a cold start against the same file scored in-process (issue 18).

"Cold" is what a user meets: a new process (``planetvib score FILE --model MODEL.skops``) that imports
planetvib, loads the model and computes the features, with numba's on-disk cache already warm (one run
first, not counted) and the OS file cache warm.  "Warm" is the same file scored in a process that has
already loaded the model and scored once: ``TrainedModel.score_files([FILE])`` (its features and the
verdict), and ``score_table`` of its feature table (the verdict alone).  Both are measured in the same run; each figure is the median of ``--runs`` runs, the cold one
as wall time and as the CPU time of the child process (user + system: less disturbed by other work on a
shared machine than the wall time).

Run: ``python bench/cold_score.py --model demo/model.skops [FILE] [--runs 5] [--profile] [--as-is]``.
Without FILE a 10 s recording is simulated (``planetvib simulate --duration 10``) into a temporary
folder.  The cold runs get Python's bytecode cache (an installed planetvib has its ``.pyc`` files; in an
environment with ``PYTHONDONTWRITEBYTECODE`` every run would compile planetvib's modules again), kept
in a folder of its own; ``--as-is`` runs them in the environment as it is.  ``--profile`` adds, for one
more cold run each, the largest imports (``python -X importtime``, cumulative) and the slowest functions
of ``cProfile``.  Each cold run is followed by one with ``PLANETVIB_SCORE_SERIAL=1`` (the features computed after the
model has loaded, in one process, as before the forked feature process): their ratio is measured
under the same load.  Last line ``cold_s=<a> cold_cpu_s=<b> serial_s=<e> warm_s=<c> warm_table_s=<d>``.

Measured (issue 18; AMD EPYC, 2 cores shared with up to five other jobs, load 1.5 to 3; the demo's
model, 647 features, and a 10 s ``planetvib simulate`` recording; cold, bytecode cached, median of 5 to 7
runs interleaved with the code before the change, the fastest run in brackets; two sessions, then
the first one's runs that compiled planetvib's modules each time)::

                      session 1     session 2     compiling
    before (208706a)  5.3 s (4.5)   6.1 s (5.0)   5.1 s (4.6)
    after             2.9 s (2.8)   4.0 s (3.3)   3.1 s (2.9)
    warm, in-process: score_files 0.24 s (its features 0.18 s of it), score_table of the table 0.06 s

What each change took off (the same machine, s): the interpreter's exit, whose garbage collections
went over some 210 000 objects, 0.8-1.2 -> 0.1 (``gc.freeze`` at exit, ``cli/_score.py``); ``import
skops.io``, which imported every module of scikit-learn to list its estimators, 0.7-1.7 -> 0.3-0.7
(``detect/_files.skops_io``); the features with one BLAS thread instead of two waiting for each other,
0.7-2.9 -> 0.5 (``TrainedModel.feature_table``); skops' audit made once instead of twice, 0.1-0.2; the
lazy ``planetvib.detect`` (PEP 562) and the learners imported in their factories: not measurable (the
modules scoring needs, scikit-learn's base, model selection and linear models, bring most of the rest).
What remained then, idle to loaded: numpy and pandas 0.35-0.5, SciPy's statistics imported by
scikit-learn 0.55-0.9 (its docstrings are rewritten at import), scikit-learn and the detect modules
0.15-0.3, skops 0.2-0.5 (its default list of SciPy ufuncs searches every loaded module for each), the
model's construction 0.4-0.6 (most of it importing the feature stage to find a feature's channel), the
features 0.5-0.8 (numba's cached kernels, some 0.25 of it), the verdict 0.05-0.1.

Measured again (issue 18's last session, 2026-12-25, AMD EPYC, 2 cores, idle: load 0.1-0.8, two CPU-bound
processes ran side by side at full speed; the demo's model of that session, 647 features; ``--runs 7``,
each cold run followed by one with ``PLANETVIB_SCORE_SERIAL=1``)::

                                                      cold, forked    cold, one process   ratio
    7165a09 (features in a forked child)              2.08 s          2.09 s              0.99
    after (the collector off during the imports)      1.67 s          1.79 s              0.94
    warm, in-process: score_files 0.16 s, score_table of the table 0.06 s

What each change took off: the feature stage no longer imported to find a feature's channel
(``vocab.FEATURE_HEADS``), 0.45 s out of the model's loading (the features import it anyway, so a
one-process score gained nothing by it; a forked one needs it, else the parent imports numba too); the
feature report sent back as plain fields (unpickling a ``FeatureReport`` imported the feature stage in
the parent), 0.15-0.2 s; the cyclic garbage collector off during the imports and the model's loading,
everything then alive frozen (``cli/_score._imports_done``), 0.3-0.4 s.  The forked child alone buys
little (0.99 before the collector's change, 0.94 after): it runs the features some 40 % slower than one
process does (the two processes share the caches and the memory bus, and the child's first writes copy
the parent's pages), and the parent's half (scikit-learn, skops, the model, 0.5 s) is shorter than the
child's (numba, the feature modules, the features of the file, 0.7-1.0 s).  On a loaded machine (no
free core) both take 2.7-3.4 s.
"""
from __future__ import annotations

import argparse
import os
import re
import resource
import statistics
import subprocess
import sys
import tempfile
import time
import warnings
from pathlib import Path

from _machine import cpu_name  # bench/_machine.py (bench/ is the script's folder, first on sys.path)


def entry() -> list[str]:
    """How a user starts planetvib: this interpreter's ``planetvib`` script, else ``python -m``."""
    script = Path(sys.executable).with_name("planetvib")
    return [str(script)] if script.is_file() else [sys.executable, "-m", "planetvib.cli.main"]


def as_python(argv: list[str], *flags: str) -> list[str]:
    """``argv`` (from :func:`entry`) run by this interpreter with ``flags`` before the script."""
    return [sys.executable, *flags] + (argv if argv[0] != sys.executable else argv[1:])


def child_env(as_is: bool) -> dict:
    """The environment of the cold runs: this one, with Python's bytecode cache on (an installed planetvib
    has its ``.pyc`` files, which pip writes; ``PYTHONDONTWRITEBYTECODE`` would compile planetvib's
    modules in every run), kept in a folder of its own (``PYTHONPYCACHEPREFIX``, not beside the sources)."""
    env = dict(os.environ)
    if not as_is:
        env.pop("PYTHONDONTWRITEBYTECODE", None)
        env["PYTHONPYCACHEPREFIX"] = str(Path(tempfile.gettempdir()) / "planetvib-bench-pycache")
    return env


def run_cold(argv: list[str], env: dict) -> tuple[float, float]:
    """One cold run: (wall s, CPU s of the child: user + system)."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t = time.perf_counter()
    done = subprocess.run(argv, capture_output=True, text=True, env=env)
    wall = time.perf_counter() - t
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if done.returncode != 0:
        raise SystemExit(f"{' '.join(argv)} failed ({done.returncode}):\n{done.stderr}")
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def warm_times(model: Path, path: Path, runs: int) -> tuple[list[float], list[float]]:
    """A model loaded once, after one call that is not counted: the times of ``score_files([path])``
    (the features and the verdict) and of ``score_table`` of its feature table (the verdict alone)."""
    from planetvib.detect import TrainedModel

    def timed(fn):
        out = []
        for _ in range(runs):
            t = time.perf_counter()
            fn()
            out.append(time.perf_counter() - t)
        return out

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        tm = TrainedModel.from_file(model)
        tm.score_files([path])
        files = timed(lambda: tm.score_files([path]))
        df, _ = tm.feature_table([path])
        table = timed(lambda: tm.score_table(df, read_options={}))
    return files, table


def import_times(argv: list[str], env: dict, top: int = 15) -> list[tuple[float, str]]:
    """The ``top`` largest imports of one cold run (cumulative s, at most three levels deep), from
    ``python -X importtime``."""
    done = subprocess.run(as_python(argv, "-X", "importtime"), capture_output=True, text=True, env=env)
    rows = []
    for line in done.stderr.splitlines():
        m = re.match(r"import time:\s+\d+ \|\s+(\d+) \| ( *)(\S+)", line)
        if m and len(m[2]) <= 5:
            rows.append((int(m[1]) / 1e6, " " * len(m[2]) + m[3]))
    return sorted(rows, reverse=True)[:top]


def profile_top(argv: list[str], env: dict, top: int = 25) -> str:
    """The slowest functions (cumulative) of one cold run under cProfile."""
    import io
    import pstats

    with tempfile.TemporaryDirectory() as d:
        out = Path(d) / "score.prof"
        subprocess.run(as_python(argv, "-m", "cProfile", "-o", str(out)), capture_output=True, check=True,
                       env=env)
        s = io.StringIO()
        pstats.Stats(str(out), stream=s).sort_stats("cumulative").print_stats(top)
        return s.getvalue()


def simulated(folder: Path) -> Path:
    """A 10 s recording of ``planetvib simulate`` (its default scenario)."""
    path = folder / "r10.mcap"
    subprocess.run(entry() + ["simulate", "--duration", "10", "--quiet", "-o", str(path)], check=True,
                   capture_output=True)
    return path


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("file", nargs="?", type=Path, help="the recording (default: a 10 s simulation)")
    ap.add_argument("--model", type=Path, required=True, help="a model file (planetvib demo writes one)")
    ap.add_argument("--runs", type=int, default=5, help="runs of each (median)")
    ap.add_argument("--profile", action="store_true", help="import times and cProfile of one cold run")
    ap.add_argument("--as-is", action="store_true",
                    help="the cold runs in this environment as it is (PYTHONDONTWRITEBYTECODE included)")
    a = ap.parse_args()
    os.environ.setdefault("NUMBA_CACHE_DIR", str(Path(tempfile.gettempdir()) / "nb_cache"))
    env = child_env(a.as_is)
    with tempfile.TemporaryDirectory() as d:
        path = a.file or simulated(Path(d))
        size_mb = path.stat().st_size / 1e6
        argv = entry() + ["score", str(path), "--model", str(a.model)]
        serial_env = {**env, "PLANETVIB_SCORE_SERIAL": "1"}
        run_cold(argv, env)                             # numba's cache, the bytecode and the OS file cache
        cold, serial = [], []
        for _ in range(a.runs):                         # interleaved: both meet the same load
            cold.append(run_cold(argv, env))
            serial.append(run_cold(argv, serial_env))
        files, table = warm_times(a.model, path, a.runs)
        if a.profile:
            print("largest imports of a cold run (cumulative s, python -X importtime; indented by import depth):")
            for s, name in import_times(argv, env):
                print(f"  {s:6.3f}  {name}")
            print(profile_top(argv, env))
    wall, cpu = statistics.median(w for w, _ in cold), statistics.median(c for _, c in cold)
    bytecode = "as the environment has it" if a.as_is else "bytecode cached"
    print(f"planetvib score of {path.name} ({size_mb:.1f} MB) with {a.model.name}, CPU {cpu_name()}, "
          f"median of {a.runs}:")
    print(f"  cold (new process, {bytecode}): {wall:.2f} s wall, {cpu:.2f} s CPU   (wall of each run: "
          + ", ".join(f"{w:.2f}" for w, _ in cold) + ")")
    sw, sc = statistics.median(w for w, _ in serial), statistics.median(c for _, c in serial)
    print(f"  cold, features after the model in one process (PLANETVIB_SCORE_SERIAL=1): {sw:.2f} s wall, "
          f"{sc:.2f} s CPU   (wall of each run: " + ", ".join(f"{w:.2f}" for w, _ in serial) + f"); "
          f"forked / serial wall {wall / sw:.2f}")
    print(f"  load average at the end: {', '.join(f'{v:.1f}' for v in os.getloadavg())}")
    print(f"  warm (in-process): score_files {statistics.median(files):.3f} s, score_table of its features "
          f"{statistics.median(table):.3f} s")
    print(f"cold_s={wall:.2f} cold_cpu_s={cpu:.2f} serial_s={sw:.2f} warm_s={statistics.median(files):.3f} "
          f"warm_table_s={statistics.median(table):.3f}")


if __name__ == "__main__":
    main()
