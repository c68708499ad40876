"""Issue 11: joint rate limits from the URDF (``<limit velocity>``), overridden by the planner
option ``joint_velocity_limit``, are a planner constraint (cause ``joint_rate``) on the rates at
both ends of every step."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from reactionless.errors import OptionsError
from reactionless.planner import REJECTION_CAUSES, Constraints, PlannerOptions
from reactionless.planner.extension import integrate_step
from reactionless.scenario import load_scenario


@pytest.fixture(scope="module")
def case():
    sc = load_scenario("symmetric")
    system = sc.system()
    st = system.evaluate(sc.q_init)
    sdot = -2.0 * (st.features - sc.desired_features)
    return sc, system, st, sdot


def _step(case, integrator, limit):
    sc, system, st, sdot = case
    opts = replace(sc.options, integrator=integrator, joint_velocity_limit=limit)
    return integrate_step(
        system,
        Constraints(system, opts),
        st.robot.q,
        st.law.J_r,
        st.B_r,
        sdot,
        0.1,
        1,
        st.features,
        integrator=integrator,
    )


def test_urdf_limits_are_the_default(case):
    sc, system, _, _ = case
    lim = Constraints(system, sc.options).rate_limit
    np.testing.assert_array_equal(lim, system.robot.model.velocityLimit[6:])
    assert np.all(lim == 2.0)  # the built-in robot's documented value (docs/model.md)
    assert "joint_rate" in REJECTION_CAUSES


@pytest.mark.parametrize("integrator", ["rk4", "euler"])
def test_start_rate_above_the_limit_rejects_the_step(case, integrator):
    free = _step(case, integrator, None)
    assert free.ok
    peak = np.abs(free.rows[0].v[6:]).max()
    assert _step(case, integrator, float(2 * peak)).ok
    step = _step(case, integrator, float(0.5 * peak))
    assert not step.ok and step.cause == "joint_rate"


def test_end_rate_above_the_limit_rejects_the_step(case):
    """Per-joint limits that the start rates meet but one end rate exceeds."""
    free = _step(case, "rk4", None)
    r0, r1 = np.abs(free.rows[0].v[6:]), np.abs(free.rows[0].v_end[6:])
    j = int(np.argmax(r1 - r0))
    assert r1[j] > r0[j]
    lim = np.maximum(r0, r1) * 1.01
    assert _step(case, "rk4", lim.tolist()).ok
    lim[j] = 0.5 * (r0[j] + r1[j])
    step = _step(case, "rk4", lim.tolist())
    assert not step.ok and step.cause == "joint_rate"


def test_rate_limit_option_is_checked(case):
    sc, system, _, _ = case
    for bad in (0.0, -1.0, [1.0, -1.0], [], True):
        with pytest.raises(OptionsError, match="joint_velocity_limit"):
            PlannerOptions(joint_velocity_limit=bad)
    with pytest.raises(OptionsError, match="one per joint"):
        Constraints(system, replace(sc.options, joint_velocity_limit=[1.0, 2.0]))
    assert PlannerOptions.from_dict({"joint_velocity_limit": 3}).joint_velocity_limit == 3


def test_start_rate_is_checked_before_integrating(case):
    """Per-joint limits that the end rates meet but one start rate exceeds: rejected before any
    stage is evaluated."""
    free = _step(case, "rk4", None)
    r0, r1 = np.abs(free.rows[0].v[6:]), np.abs(free.rows[0].v_end[6:])
    j = int(np.argmax(r0 - r1))
    assert r0[j] > r1[j]
    lim = np.maximum(r0, r1) * 1.01
    lim[j] = 0.5 * (r0[j] + r1[j])
    step = _step(case, "rk4", lim.tolist())
    assert not step.ok and step.cause == "joint_rate" and step.evaluations == 0


def test_every_rk4_stage_must_meet_the_limits(case):
    """Limits equal to the larger of each joint's two end rates: the end states meet them, but
    an RK4 stage's rates do not (they are not bounded by the ends), so the step is rejected by
    a stage, before the end state is evaluated."""
    free = _step(case, "rk4", None)
    r0, r1 = np.abs(free.rows[0].v[6:]), np.abs(free.rows[0].v_end[6:])
    step = _step(case, "rk4", np.maximum(r0, r1).tolist())
    assert not step.ok and step.cause == "joint_rate" and 1 <= step.evaluations <= 3
