"""Features that travel across speed (issue 15, item 2): the measured speed and the speed-normalised twins.

Synthetic :class:`Recording` objects are built directly, as in ``tests/test_features_extract.py``: the
paper preset's kinematics scaled to each speed (every frequency is proportional to the input speed), a
once-per-revolution square-pulse tachometer of the input member (ring 1) and, where a test says so, a
1024-line encoder on ring 1 whose edges are placed in closed form.

Analytic cases (``features/FEATURES.md``, "Speed"):

* the inertial law: a kinematic displacement ``x cos(k omega t)`` has the acceleration amplitude
  ``x (k omega)^2`` (Rao, S.S. (2011), *Mechanical Vibrations*, 5th ed., Prentice Hall, sec. 3.6), so a
  mesh line whose amplitude grows as omega^2 has a twin ``.w2`` = line / omega^2 that does not move;
* an angle fluctuation ``a sin(k phi)`` of a member (phi the carrier angle) is the IAS line
  ``a k 2 pi carrier_hz``, proportional to the speed, so its twin ``.w1`` = line / omega does not move.
"""
from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

from planetvib.detect._sensors import accel_channel, encoder_names, select_sensors, sensor_of
from planetvib.encoders import EncoderTrack
from planetvib.errors import ConfigError
from planetvib.features import (
    Kinematics,
    encoder_feature_names,
    encoder_features,
    extract_features,
    feature_names,
    order_track,
)
from planetvib.vocab import is_feature_column

try:
    from planetvib.data import Recording
except ImportError:  # pragma: no cover
    from planetvib.data._recording import Recording

FS = 25600.0
SPEED0 = 121.0  # rad/s: the speed the paper preset's labels below are given at
# the paper preset at 121 rad/s, as the simulator labels a run (tests/test_features_extract.py)
HZ0 = {"carrier_hz": 8.558999161830803, "mesh_hz": 105 * 8.558999161830803, "planet_pass_hz": 25.676997485492407,
       "planet_long_hz": 33.284996740453195, "planet_short_hz": 35.947796479689444,
       "ring1_hz": 19.257748114119355, "sun_hz": 21.39749790457705, "ring2_hz": 0.0}
SPEEDS = (80.0, 121.0, 200.0, 300.0, 378.0)
CH = ["ring2.alpha_z", "ring2.ax"]
LINES = 1024
SPEED = "input.speed_rad_s"


def labels_at(speed: float, **extra) -> dict:
    """The simulator's labels at an input speed: every frequency scales with it."""
    out = {"preset": "paper_compound", "speed_rad_s": speed, "input_member": "ring1"}
    out.update({k: v * speed / SPEED0 for k, v in HZ0.items()})
    out.update(extra)
    return out


def input_angle(t, speed, ramp=0.0):
    """The input member's angle, rad: omega t + ramp t^2 / 2 (ramp in rad/s^2)."""
    return speed * t + 0.5 * ramp * t * t


def angle_times(marks: np.ndarray, speed: float, ramp: float = 0.0) -> np.ndarray:
    """The times at which input_angle reaches the angles ``marks`` (the positive root)."""
    if ramp == 0.0:
        return marks / speed
    return (-speed + np.sqrt(speed * speed + 2.0 * ramp * marks)) / ramp


def tacho(t, speed, ramp=0.0, shape="square"):
    """Once per input revolution (docs/design.md, §3.12 "Sensor"): a square pulse, 5 % duty, 0/5 V, whose edges are timed
    to half a sample; or a magnetic pickup's sine, whose upward zero crossings linear interpolation times to
    1e-9 s (so that the order tracking adds no phase jitter to the mesh lines and a test sees the twins)."""
    th = input_angle(t, speed, ramp)
    if shape == "sine":
        return np.sin(th)
    return np.where(np.mod(th / (2 * np.pi), 1.0) < 0.05, 5.0, 0.0)


def input_encoder(speed, duration, ramp=0.0, member="ring1"):
    marks = 2 * np.pi * np.arange(int(input_angle(duration, speed, ramp) / (2 * np.pi) * LINES)) / LINES
    return EncoderTrack(member=member, lines_per_rev=LINES, times=angle_times(marks, speed, ramp))


def recording(speed, *, duration=2.0, amp=None, ramp=0.0, with_tacho=True, encoders=(), labels=None, m=0.2,
              shape="square"):
    """Channel 0: the mesh tone of amplitude ``amp`` (default (speed / 121)^2: the inertial law),
    20 % AM at the carrier; channel 1: a unit mesh tone.  Phases follow the input angle, so the lines
    stay on their orders when the speed ramps."""
    t = np.arange(int(duration * FS)) / FS
    lab = labels_at(speed) if labels is None else labels
    amp = (speed / SPEED0) ** 2 if amp is None else amp
    phi = input_angle(t, speed, ramp) * HZ0["carrier_hz"] / HZ0["ring1_hz"]  # carrier angle, rad
    x0 = amp * (1 + m * np.cos(phi)) * np.cos(105 * phi)
    x = np.stack([x0, np.cos(105 * phi + 0.3)], axis=1)
    return Recording(path=f"run_{speed:g}.mcap", sample_rate=FS, channels=list(CH), units=["rad/s^2", "m/s^2"],
                     samples=x, tacho=tacho(t, speed, ramp, shape) if with_tacho else None,
                     tacho_rate=FS if with_tacho else None, labels=dict(lab),
                     encoders={e.name: e for e in encoders})


def quiet(fn, *a, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return fn(*a, **kw)


@pytest.fixture(scope="module")
def sweep():
    """The speeds with a sine tachometer: the mesh lines then read within 6e-5 at every speed, so what moves is
    the law.  (With the square pulse, timed to half a sample, the tracker's phase jitter moves the carrier
    sidebands by up to 14 % at 378 rad/s: a matter of the tachometer, not of the twins.)"""
    return {s: extract_features(recording(s, shape="sine")) for s in SPEEDS}


# --- the inertial law ----------------------------------------------------------------------------------


def test_a_line_growing_as_omega_squared_has_a_twin_constant_across_speed_within_1_percent(sweep):
    """Issue 15's must-show: 80 to 378 rad/s (the raw line grows 22-fold), the .w2 twin of the mesh line and of
    its carrier sidebands stays within 1 % (measured: 6e-5) of (1 / 121)^2 per unit of the 121 rad/s line."""
    c = "ring2.alpha_z"
    for line, truth in (("mesh1", 1.0), ("mesh1.sb-1c", 0.1), ("mesh1.sb+1c", 0.1)):
        raw = np.concatenate([sweep[s][f"{c}.{line}"].to_numpy() for s in SPEEDS])
        twin = np.concatenate([sweep[s][f"{c}.{line}.w2"].to_numpy() for s in SPEEDS])
        assert raw.max() / raw.min() > 20, line
        assert twin.max() / twin.min() < 1.01, line
        np.testing.assert_allclose(twin, truth / SPEED0 ** 2, rtol=0.01, err_msg=line)
    # per window, the twin is the line over the measured speed squared: one division, nothing else
    for s, df in sweep.items():
        np.testing.assert_allclose(df[f"{c}.mesh1.w2"], df[f"{c}.mesh1"] / df[SPEED] ** 2, rtol=1e-14)


def test_a_line_of_constant_amplitude_has_a_twin_that_falls_as_omega_squared(sweep):
    """The other channel's unit tone does not grow: its twin falls as 1/omega^2 (the twin is not a rescaling)."""
    for s, df in sweep.items():
        np.testing.assert_allclose(df["ring2.ax.mesh1"], 1.0, rtol=1e-3)
        np.testing.assert_allclose(df["ring2.ax.mesh1.w2"], 1.0 / s ** 2, rtol=1e-3)


def test_dimensionless_features_have_no_twin(sweep):
    df = sweep[121.0]
    assert "ring2.ax.mesh1.ser.w2" not in df.columns and "ring2.ax.fm4.w2" not in df.columns
    assert not any(c.endswith(".w2") and not ".mesh" in c for c in df.columns)


# --- the measured speed ----------------------------------------------------------------------------------


def test_the_speed_from_the_tachometer_is_the_true_speed_within_a_sample_over_the_window(sweep):
    """A square pulse's edge is timed to half a sample, so a window of T s is known to 1 / fs and its mean speed
    to 1 / (fs T): 5.5e-5 at 80 rad/s, 2.6e-4 at 378 (measured, after the tracker's smoothing over 9 pulses:
    at most 0.43 of that).  The sine tachometer of the sweep times its edges to 1e-9 s: within 1e-8."""
    for s in SPEEDS:
        df = extract_features(recording(s))
        window_s = 4 / labels_at(s)["carrier_hz"]
        assert df.attrs["speed"] == {"feature": SPEED, "sources": {"tachometer": len(df)}}
        np.testing.assert_allclose(df[SPEED], s, rtol=1 / (FS * window_s))
    for s, df in sweep.items():
        np.testing.assert_allclose(df[SPEED], s, rtol=1e-8)
        # the label (the run's nominal speed) stays a label; the measurement is a feature beside it
        assert df["speed_rad_s"].eq(s).all()
        assert is_feature_column(SPEED, df[SPEED].dtype) and not is_feature_column("speed_rad_s", df[SPEED].dtype)


def _spans(rec, n_windows):
    """The windows' (start, end), s: every 4 carrier revolutions of the order tracker's (order_track's)."""
    kin = Kinematics.from_labels(rec.labels)
    rt = order_track(rec.samples, sample_rate=FS, kinematics=kin, tacho=rec.tacho, tacho_rate=FS).rev_times_s
    bounds = rt[::4][: n_windows + 1]
    return bounds[:-1], bounds[1:]


def test_the_speed_of_a_ramp_is_its_mean_over_each_window():
    """121 -> 171 rad/s in 2 s (25 rad/s^2): each window's value is (theta(t1) - theta(t0)) / (t1 - t0) over its
    carrier revolutions, from the (square) tachometer within 2 / (fs T) (the half-sample edges, and the first
    window's end where the tracker's quadratic smoothing of the pulse times fits the ramp's first pulses:
    measured 1.2 / (fs T) there, at most 0.5 elsewhere) and from the input encoder within 1e-8 (the end points
    interpolated linearly between edges: below (dt^2 / 8) d2theta/dt2 each, 1e-10 of the window's angle)."""
    speed, ramp, dur = 121.0, 25.0, 2.0
    rec = recording(speed, ramp=ramp, duration=dur)
    tach = quiet(extract_features, rec)
    enc = quiet(extract_features, recording(speed, ramp=ramp, duration=dur,
                                            encoders=[input_encoder(speed, dur, ramp)]))
    assert enc.attrs["speed"]["sources"] == {"encoder ring1": len(enc)}
    t0, t1 = quiet(_spans, rec, len(tach))
    np.testing.assert_array_equal(t0, tach["t_start_s"])
    for df, tol in ((tach, 2 / (FS * 4 / HZ0["carrier_hz"])), (enc, 1e-8)):
        truth = (input_angle(t1, speed, ramp) - input_angle(t0, speed, ramp)) / (t1 - t0)
        np.testing.assert_allclose(df[SPEED], truth, rtol=tol)
    assert np.ptp(enc[SPEED]) > 20  # the ramp is seen, window by window


def test_the_input_encoder_comes_first_and_reads_a_constant_speed_exactly():
    rec = recording(200.0, encoders=[input_encoder(200.0, 2.0)])
    df = extract_features(rec)
    assert df.attrs["speed"]["sources"] == {"encoder ring1": len(df)}
    np.testing.assert_allclose(df[SPEED], 200.0, rtol=1e-9)


def test_an_encoder_on_another_member_is_not_the_input_one():
    """An encoder on the sun (the output) is not the input's: the tachometer gives the speed."""
    sun = input_encoder(200.0 * HZ0["sun_hz"] / HZ0["ring1_hz"], 2.0, member="sun")
    df = quiet(extract_features, recording(200.0, encoders=[sun]))
    assert df.attrs["speed"]["sources"] == {"tachometer": len(df)}
    np.testing.assert_allclose(df[SPEED], 200.0, rtol=1 / (FS * 4 / labels_at(200.0)["carrier_hz"]))


def test_without_a_tachometer_or_encoder_the_nominal_speed_then_nan():
    # the labels' speed (what the order tracker uses, too)
    df = extract_features(recording(150.0, with_tacho=False))
    assert df.attrs["speed"]["sources"] == {"nominal": len(df)} and df.attrs["order_tracking"] == "nominal"
    np.testing.assert_array_equal(df[SPEED], 150.0)
    # a preset and --speed: the kinematics' input frequency
    kin = Kinematics.from_preset("paper_compound", speed_rad_s=150.0)
    df = extract_features(recording(150.0, with_tacho=False, labels={"source_format": "csv"}), kinematics=kin)
    np.testing.assert_allclose(df[SPEED], 150.0, rtol=1e-12)
    # no speed anywhere (--mesh-hz, --carrier-hz only): NaN, and so are the twins; the lines are still there
    lab = labels_at(150.0)
    kin = Kinematics.from_values(mesh_hz=lab["mesh_hz"], carrier_hz=lab["carrier_hz"],
                                 planet_hz=(lab["planet_long_hz"], lab["planet_short_hz"]))
    df = extract_features(recording(150.0, with_tacho=False, labels={"source_format": "csv"}), kinematics=kin)
    assert df.attrs["speed"]["sources"] == {"none": len(df)}
    assert df[SPEED].isna().all() and df["ring2.alpha_z.mesh1.w2"].isna().all()
    assert np.isfinite(df["ring2.alpha_z.mesh1"]).all()


def test_without_kinematics_the_tachometer_still_gives_the_speed():
    """No kinematics: windows of 1 s, no mesh family, but the pulses count input revolutions all the same: the
    whole revolutions between the first and the last pulse in each window, each pulse known to half a sample."""
    with pytest.warns(UserWarning, match="no kinematics"):
        df = extract_features(recording(121.0, duration=3.0, labels={}))
    assert df.attrs["speed"]["sources"] == {"tachometer": 3}
    np.testing.assert_allclose(df[SPEED], 121.0, rtol=1 / (FS * 0.9))
    with pytest.warns(UserWarning, match="no kinematics"):
        df = extract_features(recording(121.0, duration=3.0, labels={}, with_tacho=False))
    assert df.attrs["speed"]["sources"] == {"none": 3} and df[SPEED].isna().all()
    assert df.attrs["features"] == feature_names(channels=CH, families=df.attrs["families"]["computed"])


# --- the IAS twin -------------------------------------------------------------------------------------------


def test_an_ias_line_of_a_fixed_angle_fluctuation_has_a_w1_twin_constant_across_speed():
    """The sun's angle theta = Omega t + a sin(k phi), a = 1e-4 rad at carrier order k = 1: the IAS line is
    a k 2 pi carrier_hz (grows as omega), its twin a k carrier_hz / input_hz (does not move, within 1e-3)."""
    a, k = 1e-4, 1.0
    twins, raws = [], []
    for s in (80.0, 200.0, 378.0):
        lab = labels_at(s)
        kin = Kinematics.from_labels(lab)
        om_sun = 2 * np.pi * lab["sun_hz"]
        wc = 2 * np.pi * lab["carrier_hz"]
        dur = 8.5 / lab["carrier_hz"]
        th = 2 * np.pi * np.arange(int(om_sun * dur / (2 * np.pi) * LINES)) / LINES
        t = th / om_sun
        for _ in range(12):  # Newton: theta(t) = mark
            t = t - (om_sun * t + a * np.sin(k * wc * t) - th) / (om_sun + a * k * wc * np.cos(k * wc * t))
        sun = EncoderTrack(member="sun", lines_per_rev=LINES, times=t)
        win = np.column_stack([np.arange(2), np.arange(1, 3)]) * 4 / lab["carrier_hz"] + 0.01
        res = encoder_features([sun], kinematics=kin, windows=win, member_hz={"sun": lab["sun_hz"]},
                               speed_rad_s=np.full(2, s))
        raws.append(res.columns["enc.sun.ias.c1"])
        twins.append(res.columns["enc.sun.ias.c1.w1"])
        assert list(res.columns) == encoder_feature_names(encoders=["sun"], n_planet_sets=2, speed_twins=True)
    raws, twins = np.concatenate(raws), np.concatenate(twins)
    assert raws.max() / raws.min() > 4
    np.testing.assert_allclose(twins, a * k * HZ0["carrier_hz"] / HZ0["ring1_hz"], rtol=1e-3)


def test_the_ias_twin_needs_one_speed_per_window():
    sun = input_encoder(200.0, 1.0, member="sun")
    kin = Kinematics.from_labels(labels_at(200.0))
    with pytest.raises(ConfigError, match=r"speed_rad_s: got 3, expected one input speed per window \(2 values\)"):
        encoder_features([sun], kinematics=kin, windows=[[0.1, 0.3], [0.3, 0.5]], member_hz={"sun": 30.0},
                         speed_rad_s=[1.0, 2.0, 3.0])


# --- names ----------------------------------------------------------------------------------------------------


def test_the_names_match_the_columns_and_parse(sweep):
    df = sweep[121.0]
    names = feature_names(channels=CH, n_planet_sets=2)
    assert df.attrs["features"] == names and list(df.columns[-len(names):]) == names
    assert names[0] == SPEED and sum(n.endswith(".w2") for n in names) == 2 * 81
    # every line has its twin, named <line>.w2, and nothing else has one
    lines = [n for n in names if ".mesh" in n and not n.endswith((".ser", ".w2"))]
    assert [n for n in names if n.endswith(".w2")] == [f"{n}.w2" for n in lines]
    # the sensor-set parsing (detect/_sensors.py) finds the channel of a twin
    assert accel_channel("ring2.alpha_z.mesh1.sb-2c.w2") == "ring2.alpha_z"
    assert accel_channel("ring2.ax.mesh3.sb+1p2-1c.w2") == "ring2.ax"
    assert {accel_channel(n) for n in names if n.endswith(".w2")} == set(CH)
    # with encoders: the IAS twins follow each encoder's IAS columns, the TE lines have none
    dur = 2.0
    sun = input_encoder(200.0 * HZ0["sun_hz"] / HZ0["ring1_hz"], dur, member="sun")
    rec = recording(200.0, duration=dur, encoders=[input_encoder(200.0, dur), sun])
    df = quiet(extract_features, rec)
    enc = encoder_feature_names(encoders=["ring1", "sun"], n_planet_sets=2, input_name="ring1", output_name="sun",
                                speed_twins=True)
    assert df.attrs["features"] == feature_names(channels=CH, n_planet_sets=2) + enc
    assert list(df.columns[-len(df.attrs["features"]):]) == df.attrs["features"]
    w1 = [n for n in enc if n.endswith(".w1")]
    assert w1[:2] == ["enc.ring1.ias.c1.w1", "enc.ring1.ias.p.w1"] and not any(n.startswith("te.") for n in w1)
    assert {encoder_names(n) for n in w1} == {("ring1",), ("sun",)}
    assert {sensor_of(n) for n in w1} == {"encoders"}
    np.testing.assert_allclose(df["enc.sun.ias.mesh1.w1"], df["enc.sun.ias.mesh1"] / df[SPEED], rtol=1e-15)
    # the speed column is a shared feature (detect/_sensors.SHARED_FEATURES): both sensor sets take it
    # (FEATURES.md, "Speed", says why)
    assert sensor_of(SPEED) == "shared"
    assert SPEED in select_sensors(df.attrs["features"], "accel")
    assert SPEED in select_sensors(df.attrs["features"], "encoders")
