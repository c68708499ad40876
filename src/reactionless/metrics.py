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
    "smoothness",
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
    """Equal blocks of ``n_features // n_cameras`` (cameras sharing one feature spec)."""
    k = n_features // n_cameras
    return [slice(i * k, (i + 1) * k) for i in range(n_cameras)]


def per_camera_errors(
    features: np.ndarray,
    desired: np.ndarray,
    scale: np.ndarray,
    cameras: int | Sequence[slice],
) -> list[float]:
    """Norm of the feature error per camera [px], in scaled units (centroid and corners in px,
    area divided by ``2 sqrt(a_d)``, orientation times ``sqrt(a_d)/2``). ``cameras``: each
    camera's slice of the feature vector, or the number of cameras sharing one spec."""
    e = (np.asarray(features) - np.asarray(desired)) * scale
    slices = camera_slices(e.shape[0], cameras) if isinstance(cameras, int) else cameras
    return [float(np.linalg.norm(e[sl])) for sl in slices]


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
        "law_evaluations": result.stats.law_evaluations,
        "refined_substeps": result.stats.refined_substeps,
        "estimated_drift_rad": result.stats.estimated_drift_rad,
        "total_base_reaction_rad": total_base_reaction(ang, dt),
        "final_joint_velocity_norm": per_arm_norms(tr.joint_velocities[-1], arms),
        "final_feature_error_px": per_camera_errors(
            tr.features[-1],
            result.desired_features,
            result.feature_scale,
            _slices_of(result.feature_names, n_cameras),
        ),
        "plan_file": plan_file,
    }


def _slices_of(names: Sequence[str], n_cameras: int) -> list[slice]:
    """Each camera's slice, read back from the feature names (each camera's block starts with
    its ``"<camera>.xg"``)."""
    from reactionless.vision import feature_slices, specs_from_names

    cams = [n[:-3] for n in names if n.endswith(".xg")]
    if len(cams) != n_cameras:
        return camera_slices(len(names), n_cameras)
    return feature_slices(specs_from_names(names, cams))


def smoothness(velocity: np.ndarray, dt: float, deadband: float = 0.0) -> dict[str, float]:
    """Smoothness of a velocity profile (rows: samples, columns: channels such as joints).

    Returns ``rms_acceleration``: the RMS over samples and channels of the finite-difference
    acceleration ``(v[i+1] - v[i]) / dt`` [unit/s^2]; and ``reversals_per_channel``: the mean
    number of sign reversals of a channel's velocity, ignoring samples with ``|v| <= deadband``
    (so that noise around zero at rest is not counted).
    """
    v = np.asarray(velocity, dtype=float)
    if v.ndim == 1:
        v = v[:, None]
    if v.shape[0] < 2:
        return {"rms_acceleration": 0.0, "reversals_per_channel": 0.0}
    acc = np.diff(v, axis=0) / dt
    rms = float(np.sqrt(np.mean(acc * acc)))
    reversals = 0
    for ch in v.T:
        sig = np.sign(ch[np.abs(ch) > deadband])
        reversals += int(np.count_nonzero(sig[1:] != sig[:-1]))
    return {"rms_acceleration": rms, "reversals_per_channel": reversals / v.shape[1]}
