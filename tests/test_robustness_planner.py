"""Planner failures are outcomes with a reason, budgets hold within one iteration, and nothing
non-finite ever enters the tree (the cause is counted instead)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from reactionless.errors import NumericalError
from reactionless.planner import ImageSpaceRRT
from reactionless.scenario import load_scenario

TREE_KEYS = ("tree_features", "tree_feature_velocities", "tree_q", "tree_mu")


@pytest.fixture(scope="module")
def sc():
    return load_scenario("symmetric")


def never_arrives(sc, **kw):
    """Options under which the planner explores until a budget (no goal bias, tiny radius)."""
    return replace(sc.options, radius=1e-9, goal_bias_period=10**6, **kw)


def assert_finite_tree(res) -> None:
    for k in TREE_KEYS:
        assert np.all(np.isfinite(res.tree[k])), k
    assert np.all(np.isfinite(res.trajectory.q)) and np.all(np.isfinite(res.trajectory.v))


def test_iteration_budget_is_exact(sc):
    opts = never_arrives(sc, max_iterations=57)
    res = ImageSpaceRRT(sc.system(), opts).plan(sc.q_init, sc.desired_features, seed=1)
    assert res.outcome.status == "failure"
    assert res.outcome.reason == "iteration budget exhausted (57 iterations)"
    assert res.stats.iterations == 57
    assert_finite_tree(res)


def test_time_budget_holds_within_one_iteration(sc, monkeypatch):
    """A clock that jumps past the budget after the 7th iteration (counted by the stop
    callback, called once per iteration): the loop ends within one iteration of it. No wall
    time is measured, so a loaded machine cannot make this fail."""
    import types

    import reactionless.planner.rrt as rrt

    calls = {"n": 0}

    def count() -> bool:
        calls["n"] += 1
        return False

    clock = types.SimpleNamespace(perf_counter=lambda: 1000.0 if calls["n"] >= 7 else 0.0)
    monkeypatch.setattr(rrt, "time", clock)
    opts = never_arrives(sc, max_iterations=10**9, time_limit=0.3)
    res = ImageSpaceRRT(sc.system(), opts).plan(
        sc.q_init, sc.desired_features, seed=2, should_stop=count
    )
    assert res.outcome.status == "failure"
    assert res.outcome.reason == "time budget exhausted (0.3 s)"
    assert 7 <= res.stats.iterations <= 8
    assert_finite_tree(res)


def test_stop_request_is_an_interrupted_outcome_with_the_partial(sc):
    calls = {"n": 0}

    def stop() -> bool:
        calls["n"] += 1
        return calls["n"] > 40

    opts = never_arrives(sc)
    res = ImageSpaceRRT(sc.system(), opts).plan(
        sc.q_init, sc.desired_features, seed=3, should_stop=stop
    )
    assert res.outcome.status == "interrupted"
    assert res.outcome.reason == "interrupted after 40 iterations"
    assert res.stats.iterations == 40 and len(res.trajectory) >= 1


def test_invalid_start_is_a_failure_with_a_reason(sc):
    q = sc.q_init.copy()
    q[7] = 4.0  # outside [-pi, pi]
    res = ImageSpaceRRT(sc.system(), sc.options).plan(q, sc.desired_features)
    assert res.outcome.status == "failure"
    assert res.outcome.reason.startswith("invalid start: joint limit")
    q = sc.q_init.copy()
    q[8] = np.nan
    res = ImageSpaceRRT(sc.system(), sc.options).plan(q, sc.desired_features)
    assert res.outcome.status == "failure" and res.outcome.reason.startswith("invalid start")


def test_invalid_goal_is_a_failure_with_a_reason(sc):
    s_d = sc.desired_features.copy()
    s_d[1] = np.inf
    res = ImageSpaceRRT(sc.system(), sc.options).plan(sc.q_init, s_d)
    assert res.outcome.status == "failure"
    assert res.outcome.reason.startswith("invalid goal")
    assert_finite_tree(res)


class Flaky:
    """A system whose evaluation breaks down numerically every few calls, as a singular model
    or an overflow would: raising, or returning non-finite features."""

    def __init__(self, system, mode: str, every: int = 7):
        self._system, self.mode, self.every, self.calls = system, mode, every, 0

    def __getattr__(self, name):
        return getattr(self._system, name)

    def evaluate(self, q, reference=None):
        st = self._system.evaluate(q, reference)
        self.calls += 1
        if self.calls > 1 and self.calls % self.every == 0:
            if self.mode == "raise":
                raise NumericalError("pseudo-inverse of a matrix with non-finite entries")
            object.__setattr__(st, "features", np.full_like(st.features, np.nan))
        return st


@pytest.mark.parametrize("mode", ["raise", "nan"])
def test_numerical_breakdown_is_counted_and_kept_out_of_the_tree(sc, mode):
    system = Flaky(sc.system(), mode)
    res = ImageSpaceRRT(system, never_arrives(sc, max_iterations=120)).plan(
        sc.q_init, sc.desired_features, seed=4
    )
    assert res.outcome.status == "failure"
    assert res.stats.rejections["numerical"] > 0
    assert_finite_tree(res)


def test_non_finite_integration_is_counted_not_raised(sc):
    """A configuration that integrates to NaN is rejected as 'numerical', never raised."""
    system = sc.system()
    robot = system.robot
    calls = {"n": 0}
    integrate = robot.integrate

    def broken(q, v, dt):
        calls["n"] += 1
        out = integrate(q, v, dt)
        if calls["n"] % 5 == 0:
            out = out.copy()
            out[0] = np.nan
        return out

    robot.integrate = broken
    try:
        res = ImageSpaceRRT(system, never_arrives(sc, max_iterations=60)).plan(
            sc.q_init, sc.desired_features, seed=5
        )
    finally:
        del robot.integrate
    assert res.stats.rejections["numerical"] > 0
    assert_finite_tree(res)


def test_budget_is_checked_before_work(sc):
    """A budget already spent ends the run at once (no extension is attempted)."""
    res = ImageSpaceRRT(sc.system(), never_arrives(sc, time_limit=1e-9)).plan(
        sc.q_init, sc.desired_features
    )
    assert res.outcome.status == "failure" and res.stats.iterations == 0
    assert res.stats.nodes == 1 and not any(res.stats.rejections.values())


# -- the budget inside connect chains and settling (issue 13) ------------------------------------
@pytest.fixture(scope="module")
def chained(sc):
    """The symmetric goal with the default preset's greedy connect (chains of up to 500
    extensions from every new node), no wall-time budget: iterations decide."""
    return replace(sc.options, connect_steps=500, time_limit=1e6, settle=False)


def test_connect_chain_stops_when_the_stop_callback_fires(sc, chained):
    """``should_stop`` is asked before every extension of a connect chain, not only once per
    iteration: stopping on the 6th call ends the run after at most 5 extensions (the first
    iteration's chain alone runs hundreds of steps otherwise)."""
    calls = {"n": 0}

    def stop() -> bool:
        calls["n"] += 1
        return calls["n"] >= 6

    res = ImageSpaceRRT(sc.system(), chained).plan(
        sc.q_init, sc.desired_features, seed=0, should_stop=stop
    )
    assert res.outcome.status == "interrupted", res.outcome
    assert 1 <= res.stats.iterations <= 5 and calls["n"] == 6  # asked no more after it fired
    assert res.outcome.reason == f"interrupted after {res.stats.iterations} iterations"


def test_connect_chain_honours_the_time_budget(sc, chained, monkeypatch):
    """A fake clock that advances 10 ms per reading and a 0.1 s budget: the run ends within
    a few extensions of the budget even though a connect chain is under way (no wall time is
    measured, so a loaded machine cannot make this fail)."""
    import types

    import reactionless.planner.rrt as rrt

    now = {"t": 0.0}

    def tick() -> float:
        now["t"] += 0.01
        return now["t"]

    monkeypatch.setattr(rrt, "time", types.SimpleNamespace(perf_counter=tick))
    res = ImageSpaceRRT(sc.system(), replace(chained, time_limit=0.1)).plan(
        sc.q_init, sc.desired_features, seed=0
    )
    assert res.outcome.status == "failure", res.outcome
    assert res.outcome.reason == "time budget exhausted (0.1 s)"
    assert 1 <= res.stats.iterations <= 10


def test_unlimited_budget_checks_change_no_plan(sc, chained):
    """Checking the budget inside chains changes nothing until it is hit: the same plan, bit
    for bit, with a stop callback that never fires and with none."""
    opts = replace(chained, max_iterations=200, settle=True)
    a = ImageSpaceRRT(sc.system(), opts).plan(sc.q_init, sc.desired_features, seed=3)
    b = ImageSpaceRRT(sc.system(), opts).plan(
        sc.q_init, sc.desired_features, seed=3, should_stop=lambda: False
    )
    assert a.outcome == b.outcome and a.stats.iterations == b.stats.iterations
    for k in ("q", "v", "features", "feature_velocities", "mu"):
        assert np.array_equal(getattr(a.trajectory, k), getattr(b.trajectory, k))
    for k in a.tree:
        assert np.array_equal(a.tree[k], b.tree[k])
