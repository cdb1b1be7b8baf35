"""``planetvib demo``: the main job on built-in defaults (:func:`planetvib.app.run_demo`)."""
from __future__ import annotations

from planetvib.cli._common import _add_jobs, _output_folder, command


def add_parser(sub) -> None:
    """``demo``: its flags and help."""
    dm = sub.add_parser("demo", help="the main job on built-in defaults: dataset, features, detector, a fresh score",
                        description="Generate a small labelled dataset on the paper preset (9 eccentricity levels x "
                                    "6 seeds, each run at its own input speed in 100-400 rad/s, 20 dB, ring-2 "
                                    "accelerometers and two shaft encoders), extract features, train and evaluate a "
                                    "detector under grouped cross-validation (by sensor set too), simulate one fresh "
                                    "recording it never saw at a speed no training run had and score it; write "
                                    "report.md linking every output. About 5-10 minutes on 2 cores.")
    dm.add_argument("-o", "--output", default="demo", metavar="DIR", help="output folder (default ./demo)")
    _add_jobs(dm)
    dm.add_argument("--quick", action="store_true", help="a much smaller dataset (a test of the pipeline)")
    dm.add_argument("--quiet", action="store_true", help="no progress bars")


@command("demo")
def _cmd_demo(args) -> int:
    from planetvib.app import run_demo
    folder = _output_folder(args.output, "--output")
    run_demo(folder, jobs=args.jobs, progress=not args.quiet, quick=args.quick)
    return 0
