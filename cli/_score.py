"""``planetvib score``: recordings scored with a trained detector, one verdict per file."""
from __future__ import annotations

import atexit
import dataclasses
import gc
import importlib
import json
import os
import pickle
import signal
import sys
import threading
import warnings
from pathlib import Path
from types import SimpleNamespace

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
                                    "mm/s^2 to m/s^2; a file without them is refused with the exact options. "
                                    "The features are computed in a second process while the model loads "
                                    f"(set {SERIAL_ENV}=1 to compute them in this one, after it).")
    sc.add_argument("inputs", nargs="+", metavar="FILE", help="recordings to score")
    sc.add_argument("--model", required=True, metavar="MODEL.skops", help="a model from planetvib train")
    out = sc.add_mutually_exclusive_group()
    out.add_argument("--json", action="store_true", help="one JSON list: per file, with its windows")
    out.add_argument("--csv", action="store_true", help="one CSV row per file")
    _add_kinematics_args(sc)
    _add_read_args(sc)


def _file_columns(path, args) -> list[str] | None:
    """The signal columns of ``path`` as the readers see them without ``--channel`` (None if unreadable)."""
    from planetvib.data import read_recording
    opts = {k: v for k, v in _read_options(args).items() if k not in ("channels", "channel_units")}
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return list(read_recording(path, **opts).channels)
    except PlanetvibError:
        return None


def _score_table(tm, df, args, recordings=None) -> list[dict]:
    """``tm.score_table(df)`` (``recordings``: files already read for the mesh-line check); a file that lacks
    the model's channels while ``--channel`` picked some of its columns is read once more, to offer all of
    its columns in the error (the table has the picked ones only)."""
    from planetvib.detect import MissingSensorsError
    try:
        return tm.score_table(df, read_options=_read_options(args), recordings=recordings)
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
    atexit.unregister(gc.freeze)
    atexit.register(gc.freeze)


#: What both halves of a score import (scikit-learn and the feature modules alike; the readers, which the
#: features and the mesh-line check's read-ahead use): imported before the fork, so that neither process
#: imports them again (SciPy's statistics alone took 0.3-0.7 s).
_SHARED = ("numpy", "pandas", "scipy.stats", "scipy.signal", "threadpoolctl", "planetvib.data")
#: Set (to anything but an empty string) to compute the features in the same process after the model has
#: loaded, as before issue 18 (a system where forking is unwelcome; the tests compare both ways).
SERIAL_ENV = "PLANETVIB_SCORE_SERIAL"


def _card_features(card: dict, args):
    """The features of ``args.inputs`` as the model of ``card`` needs them (``TrainedModel.feature_table``,
    from the card alone: no scikit-learn is imported), with one BLAS thread."""
    from planetvib.detect._files import card_feature_table

    importlib.import_module("planetvib.features")
    _imports_done()
    df, rep = card_feature_table(card, args.inputs, read_options=_read_options(args), kinematics=_kinematics(args))
    # the report's fields as a plain object: unpickling a FeatureReport would import the feature stage
    # (numba) in the parent, which never needs it (0.15-0.2 s of a cold score)
    return df, SimpleNamespace(**dataclasses.asdict(rep))


class _Forked:
    """``fn()`` computed in a forked child process while this one goes on; :meth:`result` waits for it.

    ``planetvib score`` from a cold start spends most of its time importing: scikit-learn (with SciPy's
    statistics) and skops to load the model, numba and the feature modules to extract the features.  The
    two halves need nothing of each other but the card (read first, without scikit-learn), so the features
    are computed in a child while the parent loads the model, on a second core when one is free
    (``bench/cold_score.py``).  The child returns its result, or the error it raised (a
    :class:`~planetvib.errors.PlanetvibError` pickles as itself), and the warnings it met, through a
    pipe; the parent raises the error and tells the warnings as its own.  Where ``os.fork`` is missing,
    :data:`SERIAL_ENV` is set, or the process runs other threads (one may hold a lock that the child
    would wait for forever), ``fn`` runs in :meth:`result` instead.
    """

    def __init__(self, fn):
        self.fn, self.pid = fn, None
        if not hasattr(os, "fork") or os.environ.get(SERIAL_ENV) or threading.active_count() > 1:
            return                                        # a thread may hold a lock the child would need
        sys.stdout.flush()
        sys.stderr.flush()
        r, w = os.pipe()
        pid = os.fork()
        if pid == 0:                                      # the child: compute, send, leave without cleanup
            os.close(r)
            code = 0
            try:
                self._send(w, fn)
            except BaseException:                         # noqa: BLE001 - nothing may escape a forked child
                code = 1
            finally:
                sys.stdout.flush()
                sys.stderr.flush()
                os._exit(code)
        os.close(w)
        self.pid, self.fd = pid, r

    @staticmethod
    def _send(w: int, fn) -> None:
        with warnings.catch_warnings(record=True) as seen:  # told by the parent, in its own stderr
            try:
                payload = (True, fn())
            except BaseException as exc:                  # noqa: BLE001 - the parent raises it
                payload = (False, exc)
        said = [(str(w.message), w.category, w.filename, w.lineno) for w in seen]
        payload = (*payload, said)
        try:
            data = pickle.dumps(payload, protocol=pickle.HIGHEST_PROTOCOL)
        except Exception as exc:                          # noqa: BLE001
            data = pickle.dumps((False, RuntimeError(f"the feature process's result could not be sent back "
                                                     f"({type(exc).__name__}: {exc})"), said))
        with os.fdopen(w, "wb") as f:
            f.write(data)

    def result(self):
        """``fn()``'s value, or its exception raised here."""
        if self.pid is None:
            return self.fn()
        with os.fdopen(self.fd, "rb") as f:
            data = f.read()
        _, status = os.waitpid(self.pid, 0)
        self.pid = None
        if not data:
            how = (f"was killed by signal {os.WTERMSIG(status)}" if os.WIFSIGNALED(status)
                   else f"exited with status {os.WEXITSTATUS(status)}")
            raise PlanetvibError(f"the feature process {how} before it sent the features back; score again "
                                 f"(or set {SERIAL_ENV}=1 to compute them in one process)")
        ok, value, said = pickle.loads(data)
        for text, category, filename, lineno in said:
            warnings.warn_explicit(text, category, filename, lineno)
        if ok:
            return value
        raise value

    def cancel(self) -> None:
        """Stop the child (the parent failed first: its error is the one to tell)."""
        if self.pid is not None:
            os.close(self.fd)
            try:
                os.kill(self.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
            os.waitpid(self.pid, 0)
            self.pid = None


def _model_and_features(args):
    """The model of ``--model``, the inputs' features and their report, and the recordings read ahead for the
    mesh-line check (None: read there): the features computed while the model loads (:class:`_Forked`)
    when the card can be read; else one after the other, the model's errors first."""
    from planetvib.detect import TrainedModel
    from planetvib.detect._files import read_card

    try:
        card = read_card(args.model)
    except (PlanetvibError, OSError):
        card = None                                        # from_file tells what is wrong with it
    if card is None:
        tm = TrainedModel.from_file(args.model)
        importlib.import_module("planetvib.features")
        _imports_done()
        return (tm, *tm.feature_table(args.inputs, read_options=_read_options(args), kinematics=_kinematics(args)),
                None)
    for name in _SHARED:                                   # imported once, before the fork, for both halves
        importlib.import_module(name)
    if not gc.isenabled():
        gc.freeze()                                        # the child's collections leave the parent's pages alone
    job = _Forked(lambda: _card_features(card, args))
    try:
        tm = TrainedModel.from_file(args.model)
    except BaseException:
        job.cancel()
        raise
    recordings = None
    if job.pid is not None:          # while the child may still be at work: the signals for the mesh-line check
        recordings = _read_ahead(args)
        _imports_done()
    return (tm, *job.result(), recordings)


def _imports_done() -> None:
    """The cyclic garbage collector back on, after the imports and the model's loading, which ran without it
    (:func:`_cmd_score`), everything alive until now frozen (:func:`gc.freeze`: no later collection walks it).

    Importing scikit-learn, SciPy, pandas and numba makes some 200 000 long-lived objects, and the
    collector, triggered by their allocations, walks them again and again: 0.4 s of a 2.5 s cold
    ``score`` (``bench/cold_score.py``).  This is the recipe of the :mod:`gc` documentation for a process
    that forks (``gc.disable`` early, ``gc.freeze`` before the fork, the collector back on in the child).
    The features are computed with the collector on, so memory stays bounded over many files.  Only in a
    new process (:func:`_cmd_score` turns the collector off only there): nothing is frozen while it is on."""
    if not gc.isenabled():
        gc.freeze()
        gc.enable()


#: ``score`` of at most this many files reads their signals for the mesh-line check while the features are
#: computed (:func:`_read_ahead`); more are read one at a time as they are checked, on bounded memory.
READ_AHEAD_FILES = 4


def _read_ahead(args) -> dict | None:
    """The recordings of ``args.inputs`` (at most :data:`READ_AHEAD_FILES` files, no folder), read as the
    mesh-line check would read them; a file that fails here is left to that check (and its reason)."""

    paths = [Path(p) for p in args.inputs]
    if len(paths) > READ_AHEAD_FILES or not all(p.is_file() for p in paths):
        return None
    from planetvib.data import read_recording
    out = {}
    for p in paths:
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")     # the feature stage says its warnings
                out[str(p)] = read_recording(p, **_read_options(args))
        except (PlanetvibError, OSError):
            pass
    return out


@command("score")
def _cmd_score(args) -> int:
    _freeze_at_exit()
    cold = "sklearn" not in sys.modules      # a new process; a program that calls main() keeps its collector
    if cold:
        gc.disable()                                       # until the imports are done: _imports_done
    try:
        tm, df, rep, recordings = _model_and_features(args)
    finally:
        if cold:
            gc.enable()
    from planetvib.detect import scores_frame
    if rep.n_ok == 0:
        raise _nothing_readable(args.inputs, rep)
    for f, why in rep.skipped:
        print(f"planetvib score: skipped {f}: {_flags_in_text(str(why), FLAGS['score'])}", file=sys.stderr)
    results = _in_flags(_score_table(tm, df, args, recordings))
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
