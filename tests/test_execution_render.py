"""Camera images in MuJoCo: conventions, intrinsics in pixels, moments against the exact polygon.

Runs in CI (``CI=true``) without skipping: ``.ci/run`` installs Mesa's EGL. Elsewhere a missing
``mujoco`` or GL context skips with the reason.
"""

from __future__ import annotations

import numpy as np
import pytest

from conftest import IN_CI, require_mujoco

mujoco = require_mujoco()

from reactionless.execution import build_mujoco  # noqa: E402
from reactionless.execution.cameras import CameraRig, measure_features, opencv_view  # noqa: E402
from reactionless.execution.mjmodel import to_mujoco_state  # noqa: E402
from reactionless.robot import FreeFloatingRobot  # noqa: E402
from reactionless.scenario import load_scenario  # noqa: E402
from reactionless.servo import CameraMount  # noqa: E402
from reactionless.vision import FeatureSpec, PinholeCamera  # noqa: E402
from reactionless.vision.moments import image_moments, polygon_moments  # noqa: E402

#: off-centre principal point and unequal focal lengths: a sign or axis mistake shows
INTRINSICS = dict(fx=820.0, fy=790.0, cx=300.0, cy=250.0, width=640, height=480)


@pytest.fixture(scope="module")
def setup():
    sc = load_scenario("symmetric-physical", features=10)
    robot: FreeFloatingRobot = sc.robot
    cams = [dict(INTRINSICS) for _ in sc.mounts]
    mounts = [
        CameraMount(m.name, m.frame, PinholeCamera(**INTRINSICS), m.target) for m in sc.mounts
    ]
    mj = build_mujoco(robot, 1e-3, cams, [m.target.corners for m in mounts])
    rig = CameraRig(mj, mounts, renderer="auto")
    if rig.renderer != "mujoco":
        if IN_CI:
            pytest.fail(f"no GL context in CI: {rig.why}")
        pytest.skip(f"MuJoCo cannot render here: {rig.why}")
    yield sc, robot, mj, mounts, rig
    rig.close()


def _same_centroid(a, b, tol: float) -> None:
    """Two moment sets' centroids agree to ``tol`` [px] in both image axes."""
    assert abs(a.xg - b.xg) < tol and abs(a.yg - b.yg) < tol, (a.centroid, b.centroid)


def _exact_polygon(robot, mount, q, k):
    """The target's corners projected through our camera model [px] (geometry: the reference)."""
    pose = robot.camera_poses(q)[k]
    P = (mount.target.corners - pose.translation) @ pose.rotation
    c = mount.camera
    return P[:, :2] / P[:, 2:] * [c.fx, c.fy] + [c.cx, c.cy]


def _states(sc, robot, count=3):
    rng = np.random.default_rng(11)
    for _ in range(count):
        q = sc.q_init.copy()
        q[7:] += rng.normal(scale=0.01, size=robot.n_joints)
        yield q


def test_rendered_moments_match_the_exact_projected_polygon(setup):
    sc, robot, mj, mounts, rig = setup
    data = mujoco.MjData(mj.model)
    for q in _states(sc, robot):
        data.qpos[:], data.qvel[:] = to_mujoco_state(q, np.zeros(robot.nv))
        mujoco.mj_forward(mj.model, data)
        for k, img in enumerate(rig.images(data)):
            uv = _exact_polygon(robot, mounts[k], q, k)
            assert mounts[k].camera.contains(uv, margin=2.0).all()  # no clipping at the border
            exact = polygon_moments(uv)
            got = image_moments(img)
            perimeter = float(np.linalg.norm(uv - np.roll(uv, 1, axis=0), axis=1).sum())
            # 4x multisampled edges: centroid within 0.05 px (measured <= 0.03 px; a half-pixel
            # or principal-point mistake gives >= 0.5 px), area within 1 % of a pixel per unit
            # of perimeter
            _same_centroid(got, exact, 0.05)
            assert abs(got.m00 - exact.m00) < 0.01 * perimeter
            # the plate is unlit: fully covered pixels are saturated, the rest black
            assert img.max() == 255 and np.count_nonzero((img > 0) & (img < 255)) < perimeter * 2


def test_camera_pose_from_mujoco_is_ours(setup):
    """MuJoCo's camera (-z forward, y up) turned back into ours (z forward, y down)."""
    sc, robot, mj, mounts, rig = setup
    data = mujoco.MjData(mj.model)
    q = next(_states(sc, robot, 1))
    data.qpos[:], data.qvel[:] = to_mujoco_state(q, np.zeros(robot.nv))
    mujoco.mj_forward(mj.model, data)
    for k, pose in enumerate(robot.camera_poses(q)):
        got = rig.camera_pose(data, k)
        np.testing.assert_allclose(got.rotation, pose.rotation, atol=1e-12)
        np.testing.assert_allclose(got.translation, pose.translation, atol=1e-12)


def test_opencv_fallback_agrees_with_the_mujoco_image(setup):
    sc, robot, mj, mounts, rig = setup
    data = mujoco.MjData(mj.model)
    q = next(_states(sc, robot, 1))
    data.qpos[:], data.qvel[:] = to_mujoco_state(q, np.zeros(robot.nv))
    mujoco.mj_forward(mj.model, data)
    for k, img in enumerate(rig.images(data)):
        cv = opencv_view(mounts[k], rig.camera_pose(data, k))
        a, b = image_moments(img), image_moments(cv)
        _same_centroid(a, b, 0.03)
        assert abs(a.m00 - b.m00) < 5.0


def test_corner_feature_is_measured_from_the_image(setup):
    sc, robot, mj, mounts, rig = setup
    data = mujoco.MjData(mj.model)
    q = next(_states(sc, robot, 1))
    data.qpos[:], data.qvel[:] = to_mujoco_state(q, np.zeros(robot.nv))
    mujoco.mj_forward(mj.model, data)
    for k, img in enumerate(rig.images(data)):
        uv = _exact_polygon(robot, mounts[k], q, k)
        # cv2.cornerSubPix on the binary region's corner: measured 0.15-0.35 px from the exact
        # corner (the corner feature is the least accurate one); the nearest corner to a hint a
        # few pixels off is taken, not another one
        for corner in (0, 2):
            s = measure_features(img, FeatureSpec(corner), uv[corner] + 3.0)
            assert np.linalg.norm(s[3:5] - uv[corner]) < 0.5, corner
