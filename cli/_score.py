"""``planetvib score``: recordings scored with a trained detector, one verdict per file."""
from __future__ import annotations

import json
import sys
from pathlib import Path

from planetvib.cli._args import _add_kinematics_args, _add_read_args, _kinematics, _read_options
from planetvib.cli._common import _nothing_readable, command
from planetvib.cli._flags import FLAGS, _flags_in_text
from planetvib.errors import PlanetvibError


def add_parser(sub) -> None:
    """``score FILE... --model MODEL.skops``: its flags and help."""
    sc = sub.add_parser("score", help="score recordings with a trained detector",
                        description="Read recordings (any format read_recording reads), extract the model's "
                                    "features with the options it was trained with, and print per file the "
                                    "severity class, the probability of each class, the estimated eccentricity "
                                    "(µm) and whether the recording lies inside the model's training domain: "
                                    "its features, and its speed (the median of the windows' measured "
                                    "input.speed_rad_s, else the recording's speed label or --speed) against the "
                                    "model's trained speed range (card: trained_speed_range_rad_s), the reason "
                                    "naming both when it lies outside. "
                                    "A model that uses shaft-encoder features (enc.*, te.*; see its card's "
                                    "sensor_needs) needs the recordings' encoders: planetvib recordings carry "
                                    "them; name them with --encoder NAME=COLUMN --encoder-lines N in a CSV file, "
                                    "or --joint JOINT=MEMBER in a ROS 2 JointState bag. A model's accelerometer "
                                    "channels (ring2.tan0: tangential acceleration, m/s^2, ring 2 rim at 0 deg; "
                                    "'planetvib inspect MODEL.skops' lists them) are named in a CSV, WAV, MATLAB "
                                    "or NPY file with --channel NAME=COLUMN:UNIT, which converts g, m/s^2 or "
                                    "mm/s^2 to m/s^2; a file without them is refused with the exact options.")
    sc.add_argument("inputs", nargs="+", metavar="FILE", help="recordings to score")
    sc.add_argument("--model", required=True, metavar="MODEL.skops", help="a model from planetvib train")
    out = sc.add_mutually_exclusive_group()
    out.add_argument("--json", action="store_true", help="one JSON list: per file, with its windows")
    out.add_argument("--csv", action="store_true", help="one CSV row per file")
    _add_kinematics_args(sc)
    _add_read_args(sc)


def _file_columns(path, args) -> list[str] | None:
    """The signal columns of ``path`` as the readers see them without ``--channel`` (None if unreadable)."""
    import warnings
    from planetvib.data import read_recording
    opts = {k: v for k, v in _read_options(args).items() if k not in ("channels", "channel_units")}
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return list(read_recording(path, **opts).channels)
    except PlanetvibError:
        return None


def _score_table(tm, df, args) -> list[dict]:
    """``tm.score_table(df)``; a file that lacks the model's channels while ``--channel`` picked some of its
    columns is read once more, to offer all of its columns in the error (the table has the picked ones only)."""
    from planetvib.detect import MissingSensorsError
    try:
        return tm.score_table(df, read_options=_read_options(args))
    except MissingSensorsError as exc:
        if args.channel and "accel" in exc.lacking and "file" in df.columns and len(df):
            columns = _file_columns(df["file"].iloc[0], args)
            if columns:
                exc.with_columns(columns)
        raise


def _in_flags(results: list[dict]) -> list[dict]:
    """The results with every reason in words as the command line says it: the API fields the library's
    reasons name (``sample_rate``, ``speed_rad_s``) read as score's flags (``--sample-rate``, ``--speed``)."""
    def words(node, key=None):
        if isinstance(node, dict):
            return {k: words(v, k) for k, v in node.items()}
        if isinstance(node, list):
            return [words(v, key) for v in node]
        if isinstance(node, str) and key in _REASON_KEYS:
            return _flags_in_text(node, FLAGS["score"])
        return node
    return [words(r) for r in results]


#: The keys of a score result whose values are reasons in words (the file's, and each check's in ``domain``).
_REASON_KEYS = frozenset({"domain_reason", "check", "notes", "reason"})


def _freeze_at_exit() -> None:
    """At the interpreter's exit, :func:`gc.freeze` what is alive (once, however often score runs).

    Python's finalization clears the modules and runs the cyclic garbage collector over every object
    still tracked: after a score, some 210 000 (scikit-learn, SciPy, pandas, numba, the model), which took
    0.8-1.2 s of a 4 s cold ``planetvib score`` on two shared cores, against 0.1 s frozen (issue 18,
    ``bench/cold_score.py``).  The handler runs only when the process exits (not when ``main`` is called
    in a running program); what it skips is the collection of cycles whose memory the operating system
    reclaims anyway (stdout is still flushed, the other ``atexit`` handlers still run)."""
    import atexit
    import gc

    atexit.unregister(gc.freeze)
    atexit.register(gc.freeze)


@command("score")
def _cmd_score(args) -> int:
    from planetvib.detect import TrainedModel, scores_frame
    _freeze_at_exit()
    tm = TrainedModel.from_file(args.model)
    df, rep = tm.feature_table(args.inputs, read_options=_read_options(args), kinematics=_kinematics(args))
    if rep.n_ok == 0:
        raise _nothing_readable(args.inputs, rep)
    for f, why in rep.skipped:
        print(f"planetvib score: skipped {f}: {_flags_in_text(str(why), FLAGS['score'])}", file=sys.stderr)
    results = _in_flags(_score_table(tm, df, args))
    if args.json:
        print(json.dumps(results, indent=1, allow_nan=False, default=str))
    elif args.csv:
        print(scores_frame(results).to_csv(index=False), end="")
    else:
        classes = [str(c) for c in tm.classes]
        cw = max([5] + [len(c) for c in classes])
        pw = [max(10, len(c) + 3) for c in classes]
        print(f"{'file':<32} {'class':<{cw}} " + " ".join(f"{'P(' + c + ')':>{w}}" for c, w in zip(classes, pw))
              + f" {'ecc (µm)':>9}  domain")
        for r in results:
            probs = " ".join(f"{r['probabilities'].get(c, 0.0):>{w}.3f}" for c, w in zip(classes, pw))
            ecc = "-" if r.get("eccentricity_um") is None else f"{r['eccentricity_um']:.1f}"
            dom = "in" if r["in_domain"] else f"OUT: verdict unreliable ({r['domain_reason']})"
            print(f"{Path(r['file']).name:<32} {str(r['class']):<{cw}} {probs} {ecc:>9}  {dom}")
    return 0
