"""Any free-floating robot (issue 12): the robot builder with third-party arms (Panda, UR5 from
example-robot-data), one and three arms, continuous and prismatic joints, the relative mu bound,
the feature count over N cameras."""

from __future__ import annotations

import json
import re
import tomllib
from importlib import metadata, resources
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from conftest import run_cli
from reactionless.errors import ModelError, ScenarioError
from reactionless.planfile import PlanFile
from reactionless.planner import ImageSpaceRRT
from reactionless.robot import FreeFloatingRobot
from reactionless.robot.builder import build_robot, load_robot_spec
from reactionless.scenario import load_scenario, scenario_from_dict
from reactionless.verify import verify_plan

try:
    metadata.distribution("example-robot-data")
    HAVE_ERD = True
except metadata.PackageNotFoundError:
    HAVE_ERD = False
needs_erd = pytest.mark.skipif(not HAVE_ERD, reason="needs reactionless[robots]")

SCENARIOS = Path(str(resources.files("reactionless") / "scenarios"))
UR5 = "package://example-robot-data/robots/ur_description/urdf/ur5_robot.urdf"
PANDA_SPEC = SCENARIOS / "robots" / "panda-pair.toml"


def spec_data(name: str) -> dict:
    return tomllib.loads((SCENARIOS / "robots" / f"{name}.toml").read_text())


# -- the builder ----------------------------------------------------------------------------------
@needs_erd
def test_built_panda_pair_has_the_masses_it_was_given_in_pinocchio_and_mujoco():
    mujoco = pytest.importorskip("mujoco")
    from reactionless.execution.mjmodel import build_mujoco

    built = load_robot_spec(PANDA_SPEC)
    robot = FreeFloatingRobot(built.urdf, built.camera_frames)
    # one Panda on a 1 kg bus: the arm's own links (the hand and fingers ride along, fixed)
    one_arm = {
        "base": {"mass": 1.0, "size": [0.1, 0.1, 0.1]},
        "arms": spec_data("panda-pair")["arms"][:1],
    }
    one = build_robot(one_arm, PANDA_SPEC.parent)
    arm_mass = FreeFloatingRobot(one.urdf, one.camera_frames).total_mass - 1.0
    # every <mass> of the Panda's own URDF (links, hand, fingers), summed from the file
    import xml.etree.ElementTree as ET

    from reactionless.robot.arm_import import package_dirs, resolve_url

    panda = resolve_url(
        spec_data("panda-pair")["arms"][0]["urdf"], PANDA_SPEC.parent, package_dirs()
    )
    masses = [float(m.get("value")) for m in ET.parse(panda).getroot().iter("mass")]
    assert arm_mass == pytest.approx(sum(masses), rel=1e-12) and arm_mass > 17.0
    assert robot.total_mass == pytest.approx(500.0 + 2 * arm_mass, rel=1e-12)
    # the root body: the bus and the two arm roots (link0) fixed to it
    link0 = masses[0]
    assert robot.model.inertias[1].mass == pytest.approx(500.0 + 2 * link0, rel=1e-12)
    I_bus = 500.0 / 12.0 * (1.2**2 + 1.2**2)  # the solid 1.2 m cube
    np.testing.assert_allclose(built.base_inertia, np.eye(3) * I_bus, rtol=1e-12)
    bus = next(e for e in ET.fromstring(built.urdf).iter("link") if e.get("name") == "base")
    assert float(bus.find("inertial/mass").get("value")) == 500.0
    written = bus.find("inertial/inertia")
    assert [float(written.get(k)) for k in ("ixx", "iyy", "izz")] == pytest.approx([I_bus] * 3)
    assert robot.n_joints == 14 and len(robot.arm_joints) == 2
    # rate limits come from the Panda URDF
    np.testing.assert_allclose(robot.velocity_limit[:7], [2.175] * 4 + [2.61] * 3)
    # MuJoCo, through the project's MjSpec path: the same total mass and bus inertia
    mj = build_mujoco(robot, 0.001)
    assert float(np.sum(mj.model.body_mass)) == pytest.approx(robot.total_mass, rel=1e-12)
    assert mj.model.body_mass[1] == pytest.approx(500.0 + 2 * link0, rel=1e-12)
    # and MuJoCo's own URDF reader loads it, every mesh path resolved (it fuses fixed links,
    # the root into the static world: its masses are not the free-floating robot's)
    m = mujoco.MjModel.from_xml_string(built.urdf)
    assert m.nmesh > 0 and m.njnt == 14
    assert m.body("left_panda_link1").mass[0] == pytest.approx(4.970684)


@needs_erd
def test_builder_fixes_the_panda_fingers_and_replaces_dae_meshes():
    built = load_robot_spec(PANDA_SPEC)
    fixed = [n for n in built.notes if "fixed joint" in n]
    assert len(fixed) == 4 and all("finger" in n for n in fixed)  # 2 fingers x 2 arms
    assert ".dae" not in built.urdf and "package://" not in built.urdf
    robot = FreeFloatingRobot(built.urdf, built.camera_frames)
    assert all("finger" not in j for j in robot.joint_names)
    for mesh in {line.split('"')[1] for line in built.urdf.splitlines() if "filename=" in line}:
        assert Path(mesh).is_absolute() and Path(mesh).is_file()
        assert mesh.endswith(".stl")
    # Pinocchio loads the collision geometry of the built URDF (coal, meshes found)
    geom = pin.buildGeomFromUrdfString(robot.model, built.urdf, pin.GeometryType.COLLISION)
    assert geom.ngeoms > 20
    names = {g.name.rsplit("_", 1)[0] for g in geom.geometryObjects}
    assert "base" in names and "left_camera" in names  # the bus and camera boxes


def test_builder_reports_bad_specs_in_one_line(tmp_path):
    arm = tmp_path / "arm.urdf"
    arm.write_text(CHAIN.format(n=1, kind="revolute", limit=LIMIT))
    good = {
        "base": {"mass": 10.0, "size": [0.5, 0.5, 0.5]},
        "arms": [{"urdf": "arm.urdf", "end_effector": "l1", "camera": {"name": "c"}}],
    }
    assert build_robot(good, tmp_path).camera_frames == ("c",)
    cases = [
        ({"base": {"mass": 0.0, "size": [0.5, 0.5, 0.5]}}, "base.mass: expected a number > 0"),
        ({"arms": [{**good["arms"][0], "urdf": "no.urdf"}]}, "arms[0].urdf: cannot read"),
        ({"arms": [{**good["arms"][0], "end_effector": "hand"}]}, "no link 'hand'"),
        ({"base": {"mass": 1.0, "size": [1, 1, 1], "inertia": [1.0, 1.0, 5.0]}}, "I1 + I2 >= I3"),
        ({"arms": [good["arms"][0], good["arms"][0]]}, "arms[1].camera.name: 'c' is already"),
        ({"arms": [{**good["arms"][0], "prefix": "x_"}] * 2}, "arms[1].prefix: link 'x_l0'"),
    ]
    for change, msg in cases:
        with pytest.raises(ModelError, match=re.escape(msg)) as e:
            build_robot({**good, **change}, tmp_path, "spec.toml")
        assert "\n" not in str(e.value)


def test_missing_example_robot_data_names_the_extra(tmp_path):
    from reactionless.robot.arm_import import resolve_url

    with pytest.raises(ModelError, match=re.escape("pip install 'reactionless[robots]'")) as e:
        resolve_url(UR5, tmp_path, packages={})  # as without example-robot-data installed
    assert "package 'example-robot-data'" in str(e.value) and "\n" not in str(e.value)


# -- generated chains: continuous and prismatic joints, three arms --------------------------------
LIMIT = '<limit lower="-2.5" upper="2.5" effort="10" velocity="2"/>'
CHAIN = """<robot name="chain"><link name="l0"><inertial><mass value="1"/>
<inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
<link name="l1"><inertial><origin xyz="0.1 0 0"/><mass value="1"/>
<inertia ixx="0.01" iyy="0.02" izz="0.02" ixy="0" ixz="0" iyz="0"/></inertial></link>
<joint name="j1" type="{kind}"><parent link="l0"/><child link="l1"/><axis xyz="0 0 1"/>
{limit}</joint></robot>"""


def _arm_urdf(tmp_path: Path) -> Path:
    """A 4-joint arm (yaw, pitch, pitch, a continuous roll of the camera) as a URDF file."""
    links, joints = [], []
    axes = ["0 0 1", "0 1 0", "0 1 0", "1 0 0"]
    for i in range(5):
        com = "0.1 0.1 0" if i == 4 else "0.15 0 0"  # the rolling link's mass off its axis
        links.append(
            f'<link name="l{i}"><inertial><origin xyz="{com}"/><mass value="4"/>'
            '<inertia ixx="0.02" iyy="0.06" izz="0.06" ixy="0" ixz="0" iyz="0"/></inertial>'
            "</link>"
        )
    for i in range(4):
        kind = "continuous" if i == 3 else "revolute"
        lim = '<limit effort="10" velocity="2"/>' if i == 3 else LIMIT
        off = "0 0 0.1" if i == 0 else "0.3 0 0"
        joints.append(
            f'<joint name="j{i + 1}" type="{kind}"><parent link="l{i}"/><child link="l{i + 1}"/>'
            f'<origin xyz="{off}"/><axis xyz="{axes[i]}"/>{lim}</joint>'
        )
    p = tmp_path / "arm4.urdf"
    p.write_text('<robot name="arm4">' + "".join(links + joints) + "</robot>")
    return p


def test_continuous_joint_is_the_cos_sin_joint_with_unwrapped_angles():
    urdf = CHAIN.format(n=1, kind="continuous", limit='<limit effort="1" velocity="3"/>')
    robot = FreeFloatingRobot(urdf, ["l1"])
    assert robot.continuous_joints == ("j1",) and robot.nq == robot.nv + 1
    assert robot.lower[0] == -np.inf and robot.upper[0] == np.inf
    assert robot.velocity_limit[0] == 3.0
    native = pin.buildModelFromXML(urdf, pin.JointModelFreeFlyer())  # (cos, sin): nq = 9
    assert native.nq == 9 and native.nv == 7
    data = native.createData()
    for theta in (0.3, np.pi - 1e-3, np.pi + 0.2, 3 * np.pi + 0.2, -7.0):
        q = robot.configuration([theta], [0.1, -0.2, 0.3], [0.1, 0.2, 0.3, 0.9])
        qn = np.concatenate([q[:7], [np.cos(theta), np.sin(theta)]])
        pin.framesForwardKinematics(native, data, qn)
        ref = data.oMf[native.getFrameId("l1")]
        got = robot.frame_placement(q, "l1")
        np.testing.assert_allclose(got.homogeneous, ref.homogeneous, atol=1e-12)
        np.testing.assert_allclose(
            robot.evaluate(q).mass_matrix, pin.crba(native, data, qn), atol=1e-12
        )
    # integrating past +pi keeps counting: the angle is not wrapped
    q = robot.configuration([np.pi - 0.05])
    v = np.zeros(robot.nv)
    v[6] = 1.0
    assert robot.integrate(q, v, 0.2)[7] == pytest.approx(np.pi + 0.15)


def test_prismatic_jacobian_matches_finite_differences():
    urdf = CHAIN.format(
        n=1, kind="prismatic", limit='<limit lower="-0.5" upper="0.5" effort="1" velocity="0.2"/>'
    )
    urdf = urdf.replace('axis xyz="0 0 1"', 'axis xyz="0.6 0 0.8"')
    robot = FreeFloatingRobot(urdf, ["l1"])
    q = robot.configuration([0.12], [0.3, 0.1, -0.2], [0.2, -0.1, 0.3, 0.9])
    st = robot.evaluate(q)
    J = st.camera_jacobians[0]
    h = 1e-6
    for k in range(robot.nv):
        dv = np.zeros(robot.nv)
        dv[k] = h
        Mp, Mm = (
            robot.frame_placement(robot.integrate(q, dv, 1.0), "l1"),
            robot.frame_placement(robot.integrate(q, -dv, 1.0), "l1"),
        )
        fd = pin.log6(Mm.actInv(Mp)).vector / (2 * h)  # LOCAL twist per unit v_k
        np.testing.assert_allclose(J[:, k], fd, atol=1e-8)
    assert J[:3, 6] == pytest.approx(np.array([0.6, 0.0, 0.8]), abs=1e-12)  # [m/s] per [m/s]
    # the generalized Jacobian: camera twist per joint rate along the zero-momentum motion
    v = st.velocity(np.array([0.1]))
    np.testing.assert_allclose(robot.centroidal_momentum(q, v), 0.0, atol=1e-14)
    np.testing.assert_allclose(
        st.generalized_jacobians[0] @ [0.1], robot.frame_velocity(q, v, "l1"), atol=1e-14
    )


def _three_arm_scenario(tmp_path: Path, roll0: float, roll_d: float) -> dict:
    """Three copies of the 4-joint arm (last joint continuous, rolling the camera about its
    optical axis) on a 50 kg bus, one camera each, 3 features each (9 = 12 joints - 3)."""
    arm = _arm_urdf(tmp_path)
    R = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])  # z_c along the link
    rpy = pin.rpy.matrixToRpy(R).tolist()
    arms = [
        {
            "urdf": arm.name,
            "end_effector": "l4",
            "xyz": [0.3, y, 0.0],
            "rpy": [k * np.pi / 2, 0.0, 0.0],  # each arm's yaw axis different
            "prefix": f"a{k}_",
            "camera": {"name": f"cam{k}", "xyz": [0.1, 0.0, 0.0], "rpy": rpy},
        }
        for k, y in enumerate((-0.3, 0.0, 0.3))
    ]
    built = build_robot({"base": {"mass": 50.0, "size": [0.6, 0.6, 0.6]}, "arms": arms}, tmp_path)
    (tmp_path / "three.urdf").write_text(built.urdf)
    robot = FreeFloatingRobot(built.urdf, built.camera_frames)
    start = np.array([0.2, 0.3, -0.5, 0.0, -0.1, 0.4, -0.6, 0.5, 0.1, 0.5, -0.4, -0.5])
    start[3] = roll0
    goal = start + np.array(
        [0.03, -0.02, 0.03, 0.0, -0.02, 0.02, -0.03, 0.0, 0.02, 0.03, -0.02, 0.0]
    )
    goal[3] = roll_d
    cams = []
    for k, pose in enumerate(robot.camera_poses(robot.configuration(start))):
        x, y, z = pose.rotation.T
        centre = pose.translation + 1.5 * z + 0.25 * x  # off the axis: a roll moves it
        cams.append(
            {
                "name": f"c{k}",
                "frame": f"cam{k}",
                "target": {
                    "center": centre.tolist(),
                    "normal": (-z).tolist(),
                    "width": 0.3,
                    "height": 0.2,
                    "up": (-y).tolist(),
                },
            }
        )
    return {
        "name": "three-arms",
        "robot": {"urdf": "three.urdf"},
        "features": {"count": 9},
        "cameras": cams,
        "initial": {"joint_positions": start.tolist()},
        "desired": {"joint_positions": goal.tolist()},
        "planner": {"max_iterations": 3000, "time_limit": 600.0},
    }


def _plan_and_verify(sc, seed: int = 0):
    res = ImageSpaceRRT(sc.system(), sc.options).plan(sc.q_init, sc.desired_features, seed=seed)
    assert res.outcome.status == "success", res.outcome
    verdict = verify_plan(PlanFile.from_result(res, sc.robot, sc.mounts, sc.options, sc.data))
    assert verdict.passed, [c for c in verdict.checks if not c.passed]
    return res


def _three_ur5(tmp_path: Path, roll0: float, roll_d: float) -> dict:
    """Three UR5s (one SPEC, three copies of one arm URDF) on a 300 kg bus, one camera each;
    arm 1's wrist 3 (the roll of its camera about the optical axis) made continuous, its camera
    with the orientation feature (4 + 3 + 3 = 10 features of the 15 the 18 joints allow)."""
    arms = [
        {
            "urdf": UR5,
            "end_effector": "tool0",
            "xyz": xyz,
            "rpy": [0.0, 0.0, yaw],
            "prefix": f"a{k + 1}_",
            "camera": {"name": f"cam{k + 1}", "xyz": [0.0, 0.0, 0.03]},
        }
        for k, (xyz, yaw) in enumerate(
            [([0.2, 0.0, 0.5], 0.0), ([0.0, 0.2, 0.5], np.pi / 2), ([0.0, -0.2, 0.5], -np.pi / 2)]
        )
    ]
    spec = {"name": "three-ur5", "base": {"mass": 300.0, "size": [1.0, 1.0, 1.0]}, "arms": arms}
    built = build_robot(spec, tmp_path)
    text = built.urdf.replace(
        '<joint name="a1_wrist_3_joint" type="revolute">',
        '<joint name="a1_wrist_3_joint" type="continuous">',
    )
    assert text != built.urdf
    (tmp_path / "three.urdf").write_text(text)
    robot = FreeFloatingRobot(text, built.camera_frames)
    arm = [0.0, -1.2, 1.6, -0.4, np.pi / 2, np.pi]
    start = np.array(arm * 3)
    start[5] = roll0
    goal = start + np.array([0.03, -0.02, 0.02, 0.02, -0.02, 0.0] * 3)
    goal[5] = roll_d
    cams = []
    for k, pose in enumerate(robot.camera_poses(robot.configuration(start))):
        x, y, z = pose.rotation.T
        cams.append(
            {
                "name": f"c{k + 1}",
                "frame": f"cam{k + 1}",
                "target": {
                    "center": (pose.translation + 1.5 * z).tolist(),
                    "normal": (-z).tolist(),
                    "width": 0.5,
                    "height": 0.3,
                    "up": (-y).tolist(),
                },
            }
        )
    cams[0]["features"] = ["centroid", "area", "orientation"]
    return {
        "name": "three-ur5",
        "robot": {"urdf": "three.urdf"},
        "cameras": cams,
        "initial": {"joint_positions": start.tolist()},
        "desired": {"joint_positions": goal.tolist()},
        "planner": {"max_iterations": 3000, "time_limit": 900.0},
    }


@needs_erd
def test_three_arm_plan_turns_a_continuous_joint_through_pi_and_verifies(tmp_path):
    data = _three_ur5(tmp_path, np.pi - 0.1, np.pi + 0.1)
    sc = scenario_from_dict(data, "three.toml", tmp_path)
    assert len(sc.mounts) == 3 and sc.n_features == 10 and sc.robot.n_joints == 18
    assert sc.robot.continuous_joints == ("a1_wrist_3_joint",)
    res = _plan_and_verify(sc)
    roll = res.trajectory.q[:, 7 + 5]
    assert roll[0] < np.pi < roll[-1]  # the unwrapped angle passes +pi
    assert roll[-1] == pytest.approx(np.pi + 0.1, abs=0.02)


# -- the shipped scenarios, from the command line --------------------------------------------------
@needs_erd
@pytest.mark.parametrize(("name", "arms"), [("ur5-single", 1), ("panda-pair", 2)])
def test_shipped_robot_scenario_plans_and_verifies_from_the_cli(tmp_path, name, arms):
    r = run_cli(
        "plan", "--scenario", name, "--out", "plan.npz", "--json", cwd=tmp_path, timeout=900
    )
    assert r.returncode == 0, r.stderr
    summary = json.loads(r.stdout)
    assert summary["status"] == "success" and len(summary["final_feature_error_px"]) == arms
    v = run_cli("verify", "plan.npz", cwd=tmp_path, timeout=900)
    assert v.returncode == 0 and "all checks hold" in v.stdout, v.stdout + v.stderr
    sc = load_scenario(name)
    assert len(sc.mounts) == arms and len(sc.robot.arm_joints) == arms


def test_robot_build_command_writes_a_urdf_that_loads(tmp_path):
    (tmp_path / "arm.urdf").write_text(_arm_urdf(tmp_path).read_text())
    (tmp_path / "spec.toml").write_text(
        '[base]\nmass = 20.0\nsize = [0.4, 0.4, 0.4]\n[[arms]]\nurdf = "arm4.urdf"\n'
        'end_effector = "l4"\nxyz = [0.2, 0.0, 0.1]\nrpy = [0.3, 0.0, 0.5]\n'
        'camera = { name = "eye", xyz = [0.1, 0.02, 0.0], rpy = [0.0, 1.5, 0.2] }\n'
    )
    r = run_cli("robot", "build", "spec.toml", "--out", "robot.urdf", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert "wrote robot.urdf" in r.stdout
    robot = FreeFloatingRobot.from_urdf(tmp_path / "robot.urdf", ["eye"])
    assert robot.n_joints == 4 and robot.continuous_joints == ("arm1_j4",)
    assert robot.total_mass == pytest.approx(20.0 + 5 * 4.0)
    # the arm's root sits at its mount pose on the bus, the camera at its offset on the tip
    q = robot.configuration([0.3, -0.4, 0.5, 2.0], [0.1, 0.2, 0.3], [0.1, -0.2, 0.3, 0.9])
    base, root = robot.frame_placement(q, "base"), robot.frame_placement(q, "arm1_l0")
    mount = pin.SE3(pin.rpy.rpyToMatrix(0.3, 0.0, 0.5), np.array([0.2, 0.0, 0.1]))
    np.testing.assert_allclose((base.actInv(root)).homogeneous, mount.homogeneous, atol=1e-12)
    tip, eye = robot.frame_placement(q, "arm1_l4"), robot.frame_placement(q, "eye")
    offset = pin.SE3(pin.rpy.rpyToMatrix(0.0, 1.5, 0.2), np.array([0.1, 0.02, 0.0]))
    np.testing.assert_allclose((tip.actInv(eye)).homogeneous, offset.homogeneous, atol=1e-12)


# -- the feature count over N cameras, the singularity bound for any robot -------------------------
@needs_erd
def test_feature_count_is_three_or_five_per_camera():
    assert load_scenario("ur5-single").n_features == 3
    # one camera: 5 would add a corner, but 6 joints leave 3 dimensions for the image
    with pytest.raises(ScenarioError, match=r"--features: 5 features in all .* exceed the 3 "):
        load_scenario("ur5-single", features=5)
    with pytest.raises(ScenarioError, match=r"--features: expected 3 or 5 .*1 camera\(s\)"):
        load_scenario("ur5-single", features=6)
    ten = load_scenario("panda-pair", features=10)
    assert ten.n_features == 10 and [sp.corner for sp in ten.specs] == [0, 0]


@needs_erd
def test_relative_mu_bound_is_a_fraction_of_mu_at_the_start():
    sc = load_scenario("ur5-single")  # mu_min_relative = 0.25
    mu0 = sc.system().evaluate(sc.q_init).mu
    assert sc.options.mu_min == pytest.approx(0.25 * mu0, rel=1e-12)
    assert mu0 < 1.0  # the UR5's mu is 1e7 below Table II's bound: 1e5 would refuse the start
    # --preset keeps the bound the scenario resolved
    assert sc.options_with_preset("paper").mu_min == sc.options.mu_min
    data = tomllib.loads((SCENARIOS / "ur5-single.toml").read_text())
    # without a bound a non-built-in robot gets DEFAULT_MU_MIN_RELATIVE of mu at the start
    from reactionless.scenario.build import DEFAULT_MU_MIN_RELATIVE

    del data["planner"]["mu_min_relative"]
    sc2 = scenario_from_dict(data, "ur5.toml", SCENARIOS)
    assert sc2.options.mu_min == pytest.approx(DEFAULT_MU_MIN_RELATIVE * mu0, rel=1e-12)
    # an absolute bound stays absolute, and is checked at the start with mu printed
    data["planner"]["mu_min"] = 1e5
    with pytest.raises(ScenarioError, match=r"mu = 0\.03552 below planner\.mu_min = 1e\+05"):
        scenario_from_dict(data, "ur5.toml", SCENARIOS)


def test_table2_scenarios_keep_mu_min_1e5():
    for name in ("symmetric", "moderately-unsymmetric", "extremely-unsymmetric"):
        sc = load_scenario(name)
        assert sc.data["planner"]["mu_min"] == 1e5 and sc.options.mu_min == 1e5
    data = tomllib.loads((SCENARIOS / "symmetric.toml").read_text())
    del data["planner"]["mu_min"]  # a built-in robot without a bound keeps Table II's 1e5
    assert scenario_from_dict(data).options.mu_min == 1e5


@needs_erd
def test_pictures_draw_the_bus_the_urdf_gives():
    from reactionless.figures_3d import base_box

    sides, centre = base_box(load_scenario("panda-pair").robot)
    assert sides.tolist() == [1.2, 1.2, 1.2] and centre.tolist() == [0.0, 0.0, 0.0]
    assert base_box(FreeFloatingRobot.builtin())[0].tolist() == [0.5, 0.5, 0.5]
