"""Every bad input of ``tests/robustness_cases.py`` through the command line: the exact one-line
message on stderr, the exit code, no traceback; interrupts save the partial plan."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from conftest import ANNOUNCING_CLI, run_cli, wait_for_line
from reactionless.cli import main
from reactionless.planfile import read_plan
from robustness_cases import CASES, Case, edited, make_valid_plan, symmetric_text

BY_ID = {c.id: c for c in CASES}


@pytest.fixture(scope="module")
def valid_plan(tmp_path_factory) -> Path:
    return make_valid_plan(tmp_path_factory.mktemp("valid") / "valid.npz")


def prepare(case: Case, folder: Path, plan: Path) -> list[str]:
    if case.unless_root and hasattr(os, "geteuid") and os.geteuid() == 0:
        pytest.skip("file permissions do not bind root")
    return case.setup(folder, plan) if case.needs_plan else case.setup(folder)


def check_line(case: Case, err: str) -> None:
    assert "Traceback" not in err, err
    assert err.endswith("\n") and err.count("\n") == 1, f"not one line: {err!r}"
    line = err[:-1]
    if case.varies_after:
        assert line.startswith(case.stable), line
    else:
        assert line == case.message


def test_case_ids_are_unique():
    assert len(BY_ID) == len(CASES)


@pytest.mark.parametrize("case", CASES, ids=lambda c: c.id)
def test_bad_input_gets_one_line_and_exit_2(case, tmp_path, monkeypatch, capfd, valid_plan):
    """In process, with file-descriptor capture (native diagnostics would show up too)."""
    args = prepare(case, tmp_path, valid_plan)
    monkeypatch.chdir(tmp_path)
    try:
        rc = main(args)
    finally:
        for d in tmp_path.rglob("*"):
            if d.is_dir():
                d.chmod(0o755)
    _, err = capfd.readouterr()
    assert rc == case.exit_code
    check_line(case, err)
    # nothing half-written next to the output
    assert not list(tmp_path.glob(".*.tmp"))


def cli(*args: str, cwd: Path, **kw) -> subprocess.CompletedProcess:
    return run_cli(*args, cwd=cwd, timeout=60, **kw)


# one case of each kind, as a new user meets it: a fresh process
SUBPROCESS = [
    "toml-syntax",
    "unknown-camera-key",
    "target-outside-image",
    "urdf-invalid",
    "option-dt-negative",
    "feature-count-cli",
    "out-no-folder",
    "plan-corrupted",
]


@pytest.mark.parametrize("case_id", SUBPROCESS)
def test_bad_input_in_a_fresh_process(case_id, tmp_path, valid_plan):
    case = BY_ID[case_id]
    args = prepare(case, tmp_path, valid_plan)
    res = cli(*args, cwd=tmp_path)
    assert res.returncode == case.exit_code, res.stderr
    check_line(case, res.stderr)
    assert res.stdout == ""


def test_unwritable_out_is_reported_before_planning(tmp_path, monkeypatch):
    """The output check precedes loading and planning: no scenario is loaded, nothing planned,
    nothing written."""
    import reactionless.scenario
    from reactionless.planner import ImageSpaceRRT

    def never(*args, **kw):
        raise AssertionError("loaded or planned before checking --out")

    monkeypatch.setattr(reactionless.scenario, "load_scenario", never)
    monkeypatch.setattr(ImageSpaceRRT, "plan", never)
    rc = main(["plan", "--max-iterations", "1000000", "--out", str(tmp_path / "no" / "p.npz")])
    assert rc == 2
    assert not (tmp_path / "no").exists()


# -- interrupts -----------------------------------------------------------------------------------
# never reaches its goal: a tiny radius and no goal-biased extension (radius 1e-6 alone is
# reached after about 8000 iterations, 7 s on a fast machine)
LONG = (
    "re:^\\[planner\\].*$",
    "[planner]\nradius = 1e-6\ngoal_bias_period = 1000000\nmax_iterations = 1000000\n"
    "time_limit = 1000.0",
)


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_signal_during_plan_saves_the_partial_plan(tmp_path, sig):
    (tmp_path / "long.toml").write_text(edited(symmetric_text(), LONG))
    proc = subprocess.Popen(
        [sys.executable, "-c", ANNOUNCING_CLI, "plan", "--scenario", "long.toml", "--json"],
        cwd=tmp_path,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=os.environ | {"PYTHONWARNINGS": "ignore"},
    )
    try:
        wait_for_line(proc, "planning started")  # the event: iterations are running
        proc.send_signal(sig)
        # the plan would run for 1000 s: exiting well within the timeout means it stopped
        out, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    assert proc.returncode == 130, err
    summary = json.loads(out)
    assert summary["status"] == "interrupted"
    plan = read_plan(tmp_path / "plan.npz")
    assert plan.meta["outcome"]["status"] == "interrupted"
    # the partial as far as it got (the signal may come before the first iteration)
    n = plan.meta["stats"]["iterations"]
    assert plan.meta["outcome"]["reason"] == f"interrupted after {n} iterations"
    assert plan.n_samples >= 1
    assert not list(tmp_path.glob(".*.tmp"))
