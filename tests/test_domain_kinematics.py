"""Issue 18, "Verdicts that refuse a wrong input": the domain check tests the kinematics (the mesh line
and the measured speed where the model's kinematics put them), counts a family with most of its features
outside whatever the other families do, and refuses a file whose windows fall out in the families the
model leans on most (detect/_domain.py).

The recordings are short simulated paper-preset runs (0.5 s, ring2.tan0) written to CSV as a user's file
would be, and read back at their true sample rate or at 0.8 times it (data/_foreign.py's reader, with
the kinematics of the preset at the stated speed, as ``planetvib score --preset --speed`` gives them).
"""
from __future__ import annotations

import json
import re
import warnings
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from planetvib.cli._flags import cli_text
from planetvib.data import Recording, read_recording
from planetvib.detect import TrainedModel, train
from planetvib.detect._domain import (DomainRules, MESH_MATCH_FRAC, feature_family, model_importance)
from planetvib.detect._candidates import make_classifier
from planetvib.features import Kinematics, extract_features

pytestmark = pytest.mark.filterwarnings("ignore:n_splits=5 reduced", "ignore:feature columns left out")

CH = "ring2.tan0"
FS = 25600.0
SPEED = 121.0
EXTRACT = {"channels": [CH], "window_revs": 2}


def _simulate(ecc: float, seed: int):
    from planetvib.sim import Scenario, load_preset, simulate
    sc = Scenario(eccentricity_um=ecc, duration_s=0.5, transient_s=0.1, seed=seed, snr_db=40.0,
                  accelerometers_deg=(0.0,))
    return simulate(sc, system=load_preset("paper_compound"))


def _recording(sim, name: str) -> Recording:
    return Recording(path=Path(name), sample_rate=sim.sample_rate, channels=list(sim.channels), units=list(sim.units),
                     samples=sim.samples, tacho=sim.tacho, tacho_rate=sim.sample_rate, labels=dict(sim.labels),
                     scenario=None, truncated=False, start_ns=0)


@pytest.fixture(scope="module")
def sim_model():
    """A random forest on ring2.tan0 of 0 and 40 µm runs (three seeds each) at 121 rad/s."""
    rows = []
    for ecc in (0.0, 40.0):
        for seed in range(3):
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                f = extract_features(_recording(_simulate(ecc, seed), f"sim_{ecc:g}_{seed}.mcap"), **EXTRACT)
            f["scenario_hash"] = f"{ecc:g}-{seed}"
            rows.append(f)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        tm = train(pd.concat(rows, ignore_index=True), model="rf", sensors="accel")
    return tm


@pytest.fixture(scope="module")
def held_out(tmp_path_factory):
    """A healthy run of another seed: its feature rows (labels as a simulated recording has them) and two
    CSV files of it, with and without the tachometer column."""
    sim = _simulate(0.0, 7)
    d = tmp_path_factory.mktemp("csv")
    x = np.asarray(sim.samples)
    table = pd.DataFrame({CH: x[:, list(sim.channels).index(CH)]})
    table.to_csv(d / "no_tacho.csv", index=False)
    table.assign(tacho=np.asarray(sim.tacho)).to_csv(d / "tacho.csv", index=False)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        rows = extract_features(_recording(sim, "held_out.mcap"), **EXTRACT)
    return {"rows": rows, "no_tacho": d / "no_tacho.csv", "tacho": d / "tacho.csv"}


def _score(tm, path: Path, rate_factor: float, *, tacho: bool, signals: bool = True) -> dict:
    """Read a CSV as ``planetvib score FILE --sample-rate R --channel ... --preset paper_compound --speed 121``
    reads it, and score it (with the reading options, so that the mesh line is checked, when ``signals``)."""
    ro = {"sample_rate": FS * rate_factor, "channels": {CH: CH, **({"tacho": "tacho"} if tacho else {})},
          "speed_rad_s": SPEED}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        df = extract_features(read_recording(path, **ro), window_revs=EXTRACT["window_revs"],
                              kinematics=Kinematics.from_preset("paper_compound", speed_rad_s=SPEED))
    (res,) = tm.score_table(df, read_options=ro if signals else None)
    json.dumps(res, allow_nan=False)
    return res


# ------------------------------------------------------------- kinematics
def test_a_recording_read_at_0_8_times_its_rate_is_out_of_domain_and_told_where_its_mesh_line_is(sim_model,
                                                                                                    held_out):
    r = _score(sim_model, held_out["no_tacho"], 0.8, tacho=False)
    assert r["in_domain"] is False and r["reliable"] is False
    mesh = r["domain"]["kinematics"]["mesh_line"]
    assert mesh["ok"] is False and mesh["scale"] == pytest.approx(0.8, abs=0.01)
    reason = r["domain_reason"]
    # the kinematic reason comes first: expected and found in Hz, the speed in rad/s, the rate to check
    assert reason.startswith("the mesh line is not where the model's kinematics put it: expected at 898.7 Hz "
                             "(46.67 mesh periods per input revolution at 121 rad/s, the stated speed), found at 7")
    found = float(re.search(r"found at ([\d.]+) Hz", reason).group(1))
    assert found == pytest.approx(0.8 * 898.7, rel=0.01)
    # the library names the reading options by their API fields; score prints them as its flags
    true_rate = float(re.search(r"sample rate would be ([\d.]+) Hz, not the 20480 Hz it was read with "
                                r"\(check sample_rate\)", reason).group(1))
    assert true_rate == pytest.approx(FS, rel=0.01)
    assert re.search(r"or a speed of 9[67](\.\d)? rad/s would put it there \(check speed_rad_s\)", reason)
    assert "--" not in reason
    printed = cli_text(reason, "score")
    assert "20480 Hz it was read with (check --sample-rate)" in printed
    assert re.search(r"would put it there \(check --speed\)", printed)


def test_a_tachometer_read_at_0_8_times_its_rate_disagrees_with_the_stated_speed(sim_model, held_out):
    r = _score(sim_model, held_out["tacho"], 0.8, tacho=True, signals=False)
    assert r["in_domain"] is False
    agree = r["domain"]["kinematics"]["speed_agreement"]
    assert agree["ok"] is False and agree["ratio"] == pytest.approx(0.8, abs=1e-3)
    assert ("the measured speed 96.8 rad/s (tachometer or input encoder) is 0.800 times the stated 121 rad/s"
            in r["domain_reason"])
    assert "a sample rate given as 0.800 times the true one" in r["domain_reason"]
    assert "(check sample_rate)" in r["domain_reason"] and "(check speed_rad_s)" in r["domain_reason"]
    assert "(check --sample-rate)" in cli_text(r["domain_reason"], "score")


@pytest.mark.parametrize("tacho", [False, True])
def test_the_same_recording_at_its_true_rate_stays_in_domain(sim_model, held_out, tacho):
    r = _score(sim_model, held_out["tacho" if tacho else "no_tacho"], 1.0, tacho=tacho)
    assert r["in_domain"] is True and r["domain_reason"] is None, r["domain_reason"]
    assert r["class"] == "none"
    kin = r["domain"]["kinematics"]
    assert kin["mesh_line"]["ok"] is True
    assert kin["mesh_line"]["match_ratio"] >= MESH_MATCH_FRAC
    assert kin["mesh_line"]["expected_mesh_hz"] == pytest.approx(898.7, abs=0.1)
    assert kin["mesh_line"]["check"].startswith("mesh line where the model's kinematics put it: expected at 898.7 Hz")
    assert kin["speed_agreement"]["ok"] is (True if tacho else None)
    # without the signals the mesh line is not checked, and the verdict's notes say so
    r = _score(sim_model, held_out["tacho" if tacho else "no_tacho"], 1.0, tacho=tacho, signals=False)
    assert r["in_domain"] is True
    assert any(n.startswith("mesh line not checked: score_table was given the features only") for n in
               r["domain"]["notes"])


def test_kinematic_labels_of_another_gear_set_are_refused(sim_model, held_out):
    rows = held_out["rows"]
    assert sim_model.score_table(rows)[0]["in_domain"] is True
    other = rows.assign(mesh_hz=rows["mesh_hz"] * 1.05)
    r = sim_model.score_table(other)[0]
    assert r["in_domain"] is False and r["domain"]["kinematics"]["labels"]["ok"] is False
    assert re.match(r"the recording's labels put the mesh at 49(\.0\d*)? periods per input revolution .*, the model's "
                    r"kinematics at 46\.67: another gear set", r["domain_reason"])


def test_the_card_records_the_kinematics_and_states_the_rules(sim_model):
    kin = sim_model.card["domain"]["kinematics"]
    (kset,) = kin["sets"]
    assert kset["mesh_per_input_rev"] == pytest.approx(898.6949 / (SPEED / (2 * np.pi)), rel=1e-5)
    assert kset["mesh_order"] == pytest.approx(105.0, rel=1e-4)
    assert kset["planet_orders"] == pytest.approx([3.888889, 4.2], rel=1e-5)
    assert kin["line_weights"]["mesh1"] > 0
    assert set(kin["rules"]) == {"speed_agreement", "labels", "mesh_line"}
    assert "2%" in kin["rules"]["speed_agreement"] and "50%" in kin["rules"]["mesh_line"]
    json.dumps(sim_model.card, allow_nan=False)


def test_an_older_model_file_is_scored_without_the_kinematic_check_and_says_so(sim_model, held_out, tmp_path):
    old_domain = {k: v for k, v in sim_model.domain.items()
                  if k not in ("kinematics", "importance", "importance_method")}
    old = TrainedModel(classifier=sim_model.classifier, regressor=sim_model.regressor, domain=old_domain,
                       feature_names=sim_model.feature_names, classes=sim_model.classes, card=dict(sim_model.card))
    old.save(tmp_path / "old.skops")
    old = TrainedModel.from_file(tmp_path / "old.skops")
    r = _score(old, held_out["no_tacho"], 1.0, tacho=False)
    assert r["in_domain"] is True
    assert ("kinematics not checked: the model file records no kinematics (written before planetvib recorded "
            "them)") in r["domain"]["notes"]
    assert "mesh_line" not in r["domain"]["kinematics"]
    # the family rule needs nothing stored; the random forest's own importances stand in for the stored ones
    assert old.rules.method.startswith("mean decrease in impurity")


# --------------------------------------------------------------- families
TIME = ("mean", "rms", "std", "peak", "p2p", "skewness", "kurtosis", "crest", "shape", "impulse", "clearance")


def _wide_table(seed: int, *, n_other=289, runs=3, windows=6, prefix="run") -> pd.DataFrame:
    """300 features: the 11 time-domain statistics of ring2.tan0 and ``n_other`` others of ring2.ax, the first
    three of which separate the two classes."""
    rng = np.random.default_rng(seed)

    def features(ci):
        time_domain = {f"{CH}.{t}": v for t, v in zip(TIME, rng.normal(10.0, 1.0, len(TIME)))}
        other = rng.normal(0.0, 1.0, n_other)
        other[:3] += 3.0 * ci
        return {**time_domain, **{f"ring2.ax.f{i:03d}": v for i, v in enumerate(other)}}
    return _two_class_table(features, runs=runs, windows=windows, prefix=prefix)


def _two_class_table(features, *, runs, windows, prefix) -> pd.DataFrame:
    """``runs`` runs of ``windows`` windows per class (none, severe); ``features(class index)`` a window's columns."""
    rows = []
    for ci, cls in enumerate(("none", "severe")):
        for k in range(runs):
            for w in range(windows):
                rows.append({"file": f"/rec/{prefix}-{cls}-{k}.mcap", "window": w,
                             "scenario_hash": f"{prefix}{cls}{k}", "severity": cls, **features(ci)})
    return pd.DataFrame(rows)


def test_five_time_domain_features_out_of_300_put_a_file_out_of_domain(tmp_path):
    tm = train(_wide_table(0), model="logreg", target="severity")
    assert len(tm.feature_names) == 300
    new = _wide_table(1, runs=1, windows=7, prefix="new")
    one = new[new["file"] == new["file"].iloc[0]].copy()
    assert tm.score_table(one)[0]["in_domain"] is True
    # the case: rms, std, peak, p2p and kurtosis far outside in every window
    bad = one.copy()
    for t in ("rms", "std", "peak", "p2p", "kurtosis"):
        bad[f"{CH}.{t}"] = bad[f"{CH}.{t}"] * 100.0
    # five more features outside in every window, and still fewer than 10 % of the 300
    assert ((tm.predict(bad)["features_outside"] - tm.predict(one)["features_outside"]) == 5).all()
    r = tm.score_table(bad)[0]
    rules = r["domain"]["rules"]
    assert rules["features"]["windows"] == 0          # 5 of 300: the 10 % rule alone let it through
    assert rules["families"]["windows"] == 7 and r["in_domain"] is False
    fam = rules["families"]["outside"][0]
    assert fam["family"] == f"{CH} time (amplitude)" and fam["features_outside"] == 4 and fam["n_features"] == 5
    assert fam["features"] == ["rms", "std", "peak", "p2p"] and fam["where"] == "above"
    assert ("in 7 of 7 windows most features of a family lie outside their training range: ring2.tan0 time "
            "(amplitude) in 7 windows (4 of its 5 features outside, above: rms, std, peak, p2p)") in r["domain_reason"]
    # one amplitude statistic alone is not most of its family
    single = one.assign(**{f"{CH}.rms": one[f"{CH}.rms"] * 100.0})
    assert tm.score_table(single)[0]["domain"]["rules"]["families"]["windows"] == 0


def test_feature_families_follow_features_md_split_by_unit_kind():
    names = [f"{CH}.{t}" for t in TIME] + [f"{CH}.band_0_250hz", f"{CH}.centroid_hz", f"{CH}.sk_mean",
                                            f"{CH}.env.peak_hz", f"{CH}.mesh1.sb+1p2-1c", f"{CH}.mesh1.ser",
                                            f"{CH}.fm4", "input.speed_rad_s"]
    fams = [feature_family(n) for n in names]
    assert fams[:5] == [f"{CH} time (amplitude)"] * 5 and fams[5:11] == [f"{CH} time (shape)"] * 6
    assert fams[11:] == [f"{CH} bands (amplitude)", f"{CH} spectral (frequency)", f"{CH} spectral (shape)",
                         f"{CH} envelope (frequency)", f"{CH} mesh (amplitude)", f"{CH} mesh (shape)",
                         f"{CH} tsa (shape)", None]
    rules = DomainRules(names)
    assert dict(zip(rules.families, rules.size))[f"{CH} time (amplitude)"] == 5


# ------------------------------------------------------- what the model leans on
def _leaning_table(seed: int, *, runs=3, windows=6, prefix="run") -> pd.DataFrame:
    """a1: 40 mesh lines of which the first three separate the classes; a2: 60 noise features."""
    rng = np.random.default_rng(seed)
    sidebands = [f"mesh{h}.sb{k:+d}{kind}" for kind in ("c", "p") for h in (1, 2, 3) for k in (-3, -2, -1, 1, 2, 3)]
    lines = ["mesh1", "mesh1.sb-1c", "mesh1.sb+1c"]
    lines += [n for n in ["mesh2", "mesh3", "mesh1.sb+1p-1c"] + sidebands if n not in lines]
    assert len(lines) == 40

    def features(ci):
        v = rng.normal(5.0, 0.3, len(lines))
        v[:3] += 4.0 * ci
        return {**{f"a1.{n}": x for n, x in zip(lines, v)},
                **{f"a2.f{i:03d}": x for i, x in enumerate(rng.normal(0.0, 1.0, 60))}}
    return _two_class_table(features, runs=runs, windows=windows, prefix=prefix)


def test_a_file_out_in_the_family_the_model_leans_on_is_out_of_domain_and_the_reason_names_it():
    tm = train(_leaning_table(0), model="rf", target="severity")
    assert tm.card["domain"]["leaning"]["leaned_on"][0] == "a1 mesh (amplitude)"
    assert tm.card["domain"]["leaning"]["importance_method"].startswith("mean decrease in impurity of the "
                                                                        "RandomForestClassifier")
    new = _leaning_table(3, runs=1, windows=6, prefix="new")
    one = new[new["file"] == new["file"].iloc[0]].copy()
    assert tm.score_table(one)[0]["in_domain"] is True
    bad = one.assign(**{f"a1.{n}": one[f"a1.{n}"] + 50.0 for n in ("mesh1", "mesh1.sb-1c", "mesh1.sb+1c")})
    r = tm.score_table(bad)[0]
    rules = r["domain"]["rules"]
    # 3 of 40 mesh lines, 3 of 100 features: neither the family rule nor the 10 % rule sees it
    assert rules["families"]["windows"] == 0 and rules["features"]["windows"] == 0
    assert rules["leaning"]["windows"] == 6 and r["in_domain"] is False
    assert re.search(r"in 6 of 6 windows the features outside hold most of the importance of a family the model "
                     r"leans on most: a1 mesh \(amplitude\) \(\d+% of the model's importance, 6 windows\) "
                     r"\(importance: mean decrease in impurity", r["domain_reason"])


@pytest.mark.filterwarnings("ignore:Bins whose width are too small")     # 255 quantile bins of 120 rows
def test_a_model_without_importances_of_its_own_gets_a_family_permutation_importance():
    df = _leaning_table(0, runs=6, windows=10)       # 120 rows: the boosting's leaves hold at least 20
    names = [c for c in df.columns if c.startswith(("a1.", "a2."))]
    X, y = df[names].to_numpy(), (df["severity"] == "severe").to_numpy().astype(int)
    hgb = make_classifier("hgb").fit(X, y)
    w, method = model_importance(hgb, X, y, names)
    assert method.startswith("permutation importance: the rise of the log loss")
    rules = DomainRules(names, w, method)
    assert [rules.families[g] for g in rules.lean] == ["a1 mesh (amplitude)"]
    # a model file from before the stored importances: none, and why
    assert model_importance(hgb, feature_names=names) == (None, "none: the model has no importances of its own, "
                                                          "and its file was written before planetvib stored a "
                                                          "permutation importance")


@pytest.fixture(scope="module")
def ring_run_250():
    """A healthy paper-preset run at 250 rad/s on the default channels (ring 2's alpha_z, ax, ay: where the
    second mesh harmonic, near a ring resonance, outgrows the first), with the kinematics and line
    weights that a model trained on its own rows records."""
    from planetvib.detect._domain import kinematics_domain
    from planetvib.sim import Scenario, simulate
    sim = simulate(Scenario(speed_rad_s=250.0, duration_s=1.0, transient_s=0.1, seed=3, snr_db=20.0))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        rows = extract_features(_recording(sim, "ring_250.mcap"))
    chans = ["ring2.alpha_z", "ring2.ax", "ring2.ay"]
    names = [c for c in rows.columns if c.startswith(tuple(ch + "." for ch in chans))]
    kin = kinematics_domain(rows, X=rows[names].to_numpy(float), feature_names=names)
    x = np.asarray(sim.samples)[:, [list(sim.channels).index(c) for c in chans]]
    return kin, x, sim.sample_rate


@pytest.mark.parametrize("factor", [1.0, 0.9, 1.25])
def test_the_mesh_line_of_a_ring_run_at_250_rad_s_is_found_where_it_is_whatever_its_second_harmonic(ring_run_250,
                                                                                                     factor):
    """The demo's own fresh recording at 250 rad/s was once called out of domain at its true rate: the
    first harmonic alone was matched, and a pattern scaled by 1.95 fitted the stronger second harmonic."""
    from planetvib.detect._domain import mesh_line_check
    kin, x, fs = ring_run_250
    d = mesh_line_check(kin["sets"][0], x, fs * factor, 250.0, weights=kin["line_weights"])
    assert d["checked"] is True
    assert d["in_place"] is (factor == 1.0), d
    if factor != 1.0:
        assert d["scale"] == pytest.approx(factor, rel=0.02)
        assert d["match_ratio"] < MESH_MATCH_FRAC


def test_white_noise_shows_no_mesh_pattern_and_the_rule_is_not_checked(ring_run_250):
    from planetvib.detect._domain import MESH_MIN_PROMINENCE, mesh_line_check
    kin, x, fs = ring_run_250
    noise = np.random.default_rng(0).standard_normal(x.shape)
    d = mesh_line_check(kin["sets"][0], noise, fs, 250.0, weights=kin["line_weights"])
    assert d["checked"] is False and d["prominence"] < MESH_MIN_PROMINENCE
    assert d["why"].startswith("no mesh pattern stands out of the spectrum")
