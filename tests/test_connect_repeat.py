"""Option ``connect_repeat_radius`` (planner/chains.py): a connect chain that would repeat an
unsuccessful one (its node within the radius, in joint angles, of a node of such a chain of the
same mode) is not run, so the iterations go to random extensions (hard/depth-opposite)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from reactionless.errors import OptionsError
from reactionless.planner import ImageSpaceRRT, PlannerOptions
from reactionless.planner.chains import ChainMemory
from reactionless.scenario import load_scenario


def test_memory_matches_within_the_radius_per_mode_and_only_when_on():
    mem = ChainMemory(0.05, 3)
    q = np.array([[9.0, 1.0, 0.0, 0.0, 0.0], [9.0, 1.0, 0.1, 0.0, 0.0]])  # 2 + 3 joints
    assert not mem.repeats(q[0], "filter")  # nothing remembered yet
    mem.record(q, "filter")
    assert mem.size("filter") == 2
    # only the last n entries (the joint angles) count; the base part differs freely
    assert mem.repeats(np.array([0.0, 0.0, 0.04, 0.0, 0.0]), "filter")
    assert mem.repeats(np.array([0.0, 0.0, 0.1, 0.03, -0.03]), "filter")  # 0.042 from row 2
    assert not mem.repeats(np.array([0.0, 0.0, 0.05, 0.0, 0.05]), "filter")  # 0.0707 from both
    assert not mem.repeats(np.array([0.0, 0.0, 0.2, 0.0, 0.0]), "filter")
    assert not mem.repeats(q[0], "scale")  # another mode: another flow
    for _ in range(40):  # the buffer grows
        mem.record(q + 1.0, "filter")
    assert mem.size("filter") == 82 and mem.repeats(q[1], "filter")
    off = ChainMemory(0.0, 3)
    off.record(q, "filter")
    assert off.size("filter") == 0 and not off.repeats(q[0], "filter")


def test_option_is_validated_on_in_default_and_off_in_paper():
    assert PlannerOptions.from_preset("default").connect_repeat_radius == 0.05
    assert PlannerOptions.from_preset("paper").connect_repeat_radius == 0.0
    assert PlannerOptions(connect_repeat_radius=0.05).connect_repeat_radius == 0.05
    for bad in (-0.1, float("inf"), float("nan"), "0.1", True):
        with pytest.raises(OptionsError, match="connect_repeat_radius"):
            PlannerOptions(connect_repeat_radius=bad)  # type: ignore[arg-type]


def _chain_steps(monkeypatch, opts, sc, seed):
    """Plan and return the steps of every connect chain: (mode, used) per call."""
    calls = []
    original = ImageSpaceRRT._connect

    def spy(self, tree, node, d, z_d, S, rej, steps, mode="filter"):
        out = original(self, tree, node, d, z_d, S, rej, steps, mode)
        calls.append((mode, out[2]))
        return out

    monkeypatch.setattr(ImageSpaceRRT, "_connect", spy)
    res = ImageSpaceRRT(sc.system(), opts).plan(sc.q_init, sc.desired_features, seed=seed)
    return res, calls


def test_chains_that_would_repeat_a_failed_one_are_not_run(monkeypatch):
    """depth-opposite seed 1 (default preset): the first new node's speed-bounded chain runs
    ~290 steps to arm 1's roll-joint limit ~19 px from the goal; without the rule the next new
    node (near the root) runs the same chain again, with it that chain is not started and the
    iterations go to random extensions (500 iterations: 2 random extensions without the rule,
    30 with it)."""
    sc = load_scenario("hard/depth-opposite")
    opts = replace(sc.options, max_iterations=500, settle=False, connect_repeat_radius=0.0)
    off, calls_off = _chain_steps(monkeypatch, opts, sc, 1)
    on, calls_on = _chain_steps(monkeypatch, replace(opts, connect_repeat_radius=0.05), sc, 1)
    assert off.outcome.status == on.outcome.status == "failure"
    # the first pair of chains is the same (nothing remembered yet)
    assert calls_on[:2] == calls_off[:2] and calls_off[1][0] == "scale"
    assert calls_off[1][1] > 200
    # without the rule: a second long speed-bounded chain (it repeats the first)
    assert any(m == "scale" and n > 100 for m, n in calls_off[2:])
    # with it: no later speed-bounded chain repeats the first one (a filtered chain from a
    # new place gets to 15.6 px instead, measured), and far more random extensions are tried
    assert not any(m == "scale" and n > 100 for m, n in calls_on[2:]), calls_on
    random_on = on.stats.iterations - sum(n for _, n in calls_on)
    random_off = off.stats.iterations - sum(n for _, n in calls_off)
    assert random_on > 3 * random_off
    assert on.stats.best_distance < off.stats.best_distance
