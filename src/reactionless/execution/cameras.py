"""Camera images of the flight and the features measured from them.

Two renderers, one measurement:

``mujoco``
    MuJoCo's offscreen renderer (OpenGL through EGL: set ``MUJOCO_GL=egl``, the default here)
    draws each camera's view of the target plates (unlit, emissive: a pixel's value is its
    covered fraction, 4x multisampled by the GL driver). The camera pose is MuJoCo's.
``opencv``
    Where no GL context can be made: the project's renderer (``vision/render.py``, area coverage
    by 4 x 4 supersampling) draws the target polygon projected through the simulated camera pose
    (MuJoCo's ``cam_xpos``/``cam_xmat`` turned back into our camera convention).

Features are always measured from the image: centroid and area from OpenCV image moments
(``vision.moments.image_moments``); a corner feature from the image's outer contour,
simplified to a polygon (``cv2.approxPolyDP``) and refined to sub-pixel precision
(``cv2.cornerSubPix``), the corner nearest to the planned one. Optional measurement noise
(``noise_px``): Gaussian, standard deviation ``noise_px`` [px] on each centroid and corner
coordinate and ``noise_px * 2 sqrt(a_d)`` [px^2] on the area (the project's one-pixel scale of
the area, DESIGN section 5), so that every feature is perturbed by ``noise_px`` scaled pixels.
"""

from __future__ import annotations

from collections.abc import Sequence

import cv2
import numpy as np
import pinocchio as pin

from reactionless.errors import VisionError
from reactionless.execution.mjmodel import CV_TO_GL, MujocoRobot, import_mujoco
from reactionless.servo import CameraMount
from reactionless.vision import FeatureSpec
from reactionless.vision.moments import image_moments
from reactionless.vision.render import render_polygon

__all__ = ["CameraRig", "measure_features", "opencv_view"]


def measure_features(
    img: np.ndarray, spec: FeatureSpec, corner_hint: np.ndarray | None = None
) -> np.ndarray:
    """Features ``[xg, yg, a(, x_i, y_i)]`` [px, px^2] measured from one grey image (uint8).

    ``corner_hint`` (2,) [px]: where the corner feature is expected (the nearest image corner is
    taken). NaN features when the image shows nothing."""
    mom = image_moments(img)
    if not mom.m00 > 0.0:
        return np.full(spec.size, np.nan)
    out = [mom.xg, mom.yg, mom.m00]
    if spec.corner is not None:
        out += list(_corner(img, corner_hint if corner_hint is not None else mom.centroid))
    return np.array(out, dtype=float)


def _corner(img: np.ndarray, hint: np.ndarray) -> np.ndarray:
    """Image corner of the bright region nearest to ``hint`` [px], sub-pixel."""
    binary = (img >= 128).astype(np.uint8)
    contours, _ = cv2.findContours(binary, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    if not contours:
        return np.array([np.nan, np.nan])
    c = max(contours, key=cv2.contourArea)
    poly = cv2.approxPolyDP(c, 0.01 * cv2.arcLength(c, True), True).reshape(-1, 2)
    best = poly[np.argmin(np.linalg.norm(poly - np.asarray(hint)[None, :], axis=1))]
    pts = np.array([[best]], dtype=np.float32)
    crit = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 50, 1e-3)
    cv2.cornerSubPix(img, pts, (5, 5), (-1, -1), crit)
    return pts.reshape(2).astype(float)


def opencv_view(mount: CameraMount, oMc: pin.SE3) -> np.ndarray:
    """The OpenCV renderer's uint8 image of ``mount``'s target from camera pose ``oMc``."""
    cam = mount.camera
    P = (mount.target.corners - oMc.translation) @ oMc.rotation
    if P[:, 2].min() <= 0.0:
        return np.zeros((cam.height, cam.width), np.uint8)
    uv = P[:, :2] / P[:, 2:] * [cam.fx, cam.fy] + [cam.cx, cam.cy]
    try:
        return render_polygon(cam, uv, dtype=np.uint8)
    except VisionError:
        return np.zeros((cam.height, cam.width), np.uint8)


class CameraRig:
    """Renders every camera of a MuJoCo model and measures its features.

    ``renderer``: ``"auto"`` (MuJoCo if a GL context can be made, else OpenCV), ``"mujoco"`` or
    ``"opencv"``. :attr:`renderer` says which one is used; :attr:`why` why the fallback was
    taken."""

    def __init__(
        self,
        mj: MujocoRobot,
        mounts: Sequence[CameraMount],
        renderer: str = "auto",
    ):
        if renderer not in ("auto", "mujoco", "opencv"):
            raise VisionError(f"unknown renderer {renderer!r}; valid: auto, mujoco, opencv")
        self.mj = mj
        self.mounts = tuple(mounts)
        self.why = ""
        self._gl: list = []
        if renderer != "opencv":
            try:
                mujoco = import_mujoco()

                self._gl = [
                    mujoco.Renderer(mj.model, m.camera.height, m.camera.width) for m in self.mounts
                ]
            except Exception as exc:  # no GL context: any backend error
                if renderer == "mujoco":
                    raise VisionError(f"cannot make a GL context: {exc}") from exc
                self.why = f"no GL context ({type(exc).__name__}: {exc})".splitlines()[0]
                self._gl = []
        self.renderer = "mujoco" if self._gl else "opencv"

    def camera_pose(self, data, k: int) -> pin.SE3:
        """World-from-camera pose of camera ``k`` (our convention) from MuJoCo's camera."""
        cid = self.mj.camera_ids[k]
        R = np.asarray(data.cam_xmat[cid]).reshape(3, 3) @ CV_TO_GL
        return pin.SE3(R, np.asarray(data.cam_xpos[cid], dtype=float).copy())

    def images(self, data) -> list[np.ndarray]:
        """One uint8 grey image per camera of the state in ``data`` (kinematics computed)."""
        out = []
        for k, m in enumerate(self.mounts):
            if self._gl:
                r = self._gl[k]
                r.update_scene(data, camera=self.mj.camera_ids[k])
                out.append(np.ascontiguousarray(r.render()[:, :, 0]))
            else:
                out.append(opencv_view(m, self.camera_pose(data, k)))
        return out

    def close(self) -> None:
        for r in self._gl:
            r.close()
        self._gl = []
