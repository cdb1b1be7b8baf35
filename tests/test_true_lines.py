"""Issue 19: lines that stay true up to the order tracker's passband, and no line the window cannot resolve.

Analytic truth throughout: a unit sine at the mesh frequency has a mesh
line of 1, sidebands of 0 and an energy ratio of 0 (it is all regular
signal); a tone's images are not in the signal at all, so every line they
leave is an error.  The sweep reads CSV files the way the issue's report
did (``feature_table`` with ``read_options={"sample_rate": ...}``); the
other tests build recordings in memory.  Signals are 2 s long: a few
seconds for the whole module.

References: Lebold, McClintic, Campbell, Byington & Maynard (2000),
"Review of vibration analysis methods for gearbox diagnostics and
prognostics", Proc. 54th MFPT, sec. 3 (regular, residual and difference
signals: the shaft frequency and its harmonics belong to the regular
signal); Stewart (1977) (FM4 = 3 for a Gaussian difference signal);
Crochiere & Rabiner (1983), *Multirate Digital Signal Processing*
(an interpolator's images).
"""
from __future__ import annotations

import warnings

import numpy as np
import pytest
import scipy.signal

from planetvib.features import Kinematics, condition_indicators, extract_features, feature_table, order_track, tsa
from planetvib.features._tracking import PASSBAND, _sinc_table

try:  # data's public API; the reader module before it was exported
    from planetvib.data import Recording
except ImportError:  # pragma: no cover
    from planetvib.data._recording import Recording

FS = 25600.0
NYQ = FS / 2
DURATION = 2.0


def _tone_kinematics(fm: float) -> Kinematics:
    """The issue's set: carrier FM / 105, planet 3.75 FM / 105."""
    return Kinematics.from_values(mesh_hz=fm, carrier_hz=fm / 105, planet_hz=3.75 * fm / 105)


def _recording(x, path="tone.csv"):
    x = np.asarray(x, dtype=np.float64)
    return Recording(path=path, sample_rate=FS, channels=["acc"], units=["m/s^2"], samples=x[:, None],
                     tacho=None, tacho_rate=None, labels={})


def _quiet(fn, *args, **kwargs):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        out = fn(*args, **kwargs)
    return out, [str(w.message) for w in caught]


# --- the tone sweep ------------------------------------------------------------------------------


SWEEP = (0.3, 0.8, 0.9)


@pytest.fixture(scope="session")
def sweep(tmp_path_factory):
    """{fraction of Nyquist: (table, report)} for a unit sine at the mesh frequency, read from CSV."""
    folder = tmp_path_factory.mktemp("sweep")
    t = np.arange(int(DURATION * FS)) / FS
    out = {}
    for r in SWEEP + (0.95,):
        fm = r * NYQ
        path = folder / f"tone_{r}.csv"
        np.savetxt(path, np.sin(2 * np.pi * fm * t)[:, None], header="acc", comments="", fmt="%.9g")
        out[r] = _quiet(feature_table, [path], progress=False, read_options={"sample_rate": FS},
                        kinematics=_tone_kinematics(fm))[0]
    return out


@pytest.mark.parametrize("r", SWEEP)
def test_a_unit_mesh_tone_reads_1_and_er_0_up_to_the_passband(sweep, r):
    """Issue 19's table: 0.954 / 0.785 at 0.8 / 0.9 of Nyquist and ER up to 0.05 before; now within 1 %
    and ER below 0.01 (measured: within 0.05 %, ER < 1e-4)."""
    df, rep = sweep[r]
    np.testing.assert_allclose(df["acc.mesh1"], 1.0, rtol=0.01)
    assert np.all(df["acc.er"] < 0.01)
    # every sideband of the first harmonic that lies in the passband reads 0 (truth), not an image
    for col in [c for c in df.columns if c.startswith("acc.mesh1.sb")]:
        v = df[col].to_numpy()
        assert np.all(np.isnan(v)) or np.all(v < 1e-3), col


def test_a_line_above_the_passband_is_nan_with_its_reason_not_an_attenuated_value(sweep):
    """At 0.95 of Nyquist the mesh line read 0.636 and ER 0.434; the tracker passes that band only in
    part, so the line is NaN and the report says why; the TSA cannot hold the mesh there either."""
    df, rep = sweep[0.95]
    assert df["acc.mesh1"].isna().all()
    fams = rep.families_of(df["file"].iloc[0])
    assert "passband" in fams["nan"]["mesh1"]
    assert "tsa" in fams["skipped"]
    assert "acc.er" not in df.columns or df["acc.er"].isna().all()


def test_lines_inside_the_passband_are_reported_and_above_it_nan(sweep):
    # 0.9 of Nyquist is the passband's edge: the mesh line is in, its upper sidebands are out
    df, rep = sweep[0.9]
    fams = rep.families_of(df["file"].iloc[0])
    assert "mesh1" not in fams["nan"]
    assert df["acc.mesh1.sb+1c"].isna().all() and "passband" in fams["nan"]["mesh1.sb+1c"]
    assert df["acc.mesh1.sb-1c"].notna().all()


# --- the tracker itself: passband, images, an independent resampler ------------------------------


def test_the_kernel_passband_and_stopband_as_stated():
    """The tabulated kernel's continuous response (its samples at 64 phases, piecewise linear): within
    0.1 % up to 0.9 of the original Nyquist frequency, 60 dB down from 0.55 of the sample rate."""
    table, slope = _sinc_table()
    phases, taps = table.shape
    # h at offsets j / phases - taps / 2, j = 0 .. taps * phases: row l, tap k is offset l / phases + taps/2 - 1 - k
    h = np.concatenate([table[:, k] for k in range(taps - 1, -1, -1)] + [[0.0]])
    nf = 1 << 20
    H = np.abs(np.fft.rfft(h, nf)) / phases
    f = np.fft.rfftfreq(nf, 1.0 / phases)  # in units of the original sample rate
    assert np.max(np.abs(H[f <= PASSBAND / 2] - 1.0)) < 1e-3
    assert 20 * np.log10(np.max(H[f >= 1 - PASSBAND / 2])) < -60


@pytest.mark.parametrize("f_nyq", [0.1, 0.5, 0.9])
@pytest.mark.parametrize("spr_ratio", [1.0, 225 / 221])
def test_order_tracking_keeps_a_tone_within_0_2_percent_at_any_resampling_ratio(f_nyq, spr_ratio):
    """Ratio 1 (angular rate = sample rate: every image folds onto the line at one phase) and 225/221
    (the phases sweep): the line's amplitude within 0.2 % either way."""
    fc = FS / 221 if spr_ratio != 1.0 else FS / 200
    order = round(f_nyq * NYQ / fc)
    t = np.arange(int(0.5 * FS)) / FS
    x = np.cos(2 * np.pi * order * fc * t + 0.7)
    kin = Kinematics.from_values(mesh_hz=order * fc, carrier_hz=fc)
    tr = order_track(x, sample_rate=FS, kinematics=kin)
    assert tr.samples_per_rev == (200 if spr_ratio == 1.0 else 225)
    T = tsa(tr.signal[0], samples_per_rev=tr.samples_per_rev)
    amp = np.abs(np.fft.rfft(T))[order] * 2 / T.size
    np.testing.assert_allclose(amp, 1.0, rtol=2e-3)


def test_a_tone_at_0_95_of_nyquist_leaves_no_synchronous_line_above_minus_60_db():
    """Carrier fs / 221, so that the images of a tone at order 105 (0.95 of Nyquist) land on whole orders
    once resampled at 225 per revolution (fs + f at 101, 2 fs + f at 97, 3 fs + f at 93, ...): the TSA
    and the features below the passband hold nothing of them 60 dB under the tone.  The tracker before
    issue 19 left the 2 fs + f image at order 97 at -43 dB; this one leaves -85 dB."""
    fc = FS / 221
    t = np.arange(int(DURATION * FS)) / FS
    x = np.cos(2 * np.pi * 30 * fc * t) + np.cos(2 * np.pi * 105 * fc * t + 0.3)
    kin = Kinematics.from_values(mesh_hz=30 * fc, carrier_hz=fc, planet_hz=3.75 * fc)
    tr = order_track(x, sample_rate=FS, kinematics=kin)
    assert tr.samples_per_rev == 225 and 99 < tr.passband_order < 100
    T = tsa(tr.signal[0], samples_per_rev=225)
    amp = np.abs(np.fft.rfft(T)) * 2 / T.size
    orders = np.arange(amp.size)
    band = (orders >= 1) & (orders <= tr.passband_order) & ~np.isin(orders, [30, 60, 90])
    assert 20 * np.log10(amp[band].max()) < -60
    df, _ = _quiet(extract_features, _recording(x), kinematics=kin)
    np.testing.assert_allclose(df["acc.mesh1"], 1.0, rtol=1e-3)
    assert np.all(df["acc.er"] < 1e-3)
    for col in [c for c in df.columns if ".sb" in c and not c.endswith(".ser")]:
        v = df[col].to_numpy()
        assert np.all(np.isnan(v)) or np.all(v < 1e-3), col


def test_order_tracking_agrees_with_scipy_resample_poly():
    """An independent resampler (scipy.signal.resample_poly, a Kaiser-windowed polyphase filter) on band
    -limited noise (content below 0.4 of the sample rate), at 5/4 of the rate: the two agree within 1e-3
    of the signal's RMS (both are -60 dB class interpolators)."""
    rng = np.random.default_rng(19)
    n = int(FS)
    sos = scipy.signal.butter(12, 0.35 * FS, fs=FS, output="sos")
    x = scipy.signal.sosfiltfilt(sos, rng.standard_normal(n + 4000))[2000:-2000]
    fc = FS / 256  # 320 samples per revolution: 5/4 of the sample rate
    kin = Kinematics.from_values(mesh_hz=40 * fc, carrier_hz=fc)
    tr = order_track(x, sample_rate=FS, kinematics=kin, samples_per_rev=320)
    ref = scipy.signal.resample_poly(x, 5, 4, window=("kaiser", 8.0))
    m = tr.signal.shape[1]
    inner = slice(200, m - 200)  # away from the ends, where the two extend the signal differently
    err = tr.signal[0, inner] - ref[:m][inner]
    assert np.sqrt(np.mean(err ** 2)) < 1e-3 * np.sqrt(np.mean(x ** 2))


# --- a line the window cannot resolve --------------------------------------------------------------


@pytest.fixture(scope="session")
def unresolvable():
    """Issue 19: carrier 61 Hz, planet 7.77 Hz (0.13 orders: half a bin of a 4-revolution window), a unit
    sine at the mesh frequency (order 105).  Before, mesh1 read 31,750 or 40,077."""
    fc, fp = 61.0, 7.77
    kin = Kinematics.from_values(mesh_hz=105 * fc, carrier_hz=fc, planet_hz=fp)
    t = np.arange(int(DURATION * FS)) / FS
    rec = _recording(np.sin(2 * np.pi * 105 * fc * t))
    return kin, rec, _quiet(extract_features, rec, kinematics=kin)


def test_an_unresolvable_sideband_gives_nan_and_a_reason_naming_window_revs(unresolvable):
    _, _, (df, messages) = unresolvable
    assert df["acc.mesh1"].isna().all()
    reasons = df.attrs["families"]["nan"]
    assert "window_revs=" in reasons["mesh1"] and "4 carrier revolutions" in reasons["mesh1"]
    assert any("cannot separate" in m and "window_revs=" in m for m in messages)


def test_an_unresolvable_case_never_gives_a_finite_wrong_value(unresolvable):
    # truth: mesh1 = 1, every other line 0; whatever the fit reports is within 1e-3 of it
    _, _, (df, _) = unresolvable
    for col in [c for c in df.columns if c.startswith("acc.mesh") and not c.endswith(".ser")]:
        v = df[col].to_numpy()
        truth = 1.0 if col == "acc.mesh1" else 0.0
        finite = np.isfinite(v)
        np.testing.assert_allclose(v[finite], truth, atol=1e-3, err_msg=col)
    assert np.isfinite(df["acc.mesh1.sb-3c"]).all()  # lines the window does resolve are still reported


def test_longer_windows_resolve_the_same_lines(unresolvable):
    kin, rec, _ = unresolvable
    df, _ = _quiet(extract_features, rec, kinematics=kin, window_revs=16)
    np.testing.assert_allclose(df["acc.mesh1"], 1.0, rtol=1e-3)
    assert np.all(df["acc.mesh1.sb+1p"] < 1e-3)
    assert "mesh1" not in df.attrs["families"].get("nan", {})


# --- the regular signal holds the shaft orders (Lebold et al. 2000) ----------------------------------


@pytest.fixture(scope="session")
def shaft_tsa():
    """A TSA of 2^15 samples: 1x and 2x carrier orders (amplitudes 2 and 1), a mesh tone at order 105 with
    first-order sidebands, and a Gaussian residual of standard deviation 0.1."""
    n = 1 << 15
    k = np.arange(n)
    rng = np.random.default_rng(2000)
    ph = lambda o: 2 * np.pi * o * k / n  # noqa: E731
    regular = 2.0 * np.cos(ph(1)) + 1.0 * np.cos(ph(2) + 1.0) + np.cos(ph(105)) + 0.2 * np.cos(ph(104) + 0.5)
    return regular, rng.standard_normal(n) * 0.1


def test_fm4_of_a_gaussian_difference_signal_is_3_with_shaft_orders_present(shaft_tsa):
    """Issue 19: with the shaft orders left in the difference signal FM4 read 2.03 where the definition
    gives 3, and ER 0.77 where it gives 0.09."""
    regular, noise = shaft_tsa
    ci = condition_indicators(regular + noise, mesh_order=105)
    assert abs(ci["fm4"] - 3.0) < 0.1
    assert abs(ci["m6a"] - 15.0) < 2.0
    # ER = RMS(d) / RMS(regular): the noise less the ~9 bins the regular signal takes of it
    er = noise.std() / regular.std()
    np.testing.assert_allclose(ci["er"], er, rtol=0.02)
    # the convention without shaft orders (shaft_orders=0) is what the issue measured
    old = condition_indicators(regular + noise, mesh_order=105, shaft_orders=0)
    assert old["fm4"] < 2.2 and old["er"] > 0.5


def test_fm4_and_er_of_a_band_limited_impulse_with_the_13th_and_14th_mesh_harmonics():
    """Issue 19: on a band-limited impulse with mesh harmonics up to the 14th the table's FM4 was 75 % low
    and ER 48 % high.  Carrier 7.5 Hz, mesh order 105: harmonics 1..14 (the 14th at 0.86 of Nyquist) and
    an impulse of equal cosines at every other order up to 1499 (0.88 of Nyquist).  The analytic values
    are the definitions evaluated on the TSA's own grid: FM4 2452.3, ER 0.1019."""
    fc, m = 7.5, 105
    t = np.arange(int(2.2 * FS)) / FS
    th = 2 * np.pi * fc * t
    regular = {0, 1, 2, 3} | {h * m + d for h in range(1, 15) for d in (-1, 0, 1)}
    impulse = [k for k in range(4, 1500) if k not in regular]
    x = sum(np.cos(h * m * th + 0.3 * h) for h in range(1, 15)) + 0.01 * _cosine_sum(th, impulse)
    df, _ = _quiet(extract_features, _recording(x), kinematics=Kinematics.from_values(mesh_hz=m * fc, carrier_hz=fc))
    spr = df.attrs["windows"]["samples_per_rev"]
    g = 2 * np.pi * np.arange(spr) / spr
    d = 0.01 * sum(np.cos(k * g) for k in impulse)  # the plain sum here: a check on _cosine_sum too
    d -= d.mean()
    reg = sum(np.cos(h * m * g + 0.3 * h) for h in range(1, 15))
    fm4 = np.mean(d ** 4) / np.mean(d ** 2) ** 2
    er = np.sqrt(np.mean(d ** 2) / np.mean((reg - reg.mean()) ** 2))
    assert fm4 == pytest.approx(2452.3, rel=1e-4) and er == pytest.approx(0.1019, rel=1e-3)
    np.testing.assert_allclose(df["acc.fm4"], fm4, rtol=1e-3)
    np.testing.assert_allclose(df["acc.er"], er, rtol=1e-3)


def _cosine_sum(theta, orders):
    """sum of cos(k theta) over the given orders (a run 4..1499 less a few): the Dirichlet kernel's closed form
    sum_{k=a..b} cos(k theta) = (sin((b + 1/2) theta) - sin((a - 1/2) theta)) / (2 sin(theta / 2)), less the
    orders left out (a few thousand times faster than the plain sum over 56,000 samples)."""
    a, b = min(orders), max(orders)
    left_out = sorted(set(range(a, b + 1)) - set(orders))
    half = np.sin(theta / 2)
    on = np.abs(half) < 1e-9
    with np.errstate(divide="ignore", invalid="ignore"):
        run = (np.sin((b + 0.5) * theta) - np.sin((a - 0.5) * theta)) / (2 * half)
    run = np.where(on, b - a + 1.0, run)
    return run - sum(np.cos(k * theta) for k in left_out)
