"""The law evaluation chain as it was before issue 13's fast path (commit c89581f): the
per-camera ``observe``, the two SVD pseudo-inverses of the law and the momentum maps by matrix
inversion. Slow on purpose; tests only (``test_fast_path.py`` checks the library against it).
"""

from __future__ import annotations

import math
from decimal import Decimal, getcontext

import numpy as np
import pinocchio as pin

from reactionless.vision import FeatureSpec, PinholeCamera, PlanarTarget
from reactionless.vision.interaction import orientation_interaction
from reactionless.vision.moments import Moments, raw_moments_3, unwrap_half_turn

Z_MIN = 1e-9
_D_MIN = 1e-12


def observe_reference(
    camera: PinholeCamera,
    target: PlanarTarget,
    oMc: pin.SE3,
    spec: FeatureSpec = FeatureSpec(),  # noqa: B008
    alpha_ref: float | None = None,
) -> dict:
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
    assert corner is None or corner < k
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
    return dict(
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


def momentum_maps_reference(M: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(base_map, S, I~_bm)`` by matrix inversion (before issue 13): ``base_map =
    -H_b^{-1} H_bm``, ``S = ((H_b^{-1})_ww)^{-1}``, ``I~_bm = -S base_map[3:]``."""
    Hb_inv = np.linalg.inv(M[:6, :6])
    base_map = -(Hb_inv @ M[:6, 6:])
    S = np.linalg.inv(Hb_inv[3:, 3:])
    return base_map, S, -(S @ base_map[3:])


def law_reference(J1: np.ndarray, Ibm: np.ndarray) -> tuple[np.ndarray, float, int, int]:
    """``(J_r, mu, rank J1, rank J_s)`` of eq. 6 and 9 from the two truncated SVDs."""
    from reactionless.servo import svd_pinv

    J1_pinv, _, Vr, r1 = svd_pinv(J1)
    Js = Ibm - (Ibm @ Vr.T) @ Vr
    Js_pinv, sig, _, r2 = svd_pinv(Js)
    J_r = J1_pinv - Js_pinv @ (Ibm @ J1_pinv)
    return J_r, float(np.prod(sig)), r1, r2


def _gauss(G: list[list[Decimal]], rhs: list[list[Decimal]]) -> tuple[list[list[Decimal]], Decimal]:
    """``(X, det G)`` with ``G X = rhs`` (Gauss-Jordan, partial pivoting)."""
    k = len(G)
    M = [G[i][:] + rhs[i][:] for i in range(k)]
    det = Decimal(1)
    for c in range(k):
        p = max(range(c, k), key=lambda r: abs(M[r][c]))
        if p != c:
            M[c], M[p] = M[p], M[c]
            det = -det
        det *= M[c][c]
        inv = 1 / M[c][c]
        M[c] = [x * inv for x in M[c]]
        for r in range(k):
            if r != c and M[r][c] != 0:
                f = M[r][c]
                M[r] = [a - f * b for a, b in zip(M[r], M[c], strict=True)]
    return [row[k:] for row in M], det


def law_exact(J1: np.ndarray, Ibm: np.ndarray) -> tuple[np.ndarray, float]:
    """``(J_r, mu)`` of eq. 6 and 9 at 60 digits (``decimal``; the float64 inputs converted
    exactly) where ``A = [J1; I~_bm]`` has full row rank: ``J_r`` the first ``m`` columns of
    ``A^+ = A^T (A A^T)^{-1}``, ``mu = sqrt(det(A A^T) / det(J1 J1^T))`` (the Schur complement
    of ``J1 J1^T`` is ``J_s J_s^T``). Accurate to ~1e-40 relative up to ``cond(A) ~ 1e15``."""
    getcontext().prec = 60
    A = np.concatenate([J1, Ibm])
    p, n = A.shape
    m = J1.shape[0]
    D = [[Decimal(float(x)) for x in row] for row in A]
    G = [[sum(D[i][k] * D[j][k] for k in range(n)) for j in range(p)] for i in range(p)]
    X, det_a = _gauss(G, D)
    _, det_1 = _gauss([row[:m] for row in G[:m]], [[] for _ in range(m)])
    J_r = np.array([[float(X[c][i]) for c in range(m)] for i in range(n)])
    return J_r, float((det_a / det_1).sqrt())


def observations_reference(system, q: np.ndarray) -> list[dict]:
    """Every camera's observation at ``q``, one camera at a time, by the old ``observe``."""
    poses = system.robot.camera_poses(q)
    return [
        observe_reference(m.camera, m.target, M, sp)
        for m, M, sp in zip(system.mounts, poses, system.specs, strict=True)
    ]
