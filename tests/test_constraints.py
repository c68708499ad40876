"""Each constraint of planner/constraints.py on its own, at a real evaluated state changed in one
respect: joint limits (and margin), field of view (in front, positive area, inside the image with
its margin), finite numbers (features, J1, mu), the singularity bound and a regular law."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from reactionless.planner import Constraints
from reactionless.scenario import load_scenario
from reactionless.vision.moments import Moments


@pytest.fixture(scope="module")
def sym():
    return load_scenario("symmetric")


@pytest.fixture(scope="module")
def state(sym):
    return sym.system().evaluate(sym.q_init)


def _check(sym, st, **options):
    return Constraints(sym.system(), replace(sym.options, **options)).check(st)


def test_the_start_satisfies_every_constraint(sym, state):
    assert _check(sym, state) is None


def test_mu_min_just_inside_and_just_outside(sym, state):
    assert _check(sym, state, mu_min=state.mu * (1 - 1e-9)) is None
    assert _check(sym, state, mu_min=state.mu * (1 + 1e-9)) == "singularity"


def test_irregular_law_is_a_singularity_even_without_a_bound(sym, state):
    lost = replace(state, law=replace(state.law, secondary_rank=2))
    assert _check(sym, lost, mu_min=0.0) == "singularity"
    lost = replace(state, law=replace(state.law, primary_rank=state.law.primary_rank - 1))
    assert _check(sym, lost, mu_min=0.0) == "singularity"


@pytest.mark.parametrize("field", ["features", "J1"])
def test_non_finite_numbers_are_numerical(sym, state, field):
    bad = getattr(state, field).copy()
    bad.flat[1] = np.nan
    assert _check(sym, replace(state, **{field: bad})) == "numerical"


def test_non_finite_mu_is_numerical(sym, state):
    assert _check(sym, replace(state, law=replace(state.law, mu=np.inf))) == "numerical"


def test_target_behind_the_camera_is_out_of_view(sym, state):
    obs = list(state.observations)
    obs[1] = replace(obs[1], in_front=False)
    assert _check(sym, replace(state, observations=tuple(obs))) == "field_of_view"


def test_collapsed_target_is_out_of_view(sym, state):
    obs = list(state.observations)
    obs[0] = replace(obs[0], moments_norm=Moments(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, (0.0, 0.0, 0.0)))
    assert _check(sym, replace(state, observations=tuple(obs))) == "field_of_view"


@pytest.mark.parametrize("cam", [0, 1])
def test_each_image_border_with_its_margin(sym, state, cam):
    """A view whose nearest corner lies exactly the margin inside the border is inside; a hair
    less is out, for each camera (``Observation.inset``, the corners' distance to the nearest
    border, is checked against the corners on every border in test_fast_path.py)."""
    mg = 3.0
    for inset, expected in ((mg, None), (mg - 1e-6, "field_of_view")):
        obs = list(state.observations)
        obs[cam] = replace(obs[cam], inset=inset)
        assert _check(sym, replace(state, observations=tuple(obs)), image_margin=mg) == expected


def test_joint_limits_and_margin_on_both_sides(sym):
    system = sym.system()
    robot = sym.robot
    cons = Constraints(system, sym.options)
    for j, bound, sign in ((3, robot.upper, 1.0), (8, robot.lower, -1.0)):
        theta = sym.q_init[7:].copy()
        theta[j] = bound[j] - sign * 1e-9
        assert cons.joints_ok(theta)
        theta[j] = bound[j] + sign * 1e-9
        assert not cons.joints_ok(theta)
        q = sym.q_init.copy()
        q[7:] = theta
        assert cons.check(system.evaluate(q)) == "joint_limit"
    theta = sym.q_init[7:].copy()
    theta[0] = robot.upper[0] - 0.05
    assert cons.joints_ok(theta)
    assert not Constraints(system, replace(sym.options, joint_margin=0.1)).joints_ok(theta)
