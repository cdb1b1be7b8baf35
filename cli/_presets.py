"""``planetvib presets``: the built-in presets and their descriptions."""
from __future__ import annotations

from planetvib.cli._common import command
from planetvib.errors import PlanetvibError


def add_parser(sub) -> None:
    """``presets``: its help."""
    sub.add_parser("presets", help="list the built-in presets",
                   description="List the built-in gear-set presets with their descriptions.")


@command("presets")
def _cmd_presets(args) -> int:
    from planetvib.sim import load_preset, preset_names
    for name in preset_names():
        try:
            desc = load_preset(name).description
        except PlanetvibError as exc:  # a broken preset is reported, not hidden
            desc = f"(does not load: {exc})"
        print(f"{name:<20} {desc}")
    return 0
