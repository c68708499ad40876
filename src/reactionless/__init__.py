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

from reactionless.errors import ReactionlessError  # noqa: E402
from reactionless.planner import ImageSpaceRRT, PlannerOptions, PlanResult  # noqa: E402
from reactionless.robot import FreeFloatingRobot, RobotState  # noqa: E402
from reactionless.scenario import Scenario, load_scenario  # noqa: E402
from reactionless.servo import CameraMount, EyeInHandSystem, ReactionlessLaw  # noqa: E402
from reactionless.vision import FeatureSpec, PinholeCamera, PlanarTarget  # noqa: E402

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
