"""Flying a plan in MuJoCo (issue 11): the model, the dynamics, the controller, a short flight."""

from __future__ import annotations

import json

import numpy as np
import pinocchio as pin
import pytest

from conftest import IN_CI, random_configuration, require_mujoco, run_cli
from reactionless.errors import ModelError
from reactionless.robot import FreeFloatingRobot
from reactionless.robot.model import builtin_urdf

mujoco = require_mujoco()


from reactionless.execute import simulate_execution  # noqa: E402
from reactionless.execution import (  # noqa: E402
    ExecutionOptions,
    FreeFloatingInverseDynamics,
    HermiteReference,
    build_mujoco,
    check_physical,
    execute_plan,
    write_execution,
)
from reactionless.execution.mjmodel import from_mujoco_state, to_mujoco_state  # noqa: E402
from reactionless.execution.reference import sample_rates  # noqa: E402
from reactionless.planfile import PlanFile  # noqa: E402
from reactionless.vision import feature_scale  # noqa: E402


# -- physical inertias --------------------------------------------------------------------------
def _with_link1_inertia(mass: str, moments: tuple[str, str, str]) -> FreeFloatingRobot:
    text = builtin_urdf("physical")
    old = (
        '<mass value="3"/>\n      '
        '<inertia ixx="0.0663" ixy="0" ixz="0" iyy="0.0337" iyz="0" izz="0.0337"/>'
    )
    assert text.count(old) == 2
    new = (
        f'<mass value="{mass}"/>\n      <inertia ixx="{moments[0]}" ixy="0" ixz="0" '
        f'iyy="{moments[1]}" iyz="0" izz="{moments[2]}"/>'
    )
    return FreeFloatingRobot(text.replace(old, new, 1), ("arm1_camera", "arm2_camera"))


def test_physical_variant_passes_and_table1_is_refused_naming_physical():
    check_physical(FreeFloatingRobot.builtin("physical"))
    with pytest.raises(ModelError, match="not physical.*'physical' variant") as exc:
        check_physical(FreeFloatingRobot.builtin("table1"))
    assert "\n" not in str(exc.value)


@pytest.mark.parametrize(
    "mass, moments, what",
    [
        ("0", ("0.0663", "0.0337", "0.0337"), "mass 0"),
        ("3", ("0.0663", "0.0337", "0"), "not positive definite"),
        ("3", ("0.1", "0.03", "0.03"), "I1 \\+ I2 >= I3"),
    ],
)
def test_each_physical_rule_is_checked(mass, moments, what):
    with pytest.raises(ModelError, match=what):
        check_physical(_with_link1_inertia(mass, moments))


# -- the MuJoCo model -------------------------------------------------------------------------
@pytest.fixture(scope="module")
def mj(physical_robot):
    return build_mujoco(physical_robot, 1e-3)


def _mujoco_mass_matrix(mjr, q, v):
    data = mujoco.MjData(mjr.model)
    data.qpos[:], data.qvel[:] = to_mujoco_state(q, v)
    mujoco.mj_forward(mjr.model, data)
    M = np.zeros((mjr.model.nv, mjr.model.nv))
    mujoco.mj_fullM(mjr.model, data, M)
    return M


def test_mass_matrix_matches_pinocchio_crba(physical_robot, mj):
    rng = np.random.default_rng(3)
    for _ in range(5):
        q = random_configuration(physical_robot, rng)
        M_mj = _mujoco_mass_matrix(mj, q, np.zeros(physical_robot.nv))
        T = np.eye(physical_robot.nv)
        T[:3, :3] = pin.Quaternion(q[3:7]).toRotationMatrix()
        M_pin = physical_robot.evaluate(q).mass_matrix
        np.testing.assert_allclose(T.T @ M_mj @ T, M_pin, atol=1e-9 * np.abs(M_pin).max())


def test_state_maps_are_inverse(physical_robot):
    rng = np.random.default_rng(4)
    q = random_configuration(physical_robot, rng)
    v = rng.normal(size=physical_robot.nv)
    q2, v2 = from_mujoco_state(*to_mujoco_state(q, v))
    np.testing.assert_allclose(q2, q, atol=1e-15)
    np.testing.assert_allclose(v2, v, atol=1e-14)


def _momentum_after_torques(robot, h, T=0.3):
    """Total momentum after flying random joint torques for ``T`` [s] from a zero-momentum state
    (MuJoCo, timestep ``h``)."""
    rng = np.random.default_rng(5)
    q = robot.home()
    q[7:] += rng.normal(scale=0.3, size=14)  # far from the joint limits
    v = robot.evaluate(q).velocity(rng.normal(scale=0.3, size=14))
    mjr = build_mujoco(robot, h)
    data = mujoco.MjData(mjr.model)
    data.qpos[:], data.qvel[:] = to_mujoco_state(q, v)
    scale = 2.0 * np.diag(robot.evaluate(q).mass_matrix)[6:]  # ~2 rad/s^2 per joint
    for k in range(int(round(T / h))):
        data.qfrc_applied[:] = 0.0
        data.qfrc_applied[mjr.dof_joint] = scale * np.sin(10.0 * k * h + np.arange(14))
        mujoco.mj_step(mjr.model, data)
        assert data.nefc == 0  # no joint limit reached: only the torques act
    q1, v1 = from_mujoco_state(data.qpos, data.qvel)
    assert np.abs(q1[7:] - q[7:]).max() > 1e-2  # the torques did move the arms
    return float(np.abs(robot.centroidal_momentum(q1, v1)).max())


def test_mujoco_conserves_zero_momentum_under_joint_torques(physical_robot):
    """Joint torques are internal: the momentum stays zero up to MuJoCo's RK4 error, which
    shrinks at (at least) third order in the step."""
    coarse = _momentum_after_torques(physical_robot, 2e-3)
    fine = _momentum_after_torques(physical_robot, 1e-3)
    assert fine < 1e-6
    assert coarse / fine > 8.0


# -- reference and inverse dynamics ----------------------------------------------------------
def test_hermite_reference_interpolates_positions_and_rates_c1():
    rng = np.random.default_rng(6)
    N, n = 6, 3
    t = np.arange(N) * 0.1
    jv = rng.normal(size=(N, n))
    jv[0] = 0.0
    pos = np.cumsum(np.vstack([np.zeros(n), 0.1 * jv[1:]]), axis=0)
    ref = HermiteReference.from_samples(t, pos, jv)
    rates = sample_rates(jv)
    assert np.array_equal(rates[0], np.zeros(n)) and np.array_equal(rates[-1], np.zeros(n))
    np.testing.assert_array_equal(rates[2], jv[3])
    for i in range(N - 1):
        p, r, _ = ref(t[i] + 1e-12)
        np.testing.assert_allclose(p, pos[i], atol=1e-9)
        np.testing.assert_allclose(r, rates[i], atol=1e-9)
        # C^1 across the sample: left and right rates agree
        if i > 0:
            _, r_left, _ = ref(t[i] - 1e-9)
            np.testing.assert_allclose(r_left, r, atol=1e-6)
    # rate and acceleration are the derivatives of position (finite differences)
    for tt in (0.05, 0.23, 0.37):
        e = 1e-6
        p_plus, v_plus, _ = ref(tt + e)
        p_minus, v_minus, _ = ref(tt - e)
        _, v0, a0 = ref(tt)
        np.testing.assert_allclose((p_plus - p_minus) / (2 * e), v0, atol=1e-6)
        np.testing.assert_allclose((v_plus - v_minus) / (2 * e), a0, atol=1e-4)


def _track(robot, mjr, h, traj, T, feedforward=True):
    """Fly joint trajectory ``traj(t) -> (theta, theta_dot, theta_ddot)`` with feed-forward only
    (no PD); return the largest joint error [rad]."""
    ID = FreeFloatingInverseDynamics(robot)
    data = mujoco.MjData(mjr.model)
    th, thd, _ = traj(0.0)
    q = robot.configuration(th)
    v = robot.evaluate(q).velocity(thd)
    data.qpos[:], data.qvel[:] = to_mujoco_state(q, v)
    err = 0.0
    for k in range(int(round(T / h))):
        _, _, acc = traj(k * h)
        tau = ID.torque(q, v, acc) if feedforward else np.zeros(robot.n_joints)
        data.qfrc_applied[:] = 0.0
        data.qfrc_applied[mjr.dof_joint] = tau
        mujoco.mj_step(mjr.model, data)
        q, v = from_mujoco_state(data.qpos, data.qvel)
        err = max(err, float(np.abs(q[7:] - traj((k + 1) * h)[0]).max()))
    return err


def test_feedforward_inverse_dynamics_tracks_a_known_trajectory(physical_robot):
    robot = physical_robot
    th0 = robot.home()[7:]
    w = 2.0 + 0.1 * np.arange(robot.n_joints)

    def traj(t):
        return th0 + 0.2 * np.sin(w * t), 0.2 * w * np.cos(w * t), -0.2 * w**2 * np.sin(w * t)

    errs = []
    for h in (2e-3, 1e-3):
        errs.append(_track(robot, build_mujoco(robot, h), h, traj, 0.5))
    without = _track(robot, build_mujoco(robot, 1e-3), 1e-3, traj, 0.5, feedforward=False)
    assert errs[1] < 2e-3 and without > 20 * errs[1]
    # torques held over each step: first order in the step
    assert 1.6 < errs[0] / errs[1] < 2.5


# -- a short flight ---------------------------------------------------------------------------
def test_short_mujoco_flight_follows_the_plan(short_plan, tmp_path):
    _, plan = short_plan
    res = execute_plan(plan, ExecutionOptions(engine="mujoco", hold=0.5))
    s = res.summary()
    if IN_CI:
        assert s["renderer"] == "mujoco", s["renderer_note"]
    assert s["attitude_drift_max_rad"] < 1e-5
    assert s["momentum_max"] < 1e-8
    # the flown reference is the plan's own motion, whose joint rates step at the samples (the
    # next extension holds another feature rate: 6.7e-3 rad/s here); the PD (w = 20 rad/s)
    # lags each step and the held torques add a first-order error: measured 3.8e-4 rad (the
    # C^1 curve flown before, not the plan's motion, stayed below 1e-4 rad)
    step = np.abs(plan["joint_velocities"][2:] - plan.joint_velocities_end()[1:-1]).max()
    assert step > 0 and s["tracking_error_max_rad"] < 1e-3
    # features measured from the images follow the plan's: within a pixel along the way (the
    # planned features are interpolated linearly between samples), to a few hundredths of a
    # pixel once at rest on the last sample (scaled units: the area by 2 sqrt(a_d)). This
    # truncated plan ends moving (its last rates are not zero): the robot overshoots the held
    # end and the PD brings it back (measured: 0.63 px at +0.06 s, 0.04 px at +0.26 s, 0.005 px
    # from +0.36 s); "at rest" is from +0.3 s
    dev = np.abs(res.measured_features - res.planned_features) * feature_scale(
        res.desired_features, 2
    )
    assert dev.max() < 1.0
    at_rest = res.camera_time > plan["time"][-1] + 0.3
    assert at_rest.sum() >= 2 and dev[at_rest].max() < 0.05
    out = write_execution(tmp_path / "exec.npz", res, plan)
    with np.load(out, allow_pickle=False) as z:
        meta = json.loads(str(z["meta"]))
        assert meta["format"] == "reactionless-execution" and meta["version"] == 1
        assert z["joint_torques"].shape == (len(res.time), 14)
        assert z["final_image_0"].dtype == np.uint8
    assert meta["summary"]["engine"] == "mujoco"


def test_kinematic_engine_tracks_perfectly_and_conserves_momentum(short_plan):
    _, plan = short_plan
    res = execute_plan(plan, ExecutionOptions(engine="kinematic", hold=0.0, renderer="opencv"))
    s = res.summary()
    assert s["renderer"] == "opencv"
    assert s["tracking_error_max_rad"] < 1e-14  # rounding only
    assert s["momentum_max"] < 1e-9
    # the flown reference is the plan's own cubic Hermite: the base turns as verify's
    # re-simulation of the file says (the C^1 curve of the held-rate plans turns it ~1e-7 rad)
    assert plan.interpolation == "cubic_hermite"
    a = plan.arrays
    ex = simulate_execution(
        plan.robot(),
        plan.configurations()[0],
        a["joint_velocities"],
        float(plan.meta["dt"]),
        8,
        a["joint_positions"],
        plan.joint_velocities_end(),
    )
    assert s["attitude_drift_max_rad"] < 1e-9
    assert abs(s["attitude_drift_max_rad"] - ex.max_attitude_drift) < 1e-11


def test_flight_reports_links_hiding_a_target_corner(short_plan):
    _, plan = short_plan
    opts = ExecutionOptions(engine="kinematic", hold=0.0, renderer="opencv", camera_rate=5.0)
    s = execute_plan(plan, opts).summary()
    assert s["occluded_samples"] == 0
    assert s["occlusion"] == {
        n: {"occluded_samples": 0, "first_time_s": None} for n in ("cam1", "cam2")
    }
    # camera 1's plate moved behind the base (the 0.5 m box at the origin): hidden at once
    robot = plan.robot()
    c = robot.camera_poses(plan.configurations()[0])[0].translation
    meta = json.loads(json.dumps(plan.meta))
    u = c / np.linalg.norm(c)
    side = np.cross(u, [0.0, 0.0, 1.0]) * 0.05
    meta["cameras"][0]["target"] = [
        (-c + side).tolist(),
        (-c + [0, 0, 0.05]).tolist(),
        (-c - side).tolist(),
        (-c - [0, 0, 0.05]).tolist(),
    ]
    hidden = execute_plan(PlanFile(plan.path, plan.arrays, meta), opts).summary()
    assert hidden["occlusion"]["cam1"]["occluded_samples"] > 0
    assert hidden["occlusion"]["cam1"]["first_time_s"] == 0.0
    assert hidden["occlusion"]["cam2"]["occluded_samples"] == 0
    assert hidden["status"] == "failure"
    assert any("hides a target corner from cam1" in r for r in hidden["reasons"])


def test_closed_loop_corrects_a_joint_offset(short_plan):
    _, plan = short_plan
    arrays = dict(plan.arrays)
    jp = arrays["joint_positions"].copy()
    jp[:, 1] += 2e-3  # the reference is off by 2 mrad: the cameras see it
    arrays["joint_positions"] = jp
    bad = PlanFile(plan.path, arrays, plan.meta)
    opts = dict(engine="kinematic", hold=3.0, renderer="opencv", camera_rate=10.0, rate=250.0)
    open_loop = execute_plan(bad, ExecutionOptions(**opts))
    closed = execute_plan(
        bad, ExecutionOptions(**opts, closed_loop=True, gain=2.0, error_filter=0.1)
    )
    e_open = np.abs(open_loop.measured_features[-1] - open_loop.planned_features[-1]).max()
    e_closed = np.abs(closed.measured_features[-1] - closed.planned_features[-1]).max()
    assert e_open > 1.0 and e_closed < 0.1 * e_open
    assert closed.summary()["attitude_drift_max_rad"] < 1e-5  # corrections are reactionless


def test_closed_loop_low_passes_the_image_error(short_plan):
    """Noisy images: without the filter each image steps the law's joint rates; with it the
    rates change by a fraction h / error_filter of that per control step."""
    _, plan = short_plan
    # an image every 9 control steps, a plan sample every 25 (where the plan's rate steps)
    opts = dict(engine="kinematic", hold=0.5, renderer="opencv", camera_rate=250 / 9, rate=250.0)
    steps = {}
    for tau in (0.0, 1.0):
        r = execute_plan(
            plan, ExecutionOptions(**opts, closed_loop=True, noise=0.5, error_filter=tau, seed=3)
        )
        # second differences: a step in the rate shows, the smooth motion does not
        kinks = np.abs(np.diff(r.joint_velocities, 2, axis=0)).max(axis=1)
        k = np.arange(9, len(kinks), 9)
        steps[tau] = kinks[k[(k % 25 > 1) & (k % 25 < 24)] - 1].max()  # at each new image
    assert steps[1.0] < 0.05 * steps[0.0], steps


def test_cli_refuses_a_table1_plan_in_one_line_naming_physical(short_plan, tmp_path):
    path, _ = short_plan
    with np.load(path, allow_pickle=False) as z:
        arrays = {k: z[k] for k in z.files}
    meta = json.loads(str(arrays["meta"]))
    meta["urdf"] = builtin_urdf("table1")
    arrays["meta"] = np.array(json.dumps(meta))
    bad = tmp_path / "table1.npz"
    np.savez(bad, **arrays)
    r = run_cli("execute", str(bad), "--out", str(tmp_path / "e.npz"))
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "physical" in lines[0] and "Traceback" not in r.stderr
