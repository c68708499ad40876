"""Plan files (DESIGN section 6): a self-contained ``.npz`` that outside tools re-check.

Written atomically (temporary file in the same folder, then rename); read with
``allow_pickle=False``. The keys of DESIGN section 6 are a public contract: add, never change.
"""

from __future__ import annotations

import json
import os
import tempfile
import zipfile
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from reactionless.errors import PlanFileError, ReactionlessError
from reactionless.planner import PlannerOptions, PlanResult
from reactionless.robot import FreeFloatingRobot
from reactionless.servo import CameraMount
from reactionless.vision import PinholeCamera, PlanarTarget

__all__ = [
    "FORMAT",
    "VERSION",
    "PlanFile",
    "write_plan",
    "read_plan",
    "plan_arrays",
    "atomic_write_bytes",
]

FORMAT = "reactionless-plan"
VERSION = 1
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


def versions() -> dict[str, str]:
    out = {}
    for pkg in ("reactionless", "pin", "numpy", "scipy", "opencv-python-headless", "matplotlib"):
        try:
            out[pkg] = metadata.version(pkg)
        except metadata.PackageNotFoundError:
            out[pkg] = "unknown"
    return out


def plan_arrays(result: PlanResult) -> dict[str, np.ndarray]:
    """The DESIGN section 6 arrays of a result (convention-free: world axes, xyzw quaternion)."""
    tr = result.trajectory
    lin, ang = tr.base_velocities_world()
    return {
        "time": tr.time,
        "base_position": tr.q[:, :3],
        "base_quaternion": tr.q[:, 3:7],
        "base_linear_velocity": lin,
        "base_angular_velocity": ang,
        "joint_positions": tr.joint_positions,
        "joint_velocities": tr.joint_velocities,
        "features": tr.features,
        "feature_velocities": tr.feature_velocities,
        "desired_features": result.desired_features,
        "mu": tr.mu,
        "feature_scale": result.feature_scale,
    }


def atomic_write_bytes(path: Path, write) -> None:
    """Call ``write(fileobj)`` on a temporary file beside ``path``, then rename it over ``path``."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent or ".")
    try:
        with os.fdopen(fd, "wb") as f:
            write(f)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise


def write_plan(
    path: str | Path,
    result: PlanResult,
    robot: FreeFloatingRobot,
    mounts: tuple[CameraMount, ...],
    options: PlannerOptions,
    scenario: dict[str, Any] | None = None,
    include_tree: bool = True,
    extra_meta: dict[str, Any] | None = None,
    extra_arrays: dict[str, np.ndarray] | None = None,
) -> Path:
    """Write a plan file atomically and return its path."""
    path = Path(path)
    arrays = plan_arrays(result)
    if include_tree:
        arrays.update(result.tree)
    if extra_arrays:
        arrays.update(extra_arrays)
    meta = {
        "format": FORMAT,
        "version": VERSION,
        "urdf": robot.urdf,
        "robot_name": robot.name,
        "joint_names": list(robot.joint_names),
        "cameras": [
            {
                "name": m.name,
                "frame": m.frame,
                "fx": m.camera.fx,
                "fy": m.camera.fy,
                "cx": m.camera.cx,
                "cy": m.camera.cy,
                "width": m.camera.width,
                "height": m.camera.height,
                "target": m.target.corners.tolist(),
            }
            for m in mounts
        ],
        "feature_names": list(result.feature_names),
        "dt": options.dt / options.substeps,
        "seed": result.seed,
        "planner": options.to_dict(),
        "scenario": scenario or {},
        "outcome": {"status": result.outcome.status, "reason": result.outcome.reason},
        "stats": result.stats.to_dict() | {"path_nodes": len(result.trajectory)},
        "versions": versions(),
        "velocity_hold": "row i holds over (t[i-1], t[i]] the velocity computed at row i-1",
        "settle_from": result.trajectory.settle_from,
        "arm_joints": [a.tolist() for a in robot.arm_joints],
    }
    if extra_meta:
        meta.update(extra_meta)
    arrays["meta"] = np.array(json.dumps(meta, allow_nan=True))

    def write(f):
        np.savez_compressed(f, **arrays)

    try:
        atomic_write_bytes(path, write)
    except OSError as exc:
        raise PlanFileError(f"cannot write plan file {str(path)!r}: {exc.strerror or exc}") from exc
    return path


@dataclass(frozen=True, eq=False)
class PlanFile:
    """A plan file as read: its arrays and its meta object."""

    path: str
    arrays: dict[str, np.ndarray]
    meta: dict[str, Any]

    def __getitem__(self, key: str) -> np.ndarray:
        return self.arrays[key]

    @property
    def n_samples(self) -> int:
        return int(self.arrays["time"].shape[0])

    def robot(self) -> FreeFloatingRobot:
        """Rebuild the robot from the stored URDF (camera frames from ``meta.cameras``)."""
        try:
            robot = FreeFloatingRobot(self.meta["urdf"], [c["frame"] for c in self.meta["cameras"]])
        except ReactionlessError as exc:
            raise PlanFileError(f"{self.path}: stored robot: {exc}") from exc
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
            raise PlanFileError(f"{self.path}: meta.cameras: {exc}") from exc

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


def read_plan(path: str | Path) -> PlanFile:
    """Read and check a plan file. Raises :class:`PlanFileError` with a one-line message for a
    missing, truncated, corrupted, pickled, foreign or incomplete file."""
    p = str(path)
    try:
        with np.load(p, allow_pickle=False) as z:
            arrays = {k: z[k] for k in z.files}
    except FileNotFoundError as exc:
        raise PlanFileError(f"{p}: no such plan file") from exc
    except (zipfile.BadZipFile, EOFError) as exc:
        raise PlanFileError(f"{p}: not a plan file (truncated or corrupted archive)") from exc
    except ValueError as exc:
        msg = "contains pickled objects, refused" if "pickle" in str(exc) else f"unreadable: {exc}"
        raise PlanFileError(f"{p}: {msg}") from exc
    except OSError as exc:
        raise PlanFileError(f"{p}: cannot read: {exc.strerror or exc}") from exc
    if "meta" not in arrays:
        raise PlanFileError(f"{p}: missing key 'meta' (not a reactionless plan)")
    try:
        meta = json.loads(str(arrays.pop("meta")))
    except (json.JSONDecodeError, TypeError) as exc:
        raise PlanFileError(f"{p}: meta is not a JSON object") from exc
    if not isinstance(meta, dict) or meta.get("format") != FORMAT:
        raise PlanFileError(f"{p}: not a reactionless plan (meta.format != {FORMAT!r})")
    if meta.get("version") != VERSION:
        raise PlanFileError(
            f"{p}: unsupported plan format version {meta.get('version')!r} (this reads {VERSION})"
        )
    for k in META_KEYS:
        if k not in meta:
            raise PlanFileError(f"{p}: missing meta key {k!r}")
    for k in ARRAY_KEYS:
        if k not in arrays:
            raise PlanFileError(f"{p}: missing array {k!r}")
    N = arrays["time"].shape[0]
    n = len(meta["joint_names"])
    m = len(meta["feature_names"])
    shapes = {
        "base_position": (N, 3),
        "base_quaternion": (N, 4),
        "base_linear_velocity": (N, 3),
        "base_angular_velocity": (N, 3),
        "joint_positions": (N, n),
        "joint_velocities": (N, n),
        "features": (N, m),
        "feature_velocities": (N, m),
        "desired_features": (m,),
    }
    for k, shape in shapes.items():
        if arrays[k].shape != shape:
            raise PlanFileError(f"{p}: array {k!r} has shape {arrays[k].shape}, expected {shape}")
        if arrays[k].dtype.kind != "f":
            raise PlanFileError(f"{p}: array {k!r} is not floating point")
    return PlanFile(p, arrays, meta)
