"""Command-line interface: ``reactionless COMMAND``.

One module per command (``robot``, ``scenarios``, ``plan`` with ``servo``, ``reproduce``,
``verify``, ``figures``, ``campaign``), registered by :mod:`reactionless.cli.parser`; shared
helpers (exit codes, the signal scope, output checks, progress bars) in
:mod:`reactionless.cli.common`.

Every user error becomes one line on stderr and exit code 2; planning failures are results
(exit 1 with the best partial plan written); Ctrl-C or SIGTERM saves what is done (exit 130).
"""

from __future__ import annotations

import contextlib
import io
import sys

from reactionless.cli.common import EXIT_FAILURE, EXIT_INPUT, EXIT_INTERRUPTED, EXIT_OK
from reactionless.cli.parser import build_parser
from reactionless.errors import ReactionlessError

__all__ = ["EXIT_FAILURE", "EXIT_INPUT", "EXIT_INTERRUPTED", "EXIT_OK", "build_parser", "main"]


def main(argv: list[str] | None = None) -> int:
    """Run ``reactionless ARGV`` and return the exit code (the entry point)."""
    parser = build_parser()
    usage = io.StringIO()
    try:
        with contextlib.redirect_stderr(usage):
            args = parser.parse_args(argv)
    except SystemExit as exc:  # argparse: one line instead of usage + error
        if exc.code in (0, None):
            raise
        lines = usage.getvalue().strip().splitlines()
        at = next((i for i, line in enumerate(lines) if ": error: " in line), None)
        msg = " ".join(lines[at:]) if at is not None else "reactionless: error: bad arguments"
        print(msg, file=sys.stderr)
        return EXIT_INPUT
    if not getattr(args, "func", None):
        parser.print_help()
        return EXIT_INPUT
    try:
        return int(args.func(args))
    except ReactionlessError as exc:
        print(f"reactionless: error: {' '.join(str(exc).splitlines())}", file=sys.stderr)
        return EXIT_INPUT
    except KeyboardInterrupt:
        print("reactionless: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except BrokenPipeError:
        return EXIT_OK
    except OSError as exc:  # the environment, not the input: still one line, no traceback
        where = f"{exc.filename}: " if exc.filename else ""
        print(f"reactionless: error: {where}{exc.strerror or exc}", file=sys.stderr)
        return EXIT_INPUT
