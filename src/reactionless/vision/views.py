"""What every camera of a system sees, in one fused call: projection, exact moments, features and
interaction matrices of all targets at once (the hot path of one law evaluation).

The equations are those of ``features.py`` (module docstring): ``X_c = R^T (X_w - p)`` for the
camera pose ``oMc = (R, p)`` (world from camera), ``(x, y) = (X_c/Z_c, Y_c/Z_c)``, the exact
moments of the projected polygon by Green's theorem (about its first vertex, for accuracy), the
plane ``1/Z = A x + B y + C`` of the target in the camera frame, and Chaumette's (2004) rows for
``x_g, y_g, a`` (``interaction.py``), the orientation row (``interaction.orientation_interaction``)
and the point rows of a corner, all converted to pixels.

How it is computed (issue 13, measured): the projection of every corner of every camera is one
batched matrix product (the targets are padded to the same corner count by repeating their last
corner; the copies are never read). Everything per camera after that is a handful of scalars per
corner, done on Python floats: at this size NumPy's per-call overhead (~1-5 us per call) costs
more than the arithmetic. The feature vectors and interaction matrices of all cameras are then one
array each, and each :class:`Observation` holds views of them. ``numba`` was measured and not
used: importing it alone takes ~0.9 s, more than a whole ``plan --max-iterations 1``.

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
from reactionless.vision.camera import PinholeCamera
from reactionless.vision.features import FeatureSpec
from reactionless.vision.interaction import orientation_interaction
from reactionless.vision.moments import Moments, raw_moments_3, unwrap_half_turn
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
        self._fc = np.array([[c.fx, c.fy] for c in self.cameras]).reshape(-1, 1, 2)
        self._cc = np.array([[c.cx, c.cy] for c in self.cameras]).reshape(-1, 1, 2)
        # image border [px]: (width - 0.5, height - 0.5), the lower one is -0.5
        self._hi = np.array([[c.width - 0.5, c.height - 0.5] for c in self.cameras]).reshape(
            -1, 1, 2
        )
        self._planes = [
            (t.normal.tolist(), float(t.offset)) for t in self.targets
        ]  # (n_w, d): n_w . X = d on the target [m]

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
        C = len(self.cameras)
        R = H[:, :3, :3]
        # rows: R^T (X_w - p), camera frame [m], all cameras in one batched product
        P = np.matmul(self._corners - H[:, None, :3, 3], R)
        xy = P[:, :, :2] / np.maximum(P[:, :, 2:], Z_MIN)  # normalised coordinates
        px = xy * self._fc + self._cc
        Z = P[:, :, 2]
        xy_l, R_l, p_l, Z_l = xy.tolist(), R.tolist(), H[:, :3, 3].tolist(), Z.tolist()
        # (the padding repeats a corner: it changes no minimum below)
        front = (Z.min(axis=1) > 0.0).tolist()
        insets = np.minimum(px + 0.5, self._hi - px).min(axis=(1, 2)).tolist()
        vals: list[float] = []
        rows: list[list[float]] = []
        parts = []
        refs = alpha_refs if alpha_refs is not None else (None,) * C
        for c in range(C):
            k = self._k[c]
            n0 = len(vals)
            mom, plane = _camera_rows(
                xy_l[c][:k],
                Z_l[c],
                R_l[c],
                p_l[c],
                self._planes[c],
                self.cameras[c],
                self.specs[c],
                refs[c],
                vals,
                rows,
            )
            parts.append((n0, len(vals), k, mom, plane, insets[c]))
        values = np.array(vals)
        L = np.array(rows).reshape(len(vals), 6)
        obs = tuple(
            Observation(
                spec=self.specs[c],
                values=values[a:b],
                L=L[a:b],
                corners_px=px[c, :k],
                depths=Z[c, :k],
                points_cam=P[c, :k],
                moments_norm=mom,
                plane=plane,
                in_front=front[c],
                in_image=inset >= 0.0,
                inset=inset,
            )
            for c, (a, b, k, mom, plane, inset) in enumerate(parts)
        )
        return obs, values, L


def _camera_rows(
    pts: list[list[float]],
    depths: list[float],
    R: list[list[float]],
    p: list[float],
    target_plane: tuple[list[float], float],
    cam: PinholeCamera,
    spec: FeatureSpec,
    alpha_ref: float | None,
    vals: list[float],
    rows: list[list[float]],
) -> tuple[Moments, tuple[float, float, float]]:
    """One camera's features and interaction rows (pixels), appended to ``vals`` and ``rows``,
    from its projected corners ``pts`` (normalised coordinates) and their ``depths`` [m];
    returns its moments (normalised coordinates) and target plane ``(A, B, C)`` [1/m]."""
    # Exact moments of the projected polygon, Green's theorem, about the first vertex.
    x0, y0 = pts[0]
    xp = yp = 0.0
    s00 = s10 = s01 = s20 = s11 = s02 = 0.0
    for xa, ya in pts[1:] + pts[:1]:
        xq = xa - x0
        yq = ya - y0
        c = xp * yq - xq * yp
        s00 += c
        s10 += (xp + xq) * c
        s01 += (yp + yq) * c
        s20 += (xp * xp + xp * xq + xq * xq) * c
        s02 += (yp * yp + yp * yq + yq * yq) * c
        s11 += (xp * (yq + 2.0 * yp) + xq * (2.0 * yq + yp)) * c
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
        gx = sum(q[0] for q in pts) / len(pts) - x0
        gy = sum(q[1] for q in pts) / len(pts) - y0
        n20 = n11 = n02 = 0.0
    xg = gx + x0
    yg = gy + y0

    # Target plane in the camera frame: n_c = R^T n, d_c = d - n.p; 1/Z = A x + B y + C.
    (nx, ny, nz), d = target_plane
    d_c = d - (nx * p[0] + ny * p[1] + nz * p[2])
    if d_c == 0.0:
        d_c = _D_MIN
    A = (nx * R[0][0] + ny * R[1][0] + nz * R[2][0]) / d_c
    B = (nx * R[0][1] + ny * R[1][1] + nz * R[2][1]) / d_c
    C = (nx * R[0][2] + ny * R[1][2] + nz * R[2][2]) / d_c

    # Chaumette 2004 rows for xg, yg, a (see interaction.py), scaled to pixels in place.
    fx, fy, cx, cy = cam.fx, cam.fy, cam.cx, cam.cy
    fxy = fx * fy
    izg = A * xg + B * yg + C
    fa = fxy * a
    rows.append(
        [
            -fx * izg,
            0.0,
            fx * (xg * izg + 4.0 * (A * n20 + B * n11)),
            fx * (xg * yg + 4.0 * n11),
            -fx * (1.0 + xg * xg + 4.0 * n20),
            fx * yg,
        ]
    )
    rows.append(
        [
            0.0,
            -fy * izg,
            fy * (yg * izg + 4.0 * (A * n11 + B * n02)),
            fy * (1.0 + yg * yg + 4.0 * n02),
            -fy * (xg * yg + 4.0 * n11),
            -fy * xg,
        ]
    )
    rows.append([-fa * A, -fa * B, fa * (3.0 * izg - C), 3.0 * fa * yg, -3.0 * fa * xg, 0.0])
    vals += (fx * xg + cx, fy * yg + cy, fa)
    if spec.orientation:
        # Orientation in pixels and its row (Chaumette 2004; interaction.orientation_interaction)
        if a > 0.0:
            alpha, L_alpha = orientation_interaction(raw_moments_3(pts), A, B, C, fx, fy)
            alpha = unwrap_half_turn(alpha, alpha_ref)
            rows.append(L_alpha.tolist())
        else:
            alpha = math.nan
            rows.append([math.nan] * 6)
        vals.append(alpha)
    corner = spec.corner
    if corner is not None:
        xi, yi = pts[corner]
        iz = 1.0 / max(depths[corner], Z_MIN)
        rows.append([-fx * iz, 0.0, fx * xi * iz, fx * xi * yi, -fx * (1.0 + xi * xi), fx * yi])
        rows.append([0.0, -fy * iz, fy * yi * iz, fy * (1.0 + yi * yi), -fy * xi * yi, -fy * xi])
        vals += (fx * xi + cx, fy * yi + cy)
    moments = Moments(
        m00=a,
        m10=a * xg,
        m01=a * yg,
        m20=a * (n20 + xg * xg),
        m11=a * (n11 + xg * yg),
        m02=a * (n02 + yg * yg),
        centred=(a * n20, a * n11, a * n02),
    )
    return moments, (A, B, C)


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
