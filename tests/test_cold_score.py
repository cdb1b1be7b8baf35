"""Scoring from a cold start (issue 18) and the names of scoring (issue 17, item 5).

* ``import planetvib.detect`` imports its submodules when a name is first used (``planetvib score`` needs
  neither the evaluation nor scikit-learn's walk of every module that ``import skops.io`` makes);
  ``bench/cold_score.py`` measures the time.
* ``TrainedModel.score_files`` takes recording paths, ``TrainedModel.score_table`` a feature table; both
  give the same verdicts, and ``planetvib score`` prints them, its reasons naming the command's flags.
"""
from __future__ import annotations

import json
import subprocess
import sys
import warnings

import numpy as np
import pandas as pd
import pytest

from planetvib.errors import ConfigError, ModelError

RATE = 2560.0


def in_new_process(code: str) -> str:
    """What ``code`` prints, run by a new interpreter (nothing imported yet)."""
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    return done.stdout.strip()


def test_the_package_imports_nothing_until_a_name_is_used_and_skops_does_not_walk_sklearn():
    """One new process: ``planetvib.detect`` alone imports no scikit-learn; the model imports neither the
    evaluation nor the candidates' learners; skops comes without its walk of every scikit-learn module
    (its default list of trusted estimators is empty, ``all_estimators`` is sklearn's own again)."""
    out = in_new_process(
        "import sys, planetvib.detect as d\n"
        "print('sklearn' in sys.modules, 'planetvib.detect._model' in sys.modules)\n"
        "d.TrainedModel, d.scores_frame\n"
        "print('planetvib.detect._model' in sys.modules, 'planetvib.detect._evaluate' in sys.modules,\n"
        "      'sklearn.calibration' in sys.modules, 'sklearn.ensemble' in sys.modules)\n"
        "from planetvib.detect._files import skops_io\n"
        "sio = skops_io()\n"
        "import sklearn.utils, skops.io._trusted_types as t\n"
        "print(sio is sys.modules['skops.io'], t.SKLEARN_ESTIMATOR_TYPE_NAMES,\n"
        "      sklearn.utils.all_estimators.__module__, 'sklearn.gaussian_process' in sys.modules)")
    assert out.splitlines() == ["False False", "True False False False", "True [] sklearn.utils.discovery False"]


def test_every_public_name_resolves_and_is_listed():
    import importlib

    import planetvib.detect as d
    assert set(d.__all__) == set(d._WHERE)
    for name in d.__all__:
        assert getattr(d, name) is getattr(importlib.import_module(f"planetvib.detect.{d._WHERE[name]}"), name)
    assert "score_files" not in dir(d) and "TrainedModel" in dir(d)
    with pytest.raises(AttributeError, match="no attribute 'score_files'"):
        d.score_files


def tiny_table(n_runs: int = 4, windows: int = 2) -> pd.DataFrame:
    """A feature table of ``n_runs`` runs, half of them loud (severe)."""
    rows = []
    for r in range(n_runs):
        for w in range(windows):
            loud = r >= n_runs // 2
            rows.append({"file": f"run{r}.csv", "window": w, "speed_rad_s": 121.0,
                         "severity": "severe" if loud else "none",
                         "a1.rms": (2.0 if loud else 1.0) + 0.05 * (w - r % 2),
                         "a1.kurtosis": 3.0 + 0.05 * w})
    return pd.DataFrame(rows)


@pytest.fixture(scope="module")
def saved_model(tmp_path_factory):
    """A logistic regression on two features of one channel, saved with an extraction of 1 s windows."""
    from planetvib.detect import train
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        tm = train(tiny_table(), model="logreg")
    tm.card["extraction"] = {"window_revs": 4.0, "sidebands": 3, "window_s": 1.0}
    path = tmp_path_factory.mktemp("model") / "m.skops"
    tm.save(path)
    return path


def test_a_model_loads_in_a_new_process_and_a_type_off_the_allow_list_is_still_refused(saved_model, tmp_path):
    """skops' defaults in a planetvib process trust no estimator; planetvib's list is what loads a file."""
    import skops.io as sio
    from sklearn.cluster import KMeans

    from planetvib.detect._files import card_path
    bad = tmp_path / "kmeans.skops"
    sio.dump({"format": "planetvib.detect.model", "classifier": KMeans(n_clusters=2)}, bad)
    card_path(bad).write_text(card_path(saved_model).read_text(encoding="utf-8"), encoding="utf-8")
    out = in_new_process(
        "from planetvib.detect import TrainedModel\n"
        "from planetvib.errors import ModelError\n"
        f"print(TrainedModel.from_file({str(saved_model)!r}).classes)\n"
        "try:\n"
        f"    TrainedModel.from_file({str(bad)!r})\n"
        "except ModelError as e:\n"
        "    print(e)")
    first, second = out.splitlines()
    assert first == "['none', 'severe']"
    assert "refused, it contains types that planetvib does not trust: sklearn.cluster._kmeans.KMeans" in second


@pytest.fixture(scope="module")
def recordings(tmp_path_factory):
    """Two CSV recordings of one channel ``a1`` (3 s at 2560 Hz): a quiet one and a loud one."""
    d = tmp_path_factory.mktemp("rec")
    rng = np.random.default_rng(0)
    out = []
    for name, gain in (("quiet.csv", 1.0), ("loud.csv", 2.0)):
        path = d / name
        pd.DataFrame({"a1": gain * rng.standard_normal(3 * int(RATE))}).to_csv(path, index=False)
        out.append(path)
    return out


def test_score_files_takes_paths_and_gives_what_score_table_gives_of_their_features(saved_model, recordings):
    from planetvib.detect import TrainedModel
    tm = TrainedModel.from_file(saved_model)
    ro = {"sample_rate": RATE, "speed_rad_s": 121.0}
    got = tm.score_files(recordings, read_options=ro)
    df, rep = tm.feature_table(recordings, read_options=ro)
    assert rep.n_ok == 2 and {"a1.rms", "a1.kurtosis"} <= set(df.columns)
    assert got == tm.score_table(df, read_options=ro)
    assert [r["file"] for r in got] == [str(p) for p in recordings]
    assert [r["class"] for r in got] == ["none", "severe"]


def test_score_files_refuses_a_table_naming_score_table(saved_model):
    from planetvib.detect import TrainedModel
    tm = TrainedModel.from_file(saved_model)
    with pytest.raises(ConfigError, match=r"score_table") as exc:
        tm.score_files(tiny_table())
    assert exc.value.field == "paths"
    with pytest.raises(ConfigError, match="recordings are scored by their paths with score_files"):
        tm.score_table([str(p) for p in ["a.csv"]])


def test_score_files_of_unreadable_files_says_why(saved_model, tmp_path, recordings):
    from planetvib.detect import TrainedModel
    tm = TrainedModel.from_file(saved_model)
    junk = tmp_path / "junk.csv"
    junk.write_text("not,a\nrecording\n", encoding="utf-8")
    with pytest.raises(ConfigError, match=r"every file was skipped; .*junk\.csv") as exc:
        tm.score_files([junk], read_options={"sample_rate": RATE})
    assert exc.value.field == "paths"
    with pytest.warns(UserWarning, match=r"skipped .*junk\.csv"):
        got = tm.score_files([junk, recordings[0]], read_options={"sample_rate": RATE})
    assert [r["file"] for r in got] == [str(recordings[0])]


def test_the_cli_prints_what_score_files_gives_in_its_flags(saved_model, recordings, capsys):
    from planetvib.cli._score import _in_flags
    from planetvib.cli.main import main
    from planetvib.detect import TrainedModel
    code = main(["score", *map(str, recordings), "--model", str(saved_model), "--sample-rate", str(RATE),
                 "--speed", "121", "--json"])
    out, err = capsys.readouterr()
    assert code == 0, err
    lib = TrainedModel.from_file(saved_model).score_files(recordings,
                                                          read_options={"sample_rate": RATE, "speed_rad_s": 121.0})
    assert json.loads(out) == json.loads(json.dumps(_in_flags(lib), default=str))
    # the library's "no kinematic labels (mesh_hz, carrier_hz, speed_rad_s)" reads as the flags that give them
    assert "(mesh_hz, carrier_hz, speed_rad_s)" in json.dumps(lib)
    assert "(mesh_hz" not in out and "(--mesh-hz, --carrier-hz, --speed)" in out


def test_the_cli_names_its_flags_in_every_reason(capsys):
    """A reason of the library names API fields (sample_rate, speed_rad_s); score prints its flags, in the
    table, the JSON and the CSV, and leaves feature names (input.speed_rad_s) as they are."""
    from planetvib.cli._score import _in_flags
    from planetvib.detect import scores_frame
    why = ("the mesh line is not where the model's kinematics put it (check sample_rate), or a speed of "
           "486.9 rad/s would put it there (check speed_rad_s)")
    res = [{"file": "a.mcap", "class": "none", "probabilities": {"none": 1.0}, "eccentricity_um": None,
            "n_windows": 2, "speed_rad_s": 250.0, "in_domain": False, "domain_reason": why,
            "domain": {"speed": {"check": "speed 250 rad/s within the trained range", "speed_column":
                                 "input.speed_rad_s"},
                       "kinematics": {"mesh_line": {"check": why}}, "notes": ["mesh line not checked: give "
                                                                              "sample_rate="]},
            "windows": []}]
    out = _in_flags(res)[0]
    flagged = "(check --sample-rate), or a speed of 486.9 rad/s would put it there (check --speed)"
    assert out["domain_reason"].endswith(flagged)
    assert out["domain"]["kinematics"]["mesh_line"]["check"].endswith(flagged)
    assert out["domain"]["notes"] == ["mesh line not checked: give --sample-rate"]
    assert out["domain"]["speed"]["speed_column"] == "input.speed_rad_s"
    assert res[0]["domain_reason"] == why                                    # the library's result unchanged
    assert scores_frame([out])["domain_reason"].iloc[0].endswith(flagged)   # what --csv prints


# ---------------------------------------------- the features computed while the model loads (cli/_score.py)
#: ``planetvib score`` in a new process (one thread, as from a shell), counting the feature processes forked.
CLI_CHILD = r"""
import json, sys
from planetvib.cli import _score
from planetvib.cli.main import main
forks = []
init = _score._Forked.__init__
def counted(self, fn):
    init(self, fn)
    forks.append(self.pid is not None)
_score._Forked.__init__ = counted
code = main(sys.argv[2:])
sys.stdout.flush()
with open(sys.argv[1], "w") as f:
    json.dump({"code": code, "forks": forks}, f)
"""


def _score_cli(argv, tmp_path, *, serial: bool):
    """``planetvib score ARGV`` in a new process, its features in a forked child (or, ``serial``, after the
    model has loaded, in that process); its exit code, stdout, stderr and the forks made."""
    import os

    from planetvib.cli._score import SERIAL_ENV
    env = {k: v for k, v in os.environ.items() if k != SERIAL_ENV}
    if serial:
        env[SERIAL_ENV] = "1"
    where = tmp_path / f"cli-{'serial' if serial else 'forked'}.json"
    done = subprocess.run([sys.executable, "-c", CLI_CHILD, str(where), "score", *argv], capture_output=True,
                          text=True, env=env)
    got = json.loads(where.read_text(encoding="utf-8"))
    return got["code"], done.stdout, done.stderr, got["forks"]


def test_score_with_its_features_in_a_child_gives_what_it_gives_in_one_process(saved_model, recordings, tmp_path):
    """The verdicts, the warnings (a file skipped, told by the child) and the exit code are the same, and the
    child was forked (this process runs one thread)."""
    junk = tmp_path / "junk.csv"
    junk.write_text("not,a\nrecording\n", encoding="utf-8")
    argv = [*map(str, recordings), str(junk), "--model", str(saved_model), "--sample-rate", str(RATE),
            "--speed", "121", "--json"]
    forked = _score_cli(argv, tmp_path, serial=False)
    serial = _score_cli(argv, tmp_path, serial=True)
    assert forked[3] == [True] and serial[3] == [False]
    assert forked[0] == serial[0] == 0
    assert json.loads(forked[1]) == json.loads(serial[1]) and len(json.loads(forked[1])) == 2
    assert forked[2] == serial[2] and "junk.csv" in forked[2]


def test_an_error_of_the_feature_child_is_told_by_the_parent_as_itself(saved_model, recordings, tmp_path):
    """A CSV read without its rate fails in the child (a ConfigError, which pickles as itself): one line and
    exit code 2, as in one process."""
    argv = [str(recordings[0]), "--model", str(saved_model)]
    forked = _score_cli(argv, tmp_path, serial=False)
    serial = _score_cli(argv, tmp_path, serial=True)
    assert forked[3] == [True]
    assert forked[0] == serial[0] == 2
    assert forked[2] == serial[2] and forked[2].startswith("planetvib score: error: ")
    assert "sample" in forked[2] and len(forked[2].strip().splitlines()) == 1


def test_a_damaged_model_with_a_readable_card_stops_the_child_and_names_the_model(saved_model, recordings, tmp_path):
    import shutil

    from planetvib.detect._files import card_path
    bad = tmp_path / "m.skops"
    bad.write_bytes(b"PK\x03\x04 not a zip archive")
    shutil.copy(card_path(saved_model), card_path(bad))
    argv = [str(recordings[0]), "--model", str(bad), "--sample-rate", str(RATE)]
    forked = _score_cli(argv, tmp_path, serial=False)
    serial = _score_cli(argv, tmp_path, serial=True)
    assert forked[3] == [True]                          # the card was read, so the features were started
    assert forked[0] == serial[0] == 2
    assert forked[2] == serial[2] and str(bad) in forked[2]


def test_a_child_that_dies_before_it_answers_is_one_clear_error():
    """In a new process (one thread, so the child is forked; here the child kills itself)."""
    import signal

    from planetvib.cli._score import SERIAL_ENV
    out = in_new_process(
        "import os, signal\n"
        "from planetvib.cli._score import _Forked\n"
        "from planetvib.errors import PlanetvibError\n"
        "job = _Forked(lambda: os.kill(os.getpid(), signal.SIGKILL))\n"
        "print(job.pid is not None)\n"
        "try:\n"
        "    job.result()\n"
        "except PlanetvibError as e:\n"
        "    print(e)")
    forked, message = out.splitlines()
    assert forked == "True"
    assert message == (f"the feature process was killed by signal {int(signal.SIGKILL)} before it sent the "
                       f"features back; score again (or set {SERIAL_ENV}=1 to compute them in one process)")


def test_the_child_sends_back_its_value_its_warnings_and_its_error_as_themselves():
    from planetvib.cli._score import _Forked

    def works():
        warnings.warn("said in the child", UserWarning)
        return {"rows": np.arange(3)}

    job = _Forked(works)
    with pytest.warns(UserWarning, match="said in the child"):
        got = job.result()
    assert got["rows"].tolist() == [0, 1, 2]

    def fails():
        raise ConfigError("sample_rate", None, "a rate in Hz", hint="give --sample-rate")
    with pytest.raises(ConfigError) as exc:
        _Forked(fails).result()
    assert exc.value.field == "sample_rate" and exc.value.hint == "give --sample-rate"


def test_train_keeps_the_tables_extraction_options_in_the_card_so_scoring_repeats_them():
    """``train(df)`` of the API, not only ``planetvib train``, records ``df.attrs["extraction"]``."""
    from planetvib.detect import train
    df = tiny_table()
    df.attrs["extraction"] = {"window_revs": 2.0, "sidebands": 2, "channels": ["a1"]}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        tm = train(df, model="logreg")
        plain = train(tiny_table(), model="logreg")
    assert tm.card["extraction"] == {"window_revs": 2.0, "sidebands": 2, "channels": ["a1"]}
    assert tm.extraction_options() == {"window_revs": 2.0, "sidebands": 2}
    assert plain.card["extraction"] is None
    json.dumps(tm.card, allow_nan=False)


def test_the_vocabularys_feature_heads_are_the_feature_stages_and_scoring_does_not_import_it():
    """``vocab.FEATURE_HEADS`` (where a channel name ends) is what ``feature_names`` gives, so that loading a
    model and scoring a table need not import the feature stage (numba): ``planetvib score`` imports it in
    its feature process only."""
    from planetvib import vocab
    from planetvib.detect._sensors import _HEAD
    from planetvib.features import feature_names
    words = {n.split(".")[1] for n in feature_names(channels=["x"], n_planet_sets=2, sidebands=2, harmonics=3)}
    assert {w for w in words if not _HEAD.match(w)} == set(vocab.FEATURE_HEADS)
    model = "m.skops"
    out = in_new_process(
        "import sys, warnings, pandas as pd\n"
        "from planetvib.detect import train, TrainedModel\n"
        f"exec({repr(chr(10).join(__import__('inspect').getsource(tiny_table).splitlines()))})\n"
        "warnings.simplefilter('ignore')\n"
        "import tempfile, pathlib\n"
        "d = pathlib.Path(tempfile.mkdtemp())\n"
        f"train(tiny_table(), model='logreg').save(d / {model!r})\n"
        f"tm = TrainedModel.from_file(d / {model!r})\n"
        "tm.score_table(tiny_table())\n"
        "print('planetvib.features' in sys.modules, 'numba' in sys.modules)")
    assert out.splitlines()[-1] == "False False"


def test_score_called_in_a_running_program_leaves_its_garbage_collector_as_it_was(saved_model, recordings, capsys):
    """The collector is turned off (then its survivors frozen) only in a new process; a program that has
    already imported scikit-learn and calls main() keeps its collector on and nothing frozen."""
    import gc

    import sklearn  # noqa: F401 - a running program that has the learners already

    from planetvib.cli.main import main
    frozen = gc.get_freeze_count()
    code = main(["score", str(recordings[0]), "--model", str(saved_model), "--sample-rate", str(RATE)])
    capsys.readouterr()
    assert code == 0
    assert gc.isenabled() and gc.get_freeze_count() == frozen


def test_a_cold_score_turns_the_collector_back_on_and_freezes_what_the_imports_made(saved_model, recordings):
    out = in_new_process(
        "import gc, sys\n"
        "from planetvib.cli.main import main\n"
        f"code = main(['score', {str(recordings[0])!r}, '--model', {str(saved_model)!r}, '--sample-rate', "
        f"'{RATE}'])\n"
        "print(code, gc.isenabled(), gc.get_freeze_count() > 10000)")
    lines = out.splitlines()
    assert lines[0].startswith("file") and "quiet.csv" in lines[1]        # the verdict table
    assert lines[-1] == "0 True True"
