"""The shipped scenarios load, and the direct-servo failures they document happen as
docs/scenarios.md says (the planner's side is in tests/test_reproduce.py and docs/results.md)."""

from __future__ import annotations

import numpy as np
import pytest

from reactionless.planner import Constraints, DirectServo
from reactionless.scenario import builtin_scenarios, load_scenario


@pytest.mark.parametrize("name", builtin_scenarios())
def test_shipped_scenario_loads(name):
    sc = load_scenario(name)
    assert sc.name == name and sc.source == f"builtin:{name}"


def test_loses_target_direct_servo_leaves_the_view_early_and_far_from_the_goal():
    sc = load_scenario("loses-target")
    system = sc.system()
    res = DirectServo(system, sc.options).run(sc.q_init, sc.desired_features)
    assert res.outcome.status == "failure"
    assert res.outcome.reason.startswith("field of view constraint violated at t = ")
    t_fail = float(res.outcome.reason.rsplit("= ", 1)[1].split()[0])
    assert t_fail < 6.0  # a third of the ~18 s the servo takes to converge elsewhere
    tr = res.trajectory
    e = (tr.features[-1] - sc.desired_features) * res.feature_scale
    per_camera = np.linalg.norm(e.reshape(len(sc.mounts), -1), axis=1)
    assert per_camera.min() > 20.0  # px: far from the goal, not a graze at the end
    # the sample the servo would take next is the one that leaves the view
    st = system.evaluate(tr.q[-1])
    q_next = system.robot.integrate(
        tr.q[-1], st.velocity(-sc.options.gain * (st.features - sc.desired_features)), sc.options.dt
    )
    assert Constraints(system, sc.options).check(system.evaluate(q_next)) == "field_of_view"


def test_edge_of_view_is_a_borderline_failure_at_the_goal():
    """Documented as borderline: the servo leaves the view only when it has all but converged."""
    sc = load_scenario("edge-of-view")
    res = DirectServo(sc.system(), sc.options).run(sc.q_init, sc.desired_features)
    assert res.outcome.reason.startswith("field of view constraint violated")
    e = (res.trajectory.features[-1] - sc.desired_features) * res.feature_scale
    assert np.linalg.norm(e) < 1.0  # px
