"""Error control on the plan's continuous representation (planner option ``drift_tolerance``,
planner/refine.py): the estimate of the base rotation the cubic Hermite executes, against
verify's re-simulation, and the refinement that replays a path with more substeps."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pinocchio as pin
import pytest

from reactionless.errors import OptionsError
from reactionless.execute import simulate_execution
from reactionless.planfile import read_plan, write_plan
from reactionless.planner import DirectServo, ImageSpaceRRT, PlannerOptions, Step
from reactionless.planner.refine import next_substeps, path_drift
from reactionless.robot.hermite import interval_base_rotation, interval_base_rotations
from reactionless.scenario import load_scenario
from reactionless.verify import verify_plan


@pytest.fixture(scope="module")
def symmetric():
    return load_scenario("symmetric")


def _executed(verdict) -> float:
    return next(c.value for c in verdict.checks if c.name == "executed_attitude_drift")


def test_interval_estimate_matches_the_resimulated_rotation_of_each_interval(symmetric, tmp_path):
    """Each interval's Gauss-Lobatto estimate against the Magnus re-simulation of that interval
    alone (base reset to identity), on a direct-servo RK4 trajectory at gain 2 whose first
    intervals rotate the base by 1e-15-2e-12 rad (far above the ~1e-17 round-off);
    and the path estimate against verify's executed drift of the written file."""
    sc = symmetric
    opts = replace(sc.options, gain=2.0)
    res = DirectServo(sc.system(), opts).run(sc.q_init, sc.desired_features)
    tr, robot = res.trajectory, sc.robot
    th, r0, r1, dt = tr.joint_positions, tr.joint_velocities, tr.joint_velocities_end, tr.dt
    d = interval_base_rotations(robot, th, r0, r1, dt)
    assert np.all(d[0] == 0.0)
    sims = []
    for i in range(1, len(tr)):
        q0 = tr.q[i - 1].copy()
        q0[:7] = [0, 0, 0, 0, 0, 0, 1]
        ex = simulate_execution(
            robot, q0, r0[i - 1 : i + 1], dt, 16, th[i - 1 : i + 1], r1[i - 1 : i + 1]
        )
        sims.append(pin.log3(pin.Quaternion(ex.q[-1][3:7]).toRotationMatrix()))
    sim = np.array(sims)
    big = np.linalg.norm(sim, axis=1) > 1e-15  # round-off: ~1e-17 per interval
    assert big.sum() >= 5, np.linalg.norm(sim, axis=1).max()
    rel = np.linalg.norm(d[1:] - sim, axis=1)[big] / np.linalg.norm(sim, axis=1)[big]
    assert rel.max() < 1e-3, rel.max()  # measured 2e-5
    # the path estimate is what verify reports (the largest rotation from the start)
    path = write_plan(tmp_path / "servo.npz", res, robot, sc.mounts, opts)
    v = _executed(verify_plan(read_plan(path)))
    assert path_drift(robot, tr) == pytest.approx(v, rel=1e-2)
    assert v > 1e-12


def test_the_estimate_misses_the_mid_interval_rotation_if_the_nodes_are_moved(symmetric):
    """The estimate reads the joint motion between the samples: halving every interval's end
    rate (a Hermite that bends more) changes it, as it changes the executed rotation."""
    sc = symmetric
    res = DirectServo(sc.system(), replace(sc.options, gain=2.0)).run(
        sc.q_init, sc.desired_features
    )
    tr = res.trajectory
    a = interval_base_rotations(
        sc.robot, tr.joint_positions, tr.joint_velocities, tr.joint_velocities_end, tr.dt
    )
    b = interval_base_rotations(
        sc.robot, tr.joint_positions, tr.joint_velocities, 0.5 * tr.joint_velocities_end, tr.dt
    )
    assert np.abs(b).max() > 100 * np.abs(a).max()


def test_drift_options_are_checked_and_on_by_default():
    o = PlannerOptions()
    assert o.drift_tolerance == 5e-10 and o.drift_max_substeps == 8
    assert PlannerOptions.from_preset("default").drift_tolerance == 5e-10
    for bad in (-1e-10, float("inf"), "1e-10"):
        with pytest.raises(OptionsError, match="drift_tolerance"):
            PlannerOptions(drift_tolerance=bad)
    for bad in (0, 2.0, -1):
        with pytest.raises(OptionsError, match="drift_max_substeps"):
            PlannerOptions(drift_max_substeps=bad)
    assert o.drift_refine_order == 0  # paper: doubling
    assert PlannerOptions.from_preset("default").drift_refine_order == 4
    assert PlannerOptions(drift_refine_order=1).drift_refine_order == 1
    for bad in (-1.0, 0.5, float("inf"), "4", True):
        with pytest.raises(OptionsError, match="drift_refine_order"):
            PlannerOptions(drift_refine_order=bad)


@pytest.fixture(scope="module")
def refined(symmetric, tmp_path_factory):
    """The default preset on the symmetric case (49 iterations, substeps 2, estimated drift
    ~3e-15 rad) planned with the refinement off, with a tolerance a quarter of that estimate,
    and with one no number of substeps can meet, doubling the substeps (``drift_refine_order =
    0``); and with the quarter tolerance and the substeps chosen from the estimate (``4``, the
    preset's); each written (all but the unmet one verified). The speed control from the
    estimate (``drift_step_share``, tests/test_drift_speed.py) is off: with these tolerances it
    would slow the search until no replay is needed."""
    sc = symmetric
    d = tmp_path_factory.mktemp("refine")
    out = {}
    base = PlannerOptions.from_preset(
        "default", drift_tolerance=0.0, drift_refine_order=0.0, drift_step_share=0.0
    )
    off = ImageSpaceRRT(sc.system(), base).plan(sc.q_init, sc.desired_features, seed=0)
    e0 = off.stats.estimated_drift_rad
    cases = (("off", 0.0, 8, 0), ("quarter", e0 / 4, 8, 0), ("unmet", 1e-30, 4, 0))
    for name, tol, top, order in (*cases, ("predicted", e0 / 4, 8, 4)):
        opts = replace(
            base, drift_tolerance=tol, drift_max_substeps=top, drift_refine_order=float(order)
        )
        res = (
            off
            if name == "off"
            else ImageSpaceRRT(sc.system(), opts).plan(sc.q_init, sc.desired_features, seed=0)
        )
        path = write_plan(d / f"{name}.npz", res, sc.robot, sc.mounts, opts, sc.data)
        verdict = verify_plan(read_plan(path)) if name != "unmet" else None
        out[name] = (res, read_plan(path), verdict, tol)
    return out


def test_refinement_replays_the_path_and_brings_the_executed_drift_under_the_tolerance(refined):
    off, _, v_off, _ = refined["off"]
    res, plan, v, tol = refined["quarter"]
    assert off.stats.refined_substeps == 0
    assert _executed(v_off) > tol  # the original path misses the tolerance ...
    assert res.stats.refined_substeps == 4  # ... 2 -> 4 substeps meets it
    assert res.stats.estimated_drift_rad <= tol
    assert _executed(v) <= tol * 1.01
    assert _executed(v) == pytest.approx(res.stats.estimated_drift_rad, rel=1e-2)
    assert v.passed, [c for c in v.checks if not c.passed]
    # the same tree, the same path, twice the samples; the replay's evaluations are counted
    assert res.stats.iterations == off.stats.iterations
    assert len(res.trajectory) - 1 == 2 * (len(off.trajectory) - 1)
    edges = (len(off.trajectory) - 1) // 2
    assert res.stats.law_evaluations >= off.stats.law_evaluations + 4 * 4 * edges
    # the file: uniform samples dt / 4 apart, the new stats recorded
    assert plan.meta["dt"] == pytest.approx(0.025)
    assert np.allclose(plan.arrays["time"], np.arange(plan.n_samples) * 0.025, atol=1e-15)
    assert plan.meta["stats"]["refined_substeps"] == 4
    assert plan.meta["stats"]["estimated_drift_rad"] == res.stats.estimated_drift_rad
    assert plan.meta["settle_from"] == len(res.trajectory) - 4 * res.stats.settle_steps
    assert np.array_equal(res.trajectory.q[0], off.trajectory.q[0])
    assert np.abs(res.trajectory.q[-1] - off.trajectory.q[-1]).max() < 1e-6


def test_substeps_chosen_from_the_estimate_meet_the_tolerance_with_fewer_evaluations(refined):
    """``drift_refine_order = 4``: the estimate shrinks as h^4, so a quarter tolerance needs
    ``ceil(2 (4 / 0.8)^(1/4)) = 3`` substeps, not doubling's 4; the replay meets it (verified)
    with 3/4 of doubling's replay evaluations."""
    off, _, _, _ = refined["off"]
    dbl = refined["quarter"][0]
    res, plan, v, tol = refined["predicted"]
    assert next_substeps(2, 2, 4.0, 1.0, 4.0, 8) == 3
    assert next_substeps(2, 2, 4.0, 1.0, 0.0, 8) == 4 and next_substeps(8, 8, 4.0, 1.0, 0.0, 8) == 0
    assert res.stats.refined_substeps == 3
    assert res.stats.estimated_drift_rad <= tol
    assert v.passed, [c for c in v.checks if not c.passed]
    assert _executed(v) == pytest.approx(res.stats.estimated_drift_rad, rel=1e-2)
    assert len(res.trajectory) - 1 == 3 * (len(off.trajectory) - 1) // 2
    assert plan.meta["dt"] == pytest.approx(0.1 / 3)
    replay = res.stats.law_evaluations - off.stats.law_evaluations
    replay_doubling = dbl.stats.law_evaluations - off.stats.law_evaluations
    assert replay < 0.8 * replay_doubling


def test_an_unmet_tolerance_keeps_the_best_path_and_says_so(refined):
    off, _, _, _ = refined["off"]
    res, plan, v, tol = refined["unmet"]
    assert res.outcome.status == "success" and v is None
    assert res.stats.refined_substeps == 4  # the largest allowed, the smallest estimate
    assert res.stats.estimated_drift_rad < off.stats.estimated_drift_rad
    assert "above drift_tolerance" in res.outcome.reason
    assert plan.meta["outcome"]["reason"] == res.outcome.reason


def test_the_refinement_is_off_at_zero_and_for_euler(symmetric):
    sc = symmetric
    opts = PlannerOptions.from_preset("default", integrator="euler", drift_tolerance=1e-30)
    res = ImageSpaceRRT(sc.system(), replace(opts, max_iterations=3)).plan(
        sc.q_init, sc.desired_features, seed=0
    )
    assert res.stats.refined_substeps == 0 and res.stats.estimated_drift_rad is None


def test_a_replay_that_breaks_a_constraint_keeps_the_original_path(refined, symmetric, monkeypatch):
    """When a step of the replay violates a constraint, the plan keeps the path it found (never
    lost), the tree is left as the search built it, and the outcome's reason says which replay
    broke which constraint."""
    sc = symmetric
    off = refined["off"][0]
    real = ImageSpaceRRT._step

    def step(self, *args, **kwargs):
        if self.options.substeps == 4:  # the replay (the search runs at 2)
            return Step(cause="singularity", evaluations=7)
        return real(self, *args, **kwargs)

    monkeypatch.setattr(ImageSpaceRRT, "_step", step)
    opts = PlannerOptions.from_preset(
        "default",
        drift_tolerance=1e-30,
        drift_step_share=0.0,
        drift_max_substeps=8,
        drift_refine_order=0.0,
    )
    res = ImageSpaceRRT(sc.system(), opts).plan(sc.q_init, sc.desired_features, seed=0)
    assert res.outcome.status == "success"
    assert "the replay at 4 substeps: broke the singularity constraint" in res.outcome.reason
    assert res.stats.refined_substeps == 0
    assert np.array_equal(res.trajectory.q, off.trajectory.q)
    assert res.stats.law_evaluations == off.stats.law_evaluations  # the stub counted none
    assert res.stats.nodes == off.stats.nodes
    assert np.array_equal(res.tree["tree_q"], off.tree["tree_q"])


def _not_at_rest_in_replays(monkeypatch, times: int | None):
    """Make the planner's at-rest test fail ``times`` times (``None``: always) in replays."""
    real = ImageSpaceRRT._at_rest
    left = [times]

    def at_rest(self, *args):
        if self.options.substeps == 4 and (left[0] is None or left[0] > 0):
            if left[0] is not None:
                left[0] -= 1
            return False
        return real(self, *args)

    monkeypatch.setattr(ImageSpaceRRT, "_at_rest", at_rest)


def test_a_replay_settles_on_while_its_end_is_not_at_rest(refined, symmetric, monkeypatch):
    """The replayed end differs from the original by the integration error, so the replay
    settles on, closed loop, while it is not at rest (here: told once that it is not)."""
    sc = symmetric
    off, _, _, _ = refined["off"]
    _not_at_rest_in_replays(monkeypatch, 1)
    opts = PlannerOptions.from_preset(
        "default", drift_tolerance=1e-30, drift_step_share=0.0, drift_max_substeps=4
    )
    res = ImageSpaceRRT(sc.system(), opts).plan(sc.q_init, sc.desired_features, seed=0)
    tr = res.trajectory
    assert res.stats.refined_substeps == 4
    assert res.stats.settle_steps == off.stats.settle_steps  # the search's, as before
    assert len(tr) - 1 == 2 * (len(off.trajectory) - 1) + 4  # one more settling step
    assert tr.settle_from == len(tr) - 4 * (off.stats.settle_steps + 1)
    assert res.stats.nodes == off.stats.nodes  # the replay's branch is not kept in the tree


def test_a_replay_that_cannot_settle_keeps_the_original_path(refined, symmetric, monkeypatch):
    sc = symmetric
    off, _, _, _ = refined["off"]
    _not_at_rest_in_replays(monkeypatch, None)
    opts = PlannerOptions.from_preset(
        "default",
        drift_tolerance=1e-30,
        drift_step_share=0.0,
        drift_max_substeps=4,
        settle_max_steps=off.stats.settle_steps + 2,
    )
    res = ImageSpaceRRT(sc.system(), opts).plan(sc.q_init, sc.desired_features, seed=0)
    assert res.outcome.status == "success"
    assert "the replay at 4 substeps: settling step limit" in res.outcome.reason
    assert res.stats.refined_substeps == 0
    assert np.array_equal(res.trajectory.q, off.trajectory.q)


def test_an_unsettled_path_is_refined_too(symmetric, monkeypatch):
    """An ``unsettled`` plan (goal radius reached, settling stopped early: here never at rest,
    within 2 settling steps) is the best partial result a user gets: it is refined like a
    successful one, and a replay whose settling stops early too is taken."""
    sc = symmetric
    monkeypatch.setattr(ImageSpaceRRT, "_at_rest", lambda self, *args: False)
    opts = PlannerOptions.from_preset(
        "default",
        drift_tolerance=1e-30,
        drift_step_share=0.0,
        drift_max_substeps=4,
        settle_max_steps=2,
    )
    res = ImageSpaceRRT(sc.system(), opts).plan(sc.q_init, sc.desired_features, seed=0)
    off = ImageSpaceRRT(sc.system(), replace(opts, drift_tolerance=0.0)).plan(
        sc.q_init, sc.desired_features, seed=0
    )
    assert res.outcome.status == off.outcome.status == "unsettled"
    assert "settling step limit" in res.outcome.reason
    assert res.stats.refined_substeps == 4
    assert res.stats.estimated_drift_rad < off.stats.estimated_drift_rad
    # the same path at twice the samples (to the integration error), then the replay's own
    # settling steps (at most settle_max_steps, 4 samples each)
    n = len(off.trajectory)
    assert 0 <= len(res.trajectory) - (2 * n - 1) <= 4 * 2
    assert np.abs(res.trajectory.q[: 2 * n - 1 : 2] - off.trajectory.q).max() < 1e-6


def test_a_stop_asked_for_during_a_replay_keeps_the_found_path(refined, symmetric):
    """``should_stop`` is asked by the replays too: a stop asked for after the search (here:
    on the first call past those the unrefined search makes) keeps the found path."""
    sc = symmetric
    off = refined["off"][0]
    opts = PlannerOptions.from_preset(
        "default", drift_tolerance=1e-30, drift_step_share=0.0, drift_max_substeps=4
    )
    calls = [0]

    def count():
        calls[0] += 1
        return False

    ImageSpaceRRT(sc.system(), replace(opts, drift_tolerance=0.0)).plan(
        sc.q_init, sc.desired_features, seed=0, should_stop=count
    )
    search_calls, seen = calls[0], [0]

    def stop_after_search():
        seen[0] += 1
        return seen[0] > search_calls

    res = ImageSpaceRRT(sc.system(), opts).plan(
        sc.q_init, sc.desired_features, seed=0, should_stop=stop_after_search
    )
    assert res.outcome.status == "success"
    assert "the replay at 4 substeps: interrupted" in res.outcome.reason
    assert res.stats.refined_substeps == 0
    assert np.array_equal(res.trajectory.q, off.trajectory.q)


def test_a_replay_keeps_the_settlings_view_motion_and_verifies():
    """On ``edge-of-view`` settling moves target 2's corner off the border with a self-motion
    (option ``settle_view_band``); the replay adds it on the settling edges as settling does,
    so the refined plan still keeps the corner inside, ends at rest and verifies (verify
    re-simulates the view motion on the settling rows)."""
    import math

    from reactionless.planfile import PlanFile

    edge = load_scenario("edge-of-view", features=6)
    base = replace(
        edge.options, goal_bias_period=1, time_limit=math.inf, max_iterations=400
    )  # the goal-directed law from the start, then settling (tests/test_settle_view.py)
    assert base.settle_view_band > 0 and base.substeps == 1
    opts = replace(base, drift_tolerance=1e-30, drift_max_substeps=2)
    system = edge.system()
    off = ImageSpaceRRT(system, replace(base, drift_tolerance=0.0)).plan(
        edge.q_init, edge.desired_features, seed=0
    )
    res = ImageSpaceRRT(system, opts).plan(edge.q_init, edge.desired_features, seed=0)
    assert off.success and res.success, res.outcome
    assert res.stats.refined_substeps == 2
    assert res.stats.estimated_drift_rad < off.stats.estimated_drift_rad
    tr = res.trajectory
    insets = [system.evaluate(q).observations[1].inset for q in tr.q[tr.settle_from - 1 :]]
    assert min(insets) > 0.5
    verdict = verify_plan(PlanFile.from_result(res, edge.robot, edge.mounts, opts))
    checks = {c.name: c for c in verdict.checks}
    assert checks["integration_consistency"].passed, checks["integration_consistency"]
    assert verdict.passed, [c for c in verdict.checks if not c.passed]
    assert checks["executed_attitude_drift"].value == pytest.approx(
        res.stats.estimated_drift_rad, rel=1e-2
    )


def test_an_extension_whose_hermite_turns_the_base_too_much_is_rejected(symmetric):
    """Planner option ``max_edge_rotation``: an extension whose cubic Hermite rotates the base by
    more than the bound is rejected (cause ``drift``); 0 turns the check off. The bound is set
    just under and just over the rotation of one extension measured by the same estimate."""
    from reactionless.planner.constraints import Constraints
    from reactionless.planner.extension import integrate_step

    sc = symmetric
    system = sc.system()
    opts = sc.options
    constraints = Constraints(system, opts)
    st = system.evaluate(sc.q_init)
    sdot = 2.0 * (sc.desired_features - st.features)  # a large first step: its Hermite turns
    args = (system, constraints, sc.q_init, st.law.J_r, st.B_r, sdot, opts.dt, 1, st.features)
    free = integrate_step(*args)
    assert free.ok
    row = free.rows[0]
    est = interval_base_rotation(
        sc.robot, sc.q_init[7:], row.q[7:], row.v[6:], row.v_end[6:], opts.dt
    )
    turn = float(np.linalg.norm(est))
    assert turn > 1e-16  # measured ~1e-13: well above round-off
    # the single-interval estimate against an independent integration of that interval (the
    # Magnus re-simulation of verify, base reset to identity)
    q0 = sc.q_init.copy()
    q0[:7] = [0, 0, 0, 0, 0, 0, 1]
    ex = simulate_execution(
        sc.robot,
        q0,
        np.stack((row.v[6:], row.v[6:])),
        opts.dt,
        16,
        np.stack((sc.q_init[7:], row.q[7:])),
        np.stack((row.v_end[6:], row.v_end[6:])),
    )
    sim = pin.log3(pin.Quaternion(ex.q[-1][3:7]).toRotationMatrix())
    assert np.linalg.norm(est - sim) < 1e-3 * np.linalg.norm(sim)
    assert integrate_step(*args, max_rotation=0.5 * turn).cause == "drift"
    assert integrate_step(*args, max_rotation=2.0 * turn).ok
    assert integrate_step(*args, max_rotation=0.0).ok
    # the planner passes its option down: a bound below every edge rejects them all
    tight = replace(opts, max_edge_rotation=1e-30, max_iterations=20)
    res = ImageSpaceRRT(system, tight).plan(sc.q_init, sc.desired_features, seed=0)
    assert res.stats.rejections["drift"] > 0
    res = ImageSpaceRRT(system, replace(tight, max_edge_rotation=0.0)).plan(
        sc.q_init, sc.desired_features, seed=0
    )
    assert res.stats.rejections["drift"] == 0


@pytest.mark.parametrize("bad", [-1e-7, float("inf"), float("nan"), "1e-7"])
def test_max_edge_rotation_must_be_a_finite_number_at_least_zero(bad):
    with pytest.raises(OptionsError, match="max_edge_rotation"):
        PlannerOptions(max_edge_rotation=bad)
