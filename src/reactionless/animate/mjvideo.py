"""The ``"mujoco"`` video renderer: the animation's frames rendered by MuJoCo's offscreen
renderer (EGL here: ``MUJOCO_GL=egl``), from the same scene data as the page.

The model is kinematic, built with ``mujoco.MjSpec``: one *mocap* body per URDF link, carrying
that link's visuals (box, cylinder, sphere, mesh) as geoms with the visual's origin, and the
target plates as thin world geoms. Each frame sets the mocap poses to the link world poses of
the scene data (Pinocchio's forward kinematics, the poses the page draws), runs
``mj_kinematics`` and renders a fixed free camera that frames the whole motion. No inertia is
needed, so any plan (Table I as printed included) renders. Where no GL context can be made,
:func:`render_frames` raises :class:`RendererUnavailable` and the caller falls back to
matplotlib, saying so.
"""

from __future__ import annotations

import os
from typing import Any

import numpy as np

from reactionless.errors import ReactionlessError

__all__ = ["RendererUnavailable", "render_frames"]

_PLATE_THICKNESS = 0.005  # [m]


class RendererUnavailable(ReactionlessError):
    """MuJoCo or an offscreen GL context is not available on this machine."""


def _mujoco():
    os.environ.setdefault("MUJOCO_GL", "egl")
    try:
        import mujoco
    except ImportError as exc:  # pragma: no cover - mujoco is in the [sim] and [test] extras
        raise RendererUnavailable("the mujoco renderer needs `pip install '.[sim]'`") from exc
    return mujoco


def _quat_wxyz(xyzw) -> list[float]:
    x, y, z, w = (float(c) for c in xyzw)
    return [w, x, y, z]


def _add_visual(mujoco, spec, body, v: dict[str, Any], k: int) -> None:
    kw: dict[str, Any] = {
        "pos": [float(c) for c in v["xyz"]],
        "quat": _quat_wxyz(v["quat"]),
        "rgba": [float(c) for c in v["color"]],
        "contype": 0,
        "conaffinity": 0,
    }
    if v["type"] == "box":
        kw.update(type=mujoco.mjtGeom.mjGEOM_BOX, size=[float(s) / 2 for s in v["size"]])
    elif v["type"] == "cylinder":
        kw.update(type=mujoco.mjtGeom.mjGEOM_CYLINDER, size=[v["radius"], v["length"] / 2, 0])
    elif v["type"] == "sphere":
        kw.update(type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[v["radius"], 0, 0])
    elif v["type"] == "mesh":
        name = f"mesh{k}"
        spec.add_mesh(
            name=name,
            uservert=[float(c) for c in v["vertices"]],
            userface=[int(c) for c in v["faces"]],
        )
        kw.update(type=mujoco.mjtGeom.mjGEOM_MESH, meshname=name)
    else:
        return
    body.add_geom(**kw)


def _add_plate(mujoco, spec, corners: np.ndarray, k: int) -> None:
    """A target plate as a thin box spanning its (planar, rectangular or not) corners' extent in
    the plate's own frame."""
    c = np.asarray(corners, dtype=float)
    centre = c.mean(axis=0)
    e1 = c[1] - c[0]
    e1 /= np.linalg.norm(e1)
    n = np.cross(c[1] - c[0], c[2] - c[0])
    n /= np.linalg.norm(n)
    e2 = np.cross(n, e1)
    R = np.column_stack([e1, e2, n])
    local = (c - centre) @ R
    half = np.abs(local).max(axis=0)
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, R.ravel())
    spec.worldbody.add_geom(
        name=f"plate{k}",
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=[float(half[0]), float(half[1]), _PLATE_THICKNESS / 2],
        pos=[float(x) for x in centre],
        quat=[float(x) for x in quat],
        rgba=[0.95, 0.95, 0.2, 1.0],
        contype=0,
        conaffinity=0,
    )


def build_scene(D: dict[str, Any], width: int, height: int):
    """Compile the kinematic scene of the scene data ``D`` (see the module docstring); returns
    ``(model, mocap_id_of_link)``."""
    mujoco = _mujoco()
    spec = mujoco.MjSpec()
    spec.modelname = "reactionless-animation"
    spec.visual.global_.offwidth = int(width)
    spec.visual.global_.offheight = int(height)
    spec.visual.headlight.ambient = [0.45, 0.45, 0.45]
    spec.visual.headlight.diffuse = [0.6, 0.6, 0.6]
    bodies = {}
    for link in D["links"]:
        bodies[link] = spec.worldbody.add_body(name=f"link:{link}", mocap=True)
    for k, v in enumerate(D["visuals"]):
        if v["link"] in bodies:
            _add_visual(mujoco, spec, bodies[v["link"]], v, k)
    for k, cam in enumerate(D["cameras"]):
        _add_plate(mujoco, spec, np.asarray(cam["target"]), k)
    spec.worldbody.add_light(
        pos=[0, 0, 12], dir=[0, 0, -1], type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL
    )
    try:
        model = spec.compile()
    except Exception as exc:  # MuJoCo raises ValueError for a bad spec
        raise ReactionlessError(f"mujoco renderer: cannot build the scene: {exc}") from exc
    mocap = {link: int(model.body_mocapid[model.body(f"link:{link}").id]) for link in D["links"]}
    return model, mocap


def render_frames(
    D: dict[str, Any],
    indices: np.ndarray,
    centre: np.ndarray,
    radius: float,
    width: int = 640,
    height: int = 480,
) -> list[np.ndarray]:
    """Render the planned motion of the scene data ``D`` at sample ``indices``: (height, width,
    3) uint8 RGB images, seen by a free camera aimed at ``centre`` [m] from ``2.2 radius`` [m].

    Raises:
        RendererUnavailable: no offscreen GL context (the caller falls back to matplotlib).
    """
    mujoco = _mujoco()
    model, mocap = build_scene(D, width, height)
    data = mujoco.MjData(model)
    try:
        renderer = mujoco.Renderer(model, height=height, width=width)
    except Exception as exc:  # no EGL/OSMesa/GLFW context
        raise RendererUnavailable(f"no offscreen GL context for MuJoCo: {exc}") from exc
    cam = mujoco.MjvCamera()
    cam.type = mujoco.mjtCamera.mjCAMERA_FREE
    cam.lookat[:] = centre
    cam.distance = 2.2 * radius
    cam.azimuth, cam.elevation = -70.0, -28.0
    poses = D["planned"]["poses"]
    images = []
    try:
        for i in indices:
            row = poses[int(i)]
            for j, link in enumerate(D["links"]):
                x = row[7 * j : 7 * j + 7]
                data.mocap_pos[mocap[link]] = x[:3]
                data.mocap_quat[mocap[link]] = _quat_wxyz(x[3:7])
            mujoco.mj_kinematics(model, data)
            renderer.update_scene(data, camera=cam)
            images.append(np.array(renderer.render(), dtype=np.uint8))
    finally:
        renderer.close()
    return images
