"""Interaction matrices against central finite differences on SE(3).

Each camera pose is perturbed in Pinocchio's LOCAL convention, ``oMc * exp6(+-eps e_j)``, so the
finite difference of the features is ``L[:, j]`` for the camera twist expressed in the camera
frame (``reactionless.vision`` contract).

Error measure: per row ``i``, ``max_j |L_fd[i, j] - L[i, j]| / ||L[i, :]||_2`` (rows have one unit
each, so this does not let a px^2 area row hide an error in a px centroid row). With ``eps = 1e-6``
the central-difference truncation error is ``~eps^2 |s'''| ~ 1e-12`` relative and the round-off
``~1e-16 |s| / (eps |L_i|) ~ 1e-10`` (``|s| / |L_i|`` is about the depth, ~1 m); measured errors are
below ~2e-9 (200 random views). ``TOL = 1e-6`` keeps two orders of margin while any wrong term is
caught: the smallest terms of the Chaumette rows, ``4 (A n20 + B n11)`` and ``4 n11``, are
2e-4..4e-2 of the row norm for these targets, so even a 3 for a 4 there errs by >= 5e-5, 50 x TOL.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from reactionless.errors import VisionError
from reactionless.vision import (
    FeatureSpec,
    PinholeCamera,
    PlanarTarget,
    moment_interaction,
    observe,
    plane_coefficients,
    point_interaction,
    polygon_moments,
    to_pixels,
)

EPS = 1e-6
TOL = 1e-6
# Non-square pixels and an off-centre principal point, so that fx/fy or cx/cy mix-ups show.
CAMERA = PinholeCamera(fx=700.0, fy=820.0, cx=300.0, cy=250.0, width=640, height=480)


def look_at(eye: np.ndarray, point: np.ndarray, rng: np.random.Generator) -> pin.SE3:
    """Camera pose at ``eye`` with its optical axis (z) through ``point`` and a random roll."""
    z = point - eye
    z /= np.linalg.norm(z)
    a = rng.normal(size=3)
    x = a - (a @ z) * z
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    return pin.SE3(np.column_stack([x, y, z]), eye)


def random_target(rng: np.random.Generator, polygon: bool) -> PlanarTarget:
    """A rectangle, or a random star-shaped polygon (3..7 corners), with a random plane."""
    normal = rng.normal(size=3)
    normal /= np.linalg.norm(normal)
    center = rng.uniform(-1.0, 1.0, size=3)
    if not polygon:
        return PlanarTarget.rectangle(
            center, normal, rng.uniform(0.1, 0.4), rng.uniform(0.1, 0.4), up=rng.normal(size=3)
        )
    e1 = np.cross(normal, rng.normal(size=3))
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(normal, e1)
    while True:
        k = int(rng.integers(3, 8))
        ang = np.sort(rng.uniform(0.0, 2.0 * np.pi, k))
        if np.diff(np.r_[ang, ang[0] + 2.0 * np.pi]).max() < 0.9 * np.pi:
            break  # the centre is inside: star-shaped, hence simple
    r = rng.uniform(0.05, 0.2, k)
    return PlanarTarget(center + (r * np.cos(ang))[:, None] * e1 + (r * np.sin(ang))[:, None] * e2)


def random_view(rng: np.random.Generator, polygon: bool = False) -> tuple[PlanarTarget, pin.SE3]:
    """A target and a camera 0.6..2 m away, viewing direction up to 60 deg off the normal
    (tilted plane: A, B != 0), aimed up to 0.15 m off the target centre (off-centre image)."""
    target = random_target(rng, polygon)
    center = target.corners.mean(axis=0)
    n = target.normal
    while True:
        d = rng.normal(size=3)
        d /= np.linalg.norm(d)
        if d @ n > np.cos(np.radians(60.0)):
            break
    eye = center + rng.uniform(0.6, 2.0) * d
    aim = center + rng.uniform(-0.15, 0.15, size=3)
    oMc = look_at(eye, aim, rng)
    assert (to_camera(oMc, target.corners)[:, 2] > 0.1).all()
    return target, oMc


def to_camera(oMc: pin.SE3, X_world: np.ndarray) -> np.ndarray:
    """Camera-frame coordinates (k, 3) of world points (k, 3), with Pinocchio's actInv."""
    return np.array([oMc.actInv(X) for X in X_world])


def fd_jacobian(f, oMc: pin.SE3, eps: float = EPS) -> np.ndarray:
    """Central finite differences of ``f(oMc)`` under LOCAL twists ``oMc * exp6(eps e_j)``."""
    cols = []
    for j in range(6):
        e = np.zeros(6)
        e[j] = eps
        plus = f(oMc * pin.exp6(pin.Motion(e)))
        minus = f(oMc * pin.exp6(pin.Motion(-e)))
        cols.append((plus - minus) / (2.0 * eps))
    return np.column_stack(cols)


def row_rel_error(L_fd: np.ndarray, L: np.ndarray) -> float:
    return float((np.abs(L_fd - L).max(axis=1) / np.linalg.norm(L, axis=1)).max())


def project_norm(target: PlanarTarget, oMc: pin.SE3) -> tuple[np.ndarray, np.ndarray]:
    """Independent projection with Pinocchio: normalised (k, 2) points and depths (k,)."""
    Xc = to_camera(oMc, target.corners)
    return Xc[:, :2] / Xc[:, 2:], Xc[:, 2]


def camera_plane(target: PlanarTarget, oMc: pin.SE3) -> tuple[float, float, float]:
    R, p = oMc.rotation, oMc.translation
    return plane_coefficients(R.T @ target.normal, target.offset - target.normal @ p)


def test_point_interaction_matches_finite_differences():
    rng = np.random.default_rng(1)
    worst = 0.0
    for _ in range(40):
        target, oMc = random_view(rng)
        X = target.corners[int(rng.integers(4))]

        def xy(M, X=X):
            Xc = M.actInv(X)
            return Xc[:2] / Xc[2]

        Xc = oMc.actInv(X)
        L = point_interaction(Xc[0] / Xc[2], Xc[1] / Xc[2], Xc[2])
        worst = max(worst, row_rel_error(fd_jacobian(xy, oMc), L))
    assert worst < TOL


def test_point_interaction_vectorised_stacks_rows():
    x, y, Z = np.array([0.1, -0.2]), np.array([0.3, 0.05]), np.array([1.0, 2.5])
    L = point_interaction(x, y, Z)
    assert L.shape == (4, 6)
    for i in range(2):
        np.testing.assert_array_equal(L[2 * i : 2 * i + 2], point_interaction(x[i], y[i], Z[i]))
    with pytest.raises(VisionError):
        point_interaction(x, y, Z[:1])


@pytest.mark.parametrize("polygon", [False, True], ids=["rectangle", "polygon"])
def test_moment_interaction_matches_finite_differences(polygon):
    rng = np.random.default_rng(2 + polygon)
    worst = 0.0
    tilt = 0.0
    for _ in range(40):
        target, oMc = random_view(rng, polygon)

        def s(M, target=target):
            m = polygon_moments(project_norm(target, M)[0])
            return np.array([m.xg, m.yg, m.m00])

        A, B, C = camera_plane(target, oMc)
        tilt = max(tilt, np.hypot(A, B) / abs(C))
        L = moment_interaction(polygon_moments(project_norm(target, oMc)[0]), A, B, C)
        worst = max(worst, row_rel_error(fd_jacobian(s, oMc), L))
    assert tilt > 0.5  # the sample includes strongly tilted planes (A, B not negligible)
    assert worst < TOL


@pytest.mark.parametrize("corner", [None, 0, 1, 2], ids=lambda c: f"corner={c}")
@pytest.mark.parametrize("polygon", [False, True], ids=["rectangle", "polygon"])
def test_observe_interaction_matches_finite_differences(corner, polygon):
    rng = np.random.default_rng(10 + 2 * (corner or 0) + polygon)
    spec = FeatureSpec(corner)
    worst = 0.0
    for _ in range(25):
        target, oMc = random_view(rng, polygon)
        obs = observe(CAMERA, target, oMc, spec)
        assert obs.in_front and obs.L.shape == (spec.size, 6)
        L_fd = fd_jacobian(lambda M, t=target: observe(CAMERA, t, M, spec).values, oMc)
        worst = max(worst, row_rel_error(L_fd, obs.L))
    assert worst < TOL


def test_observe_values_match_independent_projection():
    """observe() against Pinocchio's actInv + camera.to_pixels + polygon_moments in pixels."""
    rng = np.random.default_rng(20)
    for _ in range(30):
        target, oMc = random_view(rng, polygon=True)
        obs = observe(CAMERA, target, oMc, FeatureSpec(corner=1))
        xy, Z = project_norm(target, oMc)
        uv = CAMERA.to_pixels(xy)
        m = polygon_moments(uv)
        expected = np.array([m.xg, m.yg, m.m00, uv[1, 0], uv[1, 1]])
        np.testing.assert_allclose(obs.values, expected, rtol=1e-10, atol=1e-9)
        np.testing.assert_allclose(obs.corners_px, uv, rtol=0, atol=1e-9)
        np.testing.assert_allclose(obs.depths, Z, rtol=1e-12)
        # The normalised moments it carries map onto the pixel ones.
        px = obs.moments_norm.affine(CAMERA.fx, CAMERA.fy, CAMERA.cx, CAMERA.cy)
        np.testing.assert_allclose(px.as_array(), m.as_array(), rtol=1e-9)
        np.testing.assert_allclose(
            [px.mu20, px.mu11, px.mu02], [m.mu20, m.mu11, m.mu02], rtol=1e-6, atol=1e-6 * m.mu20
        )


def test_observe_interaction_equals_normalised_matrices_in_pixels():
    rng = np.random.default_rng(21)
    for _ in range(10):
        target, oMc = random_view(rng)
        obs = observe(CAMERA, target, oMc, FeatureSpec(corner=3))
        L_mom = to_pixels(moment_interaction(obs.moments_norm, *obs.plane), CAMERA, "moments")
        xy = CAMERA.to_normalized(obs.corners_px[3:4])[0]
        L_pt = to_pixels(point_interaction(xy[0], xy[1], obs.depths[3]), CAMERA, "point")
        np.testing.assert_allclose(obs.L, np.vstack([L_mom, L_pt]), rtol=1e-12, atol=1e-9)
        np.testing.assert_allclose(obs.plane, camera_plane(target, oMc), rtol=1e-12)


def test_first_order_prediction_error_is_second_order():
    """s(oMc exp6(dt xi)) - s(oMc) - L xi dt shrinks like dt^2 (a finite-step check of the twist
    convention): halving dt divides the residual by ~4."""
    rng = np.random.default_rng(22)
    target, oMc = random_view(rng)
    spec = FeatureSpec(corner=0)
    obs = observe(CAMERA, target, oMc, spec)
    xi = np.array([0.05, -0.03, 0.04, 0.2, -0.1, 0.15])
    res = []
    for dt in (1e-2, 5e-3):
        moved = observe(CAMERA, target, oMc * pin.exp6(pin.Motion(xi * dt)), spec)
        res.append(np.linalg.norm(moved.values - obs.values - obs.L @ xi * dt))
    assert 3.0 < res[0] / res[1] < 5.0


def test_plane_coefficients_describe_the_target_plane():
    rng = np.random.default_rng(23)
    for _ in range(10):
        target, oMc = random_view(rng, polygon=True)
        A, B, C = camera_plane(target, oMc)
        # Random points of the target plane (barycentric in the first three corners).
        w = rng.dirichlet(np.ones(3), size=20)
        Xc = to_camera(oMc, w @ target.corners[:3])
        x, y, Z = Xc[:, 0] / Xc[:, 2], Xc[:, 1] / Xc[:, 2], Xc[:, 2]
        np.testing.assert_allclose(A * x + B * y + C, 1.0 / Z, rtol=1e-10)


def test_plane_coefficients_reject_plane_through_camera():
    with pytest.raises(VisionError, match="non-zero"):
        plane_coefficients([0.0, 0.0, 1.0], 0.0)
    with pytest.raises(VisionError):
        plane_coefficients([0.0, 0.0, 1.0], float("nan"))


def test_to_pixels_scales_rows():
    L = np.arange(18.0).reshape(3, 6) + 1.0
    fx, fy = CAMERA.fx, CAMERA.fy
    np.testing.assert_array_equal(
        to_pixels(L, CAMERA, "moments"), L * np.array([[fx], [fy], [fx * fy]])
    )
    np.testing.assert_array_equal(to_pixels(L[:2], CAMERA, "point"), L[:2] * [[fx], [fy]])
    np.testing.assert_array_equal(to_pixels(L[:2], CAMERA, "centroid"), L[:2] * [[fx], [fy]])
    np.testing.assert_array_equal(to_pixels(L[2:], CAMERA, "area"), L[2:] * fx * fy)
    with pytest.raises(VisionError, match="unknown kind"):
        to_pixels(L, CAMERA, "corner")
    with pytest.raises(VisionError):
        to_pixels(L, CAMERA, "point")  # odd row count
    with pytest.raises(VisionError):
        to_pixels(L[:2], CAMERA, "moments")
