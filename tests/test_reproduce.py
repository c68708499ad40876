"""Issue 4: smoothness measure, the direct-servo baseline's stopping rules, executed motion,
and a two-seed reproduction of the fastest Table II row."""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest

from reactionless.cli import main
from reactionless.execute import simulate_execution
from reactionless.metrics import smoothness
from reactionless.planner import DirectServo, ImageSpaceRRT
from reactionless.scenario import load_scenario


# -- smoothness on hand-made profiles -----------------------------------------------------------
def test_smoothness_of_constant_ramp_and_sine():
    dt = 0.1
    t = np.arange(0, 10, dt)
    const = np.full((len(t), 3), 0.5)
    assert smoothness(const, dt) == {"rms_acceleration": 0.0, "reversals_per_channel": 0.0}
    ramp = np.outer(t, [1.0, 2.0])  # accelerations 1 and 2
    s = smoothness(ramp, dt)
    assert s["rms_acceleration"] == pytest.approx(np.sqrt((1 + 4) / 2))
    assert s["reversals_per_channel"] == 0.0
    k = 3  # a sine over 3 periods, phase-shifted off the ends: 6 sign reversals
    sine = np.sin(2 * np.pi * k * t / t[-1] + 0.1)[:, None]
    assert smoothness(sine, dt)["reversals_per_channel"] == 2 * k
    # a jittery profile is rougher than a smooth one with the same range
    rng = np.random.default_rng(41)
    jitter = sine + 0.3 * rng.normal(size=sine.shape)
    assert smoothness(jitter, dt)["rms_acceleration"] > 2 * smoothness(sine, dt)["rms_acceleration"]
    # the deadband ignores noise around zero at rest
    rest = 1e-6 * rng.normal(size=(50, 2))
    assert smoothness(rest, dt, deadband=1e-4)["reversals_per_channel"] == 0.0
    assert smoothness(rest, dt)["reversals_per_channel"] > 10


# -- the direct servo's stopping rules ------------------------------------------------------------
def test_direct_servo_converges_on_the_symmetric_case():
    sc = load_scenario("symmetric")
    res = DirectServo(sc.system(), sc.options).run(sc.q_init, sc.desired_features)
    assert res.outcome.status == "success" and res.outcome.reason.startswith("converged")
    tr = res.trajectory
    err = np.linalg.norm((tr.features[-1] - sc.desired_features) * res.feature_scale)
    assert err < sc.options.settle_error
    for arm in sc.robot.arm_joints:
        assert np.linalg.norm(tr.joint_velocities[-1][arm]) < sc.options.settle_joint_velocity
    # the feature error decreases along the servo (exponential law)
    d = np.linalg.norm((tr.features - sc.desired_features) * res.feature_scale, axis=1)
    assert d[-1] < 1e-2 * d[0] and np.all(np.diff(d[:50]) < 0)


def test_direct_servo_stops_at_a_constraint_violation():
    sc = load_scenario("near-singularity")
    res = DirectServo(sc.system(), sc.options).run(sc.q_init, sc.desired_features)
    assert res.outcome.status == "failure"
    assert res.outcome.reason.startswith("singularity constraint violated at t =")
    assert res.stats.rejections["singularity"] == 1
    assert res.trajectory.mu.min() >= sc.options.mu_min  # every kept sample is valid


def test_direct_servo_stops_at_its_time_limit_and_on_request():
    sc = load_scenario("symmetric")
    res = DirectServo(sc.system(), sc.options, time_limit=1.0).run(sc.q_init, sc.desired_features)
    assert res.outcome.status == "failure" and "within 1 s" in res.outcome.reason
    assert len(res.trajectory) == 11  # 1 s at dt = 0.1 s, plus the start
    calls = iter(range(100))
    res = DirectServo(sc.system(), sc.options).run(
        sc.q_init, sc.desired_features, should_stop=lambda: next(calls) >= 5
    )
    assert res.outcome.status == "interrupted" and len(res.trajectory) == 6


def test_planner_succeeds_where_the_direct_servo_fails():
    sc = load_scenario("edge-of-view")
    direct = DirectServo(sc.system(), sc.options).run(sc.q_init, sc.desired_features)
    assert direct.outcome.status == "failure" and "field of view" in direct.outcome.reason
    plan = ImageSpaceRRT(sc.system(), sc.options).plan(sc.q_init, sc.desired_features, seed=0)
    assert plan.success


# -- executed motion ---------------------------------------------------------------
def test_execution_integrator_converges_at_high_order(robot):
    """Fast arbitrary joint rates: the Magnus re-simulation converges at fourth order."""
    rng = np.random.default_rng(42)
    q0 = robot.home()
    td = np.vstack([np.zeros(14), rng.normal(size=(6, 14)) * 0.5])
    ref = simulate_execution(robot, q0, td, 0.5, substeps=64).q[-1]
    errs = [
        np.abs(simulate_execution(robot, q0, td, 0.5, substeps=n).q[-1] - ref).max()
        for n in (2, 4, 8)
    ]
    assert errs[0] / errs[1] > 12 and errs[1] / errs[2] > 12  # fourth order: 16
    ex = simulate_execution(robot, q0, td, 0.5, substeps=8)
    assert ex.com_drift < 1e-9  # zero linear momentum keeps the centre of mass
    assert ex.max_attitude_drift > 1e-4  # unplanned rates do turn the base


def test_substeps_reduce_the_executed_drift():
    sc = load_scenario("extremely-unsymmetric")
    drifts = []
    for n in (1, 4):
        opts = replace(sc.options, substeps=n, max_iterations=400, settle=False)
        res = ImageSpaceRRT(sc.system(), opts).plan(sc.q_init, sc.desired_features, seed=0)
        tr = res.trajectory
        ex = simulate_execution(sc.robot, tr.q[0], tr.joint_velocities, tr.dt, substeps=2)
        drifts.append(ex.max_attitude_drift)
        # node-wise the base does not rotate either way
        _, w = tr.base_velocities_world()
        assert np.abs(w).max() < 1e-12
    assert drifts[1] < 0.4 * drifts[0]


# -- a two-seed reproduction of the fastest row ------------------------------------
def test_reproduce_two_seeds_fastest_row(tmp_path, capsys):
    out = tmp_path / "res"
    rc = main(
        [
            "reproduce",
            "--seeds",
            "2",
            "--rows",
            "symmetric:6",
            "--no-extras",
            "--workers",
            "2",
            "--out",
            str(out),
            "--json",
        ]
    )
    agg = json.loads(capsys.readouterr().out)
    assert rc == 0
    (row,) = agg["rows"]
    for key in (
        "nature",
        "features",
        "success_rate",
        "nodes_median",
        "total_base_reaction_max_rad",
        "final_error_px_median",
        "final_joint_velocity_norm_median",
        "wall_time_s_median",
        "executed_attitude_drift_max_rad",
    ):
        assert key in row
    assert row["success_rate"] == 1.0 and row["total_base_reaction_max_rad"] <= 1e-10
    assert len(row["final_error_px_median"]) == 2 and max(row["final_error_px_median"]) < 1
    assert agg["ablations"]["direction_criterion"][0]["without"]["runs"] == 2
    assert agg["baseline"][0]["reached_goal"]
    lines = (out / "runs.csv").read_text().strip().splitlines()
    assert len(lines) == 1 + 2 * 4 + 1  # header, 4 experiments x 2 seeds, one direct run
    for f in ("table.md", "results.md", "results.json", "fig5_direction_ablation.png"):
        assert (out / f).exists()


def test_reproduce_interrupted_keeps_what_is_done(tmp_path):
    """SIGINT during a reproduction: completed runs are written, exit 130, quickly."""
    import os
    import signal
    import subprocess
    import sys
    import time

    out = tmp_path / "res"
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "reactionless.cli",
            "reproduce",
            "--seeds",
            "50",
            "--rows",
            "symmetric:6",
            "--no-extras",
            "--workers",
            "1",
            "--out",
            str(out),
            "--quiet",
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=os.environ | {"PYTHONWARNINGS": "ignore"},
    )
    time.sleep(6.0)  # several runs of ~1 s each are done by then
    proc.send_signal(signal.SIGINT)
    t0 = time.perf_counter()
    _, err = proc.communicate(timeout=60)
    elapsed = time.perf_counter() - t0
    assert proc.returncode == 130, err
    rows = (out / "runs.csv").read_text().strip().splitlines()
    assert len(rows) >= 2  # header and at least one finished run
    assert elapsed < 2.0  # workers terminated at once; finished rows written, no figures
