"""Exception hierarchy of the project.

Every error a user can provoke with bad input is a :class:`ReactionlessError`; the CLI turns
these into one-line messages with exit code 2. Internal invariants use ``assert``.
"""

from __future__ import annotations

import difflib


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
