"""What every command of ``planetvib`` shares: the registry of handlers
(:func:`command`, :data:`COMMANDS`), the parser class that reports errors in
planetvib's one-line form, the argument types more than one command takes,
the worker count (:func:`free_cores`) and the checks of an output path made
before any work.
"""
from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path
from typing import Callable

from planetvib import vocab
from planetvib.errors import ConfigError

EXIT_USAGE = 2

#: command name -> its handler, ``handler(args) -> exit status``; filled by :func:`command`
COMMANDS: dict[str, Callable] = {}


def command(name: str):
    """Register the decorated function as the handler of ``planetvib NAME``."""
    def deco(fn):
        COMMANDS[name] = fn
        return fn
    return deco


class _Parser(argparse.ArgumentParser):
    """argparse that reports errors in planetvib's one-line form."""

    def error(self, message):  # pragma: no cover - exercised through the CLI tests
        self.print_usage(sys.stderr)
        # the top-level parser reports unknown arguments of every command as itself
        name = " ".join(["planetvib"] + self.prog.split()[1:][-1:])
        self.exit(EXIT_USAGE, f"{name}: error: {message}\n")


def _positive_int(name):
    def conv(text):
        try:
            v = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} must be an integer, got {text!r}") from None
        if v < 1:
            raise argparse.ArgumentTypeError(f"{name} must be >= 1, got {v}")
        return v
    return conv


#: the schemes of a dask scheduler address that a command line can reach
_SCHEDULER_SCHEMES = ("tcp", "tls", "ws", "wss", "ucx")


def _scheduler_address(text):
    """tcp://HOST:PORT (or HOST:PORT): checked here, since dask raises a bare ValueError on a malformed one."""
    scheme, sep, rest = text.rpartition("://")
    host, colon, port = rest.rpartition(":")
    if (sep and scheme not in _SCHEDULER_SCHEMES) or not host or not port.isdigit():
        raise argparse.ArgumentTypeError(f"--scheduler must be a dask scheduler address tcp://HOST:PORT, got {text!r}")
    return text


#: The word the command line takes for "nothing" (no noise, no encoders);
#: the API spells these ``snr_db=inf`` and ``encoders=()`` (planetvib.vocab).
NONE_WORD = "none"


def _snr_db(text: str) -> float:
    """An SNR in dB; ``inf`` or ``none`` for no noise."""
    t = text.strip().lower()
    if t in (NONE_WORD, "inf"):
        return vocab.NO_NOISE_SNR_DB
    try:
        return float(t)
    except ValueError:
        raise argparse.ArgumentTypeError(f"--snr-db must be a number in dB, or inf or none for no noise, "
                                         f"got {text!r}") from None


def free_cores() -> tuple[int, str]:
    """The worker processes a command uses by default, and how that number came about (for ``--help``).

    The cores this process may run on (``os.sched_getaffinity``, else
    ``os.cpu_count``) less the one-minute load average, rounded, and at least
    one: on an idle 2-core machine 2, with another job running 1.
    """
    try:
        cores = len(os.sched_getaffinity(0))
    except AttributeError:   # pragma: no cover - not Linux
        cores = os.cpu_count() or 1
    try:
        load = os.getloadavg()[0]
    except (AttributeError, OSError):   # pragma: no cover - no load average here
        load = 0.0
    n = max(1, cores - int(round(load)))
    return n, f"the free cores: {cores} cores less a load of {load:.1f}, here {n}"


def _add_jobs(parser, what: str = "worker processes") -> None:
    n, why = free_cores()
    parser.add_argument("--jobs", type=_positive_int("--jobs"), default=n, help=f"{what} (default {why})")


def _add_cluster_args(parser, what: str) -> None:
    """``--jobs`` and ``--scheduler`` of the commands whose parallel part is joblib's (train, evaluate)."""
    parser.add_argument("--jobs", type=_positive_int("--jobs"), default=1,
                        help=f"worker processes for {what} (default 1: a feature table's folds are small, and "
                             "starting workers costs about a second; give more for a large table)")
    parser.add_argument("--scheduler", type=_scheduler_address, metavar="tcp://HOST:PORT",
                        help=f"run {what} on a dask.distributed cluster (joblib's dask backend; needs "
                             "planetvib[dask])")


def _check_output(path: str, option: str) -> Path:
    """An output file must go into an existing folder: say so before any work."""
    p = Path(path)
    folder = p.parent if str(p.parent) else Path(".")
    if not folder.is_dir():
        raise ConfigError(option, str(p), "a path in an existing folder", f"{folder} does not exist")
    if p.is_dir():
        raise ConfigError(option, str(p), "a file name, not a folder")
    return p


def _output_folder(path, option: str) -> Path:
    """An output folder: created later by the command; refuse a file in its place."""
    folder = Path(path)
    if folder.exists() and not folder.is_dir():
        raise ConfigError(option, str(folder), "a folder", "a file of that name exists")
    return folder


def _load(args):
    from planetvib.sim import load_preset
    kw = {}
    if getattr(args, "planets", None):
        kw["planets"] = args.planets
    return load_preset(args.preset, **kw)


def _needs_lines(card: dict) -> list[str]:
    """``channel ring2.tan0: tangential acceleration, m/s^2, ring 2 rim at 0 deg``, one line per channel and
    encoder a model card says the model needs (older cards too: planetvib.detect.card_sensors)."""
    from planetvib.detect import card_sensors, sensor_text
    needs = card_sensors(card)
    return ([f"  channel {d['name']}: {sensor_text(d)}" for d in needs.get("accel", {}).get("described", [])]
            + [f"  encoder {d['name']}: {sensor_text(d)}" for d in needs.get("encoders", {}).get("described", [])]
            + [f"  feature {n}: the measured input speed (tachometer or input encoder)"
               for n in needs.get("shared", {}).get("features", [])])


def _nothing_readable(inputs, rep, *, shown: bool = False) -> ConfigError:
    """Every input was skipped: one error that says why (the first file's reason), or, when the
    summary above has ``shown`` every reason, that points to it rather than repeating it."""
    hint = "every file was skipped"
    if shown:
        hint += " (the reasons are above)"
    elif rep.skipped:
        f, why = rep.skipped[0]
        hint += f"; {f}: {' '.join(str(why).split())}"
        if len(rep.skipped) > 1:
            hint += f"; and {len(rep.skipped) - 1} more"
    return ConfigError("inputs", inputs, "at least one readable recording", hint)
