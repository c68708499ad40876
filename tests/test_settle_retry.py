"""Option ``settle_retries`` (planner/goals.py): a goal node whose settling stops early at a
constraint is discarded and the search goes on (hard/depth-opposite seeds 7 and 11 reached the
radius on a branch whose settling ends at arm 1's roll-joint limit); its nodes are never
parents again, and when the budget runs out the attempt is still the result (``unsettled``)."""

from __future__ import annotations

from dataclasses import replace
from types import SimpleNamespace

import numpy as np
import pytest

from reactionless.errors import OptionsError
from reactionless.planner import ImageSpaceRRT, PlannerOptions
from reactionless.planner.chains import ChainMemory
from reactionless.planner.criteria import ParentSelector
from reactionless.planner.goals import SettleRetry, retryable
from reactionless.planner.tree import Tree
from reactionless.scenario import load_scenario

NOTE = "settling stopped by the joint limit constraint"
_SETTLE, _SELECT = ImageSpaceRRT._settle, ParentSelector.select  # before any monkeypatch


def test_option_is_validated_on_in_default_and_off_in_paper():
    assert PlannerOptions.from_preset("paper").settle_retries == 0
    assert PlannerOptions.from_preset("default").settle_retries == 3
    for bad in (-1, 1.5, "2", True, float("nan")):
        with pytest.raises(OptionsError, match="settle_retries"):
            PlannerOptions(settle_retries=bad)  # type: ignore[arg-type]


def test_only_constraint_and_step_limit_stops_are_retried():
    assert retryable(NOTE) and retryable("settling stopped by the singularity constraint")
    assert retryable("settling step limit")
    for note in ("", "settling cut by the time budget", "settling interrupted"):
        assert not retryable(note)


def test_a_discarded_attempt_is_excluded_remembered_and_its_steps_taken_back():
    tree = Tree(2, 3, 2)
    for i in range(5):  # a chain 0 - 1 - 2 - 3 - 4; this iteration began at node 2
        tree.add(i - 1, np.array([5.0 - i, 0.0]), np.zeros(2), np.full(3, 0.1 * i), *_maps())
    rrt = SimpleNamespace(_z_d=np.zeros(2), _chains=ChainMemory(0.05, 2))
    retry, counters = SettleRetry(1), {"settle": 2}
    assert retry.exclude(tree, None) is None  # nothing discarded: the selection as before
    assert not retry.ends(rrt, tree, 2, 3, (4, NOTE), counters, 17)
    assert counters["settle"] == 0 and retry.left == 0
    np.testing.assert_array_equal(retry.exclude(tree, None), [0, 0, 1, 1, 1])
    goal_mask = np.array([1, 0, 0, 0, 0, 0], dtype=bool)  # the goal-extension limit
    np.testing.assert_array_equal(retry.exclude(tree, goal_mask), [1, 0, 1, 1, 1, 0])
    assert not goal_mask[2:].any()  # the caller's mask is not changed
    assert rrt._chains.size("filter") == rrt._chains.size("scale") == 3
    assert rrt._chains.repeats(np.full(3, 0.3), "scale")
    assert retry.restore(counters) == (3, 4, NOTE, 17) and counters["settle"] == 2
    # no retries left, or a stop at the budget: the search ends
    assert retry.ends(rrt, tree, 2, 3, (4, NOTE), counters, 18)
    assert SettleRetry(2).ends(rrt, tree, 2, 3, (4, "settling interrupted"), counters, 18)


def _maps():
    return np.zeros((2, 2)), np.zeros((6, 2)), 1.0


def _plan(monkeypatch, opts, fail: int):
    """Plan hard/roll15-one-orientation seed 0 with the first ``fail`` settlings reported as
    stopped by the joint limit (each settles for real first: its nodes are in the tree).
    Returns the result, the tree and the attempts: (goal node, last node, tree size before)."""
    sc = load_scenario("hard/roll15-one-orientation")
    attempts = []
    original = _SETTLE

    def spy(self, tree, node, z_d, S, counters):
        size = tree.size
        last, note = original(self, tree, node, z_d, S, counters)
        attempts.append((node, last, size, counters["settle"]))
        return (last, NOTE) if len(attempts) <= fail else (last, note)

    monkeypatch.setattr(ImageSpaceRRT, "_settle", spy)
    select = _SELECT

    def selected(self, tree, n, z_r, cos_alpha, exclude=None):  # never a discarded node
        choice = select(self, tree, n, z_r, cos_alpha, exclude)
        for goal, last, size, _ in attempts[:fail]:
            dead = [goal, *range(size, last + 1)]
            assert exclude is not None and exclude[dead].all()
            assert choice.node not in dead
        return choice

    monkeypatch.setattr(ParentSelector, "select", selected)
    planner = ImageSpaceRRT(sc.system(), opts)
    res = planner.plan(sc.q_init, sc.desired_features, seed=0)
    return res, attempts


def test_a_goal_whose_settling_fails_is_discarded_and_the_search_goes_on(monkeypatch):
    sc = load_scenario("hard/roll15-one-orientation")
    opts = replace(sc.options, max_iterations=1500)
    assert opts.settle_retries == 3
    # without retries the first attempt is the result
    off, tried_off = _plan(monkeypatch, replace(opts, settle_retries=0), fail=1)
    assert off.outcome.status == "unsettled" and len(tried_off) == 1
    on, tried = _plan(monkeypatch, opts, fail=1)
    assert on.outcome.status == "success" and len(tried) == 2, on.outcome
    (goal1, last1, size1, _), (goal2, last2, size2, steps2) = tried
    assert goal2 > last1 and on.stats.iterations > off.stats.iterations
    # the discarded attempt's nodes (this iteration's way to the goal, and its settling) are
    # never parents again, and the plan does not pass through them
    parent = on.tree["tree_parent"]
    dead = set(range(size1, last1 + 1)) | {goal1}
    later = np.arange(last1 + 1, len(parent))
    assert not dead & set(parent[later].tolist())
    path = [last2]
    while parent[path[-1]] >= 0:
        path.append(int(parent[path[-1]]))
    assert not dead & set(path)
    # the plan's settling steps are the second attempt's alone (the trajectory's settle_from)
    assert on.stats.settle_steps == steps2 == last2 - size2 + 1 > 0
    assert on.trajectory.settle_from == len(on.trajectory.q) - steps2 * opts.substeps


def test_the_discarded_attempt_is_the_result_when_the_budget_runs_out(monkeypatch):
    sc = load_scenario("hard/roll15-one-orientation")
    opts = replace(sc.options, max_iterations=1500)
    _, tried = _plan(monkeypatch, opts, fail=99)
    assert len(tried) == 4  # three discarded, the fourth is the result (no retries left)
    first = _plan(monkeypatch, replace(opts, settle_retries=0), fail=99)[0]
    it1 = first.stats.iterations
    res, tried = _plan(monkeypatch, replace(opts, max_iterations=it1 + 1), fail=99)
    assert len(tried) == 1
    assert res.outcome.status == "unsettled" and f"after {it1} iterations" in res.outcome.reason
    assert res.stats.settle_steps == first.stats.settle_steps == tried[0][3]
    np.testing.assert_array_equal(res.trajectory.q[-1], first.trajectory.q[-1])
