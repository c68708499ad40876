"""An invalid start names the numbers behind the violated constraint: ``mu`` and its bound, the
joint and its limits, the camera and the corner (issue 12 item 2)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from reactionless.planner import Constraints, DirectServo, ImageSpaceRRT
from reactionless.scenario import load_scenario


@pytest.fixture(scope="module")
def sc():
    return load_scenario("symmetric")


def _reasons(sc, options, q):
    system = sc.system()
    rrt = ImageSpaceRRT(system, options).plan(q, sc.desired_features, seed=0)
    servo = DirectServo(system, options).run(q, sc.desired_features)
    return [rrt.outcome.reason, servo.outcome.reason]


def test_singular_start_prints_mu_and_the_bound(sc):
    options = dataclasses.replace(sc.options, mu_min=1e9)
    mu = sc.system().evaluate(sc.q_init).mu
    for reason in _reasons(sc, options, sc.q_init):
        assert reason == (
            f"invalid start: singularity constraint violated (mu = {mu:.4g} (kg m^2)^3 "
            "below mu_min = 1e+09)"
        )


def test_joint_limit_start_prints_the_joint_and_its_limits(sc):
    options = dataclasses.replace(sc.options, joint_margin=3.0)
    for reason in _reasons(sc, options, sc.q_init):
        assert reason.startswith("invalid start: joint limit constraint violated (joint ")
        assert "allowed [-0.141593, 0.141593])" in reason


def test_field_of_view_start_prints_the_camera_and_the_corner(sc):
    q = sc.q_init.copy()
    q[7 + 1] += 0.3  # arm 1's first pitch joint: target 1 leaves the image
    st = sc.system().evaluate(q)
    cons = Constraints(sc.system(), sc.options)
    assert cons.check(st) == "field_of_view"
    msg = cons.describe(st, "field_of_view")
    assert msg.startswith("field of view constraint violated (camera 'cam1': corner ")
    assert "allowed [-0.5, 639.5] x [-0.5, 479.5])" in msg
    for reason in _reasons(sc, sc.options, q):
        assert reason == f"invalid start: {msg}"
    assert np.isfinite(st.mu)
