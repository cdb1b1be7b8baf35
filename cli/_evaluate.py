"""``planetvib evaluate``: the grouped evaluation of a model configuration on a feature table."""
from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

from planetvib.cli._args import SENSOR_CHOICES, _parse_bins, _read_features
from planetvib.cli._common import _add_cluster_args, _output_folder, _positive_int, command


def _speed_band(text: str) -> tuple[float, float]:
    """``LO:HI`` in rad/s (``--held-out-speeds``): two finite speeds, 0 <= LO < HI."""
    lo_t, sep, hi_t = text.partition(":")
    try:
        if not sep:
            raise ValueError
        lo, hi = float(lo_t), float(hi_t)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected LO:HI, two speeds in rad/s (e.g. 150:300), got {text!r}") from None
    if not (math.isfinite(lo) and math.isfinite(hi)):
        raise argparse.ArgumentTypeError(f"expected two finite speeds in rad/s, got {text!r}")
    if lo < 0 or hi < 0:
        raise argparse.ArgumentTypeError(f"speeds must be >= 0 rad/s, got {text!r}")
    if lo >= hi:
        raise argparse.ArgumentTypeError(f"LO must be below HI (the band LO:HI in rad/s), got {text!r}")
    return lo, hi


def _speed_bin_count(text: str) -> int:
    """N_BINS of ``--leave-speed-out``: an integer >= 2."""
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"N_BINS must be an integer >= 2 (speed bins), got {text!r}") from None
    if n < 2:
        raise argparse.ArgumentTypeError(f"N_BINS must be an integer >= 2 (speed bins), got {n}")
    return n


def add_parser(sub) -> None:
    """``evaluate FEATURES.parquet``: its flags and help."""
    ev = sub.add_parser("evaluate", help="grouped evaluation: per-class figures, confusion matrix, cross-speed, SNR",
                        description="Grouped cross-validation of a model configuration on a feature table: "
                                    "balanced accuracy, macro-F1, per-class precision and recall, MAE in µm, the "
                                    "confusion matrix; held-out seeds, cross-speed (both ways), accuracy against "
                                    "SNR, and the same model under a leaky window-random split beside it. With "
                                    "accelerometer and shaft-encoder features in the table, the same configuration "
                                    "refitted on accelerometers only, encoders only and both, side by side per "
                                    "speed and SNR on held-out dataset seeds ('sensor_sets' in --json). Over a "
                                    "speed range: --held-out-speeds trains outside a band of speeds and tests "
                                    "inside it, --leave-speed-out holds each speed bin out in turn; a run's speed "
                                    "is the median of its windows' measured input.speed_rad_s (else of its "
                                    "speed_rad_s or speed_nominal_rad_s label) and a run is never split "
                                    "('speed' in --json, tables in report.md, speed.png with --report).",
                        formatter_class=argparse.RawDescriptionHelpFormatter,
                        epilog="examples:\n"
                               "  planetvib evaluate features.parquet --held-out-speeds 180:300 --report rep\n"
                               "  planetvib evaluate features.parquet --leave-speed-out 8 --json")
    ev.add_argument("features", metavar="FEATURES.parquet",
                    help="a feature table (planetvib features): a parquet file, or a folder of them (-o DIR/)")
    ev.add_argument("--model", dest="model_arg", default="auto", metavar="MODEL.skops|NAME",
                    help="a model file (its configuration is refitted per fold) or a candidate "
                         "(auto, logreg, rf, hgb, svm, patterns; default auto)")
    ev.add_argument("--target", help="label column to predict (default: severity from eccentricity_um)")
    ev.add_argument("--group", help="column that identifies a run/recording (default scenario_hash, else file)")
    ev.add_argument("--bins", metavar="NAME:EDGE_UM,...", help="severity classes by lower edge in µm, "
                                                              "e.g. none:0,mild:5,moderate:35,severe:65")
    ev.add_argument("--select", type=_positive_int("--select"), metavar="K", help="keep the K best features")
    ev.add_argument("--sensors", choices=SENSOR_CHOICES, default="all",
                    help="the features of the main figures: accel, encoders or all (default all). Whatever it "
                         "is, the report sets accelerometers, encoders and both side by side on held-out "
                         "dataset seeds when the table has both kinds of feature")
    ev.add_argument("--held-out-speeds", type=_speed_band, metavar="LO:HI",
                    help="train on the runs whose speed lies outside LO..HI rad/s and test on the runs inside "
                         "(interpolation when runs lie on both sides, else extrapolation): balanced accuracy, "
                         "macro-F1, confusion matrix of windows and file verdicts, per sensor set and by speed "
                         "inside the band, e.g. --held-out-speeds 180:300")
    ev.add_argument("--leave-speed-out", nargs="?", const=True, default=False, type=_speed_bin_count,
                    metavar="N_BINS",
                    help="bin the runs by speed (N_BINS equal-width bins, default 6, or one bin per distinct "
                         "speed when there are no more) and hold each bin out in turn, training on the others; "
                         "the end bins are extrapolation. Give it after FEATURES.parquet")
    ev.add_argument("--allow-window-split", action="store_true",
                    help="when grouped CV is impossible, report the window-random figure (labelled leaky)")
    ev.add_argument("--json", action="store_true", help="print the report as one JSON object")
    ev.add_argument("--report", metavar="DIR", help="write report.md, report.json, confusion_matrix.png (and speed.png "
                                                   "with a speed evaluation) there")
    _add_cluster_args(ev, "the cross-validation folds")
    ev.add_argument("--quiet", action="store_true", help="no progress bar")


@command("evaluate")
def _cmd_evaluate(args) -> int:
    from planetvib.detect import TrainedModel, evaluate
    df = _read_features(args.features)
    model = args.model_arg
    if model.endswith(".skops") or Path(model).is_file():
        model = TrainedModel.from_file(model)
    if args.report:
        _output_folder(args.report, "--report").mkdir(parents=True, exist_ok=True)
    from planetvib._executor import backend
    with backend(args.jobs, args.scheduler) as par:
        rep = evaluate(df, model=model, target=args.target, group=args.group, bins=_parse_bins(args.bins),
                       feature_select=args.select, sensors=args.sensors, held_out_speeds=args.held_out_speeds,
                       leave_speed_out=args.leave_speed_out, allow_window_split=args.allow_window_split,
                       report_dir=args.report, progress=not args.quiet, n_jobs=par["n_jobs"])
    if args.json:
        print(json.dumps(rep, indent=1, allow_nan=False))
        return 0
    from planetvib.cli._flags import cli_text
    from planetvib.detect import report_markdown
    # the report's notes name evaluate's API fields (allow_window_split); here they read as flags
    print(cli_text(report_markdown(rep), "evaluate"))
    if args.report:
        speed = rep.get("speed") or {}
        print(f"wrote {args.report}/report.md, report.json"
              + (", confusion_matrix.png" if rep["grouped_possible"] else "")
              + (", speed.png" if speed.get("held_out") or speed.get("leave_speed_out") else ""))
    return 0
