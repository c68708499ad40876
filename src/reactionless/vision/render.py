"""Synthetic camera images of a polygon, to measure image moments as a real camera would.

Each pixel ``(i, j)`` of the image (``img[j, i]``, the unit square centred on ``(u, v) = (i, j)``
[px], see ``camera.py``) receives the fraction of its area covered by the polygon: the box filter
of an ideal sensor. ``image_moments`` (``cv2.moments``) of such an image approximates the exact
polygon moments of ``moments.py``; the error (pixelisation) is what these images let one study,
together with additive sensor noise.

Two renderers:

``method="supersample"`` (default)
    Each pixel is sampled on an ``S x S`` grid of sub-pixel centres
    ``(i - 1/2 + (p + 1/2)/S, j - 1/2 + (q + 1/2)/S)``; a sample counts when it is inside the
    polygon (even-odd rule, half-open scanline crossings, so no sample is counted twice on a
    shared edge or vertex); the pixel value is the count / ``S^2``. Vectorised per scanline (no
    Python loop over pixels). This is an unbiased estimate of the covered area: on each sub-row the
    run ``[x_a, x_b)`` is counted to within one sample spacing, so
    ``|m00_img - m00| <= (number of sub-rows crossed) / S^2 ~ H/S`` [px^2] for a convex polygon of
    height ``H`` [px] (``<= P/(2S)`` with ``P`` the perimeter), with a mean error near zero.
``method="fillpoly"``
    ``cv2.fillPoly`` with ``shift`` fractional bits and ``cv2.LINE_AA``, at native resolution:
    what an OpenCV-drawn synthetic image gives. Measured here (OpenCV 4.x/5.x): OpenCV fills every
    pixel its edges touch, so the area is biased upward by about half a pixel times the perimeter
    (``m00_img - m00 ~ +0.5 P`` [px^2]); anti-aliasing does not remove that bias. It is offered for
    comparison, not as the reference measurement.
"""

from __future__ import annotations

from typing import Literal

import cv2
import numpy as np

from reactionless.errors import VisionError
from reactionless.vision.camera import PinholeCamera

__all__ = ["render_polygon"]

_MAX_CHUNK_SAMPLES = 1 << 22  # sub-samples held at once by the supersampler (memory bound)


def render_polygon(
    camera: PinholeCamera,
    polygon_px: np.ndarray,
    *,
    method: Literal["supersample", "fillpoly"] = "supersample",
    supersample: int = 4,
    shift: int = 8,
    noise_std: float = 0.0,
    rng: np.random.Generator | None = None,
    dtype: type = np.float64,
) -> np.ndarray:
    """Render a filled polygon into an image of the camera's size.

    Args:
        camera: gives the image size ``(height, width)`` [px].
        polygon_px: (k, 2) vertices ``(u, v)`` [px], k >= 3, either orientation, simple.
        method: ``"supersample"`` (area coverage by ``supersample^2`` samples per pixel) or
            ``"fillpoly"`` (``cv2.fillPoly`` with ``shift`` bits and ``LINE_AA``).
        supersample: samples per pixel side S (``"supersample"`` only), 1 <= S <= 64.
        shift: fractional bits of the vertex coordinates (``"fillpoly"`` only), 0..16.
        noise_std: standard deviation of additive Gaussian noise, in coverage units (1 = a full
            pixel); needs ``rng``.
        rng: random generator for the noise.
        dtype: ``np.float64`` / ``np.float32`` (coverage, 1.0 = fully covered, noise unclipped)
            or ``np.uint8`` (``round(255 * clip(coverage, 0, 1))``).

    Returns:
        (height, width) image.

    Raises:
        VisionError: bad polygon, parameters, or noise without a generator.
    """
    poly = np.asarray(polygon_px, dtype=float)
    if poly.ndim != 2 or poly.shape[1] != 2 or poly.shape[0] < 3:
        raise VisionError(f"polygon must have shape (k, 2), k >= 3, got {poly.shape}")
    if not np.all(np.isfinite(poly)):
        raise VisionError("polygon vertices must be finite")
    if not (noise_std >= 0.0 and np.isfinite(noise_std)):
        raise VisionError(f"noise_std must be >= 0, got {noise_std!r}")
    if noise_std > 0.0 and rng is None:
        raise VisionError("noise_std > 0 needs an explicit numpy Generator `rng`")
    if dtype not in (np.float64, np.float32, np.uint8):
        raise VisionError(f"dtype must be float64, float32 or uint8, got {dtype!r}")
    h, w = camera.height, camera.width
    if method == "supersample":
        if isinstance(supersample, bool) or not isinstance(supersample, int | np.integer):
            raise VisionError(f"supersample must be an integer, got {supersample!r}")
        if not 1 <= supersample <= 64:
            raise VisionError(f"supersample must be in 1..64, got {supersample}")
        img = _coverage_supersample(poly, w, h, int(supersample))
    elif method == "fillpoly":
        if not 0 <= shift <= 16:
            raise VisionError(f"shift must be in 0..16, got {shift}")
        scaled = np.round(poly * (1 << shift))
        if np.abs(scaled).max() >= 2**30:
            raise VisionError("polygon too far outside the image for cv2.fillPoly's int32 input")
        canvas = np.zeros((h, w), np.uint8)
        cv2.fillPoly(canvas, [scaled.astype(np.int32)], 255, cv2.LINE_AA, shift)
        img = canvas.astype(np.float64) / 255.0
    else:
        raise VisionError(f"unknown method {method!r}; valid: 'supersample', 'fillpoly'")
    if noise_std > 0.0:
        assert rng is not None
        img = img + rng.normal(0.0, noise_std, size=img.shape)
    if dtype == np.uint8:
        return np.round(255.0 * np.clip(img, 0.0, 1.0)).astype(np.uint8)
    return img.astype(dtype, copy=False)


def _coverage_supersample(poly: np.ndarray, width: int, height: int, S: int) -> np.ndarray:
    """Area coverage of each pixel by the polygon, estimated with S x S samples per pixel."""
    img = np.zeros((height, width))
    umin, vmin = poly.min(axis=0)
    umax, vmax = poly.max(axis=0)
    # Pixels whose square [i - 1/2, i + 1/2] meets the bounding box, clipped to the image.
    c0 = int(np.clip(np.floor(umin + 0.5), 0, width))
    c1 = int(np.clip(np.floor(umax + 0.5) + 1, 0, width))
    r0 = int(np.clip(np.floor(vmin + 0.5), 0, height))
    r1 = int(np.clip(np.floor(vmax + 0.5) + 1, 0, height))
    if c1 <= c0 or r1 <= r0:
        return img
    nc = c1 - c0
    nx = nc * S
    u_first = c0 - 0.5 + 0.5 / S  # first sub-sample column centre [px]
    xa, ya = poly[:, 0], poly[:, 1]
    xb, yb = np.roll(xa, -1), np.roll(ya, -1)
    lo, hi = np.minimum(ya, yb), np.maximum(ya, yb)
    dy = yb - ya
    slope = np.divide(xb - xa, dy, out=np.zeros_like(dy), where=dy != 0.0)
    rows_per_chunk = max(1, _MAX_CHUNK_SAMPLES // (nx * S))
    for rc0 in range(r0, r1, rows_per_chunk):
        rc1 = min(rc0 + rows_per_chunk, r1)
        nr = rc1 - rc0
        ny = nr * S
        y = (rc0 - 0.5 + (np.arange(ny) + 0.5) / S)[:, None]  # sub-row centres [px]
        crosses = (lo <= y) & (y < hi)  # half-open: each vertex counted once
        xc = np.where(crosses, xa + (y - ya) * slope, np.inf)
        xc.sort(axis=1)
        # Runs [start, end) between successive pairs of crossings (even-odd rule). Index of the
        # first sample at or right of x: ceil((x - u_first) S), clipped to [0, nx].
        idx = np.clip(np.ceil((xc - u_first) * S), 0, nx).astype(np.int64)
        n_pairs = idx.shape[1] // 2
        row = np.repeat(np.arange(ny) * (nx + 1), n_pairs)
        starts = row + idx[:, 0 : 2 * n_pairs : 2].ravel()
        ends = row + idx[:, 1 : 2 * n_pairs : 2].ravel()
        size = ny * (nx + 1)
        diff = np.bincount(starts, minlength=size) - np.bincount(ends, minlength=size)
        inside = np.cumsum(diff.reshape(ny, nx + 1)[:, :nx], axis=1, dtype=np.int32)
        counts = inside.reshape(nr, S, nc, S).sum(axis=(1, 3))
        img[rc0:rc1, c0:c1] = counts / float(S * S)
    return img
