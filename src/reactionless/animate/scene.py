"""What the animation shows, computed in Python: link world poses per sample (Pinocchio forward
kinematics), URDF visuals, camera images, targets, end-effector paths and base attitude drift.

The page (and the video renderer) only draw what :func:`scene_data` returns; nothing kinematic is
computed in JavaScript. Poses are ``[x, y, z, qx, qy, qz, qw]`` of each URDF link frame in the
world frame [m], quaternion in three.js order (x, y, z, w), rounded to 1e-9.
"""

from __future__ import annotations

import json
import math
import xml.etree.ElementTree as ET
import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from reactionless.animate.meshes import MeshError, read_mesh
from reactionless.errors import ReactionlessError
from reactionless.execute import attitude_angle
from reactionless.planfile import PlanFile, read_plan
from reactionless.servo import EyeInHandSystem

__all__ = [
    "EXECUTED_KEYS",
    "EXECUTION_FORMAT",
    "Motion",
    "load_motion",
    "on_plan_times",
    "urdf_visuals",
    "link_poses",
    "scene_data",
]

#: ``meta.format`` of an execution file (``reactionless execute``, docs/execution.md): its
#: ``time``, ``base_position``, ``base_quaternion``, ``joint_positions`` are the executed
#: motion; ``meta.plan_file`` names the plan it flew.
EXECUTION_FORMAT = "reactionless-execution"
EXECUTED_KEYS = ("base_position", "base_quaternion", "joint_positions")
DIGITS = 9


@dataclass(frozen=True)
class Motion:
    """A plan and, optionally, the motion executed from it (``executed_q`` (M, nq) at
    ``executed_time`` (M,) [s])."""

    plan: PlanFile
    executed_q: np.ndarray | None = None
    executed_time: np.ndarray | None = None


def _execution_meta(path: Path) -> tuple[dict[str, Any], dict[str, np.ndarray]] | None:
    """``(meta, arrays)`` when ``path`` is an execution file, else None (a plan file)."""
    try:
        with np.load(path, allow_pickle=False) as z:
            if "meta" not in z.files:
                return None
            meta = json.loads(str(z["meta"]))
            if not isinstance(meta, dict) or meta.get("format") != EXECUTION_FORMAT:
                return None
            return meta, {k: z[k] for k in z.files if k in (*EXECUTED_KEYS, "time")}
    except (OSError, ValueError, KeyError, zipfile.BadZipFile, EOFError):
        return None  # not an execution file: read_plan gives the precise one-line error


def load_motion(path: str | Path, plan: str | Path | None = None) -> Motion:
    """Read a plan file, or an execution file and the plan it flew (``plan``, else its
    ``meta.plan_file``, looked up as given and next to the execution file)."""
    p = Path(path)
    found = _execution_meta(p)
    if found is None:
        if plan is not None:
            raise ReactionlessError(f"{path}: not an execution file, so --plan is not used")
        return Motion(read_plan(p))
    meta, a = found
    missing = [k for k in (*EXECUTED_KEYS, "time") if k not in a]
    if missing:
        raise ReactionlessError(f"{path}: execution file lacks {', '.join(missing)}")
    if plan is None:
        named = Path(str(meta.get("plan_file", "")))
        candidates = [named, p.parent / named, p.parent / named.name]
        plan = next((c for c in candidates if c.is_file()), None)
        if plan is None:
            raise ReactionlessError(
                f"{path}: its plan file {str(named)!r} is not found; give it with --plan"
            )
    planfile = read_plan(plan)
    if list(meta.get("joint_names", planfile.meta["joint_names"])) != planfile.meta["joint_names"]:
        raise ReactionlessError(f"{path}: joint names differ from those of {plan}")
    q = np.hstack([np.asarray(a[k], float) for k in EXECUTED_KEYS])
    t = np.asarray(a["time"], float)
    if q.ndim != 2 or q.shape[1] != planfile.configurations().shape[1] or t.shape != (len(q),):
        raise ReactionlessError(f"{path}: executed arrays do not match the plan's robot")
    if len(q) == 0 or not (np.all(np.isfinite(q)) and np.all(np.isfinite(t))):
        raise ReactionlessError(f"{path}: executed motion is empty or has non-finite entries")
    return Motion(planfile, q, t)


def on_plan_times(motion: Motion) -> np.ndarray:
    """Indices of the executed samples nearest to each plan sample time (the page steps through
    the plan's samples; the execution may run at another rate)."""
    assert motion.executed_q is not None
    t = motion.plan.arrays["time"]
    et = motion.executed_time
    if et is None:  # sampled like the plan
        et = t[: len(motion.executed_q)]
    i = np.clip(np.searchsorted(et, t), 1, len(et) - 1) if len(et) > 1 else np.zeros(len(t), int)
    if len(et) > 1:
        i = np.where(np.abs(et[i - 1] - t) <= np.abs(et[i] - t), i - 1, i)
    return i.astype(int)


def _floats(text: str | None, n: int, default: float) -> list[float]:
    if not text:
        return [default] * n
    v = [float(x) for x in text.split()]
    if len(v) != n:
        raise ReactionlessError(f"URDF: expected {n} numbers, got {text!r}")
    return v


def _resolve(filename: str, mesh_dirs: list[Path]) -> Path:
    name = filename
    for prefix in ("package://", "file://"):
        if name.startswith(prefix):
            name = name[len(prefix) :]
    p = Path(name)
    if p.is_absolute() and p.exists():
        return p
    parts = p.parts
    for d in mesh_dirs:
        for k in range(len(parts)):  # package://pkg/meshes/x.stl: try pkg/meshes/x.stl, meshes/x...
            c = d.joinpath(*parts[k:])
            if c.exists():
                return c
    where = ", ".join(str(d) for d in mesh_dirs) or "no folder"
    raise MeshError(
        f"URDF mesh {filename!r} not found (looked in {where}); give its folder with --mesh-dir"
    )


def urdf_visuals(urdf_text: str, mesh_dirs=()) -> list[dict[str, Any]]:
    """The ``<visual>`` elements of a URDF: one dict per visual with ``link``, ``type``
    (box/cylinder/sphere/mesh), its size [m], ``xyz`` and ``quat`` (x, y, z, w) of the visual in
    the link frame, ``color`` (rgba); meshes carry ``vertices`` and ``faces`` (flat lists)."""
    root = ET.fromstring(urdf_text)
    materials = {}
    for m in root.findall("material"):
        c = m.find("color")
        if c is not None:
            materials[m.get("name")] = _floats(c.get("rgba"), 4, 1.0)
    dirs = [Path(d) for d in mesh_dirs]
    out = []
    for link in root.findall("link"):
        for vis in link.findall("visual"):
            o = vis.find("origin")
            xyz = _floats(o.get("xyz") if o is not None else None, 3, 0.0)
            rpy = _floats(o.get("rpy") if o is not None else None, 3, 0.0)
            quat = pin.Quaternion(pin.rpy.rpyToMatrix(*rpy)).coeffs().tolist()
            color = [0.7, 0.7, 0.7, 1.0]
            mat = vis.find("material")
            if mat is not None:
                c = mat.find("color")
                color = _floats(c.get("rgba"), 4, 1.0) if c is not None else color
                color = materials.get(mat.get("name"), color) if c is None else color
            g = vis.find("geometry")
            shape = next(iter(g), None) if g is not None else None
            if shape is None:
                continue
            v: dict[str, Any] = {"link": link.get("name"), "type": shape.tag, "xyz": xyz}
            v.update(quat=quat, color=color)
            if shape.tag == "box":
                v["size"] = _floats(shape.get("size"), 3, 0.0)
            elif shape.tag == "cylinder":
                v["radius"] = float(shape.get("radius", "0"))
                v["length"] = float(shape.get("length", "0"))
            elif shape.tag == "sphere":
                v["radius"] = float(shape.get("radius", "0"))
            elif shape.tag == "mesh":
                path = _resolve(shape.get("filename", ""), dirs)
                verts, faces = read_mesh(path, _floats(shape.get("scale"), 3, 1.0))
                v["vertices"] = np.round(verts, 6).ravel().tolist()
                v["faces"] = faces.ravel().tolist()
                v["file"] = path.name
            else:
                continue
            out.append(v)
    return out


def link_poses(robot, Q: np.ndarray, links: list[str]) -> np.ndarray:
    """(N, L, 7) world poses ``[x, y, z, qx, qy, qz, qw]`` of the named link frames at each
    configuration of ``Q`` (Pinocchio ``framesForwardKinematics``)."""
    model = robot.model
    data = model.createData()
    ids = [model.getFrameId(name, pin.BODY) for name in links]
    out = np.empty((len(Q), len(links), 7))
    for i, q in enumerate(Q):
        pin.framesForwardKinematics(model, data, q)
        for j, fid in enumerate(ids):
            out[i, j] = pin.SE3ToXYZQUAT(data.oMf[fid])
    return out


def _images(system: EyeInHandSystem, robot, Q: np.ndarray) -> list[dict[str, Any]]:
    """Per camera: projected target corners (N, k, 2) and centroid (N, 2) [px] along ``Q``."""
    corners: list[list[Any]] = [[] for _ in system.mounts]
    centroid: list[list[Any]] = [[] for _ in system.mounts]
    for q in Q:
        for k, o in enumerate(system.observe(robot.camera_poses(q))):
            corners[k].append(o.corners_px)
            centroid[k].append(o.values[:2])
    return [
        {"corners_px": np.round(c, 3).tolist(), "centroid_px": np.round(g, 3).tolist()}
        for c, g in zip(corners, centroid, strict=True)
    ]


def scene_data(motion: Motion, mesh_dirs=()) -> dict[str, Any]:
    """Everything the page draws, as JSON-ready lists (see the module docstring)."""
    plan = motion.plan
    system = plan.system()
    robot, mounts = system.robot, system.mounts
    a = plan.arrays
    Q = plan.configurations()
    slices = system.camera_slices()
    model = robot.model
    links = [f.name for f in model.frames if f.type == pin.BODY]
    dirs = list(mesh_dirs) + ([Path(plan.path).parent] if plan.path != "<memory>" else [])
    visuals = urdf_visuals(plan.meta["urdf"], dirs)

    def motion_block(t: np.ndarray, Qm: np.ndarray) -> dict[str, Any]:
        poses = link_poses(robot, Qm, links)
        ee = [np.array([robot.frame_placement(q, m.frame).translation for q in Qm]) for m in mounts]
        return {
            "time": np.round(t, 6).tolist(),
            "poses": np.round(poses.reshape(len(Qm), -1), DIGITS).tolist(),
            "drift_deg": [math.degrees(attitude_angle(Qm[0], q)) for q in Qm],
            "ee_paths": [np.round(p, 6).tolist() for p in ee],
            "images": _images(system, robot, Qm),
        }

    status = plan.meta.get("outcome", {}).get("status", "success")
    cams = []
    desired_px = a.get("desired_corners_px")
    s_d = a["desired_features"]
    start = system.observe(robot.camera_poses(Q[0]))
    for k, m in enumerate(mounts):
        cam = m.camera
        cams.append(
            {
                "name": m.name,
                "frame": m.frame,
                "fx": cam.fx,
                "fy": cam.fy,
                "cx": cam.cx,
                "cy": cam.cy,
                "width": cam.width,
                "height": cam.height,
                "target": np.asarray(m.target.corners).tolist(),
                "desired_px": None if desired_px is None else np.asarray(desired_px[k]).tolist(),
                "frustum_depth": float(np.mean(start[k].depths)),  # [m] to the target
                "desired_centroid": [float(x) for x in s_d[slices[k]][:2]],
            }
        )
    executed = None
    if motion.executed_q is not None:
        idx = on_plan_times(motion)
        executed = motion_block(a["time"], motion.executed_q[idx])
        executed["source_time"] = np.round(np.asarray(motion.executed_time)[idx], 6).tolist()
    return {
        "title": f"{Path(plan.path).name}: {robot.name}",
        "status": status,
        "reason": plan.meta.get("outcome", {}).get("reason", ""),
        "links": links,
        "base_link": _base_link(model),
        "visuals": visuals,
        "cameras": cams,
        "planned": motion_block(a["time"], Q),
        "executed": executed,
    }


def _base_link(model: pin.Model) -> str:
    """The root link of the URDF: the body frame attached to the free-flyer joint."""
    for f in model.frames:
        if f.type == pin.BODY and f.parentJoint == 1:
            return f.name
    raise ReactionlessError("no base link")
