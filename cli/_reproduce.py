"""``planetvib reproduce``: the paper's numerical study with a report (:func:`planetvib.app.reproduce`)."""
from __future__ import annotations

from planetvib.cli._common import _add_jobs, _output_folder, command


def add_parser(sub) -> None:
    """``reproduce``: its flags and help."""
    rp = sub.add_parser("reproduce", help="reproduce the paper's numerical study (Figs. 6-8) with a report",
                        description="The paper's study: eccentricity 0-80 µm in 10 µm steps on all six planets "
                                    "(the paper's directions) at 121 and 378 rad/s; time histories, RMS and PTP "
                                    "against eccentricity, spectra with the mesh and sideband lines, "
                                    "statistics.csv and report.md setting the paper's conclusions beside "
                                    "planetvib's.")
    rp.add_argument("-o", "--output", default="reproduce", metavar="DIR", help="output folder (default ./reproduce)")
    rp.add_argument("--quick", action="store_true", help="shorter runs: the same report in a few minutes")
    _add_jobs(rp)
    rp.add_argument("--quiet", action="store_true", help="no progress bar")


@command("reproduce")
def _cmd_reproduce(args) -> int:
    from planetvib.app import reproduce
    folder = _output_folder(args.output, "--output")
    res = reproduce(folder, quick=args.quick, jobs=args.jobs, progress=not args.quiet)
    agree = sum(f["agrees"] for f in res.findings)
    print(f"wrote {folder}/report.md, statistics.csv and figures in {res.wall_s:.0f} s; "
          f"{agree} of {len(res.findings)} of the paper's claims agree")
    for f in res.findings:
        print(f"  [{'agrees' if f['agrees'] else 'DIFFERS'}] {f['claim']}: {f['planetvib']}")
    return 0
