"""Plan files (DESIGN section 6): a self-contained ``.npz`` that outside tools re-check.

Written atomically (temporary file in the same folder, then rename); read with
``allow_pickle=False``. The keys of DESIGN section 6 are a public contract: add, never change.
"""

from __future__ import annotations

import errno
import json
import math
import os
import tempfile
import zipfile
import zlib
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path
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
from reactionless.planner import PlannerOptions, PlanResult
from reactionless.planner.result import STATUSES, Violation
from reactionless.robot import FreeFloatingRobot
from reactionless.servo import CameraMount
from reactionless.vision import FeatureSpec, PinholeCamera, PlanarTarget, specs_from_names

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
) -> dict[str, Any]:
    """The ``meta`` object of a plan (DESIGN section 6)."""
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
        "dt": options.dt / options.substeps,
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
    meta = plan_meta(result, robot, mounts, options, scenario)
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


_ZIP_MAGIC = (b"PK\x03\x04", b"PK\x05\x06")
_NPY_MAGIC = b"\x93NUMPY"
#: arrays that must hold finite numbers (positions, velocities, time, the goal)
_FINITE = tuple(k for k in ARRAY_KEYS if k not in ("features", "feature_velocities"))
_STATUSES = STATUSES


def read_plan(path: str | Path) -> PlanFile:
    """Read and check a plan file. Raises :class:`PlanFileError` with a one-line message for a
    missing, truncated, corrupted, pickled, foreign or incomplete file, an unknown format version,
    or keys of the wrong type or shape."""
    p = str(path)
    arrays = _read_archive(p)
    meta = _read_meta(p, arrays)
    _check_meta(p, meta)
    _check_arrays(p, arrays, meta)
    return PlanFile(p, arrays, meta)


def _damaged(member: str, exc: BaseException) -> str:
    where = f"member {member!r}: " if member else ""
    return f"{where}{type(exc).__name__}: {one_line(exc)}"


def _read_archive(p: str) -> dict[str, np.ndarray]:
    """Every member of the ``.npz`` archive, refusing pickles and anything not a NumPy array."""
    path = Path(p)
    try:
        if path.is_dir():
            raise PlanFileError(f"{p}: is a folder, expected a plan file (.npz)")
        with open(path, "rb") as f:
            head = f.read(8)
    except FileNotFoundError as exc:
        raise PlanFileError(f"{p}: no such plan file") from exc
    except OSError as exc:
        raise PlanFileError(f"{p}: cannot read: {exc.strerror or one_line(exc)}") from exc
    if not head:
        raise PlanFileError(f"{p}: empty file, not a plan file (truncated?)")
    if head.startswith(_NPY_MAGIC):
        raise PlanFileError(f"{p}: a single NumPy array (.npy), not a plan file (.npz archive)")
    if not head.startswith(_ZIP_MAGIC):
        raise PlanFileError(f"{p}: not a plan file (not an .npz archive)")
    arrays: dict[str, np.ndarray] = {}
    member = ""
    try:
        with np.load(p, allow_pickle=False) as z:
            for member in z.files:
                v = z[member]
                if not isinstance(v, np.ndarray):
                    raise PlanFileError(f"{p}: member {member!r} is not a NumPy array")
                arrays[member] = v
    except PlanFileError:
        raise
    except ValueError as exc:
        if "pickle" in str(exc):
            raise PlanFileError(f"{p}: contains pickled objects, refused") from exc
        raise PlanFileError(f"{p}: corrupted plan file ({_damaged(member, exc)})") from exc
    except zipfile.BadZipFile as exc:
        if not member:
            raise PlanFileError(
                f"{p}: truncated or corrupted plan file (not a complete zip archive)"
            ) from exc
        raise PlanFileError(f"{p}: corrupted plan file ({_damaged(member, exc)})") from exc
    except zlib.error as exc:
        raise PlanFileError(
            f"{p}: corrupted plan file (member {member!r}: compressed data damaged)"
        ) from exc
    except EOFError as exc:
        raise PlanFileError(f"{p}: truncated plan file ({_damaged(member, exc)})") from exc
    except OSError as exc:
        raise PlanFileError(f"{p}: cannot read: {exc.strerror or one_line(exc)}") from exc
    except MemoryError as exc:
        raise PlanFileError(
            f"{p}: corrupted plan file (member {member!r} claims more memory than there is)"
        ) from exc
    except Exception as exc:  # struct.error, NotImplementedError, ...: a damaged archive
        raise PlanFileError(f"{p}: corrupted plan file ({_damaged(member, exc)})") from exc
    return arrays


def _read_meta(p: str, arrays: dict[str, np.ndarray]) -> dict[str, Any]:
    if "meta" not in arrays:
        raise PlanFileError(f"{p}: missing key 'meta' (not a reactionless plan)")
    raw = arrays.pop("meta")
    if raw.shape != () or raw.dtype.kind != "U":
        raise PlanFileError(f"{p}: meta is not a JSON string")
    try:
        meta = json.loads(str(raw))
    except (ValueError, RecursionError) as exc:
        raise PlanFileError(f"{p}: meta is not valid JSON") from exc
    if not isinstance(meta, dict) or meta.get("format") != FORMAT:
        raise PlanFileError(f"{p}: not a reactionless plan (meta.format != {FORMAT!r})")
    version = meta.get("version")
    if not (isinstance(version, int) and not isinstance(version, bool)):
        raise PlanFileError(f"{p}: meta.version: expected an integer, got {version!r}")
    if version not in READ_VERSIONS:
        newer = " (written by a newer reactionless)" if version > VERSION else ""
        reads = ", ".join(map(str, READ_VERSIONS))
        raise PlanFileError(
            f"{p}: unsupported plan format version {version}{newer}; this reads {reads}"
        )
    return meta


def _check_meta(p: str, meta: dict[str, Any]) -> None:
    def bad(key: str, what: str) -> PlanFileError:
        return PlanFileError(f"{p}: meta.{key}: expected {what}")

    def is_num(v: Any) -> bool:
        return isinstance(v, int | float) and not isinstance(v, bool)

    def is_int(v: Any) -> bool:
        return isinstance(v, int) and not isinstance(v, bool)

    def str_list(v: Any) -> bool:
        return isinstance(v, list) and bool(v) and all(isinstance(x, str) and x for x in v)

    for k in META_KEYS:
        if k not in meta:
            raise PlanFileError(f"{p}: missing meta key {k!r}")
    if not isinstance(meta["urdf"], str) or not meta["urdf"].strip():
        raise bad("urdf", "the robot's URDF text")
    if not str_list(meta["joint_names"]) or len(set(meta["joint_names"])) != len(
        meta["joint_names"]
    ):
        raise bad("joint_names", "a non-empty list of distinct joint names")
    cams = meta["cameras"]
    if not isinstance(cams, list) or not cams:
        raise bad("cameras", "a non-empty list of cameras")
    for i, cam in enumerate(cams):
        if not isinstance(cam, dict):
            raise bad(
                f"cameras[{i}]", "an object {name, frame, fx, fy, cx, cy, width, height, target}"
            )
        for k in ("name", "frame"):
            if not isinstance(cam.get(k), str) or not cam[k]:
                raise bad(f"cameras[{i}].{k}", "a non-empty string")
        for k in ("fx", "fy", "cx", "cy", "width", "height"):
            if not is_num(cam.get(k)):
                raise bad(f"cameras[{i}].{k}", "a number")
        t = cam.get("target")
        if (
            not isinstance(t, list)
            or len(t) < 3
            or not all(isinstance(x, list) and len(x) == 3 and all(map(is_num, x)) for x in t)
        ):
            raise bad(f"cameras[{i}].target", "a list of at least 3 corners [x, y, z]")
    names = meta["feature_names"]
    if not str_list(names):
        raise bad("feature_names", "a non-empty list of feature names")
    try:
        by_names = specs_from_names(names, [c["name"] for c in cams])
    except ReactionlessError:
        raise bad(
            "feature_names",
            "'<camera>.xg', '<camera>.yg', '<camera>.a' (then '<camera>.alpha', "
            "'<camera>.p<i>.x', '<camera>.p<i>.y' as chosen) for each of the cameras "
            f"{[c['name'] for c in cams]}",
        ) from None
    for i, (cam, spec) in enumerate(zip(cams, by_names, strict=True)):
        if "features" not in cam:
            continue
        try:
            listed = FeatureSpec.from_kinds(cam["features"], cam.get("corner"))
        except (ReactionlessError, TypeError) as exc:
            raise bad(f"cameras[{i}].features", f"a valid feature list ({one_line(exc)})") from None
        if listed != spec:
            raise bad(
                f"cameras[{i}].features",
                f"the features {spec.kinds} (corner {spec.corner}) that feature_names list",
            )
    dt = meta["dt"]
    if not (is_num(dt) and math.isfinite(dt) and dt > 0):
        raise bad("dt", f"a finite number > 0 [s], got {dt!r}")
    if meta["seed"] is not None and not is_int(meta["seed"]):
        raise bad("seed", "an integer or null")
    for k in ("planner", "scenario", "stats", "versions"):
        if not isinstance(meta[k], dict):
            raise bad(k, "an object")
    mu_min = meta["planner"].get("mu_min", 0.0)
    if not is_num(mu_min):
        raise bad("planner.mu_min", "a number")
    out = meta["outcome"]
    if not isinstance(out, dict) or out.get("status") not in _STATUSES:
        raise bad("outcome", f"an object with status one of {', '.join(_STATUSES)}")
    if not isinstance(out.get("reason", ""), str):
        raise bad("outcome.reason", "a string")
    n = len(meta["joint_names"])
    arms = meta.get("arm_joints", [])
    if not isinstance(arms, list) or not all(
        isinstance(a, list) and a and all(is_int(j) and 0 <= j < n for j in a) for a in arms
    ):
        raise bad("arm_joints", f"lists of joint indices in [0, {n})")
    if "settle_from" in meta and not is_int(meta["settle_from"]):
        raise bad("settle_from", "an integer")
    if meta["version"] >= 2:
        if meta.get("integrator") not in ("rk4", "euler"):
            raise bad("integrator", '"rk4" or "euler"')
        if meta.get("interpolation") not in INTERPOLATIONS:
            raise bad("interpolation", " or ".join(f'"{k}"' for k in INTERPOLATIONS))
    if meta.get("violation") is not None:
        _check_violation(meta["violation"], n, len(names), bad)


def _check_violation(v: Any, n: int, m: int, bad) -> None:
    """``meta.violation``: a finite configuration (NaN allowed only for a ``numerical``
    violation, whose configuration may not exist) and features (NaN where they cannot be
    computed)."""

    def numbers(x: Any, size: int, finite: bool = True) -> bool:
        return (
            isinstance(x, list)
            and len(x) == size
            and all(isinstance(e, int | float) and not isinstance(e, bool) for e in x)
            and (not finite or all(math.isfinite(e) for e in x))
        )

    if not isinstance(v, dict):
        raise bad("violation", "an object {constraint, time, base_position, ...}")
    if not isinstance(v.get("constraint"), str) or not v["constraint"]:
        raise bad("violation.constraint", "a constraint name")
    t = v.get("time")
    if not (isinstance(t, int | float) and not isinstance(t, bool) and math.isfinite(t)):
        raise bad("violation.time", "a finite number [s]")
    finite = v["constraint"] != "numerical"
    for key, size in (("base_position", 3), ("base_quaternion", 4), ("joint_positions", n)):
        if not numbers(v.get(key), size, finite):
            raise bad(f"violation.{key}", f"a list of {size} finite numbers")
    if finite and abs(float(np.linalg.norm(v["base_quaternion"])) - 1.0) > 1e-6:
        raise bad("violation.base_quaternion", "a unit quaternion [x, y, z, w]")
    if not numbers(v.get("features"), m, finite=False):
        raise bad("violation.features", f"a list of {m} numbers")


def _check_arrays(p: str, arrays: dict[str, np.ndarray], meta: dict[str, Any]) -> None:
    for k in ARRAY_KEYS:
        if k not in arrays:
            raise PlanFileError(f"{p}: missing array {k!r}")
    t = arrays["time"]
    if t.ndim != 1 or t.shape[0] < 1:
        raise PlanFileError(f"{p}: array 'time' has shape {t.shape}, expected (N,) with N >= 1")
    N = t.shape[0]
    n = len(meta["joint_names"])
    m = len(meta["feature_names"])
    shapes: dict[str, tuple[int, ...]] = {
        "time": (N,),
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
    if meta["version"] >= 2:
        if "joint_velocities_end" not in arrays:
            raise PlanFileError(f"{p}: missing array 'joint_velocities_end'")
        shapes["joint_velocities_end"] = (N, n)
    if "mu" in arrays:
        shapes["mu"] = (N,)
    if "feature_scale" in arrays:
        shapes["feature_scale"] = (m,)
    for k, shape in shapes.items():
        if arrays[k].shape != shape:
            raise PlanFileError(f"{p}: array {k!r} has shape {arrays[k].shape}, expected {shape}")
        if arrays[k].dtype.kind != "f":
            raise PlanFileError(f"{p}: array {k!r} is not floating point")
    if "desired_corners_px" in arrays:
        dc = arrays["desired_corners_px"]
        if (
            dc.dtype.kind != "f"
            or dc.ndim != 3
            or dc.shape[0] != len(meta["cameras"])
            or (dc.shape[2] != 2)
        ):
            raise PlanFileError(
                f"{p}: array 'desired_corners_px' has shape {dc.shape}, expected "
                f"({len(meta['cameras'])}, k, 2) floating point"
            )
    for k in _FINITE + (("joint_velocities_end",) if meta["version"] >= 2 else ()):
        if not np.all(np.isfinite(arrays[k])):
            raise PlanFileError(f"{p}: array {k!r} has non-finite entries")
    norms = np.linalg.norm(arrays["base_quaternion"], axis=1)
    if np.any(np.abs(norms - 1.0) > 1e-6):
        i = int(np.argmax(np.abs(norms - 1.0)))
        raise PlanFileError(
            f"{p}: array 'base_quaternion' row {i} is not a unit quaternion (norm {norms[i]:.6g})"
        )
