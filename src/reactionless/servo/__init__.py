"""Layer 3 — the task-priority reactionless visual-servoing law (paper eqs. 4-7, 9).

Contract: :meth:`ReactionlessLaw.solve` maps a feature velocity to joint rates that realise it
exactly (primary task) while keeping the base attitude still (secondary task); it reports the
singularity index ``mu``. It uses the robot and vision layers' matrices and knows nothing of
planning.
"""

from reactionless.servo.pinv import PinvPolicy, svd_pinv
from reactionless.servo.reactionless import (
    ReactionlessLaw,
    ReactionlessMap,
    ReactionlessSolution,
    modified_image_jacobian,
)
from reactionless.servo.system import (
    CameraMount,
    EyeInHandSystem,
    SystemState,
    reactionless_velocity,
)

__all__ = [
    "CameraMount",
    "EyeInHandSystem",
    "PinvPolicy",
    "ReactionlessMap",
    "SystemState",
    "ReactionlessLaw",
    "ReactionlessSolution",
    "modified_image_jacobian",
    "reactionless_velocity",
    "svd_pinv",
]
