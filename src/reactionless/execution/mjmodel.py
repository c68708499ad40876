"""The plan's robot as a MuJoCo model, built through ``mujoco.MjSpec`` from Pinocchio's parse.

MuJoCo's own URDF import fixes the root link to the world and drops visuals, so the model is
built body by body from the Pinocchio model of the stored URDF (``FreeFloatingRobot.model``):

- the root link gets a free joint; every Pinocchio joint below it becomes a MuJoCo body placed
  at ``jointPlacements[i]`` in its parent body, with a hinge (revolute) or slide (prismatic)
  joint at the body origin along the joint axis, and the joint limits of the URDF;
- each body's inertial is Pinocchio's inertia of that joint, exactly (fixed links merged by the
  URDF parser, as Pinocchio does): mass, centre of mass and the full rotational inertia about
  the centre of mass, in the body frame (``explicitinertial``);
- gravity zero, contacts disabled, no damping, armature or friction: only the rigid-body
  dynamics of a free-floating system;
- each camera frame gets a MuJoCo camera. MuJoCo cameras look along their ``-z`` axis with
  ``y`` up; ours (DESIGN section 1) look along ``+z`` with ``y`` down, so the MuJoCo camera is
  our frame turned by pi about its ``x`` axis (``quat = (0, 1, 0, 0)`` relative to our frame).

State maps. MuJoCo's free joint has ``qpos = [p; quat (w, x, y, z)]`` and
``qvel = [v (world axes); w (body axes)]``; Pinocchio's free-flyer has ``q = [p; quat (x, y, z,
w)]`` and ``v = [v (body axes); w (body axes)]``. So ``v_mj = T v_pin`` with ``T =
diag(R, I, I)``, and the mass matrices satisfy ``M_pin = T^T M_mj T`` (tested).
"""

from __future__ import annotations

import os
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from reactionless.errors import ModelError
from reactionless.robot import FreeFloatingRobot

__all__ = [
    "MujocoRobot",
    "build_mujoco",
    "check_physical",
    "import_mujoco",
    "to_mujoco_state",
    "from_mujoco_state",
]

#: relative tolerance of the triangle inequality and positive definiteness checks
_PHYS_TOL = 1e-9


def import_mujoco():
    """The ``mujoco`` module, or a one-line :class:`ModelError` naming the ``[sim]`` extra."""
    os.environ.setdefault("MUJOCO_GL", "egl")  # offscreen rendering without a display
    try:
        import mujoco
    except ImportError as exc:  # pragma: no cover - depends on the installation
        raise ModelError(
            "the mujoco engine needs the 'mujoco' package: pip install 'reactionless[sim]'"
        ) from exc
    return mujoco


def check_physical(robot: FreeFloatingRobot) -> None:
    """Raise :class:`ModelError` (one line, naming the ``physical`` variant) unless every moving
    body has a positive mass and a rotational inertia that a rigid body can have: positive
    definite, principal moments obeying the triangle inequality ``I1 + I2 >= I3``. The base is
    checked the same way. (Table I as printed fails: link 7 has no mass and several links have
    a single non-zero moment.)"""
    model = robot.model
    links = list(robot.link_masses)
    bad = []
    for i in range(1, model.njoints):
        inertia = model.inertias[i]
        m = float(inertia.mass)
        lam = np.linalg.eigvalsh(np.asarray(inertia.inertia))
        scale = max(float(np.abs(lam).max()), 1e-300)
        if not (m > 0.0):
            bad.append(f"link {links[i - 1]}: mass {m:g} kg")
        elif lam[0] <= _PHYS_TOL * scale:
            bad.append(f"link {links[i - 1]}: inertia not positive definite")
        elif lam[0] + lam[1] < lam[2] * (1.0 - _PHYS_TOL):
            bad.append(f"link {links[i - 1]}: principal moments violate I1 + I2 >= I3")
    if bad:
        raise ModelError(
            f"the robot's inertias are not physical ({bad[0]}"
            + (f", and {len(bad) - 1} more" if len(bad) > 1 else "")
            + "); a dynamic execution needs a physical robot: plan on the built-in 'physical' "
            'variant (e.g. --scenario symmetric-physical, or [robot] builtin = "physical")'
        )


@dataclass
class MujocoRobot:
    """A compiled MuJoCo model of a :class:`FreeFloatingRobot` (with optional target plates).

    Attributes:
        model: ``mujoco.MjModel``.
        camera_ids: MuJoCo camera index of each robot camera frame, in order.
        dof_joint: MuJoCo dof index of each robot joint (``theta`` order).
        qpos_joint: MuJoCo qpos index of each robot joint.
    """

    model: object
    camera_ids: tuple[int, ...]
    dof_joint: np.ndarray
    qpos_joint: np.ndarray


def _axis(jmodel) -> tuple[str, np.ndarray]:
    """MuJoCo joint kind ('hinge' | 'slide') and axis of a Pinocchio 1-dof joint."""
    short = jmodel.shortname()
    if jmodel.nq == 1 and short in ("JointModelRevoluteUnaligned", "JointModelPrismaticUnaligned"):
        kind = "hinge" if "Revolute" in short else "slide"
        return kind, np.asarray(jmodel.extract().axis, dtype=float)
    if jmodel.nq == 1 and short[:-1] in ("JointModelR", "JointModelP"):
        return ("hinge" if short[-2] == "R" else "slide"), np.eye(3)["XYZ".index(short[-1])]
    raise ModelError(f"joint type {short} is not supported by the mujoco engine")


def _quat_wxyz(R: np.ndarray) -> list[float]:
    x, y, z, w = pin.Quaternion(R).coeffs()
    return [float(w), float(x), float(y), float(z)]


def _inertial(body, inertia: pin.Inertia) -> None:
    I = np.asarray(inertia.inertia)
    body.explicitinertial = True
    body.mass = float(inertia.mass)
    body.ipos = [float(c) for c in inertia.lever]
    body.iquat = [1.0, 0.0, 0.0, 0.0]
    body.fullinertia = [I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2]]


#: our camera frame (z forward, y down) -> MuJoCo camera frame (-z forward, y up)
CV_TO_GL = np.diag([1.0, -1.0, -1.0])


def build_mujoco(
    robot: FreeFloatingRobot,
    timestep: float,
    cameras: list[dict] | None = None,
    plates: list[np.ndarray] | None = None,
) -> MujocoRobot:
    """Compile the free-floating robot (see the module docstring) with a ``timestep`` [s]
    (4th-order Runge-Kutta integrator).

    ``cameras`` (one dict per robot camera frame, ``fx, fy, cx, cy, width, height`` [px]) sets
    each MuJoCo camera's intrinsics in pixels; ``plates`` adds each target polygon (world
    corners [m], (k, 3)) as an unlit, emissive white mesh with no collision, so that an image's
    intensity is the covered fraction of each pixel, without shading."""
    mujoco = import_mujoco()
    check_physical(robot)
    model = robot.model
    spec = mujoco.MjSpec()
    spec.modelname = robot.name
    spec.option.timestep = float(timestep)
    spec.option.gravity = [0.0, 0.0, 0.0]
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_RK4
    spec.option.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
    spec.compiler.autolimits = True
    spec.compiler.degree = False  # joint ranges in radians (MJCF default: degrees)
    bodies = {}
    base = spec.worldbody.add_body(name=model.names[1])
    base.add_freejoint(name="root")
    _inertial(base, model.inertias[1])
    bodies[1] = base
    for i in range(2, model.njoints):
        parent = bodies[model.parents[i]]
        M = model.jointPlacements[i]
        body = parent.add_body(
            name=model.names[i] + "_body",
            pos=[float(c) for c in M.translation],
            quat=_quat_wxyz(M.rotation),
        )
        kind, axis = _axis(model.joints[i])
        j = body.add_joint(name=model.names[i])
        j.type = mujoco.mjtJoint.mjJNT_HINGE if kind == "hinge" else mujoco.mjtJoint.mjJNT_SLIDE
        j.axis = [float(c) for c in axis]
        iq = model.joints[i].idx_q
        lo, hi = float(model.lowerPositionLimit[iq]), float(model.upperPositionLimit[iq])
        if np.isfinite(lo) and np.isfinite(hi) and lo < hi:
            j.limited = mujoco.mjtLimited.mjLIMITED_TRUE
            j.range = [lo, hi]
        _inertial(body, model.inertias[i])
        bodies[i] = body
    for k, fname in enumerate(robot.camera_frames):
        fr = model.frames[model.getFrameId(fname)]
        cam = bodies[fr.parentJoint].add_camera(
            name=f"cam{k}",
            pos=[float(c) for c in fr.placement.translation],
            quat=_quat_wxyz(fr.placement.rotation @ CV_TO_GL),
        )
        if cameras is not None:
            _intrinsics(cam, cameras[k])
    if cameras:
        spec.visual.global_.offwidth = max(int(c["width"]) for c in cameras)
        spec.visual.global_.offheight = max(int(c["height"]) for c in cameras)
    if plates:
        _add_plates(mujoco, spec, plates)
    m = spec.compile()
    cam_ids = tuple(int(m.camera(f"cam{k}").id) for k in range(len(robot.camera_frames)))
    names = robot.joint_names
    dof = np.array([m.jnt_dofadr[m.joint(n).id] for n in names], dtype=np.int64)
    qp = np.array([m.jnt_qposadr[m.joint(n).id] for n in names], dtype=np.int64)
    return MujocoRobot(m, cam_ids, dof, qp)


def _intrinsics(cam, c: dict) -> None:
    """Pinhole intrinsics in pixels: vertical field of view from ``fy``, and, through MuJoCo's
    intrinsic camera model, ``fx``, ``fy`` and the principal point. OpenGL pixel ``i`` has its
    centre at ``i + 1/2`` from the image edge, ours at ``u = i``: our ``(W - 1)/2`` is the
    image centre (see ``vision/camera.py``)."""
    w, h = int(c["width"]), int(c["height"])
    cam.fovy = float(np.degrees(2.0 * np.arctan(0.5 * h / float(c["fy"]))))
    cam.resolution = [w, h]
    # sensor 1 mm per pixel (any length works: MuJoCo converts pixels with resolution)
    cam.sensor_size = [w * 1e-3, h * 1e-3]
    cam.focal_pixel = [float(c["fx"]), float(c["fy"])]
    # measured: MuJoCo 3.3-4.0 shifts the image by minus this offset (test_execution_render)
    cam.principal_pixel = [0.5 * (w - 1) - float(c["cx"]), 0.5 * (h - 1) - float(c["cy"])]


def _add_plates(mujoco, spec, plates: list[np.ndarray]) -> None:
    """Target polygons as emissive, unlit, two-sided flat meshes on the world body; no lights,
    no headlight, black background, so that a pixel's value is its covered fraction."""
    spec.visual.headlight.ambient = [0.0, 0.0, 0.0]
    spec.visual.headlight.diffuse = [0.0, 0.0, 0.0]
    spec.visual.headlight.specular = [0.0, 0.0, 0.0]
    spec.visual.headlight.active = 0
    spec.visual.map.znear = 1e-3
    spec.visual.map.zfar = 1e4
    spec.visual.quality.offsamples = 4
    spec.add_material(
        name="plate", rgba=[1.0, 1.0, 1.0, 1.0], emission=1.0, specular=0.0, shininess=0.0
    )
    for k, corners in enumerate(plates):
        P = np.asarray(corners, dtype=float)
        n = P.shape[0]
        c = P.mean(axis=0)
        # two copies of the (convex, planar) polygon, a hair apart along its normal, so that the
        # mesh has a volume for MuJoCo's compiler; both faces are seen edge-free from a camera
        normal = np.cross(P[1] - P[0], P[2] - P[0])
        normal /= np.linalg.norm(normal)
        eps = 1e-6
        verts = np.vstack([P - c + eps * normal, P - c - eps * normal])
        faces = []
        for i in range(1, n - 1):
            faces += [0, i, i + 1]
            faces += [n, n + i + 1, n + i]
        for i in range(n):
            j = (i + 1) % n
            faces += [i, n + i, n + j, i, n + j, j]
        mesh = spec.add_mesh(name=f"plate{k}")
        mesh.uservert = verts.ravel().tolist()
        mesh.userface = faces
        geom = spec.worldbody.add_geom(
            name=f"plate{k}",
            type=mujoco.mjtGeom.mjGEOM_MESH,
            meshname=f"plate{k}",
            pos=[float(x) for x in c],
            material="plate",
            contype=0,
            conaffinity=0,
        )
        geom.mass = 1.0


def to_mujoco_state(q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Pinocchio ``(q, v)`` -> MuJoCo ``(qpos, qvel)`` (robot joints in Pinocchio order, which
    is the MuJoCo order of a model built by :func:`build_mujoco`)."""
    qpos = np.concatenate([q[:3], [q[6]], q[3:6], q[7:]])
    R = pin.Quaternion(q[3:7]).toRotationMatrix()
    qvel = np.concatenate([R @ v[:3], v[3:]])
    return qpos, qvel


def from_mujoco_state(qpos: np.ndarray, qvel: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """MuJoCo ``(qpos, qvel)`` -> Pinocchio ``(q, v)``, quaternion normalised."""
    quat = np.array([qpos[4], qpos[5], qpos[6], qpos[3]])
    quat /= np.linalg.norm(quat)
    q = np.concatenate([qpos[:3], quat, qpos[7:]])
    R = pin.Quaternion(quat).toRotationMatrix()
    v = np.concatenate([R.T @ qvel[:3], qvel[3:]])
    return q, v
