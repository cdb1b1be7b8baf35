"""The ``planetvib`` command.

Argument parsing only: every subcommand calls the public functions of the
stages.  Errors that planetvib raises on purpose (:class:`PlanetvibError`)
become one line on stderr and exit status 2, never a traceback.

The library names its arguments by their API fields (``speed_rad_s``); the
command line alone knows its flags.  :data:`FLAGS` maps, per command, each
field to the flag that sets it, and :func:`cli_message` applies it where a
command's error is reported, so every error names the flag the user typed
(``--speed``).  Defaults come from :mod:`planetvib.vocab`.

One module per command holds its parser beside its handler
(``cli/_simulate.py``: ``add_parser(sub)`` and the ``@command("simulate")``
handler); :func:`build_parser` assembles them in the order of
:data:`COMMAND_MODULES`.  What several commands share lives in
``cli/_common.py`` (the handler registry, the parser class, argument types,
``free_cores``, output checks), ``cli/_args.py`` (the shared argument groups
and the options they become) and ``cli/_flags.py`` (:data:`FLAGS`,
:func:`cli_message`).
"""
from __future__ import annotations

import argparse
import os
import sys

import planetvib
from planetvib.cli import (_demo, _evaluate, _features, _generate, _inspect, _modes, _plot, _presets, _reproduce,
                           _score, _simulate, _stiffness, _train)
# COMMANDS, FLAGS, cli_message, free_cores, _read_options, _channel_map and ACCELERATION_UNIT_NAMES are
# named here too: the tests and the design document import them from planetvib.cli.main
from planetvib.cli._args import ACCELERATION_UNIT_NAMES, _channel_map, _read_options  # noqa: F401
from planetvib.cli._common import COMMANDS, EXIT_USAGE, _Parser, command, free_cores  # noqa: F401
from planetvib.cli._flags import FLAGS, cli_message, cli_text  # noqa: F401
from planetvib.errors import PlanetvibError

#: The commands' modules, in the order ``planetvib --help`` lists them.
COMMAND_MODULES = (_modes, _stiffness, _presets, _simulate, _generate, _inspect, _demo, _reproduce, _features, _score,
                   _train, _evaluate, _plot)


def build_parser() -> argparse.ArgumentParser:
    """The ``planetvib`` parser: its own flags, then each command's, added by its module."""
    p = _Parser(prog="planetvib",
                description="Vibration of planetary gear sets with eccentric planets: simulate, record to MCAP, "
                            "extract condition features, train and run eccentricity-severity detectors.",
                formatter_class=argparse.RawDescriptionHelpFormatter,
                epilog="Run 'planetvib COMMAND --help' for the options of a command.")
    p.add_argument("--version", action="version", version=f"planetvib {planetvib.__version__}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    for module in COMMAND_MODULES:
        module.add_parser(sub)
    return p


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    import warnings

    def _one_line(message, category, filename, lineno, file=None, line=None):
        # warnings are for the user here: one line each, no source lines
        print(f"planetvib {args.command or ''}: warning: {cli_text(message, args.command)}", file=sys.stderr)

    warnings.showwarning = _one_line
    if not args.command:
        parser.print_help()
        return EXIT_USAGE
    try:
        return COMMANDS[args.command](args) or 0
    except PlanetvibError as exc:
        print(f"planetvib {args.command}: error: {cli_message(exc, args.command)}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print(f"planetvib {args.command}: interrupted", file=sys.stderr)
        return 130
    except OSError as exc:
        if isinstance(exc, BrokenPipeError):
            try:
                sys.stdout = open(os.devnull, "w")
            except OSError:
                pass
            return 0
        # a full disk, a file-size limit, a read-only folder: one line, and
        # (written through temporary names) no output was half written
        where = f" ({exc.filename})" if getattr(exc, "filename", None) else ""
        print(f"planetvib {args.command}: error: {exc.strerror or exc}{where}; nothing was left half-written, "
              "earlier outputs are intact", file=sys.stderr)
        return 1
    except BrokenPipeError:
        # output piped into a reader that stopped early (| head): not an error
        try:
            sys.stdout = open(os.devnull, "w")
        except OSError:
            pass
        return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
