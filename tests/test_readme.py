"""The README's Python snippet runs, and the commands it names exist."""

from __future__ import annotations

import re
from pathlib import Path

from reactionless.cli import build_parser

README = (Path(__file__).resolve().parents[1] / "README.md").read_text()


def test_python_snippets_run(capsys):
    blocks = re.findall(r"```python\n(.*?)```", README, flags=re.S)
    assert blocks
    for code in blocks:
        exec(compile(code, "README.md", "exec"), {})
    assert "success" in capsys.readouterr().out


def test_every_command_in_the_readme_exists():
    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command")
    named = set(re.findall(r"`reactionless ([a-z]+)", README))
    assert named and named <= set(sub.choices), named - set(sub.choices)
    for cmd in ("plan", "verify", "figures", "servo", "reproduce", "campaign", "robot"):
        assert cmd in named
