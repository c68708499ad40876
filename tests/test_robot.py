"""Momentum, base motion, coupling inertia and generalized Jacobians of the robot layer.

Every claim is checked against an independent computation: Pinocchio's centroidal momentum, its
frame velocities, the paper's eq. 8 form, and a two-body system solved by hand.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from conftest import random_configuration
from reactionless.errors import ConfigurationError, FrameNotFound, ModelError
from reactionless.robot import FreeFloatingRobot

ROOT = Path(__file__).resolve().parents[1]
N_STATES = 25


def states(robot, seed):
    rng = np.random.default_rng(seed)
    for _ in range(N_STATES):
        q = random_configuration(robot, rng)
        yield q, robot.evaluate(q), rng.normal(size=robot.n_joints)


@pytest.mark.parametrize("variant", ["table1", "physical"])
def test_base_twist_gives_zero_total_momentum(variant):
    robot = FreeFloatingRobot.builtin(variant)
    for q, st, td in states(robot, 1):
        v = st.velocity(td)
        h = robot.centroidal_momentum(q, v)
        # Without the base motion the momentum is large: the check is not vacuous.
        h0 = robot.centroidal_momentum(q, np.concatenate([np.zeros(6), td]))
        assert np.linalg.norm(h0) > 1.0
        assert np.linalg.norm(h) < 1e-9 * np.linalg.norm(h0)


def test_eq8_form_gives_the_same_base_twist(robot):
    """t_b = J_be^{-1} (t_e - J_me theta_dot) (eq. 8) with t_e from Pinocchio's frame velocity."""
    for q, st, td in states(robot, 2):
        v = st.velocity(td)
        for cam, J in zip(robot.camera_frames, st.camera_jacobians, strict=True):
            t_e = robot.frame_velocity(q, v, cam)
            J_be, J_me = J[:, :6], J[:, 6:]
            t_b = np.linalg.solve(J_be, t_e - J_me @ td)
            np.testing.assert_allclose(
                t_b, st.base_twist(td), rtol=0, atol=1e-10 * (1 + np.abs(t_b).max())
            )


def test_coupling_inertia_vanishes_iff_base_does_not_rotate(robot):
    for _q, st, td in states(robot, 3):
        C = st.coupling_inertia
        # generic rates: both non-zero, and the Schur relation holds exactly
        w = st.base_angular_velocity(td)
        assert np.linalg.norm(C @ td) > 1e-3 and np.linalg.norm(w) > 1e-6
        np.testing.assert_allclose(
            st.base_rotational_inertia @ w, -C @ td, atol=1e-9 * np.linalg.norm(C @ td)
        )
        # null-space rates of I~_bm: the base does not rotate (it may translate)
        _, _, Vt = np.linalg.svd(C)
        N = Vt[3:].T
        assert N.shape == (14, 11)
        tn = N @ np.random.default_rng(0).normal(size=11)
        assert np.linalg.norm(st.base_angular_velocity(tn)) < 1e-12 * np.linalg.norm(tn)
        # conversely, rates with zero base rotation are in the null space of I~_bm
        W = st.base_map[3:]
        _, _, Vw = np.linalg.svd(W)
        tw = Vw[3:].T @ np.random.default_rng(1).normal(size=11)
        assert np.linalg.norm(C @ tw) < 1e-9 * np.linalg.norm(C) * np.linalg.norm(tw)


def test_generalized_jacobian_gives_pinocchio_camera_twist(robot):
    for q, st, td in states(robot, 4):
        v = st.velocity(td)
        for cam, Jg in zip(robot.camera_frames, st.generalized_jacobians, strict=True):
            expected = robot.frame_velocity(q, v, cam)
            np.testing.assert_allclose(Jg @ td, expected, atol=1e-10 * (1 + np.abs(expected).max()))


def test_generalized_jacobian_matches_finite_differences(robot):
    """Central differences of the camera pose along the momentum-conserving motion."""
    rng = np.random.default_rng(5)
    eps = 1e-6
    for _ in range(5):
        q = random_configuration(robot, rng)
        st = robot.evaluate(q)
        td = rng.normal(size=14)
        v = st.velocity(td)
        for k, cam in enumerate(robot.camera_frames):
            Mp = robot.frame_placement(robot.integrate(q, v, eps), cam)
            Mm = robot.frame_placement(robot.integrate(q, v, -eps), cam)
            fd = pin.log6(Mm.actInv(Mp)).vector / (2 * eps)
            np.testing.assert_allclose(
                st.generalized_jacobians[k] @ td, fd, atol=1e-6 * np.abs(fd).max()
            )


def test_center_of_mass_stays_put_along_zero_momentum_motion(robot):
    """Zero linear momentum: the CoM drift over a step is second order in the step."""
    rng = np.random.default_rng(6)
    q = random_configuration(robot, rng)
    td = rng.normal(size=14)
    drifts = []
    for h in (1e-2, 5e-3):
        st = robot.evaluate(q)
        q1 = robot.integrate(q, st.velocity(td), h)
        drifts.append(np.linalg.norm(robot.center_of_mass(q1) - robot.center_of_mass(q)))
    # halving the step divides the drift by ~4 (second order), far below the first-order motion
    assert drifts[0] / drifts[1] == pytest.approx(4.0, rel=0.1)
    assert drifts[0] < 1e-3 * 1e-2 * np.linalg.norm(td) * 7


TWO_BODY = """<?xml version="1.0"?>
<robot name="two_body">
  <link name="base">
    <inertial><origin xyz="0 0 0"/><mass value="{m1}"/>
      <inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="{I1}"/></inertial>
  </link>
  <joint name="j" type="revolute">
    <parent link="base"/><child link="arm"/><origin xyz="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3.2" upper="3.2" effort="1" velocity="1"/>
  </joint>
  <link name="arm">
    <inertial><origin xyz="{l} 0 0"/><mass value="{m2}"/>
      <inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="{I2}"/></inertial>
  </link>
  <joint name="cam_joint" type="fixed"><parent link="arm"/><child link="cam"/>
    <origin xyz="{l} 0 0"/></joint>
  <link name="cam"/>
</robot>
"""


@pytest.mark.parametrize("theta", [0.0, 0.7, -2.0])
def test_two_body_toy_matches_hand_solution(theta):
    """Base (m1, I1) and a link (m2, I2, COM at l) on a z joint at the base COM. Zero angular
    momentum about the system COM gives w_b = -(I2 + mu l^2) / (I1 + I2 + mu l^2) theta_dot with
    the reduced mass mu = m1 m2 / (m1 + m2); zero linear momentum moves the base COM by
    -(m2 / M) l d(u)/dt with u the unit vector to the link COM."""
    m1, I1, m2, I2, l = 10.0, 2.0, 3.0, 0.5, 0.8
    robot = FreeFloatingRobot(TWO_BODY.format(m1=m1, I1=I1, m2=m2, I2=I2, l=l), ["cam"])
    q = robot.configuration([theta])
    st = robot.evaluate(q)
    td = np.array([1.3])
    mu = m1 * m2 / (m1 + m2)
    wz = -(I2 + mu * l**2) / (I1 + I2 + mu * l**2) * td[0]
    twist = st.base_twist(td)
    np.testing.assert_allclose(twist[3:], [0, 0, wz], atol=1e-12)
    phidot = wz + td[0]
    u_dot = phidot * np.array([-np.sin(theta), np.cos(theta), 0.0])  # base frame = world here
    np.testing.assert_allclose(twist[:3], -(m2 / (m1 + m2)) * l * u_dot, atol=1e-12)
    # coupling inertia of the toy is the numerator of w_b, on the z row
    np.testing.assert_allclose(st.coupling_inertia[:, 0], [0, 0, I2 + mu * l**2], atol=1e-12)


def test_table1_base_block_is_positive_definite_and_full_matrix_singular(robot):
    rng = np.random.default_rng(7)
    for _ in range(10):
        M = robot.evaluate(random_configuration(robot, rng)).mass_matrix
        eb = np.linalg.eigvalsh(M[:6, :6])
        assert eb.min() > 500.0  # about 534 to 2300 kg, kg m^2
        assert np.linalg.eigvalsh(M).min() < 1e-9 * eb.max()  # link 7 massless: singular


def test_physical_variant_mass_matrix_is_positive_definite(physical_robot):
    rng = np.random.default_rng(8)
    for _ in range(10):
        M = physical_robot.evaluate(random_configuration(physical_robot, rng)).mass_matrix
        assert np.linalg.eigvalsh(M).min() > 1e-6
        assert np.allclose(M, M.T, atol=0)


def test_physical_variant_inertias_satisfy_triangle_inequality(physical_robot):
    for inertia in physical_robot.model.inertias[1:]:
        Ip = np.linalg.eigvalsh(inertia.inertia)
        assert Ip.min() > 0
        assert Ip[0] + Ip[1] >= Ip[2] - 1e-12


def test_table1_masses_match_the_paper(robot):
    masses = robot.link_masses
    assert masses["base"] == 500.0
    arm = [masses[f"arm1_link{i}"] for i in range(1, 8)]
    assert arm == [3.0, 0.63, 0.756, 6.85, 7.606, 0.653, 0.0]
    assert robot.total_mass == pytest.approx(538.99)


def test_shipped_urdfs_are_generated():
    res = subprocess.run(
        [sys.executable, str(ROOT / "tools" / "make_dual_arm_urdf.py"), "--check"],
        capture_output=True,
        text=True,
    )
    assert res.returncode == 0, res.stdout + res.stderr


def test_home_cameras_look_forward(robot):
    st = robot.evaluate(robot.home())
    for pose in st.camera_poses:
        np.testing.assert_allclose(pose.rotation[:, 2], [1, 0, 0], atol=1e-12)
    # mirror symmetry about the x-z plane
    p1, p2 = (p.translation for p in st.camera_poses)
    np.testing.assert_allclose(p1 * [1, -1, 1], p2, atol=1e-12)


def test_bad_inputs_raise_project_errors(robot, tmp_path):
    with pytest.raises(ConfigurationError):
        robot.configuration(np.zeros(13))
    with pytest.raises(ConfigurationError):
        robot.evaluate(np.full(robot.nq, np.nan))
    with pytest.raises(FrameNotFound, match="arm1_camera"):
        FreeFloatingRobot(robot.urdf, ["nope"])
    with pytest.raises(ModelError):
        FreeFloatingRobot.from_urdf(tmp_path / "missing.urdf", ["cam"])
    bad = tmp_path / "bad.urdf"
    bad.write_text("<robot name='x'><link name='a'>")
    with pytest.raises(ModelError):
        FreeFloatingRobot.from_urdf(bad, ["a"])
    with pytest.raises(ModelError):
        FreeFloatingRobot.builtin("nope")
