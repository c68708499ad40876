"""The plan file's public contract (DESIGN section 6): format name, versions, required keys."""

from __future__ import annotations

FORMAT = "reactionless-plan"
VERSION = 2
#: Format versions this reader accepts (version 1: held joint rates only).
READ_VERSIONS = (1, 2)
#: Joint motion between samples (``meta.interpolation``; version-1 files: ``"hold"``).
INTERPOLATIONS = ("hold", "cubic_hermite")
ARRAY_KEYS = (
    "time",
    "base_position",
    "base_quaternion",
    "base_linear_velocity",
    "base_angular_velocity",
    "joint_positions",
    "joint_velocities",
    "features",
    "feature_velocities",
    "desired_features",
)
META_KEYS = (
    "format",
    "version",
    "urdf",
    "joint_names",
    "cameras",
    "feature_names",
    "dt",
    "seed",
    "planner",
    "scenario",
    "outcome",
    "stats",
    "versions",
)
