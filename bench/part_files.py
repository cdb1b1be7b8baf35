"""The feature stage's checkpoint parts: size, write and read time, against pyarrow's defaults (issue 18).

A part holds one recording's rows (a few windows of ~1,100 columns), so its
footer is most of it.  ``features._table._write_part`` writes it without
statistics, dictionary pages or a stored Arrow schema, the attrs once in the
footer; the alternative a user would reach for is ``pyarrow.parquet.write_table``
with its defaults (what ``_write_part`` did before, the attrs in the schema).
Both are written and read back (``_read_part``, the final table's pass;
``_load_part``, a resumed run's) in the same run, from the features of one
recording of the default scenario (``planetvib.sim.simulate``, 2 s, 30 µm,
20 dB), and the frames they give back are checked equal.

Measured (2026-12-25, AMD EPYC, 2 cores shared with a test run and a benchmark; the best of 10), one part of 4
rows x 692 columns:

==================  =======  =======  =======  =======  ========
                    size     footer   write    read     resume
==================  =======  =======  =======  =======  ========
pyarrow defaults    295 kB   212 kB   41.7 ms  30.9 ms  66.5 ms
``_write_part``     125 kB   86 kB    33.0 ms  33.0 ms  68.9 ms
==================  =======  =======  =======  =======  ========

Ratios 0.42 (size), 0.79 (write), 1.07 (read), 1.04 (resume): less than half the checkpoint's disk, a fifth
less of each worker's writing, the reads the same within the machine's noise.

Run::

    python bench/part_files.py [--repeat 30]
"""
from __future__ import annotations

import argparse
import os
import platform
import tempfile
import time
from pathlib import Path

from _machine import cpu_name  # bench/_machine.py (bench/ is the script's folder, first on sys.path)


def write_default(folder: Path, key: str, df, ws) -> None:
    """A part as ``pyarrow.parquet.write_table`` writes it by default, the attrs in the schema's metadata."""
    import pyarrow.parquet as pq

    import planetvib.features._table as T

    table = T._arrow_table(df).replace_schema_metadata(T._attrs_metadata({**df.attrs, "warnings": list(ws)}))
    pq.write_table(table, folder / f"{key}.parquet")


def timed(fn, repeat: int) -> float:
    """The best of ``repeat`` calls, s (the least disturbed by the machine's other work)."""
    best = float("inf")
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t)
    return best


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeat", type=int, default=30, help="calls of each, the best kept")
    args = ap.parse_args(argv)
    import pandas as pd
    import pyarrow.parquet as pq

    import planetvib.features._table as T
    from planetvib.data import Recording
    from planetvib.features import extract_features
    from planetvib.sim import Scenario, simulate

    print(f"CPU: {cpu_name()}; python {platform.python_version()}")
    res = simulate(Scenario(duration_s=2.0, snr_db=20.0, seed=1, eccentricity_um=30.0))
    rec = Recording(path=Path("run.mcap"), sample_rate=res.sample_rate, channels=list(res.channels),
                    units=list(res.units), samples=res.samples, tacho=res.tacho, tacho_rate=res.sample_rate,
                    labels=dict(res.labels), scenario=None, truncated=False, start_ns=0, encoders=res.encoders)
    df = extract_features(rec)
    print(f"one part: {df.shape[0]} rows x {df.shape[1]} columns")
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        rows = {}
        for name, write in (("pyarrow defaults", write_default), ("_write_part", T._write_part)):
            key = name.replace(" ", "_")
            w = timed(lambda: write(folder, key, df, []), args.repeat)
            path = folder / f"{key}.parquet"
            r = timed(lambda: T._read_part(path), args.repeat)
            load = timed(lambda: T._load_part(folder, key), args.repeat)
            rows[name] = (os.path.getsize(path), pq.ParquetFile(path).metadata.serialized_size, w, r, load)
        a, b = (T._load_part(folder, k)[0] for k in ("pyarrow_defaults", "_write_part"))
        pd.testing.assert_frame_equal(a, b)
        assert a.attrs == b.attrs
    print(f"{'':18s} {'size':>9s} {'footer':>9s} {'write':>9s} {'read':>9s} {'resume':>9s}")
    for name, (size, footer, w, r, load) in rows.items():
        print(f"{name:18s} {size / 1e3:7.0f} kB {footer / 1e3:7.0f} kB {w * 1e3:6.1f} ms {r * 1e3:6.1f} ms "
              f"{load * 1e3:6.1f} ms")
    d, p = rows["pyarrow defaults"], rows["_write_part"]
    print(f"ratio _write_part / defaults: size {p[0] / d[0]:.2f}, write {p[2] / d[2]:.2f}, read {p[3] / d[3]:.2f}, "
          f"resume {p[4] / d[4]:.2f} (the frames read back equal)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
