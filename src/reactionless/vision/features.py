"""Image features of one camera looking at its planar target, with their interaction matrix.

Features (DESIGN.md section 3; paper Section III-A, eq. 4), in pixel units:

- ``FeatureSpec()`` (3 per camera): ``s = [u_g, v_g, a]`` with the centroid
  ``(u_g, v_g) = (f_x x_g + c_x, f_y y_g + c_y)`` [px] and the area ``a = m00 = f_x f_y a_n``
  [px^2] of the projected target polygon;
- ``FeatureSpec(orientation=True)`` (4 per camera): the same plus the orientation ``alpha``
  [rad] of the projected target (``moments.orientation``), measured in pixels;
- ``FeatureSpec(corner=i)`` (5 per camera): centroid and area plus corner ``i`` of the target,
  ``(u_i, v_i)`` [px]; ``FeatureSpec(i, orientation=True)`` (6): all of them, in the order
  ``[u_g, v_g, a, alpha, u_i, v_i]``.

A camera's list in a scenario file (``features = ["centroid", "area", "orientation"]``) maps to a
spec by ``FeatureSpec.from_kinds``; a plan file's names back to specs by ``specs_from_names``.
``alpha`` is defined modulo ``pi``; ``observe(..., alpha_ref=...)`` returns the representative
nearest a reference, which the callers carry along a motion (the previous value) so that it
never jumps at the ``+-pi/2`` ambiguity.

``observe`` projects the corners, ``X_c = R^T (X_w - p)`` for the camera pose ``oMc = (R, p)``
(world from camera), normalises ``(x, y) = (X_c/Z_c, Y_c/Z_c)``, computes the exact moments of the
projected polygon in normalised coordinates by Green's theorem (``moments.py``), and the
interaction matrix ``L`` (m x 6) of Chaumette, "Image moments: a general and useful set of
features for visual servoing", IEEE T-RO 20(4), 2004, with the plane
``1/Z = A x + B y + C`` of the target in the camera frame (``interaction.py``), converted to
pixels. ``d s / dt = L [v; w]`` for the camera twist in the LOCAL (camera) frame, i.e. to first
order ``s(oMc * exp6(dt [v; w])) = s(oMc) + L [v; w] dt``.

Failure is flagged, never raised (the planner rejects on the flags): ``in_front`` is false when a
corner has ``Z <= 0``; depths are then clamped to ``Z_MIN`` for the projection so the numbers stay
finite but are meaningless. ``in_image`` is false when a corner leaves the image (closed interval
``[-0.5, width - 0.5] x [-0.5, height - 0.5]`` [px]). ``visible`` combines both with a positive
area and finite numbers.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from reactionless.errors import VisionError
from reactionless.vision.camera import PinholeCamera
from reactionless.vision.interaction import orientation_interaction
from reactionless.vision.moments import Moments, raw_moments_3, unwrap_half_turn
from reactionless.vision.target import PlanarTarget

__all__ = [
    "FEATURE_KINDS",
    "VALID_FEATURE_LISTS",
    "FeatureSpec",
    "Observation",
    "feature_scale",
    "feature_slices",
    "observe",
    "specs_from_names",
    "Z_MIN",
]

Z_MIN = 1e-9
"""Depth [m] substituted for ``Z <= Z_MIN`` when a corner is behind the camera (flagged)."""
_D_MIN = 1e-12
"""Plane offset [m] substituted for an exactly zero one (camera centre on the target plane)."""


#: The kinds a camera's feature list is made of, in the order of its feature vector.
FEATURE_KINDS = ("centroid", "area", "orientation", "corner")
#: The feature lists a camera may have (``[[cameras]] features`` in a scenario file).
VALID_FEATURE_LISTS = (
    ("centroid", "area"),
    ("centroid", "area", "corner"),
    ("centroid", "area", "orientation"),
    ("centroid", "area", "orientation", "corner"),
)


@dataclass(frozen=True)
class FeatureSpec:
    """Which features one camera contributes, in this order:

    ``[xg, yg, a]`` (centroid [px], area [px^2]), then ``alpha`` [rad] with ``orientation``,
    then ``[p_i.x, p_i.y]`` [px] with ``corner = i``: 3, 4, 5 or 6 features.

    Attributes:
        corner: ``None``, or an index ``i`` into the target's corners.
        orientation: include the orientation ``alpha`` of the target's image.

    Raises:
        VisionError: ``corner`` not ``None`` nor a non-negative integer; ``orientation`` not a
            boolean.
    """

    corner: int | None = None
    orientation: bool = False

    def __post_init__(self) -> None:
        c = self.corner
        if c is not None:
            if isinstance(c, bool) or not isinstance(c, int | np.integer) or c < 0:
                raise VisionError(f"feature corner must be None or an index >= 0, got {c!r}")
            object.__setattr__(self, "corner", int(c))
        if not isinstance(self.orientation, bool | np.bool_):
            raise VisionError(f"feature orientation must be a boolean, got {self.orientation!r}")
        object.__setattr__(self, "orientation", bool(self.orientation))

    @classmethod
    def from_kinds(cls, kinds: Sequence[str], corner: int | None = None) -> FeatureSpec:
        """The spec of a feature list such as ``["centroid", "area", "orientation"]``.

        ``kinds`` must be one of :data:`VALID_FEATURE_LISTS` (any order); ``corner`` is the
        corner index used when ``"corner"`` is listed (default 0) and must be ``None`` otherwise.

        Raises:
            VisionError: an unknown, repeated or missing kind, or a corner without ``"corner"``.
        """
        ks = list(kinds)
        valid = " | ".join("[" + ", ".join(f'"{k}"' for k in v) + "]" for v in VALID_FEATURE_LISTS)
        if not all(isinstance(k, str) for k in ks) or sorted(ks, key=_kind_rank) not in [
            list(v) for v in VALID_FEATURE_LISTS
        ]:
            raise VisionError(f"feature list {ks!r} is not one of {valid}")
        if "corner" in ks:
            return cls(0 if corner is None else corner, "orientation" in ks)
        if corner is not None:
            raise VisionError(f"feature corner {corner!r} given but 'corner' is not in {ks!r}")
        return cls(None, "orientation" in ks)

    @property
    def kinds(self) -> list[str]:
        """The feature list, e.g. ``["centroid", "area", "orientation", "corner"]``."""
        ks = ["centroid", "area"]
        if self.orientation:
            ks.append("orientation")
        if self.corner is not None:
            ks.append("corner")
        return ks

    @property
    def size(self) -> int:
        """Number of features of the camera: 3, 4, 5 or 6."""
        return 3 + int(self.orientation) + (0 if self.corner is None else 2)

    @property
    def alpha_index(self) -> int | None:
        """Index of ``alpha`` within the camera's block (3), or ``None``."""
        return 3 if self.orientation else None

    @property
    def corner_index(self) -> int | None:
        """Index of ``p_i.x`` within the camera's block (3 or 4), or ``None``."""
        return None if self.corner is None else 3 + int(self.orientation)

    def names(self, camera_name: str) -> list[str]:
        """Feature names in order, e.g. ``["cam1.xg", "cam1.yg", "cam1.a", "cam1.alpha",
        "cam1.p0.x", "cam1.p0.y"]`` (the plan file's ``feature_names``, DESIGN.md section 6)."""
        names = [f"{camera_name}.xg", f"{camera_name}.yg", f"{camera_name}.a"]
        if self.orientation:
            names.append(f"{camera_name}.alpha")
        if self.corner is not None:
            names += [f"{camera_name}.p{self.corner}.x", f"{camera_name}.p{self.corner}.y"]
        return names


def _kind_rank(kind: str) -> int:
    return FEATURE_KINDS.index(kind) if kind in FEATURE_KINDS else len(FEATURE_KINDS)


def specs_from_names(names: Sequence[str], camera_names: Sequence[str]) -> list[FeatureSpec]:
    """The per-camera specs whose names, stacked over ``camera_names``, are ``names``.

    This reads a plan file's ``feature_names`` back (files written before per-camera feature
    lists existed have only their names).

    Raises:
        VisionError: ``names`` is not such a stack.
    """
    names = list(names)
    specs = []
    pos = 0
    for cam in camera_names:
        block = names[pos : pos + 6]
        orientation = len(block) > 3 and block[3] == f"{cam}.alpha"
        i = 3 + int(orientation)
        corner = None
        if len(block) > i + 1 and block[i].startswith(f"{cam}.p") and block[i].endswith(".x"):
            digits = block[i][len(cam) + 2 : -2]
            if digits.isdigit():
                corner = int(digits)
        spec = FeatureSpec(corner, orientation)
        if block[: spec.size] != spec.names(cam):
            raise VisionError(
                f"feature names {block[: spec.size]} do not describe camera {cam!r}'s features"
            )
        specs.append(spec)
        pos += spec.size
    if pos != len(names):
        raise VisionError(f"{len(names) - pos} feature name(s) left over after the cameras")
    return specs


def feature_slices(specs: Sequence[FeatureSpec]) -> list[slice]:
    """Slice of the stacked feature vector belonging to each camera."""
    out, pos = [], 0
    for sp in specs:
        out.append(slice(pos, pos + sp.size))
        pos += sp.size
    return out


_DEFAULT_SPEC = FeatureSpec()


@dataclass(frozen=True, eq=False)
class Observation:
    """What one camera sees of its target at one pose. Arrays are owned; do not modify them.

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


def observe(
    camera: PinholeCamera,
    target: PlanarTarget,
    oMc: pin.SE3,
    spec: FeatureSpec = _DEFAULT_SPEC,
    alpha_ref: float | None = None,
) -> Observation:
    """Project ``target`` into ``camera`` at pose ``oMc`` and compute features and ``L``.

    Args:
        camera: intrinsics and image size.
        target: the planar target, world frame.
        oMc: camera pose, world from camera (``X_world = R X_cam + p``).
        spec: which features.
        alpha_ref: with ``spec.orientation``, the reference [rad] the orientation is unwrapped
            against (the representative of ``alpha`` modulo ``pi`` nearest it; pass the value
            at the previous pose of a motion to make ``alpha`` continuous along it). ``None``:
            ``alpha`` in ``(-pi/2, pi/2]``.

    Returns:
        The :class:`Observation`; check ``in_front`` / ``in_image`` / ``visible`` before use.

    Raises:
        VisionError: only for a configuration error: ``spec.corner`` out of range.
    """
    k = target.corners.shape[0]
    corner = spec.corner
    if corner is not None and corner >= k:
        raise VisionError(f"feature corner {corner} out of range for a target with {k} corners")
    R = oMc.rotation
    p = oMc.translation
    P = (target.corners - p) @ R  # rows: R^T (X_w - p), camera frame [m]
    Z = P[:, 2]
    in_front = bool(Z.min() > 0.0)
    Zs = Z if in_front else np.maximum(Z, Z_MIN)
    xy = P[:, :2] / Zs[:, None]  # normalised coordinates
    corners_px = xy * camera._f + camera._c
    in_image = bool(((corners_px >= -0.5) & (corners_px <= camera._hi)).all())

    # Exact moments of the projected polygon (normalised coordinates), Green's theorem, taken
    # about the first vertex for accuracy. Plain floats: k is small, and numpy's per-call
    # overhead would dominate (see moments.polygon_moments for the vectorised version).
    pts = xy.tolist()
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
    n_w = target.normal
    nx_c, ny_c, nz_c = (n_w @ R).tolist()
    d_c = target.offset - float(n_w @ p)
    if d_c == 0.0:
        d_c = _D_MIN
    A = nx_c / d_c
    B = ny_c / d_c
    C = nz_c / d_c

    # Chaumette 2004 rows for xg, yg, a (see interaction.py), scaled to pixels in place.
    fx, fy, cx, cy = camera.fx, camera.fy, camera.cx, camera.cy
    fxy = fx * fy
    izg = A * xg + B * yg + C
    rows = [
        [
            -fx * izg,
            0.0,
            fx * (xg * izg + 4.0 * (A * n20 + B * n11)),
            fx * (xg * yg + 4.0 * n11),
            -fx * (1.0 + xg * xg + 4.0 * n20),
            fx * yg,
        ],
        [
            0.0,
            -fy * izg,
            fy * (yg * izg + 4.0 * (A * n11 + B * n02)),
            fy * (1.0 + yg * yg + 4.0 * n02),
            -fy * (xg * yg + 4.0 * n11),
            -fy * xg,
        ],
        [
            -fxy * a * A,
            -fxy * a * B,
            fxy * a * (3.0 * izg - C),
            3.0 * fxy * a * yg,
            -3.0 * fxy * a * xg,
            0.0,
        ],
    ]
    vals = [fx * xg + cx, fy * yg + cy, fxy * a]
    if spec.orientation:
        # Orientation in pixels and its row (Chaumette 2004; interaction.orientation_interaction)
        if a > 0.0:
            alpha, L_alpha = orientation_interaction(raw_moments_3(pts), A, B, C, fx, fy)
            alpha = unwrap_half_turn(alpha, alpha_ref)
        else:
            alpha, L_alpha = math.nan, np.full(6, math.nan)
        rows.append(L_alpha.tolist())
        vals.append(alpha)
    if corner is not None:
        xi, yi = pts[corner]
        iz = 1.0 / float(Zs[corner])
        rows.append([-fx * iz, 0.0, fx * xi * iz, fx * xi * yi, -fx * (1.0 + xi * xi), fx * yi])
        rows.append([0.0, -fy * iz, fy * yi * iz, fy * (1.0 + yi * yi), -fy * xi * yi, -fy * xi])
        vals += [fx * xi + cx, fy * yi + cy]
    values = np.array(vals)
    L = np.array(rows)
    moments_norm = Moments(
        m00=a,
        m10=a * xg,
        m01=a * yg,
        m20=a * (n20 + xg * xg),
        m11=a * (n11 + xg * yg),
        m02=a * (n02 + yg * yg),
        centred=(a * n20, a * n11, a * n02),
    )
    return Observation(
        spec=spec,
        values=values,
        L=L,
        corners_px=corners_px,
        depths=Z,
        points_cam=P,
        moments_norm=moments_norm,
        plane=(A, B, C),
        in_front=in_front,
        in_image=in_image,
    )


def feature_scale(desired: np.ndarray, specs: int | Sequence[FeatureSpec]) -> np.ndarray:
    """Per-feature scale ``S`` of the *scaled feature units* in which distances are taken
    (DESIGN section 5), so that one scaled unit is about one pixel of image motion:

    - 1 for centroid and corner coordinates [px];
    - ``1 / (2 sqrt(a_d))`` [1/px] for each camera's area (a square of side ``l`` changes its
      area by ``2 l dl``);
    - ``sqrt(a_d) / 2`` [px/rad] for each camera's orientation: turning the image by ``d alpha``
      moves the mid-points of a square's sides (half a side ``sqrt(a_d)/2`` from the centroid)
      by ``sqrt(a_d)/2 d alpha`` [px].

    ``desired`` is the stacked feature vector; ``specs`` the cameras' specs, or (the historical
    form) the number of cameras sharing one spec without orientation (equal blocks
    ``[xg, yg, a(, x, y)]``). ``a_d`` is that camera's desired area, floored at 1e-12 px^2."""
    desired = np.asarray(desired, dtype=float)
    S = np.ones(desired.shape[0])
    if isinstance(specs, int | np.integer):
        k = desired.shape[0] // int(specs)
        starts = [c * k for c in range(int(specs))]
        alphas: list[int | None] = [None] * int(specs)
    else:
        starts = [sl.start for sl in feature_slices(specs)]
        alphas = [sp.alpha_index for sp in specs]
    for start, ia in zip(starts, alphas, strict=True):
        root_a = np.sqrt(max(float(desired[start + 2]), 1e-12))
        S[start + 2] = 1.0 / (2.0 * root_a)
        if ia is not None:
            S[start + ia] = 0.5 * root_a
    return S
