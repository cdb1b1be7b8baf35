"""Spectra of a positioned accelerometer with and without the transfer path (issue 16).

One noise-free run of the paper preset (121 rad/s by default, 4 s, every
planet at ``--ecc-um``, the preset's eccentricity directions), recorded by
an accelerometer at ``--angle`` degrees on ring 2's rim
(``planetvib.sim._accelerometer``): its tangential channel with the
default transfer path (``planet-pass``) and with ``none`` (the rim's
rigid-body kinematics).  Plotted: both amplitude spectra around the ring-2
mesh frequency ``f_m`` with the planet-pass lines ``f_m + k N f_c`` marked
(``N`` planets on ring 2, ``f_c`` the carrier frequency), and printed:
each line's amplitude and the envelope's planet-pass component.

McFadden & Smith (1985, Proc. IMechE C 199(1):65-70): with ``N`` equally
spaced planets and a ring of ``Z_r`` teeth, a transducer that hears each
planet through a window of its angle receives only the lines
``f_m + k f_c`` with ``k + Z_r = 0 (mod N)`` from the planets' meshing
(the planets' phases cancel the others).  Ring 2 has ``Z_r = 105 = 35 N``:
the meshes are in phase, the predicted dominant line is the mesh line
itself, with sidebands at ``k N f_c`` only, symmetric for a window that is
symmetric in the planet's angle.  For this module's Hann window of
half-width ``pi / N`` the sum of the planets' windows is ``(1 + cos N
(psi - theta)) / 2``: the sidebands at ``+-N f_c`` are half the mesh line
(-6 dB), and none further out.

Run::

    python bench/positioned_spectrum.py [--speed 121] [--ecc-um 0,30] [--angle 0] [--duration 4] \\
        [--out docs/positioned_spectrum.png]
"""
from __future__ import annotations

import argparse

import numpy as np


def spectrum(x: np.ndarray, fs: float) -> tuple[np.ndarray, np.ndarray]:
    """One-sided amplitude spectrum (a sinusoid reads its peak amplitude), Hann window: the package's own."""
    from planetvib._signal import amplitude_spectrum
    return amplitude_spectrum(x, sample_rate=fs)


def line(f: np.ndarray, a: np.ndarray, f0: float, half: float) -> float:
    """The largest amplitude within ``f0 +- half`` Hz."""
    sel = np.abs(f - f0) <= half
    return float(a[sel].max()) if sel.any() else float("nan")


def envelope_ratio(x: np.ndarray, fs: float, f_m: float, f_pp: float) -> float:
    """The planet-pass component of the mesh line's envelope over the envelope's mean.

    Band-pass ``f_m +- 1.5 f_pp`` (an ideal FFT filter), Hilbert envelope,
    its amplitude at ``f_pp`` divided by its mean (the modulation index)."""
    import scipy.signal
    X = np.fft.rfft(x - x.mean())
    f = np.fft.rfftfreq(len(x), 1.0 / fs)
    X[np.abs(f - f_m) > 1.5 * f_pp] = 0.0
    env = np.abs(scipy.signal.hilbert(np.fft.irfft(X, len(x))))
    fe, ae = spectrum(env, fs)
    return line(fe, ae, f_pp, 0.5 * f_pp / 3) / float(env.mean())


def analyse(system, args, ecc: float):
    """Simulate one level with and without the path; print its lines; return what the plot needs."""
    from planetvib.sim import Scenario, simulate
    from planetvib.sim._accelerometer import ring_meshes

    runs = {}
    for path in ("planet-pass", "none"):
        sc = Scenario(speed_rad_s=args.speed, eccentricity_um=ecc, duration_s=args.duration, encoders=(),
                      accelerometers_deg=(args.angle,), transfer_path=path)
        runs[path] = simulate(sc, system=system)
    res = runs["planet-pass"]
    fs = res.sample_rate
    f_c = res.labels["carrier_hz"]
    n = len(ring_meshes(system, system.body_index("ring2")))
    f_m = res.labels["mesh_hz"]
    f_pp = n * f_c
    name = f"ring2.tan{args.angle}"
    print(f"{args.speed:g} rad/s, {ecc:g} µm, {name}: f_m {f_m:.2f} Hz, f_c {f_c:.3f} Hz, N f_c {f_pp:.2f} Hz")
    print(f"{'line':>12s} {'Hz':>9s} " + " ".join(f"{p:>12s}" for p in runs) + "  (m/s^2, peak)")
    spectra = {p: spectrum(r.channel(name), fs) for p, r in runs.items()}
    # the same integration with and without the path: their difference is the path's share exactly
    path_alone = spectrum(runs["planet-pass"].channel(name) - runs["none"].channel(name), fs)
    half = 0.3 * f_c
    print(f"{'':>12s} {'':>9s} " + " ".join(f"{'':>12s}" for p in runs) + f" {'path alone':>12s} {'/ f_m line':>10s}")
    ref = line(*path_alone, f_m, half)
    for k in range(-2 * n, 2 * n + 1):              # carrier orders about the mesh line
        f0 = f_m + k * f_c
        vals = [line(*spectra[p], f0, half) for p in runs] + [line(*path_alone, f0, half)]
        tag = "f_m" if k == 0 else (f"f_m{k // n:+d}N f_c" if k % n == 0 else f"f_m{k:+d} f_c")
        print(f"{tag:>12s} {f0:9.2f} " + " ".join(f"{v:12.4g}" for v in vals) + f" {vals[-1] / ref:10.3f}")
    print("McFadden & Smith, path alone: lines only at f_m + k N f_c, the mesh line dominant; for this window "
          "alone +-N f_c at 0.5 of it, nothing further out (the projection on the sensor's axis widens it)")
    for p, r in runs.items():
        print(f"envelope planet-pass / mean, {p:12s}: {envelope_ratio(r.channel(name), fs, f_m, f_pp):.3f}")
    return ecc, spectra, f_m, f_pp


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--speed", type=float, default=121.0, help="input speed, rad/s")
    ap.add_argument("--ecc-um", default="0,30", help="eccentricity of every planet, µm, one panel each (comma list)")
    ap.add_argument("--angle", type=int, default=0, help="accelerometer angle, deg")
    ap.add_argument("--duration", type=float, default=4.0, help="recorded s")
    ap.add_argument("--out", default="docs/positioned_spectrum.png")
    args = ap.parse_args(argv)
    from planetvib.sim import load_preset

    system = load_preset("paper_compound")
    levels = [float(x) for x in args.ecc_um.split(",")]
    panels = [analyse(system, args, ecc) for ecc in levels]

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(len(panels), 1, figsize=(8, 3.4 * len(panels)), squeeze=False)
    for ax, (ecc, spectra, f_m, f_pp) in zip(axes[:, 0], panels):
        for p, style in (("planet-pass", "-"), ("none", "--")):
            f, a = spectra[p]
            sel = np.abs(f - f_m) <= 4.5 * f_pp
            ax.semilogy(f[sel], a[sel], style, lw=1.0, label=f"transfer path: {p}")
        for k in range(-4, 5):
            ax.axvline(f_m + k * f_pp, color="0.6", lw=0.6, zorder=0)
        ax.set_ylabel(f"ring2.tan{args.angle}, m/s² (peak)")
        ax.set_title(f"{ecc:g} µm on every planet, {args.speed:g} rad/s, accelerometer at {args.angle}° on ring 2",
                     fontsize=10)
        ax.legend(loc="upper right", fontsize=8)
    axes[-1, 0].set_xlabel("frequency, Hz (grey: f_m + k N f_c, the planet-pass lines; N = 3, Z_r = 105)")
    fig.tight_layout()
    fig.savefig(args.out, dpi=120)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
