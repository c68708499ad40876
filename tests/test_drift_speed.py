"""Speed control from the executed-drift estimate (planner option ``drift_step_share``,
planner/drift_speed.py): the tree's base rotation from the root, the bound it puts on the
weak-direction filter, and the plan it gives on hard/roll90-both (no refinement needed)."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from reactionless.errors import OptionsError
from reactionless.planfile import read_plan, write_plan
from reactionless.planner import ImageSpaceRRT, PlannerOptions
from reactionless.planner.constraints import Constraints
from reactionless.planner.drift_speed import (
    DRIFT_SPEED_FLOOR,
    DRIFT_SPEED_ORDER,
    drift_bound,
    rotation_growth,
)
from reactionless.planner.extension import integrate_step
from reactionless.planner.tree import Tree
from reactionless.robot.hermite import interval_base_rotation
from reactionless.scenario import load_scenario
from reactionless.verify import verify_plan


def _tree(rotations) -> Tree:
    """A chain root -> 1 -> 2 -> ... whose steps rotate the base by ``rotations`` [rad]; every
    node holds the feature rate (1, 0) and the map J_r = [[2, 0], [0, 1]] (joint rate 2)."""
    t = Tree(2, 9, 2)
    J = np.array([[2.0, 0.0], [0.0, 1.0]])
    t.add(-1, np.zeros(2), np.zeros(2), np.zeros(9), J, np.zeros((6, 2)), 1.0)
    for k, r in enumerate(rotations):
        z = np.full(2, k + 1.0)
        t.add(k, z, np.array([1.0, 0.0]), np.zeros(9), J, np.zeros((6, 2)), 1.0, rotation=r)
    return t


def test_the_tree_sums_each_steps_base_rotation_along_the_path():
    t = _tree([np.array([1e-11, 0, 0]), np.array([0, 2e-11, 0]), np.array([-1e-11, 0, 0])])
    assert np.array_equal(t.rotation[0], np.zeros(3))
    assert np.allclose(t.rotation[2], [1e-11, 2e-11, 0], rtol=0, atol=1e-25)
    assert np.allclose(t.rotation[3], [0, 2e-11, 0], rtol=0, atol=1e-25)
    assert rotation_growth(t, 0) == 0.0
    assert rotation_growth(t, 1) == pytest.approx(1e-11)
    assert rotation_growth(t, 3) < 0  # the last step turned the base back


def _opts(target: float, max_joint_rate: float = 1.0) -> PlannerOptions:
    """Options whose drift target (``drift_step_share * drift_tolerance``) is ``target``."""
    return PlannerOptions.from_preset(
        "default",
        drift_tolerance=1e-9,
        drift_step_share=target / 1e-9,
        max_joint_rate=max_joint_rate,
    )


def test_a_step_that_grows_the_rotation_above_the_target_slows_the_next_one():
    """``drift_bound``: the parent step's joint rate (2 rad/s here) times ``(target /
    growth)^(1/5)`` where its growth exceeds the target, at least half ``max_joint_rate``; none
    below it, where the step turned the base back, at the root, on a settling step, and when
    off (target 0)."""
    S = np.ones(2)
    t = _tree([np.array([4e-11, 0, 0]), np.array([-3e-11, 0, 0]), np.array([0, 5e-12, 0])])
    o = _opts(1e-11)
    expect = 2.0 * (1e-11 / 4e-11) ** (1.0 / DRIFT_SPEED_ORDER)
    assert drift_bound(t, 1, S, o) == pytest.approx(expect)
    assert drift_bound(t, 1, S, o, settle=True) == math.inf
    assert drift_bound(t, 1, S, _opts(0.0)) == math.inf
    assert drift_bound(t, 1, S, _opts(5e-11)) == math.inf  # below the target
    assert drift_bound(t, 2, S, o) == math.inf  # turned back
    assert drift_bound(t, 0, S, o) == math.inf  # the root
    assert drift_bound(t, 3, S, o) == math.inf  # |(1e-11, 5e-12)| - 4e-11 < 0
    # the floor: a target far below the growth slows to half max_joint_rate, no further
    assert drift_bound(t, 1, S, _opts(1e-30, 3.0)) == pytest.approx(DRIFT_SPEED_FLOOR * 3.0)
    assert DRIFT_SPEED_FLOOR * 3.0 > 2.0 * (1e-30 / 4e-11) ** (1.0 / DRIFT_SPEED_ORDER)


def test_a_step_whose_climb_moved_the_joints_faster_than_the_law_is_not_slowed():
    """The filter's bound is no lever on the self-motion: where the parent step's climb (the
    grandparent's ``climb``, joint part) is at least the law's joint rate (2 rad/s), none."""
    S = np.ones(2)
    t = _tree([np.array([4e-11, 0, 0])])
    o = _opts(1e-11)
    assert drift_bound(t, 1, S, o) < math.inf
    t.climb[0] = np.r_[np.zeros(6), 1.5, 0.0]  # below the law's rate: still slowed
    assert drift_bound(t, 1, S, o) < math.inf
    t.climb[0] = np.r_[np.zeros(6), 2.0, 0.5]
    assert drift_bound(t, 1, S, o) == math.inf


def test_settling_steps_are_not_slowed_by_the_drift_estimate(monkeypatch):
    """The planner asks for the filter's bound with ``settle`` set exactly on its settling steps
    (and their weak-goal test), and a settling bound ignores the drift target."""
    sc = load_scenario("symmetric")
    opts = PlannerOptions.from_preset("default")
    calls: list[tuple[bool, bool]] = []
    inside = [False]
    bounds, settle = ImageSpaceRRT._bounds, ImageSpaceRRT._settle

    def spy_bounds(self, tree, p, S, settle=False):
        calls.append((inside[0], settle))
        return bounds(self, tree, p, S, settle)

    def spy_settle(self, *a, **k):
        inside[0] = True
        try:
            return settle(self, *a, **k)
        finally:
            inside[0] = False

    monkeypatch.setattr(ImageSpaceRRT, "_bounds", spy_bounds)
    monkeypatch.setattr(ImageSpaceRRT, "_settle", spy_settle)
    planner = ImageSpaceRRT(sc.system(), opts)
    res = planner.plan(sc.q_init, sc.desired_features, seed=0)
    assert res.outcome.status == "success" and res.stats.settle_steps > 0
    assert {c for c in calls} == {(False, False), (True, True)}
    # the bound itself: a step that turned the base far above the target
    t = _tree([np.array([1e-3, 0, 0])])
    S = np.ones(2)
    planner._slowed = set()
    assert bounds(planner, t, 1, S)[0] < bounds(planner, t, 1, S, True)[0]


def test_a_step_returns_the_base_rotation_of_its_substeps():
    """``integrate_step(track_rotation=True)``: the sum over the substeps of the one interval
    estimate, also with ``max_rotation = 0``; none for ``"euler"``."""
    sc = load_scenario("symmetric")
    system, opts = sc.system(), sc.options
    cons = Constraints(system, opts)
    st = system.evaluate(sc.q_init)
    sdot = 2.0 * (sc.desired_features - st.features)
    args = (system, cons, sc.q_init, st.law.J_r, st.B_r, sdot, opts.dt, 3, st.features)
    step = integrate_step(*args, track_rotation=True)
    want, q = np.zeros(3), sc.q_init
    h = opts.dt / 3
    for r in step.rows:
        want += interval_base_rotation(sc.robot, q[7:], r.q[7:], r.v[6:], r.v_end[6:], h)
        q = r.q
    assert float(np.linalg.norm(want)) > 1e-16
    assert np.array_equal(step.rotation, want)
    assert integrate_step(*args).rotation is None
    assert integrate_step(*args, integrator="euler", track_rotation=True).rotation is None


def test_drift_step_share_is_checked_and_on_by_default():
    assert PlannerOptions().drift_step_share == 0.0  # paper: off
    assert PlannerOptions.from_preset("default").drift_step_share > 0
    for bad in (-0.01, float("inf"), float("nan"), "0.01"):
        with pytest.raises(OptionsError, match="drift_step_share"):
            PlannerOptions(drift_step_share=bad)


@pytest.fixture(scope="module")
def roll90(tmp_path_factory):
    """hard/roll90-both seed 0, the default preset with the refinement capped at the search's
    2 substeps (so the estimate is the search's own), with the speed control and without it."""
    sc = load_scenario("hard/roll90-both")
    base = replace(sc.options, drift_max_substeps=sc.options.substeps)
    out = {}
    for name, share in (("on", base.drift_step_share), ("off", 0.0)):
        opts = replace(base, drift_step_share=share)
        res = ImageSpaceRRT(sc.system(), opts).plan(sc.q_init, sc.desired_features, seed=0)
        out[name] = (res, opts)
    on, opts = out["on"]
    path = write_plan(
        tmp_path_factory.mktemp("speed") / "on.npz", on, sc.robot, sc.mounts, opts, sc.data
    )
    return out, verify_plan(read_plan(path))


def test_the_speed_control_keeps_roll90_within_the_drift_tolerance_without_a_replay(roll90):
    """Without it the search's path is estimated 6.0e-10 rad (its first ~50 chain edges turn
    the base the same way) above the 5e-10 tolerance, so the default refinement would replay
    all ~274 edges at 3 substeps (5,096 of 8,492 law evaluations); with it the slowed edges
    keep the estimate under the tolerance at a few more evaluations than the search alone."""
    out, verdict = roll90
    on, opts = out["on"]
    off, _ = out["off"]
    tol = opts.drift_tolerance
    assert off.outcome.status == on.outcome.status == "success"
    assert off.stats.estimated_drift_rad > tol
    assert on.stats.estimated_drift_rad <= tol
    assert on.stats.refined_substeps == off.stats.refined_substeps == 0
    assert on.stats.law_evaluations < 1.1 * off.stats.law_evaluations
    assert verdict.passed, [c for c in verdict.checks if not c.passed]
    executed = next(c.value for c in verdict.checks if c.name == "executed_attitude_drift")
    assert executed <= tol * 1.01
