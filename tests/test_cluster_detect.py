"""train and evaluate on a dask.distributed cluster through joblib's dask backend (issue 18)."""
from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

distributed = pytest.importorskip("distributed")

from planetvib.cli.main import main  # noqa: E402
from planetvib.detect import TrainedModel  # noqa: E402


@pytest.fixture(scope="module")
def cluster():
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as c:
        yield c


@pytest.fixture(scope="module")
def table(tmp_path_factory):
    """A small feature table: 24 runs of 3 windows, 2 features that tell the classes apart, noisily."""
    rng = np.random.default_rng(0)
    rows = []
    for run in range(24):
        ecc = [0.0, 40.0, 80.0][run % 3]
        for w in range(3):
            rows.append({"file": f"r{run}.mcap", "window": w, "scenario_hash": f"h{run}", "eccentricity_um": ecc,
                         "ring2.tan0.rms": ecc + rng.normal(0, 30), "ring2.tan0.mesh1": 0.5 * ecc + rng.normal(0, 20)})
    path = tmp_path_factory.mktemp("t") / "f.parquet"
    pd.DataFrame(rows).to_parquet(path, index=False)
    return path


def test_train_on_the_cluster_gives_the_local_model(cluster, table, tmp_path, capsys):
    local, remote = tmp_path / "local.skops", tmp_path / "remote.skops"
    assert main(["train", str(table), "--model", "logreg", "-o", str(local), "--quiet"]) == 0
    assert main(["train", str(table), "--model", "logreg", "-o", str(remote), "--quiet",
                 "--scheduler", cluster.scheduler_address]) == 0
    a, b = TrainedModel.from_file(local), TrainedModel.from_file(remote)
    fa, fb = a.card["cv"]["candidates"]["logreg"], b.card["cv"]["candidates"]["logreg"]
    assert 0.3 < fa["balanced_accuracy_mean"] < 1.0                 # a table on which the folds differ
    assert fb["balanced_accuracy_folds"] == fa["balanced_accuracy_folds"]
    assert fb["balanced_accuracy_pooled"] == fa["balanced_accuracy_pooled"]


def test_evaluate_on_the_cluster_gives_the_local_figures(cluster, table, capsys):
    assert main(["evaluate", str(table), "--model", "logreg", "--json", "--quiet"]) == 0
    local = json.loads(capsys.readouterr().out)
    assert main(["evaluate", str(table), "--model", "logreg", "--json", "--quiet",
                 "--scheduler", cluster.scheduler_address]) == 0
    remote = json.loads(capsys.readouterr().out)
    assert remote["balanced_accuracy"] == local["balanced_accuracy"]
    assert remote["confusion_matrix"] == local["confusion_matrix"]


def test_an_unreachable_scheduler_is_one_line_naming_the_flag(table, tmp_path, capsys):
    code = main(["train", str(table), "-o", str(tmp_path / "m.skops"), "--scheduler", "tcp://127.0.0.1:1"])
    err = capsys.readouterr().err
    assert code == 2 and "--scheduler" in err and "Traceback" not in err and len(err.strip().splitlines()) == 1
