"""Constraints validated at every new configuration (paper Section IV-B, DESIGN section 5):
joint limits, field of view (every corner in front of its camera and inside the image), the
singularity index bound ``mu >= mu_min`` with a regular law, and finite numbers."""

from __future__ import annotations

import numpy as np

from reactionless.planner.options import PlannerOptions
from reactionless.servo import EyeInHandSystem, SystemState

__all__ = ["Constraints", "CAUSES"]

#: Names of the violated constraints, in the order they are checked.
CAUSES = ("joint_limit", "field_of_view", "numerical", "singularity")


class Constraints:
    """The constraint set of a system under given options."""

    def __init__(self, system: EyeInHandSystem, options: PlannerOptions):
        self.system = system
        self.options = options
        self.lower = system.robot.lower + options.joint_margin
        self.upper = system.robot.upper - options.joint_margin

    def joints_ok(self, theta: np.ndarray) -> bool:
        """Joint angles [rad] within the limits shrunk by ``joint_margin``."""
        return not (np.any(theta < self.lower) or np.any(theta > self.upper))

    def check(self, st: SystemState) -> str | None:
        """Name of the first violated constraint at an evaluated state, or ``None``."""
        if not self.joints_ok(st.robot.q[7:]):
            return "joint_limit"
        margin = self.options.image_margin
        for m, o in zip(self.system.mounts, st.observations, strict=True):
            if not o.visible or not bool(np.all(m.camera.contains(o.corners_px, margin))):
                return "field_of_view"
        if not (np.isfinite(st.law.mu) and np.all(np.isfinite(st.features))):
            return "numerical"
        if st.law.mu < self.options.mu_min or not st.law.regular:
            return "singularity"
        return None
