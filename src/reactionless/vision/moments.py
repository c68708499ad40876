"""Image moments up to order 2: exact for polygons (Green's theorem) and measured from images.

The moments of a region ``R`` of the image plane are ``m_pq = iint_R x^p y^q dx dy``; the
features of DESIGN.md section 3 use the area ``a = m00``, the centroid
``(x_g, y_g) = (m10/m00, m01/m00)`` and the centred moments

.. math::

    \\mu_{20} = m_{20} - a x_g^2, \\quad \\mu_{11} = m_{11} - a x_g y_g, \\quad
    \\mu_{02} = m_{02} - a y_g^2,

with the area-normalised ``n_ij = mu_ij / a`` that enter the interaction matrices of Chaumette,
"Image moments: a general and useful set of features for visual servoing", IEEE T-RO 20(4), 2004.

For a polygon with vertices ``(x_i, y_i)``, ``i = 0..k-1`` (closed: vertex ``k`` is vertex 0),
Green's theorem turns each moment into a sum over edges, with ``c_i = x_i y_{i+1} - x_{i+1} y_i``:

.. math::

    m_{00} &= \\tfrac12 \\sum c_i, \\qquad
    m_{10} = \\tfrac16 \\sum (x_i + x_{i+1}) c_i, \\qquad
    m_{01} = \\tfrac16 \\sum (y_i + y_{i+1}) c_i, \\\\
    m_{20} &= \\tfrac1{12} \\sum (x_i^2 + x_i x_{i+1} + x_{i+1}^2) c_i, \\qquad
    m_{02} = \\tfrac1{12} \\sum (y_i^2 + y_i y_{i+1} + y_{i+1}^2) c_i, \\\\
    m_{11} &= \\tfrac1{24} \\sum (x_i y_{i+1} + 2 x_i y_i + 2 x_{i+1} y_{i+1} + x_{i+1} y_i) c_i.

These are signed (positive for counter-clockwise vertices in a right-handed ``(x, y)`` frame); all
six are negated when ``m00 < 0``, so the result is the region's moments whatever the orientation.
The sums are taken about the vertex mean and shifted back, to limit cancellation far off-centre.

Units are those of the coordinates: normalised ``[-]`` or pixels (``m00`` [px^2], ``m10`` [px^3],
``m20`` [px^4], ...). ``Moments.affine`` maps moments through ``u = s_x x + t_x``,
``v = s_y y + t_y`` (for instance normalised -> pixel: ``s = f``, ``t = c``).

Third-order moments (for the interaction matrix of the orientation, ``raw_moments_3``), with
the same ``c_i``:

.. math::

    m_{30} &= \\tfrac1{20} \\sum (x_i^3 + x_i^2 x_{i+1} + x_i x_{i+1}^2 + x_{i+1}^3) c_i, \\
    m_{21} &= \\tfrac1{60} \\sum (x_i^2 (3 y_i + y_{i+1}) + 2 x_i x_{i+1} (y_i + y_{i+1})
              + x_{i+1}^2 (y_i + 3 y_{i+1})) c_i,

and ``m03``, ``m12`` by exchanging ``x`` and ``y``: the order-3 case of the general polygon
moment ``m_pq = sum_i c_i sum_{k,l} C(k+l, l) C(p+q-k-l, q-l) x_i^k x_{i+1}^{p-k} y_i^l
y_{i+1}^{q-l} / ((p+q+2)(p+q+1) C(p+q, p))``.

The orientation of the region (Chaumette 2004, Section IV-B), the angle of its principal axis
from the ``x`` axis towards the ``y`` axis, is

.. math::

    \\alpha = \\tfrac12 \\operatorname{atan2}(2 \\mu_{11}, \\mu_{20} - \\mu_{02})
    \\in (-\\pi/2, \\pi/2],

defined modulo ``pi`` (a rectangle turned half a turn looks the same) and undefined when
``mu20 = mu02`` and ``mu11 = 0`` (a square, a disc). ``unwrap_half_turn`` picks the
representative nearest a reference, which makes it continuous along a motion.

``image_moments`` measures the same quantities on a grey-level image with ``cv2.moments``, which
treats pixel ``(i, j)`` as a point mass ``I(i, j)`` at ``(u, v) = (i, j)``. A uniformly covered
pixel square has second moment ``u^2 + 1/12`` rather than ``u^2``; the Sheppard correction
(``m20 += m00/12``, ``m02 += m00/12``) is applied by default.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import cv2
import numpy as np
import numpy.typing as npt

from reactionless.errors import VisionError
from reactionless.vision.kernels import _raw_moments_3, _unwrap

__all__ = [
    "Moments",
    "polygon_moments",
    "image_moments",
    "raw_moments_3",
    "orientation",
    "unwrap_half_turn",
]


@dataclass(frozen=True)
class Moments:
    """Raw moments up to order 2 of a region of the image plane.

    Attributes (units for pixel coordinates; normalised coordinates are unitless):
        m00: area [px^2].
        m10, m01: first-order moments [px^3].
        m20, m11, m02: second-order moments [px^4].
        centred: ``(mu20, mu11, mu02)`` [px^4] when known more accurately than from the raw
            moments (``polygon_moments`` sums them about a nearby point; far from the origin
            ``m20 - m10^2/m00`` cancels digits). Computed from the raw moments when omitted.

    Derived quantities return NaN when the area is zero.
    """

    m00: float
    m10: float
    m01: float
    m20: float
    m11: float
    m02: float
    centred: tuple[float, float, float] | None = None
    _mu: tuple[float, float, float] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if self.centred is None:
            m00 = self.m00
            centred = (
                (
                    self.m20 - self.m10 * self.m10 / m00,
                    self.m11 - self.m10 * self.m01 / m00,
                    self.m02 - self.m01 * self.m01 / m00,
                )
                if m00 != 0.0
                else (math.nan, math.nan, math.nan)
            )
        else:
            if len(self.centred) != 3:
                raise VisionError("centred moments must be (mu20, mu11, mu02)")
            c20, c11, c02 = self.centred
            centred = (float(c20), float(c11), float(c02))
        object.__setattr__(self, "centred", centred)
        object.__setattr__(self, "_mu", centred)

    @property
    def area(self) -> float:
        """Area ``a = m00`` [px^2]."""
        return self.m00

    @property
    def xg(self) -> float:
        """Centroid x, ``m10 / m00`` [px]."""
        return _div(self.m10, self.m00)

    @property
    def yg(self) -> float:
        """Centroid y, ``m01 / m00`` [px]."""
        return _div(self.m01, self.m00)

    @property
    def centroid(self) -> np.ndarray:
        """Centroid ``(xg, yg)`` [px], shape (2,)."""
        return np.array([self.xg, self.yg])

    @property
    def mu20(self) -> float:
        """Centred moment ``m20 - m10^2/m00`` [px^4]."""
        return self._mu[0]

    @property
    def mu11(self) -> float:
        """Centred moment ``m11 - m10 m01/m00`` [px^4]."""
        return self._mu[1]

    @property
    def mu02(self) -> float:
        """Centred moment ``m02 - m01^2/m00`` [px^4]."""
        return self._mu[2]

    @property
    def n20(self) -> float:
        """Area-normalised centred moment ``mu20 / m00`` [px^2]."""
        return _div(self.mu20, self.m00)

    @property
    def n11(self) -> float:
        """Area-normalised centred moment ``mu11 / m00`` [px^2]."""
        return _div(self.mu11, self.m00)

    @property
    def n02(self) -> float:
        """Area-normalised centred moment ``mu02 / m00`` [px^2]."""
        return _div(self.mu02, self.m00)

    def as_array(self) -> np.ndarray:
        """``[m00, m10, m01, m20, m11, m02]`` as a (6,) array (raw moments only)."""
        return np.array([self.m00, self.m10, self.m01, self.m20, self.m11, self.m02])

    def affine(self, sx: float, sy: float, tx: float, ty: float) -> Moments:
        """Moments of the region mapped by ``(x, y) -> (sx x + tx, sy y + ty)``.

        The area element scales by ``|sx sy|``. With ``(sx, sy, tx, ty) = (fx, fy, cx, cy)`` this
        turns normalised-coordinate moments into pixel moments (``m00_px = fx fy m00``).
        """
        j = abs(sx * sy)
        m00, m10, m01 = self.m00, self.m10, self.m01
        return Moments(
            m00=j * m00,
            m10=j * (sx * m10 + tx * m00),
            m01=j * (sy * m01 + ty * m00),
            m20=j * (sx * sx * self.m20 + 2.0 * sx * tx * m10 + tx * tx * m00),
            m11=j * (sx * sy * self.m11 + sx * ty * m10 + tx * sy * m01 + tx * ty * m00),
            m02=j * (sy * sy * self.m02 + 2.0 * sy * ty * m01 + ty * ty * m00),
            centred=(j * sx * sx * self.mu20, j * sx * sy * self.mu11, j * sy * sy * self.mu02),
        )


def _div(num: float, den: float) -> float:
    return num / den if den != 0.0 else math.nan


def _green_sums(x: np.ndarray, y: np.ndarray, x1: np.ndarray, y1: np.ndarray) -> tuple[float, ...]:
    """Signed Green's-theorem moments of the closed polygon with edges (x, y) -> (x1, y1)."""
    c = x * y1 - x1 * y
    m00 = 0.5 * float(c.sum())
    m10 = float((x + x1) @ c) / 6.0
    m01 = float((y + y1) @ c) / 6.0
    m20 = float((x * x + x * x1 + x1 * x1) @ c) / 12.0
    m02 = float((y * y + y * y1 + y1 * y1) @ c) / 12.0
    m11 = float((x * (y1 + 2.0 * y) + x1 * (2.0 * y1 + y)) @ c) / 24.0
    return m00, m10, m01, m20, m11, m02


def polygon_moments(vertices: np.ndarray) -> Moments:
    """Exact moments up to order 2 of a simple polygon, by Green's theorem.

    Args:
        vertices: (k, 2) vertices in boundary order, either orientation, k >= 3, in any
            consistent unit (normalised or [px]); the polygon is closed implicitly.

    Returns:
        The :class:`Moments` of the enclosed region (positive area whatever the orientation).
        A self-intersecting polygon gives the moments of its signed winding-number region.

    Raises:
        VisionError: wrong shape or non-finite vertices.
    """
    v = np.asarray(vertices, dtype=float)
    if v.ndim != 2 or v.shape[1] != 2 or v.shape[0] < 3:
        raise VisionError(f"polygon vertices must have shape (k, 2), k >= 3, got {v.shape}")
    if not np.all(np.isfinite(v)):
        raise VisionError("polygon vertices must be finite")
    ref = v.mean(axis=0)
    rel = v - ref
    x, y = rel[:, 0], rel[:, 1]
    x1, y1 = np.roll(x, -1), np.roll(y, -1)
    sums = _green_sums(x, y, x1, y1)
    sign = -1.0 if sums[0] < 0.0 else 1.0
    m00, m10, m01, m20, m11, m02 = (sign * v for v in sums)
    about_ref = Moments(m00, m10, m01, m20, m11, m02)  # centred moments about ref: accurate
    return about_ref.affine(1.0, 1.0, float(ref[0]), float(ref[1]))


def image_moments(
    img: np.ndarray,
    *,
    full_scale: float | None = None,
    pixel_correction: bool = True,
) -> Moments:
    """Moments up to order 2 of a grey-level image, via ``cv2.moments``, in pixel units.

    The intensity is read as the covered fraction of each pixel: ``I / full_scale``, so that a
    fully covered pixel weighs 1 and ``m00`` is an area [px^2]. Pixel ``img[j, i]`` sits at
    ``(u, v) = (i, j)`` [px] (pixel-centre convention of ``camera.py``).

    Args:
        img: (height, width) single-channel image, uint8, uint16 or float.
        full_scale: intensity of a fully covered pixel; default 255 for uint8, 65535 for uint16,
            1.0 for floating images.
        pixel_correction: add ``m00/12`` to ``m20`` and ``m02`` (Sheppard's correction: the
            second moment of a unit pixel square about its centre), so that a region made of
            whole pixels gets its exact second moments.

    Raises:
        VisionError: not a 2-D image or unsupported dtype.
    """
    arr = np.asarray(img)
    if arr.ndim != 2:
        raise VisionError(f"image must be 2-D (single channel), got shape {arr.shape}")
    if full_scale is None:
        if arr.dtype == np.uint8:
            full_scale = 255.0
        elif arr.dtype == np.uint16:
            full_scale = 65535.0
        elif np.issubdtype(arr.dtype, np.floating):
            full_scale = 1.0
        else:
            raise VisionError(f"unsupported image dtype {arr.dtype}")
    if arr.dtype not in (np.uint8, np.uint16, np.int16, np.float32, np.float64):
        arr = arr.astype(np.float64)
    m = cv2.moments(arr, binaryImage=False)
    s = 1.0 / float(full_scale)
    m00 = m["m00"] * s
    corr = m00 / 12.0 if pixel_correction else 0.0
    return Moments(
        m00=m00,
        m10=m["m10"] * s,
        m01=m["m01"] * s,
        m20=m["m20"] * s + corr,
        m11=m["m11"] * s,
        m02=m["m02"] * s + corr,
    )


def raw_moments_3(points: npt.ArrayLike) -> np.ndarray:
    """Raw moments up to order 3 of a simple polygon about the origin, by Green's theorem.

    Args:
        points: the ``k >= 3`` vertices ``[x, y]`` (k, 2) in boundary order (either orientation).

    Returns:
        (4, 4) array ``m[i, j] = m_ij`` for ``i + j <= 3`` (zero above), in the units of the
        coordinates; the region's moments (negated sums when the vertices run clockwise).
    """
    pts = np.asarray(points, dtype=float)
    if pts.ndim != 2 or pts.shape[1] != 2 or pts.shape[0] < 1:
        raise VisionError(f"polygon vertices must have shape (k, 2), got {pts.shape}")
    return _raw_moments_3(pts, pts.shape[0])


def orientation(mu20: float, mu11: float, mu02: float) -> float:
    """Orientation ``alpha = atan2(2 mu11, mu20 - mu02) / 2`` [rad] in ``(-pi/2, pi/2]`` of a
    region with centred moments ``mu20, mu11, mu02`` (Chaumette 2004): the angle of its major
    principal axis from the ``x`` axis towards ``y`` (in the image: from right towards down).
    NaN for a region without a principal axis (``mu20 = mu02``, ``mu11 = 0``)."""
    num, den = 2.0 * mu11, mu20 - mu02
    if num == 0.0 and den == 0.0:
        return math.nan
    return 0.5 * math.atan2(num, den)


def unwrap_half_turn(alpha: float, reference: float | None) -> float:
    """The representative ``alpha + k pi`` nearest ``reference`` [rad] (``alpha`` itself when
    ``reference`` is ``None`` or not finite): an orientation made continuous along a motion by
    carrying the previous value as the reference."""
    return _unwrap(float(alpha), math.nan if reference is None else float(reference))
