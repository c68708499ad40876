"""The argument parser, assembled from the command modules.

Each module named in :data:`COMMANDS` has a ``register(subparsers)`` function that adds its
subcommand(s) and sets ``func`` (called with the parsed arguments, returns the exit code). A
new command is a new module in this package plus one line here; the help lists commands in
this order.
"""

from __future__ import annotations

import argparse
import importlib

COMMANDS = (
    "robot",
    "scenarios",
    "plan",
    "reproduce",
    "verify",
    "execute",
    "figures",
    "animate",
    "campaign",
)


def build_parser() -> argparse.ArgumentParser:
    from reactionless import __version__

    p = argparse.ArgumentParser(
        prog="reactionless",
        description="Plan reactionless visual-servoing paths for free-floating space robots "
        "(image-space RRT with a task-priority reactionless law).",
        epilog="Exit codes: 0 success, 1 no path within the budget or a failed check, "
        "2 bad input, 130 interrupted. 'reactionless COMMAND --help' explains each command.",
    )
    p.add_argument("--version", action="version", version=f"reactionless {__version__}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND")
    for name in COMMANDS:
        importlib.import_module(f"reactionless.cli.{name}").register(sub)
    return p
