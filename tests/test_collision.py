"""Collision geometry and clearance (robot/collision.py, the planner's ``collision`` constraint,
verify's ``clearance`` checks): coal's distances against hand computations, the pairs checked,
the constraint on a constructed case and a clear one, and the continuous-motion bound."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pinocchio as pin
import pytest
from scipy.optimize import minimize_scalar

from reactionless.planfile import PlanFile
from reactionless.planner import PlannerOptions
from reactionless.planner.constraints import Constraints, collision_model
from reactionless.robot import DUAL_ARM_HOME_ARM, FreeFloatingRobot
from reactionless.robot.collision import CollisionModel, plate_box, speed_coefficients
from reactionless.scenario import load_scenario
from reactionless.verify_clearance import clearance_checks, motion_clearance

RADIUS = 0.04  # built-in link capsules [m]
HALF_BASE = 0.25  # built-in base box half side [m]


@pytest.fixture(scope="module")
def sym():
    return load_scenario("symmetric")


@pytest.fixture(scope="module")
def cm(robot: FreeFloatingRobot) -> CollisionModel:
    return CollisionModel(robot)


# -- hand computations ---------------------------------------------------------------------------
def _segment(robot: FreeFloatingRobot, q: np.ndarray, link: str) -> tuple[np.ndarray, np.ndarray]:
    """World end points of a built-in link's capsule axis: its frame's origin to 1 m along z."""
    M = robot.frame_placement(q, link)
    return M.translation, M.translation + M.rotation[:, 2]


def _point_segment(p, a, b) -> float:
    t = np.clip((p - a) @ (b - a) / ((b - a) @ (b - a)), 0.0, 1.0)
    return float(np.linalg.norm(a + t * (b - a) - p))


def _segment_segment(a0, a1, b0, b1) -> float:
    """Distance between two segments: the distance from a point moving along one segment to the
    other segment is convex in the parameter, so a bounded scalar minimisation is exact."""
    f = lambda t: _point_segment(a0 + t * (a1 - a0), b0, b1)  # noqa: E731
    r = minimize_scalar(f, bounds=(0.0, 1.0), method="bounded", options={"xatol": 1e-12})
    return min(float(r.fun), f(0.0), f(1.0))


def _segment_box(a0, a1, M: pin.SE3, half: np.ndarray) -> float:
    """Distance from a segment to a box (pose ``M``, half extents): convex in the parameter."""

    def f(t: float) -> float:
        p = M.rotation.T @ (a0 + t * (a1 - a0) - M.translation)
        return float(np.linalg.norm(np.maximum(np.abs(p) - half, 0.0)))

    r = minimize_scalar(f, bounds=(0.0, 1.0), method="bounded", options={"xatol": 1e-12})
    return min(float(r.fun), f(0.0), f(1.0))


def _pair_index(cm: CollisionModel, a: str, b: str) -> int:
    names = cm.names
    for k, (i, j) in enumerate(cm.pairs):
        if {names[i], names[j]} == {a, b}:
            return k
    raise KeyError((a, b))


# -- distances -----------------------------------------------------------------------------------
def test_link_capsules_meet_at_known_distance_at_home(robot, cm):
    """Both first links point away from the base along -y/+y from its faces at y = +-0.25: the
    capsules' caps face each other across 0.5 - 2 * 0.04 = 0.42 m (cylinders would give 0.5)."""
    d = cm.distances(robot.home())
    assert d[_pair_index(cm, "arm1_link1_0", "arm2_link1_0")] == pytest.approx(0.42, abs=1e-9)


def test_capsule_distances_match_the_hand_computation(robot, cm):
    """Every capsule-capsule and capsule-base pair of random configurations and of one where
    arm 1 folds over itself: coal's distance equals the segment distance minus the radii
    (negative when two capsules intersect: the penetration depth)."""
    rng = np.random.default_rng(7)
    home = np.tile(DUAL_ARM_HOME_ARM, 2)
    base_half = np.full(3, HALF_BASE)
    checked, negative = 0, 0
    configurations = [_folded(robot)]
    configurations += [robot.configuration(home + rng.uniform(-1.2, 1.2, 14)) for _ in range(5)]
    for q in configurations:
        d = cm.distances(q)
        for k, (i, j) in enumerate(cm.pairs):
            a, b = cm.names[i][:-2], cm.names[j][:-2]
            if "camera" in a + b:
                continue
            if a == "base" or b == "base":
                link = b if a == "base" else a
                M0 = robot.frame_placement(q, "base")
                hand = _segment_box(*_segment(robot, q, link), M0, base_half)
                if hand < 1e-9:  # the axis enters the box: no closed form here
                    continue
                hand -= RADIUS
            else:
                hand = _segment_segment(*_segment(robot, q, a), *_segment(robot, q, b))
                hand -= 2 * RADIUS
            assert d[k] == pytest.approx(hand, abs=1e-6), (a, b)
            checked += 1
            negative += hand < 0
    assert checked > 500 and negative > 0  # intersecting pairs were among them


def test_plate_box_is_the_plates_rectangle():
    corners = np.array([[2.0, -0.3, -0.2], [2.0, 0.3, -0.2], [2.0, 0.3, 0.2], [2.0, -0.3, 0.2]])
    M, half = plate_box(corners, 0.01)
    np.testing.assert_allclose(M.translation, [2.0, 0.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(half, [0.3, 0.2, 0.005], atol=1e-12)
    local = (corners - M.translation) @ M.rotation
    np.testing.assert_allclose(np.abs(local[:, :2]), [[0.3, 0.2]] * 4, atol=1e-12)
    np.testing.assert_allclose(local[:, 2], 0.0, atol=1e-12)


def test_capsule_to_plate_matches_the_hand_computation(robot):
    """A plate 0.3 m beyond camera 1's link 7 end along its axis: capsule-box distance is the
    segment-to-box distance minus the radius."""
    q = robot.home()
    a0, a1 = _segment(robot, q, "arm1_link7")
    axis = (a1 - a0) / np.linalg.norm(a1 - a0)
    centre = a1 + 0.3 * axis
    e1 = np.cross(axis, [0.0, 0.0, 1.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(axis, e1)
    corners = np.array(
        [centre + sx * 0.2 * e1 + sy * 0.1 * e2 for sx, sy in [(-1, -1), (1, -1), (1, 1), (-1, 1)]]
    )
    cm = CollisionModel(robot, [corners])
    M, half = plate_box(corners)
    d = cm.distances(q)[_pair_index(cm, "arm1_link7_0", "plate0")]
    assert d == pytest.approx(_segment_box(a0, a1, M, half) - RADIUS, abs=1e-6)
    assert d == pytest.approx(0.3 - 0.005 - RADIUS, abs=1e-6)


# -- pairs ---------------------------------------------------------------------------------------
def test_pairs_exclude_adjacent_links_and_the_cameras_mount(robot):
    plate = np.array([[9.0, 0, 0], [9.0, 1, 0], [9.0, 1, 1], [9.0, 0, 1]])
    cm = CollisionModel(robot, [plate])
    pairs = {frozenset((cm.names[i], cm.names[j])) for i, j in cm.pairs}

    def has(a, b):
        return (
            frozenset((a + "_0" if a != "plate0" else a, b + "_0" if b != "plate0" else b)) in pairs
        )

    assert not has("base", "arm1_link1") and not has("arm1_link3", "arm1_link4")
    assert not has("arm1_link7", "arm1_camera")  # the camera's own mount
    assert has("base", "arm1_link2") and has("arm1_link3", "arm1_link5")
    assert has("arm1_link6", "arm1_camera") and has("arm1_camera", "arm2_camera")
    assert has("arm1_link1", "arm2_link1")
    assert all(has(g[:-2] if g != "plate0" else g, "plate0") for g in cm.names[: cm.n_robot])
    n = cm.n_robot  # 17: base, 2 x (7 links + camera)
    adjacent = 2 * 8  # base-link1, link_k-link_k+1, link7-camera on each arm
    assert cm.n_pairs == n * (n - 1) // 2 - adjacent + n


# -- the planner constraint ----------------------------------------------------------------------
def _folded(robot: FreeFloatingRobot) -> np.ndarray:
    """Home with arm 1's second joint folded back over its first link: link 3 crosses link 1."""
    theta = np.tile(DUAL_ARM_HOME_ARM, 2)
    theta[1] = 2.9
    return robot.configuration(theta)


def test_collision_caught_on_a_constructed_case_and_not_on_a_clear_one(sym):
    system = sym.system()
    cons = Constraints(system, sym.options)
    st = system.evaluate(sym.q_init)
    assert cons.check(st) is None  # the start is clear (0.42 m)
    q_bad = _folded(sym.robot)
    assert cons.collision.min_distance(q_bad) < 0
    bad = replace(st, robot=replace(st.robot, q=q_bad))  # everything else as at the start
    assert cons.check(bad) == "collision"
    msg = cons.describe(bad, "collision")
    assert (
        msg.startswith("collision constraint violated (arm1_link") and "below min_clearance" in msg
    )


def test_min_clearance_is_the_margin(sym):
    """The start's clearance is 0.42 m: a margin just below passes, just above is a collision;
    with the check off, nothing is computed."""
    system = sym.system()
    st = system.evaluate(sym.q_init)
    d = Constraints(system, sym.options).collision.min_distance(sym.q_init)
    assert Constraints(system, replace(sym.options, min_clearance=d - 1e-6)).check(st) is None
    close = Constraints(system, replace(sym.options, min_clearance=d + 1e-6))
    assert close.check(st) == "collision"
    off = Constraints(system, replace(sym.options, min_clearance=d + 1e-6, collision_check=False))
    assert off.collision is None and off.check(st) is None


def test_robots_without_collision_geometry_are_not_checked(sym):
    import re

    text = re.sub(r"<collision>.*?</collision>", "", sym.robot.urdf, flags=re.S)
    bare = FreeFloatingRobot(text, sym.robot.camera_frames)
    assert collision_model(bare, sym.mounts, PlannerOptions()) is None


# -- the continuous motion (verify) --------------------------------------------------------------
def _swing_plan(
    robot, plate_z: float, plate_y: float = 0.0, dt: float = 1.0
) -> tuple[PlanFile, list]:
    """A hand-made two-sample plan: arm 1's first joint swings from -0.3 to +0.3 rad (camera 1
    sweeps about 2.8 m through z = 0, rates equal to the secant: a linear Hermite), and one
    horizontal 0.5 m plate at height ``plate_z`` and ``plate_y`` beside where camera 1 passes at
    the middle of the swing."""
    home = np.tile(DUAL_ARM_HOME_ARM, 2)
    th0, th1 = home.copy(), home.copy()
    th0[0], th1[0] = -0.3, 0.3
    q_mid = robot.configuration(home)
    cam = robot.camera_poses(q_mid)[0].translation
    c = cam + np.array([0.0, plate_y, plate_z])
    corners = np.array(
        [c + [-0.25, -0.25, 0], c + [0.25, -0.25, 0], c + [0.25, 0.25, 0], c + [-0.25, 0.25, 0]]
    )
    from reactionless.scenario import desired_configuration
    from reactionless.servo import CameraMount
    from reactionless.vision import PinholeCamera, PlanarTarget

    q0 = robot.configuration(th0)
    q1 = desired_configuration(robot, q0, th1)
    rate = (th1 - th0) / dt
    mounts = [
        CameraMount(
            "cam1",
            "arm1_camera",
            PinholeCamera(800, 800, 319.5, 239.5, 640, 480),
            PlanarTarget(corners),
        ),
        CameraMount(
            "cam2",
            "arm2_camera",
            PinholeCamera(800, 800, 319.5, 239.5, 640, 480),
            PlanarTarget(corners + [0.0, -8.0, 5.0]),
        ),
    ]
    Q = np.array([q0, q1])
    arrays = {
        "joint_positions": Q[:, 7:],
        "joint_velocities": np.array([np.zeros(14), rate]),
        "joint_velocities_end": np.array([np.zeros(14), rate]),
    }
    meta = {
        "planner": {"min_clearance": 0.02, "collision_check": True},
        "dt": dt,
        "interpolation": "cubic_hermite",
    }
    return PlanFile("<hand-made>", arrays, meta), mounts, Q


def test_verify_catches_a_collision_between_samples(robot):
    plan, mounts, Q = _swing_plan(robot, plate_z=0.0)
    samples, motion = clearance_checks(plan, robot, mounts, Q)
    assert samples.name == "clearance" and samples.passed  # both samples are clear ...
    assert samples.value == pytest.approx(0.42)  # the two first links, at every sample
    assert motion.name == "clearance_motion" and not motion.passed  # ... the motion is not
    assert motion.value < 0 and "stored min_clearance_m: not stored" in samples.detail


def test_verify_clearance_at_the_samples_holds_the_margin(robot):
    """The samples' clearance (0.42 m, the two first links) against the plan's margin."""
    plan, mounts, Q = _swing_plan(robot, plate_z=3.0)
    for margin, ok in ((0.41, True), (0.43, False)):
        plan.meta["planner"]["min_clearance"] = margin
        samples, _ = clearance_checks(plan, robot, mounts, Q)
        assert samples.passed is ok and samples.threshold == margin


def test_verify_passes_a_clear_motion(robot):
    plan, mounts, Q = _swing_plan(robot, plate_z=3.0)
    samples, motion = clearance_checks(plan, robot, mounts, Q)
    assert samples.passed and motion.passed and motion.value > 0


def test_certified_clearance_is_below_the_true_minimum(robot):
    """The bound of verify_clearance holds: the certified clearance never exceeds the minimum
    found by brute force (4096 samples of the same motion), for plates passed closely."""
    for y in (0.45, 0.5, 0.7):  # the plate's edge 0.2, 0.25, 0.45 m beside the camera's path
        plan, mounts, Q = _swing_plan(robot, plate_z=0.0, plate_y=y)
        cm = collision_model(robot, mounts, PlannerOptions())
        a = plan.arrays
        mc = motion_clearance(
            robot,
            cm,
            Q[0],
            a["joint_positions"],
            a["joint_velocities"],
            1.0,
            a["joint_velocities_end"],
        )
        from reactionless.execute import simulate_execution
        from reactionless.robot.hermite import hermite_point

        n = 4096
        taus = np.arange(n + 1) / n
        pts = [
            hermite_point(
                Q[0, 7:], Q[1, 7:], a["joint_velocities"][1], a["joint_velocities_end"][1], 1.0, t
            )
            for t in taus
        ]
        ex = simulate_execution(
            robot,
            Q[0],
            np.array([p[1] for p in pts]),
            1.0 / n,
            1,
            np.array([p[0] for p in pts]),
            np.array([p[1] for p in pts]),
        )
        true_min = min(cm.min_distance(q) for q in ex.q)
        assert 0 < mc.certified <= true_min <= mc.sampled + 1e-12, y
        assert true_min < mc.sampled  # the sub-samples miss the minimum: the bound is needed


def test_speed_coefficients_bound_the_distance_rate(robot):
    """Finite differences of every pair distance along random joint motions stay below the
    bound W |theta_dot| (the base following from zero momentum): robot pairs, and robot-plate
    pairs, the base box's among them (it moves only because the arms do)."""
    from reactionless.execute import simulate_execution

    plate = np.array([[0.3, -1, -1], [0.3, 1, -1], [0.3, 1, 1], [0.3, -1, 1]])
    cm = CollisionModel(robot, [plate])
    W = speed_coefficients(cm)
    base_plate = _pair_index(cm, "base_0", "plate0")
    rng = np.random.default_rng(3)
    home = np.tile(DUAL_ARM_HOME_ARM, 2)
    for _ in range(3):
        rate = rng.uniform(-0.5, 0.5, 14)
        q0 = robot.configuration(home + rng.uniform(-0.5, 0.5, 14))
        h = 1e-3
        ex = simulate_execution(robot, q0, np.array([np.zeros(14), rate, rate]), h, 4)
        D = np.array([cm.distances(q) for q in ex.q])
        rates = np.abs(np.diff(D, axis=0)) / h
        assert np.all(rates <= W @ np.abs(rate) + 1e-6)
        assert rates.max() > 0.05 and rates[:, base_plate].max() > 1e-3  # pairs did move


# -- the shipped collision scenario --------------------------------------------------------------
@pytest.fixture(scope="module")
def plate_scenario():
    return load_scenario("collision-plate")


def test_collision_scenario_direct_servo_hits_the_plate(plate_scenario):
    """The direct servo stops on the collision constraint at t = 0.10 s; without the check it
    runs into camera 2's plate (contact) and 'converges' through it."""
    from reactionless.planner import DirectServo

    sc = plate_scenario
    system = sc.system()
    res = DirectServo(system, sc.options, time_limit=30).run(sc.q_init, sc.desired_features)
    assert res.outcome.status == "failure"
    assert res.outcome.reason == "collision constraint violated at t = 0.10 s"
    assert res.violation is not None and res.violation.constraint == "collision"
    blind = replace(sc.options, collision_check=False)
    res = DirectServo(system, blind, time_limit=30).run(sc.q_init, sc.desired_features)
    cm = collision_model(sc.robot, sc.mounts, sc.options)
    d = [cm.closest(q) for q in res.trajectory.q]
    worst = min(d, key=lambda c: c.distance)
    assert res.outcome.status == "success" and worst.distance < 0
    assert {worst.first, worst.second} == {"arm1_camera_0", "plate1"}


def test_collision_scenario_planner_goes_around(plate_scenario):
    """The planner (seed 0) reaches the goal with every sample at least min_clearance from
    everything (with the default preset's clearance climb, in about 100 iterations; without it
    after rejecting thousands of colliding extensions, about 7,300 iterations:
    tests/test_clearance_climb.py)."""
    from reactionless.planner import ImageSpaceRRT
    from reactionless.planner.constraints import sample_clearance

    sc = plate_scenario
    res = ImageSpaceRRT(sc.system(), replace(sc.options, time_limit=math.inf)).plan(
        sc.q_init, sc.desired_features, seed=0
    )
    assert res.outcome.status == "success"
    clearance = sample_clearance(sc.robot, sc.mounts, sc.options, res.trajectory.q)
    assert clearance is not None and clearance >= sc.options.min_clearance
