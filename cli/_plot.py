"""``planetvib plot``: the time histories and spectra of a recording."""
from __future__ import annotations

from planetvib.cli._common import _check_output, command


def add_parser(sub) -> None:
    """``plot FILE -o FIG.png``: its flags and help."""
    pl = sub.add_parser("plot", help="plot a recording: time histories and spectra",
                        description="Time histories of the recorded channels (as the paper's Fig. 6) and their "
                                    "amplitude spectra with the mesh frequency, its harmonics and the carrier and "
                                    "planet-rotation sidebands marked (from the recording's labels).")
    pl.add_argument("path", metavar="FILE", help="a recording")
    pl.add_argument("-o", "--output", required=True, metavar="FIG.png", help="the figure to write")
    pl.add_argument("--revs", type=float, default=2.0,
                    help="carrier revolutions shown in the time histories (default 2)")


@command("plot")
def _cmd_plot(args) -> int:
    from planetvib.data import plot_recording, read_recording
    _check_output(args.output, "--output")
    rec = read_recording(args.path)
    plot_recording(rec, path=args.output, revs=args.revs)
    print(f"wrote {args.output}")
    return 0
