"""The command line as a user meets it: exit codes, one-line errors, JSON output."""

from __future__ import annotations

import json

import pytest

from conftest import run_cli
from reactionless.cli import main

PLAN_KEYS = {
    "status",
    "reason",
    "iterations",
    "nodes",
    "path_nodes",
    "law_evaluations",
    "refined_substeps",
    "estimated_drift_rad",
    "min_clearance_m",
    "wall_time_s",
    "total_base_reaction_rad",
    "final_joint_velocity_norm",
    "final_feature_error_px",
    "plan_file",
}


run = run_cli


def test_help_lists_every_command():
    res = run("--help")
    assert res.returncode == 0
    for cmd in ("robot", "scenarios", "scenario", "plan", "verify", "figures"):
        assert cmd in res.stdout


def test_robot_summary_and_json(capsys):
    assert main(["robot", "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["dof"] == {"base": 6, "joints": 14, "total": 20}
    assert info["total_mass_kg"] == pytest.approx(538.99)
    assert info["home_singularity_index"]["6"]["mu"] > 0
    assert main(["robot"]) == 0
    assert "538.990 kg" in capsys.readouterr().out
    assert main(["robot", "--urdf", "--variant", "physical"]) == 0
    assert capsys.readouterr().out.startswith("<?xml")


def test_scenarios_and_show(capsys):
    assert main(["scenarios", "--json"]) == 0
    names = {r["name"] for r in json.loads(capsys.readouterr().out)}
    assert {"symmetric", "moderately-unsymmetric", "extremely-unsymmetric"} <= names
    assert main(["scenario", "show", "symmetric"]) == 0
    import tomllib

    assert tomllib.loads(capsys.readouterr().out)["name"] == "symmetric"


def test_plan_json_verify_and_figures(tmp_path):
    res = run("plan", "--json", "--out", "p.npz", "--figures", "figs", cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    lines = res.stdout.strip().splitlines()
    assert len(lines) == 1
    summary = json.loads(lines[0])
    assert set(summary) == PLAN_KEYS
    assert summary["status"] == "success"
    assert summary["total_base_reaction_rad"] <= 1e-10
    assert summary["min_clearance_m"] == pytest.approx(0.42)  # the two first links, built-in robot
    assert all(e < 1 for e in summary["final_feature_error_px"])
    assert all(v <= 1e-3 for v in summary["final_joint_velocity_norm"])
    figs = sorted(p.name for p in (tmp_path / "figs").iterdir())
    assert figs == sorted(
        [
            "fig3_robot.png",
            "fig4a_camera1.png",
            "fig4b_camera2.png",
            "fig4c_feature_error.png",
            "fig4d_base_angular_velocity.png",
            "fig5a_joint_velocities.png",
            "fig5c_feature_velocities.png",
            "fig6_joint_angles.png",
            "fig7b_mu.png",
            "tree_camera1.png",
            "tree_camera2.png",
        ]
    )
    v = run("verify", "p.npz", "--json", cwd=tmp_path)
    assert v.returncode == 0 and json.loads(v.stdout)["passed"]


def test_small_budget_exits_1_and_writes_partial(tmp_path):
    res = run("plan", "--max-iterations", "30", "--json", "--out", "p.npz", cwd=tmp_path)
    assert res.returncode == 1
    summary = json.loads(res.stdout)
    assert summary["status"] == "failure" and "budget" in summary["reason"]
    from reactionless.planfile import read_plan

    assert read_plan(tmp_path / "p.npz").meta["outcome"]["status"] == "failure"


@pytest.mark.parametrize(
    "args",
    [
        ("plan", "--scenario", "nope"),
        ("plan", "--out", "/nonexistent-dir/p.npz"),
        ("verify", "missing.npz"),
        ("scenario", "show", "symetric"),
    ],
)
def test_bad_input_is_one_line_exit_2(tmp_path, args):
    res = run(*args, cwd=tmp_path)
    assert res.returncode == 2, res.stderr
    assert res.stderr.strip().count("\n") == 0 and "Traceback" not in res.stderr
    assert res.stderr.startswith("reactionless: error:")
