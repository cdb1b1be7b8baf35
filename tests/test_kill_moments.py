"""kill -9 at many moments of `generate`, `features` and `train` (issue 18): nothing lost or duplicated.

Each command runs as a chain: it is started, killed with SIGKILL at a moment
(an event seen on disk: a run or a checkpoint part finished, a temporary
being written, the output renamed but the checkpoint not yet removed; or a
time after the start), started again (``--resume`` for generate), killed at
the next moment, and so on; the last rerun must finish.  After every kill:

* whatever sits under a final name is complete (a recording reads whole, a
  model loads with its card), and every file finished before the kill is
  byte-identical (by SHA-256) after the rerun: nothing finished is lost or
  rewritten;
* at the end the outputs are exactly those of an uninterrupted run: the
  planned runs, each once (by run id and by the recording's own hash
  label); the feature rows, each once (by a hash of the row), equal to an
  uninterrupted extraction's; a model that loads and matches its card;
  and no temporaries are left.

The datasets are tiny (0.05 s runs, 1 s recordings at 2.56 kHz, a 48-row
table) so the file takes about a minute.  ``KILLS`` counts the moments that
landed (the process was still running when killed), per command; the last
test prints it (``-s``).  Moments by event wait for their event; should the
command finish first (a much faster machine), the moment is counted as
missed, and each chain must land most of its moments.
"""
from __future__ import annotations

import collections
import hashlib
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

CLI = [sys.executable, "-m", "planetvib.cli.main"]
#: kill moments per command: landed (process killed while running) and missed (it had finished)
KILLS: collections.Counter = collections.Counter()
POLL_S = 0.004
TIMEOUT_S = 120


def _sha(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _temporaries(folder: Path) -> list[Path]:
    return [p for p in folder.rglob(".*") if ".tmp" in p.name]


def _kill_at(command: str, cmd: list[str], moment, *, cwd=None) -> bool:
    """Start ``cmd``, SIGKILL it when ``moment(t_since_start)`` is true; True if it was still running."""
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, cwd=cwd)
    t0 = time.monotonic()
    try:
        while proc.poll() is None and time.monotonic() - t0 < TIMEOUT_S:
            if moment(time.monotonic() - t0):
                break
            time.sleep(POLL_S)
        landed = proc.poll() is None
        proc.send_signal(signal.SIGKILL)
    finally:
        proc.wait()
    KILLS[command, "landed" if landed else "missed"] += 1
    return landed


def _after_s(seconds: float):
    return lambda t: t >= seconds


def _new(folder: Path, glob: str):
    """A file matching ``glob`` in ``folder`` that was not there when this was called (not the
    temporary a previous kill left behind)."""
    before = set(folder.glob(glob)) if folder.is_dir() else set()
    return lambda t: folder.is_dir() and any(p not in before for p in folder.glob(glob))


def _either(*moments):
    return lambda t: any(m(t) for m in moments)


# --- generate ------------------------------------------------------------------------------


GENERATE = CLI + ["generate", "--eccentricities-um", "0,20,40", "--speeds", "121", "--seeds", "3",
                  "--duration", "0.05", "--transient", "0.01", "--jobs", "1", "--quiet"]
N_RUNS = 9


def _finished_runs(runs: Path) -> dict[str, str]:
    return {p.name: _sha(p) for p in runs.glob("*.mcap")} if runs.is_dir() else {}


def test_generate_killed_at_seven_moments_loses_and_duplicates_nothing(tmp_path):
    from planetvib.data import read_manifest, read_recording
    from planetvib.data._dataset import DatasetSpec, plan_runs

    folder = tmp_path / "ds"
    runs = folder / "runs"

    def more_runs(k):
        start = len(list(runs.glob("*.mcap"))) if runs.is_dir() else 0
        return lambda t: runs.is_dir() and len(list(runs.glob("*.mcap"))) >= start + k

    def then(first, seconds):
        """``first``, then ``seconds`` more."""
        seen = []

        def moment(t):
            if not seen and first(t):
                seen.append(t)
            return bool(seen) and t >= seen[0] + seconds
        return moment

    # factories: each moment counts from the start of its own rerun
    moments = [
        ("starting up", lambda: _after_s(0.2)),
        ("spec written, no run yet", lambda: lambda t: (folder / "dataset.json").is_file()),
        # (or, should the write be too short to be seen, once the run is done)
        ("a run being written", lambda: _either(_new(runs, ".*.mcap.tmp-*"), more_runs(1))),
        ("one more run", lambda: more_runs(1)),
        ("the manifest being written", lambda: _either(_new(folder, ".manifest.parquet.tmp-*"), more_runs(1))),
        ("two more runs", lambda: more_runs(2)),
        ("one more run, then 0.15 s", lambda: then(more_runs(1), 0.15)),
    ]
    landed = 0
    previous: dict[str, str] = {}
    for k, (name, moment) in enumerate(moments):
        cmd = GENERATE + ["-o", str(folder)] if k == 0 or not (folder / "dataset.json").is_file() else \
            GENERATE[:4] + ["--resume", str(folder), "--jobs", "1", "--quiet"]
        landed += _kill_at("generate", cmd, moment())
        now = _finished_runs(runs)
        for f, h in previous.items():
            assert now.get(f) == h, f"after the kill at '{name}': {f} finished before, now {now.get(f)}"
        for f in now:
            assert not read_recording(runs / f).truncated, f  # complete under its final name
        previous = now
    assert landed >= len(moments) - 2, dict(KILLS)

    done = subprocess.run(GENERATE[:4] + ["--resume", str(folder), "--jobs", "1", "--quiet"],
                          capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    final = _finished_runs(runs)
    for f, h in previous.items():
        assert final[f] == h, f"{f} was rewritten by the last rerun"
    man = read_manifest(folder)
    planned = {r.run_id for r in plan_runs(DatasetSpec.from_json((folder / "dataset.json").read_text()))}
    assert len(planned) == N_RUNS
    assert sorted(man["run_id"]) == sorted(planned) and man["run_id"].is_unique  # each planned run, once
    assert set(man["status"]) == {"done"}
    assert sorted(final) == sorted(f"{r}.mcap" for r in planned)
    for f in man["file"]:
        rec = read_recording(folder / f)
        assert rec.labels["scenario_hash"] == Path(f).stem and rec.n_samples == int(0.05 * 25600)
    assert not _temporaries(folder)


# --- features ------------------------------------------------------------------------------


FS = 2560.0
N_FILES = 12


@pytest.fixture(scope="module")
def recordings(tmp_path_factory):
    """Twelve 1 s recordings (2 channels, tacho, kinematic labels), written directly (no simulation)."""
    from planetvib.data import write_recording
    d = tmp_path_factory.mktemp("recs")
    t = np.arange(int(FS)) / FS
    files = []
    for k in range(N_FILES):
        rng = np.random.default_rng(k)
        x = np.column_stack([np.sin(2 * np.pi * 213.3 * t) * (1 + 0.05 * k * np.sin(2 * np.pi * 3.37 * t)),
                             rng.standard_normal(len(t))])
        path = d / f"rec{k:02d}.mcap"
        write_recording(path, samples=x, sample_rate=FS, channels=["ring2.ax", "ring2.ay"], units=["m/s^2"] * 2,
                        labels={"mesh_hz": 213.3, "carrier_hz": 3.37, "speed_rad_s": 121.0,
                                "eccentricity_um": 10.0 * k, "seed": k},
                        tacho=((np.arange(len(t)) % 133) < 2).astype(float))
        files.append(str(path))
    return files


def _row_hashes(df: pd.DataFrame) -> collections.Counter:
    """A multiset of row hashes: (file name, window) and every value, so duplicates count twice."""
    df = df.copy()
    df["file"] = df["file"].map(lambda f: Path(f).name)
    cols = sorted(df.columns)
    return collections.Counter(hashlib.sha256(pd.util.hash_pandas_object(df.loc[[i], cols], index=False)
                                              .to_numpy().tobytes()).hexdigest() for i in df.index)


def test_features_killed_at_six_moments_gives_every_row_once(tmp_path, recordings):
    out = tmp_path / "f.parquet"
    parts = tmp_path / ".f.parquet.parts"
    cmd = CLI + ["features", *recordings, "--window-revs", "1", "--jobs", "1", "--quiet", "-o", str(out)]
    ref = tmp_path / "ref.parquet"
    # the uninterrupted run, in another folder (its own checkpoint)
    r = subprocess.run(cmd[:-1] + [str(ref)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    reference = _row_hashes(pd.read_parquet(ref))
    assert sum(reference.values()) > N_FILES and max(reference.values()) == 1

    def finished_parts():
        return sorted(p.name for p in parts.glob("*.parquet") if not p.name.startswith(".")) if parts.is_dir() \
            else []

    def more_parts(k):
        start = len(finished_parts())
        return lambda t: len(finished_parts()) >= start + k

    moments = [
        ("starting up", lambda: _after_s(0.3)),
        ("the first part", lambda: more_parts(1)),
        ("a part being written", lambda: _either(_new(parts, ".*.tmp*"), more_parts(1))),
        ("three more parts", lambda: more_parts(3)),
        ("the table being written", lambda: _new(tmp_path, ".f.parquet.tmp-*")),
        ("the table renamed (the checkpoint being removed, or exiting)", lambda: lambda t: out.is_file()),
    ]
    out.write_bytes(b"previous table")
    landed = 0
    previous_parts: dict[str, str] = {}
    for name, moment in moments:
        if name.startswith("the table renamed") and out.read_bytes() != b"previous table":
            out.unlink()  # so that the event is this run's rename
        landed += _kill_at("features", cmd, moment())
        # under the final name: the previous table or a complete new one
        if out.is_file() and out.read_bytes() != b"previous table":
            assert _row_hashes(pd.read_parquet(out)) == reference, name
        # the parts finished before stay as they were (or the checkpoint is gone with a complete table)
        now = {p: _sha(parts / p) for p in finished_parts()}
        if parts.is_dir():
            for p, h in previous_parts.items():
                assert now.get(p) == h, f"after the kill at '{name}': part {p} lost or rewritten"
        previous_parts = now
    assert landed >= len(moments) - 2, dict(KILLS)

    done = subprocess.run(cmd, capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    got = _row_hashes(pd.read_parquet(out))
    assert max(got.values()) == 1, "a row appears twice"
    assert got == reference  # every row of the uninterrupted run, nothing else
    assert not parts.exists() and not _temporaries(tmp_path)


# --- train ---------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def table(tmp_path_factory):
    """A 48-row feature table: 4 severities x 2 runs x 6 windows, 6 features."""
    rng = np.random.default_rng(0)
    rows = []
    for ci, (cls, um) in enumerate((("none", 0.0), ("mild", 20.0), ("moderate", 50.0), ("severe", 75.0))):
        for k in range(2):
            for w in range(6):
                f = rng.normal(0.0, 1.0, 6)
                f[:3] += 2.0 * ci
                rows.append({"file": f"/rec/{cls}-{k}.mcap", "window": w, "t_start_s": 0.25 * w,
                             "scenario_hash": f"{cls}-{k}", "eccentricity_um": um,
                             **{f"ring2.ax.f{i:03d}": f[i] for i in range(6)}})
    path = tmp_path_factory.mktemp("table") / "t.parquet"
    pd.DataFrame(rows).to_parquet(path)
    return path


def test_train_killed_at_six_moments_keeps_a_whole_model(tmp_path, table):
    from planetvib.detect import TrainedModel
    model, card = tmp_path / "m.skops", tmp_path / "m.card.json"
    cmd = CLI + ["train", str(table), "--group", "file", "--model", "logreg", "--quiet", "-o", str(model)]
    model.write_bytes(b"previous model")
    card.write_bytes(b"previous card")
    rng = np.random.default_rng(18)
    moments = [
        ("starting up", lambda: _after_s(0.4)),
        ("the model file being written", lambda: _new(tmp_path, ".m.skops.tmp-*")),
        ("the card being written", lambda: _new(tmp_path, ".m.card.json.tmp-*")),
        *[(f"{s:.2f} s after the start", lambda s=s: _after_s(float(s))) for s in rng.uniform(1.0, 3.5, 3)],
    ]
    landed = 0
    pair = (_sha(model), _sha(card))
    for name, moment in moments:
        landed += _kill_at("train", cmd, moment())
        now = (_sha(model), _sha(card))
        if now != pair:
            # replaced: by a complete model with its matching card.  A retrain may write a model
            # byte-identical to the last (training is deterministic, and the zip's times have a
            # 2 s resolution) beside a new card (its own time): the pair must match, not both change
            assert json.loads(card.read_text())["model_sha256"] == now[0], \
                f"after the kill at '{name}': the card does not describe the model beside it"
            assert TrainedModel.from_file(model).classes == ["none", "mild", "moderate", "severe"], name
        elif model.read_bytes() != b"previous model":
            TrainedModel.from_file(model)
        pair = now
    assert landed >= len(moments) - 2, dict(KILLS)

    done = subprocess.run(cmd, capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    back = TrainedModel.from_file(model)
    assert back.classes == ["none", "mild", "moderate", "severe"]
    assert json.loads(card.read_text())["model_sha256"] == _sha(model)
    assert not _temporaries(tmp_path)


def test_zz_kill_counts():
    """Print the kill moments per command (pytest -s shows it)."""
    print("\nkill -9 moments per command (landed / missed):")
    for command in ("generate", "features", "train"):
        print(f"  {command:10s} {KILLS[command, 'landed']:3d} / {KILLS[command, 'missed']}")
    if not KILLS:
        pytest.skip("run with the tests above (this test alone killed nothing)")
    assert sum(KILLS[c, "landed"] for c in ("generate", "features", "train")) >= 1
