"""An eye-in-hand free-floating system: robot + cameras + targets + the reactionless law.

:meth:`EyeInHandSystem.evaluate` is the single place where one configuration is turned into
everything servoing needs: the robot state (layer 1), what each camera sees and its interaction
matrix (layer 2), the modified image Jacobian ``J1 = L_m J_g`` (eq. 4) and the reactionless map
``J_r`` with the singularity index (eqs. 6, 9). Feature vectors stack the cameras in order, each
camera contributing its own ``FeatureSpec.size`` features (one spec per camera, or one for all).

The feature count is bounded by the dimension of the reactionless null space: the primary task
(``m`` rows of ``J1``) and the zero-base-rotation task (3 rows) must both be met by the ``n``
joint rates, so ``m <= n - 3`` (11 for the built-in 14-joint robot).

Orientation features are defined modulo ``pi``; ``evaluate``/``features`` take the feature
vector at the previous configuration of a motion as ``reference`` and return each ``alpha``
nearest its reference there, so that ``alpha`` is continuous along the motion
(``features_along`` does this for a whole sampled motion).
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
)
from reactionless.vision import (
    FeatureSpec,
    Observation,
    PinholeCamera,
    PlanarTarget,
    Views,
    feature_slices,
)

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
    """Robot, camera mounts, feature choice and law, evaluated together.

    Args:
        robot: the free-floating robot (camera frames in camera order).
        mounts: one per camera.
        spec: one :class:`FeatureSpec` shared by every camera, or a sequence of one per camera.
        law: the reactionless law.

    Raises:
        ModelError: frames that differ from the robot's, repeated camera names, a spec count
            that differs from the camera count, or more features than the reactionless null
            space has dimensions (``n_joints - 3``).
    """

    def __init__(
        self,
        robot: FreeFloatingRobot,
        mounts: Sequence[CameraMount],
        spec: FeatureSpec | Sequence[FeatureSpec] = FeatureSpec(),  # noqa: B008 (immutable)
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
        specs = (spec,) * len(mounts) if isinstance(spec, FeatureSpec) else tuple(spec)
        if len(specs) != len(mounts) or not all(isinstance(s, FeatureSpec) for s in specs):
            raise ModelError(
                f"expected one FeatureSpec per camera ({len(mounts)}), got {len(specs)}"
            )
        self.robot = robot
        self.mounts = tuple(mounts)
        self.specs: tuple[FeatureSpec, ...] = specs
        self.law = law
        self.feature_names: tuple[str, ...] = tuple(
            n for m, sp in zip(self.mounts, specs, strict=True) for n in sp.names(m.name)
        )
        self.m = len(self.feature_names)
        bound = self.feature_capacity(robot)
        if self.m > bound:
            raise ModelError(
                f"{self.m} features exceed the {bound} dimensions of the reactionless null "
                f"space ({robot.n_joints} joints - 3)"
            )
        self._slices = feature_slices(specs)
        # each camera's rows in the stacked feature vector: J1 = L_m J_g block by block
        self._row_starts = np.array([0] + [sl.stop for sl in self._slices], dtype=np.int64)
        self._views = Views([m.camera for m in self.mounts], [m.target for m in self.mounts], specs)
        self._alpha_at = [
            None if sp.alpha_index is None else sl.start + sp.alpha_index
            for sp, sl in zip(specs, self._slices, strict=True)
        ]

    @staticmethod
    def feature_capacity(robot: FreeFloatingRobot) -> int:
        """Most features the reactionless law can realise on ``robot``: the dimension of the
        reactionless null space, ``n_joints - 3`` (the module docstring)."""
        return robot.n_joints - 3

    @property
    def spec(self) -> FeatureSpec:
        """The first camera's spec (every camera's when one spec is shared)."""
        return self.specs[0]

    @property
    def per_camera(self) -> int:
        """The first camera's feature count (every camera's when one spec is shared)."""
        return self.specs[0].size

    def camera_slices(self) -> list[slice]:
        """Slice of the feature vector belonging to each camera."""
        return list(self._slices)

    def _alpha_refs(self, reference: np.ndarray | None) -> list[float | None] | None:
        if reference is None:
            return None
        return [None if i is None else float(reference[i]) for i in self._alpha_at]

    def observe(
        self, poses: Sequence[pin.SE3], reference: np.ndarray | None = None
    ) -> tuple[Observation, ...]:
        """What every camera sees from the given world-from-camera poses; orientations nearest
        those of the feature vector ``reference`` (see the module docstring)."""
        return self._views.observe(poses, self._alpha_refs(reference))[0]

    def evaluate(self, q: np.ndarray, reference: np.ndarray | None = None) -> SystemState:
        """Evaluate configuration ``q``: robot, vision, ``J1`` and the reactionless map;
        ``reference``: the feature vector at the previous configuration of the motion."""
        rs = self.robot.evaluate(q)
        obs, features, L = self._views.observe_placements(
            rs.camera_placements, self._alpha_refs(reference)
        )
        J1, law, B_r = self.law.map_system(
            L, self._row_starts, rs.generalized_stack, rs.coupling_inertia, rs.base_map
        )
        return SystemState(rs, obs, features, J1, law, B_r)

    def interaction_rows(self, placements: np.ndarray) -> np.ndarray:
        """The stacked interaction rows ``L`` (m, 6) of every camera (pixel units, camera-frame
        twists) at the world-from-camera poses ``placements`` (k, 4, 4), as ``evaluate``
        computes them (vision only: no robot, no law)."""
        return self._views.interaction_rows(placements)

    @property
    def row_starts(self) -> np.ndarray:
        """Offsets (k + 1,) of each camera's rows in the stacked feature vector and ``L``."""
        return self._row_starts

    def features(self, q: np.ndarray, reference: np.ndarray | None = None) -> np.ndarray:
        """Feature vector seen at ``q`` (kinematics and projection only)."""
        poses = self.robot.camera_poses(q)
        return self._views.observe(poses, self._alpha_refs(reference))[1]

    def features_along(self, Q: np.ndarray, reference: np.ndarray | None = None) -> np.ndarray:
        """Features (N, m) at the configurations ``Q`` (N, nq) of a motion, each orientation
        unwrapped against the previous sample's (the first against ``reference``, if given)."""
        out = []
        ref = reference
        for q in Q:
            ref = self.features(q, ref)
            out.append(ref)
        return np.array(out).reshape(len(Q), self.m)
