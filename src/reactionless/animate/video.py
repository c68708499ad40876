"""A video of the animation: the same scene data as the page, drawn frame by frame with
matplotlib (Agg) and encoded to MP4 (H.264 through ``imageio-ffmpeg``) or GIF (Pillow).

Renderer ``"matplotlib"``: the 3-D view shows visuals as wireframes (box edges, cylinder axes,
mesh bounding boxes), camera frusta, target plates, the base frame and the end-effector paths up
to the current time; beside it, each camera's image with current and desired outlines and the
centroid trail, as on the page.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pinocchio as pin  # noqa: E402

from reactionless.animate.scene import Motion, scene_data  # noqa: E402
from reactionless.errors import ReactionlessError  # noqa: E402
from reactionless.figures_3d import frustum_corners  # noqa: E402
from reactionless.vision import PinholeCamera  # noqa: E402

__all__ = ["RENDERERS", "write_video"]

RENDERERS = ("auto", "mujoco", "matplotlib")
_EDGES = [(i, j) for i in range(8) for j in range(i + 1, 8) if bin(i ^ j).count("1") == 1]


def _pose(row: list[float], link: int) -> tuple[np.ndarray, np.ndarray]:
    x = np.asarray(row[7 * link : 7 * link + 7])
    return pin.Quaternion(x[6], x[3], x[4], x[5]).toRotationMatrix(), x[:3]


def _visual_segments(v: dict[str, Any]) -> np.ndarray:
    """(k, 2, 3) line segments of a visual in its link frame."""
    R = pin.Quaternion(v["quat"][3], *v["quat"][:3]).toRotationMatrix()
    p = np.asarray(v["xyz"])
    if v["type"] == "cylinder":
        h = v["length"] / 2
        seg = np.array([[[0, 0, -h], [0, 0, h]]])
    elif v["type"] == "sphere":
        seg = np.zeros((1, 2, 3))
    else:
        if v["type"] == "box":
            lo, hi = -np.asarray(v["size"]) / 2, np.asarray(v["size"]) / 2
        else:
            verts = np.asarray(v["vertices"]).reshape(-1, 3)
            lo, hi = verts.min(axis=0), verts.max(axis=0)
        c = np.array([[(lo, hi)[(i >> a) & 1][a] for a in range(3)] for i in range(8)])
        seg = np.array([[c[i], c[j]] for i, j in _EDGES])
    return seg @ R.T + p


def _frames(n: int, max_frames: int) -> np.ndarray:
    return np.unique(np.linspace(0, n - 1, min(n, max_frames)).round().astype(int))


class _Frames:
    """The figure of the video: artists made once, their data updated per frame (fast)."""

    def __init__(self, D: dict[str, Any], segs: list[tuple[int, np.ndarray, float]], lims):
        from mpl_toolkits.mplot3d.art3d import Line3DCollection

        self.D, self.segs = D, segs
        self.fig = fig = plt.figure(figsize=(12.8, 6.4), dpi=100)  # 1280 x 640 px, even for H.264
        ncam = len(D["cameras"])
        ax: Any = fig.add_axes((0.0, 0.0, 0.6, 0.92), projection="3d")
        self.motions = [("planned", D["planned"], "C0")]
        if D["executed"]:
            self.motions.append(("executed", D["executed"], "C1"))
        self.art: dict[str, Any] = {}
        for key, _M, col in self.motions:
            alpha = 1.0 if key == "planned" else 0.5
            widths = [w for _, seg, w in segs for _ in seg]
            self.art[key + ":robot"] = ax.add_collection3d(
                Line3DCollection([], colors=col, linewidths=widths, alpha=alpha), autolim=False
            )
            self.art[key + ":frusta"] = ax.add_collection3d(
                Line3DCollection([], colors="C4", linewidths=0.6, alpha=alpha), autolim=False
            )
            self.art[key + ":paths"] = [
                ax.plot([], [], [], color="C2" if key == "planned" else "C1", lw=1.5)[0]
                for _ in D["cameras"]
            ]
        self.art["base"] = [ax.plot([], [], [], color=c, lw=2)[0] for c in "rgb"]
        for cam in D["cameras"]:
            t = np.asarray(cam["target"])
            ax.plot(*np.vstack([t, t[:1]]).T, color="C3", lw=1.5)
        c, r = lims
        ax.set_xlim(c[0] - r, c[0] + r)
        ax.set_ylim(c[1] - r, c[1] + r)
        ax.set_zlim(c[2] - r, c[2] + r)
        ax.set_box_aspect((1, 1, 1))
        ax.view_init(elev=30, azim=-120)
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        ax.set_zlabel("z [m]")
        self.title = fig.suptitle("", fontsize=10)
        self.cams = [
            PinholeCamera(*(cam[k] for k in ("fx", "fy", "cx", "cy", "width", "height")))
            for cam in D["cameras"]
        ]
        h = 0.84 / ncam - 0.06
        for k, cam in enumerate(D["cameras"]):
            ia = fig.add_axes((0.64, 0.05 + (ncam - 1 - k) * (h + 0.08), 0.34, h))
            W, H = cam["width"], cam["height"]
            ia.add_patch(plt.Rectangle((-0.5, -0.5), W, H, fill=False, color="k", lw=1))
            if cam["desired_px"]:
                d = np.asarray(cam["desired_px"])
                ia.plot(*np.vstack([d, d[:1]]).T, "--", color="C3", lw=1.5)
            ia.plot(*cam["desired_centroid"], "x", color="C3", ms=8, mew=2)
            for key, _M, col in self.motions:
                self.art[f"{key}:outline{k}"] = ia.plot([], [], color=col, lw=2)[0]
                self.art[f"{key}:trail{k}"] = ia.plot([], [], color=col, lw=1)[0]
            ia.set_xlim(-0.5, W - 0.5)
            ia.set_ylim(H - 0.5, -0.5)
            ia.set_aspect("equal")
            ia.set_title(f"camera {cam['name']}", fontsize=9)
            ia.tick_params(labelsize=7)

    def draw(self, i: int) -> np.ndarray:
        D = self.D
        for key, M, _col in self.motions:
            j = min(i, len(M["poses"]) - 1)
            row = M["poses"][j]
            lines = []
            for link, seg, _w in self.segs:
                R, p = _pose(row, link)
                lines.extend(seg @ R.T + p)
            self.art[key + ":robot"].set_segments(lines)
            fr = []
            for cam, pinhole in zip(D["cameras"], self.cams, strict=True):
                R, p = _pose(row, D["links"].index(cam["frame"]))
                far = frustum_corners(pinhole, R, p, cam["frustum_depth"])
                fr += [np.array([p, c]) for c in far]
                fr += [np.array([far[n], far[(n + 1) % 4]]) for n in range(4)]
            self.art[key + ":frusta"].set_segments(fr)
            for line, path in zip(self.art[key + ":paths"], M["ee_paths"], strict=True):
                P = np.asarray(path[: j + 1])
                line.set_data_3d(P[:, 0], P[:, 1], P[:, 2])
            for k, img in enumerate(M["images"]):
                uv = np.asarray(img["corners_px"][j])
                self.art[f"{key}:outline{k}"].set_data(*np.vstack([uv, uv[:1]]).T)
                self.art[f"{key}:trail{k}"].set_data(*np.asarray(img["centroid_px"][: j + 1]).T)
        R, p = _pose(D["planned"]["poses"][i], D["links"].index(D["base_link"]))
        for k, line in enumerate(self.art["base"]):
            e = p + 0.6 * R[:, k]
            line.set_data_3d([p[0], e[0]], [p[1], e[1]], [p[2], e[2]])
        P = D["planned"]
        status = "" if D["status"] == "success" else f" [{D['status'].upper()} plan, partial]"
        drift = f"base attitude drift {P['drift_deg'][i]:.2e} deg"
        if D["executed"]:
            ex = D["executed"]["drift_deg"]
            drift += f" (executed {ex[min(i, len(ex) - 1)]:.2e})"
        self.title.set_text(f"{D['title']}{status}   t = {P['time'][i]:.2f} s   {drift}")
        self.fig.canvas.draw()
        canvas: Any = self.fig.canvas
        return np.asarray(canvas.buffer_rgba())[..., :3].copy()


def _limits(D: dict[str, Any]) -> tuple[np.ndarray, float]:
    pts = [np.asarray(c["target"]) for c in D["cameras"]]
    pts += [np.asarray(p) for p in D["planned"]["ee_paths"]]
    base = D["links"].index(D["base_link"])
    pts.append(np.asarray([row[7 * base : 7 * base + 3] for row in D["planned"]["poses"]]))
    allp = np.vstack(pts)
    lo, hi = allp.min(axis=0), allp.max(axis=0)
    return (lo + hi) / 2, float((hi - lo).max() / 2 * 1.1 + 0.5)


def write_video(
    motion: Motion,
    out: str | Path,
    renderer: str = "auto",
    fps: int = 15,
    max_frames: int = 100,
    mesh_dirs=(),
) -> tuple[Path, str]:
    """Render the animation to ``out`` (``.mp4`` or ``.gif``, written atomically); returns the
    path and the name of the renderer used.

    ``renderer``: ``"mujoco"`` (MuJoCo's offscreen renderer: the 3-D view with the robot's
    visuals and the target plates, ``animate/mjvideo.py``), ``"matplotlib"`` (the 3-D view as
    wireframes beside each camera's image) or ``"auto"``: MuJoCo where an offscreen GL context
    can be made (EGL here), else matplotlib, and the returned name says why."""
    path = Path(out)
    ext = path.suffix.lower()
    if ext not in (".mp4", ".gif"):
        raise ReactionlessError(f"--video: {path.name}: choose a .mp4 or .gif file")
    if renderer not in RENDERERS:
        raise ReactionlessError(f"unknown renderer {renderer!r}; choose one of {RENDERERS}")
    D = scene_data(motion, mesh_dirs)
    indices = _frames(len(D["planned"]["time"]), max_frames)
    images, used = None, "matplotlib"
    if renderer in ("auto", "mujoco"):
        from reactionless.animate.mjvideo import RendererUnavailable, render_frames

        centre, radius = _limits(D)
        try:
            images, used = render_frames(D, indices, centre, radius), "mujoco"
        except RendererUnavailable as exc:
            if renderer == "mujoco":
                raise
            used = f"matplotlib (mujoco unavailable: {exc})"
    if images is None:
        images = _matplotlib_frames(D, indices)
    _encode(images, path, ext, fps)
    return path, used


def _matplotlib_frames(D: dict[str, Any], indices: np.ndarray) -> list[np.ndarray]:
    segs = []
    for v in D["visuals"]:
        width = 1.0 if v["type"] in ("box", "mesh") else 3.0
        segs.append((D["links"].index(v["link"]), _visual_segments(v), width))
    frames = _Frames(D, segs, _limits(D))
    images = [frames.draw(int(i)) for i in indices]
    plt.close(frames.fig)
    return images


def _encode(images: list[np.ndarray], path: Path, ext: str, fps: int) -> None:
    """Encode RGB frames to MP4 (H.264) or GIF, atomically."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, suffix=ext)
    os.close(fd)
    try:
        if ext == ".mp4":
            try:
                import imageio_ffmpeg
            except ImportError:
                raise ReactionlessError(
                    f"--video {path.name}: MP4 needs `pip install '.[video]'` "
                    "(imageio-ffmpeg); or write a .gif"
                ) from None

            h, w = images[0].shape[:2]
            writer = imageio_ffmpeg.write_frames(
                tmp, (w, h), fps=fps, codec="libx264", pix_fmt_out="yuv420p", quality=6
            )
            writer.send(None)
            for im in images:
                writer.send(np.ascontiguousarray(im))
            writer.close()
        else:
            from PIL import Image

            gif = [Image.fromarray(im).quantize(colors=64) for im in images]
            gif[0].save(
                tmp,
                format="GIF",
                save_all=True,
                append_images=gif[1:],
                duration=int(1000 / fps),
                loop=0,
            )
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
