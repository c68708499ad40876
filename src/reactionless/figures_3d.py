"""3-D pictures of the robot with matplotlib: arms as polylines, the base as a cube, camera frusta,
targets (Fig. 3 of :mod:`reactionless.figures`, ``reactionless robot --figure``)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pinocchio as pin  # noqa: E402

from reactionless.planfile import atomic_write_bytes  # noqa: E402

__all__ = [
    "COLORS",
    "save",
    "robot_polylines",
    "draw_robot",
    "frustum_corners",
    "draw_frustum",
    "set_equal",
    "draw_model",
]

DPI = 90
COLORS = plt.rcParams["axes.prop_cycle"].by_key()["color"]


def save(fig, path: Path) -> Path:
    """Write ``fig`` as PNG atomically and close it."""

    def write(f):
        fig.savefig(f, dpi=DPI, format="png")

    atomic_write_bytes(path, write)
    plt.close(fig)
    return path


def robot_polylines(robot, q: np.ndarray) -> list[np.ndarray]:
    """World points [m] of each arm's chain, base origin to camera frame (one array per arm)."""
    model, data = robot.model, robot.model.createData()
    pin.framesForwardKinematics(model, data, q)
    lines = []
    for frame in robot.camera_frames:
        fid = model.getFrameId(frame)
        joints = [j for j in model.supports[model.frames[fid].parentJoint] if j >= 1]
        pts = [data.oMi[j].translation.copy() for j in joints]
        pts.append(data.oMf[fid].translation.copy())
        lines.append(np.array(pts))
    return lines


def base_box(robot) -> tuple[np.ndarray, np.ndarray]:
    """``(sides, centre)`` [m] of the base drawn: the root link's first ``<box>`` (visual, else
    collision) in the URDF, else a 0.5 m cube at the base origin."""
    import xml.etree.ElementTree as ET

    try:
        tree = ET.fromstring(robot.urdf)
    except ET.ParseError:
        return np.full(3, 0.5), np.zeros(3)
    children = {c.get("link") for c in tree.iter("child")}
    link = next((e for e in tree.iter("link") if e.get("name") not in children), None)
    for tag in ("visual", "collision"):
        for el in link.findall(tag) if link is not None else []:
            box = el.find("geometry/box")
            size = box.get("size") if box is not None else None
            if size:
                o = el.find("origin")
                xyz = o.get("xyz", "0 0 0") if o is not None else "0 0 0"
                return np.array(size.split(), float), np.array(xyz.split(), float)
    return np.full(3, 0.5), np.zeros(3)


def _cube(ax, R: np.ndarray, p: np.ndarray, size, color: str, alpha: float, ls: str) -> np.ndarray:
    """A box of ``size`` [m] (one side or three) centred at ``p``, axes ``R``; its corners."""
    h = np.broadcast_to(np.asarray(size, float) / 2, (3,))
    c = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]) * h
    w = c @ R.T + p
    for i in range(8):
        for j in range(i + 1, 8):
            if np.sum(np.abs(c[i] - c[j]) > 1e-9) == 1:
                ax.plot(*w[[i, j]].T, color=color, alpha=alpha, lw=1, ls=ls)
    return w


def set_equal(ax, pts: np.ndarray, margin: float = 1.05) -> None:
    """Equal axis scales on a 3-D axis holding ``pts``."""
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    c, r = (lo + hi) / 2, max((hi - lo).max() / 2 * margin, 1e-3)
    ax.set_xlim(c[0] - r, c[0] + r)
    ax.set_ylim(c[1] - r, c[1] + r)
    ax.set_zlim(c[2] - r, c[2] + r)
    ax.set_box_aspect((1, 1, 1))


def draw_robot(
    ax,
    robot,
    q: np.ndarray,
    color: str,
    alpha: float = 1.0,
    label: str | None = None,
    ls: str = "-",
    lw: float = 2.0,
):
    """Base cube and arms of ``robot`` at ``q`` on a 3-D axis; returns the points drawn."""
    R = pin.Quaternion(q[3:7]).toRotationMatrix()
    sides, centre = base_box(robot)
    pts = [q[:3][None], _cube(ax, R, q[:3] + R @ centre, sides, color, alpha, ls)]
    for k, line in enumerate(robot_polylines(robot, q)):
        ax.plot(
            *line.T,
            ls=ls,
            marker="o",
            color=color,
            alpha=alpha,
            ms=2.5,
            lw=lw,
            label=label if k == 0 else None,
        )
        pts.append(line)
    return np.vstack(pts)


def frustum_corners(camera, R: np.ndarray, p: np.ndarray, depth: float) -> np.ndarray:
    """(4, 3) world points [m] of the image corners at ``depth`` [m] along the optical axis of a
    camera at rotation ``R``, position ``p`` (camera frame: z optical axis, x right, y down)."""
    W, H = camera.width, camera.height
    px = np.array([[-0.5, -0.5], [W - 0.5, -0.5], [W - 0.5, H - 0.5], [-0.5, H - 0.5]])
    xy = camera.to_normalized(px)
    return np.hstack([xy * depth, np.full((4, 1), depth)]) @ R.T + p


def draw_frustum(ax, camera, M: pin.SE3, depth: float, color: str, label=None, alpha=1.0):
    """The viewing pyramid of ``camera`` at world pose ``M`` out to ``depth`` [m]."""
    far = frustum_corners(camera, M.rotation, M.translation, depth)
    o = M.translation
    for c in far:
        ax.plot(*np.vstack([o, c]).T, color=color, lw=0.8, alpha=alpha)
    ax.plot(*np.vstack([far, far[:1]]).T, color=color, lw=0.8, alpha=alpha, label=label)
    return far


def draw_model(robot, mounts, q: np.ndarray, path: str | Path, depth: float = 2.0) -> Path:
    """The robot at ``q`` with each camera's frustum out to ``depth`` [m] and its target
    (the picture of ``docs/model.md``; ``reactionless robot --figure PATH``)."""
    fig = plt.figure(figsize=(7.5, 6.4), layout="constrained")
    ax = fig.add_subplot(projection="3d")
    pts = [draw_robot(ax, robot, q, COLORS[0], 1.0, "robot at home")]
    for k, m in enumerate(mounts):
        M = robot.frame_placement(q, m.frame)
        far = draw_frustum(ax, m.camera, M, depth, COLORS[1], "camera frusta" if k == 0 else None)
        o = M.translation
        for j, col in enumerate(("r", "g", "b")):  # camera axes x (image right), y (down), z
            ax.plot(*np.vstack([o, o + 0.6 * M.rotation[:, j]]).T, color=col, lw=2)
        tc = np.vstack([m.target.corners, m.target.corners[:1]])
        ax.plot(*tc.T, color="red", lw=1.5, label="targets" if k == 0 else None)
        ax.text(*(o + [0, 0, 0.4]), m.name, fontsize=8)
        pts += [far, m.target.corners]
    set_equal(ax, np.vstack(pts))
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    ax.view_init(elev=35, azim=-60)
    arms = len(robot.camera_frames)
    what = "Dual-arm robot" if arms == 2 else f"Robot with {arms} arm(s)"
    ax.set_title(f"{what} at home; camera axes x red, y green, z blue")
    fig.legend(loc="outside lower center", ncol=3, fontsize=8, frameon=False)
    return save(fig, Path(path))
