"""Issue 4: smoothness measure, the direct-servo baseline's stopping rules, executed motion;
the table2 suite (a shipped campaign spec), its report built from rows, and a two-seed
reproduction of the fastest Table II row."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from dataclasses import replace

import numpy as np
import pytest

from conftest import interrupt_when
from reactionless.campaign import CameraFigures, RunRow, read_rows
from reactionless.cli import main
from reactionless.errors import OptionsError
from reactionless.execute import simulate_execution
from reactionless.metrics import smoothness
from reactionless.planner import DirectServo, ImageSpaceRRT
from reactionless.reproduce import ROWS, load_suite, select, suite_rows
from reactionless.reproduce_report import ReportContext, Rows, markdown, summarize
from reactionless.reproduce_table2 import TITLE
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
        opts = replace(sc.options, substeps=n, max_iterations=400, settle=False, integrator="euler")
        res = ImageSpaceRRT(sc.system(), opts).plan(sc.q_init, sc.desired_features, seed=0)
        tr = res.trajectory
        ex = simulate_execution(sc.robot, tr.q[0], tr.joint_velocities, tr.dt, substeps=2)
        drifts.append(ex.max_attitude_drift)
        # node-wise the base does not rotate either way
        _, w = tr.base_velocities_world()
        assert np.abs(w).max() < 1e-12
    assert drifts[1] < 0.4 * drifts[0]


# -- the table2 suite: a shipped campaign spec -----------------------------------------------
def test_table2_suite_is_a_campaign_spec_with_the_table_ii_rows():
    spec = load_suite("table2", seeds=2)
    assert ROWS == tuple(suite_rows(spec)) and len(ROWS) == 5
    assert set(spec.experiments) >= {"table", "no_direction", "integrated", "euler", "direct"}
    for exp in ("table", "no_direction", "integrated", "euler"):
        got = sorted((r.scenario, r.features, r.seed) for r in spec.runs if r.experiment == exp)
        assert got == sorted((n, f, s) for n, f in ROWS for s in (0, 1))
    direct = [r for r in spec.runs if r.kind == "direct"]
    assert direct and all(r.seed == 0 for r in direct)
    assert {r.options["integrator"] for r in spec.runs if r.experiment == "euler"} == {"euler"}
    assert all(
        r.options.get("integrator", "rk4") == "rk4" for r in spec.runs if r.experiment == "table"
    )
    off = [r for r in spec.runs if r.experiment == "singularity_off"]
    assert off and all(r.options["mu_min"] == 0.0 and "extra" in r.tags for r in off)
    # --rows and --no-extras
    one = select(spec, [("symmetric", 6)], extras=False)
    assert {(r.scenario, r.features) for r in one.runs} == {("symmetric", 6)}
    assert not any(r.tags for r in one.runs)
    assert len(one.runs) == 4 * 2 + 1
    with pytest.raises(OptionsError, match="not a row of this suite"):
        select(spec, [("edge-of-view", 6)])
    with pytest.raises(OptionsError, match="--suite"):
        load_suite("nope")


def _row(experiment, seed, solved=True, at_radius=0.8, final=0.05, nodes=1600, settle=50):
    cams = tuple(
        CameraFigures(
            name,
            feature_error_px_at_radius=at_radius * k,
            final_feature_error_px=final * k,
            executed_final_feature_error_px=final * k,
            joint_velocity_norm_at_radius=1e-3 * k,
            final_joint_velocity_norm=1e-5 * k,
        )
        for name, k in (("cam1", 1.0), ("cam2", 2.0))
    )
    return RunRow(
        run_key=f"{experiment}-{seed}",
        experiment=experiment,
        kind="rrt",
        scenario="symmetric",
        features=6,
        seed=seed,
        status="success" if solved else "failure",
        reason="",
        solved=solved,
        nodes=nodes,
        nodes_before_settling=nodes - settle,
        settle_steps=settle,
        iterations=nodes - settle - 1,
        wall_time_s=1.0,
        total_base_reaction_rad=1e-16,
        cameras=cams,
    )


def test_table_ii_is_reported_at_the_radius_and_after_settling():
    """The paper's columns sit beside ours at the radius (nodes without settling); the
    after-settling figures are in their own table; failed runs do not enter the medians."""
    from reactionless.reproduce_table2 import SECTIONS

    rows = [_row("table", s, at_radius=0.5 + 0.1 * s, nodes=1500 + 10 * s) for s in range(3)]
    rows.append(_row("table", 3, solved=False, at_radius=9.0, final=9.0, nodes=99999))
    rs = Rows(rows, lambda key: None)
    summary = summarize(SECTIONS, rs)
    (r,) = summary["rows"]
    assert r["runs"] == 4 and r["success_rate"] == 0.75
    assert r["feature_error_px_at_radius_median"] == pytest.approx({"cam1": 0.6, "cam2": 1.2})
    assert r["final_feature_error_px_median"] == pytest.approx({"cam1": 0.05, "cam2": 0.1})
    assert r["nodes_before_settling_median"] == 1460 and r["nodes_median"] == 1510
    md = markdown(TITLE, [], SECTIONS, summary, ReportContext(4, 1.0, "cmd"))
    at_radius, settled = md.split("### After settling")
    assert "lambda = 0.4" in at_radius and "chosen to match the paper's node counts" in at_radius
    line = next(x for x in at_radius.splitlines() if x.startswith("| symmetric | 6 |"))
    assert "1515 / 1460 [1450, 1470]" in line  # paper / ours without settling nodes
    assert "0.881, 0.479 / 0.6, 1.2" in line  # feature error at the radius
    assert "1.00e-03, 2.00e-03" in line  # joint rates at the radius
    line = next(x for x in settled.splitlines() if x.startswith("| symmetric | 6 |"))
    assert "1510 [1500, 1520]" in line and "/ 0.05, 0.1 |" in line


def test_ablations_compare_with_the_table_rows_of_the_same_seeds():
    """An ablation capped by max_seeds (seeds 0, 1) is set beside Table II's runs of those
    seeds only, not beside all of Table II's seeds."""
    from reactionless.reproduce_table2 import SECTIONS

    rows = [_row("table", s, nodes=1000 + 1000 * s) for s in range(4)]  # 1000 ... 4000
    rows += [_row(exp, s, nodes=500) for exp in ("no_direction", "euler") for s in range(2)]
    summary = summarize(SECTIONS, Rows(rows, lambda key: None))
    assert summary["rows"][0]["runs"] == 4
    (d,) = summary["direction_criterion"]
    assert d["with"]["runs"] == 2 and d["with"]["nodes_median"] == 1500
    (e,) = summary["executed"]
    assert e["rk4"]["runs"] == 2 and e["rk4"]["nodes_median"] == 1500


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
    assert row["nature"] == "symmetric" and row["features"] == 6 and row["runs"] == 2
    assert row["success_rate"] == 1.0 and row["total_base_reaction_rad_max"] <= 1e-10
    assert set(row["final_feature_error_px_median"]) == {"cam1", "cam2"}
    assert max(row["final_feature_error_px_median"].values()) < 1
    assert max(row["feature_error_px_at_radius_median"].values()) <= 1.0  # the goal radius
    assert row["nodes_before_settling_median"] < row["nodes_median"]
    assert row["executed_attitude_drift_rad_max"] < 1e-4
    assert agg["direction_criterion"][0]["without"]["runs"] == 2
    assert agg["baseline"]["direct"][0]["reached_goal"]
    done = read_rows(out / "runs.csv")
    assert len(done) == 2 * 4 + 1  # 4 experiments x 2 seeds, one direct run
    assert sorted({r.experiment for r in done}) == [
        "direct",
        "euler",
        "integrated",
        "no_direction",
        "table",
    ]
    for f in ("table.md", "results.md", "results.json", "fig5_direction_ablation.png"):
        assert (out / f).exists()
    # resuming with every run done only rewrites the report
    assert (
        main(
            [
                "reproduce",
                "--seeds",
                "2",
                "--rows",
                "symmetric:6",
                "--no-extras",
                "--out",
                str(out),
                "--resume",
                "--json",
            ]
        )
        == 0
    )
    assert json.loads(capsys.readouterr().out)["rows"][0] == row
    assert read_rows(out / "runs.csv") == done
    # --report-only: nothing runs; more seeds asked than done: the report covers what is there
    (out / "table.md").unlink()
    args = ["reproduce", "--seeds", "5", "--rows", "symmetric:6", "--no-extras", "--out"]
    assert main([*args, str(out), "--report-only", "--json"]) == 0
    again = json.loads(capsys.readouterr().out)
    assert again["rows"][0] == row and again["runs"] == len(done)
    assert (out / "table.md").exists() and read_rows(out / "runs.csv") == done


def test_reproduce_interrupted_keeps_what_is_done(tmp_path):
    """SIGINT during a reproduction: the workers are stopped, the finished runs are kept and
    their tables written (no figures), exit 130."""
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
    csv_path = out / "runs.csv"
    # the event: a finished run's row is in the file; 200 runs are left, so exiting within the
    # timeout means the worker was stopped
    interrupt_when(proc, lambda: csv_path.exists() and len(read_rows(csv_path)) >= 1, "row")
    done = read_rows(csv_path)
    assert 1 <= len(done) < 201
    assert (out / "table.md").exists() and (out / "results.json").exists()
    assert not (out / "fig5_direction_ablation.png").exists()  # no figures when interrupted
