"""Layer 1 — the free-floating multibody model.

Contract: :meth:`FreeFloatingRobot.evaluate` turns a configuration ``q`` into a
:class:`RobotState` holding the mass matrix, the zero-momentum base map
``v_b = -H_b^{-1} H_bm theta_dot`` (paper eq. 8), the coupling inertia ``I~_bm`` (eq. 5) and
the generalized Jacobian of every camera (eq. 4). Pinocchio does all multibody work. This layer
knows nothing of images, servoing or planning.
"""

from reactionless.robot.model import (
    BUILTIN_VARIANTS,
    DUAL_ARM_CAMERAS,
    DUAL_ARM_HOME_ARM,
    FreeFloatingRobot,
    RobotState,
    builtin_urdf,
)

__all__ = [
    "BUILTIN_VARIANTS",
    "DUAL_ARM_CAMERAS",
    "DUAL_ARM_HOME_ARM",
    "FreeFloatingRobot",
    "RobotState",
    "builtin_urdf",
]
