"""``planetvib simulate``: one run, simulated and written as an MCAP recording."""
from __future__ import annotations

import argparse
import math

from planetvib import vocab
from planetvib.cli._args import _add_accelerometer_args, _add_encoder_args
from planetvib.cli._common import NONE_WORD, _check_output, _positive_int, _snr_db, command
from planetvib.errors import ConfigError


def add_parser(sub) -> None:
    """``simulate -o FILE.mcap``: its flags and help."""
    sm = sub.add_parser("simulate", help="simulate one run and write it as an MCAP recording",
                        formatter_class=argparse.RawDescriptionHelpFormatter,
                        description="Simulate the vibration of the preset's sensor member (ring gear 2 for "
                                    "paper_compound) with eccentric planets, pass it through the sensor model "
                                    "(anti-alias decimation, noise, tachometer) and write an MCAP recording.",
                        epilog="examples:\n"
                               "  planetvib simulate --speed 121 --eccentricity-um 40 -o run.mcap\n"
                               "  planetvib simulate --planet-eccentricity-um 1=40,2=0,3=0,4=0,5=0,6=0 "
                               "--snr-db 20 -o p1.mcap")
    sm.add_argument("--preset", default=vocab.DEFAULT_PRESET,
                    help=f"preset name or TOML file (default {vocab.DEFAULT_PRESET})")
    sm.add_argument("--planets", type=_positive_int("--planets"), help="number of planets per set")
    sm.add_argument("--speed", type=float, default=vocab.DEFAULT_SPEED_RAD_S, metavar="RAD_S",
                    help=f"input member speed in rad/s (default {vocab.DEFAULT_SPEED_RAD_S:g}, the paper's lower speed)")
    sm.add_argument("--load-nm", type=float, metavar="NM", help="output load torque in N m (default: the preset's)")
    sm.add_argument("--eccentricity-um", type=float, default=0.0, metavar="UM",
                    help="eccentricity of every planet in µm (default 0)")
    sm.add_argument("--planet-eccentricity-um", metavar="I=UM,...",
                    help="per-planet eccentricity in µm, by planet number (1-based, preset order) or name, "
                         "e.g. 1=40,2=0 or p1=40; planets not named take --eccentricity-um")
    sm.add_argument("--planet-phase-deg", metavar="I=DEG,...",
                    help="per-planet initial angle of the eccentricity vector (carrier frame, deg); "
                         "default: the preset's directions (the paper's Fig. 5)")
    sm.add_argument("--duration", type=float, default=vocab.DEFAULT_DURATION_S, metavar="S",
                    help=f"recorded duration in s (default {vocab.DEFAULT_DURATION_S:g})")
    sm.add_argument("--transient", type=float, default=vocab.DEFAULT_TRANSIENT_S, metavar="S",
                    help=f"simulated and discarded before recording, s (default {vocab.DEFAULT_TRANSIENT_S:g})")
    sm.add_argument("--sample-rate", type=float, default=vocab.DEFAULT_SAMPLE_RATE_HZ, metavar="HZ",
                    help=f"sample rate in Hz (default {vocab.DEFAULT_SAMPLE_RATE_HZ:g})")
    sm.add_argument("--snr-db", type=_snr_db, default=vocab.NO_NOISE_SNR_DB, metavar="DB",
                    help=f"measurement noise as SNR in dB; inf or {NONE_WORD} (default) for none")
    sm.add_argument("--seed", type=int, default=0, help="noise seed (default 0)")
    sm.add_argument("--steps-per-sample", type=_positive_int("--steps-per-sample"),
                    help="integrator steps per output sample (default: chosen from the highest natural frequency)")
    _add_encoder_args(sm)
    _add_accelerometer_args(sm)
    sm.add_argument("-o", "--output", required=True, metavar="FILE.mcap", help="the recording to write")
    sm.add_argument("--quiet", action="store_true", help="no progress bar")


def _parse_planet_map(text: str, option: str, names: list[str]) -> dict[int, float]:
    """'1=40,p2=0' -> {0: 40.0, 1: 0.0} (planet index -> value)."""
    out = {}
    for item in text.split(","):
        item = item.strip()
        if not item:
            continue
        if "=" not in item:
            raise ConfigError(option, item, "PLANET=VALUE pairs separated by commas (e.g. 1=40,2=0)")
        key, val = item.split("=", 1)
        key = key.strip()
        if key.isdigit():
            idx = int(key) - 1
            if not 0 <= idx < len(names):
                raise ConfigError(option, key, f"a planet number 1..{len(names)} or a name ({', '.join(names)})")
        elif key in names:
            idx = names.index(key)
        else:
            raise ConfigError(option, key, f"a planet number 1..{len(names)} or a name ({', '.join(names)})")
        try:
            out[idx] = float(val)
        except ValueError:
            raise ConfigError(option, val, "a number") from None
    return out


@command("simulate")
def _cmd_simulate(args) -> int:
    from planetvib.data import write_recording
    from planetvib.sim import Scenario, load_preset, simulate

    kw = {"planets": args.planets} if args.planets else {}
    system = load_preset(args.preset, **kw)
    names = [system.bodies[i].name for i in system.planets]
    ecc = None
    if args.planet_eccentricity_um:
        m = _parse_planet_map(args.planet_eccentricity_um, "--planet-eccentricity-um", names)
        ecc = tuple(m.get(i, args.eccentricity_um) for i in range(len(names)))
    phase = None
    if args.planet_phase_deg:
        m = _parse_planet_map(args.planet_phase_deg, "--planet-phase-deg", names)
        default = [math.degrees(system.eccentricity_direction(i)) for i in system.planets]
        phase = tuple(m.get(i, default[i]) for i in range(len(names)))
    out = _check_output(args.output, "--output")
    if out.suffix.lower() != ".mcap":
        raise ConfigError("--output", str(out), "a file name ending in .mcap")
    sc = Scenario(preset=args.preset, planets=args.planets, speed_rad_s=args.speed, load_nm=args.load_nm,
                  eccentricity_um=args.eccentricity_um, planet_eccentricity_um=ecc, planet_phase_deg=phase,
                  duration_s=args.duration, transient_s=args.transient, sample_rate_hz=args.sample_rate,
                  snr_db=args.snr_db, seed=args.seed, steps_per_sample=args.steps_per_sample,
                  encoders=args.encoders, encoder_lines=args.encoder_lines, encoder_clock_hz=args.encoder_clock_hz,
                  accelerometers_deg=args.accelerometers, transfer_path=args.transfer_path)
    res = simulate(sc, system=system, progress=not args.quiet)
    write_recording(out, samples=res.samples, sample_rate=res.sample_rate, channels=res.channels, units=res.units,
                    labels=res.labels, scenario_json=sc.to_json(), tacho=res.tacho, encoders=res.encoders)
    rt = (sc.duration_s + sc.transient_s) / max(res.raw.wall_s, 1e-9)
    print(f"wrote {out}: {res.samples.shape[0]} samples x {len(res.channels)} channels at {res.sample_rate:g} Hz "
          f"({sc.duration_s:g} s), run {sc.hash}; integrator {res.steps_per_sample} steps/sample "
          f"(dt {res.raw.dt * 1e6:.3f} µs), {rt:.2f}x real time")
    return 0
