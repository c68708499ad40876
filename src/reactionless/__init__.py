"""reactionless: image-space RRT planning of reactionless visual-servoing paths for
free-floating space robots (Bhargava et al., the 14-DoF dual-arm case).

Layers, each importing only downward: :mod:`reactionless.robot` (free-floating multibody model
on Pinocchio), :mod:`reactionless.vision` (cameras, targets, moments, interaction matrices),
:mod:`reactionless.servo` (the reactionless law), :mod:`reactionless.planner` (the image-space
RRT), and the faces: :mod:`reactionless.scenario`, :mod:`reactionless.planfile`,
:mod:`reactionless.verify`, :mod:`reactionless.figures`, :mod:`reactionless.cli`.
"""

from importlib import metadata as _metadata

try:
    __version__ = _metadata.version("reactionless")
except _metadata.PackageNotFoundError:  # running from a source tree
    __version__ = "0.0.0+source"

# Public names, imported lazily so that ``import reactionless.vision`` loads only its layer.
_LAZY = {
    "ReactionlessError": "reactionless.errors",
    "ImageSpaceRRT": "reactionless.planner",
    "PlannerOptions": "reactionless.planner",
    "PlanResult": "reactionless.planner",
    "FreeFloatingRobot": "reactionless.robot",
    "RobotState": "reactionless.robot",
    "Scenario": "reactionless.scenario",
    "load_scenario": "reactionless.scenario",
    "CameraMount": "reactionless.servo",
    "EyeInHandSystem": "reactionless.servo",
    "ReactionlessLaw": "reactionless.servo",
    "FeatureSpec": "reactionless.vision",
    "PinholeCamera": "reactionless.vision",
    "PlanarTarget": "reactionless.vision",
}


def __getattr__(name: str):
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'reactionless' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(__all__)


__all__ = [
    "CameraMount",
    "EyeInHandSystem",
    "FeatureSpec",
    "FreeFloatingRobot",
    "ImageSpaceRRT",
    "PinholeCamera",
    "PlanResult",
    "PlanarTarget",
    "PlannerOptions",
    "ReactionlessError",
    "ReactionlessLaw",
    "RobotState",
    "Scenario",
    "__version__",
    "load_scenario",
]
