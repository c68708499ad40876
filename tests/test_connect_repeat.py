"""Option ``connect_repeat_radius`` (planner/chains.py): a connect chain that would repeat an
unsuccessful one (its node within the radius, in joint angles, of a node of such a chain of the
same mode) is not run, so the iterations go to random extensions (hard/depth-opposite)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from reactionless.errors import OptionsError
from reactionless.planner import ImageSpaceRRT, PlannerOptions
from reactionless.planner.chains import STALL_WINDOW, ChainMemory, ChainProgress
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


_CONNECT = ImageSpaceRRT._connect


def _chain_steps(monkeypatch, opts, sc, seed):
    """Plan and return the steps of every connect chain: (mode, used) per call."""
    calls = []
    original = _CONNECT  # not the spy of an earlier call in the same test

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
    30 with it). Without ``connect_stall`` (which stops the filtered chain that creeps
    against the mu wall and so changes the iterations left to random extensions) and without
    ``connect_handover`` (with it the first pair of chains reaches the goal)."""
    sc = load_scenario("hard/depth-opposite")
    opts = replace(
        sc.options,
        max_iterations=500,
        settle=False,
        connect_repeat_radius=0.0,
        connect_stall=0.0,
        connect_handover=False,  # which avoids the long speed-bounded chain
    )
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


# -- option connect_stall (planner/chains.py, ChainProgress) ---------------------------------------
def test_a_chain_stalls_when_its_last_window_gained_less_than_the_share():
    p = ChainProgress(0.01, 100.0)
    steps = [100.0 - 0.5 * k for k in range(1, 30)]  # 5 px per 10 steps at ~90 px: 5.5 %
    assert not any(p.stalled(x) for x in steps)
    p = ChainProgress(0.01, 20.0)
    crawl = [20.0 - 0.015 * k for k in range(1, 30)]  # 0.15 px per 10 steps at ~19.8 px: 0.76 %
    flags = [p.stalled(x) for x in crawl]
    assert flags.index(True) == STALL_WINDOW - 1  # as soon as the window is full
    off = ChainProgress(0.0, 20.0)
    assert not any(off.stalled(x) for x in crawl)


def test_connect_stall_is_validated_on_in_default_and_off_in_paper():
    assert PlannerOptions.from_preset("default").connect_stall == 0.01
    assert PlannerOptions.from_preset("paper").connect_stall == 0.0
    for bad in (-0.1, 1.0, float("nan"), "0.1", True):
        with pytest.raises(OptionsError, match="connect_stall"):
            PlannerOptions(connect_stall=bad)  # type: ignore[arg-type]


def test_a_chain_creeping_against_the_mu_wall_is_stopped(monkeypatch):
    """depth-opposite seed 1 (default preset): a filtered chain from node 351 gets 145 -> 16.5
    px in 60 steps and then creeps to 15.565 px in the 440 steps left of its 500 while ``mu``
    falls to ``mu_min``; stopped once it stalls (86 steps), the iterations go to random
    extensions and a chain from a new node reaches the goal radius at iteration 559 (973
    iterations without the rule). Without ``connect_handover``, which reaches the goal first."""
    sc = load_scenario("hard/depth-opposite")
    opts = replace(sc.options, max_iterations=700, settle=False, connect_handover=False)
    assert opts.connect_stall == 0.01
    on, calls_on = _chain_steps(monkeypatch, opts, sc, 1)
    off, calls_off = _chain_steps(monkeypatch, replace(opts, connect_stall=0.0), sc, 1)
    assert any(m == "filter" and n > 300 for m, n in calls_off)  # to the budget
    assert max(n for m, n in calls_on if m == "filter") < 150
    assert on.outcome.status == "success" and on.stats.iterations < 600
    assert off.outcome.status == "failure"


# -- option connect_handover (planner/rrt.py) -----------------------------------------------------
def _chain_starts(monkeypatch, opts, sc, seed):
    """Plan and return every connect chain as (mode, start node, steps used, last node)."""
    calls = []
    original = _CONNECT

    def spy(self, tree, node, d, z_d, S, rej, steps, mode="filter"):
        out = original(self, tree, node, d, z_d, S, rej, steps, mode)
        calls.append((mode, node, out[2], out[0]))
        return out

    monkeypatch.setattr(ImageSpaceRRT, "_connect", spy)
    res = ImageSpaceRRT(sc.system(), opts).plan(sc.q_init, sc.desired_features, seed=seed)
    return res, calls


def test_connect_handover_is_validated_on_in_default_and_off_in_paper():
    assert PlannerOptions.from_preset("default").connect_handover is True
    assert PlannerOptions.from_preset("paper").connect_handover is False
    for bad in (1, "true", None):
        with pytest.raises(OptionsError, match="connect_handover"):
            PlannerOptions(connect_handover=bad)  # type: ignore[arg-type]


def test_the_speed_bounded_chain_continues_from_where_the_filtered_one_stopped(monkeypatch):
    """depth-opposite seed 0 (default preset): the first node's filtered chain stops gaining 38
    px from the goal after 33 steps; the speed-bounded chain from there reaches the radius in
    ~155 steps (iteration 188). From the first node instead it turns arm 1's roll joint
    3.1 rad into its limit (288 steps) and stops 20 px away."""
    sc = load_scenario("hard/depth-opposite")
    opts = replace(sc.options, max_iterations=400, settle=False)
    assert opts.connect_handover
    on, calls_on = _chain_starts(monkeypatch, opts, sc, 0)
    off, calls_off = _chain_starts(monkeypatch, replace(opts, connect_handover=False), sc, 0)
    (m1, start, n1, end), (m2, start2, _, _) = calls_on[:2]
    assert (m1, m2) == ("filter", "scale") and 20 < n1 < 50
    assert start2 == end != start  # the filtered chain's last node
    assert on.outcome.status == "success" and on.stats.iterations < 250
    assert calls_off[:1] == calls_on[:1] and calls_off[1][:2] == ("scale", start)
    assert calls_off[1][2] > 250 and off.stats.best_distance > 1.0  # the roll-joint limit


def test_after_a_rejected_step_the_speed_bounded_chain_starts_at_the_chain_start(monkeypatch):
    """border-both seed 0: the first filtered chain ends at a rejected step (the drift check)
    67 px from the goal; from its end the speed-bounded chain would meet the same constraint
    (it stalls 10 steps later: 112 more evaluations to the goal), so it starts at the start."""
    sc = load_scenario("hard/border-both")
    opts = replace(sc.options, max_iterations=60, settle=False)
    res, calls = _chain_starts(monkeypatch, opts, sc, 0)
    (m1, start, n1, end), (m2, start2, _, _) = calls[:2]
    assert (m1, m2) == ("filter", "scale") and n1 > 20 and end != start
    assert start2 == start and res.stats.rejections["drift"] >= 1
