"""The feature table: windows, families, names, labels, errors, many files, parquet.

Synthetic :class:`Recording` objects are built directly (no simulator): a
mesh tone with known modulation, its kinematics in the labels as the
simulator writes them, and a once-per-revolution tachometer of the input
member.
"""
from __future__ import annotations

import json
import math

import numpy as np
import pandas as pd
import pytest
from scipy.special import jv

from planetvib.errors import ConfigError, RecordingError
from planetvib.features import (
    FAMILIES,
    Kinematics,
    extract_features,
    feature_names,
    feature_table,
    save_features,
)

try:  # data's public API; the reader module before it was exported
    from planetvib.data import Recording
except ImportError:  # pragma: no cover
    from planetvib.data._recording import Recording

FS = 25600.0
SPEED = 121.0  # rad/s, ring 1 (the input member)
# the paper preset at 121 rad/s, as the simulator labels a run
LABELS = {
    "preset": "paper_compound", "speed_rad_s": SPEED, "input_member": "ring1", "carrier_hz": 8.558999161830803,
    "mesh_hz": 105 * 8.558999161830803, "planet_pass_hz": 25.676997485492407, "planet_long_hz": 33.284996740453195,
    "planet_short_hz": 35.947796479689444, "ring1_hz": 19.257748114119355, "sun_hz": 21.39749790457705,
    "ring2_hz": 0.0, "eccentricity_um": 20.0, "severity": "mild", "seed": 3, "snr_db": None,
    "planet_eccentricity_um": [20.0, 0.0, 0.0, 0.0, 0.0, 0.0],
}
CH = ["ring2.alpha_z", "ring2.ax"]


def _tacho(t):
    return np.where(np.mod(SPEED * t / (2 * np.pi), 1.0) < 0.05, 5.0, 0.0)


def _recording(duration=4.0, *, labels=LABELS, noise=0.0, tacho=True, seed=0, m=0.2, beta=0.4, path="run.mcap"):
    """Channel 0: the mesh tone, 20 % AM at the carrier, 0.4 rad PM at the long planet; channel 1: noise."""
    rng = np.random.default_rng(seed)
    t = np.arange(int(duration * FS)) / FS
    fc, fm, fp = LABELS["carrier_hz"], LABELS["mesh_hz"], LABELS["planet_long_hz"]
    x0 = (1 + m * np.cos(2 * np.pi * fc * t)) * np.cos(2 * np.pi * fm * t + beta * np.sin(2 * np.pi * fp * t))
    x = np.stack([x0 + noise * rng.standard_normal(t.size), rng.standard_normal(t.size)], axis=1)
    return Recording(path=path, sample_rate=FS, channels=list(CH), units=["rad/s^2", "m/s^2"], samples=x,
                     tacho=_tacho(t) if tacho else None, tacho_rate=FS if tacho else None, labels=dict(labels))


@pytest.fixture(scope="module")
def table():
    return extract_features(_recording())


# --- kinematics ---------------------------------------------------------------------


def test_kinematics_from_the_simulators_labels():
    kin = Kinematics.from_labels(LABELS)
    assert kin.planet_sets == ("long", "short")  # sorted by label name; planet_pass_hz is not a set
    assert kin.planet_hz == (LABELS["planet_long_hz"], LABELS["planet_short_hz"])
    assert kin.input_hz == pytest.approx(SPEED / (2 * math.pi))
    assert kin.mesh_order == pytest.approx(105.0)
    assert kin.carrier_per_input == pytest.approx(LABELS["carrier_hz"] / (SPEED / (2 * math.pi)))
    assert Kinematics.from_labels({}) is None
    assert Kinematics.from_labels({"speed_rad_s": 10.0}) is None


def test_kinematics_from_user_values_and_errors():
    kin = Kinematics.from_values(mesh_hz=900.0, carrier_hz=8.5, planet_hz=33.0)
    assert kin.planet_hz == (33.0,) and kin.input_hz is None and kin.source == "user"
    with pytest.raises(ConfigError, match=r"^mesh_hz: got -1.0, expected a finite frequency > 0 in Hz$"):
        Kinematics(mesh_hz=-1.0, carrier_hz=8.5)
    with pytest.raises(ConfigError, match=r"labels.carrier_hz"):
        Kinematics.from_labels({"mesh_hz": 900.0, "carrier_hz": "fast"})


def test_kinematics_from_a_preset_match_the_labels():
    kin = Kinematics.from_preset("paper_compound", speed_rad_s=SPEED)
    assert kin.carrier_hz > 0 and kin.mesh_hz > kin.carrier_hz and len(kin.planet_hz) == 2
    assert kin.input_hz == pytest.approx(SPEED / (2 * math.pi))
    assert kin.source.startswith("preset")


# --- names ---------------------------------------------------------------------------


def test_feature_names_are_stable():
    """A golden list: models store these names."""
    names = feature_names(channels=["ring2.ax"], n_planet_sets=2, sidebands=1, harmonics=1)
    lines = [
        "ring2.ax.mesh1", "ring2.ax.mesh1.sb-1c", "ring2.ax.mesh1.sb+1c", "ring2.ax.mesh1.sb-1p",
        "ring2.ax.mesh1.sb+1p", "ring2.ax.mesh1.sb-1p2", "ring2.ax.mesh1.sb+1p2",
        "ring2.ax.mesh1.sb-1p-1c", "ring2.ax.mesh1.sb-1p+1c", "ring2.ax.mesh1.sb+1p-1c", "ring2.ax.mesh1.sb+1p+1c",
        "ring2.ax.mesh1.sb-1p2-1c", "ring2.ax.mesh1.sb-1p2+1c", "ring2.ax.mesh1.sb+1p2-1c",
        "ring2.ax.mesh1.sb+1p2+1c",
    ]
    # issue 15 added the measured speed (first) and the lines' speed-normalised twins (after the
    # mesh family's lines and ratio); nothing was renamed
    assert names == [
        "input.speed_rad_s",
        "ring2.ax.mean", "ring2.ax.rms", "ring2.ax.std", "ring2.ax.peak", "ring2.ax.p2p", "ring2.ax.skewness",
        "ring2.ax.kurtosis", "ring2.ax.crest", "ring2.ax.shape", "ring2.ax.impulse", "ring2.ax.clearance",
        "ring2.ax.band_0_250hz", "ring2.ax.band_250_500hz", "ring2.ax.band_500_1000hz",
        "ring2.ax.band_1000_2000hz", "ring2.ax.band_2000_4000hz", "ring2.ax.band_4000_8000hz",
        "ring2.ax.band_8000_16000hz",
        "ring2.ax.centroid_hz", "ring2.ax.spread_hz", "ring2.ax.sk_max", "ring2.ax.sk_max_hz", "ring2.ax.sk_mean",
        "ring2.ax.env.mean", "ring2.ax.env.std", "ring2.ax.env.kurtosis", "ring2.ax.env.peak",
        "ring2.ax.env.peak_hz", "ring2.ax.env.centroid_hz",
        "ring2.ax.mesh1", "ring2.ax.mesh1.sb-1c", "ring2.ax.mesh1.sb+1c", "ring2.ax.mesh1.sb-1p",
        "ring2.ax.mesh1.sb+1p", "ring2.ax.mesh1.sb-1p2", "ring2.ax.mesh1.sb+1p2",
        "ring2.ax.mesh1.sb-1p-1c", "ring2.ax.mesh1.sb-1p+1c", "ring2.ax.mesh1.sb+1p-1c", "ring2.ax.mesh1.sb+1p+1c",
        "ring2.ax.mesh1.sb-1p2-1c", "ring2.ax.mesh1.sb-1p2+1c", "ring2.ax.mesh1.sb+1p2-1c",
        "ring2.ax.mesh1.sb+1p2+1c", "ring2.ax.mesh1.ser",
    ] + [f"{n}.w2" for n in lines] + [
        "ring2.ax.fm0", "ring2.ax.fm4", "ring2.ax.m6a", "ring2.ax.m8a", "ring2.ax.na4", "ring2.ax.er",
    ]
    # the defaults: 3 harmonics, 3 sidebands, two planet sets: 119 per channel and 81 twins (27 lines
    # per harmonic), after the one speed column
    assert len(feature_names(channels=["a"], n_planet_sets=2)) == 1 + 119 + 81
    assert "a.mesh3.sb+3p2" in feature_names(channels=["a"], n_planet_sets=2)
    assert "a.mesh3.sb+3p2.w2" in feature_names(channels=["a"], n_planet_sets=2)


def test_the_table_has_the_documented_columns(table):
    assert list(table.columns[:3]) == ["file", "window", "t_start_s"]
    feats = feature_names(channels=CH, n_planet_sets=2)
    assert table.attrs["features"] == feats
    assert list(table.columns[-len(feats):]) == feats
    labels = [c for c in table.columns[3:-len(feats)]]
    assert set(labels) == set(LABELS)
    assert json.loads(table["planet_eccentricity_um"].iloc[0]) == LABELS["planet_eccentricity_um"]
    assert table["severity"].iloc[0] == "mild" and table["snr_db"].isna().all()
    # a recording without shaft encoders skips their families and says so
    no_enc = "the recording has no shaft encoders"
    assert table.attrs["families"] == {"computed": list(FAMILIES), "skipped": {"ias": no_enc, "te": no_enc}}
    assert table.attrs["order_tracking"] == "tacho"
    assert table.attrs["windows"]["window_revs"] == 4 and table.attrs["windows"]["samples_per_rev"] == 3000
    # 4 s at 8.56 Hz from the first tachometer pulse: 33 whole revolutions, 8 windows of 4
    assert list(table["window"]) == list(range(8))
    np.testing.assert_allclose(np.diff(table["t_start_s"]), 4 / LABELS["carrier_hz"], rtol=2e-3)


def test_features_of_a_modulated_mesh_tone(table):
    """Sidebands through the whole chain (tachometer, order tracking, windows, fit) within 2 %."""
    m, beta = 0.2, 0.4
    c = "ring2.alpha_z"
    np.testing.assert_allclose(table[f"{c}.mesh1"], jv(0, beta), rtol=0.02)
    for s in "+-":
        np.testing.assert_allclose(table[f"{c}.mesh1.sb{s}1c"], jv(0, beta) * m / 2, rtol=0.02)
        np.testing.assert_allclose(table[f"{c}.mesh1.sb{s}1p"], jv(1, beta), rtol=0.02)
        np.testing.assert_allclose(table[f"{c}.mesh1.sb{s}2p"], jv(2, beta), rtol=0.02)
        assert np.all(table[f"{c}.mesh1.sb{s}1p2"] < 0.005)  # no modulation at the short planets
        # AM at the carrier times PM at the planet: lines at M +- P +- 1 of J1(beta) m / 2
        for t in "+-":
            np.testing.assert_allclose(table[f"{c}.mesh1.sb{s}1p{t}1c"], jv(1, beta) * m / 2, rtol=0.02)
            assert np.all(table[f"{c}.mesh1.sb{s}1p2{t}1c"] < 0.005)
    assert np.all(table[f"{c}.mesh2"] < 0.005)
    assert np.all(table[f"{c}.rms"].between(0.7, 0.75))


def test_gaussian_channel_through_the_chain(table):
    """Channel 1 is unit white noise: resampling must not change its moments.  16 values
    (8 windows x 2 ... one channel): TSA N = 3000, standard errors of one window 4.9 / sqrt(3000)
    (FM4), 1290 / sqrt(3000) (M8A); the kurtosis of 11664 raw samples sqrt(24 / 11664)."""
    c = "ring2.ax"
    w = len(table)
    assert table[f"{c}.kurtosis"].mean() == pytest.approx(3.0, abs=4 * math.sqrt(24 / 11664 / w))
    assert table[f"{c}.fm4"].mean() == pytest.approx(3.0, abs=4 * 4.9 / math.sqrt(3000 * w))
    assert table[f"{c}.m6a"].mean() == pytest.approx(15.0, abs=4 * 78.2 / math.sqrt(3000 * w))
    assert table[f"{c}.m8a"].mean() == pytest.approx(105.0, abs=4 * 1290 / math.sqrt(3000 * w))
    # white noise spreads its power evenly: the 0-250 Hz band holds 250 / 12800 of it
    total = table[[col for col in table.columns if col.startswith(f"{c}.band_")]].sum(axis=1)
    np.testing.assert_allclose(table[f"{c}.band_0_250hz"] / total, 250 / 12800, rtol=0.25)
    np.testing.assert_allclose(table[f"{c}.centroid_hz"], 6400, rtol=0.03)
    assert np.all(np.abs(table[f"{c}.sk_mean"]) < 0.2)


def test_the_single_precision_table_matches_the_double_precision_functions():
    """FEATURES.md, "Precision": the table works on float32 copies of the samples with float64 sums;
    the public functions work in float64.  On the same (float32-rounded) windows they agree to
    single precision: the FFT-based families to ~1e-6, the time statistics to rounding of sums."""
    from planetvib.features import (band_powers, condition_indicators, envelope, line_amplitude, order_track,
                                    spectral_kurtosis, spectral_shape, spectrum, time_features, tsa)
    from planetvib.features._extract import DEFAULT_BANDS_HZ, _mesh_plan

    rec = _recording(3.0, noise=0.3)
    df = extract_features(rec)
    n = df.attrs["windows"]["time_samples"]
    starts = np.ceil(df["t_start_s"].to_numpy() * FS - 1e-9).astype(int)
    x32 = np.asarray(rec.samples, dtype=np.float32).astype(np.float64)
    kin = Kinematics.from_labels(LABELS)
    tracked = order_track(x32, sample_rate=FS, kinematics=kin, tacho=rec.tacho, tacho_rate=FS)
    spr = tracked.samples_per_rev
    revs = df.attrs["windows"]["window_revs"]
    for c, ch in enumerate(CH):
        w = np.stack([x32[s:s + n, c] for s in starts])
        d = w - w.mean(axis=1, keepdims=True)
        tf = time_features(w)
        for k in ("mean", "rms", "std", "peak", "p2p", "skewness", "kurtosis", "crest", "shape", "impulse",
                  "clearance"):
            np.testing.assert_allclose(df[f"{ch}.{k}"], tf[k], rtol=1e-9, atol=1e-12, err_msg=k)
        bp = band_powers(d, sample_rate=FS, bands_hz=DEFAULT_BANDS_HZ)
        got = np.column_stack([df[f"{ch}.band_{lo:g}_{hi:g}hz"] for lo, hi in DEFAULT_BANDS_HZ])
        np.testing.assert_allclose(got, bp, rtol=1e-5, atol=1e-7 * bp.sum(axis=1).max())
        centroid, spread = spectral_shape(d, sample_rate=FS)
        np.testing.assert_allclose(df[f"{ch}.centroid_hz"], centroid, rtol=1e-6)
        np.testing.assert_allclose(df[f"{ch}.spread_hz"], spread, rtol=1e-6)
        _, sk = spectral_kurtosis(w, sample_rate=FS)
        np.testing.assert_allclose(df[f"{ch}.sk_max"], np.nanmax(sk, axis=1), rtol=1e-5, atol=1e-6)
        np.testing.assert_allclose(df[f"{ch}.sk_mean"], np.nanmean(sk, axis=1), rtol=1e-5, atol=1e-6)
        env = envelope(w)
        de = env - env.mean(axis=1, keepdims=True)
        np.testing.assert_allclose(df[f"{ch}.env.mean"], env.mean(axis=1), rtol=1e-6)
        np.testing.assert_allclose(df[f"{ch}.env.std"], de.std(axis=1), rtol=1e-5)
        np.testing.assert_allclose(df[f"{ch}.env.kurtosis"], (de ** 4).mean(1) / (de ** 2).mean(1) ** 2, rtol=1e-5)
        freqs, amp = spectrum(de, sample_rate=FS)
        np.testing.assert_allclose(df[f"{ch}.env.peak"], amp[:, 2:].max(axis=1), rtol=1e-5)
        # the kinematic families: the float64 tracked signal's windows
        ang = tracked.signal[c, : len(df) * revs * spr].reshape(len(df), revs * spr)
        plan = _mesh_plan(revs * spr, spr, kin, 3, 3, tracked.passband_order)
        amps = line_amplitude(ang, sample_rate=float(spr), frequencies=plan.orders)[:, : plan.n_named]
        got = np.column_stack([df[f"{ch}.{name}"] for name in plan.names])
        np.testing.assert_allclose(got, amps, rtol=0, atol=2e-6 * np.abs(amps).max())
        ci = condition_indicators(tsa(ang.reshape(len(df), revs, spr).reshape(len(df), -1), samples_per_rev=spr),
                                  mesh_order=kin.mesh_order, max_order=min(tracked.passband_order, spr / 2 - 1))
        for k in ("fm0", "fm4", "m6a", "m8a", "na4", "er"):
            np.testing.assert_allclose(df[f"{ch}.{k}"], ci[k], rtol=2e-5, err_msg=k)


def test_families_without_kinematics():
    rec = _recording(3.0, labels={})
    with pytest.warns(UserWarning, match="no kinematics.*windows of 1 s"):
        df = extract_features(rec)
    fams = df.attrs["families"]
    assert fams["computed"] == ["time", "bands", "spectral", "envelope"]
    assert set(fams["skipped"]) == {"mesh", "tsa", "ias", "te"}
    assert all("no kinematics" in fams["skipped"][f] for f in ("mesh", "tsa"))
    assert all("no shaft encoders" in fams["skipped"][f] for f in ("ias", "te"))
    assert df.attrs["features"] == feature_names(channels=CH, families=fams["computed"])
    assert len(df) == 3 and not any(".mesh" in c or c.endswith(".fm4") for c in df.columns)
    assert df.attrs["order_tracking"] is None


def test_user_kinematics_for_a_foreign_file_without_a_tachometer():
    rec = _recording(3.0, labels={"source_format": "csv"}, tacho=False)
    kin = Kinematics.from_values(mesh_hz=LABELS["mesh_hz"], carrier_hz=LABELS["carrier_hz"],
                                 planet_hz=LABELS["planet_long_hz"])
    df = extract_features(rec, kinematics=kin, window_s=1.0, sidebands=2, channels="ring2.alpha_z")
    # 1 s holds 8.56 carrier revolutions: 7 or 8 whole ones, so 7 in every window
    assert df.attrs["order_tracking"] == "nominal" and df.attrs["windows"]["window_revs"] == 7
    np.testing.assert_allclose(df["ring2.alpha_z.mesh1.sb+1p"], jv(1, 0.4), rtol=0.02)
    assert "ring2.alpha_z.mesh1.sb+3p" not in df.columns and "ring2.ax.rms" not in df.columns


# --- errors ---------------------------------------------------------------------------


def test_windows_shorter_than_a_carrier_revolution_are_refused():
    rec = _recording(2.0)
    with pytest.raises(ConfigError, match=r"window_revs: got 0.5, expected a whole number of carrier revolutions"):
        extract_features(rec, window_revs=0.5)
    with pytest.raises(ConfigError, match=r"window_s: got 0.05, expected a window of at least one carrier "
                                          r"revolution \(0.1168 s"):
        extract_features(rec, window_s=0.05)


def test_a_recording_shorter_than_a_window_is_refused():
    with pytest.raises(RecordingError, match=r"run.mcap: holds \d+ whole carrier revolutions .* fewer than one "
                                             r"window of 40"):
        extract_features(_recording(2.0), window_revs=40)


def test_a_sample_rate_below_twice_the_mesh_frequency_is_refused():
    rec = _recording(1.0)
    kin = Kinematics(mesh_hz=20000.0, carrier_hz=8.0)
    with pytest.raises(RecordingError, match=r"sample rate 25600 Hz is below twice the mesh frequency "
                                             r"\(20000 Hz, so at least 40000 Hz"):
        extract_features(rec, kinematics=kin)


def test_non_finite_samples_are_refused_with_their_place():
    rec = _recording(1.0)
    rec.samples[1234, 1] = np.nan
    rec.samples[2000, 1] = np.inf
    with pytest.raises(RecordingError, match=r"ring2.ax: 2 NaN/Inf samples, the first at sample 1234 "
                                             r"\(t = 0.0482031 s\)"):
        extract_features(rec)
    # the other channel is fine; 2-revolution windows cannot separate 3 carrier orders from P - 1
    with pytest.warns(UserWarning, match=r"cannot be told apart: NaN: .*102 & 102.111.*\(window_revs=\)"):
        df = extract_features(rec, channels=["ring2.alpha_z"], window_revs=2)
    assert len(df) > 0


def test_unknown_channel_and_bad_options():
    rec = _recording(1.0)
    with pytest.raises(ConfigError, match=r"channels: got 'ring2.ay', expected one of \['ring2.alpha_z', "
                                          r"'ring2.ax'\]"):
        extract_features(rec, channels=["ring2.ay"])
    with pytest.raises(ConfigError, match="sidebands"):
        extract_features(rec, sidebands=-1)


# --- many files, parquet ------------------------------------------------------------------


def _write(path, rec):
    from planetvib.data import write_recording

    write_recording(path, samples=rec.samples, sample_rate=rec.sample_rate, channels=rec.channels,
                    units=rec.units, labels=rec.labels, tacho=rec.tacho, tacho_rate=rec.tacho_rate)


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    d = tmp_path_factory.mktemp("runs")
    for i in range(2):
        _write(d / f"r{i}.mcap", _recording(2.0, seed=i, path=f"r{i}.mcap"))
    (d / "broken.mcap").write_bytes(b"not an mcap file")
    return d


def test_feature_table_reports_files_it_cannot_read(files):
    paths = [files / "r0.mcap", files / "broken.mcap", files / "missing.mcap", files / "r1.mcap"]
    labels = pd.DataFrame({"file": ["r1.mcap", "*.mcap"], "severity": ["severe", "none"], "site": ["B", "A"]})
    df, report = feature_table(paths, progress=False, labels=labels)
    assert (report.n_files, report.n_ok, report.n_skipped) == (4, 2, 2)
    reasons = dict(report.skipped)
    assert "is not an MCAP file" in reasons[str(files / "broken.mcap")]
    assert "no such file" in reasons[str(files / "missing.mcap")]
    assert "2 processed" in report.summary() and "2 skipped" in report.summary()
    assert list(df["file"].unique()) == [str(files / "r0.mcap"), str(files / "r1.mcap")]
    # the user's labels override the recording's: exact base name first, then the glob
    assert set(df.loc[df["file"].str.endswith("r1.mcap"), "severity"]) == {"severe"}
    assert set(df.loc[df["file"].str.endswith("r0.mcap"), "severity"]) == {"none"}
    assert df.columns[-1] == "ring2.ax.er" and df.attrs["families"]["computed"] == list(FAMILIES)


def test_feature_table_of_a_dataset_folder_in_two_processes(files, tmp_path):
    import shutil

    ds = tmp_path / "ds"
    (ds / "runs").mkdir(parents=True)
    for i in range(2):
        shutil.copy(files / f"r{i}.mcap", ds / "runs" / f"r{i}.mcap")
    pd.DataFrame({"file": ["runs/r0.mcap", "runs/r1.mcap", "runs/r2.mcap"], "status": ["done", "done", "failed"],
                  "error": ["", "", "diverged"], "eccentricity_um": [10.0, 40.0, 80.0]}).to_parquet(
        ds / "manifest.parquet")
    df, report = feature_table([ds], jobs=2, progress=False)
    assert report.n_ok == 2 and report.skipped == [(str(ds / "runs" / "r2.mcap"),
                                                    "the manifest says status 'failed' (diverged)")]
    assert sorted(df.groupby("file")["eccentricity_um"].first()) == [10.0, 40.0]  # the manifest's labels win
    path = save_features(df, tmp_path / "features.parquet")
    back = pd.read_parquet(path)
    pd.testing.assert_frame_equal(back, df, check_dtype=False)
    assert back.attrs["families"] == df.attrs["families"]
    assert not list(tmp_path.glob(".features.parquet*"))  # no temporary left behind


def test_a_scheduler_address_runs_on_dask_or_says_what_to_install(files):
    try:
        import distributed
    except ImportError:
        with pytest.raises(ConfigError, match=r"planetvib\[dask\]"):
            feature_table([files / "r0.mcap"], scheduler="tcp://127.0.0.1:1", progress=False)
        return
    local, _ = feature_table([files / "r0.mcap"], progress=False)
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None) as c:
        df, report = feature_table([files / "r0.mcap"], scheduler=c.scheduler_address, progress=False)
    assert report.n_ok == 1
    pd.testing.assert_frame_equal(df, local)
