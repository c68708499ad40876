"""Camera and target validation, observation flags, feature names and the package's public face."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pinocchio as pin
import pytest

import reactionless.vision as vision
from reactionless.errors import ReactionlessError, VisionError
from reactionless.vision import (
    PLANARITY_RTOL,
    FeatureSpec,
    PinholeCamera,
    PlanarTarget,
    observe,
)

CAMERA = PinholeCamera.default()
# Camera at the world origin looking along world +x: camera z = world x, camera x (image right)
# = world -y, camera y (image down) = world -z.
R_LOOK_X = np.column_stack([[0.0, -1.0, 0.0], [0.0, 0.0, -1.0], [1.0, 0.0, 0.0]])
FACING = pin.SE3(R_LOOK_X, np.zeros(3))
# 0.2 m wide, 0.1 m high, 1 m ahead, facing the camera (normal towards it).
TARGET = PlanarTarget.rectangle([1.0, 0.0, 0.0], [-1.0, 0.0, 0.0], 0.2, 0.1)


# --- camera -------------------------------------------------------------------------------------


def test_default_camera_is_documented_vga():
    c = PinholeCamera.default()
    assert (c.fx, c.fy, c.cx, c.cy, c.width, c.height) == (800.0, 800.0, 319.5, 239.5, 640, 480)
    np.testing.assert_array_equal(c.K, [[800, 0, 319.5], [0, 800, 239.5], [0, 0, 1]])


@pytest.mark.parametrize(
    "kwargs",
    [
        {"fx": 0.0},
        {"fx": -800.0},
        {"fy": float("nan")},
        {"fy": float("inf")},
        {"cx": float("nan")},
        {"cy": float("inf")},
        {"width": 0},
        {"height": -480},
        {"width": 640.5},
        {"height": True},
        {"fx": "800"},
    ],
)
def test_camera_rejects_bad_intrinsics(kwargs):
    args = {"fx": 800.0, "fy": 800.0, "cx": 319.5, "cy": 239.5, "width": 640, "height": 480}
    args.update(kwargs)
    with pytest.raises(VisionError):
        PinholeCamera(**args)


def test_camera_is_frozen_hashable_and_comparable():
    c = PinholeCamera(fx=800, fy=800, cx=319.5, cy=239.5, width=640.0, height=480)
    assert c == PinholeCamera.default() and hash(c) == hash(PinholeCamera.default())
    assert isinstance(c.width, int) and isinstance(c.fx, float)
    with pytest.raises(AttributeError):
        c.fx = 1.0  # type: ignore[misc]


def test_camera_maps_round_trip():
    c = PinholeCamera(fx=700.0, fy=820.0, cx=300.0, cy=250.0, width=640, height=480)
    xy = np.random.default_rng(0).uniform(-0.5, 0.5, (10, 2))
    uv = c.to_pixels(xy)
    np.testing.assert_allclose(uv, xy * [700.0, 820.0] + [300.0, 250.0])
    np.testing.assert_allclose(c.to_normalized(uv), xy, atol=1e-15)
    with pytest.raises(VisionError):
        c.to_pixels(np.zeros(2))


def test_contains_uses_outer_pixel_edges_and_margin():
    w, h = CAMERA.width, CAMERA.height
    pts = np.array(
        [
            [-0.5, -0.5],  # outer corner of pixel (0, 0): inside (closed)
            [w - 0.5, h - 0.5],  # outer corner of the last pixel: inside
            [-0.5 - 1e-9, 100.0],  # just left of the image
            [100.0, h - 0.5 + 1e-9],  # just below
            [np.nan, 10.0],
        ]
    )
    np.testing.assert_array_equal(CAMERA.contains(pts), [True, True, False, False, False])
    np.testing.assert_array_equal(
        CAMERA.contains(np.array([[9.5, 9.5], [9.4, 100.0]]), margin=10.0), [True, False]
    )


# --- target -------------------------------------------------------------------------------------


def test_rectangle_corners_normal_and_offset():
    t = PlanarTarget.rectangle([1.0, 2.0, 3.0], [0.0, 0.0, 2.0], 0.4, 0.2, up=[0.0, 1.0, 0.0])
    np.testing.assert_allclose(t.normal, [0, 0, 1], atol=1e-15)
    assert t.offset == pytest.approx(3.0)
    assert t.area == pytest.approx(0.08)
    # e_h = +y, e_w = e_h x n = +x; bottom-left, bottom-right, top-right, top-left.
    np.testing.assert_allclose(
        t.corners,
        [[0.8, 1.9, 3.0], [1.2, 1.9, 3.0], [1.2, 2.1, 3.0], [0.8, 2.1, 3.0]],
        atol=1e-15,
    )
    assert np.allclose(t.corners @ t.normal, t.offset)
    with pytest.raises(ValueError):
        t.corners[0, 0] = 5.0  # read-only


def test_normal_follows_corner_order():
    ccw = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 1.0], [0.0, 1.0, 1.0]])
    np.testing.assert_allclose(PlanarTarget(ccw).normal, [0, 0, 1], atol=1e-15)
    np.testing.assert_allclose(PlanarTarget(ccw[::-1]).normal, [0, 0, -1], atol=1e-15)
    assert PlanarTarget(ccw[::-1]).offset == pytest.approx(-1.0)


def test_target_equality_by_corners():
    assert TARGET == PlanarTarget(TARGET.corners.copy())
    assert hash(TARGET) == hash(PlanarTarget(TARGET.corners.copy()))
    assert TARGET != PlanarTarget(TARGET.corners[::-1])


SQUARE = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0]])


@pytest.mark.parametrize(
    ("corners", "message"),
    [
        (SQUARE[:2], "shape"),
        (SQUARE[:, :2], "shape"),
        (np.where(SQUARE == 1.0, np.nan, SQUARE), "finite"),
        (SQUARE + [[0, 0, 0], [0, 0, 0], [0, 0, 1e-3], [0, 0, 0]], "not planar"),
        (SQUARE[[0, 1, 3, 2]], "self-intersecting"),  # bow-tie
        (np.array([[0.0, 0, 0], [2, 0, 0], [1, 0, 0], [1, 1, 0]]), "self-intersecting"),  # fold
        (np.array([[0.0, 0, 0], [1, 0, 0], [2, 0, 0]]), "collinear"),
        (SQUARE[[0, 1, 1, 2, 3]], "coincide"),  # repeated corner
        (np.zeros((4, 3)), "coincide"),
        # Non-adjacent edges touching at a point: an hourglass pinched at (1, 1).
        (
            np.array([[0.0, 0, 0], [2, 0, 0], [1, 1, 0], [2, 2, 0], [0, 2, 0], [1, 1, 0]]),
            "self-int",
        ),
    ],
)
def test_target_rejects_invalid_polygons(corners, message):
    with pytest.raises(VisionError, match=message):
        PlanarTarget(corners)


def test_planarity_tolerance_is_relative_to_diameter():
    diameter = np.sqrt(2.0)
    ok = SQUARE.copy()
    ok[2, 2] = 2.0 * PLANARITY_RTOL * diameter  # h/4 = 0.5 tolerance off the fitted plane
    PlanarTarget(ok)  # accepted
    bad = SQUARE.copy()
    bad[2, 2] = 8.0 * PLANARITY_RTOL * diameter  # the fit spreads it: h/4 off the fitted plane
    with pytest.raises(VisionError, match="not planar"):
        PlanarTarget(bad)


def test_non_convex_simple_polygon_is_accepted():
    arrow = np.array([[0.0, 0, 0], [2, 0, 0], [1, 0.5, 0], [2, 1, 0], [0, 1, 0]])
    assert PlanarTarget(arrow).area == pytest.approx(1.5)


def test_rectangle_rejects_bad_arguments():
    with pytest.raises(VisionError, match="parallel"):
        PlanarTarget.rectangle([0, 0, 0], [0, 0, 1], 1.0, 1.0, up=[0, 0, 2])
    with pytest.raises(VisionError):
        PlanarTarget.rectangle([0, 0, 0], [0, 0, 0], 1.0, 1.0)
    with pytest.raises(VisionError):
        PlanarTarget.rectangle([0, 0, 0], [0, 0, 1], -1.0, 1.0, up=[0, 1, 0])


# --- features and flags -------------------------------------------------------------------------


def test_feature_names_and_sizes():
    assert FeatureSpec().names("cam1") == ["cam1.xg", "cam1.yg", "cam1.a"]
    assert FeatureSpec(corner=2).names("left") == [
        "left.xg",
        "left.yg",
        "left.a",
        "left.p2.x",
        "left.p2.y",
    ]
    assert FeatureSpec().size == 3 and FeatureSpec(0).size == 5
    for bad in (-1, True, 1.5, "0"):
        with pytest.raises(VisionError):
            FeatureSpec(corner=bad)  # type: ignore[arg-type]
    with pytest.raises(VisionError, match="out of range"):
        observe(CAMERA, TARGET, FACING, FeatureSpec(corner=4))


def test_facing_target_values_by_hand():
    """Rectangle 0.2 x 0.1 m at 1 m on the optical axis, f = 800 px: 160 x 80 px centred on the
    principal point; corner 0 (bottom-left seen from the camera) at (239.5, 279.5)."""
    obs = observe(CAMERA, TARGET, FACING, FeatureSpec(corner=0))
    np.testing.assert_allclose(obs.values, [319.5, 239.5, 160 * 80, 239.5, 279.5], atol=1e-9)
    assert obs.in_front and obs.in_image and obs.visible
    np.testing.assert_allclose(obs.depths, 1.0)
    np.testing.assert_allclose(obs.plane, (0.0, 0.0, 1.0), atol=1e-15)
    # Frontal plane (A = B = 0): L_a = [0, 0, 2 a / Z, 0, 0, 0] at the centre.
    np.testing.assert_allclose(obs.L[2], [0, 0, 2 * 12800, 0, 0, 0], atol=1e-9)


def test_seen_from_behind_the_plane_is_still_valid():
    """Orientation of the image polygon does not matter: same positive area from the back."""
    back = PlanarTarget(TARGET.corners[::-1])
    a, b = observe(CAMERA, TARGET, FACING), observe(CAMERA, back, FACING)
    np.testing.assert_allclose(a.values, b.values, atol=1e-9)
    np.testing.assert_allclose(a.L, b.L, atol=1e-9)


def test_in_image_flag_when_a_corner_leaves_the_image():
    # Shift the camera so that the target's right edge lands just past the image border.
    obs = observe(CAMERA, TARGET, FACING)
    u_max = obs.corners_px[:, 0].max()  # 399.5
    dx_m = (CAMERA.width - 0.5 - u_max) / CAMERA.fx  # image shift to reach the border, at Z = 1
    just_in = observe(CAMERA, TARGET, FACING * pin.SE3(np.eye(3), np.array([-dx_m + 1e-9, 0, 0])))
    just_out = observe(CAMERA, TARGET, FACING * pin.SE3(np.eye(3), np.array([-dx_m - 1e-6, 0, 0])))
    assert just_in.in_image and not just_out.in_image
    assert just_out.in_front and not just_out.visible


def test_target_behind_camera_is_flagged_with_finite_numbers():
    behind = FACING * pin.SE3(
        np.eye(3), np.array([0.0, 0.0, 2.0])
    )  # 2 m forward: target 1 m behind
    obs = observe(CAMERA, TARGET, behind, FeatureSpec(corner=1))
    assert not obs.in_front and not obs.visible
    assert np.isfinite(obs.values).all() and np.isfinite(obs.L).all()
    # One corner behind, three in front (target strongly tilted across the image plane).
    tilted = FACING * pin.SE3(
        pin.rpy.rpyToMatrix(0.0, np.radians(89.0), 0.0), np.array([0.0, 0.0, 1.0])
    )
    obs = observe(CAMERA, TARGET, tilted)
    assert (obs.depths <= 0).any() and not obs.in_front
    assert np.isfinite(obs.values).all() and np.isfinite(obs.L).all()


def test_camera_in_target_plane_is_flagged():
    """Edge-on view (the camera centre on the target's plane): zero area, not visible, finite."""
    # Camera at (1, -1, 0), on the target plane x = 1, looking along world +y at the target.
    R = np.column_stack([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])
    edge_on = pin.SE3(R, np.array([1.0, -1.0, 0.0]))
    obs = observe(CAMERA, TARGET, edge_on)
    assert obs.in_front
    assert obs.values[2] == pytest.approx(0.0, abs=1e-9)
    assert not obs.visible
    assert np.isfinite(obs.values).all() and np.isfinite(obs.L).all()


# --- package face -------------------------------------------------------------------------------


def test_public_names_exist_and_errors_are_project_errors():
    for name in vision.__all__:
        assert hasattr(vision, name), name
    assert issubclass(VisionError, ReactionlessError)


def test_vision_does_not_import_robot_servo_or_planner():
    code = (
        "import sys, reactionless.vision; "
        "bad = [m for m in sys.modules if m.split('.')[:2] in "
        "(['reactionless', 'robot'], ['reactionless', 'servo'], ['reactionless', 'planner'])]; "
        "print(bad); sys.exit(1 if bad else 0)"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert result.returncode == 0, result.stdout + result.stderr
