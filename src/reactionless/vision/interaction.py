"""Interaction matrices of image points and of the centroid and area of a planar object.

An interaction matrix ``L`` (m x 6) relates the time derivative of image features to the camera
twist in Pinocchio's LOCAL convention, ``s_dot = L [v; w]``: ``v`` [m/s] the linear velocity of
the camera origin and ``w`` [rad/s] the angular velocity, both in the camera frame (z optical
axis, x right, y down). A static world point moves in the camera frame as
``X_dot = -v - w x X``.

Point (normalised ``x = X/Z``, ``y = Y/Z``, depth ``Z`` [m]), the classic matrix:

.. math::

    L_x &= [-1/Z,\\ 0,\\ x/Z,\\ x y,\\ -(1 + x^2),\\ y] \\\\
    L_y &= [0,\\ -1/Z,\\ y/Z,\\ 1 + y^2,\\ -x y,\\ -x]

Planar object, Chaumette, "Image moments: a general and useful set of features for visual
servoing", IEEE T-RO 20(4), 2004 (Section III, eqs. for ``a``, ``x_g``, ``y_g``). The object's
plane in the camera frame, ``n_c^T X = d_c``, is written ``1/Z = A x + B y + C`` with
``(A, B, C) = n_c / d_c`` (``plane_coefficients``). With area ``a = m00``, centroid
``(x_g, y_g)``, ``n_ij = mu_ij / a`` (all in normalised coordinates) and
``1/Z_g = A x_g + B y_g + C``:

.. math::

    L_{x_g} &= [-1/Z_g,\\ 0,\\ x_g/Z_g + 4(A n_{20} + B n_{11}),\\
               x_g y_g + 4 n_{11},\\ -(1 + x_g^2 + 4 n_{20}),\\ y_g] \\\\
    L_{y_g} &= [0,\\ -1/Z_g,\\ y_g/Z_g + 4(A n_{11} + B n_{02}),\\
               1 + y_g^2 + 4 n_{02},\\ -x_g y_g - 4 n_{11},\\ -x_g] \\\\
    L_a &= [-a A,\\ -a B,\\ a (3/Z_g - C),\\ 3 a y_g,\\ -3 a x_g,\\ 0]

These follow from Chaumette's general ``L_{m_ij}`` by ``L_{x_g} = (L_{m10} - x_g L_{m00}) / a``
(and likewise for ``y_g``); they are exact for a planar object (no approximation in the depth),
which the finite-difference tests in ``tests/test_vision_interaction.py`` confirm to ~1e-9.

Orientation ``alpha`` (``orientation_interaction``). Chaumette's general row for a raw moment
of a planar object (Section III, exact), with ``m_kl = 0`` for ``k < 0`` or ``l < 0``:

.. math::

    L_{m_{ij}} = [&-i(A m_{ij} + B m_{i-1,j+1} + C m_{i-1,j}) - A m_{ij},\\
                  -j(A m_{i+1,j-1} + B m_{ij} + C m_{i,j-1}) - B m_{ij}, \\\\
                 &(i+j+3)(A m_{i+1,j} + B m_{i,j+1} + C m_{ij}) - C m_{ij},\\
                  (i+j+3) m_{i,j+1} + j m_{i,j-1}, \\\\
                 &-(i+j+3) m_{i+1,j} - i m_{i-1,j},\\ i m_{i-1,j+1} - j m_{i+1,j-1}],

so the second-order rows need the moments up to order 3. The centred moments follow by the
chain rule, ``L_mu20 = L_m20 - 2 x_g L_m10 + x_g^2 L_m00``, ``L_mu11 = L_m11 - y_g L_m10 -
x_g L_m01 + x_g y_g L_m00``, ``L_mu02 = L_m02 - 2 y_g L_m01 + y_g^2 L_m00``. The feature is
the orientation *measured in pixels* (what a user sees in the image; with ``f_x != f_y`` it
differs from the orientation in normalised coordinates): pixel centred moments are
``mu_pq,px = f_x f_y f_x^p f_y^q mu_pq``, so with ``X = f_x^2 mu20 - f_y^2 mu02`` and
``Y = 2 f_x f_y mu11``

.. math::

    \\alpha = \\tfrac12 \\operatorname{atan2}(Y, X), \\qquad
    L_\\alpha = \\frac{X L_Y - Y L_X}{2 (X^2 + Y^2)}.

For ``f_x = f_y`` this is Chaumette's ``L_alpha`` (Section IV-B; its ``w_z`` entry is ``-1``:
rolling the camera turns the image the other way). It is singular where ``X = Y = 0`` (a
square or a disc has no principal axis).

Pixel units (``to_pixels``): ``u = f_x x + c_x``, ``v = f_y y + c_y`` and ``a_px = f_x f_y a``,
so the rows of ``x``-type features scale by ``f_x``, ``y``-type by ``f_y`` and the area by
``f_x f_y``; the columns (the twist) are unchanged.
"""

from __future__ import annotations

import math
from typing import Literal

import numpy as np
import numpy.typing as npt

from reactionless.errors import VisionError
from reactionless.vision.camera import PinholeCamera
from reactionless.vision.kernels import _moment_row, _moment_rows, _orientation_row, _point_rows
from reactionless.vision.moments import Moments

__all__ = [
    "point_interaction",
    "moment_interaction",
    "raw_moment_interaction",
    "orientation_interaction",
    "plane_coefficients",
    "to_pixels",
]

Kind = Literal["point", "centroid", "area", "moments"]


def point_interaction(x: npt.ArrayLike, y: npt.ArrayLike, Z: npt.ArrayLike) -> np.ndarray:
    """Interaction matrix of image points in normalised coordinates.

    Args:
        x, y: normalised coordinates [-], scalars or (k,) arrays.
        Z: depths [m] in the camera frame, same shape.

    Returns:
        (2k, 6) matrix, rows ``[x_0, y_0, x_1, y_1, ...]`` (a (2, 6) matrix for scalars), such
        that ``d(x, y)/dt = L [v; w]`` with the camera twist in the camera frame.
    """
    xa = np.atleast_1d(np.asarray(x, dtype=float))
    ya = np.atleast_1d(np.asarray(y, dtype=float))
    za = np.atleast_1d(np.asarray(Z, dtype=float))
    if not (xa.shape == ya.shape == za.shape) or xa.ndim != 1:
        raise VisionError("x, y and Z must be scalars or 1-D arrays of the same shape")
    L = np.empty((2 * xa.shape[0], 6))
    for i in range(xa.shape[0]):
        _point_rows(float(xa[i]), float(ya[i]), 1.0 / float(za[i]), 1.0, 1.0, L, 2 * i)
    return L


def moment_interaction(moments_norm: Moments, A: float, B: float, C: float) -> np.ndarray:
    """Interaction matrix (3, 6) of ``[x_g, y_g, a]`` for a planar object (Chaumette 2004).

    Args:
        moments_norm: moments of the object's image in normalised coordinates.
        A, B, C: plane coefficients, ``1/Z = A x + B y + C`` [1/m].

    Returns:
        Rows ``L_xg``, ``L_yg``, ``L_a`` in normalised units (``a`` unitless).
    """
    a = moments_norm.m00
    xg, yg = moments_norm.xg, moments_norm.yg
    n20, n11, n02 = moments_norm.n20, moments_norm.n11, moments_norm.n02
    L = np.empty((3, 6))
    _moment_rows(a, xg, yg, n20, n11, n02, A, B, C, 1.0, 1.0, L, 0)
    return L


def plane_coefficients(normal_cam: npt.ArrayLike, d_cam: float) -> tuple[float, float, float]:
    """Coefficients of ``1/Z = A x + B y + C`` for the plane ``n_c^T X = d_c`` (camera frame).

    On the plane ``X = Z (x, y, 1)``, so ``Z (n_x x + n_y y + n_z) = d_c`` and
    ``(A, B, C) = (n_x, n_y, n_z) / d_c`` [1/m] (``n_c`` need not be unit: the ratio counts).

    Raises:
        VisionError: ``d_c`` zero or non-finite (the camera centre lies on the plane: the object
            is seen edge-on and has no area).
    """
    n = np.asarray(normal_cam, dtype=float).reshape(3)
    d = float(d_cam)
    if not math.isfinite(d) or d == 0.0 or not np.all(np.isfinite(n)):
        raise VisionError(f"plane offset must be finite and non-zero, got d_cam = {d!r}")
    return float(n[0] / d), float(n[1] / d), float(n[2] / d)


def to_pixels(L_norm: np.ndarray, camera: PinholeCamera, kind: Kind) -> np.ndarray:
    """Convert an interaction matrix from normalised to pixel units (a new array).

    Args:
        L_norm: (m, 6) matrix in normalised units.
        camera: the intrinsics.
        kind: ``"point"`` or ``"centroid"``: rows alternate ``x, y`` (scaled by ``fx``, ``fy``);
            ``"area"``: every row is an area (scaled by ``fx fy``); ``"moments"``: the three rows
            ``x_g, y_g, a`` (scaled by ``fx, fy, fx fy``).

    Raises:
        VisionError: unknown ``kind`` or a row count that does not fit it.
    """
    L = np.asarray(L_norm, dtype=float)
    if L.ndim != 2 or L.shape[1] != 6:
        raise VisionError(f"interaction matrix must have shape (m, 6), got {L.shape}")
    m = L.shape[0]
    if kind in ("point", "centroid"):
        if m % 2:
            raise VisionError(f"a {kind} interaction matrix needs an even row count, got {m}")
        scale = np.tile([camera.fx, camera.fy], m // 2)
    elif kind == "area":
        scale = np.full(m, camera.fx * camera.fy)
    elif kind == "moments":
        if m != 3:
            raise VisionError(f"a moments interaction matrix has 3 rows, got {m}")
        scale = np.array([camera.fx, camera.fy, camera.fx * camera.fy])
    else:
        raise VisionError(
            f"unknown kind {kind!r}; valid kinds: 'point', 'centroid', 'area', 'moments'"
        )
    return L * scale[:, None]


def raw_moment_interaction(
    m: npt.ArrayLike, i: int, j: int, A: float, B: float, C: float
) -> np.ndarray:
    """Interaction row (6,) of the raw moment ``m_ij`` of a planar object (Chaumette 2004).

    Args:
        m: raw moments in normalised coordinates, ``m[k][l] = m_kl`` for ``k + l <= i + j + 1``
            (for instance ``moments.raw_moments_3`` for ``i + j <= 2``).
        i, j: the moment's orders, ``i, j >= 0``.
        A, B, C: plane coefficients, ``1/Z = A x + B y + C`` [1/m].

    Returns:
        ``L_mij`` with ``d m_ij / dt = L_mij [v; w]`` (camera twist in the camera frame).
    """
    mm = np.asarray(m, dtype=float)
    if mm.ndim != 2 or i < 0 or j < 0 or mm.shape[0] < i + 2 or mm.shape[1] < j + 2:
        raise VisionError(f"raw moments up to order {i + j + 1} needed for the row of m_{i}{j}")
    row = np.empty(6)
    _moment_row(mm, int(i), int(j), float(A), float(B), float(C), row)
    return row


def orientation_interaction(
    m: npt.ArrayLike, A: float, B: float, C: float, fx: float = 1.0, fy: float = 1.0
) -> tuple[float, np.ndarray]:
    """Orientation ``alpha`` [rad] of a planar object's image, measured in pixels, and its
    interaction row ``L_alpha`` (6,) [rad/m, rad/rad] (see the module docstring).

    Args:
        m: raw moments up to order 3 in normalised coordinates (``moments.raw_moments_3``).
        A, B, C: plane coefficients, ``1/Z = A x + B y + C`` [1/m].
        fx, fy: focal lengths [px]; the defaults give the orientation in normalised coordinates.

    Returns:
        ``(alpha, L_alpha)``, ``alpha`` in ``(-pi/2, pi/2]``; NaNs when the image has no principal
        axis (``X = Y = 0``).
    """
    mm = np.asarray(m, dtype=float)
    if mm.ndim != 2 or mm.shape[0] < 4 or mm.shape[1] < 4:
        raise VisionError(f"raw moments up to order 3 needed, got shape {mm.shape}")
    row = np.empty(6)
    alpha = _orientation_row(mm, float(A), float(B), float(C), float(fx), float(fy), row)
    return alpha, row
