"""The summary figures of a plan, in Table II's terms, computed from arrays (one place for the
planner's summary, ``verify`` and ``reproduce``)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

__all__ = ["total_base_reaction", "per_arm_norms", "per_camera_errors", "camera_slices"]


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
