"""Held-out-seed balanced accuracy per channel subset of one feature table (issue 16).

The same evaluation (``planetvib.detect.evaluate``: grouped folds, and the
held-out dataset seeds, per speed, windows and file verdicts) on the
feature table restricted to each subset of its channels: the rigid-body
channels of ring 2 with the encoders (the figures of the encoder issue),
one positioned accelerometer (tangential and radial, or tangential alone)
with the encoders, the positioned accelerometer alone, the encoders alone.
The shared ``input.speed_rad_s`` stays in every subset.

The table must come from a dataset with a positioned accelerometer, e.g.::

    planetvib generate -o ds16a --accelerometers 0 --seeds 16 --snr-db 20
    planetvib features ds16a -o ds16a.parquet
    python bench/channel_subsets.py ds16a.parquet [--model patterns] [--angle 0] [--json out.json]

Measured (2026-12-18, 288 runs: 9 levels, 121 and 378 rad/s, 16 seeds,
20 dB; the pattern estimator; windows (file verdicts)):

| channels | 121 rad/s | 378 rad/s | MAE |
| --- | --- | --- | --- |
| ring2 alpha_z, ax, ay + encoders | 0.960 (0.974) | 0.973 (0.984) | 2.48 µm |
| tan0 + rad0 + encoders | 0.967 (0.979) | 0.986 (0.990) | 2.19 µm |
| tan0 + encoders | 0.960 (0.974) | 0.973 (0.974) | 2.31 µm |
| tan0 + rad0 | 0.846 (0.888) | 0.852 (0.867) | 4.99 µm |
| tan0 | 0.838 (0.852) | 0.825 (0.823) | 5.38 µm |
| encoders | 0.756 (0.745) | 0.792 (0.826) | 4.66 µm |

Measured again (2026-12-25, after the positioned channels' single anti-alias pass, 208706a), on
ds16a (base seed 0) / ds16b (``--base-seed 1``), windows (file verdicts):

| channels | 121 rad/s | 378 rad/s | MAE |
| --- | --- | --- | --- |
| all: rigid + tan0 + rad0 + encoders | 0.961 (0.979) / 0.967 (0.990) | 0.980 (0.984) / 0.985 (1.000) | 2.25 / 2.05 µm |
| ring2 alpha_z, ax, ay + encoders | 0.960 (0.982) / 0.956 (0.971) | 0.978 (0.984) / 0.976 (0.977) | 2.53 / 2.30 µm |
| tan0 + rad0 + encoders | 0.972 (0.979) / 0.965 (0.990) | 0.983 (0.984) / 0.990 (0.992) | 2.28 / 2.08 µm |
| tan0 + encoders | 0.967 (0.974) / 0.960 (0.977) | 0.963 (0.974) / 0.988 (1.000) | 2.31 / 2.21 µm |
| encoders | 0.751 (0.750) / 0.730 (0.753) | 0.789 (0.812) / 0.834 (0.849) | 4.62 / 4.58 µm |

With windows of 8 carrier revolutions instead of 4 (``planetvib features ds16a -o ds16a_w8.parquet
--window-revs 8``, the same for ds16b; 2026-12-25, at 22e4bac), windows (file verdicts),
ds16a / ds16b: no gain that holds over both datasets, so the default stays 4:

| channels | 121 rad/s | 378 rad/s | MAE |
| --- | --- | --- | --- |
| all: rigid + tan0 + rad0 + encoders | 0.970 (0.984) / 0.949 (0.974) | 0.982 (0.984) / 0.978 (0.995) | 2.34 / 2.05 µm |
| ring2 alpha_z, ax, ay + encoders | 0.966 (0.974) / 0.953 (0.966) | 0.968 (0.982) / 0.967 (0.969) | 2.57 / 2.42 µm |
| tan0 + rad0 + encoders | 0.967 (0.984) / 0.967 (0.974) | 0.983 (0.982) / 0.990 (0.992) | 2.23 / 2.03 µm |
| tan0 + encoders | 0.975 (0.990) / 0.971 (0.969) | 0.990 (0.995) / 0.986 (0.992) | 2.24 / 2.10 µm |
| encoders | 0.812 (0.807) / 0.792 (0.794) | 0.812 (0.820) / 0.861 (0.862) | 4.23 / 4.01 µm |

After the pattern estimator's noise-bias correction (2026-12-25, ee6eabc: ``sqrt(max(sum p^2 - sum v/2, 0))``
over the parts the features see, ``detect/_patterns.py``), windows of 4 revolutions, ds16a / ds16b, windows
(file verdicts):

| channels | 121 rad/s | 378 rad/s | MAE |
| --- | --- | --- | --- |
| all: rigid + tan0 + rad0 + encoders | 0.960 (0.990) / 0.963 (0.990) | 0.982 (0.984) / 0.989 (1.000) | 2.20 / 1.97 µm |
| ring2 alpha_z, ax, ay + encoders | 0.969 (0.974) / 0.956 (0.971) | 0.982 (0.984) / 0.977 (0.992) | 2.48 / 2.21 µm |
| tan0 + rad0 + encoders | 0.972 (0.979) / 0.965 (0.995) | 0.985 (0.990) / 0.990 (0.992) | 2.23 / 1.98 µm |
| tan0 + encoders | 0.965 (0.974) / 0.960 (0.977) | 0.976 (0.990) / 0.988 (1.000) | 2.24 / 2.13 µm |
| tan0 + rad0 | 0.842 (0.888) / 0.880 (0.898) | 0.842 (0.852) / 0.877 (0.898) | 5.11 / 4.68 µm |
| tan0 | 0.841 (0.862) / 0.853 (0.865) | 0.822 (0.818) / 0.860 (0.878) | 5.31 / 5.08 µm |
| encoders | 0.812 (0.810) / 0.740 (0.768) | 0.806 (0.839) / 0.852 (0.865) | 4.67 / 4.57 µm |

With twice the runs (2026-12-25, at 03bb813): ds32, ``planetvib generate -o ds32 --accelerometers 0 --seeds 32
--base-seed 2 --snr-db 20`` (576 runs), windows (file verdicts):

| channels | 121 rad/s | 378 rad/s | MAE |
| --- | --- | --- | --- |
| all: rigid + tan0 + rad0 + encoders | 0.984 (1.000) | 0.989 (0.992) | 1.78 µm |
| ring2 alpha_z, ax, ay + encoders | 0.972 (0.993) | 0.984 (0.987) | 1.94 µm |
| tan0 + rad0 + encoders | 0.979 (0.996) | 0.989 (0.992) | 1.75 µm |
| tan0 + encoders | 0.979 (0.997) | 0.984 (0.990) | 1.94 µm |
| tan0 + rad0 | 0.856 (0.896) | 0.877 (0.883) | 4.65 µm |
| tan0 | 0.863 (0.882) | 0.856 (0.868) | 5.01 µm |
| encoders | 0.783 (0.798) | 0.849 (0.867) | 4.42 µm |

Nothing here is timed.
"""
from __future__ import annotations

import argparse
import json
import warnings


def subsets(angle: int) -> dict[str, tuple[str, ...]]:
    tan, rad = f"ring2.tan{angle}.", f"ring2.rad{angle}."
    enc = ("enc.", "te.")
    rigid = ("ring2.alpha_z.", "ring2.ax.", "ring2.ay.")
    return {
        f"all: rigid + tan{angle} + rad{angle} + encoders": rigid + (tan, rad) + enc,
        "ring2 alpha_z, ax, ay + encoders": rigid + enc,
        f"tan{angle} + rad{angle} + encoders": (tan, rad) + enc,
        f"tan{angle} + encoders": (tan,) + enc,
        f"tan{angle} + rad{angle}": (tan, rad),
        f"tan{angle}": (tan,),
        "encoders": enc,
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("table", help="a feature table (planetvib features) of a dataset with --accelerometers")
    ap.add_argument("--model", default="patterns", help="candidate name (default patterns)")
    ap.add_argument("--angle", type=int, default=0, help="the positioned accelerometer's angle, deg")
    ap.add_argument("--json", help="write the figures here")
    args = ap.parse_args(argv)
    import pandas as pd

    from planetvib import vocab
    from planetvib.detect import evaluate

    warnings.simplefilter("ignore")
    df = pd.read_parquet(args.table)
    feats = [c for c in df.columns if vocab.is_feature_name(c)]
    families = subsets(args.angle)
    known = {p for keep in families.values() for p in keep}

    def family(c):
        return next((p for p in known if c.startswith(p)), None)

    out = {}
    print(f"{'channels':36s} per speed (rad/s): windows, files; MAE")
    for name, keep in families.items():
        drop = [c for c in feats if family(c) is not None and family(c) not in keep]
        sub = df.drop(columns=drop)
        if not any(family(c) in keep for c in sub.columns):
            print(f"{name:36s} (no such channel in the table)")
            continue
        rep = evaluate(sub, model=args.model)
        hs = rep["held_out_seeds"]
        row = {"n_features": sum(vocab.is_feature_name(c) for c in sub.columns), "mae_um": rep["mae_um"],
               "by_speed": {str(c["speed_rad_s"]): [c["balanced_accuracy"], c["file_balanced_accuracy"]]
                            for c in hs["by_condition"]}}
        out[name] = row
        speeds = "  ".join(f"{s:>8s} {w:8.3f} {f:6.3f}" for s, (w, f) in row["by_speed"].items())
        print(f"{name:36s} {speeds}   {row['mae_um']:.2f} µm", flush=True)
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(out, fh, indent=1)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
