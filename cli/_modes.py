"""``planetvib modes``: natural frequencies and mode types of the linear time-averaged model."""
from __future__ import annotations

import math

from planetvib.cli._common import _load, _positive_int, command
from planetvib.errors import ConfigError


def add_parser(sub) -> None:
    """``modes PRESET``: its flags and help."""
    m = sub.add_parser("modes", help="natural frequencies and mode types of the linear time-averaged model",
                       description="Natural frequencies (Hz) and mode shapes of the linear, time-averaged model "
                                   "(meshes at mean stiffness, bearings at their tangent stiffness under the "
                                   "nominal load). Modes are classified as rotational, translational or planet "
                                   "modes (Lin & Parker 1999) when the planets are equally spaced.")
    m.add_argument("preset", metavar="PRESET", help="a preset name (see 'planetvib presets') or a TOML file")
    m.add_argument("--planets", type=_positive_int("--planets"), help="number of planets per set (equally spaced)")
    m.add_argument("--speed", type=float, default=0.0, metavar="RAD_S",
                   help="input speed in rad/s (sets the planets' centripetal bearing load; default 0)")
    m.add_argument("--json", action="store_true", help='print {"frequencies_hz": [...], "kinds": [...]}')


@command("modes")
def _cmd_modes(args) -> int:
    from planetvib.sim import modes
    if not math.isfinite(args.speed) or args.speed < 0:
        raise ConfigError("--speed", args.speed, "a finite input speed >= 0 in rad/s")
    system = _load(args)
    res = modes(system, input_speed=args.speed)
    if args.json:
        print(res.to_json())
    else:
        print(f"{system.name}: {len(res.frequencies_hz)} modes")
        print(res.table())
    return 0
