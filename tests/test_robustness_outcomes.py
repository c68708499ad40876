"""Outcomes that are not plain successes: a goal reached without coming to rest is
``unsettled`` (exit 1), a stop asked for during settling is ``interrupted``, and the direct servo
keeps the sample that broke a constraint (result, plan file, figures)."""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest

from reactionless.cli import main
from reactionless.planfile import PlanFile, read_plan, write_plan
from reactionless.planner import DirectServo, ImageSpaceRRT, Outcome
from reactionless.scenario import load_scenario, scenario_text


@pytest.fixture(scope="module")
def sc():
    """The symmetric scenario without its wall-time budget: iterations decide, so a loaded
    machine cannot turn a success into a time-budget failure."""
    sc = load_scenario("symmetric")
    return replace(sc, options=replace(sc.options, time_limit=1e6))


@pytest.fixture(scope="module")
def settled(sc):
    res = ImageSpaceRRT(sc.system(), sc.options).plan(sc.q_init, sc.desired_features, seed=0)
    assert res.outcome.status == "success" and res.stats.settle_steps > 1
    return res


def test_goal_reached_outcome_names_an_unfinished_settling():
    assert Outcome.goal_reached(12) == Outcome(
        "success", "reached the goal radius after 12 iterations"
    )
    for note in (
        "settling step limit",
        "settling cut by the time budget",
        "settling stopped by the field of view constraint",
    ):
        out = Outcome.goal_reached(12, note)
        assert out.status == "unsettled" and not out.success and out.reason.endswith(note)
    assert Outcome.goal_reached(12, "settling interrupted").status == "interrupted"


def test_settling_cut_short_is_unsettled_not_success(sc, settled):
    opts = replace(sc.options, settle_max_steps=1)
    res = ImageSpaceRRT(sc.system(), opts).plan(sc.q_init, sc.desired_features, seed=0)
    assert res.outcome.status == "unsettled", res.outcome
    assert not res.success
    assert res.outcome.reason.endswith("; settling step limit")
    assert res.stats.settle_steps == 1
    # the same tree up to the goal: the goal was reached at the same iteration
    assert res.stats.iterations == settled.stats.iterations


def test_stop_during_settling_is_interrupted(sc, settled):
    # should_stop is called once per planning iteration, then once per settling step
    calls = iter(range(10**6))
    goal_at = settled.stats.iterations
    res = ImageSpaceRRT(sc.system(), sc.options).plan(
        sc.q_init, sc.desired_features, seed=0, should_stop=lambda: next(calls) >= goal_at + 1
    )
    assert res.outcome.status == "interrupted", res.outcome
    assert res.outcome.reason.endswith("; settling interrupted")
    assert 0 < res.stats.settle_steps < settled.stats.settle_steps


def test_unsettled_plan_file_reads_back_and_the_cli_exits_1(sc, tmp_path, capsys):
    opts = replace(sc.options, settle_max_steps=1)
    res = ImageSpaceRRT(sc.system(), opts).plan(sc.q_init, sc.desired_features, seed=0)
    path = write_plan(tmp_path / "u.npz", res, sc.robot, sc.mounts, opts, sc.data)
    assert read_plan(path).meta["outcome"]["status"] == "unsettled"
    text = scenario_text("symmetric")[0].replace(
        "[planner]", "[planner]\nsettle_max_steps = 1\ntime_limit = 1e6"
    )
    (tmp_path / "u.toml").write_text(text)
    code = main(
        [
            "plan",
            "--scenario",
            str(tmp_path / "u.toml"),
            "--out",
            str(tmp_path / "cli.npz"),
            "--json",
        ]
    )
    assert code == 1
    assert json.loads(capsys.readouterr().out)["status"] == "unsettled"
    assert main(["verify", str(tmp_path / "cli.npz")]) == 1
    out = capsys.readouterr().out
    assert any(line.startswith("outcome") and "FAIL" in line for line in out.splitlines())


# -- the direct servo's violating sample -------------------------------------------------------
@pytest.fixture(scope="module")
def edge():
    sc = load_scenario("edge-of-view")
    res = DirectServo(sc.system(), sc.options).run(sc.q_init, sc.desired_features)
    assert res.outcome.status == "failure" and "field of view" in res.outcome.reason
    return sc, res


def test_direct_servo_keeps_the_violating_sample(edge):
    sc, res = edge
    v = res.violation
    assert v is not None and v.constraint == "field_of_view"
    tr = res.trajectory
    assert v.time == pytest.approx(tr.time[-1] + tr.dt)
    system = sc.system()
    constraints = DirectServo(system, sc.options).constraints
    # the stored sample does break the constraint, the last kept one does not
    assert constraints.check(system.evaluate(v.q)) == "field_of_view"
    assert constraints.check(system.evaluate(tr.q[-1])) is None
    np.testing.assert_array_equal(v.features, system.features(v.q))
    # one step of the held law from the last kept sample
    assert 0 < np.abs(v.q - tr.q[-1]).max() < 0.1


def test_violating_sample_survives_the_plan_file(edge, tmp_path):
    sc, res = edge
    path = write_plan(tmp_path / "s.npz", res, sc.robot, sc.mounts, sc.options, sc.data)
    v = read_plan(path).violation()
    assert v is not None and v["constraint"] == "field_of_view"
    assert v["time"] == res.violation.time
    np.testing.assert_array_equal(v["q"], res.violation.q)
    np.testing.assert_array_equal(v["features"], res.violation.features)
    assert PlanFile.from_result(res, sc.robot, sc.mounts, sc.options).violation() is not None


def test_figures_mark_the_violating_sample(edge, tmp_path):
    from reactionless.figures import draw_figures

    sc, res = edge
    plan = PlanFile.from_result(res, sc.robot, sc.mounts, sc.options)
    unmarked = PlanFile(
        plan.path, plan.arrays, {k: v for k, v in plan.meta.items() if k != "violation"}
    )
    a = draw_figures(plan, tmp_path / "a")
    b = draw_figures(unmarked, tmp_path / "b")
    differ = {p.name for p, q in zip(a, b, strict=True) if p.read_bytes() != q.read_bytes()}
    assert {"fig4a_camera1.png", "fig4b_camera2.png"} <= differ
    assert "fig3_robot.png" not in differ
