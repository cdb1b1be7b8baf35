"""Dataset generation: resumable, parallel, never loses or rewrites a run."""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from planetvib.data._dataset import (DatasetSpec, dataset_summary, generate_dataset, parse_levels, plan_runs,
                                     read_manifest)
from planetvib.data._recording import read_recording
from planetvib.errors import ConfigError

TINY = dict(eccentricities_um=(0.0, 40.0), speeds_rad_s=(121.0,), seeds=2, snr_db=(20.0,), duration_s=0.03,
            transient_s=0.01)


def test_parse_levels():
    assert parse_levels("0:80:10", "x") == [0, 10, 20, 30, 40, 50, 60, 70, 80]
    assert parse_levels("121,378", "x") == [121.0, 378.0]
    with pytest.raises(ConfigError, match="^eccentricities_um: "):
        parse_levels("0:80", "eccentricities_um")
    with pytest.raises(ConfigError, match="step > 0"):
        parse_levels("0:80:-1", "eccentricities_um")


def test_spec_round_trip_and_validation():
    spec = DatasetSpec(**TINY)
    assert DatasetSpec.from_json(spec.to_json()) == spec
    with pytest.raises(ConfigError, match="^seeds: got 0"):
        DatasetSpec(seeds=0)
    with pytest.raises(ConfigError, match=r"^speeds_rad_s: got \[0.0\]"):
        DatasetSpec(speeds_rad_s=(0.0,))


@pytest.mark.parametrize("changes, field", [
    (dict(eccentricities_um=(-1.0,)), "eccentricities_um"), (dict(snr_db=(float("nan"),)), "snr_db"),
    (dict(snr_db=(float("-inf"),)), "snr_db"), (dict(snr_db=(None,)), "snr_db"),
    (dict(duration_s=0.0), "duration_s"), (dict(transient_s=-1.0), "transient_s"),
    (dict(sample_rate_hz=10.0), "sample_rate_hz"), (dict(load_nm=-1.0), "load_nm"), (dict(base_seed=-1), "base_seed"),
    (dict(preset=""), "preset"), (dict(encoders="input"), "encoders"), (dict(encoders=("input", "input")), "encoders"),
    (dict(encoders=("none",)), "encoders"), (dict(encoder_lines=0), "encoder_lines"),
    (dict(encoder_lines=2.5), "encoder_lines"), (dict(encoder_clock_hz=0.0), "encoder_clock_hz"),
    (dict(speed_range_rad_s=(400.0, 100.0)), "speed_range_rad_s"), (dict(speed_range_rad_s=(-1.0, 1.0)),
                                                                   "speed_range_rad_s"),
    (dict(speeds_rad_s=(121.0,), speed_range_rad_s=(100.0, 400.0)), "speeds_rad_s"),
])
def test_spec_errors_name_the_api_field(changes, field):
    """The library names its fields, never the command line's flags (issue 17)."""
    with pytest.raises(ConfigError, match=f"^{field}: got ") as info:
        DatasetSpec(**changes)
    assert "--" not in str(info.value)


def test_spec_encoders_reach_every_run_and_a_version_1_spec_has_none():
    import json
    spec = DatasetSpec(**TINY, encoders=("ring1", "carrier"), encoder_lines=512, encoder_clock_hz=1e6)
    assert DatasetSpec.from_json(spec.to_json()) == spec
    for r in plan_runs(spec):
        sc = json.loads(r.scenario_json)
        assert (sc["encoders"], sc["encoder_lines"], sc["encoder_clock_hz"]) == (["ring1", "carrier"], 512, 1e6)
    assert DatasetSpec(**TINY).encoders == ("input", "output")
    # a dataset.json written before encoders: its runs recorded none, and keep their names
    old = json.loads(DatasetSpec(**TINY).to_json())
    for k in ("encoders", "encoder_lines", "encoder_clock_hz"):
        del old[k]
    old["spec_version"] = 1
    v1 = DatasetSpec.from_json(json.dumps(old))
    assert v1.encoders == ()
    runs = plan_runs(v1)
    assert all(json.loads(r.scenario_json)["scenario_version"] == 1 for r in runs)
    assert all("encoders" not in json.loads(r.scenario_json) for r in runs)


def test_spec_with_a_speed_list_writes_no_range():
    """dataset.json of a speed list is what it was before speed ranges; one without the field has none."""
    import json
    d = json.loads(DatasetSpec(**TINY).to_json())
    assert "speed_range_rad_s" not in d and d["spec_version"] == 2
    assert DatasetSpec.from_json(json.dumps(d)).speed_range_rad_s is None
    ranged = DatasetSpec(**{**TINY, "speeds_rad_s": (), "speed_range_rad_s": (100.0, 400.0)})
    assert DatasetSpec.from_json(ranged.to_json()) == ranged
    assert len(plan_runs(ranged)) == len(plan_runs(DatasetSpec(**TINY)))  # one speed per run, no speed axis


def test_spec_no_noise_is_null_in_json():
    import json
    spec = DatasetSpec(**{**TINY, "snr_db": (float("inf"), 20.0)})
    assert json.loads(spec.to_json())["snr_db"] == [None, 20.0]
    assert DatasetSpec.from_json(spec.to_json()) == spec
    labels = [r.labels["snr_nominal_db"] for r in plan_runs(spec)]
    assert None in labels and 20.0 in labels


def test_a_spec_whose_runs_cannot_be_made_leaves_no_folder(tmp_path):
    with pytest.raises(ConfigError, match="^preset: got 'nope'"):
        generate_dataset(tmp_path / "ds", DatasetSpec(**{**TINY, "preset": "nope"}), progress=False)
    assert not (tmp_path / "ds").exists()
    with pytest.raises(ConfigError, match="^folder: "):
        generate_dataset(tmp_path / "ds", None, progress=False)


def test_nuisance_draws_reproducible_and_varied():
    a = plan_runs(DatasetSpec(**TINY))
    b = plan_runs(DatasetSpec(**TINY))
    assert [r.run_id for r in a] == [r.run_id for r in b]
    import json
    scs = [json.loads(r.scenario_json) for r in a]
    loads = {round(s["load_nm"], 6) for s in scs}
    assert len(loads) == len(scs)  # every run its own load
    ecc40 = [s for s in scs if s["eccentricity_um"] == 40.0][0]
    assert all(34.0 <= e <= 46.0 for e in ecc40["planet_eccentricity_um"])  # +-15 %
    assert len(set(ecc40["planet_eccentricity_um"])) == 6
    # adding a level does not change the draws of the others
    more = plan_runs(DatasetSpec(**{**TINY, "eccentricities_um": (0.0, 20.0, 40.0)}))
    assert {r.run_id for r in a} <= {r.run_id for r in more}


def test_generate_then_resume_rewrites_nothing(tmp_path):
    folder = tmp_path / "ds"
    rep = generate_dataset(folder, DatasetSpec(**TINY), progress=False)
    assert rep.generated == 4 and not rep.failed
    mtimes = {p.name: p.stat().st_mtime_ns for p in (folder / "runs").glob("*.mcap")}
    rep2 = generate_dataset(folder, None, progress=False)
    assert rep2.already_done == 4 and rep2.generated == 0
    assert {p.name: p.stat().st_mtime_ns for p in (folder / "runs").glob("*.mcap")} == mtimes
    man = read_manifest(folder)
    assert list(man["status"]) == ["done"] * 4
    assert set(man["severity"]) == {"none", "moderate"}
    rec = read_recording(folder / man["file"].iloc[0])
    assert rec.labels["scenario_hash"] == man["run_id"].iloc[0]
    summary = dataset_summary(folder)
    assert summary["done"] == 4 and summary["missing_files"] == []


def test_a_different_spec_into_the_same_folder_is_refused(tmp_path):
    folder = tmp_path / "ds"
    generate_dataset(folder, DatasetSpec(**{**TINY, "seeds": 1, "eccentricities_um": (0.0,)}), progress=False)
    with pytest.raises(ConfigError, match="different spec"):
        generate_dataset(folder, DatasetSpec(**TINY), progress=False)


def test_damaged_run_is_regenerated_and_temporaries_cleaned(tmp_path):
    folder = tmp_path / "ds"
    spec = DatasetSpec(**{**TINY, "seeds": 1})
    generate_dataset(folder, spec, progress=False)
    runs = sorted((folder / "runs").glob("*.mcap"))
    runs[0].write_bytes(b"not an mcap at all")  # damaged under its final name
    (folder / "runs" / ".x.mcap.tmp-123").write_bytes(b"half")  # left by a kill
    keep = runs[1].stat().st_mtime_ns
    rep = generate_dataset(folder, None, progress=False)
    assert rep.generated == 1 and rep.already_done == 1
    assert read_recording(runs[0]).n_samples > 0
    assert runs[1].stat().st_mtime_ns == keep
    assert not list((folder / "runs").glob(".*tmp*"))


def test_kill_minus_nine_loses_no_finished_run(tmp_path):
    """kill -9 a `planetvib generate` at several moments; each rerun completes
    the set, every file valid, no finished file rewritten, no temporary left.
    At least one kill must land mid-way (some runs done, some not)."""
    mid_way = 0
    rng = np.random.default_rng(7)
    for k, after_runs in enumerate((1, 3, 6)):
        folder = tmp_path / f"ds{k}"
        cmd = [sys.executable, "-m", "planetvib.cli.main", "generate", "--eccentricities-um", "0,20,40",
               "--speeds", "121", "--seeds", "3", "--duration", "0.05", "--transient", "0.01", "--quiet"]
        proc = subprocess.Popen(cmd + ["-o", str(folder)], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        # kill at a random moment after the k-th finished run, however loaded the machine is
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and proc.poll() is None:
            if len(list((folder / "runs").glob("*.mcap"))) >= after_runs if (folder / "runs").exists() else False:
                break
            time.sleep(0.02)
        time.sleep(float(rng.uniform(0, 0.3)))
        proc.send_signal(signal.SIGKILL)
        proc.wait()
        runs = folder / "runs"
        before = {p.name: p.stat().st_mtime_ns for p in runs.glob("*.mcap")} if runs.exists() else {}
        for p in before:
            read_recording(runs / p)  # whatever sits under a final name is complete
        mid_way += 0 < len(before) < 9
        done = subprocess.run(cmd[:4] + ["--resume", str(folder), "--quiet"], capture_output=True, text=True)
        assert done.returncode == 0, done.stderr
        man = read_manifest(folder)
        assert len(man) == 9 and set(man["status"]) == {"done"}
        for p, t in before.items():
            assert (runs / p).stat().st_mtime_ns == t  # not rewritten
        for f in man["file"]:
            assert read_recording(folder / f).n_samples == int(0.05 * 25600)
        assert not list(runs.glob(".*tmp*"))
    assert mid_way >= 1


def test_process_pool_gives_the_same_files_as_serial(tmp_path):
    spec = DatasetSpec(**TINY)
    generate_dataset(tmp_path / "a", spec, progress=False, jobs=1)
    generate_dataset(tmp_path / "b", spec, progress=False, jobs=2)
    for p in sorted((tmp_path / "a" / "runs").glob("*.mcap")):
        np.testing.assert_array_equal(read_recording(p).samples, read_recording(tmp_path / "b" / "runs" / p.name).samples)


def test_dask_cluster_gives_the_same_files_as_the_process_pool(tmp_path):
    distributed = pytest.importorskip("distributed")
    spec = DatasetSpec(**{**TINY, "seeds": 1})
    generate_dataset(tmp_path / "pool", spec, progress=False, jobs=2)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cl:
        generate_dataset(tmp_path / "dask", spec, progress=False, scheduler=cl.scheduler_address)
    for p in sorted((tmp_path / "pool" / "runs").glob("*.mcap")):
        np.testing.assert_array_equal(read_recording(p).samples,
                                      read_recording(tmp_path / "dask" / "runs" / p.name).samples)


def test_unreachable_scheduler_is_a_clear_error(tmp_path):
    pytest.importorskip("distributed")
    with pytest.raises(ConfigError, match="^scheduler: "):
        generate_dataset(tmp_path / "x", DatasetSpec(**{**TINY, "seeds": 1}), progress=False,
                         scheduler="tcp://127.0.0.1:9")


def test_inspect_and_resume_read_the_same_truth_after_a_stopped_generate(tmp_path, capsys):
    # a generate killed between two manifest writes leaves finished runs "pending" in the manifest:
    # inspect once said "11 done, 9 pending" while --resume found 14 done; both trust the recordings now
    from planetvib.cli.main import main
    from planetvib.data._dataset import write_manifest
    folder = tmp_path / "ds"
    generate_dataset(folder, DatasetSpec(**TINY), progress=False)
    man = read_manifest(folder)
    man.loc[man.index[:3], "status"] = "pending"         # as the last manifest write before the kill saw them
    (folder / "runs" / f"{man['run_id'].iloc[2]}.mcap").unlink()   # one of them never finished
    write_manifest(folder, man.to_dict("records"))
    summary = dataset_summary(folder)
    assert (summary["done"], summary["pending"], summary["done_not_in_manifest"]) == (3, 1, 2)
    assert main(["inspect", str(folder)]) == 0
    out = capsys.readouterr().out
    assert "4 runs, 3 done, 1 pending" in out and "2 of the done runs are recorded on disk" in out
    rep = generate_dataset(folder, None, progress=False)
    assert rep.already_done == summary["done"] and rep.generated == 1
