"""Model files: ``model.skops`` and its card ``model.card.json``, read safely.

A model file is a zip written by :func:`skops.io.dump` (docs/design.md,
section 2.7 "Model file").  Loading never unpickles and never constructs a type that is not on
planetvib's own allow-list, :data:`ALLOWED_TYPES`.  The steps, all of which
only read bytes and JSON until the last one:

1. the file must be a zip archive (:func:`zipfile.is_zipfile` reads the
   end-of-archive record; a pickle, whatever its name, is refused here and
   is never unpickled);
2. its ``schema.json`` (at most :data:`MAX_SCHEMA_BYTES`) is read as JSON,
   and every type named in it (the ``__module__``.``__class__`` pairs that
   skops would construct) must be in :data:`ALLOWED_TYPES`.  This is
   stricter than skops' usual defaults, which trust every scikit-learn estimator:
   planetvib trusts only the types its own pipelines consist of (and no
   ``builtins``/``operator``/``os`` functions at all);
3. the card beside it must exist, its ``card_version`` must not be newer
   than :data:`CARD_VERSION`, and its checksum must be the file's;
4. skops' own audit must report nothing outside the allow-list either:
   :func:`skops.io.load`, given ``trusted=`` the explicit list, builds the
   file's tree of nodes and audits every type in it against that list (and
   skops' defaults, see :func:`skops_io`) before it constructs anything,
   which is what :func:`skops.io.get_untrusted_types` reports minus the
   list; a file it refuses is named with the types that
   :func:`~skops.io.get_untrusted_types` reports outside the list (the
   audit is made once, not twice: issue 18);
5. only then does :func:`skops.io.load` construct the objects.

This is the approach of skops' security documentation ("Secure persistence
with skops", https://skops.readthedocs.io/en/stable/persistence.html):
inspect the untrusted types of a file before loading it and pass the
reviewed types explicitly, never everything that
:func:`~skops.io.get_untrusted_types` reports; scikit-learn's user guide,
"Model persistence", section "Security & maintainability limitations",
explains why a pickle must never be loaded from an untrusted source.
"""
from __future__ import annotations

import hashlib
import json
import zipfile
import zlib
from pathlib import Path

from planetvib.errors import ModelError

__all__ = ["ALLOWED_TYPES", "CARD_VERSION", "FORMAT", "card_extraction", "card_path", "read_card", "load_bundle", "sha256"]

#: Version of the card layout this planetvib writes and the newest it reads.
CARD_VERSION = 1

#: A schema larger than this is refused before it is read (a zip bomb would exhaust memory).
MAX_SCHEMA_BYTES = 512 << 20

#: Value of the bundle's ``format`` key: a skops file of anything else is refused.
FORMAT = "planetvib.detect.model"

#: Every type that may appear in a planetvib model file: the containers and
#: scalars of the bundle, numpy arrays, and the scikit-learn classes that the
#: pipelines of ``_candidates.py`` consist of once fitted (including the
#: private ones that hold their fitted state).  Reviewed by hand; the tests
#: dump every candidate and check that nothing else appears.
ALLOWED_TYPES = frozenset({
    # containers and scalars
    "builtins.dict", "builtins.list", "builtins.tuple", "builtins.str", "builtins.int", "builtins.float",
    "builtins.bool", "builtins.NoneType",
    # numpy (int32/float32/bool_ scalars: platform and version variants of the same attributes)
    "numpy.ndarray", "numpy.dtype", "numpy.float64", "numpy.float32", "numpy.int64", "numpy.int32",
    "numpy.uint64", "numpy.bool_", "numpy.random._generator.Generator",
    # pipeline, preprocessing, selection
    "sklearn.pipeline.Pipeline",
    "sklearn.impute._base.SimpleImputer",
    "sklearn.preprocessing._data.StandardScaler",
    "sklearn.preprocessing._discretization.KBinsDiscretizer",
    "sklearn.preprocessing._label.LabelEncoder",
    "sklearn.feature_selection._univariate_selection.SelectKBest",
    "sklearn.feature_selection._univariate_selection.f_classif",
    # logistic regression
    "sklearn.linear_model._logistic.LogisticRegression",
    # random forest and the isolation forest of the domain
    "sklearn.ensemble._forest.RandomForestClassifier",
    "sklearn.ensemble._iforest.IsolationForest",
    "sklearn.tree._classes.DecisionTreeClassifier",
    "sklearn.tree._classes.ExtraTreeRegressor",
    "sklearn.tree._tree.Tree",
    # histogram gradient boosting (classifier and the µm regressor)
    "sklearn.ensemble._hist_gradient_boosting.gradient_boosting.HistGradientBoostingClassifier",
    "sklearn.ensemble._hist_gradient_boosting.gradient_boosting.HistGradientBoostingRegressor",
    "sklearn.ensemble._hist_gradient_boosting.binning._BinMapper",
    "sklearn.ensemble._hist_gradient_boosting.predictor.TreePredictor",
    "sklearn._loss.loss.HalfBinomialLoss", "sklearn._loss.loss.HalfMultinomialLoss",
    "sklearn._loss.loss.HalfSquaredError",
    "sklearn._loss._loss.CyHalfBinomialLoss", "sklearn._loss._loss.CyHalfMultinomialLoss",
    "sklearn._loss._loss.CyHalfSquaredError",
    "sklearn._loss.link.IdentityLink", "sklearn._loss.link.LogitLink", "sklearn._loss.link.MultinomialLogit",
    "sklearn._loss.link.Interval",
    # the pattern estimator (_patterns.py): a ridge per part inside a pipeline
    "planetvib.detect._patterns.PatternClassifier",
    "planetvib.detect._patterns.PatternRegressor",
    "sklearn.linear_model._ridge.RidgeCV",
    # SVM with temperature-scaled probabilities
    "sklearn.svm._classes.SVC",
    "sklearn.calibration.CalibratedClassifierCV",
    "sklearn.calibration._CalibratedClassifier",
    "sklearn.calibration._TemperatureScaling",
})


def card_path(path) -> Path:
    """The card beside a model file: ``model.skops`` -> ``model.card.json``.

    Examples
    --------
    >>> card_path("models/gearbox.skops").as_posix()
    'models/gearbox.card.json'
    >>> card_path("model").name
    'model.card.json'
    """
    path = Path(path)
    stem = path.name[: -len(path.suffix)] if path.suffix else path.name
    return path.with_name(stem + ".card.json")


def sha256(path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def _schema_types(node, out: set) -> set:
    if isinstance(node, dict):
        if "__class__" in node and "__module__" in node:
            out.add(f"{node['__module__']}.{node['__class__']}")
        for v in node.values():
            _schema_types(v, out)
    elif isinstance(node, list):
        for v in node:
            _schema_types(v, out)
    return out


def _check_archive(path: Path) -> None:
    """Steps 1 and 3: a zip whose schema names only allowed types (JSON only, nothing constructed)."""
    if not zipfile.is_zipfile(path):
        with open(path, "rb") as f:
            head = f.read(2)
        kind = " (it looks like a pickle, which planetvib never loads)" if head[:1] == b"\x80" else ""
        raise ModelError(f"{path}: not a skops model file{kind}; nothing from it was loaded")
    try:
        with zipfile.ZipFile(path) as z:
            if z.getinfo("schema.json").file_size > MAX_SCHEMA_BYTES:
                raise ModelError(f"{path}: refused, its schema.json is larger than {MAX_SCHEMA_BYTES >> 20} MiB")
            schema = json.loads(z.read("schema.json"))
    except (KeyError, ValueError, zipfile.BadZipFile, zlib.error, EOFError, NotImplementedError,
            RuntimeError) as exc:
        # a damaged deflate stream (zlib.error), an entry's unknown zip version (NotImplementedError), a
        # cut stream (EOFError), an encryption flag (RuntimeError): found by tests/test_fuzz_deep.py
        raise ModelError(f"{path}: not a skops model file (no readable schema.json: "
                         f"{_one_line(exc)})") from None
    bad = sorted(_schema_types(schema, set()) - ALLOWED_TYPES)
    if bad:
        raise ModelError(f"{path}: refused, it contains types that planetvib does not trust: {_names(bad)}; "
                         "nothing from it was loaded")


def _bad_tree(obj, seen=None) -> str | None:
    """What is wrong with a tree of ``obj`` (a node index or feature out of range), or None.

    scikit-learn's compiled tree code follows the node arrays it is given
    without checking them: a file whose arrays were garbled (and its card's
    checksum recomputed) can make a prediction read outside them and crash the
    process (found by ``tests/test_fuzz_deep.py``).  Every
    :class:`sklearn.tree._tree.Tree` (decision trees, forests, the isolation
    forest) and every histogram-gradient-boosting ``TreePredictor`` reachable
    from ``obj`` is checked: children are -1 or a node of the tree, features
    lie in ``[0, n_features)`` at split nodes.
    """
    import numpy as np

    seen = set() if seen is None else seen
    if id(obj) in seen or obj is None or isinstance(obj, (str, bytes, int, float, bool, np.ndarray)):
        return None
    seen.add(id(obj))
    kind = type(obj).__name__
    if kind == "Tree" and hasattr(obj, "children_left"):
        n = int(obj.node_count)
        left, right, feat = (np.asarray(a) for a in (obj.children_left, obj.children_right, obj.feature))
        split = left != -1
        if (len(left) != n or len(right) != n or len(feat) != n or np.any((left < -1) | (left >= n))
                or np.any((right < -1) | (right >= n)) or np.any(split != (right != -1))
                or np.any((feat[split] < 0) | (feat[split] >= int(obj.n_features)))):
            return "a decision tree's node arrays point outside the tree"
        return None
    if kind == "TreePredictor" and hasattr(obj, "nodes"):
        nodes = obj.nodes
        n = len(nodes)
        inner = ~nodes["is_leaf"].astype(bool)
        for side in ("left", "right"):
            idx = nodes[side][inner]
            if np.any((idx < 0) | (idx >= n)):
                return "a gradient-boosting tree's node arrays point outside the tree"
        if np.any(nodes["feature_idx"][inner] < 0):
            return "a gradient-boosting tree names a negative feature"
        return None
    if isinstance(obj, dict):
        children = list(obj.values())
    elif isinstance(obj, (list, tuple)):
        children = list(obj)
    elif hasattr(obj, "__dict__") and type(obj).__module__.startswith(("sklearn", "planetvib")):
        children = list(vars(obj).values())
    else:
        return None
    for c in children:
        bad = _bad_tree(c, seen)
        if bad:
            return bad
    return None


def _names(names) -> str:
    """Untrusted type names, one line: a name with a line break or an escape sequence as its ``repr``."""
    return ", ".join(str(n) if str(n).isprintable() else repr(str(n)) for n in names)


def _one_line(exc: BaseException) -> str:
    return " ".join(f"{type(exc).__name__}: {exc}".split())


def read_card(path) -> dict:
    """The card beside ``path`` (the model file), checked for its version.

    Only JSON is read (``planetvib inspect MODEL.skops`` shows a model this
    way without loading it).

    Raises
    ------
    ModelError
        The card is missing, not JSON, not a card, or newer than
        :data:`CARD_VERSION` (both versions named).

    Examples
    --------
    >>> import json, tempfile
    >>> from pathlib import Path
    >>> d = tempfile.TemporaryDirectory()
    >>> _ = (Path(d.name) / "model.card.json").write_text(json.dumps(
    ...     {"card_version": 1, "selected_model": "rf", "classes": ["none", "severe"]}))
    >>> card = read_card(Path(d.name) / "model.skops")
    >>> card["selected_model"], card["classes"]
    ('rf', ['none', 'severe'])
    >>> _ = (Path(d.name) / "model.card.json").write_text(json.dumps({"card_version": 99}))
    >>> read_card(Path(d.name) / "model.skops")
    Traceback (most recent call last):
    ...
    planetvib.errors.ModelError: .../model.skops: the model card has version 99, newer than version 1 that planetvib ... reads (written by a newer planetvib); upgrade planetvib
    >>> d.cleanup()
    """
    from planetvib import __version__

    cp = card_path(path)
    if not cp.is_file():
        raise ModelError(f"{path}: its model card {cp.name} is missing (a model file is the .skops file "
                         "and the .card.json beside it)")
    try:
        card = json.loads(cp.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise ModelError(f"{cp}: not a readable model card ({exc})") from None
    if not isinstance(card, dict):
        raise ModelError(f"{cp}: not a model card (no JSON object)")
    v = card.get("card_version")
    if not isinstance(v, int) or isinstance(v, bool) or v < 1:
        raise ModelError(f"{cp}: not a model card (card_version {v!r})")
    if v > CARD_VERSION:
        made = card.get("planetvib_version")
        made = f"planetvib {made}" if made else "a newer planetvib"
        raise ModelError(f"{path}: the model card has version {v}, newer than version {CARD_VERSION} that "
                         f"planetvib {__version__} reads (written by {made}); upgrade planetvib")
    return card


def card_extraction(card: dict, kinematics=None) -> dict:
    """The keywords of :func:`planetvib.features.feature_table` that give a model's features, from its card
    alone (``TrainedModel.extraction_options``; ``planetvib score`` computes the features with them while
    the model loads).

    The card's ``extraction``, else planetvib's default windows, without the
    training table's channel selection; ``kinematics``, given, is added.

    Examples
    --------
    >>> card_extraction({"extraction": {"window_revs": 4, "sidebands": 2, "channels": ["ring2.ax"]}})
    {'window_revs': 4, 'sidebands': 2}
    >>> card_extraction({})
    {'window_revs': 4.0, 'sidebands': 3}
    """
    from planetvib import vocab

    opts = dict(card.get("extraction") or {"window_revs": vocab.DEFAULT_WINDOW_REVS,
                                           "sidebands": vocab.DEFAULT_SIDEBANDS})
    opts.pop("channels", None)
    if kinematics is not None:
        opts["kinematics"] = kinematics
    return opts


def card_feature_table(card: dict, paths, *, read_options=None, kinematics=None, progress: bool = False):
    """:func:`planetvib.features.feature_table` of ``paths`` with the extraction options of ``card``
    (:func:`card_extraction`), on one BLAS thread: ``TrainedModel.feature_table``, which the notes of
    that method explain, from the card alone (no scikit-learn imported: ``planetvib score``'s feature
    process)."""
    from threadpoolctl import threadpool_limits

    from planetvib.features import feature_table

    with threadpool_limits(limits=1):
        return feature_table(paths, progress=progress, read_options=read_options,
                             **card_extraction(card, kinematics))


def _no_estimators():
    """The stand-in for ``sklearn.utils.all_estimators`` while :func:`skops_io` imports skops (no estimator)."""
    return []


def skops_io():
    """:mod:`skops.io`, imported without its walk through every module of scikit-learn.

    Importing ``skops.io`` builds skops' default list of trusted estimators
    (``skops/io/_trusted_types.py``, ``SKLEARN_ESTIMATOR_TYPE_NAMES``) from
    :func:`sklearn.utils.all_estimators`, which imports every public module of
    scikit-learn to find its estimator classes (and, through them, pytest and
    dask when they are installed): 1.3 s of a 4.4 s ``planetvib score`` from a
    cold start (issue 18).  planetvib never uses that list: it loads only
    files whose every type is on :data:`ALLOWED_TYPES` (steps 2 and 4 of the
    module docstring) and passes that list to :func:`skops.io.load` as
    ``trusted=``.  So, while ``skops.io`` is first imported, that walk is given
    no estimator: skops' defaults then trust no scikit-learn estimator at all
    (its internal loss, link and binning types stay trusted), the strictest
    setting, and every type a planetvib file holds is trusted because
    planetvib names it.

    The list is built once per process: a program that also loads other
    skops files and relies on skops' default trust of every scikit-learn
    estimator imports ``skops.io`` before it loads a planetvib model (then
    nothing is changed here), or passes its types as ``trusted=``.
    """
    import sys

    if "skops.io" in sys.modules:
        return sys.modules["skops.io"]
    import sklearn.utils

    walk = sklearn.utils.all_estimators
    sklearn.utils.all_estimators = _no_estimators
    try:
        import skops.io
    finally:
        sklearn.utils.all_estimators = walk
    return skops.io


def _why_not_loaded(sio, path: Path, exc: Exception):
    """The ModelError of a file that :func:`skops.io.load` refused or could not load: skops' parser
    refused it (a damaged archive), it holds types outside the allow-list (named), or loading failed."""
    try:
        untrusted = set(sio.get_untrusted_types(file=path))
    except Exception as parse:  # a damaged archive: skops' own parser refused it
        raise ModelError(f"{path}: not a readable skops model file ({_one_line(parse)})") from None
    bad = sorted(untrusted - ALLOWED_TYPES)
    if bad:
        raise ModelError(f"{path}: refused, it contains types that planetvib does not trust: {_names(bad)}; "
                         "nothing from it was loaded")
    raise ModelError(f"{path}: cannot be loaded ({_one_line(exc)})") from None


def load_bundle(path) -> tuple[dict, dict]:
    """Read a model file and its card safely (module docstring); return (bundle, card)."""
    path = Path(path)
    if not path.is_file():
        raise ModelError(f"{path}: no such model file")
    _check_archive(path)
    card = read_card(path)
    if card.get("model_sha256") not in (None, sha256(path)):
        raise ModelError(f"{path}: its card {card_path(path).name} belongs to another model file "
                         "(the checksums differ); save the model again")
    sio = skops_io()       # imported only now: a file refused above never costs its import
    try:
        # skops audits the whole tree against the trusted types before it constructs anything: step 4
        bundle = sio.load(path, trusted=sorted(ALLOWED_TYPES))
    except Exception as exc:
        _why_not_loaded(sio, path, exc)
    if not isinstance(bundle, dict) or bundle.get("format") != FORMAT:
        raise ModelError(f"{path}: a skops file, but not a planetvib model")
    bad_tree = _bad_tree(bundle)
    if bad_tree:
        raise ModelError(f"{path}: refused, {bad_tree}; the file is damaged: train and save the model again")
    if card.get("feature_names") != bundle.get("feature_names") or card.get("classes") != bundle.get("classes"):
        raise ModelError(f"{path}: its card {card_path(path).name} does not match the model "
                         "(feature names or classes differ)")
    return bundle, card
