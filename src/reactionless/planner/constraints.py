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
        # field-of-view bounds per camera [px]: PinholeCamera.contains with the image margin
        mg = options.image_margin
        self._fov = [
            (
                np.array([-0.5 + mg, -0.5 + mg]),
                np.array([m.camera.width - 0.5 - mg, m.camera.height - 0.5 - mg]),
            )
            for m in system.mounts
        ]

    def joints_ok(self, theta: np.ndarray) -> bool:
        """Joint angles [rad] within the limits shrunk by ``joint_margin``."""
        return not ((theta < self.lower) | (theta > self.upper)).any()

    def check(self, st: SystemState) -> str | None:
        """Name of the first violated constraint at an evaluated state, or ``None``."""
        if not self.joints_ok(st.robot.q[7:]):
            return "joint_limit"
        for (lo, hi), o in zip(self._fov, st.observations, strict=True):
            c = o.corners_px
            if not (
                o.in_front and o.moments_norm.m00 > 0.0 and (c >= lo).all() and (c <= hi).all()
            ):
                return "field_of_view"
        law = st.law
        if not (
            np.isfinite(st.features).all() and np.isfinite(st.J1).all() and np.isfinite(law.mu)
        ):
            return "numerical"
        if law.mu < self.options.mu_min or not law.regular:
            return "singularity"
        return None
