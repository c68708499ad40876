"""The whole chain robot + vision + law (DESIGN section 3 acceptance test).

Along a momentum-conserving motion (base twist from zero momentum, integrated on the manifold
with ``pin.integrate``), the measured feature change over a small step must match
``J1 theta_dot dt`` to first order, at random configurations. A frame, sign or unit mistake
anywhere in robot or vision breaks it.
"""

from __future__ import annotations

import numpy as np
import pytest

from conftest import random_configuration
from reactionless.servo import CameraMount, EyeInHandSystem
from reactionless.vision import FeatureSpec, PinholeCamera, PlanarTarget


def system_seeing_targets(robot, q, rng, spec):
    """Targets placed 1.5-3 m ahead of each camera at q, tilted up to 40 degrees, off-centre."""
    st = robot.evaluate(q)
    mounts = []
    for k, (frame, pose) in enumerate(zip(robot.camera_frames, st.camera_poses, strict=True)):
        R, p = pose.rotation, pose.translation
        depth = rng.uniform(1.5, 3.0)
        centre = p + R @ np.array([rng.uniform(-0.2, 0.2), rng.uniform(-0.15, 0.15), depth])
        tilt = np.deg2rad(rng.uniform(0, 40))
        az = rng.uniform(0, 2 * np.pi)
        n_cam = np.array([np.sin(tilt) * np.cos(az), np.sin(tilt) * np.sin(az), -np.cos(tilt)])
        target = PlanarTarget.rectangle(centre, R @ n_cam, 0.5, 0.35, up=-R[:, 1])
        mounts.append(CameraMount(f"cam{k + 1}", frame, PinholeCamera.default(), target))
    return EyeInHandSystem(robot, mounts, spec)


@pytest.mark.parametrize("spec", [FeatureSpec(), FeatureSpec(corner=2)], ids=["6", "10"])
def test_measured_feature_change_matches_J1(robot, spec):
    rng = np.random.default_rng(21)
    worst = 0.0
    for _ in range(15):
        q = random_configuration(robot, rng)
        system = system_seeing_targets(robot, q, rng, spec)
        st = system.evaluate(q)
        assert st.visible
        td = rng.normal(size=14) * 0.05
        v = st.robot.velocity(td)
        h = 1e-5
        fp = system.features(robot.integrate(q, v, h))
        fm = system.features(robot.integrate(q, v, -h))
        fd = (fp - fm) / (2 * h)
        pred = st.J1 @ td
        scale = np.abs(st.J1).max(axis=1) * np.linalg.norm(td)  # per-row magnitude
        err = np.abs(fd - pred) / scale
        worst = max(worst, float(err.max()))
    assert worst < 1e-6, worst


def test_one_sided_error_is_second_order(robot):
    """Forward steps: the residual of the first-order prediction shrinks 4x per halved step."""
    rng = np.random.default_rng(22)
    q = random_configuration(robot, rng)
    system = system_seeing_targets(robot, q, rng, FeatureSpec())
    st = system.evaluate(q)
    td = rng.normal(size=14) * 0.05
    v = st.robot.velocity(td)
    res = []
    for h in (4e-3, 2e-3, 1e-3):
        df = system.features(robot.integrate(q, v, h)) - st.features
        res.append(np.linalg.norm(df - h * st.J1 @ td))
    assert res[0] / res[1] == pytest.approx(4, rel=0.15)
    assert res[1] / res[2] == pytest.approx(4, rel=0.15)


@pytest.mark.parametrize("spec", [FeatureSpec(), FeatureSpec(corner=0)], ids=["6", "10"])
def test_reactionless_law_on_the_real_chain(robot, spec):
    """With J1 from the chain: the features move as asked and the base does not rotate."""
    rng = np.random.default_rng(23)
    for _ in range(10):
        q = random_configuration(robot, rng)
        system = system_seeing_targets(robot, q, rng, spec)
        st = system.evaluate(q)
        assert st.law.regular and st.mu > 0
        s_dot = rng.normal(size=system.m) * 5
        s_dot[2 :: spec.size] *= 100  # areas [px^2/s]
        td = st.theta_dot(s_dot)
        np.testing.assert_allclose(st.J1 @ td, s_dot, atol=1e-8 * np.abs(s_dot).max())
        w = st.robot.base_angular_velocity(td)
        assert np.linalg.norm(w) < 1e-13 * max(1.0, np.linalg.norm(td))
        assert np.linalg.norm(st.robot.coupling_inertia @ td) < 1e-10 * np.linalg.norm(td)
        # the base twist of the law's velocity is the zero-momentum one
        np.testing.assert_allclose(st.velocity(s_dot)[:6], st.robot.base_twist(td), atol=1e-12)
        # and a small step (joints move ~1e-5 rad) moves the features by s_dot dt, the base
        # attitude only to second order
        h = 1e-5 / np.linalg.norm(td)
        q1 = robot.integrate(q, st.velocity(s_dot), h)
        df = system.features(q1) - st.features
        gross = h * (np.abs(st.J1) @ np.abs(td))  # per row, before cancellations
        assert np.all(np.abs(df - h * s_dot) <= 1e-3 * gross)
        R0 = st.robot.base_rotation
        R1 = robot.evaluate(q1).base_rotation
        assert np.abs(R0.T @ R1 - np.eye(3)).max() < 1e-14
