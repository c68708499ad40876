"""Layer 4 — the image-space RRT (paper Algorithm 1).

Contract: :meth:`ImageSpaceRRT.plan` takes an initial configuration (at rest) and desired
features and returns a :class:`PlanResult`: an :class:`Outcome` (success, failure with a reason,
or interrupted), the backtracked :class:`Trajectory` (to the best node on failure), the tree and
:class:`PlanStats`. It never prints and never touches files.
"""

from reactionless.planner.constraints import CAUSES, Constraints
from reactionless.planner.criteria import ParentChoice, ParentSelector
from reactionless.planner.direct import DirectServo
from reactionless.planner.extension import Extension, Step, Substep, integrate_step
from reactionless.planner.local_planner import local_plan
from reactionless.planner.options import PlannerOptions
from reactionless.planner.result import Outcome, PlanResult, PlanStats, Trajectory
from reactionless.planner.rrt import REJECTION_CAUSES, ImageSpaceRRT, Progress
from reactionless.planner.sampling import FeatureSampler
from reactionless.planner.tree import Tree

__all__ = [
    "CAUSES",
    "Constraints",
    "DirectServo",
    "Extension",
    "REJECTION_CAUSES",
    "FeatureSampler",
    "ImageSpaceRRT",
    "Outcome",
    "ParentChoice",
    "ParentSelector",
    "PlanResult",
    "PlanStats",
    "PlannerOptions",
    "Progress",
    "Step",
    "Substep",
    "Trajectory",
    "Tree",
    "integrate_step",
    "local_plan",
]
