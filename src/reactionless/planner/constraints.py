"""Constraints validated at every new configuration (paper Section IV-B, DESIGN section 5):
joint limits, field of view (every corner in front of its camera and inside the image), the
singularity index bound ``mu >= mu_min`` with a regular law, finite numbers, and the joint rate
limits ``|theta_dot_j| <= limit_j`` (the URDF's ``<limit velocity>``, Pinocchio's
``model.velocityLimit``, or the planner option ``joint_velocity_limit``) on the rates at both
ends of every (sub)step, and the clearance: every checked pair of collision geometries (robot
links, base and target plates, :mod:`reactionless.robot.collision`) at least ``min_clearance``
apart (option ``collision_check``, on for robots whose URDF has collision geometry)."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from reactionless.errors import OptionsError
from reactionless.planner.options import PlannerOptions
from reactionless.robot import FreeFloatingRobot
from reactionless.robot.collision import CollisionModel, has_collision_geometry
from reactionless.servo import CameraMount, EyeInHandSystem, SystemState

__all__ = ["Constraints", "CAUSES", "collision_model", "joint_rate_limits", "sample_clearance"]

#: Names of the violated constraints, in the order they are checked.
CAUSES = ("joint_rate", "joint_limit", "field_of_view", "numerical", "singularity", "collision")


class Constraints:
    """The constraint set of a system under given options."""

    def __init__(self, system: EyeInHandSystem, options: PlannerOptions):
        self.system = system
        self.options = options
        self.lower = system.robot.lower + options.joint_margin
        self.upper = system.robot.upper - options.joint_margin
        self.rate_limit = joint_rate_limits(
            system.robot.velocity_limit, options.joint_velocity_limit
        )
        # field-of-view bounds per camera [px]: PinholeCamera.contains with the image margin
        mg = self._margin = options.image_margin
        self._fov = [
            (
                np.array([-0.5 + mg, -0.5 + mg]),
                np.array([m.camera.width - 0.5 - mg, m.camera.height - 0.5 - mg]),
            )
            for m in system.mounts
        ]
        #: the collision geometry checked (``None``: the check is off or the robot has none)
        self.collision = collision_model(system.robot, system.mounts, options)

    def joints_ok(self, theta: np.ndarray) -> bool:
        """Joint angles [rad] within the limits shrunk by ``joint_margin``."""
        return not ((theta < self.lower) | (theta > self.upper)).any()

    def rates_ok(self, theta_dot: np.ndarray) -> bool:
        """Joint rates [rad/s] within the per-joint rate limits."""
        return bool((np.abs(theta_dot) <= self.rate_limit).all())

    def check(self, st: SystemState) -> str | None:
        """Name of the first violated constraint at an evaluated state, or ``None``."""
        if not self.joints_ok(st.robot.q[7:]):
            return "joint_limit"
        return self.check_evaluated(st)

    def check_evaluated(self, st: SystemState) -> str | None:
        """:meth:`check` after the joint limits, for a caller that checked them (``joints_ok``)
        before evaluating the state (the extension step does, to spend no evaluation on a
        configuration beyond them)."""
        # every corner at least the margin inside every image border: Observation.inset [px]
        for o in st.observations:
            if not (o.in_front and o.moments_norm.m00 > 0.0 and o.inset >= self._margin):
                return "field_of_view"
        law = st.law
        # finite numbers: a sum is finite iff every term is (an overflow to inf counts as not
        # finite too); one reduction per array instead of an isfinite pass and an all()
        if not math.isfinite(float(st.features.sum()) + float(st.J1.sum()) + law.mu):
            return "numerical"
        if law.mu < self.options.mu_min or not law.regular:
            return "singularity"
        if self.collision is not None and not self.collision.clear(
            st.robot.q, self.options.min_clearance
        ):
            return "collision"
        return None

    def describe(self, st: SystemState, cause: str) -> str:
        """``cause`` (one of :data:`CAUSES`, as :meth:`check` names it at ``st``) in words, with
        the numbers behind it: the joint and its limits, the camera and the corner [px], or
        ``mu`` [(kg m^2)^3] and its bound ``mu_min``."""
        label = f"{cause.replace('_', ' ')} constraint violated"
        if cause == "joint_limit":
            theta = st.robot.q[7:]
            bad = (theta < self.lower) | (theta > self.upper)
            if bad.any():
                j = int(np.argmax(bad))
                name = self.system.robot.joint_names[j]
                return (
                    f"{label} (joint {name!r} at {theta[j]:.6g} rad, allowed "
                    f"[{self.lower[j]:.6g}, {self.upper[j]:.6g}])"
                )
        elif cause == "field_of_view":
            for m, (lo, hi), o in zip(self.system.mounts, self._fov, st.observations, strict=True):
                c = o.corners_px
                out = ~(((c >= lo) & (c <= hi)).all(axis=1))
                if not o.in_front:
                    return f"{label} (camera {m.name!r}: target behind the camera)"
                if out.any():
                    i = int(np.argmax(out))
                    return (
                        f"{label} (camera {m.name!r}: corner {i} at ({c[i, 0]:.1f}, "
                        f"{c[i, 1]:.1f}) px, allowed [{lo[0]:g}, {hi[0]:g}] x "
                        f"[{lo[1]:g}, {hi[1]:g}])"
                    )
        elif cause == "singularity":
            law = st.law
            mu = f"mu = {law.mu:.4g} (kg m^2)^3"
            if law.mu < self.options.mu_min:
                return f"{label} ({mu} below mu_min = {self.options.mu_min:.4g})"
            return (
                f"{label} (the law is singular: rank of J1 {law.primary_rank} of "
                f"{self.system.m}, of the reactionless task {law.secondary_rank} of 3; {mu})"
            )
        elif cause == "collision" and self.collision is not None:
            near = self.collision.closest(st.robot.q)
            return (
                f"{label} ({near.first} and {near.second} {near.distance:.4g} m apart, below "
                f"min_clearance = {self.options.min_clearance:g} m)"
            )
        return label


def collision_model(
    robot: FreeFloatingRobot, mounts: Sequence[CameraMount], options: PlannerOptions
) -> CollisionModel | None:
    """The collision geometry checked for ``robot`` with the cameras ``mounts`` (the robot's
    URDF ``<collision>`` elements and one thin box per target plate), or ``None`` when
    ``options.collision_check`` is off or the robot has no collision geometry."""
    if not options.collision_check or not has_collision_geometry(robot.urdf):
        return None
    return CollisionModel(robot, [m.target.corners for m in mounts])


def sample_clearance(
    robot: FreeFloatingRobot,
    mounts: Sequence[CameraMount],
    options: PlannerOptions,
    Q: np.ndarray,
) -> float | None:
    """Smallest distance [m] between checked geometries over the configurations ``Q`` (N, nq)
    (a plan's samples), or ``None`` when the collision check is off or the robot has no
    collision geometry (the plan file's ``min_clearance_m``)."""
    cm = collision_model(robot, mounts, options)
    if cm is None or cm.n_pairs == 0:
        return None
    return float(min(cm.min_distance(q) for q in Q))


def joint_rate_limits(urdf_limits: np.ndarray, lim: float | list[float] | None) -> np.ndarray:
    """Per-joint rate limits [rad/s] (n,): ``lim`` (the option ``joint_velocity_limit``: one
    number for every joint, or one per joint) when set, else the robot's URDF limits."""
    n = urdf_limits.shape[0]
    if lim is None:
        return np.asarray(urdf_limits, dtype=float)
    out = np.broadcast_to(np.asarray(lim, dtype=float), (n,)) if np.ndim(lim) == 0 else None
    if out is None:
        out = np.asarray(lim, dtype=float)
        if out.shape != (n,):
            raise OptionsError(
                f"planner.joint_velocity_limit: expected one number or {n} (one per joint), "
                f"got a list of {out.size}"
            )
    return out.copy()
