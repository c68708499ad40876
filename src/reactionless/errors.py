"""Exception hierarchy of the project.

Every error a user can provoke with bad input is a :class:`ReactionlessError`; the CLI turns
these into one-line messages with exit code 2. Internal invariants use ``assert``.
"""

from __future__ import annotations

import contextlib
import difflib
import os
import sys
import tempfile
from collections.abc import Iterator


class ReactionlessError(Exception):
    """Base class of every error raised on purpose by ``reactionless``."""


class ModelError(ReactionlessError):
    """The robot model (URDF, frames, joints) is missing, unreadable or inconsistent."""


class FrameNotFound(ModelError):
    """A frame named by the user does not exist in the model; the message lists valid names."""

    def __init__(self, name: str, valid: list[str]):
        self.name = name
        self.valid = list(valid)
        close = difflib.get_close_matches(name, self.valid, n=1)
        hint = f"did you mean {close[0]!r}? " if close else ""
        shown = ", ".join(self.valid[:40]) + (" ..." if len(self.valid) > 40 else "")
        super().__init__(f"frame {name!r} not in the model; {hint}links: {shown}")


class ConfigurationError(ReactionlessError):
    """A configuration or velocity vector has the wrong size or non-finite entries."""


class VisionError(ReactionlessError):
    """A camera, target or feature specification is invalid."""


class ScenarioError(ReactionlessError):
    """A scenario file is malformed; the message names the file and the key."""


class PlanFileError(ReactionlessError):
    """A plan file is unreadable, truncated, of an unknown version or missing keys."""


class OptionsError(ReactionlessError):
    """An options object has a field out of range."""


class NumericalError(ReactionlessError):
    """A computation produced or met non-finite numbers (NaN or Inf)."""


class CampaignError(ReactionlessError):
    """A campaign spec or results file is invalid; the message names the file and the key."""


def one_line(exc: BaseException) -> str:
    """The message of ``exc`` on one line (whitespace runs collapsed), never empty."""
    return " ".join(str(exc).split()) or type(exc).__name__


@contextlib.contextmanager
def native_stderr() -> Iterator[list[str]]:
    """Capture what native code (Pinocchio's URDF parser) writes to file descriptor 2.

    Yields a list that holds the captured lines once the block is left, so that a failure can
    be reported in one line instead of leaking several lines of C++ diagnostics. When the
    descriptor cannot be duplicated the block runs uncaptured and the list stays empty. The
    redirection is process-wide: keep the block short.
    """
    lines: list[str] = []
    try:
        sys.stderr.flush()
        saved = os.dup(2)
    except (OSError, ValueError, AttributeError):
        yield lines
        return
    with tempfile.TemporaryFile() as tmp:
        os.dup2(tmp.fileno(), 2)
        try:
            yield lines
        finally:
            os.dup2(saved, 2)
            os.close(saved)
            tmp.seek(0)
            lines.extend(tmp.read().decode("utf-8", "replace").splitlines())


def native_reason(lines: list[str]) -> str:
    """The first ``Error:`` line of captured native diagnostics, without its prefix."""
    for line in lines:
        text = line.strip()
        if text.startswith("Error:"):
            return " ".join(text[len("Error:") :].split())
    return ""
