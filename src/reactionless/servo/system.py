"""An eye-in-hand free-floating system: robot + cameras + targets + the reactionless law.

:meth:`EyeInHandSystem.evaluate` is the single place where one configuration is turned into
everything servoing needs: the robot state (layer 1), what each camera sees and its interaction
matrix (layer 2), the modified image Jacobian ``J1 = L_m J_g`` (eq. 4) and the reactionless map
``J_r`` with the singularity index (eqs. 6, 9). Feature vectors stack the cameras in order, each
camera contributing ``FeatureSpec.size`` features.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from reactionless.errors import ModelError
from reactionless.robot import FreeFloatingRobot, RobotState
from reactionless.servo.reactionless import (
    ReactionlessLaw,
    ReactionlessMap,
    modified_image_jacobian,
)
from reactionless.vision import FeatureSpec, Observation, PinholeCamera, PlanarTarget, observe

__all__ = ["CameraMount", "EyeInHandSystem", "SystemState", "reactionless_velocity"]


def reactionless_velocity(J_r: np.ndarray, B_r: np.ndarray, s_dot: np.ndarray) -> np.ndarray:
    """Full velocity ``v = [v_b; theta_dot]`` (nv,) for the raw feature rate ``s_dot`` (m,):
    joint rates ``theta_dot = J_r s_dot`` (eq. 7) and the zero-momentum base twist
    ``v_b = B_r s_dot`` [m/s, rad/s] in the base frame (eq. 8). ``J_r`` (n, m) and ``B_r``
    (6, m) are the reactionless map of one configuration (:class:`SystemState`, or a tree node).
    """
    return np.concatenate([B_r @ s_dot, J_r @ s_dot])


@dataclass(frozen=True)
class CameraMount:
    """A camera fixed to a robot frame, looking at its own world-fixed target.

    Attributes:
        name: prefix of the feature names (``"<name>.xg"``).
        frame: robot frame (URDF link) whose axes are the camera axes (z optical, x right, y down).
        camera: intrinsics and image size.
        target: planar polygon in world coordinates [m].
    """

    name: str
    frame: str
    camera: PinholeCamera
    target: PlanarTarget


@dataclass(frozen=True, eq=False)
class SystemState:
    """One configuration, fully evaluated. ``features`` and ``J1`` in raw units
    ([px], [px^2]).

    Attributes:
        robot: the robot state (mass matrix, momentum maps, camera poses and Jacobians).
        observations: one per camera.
        features: (m,) stacked feature vector.
        J1: (m, n) modified image Jacobian (eq. 4).
        law: the reactionless map at this configuration (``J_r``, ``mu``, ranks).
        B_r: (6, m) base twist (base frame) per unit feature rate: ``base_map @ J_r``.
    """

    robot: RobotState
    observations: tuple[Observation, ...]
    features: np.ndarray
    J1: np.ndarray
    law: ReactionlessMap
    B_r: np.ndarray

    @property
    def visible(self) -> bool:
        """Every target in front of its camera and inside its image."""
        return all(o.visible for o in self.observations)

    @property
    def mu(self) -> float:
        return self.law.mu

    def theta_dot(self, s_dot: np.ndarray) -> np.ndarray:
        """Reactionless joint rates [rad/s] for feature rates ``s_dot`` (eq. 7)."""
        return self.law.J_r @ s_dot

    def velocity(self, s_dot: np.ndarray) -> np.ndarray:
        """Full velocity ``[v_b; theta_dot]`` (base twist in the base frame, eq. 8)."""
        return reactionless_velocity(self.law.J_r, self.B_r, s_dot)


class EyeInHandSystem:
    """Robot, camera mounts, feature choice and law, evaluated together."""

    def __init__(
        self,
        robot: FreeFloatingRobot,
        mounts: Sequence[CameraMount],
        spec: FeatureSpec = FeatureSpec(),  # noqa: B008 (immutable)
        law: ReactionlessLaw = ReactionlessLaw(),  # noqa: B008 (immutable)
    ):
        if tuple(m.frame for m in mounts) != robot.camera_frames:
            raise ModelError(
                f"camera frames {[m.frame for m in mounts]} differ from the robot's "
                f"{list(robot.camera_frames)}"
            )
        names = [m.name for m in mounts]
        if len(set(names)) != len(names):
            raise ModelError(f"camera names must be unique, got {names}")
        self.robot = robot
        self.mounts = tuple(mounts)
        self.spec = spec
        self.law = law
        self.feature_names: tuple[str, ...] = tuple(
            n for m in self.mounts for n in spec.names(m.name)
        )
        self.m = len(self.feature_names)
        self.per_camera = spec.size

    def camera_slices(self) -> list[slice]:
        """Slice of the feature vector belonging to each camera."""
        k = self.per_camera
        return [slice(i * k, (i + 1) * k) for i in range(len(self.mounts))]

    def observe(self, poses: Sequence[pin.SE3]) -> tuple[Observation, ...]:
        """What every camera sees from the given world-from-camera poses."""
        return tuple(
            observe(m.camera, m.target, M, self.spec)
            for m, M in zip(self.mounts, poses, strict=True)
        )

    def evaluate(self, q: np.ndarray) -> SystemState:
        """Evaluate configuration ``q``: robot, vision, ``J1`` and the reactionless map."""
        rs = self.robot.evaluate(q)
        obs = self.observe(rs.camera_poses)
        features = np.concatenate([o.values for o in obs])
        J1 = modified_image_jacobian([o.L for o in obs], rs.generalized_jacobians)
        law = self.law.map(J1, rs.coupling_inertia)
        return SystemState(rs, obs, features, J1, law, rs.base_map @ law.J_r)

    def features(self, q: np.ndarray) -> np.ndarray:
        """Feature vector seen at ``q`` (kinematics and projection only)."""
        return np.concatenate([o.values for o in self.observe(self.robot.camera_poses(q))])
