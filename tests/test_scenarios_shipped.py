"""The shipped scenarios load, and the direct-servo failures they document happen as
docs/scenarios.md says (the planner's side is in tests/test_reproduce.py and docs/results.md)."""

from __future__ import annotations

import numpy as np
import pytest

from reactionless.planner import DirectServo
from reactionless.scenario import builtin_scenarios, load_scenario


@pytest.mark.parametrize("name", builtin_scenarios())
def test_shipped_scenario_loads(name):
    sc = load_scenario(name)
    assert sc.name == name and sc.source == f"builtin:{name}"


def test_edge_of_view_is_a_borderline_failure_at_the_goal():
    """Documented as borderline: the servo leaves the view only when it has all but converged."""
    sc = load_scenario("edge-of-view")
    res = DirectServo(sc.system(), sc.options).run(sc.q_init, sc.desired_features)
    assert res.outcome.reason.startswith("field of view constraint violated")
    e = (res.trajectory.features[-1] - sc.desired_features) * res.feature_scale
    assert np.linalg.norm(e) < 1.0  # px
