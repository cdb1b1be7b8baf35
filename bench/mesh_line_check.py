"""The domain check's mesh-line rule on recordings read at their rate and at wrong rates (issue 18).

``planetvib score`` tests that the mesh line and its sidebands sit in a file's spectrum where the
model's kinematics put them (``planetvib.detect._domain.mesh_line_check``).  This measures it where a
user meets it: the paper preset's ring 2 channels (``ring2.alpha_z``, ``ring2.ax``, ``ring2.ay``, the
default scenario's), runs of ``--duration`` s at 20 dB at each of ``--speeds`` rad/s, 0 and 40 µm,
random phases.  The template's weights are those a model trained on these runs records
(``kinematics_domain`` of their own feature rows).  Each run is then checked at its true sample rate
and with the rate given as 0.95, 0.9, 0.8, 0.5, 1.25 and 2 times it, at the stated speed (a CSV
without a tachometer: the speed agreement rule, which a tachometer adds, is not involved).

Printed per rate factor: how many runs the rule says "in place", "out of place" and "not checked",
and the range of ``match_ratio`` (the template where expected against the best-fitting scale, above
the spectrum's floor) and of ``prominence`` (the best match over the floor).

Measured (2026-12-25, AMD EPYC, 2 cores shared with another job; the defaults: 110, 180, 250, 320,
390 rad/s, 1 s runs), the rule as it is now (whitened spectrum, three harmonics)::

    factor  in place  out  not checked  match_ratio  prominence
    1.00    10        0    0            0.62-1.00    2.0-3.4
    0.95    0         10   0            0.00-0.41    2.0-3.3
    0.90    0         10   0            0.00-0.08    2.0-3.2
    0.80    0         10   0            0.00-0.17    1.9-3.1
    0.50    8         2    0            0.37-0.86    1.9-2.8
    1.25    0         10   0            0.00-0.23    2.1-3.5
    2.00    1         9    0            0.01-0.57    2.2-3.5

Gaussian white noise (1 and 10 s, three channels, at 110, 250 and 390 rad/s) has a prominence of
1.02-1.10.  Before (commit
51b0b8a: the first harmonic alone, the raw spectrum normalised by its power, the ratio of the raw
matches) the same runs gave, at the right rate, 5 of 10 in place (match_ratio 0.33-0.99): the second
harmonic, near a ring-2 resonance, matched a pattern scaled by about 2 better than the first harmonic
matched itself, so that the demo's own fresh recording at 250 rad/s, and a healthy run at 250 rad/s,
were called out of domain with "the recording's sample rate would be 13143 Hz"; at 0.8 times the rate
1 of 10 in place, at 0.5 times 7.  Read at half its rate a recording shows its second harmonic (with
every other sideband) where the first is expected: the rule cannot tell these apart, as the 0.5 row
shows; the speed agreement (a tachometer or an input encoder) and the feature ranges remain for it.

Run: ``python bench/mesh_line_check.py [--speeds 110,180,250,320,390] [--duration 1.0]``.
"""
from __future__ import annotations

import argparse
import warnings
from pathlib import Path

import numpy as np

from _machine import cpu_name  # bench/_machine.py (bench/ is the script's folder, first on sys.path)

FACTORS = (1.0, 0.95, 0.9, 0.8, 0.5, 1.25, 2.0)
CHANNELS = ("ring2.alpha_z", "ring2.ax", "ring2.ay")


def simulate_runs(speeds, duration_s: float):
    """One run per speed and level (0, 40 µm): its rate, its ring-2 samples and its feature rows."""
    import pandas as pd
    from planetvib.data import Recording
    from planetvib.features import extract_features
    from planetvib.sim import Scenario, simulate

    runs = []
    for sp in speeds:
        for ecc in (0.0, 40.0):
            sc = Scenario(speed_rad_s=sp, eccentricity_um=ecc, duration_s=duration_s, snr_db=20.0,
                          seed=int(sp) + int(ecc))
            sim = simulate(sc, progress=False)
            rec = Recording(path=Path(f"run_{sp:g}_{ecc:g}.mcap"), sample_rate=sim.sample_rate,
                            channels=list(sim.channels), units=list(sim.units), samples=sim.samples,
                            tacho=sim.tacho, tacho_rate=sim.sample_rate, labels=dict(sim.labels), scenario=None,
                            truncated=False, start_ns=0, encoders=sim.encoders)
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                rows = extract_features(rec)
            cols = [list(sim.channels).index(c) for c in CHANNELS]
            runs.append({"speed": sp, "ecc": ecc, "fs": sim.sample_rate, "x": np.asarray(sim.samples)[:, cols],
                         "rows": rows})
    return runs, pd.concat([r["rows"] for r in runs], ignore_index=True)


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--speeds", default="110,180,250,320,390", help="input speeds, rad/s")
    ap.add_argument("--duration", type=float, default=1.0, help="each run's duration, s")
    a = ap.parse_args(argv)
    from planetvib.detect._domain import kinematics_domain, mesh_line_check

    speeds = [float(v) for v in a.speeds.split(",")]
    runs, rows = simulate_runs(speeds, a.duration)
    names = [c for c in rows.columns if c.startswith("ring2.")]
    kin = kinematics_domain(rows, X=rows[names].to_numpy(float), feature_names=names)
    kset = kin["sets"][0]
    print(f"{cpu_name()}; {len(runs)} runs of {a.duration:g} s at {', '.join(f'{v:g}' for v in speeds)} rad/s, "
          f"0 and 40 µm, 20 dB; channels {', '.join(CHANNELS)}")
    print("factor  in place  out  not checked  match_ratio  prominence")
    for fac in FACTORS:
        ds = [mesh_line_check(kset, r["x"], r["fs"] * fac, r["speed"], weights=kin["line_weights"]) for r in runs]
        inp = sum(bool(d.get("in_place")) for d in ds if d["checked"])
        out = sum(not d["in_place"] for d in ds if d["checked"])
        mr = [d["match_ratio"] for d in ds if "match_ratio" in d]
        pr = [d["prominence"] for d in ds if "prominence" in d]
        print(f"{fac:<6.2f}  {inp:<8d}  {out:<3d}  {len(ds) - inp - out:<11d}  "
              f"{min(mr):.2f}-{max(mr):.2f}    {min(pr):.1f}-{max(pr):.1f}")
        if fac == 1.0:
            print("        at the true rate, per run (speed, µm, match_ratio, scale): "
                  + "; ".join(f"{r['speed']:g} {r['ecc']:g} {d.get('match_ratio', float('nan')):.2f} "
                              f"{d.get('scale', float('nan')):.3f}" for r, d in zip(runs, ds)))


if __name__ == "__main__":
    main()
