"""Pinhole camera: intrinsics, image size and the pixel <-> normalised coordinate maps.

Camera frame (computer-vision convention, DESIGN.md section 1): ``z`` is the optical axis pointing
at the scene, ``x`` points to image right, ``y`` to image down. A point ``(X, Y, Z)`` [m] in the
camera frame has normalised image coordinates ``(x, y) = (X/Z, Y/Z)`` [-] and pixel coordinates

.. math::

    u = f_x x + c_x, \\qquad v = f_y y + c_y \\qquad [px].

Pixel-centre convention (the one of OpenCV's ``fillPoly`` and ``moments``): pixel ``(i, j)``
(column ``i``, row ``j``, array element ``img[j, i]``) is the unit square centred on the integer
point ``(u, v) = (i, j)``. The image of ``width x height`` pixels therefore covers the rectangle
``[-0.5, width - 0.5] x [-0.5, height - 0.5]`` [px], and its geometric centre is
``((width - 1)/2, (height - 1)/2)``; the default principal point is put there.

The interaction matrices built on top of this camera follow Chaumette, "Image moments: a general
and useful set of features for visual servoing", IEEE T-RO 20(4), 2004 (see ``interaction.py``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from reactionless.errors import VisionError

__all__ = ["PinholeCamera"]


def _as_points(points: np.ndarray, what: str) -> np.ndarray:
    arr = np.asarray(points, dtype=float)
    if arr.ndim != 2 or arr.shape[1] != 2:
        raise VisionError(f"{what} must have shape (k, 2), got {arr.shape}")
    return arr


@dataclass(frozen=True)
class PinholeCamera:
    """Intrinsics and image size of an ideal (distortion-free) pinhole camera.

    Attributes:
        fx: focal length along image x, [px]; positive, finite.
        fy: focal length along image y, [px]; positive, finite.
        cx: principal point, image x, [px]; finite (it may lie outside the image).
        cy: principal point, image y, [px]; finite.
        width: image width, [px]; a positive integer.
        height: image height, [px]; a positive integer.

    Raises:
        VisionError: on a non-positive or non-finite focal length, a non-finite principal point,
            or an image size that is not a positive integer.
    """

    fx: float
    fy: float
    cx: float
    cy: float
    width: int
    height: int
    # Cached arrays for the vectorised maps (not part of equality or repr).
    _f: np.ndarray = field(init=False, repr=False, compare=False)
    _c: np.ndarray = field(init=False, repr=False, compare=False)
    _hi: np.ndarray = field(init=False, repr=False, compare=False)
    _scale3: np.ndarray = field(init=False, repr=False, compare=False)
    _scale5: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        for name in ("fx", "fy"):
            value = getattr(self, name)
            if not _is_real(value) or not math.isfinite(value) or value <= 0.0:
                raise VisionError(f"camera {name} must be positive and finite [px], got {value!r}")
        for name in ("cx", "cy"):
            value = getattr(self, name)
            if not _is_real(value) or not math.isfinite(value):
                raise VisionError(f"camera {name} must be finite [px], got {value!r}")
        for name in ("width", "height"):
            value = getattr(self, name)
            if (
                isinstance(value, bool)
                or not _is_real(value)
                or not math.isfinite(value)
                or value != int(value)
                or value <= 0
            ):
                raise VisionError(f"camera {name} must be a positive integer [px], got {value!r}")
            object.__setattr__(self, name, int(value))
        for name in ("fx", "fy", "cx", "cy"):
            object.__setattr__(self, name, float(getattr(self, name)))
        fx, fy = self.fx, self.fy
        cached = {
            "_f": np.array([fx, fy]),
            "_c": np.array([self.cx, self.cy]),
            "_hi": np.array([self.width - 0.5, self.height - 0.5]),
            # Row scales normalised -> pixel of [xg, yg, a] and [xg, yg, a, x_i, y_i].
            "_scale3": np.array([[fx], [fy], [fx * fy]]),
            "_scale5": np.array([[fx], [fy], [fx * fy], [fx], [fy]]),
        }
        for name, arr in cached.items():
            arr.flags.writeable = False
            object.__setattr__(self, name, arr)

    @classmethod
    def default(cls) -> PinholeCamera:
        """A VGA camera: ``fx = fy = 800`` [px], 640 x 480 [px], principal point at the image centre
        ``(cx, cy) = (319.5, 239.5)`` [px] (pixel-centre convention). Horizontal field of view
        ``2 atan(320/800)`` = 43.6 deg."""
        return cls(fx=800.0, fy=800.0, cx=319.5, cy=239.5, width=640, height=480)

    @property
    def K(self) -> np.ndarray:
        """The 3x3 intrinsic matrix ``[[fx, 0, cx], [0, fy, cy], [0, 0, 1]]`` (a new array)."""
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    def to_pixels(self, xy_norm: np.ndarray) -> np.ndarray:
        """Map normalised coordinates ``(x, y)`` [-], shape (k, 2), to pixels ``(u, v)`` [px]."""
        return _as_points(xy_norm, "normalised points") * self._f + self._c

    def to_normalized(self, uv_px: np.ndarray) -> np.ndarray:
        """Map pixel coordinates ``(u, v)`` [px], shape (k, 2), to normalised ``(x, y)`` [-]."""
        return (_as_points(uv_px, "pixel points") - self._c) / self._f

    def contains(self, uv_px: np.ndarray, margin: float = 0.0) -> np.ndarray:
        """Which points lie inside the image, at least ``margin`` [px] from its border.

        The image border is the outer edge of the border pixels (pixel-centre convention):
        a point is inside when ``-0.5 + margin <= u <= width - 0.5 - margin`` and
        ``-0.5 + margin <= v <= height - 0.5 - margin`` (closed intervals). A negative margin
        accepts points that far outside the image.

        Args:
            uv_px: pixel coordinates, shape (k, 2) [px].
            margin: distance to keep from the border [px].

        Returns:
            Boolean array of shape (k,). Non-finite points are outside.
        """
        uv = _as_points(uv_px, "pixel points")
        lo = -0.5 + margin
        return (
            (uv[:, 0] >= lo)
            & (uv[:, 0] <= self.width - 0.5 - margin)
            & (uv[:, 1] >= lo)
            & (uv[:, 1] <= self.height - 0.5 - margin)
        )


def _is_real(value: object) -> bool:
    return isinstance(value, int | float | np.integer | np.floating)
