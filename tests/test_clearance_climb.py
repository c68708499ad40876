"""The clearance climb (planner option ``clearance_climb``, issue 11): the distance gradients
it follows (:meth:`CollisionModel.near`, witness points and frame Jacobians) against finite
differences, the self-motion it adds (no feature change to first order, no base rotation, the
pairs pushed apart), and ``collision-plate`` seed 2, which exhausts the budget without it."""

from __future__ import annotations

import math
from dataclasses import replace

import coal
import numpy as np
import pytest

from reactionless.planfile import PlanFile
from reactionless.planner import ImageSpaceRRT
from reactionless.planner.constraints import collision_model, sample_clearance
from reactionless.planner.steering import CLEARANCE_RATE, clearance_velocity
from reactionless.scenario import load_scenario
from reactionless.verify import verify_plan
from reactionless.vision import feature_scale


@pytest.fixture(scope="module")
def plate():
    return load_scenario("collision-plate")


@pytest.fixture(scope="module")
def cm(plate):
    return collision_model(plate.robot, plate.mounts, plate.options)


def _has_capsule(cm, pair: int) -> bool:
    a, b = cm.pairs[pair]
    shapes = [cm.geometry.geometryObjects[g].geometry for g in (a, b)]
    return any(isinstance(s, coal.Capsule) for s in shapes)


def test_distance_gradient_matches_finite_differences(plate, cm):
    """``near``'s gradient times a generalized velocity (base twist included: the plate pairs
    depend on the base pose) is the rate of each pair distance, by central differences along
    ``q exp(eps v)``, on every pair with a capsule within 1 m of random configurations
    around collision-plate's start (capsule-capsule and capsule-box; their witness points are
    unique). Box-box pairs in face contact have none (a kink): not compared."""
    robot = plate.robot
    rng = np.random.default_rng(7)
    eps = 1e-6
    kinds = []
    for _ in range(6):
        q = plate.q_init.copy()
        q[7:] += rng.normal(scale=0.2, size=robot.n_joints)
        idx, dist, grad = cm.near(q, 1.0)
        assert np.allclose(dist, cm.distances(q)[idx], rtol=0, atol=1e-12)
        v = rng.normal(size=robot.nv)
        plus = cm.distances(robot.integrate(q, v, eps))[idx]
        minus = cm.distances(robot.integrate(q, v, -eps))[idx]
        fd = (plus - minus) / (2 * eps)
        for k, pair in enumerate(idx):
            if dist[k] > 0 and _has_capsule(cm, pair):
                assert grad[k] @ v == pytest.approx(fd[k], rel=1e-6, abs=1e-7)
                kinds.append(cm.pairs[pair][1] >= cm.n_robot)  # True: a robot-plate pair
    assert kinds.count(False) >= 3 and kinds.count(True) >= 3  # link-link and link-plate pairs


def test_near_lists_exactly_the_pairs_within_the_limit(plate, cm):
    """The pairs ``near`` returns are those whose distance is below the limit, no more."""
    q = plate.q_init
    d = cm.distances(q)
    for limit in (0.1, 0.155, 0.2, 0.5):
        idx, dist, _ = cm.near(q, limit)
        assert sorted(idx.tolist()) == np.flatnonzero(d < limit).tolist()
        assert np.all(dist < limit)


def test_near_depends_on_the_configuration_alone_and_clear_reuses_it_only_below_its_limit(
    plate, cm
):
    """``near`` gives the same numbers, bit for bit, whatever was queried before (a fresh coal
    request per pair: no GJK guess carried over), and ``clear`` answers from a ``near`` that
    found no pair only for margins up to that limit and the same configuration."""
    from reactionless.robot.collision import CollisionModel

    q0 = plate.q_init.copy()
    q1 = q0.copy()
    q1[7:] += 0.05
    fresh = CollisionModel(plate.robot, [m.target.corners for m in plate.mounts])
    ref = fresh.near(q0, 0.3)
    fresh.near(q1, 0.25)
    fresh.near(q1, 0.3)
    again = fresh.near(q0, 0.3)
    assert all(x.tobytes() == y.tobytes() for x, y in zip(ref, again, strict=True))
    assert ref[1].size >= 2
    d = cm.distances(q0).min()  # 0.15 m: camera 1's box and the plate
    assert 0.14 < d < 0.16
    assert not cm.near(q0, 0.1)[0].size  # nothing within 0.1 m ...
    assert cm.clear(q0, 0.1) and cm.clear(q0, 0.05)  # ... so clear at 0.1 m and below
    assert not cm.clear(q0, 0.2)  # but not at 0.2 m: the cached answer is not reused above
    # the whole robot moved 0.12 m towards the plate (the base is not rotated at the start:
    # a plate pair's gradient in the base's linear velocity is minus the unit normal)
    idx, _, grad = cm.near(q0, 0.155)
    closer = q0.copy()
    closer[:3] -= 0.12 * grad[0, :3]
    assert cm.distances(closer).min() < 0.05
    cm.near(q0, 0.1)
    assert not cm.clear(closer, 0.05)  # another configuration: not answered from q0's query


def test_clear_at_a_new_configuration_answers_from_near_with_its_last_limits(plate, monkeypatch):
    """After ``near(q, limit)``, ``clear(q', margin <= limit)`` at a new configuration runs
    ``near(q', limit)`` (one coal pass), so that the climb's query there is the cached one:
    ``clear`` gives the plain collision test's answer (a model that never ran ``near``) inside
    and outside the margin, and with pairs between the margin and the limit; above the limit
    it is the plain test alone."""
    import pinocchio as pin

    from reactionless.robot.collision import CollisionModel

    corners = [m.target.corners for m in plate.mounts]
    cm, plain, ref = (CollisionModel(plate.robot, corners) for _ in range(3))
    q0 = plate.q_init.copy()  # 0.15 m from the plate, nothing else within 0.1 m
    q1 = q0.copy()
    q1[7:] += 0.01
    idx, _, grad = cm.near(q0, 0.155)
    closer = q0.copy()
    closer[:3] -= 0.12 * grad[0, :3]  # 0.03 m: within 0.05
    mid = q0.copy()
    mid[:3] -= 0.07 * grad[0, :3]  # 0.08 m: between 0.05 and 0.1
    passes = []
    real = pin.computeCollisions
    monkeypatch.setattr(pin, "computeCollisions", lambda *a: passes.append(1) or real(*a))
    cm.near(q0, 0.1)
    last = q0
    for q, margin in ((q1, 0.05), (closer, 0.05), (mid, 0.05), (mid, 0.09), (q1, 0.2)):
        passes.clear()
        answer = cm.clear(q, margin)
        n = len(passes)
        near = cm.near(q, 0.1)  # the climb's query after the check
        n_near = len(passes) - n
        assert answer == plain.clear(q, margin)  # plain never ran near()
        assert all(x.tobytes() == y.tobytes() for x, y in zip(near, ref.near(q, 0.1), strict=True))
        if margin <= 0.1:
            assert n_near == 0  # answered from clear's near(q, 0.1)
            # near(q) unless asked at this q already, the collision test only with pairs near
            assert n == (q is not last) + (near[0].size > 0)
        else:
            assert n == 1 and n_near == 1
        last = q
    assert plain.clear(q1, 0.05) and not plain.clear(closer, 0.05) and plain.clear(mid, 0.05)
    assert not plain.clear(mid, 0.09)


def _start(plate):
    system = plate.system()
    st = system.evaluate(plate.q_init)
    S = feature_scale(plate.desired_features, system.specs)
    return system, st, S, S * plate.desired_features


def test_clearance_climb_is_a_self_motion_that_pushes_the_pairs_apart(plate, cm):
    """At collision-plate's start with a 0.2 m band (camera 1's box 0.15 m and link 7 0.16 m
    from the plate): the motion changes no feature to first order, keeps the momentum zero and
    does not rotate the base, stays below the rate cap, and every pair within the band moves
    apart (its distance rate > 0, checked by finite differences)."""
    system, st, S, z_d = _start(plate)
    margin, band = 0.02, 0.2
    v = clearance_velocity(cm, st, S, z_d, band, margin)
    assert v is not None
    theta_dot = v[6:]
    rate = float(np.linalg.norm(theta_dot))
    assert 0.0 < rate < CLEARANCE_RATE
    assert np.allclose(st.robot.velocity(theta_dot), v, rtol=0, atol=1e-15)  # zero momentum
    assert np.linalg.norm(st.robot.base_angular_velocity(theta_dot)) < 1e-12 * rate
    assert np.linalg.norm(st.J1 @ theta_dot) < 1e-10 * np.linalg.norm(st.J1) * rate
    idx, dist, _ = cm.near(st.robot.q, margin + band)
    assert len(idx) >= 2
    eps = 1e-5
    robot = system.robot
    plus = cm.distances(robot.integrate(st.robot.q, v, eps))[idx]
    minus = cm.distances(robot.integrate(st.robot.q, v, -eps))[idx]
    assert np.all((plus - minus) / (2 * eps) > 0)
    f_plus = system.evaluate(robot.integrate(st.robot.q, v, eps)).features
    f_minus = system.evaluate(robot.integrate(st.robot.q, v, -eps)).features
    feature_rate = (f_plus - f_minus) / (2 * eps)
    assert np.abs(feature_rate * S).max() < 1e-6  # [scaled px/s]: in the null space of J1


def test_clearance_climb_acts_only_within_the_band_and_away_from_the_goal(plate, cm):
    """No motion with the option off, without collision geometry, when no pair is within the
    band (the closest pair is 0.15 m away), or at the goal (faded out)."""
    _, st, S, z_d = _start(plate)
    assert clearance_velocity(cm, st, S, z_d, 0.0, 0.02) is None
    assert clearance_velocity(None, st, S, z_d, 0.2, 0.02) is None
    assert clearance_velocity(cm, st, S, z_d, 0.1, 0.02) is None  # 0.12 m < 0.15 m
    assert clearance_velocity(cm, st, S, S * st.features, 0.2, 0.02) is None  # at the "goal"


def test_clearance_climb_takes_collision_plate_past_the_plate(plate):
    """Seed 2 of collision-plate exhausted the 20,000-iteration budget in front of the plate
    (18,421 collision rejections): with the default preset's clearance climb it reaches the goal
    within 1,000 iterations, every sample at least min_clearance from everything, and the plan
    verifies (verify recomputes the climb in its law-consistency check, and certifies the
    clearance along the continuous motion); without the climb it does not get there."""
    sc = plate
    system = sc.system()
    opts = replace(sc.options, max_iterations=1000, time_limit=math.inf)
    assert opts.clearance_climb == 0.08
    res = ImageSpaceRRT(system, opts).plan(sc.q_init, sc.desired_features, seed=2)
    assert res.outcome.status == "success", res.outcome.reason
    clearance = sample_clearance(sc.robot, sc.mounts, opts, res.trajectory.q)
    assert clearance is not None and clearance >= opts.min_clearance
    plan = PlanFile.from_result(res, sc.robot, sc.mounts, opts)
    verdict = verify_plan(plan)
    checks = {c.name: c for c in verdict.checks}
    assert checks["integration_consistency"].passed and checks["clearance_motion"].passed
    assert verdict.passed, [c.name for c in verdict.checks if not c.passed]
    off = replace(opts, clearance_climb=0.0)
    res = ImageSpaceRRT(system, off).plan(sc.q_init, sc.desired_features, seed=2)
    assert res.outcome.status == "failure"
    rejections = res.stats.rejections
    assert max(rejections, key=rejections.__getitem__) == "collision"  # stalled at the plate
