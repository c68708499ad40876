"""The compiled kernels of the vision layer (issue 13; :mod:`reactionless.jit`): the rows of
the interaction matrices (``interaction.py`` holds their equations and the public functions that
call these), the third-order polygon moments and the orientation unwrapping (``moments.py``), and
the fused observation of every camera (``views.py``).

They live in one file because a kernel that calls another is compiled with it inlined, and
numba's on-disk cache is invalidated per source file: a kernel calls only kernels of its own
file (``tests/test_jit.py`` checks it), so that editing one can never leave a stale copy in
another file's cache.
"""

from __future__ import annotations

import math

import numpy as np

from reactionless.jit import kernel

Z_MIN = 1e-9
"""Depth [m] substituted for ``Z < Z_MIN`` (a corner behind, or nearly at, the camera: flagged)."""
_D_MIN = 1e-12
"""Plane offset [m] substituted for an exactly zero one (camera centre on the target plane)."""
#: the orders (i, j) of the raw moments m00, m10, m01, m20, m11, m02
_ORDERS_I = np.array([0, 1, 0, 2, 1, 0], dtype=np.int64)
_ORDERS_J = np.array([0, 0, 1, 0, 1, 2], dtype=np.int64)


@kernel
def _point_rows(x: float, y: float, iz: float, fx: float, fy: float, L: np.ndarray, r: int):
    """The two rows of a point (normalised ``x, y``, inverse depth ``iz`` [1/m]) scaled to
    pixels by ``fx, fy`` (1 for normalised units), written into ``L[r]`` and ``L[r + 1]``."""
    L[r, 0] = -fx * iz
    L[r, 1] = 0.0
    L[r, 2] = fx * x * iz
    L[r, 3] = fx * x * y
    L[r, 4] = -fx * (1.0 + x * x)
    L[r, 5] = fx * y
    L[r + 1, 0] = 0.0
    L[r + 1, 1] = -fy * iz
    L[r + 1, 2] = fy * y * iz
    L[r + 1, 3] = fy * (1.0 + y * y)
    L[r + 1, 4] = -fy * x * y
    L[r + 1, 5] = -fy * x


@kernel
def _moment_rows(
    a: float,
    xg: float,
    yg: float,
    n20: float,
    n11: float,
    n02: float,
    A: float,
    B: float,
    C: float,
    fx: float,
    fy: float,
    L: np.ndarray,
    r: int,
):
    """Chaumette's rows of ``x_g, y_g, a`` (the module docstring) from the normalised moments,
    scaled to pixels by ``fx, fy`` and ``fx fy`` (1 for normalised units), written into
    ``L[r:r + 3]``."""
    izg = A * xg + B * yg + C
    fa = fx * fy * a
    L[r, 0] = -fx * izg
    L[r, 1] = 0.0
    L[r, 2] = fx * (xg * izg + 4.0 * (A * n20 + B * n11))
    L[r, 3] = fx * (xg * yg + 4.0 * n11)
    L[r, 4] = -fx * (1.0 + xg * xg + 4.0 * n20)
    L[r, 5] = fx * yg
    L[r + 1, 0] = 0.0
    L[r + 1, 1] = -fy * izg
    L[r + 1, 2] = fy * (yg * izg + 4.0 * (A * n11 + B * n02))
    L[r + 1, 3] = fy * (1.0 + yg * yg + 4.0 * n02)
    L[r + 1, 4] = -fy * (xg * yg + 4.0 * n11)
    L[r + 1, 5] = -fy * xg
    L[r + 2, 0] = -fa * A
    L[r + 2, 1] = -fa * B
    L[r + 2, 2] = fa * (3.0 * izg - C)
    L[r + 2, 3] = 3.0 * fa * yg
    L[r + 2, 4] = -3.0 * fa * xg
    L[r + 2, 5] = 0.0


@kernel
def _mget(m: np.ndarray, k: int, l_: int) -> float:
    return m[k, l_] if k >= 0 and l_ >= 0 else 0.0


@kernel
def _moment_row(m: np.ndarray, i: int, j: int, A: float, B: float, C: float, out: np.ndarray):
    """Chaumette's row of the raw moment ``m_ij`` (the module docstring) into ``out`` (6,)."""
    mij = m[i, j]
    n = i + j + 3
    out[0] = -i * (A * mij + B * _mget(m, i - 1, j + 1) + C * _mget(m, i - 1, j)) - A * mij
    out[1] = -j * (A * _mget(m, i + 1, j - 1) + B * mij + C * _mget(m, i, j - 1)) - B * mij
    out[2] = n * (A * m[i + 1, j] + B * m[i, j + 1] + C * mij) - C * mij
    out[3] = n * m[i, j + 1] + j * _mget(m, i, j - 1)
    out[4] = -n * m[i + 1, j] - i * _mget(m, i - 1, j)
    out[5] = i * _mget(m, i - 1, j + 1) - j * _mget(m, i + 1, j - 1)


@kernel
def _orientation_row(
    m: np.ndarray, A: float, B: float, C: float, fx: float, fy: float, out: np.ndarray
) -> float:
    """:func:`orientation_interaction` writing ``L_alpha`` into ``out`` (6,); returns ``alpha``
    (NaN, and a NaN row, without a principal axis)."""
    a = m[0, 0]
    xg, yg = m[1, 0] / a, m[0, 1] / a
    Lm = np.empty((6, 6))  # rows of m00, m10, m01, m20, m11, m02
    for q in range(6):  # (orders from arrays: a call with literal ints compiles once per value)
        _moment_row(m, _ORDERS_I[q], _ORDERS_J[q], A, B, C, Lm[q])
    mu20 = m[2, 0] - xg * m[1, 0]
    mu11 = m[1, 1] - xg * m[0, 1]
    mu02 = m[0, 2] - yg * m[0, 1]
    fxx, fyy, fxy = fx * fx, fy * fy, fx * fy
    X = fxx * mu20 - fyy * mu02
    Y = 2.0 * fxy * mu11
    den = X * X + Y * Y
    if den == 0.0:
        out[:] = math.nan
        return math.nan
    xx, xy, yy = xg * xg, xg * yg, yg * yg
    for k in range(6):
        d20 = Lm[3, k] - 2.0 * xg * Lm[1, k] + xx * Lm[0, k]
        d11 = Lm[4, k] - yg * Lm[1, k] - xg * Lm[2, k] + xy * Lm[0, k]
        d02 = Lm[5, k] - 2.0 * yg * Lm[2, k] + yy * Lm[0, k]
        dX = fxx * d20 - fyy * d02
        dY = 2.0 * fxy * d11
        out[k] = 0.5 * (X * dY - Y * dX) / den
    return 0.5 * math.atan2(Y, X)


@kernel
def _raw_moments_3(pts: np.ndarray, k: int) -> np.ndarray:
    """:func:`raw_moments_3` of the first ``k`` rows of ``pts``."""
    s00 = s10 = s01 = s20 = s11 = s02 = s30 = s21 = s12 = s03 = 0.0
    xp, yp = pts[k - 1, 0], pts[k - 1, 1]
    for i in range(k):
        xq, yq = pts[i, 0], pts[i, 1]
        c = xp * yq - xq * yp
        xx, yy = xp * xq, yp * yq
        s00 += c
        s10 += (xp + xq) * c
        s01 += (yp + yq) * c
        s20 += (xp * xp + xx + xq * xq) * c
        s02 += (yp * yp + yy + yq * yq) * c
        s11 += (xp * (yq + 2.0 * yp) + xq * (2.0 * yq + yp)) * c
        s30 += (xp + xq) * (xp * xp + xq * xq) * c
        s03 += (yp + yq) * (yp * yp + yq * yq) * c
        s21 += (xp * xp * (3.0 * yp + yq) + 2.0 * xx * (yp + yq) + xq * xq * (yp + 3.0 * yq)) * c
        s12 += (yp * yp * (3.0 * xp + xq) + 2.0 * yy * (xp + xq) + yq * yq * (xp + 3.0 * xq)) * c
        xp, yp = xq, yq
    sign = -1.0 if s00 < 0.0 else 1.0
    m = np.zeros((4, 4))
    m[0, 0] = sign * s00 / 2.0
    m[1, 0], m[0, 1] = sign * s10 / 6.0, sign * s01 / 6.0
    m[2, 0], m[1, 1], m[0, 2] = sign * s20 / 12.0, sign * s11 / 24.0, sign * s02 / 12.0
    m[3, 0], m[2, 1] = sign * s30 / 20.0, sign * s21 / 60.0
    m[1, 2], m[0, 3] = sign * s12 / 60.0, sign * s03 / 20.0
    return m


@kernel
def _unwrap(alpha: float, reference: float) -> float:
    """:func:`unwrap_half_turn` with a NaN ``reference`` for none (ties: to even ``k``)."""
    if not math.isfinite(reference) or not math.isfinite(alpha):
        return alpha
    return alpha + math.pi * np.rint((reference - alpha) / math.pi)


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
