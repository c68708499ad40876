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
from reactionless.vision.camera import PinholeCamera
from reactionless.vision.features import FeatureSpec
from reactionless.vision.kernels import Z_MIN, _observe
from reactionless.vision.moments import Moments
from reactionless.vision.target import PlanarTarget

__all__ = ["Observation", "Views", "observe", "Z_MIN"]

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
        H.setflags(write=False)  # as RobotState.camera_placements: one compiled kernel for both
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
        values, L, P, px, info = self._observe(H, refs)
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

    def interaction_rows(self, H: np.ndarray) -> np.ndarray:
        """Only the stacked interaction rows ``L`` (m, 6) of :meth:`observe_placements` at the
        poses ``H`` (C, 4, 4) (no :class:`Observation` is built)."""
        return self._observe(H, self._no_refs)[1]

    def _observe(self, H: np.ndarray, refs: np.ndarray):
        """The compiled kernel ``vision.kernels._observe`` at the poses ``H`` (C, 4, 4) with the
        orientation references ``refs`` (C,) [rad] (NaN: none): ``(values, L, P, px, info)``."""
        return _observe(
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
