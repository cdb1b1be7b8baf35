"""A dask worker killed (SIGKILL) in the middle of `generate` and of `features` (issue 18).

With a LocalCluster of two worker processes (each under a nanny, which starts
a new one), one worker is killed once the first result is in.  The command
either finishes, or stops with one error; a rerun (``--resume`` for a
dataset) then finishes it.  Afterwards every run and every feature row is
there exactly once, and equal to what an undisturbed local run gives.
"""
from __future__ import annotations

import os
import signal
import threading
import time

import pandas as pd
import pytest

distributed = pytest.importorskip("distributed")

from planetvib.data import DatasetSpec, generate_dataset, read_manifest  # noqa: E402
from planetvib.errors import PlanetvibError  # noqa: E402
from planetvib.features import feature_table, write_feature_table  # noqa: E402

SPEC = DatasetSpec(eccentricities_um=(0.0, 40.0, 80.0), speeds_rad_s=(121.0,), seeds=3, duration_s=0.5,
                   transient_s=0.05, encoders=("input", "output"))


@pytest.fixture(scope="module")
def cluster():
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                                  silence_logs=50) as c:
        yield c


def _worker_pids(cluster) -> list[int]:
    with distributed.Client(cluster.scheduler_address, timeout="20s") as client:
        return sorted(client.run(os.getpid).values())


def _kill_one_worker_when(cluster, ready, timeout_s: float = 120.0, done=lambda: 0) -> threading.Thread:
    """A thread that SIGKILLs one worker process as soon as ``ready()`` is true; ``done()`` at that moment
    (what was finished when the kill landed) is kept as ``killer.done_at_kill``."""
    pids = _worker_pids(cluster)
    assert len(pids) == 2

    def killer():
        t0 = time.monotonic()
        while not ready() and time.monotonic() - t0 < timeout_s:
            time.sleep(0.05)
        killer.done_at_kill = done()
        os.kill(pids[0], signal.SIGKILL)
        killer.killed = True

    killer.killed = False
    th = threading.Thread(target=killer, daemon=True)
    th.start()
    th.killer = killer
    return th


def _wait_for_two_workers(cluster, timeout_s: float = 60.0) -> None:
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout_s:
        try:
            if len(_worker_pids(cluster)) == 2:
                return
        except Exception:  # noqa: BLE001 - the cluster is restarting a worker
            pass
        time.sleep(0.5)
    pytest.fail("the nanny did not bring the killed worker back")


def _run(fn, *args, **kwargs):
    """fn(...); a PlanetvibError is an outcome the test accepts (one error, then a rerun), returned."""
    try:
        return fn(*args, **kwargs)
    except PlanetvibError as exc:
        assert "\n" not in str(exc)
        return exc


def test_a_worker_killed_during_generate_loses_and_duplicates_no_run(cluster, tmp_path):
    folder = tmp_path / "ds"
    runs = folder / "runs"
    th = _kill_one_worker_when(cluster, lambda: runs.is_dir() and any(runs.glob("*.mcap")),
                               done=lambda: len(list(runs.glob("*.mcap"))))
    first = _run(generate_dataset, folder, SPEC, scheduler=cluster.scheduler_address, progress=False)
    th.join(timeout=150)
    assert th.killer.killed and 1 <= th.killer.done_at_kill < 9      # the kill landed in the middle
    _wait_for_two_workers(cluster)
    again = generate_dataset(folder, None, scheduler=cluster.scheduler_address, progress=False)   # --resume
    man = read_manifest(folder)
    planned = 3 * 3
    assert len(man) == planned and man["run_id"].is_unique and (man["status"] == "done").all()
    files = sorted(p.stem for p in runs.glob("*.mcap"))
    assert files == sorted(man["run_id"]) and not [p for p in runs.iterdir() if p.name.startswith(".")]
    done_first = planned if isinstance(first, PlanetvibError) else first.already_done + first.generated
    assert again.already_done + again.generated == planned and again.failed == []
    assert done_first >= 1
    print(f"\ngenerate with a worker killed: first call {'stopped: ' + str(first) if isinstance(first, PlanetvibError) else f'finished {first.generated} runs, {len(first.failed)} failed'}; "
          f"the rerun made {again.generated}")


@pytest.fixture(scope="module")
def recordings(tmp_path_factory):
    folder = tmp_path_factory.mktemp("recs")
    generate_dataset(folder, SPEC, progress=False)
    return folder


def test_a_worker_killed_during_features_loses_and_duplicates_no_row(cluster, recordings, tmp_path):
    want, _ = feature_table([recordings], progress=False)
    out = tmp_path / "f.parquet"
    parts = tmp_path / ".f.parquet.parts"
    th = _kill_one_worker_when(cluster, lambda: parts.is_dir() and any(parts.glob("*.parquet")),
                               done=lambda: len(list(parts.glob("*.parquet"))))
    first = _run(write_feature_table, [recordings], out, scheduler=cluster.scheduler_address, progress=False,
                 checkpoint=parts)
    th.join(timeout=150)
    assert th.killer.killed
    _wait_for_two_workers(cluster)
    print(f"\nfeatures with a worker killed: first call {'stopped: ' + str(first) if isinstance(first, PlanetvibError) else f'finished: {first.n_ok} files, {len(first.skipped)} skipped'}")
    if isinstance(first, PlanetvibError) or not out.is_file():
        write_feature_table([recordings], out, scheduler=cluster.scheduler_address, progress=False, checkpoint=parts)
    got = pd.read_parquet(out)
    assert not got.duplicated(["file", "window"]).any()
    pd.testing.assert_frame_equal(got, want)
