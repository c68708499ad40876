"""What every camera of a system sees, in one fused call: projection, exact moments, features and
interaction matrices of all targets at once (the hot path of one law evaluation).

The equations are those of ``features.py`` (module docstring): ``X_c = R^T (X_w - p)`` for the
camera pose ``oMc = (R, p)`` (world from camera), ``(x, y) = (X_c/Z_c, Y_c/Z_c)``, the exact
moments of the projected polygon by Green's theorem (about its first vertex, for accuracy), the
plane ``1/Z = A x + B y + C`` of the target in the camera frame, and Chaumette's (2004) rows for
``x_g, y_g, a`` (``interaction.py``), the orientation row (``interaction.orientation_interaction``)
and the point rows of a corner, all converted to pixels.

How it is computed (issue 13, measured): one compiled kernel (:mod:`reactionless.jit`) does
every camera: the projection of each corner, the moments, the plane and the rows (the row
formulas are the kernels of ``interaction.py``, the third-order moments that of ``moments.py``:
one implementation each), writing the feature vector and interaction matrix of all cameras into
one array each, of which each :class:`Observation` holds views. The targets are padded to the
same corner count by repeating their last corner (the copies are never read). Before it, the
same loops on Python floats cost ~100 us per evaluation of two cameras, more than the
arithmetic: NumPy's per-call overhead (~1-5 us per call) dominates at this size.

Failure is flagged, never raised: ``in_front`` false when a corner has ``Z <= 0`` (depths are
then clamped to ``Z_MIN`` for the projection, so the numbers stay finite but are meaningless; a
corner with ``0 < Z < Z_MIN`` is clamped too); ``in_image`` false when a corner leaves the image
(closed interval ``[-0.5, width - 0.5] x [-0.5, height - 0.5]`` [px]); ``inset`` [px] is how far
the nearest corner lies inside that border (negative outside), so a margin check is
``inset >= margin``.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from reactionless.errors import VisionError
from reactionless.jit import kernel
from reactionless.vision.camera import PinholeCamera
from reactionless.vision.features import FeatureSpec
from reactionless.vision.interaction import _moment_rows, _orientation_row, _point_rows
from reactionless.vision.moments import Moments, _raw_moments_3, _unwrap
from reactionless.vision.target import PlanarTarget

__all__ = ["Observation", "Views", "observe", "Z_MIN"]

Z_MIN = 1e-9
"""Depth [m] substituted for ``Z < Z_MIN`` (a corner behind, or nearly at, the camera: flagged)."""
_D_MIN = 1e-12
"""Plane offset [m] substituted for an exactly zero one (camera centre on the target plane)."""

_DEFAULT_SPEC = FeatureSpec()


@dataclass(frozen=True, eq=False)
class Observation:
    """What one camera sees of its target at one pose. Arrays are views of the fused call's
    arrays, owned by it; do not modify them.

    Attributes:
        spec: the feature specification used.
        values: (m,) features ``[xg, yg, a(, alpha)(, p_i.x, p_i.y)]`` [px, px, px^2, rad, px,
            px].
        L: (m, 6) interaction matrix in pixel units, ``values_dot = L [v; w]`` with the camera
            twist in the camera frame ([px/m] and [px/rad] columns; area rows [px^2/m], ...).
        corners_px: (k, 2) projected corners ``(u, v)`` [px].
        depths: (k,) corner depths ``Z`` [m] in the camera frame (unclamped).
        points_cam: (k, 3) corners in the camera frame [m].
        moments_norm: exact moments of the projected polygon in normalised coordinates.
        plane: ``(A, B, C)`` [1/m], the target plane ``1/Z = A x + B y + C`` in the camera frame.
        in_front: every corner has ``Z > 0``.
        in_image: every corner lies inside the image (``PinholeCamera.contains``, margin 0).
        inset: distance [px] of the corner nearest the image border inside it (negative when a
            corner is outside): ``in_image`` is ``inset >= 0``.
    """

    spec: FeatureSpec
    values: np.ndarray
    L: np.ndarray
    corners_px: np.ndarray
    depths: np.ndarray
    points_cam: np.ndarray
    moments_norm: Moments
    plane: tuple[float, float, float]
    in_front: bool
    in_image: bool
    inset: float = math.nan

    @property
    def visible(self) -> bool:
        """``in_front`` and ``in_image``, a positive area, and finite features and ``L``."""
        return (
            self.in_front
            and self.in_image
            and self.moments_norm.m00 > 0.0
            and bool(np.isfinite(self.values).all())
            and bool(np.isfinite(self.L).all())
        )


class Views:
    """Cameras, their targets and feature specs, observed together by :meth:`observe`.

    Args:
        cameras, targets, specs: one of each per camera, in camera order.

    Raises:
        VisionError: different counts, or a spec's corner out of range for its target.
    """

    def __init__(
        self,
        cameras: Sequence[PinholeCamera],
        targets: Sequence[PlanarTarget],
        specs: Sequence[FeatureSpec],
    ):
        if not len(cameras) == len(targets) == len(specs):
            raise VisionError("one target and one feature spec per camera")
        for t, sp in zip(targets, specs, strict=True):
            k = t.corners.shape[0]
            if sp.corner is not None and sp.corner >= k:
                raise VisionError(
                    f"feature corner {sp.corner} out of range for a target with {k} corners"
                )
        self.cameras = tuple(cameras)
        self.targets = tuple(targets)
        self.specs = tuple(specs)
        self.m = sum(sp.size for sp in self.specs)
        self._k = [t.corners.shape[0] for t in self.targets]
        kmax = max(self._k, default=0)
        # (C, kmax, 3) corners [m], world frame; shorter targets padded with their last corner
        self._corners = np.array(
            [
                np.vstack([t.corners, np.repeat(t.corners[-1:], kmax - k, axis=0)])
                for t, k in zip(self.targets, self._k, strict=True)
            ]
        ).reshape(len(self.targets), kmax, 3)
        self._ks = np.array(self._k, dtype=np.int64)
        # per camera: (fx, fy, cx, cy) [px], the image border (width - 0.5, height - 0.5) [px]
        # (the lower one is -0.5), the target plane (n_w, d) with n_w . X = d [m], the
        # orientation flag and the corner feature (-1: none)
        self._intr = np.array([[c.fx, c.fy, c.cx, c.cy] for c in self.cameras]).reshape(-1, 4)
        self._hi = np.array([[c.width - 0.5, c.height - 0.5] for c in self.cameras]).reshape(-1, 2)
        self._planes = np.array(
            [[*t.normal.tolist(), float(t.offset)] for t in self.targets]
        ).reshape(-1, 4)
        self._orient = np.array([sp.orientation for sp in self.specs], dtype=np.bool_)
        self._corner = np.array(
            [-1 if sp.corner is None else sp.corner for sp in self.specs], dtype=np.int64
        )
        self._no_refs = np.full(len(self.cameras), math.nan)
        ends = np.cumsum([sp.size for sp in self.specs]).tolist()
        self._bounds = list(zip([0, *ends[:-1]], ends, strict=True))

    def observe(
        self, poses: Sequence[pin.SE3], alpha_refs: Sequence[float | None] | None = None
    ) -> tuple[tuple[Observation, ...], np.ndarray, np.ndarray]:
        """:meth:`observe_placements` from camera poses as ``pin.SE3``."""
        H = np.array([M.homogeneous for M in poses]).reshape(len(self.cameras), 4, 4)
        return self.observe_placements(H, alpha_refs)

    def observe_placements(
        self, H: np.ndarray, alpha_refs: Sequence[float | None] | None = None
    ) -> tuple[tuple[Observation, ...], np.ndarray, np.ndarray]:
        """Project every target into its camera and compute features and ``L``.

        Args:
            H: (C, 4, 4) camera poses, world from camera (``X_world = R X_cam + p``), as
                homogeneous transforms, one per camera.
            alpha_refs: per camera, with ``spec.orientation``, the reference [rad] the
                orientation is unwrapped against (the representative of ``alpha`` modulo ``pi``
                nearest it; pass the value at the previous pose of a motion to make ``alpha``
                continuous along it). ``None``: ``alpha`` in ``(-pi/2, pi/2]``.

        Returns:
            ``(observations, values, L)``: one :class:`Observation` per camera (check
            ``in_front`` / ``in_image`` / ``visible``), and the stacked feature vector (m,) and
            interaction rows (m, 6) of all cameras, of which the observations hold views.
        """
        refs = (
            self._no_refs
            if alpha_refs is None
            else np.array([math.nan if r is None else r for r in alpha_refs], dtype=float)
        )
        values, L, P, px, info = _observe(
            np.ascontiguousarray(H, dtype=float),
            self._corners,
            self._ks,
            self._planes,
            self._intr,
            self._hi,
            self._orient,
            self._corner,
            refs,
            self.m,
        )
        obs = []
        rows = info.tolist()
        for c, (a, b) in enumerate(self._bounds):
            k = self._k[c]
            m00, m10, m01, m20, m11, m02, c20, c11, c02, pA, pB, pC, front, inset = rows[c]
            obs.append(
                Observation(
                    spec=self.specs[c],
                    values=values[a:b],
                    L=L[a:b],
                    corners_px=px[c, :k],
                    depths=P[c, :k, 2],
                    points_cam=P[c, :k],
                    moments_norm=Moments(m00, m10, m01, m20, m11, m02, (c20, c11, c02)),
                    plane=(pA, pB, pC),
                    in_front=front > 0.0,
                    in_image=inset >= 0.0,
                    inset=inset,
                )
            )
        return tuple(obs), values, L


@kernel
def _observe(
    H: np.ndarray,
    corners: np.ndarray,
    ks: np.ndarray,
    planes: np.ndarray,
    intr: np.ndarray,
    hi: np.ndarray,
    orient: np.ndarray,
    corner: np.ndarray,
    refs: np.ndarray,
    m: int,
):
    """Every camera's projection, moments, features and interaction rows (pixels), in one call:
    ``(values (m,), L (m, 6), P (C, kmax, 3) camera-frame corners [m], px (C, kmax, 2) [px],
    info (C, 14))``, one row of ``info`` per camera: the normalised moments ``m00, m10, m01,
    m20, m11, m02, mu20, mu11, mu02``, the plane ``A, B, C`` [1/m], ``in_front`` (1.0 or 0.0)
    and ``inset`` [px] (one array: each array returned costs a boxing). Rows of ``P`` and ``px``
    past a camera's corner count are zero. Arguments: the arrays :class:`Views` keeps (its
    ``__init__``), ``refs`` the orientation references [rad] (NaN: none) and ``m`` the feature
    count."""
    C, kmax = corners.shape[0], corners.shape[1]
    values = np.empty(m)
    L = np.empty((m, 6))
    P = np.zeros((C, kmax, 3))
    px = np.zeros((C, kmax, 2))
    info = np.empty((C, 14))
    xy = np.empty((kmax, 2))
    r = 0
    for c in range(C):
        k = ks[c]
        fx, fy, cx, cy = intr[c, 0], intr[c, 1], intr[c, 2], intr[c, 3]
        # rows: R^T (X_w - p), camera frame [m]; normalised coordinates and pixels
        zmin = math.inf
        ins = math.inf
        for i in range(k):
            d0 = corners[c, i, 0] - H[c, 0, 3]
            d1 = corners[c, i, 1] - H[c, 1, 3]
            d2 = corners[c, i, 2] - H[c, 2, 3]
            for j in range(3):
                P[c, i, j] = d0 * H[c, 0, j] + d1 * H[c, 1, j] + d2 * H[c, 2, j]
            Z = P[c, i, 2]
            Zs = Z if Z > Z_MIN else Z_MIN
            x = P[c, i, 0] / Zs
            y = P[c, i, 1] / Zs
            xy[i, 0], xy[i, 1] = x, y
            u = x * fx + cx
            v = y * fy + cy
            px[c, i, 0], px[c, i, 1] = u, v
            zmin = min(zmin, Z)
            ins = min(ins, u + 0.5, v + 0.5, hi[c, 0] - u, hi[c, 1] - v)
        info[c, 12] = 1.0 if zmin > 0.0 else 0.0
        info[c, 13] = ins

        # Exact moments of the projected polygon, Green's theorem, about the first vertex.
        x0, y0 = xy[0, 0], xy[0, 1]
        xp = yp = 0.0
        s00 = s10 = s01 = s20 = s11 = s02 = 0.0
        for i in range(1, k + 1):
            ii = i if i < k else 0
            xq = xy[ii, 0] - x0
            yq = xy[ii, 1] - y0
            e = xp * yq - xq * yp
            s00 += e
            s10 += (xp + xq) * e
            s01 += (yp + yq) * e
            s20 += (xp * xp + xp * xq + xq * xq) * e
            s02 += (yp * yp + yp * yq + yq * yq) * e
            s11 += (xp * (yq + 2.0 * yp) + xq * (2.0 * yq + yp)) * e
            xp, yp = xq, yq
        if s00 < 0.0:  # clockwise image polygon: the region's moments are the negated sums
            s00, s10, s01, s20, s11, s02 = -s00, -s10, -s01, -s20, -s11, -s02
        a = 0.5 * s00
        if a > 0.0:
            gx = s10 / (3.0 * s00)  # (s10 / 6) / a
            gy = s01 / (3.0 * s00)
            n20 = s20 / (6.0 * s00) - gx * gx  # (s20 / 12) / a - gx^2
            n11 = s11 / (12.0 * s00) - gx * gy  # (s11 / 24) / a - gx gy
            n02 = s02 / (6.0 * s00) - gy * gy
        else:  # edge-on or collapsed: centroid of the vertices, no spread
            gx = 0.0
            gy = 0.0
            for i in range(k):
                gx += xy[i, 0]
                gy += xy[i, 1]
            gx = gx / k - x0
            gy = gy / k - y0
            n20 = n11 = n02 = 0.0
        xg = gx + x0
        yg = gy + y0

        # Target plane in the camera frame: n_c = R^T n, d_c = d - n.p; 1/Z = A x + B y + C.
        nx, ny, nz, d = planes[c, 0], planes[c, 1], planes[c, 2], planes[c, 3]
        d_c = d - (nx * H[c, 0, 3] + ny * H[c, 1, 3] + nz * H[c, 2, 3])
        if d_c == 0.0:
            d_c = _D_MIN
        A = (nx * H[c, 0, 0] + ny * H[c, 1, 0] + nz * H[c, 2, 0]) / d_c
        B = (nx * H[c, 0, 1] + ny * H[c, 1, 1] + nz * H[c, 2, 1]) / d_c
        Cc = (nx * H[c, 0, 2] + ny * H[c, 1, 2] + nz * H[c, 2, 2]) / d_c
        info[c, 9], info[c, 10], info[c, 11] = A, B, Cc

        # Chaumette 2004 rows for xg, yg, a (interaction.py), in pixels
        _moment_rows(a, xg, yg, n20, n11, n02, A, B, Cc, fx, fy, L, r)
        values[r] = fx * xg + cx
        values[r + 1] = fy * yg + cy
        values[r + 2] = fx * fy * a
        r += 3
        if orient[c]:  # orientation in pixels and its row (interaction.orientation_interaction)
            if a > 0.0:
                alpha = _orientation_row(_raw_moments_3(xy, k), A, B, Cc, fx, fy, L[r])
                values[r] = _unwrap(alpha, refs[c])
            else:
                L[r, :] = math.nan
                values[r] = math.nan
            r += 1
        ic = corner[c]
        if ic >= 0:
            xi, yi = xy[ic, 0], xy[ic, 1]
            Zi = P[c, ic, 2]
            _point_rows(xi, yi, 1.0 / (Zi if Zi > Z_MIN else Z_MIN), fx, fy, L, r)
            values[r] = fx * xi + cx
            values[r + 1] = fy * yi + cy
            r += 2
        info[c, 0] = a
        info[c, 1] = a * xg
        info[c, 2] = a * yg
        info[c, 3] = a * (n20 + xg * xg)
        info[c, 4] = a * (n11 + xg * yg)
        info[c, 5] = a * (n02 + yg * yg)
        info[c, 6] = a * n20
        info[c, 7] = a * n11
        info[c, 8] = a * n02
    return values, L, P, px, info


def observe(
    camera: PinholeCamera,
    target: PlanarTarget,
    oMc: pin.SE3,
    spec: FeatureSpec = _DEFAULT_SPEC,
    alpha_ref: float | None = None,
) -> Observation:
    """Project ``target`` into ``camera`` at pose ``oMc`` and compute features and ``L`` (one
    camera of :class:`Views`; see :meth:`Views.observe` for the arguments).

    Raises:
        VisionError: only for a configuration error: ``spec.corner`` out of range.
    """
    return _single(camera, target, spec).observe((oMc,), (alpha_ref,))[0][0]


@functools.lru_cache(maxsize=256)
def _single(camera: PinholeCamera, target: PlanarTarget, spec: FeatureSpec) -> Views:
    """The one-camera :class:`Views` of ``observe`` (built once per camera, target and spec:
    cameras and specs compare by value, targets by identity)."""
    return Views((camera,), (target,), (spec,))
