"""``planetvib stiffness``: the mesh stiffness of every mesh over one mesh period."""
from __future__ import annotations

import json
import math

from planetvib.cli._common import _check_output, _load, _positive_int, command


def add_parser(sub) -> None:
    """``stiffness PRESET``: its flags and help."""
    s = sub.add_parser("stiffness", help="mesh stiffness of every mesh over one mesh period",
                       description="Time-varying mesh stiffness of every mesh of a preset over one mesh period "
                                   "(potential energy method: bending, shear, axial compression, Hertzian "
                                   "contact, fillet foundation after Sainsot et al. 2004).")
    s.add_argument("preset", metavar="PRESET", help="a preset name or a TOML file")
    s.add_argument("--planets", type=_positive_int("--planets"), help="number of planets per set")
    s.add_argument("--plot", metavar="FILE.png", help="write a plot of stiffness against mesh phase")
    s.add_argument("--json", action="store_true", help="print the stiffness tables as JSON")


@command("stiffness")
def _cmd_stiffness(args) -> int:
    import numpy as np
    system = _load(args)
    rows = []
    for m in system.meshes:
        k = np.asarray(m.stiffness)
        rows.append({"mesh": m.name, "kind": m.kind,
                     "contact_ratio": m.contact_ratio if math.isfinite(m.contact_ratio) else None,
                     "mean_n_m": float(k.mean()), "min_n_m": float(k.min()), "max_n_m": float(k.max()),
                     "phase0": m.phase0, "stiffness_n_m": [float(v) for v in k]})
    if args.json:
        print(json.dumps(allow_nan=False, obj={"system": system.name, "phase": [i / len(rows[0]["stiffness_n_m"]) for i in
                                                             range(len(rows[0]["stiffness_n_m"]))],
                          "meshes": rows}, indent=1))
    else:
        print(f"{system.name}: {len(rows)} meshes (stiffness along the line of action, N/m)")
        print(f"{'mesh':<14} {'kind':<14} {'eps':>5} {'mean':>10} {'min':>10} {'max':>10} {'phase0':>7}")
        for r in rows:
            eps = "  -  " if r["contact_ratio"] is None else f"{r['contact_ratio']:>5.3f}"
            print(f"{r['mesh']:<14} {r['kind']:<14} {eps} {r['mean_n_m']:>10.4g} "
                  f"{r['min_n_m']:>10.4g} {r['max_n_m']:>10.4g} {r['phase0']:>7.4f}")
    if args.plot:
        _check_output(args.plot, "--plot")
        from planetvib.sim import plot_mesh_stiffness
        plot_mesh_stiffness(system, path=args.plot)
        if not args.json:
            print(f"wrote {args.plot}")
    return 0
