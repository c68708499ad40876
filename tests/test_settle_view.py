"""Settling keeps the corners inside the image (option ``settle_view_band``, issue 11): the
view-keeping self-motion, checked against finite differences, and the ``edge-of-view`` goal
that settling used to lose over the border."""

from __future__ import annotations

import math
import tomllib
from dataclasses import replace

import numpy as np
import pytest

from reactionless.planfile import PlanFile
from reactionless.planner import ImageSpaceRRT
from reactionless.planner.steering import VIEW_GAIN, view_velocity
from reactionless.scenario import (
    desired_configuration,
    load_scenario,
    scenario_from_dict,
    scenario_text,
)
from reactionless.verify import verify_plan


@pytest.fixture(scope="module")
def edge():
    return load_scenario("edge-of-view", features=6)


@pytest.fixture(scope="module")
def at_goal(edge):
    """The system at the desired configuration: target 2's corner 1.2 px inside the border."""
    system = edge.system()
    theta = np.asarray(edge.data["desired"]["joint_positions"], dtype=float)
    st = system.evaluate(desired_configuration(edge.robot, edge.q_init, theta))
    assert 1.0 < st.observations[1].inset < 1.5 and st.observations[0].inset > 50.0
    return system, st


def test_view_velocity_moves_the_corner_inward_and_nothing_else(at_goal):
    """Along the motion the corner's distance to the border grows at ``VIEW_GAIN`` times its
    deficit (central finite differences), while the features stay (to second order) and the
    base does not rotate."""
    system, st = at_goal
    band = 2.0
    v = view_velocity(system, st, band, 0.0)
    assert v is not None
    w_base = st.robot.base_angular_velocity(v[6:])
    assert np.linalg.norm(w_base) < 1e-12 * np.linalg.norm(v[6:])
    assert np.allclose(st.robot.velocity(v[6:]), v, rtol=0, atol=1e-15)  # zero momentum
    eps = 1e-4
    plus = system.evaluate(system.robot.integrate(st.robot.q, v, eps))
    minus = system.evaluate(system.robot.integrate(st.robot.q, v, -eps))
    rate = (plus.observations[1].inset - minus.observations[1].inset) / (2 * eps)
    deficit = band - st.observations[1].inset
    assert rate == pytest.approx(VIEW_GAIN * deficit, rel=1e-4)
    feature_rate = (plus.features - minus.features) / (2 * eps)
    assert np.abs(feature_rate).max() < 1e-6 * rate  # in the null space of J1


def test_view_velocity_is_off_outside_the_band(edge, at_goal):
    system, st = at_goal
    assert view_velocity(system, st, 0.0, 0.0) is None  # option off
    assert view_velocity(system, st, 1.0, 0.0) is None  # 1.2 px inside: outside a 1 px band
    assert view_velocity(system, st, 1.0, 0.5) is not None  # the image margin counts
    assert view_velocity(system, system.evaluate(edge.q_init), 2.0, 0.0) is None  # centred


def test_view_velocity_leaves_a_feature_corner_alone():
    """With 10 features and the near-border corner (target 2's corner 2) among them, the
    null space of ``J1`` cannot move it (the features fix it): no motion, rather than the
    huge rates a numerically tiny projected gradient would ask for."""
    text, source, folder = scenario_text("edge-of-view")
    text = text.replace("count = 6 ", "count = 10 ").replace("corner = 0 ", "corner = 2 ")
    sc = scenario_from_dict(tomllib.loads(text), source, folder)
    assert sc.n_features == 10
    system = sc.system()
    theta = np.asarray(sc.data["desired"]["joint_positions"], dtype=float)
    st = system.evaluate(desired_configuration(sc.robot, sc.q_init, theta))
    o = st.observations[1]
    # the corner nearest the border is the feature corner (its u is the feature p.x)
    assert o.inset == pytest.approx(sc.mounts[1].camera.width - 0.5 - o.values[-2], abs=1e-9)
    assert 1.0 < o.inset < 1.5
    assert view_velocity(system, st, 2.0, 0.0) is None


def _straight(edge, band: float):
    """The goal-directed law from the start (every iteration aims at s_d), then settling."""
    opts = replace(
        edge.options,
        goal_bias_period=1,
        time_limit=math.inf,
        max_iterations=400,
        settle_view_band=band,
    )
    res = ImageSpaceRRT(edge.system(), opts).plan(edge.q_init, edge.desired_features, seed=0)
    return res, opts


def test_settling_keeps_the_corner_inside_on_edge_of_view(edge):
    """Without the view-keeping motion the settling carries target 2's corner over the right
    border on the last pixel (the image rotation is free with 6 features); with it the plan
    ends at rest at the goal, every corner inside, and verify re-simulates the same motion."""
    off, _ = _straight(edge, 0.0)
    assert off.outcome.status == "unsettled", off.outcome
    assert off.outcome.reason.endswith("settling stopped by the field of view constraint")
    res, opts = _straight(edge, 2.0)
    assert res.success, res.outcome
    assert res.stats.iterations == off.stats.iterations  # the same tree up to the goal
    tr = res.trajectory
    system = edge.system()
    insets = [system.evaluate(q).observations[1].inset for q in tr.q[tr.settle_from - 1 :]]
    assert min(insets) > 0.5  # the corner keeps clear of the border while settling
    err = np.linalg.norm((tr.features[-1] - edge.desired_features) * res.feature_scale)
    assert err < opts.settle_error
    for arm in edge.robot.arm_joints:  # at rest, the view-keeping motion's rates included
        assert np.linalg.norm(tr.joint_velocities[-1][arm]) < opts.settle_joint_velocity
    verdict = verify_plan(PlanFile.from_result(res, edge.robot, edge.mounts, opts))
    checks = {c.name: c for c in verdict.checks}
    assert checks["integration_consistency"].passed, checks["integration_consistency"]
    assert checks["executed_attitude_drift"].value < 1e-9
    assert verdict.passed, [c for c in verdict.checks if not c.passed]
