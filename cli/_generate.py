"""``planetvib generate``: a labelled dataset of simulated runs (parallel, resumable)."""
from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

from planetvib import vocab
from planetvib.cli._args import _add_accelerometer_args, _add_encoder_args
from planetvib.cli._common import (NONE_WORD, _add_jobs, _output_folder, _positive_int, _scheduler_address, _snr_db,
                                   command)
from planetvib.errors import ConfigError


def _snr_db_list(text: str) -> list[float]:
    """A comma list of SNRs in dB; ``inf`` or ``none`` for no noise."""
    return [_snr_db(x) for x in text.split(",")]


def _speed_range(text: str) -> tuple[float, float]:
    """``LO:HI`` in rad/s -> ``(LO, HI)``: the form only; the library checks
    the bounds (``DatasetSpec.speed_range_rad_s``), so both say the same."""
    parts = text.split(":")
    try:
        if len(parts) != 2:
            raise ValueError(text)
        lo, hi = (float(x) for x in parts)
    except ValueError:
        raise argparse.ArgumentTypeError(f"--speed-range must be LO:HI in rad/s with 0 < LO < HI, e.g. 100:400, "
                                         f"got {text!r}") from None
    return lo, hi


class _StoreGiven(argparse.Action):
    """Store the value and set ``<dest>_given``: a flag whose default must
    not count as the user's choice (``--speeds`` beside ``--speed-range``)."""

    def __call__(self, parser, namespace, values, option_string=None):
        setattr(namespace, self.dest, values)
        setattr(namespace, f"{self.dest}_given", True)


def add_parser(sub) -> None:
    """``generate -o DATASET`` or ``generate --resume DATASET``: its flags and help."""
    g = sub.add_parser("generate", help="generate a labelled dataset of simulated runs (parallel, resumable)",
                       formatter_class=argparse.RawDescriptionHelpFormatter,
                       description="Generate a sweep of eccentricity levels x input speeds (--speeds, or one "
                                   "drawn per run from --speed-range) x seeds (x SNRs) on a "
                                   "preset into a dataset folder (manifest.parquet + runs/*.mcap). Each seed draws "
                                   "nuisance variation (load torque, a small speed offset, per-planet spread "
                                   "around the level, eccentricity phases, noise), stored in the labels. A killed "
                                   "generation loses no finished run; --resume finishes it.",
                       epilog="examples:\n"
                              "  planetvib generate --eccentricities-um 0:80:10 --speeds 121,378 --seeds 10 "
                              "--duration 2 --snr-db 20 -o datasets/paper\n"
                              "  planetvib generate --speed-range 100:400 --seeds 20 -o datasets/speeds\n"
                              "  planetvib generate --resume datasets/paper --jobs 2\n"
                              "  planetvib generate ... --scheduler tcp://10.0.0.5:8786   (needs planetvib[dask])")
    g.add_argument("-o", "--output", metavar="DATASET", help="the dataset folder to create")
    g.add_argument("--resume", metavar="DATASET", help="finish the dataset in this folder (its own spec)")
    g.add_argument("--preset", default=vocab.DEFAULT_PRESET,
                   help=f"preset name or TOML file (default {vocab.DEFAULT_PRESET})")
    levels = vocab.DEFAULT_ECCENTRICITIES_UM
    g.add_argument("--eccentricities-um", default=",".join(f"{x:g}" for x in levels), metavar="LEVELS",
                   help="start:stop:step (stop included) or a comma list, µm "
                        f"(default {levels[0]:g}:{levels[-1]:g}:{levels[1] - levels[0]:g})")
    speeds = ",".join(f"{x:g}" for x in vocab.DEFAULT_SPEEDS_RAD_S)
    g.add_argument("--speeds", default=speeds, metavar="RAD_S", action=_StoreGiven,
                   help=f"input speeds in rad/s, a comma list or start:stop:step; every level runs at each "
                        f"(default {speeds}; or --speed-range)")
    g.add_argument("--speed-range", type=_speed_range, metavar="LO:HI",
                   help="instead of --speeds: draw each run's nominal input speed uniformly in [LO, HI] rad/s "
                        "(0 < LO < HI, e.g. 100:400), one seeded draw per run (level x SNR x seed: --seeds runs "
                        "per level), the same on --resume and unmoved by adding levels; stored as the label "
                        "speed_nominal_rad_s, around which --speed-spread still draws the run's actual speed "
                        "(speed_rad_s). 'planetvib inspect DATASET' shows the speed histogram")
    # "-1:100" is a (bad) value of --speed-range, not an unknown option: let the library say why
    g._negative_number_matcher = re.compile(r"^-\d+$|^-\d*\.\d+$|^-[\d.eE+-]*:")
    g.add_argument("--seeds", type=_positive_int("--seeds"), default=4,
                   help="seeds per level and speed, or per level with --speed-range (default 4)")
    g.add_argument("--snr-db", type=_snr_db_list, default=[20.0], metavar="DB",
                   help=f"noise SNR(s) in dB, comma list; inf or {NONE_WORD} for none (default 20)")
    g.add_argument("--duration", type=float, default=vocab.DEFAULT_DURATION_S, metavar="S",
                   help=f"recorded seconds per run (default {vocab.DEFAULT_DURATION_S:g})")
    g.add_argument("--transient", type=float, default=vocab.DEFAULT_TRANSIENT_S, metavar="S",
                   help=f"discarded seconds per run (default {vocab.DEFAULT_TRANSIENT_S:g})")
    g.add_argument("--sample-rate", type=float, default=vocab.DEFAULT_SAMPLE_RATE_HZ, metavar="HZ",
                   help=f"sample rate in Hz (default {vocab.DEFAULT_SAMPLE_RATE_HZ:g})")
    g.add_argument("--load-nm", type=float, metavar="NM", help="nominal load torque (default: the preset's)")
    g.add_argument("--load-spread", type=float, default=0.2, help="load torque drawn in nominal x (1 +- spread) (default 0.2)")
    g.add_argument("--speed-spread", type=float, default=0.02, help="speed drawn in nominal x (1 +- spread) (default 0.02)")
    g.add_argument("--planet-spread", type=float, default=0.15,
                   help="each planet's eccentricity drawn in level x (1 +- spread) (default 0.15)")
    g.add_argument("--fixed-phase", action="store_true",
                   help="keep the preset's eccentricity directions (the paper's Fig. 5) instead of random phases")
    g.add_argument("--base-seed", type=int, default=0, help="seed of all draws (default 0)")
    _add_encoder_args(g)
    _add_accelerometer_args(g)
    _add_jobs(g, "local worker processes")
    g.add_argument("--scheduler", type=_scheduler_address, metavar="tcp://HOST:PORT",
                   help="run on a dask.distributed cluster")
    g.add_argument("--quiet", action="store_true", help="no progress bar")


@command("generate")
def _cmd_generate(args) -> int:
    from planetvib.data import SPEC_FILE, DatasetSpec, generate_dataset, parse_levels

    if args.resume and args.output:
        raise ConfigError("--resume", args.resume, "either --resume DATASET or -o DATASET, not both")
    if args.resume:
        folder = Path(args.resume)
        if not (folder / SPEC_FILE).is_file():
            raise ConfigError("--resume", str(folder), f"a dataset folder (with {SPEC_FILE})")
        spec = None
    else:
        if not args.output:
            raise ConfigError("-o/--output", None, "a dataset folder to create (or --resume DATASET)")
        folder = Path(args.output)
        if args.speed_range is not None and getattr(args, "speeds_given", False):
            raise ConfigError("--speed-range", ":".join(f"{x:g}" for x in args.speed_range),
                              "either --speeds RAD_S,... or --speed-range LO:HI, not both")
        speeds = () if args.speed_range is not None else parse_levels(args.speeds, "speeds_rad_s")
        try:
            spec = DatasetSpec(preset=args.preset, eccentricities_um=parse_levels(args.eccentricities_um,
                                                                                  "eccentricities_um"),
                               speeds_rad_s=speeds, speed_range_rad_s=args.speed_range, seeds=args.seeds,
                               snr_db=args.snr_db, duration_s=args.duration, transient_s=args.transient,
                               sample_rate_hz=args.sample_rate, load_nm=args.load_nm,
                               load_spread=args.load_spread, speed_spread=args.speed_spread,
                               planet_spread=args.planet_spread, random_phase=not args.fixed_phase,
                               base_seed=args.base_seed, encoders=args.encoders, encoder_lines=args.encoder_lines,
                               encoder_clock_hz=args.encoder_clock_hz, accelerometers_deg=args.accelerometers,
                               transfer_path=args.transfer_path)
        except ConfigError as exc:
            if exc.field != "speed_range_rad_s":
                raise
            # the range as it was typed, LO:HI, not the library's (LO, HI)
            raise ConfigError(exc.field, ":".join(f"{x:g}" for x in args.speed_range), exc.expected,
                              exc.hint) from None
        _output_folder(folder, "-o/--output")
    rep = generate_dataset(folder, spec, jobs=args.jobs, scheduler=args.scheduler, progress=not args.quiet)
    print(f"{folder}: {rep.summary()}")
    if rep.failed:
        first = " ".join(str(rep.failed[0][1]).split())
        print(f"planetvib generate: error: {len(rep.failed)} of {rep.planned} runs failed (the first: {first}); "
              f"the finished runs are kept, 'planetvib generate --resume {folder}' retries the others",
              file=sys.stderr)
        return 1
    return 0
