"""Reading plan files with ``allow_pickle=False`` and validating every key."""

from __future__ import annotations

import json
import math
import zipfile
import zlib
from pathlib import Path
from typing import Any

import numpy as np

from reactionless.errors import (
    PlanFileError,
    ReactionlessError,
    one_line,
)
from reactionless.planfile.contract import (
    ARRAY_KEYS,
    FORMAT,
    INTERPOLATIONS,
    META_KEYS,
    READ_VERSIONS,
    VERSION,
)
from reactionless.planfile.file import PlanFile
from reactionless.planner.result import STATUSES
from reactionless.vision import FeatureSpec, specs_from_names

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
    planner = meta["planner"]
    # the options verify reads
    climb = ("mu_min", "mu_climb", "climb_wall_band", "climb_wall_ramp")
    for key in (*climb, "clearance_climb", "min_clearance", "settle_view_band", "image_margin"):
        if key in planner and not (is_num(planner[key]) and math.isfinite(planner[key])):
            raise bad(f"planner.{key}", "a finite number")
    share = planner.get("clearance_home_share", 0.0)
    if not (is_num(share) and 0 <= share <= 1):
        raise bad("planner.clearance_home_share", "a number in [0, 1]")
    if "min_clearance" in planner and planner["min_clearance"] < 0:
        raise bad("planner.min_clearance", "a number >= 0 [m]")
    if "collision_check" in planner and not isinstance(planner["collision_check"], bool):
        raise bad("planner.collision_check", "true or false")
    if planner.get("climb_profile", "sign") not in ("smooth", "sign"):
        raise bad("planner.climb_profile", '"smooth" or "sign"')
    if planner.get("climb_slope", "difference") not in ("analytic", "difference"):
        raise bad("planner.climb_slope", '"analytic" or "difference"')
    clear = meta.get("min_clearance_m")
    if clear is not None and not is_num(clear):
        raise bad("min_clearance_m", "a number [m] or null")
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
