"""Every `planetvib` command in the README's shell blocks parses with today's command line (issue 16:
the README's real-data example works as written; a renamed or removed flag fails here)."""
from __future__ import annotations

import re
import shlex
from pathlib import Path

import pytest

from planetvib.cli.main import build_parser

README = Path(__file__).resolve().parents[1] / "README.md"


def _commands() -> list[str]:
    text = README.read_text(encoding="utf-8")
    out = []
    for block in re.findall(r"```bash\n(.*?)```", text, flags=re.S):
        joined = re.sub(r"\\\n\s*", " ", block)          # continuation lines
        for line in joined.splitlines():
            line = line.split("#", 1)[0].strip() if " #" in line or line.startswith("#") else line.strip()
            if line.startswith("planetvib "):
                out.append(line)
    return out


COMMANDS = _commands()


def test_the_readme_has_its_commands():
    assert len(COMMANDS) >= 15
    assert any("--channel ring2.tan0=a1:g" in c for c in COMMANDS)   # the real-data example


@pytest.mark.parametrize("line", COMMANDS)
def test_a_readme_command_parses(line, capsys):
    argv = shlex.split(line)[1:]
    argv = [a for a in argv if a not in ("|", ">", "...")]     # "..." stands for options shown elsewhere
    try:
        build_parser().parse_args(argv)
    except SystemExit as exc:
        if exc.code != 0:                               # --help exits 0
            pytest.fail(f"the README's `{line}` does not parse: {capsys.readouterr().err.strip()}")
