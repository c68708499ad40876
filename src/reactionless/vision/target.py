"""Planar polygonal target fixed in the world frame.

A target is a simple (not self-intersecting) planar polygon with corners ``X_1 .. X_k`` [m] in
world coordinates (DESIGN.md section 1; the paper uses a rectangle). Its plane is

.. math::

    n^\\top X = d \\qquad (|n| = 1,\\ d\\ [m]),

with the unit normal ``n`` of the least-squares plane (SVD), oriented by the right-hand rule over
the corner order: the corners turn counter-clockwise seen from the side ``n`` points to (for an
exactly planar polygon, ``n`` is the normalised Newell vector ``sum_i X_i x X_{i+1}``). The
camera-frame plane ``n_c^T X_c = d_c`` gives the coefficients ``1/Z = A x + B y + C`` of Chaumette,
"Image moments: a general and useful set of features for visual servoing", IEEE T-RO 20(4), 2004
(see ``interaction.plane_coefficients``).

Validation tolerances (relative to the diameter ``D``, the largest distance between two corners):

- planarity: every corner within ``PLANARITY_RTOL * D`` = 1e-6 D of the least-squares plane
  (0.2 um for a 0.2 m target; the interaction matrix assumes an exactly planar object, and an
  off-plane error ``delta`` perturbs it by about ``delta / Z`` relative);
- non-degeneracy: every edge longer than ``EDGE_RTOL * D`` = 1e-9 D (no repeated corner), some
  corner farther than ``EDGE_RTOL * D`` from the best-fit line (not all collinear), and polygon
  area above ``AREA_RTOL * D**2`` = 1e-9 D^2;
- simplicity: no two non-adjacent edges intersect or touch, and no two adjacent edges fold back
  onto each other (orientation tests with tolerance ``1e-12 D^2``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from reactionless.errors import VisionError

__all__ = ["PlanarTarget", "PLANARITY_RTOL", "EDGE_RTOL", "AREA_RTOL"]

PLANARITY_RTOL = 1e-6
"""Largest allowed distance of a corner from the fitted plane, relative to the diameter."""
EDGE_RTOL = 1e-9
"""Shortest allowed edge, relative to the diameter."""
AREA_RTOL = 1e-9
"""Smallest allowed area, relative to the squared diameter."""
_ORIENT_RTOL = 1e-12


@dataclass(frozen=True, eq=False)
class PlanarTarget:
    """A simple planar polygon in the world frame.

    Attributes:
        corners: (k, 3) corner positions in the world frame [m], k >= 3, in boundary order. The
            order fixes the corner indices used by corner features and the normal's orientation.
            Stored as a read-only copy.

    Derived (computed once in ``__post_init__``):
        normal: (3,) unit plane normal, world frame, right-hand rule over the corner order.
        offset: plane offset ``d`` [m] such that ``normal @ X = offset`` on the plane.
        area: polygon area [m^2].

    Raises:
        VisionError: wrong shape, non-finite corners, non-planar, degenerate or self-intersecting.
    """

    corners: np.ndarray
    normal: np.ndarray = field(init=False, repr=False)
    offset: float = field(init=False, repr=False)
    area: float = field(init=False, repr=False)

    def __post_init__(self) -> None:
        corners = np.array(self.corners, dtype=float)  # copy
        if corners.ndim != 2 or corners.shape[1] != 3 or corners.shape[0] < 3:
            raise VisionError(
                f"target corners must have shape (k, 3) with k >= 3, got {corners.shape}"
            )
        if not np.all(np.isfinite(corners)):
            raise VisionError("target corners must be finite")
        k = corners.shape[0]
        diff = corners[:, None, :] - corners[None, :, :]
        diameter = float(np.sqrt((diff**2).sum(-1).max()))
        if diameter == 0.0:
            raise VisionError("degenerate target: all corners coincide")
        center = corners.mean(axis=0)
        _, _, vt = np.linalg.svd(corners - center)
        n_fit = vt[2]
        deviation = float(np.abs((corners - center) @ n_fit).max())
        if deviation > PLANARITY_RTOL * diameter:
            raise VisionError(
                f"target is not planar: a corner is {deviation:.3g} m off the best-fit plane "
                f"(tolerance {PLANARITY_RTOL:g} x diameter = {PLANARITY_RTOL * diameter:.3g} m); "
                "use PlanarTarget.rectangle or exact coordinates"
            )
        # 2-D coordinates in the plane (e1, e2, n_fit right-handed).
        e1, e2 = vt[0], np.cross(n_fit, vt[0])
        rel = corners - center
        uv = np.column_stack([rel @ e1, rel @ e2])
        edges = np.roll(uv, -1, axis=0) - uv
        lengths = np.sqrt((edges**2).sum(axis=1))
        i_short = int(np.argmin(lengths))
        if lengths[i_short] <= EDGE_RTOL * diameter:
            raise VisionError(
                f"degenerate target: corners {i_short} and {(i_short + 1) % k} coincide"
            )
        spread = float(np.abs(uv[:, 1]).max())  # distance from the best-fit line (axis e1)
        if spread <= EDGE_RTOL * diameter:
            raise VisionError("degenerate target: corners collinear")
        nxt = np.roll(np.arange(k), -1)
        signed_area = 0.5 * float(np.sum(uv[:, 0] * uv[nxt, 1] - uv[nxt, 0] * uv[:, 1]))
        _check_simple(uv, _ORIENT_RTOL * diameter**2, _ORIENT_RTOL * diameter)
        if abs(signed_area) <= AREA_RTOL * diameter**2:
            raise VisionError(
                f"degenerate target: area {abs(signed_area):.3g} m^2, below "
                f"{AREA_RTOL:g} x diameter^2"
            )
        normal = n_fit if signed_area > 0 else -n_fit
        normal = normal / np.linalg.norm(normal)
        offset = float(normal @ corners.mean(axis=0))
        for arr in (corners, normal):
            arr.flags.writeable = False
        object.__setattr__(self, "corners", corners)
        object.__setattr__(self, "normal", normal)
        object.__setattr__(self, "offset", offset)
        object.__setattr__(self, "area", abs(signed_area))

    @classmethod
    def rectangle(
        cls,
        center: npt.ArrayLike,
        normal: npt.ArrayLike,
        width: float,
        height: float,
        up: npt.ArrayLike = (0.0, 0.0, 1.0),
    ) -> PlanarTarget:
        """A ``width x height`` [m] rectangle centred at ``center`` [m] (world frame).

        The height direction ``e_h`` is ``up`` projected onto the plane, the width direction is
        ``e_w = e_h x n``, so that looking at the face from the side ``normal`` points to, ``e_w``
        is to the right and ``e_h`` up. Corners, in order (counter-clockwise seen from that side,
        hence the target's ``normal`` equals the given one): bottom-left, bottom-right, top-right,
        top-left, i.e. ``c + (-w/2, -h/2), (w/2, -h/2), (w/2, h/2), (-w/2, h/2)`` in ``(e_w, e_h)``.

        Raises:
            VisionError: non-positive size, zero normal, or ``up`` parallel to ``normal``.
        """
        c = np.asarray(center, dtype=float).reshape(3)
        n = np.asarray(normal, dtype=float).reshape(3)
        u = np.asarray(up, dtype=float).reshape(3)
        if not (np.isfinite(width) and np.isfinite(height) and width > 0 and height > 0):
            raise VisionError(f"rectangle size must be positive, got {width!r} x {height!r}")
        n_norm = np.linalg.norm(n)
        if not np.isfinite(n_norm) or n_norm == 0.0:
            raise VisionError("rectangle normal must be a finite non-zero vector")
        n = n / n_norm
        u_plane = u - (u @ n) * n
        u_norm = np.linalg.norm(u_plane)
        if not np.isfinite(u_norm) or u_norm < 1e-9 * max(float(np.linalg.norm(u)), 1e-300):
            raise VisionError("rectangle 'up' must not be parallel to the normal")
        e_h = u_plane / u_norm
        e_w = np.cross(e_h, n)
        half = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]], dtype=float) * 0.5
        corners = c + (half[:, :1] * width) * e_w + (half[:, 1:] * height) * e_h
        return cls(corners)

    @property
    def n_corners(self) -> int:
        """Number of corners k."""
        return int(self.corners.shape[0])

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, PlanarTarget):
            return NotImplemented
        return bool(np.array_equal(self.corners, other.corners))

    def __hash__(self) -> int:
        return hash(self.corners.tobytes())

    def __repr__(self) -> str:
        return f"PlanarTarget(corners={self.corners.tolist()!r})"


def _check_simple(uv: np.ndarray, tol: float, tol_len: float) -> None:
    """Raise VisionError if the closed polygon ``uv`` (k, 2) is not simple.

    ``tol`` is the orientation (twice signed triangle area) tolerance, ``tol_len`` the length
    tolerance of the on-segment test."""
    k = uv.shape[0]

    def orient(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> float:
        return float((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]))

    def on_segment(a: np.ndarray, b: np.ndarray, p: np.ndarray) -> bool:
        return bool(
            np.all(p >= np.minimum(a, b) - tol_len) and np.all(p <= np.maximum(a, b) + tol_len)
        )

    for i in range(k):
        a, b, c = uv[i], uv[(i + 1) % k], uv[(i + 2) % k]
        # Adjacent edges (a->b, b->c) fold back onto each other.
        if abs(orient(a, b, c)) <= tol and float((b - a) @ (c - b)) < 0.0:
            raise VisionError(
                f"target polygon is self-intersecting: edges at corner {(i + 1) % k} fold back"
            )
    for i in range(k):
        p1, p2 = uv[i], uv[(i + 1) % k]
        for j in range(i + 2, k):
            if i == 0 and j == k - 1:
                continue  # adjacent through the closing edge
            p3, p4 = uv[j], uv[(j + 1) % k]
            d1, d2 = orient(p3, p4, p1), orient(p3, p4, p2)
            d3, d4 = orient(p1, p2, p3), orient(p1, p2, p4)
            crossing = (d1 * d2 < 0.0) and (d3 * d4 < 0.0)
            touching = (
                (abs(d1) <= tol and on_segment(p3, p4, p1))
                or (abs(d2) <= tol and on_segment(p3, p4, p2))
                or (abs(d3) <= tol and on_segment(p1, p2, p3))
                or (abs(d4) <= tol and on_segment(p1, p2, p4))
            )
            if crossing or touching:
                raise VisionError(
                    f"target polygon is self-intersecting: edge {i}-{(i + 1) % k} meets "
                    f"edge {j}-{(j + 1) % k}"
                )
