"""The summary figures of a plan, in Table II's terms, computed from arrays (one place for the
planner's summary, ``verify`` and ``reproduce``)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

__all__ = [
    "camera_slices",
    "per_arm_norms",
    "per_camera_errors",
    "plan_summary",
    "total_base_reaction",
]


def total_base_reaction(base_angular_velocity: np.ndarray, dt: float) -> float:
    """Total base reaction [rad]: ``sum_i |w_i| dt``, the integral of the base angular speed
    (rows: samples of the base angular velocity [rad/s])."""
    return float(np.linalg.norm(base_angular_velocity, axis=1).sum() * dt)


def per_arm_norms(joint_velocity: np.ndarray, arms: Sequence[np.ndarray]) -> list[float]:
    """Norm of one sample's joint rates per arm [rad/s]."""
    return [float(np.linalg.norm(joint_velocity[a])) for a in arms]


def camera_slices(n_features: int, n_cameras: int) -> list[slice]:
    k = n_features // n_cameras
    return [slice(i * k, (i + 1) * k) for i in range(n_cameras)]


def per_camera_errors(
    features: np.ndarray, desired: np.ndarray, scale: np.ndarray, n_cameras: int
) -> list[float]:
    """Norm of the feature error per camera [px], in scaled units (centroid and corners in px,
    area divided by ``2 sqrt(a_d)``)."""
    e = (np.asarray(features) - np.asarray(desired)) * scale
    return [float(np.linalg.norm(e[sl])) for sl in camera_slices(e.shape[0], n_cameras)]


def plan_summary(
    result,
    arms: Sequence[np.ndarray],
    n_cameras: int,
    dt: float | None = None,
    plan_file: str | None = None,
) -> dict[str, Any]:
    """A plan's summary in Table II's terms (the ``reactionless plan --json`` object).

    ``result`` is a :class:`reactionless.planner.PlanResult`; ``arms`` the joint indices of each
    arm; ``dt`` [s] the sample interval (default: the trajectory's). Base reaction is node-wise:
    ``sum |w_base| dt`` over the samples.
    """
    tr = result.trajectory
    if dt is None:
        dt = tr.dt
    _, ang = tr.base_velocities_world()
    return {
        "status": result.outcome.status,
        "reason": result.outcome.reason,
        "iterations": result.stats.iterations,
        "nodes": result.stats.nodes,
        "path_nodes": len(tr),
        "wall_time_s": result.stats.wall_time_s,
        "total_base_reaction_rad": total_base_reaction(ang, dt),
        "final_joint_velocity_norm": per_arm_norms(tr.joint_velocities[-1], arms),
        "final_feature_error_px": per_camera_errors(
            tr.features[-1], result.desired_features, result.feature_scale, n_cameras
        ),
        "plan_file": plan_file,
    }
