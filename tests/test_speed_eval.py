"""Tests of the evaluation over speed and of the model's trained speeds
(issue 15, items 3 and 4): ``evaluate(held_out_speeds=, leave_speed_out=)``,
its ``speed`` report, report.md tables and ``speed.png``; the card's
``trained_speed_range_rad_s`` and the out-of-domain verdict of a recording
at another speed; the command line's flags.

The feature tables are built here (no simulation): one run per severity
class at each speed of 100-400 rad/s, a few windows each.  The accelerometer
column carries part of the class signal (moderate-or-severe against the
rest), the encoder column another part (mild-or-severe), so that only both
sets together tell every class apart, as in ``test_sensor_sets.py``.
"""
from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from planetvib.cli.main import main
from planetvib.detect import TrainedModel, evaluate, plot_speed, report_markdown, train, write_report
from planetvib.detect._speed import plan_speed, run_speeds, speed_bins
from planetvib.detect._table import MEASURED_SPEED, prepare
from planetvib.errors import ConfigError

# few runs per class: the splitter's reduction warning is expected
pytestmark = pytest.mark.filterwarnings("ignore:n_splits=5 reduced")

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
LEVELS = {"none": 0.0, "mild": 20.0, "moderate": 50.0, "severe": 75.0}
SPEEDS = tuple(np.arange(100.0, 401.0, 25.0))          # 13 speeds, 100-400 rad/s
ACCEL = ["ring2.ax.rms", "ring2.ay.env.mean"]
ENCODERS = ["te.ring1-sun.p", "enc.sun.ias.rms"]
BAND = (180.0, 300.0)


def make_speed_table(*, speeds=SPEEDS, windows=3, sep=4.0, seed=0, jitter=0.0, accel=ACCEL,
                     encoders=ENCODERS) -> pd.DataFrame:
    """One run per class at each speed; ``windows`` windows each.

    Class index c (none 0 .. severe 3): ``accel[0]`` is ``sep * (c >= 2)``,
    ``encoders[0]`` is ``sep * (c odd)``, plus unit normal noise; the other
    columns are noise plus a speed trend.  Each window's ``speed_rad_s`` is
    the run's speed times ``1 + jitter * N(0, 1)``.  Dataset seeds 1 and 2
    alternate between speeds.
    """
    rng = np.random.default_rng(seed)
    rows = []
    r = 0
    for i, v in enumerate(speeds):
        for c, cls in enumerate(LEVELS):
            r += 1
            h = f"s{seed}-run{r:03d}"
            for w in range(windows):
                n = rng.normal(0.0, 1.0, 4)
                row = {"file": f"/data/{h}.mcap", "window": w, "t_start_s": 0.5 * w,
                       "eccentricity_um": LEVELS[cls], "scenario_hash": h, "dataset_seed": 1 + i % 2,
                       "speed_rad_s": v * (1.0 + jitter * rng.normal())}
                signal = [sep * (c >= 2) + n[0], n[1] + v / 100.0, sep * (c % 2) + n[2], n[3] + v / 200.0]
                row.update(dict(zip(list(accel) + list(encoders), signal)))
                rows.append(row)
    return pd.DataFrame(rows)


def strict_json(text):
    def bad(token):
        raise ValueError(f"not JSON: {token}")
    return json.loads(text, parse_constant=bad)


def runs_at(table: pd.DataFrame, lo: float, hi: float) -> set:
    med = table.groupby("scenario_hash")["speed_rad_s"].median()
    return set(med[(med >= lo) & (med <= hi)].index)


@pytest.fixture(scope="module")
def table():
    return make_speed_table()


@pytest.fixture(scope="module")
def report(table):
    return evaluate(table, model="logreg", held_out_speeds=BAND, leave_speed_out=True)


# ----------------------------------------------------------------- run speeds
def test_a_runs_speed_is_the_median_of_its_rows_else_the_nominal_speed():
    df = make_speed_table(speeds=(100.0, 200.0), windows=3, jitter=0.0)
    df.loc[0, "speed_rad_s"] = 130.0            # one window of the first run off: the median keeps 100
    df["speed_nominal_rad_s"] = 999.0
    first = df["scenario_hash"] == df["scenario_hash"].iloc[4]
    df.loc[first, "speed_rad_s"] = np.nan       # a run without a measured speed: its nominal one
    p = prepare(df, target="severity", group=None, bins=None)
    rs = run_speeds(p)
    speed = dict(zip(p.group_names, rs.speed))
    assert speed[df["scenario_hash"].iloc[0]] == 100.0
    assert speed[df["scenario_hash"].iloc[4]] == 999.0
    assert rs.counts == {"speed_rad_s": 7, "speed_nominal_rad_s": 1}
    assert rs.source == ("the median of speed_rad_s over each run's rows (1 runs without it: of "
                         "speed_nominal_rad_s)")
    # every row carries its run's speed
    assert all(len(set(rs.row[p.groups == g])) == 1 for g in range(p.n_groups))
    assert run_speeds(prepare(df.drop(columns=["speed_rad_s", "speed_nominal_rad_s"]), target="severity",
                              group=None, bins=None)) is None


def test_the_speed_measured_over_the_windows_comes_first():
    """input.speed_rad_s (the feature stage's measured speed) before the run's speed label."""
    from planetvib.features._extract import SPEED_FEATURE
    assert MEASURED_SPEED == SPEED_FEATURE == "input.speed_rad_s"
    df = make_speed_table(speeds=(100.0, 200.0), windows=3)
    df[MEASURED_SPEED] = df["speed_rad_s"] * 1.01
    df.loc[df["scenario_hash"] == df["scenario_hash"].iloc[0], MEASURED_SPEED] = np.nan
    p = prepare(df, target="severity", group=None, bins=None)
    rs = run_speeds(p)
    assert rs.counts == {MEASURED_SPEED: 7, "speed_rad_s": 1}
    assert sorted(set(np.round(rs.speed, 6))) == [100.0, 101.0, 202.0]
    assert rs.source.startswith("the median of input.speed_rad_s over each run's rows (1 runs without it")
    tm = train(df, model="logreg", sensors="encoders")
    assert tm.card["trained_speed_range_rad_s"] == pytest.approx([100.0, 202.0])
    probe = df[df["speed_rad_s"] == 200.0].assign(file="probe", speed_rad_s=200.0)
    probe[MEASURED_SPEED] = 450.0                 # measured: the file's speed, whatever its label
    r = tm.score_table(probe)[0]
    assert r["speed_rad_s"] == 450.0 and r["domain"]["speed"]["speed_column"] == MEASURED_SPEED
    assert r["domain_reason"].startswith("speed 450 rad/s lies outside the trained range 100-202 rad/s")
    # a file whose windows have no measured speed falls back to its label (the model keeps the column:
    # the measured speed is a shared feature of every sensor set)
    r = tm.score_table(probe.assign(**{MEASURED_SPEED: np.nan}))[0]
    assert r["speed_rad_s"] == 200.0 and r["domain"]["speed"]["speed_column"] == "speed_rad_s"


def test_speed_bins_equal_width_or_one_per_distinct_speed():
    bins, idx, rule = speed_bins(np.array(SPEEDS), 6)
    assert [(b["lo_rad_s"], b["hi_rad_s"]) for b in bins] == [(100, 150), (150, 200), (200, 250), (250, 300),
                                                             (300, 350), (350, 400)]
    assert idx.tolist() == [0, 0, 1, 1, 2, 2, 3, 3, 4, 4, 5, 5, 5] and rule.startswith("6 equal-width bins")
    # a two-speed dataset with a small speed spread: two bins, whatever the number asked for
    s = np.array([118.9, 120.2, 121.0, 123.1, 371.0, 375.2, 378.0, 384.5])
    bins, idx, rule = speed_bins(s, 6)
    assert len(bins) == 2 and idx.tolist() == [0, 0, 0, 0, 1, 1, 1, 1] and "4 bins hold no run" in rule
    bins, idx, rule = speed_bins(np.array([121.0, 121.0, 378.0, np.nan]), 6)
    assert [b["centre_rad_s"] for b in bins] == [121.0, 378.0] and idx.tolist() == [0, 0, 1, -1]
    assert rule.startswith("one bin per distinct speed")


# --------------------------------------------------------------- held-out band
def test_the_held_out_band_never_puts_a_run_of_the_band_in_training(table, report):
    h = report["speed"]["held_out"]
    inside = runs_at(table, *BAND)
    assert set(h["test_runs"]) == inside
    assert not set(h["train_runs"]) & inside
    assert set(h["train_runs"]) | set(h["test_runs"]) == set(table["scenario_hash"])
    assert h["n_test_runs"] == len(inside) == 20 and h["n_train_runs"] == 32
    assert h["test_speeds_rad_s"] == [200.0, 225.0, 250.0, 275.0, 300.0]
    assert h["train_speeds_rad_s"] == [100.0, 125.0, 150.0, 175.0, 325.0, 350.0, 375.0, 400.0]
    assert h["n_test_rows"] == 3 * h["n_test_runs"] and h["n_files"] == h["n_test_runs"]
    # the split itself, by row
    p = prepare(table, target="severity", group=None, bins=None)
    tr, te = plan_speed(p, band=BAND, n_bins=None).band_split
    runs = table["scenario_hash"].to_numpy()
    assert not set(runs[tr]) & set(runs[te])
    assert set(runs[te]) == inside and len(tr) + len(te) == len(table)


def test_a_run_whose_windows_straddle_the_band_edge_stays_whole():
    """Window speeds spread +-2 %: runs at 175 and 300 rad/s have windows on both sides of 180:300."""
    df = make_speed_table(jitter=0.02, windows=5, seed=3)
    p = prepare(df, target="severity", group=None, bins=None)
    tr, te = plan_speed(p, band=BAND, n_bins=None).band_split
    runs = df["scenario_hash"].to_numpy()
    speeds = df["speed_rad_s"].to_numpy()
    assert ((speeds[tr] >= 180) & (speeds[tr] <= 300)).any()     # rows inside the band, of runs outside
    assert not set(runs[tr]) & set(runs[te])
    assert set(runs[te]) == runs_at(df, *BAND)


def test_held_out_figures_windows_files_and_sensor_sets(report):
    h = report["speed"]["held_out"]
    assert h["kind"] == "interpolation" and h["extrapolation"] is False
    assert h["band_rad_s"] == list(BAND)
    assert h["train_speed_range_rad_s"] == [100.0, 400.0] and h["test_speed_range_rad_s"] == [200.0, 300.0]
    assert list(h["sensor_sets"]) == ["accel", "encoders", "all"]
    s = h["sensor_sets"]
    # the construction: each set alone tells two pairs of classes apart, both together all four
    assert s["all"]["balanced_accuracy"] > 0.85 and s["all"]["file_balanced_accuracy"] > 0.9
    assert max(s["accel"]["balanced_accuracy"], s["encoders"]["balanced_accuracy"]) < \
        s["all"]["balanced_accuracy"] - 0.15
    # the main figures (every feature) are the "all" set's
    assert h["balanced_accuracy"] == s["all"]["balanced_accuracy"] and h["sensors"] == "all"
    cm, fcm = np.array(h["confusion_matrix"]), np.array(h["file_confusion_matrix"])
    assert cm.sum() == h["n_test_rows"] and fcm.sum() == h["n_test_runs"]
    assert set(h["per_class"]) == set(LEVELS) and sum(d["support"] for d in h["per_class"].values()) == cm.sum()
    assert 0.0 <= h["macro_f1"] <= 1.0 and 0.0 <= h["file_macro_f1"] <= 1.0
    # inside the band, by speed: every test run once
    assert sum(b["n_runs"] for b in h["by_speed"]) == h["n_test_runs"]
    assert [b["speed_rad_s"] for b in h["by_speed"]] == [200.0, 225.0, 250.0, 275.0, 300.0]
    assert all(len(s[n]["by_speed"]) == len(h["by_speed"]) for n in s)


def test_a_band_at_an_end_of_the_speeds_is_extrapolation(table):
    rep = evaluate(table, model="logreg", held_out_speeds=(320.0, 450.0), sensor_sets=())
    h = rep["speed"]["held_out"]
    assert h["kind"] == "extrapolation" and h["extrapolation"] is True
    assert h["train_speed_range_rad_s"] == [100.0, 300.0] and h["sensor_sets"] is None
    assert "(extrapolation)" in report_markdown(rep)


# ------------------------------------------------------------ leave speed out
def test_leave_speed_out_tests_every_run_exactly_once(table, report):
    bins = report["speed"]["leave_speed_out"]
    tested = [r for e in bins for r in e["test_runs"]]
    assert sorted(tested) == sorted(set(table["scenario_hash"])) and len(tested) == len(set(tested))
    assert [e["n_runs"] for e in bins] == [8, 8, 8, 8, 8, 12]
    for e in bins:
        assert runs_at(table, *e["run_speed_range_rad_s"]) == set(e["test_runs"])
        assert e["n_train_runs"] == 52 - e["n_runs"]
        assert e["lo_rad_s"] <= e["speed_rad_s"] <= e["hi_rad_s"]
    # by row: each bin's training rows share no run with its test rows, and every row is tested once
    p = prepare(table, target="severity", group=None, bins=None)
    plan = plan_speed(p, band=None, n_bins=6)
    runs = table["scenario_hash"].to_numpy()
    for tr, te in plan.folds:
        assert not set(runs[tr]) & set(runs[te]) and len(tr) + len(te) == len(table)
    assert sorted(np.concatenate([te for _, te in plan.folds]).tolist()) == list(range(len(table)))
    assert report["speed"]["speed_bins"]["n_bins"] == 6
    assert report["speed"]["speed_bins"]["edges_rad_s"] == [100, 150, 200, 250, 300, 350, 400]


def test_leave_speed_out_flags_extrapolation_at_the_ends(report):
    bins = report["speed"]["leave_speed_out"]
    assert [e["extrapolation"] for e in bins] == [True, False, False, False, False, True]
    assert bins[0]["train_speed_range_rad_s"] == [150.0, 400.0]
    assert bins[-1]["train_speed_range_rad_s"] == [100.0, 325.0]
    for e in bins:
        assert list(e["sensor_sets"]) == ["accel", "encoders", "all"]
        assert e["sensor_sets"]["all"]["balanced_accuracy"] == e["balanced_accuracy"]
        assert 0.0 <= e["file_balanced_accuracy"] <= 1.0 and e["n_files"] == e["n_runs"]


def test_leave_speed_out_with_a_number_of_bins_and_two_speeds(table):
    two = table[table["speed_rad_s"].isin([100.0, 400.0])]
    rep = evaluate(two, model="logreg", leave_speed_out=4, sensor_sets=())
    bins = rep["speed"]["leave_speed_out"]
    assert [e["speed_rad_s"] for e in bins] == [100.0, 400.0]
    assert all(e["extrapolation"] for e in bins)
    assert rep["speed"]["speed_bins"]["rule"].startswith("one bin per distinct speed (2")


# ----------------------------------------------------------- report and JSON
def test_the_speed_section_is_strict_json(report):
    sp = strict_json(json.dumps(report, allow_nan=False))["speed"]
    assert set(sp) == {"source", "n_runs", "n_runs_without_speed", "held_out", "leave_speed_out", "speed_bins"}
    assert sp["n_runs"] == 52 and sp["n_runs_without_speed"] == 0
    assert sp["source"] == "the median of speed_rad_s over each run's rows"
    h = sp["held_out"]
    for key in ("band_rad_s", "kind", "extrapolation", "train_speed_range_rad_s", "test_speed_range_rad_s",
                "train_speeds_rad_s", "test_speeds_rad_s", "n_train_runs", "n_test_runs", "train_runs", "test_runs",
                "balanced_accuracy", "macro_f1", "confusion_matrix", "per_class", "file_balanced_accuracy",
                "file_macro_f1", "n_files", "file_confusion_matrix", "by_speed", "sensor_sets"):
        assert key in h, key
    for key in ("bin", "lo_rad_s", "hi_rad_s", "centre_rad_s", "speed_rad_s", "n_runs", "test_runs",
                "extrapolation", "balanced_accuracy", "macro_f1", "file_balanced_accuracy", "n_files", "reason",
                "sensor_sets"):
        assert key in sp["leave_speed_out"][0], key
    # the existing figures are still there; cross_speed gives way over a range of speeds
    assert report["held_out_seeds"] is not None and report["sensor_sets"] is not None
    assert report["cross_speed"] is None
    assert any(n.startswith("cross_speed: none, the table has 13 speeds") for n in report["notes"])
    assert any(n.startswith("speed: the same model configuration") for n in report["notes"])


def test_no_speed_figures_unless_asked(table):
    rep = evaluate(table[table["speed_rad_s"] <= 150], model="logreg", sensor_sets=())
    assert rep["speed"] == {"source": None, "n_runs": None, "n_runs_without_speed": None, "held_out": None,
                            "leave_speed_out": None, "speed_bins": None}
    assert "speed band" not in report_markdown(rep) and "speed bin" not in report_markdown(rep)
    assert rep["cross_speed"] is not None        # three speeds: the pairs, as before


def test_report_md_has_the_speed_tables(report):
    md = report_markdown(report)
    assert "## Held-out speed band: 180-300 rad/s (interpolation)" in md
    sec = md.split("## Held-out speed band")[1].split("## Leave one speed bin out")[0]
    assert "Trained on the 32 runs outside the band (speeds 100-400 rad/s), tested on the 20 runs inside it " \
           "(200-300 rad/s)" in sec
    head = next(ln for ln in sec.splitlines() if ln.startswith("| sensors"))
    assert head.count("|") == 8 and "balanced accuracy, files" in head
    s = report["speed"]["held_out"]["sensor_sets"]
    row = next(ln for ln in sec.splitlines() if ln.startswith("| both (all)"))
    assert f"| {s['all']['balanced_accuracy']:.3f} |" in row and f"| {s['all']['file_balanced_accuracy']:.3f} |" in row
    assert "| speed bin (rad/s) | speed (rad/s) | runs | accelerometers (accel) | shaft encoders (encoders) | " \
           "both (all) |" in sec
    assert "| true \\ predicted | none | mild | moderate | severe |" in sec
    lso = md.split("## Leave one speed bin out")[1].split("## Notes")[0]
    assert "6 equal-width bins over 100-400 rad/s" in lso
    rows = [ln for ln in lso.splitlines() if ln.startswith("| 1") or ln.startswith("| 2") or ln.startswith("| 3")]
    assert len(rows) == 6 and all(ln.count("|") == 8 for ln in rows)
    assert rows[0].startswith("| 100-150 | 112.5 | 8 | yes |") and rows[1].startswith("| 150-200 | 162.5 | 8 | no |")
    first = report["speed"]["leave_speed_out"][0]["sensor_sets"]["all"]
    assert f"{first['balanced_accuracy']:.3f} / {first['file_balanced_accuracy']:.3f}" in rows[0]


def test_write_report_draws_speed_png(report, tmp_path):
    written = write_report(report, tmp_path / "rep")
    png = tmp_path / "rep" / "speed.png"
    assert png in written and png.read_bytes()[:8] == PNG_MAGIC
    assert "Held-out speed band" in (tmp_path / "rep" / "report.md").read_text(encoding="utf-8")
    strict_json((tmp_path / "rep" / "report.json").read_text(encoding="utf-8"))
    fig = plot_speed(report)
    ax = fig.axes[0]
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    for name in ("accelerometers (accel)", "shaft encoders (encoders)", "both (all)"):
        assert f"{name}, bin held out" in labels and f"{name}, inside the band" in labels
    assert "held-out band 180-300 rad/s" in labels and ax.get_xlabel() == "speed (rad/s)"
    # nothing to plot: no speed.png
    rep = dict(report, speed={"held_out": None, "leave_speed_out": None})
    assert tmp_path / "bare" / "speed.png" not in write_report(rep, tmp_path / "bare")
    assert not (tmp_path / "bare" / "speed.png").exists()


# -------------------------------------------------------------------- errors
@pytest.mark.parametrize("value", ["150:300", (300, 150), (-10, 200), (100, np.inf), (100,), 5, (1, 2, 3),
                                   (100, 100)])
def test_a_malformed_band_is_one_clear_error(table, value):
    with pytest.raises(ConfigError, match=r"^held_out_speeds: got .*, expected None or a pair \(lo, hi\) of speeds "
                                          r"in rad/s with 0 <= lo < hi"):
        evaluate(table, model="logreg", held_out_speeds=value)


@pytest.mark.parametrize("band, side", [((500.0, 600.0), "0 inside the band, 52 outside"),
                                        ((50.0, 450.0), "52 inside the band, 0 outside")])
def test_a_band_with_an_empty_side_is_one_clear_error(table, band, side):
    with pytest.raises(ConfigError, match=r"^held_out_speeds: got .*, expected a band with runs inside it \(to "
                                          r"test\) and outside it \(to train on\) \(the 52 runs' speeds span "
                                          rf"100-400 rad/s: {side}\)"):
        evaluate(table, model="logreg", held_out_speeds=band)


def test_other_speed_errors(table):
    with pytest.raises(ConfigError, match=r"^held_out_speeds: .*a feature table whose rows carry the runs' speed"):
        evaluate(table.drop(columns=["speed_rad_s"]), model="logreg", held_out_speeds=BAND)
    with pytest.raises(ConfigError, match=r"^leave_speed_out: got 6, expected runs at speeds in at least two bins"):
        evaluate(table[table["speed_rad_s"] == 200.0].assign(dataset_seed=1), model="logreg",
                 leave_speed_out=True)
    for bad in (1, "6", 2.5):
        with pytest.raises(ConfigError, match=r"^leave_speed_out: got .*, expected False, True \(6 speed bins\)"):
            evaluate(table, model="logreg", leave_speed_out=bad)
    # a band that leaves a single class to train on
    one = table[(table["eccentricity_um"] == 0.0) | (table["speed_rad_s"].between(*BAND))]
    with pytest.raises(ConfigError, match=r"at least two classes outside it .*every run outside the band is "
                                          r"'none'"):
        evaluate(one, model="logreg", held_out_speeds=BAND)


# ------------------------------------------------------------ trained speeds
@pytest.fixture(scope="module")
def low_model(table):
    """A model trained on the runs at 100-300 rad/s."""
    return train(table[table["speed_rad_s"] <= 300.0], model="logreg")


def at_speed(table, speed, speed_of_rows=200.0, name="probe"):
    """The rows of the runs at ``speed_of_rows`` as one file, labelled ``speed`` (features of a known speed)."""
    rows = table[table["speed_rad_s"] == speed_of_rows].copy()
    rows["file"] = f"/data/{name}.mcap"
    rows["speed_rad_s"] = speed
    return rows


def test_the_card_records_the_trained_speed_range(low_model):
    card = low_model.card
    assert card["trained_speed_range_rad_s"] == [100.0, 300.0]
    assert card["trained_speeds_rad_s"] == [100.0, 125.0, 150.0, 175.0, 200.0, 225.0, 250.0, 275.0, 300.0]
    assert card["domain"]["speed"]["range_rad_s"] == [100.0, 300.0]
    assert "5% of the range's width and 2% of the nearer end" in card["domain"]["speed"]["rule"]
    strict_json(json.dumps(card, allow_nan=False))
    spread = train(make_speed_table(speeds=tuple(np.linspace(100, 300, 15)), windows=2), model="logreg")
    assert spread.card["trained_speeds_rad_s"] is None        # many speeds: the range alone


def test_a_recording_outside_the_trained_speeds_is_out_of_domain(table, low_model):
    r = low_model.score_table(at_speed(table, 450.0))[0]
    assert r["in_domain"] is False and r["reliable"] is False and r["speed_rad_s"] == 450.0
    assert r["domain_reason"].startswith("speed 450 rad/s lies outside the trained range 100-300 rad/s (150 rad/s "
                                         "above it, more than the tolerance of 10 rad/s)")
    sp = r["domain"]["speed"]
    assert sp["in_range"] is False and sp["trained_range_rad_s"] == [100.0, 300.0] and sp["tolerance_rad_s"] == 10.0
    # the same features at a trained speed: in domain, nothing said about speed in the reason
    r = low_model.score_table(at_speed(table, 200.0))[0]
    assert r["in_domain"] is True and r["domain_reason"] is None
    assert r["domain"]["speed"]["in_range"] is True
    assert r["domain"]["speed"]["check"] == ("speed 200 rad/s within the trained range 100-300 rad/s "
                                             "(tolerance 10 rad/s)")
    # just outside, within the tolerance; and below the range
    assert low_model.score_table(at_speed(table, 308.0))[0]["in_domain"] is True
    r = low_model.score_table(at_speed(table, 80.0))[0]
    assert r["in_domain"] is False and r["domain_reason"].startswith("speed 80 rad/s lies outside the trained range "
                                                                     "100-300 rad/s (20 rad/s below it")


def test_the_files_speed_is_the_median_of_its_rows(table, low_model):
    rows = at_speed(table, 450.0)
    rows.iloc[:3, rows.columns.get_loc("speed_rad_s")] = 200.0      # 3 of 12 windows at 200: median 450
    r = low_model.score_table(rows)[0]
    assert r["speed_rad_s"] == 450.0 and r["in_domain"] is False


def test_a_recording_without_a_speed_is_not_checked_for_it(table, low_model):
    r = low_model.score_table(at_speed(table, 450.0).drop(columns=["speed_rad_s"]))[0]
    assert r["in_domain"] is True and r["speed_rad_s"] is None
    assert r["domain"]["speed"]["in_range"] is None
    assert r["domain"]["speed"]["check"] == ("speed not checked: the file's rows carry no input.speed_rad_s or "
                                             "speed_rad_s") and r["domain"]["speed"]["speed_column"] is None


def test_the_speed_domain_survives_the_model_file_and_old_models_keep_working(table, low_model, tmp_path):
    path, _ = low_model.save(tmp_path / "m.skops")
    tm = TrainedModel.from_file(path)
    assert tm.speed_domain["range_rad_s"] == [100.0, 300.0]
    assert tm.card["trained_speed_range_rad_s"] == [100.0, 300.0]
    assert tm.score_table(at_speed(table, 450.0))[0]["domain_reason"].startswith("speed 450 rad/s lies outside")
    # a model from before the speed range: domain without it, card without it
    tm.domain.pop("speed")
    assert tm.speed_domain["range_rad_s"] == [100.0, 300.0]          # the card still says it
    del tm.card["trained_speed_range_rad_s"], tm.card["trained_speeds_rad_s"]
    assert tm.speed_domain is None
    r = tm.score_table(at_speed(table, 450.0))[0]
    assert r["in_domain"] is True and r["domain_reason"] is None
    assert r["domain"]["speed"]["check"].startswith("speed not checked: the model records no trained speed range")
    # a model trained on a table without speeds has none either
    bare = train(table[table["speed_rad_s"] <= 125.0].drop(columns=["speed_rad_s"]), model="logreg")
    assert bare.card["trained_speed_range_rad_s"] is None and bare.speed_domain is None


# ---------------------------------------------------------------------- CLI
@pytest.mark.parametrize("flag, error", [
    (["--held-out-speeds", "abc"], "argument --held-out-speeds: expected LO:HI, two speeds in rad/s"),
    (["--held-out-speeds", "150-300"], "argument --held-out-speeds: expected LO:HI"),
    (["--held-out-speeds", "100:200:300"], "argument --held-out-speeds: expected LO:HI"),
    (["--held-out-speeds", "300:150"], "argument --held-out-speeds: LO must be below HI"),
    (["--held-out-speeds", "200:200"], "argument --held-out-speeds: LO must be below HI"),
    (["--held-out-speeds=-10:200"], "argument --held-out-speeds: speeds must be >= 0 rad/s, got '-10:200'"),
    (["--held-out-speeds", "0:inf"], "argument --held-out-speeds: expected two finite speeds"),
    (["--leave-speed-out", "1"], "argument --leave-speed-out: N_BINS must be an integer >= 2"),
    (["--held-out-speeds", "500:600"], "--held-out-speeds: got (500.0, 600.0), expected a band with runs inside"),
])
def test_cli_speed_flag_errors_are_one_line(tmp_path, capsys, table, flag, error):
    f = tmp_path / "t.parquet"
    table.to_parquet(f)
    try:
        code = main(["evaluate", str(f), "--quiet", *flag])
    except SystemExit as exc:
        code = exc.code
    err = capsys.readouterr().err
    assert code not in (0, None) and "Traceback" not in err
    lines = [ln for ln in err.strip().splitlines() if not ln.startswith("usage:") and not ln.startswith("  ")]
    assert len(lines) == 1 and lines[0].startswith("planetvib evaluate: error: ") and error in lines[0], err
    assert "held_out_speeds" not in err and "leave_speed_out" not in err


def test_cli_evaluate_over_speed_and_train_and_score_speeds(tmp_path, capsys):
    """evaluate --held-out-speeds/--leave-speed-out --json and --report; train prints the trained speeds;
    score of a CSV recording at 450 rad/s prints the speed and the range as its reason."""
    df = make_speed_table(speeds=(100.0, 150.0, 200.0, 250.0, 300.0), accel=["a1.rms", "a2.rms"],
                          encoders=[])
    f = tmp_path / "t.parquet"
    df.to_parquet(f)
    code = main(["evaluate", str(f), "--model", "logreg", "--held-out-speeds", "140:210", "--leave-speed-out",
                 "--json", "--report", str(tmp_path / "rep"), "--quiet"])
    out, err = capsys.readouterr()
    assert code == 0, err
    sp = strict_json(out)["speed"]
    assert sp["held_out"]["test_speeds_rad_s"] == [150.0, 200.0] and sp["held_out"]["kind"] == "interpolation"
    assert [e["speed_rad_s"] for e in sp["leave_speed_out"]] == [100.0, 150.0, 200.0, 250.0, 300.0]
    assert sp["held_out"]["sensor_sets"] is None          # accelerometers only
    assert (tmp_path / "rep" / "speed.png").read_bytes()[:8] == PNG_MAGIC
    assert "## Leave one speed bin out" in (tmp_path / "rep" / "report.md").read_text(encoding="utf-8")

    model = tmp_path / "m.skops"
    assert main(["train", str(f), "--model", "logreg", "-o", str(model), "--quiet"]) == 0
    out = capsys.readouterr().out
    assert "  trained speeds: 100-300 rad/s (100, 150, 200, 250, 300); score marks a recording outside" in out
    tm = TrainedModel.from_file(model)
    tm.card["extraction"] = {"window_revs": 4.0, "sidebands": 3, "window_s": 1.0}
    tm.save(model)
    rec = tmp_path / "rig.csv"
    pd.DataFrame(np.random.default_rng(0).standard_normal((3 * 2560, 2)), columns=["a1", "a2"]).to_csv(rec,
                                                                                                    index=False)
    code = main(["score", str(rec), "--model", str(model), "--sample-rate", "2560", "--speed", "450"])
    out, err = capsys.readouterr()
    assert code == 0, err
    assert "OUT: verdict unreliable (speed 450 rad/s lies outside the trained range 100-300 rad/s" in out
    code = main(["score", str(rec), "--model", str(model), "--sample-rate", "2560", "--speed", "200", "--json"])
    out, err = capsys.readouterr()
    assert code == 0, err
    r = strict_json(out)[0]
    assert r["speed_rad_s"] == 200.0 and r["domain"]["speed"]["in_range"] is True
    assert "lies outside the trained range" not in (r["domain_reason"] or "")


def test_cli_help_explains_the_speed_flags(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["evaluate", "--help"])
    out = " ".join(capsys.readouterr().out.split())
    assert exc.value.code == 0
    for text in ("--held-out-speeds LO:HI", "--leave-speed-out [N_BINS]", "outside LO..HI rad/s",
                 "default 6", "extrapolation", "speed.png", "never split"):
        assert text in out, text
    with pytest.raises(SystemExit):
        main(["score", "--help"])
    out = " ".join(capsys.readouterr().out.split())
    assert "trained_speed_range_rad_s" in out
