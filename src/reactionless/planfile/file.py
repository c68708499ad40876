"""A plan file as read: arrays, meta, and the robot, cameras and features it describes."""

from __future__ import annotations

import json
from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin

from reactionless.errors import (
    PlanFileError,
    ReactionlessError,
    native_reason,
    native_stderr,
    one_line,
)
from reactionless.planfile.write import plan_arrays, plan_meta
from reactionless.planner import PlannerOptions, PlanResult
from reactionless.robot import FreeFloatingRobot
from reactionless.servo import CameraMount, EyeInHandSystem, PinvPolicy, ReactionlessLaw
from reactionless.vision import FeatureSpec, PinholeCamera, PlanarTarget, specs_from_names


@dataclass(frozen=True, eq=False)
class PlanFile:
    """A plan file as read: its arrays and its meta object."""

    path: str
    arrays: dict[str, np.ndarray]
    meta: dict[str, Any]

    @classmethod
    def from_result(
        cls,
        result: PlanResult,
        robot: FreeFloatingRobot,
        mounts: tuple[CameraMount, ...],
        options: PlannerOptions,
        scenario: dict[str, Any] | None = None,
    ) -> PlanFile:
        """The plan file a result would be written as, in memory (for checking many runs)."""
        meta = json.loads(json.dumps(plan_meta(result, robot, mounts, options, scenario)))
        return cls("<memory>", plan_arrays(result), meta)

    def __getitem__(self, key: str) -> np.ndarray:
        return self.arrays[key]

    @property
    def n_samples(self) -> int:
        return int(self.arrays["time"].shape[0])

    def robot(self) -> FreeFloatingRobot:
        """Rebuild the robot from the stored URDF (camera frames from ``meta.cameras``)."""
        native: list[str] = []
        try:
            frames = [c["frame"] for c in self.meta["cameras"]]
            with native_stderr() as native:
                robot = FreeFloatingRobot(self.meta["urdf"], frames)
        except ReactionlessError as exc:
            reason = native_reason(native)
            msg = f"cannot parse URDF: {reason}" if reason else one_line(exc)
            raise PlanFileError(f"{self.path}: meta.urdf: {msg}") from exc
        except (KeyError, TypeError, ValueError) as exc:
            raise PlanFileError(f"{self.path}: meta.urdf: {one_line(exc)}") from exc
        if list(robot.joint_names) != list(self.meta["joint_names"]):
            raise PlanFileError(f"{self.path}: joint_names differ from the stored URDF's joints")
        return robot

    def mounts(self) -> tuple[CameraMount, ...]:
        """Cameras and targets from ``meta.cameras``."""
        try:
            return tuple(
                CameraMount(
                    c["name"],
                    c["frame"],
                    PinholeCamera(c["fx"], c["fy"], c["cx"], c["cy"], c["width"], c["height"]),
                    PlanarTarget(np.asarray(c["target"], dtype=float)),
                )
                for c in self.meta["cameras"]
            )
        except (KeyError, TypeError, ValueError, ReactionlessError) as exc:
            raise PlanFileError(f"{self.path}: meta.cameras: {one_line(exc)}") from exc

    def law(self) -> ReactionlessLaw:
        """The reactionless law of the plan's scenario (its pseudo-inverse policy, the
        ``meta.scenario.law`` table), else the default law."""
        table = self.meta.get("scenario", {}).get("law") or {}
        try:
            return ReactionlessLaw(PinvPolicy(**table))
        except (TypeError, ReactionlessError) as exc:
            raise PlanFileError(f"{self.path}: meta.scenario.law: {one_line(exc)}") from exc

    def system(self) -> EyeInHandSystem:
        """The eye-in-hand system the plan was made for, rebuilt from the file alone: the robot
        from the stored URDF, the cameras and targets, each camera's features and the
        scenario's law. Raises :class:`PlanFileError` (one line) when the stored feature names
        do not match the cameras' features. The one place where a plan file becomes a system
        (``verify``, ``figures``, ``execute``, ``animate``)."""
        system = EyeInHandSystem(self.robot(), self.mounts(), self.feature_specs(), self.law())
        if list(system.feature_names) != list(self.meta["feature_names"]):
            raise PlanFileError(f"{self.path}: feature names in the file do not match its cameras")
        return system

    def feature_specs(self) -> list[FeatureSpec]:
        """Each camera's features: from ``meta.cameras[i].features`` (and ``corner``), or, in
        files written before that key existed, from ``meta.feature_names``."""
        cams = self.meta["cameras"]
        try:
            if all("features" in c for c in cams):
                return [FeatureSpec.from_kinds(c["features"], c.get("corner")) for c in cams]
            return specs_from_names(self.meta["feature_names"], [c["name"] for c in cams])
        except ReactionlessError as exc:
            raise PlanFileError(f"{self.path}: meta.cameras: {one_line(exc)}") from exc

    def violation(self) -> dict[str, Any] | None:
        """``meta.violation`` (the sample that stopped a direct servo) with its configuration
        as ``q`` (Pinocchio form), or ``None`` when the plan has none."""
        v = self.meta.get("violation")
        if v is None:
            return None
        q = np.concatenate([v["base_position"], v["base_quaternion"], v["joint_positions"]])
        return v | {"q": q.astype(float)}

    @property
    def interpolation(self) -> str:
        """Joint motion between samples: ``"hold"`` (version 1, Euler plans) or
        ``"cubic_hermite"`` (docs/plan-file.md)."""
        return str(self.meta.get("interpolation", "hold"))

    def joint_velocities_end(self) -> np.ndarray:
        """(N, n) joint rates at the end of each interval [rad/s]: the stored array, or, in
        version-1 files, the held rates themselves."""
        a = self.arrays
        return a.get("joint_velocities_end", a["joint_velocities"])

    def configurations(self) -> np.ndarray:
        """(N, nq) Pinocchio configurations."""
        a = self.arrays
        return np.hstack([a["base_position"], a["base_quaternion"], a["joint_positions"]])

    def velocities_local(self) -> np.ndarray:
        """(N, nv) Pinocchio velocities: the stored world-axes base twist of row i rotated into
        the base frame of row i-1 (where it was computed)."""
        a = self.arrays
        R = np.array([pin.Quaternion(qu).toRotationMatrix() for qu in a["base_quaternion"]])
        Rprev = np.concatenate([R[:1], R[:-1]])
        lin = np.einsum("nji,nj->ni", Rprev, a["base_linear_velocity"])
        ang = np.einsum("nji,nj->ni", Rprev, a["base_angular_velocity"])
        return np.hstack([lin, ang, a["joint_velocities"]])
