"""Peak memory of the feature stage's parent against the number of files (issue 18).

One short recording (``--duration`` s of the default scenario: ring 2's
three channels, the tachometer, the two shaft encoders) is linked ``N``
times into a folder, and each method runs in a fresh process on it with one
worker (in-process, so the peak includes one file's extraction, which does
not depend on ``N``):

* ``table``: :func:`planetvib.features.feature_table` then ``save_features``
  (every row in the parent until the one parquet file is written);
* ``stream``: :func:`planetvib.features.write_feature_table` (each file's
  rows to a part file as computed, then streamed into the table a row group
  at a time).

Printed per ``N``: the peak resident set (``ru_maxrss``) of each, its wall
time, the rows written, and the peak's growth per 1,000 files between the
smallest and the largest ``N``.  What a user would use instead is the
in-memory table, measured in the same run.

Measured (2026-12-18, AMD EPYC, shared machine, ``--files 500,5000 --duration 0.5``): peak RSS
374.8 / 1,029.9 MiB (table) against 356.0 / 420.2 MiB (stream), growing 145.6 against 14.3 MiB per
1,000 files; what still grows with the streamed table is the parent's bookkeeping (each file's path
and manifest labels, its report entry), about 14 KB a file.

Run::

    python bench/features_memory.py [--files 500,5000] [--duration 1.0]
"""
from __future__ import annotations

import argparse
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from _machine import cpu_name  # bench/_machine.py (bench/ is the script's folder, first on sys.path)

CHILD = r"""
import resource, sys, time
from planetvib.features import feature_table, save_features, write_feature_table
method, folder, out = sys.argv[1:4]
t = time.perf_counter()
if method == "table":
    df, rep = feature_table([folder], progress=False)
    save_features(df, out)
else:
    rep = write_feature_table([folder], out, progress=False)
print(rep.n_windows, time.perf_counter() - t, resource.getrusage(resource.RUSAGE_SELF).ru_maxrss)
"""


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--files", default="500,5000", help="numbers of files, comma list")
    ap.add_argument("--duration", type=float, default=1.0, help="s of the one recording (at least one 4-revolution window: 0.47 s at 121 rad/s)")
    args = ap.parse_args(argv)
    from planetvib.data import write_recording
    from planetvib.sim import Scenario, simulate

    counts = [int(x) for x in args.files.split(",")]
    print(f"CPU: {cpu_name()}; python {platform.python_version()}")
    with tempfile.TemporaryDirectory(prefix="pv-mem-") as tmp:
        tmp = Path(tmp)
        res = simulate(Scenario(duration_s=args.duration, snr_db=20.0))
        src = tmp / "one.mcap"
        write_recording(src, samples=res.samples, sample_rate=res.sample_rate, channels=res.channels,
                        units=res.units, labels=res.labels, tacho=res.tacho, encoders=res.encoders)
        rows = {}
        for n in counts:
            folder = tmp / f"n{n}"
            folder.mkdir()
            for i in range(n):
                os.symlink(src, folder / f"r{i:06d}.mcap")
            for method in ("table", "stream"):
                out = tmp / f"{method}{n}.parquet"
                t0 = time.perf_counter()
                p = subprocess.run([sys.executable, "-c", CHILD, method, str(folder), str(out)], capture_output=True,
                                   text=True, check=True)
                windows, wall, rss_kb = p.stdout.split()[-3:]
                rows[(n, method)] = (int(windows), float(wall), int(rss_kb) / 1024.0)
                print(f"{n:6d} files  {method:6s}: peak RSS {int(rss_kb) / 1024:8.1f} MiB, {float(wall):7.1f} s, "
                      f"{windows} windows, {out.stat().st_size / 1e6:.1f} MB  (process {time.perf_counter() - t0:.1f} s)",
                      flush=True)
        lo, hi = min(counts), max(counts)
        if hi > lo:
            for method in ("table", "stream"):
                g = (rows[(hi, method)][2] - rows[(lo, method)][2]) / (hi - lo) * 1000
                print(f"{method:6s}: peak RSS grows {g:.2f} MiB per 1,000 files")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
