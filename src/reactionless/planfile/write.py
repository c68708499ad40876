"""Writing plan files: arrays and meta of a result, written atomically."""

from __future__ import annotations

import errno
import json
import os
import tempfile
from importlib import metadata
from pathlib import Path
from typing import Any

import numpy as np

from reactionless.errors import (
    PlanFileError,
)
from reactionless.planfile.contract import FORMAT, VERSION
from reactionless.planner import PlannerOptions, PlanResult
from reactionless.planner.constraints import sample_clearance
from reactionless.planner.result import Violation
from reactionless.robot import FreeFloatingRobot
from reactionless.servo import CameraMount
from reactionless.vision import specs_from_names


def versions() -> dict[str, str]:
    out = {}
    for pkg in (
        "reactionless",
        "pin",
        "numpy",
        "scipy",
        "numba",
        "opencv-python-headless",
        "matplotlib",
    ):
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
        "joint_velocities_end": tr.joint_velocities_end,
        "features": tr.features,
        "feature_velocities": tr.feature_velocities,
        "desired_features": result.desired_features,
        "mu": tr.mu,
        "feature_scale": result.feature_scale,
    }


def _umask() -> int:
    """The process umask, read without changing it where the system allows."""
    try:
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError, IndexError):
        pass
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def atomic_write_bytes(path: Path, write) -> None:
    """Call ``write(fileobj)`` on a temporary file beside ``path``, then rename it over ``path``.

    Refuses (``OSError``) to replace anything that is not a regular file: renaming over a
    device such as ``/dev/null`` would replace the device itself."""
    path = Path(path)
    if path.exists() and not (path.is_file() or path.is_dir()):
        raise OSError(errno.EINVAL, "not a regular file, refusing to replace it", str(path))
    try:  # keep the mode of a file replaced, else what open() would give (mkstemp gives 0600)
        mode = os.stat(path).st_mode & 0o7777
    except OSError:
        mode = 0o666 & ~_umask()
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent or ".")
    try:
        with os.fdopen(fd, "wb") as f:
            write(f)
            f.flush()
            os.fsync(f.fileno())
        os.chmod(tmp, mode)
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise


def violation_meta(v: Violation) -> dict[str, Any]:
    """``meta.violation``: the sample that broke a constraint, convention-free like the arrays
    (base position [m], base quaternion ``[x, y, z, w]``, joint positions [rad], features)."""
    q = np.asarray(v.q, dtype=float)
    return {
        "constraint": v.constraint,
        "time": float(v.time),
        "base_position": q[:3].tolist(),
        "base_quaternion": q[3:7].tolist(),
        "joint_positions": q[7:].tolist(),
        "features": np.asarray(v.features, dtype=float).tolist(),
    }


def plan_meta(
    result: PlanResult,
    robot: FreeFloatingRobot,
    mounts: tuple[CameraMount, ...],
    options: PlannerOptions,
    scenario: dict[str, Any] | None = None,
    min_clearance_m: float | None | str = "compute",
) -> dict[str, Any]:
    """The ``meta`` object of a plan (DESIGN section 6). ``min_clearance_m``: the smallest
    distance [m] between checked collision geometries at the samples
    (:func:`~reactionless.planner.constraints.sample_clearance`; ``None`` when not checked),
    computed here unless given."""
    if min_clearance_m == "compute":
        min_clearance_m = sample_clearance(robot, mounts, options, result.trajectory.q)
    specs = specs_from_names(result.feature_names, [m.name for m in mounts])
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
                "features": sp.kinds,
            }
            | ({} if sp.corner is None else {"corner": sp.corner})
            for m, sp in zip(mounts, specs, strict=True)
        ],
        "feature_names": list(result.feature_names),
        # the sample interval: the drift refinement may have used more substeps than the option
        "dt": options.dt / (result.stats.refined_substeps or options.substeps),
        "seed": result.seed,
        "planner": options.to_dict(),
        "scenario": scenario or {},
        "outcome": {"status": result.outcome.status, "reason": result.outcome.reason},
        "stats": result.stats.to_dict() | {"path_nodes": len(result.trajectory)},
        "versions": versions(),
        "velocity_hold": (
            "row i holds over (t[i-1], t[i]] the velocity computed at row i-1"
            if options.integrator == "euler"
            else "row i: joint_velocities at t[i-1]+ (computed at row i-1), joint_velocities_end"
            " at t[i]- (computed at row i, same feature rate); cubic Hermite in between"
        ),
        "integrator": options.integrator,
        "interpolation": "hold" if options.integrator == "euler" else "cubic_hermite",
        "settle_from": result.trajectory.settle_from,
        "arm_joints": [a.tolist() for a in robot.arm_joints],
        "min_clearance_m": min_clearance_m,
    }
    if result.violation is not None:
        meta["violation"] = violation_meta(result.violation)
    return meta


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
    extra_meta = dict(extra_meta or {})
    clearance = extra_meta.pop("min_clearance_m", "compute")
    meta = plan_meta(result, robot, mounts, options, scenario, clearance)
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
