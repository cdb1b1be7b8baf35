"""``planetvib train``: a severity detector trained on a feature table."""
from __future__ import annotations

import argparse

from planetvib.cli._args import SENSOR_CHOICES, _parse_bins, _read_features
from planetvib.cli._common import _add_cluster_args, _check_output, _needs_lines, _positive_int, command


def _add_model_args(p) -> None:
    p.add_argument("--model", dest="model_arg", default="auto", metavar="NAME",
                   help="auto (compare and keep the best), logreg, rf, hgb, svm, or patterns (the severity "
                        "bin of the eccentricity estimated pattern by pattern: each planet set's in-phase part "
                        "from the encoders, its sequential part from the accelerometers; needs a simulated "
                        "dataset's pattern labels) (default auto)")
    p.add_argument("--target", default="severity",
                   help="label column to predict (default severity, binned from eccentricity_um)")
    p.add_argument("--group", help="column that identifies a run/recording (default scenario_hash, else file)")
    p.add_argument("--bins", metavar="NAME:EDGE_UM,...",
                   help="severity classes by lower edge in µm (default none:0,mild:5,moderate:35,severe:65)")
    p.add_argument("--select", type=_positive_int("--select"), metavar="K", help="keep the K best features")
    p.add_argument("--sensors", choices=SENSOR_CHOICES, default="all",
                   help="the features the model uses: accel (the vibration channels: ring2.ax.*, ...), encoders "
                        "(the shaft encoders: enc.*, te.*) or all (default: every feature the table has)")


def add_parser(sub) -> None:
    """``train FEATURES.parquet -o MODEL.skops``: its flags and help."""
    tr = sub.add_parser("train", help="train a severity detector on a feature table",
                        formatter_class=argparse.RawDescriptionHelpFormatter,
                        description="Compare logistic regression, random forest, histogram gradient boosting and "
                                    "an SVM under the same grouped cross-validation (StratifiedGroupKFold, the run "
                                    "as the group), keep the best (or --model), refit it on all rows, and write "
                                    "it with skops plus a JSON model card beside it. With eccentricity_um in the "
                                    "table an eccentricity regressor (µm) is trained beside the classifier.",
                        epilog="examples:\n  planetvib train features.parquet -o model.skops\n"
                               "  planetvib train real.parquet --target condition --group file -o real.skops\n"
                               "  planetvib train features.parquet --sensors encoders -o encoders.skops")
    tr.add_argument("features", metavar="FEATURES.parquet",
                    help="a feature table (planetvib features): a parquet file, or a folder of them (-o DIR/)")
    tr.add_argument("-o", "--output", required=True, metavar="MODEL.skops", help="the model file to write")
    _add_model_args(tr)
    _add_cluster_args(tr, "the candidates' cross-validation folds")
    tr.add_argument("--quiet", action="store_true", help="no progress bar")


@command("train")
def _cmd_train(args) -> int:
    from planetvib._executor import backend
    from planetvib.detect import train
    out = _check_output(args.output, "--output")
    df = _read_features(args.features)
    with backend(args.jobs, args.scheduler) as par:
        tm = train(df, target=args.target, group=args.group, model=args.model_arg, bins=_parse_bins(args.bins),
                   feature_select=args.select, sensors=args.sensors, progress=not args.quiet, n_jobs=par["n_jobs"])
    mpath, cpath = tm.save(out)
    card = tm.card
    print(f"trained {card['selected_model']} on {card['training_data']['rows']} windows of "
          f"{card['training_data']['groups']} {card['group_column']} groups; target {card['target']} "
          f"(classes {', '.join(map(str, card['classes']))})")
    cv = card.get("cv") or {}
    for name, fig in (cv.get("candidates") or {}).items():
        if "error" in fig:
            print(f"  {name:<7} left out: {fig['error']}")
        else:
            print(f"  {name:<7} grouped CV balanced accuracy {fig['balanced_accuracy_mean']:.3f} "
                  f"± {fig['balanced_accuracy_std']:.3f}")
    if card.get("selected_by"):
        print(f"  selected by: {card['selected_by']}")
    print(f"  sensors: {card['sensors']}; needs " + "; ".join(
        f"{kind} {', '.join(d.get('channels') or d.get('encoders') or d.get('features') or [])}"
        for kind, d in card["sensor_needs"].items()))
    for line in _needs_lines(card):
        print("  " + line)
    rng = card.get("trained_speed_range_rad_s")
    if rng:
        listed = card.get("trained_speeds_rad_s")
        print(f"  trained speeds: {rng[0]:.6g}-{rng[1]:.6g} rad/s"
              + (f" ({', '.join(f'{v:g}' for v in listed)})" if listed else "")
              + "; score marks a recording outside this range as out of domain")
    else:
        print("  trained speeds: unknown (no input.speed_rad_s, speed_rad_s or speed_nominal_rad_s in the table); "
              "score does not check the recordings' speed")
    print(f"wrote {mpath} and {cpath}")
    return 0
