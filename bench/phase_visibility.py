"""What ring 2 and each shaft encoder see of each cyclic eccentricity pattern of a planet set.

For each speed and planet set, noise-free runs with ``--amp-um`` on the
set's three planets (the other set at 0 µm) in three patterns
(``planetvib.sim.planet_set_patterns``): sequential index +1 and -1, and in
phase (index 0, every planet eccentric the same way relative to its radial
line), each minus a run without eccentricity.  Printed per channel: the RMS
of that difference over the whole record, and the power in the
eccentricity lines (mesh harmonics 1-3, their planet sidebands +-1 and
those moved by +-1 carrier order, as the features name them), read from
one Hann-windowed FFT of the record.  A last column checks superposition:
the in-phase plus index +1 run against the sum of the two.

The encoders (the scenario's defaults: one on the input member, one on the
output member, 1024 lines, 80 MHz counter, the same disc errors in every
run, since they are drawn from the seed) are read as a user would: the
transmission error between them (µrad of output angle, uniform in carrier
angle) and each encoder's elapsed-time IAS (rad/s), each minus the run
without eccentricity (``planetvib.app.visibility``, which the demo's report
uses too), as an RMS over the record and in dB against the sequential
pattern (index +1).

Measured: the in-phase pattern leaves ax and ay at exactly zero (1e-10 of
a sequential pattern's RMS, rounding) and reaches alpha_z 41-48 dB below a
sequential pattern at 121 rad/s with 15 µm (4 s runs), 37-43 dB below with
30, 50 and 70 µm (``--duration 2 --amp-um 30`` ...), and 21-22 dB below at
378 rad/s with 15 µm.  Superposition holds within 2 % at 15 µm and 121
rad/s, 11-14 % at 378 rad/s, and fails from 30 µm on (0.2-0.3 at 30 µm,
0.9-1.4 at 50-70 µm), where contact is lost.  Nothing here is timed.

Run::

    python bench/phase_visibility.py [--speeds 121,378] [--amp-um 15] [--duration 4]
"""
from __future__ import annotations

import argparse

import numpy as np

from planetvib.app import visibility
from planetvib.sim import Scenario, in_phase_share, load_preset, planet_set_members, simulate


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--speeds", default="121,378", help="input speeds, rad/s")
    ap.add_argument("--amp-um", type=float, default=15.0, help="eccentricity of each planet of the set, µm")
    ap.add_argument("--duration", type=float, default=4.0, help="recorded seconds per run")
    a = ap.parse_args()
    system = load_preset("paper_compound")
    planets = list(system.planets)
    psi = np.array([system.bodies[p].angle for p in planets])
    sets = planet_set_members(system)

    for speed in (float(s) for s in a.speeds.split(",")):
        def run(ecc_um, phase_rad):
            sc = Scenario(speed_rad_s=speed, eccentricity_um=float(max(ecc_um)),
                          planet_eccentricity_um=tuple(float(v) for v in ecc_um),
                          planet_phase_deg=tuple(float(v) for v in np.degrees(phase_rad) % 360.0),
                          duration_s=a.duration, transient_s=0.3, snr_db=float("inf"), seed=1)
            s = simulate(sc, system=system)
            return s.samples.astype(float), s.labels, s.sample_rate, s

        x0, lab, fs, sim0 = run(np.zeros(len(planets)), np.zeros(len(planets)))
        n = len(x0)
        w = np.hanning(n)
        print(f"\n{speed:g} rad/s, {a.amp_um:g} µm per planet, {a.duration:g} s")
        print("  set    pattern      RMS of the difference (alpha_z, ax, ay)   line power (alpha_z, ax, ay)"
              "   vs sequential")
        for set_name, members in sets.items():
            p_hz = lab[f"planet_{set_name}_hz"]
            freqs = [h * lab["mesh_hz"] + sb * p_hz + c * lab["carrier_hz"]
                     for h in (1, 2, 3) for sb in (-1, 1) for c in (-1, 0, 1)]
            bins = np.rint(np.array(freqs) * n / fs).astype(int)

            def lines(x):
                X = np.fft.rfft((x - x.mean(axis=0)) * w[:, None], axis=0) * 2.0 / w.sum()
                return X[bins]

            rank = np.empty(len(planets), dtype=int)
            rank[members] = np.arange(len(members))
            diffs = {}
            enc_diffs = {}
            for name, k in (("index +1", 1), ("index -1", -1), ("in phase", 0)):
                ecc = np.zeros(len(planets))
                ecc[members] = a.amp_um
                ph = psi + 0.4 + 2 * np.pi * k * rank / len(members)   # D_k pattern relative to the radial lines
                if k == 0:
                    assert np.isclose(in_phase_share(system, ecc * 1e-6, ph)[list(sets).index(set_name)], 1.0)
                x, _, _, sim = run(ecc, ph)
                diffs[name] = (x - x0, ph)
                enc_diffs[name] = {k: v["rms_difference"] for k, v in visibility(sim, sim0).items()
                                   if k.startswith(("enc.", "te."))}
            ref = np.sum(np.abs(lines(diffs["index +1"][0])) ** 2)
            for name, (d, _) in diffs.items():
                rms = np.sqrt(np.mean(d ** 2, axis=0))
                lp = np.sum(np.abs(lines(d)) ** 2, axis=0)
                print(f"  {set_name:6s} {name:10s}  {np.array2string(rms, precision=3, floatmode='maxprec'):40s}"
                      f"  {np.array2string(lp, precision=4, floatmode='maxprec'):30s}"
                      f"  {10 * np.log10(max(lp.sum(), 1e-300) / ref):+6.1f} dB")
            for key in enc_diffs["index +1"]:
                unit = "µrad" if key.startswith("te.") else "rad/s"
                ref_e = enc_diffs["index +1"][key]
                row = "  ".join(f"{name} {enc_diffs[name][key]:9.3g} {unit} "
                                f"({20 * np.log10(max(enc_diffs[name][key], 1e-300) / ref_e):+5.1f} dB)"
                                for name in diffs)
                print(f"  {set_name:6s} {key:18s} RMS of the difference: {row}")
            # superposition: in phase + index +1 together against the sum of the two
            ecc = np.zeros(len(planets))
            zsum = np.zeros(len(planets), complex)
            for name in ("in phase", "index +1"):
                zsum[members] += a.amp_um * np.exp(1j * diffs[name][1][members])
            ecc[members] = np.abs(zsum[members])
            xs, _, _, _ = run(ecc, np.angle(zsum))
            both = lines(xs - x0)
            summed = lines(diffs["in phase"][0]) + lines(diffs["index +1"][0])
            err = np.linalg.norm(both - summed) / np.linalg.norm(both)
            print(f"  {set_name:6s} superposition error of the lines (in phase + index +1): {err:.3f}")


if __name__ == "__main__":
    main()
