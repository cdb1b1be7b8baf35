"""Training, the trained model, scoring, and model files."""
from __future__ import annotations

import datetime as _dt
import json
import sys
import time
import warnings
import zipfile
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from planetvib import vocab
from planetvib.errors import ConfigError, ModelError, PlanetvibError
from planetvib.labels import DEFAULT_BINS, SeverityBins

from . import _cv
from ._candidates import CANDIDATES, DEFAULT_MODEL, make_classifier, make_regressor
from ._domain import (DomainRules, domain_card, file_verdict, fit_domain, kinematics_check, kinematics_domain,
                      model_importance, speed_check, speed_domain, window_checks)
from ._files import (CARD_VERSION, FORMAT, card_extraction, card_feature_table, card_path, load_bundle, sha256,
                     skops_io)
from ._patterns import PATTERN_LABELS, PatternRegressor, class_edges
from ._sensors import describe_channel, describe_encoder, missing_features_error, sensor_columns, sensor_needs
from ._speed import run_speeds
from ._table import FEATURE_RULE, MEASURED_SPEED, Prepared, as_matrix, finite_or_nan, prepare, training_summary

__all__ = ["TrainedModel", "train", "scores_frame", "card_sensors"]

PROB_PREFIX = "prob_"

#: Where a file's speed is read, in order: measured over each window, then the file's speed label.
FILE_SPEED_COLUMNS = (MEASURED_SPEED, vocab.LABEL_SPEED_RAD_S)

#: The per-window arrays of the domain check (``_domain.window_checks``), sliced per file.
_CHECKS = ("outside", "novelty", "many", "novel", "families", "leaning", "win_out")


def _versions() -> dict:
    import sklearn
    import skops

    from planetvib import __version__
    return {"planetvib_version": __version__, "sklearn_version": sklearn.__version__,
            "skops_version": skops.__version__, "numpy_version": np.__version__}


def card_sensors(card: dict) -> dict:
    """What a model card says the model needs of a recording: its ``sensor_needs``, with each channel
    and encoder described (quantity, unit, place; ``"described"``, :func:`~._sensors.sensor_needs`).

    A card from before the descriptions has them made here from its channel and encoder names; one
    from before ``sensor_needs`` has it made from its ``feature_names``.  The card is not changed.

    Examples
    --------
    >>> old = {"sensor_needs": {"accel": {"channels": ["ring2.tan0"], "families": ["ring2.tan0.*"], "n_features": 1}}}
    >>> card_sensors(old)["accel"]["described"][0]["place"]
    'ring 2 rim at 0 deg'
    >>> card_sensors({"feature_names": ["enc.sun.ias.rms"]})["encoders"]["described"][0]["quantity"]
    'edge times of an incremental encoder'
    """
    needs = card.get("sensor_needs")
    if not isinstance(needs, dict):
        return sensor_needs(card.get("feature_names") or [])
    out = {kind: dict(entry) for kind, entry in needs.items() if isinstance(entry, dict)}
    for kind, key, describe in (("accel", "channels", describe_channel), ("encoders", "encoders", describe_encoder)):
        if kind in out and not isinstance(out[kind].get("described"), list):
            out[kind]["described"] = [describe(str(n)) for n in out[kind].get(key) or []]
    return out


def _none_if_nan(v):
    return None if v is None or not np.isfinite(v) else float(v)


def _plain(obj):
    """``obj`` with numpy scalars as Python ones and non-finite floats as None (JSON without NaN)."""
    if isinstance(obj, dict):
        return {k: _plain(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_plain(v) for v in obj]
    if isinstance(obj, (bool, np.bool_)):
        return bool(obj)
    if isinstance(obj, (int, np.integer)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        return float(obj) if np.isfinite(obj) else None
    return obj


def _check_paths(paths) -> None:
    """Recording paths, not a feature table (which :meth:`TrainedModel.score_table` scores)."""
    if isinstance(paths, pd.DataFrame):
        raise ConfigError("paths", f"a DataFrame of {len(paths)} rows", "recording paths (a path or a list of paths)",
                          hint="a feature table is scored with TrainedModel.score_table(df)")


class TrainedModel:
    """A severity classifier, its eccentricity regressor, its domain and card.

    Made by :func:`train` or read by :meth:`from_file`; never construct it by
    hand.

    Attributes
    ----------
    classifier : sklearn.pipeline.Pipeline
        Fitted on integer codes ``0..K-1`` of :attr:`classes`.
    regressor : sklearn.pipeline.Pipeline or None
        Eccentricity in µm, when the training table had ``eccentricity_um``.
    card : dict
        The model card (JSON-serialisable); see :func:`train`.
    feature_names : list of str
        The feature columns the model needs, in its order.
    classes : list of str
        Class names, in the order of the probabilities and of the confusion
        matrix (for severity, the bins' order).

    Examples
    --------
    A model trained on a feature table of four runs (two windows each), saved,
    read back and used on a new file's windows; a real table comes from
    :func:`planetvib.features.feature_table` (or :meth:`feature_table`, with
    the model's extraction options) and has hundreds of features.  Training
    even this table fits the domain's isolation forests (600 trees) and saving
    and reading writes their arrays: about a second, so these lines are not
    run as tests (``tests/test_cold_score.py`` trains one like it):

    >>> import tempfile, warnings
    >>> import pandas as pd
    >>> from planetvib.detect import TrainedModel, train
    >>> table = pd.DataFrame({"file": [f"run{i // 2}.mcap" for i in range(8)], "window": [0, 1] * 4,
    ...                       "speed_rad_s": [121.0] * 8, "severity": ["none"] * 4 + ["severe"] * 4,
    ...                       "ring2.ax.rms": [1.0, 1.1, 0.9, 1.0, 2.0, 2.1, 1.9, 2.0],
    ...                       "ring2.ax.kurtosis": [3.0, 3.1, 2.9, 3.0, 3.0, 2.9, 3.1, 3.0]})
    >>> tm = train(table, model="logreg")  # doctest: +SKIP
    >>> tm  # doctest: +SKIP
    TrainedModel('logreg', target='severity', classes=['none', 'severe'], 2 features)
    >>> model_file, card_file = tm.save("model.skops")  # doctest: +SKIP
    >>> back = TrainedModel.from_file(model_file)  # doctest: +SKIP
    >>> [(r["file"], r["class"], round(r["probabilities"]["severe"], 2), r["in_domain"])
    ...  for r in back.score_table(table)]  # doctest: +SKIP
    [('run0.mcap', 'none', 0.21, True), ('run1.mcap', 'none', 0.17, True), ('run2.mcap', 'severe', 0.83, True), ('run3.mcap', 'severe', 0.79, True)]
    >>> loud = pd.DataFrame({"file": ["loud.mcap"] * 2, "window": [0, 1], "speed_rad_s": [121.0] * 2,
    ...                      "ring2.ax.rms": [9.0, 9.5], "ring2.ax.kurtosis": [3.0, 3.1]})
    >>> (r,) = back.score_table(loud)  # doctest: +SKIP
    >>> r["class"], r["in_domain"], r["domain_reason"][:62]  # doctest: +SKIP
    ('severe', False, '2 of 2 windows lie outside the training domain (more than 25%)')
    >>> back.predict(loud)[["class", "features_outside", "in_domain"]]  # doctest: +SKIP
        class  features_outside  in_domain
    0  severe                 1      False
    1  severe                 1      False
    >>> back.extraction_options()    # what feature_table and score_files extract  # doctest: +SKIP
    {'window_revs': 4.0, 'sidebands': 3}

    A model file is a skops archive whose every type is on planetvib's
    allow-list; anything else, a pickle above all, is refused before a byte
    of it is unpickled:

    >>> import pickle
    >>> from pathlib import Path
    >>> d = tempfile.TemporaryDirectory()
    >>> _ = (Path(d.name) / "model.skops").write_bytes(pickle.dumps({"classifier": "anything"}))
    >>> TrainedModel.from_file(Path(d.name) / "model.skops")
    Traceback (most recent call last):
    ...
    planetvib.errors.ModelError: .../model.skops: not a skops model file (it looks like a pickle, which planetvib never loads); nothing from it was loaded
    >>> d.cleanup()
    """

    def __init__(self, *, classifier, regressor, domain: dict, feature_names: list[str], classes: list[str],
                 card: dict):
        self.classifier = classifier
        self.regressor = regressor
        self.domain = domain
        self.feature_names = list(feature_names)
        self.classes = list(classes)
        self.card = card

    def __repr__(self) -> str:
        reg = ", eccentricity regressor" if self.regressor is not None else ""
        return (f"TrainedModel({self.card.get('selected_model')!r}, target={self.card.get('target')!r}, "
                f"classes={self.classes}, {len(self.feature_names)} features{reg})")

    # ------------------------------------------------------------------ scoring
    def _matrix(self, df: pd.DataFrame) -> np.ndarray:
        if not isinstance(df, pd.DataFrame):
            raise ConfigError("features", type(df).__name__, "a pandas DataFrame (a feature table)")
        err = missing_features_error(self.feature_names, df)
        if err is not None:
            raise err
        return as_matrix(df, self.feature_names)

    def _predict_arrays(self, X: np.ndarray) -> dict:
        with _cv.few_threads(len(X)):
            return self._predict_arrays_now(X)

    def _predict_arrays_now(self, X: np.ndarray) -> dict:
        Xc = finite_or_nan(X)
        proba = self.classifier.predict_proba(Xc)
        full = np.zeros((len(X), len(self.classes)))
        full[:, np.asarray(self.classifier.classes_, dtype=int)] = proba
        ecc = (np.clip(self.regressor.predict(Xc), 0.0, None) if self.regressor is not None
               else np.full(len(X), np.nan))
        return {"proba": full, "ecc": ecc, **window_checks(self.domain, self.rules, X)}

    @property
    def rules(self) -> DomainRules:
        """The feature families and the importances of the domain check's family and leaning rules.

        The importances stored at training; a model file from before them gets the model's own
        (a random forest's, a linear model's coefficients) or none (gradient boosting, SVM: their
        permutation importance needs the training rows), which the card's and the reasons' importance
        method then says.
        """
        if getattr(self, "_rules", None) is None:
            dom = self.domain if isinstance(self.domain, dict) else {}
            if "importance_method" in dom:
                imp, method = dom.get("importance"), dom["importance_method"]
            else:
                imp, method = model_importance(self.classifier, feature_names=self.feature_names)
            self._rules = DomainRules(self.feature_names, imp, method)
        return self._rules

    @property
    def kinematics(self) -> dict | None:
        """The training kinematics (``_domain.kinematics_domain``), None without them or in an older file."""
        return self.domain.get("kinematics") if isinstance(self.domain, dict) else None

    def predict(self, df: pd.DataFrame) -> pd.DataFrame:
        """Per-window predictions.

        Parameters
        ----------
        df : pandas.DataFrame
            A feature table with (at least) the model's feature columns; other
            columns are ignored.

        Returns
        -------
        pandas.DataFrame
            Same index as ``df``.  Columns ``file``, ``window``, ``t_start_s``
            when present in ``df``; ``class`` (the most probable class);
            ``prob_<class>`` for every class; ``eccentricity_um`` (µm, NaN
            without a regressor); ``novelty_score``; ``features_outside``
            (count of features outside their training range); ``in_domain``
            (the window's own domain verdict, see ``_domain.py``: its
            features, its novelty score, its families, and the families the
            model leans on most).

        Raises
        ------
        MissingSensorsError
            A :class:`~planetvib.errors.ModelError`, when ``df`` lacks some of
            the model's features: it names the sensors (encoders,
            accelerometer channels) they come from and how a reader maps
            them from a file.
        """
        X = self._matrix(df)
        a = self._predict_arrays(X)
        return self._frame(df, a)

    def _frame(self, df, a) -> pd.DataFrame:
        out = pd.DataFrame(index=df.index)
        for c in ("file", "window", "t_start_s"):
            if c in df.columns:
                out[c] = df[c].to_numpy()
        out["class"] = np.asarray(self.classes, dtype=object)[a["proba"].argmax(axis=1)]
        for i, c in enumerate(self.classes):
            out[PROB_PREFIX + c] = a["proba"][:, i]
        out["eccentricity_um"] = a["ecc"]
        out["novelty_score"] = a["novelty"]
        out["features_outside"] = a["outside"].sum(axis=1).astype(int)
        out["in_domain"] = ~a["win_out"]
        return out

    def extraction_options(self, kinematics=None) -> dict:
        """The keywords of :func:`planetvib.features.feature_table` that give this model's features.

        The card's ``extraction`` (``planetvib features`` and the demo store the
        options their table was made with), else planetvib's default windows
        (:data:`~planetvib.vocab.DEFAULT_WINDOW_REVS` carrier revolutions,
        :data:`~planetvib.vocab.DEFAULT_SIDEBANDS` sidebands), without the
        training table's channel selection: the model picks its features by
        name, and a file without its channels gets the mapping message.
        ``kinematics`` (a :class:`~planetvib.features.Kinematics`), given,
        is added (the class's example shows a call).
        """
        return card_extraction(self.card, kinematics)

    def feature_table(self, paths, *, read_options=None, kinematics=None, progress=False):
        """The features of recordings as this model needs them: :func:`planetvib.features.feature_table`
        with :meth:`extraction_options`.

        Parameters
        ----------
        paths : path or list of paths
            Recording files (any format ``planetvib.data.read_recording``
            reads) or dataset folders.
        read_options : mapping, optional
            ``read_recording``'s keywords for files that do not describe
            themselves (``sample_rate``, ``channels``, ``speed_rad_s``, ...).
        kinematics : Kinematics, optional
            The kinematics of recordings that carry no scenario.
        progress : bool
            A progress bar over the files.

        Returns
        -------
        (pandas.DataFrame, FeatureReport)
            The table and the report of :func:`planetvib.features.feature_table`
            (the files skipped, with their reasons).

        Notes
        -----
        The files are read in this process with OpenBLAS/OpenMP limited to
        one thread (threadpoolctl), as :func:`~planetvib.detect._cv.few_threads`
        limits them for the learners: the extraction's linear algebra is on
        small matrices (the line fits' normal-equation blocks), where threads
        buy nothing, and on a busy machine they wait for descheduled threads.
        Measured for a 10 s recording on two shared cores (issue 18,
        ``bench/cold_score.py``): 0.5 s with one thread, 0.7 to 2.9 s with two.
        The features may differ from those of a multi-threaded run in the last
        bits (about 1e-12 relative); ``planetvib features --jobs N`` computes
        them with ``cpu_count // N`` threads per worker (joblib's loky
        workers), one on two cores with two jobs.
        """
        _check_paths(paths)
        return card_feature_table(self.card, paths, read_options=read_options, kinematics=kinematics,
                                  progress=progress)

    def score_files(self, paths, *, read_options=None, kinematics=None, progress=False) -> list[dict]:
        """Per-file verdicts of recordings: their features (:meth:`feature_table`), then :meth:`score_table`.

        Parameters
        ----------
        paths : path or list of paths
            Recording files or dataset folders (a feature table is scored by
            :meth:`score_table`).
        read_options : mapping, optional
            ``planetvib.data.read_recording``'s keywords (``sample_rate``,
            ``channels``, ...) for files that do not describe themselves.
            Each file is read once more for the mesh-line check
            (``_domain.mesh_line_check``).
        kinematics : Kinematics, optional
            The kinematics of recordings that carry no scenario.
        progress : bool
            A progress bar over the files.

        Returns
        -------
        list of dict
            As :meth:`score_table`: one per file that could be read, in input
            order.  A file that could not be read is left out with a
            warning that gives the reason.

        Raises
        ------
        ConfigError
            ``paths`` is a table (field ``paths``: score it with
            :meth:`score_table`), or no file could be read (the first
            file's reason in the hint).
        MissingSensorsError
            The files lack a sensor the model needs.

        Examples
        --------
        The demo's model and the fresh recording it never saw (``planetvib
        demo`` writes both, in minutes):

        >>> from planetvib.detect import TrainedModel
        >>> tm = TrainedModel.from_file("demo/model.skops")  # doctest: +SKIP
        >>> (r,) = tm.score_files(["demo/fresh.mcap"])  # doctest: +SKIP
        >>> r["class"], round(r["eccentricity_um"], 1), r["n_windows"], round(r["speed_rad_s"])  # doctest: +SKIP
        ('moderate', 52.3, 44, 250)
        """
        df, rep = self.feature_table(paths, read_options=read_options, kinematics=kinematics, progress=progress)
        if rep.n_ok == 0:
            hint = "every file was skipped" + (f"; {rep.skipped[0][0]}: {' '.join(str(rep.skipped[0][1]).split())}"
                                                if rep.skipped else "")
            raise ConfigError("paths", paths, "at least one readable recording", hint=hint)
        for f, why in rep.skipped:
            warnings.warn(f"skipped {f}: {why}", stacklevel=2)
        return self.score_table(df, read_options={} if read_options is None else read_options)

    def score_table(self, df: pd.DataFrame, *, read_options=None, recordings=None) -> list[dict]:
        """Per-file verdicts of a feature table, aggregated from the windows of each file.

        The verdict of a file is the class of the highest mean probability
        over its windows; its eccentricity is the median of the windows'
        estimates; its domain verdict is described in ``_domain.py``.  A
        file's verdict depends only on its own rows (and signals).

        Parameters
        ----------
        df : pandas.DataFrame
            A feature table with a ``file`` column and the model's features.
        read_options : mapping, optional
            The reading options the table's files were read with
            (``planetvib.data.read_recording``'s keywords: ``sample_rate``,
            ``channels``, ...; ``{}`` for files that describe themselves).
            Given, each file is read once more for the mesh-line check
            (``_domain.mesh_line_check``): is the mesh line in its spectrum
            where the model's kinematics and the file's speed put it?
        recordings : mapping or callable, optional
            ``{file: Recording}`` (keys as the ``file`` column), or a function
            of the file giving its Recording, instead of reading them again.

        Returns
        -------
        list of dict
            One per file (of the ``file`` column), in order of first
            appearance, JSON-serialisable:
            ``file``; ``class``; ``probabilities`` (class -> mean
            probability); ``eccentricity_um`` (µm or None); ``n_windows``;
            ``speed_rad_s`` (the median of the file's rows' measured
            ``input.speed_rad_s``, else of its label ``speed_rad_s``; None
            without either); ``in_domain`` (bool); ``domain_reason`` (str,
            None when in domain); ``reliable`` (= ``in_domain``); ``domain``
            (the figures behind the domain verdict: ``rules``, what each
            window rule found; ``speed``, the file's speed against the
            trained range; ``kinematics``, the speed agreement, the
            kinematic labels and the mesh line; each with ``check``, the
            verdict in words, also when not checked; ``notes``, the checks
            that could not be made and why); ``windows``, a list of
            ``{window, t_start_s, class, probabilities, eccentricity_um,
            in_domain}`` (a window's own feature check; the speed and the
            kinematics are the file's).

        Notes
        -----
        A file whose speed lies outside the model's trained speed range
        (card ``trained_speed_range_rad_s``) by more than the tolerance of
        ``_domain.py`` is out of domain, its reason first naming the speed
        and the range ("speed 450 rad/s lies outside the trained range
        100-300 rad/s ..."), then any kinematic rule that failed (measured
        against stated speed, labels, mesh line: expected and found in Hz
        and rad/s).  A file without a speed, or a model without a trained
        speed range, is not checked for speed.
        """
        if not isinstance(df, pd.DataFrame):
            raise ConfigError("features", "a table without a 'file' column", "a feature table with a 'file' column",
                              hint="recordings are scored by their paths with score_files")
        if "file" not in df.columns:
            raise ConfigError("features", "a table without a 'file' column", "a feature table with a 'file' column")
        X = self._matrix(df)
        a = self._predict_arrays(X)
        files = df["file"].astype(str).to_numpy()
        order, first = np.unique(files, return_index=True)
        order = order[np.argsort(first)]
        # the file's speed: measured over its windows, else its speed label (the check's order)
        speeds = [(c, np.array(pd.to_numeric(df[c], errors="coerce"), dtype=float))
                  for c in FILE_SPEED_COLUMNS if c in df.columns]
        signal = self._signal_reader(read_options, recordings)
        return [self._score_file(df, X, a, np.flatnonzero(files == f), str(f), speeds, signal) for f in order]

    def _score_file(self, df, X, a, idx, f, speeds, signal) -> dict:
        """One file's result of :meth:`score_table` (rows ``idx`` of the table)."""
        p = a["proba"][idx].mean(axis=0)
        e = a["ecc"][idx]
        ecc = float(np.median(e)) if self.regressor is not None and np.isfinite(e).all() else None
        checks = {k: a[k][idx] for k in _CHECKS}
        in_dom, reason, details = file_verdict(self.domain, self.rules, self.feature_names, X[idx], checks)
        fs, fcol = next(((float(np.median(v[idx][np.isfinite(v[idx])])), c) for c, v in speeds
                         if np.isfinite(v[idx]).any()), (None, None))
        speed_ok, speed_reason, details["speed"] = speed_check(self.speed_domain, fs)
        details["speed"]["speed_column"] = fcol
        sidebands = (self.card.get("extraction") or {}).get("sidebands", vocab.DEFAULT_SIDEBANDS)
        kin_ok, kin_reason, details["kinematics"] = kinematics_check(
            self.kinematics, df.iloc[idx], recorded="kinematics" in self.domain, signal=signal(f),
            sidebands=int(sidebands))
        first = [r for ok, r in ((speed_ok, speed_reason), (kin_ok, kin_reason)) if not ok]
        if first:
            in_dom, reason = False, "; ".join(first + ([reason] if reason else []))
        elif reason and details["speed"]["in_range"] is None:
            reason += "; " + details["speed"]["check"]
        details["notes"] = [t for t in [details["speed"]["check"]] + [
            details["kinematics"][k]["check"] for k in ("speed_agreement", "labels", "mesh_line")
            if k in details["kinematics"]] if " not checked: " in t or t.startswith("speed not checked")]
        win, t0 = df["window"].to_numpy() if "window" in df.columns else np.arange(len(df)), (
            df["t_start_s"].to_numpy(dtype=float) if "t_start_s" in df.columns else np.full(len(df), np.nan))
        windows = [{"window": int(win[i]) if pd.notna(win[i]) else None, "t_start_s": _none_if_nan(t0[i]),
                    "class": self.classes[int(a["proba"][i].argmax())],
                    "probabilities": {c: float(a["proba"][i, j]) for j, c in enumerate(self.classes)},
                    "eccentricity_um": _none_if_nan(a["ecc"][i]),
                    "in_domain": bool(not a["win_out"][i])} for i in idx]
        return {"file": f, "class": self.classes[int(p.argmax())],
                "probabilities": {c: float(p[j]) for j, c in enumerate(self.classes)},
                "eccentricity_um": ecc, "n_windows": int(len(idx)), "speed_rad_s": fs, "in_domain": bool(in_dom),
                "domain_reason": reason, "reliable": bool(in_dom), "domain": _plain(details), "windows": windows}

    def _signal_reader(self, read_options, recordings):
        """A function of a file giving what the mesh-line check needs: ``(samples, rate, channels)`` of the
        model's accelerometer channels, a reason why not (str), or None when no signals were asked for."""
        if read_options is None and recordings is None:
            return lambda f: None
        chans = list((card_sensors(self.card).get("accel") or {}).get("channels") or [])
        given = recordings if callable(recordings) or recordings is None else {str(k): v for k, v in
                                                                               dict(recordings).items()}

        def read(f):
            if not chans:
                return "the model uses no accelerometer channel"
            try:
                rec = given(f) if callable(given) else (given or {}).get(f)
                if rec is None and read_options is not None:
                    from planetvib.data import read_recording
                    with warnings.catch_warnings():
                        warnings.simplefilter("ignore")      # the feature stage has said its warnings already
                        rec = read_recording(f, **dict(read_options))
            except (PlanetvibError, OSError) as exc:
                return f"the file could not be read again ({exc})"
            if rec is None:
                return "no recording was given for it"
            present = [c for c in chans if c in list(rec.channels)]
            if not present:
                return f"the recording has none of the model's channels ({', '.join(chans)})"
            cols = [list(rec.channels).index(c) for c in present]
            return np.asarray(rec.samples)[:, cols], float(rec.sample_rate), present
        return read

    @property
    def speed_domain(self) -> dict | None:
        """The trained speeds (``range_rad_s``, ``speeds_rad_s``, ...; rad/s), None for a model without them.

        From the model file's domain; a model file from before planetvib
        recorded it falls back to the card's ``trained_speed_range_rad_s``
        (None when that is missing too: such a model does not check speed).
        """
        dom = self.domain.get("speed") if isinstance(self.domain, dict) else None
        if dom:
            return dom
        rng = self.card.get("trained_speed_range_rad_s")
        if rng is None:
            return None
        return {"range_rad_s": [float(rng[0]), float(rng[1])], "speeds_rad_s": self.card.get("trained_speeds_rad_s")}

    # -------------------------------------------------------------------- files
    def save(self, path) -> tuple[Path, Path]:
        """Write ``path`` (skops) and the card beside it (``model.card.json``), each atomically.

        Returns
        -------
        (Path, Path)
            The model file and the card file.
        """
        from planetvib._io import atomic_path

        sio = skops_io()

        path = Path(path)
        bundle = {"format": FORMAT, "card_version": CARD_VERSION, "feature_names": list(self.feature_names),
                  "classes": list(self.classes), "classifier": self.classifier, "regressor": self.regressor,
                  "domain": self.domain}
        card = dict(self.card)
        cp = card_path(path)
        with atomic_path(path) as tmp:
            # deflate: the trees' schema is verbose JSON (about 5x smaller compressed)
            sio.dump(bundle, tmp, compression=zipfile.ZIP_DEFLATED)
            card["model_sha256"] = sha256(tmp)
            card["model_file"] = path.name
            text = json.dumps(card, indent=1, allow_nan=False, ensure_ascii=False)
            # both written before either is renamed: a full disk while writing
            # the card must not leave a new model beside the old card
            with atomic_path(cp) as ctmp:
                ctmp.write_text(text + "\n", encoding="utf-8")
        self.card = card
        return path, cp

    @classmethod
    def from_file(cls, path) -> "TrainedModel":
        """Read a model file and its card, refusing anything unsafe or incompatible.

        The file must be a skops archive whose types are all on planetvib's
        allow-list (``_files.py``); nothing is unpickled and no code from the
        file runs.  See skops' security notes, "Secure persistence with
        skops" (https://skops.readthedocs.io/en/stable/persistence.html).

        Raises
        ------
        ModelError
            Not a skops file (e.g. a pickle), a type outside the allow-list
            (named), a missing card, a card newer than this planetvib reads
            (both versions named), or a card that belongs to another file.
        """
        bundle, card = load_bundle(path)
        v = _versions()["sklearn_version"]
        if card.get("sklearn_version") not in (None, v):
            warnings.warn(f"{path}: trained with scikit-learn {card['sklearn_version']}, running {v}; "
                          "predictions may differ slightly", stacklevel=2)
        # an older card's needs, described as today's are (the file is not changed)
        card = {**card, "sensor_needs": card_sensors(card)}
        tm = cls(classifier=bundle["classifier"], regressor=bundle["regressor"], domain=bundle["domain"],
                 feature_names=bundle["feature_names"], classes=bundle["classes"], card=card)
        tm._check_usable(path)
        return tm

    def _check_usable(self, path) -> None:
        """One prediction on a window of NaN (every pipeline imputes): a file whose schema was garbled into
        other allowed types loads, and would fail only when scoring (found by tests/test_fuzz_deep.py)."""
        row = pd.DataFrame({n: [np.nan] for n in self.feature_names})
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                self.predict(row)
        except PlanetvibError:
            raise
        except Exception as exc:  # noqa: BLE001 - any failure of a loaded model is the file's fault
            raise ModelError(f"{path}: loads, but cannot predict ({' '.join(f'{type(exc).__name__}: {exc}'.split())}); "
                             "the file is damaged: train and save the model again") from None


def scores_frame(results: list[dict]) -> pd.DataFrame:
    """One row per file of :meth:`TrainedModel.score_files` or :meth:`~TrainedModel.score_table` (for a table
    or ``--csv``).

    Columns ``file``, ``verdict`` (the class, with "(unreliable: outside
    the training domain)" appended out of domain), ``class``,
    ``prob_<class>`` ..., ``eccentricity_um``, ``n_windows``, ``speed_rad_s``
    (None without it), ``in_domain``, ``domain_reason``.

    Examples
    --------
    Two files' results (as :meth:`TrainedModel.score_files` gives them, here
    with the keys the table takes):

    >>> results = [
    ...     {"file": "a.mcap", "class": "none", "probabilities": {"none": 0.9, "severe": 0.1},
    ...      "eccentricity_um": 1.5, "n_windows": 4, "speed_rad_s": 121.0, "in_domain": True, "domain_reason": None},
    ...     {"file": "b.mcap", "class": "severe", "probabilities": {"none": 0.2, "severe": 0.8},
    ...      "eccentricity_um": 70.2, "n_windows": 4, "speed_rad_s": 450.0, "in_domain": False,
    ...      "domain_reason": "speed 450 rad/s lies outside the trained range 100-300 rad/s"}]
    >>> t = scores_frame(results)
    >>> print(t[["file", "class", "prob_severe", "eccentricity_um", "in_domain"]].to_string(index=False))
      file  class  prob_severe  eccentricity_um  in_domain
    a.mcap   none          0.1              1.5       True
    b.mcap severe          0.8             70.2      False
    >>> t["verdict"].tolist()
    ['none', 'severe (unreliable: outside the training domain)']
    >>> t["domain_reason"].tolist()
    ['', 'speed 450 rad/s lies outside the trained range 100-300 rad/s']
    """
    rows = []
    for r in results:
        row = {"file": r["file"],
               "verdict": r["class"] if r["in_domain"] else f"{r['class']} (unreliable: outside the training domain)",
               "class": r["class"]}
        row.update({PROB_PREFIX + c: p for c, p in r["probabilities"].items()})
        row.update({"eccentricity_um": r["eccentricity_um"], "n_windows": r["n_windows"],
                    "speed_rad_s": r.get("speed_rad_s"), "in_domain": r["in_domain"],
                    "domain_reason": r["domain_reason"] or ""})
        rows.append(row)
    return pd.DataFrame(rows)


# ---------------------------------------------------------------------- training
def _check_model_arg(model) -> None:
    if model != "auto" and model not in CANDIDATES:
        raise ConfigError("model", model, f"'auto' or one of {list(CANDIDATES)}")


def _check_select(feature_select, n_features: int) -> int | None:
    if feature_select is None:
        return None
    if isinstance(feature_select, bool) or not isinstance(feature_select, (int, np.integer)) or feature_select < 1:
        raise ConfigError("feature_select", feature_select, "None or an integer >= 1 (features to keep)")
    if feature_select >= n_features:
        warnings.warn(f"feature_select={feature_select} >= the {n_features} features: no selection, all are used",
                      stacklevel=3)
        return None
    return int(feature_select)


def patterns_problem(p: Prepared) -> str | None:
    """Why the pattern estimator cannot be fitted on ``p`` (None when it can)."""
    if class_edges(p.classes, p.bins) is None:
        return "needs a severity target binned from eccentricity_um (µm)"
    if p.patterns is None or not np.isfinite(p.patterns).all(axis=1).any():
        return ("needs the pattern labels of simulated runs (" + ", ".join(PATTERN_LABELS)
                + "); this table has none")
    return None


def make_candidate(name: str, p: Prepared, *, feature_select, random_state):
    """:func:`make_classifier` for the table ``p`` (the pattern estimator takes the bins of its classes)."""
    if name == "patterns":
        problem = patterns_problem(p)
        if problem is not None:
            raise ConfigError("model", name, "a table the pattern estimator can learn from", hint=problem)
    return make_classifier(name, feature_select=feature_select, random_state=random_state,
                           class_edges_um=class_edges(p.classes, p.bins) if name == "patterns" else None)


def compare_candidates(p: Prepared, names, folds, *, feature_select, random_state, n_jobs, progress) -> dict:
    """Grouped out-of-fold figures of each named candidate: {"figures": {name: {...}}, "oof": {name: proba}}."""
    out, oof = {}, {}
    for name in names:
        t = time.perf_counter()
        problem = patterns_problem(p) if name == "patterns" else None
        if problem is not None:
            out[name] = {"error": problem, "seconds": 0.0}
            if progress:
                print(f"[planetvib train] {name}: left out ({out[name]['error']})", file=sys.stderr, flush=True)
            continue
        est = make_candidate(name, p, feature_select=feature_select, random_state=random_state)
        try:
            proba = _cv.oof_proba(est, finite_or_nan(p.X), _cv.fit_target(est, p), folds, len(p.classes),
                                  n_jobs=n_jobs)
        except ValueError as exc:
            # a candidate that cannot be fitted on these folds (e.g. the SVM's
            # internal calibration with too few rows per class) drops out of
            # the comparison; the card says why
            out[name] = {"error": f"{type(exc).__name__}: {exc}", "seconds": round(time.perf_counter() - t, 3)}
            if progress:
                print(f"[planetvib train] {name}: left out ({exc})", file=sys.stderr, flush=True)
            continue
        pred = proba.argmax(axis=1)
        fs = _cv.fold_scores(p.y, pred, folds)
        pooled = _cv.scores(p.y, pred)
        out[name] = {"balanced_accuracy_mean": float(np.mean(fs)), "balanced_accuracy_std": float(np.std(fs)),
                     "balanced_accuracy_folds": fs, "balanced_accuracy_pooled": pooled["balanced_accuracy"],
                     "macro_f1_pooled": pooled["macro_f1"], "seconds": round(time.perf_counter() - t, 3)}
        oof[name] = proba
        if progress:
            print(f"[planetvib train] {name}: balanced accuracy {np.mean(fs):.3f} ± {np.std(fs):.3f} over "
                  f"{len(folds)} grouped folds ({out[name]['seconds']:.1f} s)", file=sys.stderr, flush=True)
    return {"figures": out, "oof": oof}


def best_candidate(figures: dict) -> str:
    """Highest mean grouped balanced accuracy; ties go to the earlier of CANDIDATES."""
    ok = [n for n in figures if "error" not in figures[n]]
    if not ok:
        raise ModelError("no candidate model could be fitted on the grouped folds: "
                         + "; ".join(f"{n}: {f['error']}" for n, f in figures.items()))
    return max(ok, key=lambda n: (round(figures[n]["balanced_accuracy_mean"], 12), -CANDIDATES.index(n)))


def regressor_for(p: Prepared, *, random_state: int = 0):
    """The eccentricity regressor (µm) for ``p``: the pattern estimator when the table has its labels, else
    the gradient-boosting regressor of ``_candidates.py``.

    Both sensor sets, held-out seeds of the 288-run dataset named in ``_patterns.py``: the gradient
    boosting gave an MAE of 3.1 µm (``planetvib evaluate --model svm``, ``sensor_sets.all.mae_um``), the
    pattern estimator 2.45 µm (its design script)."""
    if p.patterns is not None and np.isfinite(p.patterns).all(axis=1).sum() >= 2:
        return PatternRegressor()
    return make_regressor(random_state=random_state)


def _regression_target(p: Prepared) -> np.ndarray | None:
    e = p.eccentricity_um
    if e is None or np.isfinite(e).sum() < 2 or len(np.unique(e[np.isfinite(e)])) < 2:
        return None
    return e


def _attrs_families(df: pd.DataFrame):
    """The feature stage's ``df.attrs["families"]`` (computed / skipped), when it is plain JSON."""
    fam = getattr(df, "attrs", {}).get("families")
    try:
        return json.loads(json.dumps(fam, allow_nan=False)) if fam is not None else None
    except (TypeError, ValueError):
        return None


def estimator_name(est) -> str:
    """The class name of an estimator, or of a pipeline's last step (``"PatternRegressor"``, ``"SVC"``...)."""
    return type(est[-1] if hasattr(est, "steps") else est).__name__


def _one_line(est) -> str:
    return " ".join(repr(est).split())


def _splitter_text(k: int, group_column: str, random_state: int) -> str:
    return (f"StratifiedGroupKFold(n_splits={k}, shuffle=True, random_state={random_state}) with "
            f"{group_column!r} as the group: no group in both the training and the test rows of a fold")


def train(df: pd.DataFrame, *, target: str = "severity", group: str | None = None, model: str = "auto",
          bins: SeverityBins = DEFAULT_BINS, feature_select: int | None = None, n_splits: int = 5,
          sensors: str = "all", random_state: int = 0, n_jobs: int = 1, progress: bool = False) -> TrainedModel:
    """Train a severity (or any label) classifier on a feature table.

    Parameters
    ----------
    df : pandas.DataFrame
        A feature table (docs/design.md, section 2.6 "Feature table"): one row per window.
        Feature columns follow :data:`~planetvib.detect.FEATURE_RULE`;
        columns that are NaN in every row or constant are left out with a
        warning.
    target : str
        ``"severity"`` (default): classes from ``eccentricity_um`` (µm)
        binned with ``bins`` (a ``severity`` column is recomputed, so the
        classes always follow ``bins``); without ``eccentricity_um``, a
        ``severity`` column as given.  Any other label column is used as
        given: strings, booleans and integers are classes; a float column is
        taken as classes only when it has at most 20 distinct values
        (formatted ``%g``), otherwise it is refused (bin it first).  Rows
        without a label are left out with a warning.
    group : str, optional
        The column that names the run or recording; default
        ``scenario_hash`` when present, else ``file``.
    model : {"auto", "logreg", "rf", "hgb", "svm", "patterns"}
        ``"auto"`` compares the candidates (:data:`CANDIDATES`) under the
        same grouped folds and keeps the highest mean balanced accuracy; a
        name skips the comparison (its grouped figures still go into the
        card).  ``"patterns"`` is the severity bin of the eccentricity
        estimated pattern by pattern (``_patterns.py``); it needs the
        pattern labels of simulated runs and a severity binned from µm,
        and leaves the comparison, saying why, on other tables.  When a
        class has fewer than two groups no comparison is possible: the named
        model, or ``"rf"`` for ``"auto"``, is trained and the card says why.
    bins : SeverityBins
        Severity bins (µm) for ``target="severity"``.
    feature_select : int, optional
        Keep the best ``k`` features (ANOVA F), selected inside each fold.
    n_splits : int
        Grouped folds (>= 2), reduced to the fewest groups of any class.
    sensors : {"all", "accel", "encoders"}
        The sensor set whose features the model uses
        (:data:`~planetvib.detect.SENSOR_SETS`): ``"accel"`` the
        vibration channels' features, ``"encoders"`` the shaft encoders'
        (``enc.*``, ``te.*``), ``"all"`` (default) every feature the table
        has.  Applied before anything else.
    random_state : int
        Seed of the folds and of the randomised learners.
    n_jobs : int
        Folds fitted in parallel (joblib).
    progress : bool
        Print one line per candidate on stderr.

    Returns
    -------
    TrainedModel
        Refitted on all labelled rows.  Its ``card`` holds ``card_version``,
        versions, ``created``, ``target``, ``target_source``, ``classes``,
        ``bins`` (names, edges_um, ranges_um; None unless binned from µm),
        ``feature_rule``, ``feature_names``, ``dropped_features``,
        ``feature_families`` (``df.attrs["families"]`` of the feature stage),
        ``extraction`` (``df.attrs["extraction"]``, the options the table was
        extracted with, as ``planetvib features`` and ``feature_table``'s
        callers store them: what :meth:`TrainedModel.feature_table` and
        ``score`` extract again; None without them, then planetvib's default
        windows),
        ``sensors`` (the set), ``sensor_needs`` (per kind of sensor, what a
        recording must give: ``{"accel": {"channels", "families",
        "n_features", "described"}, "encoders": {"encoders", "families",
        "n_features", "described"}}``, the kinds the model uses only;
        ``described`` lists per channel its quantity, unit and place, e.g.
        ``{"name": "ring2.tan0", "quantity": "tangential acceleration",
        "unit": "m/s^2", "place": "ring 2 rim at 0 deg"}``, and per encoder
        the member it sits on; see
        :func:`~planetvib.detect._sensors.sensor_needs`),
        ``group_column``, ``training_data``, ``trained_speed_range_rad_s``
        ([min, max] of the training runs' speeds in rad/s, a run's speed the
        median of its rows' measured ``input.speed_rad_s``, else of the
        label ``speed_rad_s``, else of ``speed_nominal_rad_s``; None without
        any), ``trained_speeds_rad_s`` (the distinct speeds
        when at most 12, else None), ``selected_model``,
        ``selected_by``, ``feature_select``, ``pipeline``, ``cv``,
        ``regressor`` (its ``model`` is ``PatternRegressor`` when the table
        has the pattern labels, else ``HistGradientBoostingRegressor``),
        ``domain`` and ``evaluation`` (None; put the dict of
        :func:`~planetvib.detect.evaluate` there before saving to keep it).

    Raises
    ------
    ConfigError
        Unknown target or group column, no feature columns, a single class,
        a bad ``model``/``feature_select``/``n_splits``/``sensors``, or a
        sensor set the table has no feature of (the message names the
        kinds it has).

    Examples
    --------
    The demo's feature table (``planetvib demo`` writes it: 431 windows of 54
    simulated runs, 647 features): the five candidates compared under grouped
    folds and the best refitted, with the eccentricity regressor (minutes on
    two cores; :class:`TrainedModel`'s example trains on a handful of rows):

    >>> import pandas as pd
    >>> from planetvib.detect import train
    >>> table = pd.read_parquet("demo/features.parquet")  # doctest: +SKIP
    >>> tm = train(table, progress=True)  # doctest: +SKIP
    >>> {n: round(f["balanced_accuracy_mean"], 2) for n, f in tm.card["cv"]["candidates"].items()}  # doctest: +SKIP
    {'logreg': 0.69, 'rf': 0.7, 'hgb': 0.78, 'svm': 0.68, 'patterns': 0.92}
    >>> tm.card["selected_model"], tm.card["regressor"]["model"], round(tm.card["regressor"]["mae_um"], 1)  # doctest: +SKIP
    ('patterns', 'PatternRegressor', 4.4)
    >>> tm.save("model.skops")  # doctest: +SKIP
    (PosixPath('model.skops'), PosixPath('model.card.json'))
    """
    _check_model_arg(model)
    if isinstance(n_splits, bool) or not isinstance(n_splits, (int, np.integer)) or n_splits < 2:
        raise ConfigError("n_splits", n_splits, "an integer >= 2")
    names = sensor_columns(df, sensors)
    p = prepare(df, target=target, group=group, bins=bins, feature_names=names)
    k_sel = _check_select(feature_select, len(p.feature_names))
    with _cv.few_threads(len(p.y)):
        return _train(p, df, model=model, k_sel=k_sel, n_splits=n_splits, random_state=random_state,
                      n_jobs=n_jobs, progress=progress, sensors=sensors)


def _fit_domain(p: Prepared, clf, Xc: np.ndarray, *, random_state: int) -> tuple[dict, DomainRules]:
    """The model file's ``domain``: ranges and novelty (``fit_domain``), the trained speeds (issue 15), what the
    fitted classifier ``clf`` leans on and the training kinematics (issue 18); with the rules made of them."""
    domain = fit_domain(p.X, p.groups, random_state=random_state)
    rs = run_speeds(p)
    # the speeds the model knows (issue 15): score flags a recording outside their range
    domain["speed"] = speed_domain(rs.speed, rs.source) if rs is not None else None
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        imp, method = model_importance(clf, Xc, p.y, p.feature_names, random_state=random_state)
    domain["importance"], domain["importance_method"] = imp, method
    # the kinematics the model knows: score checks a file's speeds, labels and mesh line against them
    domain["kinematics"] = kinematics_domain(p.rows, p.measured_speed, p.groups, p.X, p.feature_names)
    return domain, DomainRules(p.feature_names, imp, method)


def _choose(p: Prepared, *, model, k_sel, n_splits, random_state, n_jobs, progress) -> tuple[str, str, list | None, dict]:
    """The candidates compared under grouped folds (when the groups allow it) and the one chosen:
    ``(chosen, selected_by, folds or None, the card's cv)``."""
    fewest, problem = _cv.grouping_problem(p.y, p.groups, p.classes)
    cv_card: dict[str, Any] = {"metric": "balanced_accuracy", "grouped_possible": problem is None}
    if problem is not None:
        chosen = DEFAULT_MODEL if model == "auto" else model
        selected_by = (f"default ({DEFAULT_MODEL}): the candidates could not be compared" if model == "auto"
                       else "named by the user (not evaluated)")
        cv_card.update({"reason": problem, "splitter": None, "n_splits": 0, "candidates": {}})
        # stacklevel 4: the caller of train (train -> _train -> _choose)
        warnings.warn(f"{problem}; training {chosen!r} without a grouped figure", stacklevel=4)
        return chosen, selected_by, None, cv_card
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        folds = _cv.grouped_folds(p.y, p.groups, n_splits=n_splits, random_state=random_state, classes=p.classes)
    for w in caught:
        warnings.warn(str(w.message), stacklevel=4)
    names = CANDIDATES if model == "auto" else (model,)
    comp = compare_candidates(p, names, folds, feature_select=k_sel, random_state=random_state,
                              n_jobs=n_jobs, progress=progress)
    chosen = best_candidate(comp["figures"]) if model == "auto" else model
    selected_by = ("highest mean grouped balanced accuracy among " + ", ".join(names)
                   if model == "auto" else "named by the user")
    cv_card.update({"splitter": _splitter_text(len(folds), p.group_column, random_state),
                    "n_splits": len(folds), "candidates": comp["figures"]})
    return chosen, selected_by, folds, cv_card


def _fit_regressor(p: Prepared, Xc: np.ndarray, folds, *, random_state, n_jobs, progress) -> tuple[Any, dict | None]:
    """The eccentricity regressor (µm) fitted on the rows with a known eccentricity, with its grouped
    out-of-fold MAE when there are folds: ``(regressor, the card's regressor)``, ``(None, None)`` without
    a usable ``eccentricity_um``."""
    ecc = _regression_target(p)
    if ecc is None:
        return None, None
    known = np.isfinite(ecc)
    reg = regressor_for(p, random_state=random_state)
    target = _cv.regression_target(reg, p)
    reg_card = {"target": "eccentricity_um", "unit": "µm", "model": estimator_name(reg),
                "rows": int(known.sum()), "mae_um": None}
    if folds is not None:
        t = time.perf_counter()
        pred = _cv.oof_regression(reg, Xc, target, folds, n_jobs=n_jobs)
        ok = np.isfinite(pred) & known
        reg_card["mae_um"] = float(np.mean(np.abs(pred[ok] - ecc[ok]))) if ok.any() else None
        reg_card["mae_um_folds"] = [float(np.mean(np.abs(pred[te][ok[te]] - ecc[te][ok[te]])))
                                    for _, te in folds if ok[te].any()]
        if progress:
            print(f"[planetvib train] eccentricity regressor: MAE {reg_card['mae_um']:.2f} µm over "
                  f"{len(folds)} grouped folds ({time.perf_counter() - t:.1f} s)", file=sys.stderr, flush=True)
    fit_rows = known if target.ndim == 1 else np.isfinite(target).all(axis=1)
    reg.fit(Xc[fit_rows], target[fit_rows])
    return reg, reg_card


def _attrs_extraction(df: pd.DataFrame) -> dict | None:
    """The table's extraction options (``df.attrs["extraction"]``) as the card keeps them, None without."""
    ext = df.attrs.get("extraction")
    return json.loads(json.dumps(dict(ext), default=str)) if isinstance(ext, dict) else None


def _model_card(p: Prepared, df: pd.DataFrame, *, chosen, selected_by, k_sel, clf, reg, cv_card, reg_card,
                domain, rules, sensors, random_state) -> dict:
    """The model card of a trained model (its keys: :func:`train`)."""
    return {
        "card_version": CARD_VERSION,
        **_versions(),
        "created": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
        "target": p.target,
        "target_source": p.target_source,
        "classes": list(p.classes),
        "bins": p.bins.to_dict() if p.bins is not None else None,
        "feature_rule": FEATURE_RULE,
        "feature_names": list(p.feature_names),
        "dropped_features": p.dropped,
        "sensors": sensors,
        "sensor_needs": sensor_needs(p.feature_names),
        "group_column": p.group_column,
        "training_data": training_summary(p),
        "trained_speed_range_rad_s": (domain["speed"] or {}).get("range_rad_s"),
        "trained_speeds_rad_s": (domain["speed"] or {}).get("speeds_rad_s"),
        "feature_families": _attrs_families(df),
        "extraction": _attrs_extraction(df),
        "selected_model": chosen,
        "selected_by": selected_by,
        "feature_select": k_sel,
        "pipeline": {"classifier": _one_line(clf), "regressor": _one_line(reg) if reg is not None else None},
        "cv": cv_card,
        "regressor": reg_card,
        "domain": domain_card(domain, p.feature_names, rules),
        "evaluation": None,
        "random_state": int(random_state),
    }


def _train(p: Prepared, df: pd.DataFrame, *, model, k_sel, n_splits, random_state, n_jobs, progress, sensors):
    """The steps of :func:`train` on a prepared table: choose the candidate, fit it, fit the regressor and
    the domain, write the card."""
    Xc = finite_or_nan(p.X)
    chosen, selected_by, folds, cv_card = _choose(p, model=model, k_sel=k_sel, n_splits=n_splits,
                                                  random_state=random_state, n_jobs=n_jobs, progress=progress)
    clf = make_candidate(chosen, p, feature_select=k_sel, random_state=random_state)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        clf.fit(Xc, _cv.fit_target(clf, p))
    reg, reg_card = _fit_regressor(p, Xc, folds, random_state=random_state, n_jobs=n_jobs, progress=progress)
    if reg_card is not None:
        cv_card["regressor_mae_um"] = reg_card["mae_um"]
    domain, rules = _fit_domain(p, clf, Xc, random_state=random_state)
    card = _model_card(p, df, chosen=chosen, selected_by=selected_by, k_sel=k_sel, clf=clf, reg=reg,
                       cv_card=cv_card, reg_card=reg_card, domain=domain, rules=rules, sensors=sensors,
                       random_state=random_state)
    return TrainedModel(classifier=clf, regressor=reg, domain=domain, feature_names=p.feature_names,
                        classes=p.classes, card=card)
